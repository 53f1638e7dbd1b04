//! The analysis of a whole curve scheme: its mask at the level that stands for it, and for a
//! non-stationary scheme the distances of its levels to the stationary limit.
//!
//! A stationary scheme is analysed at level 0. A non-stationary one (`cos(d/2^k)` weights,
//! `ω/b^k` bases) is analysed at [`LIMIT_LEVEL`], where its rules equal the limit's to double
//! precision, unless a level is given; `‖a_k − a_∞‖∞` for `k < DISTANCE_LEVELS` tells whether it
//! is asymptotically similar to that limit (see [`analysis::level_distances`]).

use serde_json::{Value, json};
use thiserror::Error;

use crate::analysis::{self, Analysis, AnalysisError, AnalysisOptions, NonStationaryReport};
use crate::basis::Basis;
use crate::error::SchemeError;
use crate::scheme::{CurveRules, SchemeParams, Warning, curve_rules};

/// The level whose rules stand for the stationary limit of a non-stationary scheme: `cos(d/2^k)`
/// is 1 and `ω/b^k` is 0 to double precision there.
pub const LIMIT_LEVEL: u32 = 64;

/// How many levels of a non-stationary scheme are compared with the limit.
pub const DISTANCE_LEVELS: u32 = 12;

/// Why a scheme cannot be analysed.
#[derive(Debug, Error)]
pub enum SchemeAnalysisError {
    /// The parameters do not make rules.
    #[error(transparent)]
    Scheme(#[from] SchemeError),
    /// The mask cannot be analysed.
    #[error(transparent)]
    Analysis(#[from] AnalysisError),
}

/// What [`analyze_scheme`] found.
#[derive(Clone, Debug)]
pub struct SchemeAnalysis {
    /// The smoothness, reproduction and support of the analysed mask.
    pub report: Analysis,
    /// The level whose rules were analysed.
    pub level: u32,
    /// Whether the rules analysed stand for the stationary limit (non-stationary, no level given).
    pub stationary_limit: bool,
    /// For non-stationary schemes: how the masks of levels `0…DISTANCE_LEVELS-1` approach it.
    pub distances: Option<NonStationaryReport>,
}

/// Analyses the scheme of `params`: at `level` if given (non-stationary schemes), else at level 0
/// or, for non-stationary schemes, at the stationary limit.
pub fn analyze_scheme(
    params: &SchemeParams,
    level: Option<u32>,
) -> Result<SchemeAnalysis, SchemeAnalysisError> {
    if params.basis == Basis::TrigAuto {
        return Err(SchemeError::InvalidParameter(
            "trig:auto depends on the polygon (ω = 2π/N); give trig:OMEGA to analyse the scheme"
                .to_owned(),
        )
        .into());
    }
    let non_stationary = params.is_non_stationary();
    // A stationary scheme's rules are every level's: the level asked for is the one named.
    let analysed = match (non_stationary, level) {
        (_, Some(k)) => k,
        (true, None) => LIMIT_LEVEL,
        (false, None) => 0,
    };
    let rules = curve_rules(params, analysed)?;
    let mut report = analyze_rules(&rules, &AnalysisOptions::default())?;
    // What the analysed rules are when weights are negative, as `mask` says it.
    report.warnings.extend(
        rules
            .warnings
            .iter()
            .filter(|w| matches!(w, Warning::NegativeWeights { .. }))
            .map(ToString::to_string),
    );
    let distances = if non_stationary {
        let limit = curve_rules(params, LIMIT_LEVEL)?.mask;
        let masks = (0..DISTANCE_LEVELS)
            .map(|k| curve_rules(params, k).map(|r| r.mask))
            .collect::<Result<Vec<_>, _>>()?;
        Some(analysis::level_distances(&masks, &limit))
    } else {
        None
    };
    Ok(SchemeAnalysis {
        report,
        level: analysed,
        stationary_limit: non_stationary && level.is_none(),
        distances,
    })
}

/// The analysis of the mask of `rules`: its sum rules and reproduction degree decided exactly
/// when every rule has exact fractions ([`analysis::analyze_exact`]), from the floating-point
/// mask otherwise ([`analysis::analyze`]).
pub fn analyze_rules(
    rules: &CurveRules,
    options: &AnalysisOptions,
) -> Result<Analysis, AnalysisError> {
    match rules.exact_mask() {
        Some(exact) => analysis::analyze_exact(&exact, options),
        None => analysis::analyze(&rules.mask, options),
    }
}

impl SchemeAnalysis {
    /// The JSON of `wlsub analyze --json`: the keys of [`Analysis`] plus `scheme`, `analysed`,
    /// and for non-stationary schemes `level_distances`, `asymptotically_similar`, `decay_rate`.
    pub fn to_json(&self, params: &SchemeParams) -> Value {
        let mut v = serde_json::to_value(&self.report).unwrap_or(Value::Null);
        if let Value::Object(map) = &mut v {
            map.insert("scheme".into(), json!(params.describe()));
            map.insert(
                "analysed".into(),
                json!(if self.stationary_limit {
                    "stationary limit".to_owned()
                } else {
                    format!("level {}", self.level)
                }),
            );
            if let Some(d) = &self.distances {
                map.insert("level_distances".into(), json!(d.level_distances));
                map.insert(
                    "asymptotically_similar".into(),
                    json!(d.asymptotically_similar),
                );
                map.insert("decay_rate".into(), json!(d.decay_rate));
            }
            if let Some(note) = crate::robust::linear_note(params.robust) {
                map.insert("note".into(), json!(note));
            }
        }
        v
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::weight::Weight;

    #[test]
    fn the_inverse_distance_scheme_is_c3() {
        // (2.6): a(z) = (1, 5, 10, 10, 5, 1)/16 = (1+z)^5/16 · z^-2, the quartic B-spline's
        // symbol: Hölder 4, C^3.
        let p = SchemeParams::default().with_weight(Weight::Inverse { power: 1.0 });
        let a = analyze_scheme(&p, None).expect("analysis");
        assert_eq!(a.report.sum_rules, 5);
        assert_eq!(a.report.continuity, Some(3));
        assert!((a.report.holder[0] - 4.0).abs() < 1e-9);
        assert!(a.distances.is_none());
        let v = a.to_json(&p);
        assert_eq!(v["analysed"], "level 0");
        assert_eq!(v["sum_rules"], 5);
    }

    #[test]
    fn high_degree_least_squares_schemes_have_all_their_sum_rules() {
        // A polynomial fit reproduces the polynomials of its degree: the least squares scheme of
        // degree p has p + 1 sum rules (p + 2 for odd p, b = 2) and reproduces degree p. These
        // were counted 11 and 10 (ν = 12, p = 14), 12 and 11 (ν = 16, p = 16), 10 and 9
        // (ν = 12, p = 16) from the growing terms Σ a_j j^r of their wide masks.
        for (nu, p, sum_rules) in [
            (10, 14, 15),
            (12, 14, 15),
            (16, 14, 15),
            (12, 16, 17),
            (16, 16, 17),
        ] {
            let params = SchemeParams::default().with_nu(nu).with_degree(p);
            let a = analyze_scheme(&params, None).expect("analysis").report;
            assert_eq!(a.sum_rules, sum_rules, "ν = {nu}, p = {p}");
            assert_eq!(
                a.generation_degree,
                Some(sum_rules - 1),
                "ν = {nu}, p = {p}"
            );
            assert_eq!(a.reproduction_degree, Some(p), "ν = {nu}, p = {p}");
            assert!(a.exact_degrees && a.warnings.is_empty(), "{:?}", a.warnings);
            // The exponent is about 3.1-3.9 for all of them: the bracket comes from an order
            // just above it. At order s = 15 of ν = 16, p = 14 (difference masks of 10^9 against
            // a spectral radius of 2500) products gave an upper end of 2.52, below the k-step
            // norms' proven lower end 3.32.
            assert!(a.difference_order < sum_rules, "ν = {nu}, p = {p}");
            assert!(
                3.0 < a.holder[0] && a.holder[0] <= a.holder[1] && a.holder[1] < 4.0,
                "ν = {nu}, p = {p}: {:?}",
                a.holder
            );
            assert_eq!(a.continuity, Some(3), "ν = {nu}, p = {p}");
        }
        let wide = SchemeParams::default().with_nu(16).with_degree(14);
        assert!(analyze_scheme(&wide, None).expect("analysis").report.holder[1] > 3.3);
    }

    #[test]
    fn what_is_not_reproduced_is_still_reported_lower() {
        // The inverse distance line fit generates degree 4 (the quartic B-spline) but
        // reproduces lines only.
        let p = SchemeParams::default().with_weight(Weight::Inverse { power: 1.0 });
        let a = analyze_scheme(&p, None).expect("analysis").report;
        assert_eq!((a.sum_rules, a.reproduction_degree), (5, Some(1)));
        // span{1, cos ωt, sin ωt} and span{1, cosh ωt, sinh ωt} hold no polynomial but the
        // constants: at level 0 their rules have 1 sum rule and reproduce degree 0 (the
        // moment of order 1 is 0.09, 0.15 and 0.03 of its terms in 50-digit arithmetic).
        for (basis, nu) in [
            (Basis::Trig { omega: 1.0 }, 1),
            (Basis::Trig { omega: 1.0 }, 2),
            (Basis::Hyperbolic { omega: 0.5 }, 2),
        ] {
            let p = SchemeParams::default().with_basis(basis).with_nu(nu);
            let a = analyze_scheme(&p, Some(0)).expect("analysis").report;
            assert_eq!(a.sum_rules, 1, "{basis:?}, ν = {nu}");
            assert_eq!(a.reproduction_degree, Some(0), "{basis:?}, ν = {nu}");
            assert!(
                !a.exact_degrees && a.warnings.is_empty(),
                "{:?}",
                a.warnings
            );
            // Their stationary limit is the quadratic least squares fit.
            let limit = analyze_scheme(&p, None).expect("analysis").report;
            assert_eq!(limit.reproduction_degree, Some(2), "{basis:?}, ν = {nu}");
        }
    }

    #[test]
    fn the_cosine_scheme_approaches_ls() {
        let p = SchemeParams::default().with_weight(Weight::Cosine);
        let a = analyze_scheme(&p, None).expect("analysis");
        assert!(a.stationary_limit);
        let d = a.distances.as_ref().expect("distances");
        assert_eq!(d.level_distances.len(), DISTANCE_LEVELS as usize);
        assert!(d.asymptotically_similar);
        assert_eq!(a.to_json(&p)["analysed"], "stationary limit");
    }

    #[test]
    fn trig_auto_is_refused_with_the_reason() {
        let p = SchemeParams::default().with_basis(Basis::TrigAuto);
        let e = analyze_scheme(&p, None)
            .err()
            .map(|e| e.to_string())
            .unwrap_or_default();
        assert!(e.starts_with("trig:auto depends on the polygon"), "{e}");
    }
}
