//! The calibration history (issue 16, item 3): every calibration saved is
//! archived append-only in the data folder (`$SEAMPILOT_DATA`) with its raw
//! report; `seampilot history` lists it; a difference from the last
//! calibration of the same tool beyond 3σ combined is flagged. Drift values
//! are worked out by hand.

use std::path::Path;
use std::process::Command;

use serde_json::Value;

use seampilot::backend::cell::ToolKind;
use seampilot::files::history::{History, HistoryEntry, archive, drift, history_folder};
use seampilot::files::tool::{CalibrationRecord, ToolFile};
use seampilot::geometry::Location;

fn seampilot(data: &Path, args: &[&str]) -> (bool, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_seampilot"))
        .args(args)
        .env("SEAMPILOT_DATA", data)
        .output()
        .expect("runs");
    (
        out.status.success(),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

fn entry(kind: ToolKind, trans: [f64; 6], sigma_um: [f64; 3], date: &str) -> HistoryEntry {
    let mut t = ToolFile::new("sensor", Some(kind), &Location::from_array(trans));
    t.trans = trans;
    t.calibration = Some(CalibrationRecord {
        method: "sensor-tcp/best".into(),
        sigma_um,
        date: date.into(),
        assumed: trans,
        cell: "paper".into(),
        caustics: Vec::new(),
    });
    HistoryEntry::of(&t, Value::Null).expect("an entry")
}

#[test]
fn drift_in_the_previous_tools_axes() {
    // The previous tool is turned 90° about z: Rz(90)ᵀ maps world y to its x.
    let prev = entry(
        ToolKind::Sensor,
        [0.0, 0.0, 300.0, 90.0, 0.0, 0.0],
        [20.0, 20.0, 30.0],
        "2026-12-12T09:00:00Z",
    );
    let d = drift(
        &[0.0, 0.1, 300.0, 90.0, 0.0, 0.0],
        &[20.0, 20.0, 30.0],
        &prev,
    );
    assert!(
        (d.delta_um[0] - 100.0).abs() < 1e-9 && d.delta_um[1].abs() < 1e-9,
        "{d:?}"
    );
    // σ combined √(20² + 20²) = 28.28 µm: 100 µm is 3.54σ, flagged.
    assert!((d.combined_sigma_um[0] - 800f64.sqrt()).abs() < 1e-9);
    assert!((d.sigmas - 100.0 / 800f64.sqrt()).abs() < 1e-9 && d.flagged);
    assert_eq!(
        d.message(ToolKind::Sensor),
        "the sensor moved by 0.10 mm since 12 Dec 2026 (3.5σ combined) — check the mount"
    );
    // 80 µm is 2.83σ: not flagged.
    let d = drift(
        &[0.0, 0.08, 300.0, 90.0, 0.0, 0.0],
        &[20.0, 20.0, 30.0],
        &prev,
    );
    assert!(!d.flagged, "{d:?}");
}

#[test]
fn archive_is_append_only_and_history_lists_it() {
    let data = tempfile::tempdir().expect("temp dir");
    let folder = history_folder(data.path());
    let a = entry(
        ToolKind::Sensor,
        [0.0, 0.0, 300.0, 0.0, 0.0, 0.0],
        [20.0, 20.0, 30.0],
        "2026-12-12T09:00:00Z",
    );
    let b = entry(
        ToolKind::Sensor,
        [0.21, 0.0, 300.0, 0.0, 0.0, 0.0],
        [20.0, 20.0, 30.0],
        "2026-12-14T09:00:00Z",
    );
    let pa = archive(&folder, &a).expect("archives");
    let pa2 = archive(&folder, &a).expect("the same date again");
    assert_ne!(pa, pa2, "a second file, the first untouched");
    archive(&folder, &b).expect("archives");
    let h = History::load(&folder);
    assert_eq!(h.entries.len(), 3);
    assert_eq!(h.entries[2].1, b, "oldest first");
    let (ok, out, err) = seampilot(data.path(), &["history", "--tool", "sensor"]);
    assert!(ok, "{err}");
    assert!(
        out.contains("DRIFT: the sensor moved by 0.21 mm since 12 Dec 2026"),
        "{out}"
    );
    let (ok, out, err) = seampilot(data.path(), &["history", "--json"]);
    assert!(ok, "{err}");
    let v: Value = serde_json::from_str(&out).expect("JSON");
    let e = v["entries"].as_array().expect("entries");
    assert_eq!(e.len(), 3);
    assert_eq!(e[2]["drift"]["flagged"], true);
    assert_eq!(e[1]["drift"]["flagged"], false);
    let (ok, out, _) = seampilot(data.path(), &["history", "--tool", "laser", "--json"]);
    assert!(ok);
    let v: Value = serde_json::from_str(&out).expect("JSON");
    assert!(v["entries"].as_array().is_some_and(Vec::is_empty));
}

#[test]
fn a_saved_calibration_is_archived_with_its_raw_report() {
    let data = tempfile::tempdir().expect("temp dir");
    let dir = tempfile::tempdir().expect("temp dir");
    for seed in ["5", "6"] {
        let out = dir.path().join(format!("s{seed}.tool.json"));
        let (ok, _, err) = seampilot(
            data.path(),
            &[
                "calibrate-tcp",
                "--scenario",
                "paper",
                "--seed",
                seed,
                "--out",
                out.to_str().expect("utf-8"),
            ],
        );
        assert!(ok, "{err}");
        if seed == "6" {
            // The second says how it compares with the first.
            assert!(
                err.contains("σ of the calibration of") || err.contains("DRIFT: the sensor moved"),
                "{err}"
            );
        }
    }
    let h = History::load(&history_folder(data.path()));
    assert_eq!(h.entries.len(), 2, "{:?}", h.problems);
    let (_, e) = &h.entries[1];
    assert_eq!(e.kind, ToolKind::Sensor);
    assert_eq!(e.calibration.cell, "paper");
    assert_eq!(
        e.raw["calibrated_tool"].as_array().map(Vec::len),
        Some(6),
        "the raw report"
    );
    let saved = ToolFile::load(&dir.path().join("s6.tool.json")).expect("loads");
    // The same numbers through the same JSON writer: equal to the bit.
    assert!(
        saved
            .trans
            .iter()
            .zip(&e.trans)
            .all(|(a, b)| a.to_bits() == b.to_bits())
    );
}

/// Issue 26, case 2: eight calibrations saved at once into one data folder
/// kept 30 entries of 40 — entries of the same second overwrote each other.
/// Eight threads archive entries of one date: all eight are there.
#[test]
fn eight_archives_at_once_keep_eight_entries() {
    let data = tempfile::tempdir().expect("temp dir");
    let folder = history_folder(data.path());
    for round in 0..5 {
        let handles: Vec<_> = (0..8)
            .map(|k| {
                let folder = folder.clone();
                std::thread::spawn(move || {
                    let e = entry(
                        ToolKind::Sensor,
                        [f64::from(k), f64::from(round), 300.0, 0.0, 0.0, 0.0],
                        [20.0, 20.0, 30.0],
                        "2026-12-12T09:00:00Z",
                    );
                    archive(&folder, &e).expect("archives")
                })
            })
            .collect();
        let mut paths: Vec<_> = handles
            .into_iter()
            .map(|h| h.join().expect("no panic"))
            .collect();
        paths.sort();
        paths.dedup();
        assert_eq!(paths.len(), 8, "round {round}: {paths:?}");
    }
    let h = History::load(&folder);
    assert!(h.problems.is_empty(), "{:?}", h.problems);
    assert_eq!(h.entries.len(), 40);
    let mut seen: Vec<[i64; 2]> = h
        .entries
        .iter()
        .map(|(_, e)| [e.trans[0] as i64, e.trans[1] as i64])
        .collect();
    seen.sort_unstable();
    seen.dedup();
    assert_eq!(seen.len(), 40, "every entry its own");
    // No temporary file left behind.
    let left = std::fs::read_dir(&folder)
        .expect("a folder")
        .filter_map(Result::ok)
        .filter(|e| e.file_name().to_string_lossy().ends_with(".tmp~"))
        .count();
    assert_eq!(left, 0);
}

/// Issue 26, case 4: a symlink to `/dev/zero` in the history folder made
/// `history` read 2 GB, and a FIFO there hung it. Both are named as
/// problems at once; the good entries are listed.
#[cfg(unix)]
#[test]
fn a_device_or_a_fifo_in_the_history_is_a_problem_not_a_hang() {
    let data = tempfile::tempdir().expect("temp dir");
    let folder = history_folder(data.path());
    let a = entry(
        ToolKind::Sensor,
        [0.0, 0.0, 300.0, 0.0, 0.0, 0.0],
        [20.0, 20.0, 30.0],
        "2026-12-12T09:00:00Z",
    );
    archive(&folder, &a).expect("archives");
    std::os::unix::fs::symlink("/dev/zero", folder.join("zero.json")).expect("symlink");
    let made = std::process::Command::new("mkfifo")
        .arg(folder.join("fifo.json"))
        .status()
        .expect("mkfifo runs");
    assert!(made.success());
    let h = History::load(&folder);
    assert_eq!(h.entries.len(), 1);
    assert_eq!(h.problems.len(), 2, "{:?}", h.problems);
    assert!(
        h.problems
            .iter()
            .any(|p| p.contains("a FIFO") && p.contains("fifo.json"))
    );
    assert!(
        h.problems
            .iter()
            .any(|p| p.contains("a device") && p.contains("zero.json"))
    );
    let (ok, out, err) = seampilot(data.path(), &["history"]);
    assert!(ok, "{err}");
    assert!(out.contains("12 Dec 2026"), "{out}");
}
