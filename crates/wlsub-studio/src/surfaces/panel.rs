//! The side panel of the surface workspace: the control net, the compared surface schemes and
//! their parameters, rules and analysis.

use egui::{Color32, RichText, Ui};
use wlsub_core::window::MAX_ARITY;
use wlsub_core::{Combine, Robust, SurfaceFit, WindowKind};

use crate::action::Action;
use crate::coordinates::{CoordinateDraft, coordinate_fields, empty_fields};
use crate::document::{
    Command, ComparedSurfaceScheme, Document, MAX_START_LEVEL, MAX_SURFACE_LEVELS, MAX_SURFACE_NU,
    MeshRecipe, NetKind, check_surface_scheme, surface_auto_name,
};
use crate::surfaces::cache::{SurfaceCache, wire_stride};
use crate::widgets::analysis_slot_ui;
use crate::widgets::{
    ERROR_COLOR, NameDraft, TypedCount, WARNING_COLOR, display_text, labelled, list_name, name_ui,
    robust_levels_ui, robust_ui, track_gesture, weight_ui,
};

/// Panel state of the surface editor.
#[derive(Clone, Debug, Default)]
pub struct SurfacePanelState {
    /// The scheme shown in the editor.
    pub selected: usize,
    /// A setting being edited that is refused: (scheme, the scheme it was based on, the draft,
    /// why it is refused).
    draft: Option<(usize, ComparedSurfaceScheme, ComparedSurfaceScheme, String)>,
    /// Turn exported surfaces over (an export option, not an edit).
    pub flip_normals: bool,
    /// The typed name of the selected scheme.
    pub name: NameDraft,
    /// The selected control vertex (of the mesh when there is one, of the net otherwise),
    /// whose coordinates the panel shows: clicked or dragged in a view.
    pub vertex: Option<usize>,
    /// The typed coordinates of the selected vertex.
    pub coordinates: CoordinateDraft<3>,
}

impl SurfacePanelState {
    /// The selected vertex's typed coordinates when they are not entered yet (a field still
    /// has the focus): applied before a save, a quit or a menu action, as the curves' are.
    pub fn pending_vertex_move(&self, doc: &Document) -> Option<Command> {
        let index = self.vertex?;
        let p = *doc.surfaces.control_points().get(index)?;
        let position = self.coordinates.pending(vertex_key(doc, index), p)?;
        Some(Command::SetSurfacePoint {
            index,
            position,
            mesh: doc.surfaces.mesh.is_some(),
        })
    }

    /// The rename the name field holds when it is not entered yet (it still has the focus).
    pub fn pending_rename(&self, doc: &Document) -> Option<Command> {
        let scheme = self.selected;
        let s = doc.surfaces.schemes.get(scheme)?;
        let name = self
            .name
            .pending(scheme, &s.name, &surface_auto_name(&s.params))?;
        Some(Command::SetSurfaceScheme {
            scheme,
            value: ComparedSurfaceScheme { name, ..s.clone() },
        })
    }
}

/// What names the selected vertex's typed texts: whether it is a mesh's, and its index.
fn vertex_key(doc: &Document, index: usize) -> (usize, usize) {
    (usize::from(doc.surfaces.mesh.is_some()), index)
}

/// The x/y/z fields of the selected control vertex: Enter or leaving a field puts the vertex
/// there, one undo step.
fn vertex_coordinates_ui(
    ui: &mut Ui,
    doc: &Document,
    state: &mut SurfacePanelState,
    actions: &mut Vec<Action>,
) {
    let sd = &doc.surfaces;
    let Some((index, p)) = state
        .vertex
        .and_then(|i| sd.control_points().get(i).map(|&p| (i, p)))
    else {
        state.vertex = None;
        state.coordinates.clear();
        // The label line says how to pick one, over the fields in their place.
        empty_fields(
            ui,
            "click a vertex in a view to type its position",
            ["x", "y", "z"],
            "Click a vertex in a view to type its position",
        );
        return;
    };
    // Named by a net's row and column, or a mesh's vertex number as the OBJ file and the
    // messages count it (from 1).
    let label = match &sd.mesh {
        Some(_) => format!("vertex {}", index + 1),
        None => format!(
            "vertex ({}, {})",
            index / sd.net.cols.max(1),
            index % sd.net.cols.max(1)
        ),
    };
    let key = vertex_key(doc, index);
    if let Some(position) = coordinate_fields(
        ui,
        "vertex coordinate",
        &label,
        ["x", "y", "z"],
        key,
        p,
        &mut state.coordinates,
    ) {
        actions.push(Action::Apply(Command::SetSurfacePoint {
            index,
            position,
            mesh: sd.mesh.is_some(),
        }));
    }
}

