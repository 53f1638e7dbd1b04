"""Files: CSV in and out, OBJ curves and surfaces as an OBJ reader sees them."""

import numpy as np
import pytest

import wlsub


def obj(path):
    lines = path.read_text().splitlines()
    pick = lambda tag: [l.split()[1:] for l in lines if l.split() and l.split()[0] == tag]
    return pick("v"), pick("vn"), pick("l"), pick("f")


@pytest.mark.parametrize("dim", [2, 3])
def test_csv_round_trip(tmp_path, dim):
    points = np.random.default_rng(dim).normal(size=(17, dim)) * 1e3
    wlsub.write_csv(tmp_path / "p.csv", points)
    back = wlsub.read_points(str(tmp_path / "p.csv"))
    assert back.shape == (17, dim)
    np.testing.assert_array_equal(back, points)  # full precision


def test_read_points_takes_headers_and_comments(tmp_path):
    (tmp_path / "p.csv").write_text("x,y\n# a comment\n1, 2\n3,4 # trailing\n")
    np.testing.assert_array_equal(wlsub.read_points(tmp_path / "p.csv"), [[1, 2], [3, 4]])


def test_read_errors(tmp_path):
    with pytest.raises(FileNotFoundError, match="cannot open"):
        wlsub.read_points(tmp_path / "missing.csv")
    (tmp_path / "bad.csv").write_text("1,2\n3,four\n")
    with pytest.raises(ValueError, match=r"bad.csv: line 2: 'four' is not a number"):
        wlsub.read_points(tmp_path / "bad.csv")
    (tmp_path / "empty.csv").write_text("# nothing\n")
    with pytest.raises(ValueError, match="the file has no points"):
        wlsub.read_points(tmp_path / "empty.csv")


@pytest.mark.parametrize("closed", [False, True])
def test_curve_obj(tmp_path, closed):
    curve = wlsub.refine(np.array([[0, 0], [1, 1], [2, 0], [3, 1]]), wlsub.Scheme(), levels=2, closed=closed)
    wlsub.write_obj(tmp_path / "c.obj", curve, closed=closed)
    v, _, l, _ = obj(tmp_path / "c.obj")
    assert len(v) == len(curve) and all(float(p[2]) == 0 for p in v)
    np.testing.assert_allclose(np.array(v, dtype=float)[:, :2], curve)
    assert l[0][0] == "1" and l[0][-1] == ("1" if closed else str(len(curve)))


def test_surface_obj_is_a_closed_outward_torus(tmp_path):
    u, v = np.meshgrid(np.arange(8) * 2 * np.pi / 8, np.arange(6) * 2 * np.pi / 6, indexing="ij")
    torus = np.stack([(3 + np.cos(v)) * np.cos(u), (3 + np.cos(v)) * np.sin(u), np.sin(v)], axis=-1)
    fine = wlsub.refine_net(torus, wlsub.Scheme(), levels=2, wrap="uv")
    wlsub.write_obj(tmp_path / "t.obj", fine, wrap="uv")
    vs, vns, _, faces = obj(tmp_path / "t.obj")
    assert len(vs) == len(vns) == fine.shape[0] * fine.shape[1]
    assert len(faces) == fine.shape[0] * fine.shape[1]  # closed both ways: one quad per vertex
    p = np.array(vs, dtype=float)
    np.testing.assert_allclose(np.linalg.norm(np.array(vns, dtype=float), axis=1), 1, atol=1e-12)
    # Signed volume of the triangulated quads: positive for an outward-facing closed surface.
    volume = 0.0
    for f in faces:
        i = [int(c.split("/")[0]) - 1 for c in f]
        for a, b, c in [(i[0], i[1], i[2]), (i[0], i[2], i[3])]:
            volume += np.dot(p[a], np.cross(p[b], p[c])) / 6
    assert 0 < volume < 2 * np.pi**2 * 3 * 1.0


