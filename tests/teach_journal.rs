//! Nothing taught is lost: every stored location is in the journal (one
//! CRC-checked JSON line, synced) before teaching moves on; a killed process
//! leaves a journal that `seampilot recover` turns into a path; a cut-short
//! or damaged last line is skipped with a warning, a damaged line before it
//! is an error naming the line.

mod support {
    pub mod scenarios;
    pub mod teach;
}

use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use seampilot::backend::procedure::ProcedureEvent;
use seampilot::backend::teach::journal::{self, JournalError, Record};
use seampilot::backend::teach::{TeachEnd, TeachParams};

use support::scenarios::NoisePreset;
use support::teach::{rig, shipped};

fn journalled(dir: &tempfile::TempDir, name: &str) -> TeachParams {
    TeachParams {
        journal: Some(dir.path().join(name)),
        max_length_mm: 40.0,
        ..TeachParams::best(1.0)
    }
}

#[test]
fn every_taught_location_is_in_the_journal_as_it_was_reported() {
    let dir = tempfile::tempdir().expect("tempdir");
    let p = journalled(&dir, "t.journal.jsonl");
    let mut rig = rig(shipped("sine", NoisePreset::Paper, 4));
    let (r, ctx) = rig.teach(&p);
    assert_eq!(r.ended, TeachEnd::LengthLimit);
    let rec = journal::recover(p.journal.as_deref().expect("set")).expect("readable");
    assert!(rec.warnings.is_empty(), "{:?}", rec.warnings);
    assert_eq!(rec.header.params, p);
    assert_eq!(
        rec.end.as_ref().map(|e| e.reason),
        Some(TeachEnd::LengthLimit)
    );
    assert_eq!(rec.end.as_ref().map(|e| e.locations), Some(r.raw.len()));
    let events: Vec<_> = ctx
        .events
        .iter()
        .filter_map(|e| match e {
            ProcedureEvent::Taught {
                index, location, ..
            } => Some((*index, *location)),
            _ => None,
        })
        .collect();
    assert_eq!(rec.points.len(), events.len());
    for (t, (index, loc)) in rec.points.iter().zip(&events) {
        assert_eq!(t.index, *index);
        // Six numbers with shortest round-trip formatting: the same location.
        assert!(t.location.approx_eq(loc, 1e-9, 1e-12), "{index}");
    }
    // A second teach never overwrites a journal (it may be the only copy).
    let mut again = rig_again();
    let mut ctx = seampilot::backend::procedure::RecordingContext::new(again.sim.stop_signal());
    let e = seampilot::backend::teach::teach(&mut again.cell, &mut ctx, &p).expect_err("refused");
    assert!(e.to_string().contains("already exists"), "{e}");
}

fn rig_again() -> support::teach::Rig {
    rig(shipped("sine", NoisePreset::Paper, 4))
}

/// A journal of a short teach, as text.
fn sample_journal(dir: &tempfile::TempDir) -> (String, usize) {
    let p = journalled(dir, "s.journal.jsonl");
    let (r, _) = rig(shipped("helix", NoisePreset::Paper, 7)).teach(&p);
    let text = std::fs::read_to_string(p.journal.as_deref().expect("set")).expect("written");
    (text, r.raw.len())
}

#[test]
fn a_cut_short_last_line_is_skipped_with_a_warning() {
    let dir = tempfile::tempdir().expect("tempdir");
    let (text, n) = sample_journal(&dir);
    // Drop the end record and cut the last location's line in half, as a
    // crash in the middle of a write would.
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines.len(), n + 2, "header, {n} locations, end");
    let last = lines[n];
    let cut = format!("{}\n{}", lines[..n].join("\n"), &last[..last.len() / 2]);
    let rec = journal::parse(&cut, "cut.jsonl").expect("recoverable");
    assert_eq!(rec.points.len(), n - 1);
    assert!(rec.end.is_none());
    assert_eq!(rec.warnings.len(), 1, "{:?}", rec.warnings);
    assert!(
        rec.warnings[0].contains(&format!("line {}", n + 1)),
        "{:?}",
        rec.warnings
    );
    // Cut just before its newline: complete, CRC correct, kept (with a note).
    let whole = format!("{}\n{last}", lines[..n].join("\n"));
    let rec = journal::parse(&whole, "whole.jsonl").expect("recoverable");
    assert_eq!(rec.points.len(), n);
    assert_eq!(rec.warnings.len(), 1);
}

