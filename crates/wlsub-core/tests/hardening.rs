//! Bad and extreme input: bounded exact arithmetic, the CSV reader's rules and limits, robust
//! fits that never abort, levels past 2³¹, and property tests over arbitrary input.

use proptest::prelude::*;
use wlsub_core::io::{CsvLimits, ReadError, read_points_csv, read_points_csv_with};
use wlsub_core::robust::fallback_warning;
use wlsub_core::samples::{Noise, add_noise, graph_error};
use wlsub_core::surface::surface_rules;
use wlsub_core::{
    Basis, Combine, RefineOptions, Robust, Scheme, SchemeParams, SurfaceFit, SurfaceParams,
    Warning, Weight, WindowKind, curve_rules, refine_curve,
};

fn surface(weight: Weight, nu: usize, arity: usize, degree: usize) -> SurfaceParams {
    SurfaceParams {
        curve: SchemeParams::default()
            .with_weight(weight)
            .with_nu(nu)
            .with_arity(arity)
            .with_degree(degree),
        fit: SurfaceFit::Total,
        combine: Combine::Product,
    }
}

/// Every rule reproduces the polynomials of total degree ≤ `degree` at its evaluation point:
/// `Σ w_ij x_i^a y_j^c = x^a y^c` (the defining property of a least squares fit that contains
/// them), checked for degree ≤ 1.
fn assert_reproduces_linears(rules: &wlsub_core::surface::SurfaceRules) {
    let m = rules.nodes.len();
    for r in &rules.rules {
        let (mut s, mut sx, mut sy) = (0.0, 0.0, 0.0);
        for (i, &l) in rules.nodes.iter().enumerate() {
            for (j, &d) in rules.nodes.iter().enumerate() {
                let w = r.weights[i * m + j];
                s += w;
                sx += w * l as f64;
                sy += w * d as f64;
            }
        }
        assert!((s - 1.0).abs() < 1e-9, "Σw = {s}");
        assert!(
            (sx - r.offset[0]).abs() < 1e-8,
            "Σw x = {sx} at {:?}",
            r.offset
        );
        assert!(
            (sy - r.offset[1]).abs() < 1e-8,
            "Σw y = {sy} at {:?}",
            r.offset
        );
    }
}

#[test]
fn wide_inverse_surface_skips_exact_fractions_with_a_warning() {
    // The issue's `mask --surface --fit total --weight inverse --nu 32 --arity 16` (300 s before).
    let p = surface(Weight::Inverse { power: 1.0 }, 32, 16, 1);
    let rules = surface_rules(&p, 0).expect("float rules");
    assert_eq!(rules.rules.len(), 256);
    assert!(rules.warnings.contains(&Warning::ExactSkipped { level: 0 }));
    assert!(rules.rules.iter().all(|r| r.exact.is_none()));
    assert_reproduces_linears(&rules);
    let text = Warning::ExactSkipped { level: 0 }.to_string();
    assert!(text.contains("exact fractions were skipped"), "{text}");
}

#[test]
fn high_degree_inverse_surface_skips_exact_fractions() {
    // `--nu 8 --degree 16` (57 s before): a 289 × 153 system.
    let p = surface(Weight::Inverse { power: 1.0 }, 8, 2, 16);
    let rules = surface_rules(&p, 0).expect("float rules");
    assert!(rules.warnings.contains(&Warning::ExactSkipped { level: 0 }));
    assert_reproduces_linears(&rules);
}

#[test]
fn small_exact_systems_stay_exact() {
    // The paper's (3.13)-type rule: ν = 1, b = 2, total degree 1, 1/d product weights.
    let rules = surface_rules(&surface(Weight::Inverse { power: 1.0 }, 1, 2, 1), 0).expect("r");
    assert!(rules.rules.iter().all(|r| r.exact.is_some()));
    assert!(rules.warnings.is_empty());
    // A wider curve window is still small enough: 17 nodes, degree 3.
    let curve = SchemeParams::default()
        .with_weight(Weight::Inverse { power: 2.0 })
        .with_nu(8)
        .with_degree(3);
    let r = curve_rules(&curve, 0).expect("rules");
    assert!(
        r.rules.iter().all(|r| r.exact.is_some()),
        "{:?}",
        r.warnings
    );
}

