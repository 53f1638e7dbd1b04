//! The `wlsub` command line end to end, as a script uses it.

mod common;

use std::path::Path;

use serde_json::Value;
use wlsub_core::surface::{NET_BLOCK_POINTS, Net, refine_net};
use wlsub_core::{
    Combine, RefineOptions, SchemeParams, SurfaceFit, SurfaceParams, SurfaceScheme, Weight,
    WindowKind,
};

use common::{TempDir, s, stderr, stdout, wlsub, wlsub_with_stdin};

fn json(args: &[&str]) -> Value {
    let o = wlsub(args);
    assert!(o.status.success(), "{}", stderr(&o));
    serde_json::from_slice(&o.stdout).expect("JSON")
}

fn floats(v: &Value) -> Vec<f64> {
    v.as_array()
        .expect("array")
        .iter()
        .map(|x| x.as_f64().expect("number"))
        .collect()
}

#[test]
fn mask_json_has_the_documented_shape() {
    let v = json(&["mask", "--weight", "inverse:1", "--json"]);
    assert_eq!(v["kind"], "curve");
    assert_eq!(v["arity"], 2);
    assert_eq!(v["degree"], 1);
    assert_eq!(v["level"], 0);
    assert_eq!(floats(&v["window"]), vec![-1.0, 0.0, 1.0]);
    let rules = v["rules"].as_array().expect("rules");
    assert_eq!(rules.len(), 2);
    assert_eq!(rules[0]["offset"], -0.25);
    assert_eq!(floats(&rules[0]["weights"]), vec![0.3125, 0.625, 0.0625]);
    assert_eq!(
        rules[0]["exact"],
        serde_json::json!(["5/16", "5/8", "1/16"])
    );
    assert_eq!(rules[1]["offset"], 0.25);
    assert_eq!(
        rules[1]["exact"],
        serde_json::json!(["1/16", "5/8", "5/16"])
    );
    // (2.6): the quartic B-spline's mask.
    let mask = floats(&v["mask"]);
    let expect = [1.0, 5.0, 10.0, 10.0, 5.0, 1.0].map(|c| c / 16.0);
    assert_eq!(mask.len(), 6);
    for (a, b) in mask.iter().zip(expect) {
        assert!((a - b).abs() < 1e-15);
    }
    assert_eq!(v["warnings"], serde_json::json!([]));
}

#[test]
fn mask_defaults_are_least_squares_and_exponential_is_inexact() {
    let v = json(&["mask", "--json"]);
    assert_eq!(
        v["rules"][0]["exact"],
        serde_json::json!(["11/24", "1/3", "5/24"])
    );
    let v = json(&["mask", "--weight", "exponential", "--json"]);
    assert_eq!(v["rules"][0]["exact"], Value::Null);
    let v = json(&["mask", "--weight", "cosine", "--nu", "2", "--json"]);
    let warnings = v["warnings"].as_array().expect("warnings");
    assert!(
        warnings
            .iter()
            .any(|w| w.as_str().unwrap_or("").contains("negative"))
    );
}

