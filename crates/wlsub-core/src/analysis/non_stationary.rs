//! Non-stationary schemes: the distances of the level-`k` masks to a limit mask, their
//! geometric decay rate, and whether the scheme is asymptotically similar to the limit scheme.

use serde::Serialize;

use crate::mask::Mask;

/// `max_j |x_j - y_j|` over the support of `x` (indices in `i128`, so no overflow); NaN-free.
fn one_sided_distance(x: &Mask, y: &Mask) -> f64 {
    x.coeffs
        .iter()
        .enumerate()
        .map(|(i, &xi)| {
            let idx = i128::from(x.start) + i as i128 - i128::from(y.start);
            let yi = usize::try_from(idx)
                .ok()
                .and_then(|k| y.coeffs.get(k))
                .copied()
                .unwrap_or(0.0);
            let d = (xi - yi).abs();
            if d.is_nan() { f64::INFINITY } else { d }
        })
        .fold(0.0, f64::max)
}

/// How a non-stationary scheme's masks approach a limit mask.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct NonStationaryReport {
    /// `‖a_k − a_∞‖_∞` over the union of the supports, `k = 0, 1, …` (`+∞` if the arities
    /// differ or a coefficient is not finite).
    pub level_distances: Vec<f64>,
    /// Whether the distances are judged to tend to 0 (see [`level_distances`]).
    pub asymptotically_similar: bool,
    /// Geometric decay rate `r` of the distances, `d_k ≈ C r^k`, fitted on the second half of
    /// the sequence; `Some(0.0)` if the tail vanishes, `None` if it cannot be estimated.
    pub decay_rate: Option<f64>,
}

/// Distances `d_k = max_j |a^{(k)}_j − a_j|` between the level-`k` masks of a non-stationary
/// scheme and a stationary limit mask.
///
/// The scheme is *asymptotically similar* to the limit scheme (Conti, Dyn, Manni, Mazure,
/// *Convergence of univariate non-stationary subdivision schemes via asymptotical similarity*,
/// CAGD 2015) when `d_k → 0`; if the non-stationary scheme reproduces constants and the limit
/// scheme converges, it then converges too. A finite list cannot prove a limit, so this is
/// decided numerically and conservatively: similar if the last distance is negligible
/// (`≤ 1e-13 max(1, ‖a‖_∞)`), or if there are at least three distances, the least-squares
/// geometric rate `r` of the second half is `< 0.999`, and the Aitken extrapolation
/// `d_∞ ≈ d_n − (Δd_n)²/Δ²d_n` of the last three distances is below `10⁻³ d_n` (which rules out
/// sequences levelling off at a positive value; purely algebraic decay such as `1/k` is not
/// recognised).
pub fn level_distances(masks_by_level: &[Mask], limit: &Mask) -> NonStationaryReport {
    let distances: Vec<f64> = masks_by_level
        .iter()
        .map(|m| {
            if m.arity != limit.arity {
                return f64::INFINITY;
            }
            // Outside both supports the difference is 0, so visiting both supports suffices.
            let d = one_sided_distance(m, limit).max(one_sided_distance(limit, m));
            if d.is_nan() { f64::INFINITY } else { d }
        })
        .collect();
    let scale = limit
        .coeffs
        .iter()
        .filter(|c| c.is_finite())
        .fold(1.0_f64, |m, c| m.max(c.abs()));
    let tiny = 1e-13 * scale;
    let n = distances.len();
    let tail = &distances[n / 2..];
    let positive: Vec<(f64, f64)> = tail
        .iter()
        .enumerate()
        .filter(|(_, d)| **d > 0.0 && d.is_finite())
        .map(|(i, d)| ((n / 2 + i) as f64, d.ln()))
        .collect();
    let decay_rate = if tail.len() >= 2 && tail.iter().all(|&d| d == 0.0) {
        Some(0.0)
    } else if positive.len() >= 2 && positive.len() == tail.len() {
        let m = positive.len() as f64;
        let (sx, sy) = positive
            .iter()
            .fold((0.0, 0.0), |(a, b), (x, y)| (a + x, b + y));
        let (mx, my) = (sx / m, sy / m);
        let (sxy, sxx) = positive.iter().fold((0.0, 0.0), |(a, b), (x, y)| {
            (a + (x - mx) * (y - my), b + (x - mx) * (x - mx))
        });
        Some((sxy / sxx).exp())
    } else {
        None
    };
    let asymptotically_similar = match distances.last() {
        None => false,
        Some(&last) if last <= tiny => true,
        Some(&last) => {
            n >= 3 && last.is_finite() && decay_rate.is_some_and(|r| r < 0.999) && {
                let (d0, d1, d2) = (distances[n - 3], distances[n - 2], last);
                let (e1, e2) = (d1 - d0, d2 - d1);
                let curvature = e2 - e1;
                // Geometric decay extrapolates to 0; a positive plateau does not.
                curvature.abs() > 0.0 && (d2 - e2 * e2 / curvature).abs() <= 1e-3 * d2
            }
        }
    };
    NonStationaryReport {
        level_distances: distances,
        asymptotically_similar,
        decay_rate,
    }
}
