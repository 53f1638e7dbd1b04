//! Analysis of a univariate b-ary subdivision scheme from its mask.
//!
//! The scheme refines `f^{k+1}_n = Σ_i a_{n - b i} f^k_i` and has the symbol (a Laurent
//! polynomial) `a(z) = Σ_j a_j z^j`. Write `σ_b(z) = 1 + z + … + z^{b-1}`, so that
//! `1 - z^b = (1 - z) σ_b(z)`.
//!
//! * **Sum rules / generation.** `s` is the largest integer with `σ_b(z)^s | a(z)`, i.e. `a`
//!   vanishes to order `s` at every non-trivial b-th root of unity. The scheme then generates
//!   `Π_{s-1}` (the polynomials of degree `< s`).
//! * **Reproduction** (Conti & Hormann, *Polynomial reproduction for univariate subdivision
//!   schemes of any arity*, J. Approx. Theory 163 (2011)). With `τ = a'(1)/b` and the
//!   parametrisation `t^k_n = (n + p)/b^k`, `p = τ/(b-1)`, the scheme reproduces `Π_d` iff it
//!   generates `Π_d` and `D^r a(1) = b τ (τ-1) ⋯ (τ-r+1)` for `r = 0..=d`. Together these are
//!   equivalent to the per-rule moment conditions `Σ_i a_{α+bi} (α + b i - τ)^r = δ_{r0}` for
//!   every rule `α` and `r = 0..=d` (generation makes the moments of the rules equal, the
//!   derivative conditions make the moments of the whole mask those of `b δ_τ`), which is what
//!   is checked. It is the step-wise statement `f^k_n = π(t^k_n) ⇒ f^{k+1}_n = π(t^{k+1}_n)`,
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
//!   The bracket reported is `[max_m (m - log_b ρ̄_m), s - log_b ρ̲_s]` where `ρ̄` / `ρ̲` are
//!   upper / lower JSR bounds, and `C^k` is claimed for the largest `k < max_m (m - log_b ρ̄_m)`
//!   (an exponent of exactly 3, as for the cubic B-spline, gives `C^2`).
//! * **JSR bounds.** Lower: `max ρ(Π)^{1/L}` over all `b^L` products up to the length that fits
//!   a fixed work budget (one word per rotation class), then a beam search extending the best
//!   words to [`AnalysisOptions::max_product_length`]; since `c_m(1) = b`, `ρ_m ≥ 1` as well.
//!   Upper: the k-step norms `‖S_{c_m}^L‖_∞^{1/L}` from the iterated masks (every `m ≤ s`), and
//!   Guglielmi & Protasov's invariant polytope algorithm seeded with the best products: a
//!   polytope `P` with `T_ε P ⊂ ρ* P` for all `ε` proves `JSR = ρ*` (`jsr_exact`), and with
//!   `ρ*(1 + δ)`, `δ ∈ {5e-2, …, 1e-4}`, it gives `JSR ≤ ρ*(1 + δ)` when no exact polytope is
//!   found. This is floating-point certification (linear programs with a `1e-9` margin), not
//!   interval arithmetic; the bounds are widened by a relative `1e-10` so exact cases (B-splines)
//!   stay inside the bracket.
//! * **Support.** The basic limit function is supported in `[start/(b-1), end/(b-1)]`, in the
//!   level-0 parameter `t = lim n/b^k`; in that parameter the node `i` of level 0 sits at
//!   `t = i + p` (`p` the parameter shift).

use std::collections::VecDeque;
use std::fmt::Write as _;
use std::time::{Duration, Instant};

use nalgebra::{DMatrix, DVector};
use serde::Serialize;

use crate::mask::Mask;

/// Relative tolerance for "is zero" decisions on the mask (sum, sum rules, moments).
const TOL: f64 = 1e-9;
/// Coefficients below this times the largest one are trimmed from the ends of the mask.
const TRIM_TOL: f64 = 1e-14;
/// Largest arity accepted (the analysis allocates `b` matrices).
pub const MAX_ARITY: usize = 1024;
/// Largest number of mask coefficients accepted.
pub const MAX_MASK_LEN: usize = 4096;
/// Transition matrices larger than this are not multiplied out (only the k-step norms are used).
const MAX_MATRIX_DIM: usize = 64;
/// The invariant-polytope refinement is only tried up to this matrix size.
const MAX_POLYTOPE_DIM: usize = 32;
/// Work cap (multiply-adds of the linear programs) of the invariant polytope attempts.
const POLYTOPE_WORK: f64 = 2.5e8;
/// Part of that work the first, exact (`δ = 0`) attempt may use.
const POLYTOPE_EXACT_WORK: f64 = 8.0e7;
/// Relative slacks `δ` of the successive invariant polytope attempts (`JSR ≤ ρ*(1 + δ)`).
const POLYTOPE_SLACKS: [f64; 5] = [0.0, 5e-2, 1e-2, 1e-3, 1e-4];
/// Work cap (in multiply-adds) of the enumeration of products for the lower JSR bound.
const PRODUCT_WORK: f64 = 4.0e7;
/// Work cap of the beam search that extends the best products beyond the exhaustive length.
const BEAM_WORK: f64 = 5.0e7;
/// Number of words the beam search keeps.
const BEAM_WIDTH: usize = 32;
/// Bookkeeping cost of one product in that enumeration, in the same units.
const PRODUCT_OVERHEAD: f64 = 400.0;
/// Longest iterated mask `c^{[L]}` (in coefficients) used for the k-step norm bound.
const ITERATED_MASK_CAP: usize = 1 << 18;
/// Largest `|start|` accepted (keeps all index arithmetic far from overflow).
pub const MAX_START: i64 = 1 << 40;
/// Largest number of samples [`basic_limit_function`] returns.
pub const MAX_SAMPLES: usize = 1 << 22;
/// Relative outward rounding applied to the JSR bounds so that exact cases stay bracketed.
const ROUNDING: f64 = 1e-10;

/// Limits on the work done by [`analyze`].
///
/// The work is capped deterministically (by product length, by a fixed multiply-add budget and
/// by `limit_levels`); `time_budget` is only a safety net. When it cuts the computation short,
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
            time_budget: Duration::from_millis(600),
            limit_levels: 24,
        }
    }
}

