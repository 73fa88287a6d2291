//! Where the sweep puts the cell's parts.
//!
//! - **The whole reach** ([`draw_cell`]): the calibration plates, the beam
//!   analyzer and the seam to teach, each at its own random placement — its
//!   centre at a horizontal radius of 350…850 mm from the robot's base (the
//!   world origin), any azimuth, at a height of −700…−100 mm; any yaw, and a
//!   tilt of ±8° about each horizontal axis of the part (`Rz(yaw)·Ry(pitch)·
//!   Rx(roll)`) — all together in one scenario. A draw is kept only when the
//!   parts' centres are [`MIN_CENTRE_DISTANCE_MM`] apart, their footprints
//!   (seen from above) do not overlap, and the scenario's own placement check
//!   (`sim::bounds::check_placement`) passes; otherwise the whole cell is
//!   drawn again from the same seeded stream.
//! - **The front box** ([`grid`], [`random_placements`], [`placed_front`]):
//!   the old sweep — one part (the procedure's own) at a grid point or a
//!   uniform draw over x 400…850, y −350…350, z −500…−100 mm, any yaw, the
//!   other parts removed.

use anyhow::{anyhow, bail};
use nalgebra::Vector3;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::Serialize;

use crate::geometry::Location;
use crate::sim::Scenario;
use crate::sim::bounds;
use crate::sim::scenario::StartPoses;
use crate::sim::workpiece::{SeamShape, Workpiece};

/// The whole reachable volume, as the issue lays a cell out.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct VolumeBounds {
    /// Horizontal distance of a part's centre from the robot's base (mm).
    pub radius_mm: [f64; 2],
    /// Height of a part's centre (mm, world z).
    pub z_mm: [f64; 2],
    /// Largest tilt about each horizontal axis of the part (deg).
    pub tilt_deg: f64,
}

/// The volume of `--volume full`.
pub const FULL_VOLUME: VolumeBounds = VolumeBounds {
    radius_mm: [350.0, 850.0],
    z_mm: [-700.0, -100.0],
    tilt_deg: 8.0,
};

/// Parts' centres stay this far apart (mm): the analyzer's housing and the
/// plates need room beside each other.
pub const MIN_CENTRE_DISTANCE_MM: f64 = 250.0;
/// Half the side of the beam analyzer's housing, seen from above (mm).
pub const ANALYZER_HALF_SIZE_MM: f64 = 60.0;
/// Draws tried before the sweep gives up on a cell (a scenario whose parts
/// cannot fit the volume).
const MAX_DRAWS: usize = 10_000;

/// Where one part is: its centre and its orientation.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct PartPose {
    /// The centre of the part's footprint (world, mm).
    pub centre_mm: [f64; 3],
    /// Rotation about the vertical (deg).
    pub yaw_deg: f64,
    /// Tilt about the part's own y axis after the yaw (deg).
    pub pitch_deg: f64,
    /// Tilt about the part's own x axis after the pitch (deg).
    pub roll_deg: f64,
}

impl PartPose {
    /// A draw over `b` from `rng`: uniform over the annulus's area, the
    /// height, the yaw and each tilt.
    fn draw(rng: &mut ChaCha8Rng, b: &VolumeBounds) -> Self {
        let [r0, r1] = b.radius_mm;
        let r = (r0 * r0 + (r1 * r1 - r0 * r0) * rng.random::<f64>()).sqrt();
        let azimuth = std::f64::consts::TAU * rng.random::<f64>();
        let z = b.z_mm[0] + (b.z_mm[1] - b.z_mm[0]) * rng.random::<f64>();
        let mut tilt = || b.tilt_deg * (2.0 * rng.random::<f64>() - 1.0);
        let (pitch_deg, roll_deg) = (tilt(), tilt());
        Self {
            centre_mm: [r * azimuth.cos(), r * azimuth.sin(), z],
            yaw_deg: 360.0 * rng.random::<f64>() - 180.0,
            pitch_deg,
            roll_deg,
        }
    }

    /// The part's frame at its centre.
    #[must_use]
    pub fn location(&self) -> Location {
        let [x, y, z] = self.centre_mm;
        Location::translation(x, y, z)
            * Location::rz(self.yaw_deg)
            * Location::ry(self.pitch_deg)
            * Location::rx(self.roll_deg)
    }

