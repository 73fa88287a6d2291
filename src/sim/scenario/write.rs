//! Writing a validated [`Scenario`] back as scenario text (TOML, the format
//! of `docs/scenarios.md`): every table and key written out in full — the
//! noise and timing numbers after their presets, every frame as six numbers
//! `[x, y, z, yaw, pitch, roll]` — so that the text needs no defaults and
//! loads back to the same cell. Numbers are written in Rust's shortest
//! round-trip form, so a number read back is the number written.
//!
//! A frame goes through `decompose` and `trans` on the way, which may move
//! its last bit: a caller that must reproduce a run exactly runs the
//! scenario *read back from the text* and keeps the text (the workspace
//! sweep does).

use std::fmt::Write as _;

use super::spec::{NoisePreset, Scenario};
use crate::geometry::{Location, RobotModel};
use crate::sim::workpiece::{SeamShape, Workpiece};

/// A scenario that cannot be written as scenario text.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ScenarioWriteError {
    /// A value the file format cannot hold.
    #[error("cannot write `{key}` as scenario text: {why}")]
    Unwritable {
        /// The key in the file (`robot.model`, `workpiece[2].frame`).
        key: String,
        /// Why not.
        why: String,
    },
}

/// A number in the shortest form that reads back to the same `f64`.
fn num(key: &str, v: f64) -> Result<String, ScenarioWriteError> {
    if v.is_finite() {
        // Debug keeps a `.0` or an exponent: always a TOML float.
        Ok(format!("{v:?}"))
    } else {
        Err(ScenarioWriteError::Unwritable {
            key: key.to_owned(),
            why: format!("{v} is not a finite number"),
        })
    }
}

/// `[a, b, …]` of numbers.
fn nums(key: &str, v: &[f64]) -> Result<String, ScenarioWriteError> {
    let parts: Result<Vec<String>, _> = v.iter().map(|x| num(key, *x)).collect();
    Ok(format!("[{}]", parts?.join(", ")))
}

fn frame(key: &str, l: &Location) -> Result<String, ScenarioWriteError> {
    nums(key, &l.to_array())
}

/// A quoted, escaped TOML string.
fn string(s: &str) -> String {
    toml::Value::String(s.to_owned()).to_string()
}

/// Lines `key = number` for each pair, under the current table.
fn keys(out: &mut String, table: &str, pairs: &[(&str, f64)]) -> Result<(), ScenarioWriteError> {
    for (k, v) in pairs {
        writeln!(out, "{k} = {}", num(&format!("{table}.{k}"), *v)?).ok();
    }
    Ok(())
}

impl Scenario {
    /// This scenario as scenario text that [`Scenario::from_str_at`] reads
    /// back to the same cell (its `source` aside: that is where it is read
    /// from).
    ///
    /// # Errors
    /// A robot model other than the built-in RX90 (a file's path is not
    /// kept), or a number that is not finite.
    pub fn to_toml(&self) -> Result<String, ScenarioWriteError> {
        let mut out = String::new();
        writeln!(out, "name = {}", string(&self.name)).ok();
        writeln!(out, "description = {}", string(&self.description)).ok();
        writeln!(out, "seed = {}", self.seed).ok();
        self.write_noise(&mut out)?;
        self.write_robot(&mut out)?;
        self.write_devices(&mut out)?;
        self.write_safety_and_timing(&mut out)?;
        self.write_start(&mut out)?;
        for (i, w) in self.workpieces.iter().enumerate() {
            write_workpiece(&mut out, i, w)?;
        }
        Ok(out)
    }

    fn write_noise(&self, out: &mut String) -> Result<(), ScenarioWriteError> {
        let n = &self.noise;
        let preset = match n.preset {
            NoisePreset::None => "none",
            NoisePreset::Paper => "paper",
            NoisePreset::Realistic => "realistic",
        };
        writeln!(out, "\n[noise]\npreset = \"{preset}\"").ok();
        keys(
            out,
            "noise",
            &[
                ("robot_um", n.robot_um),
                ("robot_rot_deg", n.robot_rot_deg),
                ("sensor_um", n.sensor_um),
                ("rho_deg", n.rho_deg),
                ("kinematic_um", n.kinematic_um),
                ("kinematic_deg", n.kinematic_deg),
                ("analyzer_diameter_pct", n.analyzer_diameter_pct),
                ("analyzer_centroid_um", n.analyzer_centroid_um),
            ],
        )
    }

