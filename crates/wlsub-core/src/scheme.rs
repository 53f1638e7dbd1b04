//! How a curve rule is made, and the scheme that caches its rules per level.
//!
//! For rule `α` of a `b`-ary scheme, fit the basis (polynomials of degree `p`, (2.1)) to the
//! window's control points by minimising `Σ w_λ (f_λ - Σ_j c_j φ_j(λ))²` (2.2) with
//! `w_λ = w(|x_α - λ|)`, the weight centred at the evaluation point `x_α` (NOTES.md), and evaluate
//! the fit at `x_α`. The result is linear in the data: a row of weights `r_α[λ]`, the rule.
//! The rules together make the mask `a_{α - bλ} = r_α[λ]` (see [`Mask`]).

use std::collections::HashMap;
use std::fmt;
use std::sync::{Arc, Mutex};

use nalgebra::{DMatrix, DVector};
use num_traits::Zero as _;
use serde::{Deserialize, Serialize};

use crate::basis::Basis;
use crate::ends::Ends;
use crate::error::SchemeError;
use crate::exact::{self, Rational};
use crate::fit::{self, FitFailure, FitRule, Stationary};
use crate::mask::{ExactMask, Mask};
use crate::robust::{Robust, RobustStats};
use crate::weight::{Weight, WeightValue};
use crate::window::{Window, WindowKind, validate_arity};

/// Everything that defines a curve scheme. The CLI and the studio build the same struct. A key
/// it does not know (a misspelt `"nuu"`) is refused rather than left for the default.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SchemeParams {
    /// The weight function (default uniform: least squares).
    pub weight: Weight,
    /// Odd (`2ν+1` points, default) or even (`2ν`) window.
    pub window: WindowKind,
    /// The half width ν ≥ 1 (default 1).
    pub nu: usize,
    /// The arity `b ≥ 2` (default 2).
    pub arity: usize,
    /// The fitting space (default polynomials of degree 1).
    pub basis: Basis,
    /// Outlier-robust refitting (default none).
    pub robust: Robust,
    /// How many levels, from the first, use the robust fit (default 1).
    pub robust_levels: u32,
    /// How an open curve ends (default extrapolated; [`crate::ends`]).
    pub ends: Ends,
}

impl Default for SchemeParams {
    fn default() -> Self {
        SchemeParams {
            weight: Weight::Uniform,
            window: WindowKind::Odd,
            nu: 1,
            arity: 2,
            basis: Basis::default(),
            robust: Robust::None,
            robust_levels: 1,
            ends: Ends::Extrapolate,
        }
    }
}

impl SchemeParams {
    /// With weight `w`.
    pub fn with_weight(mut self, w: Weight) -> Self {
        self.weight = w;
        self
    }
    /// With half width `nu`.
    pub const fn with_nu(mut self, nu: usize) -> Self {
        self.nu = nu;
        self
    }
    /// With arity `b`.
    pub const fn with_arity(mut self, b: usize) -> Self {
        self.arity = b;
        self
    }
    /// With polynomial degree `p`.
    pub const fn with_degree(mut self, p: usize) -> Self {
        self.basis = Basis::Polynomial { degree: p };
        self
    }
    /// With basis `basis`.
    pub const fn with_basis(mut self, basis: Basis) -> Self {
        self.basis = basis;
        self
    }
    /// With window kind `kind`.
    pub const fn with_window(mut self, kind: WindowKind) -> Self {
        self.window = kind;
        self
    }
    /// With end condition `ends`.
    pub const fn with_ends(mut self, ends: Ends) -> Self {
        self.ends = ends;
        self
    }
    /// With robust mode `robust`.
    pub const fn with_robust(mut self, robust: Robust) -> Self {
        self.robust = robust;
        self
    }

    /// The window.
    pub fn window(&self) -> Result<Window, SchemeError> {
        Window::new(self.window, self.nu)
    }

    /// Whether the rules change with the level.
    pub fn is_non_stationary(&self) -> bool {
        self.weight.depends_on_level() || self.basis.depends_on_level()
    }

    /// Checks every parameter and their combination, with a message a user can act on.
    pub fn validate(&self) -> Result<Window, SchemeError> {
        validate_arity(self.arity)?;
        let window = self.window()?;
        self.weight.validate()?;
        self.basis.validate()?;
        let needed = self.basis.dimension();
        if needed > window.len() {
            return Err(SchemeError::DegreeTooHigh {
                basis: self.basis.describe(),
                needed,
                window: window.to_string(),
                have: window.len(),
            });
        }
        Ok(window)
    }

