"""Polygon meshes: counts and topology of the dual split, grids against refine_net, a closed
form for the face-plane scheme, OBJ files, the N-gon analysis and bad meshes."""

import re
import warnings

import numpy as np
import pytest

import wlsub

# The cube [-1, 1]^3, faces counter-clockwise seen from outside.
CUBE_V = np.array([[-1 + 2 * ((i >> b) & 1) for b in range(3)] for i in range(8)], dtype=float)
CUBE_F = [[0, 2, 3, 1], [4, 5, 7, 6], [0, 1, 5, 4], [2, 6, 7, 3], [0, 4, 6, 2], [1, 3, 7, 5]]
TETRA_V = [[1, 1, 1], [1, -1, -1], [-1, 1, -1], [-1, -1, 1]]
TETRA_F = [[0, 1, 2], [0, 3, 1], [0, 2, 3], [1, 3, 2]]
PRISM_V = [[np.cos(2 * np.pi * k / 5), np.sin(2 * np.pi * k / 5), z] for z in (-1, 1) for k in range(5)]
PRISM_F = [[4, 3, 2, 1, 0], [5, 6, 7, 8, 9]] + [[k, (k + 1) % 5, (k + 1) % 5 + 5, k + 5] for k in range(5)]
# The cube without its top face (z = 1): five quads and a square boundary.
OPEN_BOX_F = [f for f in CUBE_F if not all(CUBE_V[v, 2] > 0 for v in f)]

SCHEMES = [
    dict(window="even"),
    dict(window="even", nu=2, degree=2),
    dict(window="odd"),
    dict(window="odd", degree=2, weight="inverse:1"),
]

# Small cages have neighbourhoods too small for the wider fits, or reached whole by them, and
# fold at the first levels (all tested below).
pytestmark = [
    pytest.mark.filterwarnings("ignore:.*fitted with a lower degree:RuntimeWarning"),
    pytest.mark.filterwarnings("ignore:.*neighbourhoods reach:RuntimeWarning"),
    pytest.mark.filterwarnings("ignore:.*faces are folded over:RuntimeWarning"),
    pytest.mark.filterwarnings("ignore:the refined surface is:RuntimeWarning"),
]


def faces_of(corners, starts):
    return [corners[a:b].tolist() for a, b in zip(starts[:-1], starts[1:])]


def edges_of(faces):
    return {tuple(sorted((f[k], f[(k + 1) % len(f)]))) for f in faces for k in range(len(f))}


def euler(vertices, faces):
    return len(vertices) - len(edges_of(faces)) + len(faces)


def grid_faces(rows, cols, wrap):
    """Quads [p(r,c), p(r+1,c), p(r+1,c+1), p(r,c+1)] of a row-major grid, wrapping both ways or neither."""
    at = lambda r, c: (r % rows) * cols + (c % cols)
    r_end, c_end = (rows, cols) if wrap else (rows - 1, cols - 1)
    return [[at(r, c), at(r + 1, c), at(r + 1, c + 1), at(r, c + 1)] for r in range(r_end) for c in range(c_end)]


def split_grid_index(corners, starts, at, dims, odd):
    """Grid node of each new vertex of a wrapped grid mesh (one per corner): the new vertex of corner
    v of the quad with low corner (i, j) is node 2(i, j) + (v - (i, j)) + (1, 1 if odd), mod 2 dims."""
    out = []
    for f in range(len(starts) - 1):
        face = corners[starts[f]:starts[f + 1]]
        low = []
        for axis in range(2):
            vals = [at[v][axis] for v in face]
            a, b = min(vals), max(vals)
            low.append(a if b == a + 1 else b)  # the wrapping quad's low corner is the last row
        for v in face:
            out.append(tuple(
                (2 * low[a] + (at[v][a] - low[a]) % dims[a] + int(odd)) % (2 * dims[a]) for a in range(2)
            ))
    return out


def torus_net(rows, cols, rng):
    u, v = np.meshgrid(2 * np.pi * np.arange(rows) / rows, 2 * np.pi * np.arange(cols) / cols, indexing="ij")
    r = 2 + 0.7 * np.cos(v)
    net = np.stack([r * np.cos(u), r * np.sin(u), 0.7 * np.sin(v)], axis=-1)
    return net + 0.05 * rng.uniform(-1, 1, net.shape)


