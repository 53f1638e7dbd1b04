//! The editor driven as a person uses it: pointer drags in the view, widgets found by their
//! labels, keyboard shortcuts; files in a temporary folder.

use std::path::PathBuf;

use egui::accesskit::Role;
use egui::{Event, Key, Modifiers, PointerButton, Pos2, Vec2};
use egui_kittest::kittest::Queryable;
use egui_kittest::{Harness, SnapshotOptions};
use wlsub_core::{Scheme, SurfaceFit, WindowKind};
use wlsub_studio::files::CurveFormat;
use wlsub_studio::{AppConfig, Document, StudioApp, StudioOptions};

mod common;

use common::{
    config, drag, drag_holding, harness, harness_with, harness_with_config, press, settle,
    temp_dir, type_into_number,
};

fn finest_len(h: &Harness<'_, StudioApp>, scheme: usize) -> usize {
    h.state()
        .cache()
        .refined(0, scheme)
        .and_then(|r| r.finest())
        .map_or(0, <[_]>::len)
}

#[test]
fn dragging_a_control_point_moves_it_and_the_refined_curve_follows() {
    let mut h = harness();
    let p0 = h.state().document().curves[0].points[0];
    let before: Vec<[f64; 2]> = h
        .state()
        .cache()
        .refined(0, 0)
        .expect("refined")
        .finest()
        .expect("finest")
        .to_vec();
    let from = h.state().world_to_screen(0, p0).expect("on screen");
    let to = from + Vec2::new(60.0, -40.0);
    drag(&mut h, from, to);

    let app = h.state();
    let p = app.document().curves[0].points[0];
    let back = app.world_to_screen(0, p).expect("on screen");
    assert!(
        (back - to).length() < 1.5,
        "point at {back:?}, pointer at {to:?}"
    );
    assert_eq!(
        app.document().curves[0].points[1],
        Document::example().curves[0].points[1]
    );
    let after = app
        .cache()
        .refined(0, 0)
        .expect("refined")
        .finest()
        .expect("finest");
    assert_eq!(after.len(), before.len());
    assert!(
        after.iter().zip(&before).any(|(a, b)| a != b),
        "the refined curve did not move"
    );
    // The whole drag is one undo step.
    h.key_press_modifiers(Modifiers::COMMAND, Key::Z);
    h.run();
    assert_eq!(h.state().document().curves[0].points[0], p0);
    assert!(!h.state().editor().can_undo());
}

/// A straight vertical drag keeps the point's x bit for bit, and its y reads as the
/// decimals a pointer can set: the x of 3.4 came back as 3.3999999999999995 (the world
/// position under the pointer was taken again each frame while the panel beside the view
/// changed), and y as 1.2999999999999998.
#[test]
fn a_vertical_drag_keeps_x_and_lands_y_on_short_decimals() {
    let mut h = harness();
    let p0 = h.state().document().curves[0].points[0];
    let from = h.state().world_to_screen(0, p0).expect("on screen");
    drag(&mut h, from, from + Vec2::new(0.0, 37.0));
    let p = h.state().document().curves[0].points[0];
    assert_eq!(p[0].to_bits(), p0[0].to_bits(), "{p0:?} to {p:?}");
    assert!(p[1] < p0[1], "{p0:?} to {p:?}");
    // Shortest decimals: printed with at most a handful of digits after the point.
    let shown = format!("{}", p[1]);
    let digits = shown.split('.').nth(1).map_or(0, str::len);
    assert!(digits <= 6, "y = {shown}");
}

#[test]
fn clicking_adds_a_point_and_shift_box_selects_several_to_move_together() {
    let mut h = harness();
    let rect = h.state().view_rect(0).expect("view");
    let n = h.state().document().curves[0].points.len();
    // A click far from the polygon adds a point there.
    let spot = rect.right_top() + Vec2::new(-30.0, 30.0);
    h.event(Event::PointerMoved(spot));
    press(&h, spot, true);
    press(&h, spot, false);
    h.run();
    assert_eq!(h.state().document().curves[0].points.len(), n + 1);
    // Select points 0 and 1 with shift-clicks, then drag one of them: both move.
    let pts = h.state().document().curves[0].points.clone();
    let i0 = pts
        .iter()
        .position(|p| *p == Document::example().curves[0].points[0])
        .expect("p0");
    let i1 = pts
        .iter()
        .position(|p| *p == Document::example().curves[0].points[1])
        .expect("p1");
    let s0 = h.state().world_to_screen(0, pts[i0]).expect("p0");
    let s1 = h.state().world_to_screen(0, pts[i1]).expect("p1");
    for s in [s0, s1] {
        h.event(Event::PointerMoved(s));
        let click = |pressed| Event::PointerButton {
            pos: s,
            button: PointerButton::Primary,
            pressed,
            modifiers: Modifiers::SHIFT,
        };
        h.event_modifiers(click(true), Modifiers::SHIFT);
        h.event_modifiers(click(false), Modifiers::SHIFT);
        h.run();
    }
    // The point added by the first click is still selected: three in all.
    assert_eq!(h.state().selection().points.len(), 3);
    drag(&mut h, s0, s0 + Vec2::new(0.0, 50.0));
    let moved = &h.state().document().curves[0].points;
    assert!(moved[i0][1] < pts[i0][1] && moved[i1][1] < pts[i1][1]);
    assert!((moved[i0][1] - pts[i0][1] - (moved[i1][1] - pts[i1][1])).abs() < 1e-9);
    // Delete removes the selection.
    h.key_press(Key::Delete);
    h.run();
    assert_eq!(h.state().document().curves[0].points.len(), n - 2);

    // A box dragged over empty space selects the points inside it.
    let pts = h.state().document().curves[0].points.clone();
    let screen: Vec<Pos2> = pts
        .iter()
        .map(|p| h.state().world_to_screen(0, *p).expect("on screen"))
        .collect();
    let top = screen.iter().map(|p| p.y).fold(f32::INFINITY, f32::min);
    let rect = h.state().view_rect(0).expect("view");
    let from = Pos2::new(rect.left() + 5.0, top - 20.0);
    let to = Pos2::new(rect.right() - 5.0, top + 20.0);
    drag(&mut h, from, to);
    let inside = screen
        .iter()
        .filter(|p| p.y >= from.y && p.y <= to.y && p.x >= from.x && p.x <= to.x)
        .count();
    assert!(inside >= 1);
    assert_eq!(h.state().selection().points.len(), inside);
    assert_eq!(
        h.state().document().curves[0].points,
        pts,
        "a box select moves nothing"
    );

    // The context menu of a point deletes it.
    h.key_press(Key::Escape);
    h.run();
    assert!(h.state().selection().points.is_empty());
    let target = screen[0];
    h.event(Event::PointerMoved(target));
    for pressed in [true, false] {
        h.event(Event::PointerButton {
            pos: target,
            button: PointerButton::Secondary,
            pressed,
            modifiers: Modifiers::NONE,
        });
    }
    h.run();
    h.get_by_label("Delete point P0").click();
    h.run();
    assert_eq!(h.state().document().curves[0].points.len(), pts.len() - 1);
}

#[test]
fn panel_changes_nu_and_levels_and_shows_the_rules_and_counts() {
    let mut h = harness();
    h.get_by_role_and_label(Role::SpinButton, "ν")
        .set_value_accesskit(2.0);
    h.run();
    let params = h.state().document().schemes[0].params.clone();
    assert_eq!(params.nu, 2);
    let scheme = Scheme::new(params).expect("scheme");
    let rules = scheme.rules(0).expect("rules");
    for r in &rules.rules {
        let text = r.paper_notation();
        assert!(
            h.query_by_label_contains(&text).is_some(),
            "rules text {text} not shown"
        );
    }
    h.get_by_role_and_label(Role::SpinButton, "levels L")
        .set_value_accesskit(3.0);
    h.run();
    // Closed polygon of N = 8 points, b = 2, L = 3: N·2^L points.
    assert_eq!(h.state().document().schemes[0].levels, 3);
    assert_eq!(finest_len(&h, 0), 8 * 8);
    assert!(
        h.query_by_label_contains("points per level: 8, 16, 32, 64")
            .is_some()
    );
    // The other scheme is untouched.
    assert_eq!(finest_len(&h, 1), 8 * 32);
    // More levels than the editor refines are refused with the reason, not clamped.
    h.get_by_role_and_label(Role::SpinButton, "levels L")
        .set_value_accesskit(20.0);
    h.run();
    assert_eq!(h.state().document().schemes[0].levels, 3);
    // In the panel and in the status bar.
    assert_eq!(
        h.query_all_by_label_contains("at most 12 levels, got 20")
            .count(),
        2
    );
}

#[test]
fn an_impossible_setting_is_refused_with_its_reason() {
    let mut h = harness();
    let valid = h.state().document().schemes[0].params.clone();
    h.get_by_role_and_label(Role::SpinButton, "degree p")
        .set_value_accesskit(4.0);
    h.run();
    let app = h.state();
    assert_eq!(app.document().schemes[0].params, valid);
    let err = app.scheme_draft_error(0).unwrap_or_default().to_owned();
    assert!(err.contains("degree 4 needs at least 5 points"), "{err}");
    assert!(
        h.query_by_label_contains("Not applied: degree 4 needs at least 5 points")
            .is_some()
    );
    // The refined curve of the last valid setting is still there.
    assert_eq!(finest_len(&h, 0), 8 * 32);
    // Widening the window makes the draft valid, and then it is applied.
    h.get_by_role_and_label(Role::SpinButton, "ν")
        .set_value_accesskit(2.0);
    h.run();
    let p = &h.state().document().schemes[0].params;
    assert_eq!((p.nu, p.basis.degree()), (2, Some(4)));
    assert!(h.state().scheme_draft_error(0).is_none());
}

