//! The replay panel (paper Fig. 6b): choose a path — the one just taught or
//! a path file — and a tool, bring the robot near the path's start (an
//! operator joint move, after confirmation: the replay's own approach is an
//! automatic move with short steps only), run, and watch ys, zs and ρs
//! against arc length inside the ±ε band of the pass criterion
//! ([`crate::backend::teach::replay`]). Pass or fail per location and
//! overall, with the verdict in words; with the laser tool on the simulator,
//! the true focus-to-seam distance at every location.

use std::path::PathBuf;

use egui::{Button, RichText, Vec2};

use super::PanelContext;
use super::path_plots::{ReplaySeries, facts, replay_series};
use super::teach::TeachPanel;
use crate::backend::cell::ToolKind;
use crate::backend::devices::MotionKind;
use crate::backend::procedure::ProcedureEvent;
use crate::backend::teach::{ReplayCriterion, ReplayParams, ReplayReport};
use crate::files::path::PathFile;
use crate::geometry::Location;
use crate::runtime::{Command, Level, ProcedureKind, ProcedureOutcome, ProcedureRequest};
use crate::ui::actions::Action;
use crate::ui::dialogs::{DialogKind, DialogSpec};
use crate::ui::prefs::ReplayMotion;
use crate::ui::run::RunTracker;
use crate::ui::theme::Status;
use crate::ui::widgets::{card_sized, muted, num, pill, stop_button};

/// The backend's name of the replay procedure.
pub const REPLAY_NAME: ProcedureKind = ProcedureKind::Replay;
/// The dialog purpose of "Load path…".
pub const LOAD_DIALOG: &str = "replay.load";
/// The choice of the path just taught.
pub const TAUGHT_LABEL: &str = "Just taught";
/// The button that moves the robot near the path's start (asks first).
pub const MOVE_TO_PATH_LABEL: &str = "Move to the path's start";
/// The button that confirms that move.
pub const MOVE_NOW_LABEL: &str = "Move now";
/// The button that runs the replay.
pub const RUN_LABEL: &str = "Run replay";
/// The button that answers the replay's confirmation.
pub const CONFIRM_LABEL: &str = "Confirm: replay";
/// How far above the path's first location the operator's move ends (mm, along −zs).
pub const ABOVE_START_MM: f64 = 10.0;

/// Which path to replay.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
enum Source {
    /// The teach panel's path.
    #[default]
    Taught,
    /// A loaded file.
    File,
}

/// The replay panel's state.
#[derive(Debug, Default)]
pub struct ReplayPanel {
    source: Source,
    loaded: Option<(PathBuf, PathFile)>,
    load_error: Option<String>,
    confirm_move: bool,
    /// The run this panel started.
    follow: RunTracker,
    /// The run's readings, as they arrive.
    live: Vec<LiveReading>,
    arc_span_mm: f64,
    arcs: Vec<f64>,
    samples: usize,
    n_locations: usize,
    report: Option<Box<ReplayReport>>,
    error: Option<String>,
    /// The operator ended it (declined, STOP or abort before it began).
    by_operator: bool,
}

#[derive(Clone, Copy, Debug)]
struct LiveReading {
    arc_mm: f64,
    value: Option<[f64; 3]>,
    pass: bool,
}

impl ReplayPanel {
    /// The last replay's report.
    #[must_use]
    pub fn report(&self) -> Option<&ReplayReport> {
        self.report.as_deref()
    }

    /// Why the last replay failed to run, if it did.
    #[must_use]
    pub fn error(&self) -> Option<&str> {
        self.error.as_deref()
    }

    /// Replay a path file (as if loaded through the dialog).
    pub fn load(&mut self, path: PathBuf) {
        match PathFile::load(&path) {
            Ok(f) => {
                self.loaded = Some((path, f));
                self.load_error = None;
                self.source = Source::File;
            }
            Err(e) => self.load_error = Some(e.to_string()),
        }
    }

