//! Benchmarks of the sensor TCP calibration on the simulator (virtual
//! clock): one full `--method paper` calibration (target ≤ 20 ms), one best
//! calibration, the planner alone, and eq. 7. The 1000-run Monte Carlo is a
//! timed CLI run. Results in `docs/benchmarks.md`.

#![allow(missing_docs)] // criterion's macros generate undocumented items

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use seampilot::backend::tcp::error_table::{ErrorTableParams, error_table};
use seampilot::backend::tcp::{TcpMethod, TcpParams};
use seampilot::sim::Scenario;
use seampilot::sim::monte_carlo::tcp_on_sim;

fn calibrations(c: &mut Criterion) {
    let s = Scenario::paper().expect("shipped scenario");
    let mut g = c.benchmark_group("tcp calibration (paper scenario, virtual clock)");
    g.sample_size(30);
    for (name, method, verify) in [
        ("paper method, with verification", TcpMethod::Paper, true),
        ("paper method, no verification", TcpMethod::Paper, false),
        ("best method, with verification", TcpMethod::Best, true),
    ] {
        let p = TcpParams {
            method,
            verify,
            ..TcpParams::default()
        };
        let mut seed = 0;
        g.bench_function(name, |b| {
            b.iter(|| {
                seed += 1;
                tcp_on_sim(black_box(s.clone()), seed, &p).expect("calibrates")
            });
        });
    }
    g.finish();
}

fn eq7(c: &mut Criterion) {
    let p = ErrorTableParams::default();
    c.bench_function("eq. 7 table (6 rows)", |b| {
        b.iter(|| error_table(black_box(&p)));
    });
}

criterion_group!(benches, calibrations, eq7);
criterion_main!(benches);
