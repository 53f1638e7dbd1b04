//! The mesh path of the surface cache: the document's control mesh refined by each scheme as a
//! [`MeshRefinement`], whose local update follows a moved control vertex (bit for bit the
//! refinement from scratch), triangulated with unit vertex normals for the renderer.
//!
//! After a local update the positions the move reached are converted to `f32` again and the
//! normals of the vertices around them recomputed (the same bits as recomputing them all),
//! and the range of vertices whose
//! buffers changed is logged for a partial upload.

use std::sync::Arc;

use wlsub_core::SurfaceParams;
use wlsub_core::mesh::obj::{update_vertex_normals, vertex_normals};
use wlsub_core::mesh::{MeshRefinement, PolyMesh};

use super::{SurfaceResult, to_f32};
use crate::buffers::{next_revision, single_difference};
use crate::document::{ComparedSurfaceScheme, MeshCage, edges_of};

/// The most triangles of the level the occlusion of control vertices is tested against.
pub const MAX_OCCLUDER_TRIANGLES: usize = 4096;

/// A refined control mesh and the unit normals of its finest level.
#[derive(Clone, Debug)]
pub struct MeshSurface {
    refinement: MeshRefinement,
    normals: Vec<[f64; 3]>,
}

impl MeshSurface {
    /// The refinement (every level, the control mesh first).
    pub fn refinement(&self) -> &MeshRefinement {
        &self.refinement
    }

    /// The unit vertex normals of the finest level.
    pub fn normals(&self) -> &[[f64; 3]] {
        &self.normals
    }

    /// The finest level with at most [`MAX_OCCLUDER_TRIANGLES`] triangles (the control mesh
    /// if none is that coarse): what hides control vertices in the views.
    pub fn occluder_level(&self) -> &PolyMesh {
        let levels = self.refinement.levels();
        levels
            .iter()
            .rev()
            .find(|m| m.corner_count() - 2 * m.face_count() <= MAX_OCCLUDER_TRIANGLES)
            .unwrap_or(&levels[0])
    }
}

/// What a refined mesh depends on.
#[derive(Clone, Debug, PartialEq)]
pub(super) struct MeshKey {
    cage: MeshCage,
    params: SurfaceParams,
    levels: u32,
    start_level: u32,
}

impl MeshKey {
    pub(super) fn of(cage: &MeshCage, s: &ComparedSurfaceScheme) -> Self {
        MeshKey {
            cage: cage.clone(),
            params: s.params.clone(),
            levels: s.levels,
            start_level: s.start_level,
        }
    }

    fn same_scheme(&self, s: &ComparedSurfaceScheme) -> bool {
        self.params == s.params && self.levels == s.levels && self.start_level == s.start_level
    }

    /// Whether the key's cage is `cage`, vertex for vertex.
    pub(super) fn same_cage(&self, cage: &MeshCage) -> bool {
        self.cage == *cage
    }

    pub(super) fn is_for(&self, cage: &MeshCage, s: &ComparedSurfaceScheme) -> bool {
        self.same_scheme(s) && self.cage == *cage
    }

    /// The one vertex in which `cage` differs from the key, everything else being the same.
    pub(super) fn single_move(&self, cage: &MeshCage, s: &ComparedSurfaceScheme) -> Option<usize> {
        if !self.same_scheme(s) || self.cage.faces != cage.faces || self.cage.name != cage.name {
            return None;
        }
        single_difference(&self.cage.vertices, &cage.vertices)
    }

    pub(super) fn set_vertex(&mut self, v: usize, p: [f64; 3]) {
        if let Some(q) = self.cage.vertices.get_mut(v) {
            *q = p;
        }
    }
}

impl SurfaceResult {
    /// The buffers of a refined mesh.
    pub(super) fn from_mesh(refinement: MeshRefinement) -> Self {
        let finest = refinement.finest();
        let normals = vertex_normals(finest);
        let triangles: Vec<u32> = finest.triangles().into_iter().flatten().collect();
        let wire = edges_of(finest.faces());
        SurfaceResult {
            positions: to_f32(finest.vertices()),
            normals: to_f32(&normals),
            triangles: Arc::new(triangles),
            wire: Arc::new(wire),
            revision: next_revision(),
            mesh: Some(MeshSurface {
                refinement,
                normals,
            }),
            ..SurfaceResult::default()
        }
    }

    /// The refined control mesh, when the document's control is a mesh.
    pub fn mesh_surface(&self) -> Option<&MeshSurface> {
        self.mesh.as_ref()
    }

    /// Follows a move of control vertex `v` to `p` with the refinement's local update; false,
    /// changing nothing, when that is not possible.
    pub(super) fn move_mesh_vertex(&mut self, v: usize, p: [f64; 3]) -> bool {
        let Some(surface) = self.mesh.as_mut() else {
            return false;
        };
        let Ok(change) = surface.refinement.move_vertex(v, p) else {
            return false;
        };
        let finest = surface.refinement.finest();
        let reached = update_vertex_normals(finest, &mut surface.normals, change.finest());
        let n = finest.vertices().len();
        if self.positions.len() != n || self.normals.len() != n {
            return false;
        }
        let mut dirty: Option<(usize, usize)> = None;
        let mut mark = |i: usize| {
            dirty = Some(dirty.map_or((i, i + 1), |(a, b)| (a.min(i), b.max(i + 1))));
        };
        let positions = Arc::make_mut(&mut self.positions);
        for &i in change.finest() {
            let i = i as usize;
            if let (Some(d), Some(s)) = (positions.get_mut(i), finest.vertices().get(i)) {
                *d = s.map(|x| x as f32);
                mark(i);
            }
        }
        let normals = Arc::make_mut(&mut self.normals);
        for &i in &reached {
            let i = i as usize;
            if let (Some(d), Some(s)) = (normals.get_mut(i), surface.normals.get(i)) {
                let s = s.map(|x| x as f32);
                if *d != s {
                    *d = s;
                    mark(i);
                }
            }
        }
        if let Some((a, b)) = dirty {
            self.changes.push(self.revision, a..b);
            self.revision = next_revision();
        }
        true
    }
}

