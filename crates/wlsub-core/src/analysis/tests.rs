//! Tests of the analysis against closed forms: B-splines of any arity and order, Chaikin,
//! the four-point and Daubechies schemes, malformed masks, the basic limit function and the
//! asymptotic similarity of non-stationary masks.

use super::*;
use approx::assert_relative_eq;
use proptest::prelude::*;

fn scaled(coeffs: &[f64], denominator: f64) -> Vec<f64> {
    coeffs.iter().map(|c| c / denominator).collect()
}

fn convolve(a: &[f64], b: &[f64]) -> Vec<f64> {
    let mut out = vec![0.0; a.len() + b.len() - 1];
    for (i, x) in a.iter().enumerate() {
        for (j, y) in b.iter().enumerate() {
            out[i + j] += x * y;
        }
    }
    out
}

/// The b-ary B-spline of order n: a(z) = b σ_b(z)^n / b^n.
fn bspline(arity: usize, order: usize) -> Vec<f64> {
    let sigma = vec![1.0; arity];
    let mut p = vec![1.0];
    for _ in 0..order {
        p = convolve(&p, &sigma);
    }
    let f = (arity as f64).powi(order as i32 - 1);
    p.iter().map(|x| x / f).collect()
}

fn run(mask: &Mask) -> Analysis {
    analyze(mask, &AnalysisOptions::default()).expect("valid mask")
}

/// Asserts `lower ≤ exact ≤ upper` and both ends within `tol` of `exact`.
fn assert_bracket(a: &Analysis, exact: f64, tol: f64) {
    let [lo, hi] = a.holder;
    assert!(
        lo <= exact && exact <= hi,
        "{:?} does not contain {exact}",
        a.holder
    );
    assert!(
        exact - lo <= tol && hi - exact <= tol,
        "{:?} not within {tol}",
        a.holder
    );
}

fn four_point() -> Mask {
    Mask::new(2, -3, scaled(&[-1., 0., 9., 16., 9., 0., -1.], 16.))
}

#[test]
fn cubic_bspline() {
    let a = run(&Mask::new(2, -2, scaled(&[1., 4., 6., 4., 1.], 8.)));
    assert_eq!(a.sum_rules, 4);
    assert_eq!(a.generation_degree, Some(3));
    assert_eq!(a.reproduction_degree, Some(1));
    assert_eq!(a.parameter_shift, 0.0);
    assert_bracket(&a, 3.0, 0.01);
    // Hölder exponent exactly 3 means C², not C³.
    assert_eq!(a.continuity, Some(2));
    assert_eq!(a.support, [-2.0, 2.0]);
    assert_eq!(a.symbol, "(z^-2 + 4 z^-1 + 6 + 4 z + z^2)/8");
}

#[test]
fn chaikin() {
    let a = run(&Mask::new(2, -2, scaled(&[1., 3., 3., 1.], 4.)));
    assert_eq!(a.sum_rules, 3);
    assert_bracket(&a, 2.0, 0.01);
    assert_eq!(a.continuity, Some(1));
    assert_eq!(a.reproduction_degree, Some(1));
    // New points at 1/4 and 3/4 between coarse points: t^k_n = (n - 1/2)/2^k.
    assert_eq!(a.parameter_shift, -0.5);
    assert_eq!(a.support, [-2.0, 1.0]);
    for v in &a.variance_factors {
        assert_relative_eq!(*v, 10.0 / 16.0, epsilon = 1e-15);
    }
}

#[test]
fn four_point_scheme() {
    let a = run(&four_point());
    assert_eq!(a.sum_rules, 4);
    assert_eq!(a.reproduction_degree, Some(3));
    assert!(a.holder[0] >= 1.9 && a.holder[1] <= 2.01, "{:?}", a.holder);
    assert!(a.holder[0] <= 2.0 && 2.0 <= a.holder[1]);
    assert_eq!(a.continuity, Some(1));
    assert_eq!(a.symbol, "(-z^-3 + 9 z^-1 + 16 + 9 z - z^3)/16");
    // Interpolatory even rule, odd rule (-1, 9, 9, -1)/16.
    assert_relative_eq!(a.variance_factors[0], 1.0);
    assert_relative_eq!(a.variance_factors[1], 164.0 / 256.0);
}

