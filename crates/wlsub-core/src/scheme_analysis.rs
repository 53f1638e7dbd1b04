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
use crate::scheme::{SchemeParams, curve_rules};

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
    let report = analysis::analyze(&rules.mask, &AnalysisOptions::default())?;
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
