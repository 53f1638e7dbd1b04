//! Rules in exact rational arithmetic, for the weights where they are rational: uniform, and
//! inverse distance with a whole power. The paper writes its rules this way:
//! `f_{2i} = 1/688 (72 f_{i-2} + 147 f_{i-1} + 378 f_i + 63 f_{i+1} + 28 f_{i+2})`.
//!
//! In exact arithmetic the normal equations (2.3) are as good as any other route, so this module
//! solves them by fraction-exact Gaussian elimination.
//!
//! Fractions of wide windows and high degrees grow to thousands of digits, and their arithmetic
//! with them: the work is bounded. A system with more than [`MAX_WORK`] multiply-adds is not
//! started, and one whose numbers grow past [`MAX_BITS`] bits, or whose arithmetic passes its
//! share of [`MAX_COST`], is abandoned ([`ExactSkip::TooLarge`]); the caller keeps the float
//! rule. A level's exact rules so take a fraction of a second at most.

use num_bigint::BigInt;
use num_integer::Integer;
use num_rational::BigRational;
use num_traits::{One, Signed, Zero};

/// An exact fraction.
pub type Rational = BigRational;

/// The most multiply-adds (normal matrix plus elimination) of a system solved exactly.
pub const MAX_WORK: usize = 200_000;

/// The most bits (numerator plus denominator) of any number in an exact solve.
pub const MAX_BITS: u64 = 2048;

/// The most arithmetic of the exact rules of one level, in 64-bit word products
/// (`Σ (bits/64 + 1)²` over the operations; a unit is a few microseconds), shared by its rules.
pub const MAX_COST: u64 = 60_000;

/// Why an exact rule was not made.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ExactSkip {
    /// The fit is singular, or a weight is infinite away from the evaluation point.
    NotRational,
    /// The fractions would be too large to compute in reasonable time (see the module docs).
    TooLarge,
}

/// The running size and cost of an exact solve.
struct Budget {
    cost: u64,
    max: u64,
}

impl Budget {
    /// Charges one operation on `r`; fails when `r` or the total passes the bounds.
    fn charge(&mut self, r: &Rational) -> Result<(), ExactSkip> {
        let bits = r.numer().bits() + r.denom().bits();
        if bits > MAX_BITS {
            return Err(ExactSkip::TooLarge);
        }
        let words = bits / 64 + 1;
        self.cost = self.cost.saturating_add(words * words);
        if self.cost > self.max {
            return Err(ExactSkip::TooLarge);
        }
        Ok(())
    }
}

/// A fraction `num/den`.
pub fn ratio(num: i64, den: i64) -> Rational {
    Rational::new(BigInt::from(num), BigInt::from(den))
}

/// The weight `1/d^power` of a node at exact distance `d` (`None` for `d = 0`, `power > 0`).
fn inverse_weight(d: &Rational, power: u32) -> Option<Rational> {
    if power == 0 {
        return Some(Rational::one());
    }
    if d.is_zero() {
        return None;
    }
    let mut w = Rational::one();
    for _ in 0..power {
        w /= d;
    }
    Some(w)
}

/// Solves `G y = rhs` exactly (G square, non-singular) by Gaussian elimination.
fn solve(
    mut g: Vec<Vec<Rational>>,
    mut rhs: Vec<Rational>,
    budget: &mut Budget,
) -> Result<Vec<Rational>, ExactSkip> {
    let n = rhs.len();
    for col in 0..n {
        let pivot = (col..n)
            .find(|&r| !g[r][col].is_zero())
            .ok_or(ExactSkip::NotRational)?;
        g.swap(col, pivot);
        rhs.swap(col, pivot);
        for r in col + 1..n {
            if g[r][col].is_zero() {
                continue;
            }
            let factor = &g[r][col] / &g[col][col];
            let (upper, lower) = g.split_at_mut(r);
            for (target, source) in lower[0][col..].iter_mut().zip(&upper[col][col..]) {
                *target -= &factor * source;
                budget.charge(target)?;
            }
            let delta = &factor * &rhs[col];
            rhs[r] -= delta;
            budget.charge(&rhs[r])?;
        }
    }
    let mut y = vec![Rational::zero(); n];
    for r in (0..n).rev() {
        let mut acc = rhs[r].clone();
        for c in r + 1..n {
            acc -= &g[r][c] * &y[c];
            budget.charge(&acc)?;
        }
        y[r] = acc / &g[r][r];
    }
    Ok(y)
}

