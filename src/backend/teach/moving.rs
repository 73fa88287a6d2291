//! The move method (issue 14): teaching without stopping. The robot follows
//! the predicted seam on a continuous motion; every 200 Hz reading becomes a
//! seam point with the TCP interpolated at the reading's controller time
//! (`backend::timing`, the sensor's clock as calibrated); the path ahead is
//! appended from the points as they come (a short look-ahead queued, so what
//! is learnt reaches the path within it, each waypoint a quadratic over the
//! last locations, [`predict_ahead`]). The speed is the highest whose
//! look-ahead the seam allows: its curvature (a straight line strays κ·L²/2),
//! its third derivative — growing curvature, torsion, the tangent turning —
//! (a quadratic fitted behind strays |c‴|·e(L, W)/6, its window W chosen to
//! miss least, [`fit_window_mm`]), and what the readings show (the speed drops
//! while they use more than [`FOV_USE_SLOW`] of the sensor's field of view).
//! The look-ahead shrinks at once and grows by no more than the seam taught
//! meanwhile ([`LOOKAHEAD_GROWTH`]): from the start no further than the seam
//! seen, and back to speed only after the seam has let it for a while. The
//! points are binned every [`BIN_MM`] (the readings of a bin averaged) and
//! stored as the best method stores its stops — then smoothed and resampled
//! the same way.
//!
//! Everything measured goes to the journal as it arrives (`Record::Stream`):
//! a killed teach loses no reading and no position report.

use super::TeachEnd;
use super::journal::StreamRecord;
use super::predict::{
    SeamShape, best_window, orientation_ahead, predict_ahead, seam_shape, stored_location,
};
use super::session::{Finish, Session, is_out_of_reach};
use crate::backend::center::Centered;
use crate::backend::devices::{PathRequest, SeamPoint, SeamReading};
use crate::backend::procedure::{ProcedureError, ProcedureEvent};
use crate::backend::timing::PoseTrack;
use crate::geometry::Location;

use super::pipeline::curvature_lookahead_mm;
pub use super::pipeline::{lookahead_mm, speed_for_curvature, speed_for_lookahead};

/// Readings closer together than this along the seam are averaged into one
/// stored location (mm).
pub const BIN_MM: f64 = 0.5;
/// Spacing of the waypoints queued ahead (mm).
pub const WAYPOINT_MM: f64 = 2.0;
/// The most a waypoint's orientation turns from the one queued before it,
/// per mm between them (deg/mm): 2.6 times the sharpest turn of the shipped
/// seams (the helix and the sine plate, 2.3°/mm). A short fit window's
/// tangent is noisy, and a sensor tool that is not the true one couples the
/// orientation back into the measured points (a turn moves them, the moved
/// points turn the next fit further): without the cap that loop ran away
/// to 50° a waypoint, which the guard refuses.
pub const MAX_TURN_DEG_PER_MM: f64 = 6.0;
/// The window of a waypoint's orientation (mm): a line's, longer than the
/// position's quadratic ([`orientation_ahead`]). A sensor tool that is not
/// the true one moves every measured point by the tool's error turned with
/// the flange (0.8 mm of error and a 10° turn: 0.14 mm); when the
/// orientation followed the position's short quadratic, that turned the
/// next waypoints further, and at sweep placements with the nominal tool the
/// yaw swung by 80° within 2 s, the taught tangent 4–5° RMS off and the speed
/// down to 5 mm/s.
pub const ORIENTATION_WINDOW_MM: f64 = 16.0;
/// The window of the curvature that carries that line's tangent forward (mm).
pub const CURVATURE_WINDOW_MM: f64 = 24.0;
/// Readings in a row at rest, with no position report, after which a
/// teach on the move whose queue ran dry ends (2 s of a 200 Hz stream).
const STALL_READINGS: usize = 400;
/// Teaching ends when the seam has been lost for this much travel (mm).
pub const LOST_MM: f64 = 1.5;
/// The furthest the queued path may stray from the seam where it curves or
/// its curvature changes (mm): the speed is lowered until the look-ahead
/// keeps within it.
pub const MAX_DEVIATION_MM: f64 = 1.0;
/// The slowest the robot goes on the move (mm/s).
pub const MIN_SPEED_MM_S: f64 = 5.0;
/// The look-ahead's fixed part (mm): a corner's blend.
pub const LOOKAHEAD_MARGIN_MM: f64 = 1.0;
/// How long a reading takes to reach the stored locations (s): the sensor's
/// latency, the controller's position report it waits for (every 16 ms,
/// 10 ms late on the paper's cell) and the loop. Measured in the simulator on
/// the paper's timing as the distance from the TCP to the last stored
/// location, the bin's [`BIN_MM`] included: 1.3 mm on average, 2.6 mm at
/// most at 50 mm/s; 1.4 and 3.1 mm at 100 mm/s (the worst is inside
/// [`LOOKAHEAD_MARGIN_MM`] more).
pub const PIPELINE_S: f64 = 0.03;
/// The stretch the seam's shape is judged over for the speed (mm): the
/// cubic's c‴ there carries 317·σ/(√n·W³) of noise per component,
/// 4·10⁻⁴ /mm² with the sensor's noise on the move — a fraction of the sine
/// plate's |c‴| (1.3·10⁻³ /mm² and more: κ′ between its crests, κ² at them).
pub const SHAPE_WINDOW_MM: f64 = 16.0;
/// The share of the sensor's field of view (`fov_y_mm`, `fov_z_mm` half
/// widths) the readings may use before the speed drops.
pub const FOV_USE_SLOW: f64 = 0.35;
/// The share at which the look-ahead is down to the slowest speed's.
pub const FOV_USE_FLOOR: f64 = 0.7;
/// How fast the look-ahead may grow (mm per mm of seam taught): at the
/// start, from the slowest speed's, it reaches no further past the seam seen
/// so far; after a slow-down, a single quiet estimate of the seam's shape
/// does not send the path 4 mm further at once, where the next would not
/// have.
pub const LOOKAHEAD_GROWTH: f64 = 1.0;
/// How far along the seam a reading's use of the field of view is
/// remembered, fading (mm): the speed comes back once the readings have been
/// in the middle for about this far.
pub const FOV_MEMORY_MM: f64 = 10.0;
/// Readings per journal batch (100 ms at 200 Hz).
const JOURNAL_BATCH: usize = 20;

