"""Rules, masks and exact rules against the paper's numbers and independent closed forms."""

import math
from fractions import Fraction as F

import numpy as np
import pytest

import wlsub
from helpers import nodes, offsets, wls_rule


def fractions(rule):
    return [F(n, d) for n, d in rule]


def test_inverse_distance_nu1_is_the_quartic_bspline_2_6():
    s = wlsub.Scheme(weight="inverse:1", nu=1)
    assert s.exact_rules() == [
        (F(-1, 4), [F(5, 16), F(10, 16), F(1, 16)]),
        (F(1, 4), [F(1, 16), F(10, 16), F(5, 16)]),
    ]
    np.testing.assert_allclose(s.mask(), np.array([1, 5, 10, 10, 5, 1]) / 16, atol=1e-15)
    assert s.mask_start() == -2


def test_inverse_distance_nu2_2_7():
    s = wlsub.Scheme(weight="inverse:1", nu=2, arity=2, degree=1, window="odd")
    (x0, r0), (x1, r1) = s.exact_rules(level=0)
    assert (x0, x1) == (F(-1, 4), F(1, 4))
    assert r0 == [F(c, 688) for c in (72, 147, 378, 63, 28)]
    assert r1 == [F(c, 688) for c in (28, 63, 378, 147, 72)]
    offsets_, weights = zip(*s.rules())
    assert offsets_ == (-0.25, 0.25)
    np.testing.assert_allclose(weights[0], np.array([72, 147, 378, 63, 28]) / 688, rtol=1e-15)


def test_whole_inverse_powers_are_exact():
    # 1/d^9, ν = 1, line fit: the normal equations solved in fractions.
    s = wlsub.Scheme(weight="inverse:9")
    assert s.exact_rules() == [
        (F(-1, 4), [F(651045, 2630416), F(992965, 1315208), F(-6559, 2630416)]),
        (F(1, 4), [F(-6559, 2630416), F(992965, 1315208), F(651045, 2630416)]),
    ]
    assert s.warnings() == []
    for k in range(17):
        for nu in (1, 4, 12):
            s = wlsub.Scheme(weight=f"inverse:{k}", nu=nu, degree=2)
            exact = all(r is not None for _, r in s.exact_rules())
            skipped = any("exact fractions were skipped" in w for w in s.warnings())
            assert exact or skipped, (k, nu)


def test_exponential_decimals_2_8():
    # The paper's ten printed digits are good to about 1e-8 (they sum to 0.9999999997).
    (_, r0), (_, r1) = wlsub.Scheme(weight="exponential:100").rules()
    printed = np.array([0.4576032960, 0.3347934077, 0.207603296])
    np.testing.assert_allclose(r0, printed, atol=2e-8)
    np.testing.assert_allclose(r1, printed[::-1], atol=2e-8)
    assert wlsub.Scheme(weight="exponential:100").exact_rules()[0][1] is None


def test_cosine_eta_formulas_2_10():
    s = wlsub.Scheme(weight="cosine")
    assert s.non_stationary
    for k in range(6):
        c = lambda j: math.cos(j / (4 * 2**k))
        eta1 = 6 * c(5) * c(3) - c(5) * c(1)
        eta2 = 5 * c(5) * c(1) + 3 * c(3) * c(1)
        eta3 = 10 * c(5) * c(3) + c(3) * c(1)
        eta4 = c(5) * c(1) + 4 * c(5) * c(3) + c(3) * c(1)
        even = np.array([eta3, eta2, eta1]) / (4 * eta4)
        (_, r0), (_, r1) = s.rules(level=k)
        np.testing.assert_allclose(r0, even, atol=1e-13)
        np.testing.assert_allclose(r1, even[::-1], atol=1e-13)


@pytest.mark.parametrize(
    "nu, mask",
    [(1, np.array([5, 11, 8, 8, 11, 5]) / 24), (2, np.array([6, 10, 7, 9, 8, 8, 9, 7, 10, 6]) / 40)],
)
def test_cosine_tends_to_the_ls_masks_props_2_2_and_2_3(nu, mask):
    np.testing.assert_allclose(wlsub.Scheme(nu=nu).mask(), mask, atol=1e-15)
    np.testing.assert_allclose(wlsub.Scheme(weight="cosine", nu=nu).mask(level=40), mask, atol=1e-12)


