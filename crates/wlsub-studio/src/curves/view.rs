//! The 2D viewport: draws control polygons and refined curves (through wlsub-render, or egui's
//! painter when there is no GPU), and turns pointer input into [`Action`]s.
//!
//! Mouse: click empty space to add a point (at the nearer end of an open curve), click an edge
//! to insert a point on it, drag a point to move it (with the other selected points),
//! shift-click to add to the selection, drag on empty space to select with a box, right-click
//! for a context menu, middle- or right-drag to pan, scroll to zoom.

use std::collections::BTreeSet;

use eframe::egui_wgpu;
use egui::{Align2, Color32, FontId, PointerButton, Pos2, Rect, Sense, Shape, Stroke, Vec2};
use wlsub_render::{CurveLayer, CurveLayerKind, CurveScene, View2d};

use crate::action::Action;
use crate::buffers::{ChangeLog, GpuPoints};
use crate::curves::cache::RefineCache;
use crate::curves::{curvature, precise};
use crate::document::{Command, Document, Layout, Rgba};
use crate::gpu::CurveCallback;
use crate::widgets::PICK_RADIUS;

/// Pixel distance within which a pointer picks a polygon edge.
pub const EDGE_PICK_DISTANCE: f32 = 6.0;

/// A camera of a 2D view.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Camera2d {
    /// The world point at the centre of the view.
    pub center: [f64; 2],
    /// Zoom: logical points per world unit.
    pub points_per_unit: f64,
}

impl Default for Camera2d {
    fn default() -> Self {
        Camera2d {
            center: [0.0, 0.0],
            points_per_unit: 100.0,
        }
    }
}

/// The most a view zooms in or out.
const ZOOM_RANGE: (f64, f64) = (1e-6, 1e9);

impl Camera2d {
    /// The screen position of world point `p` in a view occupying `rect`.
    pub fn to_screen(&self, rect: Rect, p: [f64; 2]) -> Pos2 {
        let c = rect.center();
        Pos2::new(
            c.x + ((p[0] - self.center[0]) * self.points_per_unit) as f32,
            c.y - ((p[1] - self.center[1]) * self.points_per_unit) as f32,
        )
    }

    /// The world point under screen position `pos`.
    pub fn to_world(&self, rect: Rect, pos: Pos2) -> [f64; 2] {
        let c = rect.center();
        [
            self.center[0] + f64::from(pos.x - c.x) / self.points_per_unit,
            self.center[1] - f64::from(pos.y - c.y) / self.points_per_unit,
        ]
    }

    /// Zooms by `factor` keeping the world point under `pos` in place.
    pub fn zoom_about(&mut self, rect: Rect, pos: Pos2, factor: f64) {
        if !(factor.is_finite() && factor > 0.0) {
            return;
        }
        let before = self.to_world(rect, pos);
        self.points_per_unit = (self.points_per_unit * factor).clamp(ZOOM_RANGE.0, ZOOM_RANGE.1);
        let after = self.to_world(rect, pos);
        self.center = [
            self.center[0] + before[0] - after[0],
            self.center[1] + before[1] - after[1],
        ];
    }

    /// Moves the view by a screen offset.
    pub fn pan(&mut self, delta: Vec2) {
        self.center[0] -= f64::from(delta.x) / self.points_per_unit;
        self.center[1] += f64::from(delta.y) / self.points_per_unit;
    }

    /// Shows the box `min..max` in a view of size `size` with a margin.
    pub fn fit(&mut self, size: Vec2, min: [f64; 2], max: [f64; 2]) {
        let finite = min.iter().chain(&max).all(|v| v.is_finite());
        if !finite || min[0] > max[0] || min[1] > max[1] {
            *self = Camera2d::default();
            return;
        }
        let w = (max[0] - min[0]).max(1e-9);
        let h = (max[1] - min[1]).max(1e-9);
        let (w, h) = if w < 1e-6 && h < 1e-6 {
            (2.0, 2.0)
        } else {
            (w, h)
        };
        let usable = [
            f64::from(size.x.max(50.0)) * 0.86,
            f64::from(size.y.max(50.0)) * 0.86,
        ];
        self.points_per_unit = (usable[0] / w)
            .min(usable[1] / h)
            .clamp(ZOOM_RANGE.0, ZOOM_RANGE.1);
        self.center = [0.5 * (min[0] + max[0]), 0.5 * (min[1] + max[1])];
    }

