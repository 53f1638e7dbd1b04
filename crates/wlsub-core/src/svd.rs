//! The singular value decomposition, checked.
//!
//! nalgebra's SVD (0.35) now and then returns factors that do not reproduce their matrix
//! (dimforge/nalgebra#1172): on a well-conditioned 220 × 6 weighted design of a robust mesh fit
//! (`tests/data/nalgebra-svd-failure.txt`, condition 40) its second singular value was 2.44066
//! where LAPACK finds 2.43030, `‖U Σ Vᵀ − A‖` was 2.6e-2 of `‖A‖_F` = 14.2, and the refined vertex
//! moved by 2e-3. So every decomposition is checked, its factors against the matrix and
//! against orthonormality, and one that fails is redone by one-sided Jacobi rotations
//! (Hestenes), slower but accurate to working precision on any matrix.

use nalgebra::linalg::SVD;
use nalgebra::{DMatrix, DVector, Dyn};

/// The largest `‖U Σ Vᵀ − A‖_F / ‖A‖_F` and `|UᵀU − I|`, `|VVᵀ − I|` entry accepted, per
/// `√(rows · cols)` (a backward stable SVD is a few ulps per entry).
const TOLERANCE: f64 = 64.0 * f64::EPSILON;

/// Sweeps of the Jacobi fallback; each pass makes every pair of columns orthogonal, and the
/// iteration converges quadratically (a handful of sweeps in practice).
const JACOBI_SWEEPS: usize = 60;

/// The thin SVD of `a` (`U` is `m × k`, `Vᵀ` is `k × n`, `k = min(m, n)`; the singular values
/// in no particular order), or None if `a` has entries that are not finite (or, what no
/// finite matrix has shown, neither method gives factors that hold).
pub(crate) fn svd(a: DMatrix<f64>) -> Option<SVD<f64, Dyn, Dyn>> {
    if !crate::fit::all_finite(&a) {
        return None;
    }
    let fast = a.clone().svd(true, true);
    if factors_hold(&a, &fast) {
        return Some(fast);
    }
    let slow = jacobi(&a)?;
    factors_hold(&a, &slow).then_some(slow)
}

/// The singular values of `a` (see [`svd`]).
pub(crate) fn singular_values(a: DMatrix<f64>) -> Option<DVector<f64>> {
    svd(a).map(|s| s.singular_values)
}

/// Whether `s` reproduces `a` and its `U` and `V` are orthonormal (the columns of `U` whose
/// singular value is not negligible: those of zero singular values are arbitrary).
fn factors_hold(a: &DMatrix<f64>, s: &SVD<f64, Dyn, Dyn>) -> bool {
    let (Some(u), Some(v_t)) = (&s.u, &s.v_t) else {
        return false;
    };
    let sigma = &s.singular_values;
    if !(crate::fit::all_finite(u)
        && crate::fit::all_finite(v_t)
        && sigma.iter().all(|v| v.is_finite() && *v >= 0.0))
    {
        return false;
    }
    let (m, n) = a.shape();
    let tolerance = TOLERANCE * ((m * n) as f64).sqrt().max(1.0);
    // Compared at unit scale, where the sums of squares neither overflow nor underflow.
    let k = unit_scale(a);
    let a = a * k;
    let size = a.norm();
    if size == 0.0 {
        return sigma.iter().all(|v| *v == 0.0);
    }
    let mut us = u.clone();
    for (j, sv) in sigma.iter().enumerate() {
        us.column_mut(j).scale_mut(sv * k);
    }
    if (us * v_t - a).norm() > tolerance * size {
        return false;
    }
    let largest = sigma.max();
    let kept: Vec<usize> = (0..sigma.len())
        .filter(|&j| sigma[j] > f64::EPSILON * largest)
        .collect();
    let u_kept = u.select_columns(&kept);
    let orthonormal = |g: DMatrix<f64>| {
        let k = g.nrows();
        (g - DMatrix::<f64>::identity(k, k)).amax() <= tolerance
    };
    orthonormal(u_kept.transpose() * &u_kept) && orthonormal(v_t * v_t.transpose())
}

/// `2^-⌊log₂ max |a_ij|⌋` (1 for a zero matrix): `a` times it has its largest entry in
/// `[1, 2)`, exactly.
fn unit_scale(a: &DMatrix<f64>) -> f64 {
    let largest = a.amax();
    if largest > 0.0 {
        1.0 / crate::fit::power_of_two_floor(largest)
    } else {
        1.0
    }
}

