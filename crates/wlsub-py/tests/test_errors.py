"""Bad schemes fail when constructed, bad data when refined, each with one clear line."""

import numpy as np
import pytest

import wlsub

LINE = np.stack([np.arange(6.0), np.arange(6.0)], axis=1)


@pytest.mark.parametrize("options, message", [
    (dict(nu=1, degree=5), "degree 5 needs at least 6 points in the window, but the 3-point window (ν = 1, odd) has 3"),
    (dict(nu=0), "ν must be between 1 and 32, got 0"),
    (dict(nu=-1), "ν must be between 1 and 32, got -1"),
    (dict(arity=-2), "the arity b must be between 2 and 16, got -2"),
    (dict(degree=-1), "the degree must be between 0 and 16, got -1"),
    (dict(arity=1), "arity"),
    (dict(weight="banana"), "unknown weight 'banana'"),
    (dict(weight="gaussian:-1"), "gaussian"),
    (dict(window="wide"), "unknown window 'wide' (expected odd or even)"),
    (dict(basis="trig:7"), "ω must be in (0, π)"),
    (dict(basis="poly:3", degree=2), "basis poly:3 and degree 2 disagree"),
    (dict(basis="trig:0.5", degree=2), "the degree applies to the polynomial basis only"),
    (dict(robust="huber"), "unknown robust mode 'huber' (expected none, bisquare or l1)"),
])
def test_impossible_schemes_raise_value_error_at_construction(options, message):
    with pytest.raises(ValueError) as e:
        wlsub.Scheme(**options)
    text = str(e.value)
    assert message in text and "\n" not in text


@pytest.mark.parametrize("options", [dict(nu=1.5), dict(weight=3), dict(degree="two")])
def test_options_of_the_wrong_type_raise_type_error(options):
    with pytest.raises(TypeError):
        wlsub.Scheme(**options)


@pytest.mark.parametrize("data", [
    np.array([["a", "b"], ["c", "d"], ["e", "f"]]),
    LINE.astype(complex),
    np.array([[1, 2], [3, None], [4, 5]], dtype=object),
    [[1, 2], [3, "x"], [4, 5]],
])
def test_arrays_that_are_not_numbers_raise_type_error(data):
    with pytest.raises(TypeError, match="points must be an array of numbers"):
        wlsub.refine(data, wlsub.Scheme())


def test_a_scheme_must_be_a_scheme():
    with pytest.raises(TypeError):
        wlsub.refine(LINE, "uniform")


@pytest.mark.parametrize("data, message", [
    (np.array([[0, 0], [1, np.nan], [2, 0], [3, 1]]), "point 2 of the polygon is not finite"),
    (np.array([[0, 0], [1, np.inf], [2, 0], [3, 1]]), "not finite"),
    (LINE[:2], "the polygon has 2 points, but the 3-point window (ν = 1, odd) needs at least 3"),
    (np.zeros((0, 2)), "the polygon has 0 points"),
    (np.zeros((5, 4)), "points must be an (N, 2) or (N, 3) array, got shape (5, 4)"),
    (np.zeros(6), "points must be an (N, 2) or (N, 3) array, got shape (6,)"),
    (np.zeros((2, 3, 2)), "got shape (2, 3, 2)"),
])
def test_bad_data_raises_value_error_at_refinement(data, message):
    with pytest.raises(ValueError) as e:
        wlsub.refine(data, wlsub.Scheme())
    assert message in str(e.value)


def test_too_large_outputs_are_refused():
    with pytest.raises(ValueError, match="more than the limit of 1000 points"):
        wlsub.refine(LINE, wlsub.Scheme(), levels=8, max_points=1000)


def test_trig_auto_needs_a_closed_curve():
    s = wlsub.Scheme(basis="trig:auto")
    with pytest.raises(ValueError, match="trig:auto needs a closed curve"):
        wlsub.refine(LINE, s)
    with pytest.raises(ValueError, match="trig:auto depends on the polygon"):
        s.analyze()


@pytest.mark.parametrize("kwargs, message", [
    (dict(wrap="w"), "unknown wrap 'w' (expected none, u, v or uv)"),
    (dict(fit="spline"), "unknown surface fit 'spline' (expected total or tensor)"),
    (dict(combine="sum"), "unknown weight combination 'sum'"),
])
def test_bad_net_options(kwargs, message):
    with pytest.raises(ValueError) as e:
        wlsub.refine_net(np.zeros((4, 4, 3)), wlsub.Scheme(), **kwargs)
    assert message in str(e.value)


