//! The built-in simulated cell: an independent physical model of the robot,
//! the seam sensor, the laser and the beam analyzer, built from a scenario
//! file. It computes what the devices would see from geometry — never from the
//! paper's calibration equations — and it knows the truth (the real tools, the
//! real flange, the real seams), so every procedure's error can be measured.
//!
//! All devices share one [`SimWorld`] behind a mutex; the robot releases it
//! while a real-time move runs, so STOP and status queries get through.

pub mod beam;
pub mod bounds;
pub mod continuous;
pub mod device;
pub mod monte_carlo;
pub mod robot;
pub mod scenario;
pub mod sensor;
pub mod timing;
pub mod trajectory;
pub mod vplus;
pub mod vplus_line;
pub mod workpiece;

use std::sync::{Arc, Mutex, MutexGuard, PoisonError};

use nalgebra::{Matrix3, Vector3};
use rand::Rng;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;

pub use scenario::{NoisePreset, Scenario, ScenarioError};

use crate::backend::cell::{
    Cell, CellLayout, CellMode, CellTools, Clock, GroundTruth, RealClock, SeamProximity,
    StopSignal, VirtualClock,
};
use crate::backend::devices::{DeviceError, RobotStatus};
use crate::backend::guard::SafetyGuard;
use crate::geometry::{Joints, Location, RobotModel};
use crate::model::CellDescription;
use workpiece::SeamShape;

/// Lock a mutex, recovering the data if a panicking thread poisoned it (the
/// world stays consistent: every update is a plain assignment).
pub(crate) fn lock<T>(m: &Mutex<T>) -> MutexGuard<'_, T> {
    m.lock().unwrap_or_else(PoisonError::into_inner)
}

/// Independent random streams per device, derived from the scenario's seed,
/// so that e.g. an extra sensor reading does not shift the robot's noise.
fn stream(seed: u64, id: u64) -> ChaCha8Rng {
    ChaCha8Rng::seed_from_u64(seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ id)
}

/// The simulated cell's whole state.
#[derive(Debug)]
pub struct SimWorld {
    /// The scenario (immutable).
    pub scenario: Arc<Scenario>,
    /// The arm as it really is (nominal plus kinematic errors).
    pub true_model: RobotModel,
    /// Current joints (deg).
    pub joints: Joints,
    /// Where the flange really is (true kinematics plus repeatability noise).
    pub true_flange: Location,
    /// The controller's active tool.
    pub tool: Location,
    /// Controller status flags.
    pub status: RobotStatus,
    /// The laser source.
    pub laser: beam::LaserSim,
    /// Robot repeatability noise.
    pub robot_rng: ChaCha8Rng,
    /// Sensor noise.
    pub sensor_rng: ChaCha8Rng,
    /// Analyzer noise.
    pub analyzer_rng: ChaCha8Rng,
    /// Moves completed.
    pub moves: usize,
    /// Sensor readings taken.
    pub readings: usize,
    /// STOP commands received by the robot.
    pub stops: usize,
    /// Total motion time (s).
    pub motion_time_s: f64,
    /// Per workpiece, the sample index of the last sensor hit (search hint).
    pub seam_hint: Vec<Option<usize>>,
    /// The cell's timing: the controller's position reports, the sensor's
    /// exposure, latency and clock (issue 14).
    pub timing: timing::Timing,
    /// Jitter of the position reports.
    pub timing_rng: ChaCha8Rng,
    /// A continuous motion in progress (or ended, reports still arriving).
    pub path: Option<continuous::PathMotion>,
}

impl SimWorld {
    /// Build the world at the scenario's start joints.
    #[must_use]
    pub fn new(scenario: Arc<Scenario>) -> Self {
        let mut kin = stream(scenario.seed, 0xC1);
        let true_model = perturbed_model(&scenario, &mut kin);
        let joints = start_joints(&scenario);
        let mut w = Self {
            true_flange: true_model.forward(&joints),
            true_model,
            joints,
            tool: scenario.sensor_tool.assumed,
            status: RobotStatus {
                enabled: true,
                ..RobotStatus::default()
            },
            laser: beam::LaserSim::default(),
            robot_rng: stream(scenario.seed, 0x01),
            sensor_rng: stream(scenario.seed, 0x02),
            analyzer_rng: stream(scenario.seed, 0x03),
            moves: 0,
            readings: 0,
            stops: 0,
            motion_time_s: 0.0,
            seam_hint: vec![None; scenario.workpieces.len()],
            timing: scenario.timing,
            timing_rng: stream(scenario.seed, 0x04),
            path: None,
            scenario,
        };
        w.set_joints(joints);
        w
    }

