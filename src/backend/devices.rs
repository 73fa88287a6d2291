//! The cell's devices as small traits (SPEC §3): robot, seam sensor, beam
//! analyzer, laser. The simulator (`crate::sim`), the serial hardware driver
//! and test fakes implement them; procedures see only these traits.

use serde::{Deserialize, Serialize};

use crate::geometry::{Joints, KinematicsError, Location, RobotModel};
pub use crate::model::seam::SeamPoint;

/// One sensor reading: a seam point, or *seam lost*.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct SeamReading {
    /// Time of the reading on the cell's clock (s).
    pub t_s: f64,
    /// The seam, or `None` when the seam is lost (outside the view, past its end).
    pub point: Option<SeamPoint>,
    /// The sensor's own stamp of the reading (its clock, mid-exposure, s),
    /// when it stamps them: on the move this, not `t_s`, says where the
    /// robot was (`backend::timing`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stamp_s: Option<f64>,
}

impl SeamReading {
    /// A valid reading.
    #[must_use]
    pub fn valid(t_s: f64, point: SeamPoint) -> Self {
        Self {
            t_s,
            point: Some(point),
            stamp_s: None,
        }
    }

    /// A *seam lost* reading.
    #[must_use]
    pub fn lost(t_s: f64) -> Self {
        Self {
            t_s,
            point: None,
            stamp_s: None,
        }
    }

    /// The same reading with the sensor's stamp.
    #[must_use]
    pub fn stamped(self, stamp_s: f64) -> Self {
        Self {
            stamp_s: Some(stamp_s),
            ..self
        }
    }

    /// True for a reading with a finite seam point.
    #[must_use]
    pub fn is_valid(&self) -> bool {
        self.point.is_some_and(|p| p.is_finite())
    }
}

/// How the robot gets to its target.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum MotionKind {
    /// Straight line of the TCP in Cartesian space (V+ `MOVES`).
    Linear,
    /// Joint-interpolated (V+ `MOVE`).
    Joint,
}

/// Who asked for a motion; the safety guard applies different limits.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum MoveOrigin {
    /// An operator at the pendant (jog, move-to).
    Operator,
    /// A procedure, not based on a sensor reading (a planned pose).
    Automatic,
    /// A procedure, computed from this sensor reading: refused if it is not valid.
    Guided(SeamReading),
}

/// A motion request: the TCP (flange : active tool) to `target` in the world.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct MoveRequest {
    /// Where the TCP must go (world).
    pub target: Location,
    /// Cartesian speed of the TCP (mm/s).
    pub speed_mm_s: f64,
    /// Straight line or joint-interpolated.
    pub kind: MotionKind,
    /// Who asked, and on what basis.
    pub origin: MoveOrigin,
    /// For a joint move: the joints to end at (V+'s precision point), so the
    /// arm configuration and the turns of J4 and J6 are the planner's choice,
    /// not the controller's nearest solution. They must put the TCP at
    /// `target`. `None`: the controller picks the nearest configuration.
    #[serde(default)]
    pub joints: Option<Joints>,
}

impl MoveRequest {
    /// A straight-line automatic move.
    #[must_use]
    pub fn linear(target: Location, speed_mm_s: f64) -> Self {
        Self {
            target,
            speed_mm_s,
            kind: MotionKind::Linear,
            origin: MoveOrigin::Automatic,
            joints: None,
        }
    }

    /// A straight-line move computed from a sensor reading.
    #[must_use]
    pub fn guided(target: Location, speed_mm_s: f64, reading: SeamReading) -> Self {
        Self {
            target,
            speed_mm_s,
            kind: MotionKind::Linear,
            origin: MoveOrigin::Guided(reading),
            joints: None,
        }
    }

    /// An operator's move (jog or move-to).
    #[must_use]
    pub fn operator(target: Location, speed_mm_s: f64, kind: MotionKind) -> Self {
        Self {
            target,
            speed_mm_s,
            kind,
            origin: MoveOrigin::Operator,
            joints: None,
        }
    }

