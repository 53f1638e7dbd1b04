//! Analysis of a univariate b-ary subdivision scheme from its mask.
//!
//! The scheme refines `f^{k+1}_n = Σ_i a_{n - b i} f^k_i` and has the symbol (a Laurent
//! polynomial) `a(z) = Σ_j a_j z^j`. Write `σ_b(z) = 1 + z + … + z^{b-1}`, so that
//! `1 - z^b = (1 - z) σ_b(z)`.
//!
//! * **Sum rules / generation.** `s` is the largest integer with `σ_b(z)^s | a(z)`, i.e. `a`
//!   vanishes to order `s` at every non-trivial b-th root of unity. The scheme then generates
//!   `Π_{s-1}` (the polynomials of degree `< s`). Equivalently the rules `a_{α+bi}` (one per
//!   `α`) have the same moments `Σ_i a_{α+bi} (α+bi-τ)^r` for every `r < s`, which is what is
//!   checked: in exact arithmetic for an [`ExactMask`] ([`analyze_exact`]), and for a
//!   floating-point mask in units of the mask's half length, each moment against the size of
//!   its terms, with an undecided band between [`ZERO_MOMENT`] and [`NONZERO_MOMENT`] where
//!   [`Analysis::warnings`] says that the count is a lower bound (`moments.rs`).
//! * **Reproduction** (Conti & Hormann, *Polynomial reproduction for univariate subdivision
//!   schemes of any arity*, J. Approx. Theory 163 (2011)). With `τ = a'(1)/b` and the
//!   parametrisation `t^k_n = (n + p)/b^k`, `p = τ/(b-1)`, the scheme reproduces `Π_d` iff it
//!   generates `Π_d` and `D^r a(1) = b τ (τ-1) ⋯ (τ-r+1)` for `r = 0..=d`. Together these are
//!   equivalent to the per-rule moment conditions `Σ_i a_{α+bi} (α + b i - τ)^r = δ_{r0}` for
//!   every rule `α` and `r = 0..=d` (generation makes the moments of the rules equal, the
//!   derivative conditions make the moments of the whole mask those of `b δ_τ`), which is what
//!   is checked (and decided as the sum rules are). It is the step-wise statement
//!   `f^k_n = π(t^k_n) ⇒ f^{k+1}_n = π(t^{k+1}_n)`,
//!   derived here directly from the refinement rule, so `p` is the shift for this crate's
//!   indexing `f^{k+1}_n = Σ_i a_{n-bi} f^k_i` (Chaikin `(1,3,3,1)/4` from `a_{-2}`: `p = -1/2`,
//!   new points at `1/4` and `3/4`).
//! * **Hölder regularity.** For `1 ≤ m ≤ s` let `a(z) = σ_b(z)^m q_m(z)`. The scaled
//!   differences `g^k = b^{mk} Δ^m f^k` are refined by the scheme with symbol
//!   `c_m(z) = b^m q_m(z)` (because `(1-z)^m a(z) = b^m q_m(z) · ((1-z^b)/b)^m`). Let `ρ_m` be
//!   the joint spectral radius (JSR) of its `b` transition matrices, which equals the growth
//!   rate `lim_k ‖S_{c_m}^k‖_∞^{1/k}`. Then `‖Δ^m f^k‖_∞ ≲ (ρ_m / b^m)^k`, so the limit functions
//!   are Hölder continuous of every order `< m - log_b ρ_m`; in particular `C^j` for every
//!   integer `j < m - log_b ρ_m`. The transition matrices of `c_m` for `m < s` are block
//!   triangular with the constant vector invariant, which gives
//!   `ρ_m = max(1, ρ_{m+1}/b)`: the exponent `s - log_b ρ_s` is the critical one, and it is the
//!   Hölder exponent of the basic limit function when its integer shifts are stable (the usual
//!   non-degenerate case; for the B-spline of order `n`, `c_s = b` and the exponent is `n - 1`).
//!   Every order `m` above the exponent gives it as `m - log_b ρ_m`, and the lowest one is the
//!   best conditioned (`c_m` grows quickly with `m` for wide masks, and the spectral radii of
//!   its products lose their digits): the critical order `m*` is the lowest `m ≤ s` at which a
//!   single transition matrix of `c_m` has a spectral radius above 1 (so `ρ_m > 1`), or `s`.
//!   The bracket reported is `[max_m (m - log_b ρ̄_m), m* - log_b ρ̲_{m*}]`, the maximum over
//!   `m ≤ min(s, m* + 2)`, where `ρ̄` / `ρ̲` are upper / lower JSR bounds, and `C^k` is claimed
//!   for the largest `k` below the lower end (an exponent of exactly 3, as for the cubic
//!   B-spline, gives `C^2`).
//! * **JSR bounds.** Lower: `max ρ(Π)^{1/L}` over all `b^L` products up to the length that fits
//!   a fixed work budget (one word per rotation class), then a beam search extending the best
//!   words to [`AnalysisOptions::max_product_length`]; since `c_m(1) = b`, `ρ_m ≥ 1` as well.
//!   Upper: the k-step norms `‖S_{c_m}^L‖_∞^{1/L}` from the iterated masks, and
//!   Guglielmi & Protasov's invariant polytope algorithm seeded with the best products: a
//!   polytope `P` with `T_ε P ⊂ ρ* P` for all `ε` proves `JSR = ρ*` (`jsr_exact`), and with
//!   `ρ*(1 + δ)`, `δ ∈ {5e-2, …, 1e-4}`, it gives `JSR ≤ ρ*(1 + δ)` when no exact polytope is
//!   found. This is floating-point certification (linear programs with a `1e-9` margin), not
//!   interval arithmetic; the bounds are widened by a relative `1e-10` so exact cases (B-splines)
//!   stay inside the bracket.
//! * **Support.** The basic limit function is supported in `[start/(b-1), end/(b-1)]`, in the
//!   level-0 parameter `t = lim n/b^k`; in that parameter the node `i` of level 0 sits at
//!   `t = i + p` (`p` the parameter shift).

