//! Weight functions `w(d)` of the distance `d ≥ 0` from the evaluation point to a node.
//!
//! The weight picks the scheme: `w = 1` gives the least squares (LS) schemes of Dyn, Heard,
//! Hormann and Sharon (2015); `1/d` the paper's `M` schemes (2.6)-(2.7); `exp(-d/100)` its `M'`
//! schemes (2.8)-(2.9); `cos(d/2^k)` its non-stationary `M^k` schemes (2.10)-(2.11).

use std::fmt;
use std::str::FromStr;
use std::sync::Arc;

use serde::{Deserialize, Serialize};

use crate::error::{SchemeError, number, quote};

/// A user-supplied weight function for library users: `w(d, level)`.
pub trait WeightFunction: Send + Sync {
    /// The weight of a node at distance `d ≥ 0` from the evaluation point, at level `level`.
    fn weight(&self, d: f64, level: u32) -> f64;
    /// A short name, shown in reports.
    fn name(&self) -> String {
        "custom".to_owned()
    }
    /// Whether the weight depends on the level (a non-stationary scheme).
    fn depends_on_level(&self) -> bool {
        false
    }
}

/// A shared custom weight; compares equal only to itself.
#[derive(Clone)]
pub struct CustomWeight(pub Arc<dyn WeightFunction>);

impl fmt::Debug for CustomWeight {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "CustomWeight({})", self.0.name())
    }
}

impl PartialEq for CustomWeight {
    fn eq(&self, other: &Self) -> bool {
        Arc::ptr_eq(&self.0, &other.0)
    }
}

/// The weight functions the paper and the literature use.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Weight {
    /// `w = 1`: classic least squares.
    Uniform,
    /// `w = 1/d^power` (the paper's `M` schemes for power 1); infinite at `d = 0`, where the fit
    /// interpolates the node (the limit of the weights).
    Inverse {
        /// The exponent (default 1).
        power: f64,
    },
    /// `w = exp(-d/scale)` (the paper's `M'` schemes for scale 100).
    Exponential {
        /// The length scale (default 100).
        scale: f64,
    },
    /// `w = exp(-(d/σ)²/2)`.
    Gaussian {
        /// The standard deviation σ (default 1).
        sigma: f64,
    },
    /// `w = (1 - (d/h)³)³` for `d < h`, else 0 (LOWESS's kernel).
    Tricube {
        /// The half width `h` (default 3; nodes at `d ≥ h` get no weight).
        h: f64,
    },
    /// `w = cos(d / 2^k)` at level `k`: the paper's non-stationary schemes (2.10)-(2.11).
    Cosine,
    /// A library user's weight function (not saved in files).
    #[serde(skip)]
    Custom(CustomWeight),
}

/// How a weight value behaves at a node.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum WeightValue {
    /// A finite weight.
    Finite(f64),
    /// An infinite weight `c / d^order` as `d → 0`: the fit must interpolate the node. `scale` is
    /// the finite factor that remains (relevant when several nodes are singular).
    Singular {
        /// How many singular factors meet at this node (1 for curves; up to 2 for products).
        order: u32,
        /// The remaining finite factor.
        scale: f64,
    },
}

/// Distances below this are treated as zero (the evaluation point is the node).
pub const ZERO_DISTANCE: f64 = 1e-12;

/// The largest power of the inverse distance weight `1/d^power`.
pub const MAX_INVERSE_POWER: f64 = 16.0;