/// The fit window of the waypoints `ahead_mm` on: the one with the least
/// expected miss ([`best_window`]) for the seam's shape freed of its
/// estimate's noise ([`SeamShape::unbiased`]: a straight seam's noisy |c‴|
/// must not shorten the window, or the waypoints wander with the noise)
/// (mm).
#[must_use]
pub fn fit_window_mm(shape: &SeamShape, ahead_mm: f64) -> f64 {
    best_window(&shape.unbiased(), ahead_mm, BIN_MM).0
}

/// The longest look-ahead, between `l_min` and `l_max`, over which the
/// quadratic prediction from its best window is expected to stray at most
/// [`MAX_DEVIATION_MM`] from a seam of this `shape`
/// ([`super::predict::extrapolation_miss_mm`]: the seam's third derivative
/// |c‴| — growing curvature, torsion, the tangent turning — as estimated,
/// noise and all, so on the slow side; and the locations' noise) (mm).
fn change_lookahead_mm(shape: &SeamShape, l_min: f64, l_max: f64) -> f64 {
    let miss = |l: f64| best_window(shape, l, BIN_MM).1;
    if miss(l_max) <= MAX_DEVIATION_MM {
        return l_max;
    }
    if miss(l_min) > MAX_DEVIATION_MM {
        return l_min;
    }
    let (mut lo, mut hi) = (l_min, l_max);
    for _ in 0..30 {
        let mid = 0.5 * (lo + hi);
        if miss(mid) <= MAX_DEVIATION_MM {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    lo
}

/// What limits the speed on the move.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SpeedLimit {
    /// Nothing: the teach's speed.
    Commanded,
    /// The curvature (κ·L²/2).
    Curvature,
    /// The seam's third derivative: growing curvature, torsion, the tangent
    /// turning (|c‴|·e(L, W)/6, `predict::extrapolation_miss_mm`).
    Change,
    /// The start: the look-ahead growing at [`LOOKAHEAD_GROWTH`] from the
    /// slowest speed's, no further than the seam seen (after a slow-down the
    /// reason for it is kept while the look-ahead grows back).
    Start,
    /// The readings use much of the field of view.
    FieldOfView,
}

/// The look-ahead on the move, at most `v_max`'s, and what set it: the
/// shortest of the look-aheads the seam's `shape` allows (the curvature's,
/// κ·L²/2 ≤ [`MAX_DEVIATION_MM`]; the curvature's change's, the expected
/// miss of the quadratic from its best window ≤ [`MAX_DEVIATION_MM`]) and
/// the one the field of view's share `fov_use` the readings used lately
/// allows (all of it up to [`FOV_USE_SLOW`], the slowest speed's at
/// [`FOV_USE_FLOOR`], linearly between).
#[must_use]
pub fn lookahead_on_the_move(
    v_max: f64,
    shape: &SeamShape,
    fov_use: f64,
    accel_mm_s2: f64,
    pipeline_s: f64,
) -> (f64, SpeedLimit) {
    let l_min = lookahead_mm(MIN_SPEED_MM_S, accel_mm_s2, pipeline_s);
    let l_max = lookahead_mm(v_max, accel_mm_s2, pipeline_s);
    let share = ((FOV_USE_FLOOR - fov_use) / (FOV_USE_FLOOR - FOV_USE_SLOW)).clamp(0.0, 1.0);
    let limits = [
        (
            SpeedLimit::Curvature,
            curvature_lookahead_mm(shape.curvature_per_mm),
        ),
        (SpeedLimit::Change, change_lookahead_mm(shape, l_min, l_max)),
        (SpeedLimit::FieldOfView, l_min + (l_max - l_min) * share),
    ];
    limits
        .iter()
        .copied()
        .fold((l_max, SpeedLimit::Commanded), |acc, (why, l)| {
            if l < acc.0 { (l, why) } else { acc }
        })
}

/// What a teach on the move used, for its report: the speeds it went at
/// along the seam, the sensor clock it paired with, what it read.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct MoveSummary {
    /// The commanded speed from each arc length on: (mm, mm/s).
    pub speed_profile: Vec<(f64, f64)>,
    /// The sensor's clock the readings were paired with.
    pub sensor_clock: crate::model::timing::SensorClock,
    /// The controller's position reports received.
    pub position_reports: usize,
    /// How much of the seam the speed was below the commanded one, and for
    /// what (mm of taught arc).
    pub slowed_mm: SlowedMm,
    /// The largest share of the sensor's field of view a reading used
    /// ([`fov_share`]).
    pub fov_use_max: f64,
}

