//! One frame of the editor: the menu bar, the scheme panel, the views and the status bar are
//! drawn, what they ask for is applied, the caches are updated, and the window title, the
//! autosave and the screenshots follow.

use std::path::PathBuf;
use std::time::Duration;

use egui::{Rect, RichText, ViewportCommand};

use crate::document::Workspace;
use crate::files;
use crate::menu::{self, MenuAction, MenuState};
use crate::shots::PendingShot;
use crate::widgets::ERROR_COLOR;

use super::{STATUS_SECONDS, StudioApp};

/// The scheme panel's widest rows (the surface panel's), about: a panel held narrower than
/// this scrolls sideways.
const NARROW_PANEL: f32 = 440.0;

/// The most lines a status message takes in the status bar (the rest shows on hover).
const STATUS_ROWS: usize = 2;

impl StudioApp {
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
        self.surfaces.picture = false;
        match files::save_png(&path, &image) {
            Ok(()) => self.set_status(
                format!(
                    "Saved {}×{} PNG to {}",
                    image.size[0],
                    image.size[1],
                    crate::files::shown_path(&path)
                ),
                false,
            ),
            Err(e) => {
                let message = format!("Could not save the PNG: {e}");
                if then_close && let Ok(mut slot) = self.screenshot_failure.lock() {
                    *slot = Some(e.to_string());
                }
                self.set_status(message, true);
            }
        }
        if then_close {
            self.allow_close = true;
            ctx.send_viewport_cmd(ViewportCommand::Close);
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
            } else if now - shown_at < 0.25 {
                // The bar takes a few frames to grow to a message of two lines: they are
                // drawn now, not at the next input event.
                ui.ctx().request_repaint_after(Duration::from_millis(40));
            } else {
                ui.ctx()
                    .request_repaint_after(Duration::from_secs_f64(left));
            }
        }
        // The fixed figures first, from the right; the message takes what is left of the bar
        // and wraps onto more lines rather than run under them.
        ui.with_layout(egui::Layout::right_to_left(egui::Align::Center), |ui| {
            let renderer = match &self.gpu {
                Some(a) => format!("GPU: {a}"),
                None => "egui painter (no wgpu)".to_owned(),
            };
            // In at most a quarter of the bar (the whole name on hover): a narrow window
            // shortens the adapter's name before the project's.
            let quarter = (ui.available_width() / 4.0).max(60.0);
            ui.scope(|ui| {
                ui.set_max_width(quarter);
                ui.add(egui::Label::new(RichText::new(renderer.as_str()).weak()).truncate())
                    .on_hover_text(renderer.as_str());
            });
            ui.separator();
            let refine = match self.workspace {
                Workspace::Curves => self.curves.cache.last_update_time(),
                Workspace::Surfaces => self.surfaces.cache.last_update_time(),
            };
            ui.label(RichText::new(format!("refine {:.2} ms", refine.as_secs_f64() * 1e3)).weak());
            ui.separator();
            // The project's file name (its whole path on hover), in at most a third of the bar.
            let (file, path) = match &self.project_path {
                Some(p) => (
                    crate::files::shown_file_name(p),
                    Some(crate::files::shown_path(p)),
                ),
                None => ("unsaved project".to_owned(), None),
            };
            let modified = if self.editor.is_modified() {
                " •"
            } else {
                ""
            };
            let third = ui.available_width() / 3.0;
            ui.scope(|ui| {
                ui.set_max_width(third);
                let label = ui.add(
                    egui::Label::new(RichText::new(format!("{file}{modified}")).weak()).truncate(),
                );
                if let Some(path) = path {
                    label.on_hover_text(path);
                }
            });
            if let Some(s) = &self.status {
                ui.separator();
                let color = if s.error {
                    ERROR_COLOR
                } else {
                    ui.visuals().text_color()
                };
                // At most two lines (the whole message on hover): a long path in a message
                // never makes the bar tall.
                let mut job = egui::text::LayoutJob::simple(
                    s.text.clone(),
                    egui::TextStyle::Body.resolve(ui.style()),
                    color,
                    ui.available_width().max(40.0),
                );
                job.wrap.max_rows = STATUS_ROWS;
                let galley = ui.fonts_mut(|f| f.layout_job(job));
                ui.with_layout(egui::Layout::left_to_right(egui::Align::Center), |ui| {
                    let label = ui.add(egui::Label::new(galley));
                    if label.hovered() {
                        label.on_hover_text(&s.text);
                    }
                });
            }
        });
    }

    fn update_title(&mut self, ctx: &egui::Context) {
        let name = self
            .project_path
            .as_ref()
            .map(|p| crate::files::shown_file_name(p))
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

    /// Applies a point's typed, not yet entered coordinates (one undo step), so that a save,
    /// a quit or another menu action does not drop them.
    /// Applies what the panels' fields hold but was not entered yet: the selected point's
    /// typed coordinates and the typed names of the selected schemes.
    fn apply_typed_fields(&mut self) {
        let doc = self.editor.document();
        let pending = [
            crate::curves::precise::pending_move(&self.curves.panel.coordinates, doc),
            self.curves.panel.pending_rename(doc),
            self.surfaces.panel.pending_rename(doc),
            self.surfaces.panel.pending_vertex_move(doc),
        ];
        for command in pending.into_iter().flatten() {
            self.apply(command);
        }
    }

    fn modal_open(&self) -> bool {
        self.dialog.is_some()
            || self.confirm.is_some()
            || !self.recovery.is_empty()
            || self.surfaces.net_csv_dialog_open()
    }
}