    /// Put the arm at `q`: the true flange follows, with a fresh repeatability error.
    pub fn set_joints(&mut self, q: Joints) {
        self.joints = q;
        let exact = self.true_model.forward(&q);
        self.true_flange = robot::with_repeatability(self, exact);
    }

    /// Would the tool bodies (sensor housing, laser nozzle) at joints `q` be
    /// inside a workpiece?
    ///
    /// # Errors
    /// [`DeviceError::Collision`] with the part and the depth.
    pub fn check_collision(&self, q: &Joints) -> Result<(), DeviceError> {
        let flange = self.true_model.forward(q);
        let sc = &self.scenario;
        let parts = [
            (
                "sensor housing",
                sc.sensor_tool.truth,
                sc.sensor.standoff_mm,
            ),
            ("laser nozzle", sc.laser_tool.truth, sc.laser.standoff_mm),
        ];
        for (part, tool, standoff) in parts {
            let tcp = flange * tool;
            // From the body's lowest point up the tool axis toward the flange.
            let bottom = tcp.transform_point(&Vector3::new(0.0, 0.0, -standoff));
            let top = flange.position();
            for i in 0..=4 {
                let p = bottom + (top - bottom) * (f64::from(i) / 4.0);
                for wp in &sc.workpieces {
                    let local = wp.frame.inverse_transform_point(&p);
                    if let Some(h) = wp.height_above_surface(&local)
                        && h < 0.0
                        && h > -workpiece::BODY_DEPTH_MM
                    {
                        return Err(DeviceError::Collision {
                            part: part.to_owned(),
                            with: wp.name.clone(),
                            depth_mm: -h,
                        });
                    }
                }
            }
        }
        Ok(())
    }
}

/// The scenario's start joints, or — when it gives none — the configuration
/// with the largest joint margin that puts the assumed sensor TCP 50 mm
/// above the first start pose.
fn start_joints(sc: &Scenario) -> Joints {
    if let Some(q) = sc.robot.start_joints {
        return q;
    }
    // READY (the arm straight up) breaks ties; the posture itself is the one
    // with the largest margin from every limit and from the wrist singularity,
    // as the motion planner would choose it for the first pose.
    let reference = [0.0, -90.0, 90.0, 0.0, 0.0, 0.0];
    let l = layout_of(sc);
    [
        l.calibration_start,
        l.teach_start,
        l.focus_start
            .map(|f| f * sc.laser_tool.assumed.inverse() * sc.sensor_tool.assumed),
    ]
    .into_iter()
    .flatten()
    .find_map(|tcp| {
        let above = tcp.shift(0.0, 0.0, 50.0);
        crate::backend::motion::best_solution(
            &sc.robot.model,
            &(above * sc.sensor_tool.assumed.inverse()),
            &reference,
        )
    })
    .unwrap_or(reference)
}

/// The true arm: the nominal model with seeded link-length and joint-offset errors.
fn perturbed_model(sc: &Scenario, rng: &mut ChaCha8Rng) -> RobotModel {
    let mut m = sc.robot.model.clone();
    let s_mm = sc.noise.kinematic_um * 1e-3;
    let s_deg = sc.noise.kinematic_deg;
    if s_mm == 0.0 && s_deg == 0.0 {
        return m;
    }
    let mut draw = |s: f64| -> f64 {
        let z: f64 = rng.sample(StandardNormal);
        z * s
    };
    m.upper_arm_mm += draw(s_mm);
    m.forearm_mm += draw(s_mm);
    m.flange_mm += draw(s_mm);
    m.shoulder_lateral_mm += draw(s_mm);
    m.elbow_offset_mm += draw(s_mm);
    for o in &mut m.joint_offset_deg {
        *o += draw(s_deg);
    }
    m
}

/// Real time for the GUI, virtual for tests and the CLI.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum TimeMode {
    /// Instant and deterministic.
    Virtual,
    /// Wall-clock time, `speed` times faster than real.
    Real {
        /// Speed factor (1 = real time).
        speed: f64,
    },
}

/// A simulated cell: builds the device handles and gives tests a way to
/// inject faults and read the truth.
#[derive(Clone)]
pub struct SimCell {
    world: Arc<Mutex<SimWorld>>,
    clock: Arc<dyn Clock>,
    stop: StopSignal,
}

impl std::fmt::Debug for SimCell {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SimCell").finish_non_exhaustive()
    }
}