@pytest.mark.parametrize("options", SCHEMES)
@pytest.mark.parametrize("vertices, faces", [(CUBE_V, CUBE_F), (TETRA_V, TETRA_F), (PRISM_V, PRISM_F), (CUBE_V, OPEN_BOX_F)])
def test_one_step_makes_a_vertex_per_face_corner(options, vertices, faces):
    v, corners, starts = wlsub.refine_mesh(vertices, faces, wlsub.Scheme(**options), levels=1)
    assert v.shape == (sum(len(f) for f in faces), 3) and v.dtype == np.float64
    assert corners.dtype == np.uint32 and starts.dtype == np.uint32
    assert starts[0] == 0 and starts[-1] == len(corners)
    new_faces = faces_of(corners, starts)
    if len(edges_of(faces)) * 2 == sum(len(f) for f in faces):
        # Closed: a face per face, per edge (a quad) and per vertex (its valence).
        n_vertices = len(np.unique(np.ravel([i for f in faces for i in f])))
        assert len(new_faces) == len(faces) + len(edges_of(faces)) + n_vertices
        assert sum(len(f) == 4 for f in new_faces) >= len(edges_of(faces))


@pytest.mark.parametrize("options", SCHEMES)
def test_closed_meshes_keep_their_euler_characteristic(options):
    s = wlsub.Scheme(**options)
    rng = np.random.default_rng(5)
    torus = torus_net(6, 7, rng).reshape(-1, 3)
    for vertices, faces, chi in [(CUBE_V, CUBE_F, 2), (PRISM_V, PRISM_F, 2), (torus, grid_faces(6, 7, True), 0)]:
        assert euler(np.asarray(vertices), faces) == chi
        v, corners, starts = wlsub.refine_mesh(vertices, faces, s, levels=2)
        new_faces = faces_of(corners, starts)
        assert euler(v, new_faces) == chi
        # Closed: every edge in two faces, once each way (consistent winding).
        directed = [(f[k], f[(k + 1) % len(f)]) for f in new_faces for k in range(len(f))]
        assert len(set(directed)) == len(directed) and all((b, a) in set(directed) for a, b in directed)


@pytest.mark.parametrize("options, fit, combine", [
    (dict(window="even"), "total", "product"),
    (dict(window="even", nu=2, degree=2), "total", "product"),
    (dict(window="even", nu=2, degree=3), "tensor", "product"),
    (dict(window="even", nu=2, degree=2, weight="inverse:1"), "total", "radial"),
    (dict(window="odd"), "total", "product"),
    (dict(window="odd", degree=2), "total", "product"),
    (dict(window="odd", nu=2, degree=2, weight="cosine"), "total", "product"),
])
def test_a_torus_grid_as_a_mesh_is_refine_net_wrapped_both_ways(options, fit, combine):
    rows, cols = 9, 10
    net = torus_net(rows, cols, np.random.default_rng(7))
    s = wlsub.Scheme(**options)
    expect = wlsub.refine_net(net, s, levels=2, wrap="uv", fit=fit, combine=combine)
    faces = grid_faces(rows, cols, True)
    corners0 = np.ravel(faces)
    starts0 = np.arange(0, len(corners0) + 1, 4)
    v1, c1, s1 = wlsub.refine_mesh(net.reshape(-1, 3), faces, s, levels=1, fit=fit, combine=combine)
    at1 = split_grid_index(corners0, starts0, [divmod(i, cols) for i in range(rows * cols)], (rows, cols), s.window == "odd")
    v2, c2, s2 = wlsub.refine_mesh(v1, c1, s, levels=1, start_level=1, fit=fit, combine=combine, face_starts=s1)
    at2 = split_grid_index(c1, s1, at1, (2 * rows, 2 * cols), s.window == "odd")
    assert len(set(at2)) == expect.shape[0] * expect.shape[1] == len(v2)
    got = np.empty_like(expect)
    for k, (r, c) in enumerate(at2):
        got[r, c] = v2[k]
    np.testing.assert_allclose(got, expect, rtol=0, atol=1e-12)
    # Two levels at once are the two steps one after the other.
    v, corners, starts = wlsub.refine_mesh(net.reshape(-1, 3), faces, s, levels=2, fit=fit, combine=combine)
    np.testing.assert_allclose(v, v2, rtol=0, atol=1e-12)
    np.testing.assert_array_equal(corners, c2)
    np.testing.assert_array_equal(starts, s2)


@pytest.mark.parametrize("vertices, faces", [(PRISM_V, PRISM_F), (CUBE_V, OPEN_BOX_F), (TETRA_V, TETRA_F)])
def test_the_face_plane_scheme_is_its_closed_form(vertices, faces):
    # Even nu = 1, degree 1, uniform: the least squares plane through the regular n-gon of the
    # face evaluated halfway from corner i to the centre, sum_k (1 + cos(2 pi k / n)) / n p_{i+k}.
    p = np.asarray(vertices) + 0.1 * np.random.default_rng(2).uniform(-1, 1, np.shape(vertices))
    v, _, _ = wlsub.refine_mesh(p, faces, wlsub.Scheme(window="even"), levels=1)
    expect = []
    for f in faces:
        n = len(f)
        w = (1 + np.cos(2 * np.pi * np.arange(n) / n)) / n
        expect.extend(sum(w[k] * p[f[(i + k) % n]] for k in range(n)) for i in range(n))
    np.testing.assert_allclose(v, np.array(expect), rtol=0, atol=1e-13)


