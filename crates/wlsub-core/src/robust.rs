//! Outlier-robust local fits by iteratively reweighted least squares (IRLS).
//!
//! With fixed weights every scheme is linear in the data, so an outlier moves the curve in
//! proportion to its size (NOTES.md, item 6). The robust mode refits each window with the kernel
//! weight times a residual weight `ρ(e_l / s)`:
//!
//! - **Tukey bisquare** (as LOWESS): `ρ(u) = (1 - u²)²` for `|u| < 1`, else 0, with
//!   `u = e / (6 s)` and `s` the median absolute residual of the window's current fit;
//! - **ℓ1** (Mustafa, Li, Zhang, Deng, CAD 58, 2015): `ρ = 1 / max(|e|, ε s)`, whose fixed point
//!   is the least absolute deviations fit. IRLS approaches it slowly (linearly, from the smooth
//!   side: `ε` bounds the weights of the nearly interpolated points), so it runs until the
//!   objective settles, and the fit that interpolates the points with the smallest residuals
//!   (a vertex of the problem, where its minimum lies) replaces the iterate where it does better.
//!
//! Residuals of points in the plane or in space are Euclidean norms, so all coordinates of a
//! point share one residual weight. When the robust scale is zero (data on the fitted curve), the
//! fit is already exact and the plain scheme's value is kept.
//!
//! **Fallback.** Bisquare gives zero weight to large residuals, and a window with few nonzero
//! kernel weights can then lose rank (or become too badly conditioned to trust). Such a window
//! never fails: it keeps the last determined iterate, and if the very first reweighting is the
//! one that loses rank it continues with ℓ1 weights, which are positive wherever the kernel is,
//! so that the fit stays as determined as the plain one. [`RobustValue::fell_back`] says so, and
//! the callers count it ([`RobustStats`]).

use std::fmt;
use std::str::FromStr;
use std::sync::atomic::{AtomicU64, Ordering};

use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};

use crate::error::{SchemeError, quote};
use crate::fit::{self, FitFailure};
use crate::weight::WeightValue;

/// The number of reweighting iterations of a bisquare fit.
pub const ROBUST_ITERATIONS: usize = 6;

/// The most reweighting iterations of an ℓ1 fit, which stops earlier once its objective
/// settles ([`L1_SETTLED`]): IRLS converges to the least absolute deviations fit linearly, far
/// slower than the bisquare's few steps.
pub const L1_ITERATIONS: usize = 60;

/// An ℓ1 iteration that lowers the objective by less than this fraction of it ends the loop.
const L1_SETTLED: f64 = 1e-12;

/// A robust scale below this fraction of the window's typical distance from its median point
/// counts as zero.
const ZERO_SCALE: f64 = 1e-11;

/// The ℓ1 weight `1 / |e|` is capped at `1 / (L1_FLOOR · s)`, `s` the median residual.
const L1_FLOOR: f64 = 1e-3;

/// A point past this many typical distances from the window's median point is a gross outlier,
/// left out of an ℓ1 fit (see [`robust_value`]).
const L1_GROSS: f64 = 1e6;

/// Weiszfeld steps of the geometric median, which stops earlier once a step moves it by less
/// than [`MEDIAN_SETTLED`] of the points' median distance from it.
const MEDIAN_ITERATIONS: usize = 200;

/// See [`MEDIAN_ITERATIONS`].
const MEDIAN_SETTLED: f64 = 1e-14;

/// The range of the largest component (`2^±450`) in which [`norm`] sums the plain squares.
const PLAIN_NORM_LOW: f64 = f64::from_bits((1023 - 450) << 52);
/// See [`PLAIN_NORM_LOW`].
const PLAIN_NORM_HIGH: f64 = f64::from_bits((1023 + 450) << 52);

/// How a window's fit treats outliers.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Robust {
    /// The plain (linear) fit.
    #[default]
    None,
    /// Tukey's bisquare residual weights.
    Bisquare,
    /// ℓ1 (least absolute deviations) residual weights.
    L1,
}

