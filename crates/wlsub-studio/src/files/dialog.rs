//! File dialogs that always work: the system's dialog where it can be shown, and an in-app
//! dialog drawn with egui everywhere else (no desktop portal, no zenity, a bare X server).
//!
//! The in-app dialog lists a folder (folders first, then the files that match the chosen
//! filter), has a path field that accepts a file name, a relative or an absolute path, asks
//! before it replaces a file, and remembers the folders files were last chosen in.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use egui::{Key, RichText};

use crate::widgets::ERROR_COLOR;

/// The most entries a folder listing shows (a folder of a million files stays responsive).
pub const MAX_LISTED: usize = 5000;

/// How many recent folders are remembered.
pub const MAX_RECENT: usize = 8;

/// Opening an existing file or choosing where to save one.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DialogKind {
    /// Pick an existing file.
    Open,
    /// Choose a file name to write (asking before replacing a file).
    Save,
}

/// One entry of the filter list: a name and the extensions it accepts (lower case, no dot).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct FileFilter {
    /// Shown in the list ("wlsub project").
    pub name: String,
    /// Accepted extensions (`["json"]`); empty accepts every file.
    pub extensions: Vec<String>,
}

impl FileFilter {
    /// A filter of `name` for `extensions`.
    pub fn new(name: &str, extensions: &[&str]) -> Self {
        FileFilter {
            name: name.to_owned(),
            extensions: extensions.iter().map(|e| e.to_ascii_lowercase()).collect(),
        }
    }

    fn accepts(&self, path: &Path) -> bool {
        self.extensions.is_empty()
            || path
                .extension()
                .and_then(|e| e.to_str())
                .is_some_and(|e| self.extensions.iter().any(|x| x.eq_ignore_ascii_case(e)))
    }

    fn label(&self) -> String {
        if self.extensions.is_empty() {
            self.name.clone()
        } else {
            let exts: Vec<String> = self.extensions.iter().map(|e| format!("*.{e}")).collect();
            format!("{} ({})", self.name, exts.join(", "))
        }
    }
}

/// What a dialog is asked for.
#[derive(Clone, Debug, PartialEq)]
pub struct FileRequest {
    /// Open or save.
    pub kind: DialogKind,
    /// The window title ("Save the project").
    pub title: String,
    /// The filters, the first one chosen at start; "All files" is added.
    pub filters: Vec<FileFilter>,
    /// The folder to start in (None: the last folder used, else the working folder).
    pub directory: Option<PathBuf>,
    /// The file name proposed when saving.
    pub file_name: String,
}

/// The folders files were chosen in, most recent first.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct RecentFolders(pub Vec<PathBuf>);

impl RecentFolders {
    /// Puts `dir` first.
    pub fn push(&mut self, dir: &Path) {
        self.0.retain(|d| d != dir);
        self.0.insert(0, dir.to_path_buf());
        self.0.truncate(MAX_RECENT);
    }

    /// The most recent folder.
    pub fn last(&self) -> Option<&Path> {
        self.0.first().map(PathBuf::as_path)
    }
}

#[derive(Clone, Debug, PartialEq)]
struct Entry {
    /// The name as shown (invalid UTF-8 replaced).
    name: String,
    /// The name itself, which opens the file whatever its bytes.
    os_name: std::ffi::OsString,
    is_dir: bool,
}

/// What the in-app dialog did this frame.
#[derive(Clone, Debug, PartialEq)]
pub enum DialogOutcome {
    /// Still open.
    Open,
    /// Closed without a choice.
    Cancelled,
    /// Closed with this path.
    Chosen(PathBuf),
}

