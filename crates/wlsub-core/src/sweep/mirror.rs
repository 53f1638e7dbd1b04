//! Total-degree rules of `b = 2` applied in the mirror basis of their window.
//!
//! **Why.** With `b = 2` a window makes four new points `(s, t)`, `s, t ∈ {0, 1}`, the plain
//! classes along `u` and `v`. Symmetric weights (every weight function of the paper, product or
//! radial) make their rules mirror images of each other: `W_{1t}[i][j] = W_{0t}[m−1−i][j]` and
//! `W_{s1}[i][j] = W_{s0}[i][m−1−j]`. In the basis
//!
//! ```text
//! e_i = p_i + p_{m−1−i}   (i < m/2, even under the mirror i → m−1−i)
//! c   = p_{m/2}           (odd m only, even)
//! o_i = p_i − p_{m−1−i}   (i < m/2, odd)
//! ```
//!
//! taken along both directions, every rule has the same coefficients `K` (from `W_00`), only
//! the signs of the odd parts change: with `X_{ab}` the sum of `K · folded window` over the
//! folds of parity `a` along `u` and `b` along `v`,
//!
//! ```text
//! p(s, t) = (X_ee ± X_oe) ± (X_eo ± X_oo)      (+ for class 0, − for class 1)
//! ```
//!
//! The four new points of a window then cost `m²` multiply-adds and the folds, instead of
//! `4 m²`: for the default `m = 3`, 7.5 flops per coordinate of a new point against 18. The
//! folds along `u` are shared by every window of the row pair, so both new rows of a pair are
//! computed together ([`crate::sweep::net`] asks for pairs).
//!
//! **Same bits on every path.** A new point is always computed by the same operations: the
//! folds (`a + b`, `a − b`), the parity sums over the folds in a fixed order (each from `0.0`),
//! then the two signed sums. The block kernel, vectorised over the flat coordinates of a block
//! of windows, and the one-point path (window columns taken cyclically) both run
//! [`parity_sums`] on the same operands, so sweeps, splits, streamed rows and local updates
//! agree bit for bit. The results equal the plain rules to rounding (`K` reproduces every
//! rule to `1e-14` of its largest weight, checked when the plan is made).

use super::total::BLOCK;

/// The longest window applied in the mirror basis (the kernels are compiled per length).
pub(super) const MAX_MIRROR: usize = 9;

/// A window's folds of rule parity `0` (even) or `1` (odd): the first `m/2 + m%2` are even.
#[inline(always)]
const fn parity(q: usize, m: usize) -> usize {
    (q >= m / 2 + m % 2) as usize
}

/// Fold `q` of the `m` values `p(0), …, p(m − 1)`.
#[inline(always)]
fn fold_at(m: usize, q: usize, p: impl Fn(usize) -> f64) -> f64 {
    let (h, c) = (m / 2, m % 2);
    if q < h {
        p(q) + p(m - 1 - q)
    } else if q < h + c {
        p(h)
    } else {
        let i = q - h - c;
        p(i) - p(m - 1 - i)
    }
}

/// The parity sums `X[2a + b] = Σ_{q, r} K[q][r] · fold_r(f(q, ·))` over fold `q` along `u` (of
/// parity `a`) and `r` along `v` (parity `b`), `f(q, j)` being fold `q` of window column `j`:
/// `q`, then `r` ascending, each sum from `0.0`.
#[inline(always)]
fn parity_sums<const M: usize>(k: &[[f64; M]; M], f: impl Fn(usize, usize) -> f64) -> [f64; 4] {
    let mut x = [0.0; 4];
    for (q, row) in k.iter().enumerate() {
        for (r, &w) in row.iter().enumerate() {
            let v = fold_at(M, r, |j| f(q, j));
            x[2 * parity(q, M) + parity(r, M)] += w * v;
        }
    }
    x
}

/// New point `(s, t)` from its window's parity sums.
#[inline(always)]
fn signed(x: &[f64; 4], s: usize, t: usize) -> f64 {
    let (u, v) = if s == 0 {
        (x[0] + x[2], x[1] + x[3])
    } else {
        (x[0] - x[2], x[1] - x[3])
    };
    if t == 0 { u + v } else { u - v }
}

