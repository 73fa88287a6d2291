//! Fault injection over a real pty: for each fault kind, seeded runs of a
//! short procedure (to the calibration seam, center on it, step along it)
//! against the simulated controller. Every run must end recovered or with a
//! clear error, with the robot stopped, no motion command executed twice
//! (counted on the controller), and the PC's journal of completed moves
//! matching the controller's. `seampilot sim-device --campaign N` runs the
//! long version whose counts are in `docs/reliability.md`.

use seampilot::sim::Scenario;
use seampilot::sim::device::campaign::{CampaignSummary, FaultKind, RunOutcome, run_one};

/// Seeds per kind in the default test run.
const RUNS: u64 = 4;

fn check(kind: FaultKind) -> CampaignSummary {
    let scenario = Scenario::paper().expect("shipped");
    let runs: Vec<_> = (0..RUNS)
        .map(|i| run_one(&scenario, kind, 100 + i))
        .collect();
    for r in &runs {
        assert!(
            !matches!(r.outcome, RunOutcome::UnclearError { .. }),
            "{r:#?}"
        );
        assert!(r.robot_stopped, "robot still moving: {r:#?}");
        assert!(r.max_executions <= 1, "a motion executed twice: {r:#?}");
        assert!(r.journal_intact, "journal differs: {r:#?}");
        // Only moves the controller executed can have succeeded on the PC.
        assert!(r.moves_ok <= r.motions_started, "{r:#?}");
    }
    let s = CampaignSummary::of(kind, &runs);
    eprintln!("{s:?}");
    assert!(s.all_hold(), "{s:#?}");
    s
}

#[test]
fn corrupted_lines() {
    let s = check(FaultKind::Corrupt);
    // 2 % of the lines corrupted: the CRC catches them and retries recover most runs.
    assert!(s.recovered >= 1, "{s:#?}");
}

#[test]
fn dropped_lines() {
    check(FaultKind::Drop);
}

#[test]
fn delayed_lines() {
    check(FaultKind::Delay);
}

#[test]
fn disconnects() {
    check(FaultKind::Disconnect);
}

#[test]
fn emergency_stop() {
    let s = check(FaultKind::EStop);
    // An E-stop cannot be recovered from without the operator.
    assert_eq!(s.recovered + s.clear_errors, s.runs);
}

#[test]
fn enable_released() {
    check(FaultKind::EnableOff);
}

/// Seeds per kind of the teach under faults in the default test run.
const TEACH_RUNS: u64 = 1;

#[test]
fn the_taught_journal_is_intact_under_every_fault() {
    use seampilot::sim::device::campaign::run_teach_one;
    let scenario = Scenario::paper().expect("shipped");
    let dir = tempfile::tempdir().expect("tempdir");
    let mut journalled = 0;
    for kind in FaultKind::ALL {
        for i in 0..TEACH_RUNS {
            let j = dir
                .path()
                .join(format!("{}-{i}.journal.jsonl", kind.name()));
            let r = run_teach_one(&scenario, kind, 200 + i, &j);
            eprintln!(
                "{} seed {}: {:?}, {} journalled, {:.2} s",
                kind.name(),
                r.seed,
                r.outcome,
                r.journalled,
                r.duration_s
            );
            assert!(r.holds(), "{r:#?}");
            journalled += r.journalled;
        }
    }
    // Not every run failed before teaching anything.
    assert!(journalled > 0);
}