use std::time::{Duration, Instant};

use serde::Serialize;

use crate::mask::{ExactMask, Mask};

mod jsr;
mod limit_function;
mod moments;
mod non_stationary;
mod polytope;
mod products;
mod symbol;
#[cfg(test)]
mod tests;

use jsr::{ROUNDING, iterated_norm_bound, jsr_bracket};
pub use limit_function::basic_limit_function;
use moments::{Degrees, exact_degrees, float_degrees};
pub use moments::{MAX_EXACT_WORK, NONZERO_MOMENT, ZERO_MOMENT};
pub use non_stationary::{NonStationaryReport, level_distances};
pub use products::transition_matrices;
use symbol::{sigma_quotients, snap, symbol_string};

/// Relative tolerance of the check `Σ_j a_j = b`.
const TOL: f64 = 1e-9;
/// Coefficients below this times the largest one are trimmed from the ends of the mask.
const TRIM_TOL: f64 = 1e-14;
/// Largest arity accepted (the analysis allocates `b` matrices).
pub const MAX_ARITY: usize = 1024;
/// Largest number of mask coefficients accepted.
pub const MAX_MASK_LEN: usize = 4096;
/// Largest `|start|` accepted (keeps all index arithmetic far from overflow).
pub const MAX_START: i64 = 1 << 40;
/// Largest number of samples [`basic_limit_function`] returns.
pub const MAX_SAMPLES: usize = 1 << 22;

/// Limits on the work done by [`analyze`].
///
/// The work is capped deterministically (by product length, by a fixed multiply-add budget and
/// by `limit_levels`); `time_budget` is only a safety net, by default 10 s, far above the
/// capped work (at most about 0.2 s for the schemes the options make on a 2-core machine), so
/// that a loaded machine gets the same bounds. When it cuts the computation short,
/// [`Analysis::budget_exhausted`] is set and the bounds are still valid, only looser.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AnalysisOptions {
    /// Longest product of transition matrices whose spectral radius is computed (lower JSR
    /// bound). All `b^L` products are enumerated up to the length that fits a fixed work
    /// budget; longer ones, up to this length, by a beam search from the best ones.
    pub max_product_length: usize,
    /// Wall-clock safety limit for the whole analysis.
    pub time_budget: Duration,
    /// Most subdivision levels `L` of the iterated difference masks `c^{[L]}` whose norms give
    /// the upper JSR bound `‖S^L‖_∞^{1/L}` (also capped by the length of `c^{[L]}`).
    pub limit_levels: u32,
}

impl Default for AnalysisOptions {
    fn default() -> Self {
        AnalysisOptions {
            max_product_length: 40,
            time_budget: Duration::from_secs(10),
            limit_levels: 24,
        }
    }
}

