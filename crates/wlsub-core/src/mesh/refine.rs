//! Refinement of polygon meshes: stencils per level (cached per neighbourhood shape), applied
//! to the old vertices, and refinements that keep every level for local updates.

use std::collections::HashMap;
use std::sync::{Arc, Mutex};

use rayon::prelude::*;

use super::chart::{ChartBuilder, Seed};
use super::stencil::{Stencil, target_stencil};
use super::{IndexMarks, PolyMesh, topology};
use crate::basis::Basis;
use crate::curve::RefineOptions;
use crate::error::SchemeError;
use crate::robust::{Robust, RobustStats, robust_value};
use crate::scheme::lock;
use crate::surface::SurfaceParams;
use crate::window::{Window, WindowKind};

mod regular;

use regular::{
    RegularStencils, VertexStencil, regular_step, regular_window, vertex_step, vertex_window,
    vertex_windows,
};

/// The largest cage [`MeshScheme::whole_cage_warning`] looks at.
pub const WHOLE_CAGE_CHECK: usize = 1024;

/// The stencils of one chart shape: one per target, in the chart's target order.
type Shape = Arc<Vec<Stencil>>;

/// A mesh scheme: surface parameters with `b = 2`, and its stencils cached per neighbourhood
/// shape and level.
#[derive(Debug)]
pub struct MeshScheme {
    params: SurfaceParams,
    window: Window,
    cache: Mutex<HashMap<(u32, Vec<u32>), Shape>>,
    regular: Mutex<HashMap<u32, Arc<RegularStencils>>>,
    regular_vertex: Mutex<HashMap<u32, Arc<VertexStencil>>>,
    reduced: std::sync::atomic::AtomicU64,
    robust_stats: Arc<RobustStats>,
}

impl MeshScheme {
    /// A mesh scheme; fails with the reason if the parameters do not make one.
    pub fn new(params: SurfaceParams) -> Result<Self, SchemeError> {
        if params.curve.arity != 2 {
            return Err(SchemeError::InvalidParameter(format!(
                "mesh subdivision is binary (b = 2, the Doo–Sabin split); got b = {}",
                params.curve.arity
            )));
        }
        let plain = SurfaceParams {
            curve: crate::SchemeParams {
                robust: Robust::None,
                ..params.curve.clone()
            },
            ..params.clone()
        };
        let window = plain.validate()?;
        Ok(MeshScheme {
            params,
            window,
            cache: Mutex::new(HashMap::new()),
            regular: Mutex::new(HashMap::new()),
            regular_vertex: Mutex::new(HashMap::new()),
            reduced: Default::default(),
            robust_stats: Arc::default(),
        })
    }

    /// The parameters.
    pub fn params(&self) -> &SurfaceParams {
        &self.params
    }

    /// The window (its kind picks the seed: face for even, vertex for odd).
    pub fn window(&self) -> Window {
        self.window
    }

    /// Whether step `step` of a refinement (counted from its first) holds a stencil for every
    /// new vertex: robust steps and windows without a regular fast path do; linear steps of an
    /// even `ν = 2` or odd `ν = 1` window sum regular neighbourhoods straight from their
    /// windows and hold the stencils of the few other shapes only.
    pub fn holds_stencils(&self, step: u32) -> bool {
        let linear = crate::curve::robust_mode(&self.params.curve, step) == Robust::None;
        !(linear && self.has_fast_path())
    }

    /// Whether the window has a regular fast path: even `ν = 2` (quads) or odd `ν = 1`
    /// (corners about a vertex).
    fn has_fast_path(&self) -> bool {
        matches!(
            (self.window.kind, self.window.nu),
            (WindowKind::Even, 2) | (WindowKind::Odd, 1)
        )
    }

    /// The number of different neighbourhood shapes whose stencils are cached.
    pub fn cached_shapes(&self) -> usize {
        lock(&self.cache).len()
    }

    /// How many stencils had to use a lower degree than asked (too few points around them).
    pub fn reduced_stencils(&self) -> u64 {
        self.reduced.load(std::sync::atomic::Ordering::Relaxed)
    }

