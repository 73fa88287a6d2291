//! The real application driven through its widgets (`egui_kittest`, no
//! rendering) over the simulator backend: connect, jog, move-to with a bad
//! expression, STOP, the keyboard STOP, preferences that persist, and every
//! input widget reachable by name. No file dialog is ever opened.

mod support {
    pub mod gui;
    pub mod scenarios;
}

use std::collections::HashMap;
use std::time::{Duration, Instant};

use egui_kittest::kittest::Queryable;
use seampilot::app::{AppOptions, SeamPilotApp};
use seampilot::geometry::Location;
use seampilot::panels::Panel;
use seampilot::panels::pendant::{MOVE_TARGET_LABEL, jog_label};
use seampilot::runtime::Level;
use seampilot::sim::TimeMode;
use seampilot::ui::live::Link;
use seampilot::ui::prefs::{Preferences, STORAGE_KEY};
use seampilot::ui::theme::ThemeChoice;

use support::gui::{app, app_with, click, connected, run_until, settle, tcp, type_into};

#[test]
fn opens_connected_and_reconnects_through_the_connection_panel() {
    let mut h = app(AppOptions::headless());
    connected(&mut h);
    assert_eq!(h.state().live().mode_text(), "Simulator · paper");
    h.get_by_label("Connected");

    click(&mut h, "Connection");
    click(&mut h, "Disconnect");
    run_until(&mut h, Duration::from_secs(5), "disconnect", |a| {
        matches!(a.live().link, Link::Disconnected { .. })
    });
    h.get_by_label_contains("helix  —").click();
    h.step();
    click(&mut h, "Connect to simulator");
    connected(&mut h);
    assert_eq!(h.state().live().mode_text(), "Simulator · helix");
    assert_eq!(
        h.state().prefs().scenario,
        seampilot::ui::prefs::ScenarioRef::Shipped("helix.toml".into())
    );

    // A serial port that does not exist: the backend closes the simulator,
    // tries the port, and says why it failed, naming the port.
    type_into(&mut h, "Port", "/dev/ttyUSB7");
    click(&mut h, "Connect to controller");
    run_until(
        &mut h,
        Duration::from_secs(5),
        "the serial connect to fail",
        |a| matches!(a.live().link, Link::Disconnected { reason: Some(_) }),
    );
    let e = h
        .state()
        .live()
        .connect_error
        .clone()
        .expect("an error is shown");
    assert!(
        e.contains("/dev/ttyUSB7 at 115200 baud") && e.contains("cannot open"),
        "{e}"
    );
    h.step();
    h.get_by_label("Could not connect");
    assert!(h.state().live().connection().is_none());
}

#[test]
fn a_jog_moves_the_robot_by_the_step() {
    let mut h = app(AppOptions::headless());
    connected(&mut h);
    let before = tcp(&h);
    // Default: world frame, step mode, 1 mm.
    click(&mut h, &jog_label(2, true));
    settle(&mut h);
    let after = tcp(&h);
    let d = after.position() - before.position();
    assert!(
        (d.z - 1.0).abs() < 1e-6 && d.x.abs() < 1e-6 && d.y.abs() < 1e-6,
        "{d:?}"
    );
    assert!(after.angle_to_deg(&before) < 1e-6);

    // 10 mm along −X in the tool frame.
    click(&mut h, "Tool");
    click(&mut h, "10");
    click(&mut h, &jog_label(0, false));
    settle(&mut h);
    let moved = tcp(&h);
    let expected = after * Location::translation(-10.0, 0.0, 0.0);
    assert!(moved.distance_mm(&expected) < 1e-6, "{moved} vs {expected}");
    assert!(
        h.state()
            .live()
            .log
            .iter()
            .any(|e| e.message.contains("jog tool x -10 mm"))
    );
}

#[test]
fn a_bad_move_to_expression_shows_its_column_and_moves_nothing() {
    let mut h = app(AppOptions::headless());
    connected(&mut h);
    let before = tcp(&h);
    let bad = "trans(650, 0, -580, 0, 180 0)";
    type_into(&mut h, MOVE_TARGET_LABEL, bad);
    click(&mut h, "Move");
    // Counted by hand: the stray "0" after "180 " is the 28th character.
    h.get_by_label_contains("column 28");
    h.get_by_label(&format!("{}^", " ".repeat(27)));
    settle(&mut h);
    assert!(tcp(&h).distance_mm(&before) < 1e-9, "nothing moved");
}

