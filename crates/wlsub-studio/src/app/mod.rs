//! The frame of the editor: menus, the workspace tabs, the status bar, and the routing of what
//! the user asks for to the workspaces, the files and the editor. Nothing the user made is
//! discarded without asking, and every file operation reports in the status bar.

use std::path::{Path, PathBuf};
use std::time::Duration;

use eframe::egui_wgpu;
use egui::Rect;

use crate::curves::CurvesWorkspace;
use crate::curves::cache::RefineCache;
use crate::curves::view::Selection;
use crate::document::{Command, Document, ViewState, Workspace};
use crate::editor::Editor;
use crate::files::dialog::{FileDialog, RecentFolders};
use crate::files::{self, CurveFormat, Found, Project};
use crate::menu::MenuAction;
use crate::shots::PendingShot;
use crate::surfaces::SurfacesWorkspace;
use crate::surfaces::cache::SurfaceCache;
use crate::widgets;
use crate::{StudioError, StudioOptions, presets};

mod actions;
mod autosave;
mod bare_x;
mod dialogs;
mod file_actions;
mod frame;

/// The longest unsaved work waits for the recovery file while changes go on.
pub const AUTOSAVE_INTERVAL: Duration = Duration::from_secs(30);

/// Unsaved work is written to the recovery file once it has rested this long (or after
/// [`AUTOSAVE_INTERVAL`], whichever comes first): a display that goes away ends the editor
/// without a signal or a chance to write anything, and loses at most the last few seconds.
pub const AUTOSAVE_QUIET: Duration = Duration::from_secs(3);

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
    /// The longest unsaved work waits to be autosaved while changes go on.
    pub autosave_interval: Duration,
    /// How long unsaved work rests before it is autosaved.
    pub autosave_quiet: Duration,
    /// The list of recent projects (None: none is kept).
    pub recent_files: Option<PathBuf>,
}

