//! The safety guard: a wrapper that implements [`Robot`] around any robot and
//! refuses every motion that breaks a limit, before anything moves (SPEC §3).
//!
//! Checks, in order: finite numbers; controller enabled (no E-stop, no fault);
//! Cartesian speed; for automatic moves the step size; for guided moves a valid
//! sensor reading; the target inside the workspace box; and the whole path
//! reachable within the joint limits (straight lines are sampled, so a line
//! through a singularity or out of reach is refused, not started).

use super::devices::{
    DeviceError, MotionKind, MoveOrigin, MoveReport, MoveRequest, PathReports, PathRequest, Robot,
    RobotState, RobotStatus,
};
use crate::geometry::{Joints, KinematicsError, Location, RobotModel};
pub use crate::model::cell::SafetyLimits;

/// The highest Cartesian speed any cell may be configured for (mm/s): far
/// above an RX90's, below what would make every timing meaningless. The
/// scenario bounds (`crate::sim::bounds`) take it from here.
pub const MAX_SPEED_MM_S: f64 = crate::files::limits::MAX_SPEED_MM_S;

/// Why a controller is not enabled, in words.
fn not_enabled_reason(estop: bool, fault: Option<&str>) -> String {
    match (estop, fault) {
        (true, Some(f)) => {
            format!("the emergency stop is pressed and the controller reports a fault: {f}")
        }
        (true, None) => "the emergency stop is pressed".to_owned(),
        (false, Some(f)) => format!("the controller reports a fault: {f}"),
        (false, None) => "arm power is off or the enabling device released".to_owned(),
    }
}

impl SafetyLimits {
    /// Check that the limits describe a real cell: a workspace box with its
    /// minimum below its maximum on every axis, and positive, finite speeds
    /// and steps (a speed of 0 would refuse every motion; infinity none).
    ///
    /// # Errors
    /// The field at fault and what is wrong.
    pub fn validate(&self) -> Result<(), (&'static str, String)> {
        for k in 0..3 {
            let (lo, hi) = (self.workspace_min_mm[k], self.workspace_max_mm[k]);
            if !(lo.is_finite() && hi.is_finite()) {
                return Err(("workspace_min_mm", "expected finite numbers".to_owned()));
            }
            if lo >= hi {
                return Err((
                    "workspace_min_mm",
                    format!(
                        "the workspace minimum must lie below its maximum on every axis: {} is {lo} ≥ {hi}",
                        ["x", "y", "z"][k]
                    ),
                ));
            }
        }
        // (field, value, smallest, largest); 0 itself is never allowed. The
        // path check samples every line at its step: a tiny one would never end.
        for (name, v, min, max) in [
            ("max_speed_mm_s", self.max_speed_mm_s, 0.0, MAX_SPEED_MM_S),
            ("max_auto_step_mm", self.max_auto_step_mm, 0.0, 1000.0),
            (
                "max_auto_rotation_deg",
                self.max_auto_rotation_deg,
                0.0,
                180.0,
            ),
            ("path_check_step_mm", self.path_check_step_mm, 0.1, 100.0),
            ("max_joint_jump_deg", self.max_joint_jump_deg, 0.0, 360.0),
        ] {
            if !(v > 0.0 && v >= min && v <= max) {
                let range = if min > 0.0 {
                    format!("from {min} to {max}")
                } else {
                    format!("above 0 and at most {max}")
                };
                return Err((name, format!("expected a number {range}, got {v}")));
            }
        }
        let c = self.keep_out_clearance_mm;
        if !(c.is_finite() && (0.0..=100.0).contains(&c)) {
            return Err((
                "keep_out_clearance_mm",
                format!("expected a number from 0 to 100, got {c}"),
            ));
        }
        for k in &self.keep_out {
            k.validate().map_err(|m| ("keep_out", m))?;
        }
        for b in &self.tool_bodies {
            if b.tip_mm.iter().any(|v| !v.is_finite()) {
                return Err((
                    "tool_bodies",
                    format!("tool body {:?}: tip_mm must be finite numbers", b.name),
                ));
            }
        }
        Ok(())
    }
}

/// How far inside the arm's reach a continuous path's waypoints must lie
/// (mm). The controller blends the corners on its own curve (V+ `MOVES` in
/// continuous-path mode; the simulator's blended trajectory): over 500
/// placements of the whole reach, teaches on the move whose waypoints the
/// guard took at the edge of reach ended in a controller fault, the blended
/// curve 3–60 µm beyond it. Three times the worst seen.
pub const PATH_REACH_MARGIN_MM: f64 = 0.2;

