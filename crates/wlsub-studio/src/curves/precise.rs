//! Precise input: the selected point's coordinates typed in the panel, snapping to the view's
//! grid while dragging, and SVG paths imported as control polygons.

use std::path::Path;

use egui::Ui;

use crate::action::Action;
use crate::coordinates::{CoordinateDraft, coordinate_fields};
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
    // Nothing to type without exactly one selected point (the view's hint line says how).
    let Some((curve, index)) = single else {
        draft.clear();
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
    Ok(format!(
        "Imported {n} control points ({}) from {}",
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
}
