//! File › Open recent as a user has it: the projects opened and saved last, kept between
//! starts, asking before unsaved work is replaced, and a project that went away taken off
//! the list with a word.

mod common;

use egui_kittest::Harness;
use egui_kittest::kittest::Queryable;
use wlsub_studio::files::{read_recent, recent_label};
use wlsub_studio::{AppConfig, StudioApp};

use common::{click_button, config, harness_with_config, temp_dir};

fn harness_keeping(list: &std::path::Path) -> Harness<'static, StudioApp> {
    let mut h = harness_with_config(AppConfig {
        recent_files: Some(list.to_path_buf()),
        ..config()
    });
    h.run();
    h
}

/// File › Open recent › `label`.
fn open_recent(h: &mut Harness<'_, StudioApp>, label: &str) {
    h.get_by_label("File").click();
    h.run();
    h.get_by_label("Open recent").click();
    h.run();
    h.get_by_label(label).click();
    h.run();
}

fn set_nu(h: &mut Harness<'_, StudioApp>, nu: f64) {
    h.get_by_role_and_label(egui::accesskit::Role::SpinButton, "ν")
        .set_value_accesskit(nu);
    h.run();
}

#[test]
fn recent_projects_reopen_from_the_file_menu_across_starts() {
    let dir = temp_dir("recent");
    let list = dir.join("state").join("recent.json");
    let (a, b) = (dir.join("a.json"), dir.join("b").join("a.json"));
    std::fs::create_dir_all(dir.join("b")).expect("folder");
    let mut h = harness_keeping(&list);
    // Nothing yet: the submenu is there, greyed out.
    assert!(h.state().recent_files().is_empty());
    set_nu(&mut h, 2.0);
    assert!(h.state_mut().save_to(&a));
    let with_a = h.state().document().clone();
    set_nu(&mut h, 3.0);
    assert!(h.state_mut().save_to(&b));
    let with_b = h.state().document().clone();
    // Most recent first, two projects of one name told apart by their folders.
    assert_eq!(h.state().recent_files(), [b.clone(), a.clone()]);
    assert_eq!(read_recent(&list), [b.clone(), a.clone()]);
    assert_ne!(recent_label(&a), recent_label(&b));

    // The next start offers them; choosing one opens it.
    drop(h);
    let mut h = harness_keeping(&list);
    assert_eq!(h.state().recent_files(), [b.clone(), a.clone()]);
    open_recent(&mut h, &recent_label(&a));
    assert_eq!(h.state().document(), &with_a);
    assert_eq!(h.state().project_path(), Some(a.as_path()));
    // Opened, it is the most recent now.
    assert_eq!(read_recent(&list), [a.clone(), b.clone()]);

    // Unsaved work is asked about first: Cancel keeps it.
    set_nu(&mut h, 4.0);
    let edited = h.state().document().clone();
    open_recent(&mut h, &recent_label(&b));
    assert!(h.state().asking_to_save());
    click_button(&mut h, "Cancel");
    assert_eq!(h.state().document(), &edited);
    // Discard opens it.
    open_recent(&mut h, &recent_label(&b));
    click_button(&mut h, "Discard");
    assert_eq!(h.state().document(), &with_b);

    // A project that went away is said to be gone and taken off the list; the document stays.
    std::fs::remove_file(&a).expect("remove");
    open_recent(&mut h, &recent_label(&a));
    let (text, error) = h.state().status().expect("a message");
    assert!(error && text.contains("no longer there"), "{text}");
    assert_eq!(h.state().document(), &with_b);
    assert_eq!(h.state().recent_files(), std::slice::from_ref(&b));
    assert_eq!(read_recent(&list), [b]);

    // Clearing the list empties it, on disk too.
    h.get_by_label("File").click();
    h.run();
    h.get_by_label("Open recent").click();
    h.run();
    h.get_by_label("Clear the list").click();
    h.run();
    assert!(h.state().recent_files().is_empty());
    assert!(read_recent(&list).is_empty());
    let _ = std::fs::remove_dir_all(&dir);
}

/// A list file that is not a list (cut short, or anything else) is an empty list: the editor
/// starts, and the next save writes a good one over it.
#[test]
fn an_unreadable_list_is_an_empty_one() {
    let dir = temp_dir("recent-bad");
    let list = dir.join("recent.json");
    std::fs::write(&list, "{\"version\": 1, \"files\": [\"/x").expect("write");
    let mut h = harness_keeping(&list);
    assert!(h.state().recent_files().is_empty());
    let p = dir.join("p.json");
    assert!(h.state_mut().save_to(&p));
    assert_eq!(read_recent(&list), [p]);
    let _ = std::fs::remove_dir_all(&dir);
}

/// A list that cannot be read is kept aside with a word, and a new one is started: the editor
/// starts as usual.
#[test]
fn an_unreadable_list_is_kept_aside_and_said() {
    let dir = temp_dir("recent-unreadable");
    let list = dir.join("state").join("recent.json");
    std::fs::create_dir_all(list.parent().expect("folder")).expect("folder");
    std::fs::write(&list, r#"{"version": 1, "files": [garbage"#).expect("write");
    let mut h = harness_keeping(&list);
    h.run();
    let (msg, error) = h.state().status().expect("status");
    assert!(
        error && msg.contains("The list of recent projects could not be read; it was kept as"),
        "{msg}"
    );
    let kept = dir.join("state").join("recent.json.unreadable");
    assert_eq!(
        std::fs::read_to_string(&kept).expect("kept"),
        r#"{"version": 1, "files": [garbage"#
    );
    assert!(!list.exists());
    // A second one is kept beside the first, which stays.
    drop(h);
    std::fs::write(&list, "SECOND garbage").expect("write");
    let h = harness_keeping(&list);
    let second = dir.join("state").join("recent.json.unreadable.2");
    assert_eq!(
        std::fs::read_to_string(&second).expect("kept"),
        "SECOND garbage"
    );
    assert_eq!(
        std::fs::read_to_string(&kept).expect("kept"),
        r#"{"version": 1, "files": [garbage"#
    );
    // A list that reads, or none at all, says nothing.
    drop(h);
    let mut h = harness_keeping(&list);
    h.run();
    assert!(
        h.state()
            .status()
            .is_none_or(|(m, _)| !m.contains("recent"))
    );
    let _ = std::fs::remove_dir_all(&dir);
}
