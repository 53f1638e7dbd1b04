//! Live editing of surfaces: a refinement of a control net that keeps every level and the
//! finest level's normals and, when one vertex moves, recomputes only the rectangle of each
//! level it reaches (see [`crate::local`]).
//!
//! A step is separable along `u` and `v`, so the rectangle a change reaches is the product of
//! the two directions' spans; the normals read the neighbours `±1`, so theirs is one wider. The
//! rectangles are recomputed by the sweep's own row kernels.

use std::ops::Range;

use crate::curve::{self, RefineOptions};
use crate::error::SchemeError;
use crate::layout::Span;
use crate::surface::{self, Net, SurfaceMesh, SurfaceScheme};
use crate::sweep::{NetPlan, NormalSweep, Split};

use super::ChangedSpan;

/// A rectangle of grid points that changed: `rows × cols`, each possibly wrapping.
#[derive(Clone, Debug, Default, PartialEq, Eq, Hash)]
pub struct GridSpan {
    /// The changed rows (first grid index, direction `u`).
    pub rows: ChangedSpan,
    /// The changed columns (second index, direction `v`).
    pub cols: ChangedSpan,
}

impl GridSpan {
    fn from_spans(rows: Span, cols: Span) -> Self {
        GridSpan {
            rows: ChangedSpan::from_span(rows),
            cols: ChangedSpan::from_span(cols),
        }
    }

    /// Point `(r, c)` changed.
    pub fn contains(&self, r: usize, c: usize) -> bool {
        self.rows.contains(r) && self.cols.contains(c)
    }

    /// The number of changed points.
    pub fn len(&self) -> usize {
        self.rows.len() * self.cols.len()
    }

    /// Nothing changed.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The one or two runs of whole rows holding the change, as ranges of row-major point
    /// indices in a grid `cols` wide (contiguous regions of the position buffer to upload).
    pub fn row_ranges(&self, cols: usize) -> impl Iterator<Item = Range<usize>> + '_ {
        self.rows
            .ranges()
            .map(move |r| r.start * cols..r.end * cols)
    }
}

/// What one move changed in a surface: a rectangle per level, and the normals of the finest.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct SurfaceChange {
    /// `levels[k]` are the changed points of level `k` (`levels[0]`: the moved vertex).
    pub levels: Vec<GridSpan>,
    /// The changed normals of the finest level (one row and column more on each side).
    pub normals: GridSpan,
}

impl SurfaceChange {
    /// The changed points of the finest level.
    pub fn finest(&self) -> &GridSpan {
        &self.levels[self.levels.len() - 1]
    }
}

/// A surface refinement that keeps every level (and the finest level's normals) and updates
/// them locally when a vertex of the control net moves.
#[derive(Clone, Debug)]
pub struct SurfaceRefinement {
    plans: Vec<NetPlan>,
    levels: Vec<Net>,
    normals: Vec<[f64; 3]>,
    temp: Vec<[f64; 3]>,
    split: Split,
}

impl SurfaceRefinement {
    /// Refines `net` as [`surface::refine_surface`] does and keeps the levels.
    pub fn new(
        scheme: &SurfaceScheme,
        net: &Net,
        opts: &RefineOptions,
    ) -> Result<Self, SchemeError> {
        Self::new_with(scheme, net, opts, Split::DEFAULT)
    }

