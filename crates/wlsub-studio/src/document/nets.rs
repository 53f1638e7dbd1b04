//! Generators of the example control nets (height fields, a torus, the paper's sketches) and
//! the recipes presets store instead of the numbers.

use serde::{Deserialize, Serialize};
use wlsub_core::samples::SplitMix64;

use super::limits::MAX_NET_SIDE;
use super::surfaces::ControlNet;

/// The example nets.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum NetKind {
    /// `z = 0.6 sin(x) cos(y)` over a square.
    HeightField,
    /// The same with Gaussian noise in `z` and a few outliers.
    NoisyHeightField,
    /// A torus (closed in both directions).
    Torus,
    /// A polygonal pyramid sketch, as the initial mesh of the paper's Figure 5.
    Pyramid,
    /// A stepped tower sketch, as the initial mesh of the paper's Figure 6.
    Tower,
}

impl NetKind {
    /// All kinds, in menu order.
    pub const ALL: [NetKind; 5] = [
        NetKind::HeightField,
        NetKind::NoisyHeightField,
        NetKind::Torus,
        NetKind::Pyramid,
        NetKind::Tower,
    ];

    /// The name in menus.
    pub fn label(self) -> &'static str {
        match self {
            NetKind::HeightField => "height field",
            NetKind::NoisyHeightField => "noisy height field",
            NetKind::Torus => "torus",
            NetKind::Pyramid => "pyramid (fig. 5)",
            NetKind::Tower => "tower (fig. 6)",
        }
    }

    /// The net of this kind.
    pub fn net(self) -> ControlNet {
        match self {
            NetKind::HeightField => height_field(9, 9, 0.0, 1),
            NetKind::NoisyHeightField => noisy_height_field(13, 13, 0.05, 4, 1.0, 5),
            NetKind::Torus => torus(8, 12, 2.0, 0.7),
            NetKind::Pyramid => pyramid(7),
            NetKind::Tower => tower(8),
        }
    }
}

/// How a preset makes its control net (so the file holds the recipe, not the numbers).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum NetRecipe {
    /// [`noisy_height_field`] (no noise and no outliers: [`height_field`]).
    HeightField {
        /// Rows.
        rows: usize,
        /// Columns.
        cols: usize,
        /// The σ of the Gaussian noise in `z`.
        #[serde(default)]
        sigma: f64,
        /// How many vertices become outliers.
        #[serde(default)]
        outliers: usize,
        /// How far an outlier moves in `z`.
        #[serde(default)]
        outlier_size: f64,
        /// The seed of the random generator.
        #[serde(default)]
        seed: u64,
    },
    /// [`torus`].
    Torus {
        /// Rows (around the tube).
        rows: usize,
        /// Columns (around the axis).
        cols: usize,
        /// The major radius.
        major: f64,
        /// The minor radius.
        minor: f64,
    },
    /// [`pyramid`].
    Pyramid {
        /// Vertices per side.
        size: usize,
    },
    /// [`tower`].
    Tower {
        /// Vertices per side.
        size: usize,
    },
}

impl NetRecipe {
    /// The net, checked.
    pub fn net(&self) -> Result<ControlNet, String> {
        let net = match *self {
            NetRecipe::HeightField {
                rows,
                cols,
                sigma,
                outliers,
                outlier_size,
                seed,
            } => {
                if rows.max(cols) > MAX_NET_SIDE {
                    return Err(format!("a {rows}×{cols} net is too large"));
                }
                noisy_height_field(rows, cols, sigma, outliers, outlier_size, seed)
            }
            NetRecipe::Torus {
                rows,
                cols,
                major,
                minor,
            } => {
                if rows.max(cols) > MAX_NET_SIDE {
                    return Err(format!("a {rows}×{cols} net is too large"));
                }
                torus(rows, cols, major, minor)
            }
            NetRecipe::Pyramid { size } | NetRecipe::Tower { size } => {
                if !(3..=MAX_NET_SIDE).contains(&size) {
                    return Err(format!(
                        "a sketch needs 3 to {MAX_NET_SIDE} vertices a side"
                    ));
                }
                if matches!(self, NetRecipe::Pyramid { .. }) {
                    pyramid(size)
                } else {
                    tower(size)
                }
            }
        };
        net.validate()?;
        Ok(net)
    }
}

/// `z = 0.6 sin(x) cos(y)` on `[-π, π]²`, with Gaussian noise of σ `sigma` in `z`.
pub fn height_field(rows: usize, cols: usize, sigma: f64, seed: u64) -> ControlNet {
    noisy_height_field(rows, cols, sigma, 0, 0.0, seed)
}