#[test]
fn stop_halts_a_move_in_progress() {
    // Real time, so that the move takes time: 30 mm at 10 mm/s.
    let mut h = app(AppOptions {
        time: TimeMode::Real { speed: 1.0 },
        ..AppOptions::headless()
    });
    connected(&mut h);
    h.state_mut().prefs_mut().speed_mm_s = 10.0;
    let start = tcp(&h);
    let target = start.shift(30.0, 0.0, 0.0);
    let a = target.decompose();
    let text = format!(
        "trans({}, {}, {}, {}, {}, {})",
        a.x, a.y, a.z, a.yaw, a.pitch, a.roll
    );
    type_into(&mut h, MOVE_TARGET_LABEL, &text);
    click(&mut h, "Move");
    run_until(&mut h, Duration::from_secs(5), "the move to start", |a| {
        a.live()
            .snapshot
            .as_ref()
            .is_some_and(|s| s.robot.status.moving)
            || a.backend().pending_commands() > 0
    });
    std::thread::sleep(Duration::from_millis(400));
    click(&mut h, "STOP");
    run_until(&mut h, Duration::from_secs(5), "Event::Stopped", |a| {
        a.live().last_stop.is_some()
    });
    settle(&mut h);
    let stopped_at = tcp(&h);
    let gone = stopped_at.position().x - start.position().x;
    assert!(
        gone > 0.5 && gone < 25.0,
        "moved {gone} mm of 30 before the halt"
    );
    assert!(
        !h.state()
            .live()
            .snapshot
            .as_ref()
            .expect("state")
            .robot
            .status
            .moving
    );
    // It stays where it stopped.
    std::thread::sleep(Duration::from_millis(300));
    settle(&mut h);
    assert!(tcp(&h).distance_mm(&stopped_at) < 1e-6);
    let log = &h.state().live().log;
    assert!(
        log.iter()
            .any(|e| e.level == Level::Warning && e.message == "STOP pressed")
    );
    assert!(log.iter().any(|e| e.message.starts_with("STOP executed")));
}

#[test]
fn escape_and_space_are_stop_but_space_types_in_a_text_field() {
    let mut h = app(AppOptions::headless());
    connected(&mut h);
    h.key_press(egui::Key::Escape);
    h.step();
    run_until(&mut h, Duration::from_secs(5), "STOP from Esc", |a| {
        a.live().last_stop.is_some()
    });
    let stops = |a: &SeamPilotApp| {
        a.live()
            .log
            .iter()
            .filter(|e| e.message == "STOP pressed")
            .count()
    };
    assert_eq!(stops(h.state()), 1);
    h.key_press(egui::Key::Space);
    h.step();
    assert_eq!(stops(h.state()), 2);
    // In the move-to field, Space is a space.
    type_into(&mut h, MOVE_TARGET_LABEL, "rx(1) ");
    h.key_press(egui::Key::Space);
    h.step();
    assert_eq!(stops(h.state()), 2);
}

/// eframe storage in memory.
#[derive(Clone, Default)]
struct MemStorage(HashMap<String, String>);

impl eframe::Storage for MemStorage {
    fn get_string(&self, key: &str) -> Option<String> {
        self.0.get(key).cloned()
    }
    fn set_string(&mut self, key: &str, value: String) {
        self.0.insert(key.to_owned(), value);
    }
    fn remove_string(&mut self, key: &str) {
        self.0.remove(key);
    }
    fn flush(&mut self) {}
}

#[test]
fn preferences_persist_and_live_data_does_not() {
    let mut h = app(AppOptions::headless());
    connected(&mut h);
    click(&mut h, "Log");
    click(&mut h, "Dark theme");
    assert_eq!(h.state().prefs().theme, ThemeChoice::Dark);
    click(&mut h, "Hide");
    click(&mut h, "Pendant");
    click(&mut h, "1 min");
    click(&mut h, "Log");
    let mut storage = MemStorage::default();
    h.state().save_prefs(&mut storage);
    drop(h);

    let text = storage.0.get(STORAGE_KEY).expect("saved").clone();
    for live in ["snapshot", "readings", "link", "procedure"] {
        assert!(!text.contains(live), "{live} persisted: {text}");
    }
    let mut again = app_with(AppOptions::headless(), Some(Box::new(storage.clone())));
    again.step();
    let p = again.state().prefs();
    assert_eq!(p.panel, Panel::Log);
    assert_eq!(p.theme, ThemeChoice::Dark);
    assert!(!p.show_guide);
    assert!((p.sensor_window_s - 60.0).abs() < 1e-12);
    assert!(
        again
            .state()
            .live()
            .log
            .iter()
            .all(|e| !e.message.contains("jog"))
    );

    // An older file with fewer fields still loads, the rest defaulted
    // (eframe stores RON).
    assert!(
        text.starts_with('(') && text.contains("theme:Dark"),
        "{text}"
    );
    storage.0.insert(STORAGE_KEY.into(), "(theme:Dark)".into());
    let old = Preferences::load(Some(&storage));
    assert_eq!(old.theme, ThemeChoice::Dark);
    assert_eq!(old.panel, Preferences::default().panel);
}

#[test]
fn every_input_widget_on_every_panel_has_a_name() {
    let mut h = app(AppOptions::headless());
    connected(&mut h);
    for panel in Panel::ALL {
        h.state_mut().prefs_mut().panel = panel;
        h.step();
        h.step();
        h.check_accessibility();
    }
}