/// The seam taught below the commanded speed, by what lowered it (mm).
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize)]
pub struct SlowedMm {
    /// The curvature ([`SpeedLimit::Curvature`]).
    pub curvature: f64,
    /// The curvature's change, torsion ([`SpeedLimit::Change`]).
    pub change: f64,
    /// The start: little seam seen yet ([`SpeedLimit::Start`]).
    pub start: f64,
    /// The readings near the field of view's edge ([`SpeedLimit::FieldOfView`]).
    pub field_of_view: f64,
}

/// What the loop keeps between readings.
struct Stream {
    track: PoseTrack,
    /// Readings whose controller time lies beyond the last report.
    pending: Vec<SeamReading>,
    /// Measured seam locations (and their readings) of the bin in progress.
    bin: Vec<(Location, SeamPoint)>,
    /// The last valid reading paired (the basis of the waypoints queued).
    basis: Option<SeamReading>,
    /// Where the TCP was when the seam was last seen.
    last_seen: Option<Location>,
    /// The last reading paired saw the seam.
    seeing: bool,
    /// Arc length of the last waypoint queued, along the stored locations (mm).
    queued_mm: f64,
    /// The last waypoint queued (its orientation bounds the next one's).
    last_waypoint: Option<Location>,
    /// For the journal.
    batch: StreamRecord,
    /// The speed commanded now.
    speed_mm_s: f64,
    /// The speeds commanded, for the report: (arc mm, mm/s).
    profile: Vec<(f64, f64)>,
    /// The sensor's field of view: half width across, half depth (mm).
    fov_mm: (f64, f64),
    /// The share of the field of view the readings used lately, fading over
    /// [`FOV_MEMORY_MM`], and the arc it was last updated at (mm).
    fov_use: (f64, f64),
    /// The largest share any reading used.
    fov_use_max: f64,
    /// Arc length taught with the speed set by each [`SpeedLimit`] but the
    /// commanded one (mm).
    slowed: SlowedMm,
    /// What set the speed, and from which arc length (mm).
    limit: (SpeedLimit, f64),
    /// The look-ahead allowed last, and the arc length then (mm).
    allowed_mm: (f64, f64),
    /// The arc length of the last re-configuration (mm).
    manoeuvre_at_mm: Option<f64>,
    /// The delay the look-ahead covers, as measured.
    lag: super::pipeline::LineLag,
}

