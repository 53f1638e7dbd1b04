//! Small cages for tests, benchmarks, presets and the assets: polyhedra, a quad sphere, grids.

use super::PolyMesh;
use crate::error::SchemeError;

/// The unit cube `[-1, 1]³` (six quads, faces wound outward).
pub fn cube() -> PolyMesh {
    let v = (0..8)
        .map(|i| {
            let s = |bit: usize| if i & bit != 0 { 1.0 } else { -1.0 };
            [s(1), s(2), s(4)]
        })
        .collect();
    let faces = [
        [0, 2, 3, 1],
        [4, 5, 7, 6],
        [0, 1, 5, 4],
        [2, 6, 7, 3],
        [0, 4, 6, 2],
        [1, 3, 7, 5],
    ];
    build(v, faces.iter().map(|f| f.to_vec()).collect())
}

/// The regular tetrahedron with vertices at alternate corners of the cube.
pub fn tetrahedron() -> PolyMesh {
    let v = vec![
        [1.0, 1.0, 1.0],
        [1.0, -1.0, -1.0],
        [-1.0, 1.0, -1.0],
        [-1.0, -1.0, 1.0],
    ];
    let faces = vec![vec![0, 1, 2], vec![0, 3, 1], vec![0, 2, 3], vec![1, 3, 2]];
    build(v, faces)
}

/// A prism over the regular pentagon of circumradius 1, height 2 (two pentagons, five quads).
pub fn pentagonal_prism() -> PolyMesh {
    let mut v = Vec::new();
    for z in [-1.0, 1.0] {
        for k in 0..5 {
            let a = std::f64::consts::TAU * k as f64 / 5.0;
            v.push([a.cos(), a.sin(), z]);
        }
    }
    let mut faces = vec![vec![4, 3, 2, 1, 0], vec![5, 6, 7, 8, 9]];
    for k in 0..5u32 {
        let j = (k + 1) % 5;
        faces.push(vec![k, j, j + 5, k + 5]);
    }
    build(v, faces)
}

/// The cube without its top face: five quads and a square boundary.
pub fn open_box() -> PolyMesh {
    let c = cube();
    let faces: Vec<Vec<u32>> = c
        .faces()
        .filter(|f| !f.iter().all(|&v| c.vertices()[v as usize][2] > 0.0))
        .map(<[u32]>::to_vec)
        .collect();
    build(c.vertices().to_vec(), faces)
}

/// The cube's faces split into `n × n` quads each, projected onto the unit sphere.
pub fn quad_sphere(n: usize) -> Result<PolyMesh, SchemeError> {
    let n = n.max(1);
    let mut index = std::collections::HashMap::new();
    let mut v: Vec<[f64; 3]> = Vec::new();
    let mut faces = Vec::new();
    let cube = cube();
    for face in cube.faces() {
        let p: Vec<[f64; 3]> = face.iter().map(|&i| cube.vertices()[i as usize]).collect();
        let at = |i: usize, j: usize| {
            let (s, t) = (i as f64 / n as f64, j as f64 / n as f64);
            let mut q = [0.0; 3];
            for d in 0..3 {
                q[d] = (1.0 - s) * (1.0 - t) * p[0][d]
                    + s * (1.0 - t) * p[1][d]
                    + s * t * p[2][d]
                    + (1.0 - s) * t * p[3][d];
            }
            q
        };
        let mut id = |q: [f64; 3]| {
            let key = q.map(|x| (x * 1e9).round() as i64);
            *index.entry(key).or_insert_with(|| {
                let r = (q[0] * q[0] + q[1] * q[1] + q[2] * q[2]).sqrt();
                v.push(q.map(|x| x / r));
                (v.len() - 1) as u32
            })
        };
        for i in 0..n {
            for j in 0..n {
                faces.push(vec![
                    id(at(i, j)),
                    id(at(i + 1, j)),
                    id(at(i + 1, j + 1)),
                    id(at(i, j + 1)),
                ]);
            }
        }
    }
    PolyMesh::new(v, &faces)
}

/// A `rows × cols` grid of `points` (row-major) as quads `[p(r,c), p(r+1,c), p(r+1,c+1),
/// p(r,c+1)]` (the order of [`crate::surface::SurfaceMesh::quads`]), closed where it wraps.
pub fn grid_mesh(
    rows: usize,
    cols: usize,
    points: Vec<[f64; 3]>,
    wrap_u: bool,
    wrap_v: bool,
) -> Result<PolyMesh, SchemeError> {
    let faces: Vec<Vec<u32>> = crate::output::grid_quads(rows, cols, wrap_u, wrap_v)
        .map(|q| q.iter().map(|&i| i as u32).collect())
        .collect();
    PolyMesh::new(points, &faces)
}

fn build(v: Vec<[f64; 3]>, faces: Vec<Vec<u32>>) -> PolyMesh {
    match PolyMesh::new(v, &faces) {
        Ok(m) => m,
        // The shapes above are valid meshes; this arm is never taken.
        Err(e) => unreachable!("a built-in cage is invalid: {e}"),
    }
}
