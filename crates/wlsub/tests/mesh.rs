//! End-to-end tests of the mesh commands: `refine cage.obj`, `analyze --mesh`, `mask --mesh`.

mod common;

use common::{TempDir, need_bytes, peak_bytes, s, stderr, stdout, wlsub};
use serde_json::Value;

fn json(args: &[&str]) -> Value {
    let o = wlsub(args);
    assert!(o.status.success(), "{}", stderr(&o));
    serde_json::from_str(&stdout(&o)).expect("json")
}

fn floats(v: &Value) -> Vec<f64> {
    v.as_array()
        .expect("array")
        .iter()
        .map(|x| x.as_f64().expect("number"))
        .collect()
}

/// The `v`, `vn` and `f` lines of an OBJ file (1-based indices made 0-based).
struct Obj {
    v: Vec<[f64; 3]>,
    vn: Vec<[f64; 3]>,
    f: Vec<Vec<usize>>,
}

fn read_obj(path: &std::path::Path) -> Obj {
    let text = std::fs::read_to_string(path).expect("read");
    let mut obj = Obj {
        v: Vec::new(),
        vn: Vec::new(),
        f: Vec::new(),
    };
    for line in text.lines() {
        let mut w = line.split_whitespace();
        let triple = |w: std::str::SplitWhitespace| {
            let x: Vec<f64> = w.map(|t| t.parse().expect("number")).collect();
            [x[0], x[1], x[2]]
        };
        match w.next() {
            Some("v") => obj.v.push(triple(w)),
            Some("vn") => obj.vn.push(triple(w)),
            Some("f") => obj.f.push(
                w.map(|t| {
                    let (a, b) = t.split_once("//").expect("v//vn");
                    assert_eq!(a, b, "one normal per vertex");
                    a.parse::<usize>().expect("index") - 1
                })
                .collect(),
            ),
            _ => {}
        }
    }
    obj
}

/// A torus grid with coordinates that `f32` holds exactly (the OBJ reader's precision).
fn torus(rows: usize, cols: usize) -> Vec<[f64; 3]> {
    (0..rows * cols)
        .map(|i| {
            let (u, v) = (
                std::f64::consts::TAU * (i / cols) as f64 / rows as f64,
                std::f64::consts::TAU * (i % cols) as f64 / cols as f64 + 0.01 * i as f64,
            );
            let r = 2.0 + 0.7 * v.cos();
            [r * u.cos(), r * u.sin(), 0.7 * v.sin()].map(|x| f64::from(x as f32))
        })
        .collect()
}

#[test]
fn torus_obj_refines_as_the_grid_does() {
    let dir = TempDir::new("mesh-torus");
    let (rows, cols) = (7, 8);
    let points = torus(rows, cols);
    let csv: String = points
        .iter()
        .map(|p| format!("{},{},{}\n", p[0], p[1], p[2]))
        .collect();
    let mut obj: String = points
        .iter()
        .map(|p| format!("v {} {} {}\n", p[0], p[1], p[2]))
        .collect();
    for r in 0..rows {
        for c in 0..cols {
            let id = |r: usize, c: usize| (r % rows) * cols + c % cols + 1;
            obj += &format!(
                "f {} {} {} {}\n",
                id(r, c),
                id(r + 1, c),
                id(r + 1, c + 1),
                id(r, c + 1)
            );
        }
    }
    let csv_in = dir.file("torus.csv", csv);
    let obj_in = dir.file("torus.obj", obj);
    for scheme in [
        &["--window", "even", "--nu", "2", "--degree", "2"][..],
        &[
            "--window",
            "odd",
            "--nu",
            "1",
            "--degree",
            "2",
            "--weight",
            "inverse:1",
        ][..],
        &[
            "--window", "even", "--nu", "2", "--degree", "3", "--fit", "tensor",
        ][..],
    ] {
        let grid_out = dir.path("grid.csv");
        let grid_arg = format!("{rows}x{cols}");
        let mut args = vec!["refine", s(&csv_in), "-o", s(&grid_out), "--levels", "1"];
        args.extend(["--grid", &grid_arg, "--wrap", "uv"]);
        args.extend(scheme);
        let o = wlsub(&args);
        assert!(o.status.success(), "{}", stderr(&o));
        let mesh_out = dir.path("mesh.obj");
        let mut args = vec!["refine", s(&obj_in), "-o", s(&mesh_out), "--levels", "1"];
        args.extend(scheme);
        let o = wlsub(&args);
        assert!(o.status.success(), "{}", stderr(&o));
        let grid: Vec<[f64; 3]> = std::fs::read_to_string(&grid_out)
            .expect("read")
            .lines()
            .filter(|l| !l.starts_with('#') && !l.trim().is_empty())
            .filter_map(|l| {
                let x: Vec<f64> = l.split(',').filter_map(|t| t.trim().parse().ok()).collect();
                (x.len() == 3).then(|| [x[0], x[1], x[2]])
            })
            .collect();
        let mesh = read_obj(&mesh_out);
        assert_eq!(grid.len(), 4 * rows * cols);
        assert_eq!(mesh.v.len(), grid.len());
        // New vertex 4f + k is corner k of face f = (i, j): the grid's point (2i + di, 2j + dj),
        // one further along both directions for odd windows.
        let shift = usize::from(scheme[1] == "odd");
        for (c, p) in mesh.v.iter().enumerate() {
            let (f, k) = (c / 4, c % 4);
            let (i, j) = (f / cols, f % cols);
            let (di, dj) = [(0, 0), (1, 0), (1, 1), (0, 1)][k];
            let r = (2 * i + di + shift) % (2 * rows);
            let col = (2 * j + dj + shift) % (2 * cols);
            let q = grid[r * 2 * cols + col];
            for d in 0..3 {
                assert!(
                    (p[d] - q[d]).abs() < 1e-12,
                    "{scheme:?} vertex {c}: {p:?} vs {q:?}"
                );
            }
        }
    }
}

