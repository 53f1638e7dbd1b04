//! The side panel: curves, the compared schemes and their parameters, rules, warnings, noisy
//! data and its errors. Every edit becomes an [`Action`]; impossible scheme settings stay in a
//! draft with the reason shown, and the document keeps its last valid scheme.

use std::collections::HashMap;

use egui::{Color32, RichText, Ui};
use wlsub_core::samples::TestCurve;
use wlsub_core::window::{MAX_ARITY, MAX_NU};
use wlsub_core::{Basis, Ends, Robust, Scheme, SchemeParams, WindowKind};

use crate::action::Action;
use crate::curves::cache::RefineCache;
use crate::curves::view::Selection;
use crate::document::{
    Command, ComparedScheme, Curve, Document, Layout, MAX_LEVELS, MAX_SCHEMES, MAX_START_LEVEL,
    NoiseSettings, SCHEME_PALETTE, TrueCurve, auto_name, generate_samples,
};
use crate::widgets::{
    ERROR_COLOR, NameDraft, TypedCount, WARNING_COLOR, display_text, labelled, list_name, name_ui,
    robust_levels_ui, robust_ui, track_gesture, weight_ui,
};

/// The largest seed the noise panel takes as typed: the field reads numbers as f64, which
/// holds every whole number below 2^53 (…993 typed past it was kept as …992).
const MAX_TYPED_SEED: u64 = (1 << 53) - 1;

/// A scheme setting being edited that does not (yet) make a valid scheme.
#[derive(Clone, Debug, PartialEq)]
struct Draft {
    based_on: SchemeParams,
    params: SchemeParams,
    error: String,
}

/// Panel state that is not part of the document.
#[derive(Clone, Debug, Default)]
pub struct PanelState {
    /// The scheme whose parameters are shown.
    pub selected_scheme: usize,
    drafts: HashMap<usize, Draft>,
    /// Message of the last refused command, shown under the scheme editor.
    pub refused: Option<String>,
    /// The typed coordinates of the selected point.
    pub coordinates: PointDraft,
    /// The typed name of the selected scheme.
    pub name: NameDraft,
    /// Why the last number typed into the noisy-data fields was not taken.
    noise_refused: Option<String>,
}

impl PanelState {
    /// The reason the current draft of scheme `scheme` is refused, if it is.
    pub fn draft_error(&self, scheme: usize) -> Option<&str> {
        self.drafts.get(&scheme).map(|d| d.error.as_str())
    }

    /// The rename the name field holds when it is not entered yet (it still has the focus).
    pub fn pending_rename(&self, doc: &Document) -> Option<Command> {
        let scheme = self.selected_scheme;
        let s = doc.schemes.get(scheme)?;
        let name = self.name.pending(scheme, &s.name, &auto_name(&s.params))?;
        Some(Command::RenameScheme { scheme, name })
    }

    /// Enters the name being typed before a click in the scheme list takes the field away
    /// (its command goes first, so that it renames the scheme it was typed for).
    fn enter_typed_name(&mut self, doc: &Document, actions: &mut Vec<Action>) {
        if let Some(c) = self.pending_rename(doc) {
            actions.push(Action::Apply(c));
        }
        self.name = NameDraft::default();
    }
}

use crate::curves::curvature::curvature_ui;
use crate::curves::precise::{PointDraft, coordinates_ui};

