//! The one place where what the user asks for is applied: the actions the panels and views
//! emit (commands, gestures, fitting the views) and the menu actions (from the menu bar and the
//! keyboard shortcuts), of which those that replace unsaved work ask first.

use egui::ViewportCommand;

use crate::action::Action;
use crate::document::{Command, Document, Workspace};
use crate::files::dialog::{DialogKind, FileFilter};
use crate::files::{CurveFormat, POINT_FILES, Project};
use crate::menu::MenuAction;

use super::{FilePurpose, StudioApp};

impl StudioApp {
    pub(super) fn handle_actions(&mut self, actions: Vec<Action>) {
        for action in actions {
            match action {
                Action::Apply(cmd) => {
                    self.apply(cmd);
                }
                Action::BeginGesture => self.editor.begin_gesture(),
                Action::EndGesture => self.editor.end_gesture(),
                Action::CancelGesture => self.editor.cancel_gesture(),
                Action::FitViews => self.fit_views(),
            }
        }
    }

    fn fit_views(&mut self) {
        self.curves.fit_pending = true;
        self.surfaces.fit_pending = true;
    }

    /// Whether `action` would replace the document, and so needs unsaved work saved first.
    pub(super) fn replaces_document(action: &MenuAction) -> bool {
        matches!(
            action,
            MenuAction::New
                | MenuAction::Open
                | MenuAction::OpenRecent(_)
                | MenuAction::Preset(_)
                | MenuAction::Quit
        )
    }

    /// Runs a menu action; one that replaces unsaved work asks first.
    pub fn menu_action(&mut self, ctx: &egui::Context, action: MenuAction) {
        if Self::replaces_document(&action) && self.editor.is_modified() && !self.allow_close {
            self.confirm = Some(action);
            return;
        }
        self.run_menu_action(ctx, action);
    }