    fn write_robot(&self, out: &mut String) -> Result<(), ScenarioWriteError> {
        let r = &self.robot;
        if r.model != RobotModel::rx90() {
            return Err(ScenarioWriteError::Unwritable {
                key: "robot.model".into(),
                why: format!(
                    "the model \"{}\" came from a file, and its path is not kept",
                    r.model.name
                ),
            });
        }
        writeln!(out, "\n[robot]\nmodel = \"rx90\"").ok();
        if let Some(q) = &r.start_joints {
            writeln!(out, "start_joints = {}", nums("robot.start_joints", q)?).ok();
        }
        keys(
            out,
            "robot",
            &[
                ("accel_mm_s2", r.accel_mm_s2),
                ("rot_speed_deg_s", r.rot_speed_deg_s),
                ("rot_accel_deg_s2", r.rot_accel_deg_s2),
                ("joint_accel_deg_s2", r.joint_accel_deg_s2),
                ("settle_s", r.settle_s),
            ],
        )
    }

    fn write_devices(&self, out: &mut String) -> Result<(), ScenarioWriteError> {
        let s = &self.sensor;
        writeln!(out, "\n[sensor]").ok();
        keys(
            out,
            "sensor",
            &[
                ("alpha_deg", s.info.alpha_deg),
                ("rate_hz", s.info.rate_hz),
                ("fov_y_mm", s.info.fov_y_mm),
                ("fov_z_mm", s.info.fov_z_mm),
                ("standoff_mm", s.standoff_mm),
                ("max_incidence_deg", s.max_incidence_deg),
            ],
        )?;
        for (table, t) in [
            ("sensor_tool", &self.sensor_tool),
            ("laser_tool", &self.laser_tool),
        ] {
            writeln!(out, "\n[{table}]").ok();
            writeln!(
                out,
                "assumed = {}",
                frame(&format!("{table}.assumed"), &t.assumed)?
            )
            .ok();
            writeln!(out, "true = {}", frame(&format!("{table}.true"), &t.truth)?).ok();
        }
        let l = &self.laser;
        writeln!(out, "\n[laser]").ok();
        keys(
            out,
            "laser",
            &[
                ("max_power_w", l.max_power_w),
                ("wavelength_nm", l.wavelength_nm),
                ("focus_diameter_um", l.focus_diameter_um),
                ("m2", l.m2),
                ("max_pulse_s", l.max_pulse_s),
                ("standoff_mm", l.standoff_mm),
            ],
        )?;
        if let Some(a) = &self.analyzer {
            writeln!(out, "\n[beam_analyzer]").ok();
            writeln!(out, "frame = {}", frame("beam_analyzer.frame", &a.frame)?).ok();
            keys(
                out,
                "beam_analyzer",
                &[
                    ("rated_power_w", a.rated_power_w),
                    ("half_aperture_mm", a.half_aperture_mm),
                    ("frame_time_s", a.frame_time_s),
                ],
            )?;
        }
        Ok(())
    }

    fn write_safety_and_timing(&self, out: &mut String) -> Result<(), ScenarioWriteError> {
        let s = &self.safety;
        writeln!(out, "\n[safety]").ok();
        writeln!(
            out,
            "workspace_min_mm = {}",
            nums("safety.workspace_min_mm", &s.workspace_min_mm)?
        )
        .ok();
        writeln!(
            out,
            "workspace_max_mm = {}",
            nums("safety.workspace_max_mm", &s.workspace_max_mm)?
        )
        .ok();
        keys(
            out,
            "safety",
            &[
                ("max_speed_mm_s", s.max_speed_mm_s),
                ("max_auto_step_mm", s.max_auto_step_mm),
                ("max_auto_rotation_deg", s.max_auto_rotation_deg),
                ("path_check_step_mm", s.path_check_step_mm),
                ("max_joint_jump_deg", s.max_joint_jump_deg),
            ],
        )?;
        let t = &self.timing;
        // Every value given: the preset only fills what is missing.
        writeln!(out, "\n[timing]\npreset = \"none\"").ok();
        keys(
            out,
            "timing",
            &[
                ("sensor_offset_ms", t.sensor_offset_ms),
                ("sensor_latency_ms", t.sensor_latency_ms),
                ("exposure_ms", t.exposure_ms),
                ("position_period_ms", t.position_period_ms),
                ("position_latency_ms", t.position_latency_ms),
                ("position_jitter_ms", t.position_jitter_ms),
                ("drift_ppm", t.drift_ppm),
            ],
        )
    }

    fn write_start(&self, out: &mut String) -> Result<(), ScenarioWriteError> {
        let s = &self.start;
        writeln!(out, "\n[start]").ok();
        for (k, f) in [
            ("calibration", &s.calibration),
            ("focus", &s.focus),
            ("teach", &s.teach),
        ] {
            if let Some(f) = f {
                writeln!(out, "{k} = {}", frame(&format!("start.{k}"), f)?).ok();
            }
        }
        if let Some(i) = s.teach_workpiece {
            // The file counts workpieces from 1.
            writeln!(out, "teach_workpiece = {}", i + 1).ok();
        }
        Ok(())
    }
}