impl FromStr for Robust {
    type Err = SchemeError;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s.trim().to_ascii_lowercase().as_str() {
            "none" | "off" => Ok(Robust::None),
            "bisquare" | "tukey" => Ok(Robust::Bisquare),
            "l1" | "lad" => Ok(Robust::L1),
            other => Err(SchemeError::InvalidParameter(format!(
                "unknown robust mode {} (expected none, bisquare or l1)",
                quote(other)
            ))),
        }
    }
}

impl fmt::Display for Robust {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Robust::None => "none",
            Robust::Bisquare => "bisquare",
            Robust::L1 => "l1",
        })
    }
}

/// The median of `values` (reordered), by selection.
fn median(values: &mut [f64]) -> f64 {
    let n = values.len();
    if n == 0 {
        return 0.0;
    }
    let (below, &mut middle, _) = values.select_nth_unstable_by(n / 2, f64::total_cmp);
    if n % 2 == 1 {
        middle
    } else {
        let before = below
            .iter()
            .copied()
            .max_by(f64::total_cmp)
            .unwrap_or(middle);
        0.5 * (before + middle)
    }
}

/// The residual weight of a residual `e` at robust scale `s > 0`.
fn residual_weight(mode: Robust, e: f64, s: f64) -> f64 {
    match mode {
        Robust::Bisquare => {
            let u = e / (6.0 * s);
            if u < 1.0 { (1.0 - u * u).powi(2) } else { 0.0 }
        }
        Robust::L1 => s / e.max(L1_FLOOR * s),
        Robust::None => 1.0,
    }
}

/// How many robust windows were fitted, and how many of them fell back (module docs).
#[derive(Debug, Default)]
pub struct RobustStats {
    windows: AtomicU64,
    fallbacks: AtomicU64,
    cancelled: std::sync::atomic::AtomicBool,
}

impl RobustStats {
    /// Tells the refinements running with these stats (with their scheme) that their result is
    /// no longer wanted: their remaining windows take the plain rules (a caller interrupted,
    /// whose work would otherwise run on for minutes). For good: the scheme is the call's own.
    pub fn cancel(&self) {
        self.cancelled.store(true, Ordering::Relaxed);
    }

    /// Whether [`RobustStats::cancel`] was called.
    pub fn cancelled(&self) -> bool {
        self.cancelled.load(Ordering::Relaxed)
    }

    /// Counts one window's fit.
    pub fn record(&self, fell_back: bool) {
        self.windows.fetch_add(1, Ordering::Relaxed);
        if fell_back {
            self.fallbacks.fetch_add(1, Ordering::Relaxed);
        }
    }

    /// The robust windows fitted so far.
    pub fn windows(&self) -> u64 {
        self.windows.load(Ordering::Relaxed)
    }

    /// The windows that fell back so far.
    pub fn fallbacks(&self) -> u64 {
        self.fallbacks.load(Ordering::Relaxed)
    }

    /// Both counts, resetting them: `(windows, fallbacks)`.
    pub fn take(&self) -> (u64, u64) {
        (
            self.windows.swap(0, Ordering::Relaxed),
            self.fallbacks.swap(0, Ordering::Relaxed),
        )
    }
}

/// What masks and analyses of a robust scheme say of themselves (`note` in JSON): they are the
/// numbers of its linear scheme, the robust refit having none of its own.
pub fn linear_note(mode: Robust) -> Option<&'static str> {
    (mode != Robust::None)
        .then_some("the robust mode is non-linear; these are the numbers of its linear scheme")
}

/// The message for `fallbacks` of `windows` robust windows that fell back, if any did.
pub fn fallback_warning(windows: u64, fallbacks: u64) -> Option<String> {
    (fallbacks > 0).then(|| {
        format!(
            "the robust fit fell back in {fallbacks} of {windows} windows: the residual weights left too few points to determine the fit, so those windows keep their last determined fit (or the ℓ1 fit)"
        )
    })
}

/// A robust window's value and whether it fell back (module docs).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RobustValue<const D: usize> {
    /// The fitted value at the evaluation point.
    pub value: [f64; D],
    /// The reweighting lost rank and the window kept a determined fit instead.
    pub fell_back: bool,
}

