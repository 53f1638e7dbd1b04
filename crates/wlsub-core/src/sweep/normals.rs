//! Unit normals of a grid: central differences `∂u × ∂v` (one-sided at open ends), as a sweep
//! over the grid or over a rectangle of it (local updates).

use std::ops::Range;

use super::{CHUNK, PointSink, Split, Sweep, for_rows, run};
use crate::layout::Span;
use crate::vec3::{cross, sub};

/// Lengths above this are normalised as they are; below it (or past the largest `f64`) the
/// squares lose digits or overflow, and the vector is scaled by its largest component first.
pub(crate) const MIN_PLAIN_LENGTH: f64 = 1e-140;

/// Largest components below this (or a vector that is not finite) have no direction: `None`.
const MIN_COMPONENT: f64 = 1e-300;

/// `v` over its length, at any scale `f64` holds (the data of a net at 1e80 or 1e-80 has the
/// normals it has at 1), or `None` for a vector too short to have a direction.
pub(crate) fn normalized(v: [f64; 3]) -> Option<[f64; 3]> {
    let l = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
    if l > MIN_PLAIN_LENGTH && l.is_finite() {
        return Some([v[0] / l, v[1] / l, v[2] / l]);
    }
    let m = v[0].abs().max(v[1].abs()).max(v[2].abs());
    if !(m >= MIN_COMPONENT && m.is_finite()) {
        return None;
    }
    let w = v.map(|x| x / m);
    let l = (w[0] * w[0] + w[1] * w[1] + w[2] * w[2]).sqrt();
    Some(w.map(|x| x / l))
}

/// The neighbours of `i` among `n` along a direction: cyclic, or one-sided at open ends.
#[inline]
fn neighbours(i: usize, n: usize, wrap: bool) -> (usize, usize) {
    if n < 2 {
        (i, i)
    } else if wrap {
        (
            if i == 0 { n - 1 } else { i - 1 },
            if i + 1 == n { 0 } else { i + 1 },
        )
    } else {
        (i.saturating_sub(1), (i + 1).min(n - 1))
    }
}

/// The unit normal of grid point `(r, c)` (see [`crate::surface::grid_normals`]).
#[inline]
fn normal_at(
    rows: usize,
    cols: usize,
    p: &[[f64; 3]],
    wrap_u: bool,
    wrap_v: bool,
    r: usize,
    c: usize,
) -> [f64; 3] {
    let (r0, r1) = neighbours(r, rows, wrap_u);
    let (c0, c1) = neighbours(c, cols, wrap_v);
    let direction = |at: &dyn Fn(usize, usize) -> [f64; 3]| {
        let du = sub(at(r1, c), at(r0, c));
        let dv = sub(at(r, c1), at(r, c0));
        normalized(cross(du, dv))
            .or_else(|| normalized(cross(sub(at(r1, c1), at(r, c)), sub(at(r, c1), at(r1, c)))))
    };
    direction(&|r, c| p[r * cols + c])
        .or_else(|| {
            // Products of differences past the range of `f64` (a net beyond 1e±150): the
            // points over their largest coordinate have the same normal, at unit scale.
            let cells = [(r0, c), (r1, c), (r, c0), (r, c1), (r, c), (r1, c1)];
            let scale = cells
                .iter()
                .flat_map(|&(r, c)| p[r * cols + c])
                .fold(0.0f64, |m, x| m.max(x.abs()));
            (scale > 0.0 && scale.is_finite())
                .then(|| direction(&|r, c| p[r * cols + c].map(|x| x / scale)))
                .flatten()
        })
        .unwrap_or([0.0, 0.0, 1.0])
}

/// Points computed side by side by [`central_normals`] (one SSE2 register per coordinate).
const LANES: usize = 2;

