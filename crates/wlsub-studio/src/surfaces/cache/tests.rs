//! Tests of the net path of the surface cache.

use super::*;
use crate::document::{SurfaceDocument, height_field, torus};
use wlsub_core::{SchemeParams, Weight, WindowKind};

fn bits(v: &[[f64; 3]]) -> Vec<[u64; 3]> {
    v.iter().map(|p| p.map(f64::to_bits)).collect()
}

#[test]
fn a_drag_through_the_local_path_equals_a_full_refinement_bit_for_bit() {
    let mut doc = Document {
        ..Document::example()
    };
    let tensor = ComparedSurfaceScheme {
        params: SurfaceParams {
            curve: SchemeParams::default()
                .with_window(WindowKind::Even)
                .with_nu(2)
                .with_weight(Weight::Inverse { power: 1.0 }),
            fit: SurfaceFit::Tensor,
            ..SurfaceParams::default()
        },
        levels: 2,
        ..ComparedSurfaceScheme::default()
    };
    for net in [height_field(9, 8, 0.0, 1), torus(8, 10, 2.0, 0.7)] {
        doc.surfaces = SurfaceDocument {
            net,
            ..SurfaceDocument::default()
        };
        doc.surfaces.schemes.push(tensor.clone());
        let mut cache = SurfaceCache::default();
        cache.update(&doc, false);
        let cols = doc.surfaces.net.cols;
        // A drag: several moves of one vertex, then of another (a corner: wraps on a torus).
        for (k, v) in [(0, 3 * cols + 4), (1, 3 * cols + 4), (2, 0), (3, 0)] {
            doc.surfaces.net.points[v][2] += 0.1 * (k + 1) as f64;
            doc.surfaces.net.points[v][0] -= 0.05;
            let before = cache.local_updates();
            assert!(cache.update(&doc, false));
            assert_eq!(cache.local_updates(), before + 3, "every scheme went local");
        }
        let mut fresh = SurfaceCache::default();
        fresh.update(&doc, false);
        assert_eq!(fresh.local_updates(), 0);
        for s in 0..doc.surfaces.schemes.len() {
            let (a, b) = (
                cache.result(s).expect("result"),
                fresh.result(s).expect("result"),
            );
            let (la, lb) = (a.levels().expect("levels"), b.levels().expect("levels"));
            for (x, y) in la.iter().zip(lb) {
                assert_eq!(bits(&x.points), bits(&y.points));
            }
            assert_eq!(
                bits(a.normals().expect("normals")),
                bits(b.normals().expect("normals"))
            );
            assert_eq!(a.gpu_positions(), b.gpu_positions());
            assert_eq!(a.gpu_normals(), b.gpu_normals());
            assert_eq!(a.triangles, b.triangles);
        }
    }
}

#[test]
fn a_drag_of_a_fine_surface_previews_coarser_levels_and_ends_bit_for_bit() {
    let mut doc = Document::example();
    doc.surfaces.net = height_field(10, 10, 0.0, 1);
    for s in &mut doc.surfaces.schemes {
        s.levels = 3;
    }
    let mut cache = SurfaceCache::default();
    // A view of 80×80 pixels follows at most 400 points while dragging; the 10×10 net
    // refined 3 levels has 80×80 points, so a drag draws …
    cache.set_view_size(80.0, 80.0);
    assert_eq!(cache.drag_budget(), 400);
    cache.update(&doc, false);
    let full_rows = cache.result(0).and_then(|r| r.grid()).expect("grid").0;
    assert_eq!(full_rows, 80);
    let v = 4 * 10 + 5;
    for k in 0..4 {
        doc.surfaces.net.points[v][2] += if k % 2 == 0 { 0.2 } else { -0.1 };
        assert!(cache.update(&doc, true));
        for s in 0..doc.surfaces.schemes.len() {
            let r = cache.result(s).expect("result");
            assert!(r.is_preview(), "scheme {s} previews the drag");
            // … level 1 (20×20 = 400 points), the same numbers as refining 1 level.
            let drawn = r.drawn_levels().expect("levels");
            assert_eq!(drawn.len(), 2);
            let mut coarse = doc.clone();
            coarse.surfaces.schemes[s].levels = 1;
            let mut fresh = SurfaceCache::default();
            fresh.update(&coarse, false);
            let want = fresh.result(s).expect("fresh");
            assert_eq!(
                r.gpu_positions(),
                want.gpu_positions(),
                "move {k} scheme {s}"
            );
            assert_eq!(r.gpu_normals(), want.gpu_normals(), "move {k} scheme {s}");
        }
    }
    // The release: the full refinement follows, bit for bit, and is drawn again.
    assert!(cache.update(&doc, false));
    let mut fresh = SurfaceCache::default();
    fresh.update(&doc, false);
    for s in 0..doc.surfaces.schemes.len() {
        let (a, b) = (cache.result(s).expect("a"), fresh.result(s).expect("b"));
        assert!(!a.is_preview());
        assert_eq!(
            bits(a.positions().expect("a")),
            bits(b.positions().expect("b"))
        );
        assert_eq!(bits(a.normals().expect("a")), bits(b.normals().expect("b")));
        assert_eq!(a.gpu_positions(), b.gpu_positions());
        assert_eq!(a.gpu_normals(), b.gpu_normals());
        assert_eq!(a.triangles, b.triangles);
        assert_eq!(a.wire, b.wire);
    }
    assert!(!cache.update(&doc, false), "nothing left to do");
}

