//! The ISO 11146 caustic fit against the simulator's beam: d0, the Rayleigh
//! length and M² come back exactly without noise, upright and tilted, for
//! the shipped beam and another one.

mod support {
    pub mod focus;
    pub mod scenarios;
}

use seampilot::backend::focus::{FocusMethod, FocusParams, calibrate_focus};
use seampilot::backend::procedure::{ProcedureEvent, RecordingContext};
use seampilot::sim::Scenario;

use support::scenarios::NoisePreset;

fn beam_of(s: Scenario, method: FocusMethod) -> (f64, f64, f64, Vec<ProcedureEvent>) {
    let laser = s.laser;
    let (_sim, mut cell) = support::focus::at_start(s);
    let mut ctx = RecordingContext::new(cell.stop.clone());
    let p = FocusParams {
        method,
        robot_um: 0.0,
        diameter_pct: 0.0,
        centroid_um: 0.0,
        eps_stop_um: 0.2,
        noise_floor_sigmas: 0.0,
        ..FocusParams::default()
    };
    let r = calibrate_focus(&mut cell, &mut ctx, &p).unwrap_or_else(|e| panic!("{e}"));
    // Every caustic, tilted ones included, gives the same beam.
    for c in &r.caustics {
        assert!(
            (c.fit.d0_um - laser.focus_diameter_um).abs() < 1e-3,
            "{}: d0 {}",
            c.orientation,
            c.fit.d0_um
        );
        assert!(
            (c.fit.rayleigh_mm / laser.rayleigh_mm() - 1.0).abs() < 1e-6,
            "{}: zR {} vs {}",
            c.orientation,
            c.fit.rayleigh_mm,
            laser.rayleigh_mm()
        );
        assert!(
            (c.fit.m2 / laser.m2 - 1.0).abs() < 1e-6,
            "{}: M² {}",
            c.orientation,
            c.fit.m2
        );
        assert!(
            c.fit.planes >= 10 && c.fit.within_rayleigh >= 5,
            "{:?}",
            c.fit
        );
    }
    (
        r.caustic.d0_um,
        r.caustic.rayleigh_mm,
        r.caustic.m2,
        ctx.events,
    )
}

#[test]
fn the_shipped_beam() {
    let s = support::focus::paper(NoisePreset::None, support::focus::SHIPPED);
    let (d0, zr, m2, events) = beam_of(s, FocusMethod::Best);
    assert!(
        (d0 - 300.0).abs() < 1e-3 && (m2 - 25.0).abs() < 1e-5,
        "{d0} {m2}"
    );
    // zR = π w0² / (M² λ) with w0 = 150 µm, λ = 1064 nm.
    let want = std::f64::consts::PI * 0.15f64.powi(2) / (25.0 * 1.064e-3);
    assert!((zr - want).abs() < 1e-6, "{zr} vs {want}");
    // The events carry every plane and fit for the GUI.
    let planes = events
        .iter()
        .filter(|e| matches!(e, ProcedureEvent::Caustic { .. }))
        .count();
    let fits = events
        .iter()
        .filter(|e| matches!(e, ProcedureEvent::CausticFit { .. }))
        .count();
    assert!(
        planes >= 7 * 17 && fits == 7,
        "{planes} planes, {fits} fits"
    );
}

#[test]
fn another_beam() {
    // Another beam: M² 12, a 220 µm waist (the `[laser]` keys, typed).
    let mut s = support::scenarios::paper(NoisePreset::None);
    s.laser.m2 = 12.0;
    s.laser.focus_diameter_um = 220.0;
    assert!((s.laser.m2 - 12.0).abs() < 1e-12);
    let (d0, _, m2, _) = beam_of(s, FocusMethod::Paper);
    assert!(
        (d0 - 220.0).abs() < 1e-3 && (m2 - 12.0).abs() < 1e-5,
        "{d0} {m2}"
    );
}
