//! Sum rules and polynomial reproduction decided from the moments of the mask's rules.
//!
//! Rule `α` of a b-ary mask is its subsequence `a_{α+bi}`; its moments about `τ` are
//! `μ_{α,r} = Σ_i a_{α+bi} (α+bi-τ)^r`. The mask has `s` sum rules (`σ_b(z)^s | a(z)`, i.e.
//! `a` vanishes to order `s` at the non-trivial b-th roots of unity) iff `μ_{α,r}` is the same
//! for every `α` and every `r < s`, and it reproduces `Π_d` iff `μ_{α,r} = δ_{r0}` for every
//! `α` and `r ≤ d` (see the module documentation of [`super`]). Both sets of conditions do not
//! depend on the centre of the moments once the lower orders hold, so the centre is free.
//!
//! **Exact masks** are decided in integer arithmetic: with the common denominator `D` the
//! numerators `N_j = D a_j` are integers, the power sums `Σ_i N_{α+bi} (α+bi-m)^r` about the
//! integer `m` in the middle of the mask are compared exactly, and the quotients `a/σ_b^k` come
//! from exact division.
//!
//! **Floating-point masks** are decided in units of the mask's own size: the moments are taken
//! about `τ` (computed from offsets to the middle of the mask) in units of the distance `H` from
//! `τ` to the farther end, so every `|y_j| = |j-τ|/H ≤ 1` and no power of a large index swamps
//! the digits of the small terms, as `Σ a_j j^r` of a wide mask (terms like `(2ν)^r`) or the
//! quotients of repeated division by `σ_b` do. A moment counts as zero when it is at most
//! [`ZERO_MOMENT`] of the sum `S` of the magnitudes of its terms, as non-zero when it is more
//! than [`NONZERO_MOMENT`] of it, and is not decided in between: the count stops there and a
//! warning says that the figure is a lower bound that rounding cannot settle. The least squares
//! rules of every window and degree the options allow, solved in floating point, hold their
//! moment conditions to `4e-12` of `S` and break the next one by `3e-6` of it or more. Other
//! weights fill the gap from both sides: rounding reaches a few `1e-9` of `S` for badly
//! conditioned fits (tricube weights at high degree), and Gaussian weights much narrower than the
//! window have true moments from `2e-11` of `S` up, which a floating-point mask cannot tell from
//! zero below the first bound.

use num_bigint::BigInt;
use num_integer::Integer;
use num_traits::{One, ToPrimitive, Zero};

use crate::exact::Rational;
use crate::mask::{ExactMask, Mask};

/// A floating-point moment at most this fraction of the sum of its terms' magnitudes is zero.
pub const ZERO_MOMENT: f64 = 1e-10;

/// A floating-point moment above this fraction of the sum of its terms' magnitudes is not zero.
pub const NONZERO_MOMENT: f64 = 1e-7;

/// The unit roundoff of `f64`.
const UNIT_ROUNDOFF: f64 = f64::EPSILON / 2.0;

/// What the moments say about the polynomials a mask generates and reproduces.
#[derive(Clone, Debug, PartialEq)]
pub(super) struct Degrees {
    /// The number of sum rules `s`.
    pub sum_rules: usize,
    /// The largest reproduced degree (at most `s - 1`), `None` if constants are not reproduced.
    pub reproduction: Option<usize>,
    /// Conti and Hormann's `τ = a'(1)/b`.
    pub tau: f64,
    /// Where the floating-point moments could not decide (empty for exact masks).
    pub warnings: Vec<String>,
}

/// The largest number of sum rules a mask of `len` coefficients can have: `σ_b^s` has
/// `s (b-1) + 1` coefficients.
fn most_sum_rules(len: usize, b: usize) -> usize {
    len.saturating_sub(1) / (b - 1).max(1)
}

/// How one floating-point moment condition came out.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Verdict {
    Holds,
    Fails,
    /// The deviation, as a fraction of the sum of the terms' magnitudes, lies between
    /// [`ZERO_MOMENT`] and [`NONZERO_MOMENT`].
    Undecided(f64),
}

fn verdict(deviation: f64, scale: f64) -> Verdict {
    if deviation <= ZERO_MOMENT * scale {
        Verdict::Holds
    } else if deviation > NONZERO_MOMENT * scale || deviation.is_nan() {
        Verdict::Fails
    } else {
        Verdict::Undecided(deviation / scale)
    }
}

/// The moments `μ_{α,r}` of every rule for one order, with the sums of their terms' magnitudes.
struct Moments {
    values: Vec<f64>,
    scales: Vec<f64>,
}

