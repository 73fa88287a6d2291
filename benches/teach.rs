//! Benchmarks of seam teaching on the virtual clock: 1 m of seam (the arc
//! around the robot) at Δ = 1 mm, the best method and the paper's, the
//! smoothing alone, and a replay. The cell's time costs nothing here: this
//! is what the computer spends (IK and the guard's path checks, the
//! simulated sensor's geometry, the fits). Results in `docs/benchmarks.md`.

#![allow(missing_docs)] // criterion's macros generate undocumented items

use std::hint::black_box;

use criterion::{BatchSize, Criterion, criterion_group, criterion_main};
use seampilot::backend::devices::{MotionKind, MoveRequest};
use seampilot::backend::procedure::RecordingContext;
use seampilot::backend::teach::{ReplayParams, TaughtPoint, TeachParams, replay, smooth, teach};
use seampilot::backend::{Cell, ToolKind};
use seampilot::sim::{Scenario, SimCell, TimeMode};

/// The arc scenario's cell at the teach start, the sensor tool calibrated,
/// the truth removed (its error evaluation is not part of teaching).
fn arc_cell() -> (SimCell, Cell) {
    let sc = Scenario::shipped("arc").expect("shipped");
    let sim = SimCell::new(sc, TimeMode::Virtual);
    let mut cell = sim.cell();
    cell.tools.sensor = cell.truth.as_ref().expect("sim").true_sensor_tool();
    cell.truth = None;
    cell.use_tool(ToolKind::Sensor).expect("tool");
    let start = cell.layout.teach_start.expect("start");
    cell.robot
        .move_to(&MoveRequest::operator(start, 100.0, MotionKind::Joint))
        .expect("reachable");
    (sim, cell)
}

fn teach_1m(c: &mut Criterion) {
    let mut g = c.benchmark_group("teach 1 m of seam at Δ = 1 mm");
    g.sample_size(10);
    for (name, p) in [
        ("best", TeachParams::best(1.0)),
        ("paper", TeachParams::paper(1.0)),
    ] {
        g.bench_function(name, |b| {
            b.iter_batched(
                arc_cell,
                |(sim, mut cell)| {
                    let mut ctx = RecordingContext::quiet(sim.stop_signal());
                    let r = teach(&mut cell, &mut ctx, &p).expect("teaches");
                    assert!(r.length_mm > 1000.0, "{}", r.length_mm);
                    black_box(r)
                },
                BatchSize::PerIteration,
            );
        });
    }
    g.finish();
}

fn smooth_and_replay(c: &mut Criterion) {
    let (sim, mut cell) = arc_cell();
    let mut ctx = RecordingContext::quiet(sim.stop_signal());
    let r = teach(&mut cell, &mut ctx, &TeachParams::best(1.0)).expect("teaches");
    let raw: Vec<TaughtPoint> = r.raw.clone();
    let mut g = c.benchmark_group("1 m path");
    g.sample_size(10);
    g.bench_function("smooth and resample 1 070 stops", |b| {
        b.iter(|| smooth::smooth_and_resample(black_box(&raw), 14.0, true, 1.0));
    });
    g.bench_function("replay 1 045 locations", |b| {
        b.iter_batched(
            arc_cell,
            |(sim, mut cell)| {
                let p = ReplayParams::for_path(&r.path, ToolKind::Sensor);
                let mut ctx = RecordingContext::quiet(sim.stop_signal());
                black_box(replay(&mut cell, &mut ctx, &p).expect("replays"))
            },
            BatchSize::PerIteration,
        );
    });
    g.finish();
}

criterion_group!(benches, teach_1m, smooth_and_replay);
criterion_main!(benches);
