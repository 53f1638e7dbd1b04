//! `wlsub export` end to end: what a script gets from a saved project or a preset, judged as a
//! mesh tool would judge it (normals, winding, volume), and byte for byte against the studio's
//! export.

#![cfg(feature = "studio")]

mod common;

use std::f64::consts::PI;
use std::path::{Path, PathBuf};

use proptest::prelude::*;
use wlsub_studio::document::Workspace;
use wlsub_studio::files::{self, CurveFormat, ExportTarget, Project};

use common::{TempDir, need_bytes, peak_bytes, s, stderr, wlsub};

/// Runs `wlsub export ARGS` and expects success.
fn export_ok(args: &[&str]) -> String {
    let mut all = vec!["export"];
    all.extend_from_slice(args);
    let o = wlsub(&all);
    assert!(o.status.success(), "{args:?}: {}", stderr(&o));
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// Runs `wlsub export ARGS`, expects one line on stderr and no `output`; returns the line.
fn export_fails(args: &[&str], output: &Path) -> String {
    let mut all = vec!["export"];
    all.extend_from_slice(args);
    let o = wlsub(&all);
    let e = stderr(&o);
    assert!(!o.status.success(), "{args:?} succeeded");
    assert_eq!(o.status.code(), Some(1), "{args:?}: {e}");
    assert_eq!(e.trim_end().lines().count(), 1, "{args:?}: {e:?}");
    assert!(!output.exists(), "{args:?} wrote {}", output.display());
    e
}

/// The refined surface of an exported OBJ (its first object; the control net is the second).
struct Surface {
    positions: Vec<[f64; 3]>,
    normals: Vec<[f64; 3]>,
    triangles: Vec<[usize; 3]>,
}

fn read_surface(path: &Path) -> Surface {
    let (models, _) = tobj::load_obj(
        path,
        &tobj::LoadOptions {
            triangulate: true,
            single_index: true,
            ..tobj::LoadOptions::default()
        },
    )
    .expect("tobj reads the export");
    let m = &models[0].mesh;
    let v3 = |v: &[f64]| -> Vec<[f64; 3]> { v.chunks(3).map(|c| [c[0], c[1], c[2]]).collect() };
    let positions = v3(&m.positions);
    let normals = v3(&m.normals);
    assert_eq!(positions.len(), normals.len(), "one normal per vertex");
    let triangles: Vec<[usize; 3]> = m
        .indices
        .chunks(3)
        .map(|t| [t[0] as usize, t[1] as usize, t[2] as usize])
        .collect();
    assert!(!triangles.is_empty());
    Surface {
        positions,
        normals,
        triangles,
    }
}

fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

impl Surface {
    /// `⅙ Σ a·(b × c)` (divergence theorem).
    fn signed_volume(&self) -> f64 {
        self.triangles
            .iter()
            .map(|t| {
                let [a, b, c] = t.map(|i| self.positions[i]);
                dot(a, cross(b, c))
            })
            .sum::<f64>()
            / 6.0
    }

    /// Triangles whose winding normal `(b − a) × (c − a)` disagrees with a vertex normal.
    fn winding_disagreements(&self) -> usize {
        self.triangles
            .iter()
            .filter(|t| {
                let [a, b, c] = t.map(|i| self.positions[i]);
                let w = cross(sub(b, a), sub(c, a));
                t.iter().any(|&i| dot(w, self.normals[i]) <= 0.0)
            })
            .count()
    }
}

/// The vector from the nearest point of the centre circle `|(x, y)| = R, z = 0` to `p`.
fn from_centre_circle(p: [f64; 3], major: f64) -> [f64; 3] {
    let rho = (p[0] * p[0] + p[1] * p[1]).sqrt();
    sub(p, [major * p[0] / rho, major * p[1] / rho, 0.0])
}

/// The refined torus's radii: the centre circle's `R` (midway between the outer and inner
/// equators), the tube's half widths across (`r_h`) and up (`r_v`).
fn torus_radii(m: &Surface) -> (f64, f64, f64) {
    let rho = |p: &[f64; 3]| (p[0] * p[0] + p[1] * p[1]).sqrt();
    let outer = m.positions.iter().map(rho).fold(0.0, f64::max);
    let inner = m.positions.iter().map(rho).fold(f64::INFINITY, f64::min);
    let up = m.positions.iter().map(|p| p[2].abs()).fold(0.0, f64::max);
    (0.5 * (outer + inner), 0.5 * (outer - inner), up)
}

#[test]
fn the_torus_exports_outward_with_its_volume_as_the_studio_writes_it() {
    let dir = TempDir::new("torus");
    let project = wlsub_studio::load_preset("torus").expect("preset");
    for scheme in 0..project.document.surfaces.schemes.len() {
        let out = dir.path(&format!("torus-{scheme}.obj"));
        let index = scheme.to_string();
        let message = export_ok(&["--preset", "torus", "--scheme", &index, "-o", s(&out)]);
        assert!(message.starts_with("Exported "), "{message}");
        let m = read_surface(&out);
        // 8×12 net, 3 levels of a binary scheme closed both ways: 64×96 vertices.
        assert_eq!(m.positions.len(), 64 * 96);
        assert_eq!(m.triangles.len(), 2 * 64 * 96);
        let (major, r_h, r_v) = torus_radii(&m);
        eprintln!("scheme {scheme}: R = {major}, r = {r_h} across, {r_v} up");
        // The net's R = 2, r = 0.7; refinement shrinks both.
        assert!(major > 1.5 && major <= 2.0 && r_h > 0.4 && r_v > 0.4 && r_h < 0.7 && r_v < 0.7);
        let (mut radius, mut mean_cos) = (0.0, 0.0);
        for (p, n) in m.positions.iter().zip(&m.normals) {
            let d = from_centre_circle(*p, major);
            let r = dot(d, d).sqrt();
            radius += r / m.positions.len() as f64;
            mean_cos += dot(d, *n) / r / m.positions.len() as f64;
            // Away from the centre circle; the refined tube is not round, so not exactly radial.
            assert!(
                dot(d, *n) > 0.5 * r,
                "normal {n:?} at {p:?} points into the tube"
            );
        }
        eprintln!("scheme {scheme}: mean tube radius {radius}, mean cos {mean_cos}");
        assert!(
            mean_cos > 0.99,
            "mean cosine to the radial direction {mean_cos}"
        );
        assert_eq!(m.winding_disagreements(), 0);
        // The refinement shrinks the tube from the net's r = 0.7; the volume is the torus's of
        // the mean tube radius, 2π²Rr², within the polyhedron's and the tube's unevenness.
        assert!(radius > 0.2 && radius < 0.7, "mean tube radius {radius}");
        let v = m.signed_volume();
        // Pappus: 2πR times the cross-section's area, an ellipse of half axes r_h, r_v.
        let exact = 2.0 * PI * PI * major * r_h * r_v;
        eprintln!("scheme {scheme}: signed volume {v}, 2π²Rr² {exact}");
        assert!(v > 0.0, "signed volume {v}");
        assert!(
            (v - exact).abs() < 0.01 * exact,
            "volume {v}, 2π²R·r_h·r_v = {exact}"
        );

        // Byte for byte what the studio's export function writes.
        let studio = dir.path(&format!("studio-{scheme}.obj"));
        let target = ExportTarget::Surface {
            scheme,
            flip_normals: false,
        };
        files::export_document(&project.document, &target, &studio).expect("studio export");
        assert_eq!(
            std::fs::read(&out).expect("cli"),
            std::fs::read(&studio).expect("studio")
        );

        // Flipped: every normal into the tube, the winding with it, the volume negative.
        let flipped = dir.path(&format!("flipped-{scheme}.obj"));
        export_ok(&[
            "--preset",
            "torus",
            "--scheme",
            &index,
            "--flip-normals",
            "-o",
            s(&flipped),
        ]);
        let f = read_surface(&flipped);
        assert!(
            f.positions
                .iter()
                .zip(&f.normals)
                .all(|(p, n)| dot(from_centre_circle(*p, major), *n) < 0.0)
        );
        assert_eq!(f.winding_disagreements(), 0);
        assert!((f.signed_volume() + v).abs() < 1e-6 * v);
    }
}

#[test]
fn the_fig5_pyramid_faces_up_and_flips_down() {
    let dir = TempDir::new("fig5");
    let project = wlsub_studio::load_preset("fig5-surface").expect("preset");
    for (scheme, sc) in project.document.surfaces.schemes.iter().enumerate() {
        let out = dir.path(&format!("fig5-{scheme}.obj"));
        export_ok(&[
            "--preset",
            "fig5-surface",
            "--scheme",
            &sc.name,
            "-o",
            s(&out),
        ]);
        let m = read_surface(&out);
        let mean_z = m.normals.iter().map(|n| n[2]).sum::<f64>() / m.normals.len() as f64;
        assert!(mean_z > 0.5, "{}: mean n_z = {mean_z}", sc.name);
        assert_eq!(m.winding_disagreements(), 0);
        export_ok(&[
            "--preset",
            "fig5-surface",
            "--scheme",
            &sc.name,
            "--flip-normals",
            "-o",
            s(&out),
        ]);
        let f = read_surface(&out);
        let flipped_z = f.normals.iter().map(|n| n[2]).sum::<f64>() / f.normals.len() as f64;
        assert!(
            (flipped_z + mean_z).abs() < 1e-6,
            "{flipped_z} against {mean_z}"
        );
        assert_eq!(f.winding_disagreements(), 0);
    }
}

#[test]
fn mesh_presets_export_outward_as_the_studio_writes_them() {
    let dir = TempDir::new("mesh-presets");
    for name in ["cube", "tetrahedron", "pentagonal-prism", "noisy-sphere"] {
        let project = wlsub_studio::load_preset(name).expect("preset");
        let cage = project
            .document
            .surfaces
            .mesh
            .clone()
            .expect("a mesh preset");
        for scheme in 0..project.document.surfaces.schemes.len() {
            let out = dir.path(&format!("{name}-{scheme}.obj"));
            let index = scheme.to_string();
            export_ok(&["--preset", name, "--scheme", &index, "-o", s(&out)]);
            let studio = dir.path(&format!("{name}-{scheme}-studio.obj"));
            let target = ExportTarget::Surface {
                scheme,
                flip_normals: false,
            };
            files::export_document(&project.document, &target, &studio).expect("export");
            let (cli, ours) = (
                std::fs::read_to_string(&out).expect("cli"),
                std::fs::read_to_string(&studio).expect("studio"),
            );
            let first = cli.lines().zip(ours.lines()).find(|(a, b)| a != b);
            assert!(
                cli == ours,
                "{name} scheme {scheme}: the files differ: {first:?}"
            );
            let m = read_surface(&out);
            // One vertex per face corner after the first level: 4·|quads| + … = Σ n_f.
            if project.document.surfaces.schemes[scheme].levels == 1 {
                let corners: usize = cage.faces.iter().map(Vec::len).sum();
                assert_eq!(m.positions.len(), corners);
            }
            assert!(
                m.normals
                    .iter()
                    .all(|n| (dot(*n, *n).sqrt() - 1.0).abs() < 1e-6)
            );
            assert!(m.signed_volume() > 0.0, "{name} {scheme}: inside out");
            assert_eq!(m.winding_disagreements(), 0, "{name} {scheme}");
        }
    }
}

/// A mesh export holds about what `wlsub refine` holds for it, its need (the cage, the finest
/// level, the working buffers), and a budget below the need is refused in one line, naming
/// both: the export kept every level of the editor's refinement and its stencils (520 MB for
/// the noisy sphere's 884 736 vertices, against 80 MB), and past the memory a process could
/// have it aborted on a failed allocation instead of refusing.
#[test]
fn a_mesh_export_holds_its_need_and_refuses_past_its_budget() {
    const ALLOWANCE: u64 = 4 << 20;
    let dir = TempDir::new("export-need");
    let mut project = wlsub_studio::load_preset("noisy-sphere").expect("preset");
    for scheme in &mut project.document.surfaces.schemes {
        scheme.levels = 6;
    }
    let path = dir.path("sphere.json");
    files::save_project(&path, &project).expect("save");
    let out = dir.path("sphere.obj");
    let args = [
        "export",
        s(&path),
        "--surface",
        "--scheme",
        "0",
        "-o",
        s(&out),
    ];
    let need = need_bytes(&args);
    let small = dir.path("cube.obj");
    let baseline = peak_bytes(&["export", "--preset", "cube", "-o", s(&small)]);
    let held = peak_bytes(&args).saturating_sub(baseline);
    // 884 736 vertices of 24 bytes are in the output alone.
    assert!(held > 884_736 * 24, "held {held}");
    assert!(
        held <= need + ALLOWANCE,
        "held {held} bytes beyond the process, need {need}"
    );
    std::fs::remove_file(&out).expect("remove");
    let e = export_fails(&[&args[1..], &["--max-memory", "20M"]].concat(), &out);
    assert!(
        e.contains(&format!("needs {need} bytes")) && e.contains("--max-memory"),
        "{e}"
    );
}

/// `wlsub refine` of an SVG says where SVG paths are read rather than failing on its first
/// line as a CSV number.
#[test]
fn refine_points_an_svg_to_the_editor() {
    let dir = TempDir::new("refine-svg");
    let svg = dir.path("path.svg");
    std::fs::write(
        &svg,
        "<svg xmlns=\"http://www.w3.org/2000/svg\"><path d=\"M 0 0 L 1 0 L 1 1\"/></svg>\n",
    )
    .expect("write");
    let out = dir.path("out.csv");
    let o = wlsub(&["refine", s(&svg), "-o", s(&out)]);
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{e}");
    assert!(
        e.contains("editor") && e.contains("CSV") && !e.contains("not a number"),
        "{e}"
    );
    assert!(!out.exists());
}

/// Control characters in a project's names (a file from anyone): the SVG holds only what XML
/// 1.0 allows, so every XML reader takes it, and the message on the terminal none of them.
#[test]
fn control_characters_in_names_leave_the_svg_well_formed_and_the_terminal_alone() {
    let dir = TempDir::new("names");
    let mut project = Project::new(wlsub_studio::Document::example(), Workspace::Curves);
    let name = "a\u{1b}[31mred\nnew\u{7}\u{0}\u{fffe} <&>";
    project.document.schemes[0].name = name.to_owned();
    let path = dir.path("named.json");
    files::save_project(&path, &project).expect("save");
    let out = dir.path("named.svg");
    let message = export_ok(&[s(&path), "--scheme", "0", "-o", s(&out)]);
    assert_eq!(message.trim_end().lines().count(), 1, "{message:?}");
    assert!(
        !message.contains('\u{1b}') && !message.contains('\u{7}'),
        "{message:?}"
    );
    let svg = std::fs::read_to_string(&out).expect("svg");
    // XML 1.0's Char production: tab, line feed, carriage return, and from U+0020 on, less
    // U+FFFE and U+FFFF (and the surrogates, which no Rust string holds).
    let allowed = |c: char| {
        matches!(c, '\t' | '\n' | '\r') || (c >= ' ' && c != '\u{fffe}' && c != '\u{ffff}')
    };
    assert!(svg.chars().all(allowed), "a character XML does not allow");
    assert!(svg.contains("a [31mred"), "the name is still there");
    assert!(svg.contains("&lt;&amp;&gt;"));
}

/// A saved curve project: the built-in example, saved as `my-curves.json`.
fn saved_curve_project(dir: &TempDir) -> (PathBuf, Project) {
    let project = Project::new(wlsub_studio::Document::example(), Workspace::Curves);
    let path = dir.path("my-curves.json");
    files::save_project(&path, &project).expect("save");
    (path, project)
}

#[test]
fn a_saved_curve_project_exports_obj_csv_and_svg_as_the_studio_does() {
    let dir = TempDir::new("curves");
    let (path, project) = saved_curve_project(&dir);
    let doc = &project.document;
    assert!(doc.schemes.len() >= 2);
    let last = doc.curves.len() - 1;
    for (format, ext) in [
        (CurveFormat::Obj, "obj"),
        (CurveFormat::Csv, "csv"),
        (CurveFormat::Svg, "svg"),
    ] {
        for scheme in 0..doc.schemes.len() {
            let out = dir.path(&format!("cli-{scheme}.{ext}"));
            let name = doc.schemes[scheme].name.clone();
            let curve = last.to_string();
            let message = export_ok(&[
                s(&path),
                "--scheme",
                &name,
                "--curve",
                &curve,
                "-o",
                s(&out),
            ]);
            assert!(message.contains(&name), "{message}");
            let studio = dir.path(&format!("studio-{scheme}.{ext}"));
            let target = ExportTarget::Curve {
                curve: last,
                scheme,
                format,
            };
            files::export_document(doc, &target, &studio).expect("studio export");
            let bytes = std::fs::read(&out).expect("cli");
            assert_eq!(bytes, std::fs::read(&studio).expect("studio"));
            if format == CurveFormat::Csv {
                let n = doc.curves[last].points.len();
                let lines = String::from_utf8_lossy(&bytes).lines().count();
                assert!(lines > 2 * n, "{lines} refined points from {n}");
            }
        }
    }
    // A folder gets the default name from the project and the scheme.
    let folder = dir.path("out");
    std::fs::create_dir_all(&folder).expect("folder");
    let message = export_ok(&[s(&path), "--scheme", "1", "-o", s(&folder)]);
    let expected = files::default_export_name("my-curves", Some(&doc.schemes[1].name), "obj");
    assert!(folder.join(&expected).is_file(), "{message}");
    assert!(message.contains(&expected), "{message}");
}

#[test]
fn bad_arguments_say_so_in_one_line_and_write_nothing() {
    let dir = TempDir::new("errors");
    let (curves, _) = saved_curve_project(&dir);
    let obj = dir.path("x.obj");
    let e = export_fails(
        &["--preset", "torus", "--scheme", "WLS", "-o", s(&obj)],
        &obj,
    );
    assert!(e.contains("no surface scheme 'WLS'"), "{e}");
    let e = export_fails(&["--preset", "torus", "--scheme", "2", "-o", s(&obj)], &obj);
    assert!(e.contains("no surface scheme '2'"), "{e}");
    let png = dir.path("x.png");
    let e = export_fails(&["--preset", "torus", "-o", s(&png)], &png);
    assert!(e.contains(".obj"), "{e}");
    let e = export_fails(&[s(&curves), "-o", s(&png)], &png);
    assert!(e.contains(".svg"), "{e}");
    // A text file could be any format: named .csv, .obj or .svg, as `refine` asks.
    for name in ["x.txt", "x.TXT"] {
        let txt = dir.path(name);
        let e = export_fails(&[s(&curves), "-o", s(&txt)], &txt);
        assert!(e.contains("cannot tell the export format"), "{e}");
    }
    let e = export_fails(&[s(&curves), "--curve", "99", "-o", s(&obj)], &obj);
    assert!(e.contains("no curve 99"), "{e}");
    let e = export_fails(&["--preset", "nonesuch", "-o", s(&obj)], &obj);
    assert!(e.contains("nonesuch"), "{e}");
    let e = export_fails(&[s(&dir.path("missing.json")), "-o", s(&obj)], &obj);
    assert!(e.contains("missing.json"), "{e}");
    // A project cut short: the whole reason, down to the line where the file ends.
    let text = std::fs::read_to_string(&curves).expect("project");
    let kept: Vec<&str> = text.lines().take(12).collect();
    let cut = dir.file("cut.json", kept.join("\n"));
    let e = export_fails(&[s(&cut), "-o", s(&obj)], &obj);
    assert!(
        e.contains("the file ends in the middle of its JSON (line 12): it was cut short"),
        "{e}"
    );
    let e = export_fails(&[s(&curves), "--flip-normals", "-o", s(&obj)], &obj);
    assert!(e.contains("add --surface for its surface"), "{e}");

    // Two schemes of one name: the name could mean either, the index cannot.
    let mut project = wlsub_studio::load_preset("torus").expect("preset");
    let name = project.document.surfaces.schemes[0].name.clone();
    project.document.surfaces.schemes[1].name = name.clone();
    let twins = dir.path("twins.json");
    files::save_project(&twins, &project).expect("save");
    let e = export_fails(&[s(&twins), "--scheme", &name, "-o", s(&obj)], &obj);
    assert!(e.contains("give '#0' or '#1'"), "{e}");
    export_ok(&[s(&twins), "--scheme", "1", "-o", s(&obj)]);
    std::fs::remove_file(&obj).expect("remove");
    // A scheme named "1" as well: "1" could mean scheme 0 (its name) or 1 (its index); "#1"
    // is the index.
    project.document.surfaces.schemes[0].name = "1".to_owned();
    files::save_project(&twins, &project).expect("save");
    let e = export_fails(&[s(&twins), "--scheme", "1", "-o", s(&obj)], &obj);
    assert!(
        e.contains("could mean scheme 0 or 1: give '#0' or '#1'"),
        "{e}"
    );
    export_ok(&[s(&twins), "--scheme", "#1", "-o", s(&obj)]);
    std::fs::remove_file(&obj).expect("remove");

    // The curves of a project saved on the Surfaces tab, and its surface from the Curves tab.
    let mut saved_on_surfaces = files::open_project(&curves).expect("project");
    saved_on_surfaces.view.workspace = Workspace::Surfaces;
    let on_surfaces = dir.path("on-surfaces.json");
    files::save_project(&on_surfaces, &saved_on_surfaces).expect("save");
    let (a, b) = (dir.path("a.csv"), dir.path("b.csv"));
    export_ok(&[s(&curves), "--curve", "0", "-o", s(&a)]);
    export_ok(&[s(&on_surfaces), "--curve", "0", "-o", s(&b)]);
    assert_eq!(std::fs::read(&a).expect("a"), std::fs::read(&b).expect("b"));
    export_ok(&[s(&on_surfaces), "-o", s(&b)]);
    export_ok(&[s(&curves), "-o", s(&a)]);
    assert_eq!(std::fs::read(&a).expect("a"), std::fs::read(&b).expect("b"));
    let (a, b) = (dir.path("a.obj"), dir.path("b.obj"));
    export_ok(&[s(&on_surfaces), "-o", s(&a)]);
    export_ok(&[s(&curves), "--surface", "-o", s(&b)]);
    assert_eq!(std::fs::read(&a).expect("a"), std::fs::read(&b).expect("b"));
    assert!(
        std::fs::read_to_string(&a).expect("a").contains("\nf "),
        "a surface"
    );
    let e = export_fails(
        &[s(&curves), "--surface", "-o", s(&dir.path("s.csv"))],
        &dir.path("s.csv"),
    );
    assert!(e.contains("a surface exports as OBJ"), "{e}");

    // A scheme that cannot refine: a 40×40 net at 6 binary levels is 6.5 M points.
    let mut big = wlsub_studio::load_preset("fig5-surface").expect("preset");
    let net = &mut big.document.surfaces.net;
    net.rows = 40;
    net.cols = 40;
    net.points = (0..1600)
        .map(|i| [(i % 40) as f64, (i / 40) as f64, 0.0])
        .collect();
    big.document.surfaces.schemes[0].levels = 6;
    let big_path = dir.path("big.json");
    files::save_project(&big_path, &big).expect("save");
    let e = export_fails(&[s(&big_path), "--scheme", "0", "-o", s(&obj)], &obj);
    assert!(e.contains("cannot refine"), "{e}");

    // A project whose second curve scheme is broken names it by the index `--scheme` takes
    // (and the file's list has), not by a count from one.
    let project = wlsub_studio::load_preset("default").expect("preset");
    let wls = project.document.schemes[1].name.clone();
    let broken_path = dir.path("broken.json");
    files::save_project(&broken_path, &project).expect("save");
    let mut json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&broken_path).expect("read")).expect("json");
    json["schemes"][1]["params"]["arity"] = 0.into();
    std::fs::write(&broken_path, json.to_string()).expect("write");
    let e = export_fails(&[s(&broken_path), "--scheme", "1", "-o", s(&obj)], &obj);
    assert!(e.contains(&format!("schemes[1] ('{wls}')")), "{e}");
}

