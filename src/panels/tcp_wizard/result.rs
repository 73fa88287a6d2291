//! The sensor wizard's results: V, σ and the calibrated tool, the eq. 7
//! error table, and the verification like Fig. 4.

use egui::{Grid, RichText, Vec2};

use super::{SPEC, Step, Todo, to_verification};
use crate::backend::tcp::TcpMethod;
use crate::panels::wizard::plots::{fig4, fig4_legend};
use crate::panels::wizard::reports::TcpView;
use crate::panels::wizard::{
    Acceptance, Do, WizardStep, column, illustrate, iteration_grid, step_header, tool_grid, um_row,
};
use crate::ui::panel::PanelContext;
use crate::ui::theme::{Palette, Status};
use crate::ui::widgets::{muted, pill};

pub(super) fn result_step(
    ui: &mut egui::Ui,
    cx: &mut PanelContext<'_>,
    s: Step,
    v: &TcpView,
    outcome: &Acceptance,
    todo: &mut Todo,
) {
    let p = cx.palette;
    step_header(
        ui,
        &p,
        s.number(),
        "Result",
        "The correction V of the assumed TCP, its predicted σ, and the calibrated tool. Accept it into the cell, or iterate.",
    );
    outcome.accept_row(ui, cx, &SPEC, v.calibrated, true, to_verification(v), todo);
    ui.add_space(8.0);
    ui.horizontal_top(|ui| {
        let left = (ui.available_width() * 0.55).max(420.0);
        column(ui, left, |ui| {
            tool_grid(
                ui,
                &p,
                "tcp-result-tools",
                &[
                    ("Assumed", Some(v.assumed)),
                    ("Calibrated", Some(v.calibrated)),
                    ("Simulator truth", v.truth),
                ],
            );
            ui.add_space(6.0);
            Grid::new("tcp-result-um")
                .num_columns(5)
                .spacing([14.0, 3.0])
                .show(ui, |ui| {
                    ui.label("");
                    for h in ["x", "y", "z", ""] {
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
            ui.label(RichText::new("V per iteration").strong());
            iteration_grid(ui, &p, "tcp-iterations", &v.iterations);
            if let Some(b) = v.best {
                muted(
                    ui,
                    &p,
                    format!(
                        "{} of {} planned poses used ({} of {} candidates reachable), χ² = {:.1} / {} dof{}.",
                        b.poses_used,
                        b.planned,
                        b.candidates.1,
                        b.candidates.0,
                        b.chi2.0,
                        b.chi2.1,
                        if b.flagged > 0 {
                            format!(", {} left out as bad measurements", b.flagged)
                        } else {
                            String::new()
                        }
                    ),
                );
            }
        });
        ui.add_space(12.0);
        ui.vertical(|ui| {
            ui.label(RichText::new("Error table (eq. 7)").strong());
            error_table(ui, &p, v);
            ui.add_space(4.0);
            illustrate::tcp_vector(ui, &p, Vec2::new(300.0, 150.0), v.correction_um);
        });
    });
}

/// Table 1 for the run's angles and noise: the chosen rows highlighted.
fn error_table(ui: &mut egui::Ui, p: &Palette, v: &TcpView) {
    Grid::new("tcp-error-table")
        .num_columns(6)
        .striped(true)
        .spacing([12.0, 3.0])
        .show(ui, |ui| {
            for h in ["About", "Method", "θ", "ΔVx", "ΔVy", "ΔVz"] {
                ui.label(RichText::new(h).color(p.muted));
            }
            ui.end_row();
            // A rotation that gives no component by a method has no row.
            for r in v
                .table
                .iter()
                .filter(|r| r.d_um.iter().any(Option::is_some))
            {
                ui.label(&r.axis);
                ui.label(r.method);
                ui.label(format!("{:.0}°", r.theta_deg));
                for i in 0..3 {
                    let text = r.d_um[i].map_or_else(|| "—".to_owned(), |x| format!("±{x:.1}"));
                    let t = RichText::new(text).monospace();
                    ui.label(if r.chosen[i] {
                        t.strong().color(p.info)
                    } else {
                        t
                    });
                }
                ui.end_row();
            }
        });
    let note = if v.method == TcpMethod::Paper.name() {
        "µm, 1σ. Blue: the rows the calibration took each component from (the least error)."
    } else {
        "µm, 1σ: the paper method's single-shot errors for the same noise, for comparison; the least-squares fit above does better."
    };
    muted(ui, p, note);
}

pub(super) fn verification_step(
    ui: &mut egui::Ui,
    p: &Palette,
    s: Step,
    v: &TcpView,
    todo: &mut Todo,
) {
    step_header(
        ui,
        p,
        s.number(),
        "Verification (Fig. 4)",
        "The calibrated TCP centred on the seam and turned about xs, ys and zs: with a correct TCP every signal stays within ±ε.",
    );
    let Some(ver) = &v.verification else {
        muted(ui, p, "The verification was not run.");
        return;
    };
    ui.horizontal(|ui| {
        if ver.pass {
            pill(ui, p, Status::Good, "PASS");
        } else {
            pill(ui, p, Status::Fault, "FAIL");
        }
        let samples: usize = ver.fig.per_axis.iter().map(Vec::len).sum();
        ui.label(format!(
            "largest |xs|, |ys|, |zs| = {:.0}, {:.0}, {:.0} µm within ±{:.0} µm; {samples} samples",
            ver.max_abs_um[0], ver.max_abs_um[1], ver.max_abs_um[2], ver.fig.band_um
        ));
    });
    fig4_legend(ui, p, ver.fig.band_um);
    let h = (ui.available_height() - 70.0).clamp(200.0, 400.0);
    fig4(ui, p, "tcp-fig4", &ver.fig, h);
    for s in &ver.skipped {
        muted(ui, p, format!("Left out (the robot cannot take it): {s}"));
    }
    ui.add_space(4.0);
    if ui.button("Next: accept and save").clicked() {
        todo.push(Do::Show(Step::Save));
    }
}
