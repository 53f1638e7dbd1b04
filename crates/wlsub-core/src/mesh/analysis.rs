//! The local subdivision matrix around an `N`-gon face, its eigenvalues, and Reif's necessary
//! conditions for a C¹ limit.
//!
//! After one step every vertex has valence 4, so the only extraordinary elements are faces that
//! are not quads. The neighbourhood of an `N`-gon is then the dual of a valence-`N` vertex of a
//! quad mesh: `N` quarter planes glued along their edges, each holding the vertices
//! `(s, a, b)`, `a, b ≥ 0`, at `(a + ½, b + ½)` of quarter plane `s`; the `N`-gon joins the
//! vertices `(s, 0, 0)`. A step halves the spacing: the new vertex of corner `v = (s, a, b)` of
//! the face centred at `(i, j)` (in `v`'s quarter plane) is `(s, a + i, b + j)`. The local
//! subdivision matrix `S` maps the vertices with `a, b < M` to the same set one level finer,
//! with `M` the smallest size for which the new ones read only old ones of the set. Its
//! eigenvalues, sorted by descending modulus, decide the limit at the face's centre: Reif's
//! necessary conditions for C¹ are `λ₀ = 1` simple, `λ₁ = λ₂` real and `|λ₃| < λ₁`.
//!
//! Row `(s·M + a)·M + b` of `S` is vertex `(s, a, b)`: sector by sector, so that `S`, which
//! commutes with the turn of the sectors, is block circulant, `S_{s,t} = C_{t−s}`. Its
//! eigenvalues are those of the Fourier blocks `B_k = Σ_t C_t ω^{tk}`, `ω = e^{2πi/N}`, the
//! eigenvectors of block `k` turning by `ω^k` from a sector to the next: the rotational
//! frequency `k`. A regular characteristic map (Peters and Reif) needs the subdominant pair of
//! frequency 1; of frequency `k > 1` the map winds `k` times about the centre and the limit is
//! not C¹ there, though Reif's conditions hold.

use std::collections::HashMap;

use nalgebra::linalg::Schur;
use nalgebra::{Complex, DMatrix};

use super::{MeshScheme, PolyMesh};
use crate::error::SchemeError;

/// The most face sides the analysis accepts.
pub const MAX_FACE_SIDES: usize = 64;

/// A cage of one `N`-gon in quarter planes of `k × k` vertices, with each vertex's label.
#[derive(Clone, Debug)]
pub struct NgonCage {
    /// The mesh (vertex positions on the polar layout of the quarter planes, in `z = 0`).
    pub mesh: PolyMesh,
    /// `(s, a, b)` of each vertex.
    pub labels: Vec<(usize, usize, usize)>,
    /// For each face corner, the centre `(i, j)` of its face in its vertex's quarter plane.
    pub corner_centres: Vec<(usize, usize)>,
}

/// The stencils of the new vertices of an `N`-gon whose vertices all have valence 4 (as after
/// one step), on the old vertices they read.
#[derive(Clone, Debug, PartialEq)]
pub struct NgonMask {
    /// The old vertices read, as `[s, a, b]` (module docs), sorted.
    pub vertices: Vec<[usize; 3]>,
    /// Per corner `s` of the `N`-gon, the weight of each of `vertices` in its new vertex.
    pub stencils: Vec<Vec<f64>>,
    /// How many of the stencils were fitted with a lower degree than asked.
    pub reduced: usize,
}

/// How [`NgonMask::vertices`] are labelled (the text `wlsub mask --mesh --json` prints).
pub const NGON_VERTEX_ORDER: &str = "[s, a, b]: the vertex at (a + 1/2, b + 1/2) of quarter plane s (s = 0…N-1 counter-clockwise); the N-gon's corners are [s, 0, 0]; corner s's new vertex lies towards the centre from [s, 0, 0]";

