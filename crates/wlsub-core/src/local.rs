//! Live editing: refinements that keep every level and, when one control point moves,
//! recompute only the refined points it reaches.
//!
//! New point `k` of a step reads a window of `m` coarse points, so a change of coarse points
//! `lo..hi` reaches exactly the new points whose window meets `lo..hi` — at most
//! `b (hi - lo + m - 1)` of them (a few more at the shifted ends of open curves). Level by level
//! that span grows by about `b (m - 1)` points, independent of the size of the data. The
//! points recomputed are computed by the same operations as in a full refinement, and every
//! other point reads unchanged data, so after any sequence of moves every level is
//! bit-identical to refining the moved control points from scratch. The robust mode is
//! non-linear but window-local, and non-stationary schemes use each level's own rules, so the
//! same holds for both.
//!
//! **Wrapping.** On a closed curve (or a closed direction of a net) the span can run past the
//! last index and on from 0: [`ChangedSpan`] holds it as `range` and `wrapped`, the second one
//! empty unless it wraps.
//!
//! ```
//! use wlsub_core::local::CurveRefinement;
//! use wlsub_core::{RefineOptions, Scheme, SchemeParams};
//!
//! let scheme = Scheme::new(SchemeParams::default().with_nu(2)).unwrap();
//! let points: Vec<[f64; 2]> = (0..100).map(|i| [i as f64, (i as f64).sin()]).collect();
//! let mut refinement =
//!     CurveRefinement::new(&scheme, &points, &RefineOptions::default().with_closed(true))
//!         .unwrap();
//! let change = refinement.move_point(0, [0.0, 1.0]).unwrap();
//! // Index 0 of a closed curve: the finest span wraps from the end round to the start.
//! let finest = change.finest();
//! assert!(!finest.range.is_empty() && finest.wrapped.start == 0);
//! for range in finest.ranges() {
//!     let _upload = &refinement.finest()[range];
//! }
//! ```

use std::ops::Range;

use crate::curve::{self, RefineOptions};
use crate::error::SchemeError;
use crate::layout::Span;
use crate::scheme::Scheme;
use crate::surface::{self, Net, SurfaceMesh, SurfaceScheme};
use crate::sweep::{CurvePlan, NetPlan, NormalSweep, Split};

/// The indices of one level that changed: `range`, then `wrapped` (from index 0) when the span
/// of a closed curve or direction runs past its last index; `wrapped` is empty otherwise.
#[derive(Clone, Debug, Default, PartialEq, Eq, Hash)]
pub struct ChangedSpan {
    /// The changed indices from the start of the span (up to the end of the level).
    pub range: Range<usize>,
    /// The changed indices after wrapping past the end: `0..j`, or empty.
    pub wrapped: Range<usize>,
}

impl ChangedSpan {
    fn from_span(span: Span) -> Self {
        let (range, wrapped) = span.pieces();
        ChangedSpan { range, wrapped }
    }

    /// Nothing changed.
    pub fn is_empty(&self) -> bool {
        self.range.is_empty() && self.wrapped.is_empty()
    }

    /// The number of changed indices.
    pub fn len(&self) -> usize {
        self.range.len() + self.wrapped.len()
    }

    /// Index `i` changed.
    pub fn contains(&self, i: usize) -> bool {
        self.range.contains(&i) || self.wrapped.contains(&i)
    }

    /// The span wraps past the end (two ranges).
    pub fn wraps(&self) -> bool {
        !self.wrapped.is_empty()
    }

    /// The non-empty ranges, `range` first: one or two buffer regions to upload.
    pub fn ranges(&self) -> impl Iterator<Item = Range<usize>> + '_ {
        [self.range.clone(), self.wrapped.clone()]
            .into_iter()
            .filter(|r| !r.is_empty())
    }

    /// The changed indices, in span order.
    pub fn indices(&self) -> impl Iterator<Item = usize> + '_ {
        self.range.clone().chain(self.wrapped.clone())
    }

    /// The smallest single range holding every changed index (`0..end` of both pieces when it
    /// wraps), for consumers that take one range.
    pub fn hull(&self) -> Range<usize> {
        if self.wrapped.is_empty() {
            self.range.clone()
        } else if self.range.is_empty() {
            self.wrapped.clone()
        } else {
            0..self.range.end
        }
    }
}