    pub(crate) fn new_with(
        scheme: &SurfaceScheme,
        net: &Net,
        opts: &RefineOptions,
        split: Split,
    ) -> Result<Self, SchemeError> {
        surface::check_net(scheme, net, opts)?;
        let mut plans = Vec::with_capacity(opts.levels as usize);
        let (mut rows, mut cols) = (net.rows, net.cols);
        for step in 0..opts.levels {
            let plan = surface::net_plan(
                scheme,
                opts.start_level + step,
                rows,
                cols,
                net.wrap_u,
                net.wrap_v,
            )?;
            (rows, cols) = plan.out_dims();
            plans.push(plan);
        }
        // Every level and the normals are reserved before any is computed.
        let mut lens: Vec<usize> = plans
            .iter()
            .map(|p| p.out_dims().0 * p.out_dims().1)
            .collect();
        lens.push(rows * cols);
        let mut bufs = curve::level_buffers(&lens)?;
        let mut normals = bufs.pop().unwrap_or_default();
        let mut levels = Vec::with_capacity(opts.levels as usize + 1);
        levels.push(net.clone());
        for (plan, mut points) in plans.iter().zip(bufs) {
            let src = &levels[levels.len() - 1];
            plan.run(&src.points, &mut points, split);
            let (rows, cols) = plan.out_dims();
            levels.push(Net {
                rows,
                cols,
                points,
                wrap_u: net.wrap_u,
                wrap_v: net.wrap_v,
            });
        }
        if let Some(f) = levels.last() {
            normal_sweep(f).run(&mut normals, split);
        }
        Ok(SurfaceRefinement {
            plans,
            levels,
            normals,
            temp: Vec::new(),
            split,
        })
    }

    /// Every level, the control net first.
    pub fn levels(&self) -> &[Net] {
        &self.levels
    }

    /// The control net.
    pub fn control_net(&self) -> &Net {
        &self.levels[0]
    }

    /// The finest level.
    pub fn finest(&self) -> &Net {
        &self.levels[self.levels.len() - 1]
    }

    /// The unit normals of the finest level (as [`surface::grid_normals`]).
    pub fn normals(&self) -> &[[f64; 3]] {
        &self.normals
    }

    /// The finest level as a mesh, equal to what [`surface::refine_surface`] returns.
    pub fn mesh(&self) -> SurfaceMesh {
        let f = self.finest();
        SurfaceMesh {
            rows: f.rows,
            cols: f.cols,
            wrap_u: f.wrap_u,
            wrap_v: f.wrap_v,
            positions: f.points.clone(),
            normals: self.normals.clone(),
            reversed: false,
        }
    }

    /// Moves vertex `(r, c)` of the control net to `p` and recomputes the points it reaches at
    /// every level, and the normals around them.
    ///
    /// Fails, changing nothing, if `(r, c)` is outside the net or `p` is not finite.
    pub fn move_vertex(
        &mut self,
        r: usize,
        c: usize,
        p: [f64; 3],
    ) -> Result<SurfaceChange, SchemeError> {
        let (rows, cols) = (self.levels[0].rows, self.levels[0].cols);
        if r >= rows || c >= cols {
            return Err(SchemeError::InvalidInput(format!(
                "vertex ({r}, {c}) is outside the {rows}×{cols} net"
            )));
        }
        if p.iter().any(|x| !x.is_finite()) {
            return Err(SchemeError::InvalidInput(format!(
                "the new position of vertex ({r}, {c}) is not finite"
            )));
        }
        self.levels[0].points[r * cols + c] = p;
        let mut spans = Vec::with_capacity(self.plans.len() + 1);
        let (mut rs, mut cs) = (Span::single(r, rows), Span::single(c, cols));
        spans.push((rs, cs));
        for plan in &self.plans {
            let (u, v) = plan.axes();
            (rs, cs) = (u.affected(rs), v.affected(cs));
            spans.push((rs, cs));
        }
        let f = &self.levels[self.levels.len() - 1];
        let (nr, nc) = (rs.widened(1, f.wrap_u), cs.widened(1, f.wrap_v));
        // The rows of the rectangles lie far apart in large grids, each on pages of its own.
        let mut seen = touch_rows(&self.normals, f.cols, nr, nc);
        for (level, &(rs, cs)) in self.levels.iter().zip(&spans).skip(1) {
            seen ^= touch_rows(&level.points, level.cols, rs, cs);
        }
        std::hint::black_box(seen);
        for (k, plan) in self.plans.iter().enumerate() {
            let (rs, cs) = spans[k + 1];
            let (lower, upper) = self.levels.split_at_mut(k + 1);
            plan.fill_rect(
                &lower[k].points,
                &mut upper[0].points,
                rs,
                cs,
                &mut self.temp,
                self.split,
            );
        }
        let f = &self.levels[self.levels.len() - 1];
        normal_sweep(f).fill_rect(&mut self.normals, nr, nc, self.split);
        Ok(SurfaceChange {
            levels: spans
                .into_iter()
                .map(|(rs, cs)| GridSpan::from_spans(rs, cs))
                .collect(),
            normals: GridSpan::from_spans(nr, nc),
        })
    }
}

