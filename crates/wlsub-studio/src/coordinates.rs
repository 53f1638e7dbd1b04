//! Typed coordinates of one point: the fields the curve panel (x, y of the selected point) and
//! the surface panel (x, y, z of the selected control vertex) show. Enter or leaving a field
//! enters the position; a field still being typed in is applied before a save or a quit (see
//! [`CoordinateDraft::pending`]).

use egui::Ui;

use crate::document::{coordinate_message, coordinate_ok};

/// What the coordinate fields hold while being typed (not saved, not undone).
#[derive(Clone, Debug)]
pub struct CoordinateDraft<const N: usize> {
    /// The point the texts belong to (whatever pair of indices names it for the caller).
    point: Option<(usize, usize)>,
    /// Where that point was when the texts were made from it: a point moved under them (an
    /// undo, a drag, another point at the same index) gets them made again.
    made_from: Option<[f64; N]>,
    /// The typed coordinates.
    text: [String; N],
    /// Why the last entry was refused.
    error: Option<String>,
}

impl<const N: usize> Default for CoordinateDraft<N> {
    fn default() -> Self {
        CoordinateDraft {
            point: None,
            made_from: None,
            text: std::array::from_fn(|_| String::new()),
            error: None,
        }
    }
}

impl<const N: usize> CoordinateDraft<N> {
    /// The position the typed texts make for `point`, now at `p`, when they are not entered
    /// yet (a field still has the focus): all numbers, in range, other than `p`.
    pub fn pending(&self, point: (usize, usize), p: [f64; N]) -> Option<[f64; N]> {
        if self.point != Some(point) {
            return None;
        }
        let mut position = [0.0; N];
        for (v, t) in position.iter_mut().zip(&self.text) {
            *v = t.trim().parse::<f64>().ok().filter(|&v| coordinate_ok(v))?;
        }
        (position != p).then_some(position)
    }

    /// The point the texts belong to.
    pub fn point(&self) -> Option<(usize, usize)> {
        self.point
    }

