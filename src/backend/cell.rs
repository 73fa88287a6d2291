//! The cell as procedures see it: the devices (behind their traits), a clock,
//! the STOP signal every device honours, the layout hints an operator would
//! give, and — from the simulator only — the ground truth.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::time::{Duration, Instant};

use nalgebra::Vector3;

use super::devices::{BeamAnalyzer, DeviceError, Laser, Robot, SeamSensor};
use crate::geometry::Location;
pub use crate::model::cell::{CellLayout, CellMode, CellTools, ToolKind};

/// STOP, shared by everyone who can raise it and every device that must obey.
/// Raising is lock-free and immediate; devices poll it while they wait.
#[derive(Clone, Debug, Default)]
pub struct StopSignal(Arc<AtomicBool>);

impl StopSignal {
    /// A fresh, lowered signal.
    #[must_use]
    pub fn new() -> Self {
        Self::default()
    }

    /// Raise STOP.
    pub fn raise(&self) {
        self.0.store(true, Ordering::SeqCst);
    }

    /// Lower it again (the backend does, once the cell is stopped and reported).
    pub fn clear(&self) {
        self.0.store(false, Ordering::SeqCst);
    }

    /// Is STOP raised?
    #[must_use]
    pub fn is_raised(&self) -> bool {
        self.0.load(Ordering::SeqCst)
    }
}

/// The cell's time base: virtual (tests, CLI) or real (GUI, hardware).
pub trait Clock: Send + Sync {
    /// Seconds since the cell started.
    fn now_s(&self) -> f64;

    /// Let `dt_s` seconds of cell time pass. A virtual clock returns at once;
    /// a real clock sleeps. Returns the time actually waited, less than `dt_s`
    /// when `stop` was raised meanwhile.
    fn wait(&self, dt_s: f64, stop: &StopSignal) -> f64;
}

/// A clock that jumps: instant and deterministic.
#[derive(Debug, Default)]
pub struct VirtualClock {
    bits: AtomicU64,
}

impl VirtualClock {
    /// A clock at t = 0.
    #[must_use]
    pub fn new() -> Self {
        Self::default()
    }
}

impl Clock for VirtualClock {
    fn now_s(&self) -> f64 {
        f64::from_bits(self.bits.load(Ordering::SeqCst))
    }

    fn wait(&self, dt_s: f64, stop: &StopSignal) -> f64 {
        if stop.is_raised() || !(dt_s > 0.0) {
            return 0.0;
        }
        let mut cur = self.bits.load(Ordering::SeqCst);
        loop {
            let next = (f64::from_bits(cur) + dt_s).to_bits();
            match self
                .bits
                .compare_exchange(cur, next, Ordering::SeqCst, Ordering::SeqCst)
            {
                Ok(_) => return dt_s,
                Err(actual) => cur = actual,
            }
        }
    }
}

/// Wall-clock time, optionally faster than real (`speed` = 2 runs twice as fast).
#[derive(Debug)]
pub struct RealClock {
    start: Instant,
    speed: f64,
}

impl RealClock {
    /// A real clock running `speed` times faster than the wall clock.
    #[must_use]
    pub fn new(speed: f64) -> Self {
        Self {
            start: Instant::now(),
            speed: if speed > 0.0 { speed } else { 1.0 },
        }
    }
}

/// Longest sleep between two looks at the STOP signal.
const STOP_POLL: Duration = Duration::from_millis(2);

impl Clock for RealClock {
    fn now_s(&self) -> f64 {
        self.start.elapsed().as_secs_f64() * self.speed
    }

    fn wait(&self, dt_s: f64, stop: &StopSignal) -> f64 {
        if !(dt_s > 0.0) {
            return 0.0;
        }
        let t0 = self.now_s();
        let end = t0 + dt_s;
        loop {
            if stop.is_raised() {
                return self.now_s() - t0;
            }
            let now = self.now_s();
            if now >= end {
                return dt_s;
            }
            let left = Duration::from_secs_f64((end - now) / self.speed);
            std::thread::sleep(left.min(STOP_POLL));
        }
    }
}

