//! The scheme options shared by the subcommands; they build the same `SchemeParams` the editor
//! builds.

use anyhow::Result;
use clap::Args;
use wlsub_core::{Ends, SchemeOptions, SchemeParams};

/// How the rules are made.
#[derive(Args, Debug, Clone)]
pub struct SchemeArgs {
    /// Weight: uniform, inverse:POWER, exponential:SCALE, gaussian:SIGMA, tricube:H, cosine.
    #[arg(long, default_value = "uniform")]
    pub weight: String,
    /// Half width ν of the window (2ν+1 or 2ν points), 1 to 32.
    #[arg(long, allow_negative_numbers = true, value_parser = crate::options::nu, default_value_t = 1)]
    pub nu: usize,
    /// Arity b: new points per coarse point, 2 to 16.
    #[arg(long, allow_negative_numbers = true, value_parser = crate::options::arity, default_value_t = 2)]
    pub arity: usize,
    /// Degree p of the fitted polynomial, 0 to 16 and below the window's number of points
    /// [default: 1].
    #[arg(long, allow_negative_numbers = true, value_parser = crate::options::degree)]
    pub degree: Option<usize>,
    /// Window: odd (2ν+1 points) or even (2ν points).
    #[arg(long, default_value = "odd")]
    pub window: String,
    /// Fitting space: poly, trig:OMEGA, trig:auto (closed curves: ω = 2π/N), hyperbolic:OMEGA.
    #[arg(long, default_value = "poly")]
    pub basis: String,
    /// Outlier-robust refitting: none, bisquare or l1.
    #[arg(long, default_value = "none")]
    pub robust: String,
    /// How many levels, from the first, use the robust fit (with --robust) [default: 1].
    #[arg(long, allow_negative_numbers = true, value_parser = crate::options::count::<u32>)]
    pub robust_levels: Option<u32>,
    /// How an open curve ends: extrapolate (half a span past the end points), clamp (inside
    /// the data) or interpolate (through the end points) [default: extrapolate].
    #[arg(long, value_name = "extrapolate|clamp|interpolate")]
    pub ends: Option<String>,
}

impl SchemeArgs {
    /// Whether `--ends` asks for other ends than a net's or a mesh's, which always extrapolate
    /// (`--ends extrapolate` is what they do, and is no mistake).
    pub fn ends_other_than_extrapolate(&self) -> bool {
        self.ends
            .as_deref()
            .is_some_and(|e| e.parse::<wlsub_core::Ends>() != Ok(wlsub_core::Ends::Extrapolate))
    }

    /// The scheme parameters, or the reason they are wrong (parsed as the Python package does).
    pub fn params(&self) -> Result<SchemeParams> {
        // The default (one level) said out loud is no mistake, as in Python.
        if self.robust_levels.is_some_and(|l| l != 1)
            && self.robust.trim().eq_ignore_ascii_case("none")
        {
            anyhow::bail!(
                "--robust-levels applies to robust schemes: add --robust bisquare or l1, or drop it"
            );
        }
        let options = SchemeOptions {
            weight: self.weight.clone(),
            nu: self.nu,
            arity: self.arity,
            degree: self.degree,
            window: self.window.clone(),
            basis: self.basis.clone(),
            robust: self.robust.clone(),
            robust_levels: self.robust_levels.unwrap_or(1),
            ends: self
                .ends
                .clone()
                .unwrap_or_else(|| Ends::Extrapolate.name().to_owned()),
        };
        Ok(options.params()?)
    }
}

/// The sides of a face (`--face-sides`): a count, whose refusal says the range faces have.
pub fn face_sides(text: &str) -> Result<usize, String> {
    count::<usize>(text).map_err(|e| format!("{e}; a face has 3 to 64 sides"))
}

/// `--nu`: a count whose refusal says the range of ν (the range itself is checked with the
/// other parameters, in the words the Python package uses).
pub fn nu(text: &str) -> Result<usize, String> {
    ranged(text, "ν", 1, wlsub_core::window::MAX_NU)
}