#[test]
fn a_screenshot_into_a_missing_folder_is_refused_before_a_window_opens() {
    // No display is needed: the folder is checked first (what else keeps the PNG from being
    // written, such as a full disk, is reported when the window closes; `.ci/run` checks it
    // under Xvfb).
    let dir = TempDir::new("shot");
    let shot = dir.path("no such folder").join("shot.png");
    let o = wlsub(&["--preset", "cube", "--screenshot", s(&shot)]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let e = stderr(&o);
    assert!(
        e.contains("cannot write the screenshot") && e.contains("the folder does not exist"),
        "{e}"
    );
    assert!(!shot.exists());
    // A name of another image format would mislabel the PNG.
    let jpeg = dir.path("shot.jpg");
    let o = wlsub(&["--preset", "cube", "--screenshot", s(&jpeg)]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("--screenshot writes a PNG image: name it .png"),
        "{}",
        stderr(&o)
    );
    assert!(!jpeg.exists());
}

#[test]
fn a_mesh_that_does_not_import_is_refused_before_the_editor_opens() {
    // `wlsub cage.obj` starts a project from the mesh; one that cannot be read is an error
    // on the terminal, before a window (no display is needed to see it).
    let dir = TempDir::new("bad-cage");
    let cage = dir.path("cage.obj");
    std::fs::write(&cage, "v 0 0 0\nv 1 0 0\nf 1 2 7\n").expect("write");
    let shot = dir.path("shot.png");
    let o = wlsub(&[s(&cage), "--screenshot", s(&shot)]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let e = stderr(&o);
    assert!(
        e.contains("Could not import") && e.contains("cage.obj"),
        "{e}"
    );
    assert!(!e.contains("not a wlsub project"), "{e}");
    assert!(!shot.exists());
}

#[cfg(unix)]
#[test]
fn a_named_pipe_to_start_from_is_refused_not_waited_on() {
    // Opening a pipe that has no writer blocks until one comes: `wlsub pipe.csv` waited for
    // ever before any window, where `wlsub pipe.json` was refused at once.
    let dir = TempDir::new("pipes");
    for name in ["pipe.csv", "pipe.svg", "pipe.obj", "pipe.json"] {
        let pipe = dir.path(name);
        let made = std::process::Command::new("mkfifo").arg(&pipe).status();
        if !made.is_ok_and(|s| s.success()) {
            return;
        }
        let shot = dir.path("shot.png");
        let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_wlsub"))
            .args([s(&pipe), "--screenshot", s(&shot)])
            .stderr(std::process::Stdio::piped())
            .spawn()
            .expect("run wlsub");
        let start = std::time::Instant::now();
        let status = loop {
            if let Some(status) = child.try_wait().expect("wait") {
                break status;
            }
            if start.elapsed() > std::time::Duration::from_secs(60) {
                let _ = child.kill();
                let _ = child.wait();
                panic!("wlsub {name} waited on the pipe");
            }
            std::thread::sleep(std::time::Duration::from_millis(20));
        };
        let mut e = String::new();
        if let Some(mut err) = child.stderr.take() {
            std::io::Read::read_to_string(&mut err, &mut e).expect("stderr");
        }
        assert_eq!(status.code(), Some(1), "{name}: {e}");
        assert!(
            e.contains(&format!(
                "{name} is not a regular file (a device, pipe or socket)"
            )),
            "{e}"
        );
        assert!(!shot.exists());
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 24, ..ProptestConfig::default() })]

    #[test]
    fn any_scheme_and_output_name_gives_an_export_or_one_line(
        scheme in prop_oneof![
            Just(String::new()),
            "[0-9]{1,3}",
            "-?[0-9]{1,20}",
            "[A-Za-z (),/×0-9]{0,30}",
            any::<String>().prop_map(|s| s.chars().filter(|c| *c != '\0').take(40).collect()),
        ],
        stem in "[a-z]{1,8}",
        ext in prop_oneof![
            Just("obj".to_owned()),
            Just("OBJ".to_owned()),
            Just("csv".to_owned()),
            Just("svg".to_owned()),
            Just(String::new()),
            "[a-z.]{0,5}",
        ],
    ) {
        let dir = TempDir::new("prop");
        let out = dir.path(&format!("{stem}.{ext}"));
        // `--scheme=…`, so that a value starting with `-` is not read as a flag.
        let arg = format!("--scheme={scheme}");
        let o = wlsub(&["export", "--preset", "torus", &arg, "-o", s(&out)]);
        let e = stderr(&o);
        prop_assert!(o.status.code() == Some(0) || o.status.code() == Some(1), "{e}");
        if o.status.success() {
            prop_assert!(out.is_file());
        } else {
            prop_assert_eq!(e.trim_end().lines().count(), 1, "{:?}", e);
            prop_assert!(!out.exists());
        }
    }
}

