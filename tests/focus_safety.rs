//! Laser safety in the focus calibration: armed and fired only after the
//! operator's confirmation, only at a power within the analyzer's rating,
//! in bounded pulses that are over before the robot moves; abort, a fault,
//! a lost link, saturation or a beam off the sensor area switch the laser
//! off before anything else happens.

mod support {
    pub mod focus;
    pub mod scenarios;
}

use std::sync::{Arc, Mutex};

use seampilot::backend::Cell;
use seampilot::backend::devices::{
    AnalyzerInfo, BeamAnalyzer, BeamMeasurement, DeviceError, Laser, LaserState, MoveReport,
    MoveRequest, Robot, RobotState,
};
use seampilot::backend::focus::{FocusMethod, FocusParams, FocusReport, calibrate_focus};
use seampilot::backend::procedure::{
    ConfirmKind, ConfirmPolicy, ConfirmRequest, ProcedureContext, ProcedureError, ProcedureEvent,
    RecordingContext,
};
use seampilot::geometry::{Location, RobotModel};
use seampilot::sim::SimCell;

use support::scenarios::NoisePreset;

type Journal = Arc<Mutex<Vec<String>>>;

fn note(j: &Journal, s: String) {
    j.lock().expect("journal").push(s);
}

/// The laser, every call written down.
struct JournalLaser {
    inner: Box<dyn Laser>,
    journal: Journal,
}

impl Laser for JournalLaser {
    fn max_power_w(&self) -> f64 {
        self.inner.max_power_w()
    }
    fn arm(&mut self) -> Result<(), DeviceError> {
        note(&self.journal, "arm".into());
        self.inner.arm()
    }
    fn fire(&mut self, power_w: f64, duration_s: f64) -> Result<(), DeviceError> {
        note(&self.journal, format!("fire {power_w} {duration_s}"));
        self.inner.fire(power_w, duration_s)
    }
    fn off(&mut self) -> Result<(), DeviceError> {
        note(&self.journal, "laser off".into());
        self.inner.off()
    }
    fn state(&mut self) -> Result<LaserState, DeviceError> {
        self.inner.state()
    }
}

/// The robot, its stops written down and every move checked against the
/// simulator's laser: nothing may move while the beam is on.
struct JournalRobot {
    inner: Box<dyn Robot>,
    journal: Journal,
    sim: SimCell,
}

impl Robot for JournalRobot {
    fn model(&self) -> &RobotModel {
        self.inner.model()
    }
    fn move_to(&mut self, req: &MoveRequest) -> Result<MoveReport, DeviceError> {
        let now = self.sim.clock().now_s();
        if self.sim.world().laser.emitting(now).is_some() {
            note(&self.journal, "MOVE WHILE EMITTING".into());
        }
        self.inner.move_to(req)
    }
    fn check_move(&mut self, req: &MoveRequest) -> Result<(), DeviceError> {
        self.inner.check_move(req)
    }
    fn state(&mut self) -> Result<RobotState, DeviceError> {
        self.inner.state()
    }
    fn set_tool(&mut self, tool: &Location) -> Result<(), DeviceError> {
        self.inner.set_tool(tool)
    }
    fn stop(&mut self) -> Result<(), DeviceError> {
        note(&self.journal, "robot stop".into());
        self.inner.stop()
    }
}

/// An analyzer that claims another rating, or drops its link after `fail_after` frames.
struct OddAnalyzer {
    inner: Box<dyn BeamAnalyzer>,
    rated_w: Option<f64>,
    fail_after: Option<usize>,
    n: usize,
}

impl BeamAnalyzer for OddAnalyzer {
    fn info(&self) -> AnalyzerInfo {
        let mut i = self.inner.info();
        if let Some(r) = self.rated_w {
            i.rated_power_w = r;
        }
        i
    }
    fn measure(&mut self) -> Result<BeamMeasurement, DeviceError> {
        self.n += 1;
        if self.fail_after.is_some_and(|k| self.n > k) {
            return Err(DeviceError::Disconnected {
                port: "/dev/ttyUSB1 (beam analyzer)".into(),
            });
        }
        self.inner.measure()
    }
}

/// A context that does something to the cell at checkpoint `at`.
struct Meddling {
    inner: RecordingContext,
    at: usize,
    action: Box<dyn FnMut()>,
}

impl ProcedureContext for Meddling {
    fn emit(&mut self, event: ProcedureEvent) {
        self.inner.emit(event);
    }
    fn checkpoint(&mut self) -> Result<(), ProcedureError> {
        if self.inner.checkpoints + 1 == self.at {
            (self.action)();
        }
        self.inner.checkpoint()
    }
    fn confirm(&mut self, request: ConfirmRequest) -> Result<(), ProcedureError> {
        self.inner.confirm(request)
    }
}

