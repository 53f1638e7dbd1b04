//! The menu bar and the keyboard shortcuts. Both only say what the user asked for, as
//! [`MenuAction`]s; the app carries them out after the frame's UI.

use std::path::PathBuf;

use egui::{Key, KeyboardShortcut, Modifiers};

use crate::document::{Document, Workspace};
use crate::files::{self, CurveFormat};
use crate::presets;

/// What the menus and shortcuts ask for.
#[derive(Clone, Debug, PartialEq)]
pub enum MenuAction {
    /// File › New.
    New,
    /// File › Open.
    Open,
    /// File › Open recent: this project.
    OpenRecent(PathBuf),
    /// File › Open recent › Clear the list.
    ClearRecent,
    /// File › Save (Save as on an untitled project).
    Save,
    /// File › Save as.
    SaveAs,
    /// Import control points from CSV.
    ImportCsv,
    /// Import an SVG path as a control polygon.
    ImportSvg,
    /// Export the refined curve of a scheme.
    Export {
        /// The scheme.
        scheme: usize,
        /// The format.
        format: CurveFormat,
    },
    /// Export the scheme selected in the panel (curve OBJ, or the surface).
    ExportSelected,
    /// Export a PNG of the views.
    ExportPng,
    /// Load a built-in preset.
    Preset(&'static str),
    /// Recover the first autosave offered at start (the unsaved work open now is asked about
    /// first).
    RecoverAutosave,
    /// Export the refined surface of a scheme.
    ExportSurface(usize),
    /// Import a control net from an OBJ quad grid.
    ImportNetObj,
    /// Import a control mesh (any OBJ polygon mesh).
    ImportMeshObj,
    /// Import a control net from CSV.
    ImportNetCsv,
    /// Undo.
    Undo,
    /// Redo.
    Redo,
    /// Delete the selected control points.
    DeleteSelection,
    /// Select every control point.
    SelectAll,
    /// Clear the selection (Escape, when no drag is under way).
    ClearSelection,
    /// Quit (asking first when there is unsaved work).
    Quit,
    /// Show a workspace.
    Workspace(Workspace),
    /// Fit the views to the data.
    FitViews,
    /// Use the in-app file dialog even where the system's can be shown.
    PreferBuiltinDialog(bool),
}

/// What the Help menu says of the program under its shortcuts: the version, the licence and
/// the paper to cite (README's "Licence and citing").
pub const ABOUT: &[&str] = &[
    concat!(
        "wlsub ",
        env!("CARGO_PKG_VERSION"),
        ", ",
        env!("CARGO_PKG_LICENSE")
    ),
    "Weighted least squares subdivision after Asghar, Mustafa, Khan, Mustafa,",
    "Punjab Univ. J. Math. 56(8), 447-462, 2024, doi:10.52280/pujm.2024.56(8)03",
];

/// The shortcuts, as the menus show them.
pub const SHORTCUTS: &[(&str, &str)] = &[
    ("New", "Ctrl+N"),
    ("Open", "Ctrl+O"),
    ("Save", "Ctrl+S"),
    ("Save as", "Ctrl+Shift+S"),
    ("Export the selected scheme", "Ctrl+E"),
    ("Undo", "Ctrl+Z"),
    ("Redo", "Ctrl+Shift+Z / Ctrl+Y"),
    ("Select all points", "Ctrl+A"),
    ("Delete selected points", "Del"),
    ("Clear the selection", "Esc"),
    ("Fit to view", "F"),
    ("Quit", "Ctrl+Q"),
];

/// What the menus need to know.
pub struct MenuState<'a> {
    /// The document.
    pub document: &'a Document,
    /// The workspace shown.
    pub workspace: Workspace,
    /// Whether undo and redo can do anything.
    pub can_undo: bool,
    /// See `can_undo`.
    pub can_redo: bool,
    /// Whether points are selected.
    pub has_selection: bool,
    /// Whether the in-app file dialog is preferred.
    pub prefer_builtin_dialog: bool,
    /// The projects opened or saved last, most recent first.
    pub recent_files: &'a [PathBuf],
}

fn item(ui: &mut egui::Ui, label: &str, shortcut: &str) -> bool {
    ui.add(egui::Button::new(label).shortcut_text(shortcut))
        .clicked()
}

