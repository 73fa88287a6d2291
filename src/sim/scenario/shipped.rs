//! The scenarios shipped in `assets/scenarios`, built into the binary, for
//! the GUI's picker, the command line's `--scenario NAME` and the tests.

use super::{Scenario, ScenarioError};

/// The shipped scenarios, by file name, for the GUI's picker and the tests.
pub const SHIPPED: &[(&str, &str)] = &[
    (
        "paper.toml",
        include_str!("../../../assets/scenarios/paper.toml"),
    ),
    (
        "helix.toml",
        include_str!("../../../assets/scenarios/helix.toml"),
    ),
    (
        "sine.toml",
        include_str!("../../../assets/scenarios/sine.toml"),
    ),
    (
        "arc.toml",
        include_str!("../../../assets/scenarios/arc.toml"),
    ),
    (
        "polyline.toml",
        include_str!("../../../assets/scenarios/polyline.toml"),
    ),
    (
        "gap.toml",
        include_str!("../../../assets/scenarios/gap.toml"),
    ),
    (
        "awkward.toml",
        include_str!("../../../assets/scenarios/awkward.toml"),
    ),
];

impl Scenario {
    /// One of the shipped scenarios, by file name (`paper.toml`).
    ///
    /// # Errors
    /// No such scenario, or (a bug) an invalid shipped file.
    pub fn shipped(name: &str) -> Result<Self, ScenarioError> {
        let (file, text) = SHIPPED
            .iter()
            .find(|(f, _)| *f == name || f.trim_end_matches(".toml") == name)
            .ok_or_else(|| ScenarioError::Invalid {
                path: name.to_owned(),
                line: None,
                key: None,
                message: format!(
                    "no shipped scenario of that name (shipped: {})",
                    SHIPPED.iter().map(|s| s.0).collect::<Vec<_>>().join(", ")
                ),
            })?;
        Self::from_str_at(text, &format!("assets/scenarios/{file}"), None)
    }

    /// The paper's cell (`assets/scenarios/paper.toml`).
    ///
    /// # Errors
    /// Only if the shipped file were broken (a test guards it).
    pub fn paper() -> Result<Self, ScenarioError> {
        Self::shipped("paper.toml")
    }
}
