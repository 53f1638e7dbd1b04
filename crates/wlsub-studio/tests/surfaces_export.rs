//! The surface workspace as a user meets it: control vertices behind a closed surface are
//! dimmed and not picked through it, and Export writes what `wlsub export` writes.

use egui::Vec2;
use egui_kittest::kittest::Queryable;
use wlsub_studio::StudioOptions;
use wlsub_studio::document::{SavedCamera2d, SavedOrbit, Workspace};
use wlsub_studio::files::{self, ExportTarget};
use wlsub_studio::widgets::PICK_RADIUS;

mod common;

use common::{drag, harness_with, temp_dir};

/// The torus preset, saved with a camera on the −x axis, slightly above the equator.
fn torus_seen_from_minus_x(dir: &std::path::Path) -> std::path::PathBuf {
    let mut project = wlsub_studio::load_preset("torus").expect("preset");
    project.view.camera_3d = Some(SavedOrbit {
        target: [0.0; 3],
        distance: 10.0,
        yaw: std::f32::consts::PI,
        pitch: 0.01,
    });
    // Saved with both cameras, as the editor saves a project.
    project.view.camera_2d = Some(SavedCamera2d {
        center: [0.0, 0.0],
        points_per_unit: 100.0,
    });
    let path = dir.join("torus.json");
    files::save_project(&path, &project).expect("save");
    path
}

#[test]
fn a_click_where_a_front_and_a_back_vertex_overlap_picks_the_front_one() {
    let dir = temp_dir("occlusion");
    let mut h = harness_with(StudioOptions {
        project: Some(torus_seen_from_minus_x(&dir)),
        ..StudioOptions::default()
    });
    h.run();
    assert_eq!(h.state().workspace(), Workspace::Surfaces);
    let net = h.state().document().surfaces.net.clone();
    // The torus net: row r at tube angle 2πr/8, column c at angle 2πc/12 about z, R = 2,
    // r = 0.7. Vertex 0 is (2.7, 0, 0), behind the tube from an eye at x = −10; vertex 6 is
    // (−2.7, 0, 0), in front; 48 and 54 are the inner ring's (±1.3, 0, 0), both behind the near
    // side of the tube.
    let (back, front) = (0, 6);
    assert_eq!(net.points[back].map(f64::round), [3.0, 0.0, 0.0]);
    assert_eq!(net.points[front].map(f64::round), [-3.0, 0.0, 0.0]);
    let at = |h: &egui_kittest::Harness<'_, wlsub_studio::StudioApp>, i: usize| {
        h.state().net_vertex_to_screen(0, i).expect("on screen")
    };
    let (b, f) = (at(&h, back), at(&h, front));
    let gap = (b - f).length();
    assert!(
        gap > 0.5 && gap < PICK_RADIUS - 1.0,
        "the two vertices overlap on screen: {gap} px"
    );
    let hidden = h.state().hidden_net_vertices(0).to_vec();
    assert_eq!(hidden.len(), net.points.len());
    assert!(hidden[back] && hidden[48] && hidden[54], "{hidden:?}");
    assert!(!hidden[front]);
    // Every outer-ring vertex of the near half (x < 0, tube angle 0) is in plain sight.
    for (c, p) in net.points.iter().enumerate().take(9).skip(4) {
        assert!(!hidden[c], "vertex {c} at {p:?}");
    }

    // Pressed exactly on the back vertex: the front one moves.
    drag(&mut h, b, b + Vec2::new(0.0, -30.0));
    let moved = h.state().document().surfaces.net.points.clone();
    assert_eq!(
        moved[back], net.points[back],
        "the hidden vertex was picked"
    );
    assert_ne!(
        moved[front], net.points[front],
        "the front vertex did not move"
    );
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn the_studio_exports_what_wlsub_export_writes_flipped_or_not() {
    let dir = temp_dir("surface-export");
    let mut h = harness_with(StudioOptions {
        project: Some(torus_seen_from_minus_x(&dir)),
        ..StudioOptions::default()
    });
    h.run();
    // A drag first: the cache follows it locally, and must still export the full refinement.
    let front = 6;
    let from = h.state().net_vertex_to_screen(0, front).expect("on screen");
    let locals = h.state().surface_cache().local_updates();
    drag(&mut h, from, from + Vec2::new(12.0, 20.0));
    assert!(h.state().surface_cache().local_updates() > locals);
    let doc = h.state().document().clone();
    for flip in [false, true] {
        if flip {
            h.get_by_label("flip normals").scroll_to_me();
            h.run();
            h.get_by_label("flip normals").click();
            h.run();
        }
        for scheme in 0..doc.surfaces.schemes.len() {
            let studio = dir.join(format!("studio-{scheme}-{flip}.obj"));
            let shared = dir.join(format!("shared-{scheme}-{flip}.obj"));
            assert!(h.state_mut().export_surface(&studio, scheme));
            let target = ExportTarget::Surface {
                scheme,
                flip_normals: flip,
            };
            files::export_document(&doc, &target, &shared).expect("export");
            assert!(
                std::fs::read(&studio).expect("studio") == std::fs::read(&shared).expect("shared"),
                "scheme {scheme}, flipped: {flip}: the files differ"
            );
        }
    }
    let plain = std::fs::read(dir.join("studio-0-false.obj")).expect("plain");
    let flipped = std::fs::read(dir.join("studio-0-true.obj")).expect("flipped");
    assert_ne!(plain, flipped);
    // The surface object is named after its scheme, "3×3" as "3x3".
    assert_eq!(
        doc.surfaces.schemes[0].name,
        "LS surface (uniform, 3×3, total degree 1)"
    );
    assert!(
        String::from_utf8_lossy(&plain)
            .lines()
            .any(|l| l == "o LS_surface__uniform__3x3__total_degree_1_")
    );
    let _ = std::fs::remove_dir_all(dir);
}
