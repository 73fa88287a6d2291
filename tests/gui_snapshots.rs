//! Small image snapshots of the GUI's building blocks, rendered with wgpu and
//! compared pixel by pixel with the defaults' tight thresholds (a per-pixel
//! colour distance of 0.6 and not one pixel over it): the top bar with the
//! STOP button in a fault state, the getting-started strip, a decimated strip
//! chart, and the 3-D view of the paper's cell. Everything drawn is
//! deterministic: fixed states, seeded data, no time stamps.
//! `UPDATE_SNAPSHOTS=1 cargo test --test gui_snapshots` rewrites them.

use std::sync::Arc;

use egui_kittest::Harness;
use seampilot::backend::cell::{CellLayout, CellMode, CellTools, ToolKind};
use seampilot::backend::devices::{RobotState, RobotStatus};
use seampilot::geometry::{Location, RobotModel};
use seampilot::panels::PanelContext;
use seampilot::panels::getting_started::GettingStarted;
use seampilot::panels::top_bar::TopBar;
use seampilot::runtime::{Connection, ProcedureKind, Snapshot};
use seampilot::sim::{Scenario, SimCell, TimeMode};
use seampilot::ui::actions::Action;
use seampilot::ui::decimate::MinMaxSeries;
use seampilot::ui::dialogs::Dialogs;
use seampilot::ui::live::{Link, LiveState, ProcedureRun, TimeSource};
use seampilot::ui::prefs::Preferences;
use seampilot::ui::strip_chart::{ChartView, StripChart, Trace};
use seampilot::ui::theme::{self, Palette, ThemeChoice};
use seampilot::ui::view3d::{Scene, View3d};

