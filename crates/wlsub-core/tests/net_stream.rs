//! A net refined with its last level streamed in blocks of rows: the blocks, concatenated,
//! are `refine_net`'s grid bit for bit, for every wrap, fit, window, arity and level count.

use proptest::prelude::*;
use wlsub_core::surface::{Net, RowBlock, net_block_rows, refine_net, refine_net_rows};
use wlsub_core::{
    Combine, RefineOptions, SchemeParams, SurfaceFit, SurfaceParams, SurfaceScheme, Weight,
    WindowKind,
};

fn bits(points: &[[f64; 3]]) -> Vec<[u64; 3]> {
    points.iter().map(|p| p.map(f64::to_bits)).collect()
}

/// Reproducible coordinates in `[-8, 8)` from a seed (a linear congruential generator).
fn points(n: usize, seed: u64) -> Vec<[f64; 3]> {
    let mut state = seed.wrapping_mul(6_364_136_223_846_793_005) | 1;
    let mut next = move || {
        state = state
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        (state >> 11) as f64 / (1u64 << 53) as f64 * 16.0 - 8.0
    };
    (0..n).map(|_| [next(), next(), next()]).collect()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(96))]

    #[test]
    fn streamed_blocks_concatenated_are_refine_net(
        tensor in any::<bool>(),
        odd in any::<bool>(),
        nu in 1usize..=2,
        degree in 1usize..=2,
        arity in 2usize..=3,
        wrap_u in any::<bool>(),
        wrap_v in any::<bool>(),
        extra_rows in 0usize..3,
        extra_cols in 0usize..3,
        levels in 1u32..=3,
        start_level in 0u32..2,
        block_rows in 1usize..8,
        seed in any::<u64>(),
    ) {
        let params = SurfaceParams {
            curve: SchemeParams {
                window: if odd { WindowKind::Odd } else { WindowKind::Even },
                weight: Weight::Inverse { power: 1.0 },
                ..SchemeParams::default().with_nu(nu).with_arity(arity).with_degree(degree)
            },
            fit: if tensor { SurfaceFit::Tensor } else { SurfaceFit::Total },
            combine: Combine::Product,
        };
        // Degree 2 needs a window of 3 or more.
        let scheme = SurfaceScheme::new(params);
        prop_assume!(scheme.is_ok());
        let scheme = scheme.expect("scheme");
        let m = scheme.window().len();
        let (rows, cols) = (m + extra_rows, m + extra_cols);
        let net = Net::new(rows, cols, points(rows * cols, seed), wrap_u, wrap_v).expect("net");
        // b = 3 at 3 levels makes grids of 27² times the net: two levels are enough there.
        let levels = if arity == 3 { levels.min(2) } else { levels };
        let opts = RefineOptions::default().with_levels(levels).with_start_level(start_level);
        let want = refine_net(&scheme, &net, &opts).expect("refine");
        let stream = refine_net_rows(&scheme, &net, &opts).expect("stream");
        prop_assert_eq!((stream.rows(), stream.cols()), (want.rows, want.cols));
        prop_assert_eq!(stream.block_rows(), net_block_rows(want.cols));
        for stream in [stream.with_block_rows(block_rows), refine_net_rows(&scheme, &net, &opts).expect("stream")] {
            let mut got = Vec::new();
            let mut firsts = Vec::new();
            stream
                .for_each_block(|b: RowBlock<'_>| {
                    firsts.push(b.first_row);
                    got.extend_from_slice(b.points);
                    Ok::<(), ()>(())
                })
                .expect("blocks");
            let step = stream.block_rows();
            let expected: Vec<usize> = (0..want.rows).step_by(step).collect();
            prop_assert_eq!(firsts, expected);
            prop_assert_eq!(bits(&got), bits(&want.points));
        }
    }
}

#[test]
fn a_sink_error_stops_the_stream() {
    let scheme = SurfaceScheme::new(SurfaceParams::default()).expect("scheme");
    let net = Net::new(6, 6, points(36, 1), false, false).expect("net");
    let opts = RefineOptions::default().with_levels(2);
    let stream = refine_net_rows(&scheme, &net, &opts)
        .expect("stream")
        .with_block_rows(5);
    let mut seen = 0;
    let r = stream.for_each_block(|b| {
        seen += 1;
        if b.first_row >= 10 {
            Err(b.first_row)
        } else {
            Ok(())
        }
    });
    // 24 rows in blocks of 5: rows 0, 5, 10 (refused, the stream stops).
    assert_eq!(r, Err(10));
    assert_eq!(seen, 3);
}

#[test]
fn no_levels_streams_the_input_rows() {
    let scheme = SurfaceScheme::new(SurfaceParams::default()).expect("scheme");
    let net = Net::new(5, 4, points(20, 2), true, false).expect("net");
    let stream = refine_net_rows(&scheme, &net, &RefineOptions::default().with_levels(0))
        .expect("stream")
        .with_block_rows(2);
    let mut got = Vec::new();
    stream
        .for_each_block(|b| {
            got.extend_from_slice(b.points);
            Ok::<(), ()>(())
        })
        .expect("blocks");
    assert_eq!(bits(&got), bits(&net.points));
}
