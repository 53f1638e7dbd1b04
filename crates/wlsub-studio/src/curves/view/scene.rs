//! The drawing layers of a 2D view: the true curve, control polygons, refined levels and
//! points as a scene for wlsub-render (with the change logs for partial uploads), the same scene
//! painted with egui when there is no wgpu, and the view's palette.

use egui::{Color32, Pos2, Rect, Shape, Stroke};
use wlsub_render::{CurveLayer, CurveLayerKind, CurveScene};

use super::{Camera2d, Frame, ViewInput};
use crate::buffers::{ChangeLog, GpuPoints};
use crate::document::{Document, Rgba};

pub(super) fn color32(c: Rgba) -> Color32 {
    Color32::from_rgba_unmultiplied(c[0], c[1], c[2], c[3])
}

/// The colours of the view's own elements, for light and dark themes.
pub(crate) struct Palette {
    pub(super) background: Color32,
    pub(super) grid: Color32,
    pub(super) axis: Color32,
    pub(super) polygon: Rgba,
    pub(super) control_points: Rgba,
    pub(super) truth: Rgba,
    pub(super) text: Color32,
}

pub(crate) fn palette(dark: bool) -> Palette {
    if dark {
        Palette {
            background: Color32::from_rgb(24, 24, 28),
            grid: Color32::from_rgb(40, 40, 46),
            axis: Color32::from_rgb(70, 70, 80),
            polygon: [150, 150, 160, 255],
            control_points: [235, 235, 235, 255],
            // Brown: no scheme's colour (the palette's third is green).
            truth: [196, 156, 148, 220],
            text: Color32::from_rgb(220, 220, 220),
        }
    } else {
        Palette {
            background: Color32::from_rgb(252, 252, 250),
            grid: Color32::from_rgb(232, 232, 230),
            axis: Color32::from_rgb(200, 200, 196),
            polygon: [120, 120, 120, 255],
            control_points: [255, 255, 255, 255],
            truth: [140, 86, 75, 220],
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

/// How many refined curves a view showing `schemes` draws.
pub fn drawn_curves(doc: &Document, schemes: &[usize]) -> usize {
    let curves = doc.curves.iter().filter(|c| !c.points.is_empty()).count();
    (schemes.len() * curves).max(1)
}

/// Builds the layers of a view (widths in physical pixels). Each refined curve is drawn at
/// its [`crate::curves::cache::Refined::display_level`] for `frame`.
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
pub(super) fn paint_scene_with_egui(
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