    pub(super) fn run_menu_action(&mut self, ctx: &egui::Context, action: MenuAction) {
        match action {
            MenuAction::RecoverAutosave => self.recover_first(),
            MenuAction::New => {
                self.replace_project(Project::new(Document::empty(), self.workspace), None);
                let hint = match self.workspace {
                    Workspace::Curves => "click in the view to add points",
                    Workspace::Surfaces => {
                        "drag the net's vertices, or import a mesh or a net from the File menu"
                    }
                };
                self.set_status(format!("New project: {hint}"), false);
            }
            MenuAction::Open => self.ask_file(
                ctx,
                FilePurpose::OpenProject,
                DialogKind::Open,
                "Open a project",
                vec![FileFilter::new("wlsub project", &["json"])],
                String::new(),
            ),
            MenuAction::OpenRecent(path) => {
                self.open_recent(&path);
            }
            MenuAction::ClearRecent => self.clear_recent(),
            MenuAction::Save => match self.project_path.clone() {
                Some(path) => {
                    // A read-only project is saved under another name: the dialog asks it.
                    if !self.save_to(&path) && super::file_actions::read_only(&path) {
                        self.ask_save_as(ctx, None);
                    }
                }
                None => self.ask_save_as(ctx, None),
            },
            MenuAction::SaveAs => self.ask_save_as(ctx, None),
            MenuAction::ImportCsv => self.ask_file(
                ctx,
                FilePurpose::ImportCsv,
                DialogKind::Open,
                "Import points (CSV)",
                vec![FileFilter::new("points (CSV)", POINT_FILES)],
                String::new(),
            ),
            MenuAction::ImportSvg => self.ask_file(
                ctx,
                FilePurpose::ImportSvg,
                DialogKind::Open,
                "Import an SVG path",
                vec![FileFilter::new("SVG", &["svg", "txt"])],
                String::new(),
            ),
            MenuAction::Export { scheme, format } => {
                // A curve the scheme cannot refine is said at once, not after a file is chosen.
                let curve = self.curves.selection.active_curve;
                if let Some(e) = self
                    .curves
                    .cache
                    .refined(curve, scheme)
                    .and_then(|r| r.error.clone())
                {
                    self.set_status(format!("Could not export: {e}"), true);
                    return;
                }
                if let Some(c) = self
                    .editor
                    .document()
                    .curves
                    .get(curve)
                    .filter(|c| c.points.is_empty())
                {
                    self.set_status(
                        format!(
                            "Could not export: {} has no points (click in the view to add some)",
                            c.name
                        ),
                        true,
                    );
                    return;
                }
                let name = self.export_name(
                    self.editor
                        .document()
                        .schemes
                        .get(scheme)
                        .map(|s| s.name.as_str()),
                    format.extension(),
                );
                self.ask_file(
                    ctx,
                    FilePurpose::ExportCurve { scheme, format },
                    DialogKind::Save,
                    "Export the refined curve",
                    // The three formats in one filter (this one first, added to a name with
                    // none of them): a typed .svg or .csv exports as that.
                    vec![FileFilter::new("refined curve", &curve_extensions(format))],
                    name,
                );
            }
            MenuAction::ExportSelected => {
                let action = match self.workspace {
                    Workspace::Curves => MenuAction::Export {
                        scheme: self.curves.panel.selected_scheme,
                        format: CurveFormat::Obj,
                    },
                    Workspace::Surfaces => MenuAction::ExportSurface(self.surfaces.panel.selected),
                };
                self.run_menu_action(ctx, action);
            }
            MenuAction::ExportPng => {
                let name = self.export_name(None, "png");
                self.ask_file(
                    ctx,
                    FilePurpose::ExportPng,
                    DialogKind::Save,
                    "Export a PNG of the view",
                    vec![FileFilter::new("PNG image", &["png"])],
                    name,
                );
            }
            MenuAction::Preset(name) => {
                self.load_preset(name);
            }
            MenuAction::ExportSurface(scheme) => {
                if let Some(why) = self.surfaces.export_refusal(self.editor.document(), scheme) {
                    self.set_status(why, true);
                    return;
                }
                let name = self.export_name(
                    self.editor
                        .document()
                        .surfaces
                        .schemes
                        .get(scheme)
                        .map(|s| s.name.as_str()),
                    "obj",
                );
                self.ask_file(
                    ctx,
                    FilePurpose::ExportSurface(scheme),
                    DialogKind::Save,
                    "Export the refined surface",
                    vec![FileFilter::new("OBJ", &["obj"])],
                    name,
                );
            }
            MenuAction::ImportNetObj => self.ask_file(
                ctx,
                FilePurpose::ImportNetObj,
                DialogKind::Open,
                "Import a control net (OBJ quad grid)",
                vec![FileFilter::new("OBJ quad grid", &["obj"])],
                String::new(),
            ),
            MenuAction::ImportMeshObj => self.ask_file(
                ctx,
                FilePurpose::ImportMeshObj,
                DialogKind::Open,
                "Import a control mesh (OBJ polygons)",
                vec![FileFilter::new("OBJ mesh", &["obj"])],
                String::new(),
            ),
            MenuAction::ImportNetCsv => self.ask_file(
                ctx,
                FilePurpose::ImportNetCsv,
                DialogKind::Open,
                "Import a control net (CSV, row-major)",
                vec![FileFilter::new("net points (CSV)", POINT_FILES)],
                String::new(),
            ),
            MenuAction::Undo => self.undo(),
            MenuAction::Redo => self.redo(),
            // The selection is of curve points: from the Surfaces tab the keys would reach
            // into the hidden curves.
            MenuAction::DeleteSelection | MenuAction::SelectAll
                if self.workspace != Workspace::Curves => {}
            MenuAction::DeleteSelection => self.delete_selection(),
            MenuAction::SelectAll => self.curves.select_all(self.editor.document()),
            MenuAction::ClearSelection => {
                if !self.curves.is_moving_points() {
                    self.curves.selection.points.clear();
                }
            }
            MenuAction::Quit => {
                self.allow_close = true;
                ctx.send_viewport_cmd(ViewportCommand::Close);
            }
            MenuAction::Workspace(w) => {
                if self.workspace != w {
                    self.workspace = w;
                    if w == Workspace::Surfaces {
                        self.surfaces.cache.update(self.editor.document(), false);
                    }
                }
            }
            MenuAction::FitViews => self.fit_views(),
            MenuAction::PreferBuiltinDialog(on) => self.config.prefer_builtin_dialog = on,
        }
    }

    fn delete_selection(&mut self) {
        let selection = &mut self.curves.selection;
        if selection.points.is_empty() {
            return;
        }
        let points: Vec<(usize, usize)> = selection.points.iter().copied().collect();
        let n = points.len();
        if self.apply(Command::DeletePoints { points }) {
            self.curves.selection.points.clear();
            self.set_status(
                format!("Deleted {n} point{}", if n == 1 { "" } else { "s" }),
                false,
            );
        }
    }
}

/// The curve export extensions, `first`'s first.
fn curve_extensions(first: CurveFormat) -> Vec<&'static str> {
    let mut all = vec![first.extension()];
    all.extend(
        [CurveFormat::Obj, CurveFormat::Csv, CurveFormat::Svg]
            .into_iter()
            .filter(|&f| f != first)
            .map(CurveFormat::extension),
    );
    all
}