/// What one move changed in a curve: a span per level, the control points first.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct CurveChange {
    /// `levels[k]` are the changed points of level `k` (`levels[0]`: the moved control point).
    pub levels: Vec<ChangedSpan>,
}

impl CurveChange {
    /// The changed points of the finest level.
    pub fn finest(&self) -> &ChangedSpan {
        // `levels` always holds the control points' span at least.
        &self.levels[self.levels.len() - 1]
    }
}

/// A curve refinement that keeps every level and updates them locally when a point moves.
///
/// The rules of every level (shifted end rules and robust problems included) are prepared
/// once in [`CurveRefinement::new`]; a move costs time in proportion to the points it changes.
#[derive(Clone, Debug)]
pub struct CurveRefinement<const D: usize> {
    plans: Vec<CurvePlan>,
    levels: Vec<Vec<[f64; D]>>,
    closed: bool,
    split: Split,
    /// Levels `0..=current` are up to date; finer ones wait for [`CurveRefinement::catch_up`].
    current: usize,
}

impl<const D: usize> CurveRefinement<D> {
    /// Refines `points` as [`curve::refine_curve_levels`] does and keeps the levels.
    pub fn new(
        scheme: &Scheme,
        points: &[[f64; D]],
        opts: &RefineOptions,
    ) -> Result<Self, SchemeError> {
        Self::new_with(scheme, points, opts, Split::DEFAULT)
    }

    pub(crate) fn new_with(
        scheme: &Scheme,
        points: &[[f64; D]],
        opts: &RefineOptions,
        split: Split,
    ) -> Result<Self, SchemeError> {
        let resolved = curve::resolved_scheme(scheme, points.len(), opts)?;
        let scheme = resolved.as_ref().unwrap_or(scheme);
        let window = scheme.window();
        curve::check_polygon(points, window, "the polygon")?;
        curve::check_size(window, scheme.arity(), points.len(), opts)?;
        let plans = curve::curve_plans(scheme, points.len(), opts)?;
        let lens: Vec<usize> = plans.iter().map(CurvePlan::out_len).collect();
        let mut levels = Vec::with_capacity(opts.levels as usize + 1);
        levels.push(points.to_vec());
        for (plan, mut out) in plans.iter().zip(curve::level_buffers(&lens)?) {
            let src = &levels[levels.len() - 1];
            plan.run(src, &mut out, split)?;
            levels.push(out);
        }
        let current = plans.len();
        Ok(CurveRefinement {
            plans,
            levels,
            closed: opts.closed,
            split,
            current,
        })
    }

    /// Every level, the control points first.
    pub fn levels(&self) -> &[Vec<[f64; D]>] {
        &self.levels
    }

    /// Level `k` (0: the control points), if there is one.
    pub fn level(&self, k: usize) -> Option<&[[f64; D]]> {
        self.levels.get(k).map(Vec::as_slice)
    }

    /// The control points.
    pub fn control_points(&self) -> &[[f64; D]] {
        &self.levels[0]
    }

    /// The finest level.
    pub fn finest(&self) -> &[[f64; D]] {
        &self.levels[self.levels.len() - 1]
    }

    /// The number of refinement steps.
    pub fn steps(&self) -> usize {
        self.plans.len()
    }

    /// Closed (cyclic).
    pub fn is_closed(&self) -> bool {
        self.closed
    }

    /// Takes the levels, the control points first.
    pub fn into_levels(self) -> Vec<Vec<[f64; D]>> {
        self.levels
    }

    /// Moves control point `i` to `p` and recomputes the points it reaches at every level.
    ///
    /// Fails, changing nothing, if `i` is out of range, `p` is not finite, or a robust fit
    /// fails for the new data.
    pub fn move_point(&mut self, i: usize, p: [f64; D]) -> Result<CurveChange, SchemeError> {
        self.move_point_to_level(i, p, self.plans.len())
    }

