//! The refinement cache of the surface workspace: the document's control net refined by each
//! surface scheme, as GPU buffers, with the schemes' rules for the panel.
//!
//! Each scheme keeps a [`SurfaceRefinement`] (every level and the finest level's normals). When
//! only one control vertex moved since the last update (a drag), the cache follows it with
//! [`SurfaceRefinement::move_vertex`], which recomputes only the points and normals the vertex
//! reaches, converts just those to `f32`, and records the changed rows in the result's
//! [`ChangeLog`] so the renderer uploads only them. Anything else refines from scratch.
//! A control mesh takes the `mesh` path beside this one.

mod mesh;

pub use mesh::{DragBudget, MAX_OCCLUDER_TRIANGLES, MeshSurface};

use std::collections::HashMap;
use std::sync::Arc;
use std::time::{Duration, Instant};

use wlsub_core::local::{GridSpan, SurfaceRefinement};
use wlsub_core::surface::{SurfaceMesh, grid_normals, surface_rules};
use wlsub_core::{Robust, Scheme, SchemeParams, SurfaceFit, SurfaceParams, SurfaceScheme};

use crate::buffers::{
    AnalysisSlot, ChangeLog, format_offset, next_revision, single_difference, spawn_analysis,
};
use crate::document::{ComparedSurfaceScheme, ControlNet, Document, MeshCage};
use mesh::MeshKey;
use wlsub_core::mesh::MeshScheme;

/// The most points a surface refinement may make in the editor.
pub use crate::files::MAX_SURFACE_POINTS;

/// A refined surface as GPU buffers, with the refinement it came from.
///
/// During a drag of a surface finer than its views can show (more than
/// [`SurfaceCache::drag_budget`] points), the buffers hold a *preview*: the same net refined
/// fewer levels (the levels of the full refinement, bit for bit), which follows the pointer at
/// a fraction of the cost; the full refinement follows when the drag ends.
#[derive(Clone, Debug, Default)]
pub struct SurfaceResult {
    refinement: Option<SurfaceRefinement>,
    preview: Option<SurfaceRefinement>,
    mesh: Option<MeshSurface>,
    pub(crate) positions: Arc<Vec<[f32; 3]>>,
    pub(crate) normals: Arc<Vec<[f32; 3]>>,
    pub(crate) triangles: Arc<Vec<u32>>,
    pub(crate) wire: Arc<Vec<[u32; 2]>>,
    pub(crate) revision: u64,
    /// What changed in the vertices (positions and normals) between recent revisions.
    pub(crate) changes: ChangeLog,
    /// What changed in the wireframe's segments between recent revisions.
    pub(crate) wire_changes: ChangeLog,
    /// Why the current settings could not be refined (the surface shown, if any, is the last
    /// good one of the same control).
    pub error: Option<String>,
    /// What the user should know about a refinement that was made (as `wlsub refine` warns).
    pub warning: Option<String>,
    /// The folded faces of a refined mesh (as `wlsub refine` counts them), counted when it is
    /// refined, moved by a typed position, or let go after a drag (a drag does not recount).
    pub folded: Option<String>,
    /// How far the refined mesh is from its cage's size, if far (as `wlsub refine` warns),
    /// measured when its folded faces are counted.
    pub size: Option<String>,
    /// A drag moved the refined mesh since its folded faces were counted.
    folds_stale: bool,
    /// What the drawn positions are offsets from (see [`display_origin`]).
    pub(crate) origin: [f64; 3],
}

/// The most grid lines a wireframe draws in each direction; finer grids show every k-th line
/// (still through every refined point along it), which keeps the wireframe readable and its
/// upload small while a vertex is dragged.
pub const MAX_WIRE_LINES: usize = 96;

/// The stride of the wireframe of a refined grid: every `k`-th row and column is drawn.
pub fn wire_stride(rows: usize, cols: usize) -> usize {
    rows.max(cols).div_ceil(MAX_WIRE_LINES).max(1)
}

/// The indices `0, k, 2k, …` below `n`, and the last one of an open direction.
fn strided(n: usize, k: usize, closed: bool) -> Vec<usize> {
    let mut v: Vec<usize> = (0..n).step_by(k.max(1)).collect();
    if !closed && n > 0 && v.last() != Some(&(n - 1)) {
        v.push(n - 1);
    }
    v
}

