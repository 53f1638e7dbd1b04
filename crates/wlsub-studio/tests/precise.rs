//! Curve design tools as a user meets them: the curvature comb and plot, typed coordinates,
//! snapping to the grid, SVG import and the end condition of open curves.

mod common;

use egui::accesskit::Role;
use egui::{Key, Modifiers, Vec2};
use egui_kittest::Harness;
use egui_kittest::kittest::Queryable;
use wlsub_core::curvature::relative_variation;
use wlsub_core::{Basis, Ends};
use wlsub_studio::curves::curvature::comb_teeth;
use wlsub_studio::curves::view::grid_step;
use wlsub_studio::{StudioApp, StudioOptions};

use common::{
    click_at, drag, drag_holding, harness, harness_with, temp_dir, type_and_enter, type_into_number,
};

/// Opens the panel's "View" section (the menu bar has a "View" too).
fn open_view_section(h: &mut Harness<'_, StudioApp>) {
    let n = h.get_all_by_label("View").count();
    for i in (0..n).rev() {
        if let Some(node) = h.get_all_by_label("View").nth(i) {
            node.scroll_to_me();
        }
        h.run();
        if let Some(node) = h.get_all_by_label("View").nth(i) {
            node.click();
        }
        h.run();
        if h.query_by_label("snap to grid").is_some() {
            return;
        }
        h.key_press(Key::Escape);
        h.run();
    }
    panic!("no View section with the snap toggle");
}

fn check(h: &mut Harness<'_, StudioApp>, label: &str) {
    h.get_by_role_and_label(Role::CheckBox, label)
        .scroll_to_me();
    h.run();
    h.get_by_role_and_label(Role::CheckBox, label).click();
    h.run();
}

/// Whether every world point of `probes` has a pixel of `color` within 2 pixels on screen.
fn comb_drawn_at(h: &mut Harness<'_, StudioApp>, probes: &[[f64; 2]], color: [u8; 4]) -> bool {
    h.run();
    let image = h.render().expect("render");
    let ppp = h.ctx.pixels_per_point();
    probes.iter().all(|&p| {
        let Some(at) = h.state().world_to_screen(0, p) else {
            return false;
        };
        let (cx, cy) = ((at.x * ppp) as i64, (at.y * ppp) as i64);
        (-2..=2).any(|dy| {
            (-2..=2).any(|dx| {
                let (x, y) = (cx + dx, cy + dy);
                x >= 0 && y >= 0 && (x as u32) < image.width() && (y as u32) < image.height() && {
                    let q = image.get_pixel(x as u32, y as u32).0;
                    (0..3).all(|k| (i32::from(q[k]) - i32::from(color[k])).abs() < 60)
                }
            })
        })
    })
}

fn tooth_lengths(teeth: &[[[f64; 2]; 2]]) -> Vec<f64> {
    teeth
        .iter()
        .map(|[p, t]| (t[0] - p[0]).hypot(t[1] - p[1]))
        .collect()
}

