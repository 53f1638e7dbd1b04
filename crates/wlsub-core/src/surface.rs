//! Surface schemes on quad grids, and the refinement of control nets.
//!
//! **Total-degree fits** (Section 3): fit `f(λ, δ) = Σ_{a+c ≤ p} c_{ac} λ^a δ^c` (3.12) by weighted
//! least squares over the `(2ν+1)²` or `(2ν)²` window and evaluate it at every pair
//! `(x_α, y_β)`: `b²` rules (the paper's (3.19) writes only the diagonal ones; NOTES.md item 4).
//! The weight of node `(λ, δ)` is the product `w(|x_α-λ|) w(|y_β-δ|)` (Remark 3.3 for the cosine)
//! or radial `w(√(dx² + dy²))`.
//!
//! **Tensor-product schemes** apply a curve rule along each grid direction; their rules are the
//! outer products `r_α ⊗ r_β`, and refinement is separable (one pass per direction).
//!
//! Grids are `rows × cols` points stored row-major; the first index runs along `x` (the rows
//! direction, `u`), the second along `y` (`v`). Each direction is open or closed (cylinder,
//! torus), with the same end rule as curves (see [`crate::curve`]).

use std::collections::HashMap;
use std::fmt;
use std::str::FromStr;
use std::sync::{Arc, Mutex};

use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};

use crate::basis::{Basis, total_degree_exponents};
use crate::curve::{self, RefineOptions};
use crate::error::SchemeError;
use crate::exact::{self, Rational};
use crate::fit;
use crate::layout::Axis;
use crate::robust::Robust;
use crate::scheme::{self, Scheme, SchemeParams, Warning, lock};
use crate::sweep::{CurvePlan, NetPlan, NormalSweep, Split, TensorPlan, TotalPlan};
use crate::weight::WeightValue;
use crate::window::Window;

mod stream;

pub use self::stream::{
    NET_BLOCK_POINTS, NetRows, RowBlock, net_block_rows, net_rows_block_points,
    net_rows_buffer_points, refine_net_rows,
};

/// Total-degree bivariate fit or tensor product of curve rules.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SurfaceFit {
    /// The bivariate fit of total degree `p` (3.12) (default).
    #[default]
    Total,
    /// The tensor product of the curve scheme.
    Tensor,
}

/// How the weights of the two directions combine.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Combine {
    /// `w(dx) · w(dy)` (default).
    #[default]
    Product,
    /// `w(√(dx² + dy²))`.
    Radial,
}

impl FromStr for SurfaceFit {
    type Err = SchemeError;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s.trim().to_ascii_lowercase().as_str() {
            "total" => Ok(SurfaceFit::Total),
            "tensor" => Ok(SurfaceFit::Tensor),
            o => Err(SchemeError::InvalidParameter(format!(
                "unknown surface fit {} (expected total or tensor)",
                crate::error::quote(o)
            ))),
        }
    }
}

impl FromStr for Combine {
    type Err = SchemeError;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s.trim().to_ascii_lowercase().as_str() {
            "product" => Ok(Combine::Product),
            "radial" => Ok(Combine::Radial),
            o => Err(SchemeError::InvalidParameter(format!(
                "unknown weight combination {} (expected product or radial)",
                crate::error::quote(o)
            ))),
        }
    }
}

impl fmt::Display for SurfaceFit {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            SurfaceFit::Total => "total",
            SurfaceFit::Tensor => "tensor",
        })
    }
}

impl fmt::Display for Combine {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Combine::Product => "product",
            Combine::Radial => "radial",
        })
    }
}

/// A surface scheme's parameters: the curve parameters plus how to go bivariate.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SurfaceParams {
    /// Weight, window, ν, b, basis (the degree is the total degree for [`SurfaceFit::Total`]).
    pub curve: SchemeParams,
    /// Total-degree fit or tensor product.
    pub fit: SurfaceFit,
    /// Product or radial weights (total-degree fits only).
    pub combine: Combine,
}

