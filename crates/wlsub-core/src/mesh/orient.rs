//! Orientation of polygon meshes for export, piece by piece.
//!
//! A mesh's connected pieces are oriented each on its own, by the rule of [`crate::orient`]
//! for grids, with `A_t` the vector area of triangle `t` (faces split into fans) and `x_t` its
//! centroid:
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
//! Pieces are found through shared vertices (a mesh has no vertex of two fans, so they are the
//! pieces its edges join), which needs no half-edges: a refined mesh's are left unbuilt, and
//! building them to orient it would add a third to its memory. Which pieces are closed is read
//! off the half-edges only for an open mesh of several pieces. The windings inside a piece
//! already agree (the mesh's faces were made to agree when it was read), so a piece is turned
//! over as a whole.

use super::{NONE, PolyMesh};
use crate::vec3::{cross, dot, sub};

/// The flux over `area^{3/2}` above which an open piece is a bowl (about a dish whose depth is
/// 8% of its width), below which a sheet.
pub const BOWL: f64 = 0.1;

/// Each vertex's connected piece (numbered in the order of their least vertices), and how
/// many vertices each piece has.
pub(super) fn piece_sizes(mesh: &PolyMesh) -> (Vec<u32>, Vec<usize>) {
    let pieces = Pieces::find(mesh);
    let mut sizes = vec![0; pieces.count];
    for &p in &pieces.of_vertex {
        sizes[p as usize] += 1;
    }
    (pieces.of_vertex, sizes)
}

/// The pieces of a mesh: each vertex's, numbered in the order of their least vertices.
struct Pieces {
    of_vertex: Vec<u32>,
    count: usize,
}

impl Pieces {
    fn find(mesh: &PolyMesh) -> Pieces {
        // Union-find in which a root is its set's least vertex, so that `parent[v] ≤ v`.
        let mut parent: Vec<u32> = (0..mesh.vertices().len() as u32).collect();
        fn root(parent: &mut [u32], mut x: u32) -> u32 {
            while parent[x as usize] != x {
                let up = parent[parent[x as usize] as usize];
                parent[x as usize] = up;
                x = up;
            }
            x
        }
        for face in mesh.faces() {
            for &v in &face[1..] {
                let (a, b) = (root(&mut parent, face[0]), root(&mut parent, v));
                if a != b {
                    parent[a.max(b) as usize] = a.min(b);
                }
            }
        }
        // In ascending order each vertex's parent is already its piece's number.
        let mut count = 0;
        for v in 0..parent.len() {
            let up = parent[v] as usize;
            parent[v] = if up == v {
                count += 1;
                count - 1
            } else {
                parent[up]
            };
        }
        Pieces {
            of_vertex: parent,
            count: count as usize,
        }
    }

    fn of_face(&self, mesh: &PolyMesh, f: usize) -> usize {
        self.of_vertex[mesh.face(f)[0] as usize] as usize
    }
}

/// The fan triangles of face `f` as corner positions.
fn face_triangles(mesh: &PolyMesh, f: usize) -> impl Iterator<Item = [[f64; 3]; 3]> + '_ {
    let face = mesh.face(f);
    let p = |v: u32| mesh.vertices()[v as usize];
    (1..face.len() - 1).map(move |k| [p(face[0]), p(face[k]), p(face[k + 1])])
}

/// What the rule reads of one piece, summed over its faces.
#[derive(Clone, Debug)]
struct Piece {
    closed: bool,
    area: f64,
    /// `Σ w_t x_t` until [`describe`] divides it by the area.
    centroid: [f64; 3],
    flux: f64,
    vector_area: [f64; 3],
    lo: [f64; 3],
    hi: [f64; 3],
    first_face: usize,
}

impl Piece {
    /// Whether the piece faces outward (or up) as wound; `None` when it cannot tell.
    fn faces_out(&self) -> Option<bool> {
        if !self.flux.is_finite() {
            return None;
        }
        if self.closed || self.flux.abs() > BOWL * self.area.powf(1.5) {
            return (self.flux != 0.0).then_some(self.flux > 0.0);
        }
        crate::orient::faces_up(self.vector_area)
    }

    fn holds(&self, q: [f64; 3]) -> bool {
        (0..3).all(|d| q[d] >= self.lo[d] && q[d] <= self.hi[d])
    }
}