/// The grid lines of a `rows × cols` grid as index pairs (every `stride`-th line).
pub(crate) fn grid_segments(
    rows: usize,
    cols: usize,
    wrap_u: bool,
    wrap_v: bool,
    stride: usize,
) -> Vec<[u32; 2]> {
    let idx = |r: usize, c: usize| ((r % rows) * cols + (c % cols)) as u32;
    let mut segs = Vec::new();
    for r in strided(rows, stride, wrap_u) {
        let cells = if wrap_v { cols } else { cols.saturating_sub(1) };
        for c in 0..cells {
            segs.push([idx(r, c), idx(r, c + 1)]);
        }
    }
    for c in strided(cols, stride, wrap_v) {
        let cells = if wrap_u { rows } else { rows.saturating_sub(1) };
        for r in 0..cells {
            segs.push([idx(r, c), idx(r + 1, c)]);
        }
    }
    segs
}

/// Directions (normals) as drawn: `f32`.
pub(crate) fn to_f32(v: &[[f64; 3]]) -> Arc<Vec<[f32; 3]>> {
    Arc::new(v.iter().map(|p| p.map(|c| c as f32)).collect())
}

/// Positions as drawn: `f32` offsets from the views' `origin` (see [`display_origin`]).
pub(crate) fn to_display(v: &[[f64; 3]], origin: [f64; 3]) -> Arc<Vec<[f32; 3]>> {
    Arc::new(v.iter().map(|&p| displayed(p, origin)).collect())
}

/// Position `p` as drawn: its offset from `origin`, in `f32`.
#[inline]
pub(crate) fn displayed(p: [f64; 3], origin: [f64; 3]) -> [f32; 3] {
    [
        (p[0] - origin[0]) as f32,
        (p[1] - origin[1]) as f32,
        (p[2] - origin[2]) as f32,
    ]
}

/// How many of its own extents a control may lie from the views' origin before the origin
/// moves to it: `f32` offsets of up to this many extents keep 2⁻¹⁸ of the extent, far below a
/// pixel.
pub const ORIGIN_REACH: f64 = 64.0;

/// The point the views measure their `f32` coordinates from, for control `points`: `current`
/// while the points' box lies within [`ORIGIN_REACH`] of its extents of it (so the origin of a
/// control about `0` stays `0`, and a drag does not move it), else the box's centre. A cage at
/// 10⁶ (a georeferenced scan) is drawn in offsets from its centre, with the digits a cage at
/// `0` has: `f32` coordinates of 10⁶ itself are 1/16 apart.
pub fn display_origin(current: [f64; 3], points: &[[f64; 3]]) -> [f64; 3] {
    let (mut min, mut max) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
    for p in points.iter().filter(|p| p.iter().all(|c| c.is_finite())) {
        for d in 0..3 {
            min[d] = min[d].min(p[d]);
            max[d] = max[d].max(p[d]);
        }
    }
    if min[0] > max[0] {
        return current;
    }
    // Halves first: points at ±1e308 have a centre, if no finite extent.
    let centre: [f64; 3] = std::array::from_fn(|d| 0.5 * min[d] + 0.5 * max[d]);
    let extent = (0..3).map(|d| max[d] - min[d]).fold(0.0f64, f64::max);
    let far = (0..3).any(|d| {
        let off = (centre[d] - current[d]).abs();
        // A single point (no extent) is far when `f32` would lose its digits' last part.
        off > ORIGIN_REACH * extent && off > 1e-7 * centre[d].abs().max(current[d].abs())
    });
    if far { centre } else { current }
}

impl SurfaceResult {
    fn from_refinement(refinement: SurfaceRefinement, origin: [f64; 3]) -> Self {
        let mut result = SurfaceResult {
            refinement: Some(refinement),
            origin,
            ..SurfaceResult::default()
        };
        result.rebuild_buffers();
        result
    }

    /// The refinement the buffers show: the preview during a drag, else the full one.
    fn drawn(&self) -> Option<&SurfaceRefinement> {
        self.preview.as_ref().or(self.refinement.as_ref())
    }

    /// The refinement failed with `error`. The last good surface stays on show only if it was
    /// made from the same control net or cage (a scheme setting is what fails, and the old
    /// surface says "unchanged"); a surface of another control would show what is not there.
    /// Past the editor's size limit the view shows the control alone, as the refusal says.
    fn fail(&mut self, error: String, same_control: bool) {
        if !same_control || error.contains(crate::files::export::EDITOR_LIMIT) {
            *self = SurfaceResult::default();
        }
        self.end_preview();
        self.end_mesh_preview();
        self.error = Some(error);
    }

