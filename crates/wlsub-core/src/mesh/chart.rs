//! Topological parameter charts: the neighbourhood of a face or a vertex laid out in the plane
//! from its connectivity alone.
//!
//! **Seed.** An even window centres the neighbourhood on a face `f`: `f` is laid out as the
//! regular polygon with unit sides (a quad is the unit square of the grid). An odd window
//! centres it on a vertex `v`: `v` sits at the origin and its edges leave it with unit length,
//! the full turn shared among its faces in proportion to their regular interior angles
//! `π − 2π/m` (four quads: the grid's right angles; on the boundary the faces keep their
//! regular angles, so a boundary vertex of two quads spans a half turn).
//!
//! **Rings.** The window's half width `ν` adds `ν − 1` rings. A ring completes the fan of every
//! laid-out vertex `w` that still has faces missing: between two laid-out edges of `w` the
//! missing faces share the angle between them in proportion to their regular angles (with edge
//! lengths interpolated between the two), and past the last laid-out edge of a boundary fan they
//! keep their regular angles. Each missing face `w, x₁, …, x_{m−1}` then takes the affine image
//! of the regular `m`-gon that sends its edges at `w` onto `w → x₁` and `w → x_{m−1}` (a
//! parallelogram for a quad, the grid's square when the edges are at right angles). A vertex
//! proposed by several fans of one ring takes their mean; vertices laid out in an earlier ring
//! never move. On a regular grid every step reproduces the integer grid, so the neighbourhood
//! *is* the paper's window: `2ν × 2ν` about a face, `(2ν+1) × (2ν+1)` about a vertex.
//!
//! Every step depends only on the connectivity met so far, recorded in [`Chart::key`], so two
//! neighbourhoods with the same key have the same chart and the same stencils; and the steps
//! treat the faces of a fan alike, so a neighbourhood with a rotation or reflection symmetry
//! gets a chart with that symmetry.

use std::collections::HashMap;
use std::f64::consts::{PI, TAU};
use std::hash::{BuildHasherDefault, Hasher};

use super::PolyMesh;

/// Where a chart is centred.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Seed {
    /// On a face (even windows).
    Face(u32),
    /// On a vertex (odd windows).
    Vertex(u32),
}

/// One new vertex a chart makes: corner `corner` of the old mesh, the point halfway between the
/// chart position of its vertex and the centroid of its face.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Target {
    /// The corner `(f, v)`, which is also the new vertex's index.
    pub corner: u32,
    /// The chart position of `v`.
    pub vertex: [f64; 2],
    /// The chart centroid of `f`.
    pub centre: [f64; 2],
}

/// A laid-out neighbourhood.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Chart {
    /// The mesh vertex of each chart vertex, in the order they were met.
    pub vertices: Vec<u32>,
    /// Their positions in the plane.
    pub positions: Vec<[f64; 2]>,
    /// The connectivity met while laying it out (equal keys, equal charts).
    pub key: Vec<u32>,
    /// The new vertices made from this neighbourhood.
    pub targets: Vec<Target>,
}

/// The regular interior angle of an `m`-gon.
fn regular_angle(m: usize) -> f64 {
    PI - TAU / m as f64
}

/// Lists longer than this are looked up in a hash map instead of scanned: a chart of `ν ≤ 2`
/// has 16 vertices or fewer, one of `ν = 8` some 300, where scanning took three quarters of a
/// refinement's time.
const SCAN_LIMIT: usize = 32;

/// A hash of vertex and face numbers: one multiplication (Fibonacci hashing), its high bits
/// spread over the table.
#[derive(Debug, Default)]
struct IndexHasher(u64);

impl Hasher for IndexHasher {
    fn finish(&self) -> u64 {
        self.0
    }

    fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.0 = (self.0.rotate_left(8) ^ u64::from(b)).wrapping_mul(0x9E37_79B9_7F4A_7C15);
        }
    }

    fn write_u32(&mut self, n: u32) {
        self.0 = (self.0 ^ u64::from(n)).wrapping_mul(0x9E37_79B9_7F4A_7C15);
    }
}

/// Where each entry of a list of distinct numbers is, once the list is past [`SCAN_LIMIT`].
#[derive(Debug, Default)]
struct ListIndex(HashMap<u32, u32, BuildHasherDefault<IndexHasher>>);

impl ListIndex {
    /// The position of `x` in `list` (whose entries are distinct and were indexed in order).
    fn find(&mut self, list: &[u32], x: u32) -> Option<u32> {
        if list.len() <= SCAN_LIMIT {
            return list.iter().position(|&y| y == x).map(|i| i as u32);
        }
        // The entries added since the last look-up (all of them the first time past the limit).
        for (i, &y) in list.iter().enumerate().skip(self.0.len()) {
            self.0.insert(y, i as u32);
        }
        self.0.get(&x).copied()
    }