impl NgonMask {
    /// The mask as `wlsub mask --mesh --json` prints it: `scheme`, `face_sides`, `level`,
    /// `vertex_order`, `vertices` and one `{corner, weights}` per corner in `stencils`.
    pub fn to_json(&self, scheme: &MeshScheme, level: u32) -> serde_json::Value {
        serde_json::json!({
            "scheme": scheme.params().describe(),
            "face_sides": self.stencils.len(),
            "level": level,
            "vertex_order": NGON_VERTEX_ORDER,
            "vertices": self.vertices,
            "stencils": self.stencils.iter().enumerate()
                // `x + 0.0` writes an exact zero as 0, not -0.
                .map(|(s, w)| {
                    let w: Vec<f64> = w.iter().map(|x| x + 0.0).collect();
                    serde_json::json!({"corner": s, "weights": w})
                })
                .collect::<Vec<_>>(),
            "warnings": self.warnings(scheme, level),
        })
    }

    /// What to tell the user about these stencils: how many were fitted with a lower degree
    /// (the shapes at the edge of the cage they are read off do not count), and what the
    /// rules of regular neighbourhoods at `level` warn of (negative weights, conditioning).
    pub fn warnings(&self, scheme: &MeshScheme, level: u32) -> Vec<String> {
        ngon_warnings(scheme, self.reduced, level)
    }
}

/// What the mask and the analysis about an `N`-gon say: how many of their own stencils were
/// fitted with a lower degree, and what the rules of regular neighbourhoods at `level` warn of.
fn ngon_warnings(scheme: &MeshScheme, reduced: usize, level: u32) -> Vec<String> {
    let mut out: Vec<String> = scheme
        .reduced_warning_of(reduced as u64)
        .into_iter()
        .collect();
    out.extend(scheme.rule_warnings(level, 1));
    out
}

/// The largest `ν` the mask and the analysis about an `N`-gon take: their neighbourhood grows
/// with `ν` (`ν = 8` took a minute and 1.5 GB about a 64-gon); refining a mesh takes any.
pub const MAX_ANALYSIS_NU: usize = 4;

/// The most rows of a local subdivision matrix whose eigenvalues are computed (dense: about a
/// second at this size on one core).
pub const MAX_ANALYSIS_DIM: usize = 1024;

fn check_analysis_nu(scheme: &MeshScheme, what: &str) -> Result<(), SchemeError> {
    let nu = scheme.window().nu;
    if nu > MAX_ANALYSIS_NU {
        return Err(SchemeError::InvalidParameter(format!(
            "the mesh {what} takes ν ≤ {MAX_ANALYSIS_NU} (its neighbourhood grows with ν), got {nu}"
        )));
    }
    Ok(())
}

/// The stencils of the new vertices of an `n`-gon face at `level` (see [`NgonMask`]).
pub fn ngon_mask(scheme: &MeshScheme, n: usize, level: u32) -> Result<NgonMask, SchemeError> {
    check_analysis_nu(scheme, "mask")?;
    let cage = ngon_cage(n, 2 * scheme.window().nu + 4)?;
    let stencils = scheme.level_stencils(&cage.mesh, level)?;
    let mut support: Vec<usize> = (0..n)
        .flat_map(|c| stencils.stencil(c).0.iter().map(|&v| v as usize))
        .collect();
    support.sort_by_key(|&v| cage.labels[v]);
    support.dedup();
    let weights = (0..n)
        .map(|c| {
            let (idx, w) = stencils.stencil(c);
            support
                .iter()
                .map(|&v| {
                    idx.iter()
                        .zip(w)
                        .filter(|(i, _)| **i as usize == v)
                        .map(|(_, w)| *w)
                        .sum()
                })
                .collect()
        })
        .collect();
    let vertices = support
        .iter()
        .map(|&v| {
            let (s, a, b) = cage.labels[v];
            [s, a, b]
        })
        .collect();
    Ok(NgonMask {
        vertices,
        stencils: weights,
        reduced: (0..n).filter(|&c| stencils.is_reduced(c)).count(),
    })
}