/// The in-app file dialog.
#[derive(Clone, Debug)]
pub struct FileDialog {
    request: FileRequest,
    filters: Vec<FileFilter>,
    filter: usize,
    dir: PathBuf,
    dir_text: String,
    file_name: String,
    /// The entry last picked from the listing, shown in the name field as its display name:
    /// while the field still shows it, the entry's own name is the one opened (a name that is
    /// not UTF-8 has no exact text).
    picked: Option<(String, std::ffi::OsString)>,
    listing: Result<Vec<Entry>, String>,
    truncated: bool,
    show_hidden: bool,
    confirm_replace: Option<PathBuf>,
    error: Option<String>,
    focus_name: bool,
    /// The folders used last (most recent first), offered as buttons.
    recent: Vec<PathBuf>,
    /// When a click in the listing last entered a folder (egui time): the clicks that follow
    /// within a double click's time finish that double click, and pick nothing in the new
    /// listing.
    entered_at: Option<f64>,
}

/// Clicks this soon (seconds) after a click entered a folder belong to that click.
const AFTER_ENTERING: f64 = 0.5;

impl FileDialog {
    /// A dialog for `request`, starting in its folder (or the most recent one).
    pub fn new(request: FileRequest, recent: &RecentFolders) -> Self {
        let dir = request
            .directory
            .clone()
            .filter(|d| d.is_dir())
            .or_else(|| recent.last().filter(|d| d.is_dir()).map(Path::to_path_buf))
            .or_else(|| std::env::current_dir().ok())
            .unwrap_or_else(|| PathBuf::from("/"));
        let mut filters = request.filters.clone();
        filters.push(FileFilter::new("All files", &[]));
        let mut dialog = FileDialog {
            file_name: request.file_name.clone(),
            picked: None,
            request,
            filters,
            filter: 0,
            dir_text: String::new(),
            dir: PathBuf::new(),
            listing: Ok(Vec::new()),
            truncated: false,
            show_hidden: false,
            confirm_replace: None,
            recent: recent.0.clone(),
            error: None,
            focus_name: true,
            entered_at: None,
        };
        dialog.change_dir(dir);
        dialog
    }

    /// The request the dialog answers.
    pub fn request(&self) -> &FileRequest {
        &self.request
    }

    /// The folder shown.
    pub fn directory(&self) -> &Path {
        &self.dir
    }

    fn change_dir(&mut self, dir: PathBuf) {
        let dir = std::fs::canonicalize(&dir).unwrap_or(dir);
        self.picked = None;
        self.dir_text = dir.display().to_string();
        self.dir = dir;
        self.refresh();
    }

    fn refresh(&mut self) {
        self.truncated = false;
        self.listing = match std::fs::read_dir(&self.dir) {
            Ok(read) => {
                let mut entries = Vec::new();
                for item in read.flatten() {
                    if entries.len() >= MAX_LISTED {
                        self.truncated = true;
                        break;
                    }
                    let os_name = item.file_name();
                    let name = super::shown_path(std::path::Path::new(&os_name));
                    if !self.show_hidden && name.starts_with('.') {
                        continue;
                    }
                    // Follow symlinks so a link to a folder lists as a folder.
                    let is_dir = std::fs::metadata(item.path()).is_ok_and(|m| m.is_dir());
                    entries.push(Entry {
                        name,
                        os_name,
                        is_dir,
                    });
                }
                entries.sort_by(|a, b| {
                    b.is_dir
                        .cmp(&a.is_dir)
                        .then_with(|| a.name.to_lowercase().cmp(&b.name.to_lowercase()))
                });
                Ok(entries)
            }
            Err(e) => Err(format!("cannot list {}: {e}", self.dir.display())),
        };
    }

    fn current_filter(&self) -> &FileFilter {
        &self.filters[self.filter.min(self.filters.len() - 1)]
    }

    /// The path the name field designates: absolute as typed, or inside the shown folder.
    fn typed_path(&self) -> Option<PathBuf> {
        let name = self.file_name.trim();
        if name.is_empty() {
            return None;
        }
        if let Some((shown, os_name)) = &self.picked
            && shown == name
        {
            return Some(self.dir.join(os_name));
        }
        let typed = PathBuf::from(expand_home(name));
        Some(if typed.is_absolute() {
            typed
        } else {
            self.dir.join(typed)
        })
    }