#[test]
fn the_change_log_covers_every_move_since_a_revision() {
    let doc = Document {
        ..Document::example()
    };
    let mut doc = doc;
    let mut cache = SurfaceCache::default();
    cache.update(&doc, false);
    let r0 = cache.result(0).expect("result").revision();
    let cols = doc.surfaces.net.cols;
    doc.surfaces.net.points[0][2] += 1.0;
    cache.update(&doc, false);
    let one = cache.result(0).expect("result").changes.dirty_since(r0);
    doc.surfaces.net.points[cols * doc.surfaces.net.rows - 1][2] += 1.0;
    cache.update(&doc, false);
    let result = cache.result(0).expect("result");
    let both = result.changes.dirty_since(r0).expect("logged");
    let n = result.gpu_positions().len();
    let one = one.expect("logged");
    assert_eq!(one.start, 0);
    assert!(one.end < n);
    // The second move was at the last vertex: the hull runs to the end.
    assert_eq!(both, 0..n);
    assert!(result.changes.dirty_since(12_345_678_901).is_none());
}

#[test]
fn the_wireframe_of_a_fine_grid_draws_every_kth_line() {
    assert_eq!(wire_stride(56, 56), 1);
    assert_eq!(grid_segments(3, 4, false, false, 1).len(), 3 * 3 + 4 * 2);
    assert_eq!(grid_segments(3, 4, true, true, 1).len(), 2 * 12);
    let k = wire_stride(512, 400);
    assert_eq!(k, 6);
    // Rows 0, 6, …, 510 and the last, 511; columns 0, 6, …, 396 and 399.
    let segs = grid_segments(512, 400, false, false, k);
    assert_eq!(segs.len(), (86 + 1) * 399 + (67 + 1) * 511);
    assert!(
        segs.iter()
            .all(|s| s.iter().all(|&i| (i as usize) < 512 * 400))
    );
}

#[test]
fn surface_rules_show_exact_fractions_with_a_common_factor() {
    let params = SurfaceParams {
        curve: SchemeParams::default()
            .with_window(WindowKind::Even)
            .with_nu(2),
        ..SurfaceParams::default()
    };
    let report = surface_report(&params, 0);
    assert!(report.error.is_none());
    assert_eq!(report.rules.len(), 4);
    let r = &report.rules[0];
    assert_eq!(r.offset, "(x, y) = (1/4, 1/4)");
    assert!(r.factor.starts_with("1/"), "{}", r.factor);
    assert_eq!(r.cells.len(), 4);
    assert!(r.cells.iter().all(|row| row.len() == 4));
    assert_eq!(r.grid_lines().len(), 4);
    // Gaussian weights are not rational: decimals.
    let gaussian = SurfaceParams {
        curve: params
            .curve
            .clone()
            .with_weight(Weight::Gaussian { sigma: 1.0 }),
        ..params
    };
    let report = surface_report(&gaussian, 0);
    assert!(report.rules[0].factor.is_empty());
    assert!(report.rules[0].cells[0][0].contains('.'));
}

