use super::analysis::{analyze_ngon, ngon_cage, ngon_mask};
use super::chart::{ChartBuilder, Seed};
use super::obj::{orient_mesh, read_obj, write_mesh_obj};
use super::refine::refine_step;
use super::shapes;
use super::*;
use crate::curve::RefineOptions;
use crate::surface::{Combine, Net, SurfaceFit, SurfaceParams, SurfaceScheme, refine_net};
use crate::sweep::testing::Rng;
use crate::weight::Weight;
use crate::window::WindowKind;
use crate::{Robust, SchemeParams};

fn params(kind: WindowKind, nu: usize, degree: usize) -> SurfaceParams {
    SurfaceParams {
        curve: SchemeParams::default()
            .with_window(kind)
            .with_nu(nu)
            .with_degree(degree),
        ..SurfaceParams::default()
    }
}

/// The schemes the grid comparisons run: both windows, both fits, several weights.
fn grid_schemes() -> Vec<SurfaceParams> {
    let mut out = vec![
        params(WindowKind::Even, 1, 1),
        params(WindowKind::Even, 2, 2),
        params(WindowKind::Even, 2, 3),
        params(WindowKind::Odd, 1, 1),
        params(WindowKind::Odd, 1, 2),
        params(WindowKind::Odd, 2, 3),
    ];
    let mut inverse = params(WindowKind::Even, 2, 2);
    inverse.curve.weight = Weight::Inverse { power: 1.0 };
    out.push(inverse.clone());
    inverse.combine = Combine::Radial;
    out.push(inverse);
    let mut tensor = params(WindowKind::Even, 2, 3);
    tensor.fit = SurfaceFit::Tensor;
    out.push(tensor.clone());
    tensor.curve.window = WindowKind::Odd;
    tensor.curve.nu = 1;
    tensor.curve.basis = crate::Basis::Polynomial { degree: 2 };
    out.push(tensor);
    let mut cosine = params(WindowKind::Odd, 2, 2);
    cosine.curve.weight = Weight::Cosine;
    out.push(cosine);
    // Level-dependent weights on the fast path of regular vertices.
    let mut cosine = params(WindowKind::Odd, 1, 2);
    cosine.curve.weight = Weight::Cosine;
    out.push(cosine);
    out
}

/// Grid coordinates of the new vertex of corner `c` of a grid-shaped mesh whose vertices have
/// grid coordinates `at` on a `rows × cols` grid (closed directions wrap).
fn new_grid_index(
    mesh: &PolyMesh,
    at: &[(usize, usize)],
    c: usize,
    dims: (usize, usize),
    odd: bool,
    closed: bool,
) -> (usize, usize) {
    let f = mesh.connectivity().face_of[c] as usize;
    let face = mesh.face(f);
    let v = at[mesh.corners()[c] as usize];
    let low = |axis: usize| {
        let vals: Vec<usize> = face
            .iter()
            .map(|&u| {
                if axis == 0 {
                    at[u as usize].0
                } else {
                    at[u as usize].1
                }
            })
            .collect();
        let a = *vals.iter().min().unwrap_or(&0);
        let b = *vals.iter().max().unwrap_or(&0);
        if b == a + 1 { a } else { b }
    };
    let (li, lj) = (low(0), low(1));
    let di = (v.0 + dims.0 - li) % dims.0;
    let dj = (v.1 + dims.1 - lj) % dims.1;
    let shift = usize::from(odd || !closed);
    if closed {
        (
            (2 * li + di + shift) % (2 * dims.0),
            (2 * lj + dj + shift) % (2 * dims.1),
        )
    } else {
        (2 * li + di + shift, 2 * lj + dj + shift)
    }
}

fn torus_points(rows: usize, cols: usize, rng: &mut Rng) -> Vec<[f64; 3]> {
    (0..rows)
        .flat_map(|r| (0..cols).map(move |c| (r, c)))
        .map(|(r, c)| {
            let (u, v) = (
                std::f64::consts::TAU * r as f64 / rows as f64,
                std::f64::consts::TAU * c as f64 / cols as f64,
            );
            let rr = 2.0 + 0.7 * v.cos();
            [rr * u.cos(), rr * u.sin(), 0.7 * v.sin()]
        })
        .map(|p| p.map(|x| x + 0.05 * rng.signed()))
        .collect()
}

#[test]
fn torus_grid_as_a_mesh_is_the_grid_refinement() {
    let (rows, cols) = (9, 10);
    let mut rng = Rng::new(7);
    let points = torus_points(rows, cols, &mut rng);
    for p in grid_schemes() {
        let odd = p.curve.window == WindowKind::Odd;
        let grid = SurfaceScheme::new(p.clone()).expect("grid scheme");
        let net = Net::new(rows, cols, points.clone(), true, true).expect("net");
        let expect =
            refine_net(&grid, &net, &RefineOptions::default().with_levels(2)).expect("grid refine");
        let scheme = MeshScheme::new(p.clone()).expect("mesh scheme");
        let mut mesh = shapes::grid_mesh(rows, cols, points.clone(), true, true).expect("mesh");
        let mut at: Vec<(usize, usize)> = (0..rows * cols).map(|i| (i / cols, i % cols)).collect();
        let mut dims = (rows, cols);
        for level in 0..2 {
            let next = refine_step(&scheme, &mesh, level, level).expect("mesh refine");
            at = (0..mesh.corner_count())
                .map(|c| new_grid_index(&mesh, &at, c, dims, odd, true))
                .collect();
            dims = (2 * dims.0, 2 * dims.1);
            mesh = next;
        }
        assert_eq!((expect.rows, expect.cols), dims);
        assert_eq!(mesh.vertices().len(), expect.points.len());
        for (v, &(r, c)) in at.iter().enumerate() {
            let (a, b) = (mesh.vertices()[v], expect.points[r * expect.cols + c]);
            for d in 0..3 {
                assert!(
                    (a[d] - b[d]).abs() < 1e-12,
                    "{}: vertex {v} at ({r}, {c}): {a:?} vs {b:?}",
                    p.describe()
                );
            }
        }
    }
}

#[test]
fn open_grid_agrees_with_the_grid_in_the_interior() {
    let (rows, cols) = (12, 11);
    let mut rng = Rng::new(3);
    let points: Vec<[f64; 3]> = (0..rows * cols)
        .map(|i| [(i / cols) as f64, (i % cols) as f64, rng.signed()])
        .collect();
    for p in grid_schemes() {
        let odd = p.curve.window == WindowKind::Odd;
        let nu = p.curve.nu;
        let grid = SurfaceScheme::new(p.clone()).expect("grid scheme");
        let net = Net::new(rows, cols, points.clone(), false, false).expect("net");
        let expect =
            refine_net(&grid, &net, &RefineOptions::default().with_levels(1)).expect("grid");
        let scheme = MeshScheme::new(p.clone()).expect("mesh scheme");
        let mesh = shapes::grid_mesh(rows, cols, points.clone(), false, false).expect("mesh");
        let at: Vec<(usize, usize)> = (0..rows * cols).map(|i| (i / cols, i % cols)).collect();
        let next = refine_step(&scheme, &mesh, 0, 0).expect("mesh refine");
        let mut checked = 0;
        for c in 0..mesh.corner_count() {
            let v = at[mesh.corners()[c] as usize];
            let inside = |x: usize, n: usize| x > nu && x + nu + 1 < n;
            if !(inside(v.0, rows) && inside(v.1, cols)) {
                continue;
            }
            let (r, col) = new_grid_index(&mesh, &at, c, (rows, cols), odd, false);
            let (a, b) = (next.vertices()[c], expect.points[r * expect.cols + col]);
            for d in 0..3 {
                assert!(
                    (a[d] - b[d]).abs() < 1e-12,
                    "{}: {a:?} vs {b:?}",
                    p.describe()
                );
            }
            checked += 1;
        }
        assert!(checked > 50, "{checked}");
    }
}

/// A closed mesh of triangles, quads, pentagons and a hexagon: the pentagonal prism with its
/// side quads split, refined once so that valence-4 vertices meet n-gons.
fn mixed_meshes() -> Vec<PolyMesh> {
    let prism = shapes::pentagonal_prism();
    let mut faces: Vec<Vec<u32>> = prism.faces().map(<[u32]>::to_vec).collect();
    // Split one side quad into two triangles and one into a triangle fan of three.
    let q = faces.remove(2);
    faces.push(vec![q[0], q[1], q[2]]);
    faces.push(vec![q[0], q[2], q[3]]);
    let split = PolyMesh::new(prism.vertices().to_vec(), &faces).expect("split prism");
    vec![
        shapes::cube(),
        shapes::tetrahedron(),
        prism,
        shapes::open_box(),
        split,
    ]
}

fn all_schemes() -> Vec<SurfaceParams> {
    let mut out = grid_schemes();
    let mut robust = params(WindowKind::Even, 2, 2);
    robust.curve.robust = Robust::Bisquare;
    out.push(robust);
    out
}

#[test]
fn stencils_sum_to_one_and_planes_stay_planar() {
    for p in all_schemes() {
        let scheme = MeshScheme::new(p.clone()).expect("scheme");
        for mesh in mixed_meshes() {
            // Squash onto the plane z = 2x − y + 1 (the connectivity is what matters).
            let flat: Vec<[f64; 3]> = mesh
                .vertices()
                .iter()
                .map(|q| {
                    let (x, y) = (q[0] + 0.3 * q[2], q[1] - 0.2 * q[2]);
                    [x, y, 2.0 * x - y + 1.0]
                })
                .collect();
            let planar =
                PolyMesh::from_flat(flat, mesh.face_starts().to_vec(), mesh.corners().to_vec())
                    .expect("planar");
            let s = scheme.level_stencils(&planar, 0).expect("stencils");
            for c in 0..s.len() {
                let sum: f64 = s.stencil(c).1.iter().sum();
                assert!((sum - 1.0).abs() < 1e-12, "{}: {sum}", p.describe());
            }
            let fine = refine_mesh(&scheme, &planar, &RefineOptions::default().with_levels(2))
                .expect("refine");
            for q in fine.vertices() {
                assert!((q[2] - (2.0 * q[0] - q[1] + 1.0)).abs() < 1e-10, "{q:?}");
            }
        }
    }
}

#[test]
fn symmetric_neighbourhoods_give_symmetric_stencils() {
    for p in grid_schemes() {
        let scheme = MeshScheme::new(p.clone()).expect("scheme");
        for n in [3, 5, 6] {
            let cage = ngon_cage(n, 8).expect("cage");
            let s = scheme.level_stencils(&cage.mesh, 0).expect("stencils");
            let id = |(sec, a, b): (usize, usize, usize)| {
                cage.labels
                    .iter()
                    .position(|&l| l == (sec % n, a, b))
                    .expect("label")
            };
            // The corners of the central n-gon (face 0): rotations and the reflection.
            let weight = |corner: usize, v: usize| {
                let (idx, w) = s.stencil(corner);
                idx.iter()
                    .zip(w)
                    .filter(|(i, _)| **i as usize == v)
                    .map(|(_, w)| *w)
                    .sum::<f64>()
            };
            for (v, &(sec, a, b)) in cage.labels.iter().enumerate() {
                let w0 = weight(0, v);
                for r in 1..n {
                    let w = weight(r, id((sec + r, a, b)));
                    assert!(
                        (w - w0).abs() < 1e-12,
                        "{}: rotation {r}: {w} vs {w0}",
                        p.describe()
                    );
                }
                // Reflection: sector s ↔ −s − 1 swaps a and b; corner 0 ↔ corner n − 1.
                let w = weight(n - 1, id((2 * n - 1 - sec, b, a)));
                assert!(
                    (w - w0).abs() < 1e-12,
                    "{}: reflection: {w} vs {w0}",
                    p.describe()
                );
            }
        }
    }
}

#[test]
fn counts_and_euler_characteristic() {
    let scheme = MeshScheme::new(params(WindowKind::Even, 2, 2)).expect("scheme");
    let mut rng = Rng::new(5);
    let torus = shapes::grid_mesh(6, 7, torus_points(6, 7, &mut rng), true, true).expect("torus");
    for mesh in mixed_meshes().into_iter().chain([torus]) {
        let mut current = mesh;
        for level in 0..3 {
            let corners: usize = current.faces().map(<[u32]>::len).sum();
            let next = refine_step(&scheme, &current, level, level).expect("refine");
            assert_eq!(next.vertices().len(), corners);
            if current.is_closed() {
                assert!(next.is_closed());
                assert_eq!(next.euler_characteristic(), current.euler_characteristic());
            }
            assert!(refine::refined_vertex_count(&current, 1) >= next.vertices().len() as u128);
            current = next;
        }
    }
    assert_eq!(shapes::cube().euler_characteristic(), 2);
    let mut rng = Rng::new(1);
    let torus = shapes::grid_mesh(5, 6, torus_points(5, 6, &mut rng), true, true).expect("torus");
    assert_eq!(torus.euler_characteristic(), 0);
}

