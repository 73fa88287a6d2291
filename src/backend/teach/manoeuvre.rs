//! Choosing the arm configuration of a manoeuvre mid-seam: where the straight
//! way to the next location is refused (a joint runs out of range, or the
//! line passes the wrist singularity), teaching moves in joint space into a
//! configuration that reaches the location — and the choice decides whether
//! that is a turn of the wrist or a swing of the whole arm through the cell.
//!
//! The rule: room (the smaller of every joint's distance from its limit and
//! |q5|, the wrist singularity's) counts up to [`COMFORT_DEG`] — more room
//! than comfortable is not worth a longer way — over the location and the
//! stretch of seam predicted beyond it (the configuration must be able to go
//! on, not only to arrive); among the candidates within [`ROOM_TOLERANCE_DEG`]
//! of the most room so counted, the one whose largest joint moves least wins.
//! Room is never compared to the last bit: two configurations of the same
//! pose can differ by 10⁻¹⁵° of |q5|, and such a tie must not send the arm
//! round to the other side of the base when a turn of the wrist does.

use crate::backend::motion::{COMFORT_DEG, MIN_MARGIN_DEG, solution_in};
use crate::geometry::{ArmConfig, Joints, Location, Margin, RobotModel};

/// Candidates whose room is within this of the most room count as equal (deg).
pub const ROOM_TOLERANCE_DEG: f64 = 1.0;

/// A jump of J4 or J6 beyond this between two neighbouring poses ahead is a
/// wrist flip, not following the seam (deg), as the posture planner counts it.
const WRIST_JUMP_DEG: f64 = 90.0;

/// One configuration a manoeuvre could end in.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Candidate {
    /// The joints at the location.
    pub joints: Joints,
    /// Its configuration.
    pub config: ArmConfig,
    /// The least room over the location and the poses ahead it holds (deg).
    pub room_deg: f64,
    /// How many of the poses ahead it follows without a flip or a limit.
    pub ahead_held: usize,
    /// The largest joint change from the joints now (deg).
    pub travel_deg: f64,
}

/// Every configuration that reaches `flange` with at least
/// [`MIN_MARGIN_DEG`] of room, followed over `ahead` (flanges beyond it, in
/// order), best first by the module's rule.
#[must_use]
pub fn candidates(
    model: &RobotModel,
    flange: &Location,
    ahead: &[Location],
    now: &Joints,
) -> Vec<Candidate> {
    let Ok(all) = model.inverse_all(flange, now) else {
        return Vec::new();
    };
    let mut out: Vec<Candidate> = all
        .into_iter()
        .filter(|q| Margin::of(model, q).score_deg() >= MIN_MARGIN_DEG)
        .map(|q| follow_ahead(model, &q, ahead, now))
        .collect();
    rank(&mut out);
    out
}

/// The candidate seeded at `q`, followed over `ahead`.
fn follow_ahead(model: &RobotModel, q: &Joints, ahead: &[Location], now: &Joints) -> Candidate {
    let config = ArmConfig::of(model, q);
    let mut room_deg = Margin::of(model, q).score_deg();
    let mut prev = *q;
    let mut ahead_held = 0;
    for f in ahead {
        let Some(next) = solution_in(model, f, config, &prev) else {
            break;
        };
        let flips = [3, 5]
            .iter()
            .any(|&j| (next[j] - prev[j]).abs() > WRIST_JUMP_DEG);
        let m = Margin::of(model, &next).score_deg();
        if flips || m < MIN_MARGIN_DEG {
            break;
        }
        room_deg = room_deg.min(m);
        prev = next;
        ahead_held += 1;
    }
    Candidate {
        joints: *q,
        config,
        room_deg,
        ahead_held,
        travel_deg: (0..6).map(|j| (q[j] - now[j]).abs()).fold(0.0, f64::max),
    }
}

/// Best first: those that hold the most of the stretch ahead, then room up
/// to [`COMFORT_DEG`] within [`ROOM_TOLERANCE_DEG`] of the most, then the
/// least travel; the rest by room, then travel.
fn rank(c: &mut [Candidate]) {
    let held = c.iter().map(|k| k.ahead_held).max().unwrap_or(0);
    let room = |k: &Candidate| k.room_deg.min(COMFORT_DEG);
    let best_room = c
        .iter()
        .filter(|k| k.ahead_held == held)
        .map(room)
        .fold(f64::NEG_INFINITY, f64::max);
    let preferred =
        |k: &Candidate| k.ahead_held == held && room(k) >= best_room - ROOM_TOLERANCE_DEG;
    c.sort_by(|a, b| {
        preferred(b)
            .cmp(&preferred(a))
            .then_with(|| {
                if preferred(a) {
                    std::cmp::Ordering::Equal
                } else {
                    b.ahead_held
                        .cmp(&a.ahead_held)
                        .then_with(|| room(b).total_cmp(&room(a)))
                }
            })
            .then_with(|| a.travel_deg.total_cmp(&b.travel_deg))
    });
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_tie_in_room_goes_to_the_turn_of_the_wrist_not_the_swing_of_the_arm() {
        // The helix cell 20 mm in: the seam passes the wrist
        // singularity (|q5| ≈ 3° in every configuration), the arm reaching
        // over its back (LEFTY). RIGHTY has 10⁻¹⁵° more |q5| there and was
        // taken: a 180° swing of J1 that left the workspace half way.
        let model = RobotModel::rx90();
        let tool = Location::translation(0.0, 0.0, 250.0);
        let now: Joints = [46.051, -156.637, -18.001, 109.221, 0.290, 34.608];
        let target = model.forward(&[44.3, -156.7, -19.0, 135.2, -3.0, 6.8]) * tool;
        let flange = target * tool.inverse();
        let c = candidates(&model, &flange, &[], &now);
        let first = c.first().expect("reachable");
        assert!(!first.config.righty, "{first:?}");
        assert!(first.travel_deg < 35.0, "{first:?}");
        // The swing of the arm is a candidate, only not the first.
        assert!(c.iter().any(|k| k.config.righty && k.travel_deg > 150.0));
    }

    #[test]
    fn a_configuration_that_cannot_go_on_ranks_after_one_that_can() {
        let model = RobotModel::rx90();
        let a = Candidate {
            joints: [0.0; 6],
            config: ArmConfig::of(&model, &[0.0, -90.0, 90.0, 0.0, 30.0, 0.0]),
            room_deg: 30.0,
            ahead_held: 1,
            travel_deg: 1.0,
        };
        let b = Candidate {
            room_deg: 5.0,
            ahead_held: 4,
            travel_deg: 120.0,
            ..a
        };
        let c = Candidate {
            room_deg: 40.0,
            ahead_held: 4,
            travel_deg: 150.0,
            ..a
        };
        let d = Candidate {
            room_deg: 12.0,
            ahead_held: 4,
            travel_deg: 90.0,
            ..a
        };
        let mut v = vec![a, b, c, d];
        rank(&mut v);
        // c and d both have comfortable room: the shorter way wins; then
        // the rest that hold the stretch, then the one that does not.
        assert_eq!(v, vec![d, c, b, a]);
    }
}
