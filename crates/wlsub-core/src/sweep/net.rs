//! One refinement step of a control net, tensor product or total degree, run as a sweep
//! over the new grid or over a rectangle of it (local updates).

use std::ops::Range;

use super::tensor::TensorPlan;
use super::total::TotalPlan;
use super::{PointSink, Split, Sweep, for_rows, run, run_range};
use crate::layout::{Axis, Span};

/// One refinement step of a `rows × cols` control net.
#[derive(Clone, Debug)]
pub(crate) enum NetPlan {
    Tensor(TensorPlan),
    Total(TotalPlan),
}

impl NetPlan {
    /// The two directions' layouts.
    pub fn axes(&self) -> (&Axis, &Axis) {
        match self {
            NetPlan::Tensor(t) => (&t.u.axis, &t.v.axis),
            NetPlan::Total(t) => (&t.u, &t.v),
        }
    }

    /// Whether the step applies total-degree rules as sums of separable passes (which agree with
    /// the rules to rounding, not bit for bit).
    #[cfg(test)]
    pub fn is_factored(&self) -> bool {
        matches!(self, NetPlan::Total(t) if t.is_factored())
    }

    /// Whether the step applies total-degree rules in the mirror basis.
    #[cfg(test)]
    pub fn is_mirrored(&self) -> bool {
        matches!(self, NetPlan::Total(t) if t.is_mirrored())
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

    /// The new rows `rows` only: `out` is cleared and gets `rows.len() · cols` points, the
    /// same bits as those rows of [`NetPlan::run`].
    pub fn run_rows(
        &self,
        src: &[[f64; 3]],
        rows: Range<usize>,
        out: &mut Vec<[f64; 3]>,
        split: Split,
    ) {
        let (_, cols) = self.out_dims();
        let range = rows.start * cols..rows.end * cols;
        run_range(&NetSweep { plan: self, src }, range, out, split);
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
        if let NetPlan::Total(t) = self
            && t.is_mirrored()
            && !split.parallel(rows.len.saturating_mul(cols.len).saturating_mul(2))
        {
            // Row pairs of a window together, as the sweep computes them.
            let (ra, rb) = rows.pieces();
            for piece in [ra, rb] {
                let mut r = piece.start;
                while r < piece.end {
                    let both = t.pairs(r) && r + 1 < piece.end;
                    let n = if both { 2 } else { 1 };
                    let (first, second) =
                        dst[r * out_cols..(r + n) * out_cols].split_at_mut(out_cols);
                    for c in [ca.clone(), cb.clone()] {
                        if c.is_empty() {
                            continue;
                        }
                        let second = both.then(|| &mut second[c.clone()]);
                        t.fill_rows(src, r, c.start, &mut first[c.clone()], second);
                    }
                    r += n;
                }
            }
            return;
        }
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
                temp.resize(t.temp_len(), [0.0; 3]);
                t.prepare_row(src, r, [sources.0.clone(), sources.1.clone()], temp);
                for piece in [ca.clone(), cb.clone()] {
                    t.fill_row(src, r, piece.start, &mut out[piece], temp);
                }
            }
        };
        for_rows(dst, out_cols, rows, cols.len, split, temp, row);
    }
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
            NetPlan::Total(t) => vec![[0.0; 3]; t.temp_len()],
        };
        // Both plain rows of a window at once, when the range reaches into the second.
        let mut pair = Vec::new();
        let mut k = range.start;
        while k < range.end {
            let (r, c0) = (k / out_cols, k % out_cols);
            if let NetPlan::Total(t) = self.plan
                && t.pairs(r)
                && range.end > (r + 1) * out_cols
            {
                pair.resize(2 * out_cols, [0.0; 3]);
                t.fill_pair(self.src, r, &mut pair);
                let end = out_cols + out_cols.min(range.end - (r + 1) * out_cols);
                sink = sink.take(&pair[c0..end]);
                k = r * out_cols + end;
                continue;
            }
            let c1 = out_cols.min(c0 + range.end - k);
            let out = &mut buf[..c1 - c0];
            match self.plan {
                NetPlan::Tensor(t) => {
                    t.u_row(self.src, src_cols, r, 0..src_cols, &mut temp);
                    t.v.fill(&temp, c0, out);
                }
                NetPlan::Total(t) => {
                    t.prepare_row(self.src, r, [0..src_cols, 0..0], &mut temp);
                    t.fill_row(self.src, r, c0, out, &temp);
                }
            }
            sink = sink.take(out);
            k += c1 - c0;
        }
        sink
    }
}
