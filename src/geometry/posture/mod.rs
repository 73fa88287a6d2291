//! Arm configurations (V+'s LEFTY/RIGHTY, ABOVE/BELOW, FLIP/NOFLIP) and the
//! joint margins by which a motion planner chooses between them.
//!
//! A 6R arm with a spherical wrist reaches most locations in up to eight
//! configurations, each also with the other turns of J4 and J6 where their
//! ±270° ranges allow. Which one the robot is in decides how far every joint
//! is from its limit and from the wrist singularity (q5 = 0) — and so whether
//! a whole pose set (a calibration's tilts, a seam) can be visited without a
//! change of configuration. This module names the configurations, measures
//! the margins, and chooses one posture for a whole plan ([`plan_posture`]):
//! every pose solved in every configuration, each family followed from pose
//! to pose by continuity, the one whose worst pose keeps the largest margin
//! wins. `crate::backend::motion` moves the robot by it.
//!
//! This module names the configurations and measures the margins; `plan`
//! chooses the posture.

mod plan;

pub use plan::{
    COMFORT_DEG, Chain, MIN_MARGIN_DEG, PostureError, PosturePlan, best_solution,
    path_configurations, plan_posture, plan_posture_in_place, plan_posture_keeping, solution_in,
};

use std::fmt;

use serde::{Deserialize, Serialize};

use super::kinematics::{Joints, RobotModel};

/// The three binary choices of an anthropomorphic arm, as V+ names them.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub struct ArmConfig {
    /// RIGHTY (`true`) or LEFTY: the wrist centre in front of joint 1's axis
    /// in the arm's plane (reaching forward) or behind it (over the back).
    pub righty: bool,
    /// ABOVE (`true`) or BELOW: the elbow above or below the line from the
    /// shoulder to the wrist centre.
    pub above: bool,
    /// FLIP (`true`: q5 < 0) or NOFLIP.
    pub flip: bool,
}

impl ArmConfig {
    /// The configuration the joints `q` put the arm in.
    #[must_use]
    pub fn of(model: &RobotModel, q: &Joints) -> Self {
        let [_, shoulder, elbow, wrist, _] = model.link_points(q);
        let t1 = (q[0] + model.joint_offset_deg[0]).to_radians();
        let b = model.base_location();
        // The arm plane: horizontal direction h of joint 1, and the base's z.
        let base_rot = b.rotation();
        let h = base_rot * nalgebra::Vector3::new(t1.cos(), t1.sin(), 0.0);
        let up = base_rot * nalgebra::Vector3::z();
        let sw = wrist - shoulder;
        let se = elbow - shoulder;
        let righty = sw.dot(&h) >= 0.0;
        // The normal of the shoulder–wrist line in the arm plane, pointing up.
        let (a, c) = (sw.dot(&h), sw.dot(&up));
        let mut n = (-c, a);
        if n.1 < 0.0 || (n.1 == 0.0 && n.0 < 0.0) {
            n = (-n.0, -n.1);
        }
        let above = se.dot(&h) * n.0 + se.dot(&up) * n.1 >= 0.0;
        Self {
            righty,
            above,
            flip: q[4] < 0.0,
        }
    }

    /// The V+ keywords, e.g. `RIGHTY ABOVE NOFLIP`.
    #[must_use]
    pub fn vplus_keywords(&self) -> [&'static str; 3] {
        [
            if self.righty { "RIGHTY" } else { "LEFTY" },
            if self.above { "ABOVE" } else { "BELOW" },
            if self.flip { "FLIP" } else { "NOFLIP" },
        ]
    }
}

impl fmt::Display for ArmConfig {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.vplus_keywords().join(" "))
    }
}

/// How far a posture is from trouble: every joint from its limits, and the
/// wrist from its singularity.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Margin {
    /// The smallest distance of a joint from one of its limits (deg).
    pub joint_deg: f64,
    /// Which joint that is (1-based).
    pub joint: usize,
    /// |q5|: the distance from the wrist singularity (deg).
    pub wrist_deg: f64,
}

