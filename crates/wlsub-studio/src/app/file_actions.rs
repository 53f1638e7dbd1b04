//! What the app does with files: opening and saving projects (and replacing the document by
//! one), the imports and exports of the workspaces, presets, and asking for a file (the
//! system dialog where it can be shown, the in-app one otherwise) and acting on the answer.

use std::path::{Path, PathBuf};

use crate::document::Workspace;
use crate::files::dialog::{
    DialogKind, FileDialog, FileFilter, FileRequest, NativeOutcome, native_dialog,
    native_dialog_expected,
};
use crate::files::{self, CurveFormat, Project, StartFile};
use crate::menu::MenuAction;
use crate::presets;

use super::{FilePurpose, StudioApp};

impl StudioApp {
    pub(super) fn replace_project(&mut self, project: Project, path: Option<PathBuf>) {
        let Project { document, view } = project;
        self.editor.reset(document);
        self.workspace = view.workspace;
        self.curves.reset(self.editor.document(), view.camera_2d);
        self.surfaces.reset(view.camera_3d);
        self.set_project_path(path);
        self.name_hint = None;
        self.hint_folder = None;
        self.preset_about = None;
        self.autosave.written_revision = self.editor.revision();
        self.autosave.dirty_since = None;
    }

    /// Opens a project file (or a preset file) at once, without asking about unsaved work; a
    /// bad file leaves the document untouched and says why.
    pub fn open_path(&mut self, path: &Path) -> bool {
        match files::open_project(path) {
            Ok(project) => {
                self.replace_project(project, Some(path.to_path_buf()));
                self.set_status(format!("Opened {}", crate::files::shown_path(path)), false);
                true
            }
            Err(e) => {
                self.set_status(format!("Could not open: {e}"), true);
                false
            }
        }
    }

    /// Opens a project of File › Open recent; one that is no longer there is taken off the
    /// list, saying so.
    pub fn open_recent(&mut self, path: &Path) -> bool {
        if path.exists() {
            return self.open_path(path);
        }
        if let Some(list) = &self.config.recent_files {
            match files::forget_recent(list, path) {
                Ok(left) => self.recent_files = left,
                Err(e) => {
                    super::recent_list_failed(list, &e);
                    self.recent_files.retain(|f| f != path);
                }
            }
        }
        self.set_status(
            format!(
                "Could not open {}: it is no longer there (moved or deleted); it is off the recent list now",
                crate::files::shown_path(path)
            ),
            true,
        );
        false
    }

    /// Empties File › Open recent.
    pub fn clear_recent(&mut self) {
        if let Some(list) = &self.config.recent_files
            && let Err(e) = files::clear_recent(list)
        {
            self.set_status(
                format!(
                    "Could not clear the recent list {}: {e}",
                    crate::files::shown_path(list)
                ),
                true,
            );
            return;
        }
        self.recent_files.clear();
        self.set_status("The list of recent projects is empty", false);
    }

    /// Saves the project to `path` (atomically) and makes it the project's file. If the
    /// project's own file changed on disk since it was opened or saved here (another program,
    /// another editor), the save is refused and the editor asks whether to overwrite it, save
    /// under another name, or cancel ([`StudioApp::asking_about_a_changed_file`]).
    pub fn save_to(&mut self, path: &Path) -> bool {
        let own_file = self.project_path.as_deref() == Some(path);
        // A file replaced by a folder (or anything else) is no conflict to overwrite: the save
        // below fails and says what the path is now.
        let is_file = std::fs::metadata(path).is_ok_and(|m| m.is_file());
        // The file it was opened from or saved to is gone (moved or deleted meanwhile), or
        // someone else wrote it: asked, not written there (again) without a word.
        let gone = matches!(
            std::fs::symlink_metadata(path),
            Err(e) if e.kind() == std::io::ErrorKind::NotFound
        );
        let changed = is_file
            && self
                .disk
                .is_some_and(|then| super::disk_stamp(path).is_some_and(|now| now != then));
        let conflict = if gone && self.disk.is_some() {
            Some("was moved or deleted")
        } else if changed {
            Some("changed on disk")
        } else {
            None
        };
        if own_file
            && !self.overwrite_changed
            && let Some(what) = conflict
        {
            self.disk_conflict = Some((path.to_path_buf(), None));
            self.set_status(
                format!(
                    "Not saved: {} {what} since it was opened or saved here",
                    crate::files::shown_path(path)
                ),
                true,
            );
            return false;
        }
        match files::save_project(path, &self.project()) {
            Ok(()) => {
                self.editor.mark_saved();
                self.set_project_path(Some(path.to_path_buf()));
                if let Some(a) = &self.autosave.path {
                    files::remove_autosave(a);
                }
                self.autosave.written_revision = self.editor.revision();
                self.autosave.dirty_since = None;
                self.set_status(format!("Saved {}", crate::files::shown_path(path)), false);
                true
            }
            Err(e) => {
                self.set_status(format!("Could not save: {e}"), true);
                false
            }
        }
    }

