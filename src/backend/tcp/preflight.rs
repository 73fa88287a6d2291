//! The sensor TCP calibration's pre-flight check: its whole pose set —
//! the centred pose and the rotations about xA, yA and zA at ±θ — planned in
//! one arm posture before the first move.
//!
//! Where the paper's angles do not fit the placement (the +28° tilt about yA
//! would drive J5 through the wrist singularity, say), the check takes the
//! largest symmetric angle that fits — the paper's equations need +θ and −θ
//! alike (eq. 3) — and says so; the error table (eq. 7) is then computed for
//! the angles actually used. Below half the paper's angle the information is
//! gone, and the placement is refused with a way out.

use super::TcpMethod;
use crate::backend::motion::{Chain, Preflight, PreflightError, plan_posture_keeping, way_out};
use crate::backend::procedure::Axis;
use crate::geometry::{Joints, Location, RobotModel};

/// Angle steps when a tilt does not fit (deg).
const REDUCE_STEP_DEG: f64 = 2.0;

/// How far the poses of a calibration drift from the planned ones (mm): each
/// iteration re-centres the pose on the seam and corrects the tool, by up to
/// a millimetre or two (SPEC §2.1's assumed tools are off by about 1 mm;
/// seed 1's placement 48 moved its flange by 2.8 mm at iteration 2).
const DRIFT_MM: f64 = 3.0;

/// Every pose is planned shifted by [`DRIFT_MM`] along each world axis and
/// each diagonal too, so a later iteration's pose set is inside the posture
/// the pre-flight chose (issue 23: "xA −12° is not reachable in the planned
/// configuration" after 5 motions, at a placement near the edge of reach).
/// The reach is a sphere's: what matters is the drift's radial part, and
/// over these 14 directions some one has at least 0.8 of any drift's.
fn drift_shifts_mm() -> impl Iterator<Item = [f64; 3]> {
    let d = DRIFT_MM;
    let c = DRIFT_MM / 3f64.sqrt();
    let axes = [
        [d, 0.0, 0.0],
        [-d, 0.0, 0.0],
        [0.0, d, 0.0],
        [0.0, -d, 0.0],
        [0.0, 0.0, d],
        [0.0, 0.0, -d],
    ];
    let diagonals = (0..8).map(move |k| {
        let sign = |bit: usize| if k & bit == 0 { c } else { -c };
        [sign(1), sign(2), sign(4)]
    });
    axes.into_iter().chain(diagonals)
}

/// What a procedure adds to its planned poses while it runs, which the
/// pre-flight plans for too.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Slack {
    /// Each pose also moves ±this along world z (the laser-focus
    /// calibration's caustic scans) (mm).
    pub scan_depth_mm: f64,
    /// The centred pose may end at `base * c` for these `c`: the centring
    /// moves the start by what its reading says (ys, zs, and ρs about xs) to
    /// within its tolerance ([`Slack::centring`]). Each corrected base's pose
    /// set is planned too (seed 1's placement 57: a 2° turn moved the flange
    /// 8.7 mm, 4.4 mm out of reach).
    pub base_corrections: Vec<Location>,
}

impl Slack {
    /// Scans of ±`depth_mm`, no centring.
    #[must_use]
    pub fn scans(depth_mm: f64) -> Self {
        Self {
            scan_depth_mm: depth_mm,
            base_corrections: Vec::new(),
        }
    }

    /// Where centring on the seam takes the start, by the start's reading
    /// `point`: its translation, and its ρs turn where that is above the
    /// centring's tolerance `tol_rho_deg` (below it the centring does not
    /// turn). The centring's noise, and a later iteration's re-centring, can
    /// still turn it by a degree or two more: not planned for (at the edge of
    /// reach that refused 10 placements of 500 that calibrate), but met
    /// as it comes ([`super::measure::rotation_set`] narrows that tilt).
    #[must_use]
    pub fn centring(point: &crate::backend::devices::SeamPoint, tol_rho_deg: f64) -> Self {
        let shift = Location::translation(point.xs_mm, point.ys_mm, point.zs_mm);
        let turn = if point.rho_deg.abs() > tol_rho_deg {
            point.rho_deg
        } else {
            0.0
        };
        Self {
            scan_depth_mm: 0.0,
            base_corrections: vec![shift * Location::rx(turn)],
        }
    }
}