    /// What "Open" or "Save" does with the name field.
    /// Shows `message` in the dialog (what went wrong with the file it chose, which the caller
    /// could not read or write), the dialog open for another choice.
    pub fn show_error(&mut self, message: String) {
        self.error = Some(message);
        self.confirm_replace = None;
        self.focus_name = true;
    }

    fn accept(&mut self) -> Option<PathBuf> {
        self.error = None;
        let Some(mut path) = self.typed_path() else {
            self.error = Some("type a file name or pick a file".to_owned());
            return None;
        };
        if path.is_dir() {
            self.file_name.clear();
            self.change_dir(path);
            return None;
        }
        match self.request.kind {
            DialogKind::Open => {
                if path.is_file() {
                    Some(path)
                } else if let Some(why) = super::not_a_file(&path) {
                    self.error = Some(why);
                    None
                } else {
                    self.error = Some(format!("{} does not exist", path.display()));
                    None
                }
            }
            DialogKind::Save => {
                let filter = self.current_filter();
                if let Some(ext) = filter.extensions.first()
                    && !filter.accepts(&path)
                {
                    let mut name = path.file_name().unwrap_or_default().to_os_string();
                    name.push(".");
                    name.push(ext);
                    path.set_file_name(name);
                }
                match path.parent() {
                    Some(parent) if !parent.as_os_str().is_empty() && !parent.is_dir() => {
                        self.error =
                            Some(format!("the folder {} does not exist", parent.display()));
                        None
                    }
                    _ if let Some(e) = wlsub_core::output::replace_refused(&path) => {
                        // Said here, before a question whose answer could not be carried out.
                        self.error = Some(e.to_string());
                        None
                    }
                    _ if path.exists() => {
                        self.confirm_replace = Some(path);
                        None
                    }
                    _ => Some(path),
                }
            }
        }
    }

    /// Draws the dialog; returns what the user did.
    pub fn show(&mut self, ctx: &egui::Context) -> DialogOutcome {
        let mut outcome = DialogOutcome::Open;
        // The question and the listing are windows of their own: one window changing between
        // them kept the other's size for a frame, so it was first drawn off its place and moved
        // under the pointer at the next event (the first click on its buttons missed).
        let id = egui::Id::unique(if self.confirm_replace.is_some() {
            "wlsub file dialog: replace?"
        } else {
            "wlsub file dialog"
        });
        let screen = ctx.content_rect();
        let size = egui::vec2(
            (screen.width() - 40.0).clamp(200.0, 640.0),
            (screen.height() - 80.0).clamp(160.0, 420.0),
        );
        // The Replace question's keys: Tab among its two buttons, Return on Keep it first.
        let tabs = if self.confirm_replace.is_some() {
            crate::widgets::take_tabs(ctx)
        } else {
            0
        };
        let asking = self.confirm_replace.is_some();
        egui::Modal::new(id).show(ctx, |ui| {
            ui.set_width(size.x);
            ui.heading(&self.request.title);
            if let Some(path) = self.confirm_replace.clone() {
                ui.label(format!("{} already exists.", super::shown_path(&path)));
                ui.label("Replace it? Its contents will be lost.");
                ui.horizontal(|ui| {
                    let replace = ui.button("Replace");
                    let keep = ui.button("Keep it");
                    crate::widgets::keep_focus_in(ui, &[&replace, &keep], 1, tabs);
                    if replace.clicked() {
                        self.confirm_replace = None;
                        outcome = DialogOutcome::Chosen(path.clone());
                    }
                    if keep.clicked() {
                        self.confirm_replace = None;
                    }
                });
                return;
            }
            self.folder_row_ui(ui);
            self.recent_row_ui(ui);
            self.listing_ui(ui, size.y - 150.0, &mut outcome);
            self.name_row_ui(ui, &mut outcome);
        });
        if outcome == DialogOutcome::Open && ctx.input(|i| i.key_pressed(Key::Escape)) {
            if asking {
                // Escape on the Replace question is Keep it, as its button: back to the names.
                self.confirm_replace = None;
            } else {
                outcome = DialogOutcome::Cancelled;
            }
        }
        outcome
    }