#[test]
fn quartic_bspline() {
    let a = run(&Mask::new(2, -3, scaled(&[1., 5., 10., 10., 5., 1.], 16.)));
    assert_eq!(a.sum_rules, 5);
    assert_bracket(&a, 4.0, 0.01);
    assert_eq!(a.continuity, Some(3));
    assert_eq!(a.reproduction_degree, Some(1));
}

#[test]
fn ternary_quadratic_bspline() {
    let coeffs = bspline(3, 3);
    for (c, e) in coeffs.iter().zip([1., 3., 6., 7., 6., 3., 1.]) {
        assert_relative_eq!(*c, e / 9.0, epsilon = 1e-15);
    }
    let a = run(&Mask::new(3, -3, coeffs));
    assert_eq!(a.sum_rules, 3);
    // Order-3 B-spline: piecewise quadratic, Hölder exponent s - 1 = 2.
    assert_bracket(&a, 2.0, 0.01);
    assert_eq!(a.continuity, Some(1));
    assert_eq!(a.support, [-1.5, 1.5]);
    assert_eq!(a.parameter_shift, 0.0);
}

#[test]
fn bsplines_of_any_arity_and_order() {
    for arity in 2..=4 {
        for order in 1..=6 {
            let coeffs = bspline(arity, order);
            let a = run(&Mask::new(arity, 0, coeffs));
            assert_eq!(a.sum_rules, order, "b = {arity}, n = {order}");
            assert_bracket(&a, order as f64 - 1.0, 1e-6);
            let expected = (order >= 2).then(|| order as u32 - 2);
            assert_eq!(a.continuity, expected, "b = {arity}, n = {order}");
            assert_eq!(
                a.reproduction_degree,
                Some(order.min(2) - 1),
                "b = {arity}, n = {order}, {a:?}"
            );
        }
    }
}

#[test]
fn daubechies_d4_closed_form() {
    // Daubechies & Lagarias: the D4 scaling function has Hölder exponent 2 - log2(1 + √3).
    let r = 3f64.sqrt();
    let coeffs = scaled(&[1. + r, 3. + r, 3. - r, 1. - r], 4.);
    let a = run(&Mask::new(2, 0, coeffs));
    assert_eq!(a.sum_rules, 2);
    assert_bracket(&a, 2.0 - (1.0 + r).log2(), 1e-6);
    assert_eq!(a.continuity, Some(0));
}

#[test]
fn reproduction_of_dual_and_ternary_interpolatory_schemes() {
    let dual = Mask::new(
        2,
        -4,
        scaled(&[-5., -7., 35., 105., 105., 35., -7., -5.], 128.),
    );
    let a = run(&dual);
    assert_eq!(a.reproduction_degree, Some(3));
    assert_eq!(a.parameter_shift, -0.5);
    assert_eq!(a.continuity, Some(2));
    // Ternary interpolatory 4-point scheme: cubic Lagrange weights at 1/3 and 2/3.
    let third = scaled(&[-5., 60., 30., -4.], 81.);
    let two_thirds = scaled(&[-4., 30., 60., -5.], 81.);
    let rules = [vec![0., 1., 0., 0.], third, two_thirds];
    let a = run(&Mask::from_rules(3, &[-1, 0, 1, 2], &rules));
    assert_eq!(a.sum_rules, 4);
    assert_eq!(a.reproduction_degree, Some(3));
    assert_eq!(a.parameter_shift, 0.0);
    assert_eq!(a.continuity, Some(1));
    assert!(a.holder[0] > 1.0 && a.holder[1] < 2.0, "{:?}", a.holder);
}

#[test]
fn non_convergent_masks() {
    // a(z) = 2: sub-masks (2) and (0), no sum rule.
    for mask in [
        Mask::new(2, 0, vec![2.0]),
        Mask::new(2, 0, vec![1.0, 0.0, 1.0]),
        // 1 + z^3 satisfies one sum rule but its limit is a step function.
        Mask::new(2, 0, vec![1.0, 0.0, 0.0, 1.0]),
    ] {
        let a = run(&mask);
        assert_eq!(a.continuity, None, "{mask:?}");
        assert!(a.holder[0] <= a.holder[1]);
        assert!(a.holder[0] <= 0.0);
    }
    let a = run(&Mask::new(2, 0, vec![2.0]));
    assert_eq!(a.sum_rules, 0);
    assert_eq!(a.generation_degree, None);
    assert_eq!(a.reproduction_degree, None);
}