fn harness(size: [f32; 2], ui: impl FnMut(&mut egui::Ui) + 'static) -> Harness<'static> {
    Harness::builder()
        .with_size(egui::Vec2::from(size))
        .with_theme(egui::Theme::Light)
        .with_context_setup(|ctx| theme::apply(ctx, ThemeChoice::Light))
        .wgpu()
        .build_ui(ui)
}

/// A cell in trouble: E-stop pressed while a procedure runs.
fn estop_state() -> LiveState {
    let mut live = LiveState::new(TimeSource::Fixed { start_unix_s: 0.0 });
    let tools = CellTools {
        sensor: Location::translation(0.0, 0.0, 250.0),
        laser: Location::translation(0.0, 60.0, 300.0),
    };
    live.link = Link::Connected(Box::new(Connection {
        mode: CellMode::Simulator {
            scenario: "paper".into(),
        },
        layout: CellLayout::default(),
        tools,
        model: RobotModel::rx90(),
        scenario: None,
        sim: None,
    }));
    let q = [0.0, 45.0, 20.0, 0.0, 90.0, 0.0];
    let flange = RobotModel::rx90().forward(&q);
    live.snapshot = Some(Box::new(Snapshot {
        robot: RobotState {
            tcp: flange * tools.sensor,
            flange,
            joints: q,
            tool: tools.sensor,
            status: RobotStatus {
                enabled: false,
                estop: true,
                moving: false,
                fault: None,
            },
        },
        tool_kind: ToolKind::Sensor,
        tools,
        t_s: 12.5,
        dropped_samples: 0,
        true_flange: None,
    }));
    live.procedure = Some(ProcedureRun {
        kind: ProcedureKind::CenterOnSeam,
        running: true,
        step: Some((2, 3, "measure".into())),
        progress: Some((0.4, "averaging".into())),
        awaiting: None,
        paused: false,
        events: Vec::new(),
        result: None,
    });
    live
}

fn with_context(
    live: &LiveState,
    ui: &mut egui::Ui,
    f: impl FnOnce(&mut egui::Ui, &mut PanelContext<'_>),
) {
    let mut prefs = Preferences::default();
    let mut actions: Vec<Action> = Vec::new();
    let mut dialogs = Dialogs::default();
    let mut cx = PanelContext {
        live,
        prefs: &mut prefs,
        palette: Palette::of(ThemeChoice::Light),
        actions: &mut actions,
        dialogs: &mut dialogs,
    };
    f(ui, &mut cx);
}

#[test]
fn top_bar_in_an_estop_with_a_running_procedure() {
    let live = estop_state();
    let mut h = harness([1366.0, 68.0], move |ui| {
        egui::Frame::new()
            .fill(Palette::of(ThemeChoice::Light).bar)
            .inner_margin(egui::Margin::symmetric(12, 6))
            .show(ui, |ui| {
                ui.set_height(40.0);
                with_context(&live, ui, |ui, cx| TopBar.ui(ui, cx));
            });
    });
    h.run();
    h.snapshot("gui_top_bar_estop");
}

#[test]
fn getting_started_strip() {
    let live = LiveState::new(TimeSource::Fixed { start_unix_s: 0.0 });
    let mut h = harness([1100.0, 60.0], move |ui| {
        with_context(&live, ui, |ui, cx| GettingStarted.ui(ui, cx));
    });
    h.run();
    h.snapshot("gui_getting_started");
}

#[test]
fn strip_chart_of_decimated_samples() {
    // 30 s at 200 Hz of a weave and a step, decimated to the plot's columns.
    let (mut ys, mut zs) = (MinMaxSeries::default(), MinMaxSeries::default());
    for k in 0..6000 {
        let t = f64::from(k) * 0.005;
        let wiggle = if k % 7 == 0 { 0.05 } else { -0.03 };
        ys.push(t, 1.2 * (t / 1.5).sin() + wiggle);
        zs.push(t, if t < 15.0 { -0.4 } else { 0.3 });
    }
    let mut chart = StripChart::default();
    let p = Palette::of(ThemeChoice::Light);
    let mut h = harness([420.0, 180.0], move |ui| {
        chart.show(
            ui,
            "snapshot-chart",
            &[
                Trace {
                    name: "ys (mm)",
                    series: &ys,
                    color: p.series[0],
                },
                Trace {
                    name: "zs (mm)",
                    series: &zs,
                    color: p.series[1],
                },
            ],
            ChartView {
                now_s: Some(29.995),
                window_s: 20.0,
                height: 160.0,
                time_label: true,
            },
        );
    });
    h.run();
    h.snapshot("gui_strip_chart");
}

#[test]
fn view3d_of_the_papers_cell() {
    let scenario = Arc::new(Scenario::paper().expect("shipped"));
    let sim = SimCell::new((*scenario).clone(), TimeMode::Virtual);
    let q = sim.world().joints;
    let model = scenario.robot.model.clone();
    let tools = CellTools {
        sensor: scenario.sensor_tool.assumed,
        laser: scenario.laser_tool.assumed,
    };
    let flange = model.forward(&q);
    // A short taught path along the sine plate's seam.
    let path: Vec<Location> = scenario.workpieces[1]
        .world_polyline(20.0)
        .iter()
        .map(|p| Location::translation(p.x, p.y, p.z))
        .collect();
    let mut view = View3d::default();
    let p = Palette::of(ThemeChoice::Light);
    let mut h = harness([380.0, 280.0], move |ui| {
        let scene = Scene {
            scenario: Some(&scenario),
            model: &model,
            joints: Some(&q),
            flange: Some(flange),
            tools: Some(tools),
            active: ToolKind::Sensor,
            path: &path,
            placement: None,
        };
        view.show(ui, &scene, &p, egui::vec2(360.0, 260.0));
    });
    h.run();
    h.snapshot("gui_view3d_paper");
}

#[test]
fn view3d_draws_the_placement_map_of_the_sensor_calibration() {
    // From above: where on the table (200 mm below the shoulder) the sensor
    // TCP calibration's pose set fits — green, amber, red dots.
    let scenario = Arc::new(Scenario::paper().expect("shipped"));
    let model = scenario.robot.model.clone();
    let map = seampilot::backend::tcp::preflight::placement_map(
        &model,
        &scenario.sensor_tool.assumed,
        -200.0,
        0.0,
        [18.0, 28.0, 35.0],
    );
    let comfortable = map
        .iter()
        .filter(|(_, f)| *f == seampilot::backend::tcp::preflight::Fit::Comfortable)
        .count();
    assert!(
        comfortable > 20 && comfortable < map.len(),
        "{comfortable} of {}",
        map.len()
    );
    let mut view = View3d::default();
    view.camera = view.camera.top();
    let p = Palette::of(ThemeChoice::Light);
    let mut h = harness([380.0, 280.0], move |ui| {
        let scene = Scene {
            scenario: Some(&scenario),
            model: &model,
            joints: None,
            flange: None,
            tools: None,
            active: ToolKind::Sensor,
            path: &[],
            placement: Some((&map, -200.0)),
        };
        view.show(ui, &scene, &p, egui::vec2(360.0, 260.0));
    });
    h.run();
    h.snapshot("gui_view3d_placement_map");
}
