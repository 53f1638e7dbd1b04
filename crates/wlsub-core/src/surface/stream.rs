//! Net refinement whose last level is handed on in blocks of rows and never held whole.
//!
//! The levels before the last are refined as [`super::refine_net`] does (two ping-pong grids);
//! the last step then runs over a few output rows at a time (the plan's sweep restricted to
//! those rows, split across threads as a whole sweep of that size would be) into one reused
//! block. Every point is computed by the same operations as in [`super::refine_net`], so the
//! blocks, concatenated, are its grid bit for bit. The memory held at the peak is the level
//! before the last plus the larger of one block and the level before that
//! ([`net_rows_buffer_points`]).

use std::borrow::Cow;

use crate::curve::{self, RefineOptions};
use crate::error::SchemeError;
use crate::sweep::{NetPlan, Split};
use crate::window::Window;

use super::{Net, SurfaceScheme, check_net, net_plan, refine_net_with};

/// Points of the last level computed per block (whole rows; at least one row): as many as
/// make a sweep worth splitting across threads.
pub const NET_BLOCK_POINTS: usize = Split::DEFAULT.min_parallel;

/// Rows of a block of a `cols`-wide last level: `⌈NET_BLOCK_POINTS / cols⌉`, at least 1.
pub fn net_block_rows(cols: usize) -> usize {
    NET_BLOCK_POINTS.div_ceil(cols.max(1)).max(1)
}

/// Consecutive rows of the refined net, row-major.
#[derive(Clone, Copy, Debug)]
pub struct RowBlock<'a> {
    /// The first row of the block.
    pub first_row: usize,
    /// `rows · cols` points: rows `first_row ..` of the refined net.
    pub points: &'a [[f64; 3]],
}

/// A net refined to its last-but-one level, whose last level is computed block by block
/// ([`NetRows::for_each_block`]).
#[derive(Debug)]
pub struct NetRows<'a> {
    rows: usize,
    cols: usize,
    /// The last step and the level it reads (the last-but-one, or the input), or no step and
    /// the input itself when nothing is refined.
    plan: Option<NetPlan>,
    source: Cow<'a, [[f64; 3]]>,
    block_rows: usize,
    split: Split,
}

/// Refines `net` to its last-but-one level (`opts.levels - 1`; `opts.closed` is ignored as in
/// [`super::refine_net`]) and prepares the last step, whose rows [`NetRows::for_each_block`]
/// then computes a block at a time. Fails as [`super::refine_net`] does, before allocating.
pub fn refine_net_rows<'a>(
    scheme: &SurfaceScheme,
    net: &'a Net,
    opts: &RefineOptions,
) -> Result<NetRows<'a>, SchemeError> {
    refine_net_rows_with(scheme, net, opts, Split::DEFAULT)
}

pub(crate) fn refine_net_rows_with<'a>(
    scheme: &SurfaceScheme,
    net: &'a Net,
    opts: &RefineOptions,
    split: Split,
) -> Result<NetRows<'a>, SchemeError> {
    let (rows, cols) = check_net(scheme, net, opts)?;
    let (plan, source) = match opts.levels {
        0 => (None, Cow::Borrowed(net.points.as_slice())),
        levels => {
            let (src_rows, src_cols, source) = if levels == 1 {
                (net.rows, net.cols, Cow::Borrowed(net.points.as_slice()))
            } else {
                let before = RefineOptions {
                    levels: levels - 1,
                    ..*opts
                };
                let grid = refine_net_with(scheme, net, &before, split)?;
                (grid.rows, grid.cols, Cow::Owned(grid.points))
            };
            let level = opts.start_level + (levels - 1);
            let plan = net_plan(scheme, level, src_rows, src_cols, net.wrap_u, net.wrap_v)?;
            debug_assert_eq!(plan.out_dims(), (rows, cols));
            (Some(plan), source)
        }
    };
    Ok(NetRows {
        rows,
        cols,
        plan,
        source,
        block_rows: net_block_rows(cols),
        split,
    })
}