#[test]
fn malformed_masks_are_errors() {
    let opts = AnalysisOptions::default();
    assert!(matches!(
        analyze(&Mask::new(2, 0, vec![]), &opts),
        Err(AnalysisError::EmptyMask)
    ));
    assert!(matches!(
        analyze(&Mask::new(2, 0, vec![0.0, 0.0]), &opts),
        Err(AnalysisError::EmptyMask)
    ));
    assert!(matches!(
        analyze(&Mask::new(1, 0, vec![1.0]), &opts),
        Err(AnalysisError::ArityTooSmall { arity: 1 })
    ));
    assert!(matches!(
        analyze(&Mask::new(0, 0, vec![1.0]), &opts),
        Err(AnalysisError::ArityTooSmall { arity: 0 })
    ));
    assert!(matches!(
        analyze(&Mask::new(2, -1, vec![1.0, f64::NAN, 1.0]), &opts),
        Err(AnalysisError::NonFiniteCoefficient { index: 0 })
    ));
    assert!(matches!(
        analyze(&Mask::new(2, 0, vec![f64::INFINITY]), &opts),
        Err(AnalysisError::NonFiniteCoefficient { index: 0 })
    ));
    assert!(matches!(
        analyze(&Mask::new(2, 0, vec![0.5, 1.0, 0.25]), &opts),
        Err(AnalysisError::WrongSum { .. })
    ));
    assert!(matches!(
        analyze(&Mask::new(1 << 20, 0, vec![1.0]), &opts),
        Err(AnalysisError::ArityTooLarge { .. })
    ));
    assert!(matches!(
        analyze(&Mask::new(2, i64::MIN, vec![2.0]), &opts),
        Err(AnalysisError::StartOutOfRange { .. })
    ));
    assert!(matches!(
        basic_limit_function(&Mask::new(2, 0, vec![]), 3),
        Err(AnalysisError::EmptyMask)
    ));
    assert!(matches!(
        basic_limit_function(&four_point(), 40),
        Err(AnalysisError::TooManyLevels { levels: 40 })
    ));
}

#[test]
fn trims_negligible_end_coefficients() {
    let a = run(&Mask::new(2, -3, vec![0.0, 0.25, 0.75, 0.75, 0.25, 1e-17]));
    assert_eq!(a.mask_start, -2);
    assert_eq!(a.mask, vec![0.25, 0.75, 0.75, 0.25]);
    assert_eq!(a.sum_rules, 3);
}

#[test]
fn ten_coefficient_mask_is_bounded() {
    // A generic mask with one sum rule: (1 + z) q(z), q with no symmetry.
    let q = [0.1, -0.3, 0.7, 0.2, 1.0, -0.4, 0.6, 0.3, -0.2];
    let p = convolve(&q, &[1.0, 1.0]);
    let sum: f64 = p.iter().sum();
    let mask = Mask::new(2, -5, p.iter().map(|x| x * 2.0 / sum).collect());
    assert_eq!(mask.coeffs.len(), 10);
    let a = run(&mask);
    assert_eq!(a.sum_rules, 1);
    assert!(a.holder[0].is_finite() && a.holder[0] <= a.holder[1]);
    assert!(a.product_length >= 1);
    // Even a zero time budget returns valid (looser) bounds without panicking.
    let options = AnalysisOptions {
        time_budget: Duration::ZERO,
        ..AnalysisOptions::default()
    };
    let quick = analyze(&mask, &options).expect("valid mask");
    assert!(quick.holder[0] <= a.holder[1] + 1e-9 && a.holder[0] <= quick.holder[1] + 1e-9);
}

