//! The plain per-point loops the sweeps replaced, kept as the reference they must match bit
//! for bit.

use crate::error::SchemeError;
use crate::layout::open_layout_points;
use crate::robust::{self, Robust};
use crate::scheme::{self, Scheme};
use crate::surface::{Net, SurfaceScheme, axis_layout};

fn apply_rule<const D: usize>(rule: &[f64], window: &[[f64; D]]) -> [f64; D] {
    let mut out = [0.0; D];
    for (w, p) in rule.iter().zip(window) {
        for d in 0..D {
            out[d] += w * p[d];
        }
    }
    out
}

/// One curve step, point by point.
pub fn curve_step<const D: usize>(
    scheme: &Scheme,
    level: u32,
    points: &[[f64; D]],
    closed: bool,
    robust: Robust,
) -> Result<Vec<[f64; D]>, SchemeError> {
    let window = scheme.window();
    let rules = scheme.rules(level)?;
    let b = scheme.arity();
    let n = points.len();
    let first = window.first();
    let m = window.len();
    let mut out = Vec::new();
    let value = |rule: &[f64], alpha: usize, shift: i64, win: &[[f64; D]]| {
        if robust == Robust::None {
            return Ok(apply_rule(rule, win));
        }
        let params = scheme.params();
        let x = window.offset(params.arity, alpha) + shift as f64;
        let (design, kernel, eval) =
            scheme::curve_fit_problem(params, &params.basis, &window, x, rules.level);
        Ok(robust::robust_value(robust, &design, &kernel, &eval, rule, win).value)
    };
    if closed {
        let mut gathered = vec![[0.0; D]; m];
        for i in 0..n as i64 {
            for (l, g) in gathered.iter_mut().enumerate() {
                *g = points[(i + first + l as i64).rem_euclid(n as i64) as usize];
            }
            for (alpha, rule) in rules.rules.iter().enumerate() {
                out.push(value(&rule.weights, alpha, 0, &gathered)?);
            }
        }
        return Ok(out);
    }
    let anchor_lo = -first;
    let anchor_hi = n as i64 - 1 - (first + m as i64 - 1);
    for (i, alpha) in open_layout_points(window, b, n) {
        let anchor = i.clamp(anchor_lo, anchor_hi);
        let shift = i - anchor;
        let start = (anchor + first) as usize;
        let win = &points[start..start + m];
        let rule = scheme.shifted_rule(level, alpha, shift)?;
        out.push(value(&rule.weights, alpha, shift, win)?);
    }
    Ok(out)
}

/// Grid normals, point by point (the loop `grid_normals` had).
pub fn normals(
    rows: usize,
    cols: usize,
    p: &[[f64; 3]],
    wrap_u: bool,
    wrap_v: bool,
) -> Vec<[f64; 3]> {
    let sub = |a: [f64; 3], b: [f64; 3]| [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
    let cross = |a: [f64; 3], b: [f64; 3]| {
        [
            a[1] * b[2] - a[2] * b[1],
            a[2] * b[0] - a[0] * b[2],
            a[0] * b[1] - a[1] * b[0],
        ]
    };
    let normalized = |v: [f64; 3]| {
        let l = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
        (l > 1e-300 && l.is_finite()).then(|| [v[0] / l, v[1] / l, v[2] / l])
    };
    let at = |r: usize, c: usize| p[r * cols + c];
    let neighbours = |i: usize, n: usize, wrap: bool| -> (usize, usize) {
        if n < 2 {
            (i, i)
        } else if wrap {
            ((i + n - 1) % n, (i + 1) % n)
        } else {
            (i.saturating_sub(1), (i + 1).min(n - 1))
        }
    };
    let mut normals = Vec::with_capacity(p.len());
    for r in 0..rows {
        let (r0, r1) = neighbours(r, rows, wrap_u);
        for c in 0..cols {
            let (c0, c1) = neighbours(c, cols, wrap_v);
            let du = sub(at(r1, c), at(r0, c));
            let dv = sub(at(r, c1), at(r, c0));
            let n = normalized(cross(du, dv))
                .or_else(|| normalized(cross(sub(at(r1, c1), at(r, c)), sub(at(r, c1), at(r1, c)))))
                .unwrap_or([0.0, 0.0, 1.0]);
            normals.push(n);
        }
    }
    normals
}

/// One net step, as the separable column-then-row passes or the per-point bivariate sum.
pub fn net_step(scheme: &SurfaceScheme, level: u32, net: &Net) -> Result<Net, SchemeError> {
    match scheme.params().fit {
        crate::surface::SurfaceFit::Tensor => {
            let curve = scheme.curve_scheme();
            let mut cols_refined = Vec::new();
            for c in 0..net.cols {
                let column: Vec<[f64; 3]> = (0..net.rows).map(|r| net.at(r, c)).collect();
                cols_refined.push(curve_step(curve, level, &column, net.wrap_u, Robust::None)?);
            }
            let new_rows = cols_refined[0].len();
            let mut points = Vec::new();
            for r in 0..new_rows {
                let row: Vec<[f64; 3]> = cols_refined.iter().map(|col| col[r]).collect();
                points.extend(curve_step(curve, level, &row, net.wrap_v, Robust::None)?);
            }
            let new_cols = points.len() / new_rows;
            Ok(Net {
                rows: new_rows,
                cols: new_cols,
                points,
                wrap_u: net.wrap_u,
                wrap_v: net.wrap_v,
            })
        }
        crate::surface::SurfaceFit::Total => {
            let window = scheme.window();
            let b = scheme.params().curve.arity;
            let m = window.len();
            let u_axis = axis_layout(window, b, net.rows, net.wrap_u);
            let v_axis = axis_layout(window, b, net.cols, net.wrap_v);
            let wrap = |i: i64, n: usize| i.rem_euclid(n as i64) as usize;
            let mut points = Vec::new();
            for pu in &u_axis {
                for pv in &v_axis {
                    let rule = scheme.total_rule(level, pu.alpha, pu.shift, pv.alpha, pv.shift)?;
                    let mut acc = [0.0; 3];
                    for i in 0..m {
                        let r = wrap(pu.start + i as i64, net.rows);
                        for j in 0..m {
                            let c = wrap(pv.start + j as i64, net.cols);
                            let w = rule.weights[i * m + j];
                            let p = net.points[r * net.cols + c];
                            acc[0] += w * p[0];
                            acc[1] += w * p[1];
                            acc[2] += w * p[2];
                        }
                    }
                    points.push(acc);
                }
            }
            Ok(Net {
                rows: u_axis.len(),
                cols: v_axis.len(),
                points,
                wrap_u: net.wrap_u,
                wrap_v: net.wrap_v,
            })
        }
    }
}