/// [`height_field`] with `outliers` vertices (distinct, chosen by the seed) moved by
/// `±outlier_size` in `z`.
pub fn noisy_height_field(
    rows: usize,
    cols: usize,
    sigma: f64,
    outliers: usize,
    outlier_size: f64,
    seed: u64,
) -> ControlNet {
    let mut rng = SplitMix64::new(seed);
    let pi = std::f64::consts::PI;
    let mut points = Vec::with_capacity(rows * cols);
    for r in 0..rows {
        for c in 0..cols {
            let x = -pi + 2.0 * pi * c as f64 / (cols.max(2) - 1) as f64;
            let y = -pi + 2.0 * pi * r as f64 / (rows.max(2) - 1) as f64;
            let z = 0.6 * x.sin() * y.cos() + sigma * rng.normal();
            points.push([x, y, z]);
        }
    }
    let mut moved = Vec::new();
    while moved.len() < outliers.min(points.len()) {
        let i = (rng.next_u64() % points.len() as u64) as usize;
        if moved.contains(&i) {
            continue;
        }
        moved.push(i);
        let sign = if rng.uniform() < 0.5 { -1.0 } else { 1.0 };
        points[i][2] += sign * outlier_size;
    }
    let name = match (sigma > 0.0, outliers > 0) {
        (_, true) => "noisy height field with outliers",
        (true, false) => "noisy height field",
        (false, false) => "height field",
    };
    ControlNet {
        name: name.to_owned(),
        rows,
        cols,
        points,
        wrap_u: false,
        wrap_v: false,
    }
}

/// A torus of major radius `big` and minor radius `small` (closed both ways).
pub fn torus(rows: usize, cols: usize, big: f64, small: f64) -> ControlNet {
    let tau = std::f64::consts::TAU;
    let mut points = Vec::with_capacity(rows * cols);
    for r in 0..rows {
        let v = tau * r as f64 / rows as f64;
        for c in 0..cols {
            let u = tau * c as f64 / cols as f64;
            let rad = big + small * v.cos();
            points.push([rad * u.cos(), rad * u.sin(), small * v.sin()]);
        }
    }
    ControlNet {
        name: "torus".to_owned(),
        rows,
        cols,
        points,
        wrap_u: true,
        wrap_v: true,
    }
}

/// An open `n × n` sheet whose vertex heights are `height(d)`, `d` the number of rings from the
/// border.
fn ringed(n: usize, name: &str, height: impl Fn(usize) -> f64) -> ControlNet {
    let mut points = Vec::with_capacity(n * n);
    for r in 0..n {
        for c in 0..n {
            let d = r.min(c).min(n - 1 - r).min(n - 1 - c);
            points.push([c as f64, r as f64, height(d)]);
        }
    }
    ControlNet {
        name: name.to_owned(),
        rows: n,
        cols: n,
        points,
        wrap_u: false,
        wrap_v: false,
    }
}

/// A square pyramid sketched by an `n × n` net: flat border, planar faces up to the apex.
pub fn pyramid(n: usize) -> ControlNet {
    ringed(n, "pyramid", |d| 1.2 * d as f64)
}

/// A stepped tower sketched by an `n × n` net: a flat border, a low plinth and a tall block
/// in the middle.
pub fn tower(n: usize) -> ControlNet {
    let inner = n.saturating_sub(1) / 2;
    ringed(n, "tower", move |d| match d {
        0 => 0.0,
        d if d + 1 >= inner => 4.0,
        _ => 1.0,
    })
}