@pytest.mark.parametrize("options, fit", [
    (dict(window="even"), "total"),
    (dict(window="even", nu=2, degree=2), "total"),
    (dict(window="even", nu=2, degree=2), "tensor"),
    (dict(window="odd", weight="gaussian:1.5"), "total"),
    (dict(window="even", nu=2, degree=2, robust="bisquare", robust_levels=2), "total"),
    (dict(window="odd", robust="l1"), "total"),
])
def test_planar_meshes_stay_in_their_plane(options, fit):
    # A 6x6 grid of quads with one quad split into two triangles and two merged into a hexagon,
    # lying in z = 2x - y + 1.
    at = lambda r, c: r * 6 + c
    faces = [f for f in grid_faces(6, 6, False) if f[0] not in (at(2, 2), at(0, 0), at(0, 1))]
    faces += [[at(2, 2), at(3, 2), at(3, 3)], [at(2, 2), at(3, 3), at(2, 3)]]
    faces += [[at(0, 0), at(1, 0), at(1, 1), at(1, 2), at(0, 2), at(0, 1)]]
    x, y = np.meshgrid(np.arange(6.0), np.arange(6.0), indexing="ij")
    x = x + 0.2 * np.sin(3 * y)
    vertices = np.stack([x, y, 2 * x - y + 1], axis=-1).reshape(-1, 3)
    v, corners, starts = wlsub.refine_mesh(vertices, faces, wlsub.Scheme(**options), levels=2, fit=fit)
    np.testing.assert_allclose(v[:, 2], 2 * v[:, 0] - v[:, 1] + 1, rtol=0, atol=1e-10)
    assert euler(v, faces_of(corners, starts)) == 1


def test_levels_zero_is_the_validated_mesh_and_faces_come_in_every_form():
    s = wlsub.Scheme(window="even", nu=2, degree=2)
    v, corners, starts = wlsub.refine_mesh(CUBE_V, CUBE_F, s, levels=0)
    np.testing.assert_array_equal(v, CUBE_V)
    assert faces_of(corners, starts) == CUBE_F
    expect = wlsub.refine_mesh(CUBE_V, CUBE_F, s, levels=2)
    flat = np.ravel(CUBE_F)
    for vertices, faces, kw in [
        (CUBE_V.astype(np.int32), CUBE_F, {}),
        (CUBE_V.tolist(), np.array(CUBE_F, dtype=np.uint16), {}),
        (np.asfortranarray(CUBE_V), [np.array(f) for f in CUBE_F], {}),
        (CUBE_V, tuple(tuple(f) for f in CUBE_F), {}),
        (CUBE_V, (f for f in CUBE_F), {}),
        (CUBE_V, flat.astype(np.uint64), dict(face_starts=np.arange(0, 25, 4))),
        (CUBE_V, flat.tolist(), dict(face_starts=list(range(0, 25, 4)))),
    ]:
        got = wlsub.refine_mesh(vertices, faces, s, levels=2, **kw)
        for a, b in zip(got, expect):
            np.testing.assert_array_equal(a, b)


def test_faces_wound_against_each_other_are_made_to_agree():
    # The same cube with two faces reversed refines to the same vertices per face.
    faces = [f[::-1] if i in (1, 4) else f for i, f in enumerate(CUBE_F)]
    s = wlsub.Scheme(window="even")
    v, corners, starts = wlsub.refine_mesh(CUBE_V, faces, s, levels=1)
    v0, corners0, starts0 = wlsub.refine_mesh(CUBE_V, CUBE_F, s, levels=1)
    rounded = lambda points: sorted(map(tuple, np.round(points, 12)))
    for f, (a, b) in enumerate(zip(starts[:-1], starts[1:])):
        assert rounded(v[a:b]) == rounded(v0[starts0[f]:starts0[f + 1]])


def obj_lines(path, tag):
    return [line.split()[1:] for line in open(path) if line.startswith(tag + " ")]


def assert_same_mesh(a, b, tol):
    """The same vertices (to tol) and faces, up to the numbering of the vertices."""
    (va, ca, sa), (vb, cb, sb) = a, b
    assert va.shape == vb.shape
    distance = np.linalg.norm(va[:, None] - vb[None], axis=-1)
    match = distance.argmin(axis=1)
    assert distance[np.arange(len(va)), match].max() < tol and len(set(match)) == len(vb)

    def cyclic(face):
        k = face.index(min(face))
        return tuple(face[k:] + face[:k])

    assert sorted(cyclic(match[f].tolist()) for f in faces_of(ca, sa)) == sorted(cyclic(f) for f in faces_of(cb, sb))


def signed_volume(v, faces):
    return sum(np.dot(v[f[0]], np.cross(v[f[k]], v[f[k + 1]])) for f in faces for k in range(1, len(f) - 1)) / 6