    /// The renderer's view for a view occupying `rect` at `pixels_per_point`.
    pub fn view2d(&self, rect: Rect, pixels_per_point: f32) -> View2d {
        View2d {
            center: self.center,
            pixels_per_unit: self.points_per_unit * f64::from(pixels_per_point),
            size_px: [
                (rect.width() * pixels_per_point).round(),
                (rect.height() * pixels_per_point).round(),
            ],
        }
    }
}

/// The control points picked, and the curve new points go to.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Selection {
    /// Selected (curve, index) pairs.
    pub points: BTreeSet<(usize, usize)>,
    /// The curve that clicks add points to.
    pub active_curve: usize,
}

impl Selection {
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

/// What is under the pointer.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Hit {
    /// A control point.
    Point {
        /// The curve.
        curve: usize,
        /// The point.
        index: usize,
    },
    /// A polygon edge from point `index` to the next one.
    Edge {
        /// The curve.
        curve: usize,
        /// The edge's first point.
        index: usize,
        /// The world position on the edge nearest the pointer.
        at: [f64; 2],
    },
    /// Nothing.
    Empty {
        /// The world position.
        at: [f64; 2],
    },
}

#[derive(Clone, Copy, Debug, PartialEq)]
enum Drag {
    /// Moving the selection with point `grabbed`, which was at `origin` when the pointer was at
    /// `anchor` (world units).
    Move {
        grabbed: (usize, usize),
        origin: [f64; 2],
        anchor: [f64; 2],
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

fn color32(c: Rgba) -> Color32 {
    Color32::from_rgba_unmultiplied(c[0], c[1], c[2], c[3])
}

/// The colours of the view's own elements, for light and dark themes.
pub(crate) struct Palette {
    background: Color32,
    grid: Color32,
    axis: Color32,
    polygon: Rgba,
    control_points: Rgba,
    truth: Rgba,
    text: Color32,
}

pub(crate) fn palette(dark: bool) -> Palette {
    if dark {
        Palette {
            background: Color32::from_rgb(24, 24, 28),
            grid: Color32::from_rgb(40, 40, 46),
            axis: Color32::from_rgb(70, 70, 80),
            polygon: [150, 150, 160, 255],
            control_points: [235, 235, 235, 255],
            truth: [120, 200, 120, 200],
            text: Color32::from_rgb(220, 220, 220),
        }
    } else {
        Palette {
            background: Color32::from_rgb(252, 252, 250),
            grid: Color32::from_rgb(232, 232, 230),
            axis: Color32::from_rgb(200, 200, 196),
            polygon: [120, 120, 120, 255],
            control_points: [255, 255, 255, 255],
            truth: [60, 150, 60, 200],
            text: Color32::from_rgb(40, 40, 40),
        }
    }
}

/// The layers of a scene and, for each, what changed between its recent revisions (the GPU
/// bridge turns that into the layer's `dirty` range for the renderer of each view).
#[derive(Default)]
struct SceneBuilder {
    layers: Vec<CurveLayer>,
    changes: Vec<ChangeLog>,
}

impl SceneBuilder {
    fn push(&mut self, kind: CurveLayerKind, data: &GpuPoints, color: Rgba) {
        self.layers.push(CurveLayer {
            kind,
            points: data.points.clone(),
            color,
            revision: data.revision,
            dirty: None,
            visible: true,
        });
        self.changes.push(data.changes.clone());
    }
}

/// The dense true curve of sampled data, computed once per kind.
fn truth_points(curve: wlsub_core::samples::TestCurve) -> GpuPoints {
    use std::sync::OnceLock;
    static CACHE: OnceLock<Vec<(wlsub_core::samples::TestCurve, GpuPoints)>> = OnceLock::new();
    let all = CACHE.get_or_init(|| {
        wlsub_core::samples::TestCurve::ALL
            .iter()
            .map(|&c| (c, GpuPoints::new(&c.dense())))
            .collect()
    });
    all.iter()
        .find(|(c, _)| *c == curve)
        .map(|(_, g)| g.clone())
        .unwrap_or_else(|| GpuPoints::new(&[]))
}

/// The part of the world plane a view shows and how many points of a curve it draws.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Frame {
    /// The lower-left corner in world coordinates.
    pub min: [f64; 2],
    /// The upper-right corner in world coordinates.
    pub max: [f64; 2],
    /// The most points of one curve worth drawing ([`super::cache::draw_budget`]).
    pub budget: usize,
}

impl Frame {
    /// What `camera` shows in `rect` (logical points, `ppp` physical pixels per point), drawing
    /// `curves` refined curves.
    pub fn of(camera: &Camera2d, rect: Rect, ppp: f32, curves: usize) -> Self {
        let a = camera.to_world(rect, rect.left_bottom());
        let b = camera.to_world(rect, rect.right_top());
        Frame {
            min: [a[0].min(b[0]), a[1].min(b[1])],
            max: [a[0].max(b[0]), a[1].max(b[1])],
            budget: super::cache::draw_budget(rect.width() * ppp, curves),
        }
    }