    /// An automatic joint move that ends at the joints `joints` (which put
    /// the TCP at `target`): how a planner changes configuration.
    #[must_use]
    pub fn to_joints(target: Location, joints: Joints, speed_mm_s: f64) -> Self {
        Self {
            target,
            speed_mm_s,
            kind: MotionKind::Joint,
            origin: MoveOrigin::Automatic,
            joints: Some(joints),
        }
    }
}

/// What a finished move reports.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct MoveReport {
    /// The joints at the end of the move (deg).
    pub joints: Joints,
    /// Time from the command to standstill, settling included (s).
    pub duration_s: f64,
}

/// The controller's status flags.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct RobotStatus {
    /// Arm power on and the enabling device held: motion is possible.
    pub enabled: bool,
    /// Emergency stop pressed.
    pub estop: bool,
    /// A motion is in progress.
    pub moving: bool,
    /// A controller fault, if any.
    pub fault: Option<String>,
}

impl RobotStatus {
    /// May the robot move now?
    #[must_use]
    pub fn can_move(&self) -> bool {
        self.enabled && !self.estop && self.fault.is_none()
    }
}

/// Where the robot is, as its controller knows it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RobotState {
    /// The TCP (flange : tool) in the world, by the controller's kinematics.
    pub tcp: Location,
    /// The flange in the world, by the controller's kinematics.
    pub flange: Location,
    /// Joint angles (deg).
    pub joints: Joints,
    /// The active tool.
    pub tool: Location,
    /// Status flags.
    pub status: RobotStatus,
}

/// The sensor's fixed properties.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct SensorInfo {
    /// Angle between projection and observation (deg); xs = zs / tan α.
    pub alpha_deg: f64,
    /// Sample rate (Hz).
    pub rate_hz: f64,
    /// Half width of the field of view across the seam (mm).
    pub fov_y_mm: f64,
    /// Half depth of the field of view along zs (mm).
    pub fov_z_mm: f64,
}

impl Default for SensorInfo {
    fn default() -> Self {
        Self {
            alpha_deg: 50.0,
            rate_hz: 200.0,
            fov_y_mm: 8.0,
            fov_z_mm: 10.0,
        }
    }
}

/// One beam-analyzer measurement in its measurement plane.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct BeamMeasurement {
    /// Time on the cell's clock (s).
    pub t_s: f64,
    /// Second-moment (D4σ) diameter along the plane's x axis (µm).
    pub d4s_x_um: f64,
    /// Second-moment (D4σ) diameter along the plane's y axis (µm).
    pub d4s_y_um: f64,
    /// Beam centroid in the plane, x (mm).
    pub centroid_x_mm: f64,
    /// Beam centroid in the plane, y (mm).
    pub centroid_y_mm: f64,
    /// Measured power (W).
    pub power_w: f64,
}

impl BeamMeasurement {
    /// The mean of the two D4σ diameters (µm).
    #[must_use]
    pub fn diameter_um(&self) -> f64 {
        0.5 * (self.d4s_x_um + self.d4s_y_um)
    }
}

/// The beam analyzer's fixed properties.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct AnalyzerInfo {
    /// The highest beam power it may be exposed to (W).
    pub rated_power_w: f64,
    /// Half width of the square measuring area (mm).
    pub half_aperture_mm: f64,
}

/// The laser source's state.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum LaserState {
    /// Shutter closed, not armed.
    Off,
    /// Armed: ready to fire on command.
    Armed,
    /// Emitting at `power_w` until the pulse ends.
    Firing {
        /// Output power (W).
        power_w: f64,
        /// Time left in the current pulse (s).
        remaining_s: f64,
    },
}

