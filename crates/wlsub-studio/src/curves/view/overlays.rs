//! What egui's painter draws around the scene of a 2D view: the grid (and the spacing it snaps
//! to), the selection and hover marks, the selection box, and the legend or caption.

use egui::{Align2, Color32, FontId, Pos2, Rect, Stroke, Vec2};

use super::scene::{Palette, color32};
use super::{Camera2d, Drag, Hit, Selection, ViewInput, ViewState};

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

pub(super) fn paint_grid(
    painter: &egui::Painter,
    rect: Rect,
    camera: &Camera2d,
    pal: &Palette,
    snap: bool,
) {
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

/// The radius of the ring about a selected point, in points.
const SELECTION_RING_RADIUS: f32 = 7.5;

/// The most selection rings drawn in one frame (more overlap into one blot at any zoom).
pub(super) const MAX_SELECTION_RINGS: usize = 10_000;

pub(super) fn paint_overlays(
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
    // The rings of selected points in view, at most MAX_SELECTION_RINGS of them spread evenly
    // over the selection: a ring is tessellated by egui, and 300 000 of them overflow the GPU's
    // largest buffer (where they would overlap into one blot anyway).
    let in_view = rect.expand(SELECTION_RING_RADIUS + 2.0);
    let rings: Vec<egui::Pos2> = selection
        .points
        .iter()
        .filter_map(|&(c, i)| doc.curves.get(c).and_then(|curve| curve.points.get(i)))
        .map(|p| camera.to_screen(rect, *p))
        .filter(|s| in_view.contains(*s))
        .collect();
    for s in rings
        .iter()
        .step_by(rings.len().div_ceil(MAX_SELECTION_RINGS).max(1))
    {
        painter.circle_stroke(*s, SELECTION_RING_RADIUS, Stroke::new(2.5, accent));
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
        // Wrapped to the view's width: a narrow view shows all of it on more lines.
        let galley = painter.layout(
            caption.clone(),
            FontId::proportional(14.0),
            pal.text,
            (rect.width() - 20.0).max(40.0),
        );
        let height = galley.size().y;
        painter.galley(Pos2::new(rect.left() + 10.0, y), galley, pal.text);
        y += height + 4.0;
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
    // The true curve of sampled data, drawn in a colour no scheme has, named too.
    if doc.view.true_curve && doc.curves.iter().any(|c| c.truth.is_some()) {
        let x = rect.left() + 10.0;
        let t = pal.truth;
        painter.line_segment(
            [Pos2::new(x, y + 7.0), Pos2::new(x + 22.0, y + 7.0)],
            Stroke::new(1.5, Color32::from_rgba_unmultiplied(t[0], t[1], t[2], t[3])),
        );
        painter.text(
            Pos2::new(x + 28.0, y),
            Align2::LEFT_TOP,
            "true curve",
            FontId::proportional(13.0),
            pal.text,
        );
    }
}