#[test]
fn the_conics_comb_is_flat_for_the_trig_scheme_only_and_is_drawn_with_a_plot() {
    let mut h = harness_with(StudioOptions {
        preset: Some("conics".to_owned()),
        ..StudioOptions::default()
    });
    // The preset opens with the comb and the plot, the panel's View section open.
    let doc = h.state().document().clone();
    assert!(doc.view.curvature_comb && doc.view.curvature_plot);
    let plot = "Curvature against arc length (active curve)";
    assert!(h.query_by_label(plot).is_some());
    // The check boxes turn them off and on (undoable view options).
    check(&mut h, "curvature plot");
    assert!(h.query_by_label(plot).is_none());
    check(&mut h, "curvature comb");
    assert!(!h.state().document().view.curvature_comb);
    h.key_press_modifiers(Modifiers::COMMAND, Key::Z);
    h.key_press_modifiers(Modifiers::COMMAND, Key::Z);
    h.run();
    let view = &h.state().document().view;
    assert!(view.curvature_comb && view.curvature_plot);
    // The trig scheme's comb outline is drawn a tooth (scale / R) outside its circle.
    let red = doc
        .schemes
        .iter()
        .find(|s| matches!(s.params.basis, Basis::TrigAuto))
        .map(|s| s.color)
        .expect("trig scheme");
    let r = 1.0 + doc.view.comb_scale;
    let probes: Vec<[f64; 2]> = [0.3f64, 1.9, 3.5, 5.1]
        .iter()
        .map(|t| [r * t.cos(), r * t.sin()])
        .collect();
    assert!(
        comb_drawn_at(&mut h, &probes, red),
        "no comb outline at radius {r}"
    );
    check(&mut h, "curvature comb");
    assert!(
        !comb_drawn_at(&mut h, &probes, red),
        "the comb is still drawn"
    );
    h.key_press_modifiers(Modifiers::COMMAND, Key::Z);
    h.run();
    let mut flat = 0;
    for (si, s) in doc.schemes.iter().enumerate() {
        let teeth = comb_teeth(h.state().cache(), 0, si, doc.view.comb_scale).expect("comb");
        let lengths = tooth_lengths(&teeth);
        let trig = matches!(s.params.basis, Basis::Trig { .. } | Basis::TrigAuto);
        let variation = relative_variation(&lengths);
        if trig {
            // The circle is reproduced: every tooth is scale / R long.
            assert!(variation < 1e-6, "{}: {variation}", s.name);
            flat += 1;
        } else {
            assert!(variation > 0.01, "{}: {variation}", s.name);
        }
    }
    assert_eq!(flat, 1, "the preset has one trig scheme");
    // The comb is on screen: the scale slider makes the teeth longer.
    let before = comb_teeth(h.state().cache(), 0, 0, doc.view.comb_scale).expect("comb");
    let mut view = doc.view.clone();
    view.comb_scale *= 4.0;
    assert!(
        h.state_mut()
            .apply(wlsub_studio::document::Command::SetView(view))
    );
    h.run();
    let scale = h.state().document().view.comb_scale;
    let after = comb_teeth(h.state().cache(), 0, 0, scale).expect("comb");
    let ratio = tooth_lengths(&after)[0] / tooth_lengths(&before)[0];
    assert!((ratio - 4.0).abs() < 1e-9, "{ratio}");
}

#[test]
fn typed_coordinates_move_the_selected_point_in_one_undo_step() {
    let at_after = |h: &Harness<'_, StudioApp>, i: usize| {
        let p = h.state().document().curves[0].points[i];
        h.state().world_to_screen(0, p).expect("on screen")
    };
    let mut h = harness();
    let p = h.state().document().curves[0].points[2];
    let at = h.state().world_to_screen(0, p).expect("on screen");
    click_at(&mut h, at);
    assert_eq!(h.state().selection().points.len(), 1);
    let field = h.get_by_role_and_label(Role::TextInput, "x");
    field.focus();
    h.run();
    h.key_press_modifiers(Modifiers::COMMAND, Key::A);
    h.get_by_role_and_label(Role::TextInput, "x")
        .type_text("1.25");
    h.run();
    h.key_press(Key::Enter);
    h.run();
    h.run();
    assert_eq!(h.state().document().curves[0].points[2], [1.25, p[1]]);
    // Escape drops what is typed and leaves the field; the point stays selected (it was
    // deselected too, as Escape outside a field does).
    h.get_by_role_and_label(Role::TextInput, "x").focus();
    h.run();
    h.key_press_modifiers(Modifiers::COMMAND, Key::A);
    h.get_by_role_and_label(Role::TextInput, "x").type_text("7");
    h.run();
    h.key_press(Key::Escape);
    h.run();
    h.run();
    assert_eq!(h.state().document().curves[0].points[2], [1.25, p[1]]);
    assert_eq!(
        h.state().selection().points.len(),
        1,
        "Escape deselected the point"
    );
    // Escape outside a field clears the selection, as before.
    h.key_press(Key::Escape);
    h.run();
    assert!(h.state().selection().points.is_empty());
    let again = at_after(&h, 2);
    click_at(&mut h, again);
    assert_eq!(h.state().selection().points.len(), 1);
    // Not a number: refused with the reason, the point stays.
    let field = h.get_by_role_and_label(Role::TextInput, "y");
    field.focus();
    h.run();
    h.key_press_modifiers(Modifiers::COMMAND, Key::A);
    h.get_by_role_and_label(Role::TextInput, "y")
        .type_text("abc");
    h.run();
    h.key_press(Key::Enter);
    h.run();
    assert_eq!(h.state().document().curves[0].points[2], [1.25, p[1]]);
    assert!(
        h.query_by_label_contains("y: 'abc' is not a number")
            .is_some()
    );
    // A number past the editor's range: refused beside the fields, not under the scheme's
    // settings, and only once.
    let field = h.get_by_role_and_label(Role::TextInput, "y");
    field.focus();
    h.run();
    h.key_press_modifiers(Modifiers::COMMAND, Key::A);
    h.get_by_role_and_label(Role::TextInput, "y")
        .type_text("1e308");
    h.run();
    h.key_press(Key::Enter);
    h.run();
    assert_eq!(h.state().document().curves[0].points[2], [1.25, p[1]]);
    assert_eq!(
        h.query_all_by_label_contains("coordinates must be finite numbers within ±1e15")
            .count(),
        1
    );
    assert!(
        h.query_by_label_contains("y: '1e308': coordinates must be")
            .is_some()
    );
    assert!(
        h.query_by_label_contains("y: 'abc' is not a number")
            .is_none()
    );
    h.key_press_modifiers(Modifiers::COMMAND, Key::Z);
    h.run();
    assert_eq!(h.state().document().curves[0].points[2], p);
}

