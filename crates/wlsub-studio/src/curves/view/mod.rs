//! The 2D viewport: draws control polygons and refined curves (through wlsub-render, or egui's
//! painter when there is no GPU), and turns pointer input into [`Action`]s.
//!
//! Mouse: click empty space to add a point (at the nearer end of an open curve), click an edge
//! to insert a point on it, drag a point to move it (with the other selected points),
//! shift-click to add to the selection, drag on empty space to select with a box, right-click
//! for a context menu, middle- or right-drag to pan, scroll to zoom.

use std::collections::BTreeSet;

use eframe::egui_wgpu;
use egui::{PointerButton, Pos2, Rect, Sense};

use crate::action::Action;
use crate::curves::cache::RefineCache;
use crate::curves::{curvature, precise};
use crate::document::{Command, Document, Layout};
use crate::gpu::CurveCallback;

mod camera;
mod context_menu;
mod overlays;
mod pick;
mod scene;

pub use camera::{Camera2d, Frame};
use context_menu::context_menu_ui;
pub use overlays::grid_step;
use overlays::{paint_grid, paint_overlays};
use pick::append_index;
pub use pick::{EDGE_PICK_DISTANCE, Hit, hit_test};
pub use scene::drawn_curves;
use scene::paint_scene_with_egui;
pub(crate) use scene::{build_scene, palette};

/// The control points picked, and the curve new points go to.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Selection {
    /// Selected (curve, index) pairs.
    pub points: BTreeSet<(usize, usize)>,
    /// The curve that clicks add points to.
    pub active_curve: usize,
    /// The point the last click added (or inserted), while it is the selection: the next
    /// click beside it adds another, as a pen does, where a click beside points the user
    /// selected deselects them.
    pub just_added: Option<(usize, usize)>,
}

impl Selection {
    /// Whether the selection is the one point the last click added.
    fn is_just_added(&self) -> bool {
        self.just_added
            .is_some_and(|p| self.points.len() == 1 && self.points.contains(&p))
    }

    /// Drops entries that no longer exist in `doc` (after undo, delete, open).
    pub fn sanitize(&mut self, doc: &Document) {
        self.points.retain(|&(c, i)| {
            doc.curves
                .get(c)
                .is_some_and(|curve| i < curve.points.len())
        });
        if self.active_curve >= doc.curves.len() {
            self.active_curve = 0;
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq)]
enum Drag {
    /// Moving the selection with point `grabbed`, which was at `origin` (world units) when the
    /// pointer was pressed at `press` (screen points).
    Move {
        grabbed: (usize, usize),
        origin: [f64; 2],
        press: Pos2,
    },
    Box {
        start: Pos2,
        additive: bool,
    },
}

/// Pointer state of one view (not saved, not undone).
#[derive(Clone, Debug, Default)]
pub struct ViewState {
    hover: Option<Hit>,
    drag: Option<Drag>,
    context: Option<Hit>,
    /// The press of the current click closed a menu or a popup: the click does nothing else.
    press_closed_popup: bool,
    /// Where the view was on screen in the last frame.
    pub rect: Option<Rect>,
}

impl ViewState {
    /// Whether a drag of points is under way.
    pub fn is_moving_points(&self) -> bool {
        matches!(self.drag, Some(Drag::Move { .. }))
    }
}

/// What a view shows.
pub struct ViewInput<'a> {
    /// The document.
    pub doc: &'a Document,
    /// Its refinements.
    pub cache: &'a RefineCache,
    /// The schemes drawn in this view.
    pub schemes: Vec<usize>,
    /// Whether a wgpu renderer is registered (otherwise egui's painter draws).
    pub gpu: bool,
    /// The view's id (its GPU buffers).
    pub view_id: u64,
    /// A caption drawn in the view's corner.
    pub caption: Option<String>,
    /// Draw the picture only, without the selection, hover marks or a selection box (for
    /// PNG exports).
    pub picture: bool,
}

/// The bounding box of what a view shows (control points and refined curves).
pub fn data_bounds(doc: &Document, cache: &RefineCache, schemes: &[usize]) -> ([f64; 2], [f64; 2]) {
    let mut min = [f64::INFINITY; 2];
    let mut max = [f64::NEG_INFINITY; 2];
    let mut add = |p: &[f64; 2]| {
        for d in 0..2 {
            min[d] = min[d].min(p[d]);
            max[d] = max[d].max(p[d]);
        }
    };
    for (ci, curve) in doc.curves.iter().enumerate() {
        curve.points.iter().for_each(&mut add);
        for &si in schemes {
            if let Some(f) = cache.refined(ci, si).and_then(|r| r.finest()) {
                f.iter().for_each(&mut add);
            }
        }
    }
    (min, max)
}

