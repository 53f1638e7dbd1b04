//! The mask of a univariate b-ary subdivision scheme.
//!
//! A scheme refines `f^{k+1}_n = Σ_i a_{n - b i} f^k_i`. The rule `α` (the one that makes the new
//! points `b i + α`) with weights `r_α[λ]` on the window nodes `λ` contributes the mask entries
//! `a_{α - b λ} = r_α[λ]`.

use serde::{Deserialize, Serialize};

use crate::exact::{self, Rational};

/// The coefficients `a_j` of a b-ary scheme, `j = start, start + 1, …`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Mask {
    /// The arity `b` (number of new points per coarse point).
    pub arity: usize,
    /// The index `j` of `coeffs[0]`.
    pub start: i64,
    /// The coefficients `a_start, a_{start+1}, …`.
    pub coeffs: Vec<f64>,
}

impl Mask {
    /// A mask from its arity, the index of its first coefficient and its coefficients.
    pub fn new(arity: usize, start: i64, coeffs: Vec<f64>) -> Self {
        Mask {
            arity,
            start,
            coeffs,
        }
    }

    /// Assembles the mask from the rules: `window[l]` is the node `λ` of rule weight `rules[α][l]`.
    pub fn from_rules(arity: usize, window: &[i64], rules: &[Vec<f64>]) -> Self {
        let b = arity as i64;
        let mut entries: Vec<(i64, f64)> = Vec::new();
        for (alpha, rule) in rules.iter().enumerate() {
            for (&lambda, &w) in window.iter().zip(rule) {
                entries.push((alpha as i64 - b * lambda, w));
            }
        }
        let start = entries.iter().map(|e| e.0).min().unwrap_or(0);
        let end = entries.iter().map(|e| e.0).max().unwrap_or(-1);
        let mut coeffs = vec![0.0; (end - start + 1).max(0) as usize];
        for (j, w) in entries {
            coeffs[(j - start) as usize] += w;
        }
        Mask::new(arity, start, coeffs)
    }

    /// The index of the last coefficient.
    pub fn end(&self) -> i64 {
        self.start + self.coeffs.len() as i64 - 1
    }

    /// The coefficient `a_j` (zero outside the support).
    pub fn get(&self, j: i64) -> f64 {
        if j < self.start || j > self.end() {
            0.0
        } else {
            self.coeffs[(j - self.start) as usize]
        }
    }

    /// The mask with leading and trailing coefficients below `tol` in magnitude removed.
    pub fn trimmed(&self, tol: f64) -> Self {
        let first = self.coeffs.iter().position(|c| c.abs() > tol);
        let last = self.coeffs.iter().rposition(|c| c.abs() > tol);
        match (first, last) {
            (Some(f), Some(l)) => Mask::new(
                self.arity,
                self.start + f as i64,
                self.coeffs[f..=l].to_vec(),
            ),
            _ => Mask::new(self.arity, 0, Vec::new()),
        }
    }
}

/// A mask in exact fractions, `a_j = coeffs[j - start]`: the mask of rules with rational
/// weights ([`crate::CurveRules::exact_mask`]).
#[derive(Clone, Debug, PartialEq)]
pub struct ExactMask {
    /// The arity `b`.
    pub arity: usize,
    /// The index `j` of `coeffs[0]`.
    pub start: i64,
    /// The coefficients `a_start, a_{start+1}, …`.
    pub coeffs: Vec<Rational>,
}

impl ExactMask {
    /// The nearest `f64` of every coefficient.
    pub fn to_mask(&self) -> Mask {
        Mask::new(
            self.arity,
            self.start,
            self.coeffs.iter().map(exact::to_f64).collect(),
        )
    }

    /// The mask without its leading and trailing zero coefficients.
    pub fn trimmed(&self) -> Self {
        use num_traits::Zero;
        let first = self.coeffs.iter().position(|c| !c.is_zero());
        let last = self.coeffs.iter().rposition(|c| !c.is_zero());
        match (first, last) {
            (Some(f), Some(l)) => ExactMask {
                arity: self.arity,
                start: self.start + f as i64,
                coeffs: self.coeffs[f..=l].to_vec(),
            },
            _ => ExactMask {
                arity: self.arity,
                start: 0,
                coeffs: Vec::new(),
            },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn chaikin_mask_from_rules() {
        // Even window {0, 1}, rules at 1/4 and 3/4: (3/4, 1/4) and (1/4, 3/4).
        let m = Mask::from_rules(2, &[0, 1], &[vec![0.75, 0.25], vec![0.25, 0.75]]);
        assert_eq!(m.start, -2);
        assert_eq!(m.coeffs, vec![0.25, 0.75, 0.75, 0.25]);
    }
}
