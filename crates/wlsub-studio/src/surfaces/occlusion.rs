//! Which control vertices the shaded surface hides from the eye: the segment from the eye to
//! each vertex is cast against the triangles of the refined grid, sampled at every k-th row and
//! column (at most [`MAX_OCCLUDER_LINES`] + 1 per direction). A ray test, not a facing rule: on
//! a non-convex net (a torus) a vertex whose net normal faces the eye can still be behind the
//! near part of the surface.

use glam::Vec3;

/// The most grid lines per direction the occluding surface is sampled with.
pub const MAX_OCCLUDER_LINES: usize = 32;

/// The refined surface as triangles for visibility tests.
#[derive(Clone, Debug, Default)]
pub struct Occluder {
    triangles: Vec<[Vec3; 3]>,
    /// Hits this close to a vertex (world units) do not hide it: a vertex on the surface.
    tolerance: f32,
}

/// `0, k, 2k, …` below `n`, and `n − 1` for an open direction.
fn samples(n: usize, k: usize, closed: bool) -> Vec<usize> {
    let mut v: Vec<usize> = (0..n).step_by(k.max(1)).collect();
    if !closed && n > 0 && v.last() != Some(&(n - 1)) {
        v.push(n - 1);
    }
    v
}

impl Occluder {
    /// The occluder of a `rows × cols` refined grid (row-major `positions`).
    pub fn new(
        rows: usize,
        cols: usize,
        wrap_u: bool,
        wrap_v: bool,
        positions: &[[f32; 3]],
    ) -> Self {
        if rows.checked_mul(cols) != Some(positions.len()) || positions.is_empty() {
            return Occluder::default();
        }
        let k = rows.max(cols).div_ceil(MAX_OCCLUDER_LINES).max(1);
        let (rs, cs) = (samples(rows, k, wrap_u), samples(cols, k, wrap_v));
        let at = |r: usize, c: usize| Vec3::from(positions[r * cols + c]);
        let next = |v: &[usize], i: usize, closed: bool| match v.get(i + 1) {
            Some(&x) => Some(x),
            None if closed && v.len() > 1 => v.first().copied(),
            None => None,
        };
        let mut triangles = Vec::with_capacity(2 * rs.len() * cs.len());
        for (i, &r0) in rs.iter().enumerate() {
            let Some(r1) = next(&rs, i, wrap_u) else {
                continue;
            };
            for (j, &c0) in cs.iter().enumerate() {
                let Some(c1) = next(&cs, j, wrap_v) else {
                    continue;
                };
                let (a, b, c, d) = (at(r0, c0), at(r1, c0), at(r1, c1), at(r0, c1));
                triangles.push([a, b, c]);
                triangles.push([a, c, d]);
            }
        }
        let (mut min, mut max) = (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY));
        for p in positions {
            min = min.min(Vec3::from(*p));
            max = max.max(Vec3::from(*p));
        }
        let diagonal = (max - min).length();
        Occluder {
            triangles,
            tolerance: if diagonal.is_finite() {
                0.005 * diagonal
            } else {
                0.0
            },
        }
    }

    /// The occluder of a polygon mesh (its faces fanned into triangles).
    pub fn from_mesh(mesh: &wlsub_core::mesh::PolyMesh) -> Self {
        let at = |i: u32| {
            let p = mesh.vertices()[i as usize];
            Vec3::new(p[0] as f32, p[1] as f32, p[2] as f32)
        };
        let triangles: Vec<[Vec3; 3]> = mesh
            .triangles()
            .into_iter()
            .map(|t| [at(t[0]), at(t[1]), at(t[2])])
            .collect();
        let (mut min, mut max) = (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY));
        for t in &triangles {
            for p in t {
                min = min.min(*p);
                max = max.max(*p);
            }
        }
        let diagonal = (max - min).length();
        Occluder {
            triangles,
            tolerance: if diagonal.is_finite() {
                0.005 * diagonal
            } else {
                0.0
            },
        }
    }

    /// Whether the surface crosses the segment from `eye` to `p` before (nearly) reaching `p`.
    pub fn hides(&self, eye: Vec3, p: Vec3) -> bool {
        let d = p - eye;
        let len = d.length();
        if !(len.is_finite() && len > self.tolerance) {
            return false;
        }
        let t_max = 1.0 - self.tolerance / len;
        self.triangles
            .iter()
            .any(|t| segment_hit(eye, d, t).is_some_and(|s| s > 1e-6 && s < t_max))
    }

    /// [`Occluder::hides`] for every point.
    pub fn hidden(&self, eye: Vec3, points: &[[f32; 3]]) -> Vec<bool> {
        points
            .iter()
            .map(|p| self.hides(eye, Vec3::from(*p)))
            .collect()
    }
}