fn diameter(mesh: &PolyMesh, f: usize) -> f64 {
    let face = mesh.face(f);
    let mut d: f64 = 0.0;
    for &a in face {
        for &b in face {
            let (p, q) = (mesh.vertices()[a as usize], mesh.vertices()[b as usize]);
            d = d.max(
                ((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2) + (p[2] - q[2]).powi(2)).sqrt(),
            );
        }
    }
    d
}

#[test]
fn plane_fit_on_a_face_halves_its_polygon() {
    // Even ν = 1, total degree 1: the new n-gon is the plane fit of the old one evaluated
    // halfway to each corner, so its linear modes shrink by exactly 1/2.
    let scheme = MeshScheme::new(params(WindowKind::Even, 1, 1)).expect("scheme");
    for n in 3..=8 {
        let a = analyze_ngon(&scheme, n, 0).expect("analysis");
        let e = &a.eigenvalues;
        assert!((e[0].0 - 1.0).abs() < 1e-9, "{n}: {e:?}");
        assert!(
            (e[1].0 - 0.5).abs() < 1e-9 && (e[2].0 - 0.5).abs() < 1e-9,
            "{n}: {e:?}"
        );
        assert!(a.c1_candidate(), "{n}: {:?}", &e[..4]);
    }
}

#[test]
fn eigenvalues_match_the_contraction_of_faces() {
    for p in [
        params(WindowKind::Even, 2, 2),
        params(WindowKind::Even, 1, 1),
    ] {
        let scheme = MeshScheme::new(p.clone()).expect("scheme");
        for (mesh, face, n) in [
            (shapes::pentagonal_prism(), 0, 5),
            (shapes::tetrahedron(), 0, 3),
        ] {
            let lambda = analyze_ngon(&scheme, n, 0).expect("analysis").eigenvalues[1].0;
            // The first step makes every vertex valence 4; the face keeps its index. The ratio
            // tends to λ₁ like (λ₃/λ₁)^k, so the last three are extrapolated (Aitken's Δ²).
            let mut current = refine_step(&scheme, &mesh, 0, 0).expect("refine");
            let mut ratios = Vec::new();
            for level in 1..8 {
                let next = refine_step(&scheme, &current, level, level).expect("refine");
                ratios.push(diameter(&next, face) / diameter(&current, face));
                current = next;
            }
            let [a, b, c] = [ratios[4], ratios[5], ratios[6]];
            let limit = c - (c - b).powi(2) / ((c - b) - (b - a));
            assert!(
                (limit - lambda).abs() < 0.01 * lambda,
                "{} n = {n}: contraction {ratios:?} → {limit} vs λ₁ = {lambda}",
                p.describe()
            );
        }
    }
}

#[test]
fn charts_of_grid_neighbourhoods_are_the_grid() {
    let mut rng = Rng::new(2);
    let mesh = shapes::grid_mesh(8, 8, torus_points(8, 8, &mut rng), true, true).expect("torus");
    let mut b = ChartBuilder::default();
    let chart = b.build(&mesh, Seed::Face(0), 1);
    assert_eq!(chart.vertices.len(), 16);
    for p in &chart.positions {
        for x in p {
            let shifted = x + 0.5;
            assert!((shifted - shifted.round()).abs() < 1e-12, "{p:?}");
        }
    }
    let chart = b.build(&mesh, Seed::Vertex(0), 1);
    assert_eq!(chart.vertices.len(), 25);
    for p in &chart.positions {
        for x in p {
            assert!((x - x.round()).abs() < 1e-12, "{p:?}");
        }
    }
}

#[test]
fn local_updates_equal_a_full_refinement() {
    for p in all_schemes() {
        let scheme = MeshScheme::new(p.clone()).expect("scheme");
        let mesh = shapes::quad_sphere(3).expect("sphere");
        let opts = RefineOptions::default().with_levels(3);
        let mut live = MeshRefinement::new(&scheme, &mesh, &opts).expect("refinement");
        let change = live.move_vertex(3, [0.2, 1.5, 0.4]).expect("move");
        let mut moved = mesh.vertices().to_vec();
        moved[3] = [0.2, 1.5, 0.4];
        let moved =
            PolyMesh::from_flat(moved, mesh.face_starts().to_vec(), mesh.corners().to_vec())
                .expect("moved");
        let full = refine_mesh(&scheme, &moved, &opts).expect("refine");
        assert_eq!(
            live.finest().vertices(),
            full.vertices(),
            "{}",
            p.describe()
        );
        assert!(!change.finest().is_empty());
        assert!(change.finest().len() < full.vertices().len());
    }
}

#[test]
fn local_normal_updates_are_the_normals_of_the_moved_mesh() {
    let scheme = MeshScheme::new(params(WindowKind::Even, 2, 2)).expect("scheme");
    // A vertex of the small cages reaches every refined vertex; one of the sphere does not.
    let sphere = shapes::quad_sphere(6).expect("sphere");
    for cage in [shapes::open_box(), shapes::pentagonal_prism(), sphere] {
        let opts = RefineOptions::default().with_levels(3);
        let mut live = MeshRefinement::new(&scheme, &cage, &opts).expect("refinement");
        let mut normals = super::obj::vertex_normals(live.finest());
        let mut local = super::obj::LocalNormals::new(live.finest());
        for (v, p) in [(0, [0.3, -0.2, 1.7]), (3, [2.0, 0.5, -0.4])] {
            let change = live.move_vertex(v, p).expect("move");
            let reached = local.update(live.finest(), &mut normals, change.finest());
            let all = super::obj::vertex_normals(live.finest());
            let bits = |n: &[[f64; 3]]| -> Vec<[u64; 3]> {
                n.iter().map(|q| q.map(f64::to_bits)).collect()
            };
            assert_eq!(bits(&normals), bits(&all));
            let small = cage.face_count() < 20;
            assert!(
                (small || reached.len() < all.len()) && reached.len() >= change.finest().len(),
                "{} of {}",
                reached.len(),
                all.len()
            );
        }
    }
}

#[test]
fn windings_are_made_to_agree_and_a_moebius_strip_is_refused() {
    // Two faces of the cube turned over: the mesh is the cube again, wound as its face 0.
    let cube = shapes::cube();
    let mut faces: Vec<Vec<u32>> = cube.faces().map(<[u32]>::to_vec).collect();
    faces[1].reverse();
    faces[4].reverse();
    let fixed = PolyMesh::new(cube.vertices().to_vec(), &faces).expect("fixable");
    assert_eq!(fixed.corners(), cube.corners());
    assert!(fixed.is_closed());
    // A strip of five quads closed with a half twist has no consistent winding.
    let m = 5u32;
    let rails: Vec<[f64; 3]> = (0..2 * m)
        .map(|i| {
            let t = std::f64::consts::TAU * f64::from(i % m) / f64::from(m);
            let r = if i < m { 1.0 } else { 1.5 };
            [r * t.cos(), r * t.sin(), 0.0]
        })
        .collect();
    let (a, b) = (|i: u32| i, |i: u32| m + i);
    let mut strip: Vec<Vec<u32>> = (0..m - 1)
        .map(|i| vec![a(i), a(i + 1), b(i + 1), b(i)])
        .collect();
    strip.push(vec![a(m - 1), b(0), a(0), b(m - 1)]);
    let e = PolyMesh::new(rails, &strip)
        .expect_err("Möbius")
        .to_string();
    assert!(e.contains("not orientable") && !e.contains('\n'), "{e}");
}

#[test]
fn a_face_of_a_hundred_thousand_corners_is_checked_in_one_pass() {
    // A pillow: the same 100 000-gon on both sides, a closed mesh of two faces, refused for
    // its vertices of two faces (the split would make faces of two sides).
    let n = 100_000u32;
    let ring: Vec<[f64; 3]> = (0..n)
        .map(|i| {
            let t = std::f64::consts::TAU * f64::from(i) / f64::from(n);
            [t.cos(), t.sin(), 0.0]
        })
        .collect();
    let top: Vec<u32> = (0..n).collect();
    let bottom: Vec<u32> = (0..n).rev().collect();
    let e = PolyMesh::new(ring.clone(), &[top.clone(), bottom])
        .expect_err("pillow")
        .to_string();
    assert_eq!(
        e,
        "faces 1 and 2 have the same corners: a mesh has each face once"
    );
    let mut twice = top;
    twice[n as usize - 1] = 7;
    let e = PolyMesh::new(ring, &[twice])
        .expect_err("degenerate")
        .to_string();
    assert!(
        e.contains("face 1 is degenerate: it uses vertex 8 twice"),
        "{e}"
    );
}

#[test]
fn obj_round_trip_faces_outward() {
    for mesh in mixed_meshes() {
        let mut m = mesh.clone();
        m.reverse_winding();
        assert!(orient_mesh(&mut m, false), "an inward mesh is turned");
        let mut bytes = Vec::new();
        write_mesh_obj(&mut bytes, "cage", &m).expect("write");
        let back = read_obj(bytes.as_slice()).expect("read");
        assert_eq!(back.face_count(), mesh.face_count());
        if back.is_closed() {
            let v = crate::orient::signed_volume(back.vertices(), &back.triangles());
            assert!(v > 0.0, "{v}");
        }
        // tobj numbers vertices in the order faces use them: compare face by face.
        for (fa, fb) in back.faces().zip(mesh.faces()) {
            assert_eq!(fa.len(), fb.len());
            for (&a, &b) in fa.iter().zip(fb) {
                let (p, q) = (back.vertices()[a as usize], mesh.vertices()[b as usize]);
                assert!((0..3).all(|d| (p[d] - q[d]).abs() < 1e-6), "{p:?} vs {q:?}");
            }
        }
    }
}

#[test]
fn bad_meshes_get_one_clear_line() {
    let v = shapes::cube().vertices().to_vec();
    let cases: Vec<(Vec<Vec<u32>>, &str)> = vec![
        (vec![vec![0, 1, 9]], "uses vertex 10"),
        (vec![vec![0, 1]], "at least 3"),
        (vec![vec![0, 1, 1, 2]], "degenerate"),
        (vec![vec![0, 1, 2]], "isolated"),
        (
            vec![vec![0, 1, 2], vec![1, 0, 3], vec![0, 1, 4], vec![5, 6, 7]],
            "non-manifold",
        ),
    ];
    for (faces, want) in cases {
        let e = PolyMesh::new(v.clone(), &faces)
            .expect_err("invalid")
            .to_string();
        assert!(e.contains(want) && !e.contains('\n'), "{e}");
    }
    // Two tetrahedra sharing one vertex: a non-manifold vertex.
    let mut pts = shapes::tetrahedron().vertices().to_vec();
    pts.extend([[3.0, 3.0, 3.0], [3.0, 1.0, 1.0], [1.0, 3.0, 1.0]]);
    let faces = vec![
        vec![0, 1, 2],
        vec![0, 3, 1],
        vec![0, 2, 3],
        vec![1, 3, 2],
        vec![0, 4, 5],
        vec![0, 6, 4],
        vec![0, 5, 6],
        vec![4, 6, 5],
    ];
    let e = PolyMesh::new(pts, &faces).expect_err("bow tie").to_string();
    assert!(e.contains("vertex 1") && e.contains("non-manifold"), "{e}");
    for text in [
        "",
        "v 0 0 0\nv 1 0 0\nv 0 1 0\n",
        "f 1 2 3\n",
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 5 5 5\nf 1 2 3\n",
    ] {
        let e = read_obj(text.as_bytes()).expect_err("invalid").to_string();
        assert!(!e.is_empty() && !e.contains('\n'), "{e}");
    }
}

