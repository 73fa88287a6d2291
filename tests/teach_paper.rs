//! The paper's tracking algorithm (§4): its 7 steps against their
//! definition, and — on exact geometry — against what the geometry predicts:
//! exact on a straight seam; on the sine plate and the helix every location
//! on the seam, the chord from loc1 to loc3 lagging the tangent by κΔ/2 and
//! sagging κΔ²/8 between locations, both shrinking with Δ.

mod support {
    pub mod scenarios;
    pub mod teach;
}

use nalgebra::Vector3;
use seampilot::backend::devices::SeamPoint;
use seampilot::backend::procedure::{ConfirmKind, ProcedureEvent};
use seampilot::backend::teach::{TeachEnd, TeachParams, path_accuracy, steps};
use seampilot::geometry::Location;

use support::scenarios::NoisePreset;
use support::teach::{helix_kappa, line, rig, shipped, sine_kappa_max};

#[test]
fn the_seven_steps_meet_the_papers_definition() {
    let loc1 = Location::trans(600.0, 20.0, -590.0, 35.0, 172.0, -20.0);
    let delta = 2.0;
    let reading = SeamPoint {
        xs_mm: 0.3,
        ys_mm: 0.5,
        zs_mm: 0.36,
        rho_deg: 10.0,
    };
    // Step 2: Δ along loc1's own x axis, orientation unchanged.
    let loc2 = steps::loc2(&loc1, delta);
    let d12 = loc2.position() - loc1.position();
    assert!((d12 - loc1.x_axis() * delta).norm() < 1e-12);
    assert!(loc2.angle_to_deg(&loc1) < 1e-9);
    // Step 3: the seam point in loc2's frame, then rx(ρs) about its x.
    let loc3 = steps::loc3(&loc2, &reading);
    let expect3 =
        loc2.position() + loc2.x_axis() * 0.3 + loc2.y_axis() * 0.5 + loc2.z_axis() * 0.36;
    assert!((loc3.position() - expect3).norm() < 1e-12);
    assert!((loc3.x_axis() - loc2.x_axis()).norm() < 1e-12);
    assert!((loc3.angle_to_deg(&loc2) - 10.0).abs() < 1e-9);
    // Step 4: Δ along loc3's y axis.
    let loc4 = steps::loc4(&loc3, delta);
    assert!((loc4.position() - loc3.position() - loc3.y_axis() * delta).norm() < 1e-12);
    // Step 5, the paper's four bullets: origin in loc3; x parallel to
    // loc1 → loc3; xy-plane through loc1, loc3, loc4; y toward loc4.
    let loc5 = steps::loc5(&loc1, &loc3, &loc4).expect("a frame");
    assert!((loc5.position() - loc3.position()).norm() < 1e-12);
    let chord = (loc3.position() - loc1.position()).normalize();
    assert!((loc5.x_axis() - chord).norm() < 1e-12);
    for p in [loc1.position(), loc4.position()] {
        assert!(loc5.z_axis().dot(&(p - loc3.position())).abs() < 1e-12);
    }
    assert!(loc5.y_axis().dot(&(loc4.position() - loc3.position())) > 0.0);
    // And steps 2–5 in one go.
    let next = steps::next_location(&loc1, delta, &reading).expect("a frame");
    assert!(next.approx_eq(&loc5, 1e-12, 1e-12));
}

#[test]
fn a_straight_seam_is_taught_exactly() {
    let sc = line(
        "[560.0, -60.0, -600.0, 20.0, 4.0, 0.0]",
        150.0,
        "[]",
        NoisePreset::None,
        3,
    );
    let mut rig = rig(sc);
    let (r, ctx) = rig.teach(&TeachParams::paper(2.0));
    assert_eq!(r.ended, TeachEnd::SeamLost, "{}", r.end_message);
    // From 2 mm into the seam to its end, 2 mm at a time.
    assert!(r.raw.len() >= 73 && r.raw.len() <= 75, "{}", r.raw.len());
    let truth = rig.cell.truth.as_deref().expect("simulator");
    let a = path_accuracy(truth, &r.locations()).expect("judged");
    assert!(a.max_um < 1e-3, "{a:?}");
    assert!(a.tangent_max_deg < 1e-6 && a.normal_max_deg < 1e-6, "{a:?}");
    // Every stored location was reported live, in order, after the
    // operator confirmed the start.
    let taught: Vec<(usize, Location)> = ctx
        .events
        .iter()
        .filter_map(|e| match e {
            ProcedureEvent::Taught {
                index, location, ..
            } => Some((*index, *location)),
            _ => None,
        })
        .collect();
    assert_eq!(taught.len(), r.raw.len());
    for (i, (index, loc)) in taught.iter().enumerate() {
        assert_eq!(*index, i);
        assert!(loc.approx_eq(&r.raw[i].location, 1e-12, 1e-12));
    }
    let first_confirm = ctx.events.iter().find_map(|e| match e {
        ProcedureEvent::Confirm(c) => Some(c.kind),
        _ => None,
    });
    assert_eq!(first_confirm, Some(ConfirmKind::Positioned));
    // Two stops per location (loc2, loc5), plus the loc2 where the seam was
    // lost; center on seam needed none on exact geometry.
    assert_eq!(r.moves, 2 * (r.raw.len() - 1) + 1);
}