/// The fit of `design` with the kernel weights times `residual`, as coefficient rows.
fn reweighted_fit(
    design: &DMatrix<f64>,
    kernel: &[WeightValue],
    residual: &[f64],
) -> Result<DMatrix<f64>, FitFailure> {
    let weights: Vec<WeightValue> = kernel
        .iter()
        .zip(residual)
        .map(|(k, r)| match *k {
            WeightValue::Finite(v) => WeightValue::Finite(v * r),
            WeightValue::Singular { order, scale } => WeightValue::Singular {
                order,
                scale: scale * r,
            },
        })
        .collect();
    fit::solve_coefficients_qr(design, &weights)
}

/// The robust fitted value of one window at the evaluation point.
///
/// `design` (`m × n`), `kernel` (one weight per node) and `eval` are those of the plain rule;
/// `data[l]` is the control point at node `l`; `plain` is the plain rule's weights. It does not
/// fail where the plain rule exists: a reweighting that loses rank falls back (module docs).
pub fn robust_value<const D: usize>(
    mode: Robust,
    design: &DMatrix<f64>,
    kernel: &[WeightValue],
    eval: &DVector<f64>,
    plain: &[f64],
    data: &[[f64; D]],
) -> RobustValue<D> {
    robust_fit(mode, design, kernel, eval, plain, data, true).0
}

/// [`robust_value`], with the coefficient rows of the fit taken (None: the plain rule's);
/// `drop_gross` leaves gross outliers out of an ℓ1 fit (the fit without them does not).
fn robust_fit<const D: usize>(
    mode: Robust,
    design: &DMatrix<f64>,
    kernel: &[WeightValue],
    eval: &DVector<f64>,
    plain: &[f64],
    data: &[[f64; D]],
    drop_gross: bool,
) -> (RobustValue<D>, Option<DMatrix<f64>>) {
    let apply = |rule: &[f64]| {
        let mut out = [0.0; D];
        for (w, p) in rule.iter().zip(data) {
            for d in 0..D {
                out[d] += w * p[d];
            }
        }
        out
    };
    if mode == Robust::None {
        let plain_value = RobustValue {
            value: apply(plain),
            fell_back: false,
        };
        return (plain_value, None);
    }
    let m = data.len();
    // A high-breakdown start: residuals from the window's geometric median, so that one huge
    // outlier cannot drag the first weighted fit (and hide among its residuals). The median
    // point moves with the data under translations and rotations, as the fits do.
    let centre = geometric_median(data);
    let residuals: Vec<f64> = data.iter().map(|p| distance(p, &centre)).collect();
    let typical = median(&mut residuals.clone());
    // What a residual is small against: the typical distance from the median point, which an
    // outlier does not inflate (or, with more than half the points on one spot, the largest).
    let reference = if typical > 0.0 {
        typical
    } else {
        residuals.iter().fold(0.0f64, |a, &b| a.max(b))
    }
    .max(f64::MIN_POSITIVE);
    let mut residual_weights = vec![1.0; m];
    let mut l1_start = vec![1.0; m];
    if typical > ZERO_SCALE * reference {
        for ((w, l1), e) in residual_weights
            .iter_mut()
            .zip(l1_start.iter_mut())
            .zip(&residuals)
        {
            *w = residual_weight(mode, *e, typical);
            *l1 = residual_weight(Robust::L1, *e, typical);
        }
    }
    let mut rule = plain.to_vec();
    let asked = mode;
    let mut mode = mode;
    let mut fell_back = false;
    let iterations = match mode {
        Robust::L1 => L1_ITERATIONS,
        _ => ROBUST_ITERATIONS,
    };
    let mut objective = f64::INFINITY;
    let mut last_residuals = None;
    // The coefficient rows of the fit `rule` evaluates (None: the plain rule's).
    let mut chosen: Option<DMatrix<f64>> = None;
    for iteration in 0..iterations {
        // Fitted values at the nodes: the coefficients of the current fit, then V c.
        let coef_rows = match reweighted_fit(design, kernel, &residual_weights) {
            Ok(c) => c,
            Err(_) if iteration == 0 && mode == Robust::Bisquare => {
                // The start lost rank: ℓ1 weights of the same residuals keep every point.
                fell_back = true;
                mode = Robust::L1;
                match reweighted_fit(design, kernel, &l1_start) {
                    Ok(c) => c,
                    Err(_) => break,
                }
            }
            Err(_) => {
                // Keep the last determined iterate (the plain rule if there is none).
                fell_back = true;
                break;
            }
        };
        // Kept for the ℓ1 vertex after the loop.
        let residuals = last_residuals.insert(residual_norms(design, &coef_rows, data));
        rule = (eval.transpose() * &coef_rows).iter().copied().collect();
        chosen = Some(coef_rows);
        let scale = median(&mut residuals.clone());
        if scale <= ZERO_SCALE * reference {
            break;
        }
        if mode == Robust::L1 {
            let now = weighted_sum(kernel, residuals);
            let settled = objective - now <= L1_SETTLED * now;
            objective = objective.min(now);
            if settled {
                break;
            }
        }
        for (w, e) in residual_weights.iter_mut().zip(residuals.iter()) {
            *w = residual_weight(mode, *e, scale);
        }
    }
    // IRLS approaches the ℓ1 fit from the smooth side (residuals below `1e-3 s` keep a
    // bounded weight); the exact fit interpolates as many points as it has coefficients, so
    // the fit through the points nearest the iterate is taken where it does better.
    if asked == Robust::L1
        && mode == Robust::L1
        && !fell_back
        && let Some(residuals) = last_residuals
        && let Some(better) = l1_vertex(design, kernel, data, residuals)
    {
        rule = (eval.transpose() * &better).iter().copied().collect();
        chosen = Some(better);
    }
    // A gross outlier (past `L1_GROSS` typical distances from the window's median point) is
    // left out of the ℓ1 fit. With few points per coefficient the least absolute deviations
    // fit can pass through it (a line through the outlier and one point of three costs less
    // than the line through the other two), and where its fits tie, past about 1e11 times the
    // data's scale f64 cannot tell them apart, so IRLS drifts among them: an outlier of 1e12
    // bent a line's refinement by 12.7, or by 6e11 on a 3-point window.
    if drop_gross
        && asked == Robust::L1
        && mode == Robust::L1
        && !fell_back
        && let Some(better) =
            without_gross_outliers(design, kernel, eval, plain, data, &residuals, reference)
    {
        rule = (eval.transpose() * &better).iter().copied().collect();
        chosen = Some(better);
    }
    // The last reweighting's fit (or the plain one when the data were exact).
    let value = apply(&rule);
    if value.iter().all(|v| v.is_finite()) {
        (RobustValue { value, fell_back }, chosen)
    } else {
        let plain_value = RobustValue {
            value: apply(plain),
            fell_back: true,
        };
        (plain_value, None)
    }
}

