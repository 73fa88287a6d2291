//! `workspace-sweep --volume full`: the whole reach with the whole cell in
//! place, tested where it can go wrong without running the procedures many
//! times (seeded, small):
//!
//! - the volume's draws keep their bounds (radius, height, tilt), and the
//!   parts of one draw do not overlap (by the simulator's own footprints) and
//!   pass the scenario's placement checks;
//! - a failure's kept scenario file loads back to the very scenario the run
//!   used — seed and noise included — and the printed command names it;
//! - a refusal after the robot moved is a failure part way, not a refusal up
//!   front (the simulated controller counts the motion);
//! - the sweep is a library function with a config;
//! - a teach and its replay run on the tool and clock the placement's own
//!   calibrations measured, and a kept teach failure carries them as a tool
//!   file its command gives.

mod support {
    pub mod scenarios;
}

use nalgebra::Vector3;

use seampilot::backend::ToolKind;
use seampilot::backend::devices::{MotionKind, MoveRequest};
use seampilot::backend::motion::{PostureError, PreflightError};
use seampilot::backend::procedure::ProcedureError;
use seampilot::cli::sweep::volume::{
    ANALYZER_HALF_SIZE_MM, FULL_VOLUME, MIN_CENTRE_DISTANCE_MM, draw_cell, placed_cell,
};
use seampilot::cli::sweep::{
    Calibrated, Job, NoiseChoice, Outcome, Placements, SweepConfig, as_written, classify,
    keep_failure, sweep,
};
use seampilot::geometry::{KinematicsError, Location};
use seampilot::sim::Scenario;
use seampilot::sim::monte_carlo::{ProcedureMotion, SimRunError, counted_on_sim};
use seampilot::sim::workpiece::Workpiece;

use support::scenarios::{NoisePreset, paper};

/// Does the world point `p`, seen from above, lie on `w`'s plate?
fn over(w: &Workpiece, p: &Vector3<f64>) -> bool {
    let inv = w.frame.inverse();
    let l = inv.transform_point(p);
    let d = inv.transform_vector(&Vector3::z());
    let q = l - d * (l.z / d.z);
    w.height_above_surface(&q).is_some()
}

/// Points of `w`'s plate (world), every 10 mm of its frame's x and y.
fn plate_points(w: &Workpiece) -> Vec<Vector3<f64>> {
    let mut out = Vec::new();
    for i in -100..=100 {
        for j in -100..=100 {
            let l = Vector3::new(f64::from(i) * 10.0, f64::from(j) * 10.0, 0.0);
            if w.height_above_surface(&l).is_some() {
                out.push(w.frame.transform_point(&l));
            }
        }
    }
    out
}

#[test]
fn the_draws_keep_their_bounds_and_the_parts_do_not_overlap() {
    let base = paper(NoisePreset::Paper);
    let draws = draw_cell(&base, &FULL_VOLUME, 12, 5).expect("the cell fits the volume");
    assert_eq!(draws.len(), 12);
    let max_tilt = (8f64.to_radians().cos().powi(2)).acos().to_degrees() + 1e-9;
    for d in &draws {
        let parts = [d.plates, d.analyzer, d.seam];
        for p in &parts {
            let r = p.radius_mm();
            assert!((350.0..=850.0).contains(&r), "radius {r}");
            assert!((-700.0..=-100.0).contains(&p.centre_mm[2]), "{p:?}");
            assert!(p.pitch_deg.abs() <= 8.0 && p.roll_deg.abs() <= 8.0, "{p:?}");
            assert!((-180.0..=180.0).contains(&p.yaw_deg), "{p:?}");
            let tilt = p.location().z_axis().angle(&Vector3::z()).to_degrees();
            assert!(tilt <= max_tilt, "tilt {tilt}");
        }
        for i in 0..3 {
            for j in 0..i {
                let c = |p: &seampilot::cli::sweep::PartPose| Vector3::from(p.centre_mm);
                assert!((c(&parts[i]) - c(&parts[j])).norm() >= MIN_CENTRE_DISTANCE_MM);
            }
        }
        let placed = placed_cell(&base, d).expect("placed");
        // Each part's centre is where the draw put it.
        let analyzer = placed.analyzer.expect("analyzer").frame;
        assert!((analyzer.position() - Vector3::from(d.analyzer.centre_mm)).norm() < 1e-9);
        let plates = &placed.workpieces[0];
        assert!(
            (plates.eval_world(0.0).p - Vector3::from(d.plates.centre_mm)).norm() < 1e-6,
            "the plates' seam is centred on the draw"
        );
        // The simulator's footprints, seen from above, do not overlap.
        let [a, b] = [&placed.workpieces[0], &placed.workpieces[1]];
        assert!(plate_points(a).iter().all(|p| !over(b, p)), "{d:?}");
        assert!(plate_points(b).iter().all(|p| !over(a, p)), "{d:?}");
        let housing = |p: &Vector3<f64>| {
            let l = analyzer.inverse_transform_point(p);
            l.x.abs() <= ANALYZER_HALF_SIZE_MM && l.y.abs() <= ANALYZER_HALF_SIZE_MM
        };
        for w in [a, b] {
            assert!(!over(w, &analyzer.position()), "{d:?}");
            assert!(plate_points(w).iter().all(|p| !housing(p)), "{d:?}");
        }
        // The scenario's own checks accept it (reading its text checks them).
        let (sc, _) = as_written(&placed).expect("a valid scenario");
        assert_eq!(sc.seed, d.seed);
        assert_eq!(sc.workpieces.len(), 2);
        assert_eq!(sc.start.teach_workpiece, Some(1));
        // Every procedure finds its own part.
        let l = seampilot::sim::layout_of(&sc);
        let cal = l.calibration_start.expect("calibration start");
        assert!((cal.position() - Vector3::from(d.plates.centre_mm)).norm() < 1e-6);
        let focus = l.focus_start.expect("focus start");
        assert!((focus.position() - Vector3::from(d.analyzer.centre_mm)).norm() < 1e-6);
        let teach = l.teach_start.expect("teach start");
        assert!(b.nearest_u(&teach.position()).is_some());
        assert!(
            b.eval_world(b.nearest_u(&teach.position()).expect("u"))
                .p
                .metric_distance(&teach.position())
                < 1e-3
        );
    }
    // Seeded: the same draws again, and a longer sweep begins with them.
    let again = draw_cell(&base, &FULL_VOLUME, 14, 5).expect("again");
    assert_eq!(&again[..12], &draws[..]);
}

