//! The refinement sweeps behind [`crate::curve`], [`crate::surface`] and [`crate::local`].
//!
//! A refinement step is a short stencil sweep: new point `k` is one rule (a row of `m` weights)
//! applied to `m` consecutive coarse points. Everything that does not depend on the data is
//! computed once per level into a plan: the rules as flat `f64` rows (shifted end rules of open
//! curves included), and where each new point's window starts. The sweep then runs
//!
//! - an **interior** loop over the coarse windows `g`, writing the `b` new points of each, with
//!   the window length `m` (and `b = 2, 3`) as compile-time constants so that the compiler
//!   unrolls the dot products and keeps the rules in registers;
//! - an **edge** path, one point at a time, for the shifted windows at the ends of an open curve
//!   and the wrapped windows of a closed one.
//!
//! Tensor-product grids are separable: each new row is one pass along `u` over `m` coarse rows
//! (a contiguous multiply-add over all coordinates of the row) into a temporary row, then the
//! curve sweep along `v`. Total-degree grids apply their `m × m` rules directly.
//!
//! **Layout.** Points are packed `[f64; D]` (xyz interleaved), as the public functions return
//! them. With SSE2 (the baseline the workspace builds for) a 2D point is one register; putting
//! two *windows* in a register instead, as a structure of arrays would, measured 10–35% slower
//! even without the transpositions it needs (see `never` in `curve.rs`), so there is no SoA path.
//!
//! **Same result, any split.** Every new point is computed by the same operations in the same
//! order as the plain per-point sum `Σ_l w_l p_l` (from `0.0`, `l` ascending), whichever path
//! computes it. Large outputs are split by output index across rayon's threads and written in
//! place (no zero fill, no copy); small ones stay on the calling thread. So the serial, the
//! parallel and the local (see [`crate::local`]) results are bit-identical.
//!
//! **Memory.** A curve refinement runs its linear levels as one chained pass: each run of final
//! points is computed from the coarser points it needs, level by level, in buffers of a few
//! thousand points that stay in cache; it holds the result and those buffers
//! ([`curve_buffer_points`]). A net refinement holds two grids, ping-pong: the final level's
//! and the one before it ([`net_buffer_points`]); or, streamed ([`crate::surface::NetRows`]),
//! the one before the last and a block of the last level's rows at a time.
//!
//! **Files.** `crate::layout` says where each new point's window starts; `curve.rs` has the
//! curve kernels and the chained pass, `tensor.rs` and `total.rs` the two kinds of net step
//! (`mirror.rs`: total-degree rules of `b = 2` in the mirror basis), `net.rs` runs a net step
//! over a grid or a rectangle of it, `normals.rs` the grid normals.
//! This file runs any of them, serially or split across threads.

use std::ops::Range;

use rayon::iter::plumbing::{
    Consumer, Folder, Producer, ProducerCallback, UnindexedConsumer, bridge,
};
use rayon::prelude::*;

use crate::layout::Span;
use crate::window::MAX_NU;

mod curve;
mod mirror;
mod net;
mod normals;
#[cfg(test)]
pub(crate) mod reference;
mod tensor;
#[cfg(test)]
pub(crate) mod testing;
#[cfg(test)]
mod tests;
mod total;

pub use self::curve::CHAIN_CHUNK;
pub(crate) use self::curve::{CurvePlan, run_chain};
pub(crate) use self::net::NetPlan;
pub(crate) use self::normals::{NormalSweep, normalized};
pub(crate) use self::tensor::TensorPlan;
pub(crate) use self::total::TotalPlan;
// The buffer sizes of the refiners, at the path they have always had.
pub use crate::curve::curve_buffer_points;
pub use crate::surface::net_buffer_points;

/// The longest window (`2 MAX_NU + 1` nodes).
const MAX_WINDOW: usize = 2 * MAX_NU + 1;

/// Points computed at a time into a buffer before they are handed on.
const CHUNK: usize = 512;

/// When to split a sweep across threads.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct Split {
    /// Outputs of at least this many points use all threads.
    pub min_parallel: usize,
    /// No thread gets fewer points than this.
    pub min_task: usize,
}

impl Split {
    /// Parallel from 32 768 points, in tasks of at least 8 192.
    pub const DEFAULT: Split = Split {
        min_parallel: 1 << 15,
        min_task: 1 << 13,
    };

    fn parallel(&self, points: usize) -> bool {
        points > 0 && points >= self.min_parallel && rayon::current_num_threads() > 1
    }
}

// ---------------------------------------------------------------------------------------------
// Running a sweep: serially into a vector, or split by output index across threads.

/// Where computed points go, in output order.
trait PointSink<const D: usize>: Sized {
    fn take(self, points: &[[f64; D]]) -> Self;
}

struct VecSink<'a, const D: usize>(&'a mut Vec<[f64; D]>);

impl<const D: usize> PointSink<D> for VecSink<'_, D> {
    fn take(self, points: &[[f64; D]]) -> Self {
        self.0.extend_from_slice(points);
        self
    }
}

struct FolderSink<F>(F);

