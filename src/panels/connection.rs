//! The connection panel: the cell that is open now, the built-in simulator on
//! a shipped scenario or a scenario file, and the real cell on a serial port
//! (the ports the system lists, or one typed in) with its baud rate.

use egui::{Button, ComboBox, RichText, ScrollArea, TextEdit, Vec2};

use super::PanelContext;
use crate::runtime::Command;
use crate::sim::scenario::SHIPPED;
use crate::ui::actions::{Action, ConnectRequest};
use crate::ui::dialogs::{DialogKind, DialogSpec};
use crate::ui::live::Link;
use crate::ui::prefs::{ScenarioRef, SourceKind};
use crate::ui::theme::Status;
use crate::ui::widgets::{card, card_sized, muted, pill};

/// The baud rates offered.
pub const BAUD_RATES: [u32; 7] = [9_600, 19_200, 38_400, 57_600, 115_200, 230_400, 460_800];

/// A shipped scenario for the picker.
#[derive(Clone, Debug)]
struct Shipped {
    file: &'static str,
    name: String,
    description: String,
}

/// A serial port the system lists.
#[derive(Clone, Debug)]
struct PortEntry {
    name: String,
    what: String,
}

/// The connection panel's state.
#[derive(Debug)]
pub struct ConnectionPanel {
    shipped: Option<Vec<Shipped>>,
    ports: Option<Result<Vec<PortEntry>, String>>,
    /// List the system's ports when the panel first shows (off for
    /// renders that must not depend on the machine).
    list_on_open: bool,
}

impl Default for ConnectionPanel {
    fn default() -> Self {
        Self::new(true)
    }
}

impl ConnectionPanel {
    /// A panel that lists the serial ports on first view if `list_on_open`.
    #[must_use]
    pub fn new(list_on_open: bool) -> Self {
        Self {
            shipped: None,
            ports: None,
            list_on_open,
        }
    }
}

const SCENARIO_DIALOG: &str = "connection.scenario";

impl ConnectionPanel {
    /// Draw the panel.
    pub fn ui(&mut self, ui: &mut egui::Ui, cx: &mut PanelContext<'_>) {
        let Self {
            shipped,
            ports,
            list_on_open,
        } = self;
        let shipped = shipped.get_or_insert_with(shipped_list);
        if let Some(path) = cx.dialogs.take(SCENARIO_DIALOG) {
            cx.prefs.scenario = ScenarioRef::File(path);
            cx.prefs.source = SourceKind::Simulator;
        }
        let p = cx.palette;
        ScrollArea::vertical().show(ui, |ui| {
            current(ui, cx);
            ui.add_space(8.0);
            let w = (ui.available_width() - 12.0) / 2.0;
            ui.horizontal_top(|ui| {
                card_sized(ui, &p, "Simulator", Vec2::new(w, 0.0), |ui| {
                    simulator(ui, cx, shipped);
                });
                ui.add_space(4.0);
                card_sized(ui, &p, "Real cell (serial line)", Vec2::new(w, 0.0), |ui| {
                    serial(ui, cx, ports, *list_on_open);
                });
            });
        });
    }
}

/// The open cell and its errors.
fn current(ui: &mut egui::Ui, cx: &mut PanelContext<'_>) {
    let p = cx.palette;
    let live = cx.live;
    card(ui, &p, "Current cell", |ui| {
        ui.horizontal(|ui| {
            match &live.link {
                Link::Connected(_) => pill(ui, &p, Status::Good, "Connected"),
                Link::Connecting { what } => {
                    pill(ui, &p, Status::Info, &format!("Opening {what}…"))
                }
                Link::Disconnected { .. } => pill(ui, &p, Status::Idle, "Not connected"),
            };
            ui.label(RichText::new(live.mode_text()).strong());
            if live.connection().is_some() && ui.button("Disconnect").clicked() {
                cx.act(Action::Send(Command::Disconnect));
            }
        });
        if let Some(sc) = live.scenario() {
            muted(ui, &p, &sc.description);
            let pieces: Vec<&str> = sc.workpieces.iter().map(|w| w.name.as_str()).collect();
            muted(
                ui,
                &p,
                format!(
                    "Workpieces: {} · beam analyzer: {} · noise: {} · seed {}",
                    pieces.join(", "),
                    if sc.analyzer.is_some() { "yes" } else { "no" },
                    format!("{:?}", sc.noise.preset).to_lowercase(),
                    sc.seed
                ),
            );
        }
        if let Some(e) = &live.connect_error {
            ui.add_space(4.0);
            egui::Frame::new()
                .fill(p.fault.gamma_multiply(0.12))
                .stroke(egui::Stroke::new(1.0, p.fault))
                .corner_radius(4)
                .inner_margin(8)
                .show(ui, |ui| {
                    ui.set_width(ui.available_width());
                    ui.label(RichText::new("Could not connect").strong().color(p.fault));
                    ui.label(RichText::new(e).color(p.fault));
                });
        }
    });
}

