//! `monte-carlo --procedure teach`: seeded teaches on fresh simulated
//! cells, the final path's error against the true seam.

use anyhow::{Context, anyhow, bail};
use serde_json::{Value, json};

use super::super::common::{OpenedCell, load_scenario};
use super::super::monte_carlo::{McArgs, McClock};
use super::{teach_once, tool_from};
use crate::backend::cell::ToolKind;
use crate::backend::procedure::RecordingContext;
use crate::backend::teach::{TeachEnd, TeachMethod, TeachParams};
use crate::backend::timing_cal::{TimingParams, calibrate_timing};
use crate::model::timing::SensorClock;
use crate::sim::{SimCell, TimeMode};

/// One Monte Carlo run's numbers.
struct McRun {
    errors_um: Vec<f64>,
    rms_um: f64,
    max_um: f64,
    moves: usize,
    stops: usize,
    robot_time_s: f64,
    length_mm: f64,
    ended: TeachEnd,
}

/// The clock a run on the move pairs its readings with.
fn sensor_clock(opened: &mut OpenedCell, clock: McClock) -> anyhow::Result<SensorClock> {
    Ok(match clock {
        McClock::True => opened
            .sim
            .as_ref()
            .map_or(SensorClock::SAME, |s| s.world().timing.sensor_clock()),
        McClock::None => SensorClock::SAME,
        McClock::Calibrated => {
            let cell = &mut opened.cell;
            let start = cell.layout.calibration_start.ok_or_else(|| {
                anyhow!("the scenario has no calibration seam to time the sensor on")
            })?;
            crate::backend::motion::position_tool(cell, ToolKind::Sensor, start)
                .map_err(|e| anyhow!("cannot put the sensor over the calibration seam: {e}"))?;
            let mut ctx = RecordingContext::quiet(cell.stop.clone());
            calibrate_timing(cell, &mut ctx, &TimingParams::default())?.clock
        }
    })
}

/// `monte-carlo --procedure teach`: seeded teaches with the simulator's true
/// sensor tool (the teaching error alone, not the tool's), error of the
/// final path against the true seam.
pub fn monte_carlo_teach(args: &McArgs) -> anyhow::Result<()> {
    let method: TeachMethod = args.method.parse().map_err(|e: String| anyhow!(e))?;
    let step = args.step_mm.unwrap_or(1.0);
    let base = TeachParams::best(step);
    let p = TeachParams {
        method,
        speed_mm_s: args.speed_mm_s.unwrap_or(base.speed_mm_s),
        ..base
    };
    p.validate()?;
    if args.runs == 0 {
        bail!("--runs must be at least 1");
    }
    let scenario = load_scenario(&args.scenario)?;
    let threads = args
        .threads
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, usize::from))
        .clamp(1, args.runs);
    let one = |i: usize| -> anyhow::Result<McRun> {
        let mut sc = scenario.clone();
        sc.seed = args.seed + i as u64;
        let sim = SimCell::new(sc, TimeMode::Virtual);
        let mut opened = OpenedCell {
            cell: sim.cell(),
            sim: Some(sim),
        };
        opened.cell.tools.sensor = tool_from("true", &opened.cell, ToolKind::Sensor)?;
        let mut p = p.clone();
        if method == TeachMethod::Move {
            p.sensor_clock =
                sensor_clock(&mut opened, args.clock).with_context(|| format!("run {i}"))?;
        }
        let r = teach_once(&mut opened, &p).with_context(|| format!("run {i}"))?;
        let a = r
            .accuracy
            .ok_or_else(|| anyhow!("run {i}: no truth to judge against"))?;
        Ok(McRun {
            rms_um: a.rms_um,
            max_um: a.max_um,
            errors_um: a.per_point_um,
            moves: r.moves,
            stops: r.raw.len(),
            robot_time_s: r.robot_time_s,
            length_mm: r.length_mm,
            ended: r.ended,
        })
    };
    let results: Vec<anyhow::Result<McRun>> = std::thread::scope(|scope| {
        let handles: Vec<_> = (0..threads)
            .map(|t| {
                let one = &one;
                scope.spawn(move || {
                    (t..args.runs)
                        .step_by(threads)
                        .map(|i| (i, one(i)))
                        .collect::<Vec<_>>()
                })
            })
            .collect();
        let mut all: Vec<(usize, anyhow::Result<McRun>)> = handles
            .into_iter()
            .flat_map(|h| h.join().unwrap_or_default())
            .collect();
        all.sort_by_key(|(i, _)| *i);
        all.into_iter().map(|(_, r)| r).collect()
    });
    let runs: Vec<McRun> = results.into_iter().collect::<anyhow::Result<_>>()?;
    if runs.len() != args.runs {
        bail!(
            "{} of {} runs did not finish",
            args.runs - runs.len(),
            args.runs
        );
    }
    let n = runs.len() as f64;
    let all: Vec<f64> = runs
        .iter()
        .flat_map(|r| r.errors_um.iter().copied())
        .collect();
    let rms_um = (all.iter().map(|e| e * e).sum::<f64>() / all.len().max(1) as f64).sqrt();
    let max_um = runs.iter().map(|r| r.max_um).fold(0.0, f64::max);
    let mut maxes: Vec<f64> = runs.iter().map(|r| r.max_um).collect();
    maxes.sort_by(f64::total_cmp);
    let p95 = maxes[((maxes.len() as f64 * 0.95).ceil() as usize).clamp(1, maxes.len()) - 1];
    let mean = |f: &dyn Fn(&McRun) -> f64| runs.iter().map(f).sum::<f64>() / n;
    let mut ended = serde_json::Map::new();
    for r in &runs {
        let k = serde_json::to_value(r.ended)
            .ok()
            .and_then(|v| v.as_str().map(str::to_owned))
            .unwrap_or_default();
        let c = ended.get(&k).and_then(Value::as_u64).unwrap_or(0);
        ended.insert(k, json!(c + 1));
    }
    let v = json!({
        "procedure": "teach",
        "scenario": args.scenario,
        "method": method.name(),
        "options": if method.has_options() { p.options.labels() } else { Vec::new() },
        "step_mm": step,
        "speed_mm_s": p.speed_mm_s,
        "clock": (method == TeachMethod::Move).then_some(args.clock),
        "sensor_tool": "true",
        "runs": runs.len(),
        "rms_um": rms_um,
        "max_um": max_um,
        "p95_max_um": p95,
        "mean_run_rms_um": mean(&|r| r.rms_um),
        "mean_run_max_um": mean(&|r| r.max_um),
        "moves": mean(&|r| r.moves as f64),
        "stops": mean(&|r| r.stops as f64),
        "robot_time_s": mean(&|r| r.robot_time_s),
        "length_mm": mean(&|r| r.length_mm),
        "ended": ended,
    });
    if args.json {
        outln!("{v}")?;
    } else {
        outln!(
            "{} runs of teach ({} method, Δ = {step} mm) on {}: error RMS {rms_um:.1} µm, max {max_um:.1} µm (95 % of runs below {p95:.1} µm); {:.1} moves, {:.1} s robot time, {:.1} mm per run",
            runs.len(),
            method.name(),
            args.scenario,
            mean(&|r| r.moves as f64),
            mean(&|r| r.robot_time_s),
            mean(&|r| r.length_mm)
        )?;
    }
    Ok(())
}