/// Shows the whole side panel.
pub fn side_panel_ui(
    ui: &mut Ui,
    doc: &Document,
    cache: &RefineCache,
    state: &mut PanelState,
    selection: &mut Selection,
    actions: &mut Vec<Action>,
) {
    if state.selected_scheme >= doc.schemes.len() {
        state.selected_scheme = 0;
    }
    state
        .drafts
        .retain(|&i, d| doc.schemes.get(i).is_some_and(|s| s.params == d.based_on));
    egui::CollapsingHeader::new("Curves")
        .default_open(true)
        .show(ui, |ui| {
            curves_ui(ui, doc, selection, actions);
            coordinates_ui(ui, doc, selection, &mut state.coordinates, actions);
        });
    // Open where the comb or the plot is on, so that a project showing them opens with them.
    egui::CollapsingHeader::new("Curvature")
        .default_open(doc.view.curvature_comb || doc.view.curvature_plot)
        .show(ui, |ui| {
            let curve = selection
                .active_curve
                .min(doc.curves.len().saturating_sub(1));
            curvature_ui(ui, doc, cache, curve, actions);
        });
    egui::CollapsingHeader::new("Schemes")
        .default_open(true)
        .show(ui, |ui| {
            scheme_list_ui(ui, doc, cache, state, actions);
            ui.separator();
            scheme_editor_ui(ui, doc, cache, state, selection, actions);
        });
    egui::CollapsingHeader::new("Rules")
        .default_open(true)
        .show(ui, |ui| rules_ui(ui, doc, cache, state));
    egui::CollapsingHeader::new("Noisy data")
        .default_open(false)
        .show(ui, |ui| {
            noise_ui(ui, doc, cache, selection, &mut state.noise_refused, actions);
        });
    egui::CollapsingHeader::new("View")
        .default_open(false)
        .show(ui, |ui| view_options_ui(ui, doc, actions));
}

fn curves_ui(ui: &mut Ui, doc: &Document, selection: &mut Selection, actions: &mut Vec<Action>) {
    for (ci, c) in doc.curves.iter().enumerate() {
        ui.horizontal(|ui| {
            let label = format!(
                "{} — {}, {}",
                c.name,
                crate::widgets::count(c.points.len(), "point", "points"),
                if c.closed { "closed" } else { "open" }
            );
            // Cut to the row (the full name on hover), so a long one does not widen the panel.
            if ui
                .add(egui::Button::selectable(selection.active_curve == ci, label).truncate())
                .on_hover_text(format!(
                    "{}\nClicks in the view add points to the active curve",
                    c.name
                ))
                .clicked()
            {
                selection.active_curve = ci;
            }
        });
    }
    let ci = selection
        .active_curve
        .min(doc.curves.len().saturating_sub(1));
    if let Some(c) = doc.curves.get(ci) {
        let mut closed = c.closed;
        if ui.checkbox(&mut closed, "closed polygon").changed() {
            actions.push(Action::Apply(Command::SetClosed { curve: ci, closed }));
        }
    }
    ui.horizontal(|ui| {
        if ui.button("New curve").clicked() {
            actions.push(Action::Apply(Command::AddCurve(Curve {
                name: format!("curve {}", doc.curves.len() + 1),
                ..Curve::default()
            })));
            selection.active_curve = doc.curves.len();
            selection.points.clear();
        }
        if doc.curves.len() > 1 && ui.button("Remove curve").clicked() {
            actions.push(Action::Apply(Command::RemoveCurve { curve: ci }));
            selection.points.clear();
            selection.active_curve = 0;
        }
    });
    ui.label(
        RichText::new(
            "Click: add point · click edge: insert · drag: move · shift: multi-select · \
             drag empty: box select · Del: delete · right-drag/middle-drag: pan · wheel: zoom · F: fit",
        )
        .weak(),
    );
}

