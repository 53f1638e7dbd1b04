//! `wlsub FILE` with a file that is not a project: an OBJ mesh, CSV points or an SVG path start
//! a new, unsaved project from it (as File › Import would, with nothing to undo back to the
//! built-in example), named after the file; a file that does not import is an error before any
//! window opens.

mod common;

use egui::{Key, Modifiers};
use egui_kittest::Harness;
use egui_kittest::kittest::Queryable;
use wlsub_studio::document::Workspace;
use wlsub_studio::{StudioApp, StudioOptions};

use common::{harness_with, temp_dir};

fn asset(path: &str) -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../assets")
        .join(path)
}

/// The `v` and `f` lines of an OBJ text, counted as the file has them.
fn obj_counts(text: &str) -> (usize, usize) {
    let count = |key: &str| {
        text.lines()
            .filter(|l| l.split_whitespace().next() == Some(key))
            .count()
    };
    (count("v"), count("f"))
}

#[test]
fn an_obj_mesh_on_the_command_line_opens_as_a_new_project_of_that_mesh() {
    let path = asset("meshes/pentagonal-prism.obj");
    let text = std::fs::read_to_string(&path).expect("asset");
    let (vertices, faces) = obj_counts(&text);
    let mut h = harness_with(StudioOptions {
        project: Some(path),
        ..StudioOptions::default()
    });
    assert_eq!(h.state().workspace(), Workspace::Surfaces);
    let mesh = h
        .state()
        .document()
        .surfaces
        .mesh
        .clone()
        .expect("the mesh");
    assert_eq!((mesh.vertices.len(), mesh.faces.len()), (vertices, faces));
    // Two pentagons and five quads.
    let mut sides: Vec<usize> = mesh.faces.iter().map(Vec::len).collect();
    sides.sort_unstable();
    assert_eq!(sides, [4, 4, 4, 4, 4, 5, 5]);
    let (status, error) = h.state().status().expect("a status");
    assert!(!error && status.contains("Imported a mesh"), "{status}");
    // Nothing to undo back to, nothing unsaved, no file of its own: saving asks for a name,
    // the mesh's.
    assert!(!h.state().editor().can_undo());
    assert!(!h.state().editor().is_modified());
    assert_eq!(h.state().project_path(), None);
    assert_eq!(
        common::proposed_name(&mut h, Modifiers::COMMAND | Modifiers::SHIFT, Key::S),
        "pentagonal-prism.json"
    );
}

#[test]
fn csv_points_open_as_a_curve_and_three_columns_as_a_net() {
    let circle = asset("data/circle8.csv");
    let h = harness_with(StudioOptions {
        project: Some(circle.clone()),
        ..StudioOptions::default()
    });
    assert_eq!(h.state().workspace(), Workspace::Curves);
    let curve = &h.state().document().curves[0];
    assert_eq!(curve.points.len(), 8);
    // An open polygon, as `wlsub refine` reads the file (the example's curve was closed).
    assert!(!curve.closed);
    for p in &curve.points {
        assert!(
            ((p[0] * p[0] + p[1] * p[1]).sqrt() - 1.0).abs() < 1e-12,
            "{p:?}"
        );
    }
    assert!(!h.state().editor().can_undo());

    let mut h = harness_with(StudioOptions {
        project: Some(asset("data/heightfield6x6.csv")),
        ..StudioOptions::default()
    });
    // The shape is asked, the one the points show proposed.
    h.run();
    assert!(h.query_by_label("× 6 columns").is_some());
    h.get_by_label("Import").click();
    h.run();
    assert_eq!(h.state().workspace(), Workspace::Surfaces);
    let net = &h.state().document().surfaces.net;
    assert_eq!((net.rows, net.cols), (6, 6));
    // The file's z = sin(0.9 x) cos(0.7 y) at each grid point.
    for p in &net.points {
        let z = (0.9 * p[0]).sin() * (0.7 * p[1]).cos();
        assert!((p[2] - z).abs() < 1e-6, "{p:?}");
    }
    // Named after the file it was made from, and beside it.
    let (name, folder) =
        common::proposed_file(&mut h, Modifiers::COMMAND | Modifiers::SHIFT, Key::S);
    assert_eq!(name, "heightfield6x6.json");
    let want = asset("data/heightfield6x6.csv");
    assert_eq!(
        folder,
        want.parent().and_then(|d| std::fs::canonicalize(d).ok())
    );
}