#[test]
fn a_kept_failure_scenario_loads_back_to_the_scenario_the_run_used() {
    let base = paper(NoisePreset::Paper);
    let d = draw_cell(&base, &FULL_VOLUME, 3, 17).expect("draws")[2];
    let placed = placed_cell(&base, &d).expect("placed");
    let (used, text) = as_written(&placed).expect("written");
    let dir = tempfile::tempdir().expect("tempdir");
    let job = Job::parse("tcp", "paper").expect("job")[0];
    let commands = keep_failure(dir.path(), "seed17-run002", job, &text, None, None).expect("kept");
    let file = dir.path().join("seed17-run002.toml");
    assert!(
        commands[0].contains(&format!("--scenario {}", file.display())),
        "{commands:?}"
    );
    assert!(
        commands[0].starts_with("seampilot calibrate-tcp"),
        "{commands:?}"
    );
    let back = Scenario::from_file(&file).expect("the kept file loads");
    let contents = |s: &Scenario| {
        let mut s = s.clone();
        s.source = String::new();
        format!("{s:?}")
    };
    assert_eq!(contents(&back), contents(&used));
    assert_eq!(back.seed, d.seed);
    assert_eq!(back.noise, base.noise);
    assert_eq!(back.timing, base.timing);
    // The text is the placed scenario, to the precision of a frame.
    for (w, p) in back.workpieces.iter().zip(&placed.workpieces) {
        assert!(w.frame.approx_eq(&p.frame, 1e-9, 1e-12));
        assert_eq!(w.shape, p.shape);
    }
    let a = (back.analyzer.expect("a"), placed.analyzer.expect("a"));
    assert!(a.0.frame.approx_eq(&a.1.frame, 1e-9, 1e-12));
    assert!(
        back.sensor_tool
            .truth
            .approx_eq(&base.sensor_tool.truth, 1e-9, 1e-12)
    );
}

fn refusal() -> ProcedureError {
    ProcedureError::NotPossibleHere(Box::new(PreflightError {
        what: "the test's pose set".into(),
        reason: PostureError::Unreachable {
            index: 1,
            reason: KinematicsError::NonFinite,
        },
        way_out: None,
    }))
}

#[test]
fn a_refusal_after_the_robot_moved_is_a_failure_part_way() {
    let e = SimRunError::Procedure(refusal());
    let still = ProcedureMotion::default();
    assert!(matches!(
        classify(&e, still),
        Outcome::Refused {
            at_start: false,
            ..
        }
    ));
    let moved = ProcedureMotion {
        moves: 2,
        joints_changed: true,
    };
    assert!(matches!(classify(&e, moved), Outcome::Failed(_)));
    // A move halted part way completes no move but moved the arm.
    let halted = ProcedureMotion {
        moves: 0,
        joints_changed: true,
    };
    assert!(matches!(classify(&e, halted), Outcome::Failed(_)));

    // The motion is the simulated controller's count: a procedure that moves
    // 5 mm and then refuses is failed part way; one that refuses first, not.
    let sc = paper(NoisePreset::None);
    for step_mm in [0.0, 5.0] {
        let (result, motion) = counted_on_sim(
            sc.clone(),
            ToolKind::Sensor,
            |l| l.calibration_start,
            "calibration start pose",
            |cell, _ctx| {
                if step_mm > 0.0 {
                    let here = cell.robot.state().expect("state").tcp;
                    let req = MoveRequest::operator(
                        here * Location::translation(0.0, 0.0, -step_mm),
                        20.0,
                        MotionKind::Linear,
                    );
                    cell.robot.move_to(&req).expect("a short move");
                }
                Err::<(), _>(refusal())
            },
        );
        let e = result.expect_err("refused");
        let outcome = classify(&e, motion);
        if step_mm > 0.0 {
            assert_eq!(motion.moves, 1);
            assert!(matches!(outcome, Outcome::Failed(_)), "{outcome:?}");
        } else {
            assert_eq!(motion, ProcedureMotion::default());
            assert!(
                matches!(
                    outcome,
                    Outcome::Refused {
                        at_start: false,
                        ..
                    }
                ),
                "{outcome:?}"
            );
        }
    }
}

