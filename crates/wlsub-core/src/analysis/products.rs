//! The transition matrices of a difference scheme and the lower bound of their joint spectral
//! radius: `max ρ(Π)^{1/L}` over all products up to the length a fixed work budget allows (one
//! word per rotation class), extended by a beam search from the best words.

use std::time::Instant;

use nalgebra::DMatrix;

/// Transition matrices larger than this are not multiplied out (only the k-step norms are used).
pub(super) const MAX_MATRIX_DIM: usize = 64;
/// Work cap (in multiply-adds) of the enumeration of products for the lower JSR bound.
const PRODUCT_WORK: f64 = 4.0e7;
/// Work cap of the beam search that extends the best products beyond the exhaustive length.
const BEAM_WORK: f64 = 5.0e7;
/// Number of words the beam search keeps.
const BEAM_WIDTH: usize = 32;
/// Bookkeeping cost of one product in that enumeration, in the same units.
const PRODUCT_OVERHEAD: f64 = 400.0;

/// The `b` transition matrices of the scheme with coefficients `c_0, …, c_N` (the index shift is
/// irrelevant): `(T_ε)_{l,l'} = c_{ε - l + b l'}`, `l, l' = 0..K`, `K = 1 + ⌈N/(b-1)⌉`.
///
/// They map the window `(f^k_{i-l'})_{l'}` to the window `(f^{k+1}_{bi+ε-l})_l`, so
/// `max_ε … ‖T_{ε_L}⋯T_{ε_1}‖_∞ = ‖S_c^L‖_∞` and their JSR is the growth rate of `S_c`.
/// Returns an empty list if `arity < 2`.
pub fn transition_matrices(coeffs: &[f64], arity: usize) -> Vec<DMatrix<f64>> {
    if arity < 2 {
        return Vec::new();
    }
    let n = coeffs.len().saturating_sub(1);
    let k = 1 + n.div_ceil(arity - 1);
    (0..arity)
        .map(|e| {
            DMatrix::from_fn(k, k, |l, lp| {
                let idx = e + arity * lp;
                idx.checked_sub(l)
                    .and_then(|i| coeffs.get(i))
                    .copied()
                    .unwrap_or(0.0)
            })
        })
        .collect()
}

/// Spectral radius via the real Schur form, capped by the ∞-norm (which bounds it).
fn spectral_radius(m: &DMatrix<f64>) -> Option<f64> {
    let norm = inf_norm(m);
    if m.nrows() == 1 {
        return Some(m[(0, 0)].abs());
    }
    let schur = nalgebra::linalg::Schur::try_new(m.clone(), f64::EPSILON, 200 * m.nrows())?;
    let rho = schur
        .complex_eigenvalues()
        .iter()
        .map(|z| z.norm())
        .fold(0.0, f64::max);
    rho.is_finite().then_some(rho.min(norm))
}

/// The ∞-norm (largest absolute row sum).
fn inf_norm(m: &DMatrix<f64>) -> f64 {
    m.row_iter()
        .map(|r| r.iter().map(|x| x.abs()).sum::<f64>())
        .fold(0.0, f64::max)
}

/// The largest spectral radius of the single transition matrices of `coeffs` (a lower bound of
/// their JSR), `None` where they are too large to form (see [`MAX_MATRIX_DIM`]) or a Schur
/// form fails.
pub(super) fn largest_single_radius(coeffs: &[f64], arity: usize) -> Option<f64> {
    if arity < 2 || 1 + coeffs.len().saturating_sub(1).div_ceil(arity - 1) > MAX_MATRIX_DIM {
        return None;
    }
    transition_matrices(coeffs, arity)
        .iter()
        .map(spectral_radius)
        .try_fold(0.0_f64, |best, r| r.map(|r| best.max(r)))
}

/// Whether the word is a Lyndon word (strictly smaller than all its proper rotations), i.e. the
/// canonical representative of a class of products with the same spectral radius.
fn is_lyndon(w: &[usize]) -> bool {
    let n = w.len();
    (1..n).all(|r| {
        for i in 0..n {
            let (x, y) = (w[i], w[(i + r) % n]);
            if x != y {
                return x < y;
            }
        }
        false
    })
}

/// Outcome of the product enumeration.
pub(super) struct ProductSearch {
    pub(super) lower: f64,
    pub(super) length: usize,
    /// Lyndon words attaining (nearly) the lower bound, shortest first.
    pub(super) candidates: Vec<Vec<usize>>,
    pub(super) exhausted: bool,
}