    /// A one-line description: "LS, ν = 1, b = 2, degree 1, odd window".
    pub fn describe(&self) -> String {
        format!(
            "{}, {} window, ν = {}, b = {}, {}{}{}",
            self.weight,
            match self.window {
                WindowKind::Odd => "odd",
                WindowKind::Even => "even",
            },
            self.nu,
            self.arity,
            self.basis.describe(),
            match self.robust {
                Robust::None => String::new(),
                r => format!(", robust {r}"),
            },
            match self.ends {
                Ends::Extrapolate => String::new(),
                e => format!(", {e} ends"),
            }
        )
    }
}

/// Something a user should know about a rule.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Warning {
    /// Some weights are negative (the cosine weight at coarse levels): the fit solves the
    /// stationary equations of (2.2), which make its minimum, a saddle point or its maximum.
    NegativeWeights {
        /// The level.
        level: u32,
        /// What the rule is to the weighted residual.
        fit: Stationary,
    },
    /// Some weights of an end rule of an open curve are negative (a cosine weight reaching
    /// past its first zero in a shifted or constrained end window).
    NegativeEndWeights {
        /// The level.
        level: u32,
        /// What the end rule is to its weighted residual.
        fit: Stationary,
    },
    /// The evaluation point is a node with infinite weight: the fit interpolates it.
    Interpolates {
        /// The level.
        level: u32,
    },
    /// The fit is badly conditioned; its rules lose digits.
    Conditioning {
        /// The level.
        level: u32,
        /// The condition number.
        condition: f64,
    },
    /// The weights are rational, but the exact fractions would be too large to compute
    /// ([`crate::exact::ExactSkip::TooLarge`]): the rules are the float ones.
    ExactSkipped {
        /// The level.
        level: u32,
    },
    /// A rule weighs the points far more than 1: `Σ c²` (what it multiplies the variance of
    /// independent noise by) exceeds [`NOISE_WARN`], as for a basis nearly degenerate on the
    /// window (`trig:ω` with `ω` near π on 3 points).
    NoiseAmplified {
        /// The level.
        level: u32,
        /// The largest `Σ c²` of the level's rules.
        factor: f64,
    },
}

/// Rules whose `Σ c²` exceeds this are warned of ([`Warning::NoiseAmplified`]): least squares
/// rules have `Σ c² ≤ 1`, interpolating ones of high degree a few.
pub const NOISE_WARN: f64 = 100.0;

impl fmt::Display for Warning {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Warning::NegativeWeights { level, fit } => match fit {
                Stationary::Minimum => write!(
                    f,
                    "level {level}: some weights are negative; the weighted residual still has a unique minimum (VᵀWV is positive definite), which the rule gives"
                ),
                Stationary::Saddle => write!(
                    f,
                    "level {level}: some weights are negative; the rule is a saddle point of the weighted residual (VᵀWV is indefinite), not a least squares minimum"
                ),
                Stationary::Maximum => write!(
                    f,
                    "level {level}: some weights are negative; the rule is the maximum of the weighted residual (VᵀWV is negative definite), not a least squares minimum"
                ),
            },
            Warning::NegativeEndWeights { level, fit } => match fit {
                Stationary::Minimum => write!(
                    f,
                    "level {level}: some weights of the open curve's end rules are negative; their weighted residual still has a unique minimum, but the end rules can weigh the points far more than 1 and the curve may overshoot near its ends (other ends can avoid it)"
                ),
                Stationary::Saddle | Stationary::Maximum => write!(
                    f,
                    "level {level}: some weights of the open curve's end rules are negative; an end rule is a {} of its weighted residual, not a least squares fit, and the curve may overshoot near its ends (other ends can avoid it)",
                    if *fit == Stationary::Saddle {
                        "saddle point"
                    } else {
                        "maximum"
                    }
                ),
            },
            Warning::Interpolates { level } => write!(
                f,
                "level {level}: an evaluation point is a node with infinite weight; the rule interpolates it (the limit of the weights)"
            ),
            Warning::Conditioning { level, condition } => write!(
                f,
                "level {level}: the fit is badly conditioned (condition number {condition:.2e}); the rules may lose digits"
            ),
            Warning::ExactSkipped { level } => write!(
                f,
                "level {level}: exact fractions were skipped (the window and degree make them too large to compute quickly); the rules are the floating-point ones"
            ),
            Warning::NoiseAmplified { level, factor } => write!(
                f,
                "level {level}: the rules weigh the points far more than 1 (Σc² up to {factor:.2e}), so noise in the data grows that many times in variance; a wider window, a lower degree or another basis avoids it"
            ),
        }
    }
}