pub(crate) fn run(s: &mut Session<'_>, start: &Centered) -> Finish {
    let mut st = Stream {
        track: PoseTrack::new(),
        pending: Vec::new(),
        bin: Vec::new(),
        basis: None,
        last_seen: None,
        seeing: true,
        queued_mm: 0.0,
        last_waypoint: None,
        batch: StreamRecord::default(),
        speed_mm_s: s.params.speed_mm_s,
        profile: Vec::new(),
        fov_mm: {
            let info = s.cell.sensor.info();
            (info.fov_y_mm, info.fov_z_mm)
        },
        fov_use: (0.0, 0.0),
        fov_use_max: 0.0,
        slowed: SlowedMm::default(),
        limit: (SpeedLimit::Start, 0.0),
        allowed_mm: (lookahead_mm(MIN_SPEED_MM_S, accel_of(s), PIPELINE_S), 0.0),
        manoeuvre_at_mm: None,
        lag: super::pipeline::LineLag::default(),
    };
    let finish = match run_inner(s, start, &mut st) {
        Err(f) => f,
        Ok(never) => match never {},
    };
    // The motion ends here whatever ended teaching; what is queued is dropped.
    if let Err(e) = s.cell.robot.stop() {
        s.ctx.emit(ProcedureEvent::Log {
            message: format!("stopping the continuous motion: {e}"),
        });
    }
    flush_journal(s, &mut st);
    note_limit(&mut st, SpeedLimit::Commanded, s.arc_mm());
    s.on_the_move = Some(MoveSummary {
        speed_profile: st.profile.clone(),
        sensor_clock: s.params.sensor_clock,
        position_reports: st.track.samples().len(),
        slowed_mm: st.slowed,
        fov_use_max: st.fov_use_max,
    });
    let profile: Vec<String> = st
        .profile
        .iter()
        .map(|(arc, v)| format!("{v:.0} mm/s from {arc:.0} mm"))
        .collect();
    let SlowedMm {
        curvature: curv,
        change,
        start: seen,
        field_of_view: fov,
    } = st.slowed;
    s.ctx.emit(ProcedureEvent::Log {
        message: format!(
            "on the move: {} readings, {} position reports, speed {}; slower for the curvature over {curv:.0} mm, its change {change:.0} mm, the start {seen:.0} mm, the field of view {fov:.0} mm (readings used {:.0} % of it at most); sensor clock {:+.3} ms, {:+.1} ppm",
            s.readings,
            st.track.samples().len(),
            profile.join(", "),
            100.0 * st.fov_use_max,
            s.params.sensor_clock.offset_ms,
            s.params.sensor_clock.drift_ppm
        ),
    });
    finish
}

fn fault(what: &str, e: crate::backend::devices::DeviceError) -> Finish {
    if e == crate::backend::devices::DeviceError::Stopped {
        return Finish::end(TeachEnd::Stopped, "STOP pressed");
    }
    Finish::Fault(ProcedureError::device(what, e))
}

fn flush_journal(s: &mut Session<'_>, st: &mut Stream) {
    if st.batch.readings.is_empty() && st.batch.poses.is_empty() {
        return;
    }
    let batch = std::mem::take(&mut st.batch);
    if let Some(j) = s.journal.as_mut()
        && let Err(e) = j.stream(&batch)
    {
        s.ctx.emit(ProcedureEvent::Log {
            message: format!("the journal lost a batch of raw readings: {e}"),
        });
    }
}

fn run_inner(
    s: &mut Session<'_>,
    start: &Centered,
    st: &mut Stream,
) -> Result<std::convert::Infallible, Finish> {
    let accel = accel_of(s);
    s.store(start.location * start.point.as_location(), start.point, 0.0)?;
    st.basis = Some(SeamReading::valid(s.cell.now_s(), start.point));
    st.queued_mm = s.arc_mm();
    s.moves += 1;
    // Readings in a row with the arm at rest and no report coming.
    let mut idle = 0_usize;
    loop {
        s.checkpoint()?;
        if let Some(f) = s.length_reached() {
            return Err(f);
        }
        queue_ahead(s, st, accel)?;
        let reading = s
            .cell
            .sensor
            .read()
            .map_err(|e| fault("reading the sensor", e))?;
        s.readings += 1;
        note_fov_use(s, st, &reading);
        let reports = s
            .cell
            .robot
            .path_reports()
            .map_err(|e| fault("reading the robot's position", e))?;
        for pose in &reports.poses {
            st.track.push(*pose);
        }
        st.batch.poses.extend(reports.poses.iter().copied());
        st.batch.readings.push(reading);
        st.pending.push(reading);
        if st.batch.readings.len() >= JOURNAL_BATCH {
            flush_journal(s, st);
        }
        pair(s, st)?;
        if reports.progress.moving
            && let (Some(q), Some(t)) = (st.track.samples().last(), s.taught.last())
        {
            let lag_mm = (q.tcp.position() - t.location.position()).norm();
            st.lag
                .observe(lag_mm, st.speed_mm_s, s.cell.robot.line_delay_s());
        }
        if let Some(f) = lost(s, st) {
            return Err(f);
        }
        let at_rest = !reports.progress.moving && reports.poses.is_empty();
        idle = if at_rest { idle + 1 } else { 0 };
        // At rest with readings no report will pair: else it read on for
        // ever, its pending readings growing (a survey took 23 GB).
        if idle > STALL_READINGS || (at_rest && st.pending.is_empty()) {
            // The queue ran dry without the seam ending: nothing more could be
            // predicted (queue_ahead ends teaching when that happens), or the
            // robot was stopped from outside.
            return Err(Finish::end(
                TeachEnd::SeamLost,
                format!(
                    "the motion ended {:.1} mm along the taught path",
                    s.arc_mm()
                ),
            ));
        }
    }
}

/// The cell's Cartesian acceleration as the planner should assume it: the
/// guard does not say, so a conservative figure for an RX90 carrying a
/// sensor (mm/s²).
fn accel_of(_s: &Session<'_>) -> f64 {
    1000.0
}

