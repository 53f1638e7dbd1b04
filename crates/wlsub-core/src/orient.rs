//! Orientation of refined surfaces for export: closed and tube-like surfaces face outward, open
//! sheets face up, and the face winding always agrees with the normals.
//!
//! A [`SurfaceMesh`]'s quads run `p(r,c) → p(r+1,c) → p(r+1,c+1) → p(r,c+1)`, counter-clockwise
//! seen from the side `∂u × ∂v` points to, which is the side its normals point to. [`flip`]
//! reverses the winding of every quad from the same first corner ([`SurfaceMesh::reversed`])
//! and negates the normals, so winding and normals turn over together while the positions stay
//! in grid order (point `(r, c)` is `positions[r · cols + c]` in every file).
//!
//! The rule [`orient`] applies, with `A_t` the vector area `½ (b − a) × (c − a)` of triangle `t`
//! and `x_t` its centroid:
//! - a net closed in at least one direction (a closed surface, a tube) faces outward: the flux
//!   `Σ_t (x_t − m)·A_t` of the position about the mesh's area centroid `m` is positive. On a
//!   closed surface that flux is `3V` whatever `m` is (divergence theorem), so the signed volume
//!   is positive;
//! - an open sheet faces up: the total vector area `N = Σ_t A_t` has `N_z > 0`; a sheet with
//!   `N_z` below `10⁻⁹ |N|` (a vertical sheet) takes the largest component of `N` positive
//!   instead.

use crate::output::surface_quads;
use crate::surface::SurfaceMesh;
use crate::vec3::{cross, dot, sub};

/// The triangles of `triangles` as vertex triples (indices out of range are skipped).
fn corners<'a>(
    positions: &'a [[f64; 3]],
    triangles: &'a [[u32; 3]],
) -> impl Iterator<Item = [[f64; 3]; 3]> + Clone + 'a {
    triangles.iter().filter_map(|t| {
        Some([
            *positions.get(t[0] as usize)?,
            *positions.get(t[1] as usize)?,
            *positions.get(t[2] as usize)?,
        ])
    })
}

/// The corners of a refined grid's triangles (two per quad, as [`SurfaceMesh::triangles`]),
/// generated one at a time: a refined surface of a million points need not hold its 2M
/// triangles to be oriented.
fn grid_corners(mesh: &SurfaceMesh) -> impl Iterator<Item = [[f64; 3]; 3]> + Clone + '_ {
    let p = &mesh.positions;
    surface_quads(mesh)
        .filter(move |q| q.iter().all(|&i| i < p.len()))
        .flat_map(move |q| [[p[q[0]], p[q[1]], p[q[2]]], [p[q[0]], p[q[2]], p[q[3]]]])
}

/// The signed volume `⅙ Σ a·(b × c)` enclosed by a closed triangle mesh (divergence theorem);
/// positive when the triangles wind counter-clockwise seen from outside.
pub fn signed_volume(positions: &[[f64; 3]], triangles: &[[u32; 3]]) -> f64 {
    volume_of(corners(positions, triangles))
}

fn volume_of(corners: impl Iterator<Item = [[f64; 3]; 3]>) -> f64 {
    corners.map(|[a, b, c]| dot(a, cross(b, c))).sum::<f64>() / 6.0
}

/// The signed volume of a refined surface's triangles (meaningful when it is closed).
pub fn mesh_signed_volume(mesh: &SurfaceMesh) -> f64 {
    volume_of(grid_corners(mesh))
}

/// The total vector area `Σ ½ (b − a) × (c − a)`: zero for a closed mesh, the area times the
/// unit normal for a flat sheet.
pub fn vector_area(positions: &[[f64; 3]], triangles: &[[u32; 3]]) -> [f64; 3] {
    vector_area_of(corners(positions, triangles))
}

fn vector_area_of(corners: impl Iterator<Item = [[f64; 3]; 3]>) -> [f64; 3] {
    let mut n = [0.0; 3];
    for [a, b, c] in corners {
        let t = cross(sub(b, a), sub(c, a));
        for (x, y) in n.iter_mut().zip(t) {
            *x += 0.5 * y;
        }
    }
    n
}

/// The flux `Σ_t (x_t − m)·A_t` of the position about the area centroid `m`: `3V` for a closed
/// mesh, positive for a tube whose triangles face away from its axis.
pub fn centroid_flux(positions: &[[f64; 3]], triangles: &[[u32; 3]]) -> f64 {
    centroid_flux_of(corners(positions, triangles))
}

