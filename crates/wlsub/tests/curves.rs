//! End conditions and curvature on the command line, as a script uses them.

mod common;

use serde_json::Value;

use common::{TempDir, s, stderr, stdout, wlsub};

/// Rows of numbers of a CSV file (a header line, if any, skipped).
fn rows(text: &str) -> Vec<Vec<f64>> {
    text.lines()
        .filter(|l| l.starts_with(|c: char| c == '-' || c.is_ascii_digit()))
        .map(|l| l.split(',').map(|v| v.parse().expect("number")).collect())
        .collect()
}

fn refine(dir: &TempDir, input: &str, out: &str, args: &[&str]) -> String {
    let input = dir.file("in.csv", input);
    let output = dir.path(out);
    let mut all = vec!["refine", s(&input), "-o", s(&output)];
    all.extend_from_slice(args);
    let o = wlsub(&all);
    assert!(o.status.success(), "{}", stderr(&o));
    std::fs::read_to_string(output).expect("output")
}

fn one_line_error(args: &[&str], part: &str) {
    let o = wlsub(args);
    assert!(!o.status.success());
    let e = stderr(&o);
    assert!(e.contains(part), "{e}");
    assert_eq!(e.trim_end().lines().count(), 1, "{e}");
}

#[test]
fn interpolating_ends_start_and_end_at_the_control_points() {
    let dir = TempDir::new("ends-interpolate");
    // A cubic sampled at x = 0..7: a degree-3 fit reproduces it, so every refined point lies
    // on y = x³/10 - x² + 2x + 1, and the first and last are the end points exactly.
    let f = |x: f64| 0.1 * x * x * x - x * x + 2.0 * x + 1.0;
    let input: String = (0..8).map(|i| format!("{i},{}\n", f(i as f64))).collect();
    let out = refine(
        &dir,
        &input,
        "out.csv",
        &[
            "--ends",
            "interpolate",
            "--nu",
            "2",
            "--degree",
            "3",
            "--levels",
            "4",
        ],
    );
    let pts = rows(&out);
    let given = rows(&input);
    assert_eq!(pts[0], given[0]);
    assert_eq!(pts[pts.len() - 1], given[7]);
    for p in &pts {
        assert!((p[1] - f(p[0])).abs() < 1e-9, "{p:?}");
        assert!(p[0] >= 0.0 && p[0] <= 7.0);
    }
}

#[test]
fn clamped_ends_stay_inside_and_the_default_extrapolates() {
    let dir = TempDir::new("ends-clamp");
    let input: String = (0..6).map(|i| format!("{i},{}\n", (i * i) % 5)).collect();
    let clamp = rows(&refine(
        &dir,
        &input,
        "c.csv",
        &["--ends", "clamp", "--levels", "5"],
    ));
    // A line fit reproduces x = t: x is the parameter, inside [0, 5], within 2^-5 of the ends.
    assert!(clamp.iter().all(|p| p[0] >= 0.0 && p[0] <= 5.0));
    assert!(clamp[0][0] < 1.0 / 32.0 && clamp[clamp.len() - 1][0] > 5.0 - 1.0 / 32.0);
    let plain = rows(&refine(&dir, &input, "e.csv", &["--levels", "5"]));
    let named = rows(&refine(
        &dir,
        &input,
        "n.csv",
        &["--levels", "5", "--ends", "extrapolate"],
    ));
    assert_eq!(plain, named);
    // Extrapolated ends run past the data towards -1/2 and 5 + 1/2.
    assert!(plain[0][0] < -0.4 && plain[plain.len() - 1][0] > 5.4);
    let input = dir.file("bad.csv", &input);
    let out = dir.path("bad-out.csv");
    one_line_error(
        &["refine", s(&input), "-o", s(&out), "--ends", "free"],
        "unknown end condition 'free' (expected extrapolate, clamp or interpolate)",
    );
    assert!(!out.exists());
}