    /// What to tell the user when [`MeshScheme::reduced_stencils`] is not 0 (the command
    /// line, the Python API and the editor say it alike).
    pub fn reduced_warning(&self) -> Option<String> {
        self.reduced_warning_of(self.reduced_stencils())
    }

    /// [`MeshScheme::reduced_warning`] for `reduced` stencils (those of a mask or matrix that
    /// were fitted with a lower degree).
    pub fn reduced_warning_of(&self, reduced: u64) -> Option<String> {
        let lower = match self.params.curve.basis {
            Basis::Polynomial { .. } => "with a lower degree",
            // The fallbacks are total-degree polynomials (what a few points determine).
            _ => "with a lower degree, by polynomials instead of the basis asked for",
        };
        (reduced > 0).then(|| {
            format!(
                "{reduced} neighbourhood shapes had too few points for the basis and were fitted \
                 {lower}"
            )
        })
    }

    /// What to tell the user when a neighbourhood of the first step reaches every vertex of
    /// `cage` (a window as large as the cage): those new vertices are fitted to the whole cage,
    /// and the surface follows it loosely (plane fits shrink it towards its centre). Cages of
    /// more than [`WHOLE_CAGE_CHECK`] vertices are not checked (no window of the editor's sizes
    /// reaches that far). Even the smallest windows can (a vertex and its ring on the
    /// tetrahedron), and then only a finer cage keeps the fit local.
    pub fn whole_cage_warning(&self, cage: &PolyMesh) -> Option<String> {
        let n = cage.vertices().len();
        if n == 0 {
            return None;
        }
        // A cage of several pieces: each neighbourhood against its own piece.
        let (piece, sizes) = super::orient::piece_sizes(cage);
        // A face soup (as STL converters write): neighbouring faces whose shared corners
        // differ in their last digits are not joined, and that, not the window, is the fault.
        if sizes.len() > 1 && sizes.len() == cage.face_count() {
            return Some(format!(
                "every face of the cage is a piece of its own ({} faces; no two share a vertex): \
                 corners are joined only where they are exactly equal, so weld the cage's \
                 nearly equal vertices first; refined, each face shrinks on its own",
                sizes.len()
            ));
        }
        if self.window.nu < 1 || n > WHOLE_CAGE_CHECK {
            return None;
        }
        let seeds = self.seed_count(cage);
        let mut builder = ChartBuilder::default();
        let whole = (0..seeds as u32)
            .filter(|&i| {
                let chart = builder.build(cage, self.seed(i), self.window.nu - 1);
                chart
                    .vertices
                    .first()
                    .is_some_and(|&v| chart.vertices.len() >= sizes[piece[v as usize] as usize])
            })
            .count();
        let kind = match self.window.kind {
            WindowKind::Even => "face",
            WindowKind::Odd => "vertex",
        };
        let how = if self.params.curve.basis.degree() == Some(1) {
            "(a plane fit shrinks it)"
        } else {
            "(it may shrink, swell or flatten)"
        };
        let local = if self.window.nu > 1 {
            "a smaller ν keeps the fit local"
        } else {
            "only a cage of more vertices keeps the fit local"
        };
        let reach = if sizes.len() > 1 {
            let (least, most) = (
                sizes.iter().min().unwrap_or(&0),
                sizes.iter().max().unwrap_or(&0),
            );
            let counts = if least == most {
                format!("{least} vertices each")
            } else {
                format!("{least} to {most} vertices")
            };
            format!(
                "the whole of their piece (the cage's {} pieces have {counts})",
                sizes.len(),
            )
        } else {
            format!("all of its {n} vertices")
        };
        let verb = if whole == 1 { "reaches" } else { "reach" };
        (whole > 0).then(|| {
            format!(
                "{whole} of the cage's {seeds} {kind} neighbourhoods {verb} {reach}: the first \
                 step fits their new vertices to the whole cage, not to a part of it, and the \
                 surface follows the cage loosely {how}; {local}"
            )
        })
    }

