//! Precise input: the selected point's coordinates typed in the panel, snapping to the view's
//! grid while dragging, and SVG paths imported as control polygons.

use std::path::Path;

use egui::Ui;

use crate::action::Action;
use crate::curves::view::Selection;
use crate::document::{Command, Document, coordinate_message, coordinate_ok};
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

/// What the coordinate fields hold while being typed (not saved, not undone).
#[derive(Clone, Debug, Default)]
pub struct CoordinateDraft {
    /// The point the texts belong to.
    point: Option<(usize, usize)>,
    /// Where that point was when the texts were made from it: a point moved under them (an
    /// undo, a drag, another point at the same index) gets them made again.
    made_from: Option<[f64; 2]>,
    /// The typed x and y.
    text: [String; 2],
    /// Why the last entry was refused.
    error: Option<String>,
}

impl CoordinateDraft {
    /// The move the typed texts make when they are not entered yet (the field still has the
    /// focus): both numbers, in range, other than where the point is. Saving, quitting and the
    /// other menu actions apply it first, so a typed number is never dropped.
    pub fn pending_move(&self, doc: &Document) -> Option<Command> {
        let (curve, index) = self.point?;
        let p = *doc.curves.get(curve)?.points.get(index)?;
        let parse = |t: &str| t.trim().parse::<f64>().ok().filter(|&v| coordinate_ok(v));
        let position = [parse(&self.text[0])?, parse(&self.text[1])?];
        (position != p).then_some(Command::SetPoint {
            curve,
            index,
            position,
        })
    }
}

/// `v` in the shorter of its plain and its exponent form, each the shortest that reads back
/// as `v`: `1e14` rather than fifteen digits, `0.25` rather than `2.5e-1`.
pub fn short_number(v: f64) -> String {
    let (plain, exponent) = (format!("{v}"), format!("{v:e}"));
    if exponent.len() < plain.len() {
        exponent
    } else {
        plain
    }
}

/// The x/y fields of the selected point (one selected point only): Enter or leaving a field
/// puts the point there, one undo step.
pub fn coordinates_ui(
    ui: &mut Ui,
    doc: &Document,
    selection: &Selection,
    draft: &mut CoordinateDraft,
    actions: &mut Vec<Action>,
) {
    let single = (selection.points.len() == 1)
        .then(|| selection.points.iter().next().copied())
        .flatten();
    // Nothing to type without exactly one selected point (the view's hint line says how).
    let Some((curve, index)) = single else {
        draft.point = None;
        draft.error = None;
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
    let ids = [0, 1].map(|axis| ui.make_persistent_id(("point coordinate", axis)));
    let editing = ids.iter().any(|&id| ui.memory(|m| m.has_focus(id)));
    // Another point, or this one moved under the texts (undo, drag): the texts are made
    // again, and a refusal of what was typed before goes.
    let fresh = draft.point != Some((curve, index)) || !editing && draft.made_from != Some(p);
    if fresh {
        draft.error = None;
        draft.made_from = Some(p);
    }
    let mut commit = false;
    ui.horizontal(|ui| {
        // Named as the view labels it (P0 is the first point).
        ui.label(format!("point P{index}"));
        for (axis, name) in ["x", "y"].iter().enumerate() {
            let id = ids[axis];
            let editing = ui.memory(|m| m.has_focus(id));
            if fresh || !editing && draft.point.is_some() && draft.error.is_none() {
                draft.text[axis] = short_number(p[axis]);
            }
            let l = ui.label(*name);
            let r = ui
                .add(
                    egui::TextEdit::singleline(&mut draft.text[axis])
                        .id(id)
                        .desired_width(112.0),
                )
                .labelled_by(l.id);
            if r.lost_focus() {
                commit = true;
            }
        }
    });
    draft.point = Some((curve, index));
    if commit {
        let parse = |t: &str| t.trim().parse::<f64>().ok().filter(|v| v.is_finite());
        match (parse(&draft.text[0]), parse(&draft.text[1])) {
            // Refused here, beside the fields, rather than by the document (whose message
            // shows under the scheme's settings, far from what was typed).
            (Some(x), Some(y)) if !(coordinate_ok(x) && coordinate_ok(y)) => {
                draft.error = Some(format!(
                    "'{}', '{}': {}",
                    draft.text[0].trim(),
                    draft.text[1].trim(),
                    coordinate_message()
                ));
            }
            (Some(x), Some(y)) => {
                draft.error = None;
                if [x, y] != p {
                    actions.push(Action::Apply(Command::SetPoint {
                        curve,
                        index,
                        position: [x, y],
                    }));
                }
            }
            _ => {
                draft.error = Some(format!(
                    "'{}', '{}' is not a pair of numbers",
                    draft.text[0].trim(),
                    draft.text[1].trim()
                ));
            }
        }
    }
    if let Some(e) = &draft.error {
        ui.colored_label(ui.visuals().error_fg_color, e);
    }
}

/// Replaces the active curve by the control polygon of an SVG path (one undo step), `y` up; the
/// message says what happened.
pub fn import_svg(editor: &mut Editor, curve: usize, path: &Path) -> Result<String, String> {
    let text = std::fs::read(path)
        .map_err(|e| format!("Could not import: cannot read {}: {e}", path.display()))?;
    let text = String::from_utf8_lossy(&text);
    let polygon = wlsub_core::svg::parse_path(&text)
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
        .map_err(|e| format!("Could not import: {e}"))?;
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

    #[test]
    fn coordinates_show_short_and_read_back_exactly() {
        for (v, shown) in [
            (1e14, "1e14"),
            (-1e15, "-1e15"),
            (1.5e10, "1.5e10"),
            (123456.0, "123456"),
            (0.25, "0.25"),
            (1e-7, "1e-7"),
            (1.3267441860465117, "1.3267441860465117"),
            (0.0, "0"),
        ] {
            assert_eq!(short_number(v), shown);
            assert_eq!(shown.parse::<f64>(), Ok(v));
        }
        proptest::proptest!(|(v in -1e15f64..1e15)| {
            proptest::prop_assert_eq!(short_number(v).parse::<f64>(), Ok(v));
        });
    }
}
