//! `seampilot sim-device`: the simulated controller on a pseudo-terminal.
//! Prints `device: /dev/pts/N` on its first line (and `analyzer: /dev/pts/M`
//! when the scenario has a beam analyzer), then serves the protocol of
//! `docs/protocol.md` from the simulator until it is stopped.

use std::io::Write as _;
use std::time::{Duration, Instant};

use anyhow::Context;
use clap::Args;

use crate::files::limits;
use crate::sim::device::{DeviceConfig, Faults, spawn_pty};
use crate::sim::{SimCell, TimeMode};

/// Arguments of `seampilot sim-device`.
#[derive(Debug, Args)]
pub struct SimDeviceArgs {
    /// Scenario file, or the name of a shipped one (paper, helix).
    #[arg(long)]
    pub scenario: String,
    /// A fault to inject, `KIND=VALUE`, repeatable: corrupt=P, drop=P
    /// (probability per line), delay-ms=N, disconnect-after=N (commands),
    /// outage-ms=N (how long the line then stays dead; 1500), estop-at-s=T,
    /// enable-off-at-s=T, robot-error-at-s=T and robot-error-code=N (a robot
    /// error in the motion running then), seed=N (default: the scenario's seed).
    #[arg(long = "fault", value_name = "KIND=VALUE")]
    pub faults: Vec<String>,
    /// Override the scenario's seed.
    #[arg(long)]
    pub seed: Option<u64>,
    /// Run the simulator on real time, this many times faster than the wall
    /// clock. Without it the cell runs on virtual time: motions end at once.
    #[arg(long)]
    pub speed: Option<f64>,
    /// The controller's heartbeat watchdog: motion stops after this long
    /// without a line from the PC (ms).
    #[arg(long, default_value_t = 500.0)]
    pub watchdog_ms: f64,
    /// Stop after this many seconds and print the device's counters as JSON
    /// (default: serve until killed).
    #[arg(long)]
    pub max_s: Option<f64>,
    /// Do not serve: run a fault campaign of this many seeded runs per fault
    /// kind over ptys and print the counts (`docs/reliability.md`).
    #[arg(long, value_name = "RUNS")]
    pub campaign: Option<usize>,
    /// With `--campaign`: the first seed (run i uses seed + i).
    #[arg(long, default_value_t = 1000)]
    pub campaign_seed: u64,
    /// With `--campaign`: print every run as JSON instead of the table.
    #[arg(long)]
    pub json: bool,
    /// With `--campaign`: teach a seam in every run (its journal judged)
    /// instead of the short stand-in procedure.
    #[arg(long, requires = "campaign")]
    pub teach: bool,
    /// Serve this V+ controller program, run by the V+ interpreter, instead
    /// of the Rust emulator (e.g. `assets/controller/seampilot.v2`; the
    /// files the program calls into may be given more than once). The cell
    /// then runs on the controller's time: `--speed` times real time (1).
    #[arg(long, value_name = "FILE", conflicts_with_all = ["campaign", "faults"])]
    pub controller: Vec<std::path::PathBuf>,
    /// With `--controller`: the CPU time of one V+ step in the interpreter
    /// (µs; an assumption, docs/vplus.md — what the program's throughput
    /// rests on).
    #[arg(long, default_value_t = 20, requires = "controller")]
    pub statement_us: u32,
}

