//! Benchmarks of the laser-focus calibration on the simulator (virtual
//! clock): one full calibration per method, and the ISO 11146 fit of one
//! 17-plane caustic. Results in `docs/benchmarks.md`.

#![allow(missing_docs)] // criterion's macros generate undocumented items

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use nalgebra::Vector3;
use seampilot::backend::devices::BeamMeasurement;
use seampilot::backend::focus::caustic::{BeamNoise, CausticPlane, ScanGeometry, fit_caustic};
use seampilot::backend::focus::{FocusMethod, FocusParams};
use seampilot::geometry::Location;
use seampilot::sim::Scenario;
use seampilot::sim::monte_carlo::focus_on_sim;

fn calibrations(c: &mut Criterion) {
    let s = Scenario::paper().expect("shipped scenario");
    let mut g = c.benchmark_group("focus calibration (paper scenario, virtual clock)");
    g.sample_size(30);
    for (name, method) in [
        ("paper method", FocusMethod::Paper),
        ("best method", FocusMethod::Best),
    ] {
        let p = FocusParams {
            method,
            ..FocusParams::default()
        };
        let mut seed = 0;
        g.bench_function(name, |b| {
            b.iter(|| {
                seed += 1;
                focus_on_sim(black_box(s.clone()), seed, &p).expect("calibrates")
            });
        });
    }
    g.finish();
}

fn fit(c: &mut Criterion) {
    // An exact caustic: d0 = 300 µm, zR = 2.66 mm, 17 planes over ±3 zR.
    let zr = 2.66;
    let planes: Vec<CausticPlane> = (0..17)
        .map(|i| {
            let s = -3.0 * zr + 6.0 * zr * f64::from(i) / 16.0;
            let d = 300.0 * (1.0 + (s / zr).powi(2)).sqrt();
            let m = BeamMeasurement {
                t_s: 0.0,
                d4s_x_um: d,
                d4s_y_um: d,
                centroid_x_mm: 0.0,
                centroid_y_mm: 0.0,
                power_w: 100.0,
            };
            CausticPlane::new(s, s, &m, [1.0, 1.0])
        })
        .collect();
    let geo = ScanGeometry {
        plane: Location::identity(),
        beam: -Vector3::z(),
        scan: Vector3::z(),
    };
    let noise = BeamNoise {
        robot_um: 50.0,
        diameter_pct: 1.0,
        centroid_um: 3.0,
    };
    c.bench_function("ISO 11146 fit, 17 planes", |b| {
        b.iter(|| fit_caustic(black_box(&planes), &geo, &noise, 1064.0, |s| s).expect("fits"));
    });
}

criterion_group!(benches, calibrations, fit);
criterion_main!(benches);
