//! The frame of the editor: menus, the workspace tabs, the status bar, and the routing of what
//! the user asks for to the workspaces, the files and the editor. Nothing the user made is
//! discarded without asking, and every file operation reports in the status bar.

use std::path::{Path, PathBuf};
use std::time::Duration;

use egui::{Rect, RichText, ViewportCommand};

use crate::action::Action;
use crate::curves::CurvesWorkspace;
use crate::curves::cache::RefineCache;
use crate::curves::view::Selection;
use crate::document::{Command, Document, ViewState, Workspace};
use crate::editor::Editor;
use crate::files::dialog::{
    DialogKind, DialogOutcome, FileDialog, FileFilter, FileRequest, NativeOutcome, RecentFolders,
    native_dialog, native_dialog_expected,
};
use crate::files::{self, CurveFormat, Found, Project};
use crate::menu::{self, MenuAction, MenuState};
use crate::shots::PendingShot;
use crate::surfaces::SurfacesWorkspace;
use crate::surfaces::cache::SurfaceCache;
use crate::widgets::{self, ERROR_COLOR, SaveChoice};
use crate::{StudioError, StudioOptions, presets};

/// How often unsaved work is written to the recovery file.
pub const AUTOSAVE_INTERVAL: Duration = Duration::from_secs(30);

/// How long a status message stays (errors twice as long).
pub const STATUS_SECONDS: f64 = 8.0;

/// Settings of the app that the binary leaves at their defaults and tests change.
#[derive(Clone, Debug)]
pub struct AppConfig {
    /// The folder of autosave files (None: no autosave, no recovery).
    pub autosave_dir: Option<PathBuf>,
    /// Whether to offer autosaves of editors that ended without saving.
    pub offer_recovery: bool,
    /// Use the in-app file dialog even where the system's can be shown.
    pub prefer_builtin_dialog: bool,
    /// How long unsaved work waits before it is autosaved.
    pub autosave_interval: Duration,
}

impl Default for AppConfig {
    fn default() -> Self {
        AppConfig {
            autosave_dir: files::default_autosave_dir(),
            offer_recovery: true,
            prefer_builtin_dialog: false,
            autosave_interval: AUTOSAVE_INTERVAL,
        }
    }
}

#[derive(Clone, Debug)]
struct Status {
    text: String,
    error: bool,
    /// When it was shown (egui time), set at the first frame that draws it.
    shown_at: Option<f64>,
}

/// What a chosen file is for.
#[derive(Clone, Debug, PartialEq)]
enum FilePurpose {
    OpenProject,
    SaveProject { then: Option<MenuAction> },
    ImportCsv,
    ImportSvg,
    ExportCurve { scheme: usize, format: CurveFormat },
    ExportSurface(usize),
    ExportPng,
    ImportNetObj,
    ImportNetCsv,
    ImportMeshObj,
}

/// The autosave of this editor: its file and what was last written to it.
struct Autosave {
    path: Option<PathBuf>,
    written_revision: u64,
    /// When the document first differed from what the file holds (egui time).
    dirty_since: Option<f64>,
}

/// The editor application.
pub struct StudioApp {
    editor: Editor,
    workspace: Workspace,
    curves: CurvesWorkspace,
    surfaces: SurfacesWorkspace,
    gpu: Option<String>,
    status: Option<Status>,
    project_path: Option<PathBuf>,
    config: AppConfig,
    autosave: Autosave,
    recovery: Vec<Found>,
    dialog: Option<(FileDialog, FilePurpose)>,
    recent: RecentFolders,
    /// An action waiting for Save / Discard / Cancel because there is unsaved work.
    confirm: Option<MenuAction>,
    /// Whether the terminal was told that there is no system file dialog.
    told_no_native: bool,
    screenshot_after: Option<(PathBuf, u32)>,
    screenshot_mode: bool,
    pending_shot: Option<PendingShot>,
    /// A PNG export to take at the next frame, drawn as a picture.
    pending_png: Option<PathBuf>,
    frame: u64,
    title: String,
    allow_close: bool,
    menu_actions: Vec<MenuAction>,
}

