//! Errors of the core: every bad parameter or input gets one that says what to change.

use thiserror::Error;

/// Why a scheme, a rule or a refinement cannot be made.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum SchemeError {
    /// A parameter is out of its range.
    #[error("{0}")]
    InvalidParameter(String),
    /// The basis has more functions than the window has points.
    #[error("{basis} needs at least {needed} points in the window, but the {window} has {have}")]
    DegreeTooHigh {
        /// The basis, e.g. "degree 4".
        basis: String,
        /// Points the basis needs.
        needed: usize,
        /// The window, e.g. "3-point window (ν = 1, odd)".
        window: String,
        /// Points the window has.
        have: usize,
    },
    /// The weighted fit has no unique solution.
    #[error("the weighted fit is singular for {context}: {reason}")]
    SingularFit {
        /// The parameters that made it.
        context: String,
        /// What went wrong.
        reason: String,
    },
    /// The fit is solvable but too badly conditioned for its result to mean anything.
    #[error(
        "the weighted fit is too badly conditioned for {context} (condition number {condition:.3e})"
    )]
    IllConditioned {
        /// The parameters that made it.
        context: String,
        /// The estimated condition number.
        condition: f64,
    },
    /// The polygon or net is too short for the window.
    #[error(
        "{what} has {have} point{}, but the {window} needs at least {needed}",
        if *have == 1 { "" } else { "s" }
    )]
    TooFewPoints {
        /// "the polygon", "the net's rows", …
        what: String,
        /// Points there are.
        have: usize,
        /// Points needed.
        needed: usize,
        /// The window description.
        window: String,
    },
    /// The output would be larger than the cap.
    #[error(
        "{} would make {}, more than the limit of {}; use fewer levels or raise the limit",
        counted(*levels, "level", "levels"),
        point_count(*points),
        counted(*limit, "point", "points")
    )]
    OutputTooLarge {
        /// Levels asked for.
        levels: u32,
        /// Points it would make (saturating).
        points: u128,
        /// The cap.
        limit: u64,
    },
    /// The memory for the result cannot be had.
    #[error(
        "the refined points need {bytes} bytes of memory, more than can be allocated; use fewer levels"
    )]
    OutOfMemory {
        /// Bytes asked for (saturating).
        bytes: u128,
    },
    /// Input data is not usable (non-finite numbers, mixed dimensions, …).
    #[error("{0}")]
    InvalidInput(String),
}

/// A count of points that may stand for any count past `u128::MAX` (the saturated count of a
/// refinement of hundreds of levels).
pub fn point_count(points: u128) -> String {
    if points == u128::MAX {
        "more than 10^38 points".to_owned()
    } else {
        counted(points, "point", "points")
    }
}

/// `n` and the noun for it: `1 point`, `2 points`.
pub fn counted(n: impl Into<u128>, one: &str, many: &str) -> String {
    let n = n.into();
    format!("{n} {}", if n == 1 { one } else { many })
}

/// The most characters of a user's token echoed in a message.
pub const MAX_ECHO_CHARS: usize = 40;

/// A user's token for a message: quoted, control characters escaped (`\r`, `\u{1d}`), and cut
/// after [`MAX_ECHO_CHARS`] characters with `…` and the full length.
pub fn quote(token: &str) -> String {
    quote_limited(token, MAX_ECHO_CHARS)
}

/// [`quote`] with a limit of `max_chars` characters (paths get more than tokens).
pub fn quote_limited(token: &str, max_chars: usize) -> String {
    let (text, cut) = escape(token, max_chars, true);
    match cut {
        Some(total) => format!("'{text}…' ({total} characters)"),
        None => format!("'{text}'"),
    }
}

/// Text for a one-line message: control characters escaped, cut after `max_chars` characters.
pub fn sanitize(text: &str, max_chars: usize) -> String {
    match escape(text, max_chars, false) {
        (t, Some(total)) => format!("{t}… ({total} characters)"),
        (t, None) => t,
    }
}

/// The escaped text and, if it was cut, the full length in characters.
fn escape(token: &str, max_chars: usize, quotes: bool) -> (String, Option<usize>) {
    let mut out = String::new();
    for (count, c) in token.chars().enumerate() {
        if count == max_chars {
            return (out, Some(token.chars().count()));
        }
        if c.is_control() || (quotes && (c == '\'' || c == '\\')) {
            out.extend(c.escape_default());
        } else {
            out.push(c);
        }
    }
    (out, None)
}

/// A number for a message: as `{}` prints it when that is short, else in `{:e}` form
/// (`1e-300`, not three hundred digits).
pub fn number(v: f64) -> String {
    let plain = v.to_string();
    if plain.len() <= 24 {
        plain
    } else {
        format!("{v:e}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quote_escapes_and_truncates() {
        assert_eq!(quote("x"), "'x'");
        assert_eq!(quote("a\rb\u{1d}"), "'a\\rb\\u{1d}'");
        let long = "y".repeat(10_000_000);
        let q = quote(&long);
        assert!(q.len() < 80, "{q}");
        assert!(q.ends_with("(10000000 characters)"), "{q}");
    }

    #[test]
    fn number_is_short() {
        assert_eq!(number(1e-300), "1e-300");
        assert_eq!(number(0.25), "0.25");
        assert_eq!(number(4.1887902047863905), "4.1887902047863905");
        assert_eq!(number(1.7e308), "1.7e308");
    }
}