/// How far inside its limits each joint must be at a continuous path's
/// waypoints (deg), for the same reason: a teach on the move whose waypoint
/// the guard took with joint 3 at its limit ended in a controller fault,
/// the blended curve 0.001° past it.
pub const PATH_JOINT_MARGIN_DEG: f64 = 0.1;

/// A motion the guard refused, with the numbers.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum SafetyError {
    /// The request holds NaN or infinity.
    #[error("the target or speed is not a finite number")]
    NonFinite,
    /// The controller may not move now.
    #[error("the robot is not enabled: {}", not_enabled_reason(*.estop, .fault.as_deref()))]
    NotEnabled {
        /// E-stop pressed.
        estop: bool,
        /// Controller fault.
        fault: Option<String>,
    },
    /// Faster than allowed.
    #[error("speed {requested_mm_s:.1} mm/s exceeds the limit of {limit_mm_s:.1} mm/s")]
    TooFast {
        /// What was asked.
        requested_mm_s: f64,
        /// The limit.
        limit_mm_s: f64,
    },
    /// Zero or negative speed.
    #[error("speed {requested_mm_s} mm/s must be positive")]
    NoSpeed {
        /// What was asked.
        requested_mm_s: f64,
    },
    /// An automatic step longer than allowed.
    #[error("automatic step of {step_mm:.2} mm exceeds the limit of {limit_mm:.2} mm")]
    StepTooLarge {
        /// The step.
        step_mm: f64,
        /// The limit.
        limit_mm: f64,
    },
    /// An automatic reorientation larger than allowed.
    #[error("automatic reorientation of {angle_deg:.2}° exceeds the limit of {limit_deg:.2}°")]
    RotationTooLarge {
        /// The rotation.
        angle_deg: f64,
        /// The limit.
        limit_deg: f64,
    },
    /// A guided move computed from an invalid reading.
    #[error("no motion on an invalid sensor reading (seam lost or not finite)")]
    InvalidReading,
    /// The target is outside the workspace box.
    #[error(
        "target {axis} = {value_mm:.3} mm is outside the workspace [{min_mm:.1}, {max_mm:.1}] mm"
    )]
    OutsideWorkspace {
        /// "x", "y" or "z".
        axis: &'static str,
        /// The target's coordinate.
        value_mm: f64,
        /// Lower bound.
        min_mm: f64,
        /// Upper bound.
        max_mm: f64,
    },
    /// A continuous path's waypoint closer to the edge of the arm's reach
    /// than [`PATH_REACH_MARGIN_MM`]: the controller rounds the corner there
    /// on a curve of its own, which the guard does not see.
    #[error(
        "waypoint {index} of the path lies {slack_mm:.3} mm inside the arm's reach; the guard keeps {margin_mm:.2} mm there for the controller's corner blend"
    )]
    NearReach {
        /// The waypoint's index in the request.
        index: usize,
        /// How far inside the reach it is (mm; negative: outside).
        slack_mm: f64,
        /// [`PATH_REACH_MARGIN_MM`].
        margin_mm: f64,
    },
    /// A continuous path's waypoint with a joint closer to its limit than
    /// [`PATH_JOINT_MARGIN_DEG`].
    #[error(
        "waypoint {index} of the path puts joint {joint} at {value_deg:.3}°, within {margin_deg:.1}° of its limit; the guard keeps that much there for the controller's corner blend"
    )]
    NearJointLimit {
        /// The waypoint's index in the request.
        index: usize,
        /// The joint (1 … 6).
        joint: usize,
        /// Its angle there (deg).
        value_deg: f64,
        /// [`PATH_JOINT_MARGIN_DEG`].
        margin_deg: f64,
    },
    /// Part of the path cannot be reached.
    #[error("the path is unreachable at {at_percent:.0} % of its length: {reason}")]
    PathUnreachable {
        /// Where along the path (0 … 100 %).
        at_percent: f64,
        /// The kinematics' reason, with its numbers.
        reason: KinematicsError,
    },
    /// The joints of a joint move do not put the TCP at its target.
    #[error(
        "the joints of the move put the TCP {off_mm:.4} mm and {off_deg:.4}° away from its target"
    )]
    JointsMismatch {
        /// Position difference (mm).
        off_mm: f64,
        /// Orientation difference (deg).
        off_deg: f64,
    },
    /// A joint move's sweep takes the TCP out of the workspace box.
    #[error(
        "the joint move takes the TCP to {axis} = {value_mm:.1} mm at {at_percent:.0} % of the way, outside the workspace"
    )]
    SweepOutsideWorkspace {
        /// "x", "y" or "z".
        axis: &'static str,
        /// The coordinate reached.
        value_mm: f64,
        /// Where along the move.
        at_percent: f64,
    },
    /// A tool body would enter one of the cell's parts (grown by the clearance).
    #[error(
        "the {body} would come {depth_mm:.1} mm into the {part}'s keep-out (its clearance included) at {at_percent:.0} % of the move"
    )]
    Collision {
        /// The tool body.
        body: String,
        /// The part.
        part: String,
        /// How deep (mm).
        depth_mm: f64,
        /// Where along the move.
        at_percent: f64,
    },
    /// The straight line passes a singularity or needs a configuration change.
    #[error(
        "the straight path needs joint {joint} to jump {jump_deg:.1}° at {at_percent:.0} % of its length (singularity or configuration change)"
    )]
    ConfigurationChange {
        /// 1-based joint.
        joint: usize,
        /// The jump between two samples (deg).
        jump_deg: f64,
        /// Where along the path.
        at_percent: f64,
    },
}

