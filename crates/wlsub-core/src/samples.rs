//! Test data from the literature, reproducible noise, and the error of a refined curve against
//! the true one.
//!
//! - the sine mix `y = sin(2πx) + 0.5 cos(6πx)` on `[0, 1]` (the noise benchmark);
//! - the alpha-like curve of Dyn et al. (2015), `x = 3t⁴ + t² + 1`, `y = t⁵ - 2t`, sampled at
//!   `t_i = -7/5 + i h`, `h = 14/145` (30 samples);
//! - the star curve `x = 4 cos t + cos 4t`, `y = 4 sin t - sin 4t` (closed);
//! - the unit circle (closed; conic reproduction).
//!
//! Noise comes from a fixed-seed SplitMix64 generator with Box–Muller normals, so a seed gives
//! the same data on every machine and with every version of every dependency.

use std::f64::consts::{PI, TAU};

use serde::{Deserialize, Serialize};

/// A curve with a known closed form.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TestCurve {
    /// The graph of `sin(2πx) + 0.5 cos(6πx)`, `x ∈ [0, 1]`.
    SineMix,
    /// Dyn et al.'s alpha-like curve, `t ∈ [-7/5, 7/5]`.
    Alpha,
    /// The star curve `(4 cos t + cos 4t, 4 sin t - sin 4t)`, closed.
    Star,
    /// The unit circle, closed.
    Circle,
}

impl TestCurve {
    /// Every test curve.
    pub const ALL: [TestCurve; 4] = [
        TestCurve::SineMix,
        TestCurve::Alpha,
        TestCurve::Star,
        TestCurve::Circle,
    ];

    /// Its name in the user interface and on the command line.
    pub fn name(&self) -> &'static str {
        match self {
            TestCurve::SineMix => "sine mix",
            TestCurve::Alpha => "alpha curve",
            TestCurve::Star => "star curve",
            TestCurve::Circle => "circle",
        }
    }

    /// Whether the curve is closed.
    pub fn closed(&self) -> bool {
        matches!(self, TestCurve::Star | TestCurve::Circle)
    }

    /// Whether the curve is the graph of a function `y = g(x)` (its noise goes into `y` only).
    pub fn is_graph(&self) -> bool {
        matches!(self, TestCurve::SineMix)
    }

    /// The parameter range.
    fn range(&self) -> (f64, f64) {
        match self {
            TestCurve::SineMix => (0.0, 1.0),
            TestCurve::Alpha => (-1.4, 1.4),
            TestCurve::Star | TestCurve::Circle => (0.0, TAU),
        }
    }

    /// The point at parameter `t`.
    pub fn point(&self, t: f64) -> [f64; 2] {
        match self {
            TestCurve::SineMix => [t, sine_mix(t)],
            TestCurve::Alpha => [3.0 * t.powi(4) + t * t + 1.0, t.powi(5) - 2.0 * t],
            TestCurve::Star => [
                4.0 * t.cos() + (4.0 * t).cos(),
                4.0 * t.sin() - (4.0 * t).sin(),
            ],
            TestCurve::Circle => [t.cos(), t.sin()],
        }
    }

    /// `n` samples at equally spaced parameters (the end point left out for closed curves).
    /// The alpha curve with `n = 30` gives Dyn et al.'s `t_i = -7/5 + i·14/145`.
    pub fn sample(&self, n: usize) -> Vec<[f64; 2]> {
        let (a, b) = self.range();
        let steps = if self.closed() {
            n
        } else {
            n.saturating_sub(1).max(1)
        };
        (0..n)
            .map(|i| self.point(a + (b - a) * i as f64 / steps as f64))
            .collect()
    }

    /// A dense polyline of the true curve, for distances.
    pub fn dense(&self) -> Vec<[f64; 2]> {
        self.sample(if self.closed() { 4096 } else { 4097 })
    }
}

/// `sin(2πx) + 0.5 cos(6πx)`.
pub fn sine_mix(x: f64) -> f64 {
    (2.0 * PI * x).sin() + 0.5 * (6.0 * PI * x).cos()
}

/// A reproducible pseudo-random generator (SplitMix64).
#[derive(Clone, Debug)]
pub struct SplitMix64(u64);

