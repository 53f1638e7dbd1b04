//! Which control vertices the shaded surface hides from the eye: the segment from the eye to
//! each vertex is cast against the triangles of the refined grid, sampled at every k-th row and
//! column (at most [`MAX_OCCLUDER_LINES`] + 1 per direction), or of a refined mesh. A ray test,
//! not a facing rule: on a non-convex net (a torus) a vertex whose net normal faces the eye can
//! still be behind the near part of the surface.
//!
//! The triangles sit in a bounding volume hierarchy (boxes split at the median of the longest
//! axis), so a segment meets the few triangles near it, not all of them: a scanned cage of
//! 100 000 faces, which is its own occluder, is a few million box tests, not ten billion
//! triangle tests.

use glam::Vec3;

/// The most grid lines per direction the occluding surface is sampled with.
pub const MAX_OCCLUDER_LINES: usize = 32;

/// The refined surface as triangles for visibility tests.
#[derive(Clone, Debug, Default)]
pub struct Occluder {
    /// In the order of the hierarchy's leaves.
    triangles: Vec<[Vec3; 3]>,
    /// The hierarchy, its root first (empty without triangles).
    nodes: Vec<Node>,
    /// Hits this close to a vertex (world units) do not hide it: a vertex on the surface.
    tolerance: f32,
}

/// The most triangles in a leaf of the hierarchy.
const LEAF: usize = 4;

/// A box of the hierarchy: a leaf holds `count` triangles from `first`; an inner node
/// (`count == 0`) has its children at its own index + 1 and at `first`.
#[derive(Clone, Copy, Debug)]
struct Node {
    min: Vec3,
    max: Vec3,
    first: u32,
    count: u32,
}

/// The bounding box of triangles.
fn bounds(triangles: &[[Vec3; 3]]) -> (Vec3, Vec3) {
    triangles.iter().flatten().fold(
        (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY)),
        |(lo, hi), p| (lo.min(*p), hi.max(*p)),
    )
}

/// The hierarchy over `triangles`, which it reorders into its leaves.
fn build(triangles: &mut [[Vec3; 3]]) -> Vec<Node> {
    let mut nodes = Vec::with_capacity(2 * triangles.len().div_ceil(LEAF));
    if !triangles.is_empty() {
        split(triangles, 0, &mut nodes);
    }
    nodes
}

/// Adds the node of `triangles` (which start at `offset` in the whole list) and its subtree.
fn split(triangles: &mut [[Vec3; 3]], offset: usize, nodes: &mut Vec<Node>) {
    let (min, max) = bounds(triangles);
    let at = nodes.len();
    nodes.push(Node {
        min,
        max,
        first: offset as u32,
        count: triangles.len() as u32,
    });
    if triangles.len() <= LEAF {
        return;
    }
    let centre = |t: &[Vec3; 3]| t[0] + t[1] + t[2];
    let extent = max - min;
    let axis = if extent.x >= extent.y && extent.x >= extent.z {
        0
    } else if extent.y >= extent.z {
        1
    } else {
        2
    };
    let half = triangles.len() / 2;
    triangles.select_nth_unstable_by(half, |a, b| centre(a)[axis].total_cmp(&centre(b)[axis]));
    let (left, right) = triangles.split_at_mut(half);
    split(left, offset, nodes);
    let right_at = nodes.len() as u32;
    split(right, offset + half, nodes);
    nodes[at].first = right_at;
    nodes[at].count = 0;
}

