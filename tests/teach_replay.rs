//! Replay verification (Fig. 6b) with the paper's noise: a correctly taught
//! path passes, the same path 0.2 mm off fails, whichever way it is off; the
//! bounds follow the noise model; with the laser tool the simulator's true
//! focus-to-seam distance is reported — the end-to-end weld accuracy.

mod support {
    pub mod scenarios;
    pub mod teach;
}

use seampilot::backend::ToolKind;
use seampilot::backend::devices::{MotionKind, MoveRequest};
use seampilot::backend::procedure::{ProcedureEvent, RecordingContext};
use seampilot::backend::teach::{ReplayCriterion, ReplayParams, ReplayReport, TeachParams, replay};
use seampilot::files::path::PathFile;
use seampilot::geometry::Location;

use support::scenarios::NoisePreset;
use support::teach::{Rig, rig, rig_with, shipped};

/// Put `kind`'s TCP above the path's start as an operator would, and replay.
fn replay_on(rig: &mut Rig, path: &PathFile, kind: ToolKind) -> (ReplayReport, RecordingContext) {
    let p = ReplayParams::for_path(path, kind);
    rig.cell.use_tool(kind).expect("tool");
    let above = p.locations[0] * Location::translation(0.0, 0.0, -p.approach_mm);
    rig.cell
        .robot
        .move_to(&MoveRequest::operator(above, 100.0, MotionKind::Joint))
        .expect("the operator reaches the start");
    let mut ctx = RecordingContext::new(rig.sim.stop_signal());
    let r = replay(&mut rig.cell, &mut ctx, &p).expect("replay runs");
    (r, ctx)
}

#[test]
fn the_bounds_follow_the_noise_model() {
    let c = ReplayCriterion::default();
    let b = c.bounds(1, 200);
    // σm = √(50² + 40²) = 64.03 µm: the paper's ε.
    assert!((b.sigma_um - 64.031).abs() < 1e-3, "{b:?}");
    assert!((b.reading_um - (100.0 + 4.0 * 64.031)).abs() < 1e-2);
    // √(70² + σm²·(1 + 3.09·√(2/200))) = 101.3 µm.
    assert!((b.rms_um - 101.3).abs() < 0.1, "{b:?}");
    // Averaging four readings removes sensor noise only.
    let b4 = c.bounds(4, 200);
    assert!((b4.sigma_um - 50f64.hypot(20.0)).abs() < 1e-9);
    // Fewer readings, a looser RMS bound.
    assert!(c.bounds(1, 30).rms_um > b.rms_um);
}

#[test]
fn a_correctly_taught_path_passes_and_the_same_path_off_by_0_2_mm_fails() {
    let mut rig = rig(shipped("sine", NoisePreset::Paper, 5));
    let (taught, _) = rig.teach(&TeachParams::best(1.0));
    let path = taught.path;
    let (good, ctx) = replay_on(&mut rig, &path, ToolKind::Sensor);
    assert!(good.pass, "{}", good.verdict);
    assert!(good.completed && good.readings.len() == path.points.len());
    // One replay event per reading, as the GUI plots them.
    let events = ctx
        .events
        .iter()
        .filter(|e| matches!(e, ProcedureEvent::Replay { .. }))
        .count();
    assert_eq!(events, good.readings.len());
    // What it reads is the replay's own noise: RMS ≈ σm = 64 µm per axis.
    assert!(good.rms_ys_um > 50.0 && good.rms_ys_um < 80.0, "{good:?}");
    for (dy, dz) in [(0.2, 0.0), (-0.2, 0.0), (0.0, 0.2), (0.0, -0.2)] {
        let off = path.offset(0.0, dy, dz);
        let (bad, _) = replay_on(&mut rig, &off, ToolKind::Sensor);
        assert!(!bad.pass, "offset ({dy}, {dz}) passed: {}", bad.verdict);
        let rms = if dy == 0.0 {
            bad.rms_zs_um
        } else {
            bad.rms_ys_um
        };
        assert!(rms > 180.0, "({dy}, {dz}): {bad:?}");
        assert!(bad.verdict.contains("RMS"), "{}", bad.verdict);
    }
}

#[test]
fn the_laser_replay_reports_the_true_focus_on_the_seam() {
    let (taught, _) = rig(shipped("sine", NoisePreset::Paper, 6)).teach(&TeachParams::best(1.0));
    // Both tools calibrated (the simulator's true tools): what remains is the
    // path's error and the replay's own robot error, √2·50 µm across the seam.
    let mut calibrated = rig(shipped("sine", NoisePreset::Paper, 6));
    calibrated.cell.tools.laser = calibrated
        .cell
        .truth
        .as_ref()
        .expect("simulator")
        .true_laser_tool();
    let (r, _) = replay_on(&mut calibrated, &taught.path, ToolKind::Laser);
    let f = r.focus.as_ref().expect("truth");
    assert!(r.readings.is_empty() && f.per_location.len() == taught.path.points.len());
    assert!(f.rms_um > 60.0 && f.rms_um < 95.0, "{f:?}");
    assert!(r.pass, "{}", r.verdict);
    // With the laser tool as assumed, the focus sits where the tool error
    // puts it: |(0.3, 0.4, −0.9)| = 1.03 mm from the seam.
    let mut assumed = rig(shipped("sine", NoisePreset::Paper, 6));
    let (r, _) = replay_on(&mut assumed, &taught.path, ToolKind::Laser);
    let f = r.focus.as_ref().expect("truth");
    let tool_error = (0.3f64.powi(2) + 0.4f64.powi(2) + 0.9f64.powi(2)).sqrt() * 1e3;
    assert!((f.rms_um - tool_error).abs() < 100.0, "{f:?}");
    assert!(!r.pass, "{}", r.verdict);
}

#[test]
fn a_path_taught_with_the_assumed_tool_replays_consistently() {
    // The sensor tool as assumed (1.5 mm off): the path is off the true seam
    // by the tool's error, but a replay with the same tool reads ~zero —
    // verification checks consistency with the tool, calibration the tool.
    let mut rig = rig_with(shipped("sine", NoisePreset::Paper, 8), false);
    let (taught, _) = rig.teach(&TeachParams::best(1.0));
    let a = taught.accuracy.expect("simulator");
    assert!(a.rms_um > 1000.0, "{a:?}");
    let (r, _) = replay_on(&mut rig, &taught.path, ToolKind::Sensor);
    assert!(r.pass, "{}", r.verdict);
}