/// The cage of an `n`-gon face surrounded by quads (module docs), `k` vertices a side.
pub fn ngon_cage(n: usize, k: usize) -> Result<NgonCage, SchemeError> {
    if !(3..=MAX_FACE_SIDES).contains(&n) {
        return Err(SchemeError::InvalidParameter(format!(
            "the face must have between 3 and {MAX_FACE_SIDES} sides, got {n}"
        )));
    }
    let k = k.max(2);
    let id = |s: usize, a: usize, b: usize| ((s % n) * k * k + a * k + b) as u32;
    let mut labels = Vec::with_capacity(n * k * k);
    let mut vertices = Vec::with_capacity(n * k * k);
    for s in 0..n {
        for a in 0..k {
            for b in 0..k {
                labels.push((s, a, b));
                let (x, y) = (a as f64 + 0.5, b as f64 + 0.5);
                let theta = std::f64::consts::TAU
                    * (s as f64 + y.atan2(x) / std::f64::consts::FRAC_PI_2)
                    / n as f64;
                let r = x.hypot(y);
                vertices.push([r * theta.cos(), r * theta.sin(), 0.0]);
            }
        }
    }
    let mut faces = Vec::new();
    let mut centres: Vec<Vec<(usize, usize)>> = Vec::new();
    faces.push((0..n).map(|s| id(s, 0, 0)).collect::<Vec<_>>());
    centres.push(vec![(0, 0); n]);
    for s in 0..n {
        for a in 0..k - 1 {
            for b in 0..k - 1 {
                faces.push(vec![
                    id(s, a, b),
                    id(s, a + 1, b),
                    id(s, a + 1, b + 1),
                    id(s, a, b + 1),
                ]);
                centres.push(vec![(a + 1, b + 1); 4]);
            }
        }
        let p = (s + n - 1) % n;
        for i in 1..k {
            faces.push(vec![
                id(p, 0, i - 1),
                id(p, 0, i),
                id(s, i, 0),
                id(s, i - 1, 0),
            ]);
            centres.push(vec![(0, i), (0, i), (i, 0), (i, 0)]);
        }
    }
    let mesh = PolyMesh::new(vertices, &faces)?;
    // Validation keeps the corner order of consistently wound faces.
    let corner_centres = centres.into_iter().flatten().collect();
    Ok(NgonCage {
        mesh,
        labels,
        corner_centres,
    })
}

/// The local subdivision matrix around an `N`-gon face and its leading eigenvalues.
#[derive(Clone, Debug, PartialEq)]
pub struct NgonAnalysis {
    /// `N`.
    pub face_sides: usize,
    /// The quarter planes' size `M` of the invariant neighbourhood (`N M²` vertices).
    pub size: usize,
    /// The matrix, rows and columns in label order `(s, a, b)`.
    pub matrix: DMatrix<f64>,
    /// All eigenvalues `(re, im)`, descending modulus (ties: larger real part first).
    pub eigenvalues: Vec<(f64, f64)>,
    /// How many of the matrix's rows come from stencils fitted with a lower degree than asked.
    pub reduced: usize,
}

/// The tolerance of the eigenvalue tests (equal, real, one).
pub const EIGEN_TOLERANCE: f64 = 1e-7;

/// The eigenvalues `wlsub analyze --mesh` reports (the leading ones, by descending modulus).
pub const LEADING_EIGENVALUES: usize = 12;

/// The level a mesh scheme is analysed at by default: its stationary limit (a level where the
/// non-stationary weights' `cos(d / 2^k)` is 1), or 0 for stationary schemes.
pub fn default_analysis_level(scheme: &MeshScheme) -> u32 {
    if scheme.params().curve.is_non_stationary() {
        64
    } else {
        0
    }
}

impl NgonAnalysis {
    /// The analysis as `wlsub analyze --mesh --json` prints it: `scheme`, `face_sides`,
    /// `level`, `matrix_size`, and the [`LEADING_EIGENVALUES`] (`eigenvalues` real parts,
    /// `eigenvalues_imag`, `moduli`) and `c1_candidate`.
    pub fn to_json(&self, scheme: &MeshScheme, level: u32) -> serde_json::Value {
        let leading = self.leading();
        serde_json::json!({
            "scheme": scheme.params().describe(),
            "face_sides": self.face_sides,
            "level": level,
            "matrix_size": self.matrix.nrows(),
            "eigenvalues": leading.iter().map(|e| e.0).collect::<Vec<_>>(),
            "eigenvalues_imag": leading.iter().map(|e| e.1).collect::<Vec<_>>(),
            "moduli": leading.iter().map(|e| e.0.hypot(e.1)).collect::<Vec<_>>(),
            "c1_candidate": self.c1_candidate(),
            "subdominant_frequency": self.subdominant_frequency(),
            "matrix_vertices": self.matrix_vertices(),
            "warnings": self.warnings(scheme, level),
        })
    }