/// The paper's method on exact geometry at step Δ: (max tangent error °,
/// max normal error °, max path error µm, max location error µm, longest
/// chord between locations mm). The chord is Δ plus the xs at which the
/// sheet met the seam (xs = zs / tan α): where loc2 leaves the surface, as
/// on the helix, it is a little longer than Δ.
fn paper_errors(name: &str, delta: f64) -> (f64, f64, f64, f64, f64) {
    let mut rig = rig(shipped(name, NoisePreset::None, 1));
    let (r, _) = rig.teach(&TeachParams::paper(delta));
    assert_eq!(r.ended, TeachEnd::SeamLost, "{name}: {}", r.end_message);
    let chord = r
        .raw
        .windows(2)
        .map(|w| w[0].location.distance_mm(&w[1].location))
        .fold(0.0, f64::max);
    assert!(
        chord >= delta && chord < 1.1 * delta,
        "{chord} for Δ = {delta}"
    );
    let a = r.accuracy.expect("simulator");
    (
        a.tangent_max_deg,
        a.normal_max_deg,
        a.max_um,
        a.location_max_um,
        chord,
    )
}

#[test]
fn on_the_sine_plate_the_chord_lags_by_half_the_turn() {
    let k = sine_kappa_max();
    let mut last = None;
    for delta in [4.0, 2.0] {
        let (tangent, normal, path, at_locations, chord) = paper_errors("sine", delta);
        // Every location is on the seam.
        assert!(at_locations < 1e-3, "Δ = {delta}: {at_locations} µm");
        // x is the chord loc1 → loc3: it lags the tangent by κΔ/2 at the crests.
        let lag = (k * chord / 2.0).to_degrees();
        assert!(
            tangent <= 1.02 * lag && tangent >= 0.9 * lag,
            "Δ = {delta}: {tangent}° against κΔ/2 = {lag}°"
        );
        // The plate is flat: zs is its normal whatever the chord.
        assert!(normal < 1e-6, "Δ = {delta}: {normal}°");
        // Between locations the straight path sags κΔ²/8 from the seam.
        let sag = k * chord * chord / 8.0 * 1e3;
        assert!(
            path <= 1.05 * sag && path >= 0.85 * sag,
            "Δ = {delta}: {path} µm against κΔ²/8 = {sag} µm"
        );
        if let Some((t, p)) = last {
            let (t, p): (f64, f64) = (t, p);
            assert!((t / tangent - 2.0).abs() < 0.15, "{t} / {tangent}");
            assert!((p / path - 4.0).abs() < 0.4, "{p} / {path}");
        }
        last = Some((tangent, path));
    }
}

#[test]
fn on_the_helix_the_chord_tilts_both_tangent_and_normal() {
    // A helix is a geodesic of its cylinder: all its curvature is normal
    // curvature, so the chord leaves the surface and loc5's z axis tilts with
    // its x axis, both by κΔ/2.
    let k = helix_kappa();
    let mut last = None;
    for delta in [2.0, 1.0] {
        let (tangent, normal, path, at_locations, chord) = paper_errors("helix", delta);
        assert!(at_locations < 1e-3, "Δ = {delta}: {at_locations} µm");
        let lag = (k * chord / 2.0).to_degrees();
        for (what, v) in [("tangent", tangent), ("normal", normal)] {
            assert!(
                v <= 1.02 * lag && v >= 0.95 * lag,
                "Δ = {delta}: {what} {v}° against κΔ/2 = {lag}°"
            );
        }
        let sag = k * chord * chord / 8.0 * 1e3;
        assert!(path <= 1.05 * sag && path >= 0.85 * sag, "{path} vs {sag}");
        if let Some(t) = last {
            let t: f64 = t;
            assert!((t / tangent - 2.0).abs() < 0.15, "{t} / {tangent}");
        }
        last = Some(tangent);
    }
}

#[test]
fn the_taught_frame_is_the_seam_frame_on_the_helix() {
    // At every stored location of the helix: xs within κΔ/2 of the true
    // tangent, zs of the inward normal, ys in the surface (checked against
    // the simulator's seam directly, not through the accuracy module).
    let mut rig = rig(shipped("helix", NoisePreset::None, 1));
    let (r, _) = rig.teach(&TeachParams::paper(1.0));
    let truth = rig.cell.truth.as_deref().expect("simulator");
    let bound = (helix_kappa() * 1.1 / 2.0).cos();
    let mut turned: f64 = 0.0;
    let first_normal: Vector3<f64> = truth
        .nearest_seam(&r.raw[0].location.position())
        .expect("near")
        .normal;
    for t in &r.raw[1..] {
        let near = truth
            .nearest_seam(&t.location.position())
            .expect("near the seam");
        assert!(t.location.x_axis().dot(&near.tangent) >= bound);
        assert!(t.location.z_axis().dot(&(-near.normal)) >= bound);
        assert!(t.location.y_axis().dot(&near.normal).abs() < 0.02);
        turned = turned.max(near.normal.angle(&first_normal).to_degrees());
    }
    // The normal really turns along this seam (the 6-D part).
    assert!(turned > 80.0, "{turned}°");
}