/// The grid step the view shows (and snaps to) at its current zoom.
fn shown_grid_step(h: &Harness<'_, StudioApp>) -> f64 {
    let a = h.state().world_to_screen(0, [0.0, 0.0]).expect("on screen");
    let b = h.state().world_to_screen(0, [1.0, 0.0]).expect("on screen");
    grid_step(f64::from(b.x - a.x))
}

fn on_grid(p: [f64; 2], step: f64) -> bool {
    p.iter()
        .all(|c| ((c / step) - (c / step).round()).abs() < 1e-9)
}

#[test]
fn dragging_with_ctrl_or_the_toggle_snaps_to_the_grid() {
    let mut h = harness();
    let step = shown_grid_step(&h);
    let p = h.state().document().curves[0].points[1];
    let from = h.state().world_to_screen(0, p).expect("on screen");
    let to = from + Vec2::new(37.0, -23.0);
    drag(&mut h, from, to);
    let free = h.state().document().curves[0].points[1];
    assert!(!on_grid(free, step), "{free:?} {step}");
    h.key_press_modifiers(Modifiers::COMMAND, Key::Z);
    h.run();

    drag_holding(&mut h, from, to, Modifiers::CTRL);
    let snapped = h.state().document().curves[0].points[1];
    assert!(on_grid(snapped, step), "{snapped:?} {step}");
    // Within half a step of where the pointer left it.
    assert!((snapped[0] - free[0]).abs() <= step / 2.0 + 1e-9);
    assert!((snapped[1] - free[1]).abs() <= step / 2.0 + 1e-9);
    // The other points did not move onto the grid, only along.
    h.key_press_modifiers(Modifiers::COMMAND, Key::Z);
    h.run();

    open_view_section(&mut h);
    check(&mut h, "snap to grid");
    assert!(h.state().document().view.snap_to_grid);
    let p = h.state().document().curves[0].points[4];
    let from = h.state().world_to_screen(0, p).expect("on screen");
    drag(&mut h, from, from + Vec2::new(-41.0, 19.0));
    let moved = h.state().document().curves[0].points[4];
    assert!(on_grid(moved, step) && moved != p, "{moved:?} {step}");
}

fn import_svg_through_the_menu(h: &mut Harness<'_, StudioApp>, file: &std::path::Path) {
    h.get_by_label("File").click();
    h.run();
    h.get_by_label("Import SVG path…").click();
    h.run();
    assert!(h.state().file_dialog_open());
    let field = h.get_by_role_and_label(Role::TextInput, "File name");
    field.focus();
    h.run();
    h.key_press_modifiers(Modifiers::COMMAND, Key::A);
    h.get_by_role_and_label(Role::TextInput, "File name")
        .type_text(&file.display().to_string());
    h.run();
    h.get_by_role_and_label(Role::Button, "Open").click();
    h.run();
    h.run();
}