/// The parameter `s` of `o + s·d` where it crosses triangle `t` (Möller–Trumbore, two-sided).
fn segment_hit(o: Vec3, d: Vec3, t: &[Vec3; 3]) -> Option<f32> {
    let e1 = t[1] - t[0];
    let e2 = t[2] - t[0];
    let p = d.cross(e2);
    let det = e1.dot(p);
    if det.abs() <= f32::EPSILON * e1.length() * e2.length() * d.length() {
        return None;
    }
    let inv = 1.0 / det;
    let s = o - t[0];
    let u = s.dot(p) * inv;
    if !(0.0..=1.0).contains(&u) {
        return None;
    }
    let q = s.cross(e1);
    let v = d.dot(q) * inv;
    if v < 0.0 || u + v > 1.0 {
        return None;
    }
    Some(e2.dot(q) * inv)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A unit sphere as a grid, poles included.
    fn sphere(n: usize) -> (usize, usize, Vec<[f32; 3]>) {
        let mut p = Vec::new();
        for r in 0..n {
            let th = std::f32::consts::PI * r as f32 / (n - 1) as f32;
            for c in 0..n {
                let ph = std::f32::consts::TAU * c as f32 / n as f32;
                p.push([th.sin() * ph.cos(), th.sin() * ph.sin(), th.cos()]);
            }
        }
        (n, n, p)
    }

    #[test]
    fn a_sphere_hides_what_is_behind_it_and_nothing_in_front() {
        let (rows, cols, p) = sphere(100);
        let o = Occluder::new(rows, cols, false, true, &p);
        // Sampled at every 4th line: 25 rows (and the last) by 25 closed columns.
        assert_eq!(o.triangles.len(), 2 * 25 * 25);
        let eye = Vec3::new(10.0, 0.0, 0.0);
        assert!(!o.hides(eye, Vec3::new(1.5, 0.0, 0.0)));
        assert!(o.hides(eye, Vec3::new(-1.5, 0.0, 0.0)));
        assert!(o.hides(eye, Vec3::new(-1.5, 0.3, -0.2)));
        // Beside the sphere, and the centre (inside: the near side hides it).
        assert!(!o.hides(eye, Vec3::new(-1.5, 1.2, 0.0)));
        assert!(o.hides(eye, Vec3::ZERO));
        // A vertex on the surface itself (an interpolating scheme) is not hidden by it.
        assert!(!o.hides(eye, Vec3::new(1.0, 0.0, 0.0)));
        // A refined cube (as a mesh) hides what is behind it too.
        let cube = wlsub_core::mesh::shapes::cube();
        let m = Occluder::from_mesh(&cube);
        assert_eq!(m.triangles.len(), 12);
        assert!(m.hides(eye, Vec3::new(-1.5, 0.0, 0.0)));
        assert!(!m.hides(eye, Vec3::new(1.5, 0.0, 0.0)));
        // Nothing to hide with: no triangles.
        assert!(!Occluder::new(2, 2, false, false, &[[0.0; 3]; 3]).hides(eye, Vec3::ZERO));
    }
}
