//! The space a rule fits in: polynomials of degree `p` (the paper), or exponential polynomials
//! `span{1, cos ωt, sin ωt}` / `span{1, cosh ωt, sinh ωt}` that reproduce conics exactly.
//!
//! The basis is evaluated in the scaled local coordinate `u = t/h` (`t` the parameter relative to
//! the window centre, `h` half the window span): the fitted space is the same, the fit is better
//! conditioned. The trigonometric functions are used in the equivalent, well-conditioned form
//! `{1, sin(ωt)/(ωh), 2 sin²(ωt/2)/(ωh)²}`, which tends to `{1, u, u²/2}` as `ω → 0` (fine
//! levels), instead of the nearly collinear `{1, cos ωt, sin ωt}`.

use std::fmt;
use std::str::FromStr;

use serde::{Deserialize, Serialize};

use crate::error::{SchemeError, number, quote};

/// The largest polynomial degree accepted.
pub const MAX_DEGREE: usize = 16;

/// The largest ω of the hyperbolic basis: `cosh(ω t)` over the widest window (ν = 32, `t` up to
/// 32 spacings) stays within `f64` (`cosh 640 ≈ 10^277`).
pub const MAX_HYPERBOLIC_OMEGA: f64 = 20.0;

/// Below this `ω_k h` the exponential bases equal their polynomial limit to double precision.
const LIMIT_FREQUENCY: f64 = 1e-30;

/// `b^k` for any level (`+∞` past the range of `f64`, never a wrapped exponent).
pub fn level_factor(arity: usize, level: u32) -> f64 {
    (arity as f64).powi(i32::try_from(level).unwrap_or(i32::MAX))
}

/// The fitting space of a curve rule.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Basis {
    /// Polynomials of degree `degree` (2.1).
    Polynomial {
        /// The degree `p ≥ 0`.
        degree: usize,
    },
    /// `span{1, cos ωt, sin ωt}` with `ω_k = ω/b^k` at level `k`: circles and ellipses.
    Trig {
        /// The frequency ω at level 0 (per control-point spacing).
        omega: f64,
    },
    /// `span{1, cosh ωt, sinh ωt}` with `ω_k = ω/b^k`: hyperbolas.
    Hyperbolic {
        /// The frequency ω at level 0.
        omega: f64,
    },
    /// `Trig` with `ω = 2π/N` for a closed curve of `N` points.
    TrigAuto,
}

impl Default for Basis {
    fn default() -> Self {
        Basis::Polynomial { degree: 1 }
    }
}

impl Basis {
    /// The number of basis functions.
    pub fn dimension(&self) -> usize {
        match self {
            Basis::Polynomial { degree } => degree + 1,
            _ => 3,
        }
    }

    /// Whether the basis depends on the level (the scheme is non-stationary).
    pub fn depends_on_level(&self) -> bool {
        !matches!(self, Basis::Polynomial { .. })
    }

    /// The polynomial degree, if this is a polynomial basis.
    pub fn degree(&self) -> Option<usize> {
        match self {
            Basis::Polynomial { degree } => Some(*degree),
            _ => None,
        }
    }

    /// Replaces `trig:auto` by the frequency `2π/n` of a closed polygon of `n` points.
    pub fn resolve(&self, closed_points: Option<usize>) -> Result<Basis, SchemeError> {
        match (self, closed_points) {
            (Basis::TrigAuto, Some(n)) if n > 0 => Ok(Basis::Trig {
                omega: std::f64::consts::TAU / n as f64,
            }),
            (Basis::TrigAuto, _) => Err(SchemeError::InvalidParameter(
                "trig:auto needs a closed curve (ω = 2π/N); give trig:OMEGA instead".to_owned(),
            )),
            (b, _) => Ok(*b),
        }
    }

    /// The frequency of `trig:auto` for a closed polygon of `n` points refined from level
    /// `start_level`: `ω = 2π b^{k0} / N`, so that the spacing at level `k0` is one `N`-th of the
    /// circle. It must be below π, so `b^{k0} < N/2`; the error says so.
    pub fn auto_omega(n: usize, arity: usize, start_level: u32) -> Result<f64, SchemeError> {
        let omega = std::f64::consts::TAU * level_factor(arity, start_level) / n.max(1) as f64;
        if omega.is_finite() && omega > 0.0 && omega < std::f64::consts::PI {
            return Ok(omega);
        }
        Err(SchemeError::InvalidParameter(format!(
            "trig:auto takes ω = 2π·{arity}^{start_level}/{n} = {} from the {n} points and the start level {start_level}, but ω must be below π (fewer than two points per half turn): use more points, a lower start level, or trig:OMEGA",
            number(omega)
        )))
    }