/// An output named as a folder (ending in a slash) that does not exist says so, for surface
/// and curve projects; once it exists, the export goes into it under the default name.
#[test]
fn an_export_into_a_missing_folder_names_the_folder() {
    let dir = TempDir::new("missing-folder");
    let folder = dir.path("out");
    let slashed = format!("{}/", folder.display());
    for preset in ["torus", "fig2b-outliers"] {
        let e = export_fails(&["--preset", preset, "-o", &slashed], &folder);
        assert!(
            e.contains("the folder") && e.contains("does not exist"),
            "{e}"
        );
    }
    std::fs::create_dir(&folder).expect("folder");
    export_ok(&["--preset", "torus", "-o", &slashed]);
    let written: Vec<_> = std::fs::read_dir(&folder)
        .expect("read")
        .flatten()
        .collect();
    assert_eq!(written.len(), 1, "{written:?}");
}

/// An export never writes over its own project (by its name, another name of it or a link),
/// and a summary line that cannot be printed (stdout full) is an error, not a panic.
#[test]
fn export_keeps_its_project_and_reports_a_full_stdout() {
    let dir = TempDir::new("export-into-project");
    let preset = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../assets/presets/default.json"
    );
    let before = std::fs::read(preset).expect("preset");
    // A project named like an export, so the name alone does not refuse it.
    let project = dir.path("proj.svg");
    std::fs::write(&project, &before).expect("copy");
    let link = dir.path("link.csv");
    std::os::unix::fs::symlink(&project, &link).expect("link");
    for out in [&project, &link] {
        let o = wlsub(&["export", s(&project), "-o", s(out)]);
        assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
        assert!(
            stderr(&o).contains("is the project file: exporting into it would replace the project"),
            "{}",
            stderr(&o)
        );
        assert_eq!(std::fs::read(&project).expect("project"), before);
    }
    let full = std::fs::OpenOptions::new()
        .write(true)
        .open("/dev/full")
        .expect("/dev/full");
    let out = dir.path("x.csv");
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_wlsub"))
        .args(["export", "--preset", "default", "-o", s(&out)])
        .stdout(full)
        .output()
        .expect("run");
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(!err.contains("panicked"), "{err}");
    assert!(err.contains("No space left on device"), "{err}");
    // A folder name that is a file says so.
    let file = dir.path("afile");
    std::fs::write(&file, "kept").expect("file");
    let o = wlsub(&[
        "export",
        "--preset",
        "default",
        "-o",
        &format!("{}/", s(&file)),
    ]);
    assert!(
        stderr(&o).contains("is a file, not a folder"),
        "{}",
        stderr(&o)
    );
    assert_eq!(std::fs::read_to_string(&file).expect("kept"), "kept");
}

