//! What a mesh refinement holds at its peak, so that a refinement that cannot fit is refused
//! before it starts (as curves and nets reserve their buffers first).

use super::PolyMesh;
use super::refine::{MeshScheme, refined_vertex_count};
use crate::error::SchemeError;

/// The bytes a refinement holds at its peak, by part (saturating).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct MeshNeed {
    /// The control mesh.
    pub input: u128,
    /// The refined mesh and its normals.
    pub output: u128,
    /// What coexists with them: the last step's old mesh and its stencils or quad starts.
    pub working: u128,
}

impl MeshNeed {
    /// The total.
    pub fn total(&self) -> u128 {
        self.input
            .saturating_add(self.output)
            .saturating_add(self.working)
    }
}

/// The bytes of one chart while a step's stencils are gathered (its vertex and target lists
/// with their allocations, the shape it points to), counted once per new vertex: a boundary
/// vertex of one face is a chart of one new vertex.
const CHART_BYTES: u128 = 160;

/// The bytes a mesh of `vertices` vertices and `corners` face corners holds (positions, corner
/// lists, face and twin of each corner, one start per face at most, one half-edge per vertex).
fn mesh_bytes(vertices: u128, corners: u128) -> u128 {
    vertices
        .saturating_mul(28)
        .saturating_add(corners.saturating_mul(16))
}

/// What refining `mesh` `levels` times by `scheme` holds at its peak: the last step's old
/// mesh, its stencils if it holds them (per new vertex at most `(2ν + 1)²` entries of 12 bytes,
/// its start, where it came from, and a chart of its own, [`CHART_BYTES`]) or else the fast
/// path's quad start of each old corner (4 bytes), the new mesh and its normals.
pub fn mesh_need(mesh: &PolyMesh, levels: u32, scheme: &MeshScheme) -> MeshNeed {
    let input = mesh_bytes(mesh.vertices().len() as u128, mesh.corner_count() as u128);
    if levels == 0 {
        return MeshNeed {
            input,
            output: input,
            working: 0,
        };
    }
    let vertices = |l: u32| refined_vertex_count(mesh, l);
    let (v_before, v_out) = (vertices(levels - 1), vertices(levels));
    let (c_before, c_out) = (v_out, vertices(levels.saturating_add(1)));
    let stencils = if scheme.holds_stencils(levels - 1) {
        let window = (2 * scheme.window().nu + 1).pow(2) as u128;
        v_out.saturating_mul(window.saturating_mul(12).saturating_add(24 + CHART_BYTES))
    } else {
        c_before.saturating_mul(4)
    };
    MeshNeed {
        input,
        output: mesh_bytes(v_out, c_out).saturating_add(v_out.saturating_mul(24)),
        working: mesh_bytes(v_before, c_before).saturating_add(stencils),
    }
}

/// Needs up to this are not asked for ahead: a freed block below glibc's largest dynamic mmap
/// threshold (32 MiB) raises the threshold to its size, and the smaller blocks of the
/// refinement would then come from the heap, which keeps them after they are freed (2.4 MB
/// more peak for a 17 MB refinement, measured).
const PROBE_FROM: u128 = 64 << 20;

/// Refuses a refinement whose peak ([`mesh_need`]) the allocator cannot give, before any work:
/// a peak of more than [`PROBE_FROM`] is asked for once and given back, so a machine (or an
/// address-space limit) without room for it gets [`SchemeError::OutOfMemory`] instead of an
/// abort midway.
pub(super) fn check_memory(
    mesh: &PolyMesh,
    levels: u32,
    scheme: &MeshScheme,
) -> Result<(), SchemeError> {
    if levels == 0 {
        return Ok(());
    }
    let bytes = mesh_need(mesh, levels, scheme).total();
    if bytes <= PROBE_FROM {
        return Ok(());
    }
    let refused = SchemeError::OutOfMemory { bytes };
    let len = usize::try_from(bytes).map_err(|_| refused.clone())?;
    if len > isize::MAX as usize {
        return Err(refused);
    }
    let mut probe: Vec<u8> = Vec::new();
    probe.try_reserve_exact(len).map_err(|_| refused)?;
    Ok(())
}
