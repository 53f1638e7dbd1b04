//! Stencils: each new vertex as a fixed weighted sum of the old vertices of its chart.
//!
//! For a target `(f, v)` with chart position `p_v` and face centroid `c_f`, the chart is moved
//! so that the evaluation point `e = (p_v + c_f)/2` is the origin and turned so that `c_f − p_v`
//! points along the diagonal `(1, 1)` (on a grid: the identity, or a quarter turn, a symmetry of
//! the grid). Node `i` at `q_i` gets the scheme's kernel weight of the distance to `e`,
//! `w(|q_x|) w(|q_y|)` or `w(|q|)` ([`crate::surface::Combine`]). The product is the paper's
//! weight of grids, whose axes are the grid lines; a chart that is not a grid (about a face
//! that is not a quad, or a vertex not of four quads) has no such axes, and a product taken
//! along any pair depends on how the chart is turned and is singular for inverse-distance
//! weights wherever a node comes near an axis (each corner of a triangle got one third, so
//! every triangle collapsed to its centroid). Such charts take `w(|q|)`, which depends on the
//! distance alone (for Gaussian weights the two are the same). The basis is the total-degree
//! polynomials (or the tensor product of the curve basis) in `q`, and the stencil is the fit's
//! value at the origin: `r = v(0)ᵀ (VᵀWV)⁻¹ VᵀW`, solved by [`crate::fit`] (Householder QR of
//! `W^{1/2} V`). Where a neighbourhood has too few points for the basis (a triangle, the
//! boundary) the fit drops to the highest total degree it determines, down to a plane; where
//! not even a plane is determined (a weight so narrow that fewer than three points count) the
//! scheme is refused.

use nalgebra::{DMatrix, DVector};

use crate::basis::{Basis, total_degree_exponents};
use crate::error::SchemeError;
use crate::fit;
use crate::surface::{Combine, SurfaceFit, SurfaceParams, combine_weights};
use crate::weight::WeightValue;

use super::chart::{Chart, Target};

/// A target's stencil and the fit behind it (kept for robust refits).
#[derive(Clone, Debug, PartialEq)]
pub struct Stencil {
    /// One weight per chart vertex.
    pub weights: Vec<f64>,
    /// The design matrix (basis at the chart vertices).
    pub design: DMatrix<f64>,
    /// The kernel weight of each chart vertex.
    pub kernel: Vec<WeightValue>,
    /// The basis at the evaluation point.
    pub eval: DVector<f64>,
    /// The fit used a lower degree than asked, for lack of points.
    pub reduced: bool,
    /// The condition number of the fit.
    pub condition: f64,
}

/// The chart positions of `chart` in the frame of `target` (module docs).
pub fn target_frame(chart: &Chart, target: &Target) -> Vec<[f64; 2]> {
    let e = [
        0.5 * (target.vertex[0] + target.centre[0]),
        0.5 * (target.vertex[1] + target.centre[1]),
    ];
    let d = [
        target.centre[0] - target.vertex[0],
        target.centre[1] - target.vertex[1],
    ];
    let phi = std::f64::consts::FRAC_PI_4 - d[1].atan2(d[0]);
    // Snap quarter turns, so that a grid chart stays on integers (its rules are the grid's).
    let (mut s, mut c) = phi.sin_cos();
    for v in [&mut s, &mut c] {
        let r = v.round();
        if (*v - r).abs() < 1e-12 {
            *v = r;
        }
    }
    chart
        .positions
        .iter()
        .map(|p| {
            let (x, y) = (p[0] - e[0], p[1] - e[1]);
            [c * x - s * y, s * x + c * y]
        })
        .collect()
}

/// Whether the vertices of `chart` sit on an integer grid: the chart of a neighbourhood of
/// quads about vertices of four quads (or a part of one, at a boundary), whose axes are the
/// grid's, so that product weights `w(|q_x|) w(|q_y|)` mean what they mean on a control net.
fn is_grid(chart: &Chart) -> bool {
    let Some(&o) = chart.positions.first() else {
        return true;
    };
    let integral = |x: f64| (x - x.round()).abs() < 1e-9;
    chart
        .positions
        .iter()
        .all(|p| integral(p[0] - o[0]) && integral(p[1] - o[1]))
}

