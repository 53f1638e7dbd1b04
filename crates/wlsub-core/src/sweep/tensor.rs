//! Tensor-product net steps: separable, one pass per direction.
//!
//! Each new row is one pass along `u` over `m` coarse rows (a contiguous multiply-add over all
//! coordinates of the row, as flat `f64`) into a temporary row, then the curve sweep along `v`.

use std::ops::Range;

use super::curve::CurvePlan;

/// Tensor-product step: one curve plan per direction.
#[derive(Clone, Debug)]
pub(crate) struct TensorPlan {
    pub u: CurvePlan,
    pub v: CurvePlan,
}

/// Windows up to this long gather their rows on the stack.
const SMALL_WINDOW: usize = 12;

/// Calls `f` with the `m` rows of `src` (row-major, `cols` wide) of the window from row
/// `start` (cyclically), each restricted to the columns `span`.
pub(super) fn with_window_rows<'a, T: 'a, R>(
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
    /// The step of the curve plans `u` (rows) and `v` (columns).
    pub fn new(u: CurvePlan, v: CurvePlan) -> Self {
        TensorPlan { u, v }
    }

    /// Row `r` of the step along `u` (a temporary row, `cols` of the coarse net wide),
    /// restricted to the coarse columns `cols`.
    pub(super) fn u_row(
        &self,
        src: &[[f64; 3]],
        src_cols: usize,
        r: usize,
        cols: Range<usize>,
        temp: &mut [[f64; 3]],
    ) {
        let (s, c) = self.u.axis.point(r);
        u_pass(src, src_cols, s, self.u.rule(c), cols, temp);
    }
}

/// `temp[c] = Σ_i w_i src[s + i][c]` for the columns `c` in `cols`, rows `s + i` taken
/// cyclically (`src` row-major, `src_cols` wide; each sum from `0.0`, `i` ascending).
pub(super) fn u_pass(
    src: &[[f64; 3]],
    src_cols: usize,
    s: i64,
    w: &[f64],
    cols: Range<usize>,
    temp: &mut [[f64; 3]],
) {
    if cols.is_empty() {
        return;
    }
    let out = temp[cols.clone()].as_flattened_mut();
    // Rows as flat `f64`, so the loop runs over all coordinates at once.
    let flat = src.as_flattened();
    let span = 3 * cols.start..3 * cols.end;
    with_window_rows(flat, 3 * src_cols, s, w.len(), span, |rows| {
        axpy_rows(w, rows, out);
    });
}
