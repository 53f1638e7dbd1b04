//! Orientation of polygon meshes for export, piece by piece.
//!
//! A mesh's connected pieces (faces joined by edges) are oriented each on its own, by the rule
//! of [`crate::orient`] for grids, with `A_t` the vector area of triangle `t` (faces split into
//! fans) and `x_t` its centroid:
//!
//! - a closed piece faces outward: the flux `Σ_t (x_t − m)·A_t` about its area centroid `m` is
//!   `3V`, positive; a closed piece inside another one (a cavity) faces inward instead, and one
//!   inside that outward again (by the parity of the closed pieces around it, tested with the
//!   generalised winding number of their triangles at one of its vertices);
//! - an open piece whose flux is at least [`BOWL`] times `area^{3/2}` (a box without a lid or a
//!   bowl: the ratio is about 1.3 depth/width for a dish, 0.21 for an open cube, 0.30 for a
//!   hemisphere) faces outward, with positive flux;
//! - a flatter open piece (a sheet, a height field with bumps) faces up, as nets do: the total
//!   vector area has `z > 0`, or its largest component positive for an upright sheet.
//!
//! The windings inside a piece already agree (the mesh's faces were made to agree when it was
//! read), so a piece is turned over as a whole.

use super::{NONE, PolyMesh};
use crate::vec3::{cross, dot, sub};

/// The flux over `area^{3/2}` above which an open piece is a bowl (about a dish whose depth is
/// 8% of its width), below which a sheet.
pub const BOWL: f64 = 0.1;

/// Each face's piece, and the number of pieces, numbered in the order of their first faces.
fn pieces(mesh: &PolyMesh) -> (Vec<u32>, usize) {
    let conn = mesh.connectivity();
    let n = mesh.face_count();
    let mut parent: Vec<u32> = (0..n as u32).collect();
    fn root(parent: &mut [u32], mut x: u32) -> u32 {
        while parent[x as usize] != x {
            let up = parent[parent[x as usize] as usize];
            parent[x as usize] = up;
            x = up;
        }
        x
    }
    for (c, &t) in conn.twin.iter().enumerate() {
        if t != NONE {
            let a = root(&mut parent, conn.face_of[c]);
            let b = root(&mut parent, conn.face_of[t as usize]);
            if a != b {
                parent[a.max(b) as usize] = a.min(b);
            }
        }
    }
    let mut label = vec![NONE; n];
    let mut piece = vec![0u32; n];
    let mut count = 0;
    for (f, p) in piece.iter_mut().enumerate() {
        let r = root(&mut parent, f as u32) as usize;
        if label[r] == NONE {
            label[r] = count;
            count += 1;
        }
        *p = label[r];
    }
    (piece, count as usize)
}

/// What the rule reads of one piece.
#[derive(Clone, Debug)]
struct Piece {
    faces: Vec<u32>,
    closed: bool,
    area: f64,
    centroid: [f64; 3],
    lo: [f64; 3],
    hi: [f64; 3],
}

/// The fan triangles of face `f` as corner positions.
fn face_triangles(mesh: &PolyMesh, f: u32) -> impl Iterator<Item = [[f64; 3]; 3]> + '_ {
    let face = mesh.face(f as usize);
    let p = |v: u32| mesh.vertices()[v as usize];
    (1..face.len() - 1).map(move |k| [p(face[0]), p(face[k]), p(face[k + 1])])
}

impl Piece {
    fn triangles<'a>(&'a self, mesh: &'a PolyMesh) -> impl Iterator<Item = [[f64; 3]; 3]> + 'a {
        self.faces
            .iter()
            .flat_map(move |&f| face_triangles(mesh, f))
    }

    /// `Σ_t (x_t − m)·A_t` about the piece's area centroid.
    fn flux(&self, mesh: &PolyMesh) -> f64 {
        let m = self.centroid;
        self.triangles(mesh)
            .map(|[a, b, c]| {
                let x: [f64; 3] = std::array::from_fn(|d| (a[d] + b[d] + c[d]) / 3.0 - m[d]);
                0.5 * dot(x, cross(sub(b, a), sub(c, a)))
            })
            .sum()
    }

    fn vector_area(&self, mesh: &PolyMesh) -> [f64; 3] {
        let mut n = [0.0; 3];
        for [a, b, c] in self.triangles(mesh) {
            let t = cross(sub(b, a), sub(c, a));
            for d in 0..3 {
                n[d] += 0.5 * t[d];
            }
        }
        n
    }