    /// What to tell the user about the matrix: how many of its rows' stencils were fitted with
    /// a lower degree (the shapes at the edge of the cage it is read off do not count), and
    /// what the rules of regular neighbourhoods at `level` warn of.
    pub fn warnings(&self, scheme: &MeshScheme, level: u32) -> Vec<String> {
        ngon_warnings(scheme, self.reduced, level)
    }

    /// The vertex `[s, a, b]` (module docs) of each row and column of the matrix, in order.
    pub fn matrix_vertices(&self) -> Vec<[usize; 3]> {
        let side = self.size;
        (0..self.matrix.nrows())
            .map(|r| [r / (side * side), r / side % side, r % side])
            .collect()
    }

    /// The matrix as rows, for JSON.
    pub fn matrix_rows(&self) -> Vec<Vec<f64>> {
        self.matrix
            .row_iter()
            .map(|r| r.iter().copied().collect())
            .collect()
    }

    /// The rotational frequency `k` (`0 ≤ k ≤ N/2`, `k` and `N − k` being one pair) of the
    /// subdominant eigenvalue `λ₁` (module docs): the Fourier block `B_k` for which `λ₁` is an
    /// eigenvalue, by the least singular value of `B_k − λ₁ I`. `None` when `λ₁` is not real or
    /// no block has it to `1e-6`.
    pub fn subdominant_frequency(&self) -> Option<usize> {
        let &(lambda, im) = self.eigenvalues.get(1)?;
        if im.abs() > EIGEN_TOLERANCE {
            return None;
        }
        let (n, m) = (self.face_sides, self.size * self.size);
        if n == 0 || self.matrix.nrows() != n * m {
            return None;
        }
        let turn = std::f64::consts::TAU / n as f64;
        // `B_k − λ₁ I = A + iB` as the real `[[A, −B], [B, A]]`, whose singular values are
        // those of the complex block, each twice (and so get the checked SVD).
        let gap = |k: usize| {
            let mut real = DMatrix::<f64>::zeros(2 * m, 2 * m);
            for i in 0..m {
                for j in 0..m {
                    let mut sum = Complex::new(0.0, 0.0);
                    for t in 0..n {
                        let w = Complex::from_polar(1.0, turn * (t * k) as f64);
                        sum += w * self.matrix[(i, t * m + j)];
                    }
                    if i == j {
                        sum -= lambda;
                    }
                    real[(i, j)] = sum.re;
                    real[(i + m, j + m)] = sum.re;
                    real[(i, j + m)] = -sum.im;
                    real[(i + m, j)] = sum.im;
                }
            }
            crate::svd::singular_values(real).map_or(f64::INFINITY, |s| s.min())
        };
        let (k, least) = (0..=n / 2)
            .map(|k| (k, gap(k)))
            .min_by(|a, b| a.1.total_cmp(&b.1))?;
        (least <= 1e-6 * (1.0 + lambda.abs())).then_some(k)
    }

    /// The [`LEADING_EIGENVALUES`] eigenvalues (all of them if there are fewer).
    pub fn leading(&self) -> &[(f64, f64)] {
        &self.eigenvalues[..self.eigenvalues.len().min(LEADING_EIGENVALUES)]
    }

    /// Reif's necessary conditions for C¹: `λ₀ = 1` simple, `λ₁ = λ₂` real and `|λ₃| < λ₁`.
    pub fn c1_candidate(&self) -> bool {
        let e = &self.eigenvalues;
        if e.len() < 4 {
            return false;
        }
        let t = EIGEN_TOLERANCE;
        let modulus = |z: (f64, f64)| z.0.hypot(z.1);
        let one = (e[0].0 - 1.0).abs() < t && e[0].1.abs() < t;
        let simple = modulus(e[1]) < 1.0 - t;
        let real = e[1].1.abs() < t && e[2].1.abs() < t && e[1].0 > t;
        let equal = (e[1].0 - e[2].0).abs() < t;
        let gap = modulus(e[3]) < e[1].0 - t;
        one && simple && real && equal && gap
    }
}

