//! The refinement cache: document → wlsub-core → plain point buffers for the views.
//!
//! [`RefineCache::update`] compares what each (curve, scheme) pair depends on with what it was
//! computed from and refines only the pairs that changed. A refinement that fails keeps the last
//! good result visible and records the reason, which the panel shows.

use std::sync::Arc;
use std::time::{Duration, Instant};

use wlsub_core::curve::open_parameters;
use wlsub_core::local::{ChangedSpan, CurveRefinement};
use wlsub_core::samples::{CurveError, TestCurve, error_against};
use wlsub_core::{RefineOptions, Scheme, SchemeParams};

use crate::buffers::{AnalysisSlot, GpuPoints, format_offset, single_difference, spawn_analysis};
use crate::curves::limit::basic_limit_function;
pub use crate::document::MAX_REFINED_POINTS;
use crate::document::{ComparedScheme, Curve, Document};

/// How many points of a curve a view draws per pixel of its width, at most.
pub const POINTS_PER_PIXEL: usize = 4;

/// The view width assumed until a view reports its own.
const DEFAULT_VIEW_WIDTH_PX: f32 = 1600.0;

/// The most points a view `width_px` wide draws of each of the `curves` refined curves it
/// shows: [`POINTS_PER_PIXEL`] per pixel of width in all (at least 2 points a curve).
pub fn draw_budget(width_px: f32, curves: usize) -> usize {
    ((width_px.max(1.0) as usize).saturating_mul(POINTS_PER_PIXEL) / curves.max(1)).max(2)
}

/// The finest level of `lens` (point counts, the control points first) with at most `budget`
/// points, level 1 at least: what a drag keeps up to date.
fn drag_depth(lens: impl Iterator<Item = usize>, budget: usize) -> usize {
    let mut depth = 0;
    for (k, len) in lens.enumerate() {
        if k > 1 && len > budget {
            break;
        }
        depth = k;
    }
    depth
}

/// What one (curve, scheme) refinement depends on.
#[derive(Clone, Debug, PartialEq)]
struct Key {
    points: Vec<[f64; 2]>,
    closed: bool,
    params: SchemeParams,
    levels: u32,
    start_level: u32,
}

impl Key {
    fn of(curve: &Curve, scheme: &ComparedScheme) -> Self {
        Key {
            points: curve.points.clone(),
            closed: curve.closed,
            params: scheme.params.clone(),
            levels: scheme.levels,
            start_level: scheme.start_level,
        }
    }

    /// The one control point in which `curve` differs from the key, when everything else is the
    /// same (the case a drag makes, which the local path handles).
    fn single_move(&self, curve: &Curve, scheme: &ComparedScheme) -> Option<usize> {
        if self.closed != curve.closed
            || self.params != scheme.params
            || self.levels != scheme.levels
            || self.start_level != scheme.start_level
        {
            return None;
        }
        single_difference(&self.points, &curve.points)
    }
}

/// Where the levels of a refinement are kept.
#[derive(Clone, Debug)]
enum Levels {
    /// Plain levels (no control points, or nothing refined yet).
    Plain(Vec<Vec<[f64; 2]>>),
    /// A refinement that can follow a moved point locally.
    Local(Box<CurveRefinement<2>>),
}

impl Default for Levels {
    fn default() -> Self {
        Levels::Plain(Vec::new())
    }
}

/// The refinement of one curve by one scheme.
#[derive(Clone, Debug, Default)]
pub struct Refined {
    store: Levels,
    /// Every level in `f32` for drawing.
    pub gpu_levels: Vec<GpuPoints>,
    /// Why the current settings could not be refined (the points shown are older).
    pub error: Option<String>,
    /// Whether the curve was closed when refined.
    pub closed: bool,
    /// The robust windows of the refinement and how many fell back, `(windows, fallbacks)`:
    /// `None` for a linear scheme, and while a drag's moves have not been counted again.
    fallbacks: Option<(u64, u64)>,
    /// The scheme refits robustly (its fallbacks are worth counting).
    robust: bool,
}

impl Refined {
    /// Every level, the control points first (the last good result if `error` is set).
    pub fn levels(&self) -> &[Vec<[f64; 2]>] {
        match &self.store {
            Levels::Plain(levels) => levels,
            Levels::Local(r) => r.levels(),
        }
    }

    /// The finest level, if any.
    pub fn finest(&self) -> Option<&[[f64; 2]]> {
        self.levels().last().map(Vec::as_slice)
    }

    /// The finest level for drawing.
    pub fn finest_gpu(&self) -> Option<&GpuPoints> {
        self.gpu_levels.last()
    }

