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
//! instead of `m²`. The factors reproduce the rules to rounding (checked when the plan is made;
//! rules that do not factor, e.g. radial weights, are applied directly), and are used where
//! they cost less ([`pays`]): never at `m = 3`, where rank 2 costs as much as the 9 weights.
//!
//! **Mirrored rules.** With `b = 2` and symmetric weights (every weight function, product or
//! radial) the four plain rules of a window are mirror images of one another; they are then
//! applied in the window's mirror basis instead ([`super::mirror`]): `m²` multiply-adds for
//! the four new points of a window instead of `4 m²`, both new rows of a window at once. This
//! is preferred to the passes (fewer operations for every `m`); the shifted rules of open ends
//! stay direct.
//!
//! **Kernels.** Inside a row, both kinds read their rows (window rows, or passes) as flat
//! `f64`: the sum of a tap `(i, j)` over a block of window columns is one contiguous run
//! `rows[i][3 (g + j) + d]` over `x = 3 g + d`, so the compiler vectorises over `x`, with the
//! `b` rules of a window sharing each load, and the block's sums are then interleaved into the
//! `b` new points of each window. Every path computes each point by the same operations (each
//! sum from `0.0`, in the order of the plain loop), so sweeps, splits and local updates agree
//! bit for bit.

use std::ops::Range;

use nalgebra::DMatrix;

use super::MAX_WINDOW;
use super::mirror::{mirror_coefficients, mirrored_groups, mirrored_point};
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
    /// `b = 2` and the four plain rules mirror images of each other: the plain classes by
    /// their coefficients `k` in the mirror basis ([`super::mirror`]), the others by `weights`
    /// (laid out as [`Rules::Direct`]'s).
    Mirrored { weights: Vec<f64>, k: Vec<f64> },
}

/// The factors, `k` fastest so that the `r` terms of a node sit side by side.
#[derive(Clone, Debug)]
struct Factors {
    rank: usize,
    /// `s_{cu,k}[i]` is `rows[(cu m + i) r + k]`.
    rows: Vec<f64>,
    /// `t_{cu,cv,k}[j]` is `cols[((cu nv + cv) m + j) r + k]`: the `b` plain classes of a row
    /// class are one block.
    cols: Vec<f64>,
}

