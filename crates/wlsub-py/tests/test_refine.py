"""Refinement: exact reproduction of polynomials and conics, and arrays of every shape."""

import threading
import time

import numpy as np
import pytest

import wlsub


def graph(f, n, dim=2):
    """Samples (t, f(t)) at t = 0..n-1, padded with a second function in 3D."""
    t = np.arange(n, dtype=float)
    cols = [t, f(t)] + ([np.sin(t)] if dim == 3 else [])
    return np.stack(cols, axis=1)


@pytest.mark.parametrize("degree, nu, window, arity", [
    (1, 1, "odd", 2), (1, 2, "even", 2), (2, 1, "odd", 2), (3, 2, "even", 2), (2, 2, "odd", 3), (3, 3, "odd", 4),
])
@pytest.mark.parametrize("weight", ["uniform", "inverse:1", "gaussian:1.5", "cosine"])
def test_polynomials_of_the_fit_degree_are_reproduced(degree, nu, window, arity, weight):
    # A degree-p fit is exact on Π_p, so the graph of a cubic (or lower) stays on it, ends included.
    f = [lambda t: 2 - t, lambda t: 0.5 * t**2 - t, lambda t: 0.1 * t**3 - t**2 + 3][degree - 1]
    s = wlsub.Scheme(weight=weight, nu=nu, window=window, arity=arity, degree=degree)
    out = wlsub.refine(graph(f, 9), s, levels=3)
    assert out.shape[1] == 2 and len(out) >= 9 * arity**3
    np.testing.assert_allclose(out[:, 1], f(out[:, 0]), atol=1e-10 * (1 + np.abs(out[:, 1]).max()))


def test_open_curves_cover_their_parameters():
    # New points at t_j = -1/2 + (j + 1/2)/b^L (README, "How open curves end").
    out = wlsub.refine(graph(lambda t: 3 * t + 1, 7), wlsub.Scheme(weight="inverse:1"), levels=4)
    j = np.arange(7 * 16)
    np.testing.assert_allclose(out[:, 0], -0.5 + (j + 0.5) / 16, atol=1e-12)
    np.testing.assert_allclose(out[:, 1], 3 * out[:, 0] + 1, atol=1e-12)


@pytest.mark.parametrize("basis", ["trig:auto", f"trig:{2 * np.pi / 8}"])
@pytest.mark.parametrize("weight, nu", [("uniform", 1), ("inverse:1", 2), ("gaussian:1", 2)])
def test_circles_and_ellipses_are_reproduced_by_the_trigonometric_basis(basis, weight, nu):
    theta = 2 * np.pi * np.arange(8) / 8
    s = wlsub.Scheme(weight=weight, nu=nu, basis=basis)
    circle = wlsub.refine(np.stack([np.cos(theta), np.sin(theta)], 1), s, levels=5, closed=True)
    assert circle.shape == (8 * 32, 2)
    np.testing.assert_allclose(np.hypot(circle[:, 0], circle[:, 1]), 1.0, atol=1e-12)
    ellipse = wlsub.refine(np.stack([1 + 3 * np.cos(theta), 2 * np.sin(theta)], 1), s, levels=4, closed=True)
    np.testing.assert_allclose(((ellipse[:, 0] - 1) / 3) ** 2 + (ellipse[:, 1] / 2) ** 2, 1.0, atol=1e-12)


def test_polynomial_ls_shrinks_the_circle():
    theta = 2 * np.pi * np.arange(8) / 8
    out = wlsub.refine(np.stack([np.cos(theta), np.sin(theta)], 1), wlsub.Scheme(), levels=6, closed=True)
    assert np.hypot(out[:, 0], out[:, 1]).max() < 0.8


def test_hyperbolas_are_reproduced_by_the_hyperbolic_basis():
    t = 0.3 * np.arange(-4, 5)
    s = wlsub.Scheme(nu=2, basis="hyperbolic:0.3")
    out = wlsub.refine(np.stack([np.cosh(t), np.sinh(t)], 1), s, levels=4)
    np.testing.assert_allclose(out[:, 0] ** 2 - out[:, 1] ** 2, 1.0, atol=1e-11)


POINTS = np.array([[0, 0, 1], [1, 2, 0], [3, 1, 2], [4, 4, 1], [2, 5, 0], [0, 3, 3]], dtype=float)