    /// The levels that are up to date: all of them, except during a drag that draws a coarse
    /// level (see [`RefineCache::set_view_width`]), when the finer ones wait for its end.
    pub fn current_levels(&self) -> usize {
        match &self.store {
            Levels::Plain(levels) => levels.len(),
            Levels::Local(r) => r.current_level() + 1,
        }
    }

    /// The level to draw in a view `budget` points wide (about 4 points per pixel of width):
    /// the finest up-to-date level with at most `budget` points inside the view (`visible`),
    /// and level 1 at least (the control points when nothing is refined). Finer levels than
    /// that would only draw several points into one pixel; zooming in lowers the visible
    /// count and draws finer levels, up to the scheme's own level.
    pub fn display_level(&self, budget: usize, visible: impl Fn([f64; 2]) -> bool) -> usize {
        let levels = &self.levels()[..self.current_levels().min(self.levels().len())];
        let Some(last) = levels.len().checked_sub(1) else {
            return 0;
        };
        // Points are counted exactly on levels this small, and estimated from the coarser
        // level's count above (each coarse point becomes about `len_k / len_(k-1)` points).
        const EXACT: usize = 1 << 16;
        let mut chosen = last.min(1);
        let mut estimate = 0.0_f64;
        for (k, level) in levels.iter().enumerate().skip(1) {
            let count = if level.len() <= EXACT {
                level.iter().filter(|p| visible(**p)).count() as f64
            } else {
                let previous = levels[k - 1].len().max(1) as f64;
                estimate * level.len() as f64 / previous
            };
            if count > budget as f64 && k > 1 {
                break;
            }
            estimate = count;
            chosen = k;
        }
        chosen
    }

    /// What `wlsub refine` warns of this refinement's robust fits, if any fell back.
    pub fn fallback_warning(&self) -> Option<String> {
        let (windows, fallbacks) = self.fallbacks?;
        wlsub_core::robust::fallback_warning(windows, fallbacks)
    }

    /// Counts the robust windows that fall back again after moves (a move records only the
    /// windows it refits), once every level is up to date.
    fn recount_fallbacks(&mut self) {
        if let Levels::Local(r) = &self.store
            && self.robust
            && self.fallbacks.is_none()
            && r.is_current()
        {
            self.fallbacks = Some(r.robust_fallbacks());
        }
    }

    /// The GPU copy of level `k`.
    pub fn gpu_level(&self, k: usize) -> Option<&GpuPoints> {
        self.gpu_levels.get(k)
    }

    /// Moves control point `i` to `p` through the local path, updating the changed points of
    /// levels `0..=depth` and their GPU copies (the finer levels wait for
    /// [`Refined::catch_up`]). Returns false (changing nothing) when this refinement cannot
    /// follow a move locally.
    fn move_point(&mut self, i: usize, p: [f64; 2], depth: usize) -> bool {
        let Levels::Local(r) = &mut self.store else {
            return false;
        };
        let waiting = r.current_level();
        let Ok(change) = r.move_point_to_level(i, p, depth) else {
            return false;
        };
        if self.robust {
            self.fallbacks = None;
        }
        for (k, ((gpu, level), span)) in self
            .gpu_levels
            .iter_mut()
            .zip(r.levels())
            .zip(&change.levels)
            .enumerate()
        {
            if k > waiting {
                // This level was waiting and was recomputed whole.
                *gpu = GpuPoints::new(level);
            } else {
                gpu.update_span(level, span);
            }
        }
        true
    }

    /// Brings the levels a drag left waiting up to date, with their GPU copies. Returns
    /// whether anything was recomputed.
    fn catch_up(&mut self) -> bool {
        let Levels::Local(r) = &mut self.store else {
            return false;
        };
        if r.is_current() {
            return false;
        }
        match r.catch_up() {
            Ok(range) => {
                for k in range {
                    if let (Some(gpu), Some(level)) = (self.gpu_levels.get_mut(k), r.level(k)) {
                        *gpu = GpuPoints::new(level);
                    }
                }
            }
            Err(e) => self.error = Some(e.to_string()),
        }
        true
    }
}

struct Cell {
    key: Option<Key>,
    ok_key: Option<Key>,
    refined: Refined,
    error: Option<(u64, TestCurve, CurveError)>,
}

/// The rules of one level as the paper writes them.
#[derive(Clone, Debug, PartialEq)]
pub struct LevelRules {
    /// The level `k`.
    pub level: u32,
    /// One line per rule: "x = -1/4: 1/24 (11, 8, 5)".
    pub rules: Vec<String>,
}