/// The pose set: the centred pose, then ±θ about x, y and z of it.
#[must_use]
pub fn pose_set(base: &Location, theta_deg: [f64; 3]) -> Vec<Location> {
    let mut out = vec![*base];
    for axis in Axis::ALL {
        let t = theta_deg[axis.index()];
        out.push(*base * axis.rotation(t));
        out.push(*base * axis.rotation(-t));
    }
    out
}

/// The plan, or the first pose whose tool bodies enter a part.
fn keep_clear(
    model: &RobotModel,
    limits: Option<&crate::model::SafetyLimits>,
    plan: crate::backend::motion::PosturePlan,
) -> Result<crate::backend::motion::PosturePlan, crate::backend::motion::PostureError> {
    let Some(l) = limits else {
        return Ok(plan);
    };
    for (index, q) in plan.joints.iter().enumerate() {
        if let Some(i) = crate::model::keepout::first_intrusion(
            &model.forward(q),
            &l.tool_bodies,
            &l.keep_out,
            l.keep_out_clearance_mm,
        ) {
            return Err(crate::backend::motion::PostureError::Collision {
                index,
                detail: format!(
                    "the {} would come {:.1} mm into the {}'s keep-out",
                    i.body, i.depth_mm, i.part
                ),
            });
        }
    }
    Ok(plan)
}

/// Name pose `i` of [`pose_set`].
#[must_use]
pub fn pose_name(i: usize, theta_deg: [f64; 3]) -> String {
    if i == 0 {
        return "the centred pose".into();
    }
    let axis = Axis::ALL[(i - 1) / 2];
    let sign = if i % 2 == 1 { 1.0 } else { -1.0 };
    format!(
        "the {:+.0}° tilt about {}A",
        sign * theta_deg[axis.index()],
        axis.name()
    )
}

/// Fit the pose set to the placement: the angles used (the paper's, or the
/// largest symmetric ones that fit) and the posture. The paper method needs
/// at least half its angles; the best method, whose pose planner keeps only
/// the candidates the posture reaches, a quarter (for choosing the posture).
///
/// # Errors
/// [`PreflightError`] when even half the angles (or the centred pose
/// itself) cannot be reached in one posture.
pub fn fit(
    model: &RobotModel,
    tool: &Location,
    base: &Location,
    reference: &Joints,
    theta_deg: [f64; 3],
    method: TcpMethod,
) -> Result<([f64; 3], Preflight), Box<PreflightError>> {
    fit_with_depth(model, tool, base, reference, theta_deg, method, 0.0)
}

/// [`fit`] for a procedure that also moves ±`depth_mm` along world z at
/// every pose (the laser-focus calibration's caustic scans): each pose is
/// checked at both ends of its scan too.
pub fn fit_with_depth(
    model: &RobotModel,
    tool: &Location,
    base: &Location,
    reference: &Joints,
    theta_deg: [f64; 3],
    method: TcpMethod,
    depth_mm: f64,
) -> Result<([f64; 3], Preflight), Box<PreflightError>> {
    fit_clear(
        model,
        tool,
        base,
        reference,
        theta_deg,
        method,
        &Slack::scans(depth_mm),
        None,
    )
}

