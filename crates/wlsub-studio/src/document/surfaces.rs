//! The surface part of the document: a control net, the compared surface schemes and the 3D
//! view options.

use serde::{Deserialize, Serialize};
use wlsub_core::{
    Basis, Combine, Robust, SchemeParams, SurfaceFit, SurfaceParams, SurfaceScheme, Weight,
    WindowKind,
};

use super::limits::{
    MAX_NET_SIDE, MAX_START_LEVEL, MAX_SURFACE_LEVELS, MAX_SURFACE_NU, Rgba, SCHEME_PALETTE,
    coordinate_ok,
};
use super::meshes::MeshCage;

/// Which part of the editor is shown.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Workspace {
    /// Curves in the plane.
    #[default]
    Curves,
    /// Surfaces from control nets.
    Surfaces,
}

/// A control net: `rows × cols` points, row-major, each direction open or closed.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ControlNet {
    /// A name for exported objects.
    pub name: String,
    /// Rows.
    pub rows: usize,
    /// Columns.
    pub cols: usize,
    /// The points, row-major.
    pub points: Vec<[f64; 3]>,
    /// Whether the rows direction closes (the first row follows the last).
    pub wrap_u: bool,
    /// Whether the columns direction closes.
    pub wrap_v: bool,
}

impl ControlNet {
    /// Checks the shape and the numbers.
    pub fn validate(&self) -> Result<(), String> {
        if self.rows == 0 || self.cols == 0 {
            return Err("the net has no points".to_owned());
        }
        if self.rows > MAX_NET_SIDE || self.cols > MAX_NET_SIDE {
            return Err(format!(
                "a {}×{} net is larger than the limit of {MAX_NET_SIDE} per side",
                self.rows, self.cols
            ));
        }
        if self.rows * self.cols != self.points.len() {
            return Err(format!(
                "a {}×{} net needs {} points, it has {}",
                self.rows,
                self.cols,
                self.rows * self.cols,
                self.points.len()
            ));
        }
        if let Some(i) = self
            .points
            .iter()
            .position(|p| !p.iter().all(|&c| coordinate_ok(c)))
        {
            return Err(format!("point {} of the net is not finite", i + 1));
        }
        Ok(())
    }

    /// The core's net.
    pub fn to_core(&self) -> Result<wlsub_core::surface::Net, String> {
        wlsub_core::surface::Net::new(
            self.rows,
            self.cols,
            self.points.clone(),
            self.wrap_u,
            self.wrap_v,
        )
        .map_err(|e| e.to_string())
    }
}

/// One surface scheme in the comparison.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ComparedSurfaceScheme {
    /// The name in the view's caption.
    pub name: String,
    /// The parameters (always valid in a document).
    pub params: SurfaceParams,
    /// Refinement steps.
    pub levels: u32,
    /// The level `k0` of the first step (matters for non-stationary weights).
    pub start_level: u32,
    /// The surface colour.
    pub color: Rgba,
    /// Whether it is shown.
    pub visible: bool,
}

impl Default for ComparedSurfaceScheme {
    fn default() -> Self {
        ComparedSurfaceScheme {
            name: surface_auto_name(&SurfaceParams::default()),
            params: SurfaceParams::default(),
            levels: 3,
            start_level: 0,
            color: SCHEME_PALETTE[0],
            visible: true,
        }
    }
}

/// What the 3D views show.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SurfaceViewOptions {
    /// The shaded refined surface.
    pub shaded: bool,
    /// The refined surface's grid lines.
    pub wireframe: bool,
    /// The control net and its vertices.
    pub control_net: bool,
    /// Whether the views share one camera.
    pub link_cameras: bool,
}

impl Default for SurfaceViewOptions {
    fn default() -> Self {
        SurfaceViewOptions {
            shaded: true,
            wireframe: true,
            control_net: true,
            link_cameras: true,
        }
    }
}

