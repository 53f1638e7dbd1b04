//! The local weighted least squares fit, solved by Householder QR or SVD of the weighted design
//! matrix.
//!
//! A rule is the row vector `r = v(x)^T (V^T W V)^{-1} V^T W` (NOTES.md), `V` the design matrix
//! (basis functions at the window nodes), `W` the weights and `v(x)` the basis at the evaluation
//! point: the fitted value at `x` is `r · f`. We never form `V^T W V`. Instead:
//!
//! - **Positive (or zero) weights**, the rules of every scheme but those below
//!   ([`solve_rule_qr`]): `W^{1/2} V = Q R` gives `r = (Q R^{-T} v(x))ᵀ W^{1/2}`, within rounding
//!   (times the condition number) of the exact rule. The SVD `W^{1/2} V = U Σ Qᵀ`, which gives
//!   `c = Q Σ⁻¹ Uᵀ W^{1/2} f` and the coefficient maps of robust fits ([`solve_fit`]), lost up
//!   to 7 digits of rules that evaluate at a window's centre.
//! - **Negative weights** (the cosine weight of the non-stationary schemes for `|d| > π/2·2^k`):
//!   with `S = sign(W)`, the stationary point of (2.2) solves `Vᵀ|W|^{1/2} S |W|^{1/2} V c = …`;
//!   with the SVD of `|W|^{1/2} V` this is `c = Q Σ⁻¹ M⁻¹ Uᵀ S |W|^{1/2} f`, `M = Uᵀ S U`
//!   (a small matrix; when it is singular the weights cancel and the fit is undefined).
//! - **Infinite weights** (`1/d` at `d = 0`): the limit of the fit as the weight grows is a
//!   lexicographic (constrained) least squares problem: the nodes of highest singular order are
//!   fitted first, and the remaining freedom is fitted to the others. At a single node this makes
//!   the fit interpolate it.

use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};

use crate::weight::WeightValue;

/// Singular values below this fraction of the largest count as zero.
const RANK_TOLERANCE: f64 = 1e-12;

/// Conditioning beyond this is reported as an error.
pub const MAX_CONDITION: f64 = 1e11;

/// Conditioning beyond this is reported as a warning.
pub const WARN_CONDITION: f64 = 1e7;

/// What the fit is to the weighted residual `Σ wᵢ (fᵢ − p(xᵢ))²` when some weights are
/// negative, by the signs of the eigenvalues of its Hessian `Vᵀ W V` (those of the small
/// `M = Uᵀ S U`, which is congruent to it): with positive weights it is always the minimum.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Stationary {
    /// `Vᵀ W V` is positive definite: still the residual's unique minimum.
    Minimum,
    /// `Vᵀ W V` has eigenvalues of both signs: a saddle point, not a minimum.
    Saddle,
    /// `Vᵀ W V` is negative definite: the residual's maximum.
    Maximum,
}

impl Stationary {
    /// By the eigenvalues of a symmetric matrix, none of them zero.
    fn of_eigenvalues(eigenvalues: &DVector<f64>) -> Self {
        let positive = eigenvalues.iter().filter(|&&e| e > 0.0).count();
        if positive == eigenvalues.len() {
            Stationary::Minimum
        } else if positive == 0 {
            Stationary::Maximum
        } else {
            Stationary::Saddle
        }
    }
}

/// A fitted rule.
#[derive(Clone, Debug, PartialEq)]
pub struct FitRule {
    /// The weights `r_λ` of the rule, one per node.
    pub weights: Vec<f64>,
    /// The condition number of the weighted design matrix (times that of `M` for negative weights).
    pub condition: f64,
    /// Where some weights were negative, what the rule is to the weighted residual.
    pub negative_weights: Option<Stationary>,
    /// Whether some weights were infinite (the fit interpolates those nodes).
    pub singular_weights: bool,
}

/// Why the fit has no meaningful solution.
#[derive(Clone, Debug, PartialEq)]
pub enum FitFailure {
    /// The weighted design matrix has no full rank (too many zero weights, or a basis that is
    /// degenerate on the nodes).
    RankDeficient {
        /// The rank found.
        rank: usize,
        /// The number of basis functions.
        needed: usize,
        /// The nodes whose weight is not zero.
        weighted: usize,
        /// The nodes of the window.
        nodes: usize,
    },
    /// Negative weights cancel: `Vᵀ W V` is singular.
    IndefiniteSingular,
    /// Solvable, but the condition number is beyond [`MAX_CONDITION`].
    IllConditioned(f64),
    /// A weight or a basis value is not finite.
    NonFinite,
}