    fn folder_row_ui(&mut self, ui: &mut egui::Ui) {
        ui.horizontal(|ui| {
            if ui.button("Up").on_hover_text("The parent folder").clicked()
                && let Some(parent) = self.dir.parent()
            {
                let parent = parent.to_path_buf();
                self.change_dir(parent);
            }
            let l = ui.label("Folder");
            let r = ui.add(
                egui::TextEdit::singleline(&mut self.dir_text)
                    .desired_width(ui.available_width() - 60.0),
            );
            let r = r.labelled_by(l.id);
            let go = ui.button("Go").clicked();
            if go || (r.lost_focus() && ui.input(|i| i.key_pressed(Key::Enter))) {
                let dir = PathBuf::from(expand_home(self.dir_text.trim()));
                if dir.is_dir() {
                    self.error = None;
                    self.change_dir(dir);
                } else {
                    self.error = Some(format!("{} is not a folder", dir.display()));
                }
            }
        });
    }

    /// The folders used last (other than the one shown) as buttons that go there.
    fn recent_row_ui(&mut self, ui: &mut egui::Ui) {
        let others: Vec<PathBuf> = self
            .recent
            .iter()
            .filter(|d| **d != self.dir && d.is_dir())
            .take(5)
            .cloned()
            .collect();
        if others.is_empty() {
            return;
        }
        ui.horizontal_wrapped(|ui| {
            ui.label("Used last");
            for dir in others {
                let name = super::shown_file_name(&dir);
                let shown = crate::widgets::list_name(&name);
                if ui
                    .button(shown)
                    .on_hover_text(dir.display().to_string())
                    .clicked()
                {
                    self.error = None;
                    self.change_dir(dir);
                }
            }
        });
    }

    fn listing_ui(&mut self, ui: &mut egui::Ui, height: f32, outcome: &mut DialogOutcome) {
        let mut go_into = None;
        let mut pick = None;
        let now = ui.input(|i| i.time);
        let settled = self.entered_at.is_none_or(|t| now - t > AFTER_ENTERING);
        egui::Frame::group(ui.style()).show(ui, |ui| {
            egui::ScrollArea::vertical()
                .max_height(height.max(60.0))
                .auto_shrink([false, false])
                .show(ui, |ui| match &self.listing {
                    Err(e) => {
                        ui.colored_label(ERROR_COLOR, e);
                    }
                    Ok(entries) => {
                        let filter = self.current_filter().clone();
                        let mut shown = 0;
                        for entry in entries {
                            if !entry.is_dir && !filter.accepts(Path::new(&entry.name)) {
                                continue;
                            }
                            shown += 1;
                            let label = if entry.is_dir {
                                format!("{}/", entry.name)
                            } else {
                                entry.name.clone()
                            };
                            let selected = !entry.is_dir && self.file_name == entry.name;
                            let r = ui.selectable_label(selected, label);
                            if !settled {
                                // The second click of a double click on the folder entered.
                            } else if r.double_clicked() {
                                if entry.is_dir {
                                    go_into = Some(entry.os_name.clone());
                                } else {
                                    pick = Some((entry.clone(), true));
                                }
                            } else if r.clicked() {
                                if entry.is_dir {
                                    go_into = Some(entry.os_name.clone());
                                } else {
                                    pick = Some((entry.clone(), false));
                                }
                            }
                        }
                        if shown == 0 {
                            ui.weak("(no matching files)");
                        }
                        if self.truncated {
                            ui.weak(format!("(only the first {MAX_LISTED} entries are listed)"));
                        }
                    }
                });
        });
        if let Some(name) = go_into {
            let dir = self.dir.join(name);
            self.change_dir(dir);
            self.entered_at = Some(now);
        }
        if let Some((entry, accept)) = pick {
            self.file_name = entry.name.clone();
            self.picked = Some((entry.name, entry.os_name));
            if accept && let Some(path) = self.accept() {
                *outcome = DialogOutcome::Chosen(path);
            }
        }
    }

