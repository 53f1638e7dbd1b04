//! The sample data in `assets/data` reads and refines as README shows.

use wlsub_core::io::read_points_csv;
use wlsub_core::{RefineOptions, Scheme, SchemeParams, refine_curve};

fn asset(name: &str) -> std::fs::File {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../assets/data")
        .join(name);
    std::fs::File::open(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

#[test]
fn sample_data_reads_and_refines() {
    for (name, count, dim) in [
        ("circle8.csv", 8, 2),
        ("alpha30.csv", 30, 2),
        ("alpha30-noisy.csv", 30, 2),
        ("star60-noisy.csv", 60, 2),
        ("sine-outliers.csv", 101, 2),
        ("heightfield6x6.csv", 36, 3),
    ] {
        let t = read_points_csv(asset(name)).expect(name);
        assert_eq!((t.points.len(), t.dimension), (count, dim), "{name}");
        let s = Scheme::new(SchemeParams::default().with_nu(2)).expect("scheme");
        let out =
            refine_curve(&s, &t.points, &RefineOptions::default().with_levels(2)).expect(name);
        assert_eq!(out.len(), 4 * count);
    }
}

/// The citation README gives names the version being built.
#[test]
fn readme_cites_this_version() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../README.md");
    let readme = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("README.md: {e}"));
    let software = readme
        .split("@software{wlsub,")
        .nth(1)
        .and_then(|entry| entry.split('}').find(|l| l.contains("version")))
        .unwrap_or_else(|| panic!("README.md has no @software entry with a version"));
    assert_eq!(
        software.split('{').nth(1),
        Some(env!("CARGO_PKG_VERSION")),
        "{software}"
    );
}