    fn follow(&mut self, cx: &PanelContext<'_>) {
        let Some((events, result)) = self.follow.take(cx.live) else {
            return;
        };
        for e in events {
            if let ProcedureEvent::Replay {
                arc_mm,
                reading,
                pass,
                ..
            } = e
            {
                self.live.push(LiveReading {
                    arc_mm: *arc_mm,
                    value: reading
                        .point
                        .filter(|_| reading.is_valid())
                        .map(|q| [q.ys_mm * 1e3, q.zs_mm * 1e3, q.rho_deg]),
                    pass: *pass,
                });
            }
        }
        if let Some(result) = result {
            match result {
                Ok(o) => {
                    if let ProcedureOutcome::Replay(r) = o.as_ref() {
                        self.report = Some(r.clone());
                    }
                }
                Err(e) => {
                    self.by_operator = is_operator(e);
                    self.error = Some(e.to_string());
                }
            }
        }
    }

    /// Draw the panel; `teach` holds the path just taught.
    pub fn ui(&mut self, ui: &mut egui::Ui, cx: &mut PanelContext<'_>, teach: &TeachPanel) {
        self.follow(cx);
        if let Some(path) = cx.dialogs.take(LOAD_DIALOG) {
            self.load(path);
        }
        let p = cx.palette;
        let total = ui.available_width();
        let h = ui.available_height();
        let gap = ui.spacing().item_spacing.x;
        let w_left = 330.0;
        let w_right = (total - w_left - gap).max(400.0);
        let chosen: Option<(String, PathFile)> = match self.source {
            Source::Taught => teach.path().map(|tp| (tp.origin.clone(), tp.file.clone())),
            Source::File => self
                .loaded
                .as_ref()
                .map(|(f, file)| (f.display().to_string(), file.clone())),
        };
        ui.horizontal_top(|ui| {
            ui.allocate_ui_with_layout(
                Vec2::new(w_left, h),
                egui::Layout::top_down(egui::Align::Min),
                |ui| {
                    egui::ScrollArea::vertical()
                        .id_salt("replay-left")
                        .show(ui, |ui| {
                            self.path_card(ui, cx, teach, chosen.as_ref(), w_left - 8.0);
                            self.result_card(ui, cx, w_left - 8.0);
                        });
                },
            );
            ui.allocate_ui_with_layout(
                Vec2::new(w_right, h),
                egui::Layout::top_down(egui::Align::Min),
                |ui| self.plots(ui, &p, Vec2::new(w_right, h)),
            );
        });
    }