/// An OBJ's faults are named by the file's own vertex numbers and lines, not by the order in
/// which the faces first use the vertices (which is how `tobj` numbers them).
#[test]
fn obj_messages_name_the_files_vertices_and_lines() {
    let cases = [
        // Seven numbers on a vertex line (not a colour of tobj's kinds), decimal commas, commas
        // between a face's vertices, CSV points under an OBJ name.
        (
            "v 0 0 0\nv 1 0 0 1 0 0 1\nv 0 1 0\nf 1 2 3\n",
            "line 2: a vertex has 7 numbers; OBJ takes x y z, x y z w or x y z r g b",
        ),
        (
            "v 0 0 0\nv 1,5 0 0\nv 0 1 0\nf 1 2 3\n",
            "line 2: the vertex is written with decimal commas",
        ),
        (
            "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1,2,3\n",
            "line 4: '1,2,3' is not a vertex number",
        ),
        ("x,y\n1,2\n3,4\n5,7\n", "the file holds CSV points"),
        // Vertex 1 is used first by face 2, whose corners repeat it.
        (
            "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nv 2 2 0\nf 4 2 3\nf 5 1 1\n",
            "face 2 (line 7) is degenerate: it uses vertex 1 (line 1) twice",
        ),
        // Edge 3–4 is in three faces, though the first face uses vertices 5, 4, 3.
        (
            "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nv 2 2 2\nf 5 4 3\nf 4 3 2\nf 4 3 1\n",
            "the edge between vertices 3 (line 3) and 4 (line 4) is shared by 3 faces",
        ),
        (
            // The same with the first face given twice (reversed): named as that.
            "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nv 2 2 2\nf 5 4 3\nf 3 4 5\nf 4 3 2\n",
            "faces 1 (line 6) and 2 (line 7) have the same corners",
        ),
        // Faces that leave vertex 2 out, with comments and a blank line before the vertices.
        (
            "# a cage\n\nv 0 0 0\nv 9 9 9\nv 1 0 0\nv 0 1 0\nf 1 3 4\n",
            "vertex 2 (line 4) is isolated: no face uses it",
        ),
        // A degenerate face is reported before the vertex it leaves unused.
        (
            "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 2\n",
            "face 1 (line 4) is degenerate: it uses vertex 2 (line 2) twice",
        ),
        (
            "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n",
            "line 4: the face names vertex 9, but the file has 3",
        ),
        (
            "v 0 0 0\nv 1 0 0\nf 1 2 -3\nv 0 1 0\n",
            "line 3: the face names vertex -3, but only 2 come before it",
        ),
        (
            "v 0 0 0\nv 1 zero 0\nv 0 1 0\nf 1 2 3\n",
            "line 2: a vertex needs three numbers",
        ),
        (
            "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 c\n",
            "line 4: a face lists vertex numbers",
        ),
        (
            "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 100000000000000000000\n",
            "line 4: the face names a vertex number larger than any file holds",
        ),
    ];
    for (text, want) in cases {
        let e = read_obj(text.as_bytes()).expect_err(text).to_string();
        assert!(e.contains(want) && !e.contains('\n'), "{text:?}: {e}");
    }
}

/// A face continued over lines by a `\` at their ends (the OBJ format's line continuation)
/// is one face, with LF or CRLF endings, and the lines after it keep their numbers.
#[test]
fn continued_lines_make_one_statement() {
    let square = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 \\\n  3 4\n";
    for text in [square.to_owned(), square.replace('\n', "\r\n")] {
        let mesh = read_obj(text.as_bytes()).expect("a square");
        assert_eq!((mesh.vertices().len(), mesh.face_count()), (4, 1));
        assert_eq!(mesh.face(0).len(), 4);
    }
    let bad = format!("{square}v 0 0 x\n");
    let e = read_obj(bad.as_bytes())
        .expect_err("bad vertex")
        .to_string();
    assert!(e.contains("line 7"), "{e}");
}

/// `fo` (the format's old `f`) reads as a face; UTF-16 and binary files are said to be so,
/// not to have no faces.
#[test]
fn old_face_keywords_and_files_that_are_not_text() {
    let square = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nfo 1 2 3 4\n";
    let mesh = read_obj(square.as_bytes()).expect("a square");
    assert_eq!(mesh.face_count(), 1);
    let mut utf16 = vec![0xFF, 0xFE];
    for u in square.encode_utf16() {
        utf16.extend_from_slice(&u.to_le_bytes());
    }
    let e = read_obj(utf16.as_slice()).expect_err("utf-16").to_string();
    assert!(e.contains("UTF-16"), "{e}");
    let e = read_obj(&b"\x7fELF\x02\x01\x00\x00v 1 2 3"[..])
        .expect_err("binary")
        .to_string();
    assert!(e.contains("NUL bytes"), "{e}");
}

/// A face given twice on a closed mesh (a duplicate left in place) is named as that, not as
/// the edges it shares three times.
#[test]
fn a_face_given_twice_on_a_closed_mesh_is_named() {
    let cube = super::shapes::cube();
    let mut faces: Vec<Vec<u32>> = (0..cube.face_count())
        .map(|f| cube.face(f).to_vec())
        .collect();
    faces.push(faces[2].clone());
    let e = PolyMesh::new(cube.vertices().to_vec(), &faces)
        .expect_err("duplicate")
        .to_string();
    assert_eq!(
        e,
        "faces 3 and 7 have the same corners: a mesh has each face once"
    );
}

/// A cube written as six faces with vertices of their own, in one object (as flat-shaded and
/// UV-split exports and converted STL files write it), is the cube: 8 vertices, closed, Euler
/// characteristic 2, as when each face is a group of its own; `-0` and `0` are one place.
#[test]
fn faces_with_vertices_of_their_own_are_joined_where_they_coincide() {
    let corners = |x: i32, y: i32, z: i32| {
        let c = |v: i32| if v == 0 { "-0.0" } else { "1" };
        format!("v {} {} {}\n", c(x), c(y), c(z))
    };
    let quads = [
        [(0, 0, 0), (0, 1, 0), (1, 1, 0), (1, 0, 0)],
        [(0, 0, 1), (1, 0, 1), (1, 1, 1), (0, 1, 1)],
        [(0, 0, 0), (1, 0, 0), (1, 0, 1), (0, 0, 1)],
        [(0, 1, 0), (0, 1, 1), (1, 1, 1), (1, 1, 0)],
        [(0, 0, 0), (0, 0, 1), (0, 1, 1), (0, 1, 0)],
        [(1, 0, 0), (1, 1, 0), (1, 1, 1), (1, 0, 1)],
    ];
    for grouped in [false, true] {
        let mut text = String::from("o soup\n");
        for (k, q) in quads.iter().enumerate() {
            if grouped {
                text += &format!("g face{k}\n");
            }
            for &(x, y, z) in q {
                text += &corners(x, y, z);
            }
            let b = 4 * k + 1;
            text += &format!("f {} {} {} {}\n", b, b + 1, b + 2, b + 3);
        }
        let mesh = read_obj(text.as_bytes()).expect("cube");
        assert_eq!(
            (mesh.vertices().len(), mesh.face_count()),
            (8, 6),
            "grouped {grouped}"
        );
        assert!(mesh.is_closed());
        let edges = mesh.corner_count() / 2;
        assert_eq!(8 - edges as i64 + 6, 2);
    }
}

/// Objects of one file are joined where their vertices coincide: two triangles written as two
/// objects with their own vertex lines make one mesh of four vertices, not two unused ones.
#[test]
fn objects_joined_at_coincident_vertices_are_not_isolated() {
    let text = "o a\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\no b\nv 1 0 0\nv 0 1 0\nv 1 1 0\nf 4 6 5\n";
    let mesh = read_obj(text.as_bytes()).expect("two objects, one mesh");
    assert_eq!((mesh.vertices().len(), mesh.face_count()), (4, 2));
    assert_eq!(mesh.edge_count(), 5, "the diagonal is shared");
    // An unused vertex beside them is still named.
    let lonely = format!("{text}v 7 7 7\n");
    let e = read_obj(lonely.as_bytes())
        .expect_err("isolated")
        .to_string();
    assert!(e.contains("vertex 7 (line 11) is isolated"), "{e}");
}

/// The cube written with its vertices in any order, among comment lines, with one face made
/// degenerate or one vertex left unused: the message names that vertex and face by the file's
/// numbers and lines.
#[test]
fn obj_messages_follow_any_vertex_order() {
    let cube = shapes::cube();
    let mut rng = Rng::new(7);
    for case in 0..200 {
        // order[k]: the cube vertex written as file vertex k.
        let mut order: Vec<usize> = (0..8).collect();
        for i in (1..8).rev() {
            order.swap(i, rng.below(i + 1));
        }
        let mut at = [0; 8];
        for (k, &v) in order.iter().enumerate() {
            at[v] = k;
        }
        let mut text = String::new();
        let mut line = 0;
        let mut push = |text: &mut String, s: String| {
            text.push_str(&s);
            text.push('\n');
            line += 1;
            line
        };
        let mut vertex_line = [0; 9];
        for (k, &v) in order.iter().enumerate() {
            if rng.below(3) == 0 {
                push(&mut text, "# note".to_owned());
            }
            let p = cube.vertices()[v];
            vertex_line[k] = push(&mut text, format!("v {} {} {}", p[0], p[1], p[2]));
        }
        let unused = case % 2 == 1;
        if unused {
            vertex_line[8] = push(&mut text, "v 5 5 5".to_owned());
        }
        let (bad_face, bad_corner) = (rng.below(6), rng.below(4));
        let mut repeated = 0;
        let mut face_line = 0;
        for (f, face) in cube.faces().enumerate() {
            let mut ids: Vec<usize> = face.iter().map(|&v| at[v as usize] + 1).collect();
            if !unused && f == bad_face {
                let next = (bad_corner + 1) % 4;
                ids[next] = ids[bad_corner];
                repeated = ids[bad_corner];
            }
            let words: Vec<String> = ids.iter().map(ToString::to_string).collect();
            let l = push(&mut text, format!("f {}", words.join(" ")));
            if f == bad_face {
                face_line = l;
            }
        }
        let e = read_obj(text.as_bytes()).expect_err("invalid").to_string();
        let want = if unused {
            format!("vertex 9 (line {}) is isolated", vertex_line[8])
        } else {
            format!(
                "face {} (line {face_line}) is degenerate: it uses vertex {repeated} (line {}) twice",
                bad_face + 1,
                vertex_line[repeated - 1]
            )
        };
        assert!(e.contains(&want), "{text}\n{e}\nwanted {want}");
    }
}

/// Doo–Sabin's rule: new `(f, v_i)` = `Σ_j α_{j−i} v_j`, `α_0 = 1/4 + 5/(4n)`,
/// `α_k = (3 + 2 cos(2πk/n)) / (4n)`.
fn doo_sabin(mesh: &PolyMesh) -> PolyMesh {
    let p = mesh.vertices();
    let mut out = Vec::with_capacity(mesh.corner_count());
    for face in mesh.faces() {
        let n = face.len();
        for i in 0..n {
            let mut q = [0.0; 3];
            for (j, &v) in face.iter().enumerate() {
                let k = (j + n - i) % n;
                let a = if k == 0 {
                    0.25 + 5.0 / (4.0 * n as f64)
                } else {
                    (3.0 + 2.0 * (std::f64::consts::TAU * k as f64 / n as f64).cos())
                        / (4.0 * n as f64)
                };
                for d in 0..3 {
                    q[d] += a * p[v as usize][d];
                }
            }
            out.push(q);
        }
    }
    topology::split(mesh, out).expect("split")
}