#[test]
fn an_svg_path_becomes_the_control_polygon_and_a_bad_one_says_why() {
    let dir = temp_dir("svg-import");
    let file = dir.join("shape.svg");
    std::fs::write(
        &file,
        r#"<svg xmlns="http://www.w3.org/2000/svg"><path d="m 10,10 h 20 c 5,0 10,5 10,10 q 0,10 -10,10 V 40 L 10,40 z"/></svg>"#,
    )
    .expect("write");
    let mut h = harness();
    import_svg_through_the_menu(&mut h, &file);
    let c = &h.state().document().curves[0];
    // SVG's y runs down; the editor's up.
    let expect = vec![
        [10.0, -10.0],
        [30.0, -10.0],
        [35.0, -10.0],
        [40.0, -15.0],
        [40.0, -20.0],
        [40.0, -30.0],
        [30.0, -30.0],
        [30.0, -40.0],
        [10.0, -40.0],
    ];
    assert_eq!(c.points, expect);
    assert!(c.closed);
    let status = h.state().status().map(|(t, e)| (t.to_owned(), e));
    assert!(
        status
            .as_ref()
            .is_some_and(|(t, e)| t.starts_with("Imported 9 control points") && !e),
        "{status:?}"
    );
    // One undo step brings the old polygon back.
    h.key_press_modifiers(Modifiers::COMMAND, Key::Z);
    h.run();
    assert_eq!(h.state().document().curves[0].points.len(), 8);

    let bad = dir.join("two.svg");
    std::fs::write(&bad, "M 0 0 L 1 1 M 5 5 L 6 6").expect("write");
    import_svg_through_the_menu(&mut h, &bad);
    let (text, error) = h
        .state()
        .status()
        .map(|(t, e)| (t.to_owned(), e))
        .expect("status");
    assert!(
        error && text.contains("more than one subpath") && !text.contains('\n'),
        "{text}"
    );
    assert_eq!(h.state().document().curves[0].points.len(), 8);

    // A circle (as Inkscape draws one) is four quarter arcs: 12 control points on and about
    // it, closed, y up.
    let circle = dir.join("circle.svg");
    std::fs::write(
        &circle,
        r#"<svg xmlns="http://www.w3.org/2000/svg"><circle cx="10" cy="20" r="5"/><defs><rect width="1" height="1"/></defs><ellipse rx="2" ry="1"/><line x2="3" y2="4"/></svg>"#,
    )
    .expect("write");
    // The dialog stays open after a file it could not import, for another choice.
    assert!(h.state().file_dialog_open());
    h.get_by_role_and_label(Role::Button, "Cancel").click();
    h.run();
    import_svg_through_the_menu(&mut h, &circle);
    let c = &h.state().document().curves[0];
    assert_eq!(c.points.len(), 12);
    assert!(c.closed);
    assert_eq!(c.points[0], [15.0, -20.0]);
    assert_eq!(c.points[3], [10.0, -25.0]);
    // The shapes it did not read are named: the ellipse and the line (not the rect in <defs>).
    let status = h
        .state()
        .status()
        .map(|(t, _)| t.to_owned())
        .unwrap_or_default();
    assert!(status.ends_with(", the first of its 3 shapes"), "{status}");
}

#[test]
fn an_open_curve_offers_the_end_condition_and_interpolate_reaches_the_end_points() {
    let mut h = harness_with(StudioOptions {
        preset: Some("fig1-noise-free".to_owned()),
        ..StudioOptions::default()
    });
    let first = h.state().document().curves[0].points[0];
    let finest = |h: &Harness<'_, StudioApp>| {
        h.state()
            .cache()
            .refined(0, 0)
            .expect("refined")
            .finest()
            .expect("finest")
            .to_vec()
    };
    assert_ne!(finest(&h)[0], first);
    h.get_by_label("ends").click();
    h.run();
    h.get_by_label("interpolate").click();
    h.run();
    h.run();
    assert_eq!(
        h.state().document().schemes[0].params.ends,
        Ends::Interpolate
    );
    let refined = finest(&h);
    let last = *h.state().document().curves[0]
        .points
        .last()
        .expect("points");
    assert_eq!((refined[0], refined[refined.len() - 1]), (first, last));
}