/// The side panel of the surface workspace.
pub fn surface_panel_ui(
    ui: &mut Ui,
    doc: &Document,
    cache: &SurfaceCache,
    state: &mut SurfacePanelState,
    actions: &mut Vec<Action>,
) {
    let sd = &doc.surfaces;
    if state.selected >= sd.schemes.len() {
        state.selected = 0;
    }
    egui::CollapsingHeader::new("Control net or mesh")
        .default_open(true)
        .show(ui, |ui| {
            let net = &sd.net;
            if let Some(mesh) = &sd.mesh {
                ui.label(format!(
                    "mesh {}: {}, {}",
                    mesh.name,
                    crate::widgets::count(mesh.vertices.len(), "vertex", "vertices"),
                    crate::widgets::count(mesh.faces.len(), "face", "faces")
                ));
                // Above the buttons that replace the control: a field left by clicking one
                // enters its number into the vertex it was typed for, before the replacement.
                vertex_coordinates_ui(ui, doc, state, actions);
                if ui
                    .button(format!("use the {}x{} net instead", net.rows, net.cols))
                    .on_hover_text(
                        "Replaces the mesh by the net, and robust fits by plain ones (nets have \
                         none); Ctrl+Z brings them back",
                    )
                    .clicked()
                {
                    actions.push(Action::Apply(Command::SetNet(net.clone())));
                    actions.push(Action::FitViews);
                }
            } else {
                ui.label(format!("{} — {}×{} vertices", net.name, net.rows, net.cols));
                vertex_coordinates_ui(ui, doc, state, actions);
            }
            ui.horizontal_wrapped(|ui| {
                ui.label("mesh:");
                for (recipe, label) in MeshRecipe::MENU {
                    if ui.button(label).clicked()
                        && let Ok(cage) = recipe.cage()
                    {
                        actions.push(Action::Apply(Command::SetMesh(Box::new(cage))));
                        actions.push(Action::FitViews);
                    }
                }
            });
            if sd.mesh.is_some() {
                return;
            }
            let mut n = net.clone();
            let mut changed = ui.checkbox(&mut n.wrap_u, "closed in u (rows)").changed();
            changed |= ui
                .checkbox(&mut n.wrap_v, "closed in v (columns)")
                .changed();
            if changed {
                actions.push(Action::Apply(Command::SetNet(n)));
            }
            ui.horizontal_wrapped(|ui| {
                ui.label("example:");
                for kind in NetKind::ALL {
                    if ui.button(kind.label()).clicked() {
                        actions.push(Action::Apply(Command::SetNet(kind.net())));
                        actions.push(Action::FitViews);
                    }
                }
            });
        });
    egui::CollapsingHeader::new("Surface schemes")
        .default_open(true)
        .show(ui, |ui| {
            scheme_list_ui(ui, doc, cache, state, actions);
            ui.separator();
            scheme_editor_ui(ui, doc, cache, state, actions);
        });
    egui::CollapsingHeader::new("Surface rules")
        .default_open(true)
        .show(ui, |ui| surface_rules_ui(ui, doc, cache, state.selected));
    egui::CollapsingHeader::new("Export")
        .default_open(true)
        .show(ui, |ui| {
            ui.checkbox(&mut state.flip_normals, "flip normals")
                .on_hover_text(
                    "Exports face outward (closed surfaces and tubes) or up (open sheets), \
                     wound counter-clockwise about their normals; this turns them over.",
                );
        });
    egui::CollapsingHeader::new("3D view")
        .default_open(true)
        .show(ui, |ui| {
            let mut v = sd.view.clone();
            ui.checkbox(&mut v.shaded, "shaded surface");
            let stride = cache
                .result(state.selected)
                .and_then(|r| r.grid())
                .map_or(1, |(r, c)| wire_stride(r, c));
            let wire = if stride > 1 {
                format!(
                    "wireframe (every {} grid line)",
                    crate::widgets::ordinal(stride)
                )
            } else {
                "wireframe".to_owned()
            };
            ui.checkbox(&mut v.wireframe, wire);
            ui.checkbox(&mut v.control_net, "control net");
            ui.checkbox(&mut v.link_cameras, "link cameras");
            if v != sd.view {
                actions.push(Action::Apply(Command::SetSurfaceView(v)));
            }
        });
}

