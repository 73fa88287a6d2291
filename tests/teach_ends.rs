//! How teaching ends, and that every end keeps what was taught with the
//! robot stopped: seam lost mid-way (a gap), a seam that runs out of reach,
//! the operator's abort and STOP, an E-stop (a cell fault: an error, the
//! journal keeps the locations), and a declined start.

mod support {
    pub mod scenarios;
    pub mod teach;
}

use seampilot::backend::StopSignal;
use seampilot::backend::procedure::{
    ConfirmPolicy, ConfirmRequest, ProcedureContext, ProcedureError, ProcedureEvent,
    RecordingContext,
};
use seampilot::backend::teach::{TeachEnd, TeachParams, TeachReport, journal, teach};
use seampilot::sim::SimCell;

use support::scenarios::NoisePreset;
use support::teach::{Rig, line, rig, shipped};

/// The robot is standing still and was told to stop.
fn assert_stopped(sim: &SimCell) {
    let w = sim.world();
    assert!(!w.status.moving, "moving");
    assert!(w.stops >= 1, "never told to stop");
}

/// Where along the true seam the last taught location is (mm).
fn last_arc(rig: &Rig, r: &TeachReport) -> f64 {
    let truth = rig.cell.truth.as_deref().expect("simulator");
    let last = r.raw.last().expect("something taught").location.position();
    truth.nearest_seam(&last).expect("near").arc_mm
}

#[test]
fn a_gap_ends_teaching_at_its_start_with_everything_before_it_kept() {
    let dir = tempfile::tempdir().expect("tempdir");
    let p = TeachParams {
        journal: Some(dir.path().join("gap.journal.jsonl")),
        ..TeachParams::best(1.0)
    };
    let mut rig = rig(shipped("gap", NoisePreset::Paper, 13));
    let (r, _) = rig.teach(&p);
    assert_eq!(r.ended, TeachEnd::SeamLost, "{}", r.end_message);
    // The gap is at 60 … 66 mm; the seam continues after it.
    let arc = last_arc(&rig, &r);
    assert!(arc > 59.0 && arc <= 60.05, "last location at {arc} mm");
    assert_eq!(r.path.meta.ended, Some(TeachEnd::SeamLost));
    assert_stopped(&rig.sim);
    // The path up to the gap meets the targets, and the journal has it all.
    let a = r.accuracy.expect("simulator");
    assert!(a.rms_um < 35.0 && a.max_um < 90.0, "{a:?}");
    let rec = journal::recover(p.journal.as_deref().expect("set")).expect("journal");
    assert_eq!(rec.points.len(), r.raw.len());
    assert_eq!(rec.end.map(|e| e.reason), Some(TeachEnd::SeamLost));
}

#[test]
fn a_seam_running_out_of_reach_ends_at_the_last_reachable_location() {
    // 350 mm straight out from x = 700 mm: the arm cannot follow it to the end.
    let sc = line(
        "[700.0, 100.0, -600.0, 0.0, 0.0, 0.0]",
        350.0,
        "[]",
        NoisePreset::Paper,
        5,
    );
    let mut rig = rig(sc);
    let (r, _) = rig.teach(&TeachParams::best(2.0));
    assert_eq!(r.ended, TeachEnd::Unreachable, "{}", r.end_message);
    assert!(r.end_message.contains("refused") || r.end_message.contains("reach"));
    let arc = last_arc(&rig, &r);
    assert!(arc > 100.0 && arc < 340.0, "{arc}");
    assert_stopped(&rig.sim);
    // What was taught is a good path, and every location of it is reachable.
    let a = r.accuracy.expect("simulator");
    assert!(a.rms_um < 40.0, "{a:?}");
    for q in &r.path.points {
        let target = seampilot::geometry::Location::from_array(q.location);
        rig.cell
            .robot
            .check_move(&seampilot::backend::MoveRequest::operator(
                target,
                100.0,
                seampilot::backend::devices::MotionKind::Joint,
            ))
            .unwrap_or_else(|e| panic!("taught {target} is unreachable: {e}"));
    }
}

