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