/// `out[c] = normalize((above[c] - below[c]) × (here[c + 2] - here[c]))`, or NaN where that
/// vector is too short or not finite (as [`normalized`]), for every point of a group of
/// [`LANES`] columns if one of them is: the columns as one structure of arrays, so that the
/// compiler keeps each coordinate of the lanes in one register and packs the roots and the
/// divisions (the same operations per point, so the same bits). Returns whether every point
/// was regular (no NaN written).
fn central_normals(
    below: &[[f64; 3]],
    here: &[[f64; 3]],
    above: &[[f64; 3]],
    out: &mut [[f64; 3]],
) -> bool {
    let mut regular = true;
    let n = out.len();
    let full = n - n % LANES;
    let (outs, _) = out[..full].as_chunks_mut::<LANES>();
    let (belows, _) = below[..full].as_chunks::<LANES>();
    let (aboves, _) = above[..full].as_chunks::<LANES>();
    for (q, ((o, b), a)) in outs.iter_mut().zip(belows).zip(aboves).enumerate() {
        let h = &here[q * LANES..q * LANES + LANES + 2];
        let (mut du, mut dv) = ([[0.0; LANES]; 3], [[0.0; LANES]; 3]);
        for k in 0..LANES {
            for d in 0..3 {
                du[d][k] = a[k][d] - b[k][d];
                dv[d][k] = h[k + 2][d] - h[k][d];
            }
        }
        let (mut v, mut l) = ([[0.0; LANES]; 3], [0.0; LANES]);
        for k in 0..LANES {
            v[0][k] = du[1][k] * dv[2][k] - du[2][k] * dv[1][k];
            v[1][k] = du[2][k] * dv[0][k] - du[0][k] * dv[2][k];
            v[2][k] = du[0][k] * dv[1][k] - du[1][k] * dv[0][k];
            l[k] = (v[0][k] * v[0][k] + v[1][k] * v[1][k] + v[2][k] * v[2][k]).sqrt();
        }
        if (0..LANES).all(|k| l[k] > MIN_PLAIN_LENGTH && l[k].is_finite()) {
            // The coordinates of the lanes in output order, each over its lane's length: the
            // compiler packs neighbours into one division (and the lengths into one root).
            let vs: [f64; 3 * LANES] = std::array::from_fn(|i| v[i % 3][i / 3]);
            let ls: [f64; 3 * LANES] = std::array::from_fn(|i| l[i / 3]);
            for ((o, v), l) in o.as_flattened_mut().iter_mut().zip(vs).zip(ls) {
                *o = v / l;
            }
        } else {
            // Both lanes go point by point (the caller refills NaN).
            regular = false;
            *o = [[f64::NAN; 3]; LANES];
        }
    }
    for c in full..n {
        let v = cross(sub(above[c], below[c]), sub(here[c + 2], here[c]));
        let l = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
        let ok = l > MIN_PLAIN_LENGTH && l.is_finite();
        regular &= ok;
        out[c] = if ok {
            [v[0] / l, v[1] / l, v[2] / l]
        } else {
            [f64::NAN; 3]
        };
    }
    regular
}

/// The normals of grid row `r`, columns `c0, c0 + 1, …`, into `out`: as [`normal_at`], with the
/// common case (central differences along `v`, a regular quad) in a straight loop and the rest
/// (the ends of open rows, degenerate points) point by point.
fn normals_row(
    rows: usize,
    cols: usize,
    p: &[[f64; 3]],
    wrap: (bool, bool),
    r: usize,
    c0: usize,
    out: &mut [[f64; 3]],
) {
    let at = |c: usize| normal_at(rows, cols, p, wrap.0, wrap.1, r, c);
    let c1 = c0 + out.len();
    // Columns with both neighbours `c ± 1` inside the row.
    let (lo, hi) = (c0.max(1), c1.min(cols.saturating_sub(1)));
    if cols < 3 || lo >= hi {
        for (i, o) in out.iter_mut().enumerate() {
            *o = at(c0 + i);
        }
        return;
    }
    let (r0, r1) = neighbours(r, rows, wrap.0);
    let row = |i: usize| &p[i * cols..(i + 1) * cols];
    let (below, here, above) = (row(r0), row(r), row(r1));
    let inner = &mut out[lo - c0..hi - c0];
    let regular = central_normals(&below[lo..hi], &here[lo - 1..hi + 1], &above[lo..hi], inner);
    if !regular {
        for (c, o) in (lo..hi).zip(inner.iter_mut()) {
            if o[0].is_nan() {
                *o = at(c);
            }
        }
    }
    for c in (c0..lo).chain(hi..c1) {
        out[c - c0] = at(c);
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
        normals_row(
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
