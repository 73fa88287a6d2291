//! The bounds a physical welding cell puts on a scenario: how long a seam,
//! how large a plate, how many workpieces, where they may lie (within the
//! robot's reach, clear of its base, apart from each other). The scenario
//! loader checks them before it builds anything, so every loop and allocation
//! of the simulator is bounded by them, and nonsense that would otherwise be
//! simulated silently is refused with the number that is wrong.

use std::collections::HashMap;

use nalgebra::Vector3;

use super::workpiece::Workpiece;
use crate::geometry::{Location, RobotModel};

/// The most workpieces in one cell.
pub const MAX_WORKPIECES: usize = 32;
/// The longest seam, plate or path length (mm): a few times the robot's reach.
pub const MAX_LENGTH_MM: f64 = 3000.0;
/// The largest plate width, radius, amplitude, lead or polyline coordinate (mm).
pub const MAX_SIZE_MM: f64 = 2000.0;
/// The shortest wavelength of a sinusoidal seam or plate unevenness (mm).
pub const MIN_WAVELENGTH_MM: f64 = 2.0;
/// The largest plate unevenness (µm).
pub const MAX_UNEVENNESS_UM: f64 = 10_000.0;
/// The most polyline points, and the most gaps in one seam.
pub const MAX_POINTS: usize = 1000;
/// No seam comes nearer than this to the robot's base (mm): the arm's own
/// body is there.
pub const MIN_BASE_CLEARANCE_MM: f64 = 250.0;
/// Two workpieces' seams stay this far apart (mm): closer, the plates
/// overlap and the sensor's line would see both.
pub const MIN_SEAM_SEPARATION_MM: f64 = 10.0;
/// The fastest TCP speed a limit may name (mm/s).
pub const MAX_SPEED_MM_S: f64 = crate::backend::guard::MAX_SPEED_MM_S;

/// How far from the robot's base a TCP can be (mm): base to shoulder, the
/// arm, the flange and the longest of `tools`.
#[must_use]
pub fn reach_mm(model: &RobotModel, tools: &[Location]) -> f64 {
    let shoulder = Vector3::new(
        model.shoulder_forward_mm,
        model.shoulder_lateral_mm,
        model.shoulder_height_mm,
    )
    .norm();
    let tool = tools
        .iter()
        .map(|t| t.position().norm())
        .fold(0.0, f64::max);
    shoulder + model.max_reach_mm() + model.flange_mm + tool
}

/// A workpiece the cell cannot hold where the scenario puts it: its index
/// (from 0) and why.
#[derive(Debug, Clone, PartialEq)]
pub struct Misplaced {
    /// The workpiece at fault (0-based; messages count from 1).
    pub index: usize,
    /// What is wrong, with the numbers.
    pub message: String,
}

/// Check where the workpieces lie: every seam within `reach_mm` of the base
/// somewhere, none nearer than [`MIN_BASE_CLEARANCE_MM`], and no two seams
/// closer than [`MIN_SEAM_SEPARATION_MM`].
///
/// # Errors
/// The first misplaced workpiece.
pub fn check_placement(
    workpieces: &[Workpiece],
    base: &Location,
    reach_mm: f64,
) -> Result<(), Misplaced> {
    let origin = base.position();
    let polylines: Vec<Vec<Vector3<f64>>> =
        workpieces.iter().map(|w| w.world_polyline(2.0)).collect();
    for (i, pts) in polylines.iter().enumerate() {
        let near = pts
            .iter()
            .map(|p| (p - origin).norm())
            .fold(f64::INFINITY, f64::min);
        if near > reach_mm {
            return Err(Misplaced {
                index: i,
                message: format!(
                    "out of reach: its seam is {near:.0} mm from the robot's base at the nearest, the robot reaches {reach_mm:.0} mm"
                ),
            });
        }
        if near < MIN_BASE_CLEARANCE_MM {
            return Err(Misplaced {
                index: i,
                message: format!(
                    "inside the robot: its seam passes {near:.0} mm from the robot's base (the world origin), at least {MIN_BASE_CLEARANCE_MM:.0} mm needed"
                ),
            });
        }
    }
    if let Some((i, j, d)) = first_too_close(&polylines, MIN_SEAM_SEPARATION_MM) {
        return Err(Misplaced {
            index: i,
            message: format!(
                "overlaps workpiece {}: their seams come within {d:.1} mm of each other, at least {MIN_SEAM_SEPARATION_MM:.0} mm needed",
                j + 1
            ),
        });
    }
    Ok(())
}

