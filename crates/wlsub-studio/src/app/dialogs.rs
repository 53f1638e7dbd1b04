//! The modal dialogs of the frame: the in-app file dialog, the Save / Discard / Cancel question
//! before unsaved work is replaced, and the offer to recover an autosave.

use egui::ViewportCommand;

use crate::files::dialog::DialogOutcome;
use crate::files::{self, Found};
use crate::menu::MenuAction;
use crate::widgets::{self, SaveChoice};

use super::StudioApp;

impl StudioApp {
    /// The modal dialogs: the file dialog, Save / Discard / Cancel, recovery.
    pub(super) fn dialogs_ui(&mut self, ctx: &egui::Context) {
        if let Some((dialog, _)) = &mut self.dialog {
            match dialog.show(ctx) {
                DialogOutcome::Open => {}
                DialogOutcome::Cancelled => {
                    self.dialog = None;
                    // A failure the dialog showed (a folder without permission) is over with
                    // it: the bar does not go on saying it as if it were the last thing done.
                    if self.status.as_ref().is_some_and(|s| s.error) {
                        self.status = None;
                    }
                }
                DialogOutcome::Chosen(path) => {
                    if let Some((mut dialog, purpose)) = self.dialog.take()
                        && !self.file_chosen(ctx, purpose.clone(), path)
                    {
                        // Not done: the dialog stays, with the reason, for another name.
                        let why = self
                            .status()
                            .map_or_else(String::new, |(text, _)| text.to_owned());
                        dialog.show_error(why);
                        self.dialog = Some((dialog, purpose));
                    }
                }
            }
            return;
        }
        if self.disk_conflict.is_some() {
            self.disk_conflict_ui(ctx);
            return;
        }
        if let Some(action) = self.confirm.clone() {
            self.confirm_ui(ctx, action);
            return;
        }
        self.recovery_ui(ctx);
        self.recovery_claims.keep_only(&self.recovery);
    }

    /// The question after a save was refused because the project file changed on disk:
    /// overwrite it with this work, save this work under another name, or cancel (Escape).
    /// What was to follow the save (quitting, opening another project) follows it still.
    fn disk_conflict_ui(&mut self, ctx: &egui::Context) {
        let Some((path, then)) = self.disk_conflict.clone() else {
            return;
        };
        let name = crate::files::shown_file_name(&path);
        let mut choice = None;
        let tabs = widgets::take_tabs(ctx);
        // Moved or deleted rather than changed: saving writes it there again, where its
        // folder is still there.
        let gone = !path.exists();
        let folder_gone = gone
            && path
                .parent()
                .is_some_and(|d| !d.as_os_str().is_empty() && !d.is_dir());
        let modal = egui::Modal::new(egui::Id::unique("file changed on disk")).show(ctx, |ui| {
            let shown = crate::files::shown_path(&path);
            if gone {
                ui.heading(format!("{name} is no longer there"));
            } else {
                ui.heading(format!("{name} changed on disk"));
            }
            ui.label(if folder_gone {
                format!(
                    "{shown} was moved or deleted since it was opened or saved here, with its \
                     folder: Save as… keeps this work somewhere else."
                )
            } else if gone {
                format!(
                    "{shown} was moved or deleted since it was opened or saved here. Saving there \
                     again makes a new file of this work; a moved file keeps the work it had."
                )
            } else {
                format!(
                    "{shown} was written by another program or editor since it was opened or \
                     saved here. Overwriting it replaces that work with this one."
                )
            });
            ui.horizontal(|ui| {
                let buttons: Vec<(egui::Response, Option<bool>)> = [
                    (
                        if gone {
                            "Save there again"
                        } else {
                            "Overwrite"
                        },
                        Some(true),
                    ),
                    ("Save as…", Some(false)),
                    ("Cancel", None),
                ]
                .into_iter()
                // Nowhere to save it again when its folder went too.
                .filter(|(_, c)| !(folder_gone && *c == Some(true)))
                .map(|(label, c)| (ui.button(label), c))
                .collect();
                widgets::keep_focus_in(
                    ui,
                    &buttons.iter().map(|(r, _)| r).collect::<Vec<_>>(),
                    buttons.len() - 1,
                    tabs,
                );
                for (r, c) in buttons {
                    if r.clicked() {
                        choice = Some(c);
                    }
                }
            });
        });
        if choice.is_none() && modal.should_close() {
            choice = Some(None);
        }
        let Some(choice) = choice else {
            return;
        };
        self.disk_conflict = None;
        match choice {
            Some(true) => {
                self.overwrite_changed = true;
                if self.save_to(&path)
                    && let Some(action) = then
                {
                    self.run_menu_action(ctx, action);
                }
            }
            Some(false) => self.ask_save_as(ctx, then),
            None if !path.exists() => self.set_status("Not saved", false),
            None => self.set_status(
                format!(
                    "Not saved: {} was left as it is",
                    crate::files::shown_path(&path)
                ),
                false,
            ),
        }
    }

