//! Output sizes are computed with checked arithmetic and refused before allocation, whatever the
//! point cap says: the library returns an error where it used to panic or abort.

use wlsub_core::local::{CurveRefinement, SurfaceRefinement};
use wlsub_core::surface::{Net, refine_net};
use wlsub_core::{
    RefineOptions, Scheme, SchemeError, SchemeParams, SurfaceParams, SurfaceScheme, refine_curve,
    refine_surface,
};

fn uncapped(levels: u32) -> RefineOptions {
    RefineOptions::default()
        .with_levels(levels)
        .with_max_points(u64::MAX)
}

fn refused(e: Option<SchemeError>) -> bool {
    matches!(
        e,
        Some(SchemeError::OutputTooLarge { .. } | SchemeError::OutOfMemory { .. })
    )
}

#[test]
fn curves_past_any_memory_are_refused() {
    let s = Scheme::new(SchemeParams::default()).expect("scheme");
    let points: Vec<[f64; 2]> = (0..8).map(|i| [i as f64, (i * i % 5) as f64]).collect();
    // 8 · 2^41 points (256 TiB) up to sizes whose bytes overflow 64 bits.
    for levels in [41, 45, 50, 56, 57, 60, 64, 200, u32::MAX] {
        let e = refine_curve(&s, &points, &uncapped(levels)).err();
        assert!(refused(e.clone()), "levels {levels}: {e:?}");
        let e = CurveRefinement::new(&s, &points, &uncapped(levels)).err();
        assert!(refused(e.clone()), "levels {levels}: {e:?}");
    }
    // 8 · 2^57 = 2^60 points cannot be addressed at all: refused before any work, for the
    // bytes they need (within a limit that is not the user's).
    let e = refine_curve(&s, &points, &uncapped(57)).err();
    assert!(
        matches!(e, Some(SchemeError::OutOfMemory { bytes }) if bytes == 24u128 << 60),
        "{e:?}"
    );
    let three: Vec<[f64; 3]> = points.iter().map(|p| [p[0], p[1], 1.0]).collect();
    assert!(refused(refine_curve(&s, &three, &uncapped(45)).err()));
}

#[test]
fn nets_past_any_memory_are_refused() {
    let scheme = SurfaceScheme::new(SurfaceParams::default()).expect("scheme");
    let points = (0..16)
        .map(|i| [(i / 4) as f64, (i % 4) as f64, 0.0])
        .collect();
    let net = Net::new(4, 4, points, false, false).expect("net");
    for levels in [22, 25, 28, 29, 30, 40, u32::MAX] {
        let e = refine_surface(&scheme, &net, &uncapped(levels)).err();
        assert!(refused(e.clone()), "levels {levels}: {e:?}");
        let e = refine_net(&scheme, &net, &uncapped(levels)).err();
        assert!(refused(e.clone()), "levels {levels}: {e:?}");
        let e = SurfaceRefinement::new(&scheme, &net, &uncapped(levels)).err();
        assert!(refused(e.clone()), "levels {levels}: {e:?}");
    }
}

#[test]
fn the_point_cap_still_applies() {
    let s = Scheme::new(SchemeParams::default()).expect("scheme");
    let points = [[0.0, 0.0], [1.0, 1.0], [2.0, 0.0], [3.0, 1.0]];
    let opts = RefineOptions::default()
        .with_levels(10)
        .with_max_points(4095);
    let e = refine_curve(&s, &points, &opts).err();
    assert!(
        matches!(
            e,
            Some(SchemeError::OutputTooLarge {
                points: 4096,
                limit: 4095,
                ..
            })
        ),
        "{e:?}"
    );
    let ok = refine_curve(&s, &points, &opts.with_max_points(4096)).expect("refine");
    assert_eq!(ok.len(), 4 << 10);
}

#[test]
fn meshes_past_any_memory_are_refused() {
    use wlsub_core::mesh::{MeshRefinement, MeshScheme, refine_mesh, shapes};
    let scheme = MeshScheme::new(SurfaceParams::default()).expect("scheme");
    let cube = shapes::cube();
    // A cube of 24 corners quadruples its vertices per step: 24 · 4^31 passes 2^64 (the cap is
    // lifted, so only the size in bytes can refuse these), and u32::MAX levels are refused as
    // soon as the count saturates.
    for levels in [40, 64, 200, u32::MAX] {
        let e = refine_mesh(&scheme, &cube, &uncapped(levels)).err();
        assert!(refused(e.clone()), "levels {levels}: {e:?}");
        let e = MeshRefinement::new(&scheme, &cube, &uncapped(levels)).err();
        assert!(refused(e.clone()), "levels {levels}: {e:?}");
    }
}

