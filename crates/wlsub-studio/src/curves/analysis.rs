//! The analysis section of the panel: the basic limit function of the selected scheme (an
//! egui_plot) and what is known of its smoothness.

use egui::{RichText, Ui};
use egui_plot::{Line, Plot, PlotPoints};
use wlsub_core::Robust;

use crate::curves::cache::RefineCache;
use crate::document::Document;
use crate::widgets::{WARNING_COLOR, analysis_slot_ui, display_text};

/// Shows the analysis of scheme `scheme`.
pub fn analysis_ui(ui: &mut Ui, doc: &Document, cache: &RefineCache, scheme: usize) {
    let Some(s) = doc.schemes.get(scheme) else {
        return;
    };
    egui::CollapsingHeader::new("Analysis")
        .default_open(true)
        .show(ui, |ui| {
            ui.label(RichText::new(format!("Basic limit function of {}", s.name)).strong());
            let Some(report) = cache.report_of(scheme) else {
                return;
            };
            match &report.basic_limit {
                Some(Ok(points)) => {
                    let color = egui::Color32::from_rgb(s.color[0], s.color[1], s.color[2]);
                    Plot::new(("basic limit function", scheme))
                        .height(160.0)
                        .allow_scroll(false)
                        .allow_drag(false)
                        .allow_zoom(false)
                        .show(ui, |plot| {
                            plot.line(
                                Line::new("φ", PlotPoints::from_iter(points.iter().copied()))
                                    .color(color),
                            );
                        });
                    if s.params.is_non_stationary() {
                        ui.label(RichText::new(format!(
                            "non-stationary: φ of the scheme started at level k₀ = {}",
                            s.start_level
                        )));
                    }
                    if s.params.robust != Robust::None {
                        ui.label(RichText::new(
                            "robust refitting is nonlinear; φ is that of the plain scheme",
                        ));
                    }
                }
                Some(Err(e)) => {
                    ui.colored_label(WARNING_COLOR, display_text(e));
                }
                None => {}
            }
            // A non-stationary scheme's curve has the smoothness of its stationary limit,
            // which the levels approach: that first, as `wlsub analyze` gives it.
            if let Some(limit) = &report.limit_analysis {
                ui.label(
                    RichText::new("The limit curve (the stationary limit the levels approach):")
                        .strong(),
                );
                analysis_slot_ui(ui, limit, None, Some("analysing…"), |l| l);
            }
            let heading = s.params.is_non_stationary().then(|| {
                RichText::new(format!(
                    "The rules of level k₀ = {} alone, as a stationary scheme:",
                    s.start_level
                ))
                .strong()
            });
            let waiting = report.mask.is_some().then_some("analysing the mask…");
            analysis_slot_ui(ui, &report.analysis, heading, waiting, |l| l);
        });
}
