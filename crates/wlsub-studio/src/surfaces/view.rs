//! The 3D views of the surface workspace: orbit, pan, zoom, and drag control vertices in the
//! view plane, or along the net's normal with Shift. Over a shaded surface, control vertices it
//! hides are dimmed and cannot be picked (see [`super::occlusion`]).

use std::sync::Arc;

use eframe::egui_wgpu;
use egui::{Color32, PointerButton, Pos2, Rect, Sense, Stroke, Ui};
use glam::{Vec2, Vec3};
use wlsub_render::{LineLayer3d, MeshLayer, OrbitCamera, PointLayer3d, SurfaceScene};

use crate::action::Action;
use crate::buffers::{ChangeLog, next_revision};
use crate::document::Document;
use crate::gpu::SurfaceCallback;
use crate::surfaces::cache::{SurfaceCache, SurfaceResult};
use crate::surfaces::occlusion::Occluder;
use crate::widgets::{ERROR_COLOR, PICK_RADIUS, display_text};

/// Pointer state of one 3D view.
#[derive(Clone, Debug, Default)]
pub struct View3dState {
    hover: Option<usize>,
    dragging: Option<(usize, bool)>,
    /// Where the view was on screen in the last frame.
    pub rect: Option<Rect>,
    occlusion: Option<Occlusion>,
    /// Draw the picture only (no hover mark, no hint line), for a PNG export.
    pub picture: bool,
    /// The selected control vertex (shared by the views: the workspace hands it in and out).
    pub selected: Option<usize>,
}

/// The control vertices split by whether the shaded surface hides them, for one camera, net
/// and refined surface.
#[derive(Clone, Debug)]
struct Occlusion {
    key: (OrbitCamera, u64, u64),
    hidden: Vec<bool>,
    front: Arc<Vec<[f32; 3]>>,
    back: Arc<Vec<[f32; 3]>>,
    /// The index of each vertex in `front` or `back`.
    slot: Vec<usize>,
    revision: u64,
}

impl View3dState {
    /// Whether a control vertex is being dragged.
    pub fn is_moving_points(&self) -> bool {
        self.dragging.is_some()
    }

    /// Which control vertices the shaded surface hid in the last frame (empty: none hidden).
    pub fn hidden_vertices(&self) -> &[bool] {
        self.occlusion.as_ref().map_or(&[], |o| o.hidden.as_slice())
    }

    /// Brings the split of the control vertices up to date with the camera and the buffers;
    /// without a shaded surface nothing is hidden. During a drag (`live`) with the camera
    /// still, the vertices keep the sides they had and only their positions follow: casting
    /// every vertex against the surface again is left for the end of the drag.
    pub(crate) fn update_occlusion(
        &mut self,
        camera: &OrbitCamera,
        cache: &SurfaceCache,
        result: Option<&SurfaceResult>,
        shaded: bool,
        live: bool,
    ) {
        let Some(net) = &cache.net else {
            self.occlusion = None;
            return;
        };
        let surface = result.filter(|r| shaded && r.has_mesh());
        let key = (*camera, net.revision, surface.map_or(0, |r| r.revision()));
        if self.occlusion.as_ref().is_some_and(|o| o.key == key) {
            return;
        }
        let kept = self
            .occlusion
            .as_ref()
            .filter(|o| live && o.key.0 == *camera && o.hidden.len() == net.positions.len());
        let hidden = if let Some(o) = kept {
            o.hidden.clone()
        } else {
            let mesh = surface.and_then(|r| r.mesh_surface());
            match surface.zip(surface.and_then(|r| r.drawn_levels()?.last())) {
                _ if mesh.is_some() => mesh.map_or_else(Vec::new, |m| {
                    Occluder::from_mesh(m.occluder_level(), cache.origin())
                        .hidden(camera.eye(), &net.positions)
                }),
                Some((r, finest)) => Occluder::new(
                    finest.rows,
                    finest.cols,
                    finest.wrap_u,
                    finest.wrap_v,
                    r.gpu_positions(),
                )
                .hidden(camera.eye(), &net.positions),
                None => vec![false; net.positions.len()],
            }
        };
        let (mut front, mut back, mut slot) = (Vec::new(), Vec::new(), Vec::new());
        for (p, &h) in net.positions.iter().zip(&hidden) {
            let list = if h { &mut back } else { &mut front };
            slot.push(list.len());
            list.push(*p);
        }
        self.occlusion = Some(Occlusion {
            key,
            hidden,
            front: Arc::new(front),
            back: Arc::new(back),
            slot,
            revision: next_revision(),
        });
    }
}

