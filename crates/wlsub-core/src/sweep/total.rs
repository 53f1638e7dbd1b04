//! Total-degree net steps: new point `(α, β)` of a window is its `m × m` rule `W` applied to
//! the window's `m × m` points.
//!
//! **Separable rules.** With product weights, rule `(α, β)` is
//! `W_ij = w_i(α) w_j(β) Σ_{a+c ≤ p} C_ac u_i^a v_j^c`: for a fixed row class `α` every rule
//! `W_{α,·}` lies in the span of the `p + 1` row vectors `w_i(α) u_i^a`. So the rules of a row
//! class factor as `W_{αβ} = Σ_k s_k ⊗ t_{βk}` with `r ≤ p + 1` row vectors `s_k` shared by
//! all `β` (from the SVD of the `m × (classes · m)` matrix of the row class's rules). A new row
//! is then `r` passes along `u` (`T_k[c] = Σ_i s_k[i] p_{s+i, c}`, contiguous over the row) and
//! per new point `Σ_k Σ_j t_{βk}[j] T_k[g + j]`: `r m (1 + 1/b)` multiply-adds per coordinate
//! instead of `m²`, in the loops of the tensor product and the curve sweep. The factors
//! reproduce the rules to rounding (checked when the plan is made; rules that do not factor,
//! e.g. radial weights, are applied directly). Every path computes each point by the same
//! operations, so sweeps, splits and local updates agree bit for bit.

use std::ops::Range;

use nalgebra::DMatrix;

use super::CHUNK;
use super::curve::{fill_groups, wrapped_dot};
use super::tensor::{u_pass, with_window_rows};
use crate::error::SchemeError;
use crate::layout::Axis;

/// Singular values below this fraction of the largest are dropped from a factorisation.
const RANK_TOLERANCE: f64 = 1e-14;

/// A factorisation is used only if it reproduces every rule weight to within this fraction of
/// the largest.
const FACTOR_TOLERANCE: f64 = 1e-14;

/// Total-degree step: the per-direction layouts and the rules of every class pair.
#[derive(Clone, Debug)]
pub(crate) struct TotalPlan {
    pub u: Axis,
    pub v: Axis,
    rules: Rules,
}

#[derive(Clone, Debug)]
enum Rules {
    /// The rule of classes `(cu, cv)` is `weights[(cu nv + cv) m²..][..m²]`, `nv` the v classes.
    Direct(Vec<f64>),
    /// `W_{cu,cv} = Σ_k s_{cu,k} ⊗ t_{cu,cv,k}`, `k < rank`.
    Separable(Factors),
}

#[derive(Clone, Debug)]
struct Factors {
    rank: usize,
    /// `s_{cu,k}` is `rows[(cu rank + k) m..][..m]`.
    rows: Vec<f64>,
    /// `t_{cu,cv,k}` is `cols[((cu rank + k) nv + cv) m..][..m]`: for fixed `(cu, k)` the
    /// classes in order, so the `b` plain ones are one block of rules.
    cols: Vec<f64>,
}

impl TotalPlan {
    /// The step of the layouts `u` (rows) and `v` (columns), with `rule(α, sx, β, sy)` the
    /// `m²` weights of new point `(α, β)` with the window shifted `(sx, sy)` nodes.
    pub fn new(
        u: Axis,
        v: Axis,
        mut rule: impl FnMut(usize, i64, usize, i64) -> Result<Vec<f64>, SchemeError>,
    ) -> Result<Self, SchemeError> {
        let m2 = u.width * v.width;
        let mut weights = Vec::with_capacity(u.classes.len() * v.classes.len() * m2);
        for &(alpha, sx) in &u.classes {
            for &(beta, sy) in &v.classes {
                weights.extend_from_slice(&rule(alpha, sx, beta, sy)?);
            }
        }
        let rules = match factor(&weights, u.classes.len(), v.classes.len(), u.width) {
            Some(f) => Rules::Separable(f),
            None => Rules::Direct(weights),
        };
        Ok(TotalPlan { u, v, rules })
    }

    /// The rules are applied as sums of separable passes.
    #[cfg(test)]
    pub(super) fn is_factored(&self) -> bool {
        matches!(self.rules, Rules::Separable(_))
    }

    /// Scratch points a row needs: `rank` temporary rows of the coarse net's width.
    pub(super) fn temp_len(&self) -> usize {
        match &self.rules {
            Rules::Direct(_) => 0,
            Rules::Separable(f) => f.rank * self.v.n,
        }
    }

    /// The passes along `u` of new row `r` over the coarse columns `sources` into `temp`
    /// ([`TotalPlan::temp_len`] points), for [`TotalPlan::fill_row`] of the new points that read
    /// them (nothing to do for rules applied directly).
    pub(super) fn prepare_row(
        &self,
        src: &[[f64; 3]],
        r: usize,
        sources: [Range<usize>; 2],
        temp: &mut [[f64; 3]],
    ) {
        let Rules::Separable(f) = &self.rules else {
            return;
        };
        let m = self.u.width;
        let (su, cu) = self.u.point(r);
        for (k, t) in temp.chunks_exact_mut(self.v.n).take(f.rank).enumerate() {
            let s = &f.rows[(cu * f.rank + k) * m..][..m];
            for cols in sources.clone() {
                u_pass(src, self.v.n, su, s, cols, t);
            }
        }
    }