    /// Makes every buffer again from the drawn refinement, under a fresh revision.
    fn rebuild_buffers(&mut self) {
        let Some(drawn) = self.drawn() else {
            return;
        };
        let f = drawn.finest();
        let mesh = SurfaceMesh {
            rows: f.rows,
            cols: f.cols,
            wrap_u: f.wrap_u,
            wrap_v: f.wrap_v,
            positions: Vec::new(),
            normals: Vec::new(),
            reversed: false,
        };
        let positions = to_display(&f.points, self.origin);
        let normals = to_f32(drawn.normals());
        let triangles = Arc::new(mesh.triangles().into_iter().flatten().collect());
        let wire = Arc::new(grid_segments(
            f.rows,
            f.cols,
            f.wrap_u,
            f.wrap_v,
            wire_stride(f.rows, f.cols),
        ));
        self.positions = positions;
        self.normals = normals;
        self.triangles = triangles;
        self.wire = wire;
        self.revision = next_revision();
        self.changes = ChangeLog::default();
        self.wire_changes = ChangeLog::default();
    }

    /// Whether a drag preview is drawn instead of the full refinement (a coarser level).
    pub fn is_preview(&self) -> bool {
        self.preview.is_some()
            || self
                .mesh
                .as_ref()
                .is_some_and(|m| m.drawn_level() + 1 < m.refinement().levels().len())
    }

    /// The levels drawn (the preview's during a drag), the control net first.
    pub fn drawn_levels(&self) -> Option<&[wlsub_core::surface::Net]> {
        self.drawn().map(|r| r.levels())
    }

    /// Whether there is a refined surface (the last good one when `error` is set).
    pub fn has_mesh(&self) -> bool {
        self.refinement.is_some() || self.mesh.is_some()
    }

    /// The refined grid's `(rows, cols)`.
    pub fn grid(&self) -> Option<(usize, usize)> {
        self.refinement
            .as_ref()
            .map(|r| (r.finest().rows, r.finest().cols))
    }

    /// The refined positions, row-major.
    pub fn positions(&self) -> Option<&[[f64; 3]]> {
        if let Some(m) = &self.mesh {
            return Some(m.refinement().finest().vertices());
        }
        self.refinement
            .as_ref()
            .map(|r| r.finest().points.as_slice())
    }

    /// The unit normals of the refined positions.
    pub fn normals(&self) -> Option<&[[f64; 3]]> {
        if let Some(m) = &self.mesh {
            return Some(m.normals());
        }
        self.refinement.as_ref().map(|r| r.normals())
    }

    /// Every level of the refinement, the control net first.
    pub fn levels(&self) -> Option<&[wlsub_core::surface::Net]> {
        self.refinement.as_ref().map(|r| r.levels())
    }

    /// The refined surface as a mesh (a copy, for export).
    pub fn mesh(&self) -> Option<SurfaceMesh> {
        self.refinement.as_ref().map(SurfaceRefinement::mesh)
    }

    /// The positions as drawn (`f32`).
    pub fn gpu_positions(&self) -> &[[f32; 3]] {
        &self.positions
    }

    /// The normals as drawn (`f32`).
    pub fn gpu_normals(&self) -> &[[f32; 3]] {
        &self.normals
    }

    /// Changes whenever the drawn buffers do.
    pub fn revision(&self) -> u64 {
        self.revision
    }

    /// Follows a move of control vertex `index` to `p` locally in the drawn refinement (the
    /// preview during a drag). Returns false, changing nothing, when that is not possible.
    fn move_vertex(&mut self, cols: usize, index: usize, p: [f64; 3]) -> bool {
        let Some(refinement) = self.preview.as_mut().or(self.refinement.as_mut()) else {
            return false;
        };
        let Ok(change) = refinement.move_vertex(index / cols, index % cols, p) else {
            return false;
        };
        let f = refinement.finest();
        let n = f.points.len();
        if self.positions.len() != n || self.normals.len() != n {
            self.rebuild_buffers();
            return true;
        }
        let positions = Arc::make_mut(&mut self.positions);
        copy_rect(&f.points, positions, f.cols, change.finest(), self.origin);
        let normals = Arc::make_mut(&mut self.normals);
        copy_rect(
            refinement.normals(),
            normals,
            f.cols,
            &change.normals,
            [0.0; 3],
        );
        let mut dirty: Option<std::ops::Range<usize>> = None;
        for range in change
            .finest()
            .row_ranges(f.cols)
            .chain(change.normals.row_ranges(f.cols))
        {
            dirty = Some(match dirty {
                Some(d) => d.start.min(range.start)..d.end.max(range.end),
                None => range,
            });
        }
        if let Some(d) = dirty {
            self.changes.push(self.revision, d);
            self.revision = next_revision();
        }
        true
    }

    /// How the preview's control net differs from `net`: `Some(None)` not at all,
    /// `Some(Some(v))` in vertex `v` only, `None` otherwise (or without a preview).
    fn preview_move(&self, net: &ControlNet) -> Option<Option<usize>> {
        let points = &self.preview.as_ref()?.control_net().points;
        if *points == net.points {
            return Some(None);
        }
        single_difference(points, &net.points).map(Some)
    }