def test_refining_the_obj_file_is_refining_the_arrays(tmp_path):
    # What `wlsub refine cube.obj -o out.obj` does: read, refine, orient, write.
    s = wlsub.Scheme(window="even", nu=2, degree=2)
    wlsub.write_obj_mesh(tmp_path / "cube.obj", CUBE_V, CUBE_F)
    v_in, c_in, s_in = wlsub.read_obj_mesh(tmp_path / "cube.obj")
    assert [[tuple(v_in[i]) for i in f] for f in faces_of(c_in, s_in)] == [[tuple(CUBE_V[i]) for i in f] for f in CUBE_F]
    v, corners, starts = wlsub.refine_mesh(CUBE_V, CUBE_F, s, levels=2)
    # The reader numbers vertices as the faces first use them, so the finer levels number theirs
    # differently: the same surface, up to renumbering.
    assert_same_mesh(wlsub.refine_mesh(v_in, c_in, s, levels=2, face_starts=s_in), (v, corners, starts), 1e-12)
    wlsub.write_obj_mesh(str(tmp_path / "fine.obj"), v, corners, face_starts=starts)
    v_out, c_out, s_out = wlsub.read_obj_mesh(str(tmp_path / "fine.obj"))
    # The file keeps every digit, and the faces as they were (this mesh faces outward already).
    assert [v_out[f].tolist() for f in faces_of(c_out, s_out)] == [v[f].tolist() for f in faces_of(corners, starts)]
    assert len(obj_lines(tmp_path / "fine.obj", "vn")) == len(v)
    assert signed_volume(v_out, faces_of(c_out, s_out)) > 0


def test_written_meshes_face_outward_with_unit_normals(tmp_path):
    inward = [f[::-1] for f in CUBE_F]
    path = tmp_path / "cube.obj"
    wlsub.write_obj_mesh(path, CUBE_V, inward)
    v = np.array(obj_lines(path, "v"), dtype=float)
    n = np.array(obj_lines(path, "vn"), dtype=float)
    faces = [[int(c.split("//")[0]) - 1 for c in f] for f in obj_lines(path, "f")]
    # A cube corner's normal is the mean of its three faces' normals: the corner's direction.
    np.testing.assert_allclose(n, v / np.sqrt(3), atol=1e-15)
    assert signed_volume(v, faces) == pytest.approx(8)
    wlsub.write_obj_mesh(path, CUBE_V, CUBE_F, flip_normals=True)
    v = np.array(obj_lines(path, "v"), dtype=float)
    faces = [[int(c.split("//")[0]) - 1 for c in f] for f in obj_lines(path, "f")]
    assert signed_volume(v, faces) == pytest.approx(-8)
    assert open(path).readline().startswith("# wlsub mesh, 8 vertices, 6 faces")


@pytest.mark.parametrize("n", range(3, 9))
def test_the_face_plane_scheme_halves_the_linear_modes(n):
    a = wlsub.analyze_mesh(n, wlsub.Scheme(window="even"))
    assert {"scheme", "face_sides", "level", "matrix_size", "eigenvalues", "eigenvalues_imag", "moduli", "c1_candidate"} <= set(a)
    assert a["face_sides"] == n and a["level"] == 0 and a["c1_candidate"] is True
    assert a["eigenvalues"][:3] == pytest.approx([1, 0.5, 0.5], abs=1e-9)
    assert len(a["eigenvalues"]) == min(12, a["matrix_size"])
    m = a["matrix"]
    assert m.shape == (a["matrix_size"],) * 2
    np.testing.assert_allclose(m.sum(axis=1), 1, atol=1e-12)  # affine invariance
    lam = np.linalg.eigvals(m)
    lam = lam[np.argsort(-np.abs(lam), kind="stable")]
    np.testing.assert_allclose(np.abs(lam[:12]), a["moduli"], atol=1e-8)


def test_the_pentagon_shrinks_by_the_subdominant_eigenvalue():
    # After one step every vertex has valence 4 and face 0 stays the pentagon: its diameter
    # shrinks by lambda_1 per step (exactly 1/2 for the face-plane scheme).
    s = wlsub.Scheme(window="even")
    lam = wlsub.analyze_mesh(5, s)["eigenvalues"][1]
    diam = []
    v, c, st = wlsub.refine_mesh(PRISM_V, PRISM_F, s, levels=1)
    for _ in range(4):
        face = v[c[st[0]:st[1]]]
        diam.append(np.max(np.linalg.norm(face[:, None] - face[None], axis=-1)))
        v, c, st = wlsub.refine_mesh(v, c, s, levels=1, face_starts=st)
    np.testing.assert_allclose(np.array(diam[1:]) / diam[:-1], lam, rtol=1e-12)


