//! Refinement sweeps: curves (2D and 3D, open and closed, robust), tensor-product and
//! total-degree surfaces (whole, with normals, and with the last level streamed in blocks of
//! rows), each against a `memcpy` of its output, with the bytes of the buffers each refinement
//! holds at once printed before the runs.

use std::hint::black_box;
use std::time::Duration;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use wlsub_core::surface::{
    Net, grid_normals, net_rows_buffer_points, refine_net, refine_net_rows, refine_surface,
};
use wlsub_core::sweep::{curve_buffer_points, net_buffer_points};
use wlsub_core::{
    Combine, RefineOptions, Robust, Scheme, SchemeParams, SurfaceFit, SurfaceParams, SurfaceScheme,
    refine_curve,
};

fn curve<const D: usize>(n: usize) -> Vec<[f64; D]> {
    (0..n)
        .map(|i| {
            let t = i as f64 / n as f64 * std::f64::consts::TAU;
            std::array::from_fn(|d| (t * (d + 1) as f64).sin() + 0.01 * (37.0 * t).cos())
        })
        .collect()
}

fn net(rows: usize, cols: usize) -> Net {
    let points = (0..rows)
        .flat_map(|r| {
            (0..cols).map(move |c| {
                let (x, y) = (r as f64 / rows as f64, c as f64 / cols as f64);
                [x, y, (6.0 * x).sin() * (5.0 * y).cos()]
            })
        })
        .collect();
    match Net::new(rows, cols, points, false, false) {
        Ok(n) => n,
        Err(e) => panic!("net: {e}"),
    }
}

/// Threads of the global pool (from `std::thread::available_parallelism`, as rayon's default).
fn rayon_threads() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get())
}

fn ok<T, E: std::fmt::Display>(r: Result<T, E>) -> T {
    match r {
        Ok(v) => v,
        Err(e) => panic!("{e}"),
    }
}

fn copy(c: &mut Criterion, name: &str, bytes: usize) {
    let src = vec![1.5f64; bytes / 8];
    let mut dst = vec![0.0f64; bytes / 8];
    let mut group = c.benchmark_group("copy");
    group.throughput(Throughput::Bytes(bytes as u64));
    group.bench_function(name, |b| b.iter(|| dst.copy_from_slice(black_box(&src))));
    group.finish();
}

fn curves(c: &mut Criterion) {
    let scheme = ok(Scheme::new(SchemeParams::default().with_nu(2)));
    let opts = RefineOptions::default().with_levels(4);
    let p2 = curve::<2>(62_500);
    let p3 = curve::<3>(62_500);
    let out = 1_000_000u128;
    println!(
        "curve 62 500 → 1M points (2D): buffers {} points = {:.2}× the output",
        curve_buffer_points(scheme.window(), 2, 62_500, false, 4, rayon_threads()),
        curve_buffer_points(scheme.window(), 2, 62_500, false, 4, rayon_threads()) as f64
            / out as f64
    );
    copy(c, "16MB", 16_000_000);
    let mut group = c.benchmark_group("curve_refine");
    group.throughput(Throughput::Elements(1_000_000));
    group.bench_function("open_2d_nu2_1M", |b| {
        b.iter(|| refine_curve(&scheme, black_box(&p2), &opts))
    });
    let closed = opts.with_closed(true);
    group.bench_function("closed_2d_nu2_1M", |b| {
        b.iter(|| refine_curve(&scheme, black_box(&p2), &closed))
    });
    group.bench_function("open_3d_nu2_1M", |b| {
        b.iter(|| refine_curve(&scheme, black_box(&p3), &opts))
    });
    let ternary = ok(Scheme::new(
        SchemeParams::default().with_nu(2).with_arity(3),
    ));
    let p = curve::<2>(12_346);
    group.bench_function("open_2d_nu2_b3_1M", |b| {
        b.iter(|| refine_curve(&ternary, black_box(&p), &opts))
    });
    group.finish();

    let robust = ok(Scheme::new(SchemeParams {
        nu: 2,
        robust: Robust::Bisquare,
        ..SchemeParams::default()
    }));
    let p = curve::<2>(2_000);
    let mut group = c.benchmark_group("curve_robust");
    group.throughput(Throughput::Elements(2 * 2_000));
    group.bench_function("open_2d_nu2_bisquare_1_level_2k", |b| {
        b.iter(|| {
            refine_curve(
                &robust,
                black_box(&p),
                &RefineOptions::default().with_levels(1),
            )
        })
    });
    group.finish();
}

fn surfaces(c: &mut Criterion) {
    let opts = RefineOptions::default().with_levels(4);
    let grid = net(64, 64);
    copy(c, "25MB", 1024 * 1024 * 24);
    let mut group = c.benchmark_group("surface_refine");
    group.throughput(Throughput::Elements(1024 * 1024));
    for fit in [SurfaceFit::Tensor, SurfaceFit::Total] {
        let scheme = ok(SurfaceScheme::new(SurfaceParams {
            curve: SchemeParams::default(),
            fit,
            combine: Combine::Product,
        }));
        let buffers = net_buffer_points(scheme.window(), 2, 64, 64, (false, false), 4, false);
        println!(
            "{fit} 64×64 → 1024×1024: buffers {buffers} points = {:.2}× the output",
            buffers as f64 / (1024.0 * 1024.0)
        );
        group.bench_function(format!("{fit}_64x64_4_levels"), |b| {
            b.iter(|| refine_net(&scheme, black_box(&grid), &opts))
        });
        group.bench_function(format!("{fit}_64x64_4_levels_with_normals"), |b| {
            b.iter(|| refine_surface(&scheme, black_box(&grid), &opts))
        });
        // The last level in blocks of rows, each handed to a sink that only takes it.
        let streamed = net_rows_buffer_points(scheme.window(), 2, 64, 64, (false, false), 4);
        println!(
            "{fit} 64×64 → 1024×1024 streamed: buffers {streamed} points = {:.2}× the output",
            streamed as f64 / (1024.0 * 1024.0)
        );
        group.bench_function(format!("{fit}_64x64_4_levels_streamed"), |b| {
            b.iter(|| {
                let stream = ok(refine_net_rows(&scheme, black_box(&grid), &opts));
                let done: Result<(), ()> = stream.for_each_block(|block| {
                    black_box(block.points);
                    Ok(())
                });
                done
            })
        });
    }
    // ν = 2, degree 1: total-degree rules applied as separable passes.
    let wide = ok(SurfaceScheme::new(SurfaceParams {
        curve: SchemeParams::default().with_nu(2),
        fit: SurfaceFit::Total,
        combine: Combine::Product,
    }));
    group.bench_function("total_nu2_64x64_4_levels", |b| {
        b.iter(|| refine_net(&wide, black_box(&grid), &opts))
    });
    // The normals of the refined grid alone (their buffer is reused from one run to the next).
    let fine = net(1024, 1024);
    group.bench_function("normals_1024x1024", |b| {
        b.iter(|| grid_normals(1024, 1024, black_box(&fine.points), false, false))
    });
    group.finish();
}

/// The group, in a private module (the macro makes an undocumented `pub fn`).
mod group {
    use super::*;

    criterion_group! {
        name = benches;
        config = Criterion::default()
            .sample_size(10)
            .warm_up_time(Duration::from_millis(200))
            .measurement_time(Duration::from_millis(800));
        targets = curves, surfaces
    }
}
criterion_main!(group::benches);