impl SimCell {
    /// A simulated cell for `scenario`.
    #[must_use]
    pub fn new(scenario: Scenario, time: TimeMode) -> Self {
        Self::with_stop(scenario, time, StopSignal::new())
    }

    /// A simulated cell whose devices obey `stop` (the backend's STOP signal).
    #[must_use]
    pub fn with_stop(scenario: Scenario, time: TimeMode, stop: StopSignal) -> Self {
        let clock: Arc<dyn Clock> = match time {
            TimeMode::Virtual => Arc::new(VirtualClock::new()),
            TimeMode::Real { speed } => Arc::new(RealClock::new(speed)),
        };
        Self {
            world: Arc::new(Mutex::new(SimWorld::new(Arc::new(scenario)))),
            clock,
            stop,
        }
    }

    /// The scenario.
    #[must_use]
    pub fn scenario(&self) -> Arc<Scenario> {
        Arc::clone(&lock(&self.world).scenario)
    }

    /// Lock the world (tests, fault injection, the protocol's simulated device).
    pub fn world(&self) -> MutexGuard<'_, SimWorld> {
        lock(&self.world)
    }

    /// The cell's clock.
    #[must_use]
    pub fn clock(&self) -> Arc<dyn Clock> {
        Arc::clone(&self.clock)
    }

    /// The STOP signal every device of this cell obeys.
    #[must_use]
    pub fn stop_signal(&self) -> StopSignal {
        self.stop.clone()
    }

    /// Release (`false`) or hold (`true`) the enabling device.
    pub fn set_enabled(&self, enabled: bool) {
        lock(&self.world).status.enabled = enabled;
    }

    /// Press (`true`) or release the emergency stop. Pressing it also
    /// switches the laser off, as the hardware interlock does.
    pub fn set_estop(&self, pressed: bool) {
        let now = self.clock.now_s();
        let mut w = lock(&self.world);
        w.status.estop = pressed;
        if pressed {
            w.laser.off(now);
            w.status.enabled = false;
        }
    }

    /// Raise (`Some`) or clear a controller fault.
    pub fn set_fault(&self, fault: Option<String>) {
        lock(&self.world).status.fault = fault;
    }

    /// Put the arm at joints `q` directly (tests and scenario setup).
    pub fn teleport(&self, q: Joints) {
        lock(&self.world).set_joints(q);
    }

    /// The layout an operator would give, from the scenario (its `[start]`
    /// table, else positions derived from the workpieces).
    #[must_use]
    pub fn layout(&self) -> CellLayout {
        layout_of(&self.scenario())
    }

    /// A [`Cell`] over this simulator, the robot inside the safety guard.
    #[must_use]
    pub fn cell(&self) -> Cell {
        let sc = self.scenario();
        let robot = robot::SimRobot::new(Arc::clone(&self.world), self.clock(), self.stop.clone());
        Cell {
            robot: Box::new(SafetyGuard::new(robot, sc.guard_limits())),
            sensor: Box::new(sensor::SimSensor::new(
                Arc::clone(&self.world),
                self.clock(),
                self.stop.clone(),
            )),
            analyzer: beam::SimAnalyzer::new(
                Arc::clone(&self.world),
                self.clock(),
                self.stop.clone(),
            )
            .map(|a| Box::new(a) as Box<dyn crate::backend::devices::BeamAnalyzer>),
            laser: Some(Box::new(beam::SimLaser::new(
                Arc::clone(&self.world),
                self.clock(),
            ))),
            clock: self.clock(),
            stop: self.stop.clone(),
            truth: Some(Box::new(SimTruth {
                world: Arc::clone(&self.world),
            })),
            layout: layout_of(&sc),
            tools: CellTools {
                sensor: sc.sensor_tool.assumed,
                laser: sc.laser_tool.assumed,
            },
            mode: CellMode::Simulator {
                scenario: sc.name.clone(),
            },
        }
    }
}

/// The sensor TCP orientation over a seam point: xs along the tangent, zs
/// into the surface (−normal), ys = zs × xs.
#[must_use]
pub fn seam_frame(p: &Vector3<f64>, t: &Vector3<f64>, n: &Vector3<f64>) -> Location {
    let z = -n;
    let x = (t - z * t.dot(&z)).normalize();
    let y = z.cross(&x);
    Location::from_parts(*p, Matrix3::from_columns(&[x, y, z]))
}