    /// What the rules of regular neighbourhoods (the grid rules of these parameters) at the
    /// levels `start…start + levels − 1` warn of: negative weights, a badly conditioned fit,
    /// noise amplified (see [`crate::surface::applied_surface_warnings`]).
    pub fn rule_warnings(&self, start: u32, levels: u32) -> Vec<String> {
        crate::surface::applied_surface_warnings(&self.params, start, levels)
    }

    /// The robust fits made and how many fell back.
    pub fn robust_stats(&self) -> &RobustStats {
        &self.robust_stats
    }

    fn level_key(&self, level: u32) -> u32 {
        if self.params.curve.weight.depends_on_level() || self.params.curve.basis.depends_on_level()
        {
            level
        } else {
            0
        }
    }

    /// The seed of chart `i` of a mesh (a face for even windows, a vertex for odd ones).
    fn seed(&self, i: u32) -> Seed {
        match self.window.kind {
            WindowKind::Even => Seed::Face(i),
            WindowKind::Odd => Seed::Vertex(i),
        }
    }

    fn seed_count(&self, mesh: &PolyMesh) -> usize {
        match self.window.kind {
            WindowKind::Even => mesh.face_count(),
            WindowKind::Odd => mesh.vertices().len(),
        }
    }

    /// The stencil shapes of one chart, from the cache or fitted.
    fn shape(
        &self,
        builder: &mut ChartBuilder,
        mesh: &PolyMesh,
        seed: Seed,
        level: u32,
    ) -> Result<(Vec<u32>, Vec<u32>, Shape), SchemeError> {
        let chart = builder.build(mesh, seed, self.window.nu - 1);
        let key = (self.level_key(level), chart.key.clone());
        let targets: Vec<u32> = chart.targets.iter().map(|t| t.corner).collect();
        if let Some(s) = lock(&self.cache).get(&key) {
            return Ok((chart.vertices.clone(), targets, s.clone()));
        }
        let mut stencils = Vec::with_capacity(chart.targets.len());
        for t in &chart.targets {
            let s = target_stencil(&self.params, level, chart, t)?;
            if s.reduced {
                self.reduced
                    .fetch_add(1, std::sync::atomic::Ordering::Relaxed);
            }
            stencils.push(s);
        }
        // The first stencils of a shape win, so that every user of a shape (other threads,
        // later local updates) reads the same numbers to the bit.
        let shape = lock(&self.cache)
            .entry(key)
            .or_insert_with(|| Arc::new(stencils))
            .clone();
        Ok((chart.vertices.clone(), targets, shape))
    }

    /// Fits the stencils of every shape of `mesh` not yet cached (the seeds a regular `rule`
    /// covers aside), as [`MeshScheme::fit_shapes_in_order`].
    fn fit_new_shapes(
        &self,
        mesh: &PolyMesh,
        level: u32,
        rule: Option<&RegularRule>,
        seeds: usize,
    ) -> Result<(), SchemeError> {
        let charted: Vec<u32> = (0..seeds as u32)
            .into_par_iter()
            .filter(|&i| !rule.is_some_and(|r| r.covers(mesh, i)))
            .collect();
        self.fit_shapes_in_order(mesh, level, &charted)
    }

    /// Fits the stencils of every shape of the charts of `seeds` (ascending) not yet cached,
    /// each from its first chart in seed order: charts of one shape differ in the last bits, so
    /// letting whichever thread comes first fit it would make refinements differ from run to
    /// run.
    fn fit_shapes_in_order(
        &self,
        mesh: &PolyMesh,
        level: u32,
        seeds: &[u32],
    ) -> Result<(), SchemeError> {
        let level_key = self.level_key(level);
        let keys: Vec<Option<Vec<u32>>> = seeds
            .par_iter()
            .map_init(ChartBuilder::default, |b, &i| {
                let chart = b.build(mesh, self.seed(i), self.window.nu - 1);
                let key = (level_key, chart.key.clone());
                (!lock(&self.cache).contains_key(&key)).then_some(key.1)
            })
            .collect();
        let mut seen = std::collections::HashSet::new();
        let first: Vec<u32> = keys
            .into_iter()
            .zip(seeds)
            .filter_map(|(k, &i)| k.filter(|k| seen.insert(k.clone())).map(|_| i))
            .collect();
        first
            .into_par_iter()
            .map_init(ChartBuilder::default, |b, i| {
                self.shape(b, mesh, self.seed(i), level).map(|_| ())
            })
            .collect()
    }

