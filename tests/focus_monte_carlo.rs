//! Seeded Monte Carlo of the laser-focus calibration, small enough for the
//! default test run: the spread of calibrated − true focus matches the
//! predicted σ for both methods, and the best method meets its targets
//! (≤ 30 µm along the beam, ≤ 15 µm across, 1σ). The long runs are in
//! `seampilot monte-carlo --procedure focus` and `docs/focus-calibration.md`.

mod support {
    pub mod focus;
    pub mod scenarios;
}

use seampilot::backend::focus::{FocusMethod, FocusParams};
use seampilot::sim::monte_carlo::{mc_focus, summarise};

use support::scenarios::NoisePreset;

/// The two-sided 99.9 % interval of s/σ for n normal samples (Wilson–Hilferty).
fn ratio_bounds(n: usize) -> (f64, f64) {
    let k = (n - 1) as f64;
    let q = |z: f64| (1.0 - 2.0 / (9.0 * k) + z * (2.0 / (9.0 * k)).sqrt()).powi(3);
    (q(-3.29).sqrt(), q(3.29).sqrt())
}

fn check(method: FocusMethod, runs: usize) -> [f64; 3] {
    let s = support::focus::paper(NoisePreset::Paper, support::focus::SHIPPED);
    let p = FocusParams {
        method,
        ..FocusParams::default()
    };
    let m = summarise("focus", method.name(), 1, &mc_focus(&s, &p, runs, 1, 0));
    assert_eq!(m.failed, 0, "{:?}", m.failures);
    let (lo, hi) = ratio_bounds(runs);
    for i in 0..3 {
        let r = m.sigma_um[i] / m.predicted_sigma_um[i];
        assert!(
            r > lo * 0.95 && r < hi * 1.05,
            "{method:?} axis {i}: empirical {:.1} µm vs predicted {:.1} µm (ratio {r:.3})",
            m.sigma_um[i],
            m.predicted_sigma_um[i]
        );
        assert!(
            m.mean_error_um[i].abs() < 4.0 * m.predicted_sigma_um[i] / (runs as f64).sqrt(),
            "{method:?} axis {i}: mean error {:.1} µm",
            m.mean_error_um[i]
        );
    }
    m.sigma_um
}

#[test]
fn paper_method_spread_matches_its_prediction() {
    check(FocusMethod::Paper, 60);
}

#[test]
fn best_method_spread_matches_and_meets_the_targets() {
    let s = check(FocusMethod::Best, 60);
    assert!(s[0] <= 15.0 && s[1] <= 15.0, "across the beam: {s:?}");
    assert!(s[2] <= 30.0, "along the beam: {s:?}");
}
