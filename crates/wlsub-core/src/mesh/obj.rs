//! OBJ polygon meshes: read with `tobj` (faces of any size, every object of the file in one
//! mesh), written with unit vertex normals and faces wound counter-clockwise seen from outside.
//!
//! Coordinates are read in `f64` (`tobj` with `use_f64`), so a file's numbers keep their digits.

use std::io::{self, Read, Write};

use thiserror::Error;

use super::PolyMesh;
use crate::error::SchemeError;
use crate::orient::{centroid_flux, vector_area};
use crate::output::{write_lines, write_vectors};
use crate::vec3::{cross, dot, sub};

/// The largest OBJ file read, in bytes.
pub const MAX_OBJ_BYTES: u64 = 1 << 30;

/// Why an OBJ mesh could not be read.
#[derive(Debug, Error)]
pub enum MeshReadError {
    /// The underlying reader failed.
    #[error("cannot read: {0}")]
    Io(io::Error),
    /// The file is not an OBJ polygon mesh.
    #[error("{0}")]
    Obj(String),
    /// The polygons do not make a mesh wlsub can refine.
    #[error("{0}")]
    Mesh(SchemeError),
}

/// The number of `v` (vertex position) lines of an OBJ text.
fn vertex_lines(text: &[u8]) -> usize {
    text.split(|&b| b == b'\n')
        .filter(|line| {
            let line = line.trim_ascii_start();
            line.first() == Some(&b'v') && line.get(1).is_some_and(u8::is_ascii_whitespace)
        })
        .count()
}

/// Reads an OBJ polygon mesh (module docs); points, lines, materials and texture coordinates
/// are ignored. Objects of one file are joined where their vertices coincide.
pub fn read_obj<R: Read>(reader: R) -> Result<PolyMesh, MeshReadError> {
    let mut bytes = Vec::new();
    reader
        .take(MAX_OBJ_BYTES + 1)
        .read_to_end(&mut bytes)
        .map_err(MeshReadError::Io)?;
    if bytes.len() as u64 > MAX_OBJ_BYTES {
        return Err(MeshReadError::Obj(format!(
            "the file is larger than {MAX_OBJ_BYTES} bytes, the limit of the OBJ reader"
        )));
    }
    let options = tobj::LoadOptions {
        single_index: false,
        triangulate: false,
        ignore_points: true,
        ignore_lines: true,
    };
    let (models, _) = tobj::load_obj_buf(&mut io::Cursor::new(&bytes), &options, |_| {
        Err(tobj::LoadError::OpenFileFailed)
    })
    .map_err(|e| MeshReadError::Obj(format!("not a valid OBJ polygon mesh: {e}")))?;
    let mut vertices: Vec<[f64; 3]> = Vec::new();
    let mut faces: Vec<Vec<u32>> = Vec::new();
    let mut seen: std::collections::HashMap<[u64; 3], u32> = Default::default();
    for (m, model) in models.iter().enumerate() {
        let mesh = &model.mesh;
        let mut local = Vec::with_capacity(mesh.positions.len() / 3);
        for p in mesh.positions.chunks_exact(3) {
            let key = [p[0].to_bits(), p[1].to_bits(), p[2].to_bits()];
            let index = match seen.get(&key) {
                Some(&i) if m > 0 => i,
                _ => {
                    vertices.push([p[0], p[1], p[2]]);
                    (vertices.len() - 1) as u32
                }
            };
            seen.entry(key).or_insert(index);
            local.push(index);
        }
        let map = |i: &u32| local.get(*i as usize).copied().unwrap_or(u32::MAX);
        if mesh.face_arities.is_empty() {
            for t in mesh.indices.chunks(3) {
                faces.push(t.iter().map(map).collect());
            }
        } else {
            let mut at = 0usize;
            for &n in &mesh.face_arities {
                let end = at.saturating_add(n as usize).min(mesh.indices.len());
                faces.push(mesh.indices[at..end].iter().map(map).collect());
                at = end;
            }
        }
    }
    if faces.is_empty() {
        return Err(MeshReadError::Obj(
            "the OBJ file has no faces (f lines)".to_owned(),
        ));
    }
    let declared = vertex_lines(&bytes);
    if declared > vertices.len() {
        return Err(MeshReadError::Mesh(SchemeError::InvalidInput(format!(
            "{} of the file's {declared} vertices are isolated: no face uses them",
            declared - vertices.len()
        ))));
    }
    PolyMesh::new(vertices, &faces).map_err(MeshReadError::Mesh)
}

/// Unit vertex normals: the sum of the area vectors (Newell) of the faces around each vertex,
/// normalised; `+z` where that sum vanishes.
pub fn vertex_normals(mesh: &PolyMesh) -> Vec<[f64; 3]> {
    let p = mesh.vertices();
    let mut normals = vec![[0.0; 3]; p.len()];
    for face in mesh.faces() {
        let n = face_area_vector(p, face);
        for &v in face {
            for d in 0..3 {
                normals[v as usize][d] += n[d];
            }
        }
    }
    for n in &mut normals {
        *n = unit_or_up(*n);
    }
    normals
}

