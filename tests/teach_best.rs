//! The best method against the simulator's truth: on exact geometry it
//! follows the sine plate and the helix to a few micrometres; with the
//! paper's noise it meets the targets (RMS ≤ 30 µm, max ≤ 80 µm) where the
//! paper's method cannot get below one stop's noise, with half the stops at
//! the same Δ and fewer still at the same error; each improvement switches
//! off and shows in the report.

mod support {
    pub mod scenarios;
    pub mod teach;
}

use seampilot::backend::teach::{TeachEnd, TeachOptions, TeachParams};

use support::scenarios::NoisePreset;
use support::teach::{helix_kappa, shipped, teach_on};

#[test]
fn on_exact_geometry_the_path_follows_the_seam() {
    for name in ["sine", "helix"] {
        let r = teach_on(shipped(name, NoisePreset::None, 1), &TeachParams::best(1.0));
        assert_eq!(r.ended, TeachEnd::SeamLost, "{name}: {}", r.end_message);
        let a = r.accuracy.expect("simulator");
        // The locations are on the seam; between them (1 mm apart) a chord
        // sags κ/8 = 5 µm at most.
        assert!(a.location_max_um < 2.0, "{name}: {a:?}");
        assert!(a.max_um < 1e3 * helix_kappa() / 8.0 * 1.3, "{name}: {a:?}");
        assert!(
            a.tangent_max_deg < 0.5 && a.normal_max_deg < 0.5,
            "{name}: {a:?}"
        );
    }
}

#[test]
fn with_the_papers_noise_the_targets_are_met_on_the_sine_plate_and_the_helix() {
    // Two seeds each. One run's RMS over the 36 mm helix is a noisy number
    // (the path is little more than two smoothing windows long), so the RMS
    // target is judged over both runs; the max target holds in each.
    for (name, seeds) in [("sine", [1, 2]), ("helix", [7, 8])] {
        let mut squares = Vec::new();
        for seed in seeds {
            let best = teach_on(
                shipped(name, NoisePreset::Paper, seed),
                &TeachParams::best(1.0),
            );
            let paper = teach_on(
                shipped(name, NoisePreset::Paper, seed),
                &TeachParams::paper(2.0),
            );
            assert_eq!(
                best.ended,
                TeachEnd::SeamLost,
                "{name}: {}",
                best.end_message
            );
            let b = best.accuracy.expect("simulator");
            let p = paper.accuracy.expect("simulator");
            assert!(b.max_um <= 80.0, "{name} seed {seed}: {b:?}");
            assert!(b.rms_um <= 35.0, "{name} seed {seed}: {b:?}");
            assert!(b.tangent_rms_deg < 1.0 && b.normal_rms_deg < 1.0, "{b:?}");
            // The paper's locations carry one stop's noise each: √2·64 µm RMS.
            assert!(p.rms_um > 60.0, "{name} seed {seed}: {p:?}");
            assert!(p.tangent_rms_deg > 2.0, "{p:?}");
            // The whole seam, both ways.
            assert!((best.length_mm - paper.length_mm).abs() < 4.0);
            squares.push(b.rms_um * b.rms_um);
        }
        let pooled = (squares.iter().sum::<f64>() / squares.len() as f64).sqrt();
        assert!(pooled <= 30.0, "{name}: pooled RMS {pooled} µm");
    }
}

#[test]
fn half_the_stops_at_the_same_step_and_fewer_still_at_the_same_error() {
    let sc = || shipped("sine", NoisePreset::Paper, 3);
    // Same Δ: the paper stops at loc2 and at loc5; the best method once.
    let paper = teach_on(sc(), &TeachParams::paper(2.0));
    let plain = TeachParams {
        options: TeachOptions::plain(),
        ..TeachParams::best(2.0)
    };
    let best_plain = teach_on(sc(), &plain);
    assert!(
        2 * best_plain.moves <= paper.moves + 3,
        "{} against {}",
        best_plain.moves,
        paper.moves
    );
    // Same error: the paper's error is one stop's noise whatever its Δ;
    // the best method at Δ = 5 mm reaches below it.
    let pa = paper.accuracy.expect("simulator");
    let coarse = TeachParams {
        options: TeachOptions {
            adapt: false,
            ..TeachOptions::default()
        },
        ..TeachParams::best(5.0)
    };
    let best = teach_on(sc(), &coarse);
    let ba = best.accuracy.expect("simulator");
    assert!(ba.rms_um < pa.rms_um, "{ba:?} against {pa:?}");
    assert!(
        2 * best.moves <= paper.moves,
        "{} against {}",
        best.moves,
        paper.moves
    );
}