#[test]
fn hold_to_jog_moves_while_held_and_halts_on_release() {
    let mut h = app(AppOptions {
        time: TimeMode::Real { speed: 1.0 },
        ..AppOptions::headless()
    });
    connected(&mut h);
    click(&mut h, "Hold to jog");
    assert!(h.state().prefs().jog_continuous);
    let start = tcp(&h);
    let at = h.get_by_label(&jog_label(0, true)).rect().center();
    h.event(egui::Event::PointerMoved(at));
    h.event(egui::Event::PointerButton {
        pos: at,
        button: egui::PointerButton::Primary,
        pressed: true,
        modifiers: egui::Modifiers::NONE,
    });
    let held = Instant::now();
    while held.elapsed() < Duration::from_millis(600) {
        h.step();
        eprintln!(
            "{:?} pending {} x {:?}",
            held.elapsed(),
            h.state().backend().pending_commands(),
            h.state()
                .live()
                .snapshot
                .as_ref()
                .map(|s| s.robot.tcp.position().x)
        );
        std::thread::sleep(Duration::from_millis(10));
    }
    h.event(egui::Event::PointerButton {
        pos: at,
        button: egui::PointerButton::Primary,
        pressed: false,
        modifiers: egui::Modifiers::NONE,
    });
    h.step();
    run_until(&mut h, Duration::from_secs(5), "the release halt", |a| {
        a.live()
            .log
            .iter()
            .any(|e| e.message.starts_with("jog released"))
    });
    settle(&mut h);
    let released_at = tcp(&h);
    let d = released_at.position() - start.position();
    // 600 ms at 50 mm/s is at most 30 mm; small jogs with their ramps cover less.
    let log: Vec<String> = h
        .state()
        .live()
        .log
        .iter()
        .map(|e| e.message.clone())
        .collect();
    assert!(
        d.x > 2.0 && d.x < 30.0,
        "moved {} mm along x; log {log:#?}",
        d.x
    );
    // Off the line only by the simulator's joint interpolation of a halted move (µm).
    assert!(d.y.abs() < 0.01 && d.z.abs() < 0.01, "{d:?}");
    // A release is not an operator's STOP, and nothing moves after it.
    assert!(h.state().live().last_stop.is_none());
    std::thread::sleep(Duration::from_millis(300));
    settle(&mut h);
    assert!(tcp(&h).distance_mm(&released_at) < 1e-6);
}

/// The connection panel on the real cell: the simulated controller on a
/// real pty (`sim-device` in-process), described by the paper's scenario,
/// the analyzer on its own line. Connect, jog over the line, disconnect.
#[test]
fn the_connection_panel_opens_the_serial_cell_on_a_pty() {
    use seampilot::sim::device::{DeviceConfig, spawn_pty};
    use seampilot::sim::{Scenario, SimCell};
    let sim = SimCell::new(support::scenarios::exact_paper(), TimeMode::Virtual);
    let device = spawn_pty(&sim, DeviceConfig::default()).expect("pty");
    let analyzer = device.analyzer_port.clone().expect("the analyzer's line");
    let mut h = app(AppOptions::headless());
    connected(&mut h);
    click(&mut h, "Connection");
    type_into(&mut h, "Port", &device.port);
    type_into(&mut h, "Beam analyzer", &analyzer);
    click(&mut h, "Connect to controller");
    run_until(
        &mut h,
        Duration::from_secs(10),
        "the serial cell to connect",
        |a| {
            a.live()
                .connection()
                .is_some_and(|c| matches!(c.mode, seampilot::backend::CellMode::Hardware { .. }))
                && a.live().snapshot.is_some()
        },
    );
    settle(&mut h);
    assert_eq!(
        h.state().live().mode_text(),
        format!("Hardware · {}", device.port)
    );
    let c = h.state().live().connection().expect("connected");
    // The scenario described the cell: its start poses, its assumed tools.
    let paper = Scenario::paper().expect("shipped");
    assert_eq!(c.layout, seampilot::sim::layout_of(&paper));
    assert_eq!(c.tools.sensor, paper.sensor_tool.assumed);
    assert!(c.scenario.is_none(), "no truth over the line");
    // A jog goes over the line: the controller executes it.
    let before = tcp(&h);
    click(&mut h, "Pendant");
    click(&mut h, &jog_label(2, true));
    settle(&mut h);
    let after = tcp(&h);
    assert!(
        (after.position().z - before.position().z - 1.0).abs() < 1e-3,
        "{before} → {after}"
    );
    assert!(device.counters().motions_done >= 1);
    click(&mut h, "Connection");
    click(&mut h, "Disconnect");
    run_until(&mut h, Duration::from_secs(5), "disconnect", |a| {
        matches!(a.live().link, Link::Disconnected { .. })
    });
}