@pytest.mark.parametrize("dim", [2, 3])
@pytest.mark.parametrize("closed", [False, True])
@pytest.mark.parametrize("arity, window", [(2, "odd"), (3, "odd"), (3, "even"), (2, "even")])
def test_output_shapes(dim, closed, arity, window):
    s = wlsub.Scheme(arity=arity, window=window)
    out = wlsub.refine(POINTS[:, :dim], s, levels=3, closed=closed)
    n = 6
    for _ in range(3):
        n = arity * n + (1 if not closed and window == "even" and arity % 2 == 1 else 0)
    assert out.shape == (n, dim)
    assert out.dtype == np.float64 and out.flags.c_contiguous and out.flags.writeable


@pytest.mark.parametrize("dim", [2, 3])
@pytest.mark.parametrize("convert", [
    lambda a: a.astype(np.int64), lambda a: a.astype(np.int32), lambda a: a.astype(np.uint8),
    lambda a: a.astype(np.float32), lambda a: np.asfortranarray(a), lambda a: a.tolist(),
    lambda a: np.repeat(a, 2, axis=0)[::2], lambda a: np.repeat(a, 2, axis=1)[:, ::2],
    lambda a: a[::-1][::-1], lambda a: np.ascontiguousarray(a)[:, : a.shape[1]],
], ids=["int64", "int32", "uint8", "float32", "fortran", "list", "row-stride", "column-stride", "reversed-twice", "view"])
def test_any_layout_and_number_dtype(dim, convert):
    s = wlsub.Scheme(weight="inverse:1")
    base = POINTS[:, :dim]
    expected = wlsub.refine(base, s, levels=2)
    data = convert(base)
    before = np.array(data, copy=True)
    np.testing.assert_array_equal(wlsub.refine(data, s, levels=2), expected)
    np.testing.assert_array_equal(np.asarray(data), before)  # the input is left alone


def test_levels_zero_returns_the_points():
    out = wlsub.refine(POINTS, wlsub.Scheme(), levels=0)
    np.testing.assert_array_equal(out, POINTS)


@pytest.mark.parametrize("nu,degree", [(1, 1), (2, 2), (2, 3)])
def test_interpolating_ends_pass_through_the_end_points(nu, degree):
    t = np.arange(7, dtype=float)
    points = np.stack([t, 0.5 * t**degree - t], 1)
    s = wlsub.Scheme(nu=nu, degree=degree, ends="interpolate")
    assert s.ends == "interpolate" and "ends='interpolate'" in repr(s)
    out = wlsub.refine(points, s, levels=4)
    np.testing.assert_array_equal(out[0], points[0])
    np.testing.assert_array_equal(out[-1], points[-1])
    # Polynomials of the fit degree stay on their graph.
    x = out[:, 0]
    np.testing.assert_allclose(out[:, 1], 0.5 * x**degree - x, atol=1e-9)


def test_clamped_ends_stay_inside_the_data():
    t = np.arange(6, dtype=float)
    out = wlsub.refine(np.stack([t, np.sin(t)], 1), wlsub.Scheme(ends="clamp"), levels=5)
    assert out[:, 0].min() >= 0 and out[:, 0].max() <= 5
    assert out[0, 0] < 2.0**-5 and out[-1, 0] > 5 - 2.0**-5


def test_an_unknown_end_condition_says_which_ones_exist():
    with pytest.raises(ValueError, match="expected extrapolate, clamp or interpolate"):
        wlsub.Scheme(ends="free")


def test_robust_refinement_ignores_an_outlier():
    t = np.arange(30, dtype=float)
    y = 0.5 * t
    y[15] += 40
    s = wlsub.Scheme(nu=4, degree=1, robust="bisquare", robust_levels=1)
    out = wlsub.refine(np.stack([t, y], 1), s, levels=2)
    plain = wlsub.refine(np.stack([t, y], 1), wlsub.Scheme(nu=4), levels=2)
    assert np.abs(out[:, 1] - 0.5 * out[:, 0]).max() < 1e-6
    assert np.abs(plain[:, 1] - 0.5 * plain[:, 0]).max() > 1


