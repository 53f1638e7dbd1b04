//! Where new points come from: the layout of one refinement direction, shared by the kernels
//! ([`crate::sweep`]) and the refiners ([`crate::curve`], [`crate::surface`], [`crate::local`]).
//!
//! A closed direction of `n` coarse points makes `b n` new points, point `b i + α` applying
//! rule `α` to the window of coarse point `i` (indices cyclic). An open one keeps the new points
//! whose parameters lie in `[-1/2, n - 1/2]` and shifts the windows that would run past an end
//! inward to the nearest full window ([`crate::curve`] explains why). [`Axis`] holds this per
//! direction; [`Span`] is a run of indices, possibly wrapping, for local updates.

use std::ops::Range;

use crate::ends::EndFit;
use crate::window::{Window, WindowKind};

// ---------------------------------------------------------------------------------------------
// Open ends.

/// The coarse indices `i` whose new points an open polygon of `n` points has: `0..=n-1` (odd
/// windows) or `-1..=n-1` (even windows; see [`open_layout_keeps`] for which `α`).
pub(crate) fn open_layout_range(window: Window, n: usize) -> (i64, i64) {
    let n = n as i64;
    match window.kind {
        WindowKind::Odd => (0, n - 1),
        WindowKind::Even => (-1, n - 1),
    }
}

/// Whether an open polygon of `n` points has new point `(i, α)`: even windows keep only the
/// new points of parameter `≥ -1/2` at `i = -1` and `≤ n - 1/2` at `i = n - 1`.
#[inline]
pub(crate) fn open_layout_keeps(
    window: Window,
    arity: usize,
    n: usize,
    i: i64,
    alpha: usize,
) -> bool {
    match window.kind {
        WindowKind::Odd => true,
        WindowKind::Even => {
            let first_alpha = arity.saturating_sub(1).div_ceil(2);
            let last_alpha = (arity - 1) / 2;
            (i != -1 || alpha >= first_alpha) && (i != n as i64 - 1 || alpha <= last_alpha)
        }
    }
}

/// The (coarse index, rule) pairs of the new points of an open polygon of `n` points, in order.
pub(crate) fn open_layout_points(window: Window, arity: usize, n: usize) -> Vec<(i64, usize)> {
    let (lo, hi) = open_layout_range(window, n);
    let mut layout = Vec::new();
    for i in lo..=hi {
        for alpha in 0..arity {
            if open_layout_keeps(window, arity, n, i, alpha) {
                layout.push((i, alpha));
            }
        }
    }
    layout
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
    pub(crate) fn cyclic(start: i64, len: usize, total: usize) -> Self {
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
    pub(crate) fn plain(range: Range<usize>, total: usize) -> Self {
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
    pub first: i64,
    /// Coarse points.
    pub n: usize,
    /// Closed (cyclic).
    pub closed: bool,
    /// New points.
    pub out_len: usize,
    /// The first new point of the interior.
    pub fast_start: usize,
    /// Interior windows, `n - m + 1`.
    pub groups: usize,
    /// (window start, class) of the new points before the interior (open only).
    head: Vec<(usize, usize)>,
    /// (window start, class) of the new points after the interior (open only).
    tail: Vec<(usize, usize)>,
    /// `(α, shift)` of each rule class; class `α < b` is plain rule `α`.
    pub classes: Vec<(usize, i64)>,
    /// The stored point where interior window 0 starts (1 after a separate end point).
    pub inner: usize,
    /// Classes `classes.len() + j`: the constrained end fits of [`crate::ends::Ends::Interpolate`].
    pub fits: Vec<EndFit>,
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
                inner: 0,
                fits: Vec::new(),
            };
        }
        let anchor_lo = -first;
        let anchor_hi = n as i64 - 1 - (first + m as i64 - 1);
        let mut head = Vec::new();
        let mut tail = Vec::new();
        // Only the ends: inside, every `i` has all `b` new points and the plain rules.
        let (lo, hi) = open_layout_range(window, n);
        let ends = (lo..anchor_lo).chain(anchor_hi + 1..=hi);
        for i in ends {
            for alpha in 0..arity {
                if !open_layout_keeps(window, arity, n, i, alpha) {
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
            inner: 0,
            fits: Vec::new(),
        }
    }

    /// An open layout from its parts ([`crate::ends`]): `head`, then `groups` interior windows
    /// from stored point `inner`, then `tail`.
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn from_ends(
        window: Window,
        arity: usize,
        n: usize,
        inner: usize,
        groups: usize,
        head: Vec<(usize, usize)>,
        tail: Vec<(usize, usize)>,
        classes: Vec<(usize, i64)>,
        fits: Vec<EndFit>,
    ) -> Self {
        Axis {
            arity,
            width: window.len(),
            first: window.first(),
            n,
            closed: false,
            out_len: head.len() + arity * groups + tail.len(),
            fast_start: head.len(),
            groups,
            head,
            tail,
            classes,
            inner,
            fits,
        }
    }

    /// The end of the interior, `fast_start + b · groups`.
    pub fn fast_end(&self) -> usize {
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
            ((q / self.arity + self.inner) as i64, q % self.arity)
        }
    }

    /// The first `k` in `0..out_len` whose window starts at `s` or later (open: window starts
    /// never decrease with `k`).
    fn first_starting_at(&self, s: i64) -> usize {
        let (mut lo, mut hi) = (0, self.out_len);
        while lo < hi {
            let mid = lo + (hi - lo) / 2;
            if self.point(mid).0 < s {
                lo = mid + 1;
            } else {
                hi = mid;
            }
        }
        lo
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