/// Run `seampilot sim-device`.
pub fn run(args: &SimDeviceArgs) -> anyhow::Result<()> {
    // A watchdog of 1e308 ms (or inf) panicked, and one of hours never
    // trips: a PC that falls silent during a 3 s move must stop it.
    limits::within("--watchdog-ms", args.watchdog_ms, 10.0, 10_000.0, "ms")
        .map_err(anyhow::Error::msg)?;
    let mut scenario = super::common::load_scenario(&args.scenario)?;
    if let Some(s) = args.seed {
        scenario.seed = s;
    }
    if let Some(runs) = args.campaign {
        if args.teach {
            return run_teach_campaign(&scenario, runs, args.campaign_seed, args.json);
        }
        return run_campaign(&scenario, runs, args.campaign_seed, args.json);
    }
    if !args.controller.is_empty() {
        return run_controller(scenario, args);
    }
    let faults = Faults::parse(&args.faults, scenario.seed)?;
    let time = match args.speed {
        // Real time 1e-300 times the wall clock never gets anywhere, and
        // its durations overflowed (a panic).
        Some(speed) => TimeMode::Real {
            speed: limits::within("--speed", speed, 0.01, 1000.0, "times real time")
                .map_err(anyhow::Error::msg)?,
        },
        None => TimeMode::Virtual,
    };
    let sim = SimCell::new(scenario, time);
    let cfg = DeviceConfig {
        faults,
        watchdog_ms: args.watchdog_ms,
        ..DeviceConfig::default()
    };
    let device = spawn_pty(&sim, cfg).context("cannot open a pseudo-terminal")?;
    let mut out = std::io::stdout().lock();
    writeln!(out, "device: {}", device.port)?;
    if let Some(a) = &device.analyzer_port {
        writeln!(out, "analyzer: {a}")?;
    }
    out.flush()?;
    drop(out);
    let start = Instant::now();
    loop {
        std::thread::sleep(Duration::from_millis(50));
        if device.ended().is_some() {
            break;
        }
        if args
            .max_s
            .is_some_and(|m| start.elapsed().as_secs_f64() >= m)
        {
            break;
        }
    }
    outln!("{}", serde_json::to_string(&device.counters())?)?;
    Ok(())
}

/// `--controller`: the V+ program in the interpreter behind the pty.
fn run_controller(scenario: crate::sim::Scenario, args: &SimDeviceArgs) -> anyhow::Result<()> {
    use crate::files::input::{MAX_INPUT_BYTES, read_text_limited};
    use crate::sim::vplus::{VplusDeviceConfig, spawn_vplus_pty};
    let speed = args.speed.unwrap_or(1.0);
    anyhow::ensure!(
        speed > 0.0 && speed <= 100.0,
        "--speed {speed}: the controller runs at 0 < speed <= 100 times real time"
    );
    let mut files = Vec::new();
    for p in &args.controller {
        let text = read_text_limited(p, MAX_INPUT_BYTES)
            .with_context(|| format!("cannot read the controller program {}", p.display()))?;
        files.push((p.display().to_string(), text));
    }
    let sim = SimCell::new(scenario, TimeMode::Virtual);
    anyhow::ensure!(
        (1..=10_000).contains(&args.statement_us),
        "--statement-us {}: between 1 and 10000 µs a step",
        args.statement_us
    );
    let mut cfg = VplusDeviceConfig {
        speed,
        ..VplusDeviceConfig::default()
    };
    cfg.interpreter.statement_us = args.statement_us;
    let device =
        spawn_vplus_pty(&sim, &files, &cfg).context("cannot start the controller program")?;
    outln!("device: {}", device.port)?;
    std::io::stdout().flush()?;
    let start = Instant::now();
    let mut printed = 0;
    loop {
        std::thread::sleep(Duration::from_millis(50));
        // The controller's terminal, on stderr.
        let lines: Vec<String> = crate::sim::lock(&device.terminal)[printed..].to_vec();
        printed += lines.len();
        for l in lines {
            eprintln!("controller: {l}");
        }
        if args
            .max_s
            .is_some_and(|m| start.elapsed().as_secs_f64() >= m)
        {
            break;
        }
    }
    let states: Vec<String> = crate::sim::lock(&device.tasks)
        .iter()
        .map(|s| format!("{s:?}"))
        .collect();
    outln!("{}", serde_json::json!({ "tasks": states }))?;
    Ok(())
}

