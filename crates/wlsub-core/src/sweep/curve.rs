//! Curve sweeps: one step of a curve (or of one grid direction) as a stencil over precomputed
//! rules, and several linear steps chained in one pass.
//!
//! New point `k` is one rule (`m` weights) applied to `m` consecutive coarse points. The
//! interior loop runs over the coarse windows `g`, writing the `b` new points of each with `m`
//! (and `b = 2, 3`) as compile-time constants; the shifted windows at the ends of an open curve
//! and the wrapped windows of a closed one go point by point. Both compute `Σ_l w_l p_l` from
//! `0.0`, `l` ascending.

use std::ops::Range;

use nalgebra::{DMatrix, DVector};
use rayon::prelude::*;

use super::{CHUNK, MAX_WINDOW, PointSink, Split, Sweep, run};
use crate::ends::{self, EndState, Ends};
use crate::error::SchemeError;
use crate::fit;
use crate::layout::Axis;
use crate::robust::{self, Robust};
use crate::scheme::{self, Scheme};
use crate::weight::WeightValue;

// ---------------------------------------------------------------------------------------------
// Kernels.

/// `Σ_l w_l p_l` with fixed `M`, from `0.0`, `l` ascending.
#[inline(always)]
pub(super) fn dot<const D: usize, const M: usize>(w: &[f64; M], win: &[[f64; D]; M]) -> [f64; D] {
    let mut acc = [0.0; D];
    for l in 0..M {
        for d in 0..D {
            acc[d] += w[l] * win[l][d];
        }
    }
    acc
}

/// `Σ_l w_l src[start + l]` with indices taken cyclically.
#[inline]
pub(super) fn wrapped_dot<const D: usize>(src: &[[f64; D]], start: i64, w: &[f64]) -> [f64; D] {
    let n = src.len() as i64;
    let mut acc = [0.0; D];
    for (l, &wl) in w.iter().enumerate() {
        let p = src[(start + l as i64).rem_euclid(n) as usize];
        for d in 0..D {
            acc[d] += wl * p[d];
        }
    }
    acc
}

/// An index no loop reaches, hidden from the optimiser.
///
/// The interior loops end with `if g == never() && …nan… { break }`: an exit that cannot fire
/// but that the compiler cannot rule out, so that it does not vectorise *across* windows (two
/// windows per register, with shuffles and register spills) and vectorises each point's
/// coordinates instead, which is 10–35% faster here (measured with SSE2, `D = 2, 3`,
/// `m = 3…7`, `b = 2, 3`). It changes no arithmetic.
#[inline(always)]
pub(super) fn never() -> usize {
    std::hint::black_box(usize::MAX)
}

fn groups_fixed<const D: usize, const M: usize, const B: usize>(
    rules: &[[f64; M]; B],
    src: &[[f64; D]],
    out: &mut [[f64; D]],
) {
    let stop = never();
    let (chunks, _) = out.as_chunks_mut::<B>();
    for (g, (chunk, win)) in chunks.iter_mut().zip(src.array_windows::<M>()).enumerate() {
        for (o, r) in chunk.iter_mut().zip(rules) {
            *o = dot(r, win);
        }
        if g == stop && chunk[0][0].is_nan() {
            break;
        }
    }
}

fn groups_width<const D: usize, const M: usize>(
    rules: &[f64],
    b: usize,
    src: &[[f64; D]],
    out: &mut [[f64; D]],
) {
    let (rules, _) = rules.as_chunks::<M>();
    if b == 2
        && let Some(r) = rules.first_chunk::<2>()
    {
        return groups_fixed::<D, M, 2>(r, src, out);
    }
    if b == 3
        && let Some(r) = rules.first_chunk::<3>()
    {
        return groups_fixed::<D, M, 3>(r, src, out);
    }
    let stop = never();
    for (g, (chunk, win)) in out
        .chunks_exact_mut(b)
        .zip(src.array_windows::<M>())
        .enumerate()
    {
        for (o, r) in chunk.iter_mut().zip(rules) {
            *o = dot(r, win);
        }
        if g == stop && chunk[0][0].is_nan() {
            break;
        }
    }
}