/// The menu bar; returns what was chosen.
pub fn menu_bar_ui(ui: &mut egui::Ui, state: &MenuState<'_>) -> Vec<MenuAction> {
    let doc = state.document;
    let mut out = Vec::new();
    egui::MenuBar::new().ui(ui, |ui| {
        ui.menu_button("File", |ui| {
            // In a short window the menu (and its presets) scroll rather than run off the
            // screen. At least `room` when scrolled: a popup's first (sizing) frame offers 400
            // points, and a scroll area would keep that height and hide Quit in a window tall
            // enough for the whole menu.
            let room = (ui.ctx().content_rect().height() - 48.0).max(120.0);
            egui::ScrollArea::vertical()
                .max_height(room)
                .min_scrolled_height(room)
                .show(ui, |ui| {
                    if item(ui, "New", "Ctrl+N") {
                        out.push(MenuAction::New);
                    }
                    if item(ui, "Open…", "Ctrl+O") {
                        out.push(MenuAction::Open);
                    }
                    recent_menu_ui(ui, state.recent_files, &mut out);
                    if item(ui, "Save", "Ctrl+S") {
                        out.push(MenuAction::Save);
                    }
                    if item(ui, "Save as…", "Ctrl+Shift+S") {
                        out.push(MenuAction::SaveAs);
                    }
                    ui.separator();
                    if item(ui, "Export the selected scheme…", "Ctrl+E") {
                        out.push(MenuAction::ExportSelected);
                    }
                    ui.menu_button("Export refined curve", |ui| {
                        for (si, s) in doc.schemes.iter().enumerate() {
                            ui.menu_button(&s.name, |ui| {
                                for (label, format) in [
                                    ("OBJ polyline…", CurveFormat::Obj),
                                    ("CSV…", CurveFormat::Csv),
                                    ("SVG…", CurveFormat::Svg),
                                ] {
                                    if ui.button(label).clicked() {
                                        out.push(MenuAction::Export { scheme: si, format });
                                    }
                                }
                            });
                        }
                    });
                    ui.menu_button("Export refined surface (OBJ)", |ui| {
                        for (si, s) in doc.surfaces.schemes.iter().enumerate() {
                            if ui.button(&s.name).clicked() {
                                out.push(MenuAction::ExportSurface(si));
                            }
                        }
                    });
                    if ui.button("Export PNG of the view…").clicked() {
                        out.push(MenuAction::ExportPng);
                    }
                    ui.separator();
                    if ui.button("Import points (CSV)…").clicked() {
                        out.push(MenuAction::ImportCsv);
                    }
                    if ui.button("Import SVG path…").clicked() {
                        out.push(MenuAction::ImportSvg);
                    }
                    if ui.button("Import net (OBJ quad grid)…").clicked() {
                        out.push(MenuAction::ImportNetObj);
                    }
                    if ui.button("Import mesh (OBJ)…").clicked() {
                        out.push(MenuAction::ImportMeshObj);
                    }
                    if ui.button("Import net (CSV, rows × cols)…").clicked() {
                        out.push(MenuAction::ImportNetCsv);
                    }
                    ui.separator();
                    ui.menu_button("Presets", |ui| {
                        egui::ScrollArea::vertical()
                            .max_height(room)
                            .min_scrolled_height(room)
                            .show(ui, |ui| {
                                for name in presets::preset_names() {
                                    let r = ui.button(name);
                                    let r = match presets::preset_description(name) {
                                        Some(d) => r.on_hover_text(d),
                                        None => r,
                                    };
                                    if r.clicked() {
                                        out.push(MenuAction::Preset(name));
                                    }
                                }
                            });
                    });
                    ui.separator();
                    let mut prefer = state.prefer_builtin_dialog;
                    if ui
                        .checkbox(&mut prefer, "Use the built-in file dialog")
                        .on_hover_text("Instead of the system's dialog, even where it can be shown")
                        .changed()
                    {
                        out.push(MenuAction::PreferBuiltinDialog(prefer));
                    }
                    ui.separator();
                    if item(ui, "Quit", "Ctrl+Q") {
                        out.push(MenuAction::Quit);
                    }
                });
        });
        ui.menu_button("Edit", |ui| {
            if ui
                .add_enabled(
                    state.can_undo,
                    egui::Button::new("Undo").shortcut_text("Ctrl+Z"),
                )
                .clicked()
            {
                out.push(MenuAction::Undo);
            }
            if ui
                .add_enabled(
                    state.can_redo,
                    egui::Button::new("Redo").shortcut_text("Ctrl+Shift+Z"),
                )
                .clicked()
            {
                out.push(MenuAction::Redo);
            }
            ui.separator();
            // Curve points: on the Surfaces tab they are out of sight.
            let curves = state.workspace == Workspace::Curves;
            if ui
                .add_enabled(
                    curves && state.has_selection,
                    egui::Button::new("Delete selected points").shortcut_text("Del"),
                )
                .clicked()
            {
                out.push(MenuAction::DeleteSelection);
            }
            if ui
                .add_enabled(
                    curves,
                    egui::Button::new("Select all points").shortcut_text("Ctrl+A"),
                )
                .clicked()
            {
                out.push(MenuAction::SelectAll);
            }
        });
        ui.menu_button("View", |ui| {
            if item(ui, "Fit to view", "F") {
                out.push(MenuAction::FitViews);
            }
        });
        ui.menu_button("Help", |ui| {
            ui.label("Keyboard shortcuts");
            ui.separator();
            egui::Grid::new("shortcuts").show(ui, |ui| {
                for (what, keys) in SHORTCUTS {
                    ui.label(*what);
                    ui.label(*keys);
                    ui.end_row();
                }
            });
            ui.separator();
            for line in ABOUT {
                ui.label(*line);
            }
        });
        ui.separator();
        for (w, label) in [
            (Workspace::Curves, "Curves"),
            (Workspace::Surfaces, "Surfaces"),
        ] {
            if ui.selectable_label(state.workspace == w, label).clicked() && state.workspace != w {
                out.push(MenuAction::Workspace(w));
            }
        }
        ui.separator();
        if ui.button("Undo").on_hover_text("Ctrl+Z").clicked() {
            out.push(MenuAction::Undo);
        }
        if ui
            .button("Redo")
            .on_hover_text("Ctrl+Shift+Z / Ctrl+Y")
            .clicked()
        {
            out.push(MenuAction::Redo);
        }
        if ui.button("Fit to view").on_hover_text("F").clicked() {
            out.push(MenuAction::FitViews);
        }
    });
    out
}