    /// Horizontal distance of the centre from the world origin (mm).
    #[must_use]
    pub fn radius_mm(&self) -> f64 {
        self.centre_mm[0].hypot(self.centre_mm[1])
    }

    fn distance_mm(&self, other: &Self) -> f64 {
        (Vector3::from(self.centre_mm) - Vector3::from(other.centre_mm)).norm()
    }
}

/// One placement of the whole cell and the seed of its runs.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct CellPlacement {
    /// The calibration plates (the centre of their seam).
    pub plates: PartPose,
    /// The beam analyzer (the centre of its measurement plane).
    pub analyzer: PartPose,
    /// The seam to teach (the centre of its plate).
    pub seam: PartPose,
    /// The scenario's seed at this placement (every noise draw of its runs).
    pub seed: u64,
    /// Draws rejected before this one (overlaps, placement checks).
    pub redraws: usize,
}

/// A workpiece's footprint in its own frame: the centre and the half sizes
/// (x, y) of the rectangle where the simulator puts its plate.
fn footprint(w: &Workpiece) -> ([f64; 2], [f64; 2]) {
    if let SeamShape::CalibrationPlates { length, width, .. } = w.shape {
        return ([0.0, 0.0], [0.5 * length, width]);
    }
    let local = Workpiece::new(
        w.name.clone(),
        Location::identity(),
        w.shape.clone(),
        w.gaps_mm.clone(),
    );
    let pts = local.world_polyline(2.0);
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    for p in &pts {
        for k in 0..2 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    let c = [0.5 * (lo[0] + hi[0]), 0.5 * (lo[1] + hi[1])];
    // The plate the simulator puts under the seam: probe its edges.
    let reach = |dir: [f64; 2]| {
        let mut d = 0.0;
        while d < bounds::MAX_SIZE_MM {
            let p = Vector3::new(c[0] + dir[0] * (d + 1.0), c[1] + dir[1] * (d + 1.0), 0.0);
            if local.height_above_surface(&p).is_none() {
                break;
            }
            d += 1.0;
        }
        d
    };
    let mut half = [
        reach([1.0, 0.0]).min(reach([-1.0, 0.0])),
        reach([0.0, 1.0]).min(reach([0.0, -1.0])),
    ];
    if let SeamShape::Helix { radius, .. } = w.shape {
        // A cylinder: the probe sees no edge across it.
        half[1] = half[1].min(radius);
    }
    (c, half)
}

/// The rectangle `(centre, half)` of a part's own frame, at `frame`, seen
/// from above: its four corners (world x, y).
fn corners(frame: &Location, centre: [f64; 2], half: [f64; 2]) -> [[f64; 2]; 4] {
    let at = |sx: f64, sy: f64| {
        let p = frame.transform_point(&Vector3::new(
            centre[0] + sx * half[0],
            centre[1] + sy * half[1],
            0.0,
        ));
        [p.x, p.y]
    };
    [at(-1.0, -1.0), at(1.0, -1.0), at(1.0, 1.0), at(-1.0, 1.0)]
}

/// Do two convex quadrilaterals overlap (separating-axis test)?
#[must_use]
pub fn quads_overlap(a: &[[f64; 2]; 4], b: &[[f64; 2]; 4]) -> bool {
    let project = |q: &[[f64; 2]; 4], n: [f64; 2]| {
        q.iter()
            .map(|p| p[0] * n[0] + p[1] * n[1])
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
                (lo.min(v), hi.max(v))
            })
    };
    for q in [a, b] {
        for i in 0..4 {
            let (p, r) = (q[i], q[(i + 1) % 4]);
            let n = [p[1] - r[1], r[0] - p[0]];
            let (a0, a1) = project(a, n);
            let (b0, b1) = project(b, n);
            if a1 < b0 || b1 < a0 {
                return false;
            }
        }
    }
    true
}

/// The frame that puts a part's footprint centre at `pose`.
fn part_frame(pose: &PartPose, centre: [f64; 2]) -> Location {
    pose.location() * Location::translation(-centre[0], -centre[1], 0.0)
}

