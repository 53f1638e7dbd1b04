//! The fast paths of regular neighbourhoods, with stencils made once from the general path's
//! chart of a grid: a quad of an even `ν = 2` scheme whose 4×4 grid window is all there (its
//! four new vertices summed from one gather), and a corner of an odd `ν = 1` scheme whose vertex
//! is interior with four quads (its 3×3 window in the corner's own frame, where every corner
//! has the same nine weights).
//!
//! Whatever is not regular goes by its chart after the regular part, its shapes fitted first
//! in seed order (as [`MeshScheme::fit_shapes_in_order`] says why).

use std::collections::HashMap;
use std::sync::{Arc, Mutex};

use rayon::prelude::*;

use super::super::chart::{ChartBuilder, Seed};
use super::super::{NONE, PolyMesh};
use super::MeshScheme;
use crate::error::SchemeError;
use crate::scheme::lock;
use crate::vec3::{dot, sub};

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
        cached(&self.regular, self.level_key(level), || {
            self.make_regular_stencils(level)
        })
    }

    fn make_regular_stencils(&self, level: u32) -> Result<RegularStencils, SchemeError> {
        let grid = flat_grid(4)?;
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
        Ok(RegularStencils { weights })
    }
}

/// The open `n × n` grid mesh with vertex `i` at `(i / n, i % n, 0)`.
fn flat_grid(n: usize) -> Result<PolyMesh, SchemeError> {
    let points = (0..n * n)
        .map(|i| [(i / n) as f64, (i % n) as f64, 0.0])
        .collect();
    super::super::shapes::grid_mesh(n, n, points, false, false)
}

/// The entry of `key` in `cache`, made by `make` if there is none (the first one made wins,
/// so that every user reads the same numbers to the bit).
fn cached<T>(
    cache: &Mutex<HashMap<u32, Arc<T>>>,
    key: u32,
    make: impl FnOnce() -> Result<T, SchemeError>,
) -> Result<Arc<T>, SchemeError> {
    if let Some(r) = lock(cache).get(&key) {
        return Ok(r.clone());
    }
    let made = make()?;
    Ok(lock(cache)
        .entry(key)
        .or_insert_with(|| Arc::new(made))
        .clone())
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
    let face_of = &mesh.connectivity().face_of;
    window_with(mesh, f, |h| {
        let g = face_of[h as usize] as usize;
        let a = face_start[g];
        (face_start[g + 1] - a == 4).then_some(a)
    })
}

/// For each corner of `mesh`, the first corner of its face if that face is a quad, else
/// [`NONE`]: what [`regular_window`] looks up for each neighbour, read once per corner.
pub(super) struct QuadStarts(Vec<u32>);

impl QuadStarts {
    /// The quad starts of the corners of `mesh`.
    pub(super) fn new(mesh: &PolyMesh) -> Result<Self, SchemeError> {
        let (face_start, face_of) = (mesh.face_starts(), &mesh.connectivity().face_of);
        let mut starts = crate::curve::buffer(mesh.corner_count())?;
        starts.par_extend(face_of.par_iter().map(|&g| {
            let a = face_start[g as usize];
            if face_start[g as usize + 1] - a == 4 {
                a
            } else {
                NONE
            }
        }));
        Ok(QuadStarts(starts))
    }

    /// [`regular_window`] of face `f` of the mesh these starts were read off.
    pub(super) fn window(&self, mesh: &PolyMesh, f: usize) -> Option<[u32; 16]> {
        window_with(mesh, f, |h| Some(self.0[h as usize]).filter(|&a| a != NONE))
    }
}

