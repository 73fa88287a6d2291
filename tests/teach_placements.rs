//! Teaching at placements nobody chose (issue 23): the seam of a shipped
//! teach scenario put anywhere in the arm's reach, and taught with the best
//! method and on the move. A teach must never fail part way — it ends where
//! the seam does, or honestly at the edge of reach, where the simulator's
//! truth says no configuration of the arm reaches the next few millimetres
//! of the seam.
//!
//! - The helix cell of the issue (seed 5226, noise off, the workpiece at
//!   `trans(-347.451, -352.333, -603.372, 12.865, 5.689, 4.103)`), where the
//!   best method asked for an "automatic step of 904 mm" and the move method
//!   stopped on joint jumps.
//! - Seeded random placements of the helix, sine and arc seams over the whole
//!   volume: 350…850 mm from the base at any azimuth, z −700…−100 mm, any
//!   yaw, pitch and roll ±8°.

mod support {
    pub mod scenarios;
}

use rand::{Rng, SeedableRng};

use seampilot::backend::motion::{MIN_MARGIN_DEG, best_solution, operator_move};
use seampilot::backend::procedure::{ProcedureEvent, RecordingContext};
use seampilot::backend::teach::{TeachEnd, TeachMethod, TeachParams, TeachReport, teach};
use seampilot::backend::{Cell, ToolKind};
use seampilot::geometry::{Location, Margin};
use seampilot::sim::workpiece::SeamShape;
use seampilot::sim::{NoisePreset, Scenario, SimCell, TimeMode};

use support::scenarios::shipped;

/// How a teach at one placement ended.
#[derive(Debug, Clone, PartialEq)]
enum Outcome {
    /// It taught the seam to its end.
    Ok,
    /// The operator cannot put the sensor at the seam's start at all.
    NoStart(String),
    /// It stopped where no configuration reaches the seam (the truth says).
    Edge(String),
    /// It stopped part way: what must not happen.
    Failed(String),
}

/// `name`'s seam (the scenario's only workpiece) at `frame`, noise off.
fn placed(name: &str, frame: Location, seed: u64) -> Scenario {
    placed_with(name, frame, seed, NoisePreset::None)
}

/// `name`'s seam at `frame` with `noise`.
fn placed_with(name: &str, frame: Location, seed: u64, noise: NoisePreset) -> Scenario {
    let mut sc = shipped(name, noise);
    sc.seed = seed;
    let k = sc.start.teach_workpiece.unwrap_or_else(|| {
        sc.workpieces
            .iter()
            .position(|w| !matches!(w.shape, SeamShape::CalibrationPlates { .. }))
            .expect("a seam to teach")
    });
    let mut w = sc.workpieces[k].clone();
    w.frame = frame;
    sc.workpieces = vec![w];
    sc.start = seampilot::sim::scenario::StartPoses::default();
    sc
}

/// The issue's helix cell.
fn issue_helix() -> Scenario {
    placed(
        "helix.toml",
        Location::trans(-347.451, -352.333, -603.372, 12.865, 5.689, 4.103),
        5226,
    )
}

/// The simulated cell with the sensor at the seam's start, put there as an
/// operator would (`motion::operator_move`), the sensor tool as assumed.
fn at_start(sc: Scenario) -> Result<(SimCell, Cell), String> {
    let sim = SimCell::new(sc, TimeMode::Virtual);
    let mut cell = sim.cell();
    let start = cell.layout.teach_start.ok_or("no teach start")?;
    cell.use_tool(ToolKind::Sensor).map_err(|e| e.to_string())?;
    let req = operator_move(
        &mut cell,
        start,
        100.0,
        seampilot::backend::devices::MotionKind::Joint,
    );
    cell.robot.move_to(&req).map_err(|e| e.to_string())?;
    Ok((sim, cell))
}

fn params(method: TeachMethod, sim: &SimCell) -> TeachParams {
    match method {
        TeachMethod::Move => TeachParams {
            sensor_clock: sim.world().timing.sensor_clock(),
            ..TeachParams::on_the_move(50.0, 1.0)
        },
        m => TeachParams {
            method: m,
            ..TeachParams::best(2.0)
        },
    }
}

/// How far the sensor's orientation strayed from the truth's seam frame
/// (`sim::seam_frame` at the nearest true seam point: xs along the
/// tangent, zs into the surface) over a teach (deg).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
struct Drift {
    /// The largest angle of the TCP at a valid reading (at a stop, or on
    /// the move at the reading's time): the poses the robot was sent to.
    tcp_deg: f64,
    /// The largest angle of a stored location.
    stored_deg: f64,
}