/// The radius of the visible control vertices' dots (points) in a view of `area` square
/// points: 4, or less when `visible` dots would cover the view (at least 1.5, still a target to
/// pick).
pub(crate) fn marker_radius(area: f32, visible: usize) -> f32 {
    let spacing = (area.max(1.0) / visible.max(1) as f32).sqrt();
    (0.3 * spacing).clamp(1.5, 4.0)
}

/// Point `p` where the views draw it: its offset from `origin` (the cache's).
fn vec3(p: [f64; 3], origin: [f64; 3]) -> Vec3 {
    Vec3::from_array(super::cache::displayed(p, origin))
}

/// Direction `n` in the views' `f32`.
fn vec3_dir(n: [f64; 3]) -> Vec3 {
    Vec3::new(n[0] as f32, n[1] as f32, n[2] as f32)
}

/// The bounding box of control vertices, as offsets from `origin`.
pub fn point_bounds(points: &[[f64; 3]], origin: [f64; 3]) -> (Vec3, Vec3) {
    let mut min = Vec3::splat(f32::INFINITY);
    let mut max = Vec3::splat(f32::NEG_INFINITY);
    for p in points {
        min = min.min(vec3(*p, origin));
        max = max.max(vec3(*p, origin));
    }
    (min, max)
}

/// Shows one 3D view of scheme `scheme` (None: the control net only).
#[allow(clippy::too_many_arguments)]
pub fn surface_view_ui(
    ui: &mut Ui,
    rect: Rect,
    doc: &Document,
    cache: &SurfaceCache,
    scheme: Option<usize>,
    gpu: bool,
    view_id: u64,
    camera: &mut OrbitCamera,
    state: &mut View3dState,
    actions: &mut Vec<Action>,
) {
    let id = ui.make_persistent_id(("surface view", view_id));
    let response = ui.interact(rect, id, Sense::click_and_drag());
    state.rect = Some(rect);
    let size = [rect.width(), rect.height()];
    let local = |p: Pos2| Vec2::new(p.x - rect.min.x, p.y - rect.min.y);
    let points = doc.surfaces.control_points();
    let origin = cache.origin();
    let vec3 = |p: [f64; 3]| vec3(p, origin);
    let opts = &doc.surfaces.view;
    let result = scheme.and_then(|s| cache.result(s));
    // As drawn in the last frame: what the pointer was over.
    let live = state.dragging.is_some();
    state.update_occlusion(camera, cache, result, opts.shaded, live);
    let hidden = state.hidden_vertices().to_vec();
    let pick = |camera: &OrbitCamera, pos: Pos2| -> Option<usize> {
        if !opts.control_net {
            return None;
        }
        let target = local(pos);
        let mut best: Option<(f32, usize)> = None;
        for (i, p) in points.iter().enumerate() {
            if hidden.get(i) == Some(&true) {
                continue;
            }
            if let Some(s) = camera.project(vec3(*p), size) {
                let d = s.distance(target);
                if d <= PICK_RADIUS && best.is_none_or(|(bd, _)| d < bd) {
                    best = Some((d, i));
                }
            }
        }
        best.map(|(_, i)| i)
    };
    state.hover = response.hover_pos().and_then(|p| pick(camera, p));
    if response.hovered() {
        let (scroll, zoom) = ui.input(|i| (i.smooth_scroll_delta.y, i.zoom_delta()));
        let factor = zoom * (scroll * 0.003).exp();
        if (factor - 1.0).abs() > 1e-6 {
            camera.zoom(factor);
        }
    }
    if response.drag_started_by(PointerButton::Primary) {
        let origin = ui
            .input(|i| i.pointer.press_origin())
            .unwrap_or(rect.center());
        if let Some(i) = pick(camera, origin) {
            state.dragging = Some((i, ui.input(|i| i.modifiers.shift)));
            state.selected = Some(i);
            actions.push(Action::BeginGesture);
        }
    }
    // A click selects the vertex under the pointer, or nothing.
    if response.clicked_by(PointerButton::Primary) {
        state.selected = response
            .interact_pointer_pos()
            .and_then(|p| pick(camera, p));
    }
    let delta = response.drag_delta();
    if response.dragged_by(PointerButton::Primary) {
        match (state.dragging, response.interact_pointer_pos()) {
            (Some((i, along_normal)), Some(pos)) => {
                if let Some(p) = points.get(i) {
                    let from = local(pos - delta);
                    let to = local(pos);
                    let moved = if along_normal {
                        let n = cache.net_normal(i).unwrap_or([0.0, 0.0, 1.0]);
                        let amount = f64::from(normal_drag_amount(
                            camera,
                            vec3(*p),
                            vec3_dir(n),
                            delta,
                            size,
                        ));
                        [
                            p[0] + n[0] * amount,
                            p[1] + n[1] * amount,
                            p[2] + n[2] * amount,
                        ]
                    } else {
                        // The move itself, not the moved point in `f32`: far from the
                        // origin the latter would snap the vertex to `f32`'s grid there.
                        let d = camera.drag_delta_in_view_plane(vec3(*p), from, to, size);
                        [
                            p[0] + f64::from(d.x),
                            p[1] + f64::from(d.y),
                            p[2] + f64::from(d.z),
                        ]
                    };
                    let d = [moved[0] - p[0], moved[1] - p[1], moved[2] - p[2]];
                    if d != [0.0; 3] {
                        actions.push(Action::Apply(doc.surfaces.move_command(vec![i], d)));
                    }
                }
            }
            _ => camera.orbit(delta.x, delta.y),
        }
    }
    if response.dragged_by(PointerButton::Secondary) || response.dragged_by(PointerButton::Middle) {
        camera.pan(delta.x, delta.y, size);
    }
    if response.drag_stopped() && state.dragging.take().is_some() {
        actions.push(Action::EndGesture);
    }

    let painter = ui.painter_at(rect);
    let dark = ui.visuals().dark_mode;
    let background = if dark {
        [24, 24, 28, 255]
    } else {
        [246, 246, 244, 255]
    };
    painter.rect_filled(
        rect,
        0.0,
        Color32::from_rgba_unmultiplied(background[0], background[1], background[2], 255),
    );
    let (mut scene, changes) = build_scene(doc, cache, scheme, background, dark);
    // A refined mesh's wireframe is every edge of it: thinned by transparency as its edges
    // come closer than a few pixels, so that the shaded surface keeps its colour (a grid's
    // wireframe draws every k-th line instead).
    if let Some(r) = result.and_then(|r| r.mesh_surface().map(|_| r))
        && let Some(wire) = scene.lines.first_mut()
    {
        // The surface lies within its control's box: the pixels that box covers in the view,
        // where about half of the triangles face the eye.
        let covered = covered_pixels(camera, size, point_bounds(points, origin));
        let factor = wire_fade(covered, r.triangles.len() / 6);
        wire.color[3] = (f32::from(wire.color[3]) * factor).round() as u8;
    }
    // The camera may have moved this frame.
    let live = state.dragging.is_some();
    state.update_occlusion(camera, cache, result, opts.shaded, live);
    if let Some(o) = &state.occlusion {
        let marked = if state.picture {
            None
        } else {
            state
                .dragging
                .map(|d| d.0)
                .or(state.hover)
                .or(state.selected)
        };
        let in_layer = |back: bool| {
            marked
                .filter(|&i| o.hidden.get(i) == Some(&back))
                .and_then(|i| o.slot.get(i).copied())
        };
        // Hidden vertices first, dimmed; the visible ones over them. A cage as dense as a scan
        // gets dots small enough to leave the surface between them visible.
        let radius = marker_radius(rect.width() * rect.height(), o.front.len());
        scene.points.push(PointLayer3d {
            positions: o.back.clone(),
            color: [255, 255, 255, 70],
            radius_px: 0.75 * radius,
            revision: o.revision,
            visible: opts.control_net,
            highlighted: in_layer(true),
        });
        scene.points.push(PointLayer3d {
            positions: o.front.clone(),
            color: [255, 255, 255, 255],
            radius_px: radius,
            revision: o.revision,
            visible: opts.control_net,
            highlighted: in_layer(false),
        });
    }
    let ppp = ui.ctx().pixels_per_point();
    if gpu {
        let size_px = [
            (rect.width() * ppp).round().max(1.0) as u32,
            (rect.height() * ppp).round().max(1.0) as u32,
        ];
        painter.add(egui_wgpu::Callback::new_paint_callback(
            rect,
            SurfaceCallback {
                view_id,
                scene,
                changes,
                camera: *camera,
                size_px,
            },
        ));
    } else {
        paint_lines_with_egui(&painter, rect, camera, &scene);
    }
    // The selected vertex keeps a ring while the pointer marks another.
    if let Some(i) = state
        .selected
        .filter(|_| !state.picture && opts.control_net)
        && state.hidden_vertices().get(i) != Some(&true)
        && let Some(s) = points.get(i).and_then(|p| camera.project(vec3(*p), size))
    {
        painter.circle_stroke(
            rect.min + egui::vec2(s.x, s.y),
            7.0,
            egui::Stroke::new(2.0, Color32::from_rgb(255, 196, 40)),
        );
    }
    let text = if dark {
        Color32::from_gray(220)
    } else {
        Color32::from_gray(40)
    };
    let caption = match scheme.and_then(|s| doc.surfaces.schemes.get(s)) {
        Some(s) => s.name.clone(),
        None => "control net".to_owned(),
    };
    painter.text(
        rect.left_top() + egui::vec2(10.0, 8.0),
        egui::Align2::LEFT_TOP,
        caption,
        egui::FontId::proportional(14.0),
        text,
    );
    // Wrapped to the view's width, so nothing is cut off at the right edge.
    let wrap = (rect.width() - 18.0).max(40.0);
    if let Some(e) = result.and_then(|r| r.error.as_ref()) {
        let galley = painter.layout(
            format!("Cannot refine: {}", display_text(e)),
            egui::FontId::proportional(13.0),
            ERROR_COLOR,
            wrap,
        );
        painter.galley(
            rect.left_top() + egui::vec2(10.0, 28.0),
            galley,
            ERROR_COLOR,
        );
    }
    if state.picture {
        return;
    }
    // The whole hint where it takes two lines at most, a short one where it would take more
    // (a narrow view), none in a view too low to spare the room.
    if rect.height() < 200.0 {
        return;
    }
    let hint = text.gamma_multiply(0.6);
    let layout = |text: &str| {
        painter.layout(
            text.to_owned(),
            egui::FontId::proportional(12.5),
            hint,
            wrap,
        )
    };
    let mut galley = layout(
        "drag: orbit · drag a vertex: move it (Shift: along the normal) · right-drag: pan · wheel: zoom · F: fit",
    );
    if galley.rows.len() > 2 {
        galley = layout("drag: orbit · right-drag: pan · wheel: zoom");
    }
    let at = rect.left_bottom() + egui::vec2(8.0, -6.0 - galley.size().y);
    painter.galley(at, galley, hint);
}

