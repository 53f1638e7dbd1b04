//! Mesh refinement: a quad sphere with extraordinary vertices, by the even ν = 2 scheme.

use criterion::{Criterion, criterion_group, criterion_main};
use std::hint::black_box;
use wlsub_core::mesh::{MeshScheme, refine_mesh, shapes};
use wlsub_core::{RefineOptions, SchemeParams, SurfaceParams, WindowKind};

fn bench_mesh(c: &mut Criterion) {
    let scheme = match MeshScheme::new(SurfaceParams {
        curve: SchemeParams::default()
            .with_window(WindowKind::Even)
            .with_nu(2)
            .with_degree(2),
        ..SurfaceParams::default()
    }) {
        Ok(s) => s,
        Err(e) => panic!("scheme: {e}"),
    };
    let mesh = match shapes::quad_sphere(24) {
        Ok(m) => m,
        Err(e) => panic!("sphere: {e}"),
    };
    let opts = RefineOptions::default().with_levels(2);
    let mut group = c.benchmark_group("mesh");
    group.sample_size(10);
    group.bench_function("quad_sphere_24_two_levels", |b| {
        b.iter(|| refine_mesh(&scheme, black_box(&mesh), &opts))
    });
    let fine = match refine_mesh(&scheme, &mesh, &opts) {
        Ok(m) => m,
        Err(e) => panic!("refine: {e}"),
    };
    group.bench_function("split_of_the_refined_sphere", |b| {
        b.iter(|| {
            wlsub_core::mesh::topology::split(black_box(&fine), vec![[0.0; 3]; fine.corner_count()])
        })
    });
    group.bench_function("stencils_of_the_refined_sphere", |b| {
        b.iter(|| scheme.level_stencils(black_box(&fine), 0))
    });
    // The `wlsub bench` case: 20 184 faces to 1.29M vertices, against a copy of the output.
    let big = match shapes::quad_sphere(58) {
        Ok(m) => m,
        Err(e) => panic!("sphere: {e}"),
    };
    let three = RefineOptions::default().with_levels(3);
    group.bench_function("quad_sphere_58_three_levels", |b| {
        b.iter(|| refine_mesh(&scheme, black_box(&big), &three))
    });
    let src = vec![[1.0f64; 3]; 1_290_000];
    let mut dst = vec![[0.0f64; 3]; 1_290_000];
    group.bench_function("copy_of_1_29m_points", |b| {
        b.iter(|| dst.copy_from_slice(black_box(&src)))
    });
    group.finish();
}

/// The group, in a private module (the macro makes an undocumented `pub fn`).
mod group {
    use super::*;

    criterion_group!(benches, bench_mesh);
}
criterion_main!(group::benches);