    /// Replaces the active curve's points by those of a CSV file (one undo step).
    pub fn import_csv(&mut self, path: &Path) -> bool {
        let r = self.curves.import_csv(&mut self.editor, path);
        self.report(r)
    }

    /// Replaces the active curve by the control polygon of an SVG path (one undo step).
    pub fn import_svg(&mut self, path: &Path) -> bool {
        let curve = self.curves.selection.active_curve;
        let r = crate::curves::precise::import_svg(&mut self.editor, curve, path);
        if r.is_ok() {
            self.curves.selection.points.clear();
            self.curves.fit_pending = true;
        }
        self.report(r)
    }

    /// Exports the refined active curve of scheme `scheme`.
    pub fn export_curve(&mut self, path: &Path, scheme: usize, format: CurveFormat) -> bool {
        let r = self
            .curves
            .export_curve(self.editor.document(), path, scheme, format);
        self.report(r)
    }

    /// Exports the refined surface of scheme `scheme` and the control net as OBJ.
    pub fn export_surface(&mut self, path: &Path, scheme: usize) -> bool {
        let r = self
            .surfaces
            .export_surface(self.editor.document(), path, scheme);
        self.report(r)
    }

    /// Makes an OBJ polygon mesh the control of the surface workspace, and shows it.
    pub fn import_mesh_obj(&mut self, path: &Path) -> bool {
        let r = self.surfaces.import_mesh_obj(&mut self.editor, path);
        if r.is_ok() {
            self.workspace = Workspace::Surfaces;
            self.surfaces.forget_vertex();
            self.name_after(path);
        }
        self.report(r)
    }

    /// Replaces the control net by an OBJ quad grid, and shows it.
    pub fn import_net_obj(&mut self, path: &Path) -> bool {
        let r = self.surfaces.import_net_obj(&mut self.editor, path);
        if r.is_ok() {
            self.workspace = Workspace::Surfaces;
            self.surfaces.forget_vertex();
            self.name_after(path);
        }
        self.report(r)
    }

    /// An untitled project takes the name and folder of the file imported into it, for Save
    /// and the exports to propose (a project with a file keeps its own).
    fn name_after(&mut self, path: &Path) {
        if self.project_path.is_some() {
            return;
        }
        self.name_hint = path
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .filter(|s| !s.is_empty());
        // `wlsub points.csv` names a file in the current folder: its folder is that one.
        self.hint_folder = std::path::absolute(path)
            .ok()
            .and_then(|p| p.parent().map(Path::to_path_buf));
    }

    /// Replaces the control net by CSV points (row-major) read as `rows` rows, and shows it; a
    /// count that is not a square asks for the rows.
    pub fn import_net_csv(&mut self, path: &Path, rows: Option<usize>) -> bool {
        match self.surfaces.import_net_csv(&mut self.editor, path, rows) {
            Ok(Some(m)) => {
                self.workspace = Workspace::Surfaces;
                self.surfaces.forget_vertex();
                self.name_after(path);
                self.report(Ok(m))
            }
            Ok(None) => false,
            Err(m) => self.report(Err(m)),
        }
    }