/// The largest rank applied as separable passes.
const MAX_RANK: usize = 4;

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
        let (nu, nv, m, b) = (u.classes.len(), v.classes.len(), u.width, v.arity);
        let plain = |cu: usize, cv: usize| &weights[(cu * nv + cv) * m2..][..m2];
        let mirror = (b == 2 && u.arity == 2)
            .then(|| mirror_coefficients(m, plain, FACTOR_TOLERANCE))
            .flatten();
        let rules = if let Some(k) = mirror {
            Rules::Mirrored { weights, k }
        } else {
            match factor(&weights, nu, nv, m).filter(|f| pays(f.rank, m, b)) {
                Some(f) => Rules::Separable(f),
                None => Rules::Direct(weights),
            }
        };
        Ok(TotalPlan { u, v, rules })
    }

    /// The rules are applied as sums of separable passes or in the mirror basis (to rounding,
    /// not bit for bit as the plain sums).
    #[cfg(test)]
    pub(super) fn is_factored(&self) -> bool {
        !matches!(self.rules, Rules::Direct(_))
    }

    /// The plain rules are applied in the mirror basis, both new rows of a window at once
    /// ([`TotalPlan::fill_pair`]).
    pub(super) fn is_mirrored(&self) -> bool {
        matches!(self.rules, Rules::Mirrored { .. })
    }

    /// Whether new rows `r` and `r + 1` are the two plain rows of one window.
    pub(super) fn pairs(&self, r: usize) -> bool {
        let (s, c) = self.u.point(r);
        self.is_mirrored() && c == 0 && r + 1 < self.u.out_len && self.u.point(r + 1) == (s, 1)
    }

    /// New rows `r` and `r + 1` ([`TotalPlan::pairs`]) into `out` (`2 ×` the new row length):
    /// the bits [`TotalPlan::fill_row`] gives each.
    pub(super) fn fill_pair(&self, src: &[[f64; 3]], r: usize, out: &mut [[f64; 3]]) {
        let (first, second) = out.split_at_mut(self.v.out_len);
        self.fill_rows(src, r, 0, first, Some(second));
    }

    /// New points `c0, …` of row `r` into `first` and, if `second` is given (`r` [pairs
    /// with](TotalPlan::pairs) `r + 1`), the same columns of row `r + 1`, with the bits of
    /// [`TotalPlan::fill_row`]; for plans of direct or mirrored rules.
    pub(super) fn fill_rows(
        &self,
        src: &[[f64; 3]],
        r: usize,
        c0: usize,
        first: &mut [[f64; 3]],
        second: Option<&mut [[f64; 3]]>,
    ) {
        // Plans of separable rules pass their rows through `prepare_row` instead.
        debug_assert!(!matches!(self.rules, Rules::Separable(_)));
        let (Rules::Mirrored { weights, k }, Some(second)) = (&self.rules, second) else {
            self.fill_row(src, r, c0, first, &[]);
            return;
        };
        let src_cols = self.v.n;
        let (su, _) = self.u.point(r);
        with_window_rows(src, src_cols, su, self.u.width, 0..src_cols, |rows| {
            self.mirrored_rows(weights, k, rows, c0, [Some(first), Some(second)]);
        });
    }

    /// Scratch points a row needs: `rank` passes along `u` of the coarse net's width.
    pub(super) fn temp_len(&self) -> usize {
        match &self.rules {
            Rules::Direct(_) | Rules::Mirrored { .. } => 0,
            Rules::Separable(f) => f.rank * self.v.n,
        }
    }

    /// The passes along `u` of new row `r` over the coarse columns `sources` into `temp`
    /// ([`TotalPlan::temp_len`] points), for [`TotalPlan::fill_row`] of the new points that read
    /// them (nothing to do for rules applied directly).
    ///
    /// Pass `k` is the row `temp[k n..(k + 1) n]` (`n` coarse columns), one contiguous sweep
    /// over the coordinates of the window rows: `T_k[c]_d = Σ_i s_k[i] p_{s+i, c, d}` (from
    /// `0.0`, `i` ascending).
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
        let (m, n, rank) = (self.u.width, self.v.n, f.rank);
        let (su, cu) = self.u.point(r);
        for (k, pass) in temp.chunks_exact_mut(n).take(rank).enumerate() {
            let mut s = [0.0; MAX_WINDOW];
            for (i, si) in s[..m].iter_mut().enumerate() {
                *si = f.rows[(cu * m + i) * rank + k];
            }
            for cols in sources.clone() {
                u_pass(src, n, su, &s[..m], cols, pass);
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
                    self.direct_row(weights, rows, cu, c0, out);
                });
            }
            Rules::Separable(f) => self.separable_row(f, temp, cu, c0, out),
            Rules::Mirrored { weights, k } => {
                with_window_rows(src, src_cols, su, self.u.width, 0..src_cols, |rows| {
                    if cu < 2 {
                        let mut outs = [None, None];
                        outs[cu] = Some(out);
                        self.mirrored_rows(weights, k, rows, c0, outs);
                    } else {
                        self.direct_row(weights, rows, cu, c0, out);
                    }
                });
            }
        }
    }

    /// New points `c0, …` of the plain new rows `outs[s]` (rule class `s` along `u`, the same
    /// columns in each) of the window rows `rows`: interior windows by the block kernel of the
    /// mirror basis, the other plain columns one point at a time by its one-point path, the
    /// shifted end columns by their rules `weights`.
    fn mirrored_rows(
        &self,
        weights: &[f64],
        k: &[f64],
        rows: &[&[[f64; 3]]],
        c0: usize,
        mut outs: [Option<&mut [[f64; 3]]>; 2],
    ) {
        let Some(len) = outs.iter().flatten().map(|o| o.len()).next() else {
            return;
        };
        let (m, nv) = (self.v.width, self.v.classes.len());
        let m2 = m * m;
        let (fs, fe) = (self.v.fast_start, self.v.fast_end());
        let c1 = c0 + len;
        let mut c = c0;
        while c < c1 {
            if c >= fs && c < fe && (c - fs).is_multiple_of(2) && c + 2 <= c1 {
                let g = (c - fs) / 2;
                let groups = (c1.min(fe) - c) / 2;
                let at = c - c0;
                let [a, b] = &mut outs;
                let span = at..at + 2 * groups;
                let a = a.as_deref_mut().map(|o| &mut o[span.clone()]);
                let b = b.as_deref_mut().map(|o| &mut o[span]);
                mirrored_groups(k, rows, g, groups, [a, b]);
                c += 2 * groups;
                continue;
            }
            let (sv, cv) = self.v.point(c);
            for (s, out) in outs.iter_mut().enumerate() {
                let Some(out) = out else { continue };
                out[c - c0] = if cv < 2 {
                    mirrored_point(k, rows, sv, s, cv)
                } else {
                    direct_point(&weights[(s * nv + cv) * m2..][..m2], rows, sv)
                };
            }
            c += 1;
        }
    }

    /// New points `c0, …` of a row of rule class `cu` along `u` from its passes along `u`:
    /// `Σ_k (Σ_j t_{βk}[j] T_k[s + j])`, each sum from `0.0` in ascending order.
    fn separable_row(
        &self,
        f: &Factors,
        passes: &[[f64; 3]],
        cu: usize,
        c0: usize,
        out: &mut [[f64; 3]],
    ) {
        let (m, b, r) = (self.v.width, self.v.arity, f.rank);
        let nv = self.v.classes.len();
        let (fs, fe) = (self.v.fast_start, self.v.fast_end());
        let rules = |cv: usize| &f.cols[(cu * nv + cv) * m * r..][..m * r];
        let plain = &f.cols[cu * nv * m * r..][..b * m * r];
        let c1 = c0 + out.len();
        let mut k = c0;
        while k < c1 {
            if k >= fs && k < fe && (k - fs).is_multiple_of(b) && k + b <= c1 {
                let g = (k - fs) / b;
                let groups = (c1.min(fe) - k) / b;
                let at = k - c0;
                separable_groups(plain, b, m, r, passes, g, &mut out[at..at + groups * b]);
                k += groups * b;
            } else {
                let (sv, cv) = self.v.point(k);
                out[k - c0] = separable_point(rules(cv), m, r, passes, sv);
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
                out[k - c0] = direct_point(&weights[(cu * nv + cv) * m2..][..m2], rows, sv);
                k += 1;
            }
        }
    }
}

