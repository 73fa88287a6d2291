//! The sweep on the command line: its arguments, the text table, the JSON,
//! and the files that let a failure be rerun — the placed scenario as a
//! scenario file (and a replay's taught path as a path file) in the
//! `--keep` folder, with the `seampilot` commands that rerun the procedure
//! from them, and the `--only K` rerun of the same seeded sweep.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use anyhow::Context as _;
use clap::Args;

use super::runs::{REPLAY_SPEED_MM_S, TEACH_STEP_MM};
use super::{
    Job, Method, NoiseChoice, Placements, Procedure, SweepConfig, SweepReport, SweepSummary,
};
use crate::cli::common::load_scenario;

/// Arguments of `seampilot workspace-sweep`.
#[derive(Debug, Clone, Args)]
pub struct SweepArgs {
    /// The scenario whose cell is swept (its parts are moved).
    #[arg(long, default_value = "paper")]
    pub scenario: String,
    /// `tcp`, `focus`, `timing`, `teach`, `replay`, or `all` (every
    /// procedure with every method at each placement).
    #[arg(long, default_value = "tcp")]
    pub procedure: String,
    /// `paper` or `best` (tcp, focus); `paper`, `best` or `move` (teach, and
    /// replay of what that teach taught).
    #[arg(long, default_value = "best")]
    pub method: String,
    /// `full`: the whole reach (radius 350…850 mm, any azimuth, z −700…−100
    /// mm, any yaw, tilts ±8°) with every part of the cell in place; `front`:
    /// the old grid or box, one part. Default: `full`, or `front` with
    /// `--sample`/`--random`.
    #[arg(long, value_parser = ["full", "front"])]
    pub volume: Option<String>,
    /// Placements of the whole reach.
    #[arg(long, default_value_t = 50)]
    pub placements: usize,
    /// Front box: a seeded random sample of this many grid placements.
    #[arg(long)]
    pub sample: Option<usize>,
    /// Front box: this many placements drawn uniformly (seeded) over the
    /// grid's box (x 400…850, y −350…350, z −500…−100 mm, any yaw).
    #[arg(long)]
    pub random: Option<usize>,
    /// Seed of the placements (and of each placement's noise).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// The noise: `none`, `paper` or `scenario` (its file's). Default:
    /// `paper` for the whole reach, `none` for the front box.
    #[arg(long, value_enum)]
    pub noise: Option<NoiseChoice>,
    /// Rerun only placement K (0-based) of the same seeded sweep.
    #[arg(long, value_name = "K")]
    pub only: Option<usize>,
    /// Keep each failure's scenario file (and a replay's path file) here.
    #[arg(long, value_name = "DIR", default_value = "target/workspace-sweep")]
    pub keep: PathBuf,
    /// Print the result as JSON (one job: its summary; `all`: every job's).
    #[arg(long)]
    pub json: bool,
}

impl SweepArgs {
    /// The sweep these arguments ask for.
    ///
    /// # Errors
    /// An unknown procedure or method, front-box options with `--volume full`.
    pub fn config(&self) -> anyhow::Result<SweepConfig> {
        let front_options = self.sample.is_some() || self.random.is_some();
        let full = match self.volume.as_deref() {
            Some("full") if front_options => {
                anyhow::bail!("--sample and --random draw over the front box: use --volume front")
            }
            Some("full") => true,
            Some(_) => false,
            None => !front_options,
        };
        let placements = if full {
            Placements::Full(self.placements)
        } else if let Some(n) = self.random {
            Placements::FrontRandom(n)
        } else {
            Placements::FrontGrid(self.sample)
        };
        Ok(SweepConfig {
            placements,
            jobs: Job::parse(&self.procedure, &self.method)?,
            noise: self.noise.unwrap_or(if full {
                NoiseChoice::Paper
            } else {
                NoiseChoice::None
            }),
            seed: self.seed,
            only: self.only,
            keep: Some(self.keep.clone()),
            progress: !self.json,
        })
    }

