//! Discrete curvature of a polygon: the circle through three consecutive points.
//!
//! At point `p_i` with neighbours `p_{i-1}`, `p_{i+1}`, the curvature is that of the circle
//! through the three points (Menger curvature),
//!
//! `κ_i = 2 ((p_i - p_{i-1}) × (p_{i+1} - p_i)) / (|p_i - p_{i-1}| |p_{i+1} - p_i| |p_{i+1} - p_{i-1}|)`,
//!
//! `4 · area / (product of the sides)`, positive where the polygon turns left (counter-clockwise)
//! in the plane; in space it is the unsigned value. On a circle it is exact (`1/R` for any
//! spacing); on a smooth curve sampled with spacing `h` it is the curve's curvature to `O(h)`,
//! and to `O(h²)` where consecutive spacings differ by `O(h²)` (a refined curve, or uniform
//! samples of a smooth parametrisation). Three points with two of them equal, or collinear, give
//! 0. An open polygon's end points take the value of their neighbour, so that every point has
//! one.

/// The signed curvature at every point of a plane polygon (left turns positive).
pub fn curvature_2d(points: &[[f64; 2]], closed: bool) -> Vec<f64> {
    per_point(points.len(), closed, |a, b, c| {
        menger_2d(points[a], points[b], points[c])
    })
}

/// The (unsigned) curvature at every point of a space polygon.
pub fn curvature_3d(points: &[[f64; 3]], closed: bool) -> Vec<f64> {
    per_point(points.len(), closed, |a, b, c| {
        menger_3d(points[a], points[b], points[c])
    })
}

/// The arc length from the first point to each point along the polygon.
pub fn arc_lengths<const D: usize>(points: &[[f64; D]]) -> Vec<f64> {
    let mut s = 0.0;
    let mut out = Vec::with_capacity(points.len());
    for (i, p) in points.iter().enumerate() {
        if i > 0 {
            s += distance(&points[i - 1], p);
        }
        out.push(s);
    }
    out
}

/// The unit normal at every point of a plane polygon: the tangent `p_{i+1} - p_{i-1}` turned a
/// quarter left (one-sided at open ends; `[0, 0]` where the tangent vanishes).
pub fn normals_2d(points: &[[f64; 2]], closed: bool) -> Vec<[f64; 2]> {
    let n = points.len();
    (0..n)
        .map(|i| {
            let (a, c) = if closed {
                ((i + n - 1) % n, (i + 1) % n)
            } else {
                (i.saturating_sub(1), (i + 1).min(n - 1))
            };
            let t = [points[c][0] - points[a][0], points[c][1] - points[a][1]];
            let len = t[0].hypot(t[1]);
            if len > 0.0 && len.is_finite() {
                [-t[1] / len, t[0] / len]
            } else {
                [0.0, 0.0]
            }
        })
        .collect()
}

/// The teeth of a curvature comb: from each point `p_i` to `p_i - scale κ_i n_i`, `n_i` the
/// left unit normal, so that the teeth stand on the outside of each bend (as CAD tools draw
/// them) and their length is proportional to the curvature.
pub fn comb_2d(points: &[[f64; 2]], closed: bool, scale: f64) -> Vec<[[f64; 2]; 2]> {
    let kappa = curvature_2d(points, closed);
    normals_2d(points, closed)
        .into_iter()
        .zip(points.iter().zip(kappa))
        .map(|(n, (p, k))| [*p, [p[0] - scale * k * n[0], p[1] - scale * k * n[1]]])
        .collect()
}

/// How far the curvature strays from constant: `(max - min) / max |κ|` (0 for a circle, 0 when
/// every value is 0).
pub fn relative_variation(kappa: &[f64]) -> f64 {
    let (lo, hi) = kappa
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &k| {
            (lo.min(k), hi.max(k))
        });
    let top = kappa.iter().fold(0.0f64, |m, k| m.max(k.abs()));
    if top > 0.0 { (hi - lo) / top } else { 0.0 }
}

