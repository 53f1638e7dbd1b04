//! The mask as a Laurent polynomial: division by `σ_b(z) = 1 + z + … + z^{b-1}` (the
//! difference schemes `q_m = a/σ_b^m`), the parameter shift snapped to a small fraction, and
//! the symbol as text.

use std::fmt::Write as _;

/// `x` rounded to a fraction `n/d`, `d ≤ 1024`, if one is within rounding error of it.
pub(super) fn snap(x: f64) -> f64 {
    (1..=1024_u32)
        .map(f64::from)
        .map(|d| (x * d).round() / d)
        .find(|&r| (x - r).abs() <= 1e-12 * x.abs().max(1.0))
        .unwrap_or(x)
        + 0.0
}

/// `p/σ_b` for a `p` that `σ_b` divides (up to rounding), whose remainder is dropped.
///
/// Long division from the top leaves the rounding of every coefficient in the ones below it,
/// from the bottom in the ones above; repeated divisions multiply that reach (like binomial
/// coefficients of the mask's length). The lower half of the quotient is therefore taken from
/// the division from the bottom and the upper half from the division from the top, which halves
/// the distance any rounding travels.
fn divide_by_sigma(p: &[f64], b: usize) -> Vec<f64> {
    let len = p.len() + 1 - b;
    let mut from_top = vec![0.0; len];
    let mut rest = p.to_vec();
    for i in (b - 1..p.len()).rev() {
        let qi = rest[i];
        from_top[i + 1 - b] = qi;
        for rt in &mut rest[i + 1 - b..=i] {
            *rt -= qi;
        }
    }
    let mut from_bottom = vec![0.0; len];
    let mut rest = p.to_vec();
    for i in 0..len {
        let qi = rest[i];
        from_bottom[i] = qi;
        for rt in &mut rest[i..i + b] {
            *rt -= qi;
        }
    }
    let half = len / 2;
    from_bottom[..half]
        .iter()
        .chain(&from_top[half..])
        .copied()
        .collect()
}

/// The quotients `q_0 = a, q_1 = a/σ_b, …, q_s = a/σ_b^s` (coefficients from the lowest power)
/// of a mask with `s` sum rules; `s (b-1)` must be below the number of coefficients.
pub(super) fn sigma_quotients(coeffs: &[f64], b: usize, s: usize) -> Vec<Vec<f64>> {
    let mut qs = vec![coeffs.to_vec()];
    for _ in 0..s {
        let next = match qs.last() {
            Some(p) if p.len() >= b => divide_by_sigma(p, b),
            _ => break,
        };
        qs.push(next);
    }
    qs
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
