//! Bad conditions give a clear error and leave the robot stopped and the
//! tool table untouched: seam lost during a rotation, a target out of
//! reach, no convergence (with the history), an abort mid-procedure, and a
//! bad measurement the least-squares method flags and leaves out.

mod support {
    pub mod scenarios;
    pub mod tcp;
}

use seampilot::backend::devices::{DeviceError, SeamReading, SeamSensor, SensorInfo};
use seampilot::backend::procedure::{ProcedureError, ProcedureEvent, RecordingContext};
use seampilot::backend::tcp::{TcpMethod, TcpParams, calibrate_tcp};
use seampilot::sim::Scenario;

use support::scenarios::NoisePreset;

const ASSUMED: [f64; 6] = [0.0, 0.0, 250.0, 0.0, 0.0, 0.0];
const FLAT: [f64; 6] = [600.0, 0.0, -200.0, 0.0, 0.0, 0.0];

fn paper(p: TcpParams) -> TcpParams {
    TcpParams {
        method: TcpMethod::Paper,
        ..p
    }
}

/// Run and return the error, after checking the cell was halted and the
/// tool table left alone.
fn fails(
    s: Scenario,
    p: &TcpParams,
    ctx_abort: Option<usize>,
) -> (ProcedureError, Vec<ProcedureEvent>) {
    let (sim, mut cell) = support::tcp::at_start(s);
    let tools = cell.tools;
    let stops = sim.world().stops;
    let mut ctx = RecordingContext::new(cell.stop.clone());
    ctx.abort_at_checkpoint = ctx_abort;
    let Err(e) = calibrate_tcp(&mut cell, &mut ctx, p) else {
        panic!("the calibration should have failed");
    };
    let w = sim.world();
    assert!(w.stops > stops, "{e}: the robot was not told to stop");
    assert!(!w.status.moving, "{e}: still moving");
    assert!(!w.laser.armed, "{e}: laser armed");
    assert_eq!(cell.tools, tools, "{e}: the tool table changed");
    (e, ctx.events)
}

#[test]
fn seam_lost_during_a_rotation() {
    // A narrow view (±1 mm across) and a 3 mm error along xA: turning 35°
    // about zA carries the real TCP 1.7 mm off the seam.
    let mut s = support::tcp::custom(
        NoisePreset::None,
        ASSUMED,
        [3.0, 0.0, 250.0, 0.0, 0.0, 0.0],
        FLAT,
    );
    s.sensor.info.fov_y_mm = 1.0;
    let (e, _) = fails(s, &paper(TcpParams::default()), None);
    match &e {
        ProcedureError::SeamLost { during } => assert!(during.contains("zA"), "{e}"),
        other => panic!("expected seam lost, got {other}"),
    }
    assert!(e.to_string().starts_with("seam lost at zA"), "{e}");
}

#[test]
fn target_out_of_reach() {
    // Plates 880 mm out: the start is reachable, tilting the sensor is not,
    // not even at half the paper's angles. The pre-flight check refuses it
    // before the procedure moves the robot, names the pose and says how far
    // to move the plates.
    let s = support::tcp::custom(
        NoisePreset::None,
        ASSUMED,
        [0.8, -0.5, 251.2, 0.0, 0.0, 0.0],
        [880.0, 0.0, -200.0, 0.0, 0.0, 0.0],
    );
    let (_sim, mut cell) = support::tcp::at_start(s);
    let before = cell.robot.state().expect("state").joints;
    let mut ctx = RecordingContext::new(cell.stop.clone());
    let e =
        calibrate_tcp(&mut cell, &mut ctx, &paper(TcpParams::default())).expect_err("out of reach");
    let text = e.to_string();
    assert!(matches!(e, ProcedureError::NotPossibleHere(_)), "{text}");
    assert!(
        text.contains("not possible here")
            && text.contains("tilt about")
            && text.contains("out of reach")
            && text.contains("toward the robot"),
        "{text}"
    );
    let after = cell.robot.state().expect("state").joints;
    assert!(
        (0..6).all(|j| (after[j] - before[j]).abs() < 1e-12),
        "the robot moved before the refusal: {before:?} → {after:?}"
    );
    // The best method plans around what it cannot reach: 855 mm out, where
    // two thirds of its candidate poses are out of reach, it still calibrates.
    let s = support::tcp::custom(
        NoisePreset::None,
        ASSUMED,
        [0.8, -0.5, 251.2, 0.0, 0.0, 0.0],
        [840.0, 0.0, -200.0, 0.0, 0.0, 0.0],
    );
    let (_sim, mut cell) = support::tcp::at_start(s);
    let mut ctx = RecordingContext::new(cell.stop.clone());
    let p = TcpParams {
        verify: false,
        ..TcpParams::default()
    };
    let r = calibrate_tcp(&mut cell, &mut ctx, &p).unwrap_or_else(|e| panic!("{e}"));
    let b = r.best.as_ref().expect("best");
    assert!(
        b.plan.reachable < b.plan.candidates / 2,
        "{} of {}",
        b.plan.reachable,
        b.plan.candidates
    );
    assert!(support::tcp::abs_error_um(&r).iter().all(|v| *v <= 1.0));
    assert!(
        r.predicted_sigma_um.iter().all(|s| *s <= 40.0),
        "{:?}",
        r.predicted_sigma_um
    );
}

