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
//! even without the transpositions it needs (see [`never`]), so there is no SoA path.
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
//! and the one before it ([`net_buffer_points`]).

use std::ops::Range;

use nalgebra::{DMatrix, DVector};
use rayon::iter::plumbing::{
    Consumer, Folder, Producer, ProducerCallback, UnindexedConsumer, bridge,
};
use rayon::prelude::*;

use crate::curve;
use crate::error::SchemeError;
use crate::robust::{self, Robust};
use crate::scheme::{self, Scheme};
use crate::surface::SurfaceScheme;
use crate::weight::WeightValue;
use crate::window::{MAX_NU, Window};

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
// Index spans (possibly wrapping) for local updates.

/// A run of `len` consecutive indices from `start` among `total`, wrapping past the end.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct Span {
    pub start: usize,
    pub len: usize,
    pub total: usize,
}

impl Span {
    /// The single index `i` of `total`.
    pub fn single(i: usize, total: usize) -> Self {
        Span {
            start: i,
            len: 1,
            total,
        }
    }

    /// Every index.
    pub fn full(total: usize) -> Self {
        Span {
            start: 0,
            len: total,
            total,
        }
    }

    /// The span of `len` indices from `start` (taken cyclically), all of them if `len ≥ total`.
    fn cyclic(start: i64, len: usize, total: usize) -> Self {
        if len >= total || total == 0 {
            return Span::full(total);
        }
        Span {
            start: start.rem_euclid(total as i64) as usize,
            len,
            total,
        }
    }

    /// The plain range `range` (clamped to `total`).
    fn plain(range: Range<usize>, total: usize) -> Self {
        let start = range.start.min(total);
        let end = range.end.clamp(start, total);
        Span {
            start,
            len: end - start,
            total,
        }
    }

    /// The span and `by` more indices on each side: cyclically if `closed`, else clamped.
    pub fn widened(&self, by: usize, closed: bool) -> Self {
        if self.len == 0 {
            return *self;
        }
        if closed {
            Span::cyclic(self.start as i64 - by as i64, self.len + 2 * by, self.total)
        } else {
            Span::plain(
                self.start.saturating_sub(by)..self.start + self.len + by,
                self.total,
            )
        }
    }

    /// The one or two plain ranges it covers, in cyclic order (the second starts at 0).
    pub fn pieces(&self) -> (Range<usize>, Range<usize>) {
        let end = self.start + self.len;
        if end <= self.total {
            (self.start..end, 0..0)
        } else {
            (self.start..self.total, 0..end - self.total)
        }
    }
}

// ---------------------------------------------------------------------------------------------
// The layout of one direction.

/// Where the new points of one refinement direction (a curve, or one grid direction) come from.
///
/// New point `k` applies rule class `c` to the window of coarse points `s, …, s + m - 1` (taken
/// cyclically when closed). Inside, `[fast_start, fast_start + b · groups)`, new point
/// `fast_start + b g + α` applies plain rule `α` to window `g`.
#[derive(Clone, Debug)]
pub(crate) struct Axis {
    /// `b`.
    pub arity: usize,
    /// `m`, the window length.
    pub width: usize,
    /// The window's first node.
    first: i64,
    /// Coarse points.
    pub n: usize,
    /// Closed (cyclic).
    pub closed: bool,
    /// New points.
    pub out_len: usize,
    /// The first new point of the interior.
    fast_start: usize,
    /// Interior windows, `n - m + 1`.
    groups: usize,
    /// (window start, class) of the new points before the interior (open only).
    head: Vec<(usize, usize)>,
    /// (window start, class) of the new points after the interior (open only).
    tail: Vec<(usize, usize)>,
    /// `(α, shift)` of each rule class; class `α < b` is plain rule `α`.
    pub classes: Vec<(usize, i64)>,
}

impl Axis {
    /// The layout of `n ≥ m` coarse points.
    pub fn new(window: Window, arity: usize, n: usize, closed: bool) -> Self {
        let m = window.len();
        let first = window.first();
        let mut classes: Vec<(usize, i64)> = (0..arity).map(|a| (a, 0)).collect();
        let groups = n + 1 - m;
        if closed {
            return Axis {
                arity,
                width: m,
                first,
                n,
                closed,
                out_len: arity * n,
                fast_start: arity * (-first) as usize,
                groups,
                head: Vec::new(),
                tail: Vec::new(),
                classes,
            };
        }
        let anchor_lo = -first;
        let anchor_hi = n as i64 - 1 - (first + m as i64 - 1);
        let mut head = Vec::new();
        let mut tail = Vec::new();
        // Only the ends: inside, every `i` has all `b` new points and the plain rules.
        let (lo, hi) = curve::open_layout_range(window, n);
        let ends = (lo..anchor_lo).chain(anchor_hi + 1..=hi);
        for i in ends {
            for alpha in 0..arity {
                if !curve::open_layout_keeps(window, arity, n, i, alpha) {
                    continue;
                }
                let anchor = i.clamp(anchor_lo, anchor_hi);
                let shift = i - anchor;
                let start = (anchor + first) as usize;
                let class = match classes.iter().position(|&c| c == (alpha, shift)) {
                    Some(c) => c,
                    None => {
                        classes.push((alpha, shift));
                        classes.len() - 1
                    }
                };
                if i < anchor_lo {
                    head.push((start, class));
                } else {
                    tail.push((start, class));
                }
            }
        }
        let inner = arity * groups;
        Axis {
            arity,
            width: m,
            first,
            n,
            closed,
            out_len: head.len() + inner + tail.len(),
            fast_start: head.len(),
            groups,
            head,
            tail,
            classes,
        }
    }

    fn fast_end(&self) -> usize {
        self.fast_start + self.arity * self.groups
    }

    /// The window start (possibly out of range when closed) and rule class of new point `k`.
    #[inline]
    pub fn point(&self, k: usize) -> (i64, usize) {
        if self.closed {
            return ((k / self.arity) as i64 + self.first, k % self.arity);
        }
        if k < self.fast_start {
            let (s, c) = self.head[k];
            (s as i64, c)
        } else if k >= self.fast_end() {
            let (s, c) = self.tail[k - self.fast_end()];
            (s as i64, c)
        } else {
            let q = k - self.fast_start;
            ((q / self.arity) as i64, q % self.arity)
        }
    }

    /// The first `k` in `0..out_len` whose window starts at `s` or later (open: the head's
    /// windows all start at 0, the interior's at `0, …, n - m` in turn, the tail's at `n - m`).
    fn first_starting_at(&self, s: i64) -> usize {
        let last = (self.n - self.width) as i64;
        if s <= 0 {
            0
        } else if s > last {
            self.out_len
        } else {
            self.fast_start + self.arity * s as usize
        }
    }