/// Window `g` of `src` (`g = 0, 1, …`) makes `out[b g + α]` by rule `α` (`rules[α m + l]`).
pub(super) fn fill_groups<const D: usize>(
    rules: &[f64],
    b: usize,
    m: usize,
    src: &[[f64; D]],
    out: &mut [[f64; D]],
) {
    macro_rules! widths {
        ($($m:literal)*) => {
            match m {
                $($m => return groups_width::<D, $m>(rules, b, src, out),)*
                _ => {}
            }
        };
    }
    widths!(2 3 4 5 6 7 8 9 10 11 12);
    for (g, chunk) in out.chunks_exact_mut(b).enumerate() {
        let win = &src[g..g + m];
        for (o, r) in chunk.iter_mut().zip(rules.chunks_exact(m)) {
            let mut acc = [0.0; D];
            for (w, p) in r.iter().zip(win) {
                for d in 0..D {
                    acc[d] += w * p[d];
                }
            }
            *o = acc;
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Curve plans.

/// The robust per-window problem of one rule class.
#[derive(Clone, Debug)]
struct RobustProblem {
    design: DMatrix<f64>,
    kernel: Vec<WeightValue>,
    eval: DVector<f64>,
}

#[derive(Clone, Debug)]
struct RobustPlan {
    mode: Robust,
    /// One per rule class; `None` where the rule is kept (an end point of interpolating ends).
    problems: Vec<Option<RobustProblem>>,
    stats: std::sync::Arc<robust::RobustStats>,
}

/// One refinement step of a curve (or one direction of a grid) of `n` points.
#[derive(Clone, Debug)]
pub(crate) struct CurvePlan {
    pub axis: Axis,
    /// Rule class `c` is `weights[c m..(c + 1) m]`.
    weights: Vec<f64>,
    robust: Option<RobustPlan>,
}

impl CurvePlan {
    /// The plan of level `level` for `n` points (`n ≥ m`, checked by the caller), open ends
    /// extrapolated.
    pub fn new(
        scheme: &Scheme,
        level: u32,
        n: usize,
        closed: bool,
        robust: Robust,
    ) -> Result<Self, SchemeError> {
        let state = EndState::start(Ends::Extrapolate);
        Self::with_ends(scheme, level, n, closed, robust, state).map(|(plan, _)| plan)
    }

    /// The plan of level `level` for `n` points whose ends are in `state`, and the state of
    /// the polygon it makes ([`crate::ends`]).
    pub(crate) fn with_ends(
        scheme: &Scheme,
        level: u32,
        n: usize,
        closed: bool,
        robust: Robust,
        state: EndState,
    ) -> Result<(Self, EndState), SchemeError> {
        let window = scheme.window();
        let rules = scheme.rules(level)?;
        let (axis, next) = if closed {
            (Axis::new(window, scheme.arity(), n, true), state)
        } else {
            ends::open_axis(window, scheme.arity(), n, state)
        };
        let params = scheme.params();
        let basis = &params.basis;
        let mut weights = Vec::with_capacity((axis.classes.len() + axis.fits.len()) * window.len());
        for &(alpha, shift) in &axis.classes {
            if shift == 0 {
                weights.extend_from_slice(&rules.rules[alpha].weights);
            } else {
                let rule = scheme.shifted_rule(level, alpha, shift).map_err(|e| {
                    end_error(scheme, level, rules.level, alpha, shift, n).unwrap_or(e)
                })?;
                weights.extend_from_slice(&rule.weights);
            }
        }
        for fit in &axis.fits {
            if fit.is_copy() {
                let mut unit = vec![0.0; window.len()];
                unit[fit.constrained] = 1.0;
                weights.extend_from_slice(&unit);
                continue;
            }
            let (design, kernel, eval) = ends::end_fit_problem(params, basis, fit, rules.level);
            let rule = fit::solve_rule_qr(&design, &kernel, &eval).map_err(|f| {
                scheme::fit_error(
                    f,
                    format!(
                        "the end window of the open polygon at level {level} (interpolating ends) with {}",
                        params.describe()
                    ),
                )
            })?;
            weights.extend_from_slice(&rule.weights);
        }
        let robust = if robust == Robust::None {
            None
        } else {
            let mut problems: Vec<Option<RobustProblem>> = axis
                .classes
                .iter()
                .map(|&(alpha, shift)| {
                    let x = window.offset(params.arity, alpha) + shift as f64;
                    let (design, kernel, eval) =
                        scheme::curve_fit_problem(params, basis, &window, x, rules.level);
                    Some(RobustProblem {
                        design,
                        kernel,
                        eval,
                    })
                })
                .collect();
            problems.extend(axis.fits.iter().map(|fit| {
                // The end point itself stays exact.
                (!fit.is_copy()).then(|| {
                    let (design, kernel, eval) =
                        ends::end_fit_problem(params, basis, fit, rules.level);
                    RobustProblem {
                        design,
                        kernel,
                        eval,
                    }
                })
            }));
            Some(RobustPlan {
                mode: robust,
                problems,
                stats: scheme.robust_stats(),
            })
        };
        Ok((
            CurvePlan {
                axis,
                weights,
                robust,
            },
            next,
        ))
    }

    /// The step refits robustly (non-linear).
    pub fn is_robust(&self) -> bool {
        self.robust.is_some()
    }

    /// The new points.
    pub fn out_len(&self) -> usize {
        self.axis.out_len
    }

    #[inline]
    pub(crate) fn rule(&self, class: usize) -> &[f64] {
        let m = self.axis.width;
        &self.weights[class * m..(class + 1) * m]
    }

    /// New points `k0, k0 + 1, …` into `out` (linear plans only).
    pub fn fill<const D: usize>(&self, src: &[[f64; D]], k0: usize, out: &mut [[f64; D]]) {
        let ax = &self.axis;
        let (b, m) = (ax.arity, ax.width);
        let (fs, fe) = (ax.fast_start, ax.fast_end());
        let k1 = k0 + out.len();
        let mut k = k0;
        while k < k1 {
            if k >= fs && k < fe && (k - fs).is_multiple_of(b) && k + b <= k1 {
                let g = (k - fs) / b + ax.inner;
                let groups = (k1.min(fe) - k) / b;
                fill_groups(
                    &self.weights[..b * m],
                    b,
                    m,
                    &src[g..g + groups + m - 1],
                    &mut out[k - k0..k - k0 + groups * b],
                );
                k += groups * b;
            } else {
                let (s, c) = ax.point(k);
                out[k - k0] = wrapped_dot(src, s, self.rule(c));
                k += 1;
            }
        }
    }

    /// New points `k0, k0 + 1, …` into `out` from a window of the coarse points: `src[i]` is
    /// coarse point `src_start + i`, and must cover the windows of those new points (linear
    /// plans only).
    ///
    /// Closed plans count *unwrapped*: new point `k` (any integer) reads the window from
    /// `⌊k / b⌋ + first` and coarse point `j` stands for `j mod n`, so no window wraps inside a
    /// window buffer. Open plans use plain indices.
    pub fn fill_window<const D: usize>(
        &self,
        src: &[[f64; D]],
        src_start: i64,
        k0: i64,
        out: &mut [[f64; D]],
    ) {
        let ax = &self.axis;
        let (b, m) = (ax.arity as i64, ax.width);
        let k1 = k0 + out.len() as i64;
        let rules = &self.weights[..ax.arity * m];
        let mut k = k0;
        if ax.closed {
            while k < k1 {
                let g = k.div_euclid(b);
                let s = (g + ax.first - src_start) as usize;
                if k.rem_euclid(b) == 0 && k + b <= k1 {
                    let groups = ((k1 - k) / b) as usize;
                    let at = (k - k0) as usize;
                    fill_groups(
                        rules,
                        ax.arity,
                        m,
                        &src[s..s + groups + m - 1],
                        &mut out[at..at + groups * ax.arity],
                    );
                    k += groups as i64 * b;
                } else {
                    let c = k.rem_euclid(b) as usize;
                    out[(k - k0) as usize] = wrapped_dot(&src[s..s + m], 0, self.rule(c));
                    k += 1;
                }
            }
            return;
        }
        let (fs, fe) = (ax.fast_start as i64, ax.fast_end() as i64);
        while k < k1 {
            if k >= fs && k < fe && (k - fs) % b == 0 && k + b <= k1 {
                let g = (k - fs) / b + ax.inner as i64;
                let groups = ((k1.min(fe) - k) / b) as usize;
                let s = (g - src_start) as usize;
                let at = (k - k0) as usize;
                fill_groups(
                    rules,
                    ax.arity,
                    m,
                    &src[s..s + groups + m - 1],
                    &mut out[at..at + groups * ax.arity],
                );
                k += groups as i64 * b;
            } else {
                let (start, c) = ax.point(k as usize);
                let s = (start - src_start) as usize;
                out[(k - k0) as usize] = wrapped_dot(&src[s..s + m], 0, self.rule(c));
                k += 1;
            }
        }
    }

    /// The coarse points (as [`CurvePlan::fill_window`] counts them) that new points `k0..k1`
    /// read, `k0 < k1`.
    fn window_sources(&self, k0: i64, k1: i64) -> (i64, i64) {
        let ax = &self.axis;
        if ax.closed {
            let b = ax.arity as i64;
            (
                k0.div_euclid(b) + ax.first,
                (k1 - 1).div_euclid(b) + ax.first + ax.width as i64,
            )
        } else {
            (
                ax.point(k0 as usize).0,
                ax.point(k1 as usize - 1).0 + ax.width as i64,
            )
        }
    }

    /// New point `k`, by the robust fit where the plan has one.
    fn value<const D: usize>(&self, src: &[[f64; D]], k: usize) -> Result<[f64; D], SchemeError> {
        let (s, c) = self.axis.point(k);
        if self.robust.is_none() {
            return Ok(wrapped_dot(src, s, self.rule(c)));
        }
        Ok(self.robust_value(src, k, true))
    }

    /// How many of the step's robust windows fall back on `src`, as `(windows, fallbacks)`,
    /// counted afresh (not recorded in the scheme's statistics); `(0, 0)` for a linear step.
    /// The windows are those [`CurvePlan::run`] fits, so after local updates this is what a
    /// refinement from scratch would count.
    pub fn count_fallbacks<const D: usize>(&self, src: &[[f64; D]]) -> (u64, u64) {
        use rayon::prelude::*;
        let Some(rp) = &self.robust else {
            return (0, 0);
        };
        let (windows, fallbacks) = (0..self.out_len())
            .into_par_iter()
            .with_min_len(64)
            .filter(|&k| rp.problems[self.axis.point(k).1].is_some())
            .map(|k| {
                let fell_back = self.robust_fit(src, k).is_some_and(|r| r.fell_back);
                (1u64, u64::from(fell_back))
            })
            .reduce(|| (0, 0), |a, b| (a.0 + b.0, a.1 + b.1));
        (windows, fallbacks)
    }

    /// New point `k` of a robust plan, its fit recorded in the statistics if `record`.
    fn robust_value<const D: usize>(&self, src: &[[f64; D]], k: usize, record: bool) -> [f64; D] {
        let (_, c) = self.axis.point(k);
        let fit = self.robust_fit(src, k);
        if record && let (Some(rp), Some(r)) = (&self.robust, &fit) {
            rp.stats.record(r.fell_back);
        }
        match fit {
            Some(r) => r.value,
            None => {
                let (s, _) = self.axis.point(k);
                let m = self.axis.width;
                let n = src.len() as i64;
                let mut win = [[0.0; D]; MAX_WINDOW];
                for (l, g) in win[..m].iter_mut().enumerate() {
                    *g = src[(s + l as i64).rem_euclid(n) as usize];
                }
                wrapped_dot(&win[..m], 0, self.rule(c))
            }
        }
    }

    /// The robust fit of new point `k`, or `None` where the plan keeps the plain rule (no
    /// robust problem for its class, a linear plan, or a cancelled refinement).
    fn robust_fit<const D: usize>(
        &self,
        src: &[[f64; D]],
        k: usize,
    ) -> Option<robust::RobustValue<D>> {
        let (s, c) = self.axis.point(k);
        let rp = self.robust.as_ref()?;
        let m = self.axis.width;
        let mut gathered = [[0.0; D]; MAX_WINDOW];
        let n = src.len() as i64;
        let win: &[[f64; D]] = if s >= 0 && s + m as i64 <= n {
            &src[s as usize..s as usize + m]
        } else {
            for (l, g) in gathered[..m].iter_mut().enumerate() {
                *g = src[(s + l as i64).rem_euclid(n) as usize];
            }
            &gathered[..m]
        };
        let p = rp.problems[c].as_ref()?;
        // A refinement its caller gave up on (Ctrl-C in Python) runs out on the plain rules.
        if rp.stats.cancelled() {
            return None;
        }
        Some(robust::robust_value(
            rp.mode,
            &p.design,
            &p.kernel,
            &p.eval,
            self.rule(c),
            win,
        ))
    }

    /// New points `k0, k0 + 1, …` into `out`, robust or not.
    pub fn fill_checked<const D: usize>(
        &self,
        src: &[[f64; D]],
        k0: usize,
        out: &mut [[f64; D]],
    ) -> Result<(), SchemeError> {
        if self.robust.is_none() {
            self.fill(src, k0, out);
            return Ok(());
        }
        for (i, o) in out.iter_mut().enumerate() {
            *o = self.value(src, k0 + i)?;
        }
        Ok(())
    }

    /// The whole step: `out` is cleared and gets [`CurvePlan::out_len`] points.
    pub fn run<const D: usize>(
        &self,
        src: &[[f64; D]],
        out: &mut Vec<[f64; D]>,
        split: Split,
    ) -> Result<(), SchemeError> {
        if self.robust.is_none() {
            run(&CurveSweep { plan: self, src }, out, split);
            return Ok(());
        }
        out.clear();
        let len = self.out_len();
        out.reserve_exact(len);
        // A robust fit costs microseconds per point: split far earlier, collect in order and
        // report the first failure in output order, as the serial loop would.
        if split.parallel(len.saturating_mul(64)) {
            let mut values = Vec::new();
            (0..len)
                .into_par_iter()
                .with_min_len((split.min_task / 64).max(1))
                .map(|k| self.value(src, k))
                .collect_into_vec(&mut values);
            for v in values {
                out.push(v?);
            }
        } else {
            for k in 0..len {
                out.push(self.value(src, k)?);
            }
        }
        Ok(())
    }
}

/// Why the shifted end window of new point `α` (shifted `shift` nodes) of an open polygon of
/// `n` points cannot be fitted, when the reason is that too few points have nonzero weight at
/// its parameter; `None` for any other reason.
///
/// The window is already the one nearest the point (its nodes are the first or last `m`
/// points), so no other window of the data reaches more points: only a weight that reaches
/// further, a smaller basis or a closed curve can fit it.
fn end_error(
    scheme: &Scheme,
    level: u32,
    weight_level: u32,
    alpha: usize,
    shift: i64,
    n: usize,
) -> Option<SchemeError> {
    let params = scheme.params();
    let window = scheme.window();
    let x = window.offset(params.arity, alpha) + shift as f64;
    let reached = window
        .nodes()
        .iter()
        .filter(|&&l| params.weight.value(x - l as f64, weight_level) != WeightValue::Finite(0.0))
        .count();
    let needed = params.basis.dimension();
    if reached >= needed || n < needed {
        return None;
    }
    // The parameter in the polygon's own units: node 0 of the window is point `-first` (head)
    // or `n - m - first` (tail).
    let (start, which, outside, inside) = if shift < 0 {
        (0.0, "first", "before", "after")
    } else {
        ((n - window.len()) as f64, "last", "after", "before")
    };
    let t = x + start - window.first() as f64;
    let past = if shift < 0 { -t } else { t - (n - 1) as f64 };
    // Where the point is: past the end point, on it, or inside the polygon.
    let place = if past > 0.0 {
        format!("{past} {outside} the {which} point")
    } else if past < 0.0 {
        format!("{} {inside} the {which} point", -past)
    } else {
        format!("at the {which} point")
    };
    let t = t + 0.0;
    // How far a weight must reach to see `needed` points.
    let mut distances: Vec<f64> = (0..n).map(|j| (t - j as f64).abs()).collect();
    distances.sort_by(f64::total_cmp);
    let reach = distances[needed - 1];
    let wider = match params.weight {
        crate::weight::Weight::Tricube { .. } => format!("a tricube half width above {reach}"),
        _ => format!("a weight that is nonzero up to a distance of {reach}"),
    };
    Some(SchemeError::SingularFit {
        context: format!(
            "the {which} new point of the open polygon at level {level} (parameter {t}, \
             {place}) with {}",
            params.describe()
        ),
        reason: format!(
            "only {} nonzero weight there and the fit needs {needed}, and no \
             window of the data reaches more; use {wider}, a smaller basis (lower degree), or a \
             closed curve",
            crate::error::counted(reached as u64, "point has", "points have")
        ),
    })
}

// ---------------------------------------------------------------------------------------------
// Running curve steps.

struct CurveSweep<'a, const D: usize> {
    plan: &'a CurvePlan,
    src: &'a [[f64; D]],
}

impl<const D: usize> Sweep<D> for CurveSweep<'_, D> {
    fn len(&self) -> usize {
        self.plan.out_len()
    }

    fn emit<S: PointSink<D>>(&self, range: Range<usize>, mut sink: S) -> S {
        let mut buf = [[0.0; D]; CHUNK];
        let mut k = range.start;
        while k < range.end {
            let n = (range.end - k).min(CHUNK);
            self.plan.fill(self.src, k, &mut buf[..n]);
            sink = sink.take(&buf[..n]);
            k += n;
        }
        sink
    }
}

/// Final points computed at a time by one thread of a chained curve refinement.
pub const CHAIN_CHUNK: usize = 4096;

/// Several linear curve steps in one pass: each run of final points is computed from the
/// windows of coarser points it needs, level by level, in small buffers that stay in cache, so
/// the intermediate levels are never written out (a few points at the edges of each run are
/// computed twice, by the same operations).
struct ChainSweep<'a, const D: usize> {
    /// Steps from `input` to the final level, in order.
    plans: &'a [CurvePlan],
    input: &'a [[f64; D]],
}