#[test]
fn tensor_fits_refuse_radial_weights() {
    let mut p = surface(Weight::Inverse { power: 2.0 }, 1, 2, 1);
    p.fit = SurfaceFit::Tensor;
    p.combine = Combine::Radial;
    let e = p
        .validate()
        .err()
        .map(|e| e.to_string())
        .unwrap_or_default();
    assert!(
        e.contains("radial weights are for total-degree fits"),
        "{e}"
    );
    assert!(surface_rules(&p, 0).is_err());
    assert!(wlsub_core::SurfaceScheme::new(p).is_err());
}

#[test]
fn levels_past_two_to_the_31_are_the_stationary_limit() {
    // cos(d/2^k) → 1: the cosine scheme's limit is least squares, 1/24 (11, 8, 5) (Dyn et al.).
    let cosine = SchemeParams::default().with_weight(Weight::Cosine);
    for level in [64, 1 << 31, u32::MAX] {
        let r = curve_rules(&cosine, level).expect("rules");
        let want = [11.0 / 24.0, 8.0 / 24.0, 5.0 / 24.0];
        for (w, e) in r.rules[0].weights.iter().zip(want) {
            assert!(
                (w - e).abs() < 1e-12,
                "level {level}: {:?}",
                r.rules[0].weights
            );
        }
        assert!(r.warnings.is_empty(), "level {level}: {:?}", r.warnings);
    }
    // ω/b^k → 0: the trigonometric basis tends to the quadratics {1, u, u²/2}; on three points
    // that is quadratic interpolation at x = -1/4: (5, 30, -3)/32.
    let trig = SchemeParams::default().with_basis(Basis::Trig { omega: 0.5 });
    for level in [600, 1 << 31, u32::MAX] {
        let r = curve_rules(&trig, level).expect("rules");
        let want = [5.0 / 32.0, 30.0 / 32.0, -3.0 / 32.0];
        for (w, e) in r.rules[0].weights.iter().zip(want) {
            assert!(
                (w - e).abs() < 1e-12,
                "level {level}: {:?}",
                r.rules[0].weights
            );
        }
    }
}

#[test]
fn trig_auto_says_which_omega_it_took_and_why_it_fails() {
    let scheme = Scheme::new(SchemeParams::default().with_basis(Basis::TrigAuto)).expect("s");
    let circle: Vec<[f64; 2]> = (0..12)
        .map(|i| {
            let t = std::f64::consts::TAU * i as f64 / 12.0;
            [t.cos(), t.sin()]
        })
        .collect();
    let opts = RefineOptions::default()
        .with_closed(true)
        .with_levels(1)
        .with_start_level(3);
    let e = refine_curve(&scheme, &circle, &opts)
        .err()
        .map(|e| e.to_string())
        .unwrap_or_default();
    // 2π·2³/12 = 4.18879…, beyond π.
    assert!(e.contains("ω = 2π·2^3/12 = 4.18879"), "{e}");
    assert!(e.contains("below π"), "{e}");
    let ok = refine_curve(&scheme, &circle, &opts.with_start_level(2));
    assert!(ok.is_ok(), "{ok:?}");
}

#[test]
fn singular_fits_say_whether_weights_or_the_basis_are_short() {
    let error = |p: SchemeParams| {
        Scheme::new(p)
            .err()
            .map(|e| e.to_string())
            .unwrap_or_default()
    };
    // Tricube of half width 1/2 at x = -1/4 over the nodes -1, 0, 1: only node 0 (distance
    // 1/4) has a weight, and a line needs two.
    let narrow = error(
        SchemeParams::default()
            .with_weight(Weight::Tricube { h: 0.5 })
            .with_degree(1),
    );
    assert!(
        narrow.contains(
            "only 1 of the window's 3 points have a nonzero weight (as f64), fewer than the 2 \
             basis functions need"
        ),
        "{narrow}"
    );
    // ω just under π (the largest allowed): sin(ω t) all but vanishes at the integer nodes,
    // so with uniform weights 1 and cos are determined and sin is not.
    let degenerate = error(SchemeParams::default().with_basis(Basis::Trig {
        omega: std::f64::consts::PI - 3e-15,
    }));
    assert!(
        degenerate.contains("the window's points determine only 2 of the 3 basis functions"),
        "{degenerate}"
    );
    assert!(!degenerate.contains("zero"), "{degenerate}");
}