/// The sum rules and reproduction degree of a floating-point mask (validated: non-empty,
/// finite, `b ≥ 2`). Every coefficient counts, however small: at high orders the small ones at
/// the ends weigh most.
pub(super) fn float_degrees(mask: &Mask) -> Degrees {
    let b = mask.arity;
    let coeffs = &mask.coeffs;
    let n = coeffs.len();
    // Offsets to the middle of the mask, exact in f64 (n ≤ MAX_MASK_LEN): `j - c`.
    let half = (n as f64 - 1.0) / 2.0;
    let offsets: Vec<f64> = (0..n).map(|i| i as f64 - half).collect();
    let first: f64 = offsets.iter().zip(coeffs).map(|(d, a)| d * a).sum();
    let first_abs: f64 = offsets.iter().zip(coeffs).map(|(d, a)| (d * a).abs()).sum();
    // τ - c, and the bound of its rounding error.
    let shift = first / b as f64;
    let shift_error = (n as f64 + 2.0) * UNIT_ROUNDOFF * first_abs / b as f64;
    let tau = mask.start as f64 + half + shift;
    let h = (half + shift.abs()).max(1.0);
    let y: Vec<f64> = offsets.iter().map(|d| (d - shift) / h).collect();
    // Every |y_j| is off by at most this (τ's error, and the division by h).
    let eta = shift_error / h + 2.0 * UNIT_ROUNDOFF;
    let mut powers = vec![1.0_f64; n];
    let mut bounds = vec![1.0_f64; n];
    let mut moments = |r: usize| -> Moments {
        if r > 0 {
            for ((p, q), &yj) in powers.iter_mut().zip(bounds.iter_mut()).zip(&y) {
                *p *= yj;
                *q *= yj.abs() + eta;
            }
        }
        let mut values = vec![0.0; b];
        let mut scales = vec![0.0; b];
        for (i, &a) in coeffs.iter().enumerate() {
            let alpha = (mask.start + i as i64).rem_euclid(b as i64) as usize;
            values[alpha] += a * powers[i];
            scales[alpha] += a.abs() * bounds[i];
        }
        Moments { values, scales }
    };
    let most = most_sum_rules(n, b);
    let mut warnings = Vec::new();
    let mut table = Vec::new();
    let mut sum_rules = 0;
    while sum_rules < most {
        let m = moments(sum_rules);
        let mean = m.values.iter().sum::<f64>() / b as f64;
        let deviation = m
            .values
            .iter()
            .map(|v| (v - mean).abs())
            .fold(0.0, f64::max);
        let scale = m.scales.iter().copied().fold(0.0, f64::max);
        match verdict(deviation, scale) {
            Verdict::Holds => {
                table.push(m);
                sum_rules += 1;
            }
            Verdict::Fails => break,
            Verdict::Undecided(ratio) => {
                warnings.push(format!(
                    "sum rules: whether there are more than {sum_rules} cannot be decided in \
                     floating point (the next moment condition is off by {ratio:.1e} of the \
                     size of its terms, within what rounding of the rules can do): \
                     {sum_rules} is a lower bound, and so are the generation and reproduction \
                     degrees"
                ));
                break;
            }
        }
    }
    let mut reproduction = None;
    for (r, m) in table.iter().enumerate() {
        let target = if r == 0 { 1.0 } else { 0.0 };
        let deviation = m
            .values
            .iter()
            .map(|v| (v - target).abs())
            .fold(0.0, f64::max);
        let scale = m.scales.iter().copied().fold(0.0, f64::max);
        match verdict(deviation, scale) {
            Verdict::Holds => reproduction = Some(r),
            Verdict::Fails => break,
            Verdict::Undecided(ratio) => {
                let established = reproduction.map_or("none".to_owned(), |d| d.to_string());
                warnings.push(format!(
                    "reproduction: whether degree {r} is reproduced cannot be decided in \
                     floating point (its moment condition is off by {ratio:.1e} of the size of \
                     its terms, within what rounding of the rules can do): the reproduction \
                     degree {established} is a lower bound"
                ));
                break;
            }
        }
    }
    Degrees {
        sum_rules,
        reproduction,
        tau,
        warnings,
    }
}

/// An exact mask as integer numerators over their common denominator.
struct Integers {
    numerators: Vec<BigInt>,
    denominator: BigInt,
}

/// The mask over its common denominator; `None` if that has more than [`MAX_DENOMINATOR_BITS`].
fn integers(coeffs: &[Rational]) -> Option<Integers> {
    let mut denominator = BigInt::one();
    for c in coeffs {
        denominator = denominator.lcm(c.denom());
        if denominator.bits() > MAX_DENOMINATOR_BITS {
            return None;
        }
    }
    let numerators = coeffs
        .iter()
        .map(|c| c.numer() * (&denominator / c.denom()))
        .collect();
    Some(Integers {
        numerators,
        denominator,
    })
}

/// The largest common denominator of an exact mask decided exactly, in bits (the rules' exact
/// fractions have at most [`crate::exact::MAX_BITS`] each, and `b ≤ 16` of them share one).
const MAX_DENOMINATOR_BITS: u64 = 1 << 16;

/// The most arithmetic of [`exact_degrees`], in products of 64-bit words (a few tens of
/// milliseconds); the masks of rules need far less, as their sum rules end at `p + 2`.
pub const MAX_EXACT_WORK: u64 = 50_000_000;

/// The 64-bit words of an integer.
fn words(x: &BigInt) -> u64 {
    x.bits() / 64 + 1
}