/// The editor started on an SVG file of one path with data `d`, written in `dir`.
fn opened_on_svg(dir: &std::path::Path, d: &str) -> Harness<'static, StudioApp> {
    let path = dir.join("shape.svg");
    std::fs::write(
        &path,
        format!(r#"<svg xmlns="http://www.w3.org/2000/svg"><path d="{d}"/></svg>"#),
    )
    .expect("write");
    harness_with(StudioOptions {
        project: Some(path),
        ..StudioOptions::default()
    })
}

#[test]
fn an_svg_path_opens_as_a_curve() {
    let dir = temp_dir("start-svg");
    let h = opened_on_svg(&dir, "M 0 0 L 10 0 L 5 8 Z");
    assert_eq!(h.state().workspace(), Workspace::Curves);
    let curve = &h.state().document().curves[0];
    assert_eq!(curve.points.len(), 3, "{:?}", curve.points);
    assert!(curve.closed);
    assert!(!h.state().editor().can_undo());
    let _ = std::fs::remove_dir_all(&dir);
}

/// The view opens fitted to the shape of the file, however far from the origin it lies (not to
/// the built-in example it replaced before the first frame).
#[test]
fn an_svg_far_from_the_origin_opens_fitted_to_its_shape() {
    let dir = temp_dir("start-svg-far");
    let mut h = opened_on_svg(&dir, "M 100 100 L 110 100 L 105 108 Z");
    h.run();
    let view = h.state().view_rect(0).expect("a view");
    let points = h.state().document().curves[0].points.clone();
    let screen: Vec<egui::Pos2> = points
        .iter()
        .map(|&p| h.state().world_to_screen(0, p).expect("on screen"))
        .collect();
    for s in &screen {
        assert!(view.contains(*s), "{s:?} outside {view:?}");
    }
    let span = |f: fn(&egui::Pos2) -> f32| {
        let v: Vec<f32> = screen.iter().map(f).collect();
        v.iter().copied().fold(f32::MIN, f32::max) - v.iter().copied().fold(f32::MAX, f32::min)
    };
    // Fitted: the triangle fills most of the view across or down.
    let filled = (span(|p| p.x) / view.width()).max(span(|p| p.y) / view.height());
    assert!(filled > 0.5, "the shape fills {filled} of the view");
    let _ = std::fs::remove_dir_all(&dir);
}

/// Work started from a file and recovered after a crash keeps the file's name: Save proposes
/// `points.json`, not `untitled.json`.
#[test]
fn recovered_work_keeps_the_name_of_the_file_it_came_from() {
    let dir = temp_dir("recover-named");
    let csv = dir.join("points.csv");
    std::fs::write(&csv, "0,0\n1,2\n2,0\n3,1\n").expect("write");
    let autosaves = dir.join("autosave");
    let cfg = wlsub_studio::AppConfig {
        autosave_dir: Some(autosaves.clone()),
        offer_recovery: true,
        ..common::config()
    };
    let mut h = common::harness_of(
        StudioOptions {
            project: Some(csv),
            ..StudioOptions::default()
        },
        cfg.clone(),
    );
    h.run();
    h.get_by_role_and_label(egui::accesskit::Role::SpinButton, "ν")
        .set_value_accesskit(2.0);
    h.run();
    let path = h.state().autosave_path().expect("autosave").to_path_buf();
    let t = h.ctx.input(|i| i.time);
    while h.ctx.input(|i| i.time) < t + 4.0 {
        h.step();
    }
    assert!(path.is_file(), "not autosaved");
    // As if the editor had been killed: the file belongs to no running editor.
    std::fs::rename(&path, autosaves.join("untitled-0.json")).expect("rename");
    drop(h);
    let mut h = common::harness_with_config(cfg);
    h.run();
    assert!(h.state().recovery_offered());
    h.get_by_label("Recover").click();
    h.run();
    assert_eq!(h.state().document().schemes[0].params.nu, 2);
    // Named after the file it came from, and beside it.
    let (name, folder) =
        common::proposed_file(&mut h, Modifiers::COMMAND | Modifiers::SHIFT, Key::S);
    assert_eq!(name, "points.json");
    assert_eq!(folder, std::fs::canonicalize(&dir).ok());
    let _ = std::fs::remove_dir_all(&dir);
}