fn scheme_list_ui(
    ui: &mut Ui,
    doc: &Document,
    cache: &SurfaceCache,
    state: &mut SurfacePanelState,
    actions: &mut Vec<Action>,
) {
    for (i, s) in doc.surfaces.schemes.iter().enumerate() {
        ui.horizontal(|ui| {
            let mut v = s.clone();
            if ui
                .checkbox(&mut v.visible, "")
                .on_hover_text("Show")
                .changed()
            {
                actions.push(Action::Apply(Command::SetSurfaceScheme {
                    scheme: i,
                    value: v.clone(),
                }));
            }
            let mut c =
                Color32::from_rgba_unmultiplied(s.color[0], s.color[1], s.color[2], s.color[3]);
            if egui::color_picker::color_edit_button_srgba(
                ui,
                &mut c,
                egui::color_picker::Alpha::Opaque,
            )
            .changed()
            {
                v.color = c.to_srgba_unmultiplied();
                actions.push(Action::Apply(Command::SetSurfaceScheme {
                    scheme: i,
                    value: v,
                }));
            }
            let failed = cache.result(i).is_some_and(|r| r.error.is_some());
            let mut t = RichText::new(list_name(&s.name));
            if failed {
                t = t.color(ERROR_COLOR);
            }
            if ui
                .add(egui::Button::selectable(state.selected == i, t).truncate())
                .on_hover_text(format!("{}\n{}", s.name, s.params.describe()))
                .clicked()
            {
                if let Some(c) = state.pending_rename(doc) {
                    actions.push(Action::Apply(c));
                }
                state.name = NameDraft::default();
                state.selected = i;
            }
        });
    }
}