/// Catmull–Clark on a closed mesh: face points, edge points, vertex points
/// `(F + 2R + (k − 3) P) / k`, and one quad per face corner.
fn catmull_clark(mesh: &PolyMesh) -> PolyMesh {
    let p = mesh.vertices();
    let conn = mesh.connectivity();
    let nv = p.len();
    let nf = mesh.face_count();
    let mut points: Vec<[f64; 3]> = p.to_vec();
    let face_pts: Vec<[f64; 3]> = (0..nf).map(|f| mesh.face_centroid(f)).collect();
    points.extend(&face_pts);
    let mut edge_id = vec![u32::MAX; mesh.corner_count()];
    for c in 0..mesh.corner_count() as u32 {
        let t = conn.twin[c as usize];
        if c < t {
            let (a, b) = (mesh.vertex_of(c), mesh.vertex_of(mesh.next(c)));
            let (f, g) = (conn.face_of[c as usize], conn.face_of[t as usize]);
            let mut q = [0.0; 3];
            for d in 0..3 {
                q[d] = 0.25
                    * (p[a as usize][d]
                        + p[b as usize][d]
                        + face_pts[f as usize][d]
                        + face_pts[g as usize][d]);
            }
            edge_id[c as usize] = points.len() as u32;
            edge_id[t as usize] = points.len() as u32;
            points.push(q);
        }
    }
    let mut fan = Vec::new();
    for v in 0..nv as u32 {
        mesh.fan(v, &mut fan);
        let k = fan.len() as f64;
        let (mut fsum, mut rsum) = ([0.0; 3], [0.0; 3]);
        for &h in &fan {
            let f = conn.face_of[h as usize] as usize;
            let w = mesh.vertex_of(mesh.next(h)) as usize;
            for d in 0..3 {
                fsum[d] += face_pts[f][d] / k;
                rsum[d] += 0.5 * (p[v as usize][d] + p[w][d]) / k;
            }
        }
        for d in 0..3 {
            points[v as usize][d] = (fsum[d] + 2.0 * rsum[d] + (k - 3.0) * p[v as usize][d]) / k;
        }
    }
    let mut faces = Vec::new();
    for f in 0..nf {
        for c in mesh.face_range(f) {
            let c = c as u32;
            faces.push(vec![
                mesh.vertex_of(c),
                edge_id[c as usize],
                (nv + f) as u32,
                edge_id[mesh.prev(c) as usize],
            ]);
        }
    }
    PolyMesh::new(points, &faces).expect("catmull-clark mesh")
}

fn rms_radial_error(mesh: &PolyMesh) -> f64 {
    let v = mesh.vertices();
    let sum: f64 = v
        .iter()
        .map(|q| ((q[0] * q[0] + q[1] * q[1] + q[2] * q[2]).sqrt() - 1.0).powi(2))
        .sum();
    (sum / v.len() as f64).sqrt()
}

/// Box–Muller from the crate's generator.
fn gaussian(rng: &mut Rng) -> f64 {
    let u = 0.5 * (rng.signed() + 1.0) + 1e-12;
    let v = 0.5 * (rng.signed() + 1.0);
    (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos()
}

#[test]
fn robust_fits_denoise_the_sphere_better_than_classic_schemes() {
    let clean = shapes::quad_sphere(6).expect("sphere");
    let mut rng = Rng::new(11);
    let mut noisy: Vec<[f64; 3]> = clean
        .vertices()
        .iter()
        .map(|q| q.map(|x| x * (1.0 + 0.03 * gaussian(&mut rng))))
        .collect();
    for k in 0..6 {
        let i = (k * 37) % noisy.len();
        noisy[i] = noisy[i].map(|x| 1.6 * x);
    }
    let noisy = PolyMesh::from_flat(
        noisy,
        clean.face_starts().to_vec(),
        clean.corners().to_vec(),
    )
    .expect("noisy sphere");
    let levels = 3;
    let mut p = params(WindowKind::Even, 2, 2);
    p.curve.robust = Robust::Bisquare;
    p.curve.robust_levels = levels;
    let scheme = MeshScheme::new(p).expect("scheme");
    let wls = refine_mesh(
        &scheme,
        &noisy,
        &RefineOptions::default().with_levels(levels),
    )
    .expect("refine");
    let (mut ds, mut cc) = (noisy.clone(), noisy.clone());
    for _ in 0..levels {
        ds = doo_sabin(&ds);
        cc = catmull_clark(&cc);
    }
    let (e_wls, e_ds, e_cc) = (
        rms_radial_error(&wls),
        rms_radial_error(&ds),
        rms_radial_error(&cc),
    );
    assert!(
        e_wls < e_ds && e_wls < e_cc,
        "WLS {e_wls}, Doo–Sabin {e_ds}, Catmull–Clark {e_cc}"
    );
}

#[test]
fn refinements_are_the_same_bits_in_every_run_whatever_thread_fits_a_shape_first() {
    // Inverse-distance weights over vertex rings: the charts of one shape (the cube's corners,
    // rotated) give stencils that differ in the last bits, so a shape must be fitted from the
    // same chart in every run.
    // Both the general path (odd ν = 1) and the fast path of regular quads (even ν = 2).
    let mut odd = params(WindowKind::Odd, 1, 1);
    odd.curve.weight = Weight::Inverse { power: 1.0 };
    let mut even = params(WindowKind::Even, 2, 2);
    even.curve.weight = Weight::Inverse { power: 1.0 };
    let opts = RefineOptions::default().with_levels(3);
    let bits = |m: &PolyMesh| -> Vec<[u64; 3]> {
        m.vertices().iter().map(|q| q.map(f64::to_bits)).collect()
    };
    for (p, cage) in [
        (&odd, shapes::cube()),
        (&odd, shapes::pentagonal_prism()),
        (&even, shapes::cube()),
        (&even, shapes::pentagonal_prism()),
        (&even, shapes::quad_sphere(3).expect("sphere")),
    ] {
        let first = refine_mesh(&MeshScheme::new(p.clone()).expect("scheme"), &cage, &opts)
            .expect("refine");
        for _ in 0..12 {
            let again = refine_mesh(&MeshScheme::new(p.clone()).expect("scheme"), &cage, &opts)
                .expect("refine");
            assert_eq!(bits(&again), bits(&first));
        }
    }
}

mod properties {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]

        #[test]
        fn obj_reader_never_panics(bytes in proptest::collection::vec(any::<u8>(), 0..400)) {
            if let Err(e) = read_obj(bytes.as_slice()) {
                let msg = e.to_string();
                prop_assert!(!msg.is_empty() && !msg.contains('\n'), "{}", msg);
            }
        }

        #[test]
        fn obj_like_text_never_panics(lines in proptest::collection::vec(
            prop_oneof![
                (-3.0f64..3.0, -3.0f64..3.0, -3.0f64..3.0).prop_map(|(x, y, z)| format!("v {x} {y} {z}")),
                proptest::collection::vec(-2i64..9, 0..6).prop_map(|f| {
                    let ids: Vec<String> = f.iter().map(|i| i.to_string()).collect();
                    format!("f {}", ids.join(" "))
                }),
                Just("o part".to_owned()),
                Just("vn 0 0 1".to_owned()),
                // What the reader now looks at before tobj: texture coordinates, faces naming
                // them, a byte-order mark, bytes that are not UTF-8.
                Just("vt 0 0".to_owned()),
                proptest::collection::vec((1i64..6, -2i64..4), 0..5).prop_map(|f| {
                    let ids: Vec<String> = f.iter().map(|(v, t)| format!("{v}/{t}")).collect();
                    format!("f {}", ids.join(" "))
                }),
                Just("\u{feff}v 0 0 0".to_owned()),
                Just("# caf\u{e9} \u{fffd}".to_owned()),
            ],
            0..24,
        )) {
            let text = lines.join("\n");
            match read_obj(text.as_bytes()) {
                Ok(m) => {
                    let scheme = MeshScheme::new(params(WindowKind::Even, 2, 2)).expect("scheme");
                    let _ = refine_mesh(&scheme, &m, &RefineOptions::default().with_levels(1));
                }
                Err(e) => {
                    let msg = e.to_string();
                    prop_assert!(!msg.is_empty() && !msg.contains('\n'), "{}", msg);
                }
            }
        }

        /// A grid of quads written with its vertices in any order: the mesh numbers them as the
        /// file writes them.
        #[test]
        fn obj_vertices_come_back_in_the_files_order(
            (rows, cols, order) in (2usize..6, 2usize..6).prop_flat_map(|(r, c)| {
                (Just(r), Just(c), Just((0..r * c).collect::<Vec<usize>>()).prop_shuffle())
            }),
        ) {
            // File line k writes grid vertex order[k].
            let mut line_of = vec![0; rows * cols];
            let mut text = String::new();
            for (k, &g) in order.iter().enumerate() {
                line_of[g] = k + 1;
                text += &format!("v {} {} {}\n", g / cols, g % cols, (g * g) % 7);
            }
            for r in 0..rows - 1 {
                for c in 0..cols - 1 {
                    let at = |r: usize, c: usize| line_of[r * cols + c];
                    text += &format!("f {} {} {} {}\n", at(r, c), at(r + 1, c), at(r + 1, c + 1), at(r, c + 1));
                }
            }
            let mesh = read_obj(text.as_bytes()).expect("a grid");
            let written: Vec<[f64; 3]> = order
                .iter()
                .map(|&g| [(g / cols) as f64, (g % cols) as f64, ((g * g) % 7) as f64])
                .collect();
            prop_assert_eq!(mesh.vertices(), written.as_slice());
        }

        #[test]
        fn mesh_validator_never_panics(
            n in 0usize..10,
            faces in proptest::collection::vec(proptest::collection::vec(0u32..12, 0..7), 0..10),
        ) {
            let v: Vec<[f64; 3]> = (0..n).map(|i| [i as f64, (i * i) as f64, 1.0]).collect();
            match PolyMesh::new(v, &faces) {
                Ok(m) => {
                    for p in [params(WindowKind::Even, 2, 2), params(WindowKind::Odd, 1, 2)] {
                        let scheme = MeshScheme::new(p).expect("scheme");
                        let _ = refine_mesh(&scheme, &m, &RefineOptions::default().with_levels(2));
                    }
                }
                Err(e) => {
                    let msg = e.to_string();
                    prop_assert!(!msg.is_empty() && !msg.contains('\n'), "{}", msg);
                }
            }
        }
    }
}

/// An OBJ of many thousand lines, formatted on the pool in blocks, has the bytes of writing its
/// lines one by one, and a non-finite vertex deep in it is named as before.
#[test]
fn long_mesh_objs_are_written_line_by_line() {
    let scheme = MeshScheme::new(SurfaceParams::default()).expect("scheme");
    let opts = RefineOptions::default().with_levels(5);
    let mut mesh = refine_mesh(&scheme, &shapes::pentagonal_prism(), &opts).expect("refine");
    assert!(mesh.vertices().len() > 7000, "{}", mesh.vertices().len());
    let mut want = String::from("o m\n");
    for p in mesh.vertices() {
        want += &format!("v {} {} {}\n", p[0], p[1], p[2]);
    }
    for n in super::obj::vertex_normals(&mesh) {
        want += &format!("vn {} {} {}\n", n[0], n[1], n[2]);
    }
    for face in mesh.faces() {
        want += "f";
        for &v in face {
            want += &format!(" {0}//{0}", v + 1);
        }
        want += "\n";
    }
    let mut got = Vec::new();
    write_mesh_obj(&mut got, "m", &mesh).expect("write");
    assert!(got == want.as_bytes(), "the OBJ differs from its lines");
    mesh.vertices_mut()[6500][1] = f64::NAN;
    let err = write_mesh_obj(&mut Vec::new(), "m", &mesh).expect_err("NaN");
    assert_eq!(err.to_string(), "vertex 6501 is not finite");
}

/// Every edge once, in the order of the faces first naming it: as a set search over the faces
/// finds them, on closed meshes, a boundary and the refined levels of both.
#[test]
fn edges_are_each_face_edge_once_in_face_order() {
    let scheme = MeshScheme::new(all_schemes().remove(0)).expect("scheme");
    for mesh in [
        shapes::cube(),
        shapes::open_box(),
        shapes::pentagonal_prism(),
    ] {
        let fine =
            refine_mesh(&scheme, &mesh, &RefineOptions::default().with_levels(2)).expect("refine");
        for m in [&mesh, &fine] {
            let mut seen = std::collections::HashSet::new();
            let mut want = Vec::new();
            for f in m.faces() {
                for (k, &a) in f.iter().enumerate() {
                    let b = f[(k + 1) % f.len()];
                    if seen.insert([a.min(b), a.max(b)]) {
                        want.push([a, b]);
                    }
                }
            }
            assert_eq!(m.edges(), want);
            assert_eq!(m.edges().len(), m.edge_count());
        }
    }
}