impl eframe::App for StudioApp {
    /// What must run whether or not the window is drawn (eframe calls this before each frame,
    /// and alone while the window is covered or minimised): the end asked for by a signal and
    /// the autosave, so that covered work is saved and a logout does not lose it.
    fn logic(&mut self, ctx: &egui::Context, _frame: &mut eframe::Frame) {
        if self.terminate.load(std::sync::atomic::Ordering::Relaxed) && !self.allow_close {
            self.end_on_request(ctx);
        }
        let now = self.clock(ctx);
        self.autosave_tick(ctx, now);
    }

    fn ui(&mut self, ui: &mut egui::Ui, _frame: &mut eframe::Frame) {
        let ctx = ui.ctx().clone();
        self.frame += 1;
        // egui moves the keyboard focus (Tab, arrows) as the frame ends: the frame after it is
        // drawn at once, or the focus ring stays on the widget before while Return and Space
        // press the one after.
        let moves_focus = ui.input(|i| {
            i.events.iter().any(|e| {
                matches!(
                    e,
                    egui::Event::Key {
                        key: egui::Key::Tab
                            | egui::Key::ArrowUp
                            | egui::Key::ArrowDown
                            | egui::Key::ArrowLeft
                            | egui::Key::ArrowRight,
                        pressed: true,
                        ..
                    }
                )
            })
        });
        if moves_focus {
            ctx.request_repaint();
        }
        if let Some(focus) = &mut self.bare_x {
            focus.frame(&ctx);
        }
        self.poll_shot(&ctx);
        if let Some(path) = self.pending_png.take() {
            let crop = match self.workspace {
                Workspace::Curves => self.curves.rect,
                Workspace::Surfaces => self.surfaces.rect,
            };
            self.request_shot(&ctx, path, crop, false);
        }

        let closing = ui.input(|i| i.viewport().close_requested());
        if closing {
            self.apply_typed_fields();
        }
        if closing && self.editor.is_modified() && !self.allow_close && !self.screenshot_mode {
            ctx.send_viewport_cmd(ViewportCommand::CancelClose);
            self.confirm = Some(MenuAction::Quit);
        }

        if !self.modal_open() {
            let keys = menu::shortcuts(&ctx, self.text_had_focus);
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
                recent_files: &self.recent_files,
            };
            let chosen = menu::menu_bar_ui(ui, &state);
            self.menu_actions.extend(chosen);
        });
        // A panel keeps the size it grew to; the bar with a message is a panel of its own, so
        // it is one line again once the message is gone.
        egui::Panel::bottom(("status bar", self.status.is_some()))
            .resizable(false)
            .show(ui, |ui| self.status_bar_ui(ui));
        let surfaces = self.workspace == Workspace::Surfaces;
        let gpu = self.gpu.is_some();
        // The panel opens at most half the window wide and may be dragged wider, leaving the
        // views 240 points. Its text wraps (and names are cut) at its width, so selecting a
        // point or a scheme of a long name does not widen it; in a narrow window it scrolls
        // sideways where a row cannot wrap.
        let half = (ui.available_width() * 0.5).max(200.0);
        let widest = (ui.available_width() - 240.0).max(half);
        let narrow = half < NARROW_PANEL;
        egui::Panel::left("scheme panel")
            .default_size(340.0_f32.min(half))
            // Narrower, the rows of fields and buttons no longer fit beside their labels.
            .min_size(200.0)
            .max_size(widest)
            .show(ui, |ui| {
                let scroll = if narrow {
                    egui::ScrollArea::both()
                } else {
                    egui::ScrollArea::vertical()
                };
                let width = ui.available_width();
                scroll.show(ui, |ui| {
                    ui.set_max_width(ui.available_width().min(width));
                    // What the preset shows, as File › Presets says on hover.
                    if let Some(about) = &self.preset_about {
                        egui::CollapsingHeader::new("About this preset")
                            .default_open(true)
                            .show(ui, |ui| {
                                ui.label(RichText::new(about).weak());
                            });
                    }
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
            if result.is_ok() {
                self.workspace = Workspace::Surfaces;
            }
            self.report(result);
        }

        let before = self.editor.revision();
        self.handle_actions(actions);
        // Saving, exporting, quitting or replacing the project take typed numbers with them
        // (Undo and the like do not: they would undo the typed move itself).
        if self.menu_actions.iter().any(|a| {
            Self::replaces_document(a)
                || matches!(
                    a,
                    MenuAction::Save
                        | MenuAction::SaveAs
                        | MenuAction::Export { .. }
                        | MenuAction::ExportSelected
                        | MenuAction::ExportSurface(_)
                        | MenuAction::ExportPng
                )
        }) {
            self.apply_typed_fields();
        }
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
        // Again after this frame's commands, so that an edit starts its autosave's wait now.
        let now = self.clock(&ctx);
        self.autosave_tick(&ctx, now);
        self.update_title(&ctx);
        // egui lets go of a text field's focus on Escape before the next frame's shortcuts
        // are read: that Escape dropped the typing, and is no shortcut.
        self.text_had_focus = ctx.egui_wants_keyboard_input();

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
        // Unsaved work that the user chose to keep (a crash, a kill, an end the system asked
        // for) keeps its autosave; a close that saved or discarded it removes this editor's
        // own file, and only that.
        let asked_to_end = self.terminate.load(std::sync::atomic::Ordering::Relaxed);
        if let Some(path) = &self.autosave.path
            && (!self.editor.is_modified() || self.allow_close)
            && !(asked_to_end && self.editor.is_modified())
        {
            files::remove_autosave(path);
        }
    }
}