/// Reads a net from an OBJ quad grid as [`wlsub_core::io::write_surface_obj`] writes it (vertices
/// row-major, quads `(r,c) (r+1,c) (r+1,c+1) (r,c+1)`, closing quads where it wraps), or with
/// every quad wound the other way; the first object only. Every face must be the grid's next quad: any other mesh (a cube, a scan) is
/// refused with a pointer to Import mesh, which takes meshes of any shape.
pub fn net_from_obj(text: &str) -> Result<ControlNet, String> {
    const NOT_A_GRID: &str = "this OBJ is not a row-major quad grid as wlsub writes nets; File › \
                              Import mesh (OBJ) takes meshes of any shape";
    let mut vertices: Vec<[f64; 3]> = Vec::new();
    // Each quad with its line number.
    let mut quads: Vec<(usize, [usize; 4])> = Vec::new();
    for (n, line) in text.lines().enumerate() {
        let mut parts = line.split_whitespace();
        match parts.next() {
            Some("v") => {
                let nums: Result<Vec<f64>, _> = parts.take(3).map(str::parse::<f64>).collect();
                match nums {
                    Ok(v) if v.len() == 3 && v.iter().all(|c| c.is_finite()) => {
                        vertices.push([v[0], v[1], v[2]]);
                    }
                    _ => {
                        return Err(format!(
                            "line {}: a vertex needs three finite numbers",
                            n + 1
                        ));
                    }
                }
            }
            Some("f") => {
                let idx: Result<Vec<usize>, _> = parts
                    .map(|f| f.split('/').next().unwrap_or("").parse::<usize>())
                    .collect();
                match idx {
                    Ok(i) if i.len() == 4 && i.iter().all(|&k| k >= 1) => {
                        quads.push((n + 1, [i[0] - 1, i[1] - 1, i[2] - 1, i[3] - 1]));
                    }
                    _ => {
                        return Err(format!(
                            "line {}: the grid must be made of quads; {NOT_A_GRID}",
                            n + 1
                        ));
                    }
                }
            }
            Some("o") if !vertices.is_empty() => break,
            _ => {}
        }
    }
    let &(_, q) = quads
        .first()
        .ok_or("the OBJ has no quad faces to tell the grid's shape")?;
    // The first quad is (0,0) (1,0) (1,1) (0,1) as wlsub writes it, its second vertex one row
    // down; or wound the other way, (0,0) (0,1) (1,1) (1,0), its last vertex one row down.
    let faces = || quads.iter().map(|&(_, q)| q);
    let wraps = [(false, false), (true, false), (false, true), (true, true)];
    let found = [(q[1], false), (q[3], true)]
        .into_iter()
        .filter(|&(cols, _)| cols >= 1 && q[0] == 0 && vertices.len().is_multiple_of(cols))
        .find_map(|(cols, reversed)| {
            let rows = vertices.len() / cols;
            let quad = move |g: [usize; 4]| {
                if reversed {
                    [g[0], g[3], g[2], g[1]]
                } else {
                    g
                }
            };
            wraps
                .iter()
                .find(|&&(u, v)| {
                    wlsub_core::output::grid_quads(rows, cols, u, v)
                        .map(quad)
                        .eq(faces())
                })
                .map(|&(u, v)| (rows, cols, u, v))
        });
    let Some((rows, cols, wrap_u, wrap_v)) = found else {
        let cols = q[1]
            .checked_sub(q[0])
            .filter(|&c| c >= 1 && q[0] == 0)
            .ok_or(format!(
                "the quads are not ordered as a row-major grid (expected f (r,c) (r+1,c) \
                 (r+1,c+1) (r,c+1), or wound the other way); {NOT_A_GRID}"
            ))?;
        if !vertices.len().is_multiple_of(cols) {
            return Err(format!(
                "{} vertices do not make rows of {cols}; {NOT_A_GRID}",
                vertices.len()
            ));
        }
        let rows = vertices.len() / cols;
        // Name the first face that is not the open grid's, or say how many there are.
        let odd = quads
            .iter()
            .zip(wlsub_core::output::grid_quads(rows, cols, false, false))
            .find(|&(&(_, q), g)| q != g)
            .map(|(&(line, _), _)| line);
        return Err(match odd {
            Some(line) => format!(
                "line {line}: the face is not the next quad of a {rows}×{cols} grid; {NOT_A_GRID}"
            ),
            None => format!(
                "{} quads do not make a {rows}×{cols} grid; {NOT_A_GRID}",
                quads.len()
            ),
        });
    };
    let net = ControlNet {
        name: "imported net".to_owned(),
        rows,
        cols,
        points: vertices,
        wrap_u,
        wrap_v,
    };
    net.validate()?;
    Ok(net)
}