impl SplitMix64 {
    /// A generator from a seed.
    pub fn new(seed: u64) -> Self {
        SplitMix64(seed)
    }

    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// A uniform number in `[0, 1)`.
    pub fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }

    /// A standard normal number (Box–Muller).
    pub fn normal(&mut self) -> f64 {
        let u1 = 1.0 - self.uniform(); // in (0, 1]
        let u2 = self.uniform();
        (-2.0 * u1.ln()).sqrt() * (TAU * u2).cos()
    }
}

/// Noise to add to samples.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Noise {
    /// Standard deviation of the Gaussian noise.
    pub sigma: f64,
    /// Fraction of samples made outliers (0 to 1).
    pub outlier_fraction: f64,
    /// How far an outlier moves (each coordinate that gets noise, by ±this).
    pub outlier_size: f64,
    /// The seed.
    pub seed: u64,
}

impl Default for Noise {
    fn default() -> Self {
        Noise {
            sigma: 0.1,
            outlier_fraction: 0.05,
            outlier_size: 1.0,
            seed: 1,
        }
    }
}

/// Adds noise to `points`: Gaussian noise to `y` only (`graph`) or to both coordinates, and
/// `round(fraction · n)` distinct samples moved by `±outlier_size` (random sign, in `y` for
/// graphs, along a random direction otherwise).
pub fn add_noise(points: &[[f64; 2]], noise: &Noise, graph: bool) -> Vec<[f64; 2]> {
    let mut rng = SplitMix64::new(noise.seed);
    let mut out: Vec<[f64; 2]> = points
        .iter()
        .map(|p| {
            if graph {
                [p[0], p[1] + noise.sigma * rng.normal()]
            } else {
                [
                    p[0] + noise.sigma * rng.normal(),
                    p[1] + noise.sigma * rng.normal(),
                ]
            }
        })
        .collect();
    let n = out.len();
    let count = ((noise.outlier_fraction.clamp(0.0, 1.0) * n as f64).round() as usize).min(n);
    // A partial Fisher–Yates shuffle picks distinct samples.
    let mut order: Vec<usize> = (0..n).collect();
    for k in 0..count {
        let j = k + (rng.next_u64() % (n - k) as u64) as usize;
        order.swap(k, j);
        let i = order[k];
        let sign = if rng.uniform() < 0.5 { -1.0 } else { 1.0 };
        if graph {
            out[i][1] += sign * noise.outlier_size;
        } else {
            let angle = TAU * rng.uniform();
            out[i][0] += noise.outlier_size * angle.cos();
            out[i][1] += noise.outlier_size * angle.sin();
        }
    }
    out
}

/// Error statistics of a refined curve against the truth.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct CurveError {
    /// Root mean square error.
    pub rmse: f64,
    /// Largest error.
    pub max: f64,
    /// How many points were measured.
    pub count: usize,
}

fn stats(errors: impl Iterator<Item = f64>) -> CurveError {
    let (mut sum, mut max, mut count) = (0.0, 0.0f64, 0usize);
    for e in errors {
        sum += e * e;
        max = max.max(e);
        count += 1;
    }
    CurveError {
        rmse: if count > 0 {
            (sum / count as f64).sqrt()
        } else {
            0.0
        },
        max,
        count,
    }
}

/// The error `|y - g(x)|` of the points with `x` in `[lo, hi]`.
pub fn graph_error(points: &[[f64; 2]], g: impl Fn(f64) -> f64, lo: f64, hi: f64) -> CurveError {
    stats(
        points
            .iter()
            .filter(|p| p[0] >= lo && p[0] <= hi)
            .map(|p| (p[1] - g(p[0])).abs()),
    )
}