    fn clear(&mut self) {
        self.0.clear();
    }
}

/// Reusable buffers for building charts (one per thread).
#[derive(Debug, Default)]
pub struct ChartBuilder {
    chart: Chart,
    /// Where each mesh vertex is in `chart.vertices`, for long charts.
    vertex_index: ListIndex,
    placed: Vec<bool>,
    sum: Vec<[f64; 2]>,
    count: Vec<u32>,
    /// The faces laid out (in the order they were), and where each is, for long charts.
    faces: Vec<u32>,
    face_index: ListIndex,
    new_faces: Vec<u32>,
    fan: Vec<u32>,
    edges: Vec<u32>,
    edge_pos: Vec<[f64; 2]>,
    edge_fixed: Vec<bool>,
}

const FAN: u32 = u32::MAX - 1;
const ROUND: u32 = u32::MAX - 2;

impl ChartBuilder {
    /// The chart of `seed` with `rings` rings past the seed (`ν − 1`).
    pub fn build(&mut self, mesh: &PolyMesh, seed: Seed, rings: usize) -> &Chart {
        self.chart.vertices.clear();
        self.chart.positions.clear();
        self.chart.key.clear();
        self.chart.targets.clear();
        self.placed.clear();
        self.sum.clear();
        self.count.clear();
        self.faces.clear();
        self.vertex_index.clear();
        self.face_index.clear();
        match seed {
            Seed::Face(f) => {
                let face = mesh.face(f as usize);
                let n = face.len();
                self.chart.key.push(n as u32);
                let r = 0.5 / (PI / n as f64).sin();
                for (k, &v) in face.iter().enumerate() {
                    let a = TAU * k as f64 / n as f64 - 0.5 * PI - PI / n as f64;
                    let l = self.local(v);
                    self.chart.key.push(l);
                    self.commit_position(l, [r * a.cos(), r * a.sin()]);
                }
                self.faces.push(f);
            }
            Seed::Vertex(v) => {
                let l = self.local(v);
                self.commit_position(l, [0.0, 0.0]);
                self.complete_fan(mesh, v);
                self.commit_round();
            }
        }
        for _ in 0..rings {
            self.chart.key.push(ROUND);
            let frontier: Vec<u32> = (0..self.chart.vertices.len() as u32)
                .filter(|&l| self.placed[l as usize])
                .collect();
            for l in frontier {
                let w = self.chart.vertices[l as usize];
                self.complete_fan(mesh, w);
            }
            self.commit_round();
        }
        self.targets(mesh, seed);
        &self.chart
    }

    /// The chart vertex of mesh vertex `v`, added if new.
    fn local(&mut self, v: u32) -> u32 {
        if let Some(i) = self.vertex_index.find(&self.chart.vertices, v) {
            return i;
        }
        self.chart.vertices.push(v);
        self.chart.positions.push([0.0; 2]);
        self.placed.push(false);
        self.sum.push([0.0; 2]);
        self.count.push(0);
        (self.chart.vertices.len() - 1) as u32
    }

    /// Whether face `f` is laid out.
    fn has_face(&mut self, f: u32) -> bool {
        self.face_index.find(&self.faces, f).is_some()
    }

    fn commit_position(&mut self, l: u32, p: [f64; 2]) {
        self.chart.positions[l as usize] = p;
        self.placed[l as usize] = true;
    }

    fn propose(&mut self, l: u32, p: [f64; 2]) {
        if !self.placed[l as usize] {
            let s = &mut self.sum[l as usize];
            s[0] += p[0];
            s[1] += p[1];
            self.count[l as usize] += 1;
        }
    }

    fn commit_round(&mut self) {
        for l in 0..self.chart.vertices.len() {
            if !self.placed[l] && self.count[l] > 0 {
                let n = f64::from(self.count[l]);
                let s = self.sum[l];
                self.commit_position(l as u32, [s[0] / n, s[1] / n]);
            }
        }
        let mut new_faces = std::mem::take(&mut self.new_faces);
        for f in new_faces.drain(..) {
            if !self.has_face(f) {
                self.faces.push(f);
            }
        }
        self.new_faces = new_faces;
    }