/// [`fit_with_depth`] with every pose (its scan's ends and drifted copies
/// too) at its planned joints kept clear of the cell's parts by the guard's
/// keep-outs, where `limits` has them: a tilt whose tool bodies would enter
/// a part is reduced as one out of reach is (issue 23: the focus
/// calibration's −24° tilt about yA drove the sensor housing into the
/// calibration plates beside the analyzer, part way).
///
/// # Errors
/// As [`fit_with_depth`].
#[allow(clippy::too_many_arguments)] // the pose set's description, one by one
pub fn fit_clear(
    model: &RobotModel,
    tool: &Location,
    base: &Location,
    reference: &Joints,
    theta_deg: [f64; 3],
    method: TcpMethod,
    slack: &Slack,
    limits: Option<&crate::model::SafetyLimits>,
) -> Result<([f64; 3], Preflight), Box<PreflightError>> {
    let mut theta = theta_deg;
    let mut adaptations = Vec::new();
    let depth_mm = slack.scan_depth_mm;
    // Pose i of the set stays at index i (its name); after the seven come
    // the sets of the turned bases, the ends of every pose's scan, and every
    // one of those shifted by the drift (`owner` says whose each is).
    let expand = |theta: [f64; 3]| -> (Vec<Location>, Vec<usize>) {
        let mut all: Vec<(Location, usize)> = pose_set(base, theta).into_iter().zip(0..).collect();
        for c in &slack.base_corrections {
            all.extend(pose_set(&(*base * *c), theta).into_iter().zip(0..));
        }
        if depth_mm > 0.0 {
            for (p, i) in all.clone() {
                all.push((p.shift(0.0, 0.0, -depth_mm), i));
                all.push((p.shift(0.0, 0.0, depth_mm), i));
            }
        }
        let anchors = all.clone();
        for (p, i) in anchors {
            for d in drift_shifts_mm() {
                all.push((p.shift(d[0], d[1], d[2]), i));
            }
        }
        all.into_iter().unzip()
    };
    loop {
        let (poses, owner) = expand(theta);
        let planned = plan_posture_keeping(model, tool, &poses, reference, Chain::Star)
            .and_then(|plan| keep_clear(model, limits, plan));
        match planned {
            Ok(mut plan) => {
                // The joints of the seven poses; the margin is the worst of all.
                plan.joints.truncate(7);
                plan.worst_pose = owner.get(plan.worst_pose).copied().unwrap_or(0);
                for axis in Axis::ALL {
                    let (was, now) = (theta_deg[axis.index()], theta[axis.index()]);
                    if now < was {
                        adaptations.push(format!(
                            "rotations about {}A at ±{now:.0}° instead of ±{was:.0}°: ±{was:.0}° does not fit this placement in one arm configuration",
                            axis.name()
                        ));
                    }
                }
                return Ok((theta, Preflight { plan, adaptations }));
            }
            Err(reason) => {
                // A scan end or a drifted copy stands for its pose.
                let i = owner.get(reason.pose_index()).copied().unwrap_or(0);
                let give_up = |reason: crate::backend::motion::PostureError| {
                    let reason = reason.with_index(i);
                    Box::new(PreflightError {
                        what: format!("{} ({} method)", pose_name(i, theta_deg), method.name()),
                        way_out: way_out(
                            model,
                            tool,
                            &pose_set(base, theta_deg),
                            reference,
                            Chain::Star,
                        ),
                        reason,
                    })
                };
                if i == 0 {
                    return Err(give_up(reason));
                }
                let k = Axis::ALL[(i - 1) / 2].index();
                let next = theta[k] - REDUCE_STEP_DEG;
                let least = match method {
                    TcpMethod::Paper => 0.5,
                    TcpMethod::Best => 0.25,
                };
                if next < theta_deg[k] * least {
                    return Err(give_up(reason));
                }
                theta[k] = next;
            }
        }
    }
}

/// How well the calibration's pose set fits at one place on the table.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Fit {
    /// One posture with every joint ≥ 10° from its limits and |q5| ≥ 10°.
    Comfortable,
    /// One posture reaches every pose, but with less room than that.
    Tight,
    /// No posture reaches every pose.
    Impossible,
}

/// A placement map: grid points `[x, y]` on the table (mm) and how the
/// calibration fits there.
pub type PlacementMap = Vec<([f64; 2], Fit)>;