/// A face of more sides, or a vertex of more faces, than a mesh refines with is refused with
/// its number, before any work; at the limit both refine.
#[test]
fn huge_faces_and_vertices_are_refused_by_number() {
    use super::refine::MAX_NEIGHBOURHOOD;
    let scheme = MeshScheme::new(all_schemes().remove(0)).expect("scheme");
    let opts = RefineOptions::default().with_levels(1);
    let ring = |n: usize| -> Vec<[f64; 3]> {
        (0..n)
            .map(|i| {
                let t = std::f64::consts::TAU * i as f64 / n as f64;
                [t.cos(), t.sin(), 0.0]
            })
            .collect()
    };
    for n in [MAX_NEIGHBOURHOOD, MAX_NEIGHBOURHOOD + 1] {
        let ngon = PolyMesh::new(ring(n), &[(0..n as u32).collect()]).expect("n-gon");
        let mut vertices = vec![[0.0, 0.0, 1.0]];
        vertices.extend(ring(n));
        let faces: Vec<Vec<u32>> = (0..n as u32)
            .map(|i| vec![0, i + 1, (i + 1) % n as u32 + 1])
            .collect();
        let fan = PolyMesh::new(vertices, &faces).expect("fan");
        for (mesh, needle) in [(&ngon, "face 1 has"), (&fan, "vertex 1 is a corner of")] {
            let r = refine_mesh(&scheme, mesh, &opts);
            if n > MAX_NEIGHBOURHOOD {
                let e = r.expect_err("too large").to_string();
                assert!(e.contains(needle) && e.contains("more than the 256"), "{e}");
            } else {
                assert!(r.is_ok(), "{needle} at the limit: {r:?}");
            }
        }
    }
}

/// The mask and the analysis about an N-gon refuse a ν whose neighbourhood would take minutes,
/// with the limit in the message; refining takes it.
#[test]
fn mesh_masks_and_analyses_refuse_wide_windows() {
    use super::analysis::{MAX_ANALYSIS_NU, ngon_mask};
    let params = SurfaceParams {
        curve: SchemeParams::default()
            .with_window(WindowKind::Odd)
            .with_nu(MAX_ANALYSIS_NU + 1),
        ..SurfaceParams::default()
    };
    let scheme = MeshScheme::new(params).expect("scheme");
    for e in [
        ngon_mask(&scheme, 5, 0).map(|_| ()),
        analyze_ngon(&scheme, 5, 0).map(|_| ()),
    ] {
        let e = e.expect_err("too wide").to_string();
        assert!(e.contains("ν ≤ 4") && e.contains("got 5"), "{e}");
    }
    let cube = shapes::cube();
    refine_mesh(&scheme, &cube, &RefineOptions::default().with_levels(1)).expect("refines");
    // A matrix too large for its eigenvalues is refused before any stencil is fitted: the
    // 2ν × 2ν vertices of each of 32 quarter planes at ν = 4 are 2048 rows.
    for window in [WindowKind::Odd, WindowKind::Even] {
        let params = SurfaceParams {
            curve: SchemeParams::default().with_window(window).with_nu(4),
            ..SurfaceParams::default()
        };
        let scheme = MeshScheme::new(params).expect("scheme");
        let e = analyze_ngon(&scheme, 32, 0)
            .expect_err("too large")
            .to_string();
        assert!(e.contains("more than 1024 rows"), "{e}");
        assert_eq!(scheme.cached_shapes(), 0, "{window:?}");
    }
}

/// What `tobj` passes over or cannot place: a byte-order mark (its first vertex kept), a face
/// of two vertices, a texture coordinate or normal that is not there, bytes that are not UTF-8 in a vertex
/// (its line named) and in a comment (harmless).
#[test]
fn obj_faults_tobj_misses_are_named_by_line() {
    let tri = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n";
    let read = |bytes: &[u8]| read_obj(bytes).map_err(|e| e.to_string());
    let bom = [b"\xEF\xBB\xBF".as_slice(), tri.as_bytes()].concat();
    assert_eq!(read(&bom).expect("BOM").vertices().len(), 3);
    let latin1 = [b"# caf\xE9\n".as_slice(), tri.as_bytes()].concat();
    assert_eq!(read(&latin1).expect("comment").vertices().len(), 3);
    for (text, want) in [
        (
            b"v 0 0 0\nv 1 0 0\nf 1 2\n".as_slice(),
            "line 3: a face needs at least three vertices, this one has 2",
        ),
        (
            b"v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nf 1/5 2/5 3/5\n",
            "line 5: the face names texture coordinate 5, but only 1 comes before it",
        ),
        // tobj said only "face normal index out of bounds".
        (
            b"v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 0 1\nf 1//1 2//1 3//7\n",
            "line 5: the face names normal 7, but only 1 comes before it",
        ),
        (
            b"v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nf 1/1/1 2/1/1 3/1/1\n",
            "line 5: the face names normal 1, but none come before it",
        ),
        (
            b"v 0 0 0\nv 1 \xFF 0\nv 0 1 0\nf 1 2 3\n",
            "line 2: a vertex needs three numbers",
        ),
        (
            b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\nf 1 2\n",
            "line 5: a face needs at least three vertices",
        ),
    ] {
        let e = read(text).expect_err("refused");
        assert!(e.contains(want), "{e}");
    }
}

/// Vertex normals do not depend on the mesh's scale, across the range of `f64`: the cube's
/// normals at 1e±80 to 1e±300 are its normals at 1 (they collapsed to +z, or came out
/// shorter than one, where the squares overflowed or lost their digits).
#[test]
fn vertex_normals_hold_at_extreme_scales() {
    let scheme = MeshScheme::new(all_schemes().remove(0)).expect("scheme");
    let fine = refine_mesh(
        &scheme,
        &shapes::cube(),
        &RefineOptions::default().with_levels(1),
    )
    .expect("refine");
    let want = super::obj::vertex_normals(&fine);
    for scale in [
        1e-300, 1e-200, 1e-160, 1e-120, 1e-80, 1e80, 1e120, 1e160, 1e200, 1e300,
    ] {
        let (vertices, starts, corners) = fine.clone().into_parts();
        let faces: Vec<Vec<u32>> = starts
            .windows(2)
            .map(|w| corners[w[0] as usize..w[1] as usize].to_vec())
            .collect();
        let scaled = PolyMesh::new(
            vertices.iter().map(|p| p.map(|x| x * scale)).collect(),
            &faces,
        )
        .expect("mesh");
        let got = super::obj::vertex_normals(&scaled);
        for (a, b) in got.iter().zip(&want) {
            assert!(
                (0..3).all(|d| (a[d] - b[d]).abs() < 1e-12),
                "scale {scale:e}: {a:?} against {b:?}"
            );
        }
        // A moved vertex's normals, updated in place, are those of the moved mesh, bit for bit.
        let mut moved = scaled.clone();
        let p = moved.vertices()[3];
        moved
            .set_vertex(3, [p[0] * 1.25, p[1], p[2]])
            .expect("move");
        let mut normals = got.clone();
        super::obj::LocalNormals::new(&moved).update(&moved, &mut normals, &[3]);
        let fresh = super::obj::vertex_normals(&moved);
        let bits = |v: &[[f64; 3]]| v.iter().map(|n| n.map(f64::to_bits)).collect::<Vec<_>>();
        assert_eq!(bits(&normals), bits(&fresh), "scale {scale:e}");
    }
}

#[test]
fn a_refinement_past_any_address_space_is_refused_before_it_starts() {
    let scheme = MeshScheme::new(params(WindowKind::Even, 2, 2)).expect("scheme");
    // 20 levels of the cube: 6.6e12 vertices, about 1e15 bytes (the address space is 2^47).
    let opts = RefineOptions::default()
        .with_levels(20)
        .with_max_points(u64::MAX);
    let need = super::memory::mesh_need(&shapes::cube(), 20, &scheme).total();
    assert!(need > 1 << 47, "{need}");
    for result in [
        refine_mesh(&scheme, &shapes::cube(), &opts).map(|_| ()),
        MeshRefinement::new(&scheme, &shapes::cube(), &opts).map(|_| ()),
    ] {
        match result {
            Err(SchemeError::OutOfMemory { bytes }) => assert_eq!(bytes, need),
            other => panic!("{other:?}"),
        }
    }
    // What fits is refined as before: the corners of the first level's 6 + 12 quads and 8
    // triangles.
    let opts = RefineOptions::default().with_levels(2);
    assert_eq!(
        refine_mesh(&scheme, &shapes::cube(), &opts)
            .expect("refine")
            .vertices()
            .len(),
        18 * 4 + 8 * 3
    );
}