    /// Proposes positions for the faces of `w`'s fan that are not laid out (module docs).
    fn complete_fan(&mut self, mesh: &PolyMesh, w: u32) {
        let mut fan = std::mem::take(&mut self.fan);
        let boundary = mesh.fan(w, &mut fan);
        let k = fan.len();
        let face_of = &mesh.connectivity().face_of;
        if fan.iter().all(|&h| self.has_face(face_of[h as usize])) {
            self.fan = fan;
            return;
        }
        let lw = self.local(w);
        self.chart
            .key
            .extend([FAN, lw, u32::from(boundary), k as u32]);
        // Edge j leaves w towards the start of face j; a boundary fan has one more edge.
        self.edges.clear();
        for &h in &fan {
            let x = mesh.vertex_of(mesh.next(h));
            let lx = self.local(x);
            self.edges.push(lx);
        }
        if boundary {
            let x = mesh.vertex_of(mesh.prev(fan[k - 1]));
            let lx = self.local(x);
            self.edges.push(lx);
        }
        for &h in &fan {
            let f = face_of[h as usize];
            let range = mesh.face_range(f as usize);
            let placed = self.has_face(f);
            self.chart
                .key
                .extend([range.len() as u32, u32::from(placed)]);
            let mut c = h;
            for _ in 0..range.len() {
                let l = self.local(mesh.vertex_of(c));
                self.chart.key.push(l);
                c = mesh.next(c);
            }
        }
        let ne = self.edges.len();
        let pw = self.chart.positions[lw as usize];
        self.edge_fixed.clear();
        self.edge_pos.clear();
        for j in 0..ne {
            let l = self.edges[j] as usize;
            self.edge_fixed.push(self.placed[l]);
            self.edge_pos.push(self.chart.positions[l]);
        }
        let angle_of = |p: [f64; 2]| (p[1] - pw[1]).atan2(p[0] - pw[0]);
        let len_of = |p: [f64; 2]| (p[0] - pw[0]).hypot(p[1] - pw[1]);
        let natural: Vec<f64> = fan
            .iter()
            .map(|&h| regular_angle(mesh.face_range(face_of[h as usize] as usize).len()))
            .collect();
        let fixed: Vec<usize> = (0..ne).filter(|&j| self.edge_fixed[j]).collect();
        let set_edge = |pos: &mut Vec<[f64; 2]>, j: usize, theta: f64, len: f64| {
            pos[j] = [pw[0] + len * theta.cos(), pw[1] + len * theta.sin()];
        };
        if fixed.is_empty() {
            // The seed vertex: a full turn (or the regular angles on the boundary).
            let total: f64 = natural.iter().sum();
            let scale = if boundary {
                (1.8 * PI / total).min(1.0)
            } else {
                TAU / total
            };
            let mut theta = 0.0;
            for j in 0..ne {
                set_edge(&mut self.edge_pos, j, theta, 1.0);
                if let Some(a) = natural.get(j) {
                    theta += a * scale;
                }
            }
        } else if !boundary {
            for (i, &a) in fixed.iter().enumerate() {
                let b = fixed[(i + 1) % fixed.len()];
                let steps = (b + k - a) % k;
                let steps = if steps == 0 { k } else { steps };
                if steps < 2 {
                    continue;
                }
                let (ta, tb) = (angle_of(self.edge_pos[a]), angle_of(self.edge_pos[b]));
                let mut span = (tb - ta).rem_euclid(TAU);
                if span < 1e-9 {
                    span = TAU;
                }
                let (la, lb) = (len_of(self.edge_pos[a]), len_of(self.edge_pos[b]));
                let total: f64 = (0..steps).map(|s| natural[(a + s) % k]).sum();
                let mut acc = 0.0;
                for s in 1..steps {
                    acc += natural[(a + s - 1) % k];
                    let t = acc / total;
                    set_edge(
                        &mut self.edge_pos,
                        (a + s) % k,
                        ta + span * t,
                        la + (lb - la) * t,
                    );
                }
            }
        } else {
            let (first, last) = (fixed[0], fixed[fixed.len() - 1]);
            let mut inner = 0.0;
            for pair in fixed.windows(2) {
                let (a, b) = (pair[0], pair[1]);
                let (ta, tb) = (angle_of(self.edge_pos[a]), angle_of(self.edge_pos[b]));
                let span = (tb - ta).rem_euclid(TAU);
                inner += span;
                if b - a < 2 {
                    continue;
                }
                let (la, lb) = (len_of(self.edge_pos[a]), len_of(self.edge_pos[b]));
                let total: f64 = (a..b).map(|s| natural[s]).sum();
                let mut acc = 0.0;
                for s in a + 1..b {
                    acc += natural[s - 1];
                    let t = acc / total;
                    set_edge(&mut self.edge_pos, s, ta + span * t, la + (lb - la) * t);
                }
            }
            let ends: f64 =
                natural[..first].iter().sum::<f64>() + natural[last..].iter().sum::<f64>();
            let scale = if ends > 0.0 {
                ((1.8 * PI - inner) / ends).clamp(0.2, 1.0)
            } else {
                1.0
            };
            let (tf, lf) = (angle_of(self.edge_pos[first]), len_of(self.edge_pos[first]));
            let mut theta = tf;
            for j in (0..first).rev() {
                theta -= natural[j] * scale;
                set_edge(&mut self.edge_pos, j, theta, lf);
            }
            let (tl, ll) = (angle_of(self.edge_pos[last]), len_of(self.edge_pos[last]));
            let mut theta = tl;
            for j in last + 1..ne {
                theta += natural[j - 1] * scale;
                set_edge(&mut self.edge_pos, j, theta, ll);
            }
        }
        for j in 0..ne {
            if !self.edge_fixed[j] {
                let p = self.edge_pos[j];
                self.propose(self.edges[j], p);
            }
        }
        for (j, &h) in fan.iter().enumerate() {
            let f = face_of[h as usize];
            if self.has_face(f) {
                continue;
            }
            let m = mesh.face_range(f as usize).len();
            let end = if boundary { j + 1 } else { (j + 1) % k };
            let e1 = sub(self.edge_pos[j], pw);
            let e2 = sub(self.edge_pos[end], pw);
            let map = face_map(e1, e2, m);
            let mut c = mesh.next(mesh.next(h));
            for r in 2..m - 1 {
                let q = regular_corner(m, r);
                let p = [
                    pw[0] + map[0] * q[0] + map[1] * q[1],
                    pw[1] + map[2] * q[0] + map[3] * q[1],
                ];
                let l = self.local(mesh.vertex_of(c));
                self.propose(l, p);
                c = mesh.next(c);
            }
            if !self.new_faces.contains(&f) {
                self.new_faces.push(f);
            }
        }
        self.fan = fan;
    }