/// What the panel shows about one scheme.
#[derive(Clone, Debug, Default)]
pub struct SchemeReport {
    /// The rules of the levels used (one entry for a stationary scheme).
    pub rules: Vec<LevelRules>,
    /// The scheme's warnings (negative weights, conditioning), one line each.
    pub warnings: Vec<String>,
    /// Why the rules could not be made, if they could not.
    pub error: Option<String>,
    /// The mask of the first level used, for analysis.
    pub mask: Option<wlsub_core::Mask>,
    /// Samples `(x, φ(x))` of the basic limit function, or why there are none.
    pub basic_limit: Option<Result<Vec<[f64; 2]>, String>>,
    /// Smoothness, sum rules, support… of the first level's mask, once computed.
    pub analysis: AnalysisSlot,
    /// For a non-stationary scheme, the analysis of its stationary limit (the rules the levels
    /// approach, as `wlsub analyze` gives it): the smoothness of the curve drawn.
    pub limit_analysis: Option<AnalysisSlot>,
}

impl SchemeReport {
    /// Whether the analysis is still being computed.
    pub fn analysis_pending(&self) -> bool {
        self.mask.is_some()
            && (self.analysis.pending()
                || self
                    .limit_analysis
                    .as_ref()
                    .is_some_and(AnalysisSlot::pending))
    }
}

struct SchemeEntry {
    params: SchemeParams,
    scheme: Arc<Scheme>,
}

struct ReportEntry {
    key: (SchemeParams, u32, u32, Option<usize>, bool),
    report: SchemeReport,
}

/// Caches schemes, their rules and the refined curves of a document.
pub struct RefineCache {
    schemes: Vec<SchemeEntry>,
    cells: Vec<Vec<Cell>>,
    reports: Vec<ReportEntry>,
    control: Vec<(Vec<[f64; 2]>, GpuPoints)>,
    last_update: Duration,
    revision: u64,
    local_updates: u64,
    view_width_px: f32,
    curves_per_view: usize,
}

impl Default for RefineCache {
    fn default() -> Self {
        RefineCache::new()
    }
}

impl RefineCache {
    /// An empty cache.
    pub fn new() -> Self {
        RefineCache {
            schemes: Vec::new(),
            cells: Vec::new(),
            reports: Vec::new(),
            control: Vec::new(),
            last_update: Duration::ZERO,
            revision: 0,
            local_updates: 0,
            view_width_px: DEFAULT_VIEW_WIDTH_PX,
            curves_per_view: 1,
        }
    }

    /// Sets the width in physical pixels of a view and how many refined curves it draws at
    /// most, which set how many points a drag keeps up to date: the finest level with at most
    /// [`POINTS_PER_PIXEL`] points per pixel of width shared by the curves drawn (the rest
    /// follow when the drag ends).
    pub fn set_view_width(&mut self, width_px: f32, curves_per_view: usize) {
        if width_px.is_finite() && width_px >= 1.0 {
            self.view_width_px = width_px.min(1.0e5);
        }
        self.curves_per_view = curves_per_view.max(1);
    }

    /// The most points a view of the current width draws of one curve.
    pub fn draw_budget(&self) -> usize {
        draw_budget(self.view_width_px, self.curves_per_view)
    }

    /// The scheme of `params`, made once and reused.
    pub fn scheme(&mut self, params: &SchemeParams) -> Result<Arc<Scheme>, String> {
        if let Some(e) = self.schemes.iter().find(|e| &e.params == params) {
            return Ok(e.scheme.clone());
        }
        let scheme = Arc::new(Scheme::new(params.clone()).map_err(|e| e.to_string())?);
        self.schemes.push(SchemeEntry {
            params: params.clone(),
            scheme: scheme.clone(),
        });
        if self.schemes.len() > 32 {
            self.schemes.remove(0);
        }
        Ok(scheme)
    }

