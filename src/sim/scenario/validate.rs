//! Validating a read scenario file into a [`Scenario`]: every number in its
//! range, frames six finite numbers or a calculator expression, the robot
//! model, the safety limits, the workpieces within the robot's reach, the
//! start poses. Each refusal names its key and line (see `parse`).

use std::path::{Path, PathBuf};

use toml::Spanned;

use super::file::{FileSpec, FrameSpec, WorkpieceRef};
use super::overrides::NoiseOverride;
use super::parse::ScenarioError;
use super::parse::{Ctx, short_number};
use super::spec::{
    AnalyzerSetup, LaserSetup, Noise, RobotSetup, Scenario, SensorSetup, StartPoses, ToolTruth,
};
use crate::backend::devices::SensorInfo;
use crate::files::input::{MAX_INPUT_BYTES, check_input_file};
use crate::geometry::{Location, RobotModel, expr};
use crate::sim::bounds;

/// The farthest a frame's origin may lie from the world origin (mm): ten
/// metres, several times any robot's reach.
const MAX_FRAME_MM: f64 = 10_000.0;

impl Ctx<'_> {
    /// A number (already checked) no larger than the cell allows.
    pub(super) fn at_most(&self, v: f64, key: &str, max: f64) -> Result<f64, ScenarioError> {
        if v > max {
            return Err(self.err(
                None,
                key,
                format!(
                    "{} is larger than a welding cell allows (at most {max})",
                    short_number(v)
                ),
            ));
        }
        Ok(v)
    }

    /// A number (already checked) no smaller than a cell can run.
    pub(super) fn at_least(&self, v: f64, key: &str, min: f64) -> Result<f64, ScenarioError> {
        if v < min {
            return Err(self.err(
                None,
                key,
                format!(
                    "{} is smaller than a welding cell runs (at least {min})",
                    short_number(v)
                ),
            ));
        }
        Ok(v)
    }

    /// A positive number no larger than the cell allows.
    pub(super) fn bounded(
        &self,
        v: f64,
        span: Option<std::ops::Range<usize>>,
        key: &str,
        max: f64,
    ) -> Result<f64, ScenarioError> {
        let v = self.positive(v, span.clone(), key)?;
        if v > max {
            return Err(self.err(
                span,
                key,
                format!(
                    "{} is larger than a welding cell allows (at most {max})",
                    short_number(v)
                ),
            ));
        }
        Ok(v)
    }

    pub(super) fn frame(
        &self,
        f: &Spanned<FrameSpec>,
        key: &str,
    ) -> Result<Location, ScenarioError> {
        let span = Some(f.span());
        match f.get_ref() {
            FrameSpec::Trans(v) => {
                if v.len() != 6 {
                    return Err(self.err(
                        span,
                        key,
                        format!(
                            "expected six numbers [x, y, z, yaw, pitch, roll] (mm, deg), got {}",
                            v.len()
                        ),
                    ));
                }
                if v.iter().any(|x| !x.is_finite()) {
                    return Err(self.err(span, key, "expected finite numbers"));
                }
                // A frame at 1e308 mm, or turned by 1e308°, is no cell's
                // (a workpiece within this but beyond the reach is told so
                // by the placement check, with its distance).
                if let Some(x) = v[..3].iter().find(|x| x.abs() > MAX_FRAME_MM) {
                    return Err(self.err(
                        span,
                        key,
                        format!(
                            "a position of {} mm is farther than a welding cell reaches (at most {MAX_FRAME_MM} mm)",
                            short_number(*x),
                        ),
                    ));
                }
                if let Some(a) = v[3..].iter().find(|a| a.abs() > 360.0) {
                    return Err(self.err(
                        span,
                        key,
                        format!("an angle of {}° is outside ±360°", short_number(*a)),
                    ));
                }
                Ok(Location::from_array([v[0], v[1], v[2], v[3], v[4], v[5]]))
            }
            FrameSpec::Expr(s) => expr::eval(s, &RobotModel::rx90()).map_err(|e| {
                // A hostile expression can be kilobytes long: quote its start.
                let shown: String = s.chars().take(60).collect();
                let more = if shown.len() < s.len() { "…" } else { "" };
                self.err(
                    span,
                    key,
                    format!("in the expression \"{shown}{more}\": {e}"),
                )
            }),
        }
    }

    pub(super) fn positive(
        &self,
        v: f64,
        span: Option<std::ops::Range<usize>>,
        key: &str,
    ) -> Result<f64, ScenarioError> {
        if v > 0.0 && v.is_finite() {
            Ok(v)
        } else {
            Err(self.err(span, key, format!("expected a positive number, got {v}")))
        }
    }

    pub(super) fn non_negative(
        &self,
        v: f64,
        span: Option<std::ops::Range<usize>>,
        key: &str,
    ) -> Result<f64, ScenarioError> {
        if v >= 0.0 && v.is_finite() {
            Ok(v)
        } else {
            Err(self.err(
                span,
                key,
                format!("expected zero or a positive number, got {v}"),
            ))
        }
    }

    /// A wavelength the seam's samples can follow.
    pub(super) fn min_wavelength(
        &self,
        v: f64,
        span: std::ops::Range<usize>,
        key: &str,
    ) -> Result<f64, ScenarioError> {
        if v < bounds::MIN_WAVELENGTH_MM {
            return Err(self.err(
                Some(span),
                key,
                format!(
                    "a wavelength of {v} mm is shorter than the simulator follows (at least {} mm)",
                    bounds::MIN_WAVELENGTH_MM
                ),
            ));
        }
        Ok(v)
    }

    pub(super) fn build(
        &self,
        spec: FileSpec,
        dir: Option<&Path>,
    ) -> Result<Scenario, ScenarioError> {
        let n = &spec.noise;
        let over = NoiseOverride {
            robot_um: n.robot_um,
            robot_rot_deg: n.robot_rot_deg,
            sensor_um: n.sensor_um,
            rho_deg: n.rho_deg,
            kinematic_um: n.kinematic_um,
            kinematic_deg: n.kinematic_deg,
            analyzer_diameter_pct: n.analyzer_diameter_pct,
            analyzer_centroid_um: n.analyzer_centroid_um,
        };
        for ((key, v), max) in over.entries().into_iter().zip(super::overrides::NOISE_MAX) {
            if let Some(v) = v {
                self.at_most(self.non_negative(v, None, key)?, key, max)?;
            }
        }
        let noise = Noise::preset(n.preset).overridden(&over);

        let model = if spec.robot.model.eq_ignore_ascii_case("rx90") {
            RobotModel::rx90()
        } else {
            let p = PathBuf::from(&spec.robot.model);
            let p = match dir {
                Some(d) if p.is_relative() => d.join(p),
                _ => p,
            };
            check_input_file(&p, MAX_INPUT_BYTES)
                .map_err(|e| self.err(None, "robot.model", format!("{e}: {}", p.display())))?;
            RobotModel::from_file(&p).map_err(|e| self.err(None, "robot.model", e))?
        };
        if let Some(q) = &spec.robot.start_joints
            && !model.within_limits(q)
        {
            return Err(self.err(
                None,
                "robot.start_joints",
                "the start joints are outside the joint limits",
            ));
        }
        let r = &spec.robot;
        let robot = RobotSetup {
            model,
            start_joints: r.start_joints,
            // Lower bounds too: an acceleration or a speed near zero made a
            // calibration take 854,866 s of robot time (issue 26).
            accel_mm_s2: self.at_least(
                self.bounded(r.accel_mm_s2, None, "robot.accel_mm_s2", 1e6)?,
                "robot.accel_mm_s2",
                10.0,
            )?,
            rot_speed_deg_s: self.at_least(
                self.bounded(r.rot_speed_deg_s, None, "robot.rot_speed_deg_s", 1e5)?,
                "robot.rot_speed_deg_s",
                1.0,
            )?,
            rot_accel_deg_s2: self.at_least(
                self.bounded(r.rot_accel_deg_s2, None, "robot.rot_accel_deg_s2", 1e7)?,
                "robot.rot_accel_deg_s2",
                1.0,
            )?,
            joint_accel_deg_s2: self.at_least(
                self.bounded(r.joint_accel_deg_s2, None, "robot.joint_accel_deg_s2", 1e7)?,
                "robot.joint_accel_deg_s2",
                1.0,
            )?,
            settle_s: self.at_most(
                self.non_negative(r.settle_s, None, "robot.settle_s")?,
                "robot.settle_s",
                10.0,
            )?,
        };

        let s = &spec.sensor;
        if !(s.alpha_deg > 5.0 && s.alpha_deg < 85.0) {
            return Err(self.err(
                None,
                "sensor.alpha_deg",
                format!("expected an angle between 5 and 85°, got {}", s.alpha_deg),
            ));
        }
        let sensor = SensorSetup {
            info: SensorInfo {
                alpha_deg: s.alpha_deg,
                rate_hz: self.at_least(
                    self.bounded(s.rate_hz, None, "sensor.rate_hz", 10_000.0)?,
                    "sensor.rate_hz",
                    1.0,
                )?,
                fov_y_mm: self.bounded(s.fov_y_mm, None, "sensor.fov_y_mm", 1000.0)?,
                fov_z_mm: self.bounded(s.fov_z_mm, None, "sensor.fov_z_mm", 1000.0)?,
            },
            standoff_mm: self.at_most(
                self.non_negative(s.standoff_mm, None, "sensor.standoff_mm")?,
                "sensor.standoff_mm",
                2000.0,
            )?,
            max_incidence_deg: self.bounded(
                s.max_incidence_deg,
                None,
                "sensor.max_incidence_deg",
                90.0,
            )?,
        };
        let sensor_tool = ToolTruth {
            assumed: self.frame(&spec.sensor_tool.assumed, "sensor_tool.assumed")?,
            truth: self.frame(&spec.sensor_tool.truth, "sensor_tool.true")?,
        };
        let laser_tool = match &spec.laser_tool {
            Some(t) => ToolTruth {
                assumed: self.frame(&t.assumed, "laser_tool.assumed")?,
                truth: self.frame(&t.truth, "laser_tool.true")?,
            },
            None => ToolTruth {
                assumed: Location::from_array([0.0, 60.0, 300.0, 0.0, 0.0, 0.0]),
                truth: Location::from_array([0.0, 60.0, 300.0, 0.0, 0.0, 0.0]),
            },
        };
        let l = &spec.laser;
        let laser = LaserSetup {
            max_power_w: self.bounded(l.max_power_w, None, "laser.max_power_w", 100_000.0)?,
            wavelength_nm: self.bounded(l.wavelength_nm, None, "laser.wavelength_nm", 100_000.0)?,
            focus_diameter_um: self.bounded(
                l.focus_diameter_um,
                None,
                "laser.focus_diameter_um",
                100_000.0,
            )?,
            // M² = inf made the focus calibration fail with a Debug dump.
            m2: if l.m2 >= 1.0 && l.m2 <= 100.0 {
                l.m2
            } else {
                return Err(self.err(
                    None,
                    "laser.m2",
                    format!("M² is 1 … 100 for a welding laser, got {}", l.m2),
                ));
            },
            max_pulse_s: self.bounded(l.max_pulse_s, None, "laser.max_pulse_s", 600.0)?,
            standoff_mm: self.at_most(
                self.non_negative(l.standoff_mm, None, "laser.standoff_mm")?,
                "laser.standoff_mm",
                2000.0,
            )?,
        };
        let analyzer = match &spec.beam_analyzer {
            Some(a) => Some(AnalyzerSetup {
                frame: self.frame(&a.frame, "beam_analyzer.frame")?,
                rated_power_w: self.bounded(
                    a.rated_power_w,
                    None,
                    "beam_analyzer.rated_power_w",
                    100_000.0,
                )?,
                half_aperture_mm: self.bounded(
                    a.half_aperture_mm,
                    None,
                    "beam_analyzer.half_aperture_mm",
                    1000.0,
                )?,
                frame_time_s: self.bounded(
                    a.frame_time_s,
                    None,
                    "beam_analyzer.frame_time_s",
                    10.0,
                )?,
            }),
            None => None,
        };

        if let Err((field, message)) = spec.safety.validate() {
            return Err(self.err(None, &format!("safety.{field}"), message));
        }
        let timing = spec
            .timing
            .resolve()
            .map_err(|e| self.err(None, &format!("timing.{}", e.field), e.reason))?;
        if spec.workpieces.len() > bounds::MAX_WORKPIECES {
            return Err(self.err(
                spec.workpieces
                    .get(bounds::MAX_WORKPIECES)
                    .map(Spanned::span),
                "workpiece",
                format!(
                    "{} workpieces, a cell holds at most {}",
                    spec.workpieces.len(),
                    bounds::MAX_WORKPIECES
                ),
            ));
        }
        let mut workpieces = Vec::with_capacity(spec.workpieces.len());
        for (i, w) in spec.workpieces.iter().enumerate() {
            workpieces.push(self.workpiece(i, w)?);
        }
        let reach = bounds::reach_mm(
            &robot.model,
            &[
                sensor_tool.assumed,
                sensor_tool.truth,
                laser_tool.assumed,
                laser_tool.truth,
            ],
        );
        let base = Location::from_array(robot.model.base);
        if let Err(m) = bounds::check_placement(&workpieces, &base, reach) {
            return Err(self.err(
                spec.workpieces.get(m.index).map(Spanned::span),
                &format!("workpiece[{}]", m.index + 1),
                m.message,
            ));
        }

        let start = StartPoses {
            calibration: spec
                .start
                .calibration
                .as_ref()
                .map(|f| self.frame(f, "start.calibration"))
                .transpose()?,
            focus: spec
                .start
                .focus
                .as_ref()
                .map(|f| self.frame(f, "start.focus"))
                .transpose()?,
            teach: spec
                .start
                .teach
                .as_ref()
                .map(|f| self.frame(f, "start.teach"))
                .transpose()?,
            teach_workpiece: match &spec.start.teach_workpiece {
                None => None,
                Some(r) => Some(match r.get_ref() {
                    WorkpieceRef::Index(i) if *i >= 1 && *i <= workpieces.len() => i - 1,
                    WorkpieceRef::Name(n) => workpieces
                        .iter()
                        .position(|w| &w.name == n)
                        .ok_or_else(|| {
                            self.err(
                                Some(r.span()),
                                "start.teach_workpiece",
                                format!("no workpiece named \"{n}\""),
                            )
                        })?,
                    WorkpieceRef::Index(i) => {
                        return Err(self.err(
                            Some(r.span()),
                            "start.teach_workpiece",
                            format!(
                                "expected a workpiece number 1…{}, got {i}",
                                workpieces.len()
                            ),
                        ));
                    }
                }),
            },
        };

        Ok(Scenario {
            name: spec.name.unwrap_or_else(|| {
                Path::new(self.path).file_stem().map_or_else(
                    || "scenario".to_owned(),
                    |s| s.to_string_lossy().into_owned(),
                )
            }),
            description: spec.description.unwrap_or_default(),
            source: self.path.to_owned(),
            seed: spec.seed,
            noise,
            robot,
            sensor,
            sensor_tool,
            laser_tool,
            laser,
            analyzer,
            safety: spec.safety,
            workpieces,
            start,
            timing,
        })
    }
}