/// Spectral radii of all products of length `≤ L` (one per rotation class), `L` capped by
/// `max_len` and by [`PRODUCT_WORK`].
pub(super) fn search_products(
    mats: &[DMatrix<f64>],
    max_len: usize,
    deadline: Instant,
) -> ProductSearch {
    let b = mats.len();
    let k = mats.first().map_or(0, |m| m.nrows());
    let mut out = ProductSearch {
        lower: 0.0,
        length: 0,
        candidates: Vec::new(),
        exhausted: false,
    };
    if b == 0 || k == 0 || k > MAX_MATRIX_DIM {
        return out;
    }
    // Normalise so that long products neither overflow nor underflow early.
    let eta = mats.iter().map(inf_norm).fold(0.0, f64::max);
    if eta == 0.0 {
        return out;
    }
    let scaled: Vec<DMatrix<f64>> = mats.iter().map(|m| m / eta).collect();
    let k3 = (k * k * k) as f64;
    let (mut len, mut work) = (0, 0.0);
    while len < max_len.max(1) {
        let next = len + 1;
        let count = (b as f64).powi(next as i32);
        let cost = count * (2.0 * k3 + 30.0 * k3 / next as f64 + PRODUCT_OVERHEAD);
        if len > 0 && work + cost > PRODUCT_WORK {
            break;
        }
        work += cost;
        len = next;
    }
    let mut best: Vec<(f64, Vec<usize>)> = Vec::new();
    let mut stack: Vec<(DMatrix<f64>, Vec<usize>)> =
        (0..b).rev().map(|e| (scaled[e].clone(), vec![e])).collect();
    let mut visited = 0_usize;
    // Every word shorter than the shortest unvisited one has been examined.
    let mut complete_len = len;
    while let Some((p, w)) = stack.pop() {
        visited += 1;
        if visited.is_multiple_of(64) && Instant::now() > deadline {
            out.exhausted = true;
            let shortest = stack.iter().map(|x| x.1.len()).fold(w.len(), usize::min);
            complete_len = shortest - 1;
            break;
        }
        if is_lyndon(&w)
            && let Some(rho) = spectral_radius(&p)
        {
            let value = eta * rho.powf(1.0 / w.len() as f64);
            best.push((value, w.clone()));
            if best.len() > 64 {
                best.sort_by(|x, y| y.0.total_cmp(&x.0).then(x.1.len().cmp(&y.1.len())));
                best.truncate(16);
            }
        }
        if w.len() < len {
            for e in (0..b).rev() {
                let mut w2 = w.clone();
                w2.push(e);
                stack.push((&scaled[e] * &p, w2));
            }
        }
    }
    best.sort_by(|x, y| y.0.total_cmp(&x.0).then(x.1.len().cmp(&y.1.len())));
    if !out.exhausted && len < max_len {
        out.exhausted = beam_search(&scaled, eta, &mut best, max_len - len, deadline);
        best.sort_by(|x, y| y.0.total_cmp(&x.0).then(x.1.len().cmp(&y.1.len())));
    }
    out.lower = best.first().map_or(0.0, |x| x.0);
    out.candidates = best
        .iter()
        .take_while(|x| x.0 >= out.lower * (1.0 - 1e-9))
        .take(6)
        .map(|x| x.1.clone())
        .collect();
    out.length = complete_len;
    out
}

/// The rotation of `w` that is smallest lexicographically.
fn canonical_rotation(w: &[usize]) -> Vec<usize> {
    let n = w.len();
    (0..n)
        .map(|r| w[r..].iter().chain(&w[..r]).copied().collect::<Vec<_>>())
        .min()
        .unwrap_or_default()
}

/// Whether `w` is a power `u^r`, `r ≥ 2` (its spectral radius is that of `u`).
fn is_periodic(w: &[usize]) -> bool {
    let n = w.len();
    (1..n).any(|d| n.is_multiple_of(d) && (d..n).all(|i| w[i] == w[i - d]))
}

/// Extends the best words found so far (`best`, sorted) one letter at a time for `steps`
/// steps, keeping the [`BEAM_WIDTH`] aperiodic words of largest `ρ(Π)^{1/L}`; this reaches
/// products far longer than the exhaustive search (e.g. the families `T_0^n T_1` whose
/// spectral radii increase with `n` towards the JSR). Returns whether the deadline stopped it.
fn beam_search(
    scaled: &[DMatrix<f64>],
    eta: f64,
    best: &mut Vec<(f64, Vec<usize>)>,
    steps: usize,
    deadline: Instant,
) -> bool {
    let b = scaled.len();
    let k = scaled.first().map_or(0, |m| m.nrows());
    let product = |w: &[usize]| {
        w.iter()
            .fold(DMatrix::identity(k, k), |p, &e| &scaled[e] * p)
    };
    let mut beam: Vec<(Vec<usize>, DMatrix<f64>)> = best
        .iter()
        .take(BEAM_WIDTH)
        .map(|(_, w)| (w.clone(), product(w)))
        .collect();
    let k3 = (k * k * k) as f64;
    let step_cost = (BEAM_WIDTH * b) as f64 * (32.0 * k3 + PRODUCT_OVERHEAD);
    let mut work = 0.0;
    for _ in 0..steps {
        if work + step_cost > BEAM_WORK || beam.is_empty() {
            break;
        }
        if Instant::now() > deadline {
            return true;
        }
        work += step_cost;
        let mut next: Vec<(f64, Vec<usize>, DMatrix<f64>)> = Vec::new();
        for (w, p) in &beam {
            for (e, m) in scaled.iter().enumerate() {
                let mut w2 = w.clone();
                w2.push(e);
                if is_periodic(&w2) {
                    continue;
                }
                let q = m * p;
                if let Some(rho) = spectral_radius(&q) {
                    next.push((eta * rho.powf(1.0 / w2.len() as f64), w2, q));
                }
            }
        }
        next.sort_by(|x, y| y.0.total_cmp(&x.0));
        // Rotations have equal spectral radii: keep one word per rotation class.
        let mut seen: Vec<Vec<usize>> = Vec::new();
        next.retain(|(_, w, _)| {
            let c = canonical_rotation(w);
            let fresh = !seen.contains(&c);
            if fresh {
                seen.push(c);
            }
            fresh
        });
        next.truncate(BEAM_WIDTH);
        best.extend(
            next.iter()
                .take(4)
                .map(|(v, w, _)| (*v, canonical_rotation(w))),
        );
        beam = next.into_iter().map(|(_, w, q)| (w, q)).collect();
    }
    false
}