    /// Drops the drag preview and draws the full refinement again.
    fn end_preview(&mut self) -> bool {
        if self.preview.take().is_some() {
            self.rebuild_buffers();
            true
        } else {
            false
        }
    }
}

/// The number of levels of a drag preview: the most levels below the full `levels` whose
/// finest grid has at most `budget` points (sizes from the full refinement's levels), or None
/// when the full refinement is small enough to follow a drag itself or no level fits.
fn preview_levels(levels: &[wlsub_core::surface::Net], budget: usize) -> Option<usize> {
    let full = levels.last()?;
    if full.rows * full.cols <= budget {
        return None;
    }
    (1..levels.len() - 1)
        .rev()
        .find(|&k| levels[k].rows * levels[k].cols <= budget)
}

/// Converts the points of `span` of a grid `cols` wide from `src` into `dst`, as offsets from
/// `origin`.
fn copy_rect(
    src: &[[f64; 3]],
    dst: &mut [[f32; 3]],
    cols: usize,
    span: &GridSpan,
    origin: [f64; 3],
) {
    for r in span.rows.indices() {
        for c in span.cols.ranges() {
            let (a, b) = (r * cols + c.start, r * cols + c.end);
            if let (Some(s), Some(d)) = (src.get(a..b), dst.get_mut(a..b)) {
                for (d, &s) in d.iter_mut().zip(s) {
                    *d = displayed(s, origin);
                }
            }
        }
    }
}

/// One surface rule as the panel shows it.
#[derive(Clone, Debug, PartialEq)]
pub struct RuleText {
    /// The new point's offset, e.g. `(x, y) = (-1/4, 1/4)`.
    pub offset: String,
    /// The factor in front of the matrix (`1/688`), empty when there is none.
    pub factor: String,
    /// The `m × m` weights as text, row `i` for node `x = window[i]`.
    pub cells: Vec<Vec<String>>,
}

impl RuleText {
    /// The matrix as monospace lines with right-aligned columns.
    pub fn grid_lines(&self) -> Vec<String> {
        let width = self
            .cells
            .iter()
            .flatten()
            .map(|c| c.chars().count())
            .max()
            .unwrap_or(1);
        self.cells
            .iter()
            .map(|row| {
                row.iter()
                    .map(|c| format!("{c:>width$}"))
                    .collect::<Vec<_>>()
                    .join(" ")
            })
            .collect()
    }
}

/// What the panel shows about one surface scheme.
#[derive(Clone, Debug, Default)]
pub struct SurfaceReport {
    /// The level whose rules are shown (`k0` for non-stationary weights, else 0).
    pub level: u32,
    /// The `b²` rules.
    pub rules: Vec<RuleText>,
    /// The per-axis nodes of the window.
    pub nodes: Vec<i64>,
    /// Warnings (negative weights, conditioning), one line each.
    pub warnings: Vec<String>,
    /// Why the rules could not be made.
    pub error: Option<String>,
    /// The analysis of the curve rule of a tensor-product scheme (its smoothness in each
    /// direction).
    pub analysis: Option<AnalysisSlot>,
}

impl SurfaceReport {
    /// Whether the analysis is still being computed.
    pub fn analysis_pending(&self) -> bool {
        self.analysis.as_ref().is_some_and(AnalysisSlot::pending)
    }
}

/// `1/688 (72, 147, …)` (as `wlsub_core::exact::format_common` writes it) as a factor and
/// the numerators; None if the text is not of that form.
fn split_common(text: &str) -> Option<(String, Vec<String>)> {
    let open = text.find('(')?;
    let inner = text[open + 1..].strip_suffix(')')?;
    let factor = text[..open].trim().to_owned();
    Some((factor, inner.split(", ").map(str::to_owned).collect()))
}