impl SurfaceParams {
    /// Checks the combination, with a message a user can act on.
    pub fn validate(&self) -> Result<Window, SchemeError> {
        if self.curve.robust != Robust::None {
            return Err(SchemeError::InvalidParameter(
                "the robust mode is available for curves and meshes, not for grid nets (refine the net as an OBJ mesh)".to_owned(),
            ));
        }
        if self.fit == SurfaceFit::Tensor && self.combine == Combine::Radial {
            return Err(SchemeError::InvalidParameter(
                "radial weights are for total-degree fits (--fit total); a tensor-product fit is a product of curve fits, so its weights are always products"
                    .to_owned(),
            ));
        }
        match self.fit {
            SurfaceFit::Tensor if self.curve.basis == Basis::TrigAuto => {
                Err(SchemeError::InvalidParameter(
                    "trig:auto takes ω = 2π/N from a closed curve of N points, so it is for \
                     curves; give a surface or a mesh trig:OMEGA (the frequency per spacing of \
                     its control points)"
                        .to_owned(),
                ))
            }
            SurfaceFit::Tensor => self.curve.validate(),
            SurfaceFit::Total => {
                crate::window::validate_arity(self.curve.arity)?;
                let window = self.curve.window()?;
                self.curve.weight.validate()?;
                let Basis::Polynomial { degree } = self.curve.basis else {
                    return Err(SchemeError::InvalidParameter(
                        "total-degree surface fits use polynomials; a tensor fit (--fit tensor, fit=\"tensor\" in Python, the panel's tensor product) takes other bases"
                            .to_owned(),
                    ));
                };
                let needed = (degree + 1) * (degree + 2) / 2;
                let have = window.len() * window.len();
                if needed > have || degree > 2 * window.len() - 2 {
                    return Err(SchemeError::DegreeTooHigh {
                        basis: format!("total degree {degree}"),
                        needed,
                        window: format!("{}×{} window", window.len(), window.len()),
                        have,
                    });
                }
                Ok(window)
            }
        }
    }

    /// One-line description.
    pub fn describe(&self) -> String {
        format!(
            "{} surface fit ({} weights), {}",
            self.fit,
            self.combine,
            self.curve.describe()
        )
    }
}

/// One surface rule: the weights of the window's `m × m` control points for one new point.
#[derive(Clone, Debug, PartialEq)]
pub struct SurfaceRule {
    /// The evaluation point `(x, y)` relative to the window's node `(0, 0)`.
    pub offset: [f64; 2],
    /// Row-major `m × m`: entry `[i·m + j]` multiplies `f_{window[i], window[j]}`.
    pub weights: Vec<f64>,
    /// The same in exact fractions, where rational.
    pub exact: Option<Vec<Rational>>,
    /// The condition number of the fit.
    pub condition: f64,
}

/// The `b²` rules of one level, ordered by `x` offset, then `y` offset.
#[derive(Clone, Debug, PartialEq)]
pub struct SurfaceRules {
    /// The level.
    pub level: u32,
    /// The arity.
    pub arity: usize,
    /// The per-axis window.
    pub window: Window,
    /// The per-axis nodes.
    pub nodes: Vec<i64>,
    /// Rule `α b + β` makes new point `(b i + α, b j + β)`.
    pub rules: Vec<SurfaceRule>,
    /// What a user should know.
    pub warnings: Vec<Warning>,
}

pub(crate) fn combine_weights(params: &SurfaceParams, dx: f64, dy: f64, level: u32) -> WeightValue {
    let w = &params.curve.weight;
    match params.combine {
        Combine::Radial => w.value((dx * dx + dy * dy).sqrt(), level),
        Combine::Product => match (w.value(dx, level), w.value(dy, level)) {
            (WeightValue::Finite(a), WeightValue::Finite(b)) => WeightValue::Finite(a * b),
            (WeightValue::Singular { order, scale }, WeightValue::Finite(f))
            | (WeightValue::Finite(f), WeightValue::Singular { order, scale }) => {
                WeightValue::Singular {
                    order,
                    scale: scale * f,
                }
            }
            (
                WeightValue::Singular {
                    order: o1,
                    scale: s1,
                },
                WeightValue::Singular {
                    order: o2,
                    scale: s2,
                },
            ) => WeightValue::Singular {
                order: o1 + o2,
                scale: s1 * s2,
            },
        },
    }
}