/// A paper-scenario cell at the focus start with the journalling wrappers.
fn cell_with_journal() -> (SimCell, Cell, Journal) {
    let (sim, mut cell) = support::focus::at_start(support::focus::paper(
        NoisePreset::Paper,
        support::focus::SHIPPED,
    ));
    let journal: Journal = Arc::default();
    let laser = cell.laser.take().expect("laser");
    cell.laser = Some(Box::new(JournalLaser {
        inner: laser,
        journal: journal.clone(),
    }));
    let robot = std::mem::replace(&mut cell.robot, Box::new(NoRobot(RobotModel::rx90())));
    cell.robot = Box::new(JournalRobot {
        inner: robot,
        journal: journal.clone(),
        sim: sim.clone(),
    });
    (sim, cell, journal)
}

fn laser_is_off(sim: &SimCell) -> bool {
    let w = sim.world();
    !w.laser.armed && w.laser.pulse.is_none()
}

/// After a failure: the laser went off before the robot was stopped, and is off.
fn off_first(sim: &SimCell, journal: &Journal, what: &str) {
    let j = journal.lock().expect("journal").clone();
    let off = j
        .iter()
        .rposition(|s| s == "laser off")
        .unwrap_or_else(|| panic!("{what}: laser never switched off: {j:?}"));
    let stop = j
        .iter()
        .rposition(|s| s == "robot stop")
        .unwrap_or_else(|| panic!("{what}: robot never stopped: {j:?}"));
    assert!(off < stop, "{what}: laser off after the robot stop: {j:?}");
    assert!(laser_is_off(sim), "{what}: laser still on");
    assert!(
        !j.iter().any(|s| s == "MOVE WHILE EMITTING"),
        "{what}: moved while emitting"
    );
}

#[test]
fn fires_only_after_the_operators_confirmation() {
    let (sim, mut cell, journal) = cell_with_journal();
    let mut ctx = RecordingContext::new(cell.stop.clone());
    ctx.policy = ConfirmPolicy::DeclineLaser;
    let e = calibrate_focus(&mut cell, &mut ctx, &FocusParams::default()).expect_err("declined");
    assert!(matches!(e, ProcedureError::Declined(_)), "{e}");
    let j = journal.lock().expect("journal").clone();
    assert!(
        !j.iter().any(|s| s == "arm" || s.starts_with("fire")),
        "{j:?}"
    );
    assert_eq!(sim.world().laser.pulses, 0);
    // The operator was asked to confirm the position first, then the laser, stating the power.
    let asked: Vec<(ConfirmKind, String)> = ctx
        .events
        .iter()
        .filter_map(|e| match e {
            ProcedureEvent::Confirm(r) => Some((r.kind, r.message.clone())),
            _ => None,
        })
        .collect();
    assert_eq!(asked.len(), 2, "{asked:?}");
    assert_eq!(asked[0].0, ConfirmKind::Positioned);
    assert_eq!(asked[1].0, ConfirmKind::ArmLaser);
    assert!(asked[1].1.contains("100 W"), "{}", asked[1].1);
}

#[test]
fn power_above_the_rating_is_refused_before_arming() {
    let (sim, mut cell, journal) = cell_with_journal();
    let mut ctx = RecordingContext::new(cell.stop.clone());
    let p = FocusParams {
        power_w: 600.0,
        ..FocusParams::default()
    };
    let e = calibrate_focus(&mut cell, &mut ctx, &p).expect_err("refused");
    assert!(e.to_string().contains("rated for 500 W"), "{e}");
    assert!(!journal.lock().expect("journal").iter().any(|s| s == "arm"));
    assert!(
        !ctx.events
            .iter()
            .any(|e| matches!(e, ProcedureEvent::Confirm(r) if r.kind == ConfirmKind::ArmLaser))
    );
    assert!(laser_is_off(&sim));
}

fn run(method: FocusMethod) -> (SimCell, FocusReport, Journal) {
    let (sim, mut cell, journal) = cell_with_journal();
    let mut ctx = RecordingContext::quiet(cell.stop.clone());
    let p = FocusParams {
        method,
        ..FocusParams::default()
    };
    let r = calibrate_focus(&mut cell, &mut ctx, &p).unwrap_or_else(|e| panic!("{e}"));
    (sim, r, journal)
}

#[test]
fn pulses_are_bounded_and_over_before_the_robot_moves() {
    for method in [FocusMethod::Best, FocusMethod::Paper] {
        let (sim, r, journal) = run(method);
        let j = journal.lock().expect("journal").clone();
        let fires: Vec<&String> = j.iter().filter(|s| s.starts_with("fire")).collect();
        assert_eq!(fires.len(), r.pulses);
        assert!(fires.iter().all(|s| *s == "fire 100 0.1"), "{fires:?}");
        assert!(
            !j.iter().any(|s| s == "MOVE WHILE EMITTING"),
            "{method:?}: moved while emitting"
        );
        assert!((r.laser_on_s - 0.1 * r.pulses as f64).abs() < 1e-9);
        // The simulator's own account of emission agrees.
        let on = sim.world().laser.on_time_s;
        assert!((on - r.laser_on_s).abs() < 1e-6, "{on} vs {}", r.laser_on_s);
        assert!(laser_is_off(&sim));
        assert_eq!(j.first().map(String::as_str), Some("arm"), "{j:?}");
    }
}