/// The angle of `loc` from the truth's seam frame at the seam point nearest
/// to it (deg).
fn off_truth_deg(cell: &Cell, loc: &Location) -> Option<f64> {
    let near = cell.truth.as_deref()?.nearest_seam(&loc.position())?;
    let frame = seampilot::sim::seam_frame(&near.point, &near.tangent, &near.normal);
    Some(Location::from_parts(loc.position(), *frame.rotation()).angle_to_deg(loc))
}

/// The [`Drift`] of a teach from its events and report.
fn drift(cell: &Cell, ctx: &RecordingContext, r: &TeachReport) -> Drift {
    let tcp_deg = ctx
        .events
        .iter()
        .filter_map(|e| match e {
            ProcedureEvent::Reading { tcp, reading, .. } if reading.is_valid() => {
                off_truth_deg(cell, tcp)
            }
            _ => None,
        })
        .fold(0.0, f64::max);
    let stored_deg = r
        .raw
        .iter()
        .filter_map(|t| off_truth_deg(cell, &t.location))
        .fold(0.0, f64::max);
    Drift {
        tcp_deg,
        stored_deg,
    }
}

/// Teach at the placement with `method` and judge the end with the truth.
fn run(sc: Scenario, method: TeachMethod) -> (Outcome, Option<TeachReport>) {
    let (o, r, _) = run_measured(sc, method);
    (o, r)
}

/// [`run`], and the teach's [`Drift`].
fn run_measured(sc: Scenario, method: TeachMethod) -> (Outcome, Option<TeachReport>, Drift) {
    let seam_mm = sc.workpieces[0].seam_length_mm();
    let (sim, mut cell) = match at_start(sc) {
        Ok(c) => c,
        Err(e) => return (Outcome::NoStart(e), None, Drift::default()),
    };
    let p = params(method, &sim);
    let mut ctx = RecordingContext::new(cell.stop.clone());
    let r = match teach(&mut cell, &mut ctx, &p) {
        Ok(r) => r,
        Err(e) => {
            return (
                Outcome::Failed(format!("error: {e}")),
                None,
                Drift::default(),
            );
        }
    };
    let d = drift(&cell, &ctx, &r);
    // The start is 2 mm into the seam; the end stops 0.25 mm before its end.
    let whole = r.length_mm + 6.0 >= seam_mm;
    let outcome = match r.ended {
        TeachEnd::SeamLost | TeachEnd::LengthLimit if whole => Outcome::Ok,
        TeachEnd::Unreachable if beyond_reach(&sim, &r) => Outcome::Edge(format!(
            "{:.1} of {seam_mm:.1} mm: {}",
            r.length_mm, r.end_message
        )),
        other => Outcome::Failed(format!(
            "{other:?} after {:.1} of {seam_mm:.1} mm: {}",
            r.length_mm, r.end_message
        )),
    };
    (outcome, Some(r), d)
}

/// Does the true seam just past the last taught location lie where no
/// configuration reaches it with the planner's least margin?
fn beyond_reach(sim: &SimCell, r: &TeachReport) -> bool {
    let sc = sim.scenario();
    let w = &sc.workpieces[0];
    let Some(last) = r.raw.last() else {
        return false;
    };
    let Some(u_last) = w.nearest_u(&last.location.position()) else {
        return false;
    };
    let (u0, u1) = w.u_range();
    let per_mm = (u1 - u0) / w.seam_length_mm().max(1e-9);
    let model = &sc.robot.model;
    let tool_inv = sc.sensor_tool.assumed.inverse();
    // The move method queues its path up to a look-ahead and a waypoint
    // (about 6.3 mm at 50 mm/s) past the last stored location.
    [1.0, 2.0, 4.0, 6.0, 8.0].iter().any(|d| {
        let u = (u_last + d * per_mm).min(u1);
        let c = w.eval_world(u);
        let frame = seampilot::sim::seam_frame(&c.p, &c.t, &c.n);
        best_solution(
            model,
            &(frame * tool_inv),
            &[0.0, -90.0, 90.0, 0.0, 0.0, 0.0],
        )
        .is_none_or(|q| Margin::of(model, &q).score_deg() < MIN_MARGIN_DEG)
    })
}

/// A placement drawn over the whole volume: 350…850 mm from the base at any
/// azimuth, z −700…−100 mm, any yaw, pitch and roll ±8°.
fn random_frame(rng: &mut rand_chacha::ChaCha8Rng) -> Location {
    let r = 350.0 + 500.0 * rng.random::<f64>();
    let azimuth = std::f64::consts::TAU * rng.random::<f64>();
    let z = -700.0 + 600.0 * rng.random::<f64>();
    let yaw = 360.0 * rng.random::<f64>() - 180.0;
    let pitch = 16.0 * rng.random::<f64>() - 8.0;
    let roll = 16.0 * rng.random::<f64>() - 8.0;
    Location::trans(r * azimuth.cos(), r * azimuth.sin(), z, yaw, pitch, roll)
}