#[test]
fn messages_print_tiny_numbers_short() {
    let p = SchemeParams::default().with_weight(Weight::Tricube { h: 1e-300 });
    let e = Scheme::new(p)
        .err()
        .map(|e| e.to_string())
        .unwrap_or_default();
    assert!(e.contains("tricube:1e-300"), "{e}");
    assert!(e.len() < 300, "{} characters: {e}", e.len());
    let e = "inverse:1e300"
        .parse::<Weight>()
        .err()
        .map(|e| e.to_string())
        .unwrap_or_default();
    assert!(e.contains("got 1e300"), "{e}");
}

fn csv_error(text: &[u8]) -> String {
    read_points_csv(text)
        .err()
        .map(|e| e.to_string())
        .unwrap_or_default()
}

#[test]
fn csv_header_bom_and_malformed_first_lines() {
    // A BOM is skipped, so the first point is kept.
    let t = read_points_csv("\u{feff}1,2\n3,4\n5,6\n".as_bytes()).expect("bom");
    assert_eq!(t.points.len(), 3);
    assert_eq!(t.points[0], [1.0, 2.0, 0.0]);
    let t = read_points_csv("\u{feff}x,y\n1,2\n".as_bytes()).expect("bom + header");
    assert_eq!(t.points, vec![[1.0, 2.0, 0.0]]);
    // A typo on line 1 is an error, not a header.
    assert_eq!(csv_error(b"1,2,x\n3,4\n"), "line 1: 'x' is not a number");
    assert_eq!(csv_error(b"x,2\n3,4\n"), "line 1: 'x' is not a number");
    // Only the first line can be a header.
    assert_eq!(csv_error(b"x,y\n1,2\nx,y\n"), "line 3: 'x' is not a number");
    assert_eq!(csv_error(b"1,,2\n"), "line 1: a field is empty");
    // Space-separated numbers are a point (numpy.savetxt); a line of another separator than
    // the file's is named.
    assert!(csv_error(b"1 2\n3 4\n").is_empty());
    assert!(csv_error(b"1,2\n3 4\n").contains("separated by commas"));
    assert!(csv_error(b"\r\n1,2\r\n3,4\r").is_empty());
}