impl<const D: usize> Sweep<D> for ChainSweep<'_, D> {
    fn len(&self) -> usize {
        self.plans
            .last()
            .map_or(self.input.len(), CurvePlan::out_len)
    }

    fn emit<S: PointSink<D>>(&self, range: Range<usize>, mut sink: S) -> S {
        let steps = self.plans.len();
        let closed = self.plans.first().is_some_and(|p| p.axis.closed);
        let n0 = self.input.len() as i64;
        // spans[j]: the points of level j needed (level 0: the input).
        let mut spans = vec![(0i64, 0i64); steps + 1];
        let mut bufs: Vec<Vec<[f64; D]>> = vec![Vec::new(); steps];
        let mut out = vec![[0.0; D]; CHAIN_CHUNK.min(range.len())];
        let mut k = range.start;
        while k < range.end {
            let n = (range.end - k).min(CHAIN_CHUNK);
            spans[steps] = (k as i64, (k + n) as i64);
            for j in (0..steps).rev() {
                spans[j] = self.plans[j].window_sources(spans[j + 1].0, spans[j + 1].1);
            }
            // The input's window: in place, or gathered cyclically.
            let (s0, e0) = spans[0];
            let gathered = closed && (s0 < 0 || e0 > n0);
            if gathered {
                bufs[0].clear();
                bufs[0].extend((s0..e0).map(|u| self.input[u.rem_euclid(n0) as usize]));
            }
            for j in 1..steps {
                let (lower, upper) = bufs.split_at_mut(j);
                let src: &[[f64; D]] = if j == 1 && !gathered {
                    &self.input[s0 as usize..e0 as usize]
                } else {
                    &lower[j - 1]
                };
                let dst = &mut upper[0];
                let (a, z) = spans[j];
                dst.resize((z - a) as usize, [0.0; D]);
                self.plans[j - 1].fill_window(src, spans[j - 1].0, a, dst);
            }
            let src: &[[f64; D]] = if steps == 1 && !gathered {
                &self.input[s0 as usize..e0 as usize]
            } else {
                &bufs[steps - 1]
            };
            let chunk = &mut out[..n];
            self.plans[steps - 1].fill_window(src, spans[steps - 1].0, k as i64, chunk);
            sink = sink.take(chunk);
            k += n;
        }
        sink
    }
}

/// Runs the linear steps `plans` from `input` in one pass into `out` (cleared), without
/// keeping the intermediate levels.
pub(crate) fn run_chain<const D: usize>(
    plans: &[CurvePlan],
    input: &[[f64; D]],
    out: &mut Vec<[f64; D]>,
    split: Split,
) {
    debug_assert!(plans.iter().all(|p| p.robust.is_none()));
    if plans.is_empty() {
        out.clear();
        out.extend_from_slice(input);
        return;
    }
    run(&ChainSweep { plans, input }, out, split);
}