/// What changed between recent revisions of a scene's layers, for partial uploads: a log per
/// mesh (vertices) and per line layer (segments), parallel to the scene's lists.
#[derive(Clone, Debug, Default)]
pub struct SceneChanges {
    /// Parallel to the scene's meshes.
    pub meshes: Vec<ChangeLog>,
    /// Parallel to the scene's line layers.
    pub lines: Vec<ChangeLog>,
}

/// The pixels of a view of `size` that the box `(lo, hi)` covers as the camera sees it (the
/// box's eight corners projected; the whole view when a corner is behind the eye).
fn covered_pixels(camera: &OrbitCamera, size: [f32; 2], (lo, hi): (Vec3, Vec3)) -> f32 {
    let view = size[0] * size[1];
    if !(lo.is_finite() && hi.is_finite()) {
        return view;
    }
    let mut min = glam::Vec2::splat(f32::INFINITY);
    let mut max = glam::Vec2::splat(f32::NEG_INFINITY);
    for k in 0..8 {
        let corner = Vec3::new(
            if k & 1 == 0 { lo.x } else { hi.x },
            if k & 2 == 0 { lo.y } else { hi.y },
            if k & 4 == 0 { lo.z } else { hi.z },
        );
        let Some(s) = camera.project(corner, size) else {
            return view;
        };
        (min, max) = (min.min(s), max.max(s));
    }
    let min = min.max(glam::Vec2::ZERO);
    let max = max.min(glam::Vec2::new(size[0], size[1]));
    let d = (max - min).max(glam::Vec2::ZERO);
    (d.x * d.y).clamp(1.0, view.max(1.0))
}

