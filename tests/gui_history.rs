//! The history panel and the wizards' drift flag (issue 16, item 3), driven
//! with `egui_kittest` (no rendering) on a history folder written here: the
//! components over time, the drift of each calibration from the one before,
//! and the flag a wizard shows before its calibration is accepted.

use egui_kittest::Harness;
use egui_kittest::kittest::Queryable;
use seampilot::backend::cell::ToolKind;
use seampilot::files::history::{HistoryEntry, archive};
use seampilot::files::tool::{CalibrationRecord, ToolFile};
use seampilot::geometry::Location;
use seampilot::panels::PanelContext;
use seampilot::panels::history::HistoryPanel;
use seampilot::panels::wizard::record_and_save;
use seampilot::ui::actions::Action;
use seampilot::ui::dialogs::Dialogs;
use seampilot::ui::live::{LiveState, TimeSource};
use seampilot::ui::prefs::Preferences;
use seampilot::ui::theme::{Palette, ThemeChoice};

fn record(date: &str) -> CalibrationRecord {
    CalibrationRecord {
        method: "sensor-tcp/best".into(),
        sigma_um: [20.0, 20.0, 30.0],
        date: date.into(),
        assumed: [0.0, 0.0, 250.0, 0.0, 0.0, 0.0],
        cell: "paper".into(),
        caustics: Vec::new(),
    }
}

fn entry(x_mm: f64, date: &str) -> HistoryEntry {
    let mut t = ToolFile::new(
        "sensor",
        Some(ToolKind::Sensor),
        &Location::translation(x_mm, 0.0, 250.0),
    );
    t.calibration = Some(record(date));
    HistoryEntry::of(&t, serde_json::Value::Null).expect("an entry")
}

fn with_context(ui: &mut egui::Ui, f: impl FnOnce(&mut egui::Ui, &mut PanelContext<'_>)) {
    let live = LiveState::new(TimeSource::Fixed { start_unix_s: 0.0 });
    let mut prefs = Preferences::default();
    let mut actions: Vec<Action> = Vec::new();
    let mut dialogs = Dialogs::default();
    let mut cx = PanelContext {
        live: &live,
        prefs: &mut prefs,
        palette: Palette::of(ThemeChoice::Light),
        actions: &mut actions,
        dialogs: &mut dialogs,
    };
    f(ui, &mut cx);
}

#[test]
fn the_panel_lists_each_calibration_with_its_drift() {
    let dir = tempfile::tempdir().expect("temp dir");
    for (x, date) in [
        (0.0, "2026-12-10T09:00:00Z"),
        (0.03, "2026-12-12T09:00:00Z"),
        (0.24, "2026-12-14T09:00:00Z"),
    ] {
        archive(dir.path(), &entry(x, date)).expect("archives");
    }
    let mut panel = HistoryPanel::with_folder(dir.path().to_owned());
    let mut h = Harness::new_ui(move |ui| with_context(ui, |ui, cx| panel.ui(ui, cx)));
    h.run();
    h.get_by_label("Calibration history");
    h.get_by_label("14 Dec 2026");
    // 30 µm against 28.3 µm combined: within; then 210 µm: 7.4σ, flagged.
    h.get_by_label("within 1.1σ of the calibration of 10 Dec 2026 (0.030 mm)");
    h.get_by_label(
        "the sensor moved by 0.21 mm since 12 Dec 2026 (7.4σ combined) — check the mount",
    );
}

#[test]
fn a_wizard_flags_the_drift_before_accepting() {
    let dir = tempfile::tempdir().expect("temp dir");
    archive(dir.path(), &entry(0.0, "2026-12-12T09:00:00Z")).expect("archives");
    let mut panel = HistoryPanel::with_folder(dir.path().to_owned());
    let mut name = String::from("sensor");
    let mut h = Harness::new_ui(move |ui| {
        panel.share(ui.ctx());
        with_context(ui, |ui, cx| {
            record_and_save(
                ui,
                cx,
                "record",
                ToolKind::Sensor,
                &[0.21, 0.0, 250.0, 0.0, 0.0, 0.0],
                &mut name,
                &record("2026-12-14T10:00:00Z"),
                None,
            );
        });
    });
    h.run();
    h.get_by_label(
        "DRIFT: the sensor moved by 0.21 mm since 12 Dec 2026 (7.4σ combined) — check the mount",
    );
}

#[test]
fn the_report_button_writes_the_report() {
    let dir = tempfile::tempdir().expect("temp dir");
    let out = dir.path().join("report.html");
    let live = LiveState::new(TimeSource::Fixed { start_unix_s: 0.0 });
    let mut prefs = Preferences::default();
    let mut dialogs = Dialogs::default();
    dialogs.answer(seampilot::panels::wizard::REPORT_DIALOG, out.clone());
    let mut name = String::from("sensor");
    let mut h = Harness::new_ui(move |ui| {
        let mut actions: Vec<Action> = Vec::new();
        let mut cx = PanelContext {
            live: &live,
            prefs: &mut prefs,
            palette: Palette::of(ThemeChoice::Light),
            actions: &mut actions,
            dialogs: &mut dialogs,
        };
        record_and_save(
            ui,
            &mut cx,
            "record",
            ToolKind::Sensor,
            &[0.21, 0.0, 250.0, 0.0, 0.0, 0.0],
            &mut name,
            &record("2026-12-14T10:00:00Z"),
            None,
        );
    });
    h.run();
    h.get_by_label("Report…");
    h.get_by_label(&format!("report written: {}", out.display()));
    let html = std::fs::read_to_string(&out).expect("the report");
    assert!(html.contains("Calibration report — sensor TCP") && html.contains("0.2100"));
}
