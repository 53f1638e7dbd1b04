//! Widgets and colours shared by the panels of both workspaces.

use std::cell::Cell;
use std::ops::RangeInclusive;

use egui::{Color32, Ui};
use wlsub_core::analysis::Analysis;
use wlsub_core::{Robust, Weight};

use crate::action::Action;
use crate::document::MAX_NAME_CHARS;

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

/// `n` as an English ordinal: 1st, 2nd, 3rd, 4th, 11th, 12th, 13th, 21st, 102nd.
pub fn ordinal(n: usize) -> String {
    let suffix = match (n % 10, n % 100) {
        (_, 11..=13) => "th",
        (1, _) => "st",
        (2, _) => "nd",
        (3, _) => "rd",
        _ => "th",
    };
    format!("{n}{suffix}")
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

/// The characters of a name the scheme lists show before an ellipsis (the hover text and the
/// editor's name field show it whole).
const LIST_NAME_CHARS: usize = 72;

/// `name` as the scheme lists show it: at most [`LIST_NAME_CHARS`] characters, so that a long
/// name does not widen the panel.
pub fn list_name(name: &str) -> String {
    if name.chars().count() <= LIST_NAME_CHARS {
        return name.to_owned();
    }
    let mut short: String = name.chars().take(LIST_NAME_CHARS - 1).collect();
    short.push('…');
    short
}

/// The paper's ν: a math italic nu (`assets/fonts/wlsub-nu.ttf`, one glyph, with the line
/// metrics of egui's text font) put before the text font, whose ν reads as the letter v
/// ("2v+1", "v = 3"). Every other character comes from egui's own fonts.
pub fn install_fonts(ctx: &egui::Context) {
    const NU: &str = "wlsub-nu";
    let mut fonts = egui::FontDefinitions::default();
    fonts.font_data.insert(
        NU.to_owned(),
        std::sync::Arc::new(egui::FontData::from_static(include_bytes!(
            "../../../assets/fonts/wlsub-nu.ttf"
        ))),
    );
    if let Some(family) = fonts.families.get_mut(&egui::FontFamily::Proportional) {
        family.insert(0, NU.to_owned());
    }
    ctx.set_fonts(fonts);
}

/// A scheme's name being typed in its editor's name field: not part of the document (nor of
/// its undo history) until entered.
#[derive(Clone, Debug, Default)]
pub struct NameDraft {
    /// The scheme the text belongs to, while its field has the focus.
    scheme: Option<usize>,
    /// The typed name.
    text: String,
}

impl NameDraft {
    /// The name the typed text gives scheme `scheme` when it is not entered yet (the field
    /// still has the focus), if it differs from `name`: saving, exporting and quitting take it
    /// with them, so a typed name is never dropped. An empty text gives the name `auto`.
    pub fn pending(&self, scheme: usize, name: &str, auto: &str) -> Option<String> {
        (self.scheme == Some(scheme))
            .then(|| entered_name(&self.text, auto))
            .filter(|n| n != name)
    }
}

/// The name a typed text gives: the text without surrounding spaces, or `auto` if nothing is
/// left.
fn entered_name(text: &str, auto: &str) -> String {
    let t = text.trim();
    if t.is_empty() { auto } else { t }.to_owned()
}

/// The name field of scheme `scheme`, named `name` (`auto` being the name that follows its
/// settings). Return or leaving the field gives the name typed (one undo step; an empty field
/// gives back the automatic name), Escape drops it. Returns the name to give, if it changed.
pub fn name_ui(
    ui: &mut Ui,
    scheme: usize,
    name: &str,
    auto: &str,
    draft: &mut NameDraft,
) -> Option<String> {
    let id = ui.make_persistent_id(("scheme name", scheme));
    let editing = ui.memory(|m| m.has_focus(id));
    if !editing || draft.scheme != Some(scheme) {
        draft.text = name.to_owned();
    }
    let r = labelled(ui, "name", |ui| {
        let width = (ui.available_width() - 12.0).max(80.0);
        ui.add(
            egui::TextEdit::singleline(&mut draft.text)
                .id(id)
                .char_limit(MAX_NAME_CHARS)
                .hint_text(auto)
                .desired_width(width),
        )
    })
    .on_hover_text(format!("The scheme's name in the legend, captions and exports, at most {MAX_NAME_CHARS} characters; leave it empty for the name its settings give"));
    if r.has_focus() {
        draft.scheme = Some(scheme);
        // The field takes no more: say so, rather than drop what is typed without a word.
        if draft.text.chars().count() >= MAX_NAME_CHARS {
            ui.label(
                egui::RichText::new(format!("a name is at most {MAX_NAME_CHARS} characters"))
                    .weak(),
            );
        }
    }
    if !r.lost_focus() {
        return None;
    }
    draft.scheme = None;
    if ui.input(|i| i.key_pressed(egui::Key::Escape)) {
        draft.text = name.to_owned();
        return None;
    }
    let entered = entered_name(&draft.text, auto);
    draft.text = entered.clone();
    (entered != name).then_some(entered)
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

/// A weight kind as the drop-down shows it (the kinds are the command line's short names).
fn weight_label(kind: &str) -> &str {
    match kind {
        "inverse" => "inverse distance",
        "cosine" => "cosine (non-stationary)",
        kind => kind,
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
            .selected_text(weight_label(current))
            .show_ui(ui, |ui| {
                for &kind in Weight::kinds() {
                    if ui
                        .selectable_label(kind == current, weight_label(kind))
                        .clicked()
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

/// A number typed into a whole-number field (ν, b, p, levels) that the field did not take:
/// outside the field's range, or not whole. egui would clamp it (a typed −3 levels became 0)
/// or cut its fraction without a word; the field keeps its value instead, and the panel shows
/// [`TypedCount::message`]. Dragging still stops at the range. What is typed is read once,
/// on Return or when the field loses the focus, never a digit at a time.
#[derive(Debug, Default)]
pub struct TypedCount(Cell<Option<Refused>>);

/// A typed number [`TypedCount`] refused: the field's name and range, and the number.
#[derive(Clone, Copy, Debug)]
struct Refused {
    name: &'static str,
    min: f64,
    max: f64,
    typed: f64,
    /// Whether the field takes whole numbers only.
    whole: bool,
    /// What was typed is no number at all (`typed` is then NaN).
    not_a_number: bool,
}

impl TypedCount {
    /// A drag field for `value` within `range` that refuses other typed numbers (named `name`
    /// in the message).
    pub fn field<'a, T: egui::emath::Numeric>(
        &'a self,
        name: &'static str,
        value: &'a mut T,
        range: RangeInclusive<T>,
    ) -> egui::DragValue<'a> {
        self.checked(name, value, range, true).speed(0.05)
    }

    /// A drag field for a real `value` within `range` that refuses typed numbers outside it.
    pub fn real_field<'a, T: egui::emath::Numeric>(
        &'a self,
        name: &'static str,
        value: &'a mut T,
        range: RangeInclusive<T>,
    ) -> egui::DragValue<'a> {
        self.checked(name, value, range, false)
    }

    fn checked<'a, T: egui::emath::Numeric>(
        &'a self,
        name: &'static str,
        value: &'a mut T,
        range: RangeInclusive<T>,
        whole: bool,
    ) -> egui::DragValue<'a> {
        let (min, max) = (range.start().to_f64(), range.end().to_f64());
        egui::DragValue::new(value)
            .range(range)
            // A typed number is taken whole, on Return or leaving the field: "20" typed at a
            // person's pace was applied as 2 first (a valid count), then refused as 20.
            .update_while_editing(false)
            .custom_parser(move |text| {
                let refuse = |typed: f64, not_a_number: bool| {
                    self.0.set(Some(Refused {
                        name,
                        min,
                        max,
                        typed,
                        whole,
                        not_a_number,
                    }));
                    None
                };
                match parse_count(text, min, max, whole) {
                    Some(Ok(count)) => Some(count),
                    Some(Err(typed)) => refuse(typed, false),
                    // Text that is no number is refused as such (it was dropped without a
                    // word, leaving an older message up).
                    None => refuse(f64::NAN, true),
                }
            })
    }

    /// Why the last refused number was not taken, if one was typed this frame.
    pub fn message(&self) -> Option<String> {
        let Refused {
            name,
            min,
            max,
            typed,
            whole,
            not_a_number,
        } = self.0.get()?;
        // Numbers as a reader writes them: 1e308, not 309 digits.
        let n = wlsub_core::error::number;
        let (got, min_text, max_text) = (n(typed), n(min), n(max));
        Some(if not_a_number {
            format!("{name} must be a number")
        } else if !typed.is_finite() {
            format!("{name} must be a finite number, got {got}")
        } else if whole && typed.fract() != 0.0 {
            format!("{name} must be a whole number, got {got}")
        } else if typed < min && min == 0.0 {
            format!("{name} cannot be negative, got {got}")
        } else if typed < min {
            format!("{name} must be at least {min_text}, got {got}")
        } else if max >= f64::from(u32::MAX) {
            // A field without an upper range of its own: its limit is said where it applies.
            format!("{name} is too large, got {got}")
        } else {
            format!("{name} must be at most {max_text}, got {got}")
        })
    }
}

/// What a count field makes of `text`: `None` if it is no number (the field keeps its value
/// silently, as egui's own fields do), else the count if it is whole and in `min..=max`, or the
/// number to refuse. Read as egui reads numbers: blanks dropped, U+2212 as a minus.
fn parse_count(text: &str, min: f64, max: f64, whole: bool) -> Option<Result<f64, f64>> {
    let text: String = text
        .chars()
        .filter(|c| !c.is_whitespace())
        .map(|c| if c == '\u{2212}' { '-' } else { c })
        .collect();
    let typed: f64 = text.parse().ok()?;
    Some(
        if (!whole || typed.fract() == 0.0) && (min..=max).contains(&typed) {
            Ok(typed)
        } else {
            Err(typed)
        },
    )
}

/// How many levels, from the first, are refit robustly (1 to `max`); true if it changed.
pub fn robust_levels_ui(
    ui: &mut Ui,
    label: &'static str,
    levels: &mut u32,
    max: u32,
    typed: &TypedCount,
    actions: &mut Vec<Action>,
) -> bool {
    let r = labelled(ui, label, |ui| ui.add(typed.field(label, levels, 1..=max)))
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
    // The plot draws φ about its control point, in the scheme's own parameter: the refinement
    // equation's (the mask's indices, as `wlsub analyze` gives them) less the parameter shift.
    let p = a.parameter_shift;
    lines.push(if p == 0.0 {
        format!(
            "support of φ: [{}, {}]",
            trim(a.support[0]),
            trim(a.support[1])
        )
    } else {
        format!(
            "support of φ: [{}, {}] about its control point, as plotted ([{}, {}] in the mask's \
             indices, shifted by {})",
            trim(a.support[0] - p),
            trim(a.support[1] - p),
            trim(a.support[0]),
            trim(a.support[1]),
            trim(p)
        )
    });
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
    for w in &a.warnings {
        lines.push(format!("warning: {w}"));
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

/// Takes this frame's Tab presses away from egui's focus order, as steps (+1 per Tab, −1 per
/// Shift+Tab) for [`keep_focus_in`] to take among a question's own buttons. Called before the
/// buttons are made. egui's order runs past a question's last button to the widgets behind
/// it and back to its first, so from Cancel one Tab gave Save and the next Cancel again:
/// Discard could not be reached from the keyboard.
pub fn take_tabs(ctx: &egui::Context) -> i32 {
    let (back, on) = ctx.input_mut(|i| {
        // Shift+Tab first: a plain Tab's pattern would take it too.
        let back = i.count_and_consume_key(egui::Modifiers::SHIFT, egui::Key::Tab);
        let on = i.count_and_consume_key(egui::Modifiers::NONE, egui::Key::Tab);
        (back, on)
    });
    let steps = on as i32 - back as i32;
    if on + back > 0 {
        // egui read the presses before this frame's widgets: they move nothing now.
        ctx.memory_mut(|m| m.move_focus(egui::FocusDirection::None));
    }
    steps
}

/// Keeps the keyboard focus on one of a question's `buttons`, giving it to button `safe` (the
/// one that changes nothing) when none has it, and moves it `tabs` buttons on ([`take_tabs`]),
/// round from the last to the first: Tab and Return then start from the same button whatever
/// had the focus before (after one dialog closed, Tab Tab Return meant Discard in one question
/// and Save in the next), and every button is a Tab away.
pub fn keep_focus_in(ui: &egui::Ui, buttons: &[&egui::Response], safe: usize, tabs: i32) {
    let focused = ui.memory(|m| m.focused());
    let to = match buttons.iter().position(|r| Some(r.id) == focused) {
        Some(at) if tabs != 0 => {
            let n = buttons.len() as i32;
            buttons.get((at as i32 + tabs).rem_euclid(n) as usize)
        }
        Some(_) => None,
        None => buttons.get(safe),
    };
    if let Some(r) = to {
        r.request_focus();
        // The buttons are drawn already: the next frame rings the one that has the focus now
        // (it showed the old one until the pointer moved, while Return pressed the new one).
        ui.ctx().request_repaint();
    }
}

/// The choice of a question's `buttons` (each with what it chooses) that was clicked, or
/// pressed with Return, the keyboard kept among them as [`keep_focus_in`] keeps it (starting
/// on button `safe`).
pub fn chosen<T>(
    ui: &egui::Ui,
    buttons: Vec<(egui::Response, T)>,
    safe: usize,
    tabs: i32,
) -> Option<T> {
    keep_focus_in(
        ui,
        &buttons.iter().map(|(r, _)| r).collect::<Vec<_>>(),
        safe,
        tabs,
    );
    buttons
        .into_iter()
        .find_map(|(r, c)| r.clicked().then_some(c))
}

/// The question asked before unsaved work of `name` is replaced by `what` ("quitting").
pub fn save_discard_cancel_ui(ctx: &egui::Context, name: &str, what: &str) -> Option<SaveChoice> {
    let mut choice = None;
    let tabs = take_tabs(ctx);
    let modal = egui::Modal::new(egui::Id::unique("confirm discard")).show(ctx, |ui| {
        ui.heading(format!("Save changes to {name} before {what}?"));
        ui.label("Your changes will be lost if you don't save them.");
        ui.horizontal(|ui| {
            let buttons: Vec<(egui::Response, SaveChoice)> = [
                ("Save", SaveChoice::Save),
                ("Discard", SaveChoice::Discard),
                ("Cancel", SaveChoice::Cancel),
            ]
            .into_iter()
            .map(|(label, c)| (ui.button(label), c))
            .collect();
            choice = chosen(ui, buttons, 2, tabs);
        });
    });
    // Escape (or a click beside the question) is Cancel: it keeps everything as it is.
    if choice.is_none() && modal.should_close() {
        choice = Some(SaveChoice::Cancel);
    }
    choice
}

/// What the analysis says while the tighter second answer is being computed.
pub const REFINING: &str = "tightening the Hölder bounds as `wlsub analyze` does…";

/// Shows what an analysis slot holds: `heading` (if any) and its lines, each through `text`,
/// with a note while the tighter answer is computed; its error; or `waiting` (if any) before
/// the first answer.
pub fn analysis_slot_ui(
    ui: &mut egui::Ui,
    slot: &crate::buffers::AnalysisSlot,
    heading: Option<egui::RichText>,
    waiting: Option<&str>,
    text: impl Fn(String) -> String,
) {
    match slot.get() {
        Some(Ok(a)) => {
            if let Some(h) = heading {
                ui.label(h);
            }
            for line in analysis_lines(&a) {
                ui.label(text(line));
            }
            if slot.refining() {
                ui.label(egui::RichText::new(REFINING).weak());
            }
        }
        Some(Err(e)) => {
            ui.colored_label(WARNING_COLOR, display_text(&e));
        }
        None => {
            if let Some(w) = waiting {
                ui.label(egui::RichText::new(w).weak());
            }
        }
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn counts_are_singular_for_one() {
        assert_eq!(super::count(1, "point", "points"), "1 point");
        assert_eq!(super::count(0, "face", "faces"), "0 faces");
        assert_eq!(super::count(8, "vertex", "vertices"), "8 vertices");
    }

    proptest::proptest! {
        /// Any text in a count field is nothing, a whole count in range, or a number refused
        /// with a message that names it: never a count outside the range, never a panic.
        #[test]
        fn count_fields_take_whole_counts_in_range_and_refuse_the_rest(
            text in proptest::prop_oneof![
                proptest::string::string_regex("[ \u{2212}+-]?[0-9]{0,25}(\\.[0-9]{0,4})?(e[+-]?[0-9]{1,3})?").expect("regex"),
                proptest::prelude::any::<String>(),
            ],
            (min, span) in (0u32..5, 0u32..40),
            whole in proptest::bool::ANY,
        ) {
            let (min, max) = (f64::from(min), f64::from(min + span));
            match super::parse_count(&text, min, max, whole) {
                None => {}
                Some(Ok(count)) => {
                    proptest::prop_assert!((!whole || count.fract() == 0.0) && count >= min && count <= max);
                }
                Some(Err(typed)) => {
                    proptest::prop_assert!(whole && typed.fract() != 0.0 || typed < min || typed > max || typed.is_nan());
                    let field = super::TypedCount::default();
                    field.0.set(Some(super::Refused { name: "ν", min, max, typed, whole, not_a_number: false }));
                    let message = field.message().expect("a message");
                    proptest::prop_assert!(message.starts_with("ν "), "{}", message);
                }
            }
        }
    }

    #[test]
    fn ordinals_take_their_english_suffix() {
        let got: Vec<String> = [1, 2, 3, 4, 11, 12, 13, 21, 22, 23, 101, 102, 111, 112]
            .into_iter()
            .map(super::ordinal)
            .collect();
        assert_eq!(
            got,
            [
                "1st", "2nd", "3rd", "4th", "11th", "12th", "13th", "21st", "22nd", "23rd",
                "101st", "102nd", "111th", "112th"
            ]
        );
    }
}