    /// Brings everything up to date with `doc`; cheap when nothing changed.
    /// `live` (during a drag) skips the error measures, and a moved point updates only the
    /// levels a view draws ([`RefineCache::draw_budget`] points); the finer levels and the
    /// measures follow at the first update after the drag. Returns whether anything was
    /// recomputed.
    pub fn update(&mut self, doc: &Document, live: bool) -> bool {
        let start = Instant::now();
        let budget = self.draw_budget();
        let mut changed = false;
        self.control.truncate(doc.curves.len());
        for (ci, curve) in doc.curves.iter().enumerate() {
            match self.control.get_mut(ci) {
                Some((pts, _)) if *pts == curve.points => {}
                Some((pts, gpu)) if let Some(i) = single_difference(pts, &curve.points) => {
                    pts[i] = curve.points[i];
                    gpu.update_span(
                        pts,
                        &ChangedSpan {
                            range: i..i + 1,
                            wrapped: 0..0,
                        },
                    );
                    changed = true;
                }
                Some(entry) => {
                    *entry = (curve.points.clone(), GpuPoints::new(&curve.points));
                    changed = true;
                }
                None => {
                    self.control
                        .push((curve.points.clone(), GpuPoints::new(&curve.points)));
                    changed = true;
                }
            }
        }
        self.cells.truncate(doc.curves.len());
        while self.cells.len() < doc.curves.len() {
            self.cells.push(Vec::new());
        }
        for (ci, curve) in doc.curves.iter().enumerate() {
            let mut row = std::mem::take(&mut self.cells[ci]);
            row.truncate(doc.schemes.len());
            while row.len() < doc.schemes.len() {
                row.push(Cell {
                    key: None,
                    ok_key: None,
                    refined: Refined::default(),
                    error: None,
                });
            }
            for (si, s) in doc.schemes.iter().enumerate() {
                let cell = &mut row[si];
                let up_to_date = cell.key.as_ref().is_some_and(|k| {
                    k.points == curve.points
                        && k.closed == curve.closed
                        && k.params == s.params
                        && k.levels == s.levels
                        && k.start_level == s.start_level
                });
                if up_to_date {
                    if !live {
                        if cell.refined.catch_up() {
                            changed = true;
                        }
                        cell.refined.recount_fallbacks();
                    }
                    continue;
                }
                changed = true;
                // One control point moved and nothing else changed: follow it locally.
                let depth = if live {
                    drag_depth(cell.refined.levels().iter().map(Vec::len), budget)
                } else {
                    usize::MAX
                };
                if cell.refined.error.is_none()
                    && let Some(key) = cell.key.as_mut()
                    && let Some(i) = key.single_move(curve, s)
                    && cell.refined.move_point(i, curve.points[i], depth)
                {
                    key.points[i] = curve.points[i];
                    cell.ok_key = Some(key.clone());
                    self.local_updates += 1;
                    if !live {
                        cell.refined.recount_fallbacks();
                    }
                    continue;
                }
                let key = Key::of(curve, s);
                match self.refine(curve, s) {
                    Ok((store, fallbacks)) => {
                        let levels = match &store {
                            Levels::Plain(l) => l.as_slice(),
                            Levels::Local(r) => r.levels(),
                        };
                        cell.refined = Refined {
                            gpu_levels: levels.iter().map(|l| GpuPoints::new(l)).collect(),
                            store,
                            error: None,
                            closed: curve.closed,
                            robust: s.params.robust != wlsub_core::Robust::None,
                            fallbacks: (s.params.robust != wlsub_core::Robust::None)
                                .then_some(fallbacks),
                        };
                        cell.ok_key = Some(key.clone());
                    }
                    Err(message) => {
                        // Keep the last good curve only when the data are the same (a refused
                        // setting); a polygon that changed shape would show a stale curve.
                        let same_data = cell
                            .ok_key
                            .as_ref()
                            .is_some_and(|k| k.points == key.points && k.closed == key.closed);
                        if !same_data {
                            cell.refined = Refined::default();
                        }
                        cell.refined.error = Some(message);
                    }
                }
                cell.key = Some(key);
            }
            self.cells[ci] = row;
        }
        self.update_reports(doc);
        if !live {
            self.update_errors(doc);
        }
        if changed {
            self.revision += 1;
            self.last_update = start.elapsed();
        }
        changed
    }

    /// Refines `curve` by `s`, with the robust windows fitted and how many fell back (the
    /// scheme's statistics, read and reset around the refinement).
    fn refine(
        &mut self,
        curve: &Curve,
        s: &ComparedScheme,
    ) -> Result<(Levels, (u64, u64)), String> {
        let scheme = self.scheme(&s.params)?;
        if curve.points.is_empty() {
            return Ok((Levels::Plain(vec![Vec::new()]), (0, 0)));
        }
        let opts = RefineOptions::default()
            .with_levels(s.levels)
            .with_start_level(s.start_level)
            .with_closed(curve.closed)
            .with_max_points(MAX_REFINED_POINTS);
        let _ = scheme.robust_stats().take();
        let refined = CurveRefinement::new(&scheme, &curve.points, &opts)
            .map(|r| Levels::Local(Box::new(r)))
            .map_err(crate::files::refine_error)?;
        Ok((refined, scheme.robust_stats().take()))
    }

