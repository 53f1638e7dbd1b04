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
use crate::sweep::{CurvePlan, Split};

mod surface;

pub use self::surface::{GridSpan, SurfaceChange, SurfaceRefinement};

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
    pub(super) fn from_span(span: Span) -> Self {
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

    /// How many of the robust windows of the up-to-date levels fall back, as
    /// `(windows, fallbacks)`: counted afresh on the levels as they are, so after any moves it
    /// is what refining the current control points from scratch records (the scheme's
    /// statistics count the windows each call fits, a move's few included). `(0, 0)` without
    /// robust steps; as costly as the robust steps themselves.
    pub fn robust_fallbacks(&self) -> (u64, u64) {
        self.plans
            .iter()
            .zip(&self.levels)
            .take(self.current)
            .map(|(plan, src)| plan.count_fallbacks(src))
            .fold((0, 0), |a, b| (a.0 + b.0, a.1 + b.1))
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::robust::Robust;
    use crate::scheme::SchemeParams;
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

    /// The fallbacks counted on a refinement's levels are the ones a refinement from scratch
    /// records, before and after moves (which record only the windows they refit).
    #[test]
    fn robust_fallbacks_count_the_current_levels_as_a_fresh_refinement() {
        use crate::samples::{Noise, TestCurve, add_noise};
        let params = SchemeParams {
            robust: Robust::Bisquare,
            ..SchemeParams::default().with_nu(4).with_degree(7)
        };
        let noise = Noise {
            sigma: 0.05,
            outlier_fraction: 0.1,
            outlier_size: 2.0,
            seed: 1,
        };
        let mut points = add_noise(&TestCurve::SineMix.sample(41), &noise, true);
        let opts = RefineOptions::default().with_levels(5);
        let fresh = |points: &[[f64; 2]]| {
            let scheme = Scheme::new(params.clone()).expect("scheme");
            let r = CurveRefinement::new(&scheme, points, &opts).expect("refinement");
            (r, scheme.robust_stats().take())
        };
        let (mut r, recorded) = fresh(&points);
        assert!(recorded.1 > 0 && recorded.1 < recorded.0, "{recorded:?}");
        assert_eq!(r.robust_fallbacks(), recorded);
        for (i, y) in [(20, 3.0), (21, -3.0), (5, 0.4)] {
            points[i][1] = y;
            r.move_point(i, points[i]).expect("move");
            assert_eq!(r.robust_fallbacks(), fresh(&points).1, "after moving {i}");
        }
        let linear = Scheme::new(SchemeParams::default()).expect("scheme");
        let plain = CurveRefinement::new(&linear, &points, &opts).expect("refinement");
        assert_eq!(plain.robust_fallbacks(), (0, 0));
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
}