def test_bad_nets():
    s = wlsub.Scheme()
    with pytest.raises(ValueError, match=r"net must be an \(R, C, 3\) array, got shape \(4, 4, 2\)"):
        wlsub.refine_net(np.zeros((4, 4, 2)), s)
    bad = np.zeros((4, 4, 3))
    bad[1, 2, 0] = np.nan
    with pytest.raises(ValueError, match="point 7 of the net is not finite"):
        wlsub.refine_net(bad, s)
    with pytest.raises(ValueError, match="the net's rows direction has 2 points"):
        wlsub.refine_net(np.zeros((2, 4, 3)), s)
    with pytest.raises(ValueError, match="the robust mode is available for curves and meshes, not for grid nets"):
        wlsub.refine_net(np.zeros((4, 4, 3)), wlsub.Scheme(robust="l1"))
    with pytest.raises(TypeError):
        wlsub.refine_net(np.zeros((4, 4, 3), dtype=complex), s)


@pytest.mark.parametrize("call, message", [
    (lambda: wlsub.refine(LINE, wlsub.Scheme(), levels=-1), "levels = -1 is negative"),
    (lambda: wlsub.refine(LINE, wlsub.Scheme(), levels=2**40), "levels = 1099511627776 is too large"),
    (lambda: wlsub.refine(LINE, wlsub.Scheme(), max_points=-5), "max_points = -5 is negative"),
    (lambda: wlsub.refine_net(np.zeros((4, 4, 3)), wlsub.Scheme(), start_level=-1), "start_level = -1 is negative"),
    (lambda: wlsub.Scheme().rules(level=-2), "level = -2 is negative"),
    (lambda: wlsub.Scheme().analyze(level=-1), "level = -1 is negative"),
    (lambda: wlsub.Scheme(robust_levels=-1), "robust_levels = -1 is negative"),
])
def test_negative_counts_raise_value_error(call, message):
    with pytest.raises(ValueError) as e:
        call()
    assert str(e.value) == message


def test_robust_levels_without_a_robust_mode_raise_as_the_command_line_refuses():
    with pytest.raises(ValueError, match="robust_levels = 3 applies to robust schemes"):
        wlsub.Scheme(robust_levels=3)
    assert wlsub.Scheme(robust="l1", robust_levels=3).robust_levels == 3
    assert wlsub.Scheme(robust_levels=1).robust == "none"


def random_text(rng, pool="abcdeginoprstuvwxy:0123456789.-+ \n\t\x00é∞", longest=14):
    return "".join(rng.choice(list(pool), size=rng.integers(0, longest + 1)))


def test_any_option_text_gives_a_scheme_or_one_clear_line():
    rng = np.random.default_rng(13)
    words = ["uniform", "inverse:", "gaussian:", "tricube:", "cosine", "poly:", "trig:", "hyperbolic:",
             "odd", "even", "bisquare", "l1", "none", "uv", "total", "tensor", "radial"]
    for _ in range(400):
        pick = lambda: str(rng.choice(words)) + random_text(rng, longest=4) if rng.random() < 0.6 else random_text(rng)
        options = dict(weight=pick(), window=pick(), basis=pick(), robust=pick())
        try:
            s = wlsub.Scheme(**options)
        except ValueError as e:
            assert str(e) and "\n" not in str(e), (options, str(e))
            continue
        try:
            wlsub.refine_net(np.zeros((5, 5, 3)), s, levels=1, wrap=pick(), fit=pick(), combine=pick())
        except ValueError as e:
            assert str(e) and "\n" not in str(e), (options, str(e))


def test_a_refinement_that_overflows_raises_instead_of_returning_infinities():
    # Alternating ±1e308: the fit's differences are past the largest float.
    polygon = np.array([[1e308, 0.0], [-1e308, 0.0]] * 2)
    with pytest.raises(ValueError, match="the refinement overflows: refined point 1 is not finite"):
        wlsub.refine(polygon, wlsub.Scheme(nu=1, degree=2), levels=1)
    net = np.zeros((4, 4, 3))
    net[::2, ::2, 0] = 1.7e308
    net[1::2, 1::2, 0] = -1.7e308
    for fit in ["total", "tensor"]:
        with pytest.raises(ValueError, match="the refinement overflows"):
            wlsub.refine_net(net, wlsub.Scheme(nu=1, degree=2), levels=1, fit=fit)