def test_refinement_releases_the_gil():
    points = np.random.default_rng(1).random((2000, 2))
    s = wlsub.Scheme(weight="inverse:1", nu=2)
    calls = []
    stamps = []

    def work():
        for _ in range(8):
            start = time.perf_counter()
            wlsub.refine(points, s, levels=10, max_points=10**8)
            calls.append((start, time.perf_counter()))

    worker = threading.Thread(target=work)
    worker.start()
    while worker.is_alive():
        stamps.append(time.perf_counter())
    worker.join()
    # With the GIL held during a call this thread could not run in the middle of any call; the
    # refinement's own threads may crowd it out of one call on a busy machine, not of eight.
    middle = [
        t for lo, hi in calls for t in stamps if lo + 0.25 * (hi - lo) < t < hi - 0.25 * (hi - lo)
    ]
    total = sum(hi - lo for lo, hi in calls)
    assert middle, f"no Python ran during {len(calls)} refinements of {total:.3f} s in all"


def test_file_reading_and_writing_release_the_gil(tmp_path):
    # As refinements do: another Python thread runs while a large file is read or written.
    points = np.random.default_rng(2).random((300_000, 2))
    path = tmp_path / "big.csv"
    calls = {"write_csv": [], "read_points": [], "write_obj": []}
    stamps = []

    def work():
        for _ in range(3):
            for name, call in [
                ("write_csv", lambda: wlsub.write_csv(path, points)),
                ("read_points", lambda: wlsub.read_points(path)),
                ("write_obj", lambda: wlsub.write_obj(tmp_path / "big.obj", points)),
            ]:
                start = time.perf_counter()
                call()
                calls[name].append((start, time.perf_counter()))

    worker = threading.Thread(target=work)
    worker.start()
    while worker.is_alive():
        stamps.append(time.perf_counter())
    worker.join()
    for name, spans in calls.items():
        middle = [
            t for lo, hi in spans for t in stamps if lo + 0.25 * (hi - lo) < t < hi - 0.25 * (hi - lo)
        ]
        assert middle, f"no Python ran during {name}"


def test_schemes_pickle_copy_and_compare_by_their_parameters():
    import copy
    import pickle

    schemes = [
        (wlsub.Scheme(), True),
        (wlsub.Scheme(weight="inverse:2", nu=2, degree=2, robust="bisquare", robust_levels=2), True),
        (wlsub.Scheme(basis="trig:auto", nu=2), True),
        (wlsub.Scheme(degree=2, nu=2, ends="interpolate"), False),
        (wlsub.Scheme(weight="cosine", nu=3, window="even", arity=3), True),
    ]
    points = np.c_[np.arange(12.0), np.sin(np.arange(12.0))]
    for s, closed in schemes:
        for back in (pickle.loads(pickle.dumps(s)), copy.copy(s), copy.deepcopy(s)):
            assert back == s and hash(back) == hash(s) and repr(back) == repr(s)
            # The same scheme: the same refinement, bit for bit.
            a = wlsub.refine(points, back, levels=2, closed=closed)
            assert np.array_equal(a, wlsub.refine(points, s, levels=2, closed=closed))
    assert wlsub.Scheme(nu=2) != wlsub.Scheme(nu=3)
    assert len({wlsub.Scheme(), wlsub.Scheme(), wlsub.Scheme(nu=2)}) == 2
    assert wlsub.Scheme() != "Scheme()"


def test_refine_warns_where_the_command_line_does():
    zig = np.c_[np.arange(12.0), np.arange(12) % 2]
    with pytest.warns(RuntimeWarning, match="end rules are negative"):
        wlsub.refine(zig, wlsub.Scheme(weight="cosine", ends="interpolate"), levels=3)
    with pytest.warns(RuntimeWarning, match="some weights are negative"):
        wlsub.refine(zig, wlsub.Scheme(weight="cosine", nu=3), levels=1, closed=True)
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        wlsub.refine(zig, wlsub.Scheme(), levels=3)


def test_ctrl_c_interrupts_a_long_refinement():
    # A robust l1 refinement of 40 000 points takes seconds; SIGINT a fraction of a second in
    # raises KeyboardInterrupt while it runs, rather than after it returns.
    import os
    import signal
    import threading
    import time

    t = np.linspace(0.0, 400.0, 40_000)
    points = np.c_[t, np.sin(t)]
    scheme = wlsub.Scheme(nu=8, degree=3, robust="l1")
    timer = threading.Timer(0.3, lambda: os.kill(os.getpid(), signal.SIGINT))
    refined = None
    start = time.monotonic()
    timer.start()
    with pytest.raises(KeyboardInterrupt):
        refined = wlsub.refine(points, scheme, levels=1)
        # Where the call ends only when the work does, the interrupt lands here instead.
        time.sleep(30)
    timer.join()
    assert refined is None
    # Well before the work could have ended (it takes several seconds on any machine).
    assert time.monotonic() - start < 3.0