/// One refinement rule: the weights of the window's control points for one new point.
#[derive(Clone, Debug, PartialEq)]
pub struct Rule {
    /// The evaluation point `x` relative to the window's node 0.
    pub offset: f64,
    /// `weights[l]` multiplies the control point at node `window[l]`.
    pub weights: Vec<f64>,
    /// The same in exact fractions, where the weights are rational.
    pub exact: Option<Vec<Rational>>,
    /// The condition number of the fit.
    pub condition: f64,
}

impl Rule {
    /// The rule as the paper writes it: `1/16 (5, 10, 1)`, or decimals.
    pub fn paper_notation(&self) -> String {
        match &self.exact {
            Some(e) => exact::format_common(e),
            None => format!(
                "({})",
                self.weights
                    .iter()
                    .map(|w| format!("{w:.10}"))
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
        }
    }
}

/// The `b` rules of one level.
#[derive(Clone, Debug, PartialEq)]
pub struct CurveRules {
    /// The level `k` these rules refine from.
    pub level: u32,
    /// The arity `b`.
    pub arity: usize,
    /// The window.
    pub window: Window,
    /// The nodes `λ` of the window, ascending.
    pub nodes: Vec<i64>,
    /// Rule `α` makes the new points `b i + α`; ascending offsets.
    pub rules: Vec<Rule>,
    /// The b-ary mask assembled from the rules.
    pub mask: Mask,
    /// What a user should know.
    pub warnings: Vec<Warning>,
}

impl CurveRules {
    /// The rule weights as plain rows, `rows()[α][l]`.
    pub fn rows(&self) -> Vec<Vec<f64>> {
        self.rules.iter().map(|r| r.weights.clone()).collect()
    }