/// [`regular_window`] with `quad(h)` the first corner of `h`'s face if it is a quad.
#[inline]
fn window_with(mesh: &PolyMesh, f: usize, quad: impl Fn(u32) -> Option<u32>) -> Option<[u32; 16]> {
    let face_start = mesh.face_starts();
    let (s, e) = (face_start[f], face_start[f + 1]);
    if e - s != 4 {
        return None;
    }
    let conn = mesh.connectivity();
    let (twin, corners) = (conn.twin.as_slice(), mesh.corners());
    let step = |a: u32, h: u32, k: u32| a + ((h - a + k) & 3);
    // For each corner: g_i's half-edge into c_i's successor reversed (t_i) and its quad start.
    let t: [u32; 4] = std::array::from_fn(|i| twin[s as usize + i]);
    if t.contains(&NONE) {
        return None;
    }
    let a = [quad(t[0])?, quad(t[1])?, quad(t[2])?, quad(t[3])?];
    // By corner: the cells of P_i and of R^i (0, −1), R^i (−1, −1), R^i (−1, 0) about it.
    const CELLS: [[usize; 4]; 4] = [[5, 4, 0, 1], [9, 13, 12, 8], [10, 11, 15, 14], [6, 2, 3, 7]];
    let mut cells = [0u32; 16];
    for (i, [own, side, diagonal, before]) in CELLS.into_iter().enumerate() {
        let p = (i + 3) & 3;
        // g_i = [c_{i+1}, c_i, x, y]: t = c_{i+1} → c_i, then c_i → x.
        let u = twin[step(a[i], t[i], 1) as usize];
        if u == NONE {
            return None;
        }
        // d_i = [x, c_i, z, w]: u = x → c_i; its edge c_i → z must be g_{i−1}'s y' → c_i.
        let b = quad(u)?;
        let y = step(a[p], t[p], 3);
        if twin[step(b, u, 1) as usize] != y {
            return None;
        }
        cells[own] = corners[s as usize + i];
        cells[side] = corners[step(a[i], t[i], 2) as usize];
        cells[diagonal] = corners[step(b, u, 3) as usize];
        cells[before] = corners[y as usize];
    }
    Some(cells)
}

/// `Σ_k weights[k] · old[vertices[k]]`, in this order (the order [`super::LevelStencils`]
/// adds in, so both give the same bits).
#[inline]
pub(super) fn stencil_sum(old: &[[f64; 3]], vertices: &[u32], weights: &[f64]) -> [f64; 3] {
    let mut p = [0.0; 3];
    for (&v, &w) in vertices.iter().zip(weights) {
        let q = old[v as usize];
        p[0] += w * q[0];
        p[1] += w * q[1];
        p[2] += w * q[2];
    }
    p
}

/// Corners per task of [`fill_faces`]: runs of whole faces, long enough that a task's start
/// costs little next to it.
const RUN_CORNERS: usize = 4096;

/// Sizes `out` to one new vertex per corner of `mesh` and calls `fill(f, points, seeds)` for
/// every face `f`, `points` the new vertices of its corners (`out[face_start[f]..][..n_f]`),
/// the faces in runs of about [`RUN_CORNERS`] corners on the pool. Returns what the calls
/// pushed onto `seeds` (the charts left to do), ascending and once each.
fn fill_faces(
    mesh: &PolyMesh,
    out: &mut Vec<[f64; 3]>,
    fill: impl Fn(usize, &mut [[f64; 3]], &mut Vec<u32>) + Sync,
) -> Vec<u32> {
    let face_start = mesh.face_starts();
    out.clear();
    out.par_extend(rayon::iter::repeat_n([0.0; 3], mesh.corner_count()));
    let mut runs = Vec::new();
    let mut rest = out.as_mut_slice();
    let mut f0 = 0;
    while f0 < mesh.face_count() {
        let end = face_start[f0] as usize + RUN_CORNERS;
        let f1 = face_start[..mesh.face_count()]
            .partition_point(|&s| (s as usize) < end)
            .max(f0 + 1);
        let (run, tail) =
            std::mem::take(&mut rest).split_at_mut((face_start[f1] - face_start[f0]) as usize);
        runs.push((f0..f1, run));
        rest = tail;
        f0 = f1;
    }
    let seeds: Vec<Vec<u32>> = runs
        .into_par_iter()
        .map(|(faces, run)| {
            let mut seeds = Vec::new();
            let base = face_start[faces.start];
            for f in faces {
                let (a, b) = (face_start[f] - base, face_start[f + 1] - base);
                fill(f, &mut run[a as usize..b as usize], &mut seeds);
            }
            seeds
        })
        .collect();
    let mut seeds = seeds.concat();
    seeds.sort_unstable();
    seeds.dedup();
    seeds
}

