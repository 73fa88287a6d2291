//! Reaching the seam by a small tilt of the sensor about its TCP.
//!
//! A taught location's orientation is the commanded one fed back (the
//! sensor measures where the seam is, not how the seam frame turns), so the
//! orientation of the poses predicted ahead carries a few degrees of error —
//! on the move with the paper's noise, up to 27° over a seam. At the edge
//! of the arm's reach, or beside a joint's limit, that is enough to refuse a
//! pose whose point the arm reaches easily: over 500 placements of the whole
//! reach (`workspace-sweep --procedure teach --method move`), 84 of 86 teaches
//! that failed part way ended so, the flange 0.3–6.5 mm out of reach or the
//! wrist asked to jump. A tilt of the 250 mm tool by 1.5° moves its flange
//! 6.5 mm; the sensor still sees the seam within its incidence limit (the
//! paper's own calibration tilts it by 28°).
//!
//! [`tilts`] are the rotations to try, smallest first: about an axis
//! through the TCP in the tool's x–y plane, in eight directions, by up to
//! [`MAX_TILT_DEG`]. The first the guard accepts is taken; the stored
//! locations then carry it, and the fit ahead follows.

use crate::backend::guard::PATH_REACH_MARGIN_MM;
use crate::geometry::{Location, RobotModel};

/// The most a pose is tilted to reach the seam (deg): well within a seam
/// sensor's incidence limit (the sensor calibration's pose set tilts 28°).
pub const MAX_TILT_DEG: f64 = 8.0;

/// The tilts tried, in order (deg).
const TILTS_DEG: [f64; 6] = [1.0, 2.0, 3.0, 4.0, 6.0, MAX_TILT_DEG];

/// Directions of the tilt axis in the tool's x–y plane.
const DIRECTIONS: usize = 8;

/// The rotations to try on a pose refused for reach, smallest first: post-
/// multiplied (`pose * tilt`), each turns the tool about its own TCP.
pub fn tilts() -> impl Iterator<Item = Location> {
    TILTS_DEG.into_iter().flat_map(|theta_deg| {
        (0..DIRECTIONS).map(move |k| {
            #[allow(clippy::cast_precision_loss)]
            let phi_deg = 360.0 * k as f64 / DIRECTIONS as f64;
            Location::rz(phi_deg) * Location::rx(theta_deg) * Location::rz(-phi_deg)
        })
    })
}

/// `location` (of the TCP of `tool`) as the arm reaches it: within its
/// joint limits, the guard's [`PATH_REACH_MARGIN_MM`] inside its reach —
/// as it is, else the first of its [`tilts`] that does. `None` where none
/// does.
#[must_use]
pub fn reachable(model: &RobotModel, tool: &Location, location: &Location) -> Option<Location> {
    let tool_inv = tool.inverse();
    let takes = |l: &Location| {
        let flange = *l * tool_inv;
        model.reach_slack_mm(&flange) >= PATH_REACH_MARGIN_MM
            && model
                .inverse_all(&flange, &[0.0; 6])
                .is_ok_and(|s| !s.is_empty())
    };
    if takes(location) {
        return Some(*location);
    }
    tilts().map(|t| *location * t).find(|l| takes(l))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_tilt_keeps_the_tcp_and_turns_the_tool_axis_by_its_angle() {
        let pose = Location::from_array([700.0, -120.0, -300.0, 30.0, 170.0, 10.0]);
        let all: Vec<Location> = tilts().collect();
        assert_eq!(all.len(), TILTS_DEG.len() * DIRECTIONS);
        for (i, t) in all.iter().enumerate() {
            let p = pose * *t;
            assert!((p.position() - pose.position()).norm() < 1e-9);
            // The tool's z axis turns by the tilt: its angle, worked out from
            // the dot product of the two axes.
            let z0 = pose.rotation().column(2).into_owned();
            let z1 = p.rotation().column(2).into_owned();
            let turned_deg = z0.dot(&z1).clamp(-1.0, 1.0).acos().to_degrees();
            let want = TILTS_DEG[i / DIRECTIONS];
            assert!(
                (turned_deg - want).abs() < 1e-9,
                "{i}: {turned_deg}° not {want}°"
            );
        }
        // The eight of one angle go round: no two alike.
        for a in 0..DIRECTIONS {
            for b in a + 1..DIRECTIONS {
                assert!(all[a].angle_to_deg(&all[b]) > 0.5);
            }
        }
    }
}