    /// Checks the parameters: a degree up to [`MAX_DEGREE`]; a trigonometric ω in `(0, π)`
    /// (two points per half turn at least); a hyperbolic ω in `(0,`
    /// [`MAX_HYPERBOLIC_OMEGA`]`]`, which has no such bound (cosh and sinh do not repeat).
    pub fn validate(&self) -> Result<(), SchemeError> {
        match self {
            Basis::Polynomial { degree } if *degree > MAX_DEGREE => {
                Err(SchemeError::InvalidParameter(format!(
                    "the degree must be at most {MAX_DEGREE}, got {degree}"
                )))
            }
            Basis::Trig { omega }
                if !(omega.is_finite() && *omega > 0.0 && *omega < std::f64::consts::PI) =>
            {
                Err(SchemeError::InvalidParameter(format!(
                    "ω must be in (0, π) (radians per control-point spacing), got {}",
                    number(*omega)
                )))
            }
            Basis::Hyperbolic { omega }
                if !(omega.is_finite() && *omega > 0.0 && *omega <= MAX_HYPERBOLIC_OMEGA) =>
            {
                Err(SchemeError::InvalidParameter(format!(
                    "ω of the hyperbolic basis must be above 0 and at most \
                     {MAX_HYPERBOLIC_OMEGA} (per control-point spacing), got {}",
                    number(*omega)
                )))
            }
            _ => Ok(()),
        }
    }

    /// Short description for messages: "degree 3", "trig ω = 0.785".
    pub fn describe(&self) -> String {
        match self {
            Basis::Polynomial { degree } => format!("degree {degree}"),
            Basis::Trig { omega } => format!("the trigonometric basis (ω = {})", number(*omega)),
            Basis::Hyperbolic { omega } => format!("the hyperbolic basis (ω = {})", number(*omega)),
            Basis::TrigAuto => "the trigonometric basis (ω = 2π/N)".to_owned(),
        }
    }

    /// Evaluates the basis functions at local parameter `t` (relative to the window centre),
    /// with scale `h > 0`, at level `level` of a `arity`-ary scheme, into `out`.
    pub fn eval_into(&self, t: f64, h: f64, level: u32, arity: usize, out: &mut Vec<f64>) {
        out.clear();
        let u = t / h;
        match self {
            Basis::Polynomial { degree } => {
                let mut v = 1.0;
                for _ in 0..=*degree {
                    out.push(v);
                    v *= u;
                }
            }
            Basis::Trig { omega } | Basis::Hyperbolic { omega } => {
                let w = omega / level_factor(arity, level);
                let wh = w * h;
                if wh < LIMIT_FREQUENCY {
                    // ω_k h is so small (or has underflowed) that the basis is its ω → 0
                    // limit {1, u, u²/2} to double precision (the error is O((ω_k h)²)).
                    out.extend_from_slice(&[1.0, u, 0.5 * u * u]);
                    return;
                }
                let half = 0.5 * w * t;
                let (odd, even) = if matches!(self, Basis::Trig { .. }) {
                    ((w * t).sin(), 2.0 * half.sin().powi(2))
                } else {
                    ((w * t).sinh(), 2.0 * half.sinh().powi(2))
                };
                out.push(1.0);
                out.push(odd / wh);
                out.push(even / (wh * wh));
            }
            Basis::TrigAuto => {
                // Unresolved: behaves as the ω → 0 limit; callers resolve it first.
                out.extend_from_slice(&[1.0, u, 0.5 * u * u]);
            }
        }
    }
}

impl FromStr for Basis {
    type Err = SchemeError;

    /// Parses `poly`, `poly:P`, `trig:OMEGA`, `trig:auto`, `hyperbolic:OMEGA`.
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let (kind, param) = match s.split_once(':') {
            Some((k, p)) => (k.trim().to_ascii_lowercase(), Some(p.trim())),
            None => (s.trim().to_ascii_lowercase(), None),
        };
        let frequency = |p: &str| -> Result<f64, SchemeError> {
            p.parse::<f64>().map_err(|_| {
                SchemeError::InvalidParameter(format!(
                    "basis parameter {} is not a number",
                    quote(p)
                ))
            })
        };
        let basis = match (kind.as_str(), param) {
            ("poly" | "polynomial", None) => Basis::Polynomial { degree: 1 },
            ("poly" | "polynomial", Some(p)) => Basis::Polynomial {
                degree: p.parse().map_err(|_| {
                    SchemeError::InvalidParameter(format!(
                        "degree {} is not a whole number",
                        quote(p)
                    ))
                })?,
            },
            ("trig", Some("auto")) => Basis::TrigAuto,
            ("trig", Some(p)) => Basis::Trig {
                omega: frequency(p)?,
            },
            ("hyperbolic" | "hyp", Some(p)) => Basis::Hyperbolic {
                omega: frequency(p)?,
            },
            ("trig" | "hyperbolic" | "hyp", None) => {
                return Err(SchemeError::InvalidParameter(format!(
                    "basis '{kind}' needs a frequency, e.g. {kind}:0.785{}",
                    if kind == "trig" {
                        " (or trig:auto on a closed curve: ω = 2π/N)"
                    } else {
                        ""
                    }
                )));
            }
            (other, _) => {
                return Err(SchemeError::InvalidParameter(format!(
                    "unknown basis {} (expected poly, trig:OMEGA, trig:auto or hyperbolic:OMEGA)",
                    quote(other)
                )));
            }
        };
        basis.validate()?;
        Ok(basis)
    }
}