/// The rule of a total-degree fit at `(x, y)` (relative to node `(0, 0)`).
pub fn total_rule(
    params: &SurfaceParams,
    level: u32,
    x: f64,
    y: f64,
    exact_xy: Option<[Rational; 2]>,
    warnings: &mut Vec<Warning>,
) -> Result<SurfaceRule, SchemeError> {
    let window = params.validate()?;
    let degree = params.curve.basis.degree().unwrap_or(1);
    let exps = total_degree_exponents(degree);
    let nodes = window.nodes();
    let m = nodes.len();
    let c = window.centre();
    let h = 0.5 * (m as f64 - 1.0);
    let mono = |u: f64, v: f64, (a, b): (usize, usize)| u.powi(a as i32) * v.powi(b as i32);
    let mut design = DMatrix::zeros(m * m, exps.len());
    let mut weights = Vec::with_capacity(m * m);
    for (i, &l) in nodes.iter().enumerate() {
        for (j, &d) in nodes.iter().enumerate() {
            let (u, v) = ((l as f64 - c) / h, (d as f64 - c) / h);
            for (k, &e) in exps.iter().enumerate() {
                design[(i * m + j, k)] = mono(u, v, e);
            }
            weights.push(combine_weights(params, x - l as f64, y - d as f64, level));
        }
    }
    let eval = DVector::from_iterator(
        exps.len(),
        exps.iter().map(|&e| mono((x - c) / h, (y - c) / h, e)),
    );
    let fitted = fit::solve_rule_qr(&design, &weights, &eval).map_err(|f| {
        scheme::fit_error(
            f,
            format!(
                "{} at level {level}, (x, y) = ({x}, {y})",
                params.describe()
            ),
        )
    })?;
    let mut push = |w: Warning| {
        if !warnings.contains(&w) {
            warnings.push(w);
        }
    };
    if let Some(fit) = fitted.negative_weights {
        push(Warning::NegativeWeights { level, fit });
    }
    if fitted.singular_weights {
        push(Warning::Interpolates { level });
    }
    if fitted.condition > fit::WARN_CONDITION {
        push(Warning::Conditioning {
            level,
            condition: fitted.condition,
        });
    }
    let skipped = Warning::ExactSkipped { level };
    let exact_xy = exact_xy.filter(|_| !warnings.contains(&skipped));
    let exact = exact_xy.and_then(|xy| {
        let power = params.curve.weight.rational_power()?;
        let nodes_r: Vec<Vec<Rational>> = nodes
            .iter()
            .flat_map(|&l| {
                nodes
                    .iter()
                    .map(move |&d| vec![exact::ratio(l, 1), exact::ratio(d, 1)])
            })
            .collect();
        let exps_r: Vec<Vec<u32>> = exps
            .iter()
            .map(|&(a, b)| vec![a as u32, b as u32])
            .collect();
        let share = exact::MAX_COST / (params.curve.arity.max(1) as u64).pow(2);
        match params.combine {
            Combine::Product => exact::exact_rule_within(
                &nodes_r,
                &xy,
                &exps_r,
                power,
                &exact::product_weight(&xy, power),
                share,
            ),
            Combine::Radial => {
                let w = exact::radial_weight(&xy, power)?;
                exact::exact_rule_within(&nodes_r, &xy, &exps_r, power, &w, share)
            }
        }
        .map_err(|skip| {
            if skip == exact::ExactSkip::TooLarge && !warnings.contains(&skipped) {
                warnings.push(skipped.clone());
            }
        })
        .ok()
    });
    let weights = match &exact {
        Some(e) => e.iter().map(exact::to_f64).collect(),
        None => fitted.weights,
    };
    Ok(SurfaceRule {
        offset: [x, y],
        weights,
        exact,
        condition: fitted.condition,
    })
}

/// The `b²` rules of `params` at level `level`.
pub fn surface_rules(params: &SurfaceParams, level: u32) -> Result<SurfaceRules, SchemeError> {
    let window = params.validate()?;
    let b = params.curve.arity;
    let level = if params.curve.is_non_stationary() {
        level
    } else {
        0
    };
    let mut warnings = Vec::new();
    let mut rules = Vec::with_capacity(b * b);
    match params.fit {
        SurfaceFit::Tensor => {
            let curve = scheme::curve_rules(&params.curve, level)?;
            warnings.extend(curve.warnings.iter().cloned());
            for rx in &curve.rules {
                for ry in &curve.rules {
                    let weights = rx
                        .weights
                        .iter()
                        .flat_map(|a| ry.weights.iter().map(move |b| a * b))
                        .collect();
                    let exact = match (&rx.exact, &ry.exact) {
                        (Some(ex), Some(ey)) => Some(
                            ex.iter()
                                .flat_map(|a| ey.iter().map(move |b| a * b))
                                .collect(),
                        ),
                        _ => None,
                    };
                    rules.push(SurfaceRule {
                        offset: [rx.offset, ry.offset],
                        weights,
                        exact,
                        condition: rx.condition.max(ry.condition),
                    });
                }
            }
        }
        SurfaceFit::Total => {
            for alpha in 0..b {
                for beta in 0..b {
                    let (nx, d) = window.offset_fraction(b, alpha);
                    let (ny, _) = window.offset_fraction(b, beta);
                    rules.push(total_rule(
                        params,
                        level,
                        window.offset(b, alpha),
                        window.offset(b, beta),
                        Some([exact::ratio(nx, d), exact::ratio(ny, d)]),
                        &mut warnings,
                    )?);
                }
            }
        }
    }
    Ok(SurfaceRules {
        level,
        arity: b,
        window,
        nodes: window.nodes(),
        rules,
        warnings,
    })
}