impl NetRows<'_> {
    /// Rows of the refined net.
    pub fn rows(&self) -> usize {
        self.rows
    }

    /// Columns of the refined net.
    pub fn cols(&self) -> usize {
        self.cols
    }

    /// Rows per block (the last block may have fewer).
    pub fn block_rows(&self) -> usize {
        self.block_rows
    }

    /// The same refinement in blocks of `rows` rows (at least 1).
    pub fn with_block_rows(mut self, rows: usize) -> Self {
        self.block_rows = rows.max(1);
        self
    }

    /// Computes the refined net's rows a block at a time, top to bottom, and hands each block
    /// to `sink`; stops at the first error of `sink` and returns it. One block is held at a
    /// time (none when nothing is refined: the blocks are the input's rows).
    pub fn for_each_block<E>(
        &self,
        mut sink: impl FnMut(RowBlock<'_>) -> Result<(), E>,
    ) -> Result<(), E> {
        let mut block = Vec::new();
        let mut first_row = 0;
        while first_row < self.rows {
            let end = self.rows.min(first_row + self.block_rows);
            let points = match &self.plan {
                None => &self.source[first_row * self.cols..end * self.cols],
                Some(plan) => {
                    plan.run_rows(&self.source, first_row..end, &mut block, self.split);
                    &block[..]
                }
            };
            sink(RowBlock { first_row, points })?;
            first_row = end;
        }
        Ok(())
    }
}

/// The points of the buffers a streamed net refinement ([`refine_net_rows`] and
/// [`NetRows::for_each_block`] in blocks of [`net_block_rows`]) holds at once: the level before
/// the last, with the level before that while it is refined (`levels ≥ 3`), then with one block
/// of the last level (`levels ≥ 1`). The input is not counted.
pub fn net_rows_buffer_points(
    window: Window,
    arity: usize,
    rows: usize,
    cols: usize,
    wrap: (bool, bool),
    levels: u32,
) -> u128 {
    let side = |n: usize, closed: bool, l: u32| curve::refined_len(window, arity, n, closed, l);
    // Refined levels only: level 0 is the input.
    let grid = |l: Option<u32>| match l {
        Some(l) if l >= 1 => side(rows, wrap.0, l).saturating_mul(side(cols, wrap.1, l)),
        _ => 0,
    };
    let before = grid(levels.checked_sub(1));
    let before_that = grid(levels.checked_sub(2));
    let block = net_rows_block_points(window, arity, rows, cols, wrap, levels);
    before.saturating_add(before_that.max(block))
}