    /// Moves control point `i` to `p` and brings only levels `0..=depth` up to date; the
    /// finer levels wait for [`CurveRefinement::catch_up`] (a drag that draws a coarse level
    /// pays only for that level). `levels[k]` of the change is the span of level `k` that
    /// changed, for `k ≤ depth`; a level that was waiting is recomputed whole.
    ///
    /// Fails, changing nothing, as [`CurveRefinement::move_point`] does.
    pub fn move_point_to_level(
        &mut self,
        i: usize,
        p: [f64; D],
        depth: usize,
    ) -> Result<CurveChange, SchemeError> {
        let n = self.levels[0].len();
        if i >= n {
            return Err(SchemeError::InvalidInput(format!(
                "point {} does not exist (the polygon has {n})",
                i + 1
            )));
        }
        if p.iter().any(|c| !c.is_finite()) {
            return Err(SchemeError::InvalidInput(format!(
                "the new position of point {} is not finite",
                i + 1
            )));
        }
        let depth = depth.min(self.plans.len());
        let old = self.levels[0][i];
        let current = self.current;
        self.levels[0][i] = p;
        match self.update_from(Span::single(i, n), depth) {
            Ok(levels) => Ok(CurveChange { levels }),
            Err(e) => {
                // The old data refined before, and the same points are recomputed from them.
                self.levels[0][i] = old;
                let _ = self.update_from(Span::single(i, n), depth);
                self.current = current;
                Err(e)
            }
        }
    }

    /// Whether every level is up to date (no move is waiting for [`CurveRefinement::catch_up`]).
    pub fn is_current(&self) -> bool {
        self.current == self.plans.len()
    }

    /// The finest level that is up to date (`steps()` unless a move left finer ones waiting).
    pub fn current_level(&self) -> usize {
        self.current
    }

    /// Recomputes the levels left waiting by [`CurveRefinement::move_point_to_level`]; returns
    /// the levels recomputed (each one whole). Afterwards every level is bit-identical to a
    /// full refinement of the control points.
    pub fn catch_up(&mut self) -> Result<Range<usize>, SchemeError> {
        let from = self.current;
        for k in from..self.plans.len() {
            let (lower, upper) = self.levels.split_at_mut(k + 1);
            self.plans[k].run(&lower[k], &mut upper[0], self.split)?;
            self.current = k + 1;
        }
        Ok(from + 1..self.plans.len() + 1)
    }

    /// Replaces all control points (as many as before) and recomputes every level with the
    /// prepared rules; fails, changing nothing, if the count differs or a point is not finite.
    pub fn set_control_points(&mut self, points: &[[f64; D]]) -> Result<(), SchemeError> {
        let n = self.levels[0].len();
        if points.len() != n {
            return Err(SchemeError::InvalidInput(format!(
                "the refinement has {n} control points, got {}",
                points.len()
            )));
        }
        if let Some(i) = points.iter().position(|p| p.iter().any(|c| !c.is_finite())) {
            return Err(SchemeError::InvalidInput(format!(
                "point {} is not finite",
                i + 1
            )));
        }
        let old = std::mem::replace(&mut self.levels[0], points.to_vec());
        let steps = self.plans.len();
        match self.update_from(Span::full(n), steps) {
            Ok(_) => Ok(()),
            Err(e) => {
                self.levels[0] = old;
                let _ = self.update_from(Span::full(n), steps);
                Err(e)
            }
        }
    }

    /// Updates levels `1..=depth` after the control points in `first` changed; a level that
    /// was waiting (above `self.current`) is recomputed whole. Levels above `depth` wait.
    fn update_from(&mut self, first: Span, depth: usize) -> Result<Vec<ChangedSpan>, SchemeError> {
        let mut spans = Vec::with_capacity(depth + 1);
        spans.push(ChangedSpan::from_span(first));
        let mut span = first;
        let current = self.current;
        for (k, plan) in self.plans.iter().enumerate().take(depth) {
            let mut out = plan.axis.affected(span);
            if k + 1 > current {
                out = Span::full(out.total);
            }
            let (lower, upper) = self.levels.split_at_mut(k + 1);
            let (src, dst) = (&lower[k], &mut upper[0]);
            if out.len == out.total {
                // Everything: the whole sweep, on all threads.
                plan.run(src, dst, self.split)?;
            } else {
                let (a, b) = out.pieces();
                for piece in [a, b] {
                    let start = piece.start;
                    plan.fill_checked(src, start, &mut dst[piece])?;
                }
            }
            spans.push(ChangedSpan::from_span(out));
            span = out;
        }
        self.current = depth;
        Ok(spans)
    }
}

