//! The mask as a Laurent polynomial: division by `σ_b(z) = 1 + z + … + z^{b-1}` (the sum
//! rules and the difference schemes `q_m = a/σ_b^m`), the moment conditions of polynomial
//! reproduction, the parameter shift snapped to a small fraction, and the symbol as text.

use std::fmt::Write as _;

use super::TOL;
use crate::mask::Mask;

/// `x` rounded to a fraction `n/d`, `d ≤ 1024`, if one is within rounding error of it.
pub(super) fn snap(x: f64) -> f64 {
    (1..=1024_u32)
        .map(f64::from)
        .map(|d| (x * d).round() / d)
        .find(|&r| (x - r).abs() <= 1e-12 * x.abs().max(1.0))
        .unwrap_or(x)
        + 0.0
}

/// `|p(ζ)|` maximised over the non-trivial b-th roots of unity `ζ`.
fn max_at_roots_of_unity(p: &[f64], b: usize) -> f64 {
    (1..b)
        .map(|k| {
            let theta = std::f64::consts::TAU * k as f64 / b as f64;
            // Horner in complex arithmetic, from the top coefficient.
            let (c, s) = (theta.cos(), theta.sin());
            let (mut re, mut im) = (0.0_f64, 0.0_f64);
            for &x in p.iter().rev() {
                let (r2, i2) = (re * c - im * s, re * s + im * c);
                re = r2 + x;
                im = i2;
            }
            re.hypot(im)
        })
        .fold(0.0, f64::max)
}

/// `p/σ_b` if `σ_b` divides `p` up to the relative tolerance, by long division from the top.
fn divide_by_sigma(p: &[f64], b: usize) -> Option<Vec<f64>> {
    if p.len() < b {
        return None;
    }
    let scale: f64 = p.iter().map(|x| x.abs()).sum();
    // The root test is well conditioned (|p(ζ)| ≤ Σ|p_j|), unlike the size of a remainder.
    if max_at_roots_of_unity(p, b) > TOL * scale {
        return None;
    }
    let mut r = p.to_vec();
    let top = p.len() - 1;
    let mut q = vec![0.0; top + 2 - b];
    for i in (b - 1..=top).rev() {
        let qi = r[i];
        q[i + 1 - b] = qi;
        for rt in &mut r[i + 1 - b..=i] {
            *rt -= qi;
        }
    }
    Some(q)
}

/// The quotients `q_0 = a, q_1 = a/σ_b, …, q_s = a/σ_b^s` (coefficients from the lowest power).
pub(super) fn sigma_factorization(coeffs: &[f64], b: usize) -> Vec<Vec<f64>> {
    let mut qs = vec![coeffs.to_vec()];
    while let Some(q) = qs.last().and_then(|p| divide_by_sigma(p, b)) {
        qs.push(q);
    }
    qs
}

/// The largest `d ≤ max_degree` with `Σ_i a_{α+bi}(α+bi-τ)^r = δ_{r0}` for all rules and
/// `r ≤ d`, or `None` if already `r = 0` fails.
pub(super) fn reproduction_degree(mask: &Mask, tau: f64, max_degree: usize) -> Option<usize> {
    let b = mask.arity as i64;
    let mut degree = None;
    for r in 0..=max_degree {
        let ok = (0..b).all(|alpha| {
            let (mut moment, mut scale) = (0.0_f64, 0.0_f64);
            for (i, &a) in mask.coeffs.iter().enumerate() {
                let j = mask.start + i as i64;
                if j.rem_euclid(b) == alpha {
                    let x = (j as f64 - tau).powi(r as i32);
                    moment += a * x;
                    // Rounding in j - τ is relative to |j| + |τ|, not to |j - τ|.
                    scale += (a * (j.unsigned_abs() as f64 + tau.abs()).powi(r as i32)).abs();
                }
            }
            let target = if r == 0 { 1.0 } else { 0.0 };
            (moment - target).abs() <= TOL * scale.max(f64::MIN_POSITIVE)
        });
        if !ok {
            break;
        }
        degree = Some(r);
    }
    degree
}

/// A human-readable symbol, e.g. `(-z^-3 + 9 z^-1 + 16 + 9 z - z^3)/16`.
pub(super) fn symbol_string(start: i64, coeffs: &[f64]) -> String {
    let max = coeffs.iter().fold(0.0_f64, |m, c| m.max(c.abs()));
    // The smallest common denominator reproducing every coefficient to ~12 digits.
    let denominator = (1..=65536_u32).find(|&d| {
        let d = f64::from(d);
        max * d < 2f64.powi(52)
            && coeffs
                .iter()
                .all(|&c| (c - (c * d).round() / d).abs() <= 1e-12 * c.abs().max(1.0))
    });
    let mut out = String::new();
    let mut first = true;
    for (i, &c) in coeffs.iter().enumerate() {
        let (value, is_one) = match denominator {
            Some(d) => {
                let n = (c * f64::from(d)).round();
                (n, n.abs() == 1.0)
            }
            None => (c, false),
        };
        if value == 0.0 {
            continue;
        }
        let power = start + i as i64;
        let sign = if value < 0.0 { "-" } else { "+" };
        if first {
            if value < 0.0 {
                out.push('-');
            }
        } else {
            let _ = write!(out, " {sign} ");
        }
        first = false;
        let magnitude = value.abs();
        let z = match power {
            0 => String::new(),
            1 => "z".to_string(),
            p => format!("z^{p}"),
        };
        if z.is_empty() {
            let _ = write!(out, "{magnitude}");
        } else if is_one {
            out.push_str(&z);
        } else {
            let _ = write!(out, "{magnitude} {z}");
        }
    }
    if first {
        out.push('0');
    }
    match denominator {
        Some(d) if d > 1 => format!("({out})/{d}"),
        _ => out,
    }
}