/// Shows one 2D view filling `rect`, returning what the user did as actions.
pub fn curve_view_ui(
    ui: &mut egui::Ui,
    rect: Rect,
    input: &ViewInput<'_>,
    camera: &mut Camera2d,
    state: &mut ViewState,
    selection: &mut Selection,
    actions: &mut Vec<Action>,
) {
    let id = ui.make_persistent_id(("curve view", input.view_id));
    let response = ui.interact(rect, id, Sense::click_and_drag());
    let response = response.on_hover_cursor(if state.is_moving_points() {
        egui::CursorIcon::Grabbing
    } else {
        egui::CursorIcon::Crosshair
    });
    state.rect = Some(rect);
    let doc = input.doc;
    let ppp = ui.ctx().pixels_per_point();
    let modifiers = ui.input(|i| i.modifiers);
    if ui.input(|i| i.pointer.primary_pressed()) {
        state.press_closed_popup = ui.ctx().any_popup_open() || egui::Popup::is_any_open(ui.ctx());
    }

    // Zoom and pan.
    if let Some(pos) = response.hover_pos() {
        let (scroll, zoom) = ui.input(|i| (i.smooth_scroll_delta.y, i.zoom_delta()));
        let factor = f64::from(zoom) * (f64::from(scroll) * 0.003).exp();
        if (factor - 1.0).abs() > 1e-6 {
            camera.zoom_about(rect, pos, factor);
        }
    }
    if response.dragged_by(PointerButton::Middle) || response.dragged_by(PointerButton::Secondary) {
        camera.pan(response.drag_delta());
    }

    // Hover.
    state.hover = response
        .hover_pos()
        .map(|pos| hit_test(doc, camera, rect, pos));

    // Primary drag: move points or select with a box.
    if response.drag_started_by(PointerButton::Primary) {
        let origin = ui
            .input(|i| i.pointer.press_origin())
            .or(response.interact_pointer_pos())
            .unwrap_or(rect.center());
        match hit_test(doc, camera, rect, origin) {
            Hit::Point { curve, index } => {
                if modifiers.shift {
                    selection.points.insert((curve, index));
                } else if !selection.points.contains(&(curve, index)) {
                    selection.points.clear();
                    selection.points.insert((curve, index));
                }
                selection.active_curve = curve;
                state.drag = Some(Drag::Move {
                    grabbed: (curve, index),
                    origin: doc
                        .curves
                        .get(curve)
                        .and_then(|c| c.points.get(index))
                        .copied()
                        .unwrap_or_else(|| camera.to_world(rect, origin)),
                    press: origin,
                });
                actions.push(Action::BeginGesture);
            }
            _ => {
                state.drag = Some(Drag::Box {
                    start: origin,
                    additive: modifiers.shift,
                });
            }
        }
    }
    let snapping = doc.view.snap_to_grid || modifiers.ctrl || modifiers.command;
    if response.dragged_by(PointerButton::Primary)
        && let (
            Some(Drag::Move {
                grabbed,
                origin,
                press,
            }),
            Some(pos),
        ) = (state.drag, response.interact_pointer_pos())
        && let Some(at) = doc
            .curves
            .get(grabbed.0)
            .and_then(|c| c.points.get(grabbed.1))
    {
        // The grabbed point follows the pointer (onto the grid when snapping, else onto the
        // shortest decimals the pointer can tell apart); the other selected points move with it.
        let moved = [f64::from(pos.x - press.x), f64::from(pos.y - press.y)];
        let target = if snapping {
            precise::snap(
                precise::dragged(origin, moved, camera.points_per_unit),
                grid_step(camera.points_per_unit),
            )
        } else {
            precise::dragged(origin, moved, camera.points_per_unit)
        };
        let delta = [target[0] - at[0], target[1] - at[1]];
        if delta != [0.0, 0.0] && !selection.points.is_empty() {
            actions.push(Action::Apply(Command::MovePoints {
                points: selection.points.iter().copied().collect(),
                delta,
            }));
        }
    }
    if response.drag_stopped_by(PointerButton::Primary)
        || (state.drag.is_some() && !response.is_pointer_button_down_on() && !response.dragged())
    {
        match state.drag.take() {
            Some(Drag::Move { .. }) => actions.push(Action::EndGesture),
            Some(Drag::Box { start, additive }) => {
                let end = response
                    .interact_pointer_pos()
                    .or(response.hover_pos())
                    .unwrap_or(start);
                let area = Rect::from_two_pos(start, end);
                if !additive {
                    selection.points.clear();
                }
                for (ci, curve) in doc.curves.iter().enumerate() {
                    for (i, p) in curve.points.iter().enumerate() {
                        if area.contains(camera.to_screen(rect, *p)) {
                            selection.points.insert((ci, i));
                        }
                    }
                }
            }
            None => {}
        }
    }
    if state.drag.is_some() && ui.input(|i| i.key_pressed(egui::Key::Escape)) {
        if state.is_moving_points() {
            actions.push(Action::CancelGesture);
        }
        state.drag = None;
    }

    // Clicks: select, insert on an edge, add a point.
    if response.clicked_by(PointerButton::Primary)
        && !std::mem::take(&mut state.press_closed_popup)
        && let Some(pos) = response.interact_pointer_pos()
    {
        match hit_test(doc, camera, rect, pos) {
            Hit::Point { curve, index } => {
                selection.just_added = None;
                if modifiers.shift {
                    if !selection.points.remove(&(curve, index)) {
                        selection.points.insert((curve, index));
                    }
                } else {
                    selection.points.clear();
                    selection.points.insert((curve, index));
                }
                selection.active_curve = curve;
            }
            Hit::Edge { curve, index, at } => {
                actions.push(Action::Apply(Command::InsertPoint {
                    curve,
                    index: index + 1,
                    position: at,
                }));
                selection.points.clear();
                selection.points.insert((curve, index + 1));
                selection.active_curve = curve;
                selection.just_added = Some((curve, index + 1));
            }
            Hit::Empty { .. }
                if !selection.points.is_empty()
                    && !modifiers.shift
                    && !selection.is_just_added() =>
            {
                // A click beside points the user selected deselects them; the next one adds
                // a point.
                selection.points.clear();
            }
            Hit::Empty { at } => {
                let curve = selection
                    .active_curve
                    .min(doc.curves.len().saturating_sub(1));
                let index = append_index(doc, curve, at);
                actions.push(Action::Apply(Command::InsertPoint {
                    curve,
                    index,
                    position: at,
                }));
                selection.points.clear();
                selection.points.insert((curve, index));
                selection.just_added = Some((curve, index));
            }
        }
    }

    // Context menu.
    if response.secondary_clicked()
        && let Some(pos) = response.interact_pointer_pos()
    {
        state.context = Some(hit_test(doc, camera, rect, pos));
    }
    response.context_menu(|ui| {
        context_menu_ui(ui, doc, state.context, selection, actions);
    });

    // Drawing.
    let painter = ui.painter_at(rect);
    let pal = palette(ui.visuals().dark_mode);
    painter.rect_filled(rect, 0.0, pal.background);
    paint_grid(&painter, rect, camera, &pal, snapping);
    let frame = Frame::of(camera, rect, ppp, drawn_curves(doc, &input.schemes));
    let (scene, changes) = build_scene(input, &pal, ppp, &frame);
    if input.gpu {
        painter.add(egui_wgpu::Callback::new_paint_callback(
            rect,
            CurveCallback {
                view_id: input.view_id,
                scene,
                changes,
                view: camera.view2d(rect, ppp),
            },
        ));
    } else {
        paint_scene_with_egui(&painter, rect, camera, &scene, ppp);
    }
    curvature::paint_combs(&painter, rect, doc, input.cache, &input.schemes, camera);
    paint_overlays(&painter, rect, input, camera, state, selection, &pal);
}

/// The views of the current layout: (schemes shown, caption) per view.
pub fn view_layout(doc: &Document) -> Vec<(Vec<usize>, Option<String>)> {
    let visible: Vec<usize> = doc
        .schemes
        .iter()
        .enumerate()
        .filter(|(_, s)| s.visible)
        .map(|(i, _)| i)
        .collect();
    match doc.view.layout {
        Layout::SideBySide if visible.len() > 1 => {
            visible.iter().map(|&i| (vec![i], None)).collect()
        }
        _ => vec![(visible, None)],
    }
}
