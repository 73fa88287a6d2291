//! The focus wizard's results: the beam, the calibrated laser tool and the
//! sensor-to-laser transform, and the caustic of every orientation with its
//! fitted hyperbola.

use egui::{Button, Grid, RichText, Vec2};

use super::{SPEC, Step, Todo};
use crate::panels::wizard::plots::caustic;
use crate::panels::wizard::reports::FocusView;
use crate::panels::wizard::{
    Acceptance, Do, WizardStep, column, illustrate, iteration_grid, step_header, tool_grid, um_row,
};
use crate::ui::panel::PanelContext;
use crate::ui::theme::Palette;
use crate::ui::widgets::{muted, num};

pub(super) fn result_step(
    ui: &mut egui::Ui,
    cx: &mut PanelContext<'_>,
    s: Step,
    v: &FocusView,
    outcome: &Acceptance,
    todo: &mut Todo,
) {
    let p = cx.palette;
    step_header(
        ui,
        &p,
        s.number(),
        "Result",
        "The beam as the 0° caustic shows it, the calibrated laser tool, and where the focus lies in the sensor frame.",
    );
    outcome.accept_row(
        ui,
        cx,
        &SPEC,
        v.calibrated,
        true,
        Some(("Next: caustic per orientation", Step::Plots)),
        todo,
    );
    ui.add_space(8.0);
    ui.horizontal_top(|ui| {
        ui.vertical(|ui| {
            ui.set_width(300.0);
            ui.label(RichText::new("Beam").strong());
            Grid::new("focus-beam")
                .num_columns(3)
                .spacing([12.0, 3.0])
                .striped(true)
                .show(ui, |ui| {
                    let row = |ui: &mut egui::Ui, name: &str, value: String, unit: &str| {
                        muted(ui, &p, name);
                        ui.label(RichText::new(value).monospace().strong());
                        muted(ui, &p, unit);
                        ui.end_row();
                    };
                    row(ui, "Waist d0 (D4σ)", num(v.beam.d0_um, 1), "µm");
                    row(ui, "Rayleigh length zR", num(v.beam.rayleigh_mm, 3), "mm");
                    row(ui, "Beam quality M²", num(v.beam.m2, 2), "");
                    row(ui, "Divergence Θ", num(v.beam.theta_mrad, 1), "mrad");
                    row(ui, "Focus z0", num(v.beam.z0_mm, 3), "mm");
                    row(ui, "σ of z0", num(v.beam.z0_sigma_um, 1), "µm");
                });
            illustrate::beam_waist(ui, &p, Vec2::new(300.0, 150.0));
            muted(
                ui,
                &p,
                format!(
                    "{} pulses at {:.0} W, {:.1} s emission; {} moves, {:.1} s.",
                    v.pulses, v.power_w, v.laser_on_s, v.moves, v.robot_time_s
                ),
            );
        });
        ui.add_space(14.0);
        ui.vertical(|ui| {
            ui.label(RichText::new("Laser tool").strong());
            tool_grid(
                ui,
                &p,
                "focus-tools",
                &[
                    ("Assumed", Some(v.assumed)),
                    ("Calibrated", Some(v.calibrated)),
                    ("Simulator truth", v.truth),
                ],
            );
            Grid::new("focus-um")
                .num_columns(5)
                .spacing([14.0, 3.0])
                .show(ui, |ui| {
                    ui.label("");
                    for h in ["x", "y", "z (beam)", ""] {
                        ui.label(RichText::new(h).color(p.muted));
                    }
                    ui.end_row();
                    um_row(ui, &p, "Correction V", &v.correction_um, 1);
                    um_row(ui, &p, "Predicted σ", &v.sigma_um, 1);
                    if let Some(e) = v.error_um {
                        um_row(ui, &p, "Error vs truth", &e, 1);
                    }
                });
            ui.add_space(6.0);
            ui.label(
                RichText::new("Sensor-to-laser transform (the focus in the sensor frame)").strong(),
            );
            tool_grid(
                ui,
                &p,
                "focus-s2l",
                &[
                    ("Calibrated", Some(v.sensor_to_laser)),
                    ("Simulator truth", v.true_sensor_to_laser),
                ],
            );
            let sensor_calibrated = cx.live.assumed_tools.is_some_and(|a| {
                let t = a.sensor.to_array();
                (0..6).any(|i| (t[i] - v.sensor_tool[i]).abs() > 1e-9)
            });
            muted(
                ui,
                &p,
                format!(
                    "inverse(sensor tool) : laser tool, with the {} sensor tool.",
                    if sensor_calibrated {
                        "calibrated"
                    } else {
                        "assumed (not calibrated)"
                    }
                ),
            );
            ui.add_space(4.0);
            if v.iterations.len() > 1 {
                ui.label(RichText::new("V per iteration").strong());
                iteration_grid(ui, &p, "focus-iterations", &v.iterations);
            } else if let Some(it) = v.iterations.first() {
                muted(
                    ui,
                    &p,
                    format!(
                        "One estimate (iteration 1): V and σ as above, {}.",
                        if it.settled { "settled" } else { "not settled" }
                    ),
                );
            }
            for s in &v.skipped {
                muted(ui, &p, format!("Left out (the robot cannot take it): {s}"));
            }
        });
    });
}