    /// Starts a new project from an OBJ mesh, CSV points or an SVG path (`wlsub FILE`): the
    /// file imported into the built-in example as its menu item imports it, with no undo step
    /// back to the example, unsaved (the file itself is unchanged), its default project and
    /// export names taken from the file's. Three-column CSV is a control net, two-column a
    /// curve. Fails with the import's reason.
    pub(crate) fn start_from(&mut self, path: &Path, kind: StartFile) -> Result<(), String> {
        // A named pipe would block its opening before the window ever shows.
        if let Some(why) = files::not_a_file(path) {
            self.set_status(format!("Could not import: {why}"), true);
            return Err(format!("Could not import: {why}"));
        }
        let done = match kind {
            StartFile::Obj => self.import_mesh_obj(path),
            StartFile::Svg => self.import_svg(path),
            StartFile::Csv => match files::csv_dimension(path) {
                Ok(2) => self.import_csv(path),
                Ok(_) => match self.surfaces.import_net_csv(&mut self.editor, path, None) {
                    Ok(Some(m)) => {
                        self.workspace = Workspace::Surfaces;
                        self.report(Ok(m))
                    }
                    // Not a square: the shape is asked for, and imported when given.
                    Ok(None) => {
                        self.workspace = Workspace::Surfaces;
                        true
                    }
                    Err(m) => self.report(Err(m)),
                },
                Err(e) => self.report(Err(format!("Could not import: {e}"))),
            },
        };
        if !done {
            return Err(self.status.as_ref().map_or_else(
                || format!("{} could not be read", crate::files::shown_path(path)),
                |s| s.text.clone(),
            ));
        }
        let document = self.editor.document().clone();
        self.editor.reset(document);
        self.autosave.written_revision = self.editor.revision();
        self.autosave.dirty_since = None;
        self.name_after(path);
        Ok(())
    }

    /// Asks for a PNG of the views, written to `path` once the next frame is rendered (as a
    /// picture: without the selection and hover marks).
    pub fn export_png(&mut self, ctx: &egui::Context, path: &Path) {
        self.curves.picture = true;
        self.surfaces.picture = true;
        self.pending_png = Some(path.to_path_buf());
        ctx.request_repaint();
    }

    /// Loads a built-in preset at once, without asking about unsaved work.
    pub fn load_preset(&mut self, name: &str) -> bool {
        match presets::load_preset(name) {
            Ok(project) => {
                self.replace_project(project, None);
                let name = presets::preset_name(name).unwrap_or(name);
                self.name_hint = Some(name.to_owned());
                self.preset_loaded(name);
                true
            }
            Err(e) => {
                self.set_status(e.to_string(), true);
                false
            }
        }
    }

    /// A default export name from the project and the scheme: `torus-WLS-inverse.obj`.
    pub(super) fn export_name(&self, scheme: Option<&str>, extension: &str) -> String {
        let project = self
            .project_path
            .as_ref()
            .and_then(|p| p.file_stem())
            .map(|s| s.to_string_lossy().into_owned())
            .or_else(|| self.name_hint.clone())
            .unwrap_or_else(|| "untitled".to_owned());
        files::default_export_name(&project, scheme, extension)
    }

    pub(super) fn ask_save_as(&mut self, ctx: &egui::Context, then: Option<MenuAction>) {
        let name = self
            .project_path
            .as_ref()
            .and_then(|p| p.file_name())
            .map(|n| n.to_string_lossy().into_owned())
            .or_else(|| self.name_hint.as_ref().map(|p| format!("{p}.json")))
            .unwrap_or_else(|| "untitled.json".to_owned());
        self.ask_file(
            ctx,
            FilePurpose::SaveProject { then },
            DialogKind::Save,
            "Save the project",
            vec![FileFilter::new("wlsub project", &["json"])],
            name,
        );
    }

