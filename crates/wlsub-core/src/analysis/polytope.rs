//! The upper bound of the joint spectral radius by Guglielmi & Protasov's invariant polytope
//! algorithm: the polytope norm as a linear program (a dense two-phase simplex), the dominant
//! eigenvectors of the best products as the first vertices, and the closure under the
//! normalised transition matrices within a work budget.

use std::collections::VecDeque;
use std::time::Instant;

use nalgebra::{DMatrix, DVector};

/// The invariant-polytope refinement is only tried up to this matrix size.
const MAX_POLYTOPE_DIM: usize = 32;

/// Work accounting shared by the invariant polytope attempts.
pub(super) struct Budget {
    /// Multiply-adds spent so far.
    pub(super) work: f64,
    /// Wall-clock safety limit.
    pub(super) deadline: Instant,
    /// Set when the deadline stopped an attempt.
    pub(super) out_of_time: bool,
}

/// Minimises `Σ|λ_i|` subject to `Σ_i λ_i v_i = y` (the norm of `y` for the polytope
/// `conv(±v_i)`), by a two-phase dense simplex. `None` if `y` is not in the span of the `v_i` or
/// the iteration cap is hit. Adds the multiply-adds spent to `work`.
fn polytope_norm(vertices: &[DVector<f64>], y: &DVector<f64>, work: &mut f64) -> Option<f64> {
    let k = y.len();
    let n = vertices.len();
    let cols = 2 * n + k; // λ⁺, λ⁻, artificials
    let width = cols + 1; // right-hand side last
    let mut t = vec![0.0_f64; (k + 1) * width];
    *work += (2 * (k + 1) * width) as f64;
    let mut basis: Vec<usize> = (0..k).map(|i| 2 * n + i).collect();
    for i in 0..k {
        let sign = if y[i] < 0.0 { -1.0 } else { 1.0 };
        let row = &mut t[i * width..(i + 1) * width];
        for (j, v) in vertices.iter().enumerate() {
            row[j] = sign * v[i];
            row[n + j] = -sign * v[i];
        }
        row[2 * n + i] = 1.0;
        row[cols] = sign * y[i];
    }
    // Phase 1: minimise the sum of the artificials; objective row = -Σ constraint rows.
    for j in (0..2 * n).chain(std::iter::once(cols)) {
        let s: f64 = (0..k).map(|i| t[i * width + j]).sum();
        t[k * width + j] = -s;
    }
    let max_iter = 20 * (k + 2 * n) + 100;
    run_simplex(&mut t, &mut basis, k, width, 2 * n + k, max_iter, work)?;
    let y_scale = y
        .iter()
        .map(|x| x.abs())
        .sum::<f64>()
        .max(f64::MIN_POSITIVE);
    if -t[k * width + cols] > 1e-9 * y_scale {
        return None;
    }
    // Drive remaining artificials out of the basis where possible.
    for i in 0..k {
        if basis[i] >= 2 * n {
            // Pivot on the largest entry of the row; a row without one is redundant.
            let row = &t[i * width..i * width + 2 * n];
            let largest = row
                .iter()
                .enumerate()
                .max_by(|x, y| x.1.abs().total_cmp(&y.1.abs()))
                .filter(|(_, x)| x.abs() > 1e-12)
                .map(|(j, _)| j);
            if let Some(j) = largest {
                pivot(&mut t, &mut basis, k, width, i, j);
                *work += ((k + 1) * width) as f64;
            }
        }
    }
    // Phase 2: cost 1 on every λ⁺, λ⁻, artificials may no longer enter.
    for j in 0..width {
        let cb: f64 = (0..k)
            .filter(|&i| basis[i] < 2 * n)
            .map(|i| t[i * width + j])
            .sum();
        let c = if j < 2 * n { 1.0 } else { 0.0 };
        t[k * width + j] = c - cb;
    }
    run_simplex(&mut t, &mut basis, k, width, 2 * n, max_iter, work)?;
    let value = -t[k * width + cols];
    value.is_finite().then_some(value.max(0.0))
}