#[cfg(test)]
mod tests {
    use crate::document::{Document, MeshRecipe};
    use crate::surfaces::cache::SurfaceCache;

    #[test]
    fn a_moved_cage_vertex_logs_every_changed_buffer_entry_and_matches_a_fresh_cache() {
        let mut doc = Document::example();
        let sphere = MeshRecipe::NoisySphere {
            n: 6,
            sigma: 0.0,
            outliers: 0,
            outlier_scale: 1.0,
            seed: 1,
        };
        doc.surfaces.mesh = Some(sphere.cage().expect("sphere"));
        let mut cache = SurfaceCache::default();
        assert!(cache.update(&doc, false));
        assert!(!cache.update(&doc, false), "nothing left to do");
        let schemes = doc.surfaces.schemes.len();
        let before: Vec<_> = (0..schemes)
            .map(|s| {
                let r = cache.result(s).expect("result");
                (
                    r.revision(),
                    r.gpu_positions().to_vec(),
                    r.gpu_normals().to_vec(),
                )
            })
            .collect();
        if let Some(m) = doc.surfaces.mesh.as_mut() {
            m.vertices[7] = m.vertices[7].map(|x| 1.3 * x);
        }
        let locals = cache.local_updates();
        assert!(cache.update(&doc, true));
        assert_eq!(cache.local_updates(), locals + schemes as u64);
        let mut fresh = SurfaceCache::default();
        fresh.update(&doc, false);
        for (s, (revision, positions, normals)) in before.iter().enumerate() {
            let (a, b) = (cache.result(s).expect("a"), fresh.result(s).expect("b"));
            assert_eq!(a.gpu_positions(), b.gpu_positions());
            assert_eq!(a.gpu_normals(), b.gpu_normals());
            assert_eq!(a.triangles, b.triangles);
            let dirty = a.changes.dirty_since(*revision).expect("logged");
            let changed: Vec<usize> = (0..positions.len())
                .filter(|&i| {
                    positions[i] != a.gpu_positions()[i] || normals[i] != a.gpu_normals()[i]
                })
                .collect();
            assert!(!changed.is_empty());
            assert!(changed.iter().all(|i| dirty.contains(i)), "{dirty:?}");
            // A local change: the vertex reaches part of the refined sphere, not all of it.
            assert!(
                changed.len() < positions.len(),
                "{} of {}",
                changed.len(),
                positions.len()
            );
        }
        // Back to the net: refined from scratch as a net.
        doc.surfaces.mesh = None;
        assert!(cache.update(&doc, false));
        assert!(cache.result(0).and_then(|r| r.grid()).is_some());
        assert!(cache.result(0).and_then(|r| r.mesh_surface()).is_none());
    }

    /// A scheme setting that cannot be refined leaves the last good surface of the same cage on
    /// show; a cage that cannot be refined (a new one, or the old one moved) shows none: a
    /// surface of another cage would show what is not there.
    #[test]
    fn failures_show_the_last_surface_of_the_same_cage_only() {
        let sphere = |n| {
            MeshRecipe::NoisySphere {
                n,
                sigma: 0.0,
                outliers: 0,
                outlier_scale: 1.0,
                seed: 1,
            }
            .cage()
            .expect("sphere")
        };
        let mut doc = Document::example();
        doc.surfaces.mesh = Some(sphere(20));
        doc.surfaces.schemes.truncate(1);
        doc.surfaces.schemes[0].levels = 2;
        let mut cache = SurfaceCache::default();
        cache.update(&doc, false);
        let shown = |cache: &SurfaceCache| cache.result(0).expect("result").has_mesh();
        let error = |cache: &SurfaceCache| cache.result(0).expect("result").error.clone();
        assert!(shown(&cache) && error(&cache).is_none());
        // 9 600 corners · 4^5 vertices at 6 levels: more than the editor refines.
        doc.surfaces.schemes[0].levels = 6;
        cache.update(&doc, false);
        let e = error(&cache).expect("too many points");
        assert!(e.contains("use fewer levels, or `wlsub refine`"), "{e}");
        assert!(shown(&cache), "the sphere's last surface stays");
        // Another cage at the same setting: nothing of the first one's surface is left.
        doc.surfaces.mesh = Some(sphere(21));
        cache.update(&doc, false);
        assert!(error(&cache).is_some() && !shown(&cache));
        // Back to a level that refines: the new cage's own surface.
        doc.surfaces.schemes[0].levels = 2;
        cache.update(&doc, false);
        assert!(error(&cache).is_none() && shown(&cache));
        // The cage moved while the setting fails: its old surface would be out of date.
        doc.surfaces.schemes[0].levels = 6;
        cache.update(&doc, false);
        assert!(shown(&cache));
        if let Some(m) = doc.surfaces.mesh.as_mut() {
            m.vertices[0][2] += 0.5;
        }
        cache.update(&doc, false);
        assert!(error(&cache).is_some() && !shown(&cache));
    }
}
