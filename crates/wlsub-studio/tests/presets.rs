//! The presets as a user changes them: their scheme names say their settings, and follow the
//! settings as they change, in the legend, the panel and the exports' names.

mod common;

use egui_kittest::kittest::Queryable;
use wlsub_studio::{Command, StudioOptions};

use common::{harness_with, temp_dir};

/// "M3 (WLS 1/d, 3-point, p = 1)" was kept for a scheme set to ν = 2, b = 3 and p = 2, in
/// the legend and the OBJ exported; a preset's name now follows the settings as an automatic
/// one does, saved and opened again too, and a name the user types stays.
#[test]
fn a_preset_scheme_name_follows_its_settings_until_the_user_names_it() {
    let mut h = harness_with(StudioOptions {
        preset: Some("fig1-noise-free".to_owned()),
        ..StudioOptions::default()
    });
    let index = h
        .state()
        .document()
        .schemes
        .iter()
        .position(|s| s.name.starts_with("M3 "))
        .expect("the preset's M3");
    let params = h.state().document().schemes[index]
        .params
        .clone()
        .with_nu(2);
    assert!(h.state_mut().apply(Command::SetSchemeParams {
        scheme: index,
        params: params.clone(),
    }));
    h.run();
    let name = h.state().document().schemes[index].name.clone();
    assert!(
        name.contains("ν = 2") && !name.contains("3-point"),
        "{name}"
    );
    assert!(
        h.query_by_label(&name).is_some(),
        "the legend and the list say {name}"
    );

    // Saved and opened again, it still follows.
    let dir = temp_dir("preset-names");
    let path = dir.join("p.json");
    assert!(h.state_mut().save_to(&path));
    drop(h);
    let mut h = harness_with(StudioOptions {
        project: Some(path),
        ..StudioOptions::default()
    });
    assert!(h.state_mut().apply(Command::SetSchemeParams {
        scheme: index,
        params: params.clone().with_nu(3),
    }));
    assert!(h.state().document().schemes[index].name.contains("ν = 3"));
    // A typed name stays.
    assert!(h.state_mut().apply(Command::RenameScheme {
        scheme: index,
        name: "my M".to_owned(),
    }));
    assert!(h.state_mut().apply(Command::SetSchemeParams {
        scheme: index,
        params: params.with_nu(1),
    }));
    assert_eq!(h.state().document().schemes[index].name, "my M");
    let _ = std::fs::remove_dir_all(&dir);
}
