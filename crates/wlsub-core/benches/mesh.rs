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
    group.finish();
}

/// The group, in a private module (the macro makes an undocumented `pub fn`).
mod group {
    use super::*;

    criterion_group!(benches, bench_mesh);
}
criterion_main!(group::benches);