/// The coefficient rows of the ℓ1 fit of `data` without its gross outliers (points whose
/// distance from the window's geometric median, `from_median`, is past [`L1_GROSS`] times
/// `reference`), if there are any and the other points determine it.
fn without_gross_outliers<const D: usize>(
    design: &DMatrix<f64>,
    kernel: &[WeightValue],
    eval: &DVector<f64>,
    plain: &[f64],
    data: &[[f64; D]],
    from_median: &[f64],
    reference: f64,
) -> Option<DMatrix<f64>> {
    let gross: Vec<bool> = from_median
        .iter()
        .map(|&e| e > L1_GROSS * reference)
        .collect();
    if !gross.contains(&true) {
        return None;
    }
    let others: Vec<WeightValue> = kernel
        .iter()
        .zip(&gross)
        .map(|(&k, &g)| if g { WeightValue::Finite(0.0) } else { k })
        .collect();
    let (fit, coef_rows) = robust_fit(Robust::L1, design, &others, eval, plain, data, false);
    // Exact on the other points (scale zero), the fit is the first weighted one.
    let coef_rows = match coef_rows {
        Some(c) => c,
        None => reweighted_fit(design, &others, &vec![1.0; data.len()]).ok()?,
    };
    (!fit.fell_back).then_some(coef_rows)
}

fn distance<const D: usize>(a: &[f64; D], b: &[f64; D]) -> f64 {
    norm::<D>(std::array::from_fn(|d| a[d] - b[d]))
}