/// The area vector of a face, from the fan of triangles about its first corner.
fn face_area_vector(p: &[[f64; 3]], face: &[u32]) -> [f64; 3] {
    let mut n = [0.0; 3];
    let o = p[face[0] as usize];
    for k in 1..face.len() - 1 {
        let t = cross(sub(p[face[k] as usize], o), sub(p[face[k + 1] as usize], o));
        for d in 0..3 {
            n[d] += 0.5 * t[d];
        }
    }
    n
}

fn unit_or_up(n: [f64; 3]) -> [f64; 3] {
    let len = dot(n, n).sqrt();
    if len > 0.0 && len.is_finite() {
        n.map(|x| x / len)
    } else {
        [0.0, 0.0, 1.0]
    }
}

/// Recomputes in `normals` (the [`vertex_normals`] of `mesh` before some vertices moved) the
/// normals the moved vertices reach, the vertices of their faces, with the same sums in the
/// same order, so the result is the same bits as [`vertex_normals`] of the moved mesh.
/// Returns the vertices recomputed, ascending.
/// (Normals of another mesh, of another length, are all recomputed.)
pub fn update_vertex_normals(
    mesh: &PolyMesh,
    normals: &mut Vec<[f64; 3]>,
    moved: &[u32],
) -> Vec<u32> {
    let p = mesh.vertices();
    if normals.len() != p.len() {
        *normals = vertex_normals(mesh);
        return (0..p.len() as u32).collect();
    }
    let conn = mesh.connectivity();
    let faces_of = |v: u32, fan: &mut Vec<u32>, faces: &mut Vec<u32>| {
        faces.clear();
        mesh.fan(v, fan);
        faces.extend(fan.iter().map(|&h| conn.face_of[h as usize]));
        faces.sort_unstable();
    };
    let (mut fan, mut faces) = (Vec::new(), Vec::new());
    let mut reached = Vec::new();
    for &v in moved {
        faces_of(v, &mut fan, &mut faces);
        for &f in &faces {
            reached.extend_from_slice(mesh.face(f as usize));
        }
    }
    reached.sort_unstable();
    reached.dedup();
    for &v in &reached {
        faces_of(v, &mut fan, &mut faces);
        let mut n = [0.0; 3];
        for &f in &faces {
            let a = face_area_vector(p, mesh.face(f as usize));
            for d in 0..3 {
                n[d] += a[d];
            }
        }
        normals[v as usize] = unit_or_up(n);
    }
    reached
}

/// Whether the mesh faces outward or up; `None` when it cannot tell (a degenerate mesh).
///
/// As [`crate::orient`] for grids: the flux `Σ_t (x_t − m)·A_t` of the position about the area
/// centroid is positive when the faces look away from the inside (`3V` on a closed mesh, and
/// positive for an open box or a bowl whose faces look out); where it vanishes against the
/// area (a flat sheet) the total vector area's `z`, or its largest component, must be positive.
pub fn faces_outward(mesh: &PolyMesh) -> Option<bool> {
    let triangles = mesh.triangles();
    let flux = centroid_flux(mesh.vertices(), &triangles);
    let area: f64 = triangles
        .iter()
        .map(|t| {
            let p = |i: usize| mesh.vertices()[t[i] as usize];
            let c = cross(sub(p(1), p(0)), sub(p(2), p(0)));
            0.5 * dot(c, c).sqrt()
        })
        .sum();
    if mesh.is_closed() || flux.abs() > 1e-6 * area.powf(1.5) {
        return (flux != 0.0 && flux.is_finite()).then_some(flux > 0.0);
    }
    crate::orient::faces_up(vector_area(mesh.vertices(), &triangles))
}

/// Turns the mesh over where it faces inward (or down), then once more when `flip`; returns
/// whether it was turned.
pub fn orient_mesh(mesh: &mut PolyMesh, flip: bool) -> bool {
    let turn = (faces_outward(mesh) == Some(false)) != flip;
    if turn {
        mesh.reverse_winding();
    }
    turn
}

/// Writes `mesh` as OBJ: `v` lines, one unit `vn` per vertex (from [`vertex_normals`]) and
/// `f v//vn` faces as wound (orient first with [`orient_mesh`]).
pub fn write_mesh_obj<W: Write>(mut w: W, name: &str, mesh: &PolyMesh) -> io::Result<()> {
    let normals = vertex_normals(mesh);
    writeln!(w, "o {name}")?;
    // The lines are formatted on the pool, in order (`write_lines`).
    let vertices = mesh.vertices();
    write_lines(&mut w, vertices.len(), |i, buf| {
        let p = vertices[i];
        if p.iter().any(|c| !c.is_finite()) {
            return Err(io::Error::new(
                io::ErrorKind::InvalidData,
                format!("vertex {} is not finite", i + 1),
            ));
        }
        writeln!(buf, "v {} {} {}", p[0], p[1], p[2])
    })?;
    write_vectors(&mut w, "vn", &normals)?;
    write_lines(&mut w, mesh.face_count(), |f, buf| {
        buf.push(b'f');
        for &v in mesh.face(f) {
            write!(buf, " {0}//{0}", v as u64 + 1)?;
        }
        buf.push(b'\n');
        Ok(())
    })
}
