//! The dual (Doo–Sabin) split of one refinement step.
//!
//! Every corner `(f, v)` of the old mesh becomes a new vertex, numbered as the corner, so a
//! step makes `Σ_f n_f` vertices. The new faces, all wound like the old ones:
//!
//! - for each face `f` (`n` corners) the `n`-gon of its corners' new vertices (same index `f`);
//! - for each interior edge, the quad of the four new vertices at its ends;
//! - for each vertex of `k` faces, the `k`-gon of its corners' new vertices, counter-clockwise
//!   about it; on the boundary only where `k ≥ 3` (Doo–Sabin with boundaries: boundary edges
//!   and boundary vertices of one or two faces make no face, so the boundary of the new mesh
//!   runs along the new faces of the old boundary faces).
//!
//! After one step every interior vertex has valence 4; the irregularity stays in the faces that
//! are not quads, and a closed mesh keeps its Euler characteristic.

use super::{Connectivity, NONE, PolyMesh, faces_of_corners, next_corner, prev_corner};
use crate::error::SchemeError;

/// The faces of the split of `mesh` as `(face_start, corners)`, face-faces first, then edge
/// quads (in corner order), then vertex faces (in vertex order).
pub fn split_faces(mesh: &PolyMesh) -> Result<(Vec<u32>, Vec<u32>), SchemeError> {
    let conn = mesh.connectivity();
    let n = mesh.corner_count();
    let interior_edges = conn
        .twin
        .iter()
        .enumerate()
        .filter(|&(c, &t)| t != NONE && (c as u32) < t)
        .count();
    let faces = mesh.face_count() + interior_edges + mesh.vertices().len();
    let corners = 2 * n + 4 * interior_edges;
    if corners > super::MAX_CORNERS {
        return Err(SchemeError::InvalidInput(format!(
            "one more level would make {corners} face corners, more than the {} supported",
            super::MAX_CORNERS
        )));
    }
    let mut face_start = crate::curve::buffer(faces + 1)?;
    let mut out = crate::curve::buffer(corners)?;
    // The face-faces: the old faces, their corners now the new vertices.
    let old_start = mesh.face_starts();
    face_start.extend_from_slice(old_start);
    out.extend(0..n as u32);
    let (twin, face_of) = (&conn.twin, &conn.face_of);
    let next = |c: u32| next_corner(old_start, face_of, c);
    let prev = |c: u32| prev_corner(old_start, face_of, c);
    for w in old_start.windows(2) {
        for c in w[0]..w[1] {
            let t = twin[c as usize];
            if t != NONE && c < t {
                let after = if c + 1 == w[1] { w[0] } else { c + 1 };
                out.extend([after, c, next(t), t]);
                face_start.push(out.len() as u32);
            }
        }
    }
    // The vertex faces: each vertex's fan, walked as [`PolyMesh::fan`] walks it.
    for &start in &conn.vertex_out {
        let first = out.len();
        let mut h = start;
        let closed = loop {
            out.push(h);
            let t = twin[prev(h) as usize];
            if t == NONE {
                break false;
            }
            if t == start || out.len() - first > n {
                break true;
            }
            h = t;
        };
        if closed || out.len() - first >= 3 {
            face_start.push(out.len() as u32);
        } else {
            out.truncate(first);
        }
    }
    Ok((face_start, out))
}

/// The split mesh's faces and connectivity, with `positions` (one per old corner).
pub fn split(mesh: &PolyMesh, positions: Vec<[f64; 3]>) -> Result<PolyMesh, SchemeError> {
    Ok(split_topology(mesh, true)?.assemble(mesh, positions))
}

/// The faces of a split (see [`split_faces`]) and, if asked for, their connectivity: all a
/// step needs but the new positions, so it can be made while they are computed.
#[derive(Debug)]
pub struct SplitTopology {
    face_start: Vec<u32>,
    corners: Vec<u32>,
    conn: Option<Connectivity>,
}

