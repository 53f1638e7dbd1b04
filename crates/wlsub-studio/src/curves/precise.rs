//! Precise input: the selected point's coordinates typed in the panel, snapping to the view's
//! grid while dragging, and SVG paths imported as control polygons.

use std::path::Path;

use egui::Ui;

use crate::action::Action;
use crate::coordinates::{CoordinateDraft, coordinate_fields, empty_fields};
use crate::curves::view::Selection;
use crate::document::{Command, Document};
use crate::editor::Editor;

/// `p` on the nearest node of a grid of spacing `step` (unchanged if `step` is not positive).
pub fn snap(p: [f64; 2], step: f64) -> [f64; 2] {
    if !(step.is_finite() && step > 0.0) {
        return p;
    }
    p.map(|c| {
        let s = (c / step).round() * step;
        if s.is_finite() { s } else { c }
    })
}

/// Where a point that was at `origin` goes when the pointer has moved by `moved` screen points
/// (x right, y down) at `points_per_unit`: an axis the pointer did not move keeps its value
/// exactly, and a moved one lands on the shortest decimals finer than a tenth of a screen
/// point (down 120 points from y = 2.5 at 100 points per unit is 1.3, not 1.2999999999999998).
pub fn dragged(origin: [f64; 2], moved: [f64; 2], points_per_unit: f64) -> [f64; 2] {
    if !(points_per_unit.is_finite() && points_per_unit > 0.0) {
        return origin;
    }
    // Decimal places of a step at or below a tenth of a point: 10^-places ≤ 1 / (10 ppu).
    let places = (points_per_unit * 10.0).log10().ceil().clamp(-300.0, 15.0) as i32;
    let on_decimals = |v: f64| {
        let rounded = if places >= 0 {
            let k = 10f64.powi(places);
            (v * k).round() / k
        } else {
            let k = 10f64.powi(-places);
            (v / k).round() * k
        };
        if rounded.is_finite() { rounded } else { v }
    };
    let along = [moved[0], -moved[1]];
    std::array::from_fn(|d| {
        // Sub-point jitter of the pointer is no move.
        if along[d].abs() < 1e-3 {
            origin[d]
        } else {
            on_decimals(origin[d] + along[d] / points_per_unit)
        }
    })
}

/// The typed coordinates of the selected point.
pub type PointDraft = CoordinateDraft<2>;

/// The move the typed coordinates of the selected point make when they are not entered yet
/// (the field still has the focus): saving, quitting and the other menu actions apply it
/// first, so a typed number is never dropped.
pub fn pending_move(draft: &PointDraft, doc: &Document) -> Option<Command> {
    let (curve, index) = draft.point()?;
    let p = *doc.curves.get(curve)?.points.get(index)?;
    let position = draft.pending((curve, index), p)?;
    Some(Command::SetPoint {
        curve,
        index,
        position,
    })
}

/// The x/y fields of the selected point (one selected point only): Enter or leaving a field
/// puts the point there, one undo step.
pub fn coordinates_ui(
    ui: &mut Ui,
    doc: &Document,
    selection: &Selection,
    draft: &mut PointDraft,
    actions: &mut Vec<Action>,
) {
    let single = (selection.points.len() == 1)
        .then(|| selection.points.iter().next().copied())
        .flatten();
    // Nothing to type without exactly one selected point: the fields stand empty in their
    // place (the view's hint line says how to select one).
    let Some((curve, index)) = single else {
        draft.clear();
        empty_fields(
            ui,
            "point",
            ["x", "y"],
            "Select one point in a view to type its coordinates",
        );
        return;
    };
    let Some(p) = doc
        .curves
        .get(curve)
        .and_then(|c| c.points.get(index))
        .copied()
    else {
        return;
    };
    // Named as the view labels it (P0 is the first point).
    let label = format!("point P{index}");
    if let Some(position) = coordinate_fields(
        ui,
        "point coordinate",
        &label,
        ["x", "y"],
        (curve, index),
        p,
        draft,
    ) {
        actions.push(Action::Apply(Command::SetPoint {
            curve,
            index,
            position,
        }));
    }
}

