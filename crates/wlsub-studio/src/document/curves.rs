//! The curve part of the document: control polygons, the compared schemes, the noisy-data
//! generator and the 2D view options.

use serde::{Deserialize, Serialize};
use wlsub_core::samples::TestCurve;
use wlsub_core::{Scheme, SchemeParams, Weight};

use super::limits::{
    MAX_CONTROL_POINTS, MAX_LEVELS, MAX_START_LEVEL, Rgba, SCHEME_PALETTE, coordinate_message,
    coordinate_ok,
};

/// One control polygon.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Curve {
    /// A name shown in the panel and used for exported objects.
    pub name: String,
    /// The control points, in order.
    pub points: Vec<[f64; 2]>,
    /// Whether the polygon closes back on itself.
    pub closed: bool,
    /// The function the points were sampled from, if they were generated (for error measures).
    pub truth: Option<TrueCurve>,
}

impl Default for Curve {
    fn default() -> Self {
        Curve {
            name: "curve".to_owned(),
            points: Vec::new(),
            closed: false,
            truth: None,
        }
    }
}

/// Where and how a curve was sampled, so the error of a refined curve can be measured.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrueCurve {
    /// The function.
    pub curve: TestCurve,
}

/// One scheme in the comparison.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ComparedScheme {
    /// The name in the legend ("LS", "WLS", …).
    pub name: String,
    /// The scheme's parameters (always valid in a document: checked by
    /// [`Document::apply`](crate::document::Document::apply)).
    pub params: SchemeParams,
    /// How many refinement steps to apply.
    pub levels: u32,
    /// The level `k0` of the first step (matters for non-stationary schemes).
    pub start_level: u32,
    /// Its colour in the views and the legend.
    pub color: Rgba,
    /// Whether it is drawn.
    pub visible: bool,
    /// Whether the user named it; until then its name follows its weight ([`auto_name`]).
    pub renamed: bool,
}

impl Default for ComparedScheme {
    fn default() -> Self {
        ComparedScheme {
            name: "LS".to_owned(),
            params: SchemeParams::default(),
            levels: 5,
            start_level: 0,
            color: SCHEME_PALETTE[0],
            visible: true,
            renamed: false,
        }
    }
}

/// Settings of the noisy-data generator.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct NoiseSettings {
    /// The function to sample.
    pub curve: TestCurve,
    /// How many samples.
    pub count: usize,
    /// The standard deviation of the Gaussian noise.
    pub sigma: f64,
    /// The fraction of samples that become outliers (0 to 1).
    pub outlier_fraction: f64,
    /// How far an outlier is moved.
    pub outlier_size: f64,
    /// The seed of the random generator (the same seed gives the same data).
    pub seed: u64,
}

impl Default for NoiseSettings {
    fn default() -> Self {
        NoiseSettings {
            curve: TestCurve::SineMix,
            count: 41,
            sigma: 0.05,
            outlier_fraction: 0.0,
            outlier_size: 1.0,
            seed: 1,
        }
    }
}

/// How the compared schemes are laid out.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Layout {
    /// All schemes in one view.
    Overlay,
    /// One view per visible scheme, side by side.
    SideBySide,
}

/// What the views show.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ViewOptions {
    /// The control polygon's edges.
    pub control_polygon: bool,
    /// The control points.
    pub control_points: bool,
    /// The refined curve as a line.
    pub refined_curve: bool,
    /// The points of the finest level as markers.
    pub refined_points: bool,
    /// The points of every intermediate level, fainter the coarser.
    pub level_points: bool,
    /// The true curve the data were sampled from, where known.
    pub true_curve: bool,
    /// Overlay or side by side.
    pub layout: Layout,
    /// In side-by-side layout, whether the views share one camera.
    pub link_cameras: bool,
    /// A curvature comb on each refined curve, in its scheme's colour.
    pub curvature_comb: bool,
    /// The comb's teeth are `comb_scale · κ` long (world units).
    pub comb_scale: f64,
    /// The plot of curvature against arc length in the panel.
    pub curvature_plot: bool,
    /// Dragged points snap to the grid (as with Ctrl held).
    pub snap_to_grid: bool,
}

/// The comb scale of a new view: teeth of 0.1 on a circle of radius 1.
pub const DEFAULT_COMB_SCALE: f64 = 0.1;

impl Default for ViewOptions {
    fn default() -> Self {
        ViewOptions {
            control_polygon: true,
            control_points: true,
            refined_curve: true,
            refined_points: false,
            level_points: false,
            true_curve: true,
            layout: Layout::Overlay,
            link_cameras: true,
            curvature_comb: false,
            comb_scale: DEFAULT_COMB_SCALE,
            curvature_plot: false,
            snap_to_grid: false,
        }
    }
}

/// The two schemes a new document compares: LS (uniform weights) and WLS (inverse distance).
pub fn default_schemes() -> Vec<ComparedScheme> {
    vec![
        ComparedScheme {
            name: "LS (uniform)".to_owned(),
            params: SchemeParams::default(),
            color: SCHEME_PALETTE[0],
            ..ComparedScheme::default()
        },
        ComparedScheme {
            name: "WLS (inverse distance)".to_owned(),
            params: SchemeParams::default().with_weight(Weight::Inverse { power: 1.0 }),
            color: SCHEME_PALETTE[1],
            ..ComparedScheme::default()
        },
    ]
}

pub(super) fn check_view(v: &ViewOptions) -> Result<(), String> {
    if !(v.comb_scale.is_finite() && v.comb_scale > 0.0 && v.comb_scale <= 1e9) {
        return Err(format!(
            "the comb scale must be a positive number up to 1e9, got {}",
            v.comb_scale
        ));
    }
    Ok(())
}