/// A rectangle of grid points that changed: `rows × cols`, each possibly wrapping.
#[derive(Clone, Debug, Default, PartialEq, Eq, Hash)]
pub struct GridSpan {
    /// The changed rows (first grid index, direction `u`).
    pub rows: ChangedSpan,
    /// The changed columns (second index, direction `v`).
    pub cols: ChangedSpan,
}

impl GridSpan {
    fn from_spans(rows: Span, cols: Span) -> Self {
        GridSpan {
            rows: ChangedSpan::from_span(rows),
            cols: ChangedSpan::from_span(cols),
        }
    }

    /// Point `(r, c)` changed.
    pub fn contains(&self, r: usize, c: usize) -> bool {
        self.rows.contains(r) && self.cols.contains(c)
    }

    /// The number of changed points.
    pub fn len(&self) -> usize {
        self.rows.len() * self.cols.len()
    }

    /// Nothing changed.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The one or two runs of whole rows holding the change, as ranges of row-major point
    /// indices in a grid `cols` wide (contiguous regions of the position buffer to upload).
    pub fn row_ranges(&self, cols: usize) -> impl Iterator<Item = Range<usize>> + '_ {
        self.rows
            .ranges()
            .map(move |r| r.start * cols..r.end * cols)
    }
}

/// What one move changed in a surface: a rectangle per level, and the normals of the finest.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct SurfaceChange {
    /// `levels[k]` are the changed points of level `k` (`levels[0]`: the moved vertex).
    pub levels: Vec<GridSpan>,
    /// The changed normals of the finest level (one row and column more on each side).
    pub normals: GridSpan,
}

impl SurfaceChange {
    /// The changed points of the finest level.
    pub fn finest(&self) -> &GridSpan {
        &self.levels[self.levels.len() - 1]
    }
}

/// A surface refinement that keeps every level (and the finest level's normals) and updates
/// them locally when a vertex of the control net moves.
#[derive(Clone, Debug)]
pub struct SurfaceRefinement {
    plans: Vec<NetPlan>,
    levels: Vec<Net>,
    normals: Vec<[f64; 3]>,
    temp: Vec<[f64; 3]>,
    split: Split,
}

impl SurfaceRefinement {
    /// Refines `net` as [`surface::refine_surface`] does and keeps the levels.
    pub fn new(
        scheme: &SurfaceScheme,
        net: &Net,
        opts: &RefineOptions,
    ) -> Result<Self, SchemeError> {
        Self::new_with(scheme, net, opts, Split::DEFAULT)
    }

    pub(crate) fn new_with(
        scheme: &SurfaceScheme,
        net: &Net,
        opts: &RefineOptions,
        split: Split,
    ) -> Result<Self, SchemeError> {
        surface::check_net(scheme, net, opts)?;
        let mut plans = Vec::with_capacity(opts.levels as usize);
        let (mut rows, mut cols) = (net.rows, net.cols);
        for step in 0..opts.levels {
            let plan = surface::net_plan(
                scheme,
                opts.start_level + step,
                rows,
                cols,
                net.wrap_u,
                net.wrap_v,
            )?;
            (rows, cols) = plan.out_dims();
            plans.push(plan);
        }
        // Every level and the normals are reserved before any is computed.
        let mut lens: Vec<usize> = plans
            .iter()
            .map(|p| p.out_dims().0 * p.out_dims().1)
            .collect();
        lens.push(rows * cols);
        let mut bufs = curve::level_buffers(&lens)?;
        let mut normals = bufs.pop().unwrap_or_default();
        let mut levels = Vec::with_capacity(opts.levels as usize + 1);
        levels.push(net.clone());
        for (plan, mut points) in plans.iter().zip(bufs) {
            let src = &levels[levels.len() - 1];
            plan.run(&src.points, &mut points, split);
            let (rows, cols) = plan.out_dims();
            levels.push(Net {
                rows,
                cols,
                points,
                wrap_u: net.wrap_u,
                wrap_v: net.wrap_v,
            });
        }
        if let Some(f) = levels.last() {
            normal_sweep(f).run(&mut normals, split);
        }
        Ok(SurfaceRefinement {
            plans,
            levels,
            normals,
            temp: Vec::new(),
            split,
        })
    }

    /// Every level, the control net first.
    pub fn levels(&self) -> &[Net] {
        &self.levels
    }

    /// The control net.
    pub fn control_net(&self) -> &Net {
        &self.levels[0]
    }