    /// The regular rule of a step, if the scheme has one and `regular` allows it.
    fn regular_rule(&self, level: u32, regular: bool) -> Result<Option<RegularRule>, SchemeError> {
        if !(regular && self.has_fast_path()) {
            return Ok(None);
        }
        Ok(Some(match self.window.kind {
            WindowKind::Even => RegularRule::Quad(self.regular_stencils(level)?),
            WindowKind::Odd => RegularRule::Vertex(self.vertex_stencil(level)?),
        }))
    }

    /// The stencils of every new vertex of one step of `mesh` at `level` (each a chart's, or
    /// the regular neighbourhoods' in grid order, as [`refine_step`] sums them: the quads of an
    /// even `ν = 2` scheme, the corners of an odd `ν = 1` scheme about interior vertices of four
    /// quads).
    pub fn level_stencils(
        &self,
        mesh: &PolyMesh,
        level: u32,
    ) -> Result<LevelStencils, SchemeError> {
        self.level_stencils_with(mesh, level, true)
    }

    fn level_stencils_with(
        &self,
        mesh: &PolyMesh,
        level: u32,
        regular: bool,
    ) -> Result<LevelStencils, SchemeError> {
        let rule = self.regular_rule(level, regular)?;
        let seeds = self.seed_count(mesh);
        self.fit_new_shapes(mesh, level, rule.as_ref(), seeds)?;
        let charts: Vec<Result<Entry, SchemeError>> = (0..seeds as u32)
            .into_par_iter()
            .map_init(ChartBuilder::default, |b, i| {
                if self.robust_stats.cancelled() {
                    return Err(cancelled());
                }
                match rule {
                    Some(RegularRule::Quad(_)) => {
                        if let Some(cells) = regular_window(mesh, i as usize) {
                            return Ok(Entry::Regular(i, cells));
                        }
                    }
                    Some(RegularRule::Vertex(_)) => {
                        if let Some(corners) = vertex_windows(mesh, i) {
                            return Ok(Entry::Corners(corners));
                        }
                    }
                    None => {}
                }
                self.shape(b, mesh, self.seed(i), level)
                    .map(|(v, t, s)| Entry::Chart(v, t, s))
            })
            .collect();
        let n = mesh.corner_count();
        let mut slot = crate::curve::buffer(n)?;
        slot.resize(n, (u32::MAX, 0u32));
        let mut shapes = Vec::with_capacity(charts.len());
        let mut vertices = Vec::with_capacity(charts.len());
        let mut rows: Vec<(u32, u32)> = crate::curve::buffer(n)?;
        rows.resize(n, (u32::MAX, 0));
        for r in charts {
            match r? {
                Entry::Chart(verts, targets, shape) => {
                    let i = shapes.len() as u32;
                    for (k, c) in targets.iter().enumerate() {
                        slot[*c as usize] = (i, k as u32);
                        rows[*c as usize] = (i, k as u32);
                    }
                    vertices.push(verts);
                    shapes.push(Some(shape));
                }
                Entry::Regular(f, cells) => {
                    let i = shapes.len() as u32;
                    for (k, c) in mesh.face_range(f as usize).enumerate() {
                        rows[c] = (i, k as u32);
                    }
                    vertices.push(cells.to_vec());
                    shapes.push(None);
                }
                Entry::Corners(corners) => {
                    for (c, cells) in corners {
                        rows[c as usize] = (shapes.len() as u32, 0);
                        vertices.push(cells.to_vec());
                        shapes.push(None);
                    }
                }
            }
        }
        // Sized once: growing by doubling would hold up to three times the entries while a
        // buffer is copied.
        let entries = rows
            .iter()
            .map(|&(chart, _)| vertices[chart as usize].len())
            .sum();
        let mut offsets = crate::curve::buffer(n + 1)?;
        offsets.push(0usize);
        let mut index = crate::curve::buffer(entries)?;
        let mut weights = crate::curve::buffer(entries)?;
        for &(chart, k) in &rows {
            let (chart, k) = (chart as usize, k as usize);
            index.extend_from_slice(&vertices[chart]);
            match (&shapes[chart], &rule) {
                (Some(s), _) => weights.extend_from_slice(&s[k].weights),
                (None, Some(r)) => weights.extend_from_slice(r.weights(k)),
                (None, None) => {}
            }
            offsets.push(index.len());
        }
        Ok(LevelStencils {
            offsets,
            index,
            weights,
            slot,
            shapes: shapes.into_iter().map(|s| s.unwrap_or_default()).collect(),
        })
    }
}