fn centroid_flux_of(corners: impl Iterator<Item = [[f64; 3]; 3]> + Clone) -> f64 {
    let mut area = 0.0;
    let mut m = [0.0; 3];
    for [a, b, c] in corners.clone() {
        let t = cross(sub(b, a), sub(c, a));
        let w = 0.5 * dot(t, t).sqrt();
        area += w;
        for (d, x) in m.iter_mut().enumerate() {
            *x += w * (a[d] + b[d] + c[d]) / 3.0;
        }
    }
    if !(area > 0.0 && area.is_finite()) {
        return 0.0;
    }
    let m = m.map(|x| x / area);
    corners
        .map(|[a, b, c]| {
            let x = [
                (a[0] + b[0] + c[0]) / 3.0 - m[0],
                (a[1] + b[1] + c[1]) / 3.0 - m[1],
                (a[2] + b[2] + c[2]) / 3.0 - m[2],
            ];
            0.5 * dot(x, cross(sub(b, a), sub(c, a)))
        })
        .sum()
}

/// Turns the mesh over: reverses the winding of its quads ([`SurfaceMesh::reversed`]) and
/// negates the normals, so the face winding and the normals both flip; the positions stay.
pub fn flip(mesh: &mut SurfaceMesh) {
    mesh.reversed = !mesh.reversed;
    for n in &mut mesh.normals {
        *n = n.map(|x| -x);
    }
}

/// Whether the mesh faces the way the module's rule wants (outward, or up for open sheets);
/// `None` when it cannot tell (a degenerate mesh).
pub fn faces_outward(mesh: &SurfaceMesh) -> Option<bool> {
    if mesh.wrap_u || mesh.wrap_v {
        let flux = centroid_flux_of(grid_corners(mesh));
        return (flux != 0.0 && flux.is_finite()).then_some(flux > 0.0);
    }
    faces_up(vector_area_of(grid_corners(mesh)))
}

/// Whether an open sheet of total vector area `n` faces "up": `+z` unless it stands upright,
/// then along its largest component; `None` for a degenerate sheet.
pub(crate) fn faces_up(n: [f64; 3]) -> Option<bool> {
    let len = dot(n, n).sqrt();
    if !(len > 0.0 && len.is_finite()) {
        return None;
    }
    if n[2].abs() > 1e-9 * len {
        return Some(n[2] > 0.0);
    }
    let k = (0..3)
        .max_by(|&i, &j| n[i].abs().total_cmp(&n[j].abs()))
        .unwrap_or(2);
    Some(n[k] > 0.0)
}