/// What the rules of the levels `start…start + levels − 1` of `params` warn of (negative
/// weights, a badly conditioned fit, noise amplified), each once and at most eight: what
/// `wlsub mask --surface` says, for the command line and Python to say when they refine a net
/// (or a mesh, whose regular neighbourhoods are these rules).
pub fn applied_surface_warnings(params: &SurfaceParams, start: u32, levels: u32) -> Vec<String> {
    let mut said = Vec::new();
    // A stationary scheme has one set of rules.
    let last = if params.curve.is_non_stationary() {
        start.saturating_add(levels)
    } else {
        start.saturating_add(levels.min(1))
    };
    for level in start..last {
        let Ok(rules) = surface_rules(params, level) else {
            break;
        };
        for w in &rules.warnings {
            crate::ends::say_applied(&mut said, w);
        }
    }
    said
}

/// A control net: `rows × cols` points, row-major, each direction open or closed.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Net {
    /// Points along the first (`u`, `x`) direction.
    pub rows: usize,
    /// Points along the second (`v`, `y`) direction.
    pub cols: usize,
    /// `rows · cols` points, row-major.
    pub points: Vec<[f64; 3]>,
    /// Closed along the rows direction (`u`).
    pub wrap_u: bool,
    /// Closed along the columns direction (`v`).
    pub wrap_v: bool,
}

impl Net {
    /// A net; fails if the point count is not `rows · cols` or a point is not finite.
    pub fn new(
        rows: usize,
        cols: usize,
        points: Vec<[f64; 3]>,
        wrap_u: bool,
        wrap_v: bool,
    ) -> Result<Self, SchemeError> {
        if rows.checked_mul(cols) != Some(points.len()) {
            return Err(SchemeError::InvalidInput(format!(
                "a {rows}×{cols} grid needs {} points, got {}",
                rows.saturating_mul(cols),
                points.len()
            )));
        }
        if let Some(i) = points.iter().position(|p| p.iter().any(|c| !c.is_finite())) {
            return Err(SchemeError::InvalidInput(format!(
                "point {} of the net is not finite",
                i + 1
            )));
        }
        Ok(Net {
            rows,
            cols,
            points,
            wrap_u,
            wrap_v,
        })
    }

    /// The point at row `r`, column `c`.
    pub fn at(&self, r: usize, c: usize) -> [f64; 3] {
        self.points[r * self.cols + c]
    }
}

/// A refined surface as plain buffers for renderers and exporters.
#[derive(Clone, Debug, PartialEq)]
pub struct SurfaceMesh {
    /// Rows of the refined grid.
    pub rows: usize,
    /// Columns of the refined grid.
    pub cols: usize,
    /// Closed along `u`.
    pub wrap_u: bool,
    /// Closed along `v`.
    pub wrap_v: bool,
    /// `rows · cols` positions, row-major.
    pub positions: Vec<[f64; 3]>,
    /// Unit normals, one per position.
    pub normals: Vec<[f64; 3]>,
    /// The quads wind the other way, `[p(r,c), p(r,c+1), p(r+1,c+1), p(r+1,c)]`, and the
    /// normals are `−(∂u × ∂v)`: a mesh turned over by [`crate::orient::flip`], its positions
    /// still in grid order.
    pub reversed: bool,
}

