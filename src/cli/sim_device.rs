//! `seampilot sim-device`: the simulated controller on a pseudo-terminal.
//! Prints `device: /dev/pts/N` on its first line (and `analyzer: /dev/pts/M`
//! when the scenario has a beam analyzer), then serves the protocol of
//! `docs/protocol.md` from the simulator until it is stopped.

use std::io::Write as _;
use std::time::{Duration, Instant};

use anyhow::Context;
use clap::Args;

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
    /// enable-off-at-s=T, seed=N (default: the scenario's seed).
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
}

/// Run `seampilot sim-device`.
pub fn run(args: &SimDeviceArgs) -> anyhow::Result<()> {
    let mut scenario = super::common::load_scenario(&args.scenario)?;
    if let Some(s) = args.seed {
        scenario.seed = s;
    }
    let faults = Faults::parse(&args.faults, scenario.seed)?;
    let time = match args.speed {
        Some(speed) if speed > 0.0 && speed.is_finite() => TimeMode::Real { speed },
        Some(speed) => anyhow::bail!("--speed {speed}: must be a positive number"),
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
    println!("{}", serde_json::to_string(&device.counters())?);
    Ok(())
}