fn segment_distance(p: [f64; 2], a: [f64; 2], b: [f64; 2]) -> f64 {
    let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
    let len2 = dx * dx + dy * dy;
    let t = if len2 > 0.0 {
        (((p[0] - a[0]) * dx + (p[1] - a[1]) * dy) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    ((p[0] - a[0] - t * dx).powi(2) + (p[1] - a[1] - t * dy).powi(2)).sqrt()
}

/// The segments of a polyline binned in a uniform grid of square cells, each segment in every
/// cell its bounding box meets, for nearest-segment queries that look at a few cells instead
/// of every segment.
struct SegmentGrid {
    segments: Vec<([f64; 2], [f64; 2])>,
    origin: [f64; 2],
    cell: f64,
    dims: [usize; 2],
    /// `cells[cy * dims[0] + cx]`: the segments meeting the cell.
    cells: Vec<Vec<u32>>,
}

impl SegmentGrid {
    fn new(segments: Vec<([f64; 2], [f64; 2])>) -> Option<Self> {
        let mut lo = [f64::INFINITY; 2];
        let mut hi = [f64::NEG_INFINITY; 2];
        for &(a, b) in &segments {
            for d in 0..2 {
                lo[d] = lo[d].min(a[d]).min(b[d]);
                hi[d] = hi[d].max(a[d]).max(b[d]);
            }
        }
        let extent = (hi[0] - lo[0]).max(hi[1] - lo[1]);
        if segments.is_empty() || !extent.is_finite() || extent <= 0.0 {
            return None;
        }
        // About one segment per cell along the curve, at most 512 cells a side.
        let side = (segments.len() as f64).sqrt().ceil().clamp(1.0, 512.0);
        let cell = extent / side;
        let count = |d: usize| (((hi[d] - lo[d]) / cell).floor() as usize + 1).min(513);
        let dims = [count(0), count(1)];
        let mut cells = vec![Vec::new(); dims[0] * dims[1]];
        let index =
            |x: f64, d: usize| (((x - lo[d]) / cell).floor().max(0.0) as usize).min(dims[d] - 1);
        for (k, &(a, b)) in segments.iter().enumerate() {
            let (x0, x1) = (index(a[0].min(b[0]), 0), index(a[0].max(b[0]), 0));
            let (y0, y1) = (index(a[1].min(b[1]), 1), index(a[1].max(b[1]), 1));
            for cy in y0..=y1 {
                for cx in x0..=x1 {
                    cells[cy * dims[0] + cx].push(k as u32);
                }
            }
        }
        Some(SegmentGrid {
            segments,
            origin: lo,
            cell,
            dims,
            cells,
        })
    }

    /// The distance from `p` to the nearest segment: the cells in rings about `p`'s cell (the
    /// grid's nearest cell, for a point outside it), until the ring is farther than the best
    /// distance found (a cell `k` rings out is at least `(k − 1)` cells, and as far as `p` is
    /// outside the grid, away), so the result is the minimum over every segment, to the bit.
    fn distance(&self, p: [f64; 2]) -> f64 {
        let at = |d: usize| {
            let c = ((p[d] - self.origin[d]) / self.cell).floor();
            if c.is_nan() {
                0
            } else {
                (c.max(0.0) as usize).min(self.dims[d] - 1)
            }
        };
        let (px, py) = (at(0), at(1));
        // How far outside the grid `p` is (0 inside): every cell is at least that far.
        let outside = (0..2)
            .map(|d| {
                let lo = self.origin[d];
                let hi = lo + self.cell * self.dims[d] as f64;
                (lo - p[d]).max(p[d] - hi).max(0.0)
            })
            .fold(0.0f64, f64::max);
        let mut best = f64::INFINITY;
        let rings = self.dims[0].max(self.dims[1]);
        for k in 0..=rings {
            if best.is_finite() && best <= outside.max((k as f64 - 1.0).max(0.0) * self.cell) {
                break;
            }
            let (x0, x1) = (px.saturating_sub(k), (px + k).min(self.dims[0] - 1));
            let (y0, y1) = (py.saturating_sub(k), (py + k).min(self.dims[1] - 1));
            for cy in y0..=y1 {
                for cx in x0..=x1 {
                    // The ring only: inner cells were looked at before.
                    if cx.abs_diff(px).max(cy.abs_diff(py)) != k {
                        continue;
                    }
                    for &s in &self.cells[cy * self.dims[0] + cx] {
                        let (a, b) = self.segments[s as usize];
                        best = best.min(segment_distance(p, a, b));
                    }
                }
            }
        }
        best
    }
}

/// The distance of each point to the polyline `truth` (closed or open).
pub fn curve_error(points: &[[f64; 2]], truth: &[[f64; 2]], closed: bool) -> CurveError {
    let segments: Vec<([f64; 2], [f64; 2])> = truth
        .windows(2)
        .map(|w| (w[0], w[1]))
        .chain(
            closed
                .then(|| (truth[truth.len() - 1], truth[0]))
                .filter(|_| truth.len() > 2),
        )
        .collect();
    match SegmentGrid::new(segments.clone()) {
        Some(grid) => stats(points.iter().map(|&p| grid.distance(p))),
        None => stats(points.iter().map(|&p| {
            segments
                .iter()
                .map(|&(a, b)| segment_distance(p, a, b))
                .fold(f64::INFINITY, f64::min)
        })),
    }
}

/// The error of a refined curve against a test curve: `graph_error` over the interior
/// `x ∈ [0.1, 0.9]` for the sine mix, the distance to the curve otherwise. `between`, for an
/// open refinement, is each refined point's parameter in sample units (as
/// [`crate::curve::open_parameters`] gives them) and the number of samples: only the points
/// between the first sample and the last are measured. The end rules carry an open curve
/// past its end samples, where the true curve has ended; their distance to its end point
/// measures the end rule, not the fit (for the alpha curve it was most of the RMSE).
pub fn error_against(
    curve: TestCurve,
    points: &[[f64; 2]],
    between: Option<(&[f64], usize)>,
) -> CurveError {
    if curve.is_graph() {
        return graph_error(points, sine_mix, 0.1, 0.9);
    }
    let inside: Vec<[f64; 2]>;
    let measured = match between {
        Some((params, samples)) if params.len() == points.len() && samples > 1 => {
            let last = (samples - 1) as f64;
            let slack = 1e-9 * last;
            inside = points
                .iter()
                .zip(params)
                .filter(|&(_, &t)| t >= -slack && t <= last + slack)
                .map(|(&p, _)| p)
                .collect();
            &inside[..]
        }
        _ => points,
    };
    curve_error(measured, &curve.dense(), curve.closed())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The grid's nearest segment is every segment's nearest, to the bit: points near the
    /// curves, far off them, on them, and outside their boxes.
    #[test]
    fn grid_distances_are_the_distances_to_every_segment() {
        let mut r = SplitMix64::new(11);
        for curve in [TestCurve::Alpha, TestCurve::Star, TestCurve::Circle] {
            let truth = curve.dense();
            let segments: Vec<([f64; 2], [f64; 2])> = truth
                .windows(2)
                .map(|w| (w[0], w[1]))
                .chain(curve.closed().then(|| (truth[truth.len() - 1], truth[0])))
                .collect();
            let grid = SegmentGrid::new(segments.clone()).expect("grid");
            let mut points: Vec<[f64; 2]> = truth.iter().step_by(7).copied().collect();
            for _ in 0..3000 {
                let scale = [0.01, 0.3, 3.0, 300.0][(r.uniform() * 4.0) as usize % 4];
                let k = (r.uniform() * truth.len() as f64) as usize % truth.len();
                let q = truth[k];
                points.push([q[0] + scale * r.normal(), q[1] + scale * r.normal()]);
            }
            for p in points {
                let want = segments
                    .iter()
                    .map(|&(a, b)| segment_distance(p, a, b))
                    .fold(f64::INFINITY, f64::min);
                assert_eq!(grid.distance(p).to_bits(), want.to_bits(), "{p:?}");
            }
        }
    }

    #[test]
    fn alpha_samples_match_dyn_et_al() {
        let s = TestCurve::Alpha.sample(30);
        let t1: f64 = -1.4 + 14.0 / 145.0;
        assert!((s[1][0] - (3.0 * t1.powi(4) + t1 * t1 + 1.0)).abs() < 1e-12);
        assert!((s[29][1] - (1.4f64.powi(5) - 2.8)).abs() < 1e-12);
    }

    #[test]
    fn normals_have_unit_variance() {
        let mut r = SplitMix64::new(7);
        let xs: Vec<f64> = (0..200_000).map(|_| r.normal()).collect();
        let mean = xs.iter().sum::<f64>() / xs.len() as f64;
        let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / xs.len() as f64;
        assert!(
            mean.abs() < 0.01 && (var - 1.0).abs() < 0.01,
            "{mean} {var}"
        );
    }

    #[test]
    fn outliers_are_counted_and_seeded() {
        let pts = TestCurve::SineMix.sample(101);
        let noise = Noise {
            sigma: 0.0,
            ..Noise::default()
        };
        let a = add_noise(&pts, &noise, true);
        let moved = a
            .iter()
            .zip(&pts)
            .filter(|(a, b)| (a[1] - b[1]).abs() > 0.5)
            .count();
        assert_eq!(moved, 5);
        assert_eq!(a, add_noise(&pts, &noise, true));
    }

    #[test]
    fn distance_to_the_circle() {
        let e = curve_error(&[[2.0, 0.0], [0.0, 0.5]], &TestCurve::Circle.dense(), true);
        assert!((e.max - 1.0).abs() < 1e-6 && e.count == 2);
    }
}