#[test]
fn zero_budget_still_brackets_the_four_point_scheme() {
    let options = AnalysisOptions {
        max_product_length: 0,
        time_budget: Duration::ZERO,
        limit_levels: 0,
    };
    let a = analyze(&four_point(), &options).expect("valid mask");
    assert!(a.holder[0] <= 2.0 && 2.0 <= a.holder[1], "{:?}", a.holder);
}

#[test]
fn json_field_names() {
    let a = run(&four_point());
    let json = serde_json::to_value(&a).expect("serialisable");
    for key in [
        "sum_rules",
        "generation_degree",
        "reproduction_degree",
        "continuity",
        "holder",
        "support",
        "variance_factors",
    ] {
        assert!(json.get(key).is_some(), "missing {key}");
    }
    let report = level_distances(&[four_point()], &four_point());
    let json = serde_json::to_value(&report).expect("serialisable");
    assert!(json.get("level_distances").is_some());
}

#[test]
fn basic_limit_function_of_cubic_bspline() {
    let mask = Mask::new(2, -2, scaled(&[1., 4., 6., 4., 1.], 8.));
    let levels = 8;
    let samples = basic_limit_function(&mask, levels).expect("valid mask");
    let at = |t: f64| {
        samples
            .iter()
            .find(|s| (s[0] - t).abs() < 1e-12)
            .map(|s| s[1])
            .expect("sample at t")
    };
    assert!((at(0.0) - 2.0 / 3.0).abs() < 1e-3);
    assert!((at(1.0) - 1.0 / 6.0).abs() < 1e-3);
    assert!((at(-1.0) - 1.0 / 6.0).abs() < 1e-3);
    let h = 0.5_f64.powi(levels as i32);
    let integral: f64 = samples.iter().map(|s| s[1] * h).sum();
    assert_relative_eq!(integral, 1.0, epsilon = 1e-12);
    assert!(samples.iter().all(|s| (-2.0..=2.0).contains(&s[0])));
    assert_relative_eq!(samples[1][0] - samples[0][0], h, epsilon = 1e-15);
}

#[test]
fn basic_limit_function_uses_the_parameter_shift() {
    // Chaikin's limit is the quadratic B-spline centred at the node, t = -1/2, peak 3/4.
    let mask = Mask::new(2, -2, scaled(&[1., 3., 3., 1.], 4.));
    let samples = basic_limit_function(&mask, 10).expect("valid mask");
    let peak =
        samples.iter().copied().fold(
            [0.0, f64::NEG_INFINITY],
            |m, s| if s[1] > m[1] { s } else { m },
        );
    assert!((peak[0] + 0.5).abs() < 1e-3, "{peak:?}");
    assert!((peak[1] - 0.75).abs() < 1e-3, "{peak:?}");
    let zero = basic_limit_function(&mask, 0).expect("valid mask");
    assert_eq!(zero, vec![[-0.5, 1.0]]);
}

/// The 4-point scheme with tension `w`: a = (-w, 0, 1/2 + w, 1, 1/2 + w, 0, -w).
fn four_point_tension(w: f64) -> Mask {
    Mask::new(2, -3, vec![-w, 0.0, 0.5 + w, 1.0, 0.5 + w, 0.0, -w])
}

#[test]
fn geometrically_converging_masks_are_asymptotically_similar() {
    let limit = four_point_tension(1.0 / 16.0);
    let masks: Vec<Mask> = (0..12)
        .map(|k| four_point_tension(1.0 / 16.0 + 0.25_f64.powi(k) / 8.0))
        .collect();
    let report = level_distances(&masks, &limit);
    assert_eq!(report.level_distances.len(), 12);
    assert_relative_eq!(report.level_distances[0], 0.125, epsilon = 1e-15);
    assert!(report.asymptotically_similar);
    let rate = report.decay_rate.expect("rate");
    assert!((rate - 0.25).abs() < 1e-6, "{rate}");
}

