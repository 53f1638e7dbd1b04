//! Outlier-robust local fits by iteratively reweighted least squares (IRLS).
//!
//! With fixed weights every scheme is linear in the data, so an outlier moves the curve in
//! proportion to its size (NOTES.md, item 6). The robust mode refits each window with the kernel
//! weight times a residual weight `ρ(e_l / s)`:
//!
//! - **Tukey bisquare** (as LOWESS): `ρ(u) = (1 - u²)²` for `|u| < 1`, else 0, with
//!   `u = e / (6 s)` and `s` the median absolute residual of the window's current fit;
//! - **ℓ1** (Mustafa, Li, Zhang, Deng, CAD 58, 2015): `ρ = 1 / max(|e|, ε s)`, whose fixed point
//!   is the least absolute deviations fit.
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

/// The number of reweighting iterations of a robust fit.
pub const ROBUST_ITERATIONS: usize = 6;

/// A robust scale below this fraction of the data's spread counts as zero.
const ZERO_SCALE: f64 = 1e-11;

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

fn median(values: &mut [f64]) -> f64 {
    values.sort_by(f64::total_cmp);
    let n = values.len();
    if n == 0 {
        0.0
    } else if n % 2 == 1 {
        values[n / 2]
    } else {
        0.5 * (values[n / 2 - 1] + values[n / 2])
    }
}

/// The residual weight of a residual `e` at robust scale `s > 0`.
fn residual_weight(mode: Robust, e: f64, s: f64) -> f64 {
    match mode {
        Robust::Bisquare => {
            let u = e / (6.0 * s);
            if u < 1.0 { (1.0 - u * u).powi(2) } else { 0.0 }
        }
        Robust::L1 => s / e.max(1e-3 * s),
        Robust::None => 1.0,
    }
}

/// How many robust windows were fitted, and how many of them fell back (module docs).
#[derive(Debug, Default)]
pub struct RobustStats {
    windows: AtomicU64,
    fallbacks: AtomicU64,
}

impl RobustStats {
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
    fit::solve_coefficients(design, &weights)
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
        return RobustValue {
            value: apply(plain),
            fell_back: false,
        };
    }
    let m = data.len();
    let spread = {
        let mut s: f64 = 0.0;
        for p in data {
            for (c, c0) in p.iter().zip(&data[0]) {
                s = s.max((c - c0).abs());
            }
        }
        s.max(f64::MIN_POSITIVE)
    };
    // A high-breakdown start: residuals from the coordinate-wise median of the window, so
    // that one huge outlier cannot drag the first weighted fit (and hide among its residuals).
    let mut residual_weights = vec![1.0; m];
    let mut l1_start = vec![1.0; m];
    {
        let mut centre = [0.0; D];
        for (d, c) in centre.iter_mut().enumerate() {
            *c = median(&mut data.iter().map(|p| p[d]).collect::<Vec<_>>());
        }
        let residuals: Vec<f64> = data
            .iter()
            .map(|p| {
                (0..D)
                    .map(|d| (p[d] - centre[d]).powi(2))
                    .sum::<f64>()
                    .sqrt()
            })
            .collect();
        let scale = median(&mut residuals.clone());
        if scale > ZERO_SCALE * spread {
            for ((w, l1), e) in residual_weights
                .iter_mut()
                .zip(l1_start.iter_mut())
                .zip(&residuals)
            {
                *w = residual_weight(mode, *e, scale);
                *l1 = residual_weight(Robust::L1, *e, scale);
            }
        }
    }
    let mut rule = plain.to_vec();
    let mut mode = mode;
    let mut fell_back = false;
    for iteration in 0..ROBUST_ITERATIONS {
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
        // The hat matrix maps the data to the fitted values at the nodes.
        let hat = design * &coef_rows;
        let residuals: Vec<f64> = (0..m)
            .map(|l| {
                let mut fitted = [0.0; D];
                for (q, p) in data.iter().enumerate() {
                    for (f, c) in fitted.iter_mut().zip(p) {
                        *f += hat[(l, q)] * c;
                    }
                }
                fitted
                    .iter()
                    .zip(&data[l])
                    .map(|(f, c)| (c - f).powi(2))
                    .sum::<f64>()
                    .sqrt()
            })
            .collect();
        rule = (eval.transpose() * &coef_rows).iter().copied().collect();
        let scale = median(&mut residuals.clone());
        if scale <= ZERO_SCALE * spread {
            break;
        }
        for (w, e) in residual_weights.iter_mut().zip(&residuals) {
            *w = residual_weight(mode, *e, scale);
        }
    }
    // The last reweighting's fit (or the plain one when the data were exact).
    let value = apply(&rule);
    if value.iter().all(|v| v.is_finite()) {
        RobustValue { value, fell_back }
    } else {
        RobustValue {
            value: apply(plain),
            fell_back: true,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_modes() {
        assert_eq!("bisquare".parse::<Robust>().ok(), Some(Robust::Bisquare));
        assert_eq!("L1".parse::<Robust>().ok(), Some(Robust::L1));
        assert!("median".parse::<Robust>().is_err());
    }

    #[test]
    fn median_of_even_and_odd() {
        assert_eq!(median(&mut [3.0, 1.0, 2.0]), 2.0);
        assert_eq!(median(&mut [4.0, 1.0, 2.0, 3.0]), 2.5);
    }
}