/// Whether `o + s·d`, `s ∈ [0, s_max]`, meets the box (slightly grown, for rounding).
fn segment_meets_box(o: Vec3, d: Vec3, s_max: f32, node: &Node) -> bool {
    let pad = (node.max - node.min).max_element() * 1e-5 + f32::EPSILON;
    let (lo, hi) = (node.min - Vec3::splat(pad), node.max + Vec3::splat(pad));
    let (mut s0, mut s1) = (0.0f32, s_max);
    for axis in 0..3 {
        let (oa, da) = (o[axis], d[axis]);
        if da == 0.0 {
            if oa < lo[axis] || oa > hi[axis] {
                return false;
            }
            continue;
        }
        let (a, b) = ((lo[axis] - oa) / da, (hi[axis] - oa) / da);
        s0 = s0.max(a.min(b));
        s1 = s1.min(a.max(b));
        if s0 > s1 {
            return false;
        }
    }
    true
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
        let mut triangles: Vec<[Vec3; 3]> = Vec::with_capacity(2 * rs.len() * cs.len());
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
        Occluder::of(triangles, (max - min).length())
    }

    /// The occluder of `triangles` with the tolerance of a surface whose box has `diagonal`.
    fn of(mut triangles: Vec<[Vec3; 3]>, diagonal: f32) -> Self {
        let nodes = build(&mut triangles);
        Occluder {
            triangles,
            nodes,
            tolerance: if diagonal.is_finite() {
                0.005 * diagonal
            } else {
                0.0
            },
        }
    }

    /// The occluder of a polygon mesh (its faces fanned into triangles), in offsets from
    /// `origin` (as the views draw it).
    pub fn from_mesh(mesh: &wlsub_core::mesh::PolyMesh, origin: [f64; 3]) -> Self {
        let at =
            |i: u32| Vec3::from_array(super::cache::displayed(mesh.vertices()[i as usize], origin));
        let triangles: Vec<[Vec3; 3]> = mesh
            .triangles()
            .into_iter()
            .map(|t| [at(t[0]), at(t[1]), at(t[2])])
            .collect();
        let (min, max) = bounds(&triangles);
        Occluder::of(triangles, (max - min).length())
    }

    /// Whether the surface crosses the segment from `eye` to `p` before (nearly) reaching `p`.
    pub fn hides(&self, eye: Vec3, p: Vec3) -> bool {
        let d = p - eye;
        let len = d.length();
        if !(len.is_finite() && len > self.tolerance) {
            return false;
        }
        let t_max = 1.0 - self.tolerance / len;
        let hit = |t: &[Vec3; 3]| segment_hit(eye, d, t).is_some_and(|s| s > 1e-6 && s < t_max);
        let mut stack = Vec::with_capacity(64);
        if !self.nodes.is_empty() {
            stack.push(0usize);
        }
        while let Some(i) = stack.pop() {
            let node = &self.nodes[i];
            if !segment_meets_box(eye, d, t_max, node) {
                continue;
            }
            if node.count > 0 {
                let first = node.first as usize;
                if self.triangles[first..first + node.count as usize]
                    .iter()
                    .any(hit)
                {
                    return true;
                }
            } else {
                stack.push(node.first as usize);
                stack.push(i + 1);
            }
        }
        false
    }

    /// [`Occluder::hides`] by testing every triangle (what the hierarchy must agree with).
    #[cfg(test)]
    fn hides_by_every_triangle(&self, eye: Vec3, p: Vec3) -> bool {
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
        let m = Occluder::from_mesh(&cube, [0.0; 3]);
        assert_eq!(m.triangles.len(), 12);
        assert!(m.hides(eye, Vec3::new(-1.5, 0.0, 0.0)));
        assert!(!m.hides(eye, Vec3::new(1.5, 0.0, 0.0)));
        // Nothing to hide with: no triangles.
        assert!(!Occluder::new(2, 2, false, false, &[[0.0; 3]; 3]).hides(eye, Vec3::ZERO));
    }

    proptest::proptest! {
        #![proptest_config(proptest::prelude::ProptestConfig { cases: 64, ..Default::default() })]

        /// The hierarchy finds a hit exactly when some triangle is hit: random triangle soups
        /// (some flat in one plane, as a sheet's are), eyes and points anywhere.
        #[test]
        fn the_hierarchy_agrees_with_every_triangle(
            soup in proptest::collection::vec(proptest::array::uniform9(-4.0f32..4.0), 0..300),
            flat in proptest::bool::ANY,
            segments in proptest::collection::vec(proptest::array::uniform6(-12.0f32..12.0), 40),
        ) {
            let triangles: Vec<[Vec3; 3]> = soup
                .iter()
                .map(|t| {
                    let z = |k: usize| if flat { 0.5 } else { t[3 * k + 2] };
                    std::array::from_fn(|k| Vec3::new(t[3 * k], t[3 * k + 1], z(k)))
                })
                .collect();
            let (min, max) = bounds(&triangles);
            let o = Occluder::of(triangles, (max - min).length());
            for s in &segments {
                let (eye, p) = (Vec3::new(s[0], s[1], s[2]), Vec3::new(s[3], s[4], s[5]) / 3.0);
                proptest::prop_assert_eq!(o.hides(eye, p), o.hides_by_every_triangle(eye, p));
            }
        }
    }

    /// A cage as dense as a scan is its own occluder: each of its 50 625 vertices is cast
    /// against its 100 800 triangles, and the far half of the sphere is hidden, the near half
    /// not.
    #[test]
    fn a_dense_cage_hides_its_far_side() {
        let (n, _, p) = sphere(225);
        let at = |r: usize, c: usize| Vec3::from(p[r * n + c % n]);
        let mut triangles = Vec::new();
        for r in 0..n - 1 {
            for c in 0..n {
                let (a, b, d, e) = (at(r, c), at(r + 1, c), at(r + 1, c + 1), at(r, c + 1));
                triangles.push([a, b, d]);
                triangles.push([a, d, e]);
            }
        }
        assert_eq!(triangles.len(), 100_800);
        let o = Occluder::of(triangles, 2.0 * 3f32.sqrt());
        // Off the axis, so that no eye ray runs along a meridian edge (the crack between two
        // triangles, which a two-sided ray test may miss either way).
        let eye = Vec3::new(1.3, -0.7, 10.0);
        let towards = eye.normalize();
        let hidden = o.hidden(eye, &p);
        let (mut near, mut far) = (0, 0);
        for (q, h) in p.iter().zip(&hidden) {
            let side = Vec3::from(*q).dot(towards);
            if side < -0.5 {
                assert!(h, "{q:?} is behind the sphere");
                far += 1;
            } else if side > 0.3 {
                assert!(!h, "{q:?} faces the eye");
                near += 1;
            }
        }
        assert!(near > 15_000 && far > 15_000, "{near} {far}");
    }
}
