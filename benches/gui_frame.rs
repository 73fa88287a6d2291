//! The GUI frame's CPU time (layout and tessellation input, no rendering),
//! with an hour of 200 Hz sensor samples (720 000 per series) loaded and in
//! view on the pendant's strip charts. Target: ≤ 8 ms per frame.
//!
//! `cargo bench --bench gui_frame`

#![allow(missing_docs)] // criterion's macros generate undocumented items

use std::time::Duration;

use criterion::{Criterion, criterion_group, criterion_main};
use egui_kittest::Harness;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use seampilot::app::SeamPilotApp;
use seampilot::app::screenshots::{SCREEN, deterministic_options, settle};
use seampilot::backend::devices::{SeamPoint, SeamReading};
use seampilot::panels::Panel;

/// An hour at 200 Hz: a slow weave across the seam with sensor noise.
fn an_hour() -> Vec<SeamReading> {
    let mut rng = ChaCha8Rng::seed_from_u64(8);
    (0..720_000)
        .map(|k| {
            let t = f64::from(k) * 0.005;
            let zs = 0.5 * (t / 40.0).sin() + rng.random_range(-0.04..0.04);
            SeamReading::valid(
                t,
                SeamPoint {
                    xs_mm: zs / 50f64.to_radians().tan(),
                    ys_mm: 1.5 * (t / 9.0).sin() + rng.random_range(-0.04..0.04),
                    zs_mm: zs,
                    rho_deg: 2.0 * (t / 25.0).cos() + rng.random_range(-3.0..3.0),
                },
            )
        })
        .collect()
}

fn app(window_s: f64) -> Harness<'static, SeamPilotApp> {
    let mut h = Harness::builder()
        .with_size(egui::Vec2::from(SCREEN))
        .with_accessibility_check(false)
        .build_eframe(|cc| SeamPilotApp::new(&cc.egui_ctx, None, deterministic_options()));
    settle(&mut h, Duration::from_secs(30), "connect", |a| {
        a.live().snapshot.is_some()
    })
    .expect("the simulator connects");
    for r in an_hour() {
        h.state_mut().live_mut().sensor.push(r);
    }
    let prefs = h.state_mut().prefs_mut();
    prefs.panel = Panel::Pendant;
    prefs.sensor_window_s = window_s;
    h.run_steps(3);
    h
}

fn frame(c: &mut Criterion) {
    let mut g = c.benchmark_group("gui frame (pendant, 720 000 samples loaded)");
    g.sample_size(40);
    for (window_s, name) in [(3600.0, "1 h in view"), (10.0, "last 10 s in view")] {
        let mut h = app(window_s);
        g.bench_function(name, |b| b.iter(|| h.step()));
    }
    g.finish();
}

criterion_group!(benches, frame);
criterion_main!(benches);