/// The result of [`analyze`].
#[derive(Clone, Debug, Serialize)]
pub struct Analysis {
    /// The arity `b`.
    pub arity: usize,
    /// The analysed coefficients `a_j` (the input with negligible end coefficients trimmed; an
    /// exact mask keeps every coefficient that is not zero, rounded to `f64`).
    pub mask: Vec<f64>,
    /// The index `j` of `mask[0]`.
    pub mask_start: i64,
    /// The symbol `a(z) = Σ_j a_j z^j`, with a common denominator when one is found.
    pub symbol: String,
    /// `s`, the number of factors `σ_b(z) = 1 + z + … + z^{b-1}` dividing `a(z)`.
    pub sum_rules: usize,
    /// Polynomials of degree up to `s - 1` are generated; `None` if `s = 0`.
    pub generation_degree: Option<usize>,
    /// Largest `d` such that `Π_d` is reproduced in the parametrisation
    /// `t^k_n = (n + parameter_shift)/b^k` (Conti & Hormann 2011); `None` if constants are not
    /// reproduced.
    pub reproduction_degree: Option<usize>,
    /// The shift `p = τ/(b-1)` of the parametrisation `t^k_n = (n + p)/b^k`, where
    /// `τ = a'(1)/b = Σ_j j a_j / b` is Conti and Hormann's `τ`. It is 0 for primal symmetric
    /// masks centred at 0 and `-1/2` for Chaikin's `(1,3,3,1)/4` with start `-2`.
    pub parameter_shift: f64,
    /// `C^k` for the largest integer `k < holder[0]`; `None` if convergence is not proven
    /// (`holder[0] ≤ 0`).
    pub continuity: Option<u32>,
    /// `[lower, upper]` bracket of the Hölder exponent of the limit functions (see the module
    /// documentation; the upper end assumes stable shifts of the basic limit function). When
    /// `s = 0` the scheme does not converge and this is `-log_b` of the JSR bracket of the scheme
    /// itself, which is non-positive.
    pub holder: [f64; 2],
    /// Support `[start/(b-1), end/(b-1)]` of the basic limit function, level-0 parameter units.
    pub support: [f64; 2],
    /// `Σ_i a_{α+bi}^2` for each rule `α = 0..b-1`: the factor by which the rule scales the
    /// variance of independent, identically distributed noise on the coarse values.
    pub variance_factors: Vec<f64>,
    /// The order `m*` of the difference scheme `c_m = b^m a/σ_b^m` whose JSR is `jsr`: the lowest
    /// order `≤ s` above the Hölder exponent that a single transition matrix shows (see the
    /// module documentation), or `s`.
    pub difference_order: usize,
    /// `[lower, upper]` bounds of the JSR `ρ_{m*}` of the transition matrices of `c_{m*}`
    /// (`m*` = [`Analysis::difference_order`]).
    pub jsr: [f64; 2],
    /// Whether `jsr[1]` was certified equal to `jsr[0]` (up to the relative outward rounding
    /// of `1e-9`), by the k-step norms or by an invariant polytope.
    pub jsr_exact: bool,
    /// Longest product length whose spectral radii were all computed (the beam search may
    /// have examined some longer products).
    pub product_length: usize,
    /// Whether the time budget cut the computation short.
    pub budget_exhausted: bool,
    /// Whether the sum rules and the reproduction degree were decided in exact arithmetic
    /// (from an [`ExactMask`]); otherwise from the floating-point moments.
    pub exact_degrees: bool,
    /// What floating point could not decide: a sum rule or a reproduced degree whose moment
    /// condition fails by less than [`NONZERO_MOMENT`] and more than [`ZERO_MOMENT`] of the size
    /// of its terms, so that the counts given are lower bounds. Empty when every figure is
    /// decided.
    pub warnings: Vec<String>,
}

/// Why a mask cannot be analysed.
#[derive(Debug, thiserror::Error)]
pub enum AnalysisError {
    /// The mask has no non-zero coefficient.
    #[error("the mask has no non-zero coefficient")]
    EmptyMask,
    /// The arity is below 2.
    #[error("arity {arity} is below 2")]
    ArityTooSmall {
        /// The offending arity.
        arity: usize,
    },
    /// The arity exceeds [`MAX_ARITY`].
    #[error("arity {arity} exceeds the supported maximum {MAX_ARITY}")]
    ArityTooLarge {
        /// The offending arity.
        arity: usize,
    },
    /// The mask has more than [`MAX_MASK_LEN`] coefficients.
    #[error("the mask has {len} coefficients, more than the supported {MAX_MASK_LEN}")]
    MaskTooLong {
        /// The number of coefficients.
        len: usize,
    },
    /// The index of the first coefficient exceeds [`MAX_START`] in magnitude.
    #[error("mask start {start} is out of the supported range ±{MAX_START}")]
    StartOutOfRange {
        /// The offending start index.
        start: i64,
    },
    /// A coefficient is NaN or infinite.
    #[error("coefficient a_{index} is not finite")]
    NonFiniteCoefficient {
        /// The index `j` of the coefficient `a_j`.
        index: i64,
    },
    /// The coefficients do not sum to the arity (`a(1) = b` is required).
    #[error("the coefficients sum to {sum}, not to the arity {arity}")]
    WrongSum {
        /// `Σ_j a_j`.
        sum: f64,
        /// The arity `b`.
        arity: usize,
    },
    /// Refining that many levels would produce more than [`MAX_SAMPLES`] samples.
    #[error("{levels} levels would produce more than {MAX_SAMPLES} samples")]
    TooManyLevels {
        /// The requested number of levels.
        levels: u32,
    },
}