/// The rules of `params` at `level` as text.
pub fn surface_report(params: &SurfaceParams, level: u32) -> SurfaceReport {
    // A robust scheme (meshes) refits each neighbourhood; its rules are its linear scheme's.
    let linear;
    let (params, note) = if params.curve.robust == Robust::None {
        (params, None)
    } else {
        linear = SurfaceParams {
            curve: SchemeParams {
                robust: Robust::None,
                ..params.curve.clone()
            },
            ..params.clone()
        };
        (
            &linear,
            Some(
                "the robust mode is non-linear: these are the rules of its linear scheme, \
                 which each neighbourhood's fit starts from"
                    .to_owned(),
            ),
        )
    };
    let rules = match surface_rules(params, level) {
        Ok(r) => r,
        Err(e) => {
            return SurfaceReport {
                error: Some(e.to_string()),
                ..SurfaceReport::default()
            };
        }
    };
    let m = rules.nodes.len();
    let texts = rules
        .rules
        .iter()
        .map(|r| {
            let offset = format!(
                "(x, y) = ({}, {})",
                format_offset(r.offset[0]),
                format_offset(r.offset[1])
            );
            let common = r
                .exact
                .as_ref()
                .and_then(|e| split_common(&wlsub_core::exact::format_common(e)))
                .filter(|(_, nums)| nums.len() == m * m);
            let (factor, flat) = match common {
                Some(c) => c,
                None => (
                    String::new(),
                    r.weights.iter().map(|w| format!("{w:.5}")).collect(),
                ),
            };
            RuleText {
                offset,
                factor,
                cells: flat.chunks(m.max(1)).map(<[String]>::to_vec).collect(),
            }
        })
        .collect();
    let mut warnings: Vec<String> = note.into_iter().collect();
    for w in &rules.warnings {
        let line = w.to_string();
        if !warnings.contains(&line) {
            warnings.push(line);
        }
    }
    let analysis = (params.fit == SurfaceFit::Tensor)
        .then(|| Scheme::new(params.curve.clone()).and_then(|s| s.rules(rules.level)))
        .and_then(Result::ok)
        .map(spawn_analysis);
    SurfaceReport {
        level: rules.level,
        rules: texts,
        nodes: rules.nodes.clone(),
        warnings,
        error: None,
        analysis,
    }
}

/// What a refined surface depends on.
#[derive(Clone, Debug, PartialEq)]
struct SurfaceKey {
    net: ControlNet,
    params: SurfaceParams,
    levels: u32,
    start_level: u32,
}

impl SurfaceKey {
    fn of(net: &ControlNet, s: &ComparedSurfaceScheme) -> Self {
        SurfaceKey {
            net: net.clone(),
            params: s.params.clone(),
            levels: s.levels,
            start_level: s.start_level,
        }
    }

    fn is_for(&self, net: &ControlNet, s: &ComparedSurfaceScheme) -> bool {
        self.params == s.params
            && self.levels == s.levels
            && self.start_level == s.start_level
            && self.net == *net
    }

    /// The one vertex in which `net` differs from the key, everything else being the same.
    fn single_move(&self, net: &ControlNet, s: &ComparedSurfaceScheme) -> Option<usize> {
        let same = self.params == s.params
            && self.levels == s.levels
            && self.start_level == s.start_level
            && (
                self.net.rows,
                self.net.cols,
                self.net.wrap_u,
                self.net.wrap_v,
            ) == (net.rows, net.cols, net.wrap_u, net.wrap_v)
            && self.net.name == net.name;
        if !same {
            return None;
        }
        single_difference(&self.net.points, &net.points)
    }
}

/// The control net as drawn.
pub(crate) struct NetBuffers {
    pub(crate) net: ControlNet,
    pub(crate) cage: Option<MeshCage>,
    pub(crate) positions: Arc<Vec<[f32; 3]>>,
    pub(crate) segments: Arc<Vec<[u32; 2]>>,
    pub(crate) revision: u64,
    /// What the positions are offsets from.
    origin: [f64; 3],
    normals: Vec<[f64; 3]>,
    /// The cage as a core mesh (its connectivity), for moves of one vertex.
    core: Option<wlsub_core::mesh::PolyMesh>,
    /// The faces about the cage's vertices, read at its first move.
    local_normals: wlsub_core::mesh::obj::LocalNormals,
}

impl NetBuffers {
    /// The buffers of `net`, or of `cage` when there is one, drawn as offsets from `origin`.
    fn new(net: &ControlNet, cage: Option<&MeshCage>, origin: [f64; 3]) -> Self {
        match cage {
            Some(cage) => {
                let core = cage.to_core().ok();
                NetBuffers {
                    net: net.clone(),
                    cage: Some(cage.clone()),
                    positions: to_display(&cage.vertices, origin),
                    segments: Arc::new(cage.edges()),
                    revision: next_revision(),
                    origin,
                    normals: core
                        .as_ref()
                        .map(wlsub_core::mesh::obj::vertex_normals)
                        .unwrap_or_default(),
                    core,
                    local_normals: Default::default(),
                }
            }
            None => NetBuffers {
                net: net.clone(),
                cage: None,
                positions: to_display(&net.points, origin),
                segments: Arc::new(grid_segments(net.rows, net.cols, net.wrap_u, net.wrap_v, 1)),
                revision: next_revision(),
                origin,
                normals: grid_normals(net.rows, net.cols, &net.points, net.wrap_u, net.wrap_v),
                core: None,
                local_normals: Default::default(),
            },
        }
    }