impl StudioApp {
    /// Creates the app as the binary does (autosave in the user's state folder).
    pub fn new(
        cc: &eframe::CreationContext<'_>,
        options: StudioOptions,
    ) -> Result<Self, StudioError> {
        Self::with_config(cc, options, AppConfig::default())
    }

    /// Creates the app with explicit settings (tests turn autosave off or point it elsewhere).
    pub fn with_config(
        cc: &eframe::CreationContext<'_>,
        options: StudioOptions,
        config: AppConfig,
    ) -> Result<Self, StudioError> {
        let (project, project_path) = initial_project(&options)?;
        let gpu = cc.wgpu_render_state.as_ref().map(crate::gpu::register);
        let mut app = StudioApp::from_project(project, config, gpu);
        app.set_project_path(project_path);
        app.screenshot_mode = options.screenshot.is_some();
        app.screenshot_after = options.screenshot;
        if app.screenshot_mode {
            app.autosave.path = None;
        } else if app.config.offer_recovery
            && let Some(dir) = &app.config.autosave_dir
        {
            app.recovery = files::find_orphans(dir);
        }
        if app.gpu.is_none() {
            app.set_status(
                "No wgpu render state: the views are drawn with egui's painter (slower for large curves)",
                false,
            );
        }
        Ok(app)
    }

    fn from_project(project: Project, config: AppConfig, gpu: Option<String>) -> Self {
        let Project { document, view } = project;
        let mut curves = CurvesWorkspace::new(&document);
        curves.reset(&document, view.camera_2d);
        let mut surfaces = SurfacesWorkspace::default();
        surfaces.reset(view.camera_3d);
        let editor = Editor::new(document);
        let autosave = Autosave {
            path: None,
            written_revision: editor.revision(),
            dirty_since: None,
        };
        let mut app = StudioApp {
            editor,
            workspace: view.workspace,
            curves,
            surfaces,
            gpu,
            status: None,
            project_path: None,
            config,
            autosave,
            recovery: Vec::new(),
            dialog: None,
            recent: RecentFolders::default(),
            confirm: None,
            told_no_native: false,
            screenshot_after: None,
            screenshot_mode: false,
            pending_shot: None,
            pending_png: None,
            frame: 0,
            title: String::new(),
            allow_close: false,
            menu_actions: Vec::new(),
        };
        app.set_project_path(None);
        app
    }

    /// The editor (document and history).
    pub fn editor(&self) -> &Editor {
        &self.editor
    }

    /// The current document.
    pub fn document(&self) -> &Document {
        self.editor.document()
    }

    /// The workspace shown.
    pub fn workspace(&self) -> Workspace {
        self.workspace
    }

    /// The refinement results of the current document.
    pub fn cache(&self) -> &RefineCache {
        &self.curves.cache
    }

    /// The refined surfaces of the current document.
    pub fn surface_cache(&self) -> &SurfaceCache {
        &self.surfaces.cache
    }

    /// Which control-net vertices the shaded surface hid in 3D view `view`, as last drawn.
    pub fn hidden_net_vertices(&self, view: usize) -> &[bool] {
        self.surfaces.hidden_vertices(view)
    }

    /// The screen position of control-net vertex `index` in 3D view `view`, as last drawn.
    pub fn net_vertex_to_screen(&self, view: usize, index: usize) -> Option<egui::Pos2> {
        let p = self
            .editor
            .document()
            .surfaces
            .control_points()
            .get(index)?;
        self.world3_to_screen(view, *p)
    }

    /// The screen position of world point `p` in 3D view `view`, as last drawn.
    pub fn world3_to_screen(&self, view: usize, p: [f64; 3]) -> Option<egui::Pos2> {
        self.surfaces
            .world3_to_screen(self.editor.document(), view, p)
    }