/// Checks the mask and trims end coefficients at most `trim` times the largest.
fn validate(mask: &Mask, trim: f64) -> Result<Mask, AnalysisError> {
    let b = mask.arity;
    if b < 2 {
        return Err(AnalysisError::ArityTooSmall { arity: b });
    }
    if b > MAX_ARITY {
        return Err(AnalysisError::ArityTooLarge { arity: b });
    }
    if mask.coeffs.len() > MAX_MASK_LEN {
        return Err(AnalysisError::MaskTooLong {
            len: mask.coeffs.len(),
        });
    }
    if mask.start.unsigned_abs() > MAX_START as u64 {
        return Err(AnalysisError::StartOutOfRange { start: mask.start });
    }
    if let Some(i) = mask.coeffs.iter().position(|c| !c.is_finite()) {
        return Err(AnalysisError::NonFiniteCoefficient {
            index: mask.start + i as i64,
        });
    }
    let scale = mask.coeffs.iter().fold(0.0_f64, |m, c| m.max(c.abs()));
    if scale == 0.0 {
        return Err(AnalysisError::EmptyMask);
    }
    let trimmed = mask.trimmed(trim * scale);
    let sum: f64 = trimmed.coeffs.iter().sum();
    let abs_sum: f64 = trimmed.coeffs.iter().map(|c| c.abs()).sum();
    if (sum - b as f64).abs() > TOL * abs_sum.max(b as f64) {
        return Err(AnalysisError::WrongSum { sum, arity: b });
    }
    Ok(trimmed)
}

/// Analyses the scheme with the given mask (see the module documentation for the maths).
///
/// The mask must have arity `b ≥ 2`, finite coefficients, and `Σ_j a_j = b`; coefficients
/// below `1e-14` times the largest are trimmed from its ends for the smoothness and the support.
/// A scheme that does not converge is not an error: it has `continuity = None`. The sum rules
/// and the reproduction degree are decided from the floating-point moments of all the
/// coefficients; where they cannot decide, [`Analysis::warnings`] says so. [`analyze_exact`]
/// decides them exactly.
pub fn analyze(mask: &Mask, options: &AnalysisOptions) -> Result<Analysis, AnalysisError> {
    let t0 = Instant::now();
    // The moments need every coefficient: at high orders the small end ones weigh most.
    let degrees = float_degrees(&validate(mask, 0.0)?);
    let mask = validate(mask, TRIM_TOL)?;
    let quotients = sigma_quotients(&mask.coeffs, mask.arity, degrees.sum_rules);
    Ok(finish(mask, degrees, quotients, false, options, t0))
}

/// [`analyze`] of a mask in exact fractions: the sum rules and the reproduction degree are
/// decided in exact arithmetic and the difference schemes `a/σ_b^m` divided exactly, then
/// rounded; the smoothness is computed from them in floating point as by [`analyze`]. Only
/// zero coefficients are trimmed from the ends. A mask whose exact moments would take more than
/// [`MAX_EXACT_WORK`] (thousands of sum rules) is analysed as its rounded coefficients.
pub fn analyze_exact(
    mask: &ExactMask,
    options: &AnalysisOptions,
) -> Result<Analysis, AnalysisError> {
    let t0 = Instant::now();
    let exact = mask.trimmed();
    let rounded = exact.to_mask();
    let checked = validate(&rounded, 0.0)?;
    if checked.start != exact.start || checked.coeffs.len() != exact.coeffs.len() {
        // An end coefficient rounds to zero (below the range of f64): analyse the rounded mask.
        return analyze(&rounded, options);
    }
    match exact_degrees(&exact) {
        Some((degrees, quotients)) => Ok(finish(checked, degrees, quotients, true, options, t0)),
        // Too many sum rules to decide exactly in reasonable time.
        None => analyze(&rounded, options),
    }
}

/// Below this above 1, the spectral radius of a transition matrix counts as 1 (rounding).
const RADIUS_MARGIN: f64 = 1e-6;