/// `w` with its orientation turned from `prev`'s by at most
/// [`MAX_TURN_DEG_PER_MM`] for the distance between them (its position kept).
fn turn_at_most(prev: &Location, w: &Location) -> Location {
    let turn_deg = prev.angle_to_deg(w);
    let allowed_deg = MAX_TURN_DEG_PER_MM * prev.distance_mm(w).max(0.5 * WAYPOINT_MM);
    if turn_deg <= allowed_deg {
        return *w;
    }
    let r = crate::backend::guard::interpolate(prev, w, allowed_deg / turn_deg);
    Location::from_parts(w.position(), *r.rotation())
}
/// Keep the path queued a look-ahead past the last stored location, and the
/// speed where the seam and the readings ask ([`lookahead_on_the_move`]; the
/// look-ahead shrinks at once, and grows by at most [`LOOKAHEAD_GROWTH`] of
/// the seam taught).
fn queue_ahead(s: &mut Session<'_>, st: &mut Stream, accel: f64) -> Result<(), Finish> {
    let p = s.params;
    let shape = seam_shape(&s.taught, SHAPE_WINDOW_MM);
    let lag_s = st.lag.pipeline_s();
    let (allowed, mut why) =
        lookahead_on_the_move(p.speed_mm_s, &shape, fov_use_now(s, st), accel, lag_s);
    let (held, at) = st.allowed_mm;
    let grown = held + LOOKAHEAD_GROWTH * (s.arc_mm() - at).max(0.0);
    let l = if allowed > grown {
        // Still recovering: what lowered it last still holds.
        why = st.limit.0;
        grown
    } else {
        allowed
    };
    st.allowed_mm = (l, s.arc_mm());
    let v = speed_for_lookahead(p.speed_mm_s, l, accel, lag_s);
    // Steps under 5 % are not sent, but the speed asked for is always
    // reached: a ramp's last step would otherwise leave it 2 % short.
    let back_to_full = v >= p.speed_mm_s && st.speed_mm_s < p.speed_mm_s;
    let changed = (v - st.speed_mm_s).abs() > 0.05 * p.speed_mm_s || back_to_full;
    if changed || st.profile.is_empty() {
        st.speed_mm_s = v;
        st.profile.push((s.arc_mm(), v));
    }
    if why != st.limit.0 {
        note_limit(st, why, s.arc_mm());
    }
    let ahead = lookahead_mm(st.speed_mm_s, accel, lag_s);
    // The teach's predict_window_mm is the stops' window: on the move the
    // waypoints' fit window is the one the error model prefers.
    let fit_window = fit_window_mm(&shape, ahead + WAYPOINT_MM);
    let mut waypoints = Vec::new();
    while st.queued_mm + WAYPOINT_MM - s.arc_mm() <= ahead + WAYPOINT_MM {
        let d = st.queued_mm + WAYPOINT_MM - s.arc_mm();
        let Some(w) = predict_ahead(&s.taught, d, fit_window, BIN_MM) else {
            return Err(Finish::end(TeachEnd::SeamLost, "nothing to continue from"));
        };
        // The orientation from a longer window than the position's: see
        // [`ORIENTATION_WINDOW_MM`].
        let w = match orientation_ahead(&s.taught, d, ORIENTATION_WINDOW_MM, CURVATURE_WINDOW_MM) {
            Some(r) => Location::from_parts(w.position(), r),
            None => w,
        };
        let w = match st
            .last_waypoint
            .or_else(|| s.taught.last().map(|t| t.location))
        {
            Some(prev) => turn_at_most(&prev, &w),
            None => w,
        };
        st.last_waypoint = Some(w);
        waypoints.push(w);
        st.queued_mm += WAYPOINT_MM;
    }
    if waypoints.is_empty() && !changed {
        return Ok(());
    }
    let req = PathRequest {
        waypoints,
        speed_mm_s: st.speed_mm_s,
        blend_mm: 1.0,
        basis: st.basis,
    };
    let refused = |e: &crate::backend::devices::DeviceError| {
        is_out_of_reach(e) || crate::backend::motion::is_way_refused(e)
    };
    match s.cell.robot.path(&req) {
        Ok(()) => Ok(()),
        // Without stopping first: the last orientation, or a small tilt.
        Err(e) if refused(&e) => match last_orientation(s, st, &req) {
            Ok(()) => Ok(()),
            Err(_)
                if crate::backend::motion::is_way_refused(&e)
                    && st.basis.is_some_and(|b| b.is_valid()) =>
            {
                manoeuvre(s, st, &req, &e)
            }
            Err(again) => Err(Finish::end(
                TeachEnd::Unreachable,
                format!(
                    "the path ahead {:.1} mm along the taught path: {e}; with the last orientation: {again}",
                    s.arc_mm()
                ),
            )),
        },
        Err(e) => Err(fault("queueing the path ahead", e)),
    }
}

