//! Seeded Monte Carlo, small enough for the default test run: the spread of
//! calibrated − true tool matches the predicted σ for both methods, the best
//! method meets its 40 µm target, and takes no more robot time than three
//! iterations of the paper's procedure. The long runs are in
//! `seampilot monte-carlo` and `docs/tcp-calibration.md`.

mod support {
    pub mod scenarios;
    pub mod tcp;
}

use seampilot::backend::procedure::{ProcedureError, RecordingContext};
use seampilot::backend::tcp::{TcpMethod, TcpParams, calibrate_tcp};
use seampilot::sim::monte_carlo::{mc_tcp, mc_tcp_params, summarise};

use support::scenarios::NoisePreset;

/// The two-sided 99.9 % interval of s/σ for n samples of a normal
/// distribution (Wilson–Hilferty approximation of the χ² quantiles).
fn ratio_bounds(n: usize) -> (f64, f64) {
    let k = (n - 1) as f64;
    let z = 3.29;
    let q = |z: f64| (1.0 - 2.0 / (9.0 * k) + z * (2.0 / (9.0 * k)).sqrt()).powi(3);
    (q(-z).sqrt(), q(z).sqrt())
}

/// The empirical over the predicted σ must lie in the sampling interval, widened by
/// `model` for what the prediction leaves out (the stop rules' selection).
fn check(method: &str, runs: usize, model: f64) -> [f64; 3] {
    let s = support::tcp::paper(NoisePreset::Paper);
    let p = mc_tcp_params(method).expect("method");
    let m = summarise("tcp", method, 1, &mc_tcp(&s, &p, runs, 1, 0));
    assert_eq!(m.failed, 0, "{:?}", m.failures);
    let (lo, hi) = ratio_bounds(runs);
    for i in 0..3 {
        let r = m.sigma_um[i] / m.predicted_sigma_um[i];
        assert!(
            r > lo * (1.0 - model) && r < hi * (1.0 + model),
            "{method} axis {i}: empirical {:.1} µm vs predicted {:.1} µm (ratio {r:.3}, allowed {:.3} … {:.3})",
            m.sigma_um[i],
            m.predicted_sigma_um[i],
            lo * (1.0 - model),
            hi * (1.0 + model)
        );
        // No bias beyond the sampling error of the mean (4σ/√n).
        assert!(
            m.mean_error_um[i].abs() < 4.0 * m.predicted_sigma_um[i] / (runs as f64).sqrt(),
            "{method} axis {i}: mean error {:.1} µm",
            m.mean_error_um[i]
        );
    }
    m.sigma_um
}

#[test]
fn paper_method_spread_matches_eq7() {
    check("paper", 150, 0.05);
}

#[test]
fn best_method_spread_matches_its_covariance_and_the_target() {
    let sigma = check("best", 30, 0.05);
    // The target (σ ≤ 40 µm per component) with margin for 30 runs.
    assert!(sigma.iter().all(|s| *s < 40.0), "{sigma:?}");
}

#[test]
fn best_takes_no_longer_than_three_paper_iterations() {
    // Three iterations of the paper's procedure (never settling), timed on
    // the cell's clock from the operator's start.
    let (_sim, mut cell) = support::tcp::at_start(support::tcp::paper(NoisePreset::Paper));
    let t0 = cell.now_s();
    let p = TcpParams {
        method: TcpMethod::Paper,
        eps_stop_um: 0.0,
        noise_floor_sigmas: 0.0,
        max_iterations: 3,
        verify: false,
        ..TcpParams::default()
    };
    let mut ctx = RecordingContext::quiet(cell.stop.clone());
    let e = calibrate_tcp(&mut cell, &mut ctx, &p);
    assert!(
        matches!(e, Err(ProcedureError::NoConvergence { .. })),
        "{:?}",
        e.err()
    );
    let paper3_s = cell.now_s() - t0;
    let (_sim, mut cell) = support::tcp::at_start(support::tcp::paper(NoisePreset::Paper));
    let p = TcpParams {
        verify: false,
        ..TcpParams::default()
    };
    let mut ctx = RecordingContext::quiet(cell.stop.clone());
    let r = calibrate_tcp(&mut cell, &mut ctx, &p).unwrap_or_else(|e| panic!("{e}"));
    assert!(
        r.robot_time_s <= paper3_s,
        "best {:.1} s vs three paper iterations {paper3_s:.1} s",
        r.robot_time_s
    );
}
