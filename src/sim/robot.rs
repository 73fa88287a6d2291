//! The simulated robot: the controller computes with the nominal model; the
//! flange really goes where the *true* model (with small kinematic errors)
//! puts it, plus random repeatability noise drawn per move. Motion takes the
//! time of a trapezoidal profile (Cartesian, reorientation and every joint),
//! plus a settle time; STOP during a real-time move halts it part way.

use std::sync::{Arc, Mutex, MutexGuard};

use nalgebra::Vector3;
use rand::Rng;
use rand_distr::StandardNormal;

use super::SimWorld;
use crate::backend::cell::{Clock, StopSignal};
use crate::backend::devices::{
    DeviceError, MotionKind, MoveReport, MoveRequest, PathReports, PathRequest, Robot, RobotState,
};
use crate::geometry::{Joints, Location, RobotModel};

/// Time of a trapezoidal (or triangular) velocity profile over `dist`.
#[must_use]
pub fn trapezoid_s(dist: f64, v_max: f64, a_max: f64) -> f64 {
    let dist = dist.abs();
    if dist <= 0.0 {
        return 0.0;
    }
    if dist <= v_max * v_max / a_max {
        2.0 * (dist / a_max).sqrt()
    } else {
        dist / v_max + v_max / a_max
    }
}

/// The robot device of a simulated cell.
pub struct SimRobot {
    world: Arc<Mutex<SimWorld>>,
    model: RobotModel,
    clock: Arc<dyn Clock>,
    stop: StopSignal,
}

impl std::fmt::Debug for SimRobot {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SimRobot").finish_non_exhaustive()
    }
}

impl SimRobot {
    pub(super) fn new(
        world: Arc<Mutex<SimWorld>>,
        clock: Arc<dyn Clock>,
        stop: StopSignal,
    ) -> Self {
        let model = super::lock(&world).scenario.robot.model.clone();
        Self {
            world,
            model,
            clock,
            stop,
        }
    }

    fn world(&self) -> MutexGuard<'_, SimWorld> {
        super::lock(&self.world)
    }

    /// The joints a request ends at: its own (a precision point, checked
    /// against its target as the controller would), or the nearest
    /// configuration that reaches the target.
    fn target_joints(&self, w: &SimWorld, req: &MoveRequest) -> Result<Joints, DeviceError> {
        match req.joints {
            Some(q) if req.kind == MotionKind::Joint => {
                if !self.model.within_limits(&q) {
                    return Err(DeviceError::Fault(format!(
                        "precision point {} is outside the joint limits",
                        crate::geometry::kinematics::format_joints(&q)
                    )));
                }
                let reached = self.model.forward(&q) * w.tool;
                // Within the line's resolution (4 decimals on every number, SPEC's
                // 0.01 mm / 0.01° for a controller readout).
                if reached.distance_mm(&req.target) > 0.01
                    || reached.angle_to_deg(&req.target) > 0.01
                {
                    return Err(DeviceError::Fault(
                        "the precision point's joints do not reach the move's target".into(),
                    ));
                }
                Ok(q)
            }
            _ => {
                let flange_target = req.target * w.tool.inverse();
                Ok(self.model.inverse_nearest(&flange_target, &w.joints)?)
            }
        }
    }
}

/// Collisions along a move: at its end, and for a joint move at every 2° of
/// the largest joint's travel (the arm sweeps through joint space, not along
/// the TCP's straight line, so the way matters as much as the end).
fn check_sweep(
    w: &SimWorld,
    from: &Joints,
    to: &Joints,
    kind: MotionKind,
) -> Result<(), DeviceError> {
    if kind == MotionKind::Joint {
        let travel = (0..6).map(|j| (to[j] - from[j]).abs()).fold(0.0, f64::max);
        let n = ((travel / 2.0).ceil() as usize).clamp(1, 10_000);
        for i in 1..n {
            let f = i as f64 / n as f64;
            let q: Joints = std::array::from_fn(|j| from[j] + (to[j] - from[j]) * f);
            w.check_collision(&q)?;
        }
    }
    w.check_collision(to)
}

/// Perturb a pose by the robot's repeatability noise.
pub(super) fn with_repeatability(w: &mut SimWorld, flange: Location) -> Location {
    let s_mm = w.scenario.noise.robot_um * 1e-3;
    let s_deg = w.scenario.noise.robot_rot_deg;
    if s_mm == 0.0 && s_deg == 0.0 {
        return flange;
    }
    let rng = &mut w.robot_rng;
    let mut draw = |s: f64| -> f64 {
        let z: f64 = rng.sample(StandardNormal);
        z * s
    };
    let dp = Vector3::new(draw(s_mm), draw(s_mm), draw(s_mm));
    let (ax, ay, az) = (draw(s_deg), draw(s_deg), draw(s_deg));
    // World-frame orientation noise: small rotations applied on the left.
    let rot = Location::rx(ax) * Location::ry(ay) * Location::rz(az);
    let r = rot.rotation() * flange.rotation();
    Location::from_parts(flange.position() + dp, r)
}

