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
    #[error("{what} has {have} points, but the {window} needs at least {needed}")]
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
        "{levels} levels would make {points} points, more than the limit of {limit} points; use fewer levels or raise the limit"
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
