//! Local updates: one moved control point of a 100 000-point curve at 4 levels, and one moved
//! vertex of a 64 × 64 and a 128 × 128 net (tensor product and total degree), against building
//! the refinement (curves) and refining the net with its normals (surfaces).

use std::hint::black_box;
use std::time::Duration;

use criterion::{Criterion, criterion_group, criterion_main};
use wlsub_core::local::{CurveRefinement, SurfaceRefinement};
use wlsub_core::surface::{Net, refine_surface};
use wlsub_core::{
    Combine, RefineOptions, Scheme, SchemeParams, SurfaceFit, SurfaceParams, SurfaceScheme,
};

fn ok<T, E: std::fmt::Display>(r: Result<T, E>) -> T {
    match r {
        Ok(v) => v,
        Err(e) => panic!("{e}"),
    }
}

fn curve_updates(c: &mut Criterion) {
    let scheme = ok(Scheme::new(SchemeParams::default().with_nu(2)));
    let n = 100_000;
    let points: Vec<[f64; 2]> = (0..n)
        .map(|i| {
            let t = i as f64 / n as f64 * std::f64::consts::TAU;
            [t.cos(), t.sin()]
        })
        .collect();
    let mut group = c.benchmark_group("curve_local");
    for closed in [false, true] {
        let opts = RefineOptions::default().with_levels(4).with_closed(closed);
        let kind = if closed { "closed" } else { "open" };
        group.bench_function(format!("build_{kind}_100k_4_levels"), |b| {
            b.iter(|| CurveRefinement::new(&scheme, black_box(&points), &opts))
        });
        let mut r = ok(CurveRefinement::new(&scheme, &points, &opts));
        let mut i = 0;
        group.bench_function(format!("move_point_{kind}_100k_4_levels"), |b| {
            b.iter(|| {
                i = (i + 7919) % n;
                let p = points[i];
                r.move_point(i, [p[0] + 1e-3, p[1]])
            })
        });
    }
    // The studio's heavy drag: a 21-gon, b = 3, 9 levels (413,343 points), dragged while a
    // view draws level 5 (5,103 points); then the catch-up at the release.
    let scheme = ok(Scheme::new(SchemeParams {
        arity: 3,
        ..SchemeParams::default().with_nu(2)
    }));
    let polygon: Vec<[f64; 2]> = (0..21)
        .map(|i| {
            let t = f64::from(i) / 21.0 * std::f64::consts::TAU;
            [t.cos(), t.sin()]
        })
        .collect();
    let opts = RefineOptions::default().with_levels(9).with_closed(true);
    let mut r = ok(CurveRefinement::new(&scheme, &polygon, &opts));
    let mut k = 0;
    group.bench_function("drag_to_level_5_of_9_b3_413k", |b| {
        b.iter(|| {
            k += 1;
            let p = polygon[10];
            r.move_point_to_level(10, [p[0] + 1e-3 * f64::from(k % 2), p[1]], 5)
        })
    });
    group.bench_function("move_point_all_9_levels_b3_413k", |b| {
        b.iter(|| {
            k += 1;
            let p = polygon[10];
            r.move_point(10, [p[0] + 1e-3 * f64::from(k % 2), p[1]])
        })
    });
    group.finish();
}

fn surface_updates(c: &mut Criterion) {
    let opts = RefineOptions::default().with_levels(4);
    let mut group = c.benchmark_group("surface_local");
    for size in [64, 128] {
        let points: Vec<[f64; 3]> = (0..size * size)
            .map(|k| {
                let (x, y) = (
                    (k / size) as f64 / size as f64,
                    (k % size) as f64 / size as f64,
                );
                [x, y, (6.0 * x).sin() * (5.0 * y).cos()]
            })
            .collect();
        let net = ok(Net::new(size, size, points, false, false));
        for fit in [SurfaceFit::Tensor, SurfaceFit::Total] {
            let scheme = ok(SurfaceScheme::new(SurfaceParams {
                curve: SchemeParams::default(),
                fit,
                combine: Combine::Product,
            }));
            // The full refinement a move replaces (positions and normals, all threads).
            group.bench_function(
                format!("refine_surface_{fit}_{size}x{size}_4_levels"),
                |b| b.iter(|| refine_surface(&scheme, black_box(&net), &opts)),
            );
            let mut r = ok(SurfaceRefinement::new(&scheme, &net, &opts));
            let mut v = 0;
            group.bench_function(format!("move_vertex_{fit}_{size}x{size}_4_levels"), |b| {
                b.iter(|| {
                    v = (v + 977) % (size * size);
                    let p = net.points[v];
                    r.move_vertex(v / size, v % size, [p[0], p[1], p[2] + 1e-3])
                })
            });
            // The same vertex again and again: the changed rectangles stay in cache.
            let (cr, cc) = (size / 2, size / 3);
            let mut z = 0.0;
            group.bench_function(format!("move_same_{fit}_{size}x{size}_4_levels"), |b| {
                b.iter(|| {
                    z = 1e-3 - z;
                    r.move_vertex(cr, cc, [0.5, 0.3, z])
                })
            });
        }
    }
    group.finish();
}

/// The group, in a private module (the macro makes an undocumented `pub fn`).
mod group {
    use super::*;

    criterion_group! {
        name = benches;
        config = Criterion::default()
            .sample_size(10)
            .warm_up_time(Duration::from_millis(100))
            .measurement_time(Duration::from_millis(400));
        targets = curve_updates, surface_updates
    }
}
criterion_main!(group::benches);