    /// The command line of this sweep, for `--only` reruns.
    fn command(&self, cfg: &SweepConfig) -> String {
        let mut c = format!(
            "seampilot workspace-sweep --scenario {} --volume {}",
            self.scenario,
            if matches!(cfg.placements, Placements::Full(_)) {
                "full"
            } else {
                "front"
            }
        );
        match cfg.placements {
            Placements::Full(n) => write!(c, " --placements {n}").ok(),
            Placements::FrontRandom(n) => write!(c, " --random {n}").ok(),
            Placements::FrontGrid(Some(n)) => write!(c, " --sample {n}").ok(),
            Placements::FrontGrid(None) => None,
        };
        let noise = match cfg.noise {
            NoiseChoice::None => "none",
            NoiseChoice::Paper => "paper",
            NoiseChoice::Scenario => "scenario",
        };
        write!(c, " --seed {} --noise {noise}", cfg.seed).ok();
        c
    }
}

/// The cause's first words with every number as `#`: failures grouped by
/// them, so that one cause at many poses counts once.
#[must_use]
pub fn cause_key(cause: &str) -> String {
    let head = cause.split(": ").take(3).collect::<Vec<_>>().join(": ");
    let chars: Vec<char> = head.chars().collect();
    let mut out = String::new();
    let mut i = 0;
    while i < chars.len() {
        if chars[i].is_ascii_digit() {
            // Digits and the points between them: one number.
            while i < chars.len()
                && (chars[i].is_ascii_digit()
                    || (chars[i] == '.' && chars.get(i + 1).is_some_and(char::is_ascii_digit)))
            {
                i += 1;
            }
            if out.ends_with('-') {
                out.pop();
            }
            out.push('#');
            continue;
        }
        out.push(chars[i]);
        i += 1;
    }
    out.chars().take(160).collect()
}

/// The commands that rerun `job` from its kept scenario file (and path file).
#[must_use]
pub fn reproduce_commands(
    job: Job,
    scenario: &Path,
    path: Option<&Path>,
    tool: Option<&Path>,
) -> Vec<String> {
    let f = scenario.display();
    let method = job.method_name();
    // The sensor tool (and clock) the calibrations before it gave.
    let t = tool.map_or_else(String::new, |t| format!(" --sensor-tool {}", t.display()));
    match job.procedure {
        Procedure::Tcp => vec![format!(
            "seampilot calibrate-tcp --scenario {f} --method {method} --no-verify"
        )],
        Procedure::Focus => vec![format!(
            "seampilot calibrate-focus --scenario {f} --method {method} --skip-sensor"
        )],
        Procedure::Timing => vec![format!("seampilot calibrate-timing --scenario {f}")],
        Procedure::Teach => vec![format!(
            "seampilot teach --scenario {f}{t} --method {method} --step-mm {TEACH_STEP_MM}"
        )],
        Procedure::Replay => {
            let on_the_move = if job.method == Method::Move {
                format!(" --on-the-move {REPLAY_SPEED_MM_S}")
            } else {
                String::new()
            };
            let p = path.map_or_else(|| "PATH.path.json".to_owned(), |p| p.display().to_string());
            vec![
                format!("seampilot replay --scenario {f}{t} --path {p}{on_the_move}"),
                format!(
                    "(the path was taught there by: seampilot teach --scenario {f}{t} --method {method} --step-mm {TEACH_STEP_MM})"
                ),
            ]
        }
    }
}

/// Write a failure's scenario text (and a replay's path) into `dir` as
/// `STEM.toml` (and a replay's path text as `STEM-replay-M.path.json`);
/// the commands that rerun it.
///
/// # Errors
/// The folder or a file cannot be written.
pub fn keep_failure(
    dir: &Path,
    stem: &str,
    job: Job,
    scenario_text: &str,
    path_text: Option<&str>,
    tool: Option<&crate::files::tool::ToolFile>,
) -> anyhow::Result<Vec<String>> {
    std::fs::create_dir_all(dir).with_context(|| format!("--keep: {}", dir.display()))?;
    let file = dir.join(format!("{stem}.toml"));
    std::fs::write(&file, scenario_text).with_context(|| format!("{}", file.display()))?;
    let path_file = match path_text {
        Some(text) => {
            let f = dir.join(format!("{stem}-replay-{}.path.json", job.method_name()));
            std::fs::write(&f, text).with_context(|| format!("{}", f.display()))?;
            Some(f)
        }
        None => None,
    };
    let tool_file = match tool {
        Some(t) => {
            let f = dir.join(format!("{stem}-sensor.tool.json"));
            t.save(&f).with_context(|| format!("{}", f.display()))?;
            Some(f)
        }
        None => None,
    };
    Ok(reproduce_commands(
        job,
        &file,
        path_file.as_deref(),
        tool_file.as_deref(),
    ))
}