#[test]
fn csv_reports_other_formats_ranges_and_read_errors_once() {
    let e = csv_error(br#"{"kind": "curve", "points": [[0, 1], [2, 3]]}"#);
    assert!(e.contains("JSON, not CSV"), "{e}");
    let e = csv_error(b"[[0, 1], [2, 3]]\n");
    assert!(e.contains("JSON, not CSV"), "{e}");
    let e = csv_error(b"1,2\n1e309,4\n");
    assert!(
        e.contains("line 2: '1e309' is out of the range of f64"),
        "{e}"
    );
    assert_eq!(
        csv_error(b"-inf,1\n"),
        "line 1: '-inf' is not a finite number"
    );
    // Escaped and cut, however long the token.
    let long = format!("1,{}\n", "\u{1d}".repeat(50_000));
    let e = csv_error(long.as_bytes());
    assert!(
        e.len() < 400 && e.contains("\\u{1d}") && !e.contains('\u{1d}'),
        "{e}"
    );

    struct Broken;
    impl std::io::Read for Broken {
        fn read(&mut self, _: &mut [u8]) -> std::io::Result<usize> {
            Err(std::io::Error::other("disk on fire"))
        }
    }
    let e = read_points_csv(Broken).expect_err("error");
    assert_eq!(e.to_string(), "cannot read: disk on fire");
    // No source: `{:#}` chains would print the cause twice.
    assert!(std::error::Error::source(&e).is_none());
}

#[test]
fn csv_limits_line_length_and_file_size() {
    // `refine /dev/zero`: one endless line.
    let e = read_points_csv(std::io::repeat(0))
        .err()
        .map(|e| e.to_string());
    assert_eq!(
        e.as_deref(),
        Some("line 1: the line is longer than 65536 bytes (a CSV point file has short lines)")
    );
    let limits = CsvLimits {
        line_bytes: 64,
        file_bytes: 1000,
        ..CsvLimits::default()
    };
    let endless = std::io::Read::take(std::io::repeat(b'\n'), 10_000);
    let e = read_points_csv_with(endless, &limits).err();
    assert!(
        matches!(e, Some(ReadError::TooLarge { limit: 1000 })),
        "{e:?}"
    );
    let lines = "1,2\n".repeat(250);
    assert_eq!(
        read_points_csv_with(lines.as_bytes(), &limits)
            .expect("at the limit")
            .points
            .len(),
        250
    );
    assert!(read_points_csv_with(format!("{lines}3,4\n").as_bytes(), &limits).is_err());
}

/// `sin(3πx)` at 121 samples with σ = 0.08 and 7% outliers of ±1.
fn noisy_sine(seed: u64) -> Vec<[f64; 2]> {
    let clean: Vec<[f64; 2]> = (0..121)
        .map(|i| {
            let x = i as f64 / 120.0;
            [x, (3.0 * std::f64::consts::PI * x).sin()]
        })
        .collect();
    let noise = Noise {
        sigma: 0.08,
        outlier_fraction: 0.07,
        outlier_size: 1.0,
        seed,
    };
    add_noise(&clean, &noise, true)
}

fn sine_rmse(points: &[[f64; 2]]) -> f64 {
    graph_error(points, |x| (3.0 * std::f64::consts::PI * x).sin(), 0.1, 0.9).rmse
}

#[test]
fn bisquare_never_aborts_on_noisy_data_the_plain_scheme_refines() {
    let opts = RefineOptions::default().with_levels(3);
    let weights = [
        Weight::Uniform,
        Weight::Inverse { power: 1.0 },
        Weight::Exponential { scale: 100.0 },
        Weight::Gaussian { sigma: 1.0 },
        Weight::Tricube { h: 2.0 },
        Weight::Tricube { h: 3.0 },
        Weight::Cosine,
    ];
    let (mut runs, mut fallbacks) = (0, 0);
    let (mut robust_error, mut plain_error) = (0.0, 0.0);
    for seed in 0..12u64 {
        let data = noisy_sine(seed);
        for w in &weights {
            for (nu, degree) in [(1usize, 2usize), (2, 1), (2, 2)] {
                let plain_params = SchemeParams::default()
                    .with_weight(w.clone())
                    .with_nu(nu)
                    .with_degree(degree);
                let Ok(plain_scheme) = Scheme::new(plain_params.clone()) else {
                    continue;
                };
                let Ok(plain) = refine_curve(&plain_scheme, &data, &opts) else {
                    continue; // the plain scheme cannot refine it (an end window)
                };
                let scheme =
                    Scheme::new(plain_params.with_robust(Robust::Bisquare)).expect("scheme");
                let robust = refine_curve(&scheme, &data, &opts)
                    .unwrap_or_else(|e| panic!("seed {seed}, {w}, ν {nu}, p {degree}: {e}"));
                runs += 1;
                assert_eq!(robust.len(), plain.len());
                assert!(robust.iter().flatten().all(|c| c.is_finite()));
                let (windows, fell_back) = scheme.robust_stats().take();
                assert!(windows > 0 && fell_back <= windows);
                fallbacks += fell_back;
                if nu == 1 && degree == 2 {
                    // Three points and three functions: every determined fit interpolates,
                    // whatever the weights, so the robust scheme is the plain one.
                    for (a, b) in robust.iter().zip(&plain) {
                        assert!((a[1] - b[1]).abs() < 1e-9, "{w}: {a:?} vs {b:?}");
                    }
                } else if *w == (Weight::Tricube { h: 3.0 }) {
                    robust_error += sine_rmse(&robust);
                    plain_error += sine_rmse(&plain);
                }
            }
        }
    }
    assert!(runs >= 200, "{runs} runs");
    // The issue's failures are fallbacks now, and they are counted.
    assert!(fallbacks > 0);
    assert!(fallback_warning(10, 0).is_none());
    assert!(fallback_warning(10, 3).is_some_and(|w| w.contains("3 of 10 windows")));
    // Against 7% outliers of ±1 the robust fit is the better one.
    assert!(
        robust_error < 0.8 * plain_error,
        "robust {robust_error} vs plain {plain_error}"
    );
}

#[test]
fn the_issues_bisquare_case_refines() {
    // `refine noisy.csv -o o.csv --levels 3 --nu 2 --weight tricube:3 --robust bisquare`,
    // over seeds (it failed for some before).
    let params = SchemeParams::default()
        .with_nu(2)
        .with_weight(Weight::Tricube { h: 3.0 })
        .with_robust(Robust::Bisquare);
    let scheme = Scheme::new(params).expect("scheme");
    let opts = RefineOptions::default().with_levels(3);
    for seed in 0..40 {
        let out = refine_curve(&scheme, &noisy_sine(seed), &opts).expect("refines");
        assert_eq!(out.len(), 121 * 8);
    }
}

fn weight_strategy() -> impl Strategy<Value = String> {
    prop_oneof![
        Just("uniform".to_owned()),
        Just("cosine".to_owned()),
        (
            prop_oneof![
                Just("inverse"),
                Just("exponential"),
                Just("gaussian"),
                Just("tricube"),
                Just("cosine"),
                Just("banana"),
            ],
            prop_oneof![
                any::<f64>().prop_map(|v| v.to_string()),
                (-3.0..20.0f64).prop_map(|v| format!("{v:.2}")),
                Just("1e-300".to_owned()),
                Just("1e309".to_owned()),
                ".*",
            ]
        )
            .prop_map(|(k, v)| format!("{k}:{v}")),
        ".*",
    ]
}

fn basis_strategy() -> impl Strategy<Value = String> {
    prop_oneof![
        Just("poly".to_owned()),
        (0usize..20).prop_map(|p| format!("poly:{p}")),
        (-1.0..4.0f64).prop_map(|w| format!("trig:{w}")),
        (-1.0..4.0f64).prop_map(|w| format!("hyperbolic:{w}")),
        Just("trig:auto".to_owned()),
        ".*",
    ]
}

/// One line, not empty, not echoing megabytes.
fn assert_one_clear_line(message: &str) {
    assert!(!message.is_empty());
    assert!(
        !message.contains('\n') && !message.contains('\r'),
        "{message:?}"
    );
    assert!(
        message.chars().count() < 600,
        "{} characters",
        message.len()
    );
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(96))]

    #[test]
    fn csv_reader_never_panics_and_errors_are_one_line(bytes in proptest::collection::vec(any::<u8>(), 0..400)) {
        match read_points_csv(bytes.as_slice()) {
            Ok(t) => {
                prop_assert!(t.dimension == 2 || t.dimension == 3);
                prop_assert!(t.points.iter().flatten().all(|c| c.is_finite()));
            }
            Err(e) => assert_one_clear_line(&e.to_string()),
        }
    }

    #[test]
    fn csv_reader_on_mutated_point_files(
        rows in proptest::collection::vec((any::<f64>(), any::<f64>(), proptest::option::of(any::<f64>())), 1..12),
        cut in any::<usize>(),
        junk in "[ -~\\t\\r\u{feff}\u{1d}]{0,6}",
    ) {
        let mut text = String::new();
        for (x, y, z) in &rows {
            text += &match z { Some(z) => format!("{x},{y},{z}\n"), None => format!("{x},{y}\n") };
        }
        let at = text.char_indices().map(|(i, _)| i).nth(cut % text.chars().count()).unwrap_or(0);
        text.insert_str(at, &junk);
        if let Err(e) = read_points_csv(text.as_bytes()) {
            assert_one_clear_line(&e.to_string());
        }
    }

    /// Any points written as another program writes them (commas, quoted or not; semicolons
    /// or tabs, with decimal points or commas; runs of spaces; a header or none) read back
    /// as the numbers written.
    #[test]
    fn csv_dialects_read_back_the_points_written(
        rows in proptest::collection::vec((-1e9f64..1e9, -1e9f64..1e9), 1..12),
        dialect in 0usize..4,
        quoted in any::<bool>(),
        decimal_comma in any::<bool>(),
        header in any::<bool>(),
        pad in "[ ]{0,3}",
    ) {
        let sep = [",", ";", "\t", " "][dialect];
        let comma = decimal_comma && (sep == ";" || sep == "\t");
        let quote = quoted && sep != " ";
        let field = |v: f64| {
            let mut t = format!("{v}");
            if comma {
                t = t.replacen('.', ",", 1);
            }
            if quote { format!("\"{t}\"") } else { t }
        };
        let mut text = String::new();
        if header {
            text += &format!("x{sep}y\n");
        }
        for (x, y) in &rows {
            let gap = if sep == " " { format!("{sep}{pad}") } else { format!("{pad}{sep}{pad}") };
            text += &format!("{pad}{}{gap}{}\n", field(*x), field(*y));
        }
        let t = read_points_csv(text.as_bytes()).map_err(|e| TestCaseError::fail(format!("{text:?}: {e}")))?;
        let want: Vec<[f64; 3]> = rows.iter().map(|&(x, y)| [x, y, 0.0]).collect();
        prop_assert_eq!(t.points, want);
    }

    #[test]
    fn curve_parameters_are_validated_without_panic(
        weight in weight_strategy(),
        basis in basis_strategy(),
        nu in 0usize..40,
        arity in 0usize..20,
        odd in any::<bool>(),
        level in prop_oneof![0u32..8, Just(u32::MAX), any::<u32>()],
    ) {
        let (Ok(weight), Ok(basis)) = (weight.parse::<Weight>(), basis.parse::<Basis>()) else {
            return Ok(());
        };
        let params = SchemeParams {
            weight,
            basis,
            nu,
            arity,
            window: if odd { WindowKind::Odd } else { WindowKind::Even },
            ..SchemeParams::default()
        };
        match curve_rules(&params, level) {
            Ok(r) => prop_assert!(r.rules.iter().flat_map(|r| &r.weights).all(|w| w.is_finite())),
            Err(e) => assert_one_clear_line(&e.to_string()),
        }
    }

    #[test]
    fn surface_parameters_are_validated_without_panic(
        weight in weight_strategy(),
        nu in 0usize..6,
        arity in 0usize..5,
        degree in 0usize..8,
        tensor in any::<bool>(),
        radial in any::<bool>(),
    ) {
        let Ok(weight) = weight.parse::<Weight>() else { return Ok(()) };
        let mut p = surface(weight, nu, arity, degree);
        p.fit = if tensor { SurfaceFit::Tensor } else { SurfaceFit::Total };
        p.combine = if radial { Combine::Radial } else { Combine::Product };
        match surface_rules(&p, 0) {
            Ok(r) => prop_assert!(r.rules.iter().flat_map(|r| &r.weights).all(|w| w.is_finite())),
            Err(e) => assert_one_clear_line(&e.to_string()),
        }
    }
}