fn scheme_list_ui(
    ui: &mut Ui,
    doc: &Document,
    cache: &RefineCache,
    state: &mut PanelState,
    actions: &mut Vec<Action>,
) {
    // The buttons above the list, which grows and shrinks below them: a second click in
    // the same place adds (or removes) again rather than select a scheme.
    ui.horizontal(|ui| {
        if doc.schemes.len() < MAX_SCHEMES && ui.button("Add scheme").clicked() {
            state.enter_typed_name(doc, actions);
            let base = doc
                .schemes
                .get(state.selected_scheme)
                .cloned()
                .unwrap_or_default();
            let n = doc.schemes.len();
            // Named by its settings, and following them until it is renamed.
            actions.push(Action::Apply(Command::AddScheme(ComparedScheme {
                name: auto_name(&base.params),
                color: SCHEME_PALETTE[n % SCHEME_PALETTE.len()],
                visible: true,
                renamed: false,
                ..base
            })));
            state.selected_scheme = n;
        }
        if doc.schemes.len() > 1 && ui.button("Remove scheme").clicked() {
            state.enter_typed_name(doc, actions);
            actions.push(Action::Apply(Command::RemoveScheme {
                scheme: state.selected_scheme,
            }));
            // The one that takes its place, or the one before it when it was the last.
            state.selected_scheme = state
                .selected_scheme
                .min(doc.schemes.len().saturating_sub(2));
        }
    });
    for (si, s) in doc.schemes.iter().enumerate() {
        ui.horizontal(|ui| {
            let mut visible = s.visible;
            if ui
                .checkbox(&mut visible, "")
                .on_hover_text(format!("Show {}", s.name))
                .changed()
            {
                actions.push(Action::Apply(Command::SetSchemeVisible {
                    scheme: si,
                    visible,
                }));
            }
            let mut color =
                Color32::from_rgba_unmultiplied(s.color[0], s.color[1], s.color[2], s.color[3]);
            let r = egui::color_picker::color_edit_button_srgba(
                ui,
                &mut color,
                egui::color_picker::Alpha::Opaque,
            );
            if r.changed() {
                actions.push(Action::Apply(Command::SetSchemeColor {
                    scheme: si,
                    color: color.to_srgba_unmultiplied(),
                }));
            }
            let failed = (0..doc.curves.len())
                .any(|ci| cache.refined(ci, si).is_some_and(|r| r.error.is_some()));
            let mut text = RichText::new(list_name(&s.name));
            if failed {
                text = text.color(ERROR_COLOR);
            }
            if ui
                .add(egui::Button::selectable(state.selected_scheme == si, text).truncate())
                .on_hover_text(format!("{}\n{}", s.name, s.params.describe()))
                .clicked()
            {
                state.enter_typed_name(doc, actions);
                state.selected_scheme = si;
            }
        });
    }
}

fn basis_kind(b: &Basis) -> &'static str {
    match b {
        Basis::Polynomial { .. } => "polynomial",
        Basis::Trig { .. } => "trig",
        Basis::Hyperbolic { .. } => "hyperbolic",
        Basis::TrigAuto => "trig:auto",
    }
}