    /// New points `c0, c0 + 1, …` of new row `r` into `out`, with `temp` as
    /// [`TotalPlan::prepare_row`] left it.
    pub(super) fn fill_row(
        &self,
        src: &[[f64; 3]],
        r: usize,
        c0: usize,
        out: &mut [[f64; 3]],
        temp: &[[f64; 3]],
    ) {
        if out.is_empty() {
            return;
        }
        let src_cols = self.v.n;
        let (su, cu) = self.u.point(r);
        match &self.rules {
            Rules::Direct(weights) => {
                with_window_rows(src, src_cols, su, self.u.width, 0..src_cols, |rows| {
                    self.direct_row(weights, rows, src_cols, cu, c0, out);
                });
            }
            Rules::Separable(f) => self.separable_row(f, temp, cu, c0, out),
        }
    }

    /// New points `c0, …` of a row of rule class `cu` along `u` from its passes along `u`
    /// (`temp`: `rank` rows of the coarse width): `Σ_k (Σ_j t_{βk}[j] T_k[s + j])`, each sum
    /// from `0.0`, in ascending order.
    fn separable_row(
        &self,
        f: &Factors,
        temp: &[[f64; 3]],
        cu: usize,
        c0: usize,
        out: &mut [[f64; 3]],
    ) {
        let src_cols = self.v.n;
        let m = self.v.width;
        let b = self.v.arity;
        let nv = self.v.classes.len();
        let (fs, fe) = (self.v.fast_start, self.v.fast_end());
        let pass = |k: usize| &temp[k * src_cols..(k + 1) * src_cols];
        let t = |k: usize, cv: usize| &f.cols[((cu * f.rank + k) * nv + cv) * m..][..m];
        let plain = |k: usize| &f.cols[(cu * f.rank + k) * nv * m..][..b * m];
        let c1 = c0 + out.len();
        let mut k = c0;
        let mut buf = [[0.0; 3]; CHUNK];
        let chunk_groups = (CHUNK / b).max(1);
        while k < c1 {
            if k >= fs && k < fe && (k - fs).is_multiple_of(b) && k + b <= c1 {
                let g = (k - fs) / b;
                let groups = ((c1.min(fe) - k) / b).min(chunk_groups);
                let at = k - c0;
                let o = &mut out[at..at + groups * b];
                fill_groups(plain(0), b, m, &pass(0)[g..g + groups + m - 1], o);
                for kk in 1..f.rank {
                    let x = &mut buf[..groups * b];
                    fill_groups(plain(kk), b, m, &pass(kk)[g..g + groups + m - 1], x);
                    for (o, x) in o.iter_mut().zip(x.iter()) {
                        o[0] += x[0];
                        o[1] += x[1];
                        o[2] += x[2];
                    }
                }
                k += groups * b;
            } else {
                let (sv, cv) = self.v.point(k);
                let mut acc = wrapped_dot(pass(0), sv, t(0, cv));
                for kk in 1..f.rank {
                    let x = wrapped_dot(pass(kk), sv, t(kk, cv));
                    acc[0] += x[0];
                    acc[1] += x[1];
                    acc[2] += x[2];
                }
                out[k - c0] = acc;
                k += 1;
            }
        }
    }

    /// New points `c0, …` of a row of rule class `cu` along `u` from its window rows `rows`,
    /// by the `m × m` rules.
    fn direct_row(
        &self,
        weights: &[f64],
        rows: &[&[[f64; 3]]],
        src_cols: usize,
        cu: usize,
        c0: usize,
        out: &mut [[f64; 3]],
    ) {
        let m = self.u.width;
        let m2 = m * m;
        let b = self.v.arity;
        let nv = self.v.classes.len();
        let (fs, fe) = (self.v.fast_start, self.v.fast_end());
        let inner = &weights[cu * nv * m2..(cu * nv + b) * m2];
        let c1 = c0 + out.len();
        let mut k = c0;
        while k < c1 {
            if k >= fs && k < fe && (k - fs).is_multiple_of(b) && k + b <= c1 {
                let g = (k - fs) / b;
                let groups = (c1.min(fe) - k) / b;
                total_groups(inner, b, m, rows, g, &mut out[k - c0..k - c0 + groups * b]);
                k += groups * b;
            } else {
                let (sv, cv) = self.v.point(k);
                let w = &weights[(cu * nv + cv) * m2..][..m2];
                let n = src_cols as i64;
                let mut acc = [0.0; 3];
                for (i, row) in rows.iter().enumerate() {
                    for j in 0..m {
                        let p = row[(sv + j as i64).rem_euclid(n) as usize];
                        let wij = w[i * m + j];
                        acc[0] += wij * p[0];
                        acc[1] += wij * p[1];
                        acc[2] += wij * p[2];
                    }
                }
                out[k - c0] = acc;
                k += 1;
            }
        }
    }
}

