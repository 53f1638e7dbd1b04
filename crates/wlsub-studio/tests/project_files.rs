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