    fn confirm_ui(&mut self, ctx: &egui::Context, action: MenuAction) {
        let what = match &action {
            MenuAction::Quit => "quitting",
            MenuAction::New => "starting a new project",
            MenuAction::Open | MenuAction::OpenRecent(_) => "opening another project",
            MenuAction::Preset(_) => "loading the preset",
            MenuAction::RecoverAutosave => "recovering the other autosaved work",
            _ => "going on",
        };
        let name = self
            .project_path
            .as_ref()
            .map(|p| crate::files::shown_file_name(p))
            .unwrap_or_else(|| "the untitled project".to_owned());
        match widgets::save_discard_cancel_ui(ctx, &name, what) {
            Some(SaveChoice::Save) => {
                self.confirm = None;
                match self.project_path.clone() {
                    Some(path) => {
                        if self.save_to(&path) {
                            self.run_menu_action(ctx, action);
                        } else if let Some((_, follow)) = &mut self.disk_conflict {
                            // Asked what to do about the changed file; the action waits.
                            *follow = Some(action);
                        } else if super::file_actions::read_only(&path) {
                            // Read-only: saved under another name, then the action goes on.
                            self.ask_save_as(ctx, Some(action));
                        }
                    }
                    None => self.ask_save_as(ctx, Some(action)),
                }
            }
            Some(SaveChoice::Discard) => {
                self.confirm = None;
                if action == MenuAction::Quit {
                    self.allow_close = true;
                    ctx.send_viewport_cmd(ViewportCommand::Close);
                } else {
                    self.run_menu_action(ctx, action);
                }
            }
            Some(SaveChoice::Cancel) => self.confirm = None,
            None => {}
        }
    }

    /// Recovers the first autosave offered: its work becomes the document, written at once to
    /// this editor's own autosave before the old file is removed (a crash right after the
    /// recovery loses nothing); if that write fails the old file stays.
    pub(super) fn recover_first(&mut self) {
        let Some(Found::Usable { path, autosave }) = self.recovery.first().cloned() else {
            return;
        };
        self.recovery.remove(0);
        let autosave = *autosave;
        // Whether the project file changed after the work was autosaved (or since the editor
        // that wrote it opened the file): then the first save asks, as it does in editing.
        let changed = autosave.project.as_deref().and_then(|p| {
            let now = super::disk_stamp(p)?;
            let since = match autosave.project_stamp {
                Some(then) => now != then,
                None => now.0.is_some_and(|m| {
                    m > std::time::UNIX_EPOCH + std::time::Duration::from_secs(autosave.saved_at)
                }),
            };
            since.then(|| crate::files::shown_path(p))
        });
        let untitled = autosave.project.is_none();
        self.replace_project(autosave.document, autosave.project);
        // An untitled project keeps the name and folder its file gave it.
        if let Some(named) = autosave.named_after.filter(|_| untitled) {
            self.name_hint = Some(named.name);
            self.hint_folder = named.folder.map(std::path::PathBuf::from);
        }
        if changed.is_some() {
            // A stamp no file has: the first save of the project file warns.
            self.disk = Some((None, u64::MAX));
        }
        self.editor.mark_modified();
        let kept = self.write_autosave_now().err();
        if kept.is_none() && self.autosave.path.as_ref() != Some(&path) {
            files::remove_autosave(&path);
        }
        if let (Some(file), None) = (&changed, &kept) {
            self.set_status(
                format!(
                    "Recovered the autosaved work (not saved yet); {file} changed on disk after \
                     that work was done: the first save asks before it overwrites it"
                ),
                true,
            );
            return;
        }
        match kept {
            None => self.set_status("Recovered the autosaved work (not saved yet)", false),
            Some(why) => self.set_status(
                format!(
                    "Recovered the autosaved work (not saved yet); its autosave {} is kept, as \
                     a new one could not be written ({why})",
                    crate::files::shown_path(&path)
                ),
                true,
            ),
        }
    }