    /// The screen rectangle of 3D view `view`, as last drawn.
    pub fn view3d_rect(&self, view: usize) -> Option<Rect> {
        self.surfaces.view_rect(view)
    }

    /// The screen position of world point `p` in view `view`, as last drawn.
    pub fn world_to_screen(&self, view: usize, p: [f64; 2]) -> Option<egui::Pos2> {
        self.curves.world_to_screen(self.editor.document(), view, p)
    }

    /// The screen rectangle of view `view`, as last drawn.
    pub fn view_rect(&self, view: usize) -> Option<Rect> {
        self.curves.view_rect(view)
    }

    /// Whether a scheme analysis is still running in the background.
    pub fn analysis_pending(&self) -> bool {
        self.curves.cache.analysis_pending() || self.surfaces.cache.analysis_pending()
    }

    /// The selected control points.
    pub fn selection(&self) -> &Selection {
        &self.curves.selection
    }

    /// The scheme shown in the panel.
    pub fn selected_scheme(&self) -> usize {
        self.curves.panel.selected_scheme
    }

    /// Shows scheme `scheme` in the panel.
    pub fn select_scheme(&mut self, scheme: usize) {
        self.curves.panel.selected_scheme = scheme;
    }

    /// Why the panel's draft of scheme `scheme` is not applied, if it is not.
    pub fn scheme_draft_error(&self, scheme: usize) -> Option<&str> {
        self.curves.panel.draft_error(scheme)
    }

    /// The status-bar message and whether it reports an error.
    pub fn status(&self) -> Option<(&str, bool)> {
        self.status.as_ref().map(|s| (s.text.as_str(), s.error))
    }

    /// The GPU adapter the views render with, or None when egui's painter draws them.
    pub fn gpu_adapter(&self) -> Option<&str> {
        self.gpu.as_deref()
    }

    /// The project file, if the document has one.
    pub fn project_path(&self) -> Option<&Path> {
        self.project_path.as_deref()
    }

    /// Whether an autosave is being offered for recovery.
    pub fn recovery_offered(&self) -> bool {
        self.recovery
            .iter()
            .any(|f| matches!(f, Found::Usable { .. }))
    }

    /// The autosave file this editor writes, if it autosaves.
    pub fn autosave_path(&self) -> Option<&Path> {
        self.autosave.path.as_deref()
    }

    /// Whether the in-app file dialog is open.
    pub fn file_dialog_open(&self) -> bool {
        self.dialog.is_some()
    }

    /// Whether the editor is asking whether to save unsaved work.
    pub fn asking_to_save(&self) -> bool {
        self.confirm.is_some()
    }

    /// The project as it would be saved now: the document and the view state.
    pub fn project(&self) -> Project {
        Project {
            document: self.editor.document().clone(),
            view: ViewState {
                workspace: self.workspace,
                camera_2d: self.curves.saved_camera(),
                camera_3d: self.surfaces.saved_camera(),
            },
        }
    }

    fn set_status(&mut self, text: impl Into<String>, error: bool) {
        self.status = Some(Status {
            text: widgets::display_text(&text.into()),
            error,
            shown_at: None,
        });
    }

    fn report(&mut self, result: Result<String, String>) -> bool {
        match result {
            Ok(m) => {
                self.set_status(m, false);
                true
            }
            Err(m) => {
                self.set_status(m, true);
                false
            }
        }
    }

    fn set_project_path(&mut self, path: Option<PathBuf>) {
        let new_slot = self
            .config
            .autosave_dir
            .as_ref()
            .map(|dir| files::autosave_path(dir, path.as_deref()));
        if new_slot != self.autosave.path
            && let Some(old) = self.autosave.path.take()
        {
            files::remove_autosave(&old);
            // The new file holds nothing yet.
            self.autosave.written_revision = u64::MAX;
        }
        self.autosave.path = new_slot;
        self.project_path = path;
    }