    fn path_card(
        &mut self,
        ui: &mut egui::Ui,
        cx: &mut PanelContext<'_>,
        teach: &TeachPanel,
        chosen: Option<&(String, PathFile)>,
        w: f32,
    ) {
        let p = cx.palette;
        let live = cx.live;
        let running = self.follow.running(live);
        card_sized(ui, &p, "Replay a path", Vec2::new(w, 0.0), |ui| {
            ui.add_enabled_ui(!running, |ui| {
                egui::Grid::new("replay-settings")
                    .num_columns(2)
                    .spacing([8.0, 6.0])
                    .show(ui, |ui| {
                        muted(ui, &p, "Path");
                        ui.horizontal(|ui| {
                            ui.add_enabled_ui(teach.path().is_some(), |ui| {
                                ui.selectable_value(&mut self.source, Source::Taught, TAUGHT_LABEL);
                            });
                            if self.loaded.is_some() {
                                ui.selectable_value(&mut self.source, Source::File, "File");
                            }
                            if ui.button("Load…").clicked() {
                                cx.dialogs.request(
                                    ui.ctx(),
                                    LOAD_DIALOG,
                                    DialogSpec {
                                        title: "Load a taught path".into(),
                                        kind: DialogKind::Open,
                                        filters: vec![(
                                            "seampilot path".into(),
                                            vec!["json".into()],
                                        )],
                                    },
                                );
                            }
                        });
                        ui.end_row();
                        muted(ui, &p, "Tool");
                        ui.horizontal(|ui| {
                            ui.selectable_value(&mut cx.prefs.replay_tool, ToolKind::Sensor, "Sensor")
                                .on_hover_text("The sensor TCP visits the locations and reads the seam there (Fig. 6b)");
                            ui.selectable_value(&mut cx.prefs.replay_tool, ToolKind::Laser, "Laser")
                                .on_hover_text("The laser focus visits the locations, as in welding (simulator: the true focus-to-seam distance)");
                        });
                        ui.end_row();
                        if cx.prefs.replay_tool == ToolKind::Sensor {
                            muted(ui, &p, "Motion");
                            ui.horizontal(|ui| {
                                ui.selectable_value(&mut cx.prefs.replay_motion, ReplayMotion::Stops, "Stops")
                                    .on_hover_text("A stop and a reading at each location (Fig. 6b)");
                                ui.selectable_value(
                                    &mut cx.prefs.replay_motion,
                                    ReplayMotion::OnTheMove,
                                    format!("On the move, {} mm/s", num(cx.prefs.teach_speed_mm_s, 0)),
                                )
                                .on_hover_text("Follow the path without stopping and judge every 200 Hz reading where the robot was (the sensor clock of the teach panel's timing step)");
                            });
                            ui.end_row();
                        }
                    });
            });
            if let Some(e) = &self.load_error {
                ui.label(RichText::new(e).color(p.fault));
            }
            match chosen {
                Some((origin, f)) => {
                    muted(
                        ui,
                        &p,
                        format!(
                            "{} locations, {} mm — {origin}",
                            f.points.len(),
                            num(f.points.last().map_or(0.0, |q| q.arc_mm), 1)
                        ),
                    );
                }
                None => {
                    muted(ui, &p, "No path yet: teach one, or load a path file.");
                }
            }
            ui.add_space(6.0);
            let first = chosen
                .and_then(|(_, f)| f.points.first())
                .map(|q| Location::from_array(q.location));
            let tool = cx.prefs.replay_tool;
            let can = live.can_jog().is_ok() && first.is_some();
            let above = first.map(|l| l * Location::translation(0.0, 0.0, -ABOVE_START_MM));
            ui.horizontal(|ui| {
                ui.label(RichText::new("1").strong().color(p.info));
                if ui
                    .add_enabled(can && !self.confirm_move, Button::new(MOVE_TO_PATH_LABEL))
                    .on_hover_text("Operator joint move to just above the path's first location")
                    .clicked()
                {
                    self.confirm_move = true;
                }
                if let (Some(a), Some(s)) = (above, live.snapshot.as_ref())
                    && s.tool_kind == tool
                {
                    let d = s.robot.tcp.distance_mm(&a);
                    if d < 0.5 {
                        pill(ui, &p, Status::Good, "there");
                    } else {
                        muted(ui, &p, format!("{} mm away", num(d, 0)));
                    }
                }
            });
            if self.confirm_move
                && let Some(target) = above
            {
                ui.label(
                    RichText::new(format!(
                        "The robot makes a joint move at {:.0} mm/s to put the {} TCP {ABOVE_START_MM} mm above the path's first location. Keep clear of the cell.",
                        cx.prefs.speed_mm_s,
                        tool_name(tool)
                    ))
                    .color(p.attention),
                );
                ui.horizontal(|ui| {
                    if ui.add_enabled(can, Button::new(MOVE_NOW_LABEL)).clicked() {
                        cx.move_to(
                            Some(tool),
                            target,
                            MotionKind::Joint,
                            "move to the path's start",
                        );
                        self.confirm_move = false;
                    }
                    if ui.button("Cancel").clicked() {
                        self.confirm_move = false;
                    }
                });
            }
            ui.horizontal(|ui| {
                ui.label(RichText::new("2").strong().color(p.info));
                if ui
                    .add_enabled(
                        can && !self.follow.waiting(),
                        Button::new(RichText::new(RUN_LABEL).strong()),
                    )
                    .on_hover_text("Visit every location and judge it against the ±ε band")
                    .clicked()
                    && let Some((origin, f)) = chosen
                {
                    let mut params = ReplayParams::for_path(f, tool);
                    if tool == ToolKind::Sensor && cx.prefs.replay_motion == ReplayMotion::OnTheMove
                    {
                        params.on_the_move = true;
                        params.speed_mm_s = cx.prefs.teach_speed_mm_s;
                        params.sensor_clock = cx.prefs.sensor_clock.unwrap_or_default();
                    }
                    self.samples = params.samples;
                    self.n_locations = params.locations.len();
                    self.arc_span_mm = f.points.last().map_or(0.0, |q| q.arc_mm);
                    self.arcs = f.points.iter().map(|q| q.arc_mm).collect();
                    cx.act(Action::Note(
                        Level::Info,
                        format!(
                            "replay {} with the {} tool: {origin}",
                            f.points.len(),
                            tool_name(tool)
                        ),
                    ));
                    cx.act(Action::Send(Command::Start(ProcedureRequest::Replay(
                        Box::new(params),
                    ))));
                    self.follow.request(cx.live, REPLAY_NAME);
                    self.live.clear();
                    self.report = None;
                    self.error = None;
                }
            });
            if let Some(req) = live
                .procedure
                .as_ref()
                .filter(|_| running)
                .and_then(|pr| pr.awaiting.as_ref())
            {
                ui.label(RichText::new(req.message.as_str()).color(p.attention));
                ui.horizontal(|ui| {
                    if ui.button(RichText::new(CONFIRM_LABEL).strong()).clicked() {
                        cx.act(Action::Send(Command::Confirm(true)));
                    }
                    if ui.button("Cancel").clicked() {
                        cx.act(Action::Send(Command::Confirm(false)));
                    }
                });
            }
            if running {
                ui.horizontal(|ui| {
                    if stop_button(ui, &p, Vec2::new(120.0, 36.0)).clicked() {
                        cx.act(Action::Stop);
                    }
                    if ui
                        .add(Button::new("Abort").min_size(Vec2::new(80.0, 36.0)))
                        .clicked()
                    {
                        cx.act(Action::Send(Command::Abort));
                    }
                });
            }
            if let Err(why) = live.can_jog()
                && !running
            {
                ui.label(RichText::new(format!("Cannot replay now: {why}")).color(p.attention));
            }
        });
    }