    /// Whether world point `p` is inside.
    pub fn contains(&self, p: [f64; 2]) -> bool {
        (self.min[0]..=self.max[0]).contains(&p[0]) && (self.min[1]..=self.max[1]).contains(&p[1])
    }
}

/// How many refined curves a view showing `schemes` draws.
pub fn drawn_curves(doc: &Document, schemes: &[usize]) -> usize {
    let curves = doc.curves.iter().filter(|c| !c.points.is_empty()).count();
    (schemes.len() * curves).max(1)
}

/// Builds the layers of a view (widths in physical pixels). Each refined curve is drawn at
/// its [`super::cache::Refined::display_level`] for `frame`.
pub(crate) fn build_scene(
    input: &ViewInput<'_>,
    pal: &Palette,
    ppp: f32,
    frame: &Frame,
) -> (CurveScene, Vec<ChangeLog>) {
    let doc = input.doc;
    let opts = &doc.view;
    let mut layers = SceneBuilder::default();
    if opts.true_curve {
        for curve in &doc.curves {
            if let Some(t) = &curve.truth {
                layers.push(
                    CurveLayerKind::Polyline {
                        closed: t.curve.closed(),
                        width_px: 1.5 * ppp,
                    },
                    &truth_points(t.curve),
                    pal.truth,
                );
            }
        }
    }
    if opts.control_polygon {
        for (ci, curve) in doc.curves.iter().enumerate() {
            if let Some(ctrl) = input.cache.control_gpu(ci) {
                layers.push(
                    CurveLayerKind::Polyline {
                        closed: curve.closed,
                        width_px: 1.25 * ppp,
                    },
                    ctrl,
                    pal.polygon,
                );
            }
        }
    }
    for &si in &input.schemes {
        let Some(s) = doc.schemes.get(si) else {
            continue;
        };
        for ci in 0..doc.curves.len() {
            let Some(r) = input.cache.refined(ci, si) else {
                continue;
            };
            let mut color = s.color;
            if r.error.is_some() {
                color[3] /= 3;
            }
            let shown = r.display_level(frame.budget, |p| frame.contains(p));
            if opts.level_points && shown > 1 {
                let inner = &r.gpu_levels[1..shown];
                for (k, level) in inner.iter().enumerate() {
                    let mut c = color;
                    c[3] = (70 + 120 * (k + 1) / inner.len().max(1)) as u8;
                    layers.push(
                        CurveLayerKind::Points {
                            radius_px: (4.0 - k as f32 * 0.5).max(1.8) * ppp,
                            outline: false,
                        },
                        level,
                        c,
                    );
                }
            }
            let Some(finest) = r.gpu_level(shown) else {
                continue;
            };
            if opts.refined_curve {
                layers.push(
                    CurveLayerKind::Polyline {
                        closed: r.closed,
                        width_px: 2.25 * ppp,
                    },
                    finest,
                    color,
                );
            }
            if opts.refined_points {
                layers.push(
                    CurveLayerKind::Points {
                        radius_px: 2.25 * ppp,
                        outline: false,
                    },
                    finest,
                    color,
                );
            }
        }
    }
    if opts.control_points {
        for ci in 0..doc.curves.len() {
            if let Some(ctrl) = input.cache.control_gpu(ci) {
                layers.push(
                    CurveLayerKind::Points {
                        radius_px: 4.5 * ppp,
                        outline: true,
                    },
                    ctrl,
                    pal.control_points,
                );
            }
        }
    }
    (
        CurveScene {
            layers: layers.layers,
        },
        layers.changes,
    )
}

/// Draws a scene with egui's painter (the fallback without wgpu).
fn paint_scene_with_egui(
    painter: &egui::Painter,
    rect: Rect,
    camera: &Camera2d,
    scene: &CurveScene,
    ppp: f32,
) {
    for l in &scene.layers {
        if !l.visible {
            continue;
        }
        let color = color32(l.color);
        let pts: Vec<Pos2> = l
            .points
            .iter()
            .map(|p| camera.to_screen(rect, [f64::from(p[0]), f64::from(p[1])]))
            .collect();
        match l.kind {
            CurveLayerKind::Polyline { closed, width_px } => {
                let stroke = Stroke::new(width_px / ppp, color);
                if closed && pts.len() > 2 {
                    painter.add(Shape::closed_line(pts, stroke));
                } else if pts.len() > 1 {
                    painter.add(Shape::line(pts, stroke));
                }
            }
            CurveLayerKind::Points { radius_px, outline } => {
                let r = radius_px / ppp;
                for p in pts {
                    if rect.expand(r).contains(p) {
                        if outline {
                            painter.circle(p, r, color, Stroke::new(1.0, Color32::from_gray(20)));
                        } else {
                            painter.circle_filled(p, r, color);
                        }
                    }
                }
            }
        }
    }
}

/// The spacing of the grid drawn (and snapped to) at a zoom of `points_per_unit`: 1, 2 or 5
/// times a power of ten, about 80 points on screen.
pub fn grid_step(points_per_unit: f64) -> f64 {
    let raw = 80.0 / points_per_unit;
    let base = 10f64.powf(raw.log10().floor());
    for m in [1.0, 2.0, 5.0, 10.0] {
        if base * m >= raw {
            return base * m;
        }
    }
    base * 10.0
}

fn paint_grid(painter: &egui::Painter, rect: Rect, camera: &Camera2d, pal: &Palette, snap: bool) {
    let step = grid_step(camera.points_per_unit);
    if !(step.is_finite() && step > 0.0) {
        return;
    }
    let min = camera.to_world(rect, rect.left_bottom());
    let max = camera.to_world(rect, rect.right_top());
    // Lines by integer index, so the loops end even where `x + step == x` in floating point.
    let (kx0, kx1) = ((min[0] / step).floor(), (max[0] / step).ceil());
    let (ky0, ky1) = ((min[1] / step).floor(), (max[1] / step).ceil());
    if !(kx1 - kx0 <= 400.0 && ky1 - ky0 <= 400.0) {
        return;
    }
    for i in 0..=(kx1 - kx0) as usize {
        let x = (kx0 + i as f64) * step;
        let sx = camera.to_screen(rect, [x, 0.0]).x;
        let color = if x.abs() < step * 1e-6 {
            pal.axis
        } else {
            pal.grid
        };
        painter.vline(sx, rect.y_range(), Stroke::new(1.0, color));
    }
    for i in 0..=(ky1 - ky0) as usize {
        let y = (ky0 + i as f64) * step;
        let sy = camera.to_screen(rect, [0.0, y]).y;
        let color = if y.abs() < step * 1e-6 {
            pal.axis
        } else {
            pal.grid
        };
        painter.hline(rect.x_range(), sy, Stroke::new(1.0, color));
    }
    painter.text(
        rect.left_bottom() + Vec2::new(6.0, -4.0),
        Align2::LEFT_BOTTOM,
        format!(
            "grid {}{}",
            trim_number(step),
            if snap { " (snapping)" } else { "" }
        ),
        FontId::proportional(12.5),
        pal.axis,
    );
}

fn trim_number(v: f64) -> String {
    let s = format!("{v:.6}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    s.to_owned()
}

fn distance_to_segment(p: Pos2, a: Pos2, b: Pos2) -> (f32, f32) {
    let ab = b - a;
    let len2 = ab.length_sq();
    let t = if len2 > 0.0 {
        ((p - a).dot(ab) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    ((a + ab * t - p).length(), t)
}

/// What is under screen position `pos` in a view of `rect`.
pub fn hit_test(doc: &Document, camera: &Camera2d, rect: Rect, pos: Pos2) -> Hit {
    let mut best: Option<(f32, Hit)> = None;
    for (ci, curve) in doc.curves.iter().enumerate() {
        for (i, p) in curve.points.iter().enumerate() {
            let d = camera.to_screen(rect, *p).distance(pos);
            if d <= PICK_RADIUS && best.is_none_or(|(bd, _)| d < bd) {
                best = Some((
                    d,
                    Hit::Point {
                        curve: ci,
                        index: i,
                    },
                ));
            }
        }
    }
    if let Some((_, hit)) = best {
        return hit;
    }
    if doc.view.control_polygon {
        let mut best_edge: Option<(f32, Hit)> = None;
        for (ci, curve) in doc.curves.iter().enumerate() {
            let n = curve.points.len();
            let edges = if curve.closed && n > 2 {
                n
            } else {
                n.saturating_sub(1)
            };
            for i in 0..edges {
                let a = curve.points[i];
                let b = curve.points[(i + 1) % n];
                let (d, t) =
                    distance_to_segment(pos, camera.to_screen(rect, a), camera.to_screen(rect, b));
                if d <= EDGE_PICK_DISTANCE && best_edge.is_none_or(|(bd, _)| d < bd) {
                    let t = f64::from(t);
                    let at = [a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])];
                    best_edge = Some((
                        d,
                        Hit::Edge {
                            curve: ci,
                            index: i,
                            at,
                        },
                    ));
                }
            }
        }
        if let Some((_, hit)) = best_edge {
            return hit;
        }
    }
    Hit::Empty {
        at: camera.to_world(rect, pos),
    }
}

/// Where a click on empty space adds a point to `curve`: the nearer end of an open curve.
fn append_index(doc: &Document, curve: usize, at: [f64; 2]) -> usize {
    let Some(c) = doc.curves.get(curve) else {
        return 0;
    };
    let n = c.points.len();
    let d = |p: [f64; 2]| (p[0] - at[0]).hypot(p[1] - at[1]);
    if c.closed && n >= 3 {
        // Into the edge whose detour through the new point is shortest, so a closed polygon
        // grows without a crossing edge back to its start.
        let detour = |i: usize| {
            let (a, b) = (c.points[i], c.points[(i + 1) % n]);
            d(a) + d(b) - (a[0] - b[0]).hypot(a[1] - b[1])
        };
        let best = (0..n)
            .min_by(|&i, &j| detour(i).total_cmp(&detour(j)))
            .unwrap_or(n - 1);
        return best + 1;
    }
    if c.closed || n < 2 {
        return n;
    }
    if d(c.points[0]) < d(c.points[n - 1]) {
        0
    } else {
        n
    }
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
                    anchor: camera.to_world(rect, origin),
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
                anchor,
            }),
            Some(pos),
        ) = (state.drag, response.interact_pointer_pos())
        && let Some(at) = doc
            .curves
            .get(grabbed.0)
            .and_then(|c| c.points.get(grabbed.1))
    {
        // The grabbed point follows the pointer (onto the grid when snapping); the other
        // selected points move with it.
        let now = camera.to_world(rect, pos);
        let mut target = [
            origin[0] + now[0] - anchor[0],
            origin[1] + now[1] - anchor[1],
        ];
        if snapping {
            target = precise::snap(target, grid_step(camera.points_per_unit));
        }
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
            }
            Hit::Empty { .. } if !selection.points.is_empty() && !modifiers.shift => {
                // A click beside the selection deselects; the next one adds a point.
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

fn paint_overlays(
    painter: &egui::Painter,
    rect: Rect,
    input: &ViewInput<'_>,
    camera: &Camera2d,
    state: &ViewState,
    selection: &Selection,
    pal: &Palette,
) {
    let doc = input.doc;
    let accent = Color32::from_rgb(255, 170, 0);
    let selection = if input.picture {
        &Selection::default()
    } else {
        selection
    };
    let hover = if input.picture { None } else { state.hover };
    let drag = if input.picture { None } else { state.drag };
    for &(c, i) in &selection.points {
        if let Some(p) = doc.curves.get(c).and_then(|curve| curve.points.get(i)) {
            painter.circle_stroke(camera.to_screen(rect, *p), 7.5, Stroke::new(2.5, accent));
        }
    }
    match hover {
        Some(Hit::Point { curve, index }) => {
            if let Some(p) = doc.curves.get(curve).and_then(|c| c.points.get(index)) {
                let s = camera.to_screen(rect, *p);
                painter.circle_stroke(s, 9.0, Stroke::new(1.5, accent));
                painter.text(
                    s + Vec2::new(10.0, -10.0),
                    Align2::LEFT_BOTTOM,
                    format!("P{} ({:.3}, {:.3})", index, p[0], p[1]),
                    FontId::proportional(12.5),
                    pal.text,
                );
            }
        }
        Some(Hit::Edge { at, .. }) if drag.is_none() => {
            let s = camera.to_screen(rect, at);
            painter.circle_stroke(s, 4.0, Stroke::new(1.5, accent));
        }
        _ => {}
    }
    if let (Some(Drag::Box { start, .. }), Some(end)) = (drag, painter.ctx().pointer_hover_pos()) {
        let area = Rect::from_two_pos(start, end);
        painter.rect_filled(area, 0.0, accent.gamma_multiply(0.12));
        painter.rect_stroke(
            area,
            0.0,
            Stroke::new(1.0, accent),
            egui::StrokeKind::Inside,
        );
    }
    // Legend (or caption) in the top-left corner.
    let mut y = rect.top() + 8.0;
    if let Some(caption) = &input.caption {
        painter.text(
            Pos2::new(rect.left() + 10.0, y),
            Align2::LEFT_TOP,
            caption,
            FontId::proportional(14.0),
            pal.text,
        );
        y += 20.0;
    }
    for &si in &input.schemes {
        let Some(s) = doc.schemes.get(si) else {
            continue;
        };
        let x = rect.left() + 10.0;
        painter.line_segment(
            [Pos2::new(x, y + 7.0), Pos2::new(x + 22.0, y + 7.0)],
            Stroke::new(3.0, color32(s.color)),
        );
        let errored = (0..doc.curves.len()).any(|ci| {
            input
                .cache
                .refined(ci, si)
                .is_some_and(|r| r.error.is_some())
        });
        painter.text(
            Pos2::new(x + 28.0, y),
            Align2::LEFT_TOP,
            if errored {
                format!("{} (cannot refine: see panel)", s.name)
            } else {
                s.name.clone()
            },
            FontId::proportional(13.0),
            pal.text,
        );
        y += 18.0;
    }
}

fn context_menu_ui(
    ui: &mut egui::Ui,
    doc: &Document,
    target: Option<Hit>,
    selection: &mut Selection,
    actions: &mut Vec<Action>,
) {
    match target {
        Some(Hit::Point { curve, index }) => {
            let many = selection.points.len() > 1 && selection.points.contains(&(curve, index));
            let label = if many {
                format!("Delete {} selected points", selection.points.len())
            } else {
                format!("Delete point P{index}")
            };
            if ui.button(label).clicked() {
                let points = if many {
                    selection.points.iter().copied().collect()
                } else {
                    vec![(curve, index)]
                };
                actions.push(Action::Apply(Command::DeletePoints { points }));
                selection.points.clear();
                ui.close();
            }
        }
        Some(Hit::Edge { curve, index, at }) if ui.button("Insert point here").clicked() => {
            actions.push(Action::Apply(Command::InsertPoint {
                curve,
                index: index + 1,
                position: at,
            }));
            ui.close();
        }
        Some(Hit::Empty { at }) if ui.button("Add point here").clicked() => {
            let curve = selection
                .active_curve
                .min(doc.curves.len().saturating_sub(1));
            actions.push(Action::Apply(Command::InsertPoint {
                curve,
                index: append_index(doc, curve, at),
                position: at,
            }));
            ui.close();
        }
        _ => {}
    }
    let curve = match target {
        Some(Hit::Point { curve, .. } | Hit::Edge { curve, .. }) => curve,
        _ => selection.active_curve,
    };
    if let Some(c) = doc.curves.get(curve) {
        let label = if c.closed {
            "Open the polygon"
        } else {
            "Close the polygon"
        };
        if ui.button(label).clicked() {
            actions.push(Action::Apply(Command::SetClosed {
                curve,
                closed: !c.closed,
            }));
            ui.close();
        }
    }
    if !selection.points.is_empty() && ui.button("Clear selection").clicked() {
        selection.points.clear();
        ui.close();
    }
    if ui.button("Fit to view").clicked() {
        actions.push(Action::FitViews);
        ui.close();
    }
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
