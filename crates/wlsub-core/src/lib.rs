//! Weighted least squares (WLS) subdivision.
//!
//! Each refinement rule fits a function (a polynomial of degree `p`, or an exponential polynomial
//! for conics) by weighted least squares to `2ν+1` (odd) or `2ν` (even) consecutive control points
//! and evaluates it at `b` new points (Asghar, Mustafa, Khan, Mustafa 2024). The weight function
//! picks the scheme: uniform weights give the least squares schemes of Dyn, Heard, Hormann and
//! Sharon (2015). Surfaces use a bivariate fit over a grid window or a tensor product.
//!
//! Start reading at [`scheme`] (how a rule is made), then [`curve`] (refinement).

pub mod analysis;
pub mod basis;
pub mod curvature;
pub mod curve;
pub mod ends;
pub mod error;
pub mod exact;
pub mod fit;
pub mod io;
mod layout;
pub mod local;
pub mod mask;
pub mod mesh;
pub mod noise_study;
pub mod options;
pub mod orient;
pub mod output;
pub mod robust;
pub mod samples;
pub mod scheme;
pub mod scheme_analysis;
pub mod surface;
mod svd;
pub mod svg;
pub mod sweep;
mod vec3;
pub mod weight;
pub mod window;

pub use basis::Basis;
pub use curve::{RefineOptions, refine_curve, refine_curve_levels};
pub use ends::Ends;
pub use error::SchemeError;
pub use mask::Mask;
pub use options::{SchemeOptions, Wrap, option_text};
pub use robust::Robust;
pub use scheme::{CurveRules, Rule, Scheme, SchemeParams, Warning, curve_rules};
pub use surface::{Combine, SurfaceFit, SurfaceParams, SurfaceScheme, refine_surface};
pub use weight::{Weight, WeightFunction};
pub use window::{Window, WindowKind};

/// The default cap on the number of points a refinement may make.
pub const DEFAULT_MAX_POINTS: u64 = 50_000_000;