/// Points of 24 bytes per 4 KiB page (at least one point of each page of a row is read).
const PAGE_POINTS: usize = 4096 / 24;

/// Reads a point of every page that the rows of the rectangle `rows × cols` of a `width`-wide
/// grid cover: each row's first and last point and one every [`PAGE_POINTS`] between (returned
/// as the exclusive or of their bits, for [`std::hint::black_box`]).
///
/// These loads do not depend on each other, so the processor runs their cache and TLB misses
/// side by side, where the sweep over the rectangle meets them one row at a time. A move of a
/// 64² net refined 4 levels whose rectangles are not in cache took 5–10% less time, of a 128²
/// one 25% (`benches/local.rs`, `move_vertex`); reading every cache line instead was slower.
fn touch_rows(points: &[[f64; 3]], width: usize, rows: Span, cols: Span) -> u64 {
    let (ra, rb) = rows.pieces();
    let (ca, cb) = cols.pieces();
    let mut seen = 0;
    for r in ra.chain(rb) {
        for piece in [ca.clone(), cb.clone()] {
            if let Some(last) = piece.end.checked_sub(1).filter(|&l| l >= piece.start) {
                let row = &points[r * width..(r + 1) * width];
                for c in (piece.start..last).step_by(PAGE_POINTS).chain([last]) {
                    seen ^= row[c][0].to_bits();
                }
            }
        }
    }
    seen
}