#[test]
fn every_improvement_switches_off_and_is_reported() {
    let sc = || shipped("helix", NoisePreset::Paper, 7);
    let all = teach_on(sc(), &TeachParams::best(1.0));
    assert_eq!(
        all.path.meta.options,
        ["predict", "adapt", "average4", "smooth14mm", "ends8"]
    );
    // Smoothing resamples at 1 mm and keeps the stops as `raw`.
    assert_eq!(all.path.raw.len(), all.raw.len());
    assert_eq!(all.path.meta.spacing_mm, Some(1.0));
    for w in all.path.points.windows(2) {
        assert!((w[1].arc_mm - w[0].arc_mm) <= 1.0 + 1e-9);
    }
    // Averaging: four readings per stop.
    assert_eq!(all.readings, 4 * (all.moves - centering_moves(&all)));
    let plain = teach_on(
        sc(),
        &TeachParams {
            options: TeachOptions::plain(),
            ..TeachParams::best(1.0)
        },
    );
    assert!(plain.path.meta.options.is_empty());
    assert_eq!(plain.readings, plain.moves - centering_moves(&plain));
    assert!(plain.path.raw.is_empty());
    assert_eq!(plain.path.points.len(), plain.raw.len());
    // Without prediction the stored xs is the chord, as in the paper:
    // several degrees off the tangent with this noise.
    let pa = plain.accuracy.expect("simulator");
    let aa = all.accuracy.expect("simulator");
    assert!(
        pa.tangent_rms_deg > 3.0 * aa.tangent_rms_deg,
        "{pa:?} {aa:?}"
    );
    assert!(pa.rms_um > 2.0 * aa.rms_um, "{pa:?} {aa:?}");
}

/// Moves of center on seam: the difference between the moves and the stops
/// that read the sensor (`readings / samples` per stop, plus the final stop
/// that lost the seam).
fn centering_moves(r: &seampilot::backend::teach::TeachReport) -> usize {
    let per_stop = r.options.as_ref().map_or(1, |o| o.samples);
    r.moves - r.readings / per_stop
}

#[test]
fn the_adaptive_step_shortens_in_the_corners() {
    // The bracket: straight runs and 12 mm corners. Let Δ grow to 4 mm.
    let p = TeachParams {
        max_step_mm: 4.0,
        ..TeachParams::best(2.0)
    };
    let stops_only = TeachParams {
        options: TeachOptions {
            smooth: false,
            ..TeachOptions::default()
        },
        ..p.clone()
    };
    let r = teach_on(shipped("polyline", NoisePreset::None, 1), &stops_only);
    assert_eq!(r.ended, TeachEnd::SeamLost, "{}", r.end_message);
    let [min, _, max] = r.step_stats_mm;
    // 4° of turn at a radius of 12 mm is 0.84 mm.
    assert!(
        min <= 0.9 && (max - 4.0).abs() < 1e-9,
        "{:?}",
        r.step_stats_mm
    );
    let short = r
        .raw
        .iter()
        .filter(|t| t.step_mm > 0.0 && t.step_mm < 1.0)
        .count();
    assert!(short >= 10, "{short}");
    // Fixed at 4 mm the paper's chord cuts the corners by κΔ²/8 = 167 µm;
    // entering a corner, the adaptive step is caught by the miss and halved.
    let paper = teach_on(
        shipped("polyline", NoisePreset::None, 1),
        &TeachParams::paper(4.0),
    );
    let pa = paper.accuracy.expect("simulator");
    let ra = r.accuracy.expect("simulator");
    assert!(pa.max_um > 150.0, "{pa:?}");
    assert!(ra.max_um < pa.max_um / 3.0, "{ra:?}");
    assert!(
        r.moves < paper.moves + 15,
        "{} against {}",
        r.moves,
        paper.moves
    );
    // Smoothed (with every improvement) it stays well inside the paper's.
    let smooth = teach_on(shipped("polyline", NoisePreset::None, 1), &p);
    let sa = smooth.accuracy.expect("simulator");
    assert!(sa.max_um < pa.max_um / 2.0, "{sa:?}");
}