    /// The new points whose window contains a coarse point of `src`.
    pub fn affected(&self, src: Span) -> Span {
        if src.len == 0 {
            return Span {
                start: 0,
                len: 0,
                total: self.out_len,
            };
        }
        let m = self.width as i64;
        if self.closed {
            // Group j reads j + first, …, j + first + m - 1.
            let j0 = src.start as i64 - (self.first + m - 1);
            let groups = src.len + self.width - 1;
            if groups >= self.n {
                return Span::full(self.out_len);
            }
            return Span::cyclic(j0 * self.arity as i64, groups * self.arity, self.out_len);
        }
        let lo = src.start as i64;
        let hi = (src.start + src.len) as i64;
        let k0 = self.first_starting_at(lo - (m - 1));
        let k1 = self.first_starting_at(hi);
        Span::plain(k0..k1, self.out_len)
    }

    /// The coarse points the new points `out` read.
    pub fn sources(&self, out: Span) -> Span {
        if out.len == 0 {
            return Span {
                start: 0,
                len: 0,
                total: self.n,
            };
        }
        if self.closed {
            let g0 = out.start / self.arity;
            let g1 = (out.start + out.len - 1) / self.arity;
            return Span::cyclic(g0 as i64 + self.first, g1 - g0 + self.width, self.n);
        }
        let s0 = self.point(out.start).0 as usize;
        let s1 = self.point(out.start + out.len - 1).0 as usize + self.width;
        Span::plain(s0..s1, self.n)
    }
}

// ---------------------------------------------------------------------------------------------
// Kernels.

/// `Σ_l w_l p_l` with fixed `M`, from `0.0`, `l` ascending.
#[inline(always)]
fn dot<const D: usize, const M: usize>(w: &[f64; M], win: &[[f64; D]; M]) -> [f64; D] {
    let mut acc = [0.0; D];
    for l in 0..M {
        for d in 0..D {
            acc[d] += w[l] * win[l][d];
        }
    }
    acc
}

/// `Σ_l w_l src[start + l]` with indices taken cyclically.
#[inline]
fn wrapped_dot<const D: usize>(src: &[[f64; D]], start: i64, w: &[f64]) -> [f64; D] {
    let n = src.len() as i64;
    let mut acc = [0.0; D];
    for (l, &wl) in w.iter().enumerate() {
        let p = src[(start + l as i64).rem_euclid(n) as usize];
        for d in 0..D {
            acc[d] += wl * p[d];
        }
    }
    acc
}

/// An index no loop reaches, hidden from the optimiser.
///
/// The interior loops end with `if g == never() && …nan… { break }`: an exit that cannot fire
/// but that the compiler cannot rule out, so that it does not vectorise *across* windows (two
/// windows per register, with shuffles and register spills) and vectorises each point's
/// coordinates instead, which is 10–35% faster here (measured with SSE2, `D = 2, 3`,
/// `m = 3…7`, `b = 2, 3`). It changes no arithmetic.
#[inline(always)]
fn never() -> usize {
    std::hint::black_box(usize::MAX)
}

fn groups_fixed<const D: usize, const M: usize, const B: usize>(
    rules: &[[f64; M]; B],
    src: &[[f64; D]],
    out: &mut [[f64; D]],
) {
    let stop = never();
    let (chunks, _) = out.as_chunks_mut::<B>();
    for (g, (chunk, win)) in chunks.iter_mut().zip(src.array_windows::<M>()).enumerate() {
        for (o, r) in chunk.iter_mut().zip(rules) {
            *o = dot(r, win);
        }
        if g == stop && chunk[0][0].is_nan() {
            break;
        }
    }
}

fn groups_width<const D: usize, const M: usize>(
    rules: &[f64],
    b: usize,
    src: &[[f64; D]],
    out: &mut [[f64; D]],
) {
    let (rules, _) = rules.as_chunks::<M>();
    if b == 2
        && let Some(r) = rules.first_chunk::<2>()
    {
        return groups_fixed::<D, M, 2>(r, src, out);
    }
    if b == 3
        && let Some(r) = rules.first_chunk::<3>()
    {
        return groups_fixed::<D, M, 3>(r, src, out);
    }
    let stop = never();
    for (g, (chunk, win)) in out
        .chunks_exact_mut(b)
        .zip(src.array_windows::<M>())
        .enumerate()
    {
        for (o, r) in chunk.iter_mut().zip(rules) {
            *o = dot(r, win);
        }
        if g == stop && chunk[0][0].is_nan() {
            break;
        }
    }
}