    /// Applies a command as the UI would (one undo step), reporting a refusal in the status bar.
    pub fn apply(&mut self, command: Command) -> bool {
        match self.editor.apply(command) {
            Ok(()) => {
                self.curves.panel.refused = None;
                true
            }
            Err(e) => {
                let text = widgets::display_text(&e.to_string());
                self.curves.panel.refused = Some(text.clone());
                self.set_status(text, true);
                false
            }
        }
    }

    /// Undoes the last edit.
    pub fn undo(&mut self) {
        if self.editor.undo() {
            self.set_status("Undone", false);
        } else {
            self.set_status("Nothing to undo", false);
        }
    }

    /// Redoes the last undone edit.
    pub fn redo(&mut self) {
        if self.editor.redo() {
            self.set_status("Redone", false);
        } else {
            self.set_status("Nothing to redo", false);
        }
    }

    fn replace_project(&mut self, project: Project, path: Option<PathBuf>) {
        let Project { document, view } = project;
        self.editor.reset(document);
        self.workspace = view.workspace;
        self.curves.reset(self.editor.document(), view.camera_2d);
        self.surfaces.reset(view.camera_3d);
        self.set_project_path(path);
        self.autosave.written_revision = self.editor.revision();
        self.autosave.dirty_since = None;
    }

    /// Opens a project file (or a preset file) at once, without asking about unsaved work; a
    /// bad file leaves the document untouched and says why.
    pub fn open_path(&mut self, path: &Path) -> bool {
        match files::open_project(path) {
            Ok(project) => {
                self.replace_project(project, Some(path.to_path_buf()));
                self.set_status(format!("Opened {}", path.display()), false);
                true
            }
            Err(e) => {
                self.set_status(format!("Could not open: {e}"), true);
                false
            }
        }
    }

