//! The sweeps against the plain reference loops, bit for bit, on every path.

use super::reference;
use super::testing::{Rng, pool};
use super::*;
use crate::curve::RefineOptions;
use crate::layout::{Axis, Span, open_layout_points};
use crate::robust::Robust;
use crate::scheme::{Scheme, SchemeParams};
use crate::surface::{Combine, Net, SurfaceFit, SurfaceParams, SurfaceScheme, net_plan};
use crate::weight::Weight;
use crate::window::{Window, WindowKind};

/// Splits that force every path: serial, and parallel in tiny odd-sized tasks.
const SPLITS: [Split; 3] = [
    Split {
        min_parallel: usize::MAX,
        min_task: 1,
    },
    Split {
        min_parallel: 0,
        min_task: 3,
    },
    Split {
        min_parallel: 0,
        min_task: 17,
    },
];

fn bits<const D: usize>(v: &[[f64; D]]) -> Vec<[u64; D]> {
    v.iter().map(|p| p.map(f64::to_bits)).collect()
}

fn curve_params() -> Vec<SchemeParams> {
    let mut out = Vec::new();
    for kind in [WindowKind::Odd, WindowKind::Even] {
        for (nu, degree) in [(1, 1), (2, 2), (2, 3), (3, 2), (6, 3)] {
            for arity in [2, 3, 4] {
                out.push(SchemeParams {
                    window: kind,
                    nu,
                    arity,
                    weight: Weight::Inverse { power: 1.0 },
                    ..SchemeParams::default().with_degree(degree)
                });
            }
        }
        // Non-stationary: the conic-reproducing bases, whose rules change per level.
        for basis in [
            crate::basis::Basis::Trig { omega: 0.9 },
            crate::basis::Basis::Hyperbolic { omega: 0.5 },
        ] {
            out.push(SchemeParams {
                window: kind,
                nu: 2,
                basis,
                ..SchemeParams::default()
            });
        }
    }
    out
}

#[test]
fn curve_steps_match_the_reference_bit_for_bit() {
    let mut rng = Rng::new(1);
    let pool = pool();
    let (mut tested, mut non_stationary) = (0, 0);
    for params in curve_params() {
        let Ok(scheme) = Scheme::new(params.clone()) else {
            continue;
        };
        tested += 1;
        non_stationary += usize::from(params.is_non_stationary());
        let m = scheme.window().len();
        for closed in [false, true] {
            for n in [m, m + 1, m + 7, 3 * m + 5] {
                let p2: Vec<[f64; 2]> = rng.points(n);
                let p3: Vec<[f64; 3]> = rng.points(n);
                for level in [0, 2] {
                    let want2 = reference::curve_step(&scheme, level, &p2, closed, Robust::None)
                        .expect("reference");
                    let want3 = reference::curve_step(&scheme, level, &p3, closed, Robust::None)
                        .expect("reference");
                    let plan =
                        CurvePlan::new(&scheme, level, n, closed, Robust::None).expect("plan");
                    for split in SPLITS {
                        let mut got2 = Vec::new();
                        let mut got3 = Vec::new();
                        pool.install(|| {
                            plan.run(&p2, &mut got2, split).expect("run");
                            plan.run(&p3, &mut got3, split).expect("run");
                        });
                        let what = format!("{} closed={closed} n={n}", params.describe());
                        assert_eq!(bits(&got2), bits(&want2), "{what}");
                        assert_eq!(bits(&got3), bits(&want3), "{what}");
                    }
                    // Any sub-range, as local updates and task splits compute them.
                    let len = plan.out_len();
                    for _ in 0..5 {
                        let a = rng.below(len);
                        let z = a + rng.below(len - a + 1);
                        let mut part = vec![[0.0; 2]; z - a];
                        plan.fill(&p2, a, &mut part);
                        assert_eq!(bits(&part), bits(&want2[a..z]));
                    }
                }
            }
        }
    }
    assert!(
        tested >= 30 && non_stationary >= 4,
        "{tested} {non_stationary}"
    );
}

