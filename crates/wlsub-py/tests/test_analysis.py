"""Smoothness, reproduction and support of classical schemes, from their closed forms."""

import numpy as np
import pytest

import wlsub

KEYS = {"sum_rules", "generation_degree", "reproduction_degree", "continuity", "holder",
        "support", "variance_factors"}


def test_quartic_bspline():
    # (1+z)^5/16: five sum rules, Hölder exponent 4 (C^3), support of length 5.
    a = wlsub.Scheme(weight="inverse:1").analyze()
    assert KEYS <= a.keys() and "level_distances" not in a
    assert a["sum_rules"] == 5 and a["generation_degree"] == 4
    assert a["holder"] == pytest.approx([4, 4], abs=1e-6)
    assert a["continuity"] == 3
    assert a["support"] == [-2, 3]
    assert a["variance_factors"] == pytest.approx([126 / 256] * 2, abs=1e-15)


def test_chaikin_is_the_quadratic_bspline():
    a = wlsub.Scheme(window="even").analyze()
    assert a["sum_rules"] == 3
    assert a["holder"] == pytest.approx([2, 2], abs=1e-6)
    assert a["continuity"] == 1
    assert a["support"][1] - a["support"][0] == 3
    assert a["variance_factors"] == pytest.approx([10 / 16] * 2, abs=1e-15)


def test_ls_variance_factors():
    # (11² + 8² + 5²)/24² for each rule of Dyn et al.'s S3.
    a = wlsub.Scheme().analyze()
    assert a["variance_factors"] == pytest.approx([210 / 576] * 2, abs=1e-15)


@pytest.mark.parametrize("degree, nu, window", [(1, 1, "odd"), (2, 2, "odd"), (3, 2, "even"), (3, 3, "odd")])
def test_a_degree_p_fit_reproduces_degree_p(degree, nu, window):
    a = wlsub.Scheme(weight="gaussian:2", degree=degree, nu=nu, window=window).analyze()
    assert a["reproduction_degree"] >= degree
    assert a["sum_rules"] >= degree + 1


@pytest.mark.parametrize("nu, degree, sum_rules", [(12, 14, 15), (16, 16, 17)])
def test_high_degree_least_squares_fits_have_all_their_sum_rules(nu, degree, sum_rules):
    a = wlsub.Scheme(nu=nu, degree=degree).analyze()
    assert a["sum_rules"] == sum_rules and a["reproduction_degree"] == degree
    assert a["exact_degrees"] is True and a["warnings"] == []


def test_non_stationary_schemes_report_their_distance_to_the_limit():
    a = wlsub.Scheme(weight="cosine").analyze()
    assert a["analysed"] == "stationary limit"
    d = a["level_distances"]
    assert len(d) == 12 and all(x > y for x, y in zip(d, d[1:]))
    assert a["asymptotically_similar"] is True
    # The limit is the LS scheme (5, 11, 8, 8, 11, 5)/24.
    np.testing.assert_allclose(a["mask"], np.array([5, 11, 8, 8, 11, 5]) / 24, atol=1e-12)
    assert wlsub.Scheme(weight="cosine").analyze(level=2)["analysed"] == "level 2"


def test_analyses_side_by_side_give_the_bounds_of_one_alone():
    # Four analyses on a 2-core machine take twice as long each; the bounds must not depend on it.
    from concurrent.futures import ThreadPoolExecutor

    scheme = wlsub.Scheme(weight="cosine", nu=2)
    alone = scheme.analyze()
    with ThreadPoolExecutor(4) as pool:
        together = list(pool.map(lambda _: scheme.analyze(), range(4)))
    for a in together:
        assert a["holder"] == alone["holder"]
        assert not a["budget_exhausted"]