/// New vertices of one chart: the corner each is made for, and its position.
type NewVertices = Vec<(u32, [f64; 3])>;

/// Fills the new vertices of the charts of `seeds` into `out` (their shapes fitted in seed
/// order first).
fn fill_charts(
    scheme: &MeshScheme,
    mesh: &PolyMesh,
    level: u32,
    seeds: &[u32],
    seed: impl Fn(u32) -> Seed + Sync,
    out: &mut [[f64; 3]],
) -> Result<(), SchemeError> {
    scheme.fit_shapes_in_order(mesh, level, seeds)?;
    let old = mesh.vertices();
    let filled: Vec<Result<NewVertices, SchemeError>> = seeds
        .par_iter()
        .map_init(ChartBuilder::default, |builder, &i| {
            let (vertices, targets, shape) = scheme.shape(builder, mesh, seed(i), level)?;
            Ok(targets
                .iter()
                .zip(shape.iter())
                .map(|(&c, s)| (c, stencil_sum(old, &vertices, &s.weights)))
                .collect())
        })
        .collect();
    for points in filled {
        for (c, p) in points? {
            out[c as usize] = p;
        }
    }
    Ok(())
}

/// One linear step of an even `ν = 2` scheme: regular quads by [`RegularStencils`] straight
/// from their 4×4 window, every other face by its chart. The new vertices of a face are its
/// corners, computed in corner order (each thread keeps the window of the face it is in).
pub(super) fn regular_step(
    scheme: &MeshScheme,
    mesh: &PolyMesh,
    regular: &RegularStencils,
    level: u32,
    out: &mut Vec<[f64; 3]>,
) -> Result<(), SchemeError> {
    let old = mesh.vertices();
    // Σ_cell w[k][cell] · old[cells[cell]] for the four corners k, in cell order as
    // `stencil_sum` adds (the same bits), the corners side by side.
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
    // The faces that are not regular quads are done by their charts afterwards.
    let quads = QuadStarts::new(mesh)?;
    let irregular = fill_faces(mesh, out, |f, points, irregular| {
        match quads.window(mesh, f) {
            Some(cells) => points.copy_from_slice(&four(&cells)),
            None => irregular.push(f as u32),
        }
    });
    fill_charts(scheme, mesh, level, &irregular, Seed::Face, out)
}

/// The nine weights of a new vertex of an odd `ν = 1` scheme whose vertex is interior with
/// four quads, by cell `(x + 1) · 3 + (y + 1)`, `x, y ∈ −1…1`, in the frame of its corner `c`
/// (see [`vertex_window`]).
#[derive(Clone, Debug)]
pub(super) struct VertexStencil {
    pub(super) weights: [f64; 9],
}

impl MeshScheme {
    /// The stencil of regular vertices at `level`, made once from the chart of the middle
    /// vertex of a 3×3 grid (so it is the general path's stencil of one of its corners, in
    /// grid order; the other corners' are its turns, equal to rounding).
    pub(super) fn vertex_stencil(&self, level: u32) -> Result<Arc<VertexStencil>, SchemeError> {
        cached(&self.regular_vertex, self.level_key(level), || {
            self.make_vertex_stencil(level)
        })
    }