/// The guard around a robot. It implements [`Robot`] itself, so procedures
/// never see an unguarded arm.
#[derive(Debug)]
pub struct SafetyGuard<R> {
    inner: R,
    limits: SafetyLimits,
    refusals: usize,
    /// The last waypoint of the continuous motion queued, with the joints
    /// the check reached it with: the next segment is checked from there.
    path_end: Option<(Location, Joints)>,
    /// The controller's state when the continuous motion in progress
    /// started (its tool): while it moves, a request is checked with it and
    /// a fresh status, not a fresh `WHERE` (over the line one `WHERE` reply
    /// a waypoint would cost more than the position reports).
    path_state: Option<RobotState>,
    /// The continuous motion was moving at the last look.
    path_moving: bool,
}

impl<R: Robot> SafetyGuard<R> {
    /// Wrap `inner` with `limits`.
    pub fn new(inner: R, limits: SafetyLimits) -> Self {
        Self {
            inner,
            limits,
            refusals: 0,
            path_end: None,
            path_state: None,
            path_moving: false,
        }
    }

    /// A continuous motion's waypoints, each segment as the straight
    /// automatic move it is (speed, step, reorientation, workspace, a
    /// reachable line without a configuration change), from the end of
    /// what is queued — or from the TCP when nothing moves — and the reading
    /// they were computed from valid. Returns the last waypoint and its joints.
    fn check_path_request(
        &self,
        req: &PathRequest,
        state: &RobotState,
    ) -> Result<(Location, Joints), SafetyError> {
        if !req.blend_mm.is_finite() || req.blend_mm < 0.0 {
            return Err(SafetyError::NonFinite);
        }
        if let Some(reading) = &req.basis
            && !reading.is_valid()
        {
            return Err(SafetyError::InvalidReading);
        }
        let from = match self.path_end {
            Some(end) if state.status.moving => end,
            _ => (state.tcp, state.joints),
        };
        Checker::new(self.inner.model(), &self.limits)
            .check_waypoints(&req.waypoints, req.speed_mm_s, from, state)
            .map_err(|(_, e)| e)
    }

    /// The limits in force.
    pub fn limits(&self) -> &SafetyLimits {
        &self.limits
    }

    /// How many motions were refused so far.
    pub fn refusals(&self) -> usize {
        self.refusals
    }

    /// The wrapped robot.
    pub fn inner(&self) -> &R {
        &self.inner
    }

    /// The wrapped robot, mutably (tests).
    pub fn inner_mut(&mut self) -> &mut R {
        &mut self.inner
    }

    /// Check a request against every limit, given the robot's current state.
    ///
    /// # Errors
    /// The first limit the request breaks.
    pub fn check(&self, req: &MoveRequest, state: &RobotState) -> Result<(), SafetyError> {
        Checker::new(self.inner.model(), &self.limits).check(req, state)
    }
}