#[test]
fn refined_cages_face_outward_with_unit_normals() {
    let dir = TempDir::new("mesh-outward");
    let assets = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/meshes");
    for (name, closed) in [
        ("cube", true),
        ("tetrahedron", true),
        ("pentagonal-prism", true),
        ("open-box", false),
    ] {
        let input = assets.join(format!("{name}.obj"));
        let out = dir.path(&format!("{name}-fine.obj"));
        // Windows of one ring: on cages this small a wider window spans the whole object.
        for scheme in [
            &["--window", "even", "--fit", "tensor"][..],
            &["--degree", "1"][..],
        ] {
            let mut args = vec!["refine", s(&input), "-o", s(&out), "--levels", "3"];
            args.extend(scheme);
            let o = wlsub(&args);
            assert!(o.status.success(), "{name}: {}", stderr(&o));
            let obj = read_obj(&out);
            let corners: usize = obj.f.iter().map(Vec::len).sum();
            assert!(!obj.v.is_empty() && corners > obj.v.len());
            assert_eq!(obj.vn.len(), obj.v.len());
            let centre = obj
                .v
                .iter()
                .fold([0.0; 3], |a, p| [a[0] + p[0], a[1] + p[1], a[2] + p[2]])
                .map(|x| x / obj.v.len() as f64);
            let mut volume = 0.0;
            for face in &obj.f {
                for k in 1..face.len() - 1 {
                    let [a, b, c] = [obj.v[face[0]], obj.v[face[k]], obj.v[face[k + 1]]];
                    volume += (a[0] * (b[1] * c[2] - b[2] * c[1])
                        - a[1] * (b[0] * c[2] - b[2] * c[0])
                        + a[2] * (b[0] * c[1] - b[1] * c[0]))
                        / 6.0;
                }
            }
            if closed {
                assert!(volume > 0.0, "{name}: signed volume {volume}");
            }
            for (p, n) in obj.v.iter().zip(&obj.vn) {
                let len = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
                assert!((len - 1.0).abs() < 1e-9, "{name}: |n| = {len}");
                // Convex cages: the normals point away from the centre.
                let out = (0..3).map(|d| n[d] * (p[d] - centre[d])).sum::<f64>();
                assert!(out > 0.0, "{name}: normal {n:?} at {p:?} points inward");
            }
        }
    }
}

#[test]
fn analyze_mesh_reports_the_plane_fits_half() {
    // Even window ν = 1, degree 1: the new face is the plane fit of the old one halfway to
    // each corner, so λ₁ = λ₂ = 1/2 for every face size.
    for n in 3..=8 {
        let arg = n.to_string();
        let v = json(&[
            "analyze",
            "--mesh",
            "--face-sides",
            &arg,
            "--window",
            "even",
            "--degree",
            "1",
            "--json",
        ]);
        let e = floats(&v["eigenvalues"]);
        assert!(e.len() >= 4, "{v}");
        assert!((e[0] - 1.0).abs() < 1e-9, "{n}: {e:?}");
        assert!(
            (e[1] - 0.5).abs() < 1e-9 && (e[2] - 0.5).abs() < 1e-9,
            "{n}: {e:?}"
        );
        assert_eq!(v["c1_candidate"], Value::Bool(true));
        let moduli = floats(&v["moduli"]);
        assert!(moduli.windows(2).all(|w| w[0] >= w[1] - 1e-9), "{moduli:?}");
    }
    let v = json(&[
        "analyze",
        "--mesh",
        "--face-sides",
        "5",
        "--window",
        "even",
        "--nu",
        "2",
        "--degree",
        "2",
        "--json",
    ]);
    assert!(v["c1_candidate"].is_boolean());
}

