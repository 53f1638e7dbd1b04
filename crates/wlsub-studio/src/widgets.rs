//! Widgets and colours shared by the panels of both workspaces.

use egui::{Color32, Ui};
use wlsub_core::analysis::Analysis;
use wlsub_core::{Robust, Weight};

use crate::action::Action;

/// Pixel radius within which a pointer picks a control point.
pub const PICK_RADIUS: f32 = 9.0;

/// Colour of error messages.
pub const ERROR_COLOR: Color32 = Color32::from_rgb(220, 50, 50);

/// Colour of warnings.
pub const WARNING_COLOR: Color32 = Color32::from_rgb(210, 140, 0);

/// `n` and the noun, singular for one: "1 point", "3 points", "0 vertices".
pub fn count(n: usize, one: &str, many: &str) -> String {
    if n == 1 {
        format!("1 {one}")
    } else {
        format!("{n} {many}")
    }
}

/// Text from the core (messages, formulas) with the few symbols egui's default font lacks
/// replaced by ASCII, so nothing shows as a missing glyph.
pub fn display_text(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '→' => out.push_str("->"),
            '⇒' => out.push_str("=>"),
            '∈' => out.push_str(" in "),
            '⁻' => out.push_str("^-"),
            '⁺' => out.push_str("^+"),
            'ᵀ' => out.push_str("^T"),
            '⊗' => out.push_str("(x)"),
            '‖' => out.push_str("||"),
            '⋯' => out.push_str("..."),
            '⌈' => out.push_str("ceil("),
            '⌉' => out.push(')'),
            '≲' => out.push_str("<~"),
            '⊂' => out.push_str(" subset of "),
            '⚠' => out.push('!'),
            '\u{304}' | '\u{332}' => {}
            c => out.push(c),
        }
    }
    out
}

/// A labelled row: the label and, labelled by it, the widget.
pub fn labelled(
    ui: &mut Ui,
    label: &str,
    add: impl FnOnce(&mut Ui) -> egui::Response,
) -> egui::Response {
    ui.horizontal(|ui| {
        let l = ui.label(label);
        add(ui).labelled_by(l.id)
    })
    .inner
}

/// Tracks gestures of drag-values: one undo step per drag.
pub fn track_gesture(r: &egui::Response, actions: &mut Vec<Action>) {
    if r.drag_started() {
        actions.push(Action::BeginGesture);
    }
    if r.drag_stopped() {
        actions.push(Action::EndGesture);
    }
}

fn weight_param_label(kind: &str) -> &'static str {
    match kind {
        "inverse" => "power",
        "exponential" => "scale",
        "gaussian" => "σ (gaussian)",
        "tricube" => "half width h",
        _ => "parameter",
    }
}

/// The weight function and its parameter; true if either changed. An out-of-range parameter
/// is kept (in the caller's draft) and refused with the reason.
pub fn weight_ui(
    ui: &mut Ui,
    id_salt: &str,
    weight: &mut Weight,
    actions: &mut Vec<Action>,
) -> bool {
    let mut changed = false;
    ui.horizontal(|ui| {
        let l = ui.label("weight");
        let current = weight.kind_name();
        egui::ComboBox::from_id_salt(id_salt)
            .selected_text(current)
            .show_ui(ui, |ui| {
                for &kind in Weight::kinds() {
                    if ui.selectable_label(kind == current, kind).clicked()
                        && kind != current
                        && let Ok(w) = Weight::from_kind(kind, None)
                    {
                        *weight = w;
                        changed = true;
                    }
                }
            })
            .response
            .labelled_by(l.id);
    });
    if let Some(mut v) = weight.parameter() {
        let r = labelled(ui, weight_param_label(weight.kind_name()), |ui| {
            ui.add(egui::DragValue::new(&mut v).speed(0.01).max_decimals(6))
        });
        track_gesture(&r, actions);
        if r.changed() {
            *weight = weight.with_parameter(v);
            changed = true;
        }
    }
    changed
}