/// The first polyline (by index `i`) that comes within `limit` of an earlier
/// one `j`, with the smallest distance `d` (mm): `(i, j, d)`. Their samples
/// are 2 mm apart, so `d` is within 1 mm of the true distance. Every point
/// goes into one grid of `limit`-sized cells and is compared only with the
/// points of the 27 cells around it: linear in the points, however the seams
/// interleave.
fn first_too_close(polylines: &[Vec<Vector3<f64>>], limit: f64) -> Option<(usize, usize, f64)> {
    #[allow(clippy::cast_possible_truncation)] // coordinates are bounded (MAX_SIZE_MM)
    let cell =
        |p: &Vector3<f64>| -> [i64; 3] { std::array::from_fn(|k| (p[k] / limit).floor() as i64) };
    let mut grid: HashMap<[i64; 3], Vec<(usize, usize)>> = HashMap::new();
    for (w, pts) in polylines.iter().enumerate() {
        for (k, p) in pts.iter().enumerate() {
            grid.entry(cell(p)).or_default().push((w, k));
        }
    }
    for (i, pts) in polylines.iter().enumerate() {
        let mut worst: Option<(usize, f64)> = None;
        for p in pts {
            let c = cell(p);
            for dx in -1..=1 {
                for dy in -1..=1 {
                    for dz in -1..=1 {
                        let Some(v) = grid.get(&[c[0] + dx, c[1] + dy, c[2] + dz]) else {
                            continue;
                        };
                        for &(j, k) in v {
                            if j >= i {
                                continue;
                            }
                            let d = (p - polylines[j][k]).norm();
                            if d < limit && worst.is_none_or(|(_, w)| d < w) {
                                worst = Some((j, d));
                            }
                        }
                    }
                }
            }
        }
        if let Some((j, d)) = worst {
            return Some((i, j, d));
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::workpiece::SeamShape;

    fn line_at(x: f64, y: f64, z: f64) -> Workpiece {
        Workpiece::new(
            "line".into(),
            Location::from_array([x, y, z, 0.0, 0.0, 0.0]),
            SeamShape::Line { length: 100.0 },
            Vec::new(),
        )
    }

    #[test]
    fn far_near_and_overlapping_workpieces_are_refused() {
        let base = Location::identity();
        let reach = reach_mm(
            &RobotModel::rx90(),
            &[Location::translation(0.0, 0.0, 250.0)],
        );
        assert!((reach - 1235.0).abs() < 1e-9, "{reach}");
        let ok = [line_at(600.0, 0.0, -600.0), line_at(600.0, 100.0, -600.0)];
        check_placement(&ok, &base, reach).expect("apart and in reach");
        let far = [line_at(5000.0, 0.0, -600.0)];
        let e = check_placement(&far, &base, reach).expect_err("far");
        assert!(e.message.contains("out of reach"), "{e:?}");
        let origin = [line_at(0.0, 0.0, 0.0)];
        let e = check_placement(&origin, &base, reach).expect_err("origin");
        assert!(e.message.contains("inside the robot"), "{e:?}");
        let twice = [line_at(600.0, 0.0, -600.0), line_at(600.0, 3.0, -600.0)];
        let e = check_placement(&twice, &base, reach).expect_err("overlap");
        assert_eq!(e.index, 1);
        assert!(e.message.contains("overlaps workpiece 1"), "{e:?}");
    }
}