    fn result_card(&mut self, ui: &mut egui::Ui, cx: &mut PanelContext<'_>, w: f32) {
        let p = cx.palette;
        if self.report.is_none() && self.error.is_none() && self.live.is_empty() {
            return;
        }
        card_sized(ui, &p, "Verdict", Vec2::new(w, 0.0), |ui| {
            if let Some(e) = &self.error {
                if self.by_operator {
                    pill(ui, &p, Status::Attention, "Replay not run");
                } else {
                    pill(ui, &p, Status::Fault, "Replay failed");
                }
                ui.label(RichText::new(e).color(p.fault));
            }
            let within = self.live.iter().filter(|r| r.pass).count();
            if let Some(r) = &self.report {
                if r.pass {
                    pill(ui, &p, Status::Good, "PASS");
                } else {
                    pill(ui, &p, Status::Fault, "FAIL");
                }
                ui.label(RichText::new(&r.verdict).color(if r.pass { p.strong } else { p.fault }));
                let mut items = vec![(
                    "Visited",
                    format!("{} of {}", r.visited, self.n_locations.max(r.visited)),
                )];
                if r.tool == ToolKind::Sensor {
                    items.extend([
                        ("Within ±ε", format!("{within}/{}", r.readings.len())),
                        ("±ε", format!("{} µm", num(r.bounds.reading_um, 0))),
                        ("RMS ys", format!("{} µm", num(r.rms_ys_um, 0))),
                        ("RMS zs", format!("{} µm", num(r.rms_zs_um, 0))),
                        ("max |ys|", format!("{} µm", num(r.max_abs_ys_um, 0))),
                        ("max |zs|", format!("{} µm", num(r.max_abs_zs_um, 0))),
                        ("RMS bound", format!("{} µm", num(r.bounds.rms_um, 0))),
                        ("RMS ρs", format!("{}°", num(r.rms_rho_deg, 2))),
                    ]);
                }
                if let Some(f) = &r.focus {
                    items.push(("Focus RMS", format!("{} µm", num(f.rms_um, 0))));
                    items.push(("Focus max", format!("{} µm", num(f.max_um, 0))));
                }
                items.push(("Moves", r.moves.to_string()));
                items.push(("Robot time", format!("{} s", num(r.robot_time_s, 1))));
                facts(ui, &p, "replay-report", &items);
                let failing: Vec<String> = r
                    .readings
                    .iter()
                    .filter(|x| !x.pass)
                    .take(8)
                    .map(|x| format!("#{} at {} mm", x.index, num(x.arc_mm, 1)))
                    .collect();
                if !failing.is_empty() {
                    ui.label(
                        RichText::new(format!("Outside: {}", failing.join(", ")))
                            .small()
                            .color(p.fault),
                    );
                }
            } else if !self.live.is_empty() {
                muted(
                    ui,
                    &p,
                    format!(
                        "{} of {} locations read, {within} within ±ε",
                        self.live.len(),
                        self.n_locations
                    ),
                );
            }
        });
    }