    fn targets(&mut self, mesh: &PolyMesh, seed: Seed) {
        let corners: Vec<u32> = match seed {
            Seed::Face(f) => mesh.face_range(f as usize).map(|c| c as u32).collect(),
            Seed::Vertex(v) => {
                let mut fan = Vec::new();
                mesh.fan(v, &mut fan);
                fan
            }
        };
        let face_of = &mesh.connectivity().face_of;
        for c in corners {
            let f = face_of[c as usize] as usize;
            let mut centre = [0.0; 2];
            let face = mesh.face(f);
            for &v in face {
                let l = self.local(v) as usize;
                centre[0] += self.chart.positions[l][0];
                centre[1] += self.chart.positions[l][1];
            }
            let n = face.len() as f64;
            let lv = self.local(mesh.vertex_of(c)) as usize;
            self.chart.targets.push(Target {
                corner: c,
                vertex: self.chart.positions[lv],
                centre: [centre[0] / n, centre[1] / n],
            });
        }
    }
}

fn sub(a: [f64; 2], b: [f64; 2]) -> [f64; 2] {
    [a[0] - b[0], a[1] - b[1]]
}

/// Corner `r` of the regular `m`-gon with unit sides, corner 0 at the origin and corner 1 at
/// `(1, 0)`, counter-clockwise.
fn regular_corner(m: usize, r: usize) -> [f64; 2] {
    let ext = TAU / m as f64;
    let (mut p, mut dir) = ([0.0, 0.0], 0.0f64);
    for _ in 0..r {
        p = [p[0] + dir.cos(), p[1] + dir.sin()];
        dir += ext;
    }
    p
}

/// The row-major 2×2 map sending the regular `m`-gon's edges at corner 0 onto `e1`, `e2`; a
/// similarity from `e1` alone where `e1`, `e2` are (nearly) parallel.
fn face_map(e1: [f64; 2], e2: [f64; 2], m: usize) -> [f64; 4] {
    let beta = regular_angle(m);
    let (cb, sb) = (beta.cos(), beta.sin());
    let det = e1[0] * e2[1] - e1[1] * e2[0];
    let (l1, l2) = (e1[0].hypot(e1[1]), e2[0].hypot(e2[1]));
    if det.abs() > 0.1 * l1 * l2 {
        // A · (1, 0) = e1, A · (cos β, sin β) = e2.
        let c1 = [(e2[0] - cb * e1[0]) / sb, (e2[1] - cb * e1[1]) / sb];
        [e1[0], c1[0], e1[1], c1[1]]
    } else {
        [e1[0], -e1[1], e1[1], e1[0]]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    proptest::proptest! {
        /// Look-ups in a growing list of distinct numbers, past the scan limit and back after
        /// a clear, find what a scan of the list finds.
        #[test]
        fn the_list_index_finds_what_a_scan_finds(
            entries in proptest::collection::hash_set(0u32..500, 0..120),
            probes in proptest::collection::vec(0u32..500, 1..200),
        ) {
            let entries: Vec<u32> = entries.into_iter().collect();
            let mut index = ListIndex::default();
            for round in 0..2 {
                let mut list = Vec::new();
                for (i, &x) in entries.iter().enumerate() {
                    list.push(x);
                    let p = probes[(i + round) % probes.len()];
                    let scan = list.iter().position(|&y| y == p).map(|i| i as u32);
                    proptest::prop_assert_eq!(index.find(&list, p), scan);
                }
                index.clear();
            }
        }
    }
}
