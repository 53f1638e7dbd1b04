//! The right-click menu of a 2D view: delete, insert or add a point where it was opened, open
//! or close the polygon, clear the selection, fit the view.

use super::pick::append_index;
use super::{Hit, Selection};
use crate::action::Action;
use crate::document::{Command, Document};

pub(super) fn context_menu_ui(
    ui: &mut egui::Ui,
    doc: &Document,
    target: Option<Hit>,
    selection: &mut Selection,
    actions: &mut Vec<Action>,
) {
    match target {
        Some(Hit::Point { curve, index }) => {
            let many = selection.points.len() > 1 && selection.points.contains(&(curve, index));
            let label = if many {
                format!("Delete {} selected points", selection.points.len())
            } else {
                format!("Delete point P{index}")
            };
            if ui.button(label).clicked() {
                let points = if many {
                    selection.points.iter().copied().collect()
                } else {
                    vec![(curve, index)]
                };
                actions.push(Action::Apply(Command::DeletePoints { points }));
                selection.points.clear();
                ui.close();
            }
        }
        Some(Hit::Edge { curve, index, at }) if ui.button("Insert point here").clicked() => {
            actions.push(Action::Apply(Command::InsertPoint {
                curve,
                index: index + 1,
                position: at,
            }));
            ui.close();
        }
        Some(Hit::Empty { at }) if ui.button("Add point here").clicked() => {
            let curve = selection
                .active_curve
                .min(doc.curves.len().saturating_sub(1));
            actions.push(Action::Apply(Command::InsertPoint {
                curve,
                index: append_index(doc, curve, at),
                position: at,
            }));
            ui.close();
        }
        _ => {}
    }
    let curve = match target {
        Some(Hit::Point { curve, .. } | Hit::Edge { curve, .. }) => curve,
        _ => selection.active_curve,
    };
    if let Some(c) = doc.curves.get(curve) {
        let label = if c.closed {
            "Open the polygon"
        } else {
            "Close the polygon"
        };
        if ui.button(label).clicked() {
            actions.push(Action::Apply(Command::SetClosed {
                curve,
                closed: !c.closed,
            }));
            ui.close();
        }
    }
    if !selection.points.is_empty() && ui.button("Clear selection").clicked() {
        selection.points.clear();
        ui.close();
    }
    if ui.button("Fit to view").clicked() {
        actions.push(Action::FitViews);
        ui.close();
    }
}
