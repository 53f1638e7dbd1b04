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

use super::{Connectivity, NONE, PolyMesh};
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
    face_start.push(0u32);
    for f in 0..mesh.face_count() {
        out.extend(mesh.face_range(f).map(|c| c as u32));
        face_start.push(out.len() as u32);
    }
    for (c, &t) in conn.twin.iter().enumerate() {
        let c = c as u32;
        if t != NONE && c < t {
            out.extend([mesh.next(c), c, mesh.next(t), t]);
            face_start.push(out.len() as u32);
        }
    }
    let mut fan = Vec::new();
    for v in 0..mesh.vertices().len() as u32 {
        let boundary = mesh.fan(v, &mut fan);
        if !boundary || fan.len() >= 3 {
            out.extend_from_slice(&fan);
            face_start.push(out.len() as u32);
        }
    }
    Ok((face_start, out))
}

/// The split mesh's faces and connectivity, with `positions` (one per old corner).
pub fn split(mesh: &PolyMesh, positions: Vec<[f64; 3]>) -> Result<PolyMesh, SchemeError> {
    let (face_start, corners) = split_faces(mesh)?;
    let conn = Connectivity::build(positions.len(), &face_start, &corners)?;
    Ok(PolyMesh::from_parts(positions, face_start, corners, conn))
}
