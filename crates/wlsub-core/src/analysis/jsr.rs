//! The bracket of the joint spectral radius of a difference scheme: the k-step norms of its
//! iterated masks as the first upper bound, tightened by invariant polytopes with coarse to
//! fine slacks, against the lower bound of the product search, rounded outwards.

use std::time::Instant;

use super::AnalysisOptions;
use super::polytope::{Budget, polytope_bound};
use super::products::{MAX_MATRIX_DIM, search_products, transition_matrices};

/// Work cap (multiply-adds of the linear programs) of the invariant polytope attempts.
const POLYTOPE_WORK: f64 = 2.5e8;
/// Part of that work the first, exact (`δ = 0`) attempt may use.
const POLYTOPE_EXACT_WORK: f64 = 8.0e7;
/// Relative slacks `δ` of the successive invariant polytope attempts (`JSR ≤ ρ*(1 + δ)`).
const POLYTOPE_SLACKS: [f64; 5] = [0.0, 5e-2, 1e-2, 1e-3, 1e-4];
/// Longest iterated mask `c^{[L]}` (in coefficients) used for the k-step norm bound.
const ITERATED_MASK_CAP: usize = 1 << 18;
/// Relative outward rounding applied to the JSR bounds so that exact cases stay bracketed.
pub(super) const ROUNDING: f64 = 1e-10;

/// Bounds on a joint spectral radius.
pub(super) struct JsrBounds {
    /// `max ρ(Π)^{1/L}` over the products examined (and at least 1).
    pub(super) lower: f64,
    /// The best upper bound found (k-step norms, invariant polytope).
    pub(super) upper: f64,
    /// Whether `upper = lower` was certified (k-step norms or invariant polytope).
    pub(super) exact: bool,
}

/// `min_L ‖S_c^L‖_∞^{1/L}` for `L = 1..=max_levels`, from the iterated masks
/// `c^{[L+1]}(z) = c^{[L]}(z) c(z^{b^L})`; `‖S^L‖_∞ = max_α Σ_i |c^{[L]}_{α + b^L i}|`.
pub(super) fn iterated_norm_bound(
    c: &[f64],
    b: usize,
    max_levels: u32,
    deadline: Instant,
) -> (f64, bool) {
    let mut v = c.to_vec();
    let mut log_scale = 0.0_f64;
    let mut best = f64::INFINITY;
    let mut stride = b; // b^L for the current level L
    let mut level = 1_u32;
    loop {
        // Residue-class sums of |c^{[L]}|.
        let mut buckets = vec![0.0_f64; stride.min(v.len())];
        for (j, x) in v.iter().enumerate() {
            buckets[j % stride] += x.abs();
        }
        let norm = buckets.iter().fold(0.0_f64, |m, &x| m.max(x));
        if norm == 0.0 || !norm.is_finite() {
            return (if norm == 0.0 { 0.0 } else { best }, false);
        }
        log_scale += norm.ln();
        best = best.min((log_scale / f64::from(level)).exp());
        v.iter_mut().for_each(|x| *x /= norm);
        if level >= max_levels {
            return (best, false);
        }
        if Instant::now() > deadline {
            return (best, true);
        }
        let new_len = (v.len() - 1) + (c.len() - 1) * stride + 1;
        if new_len > ITERATED_MASK_CAP {
            return (best, false);
        }
        let mut w = vec![0.0; new_len];
        for (i, &ci) in c.iter().enumerate() {
            if ci != 0.0 {
                let off = i * stride;
                for (wj, &vj) in w[off..off + v.len()].iter_mut().zip(&v) {
                    *wj += ci * vj;
                }
            }
        }
        v = w;
        let Some(next) = stride.checked_mul(b) else {
            return (best, false);
        };
        stride = next;
        level += 1;
    }
}

/// JSR bracket of the transition matrices of `c` (see [`transition_matrices`]).
pub(super) fn jsr_bracket(
    c: &[f64],
    b: usize,
    options: &AnalysisOptions,
    deadline: Instant,
) -> (JsrBounds, usize, bool) {
    let dim = 1 + c.len().saturating_sub(1).div_ceil(b - 1);
    let mats = if dim <= MAX_MATRIX_DIM {
        transition_matrices(c, b)
    } else {
        Vec::new()
    };
    let search = search_products(&mats, options.max_product_length, deadline);
    let (norm_bound, norm_out) = iterated_norm_bound(c, b, options.limit_levels.max(1), deadline);
    // The JSR of a scheme with a(1) = b is at least 1 (‖S^k δ‖_1 = b^k on b^k-ish entries).
    let lower = search.lower.max(1.0);
    let mut upper = norm_bound;
    let mut exact = false;
    let mut exhausted = search.exhausted || norm_out;
    if upper > lower * (1.0 + 1e-9) {
        // First try to certify ρ* itself; failing that, settle for ρ*(1 + δ) with coarse to fine
        // slacks, each success tightening the bound.
        let mut budget = Budget {
            work: 0.0,
            deadline,
            out_of_time: false,
        };
        for (attempt, slack) in POLYTOPE_SLACKS.iter().enumerate() {
            let remaining = POLYTOPE_WORK - budget.work;
            if search.lower * (1.0 + slack) * (1.0 + 1e-9) >= upper || remaining <= 0.0 {
                continue;
            }
            let share = match attempt {
                0 => POLYTOPE_EXACT_WORK.min(remaining),
                a if a + 1 == POLYTOPE_SLACKS.len() => remaining,
                _ => remaining / 2.0,
            };
            let result = polytope_bound(
                &mats,
                search.lower,
                *slack,
                &search.candidates,
                share,
                &mut budget,
            );
            if budget.out_of_time {
                exhausted = true;
                break;
            }
            if let Some((bound, closed)) = result
                && bound < upper
            {
                upper = bound;
                exact = closed && *slack == 0.0;
            }
            if exact {
                break;
            }
        }
    } else {
        exact = true;
    }
    let lower = lower * (1.0 - ROUNDING);
    let upper = (upper * (1.0 + ROUNDING)).max(lower);
    (
        JsrBounds {
            lower,
            upper,
            exact,
        },
        search.length,
        exhausted,
    )
}
