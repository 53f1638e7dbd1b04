//! Samples of the basic limit function `φ = lim S_a^L δ`, placed in the level-0 parameter
//! with the scheme's parameter shift.

use super::symbol::snap;
use super::{AnalysisError, MAX_SAMPLES, TRIM_TOL, validate};
use crate::mask::Mask;

/// Samples `(t, φ(t))` of the basic limit function: the delta sequence refined `levels` times,
/// `f^L = S_a^L δ`, with `f^L_n` placed at `t = (n + p)/b^L` (`p` the parameter shift of
/// [`Analysis::parameter_shift`](super::Analysis::parameter_shift)), so `t` is in level-0
/// units and the samples span [`Analysis::support`](super::Analysis::support). Since
/// `Σ_n f^L_n = b^L`, the Riemann sum `Σ φ(t) b^{-L}` is 1.
pub fn basic_limit_function(mask: &Mask, levels: u32) -> Result<Vec<[f64; 2]>, AnalysisError> {
    let mask = validate(mask, TRIM_TOL)?;
    let b = mask.arity;
    let n = mask.coeffs.len() - 1;
    // Output length N (b^L - 1)/(b - 1) + 1, checked before allocating.
    let mut len = 1_usize;
    let mut stride = 1_usize;
    for _ in 0..levels {
        len = n
            .checked_mul(stride)
            .and_then(|x| x.checked_add(len))
            .filter(|&x| x <= MAX_SAMPLES)
            .ok_or(AnalysisError::TooManyLevels { levels })?;
        stride = stride
            .checked_mul(b)
            .ok_or(AnalysisError::TooManyLevels { levels })?;
    }
    let mut f = vec![1.0_f64];
    for _ in 0..levels {
        let mut g = vec![0.0; (f.len() - 1) * b + mask.coeffs.len()];
        for (i, &fi) in f.iter().enumerate() {
            if fi != 0.0 {
                for (gj, &a) in g[i * b..].iter_mut().zip(&mask.coeffs) {
                    *gj += a * fi;
                }
            }
        }
        f = g;
    }
    let moment: f64 = mask
        .coeffs
        .iter()
        .enumerate()
        .map(|(i, &a)| (mask.start + i as i64) as f64 * a)
        .sum();
    let shift = snap(moment / (b as f64 * (b - 1) as f64));
    // f^L starts at index start·(b^L - 1)/(b - 1); done in floating point to avoid overflow.
    let h = (b as f64).powi(levels as i32).recip();
    let first = mask.start as f64 * (1.0 - h) / (b - 1) as f64;
    Ok(f.iter()
        .enumerate()
        .map(|(i, &v)| [first + (i as f64 + shift) * h, v])
        .collect())
}