/// The faces of the split of `mesh`, and their connectivity now when `connect` (else it is
/// built if it is ever asked for).
pub fn split_topology(mesh: &PolyMesh, connect: bool) -> Result<SplitTopology, SchemeError> {
    let (face_start, corners) = split_faces(mesh)?;
    let conn = if connect {
        Some(split_connectivity(mesh, &face_start, &corners)?)
    } else {
        None
    };
    Ok(SplitTopology {
        face_start,
        corners,
        conn,
    })
}

impl SplitTopology {
    /// The split mesh of `mesh` (the mesh these faces split) with `positions`.
    pub fn assemble(self, mesh: &PolyMesh, positions: Vec<[f64; 3]>) -> PolyMesh {
        PolyMesh::from_parts(
            positions,
            self.face_start,
            self.corners,
            self.conn,
            mesh.is_closed(),
        )
    }
}

/// The half-edges of the split, read off the old mesh instead of searched for.
///
/// With `t` the twin of old corner `c` and `c < t`, the quad of their edge is
/// `[next(c), c, next(t), t]`: its edge `next(c) → c` is the reverse of face `f`'s `c → next(c)`,
/// `next(t) → t` of face `g`'s, and `c → next(t)`, `t → next(c)` are the reverses of the
/// vertex faces' edges `h_j → h_{j+1}` with `h_{j+1} = twin(prev(h_j))`.
fn split_connectivity(
    mesh: &PolyMesh,
    face_start: &[u32],
    corners: &[u32],
) -> Result<Connectivity, SchemeError> {
    // The faces of the new corners are filled on another thread meanwhile.
    let (links, face_of) = rayon::join(
        || split_twins(mesh, face_start, corners),
        || faces_of_corners(face_start, corners.len()),
    );
    let (twin, vertex_out) = links?;
    Ok(Connectivity {
        face_of: face_of?,
        twin,
        vertex_out,
    })
}

