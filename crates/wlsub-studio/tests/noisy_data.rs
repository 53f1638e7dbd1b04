//! Curves with a known true curve (the paper's figures, generated noisy data): the errors the
//! panel measures, for every length of the control polygon a user can leave it at.

mod common;

use egui::{Key, Modifiers};
use egui_kittest::kittest::Queryable;
use wlsub_studio::StudioOptions;

use common::{harness_with, temp_dir};

/// Deleting every sample of a curve with a true curve leaves a curve the schemes cannot
/// refine, said in the panel, with no error measured of the older curve shown; saved so, it
/// opens again.
#[test]
fn a_curve_with_a_true_curve_can_lose_all_its_points() {
    let mut h = harness_with(StudioOptions {
        preset: Some("fig1-noise-free".to_owned()),
        ..StudioOptions::default()
    });
    assert!(h.state().document().curves[0].truth.is_some());
    assert!(h.state().cache().error_of(0, 0).is_some());
    h.key_press_modifiers(Modifiers::COMMAND, Key::A);
    h.run();
    h.key_press(Key::Delete);
    h.run();
    h.run();
    assert!(h.state().document().curves[0].points.is_empty());
    // Nothing to measure: the panel's errors say so, not 0.
    for si in 0..2 {
        let e = h.state().cache().error_of(0, si);
        assert!(e.is_none_or(|e| e.count == 0), "{e:?}");
    }
    h.get_by_label("Noisy data").click_accesskit();
    h.run();
    h.run();
    assert!(h.query_all_by_label("—").count() >= 4);
    assert!(h.query_by_label("0.00000").is_none());
    let dir = temp_dir("truth-empty");
    let path = dir.join("empty.json");
    assert!(h.state_mut().save_to(&path));
    // One and two points: still too few for the 3-point window, and no error of the older
    // curve.
    for (index, x) in [0.25, 0.5].into_iter().enumerate() {
        h.state_mut().apply(wlsub_studio::Command::InsertPoint {
            curve: 0,
            index,
            position: [x, 0.1],
        });
        h.run();
        assert_eq!(h.state().document().curves[0].points.len(), index + 1);
        let why = h
            .state()
            .cache()
            .refined(0, 0)
            .and_then(|r| r.error.clone());
        assert!(why.is_some_and(|w| w.contains("needs at least 3")));
        assert!(h.state().cache().error_of(0, 0).is_none());
        assert!(h.query_all_by_label("—").count() >= 4);
    }
    drop(h);
    let mut h = harness_with(StudioOptions {
        project: Some(path.clone()),
        ..StudioOptions::default()
    });
    h.run();
    assert!(h.state().document().curves[0].points.is_empty());
    assert!(
        h.state()
            .cache()
            .error_of(0, 0)
            .is_none_or(|e| e.count == 0)
    );
    let _ = std::fs::remove_dir_all(&dir);
}