impl SurfaceMesh {
    /// A mesh of the grid `positions` with normals computed from it.
    pub fn from_grid(
        rows: usize,
        cols: usize,
        positions: Vec<[f64; 3]>,
        wrap_u: bool,
        wrap_v: bool,
    ) -> Self {
        let normals = grid_normals(rows, cols, &positions, wrap_u, wrap_v);
        SurfaceMesh {
            rows,
            cols,
            wrap_u,
            wrap_v,
            positions,
            normals,
            reversed: false,
        }
    }

    /// The quads `[p(r,c), p(r+1,c), p(r+1,c+1), p(r,c+1)]` (the other way round, from the same
    /// first corner, where [`SurfaceMesh::reversed`]), counter-clockwise about the normal.
    pub fn quads(&self) -> Vec<[u32; 4]> {
        let (r_cells, c_cells) = (
            if self.wrap_u {
                self.rows
            } else {
                self.rows.saturating_sub(1)
            },
            if self.wrap_v {
                self.cols
            } else {
                self.cols.saturating_sub(1)
            },
        );
        let idx = |r: usize, c: usize| ((r % self.rows) * self.cols + (c % self.cols)) as u32;
        let mut quads = Vec::with_capacity(r_cells * c_cells);
        for r in 0..r_cells {
            for c in 0..c_cells {
                quads.push(self.wound([
                    idx(r, c),
                    idx(r + 1, c),
                    idx(r + 1, c + 1),
                    idx(r, c + 1),
                ]));
            }
        }
        quads
    }

    /// The grid quad `q` (`p(r,c), p(r+1,c), p(r+1,c+1), p(r,c+1)`) wound as the mesh's quads
    /// are: reversed from the same first corner where [`SurfaceMesh::reversed`].
    pub fn wound<T: Copy>(&self, q: [T; 4]) -> [T; 4] {
        if self.reversed {
            [q[0], q[3], q[2], q[1]]
        } else {
            q
        }
    }

    /// Two triangles per quad.
    pub fn triangles(&self) -> Vec<[u32; 3]> {
        self.quads()
            .iter()
            .flat_map(|q| [[q[0], q[1], q[2]], [q[0], q[2], q[3]]])
            .collect()
    }
}

/// Unit normals `∂u × ∂v` of a grid by central differences (one-sided at open ends); where the
/// grid is degenerate the normal of a neighbouring quad, or `+z`. Large grids use all threads.
pub fn grid_normals(
    rows: usize,
    cols: usize,
    p: &[[f64; 3]],
    wrap_u: bool,
    wrap_v: bool,
) -> Vec<[f64; 3]> {
    let mut normals = Vec::with_capacity(p.len());
    if rows.checked_mul(cols) != Some(p.len()) || p.is_empty() {
        return normals;
    }
    NormalSweep {
        rows,
        cols,
        points: p,
        wrap_u,
        wrap_v,
    }
    .run(&mut normals, Split::DEFAULT);
    normals
}

/// `(level, α, shift along u, β, shift along v)` of a cached total-degree rule.
type TotalRuleKey = (u32, usize, i64, usize, i64);

/// A surface scheme with its rules cached per level (and per shifted window at open ends).
#[derive(Debug)]
pub struct SurfaceScheme {
    params: SurfaceParams,
    window: Window,
    curve: Scheme,
    total: Mutex<HashMap<TotalRuleKey, Arc<SurfaceRule>>>,
}

impl SurfaceScheme {
    /// A surface scheme; fails with the reason if the parameters do not make one.
    pub fn new(params: SurfaceParams) -> Result<Self, SchemeError> {
        let window = params.validate()?;
        let curve_params = SchemeParams {
            // The curve scheme serves tensor products; for total fits only its window matters.
            basis: match params.fit {
                SurfaceFit::Tensor => params.curve.basis,
                SurfaceFit::Total => Basis::Polynomial { degree: 0 },
            },
            ..params.curve.clone()
        };
        let scheme = SurfaceScheme {
            params,
            window,
            curve: Scheme::new(curve_params)?,
            total: Mutex::new(HashMap::new()),
        };
        if scheme.params.fit == SurfaceFit::Total {
            scheme.total_rule(0, 0, 0, 0, 0)?;
        }
        Ok(scheme)
    }

    /// The parameters.
    pub fn params(&self) -> &SurfaceParams {
        &self.params
    }

    /// The per-axis window.
    pub fn window(&self) -> Window {
        self.window
    }

    /// The curve scheme of each direction (tensor products).
    pub fn curve_scheme(&self) -> &Scheme {
        &self.curve
    }