/// Every check of the guard on one request, without a robot: what the guard
/// runs before each motion, and what a planner runs on the moves it has
/// planned before the first of them starts (each from the state the one
/// before leaves).
#[derive(Clone, Copy, Debug)]
pub struct Checker<'a> {
    model: &'a RobotModel,
    limits: &'a SafetyLimits,
}

impl<'a> Checker<'a> {
    /// The checks of `limits` on an arm of `model`.
    #[must_use]
    pub fn new(model: &'a RobotModel, limits: &'a SafetyLimits) -> Self {
        Self { model, limits }
    }

    /// Check the waypoints of a continuous path in turn, the first from
    /// `from` (TCP, joints), each a straight move from the one before and
    /// [`PATH_REACH_MARGIN_MM`] inside the arm's reach; `state` gives the
    /// tool and the status. Returns where the path ends (TCP, joints).
    ///
    /// # Errors
    /// The index of the first waypoint refused, and why.
    pub fn check_waypoints(
        &self,
        waypoints: &[Location],
        speed_mm_s: f64,
        from: (Location, Joints),
        state: &RobotState,
    ) -> Result<(Location, Joints), (usize, SafetyError)> {
        let (mut tcp, mut q) = from;
        let tool_inv = state.tool.inverse();
        for (index, w) in waypoints.iter().enumerate() {
            let slack_mm = self.model.reach_slack_mm(&(*w * tool_inv));
            if slack_mm < PATH_REACH_MARGIN_MM {
                return Err((
                    index,
                    SafetyError::NearReach {
                        index,
                        slack_mm,
                        margin_mm: PATH_REACH_MARGIN_MM,
                    },
                ));
            }
            let at = RobotState {
                tcp,
                joints: q,
                ..state.clone()
            };
            self.check(&MoveRequest::linear(*w, speed_mm_s), &at)
                .map_err(|e| (index, e))?;
            q = self
                .model
                .inverse_nearest(&(*w * tool_inv), &q)
                .map_err(|reason| {
                    (
                        index,
                        SafetyError::PathUnreachable {
                            at_percent: 100.0,
                            reason,
                        },
                    )
                })?;
            let m = self.model;
            if let Some(j) = (0..6).find(|&j| {
                q[j] < m.joint_min_deg[j] + PATH_JOINT_MARGIN_DEG
                    || q[j] > m.joint_max_deg[j] - PATH_JOINT_MARGIN_DEG
            }) {
                return Err((
                    index,
                    SafetyError::NearJointLimit {
                        index,
                        joint: j + 1,
                        value_deg: q[j],
                        margin_deg: PATH_JOINT_MARGIN_DEG,
                    },
                ));
            }
            tcp = *w;
        }
        Ok((tcp, q))
    }

    /// Check a request against every limit, given the robot's state.
    ///
    /// # Errors
    /// The first limit the request breaks.
    pub fn check(&self, req: &MoveRequest, state: &RobotState) -> Result<(), SafetyError> {
        let l = self.limits;
        if !req.target.is_finite() || !req.speed_mm_s.is_finite() {
            return Err(SafetyError::NonFinite);
        }
        if !state.status.can_move() {
            return Err(SafetyError::NotEnabled {
                estop: state.status.estop,
                fault: state.status.fault.clone(),
            });
        }
        if !(req.speed_mm_s > 0.0) {
            return Err(SafetyError::NoSpeed {
                requested_mm_s: req.speed_mm_s,
            });
        }
        if req.speed_mm_s > l.max_speed_mm_s + 1e-9 {
            return Err(SafetyError::TooFast {
                requested_mm_s: req.speed_mm_s,
                limit_mm_s: l.max_speed_mm_s,
            });
        }
        if let MoveOrigin::Guided(reading) = &req.origin
            && !reading.is_valid()
        {
            return Err(SafetyError::InvalidReading);
        }
        if matches!(req.origin, MoveOrigin::Automatic | MoveOrigin::Guided(_)) {
            let step_mm = state.tcp.distance_mm(&req.target);
            if step_mm > l.max_auto_step_mm {
                return Err(SafetyError::StepTooLarge {
                    step_mm,
                    limit_mm: l.max_auto_step_mm,
                });
            }
            let angle_deg = state.tcp.angle_to_deg(&req.target);
            if angle_deg > l.max_auto_rotation_deg {
                return Err(SafetyError::RotationTooLarge {
                    angle_deg,
                    limit_deg: l.max_auto_rotation_deg,
                });
            }
        }
        let p = req.target.position();
        for (i, axis) in ["x", "y", "z"].into_iter().enumerate() {
            if p[i] < l.workspace_min_mm[i] || p[i] > l.workspace_max_mm[i] {
                return Err(SafetyError::OutsideWorkspace {
                    axis,
                    value_mm: p[i],
                    min_mm: l.workspace_min_mm[i],
                    max_mm: l.workspace_max_mm[i],
                });
            }
        }
        self.check_path(req, state)
    }

