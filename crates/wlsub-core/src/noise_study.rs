//! The noise benchmark: how well each scheme recovers a function from noisy samples with
//! outliers, with LOWESS as an independent reference.
//!
//! Samples of `sin(2πx) + 0.5 cos(6πx)` at 101 equally spaced `x` in `[0, 1]`, Gaussian noise
//! `σ = 0.1`, 5% of the samples moved by `±1`; refine 4 levels; the RMSE of the refined points
//! against the true function over the interior `x ∈ [0.1, 0.9]`, averaged over 20 draws with
//! fixed seeds. Everything is deterministic: the same table on every machine.

use serde::Serialize;

use crate::curve::{RefineOptions, refine_curve};
use crate::error::SchemeError;
use crate::robust::Robust;
use crate::samples::{Noise, TestCurve, add_noise, graph_error, sine_mix};
use crate::scheme::{Scheme, SchemeParams};
use crate::weight::Weight;

/// The benchmark's setting.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct NoiseStudy {
    /// Samples per draw (101).
    pub samples: usize,
    /// The noise (σ = 0.1, 5% outliers of size 1).
    pub noise: Noise,
    /// Refinement levels (4).
    pub levels: u32,
    /// Draws averaged (20); draw `d` uses seed `noise.seed + d`.
    pub draws: u32,
}

impl Default for NoiseStudy {
    fn default() -> Self {
        NoiseStudy {
            samples: 101,
            noise: Noise {
                sigma: 0.1,
                outlier_fraction: 0.05,
                outlier_size: 1.0,
                seed: 2024,
            },
            levels: 4,
            draws: 20,
        }
    }
}

/// One row of the table.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct StudyRow {
    /// "LS", "WLS" or "robust".
    pub family: String,
    /// The scheme.
    pub scheme: String,
    /// Mean RMSE over the draws.
    pub rmse: f64,
    /// Mean of the largest error over the draws.
    pub max_error: f64,
}

/// The LOWESS reference.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct LowessReference {
    /// The best span (fraction of the samples in each local fit).
    pub span: f64,
    /// Mean RMSE at the samples in the interior.
    pub rmse: f64,
}

/// The whole table.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct StudyReport {
    /// The setting.
    pub setting: NoiseStudy,
    /// One row per scheme, in the order run.
    pub rows: Vec<StudyRow>,
    /// LOWESS (tricube, local linear, 3 robustness iterations) at its best span.
    pub lowess: LowessReference,
}

impl StudyReport {
    /// The best row of a family.
    pub fn best(&self, family: &str) -> Option<&StudyRow> {
        self.rows
            .iter()
            .filter(|r| r.family == family)
            .min_by(|a, b| a.rmse.total_cmp(&b.rmse))
    }
}

/// The schemes of the table: LS and WLS (each weight, ν = 1…4, degree 1), and robust variants.
pub fn study_schemes() -> Vec<(String, SchemeParams)> {
    let mut list = Vec::new();
    for nu in 1..=4usize {
        let weights = [
            Weight::Uniform,
            Weight::Inverse { power: 1.0 },
            Weight::Exponential { scale: 100.0 },
            Weight::Gaussian { sigma: nu as f64 },
            Weight::Tricube { h: nu as f64 + 1.0 },
            Weight::Cosine,
        ];
        for w in weights {
            let family = if w == Weight::Uniform { "LS" } else { "WLS" };
            list.push((
                family.to_owned(),
                SchemeParams::default().with_weight(w).with_nu(nu),
            ));
        }
    }
    for robust in [Robust::Bisquare, Robust::L1] {
        for (nu, degree) in [
            (2usize, 1usize),
            (3, 1),
            (4, 1),
            (4, 2),
            (5, 2),
            (6, 2),
            (7, 2),
            (8, 3),
        ] {
            for w in [Weight::Uniform, Weight::Tricube { h: nu as f64 + 1.0 }] {
                list.push((
                    "robust".to_owned(),
                    SchemeParams::default()
                        .with_weight(w)
                        .with_nu(nu)
                        .with_degree(degree)
                        .with_robust(robust),
                ));
            }
        }
    }
    list
}

/// The noisy samples of draw `d`.
pub fn draw(study: &NoiseStudy, d: u32) -> Vec<[f64; 2]> {
    let clean = TestCurve::SineMix.sample(study.samples);
    let noise = Noise {
        seed: study.noise.seed.wrapping_add(d as u64),
        ..study.noise
    };
    add_noise(&clean, &noise, true)
}

/// The mean RMSE and mean max error of one scheme over the draws.
pub fn score(study: &NoiseStudy, params: &SchemeParams) -> Result<(f64, f64), SchemeError> {
    let scheme = Scheme::new(params.clone())?;
    let opts = RefineOptions::default().with_levels(study.levels);
    let (mut rmse, mut max) = (0.0, 0.0);
    for d in 0..study.draws {
        let refined = refine_curve(&scheme, &draw(study, d), &opts)?;
        let e = graph_error(&refined, sine_mix, 0.1, 0.9);
        rmse += e.rmse;
        max += e.max;
    }
    let n = study.draws.max(1) as f64;
    Ok((rmse / n, max / n))
}