/// The nearest point of a true seam (simulator truth).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SeamProximity {
    /// The seam point (world, mm).
    pub point: Vector3<f64>,
    /// The seam's unit tangent there, in the direction of increasing arc length.
    pub tangent: Vector3<f64>,
    /// The product surface's outward unit normal there.
    pub normal: Vector3<f64>,
    /// Distance from the query point (mm).
    pub distance_mm: f64,
    /// Arc length from the seam's start (mm).
    pub arc_mm: f64,
    /// Index of the workpiece in the scenario.
    pub workpiece: usize,
}

/// What only the simulator knows: the truth every procedure's error is measured against.
pub trait GroundTruth: Send {
    /// The sensor TCP as it really is on the flange.
    fn true_sensor_tool(&self) -> Location;
    /// The laser focus as it really is on the flange.
    fn true_laser_tool(&self) -> Location;
    /// Where the flange really is now.
    fn true_flange(&self) -> Location;
    /// The nearest point on any workpiece's seam to `p_world`.
    fn nearest_seam(&self, p_world: &Vector3<f64>) -> Option<SeamProximity>;
    /// The nearest point on one workpiece's seam to `p_world`.
    fn nearest_seam_on(&self, workpiece: usize, p_world: &Vector3<f64>) -> Option<SeamProximity>;
}

/// Everything a procedure may use.
pub struct Cell {
    /// The robot, wrapped in the safety guard.
    pub robot: Box<dyn Robot>,
    /// The seam sensor.
    pub sensor: Box<dyn SeamSensor>,
    /// The beam analyzer, if the cell has one.
    pub analyzer: Option<Box<dyn BeamAnalyzer>>,
    /// The laser source, if the cell has one.
    pub laser: Option<Box<dyn Laser>>,
    /// The cell's time base.
    pub clock: Arc<dyn Clock>,
    /// STOP, honoured by every device.
    pub stop: StopSignal,
    /// The simulator's truth (`None` on hardware).
    pub truth: Option<Box<dyn GroundTruth>>,
    /// Operator hints.
    pub layout: CellLayout,
    /// The tool table (assumed or calibrated).
    pub tools: CellTools,
    /// Simulator or hardware.
    pub mode: CellMode,
}

impl std::fmt::Debug for Cell {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Cell")
            .field("mode", &self.mode)
            .field("tools", &self.tools)
            .field("layout", &self.layout)
            .finish_non_exhaustive()
    }
}

impl Cell {
    /// The cell's time (s).
    #[must_use]
    pub fn now_s(&self) -> f64 {
        self.clock.now_s()
    }

    /// The beam analyzer, or an error naming it.
    pub fn analyzer(&mut self) -> Result<&mut (dyn BeamAnalyzer + 'static), DeviceError> {
        self.analyzer
            .as_deref_mut()
            .ok_or(DeviceError::Missing("beam analyzer"))
    }

    /// The laser, or an error naming it.
    pub fn laser(&mut self) -> Result<&mut (dyn Laser + 'static), DeviceError> {
        self.laser
            .as_deref_mut()
            .ok_or(DeviceError::Missing("laser"))
    }

    /// Bring the cell to a safe state: laser off first, then the robot stopped.
    /// Best effort: every device is told even if another one fails; the first
    /// failure is returned.
    pub fn halt(&mut self) -> Result<(), DeviceError> {
        let laser = self.laser.as_deref_mut().map_or(Ok(()), Laser::off);
        let robot = self.robot.stop();
        laser.and(robot)
    }

    /// Make the given tool active on the robot.
    pub fn use_tool(&mut self, kind: ToolKind) -> Result<(), DeviceError> {
        let tool = self.tools.get(kind);
        self.robot.set_tool(&tool)
    }
}