def test_non_stationary_mesh_schemes_are_analysed_at_their_limit():
    s = wlsub.Scheme(window="even", nu=2, degree=2, weight="cosine")
    assert wlsub.analyze_mesh(4, s)["level"] == 64
    assert wlsub.analyze_mesh(4, s, level=1)["level"] == 1


def test_robust_mesh_masks_and_analyses_say_they_are_the_linear_schemes_as_the_cli_does():
    note = "the robust mode is non-linear; these are the numbers of its linear scheme"
    robust = wlsub.Scheme(robust="bisquare")
    assert wlsub.analyze_mesh(3, robust)["note"] == note
    assert wlsub.mesh_mask(3, robust)["note"] == note
    assert wlsub.Scheme(robust="l1").analyze()["note"] == note
    assert "note" not in wlsub.analyze_mesh(3, wlsub.Scheme())
    assert "note" not in wlsub.mesh_mask(3, wlsub.Scheme())


@pytest.mark.parametrize("n", [3, 4, 5, 6])
def test_the_face_plane_mask_is_its_closed_form(n):
    m = wlsub.mesh_mask(n, wlsub.Scheme(window="even"))
    assert m["face_sides"] == n and len(m["stencils"]) == n
    for st in m["stencils"]:
        s = st["corner"]
        for label, w in zip(m["vertices"], st["weights"]):
            k, a, b = label
            expect = (1 + np.cos(2 * np.pi * (k - s) / n)) / n if (a, b) == (0, 0) else 0
            assert w == pytest.approx(expect, abs=1e-13), (s, label)


def test_robust_fits_ignore_an_outlier_on_a_plane():
    at = lambda r, c: r * 8 + c
    x, y = np.meshgrid(np.arange(8.0), np.arange(8.0), indexing="ij")
    vertices = np.stack([x, y, np.zeros_like(x)], axis=-1).reshape(-1, 3)
    vertices[at(4, 4), 2] = 50.0
    faces = grid_faces(8, 8, False)
    plain = wlsub.refine_mesh(vertices, faces, wlsub.Scheme(window="even", nu=2, degree=1), levels=1)[0]
    robust = wlsub.refine_mesh(vertices, faces, wlsub.Scheme(window="even", nu=2, degree=1, robust="bisquare"), levels=1)[0]
    assert np.abs(plain[:, 2]).max() > 1
    # Away from the outlier's own corners the bisquare fit recovers the plane.
    far = np.abs(robust[:, 2]) < 1e-9
    assert far.sum() > 0.8 * len(robust)


def test_too_few_points_for_the_basis_warns():
    with pytest.warns(RuntimeWarning, match="fitted with a lower degree"):
        wlsub.refine_mesh(TETRA_V, TETRA_F, wlsub.Scheme(window="even"), fit="tensor", levels=1)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        wlsub.refine_mesh(TETRA_V, TETRA_F, wlsub.Scheme(window="even"), levels=1)


def test_a_window_as_large_as_the_cage_warns():
    # About a vertex of the cube, two rings reach all 8 vertices; one ring reaches 7.
    with pytest.warns(RuntimeWarning, match="8 of the cage's 8 vertex neighbourhoods reach all of its 8 vertices"):
        wlsub.refine_mesh(CUBE_V, CUBE_F, wlsub.Scheme(window="odd", nu=2), levels=1)
    # One ring, and three levels: the cube is unfolded then, and shrunk to about a quarter of
    # its size, which is the only warning.
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        wlsub.refine_mesh(CUBE_V, CUBE_F, wlsub.Scheme(window="odd"), levels=3)
    said = [str(w.message) for w in caught]
    assert len(said) == 1 and said[0].startswith("the refined surface is 26% of the size of its cage"), said


def test_folded_faces_warn():
    # The odd plane fit folds the cube's 12 edge quads at the first level.
    with pytest.warns(RuntimeWarning, match="12 of the 26 faces are folded over"):
        wlsub.refine_mesh(CUBE_V, CUBE_F, wlsub.Scheme(window="odd"), levels=1)


def test_vertices_without_a_normal_warn():
    # A cube collapsed to a point has faces of no area: no normal anywhere.
    with pytest.warns(RuntimeWarning, match="96 of the 96 vertices have no normal"):
        wlsub.refine_mesh(np.zeros((8, 3)), CUBE_F, wlsub.Scheme(window="odd"), levels=2)


NON_MANIFOLD = [[0, 1, 2], [1, 0, 3], [0, 1, 4], [5, 6, 7]]
BOW_TIE_V = TETRA_V + [[3, 3, 3], [3, 1, 1], [1, 3, 1]]
BOW_TIE_F = TETRA_F + [[0, 4, 5], [0, 6, 4], [0, 5, 6], [4, 6, 5]]