#[test]
fn chained_refinements_match_the_reference_bit_for_bit() {
    let mut rng = Rng::new(4);
    let pool = pool();
    let mut tested = 0;
    for params in curve_params() {
        let Ok(scheme) = Scheme::new(params.clone()) else {
            continue;
        };
        let m = scheme.window().len();
        for closed in [false, true] {
            // Short polygons with many levels make windows that wrap many times.
            for (n, levels) in [(m, 4), (m + 3, 3), (5 * m + 7, 2)] {
                let p2: Vec<[f64; 2]> = rng.points(n);
                let p3: Vec<[f64; 3]> = rng.points(n);
                let opts = RefineOptions::default()
                    .with_levels(levels)
                    .with_closed(closed)
                    .with_start_level(1);
                let mut want2 = p2.clone();
                let mut want3 = p3.clone();
                for step in 0..levels {
                    want2 = reference::curve_step(&scheme, 1 + step, &want2, closed, Robust::None)
                        .expect("reference");
                    want3 = reference::curve_step(&scheme, 1 + step, &want3, closed, Robust::None)
                        .expect("reference");
                }
                for split in SPLITS {
                    let (got2, got3) = pool.install(|| {
                        (
                            crate::curve::refine_curve_with(&scheme, &p2, &opts, split),
                            crate::curve::refine_curve_with(&scheme, &p3, &opts, split),
                        )
                    });
                    let what = format!("{} closed={closed} n={n}", params.describe());
                    assert_eq!(bits(&got2.expect("refine")), bits(&want2), "{what}");
                    assert_eq!(bits(&got3.expect("refine")), bits(&want3), "{what}");
                }
                tested += 1;
            }
        }
    }
    assert!(tested >= 150, "{tested}");
}

#[test]
fn chained_refinements_of_many_runs_match_the_reference() {
    // More final points than one run holds, on one thread and on several.
    let mut rng = Rng::new(6);
    let pool = pool();
    let scheme = Scheme::new(SchemeParams::default().with_nu(2).with_arity(3)).expect("s");
    for closed in [false, true] {
        let pts: Vec<[f64; 2]> = rng.points(1500);
        let mut want = pts.clone();
        for step in 0..2 {
            want = reference::curve_step(&scheme, step, &want, closed, Robust::None)
                .expect("reference");
        }
        assert!(want.len() > 3 * CHAIN_CHUNK);
        let opts = RefineOptions::default().with_levels(2).with_closed(closed);
        for split in [
            SPLITS[0],
            Split::DEFAULT,
            Split {
                min_parallel: 0,
                min_task: 5000,
            },
        ] {
            let got = pool
                .install(|| crate::curve::refine_curve_with(&scheme, &pts, &opts, split))
                .expect("refine");
            assert_eq!(bits(&got), bits(&want));
        }
    }
}

#[test]
fn robust_then_chained_levels_match_the_reference() {
    let mut rng = Rng::new(5);
    let pool = pool();
    let scheme = Scheme::new(SchemeParams {
        nu: 2,
        robust: Robust::L1,
        robust_levels: 1,
        ..SchemeParams::default()
    })
    .expect("scheme");
    for closed in [false, true] {
        let mut pts: Vec<[f64; 2]> = rng.points(15);
        pts[7][0] += 30.0;
        let mut want = pts.clone();
        for step in 0..3 {
            let mode = if step == 0 { Robust::L1 } else { Robust::None };
            want = reference::curve_step(&scheme, step, &want, closed, mode).expect("reference");
        }
        let opts = RefineOptions::default().with_levels(3).with_closed(closed);
        for split in SPLITS {
            let got = pool
                .install(|| crate::curve::refine_curve_with(&scheme, &pts, &opts, split))
                .expect("refine");
            assert_eq!(bits(&got), bits(&want));
        }
    }
}

#[test]
fn robust_steps_match_the_reference_bit_for_bit() {
    let mut rng = Rng::new(2);
    let pool = pool();
    for mode in [Robust::Bisquare, Robust::L1] {
        for (kind, nu) in [(WindowKind::Odd, 2), (WindowKind::Even, 2)] {
            let params = SchemeParams {
                window: kind,
                nu,
                robust: mode,
                ..SchemeParams::default()
            };
            let scheme = Scheme::new(params).expect("scheme");
            for closed in [false, true] {
                let mut pts: Vec<[f64; 2]> = rng.points(12);
                pts[5][1] += 40.0;
                let want =
                    reference::curve_step(&scheme, 0, &pts, closed, mode).expect("reference");
                let plan = CurvePlan::new(&scheme, 0, pts.len(), closed, mode).expect("plan");
                for split in SPLITS {
                    let mut got = Vec::new();
                    pool.install(|| plan.run(&pts, &mut got, split).expect("run"));
                    assert_eq!(bits(&got), bits(&want));
                }
            }
        }
    }
}