impl Weight {
    /// The default weight of each kind, by its command-line name.
    pub fn kinds() -> &'static [&'static str] {
        &[
            "uniform",
            "inverse",
            "exponential",
            "gaussian",
            "tricube",
            "cosine",
        ]
    }

    /// The weight at distance `d ≥ 0` at level `level`.
    pub fn value(&self, d: f64, level: u32) -> WeightValue {
        let d = d.abs();
        match self {
            Weight::Uniform => WeightValue::Finite(1.0),
            Weight::Inverse { power } => {
                if *power == 0.0 {
                    WeightValue::Finite(1.0)
                } else if d <= ZERO_DISTANCE {
                    WeightValue::Singular {
                        order: 1,
                        scale: 1.0,
                    }
                } else {
                    WeightValue::Finite(d.powf(-power))
                }
            }
            Weight::Exponential { scale } => WeightValue::Finite((-d / scale).exp()),
            Weight::Gaussian { sigma } => WeightValue::Finite((-0.5 * (d / sigma).powi(2)).exp()),
            Weight::Tricube { h } => {
                let u = d / h;
                WeightValue::Finite(if u < 1.0 {
                    (1.0 - u * u * u).powi(3)
                } else {
                    0.0
                })
            }
            Weight::Cosine => WeightValue::Finite((d / crate::basis::level_factor(2, level)).cos()),
            Weight::Custom(c) => WeightValue::Finite(c.0.weight(d, level)),
        }
    }

    /// Whether the weight depends on the level (the scheme is non-stationary).
    pub fn depends_on_level(&self) -> bool {
        match self {
            Weight::Cosine => true,
            Weight::Custom(c) => c.0.depends_on_level(),
            _ => false,
        }
    }

    /// Whether rules with this weight are rational numbers that can be computed exactly: the
    /// power `k` of a weight `1/d^k` (0 for the uniform weight), for every whole power the
    /// weight accepts (up to [`MAX_INVERSE_POWER`]). How large the fractions may grow is bounded
    /// by the exact solve ([`crate::exact`]), which skips them with a warning past its budget.
    pub fn rational_power(&self) -> Option<u32> {
        match self {
            Weight::Uniform => Some(0),
            Weight::Inverse { power }
                if power.fract() == 0.0 && (0.0..=MAX_INVERSE_POWER).contains(power) =>
            {
                Some(*power as u32)
            }
            _ => None,
        }
    }

    /// Checks the parameter: positive and finite where it must be.
    pub fn validate(&self) -> Result<(), SchemeError> {
        let (name, value) = match self {
            Weight::Inverse { power } => ("inverse power", *power),
            Weight::Exponential { scale } => ("exponential scale", *scale),
            Weight::Gaussian { sigma } => ("gaussian sigma", *sigma),
            Weight::Tricube { h } => ("tricube half width", *h),
            _ => return Ok(()),
        };
        let ok = value.is_finite()
            && match self {
                Weight::Inverse { .. } => (0.0..=MAX_INVERSE_POWER).contains(&value),
                _ => value > 0.0,
            };
        if ok {
            Ok(())
        } else {
            Err(SchemeError::InvalidParameter(format!(
                "{name} must be {}, got {}",
                if matches!(self, Weight::Inverse { .. }) {
                    "between 0 and 16"
                } else {
                    "positive and finite"
                },
                number(value)
            )))
        }
    }

    /// The command-line name of the kind (`inverse`, …).
    pub fn kind_name(&self) -> &'static str {
        match self {
            Weight::Uniform => "uniform",
            Weight::Inverse { .. } => "inverse",
            Weight::Exponential { .. } => "exponential",
            Weight::Gaussian { .. } => "gaussian",
            Weight::Tricube { .. } => "tricube",
            Weight::Cosine => "cosine",
            Weight::Custom(_) => "custom",
        }
    }

    /// The parameter, if the kind has one.
    pub fn parameter(&self) -> Option<f64> {
        match self {
            Weight::Inverse { power } => Some(*power),
            Weight::Exponential { scale } => Some(*scale),
            Weight::Gaussian { sigma } => Some(*sigma),
            Weight::Tricube { h } => Some(*h),
            _ => None,
        }
    }

    /// The same kind with its parameter set to `value` (unchanged for kinds without one).
    /// The value is not checked: [`Weight::validate`] says whether it is usable.
    pub fn with_parameter(&self, value: f64) -> Weight {
        match self {
            Weight::Inverse { .. } => Weight::Inverse { power: value },
            Weight::Exponential { .. } => Weight::Exponential { scale: value },
            Weight::Gaussian { .. } => Weight::Gaussian { sigma: value },
            Weight::Tricube { .. } => Weight::Tricube { h: value },
            other => other.clone(),
        }
    }

    /// The weight of kind `kind` with parameter `param` (or the kind's default).
    pub fn from_kind(kind: &str, param: Option<f64>) -> Result<Weight, SchemeError> {
        let w = match kind {
            "uniform" | "ls" => Weight::Uniform,
            "inverse" | "inverse-distance" => Weight::Inverse {
                power: param.unwrap_or(1.0),
            },
            "exponential" | "exp" => Weight::Exponential {
                scale: param.unwrap_or(100.0),
            },
            "gaussian" => Weight::Gaussian {
                sigma: param.unwrap_or(1.0),
            },
            "tricube" => Weight::Tricube {
                h: param.unwrap_or(3.0),
            },
            "cosine" | "cos" => Weight::Cosine,
            other => {
                return Err(SchemeError::InvalidParameter(format!(
                    "unknown weight {} (expected one of {})",
                    quote(other),
                    Weight::kinds().join(", ")
                )));
            }
        };
        if param.is_some() && matches!(w, Weight::Uniform | Weight::Cosine) {
            return Err(SchemeError::InvalidParameter(format!(
                "weight {} takes no parameter",
                quote(kind)
            )));
        }
        w.validate()?;
        Ok(w)
    }
}