/// The solved fit: the coefficients as a linear map of the data, `c = coef · f`.
#[derive(Clone, Debug, PartialEq)]
pub struct FitSolution {
    /// `n × m`: coefficient `j` of the fit is `Σ_l coef[(j, l)] f_l`.
    pub coef: DMatrix<f64>,
    /// See [`FitRule::condition`].
    pub condition: f64,
    /// See [`FitRule::negative_weights`].
    pub negative_weights: Option<Stationary>,
    /// Whether some weights were infinite.
    pub singular_weights: bool,
}

/// Solves the local fit: `design` is `m × n` (row `i` = basis at node `i`), `weights` one per
/// node, `eval` the basis at the evaluation point. Returns the rule (`m` weights).
pub fn solve_rule(
    design: &DMatrix<f64>,
    weights: &[WeightValue],
    eval: &DVector<f64>,
) -> Result<FitRule, FitFailure> {
    if eval.iter().any(|v| !v.is_finite()) {
        return Err(FitFailure::NonFinite);
    }
    let s = solve_fit(design, weights)?;
    let rule = eval.transpose() * &s.coef;
    let weights: Vec<f64> = rule.iter().copied().collect();
    if weights.iter().any(|w| !w.is_finite()) {
        return Err(FitFailure::NonFinite);
    }
    Ok(FitRule {
        weights,
        condition: s.condition,
        negative_weights: s.negative_weights,
        singular_weights: s.singular_weights,
    })
}

/// The Householder QR factors of `W^{1/2} V` over the nodes of positive weight.
struct WeightedQr {
    /// The nodes of positive weight, whose rows the factors are of.
    rows: Vec<usize>,
    /// `w^{1/2}` of every node.
    scale: Vec<f64>,
    /// The thin `Q` (`rows × n`).
    q: DMatrix<f64>,
    /// `R` (`n × n`).
    r: DMatrix<f64>,
}

/// The QR factors of the weighted design where every weight is finite and positive or zero and
/// there are enough nodes of positive weight; None where the SVD of [`solve_fit`] decides
/// (negative or infinite weights, too few weighted nodes), an error where products overflow.
fn weighted_qr(
    design: &DMatrix<f64>,
    weights: &[WeightValue],
) -> Option<Result<WeightedQr, FitFailure>> {
    let n = design.ncols();
    let scale: Vec<f64> = weights
        .iter()
        .map(|w| match *w {
            WeightValue::Finite(v) if v >= 0.0 && v.is_finite() => Some(v.sqrt()),
            _ => None,
        })
        .collect::<Option<_>>()?;
    // Nodes of zero weight play no part in the fit (their rule weights are 0): the QR is of
    // the others' rows.
    let rows: Vec<usize> = (0..scale.len()).filter(|&i| scale[i] > 0.0).collect();
    let m = rows.len();
    if m < n || design.iter().any(|v| !v.is_finite()) {
        return None;
    }
    let a = DMatrix::from_fn(m, n, |i, j| scale[rows[i]] * design[(rows[i], j)]);
    // Finite values whose products overflow (a hyperbolic basis of large ω·ν) make no rule;
    // nalgebra's SVD never ends on them.
    if !all_finite(&a) {
        return Some(Err(FitFailure::NonFinite));
    }
    let qr = a.qr();
    let r = qr.r();
    if !all_finite(&r) {
        return Some(Err(FitFailure::NonFinite));
    }
    Some(Ok(WeightedQr {
        rows,
        scale,
        q: qr.q(),
        r,
    }))
}

/// The condition number of `R` (that of the weighted design), by its singular values; None
/// where its rank is below full (the SVD of [`solve_fit`] decides), an error past
/// [`MAX_CONDITION`].
fn qr_condition(r: &DMatrix<f64>) -> Option<Result<f64, FitFailure>> {
    let Some(singular) = crate::svd::singular_values(r.clone()) else {
        return Some(Err(FitFailure::NonFinite));
    };
    let (smax, smin) = (singular.max(), singular.min());
    if smin.is_nan() || smin <= RANK_TOLERANCE * smax {
        return None;
    }
    let condition = smax / smin;
    if condition > MAX_CONDITION {
        return Some(Err(FitFailure::IllConditioned(condition)));
    }
    Some(Ok(condition))
}