/// The factors of the rules `weights` (`nu × nv` rules of `m × m`) when they are separable
/// with fewer terms than `m` per row class, to within [`FACTOR_TOLERANCE`].
fn factor(weights: &[f64], nu: usize, nv: usize, m: usize) -> Option<Factors> {
    let m2 = m * m;
    let scale = weights.iter().fold(0.0f64, |a, w| a.max(w.abs()));
    if !scale.is_finite() || scale == 0.0 {
        return None;
    }
    // The row basis of each row class: the left singular vectors of [W_{cu,0} … W_{cu,nv-1}].
    let mut bases = Vec::with_capacity(nu);
    let mut rank = 0;
    for cu in 0..nu {
        let a = DMatrix::from_fn(m, nv * m, |i, q| {
            weights[(cu * nv + q / m) * m2 + i * m + q % m]
        });
        let svd = a.svd(true, false);
        let u = svd.u?;
        let top = svd.singular_values.max();
        let r = svd
            .singular_values
            .iter()
            .filter(|&&s| s > RANK_TOLERANCE * top)
            .count();
        rank = rank.max(r);
        // Columns in order of decreasing singular value.
        let mut order: Vec<usize> = (0..svd.singular_values.len()).collect();
        order.sort_by(|&x, &y| svd.singular_values[y].total_cmp(&svd.singular_values[x]));
        bases.push((u, order));
    }
    if rank == 0 || rank >= m {
        return None;
    }
    let mut rows = Vec::with_capacity(nu * rank * m);
    let mut cols = vec![0.0; nu * rank * nv * m];
    for (cu, (u, order)) in bases.iter().enumerate() {
        for &q in &order[..rank] {
            rows.extend((0..m).map(|i| u[(i, q)]));
        }
        for k in 0..rank {
            let s = &rows[(cu * rank + k) * m..][..m];
            for cv in 0..nv {
                let w = &weights[(cu * nv + cv) * m2..][..m2];
                let t = &mut cols[((cu * rank + k) * nv + cv) * m..][..m];
                for (j, tj) in t.iter_mut().enumerate() {
                    *tj = (0..m).map(|i| s[i] * w[i * m + j]).sum();
                }
            }
        }
    }
    // The factors must give back every weight.
    for cu in 0..nu {
        for cv in 0..nv {
            let w = &weights[(cu * nv + cv) * m2..][..m2];
            for i in 0..m {
                for j in 0..m {
                    let x: f64 = (0..rank)
                        .map(|k| {
                            rows[(cu * rank + k) * m + i]
                                * cols[((cu * rank + k) * nv + cv) * m + j]
                        })
                        .sum();
                    if (x - w[i * m + j]).abs() > FACTOR_TOLERANCE * scale {
                        return None;
                    }
                }
            }
        }
    }
    Some(Factors { rank, rows, cols })
}

fn total_groups_fixed<const M: usize>(
    rules: &[f64],
    b: usize,
    rows: &[&[[f64; 3]]],
    g0: usize,
    out: &mut [[f64; 3]],
) {
    let groups = out.len() / b;
    let rows: [&[[f64; 3]]; M] = std::array::from_fn(|i| &rows[i][g0..g0 + groups + M - 1]);
    let (w, _) = rules.as_chunks::<M>();
    for (q, chunk) in out.chunks_exact_mut(b).enumerate() {
        for (beta, o) in chunk.iter_mut().enumerate() {
            let w = &w[beta * M..(beta + 1) * M];
            let mut acc = [0.0; 3];
            for i in 0..M {
                let row = &rows[i][q..q + M];
                for j in 0..M {
                    acc[0] += w[i][j] * row[j][0];
                    acc[1] += w[i][j] * row[j][1];
                    acc[2] += w[i][j] * row[j][2];
                }
            }
            *o = acc;
        }
    }
}

/// Window columns `g0, g0 + 1, …` of the window rows `rows`, `b` new points each.
fn total_groups(
    rules: &[f64],
    b: usize,
    m: usize,
    rows: &[&[[f64; 3]]],
    g0: usize,
    out: &mut [[f64; 3]],
) {
    macro_rules! widths {
        ($($m:literal)*) => {
            match m {
                $($m => return total_groups_fixed::<$m>(rules, b, rows, g0, out),)*
                _ => {}
            }
        };
    }
    widths!(2 3 4 5 6 7 8 9 10 11);
    let m2 = m * m;
    for (q, chunk) in out.chunks_exact_mut(b).enumerate() {
        let g = g0 + q;
        for (beta, o) in chunk.iter_mut().enumerate() {
            let w = &rules[beta * m2..(beta + 1) * m2];
            let mut acc = [0.0; 3];
            for (i, row) in rows.iter().enumerate() {
                for j in 0..m {
                    let p = row[g + j];
                    let wij = w[i * m + j];
                    acc[0] += wij * p[0];
                    acc[1] += wij * p[1];
                    acc[2] += wij * p[2];
                }
            }
            *o = acc;
        }
    }
}