    /// The total-degree rule of new point `(α, β)` with the window shifted `(sx, sy)` nodes.
    pub fn total_rule(
        &self,
        level: u32,
        alpha: usize,
        sx: i64,
        beta: usize,
        sy: i64,
    ) -> Result<Arc<SurfaceRule>, SchemeError> {
        let level = if self.params.curve.is_non_stationary() {
            level
        } else {
            0
        };
        let key = (level, alpha, sx, beta, sy);
        if let Some(r) = lock(&self.total).get(&key) {
            return Ok(r.clone());
        }
        let b = self.params.curve.arity;
        let x = self.window.offset(b, alpha) + sx as f64;
        let y = self.window.offset(b, beta) + sy as f64;
        let rule = Arc::new(total_rule(
            &self.params,
            level,
            x,
            y,
            None,
            &mut Vec::new(),
        )?);
        lock(&self.total).insert(key, rule.clone());
        Ok(rule)
    }
}

/// Where the new points of one grid direction come from.
#[cfg(test)]
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct AxisPoint {
    /// The rule index `α`.
    pub alpha: usize,
    /// How far the window is shifted from the point (0 inside).
    pub shift: i64,
    /// The index of the window's first node (may be out of range for closed directions).
    pub start: i64,
}

/// The new points of one direction of `n` points (the reference loop's layout; the sweeps use
/// [`crate::sweep`]'s plans, which hold the same).
#[cfg(test)]
pub(crate) fn axis_layout(window: Window, arity: usize, n: usize, closed: bool) -> Vec<AxisPoint> {
    let first = window.first();
    if closed {
        return (0..n as i64)
            .flat_map(|i| {
                (0..arity).map(move |alpha| AxisPoint {
                    alpha,
                    shift: 0,
                    start: i + first,
                })
            })
            .collect();
    }
    let anchor_lo = -first;
    let anchor_hi = n as i64 - 1 - (first + window.len() as i64 - 1);
    crate::layout::open_layout_points(window, arity, n)
        .into_iter()
        .map(|(i, alpha)| {
            let anchor = i.clamp(anchor_lo, anchor_hi);
            AxisPoint {
                alpha,
                shift: i - anchor,
                start: anchor + first,
            }
        })
        .collect()
}

/// Checks that both directions of a net have a full window and that the refined grid fits the
/// cap; returns the refined `(rows, cols)`.
pub(crate) fn check_net(
    scheme: &SurfaceScheme,
    net: &Net,
    opts: &RefineOptions,
) -> Result<(usize, usize), SchemeError> {
    let window = scheme.window();
    for (n, what) in [
        (net.rows, "the net's rows direction"),
        (net.cols, "the net's columns direction"),
    ] {
        if n < window.len() {
            return Err(SchemeError::TooFewPoints {
                what: what.to_owned(),
                have: n,
                needed: window.len(),
                window: window.to_string(),
            });
        }
    }
    if net.rows.checked_mul(net.cols) != Some(net.points.len()) {
        return Err(SchemeError::InvalidInput(format!(
            "a {}×{} grid needs {} points, got {}",
            net.rows,
            net.cols,
            net.rows.saturating_mul(net.cols),
            net.points.len()
        )));
    }
    let b = scheme.params().curve.arity;
    let rows = curve::refined_len(window, b, net.rows, net.wrap_u, opts.levels);
    let cols = curve::refined_len(window, b, net.cols, net.wrap_v, opts.levels);
    curve::check_points(rows.saturating_mul(cols), opts)?;
    Ok((rows as usize, cols as usize))
}

/// The plan of one net step at level `level` for a `rows × cols` net (both `≥ m`, checked by
/// the caller): the curve plans of a tensor product, or the total-degree rules of every pair of
/// rule classes.
pub(crate) fn net_plan(
    scheme: &SurfaceScheme,
    level: u32,
    rows: usize,
    cols: usize,
    wrap_u: bool,
    wrap_v: bool,
) -> Result<NetPlan, SchemeError> {
    match scheme.params().fit {
        SurfaceFit::Tensor => {
            let curve = scheme.curve_scheme();
            Ok(NetPlan::Tensor(TensorPlan::new(
                CurvePlan::new(curve, level, rows, wrap_u, Robust::None)?,
                CurvePlan::new(curve, level, cols, wrap_v, Robust::None)?,
            )))
        }
        SurfaceFit::Total => {
            let (window, b) = (scheme.window(), scheme.params().curve.arity);
            let u = Axis::new(window, b, rows, wrap_u);
            let v = Axis::new(window, b, cols, wrap_v);
            let plan = TotalPlan::new(u, v, |alpha, sx, beta, sy| {
                Ok(scheme
                    .total_rule(level, alpha, sx, beta, sy)?
                    .weights
                    .clone())
            })?;
            Ok(NetPlan::Total(plan))
        }
    }
}