#[test]
fn mask_text_is_in_the_papers_notation() {
    let o = wlsub(&["mask", "--weight", "inverse", "--nu", "2"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = stdout(&o);
    assert!(
        text.contains("1/688 (72 f[i-2] + 147 f[i-1] + 378 f[i] + 63 f[i+1] + 28 f[i+2])"),
        "{text}"
    );
}

#[test]
fn surface_mask_json_orders_rules_and_matrices() {
    let v = json(&["mask", "--surface", "--json"]);
    assert_eq!(v["kind"], "surface");
    assert_eq!(floats(&v["window"]), vec![-1.0, 0.0, 1.0]);
    let rules = v["rules"].as_array().expect("rules");
    assert_eq!(rules.len(), 4);
    let offsets: Vec<Vec<f64>> = rules.iter().map(|r| floats(&r["offset"])).collect();
    assert_eq!(
        offsets,
        vec![
            vec![-0.25, -0.25],
            vec![-0.25, 0.25],
            vec![0.25, -0.25],
            vec![0.25, 0.25]
        ]
    );
    // Uniform total degree 1 on 3×3: 1/9 + xλ/6 + yδ/6 (closed form of the LS plane fit).
    let w = &rules[1]["weights"];
    for (i, l) in [-1.0, 0.0, 1.0].iter().enumerate() {
        for (j, d) in [-1.0, 0.0, 1.0].iter().enumerate() {
            let expect = 1.0 / 9.0 + (-0.25) * l / 6.0 + 0.25 * d / 6.0;
            let got = w[i][j].as_f64().expect("number");
            assert!((got - expect).abs() < 1e-14, "[{i}][{j}] {got} vs {expect}");
        }
    }
    let v = json(&["mask", "--surface", "--fit", "tensor", "--json"]);
    assert_eq!(v["rules"][0]["exact"][0][0], "121/576");
}

#[test]
fn refine_closed_chaikin_to_csv_matches_the_classical_rule() {
    let dir = TempDir::new("chaikin");
    let input = dir.file("square.csv", "x,y\n0,0\n1,0\n1,1\n0,1\n");
    let out = dir.path("out.csv");
    let o = wlsub(&[
        "refine",
        s(&input),
        "-o",
        s(&out),
        "--levels",
        "1",
        "--closed",
        "--window",
        "even",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = std::fs::read_to_string(&out).expect("output");
    let pts: Vec<Vec<f64>> = text
        .lines()
        .map(|l| l.split(',').map(|v| v.parse().expect("number")).collect())
        .collect();
    // Chaikin: 3/4 p_i + 1/4 p_{i+1}, 1/4 p_i + 3/4 p_{i+1}.
    let square = [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]];
    assert_eq!(pts.len(), 8);
    for i in 0..4 {
        let (p, q) = (square[i], square[(i + 1) % 4]);
        for (k, (a, b)) in [(0.75, 0.25), (0.25, 0.75)].iter().enumerate() {
            let expect = [a * p[0] + b * q[0], a * p[1] + b * q[1]];
            assert_eq!(pts[2 * i + k], expect.to_vec());
        }
    }
}

/// The square of the Chaikin test as a spreadsheet's regional export, a tab-separated file, a
/// `numpy.savetxt` file and quoted CSV: each refines to the bytes of the plain CSV's output.
#[test]
fn refine_reads_the_separators_other_programs_write() {
    let dir = TempDir::new("dialects");
    let refine = |name: &str, text: &str| {
        let input = dir.file(name, text);
        let o = wlsub(&[
            "refine",
            s(&input),
            "-o",
            "-",
            "--levels",
            "2",
            "--closed",
            "--window",
            "even",
        ]);
        assert!(o.status.success(), "{name}: {}", stderr(&o));
        o.stdout
    };
    let want = refine("square.csv", "x,y\n0,0\n1,0.5\n1,1\n0,1\n");
    assert_eq!(want.iter().filter(|&&b| b == b'\n').count(), 16);
    for (name, text) in [
        ("regional.csv", "x;y\n0;0\n1;0,5\n1;1\n0;1\n"),
        ("tabs.tsv", "x\ty\n0\t0\n1\t0.5\n1\t1\n0\t1\n"),
        (
            "savetxt.txt",
            "0.000000000000000000e+00 0.000000000000000000e+00\n1.0 5.0e-01\n1 1\n0 1\n",
        ),
        (
            "quoted.csv",
            "\"x\",\"y\"\n\"0\",\"0\"\n\"1\",\"0.5\"\n\"1\",\"1\"\n\"0\",\"1\"\n",
        ),
    ] {
        assert_eq!(refine(name, text), want, "{name}");
    }
}

#[test]
fn refine_to_obj_and_json() {
    let dir = TempDir::new("obj");
    let csv: String = (0..10).map(|i| format!("{i},{},{}\n", i * i, -i)).collect();
    let input = dir.file("curve.csv", &csv);
    let obj = dir.path("curve.obj");
    let o = wlsub(&[
        "refine",
        s(&input),
        "-o",
        s(&obj),
        "--levels",
        "3",
        "--nu",
        "2",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let (models, _) = tobj::load_obj(&obj, &tobj::LoadOptions::default()).expect("obj");
    assert_eq!(models[0].mesh.positions.len() / 3, 80);
    let json_out = dir.path("curve.json");
    let o = wlsub(&["refine", s(&input), "-o", s(&json_out), "--levels", "2"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: Value =
        serde_json::from_str(&std::fs::read_to_string(&json_out).expect("read")).expect("json");
    assert_eq!(v["points"].as_array().map(Vec::len), Some(40));
    assert_eq!(v["dimension"], 3);
}

#[test]
fn refine_surface_grid_to_obj_with_normals() {
    let dir = TempDir::new("surface");
    let mut csv = String::new();
    for r in 0..4 {
        for c in 0..5 {
            csv += &format!(
                "{r},{c},{}\n",
                (r as f64 * 0.7).sin() + (c as f64 * 0.4).cos()
            );
        }
    }
    let input = dir.file("net.csv", &csv);
    let obj = dir.path("surface.obj");
    let o = wlsub(&[
        "refine",
        s(&input),
        "-o",
        s(&obj),
        "--grid",
        "4x5",
        "--levels",
        "2",
        "--weight",
        "inverse",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let (models, _) = tobj::load_obj(&obj, &tobj::LoadOptions::default()).expect("obj");
    let mesh = &models[0].mesh;
    assert_eq!(mesh.positions.len() / 3, 16 * 20);
    assert_eq!(mesh.normals.len() / 3, 16 * 20);
    assert_eq!(mesh.face_arities.len(), 15 * 19);
    for n in mesh.normals.chunks(3) {
        let len = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
        assert!((len - 1.0).abs() < 1e-5);
    }
    // A torus-like wrap: closed in both directions keeps rows·b^L × cols·b^L.
    let obj2 = dir.path("torus.obj");
    let o = wlsub(&[
        "refine",
        s(&input),
        "-o",
        s(&obj2),
        "--grid",
        "4x5",
        "--wrap",
        "uv",
        "--levels",
        "1",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let (models, _) = tobj::load_obj(&obj2, &tobj::LoadOptions::default()).expect("obj");
    assert_eq!(models[0].mesh.face_arities.len(), 8 * 10);
}

/// `⅙ Σ a·(b × c)` over the quads of a refined surface's JSON (two triangles each), and the
/// quads whose winding normal disagrees with a corner's normal.
fn json_volume_and_disagreements(doc: &Value) -> (f64, usize) {
    let points = |key: &str| -> Vec<[f64; 3]> {
        doc[key]
            .as_array()
            .expect(key)
            .iter()
            .map(|p| {
                let c = floats(p);
                [c[0], c[1], c[2]]
            })
            .collect()
    };
    let (p, n) = (points("positions"), points("normals"));
    let cross = |a: [f64; 3], b: [f64; 3]| {
        [
            a[1] * b[2] - a[2] * b[1],
            a[2] * b[0] - a[0] * b[2],
            a[0] * b[1] - a[1] * b[0],
        ]
    };
    let dot = |a: [f64; 3], b: [f64; 3]| a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
    let sub = |a: [f64; 3], b: [f64; 3]| [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
    let (mut volume, mut disagree) = (0.0, 0);
    for q in doc["quads"].as_array().expect("quads") {
        let q: Vec<usize> = floats(q).into_iter().map(|i| i as usize).collect();
        for [a, b, c] in [[q[0], q[1], q[2]], [q[0], q[2], q[3]]] {
            volume += dot(p[a], cross(p[b], p[c])) / 6.0;
        }
        let w = cross(sub(p[q[2]], p[q[0]]), sub(p[q[3]], p[q[1]]));
        if q.iter().any(|&i| dot(w, n[i]) <= 0.0) {
            disagree += 1;
        }
    }
    (volume, disagree)
}

#[test]
fn surfaces_written_as_json_face_out_as_obj_does_and_flip_with_it() {
    let dir = TempDir::new("json-normals");
    // An 8 × 12 torus net whose columns run clockwise about the tube: refined as it is, its
    // normals point into the tube.
    let mut csv = String::new();
    for i in 0..8 {
        for j in 0..12 {
            let (u, v) = (
                std::f64::consts::TAU * f64::from(i) / 8.0,
                -std::f64::consts::TAU * f64::from(j) / 12.0,
            );
            let r = 2.0 + 0.7 * v.cos();
            csv += &format!("{},{},{}\n", r * u.cos(), r * u.sin(), 0.7 * v.sin());
        }
    }
    let input = dir.file("torus.csv", &csv);
    let refine = |out: &Path, extra: &[&str]| {
        let mut args = vec![
            "refine",
            s(&input),
            "-o",
            s(out),
            "--grid",
            "8x12",
            "--wrap",
            "uv",
            "--levels",
            "2",
        ];
        args.extend_from_slice(extra);
        let o = wlsub(&args);
        assert!(o.status.success(), "{args:?}: {}", stderr(&o));
    };
    let read = |path: &Path| -> Value {
        serde_json::from_slice(&std::fs::read(path).expect("json")).expect("JSON")
    };
    // The volume of the torus sampled, 2π² R r²: the plane fits shrink the coarse tube to
    // about half of it.
    let solid = 2.0 * std::f64::consts::PI.powi(2) * 2.0 * 0.7 * 0.7;
    let (json, flipped) = (dir.path("t.json"), dir.path("flipped.json"));
    refine(&json, &[]);
    refine(&flipped, &["--flip-normals"]);
    let (v, bad) = json_volume_and_disagreements(&read(&json));
    assert!(v > 0.3 * solid && v < solid, "volume {v} against {solid}");
    assert_eq!(bad, 0);
    let (vf, bad) = json_volume_and_disagreements(&read(&flipped));
    assert!((vf + v).abs() < 1e-9 * v, "{vf} against {v}");
    assert_eq!(bad, 0);
    // The OBJ of the same run: the same normals, vertex for vertex.
    let obj = dir.path("t.obj");
    refine(&obj, &[]);
    let obj_normals: Vec<f64> = std::fs::read_to_string(&obj)
        .expect("obj")
        .lines()
        .filter_map(|l| l.strip_prefix("vn "))
        .flat_map(|l| l.split(' ').map(|x| x.parse::<f64>().expect("number")))
        .collect();
    let json_normals: Vec<f64> = read(&json)["normals"]
        .as_array()
        .expect("normals")
        .iter()
        .flat_map(floats)
        .collect();
    assert_eq!(obj_normals.len(), json_normals.len());
    assert_eq!(obj_normals, json_normals);
    // The positions stay in grid order, though the orientation turned this torus over: point
    // (r, c) of the refined net is positions[r·cols + c] in the JSON and the OBJ, as in the CSV.
    let grid_csv = dir.path("grid.csv");
    refine(&grid_csv, &[]);
    let grid: Vec<f64> = std::fs::read_to_string(&grid_csv)
        .expect("csv")
        .lines()
        .filter(|l| !l.starts_with('#'))
        .flat_map(|l| l.split(',').map(|x| x.parse::<f64>().expect("number")))
        .collect();
    let json_points: Vec<f64> = read(&json)["positions"]
        .as_array()
        .expect("positions")
        .iter()
        .flat_map(floats)
        .collect();
    let obj_points: Vec<f64> = std::fs::read_to_string(&obj)
        .expect("obj")
        .lines()
        .filter_map(|l| l.strip_prefix("v "))
        .flat_map(|l| l.split(' ').map(|x| x.parse::<f64>().expect("number")))
        .collect();
    assert_eq!(grid.len(), 32 * 48 * 3);
    assert_eq!(json_points, grid);
    assert_eq!(obj_points, grid);
    // CSV has no normals to turn over.
    let csv_out = dir.path("t.csv");
    let o = wlsub(&[
        "refine",
        s(&input),
        "-o",
        s(&csv_out),
        "--grid",
        "8x12",
        "--wrap",
        "uv",
        "--flip-normals",
    ]);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("CSV holds neither"), "{}", stderr(&o));
    assert!(!csv_out.exists());
}

/// The refined net of the CSV input `input` as the core writes it: `write_points_csv` of
/// `refine_net`, the bytes `wlsub refine` wrote before it streamed nets.
fn refined_net_csv(
    input: &Path,
    grid: (usize, usize),
    wrap: (bool, bool),
    params: SurfaceParams,
    levels: u32,
) -> Vec<u8> {
    let file = std::fs::File::open(input).expect("input");
    let table = wlsub_core::io::read_points_csv(file).expect("table");
    let net = Net::new(grid.0, grid.1, table.points, wrap.0, wrap.1).expect("net");
    let scheme = SurfaceScheme::new(params).expect("scheme");
    let opts = RefineOptions::default().with_levels(levels);
    let grid = refine_net(&scheme, &net, &opts).expect("refine");
    // The cases are large enough for the last level to be streamed in several blocks.
    assert!(
        grid.points.len() > NET_BLOCK_POINTS,
        "{} points",
        grid.points.len()
    );
    let mut bytes = Vec::new();
    wlsub_core::io::write_points_csv(&mut bytes, &grid.points, 3).expect("csv");
    bytes
}

#[test]
fn a_net_streamed_to_csv_is_the_refined_net_byte_for_byte() {
    let dir = TempDir::new("net-csv-stream");
    // (rows, cols, --wrap, --fit, --arity, --window, --nu, --degree, --levels)
    let cases = [
        (12, 12, "none", "tensor", 2, "odd", 1, 1, 4),
        (12, 13, "uv", "total", 2, "even", 1, 1, 4),
        (8, 8, "u", "tensor", 3, "odd", 1, 1, 3),
        (9, 7, "v", "total", 3, "even", 2, 2, 3),
        (12, 11, "u", "total", 2, "odd", 2, 2, 4),
    ];
    for (rows, cols, wrap, fit, arity, window, nu, degree, levels) in cases {
        let text: String = (0..rows * cols)
            .map(|i| {
                let (r, c) = ((i / cols) as f64, (i % cols) as f64);
                format!(
                    "{r},{c},{}\n",
                    (0.7 * r).sin() + (0.4 * c).cos() + 0.01 * (i % 7) as f64
                )
            })
            .collect();
        let input = dir.file("net.csv", &text);
        let out = dir.path("out.csv");
        let grid = format!("{rows}x{cols}");
        let (nu_arg, degree_arg, arity_arg, levels_arg) = (
            nu.to_string(),
            degree.to_string(),
            arity.to_string(),
            levels.to_string(),
        );
        let o = wlsub(&[
            "refine",
            s(&input),
            "-o",
            s(&out),
            "--grid",
            &grid,
            "--wrap",
            wrap,
            "--fit",
            fit,
            "--arity",
            &arity_arg,
            "--window",
            window,
            "--nu",
            &nu_arg,
            "--degree",
            &degree_arg,
            "--weight",
            "inverse:1",
            "--levels",
            &levels_arg,
        ]);
        assert!(o.status.success(), "{}", stderr(&o));
        let params = SurfaceParams {
            curve: SchemeParams {
                window: window.parse::<WindowKind>().expect("window"),
                weight: Weight::Inverse { power: 1.0 },
                ..SchemeParams::default()
                    .with_nu(nu)
                    .with_arity(arity)
                    .with_degree(degree)
            },
            fit: fit.parse::<SurfaceFit>().expect("fit"),
            combine: Combine::Product,
        };
        let wraps = (wrap.contains('u'), wrap.contains('v'));
        let want = refined_net_csv(&input, (rows, cols), wraps, params, levels);
        let got = std::fs::read(&out).expect("output");
        assert!(
            got == want,
            "{grid} --wrap {wrap} --fit {fit} -b {arity} {window}: {} bytes, want {}",
            got.len(),
            want.len()
        );
    }
}

/// Runs a failing command: exit code non-zero, one line on stderr containing `needle`, and
/// no output file.
fn fails(args: &[&str], needle: &str, output: &Path) {
    let o = wlsub(args);
    let err = stderr(&o);
    assert!(!o.status.success(), "expected failure for {args:?}");
    assert_eq!(err.trim_end().lines().count(), 1, "not one line: {err}");
    assert!(err.contains(needle), "'{needle}' not in: {err}");
    assert!(!output.exists(), "output written on failure");
}

#[test]
fn bad_input_gets_one_clear_line_and_no_output() {
    let dir = TempDir::new("errors");
    let out = dir.path("out.csv");
    let o = s(&out);
    let malformed = dir.file("bad.csv", "1,2\n3,4\n5,oops\n");
    fails(
        &["refine", s(&malformed), "-o", o],
        "line 3: 'oops' is not a number",
        &out,
    );
    let mixed = dir.file("mixed.csv", "1,2\n3,4,5\n");
    fails(
        &["refine", s(&mixed), "-o", o],
        "line 2: this row has 3 numbers",
        &out,
    );
    let nan = dir.file("nan.csv", "1,2\ninf,4\n5,6\n");
    fails(
        &["refine", s(&nan), "-o", o],
        "line 2: 'inf' is not a finite number",
        &out,
    );
    let short = dir.file("short.csv", "0,0\n1,1\n2,0\n3,1\n");
    fails(
        &["refine", s(&short), "-o", o, "--nu", "2"],
        "short.csv': the polygon has 4 points, but the 5-point window (ν = 2, odd) needs at \
         least 5; a smaller --nu takes them",
        &out,
    );
    // Two points: the file named, and the window that takes them, which does.
    let two = dir.file("two.csv", "0,0\n1,1\n");
    fails(
        &["refine", s(&two), "-o", o],
        "two.csv': the polygon has 2 points, but the 3-point window (ν = 1, odd) needs at least \
         3; the even window of ν = 1 (--window even --nu 1) takes 2",
        &out,
    );
    let w = wlsub(&["refine", s(&two), "-o", o, "--window", "even", "--nu", "1"]);
    assert!(w.status.success(), "{}", stderr(&w));
    std::fs::remove_file(&out).expect("the even window's output");
    let ok = dir.file("ok.csv", "0,0\n1,1\n2,0\n3,1\n4,0\n");
    fails(
        &["refine", s(&ok), "-o", o, "--degree", "4"],
        "degree 4 needs at least 5 points in the window",
        &out,
    );
    fails(
        &["refine", s(&ok), "-o", o, "--weight", "tricube:0.1"],
        "singular",
        &out,
    );
    fails(
        &["refine", s(&ok), "-o", o, "--levels", "40"],
        "more than the budget of",
        &out,
    );
    fails(
        &[
            "refine",
            s(&ok),
            "-o",
            o,
            "--levels",
            "24",
            "--max-points",
            "50000000",
        ],
        "more than the limit of 50000000 points",
        &out,
    );
    fails(
        &["refine", s(&dir.path("missing.csv")), "-o", o],
        "cannot open",
        &out,
    );
    fails(
        &["refine", s(&ok), "-o", s(&dir.path("out.txt"))],
        "output format",
        &dir.path("out.txt"),
    );
    // A save into a folder that does not exist names the folder, not a temporary file.
    let nowhere = dir.path("no such folder").join("out.csv");
    fails(
        &["refine", s(&ok), "-o", s(&nowhere)],
        &format!(
            "cannot write '{}': the folder does not exist ({})",
            nowhere.display(),
            dir.path("no such folder").display()
        ),
        &nowhere,
    );
    // A newline in a name is written as `\n`: the message stays one line.
    let strange = dir.path("d\nir").join("out.csv");
    let run = wlsub(&["refine", s(&ok), "-o", s(&strange)]);
    assert_eq!(run.status.code(), Some(1));
    let e = stderr(&run);
    assert_eq!(e.lines().count(), 1, "{e}");
    assert!(
        e.contains("d\\nir/out.csv': the folder does not exist ("),
        "{e}"
    );
    // Refining a file into itself, by its name or by a link to it, would lose the input.
    let before = std::fs::read(&ok).expect("input");
    let link = dir.path("link.csv");
    std::fs::hard_link(&ok, &link).expect("hard link");
    for same in [&ok, &link] {
        let o = wlsub(&["refine", s(&ok), "-o", s(same)]);
        assert!(!o.status.success());
        let e = stderr(&o);
        assert!(
            e.contains("is the input file") && e.trim().lines().count() == 1,
            "{e}"
        );
        assert_eq!(std::fs::read(&ok).expect("input"), before);
    }
    fails(&["mask", "--weight", "gaussian:-2"], "positive", &out);
    fails(&["mask", "--arity", "1"], "arity", &out);
    let binary = dir.path("binary.csv");
    std::fs::write(&binary, [0xff, 0xfe, 0x00, 0x41]).expect("write");
    fails(&["refine", s(&binary), "-o", o], "line 1", &out);
}

/// `-` is standard input and output, as for other Unix tools: piped points refine to the bytes
/// the output file would hold, in each format, a mesh too; and a reader that stops early (as
/// `| head` does) is no error.
#[test]
fn a_dash_refines_from_standard_input_to_standard_output() {
    let dir = TempDir::new("stdio");
    let points = "0,0\n1,1\n2,0\n3,1.5\n4,0\n5,1\n";
    let input = dir.file("in.csv", points);
    for (format, name) in [("csv", "out.csv"), ("json", "out.json"), ("obj", "out.obj")] {
        let file = dir.path(name);
        let o = wlsub(&["refine", s(&input), "-o", s(&file), "--levels", "3"]);
        assert!(o.status.success(), "{}", stderr(&o));
        let args = [
            "refine", "-", "-o", "-", "--levels", "3", "--format", format,
        ];
        let piped = wlsub_with_stdin(&args, points.as_bytes());
        assert!(piped.status.success(), "{format}: {}", stderr(&piped));
        assert_eq!(
            piped.stdout,
            std::fs::read(&file).expect("file"),
            "{format}"
        );
    }
    // Without --format, standard output is CSV; a file named `-` where it runs is not the
    // stream, nor the input the output would replace.
    std::fs::write(dir.path("-"), points).expect("a file named -");
    let piped = std::process::Command::new(env!("CARGO_BIN_EXE_wlsub"))
        .args(["refine", "-", "-o", "-", "--levels", "3"])
        .current_dir(dir.path(""))
        .stdin(std::fs::File::open(&input).expect("input"))
        .output()
        .expect("run");
    assert!(piped.status.success(), "{}", stderr(&piped));
    assert_eq!(
        piped.stdout,
        std::fs::read(dir.path("out.csv")).expect("csv")
    );
    // A mesh writes OBJ to standard output.
    let cage =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/meshes/cube.obj");
    let file = dir.path("cube.obj");
    assert!(
        wlsub(&["refine", s(&cage), "-o", s(&file), "--levels", "2"])
            .status
            .success()
    );
    let o = wlsub(&["refine", s(&cage), "-o", "-", "--levels", "2"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(o.stdout, std::fs::read(&file).expect("obj"));
    // Bad input on standard input: one line, as for files.
    let o = wlsub_with_stdin(&["refine", "-", "-o", "-"], b"1,2\n3,x\n");
    assert!(!o.status.success() && o.stdout.is_empty());
    assert!(
        stderr(&o).contains("line 2: 'x' is not a number"),
        "{}",
        stderr(&o)
    );
    // 6 · 2^16 lines, far more than a pipe holds: the reader takes a few and goes away.
    let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_wlsub"))
        .args(["refine", s(&input), "-o", "-", "--levels", "16"])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("run");
    let mut first = [0u8; 64];
    std::io::Read::read_exact(child.stdout.as_mut().expect("stdout"), &mut first).expect("read");
    drop(child.stdout.take());
    let o = child.wait_with_output().expect("wait");
    assert!(o.status.success() && o.stderr.is_empty(), "{}", stderr(&o));
}

#[test]
fn analyze_json_reports_smoothness_from_closed_forms() {
    // The paper's M3 mask is the quartic B-spline's: Hölder exponent exactly 4, C^3.
    let v = json(&["analyze", "--weight", "inverse", "--json"]);
    for key in [
        "sum_rules",
        "generation_degree",
        "reproduction_degree",
        "continuity",
        "holder",
        "support",
        "variance_factors",
    ] {
        assert!(v.get(key).is_some(), "missing {key}");
    }
    let h = floats(&v["holder"]);
    assert!(
        h[0] <= 4.0 + 1e-9 && h[1] >= 4.0 - 1e-9 && h[1] - h[0] < 0.01,
        "{h:?}"
    );
    assert_eq!(v["continuity"], 3);
    assert_eq!(v["sum_rules"], 5);
    // Chaikin (even window, ν = 1): exactly 2, C^1; each rule's Σc² = 9/16 + 1/16.
    let v = json(&["analyze", "--window", "even", "--json"]);
    let h = floats(&v["holder"]);
    assert!(
        (h[0] - 2.0).abs() < 0.01 && (h[1] - 2.0).abs() < 0.01,
        "{h:?}"
    );
    assert_eq!(v["continuity"], 1);
    assert_eq!(floats(&v["variance_factors"]), vec![0.625, 0.625]);
    assert_eq!(floats(&v["support"]), vec![-2.0, 1.0]);
    assert!(v.get("level_distances").is_none());
    // The cosine scheme: distances to the LS limit shrink like 4^-k.
    let v = json(&["analyze", "--weight", "cosine", "--json"]);
    let d = floats(&v["level_distances"]);
    assert!(d.len() >= 8 && d.windows(2).all(|w| w[1] < w[0]));
    assert!((d[7] / d[6] - 0.25).abs() < 0.01);
    assert_eq!(v["asymptotically_similar"], true);
}

#[test]
fn analyze_counts_every_sum_rule_of_high_degree_fits() {
    // A least squares fit of degree p reproduces degree p: ν = 12, p = 14 was reported with 11
    // sum rules and reproduction degree 10.
    for (nu, degree, sum_rules) in [("12", "14", 15), ("16", "16", 17), ("12", "16", 17)] {
        let v = json(&["analyze", "--nu", nu, "--degree", degree, "--json"]);
        assert_eq!(v["sum_rules"], sum_rules, "ν = {nu}, p = {degree}");
        assert_eq!(v["reproduction_degree"], degree.parse::<u64>().expect("p"));
        assert_eq!(v["exact_degrees"], true);
        assert_eq!(v["warnings"], serde_json::json!([]));
    }
    let o = wlsub(&["analyze", "--nu", "12", "--degree", "14"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = stdout(&o);
    assert!(text.contains("sum rules: 15\n"), "{text}");
    assert!(text.contains("reproduction degree: 14 "), "{text}");
    assert!(!text.contains("warning"), "{text}");
    // The trigonometric rules of level 0 reproduce the constants only.
    let v = json(&["analyze", "--basis", "trig:1", "--level", "0", "--json"]);
    assert_eq!(
        (v["sum_rules"].as_u64(), v["reproduction_degree"].as_u64()),
        (Some(1), Some(0))
    );
}

#[test]
fn analyze_warns_where_floating_point_cannot_decide() {
    // Gaussian weights far narrower than the window: the 18th sum rule fails by 4e-10 of the
    // size of its terms, within what floating-point rules can resolve.
    let args = [
        "analyze",
        "--weight",
        "gaussian:3",
        "--nu",
        "32",
        "--degree",
        "16",
    ];
    let o = wlsub(&args);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = stdout(&o);
    assert!(text.contains("sum rules: 17\n"), "{text}");
    assert!(
        text.contains("warning: sum rules: whether there are more than 17 cannot be decided"),
        "{text}"
    );
    let mut json_args = args.to_vec();
    json_args.push("--json");
    let v = json(&json_args);
    assert_eq!(v["exact_degrees"], false);
    let warnings = v["warnings"].as_array().expect("warnings");
    assert_eq!(warnings.len(), 1, "{warnings:?}");
    assert!(
        warnings[0]
            .as_str()
            .is_some_and(|w| w.contains("17 is a lower bound"))
    );
}

#[test]
fn whole_inverse_powers_have_exact_rules() {
    // The rules of 1/d^9, ν = 1, line fit, solved exactly (Python's `fractions`).
    let v = json(&["mask", "--weight", "inverse:9", "--json"]);
    assert_eq!(
        v["rules"][0]["exact"],
        serde_json::json!(["651045/2630416", "992965/1315208", "-6559/2630416"])
    );
    assert_eq!(
        v["rules"][1]["exact"],
        serde_json::json!(["-6559/2630416", "992965/1315208", "651045/2630416"])
    );
    assert_eq!(v["warnings"], serde_json::json!([]));
    let o = wlsub(&["mask", "--weight", "inverse:9"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stdout(&o).contains("1/2630416 (651045 f[i-1] + 1985930 f[i] - 6559 f[i+1])"),
        "{}",
        stdout(&o)
    );
    // Every whole power up to 16 is exact or says why not.
    for k in 10..=16 {
        for nu in ["1", "3", "12"] {
            let weight = format!("inverse:{k}");
            let v = json(&[
                "mask", "--weight", &weight, "--nu", nu, "--degree", "2", "--json",
            ]);
            let exact = v["rules"]
                .as_array()
                .expect("rules")
                .iter()
                .all(|r| !r["exact"].is_null());
            let skipped = v["warnings"].as_array().expect("warnings").iter().any(|w| {
                w.as_str()
                    .is_some_and(|w| w.contains("exact fractions were skipped"))
            });
            assert!(exact || skipped, "{weight}, ν = {nu}: {v}");
        }
    }
}

#[test]
fn analyze_text_and_errors() {
    let o = wlsub(&["analyze", "--weight", "inverse"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stdout(&o).contains("continuity: C^3"), "{}", stdout(&o));
    let o = wlsub(&["analyze", "--basis", "trig:auto"]);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("trig:OMEGA"));
}

/// The cosine scheme's level 0 at ν = 3 has weights down to cos(3.25) < 0 and a difference
/// scheme that expands: the analysis says its rules are the residual's maximum, and that a
/// Hölder exponent below 0 rules convergence out, in text and JSON.
#[test]
fn analyze_says_what_negative_weights_make_and_when_a_scheme_diverges() {
    let args = ["analyze", "--weight", "cosine", "--nu", "3", "--level", "0"];
    let o = wlsub(&args);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = stdout(&o);
    assert!(
        text.contains("warning: level 0: some weights are negative; the rule is the maximum"),
        "{text}"
    );
    assert!(
        text.contains("continuity: none: the Hölder exponent is below 0"),
        "{text}"
    );
    let mut with_json = args.to_vec();
    with_json.push("--json");
    let v = json(&with_json);
    assert!(v["holder"][1].as_f64().expect("upper bound") < 0.0, "{v}");
    assert!(
        v["warnings"]
            .as_array()
            .expect("warnings")
            .iter()
            .any(|w| w.as_str().is_some_and(|w| w.contains("negative"))),
        "{v}"
    );
    // Stationary LS has no such warning.
    let plain = json(&["analyze", "--json"]);
    assert_eq!(plain["warnings"], serde_json::json!([]));
}

#[test]
fn noise_benchmark_prints_its_table() {
    let v = json(&["noise", "--draws", "2", "--json"]);
    let rows = v["rows"].as_array().expect("rows");
    assert!(rows.len() > 24);
    assert!(
        rows.iter()
            .all(|r| r["rmse"].as_f64().is_some_and(|x| x > 0.0 && x < 1.0))
    );
    assert!(
        v["lowess"]["rmse"]
            .as_f64()
            .is_some_and(|x| x > 0.0 && x < 0.2)
    );
}

#[test]
fn conics_command_shows_the_paper_shrinking_and_the_trig_basis_exact() {
    let v = json(&["conics", "--json"]);
    let rows = v["rows"].as_array().expect("rows");
    let by_name = |prefix: &str| {
        rows.iter()
            .find(|r| r["scheme"].as_str().is_some_and(|s| s.starts_with(prefix)))
            .expect("row")
    };
    // NOTES.md item 5: about 0.81 for (2.10) from level 0, about 0.77 for LS.
    let paper = by_name("paper (2.10), cosine, k0 = 0")["max_radius"]
        .as_f64()
        .expect("r");
    assert!((paper - 0.81).abs() < 0.01, "{paper}");
    let ls = by_name("LS")["max_radius"].as_f64().expect("r");
    assert!((ls - 0.77).abs() < 0.01, "{ls}");
    for r in rows
        .iter()
        .filter(|r| r["scheme"].as_str().is_some_and(|s| s.starts_with("trig")))
    {
        assert!(r["max_radius_error"].as_f64().expect("e") < 1e-9);
        assert_eq!(r["points_out"], 8 * 64);
    }
}

#[test]
fn bench_json_has_the_documented_shape() {
    let v = json(&["bench", "--json", "--runs", "1"]);
    for key in ["curve_refine", "surface_tensor", "surface_total"] {
        for field in ["points_out", "seconds", "copy_seconds", "ratio"] {
            assert!(
                v[key][field].as_f64().is_some_and(|x| x > 0.0),
                "{key}.{field}"
            );
        }
    }
    assert_eq!(v["curve_refine"]["points_out"], 1_000_000);
    for field in ["full_seconds", "local_seconds", "speedup"] {
        assert!(
            v["local_update"][field].as_f64().is_some_and(|x| x > 0.0),
            "{field}"
        );
    }
    // A moved vertex of a net refined 4 levels (b = 2, 3-point windows) changes 76² points:
    // each level's span grows from n to 2 (n + 2), so 1 → 6 → 16 → 36 → 76 in each direction.
    for size in ["surface_64", "surface_128"] {
        let s = &v["local_update"][size];
        assert_eq!(s["changed_points"], 76 * 76, "{size}");
        for field in [
            "full_seconds",
            "local_seconds",
            "same_vertex_seconds",
            "memory_floor_seconds",
        ] {
            assert!(s[field].as_f64().is_some_and(|x| x > 0.0), "{size}.{field}");
        }
        let floor = s["memory_floor_speedup"]
            .as_f64()
            .expect("memory_floor_speedup");
        let want = s["full_seconds"].as_f64().unwrap_or(0.0)
            / s["memory_floor_seconds"].as_f64().unwrap_or(1.0);
        assert!(
            (floor - want).abs() <= 1e-9 * want,
            "{size}: {floor} against {want}"
        );
    }
    assert!(v["threads"].as_u64().is_some_and(|t| t >= 1));
    // Real `refine` runs: each holds at least its output (8 bytes per coordinate), except a
    // net written as CSV, whose last level is streamed: it holds the level before, 512².
    for (key, points, point_bytes) in [
        ("cli_memory", 2_000_000u64, 16u64),
        ("cli_memory_net", 1_048_576, 24),
    ] {
        for format in ["csv", "obj", "json"] {
            let m = &v[key][format];
            assert_eq!(m["points_out"], points, "{key}.{format}");
            let peak = m["peak_bytes"].as_u64().expect("peak_bytes");
            let minimum = m["minimum_bytes"].as_u64().expect("minimum_bytes");
            let held = if (key, format) == ("cli_memory_net", "csv") {
                points / 4
            } else {
                points
            };
            assert!(peak >= held * point_bytes, "{key}.{format}: peak {peak}");
            if held < points {
                // Less than the refined grid alone, with the process: it is never held whole.
                assert!(peak < points * point_bytes, "{key}.{format}: peak {peak}");
            }
            let ratio = m["ratio"].as_f64().expect("ratio");
            assert!((ratio - peak as f64 / minimum as f64).abs() < 1e-9);
        }
    }
    // The studio's drag scenes: L = 9, b = 3 on a 21-gon for LS and WLS (2 × 21 · 3⁹ points),
    // two 448² surfaces, and a quad sphere of 6 · 24² faces refined 3 levels twice (each
    // level has 4 vertices per face of the level before: 4 · 4 · 4 · 3456 each); a drag
    // uploads no more than the view can show.
    let drag = &v["studio_drag"];
    assert_eq!(drag["curve"]["points"], 2 * 21 * 3u64.pow(9));
    assert_eq!(drag["surface"]["points"], 2 * 448 * 448);
    assert_eq!(drag["mesh"]["points"], 2 * 64 * 6 * 24 * 24);
    for scene in ["curve", "surface", "mesh"] {
        let d = &drag[scene];
        for field in ["drag_seconds", "full_seconds"] {
            assert!(
                d[field].as_f64().is_some_and(|x| x > 0.0),
                "{scene}.{field}"
            );
        }
        assert_eq!(d["view_pixels"], serde_json::json!([1600, 900]));
        let uploaded = d["uploaded_vertices"].as_u64().expect("uploaded_vertices");
        let limit = d["upload_limit"].as_u64().expect("upload_limit");
        assert!(
            uploaded > 0 && uploaded <= limit,
            "{scene}: {uploaded} > {limit}"
        );
    }
    assert_eq!(drag["curve"]["upload_limit"], 4 * 1600);
    assert_eq!(drag["surface"]["upload_limit"], 1600 * 900 / 4);
    assert_eq!(drag["mesh"]["upload_limit"], 1600 * 900 / 4);
}

/// A folder as `refine`'s output is named a folder, whatever its name or `--format` says.
#[test]
fn a_folder_as_the_output_is_called_a_folder() {
    let dir = TempDir::new("refine-folder");
    let input = dir.file("p.csv", "0,0\n1,0\n1,1\n0,1\n");
    let folder = dir.path("out");
    std::fs::create_dir_all(&folder).expect("folder");
    for extra in [&[][..], &["--format", "csv"][..]] {
        let mut args = vec!["refine", s(&input), "-o", s(&folder), "--closed"];
        args.extend_from_slice(extra);
        let o = wlsub(&args);
        assert_eq!(o.status.code(), Some(1));
        assert!(
            stderr(&o).contains("that is a folder; name a file"),
            "{}",
            stderr(&o)
        );
    }
}

/// Negative numbers and conflicting options get the reason, not "unexpected argument" or a
/// silently dropped option.
#[test]
fn negative_numbers_and_conflicts_are_named() {
    let dir = TempDir::new("negative-conflicts");
    let input = dir.file("p.csv", "0,0\n1,0\n1,1\n0,1\n");
    let out = dir.path("out.csv");
    let cases: [(&[&str], &str); 5] = [
        (
            &["noise", "--seed", "-1"],
            "'--seed <SEED>': must be 0 or more",
        ),
        (
            &["refine", s(&input), "-o", s(&out), "--grid", "-6x-6"],
            "--grid takes ROWSxCOLS",
        ),
        (
            &[
                "export",
                "--preset",
                "default",
                "--scheme",
                "-1",
                "-o",
                s(&out),
            ],
            "no curve scheme '-1' (the project has 2 curve schemes: #0 = LS (uniform), #1 = WLS (inverse distance))",
        ),
        (
            &["mask", "--surface", "--mesh", "--face-sides", "4"],
            "cannot be used with",
        ),
        (
            &[
                "refine",
                s(&input),
                "-o",
                s(&out),
                "--closed",
                "--ends",
                "clamp",
            ],
            "a --closed curve has none",
        ),
    ];
    for (args, says) in cases {
        let o = wlsub(args);
        assert!(!o.status.success(), "{args:?}");
        assert!(stderr(&o).contains(says), "{args:?}: {}", stderr(&o));
        assert!(!out.exists(), "{args:?}");
    }
}

/// A CSV file larger than the reader takes is refused at once, by its size, not after reading
/// 256 MiB of it.
#[test]
fn an_oversized_csv_is_refused_by_its_size() {
    let dir = TempDir::new("oversized-csv");
    let big = dir.path("big.csv");
    std::fs::File::create(&big)
        .and_then(|f| f.set_len(300 << 20))
        .expect("sparse file");
    let out = dir.path("out.csv");
    let o = wlsub(&["refine", s(&big), "-o", s(&out)]);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        stderr(&o).contains("the file is larger than 268435456 bytes"),
        "{}",
        stderr(&o)
    );
    assert!(!out.exists());
}

/// `mask` writes a ternary rule's evaluation points as the fractions they are (x = ∓1/3), and
/// a binary one's as its short decimals, as the README shows them.
#[test]
fn mask_writes_evaluation_points_as_readers_do() {
    let text = |args: &[&str]| {
        let o = wlsub(args);
        assert!(o.status.success(), "{}", stderr(&o));
        stdout(&o)
    };
    let ternary = text(&["mask", "--arity", "3", "--weight", "inverse"]);
    for x in ["(x = -1/3)", "(x = 0)", "(x = 1/3)"] {
        assert!(ternary.contains(x), "{x}: {ternary}");
    }
    let even = text(&["mask", "--arity", "3", "--window", "even"]);
    for x in ["(x = 1/6)", "(x = 0.5)", "(x = 5/6)"] {
        assert!(even.contains(x), "{x}: {even}");
    }
    let binary = text(&["mask", "--weight", "inverse", "--nu", "2"]);
    assert!(
        binary.contains("(x = -0.25)") && binary.contains("(x = 0.25)"),
        "{binary}"
    );
}

/// Help and version written to a full disk fail as any output does (they said nothing and
/// ended with 0), and every command's failed standard output says it was standard output.
#[test]
fn help_and_output_to_a_full_disk_are_errors_that_say_so() {
    let full = || std::fs::OpenOptions::new().write(true).open("/dev/full");
    let Ok(_) = full() else {
        return;
    };
    for args in [
        &["--help"][..],
        &["--version"],
        &["mask", "--help"],
        &["mask"],
        &["analyze"],
        &["presets"],
    ] {
        let o = std::process::Command::new(env!("CARGO_BIN_EXE_wlsub"))
            .args(args)
            .stdout(full().expect("/dev/full"))
            .output()
            .expect("run");
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(1), "{args:?}: {err}");
        assert!(
            err.starts_with("error: cannot write to standard output: "),
            "{args:?}: {err}"
        );
    }
}

/// A grid of no rows, and an output whose name says no format, are refused with the way out.
#[test]
fn empty_grids_and_nameless_outputs_say_what_to_give() {
    let dir = TempDir::new("grid-format");
    let csv = dir.path("net.csv");
    let rows: Vec<String> = (0..9).map(|i| format!("{},{},0", i / 3, i % 3)).collect();
    std::fs::write(&csv, rows.join("\n")).expect("write");
    let out = dir.path("net.obj");
    let o = wlsub(&["refine", s(&csv), "-o", s(&out), "--grid", "0x4"]);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        stderr(&o).contains("--grid needs at least 1 row and 1 column"),
        "{}",
        stderr(&o)
    );
    let o = wlsub(&["refine", s(&csv), "-o", "/dev/null", "--grid", "3x3"]);
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("or give --format"), "{}", stderr(&o));
    let o = wlsub(&[
        "refine",
        s(&csv),
        "-o",
        "/dev/null",
        "--grid",
        "3x3",
        "--format",
        "csv",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
}

/// `bench --runs` past its bound is refused at once (it ran for days).
#[test]
fn bench_runs_are_bounded() {
    for runs in ["0", "1001", "100000000"] {
        let o = wlsub(&["bench", "--runs", runs]);
        assert_eq!(o.status.code(), Some(1), "{runs}");
        assert!(
            stderr(&o).contains("--runs must be between 1 and 1000"),
            "{}",
            stderr(&o)
        );
    }
}