/// Where on a table the calibration plates fit: the pose set with the
/// paper's (or the best method's) full angles, its seam along `yaw_deg`, at
/// every point of a 50 mm grid at height `table_z_mm` within the arm's reach
/// — for the integrator placing a fixture (the 3-D view draws it).
#[must_use]
pub fn placement_map(
    model: &RobotModel,
    tool: &Location,
    table_z_mm: f64,
    yaw_deg: f64,
    theta_deg: [f64; 3],
) -> PlacementMap {
    const STEP_MM: f64 = 50.0;
    let reach = model.max_reach_mm() + model.flange_mm;
    let reference: Joints = [0.0, -90.0, 90.0, 0.0, 0.0, 0.0];
    let mut out = Vec::new();
    let n = (reach / STEP_MM).ceil() as i32;
    for i in -n..=n {
        for j in -n..=n {
            let (x, y) = (f64::from(i) * STEP_MM, f64::from(j) * STEP_MM);
            let r = x.hypot(y);
            if r > reach || r < 150.0 {
                continue;
            }
            let base = Location::trans(x, y, table_z_mm, yaw_deg, 0.0, 0.0) * Location::rx(180.0);
            let fit = match crate::backend::motion::plan_posture(
                model,
                tool,
                &pose_set(&base, theta_deg),
                &reference,
                Chain::Star,
            ) {
                Ok(p) if p.comfortable() => Fit::Comfortable,
                Ok(_) => Fit::Tight,
                Err(_) => Fit::Impossible,
            };
            out.push(([x, y], fit));
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::backend::motion::plan_posture;
    use crate::geometry::Margin;

    #[test]
    fn a_tilt_that_would_drive_a_tool_body_into_a_part_is_reduced_up_front() {
        use crate::model::{KeepOut, KeepOutShape, SafetyLimits, ToolBody};
        let model = RobotModel::rx90();
        let tool = Location::translation(0.0, 0.0, 250.0);
        // The TCP on a plate's surface, pointing down; a nozzle 60 mm to the
        // side of the tool axis ends 30 mm above the TCP. Tilted about xA by
        // θ its tip comes 60·sin θ − 30·cos θ below the TCP: into the plate
        // from about 26.6°, inside the 2 mm clearance (and the 3 mm drift)
        // from about 20°.
        let base = Location::trans(600.0, 0.0, -200.0, 0.0, 180.0, 0.0);
        let limits = SafetyLimits {
            tool_bodies: vec![ToolBody {
                name: "nozzle".into(),
                tip_mm: [0.0, 60.0, 220.0],
            }],
            keep_out: vec![KeepOut {
                name: "plate".into(),
                frame: Location::translation(600.0, 0.0, -200.0),
                shape: KeepOutShape::Box {
                    min_mm: [-300.0, -300.0, -50.0],
                    max_mm: [300.0, 300.0, 0.0],
                },
            }],
            ..SafetyLimits::default()
        };
        let theta = [30.0, 20.0, 20.0];
        let q0 = [0.0, -60.0, 150.0, 0.0, 0.0, 0.0];
        let free = fit_clear(
            &model,
            &tool,
            &base,
            &q0,
            theta,
            TcpMethod::Paper,
            &Slack::default(),
            None,
        )
        .expect("reachable");
        assert!(
            (0..3).all(|k| (free.0[k] - theta[k]).abs() < 1e-12),
            "without the part nothing is reduced: {:?}",
            free.0
        );
        let (used, pre) = fit_clear(
            &model,
            &tool,
            &base,
            &q0,
            theta,
            TcpMethod::Paper,
            &Slack::default(),
            Some(&limits),
        )
        .expect("fits with a smaller tilt");
        assert!(used[0] < 24.0 && used[0] >= 15.0, "{used:?}");
        assert!(
            (1..3).all(|k| (used[k] - theta[k]).abs() < 1e-12),
            "{used:?}"
        );
        assert!(pre.adaptations.iter().any(|a| a.contains("xA")), "{pre:?}");
        // Independently: at the angle used, both tilts keep the nozzle's tip
        // above the plate by more than the clearance.
        for sign in [1.0, -1.0] {
            let pose = base * Axis::X.rotation(sign * used[0]);
            let tip =
                (pose * tool.inverse()).transform_point(&nalgebra::Vector3::new(0.0, 60.0, 220.0));
            assert!(tip.z > -200.0 + 2.0, "{sign}: tip at z {:.2}", tip.z);
        }
    }

    #[test]
    fn a_tilt_that_does_not_fit_is_reduced_symmetrically_and_said() {
        let model = RobotModel::rx90();
        let tool = Location::translation(0.0, 0.0, 250.0);
        // The seam along the robot's radius, far out: a 28° tilt about yA
        // (in the arm's plane) swings the wrist through q5 = 0.
        let base = Location::trans(600.0, 0.0, -300.0, 0.0, 180.0, 0.0);
        let theta = [18.0, 28.0, 35.0];
        let full = plan_posture(
            &model,
            &tool,
            &pose_set(&base, theta),
            &[0.0; 6],
            Chain::Star,
        );
        assert!(full.is_err(), "the full set fits: {full:?}");
        let (used, pre) = fit(&model, &tool, &base, &[0.0; 6], theta, TcpMethod::Paper)
            .expect("a reduced set fits");
        assert!(used[1] < 28.0 && used[1] >= 14.0, "{used:?}");
        assert_eq!((used[0], used[2]), (18.0, 35.0));
        assert_eq!(pre.adaptations.len(), 1, "{:?}", pre.adaptations);
        assert!(pre.adaptations[0].contains("yA"), "{:?}", pre.adaptations);
        // Independently: every pose of the reduced set, solved in the chosen
        // configuration, is inside the limits.
        for (q, p) in pre.plan.joints.iter().zip(pose_set(&base, used)) {
            assert!((model.forward(q) * tool).approx_eq(&p, 1e-6, 1e-9));
            assert!(Margin::of(&model, q).score_deg() >= 1.0);
        }
    }

    #[test]
    fn the_placement_map_agrees_with_the_planner_and_the_shipped_layout_is_comfortable() {
        let model = RobotModel::rx90();
        let tool = Location::translation(0.0, 0.0, 250.0);
        let theta = [18.0, 28.0, 35.0];
        let map = placement_map(&model, &tool, -200.0, 0.0, theta);
        assert!(map.len() > 300, "{}", map.len());
        let at = |x: f64, y: f64| {
            map.iter()
                .find(|(p, _)| (p[0] - x).abs() < 1e-9 && (p[1] - y).abs() < 1e-9)
                .map(|(_, f)| *f)
        };
        // The shipped calibration plates (600, 0) are comfortable; far out
        // they are impossible; the map never lists a point beyond the reach.
        assert_eq!(at(600.0, 0.0), Some(Fit::Comfortable));
        assert!(map.iter().all(|(p, _)| p[0].hypot(p[1]) <= 1100.0));
        assert!(map.iter().any(|(_, f)| *f == Fit::Impossible));
        // Independently, at a few points: the full pose set planned directly.
        for &(x, y) in &[(600.0, 0.0), (850.0, 300.0), (300.0, -200.0), (0.0, 700.0)] {
            let base = Location::trans(x, y, -200.0, 0.0, 0.0, 0.0) * Location::rx(180.0);
            let direct = plan_posture(
                &model,
                &tool,
                &pose_set(&base, theta),
                &[0.0, -90.0, 90.0, 0.0, 0.0, 0.0],
                Chain::Star,
            );
            let want = match direct {
                Ok(p) if p.comfortable() => Fit::Comfortable,
                Ok(_) => Fit::Tight,
                Err(_) => Fit::Impossible,
            };
            assert_eq!(at(x, y), Some(want), "({x}, {y})");
        }
    }
}