/// Replaces the active curve by the control polygon of an SVG path (one undo step), `y` up; the
/// message says what happened.
pub fn import_svg(editor: &mut Editor, curve: usize, path: &Path) -> Result<String, String> {
    let text = std::fs::read(path)
        .map_err(|e| format!("Could not import: cannot read {}: {e}", path.display()))?;
    let polygon = wlsub_core::svg::parse_svg_bytes(&text)
        .map_err(|e| format!("Could not import {}: {e}", path.display()))?
        .y_up();
    let n = polygon.points.len();
    let closed = polygon.closed;
    editor
        .apply(Command::SetCurvePoints {
            curve,
            points: polygon.points,
            closed,
            truth: None,
        })
        .map_err(|e| format!("Could not import {}: {e}", path.display()))?;
    // The import reads the first drawn shape; the others are named, not passed over silently.
    let shapes = wlsub_core::svg::drawn_shapes_in_bytes(&text);
    let others = if shapes > 1 {
        format!(", the first of its {shapes} shapes")
    } else {
        String::new()
    };
    Ok(format!(
        "Imported {n} control points ({}) from {}{others}",
        if closed { "closed" } else { "open" },
        path.display()
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn snapping_rounds_to_the_nearest_node() {
        assert_eq!(snap([0.26, -0.74], 0.5), [0.5, -0.5]);
        assert_eq!(snap([0.24, 1.0], 0.5), [0.0, 1.0]);
        assert_eq!(snap([3.3, 2.0], 0.0), [3.3, 2.0]);
        assert_eq!(snap([3.3, 2.0], f64::NAN), [3.3, 2.0]);
    }

    /// A drag along one axis leaves the other as it was, bit for bit (an imported 1.23456789
    /// too), and a moved axis reads as the decimals the view shows; the point stays within a
    /// twentieth of a screen point of the pointer at any zoom.
    #[test]
    fn drags_keep_unmoved_axes_and_land_on_short_decimals() {
        assert_eq!(dragged([3.4, -2.5], [0.0, 50.0], 100.0), [3.4, -3.0]);
        assert_eq!(dragged([0.0, 2.5], [0.0, 120.0], 100.0), [0.0, 1.3]);
        assert_eq!(
            dragged([1.23456789, 1.0], [0.0, 10.0], 100.0),
            [1.23456789, 0.9]
        );
        assert_eq!(dragged([0.0, 0.0], [55.5, 0.0], 37.0), [1.5, 0.0]);
        assert_eq!(dragged([0.0, 0.0], [1.0, 0.0], 0.01), [100.0, 0.0]);
        assert_eq!(dragged([1.0, 2.0], [5.0, 5.0], f64::NAN), [1.0, 2.0]);
        for ppu in [0.003, 0.7, 37.0, 100.0, 2.5e4, 1e9] {
            for k in 1..200 {
                let moved = [f64::from(k) * 0.37 - 30.0, f64::from(k) * 1.3 - 100.0];
                let origin = [0.123456789 * f64::from(k), -7.5];
                let p = dragged(origin, moved, ppu);
                let exact = [origin[0] + moved[0] / ppu, origin[1] - moved[1] / ppu];
                for d in 0..2 {
                    let off = (p[d] - exact[d]).abs() * ppu;
                    assert!(
                        off <= 0.05 + 1e-9 * exact[d].abs() * ppu,
                        "{ppu} {k}: {p:?} against {exact:?}"
                    );
                }
            }
        }
    }

    proptest::proptest! {
        /// Any pointer move at any zoom: finite coordinates stay finite, an unmoved axis keeps
        /// its bits, and the point stays within a twentieth of a point of the pointer.
        #[test]
        fn any_drag_is_finite_and_follows_the_pointer(
            x in -1e12f64..1e12,
            y in -1e12f64..1e12,
            dx in -5e3f64..5e3,
            dy in -5e3f64..5e3,
            ppu in 1e-6f64..1e9,
            still in 0usize..3,
        ) {
            let moved = match still { 0 => [0.0, dy], 1 => [dx, 0.0], _ => [dx, dy] };
            let p = dragged([x, y], moved, ppu);
            proptest::prop_assert!(p.iter().all(|c| c.is_finite()));
            let exact = [x + moved[0] / ppu, y - moved[1] / ppu];
            for d in 0..2 {
                if moved[d] == 0.0 {
                    proptest::prop_assert_eq!(p[d].to_bits(), [x, y][d].to_bits());
                }
                let off = (p[d] - exact[d]).abs() * ppu;
                proptest::prop_assert!(off <= 0.05 + 1e-12 * exact[d].abs() * ppu, "{:?} against {:?}", p, exact);
            }
        }
    }
}