/// The most draws [`run`] averages: five to eight minutes on one core.
pub const MAX_DRAWS: u32 = 1_000;

/// Runs the whole table.
pub fn run(study: &NoiseStudy) -> Result<StudyReport, SchemeError> {
    if study.draws == 0 || study.draws > MAX_DRAWS {
        return Err(SchemeError::InvalidParameter(format!(
            "the number of draws must be from 1 to {MAX_DRAWS} (each draw refines every scheme \
             and LOWESS, 0.3 to 0.5 s on one core), got {}",
            study.draws
        )));
    }
    let mut rows = Vec::new();
    for (family, params) in study_schemes() {
        let (rmse, max_error) = score(study, &params)?;
        rows.push(StudyRow {
            family,
            scheme: params.describe(),
            rmse,
            max_error,
        });
    }
    Ok(StudyReport {
        setting: study.clone(),
        rows,
        lowess: lowess_reference(study),
    })
}

/// LOWESS (Cleveland 1979): at each sample, a tricube-weighted local linear fit over the
/// `⌈span·n⌉` nearest samples, then `iterations` robustness passes with bisquare weights of
/// the residuals over 6 × their median absolute value. Returns the fitted values.
pub fn lowess(points: &[[f64; 2]], span: f64, iterations: usize) -> Vec<f64> {
    let n = points.len();
    let q = ((span * n as f64).ceil() as usize).clamp(2, n);
    let mut robustness = vec![1.0; n];
    let mut fitted = vec![0.0; n];
    for pass in 0..=iterations {
        for i in 0..n {
            let x0 = points[i][0];
            let mut dist: Vec<f64> = points.iter().map(|p| (p[0] - x0).abs()).collect();
            dist.sort_by(f64::total_cmp);
            let h = dist[q - 1].max(1e-12) * 1.000001;
            let (mut sw, mut sx, mut sy, mut sxx, mut sxy) = (0.0, 0.0, 0.0, 0.0, 0.0);
            for (p, r) in points.iter().zip(&robustness) {
                let u = (p[0] - x0).abs() / h;
                if u >= 1.0 {
                    continue;
                }
                let w = (1.0 - u * u * u).powi(3) * r;
                let dx = p[0] - x0;
                sw += w;
                sx += w * dx;
                sy += w * p[1];
                sxx += w * dx * dx;
                sxy += w * dx * p[1];
            }
            let det = sw * sxx - sx * sx;
            fitted[i] = if det.abs() > 1e-14 * sw * sxx.max(1e-300) {
                (sxx * sy - sx * sxy) / det
            } else if sw > 0.0 {
                sy / sw
            } else {
                points[i][1]
            };
        }
        if pass == iterations {
            break;
        }
        let residuals: Vec<f64> = points
            .iter()
            .zip(&fitted)
            .map(|(p, f)| (p[1] - f).abs())
            .collect();
        let mut sorted = residuals.clone();
        sorted.sort_by(f64::total_cmp);
        let s = sorted[n / 2];
        if s <= 0.0 {
            break;
        }
        for (r, e) in robustness.iter_mut().zip(&residuals) {
            let u = e / (6.0 * s);
            *r = if u < 1.0 { (1.0 - u * u).powi(2) } else { 0.0 };
        }
    }
    fitted
}

/// LOWESS at its best span on the benchmark (spans 0.05 to 0.50 in steps of 0.01).
pub fn lowess_reference(study: &NoiseStudy) -> LowessReference {
    let draws: Vec<Vec<[f64; 2]>> = (0..study.draws).map(|d| draw(study, d)).collect();
    let mut best = LowessReference {
        span: f64::NAN,
        rmse: f64::INFINITY,
    };
    for step in 5..=50 {
        let span = step as f64 / 100.0;
        let mut total = 0.0;
        for pts in &draws {
            let fit = lowess(pts, span, 3);
            let smoothed: Vec<[f64; 2]> = pts.iter().zip(&fit).map(|(p, f)| [p[0], *f]).collect();
            total += graph_error(&smoothed, sine_mix, 0.1, 0.9).rmse;
        }
        let rmse = total / draws.len().max(1) as f64;
        if rmse < best.rmse {
            best = LowessReference { span, rmse };
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lowess_reproduces_a_line_and_rejects_an_outlier() {
        let mut pts: Vec<[f64; 2]> = (0..50).map(|i| [i as f64, 2.0 * i as f64 + 1.0]).collect();
        pts[20][1] += 100.0;
        let fit = lowess(&pts, 0.3, 3);
        for (i, f) in fit.iter().enumerate() {
            assert!((f - (2.0 * i as f64 + 1.0)).abs() < 1e-6, "{i}: {f}");
        }
    }
}