/// A coordinate typed but not entered (the field still has the focus) is not dropped: Ctrl+S
/// saves it, and Ctrl+Q then quits without asking only because it was saved; typed and not
/// saved, Ctrl+Q asks about it.
#[test]
fn typed_coordinates_are_saved_and_asked_about_before_quitting() {
    let dir = temp_dir("typed-save");
    let mut h = harness();
    let path = dir.join("typed.json");
    assert!(h.state_mut().save_to(&path));
    let p = h.state().document().curves[0].points[2];
    let at = h.state().world_to_screen(0, p).expect("on screen");
    click_at(&mut h, at);
    let type_x = |h: &mut Harness<'_, StudioApp>, text: &str| {
        h.get_by_role_and_label(Role::TextInput, "x").focus();
        h.run();
        h.key_press_modifiers(Modifiers::COMMAND, Key::A);
        h.get_by_role_and_label(Role::TextInput, "x")
            .type_text(text);
        h.run();
    };
    type_x(&mut h, "1.5");
    assert_eq!(
        h.state().document().curves[0].points[2],
        p,
        "not entered yet"
    );
    h.key_press_modifiers(Modifiers::COMMAND, Key::S);
    h.run();
    h.run();
    let saved = wlsub_studio::files::open_project(&path).expect("saved project");
    assert_eq!(saved.document.curves[0].points[2], [1.5, p[1]]);
    assert!(!h.state().editor().is_modified());
    // Typed again and not saved: quitting asks.
    type_x(&mut h, "2.5");
    h.key_press_modifiers(Modifiers::COMMAND, Key::Q);
    h.run();
    assert!(
        h.state().asking_to_save(),
        "quit did not ask about the typed number"
    );
    assert_eq!(h.state().document().curves[0].points[2], [2.5, p[1]]);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn typed_counts_outside_their_range_are_refused_with_the_reason_not_clamped() {
    let mut h = harness();
    let scheme = |h: &Harness<'_, StudioApp>| h.state().document().schemes[0].clone();
    let before = scheme(&h);
    // A typed −3 levels used to become 0 levels without a word, a typed ν = 99 the largest ν.
    for (label, text, reason) in [
        (
            "levels L",
            "-3",
            "Not applied: the levels L cannot be negative, got -3",
        ),
        ("ν", "99", "Not applied: ν must be at most 32, got 99"),
        ("ν", "0", "Not applied: ν must be at least 1, got 0"),
        (
            "arity b",
            "2.5",
            "Not applied: the arity b must be a whole number, got 2.5",
        ),
        (
            "degree p",
            "\u{2212}1",
            "Not applied: the degree p cannot be negative, got -1",
        ),
        // Numbers as a reader writes them, not 309 digits; text that is no number is said.
        ("ν", "1e308", "Not applied: ν must be at most 32, got 1e308"),
        (
            "ν",
            "1e-320",
            "Not applied: ν must be a whole number, got 1e-320",
        ),
        (
            "levels L",
            "3abc",
            "Not applied: the levels L must be a number",
        ),
    ] {
        type_into_number(&mut h, label, text);
        assert_eq!(scheme(&h), before, "{label} {text}");
        assert_eq!(
            h.query_all_by_label_contains(reason).count(),
            1,
            "{label} {text}: {reason}"
        );
    }
    // A setting refused by the scheme itself replaces the typed refusal: one message, the
    // one that holds now.
    type_into_number(&mut h, "degree p", "9");
    assert_eq!(scheme(&h), before);
    assert_eq!(h.query_all_by_label_contains("Not applied").count(), 1);
    assert!(
        h.query_by_label_contains("must be a whole number")
            .is_none()
    );
    h.get_by_label("Revert to the last valid setting").click();
    h.run();
    assert!(h.query_by_label_contains("Not applied").is_none());
    // A number in range is taken, and the message goes.
    type_into_number(&mut h, "levels L", "2");
    assert_eq!(scheme(&h).levels, 2);
    assert!(h.query_by_label_contains("Not applied").is_none());

    // The surface panel refuses them as its drafts do, with a way back.
    h.get_by_label("Surfaces").click();
    h.run();
    let surface = |h: &Harness<'_, StudioApp>| h.state().document().surfaces.schemes[0].clone();
    let before = surface(&h);
    type_into_number(&mut h, "surface levels", "-2");
    assert_eq!(surface(&h), before);
    assert!(
        h.query_by_label_contains("Not applied: the surface levels cannot be negative, got -2")
            .is_some()
    );
    h.get_by_label("Revert to the last valid setting").click();
    h.run();
    assert!(h.query_by_label_contains("Not applied").is_none());
    type_into_number(&mut h, "surface levels", "1");
    assert_eq!(surface(&h).levels, 1);
    // A field whose limit the scheme checks says a number past any count is too large.
    type_into_number(&mut h, "surface levels", "1e10");
    assert!(
        h.query_by_label_contains("Not applied: the surface levels is too large, got 10000000000")
            .is_some()
    );
    h.get_by_label("Revert to the last valid setting").click();
    h.run();

    // A second refused setting typed while the first is still refused says its own reason
    // beside the first one's; reverting drops both.
    let before = surface(&h);
    type_into_number(&mut h, "surface ν", "9");
    type_into_number(&mut h, "surface levels", "7");
    assert_eq!(surface(&h), before);
    assert_eq!(h.query_all_by_label_contains("Not applied").count(), 1);
    assert!(
        h.query_by_label_contains(
            "Not applied: at most ν = 8 for surfaces (a window of 17 × 17 points; wider fits take \
             seconds each change), got 9; at most 6 surface levels (each level makes 4 times the \
             points), got 7"
        )
        .is_some()
    );
    // A third, refused for its range as it is typed, says its reason before the others.
    type_into_number(&mut h, "surface degree p", "17");
    assert_eq!(h.query_all_by_label_contains("Not applied").count(), 1);
    assert!(
        h.query_by_label_contains(
            "Not applied: the degree p must be at most 16, got 17; at most ν = 8 for surfaces"
        )
        .is_some()
    );
    assert!(
        h.query_by_label_contains("got 9; at most 6 surface levels")
            .is_some()
    );
    h.get_by_label("Revert to the last valid setting").click();
    h.run();
    assert!(h.query_by_label_contains("Not applied").is_none());
    assert_eq!(surface(&h), before);
}