#[test]
fn a_face_given_twice_or_a_vertex_inside_two_faces_is_refused() {
    let square = vec![
        [0.0, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [1.0, 1.0, 0.0],
        [0.0, 1.0, 0.0],
    ];
    // The same square twice, either way round: every vertex is inside two faces.
    for second in [vec![0, 1, 2, 3], vec![3, 2, 1, 0]] {
        let err = PolyMesh::new(square.clone(), &[vec![0, 1, 2, 3], second]).expect_err("twice");
        assert_eq!(
            err.to_string(),
            "faces 1 and 2 have the same corners: a mesh has each face once"
        );
    }
    // The cube with its first edge split by a vertex: a pentagon and a pentagon meet there.
    let cube = shapes::cube();
    let mut vertices = cube.vertices().to_vec();
    let (a, b) = (cube.face(0)[0], cube.face(0)[1]);
    vertices.push(std::array::from_fn(|d| {
        (vertices[a as usize][d] + vertices[b as usize][d]) / 2.0
    }));
    let mut faces: Vec<Vec<u32>> = cube.faces().map(<[u32]>::to_vec).collect();
    for face in &mut faces {
        let n = face.len();
        if let Some(k) = (0..n).find(|&k| {
            let (p, q) = (face[k], face[(k + 1) % n]);
            (p, q) == (a, b) || (p, q) == (b, a)
        }) {
            face.insert(k + 1, 8);
        }
    }
    let err = PolyMesh::new(vertices, &faces)
        .expect_err("split edge")
        .to_string();
    assert!(
        err.starts_with("vertex 9 is inside the mesh with only two faces about it (faces "),
        "{err}"
    );
    // A boundary vertex of two faces (an open strip's middle) is fine.
    let strip = PolyMesh::new(
        (0..6)
            .map(|i| [(i / 2) as f64, (i % 2) as f64, 0.0])
            .collect(),
        &[vec![0, 2, 3, 1], vec![2, 4, 5, 3]],
    );
    assert!(strip.is_ok(), "{strip:?}");
}

#[test]
fn an_obj_past_the_neighbourhood_limit_is_refused_by_its_own_numbers() {
    // A fan of 300 triangles about its last vertex: `tobj` numbers vertices in the order the
    // faces first use them, so the apex is its 3rd; the message names the file's 301st.
    let n = 300;
    let mut obj = String::new();
    for i in 0..n {
        let t = std::f64::consts::TAU * i as f64 / n as f64;
        obj += &format!("v {} {} 0\n", t.cos(), t.sin());
    }
    obj += "v 0 0 0.2\n";
    for i in 0..n {
        obj += &format!("f {} {} {}\n", i + 1, (i + 1) % n + 1, n + 1);
    }
    let e = read_obj(obj.as_bytes()).expect_err("fan").to_string();
    assert!(
        e.starts_with("vertex 301 (line 301) is a corner of 300 faces, more than the 256"),
        "{e}"
    );
}

/// Each connected piece is oriented on its own: side by side both outward, a cavity inward,
/// a bumpy sheet up.
#[test]
fn pieces_are_oriented_each_on_its_own() {
    let cube = shapes::cube();
    // Two pieces of one mesh: `b` scaled by `scale` and moved by `shift`, wound backwards if
    // `reversed`.
    let two = |scale: f64, shift: f64, reversed: bool| -> PolyMesh {
        let mut vertices = cube.vertices().to_vec();
        vertices.extend(
            cube.vertices()
                .iter()
                .map(|p| [p[0] * scale + shift, p[1] * scale, p[2] * scale]),
        );
        let mut faces: Vec<Vec<u32>> = cube.faces().map(<[u32]>::to_vec).collect();
        for face in cube.faces() {
            let mut f: Vec<u32> = face.iter().map(|&v| v + 8).collect();
            if reversed {
                f.reverse();
            }
            faces.push(f);
        }
        PolyMesh::new(vertices, &faces).expect("two cubes")
    };
    // The signed volume of the faces on vertices `range` (a closed piece's, by the divergence
    // theorem: positive when it faces outward).
    let volume = |m: &PolyMesh, range: std::ops::Range<u32>| -> f64 {
        let p = |v: u32| m.vertices()[v as usize];
        m.faces()
            .filter(|f| range.contains(&f[0]))
            .flat_map(|f| (1..f.len() - 1).map(move |k| (f[0], f[k], f[k + 1])))
            .map(|(a, b, c)| {
                let (a, b, c) = (p(a), p(b), p(c));
                (a[0] * (b[1] * c[2] - b[2] * c[1]) - a[1] * (b[0] * c[2] - b[2] * c[0])
                    + a[2] * (b[0] * c[1] - b[1] * c[0]))
                    / 6.0
            })
            .sum()
    };
    for (scale, shift, reversed, want) in [
        // Side by side, the second wound backwards: both outward (total volume 0 before).
        (1.0, 5.0, true, [8.0, 8.0]),
        (0.25, 5.0, true, [8.0, 0.125]),
        // A cavity, given outward or inward: it faces into the shell.
        (0.5, 0.0, false, [8.0, -1.0]),
        (0.5, 0.0, true, [8.0, -1.0]),
    ] {
        for flip in [false, true] {
            let mut m = two(scale, shift, reversed);
            orient_mesh(&mut m, flip);
            let sign = if flip { -1.0 } else { 1.0 };
            let got = [volume(&m, 0..8), volume(&m, 8..16)];
            for (g, w) in got.iter().zip(want) {
                assert!(
                    (g - sign * w).abs() < 1e-12,
                    "{scale} {shift} {reversed} {flip}: {got:?}"
                );
            }
        }
    }
    // A sheet with bumps of 1/400 of its size faces up, either way it is given.
    let n = 5;
    let points: Vec<[f64; 3]> = (0..n * n)
        .map(|i| {
            let (x, y) = ((i / n) as f64, (i % n) as f64);
            [x, y, 0.01 * x.sin() * y.cos()]
        })
        .collect();
    for turn in [false, true] {
        let mut sheet = shapes::grid_mesh(n, n, points.clone(), false, false).expect("sheet");
        if turn {
            sheet.reverse_winding();
        }
        orient_mesh(&mut sheet, false);
        let z: f64 = super::obj::vertex_normals(&sheet)
            .iter()
            .map(|v| v[2])
            .sum();
        assert!(z > 0.9 * (n * n) as f64, "{turn}: {z}");
    }
    // An open box faces outward: its normals point away from its centre.
    let mut open = shapes::open_box();
    open.reverse_winding();
    orient_mesh(&mut open, false);
    let centre: [f64; 3] = std::array::from_fn(|d| {
        open.vertices().iter().map(|p| p[d]).sum::<f64>() / open.vertices().len() as f64
    });
    for (p, v) in open
        .vertices()
        .iter()
        .zip(super::obj::vertex_normals(&open))
    {
        let out: f64 = (0..3).map(|d| (p[d] - centre[d]) * v[d]).sum();
        assert!(out > 0.0, "{p:?} {v:?}");
    }
    // A closed cube beside that open box, both wound backwards, in one open mesh: the cube
    // is told closed from its edges and faces outward, the box too.
    let box_base = cube.vertices().len() as u32;
    let mut vertices = cube.vertices().to_vec();
    vertices.extend(open.vertices().iter().map(|p| [p[0] + 10.0, p[1], p[2]]));
    let mut faces: Vec<Vec<u32>> = cube
        .faces()
        .map(|f| f.iter().rev().copied().collect())
        .collect();
    faces.extend(
        open.faces()
            .map(|f| f.iter().rev().map(|&v| v + box_base).collect::<Vec<u32>>()),
    );
    let mut both = PolyMesh::new(vertices, &faces).expect("cube and box");
    assert!(orient_mesh(&mut both, false));
    assert!((volume(&both, 0..box_base) - 8.0).abs() < 1e-12);
    let normals = super::obj::vertex_normals(&both);
    for (p, v) in both.vertices()[box_base as usize..]
        .iter()
        .zip(&normals[box_base as usize..])
    {
        let out: f64 = (0..3)
            .map(|d| (p[d] - centre[d] - [10.0, 0.0, 0.0][d]) * v[d])
            .sum();
        assert!(out > 0.0, "{p:?} {v:?}");
    }
}

/// Mean distance of a mesh's vertices from the origin.
fn mean_radius(mesh: &PolyMesh) -> f64 {
    let v = mesh.vertices();
    v.iter()
        .map(|p| (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt())
        .sum::<f64>()
        / v.len() as f64
}

/// Two cubes apart in one cage shrink as one cube does, and are warned of as one: each
/// neighbourhood is held against its own piece, not the whole file.
#[test]
fn windows_as_large_as_their_piece_are_named() {
    let cube = shapes::cube();
    let mut vertices = cube.vertices().to_vec();
    vertices.extend(cube.vertices().iter().map(|p| [p[0] + 10.0, p[1], p[2]]));
    let mut faces: Vec<Vec<u32>> = (0..cube.face_count())
        .map(|f| cube.face(f).to_vec())
        .collect();
    faces.extend((0..cube.face_count()).map(|f| cube.face(f).iter().map(|v| v + 8).collect()));
    let two = PolyMesh::new(vertices, &faces).expect("two cubes");
    let w = MeshScheme::new(params(WindowKind::Even, 2, 1))
        .expect("scheme")
        .whole_cage_warning(&two)
        .expect("warned");
    assert!(
        w.starts_with(
            "12 of the cage's 12 face neighbourhoods reach the whole of their piece (the cage's 2 \
             pieces have 8 vertices each)"
        ),
        "{w}"
    );
    // A soup of the cube's triangles, each with corners of its own (as STL converters write
    // them): every piece is one face, and the warning says to weld the cage first.
    let mut soup_vertices = Vec::new();
    let mut soup_faces = Vec::new();
    for f in 0..cube.face_count() {
        let face = cube.face(f);
        for t in 1..face.len() - 1 {
            let first = soup_vertices.len() as u32;
            for &v in [face[0], face[t], face[t + 1]].iter() {
                soup_vertices.push(cube.vertices()[v as usize]);
            }
            soup_faces.push(vec![first, first + 1, first + 2]);
        }
    }
    // Nearly equal copies: exactly equal ones would be joined.
    for (i, p) in soup_vertices.iter_mut().enumerate() {
        p[0] += 1e-9 * i as f64;
    }
    let soup = PolyMesh::new(soup_vertices, &soup_faces).expect("soup");
    let w = MeshScheme::new(params(WindowKind::Odd, 1, 1))
        .expect("scheme")
        .whole_cage_warning(&soup)
        .expect("warned");
    assert_eq!(
        w,
        "every face of the cage is a piece of its own (12 faces; no two share a vertex): \
         corners are joined only where they are exactly equal, so weld the cage's nearly equal \
         vertices first; refined, each face shrinks on its own"
    );
}

#[test]
fn windows_as_large_as_the_cage_are_named_and_shrink_it() {
    // On the cube (8 vertices about the origin) a face with the faces around it, and a vertex
    // with two rings, reach every vertex; ν = 1 windows reach 4 and 7.
    let cube = shapes::cube();
    let warning = |kind, nu| {
        MeshScheme::new(params(kind, nu, 1))
            .expect("scheme")
            .whole_cage_warning(&cube)
    };
    assert_eq!(warning(WindowKind::Even, 1), None);
    assert_eq!(warning(WindowKind::Odd, 1), None);
    let even = warning(WindowKind::Even, 2).expect("warned");
    assert!(
        even.starts_with("6 of the cage's 6 face neighbourhoods reach all of its 8 vertices"),
        "{even}"
    );
    let odd = warning(WindowKind::Odd, 2).expect("warned");
    assert!(
        odd.starts_with("8 of the cage's 8 vertex neighbourhoods reach all of its 8 vertices"),
        "{odd}"
    );
    // A finer cage is local again.
    let sphere = shapes::quad_sphere(6).expect("sphere");
    assert_eq!(
        MeshScheme::new(params(WindowKind::Even, 2, 1))
            .expect("scheme")
            .whole_cage_warning(&sphere),
        None
    );
    // What the warning says: the whole-cage fit leaves a smaller surface than the local one.
    let opts = RefineOptions::default().with_levels(3);
    let radius = |nu| {
        let scheme = MeshScheme::new(params(WindowKind::Odd, nu, 1)).expect("scheme");
        mean_radius(&refine_mesh(&scheme, &cube, &opts).expect("refined"))
    };
    let (local, whole) = (radius(1), radius(2));
    assert!(whole < 0.8 * local, "ν = 2: {whole}, ν = 1: {local}");
    // On the tetrahedron a vertex and its ring are all four vertices: even ν = 1 is warned of,
    // and only a finer cage helps. A quadratic fit is not said to shrink it.
    let tetra = shapes::tetrahedron();
    let odd = MeshScheme::new(params(WindowKind::Odd, 1, 1))
        .expect("scheme")
        .whole_cage_warning(&tetra)
        .expect("warned");
    assert!(
        odd.starts_with("4 of the cage's 4 vertex neighbourhoods reach all of its 4 vertices")
            && odd.contains("(a plane fit shrinks it); only a cage of more vertices"),
        "{odd}"
    );
    let quadratic = MeshScheme::new(params(WindowKind::Even, 2, 2))
        .expect("scheme")
        .whole_cage_warning(&cube)
        .expect("warned");
    assert!(
        quadratic.contains("(it may shrink, swell or flatten); a smaller ν"),
        "{quadratic}"
    );
}

#[test]
fn folded_faces_of_coarse_cages_are_counted_and_unfold_with_levels() {
    use super::obj::{folded_warning, vertex_normals};
    let folded_faces = |m: &PolyMesh| super::obj::folded_faces(m, &vertex_normals(m));
    // The default odd plane fit folds the cube's edge faces at level 1 (12 of the 6 + 12 + 8
    // faces: the 12 edge quads) and has unfolded them by level 3.
    let cube = shapes::cube();
    let odd = MeshScheme::new(params(WindowKind::Odd, 1, 1)).expect("scheme");
    let at = |scheme: &MeshScheme, mesh: &PolyMesh, levels| {
        refine_mesh(scheme, mesh, &RefineOptions::default().with_levels(levels)).expect("refined")
    };
    let one = at(&odd, &cube, 1);
    assert_eq!(one.face_count(), 26);
    assert_eq!(folded_faces(&one), 12);
    let w = folded_warning(&one, &vertex_normals(&one)).expect("warned");
    assert!(w.starts_with("12 of the 26 faces are folded over"), "{w}");
    // The same refined cube at any scale, past where its area vectors would overflow (10^160)
    // or underflow (10^-200), folds the same faces.
    for scale in [1e160, 1e300, 1e-200, 1e-300] {
        let mut big = one.clone();
        for v in 0..big.vertices().len() {
            let p = big.vertices()[v].map(|c| c * scale);
            big.set_vertex(v, p).expect("finite");
        }
        assert_eq!(folded_faces(&big), 12, "scale {scale:e}");
    }
    assert_eq!(folded_faces(&at(&odd, &cube, 3)), 0);
    let three = at(&odd, &cube, 3);
    assert_eq!(folded_warning(&three, &vertex_normals(&three)), None);
    // The even window does not fold the cube, nor does any of them fold a finer cage.
    let even = MeshScheme::new(params(WindowKind::Even, 1, 1)).expect("scheme");
    assert_eq!(folded_faces(&at(&even, &cube, 2)), 0);
    let sphere = shapes::quad_sphere(6).expect("sphere");
    for scheme in [&odd, &even] {
        assert_eq!(folded_faces(&at(scheme, &sphere, 2)), 0);
    }
    // A triangle folded back over its neighbour across their shared edge (wound
    // consistently, so its area vector is −z where the larger one's is +z): one folded face.
    let fold = PolyMesh::new(
        vec![
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [0.2, 0.2, 0.0],
        ],
        &[vec![0, 1, 2], vec![2, 1, 3]],
    )
    .expect("mesh");
    assert_eq!(folded_faces(&fold), 1);
}

/// A cone of `n` triangles about an apex at height 1 over the unit circle, closed by its
/// `n`-gon base.
fn cone(n: usize) -> PolyMesh {
    let mut points: Vec<[f64; 3]> = (0..n)
        .map(|i| {
            let t = std::f64::consts::TAU * i as f64 / n as f64;
            [t.cos(), t.sin(), 0.0]
        })
        .collect();
    points.push([0.0, 0.0, 1.0]);
    let apex = n as u32;
    let mut faces: Vec<Vec<u32>> = (0..n as u32)
        .map(|i| vec![i, (i + 1) % apex, apex])
        .collect();
    faces.push((0..apex).rev().collect());
    PolyMesh::new(points, &faces).expect("cone")
}

/// The diagonal of the bounding box of `points`, as a user's tool measures it.
fn box_diagonal(points: &[[f64; 3]]) -> f64 {
    (0..3)
        .map(|k| {
            let lo = points.iter().map(|p| p[k]).fold(f64::INFINITY, f64::min);
            let hi = points
                .iter()
                .map(|p| p[k])
                .fold(f64::NEG_INFINITY, f64::max);
            (hi - lo) * (hi - lo)
        })
        .sum::<f64>()
        .sqrt()
}

#[test]
fn a_refined_surface_far_from_its_cages_size_is_told_in_numbers() {
    use super::obj::size_warning;
    let at = |p: &SurfaceParams, mesh: &PolyMesh, levels| {
        let scheme = MeshScheme::new(p.clone()).expect("scheme");
        refine_mesh(&scheme, mesh, &RefineOptions::default().with_levels(levels)).expect("refined")
    };
    // The odd plane fit shrinks the cube to about a quarter of its size by level 3; the even
    // one keeps most of it and says nothing.
    let cube = shapes::cube();
    let odd = params(WindowKind::Odd, 1, 1);
    let small = at(&odd, &cube, 3);
    let ratio = box_diagonal(small.vertices()) / box_diagonal(cube.vertices());
    assert!(ratio < 0.3, "{ratio}");
    let w = size_warning(&cube, &small, &odd).expect("warned");
    assert_eq!(
        w,
        format!(
            "the refined surface is {}% of the size of its cage (the diagonals of their \
             bounding boxes): this scheme shrinks it; an even window follows a cage more closely",
            (ratio * 100.0).round()
        )
    );
    let even = params(WindowKind::Even, 1, 1);
    let kept = at(&even, &cube, 3);
    assert!(box_diagonal(kept.vertices()) / box_diagonal(cube.vertices()) > 0.8);
    assert_eq!(size_warning(&cube, &kept, &even), None);
    // Degree 2 about the 40-gon base of a cone extrapolates far outside it.
    let cone = cone(40);
    let quadratic = params(WindowKind::Odd, 1, 2);
    let spike = at(&quadratic, &cone, 3);
    let grown = box_diagonal(spike.vertices()) / box_diagonal(cone.vertices());
    assert!(grown > 10.0, "{grown}");
    let w = size_warning(&cone, &spike, &quadratic).expect("warned");
    assert!(
        w.starts_with(&format!(
            "the refined surface is {} times the size of its cage",
            crate::error::number((grown * 10.0).round() / 10.0)
        )) && w.contains("degree-2 fits extrapolate about faces of many sides"),
        "{w}"
    );
    // Bisquare takes the apex, the only point above the base in its 41-point neighbourhood,
    // for an outlier: the closed cone is pressed flat.
    let mut robust = params(WindowKind::Odd, 1, 1);
    robust.curve.robust = Robust::Bisquare;
    let flat = at(&robust, &cone, 1);
    assert!(flat.vertices().iter().all(|p| p[2].abs() < 1e-12));
    let w = size_warning(&cone, &flat, &robust).expect("warned");
    assert!(
        w.starts_with("the refined surface is flat along z: it spans ")
            && w.contains("there, its cage 1: the robust fit took the only points"),
        "{w}"
    );
    // Turned 45° about x, the cone is pressed flat along its own axis all the same.
    let (c, sn) = (
        std::f64::consts::FRAC_1_SQRT_2,
        std::f64::consts::FRAC_1_SQRT_2,
    );
    let turned = PolyMesh::new(
        cone.vertices()
            .iter()
            .map(|p| [p[0], c * p[1] - sn * p[2], sn * p[1] + c * p[2]])
            .collect(),
        &(0..cone.face_count())
            .map(|f| cone.face(f).to_vec())
            .collect::<Vec<_>>(),
    )
    .expect("turned cone");
    let flat = at(&robust, &turned, 1);
    let w = size_warning(&turned, &flat, &robust).expect("warned");
    assert!(
        w.starts_with("the refined surface is flat along (0.00, ")
            && w.contains("the robust fit took the only points"),
        "{w}"
    );
    // Wider windows shrink the cube further; the hint is the smaller ν, not the other window.
    let wide = params(WindowKind::Odd, 2, 1);
    let w = size_warning(&cube, &at(&wide, &cube, 3), &wide).expect("warned");
    assert!(
        w.ends_with("this scheme shrinks it; a smaller ν follows the cage more closely"),
        "{w}"
    );
    // A fine sphere keeps its size whatever the window.
    let sphere = shapes::quad_sphere(8).expect("sphere");
    for p in [&odd, &even, &quadratic] {
        assert_eq!(size_warning(&sphere, &at(p, &sphere, 2), p), None);
    }
}

#[test]
fn a_basis_given_up_for_polynomials_is_named_in_the_warning() {
    // A tensor fit of the trigonometric basis has 9 functions; the cube's corners (3 faces,
    // 7 points) cannot determine them, so those fits fall back to polynomials.
    let cube = shapes::cube();
    let mut trig = params(WindowKind::Odd, 1, 2);
    trig.curve = trig.curve.with_basis(crate::Basis::Trig { omega: 1.0 });
    trig.fit = SurfaceFit::Tensor;
    let scheme = MeshScheme::new(trig).expect("scheme");
    refine_mesh(&scheme, &cube, &RefineOptions::default().with_levels(1)).expect("refined");
    let w = scheme.reduced_warning().expect("warned");
    assert!(
        w.ends_with("by polynomials instead of the basis asked for"),
        "{w}"
    );
    // A polynomial fit that drops its degree says only that.
    let mut poly = params(WindowKind::Odd, 1, 2);
    poly.fit = SurfaceFit::Tensor;
    let scheme = MeshScheme::new(poly).expect("scheme");
    refine_mesh(&scheme, &cube, &RefineOptions::default().with_levels(1)).expect("refined");
    let w = scheme.reduced_warning().expect("warned");
    assert!(w.ends_with("were fitted with a lower degree"), "{w}");
}

#[test]
fn obj_vertices_keep_the_files_order() {
    // The faces first use the file's vertices 1, 2, 4, then 3: the mesh still numbers them
    // as the file writes them, so per-vertex data kept beside the file stays matched.
    let text = "v 0 0 0\nv 1 0 0\nv 9 9 9\nv 0 1 0\nf 1 2 4\nf 2 3 4\n";
    let mesh = read_obj(text.as_bytes()).expect("mesh");
    assert_eq!(
        mesh.vertices(),
        &[
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [9.0, 9.0, 9.0],
            [0.0, 1.0, 0.0]
        ]
    );
    let faces: Vec<Vec<u32>> = mesh.faces().map(<[u32]>::to_vec).collect();
    assert_eq!(faces, vec![vec![0, 1, 3], vec![1, 2, 3]]);
    // The cube asset, written in its own vertex order, reads back in that order.
    let cube = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../assets/meshes/cube.obj"
    ))
    .expect("cube");
    let written: Vec<[f64; 3]> = cube
        .lines()
        .filter_map(|l| l.strip_prefix("v "))
        .map(|l| {
            let x: Vec<f64> = l
                .split_whitespace()
                .map(|t| t.parse().expect("number"))
                .collect();
            [x[0], x[1], x[2]]
        })
        .collect();
    assert_eq!(
        read_obj(cube.as_bytes()).expect("cube").vertices(),
        written.as_slice()
    );
}

