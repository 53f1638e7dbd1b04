//! The curve workspace: its refinement cache, 2D views, side panel and analysis.

pub mod analysis;
pub mod cache;
pub mod curvature;
pub mod limit;
pub mod panel;
pub mod precise;
pub mod view;

use std::path::Path;

use egui::{Color32, Rect, Vec2};

use crate::action::Action;
use crate::document::{Command, Document, SavedCamera2d};
use crate::editor::Editor;
use crate::files::{self, CurveFormat};
use cache::RefineCache;
use panel::PanelState;
use view::{Camera2d, Selection, ViewInput, ViewState};

/// The state of the curve workspace that is not part of the document: the cache of refined
/// curves, the selection, the panel, the cameras and the views.
pub struct CurvesWorkspace {
    /// The refined curves of the document.
    pub cache: RefineCache,
    /// The selected control points.
    pub selection: Selection,
    /// The side panel's state.
    pub panel: PanelState,
    cameras: Vec<Camera2d>,
    views: Vec<ViewState>,
    /// Fit the views to the data at the next frame.
    pub fit_pending: bool,
    /// The rectangle the views took in the last frame.
    pub rect: Option<Rect>,
    /// Draw the picture only (no selection or hover marks), for a PNG export.
    pub picture: bool,
}

impl CurvesWorkspace {
    /// The workspace of `document`, refined.
    pub fn new(document: &Document) -> Self {
        let mut cache = RefineCache::new();
        cache.update(document, false);
        CurvesWorkspace {
            cache,
            selection: Selection::default(),
            panel: PanelState::default(),
            cameras: vec![Camera2d::default()],
            views: Vec::new(),
            fit_pending: true,
            rect: None,
            picture: false,
        }
    }

    /// Forgets the selection and the panel's drafts after the document was replaced, and
    /// places the camera as saved (or fits it).
    pub fn reset(&mut self, document: &Document, camera: Option<SavedCamera2d>) {
        self.selection = Selection::default();
        self.panel = PanelState::default();
        self.cache.update(document, false);
        match camera {
            Some(c) => {
                self.cameras = vec![Camera2d {
                    center: c.center,
                    points_per_unit: c.points_per_unit,
                }];
                self.fit_pending = false;
            }
            None => self.fit_pending = true,
        }
    }

    /// The first view's camera, as saved with a project.
    pub fn saved_camera(&self) -> Option<SavedCamera2d> {
        self.cameras.first().map(|c| SavedCamera2d {
            center: c.center,
            points_per_unit: c.points_per_unit,
        })
    }

    /// Whether a view is moving points (a drag in progress).
    pub fn is_moving_points(&self) -> bool {
        self.views.iter().any(ViewState::is_moving_points)
    }

    /// The screen position of world point `p` in view `view`, as last drawn.
    pub fn world_to_screen(
        &self,
        document: &Document,
        view: usize,
        p: [f64; 2],
    ) -> Option<egui::Pos2> {
        let rect = self.views.get(view)?.rect?;
        Some(self.camera_of(document, view)?.to_screen(rect, p))
    }

    /// The screen rectangle of view `view`, as last drawn.
    pub fn view_rect(&self, view: usize) -> Option<Rect> {
        self.views.get(view)?.rect
    }

    fn camera_of(&self, document: &Document, view: usize) -> Option<&Camera2d> {
        let linked = document.view.link_cameras || self.views.len() <= 1;
        self.cameras.get(if linked { 0 } else { view })
    }

    /// Selects every control point of every curve.
    pub fn select_all(&mut self, document: &Document) {
        self.selection.points = document
            .curves
            .iter()
            .enumerate()
            .flat_map(|(ci, c)| (0..c.points.len()).map(move |i| (ci, i)))
            .collect();
    }

    /// The side panel: curves, schemes, rules, noisy data, view options and analysis.
    pub fn panel_ui(&mut self, ui: &mut egui::Ui, document: &Document, actions: &mut Vec<Action>) {
        panel::side_panel_ui(
            ui,
            document,
            &self.cache,
            &mut self.panel,
            &mut self.selection,
            actions,
        );
        analysis::analysis_ui(ui, document, &self.cache, self.panel.selected_scheme);
    }