fn simulator(ui: &mut egui::Ui, cx: &mut PanelContext<'_>, shipped: &[Shipped]) {
    let p = cx.palette;
    muted(
        ui,
        &p,
        "The built-in cell: it knows the true tools and seams, so every result can be checked.",
    );
    ui.add_space(4.0);
    ui.label(RichText::new("Shipped scenarios").strong());
    for s in shipped {
        let r = ScenarioRef::Shipped(s.file.to_owned());
        let selected = cx.prefs.scenario == r;
        let text = RichText::new(format!("{}  —  {}", s.name, s.description));
        if ui
            .add(Button::selectable(selected, text).min_size(Vec2::new(ui.available_width(), 30.0)))
            .clicked()
        {
            cx.prefs.scenario = r;
            cx.prefs.source = SourceKind::Simulator;
        }
    }
    ui.add_space(4.0);
    ui.horizontal(|ui| {
        if ui
            .add_enabled(!cx.dialogs.is_open(), Button::new("Scenario file…"))
            .clicked()
        {
            let ctx = ui.ctx().clone();
            cx.dialogs.request(
                &ctx,
                SCENARIO_DIALOG,
                DialogSpec {
                    title: "Open a scenario".into(),
                    kind: DialogKind::Open,
                    filters: vec![("Scenario (TOML)".into(), vec!["toml".into()])],
                },
            );
        }
        if let ScenarioRef::File(path) = &cx.prefs.scenario {
            ui.label(RichText::new(path.display().to_string()).monospace());
        } else {
            muted(ui, &p, "TOML, see docs/scenarios.md");
        }
    });
    ui.add_space(6.0);
    if ui
        .add(
            Button::new(RichText::new("Connect to simulator").strong())
                .min_size(Vec2::new(200.0, 32.0)),
        )
        .clicked()
    {
        cx.prefs.source = SourceKind::Simulator;
        cx.act(Action::Connect(ConnectRequest::Simulator(
            cx.prefs.scenario.clone(),
        )));
    }
}