/// The fitting space of one stencil: total degree `degree`, or the tensor product of the curve
/// basis, in coordinates scaled by `h`.
struct Space<'a> {
    fit: SurfaceFit,
    basis: &'a Basis,
    degree: usize,
    h: f64,
    level: u32,
}

impl Space<'_> {
    /// The basis functions at `(x, y)`.
    fn row(&self, x: f64, y: f64, out: &mut Vec<f64>) {
        out.clear();
        match self.fit {
            SurfaceFit::Total => {
                for (a, b) in total_degree_exponents(self.degree) {
                    out.push((x / self.h).powi(a as i32) * (y / self.h).powi(b as i32));
                }
            }
            SurfaceFit::Tensor => {
                let (mut bx, mut by) = (Vec::new(), Vec::new());
                self.basis.eval_into(x, self.h, self.level, 2, &mut bx);
                self.basis.eval_into(y, self.h, self.level, 2, &mut by);
                for a in &bx {
                    for b in &by {
                        out.push(a * b);
                    }
                }
            }
        }
    }
}

/// The stencil of `target` in `chart` for `params` at `level` (module docs).
pub fn target_stencil(
    params: &SurfaceParams,
    level: u32,
    chart: &Chart,
    target: &Target,
) -> Result<Stencil, SchemeError> {
    let q = target_frame(chart, target);
    let h = q
        .iter()
        .map(|p| p[0].abs().max(p[1].abs()))
        .fold(0.0, f64::max)
        .max(1e-300);
    let radial;
    let weights = if params.combine == Combine::Product && !is_grid(chart) {
        radial = SurfaceParams {
            combine: Combine::Radial,
            ..params.clone()
        };
        &radial
    } else {
        params
    };
    let kernel: Vec<WeightValue> = q
        .iter()
        .map(|p| combine_weights(weights, -p[0], -p[1], level))
        .collect();
    let degree = params.curve.basis.degree().unwrap_or(2);
    // The asked space first, then total degrees downwards, to planes: a neighbourhood with too
    // few points for the basis (at a boundary) still gets a linear fit, but a weight so narrow
    // that fewer than three points count is refused, as for curves and nets, rather than
    // fitted by a constant (which puts every new vertex on an old one).
    let mut spaces = vec![(params.fit, degree)];
    for d in (degree.min(1)..=degree).rev() {
        if (SurfaceFit::Total, d) != spaces[0] {
            spaces.push((SurfaceFit::Total, d));
        }
    }
    let mut last = None;
    let mut row = Vec::new();
    for (k, &(fit_kind, d)) in spaces.iter().enumerate() {
        let space = Space {
            fit: fit_kind,
            basis: &params.curve.basis,
            degree: d,
            h,
            level,
        };
        space.row(0.0, 0.0, &mut row);
        let n = row.len();
        if n > q.len() {
            continue;
        }
        let eval = DVector::from_column_slice(&row);
        let mut design = DMatrix::zeros(q.len(), n);
        for (i, p) in q.iter().enumerate() {
            space.row(p[0], p[1], &mut row);
            for (j, v) in row.iter().enumerate() {
                design[(i, j)] = *v;
            }
        }
        match fit::solve_rule_qr(&design, &kernel, &eval) {
            Ok(rule) => {
                return Ok(Stencil {
                    weights: rule.weights,
                    design,
                    kernel,
                    eval,
                    reduced: k > 0,
                    condition: rule.condition,
                });
            }
            Err(e) => last = Some(e),
        }
    }
    Err(crate::scheme::fit_error(
        last.unwrap_or(fit::FitFailure::RankDeficient {
            rank: 0,
            needed: 1,
            weighted: 0,
            nodes: q.len(),
        }),
        format!(
            "{} at level {level}, a mesh neighbourhood of {} vertices (fitted down to a \
             plane)",
            params.describe(),
            q.len()
        ),
    ))
}