/// The points of one block of [`NetRows::for_each_block`] in blocks of [`net_block_rows`]:
/// `min(rows, block rows) · cols` of the last level, none when nothing is refined (the blocks
/// are the input's rows).
pub fn net_rows_block_points(
    window: Window,
    arity: usize,
    rows: usize,
    cols: usize,
    wrap: (bool, bool),
    levels: u32,
) -> u128 {
    if levels == 0 {
        return 0;
    }
    let out_rows = curve::refined_len(window, arity, rows, wrap.0, levels);
    let out_cols = curve::refined_len(window, arity, cols, wrap.1, levels);
    let block_rows = usize::try_from(out_cols).map_or(1, net_block_rows) as u128;
    block_rows.min(out_rows).saturating_mul(out_cols)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scheme::SchemeParams;
    use crate::surface::{Combine, SurfaceFit, SurfaceParams};
    use crate::sweep::testing::{Rng, pool};
    use crate::weight::Weight;
    use crate::window::WindowKind;

    /// Serial, and parallel in tiny odd-sized tasks.
    const SPLITS: [Split; 2] = [
        Split {
            min_parallel: usize::MAX,
            min_task: 1,
        },
        Split {
            min_parallel: 0,
            min_task: 7,
        },
    ];

    fn bits(points: &[[f64; 3]]) -> Vec<[u64; 3]> {
        points.iter().map(|p| p.map(f64::to_bits)).collect()
    }

    /// The blocks of `stream`, checked to be consecutive whole rows, concatenated.
    fn collect(stream: &NetRows<'_>) -> Vec<[f64; 3]> {
        let mut all = Vec::new();
        let mut next_row = 0;
        let ok: Result<(), ()> = stream.for_each_block(|block| {
            assert_eq!(block.first_row, next_row);
            let rows = block.points.len() / stream.cols();
            assert_eq!(block.points.len(), rows * stream.cols());
            assert!(rows >= 1 && rows <= stream.block_rows(), "{rows} rows");
            next_row += rows;
            all.extend_from_slice(block.points);
            Ok(())
        });
        assert_eq!(ok, Ok(()));
        assert_eq!(next_row, stream.rows());
        all
    }

    #[test]
    fn streamed_blocks_are_the_refined_net_bit_for_bit_on_every_split() {
        let mut rng = Rng::new(11);
        let pool = pool();
        let mut cases = 0;
        for fit in [SurfaceFit::Tensor, SurfaceFit::Total] {
            for kind in [WindowKind::Odd, WindowKind::Even] {
                for (nu, degree, arity) in [(1, 1, 2), (2, 2, 3), (2, 1, 2)] {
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
                    let Ok(scheme) = SurfaceScheme::new(params) else {
                        continue;
                    };
                    let m = scheme.window().len();
                    for wrap in [(false, false), (true, false), (false, true), (true, true)] {
                        let (rows, cols) = (m + rng.below(3), m + 1 + rng.below(3));
                        let net = Net::new(rows, cols, rng.points(rows * cols), wrap.0, wrap.1)
                            .expect("net");
                        for levels in 0..=(if arity == 2 { 3 } else { 2 }) {
                            let opts = RefineOptions::default()
                                .with_levels(levels)
                                .with_start_level(rng.below(2) as u32);
                            let want =
                                refine_net_with(&scheme, &net, &opts, SPLITS[0]).expect("refine");
                            for split in SPLITS {
                                let stream = pool
                                    .install(|| refine_net_rows_with(&scheme, &net, &opts, split))
                                    .expect("stream");
                                assert_eq!((stream.rows(), stream.cols()), (want.rows, want.cols));
                                for block_rows in [1, 2 + rng.below(4), stream.block_rows()] {
                                    let stream = NetRows {
                                        block_rows,
                                        ..refine_net_rows_with(&scheme, &net, &opts, split)
                                            .expect("stream")
                                    };
                                    let got = pool.install(|| collect(&stream));
                                    assert_eq!(
                                        bits(&got),
                                        bits(&want.points),
                                        "{} wrap {wrap:?} levels {levels} {split:?} {block_rows}",
                                        scheme.params().describe()
                                    );
                                    cases += 1;
                                }
                            }
                        }
                    }
                }
            }
        }
        assert!(cases >= 500, "{cases}");
    }

    #[test]
    fn the_buffers_held_are_the_level_before_and_a_block() {
        let odd = Window::new(WindowKind::Odd, 1).expect("window");
        // 64 × 64, 4 levels: 1024² points out in blocks of 32 rows; 512² and 256² before.
        assert_eq!(net_block_rows(1024), 32);
        let held = net_rows_buffer_points(odd, 2, 64, 64, (false, false), 4);
        assert_eq!(held, 512 * 512 + 256 * 256);
        // One level, 128² points: the input is read, and 256 rows of 128 would make a block,
        // so the block is the whole grid.
        let held = net_rows_buffer_points(odd, 2, 64, 64, (false, false), 1);
        assert_eq!(held, 128 * 128);
        // Two levels of a wide net: the level before and one row of 2^16 · 4 points.
        assert_eq!(net_block_rows(1 << 18), 1);
        let held = net_rows_buffer_points(odd, 2, 4, 1 << 16, (false, true), 2);
        assert_eq!(held, 8 * (1 << 17) + (1 << 18));
        assert_eq!(net_rows_buffer_points(odd, 2, 4, 4, (false, false), 0), 0);
        assert_eq!(
            net_rows_block_points(odd, 2, 64, 64, (false, false), 4),
            32 * 1024
        );
        // A small last level is one block of all its rows.
        assert_eq!(
            net_rows_buffer_points(odd, 3, 4, 5, (true, true), 1),
            12 * 15
        );
    }

    #[test]
    fn streams_refuse_what_refine_net_refuses() {
        let scheme = SurfaceScheme::new(SurfaceParams::default()).expect("scheme");
        let m = scheme.window().len();
        let mut rng = Rng::new(5);
        let small =
            Net::new(m - 1, m + 2, rng.points((m - 1) * (m + 2)), false, false).expect("net");
        let opts = RefineOptions::default().with_levels(2);
        assert_eq!(
            refine_net_rows(&scheme, &small, &opts).err(),
            crate::surface::refine_net(&scheme, &small, &opts).err()
        );
        let net = Net::new(m, m, rng.points(m * m), false, false).expect("net");
        let capped = opts.with_max_points(10);
        let e = refine_net_rows(&scheme, &net, &capped).err();
        assert!(
            matches!(e, Some(SchemeError::OutputTooLarge { .. })),
            "{e:?}"
        );
    }
}