    fn check_path(&self, req: &MoveRequest, state: &RobotState) -> Result<(), SafetyError> {
        let model = self.model;
        let keep_out = KeepOutCheck::new(self.model, self.limits, &state.joints);
        let tool_inv = state.tool.inverse();
        let flange_of = |tcp: &Location| *tcp * tool_inv;
        match (req.kind, req.joints) {
            (MotionKind::Joint, Some(q)) => self.check_joint_path(req, state, &q, &keep_out),
            // The controller chooses the joints: the end is all that can be checked.
            (MotionKind::Joint, None) => {
                let q = model
                    .inverse_nearest(&flange_of(&req.target), &state.joints)
                    .map_err(|reason| SafetyError::PathUnreachable {
                        at_percent: 100.0,
                        reason,
                    })?;
                keep_out.at(&q, 1.0)
            }
            (MotionKind::Linear, _) => {
                let dist = state.tcp.distance_mm(&req.target);
                let angle = state.tcp.angle_to_deg(&req.target);
                // One sample per path_check_step_mm, and per 2° of reorientation.
                let n = ((dist / self.limits.path_check_step_mm)
                    .max(angle / 2.0)
                    .ceil() as usize)
                    .clamp(1, 10_000);
                let mut prev: Joints = state.joints;
                for i in 1..=n {
                    let f = i as f64 / n as f64;
                    let tcp = interpolate(&state.tcp, &req.target, f);
                    let q = model
                        .inverse_nearest(&flange_of(&tcp), &prev)
                        .map_err(|reason| SafetyError::PathUnreachable {
                            at_percent: 100.0 * f,
                            reason,
                        })?;
                    check_jump(&prev, &q, self.limits.max_joint_jump_deg, f)?;
                    keep_out.at(&q, f)?;
                    prev = q;
                }
                Ok(())
            }
        }
    }
}

impl Checker<'_> {
    /// A joint move to given joints: they must be inside the limits, put the
    /// TCP where the request says, and the joint-interpolated sweep must keep
    /// the TCP inside the workspace box and the tool bodies out of the parts
    /// (sampled every 2° of the largest joint).
    fn check_joint_path(
        &self,
        req: &MoveRequest,
        state: &RobotState,
        q: &Joints,
        keep_out: &KeepOutCheck<'_>,
    ) -> Result<(), SafetyError> {
        let model = self.model;
        if q.iter().any(|v| !v.is_finite()) {
            return Err(SafetyError::NonFinite);
        }
        for j in 0..6 {
            if q[j] < model.joint_min_deg[j] || q[j] > model.joint_max_deg[j] {
                return Err(SafetyError::PathUnreachable {
                    at_percent: 100.0,
                    reason: KinematicsError::JointLimit {
                        target: req.target.decompose(),
                        joint: j + 1,
                        value_deg: q[j],
                        min_deg: model.joint_min_deg[j],
                        max_deg: model.joint_max_deg[j],
                    },
                });
            }
        }
        let reached = model.forward(q) * state.tool;
        let off_mm = reached.distance_mm(&req.target);
        let off_deg = reached.angle_to_deg(&req.target);
        if off_mm > 0.01 || off_deg > 0.01 {
            return Err(SafetyError::JointsMismatch { off_mm, off_deg });
        }
        let travel = (0..6)
            .map(|j| (q[j] - state.joints[j]).abs())
            .fold(0.0, f64::max);
        let n = ((travel / 2.0).ceil() as usize).clamp(1, 10_000);
        let l = self.limits;
        keep_out.at(q, 1.0)?;
        // An arm outside the box (at power-up, straight up) may come back
        // in: the sweep may not go further out than where it starts.
        let outside_by = |p: &nalgebra::Vector3<f64>, k: usize| -> f64 {
            (l.workspace_min_mm[k] - p[k]).max(p[k] - l.workspace_max_mm[k])
        };
        let start = state.tcp.position();
        for i in 1..n {
            let f = i as f64 / n as f64;
            let qi: Joints =
                std::array::from_fn(|j| state.joints[j] + (q[j] - state.joints[j]) * f);
            let p = (model.forward(&qi) * state.tool).position();
            for (k, axis) in ["x", "y", "z"].into_iter().enumerate() {
                if outside_by(&p, k) > outside_by(&start, k).max(0.0) + 1e-6 {
                    return Err(SafetyError::SweepOutsideWorkspace {
                        axis,
                        value_mm: p[k],
                        at_percent: 100.0 * f,
                    });
                }
            }
            keep_out.at(&qi, f)?;
        }
        Ok(())
    }
}