/// File › Open recent: the projects opened or saved last (their folders shown, and the whole
/// path on hover), and a way to clear the list; greyed out while it is empty.
fn recent_menu_ui(ui: &mut egui::Ui, recent: &[PathBuf], out: &mut Vec<MenuAction>) {
    ui.add_enabled_ui(!recent.is_empty(), |ui| {
        ui.menu_button("Open recent", |ui| {
            for path in recent {
                if ui
                    .button(files::recent_label(path))
                    .on_hover_text(path.display().to_string())
                    .clicked()
                {
                    out.push(MenuAction::OpenRecent(path.clone()));
                }
            }
            ui.separator();
            if ui.button("Clear the list").clicked() {
                out.push(MenuAction::ClearRecent);
            }
        });
    });
}

/// The shortcuts pressed this frame. Text fields keep their keys (Ctrl+Z there undoes the
/// text, not the document); the file shortcuts work everywhere. `text_had_focus`: a text
/// field had the keyboard at the end of the last frame (an Escape then left the field, which
/// egui has already done, and clears no selection).
pub fn shortcuts(ctx: &egui::Context, text_had_focus: bool) -> Vec<MenuAction> {
    let shortcut = |m, k| KeyboardShortcut::new(m, k);
    let ctrl = Modifiers::COMMAND;
    let ctrl_shift = Modifiers::COMMAND | Modifiers::SHIFT;
    let mut out = Vec::new();
    ctx.input_mut(|i| {
        // Longer shortcuts first: Ctrl+Shift+S must not also count as Ctrl+S.
        if i.consume_shortcut(&shortcut(ctrl_shift, Key::S)) {
            out.push(MenuAction::SaveAs);
        } else if i.consume_shortcut(&shortcut(ctrl, Key::S)) {
            out.push(MenuAction::Save);
        }
        for (key, action) in [
            (Key::O, MenuAction::Open),
            (Key::N, MenuAction::New),
            (Key::E, MenuAction::ExportSelected),
            (Key::Q, MenuAction::Quit),
        ] {
            if i.consume_shortcut(&shortcut(ctrl, key)) {
                out.push(action);
            }
        }
    });
    if ctx.egui_wants_keyboard_input() {
        return out;
    }
    ctx.input_mut(|i| {
        if i.consume_shortcut(&shortcut(ctrl_shift, Key::Z))
            || i.consume_shortcut(&shortcut(ctrl, Key::Y))
        {
            out.push(MenuAction::Redo);
        } else if i.consume_shortcut(&shortcut(ctrl, Key::Z)) {
            out.push(MenuAction::Undo);
        }
        if i.consume_shortcut(&shortcut(ctrl, Key::A)) {
            out.push(MenuAction::SelectAll);
        }
        let plain = !i.modifiers.any();
        if i.key_pressed(Key::Delete) || i.key_pressed(Key::Backspace) {
            out.push(MenuAction::DeleteSelection);
        }
        if plain && i.key_pressed(Key::F) {
            out.push(MenuAction::FitViews);
        }
        if i.key_pressed(Key::Escape) && !text_had_focus {
            out.push(MenuAction::ClearSelection);
        }
    });
    out
}