/// The best method's rule where a predicted pose is out of reach: the same
/// positions with the last stored location's orientation (the sensor still
/// sees the seam within its incidence limit), so a tilt the fit
/// extrapolated — near a joint's limit, or from the first millimetres'
/// short fit — does not end teaching where the seam itself is reachable.
/// Then the predicted poses, and those with the last orientation, tilted
/// about their TCP by a few degrees ([`super::reach::tilts`]): the first
/// the guard takes. The error is the last orientation's.
fn last_orientation(
    s: &mut Session<'_>,
    st: &mut Stream,
    req: &PathRequest,
) -> Result<(), crate::backend::devices::DeviceError> {
    let Some(last) = s.taught.last().map(|t| t.location) else {
        return Err(crate::backend::devices::DeviceError::Unsupported(
            "nothing taught".into(),
        ));
    };
    let kept: Vec<Location> = req
        .waypoints
        .iter()
        .map(|w| Location::from_parts(w.position(), *last.rotation()))
        .collect();
    let reach_refused = |e: &crate::backend::devices::DeviceError| {
        is_out_of_reach(e) || crate::backend::motion::is_way_refused(e)
    };
    let with = |waypoints: Vec<Location>| PathRequest {
        waypoints,
        ..req.clone()
    };
    let first = match s.cell.robot.path(&with(kept.clone())) {
        Ok(()) => {
            st.last_waypoint = kept.last().copied().or(st.last_waypoint);
            return Ok(());
        }
        Err(e) if reach_refused(&e) => e,
        Err(e) => return Err(e),
    };
    for base in [&req.waypoints, &kept] {
        for t in super::reach::tilts() {
            let tilted: Vec<Location> = base.iter().map(|w| *w * t).collect();
            match s.cell.robot.path(&with(tilted.clone())) {
                Ok(()) => {
                    st.last_waypoint = tilted.last().copied().or(st.last_waypoint);
                    return Ok(());
                }
                Err(e) if reach_refused(&e) => {}
                Err(e) => return Err(e),
            }
        }
    }
    Err(first)
}

/// The path ahead was refused on its way (the wrist singularity, a joint's
/// limit): the motion stops, the arm re-configures into the first refused
/// waypoint as the stop-and-go methods do ([`Session::reconfigure`]:
/// backed off, in joint space, journalled), measures the seam standing
/// there, stores it, and the motion starts again from there. The readings
/// the reports do not cover yet are dropped, and the pose track starts
/// afresh: a reading must never be paired across the manoeuvre.
fn manoeuvre(
    s: &mut Session<'_>,
    st: &mut Stream,
    req: &PathRequest,
    refusal: &crate::backend::devices::DeviceError,
) -> Result<(), Finish> {
    let Some(&target) = req.waypoints.first() else {
        return Err(Finish::end(TeachEnd::Unreachable, refusal.to_string()));
    };
    s.cell
        .robot
        .stop()
        .map_err(|e| fault("stopping for a re-configuration", e))?;
    store_bin(s, st, true)?;
    s.reconfigure(target, refusal, "the path ahead")?;
    st.track = PoseTrack::new();
    st.pending.clear();
    st.bin.clear();
    let samples = s.params.options.samples.max(1);
    let reading = s.read(samples, &target)?;
    let Some(point) = reading.point.filter(SeamPoint::is_finite) else {
        return Err(Finish::end(
            TeachEnd::SeamLost,
            format!(
                "seam lost after a re-configuration, {:.1} mm along the taught path",
                s.arc_mm()
            ),
        ));
    };
    let measured = target * point.as_location();
    let step = s
        .taught
        .last()
        .map_or(0.0, |t| super::predict::step_along(&t.location, &measured));
    let window = s.params.options.predict_window_mm.max(4.0);
    let stored = stored_location(&s.taught, &measured, true, window);
    // Through the wrist singularity the seam is taught stop and go, a
    // manoeuvre a waypoint; each must gain seam, or teaching would turn
    // the wrist to and fro on the spot.
    if step < 0.2 * BIN_MM
        && st
            .manoeuvre_at_mm
            .is_some_and(|at| s.arc_mm() <= at + BIN_MM)
    {
        return Err(Finish::end(
            TeachEnd::Unreachable,
            format!(
                "the path ahead {:.1} mm along the taught path: {refusal}, and re-configuring gains no seam",
                s.arc_mm()
            ),
        ));
    }
    s.store(stored.location, point, step)?;
    st.basis = Some(reading);
    st.last_seen = Some(target);
    st.seeing = true;
    st.last_waypoint = Some(target);
    st.queued_mm = s.arc_mm();
    st.manoeuvre_at_mm = Some(s.arc_mm());
    Ok(())
}