/// The keep-out check of one move: a tool body may not enter a part (grown
/// by the clearance) deeper than it already is where the move starts — so an
/// arm left inside a clearance by a jog can still be moved out.
struct KeepOutCheck<'a> {
    model: &'a RobotModel,
    limits: &'a SafetyLimits,
    start_depth_mm: f64,
}

impl<'a> KeepOutCheck<'a> {
    fn new(model: &'a RobotModel, limits: &'a SafetyLimits, start: &Joints) -> Self {
        let mut c = Self {
            model,
            limits,
            start_depth_mm: 0.0,
        };
        c.start_depth_mm = c.intrusion(start).map_or(0.0, |i| i.depth_mm);
        c
    }

    fn intrusion(&self, q: &Joints) -> Option<crate::model::keepout::Intrusion> {
        if self.limits.keep_out.is_empty() || self.limits.tool_bodies.is_empty() {
            return None;
        }
        crate::model::keepout::first_intrusion(
            &self.model.forward(q),
            &self.limits.tool_bodies,
            &self.limits.keep_out,
            self.limits.keep_out_clearance_mm,
        )
    }

    /// The arm at `q`, `f` of the way along the move.
    fn at(&self, q: &Joints, f: f64) -> Result<(), SafetyError> {
        match self.intrusion(q) {
            Some(i) if i.depth_mm > self.start_depth_mm + 1e-6 => Err(SafetyError::Collision {
                body: i.body,
                part: i.part,
                depth_mm: i.depth_mm,
                at_percent: 100.0 * f,
            }),
            _ => Ok(()),
        }
    }
}

fn check_jump(a: &Joints, b: &Joints, limit_deg: f64, f: f64) -> Result<(), SafetyError> {
    for j in 0..6 {
        let jump_deg = (b[j] - a[j]).abs();
        if jump_deg > limit_deg {
            return Err(SafetyError::ConfigurationChange {
                joint: j + 1,
                jump_deg,
                at_percent: 100.0 * f,
            });
        }
    }
    Ok(())
}

/// Straight-line interpolation of position, and of orientation along the
/// shortest rotation (slerp), at fraction `f` ∈ [0, 1].
#[must_use]
pub fn interpolate(a: &Location, b: &Location, f: f64) -> Location {
    // The direct conversion: the iterative `from_matrix` starts from the
    // identity and can stay on a wrong rotation when the orientation is a
    // half turn from it (a TCP pointing down, tilted about its y axis), which
    // sent interpolated paths through upside-down poses.
    let quat = |r: &nalgebra::Matrix3<f64>| {
        nalgebra::UnitQuaternion::from_rotation_matrix(&nalgebra::Rotation3::from_matrix_unchecked(
            *r,
        ))
    };
    let ra = quat(a.rotation());
    let rb = quat(b.rotation());
    let r = ra.try_slerp(&rb, f, 1e-12).unwrap_or(rb);
    let p = a.position() * (1.0 - f) + b.position() * f;
    Location::from_parts(p, *r.to_rotation_matrix().matrix())
}

impl<R: Robot> Robot for SafetyGuard<R> {
    fn model(&self) -> &RobotModel {
        self.inner.model()
    }

    fn move_to(&mut self, req: &MoveRequest) -> Result<MoveReport, DeviceError> {
        self.path_moving = false;
        let state = self.inner.state()?;
        if let Err(e) = self.check(req, &state) {
            self.refusals += 1;
            return Err(DeviceError::Refused(e));
        }
        self.inner.move_to(req)
    }

    fn guard_limits(&self) -> Option<&SafetyLimits> {
        Some(&self.limits)
    }

    fn line_delay_s(&self) -> f64 {
        self.inner.line_delay_s()
    }