/// Every way a device can fail. The numbers that explain a failure travel with it.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum DeviceError {
    /// The target cannot be reached (out of reach or a joint limit).
    #[error("unreachable: {0}")]
    Unreachable(#[from] KinematicsError),
    /// The safety guard refused the motion.
    #[error("refused by the safety guard: {0}")]
    Refused(#[from] crate::backend::guard::SafetyError),
    /// The controller is not enabled (arm power off or enabling device released).
    #[error("robot not enabled")]
    NotEnabled,
    /// The emergency stop is pressed.
    #[error("emergency stop")]
    EStop,
    /// The controller reports a fault.
    #[error("controller fault: {0}")]
    Fault(String),
    /// The motion was interrupted by STOP.
    #[error("stopped by the operator")]
    Stopped,
    /// The tool would hit the workpiece.
    #[error("collision: the {part} would be {depth_mm:.1} mm inside the {with}")]
    Collision {
        /// Which part of the tool.
        part: String,
        /// What it would hit.
        with: String,
        /// How far into it (mm).
        depth_mm: f64,
    },
    /// No reply in time. `what` ends with the port, so the message names it last.
    #[error("no reply after {after_s:.2} s to {what}")]
    Timeout {
        /// The request.
        what: String,
        /// How long we waited (s).
        after_s: f64,
    },
    /// The link to the device is gone.
    #[error("device disconnected: {port}")]
    Disconnected {
        /// The port or device name.
        port: String,
    },
    /// The line cannot be opened (no such port, busy, permissions).
    #[error("cannot open the line ({reason}): {port}")]
    Unavailable {
        /// Why, as the operating system says.
        reason: String,
        /// The port or device name.
        port: String,
    },
    /// A malformed or unexpected message on the link.
    #[error("protocol error: {0}")]
    Protocol(String),
    /// The device answered with an error code.
    #[error("device error {code}: {message}")]
    Remote {
        /// The device's error code.
        code: u16,
        /// Its message.
        message: String,
    },
    /// The device cannot do what was asked (a cell without continuous motion).
    #[error("not supported by this cell: {0}")]
    Unsupported(String),
    /// The analyzer saw no beam (the laser is not firing).
    #[error("beam analyzer: no beam in the measurement plane")]
    NoBeam,
    /// The beam exceeds the analyzer's rating or saturates its detector.
    #[error("beam analyzer saturated: {power_w:.0} W on a {rated_w:.0} W rating")]
    Saturated {
        /// Incident power (W).
        power_w: f64,
        /// The analyzer's rating (W).
        rated_w: f64,
    },
    /// The beam is (partly) outside the analyzer's measuring area.
    #[error(
        "beam outside the analyzer's measuring area: centroid {offset_mm:.2} mm from centre, footprint {footprint_mm:.2} mm, area ±{half_aperture_mm:.1} mm"
    )]
    BeamOutside {
        /// Distance of the beam's centre from the area's centre (mm).
        offset_mm: f64,
        /// Footprint diameter (mm).
        footprint_mm: f64,
        /// Half width of the area (mm).
        half_aperture_mm: f64,
    },
    /// A laser command in the wrong state (fire before arm, …).
    #[error("laser: {0}")]
    Laser(String),
    /// The cell has no such device.
    #[error("the cell has no {0}")]
    Missing(&'static str),
}

impl DeviceError {
    /// Errors after which the robot must be considered stopped and the cell
    /// re-checked before anything else (E-stop, enable released, link lost, fault).
    #[must_use]
    pub fn is_cell_fault(&self) -> bool {
        matches!(
            self,
            Self::NotEnabled
                | Self::EStop
                | Self::Fault(_)
                | Self::Disconnected { .. }
                | Self::Unavailable { .. }
                | Self::Timeout { .. }
                | Self::Collision { .. }
        )
    }
}

/// A continuous motion (issue 14, V+ `MOVES` with continuous-path
/// blending): the TCP follows the segments through `waypoints` without
/// stopping at them, corners rounded over `blend_mm`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PathRequest {
    /// The TCP's waypoints (world), after the current one.
    pub waypoints: Vec<Location>,
    /// Cartesian speed of the TCP (mm/s); the robot slows where the corners,
    /// the reorientation or the end ask.
    pub speed_mm_s: f64,
    /// Half the length of a corner's blend, at most (mm).
    pub blend_mm: f64,
    /// The sensor reading the waypoints were computed from, if they were:
    /// the guard refuses them when it is not valid (no motion on invalid
    /// sensor data). Re-planning is by appending: a procedure keeps only a
    /// short look-ahead queued, so what it learns reaches the path soon.
    pub basis: Option<SeamReading>,
}