pub(super) fn plots_step(
    ui: &mut egui::Ui,
    p: &Palette,
    s: Step,
    v: &FocusView,
    selected: &mut usize,
    todo: &mut Todo,
) {
    step_header(
        ui,
        p,
        s.number(),
        "Caustic per orientation",
        "Measured D4σ diameters (the oblique section divided out) with the fitted hyperbola; the dashed line marks z0, the band ±zR.",
    );
    if v.caustics.is_empty() {
        muted(ui, p, "No caustic was measured.");
        return;
    }
    *selected = (*selected).min(v.caustics.len() - 1);
    ui.horizontal_wrapped(|ui| {
        muted(ui, p, "Orientation");
        for (i, c) in v.caustics.iter().enumerate() {
            if ui
                .add(Button::selectable(*selected == i, c.title()))
                .clicked()
            {
                *selected = i;
            }
        }
    });
    let c = &v.caustics[*selected];
    let plot_h = (ui.available_height() - 80.0).clamp(260.0, 420.0);
    ui.horizontal_top(|ui| {
        let w = (ui.available_width() - 330.0).max(380.0);
        column(ui, w, |ui| {
            caustic(ui, p, "focus-caustic", &c.curve, plot_h);
        });
        ui.add_space(10.0);
        ui.vertical(|ui| {
            Grid::new("focus-caustics").num_columns(4).striped(true).spacing([10.0, 3.0]).show(ui, |ui| {
                for h in ["", "z0 (mm)", "d0 (µm)", "M²"] {
                    ui.label(RichText::new(h).color(p.muted));
                }
                ui.end_row();
                for (i, k) in v.caustics.iter().enumerate() {
                    let t = RichText::new(k.title());
                    ui.label(if i == *selected { t.strong().color(p.info) } else { t });
                    ui.label(RichText::new(format!("{:.3} ± {:.0} µm", k.z0.0, k.z0.1)).monospace());
                    ui.label(RichText::new(num(k.d0_um, 1)).monospace());
                    ui.label(RichText::new(num(k.m2, 2)).monospace());
                    ui.end_row();
                }
            });
            muted(
                ui,
                p,
                format!(
                    "{}: {} planes, {} within one Rayleigh length (ISO 11146: ≥ 10, ≥ 5); waist centroid ({}, {}) mm.",
                    c.title(),
                    c.planes.0,
                    c.planes.1,
                    num(c.centroid_mm[0], 3),
                    num(c.centroid_mm[1], 3)
                ),
            );
        });
    });
    if ui.button("Next: accept and save").clicked() {
        todo.push(Do::Show(Step::Save));
    }
}