    /// The finest level.
    pub fn finest(&self) -> &Net {
        &self.levels[self.levels.len() - 1]
    }

    /// The unit normals of the finest level (as [`surface::grid_normals`]).
    pub fn normals(&self) -> &[[f64; 3]] {
        &self.normals
    }

    /// The finest level as a mesh, equal to what [`surface::refine_surface`] returns.
    pub fn mesh(&self) -> SurfaceMesh {
        let f = self.finest();
        SurfaceMesh {
            rows: f.rows,
            cols: f.cols,
            wrap_u: f.wrap_u,
            wrap_v: f.wrap_v,
            positions: f.points.clone(),
            normals: self.normals.clone(),
        }
    }

    /// Moves vertex `(r, c)` of the control net to `p` and recomputes the points it reaches at
    /// every level, and the normals around them.
    ///
    /// Fails, changing nothing, if `(r, c)` is outside the net or `p` is not finite.
    pub fn move_vertex(
        &mut self,
        r: usize,
        c: usize,
        p: [f64; 3],
    ) -> Result<SurfaceChange, SchemeError> {
        let (rows, cols) = (self.levels[0].rows, self.levels[0].cols);
        if r >= rows || c >= cols {
            return Err(SchemeError::InvalidInput(format!(
                "vertex ({r}, {c}) is outside the {rows}×{cols} net"
            )));
        }
        if p.iter().any(|x| !x.is_finite()) {
            return Err(SchemeError::InvalidInput(format!(
                "the new position of vertex ({r}, {c}) is not finite"
            )));
        }
        self.levels[0].points[r * cols + c] = p;
        let (mut rs, mut cs) = (Span::single(r, rows), Span::single(c, cols));
        let mut spans = vec![GridSpan::from_spans(rs, cs)];
        for (k, plan) in self.plans.iter().enumerate() {
            let (u, v) = plan.axes();
            (rs, cs) = (u.affected(rs), v.affected(cs));
            let (lower, upper) = self.levels.split_at_mut(k + 1);
            plan.fill_rect(
                &lower[k].points,
                &mut upper[0].points,
                rs,
                cs,
                &mut self.temp,
                self.split,
            );
            spans.push(GridSpan::from_spans(rs, cs));
        }
        let f = &self.levels[self.levels.len() - 1];
        let (nr, nc) = (rs.widened(1, f.wrap_u), cs.widened(1, f.wrap_v));
        normal_sweep(f).fill_rect(&mut self.normals, nr, nc, self.split);
        Ok(SurfaceChange {
            levels: spans,
            normals: GridSpan::from_spans(nr, nc),
        })
    }
}