    fn update_reports(&mut self, doc: &Document) {
        self.reports.truncate(doc.schemes.len());
        let closed_n = doc
            .curves
            .iter()
            .find(|c| c.closed && !c.points.is_empty())
            .map(|c| c.points.len());
        // Open curves have end rules, whose warnings the reports add.
        let any_open = doc.curves.iter().any(|c| !c.closed && !c.points.is_empty());
        for (si, s) in doc.schemes.iter().enumerate() {
            let n = (s.params.basis == wlsub_core::Basis::TrigAuto)
                .then_some(closed_n)
                .flatten();
            let key = (s.params.clone(), s.levels, s.start_level, n, any_open);
            if self.reports.get(si).is_some_and(|r| r.key == key) {
                continue;
            }
            let report = self.report(s, n, any_open);
            let entry = ReportEntry { key, report };
            if si < self.reports.len() {
                self.reports[si] = entry;
            } else {
                self.reports.push(entry);
            }
        }
    }

    fn report(&mut self, s: &ComparedScheme, closed_n: Option<usize>, open: bool) -> SchemeReport {
        let scheme = match self.scheme(&s.params) {
            Ok(scheme) => scheme,
            Err(e) => {
                return SchemeReport {
                    error: Some(e),
                    ..SchemeReport::default()
                };
            }
        };
        let resolved;
        let scheme = if s.params.basis == wlsub_core::Basis::TrigAuto {
            let Some(n) = closed_n else {
                return SchemeReport {
                    error: Some(
                        "trig:auto takes ω = 2π·b^k₀ / N from a closed polygon; close the curve to see its rules"
                            .to_owned(),
                    ),
                    ..SchemeReport::default()
                };
            };
            let omega = std::f64::consts::TAU * (s.params.arity as f64).powi(s.start_level as i32)
                / n as f64;
            let params = SchemeParams {
                basis: wlsub_core::Basis::Trig { omega },
                ..s.params.clone()
            };
            resolved = match self.scheme(&params) {
                Ok(r) => r,
                Err(e) => {
                    return SchemeReport {
                        error: Some(e),
                        ..SchemeReport::default()
                    };
                }
            };
            &resolved
        } else {
            &scheme
        };
        let levels: Vec<u32> = if s.params.is_non_stationary() {
            let count = s.levels.clamp(1, 4);
            (s.start_level..s.start_level + count).collect()
        } else {
            vec![0]
        };
        let mut report = SchemeReport {
            basic_limit: Some(basic_limit_function(scheme.params(), s.start_level)),
            ..SchemeReport::default()
        };
        for level in levels {
            match scheme.rules(level) {
                Ok(rules) => {
                    if report.mask.is_none() {
                        report.analysis = spawn_analysis(rules.clone());
                        report.mask = Some(rules.mask.clone());
                        if s.params.is_non_stationary() {
                            let limit = wlsub_core::scheme_analysis::LIMIT_LEVEL;
                            report.limit_analysis =
                                scheme.rules(limit).ok().map(|r| spawn_analysis(r.clone()));
                        }
                    }
                    report.rules.push(LevelRules {
                        level,
                        rules: rules
                            .rules
                            .iter()
                            .map(|r| {
                                format!("x = {}: {}", format_offset(r.offset), r.paper_notation())
                            })
                            .collect(),
                    });
                    for w in &rules.warnings {
                        let line = w.to_string();
                        if !report.warnings.contains(&line) {
                            report.warnings.push(line);
                        }
                    }
                }
                Err(e) => {
                    report.error = Some(e.to_string());
                    break;
                }
            }
        }
        if open && report.error.is_none() {
            let ends = wlsub_core::ends::end_warnings(scheme, s.start_level, s.levels.clamp(1, 4));
            for w in ends.unwrap_or_default() {
                let line = w.to_string();
                if !report.warnings.contains(&line) {
                    report.warnings.push(line);
                }
            }
        }
        report
    }