fn surface_schemes() -> Vec<SurfaceScheme> {
    let mut out = Vec::new();
    for fit in [SurfaceFit::Tensor, SurfaceFit::Total] {
        for kind in [WindowKind::Odd, WindowKind::Even] {
            // (2, 1) and (3, 2): windows wide enough for separable total-degree passes.
            for (nu, degree) in [(1, 1), (2, 2), (2, 1), (3, 2)] {
                for arity in [2, 3] {
                    let params = SurfaceParams {
                        curve: SchemeParams {
                            window: kind,
                            nu,
                            arity,
                            weight: Weight::Inverse { power: 1.0 },
                            ..SchemeParams::default().with_degree(degree)
                        },
                        fit,
                        combine: Combine::Product,
                    };
                    if let Ok(s) = SurfaceScheme::new(params) {
                        out.push(s);
                    }
                }
            }
        }
    }
    out
}

/// Checks a net step against the reference: bit for bit where the sweep applies the rules as
/// the reference does, and to rounding where it applies separable total-degree rules as sums
/// of passes (the reference's weights are those of the factors to `1e-14`, so a point differs
/// by at most `Σ|w| · 1e-13 · max|p|` here).
fn assert_matches_reference(plan: &NetPlan, got: &[[f64; 3]], want: &[[f64; 3]], what: &str) {
    if !plan.is_factored() {
        assert_eq!(bits(got), bits(want), "{what}");
        return;
    }
    let scale = want.iter().flatten().fold(1.0f64, |a, x| a.max(x.abs()));
    for (g, w) in got.iter().zip(want) {
        for d in 0..3 {
            assert!((g[d] - w[d]).abs() <= 1e-12 * scale, "{what}: {g:?} {w:?}");
        }
    }
}

#[test]
fn net_steps_match_the_reference() {
    let mut rng = Rng::new(3);
    let pool = pool();
    let schemes = surface_schemes();
    assert!(schemes.len() >= 12);
    let mut separable = 0;
    for scheme in &schemes {
        let m = scheme.window().len();
        for (wrap_u, wrap_v) in [(false, false), (true, false), (false, true), (true, true)] {
            let (rows, cols) = (m + 2, m + 5);
            let net = Net::new(rows, cols, rng.points(rows * cols), wrap_u, wrap_v).expect("net");
            let want = reference::net_step(scheme, 0, &net).expect("reference");
            let plan = net_plan(scheme, 0, rows, cols, wrap_u, wrap_v).expect("plan");
            assert_eq!(plan.out_dims(), (want.rows, want.cols));
            separable += usize::from(plan.is_factored());
            let what = format!("{} wrap {wrap_u} {wrap_v}", scheme.params().describe());
            let mut serial = Vec::new();
            plan.run(&net.points, &mut serial, SPLITS[0]);
            assert_matches_reference(&plan, &serial, &want.points, &what);
            // Every split gives the serial sweep's bits.
            for split in SPLITS {
                let mut got = Vec::new();
                pool.install(|| plan.run(&net.points, &mut got, split));
                assert_eq!(bits(&got), bits(&serial), "{what}");
            }
            let want = Net {
                points: serial,
                ..want
            };
            // A random rectangle, as local updates compute them.
            let mut part = vec![[f64::NAN; 3]; want.points.len()];
            // Spans wrap only along closed directions.
            let mut span = |n: usize, closed: bool| {
                let s = Span::cyclic(rng.below(n) as i64, 1 + rng.below(n), n);
                if closed {
                    s
                } else {
                    Span::plain(s.pieces().0, n)
                }
            };
            let rs = span(want.rows, wrap_u);
            let cs = span(want.cols, wrap_v);
            for split in SPLITS {
                pool.install(|| {
                    plan.fill_rect(&net.points, &mut part, rs, cs, &mut Vec::new(), split)
                });
            }
            for (k, (g, w)) in part.iter().zip(&want.points).enumerate() {
                let (r, c) = (k / want.cols, k % want.cols);
                let inside = |s: Span, i: usize| {
                    let (a, b) = s.pieces();
                    a.contains(&i) || b.contains(&i)
                };
                if inside(rs, r) && inside(cs, c) {
                    assert_eq!(g.map(f64::to_bits), w.map(f64::to_bits));
                } else {
                    assert!(g[0].is_nan());
                }
            }
        }
    }
    // Product weights factor; radial ones are applied directly.
    assert!(
        separable >= 16 && separable < schemes.len() * 4,
        "{separable}"
    );
}