/// Window `g` of `src` (`g = 0, 1, …`) makes `out[b g + α]` by rule `α` (`rules[α m + l]`).
fn fill_groups<const D: usize>(
    rules: &[f64],
    b: usize,
    m: usize,
    src: &[[f64; D]],
    out: &mut [[f64; D]],
) {
    macro_rules! widths {
        ($($m:literal)*) => {
            match m {
                $($m => return groups_width::<D, $m>(rules, b, src, out),)*
                _ => {}
            }
        };
    }
    widths!(2 3 4 5 6 7 8 9 10 11 12);
    for (g, chunk) in out.chunks_exact_mut(b).enumerate() {
        let win = &src[g..g + m];
        for (o, r) in chunk.iter_mut().zip(rules.chunks_exact(m)) {
            let mut acc = [0.0; D];
            for (w, p) in r.iter().zip(win) {
                for d in 0..D {
                    acc[d] += w * p[d];
                }
            }
            *o = acc;
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Curve plans.

/// The robust per-window problem of one rule class.
#[derive(Clone, Debug)]
struct RobustProblem {
    design: DMatrix<f64>,
    kernel: Vec<WeightValue>,
    eval: DVector<f64>,
}

#[derive(Clone, Debug)]
struct RobustPlan {
    mode: Robust,
    problems: Vec<RobustProblem>,
    stats: std::sync::Arc<robust::RobustStats>,
}

/// One refinement step of a curve (or one direction of a grid) of `n` points.
#[derive(Clone, Debug)]
pub(crate) struct CurvePlan {
    pub axis: Axis,
    /// Rule class `c` is `weights[c m..(c + 1) m]`.
    weights: Vec<f64>,
    robust: Option<RobustPlan>,
}

impl CurvePlan {
    /// The plan of level `level` for `n` points (`n ≥ m`, checked by the caller).
    pub fn new(
        scheme: &Scheme,
        level: u32,
        n: usize,
        closed: bool,
        robust: Robust,
    ) -> Result<Self, SchemeError> {
        let window = scheme.window();
        let rules = scheme.rules(level)?;
        let axis = Axis::new(window, scheme.arity(), n, closed);
        let mut weights = Vec::with_capacity(axis.classes.len() * window.len());
        for &(alpha, shift) in &axis.classes {
            if shift == 0 {
                weights.extend_from_slice(&rules.rules[alpha].weights);
            } else {
                weights.extend_from_slice(&scheme.shifted_rule(level, alpha, shift)?.weights);
            }
        }
        let robust = if robust == Robust::None {
            None
        } else {
            let params = scheme.params();
            let problems = axis
                .classes
                .iter()
                .map(|&(alpha, shift)| {
                    let x = window.offset(params.arity, alpha) + shift as f64;
                    let (design, kernel, eval) =
                        scheme::curve_fit_problem(params, &params.basis, &window, x, rules.level);
                    RobustProblem {
                        design,
                        kernel,
                        eval,
                    }
                })
                .collect();
            Some(RobustPlan {
                mode: robust,
                problems,
                stats: scheme.robust_stats(),
            })
        };
        Ok(CurvePlan {
            axis,
            weights,
            robust,
        })
    }

    /// The step refits robustly (non-linear).
    pub fn is_robust(&self) -> bool {
        self.robust.is_some()
    }

    /// The new points.
    pub fn out_len(&self) -> usize {
        self.axis.out_len
    }

    #[inline]
    fn rule(&self, class: usize) -> &[f64] {
        let m = self.axis.width;
        &self.weights[class * m..(class + 1) * m]
    }

    /// New points `k0, k0 + 1, …` into `out` (linear plans only).
    pub fn fill<const D: usize>(&self, src: &[[f64; D]], k0: usize, out: &mut [[f64; D]]) {
        let ax = &self.axis;
        let (b, m) = (ax.arity, ax.width);
        let (fs, fe) = (ax.fast_start, ax.fast_end());
        let k1 = k0 + out.len();
        let mut k = k0;
        while k < k1 {
            if k >= fs && k < fe && (k - fs).is_multiple_of(b) && k + b <= k1 {
                let g = (k - fs) / b;
                let groups = (k1.min(fe) - k) / b;
                fill_groups(
                    &self.weights[..b * m],
                    b,
                    m,
                    &src[g..g + groups + m - 1],
                    &mut out[k - k0..k - k0 + groups * b],
                );
                k += groups * b;
            } else {
                let (s, c) = ax.point(k);
                out[k - k0] = wrapped_dot(src, s, self.rule(c));
                k += 1;
            }
        }
    }

    /// New points `k0, k0 + 1, …` into `out` from a window of the coarse points: `src[i]` is
    /// coarse point `src_start + i`, and must cover the windows of those new points (linear
    /// plans only).
    ///
    /// Closed plans count *unwrapped*: new point `k` (any integer) reads the window from
    /// `⌊k / b⌋ + first` and coarse point `j` stands for `j mod n`, so no window wraps inside a
    /// window buffer. Open plans use plain indices.
    pub fn fill_window<const D: usize>(
        &self,
        src: &[[f64; D]],
        src_start: i64,
        k0: i64,
        out: &mut [[f64; D]],
    ) {
        let ax = &self.axis;
        let (b, m) = (ax.arity as i64, ax.width);
        let k1 = k0 + out.len() as i64;
        let rules = &self.weights[..ax.arity * m];
        let mut k = k0;
        if ax.closed {
            while k < k1 {
                let g = k.div_euclid(b);
                let s = (g + ax.first - src_start) as usize;
                if k.rem_euclid(b) == 0 && k + b <= k1 {
                    let groups = ((k1 - k) / b) as usize;
                    let at = (k - k0) as usize;
                    fill_groups(
                        rules,
                        ax.arity,
                        m,
                        &src[s..s + groups + m - 1],
                        &mut out[at..at + groups * ax.arity],
                    );
                    k += groups as i64 * b;
                } else {
                    let c = k.rem_euclid(b) as usize;
                    out[(k - k0) as usize] = wrapped_dot(&src[s..s + m], 0, self.rule(c));
                    k += 1;
                }
            }
            return;
        }
        let (fs, fe) = (ax.fast_start as i64, ax.fast_end() as i64);
        while k < k1 {
            if k >= fs && k < fe && (k - fs) % b == 0 && k + b <= k1 {
                let g = (k - fs) / b;
                let groups = ((k1.min(fe) - k) / b) as usize;
                let s = (g - src_start) as usize;
                let at = (k - k0) as usize;
                fill_groups(
                    rules,
                    ax.arity,
                    m,
                    &src[s..s + groups + m - 1],
                    &mut out[at..at + groups * ax.arity],
                );
                k += groups as i64 * b;
            } else {
                let (start, c) = ax.point(k as usize);
                let s = (start - src_start) as usize;
                out[(k - k0) as usize] = wrapped_dot(&src[s..s + m], 0, self.rule(c));
                k += 1;
            }
        }
    }

    /// The coarse points (as [`CurvePlan::fill_window`] counts them) that new points `k0..k1`
    /// read, `k0 < k1`.
    fn window_sources(&self, k0: i64, k1: i64) -> (i64, i64) {
        let ax = &self.axis;
        if ax.closed {
            let b = ax.arity as i64;
            (
                k0.div_euclid(b) + ax.first,
                (k1 - 1).div_euclid(b) + ax.first + ax.width as i64,
            )
        } else {
            (
                ax.point(k0 as usize).0,
                ax.point(k1 as usize - 1).0 + ax.width as i64,
            )
        }
    }

    /// New point `k`, by the robust fit where the plan has one.
    fn value<const D: usize>(&self, src: &[[f64; D]], k: usize) -> Result<[f64; D], SchemeError> {
        let (s, c) = self.axis.point(k);
        let Some(rp) = &self.robust else {
            return Ok(wrapped_dot(src, s, self.rule(c)));
        };
        let m = self.axis.width;
        let mut gathered = [[0.0; D]; MAX_WINDOW];
        let n = src.len() as i64;
        let win: &[[f64; D]] = if s >= 0 && s + m as i64 <= n {
            &src[s as usize..s as usize + m]
        } else {
            for (l, g) in gathered[..m].iter_mut().enumerate() {
                *g = src[(s + l as i64).rem_euclid(n) as usize];
            }
            &gathered[..m]
        };
        let p = &rp.problems[c];
        let r = robust::robust_value(rp.mode, &p.design, &p.kernel, &p.eval, self.rule(c), win);
        rp.stats.record(r.fell_back);
        Ok(r.value)
    }

    /// New points `k0, k0 + 1, …` into `out`, robust or not.
    pub fn fill_checked<const D: usize>(
        &self,
        src: &[[f64; D]],
        k0: usize,
        out: &mut [[f64; D]],
    ) -> Result<(), SchemeError> {
        if self.robust.is_none() {
            self.fill(src, k0, out);
            return Ok(());
        }
        for (i, o) in out.iter_mut().enumerate() {
            *o = self.value(src, k0 + i)?;
        }
        Ok(())
    }

    /// The whole step: `out` is cleared and gets [`CurvePlan::out_len`] points.
    pub fn run<const D: usize>(
        &self,
        src: &[[f64; D]],
        out: &mut Vec<[f64; D]>,
        split: Split,
    ) -> Result<(), SchemeError> {
        if self.robust.is_none() {
            run(&CurveSweep { plan: self, src }, out, split);
            return Ok(());
        }
        out.clear();
        let len = self.out_len();
        out.reserve_exact(len);
        // A robust fit costs microseconds per point: split far earlier, collect in order and
        // report the first failure in output order, as the serial loop would.
        if split.parallel(len.saturating_mul(64)) {
            let mut values = Vec::new();
            (0..len)
                .into_par_iter()
                .with_min_len((split.min_task / 64).max(1))
                .map(|k| self.value(src, k))
                .collect_into_vec(&mut values);
            for v in values {
                out.push(v?);
            }
        } else {
            for k in 0..len {
                out.push(self.value(src, k)?);
            }
        }
        Ok(())
    }
}

// ---------------------------------------------------------------------------------------------
// Grid plans.

/// Tensor-product step: one curve plan per direction.
#[derive(Clone, Debug)]
pub(crate) struct TensorPlan {
    u: CurvePlan,
    v: CurvePlan,
}

/// Total-degree step: the per-direction layouts and the `m × m` rule of every class pair.
#[derive(Clone, Debug)]
pub(crate) struct TotalPlan {
    u: Axis,
    v: Axis,
    /// The rule of classes `(cu, cv)` is `weights[(cu nv + cv) m²..][..m²]`, `nv` the v classes.
    weights: Vec<f64>,
}

/// One refinement step of a `rows × cols` control net.
#[derive(Clone, Debug)]
pub(crate) enum NetPlan {
    Tensor(TensorPlan),
    Total(TotalPlan),
}

/// Windows up to this long gather their rows on the stack.
const SMALL_WINDOW: usize = 12;

/// Calls `f` with the `m` rows of `src` (row-major, `cols` wide) of the window from row
/// `start` (cyclically), each restricted to the columns `span`.
fn with_window_rows<'a, T: 'a, R>(
    src: &'a [T],
    cols: usize,
    start: i64,
    m: usize,
    span: Range<usize>,
    f: impl FnOnce(&[&'a [T]]) -> R,
) -> R {
    let n = (src.len() / cols) as i64;
    let row = |i: usize| {
        let ri = (start + i as i64).rem_euclid(n) as usize;
        &src[ri * cols + span.start..ri * cols + span.end]
    };
    if m <= SMALL_WINDOW {
        let mut rows = [&src[..0]; SMALL_WINDOW];
        for (i, r) in rows[..m].iter_mut().enumerate() {
            *r = row(i);
        }
        f(&rows[..m])
    } else {
        let rows: Vec<&[T]> = (0..m).map(row).collect();
        f(&rows)
    }
}

fn axpy_rows_fixed<const M: usize>(w: &[f64], rows: &[&[f64]], out: &mut [f64]) {
    let len = out.len();
    let w: [f64; M] = std::array::from_fn(|l| w[l]);
    let rows: [&[f64]; M] = std::array::from_fn(|l| &rows[l][..len]);
    for (c, o) in out.iter_mut().enumerate() {
        let mut acc = 0.0;
        for l in 0..M {
            acc += w[l] * rows[l][c];
        }
        *o = acc;
    }
}

/// `out[c] = Σ_l w_l rows[l][c]` (each sum from `0.0`, `l` ascending).
fn axpy_rows(w: &[f64], rows: &[&[f64]], out: &mut [f64]) {
    macro_rules! widths {
        ($($m:literal)*) => {
            match w.len() {
                $($m => return axpy_rows_fixed::<$m>(w, rows, out),)*
                _ => {}
            }
        };
    }
    widths!(2 3 4 5 6 7 8 9 10 11 12);
    out.fill(0.0);
    for (wl, row) in w.iter().zip(rows) {
        for (o, x) in out.iter_mut().zip(*row) {
            *o += wl * x;
        }
    }
}

impl TensorPlan {
    /// Row `r` of the step along `u` (a temporary row, `cols` of the coarse net wide),
    /// restricted to the coarse columns `cols`.
    fn u_row(
        &self,
        src: &[[f64; 3]],
        src_cols: usize,
        r: usize,
        cols: Range<usize>,
        temp: &mut [[f64; 3]],
    ) {
        if cols.is_empty() {
            return;
        }
        let (s, c) = self.u.axis.point(r);
        let m = self.u.axis.width;
        let out = temp[cols.clone()].as_flattened_mut();
        // Rows as flat `f64`, so the loop runs over all coordinates at once.
        let flat = src.as_flattened();
        let span = 3 * cols.start..3 * cols.end;
        with_window_rows(flat, 3 * src_cols, s, m, span, |rows| {
            axpy_rows(self.u.rule(c), rows, out);
        });
    }
}

impl TotalPlan {
    fn new(
        scheme: &SurfaceScheme,
        level: u32,
        rows: usize,
        cols: usize,
        wrap_u: bool,
        wrap_v: bool,
    ) -> Result<Self, SchemeError> {
        let window = scheme.window();
        let b = scheme.params().curve.arity;
        let u = Axis::new(window, b, rows, wrap_u);
        let v = Axis::new(window, b, cols, wrap_v);
        let m2 = window.len() * window.len();
        let mut weights = Vec::with_capacity(u.classes.len() * v.classes.len() * m2);
        for &(alpha, sx) in &u.classes {
            for &(beta, sy) in &v.classes {
                weights.extend_from_slice(&scheme.total_rule(level, alpha, sx, beta, sy)?.weights);
            }
        }
        Ok(TotalPlan { u, v, weights })
    }

    /// New points `c0, c0 + 1, …` of new row `r` into `out`.
    fn fill_row(
        &self,
        src: &[[f64; 3]],
        src_cols: usize,
        r: usize,
        c0: usize,
        out: &mut [[f64; 3]],
    ) {
        if out.is_empty() {
            return;
        }
        let m = self.u.width;
        let (su, cu) = self.u.point(r);
        with_window_rows(src, src_cols, su, m, 0..src_cols, |rows| {
            self.fill_row_from(rows, src_cols, cu, c0, out);
        });
    }

    /// [`TotalPlan::fill_row`] from the window rows `rows` of rule class `cu` along `u`.
    fn fill_row_from(
        &self,
        rows: &[&[[f64; 3]]],
        src_cols: usize,
        cu: usize,
        c0: usize,
        out: &mut [[f64; 3]],
    ) {
        let m = self.u.width;
        let m2 = m * m;
        let b = self.v.arity;
        let nv = self.v.classes.len();
        let (fs, fe) = (self.v.fast_start, self.v.fast_end());
        let inner = &self.weights[cu * nv * m2..(cu * nv + b) * m2];
        let c1 = c0 + out.len();
        let mut k = c0;
        while k < c1 {
            if k >= fs && k < fe && (k - fs).is_multiple_of(b) && k + b <= c1 {
                let g = (k - fs) / b;
                let groups = (c1.min(fe) - k) / b;
                total_groups(inner, b, m, rows, g, &mut out[k - c0..k - c0 + groups * b]);
                k += groups * b;
            } else {
                let (sv, cv) = self.v.point(k);
                let w = &self.weights[(cu * nv + cv) * m2..][..m2];
                let n = src_cols as i64;
                let mut acc = [0.0; 3];
                for (i, row) in rows.iter().enumerate() {
                    for j in 0..m {
                        let p = row[(sv + j as i64).rem_euclid(n) as usize];
                        let wij = w[i * m + j];
                        acc[0] += wij * p[0];
                        acc[1] += wij * p[1];
                        acc[2] += wij * p[2];
                    }
                }
                out[k - c0] = acc;
                k += 1;
            }
        }
    }
}

fn total_groups_fixed<const M: usize>(
    rules: &[f64],
    b: usize,
    rows: &[&[[f64; 3]]],
    g0: usize,
    out: &mut [[f64; 3]],
) {
    let groups = out.len() / b;
    let rows: [&[[f64; 3]]; M] = std::array::from_fn(|i| &rows[i][g0..g0 + groups + M - 1]);
    let (w, _) = rules.as_chunks::<M>();
    for (q, chunk) in out.chunks_exact_mut(b).enumerate() {
        for (beta, o) in chunk.iter_mut().enumerate() {
            let w = &w[beta * M..(beta + 1) * M];
            let mut acc = [0.0; 3];
            for i in 0..M {
                let row = &rows[i][q..q + M];
                for j in 0..M {
                    acc[0] += w[i][j] * row[j][0];
                    acc[1] += w[i][j] * row[j][1];
                    acc[2] += w[i][j] * row[j][2];
                }
            }
            *o = acc;
        }
    }
}

/// Window columns `g0, g0 + 1, …` of the window rows `rows`, `b` new points each.
fn total_groups(
    rules: &[f64],
    b: usize,
    m: usize,
    rows: &[&[[f64; 3]]],
    g0: usize,
    out: &mut [[f64; 3]],
) {
    macro_rules! widths {
        ($($m:literal)*) => {
            match m {
                $($m => return total_groups_fixed::<$m>(rules, b, rows, g0, out),)*
                _ => {}
            }
        };
    }
    widths!(2 3 4 5 6 7 8 9 10 11);
    let m2 = m * m;
    for (q, chunk) in out.chunks_exact_mut(b).enumerate() {
        let g = g0 + q;
        for (beta, o) in chunk.iter_mut().enumerate() {
            let w = &rules[beta * m2..(beta + 1) * m2];
            let mut acc = [0.0; 3];
            for (i, row) in rows.iter().enumerate() {
                for j in 0..m {
                    let p = row[g + j];
                    let wij = w[i * m + j];
                    acc[0] += wij * p[0];
                    acc[1] += wij * p[1];
                    acc[2] += wij * p[2];
                }
            }
            *o = acc;
        }
    }
}

impl NetPlan {
    /// The plan of level `level` for a `rows × cols` net (both `≥ m`, checked by the caller).
    pub fn new(
        scheme: &SurfaceScheme,
        level: u32,
        rows: usize,
        cols: usize,
        wrap_u: bool,
        wrap_v: bool,
    ) -> Result<Self, SchemeError> {
        match scheme.params().fit {
            crate::surface::SurfaceFit::Tensor => {
                let curve = scheme.curve_scheme();
                Ok(NetPlan::Tensor(TensorPlan {
                    u: CurvePlan::new(curve, level, rows, wrap_u, Robust::None)?,
                    v: CurvePlan::new(curve, level, cols, wrap_v, Robust::None)?,
                }))
            }
            crate::surface::SurfaceFit::Total => Ok(NetPlan::Total(TotalPlan::new(
                scheme, level, rows, cols, wrap_u, wrap_v,
            )?)),
        }
    }

    /// The two directions' layouts.
    pub fn axes(&self) -> (&Axis, &Axis) {
        match self {
            NetPlan::Tensor(t) => (&t.u.axis, &t.v.axis),
            NetPlan::Total(t) => (&t.u, &t.v),
        }
    }

    /// The refined net's `(rows, cols)`.
    pub fn out_dims(&self) -> (usize, usize) {
        let (u, v) = self.axes();
        (u.out_len, v.out_len)
    }

    /// The whole step: `out` is cleared and gets `rows · cols` points.
    pub fn run(&self, src: &[[f64; 3]], out: &mut Vec<[f64; 3]>, split: Split) {
        run(&NetSweep { plan: self, src }, out, split);
    }

    /// Recomputes the new points `rows × cols` of `dst` from `src`.
    pub fn fill_rect(
        &self,
        src: &[[f64; 3]],
        dst: &mut [[f64; 3]],
        rows: Span,
        cols: Span,
        temp: &mut Vec<[f64; 3]>,
        split: Split,
    ) {
        let (_, v) = self.axes();
        let (src_cols, out_cols) = (v.n, v.out_len);
        let (ca, cb) = cols.pieces();
        let sources = v.sources(cols).pieces();
        let row = |r: usize, out: &mut [[f64; 3]], temp: &mut Vec<[f64; 3]>| match self {
            NetPlan::Tensor(t) => {
                temp.resize(src_cols, [0.0; 3]);
                t.u_row(src, src_cols, r, sources.0.clone(), temp);
                t.u_row(src, src_cols, r, sources.1.clone(), temp);
                for piece in [ca.clone(), cb.clone()] {
                    t.v.fill(temp, piece.start, &mut out[piece]);
                }
            }
            NetPlan::Total(t) => {
                for piece in [ca.clone(), cb.clone()] {
                    t.fill_row(src, src_cols, r, piece.start, &mut out[piece]);
                }
            }
        };
        for_rows(dst, out_cols, rows, cols.len, split, temp, row);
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
    out.clear();
    let len = sweep.len();
    out.reserve_exact(len);
    if split.parallel(len) {
        out.par_extend(SweepPar {
            sweep,
            range: 0..len,
            min_task: split.min_task.max(1),
        });
    } else {
        sweep.emit(0..len, VecSink(out));
    }
}

struct CurveSweep<'a, const D: usize> {
    plan: &'a CurvePlan,
    src: &'a [[f64; D]],
}

impl<const D: usize> Sweep<D> for CurveSweep<'_, D> {
    fn len(&self) -> usize {
        self.plan.out_len()
    }

    fn emit<S: PointSink<D>>(&self, range: Range<usize>, mut sink: S) -> S {
        let mut buf = [[0.0; D]; CHUNK];
        let mut k = range.start;
        while k < range.end {
            let n = (range.end - k).min(CHUNK);
            self.plan.fill(self.src, k, &mut buf[..n]);
            sink = sink.take(&buf[..n]);
            k += n;
        }
        sink
    }
}

/// Final points computed at a time by one thread of a chained curve refinement.
pub const CHAIN_CHUNK: usize = 4096;

/// Several linear curve steps in one pass: each run of final points is computed from the
/// windows of coarser points it needs, level by level, in small buffers that stay in cache, so
/// the intermediate levels are never written out (a few points at the edges of each run are
/// computed twice, by the same operations).
struct ChainSweep<'a, const D: usize> {
    /// Steps from `input` to the final level, in order.
    plans: &'a [CurvePlan],
    input: &'a [[f64; D]],
}

impl<const D: usize> Sweep<D> for ChainSweep<'_, D> {
    fn len(&self) -> usize {
        self.plans
            .last()
            .map_or(self.input.len(), CurvePlan::out_len)
    }

    fn emit<S: PointSink<D>>(&self, range: Range<usize>, mut sink: S) -> S {
        let steps = self.plans.len();
        let closed = self.plans.first().is_some_and(|p| p.axis.closed);
        let n0 = self.input.len() as i64;
        // spans[j]: the points of level j needed (level 0: the input).
        let mut spans = vec![(0i64, 0i64); steps + 1];
        let mut bufs: Vec<Vec<[f64; D]>> = vec![Vec::new(); steps];
        let mut out = vec![[0.0; D]; CHAIN_CHUNK.min(range.len())];
        let mut k = range.start;
        while k < range.end {
            let n = (range.end - k).min(CHAIN_CHUNK);
            spans[steps] = (k as i64, (k + n) as i64);
            for j in (0..steps).rev() {
                spans[j] = self.plans[j].window_sources(spans[j + 1].0, spans[j + 1].1);
            }
            // The input's window: in place, or gathered cyclically.
            let (s0, e0) = spans[0];
            let gathered = closed && (s0 < 0 || e0 > n0);
            if gathered {
                bufs[0].clear();
                bufs[0].extend((s0..e0).map(|u| self.input[u.rem_euclid(n0) as usize]));
            }
            for j in 1..steps {
                let (lower, upper) = bufs.split_at_mut(j);
                let src: &[[f64; D]] = if j == 1 && !gathered {
                    &self.input[s0 as usize..e0 as usize]
                } else {
                    &lower[j - 1]
                };
                let dst = &mut upper[0];
                let (a, z) = spans[j];
                dst.resize((z - a) as usize, [0.0; D]);
                self.plans[j - 1].fill_window(src, spans[j - 1].0, a, dst);
            }
            let src: &[[f64; D]] = if steps == 1 && !gathered {
                &self.input[s0 as usize..e0 as usize]
            } else {
                &bufs[steps - 1]
            };
            let chunk = &mut out[..n];
            self.plans[steps - 1].fill_window(src, spans[steps - 1].0, k as i64, chunk);
            sink = sink.take(chunk);
            k += n;
        }
        sink
    }
}

/// Runs the linear steps `plans` from `input` in one pass into `out` (cleared), without
/// keeping the intermediate levels.
pub(crate) fn run_chain<const D: usize>(
    plans: &[CurvePlan],
    input: &[[f64; D]],
    out: &mut Vec<[f64; D]>,
    split: Split,
) {
    debug_assert!(plans.iter().all(|p| p.robust.is_none()));
    if plans.is_empty() {
        out.clear();
        out.extend_from_slice(input);
        return;
    }
    run(&ChainSweep { plans, input }, out, split);
}

struct NetSweep<'a> {
    plan: &'a NetPlan,
    src: &'a [[f64; 3]],
}

impl Sweep<3> for NetSweep<'_> {
    fn len(&self) -> usize {
        let (r, c) = self.plan.out_dims();
        r * c
    }

    fn emit<S: PointSink<3>>(&self, range: Range<usize>, mut sink: S) -> S {
        let (u, v) = self.plan.axes();
        let _ = u;
        let (src_cols, out_cols) = (v.n, v.out_len);
        let mut buf = vec![[0.0; 3]; out_cols.min(range.len())];
        let mut temp = match self.plan {
            NetPlan::Tensor(_) => vec![[0.0; 3]; src_cols],
            NetPlan::Total(_) => Vec::new(),
        };
        let mut k = range.start;
        while k < range.end {
            let (r, c0) = (k / out_cols, k % out_cols);
            let c1 = out_cols.min(c0 + range.end - k);
            let out = &mut buf[..c1 - c0];
            match self.plan {
                NetPlan::Tensor(t) => {
                    t.u_row(self.src, src_cols, r, 0..src_cols, &mut temp);
                    t.v.fill(&temp, c0, out);
                }
                NetPlan::Total(t) => t.fill_row(self.src, src_cols, r, c0, out),
            }
            sink = sink.take(out);
            k += c1 - c0;
        }
        sink
    }
}