impl<const D: usize, F: Folder<[f64; D]>> PointSink<D> for FolderSink<F> {
    fn take(self, points: &[[f64; D]]) -> Self {
        FolderSink(self.0.consume_iter(points.iter().copied()))
    }
}

/// A sweep that computes any run of its points in order.
trait Sweep<const D: usize>: Sync {
    /// The number of points.
    fn len(&self) -> usize;
    /// Hands points `range` to `sink`, in order.
    fn emit<S: PointSink<D>>(&self, range: Range<usize>, sink: S) -> S;
}

/// Runs `sweep` into `out` (cleared; exact capacity when it has none).
fn run<const D: usize, S: Sweep<D>>(sweep: &S, out: &mut Vec<[f64; D]>, split: Split) {
    run_range(sweep, 0..sweep.len(), out, split);
}

/// Runs the points `range` of `sweep` into `out` (cleared; exact capacity when it has too
/// little), split across threads as a whole sweep of that many points would be.
fn run_range<const D: usize, S: Sweep<D>>(
    sweep: &S,
    range: Range<usize>,
    out: &mut Vec<[f64; D]>,
    split: Split,
) {
    out.clear();
    out.reserve_exact(range.len());
    if split.parallel(range.len()) {
        out.par_extend(SweepPar {
            sweep,
            range,
            min_task: split.min_task.max(1),
        });
    } else {
        sweep.emit(range, VecSink(out));
    }
}

/// A sweep as an indexed parallel iterator: rayon splits it by output index and each part is
/// written straight into the output vector.
struct SweepPar<'a, S, const D: usize> {
    sweep: &'a S,
    range: Range<usize>,
    min_task: usize,
}

impl<const D: usize, S: Sweep<D>> ParallelIterator for SweepPar<'_, S, D> {
    type Item = [f64; D];

    fn drive_unindexed<C: UnindexedConsumer<Self::Item>>(self, consumer: C) -> C::Result {
        bridge(self, consumer)
    }

    fn opt_len(&self) -> Option<usize> {
        Some(self.range.len())
    }
}

impl<const D: usize, S: Sweep<D>> IndexedParallelIterator for SweepPar<'_, S, D> {
    fn len(&self) -> usize {
        self.range.len()
    }

    fn drive<C: Consumer<Self::Item>>(self, consumer: C) -> C::Result {
        bridge(self, consumer)
    }

    fn with_producer<CB: ProducerCallback<Self::Item>>(self, callback: CB) -> CB::Output {
        callback.callback(self)
    }
}

impl<const D: usize, S: Sweep<D>> Producer for SweepPar<'_, S, D> {
    type Item = [f64; D];
    type IntoIter = std::vec::IntoIter<[f64; D]>;

    fn into_iter(self) -> Self::IntoIter {
        // Rayon folds (below); this is only for adaptors that iterate.
        let mut v = Vec::with_capacity(self.range.len());
        self.sweep.emit(self.range, VecSink(&mut v));
        v.into_iter()
    }

    fn min_len(&self) -> usize {
        self.min_task
    }

    fn split_at(self, index: usize) -> (Self, Self) {
        let mid = self.range.start + index;
        (
            SweepPar {
                sweep: self.sweep,
                range: self.range.start..mid,
                min_task: self.min_task,
            },
            SweepPar {
                sweep: self.sweep,
                range: mid..self.range.end,
                min_task: self.min_task,
            },
        )
    }

    fn fold_with<F: Folder<Self::Item>>(self, folder: F) -> F {
        self.sweep.emit(self.range, FolderSink(folder)).0
    }
}

/// Runs `row(r, dst_row, scratch)` for the rows `rows` of the row-major `dst` (`cols` wide),
/// on all threads when the rectangle of `rows × width` points is large.
fn for_rows<T: Send>(
    dst: &mut [T],
    cols: usize,
    rows: Span,
    width: usize,
    split: Split,
    scratch: &mut Vec<[f64; 3]>,
    row: impl Fn(usize, &mut [T], &mut Vec<[f64; 3]>) + Sync,
) {
    // From half a sweep's threshold (16 384 points by default): a local update below that
    // (a few thousand points, some 100 µs) is faster on one thread when the machine is busy.
    if split.parallel(rows.len.saturating_mul(width).saturating_mul(2)) {
        // The second piece (from row 0) lies before the first.
        let (ra, rb) = rows.pieces();
        let (low, high) = dst.split_at_mut(ra.start * cols);
        let wrapped = low[rb.start * cols..rb.end * cols]
            .par_chunks_mut(cols)
            .enumerate()
            .map(|(i, out)| (rb.start + i, out));
        let first = high[..ra.len() * cols]
            .par_chunks_mut(cols)
            .enumerate()
            .map(|(i, out)| (ra.start + i, out));
        first
            .chain(wrapped)
            .with_min_len((split.min_task / width.max(1) / 8).max(1))
            .for_each_init(Vec::new, |scratch, (r, out)| row(r, out, scratch));
    } else {
        let (ra, rb) = rows.pieces();
        for r in ra.chain(rb) {
            row(r, &mut dst[r * cols..(r + 1) * cols], scratch);
        }
    }
}