/// Total-degree steps on rows of many blocks of the interior kernels with a partial block at
/// the end: the rules applied directly (radial weights never factor) bit for bit, the
/// separable ones to rounding, and every split as the serial sweep.
#[test]
fn wide_total_steps_match_the_reference() {
    let mut rng = Rng::new(9);
    let pool = pool();
    let (mut tested, mut factored, mut mirrored) = (0, 0, 0);
    for kind in [WindowKind::Odd, WindowKind::Even] {
        for (nu, degree) in [(1, 1), (2, 2), (3, 3)] {
            for arity in [2, 3, 4] {
                for combine in [Combine::Radial, Combine::Product] {
                    let params = SurfaceParams {
                        curve: SchemeParams {
                            window: kind,
                            nu,
                            arity,
                            weight: Weight::Inverse { power: 1.0 },
                            ..SchemeParams::default().with_degree(degree)
                        },
                        fit: SurfaceFit::Total,
                        combine,
                    };
                    let Ok(scheme) = SurfaceScheme::new(params) else {
                        continue;
                    };
                    let m = scheme.window().len();
                    for (wrap_u, wrap_v) in [(false, false), (true, true), (false, true)] {
                        let (rows, cols) = (m + 1, 3 * 16 + m + 4);
                        let net = Net::new(rows, cols, rng.points(rows * cols), wrap_u, wrap_v)
                            .expect("net");
                        let plan = net_plan(&scheme, 0, rows, cols, wrap_u, wrap_v).expect("plan");
                        tested += 1;
                        factored += usize::from(plan.is_factored());
                        mirrored += usize::from(plan.is_mirrored());
                        // Symmetric weights with b = 2 make mirror-image rules.
                        assert_eq!(
                            plan.is_mirrored(),
                            arity == 2,
                            "{}",
                            scheme.params().describe()
                        );
                        let want = reference::net_step(&scheme, 0, &net).expect("reference");
                        let what = format!("{} wrap {wrap_u} {wrap_v}", scheme.params().describe());
                        let mut serial = Vec::new();
                        plan.run(&net.points, &mut serial, SPLITS[0]);
                        assert_matches_reference(&plan, &serial, &want.points, &what);
                        for split in SPLITS {
                            let mut got = Vec::new();
                            pool.install(|| plan.run(&net.points, &mut got, split));
                            assert_eq!(bits(&got), bits(&serial), "{what}");
                        }
                    }
                }
            }
        }
    }
    assert!(
        tested >= 60 && factored >= 30 && mirrored >= 20,
        "{tested} {factored} {mirrored}"
    );
}

#[test]
fn axes_follow_the_open_layout() {
    for kind in [WindowKind::Odd, WindowKind::Even] {
        for (nu, arity) in [(1, 2), (1, 3), (2, 3), (3, 2), (2, 5)] {
            let window = Window::new(kind, nu).expect("window");
            for n in [window.len(), window.len() + 1, window.len() + 9] {
                let axis = Axis::new(window, arity, n, false);
                let layout = open_layout_points(window, arity, n);
                assert_eq!(axis.out_len, layout.len());
                let first = window.first();
                let (lo, hi) = (-first, n as i64 - window.len() as i64 - first);
                for (k, &(i, alpha)) in layout.iter().enumerate() {
                    let anchor = i.clamp(lo, hi);
                    let (s, c) = axis.point(k);
                    assert_eq!(s, anchor + first);
                    assert_eq!(axis.classes[c], (alpha, i - anchor));
                }
            }
        }
    }
}