/// The unit normals of a grid, as a sweep (see [`crate::surface::grid_normals`]).
pub(crate) struct NormalSweep<'a> {
    pub rows: usize,
    pub cols: usize,
    pub points: &'a [[f64; 3]],
    pub wrap_u: bool,
    pub wrap_v: bool,
}

impl NormalSweep<'_> {
    /// Normals of the whole grid.
    pub fn run(&self, out: &mut Vec<[f64; 3]>, split: Split) {
        run(self, out, split);
    }

    /// Normals `rows × cols` into `normals`.
    pub fn fill_rect(&self, normals: &mut [[f64; 3]], rows: Span, cols: Span, split: Split) {
        let (ca, cb) = cols.pieces();
        let row = |r: usize, out: &mut [[f64; 3]], _: &mut Vec<[f64; 3]>| {
            for piece in [ca.clone(), cb.clone()] {
                if !piece.is_empty() {
                    self.row(r, piece.start, &mut out[piece]);
                }
            }
        };
        for_rows(
            normals,
            self.cols,
            rows,
            cols.len,
            split,
            &mut Vec::new(),
            row,
        );
    }

    /// Normals of row `r` from column `c0` into `out`.
    fn row(&self, r: usize, c0: usize, out: &mut [[f64; 3]]) {
        crate::surface::normals_row(
            self.rows,
            self.cols,
            self.points,
            (self.wrap_u, self.wrap_v),
            r,
            c0,
            out,
        );
    }
}