/// The surface part of a project.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SurfaceDocument {
    /// The control net (refined when there is no control mesh).
    pub net: ControlNet,
    /// The control mesh: when set, it is what the schemes refine and the views edit.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub mesh: Option<MeshCage>,
    /// The compared schemes.
    pub schemes: Vec<ComparedSurfaceScheme>,
    /// The view options.
    pub view: SurfaceViewOptions,
}

impl Default for SurfaceDocument {
    fn default() -> Self {
        SurfaceDocument {
            net: ControlNet::default(),
            mesh: None,
            schemes: default_surface_schemes(),
            view: SurfaceViewOptions::default(),
        }
    }
}

impl SurfaceDocument {
    /// Checks the net and the schemes.
    pub fn validate(&self) -> Result<(), String> {
        self.net.validate()?;
        if let Some(mesh) = &self.mesh {
            mesh.validate()
                .map_err(|e| format!("the control mesh: {e}"))?;
        }
        if self.schemes.is_empty() {
            return Err("no surface scheme".to_owned());
        }
        for (i, s) in self.schemes.iter().enumerate() {
            check_surface_scheme(s, self.mesh.is_some())
                .map_err(|e| format!("surfaces.schemes[{i}] ('{}'): {e}", s.name))?;
        }
        Ok(())
    }

    /// The control vertices the views edit: the mesh's when there is one, else the net's.
    pub fn control_points(&self) -> &[[f64; 3]] {
        match &self.mesh {
            Some(m) => &m.vertices,
            None => &self.net.points,
        }
    }

    /// The command that moves control vertices `indices` by `delta` (mesh or net).
    pub fn move_command(&self, indices: Vec<usize>, delta: [f64; 3]) -> super::Command {
        if self.mesh.is_some() {
            super::Command::MoveMeshPoints { indices, delta }
        } else {
            super::Command::MoveNetPoints { indices, delta }
        }
    }
}

/// Checks a surface scheme's parameters and levels, for a control mesh (`mesh`: binary
/// schemes, robust fits allowed) or a net.
pub fn check_surface_scheme(s: &ComparedSurfaceScheme, mesh: bool) -> Result<(), String> {
    if matches!(s.params.curve.weight, Weight::Custom(_)) {
        return Err("custom weight functions cannot be stored in a project".to_owned());
    }
    // Every setting that is refused says why: a second one typed while the first is still
    // refused is named beside it.
    let mut refused = Vec::new();
    if s.params.curve.nu == 0 {
        refused.push(format!(
            "ν must be between 1 and {MAX_SURFACE_NU} for surfaces, got 0"
        ));
    } else if s.params.curve.nu > MAX_SURFACE_NU {
        refused.push(format!(
            "at most ν = {MAX_SURFACE_NU} for surfaces (a window of {0} × {0} points; wider fits \
             take seconds each change), got {1}",
            match s.params.curve.window {
                wlsub_core::WindowKind::Odd => 2 * MAX_SURFACE_NU + 1,
                wlsub_core::WindowKind::Even => 2 * MAX_SURFACE_NU,
            },
            s.params.curve.nu
        ));
    } else {
        let scheme = if mesh {
            wlsub_core::mesh::MeshScheme::new(s.params.clone()).map(drop)
        } else {
            SurfaceScheme::new(s.params.clone()).map(drop)
        };
        if let Err(e) = scheme {
            refused.push(e.to_string());
        }
    }
    if s.levels > MAX_SURFACE_LEVELS {
        refused.push(format!(
            "at most {MAX_SURFACE_LEVELS} surface levels (each level makes 4 times the points), \
             got {}",
            s.levels
        ));
    }
    if s.start_level > MAX_START_LEVEL {
        refused.push(format!(
            "the start level k₀ must be at most {MAX_START_LEVEL}, got {}",
            s.start_level
        ));
    }
    if refused.is_empty() {
        Ok(())
    } else {
        Err(refused.join("; "))
    }
}