/// The share of the field of view a reading uses: the larger of |ys| and
/// |zs| over the view's half width and half depth. A lost reading counts
/// for nothing here (the seam's end is [`LOST_MM`]'s business).
#[must_use]
pub fn fov_share(point: &SeamPoint, fov_y_mm: f64, fov_z_mm: f64) -> f64 {
    (point.ys_mm.abs() / fov_y_mm).max(point.zs_mm.abs() / fov_z_mm)
}

/// Remember the share of the field of view `reading` used (fading).
fn note_fov_use(s: &Session<'_>, st: &mut Stream, reading: &SeamReading) {
    let Some(point) = reading.point.filter(SeamPoint::is_finite) else {
        return;
    };
    let (fov_y, fov_z) = st.fov_mm;
    if !(fov_y > 0.0 && fov_z > 0.0) {
        return;
    }
    let share = fov_share(&point, fov_y, fov_z);
    st.fov_use = (fov_use_now(s, st).max(share), s.arc_mm());
    st.fov_use_max = st.fov_use_max.max(share);
}

/// The share remembered, faded over the seam taught since.
fn fov_use_now(s: &Session<'_>, st: &Stream) -> f64 {
    let (share, at) = st.fov_use;
    share * (-(s.arc_mm() - at).max(0.0) / FOV_MEMORY_MM).exp()
}

/// A new [`SpeedLimit`] from `arc_mm` on: the stretch the last one held is
/// added to its count.
fn note_limit(st: &mut Stream, why: SpeedLimit, arc_mm: f64) {
    let (was, from) = st.limit;
    let held = (arc_mm - from).max(0.0);
    let b = &mut st.slowed;
    match was {
        SpeedLimit::Commanded => {}
        SpeedLimit::Curvature => b.curvature += held,
        SpeedLimit::Change => b.change += held,
        SpeedLimit::Start => b.start += held,
        SpeedLimit::FieldOfView => b.field_of_view += held,
    }
    st.limit = (why, arc_mm);
}

/// The label of the [`ProcedureEvent::Reading`] each paired reading is sent
/// as: every 200 Hz reading, its `tcp` the pose at the reading's controller
/// time (the GUI's live teach plot draws them; lost ones too).
pub const READING_LABEL: &str = "on the move";

/// Pair the readings whose time the reports now cover; send each (lossy,
/// for the live plot), bin and store them.
fn pair(s: &mut Session<'_>, st: &mut Stream) -> Result<(), Finish> {
    let clock = s.params.sensor_clock;
    let Some(last_t) = st.track.samples().last().map(|q| q.t_s) else {
        return Ok(());
    };
    let pending = std::mem::take(&mut st.pending);
    for r in pending {
        let Some(stamp) = r.stamp_s else {
            return Err(Finish::Fault(ProcedureError::Invalid(
                "the sensor does not stamp its readings: teaching on the move needs it".into(),
            )));
        };
        let t = clock.controller_time_s(stamp);
        if t > last_t {
            st.pending.push(r);
            continue;
        }
        let Ok(pose) = st.track.pose_at(t) else {
            // Before the first report: the motion had not begun.
            continue;
        };
        s.ctx.emit(ProcedureEvent::Reading {
            label: READING_LABEL.into(),
            tcp: pose,
            reading: r,
        });
        if let Some(point) = r.point.filter(SeamPoint::is_finite) {
            st.last_seen = Some(pose);
            st.seeing = true;
            st.basis = Some(r);
            st.bin.push((pose * point.as_location(), point));
            store_bin(s, st, false)?;
        } else {
            st.seeing = false;
            store_bin(s, st, true)?;
        }
    }
    Ok(())
}

/// Store the bin once it spans [`BIN_MM`] from the last stored location
/// (or at once when `flush`): its readings averaged, its position the mean
/// of the measured seam points.
fn store_bin(s: &mut Session<'_>, st: &mut Stream, flush: bool) -> Result<(), Finish> {
    let Some(last) = s.taught.last() else {
        return Ok(());
    };
    let Some((far, _)) = st.bin.last() else {
        return Ok(());
    };
    if !flush && far.distance_mm(&last.location) < BIN_MM {
        return Ok(());
    }
    let n = st.bin.len() as f64;
    let mean = st
        .bin
        .iter()
        .fold(nalgebra::Vector3::zeros(), |acc, (m, _)| acc + m.position())
        / n;
    let (mid, _) = st.bin[st.bin.len() / 2];
    let point = SeamPoint {
        xs_mm: st.bin.iter().map(|b| b.1.xs_mm).sum::<f64>() / n,
        ys_mm: st.bin.iter().map(|b| b.1.ys_mm).sum::<f64>() / n,
        zs_mm: st.bin.iter().map(|b| b.1.zs_mm).sum::<f64>() / n,
        rho_deg: st.bin.iter().map(|b| b.1.rho_deg).sum::<f64>() / n,
    };
    let measured = Location::from_parts(mean, *mid.rotation());
    let step = measured.distance_mm(&last.location);
    if step < 0.2 * BIN_MM {
        // Not along the seam (the robot went nowhere): keep collecting.
        return Ok(());
    }
    let window = s.params.options.predict_window_mm.max(4.0);
    let stored = stored_location(&s.taught, &measured, true, window);
    st.bin.clear();
    s.store(stored.location, point, step)
}