fn scheme_editor_ui(
    ui: &mut Ui,
    doc: &Document,
    cache: &SurfaceCache,
    state: &mut SurfacePanelState,
    actions: &mut Vec<Action>,
) {
    let i = state.selected;
    let Some(s) = doc.surfaces.schemes.get(i) else {
        return;
    };
    // A draft of another scheme, or of a scheme that changed since (undo), is dropped.
    if state
        .draft
        .as_ref()
        .is_some_and(|(d, based_on, _, _)| *d != i || based_on != s)
    {
        state.draft = None;
    }
    let mut v = match &state.draft {
        Some((_, _, draft, _)) => draft.clone(),
        None => s.clone(),
    };
    let auto = surface_auto_name(&s.params);
    if let Some(name) = name_ui(ui, i, &s.name, &auto, &mut state.name) {
        actions.push(Action::Apply(Command::SetSurfaceScheme {
            scheme: i,
            value: ComparedSurfaceScheme { name, ..s.clone() },
        }));
    }
    let before = v.clone();
    let typed = TypedCount::default();
    ui.push_id(("surface editor", i), |ui| {
        surface_params_ui(ui, &mut v, doc.surfaces.mesh.is_some(), &typed, actions);
    });
    if let Some(m) = typed.message() {
        // With the reasons of the settings the draft still holds refused.
        let m = match check_surface_scheme(&v, doc.surfaces.mesh.is_some()) {
            Err(others) if v != *s => format!("{m}; {others}"),
            _ => m,
        };
        state.draft = Some((i, s.clone(), v.clone(), m));
    }
    if v != before {
        if v == *s {
            state.draft = None;
        } else {
            match check_surface_scheme(&v, doc.surfaces.mesh.is_some()) {
                Ok(()) => {
                    state.draft = None;
                    actions.push(Action::Apply(Command::SetSurfaceScheme {
                        scheme: i,
                        value: v,
                    }));
                }
                Err(e) => state.draft = Some((i, s.clone(), v, e)),
            }
        }
    }
    if let Some((_, _, _, e)) = &state.draft {
        ui.colored_label(ERROR_COLOR, format!("Not applied: {}", display_text(e)));
        if ui.button("Revert to the last valid setting").clicked() {
            state.draft = None;
        }
    }
    ui.label(RichText::new(s.params.describe()).weak());
    if let Some(r) = cache.result(i) {
        if let Some(e) = &r.error {
            ui.colored_label(ERROR_COLOR, format!("Cannot refine: {}", display_text(e)));
        }
        for w in r
            .warning
            .iter()
            .chain(r.folded.iter().chain(&r.size).filter(|_| r.has_mesh()))
        {
            ui.colored_label(WARNING_COLOR, format!("Warning: {}", display_text(w)));
        }
        // The grid of the surface on show, which is the last good one when this setting cannot
        // refine: not this setting's.
        if let Some((rows, cols)) = r.grid().filter(|_| r.error.is_none()) {
            ui.label(format!(
                "refined grid: {rows}×{cols} = {} vertices",
                rows * cols
            ));
        } else if let Some(m) = r.mesh_surface().filter(|_| r.error.is_none()) {
            let fine = m.refinement().finest();
            ui.label(format!(
                "refined mesh: {}, {}",
                crate::widgets::count(fine.vertices().len(), "vertex", "vertices"),
                crate::widgets::count(fine.face_count(), "face", "faces")
            ));
        }
    }
    ui.label(
        RichText::new(format!(
            "refine {:.2} ms",
            cache.last_update_time().as_secs_f64() * 1e3
        ))
        .weak(),
    );
}

/// The rules of the selected surface scheme: `b²` matrices of `m × m` weights, exact where
/// they are rational, and the warnings.
fn surface_rules_ui(ui: &mut Ui, doc: &Document, cache: &SurfaceCache, scheme: usize) {
    let (Some(s), Some(report)) = (doc.surfaces.schemes.get(scheme), cache.report(scheme)) else {
        return;
    };
    ui.add(
        egui::Label::new(RichText::new(format!("Rules of {}", list_name(&s.name))).strong())
            .truncate(),
    );
    if let Some(e) = &report.error {
        ui.colored_label(WARNING_COLOR, display_text(e));
        return;
    }
    let m = report.nodes.len();
    let nodes: Vec<String> = report.nodes.iter().map(i64::to_string).collect();
    ui.label(RichText::new(format!(
        "{} rules of {m}×{m} weights, row λ and column δ over the nodes {}{}",
        report.rules.len(),
        nodes.join(", "),
        if s.params.curve.is_non_stationary() {
            format!(", level k = {}", report.level)
        } else {
            String::new()
        }
    )));
    for rule in &report.rules {
        let factor = if rule.factor.is_empty() {
            String::new()
        } else {
            format!("  {} ×", rule.factor)
        };
        let text = format!("{}:{factor}\n{}", rule.offset, rule.grid_lines().join("\n"));
        ui.label(RichText::new(text).monospace());
    }
    for w in &report.warnings {
        ui.colored_label(WARNING_COLOR, format!("Warning: {}", display_text(w)));
    }
    match &report.analysis {
        Some(slot) => {
            ui.label(RichText::new("The curve rule of each direction:").strong());
            analysis_slot_ui(ui, slot, None, Some("analysing…"), |l| display_text(&l));
        }
        None => {
            ui.label(
                RichText::new(
                    "The smoothness analysis covers tensor products (the curve rule of each direction).",
                )
                .weak(),
            );
        }
    }
}