#[test]
fn non_converging_masks_are_not_asymptotically_similar() {
    let limit = four_point_tension(1.0 / 16.0);
    // Levelling off at distance 0.05.
    let plateau: Vec<Mask> = (0..12)
        .map(|k| four_point_tension(1.0 / 16.0 + 0.05 + 0.25_f64.powi(k) / 8.0))
        .collect();
    assert!(!level_distances(&plateau, &limit).asymptotically_similar);
    // Oscillating.
    let alternating: Vec<Mask> = (0..12)
        .map(|k| four_point_tension(1.0 / 16.0 + if k % 2 == 0 { 0.1 } else { -0.1 }))
        .collect();
    let report = level_distances(&alternating, &limit);
    assert!(!report.asymptotically_similar);
    assert!(report.decay_rate.is_some_and(|r| (r - 1.0).abs() < 1e-12));
    // Wrong arity and no masks at all.
    let ternary = Mask::new(3, 0, vec![1.0, 1.0, 1.0]);
    let report = level_distances(&[ternary], &limit);
    assert_eq!(report.level_distances, vec![f64::INFINITY]);
    assert!(!report.asymptotically_similar);
    assert!(!level_distances(&[], &limit).asymptotically_similar);
}

#[test]
fn identical_masks_are_asymptotically_similar() {
    let limit = four_point();
    let report = level_distances(&vec![limit.clone(); 5], &limit);
    assert_eq!(report.level_distances, vec![0.0; 5]);
    assert!(report.asymptotically_similar);
    assert_eq!(report.decay_rate, Some(0.0));
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(24))]

    /// Random masks σ_b^s q: the analysis never panics, finds at least s sum rules, and its
    /// continuity and bracket are consistent.
    #[test]
    fn random_masks(
        arity in 2_usize..=3,
        s in 0_usize..=3,
        q in proptest::collection::vec(-1.0_f64..1.0, 1..5),
        start in -6_i64..=2,
    ) {
        let mut p = q.clone();
        for _ in 0..s {
            p = convolve(&p, &vec![1.0; arity]);
        }
        let sum: f64 = p.iter().sum();
        prop_assume!(sum.abs() > 1e-3);
        let coeffs: Vec<f64> = p.iter().map(|x| x * arity as f64 / sum).collect();
        let options = AnalysisOptions {
            max_product_length: 8,
            ..AnalysisOptions::default()
        };
        let a = analyze(&Mask::new(arity, start, coeffs), &options).expect("valid mask");
        prop_assert!(a.sum_rules >= s);
        prop_assert!(a.holder[0] <= a.holder[1]);
        prop_assert!(a.holder[1] <= a.sum_rules as f64 + 1e-9);
        if let Some(k) = a.continuity {
            prop_assert!((k as f64) < a.holder[0]);
            prop_assert!(a.holder[0] <= k as f64 + 1.0);
        } else {
            prop_assert!(a.holder[0] <= 0.0);
        }
        if let Some(d) = a.reproduction_degree {
            prop_assert!(Some(d) <= a.generation_degree);
        }
    }

    /// Multiplying a(z) by σ_b(z)/b convolves φ with a box: the exponent rises by exactly 1.
    #[test]
    fn box_factor_adds_one(
        q in proptest::collection::vec(-1.0_f64..1.0, 2..5),
    ) {
        let p = convolve(&q, &[1.0, 1.0]);
        let sum: f64 = p.iter().sum();
        prop_assume!(sum.abs() > 1e-2);
        let coeffs: Vec<f64> = p.iter().map(|x| x * 2.0 / sum).collect();
        let smoother: Vec<f64> = convolve(&coeffs, &[0.5, 0.5]);
        let a = run(&Mask::new(2, 0, coeffs));
        let b = run(&Mask::new(2, 0, smoother));
        prop_assume!(!a.budget_exhausted && !b.budget_exhausted);
        prop_assert_eq!(b.sum_rules, a.sum_rules + 1);
        // The true exponent of `b` is that of `a` plus 1, so it lies in both brackets: they
        // overlap. The lower ends come from a product search on difference masks that
        // differ in rounding (one more factor divided out), so they agree exactly only
        // where a bracket is closed.
        let (lo, hi) = (a.holder[0] + 1.0, a.holder[1] + 1.0);
        prop_assert!(b.holder[0] <= hi + 1e-9 && lo <= b.holder[1] + 1e-9, "{:?} {:?}", a.holder, b.holder);
        if hi - lo < 1e-9 && b.holder[1] - b.holder[0] < 1e-9 {
            prop_assert!((b.holder[0] - lo).abs() < 1e-6, "{:?} {:?}", a.holder, b.holder);
        }
    }
}

