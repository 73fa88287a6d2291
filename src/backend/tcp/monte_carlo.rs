//! The Monte Carlo harness both calibrations share: run i of N uses seed
//! `seed + i`, the runs spread over the cores with `std::thread::scope`, and
//! the result is the same whatever the number of threads.

use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};

use serde::Serialize;

/// Run `f(i)` for i in `0..runs` on `threads` threads (0: all cores);
/// results in the order of i.
pub fn run_parallel<T: Send>(runs: usize, threads: usize, f: impl Fn(usize) -> T + Sync) -> Vec<T> {
    let threads = if threads == 0 {
        std::thread::available_parallelism().map_or(1, std::num::NonZero::get)
    } else {
        threads
    }
    .clamp(1, runs.max(1));
    let next = AtomicUsize::new(0);
    let out: Mutex<Vec<(usize, T)>> = Mutex::new(Vec::with_capacity(runs));
    std::thread::scope(|s| {
        for _ in 0..threads {
            s.spawn(|| {
                let mut mine = Vec::new();
                loop {
                    let i = next.fetch_add(1, Ordering::Relaxed);
                    if i >= runs {
                        break;
                    }
                    mine.push((i, f(i)));
                }
                out.lock()
                    .unwrap_or_else(std::sync::PoisonError::into_inner)
                    .extend(mine);
            });
        }
    });
    let mut v = out
        .into_inner()
        .unwrap_or_else(std::sync::PoisonError::into_inner);
    v.sort_by_key(|(i, _)| *i);
    v.into_iter().map(|(_, t)| t).collect()
}

/// The spread of a set of 3-vectors.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Spread {
    /// How many.
    pub n: usize,
    /// Mean per component.
    pub mean: [f64; 3],
    /// Sample standard deviation per component (n − 1).
    pub sigma: [f64; 3],
}

/// Mean and sample standard deviation per component.
#[must_use]
pub fn spread(samples: &[[f64; 3]]) -> Spread {
    let n = samples.len();
    let mut mean = [0.0; 3];
    let mut sigma = [0.0; 3];
    if n == 0 {
        return Spread {
            n,
            mean: [f64::NAN; 3],
            sigma: [f64::NAN; 3],
        };
    }
    for i in 0..3 {
        mean[i] = samples.iter().map(|s| s[i]).sum::<f64>() / n as f64;
        sigma[i] = if n > 1 {
            (samples
                .iter()
                .map(|s| (s[i] - mean[i]).powi(2))
                .sum::<f64>()
                / (n - 1) as f64)
                .sqrt()
        } else {
            f64::NAN
        };
    }
    Spread { n, mean, sigma }
}

/// The root mean square per component (of predicted σs: the σ of the mixture).
#[must_use]
pub fn rms(samples: &[[f64; 3]]) -> [f64; 3] {
    let n = samples.len().max(1) as f64;
    std::array::from_fn(|i| (samples.iter().map(|s| s[i] * s[i]).sum::<f64>() / n).sqrt())
}

/// The 1σ of V in the flange frame, from its covariance in the tool's axes
/// (`tool` orientation): `sqrt(diag(R·C·Rᵀ))`.
#[must_use]
pub fn flange_sigma(tool: &crate::geometry::Location, cov_tool: &[[f64; 3]; 3]) -> [f64; 3] {
    let r = tool.rotation();
    let c = nalgebra::Matrix3::from_fn(|i, j| cov_tool[i][j]);
    let f = r * c * r.transpose();
    [0, 1, 2].map(|i| f[(i, i)].max(0.0).sqrt())
}

/// The Monte Carlo summary both calibrations print.
#[derive(Debug, Clone, Serialize)]
pub struct McSummary {
    /// "tcp" or "focus".
    pub procedure: &'static str,
    /// The method.
    pub method: String,
    /// Runs attempted.
    pub runs: usize,
    /// Runs that failed (their errors are not in the statistics).
    pub failed: usize,
    /// Seed of run 0.
    pub seed: u64,
    /// Empirical 1σ of calibrated − true, flange axes (µm).
    pub sigma_um: [f64; 3],
    /// RMS of the runs' predicted 1σ, flange axes (µm).
    pub predicted_sigma_um: [f64; 3],
    /// Mean of calibrated − true (µm).
    pub mean_error_um: [f64; 3],
    /// Mean moves per run.
    pub mean_moves: f64,
    /// Mean cell time per run (s).
    pub mean_robot_time_s: f64,
    /// Mean iterations per run.
    pub mean_iterations: f64,
    /// The first few failures.
    pub failures: Vec<String>,
}

/// One run's numbers for the summary.
#[derive(Debug, Clone)]
pub struct McRun {
    /// calibrated − true, flange axes (µm).
    pub error_um: [f64; 3],
    /// Predicted 1σ, flange axes (µm).
    pub sigma_um: [f64; 3],
    /// Moves.
    pub moves: usize,
    /// Cell time (s).
    pub time_s: f64,
    /// Iterations.
    pub iterations: usize,
}

/// Summarise Monte Carlo runs.
#[must_use]
pub fn summarise(
    procedure: &'static str,
    method: &str,
    seed: u64,
    results: &[Result<McRun, String>],
) -> McSummary {
    let ok: Vec<&McRun> = results.iter().filter_map(|r| r.as_ref().ok()).collect();
    let errs: Vec<[f64; 3]> = ok.iter().map(|r| r.error_um).collect();
    let sig: Vec<[f64; 3]> = ok.iter().map(|r| r.sigma_um).collect();
    let sp = spread(&errs);
    let n = ok.len().max(1) as f64;
    McSummary {
        procedure,
        method: method.to_owned(),
        runs: results.len(),
        failed: results.len() - ok.len(),
        seed,
        sigma_um: sp.sigma,
        predicted_sigma_um: rms(&sig),
        mean_error_um: sp.mean,
        mean_moves: ok.iter().map(|r| r.moves as f64).sum::<f64>() / n,
        mean_robot_time_s: ok.iter().map(|r| r.time_s).sum::<f64>() / n,
        mean_iterations: ok.iter().map(|r| r.iterations as f64).sum::<f64>() / n,
        failures: results
            .iter()
            .enumerate()
            .filter_map(|(i, r)| r.as_ref().err().map(|e| format!("run {i}: {e}")))
            .take(5)
            .collect(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn order_and_thread_count_do_not_matter() {
        let a = run_parallel(37, 1, |i| i * i);
        let b = run_parallel(37, 3, |i| i * i);
        assert_eq!(a, b);
        assert_eq!(a[36], 36 * 36);
    }

    #[test]
    fn spread_of_known_samples() {
        let s = spread(&[[1.0, 0.0, 2.0], [3.0, 0.0, 2.0]]);
        assert!((s.mean[0] - 2.0).abs() < 1e-15 && s.mean[1].abs() < 1e-15);
        assert!((s.sigma[0] - 2f64.sqrt()).abs() < 1e-12);
        assert!(s.sigma[1].abs() < 1e-15);
    }
}