/// The settings of one surface scheme; `mesh` when it refines a mesh (robust fits are for
/// meshes, not for grid nets).
fn surface_params_ui(
    ui: &mut Ui,
    s: &mut ComparedSurfaceScheme,
    mesh: bool,
    typed: &TypedCount,
    actions: &mut Vec<Action>,
) {
    let p = &mut s.params;
    ui.horizontal(|ui| {
        ui.label("fit");
        ui.radio_value(&mut p.fit, SurfaceFit::Total, "total degree");
        if ui
            .radio_value(&mut p.fit, SurfaceFit::Tensor, "tensor product")
            .changed()
        {
            // Radial weights are for total-degree fits; a tensor product multiplies the two
            // directions' weights.
            p.combine = Combine::Product;
        }
    });
    ui.add_enabled_ui(p.fit == SurfaceFit::Total, |ui| {
        ui.horizontal(|ui| {
            ui.label("weights");
            ui.radio_value(&mut p.combine, Combine::Product, "product w(dx)w(dy)");
            ui.radio_value(&mut p.combine, Combine::Radial, "radial w(|d|)");
        });
    });
    let c = &mut p.curve;
    weight_ui(ui, "surface weight", &mut c.weight, actions);
    let r = labelled(ui, "surface ν", |ui| {
        // No upper range, as for the levels: a value past the limit says why it is not applied.
        ui.add(typed.field("ν", &mut c.nu, 0..=usize::MAX))
    })
    .on_hover_text(format!(
        "Half width of the window along each axis: 2ν+1 (odd) or 2ν (even) nodes; 1 to \
         {MAX_SURFACE_NU}"
    ));
    track_gesture(&r, actions);
    ui.horizontal(|ui| {
        ui.label("window");
        ui.radio_value(&mut c.window, WindowKind::Odd, "odd");
        ui.radio_value(&mut c.window, WindowKind::Even, "even");
    });
    let r = labelled(ui, "surface arity b", |ui| {
        ui.add(typed.field("the arity b", &mut c.arity, 2..=MAX_ARITY))
    });
    track_gesture(&r, actions);
    let mut degree = c.basis.degree().unwrap_or(1);
    let r = labelled(ui, "surface degree p", |ui| {
        ui.add(typed.field(
            "the degree p",
            &mut degree,
            0..=wlsub_core::basis::MAX_DEGREE,
        ))
    });
    track_gesture(&r, actions);
    if r.changed() {
        c.basis = wlsub_core::Basis::Polynomial { degree };
    }
    if mesh || c.robust != Robust::None {
        robust_ui(
            ui,
            "surface robust mode",
            &mut c.robust,
            Some("Refit each neighbourhood with weights that discount outliers (noisy scans)"),
        );
    }
    if c.robust != Robust::None {
        robust_levels_ui(
            ui,
            "surface robust levels",
            &mut c.robust_levels,
            MAX_SURFACE_LEVELS,
            typed,
            actions,
        );
    }
    let r = labelled(ui, "surface levels", |ui| {
        // No upper range: a value past the limit becomes a draft that says why it is not
        // applied, where a range would clamp it without a word.
        ui.add(typed.field("the surface levels", &mut s.levels, 0..=u32::MAX))
    })
    .on_hover_text(format!(
        "0 to {MAX_SURFACE_LEVELS} levels; each makes 4 times the points"
    ));
    track_gesture(&r, actions);
    let r = labelled(ui, "surface start level k₀", |ui| {
        ui.add(typed.field("the start level k₀", &mut s.start_level, 0..=u32::MAX))
    })
    .on_hover_text(format!(
        "The level of the first step, 0 to {MAX_START_LEVEL}; matters for non-stationary weights \
         (cosine)"
    ));
    track_gesture(&r, actions);
}
