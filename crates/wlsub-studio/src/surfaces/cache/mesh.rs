//! The mesh path of the surface cache: the document's control mesh refined by each scheme as a
//! [`MeshRefinement`], whose local update follows a moved control vertex (bit for bit the
//! refinement from scratch), triangulated with unit vertex normals for the renderer.
//!
//! After a local update the positions the move reached are converted to `f32` again and the
//! normals of the vertices around them recomputed (the same bits as recomputing them all); the
//! changed vertices, which lie scattered over the buffer (a level numbers its vertices by the
//! corners of the level before), and the wireframe segments they end are logged as ranges for
//! partial uploads.
//!
//! During a drag of a mesh finer than its views can show (more vertices than the drag budget)
//! the buffers draw a coarser level of the same refinement, which every move updates anyway;
//! the finest level is drawn again when the drag ends.

use std::sync::Arc;

use wlsub_core::SurfaceParams;
use wlsub_core::mesh::obj::{LocalNormals, folded_warning, size_warning, vertex_normals};
use wlsub_core::mesh::{IndexMarks, MeshRefinement, PolyMesh};

use super::{SurfaceResult, displayed, to_display, to_f32};
use crate::buffers::{ChangeLog, index_ranges, next_revision, single_difference};
use crate::document::{ComparedSurfaceScheme, MeshCage};

/// The most triangles of the level the occlusion of control vertices is tested against.
pub const MAX_OCCLUDER_TRIANGLES: usize = 4096;

/// A refined control mesh and the unit normals of its finest level.
#[derive(Clone, Debug)]
pub struct MeshSurface {
    refinement: MeshRefinement,
    normals: Vec<[f64; 3]>,
    /// The faces about the finest level's vertices, read at the first move.
    local_normals: LocalNormals,
    /// The edges of each level.
    edge_counts: Vec<usize>,
    drawn: Drawn,
    /// The scheme's parameters, which its size warning names.
    params: SurfaceParams,
}

/// The level the buffers draw: its index, its normals when it is not the finest, and for each
/// of its vertices the wireframe segments that end there (offsets, then segment indices).
#[derive(Clone, Debug, Default)]
struct Drawn {
    level: usize,
    normals: Vec<[f64; 3]>,
    /// The faces about the drawn level's vertices when it is not the finest.
    local_normals: LocalNormals,
    segment_start: Vec<u32>,
    segments: Vec<u32>,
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

    /// The level the buffers draw (the finest one but during the drag of a fine mesh).
    pub fn drawn_level(&self) -> usize {
        self.drawn.level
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

    fn finest_level(&self) -> usize {
        self.refinement.levels().len() - 1
    }

    /// The unit normals of the drawn level.
    fn drawn_normals(&self) -> &[[f64; 3]] {
        if self.drawn.level == self.finest_level() {
            &self.normals
        } else {
            &self.drawn.normals
        }
    }
}

/// What a view can follow during a drag: `points` buffer entries (vertices, and wireframe
/// segments when the wireframe is drawn: a segment costs what a vertex does, two vertices'
/// positions, as a vertex has a position and a normal).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct DragBudget {
    /// The most vertices (and segments) a drag follows live.
    pub points: usize,
    /// Whether the wireframe is drawn.
    pub wireframe: bool,
}