    fn recovery_ui(&mut self, ctx: &egui::Context) {
        // Autosaves that could not be read are reported together, each by name.
        let unreadable: Vec<String> = self
            .recovery
            .iter()
            .filter_map(|f| match f {
                Found::KeptAside { kept, reason } => {
                    Some(format!("{} ({reason})", crate::files::shown_path(kept)))
                }
                Found::Usable { .. } => None,
            })
            .collect();
        if !unreadable.is_empty() {
            self.recovery.retain(|f| matches!(f, Found::Usable { .. }));
            self.set_status(
                if unreadable.len() == 1 {
                    format!(
                        "An autosave could not be read; it was kept as {}",
                        unreadable[0]
                    )
                } else {
                    format!(
                        "{} autosaves could not be read; they were kept as {}",
                        unreadable.len(),
                        unreadable.join(", ")
                    )
                },
                true,
            );
        }
        let count = self.recovery.len();
        let Some(Found::Usable { path, autosave }) = self.recovery.first().cloned() else {
            return;
        };
        let when = files::age_of(autosave.saved_at);
        let what = holds(&autosave.document.document);
        let mut choice = None;
        let discarding = self.recovery_discard;
        let tabs = widgets::take_tabs(ctx);
        egui::Modal::new(egui::Id::unique("recover autosave")).show(ctx, |ui| {
            ui.heading(if count > 1 {
                format!("Recover unsaved work? (1 of {count})")
            } else {
                "Recover unsaved work?".to_owned()
            });
            ui.label(format!(
                "An editor ended without saving its work on {}; it was autosaved {when}. It \
                 holds {what}.",
                autosave
                    .project
                    .as_ref()
                    .map(|p| format!("the project {}", crate::files::shown_path(p)))
                    .unwrap_or_else(|| "an untitled project".to_owned())
            ));
            if discarding {
                ui.label("Discard this work for good? It cannot be recovered afterwards.");
            }
            // The keyboard starts on the choice that changes nothing (Later, or Back from the
            // discard question): Return takes it, Tab steps through the others.
            ui.horizontal(|ui| {
                let buttons: Vec<(egui::Response, Recovery)> = if discarding {
                    vec![
                        (ui.button("Discard it"), Recovery::Discard),
                        (ui.button("Back"), Recovery::Back),
                    ]
                } else {
                    vec![
                        (ui.button("Recover"), Recovery::Recover),
                        (
                            ui.button("Later").on_hover_text(
                                "Keep it, and offer it again when the editor next starts",
                            ),
                            Recovery::Later,
                        ),
                        (ui.button("Discard…"), Recovery::AskDiscard),
                    ]
                };
                choice = widgets::chosen(ui, buttons, 1, tabs);
            });
        });
        // Escape keeps the work for later, or leaves the discard question: nothing is lost (a
        // click beside the question does nothing, as before).
        if choice.is_none() && ctx.input(|i| i.key_pressed(egui::Key::Escape)) {
            choice = Some(if discarding {
                Recovery::Back
            } else {
                Recovery::Later
            });
        }
        match choice {
            // Recovering replaces the document: unsaved work in it (another recovered one) is
            // asked about first.
            Some(Recovery::Recover) if self.editor.is_modified() => {
                self.confirm = Some(MenuAction::RecoverAutosave);
            }
            Some(Recovery::Recover) => self.recover_first(),
            Some(Recovery::Later) => {
                self.recovery.remove(0);
                self.set_status(
                    format!(
                        "Kept the autosaved work for later: {} (offered again at the next start)",
                        crate::files::shown_path(&path)
                    ),
                    false,
                );
            }
            Some(Recovery::AskDiscard) => self.recovery_discard = true,
            Some(Recovery::Back) => self.recovery_discard = false,
            Some(Recovery::Discard) => {
                self.recovery_discard = false;
                self.recovery.remove(0);
                files::remove_autosave(&path);
            }
            None => {}
        }
    }
}

/// What the recovery offer's buttons chose.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Recovery {
    Recover,
    Later,
    AskDiscard,
    Back,
    Discard,
}

/// What an autosaved document holds, in a few words: "2 curves (120 points), 3 schemes and a
/// 6×6 net".
fn holds(d: &crate::document::Document) -> String {
    let points: usize = d.curves.iter().map(|c| c.points.len()).sum();
    let curves = widgets::count(d.curves.len(), "curve", "curves");
    let points = widgets::count(points, "point", "points");
    let schemes = widgets::count(d.schemes.len(), "scheme", "schemes");
    let surface = match &d.surfaces.mesh {
        Some(m) => format!(
            "a mesh of {}",
            widgets::count(m.vertices.len(), "vertex", "vertices")
        ),
        None => format!("a {}×{} net", d.surfaces.net.rows, d.surfaces.net.cols),
    };
    format!("{curves} ({points}), {schemes} and {surface}")
}