/// Orients the mesh by the module's rule (outward, or up for open sheets), then flips it once
/// more when `flip_normals` is set. Returns whether the mesh was turned over.
pub fn orient(mesh: &mut SurfaceMesh, flip_normals: bool) -> bool {
    let turn = (faces_outward(mesh) == Some(false)) != flip_normals;
    if turn {
        flip(mesh);
    }
    turn
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    /// A `rows × cols` grid sampled from `f(u, v)`, `u, v ∈ [0, 1)` (closed) or `[0, 1]`.
    fn grid(
        rows: usize,
        cols: usize,
        wrap: (bool, bool),
        f: impl Fn(f64, f64) -> [f64; 3],
    ) -> SurfaceMesh {
        let t = |i: usize, n: usize, closed: bool| {
            i as f64 / if closed { n as f64 } else { (n - 1) as f64 }
        };
        let mut p = Vec::new();
        for r in 0..rows {
            for c in 0..cols {
                p.push(f(t(r, rows, wrap.0), t(c, cols, wrap.1)));
            }
        }
        SurfaceMesh::from_grid(rows, cols, p, wrap.0, wrap.1)
    }

    /// A sphere of radius 1 parametrised so that `∂u × ∂v` points inward.
    fn inward_sphere(n: usize) -> SurfaceMesh {
        grid(n, n, (false, true), |u, v| {
            let (th, ph) = (PI * u, -2.0 * PI * v);
            [th.sin() * ph.cos(), th.sin() * ph.sin(), th.cos()]
        })
    }

    fn winding_agrees_with_normals(m: &SurfaceMesh) -> bool {
        m.quads().iter().all(|q| {
            let [a, b, c, d] = q.map(|i| m.positions[i as usize]);
            let w = cross(sub(c, a), sub(d, b));
            q.iter().all(|&i| dot(w, m.normals[i as usize]) > 0.0)
        })
    }

    #[test]
    fn the_volume_of_a_unit_cube_is_one_and_flips_sign_with_the_winding() {
        let p = [
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [1.0, 1.0, 0.0],
            [0.0, 1.0, 0.0],
            [0.0, 0.0, 1.0],
            [1.0, 0.0, 1.0],
            [1.0, 1.0, 1.0],
            [0.0, 1.0, 1.0],
        ];
        // Counter-clockwise seen from outside.
        let quads = [
            [0, 3, 2, 1],
            [4, 5, 6, 7],
            [0, 1, 5, 4],
            [1, 2, 6, 5],
            [2, 3, 7, 6],
            [3, 0, 4, 7],
        ];
        let tris: Vec<[u32; 3]> = quads
            .iter()
            .flat_map(|q| [[q[0], q[1], q[2]], [q[0], q[2], q[3]]])
            .collect();
        assert!((signed_volume(&p, &tris) - 1.0).abs() < 1e-15);
        let moved: Vec<[f64; 3]> = p.iter().map(|q| [q[0] + 5.0, q[1] - 3.0, q[2]]).collect();
        assert!((signed_volume(&moved, &tris) - 1.0).abs() < 1e-12);
        let reversed: Vec<[u32; 3]> = tris.iter().map(|t| [t[0], t[2], t[1]]).collect();
        assert!((signed_volume(&p, &reversed) + 1.0).abs() < 1e-15);
        assert!((centroid_flux(&p, &tris) - 3.0).abs() < 1e-12);
        assert_eq!(vector_area(&p, &tris), [0.0; 3]);
    }

    #[test]
    fn an_inward_torus_is_turned_outward_with_its_volume() {
        // ∂u × ∂v of this parametrisation points into the tube.
        let (big, small) = (2.0, 0.5);
        let mut m = grid(48, 64, (true, true), |u, v| {
            let (a, b) = (2.0 * PI * u, -2.0 * PI * v);
            let rho = big + small * b.cos();
            [rho * a.cos(), rho * a.sin(), small * b.sin()]
        });
        let exact = 2.0 * PI * PI * big * small * small;
        let v0 = mesh_signed_volume(&m);
        assert!(v0 < 0.0, "{v0}");
        assert!(winding_agrees_with_normals(&m));
        assert!(orient(&mut m, false));
        let v = mesh_signed_volume(&m);
        // A polyhedron inscribed in the torus: a little smaller.
        assert!(
            v > 0.0 && (v - exact).abs() < 0.01 * exact,
            "{v} against {exact}"
        );
        assert!(winding_agrees_with_normals(&m));
        for (p, n) in m.positions.iter().zip(&m.normals) {
            let rho = (p[0] * p[0] + p[1] * p[1]).sqrt();
            let centre = [big * p[0] / rho, big * p[1] / rho, 0.0];
            assert!(dot(sub(*p, centre), *n) > 0.99 * small);
        }
        // Oriented already: nothing to do, and flipping on request turns it back in.
        assert!(!orient(&mut m, false));
        assert!(orient(&mut m, true));
        assert!((mesh_signed_volume(&m) + v).abs() < 1e-9 * v);
        assert!(winding_agrees_with_normals(&m));
    }

    #[test]
    fn a_sphere_closed_at_its_poles_and_a_tube_face_outward() {
        let mut s = inward_sphere(40);
        orient(&mut s, false);
        let v = mesh_signed_volume(&s);
        assert!((v - 4.0 / 3.0 * PI).abs() < 0.02 * v, "{v}");
        assert!(
            s.positions
                .iter()
                .zip(&s.normals)
                .all(|(p, n)| dot(*p, *n) > 0.9)
        );
        // An open cylinder along z: no volume, no vector area, but a positive flux outward.
        let mut tube = grid(8, 24, (false, true), |u, v| {
            let a = 2.0 * PI * v;
            [a.cos(), a.sin(), 3.0 * u]
        });
        assert!(orient(&mut tube, false));
        assert!(
            tube.positions
                .iter()
                .zip(&tube.normals)
                .all(|(p, n)| p[0] * n[0] + p[1] * n[1] > 0.9)
        );
        assert!(winding_agrees_with_normals(&tube));
    }

    #[test]
    fn open_sheets_face_up_or_along_their_largest_area() {
        // z = x² − y² sampled with ∂u × ∂v pointing down.
        let mut saddle = grid(9, 9, (false, false), |u, v| {
            let (x, y) = (2.0 * v - 1.0, 2.0 * u - 1.0);
            [x, y, x * x - y * y]
        });
        let mean = |m: &SurfaceMesh| m.normals.iter().map(|n| n[2]).sum::<f64>();
        assert!(mean(&saddle) < 0.0);
        assert!(orient(&mut saddle, false));
        assert!(saddle.normals.iter().all(|n| n[2] > 0.0));
        assert!(winding_agrees_with_normals(&saddle));
        // A vertical sheet in the plane x = 1, facing −x: turned to +x.
        let mut wall = grid(5, 5, (false, false), |u, v| [1.0, v, u]);
        assert!(wall.normals.iter().all(|n| n[0] < -0.99));
        assert!(orient(&mut wall, false));
        assert!(wall.normals.iter().all(|n| n[0] > 0.99));
        // Degenerate: a point. Nothing to decide, nothing changes unless asked.
        let mut point = grid(3, 3, (false, false), |_, _| [1.0, 2.0, 3.0]);
        assert_eq!(faces_outward(&point), None);
        assert!(!orient(&mut point, false));
        assert!(orient(&mut point, true));
    }
}