    /// Follows `cage` when it differs from the buffers' cage in one vertex only (the faces
    /// the same): that vertex's position and the normals around it. False, changing nothing,
    /// otherwise.
    fn follow_cage_move(&mut self, net: &ControlNet, cage: Option<&MeshCage>) -> bool {
        let (Some(old), Some(new), Some(core)) = (&self.cage, cage, &mut self.core) else {
            return false;
        };
        if self.net != *net || old.faces != new.faces || old.name != new.name {
            return false;
        }
        let Some(v) = single_difference(&old.vertices, &new.vertices) else {
            return false;
        };
        let (Some(&p), Some(slot)) = (
            new.vertices.get(v),
            Arc::make_mut(&mut self.positions).get_mut(v),
        ) else {
            return false;
        };
        if core.set_vertex(v, p).is_err() {
            return false;
        }
        *slot = displayed(p, self.origin);
        self.local_normals
            .update(core, &mut self.normals, &[v as u32]);
        if let Some(q) = self.cage.as_mut().and_then(|c| c.vertices.get_mut(v)) {
            *q = p;
        }
        self.revision = next_revision();
        true
    }
}

#[derive(Default)]
struct Cell {
    key: Option<SurfaceKey>,
    mesh_key: Option<MeshKey>,
    result: SurfaceResult,
    report: Option<((SurfaceParams, u32), SurfaceReport)>,
}

/// Refined surfaces of the document's control net, recomputed when the net or a scheme changes.
pub struct SurfaceCache {
    schemes: HashMap<String, Arc<SurfaceScheme>>,
    /// Mesh schemes by parameters and levels, for the faces of one cage: a scheme caches the stencils of
    /// each neighbourhood shape as fitted on the first chart of that shape it met, so sharing
    /// it between cages could change a refinement in its last bits.
    mesh_schemes: (Vec<Vec<u32>>, HashMap<String, Arc<MeshScheme>>),
    cells: Vec<Cell>,
    pub(crate) net: Option<NetBuffers>,
    last_update: Duration,
    local_updates: u64,
    view_area_px: f64,
    origin: [f64; 3],
}

impl Default for SurfaceCache {
    fn default() -> Self {
        SurfaceCache {
            schemes: HashMap::new(),
            mesh_schemes: (Vec::new(), HashMap::new()),
            cells: Vec::new(),
            net: None,
            last_update: Duration::ZERO,
            local_updates: 0,
            view_area_px: 1600.0 * 900.0,
            origin: [0.0; 3],
        }
    }
}

/// How many pixels of a view one refined point of a dragged surface covers at least: a drag
/// draws the finest level with at most one point per this many pixels.
pub const DRAG_PIXELS_PER_POINT: f64 = 16.0;

impl SurfaceCache {
    /// Sets the size in physical pixels of one view, which sets the drag budget.
    pub fn set_view_size(&mut self, width_px: f32, height_px: f32) {
        let area = f64::from(width_px) * f64::from(height_px);
        if area.is_finite() && area >= 1.0 {
            self.view_area_px = area.min(1.0e9);
        }
    }

    /// The most points of a surface a drag keeps following live (one per
    /// [`DRAG_PIXELS_PER_POINT`] pixels of a view); a finer surface is previewed at a coarser
    /// level while dragged.
    pub fn drag_budget(&self) -> usize {
        (self.view_area_px / DRAG_PIXELS_PER_POINT) as usize
    }

    /// What the drawn positions are offsets from: the views' cameras live in these
    /// coordinates (see [`display_origin`]).
    pub fn origin(&self) -> [f64; 3] {
        self.origin
    }

    /// Moves the origin of the drawn positions as [`display_origin`] says for the document's
    /// control, drawing every buffer again from its refinement if it moved (nothing is
    /// refined again); returns whether it did.
    pub fn follow_origin(&mut self, doc: &Document) -> bool {
        let origin = display_origin(self.origin, doc.surfaces.control_points());
        if origin == self.origin {
            return false;
        }
        self.origin = origin;
        if let Some(n) = &self.net {
            self.net = Some(NetBuffers::new(&n.net, n.cage.as_ref(), origin));
        }
        for cell in &mut self.cells {
            cell.result.origin = origin;
            cell.result.redraw();
        }
        true
    }

