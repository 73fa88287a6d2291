//! Typed changes to a validated scenario's noise, for the tests, sweeps and
//! campaigns that run a shipped cell with another noise model: a preset
//! ([`Scenario::with_noise_preset`], [`Scenario::without_noise`]) or some of
//! the numbers ([`Scenario::with_noise`], checked as the file's `[noise]`
//! keys are). No TOML text is edited. The other parts of a scenario (tools,
//! laser, seed, workpieces) are public fields and are set directly.

use super::parse::ScenarioError;
use super::spec::{Noise, NoisePreset, Scenario};

/// Some of the noise model's numbers; `None` leaves one as it is. The same
/// keys, units and meaning as the file's `[noise]` table (without `preset`).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct NoiseOverride {
    /// Robot position error per axis per move, 1σ (µm).
    pub robot_um: Option<f64>,
    /// Robot orientation error per axis per move, 1σ (deg).
    pub robot_rot_deg: Option<f64>,
    /// Sensor ys and zs noise, 1σ (µm).
    pub sensor_um: Option<f64>,
    /// Sensor ρs noise, 1σ (deg).
    pub rho_deg: Option<f64>,
    /// Systematic link-length errors of the true arm, 1σ (µm).
    pub kinematic_um: Option<f64>,
    /// Systematic joint-offset errors of the true arm, 1σ (deg).
    pub kinematic_deg: Option<f64>,
    /// Beam analyzer diameter noise, 1σ (% of the diameter).
    pub analyzer_diameter_pct: Option<f64>,
    /// Beam analyzer centroid noise, 1σ (µm).
    pub analyzer_centroid_um: Option<f64>,
}

/// The largest value of each noise number, in the order of
/// [`NoiseOverride::entries`]: ten times the worst a cell has (a 10 mm robot
/// error, 10°, a 30° ρs noise, the diameter's whole size). Past these the
/// simulation measures nothing, and 1e308 overflowed its draws.
pub(super) const NOISE_MAX: [f64; 8] = [
    10_000.0, 10.0, 10_000.0, 30.0, 10_000.0, 10.0, 100.0, 10_000.0,
];

impl NoiseOverride {
    /// Each number with its key in a scenario file (`noise.robot_um`), in the
    /// order of [`Noise::slots_mut`] (and of [`NOISE_MAX`]).
    pub(super) fn entries(&self) -> [(&'static str, Option<f64>); 8] {
        [
            ("noise.robot_um", self.robot_um),
            ("noise.robot_rot_deg", self.robot_rot_deg),
            ("noise.sensor_um", self.sensor_um),
            ("noise.rho_deg", self.rho_deg),
            ("noise.kinematic_um", self.kinematic_um),
            ("noise.kinematic_deg", self.kinematic_deg),
            ("noise.analyzer_diameter_pct", self.analyzer_diameter_pct),
            ("noise.analyzer_centroid_um", self.analyzer_centroid_um),
        ]
    }
}

impl Noise {
    /// The numbers, in the order of [`NoiseOverride::entries`].
    fn slots_mut(&mut self) -> [&mut f64; 8] {
        [
            &mut self.robot_um,
            &mut self.robot_rot_deg,
            &mut self.sensor_um,
            &mut self.rho_deg,
            &mut self.kinematic_um,
            &mut self.kinematic_deg,
            &mut self.analyzer_diameter_pct,
            &mut self.analyzer_centroid_um,
        ]
    }

    /// These numbers with the given ones in their place, unchecked (the
    /// caller has checked them: the file's validation, or
    /// [`Scenario::with_noise`]).
    pub(super) fn overridden(mut self, over: &NoiseOverride) -> Self {
        for (slot, (_, v)) in self.slots_mut().into_iter().zip(over.entries()) {
            if let Some(v) = v {
                *slot = v;
            }
        }
        self
    }
}

impl Scenario {
    /// This scenario with the noise model of `preset`, as if its file named
    /// that preset and no other `[noise]` key.
    #[must_use]
    pub fn with_noise_preset(mut self, preset: NoisePreset) -> Self {
        self.noise = Noise::preset(preset);
        self
    }

    /// This scenario with exact geometry: no noise, no kinematic error
    /// ([`NoisePreset::None`]).
    #[must_use]
    pub fn without_noise(self) -> Self {
        self.with_noise_preset(NoisePreset::None)
    }