    /// The mask in exact fractions, over the same indices as [`CurveRules::mask`], if every
    /// rule has its exact form.
    pub fn exact_mask(&self) -> Option<ExactMask> {
        let b = self.arity as i64;
        let mut coeffs = vec![Rational::zero(); self.mask.coeffs.len()];
        for (alpha, rule) in self.rules.iter().enumerate() {
            let weights = rule.exact.as_ref()?;
            for (&lambda, w) in self.nodes.iter().zip(weights) {
                let j = usize::try_from(alpha as i64 - b * lambda - self.mask.start).ok()?;
                *coeffs.get_mut(j)? += w;
            }
        }
        Some(ExactMask {
            arity: self.arity,
            start: self.mask.start,
            coeffs,
        })
    }
}

/// Builds the fit of a window at evaluation point `x` (relative to node 0): the design matrix,
/// the weights and the basis at `x`.
pub(crate) fn curve_fit_problem(
    params: &SchemeParams,
    basis: &Basis,
    window: &Window,
    x: f64,
    level: u32,
) -> (DMatrix<f64>, Vec<WeightValue>, DVector<f64>) {
    let nodes = window.nodes();
    let c = window.centre();
    let h = 0.5 * (window.len() as f64 - 1.0);
    let n = basis.dimension();
    let mut row = Vec::with_capacity(n);
    let mut design = DMatrix::zeros(nodes.len(), n);
    for (i, &l) in nodes.iter().enumerate() {
        basis.eval_into(l as f64 - c, h, level, params.arity, &mut row);
        for (j, v) in row.iter().enumerate() {
            design[(i, j)] = *v;
        }
    }
    let weights = nodes
        .iter()
        .map(|&l| params.weight.value(x - l as f64, level))
        .collect();
    basis.eval_into(x - c, h, level, params.arity, &mut row);
    (design, weights, DVector::from_vec(row.clone()))
}

/// Turns a fit failure into an error that names the parameters.
pub(crate) fn fit_error(failure: FitFailure, context: String) -> SchemeError {
    match failure {
        FitFailure::RankDeficient {
            rank,
            needed,
            weighted,
            nodes,
        } => SchemeError::SingularFit {
            context,
            reason: if weighted < needed {
                let functions = if needed == 1 {
                    "the 1 basis function needs".to_owned()
                } else {
                    format!("the {needed} basis functions need")
                };
                format!(
                    "only {weighted} of the window's {nodes} points have a nonzero weight (as f64), fewer \
                     than {functions} (widen the weight, or lower the degree)"
                )
            } else {
                format!(
                    "the window's points determine only {rank} of the {needed} basis \
                     functions: the basis is degenerate on them (such as a trigonometric ω \
                     near π) or the weights so uneven that the points are \
                     numerically dependent"
                )
            },
        },
        FitFailure::IndefiniteSingular => SchemeError::SingularFit {
            context,
            reason: "negative weights cancel, so the normal matrix is singular".to_owned(),
        },
        FitFailure::IllConditioned(condition) => SchemeError::IllConditioned { context, condition },
        FitFailure::NonFinite => SchemeError::SingularFit {
            context,
            reason: "a weight or basis value, or a product of them in the fit, is not finite \
                     (past the range of f64: a hyperbolic basis of this large ω·ν, or weights \
                     this extreme)"
                .to_owned(),
        },
    }
}

fn context(params: &SchemeParams, level: u32, x: f64) -> String {
    format!("{} at level {level}, x = {x}", params.describe())
}

/// The rule of `params` at level `level` evaluating at `x` (relative to node 0 of the window),
/// with its exact form when `exact` and the weights are rational.
pub fn curve_rule(
    params: &SchemeParams,
    level: u32,
    x: f64,
    exact_x: Option<Rational>,
    warnings: &mut Vec<Warning>,
) -> Result<Rule, SchemeError> {
    let window = params.validate()?;
    let basis = params.basis.resolve(None)?;
    let (design, weights, eval) = curve_fit_problem(params, &basis, &window, x, level);
    let FitRule {
        weights: rule,
        condition,
        negative_weights,
        singular_weights,
    } = fit::solve_rule_qr(&design, &weights, &eval)
        .map_err(|f| fit_error(f, context(params, level, x)))?;
    let mut push = |w: Warning| {
        if !warnings.contains(&w) {
            warnings.push(w);
        }
    };
    if let Some(fit) = negative_weights {
        push(Warning::NegativeWeights { level, fit });
    }
    if singular_weights {
        push(Warning::Interpolates { level });
    }
    if condition > fit::WARN_CONDITION {
        push(Warning::Conditioning { level, condition });
    }
    let skipped = Warning::ExactSkipped { level };
    let exact_x = exact_x.filter(|_| !warnings.contains(&skipped));
    let exact = match (exact_x, params.weight.rational_power(), basis.degree()) {
        (Some(xr), Some(power), Some(degree)) => {
            let nodes: Vec<Vec<Rational>> = window
                .nodes()
                .iter()
                .map(|&l| vec![exact::ratio(l, 1)])
                .collect();
            let exps: Vec<Vec<u32>> = (0..=degree as u32).map(|d| vec![d]).collect();
            exact::exact_rule_within(
                &nodes,
                std::slice::from_ref(&xr),
                &exps,
                power,
                &exact::univariate_weight(&xr, power),
                exact::MAX_COST / params.arity.max(1) as u64,
            )
            .map_err(|skip| {
                if skip == exact::ExactSkip::TooLarge && !warnings.contains(&skipped) {
                    warnings.push(skipped);
                }
            })
            .ok()
        }
        _ => None,
    };
    // Where the exact rule is known, its correctly rounded values are the best f64 rule.
    let weights = match &exact {
        Some(e) => e.iter().map(exact::to_f64).collect(),
        None => rule,
    };
    Ok(Rule {
        offset: x,
        weights,
        exact,
        condition,
    })
}

/// The `b` rules of `params` at level `level` (exact fractions included where rational).
pub fn curve_rules(params: &SchemeParams, level: u32) -> Result<CurveRules, SchemeError> {
    let window = params.validate()?;
    let level = if params.is_non_stationary() { level } else { 0 };
    let mut warnings = Vec::new();
    let mut rules = Vec::with_capacity(params.arity);
    for alpha in 0..params.arity {
        let x = window.offset(params.arity, alpha);
        let (num, den) = window.offset_fraction(params.arity, alpha);
        rules.push(curve_rule(
            params,
            level,
            x,
            Some(exact::ratio(num, den)),
            &mut warnings,
        )?);
    }
    let nodes = window.nodes();
    let rows: Vec<Vec<f64>> = rules.iter().map(|r| r.weights.clone()).collect();
    let factor = rows
        .iter()
        .map(|w| w.iter().map(|c| c * c).sum::<f64>())
        .fold(0.0, f64::max);
    if factor > NOISE_WARN {
        warnings.push(Warning::NoiseAmplified { level, factor });
    }
    let mask = Mask::from_rules(params.arity, &nodes, &rows);
    Ok(CurveRules {
        level,
        arity: params.arity,
        window,
        nodes,
        rules,
        mask,
        warnings,
    })
}

/// A scheme: its parameters and the rules of every level it has been asked for, computed once.
/// Open curves also need rules whose window is shifted inward at the ends; those are cached too.
#[derive(Debug)]
pub struct Scheme {
    params: SchemeParams,
    window: Window,
    levels: Mutex<HashMap<u32, Arc<CurveRules>>>,
    shifted: Mutex<HashMap<(u32, usize, i64), Arc<Rule>>>,
    robust_stats: Arc<RobustStats>,
}

impl Clone for Scheme {
    fn clone(&self) -> Self {
        Scheme {
            params: self.params.clone(),
            window: self.window,
            levels: Mutex::new(HashMap::new()),
            shifted: Mutex::new(HashMap::new()),
            robust_stats: Arc::default(),
        }
    }
}

impl Scheme {
    /// A scheme; fails with the reason if the parameters do not make one.
    pub fn new(params: SchemeParams) -> Result<Self, SchemeError> {
        let window = params.validate()?;
        let scheme = Scheme {
            params,
            window,
            levels: Mutex::new(HashMap::new()),
            shifted: Mutex::new(HashMap::new()),
            robust_stats: Arc::default(),
        };
        // Fail now, not in the middle of a refinement, if level 0 has no rules (`trig:auto`
        // is resolved per polygon, so it is checked then).
        if scheme.params.basis != Basis::TrigAuto {
            scheme.rules(0)?;
        }
        Ok(scheme)
    }