impl Default for ControlNet {
    fn default() -> Self {
        height_field(7, 7, 0.0, 1)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::document::SurfaceDocument;
    use wlsub_core::{SurfaceParams, SurfaceScheme};

    #[test]
    fn example_nets_are_valid_and_refine() {
        for kind in NetKind::ALL {
            let net = kind.net();
            net.validate().expect("valid");
            let core = net.to_core().expect("net");
            let s = SurfaceScheme::new(SurfaceParams::default()).expect("scheme");
            let mesh = wlsub_core::refine_surface(
                &s,
                &core,
                &wlsub_core::RefineOptions::default().with_levels(2),
            )
            .expect("refine");
            assert!(mesh.positions.len() > net.points.len());
        }
        SurfaceDocument::default().validate().expect("default");
    }

    #[test]
    fn obj_grid_round_trip() {
        let net = height_field(4, 5, 0.0, 1);
        let mesh =
            wlsub_core::surface::SurfaceMesh::from_grid(4, 5, net.points.clone(), false, false);
        let mut buf = Vec::new();
        wlsub_core::io::write_surface_obj(&mut buf, "s", &mesh, 1).expect("obj");
        let back = net_from_obj(&String::from_utf8_lossy(&buf)).expect("parse");
        assert_eq!((back.rows, back.cols), (4, 5));
        assert_eq!(back.points, net.points);
        assert!(!back.wrap_u && !back.wrap_v);
        assert!(net_from_obj("v 0 0 0\n").is_err());
    }

    /// A grid written by hand with its quads wound the other way, `(r,c) (r,c+1) (r+1,c+1)
    /// (r+1,c)`, is the same net (the export orients it anyway), open or closed.
    #[test]
    fn obj_grids_wound_either_way_are_read() {
        for (wrap_u, wrap_v) in [(false, false), (true, false), (false, true), (true, true)] {
            let net = height_field(4, 5, 0.0, 1);
            let mut text = String::new();
            for p in &net.points {
                text += &format!("v {} {} {}\n", p[0], p[1], p[2]);
            }
            for g in wlsub_core::output::grid_quads(4, 5, wrap_u, wrap_v) {
                let [a, b, c, d] = g.map(|i| i + 1);
                text += &format!("f {a} {d} {c} {b}\n");
            }
            let back = net_from_obj(&text).expect("the other winding");
            assert_eq!((back.rows, back.cols), (4, 5));
            assert_eq!((back.wrap_u, back.wrap_v), (wrap_u, wrap_v));
            assert_eq!(back.points, net.points);
        }
        // The 3×3 grid of the hand-made file: f 1 2 5 4 and so on.
        let mut text = String::new();
        for k in 0..9 {
            text += &format!("v {} {} 0\n", k / 3, k % 3);
        }
        text += "f 1 2 5 4\nf 2 3 6 5\nf 4 5 8 7\nf 5 6 9 8\n";
        let back = net_from_obj(&text).expect("3×3");
        assert_eq!((back.rows, back.cols), (3, 3));
    }

    proptest::proptest! {
        /// Any text is read as a net or refused with a message, never a panic; a net read is
        /// valid.
        #[test]
        fn any_text_reads_as_a_net_or_a_message(text in "(v [-0-9. ]{0,12}\n|f [0-9/ ]{0,14}\n|o x\n|l 1 2\n|.{0,8}\n){0,24}") {
            match net_from_obj(&text) {
                Ok(net) => proptest::prop_assert!(net.validate().is_ok()),
                Err(e) => proptest::prop_assert!(!e.is_empty()),
            }
        }
    }

    /// Nets closed in either direction come back closed as they were written.
    #[test]
    fn wrapped_obj_grids_come_back_wrapped() {
        let net = height_field(4, 5, 0.0, 1);
        for (wrap_u, wrap_v) in [(true, false), (false, true), (true, true)] {
            let mesh = wlsub_core::surface::SurfaceMesh::from_grid(
                4,
                5,
                net.points.clone(),
                wrap_u,
                wrap_v,
            );
            let mut buf = Vec::new();
            wlsub_core::io::write_surface_obj(&mut buf, "s", &mesh, 1).expect("obj");
            let back = net_from_obj(&String::from_utf8_lossy(&buf)).expect("parse");
            assert_eq!(
                (back.rows, back.cols, back.wrap_u, back.wrap_v),
                (4, 5, wrap_u, wrap_v)
            );
        }
    }

    /// Meshes that are not row-major grids (the cube, whose first quad happens to look like a
    /// 4-column grid's; a grid with one quad turned) are refused, pointing at Import mesh.
    #[test]
    fn meshes_that_are_not_grids_are_refused() {
        let assets = concat!(env!("CARGO_MANIFEST_DIR"), "/../../assets/meshes/");
        for name in [
            "cube.obj",
            "open-box.obj",
            "pentagonal-prism.obj",
            "tetrahedron.obj",
        ] {
            let text = std::fs::read_to_string(format!("{assets}{name}")).expect("asset");
            let err = net_from_obj(&text).expect_err(name);
            assert!(err.contains("Import mesh (OBJ)"), "{name}: {err}");
        }
        let net = height_field(3, 3, 0.0, 1);
        let mesh = wlsub_core::surface::SurfaceMesh::from_grid(3, 3, net.points, false, false);
        let mut buf = Vec::new();
        wlsub_core::io::write_surface_obj(&mut buf, "s", &mesh, 1).expect("obj");
        let text = String::from_utf8_lossy(&buf);
        let f: Vec<&str> = text.lines().filter(|l| l.starts_with("f ")).collect();
        assert_eq!(f[3], "f 5//5 8//8 9//9 6//6");
        let turned = text.replace(f[3], "f 8//8 9//9 6//6 5//5");
        let err = net_from_obj(&turned).expect_err("turned quad");
        assert!(err.contains("is not the next quad of a 3×3 grid"), "{err}");
        let fewer = text.replace(f[3], "");
        let err = net_from_obj(&fewer).expect_err("missing quad");
        assert!(err.contains("3 quads do not make a 3×3 grid"), "{err}");
    }
}