/// Refines a control net `opts.levels` times (`opts.closed` is ignored: the net says which
/// directions are closed).
pub fn refine_surface(
    scheme: &SurfaceScheme,
    net: &Net,
    opts: &RefineOptions,
) -> Result<SurfaceMesh, SchemeError> {
    let (rows, cols) = check_net(scheme, net, opts)?;
    // Reserved first, so that a surface whose normals do not fit fails before it is refined.
    let mut normals = curve::buffer(rows * cols)?;
    let grid = refine_net(scheme, net, opts)?;
    NormalSweep {
        rows: grid.rows,
        cols: grid.cols,
        points: &grid.points,
        wrap_u: net.wrap_u,
        wrap_v: net.wrap_v,
    }
    .run(&mut normals, Split::DEFAULT);
    Ok(SurfaceMesh {
        rows: grid.rows,
        cols: grid.cols,
        wrap_u: net.wrap_u,
        wrap_v: net.wrap_v,
        positions: grid.points,
        normals,
        reversed: false,
    })
}

/// Refines a control net `opts.levels` times and returns the finest net, without normals (the
/// positions of [`refine_surface`]).
///
/// Each step is one sweep over the new grid (separable for tensor products: a row along `u`
/// into a small temporary, then along `v`), in two ping-pong buffers: the memory held is the
/// final grid plus the one before it ([`crate::sweep::net_buffer_points`]). [`refine_net_rows`]
/// computes the same grid a block of rows at a time without holding it.
pub fn refine_net(
    scheme: &SurfaceScheme,
    net: &Net,
    opts: &RefineOptions,
) -> Result<Net, SchemeError> {
    refine_net_with(scheme, net, opts, Split::DEFAULT)
}

pub(crate) fn refine_net_with(
    scheme: &SurfaceScheme,
    net: &Net,
    opts: &RefineOptions,
    split: Split,
) -> Result<Net, SchemeError> {
    check_net(scheme, net, opts)?;
    if opts.levels == 0 {
        return Ok(net.clone());
    }
    let window = scheme.window();
    let b = scheme.params().curve.arity;
    let grid_len = |levels: u32| {
        curve::refined_len(window, b, net.rows, net.wrap_u, levels)
            * curve::refined_len(window, b, net.cols, net.wrap_v, levels)
    };
    let last = opts.levels;
    let mut a = curve::buffer(grid_len(last) as usize)?;
    let mut other = curve::buffer(if last >= 2 {
        grid_len(last - 1) as usize
    } else {
        0
    })?;
    let (mut rows, mut cols) = (net.rows, net.cols);
    for step in 0..last {
        let plan = net_plan(
            scheme,
            opts.start_level + step,
            rows,
            cols,
            net.wrap_u,
            net.wrap_v,
        )?;
        // The final level goes to `a`, the one before to `other`, and so on back.
        let into_a = (last - step - 1).is_multiple_of(2);
        let (src, dst): (&[[f64; 3]], &mut Vec<[f64; 3]>) = match (step, into_a) {
            (0, true) => (&net.points, &mut a),
            (0, false) => (&net.points, &mut other),
            (_, true) => (&other, &mut a),
            (_, false) => (&a, &mut other),
        };
        plan.run(src, dst, split);
        (rows, cols) = plan.out_dims();
    }
    drop(other);
    Ok(Net {
        rows,
        cols,
        points: a,
        wrap_u: net.wrap_u,
        wrap_v: net.wrap_v,
    })
}

/// One refinement step of a net.
pub fn refine_net_step(scheme: &SurfaceScheme, level: u32, net: &Net) -> Result<Net, SchemeError> {
    // The net's shape and windows only: a single step has no output cap, as before.
    let one_step = RefineOptions::default()
        .with_levels(1)
        .with_max_points(u64::MAX);
    check_net(scheme, net, &one_step)?;
    let plan = net_plan(scheme, level, net.rows, net.cols, net.wrap_u, net.wrap_v)?;
    let mut points = Vec::new();
    plan.run(&net.points, &mut points, Split::DEFAULT);
    let (rows, cols) = plan.out_dims();
    Ok(Net {
        rows,
        cols,
        points,
        wrap_u: net.wrap_u,
        wrap_v: net.wrap_v,
    })
}