    /// Saves the project to `path` (atomically) and makes it the project's file.
    pub fn save_to(&mut self, path: &Path) -> bool {
        match files::save_project(path, &self.project()) {
            Ok(()) => {
                self.editor.mark_saved();
                self.set_project_path(Some(path.to_path_buf()));
                if let Some(a) = &self.autosave.path {
                    files::remove_autosave(a);
                }
                self.autosave.written_revision = self.editor.revision();
                self.autosave.dirty_since = None;
                self.set_status(format!("Saved {}", path.display()), false);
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
        }
        self.report(r)
    }

    /// Replaces the control net by an OBJ quad grid.
    pub fn import_net_obj(&mut self, path: &Path) -> bool {
        let r = self.surfaces.import_net_obj(&mut self.editor, path);
        self.report(r)
    }

    /// Replaces the control net by CSV points (row-major) read as `rows` rows; a count that is
    /// not a square asks for the rows.
    pub fn import_net_csv(&mut self, path: &Path, rows: Option<usize>) -> bool {
        match self.surfaces.import_net_csv(&mut self.editor, path, rows) {
            Ok(Some(m)) => self.report(Ok(m)),
            Ok(None) => false,
            Err(m) => self.report(Err(m)),
        }
    }

    /// Asks for a PNG of the views, written to `path` once the next frame is rendered (as a
    /// picture: without the selection and hover marks).
    pub fn export_png(&mut self, ctx: &egui::Context, path: &Path) {
        self.curves.picture = true;
        self.pending_png = Some(path.to_path_buf());
        ctx.request_repaint();
    }

    /// Loads a built-in preset at once, without asking about unsaved work.
    pub fn load_preset(&mut self, name: &str) -> bool {
        match presets::load_preset(name) {
            Ok(project) => {
                self.replace_project(project, None);
                self.set_status(format!("Loaded preset {name}"), false);
                true
            }
            Err(e) => {
                self.set_status(e.to_string(), true);
                false
            }
        }
    }

    fn request_shot(
        &mut self,
        ctx: &egui::Context,
        path: PathBuf,
        crop: Option<Rect>,
        then_close: bool,
    ) {
        self.pending_shot = Some(PendingShot::request(ctx, path, crop, then_close));
    }

    fn poll_shot(&mut self, ctx: &egui::Context) {
        let Some(shot) = &self.pending_shot else {
            return;
        };
        let Some(image) = shot.take(ctx) else {
            ctx.request_repaint();
            return;
        };
        let (path, then_close) = (shot.path.clone(), shot.then_close);
        self.pending_shot = None;
        self.curves.picture = false;
        match files::save_png(&path, &image) {
            Ok(()) => self.set_status(
                format!(
                    "Saved {}×{} PNG to {}",
                    image.size[0],
                    image.size[1],
                    path.display()
                ),
                false,
            ),
            Err(e) => self.set_status(format!("Could not save the PNG: {e}"), true),
        }
        if then_close {
            self.allow_close = true;
            ctx.send_viewport_cmd(ViewportCommand::Close);
        }
    }

    fn handle_actions(&mut self, actions: Vec<Action>) {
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
    fn replaces_document(action: &MenuAction) -> bool {
        matches!(
            action,
            MenuAction::New | MenuAction::Open | MenuAction::Preset(_) | MenuAction::Quit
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

    fn run_menu_action(&mut self, ctx: &egui::Context, action: MenuAction) {
        match action {
            MenuAction::New => {
                self.replace_project(Project::new(Document::empty(), self.workspace), None);
                self.set_status("New project: click in the view to add points", false);
            }
            MenuAction::Open => self.ask_file(
                ctx,
                FilePurpose::OpenProject,
                DialogKind::Open,
                "Open a project",
                vec![FileFilter::new("wlsub project", &["json"])],
                String::new(),
            ),
            MenuAction::Save => match self.project_path.clone() {
                Some(path) => {
                    self.save_to(&path);
                }
                None => self.ask_save_as(ctx, None),
            },
            MenuAction::SaveAs => self.ask_save_as(ctx, None),
            MenuAction::ImportCsv => self.ask_file(
                ctx,
                FilePurpose::ImportCsv,
                DialogKind::Open,
                "Import points (CSV)",
                vec![FileFilter::new("points (CSV)", &["csv", "txt"])],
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
                    vec![FileFilter::new(format.extension(), &[format.extension()])],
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
                vec![FileFilter::new("net points (CSV)", &["csv", "txt"])],
                String::new(),
            ),
            MenuAction::Undo => self.undo(),
            MenuAction::Redo => self.redo(),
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

    /// A default export name from the project and the scheme: `torus-WLS-inverse.obj`.
    fn export_name(&self, scheme: Option<&str>, extension: &str) -> String {
        let project = self
            .project_path
            .as_ref()
            .and_then(|p| p.file_stem())
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| "untitled".to_owned());
        files::default_export_name(&project, scheme, extension)
    }

    fn ask_save_as(&mut self, ctx: &egui::Context, then: Option<MenuAction>) {
        let name = self
            .project_path
            .as_ref()
            .and_then(|p| p.file_name())
            .map(|n| n.to_string_lossy().into_owned())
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
    fn ask_file(
        &mut self,
        ctx: &egui::Context,
        purpose: FilePurpose,
        kind: DialogKind,
        title: &str,
        filters: Vec<FileFilter>,
        file_name: String,
    ) {
        let directory = self
            .project_path
            .as_ref()
            .and_then(|p| p.parent())
            .filter(|d| !d.as_os_str().is_empty())
            .map(Path::to_path_buf);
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

    fn file_chosen(&mut self, ctx: &egui::Context, purpose: FilePurpose, path: PathBuf) {
        if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
            self.recent.push(dir);
        }
        match purpose {
            FilePurpose::OpenProject => {
                self.open_path(&path);
            }
            FilePurpose::SaveProject { then } => {
                if self.save_to(&path)
                    && let Some(action) = then
                {
                    self.run_menu_action(ctx, action);
                }
            }
            FilePurpose::ImportCsv => {
                self.import_csv(&path);
            }
            FilePurpose::ImportSvg => {
                self.import_svg(&path);
            }
            FilePurpose::ExportCurve { scheme, format } => {
                self.export_curve(&path, scheme, format);
            }
            FilePurpose::ExportSurface(scheme) => {
                self.export_surface(&path, scheme);
            }
            FilePurpose::ExportPng => self.export_png(ctx, &path),
            FilePurpose::ImportNetObj => {
                self.import_net_obj(&path);
            }
            FilePurpose::ImportNetCsv => {
                self.import_net_csv(&path, None);
            }
            FilePurpose::ImportMeshObj => {
                self.import_mesh_obj(&path);
            }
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

    fn status_bar_ui(&mut self, ui: &mut egui::Ui) {
        let now = ui.input(|i| i.time);
        if let Some(s) = &mut self.status {
            let shown_at = *s.shown_at.get_or_insert(now);
            let life = if s.error {
                2.0 * STATUS_SECONDS
            } else {
                STATUS_SECONDS
            };
            let left = shown_at + life - now;
            if left <= 0.0 {
                self.status = None;
            } else {
                ui.ctx()
                    .request_repaint_after(Duration::from_secs_f64(left));
            }
        }
        ui.horizontal(|ui| {
            if let Some(s) = &self.status {
                if s.error {
                    ui.colored_label(ERROR_COLOR, &s.text);
                } else {
                    ui.label(&s.text);
                }
            }
            ui.with_layout(egui::Layout::right_to_left(egui::Align::Center), |ui| {
                let renderer = match &self.gpu {
                    Some(a) => format!("GPU: {a}"),
                    None => "egui painter (no wgpu)".to_owned(),
                };
                ui.label(RichText::new(renderer).weak());
                ui.separator();
                let refine = match self.workspace {
                    Workspace::Curves => self.curves.cache.last_update_time(),
                    Workspace::Surfaces => self.surfaces.cache.last_update_time(),
                };
                ui.label(
                    RichText::new(format!("refine {:.2} ms", refine.as_secs_f64() * 1e3)).weak(),
                );
                ui.separator();
                let file = match &self.project_path {
                    Some(p) => p.display().to_string(),
                    None => "unsaved project".to_owned(),
                };
                let modified = if self.editor.is_modified() {
                    " •"
                } else {
                    ""
                };
                ui.label(RichText::new(format!("{file}{modified}")).weak());
            });
        });
    }

    /// The modal dialogs: the file dialog, Save / Discard / Cancel, recovery.
    fn dialogs_ui(&mut self, ctx: &egui::Context) {
        if let Some((dialog, _)) = &mut self.dialog {
            match dialog.show(ctx) {
                DialogOutcome::Open => {}
                DialogOutcome::Cancelled => self.dialog = None,
                DialogOutcome::Chosen(path) => {
                    if let Some((_, purpose)) = self.dialog.take() {
                        self.file_chosen(ctx, purpose, path);
                    }
                }
            }
            return;
        }
        if let Some(action) = self.confirm.clone() {
            self.confirm_ui(ctx, action);
            return;
        }
        self.recovery_ui(ctx);
    }

    fn confirm_ui(&mut self, ctx: &egui::Context, action: MenuAction) {
        let what = match &action {
            MenuAction::Quit => "quitting",
            MenuAction::New => "starting a new project",
            MenuAction::Open => "opening another project",
            MenuAction::Preset(_) => "loading the preset",
            _ => "going on",
        };
        let name = self
            .project_path
            .as_ref()
            .and_then(|p| p.file_name())
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_else(|| "the untitled project".to_owned());
        match widgets::save_discard_cancel_ui(ctx, &name, what) {
            Some(SaveChoice::Save) => {
                self.confirm = None;
                match self.project_path.clone() {
                    Some(path) => {
                        if self.save_to(&path) {
                            self.run_menu_action(ctx, action);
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

    fn recovery_ui(&mut self, ctx: &egui::Context) {
        let Some(found) = self.recovery.first().cloned() else {
            return;
        };
        match found {
            Found::KeptAside { kept, reason } => {
                self.recovery.remove(0);
                self.set_status(
                    format!(
                        "An autosave could not be read ({reason}); it was kept as {}",
                        kept.display()
                    ),
                    true,
                );
            }
            Found::Usable { path, autosave } => {
                let when = files::age_of(autosave.saved_at);
                let mut choice = None;
                egui::Modal::new(egui::Id::unique("recover autosave")).show(ctx, |ui| {
                    ui.heading("Recover unsaved work?");
                    ui.label(format!(
                        "An editor ended without saving its work (autosaved {when}{}).",
                        autosave
                            .project
                            .as_ref()
                            .map(|p| format!(" (project {})", p.display()))
                            .unwrap_or_else(|| " (an untitled project)".to_owned())
                    ));
                    ui.horizontal(|ui| {
                        if ui.button("Recover").clicked() {
                            choice = Some(true);
                        }
                        if ui.button("Discard").clicked() {
                            choice = Some(false);
                        }
                    });
                });
                match choice {
                    Some(true) => {
                        self.recovery.remove(0);
                        let autosave = *autosave;
                        self.replace_project(autosave.document, autosave.project);
                        self.editor.mark_modified();
                        files::remove_autosave(&path);
                        self.set_status("Recovered the autosaved work (not saved yet)", false);
                    }
                    Some(false) => {
                        self.recovery.remove(0);
                        files::remove_autosave(&path);
                    }
                    None => {}
                }
            }
        }
    }

    /// Writes unsaved work to the autosave file once it has waited the interval, and schedules
    /// the frame that will do it.
    fn autosave_tick(&mut self, ctx: &egui::Context, now: f64) {
        let Some(path) = self.autosave.path.clone() else {
            return;
        };
        let revision = self.editor.revision();
        if !self.editor.is_modified() {
            if self.autosave.written_revision != revision {
                files::remove_autosave(&path);
                self.autosave.written_revision = revision;
            }
            self.autosave.dirty_since = None;
            return;
        }
        if self.autosave.written_revision == revision {
            return;
        }
        let since = *self.autosave.dirty_since.get_or_insert(now);
        let due = since + self.config.autosave_interval.as_secs_f64();
        if now < due {
            ctx.request_repaint_after(Duration::from_secs_f64(due - now));
            return;
        }
        match files::write_autosave(&path, &self.project(), self.project_path.as_deref()) {
            Ok(()) => {
                self.autosave.written_revision = revision;
                self.autosave.dirty_since = None;
            }
            Err(e) => {
                self.set_status(format!("Autosave failed: {e}"), true);
                self.autosave.dirty_since = Some(now);
            }
        }
    }

    fn update_title(&mut self, ctx: &egui::Context) {
        let name = self
            .project_path
            .as_ref()
            .and_then(|p| p.file_name())
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_else(|| "untitled".to_owned());
        let modified = if self.editor.is_modified() {
            " •"
        } else {
            ""
        };
        let title = format!("{name}{modified} — wlsub");
        if title != self.title {
            ctx.send_viewport_cmd(ViewportCommand::Title(title.clone()));
            self.title = title;
        }
    }

    fn modal_open(&self) -> bool {
        self.dialog.is_some() || self.confirm.is_some() || !self.recovery.is_empty()
    }
}

fn initial_project(options: &StudioOptions) -> Result<(Project, Option<PathBuf>), StudioError> {
    if let Some(path) = &options.project {
        let project = files::open_project(path).map_err(|e| StudioError::Open(e.to_string()))?;
        return Ok((project, Some(path.clone())));
    }
    if let Some(name) = &options.preset {
        return Ok((presets::load_preset(name)?, None));
    }
    Ok((Project::new(Document::example(), Workspace::Curves), None))
}

impl eframe::App for StudioApp {
    fn ui(&mut self, ui: &mut egui::Ui, _frame: &mut eframe::Frame) {
        let ctx = ui.ctx().clone();
        self.frame += 1;
        self.poll_shot(&ctx);
        if let Some(path) = self.pending_png.take() {
            let crop = match self.workspace {
                Workspace::Curves => self.curves.rect,
                Workspace::Surfaces => self.surfaces.rect,
            };
            self.request_shot(&ctx, path, crop, false);
        }

        if ui.input(|i| i.viewport().close_requested())
            && self.editor.is_modified()
            && !self.allow_close
            && !self.screenshot_mode
        {
            ctx.send_viewport_cmd(ViewportCommand::CancelClose);
            self.confirm = Some(MenuAction::Quit);
        }

        if !self.modal_open() {
            let keys = menu::shortcuts(&ctx);
            self.menu_actions.extend(keys);
        }
        let mut actions = Vec::new();

        egui::Panel::top("menu bar").show(ui, |ui| {
            let state = MenuState {
                document: self.editor.document(),
                workspace: self.workspace,
                can_undo: self.editor.can_undo(),
                can_redo: self.editor.can_redo(),
                has_selection: !self.curves.selection.points.is_empty(),
                prefer_builtin_dialog: self.config.prefer_builtin_dialog,
            };
            let chosen = menu::menu_bar_ui(ui, &state);
            self.menu_actions.extend(chosen);
        });
        egui::Panel::bottom("status bar").show(ui, |ui| self.status_bar_ui(ui));
        let surfaces = self.workspace == Workspace::Surfaces;
        let gpu = self.gpu.is_some();
        egui::Panel::left("scheme panel")
            .default_size(340.0)
            .show(ui, |ui| {
                egui::ScrollArea::vertical().show(ui, |ui| {
                    if surfaces {
                        self.surfaces
                            .panel_ui(ui, self.editor.document(), &mut actions);
                    } else {
                        self.curves
                            .panel_ui(ui, self.editor.document(), &mut actions);
                    }
                });
            });
        egui::CentralPanel::no_frame().show(ui, |ui| {
            if surfaces {
                self.surfaces
                    .views_ui(ui, self.editor.document(), gpu, &mut actions);
            } else {
                self.curves
                    .views_ui(ui, self.editor.document(), gpu, &mut actions);
            }
        });

        self.dialogs_ui(&ctx);
        if let Some(result) = self.surfaces.net_csv_dialog_ui(&ctx, &mut self.editor) {
            self.report(result);
        }

        let before = self.editor.revision();
        self.handle_actions(actions);
        for action in std::mem::take(&mut self.menu_actions) {
            self.menu_action(&ctx, action);
        }
        let live = self.curves.is_moving_points()
            || self.surfaces.is_moving_points()
            || self.editor.in_gesture();
        let mut recomputed = self.curves.cache.update(self.editor.document(), live);
        if self.workspace == Workspace::Surfaces {
            recomputed |= self.surfaces.cache.update(self.editor.document(), live);
        }
        self.curves.selection.sanitize(self.editor.document());
        let fit_pending = match self.workspace {
            Workspace::Curves => self.curves.fit_pending,
            Workspace::Surfaces => self.surfaces.fit_pending,
        };
        if recomputed || before != self.editor.revision() || fit_pending {
            ctx.request_repaint();
        }

        if self.analysis_pending() {
            ctx.request_repaint_after(Duration::from_millis(50));
        }
        let now = ui.input(|i| i.time);
        self.autosave_tick(&ctx, now);
        self.update_title(&ctx);

        if let Some((path, frames)) = self.screenshot_after.clone() {
            if self.pending_shot.is_none() && self.frame >= u64::from(frames.max(1)) {
                self.screenshot_after = None;
                self.request_shot(&ctx, path, None, true);
            } else {
                ctx.request_repaint();
            }
        }
    }

    fn on_exit(&mut self) {
        // Unsaved work that the user chose to keep (a crash, a kill) keeps its autosave; a
        // close that saved or discarded it removes this editor's own file, and only that.
        if let Some(path) = &self.autosave.path
            && (!self.editor.is_modified() || self.allow_close)
        {
            files::remove_autosave(path);
        }
    }
}