/// The rules of odd arity, whose middle rule evaluates at the window's centre, are as accurate
/// as the fit's conditioning allows with every weight: each rule reproduces the polynomials of
/// degree ≤ p at its point (`Σ_l w_l ((λ_l − x)/h)^k = δ_k0`, the defining property of a fit
/// that contains them), the middle one is its own mirror image, and the masks have the p + 1
/// sum rules that reproducing degree p gives. (Solved by SVD, the middle rules of these schemes
/// were off by up to 3e-2, and `analyze` read one sum rule and C⁰ off schemes that are C⁴.)
#[test]
fn middle_rules_of_odd_arities_are_accurate_with_any_weight() {
    use wlsub_core::analysis::{AnalysisOptions, analyze};
    let cases = [
        (Weight::Gaussian { sigma: 1.0 }, WindowKind::Odd, 7, 3, 6),
        (Weight::Gaussian { sigma: 1.0 }, WindowKind::Even, 5, 3, 7),
        (Weight::Gaussian { sigma: 0.7 }, WindowKind::Even, 6, 3, 10),
        (Weight::Exponential { scale: 1.0 }, WindowKind::Odd, 6, 5, 7),
        (Weight::Inverse { power: 2.0 }, WindowKind::Odd, 5, 3, 6),
    ];
    for (weight, window, nu, arity, degree) in cases {
        let params = SchemeParams::default()
            .with_weight(weight)
            .with_window(window)
            .with_nu(nu)
            .with_arity(arity)
            .with_degree(degree);
        let what = params.describe();
        let rules = curve_rules(&params, 0).expect("rules");
        let h = nu as f64;
        for rule in &rules.rules {
            let x = rule.offset;
            for k in 0..=degree as i32 {
                let moment: f64 = rules
                    .nodes
                    .iter()
                    .zip(&rule.weights)
                    .map(|(&l, w)| w * ((l as f64 - x) / h).powi(k))
                    .sum();
                let want = if k == 0 { 1.0 } else { 0.0 };
                assert!(
                    (moment - want).abs() < 1e-10,
                    "{what}: rule at {x}, moment {k} = {moment:e}"
                );
            }
        }
        let middle = &rules.rules[arity / 2];
        let m = middle.weights.len();
        for l in 0..m {
            let (a, b) = (middle.weights[l], middle.weights[m - 1 - l]);
            assert!(
                (a - b).abs() < 1e-12,
                "{what}: middle rule {l}: {a} against {b}"
            );
        }
        let analysis = analyze(&rules.mask, &AnalysisOptions::default()).expect("analysis");
        assert_eq!(analysis.sum_rules, degree + 1, "{what}");
    }
}