/// The thin SVD of `a` by one-sided Jacobi rotations: columns of `A V` are rotated in pairs
/// until all are orthogonal, then `σ_j` is the norm of column `j` and `U`'s column `j` its
/// direction. A wide matrix is decomposed as its transpose. The matrix is first scaled by a
/// power of two (exact) so that the sums of squares neither overflow nor underflow.
fn jacobi(a: &DMatrix<f64>) -> Option<SVD<f64, Dyn, Dyn>> {
    let (m, n) = a.shape();
    if m < n {
        let t = jacobi(&a.transpose())?;
        return Some(SVD {
            u: t.v_t.map(|v| v.transpose()),
            v_t: t.u.map(|u| u.transpose()),
            singular_values: t.singular_values,
        });
    }
    let scale = unit_scale(a);
    let mut w = a * scale;
    let mut v = DMatrix::<f64>::identity(n, n);
    for _ in 0..JACOBI_SWEEPS {
        let mut rotated = false;
        for p in 0..n {
            for q in p + 1..n {
                let alpha = w.column(p).norm_squared();
                let beta = w.column(q).norm_squared();
                let gamma = w.column(p).dot(&w.column(q));
                if gamma == 0.0 || gamma.abs() <= f64::EPSILON * (alpha * beta).sqrt() {
                    continue;
                }
                rotated = true;
                // The rotation that makes columns p and q orthogonal (tan θ the smaller root).
                let zeta = (beta - alpha) / (2.0 * gamma);
                let t = zeta.signum() / (zeta.abs() + (1.0 + zeta * zeta).sqrt());
                let c = 1.0 / (1.0 + t * t).sqrt();
                let s = c * t;
                rotate(&mut w, p, q, c, s);
                rotate(&mut v, p, q, c, s);
            }
        }
        if !rotated {
            break;
        }
    }
    let mut u = DMatrix::<f64>::zeros(m, n);
    let mut sigma = DVector::<f64>::zeros(n);
    for j in 0..n {
        let norm = w.column(j).norm();
        sigma[j] = norm / scale;
        if norm > 0.0 {
            u.set_column(j, &(w.column(j) / norm));
        }
    }
    Some(SVD {
        u: Some(u),
        v_t: Some(v.transpose()),
        singular_values: sigma,
    })
}

/// Columns `p` and `q` of `x` replaced by `c x_p − s x_q` and `s x_p + c x_q`.
fn rotate(x: &mut DMatrix<f64>, p: usize, q: usize, c: f64, s: f64) {
    for i in 0..x.nrows() {
        let (a, b) = (x[(i, p)], x[(i, q)]);
        x[(i, p)] = c * a - s * b;
        x[(i, q)] = s * a + c * b;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn failure_case() -> DMatrix<f64> {
        let text = include_str!("../tests/data/nalgebra-svd-failure.txt");
        let rows: Vec<Vec<f64>> = text
            .lines()
            .map(|l| {
                l.split_whitespace()
                    .map(|v| v.parse().unwrap_or(f64::NAN))
                    .collect()
            })
            .collect();
        DMatrix::from_fn(rows.len(), 6, |i, j| rows[i][j])
    }

    fn sorted(v: &DVector<f64>) -> Vec<f64> {
        let mut v: Vec<f64> = v.iter().copied().collect();
        v.sort_by(|a, b| b.total_cmp(a));
        v
    }

    /// The matrix on which nalgebra's SVD went wrong: the checked SVD has LAPACK's singular
    /// values (numpy.linalg.svd) and reproduces the matrix, and the fit through it is the QR
    /// fit's.
    #[test]
    fn the_recorded_failure_is_decomposed_right() {
        let a = failure_case();
        assert_eq!(a.shape(), (220, 6));
        let lapack = [
            13.845945804373615,
            2.4302961851383436,
            2.0942165642671164,
            0.41318737239579534,
            0.38101595489655743,
            0.346157806872555,
        ];
        let s = svd(a.clone()).expect("svd");
        for (x, y) in sorted(&s.singular_values).iter().zip(lapack) {
            assert!((x - y).abs() <= 1e-13 * y, "{x} against {y}");
        }
        assert!(factors_hold(&a, &s));
        let ones = vec![crate::weight::WeightValue::Finite(1.0); 220];
        let by_svd = crate::fit::solve_coefficients(&a, &ones).expect("svd fit");
        let by_qr = crate::fit::solve_coefficients_qr(&a, &ones).expect("qr fit");
        assert!((by_svd - &by_qr).amax() <= 1e-12 * by_qr.amax());
    }

    /// `U diag(σ) Vᵀ` built from Householder reflections with chosen σ (some zero, spread over
    /// 12 decades, scaled to the ends of f64): Jacobi finds the σ, tall or wide.
    #[test]
    fn jacobi_finds_known_singular_values() {
        let reflector = |k: usize, seed: f64| {
            let v = DVector::from_fn(k, |i, _| (seed * (i as f64 + 1.0)).sin() + 0.1);
            DMatrix::<f64>::identity(k, k) - (&v * v.transpose()) * (2.0 / v.norm_squared())
        };
        for (m, n, sigma) in [
            (7, 4, vec![3.0, 1.0, 1e-6, 1e-12]),
            (5, 5, vec![2.0, 2.0, 0.5, 0.0, 0.0]),
            (3, 6, vec![1.0, 0.25, 1e-3]),
        ] {
            for scale in [1.0, 1e200, 1e-200] {
                let k = m.min(n);
                let mut d = DMatrix::<f64>::zeros(m, n);
                for (j, s) in sigma.iter().enumerate() {
                    d[(j, j)] = s * scale;
                }
                let a = reflector(m, 0.7) * d * reflector(n, 1.3);
                let s = jacobi(&a).expect("jacobi");
                assert!(factors_hold(&a, &s), "{m}×{n} at {scale}");
                let found = sorted(&s.singular_values);
                assert_eq!(found.len(), k);
                for (x, y) in found.iter().zip(&sigma) {
                    let y = y * scale;
                    assert!(
                        (x - y).abs() <= 1e-14 * 3.0 * scale,
                        "{m}×{n}: {x} against {y}"
                    );
                }
            }
        }
        let zero = DMatrix::<f64>::zeros(4, 2);
        let s = svd(zero).expect("svd of zero");
        assert_eq!(s.singular_values.as_slice(), &[0.0, 0.0]);
        assert!(svd(DMatrix::from_element(2, 2, f64::NAN)).is_none());
    }
}