    fn make_vertex_stencil(&self, level: u32) -> Result<VertexStencil, SchemeError> {
        let grid = flat_grid(3)?;
        let mut builder = ChartBuilder::default();
        let (vertices, targets, shape) = self.shape(&mut builder, &grid, Seed::Vertex(4), level)?;
        let at = |v: u32| grid.vertices()[v as usize];
        let c = targets[0];
        let o = at(4);
        // The corner's frame: x along the edge to the next corner, y to the previous one.
        let x = sub(at(grid.vertex_of(grid.next(c))), o);
        let y = sub(at(grid.vertex_of(grid.prev(c))), o);
        let mut weights = [0.0; 9];
        for (&v, &w) in vertices.iter().zip(&shape[0].weights) {
            let d = sub(at(v), o);
            let (u, t) = (dot(d, x).round() as i64, dot(d, y).round() as i64);
            weights[((u + 1) * 3 + (t + 1)).clamp(0, 8) as usize] = w;
        }
        Ok(VertexStencil { weights })
    }
}

/// The 3×3 window of the vertex `v` of corner `c` in `c`'s frame, by cell as
/// [`VertexStencil`], or `None` unless `v` is interior with four quads.
///
/// With `h_0 = c` and `h_{j+1} = twin(prev(h_j))` the corners about `v` counter-clockwise, each
/// in a quad `[v, E_j, D_j, E_{j+1}]`, the frame has `E_0` at `(1, 0)`, `E_1` at `(0, 1)`, so
/// `D_0` at `(1, 1)`, and each next quad a quarter turn on.
pub(super) fn vertex_window(mesh: &PolyMesh, c: u32) -> Option<[u32; 9]> {
    let face_start = mesh.face_starts();
    let conn = mesh.connectivity();
    let (twin, face_of, corners) = (&conn.twin, &conn.face_of, mesh.corners());
    // By quad about v: the cells of E_j and D_j.
    const CELLS: [(usize, usize); 4] = [(7, 8), (5, 2), (1, 0), (3, 6)];
    let mut cells = [0u32; 9];
    cells[4] = corners[c as usize];
    let mut h = c;
    for (e, d) in CELLS {
        let g = face_of[h as usize] as usize;
        let a = face_start[g];
        if face_start[g + 1] - a != 4 {
            return None;
        }
        let step = |k: u32| a + (h - a + k) % 4;
        cells[e] = corners[step(1) as usize];
        cells[d] = corners[step(2) as usize];
        h = twin[step(3) as usize];
        if h == NONE {
            return None;
        }
    }
    (h == c).then_some(cells)
}

/// The corners of vertex `v` with their windows ([`vertex_window`]), counter-clockwise from
/// its first outgoing half-edge, or `None` unless `v` is interior with four quads.
pub(super) fn vertex_windows(mesh: &PolyMesh, v: u32) -> Option<[(u32, [u32; 9]); 4]> {
    let conn = mesh.connectivity();
    let mut h = conn.vertex_out[v as usize];
    let mut out = [(0u32, [0u32; 9]); 4];
    for slot in &mut out {
        *slot = (h, vertex_window(mesh, h)?);
        h = conn.twin[mesh.prev(h) as usize];
    }
    Some(out)
}

/// One linear step of an odd `ν = 1` scheme: the new vertex of each corner whose vertex is
/// interior with four quads by [`VertexStencil`] from its 3×3 window, every other vertex's by
/// its chart.
pub(super) fn vertex_step(
    scheme: &MeshScheme,
    mesh: &PolyMesh,
    stencil: &VertexStencil,
    level: u32,
    out: &mut Vec<[f64; 3]>,
) -> Result<(), SchemeError> {
    let old = mesh.vertices();
    let face_start = mesh.face_starts();
    let map: [[usize; 9]; 4] = std::array::from_fn(corner_cells);
    let quads = QuadStarts::new(mesh)?;
    let irregular = fill_faces(mesh, out, |f, points, irregular| {
        // A regular quad's 4×4 window holds the 3×3 windows of all four corners: one walk
        // for the face instead of one for each corner.
        let window = quads.window(mesh, f);
        let first = face_start[f];
        for (i, p) in points.iter_mut().enumerate() {
            let c = first + i as u32;
            let cells = match window {
                Some(w) => Some(map[i].map(|k| w[k])),
                None => vertex_window(mesh, c),
            };
            match cells {
                Some(cells) => *p = stencil_sum(old, &cells, &stencil.weights),
                None => irregular.push(mesh.vertex_of(c)),
            }
        }
    });
    fill_charts(scheme, mesh, level, &irregular, Seed::Vertex, out)
}