@pytest.mark.parametrize("vertices, faces, kw, error, message", [
    (CUBE_V, NON_MANIFOLD, {}, ValueError, "non-manifold"),
    (BOW_TIE_V, BOW_TIE_F, {}, ValueError, "vertex 1"),
    (CUBE_V, [[0, 1, 9]], {}, ValueError, "face 1 (index 0) uses vertex 10 (index 9), but the mesh has 8 vertices (indices 0 to 7)"),
    (CUBE_V, CUBE_F + [[0, -1, 2]], {}, ValueError, "face 7 (index 6) uses the negative vertex index -1"),
    (CUBE_V, [[0, 1, 2 ** 40]], {}, ValueError, "but the mesh has 8 vertices"),
    (CUBE_V, [[0, 1, 2 ** 70]], {}, ValueError, "too large"),
    (CUBE_V, [[0, 1]], {}, ValueError, "face 1 has 2 corners; a face needs at least 3"),
    (CUBE_V, [[0, 1, 1, 2]], {}, ValueError, "degenerate"),
    (CUBE_V, [[0, 1, 2]], {}, ValueError, "isolated"),
    (CUBE_V, [], {}, ValueError, "the mesh has no faces"),
    (np.zeros((0, 3)), [], {}, ValueError, "the mesh has no faces"),
    (CUBE_V[:, :2], CUBE_F, {}, ValueError, "vertices must be an (N, 3) array, got shape (8, 2)"),
    (CUBE_V.ravel(), CUBE_F, {}, ValueError, "got shape (24,)"),
    (np.where(np.arange(24).reshape(8, 3) == 7, np.nan, CUBE_V), CUBE_F, {}, ValueError, "vertex 3 of the mesh is not finite"),
    (CUBE_V * 1.7e308, CUBE_F, dict(scheme=dict(window="odd", degree=2)), ValueError,
     "the refinement overflows: refined vertex 1 is not finite; scale the data down"),
    (CUBE_V, np.ravel(CUBE_F), {}, ValueError, "faces as an array must be (F, K)"),
    (CUBE_V, np.ravel(CUBE_F), dict(face_starts=[0, 4, 8]), ValueError, "must run from 0 to the number of corners (24), one more than there are faces: got 3 starts from 0 to 8"),
    (CUBE_V, np.ravel(CUBE_F), dict(face_starts=[0, 4, 99]), ValueError, "face_starts holds 99, outside the 24 corners"),
    (CUBE_V, np.ravel(CUBE_F), dict(face_starts=[[0, 24]]), ValueError, "face_starts must be a 1-D array"),
    (CUBE_V, np.ravel(CUBE_F) - 1, dict(face_starts=range(0, 25, 4)), ValueError, "negative vertex index -1"),
    (CUBE_V, np.array(CUBE_F, dtype=float), {}, TypeError, "faces must hold integer vertex indices, got dtype float64"),
    (CUBE_V, [[0, 1, 2.0]], {}, TypeError, "face 1 must be a sequence of integer vertex indices, got a list holding float"),
    (CUBE_V, [["a", "b", "c"]], {}, TypeError, "face 1 must be a sequence of integer vertex indices, got a list holding str"),
    (CUBE_V, np.ravel(CUBE_F), dict(face_starts=np.arange(0.0, 25.0, 4.0)), TypeError, "face_starts must hold integer corner offsets, got dtype float64"),
    (CUBE_V, ["abc"], {}, TypeError, "face 1 must be a sequence of integer vertex indices, got str"),
    (CUBE_V, "abc", {}, TypeError, "got str"),
    (CUBE_V, 7, {}, TypeError, "faces must be a sequence of faces"),
    ([["a", "b", "c"]] * 3, [[0, 1, 2]], {}, TypeError, "vertices must be an array of numbers"),
    (CUBE_V, CUBE_F, dict(levels=10 ** 6), ValueError, "levels would make"),
    (CUBE_V, CUBE_F, dict(levels=2 ** 32 - 1), ValueError, "more than the limit of 50000000 points"),
    (CUBE_V, CUBE_F, dict(levels=2 ** 40), ValueError, "levels = 1099511627776 is too large"),
    (CUBE_V, CUBE_F, dict(levels=-1), ValueError, "levels = -1 is negative"),
    (CUBE_V, CUBE_F, dict(levels=2, start_level=2 ** 32 - 1), ValueError, "past the last level, 4294967295"),
    (CUBE_V, CUBE_F, dict(levels=3, max_points=100), ValueError, "more than the limit of 100 points"),
    (CUBE_V, CUBE_F, dict(fit="spline"), ValueError, "fit"),
    (CUBE_V, CUBE_F, dict(combine="sum"), ValueError, "unknown weight combination 'sum'"),
])
def test_bad_meshes_raise_one_clear_line(vertices, faces, kw, error, message):
    scheme = wlsub.Scheme(**kw.pop("scheme", {}))
    with pytest.raises(error) as e:
        wlsub.refine_mesh(vertices, faces, scheme, **kw)
    text = str(e.value)
    assert message in text and "\n" not in text, text