@pytest.mark.parametrize("ends", ["clamp", "interpolate"])
def test_curve_ends_on_a_net_or_a_mesh_are_refused(ends):
    net = np.random.default_rng(2).normal(size=(5, 5, 3))
    with pytest.raises(ValueError, match="ends applies to curves; a control net's open sides always extrapolate"):
        wlsub.refine_net(net, wlsub.Scheme(ends=ends), levels=1, fit="tensor")
    vertices = np.array([[x, y, 0.0] for x in range(3) for y in range(3)])
    faces = [[0, 3, 4, 1], [1, 4, 5, 2], [3, 6, 7, 4], [4, 7, 8, 5]]
    with pytest.raises(ValueError, match="ends applies to curves; a mesh's boundaries fit the points"):
        wlsub.refine_mesh(vertices, faces, wlsub.Scheme(window="even", ends=ends), levels=1)


def test_a_mesh_refinement_past_the_machine_is_refused_before_it_starts():
    cube_v = np.array([[-1 + 2 * ((i >> b) & 1) for b in range(3)] for i in range(8)], dtype=float)
    cube_f = [[0, 2, 3, 1], [4, 5, 7, 6], [0, 1, 5, 4], [2, 6, 7, 3], [0, 4, 6, 2], [1, 3, 7, 5]]
    # 20 levels of a cube: 6.6e12 vertices, about 1e15 bytes, past any address space.
    with pytest.raises(ValueError, match="bytes of memory, more than can be allocated"):
        wlsub.refine_mesh(cube_v, cube_f, wlsub.Scheme(window="even"), levels=20, max_points=2**62)


def test_python_numbers_that_convert_to_float64_are_points():
    # Fractions (from exact_rules), Decimals and ints past 64 bits are numbers numpy keeps as
    # objects; they convert to float64 and refine as the floats do.
    from decimal import Decimal
    from fractions import Fraction

    floats = wlsub.refine(LINE, wlsub.Scheme(), levels=2)
    for convert in (Fraction, Decimal, lambda v: int(v) * 2**70 // 2**70):
        data = [[convert(int(x)), convert(int(y))] for x, y in LINE]
        assert np.array_equal(wlsub.refine(data, wlsub.Scheme(), levels=2), floats)
    big = [[2**64, 0], [2**64 + 2**20, 1], [2**64 + 2**21, 0]]
    assert wlsub.refine(big, wlsub.Scheme(), levels=1).shape == (6, 2)


def test_a_single_number_is_no_polygon():
    with pytest.raises(ValueError, match="got a single number"):
        wlsub.refine(3.0, wlsub.Scheme())


@pytest.mark.parametrize("data, kind", [("abc", "str"), ({}, "dict"), (None, "NoneType")])
def test_a_string_or_a_dict_is_no_array(data, kind):
    # numpy holds each as one object; it is named as what it is, not as "a single number".
    with pytest.raises(TypeError, match=f"points must be an array of numbers, got {kind}"):
        wlsub.refine(data, wlsub.Scheme())


@pytest.mark.parametrize("ends", ["clamp", "interpolate"])
def test_curve_ends_on_a_closed_curve_are_refused_as_the_command_line_refuses_them(ends):
    circle = np.array([[np.cos(t), np.sin(t)] for t in np.linspace(0, 2 * np.pi, 8, endpoint=False)])
    with pytest.raises(ValueError, match="ends shapes the ends of an open curve; a closed one"):
        wlsub.refine(circle, wlsub.Scheme(ends=ends), levels=1, closed=True)
    # Open, the same points refine with those ends.
    assert wlsub.refine(circle, wlsub.Scheme(ends=ends), levels=1).shape[0] > 8


def test_a_folder_is_no_obj_file(tmp_path):
    with pytest.raises(IsADirectoryError, match="it is a folder"):
        wlsub.read_obj_mesh(tmp_path)