/// `√(Σ v_d²)` without overflow or underflow of the squares: the components are scaled by the
/// power of two at or below the largest `|v_d|`, which is exact, so the result has the bits of
/// the plain sum wherever that neither overflows nor underflows. The plain sum overflowed
/// past about 1.3e154 (and vanished below 1e-154): the robust weights saw every residual as
/// infinite (or zero), and the robust fit gave up for the plain one without a word.
fn norm<const D: usize>(v: [f64; D]) -> f64 {
    let largest = v.iter().fold(0.0f64, |a, x| a.max(x.abs()));
    // Where the largest square is far from both ends of f64, the plain sum is the scaled
    // one, bit for bit: a square the scaling would round differently (or flush to zero) is
    // below half an ulp of the largest and vanishes in the sum either way.
    if (PLAIN_NORM_LOW..=PLAIN_NORM_HIGH).contains(&largest) {
        return v.iter().map(|x| x * x).sum::<f64>().sqrt();
    }
    if largest == 0.0 || !largest.is_finite() {
        return if v.iter().any(|x| x.is_nan()) {
            f64::NAN
        } else {
            largest
        };
    }
    let scale = fit::power_of_two_floor(largest);
    v.iter().map(|x| (x / scale).powi(2)).sum::<f64>().sqrt() * scale
}

/// The geometric (spatial) median of `points`, the point with the least sum of distances to
/// them, by Weiszfeld's iteration from their centroid: it moves with the points under
/// translations, rotations and scalings (the coordinate-wise median does not rotate with
/// them), and half the points must move to move it far.
fn geometric_median<const D: usize>(points: &[[f64; D]]) -> [f64; D] {
    let n = points.len().max(1) as f64;
    let mut y = [0.0; D];
    for p in points {
        for (c, x) in y.iter_mut().zip(p) {
            *c += x / n;
        }
    }
    let spread = points.iter().fold(0.0f64, |a, p| a.max(distance(p, &y)));
    if !(spread > 0.0 && spread.is_finite()) {
        return y;
    }
    // A point the iterate lands on counts at this distance (its weight stays finite).
    let near = (spread * 1e-18).max(f64::MIN_POSITIVE);
    // The distances from the iterate, which weigh the next step and measure the last one.
    let mut distances = vec![0.0; points.len()];
    let mut step = None;
    for _ in 0..MEDIAN_ITERATIONS {
        let (mut sum, mut total, mut farthest) = ([0.0; D], 0.0, 0.0f64);
        for (p, e) in points.iter().zip(distances.iter_mut()) {
            *e = distance(p, &y);
            farthest = farthest.max(*e);
            let w = 1.0 / e.max(near);
            for (s, x) in sum.iter_mut().zip(p) {
                *s += w * x;
            }
            total += w;
        }
        // The last step against the typical distance from where it led, which an outlier far
        // off does not inflate (a step past the farthest distance's share is not settled
        // either, and needs no median).
        if let Some(step) = step
            && step <= MEDIAN_SETTLED * farthest
            && step <= MEDIAN_SETTLED * median(&mut distances)
        {
            break;
        }
        let next = sum.map(|s| s / total);
        if !next.iter().all(|c| c.is_finite()) {
            break;
        }
        step = Some(distance(&next, &y));
        y = next;
    }
    y
}

/// `Σ_l k_l e_l` of the kernel weights `k` (the finite ones; a singular node is interpolated
/// by every fit, its residual zero) and residuals `e`.
fn weighted_sum(kernel: &[WeightValue], residuals: &[f64]) -> f64 {
    kernel
        .iter()
        .zip(residuals)
        .map(|(k, e)| match k {
            WeightValue::Finite(v) => v * e,
            WeightValue::Singular { .. } => 0.0,
        })
        .sum()
}

/// The residual norms at the nodes of the fit whose coefficient rows are `coef_rows`: the
/// fitted values at the nodes are `design · (coef_rows · data)`.
fn residual_norms<const D: usize>(
    design: &DMatrix<f64>,
    coef_rows: &DMatrix<f64>,
    data: &[[f64; D]],
) -> Vec<f64> {
    let coefficients: Vec<[f64; D]> = (0..coef_rows.nrows())
        .map(|j| {
            let mut c = [0.0; D];
            for (q, p) in data.iter().enumerate() {
                for (c, x) in c.iter_mut().zip(p) {
                    *c += coef_rows[(j, q)] * x;
                }
            }
            c
        })
        .collect();
    data.iter()
        .enumerate()
        .map(|(l, p)| {
            let mut fitted = [0.0; D];
            for (j, c) in coefficients.iter().enumerate() {
                for (f, x) in fitted.iter_mut().zip(c) {
                    *f += design[(l, j)] * x;
                }
            }
            norm::<D>(std::array::from_fn(|d| p[d] - fitted[d]))
        })
        .collect()
}