/// The rule of [`solve_rule`], by Householder QR of `W^{1/2} V` where every weight is finite and
/// positive or zero: `W^{1/2} V = Q R` (the rows of zero weight left out) gives
/// `r = (Q R^{-T} v(x))ᵀ W^{1/2}`. Other weights (negative, infinite) and rank-deficient
/// designs go to [`solve_rule`].
///
/// For square and nearly square systems (a 4×4 tensor window fitting 16 functions) this keeps
/// the rule within rounding of the exact one where the SVD path can lose several digits.
pub fn solve_rule_qr(
    design: &DMatrix<f64>,
    weights: &[WeightValue],
    eval: &DVector<f64>,
) -> Result<FitRule, FitFailure> {
    if eval.len() != design.ncols() || eval.iter().any(|v| !v.is_finite()) {
        return solve_rule(design, weights, eval);
    }
    let f = match weighted_qr(design, weights) {
        None => return solve_rule(design, weights, eval),
        Some(f) => f?,
    };
    let condition = match qr_condition(&f.r) {
        None => return solve_rule(design, weights, eval),
        Some(c) => c?,
    };
    let Some(y) = f.r.transpose().solve_lower_triangular(eval) else {
        return solve_rule(design, weights, eval);
    };
    let qy = f.q * y;
    let mut weights = vec![0.0; f.scale.len()];
    for (&i, v) in f.rows.iter().zip(qy.iter()) {
        weights[i] = v * f.scale[i];
    }
    if weights.iter().any(|w| !w.is_finite()) {
        return Err(FitFailure::NonFinite);
    }
    Ok(FitRule {
        weights,
        condition,
        negative_weights: None,
        singular_weights: false,
    })
}

/// The coefficient map of [`solve_coefficients`], by the same QR as [`solve_rule_qr`]:
/// `coef = R^{-1} Qᵀ W^{1/2}` (the columns of zero weight zero), with the same fallback to the
/// SVD. A fraction of the SVD's cost, for the fits that are solved many times over (a robust
/// window is refitted at every reweighting).
///
/// The condition number is bounded first by `‖R‖_F ‖R^{-1}‖_F ≥ ‖R‖₂ ‖R^{-1}‖₂`, where
/// `‖R^{-1}‖_F = ‖R^{-1} Qᵀ‖_F` (the rows of `Qᵀ` are orthonormal) comes with the solution:
/// only a fit whose bound passes [`MAX_CONDITION`] takes the singular values of `R`.
pub fn solve_coefficients_qr(
    design: &DMatrix<f64>,
    weights: &[WeightValue],
) -> Result<DMatrix<f64>, FitFailure> {
    let f = match weighted_qr(design, weights) {
        None => return solve_coefficients(design, weights),
        Some(f) => f?,
    };
    let x = f.r.solve_upper_triangular(&f.q.transpose());
    let bound = x.as_ref().map_or(f64::INFINITY, |x| f.r.norm() * x.norm());
    if bound.is_nan() || bound > MAX_CONDITION {
        match qr_condition(&f.r) {
            None => return solve_coefficients(design, weights),
            Some(c) => c?,
        };
    }
    let Some(x) = x else {
        return solve_coefficients(design, weights);
    };
    let mut coef = DMatrix::zeros(design.ncols(), f.scale.len());
    for (k, &i) in f.rows.iter().enumerate() {
        coef.column_mut(i).axpy(f.scale[i], &x.column(k), 0.0);
    }
    if coef.iter().any(|c| !c.is_finite()) {
        return Err(FitFailure::NonFinite);
    }
    Ok(coef)
}

/// `2^⌊log₂ x⌋` for a positive finite `x` (for a subnormal `x`, the least normal power of
/// two): a scale that divides exactly, bringing `x` into `[1, 2)`.
pub(crate) fn power_of_two_floor(x: f64) -> f64 {
    f64::from_bits(x.to_bits() & 0x7ff0_0000_0000_0000).max(f64::MIN_POSITIVE)
}