/// Print what every method does at `n` random placements of each seam
/// (`cargo test --release --test teach_placements survey -- --ignored
/// --nocapture`; `SURVEY_NOISE=paper` for the paper's noise): the
/// measurement behind the tests' numbers.
#[test]
#[ignore = "a survey: prints counts, run by hand"]
fn survey() {
    let n: usize = std::env::var("SURVEY_N")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(20);
    let seed: u64 = std::env::var("SURVEY_SEED")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(1);
    let noise = match std::env::var("SURVEY_NOISE").as_deref() {
        Ok("paper") => NoisePreset::Paper,
        _ => NoisePreset::None,
    };
    for name in ["helix.toml", "sine.toml", "arc.toml"] {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let mut counts = [[0usize; 4]; 2];
        let mut drifts = [0.0_f64; 2];
        for i in 0..n {
            let frame = random_frame(&mut rng);
            for (k, method) in [TeachMethod::Best, TeachMethod::Move]
                .into_iter()
                .enumerate()
            {
                let sc = placed_with(name, frame, seed * 1000 + i as u64, noise);
                let (o, _, d) = run_measured(sc, method);
                drifts[k] = drifts[k].max(d.tcp_deg);
                if std::env::var("SURVEY_DRIFT").is_ok() {
                    println!(
                        "{name} #{i} {method:?}: sensor {:.2}°, stored {:.2}° from the truth's seam frame",
                        d.tcp_deg, d.stored_deg
                    );
                }
                let slot = match &o {
                    Outcome::Ok => 0,
                    Outcome::NoStart(_) => 1,
                    Outcome::Edge(_) => 2,
                    Outcome::Failed(_) => 3,
                };
                counts[k][slot] += 1;
                if slot == 3 || (slot == 1 && i < 3) {
                    println!("{name} #{i} {method:?} at {frame}: {o:?}");
                }
            }
        }
        println!(
            "{name} ({noise:?}): best [ok, no start, edge, failed] = {:?}, move = {:?}; the sensor at most {:.2}° (best), {:.2}° (move) from the truth's seam frame",
            counts[0], counts[1], drifts[0], drifts[1]
        );
    }
}

#[test]
fn the_issue_helix_cell_is_taught_to_its_end_by_the_best_method_and_on_the_move() {
    for method in [TeachMethod::Best, TeachMethod::Move] {
        let (o, r) = run(issue_helix(), method);
        let r = r.expect("a report");
        // The seam passes the wrist singularity 18–20 mm in: the best method
        // turns the wrist there (it swung the arm round the base, was
        // refused half way and asked for an automatic step of 904 mm); on
        // the move, the path re-configures instead of ending on the jump.
        assert_eq!(
            o,
            Outcome::Ok,
            "{method:?}: {:.1} mm, {}",
            r.length_mm,
            r.end_message
        );
        let a = r.accuracy.expect("truth");
        // The sensor tool as assumed: its 1.5 mm from the true one, no more.
        assert!(a.max_um < 1600.0, "{method:?}: {a:?}");
    }
}

/// `n` placements of `name`'s seam drawn with `seed`, each taught by the
/// best method and on the move: none may fail part way.
fn placements_never_fail(name: &str, n: usize, seed: u64) -> usize {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let mut ok = 0;
    for i in 0..n {
        let frame = random_frame(&mut rng);
        for method in [TeachMethod::Best, TeachMethod::Move] {
            let (o, _) = run(placed(name, frame, seed * 1000 + i as u64), method);
            assert!(
                !matches!(o, Outcome::Failed(_)),
                "{name} #{i} at {frame}, {method:?}: {o:?}"
            );
            ok += usize::from(o == Outcome::Ok);
        }
    }
    ok
}

#[test]
fn random_helix_placements_end_where_the_seam_or_the_reach_does() {
    assert!(placements_never_fail("helix.toml", 6, 1) >= 4);
}

#[test]
fn random_sine_placements_end_where_the_seam_or_the_reach_does() {
    assert!(placements_never_fail("sine.toml", 6, 1) >= 4);
}

#[test]
fn random_arc_placements_end_where_the_seam_or_the_reach_does() {
    // The 1 m arc leaves the reach at most placements: an honest end there
    // (the truth says so), never a failure.
    placements_never_fail("arc.toml", 3, 1);
}