def test_ls_rules_are_exact_fractions():
    assert wlsub.Scheme().exact_rules()[0][1] == [F(11, 24), F(8, 24), F(5, 24)]


@pytest.mark.parametrize(
    "options, rule0",
    [
        (dict(window="even"), [F(3, 4), F(1, 4)]),  # Chaikin
        (dict(window="even", nu=2, degree=3), [F(c, 128) for c in (-7, 105, 35, -5)]),  # dual 4-point
        (dict(nu=1, degree=2), [F(c, 32) for c in (5, 30, -3)]),
    ],
)
def test_classical_schemes(options, rule0):
    s = wlsub.Scheme(**options)
    assert s.exact_rules()[0][1] == rule0
    np.testing.assert_allclose(s.rules()[0][1], [float(q) for q in rule0], atol=1e-15)


def test_chaikin_mask():
    s = wlsub.Scheme(window="even")
    np.testing.assert_allclose(s.mask(), np.array([1, 3, 3, 1]) / 4, atol=1e-15)


@pytest.mark.parametrize("weight, w", [
    ("gaussian:1.5", lambda d: math.exp(-0.5 * (d / 1.5) ** 2)),
    ("exponential:2", lambda d: math.exp(-d / 2)),
    ("tricube:4", lambda d: (1 - (d / 4) ** 3) ** 3 if d < 4 else 0.0),
    ("uniform", lambda d: 1.0),
])
@pytest.mark.parametrize("nu, window, arity, degree", [
    (1, "odd", 2, 1), (2, "odd", 2, 2), (2, "even", 2, 3), (2, "odd", 3, 2), (3, "even", 4, 3),
])
def test_rules_are_the_weighted_least_squares_fit(weight, w, nu, window, arity, degree):
    s = wlsub.Scheme(weight=weight, nu=nu, window=window, arity=arity, degree=degree)
    lam = nodes(nu, window)
    assert s.nodes == list(lam)
    rules = s.rules()
    assert len(rules) == arity
    for (offset, weights), x in zip(rules, offsets(nu, window, arity)):
        assert offset == pytest.approx(x, abs=1e-15)
        np.testing.assert_allclose(weights, wls_rule(lam, x, w, degree), atol=1e-12)
        assert weights.sum() == pytest.approx(1.0, abs=1e-13)


@pytest.mark.parametrize("k", [0, 1, 3])
def test_cosine_rules_at_each_level_are_the_fit(k):
    s = wlsub.Scheme(weight="cosine", nu=1)
    lam = nodes(1, "odd")
    for (offset, weights), x in zip(s.rules(level=k), offsets(1, "odd", 2)):
        ref = wls_rule(lam, x, lambda d: math.cos(d / 2**k), 1)
        np.testing.assert_allclose(weights, ref, atol=1e-13)


def test_exact_rules_reproduce_constants_and_lines():
    # Affine invariance and linear precision of a degree-1 fit: Σ r = 1, Σ r λ = x.
    s = wlsub.Scheme(weight="inverse:2", nu=3)
    for x, r in s.exact_rules():
        assert all(isinstance(q, F) for q in r)
        assert sum(r) == 1
        assert sum(q * l for q, l in zip(r, s.nodes)) == x


def test_mask_is_the_interleaved_rules():
    s = wlsub.Scheme(weight="gaussian:2", nu=2, arity=3)
    a, start, b = s.mask(), s.mask_start(), s.arity
    for alpha, (_, r) in enumerate(s.rules()):
        for l, weight in zip(s.nodes, r):
            assert a[alpha - b * l - start] == pytest.approx(weight, abs=1e-15)


def test_properties_and_repr():
    s = wlsub.Scheme(weight="inverse:1", nu=2)
    assert (s.weight, s.nu, s.arity, s.degree, s.window, s.basis) == ("inverse:1", 2, 2, 1, "odd", "poly:1")
    assert (s.robust, s.robust_levels, s.non_stationary) == ("none", 1, False)
    assert repr(s) == "Scheme(weight='inverse:1', nu=2, arity=2, degree=1, window='odd')"
    assert wlsub.Scheme(basis="trig:0.5").degree is None


def test_negative_cosine_weights_are_reported():
    s = wlsub.Scheme(weight="cosine", nu=3)
    assert any("negative" in w for w in s.warnings(level=0))
    assert s.warnings(level=10) == []
