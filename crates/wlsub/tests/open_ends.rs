//! `wlsub refine` on a small open polygon whose first and last new points lie beyond the reach
//! of a compactly supported weight.

mod common;

use std::path::PathBuf;
use std::process::Output;

use common::wlsub;

/// A fresh directory with `points.csv`: 8 samples of `t²/2 - 2t + 1` at `t = 0, …, 7`.
fn polygon(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("wlsub-open-ends-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("temp dir");
    let csv: String = (0..8)
        .map(|i| {
            let t = i as f64;
            format!("{t},{}\n", 0.5 * t * t - 2.0 * t + 1.0)
        })
        .collect();
    std::fs::write(dir.join("points.csv"), csv).expect("write");
    dir
}

fn refine(dir: &std::path::Path, extra: &[&str]) -> Output {
    let input = dir.join("points.csv");
    let output = dir.join("out.csv");
    let mut args = vec![
        "refine",
        input.to_str().expect("utf-8"),
        "-o",
        output.to_str().expect("utf-8"),
        "--levels",
        "2",
        "--nu",
        "2",
        "--degree",
        "2",
    ];
    args.extend_from_slice(extra);
    wlsub(&args)
}

#[test]
fn an_end_out_of_reach_is_refused_in_one_line_that_says_what_to_change() {
    let dir = polygon("refused");
    let o = refine(&dir, &["--weight", "tricube:2"]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success());
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
    assert!(err.contains("first new point of the open polygon"), "{err}");
    assert!(err.contains("tricube half width above 2.25"), "{err}");
    assert!(!dir.join("out.csv").exists());
    // Closed, the same weight works.
    assert!(
        refine(&dir, &["--weight", "tricube:2", "--closed"])
            .status
            .success()
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_weight_that_reaches_fits_the_ends_and_reproduces_the_parabola() {
    let dir = polygon("fits");
    let o = refine(&dir, &["--weight", "tricube:2.3"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = std::fs::read_to_string(dir.join("out.csv")).expect("output");
    let points: Vec<(f64, f64)> = text
        .lines()
        .filter_map(|l| {
            let mut f = l.split(',').map(|x| x.trim().parse::<f64>());
            match (f.next(), f.next()) {
                (Some(Ok(x)), Some(Ok(y))) => Some((x, y)),
                _ => None,
            }
        })
        .collect();
    // 8 points, 2 levels of b = 2: 32 points from parameter -3/8 to 7 + 3/8.
    assert_eq!(points.len(), 32, "{text}");
    assert!((points[0].0 + 0.375).abs() < 1e-9 && (points[31].0 - 7.375).abs() < 1e-9);
    for (x, y) in points {
        assert!((y - (0.5 * x * x - 2.0 * x + 1.0)).abs() < 1e-9, "{x} {y}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// The cosine weight of ν = 1 is negative at the far nodes of the end windows: `refine` and
/// `mask` (text and JSON) say so for an open polygon, and the curve's overshoot past its data is
/// what the warning is about; a closed polygon has no end rules and no such warning.
#[test]
fn end_rules_with_negative_weights_are_warned_of() {
    let dir = polygon("cosine-ends");
    let zig: String = (0..6).map(|i| format!("{i},{}\n", i % 2)).collect();
    let input = dir.join("zig.csv");
    std::fs::write(&input, zig).expect("write");
    let output = dir.join("zig-out.csv");
    let run = |extra: &[&str]| {
        let mut args = vec![
            "refine",
            input.to_str().expect("utf-8"),
            "-o",
            output.to_str().expect("utf-8"),
            "--levels",
            "5",
            "--weight",
            "cosine",
        ];
        args.extend_from_slice(extra);
        wlsub(&args)
    };
    let o = run(&["--ends", "interpolate"]);
    assert!(o.status.success());
    let e = String::from_utf8_lossy(&o.stderr).into_owned();
    assert!(
        e.contains("end rules are negative") && e.contains("overshoot"),
        "{e}"
    );
    // What it warns of: the zig-zag between y = 0 and 1 leaves that band.
    let text = std::fs::read_to_string(&output).expect("output");
    let low = text
        .lines()
        .filter_map(|l| l.split(',').nth(1)?.trim().parse::<f64>().ok())
        .fold(f64::INFINITY, f64::min);
    assert!(low < -0.5, "{low}");
    let o = run(&["--closed"]);
    let e = String::from_utf8_lossy(&o.stderr).into_owned();
    assert!(o.status.success() && !e.contains("end rules"), "{e}");
    let o = wlsub(&[
        "mask",
        "--weight",
        "cosine",
        "--ends",
        "interpolate",
        "--json",
    ]);
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).expect("json");
    let warnings = v["warnings"].as_array().expect("warnings");
    assert!(
        warnings.iter().any(|w| w
            .as_str()
            .is_some_and(|w| w.contains("end rules are negative"))),
        "{warnings:?}"
    );
    let o = wlsub(&["mask", "--weight", "cosine", "--ends", "interpolate"]);
    assert!(
        String::from_utf8_lossy(&o.stdout)
            .contains("warning: level 0: some weights of the open curve's end rules")
    );
    let _ = std::fs::remove_dir_all(&dir);
}