impl MeshSurface {
    /// The level drawn during a drag under `budget`: the finest whose vertices (and edges,
    /// with the wireframe) fit it, and at least level 1 (the coarsest refined one).
    fn drag_level(&self, budget: DragBudget) -> usize {
        let levels = self.refinement.levels();
        let cost = |k: usize| {
            let edges = if budget.wireframe {
                self.edge_counts.get(k).copied().unwrap_or(0)
            } else {
                0
            };
            levels[k].vertices().len() + edges
        };
        let finest = levels.len() - 1;
        if finest == 0 || cost(finest) <= budget.points {
            return finest;
        }
        (1..finest)
            .rev()
            .find(|&k| cost(k) <= budget.points)
            .unwrap_or(1)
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
    /// The buffers of a refined mesh, drawing its finest level.
    pub(super) fn from_mesh(
        refinement: MeshRefinement,
        params: SurfaceParams,
        origin: [f64; 3],
    ) -> Self {
        let normals = vertex_normals(refinement.finest());
        let level = refinement.levels().len() - 1;
        let edge_counts = refinement
            .levels()
            .iter()
            .map(PolyMesh::edge_count)
            .collect();
        let mut result = SurfaceResult {
            mesh: Some(MeshSurface {
                refinement,
                normals,
                local_normals: LocalNormals::default(),
                edge_counts,
                drawn: Drawn::default(),
                params,
            }),
            origin,
            ..SurfaceResult::default()
        };
        result.draw_mesh_level(level);
        result.count_folds();
        result
    }

    /// Counts the folded faces of the finest level (see [`SurfaceResult::folded`]).
    fn count_folds(&mut self) {
        self.folded = self
            .mesh
            .as_ref()
            .and_then(|m| folded_warning(m.refinement.finest(), &m.normals));
        self.size = self.mesh.as_ref().and_then(|m| {
            size_warning(&m.refinement.levels()[0], m.refinement.finest(), &m.params)
        });
        self.folds_stale = false;
    }

    /// Counts the folded faces again if a drag moved the mesh since they were counted;
    /// returns whether it did.
    pub(super) fn recount_stale_folds(&mut self) -> bool {
        let stale = self.folds_stale;
        if stale {
            self.count_folds();
        }
        stale
    }

    /// Makes every buffer again from what it draws (the level of a mesh drawn, the drag
    /// preview of a net), under a fresh revision: after the origin moved.
    pub(super) fn redraw(&mut self) {
        match self.mesh.as_ref().map(|m| m.drawn.level) {
            Some(level) => self.draw_mesh_level(level),
            None => self.rebuild_buffers(),
        }
    }

    /// Makes every buffer again from level `level` of the refined mesh, under a fresh revision.
    fn draw_mesh_level(&mut self, level: usize) {
        let Some(surface) = self.mesh.as_mut() else {
            return;
        };
        let level = level.min(surface.finest_level());
        let mesh = &surface.refinement.levels()[level];
        surface.drawn.normals = if level == surface.finest_level() {
            Vec::new()
        } else {
            vertex_normals(mesh)
        };
        surface.drawn.level = level;
        surface.drawn.local_normals = LocalNormals::default();
        let wire = mesh.edges();
        // The segments of each vertex, counted, then filled in (as compressed rows).
        let n = mesh.vertices().len();
        let mut start = vec![0u32; n + 1];
        for e in &wire {
            for &v in e {
                start[v as usize + 1] += 1;
            }
        }
        for v in 0..n {
            start[v + 1] += start[v];
        }
        let mut fill = start.clone();
        let mut of_vertex = vec![0u32; start[n] as usize];
        for (i, e) in wire.iter().enumerate() {
            for &v in e {
                of_vertex[fill[v as usize] as usize] = i as u32;
                fill[v as usize] += 1;
            }
        }
        surface.drawn.segment_start = start;
        surface.drawn.segments = of_vertex;
        let mesh = &surface.refinement.levels()[level];
        self.positions = to_display(mesh.vertices(), self.origin);
        self.normals = to_f32(surface.drawn_normals());
        self.triangles = Arc::new(mesh.triangles().into_iter().flatten().collect());
        self.wire = Arc::new(wire);
        self.revision = next_revision();
        self.changes = ChangeLog::default();
        self.wire_changes = ChangeLog::default();
    }

    /// The refined control mesh, when the document's control is a mesh.
    pub fn mesh_surface(&self) -> Option<&MeshSurface> {
        self.mesh.as_ref()
    }

    /// Follows a move of control vertex `v` to `p` with the refinement's local update; false,
    /// changing nothing, when that is not possible. With a `drag_budget` (during a drag) the
    /// buffers draw the finest level that fits it.
    pub(super) fn move_mesh_vertex(
        &mut self,
        v: usize,
        p: [f64; 3],
        drag_budget: Option<DragBudget>,
    ) -> bool {
        let Some(surface) = self.mesh.as_mut() else {
            return false;
        };
        let Ok(change) = surface.refinement.move_vertex(v, p) else {
            return false;
        };
        let reached_finest = surface.local_normals.update(
            surface.refinement.finest(),
            &mut surface.normals,
            change.finest(),
        );
        let finest = surface.finest_level();
        let level = drag_budget.map_or(finest, |b| surface.drag_level(b));
        if drag_budget.is_some() {
            self.folds_stale = true;
        } else {
            self.count_folds();
        }
        let Some(surface) = self.mesh.as_mut() else {
            return false;
        };
        let n = surface.refinement.levels()[level].vertices().len();
        if level != surface.drawn.level || self.positions.len() != n || self.normals.len() != n {
            self.draw_mesh_level(level);
            return true;
        }
        let moved = change.levels.get(level).map_or(&[][..], Vec::as_slice);
        let mesh = &surface.refinement.levels()[level];
        let reached = if level == finest {
            reached_finest
        } else {
            let drawn = &mut surface.drawn;
            drawn.local_normals.update(mesh, &mut drawn.normals, moved)
        };
        let positions = Arc::make_mut(&mut self.positions);
        for &i in moved {
            let i = i as usize;
            if let (Some(d), Some(&s)) = (positions.get_mut(i), mesh.vertices().get(i)) {
                *d = displayed(s, self.origin);
            }
        }
        let normals = Arc::make_mut(&mut self.normals);
        let drawn_normals = surface.drawn_normals();
        for &i in &reached {
            let i = i as usize;
            if let (Some(d), Some(s)) = (normals.get_mut(i), drawn_normals.get(i)) {
                *d = s.map(|x| x as f32);
            }
        }
        // What the buffers changed in: the moved positions, the recomputed normals, and the
        // wireframe segments that end at a moved vertex.
        let mut marks = IndexMarks::default();
        let vertices = marks.distinct_ascending(n, moved.iter().chain(&reached).copied());
        let drawn = &surface.drawn;
        let segments = marks.distinct_ascending(
            self.wire.len(),
            moved
                .iter()
                .filter_map(|&i| {
                    let (a, b) = (
                        *drawn.segment_start.get(i as usize)?,
                        *drawn.segment_start.get(i as usize + 1)?,
                    );
                    drawn.segments.get(a as usize..b as usize)
                })
                .flatten()
                .copied(),
        );
        let ranges = |v: Vec<u32>| index_ranges(v.into_iter().map(|i| i as usize));
        self.changes.push_ranges(self.revision, ranges(vertices));
        self.wire_changes
            .push_ranges(self.revision, ranges(segments));
        self.revision = next_revision();
        true
    }

    /// Draws the finest level again after a drag drew a coarser one; returns whether it did.
    pub(super) fn end_mesh_preview(&mut self) -> bool {
        match &self.mesh {
            Some(m) if m.drawn.level != m.finest_level() => {
                let finest = m.finest_level();
                self.draw_mesh_level(finest);
                true
            }
            _ => false,
        }
    }
}

#[cfg(test)]
mod tests {
    use wlsub_core::mesh::obj::vertex_normals;

