//! What the editor's tests share: a harness as the binary would start it (without autosave,
//! with the in-app file dialog), pointer helpers, and a temporary folder.

#![allow(dead_code)]

use std::path::PathBuf;

use egui::accesskit::Role;
use egui::{Event, Key, Modifiers, PointerButton, Pos2, Vec2};
use egui_kittest::Harness;
use egui_kittest::kittest::Queryable;
use wlsub_studio::{AppConfig, StudioApp, StudioOptions};

pub fn config() -> AppConfig {
    AppConfig {
        autosave_dir: None,
        offer_recovery: false,
        prefer_builtin_dialog: true,
        recent_files: None,
        ..AppConfig::default()
    }
}

pub fn harness_with(options: StudioOptions) -> Harness<'static, StudioApp> {
    let mut h = harness_of(options, config());
    h.run();
    h
}

/// The editor on the example with `cfg` (autosave folder, recovery, list of recent
/// projects), before its first frame.
pub fn harness_with_config(cfg: AppConfig) -> Harness<'static, StudioApp> {
    harness_of(StudioOptions::default(), cfg)
}

pub fn harness_of(options: StudioOptions, cfg: AppConfig) -> Harness<'static, StudioApp> {
    Harness::builder()
        .with_size(Vec2::new(1280.0, 800.0))
        .with_max_steps(40)
        .build_eframe(move |cc| StudioApp::with_config(cc, options, cfg).expect("app"))
}

/// Runs frames until the background analysis is done (snapshots must not catch it half-way).
pub fn settle(h: &mut Harness<'_, StudioApp>) {
    let start = std::time::Instant::now();
    while h.state().analysis_pending() && start.elapsed().as_secs() < 20 {
        std::thread::sleep(std::time::Duration::from_millis(20));
        h.run();
    }
    h.run();
}

pub fn harness() -> Harness<'static, StudioApp> {
    harness_with(StudioOptions::default())
}

pub fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("wlsub-studio-it-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    dir
}

pub fn press(h: &Harness<'_, StudioApp>, pos: Pos2, pressed: bool) {
    h.event(Event::PointerButton {
        pos,
        button: PointerButton::Primary,
        pressed,
        modifiers: Modifiers::NONE,
    });
}

/// Drags from `from` to `to` in a few pointer moves, as a hand would.
pub fn drag(h: &mut Harness<'_, StudioApp>, from: Pos2, to: Pos2) {
    h.event(Event::PointerMoved(from));
    h.step();
    press(h, from, true);
    h.step();
    for k in 1..=6 {
        let t = k as f32 / 6.0;
        h.event(Event::PointerMoved(from + (to - from) * t));
        h.step();
    }
    press(h, to, false);
    h.step();
    h.run();
}

/// Drags from `from` to `to` in a few pointer moves with `modifiers` held.
pub fn drag_holding(h: &mut Harness<'_, StudioApp>, from: Pos2, to: Pos2, modifiers: Modifiers) {
    let button = |pos, pressed| Event::PointerButton {
        pos,
        button: PointerButton::Primary,
        pressed,
        modifiers,
    };
    h.event_modifiers(Event::PointerMoved(from), modifiers);
    h.step();
    h.event_modifiers(button(from, true), modifiers);
    h.step();
    for k in 1..=6 {
        let t = k as f32 / 6.0;
        h.event_modifiers(Event::PointerMoved(from + (to - from) * t), modifiers);
        h.step();
    }
    h.event_modifiers(button(to, false), modifiers);
    h.step();
    h.run();
}

/// Clicks at `pos` (press and release without moving).
pub fn click_at(h: &mut Harness<'_, StudioApp>, pos: Pos2) {
    h.event(Event::PointerMoved(pos));
    h.step();
    press(h, pos, true);
    h.step();
    press(h, pos, false);
    h.step();
    h.run();
}

/// Types `text` into the in-app dialog's file name field (replacing what it holds).
pub fn type_file_name(h: &mut Harness<'_, StudioApp>, text: &str) {
    let field = h.get_by_role_and_label(Role::TextInput, "File name");
    field.focus();
    h.run();
    h.key_press_modifiers(Modifiers::COMMAND, Key::A);
    h.get_by_role_and_label(Role::TextInput, "File name")
        .type_text(text);
    h.run();
}

/// Scrolls the number field `label` into view, clicks it (which edits it as text), types
/// `text` over it and enters it.
pub fn type_into_number(h: &mut Harness<'_, StudioApp>, label: &str, text: &str) {
    h.get_by_role_and_label(Role::SpinButton, label)
        .scroll_to_me();
    h.run();
    h.get_by_role_and_label(Role::SpinButton, label).click();
    h.run();
    h.key_press_modifiers(Modifiers::COMMAND, Key::A);
    h.run();
    h.event(Event::Text(text.to_owned()));
    h.run();
    h.key_press(Key::Enter);
    h.run();
    h.run();
}

/// Clicks the button labelled `label` and lets the frame settle.
pub fn click_button(h: &mut Harness<'_, StudioApp>, label: &str) {
    h.get_by_role_and_label(Role::Button, label).click();
    h.run();
}

/// Types `text` over the whole of the text field labelled `label`, enters it (Return) and
/// lets the frames after it run.
pub fn type_and_enter(h: &mut Harness<'_, StudioApp>, label: &str, text: &str) {
    h.get_by_role_and_label(Role::TextInput, label).focus();
    h.run();
    h.key_press_modifiers(Modifiers::COMMAND, Key::A);
    h.get_by_role_and_label(Role::TextInput, label)
        .type_text(text);
    h.run();
    h.key_press(Key::Enter);
    h.run();
    h.run();
}

/// The file name that the dialog a shortcut (`modifiers` + `key`) opens proposes; the dialog
/// is closed again (Escape).
pub fn proposed_name(h: &mut Harness<'_, StudioApp>, modifiers: Modifiers, key: Key) -> String {
    proposed_file(h, modifiers, key).0
}

/// The file name and the folder (canonical) that the dialog a shortcut opens proposes; the
/// dialog is closed again (Escape).
pub fn proposed_file(
    h: &mut Harness<'_, StudioApp>,
    modifiers: Modifiers,
    key: Key,
) -> (String, Option<PathBuf>) {
    h.key_press_modifiers(modifiers, key);
    h.run();
    assert!(h.state().file_dialog_open());
    let name = h
        .get_by_role_and_label(Role::TextInput, "File name")
        .value()
        .unwrap_or_default();
    let folder = h
        .state()
        .file_dialog_folder()
        .and_then(|f| std::fs::canonicalize(f).ok());
    h.key_press(Key::Escape);
    h.run();
    assert!(!h.state().file_dialog_open());
    (name, folder)
}
