//! A working session as a user has it: files through the in-app dialog and the shortcuts,
//! unsaved work that is never dropped without asking, autosave and recovery, strict project
//! loading, view state that is not an edit, and messages that go away.

mod common;

use egui::accesskit::Role;
use egui::{Event, Key, Modifiers, Vec2};
use egui_kittest::Harness;
use egui_kittest::kittest::{NodeT, Queryable};
use wlsub_studio::document::Workspace;
use wlsub_studio::{AppConfig, Document, StudioApp, StudioOptions};

use common::{click_button, config, harness, harness_with, press, temp_dir, type_file_name};

fn edit_nu(h: &mut Harness<'_, StudioApp>, nu: f64) {
    h.get_by_role_and_label(Role::SpinButton, "ν")
        .set_value_accesskit(nu);
    h.run();
}

#[test]
fn save_reopen_and_export_through_the_in_app_dialog() {
    let dir = temp_dir("dialog");
    let mut h = harness();
    edit_nu(&mut h, 2.0);
    let saved = h.state().document().clone();

    // Ctrl+S on an untitled project is Save as: the dialog opens.
    h.key_press_modifiers(Modifiers::COMMAND, Key::S);
    h.run();
    assert!(h.state().file_dialog_open(), "Ctrl+S opened no dialog");
    let project = dir.join("my-curve.json");
    type_file_name(&mut h, &dir.join("my-curve").display().to_string());
    click_button(&mut h, "Save");
    assert!(!h.state().file_dialog_open());
    assert!(project.is_file(), "the extension .json was added");
    assert_eq!(h.state().project_path(), Some(project.as_path()));
    assert!(!h.state().editor().is_modified());

    // Start anew (nothing unsaved, so no question), then open it again with Ctrl+O.
    h.key_press_modifiers(Modifiers::COMMAND, Key::N);
    h.run();
    assert_ne!(h.state().document(), &saved);
    h.key_press_modifiers(Modifiers::COMMAND, Key::O);
    h.run();
    assert!(h.state().file_dialog_open());
    // The dialog starts in the folder used last and lists the project.
    assert!(h.query_by_label_contains("my-curve.json").is_some());
    type_file_name(&mut h, "my-curve.json");
    click_button(&mut h, "Open");
    assert_eq!(h.state().document(), &saved);

    // Ctrl+E exports the selected scheme as OBJ under a name made of project and scheme.
    h.key_press_modifiers(Modifiers::COMMAND, Key::E);
    h.run();
    assert!(h.state().file_dialog_open());
    let field = h.get_by_role_and_label(Role::TextInput, "File name");
    let proposed = field.value().unwrap_or_default();
    // The scheme's name follows its settings: ν = 2 is in it.
    assert_eq!(proposed, "my-curve-LS-uniform-nu-2.obj");
    click_button(&mut h, "Save");
    let obj = dir.join("my-curve-LS-uniform-nu-2.obj");
    let (models, _) = tobj::load_obj(&obj, &tobj::LoadOptions::default()).expect("obj reads");
    assert!(!models.is_empty());

    // Exporting again to the same name asks before replacing the file.
    h.key_press_modifiers(Modifiers::COMMAND, Key::E);
    h.run();
    click_button(&mut h, "Save");
    assert!(h.query_by_label_contains("already exists").is_some());
    std::fs::write(&obj, "kept").expect("write");
    click_button(&mut h, "Keep it");
    click_button(&mut h, "Cancel");
    assert_eq!(std::fs::read_to_string(&obj).expect("read"), "kept");
    // From the keyboard: Return first means Keep it, Escape too, back to the names each time;
    // Shift+Tab, Return replaces.
    h.key_press_modifiers(Modifiers::COMMAND, Key::E);
    h.run();
    for key in [Key::Enter, Key::Escape] {
        click_button(&mut h, "Save");
        assert!(h.query_by_label_contains("already exists").is_some());
        h.key_press(key);
        h.run();
        h.run();
        assert!(
            h.query_by_label_contains("already exists").is_none(),
            "{key:?}"
        );
        assert!(h.state().file_dialog_open(), "{key:?} left the dialog open");
        assert_eq!(std::fs::read_to_string(&obj).expect("read"), "kept");
    }
    click_button(&mut h, "Save");
    h.key_press_modifiers(Modifiers::SHIFT, Key::Tab);
    h.run();
    h.run();
    h.key_press(Key::Enter);
    h.run();
    h.run();
    assert!(!h.state().file_dialog_open());
    assert_ne!(
        std::fs::read_to_string(&obj).expect("read"),
        "kept",
        "replaced"
    );

    // The dialog's filters are buttons: "All files" keeps a typed name as it is, and can be
    // chosen again after the dialog was used (a drop-down's list opened behind the dialog).
    for round in 0..2 {
        h.key_press_modifiers(Modifiers::COMMAND | Modifiers::SHIFT, Key::S);
        h.run();
        assert!(h.state().file_dialog_open());
        h.get_by_label_contains("All files").click();
        h.run();
        let name = format!("as-is-{round}.txt");
        type_file_name(&mut h, &name);
        click_button(&mut h, "Save");
        assert!(dir.join(&name).is_file(), "{name} saved under its own name");
        assert!(!dir.join(format!("{name}.json")).exists());
    }

    // A name typed with another format's extension exports in that format, as named; a name
    // without one gets the OBJ extension.
    for (name, file, starts) in [
        ("curve.svg", "curve.svg", "<svg"),
        ("curve.csv", "curve.csv", "0"),
        ("plain", "plain.obj", "# wlsub refined curve"),
    ] {
        h.key_press_modifiers(Modifiers::COMMAND, Key::E);
        h.run();
        type_file_name(&mut h, name);
        click_button(&mut h, "Save");
        let text = std::fs::read_to_string(dir.join(file)).expect(file);
        let first = text.trim_start();
        let ok = match starts {
            "0" => first
                .chars()
                .next()
                .is_some_and(|c| c.is_ascii_digit() || c == '-'),
            s => first.starts_with(s),
        };
        assert!(ok, "{name}: {}", &text[..text.len().min(80)]);
        assert!(!dir.join(format!("{name}.obj")).exists() || name == "plain");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn the_dialogs_file_name_keeps_the_focus_after_return_into_a_folder() {
    let dir = temp_dir("dialog-focus");
    let inner = dir.join("inner");
    std::fs::create_dir_all(&inner).expect("folder");
    let mut h = harness();
    edit_nu(&mut h, 2.0);
    let edited = h.state().document().clone();
    assert!(h.state_mut().save_to(&inner.join("kept.json")));
    h.key_press_modifiers(Modifiers::COMMAND, Key::N);
    h.run();
    h.key_press_modifiers(Modifiers::COMMAND, Key::O);
    h.run();
    assert!(h.state().file_dialog_open());
    // Return on a folder goes into it; what is typed next goes on in the field, with no click.
    type_file_name(&mut h, &inner.display().to_string());
    h.key_press(Key::Enter);
    h.run();
    h.run();
    assert!(h.state().file_dialog_open());
    assert!(
        h.get_by_role_and_label(Role::TextInput, "File name")
            .is_focused(),
        "the field lost the focus"
    );
    h.event(Event::Text("kept.json".to_owned()));
    h.run();
    h.key_press(Key::Enter);
    h.run();
    h.run();
    assert!(
        !h.state().file_dialog_open(),
        "the typed name was not taken"
    );
    assert_eq!(h.state().document(), &edited);
    let _ = std::fs::remove_dir_all(&dir);
}

/// A file whose name is not UTF-8 is listed with those bytes written out (`\xE9`), and
/// clicking it opens that file (the shown name has no such file).
#[cfg(unix)]
#[test]
fn a_file_whose_name_is_not_utf8_opens_from_the_dialogs_listing() {
    use std::os::unix::ffi::OsStrExt;
    let dir = temp_dir("dialog-bytes");
    let file = dir.join(std::ffi::OsStr::from_bytes(b"caf\xe9.csv"));
    std::fs::write(&file, "0,0\n1,2\n2,0\n3,1\n").expect("write");
    let mut h = harness();
    h.get_by_label("File").click();
    h.run();
    h.get_by_role_and_label(Role::Button, "Import points (CSV)…")
        .click();
    h.run();
    assert!(h.state().file_dialog_open());
    type_file_name(&mut h, &dir.display().to_string());
    h.key_press(Key::Enter);
    h.run();
    h.run();
    h.get_by_label("caf\\xE9.csv").click();
    h.run();
    click_button(&mut h, "Open");
    assert!(!h.state().file_dialog_open(), "{:?}", h.state().status());
    let doc = h.state().document();
    assert!(
        doc.curves
            .iter()
            .any(|c| c.points == [[0.0, 0.0], [1.0, 2.0], [2.0, 0.0], [3.0, 1.0]]),
        "{:?}",
        h.state().status()
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn new_open_and_presets_ask_before_discarding_unsaved_work() {
    let mut h = harness();
    edit_nu(&mut h, 2.0);
    let edited = h.state().document().clone();

    // Ctrl+N asks; Cancel keeps everything, undo history included.
    h.key_press_modifiers(Modifiers::COMMAND, Key::N);
    h.run();
    assert!(h.state().asking_to_save());
    assert!(h.query_by_label_contains("Save changes to").is_some());
    click_button(&mut h, "Cancel");
    assert_eq!(h.state().document(), &edited);
    assert!(h.state().editor().can_undo());
    // Escape is Cancel too, for Quit as for the rest: the editor stays, the work with it.
    h.key_press_modifiers(Modifiers::COMMAND, Key::Q);
    h.run();
    assert!(h.state().asking_to_save());
    h.key_press(Key::Escape);
    h.run();
    assert!(!h.state().asking_to_save());
    assert_eq!(h.state().document(), &edited);
    assert!(h.state().editor().is_modified());

    // A preset from the menu asks too; Discard loads it.
    h.get_by_label("File").click();
    h.run();
    h.get_by_label("Presets").click();
    h.run();
    h.get_by_label("fig1-noise-free").click();
    h.run();
    assert!(h.state().asking_to_save());
    click_button(&mut h, "Discard");
    assert_ne!(h.state().document(), &edited);
    assert!(!h.state().editor().is_modified());

    // Save on an untitled project asks for a name, saves, then goes on with Ctrl+O's dialog.
    let dir = temp_dir("ask");
    edit_nu(&mut h, 3.0);
    h.key_press_modifiers(Modifiers::COMMAND, Key::O);
    h.run();
    click_button(&mut h, "Save");
    assert!(h.state().file_dialog_open(), "Save asks for a file name");
    type_file_name(&mut h, &dir.join("kept.json").display().to_string());
    click_button(&mut h, "Save");
    assert!(dir.join("kept.json").is_file());
    assert!(h.state().file_dialog_open(), "then the Open dialog follows");
    click_button(&mut h, "Cancel");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn the_tab_and_the_camera_are_view_state_not_edits() {
    let mut h = harness();
    assert!(!h.state().editor().is_modified());
    h.get_by_label("Surfaces").click();
    h.run();
    assert_eq!(h.state().workspace(), Workspace::Surfaces);
    assert!(
        !h.state().editor().is_modified(),
        "the tab marked the project unsaved"
    );
    assert!(!h.state().editor().can_undo(), "the tab is an undo step");
    h.key_press_modifiers(Modifiers::COMMAND, Key::Z);
    h.run();
    assert_eq!(h.state().workspace(), Workspace::Surfaces);
    assert_eq!(h.state().status().map(|s| s.0), Some("Nothing to undo"));

    // Saved with the project, the tab comes back on opening.
    let dir = temp_dir("tab");
    let path = dir.join("p.json");
    assert!(h.state_mut().save_to(&path));
    let mut h2 = harness_with(StudioOptions {
        project: Some(path.clone()),
        ..StudioOptions::default()
    });
    h2.run();
    assert_eq!(h2.state().workspace(), Workspace::Surfaces);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn status_messages_expire() {
    let mut h = harness();
    h.key_press_modifiers(Modifiers::COMMAND, Key::Z);
    h.run();
    assert_eq!(h.state().status().map(|s| s.0), Some("Nothing to undo"));
    // Each step is a quarter second: 40 steps are 10 s, past the message's life.
    for _ in 0..40 {
        h.step();
    }
    h.run();
    assert_eq!(h.state().status(), None, "the message stayed");
}

#[test]
fn a_scheme_name_follows_its_weight_until_renamed() {
    let mut h = harness();
    h.state_mut().select_scheme(1);
    h.run();
    assert_eq!(
        h.state().document().schemes[1].name,
        "WLS (inverse distance)"
    );
    let doc = h.state().document().clone();
    let params = doc.schemes[1]
        .params
        .clone()
        .with_weight(wlsub_core::Weight::Gaussian { sigma: 1.0 });
    assert!(h.state_mut().apply(wlsub_studio::Command::SetSchemeParams {
        scheme: 1,
        params: params.clone(),
    }));
    assert_eq!(h.state().document().schemes[1].name, "WLS (gaussian)");
    assert!(h.state_mut().apply(wlsub_studio::Command::RenameScheme {
        scheme: 1,
        name: "mine".to_owned(),
    }));
    assert!(h.state_mut().apply(wlsub_studio::Command::SetSchemeParams {
        scheme: 1,
        params: params.with_weight(wlsub_core::Weight::Uniform),
    }));
    assert_eq!(h.state().document().schemes[1].name, "mine");
}

/// Types `text` over the whole of the selected scheme's name field (not entered).
fn type_name(h: &mut Harness<'_, StudioApp>, text: &str) {
    h.get_by_role_and_label(Role::TextInput, "name").focus();
    h.run();
    h.key_press_modifiers(Modifiers::COMMAND, Key::A);
    h.run();
    if text.is_empty() {
        h.key_press(Key::Backspace);
    } else {
        h.get_by_role_and_label(Role::TextInput, "name")
            .type_text(text);
    }
    h.run();
}

#[test]
fn schemes_are_renamed_in_their_name_field_in_one_undo_step() {
    let mut h = harness();
    h.state_mut().select_scheme(1);
    h.run();
    // The weight drop-down names the weight as the scheme's name does.
    h.get_by_role_and_label(Role::ComboBox, "weight").click();
    h.run();
    assert!(h.query_by_label("inverse distance").is_some());
    assert!(h.query_by_label("cosine (non-stationary)").is_some());
    h.key_press(Key::Escape);
    h.run();
    let before = h.state().document().clone();
    type_name(&mut h, "  sharp corners ");
    assert_eq!(
        h.state().document(),
        &before,
        "nothing renamed before Return"
    );
    h.key_press(Key::Enter);
    h.run();
    let s = &h.state().document().schemes[1];
    assert_eq!(s.name, "sharp corners", "the name without its spaces");
    assert!(s.renamed);
    // A renamed scheme keeps its name when its settings change.
    let params = s
        .params
        .clone()
        .with_weight(wlsub_core::Weight::Gaussian { sigma: 1.0 });
    assert!(h.state_mut().apply(wlsub_studio::Command::SetSchemeParams {
        scheme: 1,
        params: params.clone(),
    }));
    assert_eq!(h.state().document().schemes[1].name, "sharp corners");
    // Escape drops what was typed.
    type_name(&mut h, "dropped");
    h.key_press(Key::Escape);
    h.run();
    h.run();
    assert_eq!(h.state().document().schemes[1].name, "sharp corners");
    // An empty name gives back the name of the settings, which then follows them again.
    type_name(&mut h, "");
    h.key_press(Key::Enter);
    h.run();
    assert_eq!(h.state().document().schemes[1].name, "WLS (gaussian)");
    assert!(h.state_mut().apply(wlsub_studio::Command::SetSchemeParams {
        scheme: 1,
        params: params.with_weight(wlsub_core::Weight::Uniform),
    }));
    assert_eq!(h.state().document().schemes[1].name, "LS (uniform)");
    // The rename was one undo step: undo twice more (settings, then the empty name) and once
    // for the settings before, and the typed name is back, then the original.
    for want in [
        "WLS (gaussian)",
        "sharp corners",
        "sharp corners",
        "WLS (inverse distance)",
    ] {
        h.key_press_modifiers(Modifiers::COMMAND, Key::Z);
        h.run();
        assert_eq!(h.state().document().schemes[1].name, want);
    }
    assert_eq!(h.state().document(), &before);
    // Typed and not entered, then another scheme picked in the list: the name is entered for
    // the scheme it was typed for.
    type_name(&mut h, "picked away");
    h.get_by_label("LS (uniform)").click();
    h.run();
    h.run();
    let doc = h.state().document();
    assert_eq!(doc.schemes[1].name, "picked away");
    assert_eq!(doc.schemes[0].name, "LS (uniform)");
    h.key_press_modifiers(Modifiers::COMMAND, Key::Z);
    h.run();
    // Typed, then the other workspace shown and this one again: what was typed is entered.
    h.state_mut().select_scheme(1);
    h.run();
    type_name(&mut h, "kept across tabs");
    h.get_by_label("Surfaces").click();
    h.run();
    h.run();
    h.get_by_label("Curves").click();
    h.run();
    h.run();
    assert_eq!(h.state().document().schemes[1].name, "kept across tabs");
    h.key_press_modifiers(Modifiers::COMMAND, Key::Z);
    h.run();
    // A name past the limit cannot be given, whatever sends it.
    assert!(!h.state_mut().apply(wlsub_studio::Command::RenameScheme {
        scheme: 1,
        name: "x".repeat(wlsub_studio::document::MAX_NAME_CHARS + 1),
    }));
}

#[test]
fn a_typed_scheme_name_is_saved_and_surface_schemes_are_renamed_too() {
    let dir = temp_dir("typed-name");
    let path = dir.join("named.json");
    let mut h = harness();
    assert!(h.state_mut().save_to(&path));
    type_name(&mut h, "reference");
    // Saved while the field still has the focus: the typed name goes with it.
    h.key_press_modifiers(Modifiers::COMMAND, Key::S);
    h.run();
    h.run();
    let saved = wlsub_studio::files::open_project(&path).expect("saved project");
    assert_eq!(saved.document.schemes[0].name, "reference");
    assert!(!h.state().editor().is_modified());
    // The surface workspace's schemes have the same field.
    h.get_by_label("Surfaces").click();
    h.run();
    h.run();
    assert_eq!(h.state().workspace(), Workspace::Surfaces);
    let auto = h.state().document().surfaces.schemes[0].name.clone();
    type_name(&mut h, "smooth fit");
    h.key_press(Key::Enter);
    h.run();
    assert_eq!(h.state().document().surfaces.schemes[0].name, "smooth fit");
    assert!(
        h.query_all_by_label_contains("smooth fit").count() >= 2,
        "the new name is shown in the list and the view's caption"
    );
    type_name(&mut h, "");
    h.key_press(Key::Enter);
    h.run();
    assert_eq!(h.state().document().surfaces.schemes[0].name, auto);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn the_click_that_closes_a_menu_adds_no_point_and_clicks_go_on_adding_points() {
    let mut h = harness();
    let n = h.state().document().curves[0].points.len();
    let rect = h.state().view_rect(0).expect("view");
    let spot = rect.right_top() + Vec2::new(-40.0, 40.0);
    h.get_by_label("File").click();
    h.run();
    h.event(Event::PointerMoved(spot));
    press(&h, spot, true);
    press(&h, spot, false);
    h.run();
    assert_eq!(
        h.state().document().curves[0].points.len(),
        n,
        "the click added a point"
    );
    // The next click adds one and selects it; clicks beside it go on adding, one each, as a
    // pen does (every other click only deselected, so placing 7 points gave 4).
    press(&h, spot, true);
    press(&h, spot, false);
    h.run();
    assert_eq!(h.state().document().curves[0].points.len(), n + 1);
    assert_eq!(h.state().selection().points.len(), 1);
    for k in 1..=3 {
        let other = spot + Vec2::new(-60.0 * k as f32, 50.0);
        h.event(Event::PointerMoved(other));
        press(&h, other, true);
        press(&h, other, false);
        h.run();
        assert_eq!(h.state().document().curves[0].points.len(), n + 1 + k);
        assert_eq!(h.state().selection().points.len(), 1);
    }
    // A point the user selects by clicking it is deselected by a click beside it, which adds
    // nothing.
    let first = h.state().document().curves[0].points[0];
    let at = h.state().world_to_screen(0, first).expect("on screen");
    h.event(Event::PointerMoved(at));
    press(&h, at, true);
    press(&h, at, false);
    h.run();
    assert!(h.state().selection().points.contains(&(0, 0)));
    let beside = spot + Vec2::new(-30.0, 120.0);
    h.event(Event::PointerMoved(beside));
    press(&h, beside, true);
    press(&h, beside, false);
    h.run();
    assert_eq!(h.state().document().curves[0].points.len(), n + 4);
    assert!(h.state().selection().points.is_empty());
}

/// A message longer than the status bar wraps beside the file name, the refine time and the
/// renderer instead of running under them: every word of it stays readable.
#[test]
fn long_messages_wrap_in_the_status_bar() {
    let dir = temp_dir("long-status");
    let mut h = harness();
    let text = include_str!("../../../assets/presets/cube.json").replacen(
        "\"levels\": 3",
        "\"levels\": 60",
        1,
    );
    let path = dir.join("a-project-with-a-rather-long-name-for-its-folder.json");
    std::fs::write(&path, text).expect("write");
    assert!(!h.state_mut().open_path(&path));
    h.run();
    let (msg, error) = h.state().status().expect("status");
    assert!(error && msg.contains("got 60"), "{msg}");
    let message = h.get_by_label_contains("got 60").rect();
    let file = h.get_by_label("unsaved project").rect();
    let renderer = h
        .query_by_label_contains("GPU:")
        .or_else(|| h.query_by_label_contains("egui painter"))
        .expect("the renderer's label")
        .rect();
    assert!(
        message.max.x <= file.min.x,
        "{message:?} runs into {file:?}"
    );
    assert!(file.max.x <= renderer.min.x);
    assert!(
        message.min.x >= 0.0 && message.height() > file.height() * 1.5,
        "{message:?}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// A project saved under a long path (a long, unbroken message and file label) leaves the
/// status bar at most two lines tall and the views their room, and the bar one line again once
/// the message is gone.
#[test]
fn a_long_path_never_makes_the_status_bar_tall() {
    let dir = temp_dir("long-path");
    let mut deep = dir.clone();
    for part in [
        "2026-client-acme",
        "surface-fitting-experiments-with-weighted-least-squares",
        "run-03-of-the-comparison-between-schemes",
    ] {
        deep = deep.join(part);
    }
    std::fs::create_dir_all(&deep).expect("folders");
    let path = deep.join(format!(
        "{}.json",
        "noisy-sphere-comparison-final".repeat(4)
    ));
    let mut h = harness();
    let view = h.state().view_rect(0).expect("view").height();
    let row = h.get_by_label("unsaved project").rect().height();
    assert!(h.state_mut().save_to(&path));
    h.run();
    let (msg, _) = h.state().status().expect("status");
    assert!(msg.starts_with("Saved"), "{msg}");
    let message = h.get_by_label_contains("Saved").rect();
    assert!(message.height() <= 2.5 * row, "{message:?}");
    assert!(message.width() > 200.0, "{message:?}");
    let name = path
        .file_name()
        .expect("name")
        .to_string_lossy()
        .into_owned();
    let file = h.get_by_label(&name).rect();
    assert!(file.width() <= 1280.0 / 3.0 + 1.0, "{file:?}");
    let during = h.state().view_rect(0).expect("view").height();
    assert!(during >= view - 1.5 * row, "{during} of {view}");
    // The message goes after a while; the bar is one line again.
    h.run_steps(200);
    assert!(h.state().status().is_none());
    let after = h.state().view_rect(0).expect("view").height();
    assert!((after - view).abs() < 1.0, "{after} against {view}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// A project file changed on disk by someone else since it was opened is not overwritten by
/// a save: the editor asks, and only "Overwrite" replaces the file ("Cancel" and further saves
/// leave it, "Save as…" offers another name).
#[test]
fn a_file_changed_on_disk_is_not_overwritten_without_a_word() {
    let dir = temp_dir("changed-on-disk");
    let path = dir.join("shared.json");
    let mut h = harness();
    assert!(h.state_mut().save_to(&path));
    h.run();
    assert!(h.state_mut().open_path(&path));
    h.run();
    // Another program rewrites the file (here: two more blank lines).
    let theirs = std::fs::read_to_string(&path).expect("read") + "\n\n";
    std::fs::write(&path, &theirs).expect("write");
    edit_nu(&mut h, 2.0);
    assert!(!h.state_mut().save_to(&path), "the save asks first");
    h.run();
    let (msg, error) = h.state().status().expect("status");
    assert!(error && msg.contains("changed on disk"), "{msg}");
    assert!(h.state().asking_about_a_changed_file());
    assert!(h.query_by_label("Overwrite").is_some());
    h.get_by_label("Cancel").click();
    h.run();
    assert!(!h.state().asking_about_a_changed_file());
    assert_eq!(std::fs::read_to_string(&path).expect("read"), theirs);
    assert!(h.state().editor().is_modified());
    // A second save asks again: nothing is overwritten because a question was missed.
    assert!(!h.state_mut().save_to(&path), "the second save asks again");
    h.run();
    assert_eq!(std::fs::read_to_string(&path).expect("read"), theirs);
    // "Save as…" offers another name (Escape keeps the file as it is).
    h.get_by_label("Save as…").click();
    h.run();
    assert!(h.state().file_dialog_open());
    h.key_press(egui::Key::Escape);
    h.run();
    assert_eq!(std::fs::read_to_string(&path).expect("read"), theirs);
    assert!(!h.state_mut().save_to(&path));
    h.run();
    h.get_by_label("Overwrite").click();
    h.run();
    assert!(!h.state().asking_about_a_changed_file());
    assert_ne!(std::fs::read_to_string(&path).expect("read"), theirs);
    assert!(!h.state().editor().is_modified());
    // Saved here, the file is as this editor left it: the next save goes through at once.
    edit_nu(&mut h, 3.0);
    assert!(h.state_mut().save_to(&path));
    // The quit question's Save asks too, and quitting waits for the answer.
    let theirs = std::fs::read_to_string(&path).expect("read") + "\n";
    std::fs::write(&path, &theirs).expect("write");
    edit_nu(&mut h, 4.0);
    h.key_press_modifiers(egui::Modifiers::COMMAND, egui::Key::Q);
    h.run();
    assert!(h.state().asking_to_save());
    h.get_by_label("Save").click();
    h.run();
    assert!(h.state().asking_about_a_changed_file());
    assert_eq!(std::fs::read_to_string(&path).expect("read"), theirs);
    h.get_by_label("Overwrite").click();
    h.run();
    assert_ne!(std::fs::read_to_string(&path).expect("read"), theirs);
    assert!(!h.state().editor().is_modified());
    let _ = std::fs::remove_dir_all(&dir);
}

/// A project file moved or deleted while it is open is not written again at its old place
/// without a word: the save asks (Save there again, Save as…, Cancel).
#[test]
fn a_project_moved_away_is_not_made_again_without_asking() {
    let dir = temp_dir("moved-away");
    let path = dir.join("p1.json");
    let moved = dir.join("p1.moved.json");
    let mut h = harness();
    assert!(h.state_mut().save_to(&path));
    h.run();
    edit_nu(&mut h, 2.0);
    std::fs::rename(&path, &moved).expect("move");
    assert!(!h.state_mut().save_to(&path), "the save asks first");
    h.run();
    let (msg, error) = h.state().status().expect("status");
    assert!(
        error && msg.contains("was moved or deleted since it was opened or saved here"),
        "{msg}"
    );
    assert!(h.query_by_label("p1.json is no longer there").is_some());
    h.get_by_label("Cancel").click();
    h.run();
    assert!(!path.exists(), "Cancel made the file again");
    assert!(h.state().editor().is_modified());
    assert!(!h.state_mut().save_to(&path));
    h.run();
    h.get_by_label("Save there again").click();
    h.run();
    assert!(path.is_file());
    assert!(moved.is_file(), "the moved file is left as it is");
    assert!(!h.state().editor().is_modified());
    // Saved again, the next save goes through at once.
    edit_nu(&mut h, 3.0);
    assert!(h.state_mut().save_to(&path));
    // Its folder gone too, there is nowhere to save it again: only Save as… and Cancel.
    let inner = dir.join("inner");
    std::fs::create_dir_all(&inner).expect("folder");
    let deep = inner.join("p2.json");
    assert!(h.state_mut().save_to(&deep));
    std::fs::remove_dir_all(&inner).expect("remove");
    edit_nu(&mut h, 2.0);
    assert!(!h.state_mut().save_to(&deep));
    h.run();
    assert!(h.query_by_label("p2.json is no longer there").is_some());
    assert!(h.query_by_label("Save there again").is_none());
    assert!(h.query_by_label("Save as…").is_some());
    h.get_by_label("Cancel").click();
    h.run();
    let (msg, _) = h.state().status().expect("status");
    assert_eq!(msg, "Not saved");
    let _ = std::fs::remove_dir_all(&dir);
}

/// Faults in a project file that is valid JSON say what is wrong in the file's own terms: a
/// point with three numbers is not "invalid JSON", and mesh faces are counted from 0 as the
/// file counts them.
#[test]
fn project_faults_are_named_as_the_file_writes_them() {
    let dir = temp_dir("json-faults");
    let mut h = harness();
    let mut v: serde_json::Value =
        serde_json::from_str(&h.state().project().to_json()).expect("json");
    v["curves"][0]["points"][0] = serde_json::json!([0.0, 0.0, 0.0]);
    let path = dir.join("three.json");
    std::fs::write(&path, serde_json::to_string_pretty(&v).expect("json")).expect("write");
    assert!(!h.state_mut().open_path(&path));
    h.run();
    let (msg, _) = h.state().status().expect("status");
    assert!(
        msg.contains("more entries than it takes") && !msg.contains("not valid JSON"),
        "{msg}"
    );

    let mut h = harness_with(StudioOptions {
        preset: Some("cube".to_owned()),
        ..StudioOptions::default()
    });
    let mut v: serde_json::Value =
        serde_json::from_str(&h.state().project().to_json()).expect("json");
    let faces = &mut v["surfaces"]["mesh"]["faces"];
    assert!(faces.is_array(), "a mesh project lists its faces: {v}");
    faces[0] = serde_json::json!([0, 3, 2, 99]);
    let path = dir.join("face.json");
    std::fs::write(&path, serde_json::to_string_pretty(&v).expect("json")).expect("write");
    assert!(!h.state_mut().open_path(&path));
    h.run();
    let (msg, _) = h.state().status().expect("status");
    assert!(
        msg.contains("face 0 (counted from 0) uses vertex 99"),
        "{msg}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// Started without a terminal (from a file manager), a project that does not open is said in
/// the window: the editor opens on the example with the reason in the status bar.
#[test]
fn a_start_up_message_is_shown_in_the_window() {
    let h = harness_with(StudioOptions {
        startup_message: Some("cannot open the project: x.json: gone".to_owned()),
        ..StudioOptions::default()
    });
    let (msg, error) = h.state().status().expect("status");
    assert!(error && msg.contains("x.json: gone"), "{msg}");
    assert_eq!(*h.state().document(), Document::example());
}

/// A device or a named pipe is refused at once with what it is: reading /dev/zero never ends
/// and a pipe without a writer never starts.
#[cfg(unix)]
#[test]
fn devices_and_pipes_are_not_opened_as_projects() {
    let dir = temp_dir("special");
    let mut h = harness();
    let before = h.state().document().clone();
    let fifo = dir.join("pipe.json");
    let _ = std::fs::remove_file(&fifo);
    let made = std::process::Command::new("mkfifo").arg(&fifo).status();
    let mut paths = vec![std::path::PathBuf::from("/dev/zero")];
    if made.is_ok_and(|s| s.success()) {
        paths.push(fifo);
    }
    for path in paths {
        assert!(!h.state_mut().open_path(&path), "{path:?} opened");
        h.run();
        let (msg, error) = h.state().status().expect("status");
        assert!(error && msg.contains("is not a regular file"), "{msg}");
        assert_eq!(*h.state().document(), before);
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn projects_that_are_not_projects_are_refused_with_a_reason() {
    let dir = temp_dir("strict");
    let mut h = harness();
    let before = h.state().document().clone();
    let refined = dir.join("refined.json");
    std::fs::write(&refined, r#"{"kind": "curve", "points": [[0, 0], [1, 1]]}"#).expect("write");
    let cases = [
        ("array.json", "[]".to_owned(), "an array"),
        (
            "refined.json",
            std::fs::read_to_string(&refined).expect("read"),
            "wlsub refine",
        ),
        (
            "typo.json",
            h.state()
                .project()
                .to_json()
                .replacen("\"schemes\"", "\"scheme\"", 1),
            "unknown key `scheme` at line",
        ),
        ("empty.json", "{}".to_owned(), "`version`"),
    ];
    for (name, text, expected) in cases {
        let path = dir.join(name);
        std::fs::write(&path, text).expect("write");
        assert!(!h.state_mut().open_path(&path), "{name} opened");
        h.run();
        let (msg, error) = h.state().status().expect("status");
        assert!(error && msg.contains(expected), "{name}: {msg}");
        assert_eq!(h.state().document(), &before, "{name} changed the document");
    }
    // A preset file opens as the preset it is.
    let preset = dir.join("preset.json");
    std::fs::copy(
        concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../assets/presets/torus.json"
        ),
        &preset,
    )
    .expect("copy");
    assert!(h.state_mut().open_path(&preset));
    h.run();
    assert_eq!(h.state().workspace(), Workspace::Surfaces);
    assert!(h.state().document().surfaces.net.wrap_u);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_project_past_the_load_limits_is_refused_not_an_abort() {
    let dir = temp_dir("limits");
    let mut doc = Document::example();
    let tiny = doc.curves[0].clone();
    doc.curves = vec![tiny; 200];
    for s in &mut doc.schemes {
        s.levels = 12;
    }
    let mut json =
        wlsub_studio::files::Project::new(Document::example(), Workspace::Curves).to_json();
    // Write the big document by hand: it cannot be built through the checked commands.
    let curves = serde_json::to_string(&doc.curves).expect("json");
    let schemes = serde_json::to_string(&doc.schemes).expect("json");
    let value: serde_json::Value = serde_json::from_str(&json).expect("json");
    let mut map = value.as_object().cloned().expect("object");
    map.insert(
        "curves".to_owned(),
        serde_json::from_str(&curves).expect("json"),
    );
    map.insert(
        "schemes".to_owned(),
        serde_json::from_str(&schemes).expect("json"),
    );
    json = serde_json::to_string(&map).expect("json");
    let path = dir.join("big.json");
    std::fs::write(&path, json).expect("write");
    let mut h = harness();
    assert!(!h.state_mut().open_path(&path));
    h.run();
    let (msg, _) = h.state().status().expect("status");
    assert!(msg.contains("limit"), "{msg}");

    // Huge but finite coordinates are refused with the range; the views stay responsive.
    let mut far = Document::example();
    far.curves[0].points[0] = [1e300, 0.0];
    let value = serde_json::to_value(&far.curves).expect("json");
    let mut map: serde_json::Map<String, serde_json::Value> =
        serde_json::from_str(&h.state().project().to_json()).expect("json");
    map.insert("curves".to_owned(), value);
    std::fs::write(&path, serde_json::to_string(&map).expect("json")).expect("write");
    assert!(!h.state_mut().open_path(&path));
    let (msg, _) = h.state().status().expect("status");
    assert!(msg.contains("within"), "{msg}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn coordinates_far_from_the_origin_draw_in_bounded_time() {
    // The grid of a view around 1e14 with a spread of 1: the grid step is far below the
    // spacing of floating-point numbers there.
    let mut doc = Document::example();
    for p in &mut doc.curves[0].points {
        p[0] += 1e14;
        p[1] -= 1e14;
    }
    let dir = temp_dir("far");
    let path = dir.join("far.json");
    let project = wlsub_studio::files::Project::new(doc, Workspace::Curves);
    wlsub_studio::files::save_project(&path, &project).expect("save");
    let mut h = harness_with(StudioOptions {
        project: Some(path),
        ..StudioOptions::default()
    });
    for _ in 0..5 {
        h.step();
    }
    // Zoom in hard: the view stays bounded.
    let rect = h.state().view_rect(0).expect("view");
    h.event(Event::PointerMoved(rect.center()));
    for _ in 0..10 {
        h.event(Event::Zoom(8.0));
        h.step();
    }
    h.run();
    let _ = std::fs::remove_dir_all(&dir);
}

/// A failed autosave says so in the status bar and keeps trying; once it works again the
/// failure is not left up (it said "Autosave failed" for seconds after the work was safe).
#[test]
fn an_autosave_that_works_again_takes_its_failure_off_the_status_bar() {
    let dir = temp_dir("autosave-again");
    // The autosave folder's place is taken by a file: no autosave can be written.
    let autosaves = dir.join("autosave");
    std::fs::write(&autosaves, "not a folder").expect("write");
    let cfg = AppConfig {
        autosave_dir: Some(autosaves.clone()),
        ..config()
    };
    let mut h = common::harness_with_config(cfg);
    h.run();
    let now = |h: &Harness<'_, StudioApp>| h.ctx.input(|i| i.time);
    let rest = |h: &mut Harness<'_, StudioApp>| {
        let t = now(h);
        while now(h) < t + 4.0 {
            h.step();
        }
    };
    edit_nu(&mut h, 2.0);
    rest(&mut h);
    let (msg, error) = h.state().status().expect("status");
    assert!(error && msg.starts_with("Autosave failed"), "{msg}");
    std::fs::remove_file(&autosaves).expect("remove");
    std::fs::create_dir_all(&autosaves).expect("folder");
    edit_nu(&mut h, 3.0);
    rest(&mut h);
    let path = h.state().autosave_path().expect("autosave").to_path_buf();
    assert!(path.is_file(), "{path:?}");
    let (msg, error) = h.state().status().expect("status");
    assert!(!error && msg == "Autosave works again", "{msg}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn autosave_follows_a_rest_or_the_interval_writes_only_changes_and_keeps_unreadable_files() {
    let dir = temp_dir("autosave-session");
    let autosaves = dir.join("autosave");
    let cfg = AppConfig {
        autosave_dir: Some(autosaves.clone()),
        offer_recovery: true,
        ..config()
    };
    // An unreadable autosave of an editor that is gone (pid 0 names no user process).
    std::fs::create_dir_all(&autosaves).expect("dir");
    let broken = autosaves.join("untitled-0.json");
    std::fs::write(&broken, r#"{"saved_at": 1, "pid": 0, "proj"#).expect("write");
    let c = cfg.clone();
    let mut h = Harness::builder()
        .with_size(Vec2::new(1280.0, 800.0))
        .with_max_steps(40)
        .build_eframe(move |cc| {
            StudioApp::with_config(cc, StudioOptions::default(), c).expect("app")
        });
    h.run();
    h.run();
    let (msg, error) = h.state().status().expect("status");
    assert!(error && msg.contains("kept as"), "{msg}");
    assert!(!broken.exists());
    assert!(
        autosaves.join("untitled-0.json.unreadable").is_file(),
        "the file was deleted"
    );

    let path = h.state().autosave_path().expect("autosave").to_path_buf();
    let nu_saved = |path: &std::path::Path| {
        wlsub_studio::files::read_autosave(path)
            .ok()
            .map(|a| a.document.document.schemes[0].params.nu)
    };
    let now = |h: &Harness<'_, StudioApp>| h.ctx.input(|i| i.time);
    let wait = |h: &mut Harness<'_, StudioApp>, until: f64| {
        while now(h) < until {
            h.step();
        }
    };
    // While changes come every 2 s the work waits for the interval (30 s from the first)...
    let first = now(&h);
    let mut changes = 0;
    let mut change = |h: &mut Harness<'_, StudioApp>| {
        edit_nu(h, if changes % 2 == 0 { 2.0 } else { 3.0 });
        changes += 1;
        let t = now(h);
        wait(h, t + 2.0);
    };
    while now(&h) < first + 27.0 {
        change(&mut h);
    }
    assert!(!path.exists(), "written before 30 s while changes went on");
    while now(&h) < first + 31.0 {
        change(&mut h);
    }
    assert!(
        nu_saved(&path).is_some(),
        "not written after 30 s of changes"
    );
    // ... and once they rest for 3 s it is written (the frame that writes it is scheduled,
    // not left to chance).
    edit_nu(&mut h, 4.0);
    let t = now(&h);
    wait(&mut h, t + 2.0);
    assert_ne!(nu_saved(&path), Some(4), "written before the work rested");
    wait(&mut h, t + 4.0);
    assert_eq!(nu_saved(&path), Some(4), "not written after a rest of 4 s");
    let written = std::fs::metadata(&path)
        .and_then(|m| m.modified())
        .expect("mtime");
    // Nothing changed since: it is not written again.
    std::thread::sleep(std::time::Duration::from_millis(20));
    for _ in 0..150 {
        h.step();
    }
    let again = std::fs::metadata(&path)
        .and_then(|m| m.modified())
        .expect("mtime");
    assert_eq!(written, again, "rewritten without a change");
    // Saving removes it.
    let project = dir.join("saved.json");
    assert!(h.state_mut().save_to(&project));
    assert!(!path.exists());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn the_panel_says_when_a_setting_makes_the_view_heavy() {
    let mut h = harness();
    let params = h.state().document().schemes[0].params.clone().with_arity(3);
    assert!(
        h.state_mut()
            .apply(wlsub_studio::Command::SetSchemeParams { scheme: 0, params })
    );
    assert!(h.state_mut().apply(wlsub_studio::Command::SetLevels {
        scheme: 0,
        levels: 10
    }));
    h.run();
    // The closed example polygon has 8 points; each ternary level triples them: 8·3^10.
    assert!(
        h.query_by_label_contains("L = 10, b = 3: 472,392 points")
            .is_some(),
        "no note about the heavy view"
    );
}

#[test]
fn a_setting_whose_curve_the_editor_cannot_refine_is_not_applied() {
    let mut h = harness();
    let before = h.state().document().clone();
    // b = 16 at the default L = 5 on the 8-point example: 8·16^5 = 8 388 608 points, more
    // than the 4 000 000 of one refinement.
    h.get_by_role_and_label(Role::SpinButton, "arity b")
        .set_value_accesskit(16.0);
    h.run();
    h.run();
    assert_eq!(h.state().document(), &before, "the arity was applied");
    assert!(
        h.query_all_by_label_contains("L = 5, b = 16 would make 8388608 points of one curve")
            .next()
            .is_some(),
        "no reason given"
    );
    assert!(h.query_by_label_contains("dragging may lag").is_none());
    assert!(h.query_by_label_contains("Cannot refine").is_none());
    // b = 16 with fewer levels is within the limit: 8·16^4 = 524 288 points.
    assert!(h.state_mut().apply(wlsub_studio::Command::SetLevels {
        scheme: 0,
        levels: 4
    }));
    h.get_by_role_and_label(Role::SpinButton, "arity b")
        .set_value_accesskit(16.0);
    h.run();
    assert_eq!(h.state().document().schemes[0].params.arity, 16);
}

/// A project opened from the command line makes the file dialogs start in its folder (they
/// started in the working directory).
#[test]
fn dialogs_start_in_the_folder_of_the_open_project() {
    let dir = temp_dir("dialog-start");
    let project = dir.join("start.json");
    std::fs::write(
        &project,
        include_str!("../../../assets/presets/default.json"),
    )
    .expect("copy");
    std::fs::write(dir.join("neighbour.json"), "{}").expect("neighbour");
    let mut h = harness_with(StudioOptions {
        project: Some(project.clone()),
        ..StudioOptions::default()
    });
    assert_eq!(h.state().project_path(), Some(project.as_path()));
    h.key_press_modifiers(Modifiers::COMMAND | Modifiers::SHIFT, Key::S);
    h.run();
    assert!(h.state().file_dialog_open());
    assert!(
        h.query_by_label_contains("neighbour.json").is_some(),
        "the dialog does not list the project's folder"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// Ctrl+E on a curve the scheme cannot refine says so at once, without a file dialog first.
#[test]
fn exporting_a_curve_that_cannot_refine_says_so_before_asking_for_a_file() {
    let mut h = harness();
    assert!(h.state_mut().apply(wlsub_studio::Command::SetCurvePoints {
        curve: 0,
        points: vec![[0.0, 0.0], [1.0, 0.0]],
        closed: false,
        truth: None,
    }));
    h.run();
    h.key_press_modifiers(Modifiers::COMMAND, Key::E);
    h.run();
    assert!(!h.state().file_dialog_open(), "a dialog opened first");
    let (msg, error) = h.state().status().expect("status");
    assert!(
        error && msg.starts_with("Could not export: the polygon has 2 points"),
        "{msg}"
    );
}

/// Undoing the import of a mesh brings the net back framed in the views, as it was before the
/// import (it came back at the mesh's framing, zoomed in and cut off).
#[test]
fn undoing_a_mesh_import_frames_the_net_again() {
    let mut h = harness();
    h.get_by_label("Surfaces").click();
    h.run();
    h.run();
    let in_view = |h: &Harness<'_, StudioApp>| {
        let rect = h.state().view3d_rect(0).expect("view");
        let n = h.state().document().surfaces.net.points.len();
        (0..n)
            .filter(|&i| {
                h.state()
                    .net_vertex_to_screen(0, i)
                    .is_some_and(|p| rect.contains(p))
            })
            .count()
    };
    let n = h.state().document().surfaces.net.points.len();
    assert_eq!(in_view(&h), n, "the net is framed at the start");
    h.get_by_label("pentagonal prism").click();
    h.run();
    h.run();
    assert!(h.state().document().surfaces.mesh.is_some());
    h.key_press_modifiers(Modifiers::COMMAND, Key::Z);
    h.run();
    h.run();
    assert!(h.state().document().surfaces.mesh.is_none());
    assert_eq!(in_view(&h), n, "the restored net is not framed");
}

/// The button a question shows with the focus ring is the one Return presses, after one, two
/// or three Tabs in a session that typed into the panel first.
#[test]
fn return_presses_the_button_the_focus_ring_is_on() {
    let labels = ["Save", "Discard", "Cancel"];
    for tabs in 1..=3 {
        let mut h = harness();
        // A session in use: the focus was last in the side panel.
        edit_nu(&mut h, 2.0);
        let edited = h.state().document().clone();
        h.key_press_modifiers(Modifiers::COMMAND, Key::N);
        h.run();
        assert!(h.state().asking_to_save());
        let mut ringed = None;
        for _ in 0..tabs {
            h.key_press(Key::Tab);
            h.run();
            let focused: Vec<&str> = labels
                .into_iter()
                .filter(|l| {
                    h.get_by_role_and_label(Role::Button, l)
                        .accesskit_node()
                        .is_focused()
                })
                .collect();
            assert_eq!(
                focused.len(),
                1,
                "after a Tab one button shows the focus: {focused:?}"
            );
            ringed = Some(focused[0]);
        }
        h.key_press(Key::Enter);
        h.run();
        match ringed {
            Some("Save") => assert!(h.state().file_dialog_open(), "Save asks for a name"),
            Some("Discard") => assert_ne!(h.state().document(), &edited),
            Some("Cancel") => {
                assert!(!h.state().asking_to_save());
                assert_eq!(h.state().document(), &edited);
            }
            other => panic!("{other:?}"),
        }
    }
}

/// Ctrl+A and Del are for curve points: on the Surfaces tab they leave the curves alone.
#[test]
fn select_all_and_delete_on_the_surfaces_tab_leave_the_hidden_curves() {
    let mut h = harness();
    let curves = h.state().document().curves.clone();
    assert!(curves.iter().any(|c| c.points.len() > 2));
    h.get_by_label("Surfaces").click();
    h.run();
    assert_eq!(h.state().workspace(), Workspace::Surfaces);
    h.key_press_modifiers(Modifiers::COMMAND, Key::A);
    h.run();
    for key in [Key::Delete, Key::Backspace] {
        h.key_press(key);
        h.run();
    }
    assert_eq!(h.state().document().curves, curves);
    assert!(!h.state().editor().can_undo(), "nothing was done");
}

/// Undo back to the document as opened leaves nothing to save: New asks no question.
#[test]
fn undoing_every_change_leaves_nothing_to_save() {
    let mut h = harness();
    edit_nu(&mut h, 2.0);
    h.key_press_modifiers(Modifiers::COMMAND, Key::Z);
    h.run();
    assert_eq!(h.state().document(), &Document::example());
    h.key_press_modifiers(Modifiers::COMMAND, Key::N);
    h.run();
    assert!(!h.state().asking_to_save());
    // A change that is not undone still asks.
    edit_nu(&mut h, 2.0);
    h.key_press_modifiers(Modifiers::COMMAND, Key::N);
    h.run();
    assert!(h.state().asking_to_save());
}

/// The whole File menu shows in a window tall enough for it: a pointer click on Quit, the
/// last item, quits (a popup's first frame offered 400 points, and the menu's scroll area
/// kept that height, with Quit below it).
#[test]
fn the_file_menu_reaches_quit_in_a_window_of_800_points() {
    let mut h = harness();
    assert_eq!(h.ctx.content_rect().height(), 800.0);
    h.get_by_label("File").click();
    h.run();
    let quit = h.get_by_label_contains("Quit").rect();
    assert!(quit.bottom() < 800.0, "{quit:?}");
    common::click_at(&mut h, quit.center());
    assert!(
        h.state().is_closing(),
        "Quit was not reached by the pointer"
    );
}

/// The proposed name comes with its stem selected, whatever the field held before: typing
/// replaces the stem and keeps the extension (the cursor sat where the last text ended, in
/// the middle of the new name).
#[test]
fn the_dialog_proposes_its_name_with_the_stem_selected() {
    let dir = temp_dir("dialog-stem");
    let mut h = harness();
    assert!(h.state_mut().save_to(&dir.join("my-project.json")));
    for round in 0..2 {
        // A long typed path first, then a fresh export dialog.
        h.key_press_modifiers(Modifiers::COMMAND, Key::O);
        h.run();
        type_file_name(&mut h, &"x".repeat(30 + round));
        h.key_press(Key::Escape);
        h.run();
        assert!(!h.state().file_dialog_open());
        h.key_press_modifiers(Modifiers::COMMAND, Key::E);
        h.run();
        let field = h.get_by_role_and_label(Role::TextInput, "File name");
        assert_eq!(field.value().as_deref(), Some("my-project-LS-uniform.obj"));
        assert!(field.is_focused());
        h.event(Event::Text(format!("Z{round}")));
        h.run();
        let field = h.get_by_role_and_label(Role::TextInput, "File name");
        assert_eq!(field.value(), Some(format!("Z{round}.obj")));
        h.key_press(Key::Escape);
        h.run();
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// A read-only file is refused in the dialog, before the question whether to replace it (whose
/// "Replace" could not be carried out), and the dialog stays for another name.
#[test]
fn a_read_only_file_is_refused_before_the_replace_question() {
    let dir = temp_dir("dialog-read-only");
    let kept = dir.join("kept.obj");
    std::fs::write(&kept, "kept").expect("write");
    let mut permissions = std::fs::metadata(&kept).expect("meta").permissions();
    permissions.set_readonly(true);
    std::fs::set_permissions(&kept, permissions).expect("read-only");
    let mut h = harness();
    h.key_press_modifiers(Modifiers::COMMAND, Key::E);
    h.run();
    type_file_name(&mut h, &kept.display().to_string());
    click_button(&mut h, "Save");
    assert!(h.state().file_dialog_open());
    assert!(h.query_by_label_contains("already exists").is_none());
    assert!(
        h.query_by_label_contains("the file is read-only").is_some(),
        "no reason shown"
    );
    assert_eq!(std::fs::read_to_string(&kept).expect("read"), "kept");
    // Another name goes through.
    type_file_name(&mut h, &dir.join("new.obj").display().to_string());
    click_button(&mut h, "Save");
    assert!(!h.state().file_dialog_open());
    assert!(dir.join("new.obj").is_file());
    let _ = std::fs::remove_dir_all(&dir);
}

/// Each kind of file dialog starts in the folder its kind was last chosen in (exports where
/// the last export went, projects where the project is), and offers the folders used last.
#[test]
fn dialogs_start_where_their_kind_of_file_went_last_and_offer_the_folders_used_last() {
    let dir = temp_dir("dialog-folders");
    let (projects, exports) = (dir.join("projects"), dir.join("exports"));
    std::fs::create_dir_all(&projects).expect("projects");
    std::fs::create_dir_all(&exports).expect("exports");
    let mut h = harness();
    assert!(h.state_mut().save_to(&projects.join("p.json")));
    h.key_press_modifiers(Modifiers::COMMAND, Key::E);
    h.run();
    assert_eq!(h.state().file_dialog_folder(), Some(projects.as_path()));
    type_file_name(&mut h, &exports.join("curve.obj").display().to_string());
    click_button(&mut h, "Save");
    assert!(exports.join("curve.obj").is_file());
    // The next export starts where the last one went; opening a project, in the project's.
    h.key_press_modifiers(Modifiers::COMMAND, Key::E);
    h.run();
    assert_eq!(h.state().file_dialog_folder(), Some(exports.as_path()));
    h.key_press(Key::Escape);
    h.run();
    h.key_press_modifiers(Modifiers::COMMAND, Key::O);
    h.run();
    assert_eq!(h.state().file_dialog_folder(), Some(projects.as_path()));
    // The other folder used is a button away.
    h.get_by_label("exports").click();
    h.run();
    assert_eq!(h.state().file_dialog_folder(), Some(exports.as_path()));
    let _ = std::fs::remove_dir_all(&dir);
}

/// A preset's exports are named after the preset, as `wlsub export --preset` names them, until
/// it is saved under a name of its own.
#[test]
fn exports_of_a_preset_are_named_after_it() {
    let mut h = harness();
    assert!(h.state_mut().load_preset("torus"));
    h.run();
    let name = common::proposed_name(&mut h, Modifiers::COMMAND, Key::E);
    assert!(name.starts_with("torus-"), "{name}");
    // And Save as proposes the preset's name.
    let name = common::proposed_name(&mut h, Modifiers::COMMAND | Modifiers::SHIFT, Key::S);
    assert_eq!(name, "torus.json");
}

/// A save that fails as it writes (here a name longer than the file system takes) keeps the
/// dialog open with the reason, for another name, and its folder is not remembered as one
/// that worked.
#[test]
fn a_failed_save_keeps_the_dialog_open_with_the_reason() {
    let dir = temp_dir("failed-save");
    let mut h = harness();
    edit_nu(&mut h, 2.0);
    h.key_press_modifiers(Modifiers::COMMAND, Key::S);
    h.run();
    assert!(h.state().file_dialog_open());
    let long = dir.join(format!("{}.json", "a".repeat(300)));
    type_file_name(&mut h, &long.display().to_string());
    h.key_press(Key::Enter);
    h.run();
    h.run();
    assert!(
        h.state().file_dialog_open(),
        "the dialog closed on a failed save"
    );
    // The reason, in the dialog as in the status bar.
    assert_eq!(
        h.query_all_by_label_contains("name too long").count(),
        2,
        "the reason is not in the dialog"
    );
    assert!(h.state().editor().is_modified());
    // Another name saves, and the dialog closes.
    type_file_name(&mut h, &dir.join("short.json").display().to_string());
    h.key_press(Key::Enter);
    h.run();
    h.run();
    assert!(!h.state().file_dialog_open());
    assert!(!h.state().editor().is_modified());
    assert!(dir.join("short.json").is_file());
    let _ = std::fs::remove_dir_all(&dir);
}

/// The panel warns of an open curve's end rules whose cosine weights turn negative (ν = 1,
/// interpolating ends), as `wlsub refine` does; closing the curve (no end rules) ends it.
#[test]
fn the_panel_warns_of_negative_end_weights_of_open_curves() {
    let mut h = harness();
    let doc = h.state().document().clone();
    let params = doc.schemes[0]
        .params
        .clone()
        .with_nu(1)
        .with_weight(wlsub_core::Weight::Cosine)
        .with_ends(wlsub_core::Ends::Interpolate);
    let set = wlsub_studio::Command::SetSchemeParams { scheme: 0, params };
    assert!(h.state_mut().apply(set));
    h.run();
    let warned = |h: &Harness<'_, StudioApp>| {
        h.query_all_by_label_contains("end rules are negative")
            .next()
            .is_some()
    };
    let close = |h: &mut Harness<'_, StudioApp>, closed: bool| {
        for curve in 0..h.state().document().curves.len() {
            let command = wlsub_studio::Command::SetClosed { curve, closed };
            assert!(h.state_mut().apply(command));
        }
        h.run();
    };
    close(&mut h, true);
    assert!(!warned(&h));
    close(&mut h, false);
    assert!(warned(&h));
}

/// Ctrl+E on a curve with no points says so at once, as it does for a curve its scheme cannot
/// refine, rather than after a file name is chosen.
#[test]
fn exporting_an_empty_curve_is_refused_before_the_dialog() {
    let mut h = harness();
    h.get_by_label("New curve").click();
    h.run();
    h.key_press_modifiers(Modifiers::COMMAND, Key::E);
    h.run();
    assert!(!h.state().file_dialog_open());
    let (status, error) = h.state().status().expect("a status");
    assert!(error && status.contains("has no points"), "{status}");
}

/// Undo after Remove scheme brings the scheme back and shows it, as it was shown when it was
/// removed.
#[test]
fn undoing_a_removed_scheme_selects_it_again() {
    let mut h = harness();
    let names: Vec<String> = h
        .state()
        .document()
        .schemes
        .iter()
        .map(|s| s.name.clone())
        .collect();
    assert!(names.len() >= 2);
    h.state_mut().select_scheme(1);
    h.run();
    h.get_by_label("Remove scheme").click();
    h.run();
    assert_eq!(h.state().document().schemes.len(), names.len() - 1);
    h.key_press_modifiers(Modifiers::COMMAND, Key::Z);
    h.run();
    assert_eq!(h.state().document().schemes.len(), names.len());
    assert_eq!(h.state().selected_scheme(), 1);
}

/// A failed save's message goes when the file dialog it came from is closed: the status bar
/// does not go on saying it as if it were the last thing done.
#[test]
fn a_failure_shown_with_a_dialog_goes_with_it() {
    let dir = temp_dir("stale-status");
    let mut h = harness();
    h.run();
    assert!(!h.state_mut().save_to(&dir.join("missing").join("p.json")));
    h.run();
    assert!(h.state().status().is_some_and(|(_, error)| error));
    h.key_press_modifiers(
        egui::Modifiers::COMMAND | egui::Modifiers::SHIFT,
        egui::Key::S,
    );
    h.run();
    assert!(h.state().file_dialog_open());
    h.key_press(egui::Key::Escape);
    h.run();
    assert!(!h.state().file_dialog_open());
    assert!(h.state().status().is_none(), "{:?}", h.state().status());
    let _ = std::fs::remove_dir_all(&dir);
}

/// The quit question starts with the keyboard on Cancel whatever had the focus before (after a
/// closed file dialog, Tab Tab Return meant Save where it had meant Discard): Return keeps the
/// work and the window.
#[test]
fn the_quit_question_starts_on_cancel() {
    let mut h = harness();
    edit_nu(&mut h, 2.0);
    for before in [None, Some(egui::Key::S)] {
        if let Some(key) = before {
            // A file dialog (Save as) opened and closed with Escape first.
            h.key_press_modifiers(egui::Modifiers::COMMAND | egui::Modifiers::SHIFT, key);
            h.run();
            assert!(h.state().file_dialog_open());
            h.key_press(egui::Key::Escape);
            h.run();
        }
        h.key_press_modifiers(egui::Modifiers::COMMAND, egui::Key::Q);
        h.run();
        h.run();
        assert!(h.state().asking_to_save());
        h.key_press(egui::Key::Enter);
        h.run();
        assert!(!h.state().asking_to_save(), "{before:?}");
        assert!(h.state().editor().is_modified());
    }
}

/// An editor that ends in a panic (the window system's event loop panics when the display's
/// connection or the window is lost under it) autosaves its unsaved work as it unwinds, at
/// once, and the next start offers it.
#[test]
fn a_panic_autosaves_the_unsaved_work() {
    let dir = temp_dir("autosave-panic");
    let autosaves = dir.join("autosave");
    let cfg = AppConfig {
        autosave_dir: Some(autosaves.clone()),
        offer_recovery: true,
        ..config()
    };
    let c = cfg.clone();
    let ended = std::panic::catch_unwind(std::panic::AssertUnwindSafe(move || {
        let mut h = Harness::builder()
            .with_size(Vec2::new(1280.0, 800.0))
            .with_max_steps(40)
            .build_eframe(move |cc| {
                StudioApp::with_config(cc, StudioOptions::default(), c).expect("app")
            });
        h.run();
        edit_nu(&mut h, 3.0);
        let path = h.state().autosave_path().expect("autosave").to_path_buf();
        assert!(!path.exists(), "autosaved before the panic");
        std::panic::panic_any(path);
    }));
    let path = match ended {
        Err(payload) => *payload
            .downcast::<std::path::PathBuf>()
            .expect("the test's panic"),
        Ok(()) => panic!("no panic"),
    };
    let saved = wlsub_studio::files::read_autosave(&path).expect("autosaved as it unwound");
    assert_eq!(saved.document.document.schemes[0].params.nu, 3);
    let _ = std::fs::remove_dir_all(&dir);
}

/// A project file replaced by a folder is not "changed on disk" (nothing to overwrite): the
/// save fails at once and says the path is a folder, and the work stays unsaved.
#[test]
fn a_project_file_that_became_a_folder_is_named_as_one() {
    let dir = temp_dir("became-folder");
    std::fs::create_dir_all(&dir).expect("dir");
    let path = dir.join("a.json");
    let mut h = harness();
    edit_nu(&mut h, 2.0);
    assert!(h.state_mut().save_to(&path));
    std::fs::remove_file(&path).expect("remove");
    std::fs::create_dir(&path).expect("folder");
    edit_nu(&mut h, 3.0);
    assert!(!h.state_mut().save_to(&path));
    assert!(!h.state().asking_about_a_changed_file());
    let (msg, error) = h.state().status().expect("status");
    assert!(error && msg.contains("folder"), "{msg}");
    assert!(h.state().editor().is_modified());
    let _ = std::fs::remove_dir_all(&dir);
}

/// The question before a file is replaced is drawn where it stays from its first frame, so the
/// first click on its buttons lands; and the file dialog after it is where it stays too.
#[test]
fn the_replace_question_does_not_move_under_the_pointer() {
    let dir = temp_dir("replace-place");
    let file = dir.join("taken.json");
    std::fs::write(&file, "{}").expect("write");
    let mut h = harness();
    let place = |h: &Harness<'_, StudioApp>, label: &str| {
        h.get_by_role_and_label(Role::Button, label).rect()
    };
    for _ in 0..2 {
        h.key_press_modifiers(Modifiers::COMMAND | Modifiers::SHIFT, Key::S);
        h.run();
        type_file_name(&mut h, &file.display().to_string());
        h.key_press(Key::Enter);
        h.run();
        let first = place(&h, "Keep it");
        for _ in 0..3 {
            h.step();
        }
        assert_eq!(place(&h, "Keep it"), first, "the question moved");
        click_button(&mut h, "Keep it");
        let listing = place(&h, "Cancel");
        for _ in 0..3 {
            h.step();
        }
        assert_eq!(place(&h, "Cancel"), listing, "the dialog moved");
        click_button(&mut h, "Cancel");
    }
    assert_eq!(std::fs::read_to_string(&file).expect("read"), "{}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// A status message of two lines makes the bar taller and the view shorter; the drawing keeps
/// its place on the screen (it used to move by half the change under the pointer).
#[test]
fn a_two_line_message_leaves_the_drawing_in_place() {
    let dir = temp_dir("message-place");
    let mut h = harness();
    let p = h.state().document().curves[0].points[2];
    let before = h.state().world_to_screen(0, p).expect("on screen");
    let height = h.state().view_rect(0).expect("view").height();
    let text = include_str!("../../../assets/presets/cube.json").replacen(
        "\"levels\": 3",
        "\"levels\": 60",
        1,
    );
    let path = dir.join(format!("{}.json", "a-rather-long-project-name".repeat(6)));
    std::fs::write(&path, text).expect("write");
    assert!(!h.state_mut().open_path(&path));
    h.run();
    // The bar grows to its two lines over the frames after the message.
    for _ in 0..4 {
        h.step();
    }
    assert!(h.state().view_rect(0).expect("view").height() < height - 5.0);
    let after = h.state().world_to_screen(0, p).expect("on screen");
    assert!((after - before).length() < 0.01, "{before:?} -> {after:?}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// A project whose file is read-only: Ctrl+S says why and opens Save as, and the work is saved
/// under the name given there; the read-only file stays as it was. Quit › Save does the same,
/// then quits.
#[cfg(unix)]
#[test]
fn saving_a_read_only_project_asks_for_another_name() {
    use std::os::unix::fs::PermissionsExt;
    let dir = temp_dir("read-only");
    let mut h = harness();
    h.key_press_modifiers(Modifiers::COMMAND, Key::S);
    h.run();
    let locked = dir.join("locked.json");
    type_file_name(&mut h, &locked.display().to_string());
    click_button(&mut h, "Save");
    let before = std::fs::read(&locked).expect("saved");
    std::fs::set_permissions(&locked, std::fs::Permissions::from_mode(0o444)).expect("chmod");
    edit_nu(&mut h, 2.0);
    h.key_press_modifiers(Modifiers::COMMAND, Key::S);
    h.run();
    h.run();
    assert!(
        h.state().file_dialog_open(),
        "no Save as for a read-only file"
    );
    let (status, error) = h
        .state()
        .status()
        .map(|(t, e)| (t.to_owned(), e))
        .expect("status");
    assert!(error && status.contains("read-only"), "{status}");
    let copy = dir.join("copy.json");
    type_file_name(&mut h, &copy.display().to_string());
    click_button(&mut h, "Save");
    assert!(copy.is_file());
    assert_eq!(h.state().project_path(), Some(copy.as_path()));
    assert!(!h.state().editor().is_modified());
    assert_eq!(std::fs::read(&locked).expect("read"), before);
    // Quit with unsaved work in a read-only project: Save asks for a name, then quits.
    std::fs::set_permissions(&copy, std::fs::Permissions::from_mode(0o444)).expect("chmod");
    edit_nu(&mut h, 3.0);
    h.key_press_modifiers(Modifiers::COMMAND, Key::Q);
    h.run();
    click_button(&mut h, "Save");
    h.run();
    assert!(h.state().file_dialog_open(), "no Save as on quitting");
    let last = dir.join("last.json");
    type_file_name(&mut h, &last.display().to_string());
    click_button(&mut h, "Save");
    assert!(last.is_file());
    assert!(!h.state().editor().is_modified());
    for f in [&locked, &copy] {
        let _ = std::fs::set_permissions(f, std::fs::Permissions::from_mode(0o644));
    }
    let _ = std::fs::remove_dir_all(&dir);
}