/// The coefficients `K` (`m × m`, fold `q` along `u` by fold `r` along `v`) of the four plain
/// rules `rule(s, t)` (`m²` weights each, row-major) when they are mirror images of `rule(0, 0)`
/// to within `tolerance` of their largest weight, and `K` gives each of them back as closely.
pub(super) fn mirror_coefficients<'a>(
    m: usize,
    rule: impl Fn(usize, usize) -> &'a [f64],
    tolerance: f64,
) -> Option<Vec<f64>> {
    if !(2..=MAX_MIRROR).contains(&m) {
        return None;
    }
    let w = rule(0, 0);
    let scale = (0..4)
        .flat_map(|st| rule(st / 2, st % 2).iter())
        .fold(0.0f64, |a, x| a.max(x.abs()));
    if !scale.is_finite() || scale == 0.0 {
        return None;
    }
    let (h, c) = (m / 2, m % 2);
    // Coefficient of fold `q` of a weight vector `w(i)`: `(w_i ± w_{m−1−i}) / 2`, or `w_h`.
    let coef = |q: usize, w: &dyn Fn(usize) -> f64| -> f64 {
        if q < h {
            (w(q) + w(m - 1 - q)) / 2.0
        } else if q < h + c {
            w(h)
        } else {
            let i = q - h - c;
            (w(i) - w(m - 1 - i)) / 2.0
        }
    };
    let k: Vec<f64> = (0..m * m)
        .map(|qr| {
            let (q, r) = (qr / m, qr % m);
            coef(q, &|i| coef(r, &|j| w[i * m + j]))
        })
        .collect();
    // Weight `i` of a vector from its fold coefficients `κ(q)`: `κ(e_i) ± κ(o_i)`, or `κ(c)`.
    let back = |i: usize, kappa: &dyn Fn(usize) -> f64| -> f64 {
        if c == 1 && i == h {
            kappa(h)
        } else if i < h {
            kappa(i) + kappa(h + c + i)
        } else {
            let i = m - 1 - i;
            kappa(i) - kappa(h + c + i)
        }
    };
    for s in 0..2 {
        for t in 0..2 {
            let want = rule(s, t);
            for i in 0..m {
                for j in 0..m {
                    // Rule (s, t) is rule (0, 0) mirrored along u if s = 1, along v if t = 1.
                    let (a, b) = (
                        if s == 1 { m - 1 - i } else { i },
                        if t == 1 { m - 1 - j } else { j },
                    );
                    let got = back(a, &|q| back(b, &|r| k[q * m + r]));
                    if (got - want[i * m + j]).abs() > tolerance * scale {
                        return None;
                    }
                }
            }
        }
    }
    Some(k)
}

/// Window columns `g0, g0 + 1, …` of the `M` window rows `rows` (source columns from 0): the
/// new points `(s, 2 g + t)` of the requested rows `outs[s]` (`2` points per window each).
///
/// Per block of [`BLOCK`] windows the rows are folded along `u` once over the block's flat
/// coordinates, then each flat coordinate `x = 3 g + d` gets its parity sums and signed sums
/// (as [`parity_sums`] and [`signed`], vectorised over `x`), copied into the rows by window.
fn groups_fixed<const M: usize>(
    k: &[f64],
    rows: &[&[[f64; 3]]],
    g0: usize,
    groups: usize,
    mut outs: [Option<&mut [[f64; 3]]>; 2],
) {
    const SPAN: usize = 3 * (BLOCK + MAX_MIRROR - 1);
    let k: [[f64; M]; M] = std::array::from_fn(|q| std::array::from_fn(|r| k[q * M + r]));
    let flat: [&[f64]; M] =
        std::array::from_fn(|i| rows[i][g0..g0 + groups + M - 1].as_flattened());
    let mut folded = [[0.0; SPAN]; M];
    // The block's new points by row `s` and column class `t`, over the flat coordinates.
    let mut points = [[[0.0; 3 * BLOCK]; 2]; 2];
    for w0 in (0..groups).step_by(BLOCK) {
        let n = BLOCK.min(groups - w0);
        let (len, x0) = (3 * n, 3 * w0);
        let ext = len + 3 * (M - 1);
        for (q, f) in folded.iter_mut().enumerate() {
            for (x, v) in f[..ext].iter_mut().enumerate() {
                *v = fold_at(M, q, |i| flat[i][x0 + x]);
            }
        }
        let taps: [[&[f64]; M]; M] =
            std::array::from_fn(|q| std::array::from_fn(|j| &folded[q][3 * j..3 * j + len]));
        let [[p00, p01], [p10, p11]] = &mut points;
        for x in 0..len {
            let sums = parity_sums::<M>(&k, |q, j| taps[q][j][x]);
            p00[x] = signed(&sums, 0, 0);
            p01[x] = signed(&sums, 0, 1);
            p10[x] = signed(&sums, 1, 0);
            p11[x] = signed(&sums, 1, 1);
        }
        for (out, by_t) in outs.iter_mut().zip(&points) {
            let Some(out) = out else { continue };
            let (pairs, _) = out[2 * w0..2 * (w0 + n)].as_chunks_mut::<2>();
            for (w, pair) in pairs.iter_mut().enumerate() {
                for (p, row) in pair.iter_mut().zip(by_t) {
                    p.copy_from_slice(&row[3 * w..3 * w + 3]);
                }
            }
        }
    }
}

/// New point `(s, t)` of the window of the `M` rows `rows` from column `start` (columns taken
/// cyclically among the rows' `n`): the operations of [`groups_fixed`] for one point.
fn point_fixed<const M: usize>(
    k: &[f64],
    rows: &[&[[f64; 3]]],
    start: i64,
    s: usize,
    t: usize,
) -> [f64; 3] {
    let k: [[f64; M]; M] = std::array::from_fn(|q| std::array::from_fn(|r| k[q * M + r]));
    let n = rows[0].len() as i64;
    let col: [usize; M] = std::array::from_fn(|j| (start + j as i64).rem_euclid(n) as usize);
    std::array::from_fn(|d| {
        let x = parity_sums::<M>(&k, |q, j| fold_at(M, q, |i| rows[i][col[j]][d]));
        signed(&x, s, t)
    })
}