#[test]
fn the_sweep_is_a_library_function_with_a_config() {
    let dir = tempfile::tempdir().expect("tempdir");
    let cfg = SweepConfig {
        placements: Placements::Full(1),
        jobs: Job::parse("timing", "best").expect("job"),
        noise: NoiseChoice::Paper,
        seed: 3,
        only: None,
        keep: Some(dir.path().to_path_buf()),
        progress: false,
    };
    let r = sweep(&paper(NoisePreset::None), &cfg).expect("swept");
    assert_eq!(r.volume, "full");
    let s = &r.sweeps[0];
    assert_eq!((s.procedure.as_str(), s.placements), ("timing", 1));
    assert_eq!(s.ok + s.refused + s.failed + s.edge_of_reach + s.no_path, 1);
    // A failure keeps its file; anything else writes nothing.
    let kept = std::fs::read_dir(dir.path()).expect("dir").count();
    assert_eq!(kept > 0, s.failed + s.verdict_failed > 0);
}

/// Seed 1's placement 2 of the whole reach: taught on the move with the
/// nominal sensor tool (0.8, −0.5, 1.2 mm off) and an unmeasured clock
/// (7.3 ms), its replay on the move failed the verdict (RMS ys 156 µm);
/// 467 of 468 placements did.
#[test]
fn a_replay_on_the_move_runs_on_the_placements_own_calibrations_and_passes() {
    let cfg = SweepConfig {
        placements: Placements::Full(3),
        jobs: Job::parse("replay", "move").expect("job"),
        noise: NoiseChoice::Paper,
        seed: 1,
        only: Some(2),
        keep: None,
        progress: false,
    };
    let r = sweep(&paper(NoisePreset::None), &cfg).expect("swept");
    let s = &r.sweeps[0];
    assert_eq!((s.ok, s.failed), (1, 0), "{:?}", s.results[0]);
    assert_eq!(s.results[0].verdict_pass, Some(true), "{:?}", s.results[0]);
}

/// Seed 1's placements 57 and 254 of the whole reach: the paper TCP
/// calibration's first centring turned the pose 2° about xs and left the
/// +16° tilt about xA 4.4 mm out of reach (57); the centring's straight
/// correction crossed the wrist singularity (254). Both failed part way.
#[test]
fn the_paper_tcp_calibration_completes_where_its_centring_turned_or_crossed_the_wrist() {
    for k in [57, 254] {
        let cfg = SweepConfig {
            placements: Placements::Full(500),
            jobs: Job::parse("tcp", "paper").expect("job"),
            noise: NoiseChoice::Paper,
            seed: 1,
            only: Some(k),
            keep: None,
            progress: false,
        };
        let r = sweep(&paper(NoisePreset::None), &cfg).expect("swept");
        let s = &r.sweeps[0];
        assert_eq!(
            (s.ok, s.failed),
            (1, 0),
            "placement {k}: {:?}",
            s.results[0]
        );
    }
}

#[test]
fn a_kept_teach_failure_gives_the_calibrated_tool_and_clock_to_its_command() {
    let base = paper(NoisePreset::Paper);
    let d = draw_cell(&base, &FULL_VOLUME, 1, 5).expect("draws")[0];
    let (_, text) = as_written(&placed_cell(&base, &d).expect("placed")).expect("written");
    let tool = Location::trans(0.4, -0.3, 250.9, 0.0, 0.0, 0.0);
    let clock = seampilot::model::timing::SensorClock {
        offset_ms: 7.25,
        drift_ppm: 28.0,
        epoch_s: 12.5,
    };
    let cal = Calibrated {
        sensor_tool: Some(tool),
        clock: Some(clock),
    };
    let file = cal.tool_file(&base).expect("a tool file");
    let dir = tempfile::tempdir().expect("tempdir");
    let job = Job::parse("teach", "move").expect("job")[0];
    let commands =
        keep_failure(dir.path(), "seed5-run000", job, &text, None, Some(&file)).expect("kept");
    let kept = dir.path().join("seed5-run000-sensor.tool.json");
    assert!(
        commands[0].contains(&format!("--sensor-tool {}", kept.display())),
        "{commands:?}"
    );
    let back = seampilot::files::tool::ToolFile::load(&kept).expect("loads");
    assert!(back.location().approx_eq(&tool, 1e-12, 1e-12));
    assert_eq!(back.timing.expect("a clock").clock(), clock);
    // Nothing calibrated: no file, and the command has no --sensor-tool.
    assert!(Calibrated::default().tool_file(&base).is_none());
}