#[test]
fn mask_mesh_prints_the_face_stencils() {
    // A triangle's plane fit evaluated halfway from its centroid to a corner: barycentric
    // (2/3, 1/6, 1/6).
    let v = json(&[
        "mask",
        "--mesh",
        "--face-sides",
        "3",
        "--window",
        "even",
        "--degree",
        "1",
        "--json",
    ]);
    let stencils = v["stencils"].as_array().expect("stencils");
    assert_eq!(stencils.len(), 3);
    let vertices = v["vertices"].as_array().expect("vertices");
    for (k, st) in stencils.iter().enumerate() {
        let w = floats(&st["weights"]);
        assert_eq!(w.len(), vertices.len());
        assert!((w.iter().sum::<f64>() - 1.0).abs() < 1e-12);
        for (l, x) in vertices.iter().zip(&w) {
            let sector = l[0].as_u64().expect("s") as usize;
            let expect = if sector == k { 2.0 / 3.0 } else { 1.0 / 6.0 };
            assert!((x - expect).abs() < 1e-12, "{l} {x}");
        }
    }
    for n in ["4", "6"] {
        let v = json(&[
            "mask",
            "--mesh",
            "--face-sides",
            n,
            "--window",
            "even",
            "--nu",
            "2",
            "--json",
        ]);
        for st in v["stencils"].as_array().expect("stencils") {
            let w = floats(&st["weights"]);
            assert!((w.iter().sum::<f64>() - 1.0).abs() < 1e-12);
        }
    }
}

/// The cube preset's OBJ.
fn shapes_cube_obj() -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/meshes/cube.obj")
}

#[test]
fn bad_meshes_get_one_clear_line_and_no_output() {
    let dir = TempDir::new("mesh-bad");
    let cases = [
        (
            "fin.obj",
            "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nv 1 1 1\nf 1 2 3\nf 2 1 4\nf 1 2 5\n",
            "non-manifold: the edge between vertices 1 (line 1) and 2 (line 2) is shared by 3 faces",
        ),
        (
            "lonely.obj",
            "v 0 0 0\nv 9 9 9\nv 1 0 0\nv 0 1 0\nf 1 3 4\n",
            "vertex 2 (line 2) is isolated",
        ),
        (
            "range.obj",
            "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 7\n",
            "line 4: the face names vertex 7, but the file has 3",
        ),
        ("empty.obj", "v 0 0 0\n", "no faces"),
        (
            "twice.obj",
            "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 3 1 1 2\n",
            "face 1 (line 4) is degenerate: it uses vertex 1 (line 1) twice",
        ),
    ];
    for (name, text, needle) in cases {
        let input = dir.file(name, text);
        let out = dir.path("out.obj");
        let o = wlsub(&["refine", s(&input), "-o", s(&out), "--levels", "1"]);
        assert!(!o.status.success(), "{name}");
        let err = stderr(&o);
        assert_eq!(err.trim_end().lines().count(), 1, "{name}: {err}");
        assert!(err.contains(needle), "{name}: {err}");
        assert!(!out.exists(), "{name}");
    }
    // A cage refined into its own file would be lost.
    let cage = dir.file("cage.obj", std::fs::read(shapes_cube_obj()).expect("cube"));
    let before = std::fs::read(&cage).expect("cage");
    let o = wlsub(&["refine", s(&cage), "-o", s(&cage)]);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("is the input file"), "{}", stderr(&o));
    assert_eq!(std::fs::read(&cage).expect("cage"), before);
    let cube = shapes_cube_obj();
    let out = dir.path("out.obj");
    for (args, needle) in [
        (vec!["--levels", "9", "--max-memory", "1M"], "memory"),
        (vec!["--levels", "2", "--arity", "3"], "b = 2"),
        (vec!["--levels", "2", "--closed"], "--closed"),
    ] {
        let mut all = vec!["refine", s(&cube), "-o", s(&out)];
        all.extend(args);
        let o = wlsub(&all);
        assert!(!o.status.success());
        let err = stderr(&o);
        assert_eq!(err.trim_end().lines().count(), 1, "{err}");
        assert!(err.contains(needle), "{err}");
        assert!(!out.exists());
    }
    let o = wlsub(&[
        "refine",
        s(&cube),
        "-o",
        s(&dir.path("out.csv")),
        "--levels",
        "1",
    ]);
    assert!(!o.status.success() && stderr(&o).contains(".obj"));
    let o = wlsub(&["analyze", "--mesh", "--face-sides", "2"]);
    assert!(!o.status.success() && stderr(&o).contains("between 3"));
}

/// The memory a mesh refinement is refused for bounds what it holds, with or without the
/// stencils of every new vertex, and is not far above it where the regular fast paths hold
/// none: the pentagonal prism refined 7 levels (122 880 vertices) by four schemes.
#[test]
fn the_need_of_a_mesh_refinement_bounds_its_peak() {
    // What the need leaves out: the writer's buffer, the threads' stacks, the shapes' cache.
    const ALLOWANCE: u64 = 2 << 20;
    let dir = TempDir::new("mesh-need");
    let assets = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/meshes");
    let (prism, cube) = (assets.join("pentagonal-prism.obj"), assets.join("cube.obj"));
    let out = dir.path("out.obj");
    let baseline = peak_bytes(&["refine", s(&cube), "-o", s(&out), "--levels", "1"]);
    for (scheme, fast) in [
        (vec![], true),
        (vec!["--window", "even", "--nu", "2", "--degree", "2"], true),
        (vec!["--window", "even"], false),
        (vec!["--robust", "bisquare", "--robust-levels", "7"], false),
    ] {
        let args = [
            &["refine", s(&prism), "-o", s(&out), "--levels", "7"][..],
            &scheme[..],
        ]
        .concat();
        let need = need_bytes(&args);
        let held = peak_bytes(&args).saturating_sub(baseline);
        assert!(
            held <= need + ALLOWANCE,
            "{scheme:?}: held {held} bytes beyond the process, need {need}"
        );
        if fast {
            assert!(need < 3 * held, "{scheme:?}: need {need}, held {held}");
        }
    }
}