/// The cube's vertex count after `L ≥ 1` levels is `24 · 4^(L − 1)` (the 24 corners, then four
/// corners per face, every face a quad or, about the cube's corners, a triangle: 96 after two
/// levels), exact as far as `u128` holds it and saturated past it, without walking billions of
/// levels.
#[test]
fn refined_vertex_counts_are_exact_up_to_u128_and_saturate_past_it() {
    let cube = shapes::cube();
    let scheme = MeshScheme::new(params(WindowKind::Even, 1, 1)).expect("scheme");
    let two = refine_mesh(&scheme, &cube, &RefineOptions::default().with_levels(2)).expect("two");
    assert_eq!(two.vertices().len(), 96);
    for levels in [1, 2, 3, 20, 31, 32, 40, 62] {
        assert_eq!(
            refine::refined_vertex_count(&cube, levels),
            24 * 4u128.pow(levels - 1),
            "{levels} levels"
        );
    }
    for levels in [63, 100, u32::MAX] {
        assert_eq!(refine::refined_vertex_count(&cube, levels), u128::MAX);
    }
    let e = refine_mesh(&scheme, &cube, &RefineOptions::default().with_levels(40))
        .expect_err("too many")
        .to_string();
    assert!(e.contains("7253554917687775048237056 points"), "{e}");
    // The most levels a count can ask for: the estimate saturates, the run is refused.
    for levels in [u32::MAX - 1, u32::MAX] {
        let need = super::memory::mesh_need(&cube, levels, &scheme);
        assert_eq!(need.total(), u128::MAX, "{levels} levels");
        let e = refine_mesh(
            &scheme,
            &cube,
            &RefineOptions::default().with_levels(levels),
        )
        .expect_err("too many");
        assert!(e.to_string().contains("more than"), "{levels} levels: {e}");
    }
}

/// Two cubes written as two objects that touch at a corner: joined there (as objects are, at
/// coincident vertices), which is not a surface, and the message says why they were joined.
#[test]
fn objects_that_only_touch_are_refused_with_the_reason_they_were_joined() {
    let cube = |name: &str, offset: f64, base: usize| {
        let mut text = format!("o {name}\n");
        for k in 0..8 {
            let (x, y, z) = ((k & 1) as f64, ((k >> 1) & 1) as f64, (k >> 2) as f64);
            text += &format!("v {} {} {}\n", x + offset, y + offset, z + offset);
        }
        for f in [
            [1, 3, 4, 2],
            [5, 6, 8, 7],
            [1, 2, 6, 5],
            [3, 7, 8, 4],
            [1, 5, 7, 3],
            [2, 4, 8, 6],
        ] {
            let f: Vec<String> = f.iter().map(|i| (i + base).to_string()).collect();
            text += &format!("f {}\n", f.join(" "));
        }
        text
    };
    let one = read_obj(cube("a", 0.0, 0).as_bytes()).expect("one cube");
    assert_eq!(one.vertices().len(), 8);
    let text = cube("a", 0.0, 0) + &cube("b", 1.0, 8);
    let e = read_obj(text.as_bytes()).expect_err("touching").to_string();
    assert!(e.contains("non-manifold at vertex 8 (line 9)"), "{e}");
    assert!(
        e.contains("vertices that coincide are joined (1 vertex here)"),
        "{e}"
    );
    // Apart, they are one mesh of two pieces.
    let apart = cube("a", 0.0, 0) + &cube("b", 2.0, 8);
    assert_eq!(
        read_obj(apart.as_bytes()).expect("apart").vertices().len(),
        16
    );
    // A closed flat square of two fans whose centres are 0.0 and -0.0 (equal numbers):
    // joined, faces `1 2 5` and `2 1 6` of the file become one face twice over.
    let flat = "v 0 0 0\nv 2 0 0\nv 2 2 0\nv 0 2 0\nv 1 1 0.0\nv 1 1 -0.0\n\
                f 1 2 5\nf 2 3 5\nf 3 4 5\nf 4 1 5\nf 2 1 6\nf 3 2 6\nf 4 3 6\nf 1 4 6\n";
    let e = read_obj(flat.as_bytes())
        .expect_err("one face twice")
        .to_string();
    assert!(
        e.contains("have the same corners")
            && e.contains(
                "vertices that coincide are joined (1 vertex here), which can make two faces of \
                 the file one"
            ),
        "{e}"
    );
}

/// A vertex's `w` (rational weight) and colour are not part of a polygon mesh's positions:
/// the cube reads the same with them, whichever vertices carry a colour.
#[test]
fn vertex_weights_and_colours_are_ignored() {
    let cube = shapes::cube();
    let mut plain = Vec::new();
    write_mesh_obj(&mut plain, "cube", &cube).expect("write");
    let plain = String::from_utf8(plain).expect("utf-8");
    let want = read_obj(plain.as_bytes()).expect("plain");
    let mut k = 0;
    let with = |extra: &dyn Fn(usize) -> &'static str| -> String {
        let mut out = String::new();
        let mut v = 0;
        for line in plain.lines() {
            out += line;
            if line.starts_with("v ") {
                out += extra(v);
                v += 1;
            }
            out += "\n";
        }
        out
    };
    for text in [
        with(&|_| " 0.5"),
        with(&|_| " 0"),
        with(&|v| if v % 2 == 0 { " 1 0 0" } else { "" }),
        with(&|_| " 0.25 0.5 1"),
    ] {
        let got = read_obj(text.as_bytes()).expect("read");
        assert_eq!(got.vertices(), want.vertices(), "{text}");
        assert_eq!(got.faces().count(), want.faces().count());
        k += 1;
    }
    assert_eq!(k, 4);
    // Two extra numbers, or a word, are not a weight or a colour.
    for extra in [" 1 0", " red"] {
        let text = with(&|_| extra);
        assert!(read_obj(text.as_bytes()).is_err(), "{extra}");
    }
}

