//! The paper's tracking algorithm (§4, Fig. 5), its 7 steps exactly:
//!
//! 1. the sensor TCP is on the seam, xs tangent to it: `loc1`;
//! 2. `MOVE loc1:trans(Δ,0,0,0,0,0)` — this is `loc2`;
//! 3. measure there: `loc3 = loc2:trans(xs,ys,zs):RX(ρs)` (on the seam, ρs = 0);
//! 4. `loc4 = loc3:trans(0,Δ,0,0,0,0)`;
//! 5. `loc5 = FRAME(loc1, loc3, loc4, loc3)`: origin loc3, x from loc1 to
//!    loc3, xy-plane through loc1, loc3, loc4;
//! 6. move to `loc5` and store it;
//! 7. `loc1 = loc5`, go to 2.
//!
//! As the paper notes, loc5's x axis is the chord from loc1 to loc3, so it is
//! tangent only if Δ is small against the seam's radius of curvature: the
//! chord lags the tangent at loc3 by κΔ/2.

use super::TeachEnd;
use super::session::{Finish, Session};
use crate::backend::center::Centered;
use crate::backend::devices::{SeamPoint, SeamReading};
use crate::backend::procedure::ProcedureError;
use crate::geometry::{FrameError, Location};

/// Step 2's target: `loc1 : trans(Δ, 0, 0, 0, 0, 0)`.
#[must_use]
pub fn loc2(loc1: &Location, step_mm: f64) -> Location {
    *loc1 * Location::trans(step_mm, 0.0, 0.0, 0.0, 0.0, 0.0)
}

/// Step 3: `loc3 = loc2 : trans(xs, ys, zs) : rx(ρs)`.
#[must_use]
pub fn loc3(loc2: &Location, p: &SeamPoint) -> Location {
    *loc2 * p.as_location()
}

/// Step 4: `loc4 = loc3 : trans(0, Δ, 0, 0, 0, 0)`.
#[must_use]
pub fn loc4(loc3: &Location, step_mm: f64) -> Location {
    *loc3 * Location::trans(0.0, step_mm, 0.0, 0.0, 0.0, 0.0)
}

/// Step 5: `loc5 = frame(loc1, loc3, loc4, loc3)`.
///
/// # Errors
/// loc1 and loc3 coincide, or loc4 lies on the line through them.
pub fn loc5(loc1: &Location, loc3: &Location, loc4: &Location) -> Result<Location, FrameError> {
    Location::frame(loc1, loc3, loc4, loc3)
}

/// Steps 2–5 from `loc1` and the reading taken at `loc2` (pure geometry,
/// for tests and the GUI's step view).
///
/// # Errors
/// As [`loc5`].
pub fn next_location(
    loc1: &Location,
    step_mm: f64,
    reading_at_loc2: &SeamPoint,
) -> Result<Location, FrameError> {
    let l2 = loc2(loc1, step_mm);
    let l3 = loc3(&l2, reading_at_loc2);
    let l4 = loc4(&l3, step_mm);
    loc5(loc1, &l3, &l4)
}

/// The paper's loop, from a centered start.
pub(crate) fn run(s: &mut Session<'_>, start: &Centered) -> Finish {
    match run_inner(s, start) {
        Ok(never) => match never {},
        Err(f) => f,
    }
}

fn run_inner(s: &mut Session<'_>, start: &Centered) -> Result<std::convert::Infallible, Finish> {
    let step = s.params.step_mm;
    // Location I: the robot's location after center on seam (step 1). The
    // stored start is the seam point measured there.
    let mut loc1 = start.location;
    s.store(loc3(&loc1, &start.point), start.point, 0.0)?;
    let mut basis = SeamReading::valid(s.cell.now_s(), start.point);
    loop {
        if let Some(f) = s.length_reached() {
            return Err(f);
        }
        // Step 2.
        let l2 = loc2(&loc1, step);
        s.move_to(l2, basis, "step 2: moving along xs to loc2")?;
        // Step 3.
        let reading = s.read(1, &l2)?;
        let Some(point) = reading.point.filter(SeamPoint::is_finite) else {
            return Err(Finish::end(
                TeachEnd::SeamLost,
                format!(
                    "seam lost at loc2 = {l2}, {:.1} mm along the taught path",
                    s.arc_mm() + step
                ),
            ));
        };
        let l3 = loc3(&l2, &point);
        // Step 4.
        let l4 = loc4(&l3, step);
        // Step 5.
        let l5 = loc5(&loc1, &l3, &l4).map_err(|e| {
            Finish::Fault(ProcedureError::Failed(format!(
                "step 5: frame(loc1, loc3, loc4, loc3) at {l3}: {e}"
            )))
        })?;
        // Step 6.
        s.move_to(l5, reading, "step 6: moving to loc5")?;
        s.store(l5, point, step)?;
        // Step 7.
        loc1 = l5;
        basis = reading;
    }
}