fn params_ui(
    ui: &mut Ui,
    p: &mut SchemeParams,
    open: bool,
    typed: &TypedCount,
    actions: &mut Vec<Action>,
) -> bool {
    let mut changed = weight_ui(ui, "weight kind", &mut p.weight, actions);
    let r = labelled(ui, "ν", |ui| {
        ui.add(typed.field("ν", &mut p.nu, 1..=MAX_NU))
    })
    .on_hover_text("Half width of the window: 2ν+1 points (odd) or 2ν points (even)");
    track_gesture(&r, actions);
    changed |= r.changed();
    ui.horizontal(|ui| {
        ui.label("window");
        changed |= ui
            .radio_value(&mut p.window, WindowKind::Odd, "odd (2ν+1)")
            .changed();
        changed |= ui
            .radio_value(&mut p.window, WindowKind::Even, "even (2ν)")
            .changed();
    });
    let r = labelled(ui, "arity b", |ui| {
        ui.add(typed.field("the arity b", &mut p.arity, 2..=MAX_ARITY))
    });
    track_gesture(&r, actions);
    changed |= r.changed();
    ui.horizontal(|ui| {
        let l = ui.label("basis");
        let current = basis_kind(&p.basis);
        egui::ComboBox::from_id_salt("basis kind")
            .selected_text(current)
            .show_ui(ui, |ui| {
                for kind in ["polynomial", "trig", "hyperbolic", "trig:auto"] {
                    if ui.selectable_label(kind == current, kind).clicked() && kind != current {
                        p.basis = match kind {
                            "polynomial" => Basis::Polynomial { degree: 1 },
                            "trig" => Basis::Trig {
                                omega: std::f64::consts::FRAC_PI_4,
                            },
                            "hyperbolic" => Basis::Hyperbolic { omega: 0.5 },
                            _ => Basis::TrigAuto,
                        };
                        changed = true;
                    }
                }
            })
            .response
            .labelled_by(l.id);
    });
    let trig = matches!(p.basis, Basis::Trig { .. });
    match &mut p.basis {
        Basis::Polynomial { degree } => {
            let r = labelled(ui, "degree p", |ui| {
                ui.add(typed.field("the degree p", degree, 0..=wlsub_core::basis::MAX_DEGREE))
            });
            track_gesture(&r, actions);
            changed |= r.changed();
        }
        Basis::Trig { omega } | Basis::Hyperbolic { omega } => {
            let range = if trig {
                "in (0, π)"
            } else {
                "above 0, at most 20"
            };
            let r = labelled(ui, "ω", |ui| {
                ui.add(egui::DragValue::new(omega).speed(0.005).max_decimals(6))
            })
            .on_hover_text(format!(
                "Frequency per control-point spacing at level 0, {range}"
            ));
            track_gesture(&r, actions);
            changed |= r.changed();
        }
        Basis::TrigAuto => {
            ui.label(RichText::new("ω = 2π·b^k₀ / N from the closed polygon of N points").weak());
        }
    }
    changed |= robust_ui(ui, "robust mode", &mut p.robust, None);
    // Only open curves have ends: for closed ones the row stands disabled in its place (so
    // toggling "closed polygon" moves nothing below it), unless it holds another choice.
    ui.add_enabled_ui(open || p.ends != Ends::Extrapolate, |ui| {
        ui.horizontal(|ui| {
            let l = ui.label("ends");
            egui::ComboBox::from_id_salt("end condition")
                .selected_text(p.ends.name())
                .show_ui(ui, |ui| {
                    for ends in Ends::ALL {
                        changed |= ui
                            .selectable_value(&mut p.ends, ends, ends.name())
                            .changed();
                    }
                })
                .response
                .labelled_by(l.id)
                .on_hover_text(
                    "How open curves end: extrapolate (half a span past the end points), clamp \
                     (inside the data) or interpolate (through the end points)",
                )
                .on_disabled_hover_text("A closed curve has no ends");
        });
    });
    if p.robust != Robust::None {
        changed |= robust_levels_ui(
            ui,
            "robust levels",
            &mut p.robust_levels,
            MAX_LEVELS,
            typed,
            actions,
        );
    }
    changed
}