/// One `[[workpiece]]` table: its kind, name, frame, gaps and shape keys.
fn write_workpiece(out: &mut String, i: usize, w: &Workpiece) -> Result<(), ScenarioWriteError> {
    let k = |name: &str| format!("workpiece[{}].{name}", i + 1);
    let kind = match &w.shape {
        SeamShape::CalibrationPlates { .. } => "calibration_plates",
        SeamShape::Line { .. } => "line",
        SeamShape::Arc { .. } => "arc",
        SeamShape::Sine { .. } => "sine",
        SeamShape::Polyline { .. } => "polyline",
        SeamShape::Helix { .. } => "helix",
    };
    writeln!(out, "\n[[workpiece]]\nkind = \"{kind}\"").ok();
    writeln!(out, "name = {}", string(&w.name)).ok();
    writeln!(out, "frame = {}", frame(&k("frame"), &w.frame)?).ok();
    if !w.gaps_mm.is_empty() {
        let gaps: Result<Vec<String>, _> = w.gaps_mm.iter().map(|g| nums(&k("gaps"), g)).collect();
        writeln!(out, "gaps = [{}]", gaps?.join(", ")).ok();
    }
    let pairs: Vec<(&str, f64)> = match &w.shape {
        SeamShape::CalibrationPlates {
            length,
            width,
            unevenness,
            unevenness_wavelength,
        } => vec![
            ("length", *length),
            ("width", *width),
            // The file gives it in µm, the simulator holds mm.
            ("unevenness_um", unevenness * 1e3),
            ("unevenness_wavelength", *unevenness_wavelength),
        ],
        SeamShape::Line { length } => vec![("length", *length)],
        SeamShape::Arc { radius, angle_deg } => {
            vec![("radius", *radius), ("angle_deg", *angle_deg)]
        }
        SeamShape::Sine {
            length,
            amplitude,
            wavelength,
        } => vec![
            ("length", *length),
            ("amplitude", *amplitude),
            ("wavelength", *wavelength),
        ],
        SeamShape::Polyline {
            points,
            corner_radius,
        } => {
            let pts: Result<Vec<String>, _> =
                points.iter().map(|p| nums(&k("points"), p)).collect();
            writeln!(out, "points = [{}]", pts?.join(", ")).ok();
            vec![("corner_radius", *corner_radius)]
        }
        SeamShape::Helix {
            radius,
            lead,
            length,
            start_deg,
        } => vec![
            ("radius", *radius),
            ("lead", *lead),
            ("length", *length),
            ("start_deg", *start_deg),
        ],
    };
    for (name, v) in pairs {
        writeln!(out, "{name} = {}", num(&k(name), v)?).ok();
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::scenario::SHIPPED;

    /// Everything but `source` (where it was read from).
    fn contents(sc: &Scenario) -> String {
        let mut s = sc.clone();
        s.source = String::new();
        format!("{s:?}")
    }

    #[test]
    fn every_shipped_scenario_reads_back_to_the_same_cell() {
        for (name, text) in SHIPPED {
            let sc = Scenario::from_str_at(text, name, None).expect("shipped");
            let written = sc.to_toml().expect("writable");
            let back = Scenario::from_str_at(&written, "written.toml", None)
                .unwrap_or_else(|e| panic!("{name}: {e}\n{written}"));
            // Written again, the text is a fixed point: the cell is the same.
            let again = back.to_toml().expect("writable");
            let third = Scenario::from_str_at(&again, "again.toml", None).expect("reads");
            assert_eq!(contents(&back), contents(&third), "{name}");
            assert_eq!(back.seed, sc.seed, "{name}");
            assert_eq!(back.noise, sc.noise, "{name}");
            assert_eq!(back.timing, sc.timing, "{name}");
            assert_eq!(back.safety, sc.safety, "{name}");
            assert_eq!(back.start.teach_workpiece, sc.start.teach_workpiece);
            assert_eq!(back.workpieces.len(), sc.workpieces.len(), "{name}");
            for (a, b) in back.workpieces.iter().zip(&sc.workpieces) {
                assert_eq!(a.shape, b.shape, "{name}");
                assert!(a.frame.approx_eq(&b.frame, 1e-9, 1e-12), "{name}");
            }
            assert!(
                back.sensor_tool
                    .truth
                    .approx_eq(&sc.sensor_tool.truth, 1e-9, 1e-12)
            );
        }
    }
}