/// Simplex iterations on the tableau (`k` constraint rows, objective row `k`); columns
/// `0..allowed` may enter. Dantzig's rule, switching to Bland's (which cannot cycle) after a
/// while. `None` on unboundedness or when the cap is hit.
fn run_simplex(
    t: &mut [f64],
    basis: &mut [usize],
    k: usize,
    width: usize,
    allowed: usize,
    max_iter: usize,
    work: &mut f64,
) -> Option<()> {
    let rhs = width - 1;
    let bland_after = 4 * (k + allowed) + 20;
    for iteration in 0..max_iter {
        let obj = &t[k * width..k * width + allowed];
        let enter = if iteration < bland_after {
            obj.iter()
                .enumerate()
                .filter(|(_, r)| **r < -1e-12)
                .min_by(|x, y| x.1.total_cmp(y.1))
                .map(|(j, _)| j)
        } else {
            obj.iter().position(|&r| r < -1e-12)
        };
        let Some(enter) = enter else {
            return Some(());
        };
        let mut leave: Option<(usize, f64)> = None;
        for i in 0..k {
            let a = t[i * width + enter];
            if a > 1e-12 {
                let ratio = t[i * width + rhs].max(0.0) / a;
                leave = match leave {
                    Some((li, lr))
                        if lr < ratio - 1e-14 * lr.abs().max(1.0)
                            || ((ratio - lr).abs() <= 1e-14 * lr.abs().max(1.0)
                                && basis[li] < basis[i]) =>
                    {
                        Some((li, lr))
                    }
                    _ => Some((i, ratio)),
                };
            }
        }
        let (row, _) = leave?;
        pivot(t, basis, k, width, row, enter);
        *work += ((k + 1) * width) as f64;
    }
    None
}

/// Gauss–Jordan pivot on `(row, col)`.
fn pivot(t: &mut [f64], basis: &mut [usize], k: usize, width: usize, row: usize, col: usize) {
    let p = t[row * width + col];
    for x in &mut t[row * width..(row + 1) * width] {
        *x /= p;
    }
    let pivot_row: Vec<f64> = t[row * width..(row + 1) * width].to_vec();
    for i in 0..=k {
        if i != row {
            let f = t[i * width + col];
            if f != 0.0 {
                for (x, &pr) in t[i * width..(i + 1) * width].iter_mut().zip(&pivot_row) {
                    *x -= f * pr;
                }
            }
        }
    }
    basis[row] = col;
}

/// Orthonormal basis of the span of the vertices, grown by modified Gram–Schmidt.
struct SpanTracker {
    basis: Vec<DVector<f64>>,
}

impl SpanTracker {
    /// Adds `v` if it is (relatively) outside the current span; returns whether it was.
    fn add(&mut self, v: &DVector<f64>) -> bool {
        let norm = v.norm();
        if norm == 0.0 {
            return false;
        }
        let mut r = v / norm;
        for _ in 0..2 {
            for q in &self.basis {
                let d = q.dot(&r);
                r -= q * d;
            }
        }
        let rn = r.norm();
        if rn > 1e-9 {
            self.basis.push(r / rn);
            true
        } else {
            false
        }
    }
}

/// Smallest right singular vector of `m` (a null vector when `m` is singular).
fn null_vector(m: DMatrix<f64>) -> Option<DVector<f64>> {
    let n = m.nrows();
    let svd = nalgebra::linalg::SVD::try_new_unordered(m, false, true, f64::EPSILON, 200 * n)?;
    let v_t = svd.v_t?;
    let (imin, _) = svd
        .singular_values
        .iter()
        .enumerate()
        .min_by(|x, y| x.1.total_cmp(y.1))?;
    Some(v_t.row(imin).transpose())
}

/// A real basis (up to a few vectors) of the dominant eigenspace of `p`: for each eigenvalue of
/// (nearly) maximal modulus, its eigenvector if real, or the real and imaginary parts of its
/// eigenvector if complex. Each vector is scaled to unit ∞-norm.
fn dominant_vectors(p: &DMatrix<f64>) -> Vec<DVector<f64>> {
    let k = p.nrows();
    if k == 1 {
        return vec![DVector::from_element(1, 1.0)];
    }
    let Some(schur) = nalgebra::linalg::Schur::try_new(p.clone(), f64::EPSILON, 200 * k) else {
        return Vec::new();
    };
    let mut eig: Vec<nalgebra::Complex<f64>> =
        schur.complex_eigenvalues().iter().copied().collect();
    eig.sort_by(|x, y| y.norm().total_cmp(&x.norm()));
    let top = eig.first().map_or(0.0, |z| z.norm());
    if top == 0.0 || !top.is_finite() {
        return Vec::new();
    }
    let mut out: Vec<DVector<f64>> = Vec::new();
    // Conjugate pairs give the same real plane: only the upper half-plane member is used.
    for mu in eig
        .iter()
        .take_while(|z| z.norm() >= top * (1.0 - 1e-7))
        .filter(|z| z.im >= -1e-10 * top)
        .take(4)
    {
        if mu.im.abs() <= 1e-10 * top {
            let shifted = p - DMatrix::identity(k, k) * mu.re;
            out.extend(null_vector(shifted));
        } else {
            // (P - μ)(x + iy) = 0 as a real 2k × 2k system in (x, y).
            let (a, b) = (mu.re, mu.im);
            let m = DMatrix::from_fn(2 * k, 2 * k, |i, j| {
                let (bi, bj) = (i / k, j / k);
                let (ii, jj) = (i % k, j % k);
                let diag = if ii == jj { 1.0 } else { 0.0 };
                match (bi, bj) {
                    (0, 0) | (1, 1) => p[(ii, jj)] - a * diag,
                    (0, 1) => b * diag,
                    _ => -b * diag,
                }
            });
            if let Some(v) = null_vector(m) {
                out.push(v.rows(0, k).into_owned());
                out.push(v.rows(k, k).into_owned());
            }
        }
    }
    out.into_iter()
        .filter_map(|v| {
            let scale = v.amax();
            (scale > 1e-12 && scale.is_finite()).then(|| v / scale)
        })
        .collect()
}