#[test]
fn mask_shows_the_end_rules_of_each_condition() {
    let o = wlsub(&["mask", "--ends", "interpolate", "--json"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: Value = serde_json::from_slice(&o.stdout).expect("JSON");
    assert_eq!(v["ends"], "interpolate");
    let rules = v["end_rules"].as_array().expect("end_rules");
    // Step 1: the end point itself, then the line through point 0 fitting points 1 and 2 best
    // (slope ((f1 - f0) + 2 (f2 - f0)) / 5) at t = 1/4: (17/20, 1/20, 1/10).
    assert_eq!(rules[0]["step"], 1);
    assert_eq!(rules[0]["parameter"], 0.0);
    assert_eq!(rules[0]["weights"], serde_json::json!([1.0, 0.0, 0.0]));
    assert_eq!(rules[1]["window"], serde_json::json!([0, 1, 2]));
    let w: Vec<f64> = rules[1]["weights"]
        .as_array()
        .expect("weights")
        .iter()
        .map(|x| x.as_f64().expect("number"))
        .collect();
    for (a, b) in w.iter().zip([0.85, 0.05, 0.1]) {
        assert!((a - b).abs() < 1e-14, "{w:?}");
    }
    assert!(rules.iter().any(|r| r["step"] == 2));
    let clamp: Value =
        serde_json::from_slice(&wlsub(&["mask", "--ends", "clamp", "--json"]).stdout)
            .expect("JSON");
    assert_eq!(clamp["end_rules"][0]["parameter"], 0.25);
    let text = stdout(&wlsub(&["mask", "--ends", "interpolate"]));
    assert!(text.contains("end rules (interpolate ends"), "{text}");
    assert!(text.contains("= 1.000000 f[0]"), "{text}");
    // Without --ends the text is the rules alone, as before.
    assert!(!stdout(&wlsub(&["mask"])).contains("end rules"));
}

#[test]
fn curvature_column_is_flat_on_a_conic_only_for_the_trig_scheme() {
    let dir = TempDir::new("curvature");
    // Eight points of a circle of radius 2: the trigonometric basis reproduces it, so the
    // curvature is 1/2 everywhere; least squares shrinks it unevenly.
    let input: String = (0..8)
        .map(|i| {
            let t = std::f64::consts::TAU * i as f64 / 8.0;
            format!("{},{}\n", 2.0 * t.cos(), 2.0 * t.sin())
        })
        .collect();
    let trig = refine(
        &dir,
        &input,
        "trig.csv",
        &[
            "--closed",
            "--basis",
            "trig:auto",
            "--levels",
            "4",
            "--with",
            "curvature",
        ],
    );
    assert!(trig.starts_with("x,y,curvature\n"), "{}", &trig[..40]);
    let pts = rows(&trig);
    assert_eq!(pts.len(), 8 * 16);
    for p in &pts {
        assert_eq!(p.len(), 3);
        assert!((p[2] - 0.5).abs() < 1e-9, "{p:?}");
    }
    let ls = rows(&refine(
        &dir,
        &input,
        "ls.csv",
        &["--closed", "--levels", "4", "--with", "curvature"],
    ));
    let (lo, hi) = ls
        .iter()
        .fold((f64::MAX, f64::MIN), |(a, b), p| (a.min(p[2]), b.max(p[2])));
    assert!(hi - lo > 0.01, "{lo} {hi}");
    let json = refine(
        &dir,
        &input,
        "trig.json",
        &[
            "--closed",
            "--basis",
            "trig:auto",
            "--levels",
            "2",
            "--with",
            "curvature",
        ],
    );
    let v: Value = serde_json::from_str(&json).expect("JSON");
    let k = v["curvature"].as_array().expect("curvature");
    assert_eq!(k.len(), v["points"].as_array().expect("points").len());
    assert!(
        k.iter()
            .all(|x| (x.as_f64().expect("number") - 0.5).abs() < 1e-9)
    );
    let plain: Value =
        serde_json::from_str(&refine(&dir, &input, "p.json", &["--closed"])).expect("JSON");
    assert!(plain.get("curvature").is_none());
}

#[test]
fn curvature_is_refused_where_it_has_no_place() {
    let dir = TempDir::new("curvature-bad");
    let input = dir.file("in.csv", "0,0\n1,0\n2,1\n3,3\n");
    let obj = dir.path("out.obj");
    one_line_error(
        &["refine", s(&input), "-o", s(&obj), "--with", "curvature"],
        "--with curvature applies to curves written as .csv or .json",
    );
    one_line_error(
        &[
            "refine",
            s(&input),
            "-o",
            s(&dir.path("o.csv")),
            "--with",
            "torsion",
        ],
        "invalid value 'torsion' for '--with <COLUMN>'",
    );
}

/// Each end rule `mask` prints reproduces the polynomials of its degree at its `nodes`: the
/// points' parameters, which an interpolating end spaces unevenly from the second step on
/// (`0, ½, 3/2, …`), where the window's indices would not.
#[test]
fn end_rules_reproduce_polynomials_at_their_nodes() {
    for (ends, nu, degree, window) in [
        ("interpolate", "2", 2, "odd"),
        ("interpolate", "1", 1, "odd"),
        ("interpolate", "2", 3, "even"),
        ("clamp", "2", 2, "odd"),
        ("extrapolate", "2", 3, "odd"),
    ] {
        let p = degree.to_string();
        let o = wlsub(&[
            "mask", "--ends", ends, "--nu", nu, "--degree", &p, "--window", window, "--json",
        ]);
        assert!(o.status.success(), "{}", stderr(&o));
        let v: Value = serde_json::from_slice(&o.stdout).expect("JSON");
        let rules = v["end_rules"].as_array().expect("end_rules");
        assert!(!rules.is_empty());
        let mut uneven = false;
        for r in rules {
            let nums = |key: &str| -> Vec<f64> {
                r[key]
                    .as_array()
                    .expect(key)
                    .iter()
                    .map(|x| x.as_f64().expect("number"))
                    .collect()
            };
            let (w, x) = (nums("weights"), nums("nodes"));
            let t = r["parameter"].as_f64().expect("parameter");
            assert_eq!(w.len(), x.len());
            uneven |= x.iter().any(|v| v.fract() != 0.0);
            for k in 0..=degree {
                let got: f64 = w.iter().zip(&x).map(|(w, x)| w * x.powi(k)).sum();
                let want = t.powi(k);
                assert!(
                    (got - want).abs() < 1e-9 * want.abs().max(1.0),
                    "{ends} ν {nu} p {degree}: step {} point {}: Σ w x^{k} = {got}, t^{k} = {want}",
                    r["step"],
                    r["point"]
                );
            }
        }
        if ends == "interpolate" && degree == 2 {
            assert!(uneven, "the second step's interpolating end is uneven");
        }
    }
}