/// The mask of `params` from floating-point rules (as for windows too large for exact
/// fractions), solved by QR of the weighted design matrix.
fn float_rules_mask(params: &crate::SchemeParams) -> Option<Mask> {
    let window = params.validate().ok()?;
    let rows = (0..params.arity)
        .map(|alpha| {
            let x = window.offset(params.arity, alpha);
            let (design, weights, eval) =
                crate::scheme::curve_fit_problem(params, &params.basis, &window, x, 0);
            crate::fit::solve_rule_qr(&design, &weights, &eval).map(|r| r.weights)
        })
        .collect::<Result<Vec<_>, _>>()
        .ok()?;
    Some(Mask::from_rules(params.arity, &window.nodes(), &rows))
}

fn float_decision(mask: &Mask) -> Degrees {
    float_degrees(&validate(mask, TRIM_TOL).expect("valid mask"))
}

/// The sum rules of the least squares (uniform weight) scheme of degree `p`, as found by solving
/// its normal equations and dividing its mask by `σ_b` in exact rational arithmetic
/// (independently of this crate, with Python's `fractions`, for every `ν ≤ 32`, `p ≤ 16`,
/// `b = 2, 3, 4` and both windows): `p + 1`, and `p + 2` for odd `p` when `b = 2`, where the
/// two rules are mirror images, so their moments of the even order `p + 1` agree. Every one
/// reproduces degree `p` and no more.
fn least_squares_sum_rules(b: usize, p: usize) -> usize {
    if b == 2 && p % 2 == 1 { p + 2 } else { p + 1 }
}

/// Every least squares scheme the options make, for `b = 2, 3, 4`, both windows, `ν` up to
/// [`crate::window::MAX_NU`] and `p` up to [`crate::basis::MAX_DEGREE`].
fn least_squares_schemes() -> Vec<crate::SchemeParams> {
    use crate::WindowKind;
    let mut out = Vec::new();
    for b in 2..=4 {
        for kind in [WindowKind::Odd, WindowKind::Even] {
            for nu in 1..=crate::window::MAX_NU {
                let points = if kind == WindowKind::Odd {
                    2 * nu + 1
                } else {
                    2 * nu
                };
                for p in 0..=crate::basis::MAX_DEGREE.min(points - 1) {
                    out.push(
                        crate::SchemeParams::default()
                            .with_arity(b)
                            .with_window(kind)
                            .with_nu(nu)
                            .with_degree(p),
                    );
                }
            }
        }
    }
    out
}

#[test]
fn floating_point_least_squares_masks_have_their_sum_rules_and_reproduce_their_degree() {
    // Σ a_j j^r of a wide mask has terms like (2ν)^r and the quotients a/σ_b^k lose digits
    // with every division: ν = 12, p = 14 was counted 11 sum rules (and reproduction 10).
    let schemes = least_squares_schemes();
    assert!(schemes.len() > 2500);
    for params in &schemes {
        let p = params.basis.degree().expect("polynomial");
        let mask = float_rules_mask(params).expect("rules");
        let d = float_decision(&mask);
        let what = format!(
            "b = {}, {:?} window, ν = {}, p = {p}",
            params.arity, params.window, params.nu
        );
        assert_eq!(
            d.sum_rules,
            least_squares_sum_rules(params.arity, p),
            "{what}"
        );
        assert_eq!(d.reproduction, Some(p), "{what}");
        assert!(d.warnings.is_empty(), "{what}: {:?}", d.warnings);
    }
}