fn normal_sweep(net: &Net) -> NormalSweep<'_> {
    NormalSweep {
        rows: net.rows,
        cols: net.cols,
        points: &net.points,
        wrap_u: net.wrap_u,
        wrap_v: net.wrap_v,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scheme::SchemeParams;
    use crate::surface::{Combine, SurfaceFit, SurfaceParams};
    use crate::sweep::reference;
    use crate::sweep::testing::{Rng, pool};
    use crate::weight::Weight;
    use crate::window::WindowKind;

    fn bits<const D: usize>(v: &[[f64; D]]) -> Vec<[u64; D]> {
        v.iter().map(|p| p.map(f64::to_bits)).collect()
    }

    #[test]
    fn surface_moves_match_a_full_refinement_bit_for_bit() {
        let mut rng = Rng::new(13);
        let pool = pool();
        for fit in [SurfaceFit::Tensor, SurfaceFit::Total] {
            for kind in [WindowKind::Odd, WindowKind::Even] {
                for arity in [2, 3] {
                    let params = SurfaceParams {
                        curve: SchemeParams {
                            window: kind,
                            nu: if kind == WindowKind::Odd { 1 } else { 2 },
                            arity,
                            weight: Weight::Inverse { power: 1.0 },
                            ..SchemeParams::default()
                        },
                        fit,
                        combine: Combine::Product,
                    };
                    let scheme = SurfaceScheme::new(params).expect("scheme");
                    let m = scheme.window().len();
                    for (wu, wv) in [(false, false), (true, false), (false, true), (true, true)] {
                        let (rows, cols) = (m + 2, m + 4);
                        let mut net =
                            Net::new(rows, cols, rng.points(rows * cols), wu, wv).expect("net");
                        let opts = RefineOptions::default().with_levels(2);
                        let split = Split {
                            min_parallel: 0,
                            min_task: 7,
                        };
                        let mut refinement = pool
                            .install(|| SurfaceRefinement::new_with(&scheme, &net, &opts, split))
                            .expect("refinement");
                        for (r, c) in [(0, 0), (rows - 1, cols - 1), (1, cols / 2)] {
                            let p = rng.points::<3>(1)[0];
                            let before = refinement.mesh();
                            let change = refinement.move_vertex(r, c, p).expect("move");
                            net.points[r * cols + c] = p;
                            let mut want = net.clone();
                            for (k, got) in refinement.levels().iter().enumerate().skip(1) {
                                want = reference::net_step(&scheme, k as u32 - 1, &want)
                                    .expect("reference");
                                assert_eq!((got.rows, got.cols), (want.rows, want.cols));
                                if refinement.plans[k - 1].is_factored() {
                                    // Separable total-degree rules agree to rounding; the
                                    // full refinement below checks the bits.
                                    for (a, b) in got.points.iter().zip(&want.points) {
                                        assert!((0..3).all(|d| (a[d] - b[d]).abs() < 1e-11));
                                    }
                                    want.points.clone_from(&got.points);
                                } else {
                                    assert_eq!(bits(&got.points), bits(&want.points));
                                }
                            }
                            let full =
                                surface::refine_surface(&scheme, &net, &opts).expect("refine");
                            let mesh = refinement.mesh();
                            assert_eq!(bits(&mesh.positions), bits(&full.positions));
                            assert_eq!(bits(&mesh.normals), bits(&full.normals));
                            // Outside the reported rectangles nothing changed.
                            let f = change.finest();
                            for (q, (a, b)) in
                                mesh.positions.iter().zip(&before.positions).enumerate()
                            {
                                if a != b {
                                    assert!(f.contains(q / mesh.cols, q % mesh.cols));
                                }
                            }
                            for (q, (a, b)) in mesh.normals.iter().zip(&before.normals).enumerate()
                            {
                                if a != b {
                                    assert!(change.normals.contains(q / mesh.cols, q % mesh.cols));
                                }
                            }
                        }
                    }
                }
            }
        }
    }

    proptest::proptest! {
        #![proptest_config(proptest::prelude::ProptestConfig::with_cases(48))]

        /// Any net, wraps, fit, window, arity, levels and sequence of moves: every level and
        /// the normals are the bits of refining the moved net from scratch.
        #[test]
        fn surface_moves_match_a_full_refinement_for_any_net(
            total in proptest::bool::ANY,
            even in proptest::bool::ANY,
            arity in 2usize..=3,
            levels in 1u32..=3,
            extra in (0usize..6, 0usize..9),
            wraps in (proptest::bool::ANY, proptest::bool::ANY),
            seed in 0u64..1000,
            moves in proptest::collection::vec((0usize..64, 0usize..64), 1..4),
        ) {
            let params = SurfaceParams {
                curve: SchemeParams {
                    window: if even { WindowKind::Even } else { WindowKind::Odd },
                    nu: if even { 2 } else { 1 },
                    arity,
                    weight: Weight::Inverse { power: 1.0 },
                    ..SchemeParams::default()
                },
                fit: if total { SurfaceFit::Total } else { SurfaceFit::Tensor },
                combine: Combine::Product,
            };
            let scheme = SurfaceScheme::new(params).expect("scheme");
            let m = scheme.window().len();
            let (rows, cols) = (m + extra.0, m + extra.1);
            let mut rng = Rng::new(seed);
            let mut net = Net::new(rows, cols, rng.points(rows * cols), wraps.0, wraps.1)
                .expect("net");
            let opts = RefineOptions::default().with_levels(levels);
            let mut refinement = SurfaceRefinement::new(&scheme, &net, &opts).expect("refinement");
            for (r, c) in moves {
                let (r, c) = (r % rows, c % cols);
                let p = rng.points::<3>(1)[0];
                refinement.move_vertex(r, c, p).expect("move");
                net.points[r * cols + c] = p;
            }
            let mut want = net.clone();
            for (k, got) in refinement.levels().iter().enumerate().skip(1) {
                want = surface::refine_net_step(&scheme, k as u32 - 1, &want).expect("step");
                proptest::prop_assert_eq!(bits(&got.points), bits(&want.points), "level {}", k);
            }
            let full = surface::refine_surface(&scheme, &net, &opts).expect("refine");
            proptest::prop_assert_eq!(bits(&refinement.normals), bits(&full.normals));
        }
    }
}