/// The ℓ1 fit's vertex near an iterate whose residual norms are `residuals`: the fit that
/// interpolates the `n` nodes (as many as the basis has functions) with the smallest residuals,
/// taken, as its coefficient rows, if its kernel-weighted ℓ1 objective is lower; rounds repeat
/// from the better fit while it improves (a handful at most). Windows with singular kernel
/// weights keep the iterate.
fn l1_vertex<const D: usize>(
    design: &DMatrix<f64>,
    kernel: &[WeightValue],
    data: &[[f64; D]],
    mut residuals: Vec<f64>,
) -> Option<DMatrix<f64>> {
    if kernel.iter().any(|k| !matches!(k, WeightValue::Finite(_))) {
        return None;
    }
    let (m, n) = (design.nrows(), design.ncols());
    if n == 0 || n >= m {
        return None;
    }
    let mut best = weighted_sum(kernel, &residuals);
    let mut found = None;
    for _ in 0..4 {
        let mut order: Vec<usize> = (0..m).collect();
        order.sort_by(|&a, &b| residuals[a].total_cmp(&residuals[b]));
        let nodes = &order[..n];
        // Coefficients interpolating the nodes: V_S c = P_S, by SVD of the square V_S (a
        // subset without full rank is no vertex).
        let square = DMatrix::from_fn(n, n, |i, j| design[(nodes[i], j)]);
        if !crate::fit::all_finite(&square) {
            break;
        }
        let select = DMatrix::from_fn(n, m, |i, q| if nodes[i] == q { 1.0 } else { 0.0 });
        let Some(svd) = crate::svd::svd(square) else {
            break;
        };
        let largest = svd.singular_values.max();
        if !largest.is_finite() || largest <= 0.0 || svd.singular_values.min() <= 1e-12 * largest {
            break;
        }
        let Ok(coef_rows) = svd.solve(&select, 0.0) else {
            break;
        };
        let candidate = residual_norms(design, &coef_rows, data);
        let objective = weighted_sum(kernel, &candidate);
        if objective.is_nan() || objective >= best {
            break;
        }
        best = objective;
        residuals = candidate;
        found = Some(coef_rows);
    }
    found
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Robust fits are the same at every scale of f64: data scaled by 2^±510 (exact) refine
    /// to the scaled refinement bit for bit, and an outlier of 1e155 is still rejected. The
    /// squared distances overflowed past about 1.3e154 (and vanished below 1e-154), and the
    /// fits fell back to the plain ones without a word.
    #[test]
    fn robust_fits_hold_at_the_edges_of_f64() {
        use crate::curve::{RefineOptions, refine_curve};
        use crate::scheme::{Scheme, SchemeParams};
        for mode in [Robust::Bisquare, Robust::L1] {
            let scheme = Scheme::new(SchemeParams {
                robust: mode,
                ..SchemeParams::default().with_nu(3)
            })
            .expect("scheme");
            let opts = RefineOptions::default().with_levels(2);
            let mut points: Vec<[f64; 2]> = (0..24)
                .map(|i| {
                    let t = f64::from(i) * 0.3;
                    [t, t.sin()]
                })
                .collect();
            points[11][1] += 5.0;
            let base = refine_curve(&scheme, &points, &opts).expect("refine");
            for k in [510, -510] {
                let s = 2f64.powi(k);
                let scaled: Vec<[f64; 2]> = points.iter().map(|p| [p[0] * s, p[1] * s]).collect();
                let fine = refine_curve(&scheme, &scaled, &opts).expect("refine");
                for (a, b) in fine.iter().zip(&base) {
                    assert_eq!([a[0] / s, a[1] / s], *b, "{mode:?} 2^{k}");
                }
            }
            // An outlier of 1e155 is left out as one of 5 is: the curve keeps to the others.
            let mut huge = points.clone();
            huge[11][1] = 1e155;
            let fine = refine_curve(&scheme, &huge, &opts).expect("refine");
            let largest = fine.iter().fold(0.0f64, |a, p| a.max(p[1].abs()));
            assert!(largest < 10.0, "{mode:?}: {largest}");
        }
    }

    #[test]
    fn parses_modes() {
        assert_eq!("bisquare".parse::<Robust>().ok(), Some(Robust::Bisquare));
        assert_eq!("L1".parse::<Robust>().ok(), Some(Robust::L1));
        assert!("median".parse::<Robust>().is_err());
    }

    /// The ℓ1 fit of each window is the least absolute deviations line, found here by trying
    /// every line through two of the window's points (an ℓ1 line passes through two): the
    /// refined points are that line's values, and an outlier of any size leaves exact linear
    /// data exact.
    #[test]
    fn l1_windows_are_the_least_absolute_deviations_lines() {
        use crate::curve::{RefineOptions, refine_curve};
        use crate::scheme::{Scheme, SchemeParams};
        use crate::weight::Weight;
        let scheme = Scheme::new(
            SchemeParams::default()
                .with_nu(3)
                .with_weight(Weight::Uniform)
                .with_robust(Robust::L1),
        )
        .expect("scheme");
        let opts = RefineOptions::default().with_levels(1);
        let points: Vec<[f64; 2]> = (0..20)
            .map(|x| [f64::from(x), (f64::from(x) / 3.0).sin()])
            .collect();
        let fine = refine_curve(&scheme, &points, &opts).expect("refine");
        let lad = |nodes: &[[f64; 2]]| {
            let cost = |a: f64, b: f64| {
                nodes
                    .iter()
                    .map(|p| (p[1] - a - b * p[0]).abs())
                    .sum::<f64>()
            };
            let mut best = (f64::INFINITY, 0.0, 0.0);
            for (i, p) in nodes.iter().enumerate() {
                for q in &nodes[i + 1..] {
                    let b = (q[1] - p[1]) / (q[0] - p[0]);
                    let a = p[1] - b * p[0];
                    if cost(a, b) < best.0 {
                        best = (cost(a, b), a, b);
                    }
                }
            }
            (best.1, best.2)
        };
        let mut checked = 0;
        for centre in 3..17usize {
            let (a, b) = lad(&points[centre - 3..=centre + 3]);
            for (k, x) in [
                (2 * centre, centre as f64 - 0.25),
                (2 * centre + 1, centre as f64 + 0.25),
            ] {
                let got = fine[k];
                assert!((got[0] - x).abs() < 1e-12, "{k}: {got:?}");
                assert!(
                    (got[1] - (a + b * x)).abs() < 1e-12,
                    "{k}: {got:?} against {}",
                    a + b * x
                );
                checked += 1;
            }
        }
        assert_eq!(checked, 28);
        // The window about node 3 as computed by a linear program elsewhere: 0.619538, 0.703065.
        assert!((fine[6][1] - 0.619538).abs() < 1e-6 && (fine[7][1] - 0.703065).abs() < 1e-6);
        for size in [1.0, 1e2, 1e4, 1e6] {
            let mut line: Vec<[f64; 2]> = (0..20)
                .map(|x| [f64::from(x), 0.5 * f64::from(x) - 1.0])
                .collect();
            line[10][1] += size;
            let fine = refine_curve(&scheme, &line, &opts).expect("refine");
            // Windows holding the outlier still fit the line exactly.
            for p in &fine {
                assert!((p[1] - (0.5 * p[0] - 1.0)).abs() < 1e-10, "{size}: {p:?}");
            }
        }
    }

    #[test]
    fn median_of_even_and_odd() {
        assert_eq!(median(&mut [3.0, 1.0, 2.0]), 2.0);
        assert_eq!(median(&mut [4.0, 1.0, 2.0, 3.0]), 2.5);
    }

    /// A plane curve's samples with noise, outliers inside and one at the end.
    fn outlier_curve() -> Vec<[f64; 2]> {
        (0..25)
            .map(|k| {
                let t = 5.0 * f64::from(k) / 24.0;
                let noise = 0.05 * (f64::from(k) * 2.7).sin();
                let outlier = match k {
                    4 => -2.4,
                    14 => 1.7,
                    24 => -1.3,
                    _ => 0.0,
                };
                [t, (1.3 * t).sin() + noise + outlier]
            })
            .collect()
    }

    /// Robust fits use Euclidean residuals and a rotation-equivariant start (the geometric
    /// median), so the refined curve turns with its data: rotate, refine, rotate back gives the
    /// curve refined as it was, for every robust mode and for rotations of any angle (the
    /// coordinate-wise median this start replaces made an end outlier followed in one frame and
    /// rejected in another, 1.7 apart).
    #[test]
    fn robust_curves_turn_with_their_data() {
        use crate::curve::{RefineOptions, refine_curve};
        use crate::scheme::{Scheme, SchemeParams};
        let points = outlier_curve();
        let opts = RefineOptions::default().with_levels(1);
        for (nu, degree) in [(3, 2), (2, 1), (8, 3)] {
            let scheme = Scheme::new(
                SchemeParams::default()
                    .with_nu(nu)
                    .with_degree(degree)
                    .with_robust(Robust::Bisquare),
            )
            .expect("scheme");
            let base = refine_curve(&scheme, &points, &opts).expect("refine");
            for angle in [0.5f64, std::f64::consts::FRAC_PI_4, 2.0, -1.1] {
                let (c, s) = (angle.cos(), angle.sin());
                let turned: Vec<[f64; 2]> = points
                    .iter()
                    .map(|p| [c * p[0] - s * p[1], s * p[0] + c * p[1]])
                    .collect();
                let fine = refine_curve(&scheme, &turned, &opts).expect("refine");
                for (a, b) in base.iter().zip(&fine) {
                    let back = [c * b[0] + s * b[1], -s * b[0] + c * b[1]];
                    let d = ((a[0] - back[0]).powi(2) + (a[1] - back[1]).powi(2)).sqrt();
                    assert!(
                        d < 1e-9,
                        "ν {nu}, p {degree}, angle {angle}: {a:?} against {back:?}"
                    );
                }
            }
        }
    }

    /// The scale below which a window counts as exact is relative to its typical distance
    /// from its median point, not to its largest spread: an outlier of 1e12 or 1e15 (the
    /// sentinel values measured data carry) is rejected like one of 1e3, and exact linear data
    /// stay on their line.
    #[test]
    fn outliers_of_any_size_are_rejected() {
        use crate::curve::{RefineOptions, refine_curve};
        use crate::scheme::{Scheme, SchemeParams};
        let opts = RefineOptions::default().with_levels(1);
        for (mode, nu, degree) in [
            (Robust::Bisquare, 2, 1),
            (Robust::Bisquare, 3, 2),
            (Robust::L1, 2, 1),
            // Quadratic ℓ1 fits tie with a fit bent towards an outlier at a window's edge.
            (Robust::L1, 3, 2),
            // Windows of few points per coefficient, whose least absolute deviations fit can
            // pass through an outlier (a line through it and one point of three): gross ones
            // are left out.
            (Robust::L1, 1, 1),
            (Robust::L1, 2, 2),
            (Robust::L1, 2, 3),
            (Robust::L1, 3, 3),
        ] {
            let few =
                mode == Robust::L1 && matches!((nu, degree), (1, 1) | (2, 2) | (2, 3) | (3, 3));
            let scheme = Scheme::new(
                SchemeParams::default()
                    .with_nu(nu)
                    .with_degree(degree)
                    .with_robust(mode),
            )
            .expect("scheme");
            for (size, at) in [1e3, 1e9, 1e12, 1e13, 1e15]
                .into_iter()
                .filter(|&s| !few || s >= 1e9)
                .flat_map(|s| [(s, 7), (s, 9), (s, 19)])
            {
                let mut line: Vec<[f64; 2]> = (0..20)
                    .map(|x| [f64::from(x), 0.5 * f64::from(x) - 1.0])
                    .collect();
                line[at][1] += size;
                let fine = refine_curve(&scheme, &line, &opts).expect("refine");
                for p in &fine {
                    assert!(
                        (p[1] - (0.5 * p[0] - 1.0)).abs() < 1e-9,
                        "{mode} ν {nu} p {degree}, outlier {size:e} at {at}: {p:?}"
                    );
                }
            }
        }
    }
}
