#![allow(clippy::float_cmp)] // the guard reports exactly the numbers it was given

//! The safety guard: every refusal is a typed error with its numbers, and
//! nothing moves when it refuses.

mod support {
    pub mod scenarios;
}

use seampilot::backend::devices::{DeviceError, MotionKind, MoveRequest, SeamReading};
use seampilot::backend::guard::SafetyError;
use seampilot::geometry::{KinematicsError, Location};
use seampilot::sim::{SimCell, TimeMode};

fn setup() -> (SimCell, seampilot::backend::Cell) {
    let sim = SimCell::new(support::scenarios::exact_paper(), TimeMode::Virtual);
    let mut cell = sim.cell();
    let start = Location::trans(600.0, 0.0, -190.0, 0.0, 0.0, 0.0) * Location::rx(180.0);
    cell.robot
        .move_to(&MoveRequest::operator(start, 100.0, MotionKind::Joint))
        .expect("start pose");
    (sim, cell)
}

fn refused(cell: &mut seampilot::backend::Cell, req: &MoveRequest) -> SafetyError {
    let before = cell.robot.state().expect("state").joints;
    let moves = cell.truth.as_ref().map(|t| t.true_flange());
    match cell.robot.move_to(req) {
        Err(DeviceError::Refused(e)) => {
            assert_eq!(
                cell.robot.state().expect("state").joints,
                before,
                "moved despite refusal"
            );
            assert_eq!(cell.truth.as_ref().map(|t| t.true_flange()), moves);
            e
        }
        other => panic!("expected a refusal, got {other:?}"),
    }
}

#[test]
fn refusals_carry_their_numbers() {
    let (sim, mut cell) = setup();
    let here = cell.robot.state().expect("state").tcp;

    let e = refused(
        &mut cell,
        &MoveRequest::linear(here.shift(0.0, 0.0, 1.0), 300.0),
    );
    assert_eq!(
        e,
        SafetyError::TooFast {
            requested_mm_s: 300.0,
            limit_mm_s: 250.0
        }
    );

    let e = refused(
        &mut cell,
        &MoveRequest::linear(here.shift(0.0, 0.0, 1.0), 0.0),
    );
    assert!(matches!(e, SafetyError::NoSpeed { .. }), "{e}");

    let e = refused(
        &mut cell,
        &MoveRequest::linear(here.shift(80.0, 0.0, 0.0), 100.0),
    );
    assert_eq!(
        e,
        SafetyError::StepTooLarge {
            step_mm: 80.0,
            limit_mm: 60.0
        }
    );
    // The operator may move that far; an automatic move may not.
    cell.robot
        .move_to(&MoveRequest::operator(
            here.shift(80.0, 0.0, 0.0),
            100.0,
            MotionKind::Linear,
        ))
        .expect("operator move");
    cell.robot
        .move_to(&MoveRequest::operator(here, 100.0, MotionKind::Linear))
        .expect("back");

    let e = refused(
        &mut cell,
        &MoveRequest::linear(here * Location::rx(50.0), 100.0),
    );
    assert!(
        matches!(e, SafetyError::RotationTooLarge { limit_deg, .. } if limit_deg == 45.0),
        "{e}"
    );

    let lost = SeamReading::lost(0.0);
    let e = refused(
        &mut cell,
        &MoveRequest::guided(here.shift(0.0, 0.0, 1.0), 50.0, lost),
    );
    assert_eq!(e, SafetyError::InvalidReading);

    let e = refused(
        &mut cell,
        &MoveRequest::operator(
            Location::trans(650.0, 0.0, -800.0, 0.0, 180.0, 0.0),
            100.0,
            MotionKind::Joint,
        ),
    );
    assert!(
        matches!(e, SafetyError::OutsideWorkspace { axis: "z", min_mm, .. } if min_mm == -700.0),
        "{e}"
    );

    let far = Location::trans(950.0, 0.0, 300.0, 0.0, 180.0, 0.0);
    let e = refused(
        &mut cell,
        &MoveRequest::operator(far, 100.0, MotionKind::Joint),
    );
    match e {
        SafetyError::PathUnreachable {
            reason: KinematicsError::OutOfReach { by_mm, .. },
            ..
        } => assert!(by_mm > 0.0),
        other => panic!("{other}"),
    }

    let nan = Location::translation(f64::NAN, 0.0, 0.0);
    assert_eq!(
        refused(
            &mut cell,
            &MoveRequest::operator(nan, 100.0, MotionKind::Joint)
        ),
        SafetyError::NonFinite
    );

    sim.set_enabled(false);
    let e = refused(
        &mut cell,
        &MoveRequest::linear(here.shift(0.0, 0.0, 1.0), 50.0),
    );
    assert_eq!(
        e,
        SafetyError::NotEnabled {
            estop: false,
            fault: None
        }
    );
    sim.set_enabled(true);
    sim.set_estop(true);
    let e = refused(
        &mut cell,
        &MoveRequest::linear(here.shift(0.0, 0.0, 1.0), 50.0),
    );
    assert!(
        matches!(e, SafetyError::NotEnabled { estop: true, .. }),
        "{e}"
    );
}

#[test]
fn a_straight_line_through_an_unreachable_region_is_refused_before_it_starts() {
    let (_sim, mut cell) = setup();
    // Both ends are reachable; the straight line between them passes 100 mm
    // from the robot's base axis, where the tool cannot point down (joint limits).
    let a = Location::trans(100.0, -450.0, -550.0, 0.0, 0.0, 0.0) * Location::rx(180.0);
    let b = Location::trans(100.0, 450.0, -550.0, 0.0, 0.0, 0.0) * Location::rx(180.0);
    cell.robot
        .move_to(&MoveRequest::operator(a, 100.0, MotionKind::Joint))
        .expect("a");
    assert!(
        cell.robot
            .check_move(&MoveRequest::operator(b, 100.0, MotionKind::Joint))
            .is_ok()
    );
    let e = refused(
        &mut cell,
        &MoveRequest::operator(b, 100.0, MotionKind::Linear),
    );
    assert!(
        matches!(e, SafetyError::PathUnreachable { at_percent, .. } | SafetyError::ConfigurationChange { at_percent, .. } if at_percent > 0.0 && at_percent < 100.0),
        "{e}"
    );
}