impl fmt::Display for Basis {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Basis::Polynomial { degree } => write!(f, "poly:{degree}"),
            Basis::Trig { omega } => write!(f, "trig:{}", number(*omega)),
            Basis::Hyperbolic { omega } => write!(f, "hyperbolic:{}", number(*omega)),
            Basis::TrigAuto => write!(f, "trig:auto"),
        }
    }
}

/// The exponents `(a, c)` of the bivariate monomials `u^a v^c` of total degree `a + c ≤ p`,
/// ordered as (3.12): by total degree, then by falling power of `u`.
pub fn total_degree_exponents(degree: usize) -> Vec<(usize, usize)> {
    let mut e = Vec::new();
    for total in 0..=degree {
        for c in 0..=total {
            e.push((total - c, c));
        }
    }
    e
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn trig_basis_spans_cos_and_sin() {
        // 1, sin(ωt), 2 sin²(ωt/2) = 1 - cos(ωt): the same span as {1, cos, sin}.
        let b = Basis::Trig { omega: 0.7 };
        let mut v = Vec::new();
        b.eval_into(1.3, 2.0, 0, 2, &mut v);
        let wh = 0.7 * 2.0;
        assert!((v[1] * wh - (0.7f64 * 1.3).sin()).abs() < 1e-15);
        assert!((v[2] * wh * wh - (1.0 - (0.7f64 * 1.3).cos())).abs() < 1e-14);
    }

    /// Past π the hyperbolic basis still fits (cosh and sinh do not repeat, as cos and sin do):
    /// at ω = 3.5 the 3-point rule is the interpolant in {1, cosh ωt, sinh ωt} at t = -1/4,
    /// solved here by Cramer's rule, and it reproduces the hyperbola x² - y² = 1.
    #[test]
    fn hyperbolic_frequencies_past_pi_fit_and_reproduce_hyperbolas() {
        use crate::curve::{RefineOptions, refine_curve};
        use crate::scheme::{Scheme, SchemeParams};
        use crate::weight::Weight;
        let omega = 3.5;
        let params = SchemeParams::default()
            .with_weight(Weight::Uniform)
            .with_basis(Basis::Hyperbolic { omega });
        let scheme = Scheme::new(params).expect("ω = 3.5 is a hyperbolic basis");
        let rules = scheme.rules(0).expect("rules");
        let f = |t: f64| [1.0, (omega * t).cosh(), (omega * t).sinh()];
        let det = |m: [[f64; 3]; 3]| {
            m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1])
                - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
                + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0])
        };
        // Weights w_l with Σ_l w_l f_j(t_l) = f_j(x): columns of the nodes -1, 0, 1.
        let nodes = [f(-1.0), f(0.0), f(1.0)];
        let system =
            |cols: [[f64; 3]; 3]| std::array::from_fn(|j| std::array::from_fn(|l| cols[l][j]));
        let whole = det(system(nodes));
        let want: Vec<f64> = (0..3)
            .map(|l| {
                let mut cols = nodes;
                cols[l] = f(-0.25);
                det(system(cols)) / whole
            })
            .collect();
        let got = &rules.rules[0].weights;
        for (g, w) in got.iter().zip(&want) {
            assert!((g - w).abs() < 1e-12, "{got:?} against {want:?}");
        }
        assert!((want[0] - 0.04305).abs() < 1e-5 && (want[2] + 0.01686).abs() < 1e-5);
        let hyperbola: Vec<[f64; 2]> = (-6..=6)
            .map(|i| {
                [
                    (omega * f64::from(i) / 4.0).cosh(),
                    (omega * f64::from(i) / 4.0).sinh(),
                ]
            })
            .collect();
        let fine = refine_curve(
            &Scheme::new(
                SchemeParams::default()
                    .with_weight(Weight::Uniform)
                    .with_basis(Basis::Hyperbolic { omega: omega / 4.0 }),
            )
            .expect("scheme"),
            &hyperbola,
            &RefineOptions::default().with_levels(3),
        )
        .expect("refine");
        for p in &fine {
            assert!(
                (p[0] * p[0] - p[1] * p[1] - 1.0).abs() < 1e-9 * p[0] * p[0],
                "{p:?}"
            );
        }
        assert!(Basis::Hyperbolic { omega: 21.0 }.validate().is_err());
        assert!(Basis::Trig { omega: 3.5 }.validate().is_err());
    }

    #[test]
    fn parses_bases() {
        assert_eq!("trig:auto".parse::<Basis>().ok(), Some(Basis::TrigAuto));
        assert_eq!(
            "poly:3".parse::<Basis>().ok(),
            Some(Basis::Polynomial { degree: 3 })
        );
        assert!("trig:4".parse::<Basis>().is_err());
        assert!("trig".parse::<Basis>().is_err());
    }

    #[test]
    fn bivariate_exponents_are_total_degree() {
        assert_eq!(total_degree_exponents(1), vec![(0, 0), (1, 0), (0, 1)]);
        assert_eq!(total_degree_exponents(2).len(), 6);
    }
}