/// The name a surface scheme has until it is given another one: "LS surface (uniform, 3×3,
/// total degree 1)" for uniform weights, "WLS surface (inverse distance, …)" with the weight
/// for the others, then the window (its size on a grid), the fit and whatever else differs
/// from the usual.
pub fn surface_auto_name(params: &SurfaceParams) -> String {
    let c = &params.curve;
    let weight = match c.weight {
        Weight::Uniform => "uniform".to_owned(),
        Weight::Inverse { power: 1.0 } => "inverse distance".to_owned(),
        Weight::Inverse { power } => format!("inverse distance, power {power}"),
        Weight::Exponential { .. } => "exponential".to_owned(),
        Weight::Gaussian { .. } => "gaussian".to_owned(),
        Weight::Tricube { .. } => "tricube".to_owned(),
        Weight::Cosine => "cosine, non-stationary".to_owned(),
        Weight::Custom(_) => "custom".to_owned(),
    };
    let side = match c.window {
        WindowKind::Odd => 2 * c.nu + 1,
        WindowKind::Even => 2 * c.nu,
    };
    let fit = match (params.fit, &c.basis) {
        (SurfaceFit::Total, Basis::Polynomial { degree }) => format!("total degree {degree}"),
        (SurfaceFit::Tensor, Basis::Polynomial { degree }) => format!("tensor degree {degree}"),
        (_, Basis::Trig { .. } | Basis::TrigAuto) => "trigonometric".to_owned(),
        (_, Basis::Hyperbolic { .. }) => "hyperbolic".to_owned(),
    };
    let mut parts = vec![weight, format!("{side}×{side}"), fit];
    if params.fit == SurfaceFit::Total && params.combine == Combine::Radial {
        parts.push("radial weights".to_owned());
    }
    if c.arity != 2 {
        parts.push(format!("b = {}", c.arity));
    }
    let kind = if c.weight == Weight::Uniform {
        "LS"
    } else {
        "WLS"
    };
    let robust = match c.robust {
        Robust::None => "",
        Robust::Bisquare => "robust (bisquare) ",
        Robust::L1 => "robust (L1) ",
    };
    format!("{robust}{kind} surface ({})", parts.join(", "))
}

/// The names earlier releases gave surface schemes once, when their defaults and presets made
/// them; a project that still has one of them gets the automatic name when it is read, so that
/// its names follow the settings too.
pub const EARLIER_SURFACE_NAMES: [&str; 11] = [
    "LS surface",
    "LS surface (uniform, total degree 1)",
    "WLS surface (inverse distance, total degree 1)",
    "LS 16-point (uniform, total degree 1)",
    "WLS 16-point (1/d, total degree 1)",
    "WLS surface (1/d, 3×3, total degree 1)",
    "WLS surface (1/d, 5×5, total degree 1)",
    "LS mesh (uniform, 2x2 face window, total degree 1)",
    "WLS mesh (1/d, vertex ring, total degree 1)",
    "WLS mesh (4x4 window, total degree 2)",
    "robust WLS mesh (bisquare, 4x4 window, total degree 2)",
];

/// LS against WLS (inverse distance), total-degree fits of degree 1 over 3×3 windows.
pub fn default_surface_schemes() -> Vec<ComparedSurfaceScheme> {
    [
        (Weight::Uniform, SCHEME_PALETTE[0]),
        (Weight::Inverse { power: 1.0 }, SCHEME_PALETTE[1]),
    ]
    .map(|(weight, color)| {
        let params = SurfaceParams {
            curve: SchemeParams::default().with_weight(weight),
            fit: SurfaceFit::Total,
            combine: Combine::Product,
        };
        ComparedSurfaceScheme {
            name: surface_auto_name(&params),
            params,
            color,
            ..ComparedSurfaceScheme::default()
        }
    })
    .into()
}