    use crate::document::{Document, MeshRecipe};
    use crate::surfaces::cache::{SurfaceCache, to_f32};

    /// The wireframe as the renderer draws it: each segment's two end positions.
    fn wire_instances(r: &super::SurfaceResult) -> Vec<[[f32; 3]; 2]> {
        let p = r.gpu_positions();
        r.wire
            .iter()
            .map(|&[a, b]| [p[a as usize], p[b as usize]])
            .collect()
    }

    /// A drag of a cage finer than the view draws the finest level that fits the drag budget
    /// (with the wireframe its edges count too), updated in place with only the changed
    /// vertices and segments logged; the end of the drag draws the finest level again, equal to
    /// a fresh cache's.
    /// The panel warns of folded faces as `wlsub refine` does (the same count on the cube),
    /// recounted after a typed move and when a drag lets go, not during the drag.
    #[test]
    fn folded_faces_are_counted_when_refined_and_when_a_drag_lets_go() {
        let mut doc = Document::example();
        doc.surfaces.mesh = Some(MeshRecipe::Cube.cage().expect("cube"));
        doc.surfaces.schemes.truncate(1);
        doc.surfaces.schemes[0].params = wlsub_core::SurfaceParams::default();
        doc.surfaces.schemes[0].levels = 1;
        let folded = |cache: &SurfaceCache| cache.result(0).expect("result").folded.clone();
        let mut cache = SurfaceCache::default();
        cache.update(&doc, false);
        // The odd plane fit folds the cube's 12 edge quads at level 1 (6 + 12 + 8 faces).
        let w = folded(&cache).expect("folded faces at level 1");
        assert!(w.starts_with("12 of the 26 faces are folded over"), "{w}");
        doc.surfaces.schemes[0].levels = 3;
        cache.update(&doc, false);
        assert_eq!(folded(&cache), None);
        // By then it has shrunk the cube to about a quarter of its size, which the panel says
        // as `wlsub refine` does.
        let size = cache.result(0).expect("result").size.clone();
        assert!(
            size.as_deref().is_some_and(
                |w| w.starts_with("the refined surface is 26% of the size of its cage")
            ),
            "{size:?}"
        );
        // A corner pulled through the cube folds the refined surface around it.
        let pull = |doc: &mut Document, p: [f64; 3]| {
            if let Some(m) = doc.surfaces.mesh.as_mut() {
                m.vertices[0] = p;
            }
        };
        let corner = doc.surfaces.mesh.as_ref().expect("cube").vertices[0];
        pull(&mut doc, corner.map(|x| -3.0 * x));
        assert!(cache.update(&doc, true));
        assert_eq!(folded(&cache), None, "a drag does not recount");
        assert!(cache.update(&doc, false), "letting go recounts");
        let w = folded(&cache).expect("folded after the pull");
        let mut fresh = SurfaceCache::default();
        fresh.update(&doc, false);
        assert_eq!(folded(&fresh).as_deref(), Some(w.as_str()));
        // A typed move back unfolds it at once.
        pull(&mut doc, corner);
        assert!(cache.update(&doc, false));
        assert_eq!(folded(&cache), None);
        assert!(!cache.update(&doc, false), "nothing left to recount");
    }

