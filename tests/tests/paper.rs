//! Every number the paper states (NOTES.md, "Numbers the paper states"), and the classical
//! schemes that fall out as special cases, reproduced by the general engine.

use approx::assert_relative_eq;
use wlsub_core::{Basis, SchemeParams, Weight, WindowKind, curve_rules};

fn rules(params: &SchemeParams, level: u32) -> Vec<Vec<f64>> {
    curve_rules(params, level)
        .expect("rules")
        .rules
        .iter()
        .map(|r| r.weights.clone())
        .collect()
}

fn exact(params: &SchemeParams) -> Vec<String> {
    curve_rules(params, 0)
        .expect("rules")
        .rules
        .iter()
        .map(|r| r.paper_notation())
        .collect()
}

fn inverse() -> Weight {
    Weight::Inverse { power: 1.0 }
}

#[test]
fn m3_rules_and_quartic_bspline_mask_2_6() {
    let p = SchemeParams::default().with_weight(inverse());
    assert_eq!(exact(&p), vec!["1/16 (5, 10, 1)", "1/16 (1, 10, 5)"]);
    let mask = curve_rules(&p, 0).expect("rules").mask;
    let expect = [1.0, 5.0, 10.0, 10.0, 5.0, 1.0].map(|v| v / 16.0);
    assert_eq!(mask.coeffs.len(), 6);
    for (a, b) in mask.coeffs.iter().zip(expect) {
        assert_relative_eq!(*a, b, epsilon = 1e-15);
    }
}

#[test]
fn m5_rules_2_7() {
    let p = SchemeParams::default().with_weight(inverse()).with_nu(2);
    assert_eq!(
        exact(&p),
        vec![
            "1/688 (72, 147, 378, 63, 28)",
            "1/688 (28, 63, 378, 147, 72)"
        ]
    );
}

#[test]
fn m3_prime_decimals_2_8() {
    let p = SchemeParams::default().with_weight(Weight::Exponential { scale: 100.0 });
    let r = rules(&p, 0);
    // The paper prints 10 digits but its own rule sums to 0.9999999997: its digits are good to
    // about 1e-8 (the exact values, checked in 30-digit arithmetic, are 0.4576033010…,
    // 0.3347933980…, 0.2076033010…). We agree with every printed digit to that accuracy.
    let printed = [0.4576032960, 0.3347934077, 0.207603296];
    assert!((printed.iter().sum::<f64>() - 1.0).abs() > 1e-10);
    for (a, b) in r[0].iter().zip(printed) {
        assert!((a - b).abs() < 2e-8, "{a} vs {b}");
    }
    for (a, b) in r[1].iter().zip(printed.iter().rev()) {
        assert!((a - b).abs() < 2e-8, "{a} vs {b}");
    }
}

#[test]
fn m5_prime_decimals_2_9() {
    let p = SchemeParams::default()
        .with_weight(Weight::Exponential { scale: 100.0 })
        .with_nu(2);
    let r = rules(&p, 0);
    let printed = [
        0.2483505598,
        0.2258847266,
        0.201930049,
        0.1750834822,
        0.148751182,
    ];
    // As for (2.8): the printed rule sums to 0.9999999996, so its digits are good to ~1e-8.
    for (a, b) in r[0].iter().zip(printed) {
        assert!((a - b).abs() < 2e-8, "{a} vs {b}");
    }
}

/// `cos(j / (4·2^k))`.
fn c(j: f64, k: u32) -> f64 {
    (j / (4.0 * 2f64.powi(k as i32))).cos()
}

#[test]
fn eta_formulas_2_10_match_the_engine() {
    let p = SchemeParams::default().with_weight(Weight::Cosine);
    for k in 0..=5 {
        let eta1 = 6.0 * c(5.0, k) * c(3.0, k) - c(5.0, k) * c(1.0, k);
        let eta2 = 5.0 * c(5.0, k) * c(1.0, k) + 3.0 * c(3.0, k) * c(1.0, k);
        let eta3 = 10.0 * c(5.0, k) * c(3.0, k) + c(3.0, k) * c(1.0, k);
        let eta4 = c(5.0, k) * c(1.0, k) + 4.0 * c(5.0, k) * c(3.0, k) + c(3.0, k) * c(1.0, k);
        let paper_even = [eta3, eta2, eta1].map(|e| e / (4.0 * eta4));
        let r = rules(&p, k);
        for (a, b) in r[0].iter().zip(paper_even) {
            assert_relative_eq!(*a, b, epsilon = 1e-13);
        }
        for (a, b) in r[1].iter().zip(paper_even.iter().rev()) {
            assert_relative_eq!(*a, *b, epsilon = 1e-13);
        }
    }
}

