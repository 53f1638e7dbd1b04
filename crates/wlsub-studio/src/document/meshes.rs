//! Control meshes of any topology (polygon cages: vertices and faces) and the recipes presets
//! store instead of the numbers.

use serde::{Deserialize, Serialize};
use wlsub_core::mesh::{PolyMesh, shapes};
use wlsub_core::samples::SplitMix64;

use super::limits::{MAX_MESH_VERTICES, coordinate_ok};

/// A control mesh: vertices and faces (0-based corner lists, counter-clockwise seen from the
/// side the surface faces), a connected oriented 2-manifold, possibly with boundary.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MeshCage {
    /// A name for exported objects.
    #[serde(default)]
    pub name: String,
    /// The vertices.
    pub vertices: Vec<[f64; 3]>,
    /// The faces, each at least three distinct vertex indices.
    pub faces: Vec<Vec<u32>>,
}

impl MeshCage {
    /// The cage of a core mesh (its faces as the core wound them).
    pub fn from_core(name: &str, mesh: &PolyMesh) -> Self {
        MeshCage {
            name: name.to_owned(),
            vertices: mesh.vertices().to_vec(),
            faces: mesh.faces().map(<[u32]>::to_vec).collect(),
        }
    }

    /// Checks the size, the numbers and the topology (as the core's [`PolyMesh::new`]).
    pub fn validate(&self) -> Result<(), String> {
        if self.vertices.len() > MAX_MESH_VERTICES {
            return Err(format!(
                "a mesh of {} vertices is larger than the limit of {MAX_MESH_VERTICES}",
                self.vertices.len()
            ));
        }
        if let Some(i) = self
            .vertices
            .iter()
            .position(|p| !p.iter().all(|&c| coordinate_ok(c)))
        {
            return Err(format!(
                "vertex {i} (counted from 0) of the mesh: {}",
                super::coordinate_message()
            ));
        }
        self.to_core().map(|_| ())
    }

    /// The core's mesh (faces made consistent in winding if they were not). Messages count
    /// vertices and faces from 0, as the project file's `faces` do.
    pub fn to_core(&self) -> Result<PolyMesh, String> {
        let n = self.vertices.len();
        for (f, face) in self.faces.iter().enumerate() {
            if let Some(&v) = face.iter().find(|&&v| v as usize >= n) {
                return Err(format!(
                    "face {f} (counted from 0) uses vertex {v}, but the mesh has {n} vertices \
                     (0 to {})",
                    n.saturating_sub(1)
                ));
            }
        }
        let from_zero = |i: u32| format!("{i} (counted from 0)");
        let names = wlsub_core::mesh::Names {
            vertex: &from_zero,
            face: &from_zero,
        };
        PolyMesh::new_named(self.vertices.clone(), &self.faces, names).map_err(|e| e.to_string())
    }

    /// The edges, each once (the lower index first), in face order.
    pub fn edges(&self) -> Vec<[u32; 2]> {
        edges_of(self.faces.iter().map(Vec::as_slice))
    }
}

/// The edges of `faces`, each once (the lower index first), in face order.
pub fn edges_of<'a>(faces: impl Iterator<Item = &'a [u32]>) -> Vec<[u32; 2]> {
    let mut seen = std::collections::HashSet::new();
    let mut out = Vec::new();
    for f in faces {
        for (k, &a) in f.iter().enumerate() {
            let b = f[(k + 1) % f.len()];
            let e = [a.min(b), a.max(b)];
            if seen.insert(e) {
                out.push(e);
            }
        }
    }
    out
}

/// How a preset makes its control mesh (so the file holds the recipe, not the numbers).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum MeshRecipe {
    /// The cube `[-1, 1]³` (six quads).
    Cube,
    /// The regular tetrahedron (four triangles).
    Tetrahedron,
    /// A prism over the regular pentagon (two pentagons, five quads).
    PentagonalPrism,
    /// The cube without its top face (a square boundary).
    OpenBox,
    /// [`noisy_sphere`].
    NoisySphere {
        /// Quads per cube face side.
        n: usize,
        /// The σ of the Gaussian noise of the radius (relative).
        sigma: f64,
        /// How many vertices become outliers.
        outliers: usize,
        /// The factor an outlier's radius is multiplied by.
        outlier_scale: f64,
        /// The seed of the random generator.
        seed: u64,
    },
}

/// The sides of a noisy sphere's cube faces the recipes allow (6 · 32² quads at most).
const MAX_SPHERE_SIDE: usize = 32;

