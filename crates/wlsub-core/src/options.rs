//! Scheme options as text, the way the command line and the Python package take them.
//!
//! Each option is a short string (`"inverse:1"`, `"trig:auto"`, `"even"`) or a number; [`SchemeOptions::params`]
//! turns them into the [`SchemeParams`] every front end builds, with the same one-line error
//! for the same mistake wherever it is made.

use std::str::FromStr;

use crate::basis::Basis;
use crate::ends::Ends;
use crate::error::SchemeError;
use crate::robust::Robust;
use crate::scheme::SchemeParams;
use crate::weight::Weight;
use crate::window::WindowKind;

/// The options of a curve scheme as a user types them. Defaults are those of [`SchemeParams`].
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct SchemeOptions {
    /// `uniform`, `inverse:POWER`, `exponential:SCALE`, `gaussian:SIGMA`, `tricube:H`, `cosine`.
    pub weight: String,
    /// The half width ν.
    pub nu: usize,
    /// The arity `b`.
    pub arity: usize,
    /// The polynomial degree `p`; `None` keeps the basis's own (1 for `poly`).
    pub degree: Option<usize>,
    /// `odd` or `even`.
    pub window: String,
    /// `poly`, `poly:P`, `trig:OMEGA`, `trig:auto`, `hyperbolic:OMEGA`.
    pub basis: String,
    /// `none`, `bisquare` or `l1`.
    pub robust: String,
    /// How many levels, from the first, use the robust fit.
    pub robust_levels: u32,
    /// `extrapolate`, `clamp` or `interpolate`: how an open curve ends.
    pub ends: String,
}

impl Default for SchemeOptions {
    fn default() -> Self {
        SchemeOptions {
            weight: "uniform".to_owned(),
            nu: 1,
            arity: 2,
            degree: None,
            window: "odd".to_owned(),
            basis: "poly".to_owned(),
            robust: "none".to_owned(),
            robust_levels: 1,
            ends: "extrapolate".to_owned(),
        }
    }
}

impl SchemeOptions {
    /// The scheme parameters, or the reason they are wrong. Only the text is checked here;
    /// [`SchemeParams::validate`] checks the combination.
    pub fn params(&self) -> Result<SchemeParams, SchemeError> {
        let weight: Weight = option_text("weight", &self.weight)?.parse()?;
        let window: WindowKind = option_text("window", &self.window)?.parse()?;
        let mut basis: Basis = option_text("basis", &self.basis)?.parse()?;
        match (&mut basis, self.degree) {
            (Basis::Polynomial { degree }, Some(p)) => {
                if self.basis.contains(':') && *degree != p {
                    return Err(SchemeError::InvalidParameter(format!(
                        "basis {} and degree {p} disagree",
                        self.basis.trim()
                    )));
                }
                *degree = p;
            }
            (_, Some(_)) => {
                return Err(SchemeError::InvalidParameter(
                    "the degree applies to the polynomial basis only".to_owned(),
                ));
            }
            (_, None) => {}
        }
        let robust: Robust = option_text("robust mode", &self.robust)?.parse()?;
        if robust != Robust::None && self.robust_levels == 0 {
            return Err(SchemeError::InvalidParameter(format!(
                "robust levels 0 would refit no level with the {} weights: give 1 or more, or \
                 no robust mode",
                self.robust.trim()
            )));
        }
        let ends: Ends = option_text("end condition", &self.ends)?.parse()?;
        Ok(SchemeParams {
            weight,
            window,
            nu: self.nu,
            arity: self.arity,
            basis,
            robust,
            robust_levels: self.robust_levels,
            ends,
        })
    }
}

/// `text` if it has no control characters, else an error naming the option, so that every
/// message that quotes an option stays on one line.
pub fn option_text<'a>(name: &str, text: &'a str) -> Result<&'a str, SchemeError> {
    if text.chars().any(char::is_control) {
        return Err(SchemeError::InvalidParameter(format!(
            "{name} '{}' contains a control character",
            text.escape_debug()
        )));
    }
    Ok(text)
}

impl FromStr for WindowKind {
    type Err = SchemeError;

    /// Parses `odd` or `even`.
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s.trim().to_ascii_lowercase().as_str() {
            "odd" => Ok(WindowKind::Odd),
            "even" => Ok(WindowKind::Even),
            other => Err(SchemeError::InvalidParameter(format!(
                "unknown window '{}' (expected odd or even)",
                other.escape_debug()
            ))),
        }
    }
}