/// Spacing in pixels between a refined mesh's edges below which its wireframe fades.
const WIRE_FADE_SPACING: f32 = 6.0;

/// The opacity factor of the wireframe of `triangles` seen over `area` square pixels: 1 while
/// its edges lie [`WIRE_FADE_SPACING`] pixels apart or more (the spacing estimated as the
/// area's side over the triangles' side count), falling to 0 as they come within a pixel of
/// each other, where they draw no lines but a veil (hundreds of thousands of faces wash a
/// surface out to the wire's colour).
pub fn wire_fade(area: f32, triangles: usize) -> f32 {
    if triangles == 0 || area.is_nan() || area <= 0.0 {
        return 1.0;
    }
    let spacing = (area / triangles as f32).sqrt();
    ((spacing - 1.0) / (WIRE_FADE_SPACING - 1.0)).clamp(0.0, 1.0)
}

/// The refined surface of `scheme` and the control net as layers (shaded mesh, wireframe,
/// net lines), with the change logs of the layers for partial uploads; the views add the
/// control vertices.
pub fn build_scene(
    doc: &Document,
    cache: &SurfaceCache,
    scheme: Option<usize>,
    background: [u8; 4],
    dark: bool,
) -> (SurfaceScene, SceneChanges) {
    let opts = &doc.surfaces.view;
    let result = scheme.and_then(|s| cache.result(s));
    let color = scheme
        .and_then(|s| doc.surfaces.schemes.get(s))
        .map_or([180, 180, 180, 255], |s| s.color);
    let mut scene = SurfaceScene {
        background,
        ..SurfaceScene::default()
    };
    let mut changes = SceneChanges::default();
    if let Some(r) = result
        && r.has_mesh()
    {
        changes.meshes.push(r.changes.clone());
        changes.lines.push(r.wire_changes.clone());
        scene.meshes.push(MeshLayer {
            positions: r.positions.clone(),
            normals: r.normals.clone(),
            triangles: r.triangles.clone(),
            color,
            revision: r.revision,
            dirty: None,
            visible: opts.shaded,
        });
        scene.lines.push(LineLayer3d {
            positions: r.positions.clone(),
            segments: r.wire.clone(),
            color: if dark {
                [230, 230, 230, 60]
            } else {
                [30, 30, 30, 80]
            },
            width_px: 1.0,
            revision: r.revision,
            dirty: None,
            visible: opts.wireframe,
        });
    }
    if let Some(net) = &cache.net {
        scene.lines.push(LineLayer3d {
            positions: net.positions.clone(),
            segments: net.segments.clone(),
            color: [240, 160, 20, 255],
            width_px: 1.5,
            revision: net.revision,
            dirty: None,
            visible: opts.control_net,
        });
    }
    changes.lines.push(ChangeLog::default());
    (scene, changes)
}

