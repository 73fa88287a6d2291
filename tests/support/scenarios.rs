//! Scenarios for the tests: the shipped ones by name with a noise preset set
//! through the typed API ([`Scenario::with_noise_preset`]), never by editing
//! their TOML text; and, for what takes only a path (the GUI's connection),
//! a shipped scenario written to a file with its preset.
#![allow(dead_code)] // each test crate uses a part

use std::path::{Path, PathBuf};

pub use seampilot::sim::NoisePreset;
use seampilot::sim::Scenario;
use seampilot::sim::scenario::{Noise, SHIPPED};

/// A shipped scenario (`paper`, `sine.toml`) with the noise of `preset`.
pub fn shipped(name: &str, preset: NoisePreset) -> Scenario {
    Scenario::shipped(name)
        .unwrap_or_else(|e| panic!("the shipped scenario {name}: {e}"))
        .with_noise_preset(preset)
}

/// The paper's cell with the noise of `preset`.
pub fn paper(preset: NoisePreset) -> Scenario {
    shipped("paper.toml", preset)
}

/// The paper's cell without noise: exact geometry.
pub fn exact_paper() -> Scenario {
    paper(NoisePreset::None)
}

/// The text of a shipped scenario, by file name or stem.
pub fn shipped_text(name: &str) -> &'static str {
    SHIPPED
        .iter()
        .find(|(f, _)| *f == name || f.trim_end_matches(".toml") == name)
        .unwrap_or_else(|| panic!("no shipped scenario {name}"))
        .1
}

/// A shipped scenario as a file in `dir` with the noise of `preset`, for
/// what is given a path. The one place the tests edit scenario text: the
/// file names its preset in `[noise]`, and the file read back must give
/// the typed preset's numbers.
pub fn shipped_file(dir: &Path, name: &str, preset: NoisePreset) -> PathBuf {
    let word = match preset {
        NoisePreset::None => "none",
        NoisePreset::Paper => "paper",
        NoisePreset::Realistic => "realistic",
    };
    let text = shipped_text(name);
    let line = "preset = \"paper\"";
    assert!(text.contains(line), "{name} names its preset");
    let stem = name.trim_end_matches(".toml");
    let path = dir.join(format!("{stem}-{word}.toml"));
    std::fs::write(
        &path,
        text.replacen(line, &format!("preset = \"{word}\""), 1),
    )
    .expect("write the scenario");
    let back = Scenario::from_file(&path).expect("the written scenario reads");
    assert_eq!(back.noise, Noise::preset(preset));
    path
}