/// The points of the buffers a net refinement ([`crate::surface::refine_net`]) holds at once:
/// the final grid's and the one before it (`levels ≥ 2`), plus the normals of
/// [`crate::surface::refine_surface`] when `normals` (which are made after the level before
/// has been freed, so only the larger of the two counts).
pub fn net_buffer_points(
    window: Window,
    arity: usize,
    rows: usize,
    cols: usize,
    wrap: (bool, bool),
    levels: u32,
    normals: bool,
) -> u128 {
    let grid = |l: u32| {
        curve::refined_len(window, arity, rows, wrap.0, l)
            .saturating_mul(curve::refined_len(window, arity, cols, wrap.1, l))
    };
    let last = grid(levels);
    let before = if levels >= 2 { grid(levels - 1) } else { 0 };
    let sweep = last.saturating_add(before);
    if normals {
        sweep.max(last.saturating_mul(2))
    } else {
        sweep
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sweep::normalized;
    use crate::weight::Weight;

    fn plane_net(rows: usize, cols: usize) -> Net {
        let pts = (0..rows)
            .flat_map(|r| {
                (0..cols).map(move |c| [r as f64, c as f64, 2.0 * r as f64 - c as f64 + 1.0])
            })
            .collect();
        Net::new(rows, cols, pts, false, false).expect("net")
    }

    /// `trig:auto` takes its frequency from a closed curve's point count, which a net (closed
    /// or not) and a mesh do not have: refused as such, with what to give instead.
    #[test]
    fn the_automatic_frequency_is_refused_for_surfaces_and_meshes() {
        let params = SurfaceParams {
            curve: SchemeParams::default().with_basis(Basis::TrigAuto),
            fit: SurfaceFit::Tensor,
            combine: Combine::Product,
        };
        let net = SurfaceScheme::new(params.clone())
            .expect_err("net")
            .to_string();
        let mesh = crate::mesh::MeshScheme::new(params)
            .expect_err("mesh")
            .to_string();
        for e in [net, mesh] {
            assert!(
                e.starts_with("trig:auto takes ω = 2π/N from a closed curve"),
                "{e}"
            );
            assert!(e.contains("give a surface or a mesh trig:OMEGA"), "{e}");
        }
    }

    #[test]
    fn planes_are_reproduced_by_both_fits() {
        for fit in [SurfaceFit::Total, SurfaceFit::Tensor] {
            let params = SurfaceParams {
                curve: SchemeParams::default().with_weight(Weight::Inverse { power: 1.0 }),
                fit,
                combine: Combine::Product,
            };
            let s = SurfaceScheme::new(params).expect("scheme");
            let mesh = refine_surface(
                &s,
                &plane_net(5, 6),
                &RefineOptions::default().with_levels(2),
            )
            .expect("refine");
            assert_eq!((mesh.rows, mesh.cols), (20, 24));
            for p in &mesh.positions {
                assert!(
                    (p[2] - (2.0 * p[0] - p[1] + 1.0)).abs() < 1e-11,
                    "{fit}: {p:?}"
                );
            }
            for n in &mesh.normals {
                let expect = normalized([-2.0, 1.0, 1.0]).expect("unit");
                assert!((0..3).all(|k| (n[k] - expect[k]).abs() < 1e-9), "{n:?}");
            }
        }
    }

    #[test]
    fn total_degree_one_is_not_the_tensor_product() {
        // NOTES.md item 4: {1, λ, δ} lacks the λδ term of the tensor product of two line fits.
        let base = SurfaceParams::default();
        let total = surface_rules(&base, 0).expect("total");
        let tensor = surface_rules(
            &SurfaceParams {
                fit: SurfaceFit::Tensor,
                ..base
            },
            0,
        )
        .expect("tensor");
        assert_eq!(total.rules.len(), 4);
        let differ = total.rules[0]
            .weights
            .iter()
            .zip(&tensor.rules[0].weights)
            .any(|(a, b)| (a - b).abs() > 1e-6);
        assert!(differ);
    }
}