/// The indices of the plates and the seam to teach in `sc`.
fn cell_parts(sc: &Scenario) -> anyhow::Result<(usize, usize)> {
    let is_plates = |w: &Workpiece| matches!(w.shape, SeamShape::CalibrationPlates { .. });
    let plates = sc
        .workpieces
        .iter()
        .position(is_plates)
        .ok_or_else(|| anyhow!("the scenario has no calibration plates to place"))?;
    let seam = sc
        .start
        .teach_workpiece
        .filter(|&i| sc.workpieces.get(i).is_some_and(|w| !is_plates(w)))
        .or_else(|| sc.workpieces.iter().position(|w| !is_plates(w)))
        .ok_or_else(|| anyhow!("the scenario has no seam to teach to place"))?;
    if sc.analyzer.is_none() {
        bail!("the scenario has no beam analyzer to place");
    }
    Ok((plates, seam))
}

/// The scenario with the whole cell at `p`: the plates first, the seam to
/// teach second (the teach workpiece), the analyzer, no other workpiece; the
/// start poses left to the layout (each procedure finds its own part).
///
/// # Errors
/// The scenario lacks one of the parts.
pub fn placed_cell(sc: &Scenario, p: &CellPlacement) -> anyhow::Result<Scenario> {
    let (ip, is) = cell_parts(sc)?;
    let mut plates = sc.workpieces[ip].clone();
    let mut seam = sc.workpieces[is].clone();
    let (pc, _) = footprint(&plates);
    let (sc_c, _) = footprint(&seam);
    plates.frame = part_frame(&p.plates, pc);
    seam.frame = part_frame(&p.seam, sc_c);
    let mut out = sc.clone();
    out.workpieces = vec![
        Workpiece::new(plates.name, plates.frame, plates.shape, plates.gaps_mm),
        Workpiece::new(seam.name, seam.frame, seam.shape, seam.gaps_mm),
    ];
    if let Some(a) = out.analyzer.as_mut() {
        a.frame = p.analyzer.location();
    }
    out.start = StartPoses {
        teach_workpiece: Some(1),
        ..StartPoses::default()
    };
    out.seed = p.seed;
    Ok(out)
}

/// Is this draw a cell the scenario accepts, with room between its parts?
fn acceptable(sc: &Scenario, p: &CellPlacement) -> anyhow::Result<bool> {
    let poses = [p.plates, p.analyzer, p.seam];
    for i in 0..3 {
        for j in 0..i {
            if poses[i].distance_mm(&poses[j]) < MIN_CENTRE_DISTANCE_MM {
                return Ok(false);
            }
        }
    }
    let placed = placed_cell(sc, p)?;
    let mut quads: Vec<[[f64; 2]; 4]> = placed
        .workpieces
        .iter()
        .map(|w| {
            let (c, h) = footprint(w);
            corners(&w.frame, c, h)
        })
        .collect();
    if let Some(a) = &placed.analyzer {
        let h = ANALYZER_HALF_SIZE_MM.max(a.half_aperture_mm);
        quads.push(corners(&a.frame, [0.0, 0.0], [h, h]));
    }
    for i in 0..quads.len() {
        for j in 0..i {
            if quads_overlap(&quads[i], &quads[j]) {
                return Ok(false);
            }
        }
    }
    let s = &placed;
    let reach = bounds::reach_mm(
        &s.robot.model,
        &[
            s.sensor_tool.assumed,
            s.sensor_tool.truth,
            s.laser_tool.assumed,
            s.laser_tool.truth,
        ],
    );
    let base = Location::from_array(s.robot.model.base);
    Ok(bounds::check_placement(&s.workpieces, &base, reach).is_ok())
}

/// `n` placements of the whole cell over `b`, seeded: placement k is the
/// k-th accepted draw of one stream, so a sweep of more placements begins
/// with the same ones.
///
/// # Errors
/// The scenario lacks a part, or no acceptable draw in many tries.
pub fn draw_cell(
    sc: &Scenario,
    b: &VolumeBounds,
    n: usize,
    seed: u64,
) -> anyhow::Result<Vec<CellPlacement>> {
    cell_parts(sc)?;
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut out = Vec::with_capacity(n);
    for _ in 0..n {
        let mut redraws = 0;
        loop {
            let p = CellPlacement {
                plates: PartPose::draw(&mut rng, b),
                analyzer: PartPose::draw(&mut rng, b),
                seam: PartPose::draw(&mut rng, b),
                seed: u64::from(rng.random::<u32>()),
                redraws,
            };
            if acceptable(sc, &p)? {
                out.push(p);
                break;
            }
            redraws += 1;
            if redraws >= MAX_DRAWS {
                bail!("no placement of the cell's parts in {MAX_DRAWS} draws fits the volume");
            }
        }
    }
    Ok(out)
}