/// The sum rules and reproduction degree of an exact mask (non-empty, `b ≥ 2`), decided
/// exactly, and its quotients `a/σ_b^k`, `k = 0..=s`, rounded to `f64`; `None` if that would
/// take more than [`MAX_EXACT_WORK`] (masks with very many sum rules, or enormous fractions).
pub(super) fn exact_degrees(mask: &ExactMask) -> Option<(Degrees, Vec<Vec<f64>>)> {
    let b = mask.arity;
    let n = mask.coeffs.len();
    let Integers {
        numerators,
        denominator,
    } = integers(&mask.coeffs)?;
    let mut work = 0_u64;
    let mut charge = |units: u64| -> Option<()> {
        work = work.saturating_add(units);
        (work <= MAX_EXACT_WORK).then_some(())
    };
    // Offsets to an integer near the middle: |j - m| ≤ n.
    let middle = (n as i64 - 1) / 2;
    let offsets: Vec<BigInt> = (0..n as i64).map(|i| BigInt::from(i - middle)).collect();
    let coset = |i: usize| (mask.start + i as i64).rem_euclid(b as i64) as usize;
    let most = most_sum_rules(n, b);
    let numerator_words: u64 = numerators.iter().map(words).sum();
    // Power sums Σ_i N_{α+bi} (α+bi-m)^r of every rule, for r = 0..=s-1.
    let mut power_sums: Vec<BigInt> = Vec::new();
    let mut powers: Vec<BigInt> = vec![BigInt::one(); n];
    let mut sum_rules = 0;
    while sum_rules < most {
        if sum_rules > 0 {
            for (p, d) in powers.iter_mut().zip(&offsets) {
                *p *= d;
            }
        }
        charge(numerator_words.saturating_mul(powers.first().map_or(1, words)))?;
        let mut sums = vec![BigInt::zero(); b];
        for (i, (nj, p)) in numerators.iter().zip(&powers).enumerate() {
            sums[coset(i)] += nj * p;
        }
        if sums.iter().any(|s| s != &sums[0]) {
            break;
        }
        power_sums.push(sums.swap_remove(0));
        sum_rules += 1;
    }
    // The divisions below: s passes of b subtractions per coefficient.
    charge(
        (sum_rules as u64)
            .saturating_mul(b as u64)
            .saturating_mul(numerator_words),
    )?;
    // τ - m = U/(bD) with U = Σ_j (j-m) N_j.
    let u: BigInt = numerators.iter().zip(&offsets).map(|(nj, d)| nj * d).sum();
    let bd = &denominator * BigInt::from(b);
    let tau_offset = Rational::new(u.clone(), bd.clone());
    let tau = (Rational::from_integer(BigInt::from(mask.start + middle)) + tau_offset)
        .to_f64()
        .unwrap_or(f64::NAN);
    // Σ a (j-τ)^r = Σ_k C(r,k) (m-τ)^{r-k} P_k / D; times D (bD)^r:
    // Σ_k C(r,k) (-U)^{r-k} (bD)^k P_k, which must be D (bD)^r δ_{r0}. The power sums of all
    // rules agree below s, so the first rule's stand for all.
    let minus_u = -u;
    let mut reproduction = None;
    for r in 0..sum_rules {
        let mut total = BigInt::zero();
        let mut binomial = BigInt::one();
        let mut bd_power = BigInt::one();
        for (k, pk) in power_sums.iter().enumerate().take(r + 1) {
            // The term has about r times the words of bD, times those of P_k.
            charge(
                (r as u64 + 1)
                    .saturating_mul(words(&bd))
                    .saturating_mul(words(pk)),
            )?;
            if k > 0 {
                binomial = binomial * BigInt::from(r + 1 - k) / BigInt::from(k);
                bd_power *= &bd;
            }
            total += &binomial * num_traits::pow(minus_u.clone(), r - k) * &bd_power * pk;
        }
        let target = if r == 0 {
            denominator.clone()
        } else {
            BigInt::zero()
        };
        if total != target {
            break;
        }
        reproduction = Some(r);
    }
    // Exact division by σ_b from the top: the remainder is zero for k ≤ s.
    let mut quotient = numerators;
    let mut quotients = Vec::with_capacity(sum_rules + 1);
    let round = |q: &[BigInt]| -> Vec<f64> {
        q.iter()
            .map(|x| {
                Rational::new(x.clone(), denominator.clone())
                    .to_f64()
                    .unwrap_or(f64::NAN)
            })
            .collect()
    };
    quotients.push(round(&quotient));
    for _ in 0..sum_rules {
        let mut rest = quotient;
        let top = rest.len() - 1;
        let mut q = vec![BigInt::zero(); top + 2 - b];
        for i in (b - 1..=top).rev() {
            let qi = std::mem::take(&mut rest[i]);
            for rt in &mut rest[i + 1 - b..i] {
                *rt -= &qi;
            }
            q[i + 1 - b] = qi;
        }
        debug_assert!(rest.iter().all(|x| x.is_zero()));
        quotients.push(round(&q));
        quotient = q;
    }
    let degrees = Degrees {
        sum_rules,
        reproduction,
        tau,
        warnings: Vec::new(),
    };
    Some((degrees, quotients))
}
