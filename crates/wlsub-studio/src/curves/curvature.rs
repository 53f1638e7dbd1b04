//! Curvature of the refined curves: a comb in the views and a plot of curvature against arc
//! length in the panel, per scheme in its colour ([`wlsub_core::curvature`] has the formula).

use egui::{Color32, Pos2, Rect, Shape, Stroke, Ui};
use egui_plot::{AxisHints, GridInput, Legend, Line, Plot, PlotPoints, uniform_grid_spacer};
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
        // Labels a plot's width of ticks apart, not a button's (the default hid all but "0").
        .custom_x_axes(vec![
            AxisHints::new_x()
                .label("arc length")
                .label_spacing(28.0..=40.0),
        ])
        .x_grid_spacer(uniform_grid_spacer(arc_length_steps))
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

/// Major grid steps about a quarter of the visible arc length apart (1, 2 or 5 times a power
/// of ten), with minor lines a fifth of that apart and heavy ones five steps apart: the
/// default steps are powers of ten, which left a panel-wide plot of a curve 6 long with one
/// labelled tick, "0".
pub fn arc_length_steps(input: GridInput) -> [f64; 3] {
    let span = (input.bounds.1 - input.bounds.0).abs();
    let base = input.base_step_size.abs();
    let step = nice_step(span / 4.0).max(base);
    if !(step.is_finite() && step > 0.0) {
        return [1.0, 5.0, 25.0];
    }
    [step / 5.0, step, step * 5.0]
}

/// `x` rounded to 1, 2 or 5 times a power of ten (0 for what is not positive and finite).
fn nice_step(x: f64) -> f64 {
    if !(x.is_finite() && x > 0.0) {
        return 0.0;
    }
    let p = 10f64.powf(x.log10().floor());
    let m = x / p;
    let nice = if m < 1.5 {
        1.0
    } else if m < 3.5 {
        2.0
    } else if m < 7.5 {
        5.0
    } else {
        10.0
    };
    nice * p
}

#[cfg(test)]
mod grid_tests {
    use super::*;

    /// Three to seven labelled ticks over any visible arc length, at round numbers.
    #[test]
    fn arc_length_ticks_are_round_and_a_few() {
        for (span, want) in [(6.5, 2.0), (1.0, 0.2), (0.013, 0.002), (1234.0, 200.0)] {
            let [minor, major, heavy] = arc_length_steps(GridInput {
                bounds: (-0.02 * span, 1.02 * span),
                base_step_size: span / 300.0,
            });
            assert_eq!(major, want, "span {span}");
            assert!((minor * 5.0 - major).abs() < 1e-12 * major);
            assert!((heavy - 5.0 * major).abs() < 1e-12 * major);
            let ticks = (1.04 * span / major).floor() as usize + 1;
            assert!((3..=7).contains(&ticks), "span {span}: {ticks} ticks");
        }
        // A point-sized curve, or no curve: steps still positive.
        for bounds in [(0.0, 0.0), (f64::NAN, 1.0)] {
            let steps = arc_length_steps(GridInput {
                bounds,
                base_step_size: 0.0,
            });
            assert!(steps.iter().all(|s| s.is_finite() && *s > 0.0), "{steps:?}");
        }
    }
}