impl Margin {
    /// The margins of joints `q`.
    #[must_use]
    pub fn of(model: &RobotModel, q: &Joints) -> Self {
        let mut joint_deg = f64::INFINITY;
        let mut joint = 1;
        for j in 0..6 {
            let m = (q[j] - model.joint_min_deg[j]).min(model.joint_max_deg[j] - q[j]);
            if m < joint_deg {
                joint_deg = m;
                joint = j + 1;
            }
        }
        Self {
            joint_deg,
            joint,
            wrist_deg: q[4].abs(),
        }
    }

    /// The smaller of the two margins (deg): what a planner maximises.
    #[must_use]
    pub fn score_deg(&self) -> f64 {
        self.joint_deg.min(self.wrist_deg)
    }

    /// The worse of two margins, component by component.
    #[must_use]
    pub fn min(self, other: Self) -> Self {
        let (joint_deg, joint) = if other.joint_deg < self.joint_deg {
            (other.joint_deg, other.joint)
        } else {
            (self.joint_deg, self.joint)
        };
        Self {
            joint_deg,
            joint,
            wrist_deg: self.wrist_deg.min(other.wrist_deg),
        }
    }

    /// No margin yet (the identity of [`Margin::min`]).
    #[must_use]
    pub fn unbounded() -> Self {
        Self {
            joint_deg: f64::INFINITY,
            joint: 1,
            wrist_deg: f64::INFINITY,
        }
    }
}

impl fmt::Display for Margin {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "J{} {:.1}° from its limit, |q5| ≥ {:.1}°",
            self.joint, self.joint_deg, self.wrist_deg
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::Location;

    #[test]
    fn the_eight_configurations_of_one_location_are_told_apart() {
        let m = RobotModel::rx90();
        // The flange 200 mm below the shoulder, pointing down: within the
        // limits the arm reaches it ABOVE (FLIP and NOFLIP) and BELOW
        // (NOFLIP only: FLIP would need q5 = −118.7°, past −105°).
        let target = Location::trans(700.0, 0.0, -200.0, 0.0, 180.0, 0.0);
        let all = m.inverse_all(&target, &[0.0; 6]).expect("reachable");
        let mut seen = std::collections::HashSet::new();
        for q in &all {
            seen.insert(ArmConfig::of(&m, q));
        }
        assert!(seen.len() >= 3, "{seen:?}");
        assert!(seen.iter().any(|c| c.above) && seen.iter().any(|c| !c.above));
        assert!(seen.iter().any(|c| c.flip) && seen.iter().any(|c| !c.flip));
        // Elbow up over the table: the elbow above the shoulder–wrist line.
        for q in &all {
            let c = ArmConfig::of(&m, q);
            let [_, s, e, w, _] = m.link_points(q);
            if c.righty {
                // Reaching forward, the wrist is in front of the base axis.
                assert!(w.x * q[0].to_radians().cos() + w.y * q[0].to_radians().sin() > 0.0);
            }
            // ABOVE means the elbow is higher than the straight line from the
            // shoulder to the wrist at the elbow's horizontal position, when
            // the arm reaches out horizontally enough for that to be defined.
            let d = w - s;
            let horiz = |v: &nalgebra::Vector3<f64>| (v.x * v.x + v.y * v.y).sqrt();
            if horiz(&d) > 100.0 && c.righty {
                let f = horiz(&(e - s)) / horiz(&d);
                let line_z = s.z + f * d.z;
                assert_eq!(e.z > line_z, c.above, "{q:?}");
            }
            assert_eq!(c.flip, q[4] < 0.0);
        }
    }

    #[test]
    fn margins_name_the_tightest_joint() {
        let m = RobotModel::rx90();
        let q = [0.0, -90.0, 90.0, 0.0, 115.0, 0.0];
        let mg = Margin::of(&m, &q);
        assert_eq!(mg.joint, 5);
        assert!((mg.joint_deg - 5.0).abs() < 1e-12);
        assert!((mg.wrist_deg - 115.0).abs() < 1e-12);
        assert!((mg.score_deg() - 5.0).abs() < 1e-12);
        let near_singular = [0.0, -90.0, 90.0, 0.0, 2.0, 0.0];
        assert!((Margin::of(&m, &near_singular).score_deg() - 2.0).abs() < 1e-12);
        assert_eq!(ArmConfig::of(&m, &q).to_string(), "RIGHTY ABOVE NOFLIP");
    }
}