    /// Asks for a file: the system dialog where it can be shown, the in-app one otherwise.
    pub(super) fn ask_file(
        &mut self,
        ctx: &egui::Context,
        purpose: FilePurpose,
        kind: DialogKind,
        title: &str,
        filters: Vec<FileFilter>,
        file_name: String,
    ) {
        // An untitled project saved for the first time goes beside the file it was started
        // from; else the folder this kind of file was last chosen in, else the project's.
        let source = self.hint_folder.clone().filter(|d| {
            self.project_path.is_none()
                && matches!(purpose, FilePurpose::SaveProject { .. })
                && d.is_dir()
        });
        let directory = source
            .or_else(|| self.last_folders[purpose.folder_kind()].clone())
            .filter(|d| d.is_dir())
            .or_else(|| {
                self.project_path
                    .as_ref()
                    .and_then(|p| p.parent())
                    .filter(|d| !d.as_os_str().is_empty())
                    .map(Path::to_path_buf)
            })
            .or_else(|| self.hint_folder.clone().filter(|d| d.is_dir()));
        let request = FileRequest {
            kind,
            title: title.to_owned(),
            filters,
            directory,
            file_name,
        };
        let native = !self.config.prefer_builtin_dialog && native_dialog_expected();
        if !self.config.prefer_builtin_dialog && !native && !self.told_no_native {
            self.told_no_native = true;
            eprintln!(
                "wlsub: no system file dialog here (no desktop portal, no zenity); using the built-in one"
            );
        }
        if native {
            match native_dialog(&request, &self.recent) {
                NativeOutcome::Chosen(path) => {
                    self.file_chosen(ctx, purpose, path);
                    return;
                }
                NativeOutcome::Cancelled => return,
                NativeOutcome::Unavailable => {
                    eprintln!(
                        "wlsub: the system file dialog could not be shown; using the built-in one"
                    );
                    self.set_status(
                        "The system file dialog could not be shown; using the built-in one",
                        false,
                    );
                }
            }
        }
        self.dialog = Some((FileDialog::new(request, &self.recent), purpose));
    }

    /// Does what the file was chosen for; whether it was done (a file that could not be read
    /// or written is not: the in-app dialog stays open on it, saying why). Only a folder that
    /// worked is remembered for the next dialog.
    pub(super) fn file_chosen(
        &mut self,
        ctx: &egui::Context,
        purpose: FilePurpose,
        path: PathBuf,
    ) -> bool {
        let kind = purpose.folder_kind();
        let done = match purpose {
            FilePurpose::OpenProject => self.open_path(&path),
            FilePurpose::SaveProject { then } => {
                let saved = self.save_to(&path);
                if saved && let Some(action) = then {
                    self.run_menu_action(ctx, action);
                } else if let Some((asked, follow)) = &mut self.disk_conflict
                    && *asked == path
                {
                    // Asked about the changed file: the dialog's work is done.
                    *follow = then;
                    return true;
                }
                saved
            }
            FilePurpose::ImportCsv => self.import_csv(&path),
            FilePurpose::ImportSvg => self.import_svg(&path),
            FilePurpose::ExportCurve { scheme, format } => {
                // The name's extension says the format (.svg, .csv, .txt, .obj).
                let format = CurveFormat::from_path(&path).unwrap_or(format);
                self.export_curve(&path, scheme, format)
            }
            FilePurpose::ExportSurface(scheme) => self.export_surface(&path, scheme),
            FilePurpose::ExportPng => {
                self.export_png(ctx, &path);
                true
            }
            FilePurpose::ImportNetObj => self.import_net_obj(&path),
            // A count that is no square asks for the rows next: that is done too.
            FilePurpose::ImportNetCsv => {
                self.import_net_csv(&path, None);
                true
            }
            FilePurpose::ImportMeshObj => self.import_mesh_obj(&path),
        };
        if done && let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
            self.recent.push(dir);
            self.last_folders[kind] = Some(dir.to_path_buf());
        }
        done
    }
}

/// Whether `path` is a file marked read-only (a save to it is refused; Save offers another
/// name instead).
pub(super) fn read_only(path: &Path) -> bool {
    std::fs::metadata(path).is_ok_and(|m| m.is_file() && m.permissions().readonly())
}