/// The grid: TCP positions over the table (x, y, surface height z) and yaws.
pub const GRID_X_MM: [f64; 4] = [400.0, 550.0, 700.0, 850.0];
/// y of the grid (mm).
pub const GRID_Y_MM: [f64; 3] = [-350.0, 0.0, 350.0];
/// Surface heights of the grid (mm, world z of the workpiece frame).
pub const GRID_Z_MM: [f64; 3] = [-500.0, -300.0, -100.0];
/// Yaws of the grid (deg about world z).
pub const GRID_YAW_DEG: [f64; 4] = [0.0, 90.0, 180.0, 270.0];

/// Every placement `[x, y, z, yaw]` of the front grid, in order.
#[must_use]
pub fn grid() -> Vec<[f64; 4]> {
    let mut out = Vec::new();
    for &x in &GRID_X_MM {
        for &y in &GRID_Y_MM {
            for &z in &GRID_Z_MM {
                for &yaw in &GRID_YAW_DEG {
                    out.push([x, y, z, yaw]);
                }
            }
        }
    }
    out
}

/// `n` placements drawn uniformly over the front grid's box, seeded.
#[must_use]
pub fn random_placements(n: usize, seed: u64) -> Vec<[f64; 4]> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let span = |rng: &mut ChaCha8Rng, a: &[f64]| {
        let (lo, hi) = (a[0], a[a.len() - 1]);
        lo + (hi - lo) * rng.random::<f64>()
    };
    (0..n)
        .map(|_| {
            [
                span(&mut rng, &GRID_X_MM),
                span(&mut rng, &GRID_Y_MM),
                span(&mut rng, &GRID_Z_MM),
                360.0 * rng.random::<f64>(),
            ]
        })
        .collect()
}

/// The scenario with one part at `placement` (front box), every other
/// workpiece out of the way: the plates for `tcp` and `timing`, the analyzer
/// for `focus`, the seam to teach for `teach` and `replay`.
///
/// # Errors
/// The scenario has no such part.
pub fn placed_front(
    sc: &Scenario,
    part: FrontPart,
    placement: [f64; 4],
) -> anyhow::Result<Scenario> {
    let [x, y, z, yaw] = placement;
    let mut s = sc.clone();
    s.start = StartPoses::default();
    let frame = Location::trans(x, y, z, yaw, 0.0, 0.0);
    if part == FrontPart::Analyzer {
        let a = s
            .analyzer
            .as_mut()
            .ok_or_else(|| anyhow!("the scenario has no beam analyzer"))?;
        a.frame = frame;
        s.workpieces.clear();
        return Ok(s);
    }
    let is_plates = |w: &Workpiece| matches!(w.shape, SeamShape::CalibrationPlates { .. });
    let k = match part {
        FrontPart::Plates => s.workpieces.iter().position(is_plates),
        _ => s
            .start
            .teach_workpiece
            .or_else(|| s.workpieces.iter().position(|w| !is_plates(w))),
    }
    .ok_or_else(|| anyhow!("the scenario has no workpiece for {part:?}"))?;
    let mut w = s.workpieces[k].clone();
    // Keep the part's own tilt (pitch, roll), place its origin and yaw.
    let own = w.frame.decompose();
    w.frame = frame * Location::trans(0.0, 0.0, 0.0, 0.0, own.pitch, own.roll);
    s.workpieces = vec![w];
    s.start.teach_workpiece = (part == FrontPart::Seam).then_some(0);
    Ok(s)
}

/// Which part the front box moves.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FrontPart {
    /// The calibration plates.
    Plates,
    /// The beam analyzer.
    Analyzer,
    /// The seam to teach.
    Seam,
}