#[test]
fn undo_and_redo_with_the_keyboard() {
    let mut h = harness();
    h.get_by_role_and_label(Role::SpinButton, "ν")
        .set_value_accesskit(3.0);
    h.run();
    assert_eq!(h.state().document().schemes[0].params.nu, 3);
    h.key_press_modifiers(Modifiers::COMMAND, Key::Z);
    h.run();
    assert_eq!(h.state().document().schemes[0].params.nu, 1);
    h.key_press_modifiers(Modifiers::COMMAND | Modifiers::SHIFT, Key::Z);
    h.run();
    assert_eq!(h.state().document().schemes[0].params.nu, 3);
    h.key_press_modifiers(Modifiers::COMMAND, Key::Z);
    h.run();
    h.key_press_modifiers(Modifiers::COMMAND, Key::Y);
    h.run();
    assert_eq!(h.state().document().schemes[0].params.nu, 3);
}

#[test]
fn save_then_open_gives_the_same_document_and_a_bad_file_changes_nothing() {
    let dir = temp_dir("save");
    let path = dir.join("project.json");
    let mut h = harness();
    h.get_by_role_and_label(Role::SpinButton, "ν")
        .set_value_accesskit(2.0);
    h.run();
    let saved = h.state().document().clone();
    assert!(h.state_mut().save_to(&path));
    assert!(!h.state().editor().is_modified());
    h.key_press_modifiers(Modifiers::COMMAND, Key::N);
    h.run();
    assert_ne!(h.state().document(), &saved);
    assert!(h.state_mut().open_path(&path));
    h.run();
    assert_eq!(h.state().document(), &saved);

    let bad = dir.join("bad.json");
    std::fs::write(&bad, "{\"curves\": [{\"points\": [[0, \"x\"]]}]}").expect("write");
    assert!(!h.state_mut().open_path(&bad));
    h.run();
    assert_eq!(h.state().document(), &saved);
    let (msg, is_error) = h.state().status().expect("status");
    assert!(is_error && msg.contains("bad.json"), "{msg}");
    assert!(h.query_by_label_contains("Could not open").is_some());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn import_csv_replaces_the_points_and_export_obj_reads_back() {
    let dir = temp_dir("csv");
    let csv = dir.join("points.csv");
    std::fs::write(&csv, "x,y\n0,0\n1,2\n2,1\n3,3\n4,0\n").expect("write");
    let mut h = harness();
    assert!(h.state_mut().import_csv(&csv));
    h.run();
    let doc = h.state().document();
    assert_eq!(
        doc.curves[0].points,
        vec![[0.0, 0.0], [1.0, 2.0], [2.0, 1.0], [3.0, 3.0], [4.0, 0.0]]
    );
    // An open polygon (the example's curve it replaced was closed), refined as `wlsub refine`
    // refines the file.
    assert!(!doc.curves[0].closed);
    let s = &doc.schemes[1];
    let scheme = Scheme::new(s.params.clone()).expect("scheme");
    let opts = wlsub_core::RefineOptions::default().with_levels(s.levels);
    let want = wlsub_core::refine_curve(&scheme, &doc.curves[0].points, &opts).expect("refine");
    assert_eq!(
        h.state().cache().refined(0, 1).and_then(|r| r.finest()),
        Some(want.as_slice())
    );

    let obj = dir.join("curve.obj");
    assert!(h.state_mut().export_curve(&obj, 1, CurveFormat::Obj));
    let (models, _) = tobj::load_obj(
        &obj,
        &tobj::LoadOptions {
            single_index: true,
            ignore_lines: false,
            ..Default::default()
        },
    )
    .expect("obj");
    let vertices: usize = models.iter().map(|m| m.mesh.positions.len() / 3).sum();
    assert_eq!(vertices, finest_len(&h, 1));

    let out = dir.join("curve.csv");
    assert!(h.state_mut().export_curve(&out, 0, CurveFormat::Csv));
    let back =
        wlsub_core::io::read_points_csv(std::fs::File::open(&out).expect("open")).expect("csv");
    assert_eq!(
        back.points_2d(),
        h.state()
            .cache()
            .refined(0, 0)
            .and_then(|r| r.finest())
            .expect("finest")
    );

    let malformed = dir.join("bad.csv");
    std::fs::write(&malformed, "1,2\n3,oops\n").expect("write");
    let before = h.state().document().clone();
    assert!(!h.state_mut().import_csv(&malformed));
    assert_eq!(h.state().document(), &before);
    let (msg, _) = h.state().status().expect("status");
    assert!(msg.contains("line 2"), "{msg}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn presets_load_from_the_command_line_options() {
    let h = harness_with(StudioOptions {
        preset: Some("conics".to_owned()),
        ..StudioOptions::default()
    });
    let doc = h.state().document();
    assert_eq!(doc.curves[0].points.len(), 8);
    assert_eq!(finest_len(&h, 1), 8 * 32);
    let cosine = h.state().cache().error_of(0, 0).expect("error").max;
    let trig = h.state().cache().error_of(0, 1).expect("error").max;
    assert!(cosine > 10.0 * trig, "cosine {cosine}, trig {trig}");
    // The panel says what the preset shows (its description, also in File › Presets), until
    // another project replaces it.
    let description = wlsub_studio::preset_description("conics").expect("description");
    assert!(h.query_by_label("About this preset").is_some());
    assert!(h.query_by_label(&description).is_some());
    let mut h = h;
    h.state_mut().load_preset("default");
    h.run();
    assert!(h.query_by_label(&description).is_none());
    let other = wlsub_studio::preset_description("default").expect("description");
    assert!(h.query_by_label(&other).is_some());
}

/// The error of an open curve against its true curve is measured between the first and the
/// last sample: the alpha curve's end rules run past its ends, where the distance to the
/// curve's end point measured the end rule (max 1.63 on noise-free samples, at the first
/// point). Checked against the distances to the alpha curve itself, `(3t⁴ + t² + 1, t⁵ − 2t)`
/// for `t ∈ [−1.4, 1.4]`, of the points whose nearest curve point is not an end.
#[test]
fn open_curve_errors_leave_the_extrapolated_ends_out() {
    let h = harness_with(StudioOptions {
        preset: Some("fig3-nonstationary".to_owned()),
        ..StudioOptions::default()
    });
    let alpha = |t: f64| [3.0 * t.powi(4) + t * t + 1.0, t.powi(5) - 2.0 * t];
    let n = 20_000;
    let truth: Vec<[f64; 2]> = (0..=n)
        .map(|i| alpha(-1.4 + 2.8 * i as f64 / n as f64))
        .collect();
    assert!(!h.state().document().curves[0].closed);
    for scheme in 0..h.state().document().schemes.len() {
        let refined = h
            .state()
            .cache()
            .refined(0, scheme)
            .and_then(|r| r.finest())
            .expect("refined")
            .to_vec();
        let mut interior = Vec::new();
        let mut ends = 0;
        for p in &refined {
            let (k, d) = truth
                .iter()
                .map(|q| (q[0] - p[0]).hypot(q[1] - p[1]))
                .enumerate()
                .fold(
                    (0, f64::INFINITY),
                    |b, (k, d)| if d < b.1 { (k, d) } else { b },
                );
            if k == 0 || k == n {
                ends += 1;
            } else {
                interior.push(d);
            }
        }
        assert!(ends > 0, "scheme {scheme}: the ends reach past the curve");
        let rmse = (interior.iter().map(|d| d * d).sum::<f64>() / interior.len() as f64).sqrt();
        let max = interior.iter().copied().fold(0.0, f64::max);
        let e = h.state().cache().error_of(0, scheme).expect("error");
        assert!(
            e.count < refined.len(),
            "scheme {scheme}: {} measured",
            e.count
        );
        assert!(
            (e.rmse - rmse).abs() < 0.05 * rmse && (e.max - max).abs() < 0.05 * max,
            "scheme {scheme}: the panel's {e:?}, between the ends rmse {rmse} max {max} of {} points",
            interior.len()
        );
    }
    let mut h = h;
    h.get_by_label("Noisy data").scroll_to_me();
    h.run();
    h.get_by_label("Noisy data").click();
    settle(&mut h);
    assert!(
        h.query_by_label_contains("between the first and the last sample")
            .is_some()
    );
}

fn snapshot_options() -> SnapshotOptions {
    SnapshotOptions::new()
        .threshold(1.5)
        .max_failed_pixels(2000)
}

#[test]
fn default_view_snapshot() {
    let mut h = wgpu_harness(None);
    h.run();
    assert!(
        h.state().gpu_adapter().is_some(),
        "the app got no wgpu render state"
    );
    h.snapshot_options("default_view", &snapshot_options());
}

#[test]
fn side_by_side_snapshot_of_the_nonstationary_preset() {
    let mut h = wgpu_harness(Some("fig3-nonstationary"));
    settle(&mut h);
    h.snapshot_options("fig4_side_by_side", &snapshot_options());
}

/// Prints the refinement time after a drag step: 500 control points, 6 levels, 2 schemes.
/// Run with `cargo test -p wlsub-studio --test studio -- --ignored --nocapture refine_time`.
#[test]
#[ignore = "a measurement, not a check"]
fn refine_time_of_500_points_6_levels_2_schemes() {
    use wlsub_studio::curves::cache::RefineCache;
    let mut doc = Document::example();
    doc.curves[0].points = (0..500)
        .map(|i| {
            let t = std::f64::consts::TAU * i as f64 / 500.0;
            [t.cos() * (1.0 + 0.2 * (5.0 * t).sin()), t.sin()]
        })
        .collect();
    for s in &mut doc.schemes {
        s.levels = 6;
    }
    let mut cache = RefineCache::new();
    cache.update(&doc, false);
    let mut times = Vec::new();
    for k in 0..50 {
        doc.curves[0].points[k][0] += 0.01;
        let start = std::time::Instant::now();
        // `live`: during a drag the error measures wait for the drag's end.
        cache.update(&doc, true);
        times.push(start.elapsed().as_secs_f64() * 1e3);
    }
    times.sort_by(f64::total_cmp);
    let n = cache
        .refined(0, 0)
        .and_then(|r| r.finest())
        .map_or(0, <[_]>::len);
    let mut full = Vec::new();
    for _ in 0..10 {
        let mut fresh = RefineCache::new();
        let start = std::time::Instant::now();
        fresh.update(&doc, true);
        full.push(start.elapsed().as_secs_f64() * 1e3);
    }
    full.sort_by(f64::total_cmp);
    println!(
        "refine 500 points x 6 levels x 2 schemes ({n} points each): local median {:.3} ms, \
         max {:.3} ms; full refinement median {:.3} ms",
        times[times.len() / 2],
        times[times.len() - 1],
        full[full.len() / 2]
    );
    assert_eq!(n, 500 * 64);
    assert_eq!(
        cache.local_updates(),
        100,
        "every drag step went through the local path"
    );
}

fn bits(v: &[[f64; 3]]) -> Vec<[u64; 3]> {
    v.iter().map(|p| p.map(f64::to_bits)).collect()
}

/// The refined grid `(rows, cols)` that scheme `scheme` of the document must make.
fn expected_grid(doc: &Document, scheme: usize) -> (usize, usize) {
    let s = &doc.surfaces.schemes[scheme];
    let window = s.params.validate().expect("valid scheme");
    let b = s.params.curve.arity;
    let net = &doc.surfaces.net;
    let len = |n, closed| wlsub_core::curve::refined_len(window, b, n, closed, s.levels) as usize;
    (len(net.rows, net.wrap_u), len(net.cols, net.wrap_v))
}

fn surface_grid(h: &Harness<'_, StudioApp>, scheme: usize) -> (usize, usize) {
    h.state()
        .surface_cache()
        .result(scheme)
        .and_then(|r| r.grid())
        .expect("a refined surface")
}

/// The document's net refined from scratch by scheme `scheme` (what the local path must match).
fn full_refinement(doc: &Document, scheme: usize) -> wlsub_core::surface::SurfaceMesh {
    let s = &doc.surfaces.schemes[scheme];
    let surface = wlsub_core::SurfaceScheme::new(s.params.clone()).expect("scheme");
    let net = doc.surfaces.net.to_core().expect("net");
    let opts = wlsub_core::RefineOptions::default()
        .with_levels(s.levels)
        .with_start_level(s.start_level);
    wlsub_core::refine_surface(&surface, &net, &opts).expect("refine")
}

const SURFACE_PRESETS: [&str; 5] = [
    "fig5-surface",
    "fig6-surface",
    "torus",
    "height-field",
    "noisy-height-field",
];

#[test]
fn surface_presets_load_with_the_vertex_counts_of_their_schemes() {
    for name in SURFACE_PRESETS {
        assert!(wlsub_studio::preset_names().contains(&name), "{name}");
        let h = harness_with(StudioOptions {
            preset: Some(name.to_owned()),
            ..StudioOptions::default()
        });
        let doc = h.state().document();
        assert_eq!(
            h.state().workspace(),
            wlsub_studio::document::Workspace::Surfaces,
            "{name}"
        );
        assert_eq!(doc.surfaces.schemes.len(), 2, "{name}: LS against WLS");
        for si in 0..2 {
            let (rows, cols) = surface_grid(&h, si);
            assert_eq!((rows, cols), expected_grid(doc, si), "{name} scheme {si}");
            let r = h.state().surface_cache().result(si).expect("result");
            assert!(r.error.is_none(), "{name}: {:?}", r.error);
            assert_eq!(r.positions().map(<[_]>::len), Some(rows * cols));
            assert_eq!(r.gpu_normals().len(), rows * cols);
        }
        assert!(
            h.query_by_label_contains(&format!(
                "refined grid: {}×{}",
                surface_grid(&h, 0).0,
                surface_grid(&h, 0).1
            ))
            .is_some(),
            "{name}: the panel shows the refined grid"
        );
        let net = &doc.surfaces.net;
        let levels = doc.surfaces.schemes[0].levels;
        match name {
            "torus" => {
                // Closed both ways: every level multiplies rows and columns by b = 2.
                assert!(net.wrap_u && net.wrap_v);
                assert_eq!(
                    surface_grid(&h, 0),
                    (net.rows << levels, net.cols << levels)
                );
            }
            "fig5-surface" | "fig6-surface" => {
                // The 16-point scheme: the even 4×4 window, ν = 2, on an open sheet.
                let p = &doc.surfaces.schemes[0].params.curve;
                assert_eq!((p.window, p.nu, p.arity), (WindowKind::Even, 2, 2));
                assert!(!net.wrap_u && !net.wrap_v);
                assert!((6..=8).contains(&net.rows) && (6..=8).contains(&net.cols));
            }
            _ => assert!(!net.wrap_u && !net.wrap_v),
        }
    }
}

#[test]
fn surface_rules_are_shown_with_exact_fractions() {
    let h = harness_with(StudioOptions {
        preset: Some("fig5-surface".to_owned()),
        ..StudioOptions::default()
    });
    let params = h.state().document().surfaces.schemes[0].params.clone();
    let rules = wlsub_core::surface::surface_rules(&params, 0).expect("rules");
    assert_eq!(rules.rules.len(), 4);
    assert!(rules.rules.iter().all(|r| r.weights.len() == 16));
    let exact = rules.rules[0]
        .exact
        .as_ref()
        .expect("uniform weights are rational");
    let common = wlsub_core::exact::format_common(exact);
    let factor = common.split(' ').next().expect("factor");
    assert!(
        h.query_by_label_contains(&format!("(x, y) = (1/4, 1/4):  {factor} ×"))
            .is_some(),
        "rule header with the common factor {factor}"
    );
    assert!(
        h.query_by_label_contains("4 rules of 4×4 weights")
            .is_some()
    );
}

#[test]
fn dragging_a_net_vertex_in_3d_follows_live_and_matches_a_full_refinement() {
    let mut h = harness();
    h.get_by_label("Surfaces").click();
    h.run();
    h.run();
    assert_eq!(
        h.state().workspace(),
        wlsub_studio::document::Workspace::Surfaces
    );
    let doc = h.state().document();
    let index = 3 * doc.surfaces.net.cols + 3;
    let before = doc.surfaces.net.points[index];
    let refined_before = h
        .state()
        .surface_cache()
        .result(0)
        .and_then(|r| r.positions().map(<[_]>::to_vec))
        .expect("mesh");
    let locals = h.state().surface_cache().local_updates();
    let from = h
        .state()
        .net_vertex_to_screen(0, index)
        .expect("vertex on screen");
    let to = from + Vec2::new(30.0, -40.0);
    drag(&mut h, from, to);
    let after = h.state().document().surfaces.net.points[index];
    assert_ne!(after, before, "the vertex did not move");
    // Dragged in the view plane: it stays under the pointer.
    let back = h.state().net_vertex_to_screen(0, index).expect("on screen");
    assert!(
        (back - to).length() < 1.5,
        "vertex at {back:?}, pointer at {to:?}"
    );
    let cache = h.state().surface_cache();
    assert!(
        cache.local_updates() >= locals + 2,
        "the drag went through the local path"
    );
    for scheme in 0..2 {
        let r = cache.result(scheme).expect("result");
        let full = full_refinement(h.state().document(), scheme);
        assert_eq!(
            bits(r.positions().expect("positions")),
            bits(&full.positions)
        );
        assert_eq!(bits(r.normals().expect("normals")), bits(&full.normals));
    }
    assert_ne!(
        cache.result(0).and_then(|r| r.positions()).expect("mesh"),
        refined_before.as_slice()
    );
    // The drag is one undo step.
    h.key_press_modifiers(Modifiers::COMMAND, Key::Z);
    h.run();
    assert_eq!(h.state().document().surfaces.net.points[index], before);
    assert_eq!(
        h.state().workspace(),
        wlsub_studio::document::Workspace::Surfaces,
        "undo takes back the drag; the tab is not an edit"
    );

    // With Shift the vertex moves along the net's normal, following the pointer along the
    // normal's image on screen.
    let net = h.state().document().surfaces.net.clone();
    let normal =
        wlsub_core::surface::grid_normals(net.rows, net.cols, &net.points, net.wrap_u, net.wrap_v)
            [index];
    let from = h.state().net_vertex_to_screen(0, index).expect("on screen");
    let tip = [
        before[0] + normal[0],
        before[1] + normal[1],
        before[2] + normal[2],
    ];
    let rect = h.state().view3d_rect(0).expect("view");
    let screen_tip = h.state().world3_to_screen(0, tip).expect("on screen");
    assert!(rect.contains(from));
    let dir = (screen_tip - from).normalized();
    let to = from + dir * 40.0;
    drag_holding(&mut h, from, to, Modifiers::SHIFT);
    let moved = h.state().document().surfaces.net.points[index];
    let d = [
        moved[0] - before[0],
        moved[1] - before[1],
        moved[2] - before[2],
    ];
    let len = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
    let cos = (d[0] * normal[0] + d[1] * normal[1] + d[2] * normal[2]) / len;
    assert!(
        len > 0.05 && cos > 0.999,
        "moved {d:?} against the normal {normal:?}"
    );
    let back = h.state().net_vertex_to_screen(0, index).expect("on screen");
    assert!(
        (back - to).length() < 2.0,
        "vertex at {back:?}, pointer at {to:?}"
    );
}

#[test]
fn a_surface_scheme_name_says_what_its_settings_are() {
    let mut h = harness_with(StudioOptions {
        preset: Some("height-field".to_owned()),
        ..StudioOptions::default()
    });
    let name = |h: &Harness<'_, StudioApp>| h.state().document().surfaces.schemes[0].name.clone();
    let shown = |h: &Harness<'_, StudioApp>, text: &str| {
        h.query_all_by_label_contains(text).next().is_some()
    };
    assert_eq!(name(&h), "LS surface (uniform, 3×3, total degree 1)");
    h.get_by_label("tensor product").click();
    h.run();
    assert_eq!(name(&h), "LS surface (uniform, 3×3, tensor degree 1)");
    assert!(shown(&h, "LS surface (uniform, 3×3, tensor degree 1)"));
    h.get_by_role_and_label(Role::SpinButton, "surface ν")
        .set_value_accesskit(2.0);
    h.run();
    assert_eq!(name(&h), "LS surface (uniform, 5×5, tensor degree 1)");
    h.get_by_label("even").click();
    h.run();
    assert_eq!(name(&h), "LS surface (uniform, 4×4, tensor degree 1)");
    h.key_press_modifiers(Modifiers::COMMAND, Key::Z);
    h.run();
    assert_eq!(name(&h), "LS surface (uniform, 5×5, tensor degree 1)");
    assert!(!shown(&h, "4×4"), "the undone name is still shown");
    // The other scheme keeps its own name.
    assert_eq!(
        h.state().document().surfaces.schemes[1].name,
        "WLS surface (inverse distance, 3×3, total degree 1)"
    );
    // A name of the project's own stays through changes of the settings.
    let mut value = h.state().document().surfaces.schemes[0].clone();
    value.name = "my fit".to_owned();
    assert!(
        h.state_mut()
            .apply(wlsub_studio::Command::SetSurfaceScheme { scheme: 0, value })
    );
    h.get_by_label("total degree").click();
    h.run();
    assert_eq!(
        h.state().document().surfaces.schemes[0].params.fit,
        SurfaceFit::Total
    );
    assert_eq!(name(&h), "my fit");
}

#[test]
fn switching_the_surface_scheme_changes_the_vertex_counts() {
    let mut h = harness_with(StudioOptions {
        preset: Some("height-field".to_owned()),
        ..StudioOptions::default()
    });
    let check = |h: &Harness<'_, StudioApp>, what: &str| {
        let doc = h.state().document();
        assert_eq!(surface_grid(h, 0), expected_grid(doc, 0), "{what}");
        let r = h.state().surface_cache().result(0).expect("result");
        assert!(r.error.is_none(), "{what}: {:?}", r.error);
    };
    check(&h, "preset");
    let start = surface_grid(&h, 0);
    h.get_by_label("tensor product").click();
    h.run();
    assert_eq!(
        h.state().document().surfaces.schemes[0].params.fit,
        SurfaceFit::Tensor
    );
    check(&h, "tensor");
    h.get_by_role_and_label(Role::SpinButton, "surface ν")
        .set_value_accesskit(2.0);
    h.run();
    assert_eq!(h.state().document().surfaces.schemes[0].params.curve.nu, 2);
    check(&h, "tensor, ν = 2");
    h.get_by_label("even").click();
    h.run();
    check(&h, "tensor, even window");
    h.get_by_role_and_label(Role::SpinButton, "surface arity b")
        .set_value_accesskit(3.0);
    h.run();
    assert_eq!(
        h.state().document().surfaces.schemes[0].params.curve.arity,
        3
    );
    check(&h, "ternary");
    let ternary = surface_grid(&h, 0);
    assert!(ternary.0 > start.0, "{ternary:?} vs {start:?}");
    // The analysis of the tensor product's curve rule comes in the background.
    settle(&mut h);
    assert!(h.query_by_label_contains("smoothness: C^").is_some());
    h.get_by_label("total degree").click();
    h.run();
    check(&h, "back to total degree");
    h.get_by_role_and_label(Role::SpinButton, "surface levels")
        .set_value_accesskit(2.0);
    h.run();
    check(&h, "two levels");
    // The other scheme is untouched, and each change is one undo step.
    assert_eq!(surface_grid(&h, 1), start);
    for _ in 0..6 {
        h.key_press_modifiers(Modifiers::COMMAND, Key::Z);
        h.run();
    }
    assert_eq!(surface_grid(&h, 0), start);

    // An impossible setting is refused with its reason; the surface stays.
    let valid = h.state().document().surfaces.schemes[0].clone();
    h.get_by_role_and_label(Role::SpinButton, "surface degree p")
        .set_value_accesskit(6.0);
    h.run();
    assert_eq!(h.state().document().surfaces.schemes[0], valid);
    assert!(h.query_by_label_contains("Not applied: ").is_some());
    assert_eq!(surface_grid(&h, 0), start);
    h.get_by_label("Revert to the last valid setting").click();
    h.run();
    assert!(h.query_by_label_contains("Not applied: ").is_none());

    // More levels than the editor refines say so instead of being clamped.
    h.get_by_role_and_label(Role::SpinButton, "surface levels")
        .set_value_accesskit(9.0);
    h.run();
    assert_eq!(h.state().document().surfaces.schemes[0], valid);
    assert!(
        h.query_by_label_contains(
            "Not applied: at most 6 surface levels (each level makes 4 times the points), got 9"
        )
        .is_some()
    );
    h.get_by_role_and_label(Role::SpinButton, "surface levels")
        .set_value_accesskit(3.0);
    h.run();
    assert!(h.query_by_label_contains("Not applied: ").is_none());
    assert_eq!(h.state().document().surfaces.schemes[0].levels, 3);

    // So does a window wider than the editor fits live (ν = 1e308 became 32 and froze it).
    let valid = h.state().document().surfaces.schemes[0].clone();
    h.get_by_role_and_label(Role::SpinButton, "surface ν")
        .set_value_accesskit(1e308);
    h.run();
    assert_eq!(h.state().document().surfaces.schemes[0], valid);
    assert!(
        h.query_by_label_contains("Not applied: at most ν = 8 for surfaces (a window of 17 × 17")
            .is_some()
    );
    h.get_by_label("Revert to the last valid setting").click();
    h.run();
    assert!(h.query_by_label_contains("Not applied: ").is_none());
}