fn per_point(n: usize, closed: bool, kappa: impl Fn(usize, usize, usize) -> f64) -> Vec<f64> {
    if n < 3 {
        return vec![0.0; n];
    }
    let mut out: Vec<f64> = (0..n)
        .map(|i| {
            if closed {
                kappa((i + n - 1) % n, i, (i + 1) % n)
            } else if i == 0 || i == n - 1 {
                0.0
            } else {
                kappa(i - 1, i, i + 1)
            }
        })
        .collect();
    if !closed {
        out[0] = out[1];
        out[n - 1] = out[n - 2];
    }
    out
}

fn distance<const D: usize>(a: &[f64; D], b: &[f64; D]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y) * (x - y))
        .sum::<f64>()
        .sqrt()
}

fn ratio(twice_area: f64, sides: f64) -> f64 {
    if sides > 0.0 && sides.is_finite() && twice_area.is_finite() {
        // `+ 0.0`: a straight run is 0, not −0 (which a CSV would print).
        2.0 * twice_area / sides + 0.0
    } else {
        0.0
    }
}

/// The curvature at every point of a polygon of `D` coordinates: [`curvature_2d`] for `D = 2`,
/// else [`curvature_3d`] of the first three (missing ones 0), without copying the points.
pub fn curvature<const D: usize>(points: &[[f64; D]], closed: bool) -> Vec<f64> {
    let at = |i: usize, k: usize| points[i].get(k).copied().unwrap_or(0.0);
    if D == 2 {
        per_point(points.len(), closed, |a, b, c| {
            menger_2d(
                [at(a, 0), at(a, 1)],
                [at(b, 0), at(b, 1)],
                [at(c, 0), at(c, 1)],
            )
        })
    } else {
        let p = |i: usize| [at(i, 0), at(i, 1), at(i, 2)];
        per_point(points.len(), closed, |a, b, c| menger_3d(p(a), p(b), p(c)))
    }
}

/// Spacings outside `[1/SCALE_LIMIT, SCALE_LIMIT]` are rescaled before the curvature is taken:
/// the squared cross product (the fourth power of the spacing) would overflow, or lose its
/// digits, beyond them.
const SCALE_LIMIT: f64 = 1e60;

/// `κ(a, b, c)` by `kappa` at the points' own scale, or, where their spacing `s` (largest
/// coordinate difference from `b`) is extreme, as `κ((a − b)/s, 0, (c − b)/s) / s` (curvature
/// scales as one over length).
fn scaled<const D: usize>(
    a: [f64; D],
    b: [f64; D],
    c: [f64; D],
    kappa: impl Fn([f64; D], [f64; D], [f64; D]) -> f64,
) -> f64 {
    let s = (0..D)
        .map(|k| (a[k] - b[k]).abs().max((c[k] - b[k]).abs()))
        .fold(0.0, f64::max);
    if !(s.is_finite() && s > 0.0) || (1.0 / SCALE_LIMIT..=SCALE_LIMIT).contains(&s) {
        return kappa(a, b, c);
    }
    let unit = |p: [f64; D]| std::array::from_fn(|k| (p[k] - b[k]) / s);
    kappa(unit(a), [0.0; D], unit(c)) / s
}

fn menger_2d(a: [f64; 2], b: [f64; 2], c: [f64; 2]) -> f64 {
    scaled(a, b, c, menger_2d_plain)
}

fn menger_3d(a: [f64; 3], b: [f64; 3], c: [f64; 3]) -> f64 {
    scaled(a, b, c, menger_3d_plain)
}

/// The curvature where the polygon turns straight back at `b` (its neighbours on one line
/// with it and on the same side: on one spot, or the tip of a refined hairpin between them):
/// no circle goes through the three, and the Menger formula gives 0, "straight", at the
/// sharpest turn there is; it is the circle with the longer step as diameter, `2 / max(|ab|,
/// |bc|)` (`2 / |ab|` where `a` and `c` coincide). Repeated points (`a = b` or `b = c`) say
/// nothing of a turn.
fn hairpin<const D: usize>(a: &[f64; D], b: &[f64; D], c: &[f64; D]) -> Option<f64> {
    let (ab, bc) = (distance(a, b), distance(b, c));
    if !(ab > 0.0 && bc > 0.0 && ab.is_finite() && bc.is_finite()) {
        return None;
    }
    let u: [f64; D] = std::array::from_fn(|k| (b[k] - a[k]) / ab);
    let v: [f64; D] = std::array::from_fn(|k| (c[k] - b[k]) / bc);
    // Straight back: the unit steps opposite, to rounding.
    let back = (0..D).map(|k| (u[k] + v[k]).powi(2)).sum::<f64>() <= 1e-24;
    back.then(|| 2.0 / ab.max(bc))
}