impl Sweep<3> for NormalSweep<'_> {
    fn len(&self) -> usize {
        self.rows * self.cols
    }

    fn emit<S: PointSink<3>>(&self, range: Range<usize>, mut sink: S) -> S {
        let mut buf = [[0.0; 3]; CHUNK];
        let mut k = range.start;
        while k < range.end {
            // Up to the end of the row, a chunk at most.
            let (r, c) = (k / self.cols, k % self.cols);
            let n = (range.end - k).min(CHUNK).min(self.cols - c);
            self.row(r, c, &mut buf[..n]);
            sink = sink.take(&buf[..n]);
            k += n;
        }
        sink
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

// ---------------------------------------------------------------------------------------------
// Buffer sizes.

/// The points a (linear) curve refinement ([`crate::curve::refine_curve`]) holds at once: the
/// final polygon, plus the buffers of each of `threads` threads computing it (one run of final
/// points and the coarser points it needs at every level; see [`CHAIN_CHUNK`]). Robust levels,
/// which are computed one at a time, are not included.
pub fn curve_buffer_points(
    window: Window,
    arity: usize,
    n: usize,
    closed: bool,
    levels: u32,
    threads: usize,
) -> u128 {
    let last = curve::refined_len(window, arity, n, closed, levels);
    let m = window.len() as u128;
    let mut per_thread = 0u128;
    if levels > 0 {
        // The run of final points, and at level L - j about CHAIN_CHUNK / b^j + 2 m points.
        per_thread = CHAIN_CHUNK as u128;
        let mut span = CHAIN_CHUNK as u128;
        for _ in 1..levels {
            span = span / arity as u128 + 2 * m;
            per_thread += span;
        }
        if closed {
            per_thread += span / arity as u128 + 2 * m;
        }
    }
    last.saturating_add(per_thread.saturating_mul(threads as u128))
}

/// The points of the buffers a net refinement ([`crate::surface::refine_net`]) holds at once:
/// the final grid's and the one before it (`levels ≥ 2`), plus the normals of
/// [`crate::surface::refine_surface`] when `normals` (which are made after the level before
/// has been freed, so only the larger of the two counts).
pub fn net_buffer_points(
    window: Window,
    arity: usize,
    rows: usize,
    cols: usize,
    wrap: (bool, bool),
    levels: u32,
    normals: bool,
) -> u128 {
    let grid = |l: u32| {
        curve::refined_len(window, arity, rows, wrap.0, l)
            .saturating_mul(curve::refined_len(window, arity, cols, wrap.1, l))
    };
    let last = grid(levels);
    let before = if levels >= 2 { grid(levels - 1) } else { 0 };
    let sweep = last.saturating_add(before);
    if normals {
        sweep.max(last.saturating_mul(2))
    } else {
        sweep
    }
}

#[cfg(test)]
pub(crate) mod reference {
    //! The plain per-point loops the sweeps replaced, kept as the reference they must match bit
    //! for bit.

    use super::*;
    use crate::curve::open_layout_points;
    use crate::surface::{Net, axis_layout};

    fn apply_rule<const D: usize>(rule: &[f64], window: &[[f64; D]]) -> [f64; D] {
        let mut out = [0.0; D];
        for (w, p) in rule.iter().zip(window) {
            for d in 0..D {
                out[d] += w * p[d];
            }
        }
        out
    }

    /// One curve step, point by point.
    pub fn curve_step<const D: usize>(
        scheme: &Scheme,
        level: u32,
        points: &[[f64; D]],
        closed: bool,
        robust: Robust,
    ) -> Result<Vec<[f64; D]>, SchemeError> {
        let window = scheme.window();
        let rules = scheme.rules(level)?;
        let b = scheme.arity();
        let n = points.len();
        let first = window.first();
        let m = window.len();
        let mut out = Vec::new();
        let value = |rule: &[f64], alpha: usize, shift: i64, win: &[[f64; D]]| {
            if robust == Robust::None {
                return Ok(apply_rule(rule, win));
            }
            let params = scheme.params();
            let x = window.offset(params.arity, alpha) + shift as f64;
            let (design, kernel, eval) =
                scheme::curve_fit_problem(params, &params.basis, &window, x, rules.level);
            Ok(robust::robust_value(robust, &design, &kernel, &eval, rule, win).value)
        };
        if closed {
            let mut gathered = vec![[0.0; D]; m];
            for i in 0..n as i64 {
                for (l, g) in gathered.iter_mut().enumerate() {
                    *g = points[(i + first + l as i64).rem_euclid(n as i64) as usize];
                }
                for (alpha, rule) in rules.rules.iter().enumerate() {
                    out.push(value(&rule.weights, alpha, 0, &gathered)?);
                }
            }
            return Ok(out);
        }
        let anchor_lo = -first;
        let anchor_hi = n as i64 - 1 - (first + m as i64 - 1);
        for (i, alpha) in open_layout_points(window, b, n) {
            let anchor = i.clamp(anchor_lo, anchor_hi);
            let shift = i - anchor;
            let start = (anchor + first) as usize;
            let win = &points[start..start + m];
            let rule = scheme.shifted_rule(level, alpha, shift)?;
            out.push(value(&rule.weights, alpha, shift, win)?);
        }
        Ok(out)
    }

    /// Grid normals, point by point (the loop `grid_normals` had).
    pub fn normals(
        rows: usize,
        cols: usize,
        p: &[[f64; 3]],
        wrap_u: bool,
        wrap_v: bool,
    ) -> Vec<[f64; 3]> {
        let sub = |a: [f64; 3], b: [f64; 3]| [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
        let cross = |a: [f64; 3], b: [f64; 3]| {
            [
                a[1] * b[2] - a[2] * b[1],
                a[2] * b[0] - a[0] * b[2],
                a[0] * b[1] - a[1] * b[0],
            ]
        };
        let normalized = |v: [f64; 3]| {
            let l = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
            (l > 1e-300 && l.is_finite()).then(|| [v[0] / l, v[1] / l, v[2] / l])
        };
        let at = |r: usize, c: usize| p[r * cols + c];
        let neighbours = |i: usize, n: usize, wrap: bool| -> (usize, usize) {
            if n < 2 {
                (i, i)
            } else if wrap {
                ((i + n - 1) % n, (i + 1) % n)
            } else {
                (i.saturating_sub(1), (i + 1).min(n - 1))
            }
        };
        let mut normals = Vec::with_capacity(p.len());
        for r in 0..rows {
            let (r0, r1) = neighbours(r, rows, wrap_u);
            for c in 0..cols {
                let (c0, c1) = neighbours(c, cols, wrap_v);
                let du = sub(at(r1, c), at(r0, c));
                let dv = sub(at(r, c1), at(r, c0));
                let n = normalized(cross(du, dv))
                    .or_else(|| {
                        normalized(cross(sub(at(r1, c1), at(r, c)), sub(at(r, c1), at(r1, c))))
                    })
                    .unwrap_or([0.0, 0.0, 1.0]);
                normals.push(n);
            }
        }
        normals
    }

    /// One net step, as the separable column-then-row passes or the per-point bivariate sum.
    pub fn net_step(scheme: &SurfaceScheme, level: u32, net: &Net) -> Result<Net, SchemeError> {
        match scheme.params().fit {
            crate::surface::SurfaceFit::Tensor => {
                let curve = scheme.curve_scheme();
                let mut cols_refined = Vec::new();
                for c in 0..net.cols {
                    let column: Vec<[f64; 3]> = (0..net.rows).map(|r| net.at(r, c)).collect();
                    cols_refined.push(curve_step(curve, level, &column, net.wrap_u, Robust::None)?);
                }
                let new_rows = cols_refined[0].len();
                let mut points = Vec::new();
                for r in 0..new_rows {
                    let row: Vec<[f64; 3]> = cols_refined.iter().map(|col| col[r]).collect();
                    points.extend(curve_step(curve, level, &row, net.wrap_v, Robust::None)?);
                }
                let new_cols = points.len() / new_rows;
                Ok(Net {
                    rows: new_rows,
                    cols: new_cols,
                    points,
                    wrap_u: net.wrap_u,
                    wrap_v: net.wrap_v,
                })
            }
            crate::surface::SurfaceFit::Total => {
                let window = scheme.window();
                let b = scheme.params().curve.arity;
                let m = window.len();
                let u_axis = axis_layout(window, b, net.rows, net.wrap_u);
                let v_axis = axis_layout(window, b, net.cols, net.wrap_v);
                let wrap = |i: i64, n: usize| i.rem_euclid(n as i64) as usize;
                let mut points = Vec::new();
                for pu in &u_axis {
                    for pv in &v_axis {
                        let rule =
                            scheme.total_rule(level, pu.alpha, pu.shift, pv.alpha, pv.shift)?;
                        let mut acc = [0.0; 3];
                        for i in 0..m {
                            let r = wrap(pu.start + i as i64, net.rows);
                            for j in 0..m {
                                let c = wrap(pv.start + j as i64, net.cols);
                                let w = rule.weights[i * m + j];
                                let p = net.points[r * net.cols + c];
                                acc[0] += w * p[0];
                                acc[1] += w * p[1];
                                acc[2] += w * p[2];
                            }
                        }
                        points.push(acc);
                    }
                }
                Ok(Net {
                    rows: u_axis.len(),
                    cols: v_axis.len(),
                    points,
                    wrap_u: net.wrap_u,
                    wrap_v: net.wrap_v,
                })
            }
        }
    }
}

#[cfg(test)]
pub(crate) mod testing {
    //! A small deterministic generator of test data.

    use crate::samples::SplitMix64;

    /// Random test data from the crate's reproducible generator.
    pub struct Rng(SplitMix64);

    impl Rng {
        /// A generator from a seed.
        pub fn new(seed: u64) -> Self {
            Rng(SplitMix64::new(seed))
        }

        /// Uniform in `[-1, 1)`.
        pub fn signed(&mut self) -> f64 {
            2.0 * self.0.uniform() - 1.0
        }

        /// Uniform in `0..n`.
        pub fn below(&mut self, n: usize) -> usize {
            (self.0.next_u64() % n as u64) as usize
        }

        /// `n` points with coordinates in `[-10, 10)`.
        pub fn points<const D: usize>(&mut self, n: usize) -> Vec<[f64; D]> {
            (0..n)
                .map(|_| std::array::from_fn(|_| 10.0 * self.signed()))
                .collect()
        }
    }

    /// A thread pool with more threads than the machine may have, so splits really happen.
    pub fn pool() -> rayon::ThreadPool {
        match rayon::ThreadPoolBuilder::new().num_threads(4).build() {
            Ok(p) => p,
            Err(e) => panic!("thread pool: {e}"),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::reference;
    use super::testing::{Rng, pool};
    use super::*;
    use crate::curve::RefineOptions;
    use crate::scheme::SchemeParams;
    use crate::surface::{Combine, Net, SurfaceFit, SurfaceParams};
    use crate::weight::Weight;
    use crate::window::WindowKind;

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
                        let want2 =
                            reference::curve_step(&scheme, level, &p2, closed, Robust::None)
                                .expect("reference");
                        let want3 =
                            reference::curve_step(&scheme, level, &p3, closed, Robust::None)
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
                        want2 =
                            reference::curve_step(&scheme, 1 + step, &want2, closed, Robust::None)
                                .expect("reference");
                        want3 =
                            reference::curve_step(&scheme, 1 + step, &want3, closed, Robust::None)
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
                want =
                    reference::curve_step(&scheme, step, &want, closed, mode).expect("reference");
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
                for (nu, degree) in [(1, 1), (2, 2)] {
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

    #[test]
    fn net_steps_match_the_reference_bit_for_bit() {
        let mut rng = Rng::new(3);
        let pool = pool();
        let schemes = surface_schemes();
        assert!(schemes.len() >= 12);
        for scheme in &schemes {
            let m = scheme.window().len();
            for (wrap_u, wrap_v) in [(false, false), (true, false), (false, true), (true, true)] {
                let (rows, cols) = (m + 2, m + 5);
                let net =
                    Net::new(rows, cols, rng.points(rows * cols), wrap_u, wrap_v).expect("net");
                let want = reference::net_step(scheme, 0, &net).expect("reference");
                let plan = NetPlan::new(scheme, 0, rows, cols, wrap_u, wrap_v).expect("plan");
                assert_eq!(plan.out_dims(), (want.rows, want.cols));
                for split in SPLITS {
                    let mut got = Vec::new();
                    pool.install(|| plan.run(&net.points, &mut got, split));
                    assert_eq!(
                        bits(&got),
                        bits(&want.points),
                        "{} wrap {wrap_u} {wrap_v}",
                        scheme.params().describe()
                    );
                }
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
    }

    #[test]
    fn axes_follow_the_open_layout() {
        for kind in [WindowKind::Odd, WindowKind::Even] {
            for (nu, arity) in [(1, 2), (1, 3), (2, 3), (3, 2), (2, 5)] {
                let window = Window::new(kind, nu).expect("window");
                for n in [window.len(), window.len() + 1, window.len() + 9] {
                    let axis = Axis::new(window, arity, n, false);
                    let layout = crate::curve::open_layout_points(window, arity, n);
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
        for (rows, cols) in [(1, 1), (1, 5), (2, 2), (5, 1), (4, 7), (9, 12)] {
            for (wrap_u, wrap_v) in [(false, false), (true, false), (false, true), (true, true)] {
                let mut p: Vec<[f64; 3]> = rng.points(rows * cols);
                // Degenerate spots: repeated points and a flat run.
                if p.len() > 4 {
                    p[1] = p[0];
                    p[2] = p[0];
                    p[3] = [p[0][0], p[0][1], p[0][2] + 1.0];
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
                            (0..window.len() as i64)
                                .any(|l| (s + l).rem_euclid(n as i64) as usize == i)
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
}