/// A point typed at the edge of the editor's range (±1e15) shows in its field as typed (not
/// the first nine of its sixteen digits) and fits in the view with the rest of the curve (a
/// view that zooms out no further than 1e-6 points per unit shows a billion units at most).
#[test]
fn a_point_typed_at_1e15_shows_as_typed_and_fits_in_the_view() {
    let mut h = harness();
    let p = h.state().document().curves[0].points[2];
    let at = h.state().world_to_screen(0, p).expect("on screen");
    click_at(&mut h, at);
    let field = h.get_by_role_and_label(Role::TextInput, "x");
    field.focus();
    h.run();
    h.key_press_modifiers(Modifiers::COMMAND, Key::A);
    h.get_by_role_and_label(Role::TextInput, "x")
        .type_text("1e15");
    h.run();
    h.key_press(Key::Enter);
    h.run();
    h.run();
    assert_eq!(h.state().document().curves[0].points[2], [1e15, p[1]]);
    assert_eq!(
        h.get_by_role_and_label(Role::TextInput, "x")
            .value()
            .as_deref(),
        Some("1e15")
    );
    h.get_by_label("Fit to view").click();
    h.run();
    let rect = h.state().view_rect(0).expect("view");
    for q in h.state().document().curves[0].points.clone() {
        let s = h.state().world_to_screen(0, q).expect("on screen");
        assert!(rect.contains(s), "{q:?} at {s:?} outside {rect:?}");
    }
}

/// A coordinate too long for its field (numerical noise such as `-1.8369701987210297e-16`, as
/// the conics preset has) shows rounded with its exponent, not cut before it; clicked, the
/// field holds the number whole, and leaving it changes nothing.
#[test]
fn a_tiny_coordinate_shows_its_exponent_and_is_kept_whole() {
    let mut h = harness();
    let p = h.state().document().curves[0].points[2];
    let at = h.state().world_to_screen(0, p).expect("on screen");
    click_at(&mut h, at);
    let tiny = -1.8369701987210297e-16;
    type_and_enter(&mut h, "x", "-1.8369701987210297e-16");
    assert_eq!(h.state().document().curves[0].points[2], [tiny, p[1]]);
    let shown = h
        .get_by_role_and_label(Role::TextInput, "x")
        .value()
        .unwrap_or_default();
    // Rounded to fit (the whole text is wider than the field), exponent kept.
    assert!(
        shown.starts_with("-1.83") && shown.ends_with("e-16") && shown.len() < 23,
        "the field shows {shown:?}"
    );
    assert_eq!(
        shown.parse::<f64>().map(|v| (v / tiny - 1.0).abs() < 1e-3),
        Ok(true)
    );
    // Clicked: the whole number, to edit; left untouched: the point as it was, bit for bit.
    h.get_by_role_and_label(Role::TextInput, "x").focus();
    h.run();
    h.run();
    assert_eq!(
        h.get_by_role_and_label(Role::TextInput, "x")
            .value()
            .as_deref(),
        Some("-1.8369701987210297e-16")
    );
    h.key_press(Key::Tab);
    h.run();
    h.run();
    assert_eq!(h.state().document().curves[0].points[2], [tiny, p[1]]);
}