fn scheme_editor_ui(
    ui: &mut Ui,
    doc: &Document,
    cache: &RefineCache,
    state: &mut PanelState,
    selection: &Selection,
    actions: &mut Vec<Action>,
) {
    let si = state.selected_scheme;
    let Some(s) = doc.schemes.get(si) else {
        return;
    };
    ui.push_id(("scheme editor", si), |ui| {
        // Cut to one line (the whole name in the list's hover): a long name does not push
        // the rows below down.
        ui.add(
            egui::Label::new(RichText::new(format!("Parameters of {}", list_name(&s.name))).strong())
                .truncate(),
        );
        if let Some(name) = name_ui(ui, si, &s.name, &auto_name(&s.params), &mut state.name) {
            actions.push(Action::Apply(Command::RenameScheme { scheme: si, name }));
        }
        let mut draft = state
            .drafts
            .get(&si)
            .map(|d| d.params.clone())
            .unwrap_or_else(|| s.params.clone());
        let open = doc.curves.iter().any(|c| !c.closed);
        let typed = TypedCount::default();
        if params_ui(ui, &mut draft, open, &typed, actions) {
            if draft == s.params {
                state.drafts.remove(&si);
            } else {
                match Scheme::new(draft.clone()) {
                    Ok(_) => {
                        state.drafts.remove(&si);
                        actions.push(Action::Apply(Command::SetSchemeParams {
                            scheme: si,
                            params: draft,
                        }));
                    }
                    Err(e) => {
                        // This refusal is the one to read now: an older one goes.
                        state.refused = None;
                        state.drafts.insert(
                            si,
                            Draft {
                                based_on: s.params.clone(),
                                params: draft,
                                error: e.to_string(),
                            },
                        );
                    }
                }
            }
        }
        if let Some(d) = state.drafts.get(&si) {
            ui.colored_label(ERROR_COLOR, format!("Not applied: {}", display_text(&d.error)));
            if ui.button("Revert to the last valid setting").clicked() {
                state.drafts.remove(&si);
            }
        }
        let mut levels = s.levels;
        let r = labelled(ui, "levels L", |ui| {
            // No upper range: a value past the limit is refused with the reason, where a range
            // would clamp it without a word.
            ui.add(typed.field("the levels L", &mut levels, 0..=u32::MAX))
        });
        track_gesture(&r, actions);
        // A drag stops at the editor's limit (only typed numbers go past it, to be refused).
        if r.dragged() {
            levels = levels.min(crate::document::MAX_LEVELS);
        }
        if r.changed() && levels != s.levels {
            actions.push(Action::Apply(Command::SetLevels { scheme: si, levels }));
        }
        if let Some(text) = heavy_view_note(doc, s) {
            ui.colored_label(WARNING_COLOR, text);
        }
        let mut k0 = s.start_level;
        let r = labelled(ui, "start level k₀", |ui| {
            ui.add(typed.field("the start level k₀", &mut k0, 0..=MAX_START_LEVEL))
        })
        .on_hover_text("The level of the first step; matters for non-stationary schemes (cosine weight, trig/hyperbolic bases)");
        track_gesture(&r, actions);
        if r.changed() {
            actions.push(Action::Apply(Command::SetStartLevel {
                scheme: si,
                start_level: k0,
            }));
        }
        ui.label(RichText::new(s.params.describe()).weak());
        if s.params.is_non_stationary() {
            ui.label(RichText::new("non-stationary: the rules change with the level"));
        }
        if let Some(m) = typed.message() {
            state.refused = Some(format!("Not applied: {m}"));
        }
        if let Some(msg) = &state.refused {
            ui.colored_label(ERROR_COLOR, msg);
        }
        // Point counts and refinement errors of the active curve.
        let ci = selection.active_curve;
        if let Some(r) = cache.refined(ci, si) {
            if let Some(err) = &r.error {
                ui.colored_label(ERROR_COLOR, format!("Cannot refine: {}", display_text(err)));
            } else {
                let counts: Vec<String> =
                    r.levels().iter().map(|l| l.len().to_string()).collect();
                if !counts.is_empty() {
                    ui.label(format!("points per level: {}", counts.join(", ")));
                }
            }
        }
    });
}

fn rules_ui(ui: &mut Ui, doc: &Document, cache: &RefineCache, state: &PanelState) {
    let si = state.selected_scheme;
    let Some(s) = doc.schemes.get(si) else {
        return;
    };
    let Some(report) = cache.report_of(si) else {
        return;
    };
    ui.add(
        egui::Label::new(RichText::new(format!("Rules of {}", list_name(&s.name))).strong())
            .truncate(),
    );
    if let Some(e) = &report.error {
        ui.colored_label(WARNING_COLOR, display_text(e));
    }
    for level in &report.rules {
        if report.rules.len() > 1 || s.params.is_non_stationary() {
            ui.label(format!("level k = {}", level.level));
        }
        for line in &level.rules {
            ui.label(RichText::new(line).monospace());
        }
    }
    if let Some(mask) = &report.mask {
        let support = mask.coeffs.len();
        let sum: f64 = mask.coeffs.iter().sum();
        ui.label(RichText::new(format!(
            "mask: {support} coefficients a_{}…a_{}, Σa = {:.6} (b = {})",
            mask.start,
            mask.end(),
            sum,
            mask.arity
        )));
    }
    for w in &report.warnings {
        ui.colored_label(WARNING_COLOR, format!("Warning: {}", display_text(w)));
    }
    // What the robust fits of each curve's refinement did (as `wlsub refine` warns).
    for (ci, c) in doc.curves.iter().enumerate() {
        if let Some(w) = cache.refined(ci, si).and_then(|r| r.fallback_warning()) {
            let on = if doc.curves.len() > 1 {
                format!(" on {}", list_name(&c.name))
            } else {
                String::new()
            };
            ui.colored_label(WARNING_COLOR, format!("Warning{on}: {}", display_text(&w)));
        }
    }
}