    /// The same scheme with basis `basis` (`trig:auto` resolved for a polygon); it counts its
    /// robust fallbacks with this one.
    pub fn with_resolved_basis(&self, basis: Basis) -> Result<Scheme, SchemeError> {
        let mut scheme = Scheme::new(SchemeParams {
            basis,
            ..self.params.clone()
        })?;
        scheme.robust_stats = self.robust_stats.clone();
        Ok(scheme)
    }

    /// The robust windows this scheme has refined and how many fell back
    /// ([`crate::robust`]); [`RobustStats::take`] reads and resets them.
    pub fn robust_stats(&self) -> Arc<RobustStats> {
        self.robust_stats.clone()
    }

    /// The parameters.
    pub fn params(&self) -> &SchemeParams {
        &self.params
    }

    /// The window.
    pub fn window(&self) -> Window {
        self.window
    }

    /// The arity `b`.
    pub fn arity(&self) -> usize {
        self.params.arity
    }

    fn level_key(&self, level: u32) -> u32 {
        if self.params.is_non_stationary() {
            level
        } else {
            0
        }
    }

    /// The rules at level `level` (computed on first use).
    pub fn rules(&self, level: u32) -> Result<Arc<CurveRules>, SchemeError> {
        let key = self.level_key(level);
        if let Some(r) = lock(&self.levels).get(&key) {
            return Ok(r.clone());
        }
        let rules = Arc::new(curve_rules(&self.params, key)?);
        lock(&self.levels).insert(key, rules.clone());
        Ok(rules)
    }

    /// The rule of new point `α` when the window is shifted `shift` nodes away from the point
    /// (at the ends of an open curve): it evaluates the fit at `x_α + shift`.
    pub fn shifted_rule(
        &self,
        level: u32,
        alpha: usize,
        shift: i64,
    ) -> Result<Arc<Rule>, SchemeError> {
        if shift == 0 {
            let rules = self.rules(level)?;
            return Ok(Arc::new(rules.rules[alpha].clone()));
        }
        let key = (self.level_key(level), alpha, shift);
        if let Some(r) = lock(&self.shifted).get(&key) {
            return Ok(r.clone());
        }
        let x = self.window.offset(self.params.arity, alpha) + shift as f64;
        let mut warnings = Vec::new();
        let rule = Arc::new(curve_rule(&self.params, key.0, x, None, &mut warnings)?);
        lock(&self.shifted).insert(key, rule.clone());
        Ok(rule)
    }
}

/// Locks a cache; a panic elsewhere cannot leave it inconsistent (entries are whole values).
pub(crate) fn lock<T>(m: &Mutex<T>) -> std::sync::MutexGuard<'_, T> {
    m.lock().unwrap_or_else(|e| e.into_inner())
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn default_is_the_ls_three_point_scheme() {
        // Dyn et al.'s S3: (11, 8, 5)/24 and (5, 8, 11)/24 ... as rule 0 at x = -1/4.
        let r = curve_rules(&SchemeParams::default(), 0).expect("rules");
        let e: Vec<String> = r.rules.iter().map(|r| r.paper_notation()).collect();
        assert_eq!(e, vec!["1/24 (11, 8, 5)", "1/24 (5, 8, 11)"]);
        assert_eq!(r.mask.coeffs.len(), 6);
    }

