//! Eq. 3 and its equivalents for xA and zA, with L0, L+, L− by the move and
//! the measure method, each against the simulator's true tool: one rotation
//! set on the noise-free cell gives its two components exactly.

mod support {
    pub mod scenarios;
    pub mod tcp;
}

use seampilot::backend::center::{CenterParams, center_on_seam};
use seampilot::backend::procedure::{Axis, RecordingContext};
use seampilot::backend::tcp::components::{LMethod, offset_in_tool};
use seampilot::backend::tcp::measure::{MeasureSettings, Motion, SetSpec, rotation_set};
use seampilot::geometry::Location;

use support::scenarios::NoisePreset;

const THETA: [f64; 3] = [18.0, 28.0, 35.0];

fn settings(xs_term: bool) -> MeasureSettings {
    MeasureSettings {
        alpha_deg: 50.0,
        samples: 1,
        xs_term,
        search_tol_mm: 0.01,
        search_max_steps: 8,
    }
}

/// Components from one set after centering, `lift_mm` above the plate.
fn measure(
    truth: [f64; 6],
    axis: Axis,
    method: LMethod,
    lift_mm: f64,
    xs_term: bool,
) -> ([Option<f64>; 3], [f64; 3]) {
    let assumed = [0.0, 0.0, 250.0, 0.0, 0.0, 0.0];
    let s = support::tcp::custom(
        NoisePreset::None,
        assumed,
        truth,
        [650.0, 0.0, -600.0, 0.0, 0.0, 0.0],
    );
    let (_sim, mut cell) = support::tcp::at_start(s);
    let mut ctx = RecordingContext::new(cell.stop.clone());
    let c = center_on_seam(&mut cell, &mut ctx, &CenterParams::default()).expect("centres");
    let base = c.location * Location::translation(0.0, 0.0, -lift_mm);
    let mut motion = Motion::start(&mut cell, 50.0).expect("state");
    let set = rotation_set(
        &mut cell,
        &mut ctx,
        &mut motion,
        &base,
        SetSpec {
            axis,
            method,
            theta_deg: THETA[axis.index()],
        },
        &settings(xs_term),
    )
    .unwrap_or_else(|e| panic!("{axis:?} {method:?}: {e}"));
    let v = offset_in_tool(&Location::from_array(assumed), &Location::from_array(truth));
    (set.v_mm, v)
}

fn check(got: [Option<f64>; 3], want: [f64; 3], expect: [bool; 3], what: &str) {
    for i in 0..3 {
        match got[i] {
            Some(g) => {
                assert!(expect[i], "{what}: component {i} should not be determined");
                assert!(
                    (g - want[i]).abs() < 1e-6,
                    "{what}: V{i} = {g} vs true {}",
                    want[i]
                );
            }
            None => assert!(!expect[i], "{what}: component {i} missing"),
        }
    }
}

#[test]
fn every_axis_and_method_matches_the_true_tool() {
    let truth = [1.3, -0.9, 251.7, 0.0, 0.0, 0.0];
    let cases = [
        (Axis::Y, [true, false, true]),
        (Axis::X, [false, true, true]),
        (Axis::Z, [true, true, false]),
    ];
    for (axis, expect) in cases {
        for method in [LMethod::Move, LMethod::Measure] {
            for lift in [0.0, 2.0] {
                let (got, want) = measure(truth, axis, method, lift, true);
                check(
                    got,
                    want,
                    expect,
                    &format!("{axis:?} {method:?} lift {lift}"),
                );
            }
        }
    }
}

#[test]
fn eq6_needs_the_xs_term_off_the_plate() {
    let truth = [1.3, -0.9, 251.7, 0.0, 0.0, 0.0];
    // On the plate (zs = 0 at every zA pose) the paper's eq. 6 is exact …
    let (got, want) = measure(truth, Axis::Z, LMethod::Measure, 0.0, false);
    check(got, want, [true, true, false], "eq. 6 on the plate");
    // … 2 mm above it the sheet meets the seam xs = zs / tan α ahead and
    // ys·cos θ alone is off by xs·sin θ: the component is visibly wrong.
    let (got, want) = measure(truth, Axis::Z, LMethod::Measure, 2.0, false);
    let vx = got[0].expect("Vx");
    assert!((vx - want[0]).abs() > 0.1, "Vx {vx} vs {}", want[0]);
}