/// The result of [`analyze`].
#[derive(Clone, Debug, Serialize)]
pub struct Analysis {
    /// The arity `b`.
    pub arity: usize,
    /// The analysed coefficients `a_j` (the input with negligible end coefficients trimmed).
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
    /// The order `m` of the difference scheme `c_m = b^m a/σ_b^m` whose JSR is `jsr` (`= s`).
    pub difference_order: usize,
    /// `[lower, upper]` bounds of the JSR `ρ_s` of the transition matrices of `c_s`.
    pub jsr: [f64; 2],
    /// Whether `jsr[1]` was certified equal to `jsr[0]` (up to the relative outward rounding
    /// of `1e-9`), by the k-step norms or by an invariant polytope.
    pub jsr_exact: bool,
    /// Longest product length whose spectral radii were all computed (the beam search may
    /// have examined some longer products).
    pub product_length: usize,
    /// Whether the time budget cut the computation short.
    pub budget_exhausted: bool,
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

/// Checks the mask and trims negligible end coefficients.
fn validate(mask: &Mask) -> Result<Mask, AnalysisError> {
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
    let trimmed = mask.trimmed(TRIM_TOL * scale);
    let sum: f64 = trimmed.coeffs.iter().sum();
    let abs_sum: f64 = trimmed.coeffs.iter().map(|c| c.abs()).sum();
    if (sum - b as f64).abs() > TOL * abs_sum.max(b as f64) {
        return Err(AnalysisError::WrongSum { sum, arity: b });
    }
    Ok(trimmed)
}

/// `x` rounded to a fraction `n/d`, `d ≤ 1024`, if one is within rounding error of it.
fn snap(x: f64) -> f64 {
    (1..=1024_u32)
        .map(f64::from)
        .map(|d| (x * d).round() / d)
        .find(|&r| (x - r).abs() <= 1e-12 * x.abs().max(1.0))
        .unwrap_or(x)
        + 0.0
}

/// `|p(ζ)|` maximised over the non-trivial b-th roots of unity `ζ`.
fn max_at_roots_of_unity(p: &[f64], b: usize) -> f64 {
    (1..b)
        .map(|k| {
            let theta = std::f64::consts::TAU * k as f64 / b as f64;
            // Horner in complex arithmetic, from the top coefficient.
            let (c, s) = (theta.cos(), theta.sin());
            let (mut re, mut im) = (0.0_f64, 0.0_f64);
            for &x in p.iter().rev() {
                let (r2, i2) = (re * c - im * s, re * s + im * c);
                re = r2 + x;
                im = i2;
            }
            re.hypot(im)
        })
        .fold(0.0, f64::max)
}

/// `p/σ_b` if `σ_b` divides `p` up to the relative tolerance, by long division from the top.
fn divide_by_sigma(p: &[f64], b: usize) -> Option<Vec<f64>> {
    if p.len() < b {
        return None;
    }
    let scale: f64 = p.iter().map(|x| x.abs()).sum();
    // The root test is well conditioned (|p(ζ)| ≤ Σ|p_j|), unlike the size of a remainder.
    if max_at_roots_of_unity(p, b) > TOL * scale {
        return None;
    }
    let mut r = p.to_vec();
    let top = p.len() - 1;
    let mut q = vec![0.0; top + 2 - b];
    for i in (b - 1..=top).rev() {
        let qi = r[i];
        q[i + 1 - b] = qi;
        for rt in &mut r[i + 1 - b..=i] {
            *rt -= qi;
        }
    }
    Some(q)
}

/// The quotients `q_0 = a, q_1 = a/σ_b, …, q_s = a/σ_b^s` (coefficients from the lowest power).
fn sigma_factorization(coeffs: &[f64], b: usize) -> Vec<Vec<f64>> {
    let mut qs = vec![coeffs.to_vec()];
    while let Some(q) = qs.last().and_then(|p| divide_by_sigma(p, b)) {
        qs.push(q);
    }
    qs
}

/// The largest `d ≤ max_degree` with `Σ_i a_{α+bi}(α+bi-τ)^r = δ_{r0}` for all rules and
/// `r ≤ d`, or `None` if already `r = 0` fails.
fn reproduction_degree(mask: &Mask, tau: f64, max_degree: usize) -> Option<usize> {
    let b = mask.arity as i64;
    let mut degree = None;
    for r in 0..=max_degree {
        let ok = (0..b).all(|alpha| {
            let (mut moment, mut scale) = (0.0_f64, 0.0_f64);
            for (i, &a) in mask.coeffs.iter().enumerate() {
                let j = mask.start + i as i64;
                if j.rem_euclid(b) == alpha {
                    let x = (j as f64 - tau).powi(r as i32);
                    moment += a * x;
                    // Rounding in j - τ is relative to |j| + |τ|, not to |j - τ|.
                    scale += (a * (j.unsigned_abs() as f64 + tau.abs()).powi(r as i32)).abs();
                }
            }
            let target = if r == 0 { 1.0 } else { 0.0 };
            (moment - target).abs() <= TOL * scale.max(f64::MIN_POSITIVE)
        });
        if !ok {
            break;
        }
        degree = Some(r);
    }
    degree
}

/// A human-readable symbol, e.g. `(-z^-3 + 9 z^-1 + 16 + 9 z - z^3)/16`.
fn symbol_string(start: i64, coeffs: &[f64]) -> String {
    let max = coeffs.iter().fold(0.0_f64, |m, c| m.max(c.abs()));
    // The smallest common denominator reproducing every coefficient to ~12 digits.
    let denominator = (1..=65536_u32).find(|&d| {
        let d = f64::from(d);
        max * d < 2f64.powi(52)
            && coeffs
                .iter()
                .all(|&c| (c - (c * d).round() / d).abs() <= 1e-12 * c.abs().max(1.0))
    });
    let mut out = String::new();
    let mut first = true;
    for (i, &c) in coeffs.iter().enumerate() {
        let (value, is_one) = match denominator {
            Some(d) => {
                let n = (c * f64::from(d)).round();
                (n, n.abs() == 1.0)
            }
            None => (c, false),
        };
        if value == 0.0 {
            continue;
        }
        let power = start + i as i64;
        let sign = if value < 0.0 { "-" } else { "+" };
        if first {
            if value < 0.0 {
                out.push('-');
            }
        } else {
            let _ = write!(out, " {sign} ");
        }
        first = false;
        let magnitude = value.abs();
        let z = match power {
            0 => String::new(),
            1 => "z".to_string(),
            p => format!("z^{p}"),
        };
        if z.is_empty() {
            let _ = write!(out, "{magnitude}");
        } else if is_one {
            out.push_str(&z);
        } else {
            let _ = write!(out, "{magnitude} {z}");
        }
    }
    if first {
        out.push('0');
    }
    match denominator {
        Some(d) if d > 1 => format!("({out})/{d}"),
        _ => out,
    }
}

/// The `b` transition matrices of the scheme with coefficients `c_0, …, c_N` (the index shift is
/// irrelevant): `(T_ε)_{l,l'} = c_{ε - l + b l'}`, `l, l' = 0..K`, `K = 1 + ⌈N/(b-1)⌉`.
///
/// They map the window `(f^k_{i-l'})_{l'}` to the window `(f^{k+1}_{bi+ε-l})_l`, so
/// `max_ε … ‖T_{ε_L}⋯T_{ε_1}‖_∞ = ‖S_c^L‖_∞` and their JSR is the growth rate of `S_c`.
/// Returns an empty list if `arity < 2`.
pub fn transition_matrices(coeffs: &[f64], arity: usize) -> Vec<DMatrix<f64>> {
    if arity < 2 {
        return Vec::new();
    }
    let n = coeffs.len().saturating_sub(1);
    let k = 1 + n.div_ceil(arity - 1);
    (0..arity)
        .map(|e| {
            DMatrix::from_fn(k, k, |l, lp| {
                let idx = e + arity * lp;
                idx.checked_sub(l)
                    .and_then(|i| coeffs.get(i))
                    .copied()
                    .unwrap_or(0.0)
            })
        })
        .collect()
}

/// Spectral radius via the real Schur form, capped by the ∞-norm (which bounds it).
fn spectral_radius(m: &DMatrix<f64>) -> Option<f64> {
    let norm = inf_norm(m);
    if m.nrows() == 1 {
        return Some(m[(0, 0)].abs());
    }
    let schur = nalgebra::linalg::Schur::try_new(m.clone(), f64::EPSILON, 200 * m.nrows())?;
    let rho = schur
        .complex_eigenvalues()
        .iter()
        .map(|z| z.norm())
        .fold(0.0, f64::max);
    rho.is_finite().then_some(rho.min(norm))
}

/// The ∞-norm (largest absolute row sum).
fn inf_norm(m: &DMatrix<f64>) -> f64 {
    m.row_iter()
        .map(|r| r.iter().map(|x| x.abs()).sum::<f64>())
        .fold(0.0, f64::max)
}

/// Whether the word is a Lyndon word (strictly smaller than all its proper rotations), i.e. the
/// canonical representative of a class of products with the same spectral radius.
fn is_lyndon(w: &[usize]) -> bool {
    let n = w.len();
    (1..n).all(|r| {
        for i in 0..n {
            let (x, y) = (w[i], w[(i + r) % n]);
            if x != y {
                return x < y;
            }
        }
        false
    })
}

/// Bounds on a joint spectral radius.
struct JsrBounds {
    /// `max ρ(Π)^{1/L}` over the products examined (and at least 1).
    lower: f64,
    /// The best upper bound found (k-step norms, invariant polytope).
    upper: f64,
    /// Whether `upper = lower` was certified (k-step norms or invariant polytope).
    exact: bool,
}

/// Work accounting shared by the invariant polytope attempts.
struct Budget {
    /// Multiply-adds spent so far.
    work: f64,
    /// Wall-clock safety limit.
    deadline: Instant,
    /// Set when the deadline stopped an attempt.
    out_of_time: bool,
}

/// Outcome of the product enumeration.
struct ProductSearch {
    lower: f64,
    length: usize,
    /// Lyndon words attaining (nearly) the lower bound, shortest first.
    candidates: Vec<Vec<usize>>,
    exhausted: bool,
}

/// Spectral radii of all products of length `≤ L` (one per rotation class), `L` capped by
/// `max_len` and by [`PRODUCT_WORK`].
fn search_products(mats: &[DMatrix<f64>], max_len: usize, deadline: Instant) -> ProductSearch {
    let b = mats.len();
    let k = mats.first().map_or(0, |m| m.nrows());
    let mut out = ProductSearch {
        lower: 0.0,
        length: 0,
        candidates: Vec::new(),
        exhausted: false,
    };
    if b == 0 || k == 0 || k > MAX_MATRIX_DIM {
        return out;
    }
    // Normalise so that long products neither overflow nor underflow early.
    let eta = mats.iter().map(inf_norm).fold(0.0, f64::max);
    if eta == 0.0 {
        return out;
    }
    let scaled: Vec<DMatrix<f64>> = mats.iter().map(|m| m / eta).collect();
    let k3 = (k * k * k) as f64;
    let (mut len, mut work) = (0, 0.0);
    while len < max_len.max(1) {
        let next = len + 1;
        let count = (b as f64).powi(next as i32);
        let cost = count * (2.0 * k3 + 30.0 * k3 / next as f64 + PRODUCT_OVERHEAD);
        if len > 0 && work + cost > PRODUCT_WORK {
            break;
        }
        work += cost;
        len = next;
    }
    let mut best: Vec<(f64, Vec<usize>)> = Vec::new();
    let mut stack: Vec<(DMatrix<f64>, Vec<usize>)> =
        (0..b).rev().map(|e| (scaled[e].clone(), vec![e])).collect();
    let mut visited = 0_usize;
    // Every word shorter than the shortest unvisited one has been examined.
    let mut complete_len = len;
    while let Some((p, w)) = stack.pop() {
        visited += 1;
        if visited.is_multiple_of(64) && Instant::now() > deadline {
            out.exhausted = true;
            let shortest = stack.iter().map(|x| x.1.len()).fold(w.len(), usize::min);
            complete_len = shortest - 1;
            break;
        }
        if is_lyndon(&w)
            && let Some(rho) = spectral_radius(&p)
        {
            let value = eta * rho.powf(1.0 / w.len() as f64);
            best.push((value, w.clone()));
            if best.len() > 64 {
                best.sort_by(|x, y| y.0.total_cmp(&x.0).then(x.1.len().cmp(&y.1.len())));
                best.truncate(16);
            }
        }
        if w.len() < len {
            for e in (0..b).rev() {
                let mut w2 = w.clone();
                w2.push(e);
                stack.push((&scaled[e] * &p, w2));
            }
        }
    }
    best.sort_by(|x, y| y.0.total_cmp(&x.0).then(x.1.len().cmp(&y.1.len())));
    if !out.exhausted && len < max_len {
        out.exhausted = beam_search(&scaled, eta, &mut best, max_len - len, deadline);
        best.sort_by(|x, y| y.0.total_cmp(&x.0).then(x.1.len().cmp(&y.1.len())));
    }
    out.lower = best.first().map_or(0.0, |x| x.0);
    out.candidates = best
        .iter()
        .take_while(|x| x.0 >= out.lower * (1.0 - 1e-9))
        .take(6)
        .map(|x| x.1.clone())
        .collect();
    out.length = complete_len;
    out
}

/// The rotation of `w` that is smallest lexicographically.
fn canonical_rotation(w: &[usize]) -> Vec<usize> {
    let n = w.len();
    (0..n)
        .map(|r| w[r..].iter().chain(&w[..r]).copied().collect::<Vec<_>>())
        .min()
        .unwrap_or_default()
}

/// Whether `w` is a power `u^r`, `r ≥ 2` (its spectral radius is that of `u`).
fn is_periodic(w: &[usize]) -> bool {
    let n = w.len();
    (1..n).any(|d| n.is_multiple_of(d) && (d..n).all(|i| w[i] == w[i - d]))
}

/// Extends the best words found so far (`best`, sorted) one letter at a time for `steps`
/// steps, keeping the [`BEAM_WIDTH`] aperiodic words of largest `ρ(Π)^{1/L}`; this reaches
/// products far longer than the exhaustive search (e.g. the families `T_0^n T_1` whose
/// spectral radii increase with `n` towards the JSR). Returns whether the deadline stopped it.
fn beam_search(
    scaled: &[DMatrix<f64>],
    eta: f64,
    best: &mut Vec<(f64, Vec<usize>)>,
    steps: usize,
    deadline: Instant,
) -> bool {
    let b = scaled.len();
    let k = scaled.first().map_or(0, |m| m.nrows());
    let product = |w: &[usize]| {
        w.iter()
            .fold(DMatrix::identity(k, k), |p, &e| &scaled[e] * p)
    };
    let mut beam: Vec<(Vec<usize>, DMatrix<f64>)> = best
        .iter()
        .take(BEAM_WIDTH)
        .map(|(_, w)| (w.clone(), product(w)))
        .collect();
    let k3 = (k * k * k) as f64;
    let step_cost = (BEAM_WIDTH * b) as f64 * (32.0 * k3 + PRODUCT_OVERHEAD);
    let mut work = 0.0;
    for _ in 0..steps {
        if work + step_cost > BEAM_WORK || beam.is_empty() {
            break;
        }
        if Instant::now() > deadline {
            return true;
        }
        work += step_cost;
        let mut next: Vec<(f64, Vec<usize>, DMatrix<f64>)> = Vec::new();
        for (w, p) in &beam {
            for (e, m) in scaled.iter().enumerate() {
                let mut w2 = w.clone();
                w2.push(e);
                if is_periodic(&w2) {
                    continue;
                }
                let q = m * p;
                if let Some(rho) = spectral_radius(&q) {
                    next.push((eta * rho.powf(1.0 / w2.len() as f64), w2, q));
                }
            }
        }
        next.sort_by(|x, y| y.0.total_cmp(&x.0));
        // Rotations have equal spectral radii: keep one word per rotation class.
        let mut seen: Vec<Vec<usize>> = Vec::new();
        next.retain(|(_, w, _)| {
            let c = canonical_rotation(w);
            let fresh = !seen.contains(&c);
            if fresh {
                seen.push(c);
            }
            fresh
        });
        next.truncate(BEAM_WIDTH);
        best.extend(
            next.iter()
                .take(4)
                .map(|(v, w, _)| (*v, canonical_rotation(w))),
        );
        beam = next.into_iter().map(|(_, w, q)| (w, q)).collect();
    }
    false
}

/// `min_L ‖S_c^L‖_∞^{1/L}` for `L = 1..=max_levels`, from the iterated masks
/// `c^{[L+1]}(z) = c^{[L]}(z) c(z^{b^L})`; `‖S^L‖_∞ = max_α Σ_i |c^{[L]}_{α + b^L i}|`.
fn iterated_norm_bound(c: &[f64], b: usize, max_levels: u32, deadline: Instant) -> (f64, bool) {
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

/// Minimises `Σ|λ_i|` subject to `Σ_i λ_i v_i = y` (the norm of `y` for the polytope
/// `conv(±v_i)`), by a two-phase dense simplex. `None` if `y` is not in the span of the `v_i` or
/// the iteration cap is hit. Adds the multiply-adds spent to `work`.
fn polytope_norm(vertices: &[DVector<f64>], y: &DVector<f64>, work: &mut f64) -> Option<f64> {
    let k = y.len();
    let n = vertices.len();
    let cols = 2 * n + k; // λ⁺, λ⁻, artificials
    let width = cols + 1; // right-hand side last
    let mut t = vec![0.0_f64; (k + 1) * width];
    *work += (2 * (k + 1) * width) as f64;
    let mut basis: Vec<usize> = (0..k).map(|i| 2 * n + i).collect();
    for i in 0..k {
        let sign = if y[i] < 0.0 { -1.0 } else { 1.0 };
        let row = &mut t[i * width..(i + 1) * width];
        for (j, v) in vertices.iter().enumerate() {
            row[j] = sign * v[i];
            row[n + j] = -sign * v[i];
        }
        row[2 * n + i] = 1.0;
        row[cols] = sign * y[i];
    }
    // Phase 1: minimise the sum of the artificials; objective row = -Σ constraint rows.
    for j in (0..2 * n).chain(std::iter::once(cols)) {
        let s: f64 = (0..k).map(|i| t[i * width + j]).sum();
        t[k * width + j] = -s;
    }
    let max_iter = 20 * (k + 2 * n) + 100;
    run_simplex(&mut t, &mut basis, k, width, 2 * n + k, max_iter, work)?;
    let y_scale = y
        .iter()
        .map(|x| x.abs())
        .sum::<f64>()
        .max(f64::MIN_POSITIVE);
    if -t[k * width + cols] > 1e-9 * y_scale {
        return None;
    }
    // Drive remaining artificials out of the basis where possible.
    for i in 0..k {
        if basis[i] >= 2 * n {
            // Pivot on the largest entry of the row; a row without one is redundant.
            let row = &t[i * width..i * width + 2 * n];
            let largest = row
                .iter()
                .enumerate()
                .max_by(|x, y| x.1.abs().total_cmp(&y.1.abs()))
                .filter(|(_, x)| x.abs() > 1e-12)
                .map(|(j, _)| j);
            if let Some(j) = largest {
                pivot(&mut t, &mut basis, k, width, i, j);
                *work += ((k + 1) * width) as f64;
            }
        }
    }
    // Phase 2: cost 1 on every λ⁺, λ⁻, artificials may no longer enter.
    for j in 0..width {
        let cb: f64 = (0..k)
            .filter(|&i| basis[i] < 2 * n)
            .map(|i| t[i * width + j])
            .sum();
        let c = if j < 2 * n { 1.0 } else { 0.0 };
        t[k * width + j] = c - cb;
    }
    run_simplex(&mut t, &mut basis, k, width, 2 * n, max_iter, work)?;
    let value = -t[k * width + cols];
    value.is_finite().then_some(value.max(0.0))
}

/// Simplex iterations on the tableau (`k` constraint rows, objective row `k`); columns
/// `0..allowed` may enter. Dantzig's rule, switching to Bland's (which cannot cycle) after a
/// while. `None` on unboundedness or when the cap is hit.
fn run_simplex(
    t: &mut [f64],
    basis: &mut [usize],
    k: usize,
    width: usize,
    allowed: usize,
    max_iter: usize,
    work: &mut f64,
) -> Option<()> {
    let rhs = width - 1;
    let bland_after = 4 * (k + allowed) + 20;
    for iteration in 0..max_iter {
        let obj = &t[k * width..k * width + allowed];
        let enter = if iteration < bland_after {
            obj.iter()
                .enumerate()
                .filter(|(_, r)| **r < -1e-12)
                .min_by(|x, y| x.1.total_cmp(y.1))
                .map(|(j, _)| j)
        } else {
            obj.iter().position(|&r| r < -1e-12)
        };
        let Some(enter) = enter else {
            return Some(());
        };
        let mut leave: Option<(usize, f64)> = None;
        for i in 0..k {
            let a = t[i * width + enter];
            if a > 1e-12 {
                let ratio = t[i * width + rhs].max(0.0) / a;
                leave = match leave {
                    Some((li, lr))
                        if lr < ratio - 1e-14 * lr.abs().max(1.0)
                            || ((ratio - lr).abs() <= 1e-14 * lr.abs().max(1.0)
                                && basis[li] < basis[i]) =>
                    {
                        Some((li, lr))
                    }
                    _ => Some((i, ratio)),
                };
            }
        }
        let (row, _) = leave?;
        pivot(t, basis, k, width, row, enter);
        *work += ((k + 1) * width) as f64;
    }
    None
}

/// Gauss–Jordan pivot on `(row, col)`.
fn pivot(t: &mut [f64], basis: &mut [usize], k: usize, width: usize, row: usize, col: usize) {
    let p = t[row * width + col];
    for x in &mut t[row * width..(row + 1) * width] {
        *x /= p;
    }
    let pivot_row: Vec<f64> = t[row * width..(row + 1) * width].to_vec();
    for i in 0..=k {
        if i != row {
            let f = t[i * width + col];
            if f != 0.0 {
                for (x, &pr) in t[i * width..(i + 1) * width].iter_mut().zip(&pivot_row) {
                    *x -= f * pr;
                }
            }
        }
    }
    basis[row] = col;
}

/// Orthonormal basis of the span of the vertices, grown by modified Gram–Schmidt.
struct SpanTracker {
    basis: Vec<DVector<f64>>,
}

impl SpanTracker {
    /// Adds `v` if it is (relatively) outside the current span; returns whether it was.
    fn add(&mut self, v: &DVector<f64>) -> bool {
        let norm = v.norm();
        if norm == 0.0 {
            return false;
        }
        let mut r = v / norm;
        for _ in 0..2 {
            for q in &self.basis {
                let d = q.dot(&r);
                r -= q * d;
            }
        }
        let rn = r.norm();
        if rn > 1e-9 {
            self.basis.push(r / rn);
            true
        } else {
            false
        }
    }
}

/// Smallest right singular vector of `m` (a null vector when `m` is singular).
fn null_vector(m: DMatrix<f64>) -> Option<DVector<f64>> {
    let n = m.nrows();
    let svd = nalgebra::linalg::SVD::try_new_unordered(m, false, true, f64::EPSILON, 200 * n)?;
    let v_t = svd.v_t?;
    let (imin, _) = svd
        .singular_values
        .iter()
        .enumerate()
        .min_by(|x, y| x.1.total_cmp(y.1))?;
    Some(v_t.row(imin).transpose())
}

/// A real basis (up to a few vectors) of the dominant eigenspace of `p`: for each eigenvalue of
/// (nearly) maximal modulus, its eigenvector if real, or the real and imaginary parts of its
/// eigenvector if complex. Each vector is scaled to unit ∞-norm.
fn dominant_vectors(p: &DMatrix<f64>) -> Vec<DVector<f64>> {
    let k = p.nrows();
    if k == 1 {
        return vec![DVector::from_element(1, 1.0)];
    }
    let Some(schur) = nalgebra::linalg::Schur::try_new(p.clone(), f64::EPSILON, 200 * k) else {
        return Vec::new();
    };
    let mut eig: Vec<nalgebra::Complex<f64>> =
        schur.complex_eigenvalues().iter().copied().collect();
    eig.sort_by(|x, y| y.norm().total_cmp(&x.norm()));
    let top = eig.first().map_or(0.0, |z| z.norm());
    if top == 0.0 || !top.is_finite() {
        return Vec::new();
    }
    let mut out: Vec<DVector<f64>> = Vec::new();
    // Conjugate pairs give the same real plane: only the upper half-plane member is used.
    for mu in eig
        .iter()
        .take_while(|z| z.norm() >= top * (1.0 - 1e-7))
        .filter(|z| z.im >= -1e-10 * top)
        .take(4)
    {
        if mu.im.abs() <= 1e-10 * top {
            let shifted = p - DMatrix::identity(k, k) * mu.re;
            out.extend(null_vector(shifted));
        } else {
            // (P - μ)(x + iy) = 0 as a real 2k × 2k system in (x, y).
            let (a, b) = (mu.re, mu.im);
            let m = DMatrix::from_fn(2 * k, 2 * k, |i, j| {
                let (bi, bj) = (i / k, j / k);
                let (ii, jj) = (i % k, j % k);
                let diag = if ii == jj { 1.0 } else { 0.0 };
                match (bi, bj) {
                    (0, 0) | (1, 1) => p[(ii, jj)] - a * diag,
                    (0, 1) => b * diag,
                    _ => -b * diag,
                }
            });
            if let Some(v) = null_vector(m) {
                out.push(v.rows(0, k).into_owned());
                out.push(v.rows(k, k).into_owned());
            }
        }
    }
    out.into_iter()
        .filter_map(|v| {
            let scale = v.amax();
            (scale > 1e-12 && scale.is_finite()).then(|| v / scale)
        })
        .collect()
}

/// Upper JSR bound from a polytope norm seeded with the dominant eigenvectors of the candidate
/// spectrum-maximising products (Guglielmi & Protasov's invariant polytope algorithm; complex
/// or multiple dominant eigenvalues contribute a real basis of their eigenspace, which can only
/// close with a positive slack).
///
/// With `γ = ρ*(1 + slack)`, `Ã_ε = T_ε/γ` and vertices `V`, `JSR ≤ γ max_{v∈V,ε} ‖Ã_ε v‖_V` as
/// soon as `V` spans; if every image lies in `conv(±V)` the polytope is invariant and
/// `JSR ≤ γ` (with `slack = 0`: `JSR = ρ*`). A positive slack makes the normalised JSR `< 1`
/// when `ρ*` is within that factor of the JSR, and then the construction terminates. Returns
/// `(bound, closed)`; stops after `work_cap` more multiply-adds or at the deadline.
fn polytope_bound(
    mats: &[DMatrix<f64>],
    rho_star: f64,
    slack: f64,
    candidates: &[Vec<usize>],
    work_cap: f64,
    budget: &mut Budget,
) -> Option<(f64, bool)> {
    let k = mats.first()?.nrows();
    let gamma = rho_star * (1.0 + slack);
    if k > MAX_POLYTOPE_DIM || gamma <= 0.0 || !gamma.is_finite() {
        return None;
    }
    let cap = budget.work + work_cap;
    let scaled: Vec<DMatrix<f64>> = mats.iter().map(|m| m / gamma).collect();
    let mut vertices: Vec<DVector<f64>> = Vec::new();
    let mut span = SpanTracker { basis: Vec::new() };
    let mut queue: VecDeque<DVector<f64>> = VecDeque::new();
    for word in candidates {
        let mut p = DMatrix::identity(k, k);
        for &e in word {
            p = &scaled[e] * p;
        }
        for mut v in dominant_vectors(&p) {
            // The cycle v, Ã_{w_1} v, Ã_{w_2} Ã_{w_1} v, … (the eigenvectors of the rotations).
            for &e in word {
                span.add(&v);
                vertices.push(v.clone());
                queue.push_back(v.clone());
                v = &scaled[e] * v;
            }
        }
    }
    if vertices.is_empty() {
        return None;
    }
    let inside = 1.0 + 1e-9;
    loop {
        while let Some(x) = queue.front().cloned() {
            if Instant::now() > budget.deadline {
                budget.out_of_time = true;
                return None;
            }
            if budget.work > cap {
                break;
            }
            for m in &scaled {
                let y = m * &x;
                if y.amax() <= 1e-13 {
                    continue;
                }
                match polytope_norm(&vertices, &y, &mut budget.work) {
                    Some(norm) if norm <= inside => {}
                    _ => {
                        span.add(&y);
                        vertices.push(y.clone());
                        queue.push_back(y);
                    }
                }
            }
            queue.pop_front();
        }
        if !queue.is_empty() {
            break;
        }
        if span.basis.len() == k {
            return Some((gamma * inside, true));
        }
        // The span is a common invariant subspace: complete it with small coordinate vectors
        // so that the quotient is covered as well.
        for i in 0..k {
            let mut e = DVector::zeros(k);
            e[i] = 1e-3;
            if span.add(&e) {
                vertices.push(e.clone());
                queue.push_back(e);
            }
        }
    }
    // Out of budget: the processed vertices are mapped inside, bound the rest directly
    // (with a capped amount of extra work).
    if span.basis.len() < k {
        return None;
    }
    let mut worst = inside;
    for x in &queue {
        for m in &scaled {
            if budget.work > cap + 0.5 * work_cap || Instant::now() > budget.deadline {
                return None;
            }
            worst = worst.max(polytope_norm(&vertices, &(m * x), &mut budget.work)?);
        }
    }
    Some((gamma * worst, false))
}

/// JSR bracket of the transition matrices of `c` (see [`transition_matrices`]).
fn jsr_bracket(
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

/// Analyses the scheme with the given mask (see the module documentation for the maths).
///
/// The mask must have arity `b ≥ 2`, finite coefficients, and `Σ_j a_j = b`; coefficients
/// below `1e-14` times the largest are trimmed from its ends. A scheme that does not converge
/// is not an error: it has `continuity = None`.
pub fn analyze(mask: &Mask, options: &AnalysisOptions) -> Result<Analysis, AnalysisError> {
    let t0 = Instant::now();
    let deadline = t0
        .checked_add(options.time_budget)
        .or_else(|| t0.checked_add(Duration::from_secs(3600)))
        .unwrap_or(t0);
    let mask = validate(mask)?;
    let b = mask.arity;
    let bf = b as f64;
    let quotients = sigma_factorization(&mask.coeffs, b);
    let s = quotients.len() - 1;
    let moment: f64 = mask
        .coeffs
        .iter()
        .enumerate()
        .map(|(i, &a)| (mask.start + i as i64) as f64 * a)
        .sum();
    let tau = moment / bf;
    let reproduction = if s == 0 {
        None
    } else {
        reproduction_degree(&mask, tau, s - 1)
    };
    let scaled_quotient = |m: usize| -> Vec<f64> {
        let f = bf.powi(m as i32);
        quotients[m].iter().map(|x| x * f).collect()
    };
    // JSR bracket at the critical order s (all of it is needed there).
    let (jsr, product_length, mut exhausted) =
        jsr_bracket(&scaled_quotient(s), b, options, deadline);
    let log_b = |x: f64| x.ln() / bf.ln();
    let mut lower = s as f64 - log_b(jsr.upper);
    let upper = s as f64 - log_b(jsr.lower);
    // Lower orders can only help the k-step norm bound (ρ_m = max(1, ρ_{m+1}/b) but the norms
    // differ), and order m never gives more than m.
    if !jsr.exact {
        for m in (1..s).rev() {
            if m as f64 <= lower {
                break;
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
    Ok(Analysis {
        arity: b,
        symbol: symbol_string(mask.start, &mask.coeffs),
        sum_rules: s,
        generation_degree: s.checked_sub(1),
        reproduction_degree: reproduction,
        parameter_shift: snap(tau / denominator),
        continuity,
        holder: [lower, upper],
        support: [
            mask.start as f64 / denominator,
            mask.end() as f64 / denominator,
        ],
        variance_factors,
        difference_order: s,
        jsr: [jsr.lower, jsr.upper],
        jsr_exact: jsr.exact,
        product_length,
        budget_exhausted: exhausted,
        mask_start: mask.start,
        mask: mask.coeffs,
    })
}

/// Samples `(t, φ(t))` of the basic limit function: the delta sequence refined `levels` times,
/// `f^L = S_a^L δ`, with `f^L_n` placed at `t = (n + p)/b^L` (`p` the parameter shift of
/// [`Analysis::parameter_shift`]), so `t` is in level-0 units and the samples span
/// [`Analysis::support`]. Since `Σ_n f^L_n = b^L`, the Riemann sum `Σ φ(t) b^{-L}` is 1.
pub fn basic_limit_function(mask: &Mask, levels: u32) -> Result<Vec<[f64; 2]>, AnalysisError> {
    let mask = validate(mask)?;
    let b = mask.arity;
    let n = mask.coeffs.len() - 1;
    // Output length N (b^L - 1)/(b - 1) + 1, checked before allocating.
    let mut len = 1_usize;
    let mut stride = 1_usize;
    for _ in 0..levels {
        len = n
            .checked_mul(stride)
            .and_then(|x| x.checked_add(len))
            .filter(|&x| x <= MAX_SAMPLES)
            .ok_or(AnalysisError::TooManyLevels { levels })?;
        stride = stride
            .checked_mul(b)
            .ok_or(AnalysisError::TooManyLevels { levels })?;
    }
    let mut f = vec![1.0_f64];
    for _ in 0..levels {
        let mut g = vec![0.0; (f.len() - 1) * b + mask.coeffs.len()];
        for (i, &fi) in f.iter().enumerate() {
            if fi != 0.0 {
                for (gj, &a) in g[i * b..].iter_mut().zip(&mask.coeffs) {
                    *gj += a * fi;
                }
            }
        }
        f = g;
    }
    let moment: f64 = mask
        .coeffs
        .iter()
        .enumerate()
        .map(|(i, &a)| (mask.start + i as i64) as f64 * a)
        .sum();
    let shift = snap(moment / (b as f64 * (b - 1) as f64));
    // f^L starts at index start·(b^L - 1)/(b - 1); done in floating point to avoid overflow.
    let h = (b as f64).powi(levels as i32).recip();
    let first = mask.start as f64 * (1.0 - h) / (b - 1) as f64;
    Ok(f.iter()
        .enumerate()
        .map(|(i, &v)| [first + (i as f64 + shift) * h, v])
        .collect())
}

/// `max_j |x_j - y_j|` over the support of `x` (indices in `i128`, so no overflow); NaN-free.
fn one_sided_distance(x: &Mask, y: &Mask) -> f64 {
    x.coeffs
        .iter()
        .enumerate()
        .map(|(i, &xi)| {
            let idx = i128::from(x.start) + i as i128 - i128::from(y.start);
            let yi = usize::try_from(idx)
                .ok()
                .and_then(|k| y.coeffs.get(k))
                .copied()
                .unwrap_or(0.0);
            let d = (xi - yi).abs();
            if d.is_nan() { f64::INFINITY } else { d }
        })
        .fold(0.0, f64::max)
}

/// How a non-stationary scheme's masks approach a limit mask.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct NonStationaryReport {
    /// `‖a_k − a_∞‖_∞` over the union of the supports, `k = 0, 1, …` (`+∞` if the arities
    /// differ or a coefficient is not finite).
    pub level_distances: Vec<f64>,
    /// Whether the distances are judged to tend to 0 (see [`level_distances`]).
    pub asymptotically_similar: bool,
    /// Geometric decay rate `r` of the distances, `d_k ≈ C r^k`, fitted on the second half of
    /// the sequence; `Some(0.0)` if the tail vanishes, `None` if it cannot be estimated.
    pub decay_rate: Option<f64>,
}

/// Distances `d_k = max_j |a^{(k)}_j − a_j|` between the level-`k` masks of a non-stationary
/// scheme and a stationary limit mask.
///
/// The scheme is *asymptotically similar* to the limit scheme (Conti, Dyn, Manni, Mazure,
/// *Convergence of univariate non-stationary subdivision schemes via asymptotical similarity*,
/// CAGD 2015) when `d_k → 0`; if the non-stationary scheme reproduces constants and the limit
/// scheme converges, it then converges too. A finite list cannot prove a limit, so this is
/// decided numerically and conservatively: similar if the last distance is negligible
/// (`≤ 1e-13 max(1, ‖a‖_∞)`), or if there are at least three distances, the least-squares
/// geometric rate `r` of the second half is `< 0.999`, and the Aitken extrapolation
/// `d_∞ ≈ d_n − (Δd_n)²/Δ²d_n` of the last three distances is below `10⁻³ d_n` (which rules out
/// sequences levelling off at a positive value; purely algebraic decay such as `1/k` is not
/// recognised).
pub fn level_distances(masks_by_level: &[Mask], limit: &Mask) -> NonStationaryReport {
    let distances: Vec<f64> = masks_by_level
        .iter()
        .map(|m| {
            if m.arity != limit.arity {
                return f64::INFINITY;
            }
            // Outside both supports the difference is 0, so visiting both supports suffices.
            let d = one_sided_distance(m, limit).max(one_sided_distance(limit, m));
            if d.is_nan() { f64::INFINITY } else { d }
        })
        .collect();
    let scale = limit
        .coeffs
        .iter()
        .filter(|c| c.is_finite())
        .fold(1.0_f64, |m, c| m.max(c.abs()));
    let tiny = 1e-13 * scale;
    let n = distances.len();
    let tail = &distances[n / 2..];
    let positive: Vec<(f64, f64)> = tail
        .iter()
        .enumerate()
        .filter(|(_, d)| **d > 0.0 && d.is_finite())
        .map(|(i, d)| ((n / 2 + i) as f64, d.ln()))
        .collect();
    let decay_rate = if tail.len() >= 2 && tail.iter().all(|&d| d == 0.0) {
        Some(0.0)
    } else if positive.len() >= 2 && positive.len() == tail.len() {
        let m = positive.len() as f64;
        let (sx, sy) = positive
            .iter()
            .fold((0.0, 0.0), |(a, b), (x, y)| (a + x, b + y));
        let (mx, my) = (sx / m, sy / m);
        let (sxy, sxx) = positive.iter().fold((0.0, 0.0), |(a, b), (x, y)| {
            (a + (x - mx) * (y - my), b + (x - mx) * (x - mx))
        });
        Some((sxy / sxx).exp())
    } else {
        None
    };
    let asymptotically_similar = match distances.last() {
        None => false,
        Some(&last) if last <= tiny => true,
        Some(&last) => {
            n >= 3 && last.is_finite() && decay_rate.is_some_and(|r| r < 0.999) && {
                let (d0, d1, d2) = (distances[n - 3], distances[n - 2], last);
                let (e1, e2) = (d1 - d0, d2 - d1);
                let curvature = e2 - e1;
                // Geometric decay extrapolates to 0; a positive plateau does not.
                curvature.abs() > 0.0 && (d2 - e2 * e2 / curvature).abs() <= 1e-3 * d2
            }
        }
    };
    NonStationaryReport {
        level_distances: distances,
        asymptotically_similar,
        decay_rate,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use proptest::prelude::*;

    fn scaled(coeffs: &[f64], denominator: f64) -> Vec<f64> {
        coeffs.iter().map(|c| c / denominator).collect()
    }

    fn convolve(a: &[f64], b: &[f64]) -> Vec<f64> {
        let mut out = vec![0.0; a.len() + b.len() - 1];
        for (i, x) in a.iter().enumerate() {
            for (j, y) in b.iter().enumerate() {
                out[i + j] += x * y;
            }
        }
        out
    }

    /// The b-ary B-spline of order n: a(z) = b σ_b(z)^n / b^n.
    fn bspline(arity: usize, order: usize) -> Vec<f64> {
        let sigma = vec![1.0; arity];
        let mut p = vec![1.0];
        for _ in 0..order {
            p = convolve(&p, &sigma);
        }
        let f = (arity as f64).powi(order as i32 - 1);
        p.iter().map(|x| x / f).collect()
    }

    fn run(mask: &Mask) -> Analysis {
        analyze(mask, &AnalysisOptions::default()).expect("valid mask")
    }

    /// Asserts `lower ≤ exact ≤ upper` and both ends within `tol` of `exact`.
    fn assert_bracket(a: &Analysis, exact: f64, tol: f64) {
        let [lo, hi] = a.holder;
        assert!(
            lo <= exact && exact <= hi,
            "{:?} does not contain {exact}",
            a.holder
        );
        assert!(
            exact - lo <= tol && hi - exact <= tol,
            "{:?} not within {tol}",
            a.holder
        );
    }

    fn four_point() -> Mask {
        Mask::new(2, -3, scaled(&[-1., 0., 9., 16., 9., 0., -1.], 16.))
    }

    #[test]
    fn cubic_bspline() {
        let a = run(&Mask::new(2, -2, scaled(&[1., 4., 6., 4., 1.], 8.)));
        assert_eq!(a.sum_rules, 4);
        assert_eq!(a.generation_degree, Some(3));
        assert_eq!(a.reproduction_degree, Some(1));
        assert_eq!(a.parameter_shift, 0.0);
        assert_bracket(&a, 3.0, 0.01);
        // Hölder exponent exactly 3 means C², not C³.
        assert_eq!(a.continuity, Some(2));
        assert_eq!(a.support, [-2.0, 2.0]);
        assert_eq!(a.symbol, "(z^-2 + 4 z^-1 + 6 + 4 z + z^2)/8");
    }

    #[test]
    fn chaikin() {
        let a = run(&Mask::new(2, -2, scaled(&[1., 3., 3., 1.], 4.)));
        assert_eq!(a.sum_rules, 3);
        assert_bracket(&a, 2.0, 0.01);
        assert_eq!(a.continuity, Some(1));
        assert_eq!(a.reproduction_degree, Some(1));
        // New points at 1/4 and 3/4 between coarse points: t^k_n = (n - 1/2)/2^k.
        assert_eq!(a.parameter_shift, -0.5);
        assert_eq!(a.support, [-2.0, 1.0]);
        for v in &a.variance_factors {
            assert_relative_eq!(*v, 10.0 / 16.0, epsilon = 1e-15);
        }
    }

    #[test]
    fn four_point_scheme() {
        let a = run(&four_point());
        assert_eq!(a.sum_rules, 4);
        assert_eq!(a.reproduction_degree, Some(3));
        assert!(a.holder[0] >= 1.9 && a.holder[1] <= 2.01, "{:?}", a.holder);
        assert!(a.holder[0] <= 2.0 && 2.0 <= a.holder[1]);
        assert_eq!(a.continuity, Some(1));
        assert_eq!(a.symbol, "(-z^-3 + 9 z^-1 + 16 + 9 z - z^3)/16");
        // Interpolatory even rule, odd rule (-1, 9, 9, -1)/16.
        assert_relative_eq!(a.variance_factors[0], 1.0);
        assert_relative_eq!(a.variance_factors[1], 164.0 / 256.0);
    }

    #[test]
    fn quartic_bspline() {
        let a = run(&Mask::new(2, -3, scaled(&[1., 5., 10., 10., 5., 1.], 16.)));
        assert_eq!(a.sum_rules, 5);
        assert_bracket(&a, 4.0, 0.01);
        assert_eq!(a.continuity, Some(3));
        assert_eq!(a.reproduction_degree, Some(1));
    }

    #[test]
    fn ternary_quadratic_bspline() {
        let coeffs = bspline(3, 3);
        for (c, e) in coeffs.iter().zip([1., 3., 6., 7., 6., 3., 1.]) {
            assert_relative_eq!(*c, e / 9.0, epsilon = 1e-15);
        }
        let a = run(&Mask::new(3, -3, coeffs));
        assert_eq!(a.sum_rules, 3);
        // Order-3 B-spline: piecewise quadratic, Hölder exponent s - 1 = 2.
        assert_bracket(&a, 2.0, 0.01);
        assert_eq!(a.continuity, Some(1));
        assert_eq!(a.support, [-1.5, 1.5]);
        assert_eq!(a.parameter_shift, 0.0);
    }

    #[test]
    fn bsplines_of_any_arity_and_order() {
        for arity in 2..=4 {
            for order in 1..=6 {
                let coeffs = bspline(arity, order);
                let a = run(&Mask::new(arity, 0, coeffs));
                assert_eq!(a.sum_rules, order, "b = {arity}, n = {order}");
                assert_bracket(&a, order as f64 - 1.0, 1e-6);
                let expected = (order >= 2).then(|| order as u32 - 2);
                assert_eq!(a.continuity, expected, "b = {arity}, n = {order}");
                assert_eq!(
                    a.reproduction_degree,
                    Some(order.min(2) - 1),
                    "b = {arity}, n = {order}, {a:?}"
                );
            }
        }
    }

    #[test]
    fn daubechies_d4_closed_form() {
        // Daubechies & Lagarias: the D4 scaling function has Hölder exponent 2 - log2(1 + √3).
        let r = 3f64.sqrt();
        let coeffs = scaled(&[1. + r, 3. + r, 3. - r, 1. - r], 4.);
        let a = run(&Mask::new(2, 0, coeffs));
        assert_eq!(a.sum_rules, 2);
        assert_bracket(&a, 2.0 - (1.0 + r).log2(), 1e-6);
        assert_eq!(a.continuity, Some(0));
    }

    #[test]
    fn reproduction_of_dual_and_ternary_interpolatory_schemes() {
        let dual = Mask::new(
            2,
            -4,
            scaled(&[-5., -7., 35., 105., 105., 35., -7., -5.], 128.),
        );
        let a = run(&dual);
        assert_eq!(a.reproduction_degree, Some(3));
        assert_eq!(a.parameter_shift, -0.5);
        assert_eq!(a.continuity, Some(2));
        // Ternary interpolatory 4-point scheme: cubic Lagrange weights at 1/3 and 2/3.
        let third = scaled(&[-5., 60., 30., -4.], 81.);
        let two_thirds = scaled(&[-4., 30., 60., -5.], 81.);
        let rules = [vec![0., 1., 0., 0.], third, two_thirds];
        let a = run(&Mask::from_rules(3, &[-1, 0, 1, 2], &rules));
        assert_eq!(a.sum_rules, 4);
        assert_eq!(a.reproduction_degree, Some(3));
        assert_eq!(a.parameter_shift, 0.0);
        assert_eq!(a.continuity, Some(1));
        assert!(a.holder[0] > 1.0 && a.holder[1] < 2.0, "{:?}", a.holder);
    }

    #[test]
    fn non_convergent_masks() {
        // a(z) = 2: sub-masks (2) and (0), no sum rule.
        for mask in [
            Mask::new(2, 0, vec![2.0]),
            Mask::new(2, 0, vec![1.0, 0.0, 1.0]),
            // 1 + z^3 satisfies one sum rule but its limit is a step function.
            Mask::new(2, 0, vec![1.0, 0.0, 0.0, 1.0]),
        ] {
            let a = run(&mask);
            assert_eq!(a.continuity, None, "{mask:?}");
            assert!(a.holder[0] <= a.holder[1]);
            assert!(a.holder[0] <= 0.0);
        }
        let a = run(&Mask::new(2, 0, vec![2.0]));
        assert_eq!(a.sum_rules, 0);
        assert_eq!(a.generation_degree, None);
        assert_eq!(a.reproduction_degree, None);
    }

    #[test]
    fn malformed_masks_are_errors() {
        let opts = AnalysisOptions::default();
        assert!(matches!(
            analyze(&Mask::new(2, 0, vec![]), &opts),
            Err(AnalysisError::EmptyMask)
        ));
        assert!(matches!(
            analyze(&Mask::new(2, 0, vec![0.0, 0.0]), &opts),
            Err(AnalysisError::EmptyMask)
        ));
        assert!(matches!(
            analyze(&Mask::new(1, 0, vec![1.0]), &opts),
            Err(AnalysisError::ArityTooSmall { arity: 1 })
        ));
        assert!(matches!(
            analyze(&Mask::new(0, 0, vec![1.0]), &opts),
            Err(AnalysisError::ArityTooSmall { arity: 0 })
        ));
        assert!(matches!(
            analyze(&Mask::new(2, -1, vec![1.0, f64::NAN, 1.0]), &opts),
            Err(AnalysisError::NonFiniteCoefficient { index: 0 })
        ));
        assert!(matches!(
            analyze(&Mask::new(2, 0, vec![f64::INFINITY]), &opts),
            Err(AnalysisError::NonFiniteCoefficient { index: 0 })
        ));
        assert!(matches!(
            analyze(&Mask::new(2, 0, vec![0.5, 1.0, 0.25]), &opts),
            Err(AnalysisError::WrongSum { .. })
        ));
        assert!(matches!(
            analyze(&Mask::new(1 << 20, 0, vec![1.0]), &opts),
            Err(AnalysisError::ArityTooLarge { .. })
        ));
        assert!(matches!(
            analyze(&Mask::new(2, i64::MIN, vec![2.0]), &opts),
            Err(AnalysisError::StartOutOfRange { .. })
        ));
        assert!(matches!(
            basic_limit_function(&Mask::new(2, 0, vec![]), 3),
            Err(AnalysisError::EmptyMask)
        ));
        assert!(matches!(
            basic_limit_function(&four_point(), 40),
            Err(AnalysisError::TooManyLevels { levels: 40 })
        ));
    }

    #[test]
    fn trims_negligible_end_coefficients() {
        let a = run(&Mask::new(2, -3, vec![0.0, 0.25, 0.75, 0.75, 0.25, 1e-17]));
        assert_eq!(a.mask_start, -2);
        assert_eq!(a.mask, vec![0.25, 0.75, 0.75, 0.25]);
        assert_eq!(a.sum_rules, 3);
    }

    #[test]
    fn ten_coefficient_mask_is_bounded() {
        // A generic mask with one sum rule: (1 + z) q(z), q with no symmetry.
        let q = [0.1, -0.3, 0.7, 0.2, 1.0, -0.4, 0.6, 0.3, -0.2];
        let p = convolve(&q, &[1.0, 1.0]);
        let sum: f64 = p.iter().sum();
        let mask = Mask::new(2, -5, p.iter().map(|x| x * 2.0 / sum).collect());
        assert_eq!(mask.coeffs.len(), 10);
        let a = run(&mask);
        assert_eq!(a.sum_rules, 1);
        assert!(a.holder[0].is_finite() && a.holder[0] <= a.holder[1]);
        assert!(a.product_length >= 1);
        // Even a zero time budget returns valid (looser) bounds without panicking.
        let options = AnalysisOptions {
            time_budget: Duration::ZERO,
            ..AnalysisOptions::default()
        };
        let quick = analyze(&mask, &options).expect("valid mask");
        assert!(quick.holder[0] <= a.holder[1] + 1e-9 && a.holder[0] <= quick.holder[1] + 1e-9);
    }

    #[test]
    fn zero_budget_still_brackets_the_four_point_scheme() {
        let options = AnalysisOptions {
            max_product_length: 0,
            time_budget: Duration::ZERO,
            limit_levels: 0,
        };
        let a = analyze(&four_point(), &options).expect("valid mask");
        assert!(a.holder[0] <= 2.0 && 2.0 <= a.holder[1], "{:?}", a.holder);
    }

    #[test]
    fn json_field_names() {
        let a = run(&four_point());
        let json = serde_json::to_value(&a).expect("serialisable");
        for key in [
            "sum_rules",
            "generation_degree",
            "reproduction_degree",
            "continuity",
            "holder",
            "support",
            "variance_factors",
        ] {
            assert!(json.get(key).is_some(), "missing {key}");
        }
        let report = level_distances(&[four_point()], &four_point());
        let json = serde_json::to_value(&report).expect("serialisable");
        assert!(json.get("level_distances").is_some());
    }

    #[test]
    fn basic_limit_function_of_cubic_bspline() {
        let mask = Mask::new(2, -2, scaled(&[1., 4., 6., 4., 1.], 8.));
        let levels = 8;
        let samples = basic_limit_function(&mask, levels).expect("valid mask");
        let at = |t: f64| {
            samples
                .iter()
                .find(|s| (s[0] - t).abs() < 1e-12)
                .map(|s| s[1])
                .expect("sample at t")
        };
        assert!((at(0.0) - 2.0 / 3.0).abs() < 1e-3);
        assert!((at(1.0) - 1.0 / 6.0).abs() < 1e-3);
        assert!((at(-1.0) - 1.0 / 6.0).abs() < 1e-3);
        let h = 0.5_f64.powi(levels as i32);
        let integral: f64 = samples.iter().map(|s| s[1] * h).sum();
        assert_relative_eq!(integral, 1.0, epsilon = 1e-12);
        assert!(samples.iter().all(|s| (-2.0..=2.0).contains(&s[0])));
        assert_relative_eq!(samples[1][0] - samples[0][0], h, epsilon = 1e-15);
    }

    #[test]
    fn basic_limit_function_uses_the_parameter_shift() {
        // Chaikin's limit is the quadratic B-spline centred at the node, t = -1/2, peak 3/4.
        let mask = Mask::new(2, -2, scaled(&[1., 3., 3., 1.], 4.));
        let samples = basic_limit_function(&mask, 10).expect("valid mask");
        let peak =
            samples.iter().copied().fold(
                [0.0, f64::NEG_INFINITY],
                |m, s| if s[1] > m[1] { s } else { m },
            );
        assert!((peak[0] + 0.5).abs() < 1e-3, "{peak:?}");
        assert!((peak[1] - 0.75).abs() < 1e-3, "{peak:?}");
        let zero = basic_limit_function(&mask, 0).expect("valid mask");
        assert_eq!(zero, vec![[-0.5, 1.0]]);
    }

    /// The 4-point scheme with tension `w`: a = (-w, 0, 1/2 + w, 1, 1/2 + w, 0, -w).
    fn four_point_tension(w: f64) -> Mask {
        Mask::new(2, -3, vec![-w, 0.0, 0.5 + w, 1.0, 0.5 + w, 0.0, -w])
    }

    #[test]
    fn geometrically_converging_masks_are_asymptotically_similar() {
        let limit = four_point_tension(1.0 / 16.0);
        let masks: Vec<Mask> = (0..12)
            .map(|k| four_point_tension(1.0 / 16.0 + 0.25_f64.powi(k) / 8.0))
            .collect();
        let report = level_distances(&masks, &limit);
        assert_eq!(report.level_distances.len(), 12);
        assert_relative_eq!(report.level_distances[0], 0.125, epsilon = 1e-15);
        assert!(report.asymptotically_similar);
        let rate = report.decay_rate.expect("rate");
        assert!((rate - 0.25).abs() < 1e-6, "{rate}");
    }

    #[test]
    fn non_converging_masks_are_not_asymptotically_similar() {
        let limit = four_point_tension(1.0 / 16.0);
        // Levelling off at distance 0.05.
        let plateau: Vec<Mask> = (0..12)
            .map(|k| four_point_tension(1.0 / 16.0 + 0.05 + 0.25_f64.powi(k) / 8.0))
            .collect();
        assert!(!level_distances(&plateau, &limit).asymptotically_similar);
        // Oscillating.
        let alternating: Vec<Mask> = (0..12)
            .map(|k| four_point_tension(1.0 / 16.0 + if k % 2 == 0 { 0.1 } else { -0.1 }))
            .collect();
        let report = level_distances(&alternating, &limit);
        assert!(!report.asymptotically_similar);
        assert!(report.decay_rate.is_some_and(|r| (r - 1.0).abs() < 1e-12));
        // Wrong arity and no masks at all.
        let ternary = Mask::new(3, 0, vec![1.0, 1.0, 1.0]);
        let report = level_distances(&[ternary], &limit);
        assert_eq!(report.level_distances, vec![f64::INFINITY]);
        assert!(!report.asymptotically_similar);
        assert!(!level_distances(&[], &limit).asymptotically_similar);
    }

    #[test]
    fn identical_masks_are_asymptotically_similar() {
        let limit = four_point();
        let report = level_distances(&vec![limit.clone(); 5], &limit);
        assert_eq!(report.level_distances, vec![0.0; 5]);
        assert!(report.asymptotically_similar);
        assert_eq!(report.decay_rate, Some(0.0));
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(24))]

        /// Random masks σ_b^s q: the analysis never panics, finds at least s sum rules, and its
        /// continuity and bracket are consistent.
        #[test]
        fn random_masks(
            arity in 2_usize..=3,
            s in 0_usize..=3,
            q in proptest::collection::vec(-1.0_f64..1.0, 1..5),
            start in -6_i64..=2,
        ) {
            let mut p = q.clone();
            for _ in 0..s {
                p = convolve(&p, &vec![1.0; arity]);
            }
            let sum: f64 = p.iter().sum();
            prop_assume!(sum.abs() > 1e-3);
            let coeffs: Vec<f64> = p.iter().map(|x| x * arity as f64 / sum).collect();
            let options = AnalysisOptions {
                max_product_length: 8,
                ..AnalysisOptions::default()
            };
            let a = analyze(&Mask::new(arity, start, coeffs), &options).expect("valid mask");
            prop_assert!(a.sum_rules >= s);
            prop_assert!(a.holder[0] <= a.holder[1]);
            prop_assert!(a.holder[1] <= a.sum_rules as f64 + 1e-9);
            if let Some(k) = a.continuity {
                prop_assert!((k as f64) < a.holder[0]);
                prop_assert!(a.holder[0] <= k as f64 + 1.0);
            } else {
                prop_assert!(a.holder[0] <= 0.0);
            }
            if let Some(d) = a.reproduction_degree {
                prop_assert!(Some(d) <= a.generation_degree);
            }
        }

        /// Multiplying a(z) by σ_b(z)/b convolves φ with a box: the exponent rises by exactly 1.
        #[test]
        fn box_factor_adds_one(
            q in proptest::collection::vec(-1.0_f64..1.0, 2..5),
        ) {
            let p = convolve(&q, &[1.0, 1.0]);
            let sum: f64 = p.iter().sum();
            prop_assume!(sum.abs() > 1e-2);
            let coeffs: Vec<f64> = p.iter().map(|x| x * 2.0 / sum).collect();
            let smoother: Vec<f64> = convolve(&coeffs, &[0.5, 0.5]);
            let a = run(&Mask::new(2, 0, coeffs));
            let b = run(&Mask::new(2, 0, smoother));
            prop_assume!(!a.budget_exhausted && !b.budget_exhausted);
            prop_assert_eq!(b.sum_rules, a.sum_rules + 1);
            // The true exponent of `b` is that of `a` plus 1, so it lies in both brackets: they
            // overlap. The lower ends come from a product search on difference masks that
            // differ in rounding (one more factor divided out), so they agree exactly only
            // where a bracket is closed.
            let (lo, hi) = (a.holder[0] + 1.0, a.holder[1] + 1.0);
            prop_assert!(b.holder[0] <= hi + 1e-9 && lo <= b.holder[1] + 1e-9, "{:?} {:?}", a.holder, b.holder);
            if hi - lo < 1e-9 && b.holder[1] - b.holder[0] < 1e-9 {
                prop_assert!((b.holder[0] - lo).abs() < 1e-6, "{:?} {:?}", a.holder, b.holder);
            }
        }
    }
}