/// How far to move a vertex at `p` along its unit normal `n` for a pointer motion of `delta`
/// pixels: so that its image follows the pointer along the normal's image on screen, or, when
/// the normal points (nearly) at the eye, by the pointer's upward motion at the vertex's depth.
fn normal_drag_amount(
    camera: &OrbitCamera,
    p: Vec3,
    n: Vec3,
    delta: egui::Vec2,
    size: [f32; 2],
) -> f32 {
    let world_per_px = 2.0 * camera.distance * (0.5 * camera.fov_y).tan() / size[1].max(1.0);
    let step = 20.0 * world_per_px;
    let along = match (camera.project(p, size), camera.project(p + n * step, size)) {
        (Some(a), Some(b)) => (b - a) / step,
        _ => Vec2::ZERO,
    };
    // Pixels per world unit along the normal; below a fifth of a pixel per pixel-sized step the
    // normal is too foreshortened to follow.
    if along.length() * world_per_px > 0.2 {
        Vec2::new(delta.x, delta.y).dot(along) / along.length_squared()
    } else {
        -delta.y * world_per_px
    }
}

/// Draws the line layers with egui's painter (no shading) when there is no GPU.
fn paint_lines_with_egui(
    painter: &egui::Painter,
    rect: Rect,
    camera: &OrbitCamera,
    scene: &SurfaceScene,
) {
    let size = [rect.width(), rect.height()];
    let to_screen = |p: [f32; 3]| {
        camera
            .project(Vec3::from(p), size)
            .map(|s| Pos2::new(rect.min.x + s.x, rect.min.y + s.y))
    };
    for l in scene.lines.iter().filter(|l| l.visible) {
        let color = Color32::from_rgba_unmultiplied(
            l.color[0],
            l.color[1],
            l.color[2],
            l.color[3].max(120),
        );
        for s in l.segments.iter() {
            let (Some(a), Some(b)) = (
                l.positions.get(s[0] as usize).and_then(|p| to_screen(*p)),
                l.positions.get(s[1] as usize).and_then(|p| to_screen(*p)),
            ) else {
                continue;
            };
            painter.line_segment([a, b], Stroke::new(l.width_px, color));
        }
    }
    for l in scene.points.iter().filter(|l| l.visible) {
        for (i, p) in l.positions.iter().enumerate() {
            if let Some(s) = to_screen(*p) {
                let r = l.radius_px * if l.highlighted == Some(i) { 1.5 } else { 1.0 };
                let [cr, cg, cb, ca] = l.color;
                painter.circle(
                    s,
                    r,
                    Color32::from_rgba_unmultiplied(cr, cg, cb, ca),
                    Stroke::new(1.0, Color32::from_rgba_unmultiplied(20, 20, 20, ca)),
                );
            }
        }
    }
}