    fn check_move(&mut self, req: &MoveRequest) -> Result<(), DeviceError> {
        let state = self.inner.state()?;
        self.check(req, &state).map_err(DeviceError::Refused)?;
        self.inner.check_move(req)
    }

    fn state(&mut self) -> Result<RobotState, DeviceError> {
        self.inner.state()
    }

    fn set_tool(&mut self, tool: &Location) -> Result<(), DeviceError> {
        if !tool.is_finite() {
            return Err(DeviceError::Refused(SafetyError::NonFinite));
        }
        self.inner.set_tool(tool)
    }

    fn stop(&mut self) -> Result<(), DeviceError> {
        self.path_end = None;
        self.path_moving = false;
        self.inner.stop()
    }

    fn path(&mut self, req: &PathRequest) -> Result<(), DeviceError> {
        let state = match (&self.path_state, self.path_end) {
            (Some(started), Some(_)) if self.path_moving => {
                let mut status = self.inner.status()?;
                status.moving = true;
                RobotState {
                    status,
                    ..started.clone()
                }
            }
            _ => self.inner.state()?,
        };
        match self.check_path_request(req, &state) {
            Ok(end) => {
                self.inner.path(req)?;
                self.path_end = Some(end);
                if !self.path_moving {
                    self.path_state = Some(state);
                }
                self.path_moving = true;
                Ok(())
            }
            Err(e) => {
                self.refusals += 1;
                Err(DeviceError::Refused(e))
            }
        }
    }

    fn status(&mut self) -> Result<RobotStatus, DeviceError> {
        self.inner.status()
    }

    fn path_reports(&mut self) -> Result<PathReports, DeviceError> {
        let r = self.inner.path_reports();
        self.path_moving = r.as_ref().is_ok_and(|r| r.progress.moving);
        r
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn not_enabled_says_why_in_words() {
        let m = SafetyError::NotEnabled {
            estop: true,
            fault: None,
        }
        .to_string();
        assert_eq!(m, "the robot is not enabled: the emergency stop is pressed");
        let m = SafetyError::NotEnabled {
            estop: false,
            fault: Some("overtemperature J3".into()),
        }
        .to_string();
        assert!(
            m.ends_with("the controller reports a fault: overtemperature J3"),
            "{m}"
        );
    }

    #[test]
    fn limits_of_no_cell_are_refused() {
        SafetyLimits::default().validate().expect("the defaults");
        let l = SafetyLimits {
            max_speed_mm_s: 0.0,
            ..SafetyLimits::default()
        };
        assert_eq!(l.validate().map_err(|e| e.0), Err("max_speed_mm_s"));
        let l = SafetyLimits {
            workspace_min_mm: [-1000.0, -1000.0, 2000.0],
            ..SafetyLimits::default()
        };
        let e = l.validate().expect_err("min above max");
        assert!(e.1.contains("z is 2000"), "{}", e.1);
        let l = SafetyLimits {
            path_check_step_mm: 1e-9,
            ..SafetyLimits::default()
        };
        assert_eq!(l.validate().map_err(|e| e.0), Err("path_check_step_mm"));
    }

    use super::*;

    #[test]
    fn interpolation_between_half_turns_stays_between_them() {
        // The RX90 with the sensor tool, its TCP pointing down and tilted 28°
        // about its y axis: a rotation of exactly 180° from the world axes
        // (as forward kinematics computes it), back to pointing straight down.
        let q = [
            -0.035_531_554_308_698_93,
            37.458_421_916_248_035,
            56.248_519_599_253_356,
            -0.018_301_602_492_294_972,
            114.293_052_821_569_5,
            -180.038_901_851_116_24,
        ];
        let tcp = RobotModel::rx90().forward(&q) * Location::translation(0.0, 0.0, 250.0);
        let down = Location::from_parts(tcp.position(), *Location::rx(180.0).rotation());
        let total = tcp.angle_to_deg(&down);
        assert!((total - 28.0).abs() < 0.1, "{total}");
        for i in 0..=10 {
            let f = f64::from(i) / 10.0;
            let p = interpolate(&tcp, &down, f);
            let (to_a, to_b) = (p.angle_to_deg(&tcp), p.angle_to_deg(&down));
            assert!(
                (to_a - total * f).abs() < 1e-3,
                "f = {f}: {to_a}° from the start"
            );
            assert!(
                (to_b - total * (1.0 - f)).abs() < 1e-3,
                "f = {f}: {to_b}° from the end"
            );
        }
    }
}