fn run_campaign(
    scenario: &crate::sim::Scenario,
    runs: usize,
    seed0: u64,
    json: bool,
) -> anyhow::Result<()> {
    use crate::sim::device::campaign::{FaultKind, campaign};
    let results = campaign(scenario, &FaultKind::ALL, runs, seed0);
    if json {
        let all: Vec<_> = results.iter().flat_map(|(_, r)| r.iter()).collect();
        outln!("{}", serde_json::to_string_pretty(&all)?)?;
        return Ok(());
    }
    outln!(
        "| fault | runs | struck | recovered | clear error | unclear | robot stopped | executed twice | journal intact | errors |"
    )?;
    outln!("|---|---|---|---|---|---|---|---|---|---|")?;
    let mut ok = true;
    for (s, _) in &results {
        ok &= s.all_hold();
        let errors: Vec<String> = s.errors.iter().map(|(k, v)| format!("{k} {v}")).collect();
        outln!(
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |",
            s.kind,
            s.runs,
            s.struck,
            s.recovered,
            s.clear_errors,
            s.unclear_errors,
            s.robot_stopped,
            s.executed_twice,
            s.journal_intact,
            errors.join(", ")
        )?;
    }
    anyhow::ensure!(ok, "some runs broke a rule (see the table)");
    Ok(())
}

fn run_teach_campaign(
    scenario: &crate::sim::Scenario,
    runs: usize,
    seed0: u64,
    json: bool,
) -> anyhow::Result<()> {
    use crate::sim::device::campaign::{FaultKind, RunOutcome, run_teach_one};
    let dir = std::env::temp_dir().join(format!("seampilot-teach-campaign-{}", std::process::id()));
    std::fs::create_dir_all(&dir).with_context(|| {
        format!(
            "cannot make a directory for the journals: {}",
            dir.display()
        )
    })?;
    let mut all = Vec::new();
    if !json {
        outln!(
            "| fault | runs | recovered | clear error | unclear | robot stopped | executed twice | journal intact | locations journalled | errors |"
        )?;
        outln!("|---|---|---|---|---|---|---|---|---|---|")?;
    }
    let mut ok = true;
    for kind in FaultKind::ALL {
        let mut rows = Vec::new();
        for i in 0..runs as u64 {
            let j = dir.join(format!("{}-{i}.journal.jsonl", kind.name()));
            rows.push(run_teach_one(scenario, kind, seed0 + i, &j));
            let _ = std::fs::remove_file(&j);
        }
        ok &= rows
            .iter()
            .all(crate::sim::device::campaign::TeachRun::holds);
        if !json {
            let count = |f: &dyn Fn(&crate::sim::device::campaign::TeachRun) -> bool| {
                rows.iter().filter(|r| f(r)).count()
            };
            let mut errors = std::collections::BTreeMap::<String, usize>::new();
            for r in &rows {
                if let RunOutcome::ClearError { category, .. } = &r.outcome {
                    *errors.entry(category.clone()).or_default() += 1;
                }
            }
            let errors: Vec<String> = errors.iter().map(|(k, v)| format!("{k} {v}")).collect();
            outln!(
                "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |",
                kind.name(),
                rows.len(),
                count(&|r| r.outcome == RunOutcome::Recovered),
                count(&|r| matches!(r.outcome, RunOutcome::ClearError { .. })),
                count(&|r| matches!(r.outcome, RunOutcome::UnclearError { .. })),
                count(&|r| r.robot_stopped),
                count(&|r| r.max_executions > 1),
                count(&|r| r.journal_problem.is_none()),
                rows.iter().map(|r| r.journalled).sum::<usize>(),
                errors.join(", ")
            )?;
        }
        all.extend(rows);
    }
    let _ = std::fs::remove_dir(&dir);
    if json {
        outln!("{}", serde_json::to_string_pretty(&all)?)?;
    }
    anyhow::ensure!(ok, "some runs broke a rule (see the table)");
    Ok(())
}