/// A count typed at a person's pace, a digit per frame, is read whole on Return: "20" levels
/// never passes through 2 levels, and is refused as 20; "3" then "0" levels of a surface
/// likewise.
#[test]
fn typed_counts_are_read_whole_on_return_not_a_digit_at_a_time() {
    let mut h = harness();
    let levels = |h: &Harness<'_, StudioApp>| h.state().document().schemes[0].levels;
    let before = levels(&h);
    h.get_by_role_and_label(Role::SpinButton, "levels L")
        .click();
    h.run();
    h.key_press_modifiers(Modifiers::COMMAND, Key::A);
    h.run();
    for digit in ["2", "0"] {
        h.event(egui::Event::Text(digit.to_owned()));
        h.run();
        assert_eq!(levels(&h), before, "applied while typing {digit}");
    }
    h.key_press(Key::Enter);
    h.run();
    h.run();
    assert_eq!(levels(&h), before);
    assert!(h.query_all_by_label_contains("got 20").count() >= 1);
    // A valid count typed the same way is taken on Return, in one undo step.
    h.get_by_role_and_label(Role::SpinButton, "levels L")
        .click();
    h.run();
    h.key_press_modifiers(Modifiers::COMMAND, Key::A);
    h.run();
    for digit in ["1", "1"] {
        h.event(egui::Event::Text(digit.to_owned()));
        h.run();
    }
    assert_eq!(levels(&h), before);
    h.key_press(Key::Enter);
    h.run();
    h.run();
    assert_eq!(levels(&h), 11);
    h.key_press_modifiers(Modifiers::COMMAND, Key::Z);
    h.run();
    assert_eq!(levels(&h), before);
}

/// The fields follow the selected point when it moves under them (an undo, a drag), and a
/// refusal of what was typed before goes with it: a later typed y never carries a stale x.
#[test]
fn coordinate_fields_follow_a_point_moved_under_them() {
    let mut h = harness();
    let p = h.state().document().curves[0].points[2];
    let at = h.state().world_to_screen(0, p).expect("on screen");
    click_at(&mut h, at);
    let type_into = common::type_and_enter;
    type_into(&mut h, "y", "abc");
    assert!(
        h.query_by_label_contains("y: 'abc' is not a number")
            .is_some()
    );
    // The point moves by a command (as an undo or a drag would move it).
    assert!(
        h.state_mut()
            .apply(wlsub_studio::document::Command::SetPoint {
                curve: 0,
                index: 2,
                position: [0.5, 0.25],
            })
    );
    h.run();
    h.run();
    assert!(
        h.query_by_label_contains("y: 'abc' is not a number")
            .is_none()
    );
    let field = |h: &Harness<'_, StudioApp>, axis: &str| {
        h.get_by_role_and_label(Role::TextInput, axis)
            .value()
            .unwrap_or_default()
    };
    assert_eq!(
        (field(&h, "x"), field(&h, "y")),
        ("0.5".to_owned(), "0.25".to_owned())
    );
    type_into(&mut h, "y", "0.75");
    assert_eq!(h.state().document().curves[0].points[2], [0.5, 0.75]);
    // Undo brings the point back, and the fields with it.
    h.key_press_modifiers(Modifiers::COMMAND, Key::Z);
    h.run();
    h.run();
    assert_eq!(h.state().document().curves[0].points[2], [0.5, 0.25]);
    assert_eq!(field(&h, "y"), "0.25");
}

/// The noisy-data fields read a typed number whole, as the scheme fields do: "25" for σ (past
/// its range of 10) is refused with the reason rather than clamped, a million samples likewise,
/// and a number typed a digit at a time ("0.35") is one undo step back, not one per digit.
#[test]
fn noisy_data_fields_refuse_typed_numbers_out_of_range_and_make_one_step() {
    let mut h = harness();
    h.get_by_label("Noisy data").click();
    h.run();
    let noise = |h: &Harness<'_, StudioApp>| h.state().document().noise.clone();
    let before = noise(&h);
    type_into_number(&mut h, "noise σ", "25");
    assert_eq!(noise(&h), before);
    assert!(
        h.query_by_label_contains("Not applied: noise σ must be at most 10, got 25")
            .is_some()
    );
    type_into_number(&mut h, "samples", "1000000");
    assert_eq!(noise(&h), before);
    assert!(
        h.query_by_label_contains("the samples must be at most 5000, got 1000000")
            .is_some()
    );
    // Typed at a person's pace, a character a frame.
    h.get_by_role_and_label(Role::SpinButton, "noise σ").click();
    h.run();
    h.key_press_modifiers(Modifiers::COMMAND, Key::A);
    h.run();
    for c in ["0", ".", "3", "5"] {
        h.event(egui::Event::Text(c.to_owned()));
        h.run();
    }
    h.key_press(Key::Enter);
    h.run();
    assert_eq!(noise(&h).sigma, 0.35);
    assert!(h.query_by_label_contains("Not applied").is_none());
    h.key_press_modifiers(Modifiers::COMMAND, Key::Z);
    h.run();
    assert_eq!(noise(&h), before, "one undo step");
}