fn noise_ui(
    ui: &mut Ui,
    doc: &Document,
    cache: &RefineCache,
    selection: &Selection,
    refused: &mut Option<String>,
    actions: &mut Vec<Action>,
) {
    let mut n: NoiseSettings = doc.noise.clone();
    let mut changed = false;
    // Typed numbers outside a field's range are refused with the reason, not clamped.
    let typed = TypedCount::default();
    ui.horizontal(|ui| {
        let l = ui.label("function");
        egui::ComboBox::from_id_salt("sample curve")
            .selected_text(n.curve.name())
            .show_ui(ui, |ui| {
                for c in TestCurve::ALL {
                    changed |= ui.selectable_value(&mut n.curve, c, c.name()).changed();
                }
            })
            .response
            .labelled_by(l.id);
    });
    let r = labelled(ui, "samples", |ui| {
        ui.add(
            typed
                .field("the samples", &mut n.count, 3..=5000)
                .speed(0.2),
        )
    });
    track_gesture(&r, actions);
    changed |= r.changed();
    let r = labelled(ui, "noise σ", |ui| {
        ui.add(
            typed
                .real_field("noise σ", &mut n.sigma, 0.0..=10.0)
                .speed(0.002)
                .max_decimals(4),
        )
    });
    track_gesture(&r, actions);
    changed |= r.changed();
    let r = labelled(ui, "outlier fraction", |ui| {
        ui.add(
            typed
                .real_field("the outlier fraction", &mut n.outlier_fraction, 0.0..=1.0)
                .speed(0.002)
                .max_decimals(3),
        )
    });
    track_gesture(&r, actions);
    changed |= r.changed();
    let r = labelled(ui, "outlier size", |ui| {
        ui.add(
            typed
                .real_field("the outlier size", &mut n.outlier_size, 0.0..=100.0)
                .speed(0.01)
                .max_decimals(3),
        )
    });
    track_gesture(&r, actions);
    changed |= r.changed();
    let r = labelled(ui, "seed", |ui| {
        ui.add(
            typed
                .field("the seed", &mut n.seed, 0..=MAX_TYPED_SEED)
                // A larger seed read from a project is left as it is until one is typed.
                .clamp_existing_to_range(false)
                .speed(0.1),
        )
    });
    track_gesture(&r, actions);
    changed |= r.changed();
    if changed {
        *refused = None;
        actions.push(Action::Apply(Command::SetNoise(n.clone())));
    }
    if let Some(m) = typed.message() {
        *refused = Some(format!("Not applied: {m}"));
    }
    if let Some(m) = refused {
        ui.colored_label(ERROR_COLOR, m.as_str());
    }
    let ci = selection
        .active_curve
        .min(doc.curves.len().saturating_sub(1));
    if ui
        .button("Generate samples")
        .on_hover_text("Replaces the active curve's points by noisy samples of the function")
        .clicked()
    {
        let points = generate_samples(&n);
        actions.push(Action::BeginGesture);
        actions.push(Action::Apply(Command::SetNoise(n.clone())));
        actions.push(Action::Apply(Command::SetCurvePoints {
            curve: ci,
            points,
            closed: n.curve.closed(),
            truth: Some(TrueCurve { curve: n.curve }),
        }));
        actions.push(Action::EndGesture);
        actions.push(Action::FitViews);
    }
    let Some(curve) = doc.curves.get(ci) else {
        return;
    };
    let Some(truth) = &curve.truth else {
        ui.label(
            RichText::new(
                "The active curve has no known true curve; generate samples to measure errors.",
            )
            .weak(),
        );
        return;
    };
    ui.label(format!(
        "Error against the {} (finest level):",
        truth.curve.name()
    ));
    egui::Grid::new("errors").striped(true).show(ui, |ui| {
        ui.label("scheme");
        ui.label("RMSE");
        ui.label("max");
        ui.end_row();
        for (si, s) in doc.schemes.iter().enumerate() {
            ui.label(&s.name);
            match cache.error_of(ci, si) {
                // No refined point to measure (a curve without points).
                Some(e) if e.count == 0 => {
                    ui.label("—").on_hover_text("no refined point to measure");
                    ui.label("—");
                }
                Some(e) => {
                    ui.label(format!("{:.5}", e.rmse));
                    ui.label(format!("{:.5}", e.max));
                }
                // A setting the curve cannot be refined with has no error (its reason is
                // beside the scheme's settings); else it is being measured.
                None if cache.refined(ci, si).is_some_and(|r| r.error.is_some()) => {
                    ui.label("—")
                        .on_hover_text("this scheme cannot refine the curve as it is");
                    ui.label("—");
                }
                None => {
                    ui.label("…");
                    ui.label("…");
                }
            }
            ui.end_row();
        }
    });
    if truth.curve.is_graph() {
        ui.label(RichText::new("measured as |y − g(x)| for x in [0.1, 0.9]").weak());
    } else {
        let ends = if curve.closed {
            ""
        } else {
            ", between the first and the last sample (the end rules carry the curve past them, \
             where the true curve has ended)"
        };
        ui.label(RichText::new(format!("measured as the distance to the true curve{ends}")).weak());
    }
}