    /// The views: one, or one per visible scheme side by side.
    pub fn views_ui(
        &mut self,
        ui: &mut egui::Ui,
        document: &Document,
        gpu: bool,
        actions: &mut Vec<Action>,
    ) {
        let rect = ui.available_rect_before_wrap();
        ui.allocate_rect(rect, egui::Sense::hover());
        self.rect = Some(rect);
        let layout = view::view_layout(document);
        let n = layout.len().max(1);
        let gap = 4.0;
        let width = ((rect.width() - gap * (n as f32 - 1.0)) / n as f32).max(1.0);
        // A drag keeps up to date the levels a pane this wide draws.
        let drawn = layout
            .iter()
            .map(|(schemes, _)| view::drawn_curves(document, schemes))
            .max()
            .unwrap_or(1);
        self.cache
            .set_view_width(width * ui.ctx().pixels_per_point(), drawn);
        let rects: Vec<Rect> = (0..n)
            .map(|i| {
                Rect::from_min_size(
                    rect.min + Vec2::new(i as f32 * (width + gap), 0.0),
                    Vec2::new(width, rect.height()),
                )
            })
            .collect();
        if !self.views.is_empty() && self.views.len() != n {
            // A new layout: fit every pane to what it shows.
            self.fit_pending = true;
        }
        self.views.resize_with(n, ViewState::default);
        while self.cameras.len() < n {
            let c = self.cameras[0];
            self.cameras.push(c);
        }
        // A view that only changed height (a status message of two lines came or went, the
        // window's bottom edge moved) keeps what is at its top in place, rather than move the
        // drawing under the pointer by half the change.
        for (i, r) in rects.iter().enumerate() {
            let old = self.views[i].rect;
            if let (Some(old), Some(camera)) = (old, self.cameras.get_mut(i))
                && old.min == r.min
                && old.width() == r.width()
                && old.height() != r.height()
            {
                camera.center[1] +=
                    f64::from(old.height() - r.height()) / 2.0 / camera.points_per_unit;
            }
        }
        let linked = document.view.link_cameras || n == 1;
        if self.fit_pending {
            self.fit_pending = false;
            // Fitted to the curves as they are now: a file opened before the first frame
            // replaced the points after the cache last looked.
            self.cache.update(document, false);
            for (i, (schemes, _)) in layout.iter().enumerate() {
                let shown: Vec<usize> = if linked {
                    layout.iter().flat_map(|(s, _)| s.iter().copied()).collect()
                } else {
                    schemes.clone()
                };
                let (min, max) = view::data_bounds(document, &self.cache, &shown);
                self.cameras[i].fit(rects[i].size(), min, max);
                if linked {
                    let c = self.cameras[0];
                    self.cameras.iter_mut().for_each(|x| *x = c);
                    break;
                }
            }
        }
        for (i, (schemes, caption)) in layout.into_iter().enumerate() {
            let caption = caption.or_else(|| {
                (n > 1).then(|| {
                    schemes
                        .first()
                        .and_then(|&s| document.schemes.get(s))
                        .map(view_caption)
                        .unwrap_or_default()
                })
            });
            let input = ViewInput {
                doc: document,
                cache: &self.cache,
                schemes,
                gpu,
                view_id: i as u64,
                caption,
                picture: self.picture,
            };
            let cam = if linked { 0 } else { i };
            view::curve_view_ui(
                ui,
                rects[i],
                &input,
                &mut self.cameras[cam],
                &mut self.views[i],
                &mut self.selection,
                actions,
            );
        }
        if linked {
            let c = self.cameras[0];
            self.cameras.iter_mut().for_each(|x| *x = c);
        }
        if document.curves.iter().all(|c| c.points.is_empty()) {
            ui.painter().text(
                rect.center(),
                egui::Align2::CENTER_CENTER,
                "Click to add control points",
                egui::FontId::proportional(18.0),
                Color32::GRAY,
            );
        }
    }

    /// Replaces the active curve's points by those of a CSV file (one undo step); the message
    /// says what happened.
    pub fn import_csv(&mut self, editor: &mut Editor, path: &Path) -> Result<String, String> {
        let (points, note) =
            files::import_csv(path).map_err(|e| format!("Could not import: {e}"))?;
        let curve = self.selection.active_curve;
        // An open polygon, as `wlsub refine` reads a CSV: the curve it replaces may be closed,
        // but a list of points says nothing of joining its last to its first.
        let closed = false;
        let n = points.len();
        editor
            .apply(Command::SetCurvePoints {
                curve,
                points,
                closed,
                truth: None,
            })
            .map_err(|e| format!("Could not import {}: {e}", crate::files::shown_path(path)))?;
        self.selection.points.clear();
        self.fit_pending = true;
        let mut text = format!(
            "Imported {} from {} as an open polygon",
            crate::widgets::count(n, "point", "points"),
            crate::files::shown_path(path)
        );
        if let Some(note) = note {
            text.push_str(&format!(" ({note})"));
        }
        Ok(text)
    }

    /// Exports the refined active curve of scheme `scheme`; the message says what was written.
    pub fn export_curve(
        &mut self,
        document: &Document,
        path: &Path,
        scheme: usize,
        format: CurveFormat,
    ) -> Result<String, String> {
        let target = files::ExportTarget::Curve {
            curve: self.selection.active_curve,
            scheme,
            format,
        };
        files::export_document(document, &target, path)
            .map(|summary| summary.to_string())
            .map_err(|e| format!("Could not export: {e}"))
    }
}

/// The caption of a side-by-side view of scheme `s`: its settings, with the start level (when
/// not 0) and the levels, which tell two views of one scheme apart (the non-stationary preset
/// shows one at k₀ = 0 and one at k₀ = 2).
pub fn view_caption(s: &crate::document::ComparedScheme) -> String {
    let mut text = s.params.describe();
    // A non-stationary scheme's start level matters even at 0 (its neighbour may be at 2).
    if s.start_level > 0 || s.params.is_non_stationary() {
        text.push_str(&format!(", k₀ = {}", s.start_level));
    }
    text.push_str(&format!(", {} levels", s.levels));
    text
}

#[cfg(test)]
mod caption_tests {
    use super::*;

    #[test]
    fn captions_tell_start_levels_apart() {
        let mut s = crate::document::ComparedScheme {
            levels: 5,
            ..Default::default()
        };
        let at_zero = view_caption(&s);
        assert!(
            at_zero.ends_with(", 5 levels") && !at_zero.contains("k₀"),
            "{at_zero}"
        );
        let cosine = crate::document::ComparedScheme {
            params: wlsub_core::SchemeParams::default().with_weight(wlsub_core::Weight::Cosine),
            ..s.clone()
        };
        assert!(view_caption(&cosine).contains(", k₀ = 0, 5 levels"));
        s.start_level = 2;
        let at_two = view_caption(&s);
        assert!(at_two.contains(", k₀ = 2, 5 levels"), "{at_two}");
        assert_ne!(at_zero, at_two);
    }
}