    fn name_row_ui(&mut self, ui: &mut egui::Ui, outcome: &mut DialogOutcome) {
        ui.horizontal(|ui| {
            let l = ui.label("File name");
            let r = ui.add(
                egui::TextEdit::singleline(&mut self.file_name)
                    .desired_width(ui.available_width() - 8.0),
            );
            let r = r.labelled_by(l.id);
            if self.focus_name {
                self.focus_name = false;
                r.request_focus();
                // The name's stem selected (typing replaces it, the extension stays), not a
                // cursor where the last text the field held ended.
                let chars = self.file_name.chars().count();
                let stem = match self.file_name.rfind('.') {
                    Some(dot) if dot > 0 => self.file_name[..dot].chars().count(),
                    _ => chars,
                };
                let mut state =
                    egui::text_edit::TextEditState::load(ui.ctx(), r.id).unwrap_or_default();
                state
                    .cursor
                    .set_char_range(Some(egui::text::CCursorRange::two(
                        egui::text::CCursor::new(0),
                        egui::text::CCursor::new(stem),
                    )));
                state.store(ui.ctx(), r.id);
            }
            if r.lost_focus() && ui.input(|i| i.key_pressed(Key::Enter)) {
                match self.accept() {
                    Some(path) => *outcome = DialogOutcome::Chosen(path),
                    // Into a folder, or refused with the reason: the typing goes on here.
                    None => self.focus_name = true,
                }
            }
        });
        // The filters side by side, not in a drop-down: a drop-down's list opens in a layer of
        // its own, which the modal dialog covered after its first use.
        ui.horizontal_wrapped(|ui| {
            ui.label("Show");
            let before = self.filter;
            for (i, f) in self.filters.iter().enumerate() {
                ui.selectable_value(&mut self.filter, i, f.label());
            }
            if before != self.filter {
                self.error = None;
            }
            if ui.checkbox(&mut self.show_hidden, "hidden files").changed() {
                self.refresh();
            }
        });
        if let Some(e) = &self.error {
            ui.colored_label(ERROR_COLOR, e);
        }
        ui.horizontal(|ui| {
            let verb = match self.request.kind {
                DialogKind::Open => "Open",
                DialogKind::Save => "Save",
            };
            if ui.button(RichText::new(verb).strong()).clicked()
                && let Some(path) = self.accept()
            {
                *outcome = DialogOutcome::Chosen(path);
            }
            if ui.button("Cancel").clicked() {
                *outcome = DialogOutcome::Cancelled;
            }
        });
    }
}

/// `~/x` as `$HOME/x`.
fn expand_home(path: &str) -> String {
    match (path.strip_prefix("~/"), std::env::var("HOME")) {
        (Some(rest), Ok(home)) if !home.is_empty() => format!("{home}/{rest}"),
        _ if path == "~" => std::env::var("HOME").unwrap_or_else(|_| path.to_owned()),
        _ => path.to_owned(),
    }
}

/// Whether a system file dialog can be expected to appear: an xdg desktop portal on a session
/// bus or `zenity` on the `PATH` (what `rfd` uses on Linux). Elsewhere the system has one.
pub fn native_dialog_expected() -> bool {
    if !cfg!(target_os = "linux") && !cfg!(target_os = "freebsd") {
        return true;
    }
    let bus = std::env::var_os("DBUS_SESSION_BUS_ADDRESS").is_some_and(|v| !v.is_empty());
    let zenity = std::env::var_os("PATH")
        .is_some_and(|paths| std::env::split_paths(&paths).any(|dir| dir.join("zenity").is_file()));
    bus || zenity
}

/// A system dialog that answers faster than this did not appear: nobody cancels that fast.
pub const NATIVE_FAILURE_TIME: Duration = Duration::from_millis(250);

/// What asking the system's dialog gave.
#[derive(Clone, Debug, PartialEq)]
pub enum NativeOutcome {
    /// The user chose a path.
    Chosen(PathBuf),
    /// The user closed the dialog.
    Cancelled,
    /// No dialog could be shown (it answered at once without a path).
    Unavailable,
}

