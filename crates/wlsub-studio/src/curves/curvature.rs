//! Curvature of the refined curves: a comb in the views and a plot of curvature against arc
//! length in the panel, per scheme in its colour ([`wlsub_core::curvature`] has the formula).

use egui::{Color32, Pos2, Rect, Shape, Stroke, Ui};
use egui_plot::{Legend, Line, Plot, PlotPoints};
use wlsub_core::curvature::{arc_lengths, comb_2d, curvature_2d};

use crate::action::Action;
use crate::curves::cache::RefineCache;
use crate::curves::view::Camera2d;
use crate::document::{Command, DEFAULT_COMB_SCALE, Document, Rgba};

/// The most teeth drawn per curve; longer curves show every k-th point's tooth.
pub const MAX_TEETH: usize = 600;

/// The most points of a curve the plot and the comb's outline use (every k-th beyond).
pub const MAX_CURVE_POINTS: usize = 20_000;

/// The teeth of the comb of curve `curve` refined by scheme `scheme`: from each refined point
/// `p` to `p - scale κ n` ([`comb_2d`]), every k-th point of a long curve.
pub fn comb_teeth(
    cache: &RefineCache,
    curve: usize,
    scheme: usize,
    scale: f64,
) -> Option<Vec<[[f64; 2]; 2]>> {
    let refined = cache.refined(curve, scheme)?;
    let points = thinned(refined.finest()?);
    (points.len() >= 3).then(|| comb_2d(&points, refined.closed, scale))
}

/// Arc length and curvature at each point of curve `curve` refined by scheme `scheme`.
pub fn curvature_profile(
    cache: &RefineCache,
    curve: usize,
    scheme: usize,
) -> Option<(Vec<f64>, Vec<f64>)> {
    let refined = cache.refined(curve, scheme)?;
    let points = thinned(refined.finest()?);
    (points.len() >= 3).then(|| (arc_lengths(&points), curvature_2d(&points, refined.closed)))
}

fn thinned(points: &[[f64; 2]]) -> Vec<[f64; 2]> {
    let stride = points.len().div_ceil(MAX_CURVE_POINTS).max(1);
    points.iter().step_by(stride).copied().collect()
}

fn color32(c: Rgba, alpha: u8) -> Color32 {
    Color32::from_rgba_unmultiplied(c[0], c[1], c[2], alpha)
}

/// Draws the combs of the visible schemes `schemes` on every curve of the view.
pub fn paint_combs(
    painter: &egui::Painter,
    rect: Rect,
    doc: &Document,
    cache: &RefineCache,
    schemes: &[usize],
    camera: &Camera2d,
) {
    if !doc.view.curvature_comb {
        return;
    }
    let scale = doc.view.comb_scale;
    let scale = if scale.is_finite() && scale > 0.0 {
        scale
    } else {
        DEFAULT_COMB_SCALE
    };
    for &si in schemes {
        let Some(s) = doc.schemes.get(si).filter(|s| s.visible) else {
            continue;
        };
        for ci in 0..doc.curves.len() {
            let Some(teeth) = comb_teeth(cache, ci, si, scale) else {
                continue;
            };
            let screen: Vec<[Pos2; 2]> = teeth
                .iter()
                .map(|[p, tip]| [camera.to_screen(rect, *p), camera.to_screen(rect, *tip)])
                .filter(|[a, b]| {
                    a.x.is_finite() && a.y.is_finite() && b.x.is_finite() && b.y.is_finite()
                })
                .collect();
            let stride = screen.len().div_ceil(MAX_TEETH).max(1);
            let tooth = Stroke::new(1.0, color32(s.color, 110));
            for [a, b] in screen.iter().step_by(stride) {
                painter.line_segment([*a, *b], tooth);
            }
            let outline: Vec<Pos2> = screen.iter().map(|t| t[1]).collect();
            let stroke = Stroke::new(1.5, color32(s.color, 230));
            if cache.refined(ci, si).is_some_and(|r| r.closed) && outline.len() > 2 {
                painter.add(Shape::closed_line(outline, stroke));
            } else if outline.len() > 1 {
                painter.add(Shape::line(outline, stroke));
            }
        }
    }
}

/// The panel's curvature controls: the comb and its scale, and the plot of curvature against
/// arc length of the active curve for every visible scheme.
pub fn curvature_ui(
    ui: &mut Ui,
    doc: &Document,
    cache: &RefineCache,
    curve: usize,
    actions: &mut Vec<Action>,
) {
    let mut v = doc.view.clone();
    ui.checkbox(&mut v.curvature_comb, "curvature comb");
    ui.horizontal(|ui| {
        ui.label("comb scale");
        let r = ui
            .add_enabled(
                v.curvature_comb,
                egui::Slider::new(&mut v.comb_scale, 0.001..=10.0).logarithmic(true),
            )
            .on_hover_text(
                "Teeth are scale x curvature long, normal to the curve, outside each bend",
            );
        // One drag of the slider is one undo step.
        crate::widgets::track_gesture(&r, actions);
    });
    ui.checkbox(&mut v.curvature_plot, "curvature plot");
    if v != doc.view {
        actions.push(Action::Apply(Command::SetView(v.clone())));
    }
    if !v.curvature_plot {
        return;
    }
    ui.label("Curvature against arc length (active curve)");
    // As wide as the panel shows (its content may be wider than its visible width), so that
    // the arc length's ticks and the legend are not cut off at its edge.
    let width = (ui.clip_rect().right() - ui.cursor().min.x - 6.0)
        .clamp(120.0, ui.available_width().max(120.0));
    Plot::new(("curvature plot", curve))
        .height(170.0)
        .width(width)
        .allow_scroll(false)
        .allow_drag(false)
        .x_axis_label("arc length")
        .y_axis_label("κ")
        // Below the curves, seen through: curvature plots put their peaks at the top.
        .legend(
            Legend::default()
                .position(egui_plot::Corner::RightBottom)
                .background_alpha(0.5),
        )
        .show(ui, |plot_ui| {
            for (si, s) in doc.schemes.iter().enumerate() {
                if !s.visible {
                    continue;
                }
                if let Some((arc, kappa)) = curvature_profile(cache, curve, si) {
                    let points =
                        PlotPoints::from_iter(arc.iter().zip(&kappa).map(|(&a, &k)| [a, k]));
                    plot_ui.line(Line::new(s.name.clone(), points).color(color32(s.color, 255)));
                }
            }
        });
}