/// Where a continuous motion stands.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct PathProgress {
    /// Still moving.
    pub moving: bool,
    /// Travelled along the waypoints so far (mm).
    pub travelled_mm: f64,
    /// Left to the last waypoint (mm).
    pub remaining_mm: f64,
    /// The TCP's speed now (mm/s).
    pub speed_mm_s: f64,
}

/// The position reports of a continuous motion that have arrived since the
/// last look, and where it stands.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct PathReports {
    /// The controller's TCP, stamped on its clock, in order.
    pub poses: Vec<crate::model::timing::StampedPose>,
    /// The motion now.
    pub progress: PathProgress,
}

/// The robot arm with its controller.
pub trait Robot: Send {
    /// The kinematic model the controller computes with.
    fn model(&self) -> &RobotModel;

    /// Move the TCP (flange : active tool) to `req.target`; returns at standstill.
    ///
    /// # Errors
    /// Unreachable target, not enabled, E-stop, STOP during the motion, link failure.
    fn move_to(&mut self, req: &MoveRequest) -> Result<MoveReport, DeviceError>;

    /// Would `move_to(req)` be accepted now? Nothing moves. Planners use it
    /// to keep their poses reachable, within the limits and (where the cell
    /// knows its workpieces) collision-free.
    ///
    /// # Errors
    /// The error `move_to` would return before moving.
    fn check_move(&mut self, req: &MoveRequest) -> Result<(), DeviceError>;

    /// The controller's current location, joints, tool and status.
    ///
    /// # Errors
    /// Link failure.
    fn state(&mut self) -> Result<RobotState, DeviceError>;

    /// The limits the safety guard around this robot enforces (`None` for
    /// a robot without one): planners check what they plan against them
    /// before the first motion (`crate::backend::guard::Checker`), without a
    /// round trip to the controller for each piece.
    fn guard_limits(&self) -> Option<&crate::model::cell::SafetyLimits> {
        None
    }

    /// How long the PC takes to hear where the arm is and to get a command
    /// to it: a request's round trip on the line as measured so far (s); 0
    /// in process. Planning on the move keeps its queue this much further
    /// ahead.
    fn line_delay_s(&self) -> f64 {
        0.0
    }

    /// The controller's status (enable, E-stop, moving, fault), as cheaply
    /// as the cell can say it: over the line the status the heartbeat and
    /// the status events keep, without a request.
    ///
    /// # Errors
    /// Link failure.
    fn status(&mut self) -> Result<RobotStatus, DeviceError> {
        self.state().map(|s| s.status)
    }

    /// Make `tool` the active tool (the TCP becomes flange : tool).
    ///
    /// # Errors
    /// Link failure, or a motion in progress.
    fn set_tool(&mut self, tool: &Location) -> Result<(), DeviceError>;

    /// Stop any motion now (decelerate on the path). Always safe to call.
    ///
    /// # Errors
    /// Link failure (the controller's heartbeat watchdog then stops it).
    fn stop(&mut self) -> Result<(), DeviceError>;

    /// Start a continuous motion from where the TCP is, or extend (or
    /// re-plan) the one in progress. Returns at once: the robot moves while
    /// the caller reads the sensor and [`Robot::path_reports`].
    ///
    /// # Errors
    /// A cell without continuous motion, a refusal, not enabled.
    fn path(&mut self, req: &PathRequest) -> Result<(), DeviceError> {
        let _ = req;
        Err(DeviceError::Unsupported("continuous motion".into()))
    }

    /// The continuous motion's position reports since the last call.
    ///
    /// # Errors
    /// A cell without continuous motion, a link failure.
    fn path_reports(&mut self) -> Result<PathReports, DeviceError> {
        Err(DeviceError::Unsupported("continuous motion".into()))
    }
}