#[test]
fn no_convergence_reports_the_history() {
    let p = paper(TcpParams {
        eps_stop_um: 1.0,
        noise_floor_sigmas: 0.0,
        max_iterations: 3,
        ..TcpParams::default()
    });
    let (e, events) = fails(support::tcp::paper(NoisePreset::Paper), &p, None);
    let ProcedureError::NoConvergence {
        iterations,
        last_v_um,
        ..
    } = &e
    else {
        panic!("expected no convergence, got {e}");
    };
    assert_eq!(*iterations, 3);
    let its: Vec<[f64; 3]> = events
        .iter()
        .filter_map(|ev| match ev {
            ProcedureEvent::Iteration { v_um, .. } => Some(*v_um),
            _ => None,
        })
        .collect();
    assert_eq!(its.len(), 3);
    assert!((0..3).all(|i| (its[2][i] - last_v_um[i]).abs() < 1e-9));
    let log = events
        .iter()
        .find_map(|ev| match ev {
            ProcedureEvent::Log { message } if message.contains("no convergence") => {
                Some(message.clone())
            }
            _ => None,
        })
        .expect("history logged");
    for i in 1..=3 {
        assert!(log.contains(&format!("iteration {i}: V = (")), "{log}");
    }
}

#[test]
fn abort_mid_procedure() {
    for method in [TcpMethod::Paper, TcpMethod::Best] {
        let p = TcpParams {
            method,
            ..TcpParams::default()
        };
        let (e, _) = fails(support::tcp::paper(NoisePreset::Paper), &p, Some(25));
        assert_eq!(e, ProcedureError::Aborted, "{method:?}");
    }
}

#[test]
fn declined_start_moves_nothing() {
    let (sim, mut cell) = support::tcp::at_start(support::tcp::paper(NoisePreset::Paper));
    let moves = sim.world().moves;
    let mut ctx = RecordingContext::new(cell.stop.clone());
    ctx.policy = seampilot::backend::procedure::ConfirmPolicy::Decline;
    let Err(e) = calibrate_tcp(&mut cell, &mut ctx, &TcpParams::default()) else {
        panic!("declined, yet it ran");
    };
    assert!(matches!(e, ProcedureError::Declined(_)), "{e}");
    assert_eq!(sim.world().moves, moves);
}

/// A sensor that adds `offset_mm` to ys for readings `from..to` (counted from 0).
struct Corrupting {
    inner: Box<dyn SeamSensor>,
    n: usize,
    from: usize,
    to: usize,
    offset_mm: f64,
}

impl SeamSensor for Corrupting {
    fn info(&self) -> SensorInfo {
        self.inner.info()
    }
    fn read(&mut self) -> Result<SeamReading, DeviceError> {
        let mut r = self.inner.read()?;
        if (self.from..self.to).contains(&self.n)
            && let Some(p) = r.point.as_mut()
        {
            p.ys_mm += self.offset_mm;
        }
        self.n += 1;
        Ok(r)
    }
}

#[test]
fn a_bad_measurement_is_flagged_and_left_out() {
    let truth = [0.8, -0.5, 251.2, 0.0, 0.0, 0.0];
    let (_sim, mut cell) = support::tcp::at_start(support::tcp::custom(
        NoisePreset::None,
        ASSUMED,
        truth,
        FLAT,
    ));
    // Without noise, the pre-flight reads the start once and center on seam
    // twice (16 readings each), then every pose 10: readings 98..108 are
    // the sixth pose's.
    let inner = std::mem::replace(&mut cell.sensor, Box::new(NoSensor));
    cell.sensor = Box::new(Corrupting {
        inner,
        n: 0,
        from: 48 + 50,
        to: 48 + 60,
        offset_mm: 0.4,
    });
    let p = TcpParams {
        verify: false,
        ..TcpParams::default()
    };
    let mut ctx = RecordingContext::new(cell.stop.clone());
    let r = calibrate_tcp(&mut cell, &mut ctx, &p).expect("calibrates");
    let b = r.best.as_ref().expect("best");
    assert_eq!(b.estimate.flagged.len(), 1, "{:?}", b.estimate.flagged);
    let f = b.estimate.flagged[0];
    assert_eq!(f.index, 5, "{f:?}");
    assert!((f.residual_um[0] - 400.0).abs() < 1.0, "{f:?}");
    let e = support::tcp::abs_error_um(&r);
    assert!(e.iter().all(|v| *v <= 1.0), "{e:?}");
    assert!(ctx.events.iter().any(
        |ev| matches!(ev, ProcedureEvent::Log { message } if message.contains("bad measurement"))
    ));
}

struct NoSensor;

impl SeamSensor for NoSensor {
    fn info(&self) -> SensorInfo {
        SensorInfo::default()
    }
    fn read(&mut self) -> Result<SeamReading, DeviceError> {
        Err(DeviceError::Missing("seam sensor"))
    }
}