/// For corner `i` of a quad, the cell of its 4×4 window ([`RegularStencils`]: the corners at
/// `(0, 0), (1, 0), (1, 1), (0, 1)`) of each cell `(u, t)` of the corner's 3×3 window
/// ([`vertex_window`]): the point `P_i + u (P_{i+1} − P_i) + t (P_{i−1} − P_i)`.
fn corner_cells(i: usize) -> [usize; 9] {
    const P: [(i64, i64); 4] = [(0, 0), (1, 0), (1, 1), (0, 1)];
    let (o, next, prev) = (P[i], P[(i + 1) % 4], P[(i + 3) % 4]);
    std::array::from_fn(|cell| {
        let (u, t) = (cell as i64 / 3 - 1, cell as i64 % 3 - 1);
        let x = o.0 + u * (next.0 - o.0) + t * (prev.0 - o.0);
        let y = o.1 + u * (next.1 - o.1) + t * (prev.1 - o.1);
        ((x + 1) * 4 + (y + 1)) as usize
    })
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

    /// A fast step of `scheme`, fetching its regular stencils.
    type Step = fn(&MeshScheme, &PolyMesh, u32, &mut Vec<[f64; 3]>) -> Result<(), SchemeError>;

    fn scheme(window: WindowKind, nu: usize, degree: usize) -> MeshScheme {
        MeshScheme::new(SurfaceParams {
            curve: crate::SchemeParams::default()
                .with_window(window)
                .with_nu(nu)
                .with_degree(degree),
            ..SurfaceParams::default()
        })
        .expect("scheme")
    }

    /// `step` against every seed's own chart over three levels of a sphere whose
    /// extraordinary vertices leave both kinds of neighbourhood (`regular`: how many of how
    /// many neighbourhoods go by the fast path).
    fn fast_step_matches_the_charts(
        scheme: &MeshScheme,
        step: Step,
        regular: impl Fn(&PolyMesh) -> (usize, usize),
    ) {
        let mut mesh = shapes::quad_sphere(4).expect("sphere");
        for level in 0..3 {
            let mut fast = Vec::new();
            step(scheme, &mesh, level, &mut fast).expect("fast step");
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
            let (some, all) = regular(&mesh);
            assert!(some > 0 && some < all, "{some} of {all}");
            for (a, b) in fast.iter().zip(&slow) {
                for d in 0..3 {
                    assert!((a[d] - b[d]).abs() < 1e-12, "{a:?} {b:?}");
                }
            }
            mesh = topology::split(&mesh, fast).expect("split");
        }
    }

    /// The regular shortcut of even `ν = 2` schemes (windows found by walking four quads).
    #[test]
    fn regular_windows_give_the_charts_stencils() {
        let step: Step = |scheme, mesh, level, out| {
            let rule = scheme.regular_stencils(level)?;
            regular_step(scheme, mesh, &rule, level, out)
        };
        fast_step_matches_the_charts(&scheme(WindowKind::Even, 2, 2), step, |mesh| {
            let faces = mesh.face_count();
            let regular = (0..faces)
                .filter(|&f| regular_window(mesh, f).is_some())
                .count();
            (regular, faces)
        });
    }

    /// The odd `ν = 1` shortcut (each corner's 3×3 window in its own frame, one stencil for
    /// all).
    #[test]
    fn vertex_windows_give_the_charts_stencils() {
        for degree in [1, 2] {
            let step: Step = |scheme, mesh, level, out| {
                let rule = scheme.vertex_stencil(level)?;
                vertex_step(scheme, mesh, &rule, level, out)
            };
            fast_step_matches_the_charts(&scheme(WindowKind::Odd, 1, degree), step, |mesh| {
                let corners = mesh.corner_count() as u32;
                let regular = (0..corners)
                    .filter(|&c| vertex_window(mesh, c).is_some())
                    .count();
                (regular, corners as usize)
            });
        }
    }

    /// The 3×3 windows read off a regular quad's 4×4 window are the ones walked from each
    /// corner, cell for cell (so both give the same sums, bit for bit).
    #[test]
    fn corner_windows_inside_quad_windows_are_the_walked_ones() {
        let sphere = shapes::quad_sphere(4).expect("sphere");
        let mesh = topology::split(&sphere, vec![[0.0; 3]; sphere.corner_count()]).expect("split");
        let map: [[usize; 9]; 4] = std::array::from_fn(corner_cells);
        let mut checked = 0;
        for f in 0..mesh.face_count() {
            let Some(w) = regular_window(&mesh, f) else {
                continue;
            };
            for (k, c) in mesh.face_range(f).enumerate() {
                assert_eq!(Some(map[k].map(|i| w[i])), vertex_window(&mesh, c as u32));
                checked += 1;
            }
        }
        assert!(checked > 1000, "{checked}");
    }

    /// The windows the fast steps find with the quad starts read once are the ones walked
    /// with the faces' sizes, face for face (regular or not), on cages with triangles,
    /// pentagons, boundaries and valence-3 vertices and on their splits.
    #[test]
    fn quad_starts_give_the_walked_windows() {
        let mut regular = 0;
        for cage in [
            shapes::quad_sphere(3).expect("sphere"),
            shapes::pentagonal_prism(),
            shapes::open_box(),
        ] {
            let once = topology::split(&cage, vec![[0.0; 3]; cage.corner_count()]).expect("split");
            let twice = topology::split(&once, vec![[0.0; 3]; once.corner_count()]).expect("split");
            for mesh in [cage, once, twice] {
                let quads = QuadStarts::new(&mesh).expect("starts");
                for f in 0..mesh.face_count() {
                    let walked = regular_window(&mesh, f);
                    assert_eq!(quads.window(&mesh, f), walked, "face {f}");
                    regular += usize::from(walked.is_some());
                }
            }
        }
        assert!(regular > 500, "{regular}");
    }

    /// On a flat grid each window cell `(x, y)` sits at `x` times the corner's edge to its
    /// next corner plus `y` times the edge to its previous one.
    #[test]
    fn vertex_windows_are_laid_out_in_the_corners_frame() {
        let points = (0..25)
            .map(|i| [(i / 5) as f64, (i % 5) as f64, 0.0])
            .collect();
        let grid = shapes::grid_mesh(5, 5, points, false, false).expect("grid");
        let at = |v: u32| grid.vertices()[v as usize];
        let mut regular = 0;
        for c in 0..grid.corner_count() as u32 {
            let Some(cells) = vertex_window(&grid, c) else {
                continue;
            };
            regular += 1;
            let o = at(grid.vertex_of(c));
            let ex = crate::vec3::sub(at(grid.vertex_of(grid.next(c))), o);
            let ey = crate::vec3::sub(at(grid.vertex_of(grid.prev(c))), o);
            for (cell, &v) in cells.iter().enumerate() {
                let (x, y) = ((cell / 3) as f64 - 1.0, (cell % 3) as f64 - 1.0);
                let want: [f64; 3] = std::array::from_fn(|d| o[d] + x * ex[d] + y * ey[d]);
                assert_eq!(at(v), want, "corner {c}, cell {cell}");
            }
        }
        // The nine interior vertices, four corners each.
        assert_eq!(regular, 36);
    }
}