#[test]
fn default_names_of_two_schemes_are_two_files() {
    // The schemes of a preset, exported into one folder under their whole names.
    let dir = TempDir::new("default-names");
    let folder = dir.path("out");
    std::fs::create_dir_all(&folder).expect("folder");
    let slash = format!("{}/", s(&folder));
    for scheme in ["0", "1"] {
        export_ok(&[
            "--preset",
            "pentagonal-prism",
            "--scheme",
            scheme,
            "-o",
            &slash,
        ]);
    }
    let mut names: Vec<String> = std::fs::read_dir(&folder)
        .expect("list")
        .map(|e| e.expect("entry").file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    assert_eq!(names.len(), 2, "{names:?}");
    assert!(
        names.contains(&"pentagonal-prism-LS-surface-uniform-2x2-total-degree-1.obj".into()),
        "{names:?}"
    );
    // Names too long to keep whole keep their first words and a hash of all of them.
    let long = "a very long scheme name whose words run on past what a file name keeps, then";
    let (a, b) = (
        files::default_export_name("project", Some(&format!("{long} one")), "obj"),
        files::default_export_name("project", Some(&format!("{long} two")), "obj"),
    );
    assert_ne!(a, b);
    for name in [&a, &b] {
        assert!(
            name.starts_with("project-a-very-long-scheme-name"),
            "{name}"
        );
        assert!(name.chars().count() <= 80 + 9 + 4, "{name}");
    }
    assert_eq!(
        files::default_export_name("torus", Some("WLS (inverse)"), "obj"),
        "torus-WLS-inverse.obj"
    );
}

/// A preset exported by its former name is named as the preset is now.
#[test]
fn a_former_preset_name_exports_under_the_presets_name() {
    let dir = TempDir::new("export-former");
    let folder = format!("{}/", dir.0.display());
    let o = wlsub(&["export", "--preset", "fig2-noisy", "-o", &folder]);
    assert!(o.status.success(), "{}", stderr(&o));
    let names: Vec<String> = std::fs::read_dir(&dir.0)
        .expect("folder")
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .collect();
    assert_eq!(names.len(), 1, "{names:?}");
    assert!(names[0].starts_with("fig2a-noisy-"), "{names:?}");
}

/// An export says what `refine` says of the rules it applies: the cosine preset's level 0 has
/// negative weights.
#[test]
fn export_warns_of_its_rules_as_refine_does() {
    let dir = TempDir::new("export-warnings");
    let out = dir.0.join("cosine.csv");
    let o = wlsub(&["export", "--preset", "fig3-nonstationary", "-o", s(&out)]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("warning: level 0: some weights are negative"),
        "{}",
        stderr(&o)
    );
    assert!(out.is_file());
    let o = wlsub(&[
        "export",
        "--preset",
        "default",
        "-o",
        s(&dir.0.join("ls.csv")),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(stderr(&o), "");
    // A project saved on its Surfaces tab says whose curve a curve export is.
    let o = wlsub(&["export", "--preset", "torus", "-o", s(&dir.0.join("t.svg"))]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("saved on its Surfaces tab; this is the curve of its Curves tab"),
        "{}",
        stderr(&o)
    );
}

/// `-o -` is no file to export to: the message says so and where standard output is to be had.
#[test]
fn export_to_standard_output_is_pointed_to_refine() {
    let o = wlsub(&["export", "--preset", "default", "-o", "-"]);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        stderr(&o).contains("`wlsub refine` writes to standard output"),
        "{}",
        stderr(&o)
    );
    assert!(o.stdout.is_empty());
}

/// A robust scheme whose fits fall back (bisquare, ν = 4, degree 7, on noisy samples with
/// outliers) is warned of by `export` as by `refine` of the same points, and both write the
/// same file.
#[test]
fn export_warns_of_robust_fits_that_fell_back_as_refine_does() {
    use wlsub_core::samples::{Noise, TestCurve, add_noise};
    let dir = TempDir::new("export-fallbacks");
    let noise = Noise {
        sigma: 0.05,
        outlier_fraction: 0.1,
        outlier_size: 2.0,
        seed: 1,
    };
    let points = add_noise(&TestCurve::SineMix.sample(41), &noise, true);
    let mut doc = wlsub_studio::Document::example();
    doc.curves.truncate(1);
    doc.curves[0].points = points.clone();
    doc.curves[0].closed = false;
    doc.schemes.truncate(1);
    doc.schemes[0].params = wlsub_core::SchemeParams {
        robust: wlsub_core::Robust::Bisquare,
        ..wlsub_core::SchemeParams::default()
            .with_nu(4)
            .with_degree(7)
    };
    doc.schemes[0].levels = 5;
    doc.schemes[0].start_level = 0;
    let project = Project::new(doc, Workspace::Curves);
    let path = dir.path("robust.json");
    files::save_project(&path, &project).expect("save");
    let csv = dir.path("points.csv");
    let rows: Vec<String> = points
        .iter()
        .map(|p| format!("{:?},{:?}", p[0], p[1]))
        .collect();
    std::fs::write(&csv, rows.join("\n") + "\n").expect("write");
    let refined = dir.path("refined.csv");
    let o = wlsub(&[
        "refine",
        s(&csv),
        "--levels",
        "5",
        "--nu",
        "4",
        "--degree",
        "7",
        "--robust",
        "bisquare",
        "-o",
        s(&refined),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let warning = stderr(&o)
        .lines()
        .find(|l| l.contains("the robust fit fell back in"))
        .map(str::to_owned)
        .unwrap_or_else(|| panic!("refine: {}", stderr(&o)));
    let exported = dir.path("exported.csv");
    let o = wlsub(&["export", s(&path), "-o", s(&exported)]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stderr(&o).lines().any(|l| l == warning),
        "export: {}, refine: {warning}",
        stderr(&o)
    );
    assert_eq!(
        std::fs::read(&exported).expect("exported"),
        std::fs::read(&refined).expect("refined")
    );
}

/// A curve of any scale f64 holds exports as an SVG that readers take: a curve 1e-308 across
/// was written `width="inf"` with dots of radius 0, one 1e-300 across with some 300 zeros a
/// number. The sizes are finite pixels, the dots have a radius, small numbers are written
/// with exponents, and the control polygon reads back exactly.
#[test]
fn svg_exports_of_tiny_and_huge_curves_are_valid_and_read_back() {
    let dir = TempDir::new("svg-scales");
    for scale in [1e-308, 1e-300, 1e-12, 1e12] {
        let mut doc = wlsub_studio::Document::example();
        for p in &mut doc.curves[0].points {
            *p = [p[0] * scale, p[1] * scale];
        }
        let control = doc.curves[0].points.clone();
        let out = dir.path("tiny.svg");
        let target = ExportTarget::Curve {
            curve: 0,
            scheme: 0,
            format: CurveFormat::Svg,
        };
        files::export_document(&doc, &target, &out).expect("export");
        let text = std::fs::read_to_string(&out).expect("read");
        let attr = |name: &str| -> f64 {
            let at = text.find(&format!(" {name}=\"")).expect(name) + name.len() + 3;
            let end = text[at..].find('"').expect("quote") + at;
            text[at..end].parse().expect("a number")
        };
        for name in ["width", "height"] {
            let v = attr(name);
            assert!(
                v.is_finite() && (1.0..=800.0).contains(&v),
                "{scale}: {name} = {v}"
            );
        }
        let r = attr("r");
        assert!(r > 0.0 && r.is_finite(), "{scale}: r = {r}");
        assert!(!text.contains("inf") && !text.contains("NaN"), "{scale}");
        assert!(text.len() < 40_000, "{scale}: {} bytes", text.len());
        let back = wlsub_core::svg::parse_svg_bytes(text.as_bytes())
            .expect("reads back")
            .y_up();
        assert_eq!(back.points, control, "{scale}");
    }
}