#[test]
fn eta_formulas_2_11_match_the_engine() {
    let p = SchemeParams::default()
        .with_weight(Weight::Cosine)
        .with_nu(2);
    for k in 0..=5 {
        let cc = |a: f64, b: f64| c(a, k) * c(b, k);
        let eta5 =
            2.0 * cc(9.0, 1.0) - 9.0 * cc(9.0, 3.0) + 5.0 * cc(9.0, 5.0) - 28.0 * cc(9.0, 7.0);
        let eta6 = -9.0 * cc(5.0, 9.0) - 21.0 * cc(5.0, 7.0) + cc(5.0, 1.0) - 6.0 * cc(5.0, 3.0);
        let eta7 =
            -18.0 * cc(9.0, 1.0) - 3.0 * cc(3.0, 1.0) - 5.0 * cc(5.0, 1.0) - 14.0 * cc(7.0, 1.0);
        let eta8 = -27.0 * cc(9.0, 3.0) - 10.0 * cc(3.0, 5.0) - 7.0 * cc(3.0, 7.0) - cc(3.0, 1.0);
        // The extraction garbles the line of η9; the limit -50 (Prop. 2.3) fixes its last terms.
        let eta9 =
            3.0 * cc(3.0, 7.0) - 2.0 * cc(7.0, 1.0) - 15.0 * cc(5.0, 7.0) - 36.0 * cc(9.0, 7.0);
        let eta10 = cc(9.0, 5.0)
            + 4.0 * cc(9.0, 1.0)
            + 9.0 * cc(9.0, 3.0)
            + 16.0 * cc(9.0, 7.0)
            + cc(5.0, 1.0)
            + 4.0 * cc(5.0, 3.0)
            + 9.0 * cc(5.0, 7.0)
            + cc(3.0, 1.0)
            + cc(3.0, 7.0)
            + 4.0 * cc(7.0, 1.0);
        let paper_even = [eta9, eta8, eta7, eta6, eta5].map(|e| -e / (4.0 * eta10));
        let r = rules(&p, k);
        for (a, b) in r[0].iter().zip(paper_even) {
            assert_relative_eq!(*a, b, epsilon = 1e-12);
        }
    }
}

#[test]
fn cosine_schemes_tend_to_least_squares_props_2_2_and_2_3() {
    let ls3 = [5.0, 11.0, 8.0, 8.0, 11.0, 5.0].map(|v| v / 24.0);
    let ls5 = [6.0, 10.0, 7.0, 9.0, 8.0, 8.0, 9.0, 7.0, 10.0, 6.0].map(|v| v / 40.0);
    for (nu, limit) in [(1usize, &ls3[..]), (2, &ls5[..])] {
        let p = SchemeParams::default()
            .with_weight(Weight::Cosine)
            .with_nu(nu);
        let mut previous = f64::INFINITY;
        for k in [4u32, 8, 12, 16] {
            let mask = curve_rules(&p, k).expect("rules").mask;
            let dist = mask
                .coeffs
                .iter()
                .zip(limit)
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max);
            assert!(dist < previous, "distance grows at k = {k}");
            previous = dist;
        }
        assert!(
            previous < 1e-8,
            "ν = {nu}: still {previous} from the LS mask"
        );
        // And LS itself is the w = 1 case (Remark 2.4).
        let ls = curve_rules(&SchemeParams::default().with_nu(nu), 0)
            .expect("ls")
            .mask;
        for (a, b) in ls.coeffs.iter().zip(limit) {
            assert_relative_eq!(*a, *b, epsilon = 1e-14);
        }
    }
}

#[test]
fn cosine_at_level_zero_warns_of_negative_weights() {
    let p = SchemeParams::default()
        .with_weight(Weight::Cosine)
        .with_nu(2);
    let r = curve_rules(&p, 0).expect("rules");
    assert!(
        r.warnings
            .iter()
            .any(|w| w.to_string().contains("negative"))
    );
    assert!(curve_rules(&p, 3).expect("rules").warnings.is_empty());
}

/// With negative weights the rule solves the stationary equations of (2.2); whether that is
/// the residual's minimum, a saddle or its maximum is the inertia of `VᵀWV`, computed here
/// from its entries: `Σw` for degree 0, and the 2×2 `[Σw, Σwt; Σwt, Σwt²]` for lines.
#[test]
fn negative_weight_warnings_name_what_the_rule_is_to_the_residual() {
    let inertia = |nu: i32, degree: usize, level: u32| {
        // The first rule of an odd window evaluates at x = −1/4 about node 0.
        let x = -0.25;
        let w: Vec<(f64, f64)> = (-nu..=nu)
            .map(|l| {
                let t = f64::from(l);
                (((x - t).abs() / 2f64.powi(level as i32)).cos(), t)
            })
            .collect();
        let (s0, s1, s2) = w.iter().fold((0.0, 0.0, 0.0), |(a, b, c), &(w, t)| {
            (a + w, b + w * t, c + w * t * t)
        });
        let (det, trace) = if degree == 0 {
            (s0, s0)
        } else {
            (s0 * s2 - s1 * s1, s0 + s2)
        };
        match (det > 0.0, trace > 0.0, degree) {
            (true, _, 0) | (true, true, _) => "unique minimum",
            (false, _, 0) | (true, false, _) => "the maximum",
            _ => "saddle point",
        }
    };
    let mut kinds = Vec::new();
    for (nu, degree, level) in [(2, 1, 0), (2, 0, 0), (3, 1, 1), (3, 1, 0)] {
        let p = SchemeParams::default()
            .with_weight(Weight::Cosine)
            .with_nu(nu as usize)
            .with_degree(degree);
        let warnings: Vec<String> = curve_rules(&p, level)
            .expect("rules")
            .warnings
            .iter()
            .map(ToString::to_string)
            .filter(|w| w.contains("negative"))
            .collect();
        let want = inertia(nu, degree, level);
        assert_eq!(
            warnings.len(),
            1,
            "ν = {nu}, p = {degree}, k = {level}: {warnings:?}"
        );
        assert!(warnings[0].contains(want), "{want}: {}", warnings[0]);
        kinds.push(want);
    }
    // The cases cover all three.
    for kind in ["unique minimum", "saddle point", "the maximum"] {
        assert!(kinds.contains(&kind), "{kinds:?}");
    }
}