impl MeshRecipe {
    /// The mesh kinds of the panel's menu, with their names.
    pub const MENU: [(MeshRecipe, &'static str); 4] = [
        (MeshRecipe::Cube, "cube"),
        (MeshRecipe::Tetrahedron, "tetrahedron"),
        (MeshRecipe::PentagonalPrism, "pentagonal prism"),
        (MeshRecipe::OpenBox, "open box"),
    ];

    /// The cage, checked.
    pub fn cage(&self) -> Result<MeshCage, String> {
        let cage = match *self {
            MeshRecipe::Cube => MeshCage::from_core("cube", &shapes::cube()),
            MeshRecipe::Tetrahedron => MeshCage::from_core("tetrahedron", &shapes::tetrahedron()),
            MeshRecipe::PentagonalPrism => {
                MeshCage::from_core("pentagonal prism", &shapes::pentagonal_prism())
            }
            MeshRecipe::OpenBox => MeshCage::from_core("open box", &shapes::open_box()),
            MeshRecipe::NoisySphere {
                n,
                sigma,
                outliers,
                outlier_scale,
                seed,
            } => {
                if !(1..=MAX_SPHERE_SIDE).contains(&n) {
                    return Err(format!(
                        "a sphere needs 1 to {MAX_SPHERE_SIDE} quads per cube face side"
                    ));
                }
                // NaN is in no range.
                if !(0.0..=1.0).contains(&sigma) || !(0.0..=100.0).contains(&outlier_scale) {
                    return Err(
                        "the noise σ must be in [0, 1] and the outlier scale in [0, 100]"
                            .to_owned(),
                    );
                }
                noisy_sphere(n, sigma, outliers, outlier_scale, seed)?
            }
        };
        cage.validate()?;
        Ok(cage)
    }
}

/// The quad sphere of the core ([`shapes::quad_sphere`], `n × n` quads per cube face) with
/// each radius multiplied by `1 + σ·N(0, 1)` and `outliers` distinct vertices (chosen by the
/// seed) moved to `outlier_scale` times their radius.
pub fn noisy_sphere(
    n: usize,
    sigma: f64,
    outliers: usize,
    outlier_scale: f64,
    seed: u64,
) -> Result<MeshCage, String> {
    let sphere = shapes::quad_sphere(n).map_err(|e| e.to_string())?;
    let mut cage = MeshCage::from_core("noisy sphere", &sphere);
    let mut rng = SplitMix64::new(seed);
    for p in &mut cage.vertices {
        let s = 1.0 + sigma * rng.normal();
        *p = p.map(|x| x * s);
    }
    let count = cage.vertices.len();
    let mut moved = Vec::new();
    while moved.len() < outliers.min(count) {
        let i = (rng.next_u64() % count as u64) as usize;
        if moved.contains(&i) {
            continue;
        }
        moved.push(i);
        cage.vertices[i] = cage.vertices[i].map(|x| x * outlier_scale);
    }
    Ok(cage)
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn recipes_make_the_core_shapes() {
        let cube = MeshRecipe::Cube.cage().expect("cube");
        assert_eq!((cube.vertices.len(), cube.faces.len()), (8, 6));
        assert_eq!(cube.edges().len(), 12);
        let prism = MeshRecipe::PentagonalPrism.cage().expect("prism");
        assert_eq!(prism.edges().len(), 15);
        let open = MeshRecipe::OpenBox.cage().expect("box");
        assert!(!open.to_core().expect("core").is_closed());
        let sphere = MeshRecipe::NoisySphere {
            n: 4,
            sigma: 0.0,
            outliers: 3,
            outlier_scale: 2.0,
            seed: 1,
        }
        .cage()
        .expect("sphere");
        // 6 · 4² quads; V = F + 2 on a sphere (E = 2F for quads).
        assert_eq!(sphere.faces.len(), 96);
        assert_eq!(sphere.vertices.len(), 98);
        let radius = |p: &[f64; 3]| (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt();
        let far = sphere
            .vertices
            .iter()
            .filter(|p| (radius(p) - 2.0).abs() < 1e-12)
            .count();
        assert_eq!(far, 3);
    }

    #[test]
    fn bad_cages_are_refused_with_a_reason() {
        let mut cube = MeshRecipe::Cube.cage().expect("cube");
        cube.vertices[0][1] = f64::NAN;
        let e = cube.validate().expect_err("nan");
        assert!(
            e.contains("vertex 0 (counted from 0)") && e.contains("±1e15"),
            "{e}"
        );
        // Faces count their vertices from 0, as the project file writes them.
        let broken = MeshCage {
            name: String::new(),
            vertices: vec![[0.0; 3], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]],
            faces: vec![vec![0, 1, 7]],
        };
        let e = broken.validate().expect_err("out of range");
        assert!(
            e.contains("uses vertex 7, but the mesh has 3 vertices (0 to 2)"),
            "{e}"
        );
        let twice = MeshCage {
            faces: vec![vec![0, 1, 1]],
            ..broken
        };
        let e = twice.validate().expect_err("degenerate");
        assert!(e.contains("vertex 1 (counted from 0) twice"), "{e}");
    }

    proptest! {
        #![proptest_config(ProptestConfig { cases: 128, ..ProptestConfig::default() })]

        #[test]
        fn any_cage_validates_or_says_why_in_one_line(
            vertices in proptest::collection::vec(proptest::array::uniform3(-1e3f64..1e3), 0..8),
            faces in proptest::collection::vec(proptest::collection::vec(0u32..10, 0..6), 0..6),
        ) {
            let cage = MeshCage { name: String::new(), vertices, faces };
            if let Err(e) = cage.validate() {
                prop_assert!(!e.is_empty() && !e.contains('\n'), "{}", e);
            }
        }

        #[test]
        fn any_sphere_recipe_builds_or_says_why(
            n in 0usize..40, sigma in -1.0f64..2.0, outliers in 0usize..50,
            scale in -1.0f64..200.0, seed in any::<u64>(),
        ) {
            let r = MeshRecipe::NoisySphere { n: n.min(8), sigma, outliers, outlier_scale: scale, seed };
            if let Err(e) = r.cage() {
                prop_assert!(!e.is_empty() && !e.contains('\n'), "{}", e);
            }
        }
    }
}
