//! The questions the editor asks, answered from the keyboard alone: every button a Tab away,
//! in order, round from the last to the first, Shift+Tab back.

mod common;

use egui::accesskit::Role;
use egui::{Key, Modifiers};
use egui_kittest::Harness;
use egui_kittest::kittest::{NodeT, Queryable};
use wlsub_studio::StudioApp;

use common::harness;

fn focused(h: &Harness<'_, StudioApp>) -> Vec<&'static str> {
    ["Save", "Discard", "Cancel"]
        .into_iter()
        .filter(|l| {
            h.get_by_role_and_label(Role::Button, l)
                .accesskit_node()
                .is_focused()
        })
        .collect()
}

/// After a value typed in the panel, and after a point dragged in the view (where the
/// question used to go Cancel → Save → Cancel, never Discard), for New and for Quit.
#[test]
fn tab_reaches_every_button_of_the_save_question_in_order() {
    for (dragged, key) in [(false, Key::N), (true, Key::N), (true, Key::Q)] {
        tabs_go_round(dragged, key);
    }
}

fn tabs_go_round(dragged: bool, key: Key) {
    let mut h = harness();
    if dragged {
        let p = h.state().document().curves[0].points[0];
        let from = h.state().world_to_screen(0, p).expect("on screen");
        common::drag(&mut h, from, from + egui::vec2(30.0, 20.0));
    } else {
        h.get_by_role_and_label(Role::SpinButton, "ν")
            .set_value_accesskit(2.0);
        h.run();
    }
    let edited = h.state().document().clone();
    assert!(h.state().editor().is_modified());
    h.key_press_modifiers(Modifiers::COMMAND, key);
    h.run();
    assert!(h.state().asking_to_save());
    assert_eq!(focused(&h), ["Cancel"]);
    for want in ["Save", "Discard", "Cancel", "Save"] {
        h.key_press(Key::Tab);
        h.run();
        assert_eq!(focused(&h), [want]);
    }
    for want in ["Cancel", "Discard"] {
        h.key_press_modifiers(Modifiers::SHIFT, Key::Tab);
        h.run();
        assert_eq!(focused(&h), [want]);
    }
    if key == Key::Q {
        return;
    }
    // Return presses it: the work is discarded for the new project.
    h.key_press(Key::Enter);
    h.run();
    assert!(!h.state().asking_to_save());
    assert_ne!(h.state().document(), &edited);
    assert!(!h.state().editor().is_modified());
}

/// Help lists every shortcut with its keys, and under them the version, the licence and the
/// paper to cite.
#[test]
fn help_lists_the_shortcuts_the_version_and_the_paper() {
    let mut h = harness();
    h.get_by_label("Help").click();
    h.run();
    for (what, keys) in [
        ("Save", "Ctrl+S"),
        ("Undo", "Ctrl+Z"),
        ("Clear the selection", "Esc"),
        ("Quit", "Ctrl+Q"),
    ] {
        assert!(h.query_all_by_label(what).next().is_some(), "{what}");
        assert!(h.query_all_by_label(keys).next().is_some(), "{keys}");
    }
    let version = format!("wlsub {}, MIT OR Apache-2.0", env!("CARGO_PKG_VERSION"));
    assert!(h.query_by_label(&version).is_some(), "{version}");
    assert!(
        h.query_by_label_contains("doi:10.52280/pujm.2024.56(8)03")
            .is_some()
    );
}

/// A scheme's colour picker opens on a click and closes on Escape, leaving the colour (and the
/// selection) as they were.
#[test]
fn escape_closes_the_colour_picker() {
    let mut h = harness();
    let before = h.state().document().clone();
    let swatch = h
        .get_all_by_role(Role::ColorWell)
        .next()
        .expect("a scheme's colour swatch")
        .rect()
        .center();
    common::click_at(&mut h, swatch);
    h.run();
    assert!(egui::Popup::is_any_open(&h.ctx), "the picker opens");
    h.key_press(Key::Escape);
    h.run();
    assert!(
        !egui::Popup::is_any_open(&h.ctx),
        "Escape closes the picker"
    );
    assert_eq!(*h.state().document(), before);
}