fn normal_sweep(net: &Net) -> NormalSweep<'_> {
    NormalSweep {
        rows: net.rows,
        cols: net.cols,
        points: &net.points,
        wrap_u: net.wrap_u,
        wrap_v: net.wrap_v,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::robust::Robust;
    use crate::scheme::SchemeParams;
    use crate::surface::{Combine, SurfaceFit, SurfaceParams};
    use crate::sweep::reference;
    use crate::sweep::testing::{Rng, pool};
    use crate::weight::Weight;
    use crate::window::WindowKind;

    fn bits<const D: usize>(v: &[[f64; D]]) -> Vec<[u64; D]> {
        v.iter().map(|p| p.map(f64::to_bits)).collect()
    }

    /// Every level by the plain reference loop.
    fn reference_levels<const D: usize>(
        scheme: &Scheme,
        points: &[[f64; D]],
        opts: &RefineOptions,
    ) -> Vec<Vec<[f64; D]>> {
        let mut levels = vec![points.to_vec()];
        for step in 0..opts.levels {
            let next = reference::curve_step(
                scheme,
                opts.start_level + step,
                &levels[step as usize],
                opts.closed,
                curve::robust_mode(scheme.params(), step),
            )
            .expect("reference");
            levels.push(next);
        }
        levels
    }

    fn check_curve<const D: usize>(scheme: &Scheme, closed: bool, levels: u32, rng: &mut Rng) {
        let m = scheme.window().len();
        let n = m + 3 + rng.below(12);
        let opts = RefineOptions::default()
            .with_levels(levels)
            .with_closed(closed)
            .with_start_level(1);
        let mut points: Vec<[f64; D]> = rng.points(n);
        let pool = pool();
        let split = Split {
            min_parallel: 0,
            min_task: 5,
        };
        let mut refinement = pool
            .install(|| CurveRefinement::new_with(scheme, &points, &opts, split))
            .expect("refinement");
        let mut before = refinement.levels().to_vec();
        // Moves at both ends and inside.
        for i in [0, n - 1, 1, n / 2, rng.below(n)] {
            let p: [f64; D] = rng.points(1)[0];
            let change = refinement.move_point(i, p).expect("move");
            points[i] = p;
            let want = reference_levels(scheme, &points, &opts);
            let what = format!("{} closed={closed} n={n} i={i}", scheme.params().describe());
            assert_eq!(change.levels.len(), want.len());
            for (k, (got, want)) in refinement.levels().iter().zip(&want).enumerate() {
                assert_eq!(bits(got), bits(want), "{what} level {k}");
                // Points outside the reported span did not change.
                for (j, (a, b)) in got.iter().zip(&before[k]).enumerate() {
                    if a.map(f64::to_bits) != b.map(f64::to_bits) {
                        assert!(change.levels[k].contains(j), "{what} level {k} point {j}");
                    }
                }
            }
            before = refinement.levels().to_vec();
        }
        // And the full refinement agrees.
        let full = curve::refine_curve_levels(scheme, &points, &opts).expect("refine");
        for (a, b) in refinement.levels().iter().zip(&full) {
            assert_eq!(bits(a), bits(b));
        }
    }

    #[test]
    fn curve_moves_match_a_full_refinement_bit_for_bit() {
        let mut rng = Rng::new(11);
        for kind in [WindowKind::Odd, WindowKind::Even] {
            for (nu, degree) in [(1, 1), (2, 3)] {
                for arity in [2, 3] {
                    for weight in [Weight::Uniform, Weight::Inverse { power: 1.0 }] {
                        let params = SchemeParams {
                            window: kind,
                            nu,
                            arity,
                            weight,
                            ..SchemeParams::default().with_degree(degree)
                        };
                        let scheme = Scheme::new(params).expect("scheme");
                        for closed in [false, true] {
                            check_curve::<2>(&scheme, closed, 3, &mut rng);
                            check_curve::<3>(&scheme, closed, 2, &mut rng);
                        }
                    }
                }
            }
        }
    }

    #[test]
    fn robust_and_non_stationary_moves_match_bit_for_bit() {
        let mut rng = Rng::new(12);
        let robust = SchemeParams {
            nu: 2,
            robust: Robust::Bisquare,
            robust_levels: 2,
            ..SchemeParams::default()
        };
        let conic = SchemeParams {
            nu: 2,
            basis: crate::basis::Basis::Trig { omega: 0.7 },
            ..SchemeParams::default()
        };
        for params in [robust, conic] {
            let scheme = Scheme::new(params).expect("scheme");
            for closed in [false, true] {
                check_curve::<2>(&scheme, closed, 3, &mut rng);
            }
        }
    }

    #[test]
    fn replacing_all_points_matches_a_full_refinement() {
        let scheme = Scheme::new(SchemeParams::default().with_nu(2)).expect("scheme");
        let mut rng = Rng::new(6);
        let opts = RefineOptions::default().with_levels(3);
        let mut r = CurveRefinement::new(&scheme, &rng.points::<2>(30), &opts).expect("new");
        let pts: Vec<[f64; 2]> = rng.points(30);
        r.set_control_points(&pts).expect("set");
        let full = curve::refine_curve_levels(&scheme, &pts, &opts).expect("refine");
        for (a, b) in r.levels().iter().zip(&full) {
            assert_eq!(bits(a), bits(b));
        }
        assert!(r.set_control_points(&pts[..29]).is_err());
    }

    #[test]
    fn moves_that_leave_fine_levels_waiting_catch_up_bit_for_bit() {
        let mut rng = Rng::new(21);
        for (closed, robust) in [
            (false, Robust::None),
            (true, Robust::None),
            (false, Robust::Bisquare),
        ] {
            let params = SchemeParams {
                nu: 2,
                arity: 3,
                robust,
                ..SchemeParams::default()
            };
            let scheme = Scheme::new(params).expect("scheme");
            let opts = RefineOptions::default().with_levels(4).with_closed(closed);
            let mut points: Vec<[f64; 2]> = rng.points(17);
            let mut r = CurveRefinement::new(&scheme, &points, &opts).expect("refinement");
            // A drag drawn at level 2: three moves, each recomputing levels 0..=2 only.
            for (i, depth) in [(3, 2), (4, 2), (3, 1), (16, 2)] {
                let p: [f64; 2] = rng.points(1)[0];
                let change = r.move_point_to_level(i, p, depth).expect("move");
                points[i] = p;
                assert_eq!(change.levels.len(), depth + 1);
                assert_eq!(r.current_level(), depth);
                assert!(!r.is_current());
                let want = reference_levels(&scheme, &points, &opts);
                let pairs = r.levels().iter().zip(&want).take(depth + 1);
                for (k, (got, want)) in pairs.enumerate() {
                    assert_eq!(bits(got), bits(want), "closed={closed} level {k}");
                }
            }
            // A move of every level while some wait recomputes the waiting ones whole.
            let p: [f64; 2] = rng.points(1)[0];
            r.move_point(8, p).expect("move");
            points[8] = p;
            assert!(r.is_current());
            let want = reference_levels(&scheme, &points, &opts);
            for (k, (a, b)) in r.levels().iter().zip(&want).enumerate() {
                assert_eq!(bits(a), bits(b), "closed={closed} level {k}");
            }
            // The drag ends: the waiting levels catch up.
            let p: [f64; 2] = rng.points(1)[0];
            r.move_point_to_level(0, p, 1).expect("move");
            points[0] = p;
            assert_eq!(r.catch_up().expect("catch up"), 2..5);
            assert!(r.is_current());
            let full = curve::refine_curve_levels(&scheme, &points, &opts).expect("refine");
            for (k, (a, b)) in r.levels().iter().zip(&full).enumerate() {
                assert_eq!(bits(a), bits(b), "closed={closed} level {k}");
            }
            assert_eq!(r.catch_up().expect("nothing waits"), 5..5);
        }
    }

    #[test]
    fn a_move_near_index_zero_of_a_closed_curve_wraps() {
        let scheme = Scheme::new(SchemeParams::default().with_nu(2)).expect("scheme");
        let pts: Vec<[f64; 2]> = Rng::new(5).points(40);
        let opts = RefineOptions::default().with_closed(true).with_levels(2);
        let mut r = CurveRefinement::new(&scheme, &pts, &opts).expect("refinement");
        let change = r.move_point(0, [3.0, 4.0]).expect("move");
        let level1 = &change.levels[1];
        // Windows -2..2 around each coarse point: groups 38, 39, 0, 1, 2 → points 76..80, 0..6.
        assert_eq!(level1.range, 76..80);
        assert_eq!(level1.wrapped, 0..6);
        assert!(change.finest().wraps());
        assert_eq!(change.finest().hull().start, 0);
        assert!(r.move_point(40, [0.0, 0.0]).is_err());
        assert!(r.move_point(1, [f64::NAN, 0.0]).is_err());
    }

    #[test]
    fn surface_moves_match_a_full_refinement_bit_for_bit() {
        let mut rng = Rng::new(13);
        let pool = pool();
        for fit in [SurfaceFit::Tensor, SurfaceFit::Total] {
            for kind in [WindowKind::Odd, WindowKind::Even] {
                for arity in [2, 3] {
                    let params = SurfaceParams {
                        curve: SchemeParams {
                            window: kind,
                            nu: if kind == WindowKind::Odd { 1 } else { 2 },
                            arity,
                            weight: Weight::Inverse { power: 1.0 },
                            ..SchemeParams::default()
                        },
                        fit,
                        combine: Combine::Product,
                    };
                    let scheme = SurfaceScheme::new(params).expect("scheme");
                    let m = scheme.window().len();
                    for (wu, wv) in [(false, false), (true, false), (false, true), (true, true)] {
                        let (rows, cols) = (m + 2, m + 4);
                        let mut net =
                            Net::new(rows, cols, rng.points(rows * cols), wu, wv).expect("net");
                        let opts = RefineOptions::default().with_levels(2);
                        let split = Split {
                            min_parallel: 0,
                            min_task: 7,
                        };
                        let mut refinement = pool
                            .install(|| SurfaceRefinement::new_with(&scheme, &net, &opts, split))
                            .expect("refinement");
                        for (r, c) in [(0, 0), (rows - 1, cols - 1), (1, cols / 2)] {
                            let p = rng.points::<3>(1)[0];
                            let before = refinement.mesh();
                            let change = refinement.move_vertex(r, c, p).expect("move");
                            net.points[r * cols + c] = p;
                            let mut want = net.clone();
                            for (k, got) in refinement.levels().iter().enumerate().skip(1) {
                                want = reference::net_step(&scheme, k as u32 - 1, &want)
                                    .expect("reference");
                                assert_eq!((got.rows, got.cols), (want.rows, want.cols));
                                if refinement.plans[k - 1].is_factored() {
                                    // Separable total-degree rules agree to rounding; the
                                    // full refinement below checks the bits.
                                    for (a, b) in got.points.iter().zip(&want.points) {
                                        assert!((0..3).all(|d| (a[d] - b[d]).abs() < 1e-11));
                                    }
                                    want.points.clone_from(&got.points);
                                } else {
                                    assert_eq!(bits(&got.points), bits(&want.points));
                                }
                            }
                            let full =
                                surface::refine_surface(&scheme, &net, &opts).expect("refine");
                            let mesh = refinement.mesh();
                            assert_eq!(bits(&mesh.positions), bits(&full.positions));
                            assert_eq!(bits(&mesh.normals), bits(&full.normals));
                            // Outside the reported rectangles nothing changed.
                            let f = change.finest();
                            for (q, (a, b)) in
                                mesh.positions.iter().zip(&before.positions).enumerate()
                            {
                                if a != b {
                                    assert!(f.contains(q / mesh.cols, q % mesh.cols));
                                }
                            }
                            for (q, (a, b)) in mesh.normals.iter().zip(&before.normals).enumerate()
                            {
                                if a != b {
                                    assert!(change.normals.contains(q / mesh.cols, q % mesh.cols));
                                }
                            }
                        }
                    }
                }
            }
        }
    }

    proptest::proptest! {
        #![proptest_config(proptest::prelude::ProptestConfig::with_cases(48))]

        /// Any net, wraps, fit, window, arity, levels and sequence of moves: every level and
        /// the normals are the bits of refining the moved net from scratch.
        #[test]
        fn surface_moves_match_a_full_refinement_for_any_net(
            total in proptest::bool::ANY,
            even in proptest::bool::ANY,
            arity in 2usize..=3,
            levels in 1u32..=3,
            extra in (0usize..6, 0usize..9),
            wraps in (proptest::bool::ANY, proptest::bool::ANY),
            seed in 0u64..1000,
            moves in proptest::collection::vec((0usize..64, 0usize..64), 1..4),
        ) {
            let params = SurfaceParams {
                curve: SchemeParams {
                    window: if even { WindowKind::Even } else { WindowKind::Odd },
                    nu: if even { 2 } else { 1 },
                    arity,
                    weight: Weight::Inverse { power: 1.0 },
                    ..SchemeParams::default()
                },
                fit: if total { SurfaceFit::Total } else { SurfaceFit::Tensor },
                combine: Combine::Product,
            };
            let scheme = SurfaceScheme::new(params).expect("scheme");
            let m = scheme.window().len();
            let (rows, cols) = (m + extra.0, m + extra.1);
            let mut rng = Rng::new(seed);
            let mut net = Net::new(rows, cols, rng.points(rows * cols), wraps.0, wraps.1)
                .expect("net");
            let opts = RefineOptions::default().with_levels(levels);
            let mut refinement = SurfaceRefinement::new(&scheme, &net, &opts).expect("refinement");
            for (r, c) in moves {
                let (r, c) = (r % rows, c % cols);
                let p = rng.points::<3>(1)[0];
                refinement.move_vertex(r, c, p).expect("move");
                net.points[r * cols + c] = p;
            }
            let mut want = net.clone();
            for (k, got) in refinement.levels().iter().enumerate().skip(1) {
                want = surface::refine_net_step(&scheme, k as u32 - 1, &want).expect("step");
                proptest::prop_assert_eq!(bits(&got.points), bits(&want.points), "level {}", k);
            }
            let full = surface::refine_surface(&scheme, &net, &opts).expect("refine");
            proptest::prop_assert_eq!(bits(&refinement.normals), bits(&full.normals));
        }
    }
}
