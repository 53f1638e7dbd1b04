//! The fast paths of regular neighbourhoods: a quad of an even `ν = 2` scheme whose 4×4 grid
//! window is all there (its four new vertices summed from one gather), with stencils made once
//! from the general path's chart of a grid.

use std::sync::{Arc, Mutex};

use rayon::prelude::*;

use super::super::chart::{ChartBuilder, Seed};
use super::super::{NONE, PolyMesh};
use super::{MeshScheme, Shape};
use crate::error::SchemeError;
use crate::scheme::lock;

/// The stencils of a quad whose corners are interior vertices of four quads (the 4×4 grid
/// window of an even `ν = 2` scheme), by grid cell `(x + 1) · 4 + (y + 1)`, `x, y ∈ −1…2`, the
/// face's corners at `(0, 0), (1, 0), (1, 1), (0, 1)`: one row of 16 weights per corner.
#[derive(Clone, Debug)]
pub(super) struct RegularStencils {
    pub(super) weights: [[f64; 16]; 4],
}

impl RegularStencils {
    /// The weights by cell, then corner.
    fn by_cell(&self) -> [[f64; 4]; 16] {
        std::array::from_fn(|cell| std::array::from_fn(|k| self.weights[k][cell]))
    }
}

impl MeshScheme {
    /// The regular stencils at `level`, made once from the chart of the middle face of a 4×4
    /// grid (so they are the general path's stencils, in grid order).
    pub(super) fn regular_stencils(&self, level: u32) -> Result<Arc<RegularStencils>, SchemeError> {
        let key = self.level_key(level);
        if let Some(r) = lock(&self.regular).get(&key) {
            return Ok(r.clone());
        }
        let points = (0..16)
            .map(|i| [(i / 4) as f64, (i % 4) as f64, 0.0])
            .collect();
        let grid = super::super::shapes::grid_mesh(4, 4, points, false, false)?;
        let mut builder = ChartBuilder::default();
        let (_, targets, shape) = self.shape(&mut builder, &grid, Seed::Face(4), level)?;
        let chart = builder.build(&grid, Seed::Face(4), 1);
        let mut weights = [[0.0; 16]; 4];
        for (t, &corner) in targets.iter().enumerate() {
            let k = corner as usize - grid.face_range(4).start;
            for (l, &w) in shape[t].weights.iter().enumerate() {
                let p = chart.positions[l];
                let (x, y) = ((p[0] + 0.5).round() as i64, (p[1] + 0.5).round() as i64);
                let cell = ((x + 1) * 4 + (y + 1)).clamp(0, 15) as usize;
                weights[k][cell] = w;
            }
        }
        Ok(lock(&self.regular)
            .entry(key)
            .or_insert_with(|| Arc::new(RegularStencils { weights }))
            .clone())
    }
}

/// The 16 vertices of the 4×4 window of quad `f` by grid cell (see [`RegularStencils`]), or
/// `None` if a corner is on the boundary or not surrounded by four quads.
///
/// Corner `c_i` of `f` (at `P_i`) has the quad `g_i` across the edge `c_i → c_{i+1}` and the
/// quad `d_i` across `g_i`'s edge leaving `c_i`; `d_i` must also touch `g_{i−1}` (valence 4).
/// Relative to `P_i` turned by `R^i`, `g_i` gives cell `(0, −1)`, `d_i` `(−1, −1)` and
/// `g_{i−1}` `(−1, 0)`.
pub(super) fn regular_window(mesh: &PolyMesh, f: usize) -> Option<[u32; 16]> {
    let face_start = mesh.face_starts();
    let (s, e) = (face_start[f], face_start[f + 1]);
    if e - s != 4 {
        return None;
    }
    let conn = mesh.connectivity();
    let (twin, face_of, corners) = (&conn.twin, &conn.face_of, mesh.corners());
    // The start of `h`'s face if it is a quad.
    let quad = |h: u32| -> Option<u32> {
        let g = face_of[h as usize] as usize;
        let a = face_start[g];
        (face_start[g + 1] - a == 4).then_some(a)
    };
    let step = |a: u32, h: u32, k: u32| a + (h - a + k) % 4;
    // For each corner: g_i's half-edge into c_i's successor reversed (t_i) and its quad start.
    let mut g = [(0u32, 0u32); 4];
    for i in 0..4 {
        let t = twin[(s + i) as usize];
        if t == NONE {
            return None;
        }
        g[i as usize] = (t, quad(t)?);
    }
    // By corner: the cells of P_i and of R^i (0, −1), R^i (−1, −1), R^i (−1, 0) about it.
    const CELLS: [[usize; 4]; 4] = [[5, 4, 0, 1], [9, 13, 12, 8], [10, 11, 15, 14], [6, 2, 3, 7]];
    let mut cells = [0u32; 16];
    for i in 0..4usize {
        let (t, a) = g[i];
        let (tp, ap) = g[(i + 3) % 4];
        // g_i = [c_{i+1}, c_i, x, y]: t = c_{i+1} → c_i, then c_i → x.
        let out = step(a, t, 1);
        let u = twin[out as usize];
        if u == NONE {
            return None;
        }
        // d_i = [x, c_i, z, w]: u = x → c_i; its edge c_i → z must be g_{i−1}'s y' → c_i.
        let b = quad(u)?;
        if twin[step(b, u, 1) as usize] != step(ap, tp, 3) {
            return None;
        }
        let [own, side, diagonal, before] = CELLS[i];
        cells[own] = corners[(s as usize) + i];
        cells[side] = corners[step(a, t, 2) as usize];
        cells[diagonal] = corners[step(b, u, 3) as usize];
        cells[before] = corners[step(ap, tp, 3) as usize];
    }
    Some(cells)
}