/// One chart's stencils, a regular quad's window, or the windows of a regular vertex's
/// corners.
enum Entry {
    Chart(Vec<u32>, Vec<u32>, Shape),
    Regular(u32, [u32; 16]),
    Corners([(u32, [u32; 9]); 4]),
}

/// The stencils of regular neighbourhoods of a step.
enum RegularRule {
    /// Quads of an even `ν = 2` scheme: four stencils of 16 cells.
    Quad(Arc<RegularStencils>),
    /// Corners of an odd `ν = 1` scheme: one stencil of 9 cells in each corner's frame.
    Vertex(Arc<VertexStencil>),
}

impl RegularRule {
    /// Whether the seed's new vertices all go by this rule.
    fn covers(&self, mesh: &PolyMesh, seed: u32) -> bool {
        match self {
            RegularRule::Quad(_) => regular_window(mesh, seed as usize).is_some(),
            RegularRule::Vertex(_) => {
                let c = mesh.connectivity().vertex_out[seed as usize];
                vertex_window(mesh, c).is_some()
            }
        }
    }

    /// The weights of target `k` (a quad's corner; every corner of a vertex has the same).
    fn weights(&self, k: usize) -> &[f64] {
        match self {
            RegularRule::Quad(r) => &r.weights[k],
            RegularRule::Vertex(v) => &v.weights,
        }
    }
}

/// The stencils of one step: new vertex `c` is `Σ_k weights[k] · old[index[k]]` over
/// `offsets[c]..offsets[c + 1]`.
#[derive(Clone, Debug)]
pub struct LevelStencils {
    /// Where each new vertex's stencil starts (one more entry than new vertices).
    pub offsets: Vec<usize>,
    /// Old vertex of each stencil entry.
    pub index: Vec<u32>,
    /// Weight of each stencil entry.
    pub weights: Vec<f64>,
    slot: Vec<(u32, u32)>,
    shapes: Vec<Shape>,
}

impl LevelStencils {
    /// The stencil of new vertex `c`: old vertices and their weights.
    pub fn stencil(&self, c: usize) -> (&[u32], &[f64]) {
        let r = self.offsets[c]..self.offsets[c + 1];
        (&self.index[r.clone()], &self.weights[r])
    }

    /// The number of new vertices.
    pub fn len(&self) -> usize {
        self.offsets.len() - 1
    }

    /// No new vertices.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Whether the stencil of new vertex `c` was fitted with a lower degree than asked (too few
    /// points around it).
    pub fn is_reduced(&self, c: usize) -> bool {
        let Some(&(chart, k)) = self.slot.get(c) else {
            return false;
        };
        self.shapes
            .get(chart as usize)
            .and_then(|s| s.get(k as usize))
            .is_some_and(|s| s.reduced)
    }

    /// New vertex `c` from `old` (robustly refitted when `robust` is not `None`).
    fn value(&self, c: usize, old: &[[f64; 3]], robust: Robust, stats: &RobustStats) -> [f64; 3] {
        let (idx, w) = self.stencil(c);
        // A refinement its caller gave up on (Ctrl-C in Python) runs out on the plain stencils.
        if robust == Robust::None || stats.cancelled() {
            return regular::stencil_sum(old, idx, w);
        }
        let (chart, k) = self.slot[c];
        let s = &self.shapes[chart as usize][k as usize];
        let data: Vec<[f64; 3]> = idx.iter().map(|&i| old[i as usize]).collect();
        let r = robust_value(robust, &s.design, &s.kernel, &s.eval, w, &data);
        stats.record(r.fell_back);
        r.value
    }