#[cfg(test)]
mod tests {
    /// The wireframe of a cage refined a few levels is drawn as it is; one of hundreds of
    /// thousands of faces over 430 × 750 pixels (edges under a pixel apart) is not drawn, so
    /// that the surface's colour shows; between them it fades with the edges' spacing.
    #[test]
    fn dense_mesh_wireframes_fade() {
        let area = 430.0 * 750.0;
        assert_eq!(super::wire_fade(area, 772), 1.0);
        assert_eq!(super::wire_fade(area, 1_228_800), 0.0);
        // Edges 3.4 pixels apart: half way.
        let mid = super::wire_fade(area, 27_648);
        assert!(mid > 0.45 && mid < 0.5, "{mid}");
        assert_eq!(super::wire_fade(0.0, 100), 1.0);
        assert_eq!(super::wire_fade(area, 0), 1.0);
    }

    use super::marker_radius;

    /// A cube's eight dots keep their size; the 49 000 visible vertices of a scanned cage in a
    /// 420 × 740 view get the smallest dot (their spacing is about 2.5 points); in between the
    /// dots shrink as the cage gets denser.
    #[test]
    fn dots_shrink_only_for_dense_cages() {
        let area = 420.0 * 740.0;
        assert_eq!(marker_radius(area, 8), 4.0);
        assert_eq!(marker_radius(area, 49_000), 1.5);
        let mut last = f32::INFINITY;
        for n in [0, 1, 100, 1_000, 3_000, 10_000, 100_000, usize::MAX] {
            let r = marker_radius(area, n);
            assert!((1.5..=4.0).contains(&r) && r <= last, "{n}: {r}");
            last = r;
        }
    }
}