fn menger_2d_plain(a: [f64; 2], b: [f64; 2], c: [f64; 2]) -> f64 {
    if let Some(k) = hairpin(&a, &b, &c) {
        return k;
    }
    let (u, v) = ([b[0] - a[0], b[1] - a[1]], [c[0] - b[0], c[1] - b[1]]);
    let cross = u[0] * v[1] - u[1] * v[0];
    ratio(
        cross,
        distance(&a, &b) * distance(&b, &c) * distance(&a, &c),
    )
}

fn menger_3d_plain(a: [f64; 3], b: [f64; 3], c: [f64; 3]) -> f64 {
    if let Some(k) = hairpin(&a, &b, &c) {
        return k;
    }
    let u = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
    let v = [c[0] - b[0], c[1] - b[1], c[2] - b[2]];
    let cross = [
        u[1] * v[2] - u[2] * v[1],
        u[2] * v[0] - u[0] * v[2],
        u[0] * v[1] - u[1] * v[0],
    ];
    let area2 = (cross[0] * cross[0] + cross[1] * cross[1] + cross[2] * cross[2]).sqrt();
    ratio(
        area2,
        distance(&a, &b) * distance(&b, &c) * distance(&a, &c),
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::TAU;

    /// A polygon that turns straight back has the sharpest curvature there (the circle with the
    /// step as diameter), not 0; a straight run is 0, not −0.
    #[test]
    fn hairpins_are_sharp_and_straight_runs_are_zero() {
        let back = [[0.0, 0.0], [1.0, 0.0], [3.0, 0.0], [1.0, 0.0]];
        let k = curvature_2d(&back, true);
        assert_eq!(k[2], 1.0, "{k:?}");
        let k3 = curvature_3d(&[[0.0, 0.0, 0.0], [0.0, 0.0, 4.0], [0.0, 0.0, 0.0]], false);
        assert_eq!(k3[1], 0.5, "{k3:?}");
        // The tip of a refined hairpin: out along the axis to 2.0, back to 1.5.
        let tip = [[0.0, 0.0], [1.0, 0.0], [2.0, 0.0], [1.5, 0.0], [0.5, 0.0]];
        assert_eq!(curvature_2d(&tip, false)[2], 2.0);
        // Repeated points are no turn.
        let twice = [[0.0, 0.0], [1.0, 0.0], [1.0, 0.0], [2.0, 0.0]];
        assert!(curvature_2d(&twice, false).iter().all(|&k| k == 0.0));
        let line = [[0.0, 0.0], [1.0, 0.0], [2.0, 0.0], [3.0, 0.0]];
        for k in curvature_2d(&line, false) {
            assert!(k == 0.0 && k.is_sign_positive(), "{k}");
        }
        let down = [[0.0, 0.0], [1.0, -1e-300], [2.0, 0.0]];
        assert!(curvature_2d(&down, false).iter().all(|k| !k.is_nan()));
    }

    /// Curvature scales as one over length, at any scale f64 holds: the circle of radius `r`
    /// has curvature `1/r` from `r = 1e-150` to `1e150`, in the plane and in space.
    #[test]
    fn curvature_is_exact_at_extreme_scales() {
        for r in [1e-150, 1e-120, 1e-80, 1.0, 1e80, 1e120, 1e150] {
            let circle: Vec<[f64; 2]> = (0..12)
                .map(|i| {
                    let t = TAU * f64::from(i) / 12.0;
                    [r * t.cos(), r * t.sin()]
                })
                .collect();
            for k in curvature(&circle, true) {
                assert!((k * r - 1.0).abs() < 1e-12, "r = {r}: {k}");
            }
            let space: Vec<[f64; 3]> = circle.iter().map(|p| [p[0], 0.5 * r, p[1]]).collect();
            for k in curvature(&space, true) {
                assert!((k * r - 1.0).abs() < 1e-12, "r = {r}: {k}");
            }
        }
    }

    fn ellipse(a: f64, b: f64, n: usize) -> (Vec<[f64; 2]>, Vec<f64>) {
        // κ(t) = a b / (a² sin² t + b² cos² t)^{3/2} (counter-clockwise: positive).
        (0..n)
            .map(|i| {
                let t = TAU * i as f64 / n as f64;
                let (s, c) = t.sin_cos();
                (
                    [a * c, b * s],
                    a * b / (a * a * s * s + b * b * c * c).powf(1.5),
                )
            })
            .unzip()
    }

    #[test]
    fn a_circle_has_curvature_one_over_its_radius_at_any_spacing() {
        for (r, n) in [(1.0, 5), (2.5, 17), (0.01, 400)] {
            // Uneven angles: the circle through three points of a circle is that circle.
            let pts: Vec<[f64; 2]> = (0..n)
                .map(|i| {
                    let t = TAU * (i as f64 + 0.3 * (i as f64 * 1.7).sin()) / n as f64;
                    [3.0 + r * t.cos(), -1.0 + r * t.sin()]
                })
                .collect();
            for k in curvature_2d(&pts, true) {
                assert!((k - 1.0 / r).abs() < 1e-9 / r, "{k} {r}");
            }
            let cw: Vec<[f64; 2]> = pts.iter().rev().copied().collect();
            assert!(
                curvature_2d(&cw, true)
                    .iter()
                    .all(|k| (k + 1.0 / r).abs() < 1e-9 / r)
            );
            let space: Vec<[f64; 3]> = pts
                .iter()
                .map(|p| [p[0], 0.5 * p[1], 0.5 * 3f64.sqrt() * p[1]])
                .collect();
            assert!(
                curvature_3d(&space, true)
                    .iter()
                    .all(|k| (k - 1.0 / r).abs() < 1e-9 / r)
            );
        }
    }

    #[test]
    fn an_ellipse_converges_at_second_order() {
        let mut errors = Vec::new();
        for n in [100, 200, 400] {
            let (pts, exact) = ellipse(3.0, 1.0, n);
            let k = curvature_2d(&pts, true);
            let e = k
                .iter()
                .zip(&exact)
                .map(|(k, x)| ((k - x) / x).abs())
                .fold(0.0, f64::max);
            errors.push(e);
        }
        assert!(errors[0] < 0.02, "{errors:?}");
        assert!(
            errors[0] / errors[1] > 3.5 && errors[1] / errors[2] > 3.5,
            "{errors:?}"
        );
    }

    #[test]
    fn lines_ends_and_degenerate_points() {
        let line: Vec<[f64; 2]> = (0..5).map(|i| [i as f64, 2.0 * i as f64]).collect();
        assert_eq!(curvature_2d(&line, false), vec![0.0; 5]);
        let bend = [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [1.0, 1.0]];
        let k = curvature_2d(&bend, false);
        // Right angle with sides 1, 1, √2: κ = 2·1/√2 = √2; then two equal points: 0.
        assert!((k[0] - 2f64.sqrt()).abs() < 1e-15 && k[1] == k[0] && k[2] == 0.0 && k[3] == 0.0);
        assert_eq!(
            curvature_2d(&[[0.0, 0.0], [1.0, 1.0]], false),
            vec![0.0, 0.0]
        );
        assert_eq!(
            arc_lengths(&[[0.0, 0.0], [3.0, 4.0], [3.0, 5.0]]),
            vec![0.0, 5.0, 6.0]
        );
    }

    #[test]
    fn the_comb_stands_outside_the_circle() {
        let (pts, _) = ellipse(2.0, 2.0, 64);
        for [p, tip] in comb_2d(&pts, true, 1.0) {
            // κ = 1/2: teeth of length 1/2 pointing away from the centre.
            let (r0, r1) = (p[0].hypot(p[1]), tip[0].hypot(tip[1]));
            assert!((r1 - r0 - 0.5).abs() < 1e-9, "{r0} {r1}");
        }
        assert!(relative_variation(&curvature_2d(&pts, true)) < 1e-9);
        let (e, _) = ellipse(2.0, 1.0, 64);
        assert!(relative_variation(&curvature_2d(&e, true)) > 0.5);
    }
}