/// Upper JSR bound from a polytope norm seeded with the dominant eigenvectors of the candidate
/// spectrum-maximising products (Guglielmi & Protasov's invariant polytope algorithm; complex
/// or multiple dominant eigenvalues contribute a real basis of their eigenspace, which can only
/// close with a positive slack).
///
/// With `γ = ρ*(1 + slack)`, `Ã_ε = T_ε/γ` and vertices `V`, `JSR ≤ γ max_{v∈V,ε} ‖Ã_ε v‖_V` as
/// soon as `V` spans; if every image lies in `conv(±V)` the polytope is invariant and
/// `JSR ≤ γ` (with `slack = 0`: `JSR = ρ*`). A positive slack makes the normalised JSR `< 1`
/// when `ρ*` is within that factor of the JSR, and then the construction terminates. Returns
/// `(bound, closed)`; stops after `work_cap` more multiply-adds or at the deadline.
pub(super) fn polytope_bound(
    mats: &[DMatrix<f64>],
    rho_star: f64,
    slack: f64,
    candidates: &[Vec<usize>],
    work_cap: f64,
    budget: &mut Budget,
) -> Option<(f64, bool)> {
    let k = mats.first()?.nrows();
    let gamma = rho_star * (1.0 + slack);
    if k > MAX_POLYTOPE_DIM || gamma <= 0.0 || !gamma.is_finite() {
        return None;
    }
    let cap = budget.work + work_cap;
    let scaled: Vec<DMatrix<f64>> = mats.iter().map(|m| m / gamma).collect();
    let mut vertices: Vec<DVector<f64>> = Vec::new();
    let mut span = SpanTracker { basis: Vec::new() };
    let mut queue: VecDeque<DVector<f64>> = VecDeque::new();
    for word in candidates {
        let mut p = DMatrix::identity(k, k);
        for &e in word {
            p = &scaled[e] * p;
        }
        for mut v in dominant_vectors(&p) {
            // The cycle v, Ã_{w_1} v, Ã_{w_2} Ã_{w_1} v, … (the eigenvectors of the rotations).
            for &e in word {
                span.add(&v);
                vertices.push(v.clone());
                queue.push_back(v.clone());
                v = &scaled[e] * v;
            }
        }
    }
    if vertices.is_empty() {
        return None;
    }
    let inside = 1.0 + 1e-9;
    loop {
        while let Some(x) = queue.front().cloned() {
            if Instant::now() > budget.deadline {
                budget.out_of_time = true;
                return None;
            }
            if budget.work > cap {
                break;
            }
            for m in &scaled {
                let y = m * &x;
                if y.amax() <= 1e-13 {
                    continue;
                }
                match polytope_norm(&vertices, &y, &mut budget.work) {
                    Some(norm) if norm <= inside => {}
                    _ => {
                        span.add(&y);
                        vertices.push(y.clone());
                        queue.push_back(y);
                    }
                }
            }
            queue.pop_front();
        }
        if !queue.is_empty() {
            break;
        }
        if span.basis.len() == k {
            return Some((gamma * inside, true));
        }
        // The span is a common invariant subspace: complete it with small coordinate vectors
        // so that the quotient is covered as well.
        for i in 0..k {
            let mut e = DVector::zeros(k);
            e[i] = 1e-3;
            if span.add(&e) {
                vertices.push(e.clone());
                queue.push_back(e);
            }
        }
    }
    // Out of budget: the processed vertices are mapped inside, bound the rest directly
    // (with a capped amount of extra work).
    if span.basis.len() < k {
        return None;
    }
    let mut worst = inside;
    for x in &queue {
        for m in &scaled {
            if budget.work > cap + 0.5 * work_cap || Instant::now() > budget.deadline {
                return None;
            }
            worst = worst.max(polytope_norm(&vertices, &(m * x), &mut budget.work)?);
        }
    }
    Some((gamma * worst, false))
}