    fn update_errors(&mut self, doc: &Document) {
        for (ci, curve) in doc.curves.iter().enumerate() {
            let Some(row) = self.cells.get_mut(ci) else {
                continue;
            };
            for (si, cell) in row.iter_mut().enumerate() {
                // A refinement that failed shows an older curve: no error is measured of it
                // (its points need not match the current control's parameters).
                let (Some(truth), Some(finest), Some(gpu), None) = (
                    curve.truth.as_ref(),
                    cell.refined.finest(),
                    cell.refined.finest_gpu(),
                    cell.refined.error.as_ref(),
                ) else {
                    cell.error = None;
                    continue;
                };
                let fresh = cell
                    .error
                    .is_some_and(|(rev, c, _)| rev == gpu.revision && c == truth.curve);
                if !fresh {
                    // An open curve is measured between its end samples (see `error_against`).
                    let between = doc.schemes.get(si).filter(|_| !curve.closed).and_then(|s| {
                        let window = s.params.window().ok()?;
                        let n = curve.points.len();
                        Some(open_parameters(window, s.params.arity, n, s.levels))
                    });
                    let between = between.as_deref().map(|t| (t, curve.points.len()));
                    cell.error = Some((
                        gpu.revision,
                        truth.curve,
                        error_against(truth.curve, finest, between),
                    ));
                }
            }
        }
    }

    /// The error of curve `curve` refined by scheme `scheme` against its true curve, if it has
    /// one and it is up to date.
    pub fn error_of(&self, curve: usize, scheme: usize) -> Option<CurveError> {
        let cell = self.cells.get(curve)?.get(scheme)?;
        let (rev, _, e) = cell.error?;
        (Some(rev) == cell.refined.finest_gpu().map(|g| g.revision)).then_some(e)
    }

    /// The refinement of curve `curve` by scheme `scheme`.
    pub fn refined(&self, curve: usize, scheme: usize) -> Option<&Refined> {
        self.cells.get(curve)?.get(scheme).map(|c| &c.refined)
    }

    /// The control points of curve `curve` for drawing.
    pub fn control_gpu(&self, curve: usize) -> Option<&GpuPoints> {
        self.control.get(curve).map(|c| &c.1)
    }

    /// The rules and warnings of scheme `scheme`.
    pub fn report_of(&self, scheme: usize) -> Option<&SchemeReport> {
        self.reports.get(scheme).map(|r| &r.report)
    }

    /// Whether some scheme's analysis is still being computed.
    pub fn analysis_pending(&self) -> bool {
        self.reports.iter().any(|r| r.report.analysis_pending())
    }

    /// How long the last update that recomputed something took.
    pub fn last_update_time(&self) -> Duration {
        self.last_update
    }

    /// Changes whenever a refinement result changes.
    pub fn revision(&self) -> u64 {
        self.revision
    }