#[test]
fn a_damaged_line_is_caught_by_its_crc() {
    let dir = tempfile::tempdir().expect("tempdir");
    let (text, n) = sample_journal(&dir);
    let mut lines: Vec<String> = text.lines().map(str::to_owned).collect();
    // One digit of a location changed: still valid JSON, wrong CRC.
    let flip = |l: &str| {
        let at = l.find("\"location\":[").expect("a location") + 14;
        let mut b = l.as_bytes().to_vec();
        b[at] = if b[at] == b'1' { b'2' } else { b'1' };
        String::from_utf8(b).expect("ascii")
    };
    // The last line damaged: skipped with a warning.
    let mut tail = lines.clone();
    tail.truncate(n + 1);
    tail[n] = flip(&tail[n]);
    let rec = journal::parse(&(tail.join("\n") + "\n"), "tail.jsonl").expect("recoverable");
    assert_eq!(rec.points.len(), n - 1);
    assert!(
        rec.warnings[0].contains("CRC mismatch"),
        "{:?}",
        rec.warnings
    );
    // A line in the middle damaged: an error naming it, nothing guessed.
    lines[3] = flip(&lines[3]);
    match journal::parse(&(lines.join("\n") + "\n"), "mid.jsonl") {
        Err(JournalError::Invalid { line, message, .. }) => {
            assert_eq!(line, 4);
            assert!(message.contains("CRC"), "{message}");
        }
        other => panic!("{other:?}"),
    }
    // A journal without its header is not a journal.
    let headless = text.lines().skip(1).collect::<Vec<_>>().join("\n");
    assert!(journal::parse(&headless, "x.jsonl").is_err());
    assert!(journal::parse("", "empty.jsonl").is_err());
    // Records out of order.
    let mut swapped: Vec<&str> = text.lines().collect();
    swapped.swap(2, 3);
    let e = journal::parse(&(swapped.join("\n") + "\n"), "swap.jsonl").expect_err("order");
    assert!(e.to_string().contains("line 3"), "{e}");
    // Every line of the intact journal decodes: a header, the locations, the end.
    let kinds: Vec<&str> = text
        .lines()
        .map(|l| match journal::decode(l).expect("valid") {
            Record::Header(_) => "header",
            Record::Taught(_) => "taught",
            Record::Manoeuvre(_) => "manoeuvre",
            Record::Stream(_) => "stream",
            Record::End(_) => "end",
        })
        .collect();
    assert_eq!(kinds[0], "header");
    assert_eq!(kinds[kinds.len() - 1], "end");
    assert!(kinds[1..kinds.len() - 1].iter().all(|k| *k == "taught"));
}

/// Lines of a journal file that hold a location.
fn taught_lines(path: &std::path::Path) -> usize {
    std::fs::read_to_string(path).map_or(0, |t| {
        t.lines()
            .filter(|l| l.contains("\"kind\":\"taught\""))
            .count()
    })
}

#[test]
fn a_killed_teach_is_recovered_without_losing_a_location() {
    let dir = tempfile::tempdir().expect("tempdir");
    let journal_path = dir.path().join("killed.journal.jsonl");
    let exe = env!("CARGO_BIN_EXE_seampilot");
    // The 1 m arc in (50× faster than) real time: minutes of teaching, so it
    // is surely still running when it is killed.
    let mut child = Command::new(exe)
        .args([
            "teach",
            "--scenario",
            "arc",
            "--seed",
            "21",
            "--sensor-tool",
            "true",
        ])
        .args(["--real-time", "50", "--journal"])
        .arg(&journal_path)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .expect("seampilot runs");
    let t0 = Instant::now();
    while taught_lines(&journal_path) < 25 {
        assert!(
            child.try_wait().expect("status").is_none(),
            "the teach ended before it was killed"
        );
        assert!(t0.elapsed() < Duration::from_mins(1), "no progress");
        std::thread::sleep(Duration::from_millis(20));
    }
    assert!(
        child.try_wait().expect("status").is_none(),
        "still teaching"
    );
    child.kill().expect("killed");
    child.wait().expect("reaped");
    let on_disk = taught_lines(&journal_path);
    // Recover with the command line, as an operator would.
    let out = dir.path().join("recovered.path.json");
    let rec = Command::new(exe)
        .args(["recover", "--json", "--raw", "--journal"])
        .arg(&journal_path)
        .arg("--out")
        .arg(&out)
        .output()
        .expect("seampilot runs");
    assert!(
        rec.status.success(),
        "{}",
        String::from_utf8_lossy(&rec.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&rec.stdout).expect("json");
    assert_eq!(v["complete"], false);
    let stops = v["stops"].as_u64().expect("stops") as usize;
    // Every complete line is recovered (the kill may have cut one more).
    assert!(
        stops == on_disk || stops + 1 == on_disk,
        "{stops} of {on_disk}"
    );
    if stops + 1 == on_disk {
        assert!(!v["warnings"].as_array().expect("list").is_empty());
    }
    let path = seampilot::files::path::PathFile::load(&out).expect("a path file");
    assert_eq!(path.points.len(), stops);
    // Nothing lost, nothing changed: the same teach, uninterrupted and on
    // virtual time, stores exactly these locations first.
    let mut sc = shipped("arc", NoisePreset::Paper, 21);
    sc.seed = 21;
    let p = TeachParams {
        max_length_mm: path.points.last().expect("points").arc_mm + 10.0,
        ..TeachParams::best(1.0)
    };
    let (full, _) = rig(sc).teach(&p);
    for (i, q) in path.points.iter().enumerate() {
        let a = seampilot::geometry::Location::from_array(q.location);
        assert!(
            a.approx_eq(&full.raw[i].location, 1e-6, 1e-9),
            "location {i}"
        );
    }
}

/// Issue 26: a teach on a full disk left a journal of 0 bytes, which then
/// blocked every later teach ("a journal already exists") while `recover`
/// said only "the journal is empty". A 0-byte journal holds nothing: the
/// next teach replaces it, and `recover` says how to go on.
#[test]
fn an_empty_journal_left_by_a_full_disk_is_replaced_by_the_next_teach() {
    let dir = tempfile::tempdir().expect("tempdir");
    let p = journalled(&dir, "full.journal.jsonl");
    let path = p.journal.clone().expect("set");
    std::fs::write(&path, "").expect("an empty journal");
    let e = journal::recover(&path).expect_err("nothing to recover");
    assert!(e.to_string().contains("a new teach replaces it"), "{e}");
    let mut rig = rig(shipped("sine", NoisePreset::None, 4));
    let (r, _) = rig.teach(&p);
    assert_eq!(r.ended, TeachEnd::LengthLimit);
    let rec = journal::recover(&path).expect("the new teach's journal");
    assert_eq!(rec.points.len(), r.raw.len());
}