/// The twins of the split's half-edges and each new vertex's first outgoing half-edge (see
/// [`split_connectivity`]).
fn split_twins(
    mesh: &PolyMesh,
    face_start: &[u32],
    corners: &[u32],
) -> Result<(Vec<u32>, Vec<u32>), SchemeError> {
    let old = mesh.connectivity();
    let n_old = mesh.corner_count();
    let total = corners.len();
    // Where each part starts in the new corner list.
    let mut edge_quad = vec![NONE; n_old];
    let mut at = n_old as u32;
    for (c, &t) in old.twin.iter().enumerate() {
        if t != NONE && (c as u32) < t {
            edge_quad[c] = at;
            at += 4;
        }
    }
    // For each old corner, the new half-edge h_j → h_{j+1} of its vertex face (NONE if the
    // vertex makes no face or h_j is the last of a boundary fan).
    // The vertex faces are the fans as [`split_faces`] laid them out after the edge quads; a
    // fan is open when its last corner follows a boundary edge.
    let mut vertex_edge = vec![NONE; n_old];
    let first_vertex_face = face_start.partition_point(|&s| s < at);
    for w in face_start[first_vertex_face..].windows(2) {
        let fan = &corners[w[0] as usize..w[1] as usize];
        let Some(&last) = fan.last() else { continue };
        let open = old.twin[mesh.prev(last) as usize] == NONE;
        for (j, &h) in fan.iter().enumerate() {
            if !(open && j + 1 == fan.len()) {
                vertex_edge[h as usize] = w[0] + j as u32;
            }
        }
    }
    let mut twin = crate::curve::buffer(total)?;
    twin.resize(total, NONE);
    let mut link = |a: u32, b: u32| {
        twin[a as usize] = b;
        twin[b as usize] = a;
    };
    for (c, &t) in old.twin.iter().enumerate() {
        let c32 = c as u32;
        if t == NONE || c32 > t {
            continue;
        }
        let q = edge_quad[c];
        link(c32, q); // face f's c → next(c) and the quad's next(c) → c
        link(t, q + 2); // face g's t → next(t) and the quad's next(t) → t
        // The quad's c → next(t): vertex face of v has next(t) → c.
        let e1 = vertex_edge[mesh.next(t) as usize];
        if e1 != NONE {
            link(q + 1, e1);
        }
        let e3 = vertex_edge[mesh.next(c32) as usize];
        if e3 != NONE {
            link(q + 3, e3);
        }
    }
    // The first outgoing half-edge of new vertex `c` is its corner in face-face order, `c`
    // itself; on the boundary it is the last one (in corner order) whose edge is a boundary
    // edge, and only the edge quads and vertex faces past the face-faces can add those.
    let mut vertex_out: Vec<u32> = (0..n_old as u32).collect();
    for (h, &t) in twin.iter().enumerate().skip(n_old) {
        if t == NONE {
            vertex_out[corners[h] as usize] = h as u32;
        }
    }
    Ok((twin, vertex_out))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::Names;
    use crate::mesh::shapes;

    /// The faces of the split, made as the module's documentation says with the mesh's own
    /// walks (`next`, `fan`), against [`split_faces`].
    /// Runs `check` on the cube, the open box and the pentagonal prism and on their first two
    /// splits.
    fn for_cages_and_their_splits(mut check: impl FnMut(&PolyMesh)) {
        for mesh in [
            shapes::cube(),
            shapes::open_box(),
            shapes::pentagonal_prism(),
        ] {
            let mut current = mesh;
            for _ in 0..3 {
                check(&current);
                current = split(&current, vec![[0.0; 3]; current.corner_count()]).expect("split");
            }
        }
    }

    #[test]
    fn split_faces_are_the_face_edge_and_vertex_faces() {
        for_cages_and_their_splits(|current| {
            let mut want: Vec<Vec<u32>> = (0..current.face_count())
                .map(|f| current.face_range(f).map(|c| c as u32).collect())
                .collect();
            let twin = &current.connectivity().twin;
            for c in 0..current.corner_count() as u32 {
                let t = twin[c as usize];
                if t != NONE && c < t {
                    want.push(vec![current.next(c), c, current.next(t), t]);
                }
            }
            let mut fan = Vec::new();
            for v in 0..current.vertices().len() as u32 {
                if !current.fan(v, &mut fan) || fan.len() >= 3 {
                    want.push(fan.clone());
                }
            }
            let (face_start, corners) = split_faces(current).expect("faces");
            let got: Vec<Vec<u32>> = face_start
                .windows(2)
                .map(|w| corners[w[0] as usize..w[1] as usize].to_vec())
                .collect();
            assert_eq!(got, want);
        });
    }

    #[test]
    fn structural_twins_equal_searched_ones() {
        for_cages_and_their_splits(|current| {
            let (face_start, corners) = split_faces(current).expect("faces");
            let built = split_connectivity(current, &face_start, &corners).expect("fast");
            let searched = Connectivity::build(
                current.corner_count(),
                &face_start,
                &corners,
                Names::NUMBERS,
            )
            .expect("build");
            assert_eq!(built.twin, searched.twin);
            assert_eq!(built.face_of, searched.face_of);
            // Each new vertex's first outgoing half-edge: its first corner, or on the
            // boundary its last corner on a boundary edge.
            let mut first = vec![NONE; current.corner_count()];
            for (h, &v) in corners.iter().enumerate() {
                let slot = &mut first[v as usize];
                if *slot == NONE || built.twin[h] == NONE {
                    *slot = h as u32;
                }
            }
            assert_eq!(built.vertex_out, first);
            // Fans may start anywhere inside; on the boundary at the boundary edge.
            for (v, (&a, &b)) in built
                .vertex_out
                .iter()
                .zip(&searched.vertex_out)
                .enumerate()
            {
                assert_eq!(
                    built.twin[a as usize] == NONE,
                    searched.twin[b as usize] == NONE,
                    "{v}"
                );
            }
        });
    }
}