def signed_volume(path):
    vs, _, _, faces = obj(path)
    p = np.array(vs, dtype=float)
    volume = 0.0
    for f in faces:
        i = [int(c.split("/")[0]) - 1 for c in f]
        for a, b, c in [(i[0], i[1], i[2]), (i[0], i[2], i[3])]:
            volume += np.dot(p[a], np.cross(p[b], p[c])) / 6
    return volume


def test_surfaces_face_out_whichever_way_the_net_runs_and_flip_on_request(tmp_path):
    # The torus with its columns reversed: refined as it is, its normals point into the tube.
    u, v = np.meshgrid(np.arange(8) * 2 * np.pi / 8, -np.arange(6) * 2 * np.pi / 6, indexing="ij")
    torus = np.stack([(3 + np.cos(v)) * np.cos(u), (3 + np.cos(v)) * np.sin(u), np.sin(v)], axis=-1)
    fine = wlsub.refine_net(torus, wlsub.Scheme(), levels=2, wrap="uv")
    wlsub.write_obj(tmp_path / "t.obj", fine, wrap="uv")
    wlsub.write_obj(tmp_path / "f.obj", fine, wrap="uv", flip_normals=True)
    volume = signed_volume(tmp_path / "t.obj")
    assert 0 < volume < 2 * np.pi**2 * 3 * 1.0
    assert signed_volume(tmp_path / "f.obj") == pytest.approx(-volume, rel=1e-12)
    # An open sheet faces up, its vertex normals with it.
    x, y = np.meshgrid(np.arange(5.0), -np.arange(4.0), indexing="ij")
    sheet = np.stack([x, y, 0.1 * np.sin(x) * np.cos(y)], axis=-1)
    wlsub.write_obj(tmp_path / "s.obj", wlsub.refine_net(sheet, wlsub.Scheme(), levels=1))
    _, vns, _, _ = obj(tmp_path / "s.obj")
    assert np.array(vns, dtype=float)[:, 2].min() > 0.9
    with pytest.raises(ValueError, match="a curve has no normals"):
        wlsub.write_obj(tmp_path / "c.obj", np.zeros((3, 2)), flip_normals=True)


def test_write_errors(tmp_path):
    with pytest.raises(OSError, match="cannot write"):
        wlsub.write_obj(tmp_path / "no" / "dir" / "c.obj", np.zeros((3, 2)))
    with pytest.raises(ValueError, match="not finite"):
        wlsub.write_obj(tmp_path / "c.obj", np.array([[0, 0], [np.nan, 1]]))
    assert not (tmp_path / "c.obj").exists()


def test_write_obj_refuses_options_that_do_not_apply_and_nets_too_small_for_faces(tmp_path):
    path = tmp_path / "x.obj"
    curve = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0]])
    with pytest.raises(ValueError, match="wrap is for surfaces"):
        wlsub.write_obj(path, curve, wrap="uv")
    net = np.zeros((4, 4, 3))
    with pytest.raises(ValueError, match="closed is for curves"):
        wlsub.write_obj(path, net, closed=True)
    # A 2×2 net closed both ways would be four faces on the same four vertices.
    with pytest.raises(ValueError, match="a surface closed along its rows needs 3 rows at least, got 2"):
        wlsub.write_obj(path, np.zeros((2, 4, 3)), wrap="u")
    with pytest.raises(ValueError, match="a surface open along its columns needs 2 columns at least, got 1"):
        wlsub.write_obj(path, np.zeros((3, 1, 3)))
    for empty in [np.zeros((0, 2)), np.zeros((0, 3))]:
        with pytest.raises(ValueError, match="no points to write"):
            wlsub.write_obj(path, empty)
        with pytest.raises(ValueError, match="no points to write"):
            wlsub.write_csv(tmp_path / "x.csv", empty)
    assert not path.exists()
    # One point is a vertex without a polyline (a polyline joins two vertices at least).
    wlsub.write_obj(path, np.array([[1.0, 2.0]]))
    lines = path.read_text().splitlines()
    assert lines[0] == "# wlsub refined curve, 1 point" and not any(l.startswith("l") for l in lines)