#[test]
fn normals_match_the_reference_bit_for_bit() {
    let mut rng = Rng::new(7);
    let pool = pool();
    // Up to rows of many lanes, with a lane left over.
    for (rows, cols) in [
        (1, 1),
        (1, 5),
        (2, 2),
        (5, 1),
        (4, 7),
        (9, 12),
        (3, 38),
        (6, 41),
    ] {
        for (wrap_u, wrap_v) in [(false, false), (true, false), (false, true), (true, true)] {
            let mut p: Vec<[f64; 3]> = rng.points(rows * cols);
            // Degenerate spots: repeated points and a flat run.
            if p.len() > 4 {
                p[1] = p[0];
                p[2] = p[0];
                p[3] = [p[0][0], p[0][1], p[0][2] + 1.0];
            }
            // And a repeated point inside a row, where the central differences vanish.
            if cols > 20 && rows > 2 {
                let q = cols + 17;
                p[q - 1] = p[q + 1];
                p[q - cols] = p[q + cols];
            }
            let want = reference::normals(rows, cols, &p, wrap_u, wrap_v);
            let sweep = NormalSweep {
                rows,
                cols,
                points: &p,
                wrap_u,
                wrap_v,
            };
            for split in SPLITS {
                let mut got = Vec::new();
                pool.install(|| sweep.run(&mut got, split));
                assert_eq!(bits(&got), bits(&want), "{rows}×{cols} {wrap_u} {wrap_v}");
            }
            let mut part = vec![[f64::NAN; 3]; p.len()];
            let rs = Span::plain(rows / 3..rows, rows);
            let cs = Span::plain(cols / 2..cols, cols);
            for split in SPLITS {
                pool.install(|| sweep.fill_rect(&mut part, rs, cs, split));
            }
            for (k, (g, w)) in part.iter().zip(&want).enumerate() {
                if k / cols >= rows / 3 && k % cols >= cols / 2 {
                    assert_eq!(g.map(f64::to_bits), w.map(f64::to_bits));
                }
            }
        }
    }
}

#[test]
fn affected_spans_cover_exactly_the_points_that_read_a_source() {
    for kind in [WindowKind::Odd, WindowKind::Even] {
        for (nu, arity) in [(1, 2), (2, 3), (3, 2)] {
            let window = Window::new(kind, nu).expect("window");
            for closed in [false, true] {
                let n = window.len() + 6;
                let axis = Axis::new(window, arity, n, closed);
                for i in 0..n {
                    let span = axis.affected(Span::single(i, n));
                    let reads = |k: usize| {
                        let (s, _) = axis.point(k);
                        (0..window.len() as i64).any(|l| (s + l).rem_euclid(n as i64) as usize == i)
                    };
                    let (a, b) = span.pieces();
                    for k in 0..axis.out_len {
                        let inside = a.contains(&k) || b.contains(&k);
                        assert_eq!(
                            inside,
                            reads(k),
                            "{window} b={arity} closed={closed} i={i} k={k}"
                        );
                    }
                    // And the sources of that span include i.
                    let src = axis.sources(span);
                    let (a, b) = src.pieces();
                    assert!(a.contains(&i) || b.contains(&i));
                }
            }
        }
    }
}

/// Grid normals do not depend on the grid's scale, across the range of `f64`: a wavy 9×7
/// sheet at 1e±80 to 1e±300 has its normals at 1 (they fell back to +z, or came out shorter
/// than one, where the squares overflowed or lost their digits); the common range keeps its
/// bits.
#[test]
fn grid_normals_hold_at_extreme_scales() {
    let (rows, cols) = (9, 7);
    let points: Vec<[f64; 3]> = (0..rows * cols)
        .map(|i| {
            let (r, c) = ((i / cols) as f64, (i % cols) as f64);
            [r, c, 0.3 * (r * 0.7).sin() * (c * 0.9).cos()]
        })
        .collect();
    let want = crate::surface::grid_normals(rows, cols, &points, false, false);
    // Past 1e±150 the products of differences leave the range of f64 themselves.
    for scale in [
        1e-300, 1e-200, 1e-160, 1e-120, 1e-80, 1e-3, 1e3, 1e80, 1e120, 1e160, 1e200, 1e300,
    ] {
        let scaled: Vec<[f64; 3]> = points.iter().map(|p| p.map(|x| x * scale)).collect();
        let got = crate::surface::grid_normals(rows, cols, &scaled, false, false);
        for (a, b) in got.iter().zip(&want) {
            assert!(
                (0..3).all(|d| (a[d] - b[d]).abs() < 1e-12),
                "scale {scale:e}: {a:?} against {b:?}"
            );
        }
    }
}