@pytest.mark.parametrize("options, fit, message", [
    (dict(arity=3), "total", "mesh subdivision is binary (b = 2, the Doo–Sabin split); got b = 3"),
    (dict(basis="trig:auto"), "tensor", "trig:auto takes ω = 2π/N from a closed curve of N points, so it is for curves"),
    (dict(basis="trig:0.5"), "total", "total-degree surface fits use polynomials"),
])
def test_schemes_a_mesh_cannot_use(options, fit, message):
    for call in [
        lambda s: wlsub.refine_mesh(CUBE_V, CUBE_F, s, fit=fit),
        lambda s: wlsub.analyze_mesh(4, s, fit=fit),
        lambda s: wlsub.mesh_mask(4, s, fit=fit),
    ]:
        with pytest.raises(ValueError, match=re.escape(message)):
            call(wlsub.Scheme(**options))


@pytest.mark.parametrize("n", [2, 65, -1])
def test_impossible_faces_of_the_analysis(n):
    for call in [wlsub.analyze_mesh, wlsub.mesh_mask]:
        with pytest.raises(ValueError) as e:
            call(n, wlsub.Scheme(window="even"))
        assert "\n" not in str(e.value) and ("between 3 and 64" in str(e.value) or "negative" in str(e.value))


def test_obj_files_that_are_not_meshes(tmp_path):
    with pytest.raises(FileNotFoundError, match="cannot open"):
        wlsub.read_obj_mesh(tmp_path / "missing.obj")
    for text, message in [
        ("", "the file is empty"),
        ("v 0 0 0\nv 1 0 0\nv 0 1 0\n", "no faces"),
        ("f 1 2 3\n", ""),
        ("v 0 0 0\nv 1 0 0\nv 0 1 0\nv 5 5 5\nf 1 2 3\n", "isolated"),
        # Faces 2 and 3 are one face twice (reversed), whose edge 1-2 three faces share.
        ("v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nf 1 2 3\nf 2 1 4\nf 1 2 4\n", "have the same corners"),
    ]:
        path = tmp_path / "bad.obj"
        path.write_text(text)
        with pytest.raises(ValueError) as e:
            wlsub.read_obj_mesh(path)
        assert message in str(e.value) and "\n" not in str(e.value) and str(path) in str(e.value)
    with pytest.raises(ValueError, match="non-manifold"):
        wlsub.write_obj_mesh(tmp_path / "out.obj", CUBE_V, NON_MANIFOLD)
    assert not (tmp_path / "out.obj").exists()
    with pytest.raises(OSError, match="cannot write"):
        wlsub.write_obj_mesh(tmp_path / "no" / "such" / "dir.obj", CUBE_V, CUBE_F)


def test_random_meshes_never_crash():
    rng = np.random.default_rng(11)
    schemes = [wlsub.Scheme(window=w, nu=nu, degree=d, robust=r) for w, nu, d, r in [
        ("even", 1, 1, "none"), ("odd", 1, 1, "none"), ("even", 2, 2, "none"), ("odd", 1, 2, "bisquare"), ("even", 1, 1, "l1"),
    ]]
    outcomes = {"refined": 0, "refused": 0}
    cages = [(TETRA_V, TETRA_F), (CUBE_V, CUBE_F), (PRISM_V, PRISM_F), (CUBE_V, OPEN_BOX_F)]
    for trial in range(3000):
        if trial % 2:
            # A cage, perhaps broken: a face dropped, reversed, repeated or given a wrong index.
            cage_v, cage_f = cages[int(rng.integers(len(cages)))]
            n = len(cage_v)
            vertices = np.array(cage_v, dtype=float) * 10.0 ** rng.integers(-3, 4) + 0.1 * rng.normal(size=(n, 3))
            faces = [list(f) for f in cage_f]
            f = int(rng.integers(len(faces)))
            mutation = rng.integers(0, 6)
            if mutation == 1:
                del faces[f]
            elif mutation == 2:
                faces[f].reverse()
            elif mutation == 3:
                faces[f][int(rng.integers(len(faces[f])))] = int(rng.integers(-1, n + 2))
            elif mutation == 4:
                faces.append(faces[f])
        else:
            n = int(rng.integers(0, 9))
            vertices = rng.normal(size=(n, 3)) * 10.0 ** rng.integers(-3, 4)
            faces = [rng.integers(-1, n + 1, size=int(rng.integers(0, 7))).tolist() for _ in range(int(rng.integers(0, 7)))]
        if rng.random() < 0.05 and n:
            vertices[rng.integers(n), rng.integers(3)] = rng.choice([np.nan, np.inf, 1e308])
        kw = dict(levels=int(rng.integers(0, 4)), fit=str(rng.choice(["total", "tensor"])))
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", RuntimeWarning)  # robust fits falling back
                v, c, st = wlsub.refine_mesh(vertices, faces, schemes[trial % len(schemes)], **kw)
        except ValueError as e:
            assert str(e) and "\n" not in str(e), str(e)
            outcomes["refused"] += 1
            continue
        assert np.isfinite(v).all() and len(st) >= 2 and st[-1] == len(c) and c.max() < len(v)
        outcomes["refined"] += 1
    assert outcomes["refined"] > 500 and outcomes["refused"] > 500, outcomes