impl FromStr for Weight {
    type Err = SchemeError;

    /// Parses `KIND[:PARAM]`, e.g. `uniform`, `inverse:2`, `exponential:100`.
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let (kind, param) = match s.split_once(':') {
            Some((k, p)) => {
                let v: f64 = p.trim().parse().map_err(|_| {
                    SchemeError::InvalidParameter(format!(
                        "weight parameter {} is not a number",
                        quote(p)
                    ))
                })?;
                (k.trim(), Some(v))
            }
            None => (s.trim(), None),
        };
        Weight::from_kind(&kind.to_ascii_lowercase(), param)
    }
}

impl fmt::Display for Weight {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Weight::Uniform => write!(f, "uniform"),
            Weight::Inverse { power } => write!(f, "inverse:{}", number(*power)),
            Weight::Exponential { scale } => write!(f, "exponential:{}", number(*scale)),
            Weight::Gaussian { sigma } => write!(f, "gaussian:{}", number(*sigma)),
            Weight::Tricube { h } => write!(f, "tricube:{}", number(*h)),
            Weight::Cosine => write!(f, "cosine"),
            Weight::Custom(c) => write!(f, "{}", c.0.name()),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_kinds_and_parameters() {
        assert_eq!("uniform".parse::<Weight>().ok(), Some(Weight::Uniform));
        assert_eq!(
            "inverse:2".parse::<Weight>().ok(),
            Some(Weight::Inverse { power: 2.0 })
        );
        assert_eq!(
            "exponential".parse::<Weight>().ok(),
            Some(Weight::Exponential { scale: 100.0 })
        );
        assert!("gaussian:-1".parse::<Weight>().is_err());
        assert!("tricube:nan".parse::<Weight>().is_err());
        assert!("cosine:2".parse::<Weight>().is_err());
        assert!("banana".parse::<Weight>().is_err());
    }

    #[test]
    fn with_parameter_keeps_the_kind() {
        assert_eq!(
            Weight::Gaussian { sigma: 1.0 }.with_parameter(2.5),
            Weight::Gaussian { sigma: 2.5 }
        );
        assert_eq!(Weight::Cosine.with_parameter(2.0), Weight::Cosine);
    }

    #[test]
    fn inverse_distance_is_singular_at_the_node() {
        let w = Weight::Inverse { power: 1.0 };
        assert!(matches!(w.value(0.0, 0), WeightValue::Singular { .. }));
        assert_eq!(w.value(0.25, 0), WeightValue::Finite(4.0));
    }

    #[test]
    fn cosine_changes_with_level() {
        let w = Weight::Cosine;
        assert_eq!(w.value(1.0, 0), WeightValue::Finite(1f64.cos()));
        assert_eq!(w.value(1.0, 3), WeightValue::Finite((1.0f64 / 8.0).cos()));
        assert!(w.depends_on_level());
    }
}