/// A polyline in a mesh file is refused at its line: tobj reads `l` as a face, so a curve
/// came out a refined polygon (three points and `l 1 2 3` made a triangle, status 0).
/// Polylines and points are left out of a mesh with the vertices only they use: a surface
/// exported with its control net (an `o control_net` of `l` lines) refines again, to what the
/// surface alone refines to; a file of polylines alone has no faces.
#[test]
fn polylines_and_their_vertices_are_left_out_of_a_mesh() {
    let dir = TempDir::new("polylines");
    let exported = dir.path("torus.obj");
    let o = wlsub(&[
        "export",
        "--preset",
        "torus",
        "--surface",
        "-o",
        s(&exported),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = std::fs::read_to_string(&exported).expect("export");
    assert!(
        text.lines().any(|l| l.starts_with("l ")),
        "the export has its net"
    );
    // The surface alone: its `v` and `f` lines, before the control net's object.
    let surface_only: String = text
        .split("\no control_net")
        .next()
        .expect("surface")
        .to_owned()
        + "\n";
    assert!(!surface_only.contains("\nl "));
    let alone = dir.file("alone.obj", &surface_only);
    let (a, b) = (dir.path("a.obj"), dir.path("b.obj"));
    for (from, to) in [(&exported, &a), (&alone, &b)] {
        let o = wlsub(&["refine", s(from), "-o", s(to), "--levels", "1"]);
        assert!(o.status.success(), "{}", stderr(&o));
    }
    let body = |p: &std::path::Path| {
        let t = std::fs::read_to_string(p).expect("out");
        t.lines()
            .filter(|l| !l.starts_with('#'))
            .map(str::to_owned)
            .collect::<Vec<_>>()
    };
    assert_eq!(body(&a), body(&b));
    let input = dir.file("lines.obj", "v 0 0 0\nv 1 0 0\nv 1 1 0\nl 1 2 3\n");
    let out = dir.path("out.obj");
    let o = wlsub(&["refine", s(&input), "-o", s(&out)]);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(err.contains("has no faces"), "{err}");
    assert!(!out.exists());
}

/// A comment after a statement (`f 1 3 4 2 # top`) is a comment: the cube with one after each
/// face and vertex refines to the bytes of the plain cube (its faces were refused as listing
/// no vertex numbers).
#[test]
fn comments_after_statements_are_comments() {
    let dir = TempDir::new("trailing-comments");
    let cube = concat!(env!("CARGO_MANIFEST_DIR"), "/../../assets/meshes/cube.obj");
    let text = std::fs::read_to_string(cube).expect("cube");
    let commented: String = text
        .lines()
        .map(|l| {
            if l.starts_with("f ") || l.starts_with("v ") {
                format!("{l} # {}\n", l.len())
            } else {
                format!("{l}\n")
            }
        })
        .collect();
    assert!(commented.contains(" # "));
    let input = dir.file("commented.obj", &commented);
    let (a, b) = (dir.path("a.obj"), dir.path("b.obj"));
    for (from, to) in [(input.as_path(), &a), (std::path::Path::new(cube), &b)] {
        let o = wlsub(&["refine", s(from), "-o", s(to), "--levels", "2"]);
        assert!(o.status.success(), "{}", stderr(&o));
    }
    assert_eq!(std::fs::read(&a).expect("a"), std::fs::read(&b).expect("b"));
}

#[test]
fn mesh_masks_and_analyses_refuse_curve_ends_and_say_a_robust_scheme_is_its_linear_one() {
    for sub in ["mask", "analyze"] {
        let o = wlsub(&[sub, "--mesh", "--face-sides", "4", "--ends", "clamp"]);
        assert_eq!(o.status.code(), Some(1));
        assert!(
            stderr(&o).contains("--ends applies to curves; a mesh's boundaries fit the points"),
            "{}",
            stderr(&o)
        );
        let o = wlsub(&[
            sub,
            "--mesh",
            "--face-sides",
            "5",
            "--robust",
            "l1",
            "--json",
        ]);
        assert!(o.status.success(), "{}", stderr(&o));
        let v: serde_json::Value = serde_json::from_slice(&o.stdout).expect("json");
        assert_eq!(
            v["note"],
            "the robust mode is non-linear; these are the numbers of its linear scheme"
        );
        // The numbers are those of the linear scheme.
        let plain = wlsub(&[sub, "--mesh", "--face-sides", "5", "--json"]);
        let mut p: serde_json::Value = serde_json::from_slice(&plain.stdout).expect("json");
        let key = if sub == "mask" {
            "stencils"
        } else {
            "eigenvalues"
        };
        assert!(v[key].is_array(), "{v}");
        assert_eq!(v[key], p[key].take());
    }
}

/// A mesh project's export and `wlsub refine` of the same cage by the same scheme say what
/// they are in the same first line: counts and settings.
#[test]
fn an_exported_mesh_names_its_settings_as_refine_does() {
    let dir = TempDir::new("mesh-export-header");
    let (exported, refined) = (dir.path("export.obj"), dir.path("refine.obj"));
    let o = wlsub(&["export", "--preset", "cube", "-o", s(&exported)]);
    assert!(o.status.success(), "{}", stderr(&o));
    // The cube preset's first scheme: LS over each face's corners (even ν = 1), 3 levels.
    let cube = concat!(env!("CARGO_MANIFEST_DIR"), "/../../assets/meshes/cube.obj");
    let o = wlsub(&[
        "refine",
        cube,
        "-o",
        s(&refined),
        "--levels",
        "3",
        "--window",
        "even",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let first = |p: &std::path::Path| {
        std::fs::read_to_string(p)
            .expect("read")
            .lines()
            .next()
            .map(str::to_owned)
    };
    // 6 faces · 4 corners = 24 vertices after one level, × 4 per further level.
    assert_eq!(
        first(&exported).as_deref(),
        Some(
            "# wlsub refined mesh, 384 vertices, 386 faces, total surface fit (product weights), \
             uniform, even window, ν = 1, b = 2, degree 1"
        )
    );
    assert_eq!(first(&exported), first(&refined));
}

#[test]
fn a_window_as_large_as_the_cage_is_warned_about() {
    let dir = TempDir::new("whole-cage");
    let out = dir.path("out.obj");
    let cube = shapes_cube_obj();
    let run = |nu: &str| {
        let o = wlsub(&[
            "refine",
            s(&cube),
            "-o",
            s(&out),
            "--levels",
            "2",
            "--window",
            "odd",
            "--nu",
            nu,
        ]);
        assert!(o.status.success(), "{}", stderr(&o));
        stderr(&o)
    };
    // ν = 2 about a vertex of the cube reaches all 8 vertices; ν = 1 reaches 7.
    let wide = run("2");
    assert!(
        wide.contains(
            "warning: 8 of the cage's 8 vertex neighbourhoods reach all of its 8 vertices"
        ),
        "{wide}"
    );
    assert!(!run("1").contains("neighbourhoods reach"));
}

#[test]
fn folded_faces_are_warned_about() {
    let dir = TempDir::new("folded");
    let out = dir.path("out.obj");
    let cube = shapes_cube_obj();
    let run = |levels: &str| {
        let o = wlsub(&["refine", s(&cube), "-o", s(&out), "--levels", levels]);
        assert!(o.status.success(), "{}", stderr(&o));
        stderr(&o)
    };
    // The default odd plane fit folds the cube's 12 edge quads at level 1; by level 3 they
    // are unfolded.
    let one = run("1");
    assert!(
        one.contains("warning: 12 of the 26 faces are folded over"),
        "{one}"
    );
    // They have shrunk the cube to about a quarter of its size then, which is said in numbers.
    let three = run("3");
    assert!(
        three.starts_with("warning: the refined surface is 26% of the size of its cage")
            && three.lines().count() == 1,
        "{three}"
    );
}

#[test]
fn format_obj_writes_a_mesh_under_any_name() {
    let dir = TempDir::new("mesh-format");
    let cube = shapes_cube_obj();
    let (named, plain) = (dir.path("m.json"), dir.path("m.obj"));
    let o = wlsub(&["refine", s(&cube), "-o", s(&named), "--levels", "2"]);
    assert!(!o.status.success());
    assert!(
        stderr(&o).contains("or give --format obj"),
        "{}",
        stderr(&o)
    );
    assert!(!named.exists());
    for (out, extra) in [(&named, &["--format", "obj"][..]), (&plain, &[][..])] {
        let mut args = vec!["refine", s(&cube), "-o", s(out), "--levels", "2"];
        args.extend_from_slice(extra);
        let o = wlsub(&args);
        assert!(o.status.success(), "{args:?}: {}", stderr(&o));
    }
    assert_eq!(
        std::fs::read(&named).expect("named"),
        std::fs::read(&plain).expect("plain")
    );
    let o = wlsub(&["refine", s(&cube), "-o", s(&named), "--format", "json"]);
    assert!(
        stderr(&o).contains("a mesh refines to OBJ"),
        "{}",
        stderr(&o)
    );
}

/// A non-stationary scheme's mesh analysis and mask say which level's rules they are of: by
/// default the analysis is of the stationary limit (level 64), and `--level K` of level K,
/// whose eigenvalues differ from the limit's.
#[test]
fn non_stationary_mesh_reports_name_their_level() {
    let text = |args: &[&str]| {
        let o = wlsub(args);
        assert!(o.status.success(), "{}", stderr(&o));
        String::from_utf8(o.stdout).expect("utf-8")
    };
    let limit = text(&[
        "analyze",
        "--mesh",
        "--face-sides",
        "5",
        "--weight",
        "cosine",
    ]);
    assert!(limit.contains("level: 64 (the stationary limit"), "{limit}");
    let early = text(&[
        "analyze",
        "--mesh",
        "--face-sides",
        "5",
        "--weight",
        "cosine",
        "--level",
        "1",
    ]);
    assert!(early.contains("level: 1 (the rules of level 1)"), "{early}");
    let lambda1 = |t: &str| {
        t.lines()
            .find_map(|l| l.trim().strip_prefix("λ1 = "))
            .and_then(|x| x.parse::<f64>().ok())
            .expect("λ1")
    };
    assert!(lambda1(&early) != lambda1(&limit), "{early}\n{limit}");
    let v = json(&[
        "analyze",
        "--mesh",
        "--face-sides",
        "5",
        "--weight",
        "cosine",
        "--level",
        "1",
        "--json",
    ]);
    assert_eq!(v["level"], 1);
    assert!((v["eigenvalues"][1].as_f64().expect("λ1") - lambda1(&early)).abs() < 1e-11);
    let mask = text(&[
        "mask",
        "--mesh",
        "--face-sides",
        "3",
        "--weight",
        "cosine",
        "--level",
        "2",
    ]);
    assert!(mask.contains("level: 2 (the rules of level 2)"), "{mask}");
    // Stationary schemes have one set of rules and say nothing of levels.
    let plain = text(&["analyze", "--mesh", "--face-sides", "5"]);
    assert!(!plain.contains("level:"), "{plain}");
}

/// The signed volume of an OBJ's faces as a reader fans them, from each face's first corner.
fn fan_volume(obj: &Obj) -> f64 {
    let det = |a: [f64; 3], b: [f64; 3], c: [f64; 3]| {
        a[0] * (b[1] * c[2] - b[2] * c[1]) - a[1] * (b[0] * c[2] - b[2] * c[0])
            + a[2] * (b[0] * c[1] - b[1] * c[0])
    };
    obj.f
        .iter()
        .flat_map(|f| (1..f.len() - 1).map(move |k| (f[0], f[k], f[k + 1])))
        .map(|(a, b, c)| det(obj.v[a], obj.v[b], obj.v[c]) / 6.0)
        .sum()
}

/// A closed surface faces out as a reader triangulates it, even where its faces are far from
/// planar (the tetrahedron at level 2 of a wide quadratic fit, whose volume depends on the
/// triangulation): a face turned over keeps its first corner, so its fan is the one the
/// orientation was decided on, reversed.
#[test]
fn closed_meshes_face_out_as_readers_fan_their_faces() {
    let dir = TempDir::new("mesh-fan-orientation");
    let tetra = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../assets/meshes/tetrahedron.obj");
    let wide = ["--window", "even", "--nu", "2", "--degree", "2"];
    for levels in ["1", "2", "3"] {
        let out = dir.path(&format!("tetra-{levels}.obj"));
        let mut args = vec!["refine", s(&tetra), "-o", s(&out), "--levels", levels];
        args.extend(wide);
        let o = wlsub(&args);
        assert!(o.status.success(), "{}", stderr(&o));
        let obj = read_obj(&out);
        let volume = fan_volume(&obj);
        assert!(volume > 0.0, "level {levels}: volume {volume}");
        let flipped = dir.path(&format!("tetra-{levels}-in.obj"));
        args[3] = s(&flipped);
        args.push("--flip-normals");
        let o = wlsub(&args);
        assert!(o.status.success(), "{}", stderr(&o));
        let inward = fan_volume(&read_obj(&flipped));
        assert!(
            (inward + volume).abs() <= 1e-12 * volume.abs(),
            "{inward} {volume}"
        );
    }
}

/// Small things a reader meets: a face naming vertex 0 is told numbers start at 1, and a
/// stencil weight that is rounding noise about zero prints as 0, not -0.
#[test]
fn vertex_zero_and_negative_zero_read_as_they_should() {
    let dir = TempDir::new("mesh-zero");
    let input = dir.file("zero.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 0 1 2\n");
    let o = wlsub(&["refine", s(&input), "-o", s(&dir.path("out.obj"))]);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        stderr(&o).contains("line 4: the face names vertex 0, but vertex numbers start at 1"),
        "{}",
        stderr(&o)
    );
    let o = wlsub(&["mask", "--mesh", "--face-sides", "4", "--window", "even"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = stdout(&o);
    assert!(!text.contains("-0.000000000000\n"), "{text}");
    assert!(text.contains(" 0.000000000000\n"), "{text}");
}

/// A cage whose faces have no area has no normals: the +z written for them is said to be no
/// direction of the surface's, where a cage scaled to 1e-150 keeps its real normals.
#[test]
fn vertices_without_a_normal_are_warned_about() {
    let dir = TempDir::new("mesh-no-normals");
    let cube = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../assets/meshes/cube.obj"
    ))
    .expect("cube");
    // Every vertex on one line, each at a place of its own (coincident ones would be joined).
    let mut k = 0;
    let collapsed: String = cube
        .lines()
        .map(|l| {
            if l.starts_with("v ") {
                k += 1;
                format!("v {k} 0 0\n")
            } else {
                format!("{l}\n")
            }
        })
        .collect();
    let input = dir.file("point.obj", &collapsed);
    let out = dir.path("out.obj");
    let o = wlsub(&["refine", s(&input), "-o", s(&out), "--levels", "2"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("96 of the 96 vertices have no normal"),
        "{}",
        stderr(&o)
    );
    let o = wlsub(&[
        "refine",
        concat!(env!("CARGO_MANIFEST_DIR"), "/../../assets/meshes/cube.obj"),
        "-o",
        s(&out),
        "--levels",
        "2",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(!stderr(&o).contains("no normal"), "{}", stderr(&o));
}

/// A device named as a mesh is refused before it is read (`/dev/zero` would fill the reader's
/// gigabyte first).
#[cfg(unix)]
#[test]
fn a_device_is_no_mesh() {
    let dir = TempDir::new("mesh-device");
    let link = dir.path("zero.obj");
    std::os::unix::fs::symlink("/dev/zero", &link).expect("link");
    let o = wlsub(&["refine", s(&link), "-o", s(&dir.path("out.obj"))]);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        stderr(&o).contains("a device or folder, not an OBJ file"),
        "{}",
        stderr(&o)
    );
}

/// A tensor fit about a triangle has too few points and falls back to a lower degree: the mask
/// and the analysis say so, as `refine` does, in text and JSON; a quad has no such warning.
#[test]
fn mesh_masks_and_analyses_say_when_they_fell_back_to_a_lower_degree() {
    for sub in ["mask", "analyze"] {
        let args = [
            sub,
            "--mesh",
            "--face-sides",
            "3",
            "--fit",
            "tensor",
            "--window",
            "even",
        ];
        let o = wlsub(&args);
        assert!(o.status.success(), "{}", stderr(&o));
        assert!(
            stdout(&o).contains("were fitted with a lower degree"),
            "{}",
            stdout(&o)
        );
        let mut with_json = args.to_vec();
        with_json.push("--json");
        let v = json(&with_json);
        let warnings = v["warnings"].as_array().expect("warnings");
        assert!(
            warnings
                .iter()
                .any(|w| w.as_str().is_some_and(|w| w.contains("lower degree"))),
            "{v}"
        );
        let quad = json(&[sub, "--mesh", "--face-sides", "4", "--json"]);
        assert_eq!(quad["warnings"], serde_json::json!([]), "{sub}");
    }
}

/// `analyze --mesh --json` gives the local subdivision matrix itself, with the vertex of each
/// row: an affine scheme's rows sum to 1, and row `(s·M + a)·M + b` is `[s, a, b]`.
#[test]
fn analyze_mesh_json_gives_the_matrix_and_its_rows_vertices() {
    let v = json(&["analyze", "--mesh", "--face-sides", "5", "--json"]);
    let size = v["matrix_size"].as_u64().expect("size") as usize;
    let rows = v["matrix"].as_array().expect("matrix");
    let labels = v["matrix_vertices"].as_array().expect("vertices");
    assert_eq!((rows.len(), labels.len()), (size, size));
    let side = ((size / 5) as f64).sqrt().round() as usize;
    assert_eq!(5 * side * side, size);
    for (r, (row, label)) in rows.iter().zip(labels).enumerate() {
        let row = floats(row);
        assert_eq!(row.len(), size);
        assert!((row.iter().sum::<f64>() - 1.0).abs() < 1e-12, "row {r}");
        let l: Vec<u64> = label
            .as_array()
            .expect("label")
            .iter()
            .map(|x| x.as_u64().expect("n"))
            .collect();
        assert_eq!(
            l,
            [r / (side * side), r / side % side, r % side].map(|x| x as u64)
        );
    }
    assert_eq!(v["subdominant_frequency"], 1);
}

/// An open box faces outward at every level, however the scheme flares it: the even ν = 2,
/// degree 2 scheme spreads it into a dish as wide as four times its depth, which on its own
/// shape would count as a sheet and be turned up, into the box. The outward normal at the
/// lowest point of a box open at the top points down, and each face's winding agrees with
/// its vertices' normals.
#[test]
fn an_open_box_faces_outward_at_every_level() {
    let dir = TempDir::new("open-box-levels");
    let cage = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../assets/meshes/open-box.obj"
    );
    for levels in ["1", "2", "3"] {
        let out = dir.path(&format!("box-{levels}.obj"));
        let o = wlsub(&[
            "refine",
            cage,
            "-o",
            s(&out),
            "--levels",
            levels,
            "--window",
            "even",
            "--nu",
            "2",
            "--degree",
            "2",
        ]);
        assert!(o.status.success(), "{}", stderr(&o));
        let obj = read_obj(&out);
        let lowest = (0..obj.v.len())
            .min_by(|&a, &b| obj.v[a][2].total_cmp(&obj.v[b][2]))
            .expect("vertices");
        assert!(
            obj.vn[lowest][2] < -0.5,
            "level {levels}: {:?}",
            obj.vn[lowest]
        );
        // Winding and normals agree: each face's fan normal points as its vertices' do.
        for f in &obj.f {
            let (a, b, c) = (obj.v[f[0]], obj.v[f[1]], obj.v[f[2]]);
            let u = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
            let w = [c[0] - a[0], c[1] - a[1], c[2] - a[2]];
            let n = [
                u[1] * w[2] - u[2] * w[1],
                u[2] * w[0] - u[0] * w[2],
                u[0] * w[1] - u[1] * w[0],
            ];
            let vn = obj.vn[f[0]];
            assert!(
                n[0] * vn[0] + n[1] * vn[1] + n[2] * vn[2] > 0.0,
                "level {levels}"
            );
        }
    }
}

/// Where the leading eigenvalue passes 1 (the even ν = 2, degree 2 scheme about a 31-gon, as
/// the README says), the analysis says the refinement diverges there, not what the eigenvalue 1
/// of the constants winds about; a 5-gon, below 1, keeps the frequency line.
#[test]
fn analyze_mesh_says_a_leading_eigenvalue_above_one_diverges() {
    let wide = ["--window", "even", "--nu", "2", "--degree", "2"];
    let mut args = vec!["analyze", "--mesh", "--face-sides", "31"];
    args.extend(wide);
    let o = wlsub(&args);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = stdout(&o);
    assert!(text.contains("the leading eigenvalue 1.015"), "{text}");
    assert!(text.contains("diverges"), "{text}");
    assert!(!text.contains("rotational frequency"), "{text}");
    args[3] = "5";
    let text = stdout(&wlsub(&args));
    assert!(
        text.contains("rotational frequency") && !text.contains("diverges"),
        "{text}"
    );
}

/// `--face-sides` refuses a negative count with the range faces have, and `--limit-levels`
/// (a curve scheme's limit function) is refused beside `--mesh` rather than ignored.
#[test]
fn mesh_analysis_options_say_what_they_take() {
    let o = wlsub(&["analyze", "--mesh", "--face-sides", "-1"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("a face has 3 to 64 sides"),
        "{}",
        stderr(&o)
    );
    let o = wlsub(&[
        "analyze",
        "--mesh",
        "--face-sides",
        "4",
        "--json",
        "--limit-levels",
        "2",
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("--limit-levels"), "{}", stderr(&o));
    assert!(stderr(&o).contains("--mesh"), "{}", stderr(&o));
}

/// Negative weights (the cosine scheme's level 0 at ν = 2: cos(2.25) < 0) make the fit a
/// saddle point, which NOTES.md says a user must be told: `mask --surface` said so, refining a
/// net or a mesh with the same scheme did not. Both say it now, and the mesh mask too; a
/// scheme of positive weights says nothing of the kind.
#[test]
fn nets_and_meshes_say_when_their_rules_have_negative_weights() {
    let dir = TempDir::new("negative-weights");
    let mut net = String::new();
    for r in 0..7 {
        for c in 0..9 {
            net.push_str(&format!("{r},{c},{}\n", ((r * 3 + c * 5) % 7) as f64 / 7.0));
        }
    }
    let net = dir.file("net.csv", net);
    let cube = concat!(env!("CARGO_MANIFEST_DIR"), "/../../assets/meshes/cube.obj");
    let said = "warning: level 0: some weights are negative; the rule is a saddle point";
    for (input, extra, out) in [
        (s(&net), &["--grid", "7x9"][..], "n.obj"),
        (s(&net), &["--grid", "7x9"][..], "n.csv"),
        (cube, &[][..], "c.obj"),
    ] {
        for (weight, warned) in [("cosine", true), ("inverse:1", false)] {
            let out = dir.path(out);
            let mut args = vec!["refine", input, "-o", s(&out), "--levels", "1", "--nu", "2"];
            args.extend(["--weight", weight]);
            args.extend(extra);
            let o = wlsub(&args);
            assert!(o.status.success(), "{}", stderr(&o));
            assert_eq!(
                stderr(&o).contains(said),
                warned,
                "{args:?}: {}",
                stderr(&o)
            );
        }
    }
    let o = wlsub(&[
        "mask",
        "--mesh",
        "--face-sides",
        "5",
        "--weight",
        "cosine",
        "--nu",
        "2",
        "--json",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: Value = serde_json::from_str(&stdout(&o)).expect("json");
    let warnings = v["warnings"].as_array().expect("warnings");
    assert!(
        warnings.iter().any(|w| w
            .as_str()
            .is_some_and(|w| w.contains("some weights are negative"))),
        "{warnings:?}"
    );
}