/// Whether point `q` lies inside the closed surface of `faces`: its generalised winding number
/// (the solid angles of their triangles seen from `q`, over 4π) is near ±1 inside, 0 outside.
fn encloses(mesh: &PolyMesh, faces: &[u32], q: [f64; 3]) -> bool {
    let angle: f64 = faces
        .iter()
        .flat_map(|&f| face_triangles(mesh, f as usize))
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

/// The pieces of `mesh` (each face's, and what the rule reads of each).
fn describe(mesh: &PolyMesh) -> (Pieces, Vec<Piece>) {
    let piece = Pieces::find(mesh);
    let count = piece.count;
    let mut out = vec![
        Piece {
            closed: mesh.is_closed(),
            area: 0.0,
            centroid: [0.0; 3],
            flux: 0.0,
            vector_area: [0.0; 3],
            lo: [f64::INFINITY; 3],
            hi: [f64::NEG_INFINITY; 3],
            first_face: usize::MAX,
        };
        count
    ];
    // Only an open mesh of several pieces needs to know which of them are closed.
    if !mesh.is_closed() && count > 1 {
        let twin = &mesh.connectivity().twin;
        for f in 0..mesh.face_count() {
            out[piece.of_face(mesh, f)].closed &= mesh.face_range(f).all(|c| twin[c] != NONE);
        }
    }
    for f in 0..mesh.face_count() {
        let p = &mut out[piece.of_face(mesh, f)];
        p.first_face = p.first_face.min(f);
        for &v in mesh.face(f) {
            let x = mesh.vertices()[v as usize];
            p.lo = std::array::from_fn(|d| p.lo[d].min(x[d]));
            p.hi = std::array::from_fn(|d| p.hi[d].max(x[d]));
        }
        for [a, b, c] in face_triangles(mesh, f) {
            let t = cross(sub(b, a), sub(c, a));
            let w = 0.5 * dot(t, t).sqrt();
            p.area += w;
            for d in 0..3 {
                p.centroid[d] += w * (a[d] + b[d] + c[d]) / 3.0;
                p.vector_area[d] += 0.5 * t[d];
            }
        }
    }
    for p in &mut out {
        p.centroid = if p.area > 0.0 && p.area.is_finite() {
            p.centroid.map(|x| x / p.area)
        } else {
            [0.0; 3]
        };
    }
    for f in 0..mesh.face_count() {
        let p = &mut out[piece.of_face(mesh, f)];
        let m = p.centroid;
        for [a, b, c] in face_triangles(mesh, f) {
            let x: [f64; 3] = std::array::from_fn(|d| (a[d] + b[d] + c[d]) / 3.0 - m[d]);
            p.flux += 0.5 * dot(x, cross(sub(b, a), sub(c, a)));
        }
    }
    (piece, out)
}

/// The faces of each piece, ascending.
fn faces_by_piece(mesh: &PolyMesh, piece: &Pieces) -> Vec<Vec<u32>> {
    let mut out = vec![Vec::new(); piece.count];
    for f in 0..mesh.face_count() {
        out[piece.of_face(mesh, f)].push(f as u32);
    }
    out
}

/// Turns each piece of `mesh` that faces the wrong way over (see the module documentation),
/// then the whole mesh once more when `flip`; returns whether any face was turned.
pub fn orient_mesh(mesh: &mut PolyMesh, flip: bool) -> bool {
    let (piece, turn_piece) = turns(mesh, flip);
    let turned = turn_piece.contains(&true);
    if turned {
        let Pieces { of_vertex, .. } = piece;
        mesh.reverse_faces(|face| turn_piece[of_vertex[face[0] as usize] as usize]);
    }
    turned
}

/// Orients `fine`, a refinement of `cage`, as the rule orients the cage (then turns it over
/// once more when `flip`); returns whether any face was turned.
///
/// A closed surface's outside is its own (a positive volume), and a scheme may turn a small
/// cage inside out (the tetrahedron under a wide quadratic fit), so a closed cage's refinement
/// is decided on its own shape ([`orient_mesh`]). An open one is decided on the cage: a
/// refinement step winds each new face as the old face, edge or vertex it comes from, so the
/// levels of one open cage face the same way (an open box that a scheme flares into a wide
/// dish stays outward, where the dish alone would count as a sheet and face up). An open cage
/// whose pieces turn differently leaves each piece of `fine` to its own shape too.
pub fn orient_refined(fine: &mut PolyMesh, cage: &PolyMesh, flip: bool) -> bool {
    if cage.is_closed() {
        return orient_mesh(fine, flip);
    }
    let (_, cage_turns) = turns(cage, false);
    match cage_turns.split_first() {
        Some((&first, rest)) if rest.iter().all(|&t| t == first) => {
            let turn = first != flip;
            if turn {
                fine.reverse_faces(|_| true);
            }
            turn
        }
        _ => orient_mesh(fine, flip),
    }
}

/// The pieces of `mesh` and whether each is to be turned over (see [`orient_mesh`]).
fn turns(mesh: &PolyMesh, flip: bool) -> (Pieces, Vec<bool>) {
    let (piece, pieces) = describe(mesh);
    // (A vertex of no face is a piece of no faces, which is left alone.)
    let is_closed = |k: usize| pieces[k].closed && pieces[k].first_face != usize::MAX;
    // The closed pieces by the low end of their boxes along x, and the widest box: a piece
    // around a point starts at most that far before it (so that many small pieces side by
    // side are not each tested against all the others).
    let mut closed: Vec<usize> = (0..pieces.len()).filter(|&k| is_closed(k)).collect();
    closed.sort_by(|&a, &b| pieces[a].lo[0].total_cmp(&pieces[b].lo[0]));
    let reach = closed
        .iter()
        .map(|&k| pieces[k].hi[0] - pieces[k].lo[0])
        .fold(0.0f64, f64::max);
    let mut by_piece: Option<Vec<Vec<u32>>> = None;
    let turn_piece: Vec<bool> = (0..pieces.len())
        .map(|k| {
            let p = &pieces[k];
            let Some(out) = p.faces_out() else {
                return flip;
            };
            // A closed piece within an odd number of closed pieces is a cavity: it faces in.
            let mut inside = 0;
            if closed.len() > 1 && is_closed(k) {
                let q = mesh.vertices()[mesh.face(p.first_face)[0] as usize];
                let start = closed.partition_point(|&j| pieces[j].lo[0] < q[0] - reach);
                let end = closed.partition_point(|&j| pieces[j].lo[0] <= q[0]);
                for &j in &closed[start..end.max(start)] {
                    if j != k && pieces[j].holds(q) {
                        let faces = by_piece.get_or_insert_with(|| faces_by_piece(mesh, &piece));
                        inside += usize::from(encloses(mesh, &faces[j], q));
                    }
                }
            }
            (out != (inside % 2 == 0)) != flip
        })
        .collect();
    (piece, turn_piece)
}