#[test]
fn exact_least_squares_masks_have_their_sum_rules_and_reproduce_their_degree() {
    use crate::WindowKind;
    let mut exact = 0;
    for (b, kind) in [(2, WindowKind::Odd), (3, WindowKind::Even)] {
        for nu in [1, 2, 3, 5, 8, 10, 12, 16] {
            let points = if kind == WindowKind::Odd {
                2 * nu + 1
            } else {
                2 * nu
            };
            for p in (0..=crate::basis::MAX_DEGREE.min(points - 1))
                .step_by(2)
                .chain([13, 15])
            {
                if p >= points {
                    continue;
                }
                let params = crate::SchemeParams::default()
                    .with_arity(b)
                    .with_window(kind)
                    .with_nu(nu)
                    .with_degree(p);
                let rules = crate::curve_rules(&params, 0).expect("rules");
                let Some(mask) = rules.exact_mask() else {
                    continue;
                };
                exact += 1;
                let (d, quotients) = exact_degrees(&mask.trimmed()).expect("within the work");
                let what = format!("b = {b}, {kind:?} window, ν = {nu}, p = {p}");
                assert_eq!(d.sum_rules, least_squares_sum_rules(b, p), "{what}");
                assert_eq!(d.reproduction, Some(p), "{what}");
                assert_eq!(quotients.len(), d.sum_rules + 1, "{what}");
            }
        }
    }
    // ν = 12, p = 14 and ν = 16, p = 16 among them.
    assert!(exact > 60, "{exact}");
}

/// `a_j` of `(1-ε) x + ε y` for masks given from the same start.
fn mix(x: &[f64], y: &[f64], eps: f64) -> Vec<f64> {
    let n = x.len().max(y.len());
    (0..n)
        .map(|i| {
            (1.0 - eps) * x.get(i).copied().unwrap_or(0.0) + eps * y.get(i).copied().unwrap_or(0.0)
        })
        .collect()
}

#[test]
fn a_sum_rule_broken_within_rounding_is_a_warned_lower_bound() {
    // (1-ε) B5 + ε B4 = σ^4 ((1-ε) σ/16 + ε/8) z^-2: 5 sum rules for ε = 0, exactly 4 otherwise,
    // the fifth moment condition off by about ε.
    let quartic = scaled(&[1., 5., 10., 10., 5., 1.], 16.);
    let cubic = scaled(&[1., 4., 6., 4., 1.], 8.);
    for (eps, sum_rules, warned) in [(0.0, 5, false), (1e-9, 4, true), (1e-3, 4, false)] {
        let a = run(&Mask::new(2, -2, mix(&quartic, &cubic, eps)));
        assert_eq!(a.sum_rules, sum_rules, "ε = {eps}");
        assert_eq!(
            !a.warnings.is_empty(),
            warned,
            "ε = {eps}: {:?}",
            a.warnings
        );
        assert!(!a.exact_degrees);
    }
    let a = run(&Mask::new(2, -2, mix(&quartic, &cubic, 1e-9)));
    assert!(
        a.warnings[0].starts_with("sum rules: whether there are more than 4 cannot be decided")
            && a.warnings[0].contains("4 is a lower bound"),
        "{:?}",
        a.warnings
    );
}

#[test]
fn a_reproduced_degree_broken_within_rounding_is_a_warned_lower_bound() {
    // The four-point scheme reproduces cubics, the cubic B-spline lines; both have 4 sum rules
    // and τ = 0, so their mix reproduces lines and, for ε = 0 only, cubics.
    let four = scaled(&[-1., 0., 9., 16., 9., 0., -1.], 16.);
    let cubic = scaled(&[0., 1., 4., 6., 4., 1., 0.], 8.);
    for (eps, degree, warned) in [(0.0, 3, false), (1e-9, 1, true), (1e-3, 1, false)] {
        let a = run(&Mask::new(2, -3, mix(&four, &cubic, eps)));
        assert_eq!(a.sum_rules, 4, "ε = {eps}");
        assert_eq!(a.reproduction_degree, Some(degree), "ε = {eps}");
        assert_eq!(
            !a.warnings.is_empty(),
            warned,
            "ε = {eps}: {:?}",
            a.warnings
        );
    }
    let a = run(&Mask::new(2, -3, mix(&four, &cubic, 1e-9)));
    assert!(
        a.warnings[0].starts_with("reproduction: whether degree 2 is reproduced")
            && a.warnings[0].contains("degree 1 is a lower bound"),
        "{:?}",
        a.warnings
    );
}