    #[test]
    fn chaikin_is_the_even_linear_case() {
        let p = SchemeParams::default().with_window(WindowKind::Even);
        let r = curve_rules(&p, 0).expect("rules");
        assert_relative_eq!(r.rules[0].weights[0], 0.75, epsilon = 1e-15);
        assert_relative_eq!(r.rules[0].weights[1], 0.25, epsilon = 1e-15);
    }

    #[test]
    fn inverse_power_nine_rules_are_exact() {
        // w = 1/|x - λ|^9 on the nodes -1, 0, 1, line fit: the normal equations solved in
        // exact fractions (Python's `fractions`) give these rules at x = -1/4 and 1/4.
        let p = SchemeParams::default().with_weight(Weight::Inverse { power: 9.0 });
        let r = curve_rules(&p, 0).expect("rules");
        let expect = [
            exact::ratio(651045, 2630416),
            exact::ratio(992965, 1315208),
            exact::ratio(-6559, 2630416),
        ];
        assert_eq!(r.rules[0].exact.as_deref(), Some(&expect[..]));
        let mirrored: Vec<Rational> = expect.iter().rev().cloned().collect();
        assert_eq!(r.rules[1].exact.as_deref(), Some(&mirrored[..]));
        assert!(r.warnings.is_empty(), "{:?}", r.warnings);
        let weights: Vec<f64> = expect.iter().map(exact::to_f64).collect();
        assert_eq!(r.rules[0].weights, weights);
        assert_eq!(
            r.rules[0].paper_notation(),
            "1/2630416 (651045, 1985930, -6559)"
        );
    }

    proptest::proptest! {
        #![proptest_config(proptest::prelude::ProptestConfig::with_cases(24))]

        /// A rule of a rational weight (uniform, or 1/d^k for a whole k the weight accepts)
        /// has its exact fractions, or its level warns that they were skipped.
        #[test]
        fn rational_rules_are_exact_or_say_why_not(
            power in 0_u32..=16,
            nu in 1_usize..=12,
            degree in 0_usize..=16,
            arity in 2_usize..=4,
            even in proptest::bool::ANY,
        ) {
            let kind = if even { WindowKind::Even } else { WindowKind::Odd };
            let weight = if power == 0 {
                Weight::Uniform
            } else {
                Weight::Inverse { power: f64::from(power) }
            };
            let p = SchemeParams::default()
                .with_weight(weight)
                .with_nu(nu)
                .with_degree(degree)
                .with_arity(arity)
                .with_window(kind);
            // Windows too small for the degree, or fits too badly conditioned, make no rules.
            let Ok(r) = curve_rules(&p, 0) else {
                return Ok(());
            };
            let skipped = r.warnings.contains(&Warning::ExactSkipped { level: 0 });
            for rule in &r.rules {
                proptest::prop_assert!(rule.exact.is_some() || skipped, "{:?}", p);
            }
            proptest::prop_assert_eq!(r.exact_mask().is_some(), r.rules.iter().all(|x| x.exact.is_some()));
        }
    }

    #[test]
    fn every_whole_inverse_power_is_rational() {
        for k in 0..=16_u32 {
            let w = Weight::Inverse {
                power: f64::from(k),
            };
            assert_eq!(w.rational_power(), Some(k));
            let r = curve_rules(&SchemeParams::default().with_weight(w), 0).expect("rules");
            assert!(r.exact_mask().is_some() && r.warnings.is_empty(), "1/d^{k}");
        }
        assert_eq!(Weight::Inverse { power: 2.5 }.rational_power(), None);
        assert_eq!(Weight::Uniform.rational_power(), Some(0));
    }

    #[test]
    fn degree_too_high_is_refused_with_the_reason() {
        let p = SchemeParams::default().with_degree(4);
        let e = Scheme::new(p)
            .err()
            .map(|e| e.to_string())
            .unwrap_or_default();
        assert!(e.contains("degree 4 needs at least 5 points"), "{e}");
    }
}