/// The order `m ≤ s` of the difference scheme whose JSR gives the Hölder bracket: the lowest
/// one at which a single transition matrix of `c_m` has a spectral radius above 1, or `s`.
///
/// Since `ρ_m = max(1, ρ_{m+1}/b)`, every order `m` above the Hölder exponent `h` has
/// `m - log_b ρ_m = h`, and a radius above 1 at order `m` shows `ρ_m > 1`, i.e. `m > h`. The
/// lowest such order is the best conditioned: the difference masks `c_m` grow quickly with `m`
/// for wide masks (`max |c_m|` about `10^9` at `m = 15` for the least squares scheme of `ν = 16`,
/// degree 14, against `ρ_15 ≈ 2500`), and the spectral radii of their products lose all their
/// digits there.
fn critical_order(scaled_quotient: &dyn Fn(usize) -> Vec<f64>, b: usize, s: usize) -> usize {
    (1..s)
        .find(|&m| {
            products::largest_single_radius(&scaled_quotient(m), b)
                .is_some_and(|r| r > 1.0 + RADIUS_MARGIN)
        })
        .unwrap_or(s)
}

/// The smoothness, support and variance of a checked mask whose sum rules and reproduction
/// are known, with `quotients[m] = a/σ_b^m` for `m = 0..=s`.
fn finish(
    mask: Mask,
    degrees: Degrees,
    quotients: Vec<Vec<f64>>,
    exact_degrees: bool,
    options: &AnalysisOptions,
    t0: Instant,
) -> Analysis {
    let deadline = t0
        .checked_add(options.time_budget)
        .or_else(|| t0.checked_add(Duration::from_secs(3600)))
        .unwrap_or(t0);
    let b = mask.arity;
    let bf = b as f64;
    let Degrees {
        sum_rules,
        reproduction,
        tau,
        warnings,
    } = degrees;
    // The difference schemes there are (all of them, unless trimming the ends of a float mask
    // left it too short for the last).
    let s = quotients.len() - 1;
    let scaled_quotient = |m: usize| -> Vec<f64> {
        let f = bf.powi(m as i32);
        quotients[m].iter().map(|x| x * f).collect()
    };
    let order = critical_order(&scaled_quotient, b, s);
    // JSR bracket at the critical order (all of it is needed there).
    let (jsr, product_length, mut exhausted) =
        jsr_bracket(&scaled_quotient(order), b, options, deadline);
    let log_b = |x: f64| x.ln() / bf.ln();
    let mut lower = order as f64 - log_b(jsr.upper);
    let upper = order as f64 - log_b(jsr.lower);
    // Other orders can only help the k-step norm bound (ρ_m = max(1, ρ_{m+1}/b) but the norms
    // differ): the lower ones, and the two above, past which the norms of the growing
    // difference masks only loosen. Order m never gives more than m.
    if !jsr.exact {
        let top = s.min(order + 2);
        let others = (order + 1..=top).chain((1..order).rev());
        for m in others {
            if m as f64 <= lower {
                continue;
            }
            let (bound, out) = iterated_norm_bound(
                &scaled_quotient(m),
                b,
                options.limit_levels.max(1),
                deadline,
            );
            exhausted |= out;
            lower = lower.max(m as f64 - log_b(bound * (1.0 + ROUNDING)));
        }
    }
    // `+ 0.0` turns a -0.0 into 0.0.
    let lower = lower.min(upper) + 0.0;
    let upper = upper + 0.0;
    let continuity = (s > 0 && lower > 0.0).then(|| (lower.ceil() - 1.0).max(0.0) as u32);
    let denominator = (b - 1) as f64;
    let variance_factors = (0..b as i64)
        .map(|alpha| {
            mask.coeffs
                .iter()
                .enumerate()
                .filter(|(i, _)| (mask.start + *i as i64).rem_euclid(b as i64) == alpha)
                .map(|(_, a)| a * a)
                .sum()
        })
        .collect();
    Analysis {
        arity: b,
        symbol: symbol_string(mask.start, &mask.coeffs),
        sum_rules,
        generation_degree: sum_rules.checked_sub(1),
        reproduction_degree: reproduction,
        parameter_shift: snap(tau / denominator),
        continuity,
        holder: [lower, upper],
        support: [
            mask.start as f64 / denominator,
            mask.end() as f64 / denominator,
        ],
        variance_factors,
        difference_order: order,
        jsr: [jsr.lower, jsr.upper],
        jsr_exact: jsr.exact,
        product_length,
        budget_exhausted: exhausted,
        exact_degrees,
        warnings,
        mask_start: mask.start,
        mask: mask.coeffs,
    }
}