#[test]
fn the_laser_budget_holds() {
    let (sim, mut cell, journal) = cell_with_journal();
    let mut ctx = RecordingContext::new(cell.stop.clone());
    let p = FocusParams {
        max_laser_on_s: 1.0,
        ..FocusParams::default()
    };
    let e = calibrate_focus(&mut cell, &mut ctx, &p).expect_err("over budget");
    assert!(e.to_string().contains("laser budget"), "{e}");
    off_first(&sim, &journal, "budget");
    assert!(sim.world().laser.on_time_s <= 1.0 + 1e-9);
}

#[test]
fn abort_switches_the_laser_off_first() {
    let (sim, mut cell, journal) = cell_with_journal();
    let mut ctx = RecordingContext::new(cell.stop.clone());
    ctx.abort_at_checkpoint = Some(60);
    let e = calibrate_focus(&mut cell, &mut ctx, &FocusParams::default()).expect_err("aborted");
    assert_eq!(e, ProcedureError::Aborted);
    assert!(sim.world().laser.pulses > 5, "aborted before any pulse");
    off_first(&sim, &journal, "abort");
}

#[test]
fn a_controller_fault_switches_the_laser_off_first() {
    let (sim, mut cell, journal) = cell_with_journal();
    let faulty = sim.clone();
    let mut ctx = Meddling {
        inner: RecordingContext::new(cell.stop.clone()),
        at: 60,
        action: Box::new(move || faulty.set_fault(Some("servo amplifier fault".into()))),
    };
    let e = calibrate_focus(&mut cell, &mut ctx, &FocusParams::default()).expect_err("fault");
    assert!(e.to_string().contains("servo amplifier fault"), "{e}");
    off_first(&sim, &journal, "fault");
}

#[test]
fn a_lost_analyzer_link_switches_the_laser_off_first() {
    let (sim, mut cell, journal) = cell_with_journal();
    let inner = cell.analyzer.take().expect("analyzer");
    cell.analyzer = Some(Box::new(OddAnalyzer {
        inner,
        rated_w: None,
        fail_after: Some(20),
        n: 0,
    }));
    let mut ctx = RecordingContext::new(cell.stop.clone());
    let e = calibrate_focus(&mut cell, &mut ctx, &FocusParams::default()).expect_err("link lost");
    assert!(e.to_string().contains("disconnected"), "{e}");
    off_first(&sim, &journal, "link lost");
}

#[test]
fn saturation_is_a_clear_error_with_the_laser_off() {
    // An analyzer that wrongly reports a 1000 W rating lets 600 W through
    // the procedure's check; the detector itself saturates.
    let (sim, mut cell, journal) = cell_with_journal();
    let inner = cell.analyzer.take().expect("analyzer");
    cell.analyzer = Some(Box::new(OddAnalyzer {
        inner,
        rated_w: Some(1000.0),
        fail_after: None,
        n: 0,
    }));
    let mut ctx = RecordingContext::new(cell.stop.clone());
    let p = FocusParams {
        power_w: 600.0,
        ..FocusParams::default()
    };
    let e = calibrate_focus(&mut cell, &mut ctx, &p).expect_err("saturated");
    assert!(
        e.to_string().contains("saturated: 600 W on a 500 W rating"),
        "{e}"
    );
    off_first(&sim, &journal, "saturation");
}

#[test]
fn a_beam_outside_the_sensor_area_is_a_clear_error_with_the_laser_off() {
    // The operator put the assumed focus 7.9 mm off the analyzer's centre.
    let (sim, mut cell, journal) = cell_with_journal();
    let start = cell.robot.state().expect("state").tcp.shift(7.9, 0.0, 0.0);
    cell.robot
        .move_to(&MoveRequest::operator(
            start,
            50.0,
            seampilot::backend::devices::MotionKind::Joint,
        ))
        .expect("moves");
    let mut ctx = RecordingContext::new(cell.stop.clone());
    let e = calibrate_focus(&mut cell, &mut ctx, &FocusParams::default()).expect_err("outside");
    assert!(
        e.to_string()
            .contains("outside the analyzer's measuring area"),
        "{e}"
    );
    off_first(&sim, &journal, "beam outside");
}

/// Stands in for the robot while the real one is moved into its wrapper.
struct NoRobot(RobotModel);

impl Robot for NoRobot {
    fn model(&self) -> &RobotModel {
        &self.0
    }
    fn move_to(&mut self, _: &MoveRequest) -> Result<MoveReport, DeviceError> {
        Err(DeviceError::Missing("robot"))
    }
    fn check_move(&mut self, _: &MoveRequest) -> Result<(), DeviceError> {
        Err(DeviceError::Missing("robot"))
    }
    fn state(&mut self) -> Result<RobotState, DeviceError> {
        Err(DeviceError::Missing("robot"))
    }
    fn set_tool(&mut self, _: &Location) -> Result<(), DeviceError> {
        Err(DeviceError::Missing("robot"))
    }
    fn stop(&mut self) -> Result<(), DeviceError> {
        Ok(())
    }
}
