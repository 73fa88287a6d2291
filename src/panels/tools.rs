//! The tools panel: the sensor TCP and the laser focus as the cell holds
//! them, compared with the assumed tools it started with (and, on the
//! simulator, with the truth); an editor that sends a new definition to the
//! cell; tool files (`*.tool.json`) loaded and saved through native dialogs.

use egui::{Button, DragValue, Grid, RichText, TextEdit, Vec2};

use super::PanelContext;
use crate::backend::cell::ToolKind;
use crate::files::tool::{CalibrationRecord, ToolFile};
use crate::geometry::Location;
use crate::runtime::{Command, Level};
use crate::ui::actions::Action;
use crate::ui::dialogs::{DialogKind, DialogSpec};
use crate::ui::theme::Status;
use crate::ui::widgets::{card_sized, muted, num, pill};

/// Names of the six `trans` values and their units.
const FIELDS: [(&str, &str); 6] = [
    ("X", "mm"),
    ("Y", "mm"),
    ("Z", "mm"),
    ("yaw", "°"),
    ("pitch", "°"),
    ("roll", "°"),
];

/// One tool's editor.
#[derive(Debug, Default)]
struct ToolEditor {
    /// The edited `trans` values.
    values: [f64; 6],
    /// The name written into a saved file.
    name: String,
    /// The cell's value the editor last took over.
    synced: Option<[f64; 6]>,
    /// Edited (or loaded) and not yet applied.
    dirty: bool,
    /// Where a loaded file's values came from.
    calibration: Option<CalibrationRecord>,
    /// The result of the last load, save or apply.
    message: Option<(Status, String)>,
}

/// The tools panel's state.
#[derive(Debug, Default)]
pub struct ToolsPanel {
    sensor: ToolEditor,
    laser: ToolEditor,
}

impl ToolsPanel {
    /// Draw the panel.
    pub fn ui(&mut self, ui: &mut egui::Ui, cx: &mut PanelContext<'_>) {
        let Self { sensor, laser } = self;
        let w = (ui.available_width() - 12.0) / 2.0;
        egui::ScrollArea::vertical().show(ui, |ui| {
            ui.horizontal_top(|ui| {
                tool_card(ui, cx, ToolKind::Sensor, sensor, w);
                ui.add_space(4.0);
                tool_card(ui, cx, ToolKind::Laser, laser, w);
            });
            ui.add_space(6.0);
            muted(
                ui,
                &cx.palette,
                "A tool is the TCP on the flange: TCP = flange : trans(X, Y, Z, yaw, pitch, roll). \
                 A calibration correction V is applied as TOOL' = TOOL : trans(Vx, Vy, Vz) (paper eq. 4).",
            );
        });
    }
}

struct Dialog {
    load: &'static str,
    save: &'static str,
}

fn dialog_ids(kind: ToolKind) -> Dialog {
    match kind {
        ToolKind::Sensor => Dialog {
            load: "tools.load.sensor",
            save: "tools.save.sensor",
        },
        ToolKind::Laser => Dialog {
            load: "tools.load.laser",
            save: "tools.save.laser",
        },
    }
}

fn kind_name(kind: ToolKind) -> &'static str {
    match kind {
        ToolKind::Sensor => "sensor",
        ToolKind::Laser => "laser",
    }
}