def test_random_obj_text_never_crashes(tmp_path):
    rng = np.random.default_rng(3)
    path = tmp_path / "fuzz.obj"
    for _ in range(300):
        lines = []
        for _ in range(int(rng.integers(0, 12))):
            kind = rng.integers(0, 4)
            if kind == 0:
                lines.append("v " + " ".join(f"{x:.3g}" for x in rng.normal(size=int(rng.integers(1, 5)))))
            elif kind == 1:
                lines.append("f " + " ".join(str(i) for i in rng.integers(-3, 9, size=int(rng.integers(0, 6)))))
            elif kind == 2:
                lines.append("vn 0 0 1")
            else:
                lines.append(bytes(rng.integers(32, 127, size=int(rng.integers(0, 10))).astype(np.uint8)).decode())
        path.write_text("\n".join(lines))
        try:
            v, c, st = wlsub.read_obj_mesh(path)
        except ValueError as e:
            assert "\n" not in str(e)
            continue
        assert v.shape[1] == 3 and st[-1] == len(c)


def test_read_obj_mesh_keeps_the_files_vertex_order(tmp_path):
    # The faces first use vertices 1, 2, 4, then 3: the arrays still follow the file.
    path = tmp_path / "order.obj"
    path.write_text("v 0 0 0\nv 1 0 0\nv 9 9 9\nv 0 1 0\nf 1 2 4\nf 2 3 4\n")
    vertices, corners, starts = wlsub.read_obj_mesh(path)
    assert vertices.tolist() == [[0, 0, 0], [1, 0, 0], [9, 9, 9], [0, 1, 0]]
    assert corners.tolist() == [0, 1, 3, 1, 2, 3]
    assert starts.tolist() == [0, 3, 6]


def test_ctrl_c_stops_a_long_robust_mesh_refinement():
    # A robust l1 refinement of a 60 × 60 grid of quads takes seconds. SIGINT a fraction of a
    # second in raises KeyboardInterrupt at once, and the work stops too: it used to run on in
    # the background for as long as the refinement would have taken, holding a core.
    import os
    import signal
    import threading
    import time

    n = 60
    xs, ys = np.meshgrid(np.arange(n + 1.0), np.arange(n + 1.0), indexing="ij")
    v = np.c_[xs.ravel(), ys.ravel(), np.sin(xs.ravel() / 5) * np.cos(ys.ravel() / 7)]
    f = [[i * (n + 1) + j, (i + 1) * (n + 1) + j, (i + 1) * (n + 1) + j + 1, i * (n + 1) + j + 1]
         for i in range(n) for j in range(n)]
    scheme = wlsub.Scheme(window="even", nu=2, degree=2, robust="l1", robust_levels=2)
    timer = threading.Timer(0.5, lambda: os.kill(os.getpid(), signal.SIGINT))
    timer.start()
    start = time.monotonic()
    with pytest.raises(KeyboardInterrupt):
        wlsub.refine_mesh(v, f, scheme, levels=2)
        time.sleep(60)
    timer.join()
    assert time.monotonic() - start < 5.0
    # The work winds up on its plain stencils and makes no further level: a second later the
    # process computes no more (it took a full core for seconds).
    time.sleep(1.0)
    cpu = time.process_time()
    time.sleep(1.5)
    assert time.process_time() - cpu < 0.5


def test_ctrl_c_interrupts_a_long_mesh_analysis_in_a_fresh_process():
    # analyze_mesh took seconds with no way out, and in a process that had made no array yet
    # the interrupt pending when it returned made numpy's first array fail: a Rust panic
    # (PanicException, which `except Exception` misses) instead of KeyboardInterrupt.
    import subprocess
    import sys

    code = """
import os, signal, threading, time
import wlsub
signal.signal(signal.SIGINT, signal.default_int_handler)
threading.Timer(0.5, lambda: os.kill(os.getpid(), signal.SIGINT)).start()
start = time.monotonic()
try:
    wlsub.analyze_mesh(16, wlsub.Scheme(nu=4, degree=2))
    print("returned")
except KeyboardInterrupt:
    print("interrupted", time.monotonic() - start)
"""
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    words = out.stdout.split()
    assert words[0] == "interrupted", out.stdout + out.stderr
    assert float(words[1]) < 3.0