/// The local subdivision matrix of `scheme` around an `n`-gon at `level` (module docs).
pub fn analyze_ngon(
    scheme: &MeshScheme,
    n: usize,
    level: u32,
) -> Result<NgonAnalysis, SchemeError> {
    check_analysis_nu(scheme, "analysis")?;
    let nu = scheme.window().nu;
    let too_large = || {
        SchemeError::InvalidParameter(format!(
            "the subdivision matrix about a {n}-gon for ν = {nu} would have more than \
             {MAX_ANALYSIS_DIM} rows (its eigenvalues would take minutes): use fewer face \
             sides or a smaller ν"
        ))
    };
    // The `size × size` vertices of each quarter plane that a step maps into themselves are
    // 2ν of them (odd windows) or 2ν − 1 (even) wherever every weight counts: refused before
    // any stencil is fitted (a 32-gon at ν = 4 took 18 s to be refused at size 6).
    let even = scheme.window().kind == crate::window::WindowKind::Even;
    let least = (2 * nu).saturating_sub(usize::from(even)).max(2);
    if n.saturating_mul(least * least) > MAX_ANALYSIS_DIM {
        return Err(too_large());
    }
    for size in 2..=4 * nu + 8 {
        let dim = n * size * size;
        if dim > MAX_ANALYSIS_DIM {
            return Err(too_large());
        }
        let k = 2 * size + 2 * nu + 4;
        let cage = ngon_cage(n, k)?;
        let stencils = scheme.level_stencils(&cage.mesh, level)?;
        let inside = |&(_, a, b): &(usize, usize, usize)| a < size && b < size;
        let row_of: HashMap<(usize, usize, usize), usize> = cage
            .labels
            .iter()
            .filter(|l| inside(l))
            .map(|&(s, a, b)| ((s, a, b), (s * size + a) * size + b))
            .collect();
        let mut matrix = DMatrix::zeros(dim, dim);
        let mut closed = true;
        let (mut filled, mut reduced) = (0, 0);
        for c in 0..cage.mesh.corner_count() {
            let v = cage.mesh.vertex_of(c as u32) as usize;
            let (s, a, b) = cage.labels[v];
            let (i, j) = cage.corner_centres[c];
            let Some(&row) = row_of.get(&(s, a + i, b + j)) else {
                continue;
            };
            filled += 1;
            reduced += usize::from(stencils.is_reduced(c));
            let (idx, w) = stencils.stencil(c);
            for (&old, &w) in idx.iter().zip(w) {
                match row_of.get(&cage.labels[old as usize]) {
                    Some(&col) => matrix[(row, col)] += w,
                    None if w.abs() > 0.0 => closed = false,
                    None => {}
                }
            }
        }
        if !closed || filled != dim {
            continue;
        }
        let eigenvalues = eigenvalues(&matrix)?;
        return Ok(NgonAnalysis {
            face_sides: n,
            size,
            matrix,
            eigenvalues,
            reduced,
        });
    }
    Err(SchemeError::InvalidParameter(format!(
        "no invariant neighbourhood of the {n}-gon was found for {}",
        scheme.params().describe()
    )))
}

/// The eigenvalues of `m`, descending modulus.
pub fn eigenvalues(m: &DMatrix<f64>) -> Result<Vec<(f64, f64)>, SchemeError> {
    // The iteration stops where a subdiagonal entry falls below the tolerance; matrices of
    // regular neighbourhoods have eigenvalues of high multiplicity (products of a curve's),
    // where 1e-14 can be out of reach of rounding: looser tolerances are tried in turn.
    let schur = [1e-14, 1e-12, 1e-10]
        .into_iter()
        .find_map(|eps| Schur::try_new(m.clone(), eps, 100_000))
        .ok_or_else(|| {
            SchemeError::InvalidInput("the eigenvalue iteration did not converge".to_owned())
        })?;
    let mut e: Vec<(f64, f64)> = schur
        .complex_eigenvalues()
        .iter()
        .map(|z| (z.re, z.im))
        .collect();
    // Moduli equal to 1e-9 count as equal (a symmetric pair), then the larger real part first.
    let quantized = |z: &(f64, f64)| (z.0.hypot(z.1) * 1e9).round();
    e.sort_by(|x, y| {
        quantized(y)
            .total_cmp(&quantized(x))
            .then(y.0.total_cmp(&x.0))
            .then(y.1.total_cmp(&x.1))
    });
    Ok(e)
}