fn view_options_ui(ui: &mut Ui, doc: &Document, actions: &mut Vec<Action>) {
    let mut v = doc.view.clone();
    ui.checkbox(&mut v.control_polygon, "control polygon");
    ui.checkbox(&mut v.control_points, "control points");
    ui.checkbox(&mut v.refined_curve, "refined curve");
    ui.checkbox(&mut v.refined_points, "refined points");
    ui.checkbox(&mut v.level_points, "points of each level");
    ui.checkbox(&mut v.true_curve, "true curve (sampled data)");
    ui.horizontal(|ui| {
        ui.radio_value(&mut v.layout, Layout::Overlay, "overlay");
        ui.radio_value(&mut v.layout, Layout::SideBySide, "side by side");
    });
    ui.add_enabled(
        v.layout == Layout::SideBySide,
        egui::Checkbox::new(&mut v.link_cameras, "link cameras"),
    );
    ui.checkbox(&mut v.snap_to_grid, "snap to grid")
        .on_hover_text("Dragged points land on the grid; hold Ctrl to snap for one drag");
    if v != doc.view {
        actions.push(Action::Apply(Command::SetView(v)));
    }
}

/// The points a scheme makes from every curve at its finest level, when that many make the
/// view heavy to draw and drag ("L = 9, b = 3: 413,343 points").
pub const HEAVY_POINTS: u128 = 200_000;

fn heavy_view_note(doc: &Document, s: &ComparedScheme) -> Option<String> {
    let window = s.params.window().ok()?;
    let total: u128 = doc
        .curves
        .iter()
        .map(|c| {
            wlsub_core::curve::refined_len(
                window,
                s.params.arity,
                c.points.len(),
                c.closed,
                s.levels,
            )
        })
        .fold(0, u128::saturating_add);
    (total >= HEAVY_POINTS).then(|| {
        format!(
            "L = {}, b = {}: {} points to draw: dragging may lag",
            s.levels,
            s.params.arity,
            group_thousands(total)
        )
    })
}

/// `413343` as `413,343`.
fn group_thousands(n: u128) -> String {
    let digits = n.to_string();
    let mut out = String::new();
    for (i, c) in digits.chars().enumerate() {
        if i > 0 && (digits.len() - i).is_multiple_of(3) {
            out.push(',');
        }
        out.push(c);
    }
    out
}
