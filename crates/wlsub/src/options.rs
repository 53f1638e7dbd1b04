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
    /// Half width ν of the window (2ν+1 or 2ν points).
    #[arg(long, default_value_t = 1)]
    pub nu: usize,
    /// Arity b: new points per coarse point.
    #[arg(long, default_value_t = 2)]
    pub arity: usize,
    /// Degree p of the fitted polynomial [default: 1].
    #[arg(long)]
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
    /// How many levels, from the first, use the robust fit.
    #[arg(long, default_value_t = 1)]
    pub robust_levels: u32,
    /// How an open curve ends: extrapolate (half a span past the end points), clamp (inside
    /// the data) or interpolate (through the end points) [default: extrapolate].
    #[arg(long, value_name = "extrapolate|clamp|interpolate")]
    pub ends: Option<String>,
}

impl SchemeArgs {
    /// The scheme parameters, or the reason they are wrong (parsed as the Python package does).
    pub fn params(&self) -> Result<SchemeParams> {
        let options = SchemeOptions {
            weight: self.weight.clone(),
            nu: self.nu,
            arity: self.arity,
            degree: self.degree,
            window: self.window.clone(),
            basis: self.basis.clone(),
            robust: self.robust.clone(),
            robust_levels: self.robust_levels,
            ends: self
                .ends
                .clone()
                .unwrap_or_else(|| Ends::Extrapolate.name().to_owned()),
        };
        Ok(options.params()?)
    }
}