/// The robust mode's drop-down, labelled "robust"; true if it changed.
pub fn robust_ui(ui: &mut Ui, id_salt: &str, robust: &mut Robust, hover: Option<&str>) -> bool {
    let mut changed = false;
    ui.horizontal(|ui| {
        let l = ui.label("robust");
        let r = egui::ComboBox::from_id_salt(id_salt)
            .selected_text(robust.to_string())
            .show_ui(ui, |ui| {
                for mode in [Robust::None, Robust::Bisquare, Robust::L1] {
                    changed |= ui
                        .selectable_value(robust, mode, mode.to_string())
                        .changed();
                }
            })
            .response
            .labelled_by(l.id);
        if let Some(text) = hover {
            r.on_hover_text(text);
        }
    });
    changed
}

/// How many levels, from the first, are refit robustly (1 to `max`); true if it changed.
pub fn robust_levels_ui(
    ui: &mut Ui,
    label: &str,
    levels: &mut u32,
    max: u32,
    actions: &mut Vec<Action>,
) -> bool {
    let r = labelled(ui, label, |ui| {
        ui.add(egui::DragValue::new(levels).range(1..=max).speed(0.05))
    })
    .on_hover_text("How many levels, from the first, refit with outlier-robust weights");
    track_gesture(&r, actions);
    r.changed()
}

fn trim(v: f64) -> String {
    let s = format!("{v:.3}");
    s.trim_end_matches('0').trim_end_matches('.').to_owned()
}

/// The analysis as lines for the panel.
pub fn analysis_lines(a: &Analysis) -> Vec<String> {
    let mut lines = Vec::new();
    lines.push(match a.continuity {
        Some(k) => format!(
            "smoothness: C^{k}, Hölder exponent in [{}, {}]{}",
            trim(a.holder[0]),
            trim(a.holder[1]),
            if a.jsr_exact { " (exact)" } else { "" }
        ),
        None => format!(
            "convergence not proven (Hölder bound {} ≤ 0)",
            trim(a.holder[0])
        ),
    });
    lines.push(format!(
        "sum rules: {}; generates degree {}; reproduces degree {}",
        a.sum_rules,
        a.generation_degree
            .map_or("none".to_owned(), |d| d.to_string()),
        a.reproduction_degree
            .map_or("none".to_owned(), |d| d.to_string()),
    ));
    lines.push(format!(
        "support of φ: [{}, {}]",
        trim(a.support[0]),
        trim(a.support[1])
    ));
    lines.push(format!(
        "noise variance factors per rule: {}",
        a.variance_factors
            .iter()
            .map(|v| trim(*v))
            .collect::<Vec<_>>()
            .join(", ")
    ));
    if a.budget_exhausted {
        lines.push("(time budget reached: the bounds are valid but loose)".to_owned());
    }
    lines
}

/// What the user answers when unsaved work would be replaced.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SaveChoice {
    /// Save it first, then go on.
    Save,
    /// Go on without saving.
    Discard,
    /// Do nothing.
    Cancel,
}

/// The question asked before unsaved work of `name` is replaced by `what` ("quitting").
pub fn save_discard_cancel_ui(ctx: &egui::Context, name: &str, what: &str) -> Option<SaveChoice> {
    let mut choice = None;
    let modal = egui::Modal::new(egui::Id::unique("confirm discard")).show(ctx, |ui| {
        ui.heading(format!("Save changes to {name} before {what}?"));
        ui.label("Your changes will be lost if you don't save them.");
        ui.horizontal(|ui| {
            for (label, c) in [
                ("Save", SaveChoice::Save),
                ("Discard", SaveChoice::Discard),
                ("Cancel", SaveChoice::Cancel),
            ] {
                if ui.button(label).clicked() {
                    choice = Some(c);
                }
            }
        });
    });
    // Escape (or a click beside the question) is Cancel: it keeps everything as it is.
    if choice.is_none() && modal.should_close() {
        choice = Some(SaveChoice::Cancel);
    }
    choice
}

#[cfg(test)]
mod tests {
    #[test]
    fn counts_are_singular_for_one() {
        assert_eq!(super::count(1, "point", "points"), "1 point");
        assert_eq!(super::count(0, "face", "faces"), "0 faces");
        assert_eq!(super::count(8, "vertex", "vertices"), "8 vertices");
    }
}