/// The shape question of a CSV net from the keyboard: Escape cancels, Return imports the
/// proposed shape, and rows typed then Return import that shape.
#[test]
fn the_net_shape_question_answers_the_keyboard() {
    let dir = temp_dir("net-keys");
    let csv = dir.join("net-4x9.csv");
    let lines: Vec<String> = (0..36)
        .map(|i| format!("{},{},{}", i % 9, i / 9, (i % 3) as f64 * 0.1))
        .collect();
    std::fs::write(&csv, lines.join("\n")).expect("write");
    let mut h = harness();
    let before = h.state().document().surfaces.net.clone();
    assert!(!h.state_mut().import_net_csv(&csv, None));
    h.run();
    h.key_press(Key::Escape);
    h.run();
    assert!(h.query_by_label("Shape of the control net").is_none());
    assert_eq!(h.state().document().surfaces.net, before);
    assert!(!h.state_mut().import_net_csv(&csv, None));
    h.run();
    h.key_press(Key::Enter);
    h.run();
    h.run();
    let net = &h.state().document().surfaces.net;
    assert_eq!((net.rows, net.cols), (4, 9));
    // Another shape typed into the rows field, entered with Return.
    assert!(!h.state_mut().import_net_csv(&csv, None));
    h.run();
    type_into_number(&mut h, "rows", "6");
    let net = &h.state().document().surfaces.net;
    assert_eq!((net.rows, net.cols), (6, 6));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn surface_export_obj_reads_back_with_unit_normals_and_no_degenerate_faces() {
    let dir = temp_dir("surface");
    for name in ["fig6-surface", "torus"] {
        let mut h = harness_with(StudioOptions {
            preset: Some(name.to_owned()),
            ..StudioOptions::default()
        });
        let obj = dir.join(format!("{name}.obj"));
        assert!(h.state_mut().export_surface(&obj, 1));
        let (models, _) = tobj::load_obj(
            &obj,
            &tobj::LoadOptions {
                single_index: true,
                triangulate: true,
                ignore_lines: false,
                ..Default::default()
            },
        )
        .expect("obj");
        assert_eq!(
            models.len(),
            2,
            "surface and control net are separate objects"
        );
        let result = h.state().surface_cache().result(1).expect("result");
        let (rows, cols) = result.grid().expect("grid");
        let net = &h.state().document().surfaces.net;
        let quads = |n: usize, closed: bool| if closed { n } else { n - 1 };
        let m = &models[0].mesh;
        assert_eq!(m.positions.len() / 3, rows * cols, "{name}");
        assert_eq!(m.normals.len() / 3, rows * cols, "{name}");
        assert_eq!(
            m.indices.len() / 3,
            2 * quads(rows, net.wrap_u) * quads(cols, net.wrap_v),
            "{name}: two triangles per quad"
        );
        for n in m.normals.chunks(3) {
            let len = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
            assert!((len - 1.0).abs() < 1e-4, "{name}: normal of length {len}");
        }
        let p = |i: u32| {
            let i = i as usize * 3;
            glam::DVec3::new(m.positions[i], m.positions[i + 1], m.positions[i + 2])
        };
        for t in m.indices.chunks(3) {
            let area = 0.5 * (p(t[1]) - p(t[0])).cross(p(t[2]) - p(t[0])).length();
            assert!(area > 0.0, "{name}: degenerate face {t:?}");
        }
        assert_eq!(models[1].mesh.positions.len() / 3, net.points.len());
    }

    // A net from CSV: the editor asks its rows, proposing the shape the points show (a
    // square count need not be a square net: 36 points sampled row by row as 4 × 9).
    let mut h = harness();
    for (rows, cols) in [(4, 4), (4, 9), (9, 4)] {
        let csv = dir.join(format!("net-{rows}x{cols}.csv"));
        let lines: Vec<String> = (0..rows * cols)
            .map(|i| format!("{},{},{}", i % cols, i / cols, (i % 3) as f64 * 0.1))
            .collect();
        std::fs::write(&csv, lines.join("\n")).expect("write");
        assert!(!h.state_mut().import_net_csv(&csv, None));
        h.run();
        assert!(h.query_by_label("Shape of the control net").is_some());
        assert!(
            h.query_by_label(&format!("× {cols} columns")).is_some(),
            "{rows}×{cols} proposed"
        );
        h.get_by_label("Import").click();
        h.run();
        let net = &h.state().document().surfaces.net;
        assert_eq!((net.rows, net.cols), (rows, cols));
    }
    // And an OBJ quad grid (the exported surface) as its grid.
    let obj = dir.join("torus.obj");
    assert!(h.state_mut().import_net_obj(&obj));
    h.run();
    let net = &h.state().document().surfaces.net;
    assert_eq!((net.rows, net.cols), (64, 96));
    assert!(
        net.wrap_u && net.wrap_v,
        "the torus comes back closed both ways"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// Two editors started while a dead editor's work waits: only one offers it, and when that
/// one has answered (here: Later), an editor started next offers it again. Both had offered
/// it, and two Recovers made two copies of the work that went their own ways.
#[test]
fn an_autosave_is_offered_by_one_editor_at_a_time() {
    let dir = temp_dir("autosave-claim");
    let autosaves = dir.join("state");
    std::fs::create_dir_all(&autosaves).expect("folder");
    let mut work = Document::example();
    work.schemes[0].params.nu = 3;
    let project =
        wlsub_studio::files::Project::new(work, wlsub_studio::document::Workspace::Curves);
    let orphan = autosaves.join("untitled-999999999.json");
    wlsub_studio::files::write_autosave(&orphan, &project, None).expect("autosave");
    let cfg = AppConfig {
        autosave_dir: Some(autosaves.clone()),
        offer_recovery: true,
        ..config()
    };
    let mut first = harness_with_config(cfg.clone());
    first.run();
    let mut second = harness_with_config(cfg.clone());
    second.run();
    assert!(first.state().recovery_offered());
    assert!(
        !second.state().recovery_offered(),
        "the second editor offered the work the first one offers"
    );
    drop(second);
    first.get_by_label("Later").click();
    first.run();
    assert!(!first.state().recovery_offered());
    assert!(orphan.exists(), "Later keeps the autosave");
    let mut third = harness_with_config(cfg);
    third.run();
    assert!(third.state().recovery_offered());
    drop((first, third));
    let _ = std::fs::remove_dir_all(&dir);
}

/// The recovery question from the keyboard alone: Return takes the choice that changes nothing
/// (Later), Tab steps to Recover, Escape leaves the discard question and then keeps the work
/// for later.
#[test]
fn the_recovery_question_answers_the_keyboard() {
    let dir = temp_dir("autosave-keys");
    let autosaves = dir.join("state");
    std::fs::create_dir_all(&autosaves).expect("folder");
    let mut work = Document::example();
    work.schemes[0].params.nu = 3;
    let project =
        wlsub_studio::files::Project::new(work.clone(), wlsub_studio::document::Workspace::Curves);
    let orphan = autosaves.join("untitled-999999998.json");
    let cfg = AppConfig {
        autosave_dir: Some(autosaves.clone()),
        offer_recovery: true,
        ..config()
    };
    // Return: Later.
    wlsub_studio::files::write_autosave(&orphan, &project, None).expect("autosave");
    let mut h = harness_with_config(cfg.clone());
    h.run();
    assert!(h.state().recovery_offered());
    h.key_press(egui::Key::Enter);
    h.run();
    h.run();
    assert!(!h.state().recovery_offered());
    assert!(orphan.exists(), "Later keeps the autosave");
    assert_ne!(h.state().document(), &work);
    drop(h);
    // Discard…, then Escape: back to the question; Escape again: Later.
    let mut h = harness_with_config(cfg.clone());
    h.run();
    h.get_by_label("Discard…").click();
    h.run();
    assert!(h.query_by_label("Discard it").is_some());
    h.key_press(egui::Key::Escape);
    h.run();
    assert!(h.query_by_label("Discard it").is_none() && h.state().recovery_offered());
    h.key_press(egui::Key::Escape);
    h.run();
    h.run();
    assert!(!h.state().recovery_offered());
    assert!(orphan.exists(), "Escape keeps the autosave");
    drop(h);
    // Shift+Tab from Later: Recover, and Return recovers the work.
    let mut h = harness_with_config(cfg);
    h.run();
    h.key_press_modifiers(egui::Modifiers::SHIFT, egui::Key::Tab);
    h.run();
    h.run();
    h.key_press(egui::Key::Enter);
    h.run();
    h.run();
    assert_eq!(h.state().document(), &work, "Return on Recover recovers");
    drop(h);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn autosave_is_written_and_offered_for_recovery() {
    let dir = temp_dir("autosave");
    let autosaves = dir.join("state");
    let cfg = AppConfig {
        autosave_dir: Some(autosaves.clone()),
        offer_recovery: true,
        ..config()
    };
    let cfg2 = cfg.clone();
    let mut h = harness_with_config(cfg);
    h.run();
    h.get_by_role_and_label(Role::SpinButton, "ν")
        .set_value_accesskit(2.0);
    h.run();
    let path = h.state().autosave_path().expect("autosaves").to_path_buf();
    assert!(!path.exists());
    // 30 s later (each step advances the clock by a quarter second) the work is autosaved.
    h.run_steps(130);
    let saved = wlsub_studio::files::read_autosave(&path).expect("autosave written");
    assert_eq!(saved.document.document.schemes[0].params.nu, 2);
    // As if the editor had been killed: the file stays and belongs to no running editor.
    let orphan = autosaves.join("untitled-0.json");
    std::fs::rename(&path, &orphan).expect("rename");
    drop(h);
    // And an older one of another dead editor (no process has a number this large), with
    // ν = 3.
    let mut older = saved.clone();
    older.saved_at -= 7200;
    older.document.document.schemes[0].params.nu = 3;
    let older_path = autosaves.join("untitled-999999999.json");
    std::fs::write(&older_path, serde_json::to_string(&older).expect("json")).expect("write");

    // The next start offers the newer first; "Recover" brings it back as unsaved work, written
    // at once to the new editor's own autosave before the old file goes.
    let mut h = harness_with_config(cfg2);
    h.run();
    assert!(h.state().recovery_offered());
    h.get_by_label("Recover").click();
    h.run();
    assert_eq!(h.state().document().schemes[0].params.nu, 2);
    assert!(h.state().editor().is_modified());
    let ours = h.state().autosave_path().expect("autosaves").to_path_buf();
    let written = wlsub_studio::files::read_autosave(&ours).expect("written at once");
    assert_eq!(written.document.document.schemes[0].params.nu, 2);
    assert!(!orphan.exists());
    // The older one is offered next; recovering it would replace the recovered work, so the
    // editor asks first: Cancel keeps both, Discard takes the older one.
    assert!(h.state().recovery_offered());
    h.get_by_label("Recover").click();
    h.run();
    h.get_by_label("Cancel").click();
    h.run();
    assert_eq!(h.state().document().schemes[0].params.nu, 2);
    assert!(h.state().recovery_offered() && older_path.exists());
    h.get_by_label("Recover").click();
    h.run();
    h.get_by_label("Discard").click();
    h.run();
    assert!(!h.state().recovery_offered());
    assert_eq!(h.state().document().schemes[0].params.nu, 3);
    assert!(h.state().editor().is_modified());
    assert!(!older_path.exists());
    let written = wlsub_studio::files::read_autosave(&ours).expect("written at once");
    assert_eq!(written.document.document.schemes[0].params.nu, 3);
    let _ = std::fs::remove_dir_all(&dir);
}

/// A project opened by a relative name is kept by its absolute one (in the autosave too): a
/// recovery started from another folder saves back to the file the work came from, not to a
/// file of the same relative name there.
#[test]
fn a_project_opened_by_a_relative_name_autosaves_its_absolute_path() {
    let dir = temp_dir("relative");
    let project = dir.join("rel.json");
    let saved = wlsub_studio::load_preset("default").expect("preset");
    wlsub_studio::files::save_project(&project, &saved).expect("save");
    // The same file named from the working folder (the crate's, in tests).
    let cwd = std::env::current_dir().expect("cwd");
    let up = "../".repeat(cwd.components().count().saturating_sub(1));
    let relative = PathBuf::from(format!(
        "{up}{}",
        project
            .strip_prefix("/")
            .expect("absolute temp dir")
            .display()
    ));
    assert!(relative.is_relative());
    assert_eq!(
        std::fs::canonicalize(&relative).expect("relative name"),
        std::fs::canonicalize(&project).expect("project")
    );
    let cfg = AppConfig {
        autosave_dir: Some(dir.join("state")),
        ..config()
    };
    let mut h = Harness::builder()
        .with_size(Vec2::new(1280.0, 800.0))
        .with_max_steps(40)
        .build_eframe(move |cc| {
            StudioApp::with_config(
                cc,
                StudioOptions {
                    project: Some(relative.clone()),
                    ..StudioOptions::default()
                },
                cfg,
            )
            .expect("app")
        });
    h.run();
    let path = h.state().project_path().expect("a project").to_path_buf();
    assert!(path.is_absolute(), "{}", path.display());
    assert_eq!(
        std::fs::canonicalize(&path).expect("path"),
        std::fs::canonicalize(&project).expect("project")
    );
    h.get_by_role_and_label(Role::SpinButton, "ν")
        .set_value_accesskit(2.0);
    h.run();
    h.run_steps(130);
    let autosave = h.state().autosave_path().expect("autosaves").to_path_buf();
    let written = wlsub_studio::files::read_autosave(&autosave).expect("autosave written");
    assert_eq!(written.project.as_deref(), Some(path.as_path()));
    drop(h);
    let _ = std::fs::remove_dir_all(&dir);
}

/// When the system asks the editor to end (a termination signal sets the flag), unsaved work
/// is autosaved at once, not after the interval, and the editor closes without asking; the
/// autosave stays for the next start.
#[test]
fn an_end_asked_by_the_system_autosaves_at_once() {
    let dir = temp_dir("terminate");
    let cfg = AppConfig {
        autosave_dir: Some(dir.join("state")),
        offer_recovery: true,
        ..config()
    };
    let mut h = harness_with_config(cfg);
    h.run();
    h.get_by_role_and_label(Role::SpinButton, "ν")
        .set_value_accesskit(2.0);
    h.run();
    let path = h.state().autosave_path().expect("autosaves").to_path_buf();
    assert!(!path.exists(), "not yet: the interval has not passed");
    h.state()
        .termination_flag()
        .store(true, std::sync::atomic::Ordering::Relaxed);
    h.run();
    assert!(h.state().is_closing());
    let saved = wlsub_studio::files::read_autosave(&path).expect("autosaved at once");
    assert_eq!(saved.document.document.schemes[0].params.nu, 2);
    drop(h);
    assert!(path.exists(), "kept for the next start");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn png_export_of_the_view_and_surface_snapshot() {
    let dir = temp_dir("png");
    let png = dir.join("view.png");
    let mut h = wgpu_harness(Some("fig2b-outliers"));
    settle(&mut h);
    let ctx = h.ctx.clone();
    h.state_mut().export_png(&ctx, &png);
    h.run();
    h.run();
    let image = image::open(&png).expect("png written").to_rgba8();
    let rect = h.state().view_rect(0).expect("view");
    assert_eq!(image.width(), rect.width().round() as u32);
    // The curves are drawn: some pixels carry the first scheme's blue.
    let blue = image.pixels().filter(|p| p[2] > 150 && p[0] < 90).count();
    assert!(blue > 200, "{blue} blue pixels");
    h.snapshot_options("fig3_outliers", &snapshot_options());

    h.get_by_label("Surfaces").click();
    settle(&mut h);
    h.snapshot_options("surfaces_default", &snapshot_options());

    // The surfaces' PNG is the picture only: the hint line under each view is left out (its
    // grey text shows as darker pixels in the views' bottom strip on screen, not in the PNG).
    let shot = dir.join("surfaces.png");
    h.state_mut().export_png(&ctx, &shot);
    h.run();
    h.run();
    let picture = image::open(&shot).expect("surfaces png").to_rgba8();
    let dark_in_strip = |img: &image::RgbaImage, x0: u32, y0: u32| {
        (y0..y0 + 20)
            .flat_map(|y| (x0..x0 + 300).map(move |x| (x, y)))
            .filter(|&(x, y)| img.get_pixel(x, y).0[..3].iter().all(|&c| c < 200))
            .count()
    };
    let (w, h_px) = (picture.width(), picture.height());
    assert!(w > 320 && h_px > 40);
    let on_screen = h.render().expect("render");
    let view = h.state().view3d_rect(0).expect("view");
    let screen_dark = dark_in_strip(&on_screen, view.min.x as u32 + 4, view.max.y as u32 - 24);
    assert!(
        screen_dark > 50,
        "the hint is on screen ({screen_dark} dark pixels)"
    );
    let png_dark = dark_in_strip(&picture, 4, h_px - 24);
    assert_eq!(png_dark, 0, "the hint is in the PNG");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn fig5_surface_snapshot_is_lit_and_visible() {
    let mut h = wgpu_harness(Some("fig5-surface"));
    settle(&mut h);
    assert!(h.state().gpu_adapter().is_some());
    let image = h.render().expect("render");
    // Both surfaces are drawn and shaded: pixels of the first scheme's blue and of the second's
    // red, in more than one brightness (lit, not flat).
    let rgb = |p: &image::Rgba<u8>| [p[0], p[1], p[2]].map(i32::from);
    let blue: Vec<i32> = image
        .pixels()
        .map(rgb)
        .filter(|p| p[2] > p[0] + 40 && p[2] > p[1] + 20)
        .map(|p| p[2])
        .collect();
    let red: Vec<i32> = image
        .pixels()
        .map(rgb)
        .filter(|p| p[0] > p[1] + 60 && p[0] > p[2] + 60)
        .map(|p| p[0])
        .collect();
    assert!(
        blue.len() > 5000 && red.len() > 5000,
        "{} blue, {} red",
        blue.len(),
        red.len()
    );
    let spread = |v: &[i32]| v.iter().max().unwrap_or(&0) - v.iter().min().unwrap_or(&0);
    assert!(spread(&blue) > 40 && spread(&red) > 40, "shading varies");
    h.snapshot_options("fig5_surface", &snapshot_options());
}

/// Drags in a wgpu harness, then checks that the partial uploads of the drag (the `dirty` ranges
/// built from the change logs) draw exactly what a full upload of the same data draws.
#[test]
fn partial_uploads_during_a_drag_draw_the_same_as_full_uploads() {
    use wlsub_studio::Command;
    let mut h = wgpu_harness(Some("fig6-surface"));
    settle(&mut h);
    let _ = h.render().expect("render");
    let cols = h.state().document().surfaces.net.cols;
    let locals = h.state().surface_cache().local_updates();
    for index in [3 * cols + 3, 0] {
        let from = h.state().net_vertex_to_screen(0, index).expect("on screen");
        drag(&mut h, from, from + Vec2::new(20.0, -30.0));
        let _ = h.render().expect("render");
    }
    assert!(h.state().surface_cache().local_updates() > locals + 4);
    let partial = h.render().expect("render");
    // Two level changes refine from scratch: new buffers, uploaded whole.
    let levels = h.state().document().surfaces.schemes[0].levels;
    for (scheme, l) in [(0, levels - 1), (0, levels), (1, levels - 1), (1, levels)] {
        let mut s = h.state().document().surfaces.schemes[scheme].clone();
        s.levels = l;
        assert!(
            h.state_mut()
                .apply(Command::SetSurfaceScheme { scheme, value: s })
        );
        h.run();
    }
    let full = h.render().expect("render");
    assert_eq!(partial.dimensions(), full.dimensions());
    // Only the views: the panel shows timings, which differ.
    let views = [
        h.state().view3d_rect(0).expect("view"),
        h.state().view3d_rect(1).expect("view"),
    ];
    let differ = differing_pixels(&partial, &full, &views);
    assert_eq!(
        differ, 0,
        "{differ} pixels differ between partial and full uploads"
    );

    // The same for a curve: drag a point of the closed polygon (its spans wrap at point 0).
    h.get_by_label("Curves").click();
    h.run();
    let _ = h.render().expect("render");
    let locals = h.state().cache().local_updates();
    for index in [0, 3] {
        let p = h.state().document().curves[0].points[index];
        let from = h.state().world_to_screen(0, p).expect("on screen");
        drag(&mut h, from, from + Vec2::new(25.0, 15.0));
        let _ = h.render().expect("render");
    }
    assert!(h.state().cache().local_updates() > locals + 4);
    let partial = h.render().expect("render");
    let levels = h.state().document().schemes[0].levels;
    for (scheme, l) in [(0, levels - 1), (0, levels), (1, levels - 1), (1, levels)] {
        assert!(
            h.state_mut()
                .apply(Command::SetLevels { scheme, levels: l })
        );
        h.run();
    }
    let full = h.render().expect("render");
    let views = [h.state().view_rect(0).expect("view")];
    let differ = differing_pixels(&partial, &full, &views);
    assert_eq!(
        differ, 0,
        "{differ} pixels differ between partial and full uploads"
    );
}

/// The pixels inside `rects` (logical points, one pixel per point) that differ.
fn differing_pixels(a: &image::RgbaImage, b: &image::RgbaImage, rects: &[egui::Rect]) -> usize {
    a.enumerate_pixels()
        .zip(b.pixels())
        .filter(|((x, y, pa), pb)| {
            let p = Pos2::new(*x as f32 + 0.5, *y as f32 + 0.5);
            rects.iter().any(|r| r.contains(p)) && pa != pb
        })
        .count()
}

/// Prints the update time after moving one vertex of a 32×32 net at 4 levels (two schemes, the
/// local path). Run in release:
/// `cargo test --release -p wlsub-studio --test studio -- --ignored --nocapture update_time`.
#[test]
#[ignore = "a measurement, not a check"]
fn surface_update_time_of_a_32x32_net_4_levels_2_schemes() {
    use wlsub_studio::surfaces::cache::SurfaceCache;
    for (label, preset) in [
        ("LS/WLS 3x3 total degree 1", "height-field"),
        ("LS/WLS 16-point (4x4) total degree 1", "fig5-surface"),
    ] {
        let mut doc = wlsub_studio::load_preset(preset).expect("preset").document;
        doc.surfaces.net = wlsub_studio::document::height_field(32, 32, 0.0, 1);
        for s in &mut doc.surfaces.schemes {
            s.levels = 4;
        }
        let mut cache = SurfaceCache::default();
        cache.update(&doc, false);
        let mut times = Vec::new();
        let mut full = Vec::new();
        for k in 0..40 {
            let v = 16 * 32 + 10 + (k % 8);
            doc.surfaces.net.points[v][2] += 0.01;
            let start = std::time::Instant::now();
            cache.update(&doc, true);
            times.push(start.elapsed().as_secs_f64() * 1e3);
            if k < 8 {
                let mut fresh = SurfaceCache::default();
                let start = std::time::Instant::now();
                fresh.update(&doc, false);
                full.push(start.elapsed().as_secs_f64() * 1e3);
            }
        }
        times.sort_by(f64::total_cmp);
        full.sort_by(f64::total_cmp);
        let (rows, cols) = cache.result(0).and_then(|r| r.grid()).expect("grid");
        println!(
            "surface update, 32x32 net, 4 levels, 2 schemes, {label} ({rows}x{cols} each): \
             local median {:.3} ms (max {:.3} ms); full refinement median {:.3} ms",
            times[times.len() / 2],
            times[times.len() - 1],
            full[full.len() / 2]
        );
        assert_eq!(cache.local_updates(), 80);
    }
}

#[test]
fn noisy_data_panel_shows_errors_and_regenerates() {
    let mut h = Harness::builder()
        .with_size(Vec2::new(1280.0, 900.0))
        .with_theme(egui::Theme::Light)
        .with_max_steps(40)
        .wgpu()
        .build_eframe(|cc| {
            StudioApp::with_config(
                cc,
                StudioOptions {
                    preset: Some("fig2a-noisy".to_owned()),
                    ..StudioOptions::default()
                },
                config(),
            )
            .expect("app")
        });
    settle(&mut h);
    h.get_by_label("Rules").click();
    h.run();
    h.get_by_label("Noisy data").click();
    settle(&mut h);
    let e0 = h.state().cache().error_of(0, 0).expect("LS error");
    let e1 = h.state().cache().error_of(0, 1).expect("WLS error");
    assert!(e0.rmse > 0.0 && e1.rmse > 0.0 && e0.rmse.is_finite() && e1.rmse.is_finite());
    assert!(
        h.query_by_label_contains(&format!("{:.5}", e0.rmse))
            .is_some()
    );
    h.snapshot_options("fig2_noisy_data_panel", &snapshot_options());
    // A larger σ and a new draw change the data; one click is one undo step.
    h.get_by_role_and_label(Role::SpinButton, "noise σ")
        .set_value_accesskit(0.3);
    h.run();
    let before = h.state().document().curves[0].points.clone();
    h.get_by_label("Generate samples").scroll_to_me();
    h.run();
    h.get_by_label("Generate samples").click();
    h.run();
    assert_ne!(h.state().document().curves[0].points, before);
    h.key_press_modifiers(Modifiers::COMMAND, Key::Z);
    h.run();
    assert_eq!(h.state().document().curves[0].points, before);
}

/// A still 3D view is drawn once: hovering over the panels, clicking a tab back and forth and
/// idle frames composite the image the views already drew, and an orbit or a moved vertex
/// draws new ones (a 320 000-triangle mesh costs lavapipe 170 ms an image).
#[test]
fn still_surface_views_keep_their_images_until_something_changes() {
    let mut h = wgpu_harness(Some("fig5-surface"));
    settle(&mut h);
    h.render().expect("render");
    let first = h.state().surface_images_drawn();
    assert_eq!(first.len(), 2, "two 3D views drew: {first:?}");
    assert!(first.iter().all(|&(_, n)| n >= 1), "{first:?}");
    // Frames that change nothing in the views.
    let panel = h.get_by_label("Surfaces").rect().center();
    for k in 0..4 {
        h.event(Event::PointerMoved(panel + Vec2::new(3.0 * k as f32, 0.0)));
        h.run();
        h.render().expect("render");
    }
    assert_eq!(
        h.state().surface_images_drawn(),
        first,
        "idle frames drew again"
    );
    // An orbit of the linked cameras draws both views again.
    let rect = h.state().view3d_rect(0).expect("view");
    let from = rect.center() + Vec2::new(0.0, rect.height() * 0.35);
    drag(&mut h, from, from + Vec2::new(40.0, 0.0));
    h.render().expect("render");
    let orbited = h.state().surface_images_drawn();
    for (before, after) in first.iter().zip(&orbited) {
        assert!(after.1 > before.1, "orbit: {first:?} → {orbited:?}");
    }
    // A moved vertex draws again; then still frames keep the image.
    h.state_mut().apply(wlsub_studio::Command::MoveNetPoints {
        indices: vec![5],
        delta: [0.0, 0.0, 0.2],
    });
    h.run();
    h.render().expect("render");
    let moved = h.state().surface_images_drawn();
    for (before, after) in orbited.iter().zip(&moved) {
        assert!(after.1 > before.1, "move: {orbited:?} → {moved:?}");
    }
    h.run();
    h.render().expect("render");
    assert_eq!(h.state().surface_images_drawn(), moved);
}

/// The editor drawn by wgpu (lavapipe), light theme, 1280×800, on `preset` (the example
/// without one).
fn wgpu_harness(preset: Option<&str>) -> Harness<'static, StudioApp> {
    let options = StudioOptions {
        preset: preset.map(str::to_owned),
        ..StudioOptions::default()
    };
    Harness::builder()
        .with_size(Vec2::new(1280.0, 800.0))
        .with_theme(egui::Theme::Light)
        .with_max_steps(40)
        .wgpu()
        .build_eframe(move |cc| StudioApp::with_config(cc, options, config()).expect("app"))
}

/// The dialog that asks for a CSV net's shape is modal: Ctrl+A and Delete do not reach the
/// curves behind it (they deleted every point of the active curve), nor F the view.
#[test]
fn the_net_shape_dialog_keeps_shortcuts_from_the_views_behind_it() {
    let dir = temp_dir("net-shape-modal");
    let csv = dir.join("thirty.csv");
    let rows: Vec<String> = (0..30)
        .map(|i| format!("{},{},{}", i % 5, i / 5, (i % 3) as f64 * 0.1))
        .collect();
    std::fs::write(&csv, rows.join("\n")).expect("write");
    let mut h = harness();
    h.run();
    let before = h.state().document().curves.clone();
    let revision = h.state().editor().revision();
    // The editor asks for the rows.
    assert!(!h.state_mut().import_net_csv(&csv, None));
    h.run();
    assert!(h.query_by_label("Shape of the control net").is_some());
    h.key_press_modifiers(Modifiers::COMMAND, Key::A);
    h.run();
    h.key_press(Key::Delete);
    h.run();
    h.key_press(Key::F);
    h.run();
    assert_eq!(h.state().document().curves, before);
    assert_eq!(h.state().editor().revision(), revision);
    assert!(h.query_by_label("Shape of the control net").is_some());
    // A typed 0, 1.5 or text is refused with its reason (0 became 1 row, NaN all of them).
    for (text, reason) in [
        ("0", "Not taken: the rows must be at least 1, got 0"),
        ("1.5", "Not taken: the rows must be a whole number, got 1.5"),
        (
            "NaN",
            "Not taken: the rows must be a finite number, got NaN",
        ),
    ] {
        common::type_into_number(&mut h, "rows", text);
        assert!(h.query_by_label(reason).is_some(), "{text}");
        assert!(h.query_by_label("Shape of the control net").is_some());
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// Work recovered for a project file that someone changed after the work was done: the
/// recovery says so, and the first save asks before it replaces their version (it replaced it
/// in silence), as a save does in editing.
#[test]
fn a_recovery_over_a_file_changed_since_asks_before_saving_over_it() {
    let dir = temp_dir("recovery-changed");
    let autosaves = dir.join("state");
    std::fs::create_dir_all(&autosaves).expect("state");
    let project = dir.join("shared.json");
    let mut ours = wlsub_studio::load_preset("default").expect("preset");
    wlsub_studio::files::save_project(&project, &ours).expect("save");
    let stamp = std::fs::metadata(&project).expect("meta");
    let stamp = (stamp.modified().ok(), stamp.len());
    // The crashed editor's work: ν = 2, autosaved with the file's stamp as it knew it.
    ours.document.schemes[0].params.nu = 2;
    let orphan = autosaves.join("shared-999999998.json");
    wlsub_studio::files::write_autosave_stamped(&orphan, &ours, Some(&project), Some(stamp))
        .expect("autosave");
    // Then a colleague saves their version (ν = 3), longer than ours.
    let mut theirs = wlsub_studio::load_preset("default").expect("preset");
    theirs.document.schemes[0].params.nu = 3;
    theirs.document.schemes[0].name = "theirs, saved after the crash".to_owned();
    wlsub_studio::files::save_project(&project, &theirs).expect("theirs");
    let theirs_bytes = std::fs::read(&project).expect("read");

    let cfg = AppConfig {
        autosave_dir: Some(autosaves.clone()),
        offer_recovery: true,
        ..config()
    };
    let mut h = harness_with_config(cfg);
    h.run();
    assert!(h.state().recovery_offered());
    h.get_by_label("Recover").click();
    h.run();
    assert_eq!(h.state().document().schemes[0].params.nu, 2);
    assert!(
        h.state()
            .status()
            .is_some_and(|(s, _)| s.contains("changed on disk after that work was done")),
        "{:?}",
        h.state().status()
    );
    // The save is refused and asks; their file is untouched.
    assert!(!h.state_mut().save_to(&project));
    h.run();
    assert!(h.state().asking_about_a_changed_file());
    assert_eq!(std::fs::read(&project).expect("read"), theirs_bytes);
    // "Overwrite" overwrites, as asked.
    h.get_by_label("Overwrite").click();
    h.run();
    let saved = wlsub_studio::files::open_project(&project).expect("open");
    assert_eq!(saved.document.schemes[0].params.nu, 2);
    let _ = std::fs::remove_dir_all(&dir);
}

/// The recovery offer says what the work holds and which of several it is, can be put off
/// (the autosave stays for the next start), and asks before it discards one for good.
#[test]
fn a_recovery_can_wait_and_is_discarded_only_when_confirmed() {
    let dir = temp_dir("recovery-later");
    let autosaves = dir.join("state");
    std::fs::create_dir_all(&autosaves).expect("state");
    let project = wlsub_studio::load_preset("default").expect("preset");
    let points: usize = project.document.curves.iter().map(|c| c.points.len()).sum();
    let orphans = [
        autosaves.join("untitled-999999996.json"),
        autosaves.join("untitled-999999997.json"),
    ];
    for o in &orphans {
        wlsub_studio::files::write_autosave(o, &project, None).expect("autosave");
    }
    let cfg = AppConfig {
        autosave_dir: Some(autosaves.clone()),
        offer_recovery: true,
        ..config()
    };
    let mut h = harness_with_config(cfg.clone());
    h.run();
    assert!(h.query_by_label("Recover unsaved work? (1 of 2)").is_some());
    assert!(
        h.query_by_label_contains(&format!("It holds 1 curve ({points} points)"))
            .is_some()
    );
    // Later, twice: nothing is offered any more, and both files stay.
    h.get_by_label("Later").click();
    h.run();
    assert!(h.query_by_label("Recover unsaved work?").is_some());
    h.get_by_label("Later").click();
    h.run();
    assert!(!h.state().recovery_offered());
    assert!(orphans.iter().all(|o| o.exists()));
    drop(h);
    // The next start offers them again; Discard asks, Back keeps the offer, Discard it goes.
    let mut h = harness_with_config(cfg);
    h.run();
    assert!(h.state().recovery_offered());
    h.get_by_label("Discard…").click();
    h.run();
    assert!(orphans.iter().all(|o| o.exists()));
    h.get_by_label("Back").click();
    h.run();
    h.get_by_label("Discard…").click();
    h.run();
    h.get_by_label("Discard it").click();
    h.run();
    assert_eq!(orphans.iter().filter(|o| o.exists()).count(), 1);
    assert!(h.query_by_label("Recover unsaved work?").is_some());
    let _ = std::fs::remove_dir_all(&dir);
}

/// The Rules section says when a curve's robust fits fell back, with the counts a refinement
/// from scratch records (`wlsub refine` warns of the same), and counts again after a move.
#[test]
fn robust_fits_that_fell_back_are_warned_of_in_the_rules() {
    use wlsub_core::samples::{Noise, TestCurve, add_noise};
    let dir = temp_dir("robust-fallbacks");
    let noise = Noise {
        sigma: 0.05,
        outlier_fraction: 0.1,
        outlier_size: 2.0,
        seed: 1,
    };
    let mut points = add_noise(&TestCurve::SineMix.sample(41), &noise, true);
    let params = wlsub_core::SchemeParams {
        robust: wlsub_core::Robust::Bisquare,
        ..wlsub_core::SchemeParams::default()
            .with_nu(4)
            .with_degree(7)
    };
    let mut doc = Document::example();
    doc.curves.truncate(1);
    doc.curves[0].points = points.clone();
    doc.curves[0].closed = false;
    doc.schemes.truncate(1);
    doc.schemes[0].params = params.clone();
    doc.schemes[0].levels = 5;
    let path = dir.join("robust.json");
    let project = wlsub_studio::files::Project::new(doc, wlsub_studio::document::Workspace::Curves);
    wlsub_studio::files::save_project(&path, &project).expect("save");
    let fresh = |points: &[[f64; 2]]| {
        let scheme = Scheme::new(params.clone()).expect("scheme");
        let opts = wlsub_core::RefineOptions::default().with_levels(5);
        wlsub_core::local::CurveRefinement::new(&scheme, points, &opts).expect("refine");
        let (windows, fallbacks) = scheme.robust_stats().take();
        assert!(fallbacks > 0, "{fallbacks} of {windows}");
        format!("the robust fit fell back in {fallbacks} of {windows} windows")
    };
    let mut h = harness_with(StudioOptions {
        project: Some(path),
        ..StudioOptions::default()
    });
    settle(&mut h);
    let want = fresh(&points);
    assert!(h.query_by_label_contains(&want).is_some(), "no \"{want}\"");
    // A typed move goes through the local path; the counts follow the moved curve.
    points[20][1] = 3.0;
    h.state_mut().apply(wlsub_studio::Command::SetPoint {
        curve: 0,
        index: 20,
        position: points[20],
    });
    settle(&mut h);
    assert_eq!(h.state().document().curves[0].points, points);
    let moved = fresh(&points);
    assert_ne!(want, moved, "the move changes what falls back");
    assert!(
        h.query_by_label_contains(&moved).is_some(),
        "no \"{moved}\""
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// The Analysis section ends with the numbers `wlsub analyze` prints: where the first,
/// quick search is cut short, a second one in the background tightens the Hölder bounds as the
/// command line does (the panel showed [2.723, 2.737] where it gives [2.7355, 2.7370]).
#[test]
fn the_analysis_section_ends_with_the_command_lines_numbers() {
    let mut h = harness_with(StudioOptions {
        preset: Some("fig2a-noisy".to_owned()),
        ..StudioOptions::default()
    });
    let params = h.state().document().schemes[0].params.clone();
    let rules = wlsub_core::curve_rules(&params, 0).expect("rules");
    let want = wlsub_core::scheme_analysis::analyze_rules(
        &rules,
        &wlsub_core::analysis::AnalysisOptions::default(),
    )
    .expect("analysis");
    assert!(!want.budget_exhausted);
    let start = std::time::Instant::now();
    while h.state().analysis_pending() && start.elapsed() < std::time::Duration::from_secs(60) {
        std::thread::sleep(std::time::Duration::from_millis(50));
        h.run();
    }
    h.run();
    assert!(!h.state().analysis_pending());
    for line in wlsub_studio::widgets::analysis_lines(&want) {
        assert!(
            h.query_by_label(&line).is_some(),
            "the panel does not say {line:?}"
        );
    }
    assert!(h.query_by_label_contains("time budget reached").is_none());
}

/// A non-stationary scheme's analysis leads with its stationary limit, the smoothness of the
/// curve drawn (C² for the cosine scheme, as `wlsub analyze` says), before the rules of its
/// first level taken alone (C¹).
#[test]
fn a_non_stationary_analysis_leads_with_its_limit() {
    let mut h = harness_with(StudioOptions {
        preset: Some("fig3-nonstationary".to_owned()),
        ..StudioOptions::default()
    });
    let params = h.state().document().schemes[0].params.clone();
    assert!(params.is_non_stationary());
    let want = wlsub_core::scheme_analysis::analyze_scheme(&params, None).expect("analysis");
    assert!(want.stationary_limit);
    let start = std::time::Instant::now();
    while h.state().analysis_pending() && start.elapsed() < std::time::Duration::from_secs(60) {
        std::thread::sleep(std::time::Duration::from_millis(50));
        h.run();
    }
    h.run();
    let heading = h
        .get_by_label("The limit curve (the stationary limit the levels approach):")
        .rect();
    let first_level = h
        .get_by_label("The rules of level k₀ = 0 alone, as a stationary scheme:")
        .rect();
    assert!(heading.top() < first_level.top());
    for line in wlsub_studio::widgets::analysis_lines(&want.report) {
        let at = h
            .get_all_by_label(&line)
            .map(|n| n.rect().top())
            .fold(f32::MAX, f32::min);
        assert!(
            at < first_level.top(),
            "{line:?} is not under the limit's heading"
        );
    }
}