    /// Applies the stencils to `old` into `out` (cleared first).
    pub fn apply(
        &self,
        old: &[[f64; 3]],
        robust: Robust,
        stats: &RobustStats,
        out: &mut Vec<[f64; 3]>,
    ) {
        out.clear();
        out.par_extend(
            (0..self.len())
                .into_par_iter()
                .map(|c| self.value(c, old, robust, stats)),
        );
    }

    /// For each old vertex, the new vertices whose stencils read it (CSR: offsets, then list).
    pub fn dependents(&self, old_count: usize) -> (Vec<usize>, Vec<u32>) {
        let mut start = vec![0usize; old_count + 1];
        for &i in &self.index {
            start[i as usize + 1] += 1;
        }
        for v in 0..old_count {
            start[v + 1] += start[v];
        }
        let mut fill = start.clone();
        let mut list = vec![0u32; self.index.len()];
        for c in 0..self.len() {
            for &i in self.stencil(c).0 {
                list[fill[i as usize]] = c as u32;
                fill[i as usize] += 1;
            }
        }
        (start, list)
    }
}

/// The vertex count after `levels` steps (saturating), for the caps.
pub fn refined_vertex_count(mesh: &PolyMesh, levels: u32) -> u128 {
    if levels == 0 {
        return mesh.vertices().len() as u128;
    }
    // An upper bound, exact for closed meshes: the vertices after a step are the corners
    // before it, C' = C + 4 E_interior + Σ_v k_v ≤ 2C + 4E, and E' ≤ 2C (valence ≤ 4).
    let mut corners = mesh.corner_count() as u128;
    let mut edges = mesh.edge_count() as u128;
    for _ in 1..levels {
        (corners, edges) = (
            corners
                .saturating_mul(2)
                .saturating_add(edges.saturating_mul(4)),
            corners.saturating_mul(2),
        );
        // Saturated (past 10^38): more levels change nothing.
        if corners == u128::MAX {
            break;
        }
    }
    corners
}

/// The most sides of a face, and faces about a vertex, that a mesh refines with: a stencil
/// fits the whole neighbourhood, so its cost grows with the cube of their number (a 512-gon
/// took 4 s, a 1000-gon half a minute, a vertex of 10 000 faces gigabytes).
pub const MAX_NEIGHBOURHOOD: usize = 256;

fn check_levels(
    scheme: &MeshScheme,
    mesh: &PolyMesh,
    opts: &RefineOptions,
) -> Result<(), SchemeError> {
    if opts.levels > 0 {
        check_neighbourhoods(mesh, super::Names::NUMBERS)?;
    }
    crate::curve::check_points(refined_vertex_count(mesh, opts.levels), opts)?;
    super::memory::check_memory(mesh, opts.levels, scheme)
}

/// Refuses a face of more than [`MAX_NEIGHBOURHOOD`] sides, or a vertex of more faces about it,
/// naming the first one by `names`.
pub(crate) fn check_neighbourhoods(
    mesh: &PolyMesh,
    names: super::Names<'_>,
) -> Result<(), SchemeError> {
    if let Some((f, face)) = mesh
        .faces()
        .enumerate()
        .find(|(_, face)| face.len() > MAX_NEIGHBOURHOOD)
    {
        return Err(SchemeError::InvalidInput(format!(
            "face {} has {} sides, more than the {MAX_NEIGHBOURHOOD} a mesh refines with: split it \
             into smaller faces first",
            (names.face)(f as u32),
            face.len()
        )));
    }
    let mut valence = vec![0usize; mesh.vertices().len()];
    for &v in mesh.corners() {
        if let Some(k) = valence.get_mut(v as usize) {
            *k += 1;
        }
    }
    if let Some((v, &k)) = valence
        .iter()
        .enumerate()
        .find(|&(_, &k)| k > MAX_NEIGHBOURHOOD)
    {
        return Err(SchemeError::InvalidInput(format!(
            "vertex {} is a corner of {k} faces, more than the {MAX_NEIGHBOURHOOD} a mesh refines \
             with: split the faces around it first",
            (names.vertex)(v as u32)
        )));
    }
    Ok(())
}

