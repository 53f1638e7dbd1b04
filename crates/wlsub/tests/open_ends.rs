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