fn tool_card(
    ui: &mut egui::Ui,
    cx: &mut PanelContext<'_>,
    kind: ToolKind,
    ed: &mut ToolEditor,
    w: f32,
) {
    let p = cx.palette;
    let live = cx.live;
    let current = live.snapshot.as_ref().map(|s| s.tools.get(kind).to_array());
    let assumed = live.assumed_tools.map(|t| t.get(kind).to_array());
    let truth = live.scenario().map(|s| match kind {
        ToolKind::Sensor => s.sensor_tool.truth.to_array(),
        ToolKind::Laser => s.laser_tool.truth.to_array(),
    });
    // Follow the cell while the operator has not edited.
    if let Some(c) = current
        && !ed.dirty
        && ed.synced != Some(c)
    {
        ed.values = c;
        ed.synced = Some(c);
    }
    if ed.name.is_empty() {
        kind_name(kind).clone_into(&mut ed.name);
    }
    let ids = dialog_ids(kind);
    if let Some(path) = cx.dialogs.take(ids.load) {
        load(ed, kind, &path, cx);
    }
    if let Some(path) = cx.dialogs.take(ids.save) {
        save(ed, kind, &path, cx);
    }
    let title = match kind {
        ToolKind::Sensor => "Sensor tool (seam sensor TCP)",
        ToolKind::Laser => "Laser tool (focus)",
    };
    card_sized(ui, &p, title, Vec2::new(w, 0.0), |ui| {
        ui.horizontal(|ui| {
            let active = live.snapshot.as_ref().is_some_and(|s| s.tool_kind == kind);
            if active {
                pill(ui, &p, Status::Good, "Active on the robot");
            } else if ui
                .add_enabled(
                    live.snapshot.is_some() && !live.busy(),
                    Button::new("Make active"),
                )
                .clicked()
            {
                cx.act(Action::Send(Command::SelectTool(kind)));
            }
            if let (Some(a), Some(c)) = (assumed, current) {
                let d_um = ((c[0] - a[0]).powi(2) + (c[1] - a[1]).powi(2) + (c[2] - a[2]).powi(2))
                    .sqrt()
                    * 1e3;
                if d_um < 0.5 {
                    pill(ui, &p, Status::Idle, "Assumed (not calibrated)");
                } else {
                    pill(ui, &p, Status::Info, &format!("Changed by {d_um:.0} µm"));
                }
            }
        });
        ui.add_space(4.0);
        let cols = if truth.is_some() { 6 } else { 4 };
        Grid::new(("tool-table", kind_name(kind)))
            .num_columns(cols)
            .striped(true)
            .spacing([14.0, 4.0])
            .show(ui, |ui| {
                ui.label("");
                for h in ["Assumed", "In the cell", "Δ cell − assumed"] {
                    ui.label(RichText::new(h).strong());
                }
                if truth.is_some() {
                    ui.label(RichText::new("Simulator truth").strong());
                    ui.label(RichText::new("Δ truth − cell").strong());
                }
                ui.end_row();
                for (i, (name, unit)) in FIELDS.iter().enumerate() {
                    ui.label(RichText::new(format!("{name} ({unit})")).color(p.muted));
                    let cell =
                        |v: Option<[f64; 6]>| v.map_or_else(|| "—".to_owned(), |v| num(v[i], 3));
                    mono(ui, &cell(assumed));
                    mono(ui, &cell(current));
                    mono(ui, &delta(current, assumed, i));
                    if truth.is_some() {
                        mono(ui, &cell(truth));
                        mono(ui, &delta(truth, current, i));
                    }
                    ui.end_row();
                }
            });
        ui.add_space(6.0);
        ui.separator();
        ui.label(RichText::new("Edit").strong());
        Grid::new(("tool-edit", kind_name(kind)))
            .num_columns(6)
            .spacing([6.0, 4.0])
            .show(ui, |ui| {
                for (i, (name, unit)) in FIELDS.iter().enumerate() {
                    muted(ui, &p, *name);
                    let r = ui.add(
                        DragValue::new(&mut ed.values[i])
                            .speed(0.01)
                            .fixed_decimals(3)
                            .suffix(format!(" {unit}")),
                    );
                    if r.changed() {
                        ed.dirty = true;
                        ed.calibration = None;
                    }
                    if i % 3 == 2 {
                        ui.end_row();
                    }
                }
            });
        ui.horizontal(|ui| {
            let label = muted(ui, &p, "Name");
            ui.add(TextEdit::singleline(&mut ed.name).desired_width(220.0))
                .labelled_by(label.id);
        });
        ui.horizontal(|ui| {
            let can_apply = ed.dirty && live.snapshot.is_some() && !live.busy();
            if ui
                .add_enabled(
                    can_apply,
                    Button::new(RichText::new("Apply to cell").strong()),
                )
                .on_hover_text("Send this definition to the controller's tool table")
                .clicked()
            {
                let tool = Location::from_array(ed.values);
                cx.act(Action::Note(
                    Level::Info,
                    format!("{} tool set by the operator: {tool}", kind_name(kind)),
                ));
                cx.act(Action::Send(Command::SetTool { kind, tool }));
                ed.dirty = false;
                ed.synced = None;
                ed.message = Some((Status::Good, "Sent to the cell".to_owned()));
            }
            if ui.add_enabled(ed.dirty, Button::new("Revert")).clicked() {
                ed.dirty = false;
                ed.synced = None;
                ed.calibration = None;
                ed.message = None;
            }
            ui.separator();
            let free = !cx.dialogs.is_open();
            if ui.add_enabled(free, Button::new("Load…")).clicked() {
                let ctx = ui.ctx().clone();
                cx.dialogs.request(
                    &ctx,
                    ids.load,
                    DialogSpec {
                        title: format!("Load the {} tool", kind_name(kind)),
                        kind: DialogKind::Open,
                        filters: vec![("Tool file".into(), vec!["json".into()])],
                    },
                );
            }
            if ui.add_enabled(free, Button::new("Save…")).clicked() {
                let ctx = ui.ctx().clone();
                cx.dialogs.request(
                    &ctx,
                    ids.save,
                    DialogSpec {
                        title: format!("Save the {} tool", kind_name(kind)),
                        kind: DialogKind::Save {
                            file_name: format!("{}.tool.json", kind_name(kind)),
                        },
                        filters: vec![("Tool file".into(), vec!["json".into()])],
                    },
                );
            }
        });
        if let Some(c) = &ed.calibration {
            muted(
                ui,
                &p,
                format!(
                    "Calibrated by {} on {} (cell {}), σ = {:.0} / {:.0} / {:.0} µm",
                    c.method, c.date, c.cell, c.sigma_um[0], c.sigma_um[1], c.sigma_um[2]
                ),
            );
        }
        if let Some((status, m)) = &ed.message {
            ui.label(RichText::new(m).color(p.status(*status)));
        }
        ui.add_space(2.0);
        ui.allocate_space(Vec2::new(0.0, 2.0));
    });
}