    /// This scenario with some of its noise numbers replaced, each checked
    /// as the file's `[noise]` keys are (zero or a positive, finite number).
    ///
    /// # Errors
    /// A negative or non-finite number, named by its key (`noise.robot_um`).
    pub fn with_noise(mut self, over: NoiseOverride) -> Result<Self, ScenarioError> {
        for ((key, v), max) in over.entries().into_iter().zip(NOISE_MAX) {
            if let Some(v) = v
                && !(v >= 0.0 && v <= max)
            {
                return Err(ScenarioError::Invalid {
                    path: self.source.clone(),
                    line: None,
                    key: Some(key.to_owned()),
                    message: format!("expected zero or a positive number up to {max}, got {v}"),
                });
            }
        }
        self.noise = self.noise.overridden(&over);
        Ok(self)
    }
}

#[cfg(test)]
#[allow(clippy::float_cmp)] // exact: the numbers are copied, never computed
mod tests {
    use super::*;
    use crate::sim::scenario::SHIPPED;

    /// The paper scenario read from its text with `[noise]` as given.
    fn paper_with_noise_table(table: &str) -> Scenario {
        let line = "preset = \"paper\"";
        assert!(
            SHIPPED[0].1.contains(line),
            "the paper scenario names its preset"
        );
        let text = SHIPPED[0].1.replacen(line, table, 1);
        Scenario::from_str_at(&text, "assets/scenarios/paper.toml", None).expect("valid")
    }

    #[test]
    fn a_preset_gives_what_the_file_naming_it_gives() {
        for (preset, name) in [
            (NoisePreset::None, "none"),
            (NoisePreset::Paper, "paper"),
            (NoisePreset::Realistic, "realistic"),
        ] {
            let typed = Scenario::paper().expect("paper").with_noise_preset(preset);
            let read = paper_with_noise_table(&format!("preset = \"{name}\""));
            assert_eq!(typed.noise, Noise::preset(preset));
            // Everything else is the file's, to the last field.
            assert_eq!(format!("{typed:?}"), format!("{read:?}"), "{name}");
        }
    }

    #[test]
    fn without_noise_is_the_none_preset_and_keeps_the_rest() {
        let paper = Scenario::paper().expect("paper");
        let exact = paper.clone().without_noise();
        assert_eq!(exact.noise, Noise::preset(NoisePreset::None));
        assert_eq!(exact.noise.robot_um, 0.0);
        assert_eq!(exact.noise.sensor_um, 0.0);
        assert_eq!(exact.seed, paper.seed);
        assert_eq!(exact.sensor_tool, paper.sensor_tool);
        assert_eq!(exact.laser_tool, paper.laser_tool);
        assert_eq!(exact.workpieces.len(), paper.workpieces.len());
    }

    #[test]
    fn an_override_changes_only_its_numbers_as_the_files_keys_do() {
        let typed = Scenario::paper()
            .expect("paper")
            .with_noise(NoiseOverride {
                robot_um: Some(10.0),
                rho_deg: Some(0.0),
                analyzer_centroid_um: Some(1.5),
                ..NoiseOverride::default()
            })
            .expect("valid numbers");
        let read = paper_with_noise_table(
            "preset = \"paper\"\nrobot_um = 10.0\nrho_deg = 0.0\nanalyzer_centroid_um = 1.5",
        );
        assert_eq!(typed.noise, read.noise);
        let paper = Noise::preset(NoisePreset::Paper);
        assert_eq!(typed.noise.robot_um, 10.0);
        assert_eq!(typed.noise.sensor_um, paper.sensor_um);
        assert_eq!(
            typed.noise.analyzer_diameter_pct,
            paper.analyzer_diameter_pct
        );
        assert_eq!(typed.noise.preset, NoisePreset::Paper);
        // No override: nothing changes.
        let same = Scenario::paper()
            .expect("paper")
            .with_noise(NoiseOverride::default())
            .expect("valid");
        assert_eq!(same.noise, paper);
    }

    #[test]
    fn a_negative_or_non_finite_number_is_refused_by_its_key() {
        for (over, key) in [
            (
                NoiseOverride {
                    sensor_um: Some(-1.0),
                    ..NoiseOverride::default()
                },
                "noise.sensor_um",
            ),
            (
                NoiseOverride {
                    kinematic_deg: Some(f64::NAN),
                    ..NoiseOverride::default()
                },
                "noise.kinematic_deg",
            ),
            (
                NoiseOverride {
                    robot_rot_deg: Some(f64::INFINITY),
                    ..NoiseOverride::default()
                },
                "noise.robot_rot_deg",
            ),
        ] {
            let e = Scenario::paper()
                .expect("paper")
                .with_noise(over)
                .expect_err("refused")
                .to_string();
            assert!(
                e.contains(key) && e.contains("expected zero or a positive number"),
                "{e}"
            );
            assert!(e.contains("assets/scenarios/paper.toml"), "{e}");
        }
    }
}