/// Fails on the first refined vertex of `mesh` that is not finite: data whose scale overflows
/// f64 arithmetic (one line for the command line and Python to show).
pub fn check_finite_refinement(mesh: &PolyMesh) -> Result<(), SchemeError> {
    match mesh
        .vertices()
        .iter()
        .position(|p| p.iter().any(|c| !c.is_finite()))
    {
        Some(i) => Err(SchemeError::InvalidInput(format!(
            "the refinement overflows: refined vertex {} is not finite; scale the data down",
            i + 1
        ))),
        None => Ok(()),
    }
}

/// The end of a refinement its caller gave up on (Ctrl-C in Python; the error is dropped).
fn cancelled() -> SchemeError {
    SchemeError::InvalidInput("the refinement was cancelled".to_owned())
}

/// Refines `mesh` `opts.levels` times.
pub fn refine_mesh(
    scheme: &MeshScheme,
    mesh: &PolyMesh,
    opts: &RefineOptions,
) -> Result<PolyMesh, SchemeError> {
    check_levels(scheme, mesh, opts)?;
    let mut current: Option<PolyMesh> = None;
    for step in 0..opts.levels {
        // Given up on by its caller (Ctrl-C in Python): no further level is made.
        if scheme.robust_stats.cancelled() {
            return Err(cancelled());
        }
        let from = current.as_ref().unwrap_or(mesh);
        // The finest level's half-edges are left to be built if asked for.
        let connect = step + 1 < opts.levels;
        current = Some(step_with(
            scheme,
            from,
            opts.start_level + step,
            step,
            connect,
        )?);
    }
    Ok(current.unwrap_or_else(|| mesh.clone()))
}

/// One step of `mesh` at `level`; `step` counts from the first (robust levels come first).
pub fn refine_step(
    scheme: &MeshScheme,
    mesh: &PolyMesh,
    level: u32,
    step: u32,
) -> Result<PolyMesh, SchemeError> {
    step_with(scheme, mesh, level, step, true)
}

/// One step; the new mesh's connectivity is built now when `connect`, else when first asked
/// for. The new faces and their connectivity are made while the new positions are computed.
fn step_with(
    scheme: &MeshScheme,
    mesh: &PolyMesh,
    level: u32,
    step: u32,
    connect: bool,
) -> Result<PolyMesh, SchemeError> {
    let robust = crate::curve::robust_mode(&scheme.params.curve, step);
    let positions = || -> Result<Vec<[f64; 3]>, SchemeError> {
        let mut positions = crate::curve::buffer(mesh.corner_count())?;
        let linear = robust == Robust::None;
        match scheme.regular_rule(level, linear)? {
            Some(RegularRule::Quad(rule)) => {
                regular_step(scheme, mesh, &rule, level, &mut positions)?
            }
            Some(RegularRule::Vertex(rule)) => {
                vertex_step(scheme, mesh, &rule, level, &mut positions)?
            }
            None => {
                let stencils = scheme.level_stencils_with(mesh, level, linear)?;
                stencils.apply(
                    mesh.vertices(),
                    robust,
                    &scheme.robust_stats,
                    &mut positions,
                );
            }
        }
        Ok(positions)
    };
    let (positions, faces) = rayon::join(positions, || topology::split_topology(mesh, connect));
    Ok(faces?.assemble(mesh, positions?))
}

/// The new vertices of one level a vertex move changed.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct MeshChange {
    /// For each level (the control mesh first), the vertices that changed, ascending.
    pub levels: Vec<Vec<u32>>,
}

impl MeshChange {
    /// The changed vertices of the finest level.
    pub fn finest(&self) -> &[u32] {
        self.levels.last().map_or(&[], Vec::as_slice)
    }
}

/// A mesh refinement that keeps every level and, when a control vertex moves, recomputes only
/// the vertices whose stencils reach it (level by level), with the same operations as a full
/// refinement, so the result is bit-identical to refining the moved mesh from scratch.
#[derive(Clone, Debug)]
pub struct MeshRefinement {
    levels: Vec<PolyMesh>,
    stencils: Vec<LevelStencils>,
    dependents: Vec<(Vec<usize>, Vec<u32>)>,
    robust: Vec<Robust>,
    stats: Arc<RobustStats>,
    marks: IndexMarks,
}