    fn plots(&self, ui: &mut egui::Ui, p: &crate::ui::theme::Palette, size: Vec2) {
        let laser = self.report.as_ref().is_some_and(|r| r.focus.is_some());
        ui.horizontal(|ui| {
            if laser {
                ui.label(
                    RichText::new("Laser focus against the true seam (simulator)")
                        .strong()
                        .color(p.strong),
                );
                muted(
                    ui,
                    p,
                    format!(
                        "the distance of the true focus from the true seam at every location; pass: RMS ≤ {:.0} µm",
                        ReplayParams::default().focus_tolerance_um
                    ),
                );
            } else {
                ui.label(
                    RichText::new("Replay readings against arc length (Fig. 6b)")
                        .strong()
                        .color(p.strong),
                );
                muted(
                    ui,
                    p,
                    "green band: ±ε per reading · orange dashes: RMS bound · red crosses: outside ±ε",
                );
            }
        });
        let bounds = self.report.as_ref().map_or_else(
            || ReplayCriterion::default().bounds(self.samples.max(1), self.n_locations.max(1)),
            |r| r.bounds,
        );
        if let Some(f) = self.report.as_ref().and_then(|r| r.focus.as_ref()) {
            // Laser tool on the simulator: the true focus against the seam.
            let pts: Vec<(f64, f64, bool)> = f
                .per_location
                .iter()
                .map(|e| {
                    let arc = self.arcs.get(e.index).copied().unwrap_or(e.index as f64);
                    (arc, e.distance_um, true)
                })
                .collect();
            let h = ui.available_height() - 30.0;
            replay_series(
                ui,
                "replay-focus",
                p,
                &ReplaySeries {
                    label: "true focus to seam (µm)",
                    points: &pts,
                    band: None,
                    rms_bound: None,
                    arc_span_mm: self.arc_span_mm,
                    color: p.series[0],
                },
                Vec2::new(size.x, h),
                true,
            );
            return;
        }
        let series = |k: usize| -> Vec<(f64, f64, bool)> {
            self.live
                .iter()
                .filter_map(|r| r.value.map(|v| (r.arc_mm, v[k], r.pass)))
                .collect()
        };
        let ys = series(0);
        let zs = series(1);
        let rho = series(2);
        let gap = 6.0;
        let ph = ((ui.available_height() - 2.0 * gap - 16.0) / 3.0)
            .floor()
            .max(100.0);
        let specs = [
            (
                "ys (µm)",
                &ys,
                bounds.reading_um,
                bounds.rms_um,
                p.series[0],
            ),
            (
                "zs (µm)",
                &zs,
                bounds.reading_um,
                bounds.rms_um,
                p.series[1],
            ),
            (
                "ρs (°)",
                &rho,
                bounds.reading_rho_deg,
                bounds.rms_rho_deg,
                p.series[2],
            ),
        ];
        for (i, (label, pts, band, rms, color)) in specs.into_iter().enumerate() {
            replay_series(
                ui,
                &format!("replay-{i}"),
                p,
                &ReplaySeries {
                    label,
                    points: pts,
                    band: Some(band),
                    rms_bound: Some(rms),
                    arc_span_mm: self.arc_span_mm,
                    color,
                },
                Vec2::new(size.x, ph),
                i == 2,
            );
            ui.add_space(gap);
        }
    }
}

fn tool_name(t: ToolKind) -> &'static str {
    match t {
        ToolKind::Sensor => "sensor",
        ToolKind::Laser => "laser",
    }
}

/// Did the operator end it (declined, STOP, abort)?
fn is_operator(e: &crate::backend::procedure::ProcedureError) -> bool {
    use crate::backend::procedure::ProcedureError as E;
    matches!(e, E::Declined(_) | E::Stopped | E::Aborted)
}