    /// No point: the fields are not shown.
    pub fn clear(&mut self) {
        self.point = None;
        self.error = None;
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

/// `v` in exponent form with as many digits as `fits` takes (down to one), trailing zeros
/// dropped: what a field too narrow for [`short_number`] shows until it is clicked, so that
/// `-1.8369701987210297e-16` reads `-1.83697e-16`, not `-1.8369701` cut before its exponent.
pub fn fitting_number(v: f64, fits: impl Fn(&str) -> bool) -> String {
    let form = |digits: usize| {
        let t = format!("{v:.digits$e}");
        match t.split_once('e') {
            Some((m, e)) if m.contains('.') => {
                format!("{}e{e}", m.trim_end_matches('0').trim_end_matches('.'))
            }
            _ => t,
        }
    };
    (1..16)
        .rev()
        .map(form)
        .find(|t| fits(t))
        .unwrap_or_else(|| form(0))
}

/// The widest field of a plane coordinate (two side by side), of a space one (one per line),
/// and the width of the label before plane fields.
const PLANE_FIELD: f32 = 112.0;
const SPACE_FIELD: f32 = 180.0;
const PLANE_LABEL: f32 = 76.0;

/// Lays out `label` and each name with its field (`field(ui, axis, width, name's id)` adds
/// it), the same rows whatever the label says and whether a point is selected or not, so the
/// panel below the fields never moves as points are selected: plane coordinates in one row
/// (the label in a column of its own, the fields as wide as the row leaves them), space ones
/// one per line (three in a row of a panel's width cut "-2.35619449…" off).
fn layout_fields<const N: usize>(
    ui: &mut Ui,
    label: &str,
    names: [&str; N],
    mut field: impl FnMut(&mut Ui, usize, f32, egui::Id),
) {
    if N > 2 {
        ui.label(label);
        for (axis, name) in names.iter().enumerate() {
            ui.horizontal(|ui| {
                let l = ui.label(*name);
                field(ui, axis, SPACE_FIELD, l.id);
            });
        }
        return;
    }
    ui.horizontal(|ui| {
        let gap = ui.spacing().item_spacing.x;
        let height = ui.spacing().interact_size.y;
        // What the names and the gaps around them take (a name is one letter).
        let names_width = N as f32 * (2.0 * gap + 0.8 * height);
        let width = ((ui.available_width() - PLANE_LABEL - gap - names_width) / N as f32)
            .clamp(40.0, PLANE_FIELD);
        ui.allocate_ui_with_layout(
            egui::vec2(PLANE_LABEL, height),
            egui::Layout::left_to_right(egui::Align::Center),
            |ui| {
                ui.set_min_width(PLANE_LABEL);
                ui.add(egui::Label::new(label).truncate());
            },
        );
        for (axis, name) in names.iter().enumerate() {
            let l = ui.label(*name);
            field(ui, axis, width, l.id);
        }
    });
}

/// The fields of [`coordinate_fields`] with no point: empty and disabled, in the same place,
/// `hint` on hover saying how to pick one.
pub fn empty_fields<const N: usize>(ui: &mut Ui, label: &str, names: [&str; N], hint: &str) {
    ui.add_enabled_ui(false, |ui| {
        layout_fields(ui, label, names, |ui, _, width, name| {
            let mut nothing = String::new();
            ui.add(
                egui::TextEdit::singleline(&mut nothing)
                    .hint_text("—")
                    .desired_width(width),
            )
            .labelled_by(name)
            .on_disabled_hover_text(hint);
        });
    });
}

/// The fields of `point` (at `p`), labelled `label` and named `names`, keyed by `salt`:
/// returns the position entered (Enter or leaving a field) when it differs from `p`. A
/// refusal (not numbers, out of range) shows beside the fields and enters nothing.
pub fn coordinate_fields<const N: usize>(
    ui: &mut Ui,
    salt: &str,
    label: &str,
    names: [&str; N],
    point: (usize, usize),
    p: [f64; N],
    draft: &mut CoordinateDraft<N>,
) -> Option<[f64; N]> {
    let ids: [egui::Id; N] = std::array::from_fn(|axis| ui.make_persistent_id((salt, axis)));
    let editing = ids.iter().any(|&id| ui.memory(|m| m.has_focus(id)));
    // Another point, or this one moved under the texts (undo, drag): the texts are made
    // again, and a refusal of what was typed before goes.
    let fresh = draft.point != Some(point) || !editing && draft.made_from != Some(p);
    if fresh {
        draft.error = None;
        draft.made_from = Some(p);
    }
    let mut commit = false;
    layout_fields(ui, label, names, |ui, axis, width, name| {
        let id = ids[axis];
        let editing = ui.memory(|m| m.has_focus(id));
        if fresh || !editing && draft.point.is_some() && draft.error.is_none() {
            draft.text[axis] = short_number(p[axis]);
        }
        // A number wider than the field is shown rounded to what fits, exponent kept, until
        // the field is clicked (its text then is the number's, whole).
        let font = egui::TextStyle::Body.resolve(ui.style());
        let room = width - 2.0 * ui.spacing().button_padding.x;
        let fits = |t: &str| {
            ui.painter()
                .layout_no_wrap(t.to_owned(), font.clone(), egui::Color32::WHITE)
                .size()
                .x
                <= room
        };
        let shown_whole = editing || draft.error.is_some() || fits(&draft.text[axis]);
        let mut rounded = (!shown_whole).then(|| fitting_number(p[axis], fits));
        let text = match rounded.as_mut() {
            Some(t) => t,
            None => &mut draft.text[axis],
        };
        let mut r = ui
            .add(egui::TextEdit::singleline(text).id(id).desired_width(width))
            .labelled_by(name);
        if !shown_whole {
            r = r.on_hover_text(draft.text[axis].clone());
        }
        if r.lost_focus() {
            commit = true;
        }
    });
    draft.point = Some(point);
    let mut entered = None;
    if commit {
        // A number past `f64` (1e400) reads as infinite: out of range, not "not a number".
        let parsed: Vec<Option<f64>> = draft
            .text
            .iter()
            .map(|t| t.trim().parse::<f64>().ok().filter(|v| !v.is_nan()))
            .collect();
        // Each field that is refused is named, with what it holds.
        let named = |pick: &dyn Fn(Option<f64>) -> bool| -> Vec<String> {
            (0..N)
                .filter(|&a| pick(parsed[a]))
                .map(|a| format!("{}: '{}'", names[a], draft.text[a].trim()))
                .collect()
        };
        let not_numbers = named(&|v| v.is_none());
        let out_of_range = named(&|v| v.is_some_and(|v| !coordinate_ok(v)));
        // Refused here, beside the fields, rather than by the document (whose message shows
        // under the scheme's settings, far from what was typed).
        if !not_numbers.is_empty() {
            let verb = if not_numbers.len() == 1 {
                "is not a number"
            } else {
                "are not numbers"
            };
            draft.error = Some(format!("{} {verb}", not_numbers.join(", ")));
        } else if !out_of_range.is_empty() {
            draft.error = Some(format!(
                "{}: {}",
                out_of_range.join(", "),
                coordinate_message()
            ));
        } else {
            draft.error = None;
            let position: [f64; N] = std::array::from_fn(|a| parsed[a].unwrap_or(p[a]));
            if position != p {
                entered = Some(position);
            }
        }
    }
    if let Some(e) = &draft.error {
        ui.colored_label(ui.visuals().error_fg_color, e);
    }
    entered
}

#[cfg(test)]
mod tests {
    use super::*;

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

    /// Rounded to the most digits that fit, trailing zeros dropped, the exponent always kept;
    /// within the rounding of those digits of the number.
    #[test]
    fn numbers_too_wide_round_to_what_fits_with_their_exponent() {
        let v = -1.8369701987210297e-16;
        assert_eq!(fitting_number(v, |t| t.len() <= 12), "-1.83697e-16");
        assert_eq!(fitting_number(v, |t| t.len() <= 11), "-1.837e-16");
        assert_eq!(fitting_number(v, |_| false), "-2e-16");
        assert_eq!(fitting_number(1.5e14, |t| t.len() <= 8), "1.5e14");
        proptest::proptest!(|(v in -1e15f64..1e15, width in 4usize..24)| {
            let t = fitting_number(v, |t| t.len() <= width);
            let back: f64 = t.parse().map_err(|_| proptest::test_runner::TestCaseError::fail(t.clone()))?;
            proptest::prop_assert!(t.contains('e'));
            proptest::prop_assert!((back - v).abs() <= 0.5 * v.abs().max(f64::MIN_POSITIVE), "{t} for {v}");
        });
    }

    #[test]
    fn a_pending_position_is_all_numbers_in_range_and_a_move() {
        let mut d = CoordinateDraft::<3> {
            point: Some((0, 4)),
            made_from: Some([0.0; 3]),
            text: ["1".into(), " 2.5 ".into(), "-3e2".into()],
            error: None,
        };
        assert_eq!(d.pending((0, 4), [0.0; 3]), Some([1.0, 2.5, -300.0]));
        // Another point, or the point is there already: nothing to apply.
        assert_eq!(d.pending((0, 5), [0.0; 3]), None);
        assert_eq!(d.pending((0, 4), [1.0, 2.5, -300.0]), None);
        d.text[1] = "x".into();
        assert_eq!(d.pending((0, 4), [0.0; 3]), None);
        d.text[1] = "1e300".into();
        assert_eq!(d.pending((0, 4), [0.0; 3]), None);
    }
}