    /// Brings the cache up to date; returns whether anything was recomputed. `live` (during a
    /// drag) previews surfaces finer than [`SurfaceCache::drag_budget`] at a coarser level;
    /// the first update after the drag brings the full refinement up to date.
    pub fn update(&mut self, doc: &Document, live: bool) -> bool {
        let sd = &doc.surfaces;
        let start = Instant::now();
        let mut changed = self.follow_origin(doc);
        let current = self
            .net
            .as_ref()
            .is_some_and(|n| n.net == sd.net && n.cage == sd.mesh);
        if !current {
            let moved = self
                .net
                .as_mut()
                .is_some_and(|n| n.follow_cage_move(&sd.net, sd.mesh.as_ref()));
            if !moved {
                self.net = Some(NetBuffers::new(&sd.net, sd.mesh.as_ref(), self.origin));
            }
            changed = true;
        }
        self.cells.truncate(sd.schemes.len());
        while self.cells.len() < sd.schemes.len() {
            self.cells.push(Cell::default());
        }
        for (i, s) in sd.schemes.iter().enumerate() {
            let report_key = (s.params.clone(), s.start_level);
            if self.cells[i]
                .report
                .as_ref()
                .is_none_or(|(k, _)| *k != report_key)
            {
                let report = surface_report(&s.params, s.start_level);
                self.cells[i].report = Some((report_key, report));
                changed = true;
            }
            let budget = self.drag_budget();
            if let Some(cage) = &sd.mesh {
                let drag = live.then_some(DragBudget {
                    points: budget,
                    wireframe: doc.surfaces.view.wireframe,
                });
                changed |= self.update_mesh_cell(i, cage, s, drag);
                continue;
            }
            let cell = &mut self.cells[i];
            if cell.mesh_key.take().is_some() {
                // The control was a mesh: the net refines from scratch.
                cell.key = None;
            }
            let full_is_current = cell.key.as_ref().is_some_and(|k| k.is_for(&sd.net, s));
            let moved = cell
                .key
                .as_ref()
                .and_then(|key| key.single_move(&sd.net, s))
                .filter(|_| cell.result.error.is_none());
            // A drag with a preview: the preview follows (it is ahead of or behind the full
            // refinement by the dragged vertex).
            if live && (full_is_current || moved.is_some()) {
                match cell.result.preview_move(&sd.net) {
                    Some(None) => continue,
                    Some(Some(v)) if cell.result.move_vertex(sd.net.cols, v, sd.net.points[v]) => {
                        self.local_updates += 1;
                        changed = true;
                        continue;
                    }
                    _ => {}
                }
            }
            if full_is_current {
                if cell.result.end_preview() {
                    changed = true;
                }
                continue;
            }
            changed = true;
            if live && moved.is_some() {
                // The first move of a drag: make the preview when the full refinement is
                // finer than the views can show.
                let levels = cell
                    .result
                    .refinement
                    .as_ref()
                    .map(SurfaceRefinement::levels);
                if cell.result.preview.is_none()
                    && let Some(k) = levels.and_then(|l| preview_levels(l, budget))
                {
                    let coarse = ComparedSurfaceScheme {
                        levels: k as u32,
                        ..s.clone()
                    };
                    if let Ok(preview) = self.refine(&sd.net, &coarse) {
                        let cell = &mut self.cells[i];
                        cell.result.preview = Some(preview);
                        cell.result.rebuild_buffers();
                        continue;
                    }
                }
            }
            let cell = &mut self.cells[i];
            // The full refinement follows one moved vertex locally (a drag that ended, or a
            // surface small enough to follow it live).
            if let Some(v) = moved
                && let Some(key) = cell.key.as_mut()
            {
                let preview = cell.result.preview.take();
                if cell.result.move_vertex(sd.net.cols, v, sd.net.points[v]) {
                    key.net.points[v] = sd.net.points[v];
                    self.local_updates += 1;
                    continue;
                }
                cell.result.preview = preview;
            }
            let result = self.refine(&sd.net, s);
            let cell = &mut self.cells[i];
            match result {
                Ok(r) => cell.result = SurfaceResult::from_refinement(r, self.origin),
                Err(e) => {
                    let same_net = cell.key.as_ref().is_some_and(|k| k.net == sd.net);
                    cell.result.fail(e, same_net);
                }
            }
            cell.key = Some(SurfaceKey::of(&sd.net, s));
        }
        if changed {
            self.last_update = start.elapsed();
        }
        changed
    }