/// The exact rule of the weighted fit over `nodes` with weights `w(node) = 1/d^power`, `d` the
/// distance to `x`, for the monomials `exponents` (each a tuple of powers per axis). `nodes`
/// and `x` have one coordinate per axis. Fails with [`ExactSkip::NotRational`] if the fit is
/// singular or has an infinite weight that is not simply the evaluation point itself, and with
/// [`ExactSkip::TooLarge`] past the bounds of the module docs.
pub fn exact_rule(
    nodes: &[Vec<Rational>],
    x: &[Rational],
    exponents: &[Vec<u32>],
    power: u32,
    weights: &dyn Fn(&[Rational]) -> Option<Rational>,
) -> Result<Vec<Rational>, ExactSkip> {
    exact_rule_within(nodes, x, exponents, power, weights, MAX_COST)
}

/// [`exact_rule`] with at most `max_cost` units of arithmetic (see [`MAX_COST`]); a level of
/// `r` rules gives each `MAX_COST / r`.
pub fn exact_rule_within(
    nodes: &[Vec<Rational>],
    x: &[Rational],
    exponents: &[Vec<u32>],
    power: u32,
    weights: &dyn Fn(&[Rational]) -> Option<Rational>,
    max_cost: u64,
) -> Result<Vec<Rational>, ExactSkip> {
    let m = nodes.len();
    let n = exponents.len();
    if let Some(hit) = nodes.iter().position(|p| p.as_slice() == x)
        && power > 0
    {
        // The limit of an infinite weight at the evaluation point: interpolation.
        let mut r = vec![Rational::zero(); m];
        r[hit] = Rational::one();
        return Ok(r);
    }
    let work = m
        .saturating_mul(n)
        .saturating_mul(n)
        .saturating_add(n.saturating_mul(n).saturating_mul(n));
    if work > MAX_WORK {
        return Err(ExactSkip::TooLarge);
    }
    let mut budget = Budget {
        cost: 0,
        max: max_cost,
    };
    let mono = |p: &[Rational], e: &[u32]| -> Rational {
        let mut v = Rational::one();
        for (c, &k) in p.iter().zip(e) {
            for _ in 0..k {
                v *= c;
            }
        }
        v
    };
    let w: Vec<Rational> = nodes
        .iter()
        .map(|p| weights(p))
        .collect::<Option<_>>()
        .ok_or(ExactSkip::NotRational)?;
    let design: Vec<Vec<Rational>> = nodes
        .iter()
        .map(|p| exponents.iter().map(|e| mono(p, e)).collect())
        .collect();
    let mut g = vec![vec![Rational::zero(); n]; n];
    for (row, wl) in design.iter().zip(&w) {
        budget.charge(wl)?;
        for i in 0..n {
            let wi = wl * &row[i];
            // G is symmetric: accumulate the upper triangle, mirror it below.
            for j in i..n {
                g[i][j] += &wi * &row[j];
                budget.charge(&g[i][j])?;
            }
        }
    }
    for i in 1..n {
        let (upper, lower) = g.split_at_mut(i);
        for (j, row) in upper.iter().enumerate() {
            lower[0][j] = row[i].clone();
        }
    }
    let v: Vec<Rational> = exponents.iter().map(|e| mono(x, e)).collect();
    let y = solve(g, v, &mut budget)?;
    Ok(design
        .iter()
        .zip(&w)
        .map(|(row, wl)| {
            let mut acc = Rational::zero();
            for (a, b) in row.iter().zip(&y) {
                acc += a * b;
            }
            acc * wl
        })
        .collect())
}

