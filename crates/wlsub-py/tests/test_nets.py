"""Control nets: shapes, wraps and exact reproduction of planes and quadrics."""

import warnings

import numpy as np
import pytest

import wlsub


def net_of(f, rows, cols):
    x, y = np.meshgrid(np.arange(rows, dtype=float), np.arange(cols, dtype=float), indexing="ij")
    return np.stack([x, y, f(x, y)], axis=-1)


@pytest.mark.parametrize("fit", ["total", "tensor"])
@pytest.mark.parametrize("weight", ["uniform", "inverse:1", "gaussian:1.5"])
def test_planes_stay_planes(fit, weight):
    out = wlsub.refine_net(net_of(lambda x, y: 2 * x - y + 1, 5, 6), wlsub.Scheme(weight=weight), levels=2, fit=fit)
    assert out.shape == (20, 24, 3)
    np.testing.assert_allclose(out[..., 2], 2 * out[..., 0] - out[..., 1] + 1, atol=1e-11)


@pytest.mark.parametrize("fit", ["total", "tensor"])
def test_quadrics_are_reproduced_by_degree_two(fit):
    f = lambda x, y: x * x - 0.5 * x * y + 0.25 * y * y
    out = wlsub.refine_net(net_of(f, 6, 5), wlsub.Scheme(nu=2, degree=2, weight="inverse:1"), levels=2, fit=fit)
    np.testing.assert_allclose(out[..., 2], f(out[..., 0], out[..., 1]), atol=1e-9)


@pytest.mark.parametrize("wrap, shape", [("none", (24, 20)), ("u", (24, 20)), ("v", (24, 20)), ("uv", (24, 20))])
def test_wraps_and_shapes(wrap, shape):
    u, v = np.meshgrid(np.arange(6) * 2 * np.pi / 6, np.arange(5) * 2 * np.pi / 5, indexing="ij")
    torus = np.stack([(2 + np.cos(v)) * np.cos(u), (2 + np.cos(v)) * np.sin(u), np.sin(v)], axis=-1)
    out = wlsub.refine_net(torus, wlsub.Scheme(), levels=2, wrap=wrap)
    assert out.shape == shape + (3,)
    assert out.dtype == np.float64 and out.flags.c_contiguous


def test_nets_of_any_layout_and_int_dtype():
    net = net_of(lambda x, y: x + y, 4, 5).astype(np.int64)
    s = wlsub.Scheme()
    expected = wlsub.refine_net(net.astype(float), s, levels=1)
    for data in [net, np.asfortranarray(net), net.transpose(1, 0, 2).copy().transpose(1, 0, 2), net.tolist()]:
        np.testing.assert_array_equal(wlsub.refine_net(data, s, levels=1), expected)


def test_negative_weights_are_warned_of_as_for_curves():
    # The cosine scheme's level 0 at ν = 2 has weights cos(2.25) < 0: the fit is a saddle
    # point, which refine() and `wlsub refine --grid` say; refine_net() says it too.
    net = net_of(lambda x, y: np.sin(x) * np.cos(y), 7, 9)
    with pytest.warns(RuntimeWarning, match="some weights are negative"):
        wlsub.refine_net(net, wlsub.Scheme(weight="cosine", nu=2), levels=1)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        wlsub.refine_net(net, wlsub.Scheme(weight="inverse:1", nu=2), levels=1)