    /// Brings scheme `i`'s refinement of `cage` up to date (locally after one moved vertex);
    /// returns whether anything was recomputed. With a `drag_budget` (during a drag) a mesh
    /// finer than that is drawn at a coarser level; without one the finest level is drawn.
    fn update_mesh_cell(
        &mut self,
        i: usize,
        cage: &MeshCage,
        s: &ComparedSurfaceScheme,
        drag_budget: Option<DragBudget>,
    ) -> bool {
        let cell = &mut self.cells[i];
        if cell.mesh_key.as_ref().is_some_and(|k| k.is_for(cage, s)) {
            if drag_budget.is_some() {
                return false;
            }
            let recounted = cell.result.recount_stale_folds();
            return cell.result.end_mesh_preview() || recounted;
        }
        cell.key = None;
        let moved = cell
            .mesh_key
            .as_ref()
            .and_then(|k| k.single_move(cage, s))
            .filter(|_| cell.result.error.is_none());
        if let Some(v) = moved
            && let Some(p) = cage.vertices.get(v)
            && cell.result.move_mesh_vertex(v, *p, drag_budget)
        {
            if let Some(k) = cell.mesh_key.as_mut() {
                k.set_vertex(v, *p);
            }
            self.local_updates += 1;
            return true;
        }
        let result = self.refine_mesh(cage, s);
        let cell = &mut self.cells[i];
        match result {
            Ok((r, warning)) => {
                cell.result = SurfaceResult::from_mesh(r, s.params.clone(), self.origin);
                cell.result.warning = warning;
            }
            Err(e) => {
                let same_cage = cell.mesh_key.as_ref().is_some_and(|k| k.same_cage(cage));
                cell.result.fail(e, same_cage);
            }
        }
        cell.mesh_key = Some(MeshKey::of(cage, s));
        true
    }

    fn refine_mesh(
        &mut self,
        cage: &MeshCage,
        s: &ComparedSurfaceScheme,
    ) -> Result<(wlsub_core::mesh::MeshRefinement, Option<String>), String> {
        // The levels too: which chart of a shape comes first depends on them.
        let key = format!("{:?} {} {}", s.params, s.levels, s.start_level);
        let (faces, schemes) = &mut self.mesh_schemes;
        if *faces != cage.faces || schemes.len() > 32 {
            faces.clone_from(&cage.faces);
            schemes.clear();
        }
        let scheme = match schemes.get(&key) {
            Some(x) => x.clone(),
            None => {
                let x = Arc::new(MeshScheme::new(s.params.clone()).map_err(|e| e.to_string())?);
                schemes.insert(key, x.clone());
                x
            }
        };
        let _ = scheme.robust_stats().take();
        let refinement = crate::files::refine_cage(&scheme, cage, s)?;
        let (windows, fallbacks) = scheme.robust_stats().take();
        let whole = refinement
            .levels()
            .first()
            .and_then(|c| scheme.whole_cage_warning(c));
        let fell_back = wlsub_core::robust::fallback_warning(windows, fallbacks);
        let warnings: Vec<String> = [scheme.reduced_warning(), whole, fell_back]
            .into_iter()
            .flatten()
            .collect();
        Ok((
            refinement,
            (!warnings.is_empty()).then(|| warnings.join("; ")),
        ))
    }

    fn refine(
        &mut self,
        net: &ControlNet,
        s: &ComparedSurfaceScheme,
    ) -> Result<SurfaceRefinement, String> {
        let key = format!("{:?}", s.params);
        let scheme = match self.schemes.get(&key) {
            Some(x) => x.clone(),
            None => {
                let x = Arc::new(SurfaceScheme::new(s.params.clone()).map_err(|e| e.to_string())?);
                if self.schemes.len() > 32 {
                    self.schemes.clear();
                }
                self.schemes.insert(key, x.clone());
                x
            }
        };
        crate::files::refine_net(&scheme, net, s)
    }

    /// The refined surface of scheme `scheme`.
    pub fn result(&self, scheme: usize) -> Option<&SurfaceResult> {
        self.cells.get(scheme).map(|c| &c.result)
    }

    /// The rules of scheme `scheme`.
    pub fn report(&self, scheme: usize) -> Option<&SurfaceReport> {
        self.cells.get(scheme)?.report.as_ref().map(|r| &r.1)
    }

    /// Whether the analysis of some scheme is still being computed.
    pub fn analysis_pending(&self) -> bool {
        self.cells
            .iter()
            .any(|c| c.report.as_ref().is_some_and(|r| r.1.analysis_pending()))
    }

    /// How long the last recomputation took.
    pub fn last_update_time(&self) -> Duration {
        self.last_update
    }

    /// How many refinements followed a moved vertex through the local path since the cache was
    /// made.
    pub fn local_updates(&self) -> u64 {
        self.local_updates
    }

    pub(crate) fn net_normal(&self, index: usize) -> Option<[f64; 3]> {
        self.net.as_ref()?.normals.get(index).copied()
    }
}

#[cfg(test)]
mod tests;