/// An exported SVG imports back as the control polygon it was made from, to the last digit:
/// the paths are written in the curve's own coordinates (the viewBox frames them), not fitted
/// to 800 pixels with three decimals (a round trip came back 220 times larger and shifted).
#[test]
fn an_exported_svg_imports_back_as_its_control_polygon() {
    let dir = temp_dir("svg-round-trip");
    let mut h = harness();
    h.run();
    let before = h.state().document().curves[0].clone();
    assert!(before.points.len() > 2);
    let path = dir.join("curve.svg");
    assert!(
        h.state_mut()
            .export_curve(&path, 0, wlsub_studio::files::CurveFormat::Svg)
    );
    let text = std::fs::read_to_string(&path).expect("svg");
    // Every path point lies inside the viewBox.
    let view: Vec<f64> = text
        .split("viewBox=\"")
        .nth(1)
        .and_then(|t| t.split('"').next())
        .expect("viewBox")
        .split_whitespace()
        .map(|v| v.parse().expect("number"))
        .collect();
    for p in &before.points {
        let (x, y) = (p[0], -p[1]);
        assert!(x > view[0] && x < view[0] + view[2] && y > view[1] && y < view[1] + view[3]);
    }
    assert!(h.state_mut().import_svg(&path));
    h.run();
    let after = &h.state().document().curves[0];
    assert_eq!(after.points, before.points);
    assert_eq!(after.closed, before.closed);
    let _ = std::fs::remove_dir_all(&dir);
}

/// The panel keeps its width and its rows their places as the user works: a scheme renamed
/// to a long name, and a point selected and deselected, move neither the view beside the panel
/// nor the scheme list under the pointer (they used to shift by 23 to 76 points, and clicks
/// meant for one control landed on another).
#[test]
fn long_names_and_the_selection_leave_the_panel_as_it_is() {
    let mut h = harness();
    let view = |h: &Harness<'_, StudioApp>| h.state().view_rect(0).expect("view");
    let add =
        |h: &Harness<'_, StudioApp>| h.get_by_role_and_label(Role::Button, "Add scheme").rect();
    let (view0, add0) = (view(&h), add(&h));
    common::type_and_enter(
        &mut h,
        "name",
        "WLS (exponential, even window, ν = 3, b = 3, p = 2), a name longer than the panel",
    );
    assert!(
        h.state().document().schemes[0]
            .name
            .starts_with("WLS (exponential")
    );
    assert_eq!(view(&h), view0, "a long name widened the panel");
    assert_eq!(add(&h), add0);
    // Select one point (its fields fill in), then none (they empty in place).
    let p = h.state().document().curves[0].points[3];
    let at = h.state().world_to_screen(0, p).expect("on screen");
    click_at(&mut h, at);
    assert_eq!(h.state().selection().points.len(), 1);
    assert_eq!(
        h.get_by_role_and_label(Role::TextInput, "x")
            .value()
            .as_deref(),
        Some(wlsub_studio::coordinates::short_number(p[0]).as_str())
    );
    assert_eq!(
        (view(&h), add(&h)),
        (view0, add0),
        "selecting a point moved the panel"
    );
    h.key_press(Key::Escape);
    h.run();
    assert!(h.state().selection().points.is_empty());
    assert_eq!(
        (view(&h), add(&h)),
        (view0, add0),
        "deselecting moved the panel"
    );
}

/// A name typed past the limit stops at it, and the panel says why while the field is typed in.
#[test]
fn a_name_typed_past_the_limit_says_so() {
    let mut h = harness();
    let limit = wlsub_studio::document::MAX_NAME_CHARS;
    h.get_by_role_and_label(Role::TextInput, "name").focus();
    h.run();
    h.key_press_modifiers(Modifiers::COMMAND, Key::A);
    h.get_by_role_and_label(Role::TextInput, "name")
        .type_text(&"n".repeat(limit + 10));
    h.run();
    let note = format!("a name is at most {limit} characters");
    assert!(h.query_by_label(&note).is_some());
    h.key_press(Key::Enter);
    h.run();
    assert_eq!(h.state().document().schemes[0].name, "n".repeat(limit));
    assert!(h.query_by_label(&note).is_none());
}
