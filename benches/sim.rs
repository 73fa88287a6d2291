#![allow(missing_docs)] // criterion's macros generate undocumented items

//! Benchmarks of the simulated cell: one sensor reading (geometry + noise)
//! and one simulated move through the safety guard on the virtual clock.
//! Results in `docs/benchmarks.md`.

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use seampilot::backend::devices::{MotionKind, MoveRequest};
use seampilot::geometry::Location;
use seampilot::sim::{Scenario, SimCell, TimeMode};

fn over_seam() -> Location {
    Location::trans(650.0, 0.0, -600.0, 0.0, 0.0, 0.0) * Location::rx(180.0)
}

fn sensor_reading(c: &mut Criterion) {
    let sim = SimCell::new(Scenario::paper().expect("paper"), TimeMode::Virtual);
    let mut cell = sim.cell();
    cell.robot
        .move_to(&MoveRequest::operator(
            over_seam(),
            100.0,
            MotionKind::Joint,
        ))
        .expect("move");
    c.bench_function("sensor reading (paper scenario, noise on)", |b| {
        b.iter(|| black_box(cell.sensor.read().expect("read")));
    });
}

fn simulated_move(c: &mut Criterion) {
    let sim = SimCell::new(Scenario::paper().expect("paper"), TimeMode::Virtual);
    let mut cell = sim.cell();
    cell.robot
        .move_to(&MoveRequest::operator(
            over_seam(),
            100.0,
            MotionKind::Joint,
        ))
        .expect("move");
    let a = over_seam() * Location::translation(0.0, 0.0, -2.0);
    let b = over_seam() * Location::translation(1.0, 0.0, -2.0);
    let mut flip = false;
    c.bench_function(
        "1 mm linear move (guard + IK + sim, virtual clock)",
        |bench| {
            bench.iter(|| {
                flip = !flip;
                let t = if flip { a } else { b };
                black_box(
                    cell.robot
                        .move_to(&MoveRequest::linear(t, 50.0))
                        .expect("move"),
                )
            });
        },
    );
}

criterion_group!(benches, sensor_reading, simulated_move);
criterion_main!(benches);