/// Has the seam been out of view for [`LOST_MM`] of travel?
fn lost(s: &Session<'_>, st: &Stream) -> Option<Finish> {
    if st.seeing {
        return None;
    }
    let seen = st.last_seen?;
    let now = st.track.samples().last()?.tcp;
    let travelled = now.distance_mm(&seen);
    (travelled > LOST_MM).then(|| {
        Finish::end(
            TeachEnd::SeamLost,
            format!(
                "seam lost for {travelled:.1} mm, {:.1} mm along the taught path",
                s.arc_mm()
            ),
        )
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The sine plate between its crests (|c‴| ≈ 1.8·10⁻³ /mm², `predict`
    /// tests) or the 1 m arc (≈ 0), with the sensor's 40 µm per location on
    /// the move.
    fn shape(change_per_mm2: f64) -> SeamShape {
        SeamShape {
            curvature_per_mm: 0.01,
            change_per_mm2,
            change_noise_per_mm2: 2e-4,
            noise_mm: 0.04,
        }
    }

    #[test]
    fn a_changing_curvature_shortens_the_lookahead_so_the_prediction_misses_less_than_a_mm() {
        let a = 1000.0;
        let (straight, why) = lookahead_on_the_move(100.0, &shape(0.0), 0.0, a, PIPELINE_S);
        assert_eq!(why, SpeedLimit::Commanded);
        assert!((straight - lookahead_mm(100.0, a, PIPELINE_S)).abs() < 1e-9);
        let bending = shape(1.8e-3);
        let (l, why) = lookahead_on_the_move(100.0, &bending, 0.0, a, PIPELINE_S);
        assert_eq!(why, SpeedLimit::Change);
        let v = speed_for_lookahead(100.0, l, a, PIPELINE_S);
        assert!(v < 90.0 && v > 50.0, "{v} mm/s, L = {l} mm");
        let (w, miss) = best_window(&bending, l, BIN_MM);
        assert!(
            (miss - MAX_DEVIATION_MM).abs() < 1e-6,
            "{miss} mm over {w} mm"
        );
        // The waypoints' window is shorter where the curvature changes than
        // where only the noise counts, and a straight seam's noisy |c‴|
        // (as much as its noise alone gives, √2·σ) does not shorten it —
        // though the speed is set for it as estimated.
        let bent = fit_window_mm(&bending, l);
        let straight = fit_window_mm(&shape(0.0), l);
        assert!(bent < straight, "{bent} mm against {straight} mm");
        let noisy = shape(2f64.sqrt() * 2e-4);
        assert!((fit_window_mm(&noisy, l) - straight).abs() < 1e-9);
        assert!(best_window(&noisy, l, BIN_MM).0 < straight);
        // Nothing known of the shape yet (the start): no limit from it.
        let (l, why) = lookahead_on_the_move(100.0, &SeamShape::default(), 0.0, a, PIPELINE_S);
        assert!(
            why == SpeedLimit::Commanded && (l - lookahead_mm(100.0, a, PIPELINE_S)).abs() < 1e-9
        );
    }

    #[test]
    fn readings_near_the_edge_of_the_view_lower_the_speed_and_the_middle_gives_it_back() {
        let a = 1000.0;
        let quiet = shape(0.0);
        let full = lookahead_mm(100.0, a, PIPELINE_S);
        let at = |share: f64| lookahead_on_the_move(100.0, &quiet, share, a, PIPELINE_S);
        let (l, why) = at(0.2);
        assert!(
            why == SpeedLimit::Commanded && (l - full).abs() < 1e-9,
            "{l}"
        );
        assert!((at(FOV_USE_SLOW).0 - full).abs() < 1e-9);
        let (half, why) = at(0.5 * (FOV_USE_SLOW + FOV_USE_FLOOR));
        assert_eq!(why, SpeedLimit::FieldOfView);
        let slowest = lookahead_mm(MIN_SPEED_MM_S, a, PIPELINE_S);
        assert!((half - 0.5 * (full + slowest)).abs() < 1e-9, "{half}");
        assert!((at(0.9).0 - slowest).abs() < 1e-9);
        let p = SeamPoint {
            xs_mm: 0.0,
            ys_mm: -4.0,
            zs_mm: 3.0,
            rho_deg: 0.0,
        };
        assert!((fov_share(&p, 8.0, 10.0) - 0.5).abs() < 1e-12);
    }
}