impl Robot for SimRobot {
    fn model(&self) -> &RobotModel {
        &self.model
    }

    fn move_to(&mut self, req: &MoveRequest) -> Result<MoveReport, DeviceError> {
        let now_s = self.clock.now_s();
        let (from_q, to_q, duration_s) = {
            let mut w = self.world();
            w.path_sync(now_s);
            if w.path_moving() {
                return Err(DeviceError::Fault(
                    "a continuous motion is in progress".into(),
                ));
            }
            w.path = None;
            if w.status.estop {
                return Err(DeviceError::EStop);
            }
            if let Some(f) = &w.status.fault {
                return Err(DeviceError::Fault(f.clone()));
            }
            if !w.status.enabled {
                return Err(DeviceError::NotEnabled);
            }
            let q = self.target_joints(&w, req)?;
            check_sweep(&w, &w.joints, &q, req.kind)?;
            let setup = &w.scenario.robot;
            let current = self.model.forward(&w.joints) * w.tool;
            let dist = current.distance_mm(&req.target);
            let angle = current.angle_to_deg(&req.target);
            let mut t = 0.0_f64;
            if req.kind == MotionKind::Linear {
                t = t.max(trapezoid_s(
                    dist,
                    req.speed_mm_s.max(1e-6),
                    setup.accel_mm_s2,
                ));
            }
            t = t.max(trapezoid_s(
                angle,
                setup.rot_speed_deg_s,
                setup.rot_accel_deg_s2,
            ));
            for j in 0..6 {
                t = t.max(trapezoid_s(
                    q[j] - w.joints[j],
                    self.model.max_speed_deg_s[j],
                    setup.joint_accel_deg_s2,
                ));
            }
            if req.kind == MotionKind::Joint {
                // A joint move's TCP speed is bounded too (the guard's limit applies).
                t = t.max(trapezoid_s(
                    dist,
                    req.speed_mm_s.max(1e-6),
                    setup.accel_mm_s2,
                ));
            }
            (w.joints, q, t + setup.settle_s)
        };
        {
            self.world().status.moving = true;
        }
        let waited = self.clock.wait(duration_s, &self.stop);
        let mut w = self.world();
        w.status.moving = false;
        if self.stop.is_raised() && waited < duration_s {
            // Halted part way: joint interpolation is close enough for where it stopped.
            let f = (waited / duration_s).clamp(0.0, 1.0);
            let q: Joints = std::array::from_fn(|j| from_q[j] + (to_q[j] - from_q[j]) * f);
            w.set_joints(q);
            return Err(DeviceError::Stopped);
        }
        w.set_joints(to_q);
        w.moves += 1;
        w.motion_time_s += duration_s;
        Ok(MoveReport {
            joints: to_q,
            duration_s,
        })
    }

    fn check_move(&mut self, req: &MoveRequest) -> Result<(), DeviceError> {
        let w = self.world();
        let q = self.target_joints(&w, req)?;
        check_sweep(&w, &w.joints, &q, req.kind)
    }

    fn state(&mut self) -> Result<RobotState, DeviceError> {
        let now_s = self.clock.now_s();
        let mut w = self.world();
        w.path_sync(now_s);
        let flange = self.model.forward(&w.joints);
        Ok(RobotState {
            tcp: flange * w.tool,
            flange,
            joints: w.joints,
            tool: w.tool,
            status: w.status.clone(),
        })
    }

    fn set_tool(&mut self, tool: &Location) -> Result<(), DeviceError> {
        let mut w = self.world();
        if w.status.moving {
            return Err(DeviceError::Fault(
                "cannot change the tool during a motion".into(),
            ));
        }
        w.tool = *tool;
        Ok(())
    }

    fn stop(&mut self) -> Result<(), DeviceError> {
        let now_s = self.clock.now_s();
        let mut w = self.world();
        w.path_sync(now_s);
        w.path_halt();
        w.status.moving = false;
        w.stops += 1;
        Ok(())
    }

    fn path(&mut self, req: &PathRequest) -> Result<(), DeviceError> {
        let now_s = self.clock.now_s();
        let model = self.model.clone();
        self.world().path_request(now_s, &model, req)
    }

    fn path_reports(&mut self) -> Result<PathReports, DeviceError> {
        let now_s = self.clock.now_s();
        let mut w = self.world();
        if let Some(f) = &w.status.fault {
            return Err(DeviceError::Fault(f.clone()));
        }
        Ok(w.path_reports(now_s))
    }
}