/// `--arity`: a count whose refusal says the range of b.
pub fn arity(text: &str) -> Result<usize, String> {
    ranged(text, "the arity b", 2, wlsub_core::window::MAX_ARITY)
}

/// `--degree`: a count whose refusal says the range of p.
pub fn degree(text: &str) -> Result<usize, String> {
    ranged(text, "the degree", 0, wlsub_core::basis::MAX_DEGREE)
}

/// [`count`] of a parameter `what` from `low` to `high`: a negative number, or one past what
/// any count holds, is told the range (not "0 or more", which the range may not start at),
/// and every other refusal ends with it.
fn ranged(text: &str, what: &str, low: usize, high: usize) -> Result<usize, String> {
    let range = format!("{what} must be between {low} and {high}");
    count::<usize>(text).map_err(|e| {
        // A number past the type's range is past this one too: one limit is said.
        if e == NEGATIVE || e.starts_with("must be at most") {
            range
        } else {
            format!("{e}; {range}")
        }
    })
}

/// [`count`]'s refusal of a negative number.
const NEGATIVE: &str = "must be 0 or more";

/// Parses a count (a level, ν, a number of points…): a whole number from 0 to the largest `T`
/// holds, written in digits, with a message saying which of those the text is not (clap's
/// would say "invalid digit found in string" for `-1` and `1.5` alike).
pub fn count<T>(text: &str) -> Result<T, String>
where
    T: TryFrom<u128> + num_traits::Bounded + std::fmt::Display,
{
    let too_large = || format!("must be at most {}", T::max_value());
    if !text.is_empty() && text.bytes().all(|b| b.is_ascii_digit()) {
        return match text.parse::<u128>() {
            Ok(v) => T::try_from(v).map_err(|_| too_large()),
            Err(_) => Err(too_large()),
        };
    }
    if text.trim().is_empty() {
        return Err("is empty: give a whole number".to_owned());
    }
    if text.trim() != text {
        return Err("has spaces around it: give the number alone".to_owned());
    }
    match text.parse::<f64>() {
        Ok(v) if v < 0.0 || text.starts_with('-') => Err(NEGATIVE.to_owned()),
        Ok(v) if v.is_finite() && v.fract() == 0.0 => {
            Err("must be written in digits only (no sign, point or exponent)".to_owned())
        }
        Ok(v) if v.is_finite() => Err("must be a whole number".to_owned()),
        _ => Err("is not a number: give a whole number".to_owned()),
    }
}

#[cfg(test)]
mod tests {
    use super::count;
    use proptest::prelude::*;

    proptest! {
        /// Every whole number in range reads back as itself, in any type that holds it.
        #[test]
        fn whole_numbers_read_back(n in any::<u64>()) {
            prop_assert_eq!(count::<u64>(&n.to_string()), Ok(n));
            prop_assert_eq!(count::<u32>(&n.to_string()).ok(), u32::try_from(n).ok());
        }

        /// Negative numbers are refused as such, whole or not.
        #[test]
        fn negative_numbers_are_refused(n in i64::MIN..0, fraction in any::<bool>()) {
            let text = if fraction { format!("{n}.5") } else { n.to_string() };
            prop_assert_eq!(count::<u32>(&text), Err("must be 0 or more".to_owned()));
            prop_assert_eq!(super::nu(&text), Err("ν must be between 1 and 32".to_owned()));
        }

        /// Any text is read or refused with a message, never a panic; only digits are read.
        #[test]
        fn any_text_is_read_or_refused(text in any::<String>()) {
            match count::<usize>(&text) {
                Ok(_) => prop_assert!(!text.is_empty() && text.bytes().all(|b| b.is_ascii_digit())),
                Err(message) => prop_assert!(!message.is_empty()),
            }
        }
    }
}