/// One line on stderr after placement `k`: what each job did there.
pub fn progress_line(k: usize, jobs: &[Job], results: &[Vec<super::PlacementResult>]) {
    let mut line = format!("placement {k}:");
    for (job, r) in jobs.iter().zip(results) {
        if let Some(last) = r.last() {
            write!(
                line,
                " {}/{} {};",
                job.procedure_name(),
                job.method_name(),
                last.outcome
            )
            .ok();
        }
    }
    eprintln!("{line}");
}

/// The table of every job: one row each.
fn table(report: &SweepReport) -> String {
    let mut out = String::new();
    writeln!(
        out,
        "| procedure | method | placements | ok | refused up front | of them at the start pose | failed part way | edge of reach | replay: no path | comfortable / of them ok | replay verdict FAIL |"
    )
    .ok();
    writeln!(out, "|---|---|---|---|---|---|---|---|---|---|---|").ok();
    let dash = |n: usize, applies: bool| if applies { n.to_string() } else { "—".into() };
    for s in &report.sweeps {
        let teach = s.procedure == "teach";
        let replay = s.procedure == "replay";
        writeln!(
            out,
            "| {} | {} | {} | {} | {} | {} | **{}** | {} | {} | {} / {} | {} |",
            s.procedure,
            s.method,
            s.placements,
            s.ok,
            s.refused,
            s.refused_at_start,
            s.failed,
            dash(s.edge_of_reach, teach),
            dash(s.no_path, replay),
            s.comfortable,
            s.comfortable_ok,
            dash(s.verdict_failed, replay),
        )
        .ok();
    }
    out
}

/// A job's failures and, for one job, every run.
fn details(s: &SweepSummary, every_run: bool) -> String {
    let mut out = String::new();
    for (cause, n) in &s.failures_by_cause {
        writeln!(out, "  {}/{} failed ×{n}: {cause}", s.procedure, s.method).ok();
    }
    for r in s.results.iter().filter(|r| r.outcome == "failed") {
        writeln!(
            out,
            "  run {} {}/{} failed part way ({} moves): {}",
            r.run,
            s.procedure,
            s.method,
            r.moves,
            r.cause.as_deref().unwrap_or("")
        )
        .ok();
        for c in r.reproduce.iter().flatten() {
            writeln!(out, "      {c}").ok();
        }
    }
    if every_run {
        for r in &s.results {
            writeln!(
                out,
                "  run {:>3} {} {:<13} {}",
                r.run,
                if r.comfortable {
                    "comfortable"
                } else {
                    "tight      "
                },
                r.outcome,
                r.cause.as_deref().unwrap_or("")
            )
            .ok();
        }
    }
    out
}

/// Run `seampilot workspace-sweep`.
///
/// # Errors
/// As [`super::sweep`], and standard output.
pub fn run(a: &SweepArgs) -> anyhow::Result<()> {
    let sc = load_scenario(&a.scenario)?;
    let cfg = a.config()?;
    let mut report = super::sweep(&sc, &cfg)?;
    let command = a.command(&cfg);
    for s in &mut report.sweeps {
        let (p, m) = (s.procedure.clone(), s.method.clone());
        for r in s.results.iter_mut().filter(|r| r.outcome == "failed") {
            r.reproduce.get_or_insert_with(Vec::new).push(format!(
                "{command} --procedure {p} --method {m} --only {}",
                r.run
            ));
        }
    }
    if a.json {
        match report.sweeps.as_slice() {
            [one] => outln!("{}", serde_json::to_string(one)?)?,
            _ => outln!("{}", serde_json::to_string(&report)?)?,
        }
        return Ok(());
    }
    let mut out = String::new();
    writeln!(
        out,
        "workspace sweep: volume {}, noise {:?}, seed {}{}",
        report.volume,
        report.noise,
        report.seed,
        report
            .bounds
            .map(|b| format!(
                " (part centres at radius {:.0}…{:.0} mm, z {:.0}…{:.0} mm, any yaw, tilts ±{:.0}°; plates, analyzer and seam together)",
                b.radius_mm[0], b.radius_mm[1], b.z_mm[0], b.z_mm[1], b.tilt_deg
            ))
            .unwrap_or_default()
    )
    .ok();
    out.push_str(&table(&report));
    let one = report.sweeps.len() == 1;
    for s in &report.sweeps {
        out.push_str(&details(s, one));
    }
    out!("{out}")?;
    Ok(())
}