fn serial(
    ui: &mut egui::Ui,
    cx: &mut PanelContext<'_>,
    ports: &mut Option<Result<Vec<PortEntry>, String>>,
    list_on_open: bool,
) {
    let p = cx.palette;
    muted(
        ui,
        &p,
        "The robot controller's server program on RS-232 (8N1); the beam analyzer on its own line.",
    );
    ui.add_space(4.0);
    if ports.is_none() && list_on_open {
        *ports = Some(scan_ports());
    }
    let listed = ports.clone();
    let mut rescan = false;
    egui::Grid::new("serial-grid")
        .num_columns(2)
        .spacing([10.0, 8.0])
        .show(ui, |ui| {
            let ports_label = ui.label("Listed ports");
            ui.horizontal(|ui| {
                let selected_text = match &listed {
                    None => "not listed yet".to_owned(),
                    Some(Ok(v)) if v.is_empty() => "none found".to_owned(),
                    Some(Ok(_)) => "choose…".to_owned(),
                    Some(Err(_)) => "cannot list".to_owned(),
                };
                ComboBox::from_id_salt("serial-ports")
                    .selected_text(selected_text)
                    .width(180.0)
                    .show_ui(ui, |ui| {
                        if let Some(Ok(v)) = &listed {
                            for port in v {
                                let text = format!("{}  {}", port.name, port.what);
                                if ui
                                    .selectable_label(cx.prefs.port == port.name, text)
                                    .clicked()
                                {
                                    cx.prefs.port.clone_from(&port.name);
                                    cx.prefs.source = SourceKind::Serial;
                                }
                            }
                        }
                    })
                    .response
                    .labelled_by(ports_label.id);
                rescan = ui.button("Rescan").clicked();
            });
            ui.end_row();
            let label = ui.label("Port");
            let r = ui
                .add(
                    TextEdit::singleline(&mut cx.prefs.port)
                        .hint_text("/dev/ttyUSB0 or COM3")
                        .desired_width(220.0)
                        .font(egui::TextStyle::Monospace),
                )
                .labelled_by(label.id);
            if r.changed() {
                cx.prefs.source = SourceKind::Serial;
            }
            ui.end_row();
            let baud_label = ui.label("Baud");
            ComboBox::from_id_salt("serial-baud")
                .selected_text(format!("{} baud", cx.prefs.baud))
                .show_ui(ui, |ui| {
                    for b in BAUD_RATES {
                        ui.selectable_value(&mut cx.prefs.baud, b, format!("{b} baud"));
                    }
                })
                .response
                .labelled_by(baud_label.id);
            ui.end_row();
            let analyzer_label = ui.label("Beam analyzer");
            ui.add(
                TextEdit::singleline(&mut cx.prefs.analyzer_port)
                    .hint_text("its own port, if any")
                    .desired_width(220.0)
                    .font(egui::TextStyle::Monospace),
            )
            .labelled_by(analyzer_label.id);
            ui.end_row();
        });
    ui.checkbox(
        &mut cx.prefs.describe_serial_with_scenario,
        format!(
            "Describe the cell with the scenario {} (robot model, limits, assumed tools, start poses)",
            cx.prefs.scenario
        ),
    );
    if rescan {
        *ports = Some(scan_ports());
    }
    if let Some(Err(e)) = &listed {
        ui.label(RichText::new(format!("Ports cannot be listed: {e}")).color(p.attention));
    }
    ui.add_space(6.0);
    if ui
        .add(
            Button::new(RichText::new("Connect to controller").strong())
                .min_size(Vec2::new(200.0, 32.0)),
        )
        .clicked()
    {
        cx.prefs.source = SourceKind::Serial;
        cx.act(Action::Connect(ConnectRequest::Serial {
            port: cx.prefs.port.clone(),
            baud: cx.prefs.baud,
            analyzer_port: cx.prefs.analyzer_port.clone(),
            description: cx
                .prefs
                .describe_serial_with_scenario
                .then(|| cx.prefs.scenario.clone()),
        }));
    }
}

fn shipped_list() -> Vec<Shipped> {
    SHIPPED
        .iter()
        .map(|(file, _)| {
            let (name, description) = crate::sim::Scenario::shipped(file).map_or_else(
                |e| ((*file).to_owned(), format!("does not load: {e}")),
                |s| (s.name, s.description),
            );
            Shipped {
                file,
                name,
                description,
            }
        })
        .collect()
}

fn scan_ports() -> Result<Vec<PortEntry>, String> {
    let ports = serialport::available_ports().map_err(|e| e.to_string())?;
    Ok(ports
        .into_iter()
        .map(|p| {
            let what = match p.port_type {
                serialport::SerialPortType::UsbPort(u) => {
                    let mut s = String::from("USB");
                    if let Some(m) = u.manufacturer {
                        s.push(' ');
                        s.push_str(&m);
                    }
                    if let Some(pr) = u.product {
                        s.push(' ');
                        s.push_str(&pr);
                    }
                    s
                }
                serialport::SerialPortType::PciPort => "PCI".to_owned(),
                serialport::SerialPortType::BluetoothPort => "Bluetooth".to_owned(),
                serialport::SerialPortType::Unknown => String::new(),
            };
            PortEntry {
                name: p.port_name,
                what,
            }
        })
        .collect())
}