impl MeshRefinement {
    /// Refines `mesh` as [`refine_mesh`] does and keeps the levels and their stencils.
    pub fn new(
        scheme: &MeshScheme,
        mesh: &PolyMesh,
        opts: &RefineOptions,
    ) -> Result<Self, SchemeError> {
        check_levels(scheme, mesh, opts)?;
        let mut levels = vec![mesh.clone()];
        let mut stencils = Vec::new();
        let mut dependents = Vec::new();
        let mut robust = Vec::new();
        for step in 0..opts.levels {
            let cur = &levels[levels.len() - 1];
            let r = crate::curve::robust_mode(&scheme.params.curve, step);
            let s = scheme.level_stencils_with(cur, opts.start_level + step, r == Robust::None)?;
            // The new positions and the stencils' dependents while the faces are made. Every
            // level keeps its half-edges: a move of the finest level's vertices updates the
            // normals around them.
            let apply = || -> Result<_, SchemeError> {
                let mut positions = crate::curve::buffer(s.len())?;
                s.apply(cur.vertices(), r, &scheme.robust_stats, &mut positions);
                Ok((positions, s.dependents(cur.vertices().len())))
            };
            let (applied, faces) = rayon::join(apply, || topology::split_topology(cur, true));
            let (positions, reach) = applied?;
            dependents.push(reach);
            let next = faces?.assemble(cur, positions);
            stencils.push(s);
            robust.push(r);
            levels.push(next);
        }
        Ok(MeshRefinement {
            levels,
            stencils,
            dependents,
            robust,
            stats: scheme.robust_stats.clone(),
            marks: IndexMarks::default(),
        })
    }

    /// Every level, the control mesh first.
    pub fn levels(&self) -> &[PolyMesh] {
        &self.levels
    }

    /// The finest level.
    pub fn finest(&self) -> &PolyMesh {
        &self.levels[self.levels.len() - 1]
    }

    /// The stencils of step `k` (from level `k` to `k + 1`).
    pub fn stencils(&self, k: usize) -> Option<&LevelStencils> {
        self.stencils.get(k)
    }

    /// Moves control vertex `i` to `p` and recomputes what it reaches; fails, changing nothing,
    /// if `i` is out of range or `p` is not finite.
    pub fn move_vertex(&mut self, i: usize, p: [f64; 3]) -> Result<MeshChange, SchemeError> {
        let n = self.levels[0].vertices().len();
        if i >= n {
            return Err(SchemeError::InvalidInput(format!(
                "vertex {} is outside the mesh of {n} vertices",
                i + 1
            )));
        }
        if p.iter().any(|x| !x.is_finite()) {
            return Err(SchemeError::InvalidInput(format!(
                "the new position of vertex {} is not finite",
                i + 1
            )));
        }
        self.levels[0].vertices_mut()[i] = p;
        let mut changed = vec![i as u32];
        let mut change = MeshChange {
            levels: vec![changed.clone()],
        };
        for k in 0..self.stencils.len() {
            let (start, list) = &self.dependents[k];
            let mut marks = std::mem::take(&mut self.marks);
            let next = marks.distinct_ascending(
                self.levels[k + 1].vertices().len(),
                changed.iter().flat_map(|&v| {
                    list[start[v as usize]..start[v as usize + 1]]
                        .iter()
                        .copied()
                }),
            );
            self.marks = marks;
            let (lower, upper) = self.levels.split_at_mut(k + 1);
            let old = lower[k].vertices();
            let s = &self.stencils[k];
            let values: Vec<[f64; 3]> = next
                .iter()
                .map(|&c| s.value(c as usize, old, self.robust[k], &self.stats))
                .collect();
            let out = upper[0].vertices_mut();
            for (&c, v) in next.iter().zip(values) {
                out[c as usize] = v;
            }
            change.levels.push(next.clone());
            changed = next;
        }
        Ok(change)
    }
}