/// Whether every entry of `m` is finite: what nalgebra's SVD and eigenvalue iterations need to
/// end (on an infinity or a NaN they run for ever).
pub(crate) fn all_finite(m: &DMatrix<f64>) -> bool {
    m.iter().all(|v| v.is_finite())
}

/// The coefficient map of the fit (see [`solve_fit`]).
pub fn solve_coefficients(
    design: &DMatrix<f64>,
    weights: &[WeightValue],
) -> Result<DMatrix<f64>, FitFailure> {
    solve_fit(design, weights).map(|s| s.coef)
}

/// Solves the fit for its coefficients as a linear map of the data.
pub fn solve_fit(
    design: &DMatrix<f64>,
    weights: &[WeightValue],
) -> Result<FitSolution, FitFailure> {
    let (m, n) = design.shape();
    debug_assert_eq!(weights.len(), m);
    if design.iter().any(|v| !v.is_finite()) {
        return Err(FitFailure::NonFinite);
    }
    // Strata: the highest singular order first, finite weights (order 0) last.
    let mut strata: Vec<(u32, Vec<(usize, f64)>)> = Vec::new();
    for (i, w) in weights.iter().enumerate() {
        let (order, value) = match *w {
            WeightValue::Finite(v) => (0, v),
            WeightValue::Singular { order, scale } => (order, scale),
        };
        if !value.is_finite() {
            return Err(FitFailure::NonFinite);
        }
        match strata.iter_mut().find(|s| s.0 == order) {
            Some(s) => s.1.push((i, value)),
            None => strata.push((order, vec![(i, value)])),
        }
    }
    strata.sort_by_key(|s| std::cmp::Reverse(s.0));

    let mut negative_weights = None;
    let singular_weights = strata.first().is_some_and(|s| s.0 > 0);

    // c = C f + N z: the coefficients fixed so far and the directions still free.
    let mut coef = DMatrix::<f64>::zeros(n, m);
    let mut free = DMatrix::<f64>::identity(n, n);
    let mut condition: f64 = 1.0;

    for (_, nodes) in &strata {
        if free.ncols() == 0 {
            break;
        }
        // Pad with zero rows so that the SVD has a full set of right singular vectors (the
        // null space is what the next stratum fits); zero rows change nothing else.
        let rows = nodes.len().max(free.ncols());
        // Row r of the stratum is node i_r scaled by s_r = |w|^{1/2}; the target is the sparse
        // T[r, i_r] = s_r (one entry per row, never formed densely: windows reach 65² nodes).
        let mut a = DMatrix::<f64>::zeros(rows, n);
        let mut signs = Vec::with_capacity(rows);
        for (r, &(i, w)) in nodes.iter().enumerate() {
            let s = w.abs().sqrt();
            for j in 0..n {
                a[(r, j)] = s * design[(i, j)];
            }
            signs.push(if w < 0.0 { -1.0 } else { 1.0 });
        }
        signs.resize(rows, 1.0);
        let b = &a * &free;
        if !all_finite(&b) {
            return Err(FitFailure::NonFinite);
        }
        let q = b.ncols();
        let Some(svd) = crate::svd::svd(b) else {
            return Err(FitFailure::NonFinite);
        };
        let (Some(u), Some(vt)) = (svd.u, svd.v_t) else {
            return Err(FitFailure::NonFinite);
        };
        let sigma = svd.singular_values;
        let sigma_max = sigma.iter().cloned().fold(0.0, f64::max);
        if sigma_max == 0.0 || !sigma_max.is_finite() {
            if !sigma_max.is_finite() {
                return Err(FitFailure::NonFinite);
            }
            continue; // all weights of this stratum are zero
        }
        // Order singular values descending (nalgebra does not promise an order).
        let mut order: Vec<usize> = (0..sigma.len()).collect();
        order.sort_by(|&x, &y| sigma[y].total_cmp(&sigma[x]));
        let rank = order
            .iter()
            .take_while(|&&k| sigma[k] > RANK_TOLERANCE * sigma_max)
            .count();
        let sigma_min = sigma[order[rank - 1]];
        condition = condition.max(sigma_max / sigma_min);

        let u_r = DMatrix::from_fn(rows, rank, |i, j| u[(i, order[j])]);
        let v_r = DMatrix::from_fn(q, rank, |i, j| vt[(order[j], i)]);
        let inv_sigma =
            DMatrix::from_diagonal(&DVector::from_fn(rank, |j, _| 1.0 / sigma[order[j]]));
        // S U_r: the rows of negative weights negated.
        let mut su = u_r.clone();
        for (r, s) in signs.iter().enumerate() {
            if *s < 0.0 {
                su.row_mut(r).neg_mut();
            }
        }
        // U_rᵀ S (T − A C), with the sparse T added entry by entry.
        let mut projected = -((su.transpose() * &a) * &coef);
        for (r, &(i, w)) in nodes.iter().enumerate() {
            let s = w.abs().sqrt();
            for j in 0..rank {
                projected[(j, i)] += su[(r, j)] * s;
            }
        }
        let rhs = if signs.iter().any(|s| *s < 0.0) {
            let mmat = u_r.transpose() * su;
            let Some(singular) = crate::svd::singular_values(mmat.clone()) else {
                return Err(FitFailure::NonFinite);
            };
            let (mmax, mmin) = (singular.max(), singular.min());
            if mmin.is_nan() || mmin <= RANK_TOLERANCE * mmax {
                return Err(FitFailure::IndefiniteSingular);
            }
            condition *= mmax / mmin;
            negative_weights = Some(Stationary::of_eigenvalues(
                &mmat.clone().symmetric_eigenvalues(),
            ));
            match mmat.lu().solve(&projected) {
                Some(x) => x,
                None => return Err(FitFailure::IndefiniteSingular),
            }
        } else {
            projected
        };
        let z = &v_r * (inv_sigma * rhs);
        coef += &free * z;
        // The free directions left: right singular vectors beyond the rank.
        let remaining: Vec<usize> = order[rank..].to_vec();
        free = if remaining.is_empty() {
            DMatrix::zeros(n, 0)
        } else {
            let null = DMatrix::from_fn(q, remaining.len(), |i, j| vt[(remaining[j], i)]);
            &free * null
        };
    }

    if free.ncols() > 0 {
        let weighted = weights
            .iter()
            .filter(|w| !matches!(w, WeightValue::Finite(v) if *v == 0.0))
            .count();
        return Err(FitFailure::RankDeficient {
            rank: n - free.ncols(),
            needed: n,
            weighted,
            nodes: m,
        });
    }
    if condition.is_nan() || condition > MAX_CONDITION {
        return Err(FitFailure::IllConditioned(condition));
    }
    if coef.iter().any(|c| !c.is_finite()) {
        return Err(FitFailure::NonFinite);
    }
    Ok(FitSolution {
        coef,
        condition,
        negative_weights,
        singular_weights,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    fn line_design(nodes: &[f64]) -> DMatrix<f64> {
        DMatrix::from_fn(nodes.len(), 2, |i, j| nodes[i].powi(j as i32))
    }

    /// Finite basis values whose weighted products overflow (cosh(ων)² past f64 for the
    /// hyperbolic basis with ω = 19, ν = 20) are refused at once: the SVD of the overflowed
    /// matrix never ended (the command line and Python hung, uninterruptibly).
    #[test]
    fn fits_that_overflow_are_refused_not_run_for_ever() {
        let big = 1e200;
        let v = DMatrix::from_row_slice(3, 2, &[1.0, big, 1.0, 0.0, 1.0, -big]);
        let eval = DVector::from_vec(vec![1.0, 0.0]);
        for w in [1.0, 1e250] {
            let weights = vec![WeightValue::Finite(w); 3];
            assert_eq!(
                solve_rule_qr(&v, &weights, &eval).err(),
                Some(FitFailure::NonFinite),
                "{w}"
            );
        }
        let params = crate::SchemeParams {
            basis: crate::Basis::Hyperbolic { omega: 19.0 },
            ..crate::SchemeParams::default().with_nu(20)
        };
        let e = crate::Scheme::new(params).err().map(|e| e.to_string());
        assert!(
            e.as_deref().is_some_and(|e| e.contains("not finite")),
            "{e:?}"
        );
    }

    #[test]
    fn uniform_line_fit_matches_closed_form() {
        // LS line through (-1, 0, 1) evaluated at 1/4: weights 1/3 + λ/8 (closed form).
        let v = line_design(&[-1.0, 0.0, 1.0]);
        let w = vec![WeightValue::Finite(1.0); 3];
        let r = solve_rule(&v, &w, &DVector::from_vec(vec![1.0, 0.25])).expect("fit");
        let expect = [1.0 / 3.0 - 1.0 / 8.0, 1.0 / 3.0, 1.0 / 3.0 + 1.0 / 8.0];
        for (a, b) in r.weights.iter().zip(expect) {
            assert_relative_eq!(*a, b, epsilon = 1e-14);
        }
    }

    /// The QR coefficient map is the weighted least squares line's closed form: with weights
    /// `w` at nodes `x`, `c₁ = Σ w (x − x̄) f / Σ w (x − x̄)²` and `c₀ = x̄_f − c₁ x̄` (`x̄` the
    /// weighted means); a node of zero weight gets a zero column, and weights that leave one
    /// node fall to the SVD path's rank deficiency.
    #[test]
    fn qr_coefficients_are_the_weighted_line_fit() {
        let x = [-2.0, -0.5, 0.0, 1.0, 3.0];
        let v = line_design(&x);
        let w = [0.5, 2.0, 0.0, 1.0, 0.25];
        let weights: Vec<WeightValue> = w.iter().map(|&v| WeightValue::Finite(v)).collect();
        let coef = solve_coefficients_qr(&v, &weights).expect("fit");
        let total: f64 = w.iter().sum();
        let mean = x.iter().zip(&w).map(|(x, w)| x * w).sum::<f64>() / total;
        let spread: f64 = x.iter().zip(&w).map(|(x, w)| w * (x - mean).powi(2)).sum();
        for l in 0..x.len() {
            let slope = w[l] * (x[l] - mean) / spread;
            let intercept = w[l] / total - slope * mean;
            assert_relative_eq!(coef[(1, l)], slope, epsilon = 1e-14);
            assert_relative_eq!(coef[(0, l)], intercept, epsilon = 1e-14);
        }
        assert_eq!([coef[(0, 2)], coef[(1, 2)]], [0.0, 0.0]);
        let one = [0.0, 0.0, 1.0, 0.0, 0.0].map(WeightValue::Finite);
        assert!(matches!(
            solve_coefficients_qr(&v, &one),
            Err(FitFailure::RankDeficient {
                rank: 1,
                needed: 2,
                ..
            })
        ));
        // Near-parallel columns `1` and `1 + εx` (condition about 1.8/ε on these nodes): fine,
        // ill-conditioned past MAX_CONDITION, and below the rank tolerance, as the SVD finds.
        let nodes = [-1.0, 0.0, 1.0, 2.0];
        let ones = vec![WeightValue::Finite(1.0); nodes.len()];
        for (eps, expect) in [(1e-3, "ok"), (3.6e-12, "ill"), (1e-14, "rank")] {
            let v = DMatrix::from_fn(4, 2, |i, j| if j == 0 { 1.0 } else { 1.0 + eps * nodes[i] });
            let kind = |r: &Result<DMatrix<f64>, FitFailure>| match r {
                Ok(_) => "ok",
                Err(FitFailure::IllConditioned(c)) if *c > MAX_CONDITION => "ill",
                Err(FitFailure::RankDeficient { .. }) => "rank",
                Err(_) => "other",
            };
            let (qr, svd) = (
                solve_coefficients_qr(&v, &ones),
                solve_coefficients(&v, &ones),
            );
            assert_eq!((kind(&qr), kind(&svd)), (expect, expect), "ε {eps}");
            if let (Ok(a), Ok(b)) = (qr, svd) {
                assert_relative_eq!(a, b, max_relative = 1e-9);
            }
        }
        // Negative weights take the SVD path, and agree with it.
        let signed = [1.0, -0.25, 1.0, 1.0, 1.0].map(WeightValue::Finite);
        assert_eq!(
            solve_coefficients_qr(&v, &signed),
            solve_coefficients(&v, &signed)
        );
    }

    #[test]
    fn infinite_weight_interpolates_its_node() {
        let v = line_design(&[-1.0, 0.0, 1.0]);
        let w = vec![
            WeightValue::Finite(1.0),
            WeightValue::Singular {
                order: 1,
                scale: 1.0,
            },
            WeightValue::Finite(1.0),
        ];
        let r = solve_rule(&v, &w, &DVector::from_vec(vec![1.0, 0.0])).expect("fit");
        assert_relative_eq!(r.weights[1], 1.0, epsilon = 1e-14);
        assert!(r.weights[0].abs() < 1e-14 && r.weights[2].abs() < 1e-14);
        assert!(r.singular_weights);
    }

    #[test]
    fn large_finite_weight_tends_to_the_limit() {
        let v = line_design(&[-1.0, 0.0, 1.0, 2.0]);
        let eval = DVector::from_vec(vec![1.0, 0.5]);
        let limit = solve_rule(
            &v,
            &[
                WeightValue::Finite(1.0),
                WeightValue::Singular {
                    order: 1,
                    scale: 1.0,
                },
                WeightValue::Finite(2.0),
                WeightValue::Finite(0.5),
            ],
            &eval,
        )
        .expect("limit");
        let near = solve_rule(
            &v,
            &[
                WeightValue::Finite(1.0),
                WeightValue::Finite(1e9),
                WeightValue::Finite(2.0),
                WeightValue::Finite(0.5),
            ],
            &eval,
        )
        .expect("near");
        for (a, b) in limit.weights.iter().zip(&near.weights) {
            assert!((a - b).abs() < 1e-7, "{a} vs {b}");
        }
    }

    #[test]
    fn too_many_zero_weights_is_rank_deficient() {
        let v = line_design(&[-1.0, 0.0, 1.0]);
        let w = vec![
            WeightValue::Finite(0.0),
            WeightValue::Finite(1.0),
            WeightValue::Finite(0.0),
        ];
        let r = solve_rule(&v, &w, &DVector::from_vec(vec![1.0, 0.0]));
        assert!(matches!(r, Err(FitFailure::RankDeficient { .. })));
    }

    #[test]
    fn negative_weights_solve_the_stationary_equations() {
        // Compare with the normal equations solved directly (fine for this tiny, exact test).
        let nodes = [-2.0, -1.0, 0.0, 1.0, 2.0];
        let v = line_design(&nodes);
        let wv = [-0.3, 0.8, 1.0, 0.9, -0.2];
        let w: Vec<WeightValue> = wv.iter().map(|&x| WeightValue::Finite(x)).collect();
        let eval = DVector::from_vec(vec![1.0, 0.25]);
        let r = solve_rule(&v, &w, &eval).expect("fit");
        let wm = DMatrix::from_diagonal(&DVector::from_row_slice(&wv));
        let g = v.transpose() * &wm * &v;
        let direct = eval.transpose() * g.try_inverse().expect("inverse") * v.transpose() * wm;
        for (a, b) in r.weights.iter().zip(direct.iter()) {
            assert_relative_eq!(*a, *b, epsilon = 1e-12);
        }
        // Σw = 2.2, Σwx = 0.3, Σwx² = −0.3: VᵀWV has determinant −0.75, a saddle.
        assert_eq!(r.negative_weights, Some(Stationary::Saddle));
    }

    #[test]
    fn negative_weights_are_named_by_the_signs_of_the_normal_matrix() {
        // Symmetric weights on −2…2 make VᵀWV = diag(Σw, Σwx²) for a line.
        let v = line_design(&[-2.0, -1.0, 0.0, 1.0, 2.0]);
        let eval = DVector::from_vec(vec![1.0, 0.25]);
        for (wv, kind) in [
            // Σw = 2.8, Σwx² = 1.2.
            ([-0.1, 1.0, 1.0, 1.0, -0.1], Stationary::Minimum),
            // Σw = 0.8, Σwx² = −3.6.
            ([-0.5, 0.1, 1.6, 0.1, -0.5], Stationary::Saddle),
            // Σw = −1.7, Σwx² = −7.8.
            ([-1.0, 0.1, 0.1, 0.1, -1.0], Stationary::Maximum),
        ] {
            let w: Vec<WeightValue> = wv.iter().map(|&x| WeightValue::Finite(x)).collect();
            let r = solve_rule(&v, &w, &eval).expect("fit");
            assert_eq!(r.negative_weights, Some(kind), "{wv:?}");
        }
        let positive = [WeightValue::Finite(1.0); 5];
        let r = solve_rule(&v, &positive, &eval).expect("fit");
        assert_eq!(r.negative_weights, None);
    }
}