/// Which directions of a control net are closed: `(u, v)`, `u` the rows direction.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Wrap {
    /// Closed along the rows direction.
    pub u: bool,
    /// Closed along the columns direction.
    pub v: bool,
}

impl FromStr for Wrap {
    type Err = SchemeError;

    /// Parses `none`, `u`, `v` or `uv`.
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let (u, v) = match s.trim().to_ascii_lowercase().as_str() {
            "none" => (false, false),
            "u" => (true, false),
            "v" => (false, true),
            "uv" | "vu" => (true, true),
            other => {
                return Err(SchemeError::InvalidParameter(format!(
                    "unknown wrap '{}' (expected none, u, v or uv)",
                    other.escape_debug()
                )));
            }
        };
        Ok(Wrap { u, v })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn defaults_are_the_ls_scheme() {
        assert_eq!(
            SchemeOptions::default().params().ok(),
            Some(SchemeParams::default())
        );
    }

    #[test]
    fn text_options_build_the_params() {
        let o = SchemeOptions {
            weight: "Inverse:2".to_owned(),
            nu: 3,
            degree: Some(3),
            window: " EVEN ".to_owned(),
            robust: "bisquare".to_owned(),
            ..SchemeOptions::default()
        };
        let p = o.params().expect("params");
        assert_eq!(p.weight, Weight::Inverse { power: 2.0 });
        assert_eq!(p.window, WindowKind::Even);
        assert_eq!(p.basis, Basis::Polynomial { degree: 3 });
        assert_eq!(p.robust, Robust::Bisquare);
        assert_eq!(p.nu, 3);
        assert_eq!(p.ends, Ends::Extrapolate);
        let clamp = SchemeOptions {
            ends: " Clamp".to_owned(),
            ..SchemeOptions::default()
        };
        assert_eq!(clamp.params().map(|p| p.ends).ok(), Some(Ends::Clamp));
    }

    #[test]
    fn contradictions_are_refused_with_the_reason() {
        let msg = |o: SchemeOptions| o.params().err().map(|e| e.to_string()).unwrap_or_default();
        let both = SchemeOptions {
            basis: "poly:3".to_owned(),
            degree: Some(2),
            ..SchemeOptions::default()
        };
        assert_eq!(msg(both), "basis poly:3 and degree 2 disagree");
        let trig = SchemeOptions {
            basis: "trig:0.5".to_owned(),
            degree: Some(2),
            ..SchemeOptions::default()
        };
        assert_eq!(msg(trig), "the degree applies to the polynomial basis only");
        let window = SchemeOptions {
            window: "wide".to_owned(),
            ..SchemeOptions::default()
        };
        assert_eq!(msg(window), "unknown window 'wide' (expected odd or even)");
        let ends = SchemeOptions {
            ends: "free".to_owned(),
            ..SchemeOptions::default()
        };
        assert_eq!(
            msg(ends),
            "unknown end condition 'free' (expected extrapolate, clamp or interpolate)"
        );
    }

    #[test]
    fn wraps() {
        assert_eq!("none".parse::<Wrap>().ok(), Some(Wrap::default()));
        assert_eq!("VU".parse::<Wrap>().ok(), Some(Wrap { u: true, v: true }));
        assert_eq!("v".parse::<Wrap>().ok(), Some(Wrap { u: false, v: true }));
        assert!("w".parse::<Wrap>().is_err());
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(256))]
        #[test]
        fn any_text_gives_params_or_one_line(
            weight in any::<String>(), window in "\\PC{0,6}|odd|even", basis in any::<String>(),
            robust in any::<String>(), degree in proptest::option::of(0usize..40),
            ends in "\\PC{0,12}|clamp|interpolate",
        ) {
            let o = SchemeOptions { weight, window, basis, robust, degree, ends, ..SchemeOptions::default() };
            if let Err(e) = o.params() {
                let m = e.to_string();
                prop_assert!(!m.is_empty() && !m.contains('\n'), "{m:?}");
            }
        }

        #[test]
        fn any_window_or_wrap_gives_a_value_or_one_line(text in any::<String>()) {
            for m in [
                text.parse::<WindowKind>().err().map(|e| e.to_string()),
                text.parse::<Wrap>().err().map(|e| e.to_string()),
            ]
            .into_iter()
            .flatten()
            {
                prop_assert!(!m.is_empty() && !m.contains('\n'), "{m:?}");
            }
        }
    }
}