    /// How many refinements followed a moved point through the local path (instead of
    /// refining from scratch) since the cache was made.
    pub fn local_updates(&self) -> u64 {
        self.local_updates
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::buffers::CHANGE_LOG_LEN;

    #[test]
    fn closed_counts_and_caching() {
        let doc = Document::example();
        let mut cache = RefineCache::new();
        assert!(cache.update(&doc, false));
        let r = cache.refined(0, 0).expect("refined");
        assert_eq!(r.levels().len(), 6);
        assert_eq!(r.finest().map(<[_]>::len), Some(8 * 32));
        assert!(!cache.update(&doc, false));
        let report = cache.report_of(0).expect("report");
        assert_eq!(report.rules[0].rules[0], "x = -1/4: 1/24 (11, 8, 5)");
    }

    #[test]
    fn failure_keeps_the_last_result() {
        let mut doc = Document::example();
        let mut cache = RefineCache::new();
        cache.update(&doc, false);
        // A setting that cannot be refined keeps the last good curve visible.
        doc.schemes[0].levels = 20;
        cache.update(&doc, false);
        let r = cache.refined(0, 0).expect("refined");
        assert!(
            r.error
                .as_deref()
                .is_some_and(|e| e.contains("more than the") && e.contains("use fewer levels"))
        );
        assert_eq!(r.finest().map(<[_]>::len), Some(8 * 32));
        // Data that cannot be refined shows no stale curve.
        doc.schemes[0].levels = 5;
        doc.curves[0].points.truncate(2);
        cache.update(&doc, false);
        let r = cache.refined(0, 0).expect("refined");
        assert!(r.error.is_some());
        assert!(r.levels().is_empty());
    }

    proptest::proptest! {
        #![proptest_config(proptest::prelude::ProptestConfig::with_cases(64))]
        /// Any polygon a user can leave a curve with a true curve at (none, too few, many
        /// points; open or closed), with any scheme and levels, is refined or refused and
        /// its errors measured without a panic, finite where measured.
        #[test]
        fn curves_of_any_length_with_a_true_curve(
            n in 0usize..9,
            closed in proptest::bool::ANY,
            truth in 0usize..4,
            nu in 1usize..4,
            levels in 0u32..6,
        ) {
            let mut doc = Document::example();
            let curve = &mut doc.curves[0];
            curve.points = (0..n)
                .map(|i| {
                    let t = i as f64 * 0.7;
                    [t.cos(), t.sin()]
                })
                .collect();
            curve.closed = closed;
            curve.truth = Some(crate::document::TrueCurve {
                curve: wlsub_core::samples::TestCurve::ALL[truth],
            });
            for s in &mut doc.schemes {
                s.params.nu = nu;
                s.levels = levels;
            }
            let mut cache = RefineCache::new();
            cache.update(&doc, false);
            for si in 0..doc.schemes.len() {
                if let Some(e) = cache.error_of(0, si) {
                    proptest::prop_assert!(e.rmse.is_finite() && e.max.is_finite(), "{e:?}");
                }
            }
        }
    }

    fn bits(levels: &[Vec<[f64; 2]>]) -> Vec<Vec<[u64; 2]>> {
        levels
            .iter()
            .map(|l| l.iter().map(|p| p.map(f64::to_bits)).collect())
            .collect()
    }

    #[test]
    fn a_drag_through_the_local_path_equals_a_full_refinement_bit_for_bit() {
        let mut doc = Document::example();
        // Open and closed curves; a robust and a non-stationary scheme besides LS and WLS.
        doc.curves.push(Curve {
            name: "open".to_owned(),
            points: (0..30)
                .map(|i| [i as f64 * 0.3, (i as f64 * 0.7).sin()])
                .collect(),
            closed: false,
            truth: None,
        });
        doc.schemes.push(ComparedScheme {
            params: SchemeParams {
                nu: 2,
                robust: wlsub_core::Robust::Bisquare,
                robust_levels: 2,
                ..SchemeParams::default()
            },
            ..ComparedScheme::default()
        });
        doc.schemes.push(ComparedScheme {
            params: SchemeParams {
                nu: 2,
                weight: wlsub_core::Weight::Cosine,
                ..SchemeParams::default()
            },
            start_level: 1,
            ..ComparedScheme::default()
        });
        let mut cache = RefineCache::new();
        cache.update(&doc, false);
        let cells = doc.curves.len() * doc.schemes.len();
        for (k, (ci, i)) in [(0, 0), (0, 0), (0, 7), (1, 0), (1, 29), (1, 15)]
            .into_iter()
            .enumerate()
        {
            doc.curves[ci].points[i][0] += 0.1 + 0.01 * k as f64;
            doc.curves[ci].points[i][1] -= 0.05;
            let before = cache.local_updates();
            assert!(cache.update(&doc, true));
            // Every scheme of the moved curve followed it locally.
            assert_eq!(cache.local_updates(), before + doc.schemes.len() as u64);
        }
        let mut fresh = RefineCache::new();
        fresh.update(&doc, false);
        assert_eq!(fresh.local_updates(), 0);
        for ci in 0..doc.curves.len() {
            for si in 0..doc.schemes.len() {
                let a = cache.refined(ci, si).expect("refined");
                let b = fresh.refined(ci, si).expect("refined");
                assert!(a.error.is_none() && b.error.is_none());
                assert_eq!(bits(a.levels()), bits(b.levels()), "curve {ci} scheme {si}");
                for (x, y) in a.gpu_levels.iter().zip(&b.gpu_levels) {
                    assert_eq!(x.points, y.points);
                }
            }
            assert_eq!(
                cache.control_gpu(ci).map(|g| g.points.clone()),
                fresh.control_gpu(ci).map(|g| g.points.clone())
            );
        }
        assert!(cells > 0);
        // Anything but a single moved point refines from scratch.
        let before = cache.local_updates();
        doc.curves[0].points[1][0] += 1.0;
        doc.curves[0].points[2][0] += 1.0;
        cache.update(&doc, true);
        doc.schemes[0].levels = 4;
        cache.update(&doc, true);
        assert_eq!(cache.local_updates(), before);
    }

    #[test]
    fn a_drag_updates_the_drawn_levels_and_the_rest_follow_when_it_ends() {
        let mut doc = Document::example();
        for s in &mut doc.schemes {
            s.levels = 6;
        }
        let mut cache = RefineCache::new();
        // A pane 40 pixels wide draws at most 160 points: level 4 of 8 points (128).
        cache.set_view_width(40.0, 1);
        assert_eq!(cache.draw_budget(), 160);
        cache.update(&doc, false);
        for (k, i) in [0, 0, 3, 7].into_iter().enumerate() {
            doc.curves[0].points[i][0] += 0.1 + 0.01 * k as f64;
            assert!(cache.update(&doc, true));
            for si in 0..doc.schemes.len() {
                let r = cache.refined(0, si).expect("refined");
                assert_eq!(r.current_levels(), 5, "levels 0..=4 are up to date");
                assert_eq!(r.levels()[4].len(), 128);
            }
        }
        // Levels 0..=4 already equal a fresh refinement during the drag.
        let mut fresh = RefineCache::new();
        fresh.update(&doc, false);
        for si in 0..doc.schemes.len() {
            let (a, b) = (
                cache.refined(0, si).expect("a"),
                fresh.refined(0, si).expect("b"),
            );
            assert_eq!(bits(&a.levels()[..5]), bits(&b.levels()[..5]));
        }
        // The drag ends: every level catches up, bit for bit, with its GPU copy.
        assert!(cache.update(&doc, false));
        for si in 0..doc.schemes.len() {
            let (a, b) = (
                cache.refined(0, si).expect("a"),
                fresh.refined(0, si).expect("b"),
            );
            assert_eq!(a.current_levels(), 7);
            assert_eq!(bits(a.levels()), bits(b.levels()));
            for (x, y) in a.gpu_levels.iter().zip(&b.gpu_levels) {
                assert_eq!(x.points, y.points);
            }
        }
        assert!(!cache.update(&doc, false), "nothing left to do");
    }

    #[test]
    fn the_drawn_level_has_about_four_points_per_pixel_and_zooming_in_draws_finer_ones() {
        let mut doc = Document::example();
        doc.schemes[0].levels = 8;
        let mut cache = RefineCache::new();
        cache.update(&doc, false);
        let r = cache.refined(0, 0).expect("refined");
        let lens: Vec<usize> = r.levels().iter().map(Vec::len).collect();
        assert_eq!(lens[8], 8 << 8);
        // The whole curve in view, 200 pixels wide: 800 points at most, so level 6 (512).
        let everything = |_: [f64; 2]| true;
        assert_eq!(r.display_level(draw_budget(200.0, 1), everything), 6);
        // A pane wide enough for every point draws the scheme's own level.
        assert_eq!(r.display_level(draw_budget(1000.0, 1), everything), 8);
        // Zoomed in on a small part of the curve, the same pane draws finer levels.
        let finest = r.levels()[8].clone();
        let centre = finest[0];
        let near = |p: [f64; 2]| (p[0] - centre[0]).abs() < 0.05 && (p[1] - centre[1]).abs() < 0.05;
        let seen = finest.iter().filter(|p| near(**p)).count();
        assert!(
            seen > 0 && seen < 800,
            "{seen} points of level 8 in the zoomed view"
        );
        assert_eq!(r.display_level(draw_budget(200.0, 1), near), 8);
        // Never below level 1, even in a pane too narrow for any refined level.
        assert_eq!(r.display_level(1, everything), 1);
    }

    #[test]
    fn change_logs_merge_the_ranges_since_a_revision() {
        let pts: Vec<[f64; 2]> = (0..10).map(|i| [i as f64, 0.0]).collect();
        let mut g = GpuPoints::new(&pts);
        let r0 = g.revision;
        let span = |r: std::ops::Range<usize>, w: std::ops::Range<usize>| ChangedSpan {
            range: r,
            wrapped: w,
        };
        g.update_span(&pts, &span(2..4, 0..0));
        let r1 = g.revision;
        g.update_span(&pts, &span(8..10, 0..1));
        assert_eq!(g.changes.dirty_since(r1), Some(0..10));
        assert_eq!(g.changes.dirty_since(r0), Some(0..10));
        g.update_span(&pts, &span(5..6, 0..0));
        assert_eq!(g.changes.dirty_since(g.revision), None);
        let mut h = GpuPoints::new(&pts);
        let start = h.revision;
        h.update_span(&pts, &span(2..4, 0..0));
        h.update_span(&pts, &span(6..7, 0..0));
        assert_eq!(h.changes.dirty_since(start), Some(2..7));
        for _ in 0..CHANGE_LOG_LEN {
            h.update_span(&pts, &span(1..2, 0..0));
        }
        assert_eq!(h.changes.dirty_since(start), None, "too old: upload all");
    }

    #[test]
    fn offsets_print_as_fractions() {
        assert_eq!(format_offset(-0.25), "-1/4");
        assert_eq!(format_offset(1.0 / 3.0), "1/3");
        assert_eq!(format_offset(0.0), "0");
    }
}