#[test]
fn abort_keeps_what_was_taught_and_stops_the_robot() {
    let dir = tempfile::tempdir().expect("tempdir");
    let p = TeachParams {
        journal: Some(dir.path().join("abort.journal.jsonl")),
        ..TeachParams::best(1.0)
    };
    let mut rig = rig(shipped("sine", NoisePreset::Paper, 9));
    let mut ctx = RecordingContext::new(rig.sim.stop_signal());
    ctx.abort_at_checkpoint = Some(120);
    let r = teach(&mut rig.cell, &mut ctx, &p).expect("a report");
    assert_eq!(r.ended, TeachEnd::Aborted);
    assert!(r.raw.len() > 30 && r.raw.len() < 70, "{}", r.raw.len());
    assert_stopped(&rig.sim);
    // Every location reported live is in the report and in the journal.
    let taught = ctx
        .events
        .iter()
        .filter(|e| matches!(e, ProcedureEvent::Taught { .. }))
        .count();
    assert_eq!(taught, r.raw.len());
    let rec = journal::recover(p.journal.as_deref().expect("set")).expect("journal");
    assert_eq!(rec.points.len(), r.raw.len());
    assert_eq!(rec.end.map(|e| e.reason), Some(TeachEnd::Aborted));
}

/// A context that does something to the cell after the n-th stored location.
struct After<F: FnMut()> {
    inner: RecordingContext,
    n: usize,
    seen: usize,
    action: F,
}

impl<F: FnMut()> ProcedureContext for After<F> {
    fn emit(&mut self, event: ProcedureEvent) {
        if matches!(event, ProcedureEvent::Taught { .. }) {
            self.seen += 1;
            if self.seen == self.n {
                (self.action)();
            }
        }
        self.inner.emit(event);
    }
    fn checkpoint(&mut self) -> Result<(), ProcedureError> {
        self.inner.checkpoint()
    }
    fn confirm(&mut self, request: ConfirmRequest) -> Result<(), ProcedureError> {
        self.inner.confirm(request)
    }
}

#[test]
fn stop_ends_teaching_with_the_locations_so_far() {
    let mut rig = rig(shipped("helix", NoisePreset::Paper, 7));
    let stop: StopSignal = rig.sim.stop_signal();
    let mut ctx = After {
        inner: RecordingContext::new(stop.clone()),
        n: 20,
        seen: 0,
        action: || stop.raise(),
    };
    let r = teach(&mut rig.cell, &mut ctx, &TeachParams::best(1.0)).expect("a report");
    assert_eq!(r.ended, TeachEnd::Stopped);
    assert_eq!(r.raw.len(), 20);
    assert_stopped(&rig.sim);
}

#[test]
fn an_emergency_stop_is_an_error_and_the_journal_keeps_the_locations() {
    let dir = tempfile::tempdir().expect("tempdir");
    let p = TeachParams {
        journal: Some(dir.path().join("estop.journal.jsonl")),
        ..TeachParams::best(1.0)
    };
    let mut rig = rig(shipped("sine", NoisePreset::Paper, 10));
    let sim = rig.sim.clone();
    let mut ctx = After {
        inner: RecordingContext::new(rig.sim.stop_signal()),
        n: 30,
        seen: 0,
        action: || sim.set_estop(true),
    };
    let e = teach(&mut rig.cell, &mut ctx, &p).expect_err("a cell fault");
    assert!(e.to_string().contains("not enabled"), "{e}");
    assert_stopped(&rig.sim);
    let rec = journal::recover(p.journal.as_deref().expect("set")).expect("journal");
    assert_eq!(rec.points.len(), 30);
    assert!(rec.end.is_none(), "teaching did not end normally");
}

#[test]
fn a_declined_start_moves_nothing() {
    let mut rig = rig(shipped("sine", NoisePreset::Paper, 11));
    let moves = rig.sim.world().moves;
    let mut ctx = RecordingContext::new(rig.sim.stop_signal());
    ctx.policy = ConfirmPolicy::Decline;
    let e = teach(&mut rig.cell, &mut ctx, &TeachParams::best(1.0)).expect_err("declined");
    assert!(matches!(e, ProcedureError::Declined(_)), "{e}");
    assert_eq!(rig.sim.world().moves, moves);
}

#[test]
fn bad_parameters_are_refused_before_anything_moves() {
    let mut rig = rig(shipped("sine", NoisePreset::Paper, 11));
    let moves = rig.sim.world().moves;
    let mut ctx = RecordingContext::new(rig.sim.stop_signal());
    for p in [
        TeachParams::best(0.0),
        TeachParams {
            min_step_mm: 2.0,
            ..TeachParams::best(1.0)
        },
        TeachParams {
            speed_mm_s: -1.0,
            ..TeachParams::paper(1.0)
        },
    ] {
        let e = teach(&mut rig.cell, &mut ctx, &p).expect_err("invalid");
        assert!(matches!(e, ProcedureError::Invalid(_)), "{e}");
    }
    assert_eq!(rig.sim.world().moves, moves);
}