/// Shows the system's dialog for `request` (blocking until it closes).
pub fn native_dialog(request: &FileRequest, recent: &RecentFolders) -> NativeOutcome {
    let mut dialog = rfd::FileDialog::new().set_title(&request.title);
    for f in &request.filters {
        let exts: Vec<&str> = f.extensions.iter().map(String::as_str).collect();
        dialog = dialog.add_filter(&f.name, &exts);
    }
    let dir = request
        .directory
        .clone()
        .or_else(|| recent.last().map(Path::to_path_buf))
        .filter(|d| d.is_dir() && !d.as_os_str().as_encoded_bytes().contains(&0));
    if let Some(dir) = dir {
        dialog = dialog.set_directory(dir);
    }
    let started = Instant::now();
    let chosen = match request.kind {
        DialogKind::Open => dialog.pick_file(),
        DialogKind::Save => dialog.set_file_name(&request.file_name).save_file(),
    };
    match chosen {
        Some(path) => NativeOutcome::Chosen(path),
        None if started.elapsed() < NATIVE_FAILURE_TIME => NativeOutcome::Unavailable,
        None => NativeOutcome::Cancelled,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn temp_dir(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("wlsub-dialog-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(dir.join("sub")).expect("temp dir");
        dir
    }

    fn save_request(dir: &Path) -> FileRequest {
        FileRequest {
            kind: DialogKind::Save,
            title: "Save".to_owned(),
            filters: vec![FileFilter::new("wlsub project", &["json"])],
            directory: Some(dir.to_path_buf()),
            file_name: "project.json".to_owned(),
        }
    }

    #[test]
    fn save_adds_the_extension_and_asks_before_replacing() {
        let dir = temp_dir("save");
        let mut d = FileDialog::new(save_request(&dir), &RecentFolders::default());
        d.file_name = "curve".to_owned();
        let path = d.accept().expect("a new file is accepted");
        assert_eq!(
            path.file_name().and_then(|n| n.to_str()),
            Some("curve.json")
        );
        std::fs::write(dir.join("curve.json"), "{}").expect("write");
        assert_eq!(d.accept(), None, "an existing file needs confirmation");
        assert_eq!(
            d.confirm_replace.as_deref().and_then(|p| p.file_name()),
            Some(std::ffi::OsStr::new("curve.json"))
        );
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn listing_puts_folders_first_and_filters_files() {
        let dir = temp_dir("list");
        for name in ["b.json", "a.csv", "c.JSON"] {
            std::fs::write(dir.join(name), "x").expect("write");
        }
        let d = FileDialog::new(save_request(&dir), &RecentFolders::default());
        let entries = d.listing.clone().expect("listing");
        assert_eq!(entries[0].name, "sub");
        assert!(entries[0].is_dir);
        let filter = d.current_filter();
        let shown: Vec<&str> = entries
            .iter()
            .filter(|e| !e.is_dir && filter.accepts(Path::new(&e.name)))
            .map(|e| e.name.as_str())
            .collect();
        assert_eq!(shown, ["b.json", "c.JSON"]);
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn typing_a_folder_opens_it_and_a_missing_file_is_refused() {
        let dir = temp_dir("nav");
        let mut request = save_request(&dir);
        request.kind = DialogKind::Open;
        let mut d = FileDialog::new(request, &RecentFolders::default());
        d.file_name = "sub".to_owned();
        assert_eq!(d.accept(), None);
        assert!(d.directory().ends_with("sub"));
        d.file_name = "missing.json".to_owned();
        assert_eq!(d.accept(), None);
        assert!(
            d.error
                .as_deref()
                .is_some_and(|e| e.contains("does not exist"))
        );
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn recent_folders_keep_the_latest_first() {
        let mut r = RecentFolders::default();
        for i in 0..12 {
            r.push(Path::new(&format!("/d{i}")));
        }
        r.push(Path::new("/d5"));
        assert_eq!(r.0.len(), MAX_RECENT);
        assert_eq!(r.last(), Some(Path::new("/d5")));
    }
}