fn mono(ui: &mut egui::Ui, text: &str) {
    ui.label(RichText::new(text).monospace());
}

/// `a − b` of field `i`: µm for positions, degrees for angles.
fn delta(a: Option<[f64; 6]>, b: Option<[f64; 6]>, i: usize) -> String {
    match (a, b) {
        (Some(a), Some(b)) if i < 3 => format!("{} µm", num((a[i] - b[i]) * 1e3, 0)),
        (Some(a), Some(b)) => format!(
            "{}°",
            num(crate::geometry::location::normalize_deg(a[i] - b[i]), 3)
        ),
        _ => "—".to_owned(),
    }
}

fn load(ed: &mut ToolEditor, kind: ToolKind, path: &std::path::Path, cx: &mut PanelContext<'_>) {
    match ToolFile::load(path) {
        Ok(f) => {
            ed.values = f.trans;
            ed.name.clone_from(&f.name);
            ed.calibration.clone_from(&f.calibration);
            ed.dirty = true;
            let note = match f.kind {
                Some(k) if k != kind => format!(" — the file describes the {} tool", kind_name(k)),
                _ => String::new(),
            };
            ed.message = Some((
                if note.is_empty() {
                    Status::Info
                } else {
                    Status::Attention
                },
                format!("Loaded {}{note}; Apply to cell to use it", path.display()),
            ));
            cx.act(Action::Note(
                Level::Info,
                format!("tool file loaded: {}", path.display()),
            ));
        }
        Err(e) => {
            ed.message = Some((Status::Fault, e.to_string()));
            cx.act(Action::Note(Level::Error, e.to_string()));
        }
    }
}

fn save(ed: &mut ToolEditor, kind: ToolKind, path: &std::path::Path, cx: &mut PanelContext<'_>) {
    let mut f = ToolFile::new(&ed.name, Some(kind), &Location::from_array(ed.values));
    f.trans = ed.values;
    f.calibration.clone_from(&ed.calibration);
    match f.save(path) {
        Ok(()) => {
            ed.message = Some((Status::Good, format!("Saved {}", path.display())));
            cx.act(Action::Note(
                Level::Info,
                format!("tool file saved: {}", path.display()),
            ));
        }
        Err(e) => {
            ed.message = Some((Status::Fault, e.to_string()));
            cx.act(Action::Note(Level::Error, e.to_string()));
        }
    }
}