    #[test]
    fn a_drag_of_a_fine_cage_draws_a_coarser_level_and_logs_only_what_changed() {
        let mut doc = Document::example();
        let sphere = MeshRecipe::NoisySphere {
            n: 8,
            sigma: 0.02,
            outliers: 0,
            outlier_scale: 1.0,
            seed: 3,
        };
        doc.surfaces.mesh = Some(sphere.cage().expect("sphere"));
        doc.surfaces.schemes.truncate(1);
        doc.surfaces.schemes[0].levels = 3;
        for wireframe in [true, false] {
            doc.surfaces.view.wireframe = wireframe;
            let mut cache = SurfaceCache::default();
            // A drag in 320×320 pixels follows 6 400 points. The sphere's 384 quads make
            // 1 536, 6 144 and 24 576 vertices at levels 1 to 3, and twice as many edges:
            // level 1 fits with its wireframe (1 536 + 3 072), level 2 without.
            cache.set_view_size(320.0, 320.0);
            assert_eq!(cache.drag_budget(), 6400);
            cache.update(&doc, false);
            let r = cache.result(0).expect("result");
            assert!(!r.is_preview());
            assert_eq!(r.gpu_positions().len(), 24_576);
            let level = if wireframe { 1 } else { 2 };
            for step in 0..4 {
                let r = cache.result(0).expect("result");
                let before = (
                    r.revision(),
                    r.gpu_positions().to_vec(),
                    r.gpu_normals().to_vec(),
                    wire_instances(r),
                );
                if let Some(m) = doc.surfaces.mesh.as_mut() {
                    m.vertices[7][2] += 0.05;
                    m.vertices[7][0] -= 0.02;
                }
                assert!(cache.update(&doc, true));
                let r = cache.result(0).expect("result");
                let m = r.mesh_surface().expect("mesh");
                assert!(r.is_preview(), "wireframe {wireframe}, step {step}");
                assert_eq!(m.drawn_level(), level);
                // The drawn buffers are that level of the moved cage refined from scratch.
                let mut fresh = SurfaceCache::default();
                fresh.update(&doc, false);
                let f = fresh
                    .result(0)
                    .and_then(|r| r.mesh_surface())
                    .expect("fresh");
                let want = &f.refinement().levels()[level];
                assert_eq!(
                    r.gpu_positions(),
                    super::to_display(want.vertices(), [0.0; 3]).as_slice()
                );
                assert_eq!(r.gpu_normals(), to_f32(&vertex_normals(want)).as_slice());
                assert_eq!(*r.wire, want.edges());
                assert_eq!(*r.triangles, want.triangles().concat());
                // The finest level and its normals follow too (for the panel and exports).
                assert_eq!(m.refinement().finest(), f.refinement().finest());
                assert_eq!(m.normals(), f.normals());
                if step == 0 {
                    // The switch to the coarser level replaces every buffer.
                    assert_ne!(before.1.len(), r.gpu_positions().len());
                    assert!(r.changes.dirty_ranges_since(before.0).is_none());
                    continue;
                }
                let vertices = r.changes.dirty_ranges_since(before.0).expect("logged");
                let segments = r.wire_changes.dirty_ranges_since(before.0).expect("logged");
                let within = |ranges: &[std::ops::Range<usize>], i: usize| {
                    ranges.iter().any(|x| x.contains(&i))
                };
                let after = (r.gpu_positions(), r.gpu_normals(), wire_instances(r));
                let changed: Vec<usize> = (0..after.0.len())
                    .filter(|&i| before.1[i] != after.0[i] || before.2[i] != after.1[i])
                    .collect();
                assert!(!changed.is_empty());
                assert!(changed.iter().all(|&i| within(&vertices, i)));
                let moved: Vec<usize> = (0..after.2.len())
                    .filter(|&i| before.3[i] != after.2[i])
                    .collect();
                assert!(!moved.is_empty());
                assert!(moved.iter().all(|&i| within(&segments, i)));
                // Partial: the ranges hold a small part of the buffers.
                let logged: usize = vertices.iter().map(|x| x.len()).sum();
                let logged_segments: usize = segments.iter().map(|x| x.len()).sum();
                assert!(4 * logged < after.0.len(), "{logged} of {}", after.0.len());
                assert!(
                    4 * logged_segments < after.2.len(),
                    "{logged_segments} of {}",
                    after.2.len()
                );
            }
            // The end of the drag: the finest level, as a fresh cache draws it.
            assert!(cache.update(&doc, false));
            let mut fresh = SurfaceCache::default();
            fresh.update(&doc, false);
            let (a, b) = (cache.result(0).expect("a"), fresh.result(0).expect("b"));
            assert!(!a.is_preview());
            assert_eq!(a.gpu_positions(), b.gpu_positions());
            assert_eq!(a.gpu_normals(), b.gpu_normals());
            assert_eq!(a.triangles, b.triangles);
            assert_eq!(a.wire, b.wire);
            assert!(!cache.update(&doc, false), "nothing left to do");
            // The control cage's buffers followed the moves in place.
            let (a, b) = (
                cache.net.as_ref().expect("a"),
                fresh.net.as_ref().expect("b"),
            );
            assert!(a.core.is_some());
            assert_eq!(a.cage, b.cage);
            assert_eq!(a.positions, b.positions);
            assert_eq!(a.segments, b.segments);
            assert_eq!(a.normals, b.normals);
        }
    }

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
    fn a_fit_of_lower_degree_near_a_boundary_is_a_warning_as_on_the_command_line() {
        let mut doc = Document::example();
        doc.surfaces.schemes.truncate(1);
        let params = &mut doc.surfaces.schemes[0].params.curve;
        (params.window, params.nu, params.basis) = (
            wlsub_core::WindowKind::Even,
            2,
            wlsub_core::Basis::Polynomial { degree: 2 },
        );
        let warning = |doc: &Document| {
            let mut cache = SurfaceCache::default();
            cache.update(doc, false);
            let r = cache.result(0).expect("result");
            assert!(r.error.is_none(), "{:?}", r.error);
            r.warning.clone()
        };
        // The quad sphere's neighbourhoods all hold the 6 points a quadric needs; the open
        // box's boundary corners do not.
        doc.surfaces.mesh = Some(
            MeshRecipe::NoisySphere {
                n: 4,
                sigma: 0.0,
                outliers: 0,
                outlier_scale: 1.0,
                seed: 1,
            }
            .cage()
            .expect("sphere"),
        );
        assert_eq!(warning(&doc), None);
        doc.surfaces.mesh = Some(MeshRecipe::OpenBox.cage().expect("open box"));
        let w = warning(&doc).expect("a warning");
        assert!(w.contains("fitted with a lower degree"), "{w}");
    }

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
        // A weight too narrow for the cage's neighbourhoods: the setting fails and the
        // sphere's last surface stays, as the refusal says "unchanged".
        let good = doc.surfaces.schemes[0].params.clone();
        let mut narrow = good.clone();
        narrow.curve.weight = wlsub_core::Weight::Gaussian { sigma: 0.01 };
        doc.surfaces.schemes[0].params = narrow.clone();
        cache.update(&doc, false);
        let e = error(&cache).expect("too narrow");
        assert!(e.contains("widen the weight"), "{e}");
        assert!(shown(&cache), "the sphere's last surface stays");
        // Another cage at the same setting: nothing of the first one's surface is left.
        doc.surfaces.mesh = Some(sphere(21));
        cache.update(&doc, false);
        assert!(error(&cache).is_some() && !shown(&cache));
        // Back to a setting that refines: the new cage's own surface.
        doc.surfaces.schemes[0].params = good.clone();
        cache.update(&doc, false);
        assert!(error(&cache).is_none() && shown(&cache));
        // 9 600 corners · 4^5 vertices at 6 levels: more than the editor refines, and the view
        // shows the cage alone, as the refusal says.
        doc.surfaces.schemes[0].levels = 6;
        cache.update(&doc, false);
        let e = error(&cache).expect("too many points");
        assert!(e.contains("use fewer levels, or `wlsub refine`"), "{e}");
        assert!(
            !shown(&cache),
            "a surface of other settings is shown past the limit"
        );
        doc.surfaces.schemes[0].levels = 2;
        cache.update(&doc, false);
        assert!(error(&cache).is_none() && shown(&cache));
        // The cage moved while the setting fails: its old surface would be out of date.
        doc.surfaces.schemes[0].params = narrow;
        cache.update(&doc, false);
        assert!(shown(&cache));
        if let Some(m) = doc.surfaces.mesh.as_mut() {
            m.vertices[0][2] += 0.5;
        }
        cache.update(&doc, false);
        assert!(error(&cache).is_some() && !shown(&cache));
    }
}