pub(super) fn check_finite(p: [f64; 2]) -> Result<(), String> {
    if p.iter().all(|&c| coordinate_ok(c)) {
        Ok(())
    } else {
        Err(coordinate_message())
    }
}

pub(super) fn check_points(points: &[[f64; 2]]) -> Result<(), String> {
    if points.len() > MAX_CONTROL_POINTS {
        return Err(format!(
            "{} control points, more than the limit of {MAX_CONTROL_POINTS}",
            points.len()
        ));
    }
    if let Some(i) = points
        .iter()
        .position(|p| !p.iter().all(|&c| coordinate_ok(c)))
    {
        return Err(format!("point {}: {}", i + 1, coordinate_message()));
    }
    Ok(())
}

pub(super) fn check_scheme(s: &ComparedScheme) -> Result<(), String> {
    if matches!(s.params.weight, Weight::Custom(_)) {
        return Err("custom weight functions cannot be stored in a project".to_owned());
    }
    Scheme::new(s.params.clone()).map_err(|e| e.to_string())?;
    if s.levels > MAX_LEVELS {
        return Err(format!("at most {MAX_LEVELS} levels, got {}", s.levels));
    }
    if s.start_level > MAX_START_LEVEL {
        return Err(format!(
            "the start level k₀ must be at most {MAX_START_LEVEL}, got {}",
            s.start_level
        ));
    }
    Ok(())
}

pub(super) fn check_noise(n: &NoiseSettings) -> Result<(), String> {
    // The panel's ranges: a file holds no other values than the panel can set.
    if !(0.0..=10.0).contains(&n.sigma) {
        return Err(format!(
            "the noise σ must be between 0 and 10, got {}",
            n.sigma
        ));
    }
    if !(n.outlier_fraction.is_finite() && (0.0..=1.0).contains(&n.outlier_fraction)) {
        return Err(format!(
            "the outlier fraction must be between 0 and 1, got {}",
            n.outlier_fraction
        ));
    }
    if !(0.0..=100.0).contains(&n.outlier_size) {
        return Err(format!(
            "the outlier size must be between 0 and 100, got {}",
            n.outlier_size
        ));
    }
    if !(3..=MAX_CONTROL_POINTS).contains(&n.count) {
        return Err(format!(
            "the sample count must be between 3 and {MAX_CONTROL_POINTS}, got {}",
            n.count
        ));
    }
    Ok(())
}

/// [`generate_samples`] of settings that are first checked as a document checks them (a
/// file's sample count of 10⁹ is refused before it is allocated).
pub fn checked_samples(n: &NoiseSettings) -> Result<Vec<[f64; 2]>, String> {
    check_noise(n)?;
    Ok(generate_samples(n))
}

/// Noisy samples as the generator's settings describe them.
pub fn generate_samples(n: &NoiseSettings) -> Vec<[f64; 2]> {
    let clean = n.curve.sample(n.count);
    let noise = wlsub_core::samples::Noise {
        sigma: n.sigma,
        outlier_fraction: n.outlier_fraction,
        outlier_size: n.outlier_size,
        seed: n.seed,
    };
    wlsub_core::samples::add_noise(&clean, &noise, n.curve.is_graph())
}

/// The name a scheme has until the user renames it: "LS (uniform)" for uniform weights (the
/// least squares schemes), "WLS (…)" with the weight for the others, each with the settings
/// that differ from the defaults (`ν = 4`, `p = 3`, an even window, `b = 3`, the basis) and
/// "robust (…)" before it when it refits robustly: a robust copy of "LS (uniform)" is not
/// called that too.
pub fn auto_name(params: &SchemeParams) -> String {
    let default = SchemeParams::default();
    let weight = match params.weight {
        Weight::Uniform => "uniform",
        Weight::Inverse { .. } => "inverse distance",
        Weight::Exponential { .. } => "exponential",
        Weight::Gaussian { .. } => "gaussian",
        Weight::Tricube { .. } => "tricube",
        Weight::Cosine => "cosine, non-stationary",
        Weight::Custom(_) => "custom",
    };
    let mut parts = vec![weight.to_owned()];
    if params.window != default.window {
        parts.push(match params.window {
            wlsub_core::WindowKind::Even => "even window".to_owned(),
            wlsub_core::WindowKind::Odd => "odd window".to_owned(),
        });
    }
    if params.nu != default.nu {
        parts.push(format!("ν = {}", params.nu));
    }
    if params.arity != default.arity {
        parts.push(format!("b = {}", params.arity));
    }
    match (params.basis.degree(), default.basis.degree()) {
        (Some(p), Some(d)) if p == d => {}
        (Some(p), _) => parts.push(format!("p = {p}")),
        (None, _) => parts.push(params.basis.to_string()),
    }
    let kind = if params.weight == Weight::Uniform {
        "LS"
    } else {
        "WLS"
    };
    let name = format!("{kind} ({})", parts.join(", "));
    match params.robust {
        wlsub_core::Robust::None => name,
        mode => format!("robust ({mode}) {name}"),
    }
}

#[cfg(test)]
mod name_tests {
    use super::*;

    /// Names follow the settings that differ from the defaults, so that two schemes of
    /// different settings are not named alike.
    #[test]
    fn auto_names_say_the_settings_that_differ() {
        assert_eq!(auto_name(&SchemeParams::default()), "LS (uniform)");
        let inverse = SchemeParams::default().with_weight(Weight::Inverse { power: 1.0 });
        assert_eq!(auto_name(&inverse), "WLS (inverse distance)");
        let robust = SchemeParams {
            robust: wlsub_core::Robust::Bisquare,
            ..SchemeParams::default().with_nu(8).with_degree(3)
        };
        assert_eq!(
            auto_name(&robust),
            "robust (bisquare) LS (uniform, ν = 8, p = 3)"
        );
    }
}