/// The exact weight `1/d^power` of the univariate distance `|x - λ|`.
pub fn univariate_weight(x: &Rational, power: u32) -> impl Fn(&[Rational]) -> Option<Rational> {
    let x = x.clone();
    move |p: &[Rational]| inverse_weight(&(&x - &p[0]).abs(), power)
}

/// The exact product weight `1/(|x-λ| |y-δ|)^power`.
pub fn product_weight(x: &[Rational], power: u32) -> impl Fn(&[Rational]) -> Option<Rational> {
    let x = x.to_vec();
    move |p: &[Rational]| {
        let a = inverse_weight(&(&x[0] - &p[0]).abs(), power)?;
        let b = inverse_weight(&(&x[1] - &p[1]).abs(), power)?;
        Some(a * b)
    }
}

/// The exact radial weight `1/(dx² + dy²)^(power/2)` for an even power (rational then).
pub fn radial_weight(
    x: &[Rational],
    power: u32,
) -> Option<impl Fn(&[Rational]) -> Option<Rational>> {
    if !power.is_multiple_of(2) {
        return None;
    }
    let x = x.to_vec();
    Some(move |p: &[Rational]| {
        let dx = &x[0] - &p[0];
        let dy = &x[1] - &p[1];
        let d2 = &dx * &dx + &dy * &dy;
        inverse_weight(&d2, power / 2)
    })
}

/// A fraction as the paper writes it: `5/16`, `-3/32`, `1`.
pub fn format_fraction(r: &Rational) -> String {
    if r.denom().is_one() {
        r.numer().to_string()
    } else {
        format!("{}/{}", r.numer(), r.denom())
    }
}

/// A rule with its common denominator factored out: `1/688 (72, 147, 378, 63, 28)`.
pub fn format_common(rule: &[Rational]) -> String {
    let den = rule.iter().fold(BigInt::one(), |acc, r| acc.lcm(r.denom()));
    let nums: Vec<String> = rule
        .iter()
        .map(|r| {
            (r * Rational::from_integer(den.clone()))
                .to_integer()
                .to_string()
        })
        .collect();
    if den.is_one() {
        format!("({})", nums.join(", "))
    } else {
        format!("1/{den} ({})", nums.join(", "))
    }
}

/// The nearest `f64` of a fraction.
pub fn to_f64(r: &Rational) -> f64 {
    use num_traits::ToPrimitive;
    r.to_f64().unwrap_or(f64::NAN)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn nodes(ls: &[i64]) -> Vec<Vec<Rational>> {
        ls.iter().map(|&l| vec![ratio(l, 1)]).collect()
    }

    #[test]
    fn paper_m3_rule_is_exact() {
        // (2.6): w = 1/|1/4 - λ|, line fit, f_{2i+1} = (1, 10, 5)/16.
        let x = ratio(1, 4);
        let e = vec![vec![0], vec![1]];
        let r = exact_rule(
            &nodes(&[-1, 0, 1]),
            std::slice::from_ref(&x),
            &e,
            1,
            &univariate_weight(&x, 1),
        )
        .expect("rule");
        assert_eq!(format_common(&r), "1/16 (1, 10, 5)");
        assert_eq!(format_fraction(&r[1]), "5/8");
    }

    #[test]
    fn interpolates_at_a_node() {
        let x = ratio(0, 1);
        let e = vec![vec![0], vec![1]];
        let r = exact_rule(
            &nodes(&[-1, 0, 1]),
            std::slice::from_ref(&x),
            &e,
            1,
            &univariate_weight(&x, 1),
        )
        .expect("rule");
        assert_eq!(format_common(&r), "(0, 1, 0)");
    }
}