impl Default for AppConfig {
    fn default() -> Self {
        AppConfig {
            autosave_dir: files::default_autosave_dir(),
            offer_recovery: true,
            prefer_builtin_dialog: false,
            autosave_interval: AUTOSAVE_INTERVAL,
            autosave_quiet: AUTOSAVE_QUIET,
            recent_files: files::default_recent_path(),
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

impl FilePurpose {
    /// Which of [`StudioApp`]'s last folders a dialog for this starts in: projects (0),
    /// exports (1) or imports (2).
    fn folder_kind(&self) -> usize {
        match self {
            FilePurpose::OpenProject | FilePurpose::SaveProject { .. } => 0,
            FilePurpose::ExportCurve { .. }
            | FilePurpose::ExportSurface(_)
            | FilePurpose::ExportPng => 1,
            FilePurpose::ImportCsv
            | FilePurpose::ImportSvg
            | FilePurpose::ImportNetObj
            | FilePurpose::ImportNetCsv
            | FilePurpose::ImportMeshObj => 2,
        }
    }
}

/// When a file was last modified, and its size.
type DiskStamp = (Option<std::time::SystemTime>, u64);

fn disk_stamp(path: &std::path::Path) -> Option<DiskStamp> {
    let meta = std::fs::metadata(path).ok()?;
    Some((meta.modified().ok(), meta.len()))
}

/// The autosave of this editor: its file and what was last written to it.
struct Autosave {
    path: Option<PathBuf>,
    written_revision: u64,
    /// When the document first differed from what the file holds ([`StudioApp::clock`]).
    dirty_since: Option<f64>,
    /// The revision of the last change seen, and when it was seen.
    last_change: Option<(u64, f64)>,
    /// egui's input time at the last frame it moved, and when that was: the clock goes on from
    /// there while the window is hidden and egui's time stands still.
    clock: Option<(f64, std::time::Instant)>,
    /// Held while the editor runs: its autosaves belong to a running editor.
    lock: Option<files::EditorLock>,
}

/// The editor application.
pub struct StudioApp {
    editor: Editor,
    workspace: Workspace,
    curves: CurvesWorkspace,
    surfaces: SurfacesWorkspace,
    gpu: Option<String>,
    /// The wgpu state the views draw with (to read the renderers' counters).
    render_state: Option<egui_wgpu::RenderState>,
    status: Option<Status>,
    project_path: Option<PathBuf>,
    /// The name of the preset or the file (an OBJ, CSV or SVG) that the unsaved document was
    /// made from, until it is saved or another replaces it: what its default export and
    /// project names start with, as `wlsub export --preset` names them.
    name_hint: Option<String>,
    /// The folder of the file the unsaved document was made from: where its Save proposes
    /// to write it.
    hint_folder: Option<PathBuf>,
    /// What the preset the document was loaded from shows (its description), for the side
    /// panel, until another project replaces it.
    preset_about: Option<String>,
    config: AppConfig,
    autosave: Autosave,
    recovery: Vec<Found>,
    /// This editor's claims on the autosaves it offers, let go of as they are answered.
    recovery_claims: files::Claims,
    /// The recovery offer's Discard was pressed once: it asks whether to discard for good.
    recovery_discard: bool,
    dialog: Option<(FileDialog, FilePurpose)>,
    recent: RecentFolders,
    /// The projects opened or saved last, most recent first (File › Open recent).
    recent_files: Vec<PathBuf>,
    /// The folder a file was last chosen in, for projects, exports and imports
    /// ([`FilePurpose::folder_kind`]): their dialogs start there.
    last_folders: [Option<PathBuf>; 3],
    /// An action waiting for Save / Discard / Cancel because there is unsaved work.
    confirm: Option<MenuAction>,
    /// Whether the terminal was told that there is no system file dialog.
    told_no_native: bool,
    screenshot_after: Option<(PathBuf, u32)>,
    screenshot_mode: bool,
    /// Why the `--screenshot` PNG could not be written, for [`crate::run`] to report.
    screenshot_failure: std::sync::Arc<std::sync::Mutex<Option<String>>>,
    pending_shot: Option<PendingShot>,
    /// A PNG export to take at the next frame, drawn as a picture.
    pending_png: Option<PathBuf>,
    frame: u64,
    title: String,
    allow_close: bool,
    /// The project file as it was when it was opened or saved here (time and size).
    disk: Option<DiskStamp>,
    /// The user chose to overwrite a project file that changed on disk (the next save of it
    /// goes through).
    overwrite_changed: bool,
    /// A save was refused because the project file changed on disk: the question of what to
    /// do (overwrite, save as, cancel), with what was to follow the save.
    disk_conflict: Option<(PathBuf, Option<MenuAction>)>,
    /// Set when the system asks the editor to end (`SIGTERM`, `SIGHUP`, `SIGINT`): the next frame
    /// autosaves unsaved work at once and closes without asking.
    terminate: std::sync::Arc<std::sync::atomic::AtomicBool>,
    menu_actions: Vec<MenuAction>,
    /// Takes the keyboard on an X server that has no window manager to give it.
    bare_x: Option<bare_x::BareXFocus>,
    /// A text field had the keyboard at the end of the last frame (see
    /// [`crate::menu::shortcuts`]).
    text_had_focus: bool,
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
        crate::widgets::install_fonts(&cc.egui_ctx);
        let gpu = cc.wgpu_render_state.as_ref().map(crate::gpu::register);
        let mut app = StudioApp::from_project(project, config, gpu);
        app.render_state = cc.wgpu_render_state.clone();
        app.screenshot_mode = options.screenshot.is_some();
        app.set_project_path(project_path);
        app.name_hint = options
            .preset
            .as_deref()
            .filter(|_| options.project.is_none())
            .map(|n| presets::preset_name(n).unwrap_or(n).to_owned());
        if let Some(name) = &app.name_hint {
            let name = name.clone();
            app.preset_loaded(&name);
        }
        app.screenshot_after = options.screenshot;
        app.bare_x = Some(bare_x::BareXFocus::new(cc));
        if app.screenshot_mode {
            app.autosave.path = None;
        } else if let Some(dir) = &app.config.autosave_dir {
            app.autosave.lock = files::lock_editor(dir);
            if app.config.offer_recovery {
                (app.recovery, app.recovery_claims) = files::find_orphans_claimed(dir);
            }
        }
        if let Some(path) = &options.project
            && let Some(kind) = files::StartFile::of(path)
        {
            app.start_from(path, kind).map_err(StudioError::Start)?;
        } else if let Some(message) = &options.startup_message {
            app.set_status(message.clone(), true);
        } else if app.gpu.is_none() && !app.status.as_ref().is_some_and(|s| s.error) {
            // A note that gives way to what went wrong at the start (an unreadable list).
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
            last_change: None,
            clock: None,
            lock: None,
        };
        let mut app = StudioApp {
            editor,
            workspace: view.workspace,
            curves,
            surfaces,
            gpu,
            render_state: None,
            status: None,
            project_path: None,
            name_hint: None,
            hint_folder: None,
            preset_about: None,
            config,
            autosave,
            recovery: Vec::new(),
            recovery_claims: files::Claims::default(),
            recovery_discard: false,
            dialog: None,
            recent: RecentFolders::default(),
            recent_files: Vec::new(),
            last_folders: Default::default(),
            confirm: None,
            told_no_native: false,
            screenshot_after: None,
            screenshot_mode: false,
            screenshot_failure: Default::default(),
            pending_shot: None,
            pending_png: None,
            frame: 0,
            title: String::new(),
            allow_close: false,
            disk: None,
            overwrite_changed: false,
            disk_conflict: None,
            terminate: Default::default(),
            menu_actions: Vec::new(),
            bare_x: None,
            text_had_focus: false,
        };
        if let Some(list) = &app.config.recent_files {
            let (recent, unreadable) = files::read_recent_at_start(list);
            app.recent_files = recent;
            if let Some(message) = unreadable {
                app.set_status(message, true);
            }
            // The in-app dialog offers their folders among those used last.
            for dir in app.recent_files.iter().rev().filter_map(|p| p.parent()) {
                app.recent.push(dir);
            }
        }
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

    /// For each 3D view that has drawn, by view id, how many offscreen images it has drawn
    /// (a frame that would draw the same image keeps the last one).
    pub fn surface_images_drawn(&self) -> Vec<(u64, u64)> {
        self.render_state.as_ref().map_or_else(Vec::new, |state| {
            state
                .renderer
                .read()
                .callback_resources
                .get::<crate::gpu::StudioGpu>()
                .map_or_else(Vec::new, crate::gpu::StudioGpu::surface_images_drawn)
        })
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

    /// The folder the in-app file dialog shows, while it is open.
    pub fn file_dialog_folder(&self) -> Option<&Path> {
        self.dialog.as_ref().map(|(d, _)| d.directory())
    }

    /// Whether the editor is asking whether to save unsaved work.
    pub fn asking_to_save(&self) -> bool {
        self.confirm.is_some()
    }

    /// Whether the editor asks what to do about a project file that changed on disk since it
    /// was opened or saved here.
    pub fn asking_about_a_changed_file(&self) -> bool {
        self.disk_conflict.is_some()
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

    /// Preset `name` was loaded: the status bar says so, and the side panel says what it
    /// shows until another project replaces it.
    fn preset_loaded(&mut self, name: &str) {
        self.set_status(format!("Loaded preset {name}"), false);
        self.preset_about = presets::preset_description(name).filter(|d| !d.is_empty());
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
        // Absolute, as the working folder was when it was opened: the autosave keeps it, and a
        // recovery started from another folder must save where the work came from.
        let path = path.map(|p| std::path::absolute(&p).unwrap_or(p));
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
        self.disk = path.as_deref().and_then(disk_stamp);
        self.overwrite_changed = false;
        // The file dialogs start in the project's folder (a project opened from the command
        // line went through no dialog to remember it).
        if let Some(dir) = path
            .as_deref()
            .and_then(Path::parent)
            .filter(|d| !d.as_os_str().is_empty())
        {
            self.recent.push(dir);
        }
        if let Some(p) = path.as_deref() {
            self.remember_recent(p);
        }
        self.project_path = path;
    }

    /// Puts the project file `path` first in the list of recent projects (a screenshot run
    /// leaves the list alone). The list is a convenience: a failure to write it is said in
    /// the terminal, and the list shown keeps the project.
    fn remember_recent(&mut self, path: &Path) {
        let Some(list) = self.config.recent_files.clone() else {
            return;
        };
        if self.screenshot_mode || !path.is_file() {
            return;
        }
        match files::remember_recent(&list, path) {
            Ok(files) => self.recent_files = files,
            Err(e) => {
                recent_list_failed(&list, &e);
                self.recent_files.retain(|f| f != path);
                self.recent_files.insert(0, path.to_path_buf());
                self.recent_files.truncate(files::MAX_RECENT_FILES);
            }
        }
    }

    /// The projects opened or saved last, most recent first.
    pub fn recent_files(&self) -> &[PathBuf] {
        &self.recent_files
    }

    /// Applies a command as the UI would (one undo step), reporting a refusal in the status bar.
    pub fn apply(&mut self, command: Command) -> bool {
        // A new control net or mesh is no longer what the preset's description describes.
        let replaces = matches!(command, Command::SetNet(_) | Command::SetMesh(_));
        match self.editor.apply(command) {
            Ok(()) => {
                self.curves.panel.refused = None;
                if replaces {
                    self.preset_about = None;
                }
                true
            }
            Err(e) => {
                let text = widgets::display_text(&e.to_string());
                self.curves.panel.refused = Some(format!("Not applied: {text}"));
                self.set_status(text, true);
                false
            }
        }
    }

    /// Undoes the last edit.
    pub fn undo(&mut self) {
        let before = self.surface_shape();
        let schemes = self.editor.document().schemes.clone();
        // A refusal under the scheme editor was of the setting the undo leaves.
        self.curves.panel.refused = None;
        if self.editor.undo() {
            self.set_status("Undone", false);
        } else {
            self.set_status("Nothing to undo", false);
        }
        self.fit_if_surface_replaced(before);
        self.select_scheme_brought_back(&schemes);
    }

    /// After an undo or redo that brings a removed curve scheme back, that scheme is the one
    /// the panel shows (as it was when it was removed).
    fn select_scheme_brought_back(&mut self, before: &[crate::document::ComparedScheme]) {
        let now = &self.editor.document().schemes;
        if now.len() == before.len() + 1 {
            let back = (0..before.len())
                .find(|&i| now[i] != before[i])
                .unwrap_or(before.len());
            self.curves.panel.selected_scheme = back;
        }
    }

    /// What the surface workspace's control is, as far as its framing goes: a mesh (its vertex
    /// and face counts) or a net (its rows and columns). Only replacing it (an import, an
    /// example) changes this; moving vertices does not.
    fn surface_shape(&self) -> (bool, usize, usize) {
        let s = &self.editor.document().surfaces;
        match &s.mesh {
            Some(m) => (true, m.vertices.len(), m.faces.len()),
            None => (false, s.net.rows, s.net.cols),
        }
    }

    /// Frames the 3D views again when an undo or redo brought back another control (the
    /// restored net appeared at the framing of the mesh it replaced).
    fn fit_if_surface_replaced(&mut self, before: (bool, usize, usize)) {
        if self.surface_shape() != before {
            self.surfaces.fit_pending = true;
        }
    }

    /// Redoes the last undone edit.
    pub fn redo(&mut self) {
        let before = self.surface_shape();
        let schemes = self.editor.document().schemes.clone();
        self.curves.panel.refused = None;
        if self.editor.redo() {
            self.set_status("Redone", false);
        } else {
            self.set_status("Nothing to redo", false);
        }
        self.fit_if_surface_replaced(before);
        self.select_scheme_brought_back(&schemes);
    }
}

/// Says in the terminal that the list of recent projects at `list` could not be written: a
/// convenience, whose failure costs no work (the menu keeps what it shows).
pub(super) fn recent_list_failed(list: &Path, e: &std::io::Error) {
    eprintln!(
        "wlsub: the list of recent projects ({}): {e}",
        crate::files::shown_path(list)
    );
}

/// Whether the OBJ, CSV or SVG file `path` starts a project (see [`StudioApp::start_from`]), read
/// in an app without a window, so that a bad one is reported before the window opens.
pub(crate) fn check_start_file(path: &Path, kind: files::StartFile) -> Result<(), String> {
    let config = AppConfig {
        autosave_dir: None,
        offer_recovery: false,
        recent_files: None,
        ..AppConfig::default()
    };
    let example = Project::new(Document::example(), Workspace::Curves);
    StudioApp::from_project(example, config, None).start_from(path, kind)
}

/// The document the editor starts with and its file: the project asked for, the preset, or the
/// built-in example (which an OBJ, CSV or SVG file asked for is then imported into, see
/// [`StudioApp::start_from`]).
fn initial_project(options: &StudioOptions) -> Result<(Project, Option<PathBuf>), StudioError> {
    if let Some(path) = &options.project
        && files::StartFile::of(path).is_none()
    {
        let project = files::open_project(path).map_err(|e| StudioError::Open(e.to_string()))?;
        return Ok((project, Some(path.clone())));
    }
    if let Some(name) = &options.preset {
        return Ok((presets::load_preset(name)?, None));
    }
    Ok((Project::new(Document::example(), Workspace::Curves), None))
}