/// The rotational frequency of the subdominant eigenvalue, checked against how its
/// eigenvectors turn: the null space of `S − λ₁ I` (its right singular vectors of zero
/// singular value), mapped by the turn `P` of the sectors, turns by `2πk/N` (`VᵀPV` is that
/// rotation for a pair, `±1` for a single vector). The paper's plane fit turns once, as does
/// the even ν = 2 fit with `1/d²` weights about a pentagon (with product weights taken along
/// the axes of its chart it turned twice: no C¹ limit, though Reif's conditions held); the odd
/// ν = 2 cubic Gaussian fit about a heptagon has a simple λ₁ that does not turn.
#[test]
fn the_subdominant_frequency_is_how_its_eigenvectors_turn() {
    let with = |window, nu, degree, weight| SurfaceParams {
        curve: crate::scheme::SchemeParams::default()
            .with_window(window)
            .with_nu(nu)
            .with_degree(degree)
            .with_weight(weight),
        ..SurfaceParams::default()
    };
    for (params, n, want, c1) in [
        (SurfaceParams::default(), 5, 1, true),
        (SurfaceParams::default(), 3, 1, true),
        (
            with(WindowKind::Even, 2, 2, Weight::Inverse { power: 2.0 }),
            5,
            1,
            true,
        ),
        (
            with(WindowKind::Odd, 2, 3, Weight::Gaussian { sigma: 1.0 }),
            7,
            0,
            false,
        ),
    ] {
        let scheme = MeshScheme::new(params).expect("scheme");
        let a = analyze_ngon(&scheme, n, 0).expect("analysis");
        assert_eq!(a.c1_candidate(), c1, "N = {n}");
        let lambda = a.eigenvalues[1].0;
        let dim = a.matrix.nrows();
        let m = dim / n;
        let shifted = &a.matrix - nalgebra::DMatrix::<f64>::identity(dim, dim) * lambda;
        let svd = shifted.svd(false, true);
        let vt = svd.v_t.expect("v");
        let mut order: Vec<usize> = (0..dim).collect();
        order.sort_by(|&i, &j| svd.singular_values[i].total_cmp(&svd.singular_values[j]));
        let null = order
            .iter()
            .take_while(|&&i| svd.singular_values[i] < 1e-8)
            .count();
        assert!((1..=2).contains(&null), "N = {n}: {null}");
        let basis = nalgebra::DMatrix::from_fn(dim, null, |r, c| vt[(order[c], r)]);
        // (P x) at sector s + 1 is x at sector s.
        let turned = nalgebra::DMatrix::from_fn(dim, null, |r, c| {
            let (s, rest) = (r / m, r % m);
            basis[(((s + n - 1) % n) * m + rest, c)]
        });
        let rotation = basis.transpose() * turned;
        let angle = if null == 2 {
            rotation[(1, 0)].atan2(rotation[(0, 0)]).abs()
        } else {
            rotation[(0, 0)].acos()
        };
        let k = (angle * n as f64 / std::f64::consts::TAU).round() as usize;
        assert_eq!(k, want, "N = {n}: angle {angle}");
        assert_eq!(a.subdominant_frequency(), Some(want), "N = {n}");
    }
}

/// A weight so narrow that fewer than three points of a neighbourhood count is refused, naming
/// the weight, as curves and nets refuse it: fitted by a constant instead, every new vertex of
/// a cube landed on one of its 8 corners (a surface of no area, written without an error).
/// A narrow weight that still leaves a plane's points is fitted.
#[test]
fn weights_too_narrow_for_a_plane_are_refused() {
    let cube = shapes::cube();
    let opts = RefineOptions::default().with_levels(2);
    for weight in [Weight::Gaussian { sigma: 0.01 }, Weight::Tricube { h: 0.5 }] {
        let mut p = params(WindowKind::Odd, 1, 1);
        p.curve = p.curve.with_weight(weight);
        let scheme = MeshScheme::new(p).expect("scheme");
        let e = refine_mesh(&scheme, &cube, &opts).expect_err("refused");
        let m = e.to_string();
        assert!(
            m.contains("mesh neighbourhood") && m.contains("widen the weight"),
            "{m}"
        );
        assert!(analyze_ngon(&scheme, 4, 0).is_err(), "{m}");
    }
    let mut p = params(WindowKind::Odd, 1, 1);
    p.curve = p.curve.with_weight(Weight::Tricube { h: 1.0 });
    let scheme = MeshScheme::new(p).expect("scheme");
    let fine = refine_mesh(&scheme, &cube, &opts).expect("refined");
    let mut distinct: Vec<[u64; 3]> = fine
        .vertices()
        .iter()
        .map(|v| v.map(f64::to_bits))
        .collect();
    distinct.sort_unstable();
    distinct.dedup();
    assert_eq!(distinct.len(), fine.vertices().len());
}

/// The mask and matrix about an N-gon warn of lower-degree fits only when their own stencils
/// had them: the shapes at the edge of the finite cage they are read off (fitted with a lower
/// degree for lack of points there) are no part of either. On a regular quad the matrix is
/// the grid's, whose stencils all have their 3×3 window.
#[test]
fn ngon_analyses_warn_only_of_their_own_reduced_stencils() {
    for n in [3, 4, 5, 6] {
        let scheme = MeshScheme::new(params(WindowKind::Odd, 1, 2)).expect("scheme");
        let a = analyze_ngon(&scheme, n, 0).expect("analysis");
        assert_eq!(a.reduced, 0, "{n}-gon");
        assert!(a.warnings(&scheme, 0).is_empty(), "{n}-gon");
        assert!(
            a.to_json(&scheme, 0)["warnings"]
                .as_array()
                .is_some_and(Vec::is_empty)
        );
        let m = ngon_mask(&scheme, n, 0).expect("mask");
        assert_eq!(m.reduced, 0, "{n}-gon");
        assert!(m.warnings(&scheme, 0).is_empty(), "{n}-gon");
        // The cage's edge had them, and the scheme counted those.
        assert!(scheme.reduced_stencils() > 0, "{n}-gon");
    }
}

/// A file whose lines end in a carriage return alone (classic Mac OS) reads as the same file
/// with line feeds, its messages numbering the same lines.
#[test]
fn lines_ended_by_carriage_returns_alone_are_lines() {
    let unix = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3 4\n";
    let mac = unix.replace('\n', "\r");
    let a = read_obj(unix.as_bytes()).expect("unix");
    let b = read_obj(mac.as_bytes()).expect("classic Mac OS");
    assert_eq!(a, b);
    let bad = "v 0 0 0\rv 1 0 0\rv 0 1 0\rf 1 2 2\r";
    let e = read_obj(bad.as_bytes())
        .expect_err("degenerate")
        .to_string();
    assert!(e.contains("line 4"), "{e}");
}

/// The matrix about a regular quad for wide odd windows of high degree (ν = 2, p = 4; ν = 3,
/// p = 6) has eigenvalues of high multiplicity, where the Schur iteration at its strictest
/// tolerance did not converge: they are found, and are those of polynomial reproduction
/// (2^-k, k + 1 times, for the monomials of degree k ≤ 2 the fit reproduces).
#[test]
fn regular_quads_of_wide_high_degree_windows_are_analysed() {
    for (nu, degree) in [(2, 4), (3, 6)] {
        let scheme = MeshScheme::new(params(WindowKind::Odd, nu, degree)).expect("scheme");
        let a = analyze_ngon(&scheme, 4, 0).expect("analysis");
        let e = &a.eigenvalues;
        for (i, want) in [1.0, 0.5, 0.5, 0.25, 0.25, 0.25].into_iter().enumerate() {
            assert!(
                (e[i].0 - want).abs() < 1e-9 && e[i].1.abs() < 1e-9,
                "ν = {nu}, p = {degree}: λ{i} = {:?}",
                e[i]
            );
        }
    }
}

/// Product weights `w(|x|) w(|y|)` are the paper's on grids; about a face that is not a quad
/// they were taken along axes no face defines, and inverse-distance weights put every corner
/// of a triangle at one third (each triangle of a cage collapsed to its centroid, a hexagon to
/// 6 % of its size). Those neighbourhoods take the radial weight: the product scheme equals
/// the radial one about every N-gon but the quad, where it stays the grid's (9, 3, 3, 1)/16,
/// each corner's own weight is the largest, and a tetrahedron refined once keeps triangles of
/// area.
#[test]
fn product_weights_about_faces_that_are_not_quads_are_radial() {
    let with = |combine| {
        MeshScheme::new(SurfaceParams {
            curve: crate::scheme::SchemeParams::default()
                .with_window(WindowKind::Even)
                .with_degree(0)
                .with_weight(Weight::Inverse { power: 1.0 }),
            combine,
            ..SurfaceParams::default()
        })
        .expect("scheme")
    };
    let (product, radial) = (with(Combine::Product), with(Combine::Radial));
    for n in 3..=8 {
        let p = ngon_mask(&product, n, 0).expect("mask");
        let r = ngon_mask(&radial, n, 0).expect("mask");
        let own = &p.stencils[0];
        if n == 4 {
            // Corner 0 at [0, 0, 0]; the others by their grid distance.
            let mut sorted = own.clone();
            sorted.sort_by(|a, b| b.total_cmp(a));
            for (got, want) in sorted.iter().zip([9.0, 3.0, 3.0, 1.0]) {
                assert!((got - want / 16.0).abs() < 1e-15, "{own:?}");
            }
        } else {
            assert_eq!(p.stencils, r.stencils, "N = {n}");
        }
        let corner = p
            .vertices
            .iter()
            .position(|v| *v == [0, 0, 0])
            .expect("corner 0");
        let largest = own.iter().cloned().fold(f64::MIN, f64::max);
        assert_eq!(own[corner], largest, "N = {n}: {own:?}");
        assert!(own[corner] > 0.2, "N = {n}: {own:?}");
    }
    let fine = refine_mesh(
        &product,
        &shapes::tetrahedron(),
        &RefineOptions::default().with_levels(1),
    )
    .expect("refine");
    // The four new triangles (the face-faces) have area: each corner's new vertex 0.354 of the
    // way from the centroid (1/2 for Doo–Sabin), so an eighth of the old area (it was none).
    let area = |m: &PolyMesh, f: usize| {
        let face = m.face(f);
        let p = |i: usize| m.vertices()[face[i] as usize];
        let (a, b) = (crate::vec3::sub(p(1), p(0)), crate::vec3::sub(p(2), p(0)));
        let n = crate::vec3::cross(a, b);
        0.5 * crate::vec3::dot(n, n).sqrt()
    };
    let old = area(&shapes::tetrahedron(), 0);
    for f in 0..4 {
        assert!(area(&fine, f) > old / 10.0, "{} of {old}", area(&fine, f));
    }
}

/// A refinement whose caller gave up on it (Ctrl-C in Python) makes no further level, and the
/// robust fits of the level under way run out on the plain stencils.
#[test]
fn a_cancelled_mesh_refinement_stops() {
    let mut params = params(WindowKind::Even, 1, 1);
    params.curve.robust = Robust::L1;
    let scheme = MeshScheme::new(params).expect("scheme");
    let cube = shapes::cube();
    let opts = RefineOptions::default().with_levels(2);
    assert!(refine_mesh(&scheme, &cube, &opts).is_ok());
    scheme.robust_stats().cancel();
    let e = refine_mesh(&scheme, &cube, &opts)
        .err()
        .map(|e| e.to_string());
    assert!(
        e.as_deref().is_some_and(|e| e.contains("cancelled")),
        "{e:?}"
    );
    let stencils = scheme.level_stencils(&cube, 0);
    assert!(
        stencils.is_err(),
        "the charts of a cancelled refinement are not fitted"
    );
}