impl<R: Robot + ?Sized> Robot for Box<R> {
    fn model(&self) -> &RobotModel {
        (**self).model()
    }
    fn move_to(&mut self, req: &MoveRequest) -> Result<MoveReport, DeviceError> {
        (**self).move_to(req)
    }
    fn check_move(&mut self, req: &MoveRequest) -> Result<(), DeviceError> {
        (**self).check_move(req)
    }
    fn state(&mut self) -> Result<RobotState, DeviceError> {
        (**self).state()
    }
    fn guard_limits(&self) -> Option<&crate::model::cell::SafetyLimits> {
        (**self).guard_limits()
    }
    fn line_delay_s(&self) -> f64 {
        (**self).line_delay_s()
    }
    fn status(&mut self) -> Result<RobotStatus, DeviceError> {
        (**self).status()
    }
    fn set_tool(&mut self, tool: &Location) -> Result<(), DeviceError> {
        (**self).set_tool(tool)
    }
    fn stop(&mut self) -> Result<(), DeviceError> {
        (**self).stop()
    }
    fn path(&mut self, req: &PathRequest) -> Result<(), DeviceError> {
        (**self).path(req)
    }
    fn path_reports(&mut self) -> Result<PathReports, DeviceError> {
        (**self).path_reports()
    }
}

/// The seam-tracking sensor.
pub trait SeamSensor: Send {
    /// Fixed properties (α, rate, field of view).
    fn info(&self) -> SensorInfo;

    /// The next reading (waits for the next sample at the sensor's rate).
    ///
    /// # Errors
    /// Link failure.
    fn read(&mut self) -> Result<SeamReading, DeviceError>;

    /// The mean of the next `n` readings; *seam lost* if any of them is lost.
    /// xs is recomputed from the mean zs (xs = zs / tan α).
    ///
    /// # Errors
    /// Link failure.
    fn read_averaged(&mut self, n: usize) -> Result<SeamReading, DeviceError> {
        let n = n.max(1);
        let tan_alpha = self.info().alpha_deg.to_radians().tan();
        let (mut ys, mut zs, mut rho) = (0.0, 0.0, 0.0);
        let mut last_t = 0.0;
        for _ in 0..n {
            let r = self.read()?;
            last_t = r.t_s;
            match r.point {
                Some(p) if p.is_finite() => {
                    ys += p.ys_mm;
                    zs += p.zs_mm;
                    rho += p.rho_deg;
                }
                _ => return Ok(SeamReading::lost(r.t_s)),
            }
        }
        let k = n as f64;
        Ok(SeamReading::valid(
            last_t,
            SeamPoint {
                xs_mm: zs / k / tan_alpha,
                ys_mm: ys / k,
                zs_mm: zs / k,
                rho_deg: rho / k,
            },
        ))
    }
}

/// The beam analyzer (its measurement plane replaces the calibration plane S).
pub trait BeamAnalyzer: Send {
    /// Fixed properties.
    fn info(&self) -> AnalyzerInfo;

    /// One measurement; the laser must be firing.
    ///
    /// # Errors
    /// No beam, saturation, beam outside the measuring area, link failure.
    fn measure(&mut self) -> Result<BeamMeasurement, DeviceError>;
}

/// The high-power laser source.
pub trait Laser: Send {
    /// The highest power the source can deliver (W).
    fn max_power_w(&self) -> f64;

    /// Arm the source (interlocks closed, ready to fire).
    ///
    /// # Errors
    /// Interlock open, link failure.
    fn arm(&mut self) -> Result<(), DeviceError>;

    /// Emit at `power_w` for at most `duration_s`; the source switches itself
    /// off when the time is up. Must be armed.
    ///
    /// # Errors
    /// Not armed, power above the source's maximum, link failure.
    fn fire(&mut self, power_w: f64, duration_s: f64) -> Result<(), DeviceError>;

    /// Stop emission and disarm. Always safe to call.
    ///
    /// # Errors
    /// Link failure.
    fn off(&mut self) -> Result<(), DeviceError>;

    /// The current state.
    ///
    /// # Errors
    /// Link failure.
    fn state(&mut self) -> Result<LaserState, DeviceError>;
}
