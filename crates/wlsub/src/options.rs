//! The scheme options shared by the subcommands; they build the same `SchemeParams` the editor
//! builds.

use anyhow::{Result, bail};
use clap::Args;
use wlsub_core::error::quote;
use wlsub_core::{Basis, Robust, SchemeParams, Weight, WindowKind};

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
}

impl SchemeArgs {
    /// The scheme parameters, or the reason they are wrong.
    pub fn params(&self) -> Result<SchemeParams> {
        let weight: Weight = self.weight.parse()?;
        let window = match self.window.to_ascii_lowercase().as_str() {
            "odd" => WindowKind::Odd,
            "even" => WindowKind::Even,
            other => bail!("unknown window {} (expected odd or even)", quote(other)),
        };
        let mut basis: Basis = self.basis.parse()?;
        match (&mut basis, self.degree) {
            (Basis::Polynomial { degree }, Some(p)) => {
                if self.basis.contains(':') && *degree != p {
                    bail!("--basis {} and --degree {p} disagree", quote(&self.basis));
                }
                *degree = p;
            }
            (Basis::Polynomial { .. }, None) => {}
            (_, Some(_)) => bail!("--degree applies to the polynomial basis only"),
            (_, None) => {}
        }
        let robust: Robust = self.robust.parse()?;
        Ok(SchemeParams {
            weight,
            window,
            nu: self.nu,
            arity: self.arity,
            basis,
            robust,
            robust_levels: self.robust_levels,
        })
    }
}