/// One new point by the `m × m` rule `w` from the window of the rows `rows` from column `s`
/// (columns taken cyclically): `Σ_{i,j} w_ij p_{i, s+j}` from `0.0`, `(i, j)` in row-major order.
fn direct_point(w: &[f64], rows: &[&[[f64; 3]]], s: i64) -> [f64; 3] {
    let m = rows.len();
    let n = rows.first().map_or(0, |r| r.len()) as i64;
    let mut acc = [0.0; 3];
    for (i, row) in rows.iter().enumerate() {
        for j in 0..m {
            let p = row[(s + j as i64).rem_euclid(n) as usize];
            let wij = w[i * m + j];
            acc[0] += wij * p[0];
            acc[1] += wij * p[1];
            acc[2] += wij * p[2];
        }
    }
    acc
}

/// Whether rank-`r` passes cost less than the `m × m` rules: per new point and coordinate
/// `r m (1 + 1/b)` multiply-adds against `m²`, the passes' loops costing about 1.2 times as
/// many instructions per multiply-add (counted with callgrind, 64² net to 1024², `b = 2`:
/// `m = 3`, `r = 2`: passes 124M instructions, direct 117M; `m = 5`, `r = 2`: 148M, 205M).
fn pays(r: usize, m: usize, b: usize) -> bool {
    6 * r * m * (b + 1) < 5 * m * m * b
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
        // As the right factor of the tall transpose: row `q` of `Vᵀ` is column `q` of `U`.
        let svd = crate::svd::svd(a.transpose())?;
        let u = svd.v_t?.transpose();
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
    if rank == 0 || rank >= m || rank > MAX_RANK {
        return None;
    }
    let mut rows = vec![0.0; nu * m * rank];
    let mut cols = vec![0.0; nu * nv * m * rank];
    for (cu, (u, order)) in bases.iter().enumerate() {
        for (k, &q) in order[..rank].iter().enumerate() {
            for i in 0..m {
                rows[(cu * m + i) * rank + k] = u[(i, q)];
            }
            for cv in 0..nv {
                let w = &weights[(cu * nv + cv) * m2..][..m2];
                for j in 0..m {
                    cols[((cu * nv + cv) * m + j) * rank + k] =
                        (0..m).map(|i| u[(i, q)] * w[i * m + j]).sum();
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
                            rows[(cu * m + i) * rank + k]
                                * cols[((cu * nv + cv) * m + j) * rank + k]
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

/// One new point from the passes (`rank` rows of `n` columns, read cyclically) of the window
/// from column `s` and the rule `t` (`t[j r + k]`): `Σ_k (Σ_j t_k[j] T_k[s + j])`, each inner
/// sum from `0.0`, `j` ascending, and the outer one from `k = 0` in order.
fn separable_point(t: &[f64], m: usize, r: usize, passes: &[[f64; 3]], s: i64) -> [f64; 3] {
    let n = passes.len() / r;
    let mut acc = [[0.0; 3]; MAX_RANK];
    for j in 0..m {
        let c = (s + j as i64).rem_euclid(n as i64) as usize;
        for (k, a) in acc[..r].iter_mut().enumerate() {
            let x = passes[k * n + c];
            for d in 0..3 {
                a[d] += t[j * r + k] * x[d];
            }
        }
    }
    std::array::from_fn(|d| {
        let mut x = acc[0][d];
        for a in &acc[1..r] {
            x += a[d];
        }
        x
    })
}

/// Window columns `g0, g0 + 1, …` of the passes (`R` rows of `n` columns), `B` new points each
/// by the plain rules `rules` (`B` of `M R`, `[(β M + j) R + k]`): as [`separable_point`], over
/// the flat coordinates of a block of columns at a time (as [`total_groups_fixed`]).
fn separable_groups_fixed<const R: usize, const M: usize, const B: usize>(
    rules: &[f64],
    passes: &[[f64; 3]],
    g0: usize,
    out: &mut [[f64; 3]],
) {
    let groups = out.len() / B;
    let n = passes.len() / R;
    let rows: [&[f64]; R] =
        std::array::from_fn(|k| passes[k * n + g0..k * n + g0 + groups + M - 1].as_flattened());
    let t: [[[f64; M]; R]; B] = std::array::from_fn(|beta| {
        std::array::from_fn(|k| std::array::from_fn(|j| rules[(beta * M + j) * R + k]))
    });
    let mut sums = [[0.0; B]; 3 * BLOCK];
    let (blocks, _) = out.as_chunks_mut::<B>();
    for (q0, chunk) in (0..).step_by(BLOCK).zip(blocks.chunks_mut(BLOCK)) {
        let len = 3 * chunk.len();
        separable_block_sums::<R, M, B>(&t, &rows, 3 * q0, &mut sums[..len]);
        for (o, s) in chunk.iter_mut().zip(sums.as_chunks::<3>().0) {
            for (beta, p) in o.iter_mut().enumerate() {
                *p = [s[0][beta], s[1][beta], s[2][beta]];
            }
        }
    }
}

/// `out[x][β] = Σ_k (Σ_j t[β][k][j] rows[k][x0 + x + 3 j])`, as [`separable_point`].
#[inline(always)]
fn separable_block_sums<const R: usize, const M: usize, const B: usize>(
    t: &[[[f64; M]; R]; B],
    rows: &[&[f64]; R],
    x0: usize,
    out: &mut [[f64; B]],
) {
    let len = out.len();
    let taps: [[&[f64]; M]; R] =
        std::array::from_fn(|k| std::array::from_fn(|j| &rows[k][x0 + 3 * j..x0 + 3 * j + len]));
    for (x, o) in out.iter_mut().enumerate() {
        let mut acc = [[0.0; R]; B];
        for k in 0..R {
            for j in 0..M {
                let p = taps[k][j][x];
                for beta in 0..B {
                    acc[beta][k] += t[beta][k][j] * p;
                }
            }
        }
        for beta in 0..B {
            let mut v = acc[beta][0];
            for a in &acc[beta][1..] {
                v += a;
            }
            o[beta] = v;
        }
    }
}

/// Window columns `g0, g0 + 1, …` of the passes (`r` rows), `b` new points each by the plain
/// rules `rules` (`b` of `m r`).
fn separable_groups(
    rules: &[f64],
    b: usize,
    m: usize,
    r: usize,
    passes: &[[f64; 3]],
    g0: usize,
    out: &mut [[f64; 3]],
) {
    macro_rules! fixed {
        ($(($r:literal, $m:literal))*) => {
            match (r, m, b) {
                $(
                    ($r, $m, 2) => {
                        return separable_groups_fixed::<$r, $m, 2>(rules, passes, g0, out);
                    }
                    ($r, $m, 3) => {
                        return separable_groups_fixed::<$r, $m, 3>(rules, passes, g0, out);
                    }
                )*
                _ => {}
            }
        };
    }
    // The ranks and widths for which the passes pay (see `pays`) up to ν = 4.
    fixed!(
        (1, 2)(1, 3)(1, 4)(1, 5)(1, 6)(1, 7)(2, 4)(2, 5)(2, 6)(2, 7)(3, 5)(3, 6)(3, 7)(4, 7)(4, 8)(
            4, 9
        )
    );
    for (q, chunk) in out.chunks_exact_mut(b).enumerate() {
        for (beta, o) in chunk.iter_mut().enumerate() {
            let t = &rules[beta * m * r..(beta + 1) * m * r];
            *o = separable_point(t, m, r, passes, (g0 + q) as i64);
        }
    }
}

/// Window columns per block of the direct kernel: its accumulators and the block's sums stay
/// in registers and on the stack.
pub(super) const BLOCK: usize = 16;

/// Window columns `g0, g0 + 1, …` of the `M` window rows `rows`, `B` new points each, by the
/// plain rules `rules` (`B` of `M × M`).
///
/// The rows are read as flat `f64`: coordinate `d` of the window of column `q` is, for tap
/// `(i, j)`, `rows[i][3 (q + j) + d]`, so for fixed rules the sums over all coordinates of a
/// block of columns are one contiguous loop (vectorised over the flat index, each sum from `0.0`
/// over `(i, j)` in row-major order, as the plain loop), written to a block buffer per rule and
/// interleaved into `out`.
fn total_groups_fixed<const M: usize, const B: usize>(
    rules: &[f64],
    rows: &[&[[f64; 3]]],
    g0: usize,
    out: &mut [[f64; 3]],
) {
    let groups = out.len() / B;
    let rows: [&[f64]; M] =
        std::array::from_fn(|i| rows[i][g0..g0 + groups + M - 1].as_flattened());
    let (w, _) = rules.as_chunks::<M>();
    let w: [[[f64; M]; M]; B] =
        std::array::from_fn(|beta| std::array::from_fn(|i| w[beta * M + i]));
    let mut sums = [[0.0; B]; 3 * BLOCK];
    let (blocks, _) = out.as_chunks_mut::<B>();
    for (q0, chunk) in (0..).step_by(BLOCK).zip(blocks.chunks_mut(BLOCK)) {
        let len = 3 * chunk.len();
        block_sums::<M, B>(&w, &rows, 3 * q0, &mut sums[..len]);
        for (o, s) in chunk.iter_mut().zip(sums.as_chunks::<3>().0) {
            for (beta, p) in o.iter_mut().enumerate() {
                *p = [s[0][beta], s[1][beta], s[2][beta]];
            }
        }
    }
}

/// `out[t][β] = Σ_{i,j} w[β][i][j] rows[i][t0 + t + 3 j]`, each sum from `0.0` over `(i, j)` in
/// order.
#[inline(always)]
fn block_sums<const M: usize, const B: usize>(
    w: &[[[f64; M]; M]; B],
    rows: &[&[f64]; M],
    t0: usize,
    out: &mut [[f64; B]],
) {
    let len = out.len();
    let taps: [[&[f64]; M]; M] =
        std::array::from_fn(|i| std::array::from_fn(|j| &rows[i][t0 + 3 * j..t0 + 3 * j + len]));
    for (t, o) in out.iter_mut().enumerate() {
        let mut acc = [0.0; B];
        for i in 0..M {
            for j in 0..M {
                let p = taps[i][j][t];
                for beta in 0..B {
                    acc[beta] += w[beta][i][j] * p;
                }
            }
        }
        *o = acc;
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
            match (m, b) {
                $(
                    ($m, 2) => return total_groups_fixed::<$m, 2>(rules, rows, g0, out),
                    ($m, 3) => return total_groups_fixed::<$m, 3>(rules, rows, g0, out),
                )*
                _ => {}
            }
        };
    }
    widths!(2 3 4 5 6 7);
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sweep::testing::Rng;

    fn bits(v: &[[f64; 3]]) -> Vec<[u64; 3]> {
        v.iter().map(|p| p.map(f64::to_bits)).collect()
    }

    #[test]
    fn separable_blocks_match_the_per_point_sums_bit_for_bit() {
        let mut rng = Rng::new(21);
        for (r, m) in [
            (1, 2),
            (1, 3),
            (2, 3),
            (2, 4),
            (2, 5),
            (3, 5),
            (3, 7),
            (4, 7),
            (4, 9),
            (4, 11),
        ] {
            for b in [2, 3, 4] {
                let n = 3 * BLOCK + m + 5;
                let passes: Vec<[f64; 3]> = rng.points(r * n);
                let rules: Vec<f64> = (0..b * m * r).map(|_| rng.signed()).collect();
                let g0 = rng.below(4);
                let groups = n - m + 1 - g0;
                let mut got = vec![[f64::NAN; 3]; groups * b];
                separable_groups(&rules, b, m, r, &passes, g0, &mut got);
                let want: Vec<[f64; 3]> = (0..groups * b)
                    .map(|k| {
                        let t = &rules[(k % b) * m * r..][..m * r];
                        separable_point(t, m, r, &passes, (g0 + k / b) as i64)
                    })
                    .collect();
                assert_eq!(bits(&got), bits(&want), "r={r} m={m} b={b}");
            }
        }
    }

    #[test]
    fn direct_blocks_match_the_plain_sums_bit_for_bit() {
        let mut rng = Rng::new(22);
        for m in [2, 3, 5, 7, 8] {
            for b in [2, 3, 4] {
                let n = 2 * BLOCK + m + 3;
                let grid: Vec<[f64; 3]> = rng.points(m * n);
                let rows: Vec<&[[f64; 3]]> = grid.chunks_exact(n).collect();
                let rules: Vec<f64> = (0..b * m * m).map(|_| rng.signed()).collect();
                let g0 = rng.below(3);
                let groups = n - m + 1 - g0;
                let mut got = vec![[f64::NAN; 3]; groups * b];
                total_groups(&rules, b, m, &rows, g0, &mut got);
                for (k, g) in got.iter().enumerate() {
                    let (q, beta) = (g0 + k / b, k % b);
                    let mut want = [0.0; 3];
                    for i in 0..m {
                        for j in 0..m {
                            for d in 0..3 {
                                want[d] += rules[beta * m * m + i * m + j] * rows[i][q + j][d];
                            }
                        }
                    }
                    assert_eq!(g.map(f64::to_bits), want.map(f64::to_bits), "m={m} b={b}");
                }
            }
        }
    }
}