fn exact_mask(arity: usize, start: i64, numerators: &[i64], denominator: i64) -> ExactMask {
    ExactMask {
        arity,
        start,
        coeffs: numerators
            .iter()
            .map(|&n| crate::exact::ratio(n, denominator))
            .collect(),
    }
}

#[test]
fn exact_masks_give_the_closed_forms() {
    // B-splines: σ_b^n exactly, Hölder n - 1; the four-point scheme: 4 sum rules, cubics.
    let quartic = exact_mask(2, -2, &[1, 5, 10, 10, 5, 1], 16);
    let a = analyze_exact(&quartic, &AnalysisOptions::default()).expect("valid");
    assert!(a.exact_degrees && a.warnings.is_empty());
    assert_eq!((a.sum_rules, a.reproduction_degree), (5, Some(1)));
    assert_bracket(&a, 4.0, 1e-6);
    assert_eq!(a.parameter_shift, 0.5);
    let float = run(&quartic.to_mask());
    assert_eq!(float.holder, a.holder);
    assert_eq!(float.support, a.support);
    let four = exact_mask(2, -3, &[-1, 0, 9, 16, 9, 0, -1], 16);
    let a = analyze_exact(&four, &AnalysisOptions::default()).expect("valid");
    assert_eq!((a.sum_rules, a.reproduction_degree), (4, Some(3)));
    assert_bracket(&a, 2.0, 1e-6);
    // Exact zeros at the ends are dropped, others kept however small.
    let padded = exact_mask(3, -4, &[0, 1, 3, 6, 7, 6, 3, 1, 0], 9);
    let a = analyze_exact(&padded, &AnalysisOptions::default()).expect("valid");
    assert_eq!((a.mask_start, a.mask.len()), (-3, 7));
    assert_eq!(a.sum_rules, 3);
    let wrong = exact_mask(2, 0, &[1, 1], 4);
    assert!(matches!(
        analyze_exact(&wrong, &AnalysisOptions::default()),
        Err(AnalysisError::WrongSum { .. })
    ));
}

#[test]
fn difference_masks_of_wide_float_masks_keep_their_digits() {
    // a/σ^15 of the least squares mask of ν = 12, degree 14, from its correctly rounded
    // coefficients, against exact division: dividing from the top alone left the rounding of
    // 50 coefficients in the lowest ones (1e-9 of the largest).
    let params = crate::SchemeParams::default().with_nu(12).with_degree(14);
    let rules = crate::curve_rules(&params, 0).expect("rules");
    let exact = rules.exact_mask().expect("exact rules");
    let (d, exact_quotients) = exact_degrees(&exact).expect("within the work");
    assert_eq!(d.sum_rules, 15);
    let float = sigma_quotients(&rules.mask.coeffs, 2, 15);
    let (q, e) = (&float[15], &exact_quotients[15]);
    assert_eq!(q.len(), e.len());
    let largest = e.iter().fold(0.0_f64, |m, x| m.max(x.abs()));
    let error = q
        .iter()
        .zip(e)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max);
    assert!(error <= 1e-11 * largest, "{error:e} of {largest:e}");
}

#[test]
fn exact_moments_are_bounded_in_work() {
    // σ_2^n / 2^(n-1): n sum rules. Deciding n = 40 exactly is cheap; n = 500 needs orders up
    // to 500 of 500 numerators of 500 bits, past the bound, and is left to floating point.
    let bspline = |n: usize| {
        let mut row = vec![num_bigint::BigInt::from(1)];
        for _ in 0..n {
            let mut next = row.clone();
            next.push(num_bigint::BigInt::from(0));
            for i in 1..next.len() {
                next[i] += &row[i - 1];
            }
            row = next;
        }
        let den = num_bigint::BigInt::from(1) << (n - 1);
        ExactMask {
            arity: 2,
            start: 0,
            coeffs: row
                .into_iter()
                .map(|c| crate::exact::Rational::new(c, den.clone()))
                .collect(),
        }
    };
    let (d, quotients) = exact_degrees(&bspline(40)).expect("within the work");
    assert_eq!((d.sum_rules, d.reproduction), (40, Some(1)));
    assert_eq!(quotients[40], vec![2f64.powi(-39)]);
    assert!(exact_degrees(&bspline(500)).is_none());
}
