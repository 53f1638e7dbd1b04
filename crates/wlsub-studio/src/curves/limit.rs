//! The basic limit function of a curve scheme.
//!
//! The basic limit function `φ` is the limit of refining the data `δ_i = [i = 0]`. It is found
//! here by refining a long run of zeros with a single one in the middle (far from the ends, so
//! the end rules do not touch it), which works for every linear scheme, stationary or not.

use wlsub_core::curve::open_parameters;
use wlsub_core::{Basis, RefineOptions, Robust, Scheme, SchemeParams, refine_curve_levels};

/// Refinement levels used to draw the basic limit function.
pub const BLF_LEVELS: u32 = 6;

/// Samples `(x, φ(x))` of the basic limit function of `params` started at level `start_level`,
/// over the part of the axis where it is not zero.
pub fn basic_limit_function(
    params: &SchemeParams,
    start_level: u32,
) -> Result<Vec<[f64; 2]>, String> {
    if params.basis == Basis::TrigAuto {
        return Err(
            "trig:auto takes ω from a closed polygon; the basic limit function needs a fixed ω (choose trig)"
                .to_owned(),
        );
    }
    let linear = SchemeParams {
        robust: Robust::None,
        ..params.clone()
    };
    let scheme = Scheme::new(linear).map_err(|e| e.to_string())?;
    let m = scheme.window().len();
    let n = 8 * m + 1;
    let centre = n / 2;
    let mut data = vec![[0.0f64; 1]; n];
    data[centre] = [1.0];
    let opts = RefineOptions::default()
        .with_levels(BLF_LEVELS)
        .with_start_level(start_level)
        .with_closed(false);
    let levels = refine_curve_levels::<1>(&scheme, &data, &opts).map_err(|e| e.to_string())?;
    let finest = levels.last().ok_or("no refinement")?;
    let xs = open_parameters(scheme.window(), scheme.arity(), n, BLF_LEVELS);
    let mut pts: Vec<[f64; 2]> = xs
        .iter()
        .zip(finest)
        .map(|(x, v)| [x - centre as f64, v[0]])
        .collect();
    let peak = pts.iter().map(|p| p[1].abs()).fold(0.0, f64::max);
    let tol = 1e-9 * peak.max(1e-300);
    let first = pts.iter().position(|p| p[1].abs() > tol).unwrap_or(0);
    let last = pts.iter().rposition(|p| p[1].abs() > tol).unwrap_or(0);
    let from = first.saturating_sub(4);
    let to = (last + 5).min(pts.len());
    pts = pts[from..to].to_vec();
    Ok(pts)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The plot's φ is not zero over the support the panel prints for it (to the few samples
    /// at its ends where it is below 1e-9 of its peak): the analysis's support moved back by
    /// its parameter shift, for primal and dual schemes.
    #[test]
    fn the_plotted_support_is_the_printed_one() {
        use wlsub_core::analysis::{AnalysisOptions, analyze};
        for params in [
            SchemeParams::default(),
            SchemeParams::default().with_nu(2),
            SchemeParams::default().with_window(wlsub_core::WindowKind::Even),
            SchemeParams::default()
                .with_window(wlsub_core::WindowKind::Even)
                .with_nu(2),
        ] {
            let pts = basic_limit_function(&params, 0).expect("blf");
            let peak = pts.iter().map(|p| p[1].abs()).fold(0.0, f64::max);
            let nonzero: Vec<f64> = pts
                .iter()
                .filter(|p| p[1].abs() > 1e-9 * peak)
                .map(|p| p[0])
                .collect();
            let (lo, hi) = (nonzero[0], nonzero[nonzero.len() - 1]);
            let rules = wlsub_core::curve_rules(&params, 0).expect("rules");
            let a = analyze(&rules.mask, &AnalysisOptions::default()).expect("analysis");
            let (s0, s1) = (
                a.support[0] - a.parameter_shift,
                a.support[1] - a.parameter_shift,
            );
            let spacing = 0.5f64.powi(BLF_LEVELS as i32);
            assert!(
                lo >= s0 - 1e-9
                    && lo <= s0 + 8.0 * spacing
                    && hi <= s1 + 1e-9
                    && hi >= s1 - 8.0 * spacing,
                "{params:?}: plotted [{lo}, {hi}], printed [{s0}, {s1}]"
            );
        }
    }

    #[test]
    fn chaikin_basic_limit_function_is_the_quadratic_b_spline() {
        let p = SchemeParams::default().with_window(wlsub_core::WindowKind::Even);
        let pts = basic_limit_function(&p, 0).expect("blf");
        let peak = pts.iter().map(|p| p[1]).fold(f64::MIN, f64::max);
        // The quadratic B-spline peaks at 3/4; the sampled maximum is within a level's spacing.
        assert!((peak - 0.75).abs() < 0.01, "{peak}");
        let area: f64 = pts
            .windows(2)
            .map(|w| 0.5 * (w[0][1] + w[1][1]) * (w[1][0] - w[0][0]))
            .sum();
        assert!((area - 1.0).abs() < 0.01, "{area}");
    }
}