#[test]
fn classical_schemes_are_special_cases() {
    // Chaikin: even window, ν = 1, p = 1.
    let chaikin = SchemeParams::default().with_window(WindowKind::Even);
    assert_eq!(exact(&chaikin), vec!["1/4 (3, 1)", "1/4 (1, 3)"]);
    // The dual four-point scheme: even window, ν = 2, p = 3.
    let dual4 = SchemeParams::default()
        .with_window(WindowKind::Even)
        .with_nu(2)
        .with_degree(3);
    assert_eq!(exact(&dual4)[0], "1/128 (-7, 105, 35, -5)");
    // Odd window, ν = 1, p = 2 (interpolating parabola at ∓1/4).
    let quad = SchemeParams::default().with_degree(2);
    assert_eq!(exact(&quad)[1], "1/32 (-3, 30, 5)");
    assert_eq!(exact(&quad)[0], "1/32 (5, 30, -3)");
}

#[test]
fn ternary_rules_evaluate_at_thirds() {
    // NOTES.md item 1: b = 3, odd window, x = -1/3, 0, 1/3; LS line: 1/3 + x λ / 2.
    let p = SchemeParams::default().with_arity(3);
    let r = curve_rules(&p, 0).expect("rules");
    let offsets: Vec<f64> = r.rules.iter().map(|r| r.offset).collect();
    assert_relative_eq!(offsets[0], -1.0 / 3.0, epsilon = 1e-15);
    assert_eq!(offsets[1], 0.0);
    assert_eq!(
        r.rules
            .iter()
            .map(|r| r.paper_notation())
            .collect::<Vec<_>>(),
        vec!["1/6 (3, 2, 1)", "1/3 (1, 1, 1)", "1/6 (1, 2, 3)"]
    );
    // With 1/d the middle rule's evaluation point is a node: the limit interpolates it.
    let m = SchemeParams::default().with_arity(3).with_weight(inverse());
    let r = curve_rules(&m, 0).expect("rules");
    assert_eq!(r.rules[1].paper_notation(), "(0, 1, 0)");
    assert!(
        r.rules
            .iter()
            .all(|r| r.weights.iter().all(|w| w.is_finite()))
    );
}

#[test]
fn trig_basis_reproduces_the_circle_where_the_paper_shrinks() {
    use wlsub_core::{RefineOptions, Scheme, refine_curve};
    let circle: Vec<[f64; 2]> = (0..8)
        .map(|i| {
            let t = std::f64::consts::TAU * i as f64 / 8.0;
            [t.cos(), t.sin()]
        })
        .collect();
    let opts = RefineOptions::default().with_levels(6).with_closed(true);
    let radius = |pts: &[[f64; 2]]| pts.iter().map(|p| p[0].hypot(p[1])).fold(0.0, f64::max);
    // NOTES.md item 5: the paper's cosine scheme shrinks to about 0.81, LS to about 0.77.
    let cosine = Scheme::new(SchemeParams::default().with_weight(Weight::Cosine)).expect("scheme");
    let r = radius(&refine_curve(&cosine, &circle, &opts).expect("refine"));
    assert!((r - 0.81).abs() < 0.02, "cosine radius {r}");
    let ls = Scheme::new(SchemeParams::default()).expect("scheme");
    let r = radius(&refine_curve(&ls, &circle, &opts).expect("refine"));
    assert!((r - 0.77).abs() < 0.02, "LS radius {r}");
    let trig = Scheme::new(SchemeParams::default().with_basis(Basis::TrigAuto)).expect("scheme");
    let out = refine_curve(&trig, &circle, &opts).expect("refine");
    assert_eq!(out.len(), 8 * 64);
    for p in &out {
        assert!((p[0].hypot(p[1]) - 1.0).abs() < 1e-9);
    }
}