/// One linear step of an even `ν = 2` scheme: regular quads by [`RegularStencils`] straight
/// from their 4×4 window, every other face by its chart. The new vertices of a face are its
/// corners, computed in corner order (each thread keeps the window of the face it is in).
pub(super) fn regular_step(
    scheme: &MeshScheme,
    mesh: &PolyMesh,
    level: u32,
    out: &mut Vec<[f64; 3]>,
) -> Result<(), SchemeError> {
    let regular = scheme.regular_stencils(level)?;
    let old = mesh.vertices();
    let face_of = &mesh.connectivity().face_of;
    let face_start = mesh.face_starts();
    let sum = |vertices: &[u32], weights: &[f64]| {
        let mut p = [0.0; 3];
        for (&v, &w) in vertices.iter().zip(weights) {
            let q = old[v as usize];
            p[0] += w * q[0];
            p[1] += w * q[1];
            p[2] += w * q[2];
        }
        p
    };
    // Σ_cell w[k][cell] · old[cells[cell]] for the four corners k, in cell order as `sum`
    // adds (the same bits), the corners side by side.
    let by_cell = regular.by_cell();
    let four = |cells: &[u32; 16]| -> [[f64; 3]; 4] {
        let (mut x, mut y, mut z) = ([0.0f64; 4], [0.0f64; 4], [0.0f64; 4]);
        for (&v, w) in cells.iter().zip(&by_cell) {
            let q = old[v as usize];
            for k in 0..4 {
                x[k] += w[k] * q[0];
                y[k] += w[k] * q[1];
                z[k] += w[k] * q[2];
            }
        }
        std::array::from_fn(|k| [x[k], y[k], z[k]])
    };
    /// The face a thread is in: a regular quad's four new vertices, or its chart's vertices
    /// and stencils.
    enum Current {
        None,
        Regular(usize, [[f64; 3]; 4]),
        Chart(usize, Vec<u32>, Shape),
        Failed(SchemeError),
    }
    let failed = Mutex::new(None);
    out.clear();
    out.par_extend((0..mesh.corner_count()).into_par_iter().map_init(
        || (ChartBuilder::default(), Current::None),
        |(builder, current), c| {
            let f = face_of[c] as usize;
            let fresh = match current {
                Current::Regular(g, _) | Current::Chart(g, ..) => *g != f,
                Current::None => true,
                Current::Failed(_) => false,
            };
            if fresh {
                *current = match regular_window(mesh, f) {
                    // The face's four new vertices at once.
                    Some(cells) => Current::Regular(f, four(&cells)),
                    None => match scheme.shape(builder, mesh, Seed::Face(f as u32), level) {
                        Ok((vertices, _, shape)) => Current::Chart(f, vertices, shape),
                        Err(e) => Current::Failed(e),
                    },
                };
            }
            let k = c - face_start[f] as usize;
            match current {
                Current::Regular(_, points) => points[k],
                Current::Chart(_, vertices, shape) => sum(vertices, &shape[k].weights),
                Current::Failed(e) => {
                    lock(&failed).get_or_insert_with(|| e.clone());
                    [0.0; 3]
                }
                Current::None => [0.0; 3],
            }
        },
    ));
    match failed.into_inner().unwrap_or_else(|p| p.into_inner()) {
        Some(e) => Err(e),
        None => Ok(()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::refine::MeshScheme;
    use crate::mesh::shapes;
    use crate::mesh::topology;
    use crate::robust::{Robust, RobustStats};
    use crate::surface::SurfaceParams;
    use crate::window::WindowKind;

    /// The regular shortcut (windows found by walking four quads) against every face's own
    /// chart, on a sphere whose extraordinary vertices leave both kinds of face.
    #[test]
    fn regular_windows_give_the_charts_stencils() {
        let scheme = MeshScheme::new(SurfaceParams {
            curve: crate::SchemeParams::default()
                .with_window(WindowKind::Even)
                .with_nu(2)
                .with_degree(2),
            ..SurfaceParams::default()
        })
        .expect("scheme");
        let mut mesh = shapes::quad_sphere(4).expect("sphere");
        for level in 0..3 {
            let mut fast = Vec::new();
            regular_step(&scheme, &mesh, level, &mut fast).expect("regular step");
            let charts = scheme
                .level_stencils_with(&mesh, level, false)
                .expect("charts");
            let mut slow = Vec::new();
            charts.apply(
                mesh.vertices(),
                Robust::None,
                &RobustStats::default(),
                &mut slow,
            );
            assert_eq!(fast.len(), slow.len());
            let regular = (0..mesh.face_count())
                .filter(|&f| regular_window(&mesh, f).is_some())
                .count();
            assert!(regular > 0 && regular < mesh.face_count(), "{regular}");
            for (a, b) in fast.iter().zip(&slow) {
                for d in 0..3 {
                    assert!((a[d] - b[d]).abs() < 1e-12, "{a:?} {b:?}");
                }
            }
            mesh = topology::split(&mesh, fast).expect("split");
        }
    }
}