impl Scenario {
    /// The cell this scenario describes, as a serial cell is told it: the
    /// robot's model, the guard's limits, the assumed tools and the layout
    /// (`seampilot sim-device` runs the same scenario behind the line).
    #[must_use]
    pub fn description(&self) -> CellDescription {
        CellDescription {
            model: self.robot.model.clone(),
            safety: self.guard_limits(),
            tools: CellTools {
                sensor: self.sensor_tool.assumed,
                laser: self.laser_tool.assumed,
            },
            layout: layout_of(self),
        }
    }
}

impl Scenario {
    /// The guard's limits for this cell: the scenario's, with the tool
    /// bodies (the sensor housing and the laser nozzle, each ending its
    /// stand-off before its assumed TCP) unless the scenario names its own,
    /// and every workpiece as a keep-out beside any the scenario names. The
    /// PC knows them as an integrator's cell file would tell it: the
    /// simulator's own collision check stays the truth behind them.
    #[must_use]
    pub fn guard_limits(&self) -> crate::model::SafetyLimits {
        let mut l = self.safety.clone();
        if l.tool_bodies.is_empty() {
            l.tool_bodies = vec![
                crate::model::ToolBody::before_tcp(
                    "sensor housing",
                    &self.sensor_tool.assumed,
                    self.sensor.standoff_mm,
                ),
                crate::model::ToolBody::before_tcp(
                    "laser nozzle",
                    &self.laser_tool.assumed,
                    self.laser.standoff_mm,
                ),
            ];
        }
        l.keep_out
            .extend(self.workpieces.iter().map(workpiece::Workpiece::keep_out));
        l
    }
}

/// Operator hints from a scenario: its `[start]` poses, else the obvious
/// places (the calibration seam's middle, the analyzer's centre, 2 mm into the
/// seam to teach).
#[must_use]
pub fn layout_of(sc: &Scenario) -> CellLayout {
    let plates = sc
        .workpieces
        .iter()
        .find(|w| matches!(w.shape, SeamShape::CalibrationPlates { .. }));
    let calibration = sc.start.calibration.or_else(|| {
        plates.map(|w| {
            let c = w.eval_world(0.0);
            seam_frame(&c.p, &c.t, &c.n)
        })
    });
    let focus = sc
        .start
        .focus
        .or_else(|| sc.analyzer.map(|a| a.frame * Location::rx(180.0)));
    let teach_wp = sc.start.teach_workpiece.or_else(|| {
        sc.workpieces
            .iter()
            .position(|w| !matches!(w.shape, SeamShape::CalibrationPlates { .. }))
    });
    let teach = sc.start.teach.or_else(|| {
        teach_wp.and_then(|i| sc.workpieces.get(i)).map(|w| {
            let (u0, _) = w.u_range();
            let c = w.eval_world(u0 + 2.0);
            seam_frame(&c.p, &c.t, &c.n)
        })
    });
    CellLayout {
        calibration_start: calibration,
        focus_start: focus,
        teach_start: teach,
        analyzer_plane: sc.analyzer.map(|a| a.frame),
    }
}

/// The simulator's ground truth, as a [`GroundTruth`].
struct SimTruth {
    world: Arc<Mutex<SimWorld>>,
}

impl SimTruth {
    fn proximity(w: &SimWorld, k: usize, p: &Vector3<f64>) -> Option<SeamProximity> {
        let wp = w.scenario.workpieces.get(k)?;
        let u = wp.nearest_u(p)?;
        let c = wp.eval_world(u);
        Some(SeamProximity {
            point: c.p,
            tangent: c.t,
            normal: c.n,
            distance_mm: (c.p - p).norm(),
            arc_mm: wp.arc_at(u),
            workpiece: k,
        })
    }
}

impl GroundTruth for SimTruth {
    fn true_sensor_tool(&self) -> Location {
        lock(&self.world).scenario.sensor_tool.truth
    }

    fn true_laser_tool(&self) -> Location {
        lock(&self.world).scenario.laser_tool.truth
    }

    fn true_flange(&self) -> Location {
        lock(&self.world).true_flange
    }

    fn nearest_seam(&self, p_world: &Vector3<f64>) -> Option<SeamProximity> {
        let w = lock(&self.world);
        (0..w.scenario.workpieces.len())
            .filter_map(|k| Self::proximity(&w, k, p_world))
            .min_by(|a, b| a.distance_mm.total_cmp(&b.distance_mm))
    }

    fn nearest_seam_on(&self, workpiece: usize, p_world: &Vector3<f64>) -> Option<SeamProximity> {
        let w = lock(&self.world);
        Self::proximity(&w, workpiece, p_world)
    }
}