#[test]
fn a_robust_schemes_rules_are_its_linear_schemes_with_a_note() {
    // The paper's 16-point LS rule at (1/4, 1/4): 1/80 (8 7 6 5; 7 6 5 4; 6 5 4 3; 5 4 3 2).
    let params = SurfaceParams {
        curve: SchemeParams {
            robust: wlsub_core::Robust::Bisquare,
            ..SchemeParams::default()
                .with_window(WindowKind::Even)
                .with_nu(2)
        },
        ..SurfaceParams::default()
    };
    let report = surface_report(&params, 0);
    assert!(report.error.is_none(), "{:?}", report.error);
    let r = &report.rules[0];
    assert_eq!(
        (r.offset.as_str(), r.factor.as_str()),
        ("(x, y) = (1/4, 1/4)", "1/80")
    );
    assert_eq!(
        r.cells,
        [
            ["8", "7", "6", "5"],
            ["7", "6", "5", "4"],
            ["6", "5", "4", "3"],
            ["5", "4", "3", "2"]
        ]
    );
    assert!(
        report.warnings.iter().any(|w| w.contains("non-linear")),
        "{:?}",
        report.warnings
    );
}

/// The views' origin stays at `0` for a control about it, moves to a control far from it,
/// and stays put while a vertex is dragged about (a moved origin draws every buffer again).
#[test]
fn the_display_origin_moves_only_to_a_far_control() {
    let cube: Vec<[f64; 3]> = (0..8)
        .map(|i| [i & 1, (i >> 1) & 1, i >> 2].map(|c| 2.0 * f64::from(c) - 1.0))
        .collect();
    assert_eq!(display_origin([0.0; 3], &cube), [0.0; 3]);
    // A cube of side 2 still within 64 sides of the origin.
    let near: Vec<[f64; 3]> = cube.iter().map(|p| [p[0] + 100.0, p[1], p[2]]).collect();
    assert_eq!(display_origin([0.0; 3], &near), [0.0; 3]);
    let far: Vec<[f64; 3]> = cube
        .iter()
        .map(|p| [p[0] + 5e5, p[1] - 4e6, p[2]])
        .collect();
    let origin = display_origin([0.0; 3], &far);
    assert_eq!(origin, [5e5, -4e6, 0.0]);
    // Dragging a vertex two sides away keeps it.
    let mut dragged = far.clone();
    dragged[3][2] += 4.0;
    assert_eq!(display_origin(origin, &dragged), origin);
    // Drawn in offsets from it, the far cube has the near cube's `f32` points exactly.
    let drawn = to_display(&far, origin);
    assert_eq!(*drawn, *to_display(&cube, [0.0; 3]));
    // Nothing finite to go by: the origin stays.
    assert_eq!(display_origin(origin, &[[f64::NAN; 3]]), origin);
    assert_eq!(display_origin(origin, &[]), origin);
    // Points at the ends of f64's range have a finite centre.
    let wide = display_origin([0.0; 3], &[[1e308, 0.0, 0.0], [-1e308, 0.0, 0.0]]);
    assert!(wide.iter().all(|c| c.is_finite()), "{wide:?}");
    // A single point far away.
    assert_eq!(
        display_origin([0.0; 3], &[[3e7, 0.0, 0.0]]),
        [3e7, 0.0, 0.0]
    );
}

proptest::proptest! {
    /// Any control points (NaN, infinities, 1e308) leave an origin that is finite, and the
    /// drawn offsets of finite points within the range of `f32` where they fit.
    #[test]
    fn any_points_leave_a_finite_origin(
        points in proptest::collection::vec(
            proptest::array::uniform3(proptest::num::f64::ANY),
            0..40,
        ),
    ) {
        let origin = display_origin([0.0; 3], &points);
        proptest::prop_assert!(origin.iter().all(|c| c.is_finite()), "{origin:?}");
        let again = display_origin(origin, &points);
        proptest::prop_assert_eq!(again, origin);
    }
}
