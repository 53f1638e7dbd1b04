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
