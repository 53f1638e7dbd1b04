//! Whatever bytes a project or autosave file holds, opening it gives a project or one clear
//! line, never a panic; a project survives a save and a reopen exactly.

use proptest::prelude::*;
use wlsub_studio::document::Workspace;
use wlsub_studio::files::{Project, open_project, read_autosave};
use wlsub_studio::{Command, Document};

fn one_line(message: &str) -> bool {
    !message.is_empty() && !message.contains('\n') && message.len() < 600
}

fn temp_file(name: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("wlsub-props-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    dir.join(name)
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]

    #[test]
    fn arbitrary_bytes_open_as_a_project_or_one_line(bytes in proptest::collection::vec(any::<u8>(), 0..400)) {
        let path = temp_file("bytes.json");
        std::fs::write(&path, &bytes).expect("write");
        match open_project(&path) {
            Ok(p) => prop_assert!(p.document.validate().is_ok()),
            Err(e) => prop_assert!(one_line(&e.to_string()), "{e}"),
        }
        if let Err(e) = read_autosave(&path) {
            prop_assert!(one_line(&e), "{e}");
        }
    }

    #[test]
    fn a_mutated_project_opens_or_says_why(cut in 0usize..4000, byte in any::<u8>(), at in 0usize..4000) {
        let mut text = Project::new(Document::example(), Workspace::Curves).to_json().into_bytes();
        let at = at % text.len();
        text[at] = byte;
        text.truncate(cut.max(1).min(text.len()));
        let text = String::from_utf8_lossy(&text).into_owned();
        match Project::from_json(&text) {
            Ok(p) => prop_assert!(p.document.validate().is_ok()),
            Err(e) => prop_assert!(one_line(&e.to_string()), "{e}"),
        }
    }

    #[test]
    fn moved_points_survive_a_save_and_a_reopen(dx in -1e6f64..1e6, dy in -1e6f64..1e6, i in 0usize..8) {
        let mut doc = Document::example();
        doc.apply(Command::MovePoints { points: vec![(0, i)], delta: [dx, dy] }).expect("move");
        let project = Project::new(doc, Workspace::Surfaces);
        let back = Project::from_json(&project.to_json()).expect("reopen");
        prop_assert_eq!(back, project);
    }
}

/// Files that are not projects say what they are: an image, empty, JSON cut short (a preset
/// cut short was refused for the preset's own keys), JSON that goes wrong at a place.
#[test]
fn files_that_are_not_projects_say_what_they_are() {
    let dir = std::env::temp_dir().join(format!("wlsub-not-projects-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("dir");
    let preset = include_str!("../../../assets/presets/default.json");
    let cube = include_str!("../../../assets/meshes/cube.obj");
    let cases: [(&str, Vec<u8>, &str); 7] = [
        (
            "cube.obj",
            cube.as_bytes().to_vec(),
            "this is an OBJ file, not a project: File › Import mesh (OBJ)",
        ),
        (
            "points.csv",
            b"# x,y\n0,0\n1,2.5\n".to_vec(),
            "these are CSV points, not a project: File › Import points (CSV)",
        ),
        (
            "image.json",
            b"\x89PNG\r\n\x1a\n\0\0\0\rIHDR".to_vec(),
            "this is a PNG image, not JSON text",
        ),
        (
            "binary.json",
            vec![0xff, 0xfe, 0x00, 0x81],
            "this is not text (a project is JSON text)",
        ),
        ("empty.json", b"  \n".to_vec(), "the file is empty"),
        (
            "cut.json",
            preset.as_bytes()[..500].to_vec(),
            "the file ends in the middle of its JSON (line",
        ),
        (
            "inf.json",
            b"{\"a\": Infinity}".to_vec(),
            "not valid JSON at line 1, column 7: expected value",
        ),
    ];
    for (name, bytes, want) in cases {
        let path = dir.join(name);
        std::fs::write(&path, bytes).expect("write");
        let e = wlsub_studio::files::open_project(&path)
            .err()
            .map(|e| e.to_string())
            .unwrap_or_default();
        assert!(e.contains(want), "{name}: {e}");
        assert!(!e.contains("unknown key"), "{name}: {e}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn saved_2d_cameras_outside_what_the_view_reaches_are_dropped() {
    let dir = std::env::temp_dir().join(format!("wlsub-cameras-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("dir");
    let path = dir.join("camera.json");
    let project = wlsub_studio::load_preset("default").expect("preset");
    wlsub_studio::files::save_project(&path, &project).expect("save");
    let text = std::fs::read_to_string(&path).expect("read");
    let mut json: serde_json::Value = serde_json::from_str(&text).expect("json");
    // The zooms a wheel reaches are 1e-14 to 1e7 points per unit; coordinates ±1e15.
    let cases = [
        ([0.0, 0.0], 1e308, false),
        ([0.0, 0.0], 1e8, false),
        ([0.0, 0.0], 1e6, true),
        ([0.0, 0.0], 1e-15, false),
        ([0.0, 0.0], 1e-13, true),
        ([0.0, 0.0], 0.0, false),
        ([2e15, 0.0], 100.0, false),
        ([0.5, -0.25], 250.0, true),
    ];
    for (center, zoom, kept) in cases {
        json["camera_2d"] = serde_json::json!({"center": center, "points_per_unit": zoom});
        std::fs::write(&path, json.to_string()).expect("write");
        let opened = open_project(&path).expect("the project opens");
        assert_eq!(
            opened.view.camera_2d.is_some(),
            kept,
            "{center:?} at {zoom}: {:?}",
            opened.view.camera_2d
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// A project of the Surfaces tab alone (no `curves`, no `schemes`, as a preset may be written)
/// opens with the built-in example's Curves tab; one saved on the Curves tab without curves is
/// refused.
#[test]
fn a_project_of_the_surface_alone_opens_with_the_example_curves() {
    let example = Document::example();
    let full = Project::new(example.clone(), Workspace::Surfaces).to_json();
    let mut value: serde_json::Value = serde_json::from_str(&full).expect("json");
    let object = value.as_object_mut().expect("an object");
    object.remove("curves").expect("curves");
    object.remove("schemes").expect("schemes");
    let surface_only = serde_json::to_string(&value).expect("text");
    let opened = Project::from_json(&surface_only).expect("opens");
    assert_eq!(opened.document, example);
    assert_eq!(opened.view.workspace, Workspace::Surfaces);
    value["workspace"] = serde_json::Value::from("curves");
    let curves_tab = serde_json::to_string(&value).expect("text");
    let e = Project::from_json(&curves_tab)
        .expect_err("no curve")
        .to_string();
    assert!(e.contains("the project has no curve"), "{e}");
}