    /// Whether the piece faces outward (or up) as wound; `None` when it cannot tell.
    fn faces_out(&self, mesh: &PolyMesh) -> Option<bool> {
        let flux = self.flux(mesh);
        if !flux.is_finite() {
            return None;
        }
        if self.closed || flux.abs() > BOWL * self.area.powf(1.5) {
            return (flux != 0.0).then_some(flux > 0.0);
        }
        crate::orient::faces_up(self.vector_area(mesh))
    }

    /// Whether point `q` lies inside this closed piece: its generalised winding number (the
    /// solid angles of its triangles seen from `q`, over 4π) is near ±1 inside, 0 outside.
    fn contains(&self, mesh: &PolyMesh, q: [f64; 3]) -> bool {
        if (0..3).any(|d| q[d] < self.lo[d] || q[d] > self.hi[d]) {
            return false;
        }
        let angle: f64 = self
            .triangles(mesh)
            .map(|[a, b, c]| {
                let (a, b, c) = (sub(a, q), sub(b, q), sub(c, q));
                let (la, lb, lc) = (dot(a, a).sqrt(), dot(b, b).sqrt(), dot(c, c).sqrt());
                let det = dot(a, cross(b, c));
                let div = la * lb * lc + dot(a, b) * lc + dot(b, c) * la + dot(c, a) * lb;
                2.0 * det.atan2(div)
            })
            .sum();
        (angle / (4.0 * std::f64::consts::PI)).abs() > 0.5
    }
}

/// The pieces of `mesh` with their faces, closedness, areas, centroids and bounding boxes.
fn describe(mesh: &PolyMesh) -> Vec<Piece> {
    let (piece, count) = pieces(mesh);
    let mut out = vec![
        Piece {
            faces: Vec::new(),
            closed: true,
            area: 0.0,
            centroid: [0.0; 3],
            lo: [f64::INFINITY; 3],
            hi: [f64::NEG_INFINITY; 3],
        };
        count
    ];
    let twin = &mesh.connectivity().twin;
    for (f, &k) in piece.iter().enumerate() {
        let p = &mut out[k as usize];
        p.faces.push(f as u32);
        p.closed &= mesh.face_range(f).all(|c| twin[c] != NONE);
        for &v in mesh.face(f) {
            let x = mesh.vertices()[v as usize];
            p.lo = std::array::from_fn(|d| p.lo[d].min(x[d]));
            p.hi = std::array::from_fn(|d| p.hi[d].max(x[d]));
        }
    }
    for p in &mut out {
        let mut m = [0.0; 3];
        let mut area = 0.0;
        for [a, b, c] in p.triangles(mesh) {
            let t = cross(sub(b, a), sub(c, a));
            let w = 0.5 * dot(t, t).sqrt();
            area += w;
            for d in 0..3 {
                m[d] += w * (a[d] + b[d] + c[d]) / 3.0;
            }
        }
        if area > 0.0 && area.is_finite() {
            p.centroid = m.map(|x| x / area);
        }
        p.area = area;
    }
    out
}

/// Turns each piece of `mesh` that faces the wrong way over (see the module documentation),
/// then the whole mesh once more when `flip`; returns whether any face was turned.
pub fn orient_mesh(mesh: &mut PolyMesh, flip: bool) -> bool {
    let pieces = describe(mesh);
    let closed: Vec<usize> = (0..pieces.len()).filter(|&k| pieces[k].closed).collect();
    let mut turn = vec![false; mesh.face_count()];
    for (k, piece) in pieces.iter().enumerate() {
        let Some(out) = piece.faces_out(mesh) else {
            continue;
        };
        // A closed piece within an odd number of closed pieces is a cavity: it faces inward.
        let inside = if piece.closed {
            let q = mesh.vertices()[mesh.face(piece.faces[0] as usize)[0] as usize];
            closed
                .iter()
                .filter(|&&j| j != k && pieces[j].contains(mesh, q))
                .count()
        } else {
            0
        };
        let want_out = inside % 2 == 0;
        if out != want_out {
            for &f in &piece.faces {
                turn[f as usize] = true;
            }
        }
    }
    if flip {
        turn.iter_mut().for_each(|t| *t = !*t);
    }
    let turned = turn.contains(&true);
    if turned {
        mesh.reverse_faces(|f| turn[f]);
    }
    turned
}