/// A basis nearly degenerate on the window (1, cos ωt, sin ωt with ω near π on 3 points: the
/// rule interpolates, its weights about 1.3e5) is warned of by how much it amplifies noise;
/// least squares rules, which weigh the points at most 1 in all (Σc² ≤ 1), are not.
#[test]
fn rules_that_amplify_noise_are_warned_of() {
    // ω a little under π, as a user types it (3.14159).
    let omega = std::f64::consts::PI - 2.65e-6;
    let mut p = SchemeParams::default().with_nu(1);
    p.basis = Basis::Trig { omega };
    let rules = curve_rules(&p, 0).expect("rules");
    let sum_sq = |w: &[f64]| w.iter().map(|c| c * c).sum::<f64>();
    let worst = rules
        .rules
        .iter()
        .map(|r| sum_sq(&r.weights))
        .fold(0.0, f64::max);
    assert!(worst > 1e9, "{worst}");
    // The rule interpolates the three functions at its point (3 nodes, 3 functions).
    for r in &rules.rules {
        let x = r.offset;
        let f = |t: f64| [1.0, (omega * t).cos(), (omega * t).sin()];
        for k in 0..3 {
            let got: f64 = rules
                .nodes
                .iter()
                .zip(&r.weights)
                .map(|(&l, w)| w * f(l as f64)[k])
                .sum();
            assert!((got - f(x)[k]).abs() < 1e-6 * worst.sqrt(), "{k}: {got}");
        }
    }
    assert!(rules.warnings.iter().any(|w| matches!(
        w,
        Warning::NoiseAmplified { level: 0, factor } if (factor - worst).abs() <= 1e-9 * worst
    )));
    for nu in 1..=4 {
        for degree in 0..=2 * nu {
            let p = SchemeParams::default().with_nu(nu).with_degree(degree);
            let rules = curve_rules(&p, 0).expect("rules");
            assert!(
                !rules
                    .warnings
                    .iter()
                    .any(|w| matches!(w, Warning::NoiseAmplified { .. })),
                "ν = {nu}, p = {degree}"
            );
        }
    }
}