/// Steps run at levels `k0 … k0 + levels − 1`: a range past `u32::MAX` is one clear error (it
/// used to overflow while numbering the levels), while the last level itself is fine.
#[test]
fn level_ranges_past_the_last_level_are_refused() {
    use wlsub_core::mesh::{MeshRefinement, MeshScheme, refine_mesh, shapes};
    let past = |e: Option<SchemeError>| matches!(&e, Some(SchemeError::InvalidInput(m)) if m.contains("past the last level"));
    let opts = |k0: u32, levels: u32| {
        RefineOptions::default()
            .with_levels(levels)
            .with_start_level(k0)
    };
    let s = Scheme::new(SchemeParams::default()).expect("scheme");
    let points: Vec<[f64; 2]> = (0..8).map(|i| [i as f64, (i * i % 5) as f64]).collect();
    let net_scheme = SurfaceScheme::new(SurfaceParams::default()).expect("scheme");
    let grid = (0..16)
        .map(|i| [(i / 4) as f64, (i % 4) as f64, 0.0])
        .collect();
    let net = Net::new(4, 4, grid, false, false).expect("net");
    let mesh_scheme = MeshScheme::new(SurfaceParams::default()).expect("scheme");
    let cube = shapes::cube();
    for (k0, levels) in [(u32::MAX, 2), (u32::MAX - 1, 3), (u32::MAX - 5, 7)] {
        let o = opts(k0, levels);
        assert!(past(refine_curve(&s, &points, &o).err()), "{k0} {levels}");
        assert!(past(CurveRefinement::new(&s, &points, &o).err()));
        assert!(past(refine_net(&net_scheme, &net, &o).err()));
        assert!(past(refine_surface(&net_scheme, &net, &o).err()));
        assert!(past(SurfaceRefinement::new(&net_scheme, &net, &o).err()));
        assert!(past(refine_mesh(&mesh_scheme, &cube, &o).err()));
        assert!(past(MeshRefinement::new(&mesh_scheme, &cube, &o).err()));
    }
    // Ending exactly at the last level is a valid range.
    let last = opts(u32::MAX - 1, 2);
    assert!(refine_curve(&s, &points, &last).is_ok());
    assert!(refine_net(&net_scheme, &net, &last).is_ok());
    assert!(refine_mesh(&mesh_scheme, &cube, &last).is_ok());
}

proptest::proptest! {
    #![proptest_config(proptest::prelude::ProptestConfig::with_cases(64))]

    /// Any first level and level count: never a panic; a range past `u32::MAX` is the one
    /// clear error, and a small range anywhere below it refines curves, nets and meshes.
    #[test]
    fn any_level_range_refines_or_is_refused_in_one_line(
        k0 in proptest::prop_oneof![0u32..8, (u32::MAX - 8)..=u32::MAX, proptest::num::u32::ANY],
        levels in proptest::prop_oneof![0u32..4, proptest::num::u32::ANY],
    ) {
        use wlsub_core::mesh::{MeshScheme, refine_mesh, shapes};
        let opts = RefineOptions::default().with_levels(levels).with_start_level(k0);
        let past = levels > 0 && k0.checked_add(levels - 1).is_none();
        let s = Scheme::new(SchemeParams::default()).expect("scheme");
        let points: Vec<[f64; 2]> = (0..8).map(|i| [i as f64, (i * i % 5) as f64]).collect();
        let net_scheme = SurfaceScheme::new(SurfaceParams::default()).expect("scheme");
        let grid = (0..16).map(|i| [(i / 4) as f64, (i % 4) as f64, 0.0]).collect();
        let net = Net::new(4, 4, grid, false, false).expect("net");
        let mesh_scheme = MeshScheme::new(SurfaceParams::default()).expect("scheme");
        let results = [
            refine_curve(&s, &points, &opts).err(),
            refine_net(&net_scheme, &net, &opts).err(),
            refine_mesh(&mesh_scheme, &shapes::cube(), &opts).err(),
        ];
        for e in results {
            match e {
                None => proptest::prop_assert!(!past && levels < 4),
                Some(SchemeError::InvalidInput(m)) => {
                    proptest::prop_assert!(past, "{m}");
                    proptest::prop_assert!(m.contains("past the last level") && !m.contains('\n'));
                }
                Some(e) => proptest::prop_assert!(!past && refused(Some(e.clone())), "{e:?}"),
            }
        }
    }
}