macro_rules! by_width {
    ($m:expr, $f:ident::<M>($($arg:expr),*)) => {
        match $m {
            2 => $f::<2>($($arg),*),
            3 => $f::<3>($($arg),*),
            4 => $f::<4>($($arg),*),
            5 => $f::<5>($($arg),*),
            6 => $f::<6>($($arg),*),
            7 => $f::<7>($($arg),*),
            8 => $f::<8>($($arg),*),
            9 => $f::<9>($($arg),*),
            m => unreachable!("no mirror kernel for windows of {m}"),
        }
    };
}

/// [`groups_fixed`] for the window length `k` was made for (`√k.len()`, at most
/// [`MAX_MIRROR`]).
pub(super) fn mirrored_groups(
    k: &[f64],
    rows: &[&[[f64; 3]]],
    g0: usize,
    groups: usize,
    outs: [Option<&mut [[f64; 3]]>; 2],
) {
    by_width!(rows.len(), groups_fixed::<M>(k, rows, g0, groups, outs))
}

/// [`point_fixed`] for the window length of `rows`.
pub(super) fn mirrored_point(
    k: &[f64],
    rows: &[&[[f64; 3]]],
    start: i64,
    s: usize,
    t: usize,
) -> [f64; 3] {
    by_width!(rows.len(), point_fixed::<M>(k, rows, start, s, t))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sweep::testing::Rng;

    fn bits(v: &[[f64; 3]]) -> Vec<[u64; 3]> {
        v.iter().map(|p| p.map(f64::to_bits)).collect()
    }

    /// Four mirror-image rules from a random `W_00`.
    fn mirrored_rules(rng: &mut Rng, m: usize) -> Vec<Vec<f64>> {
        let w: Vec<f64> = (0..m * m).map(|_| rng.signed()).collect();
        (0..4)
            .map(|st| {
                let (s, t) = (st / 2, st % 2);
                (0..m * m)
                    .map(|ij| {
                        let (i, j) = (ij / m, ij % m);
                        let a = if s == 1 { m - 1 - i } else { i };
                        let b = if t == 1 { m - 1 - j } else { j };
                        w[a * m + b]
                    })
                    .collect()
            })
            .collect()
    }

    #[test]
    fn mirror_basis_gives_the_plain_rules_to_rounding() {
        let mut rng = Rng::new(31);
        for m in 2..=MAX_MIRROR {
            let rules = mirrored_rules(&mut rng, m);
            let k = mirror_coefficients(m, |s, t| &rules[2 * s + t], 1e-14).expect("mirrored");
            let cols = 2 * BLOCK + m + 3;
            let grid: Vec<[f64; 3]> = rng.points(m * cols);
            let rows: Vec<&[[f64; 3]]> = grid.chunks_exact(cols).collect();
            let groups = cols - m + 1;
            let mut out = [
                vec![[f64::NAN; 3]; 2 * groups],
                vec![[f64::NAN; 3]; 2 * groups],
            ];
            let [a, b] = &mut out;
            mirrored_groups(&k, &rows, 0, groups, [Some(a), Some(b)]);
            for g in 0..groups {
                for (s, row) in out.iter().enumerate() {
                    for t in 0..2 {
                        let w = &rules[2 * s + t];
                        let mut want = [0.0; 3];
                        for i in 0..m {
                            for j in 0..m {
                                for d in 0..3 {
                                    want[d] += w[i * m + j] * rows[i][g + j][d];
                                }
                            }
                        }
                        let got = row[2 * g + t];
                        for d in 0..3 {
                            assert!(
                                (got[d] - want[d]).abs() < 1e-13,
                                "m={m} g={g} s={s} t={t}: {got:?} {want:?}"
                            );
                        }
                        // The one-point path gives the block kernel's bits.
                        let one = mirrored_point(&k, &rows, g as i64, s, t);
                        assert_eq!(one.map(f64::to_bits), got.map(f64::to_bits));
                    }
                }
            }
            // One row alone, from an offset: the same bits.
            let mut alone = vec![[f64::NAN; 3]; 2 * (groups - 1)];
            mirrored_groups(&k, &rows, 1, groups - 1, [None, Some(&mut alone)]);
            assert_eq!(bits(&alone), bits(&out[1][2..]), "m={m}");
        }
    }

    #[test]
    fn rules_that_are_not_mirror_images_are_refused() {
        let mut rng = Rng::new(32);
        for m in 2..=MAX_MIRROR {
            let mut rules = mirrored_rules(&mut rng, m);
            assert!(mirror_coefficients(m, |s, t| &rules[2 * s + t], 1e-14).is_some());
            rules[3][1] += 1e-9;
            assert!(mirror_coefficients(m, |s, t| &rules[2 * s + t], 1e-14).is_none());
        }
        let rules = mirrored_rules(&mut rng, MAX_MIRROR + 1);
        assert!(mirror_coefficients(MAX_MIRROR + 1, |s, t| &rules[2 * s + t], 1e-14).is_none());
    }
}
