//! What the guard keeps apart: the bodies on the flange (the sensor housing,
//! the laser nozzle) and the parts of the cell (the calibration plates, the
//! workpiece, a fixture). A real controller knows nothing of the parts on
//! its table — V+'s `INRANGE` checks reach and joint limits only — so the PC
//! must check every motion's sweep against them before it sends it
//! (issue 23). The simulator describes its parts with these shapes; a real
//! cell's come from the integrator's cell file (`[[safety.keep_out]]`).
//!
//! The shapes are deliberately simple and conservative: a box or a cylinder
//! that holds the part, in the part's own frame.

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

use crate::geometry::Location;

/// A body on the flange, as a segment from the flange's origin to its
/// lowest point `tip_mm` (flange coordinates): the sensor housing ends its
/// stand-off before the sensor TCP, the nozzle its stand-off before the focus.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ToolBody {
    /// For messages: "sensor housing", "laser nozzle".
    pub name: String,
    /// The body's lowest point on the flange (mm).
    pub tip_mm: [f64; 3],
}

impl ToolBody {
    /// The body that ends `standoff_mm` before `tool`'s TCP along the tool's z.
    #[must_use]
    pub fn before_tcp(name: &str, tool: &Location, standoff_mm: f64) -> Self {
        let tip = tool.transform_point(&Vector3::new(0.0, 0.0, -standoff_mm));
        Self {
            name: name.to_owned(),
            tip_mm: [tip.x, tip.y, tip.z],
        }
    }
}

/// The volume a part fills, in its frame.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase", deny_unknown_fields)]
pub enum KeepOutShape {
    /// An axis-aligned box from `min_mm` to `max_mm`.
    Box {
        /// Lower corner (mm).
        min_mm: [f64; 3],
        /// Upper corner (mm).
        max_mm: [f64; 3],
    },
    /// A solid cylinder about the frame's x axis, from `x_min_mm` to `x_max_mm`.
    Cylinder {
        /// Radius (mm).
        radius_mm: f64,
        /// Start along x (mm).
        x_min_mm: f64,
        /// End along x (mm).
        x_max_mm: f64,
    },
}

/// A part of the cell no tool body may enter.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct KeepOut {
    /// For messages: the workpiece's name.
    pub name: String,
    /// The part's frame (world).
    pub frame: Location,
    /// Its volume in that frame: in a file
    /// `shape = { box = { min_mm = […], max_mm = […] } }` or
    /// `shape = { cylinder = { radius_mm = …, x_min_mm = …, x_max_mm = … } }`.
    pub shape: KeepOutShape,
}

/// A body found inside a part: which, and how deep (mm).
#[derive(Clone, Debug, PartialEq)]
pub struct Intrusion {
    /// The tool body.
    pub body: String,
    /// The part.
    pub part: String,
    /// How far inside the part (grown by the clearance) its deepest point is (mm).
    pub depth_mm: f64,
}

/// Spacing of the points a body is tested at against a cylinder (mm).
const CYLINDER_SAMPLE_MM: f64 = 1.0;

impl KeepOut {
    /// Check the shape's numbers (finite, a box's minimum below its
    /// maximum, a positive radius).
    ///
    /// # Errors
    /// What is wrong, in words.
    pub fn validate(&self) -> Result<(), String> {
        if !self.frame.is_finite() {
            return Err(format!("keep-out {:?}: its frame is not finite", self.name));
        }
        match &self.shape {
            KeepOutShape::Box { min_mm, max_mm } => {
                for k in 0..3 {
                    if !(min_mm[k].is_finite() && max_mm[k].is_finite() && min_mm[k] < max_mm[k]) {
                        return Err(format!(
                            "keep-out {:?}: min_mm must lie below max_mm on every axis, finite ({} is {} … {})",
                            self.name,
                            ["x", "y", "z"][k],
                            min_mm[k],
                            max_mm[k]
                        ));
                    }
                }
            }
            KeepOutShape::Cylinder {
                radius_mm,
                x_min_mm,
                x_max_mm,
            } => {
                if !(radius_mm.is_finite() && *radius_mm > 0.0) {
                    return Err(format!(
                        "keep-out {:?}: radius_mm must be a positive number, got {radius_mm}",
                        self.name
                    ));
                }
                if !(x_min_mm.is_finite() && x_max_mm.is_finite() && x_min_mm < x_max_mm) {
                    return Err(format!(
                        "keep-out {:?}: x_min_mm must lie below x_max_mm, got {x_min_mm} … {x_max_mm}",
                        self.name
                    ));
                }
            }
        }
        Ok(())
    }

    /// How deep the world segment `a`–`b` reaches into the part grown by
    /// `clearance_mm`: `None` when it stays outside.
    #[must_use]
    pub fn intrusion_mm(
        &self,
        a: &Vector3<f64>,
        b: &Vector3<f64>,
        clearance_mm: f64,
    ) -> Option<f64> {
        let la = self.frame.inverse_transform_point(a);
        let lb = self.frame.inverse_transform_point(b);
        match &self.shape {
            KeepOutShape::Box { min_mm, max_mm } => {
                let lo = Vector3::from_fn(|k, _| min_mm[k] - clearance_mm);
                let hi = Vector3::from_fn(|k, _| max_mm[k] + clearance_mm);
                let (t0, t1) = clip_to_box(&la, &lb, &lo, &hi)?;
                // The deepest of the clipped part's ends and middle.
                [t0, 0.5 * (t0 + t1), t1]
                    .iter()
                    .map(|t| box_depth(&(la + (lb - la) * *t), &lo, &hi))
                    .reduce(f64::max)
            }
            KeepOutShape::Cylinder {
                radius_mm,
                x_min_mm,
                x_max_mm,
            } => {
                let r = radius_mm + clearance_mm;
                let (x0, x1) = (x_min_mm - clearance_mm, x_max_mm + clearance_mm);
                let n = ((lb - la).norm() / CYLINDER_SAMPLE_MM)
                    .ceil()
                    .clamp(1.0, 10_000.0) as usize;
                (0..=n)
                    .filter_map(|i| {
                        let p = la + (lb - la) * (i as f64 / n as f64);
                        let radial = r - p.y.hypot(p.z);
                        let axial = (p.x - x0).min(x1 - p.x);
                        (radial > 0.0 && axial > 0.0).then_some(radial.min(axial))
                    })
                    .reduce(f64::max)
            }
        }
    }
}

/// The part `[t0, t1]` of the segment `a + t(b − a)`, t ∈ [0, 1], inside the
/// box `lo`…`hi` (the slab method), or `None`.
fn clip_to_box(
    a: &Vector3<f64>,
    b: &Vector3<f64>,
    lo: &Vector3<f64>,
    hi: &Vector3<f64>,
) -> Option<(f64, f64)> {
    let d = b - a;
    let (mut t0, mut t1) = (0.0_f64, 1.0_f64);
    for k in 0..3 {
        if d[k].abs() < 1e-12 {
            if a[k] < lo[k] || a[k] > hi[k] {
                return None;
            }
            continue;
        }
        let (mut e, mut f) = ((lo[k] - a[k]) / d[k], (hi[k] - a[k]) / d[k]);
        if e > f {
            std::mem::swap(&mut e, &mut f);
        }
        t0 = t0.max(e);
        t1 = t1.min(f);
        if t0 > t1 {
            return None;
        }
    }
    Some((t0, t1))
}

/// How far inside the box a point is: its distance to the nearest face.
fn box_depth(p: &Vector3<f64>, lo: &Vector3<f64>, hi: &Vector3<f64>) -> f64 {
    (0..3)
        .map(|k| (p[k] - lo[k]).min(hi[k] - p[k]))
        .fold(f64::INFINITY, f64::min)
        .max(0.0)
}

/// The first body of `bodies` on `flange` that enters a part of `parts`
/// grown by `clearance_mm`, with the deepest such intrusion of that pair.
#[must_use]
pub fn first_intrusion(
    flange: &Location,
    bodies: &[ToolBody],
    parts: &[KeepOut],
    clearance_mm: f64,
) -> Option<Intrusion> {
    let top = flange.position();
    for body in bodies {
        let tip = flange.transform_point(&Vector3::from(body.tip_mm));
        for part in parts {
            if let Some(depth_mm) = part.intrusion_mm(&tip, &top, clearance_mm) {
                return Some(Intrusion {
                    body: body.name.clone(),
                    part: part.name.clone(),
                    depth_mm,
                });
            }
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    fn slab() -> KeepOut {
        KeepOut {
            name: "plates".into(),
            frame: Location::trans(600.0, 0.0, -200.0, 30.0, 0.0, 0.0),
            shape: KeepOutShape::Box {
                min_mm: [-100.0, -50.0, -50.0],
                max_mm: [100.0, 50.0, 0.0],
            },
        }
    }

    /// A world point at local `(x, y, z)` of the slab's frame.
    fn at(k: &KeepOut, x: f64, y: f64, z: f64) -> Vector3<f64> {
        k.frame.transform_point(&Vector3::new(x, y, z))
    }

    #[test]
    fn a_segment_ending_above_the_top_is_clear_and_one_ending_inside_reaches_its_depth() {
        let k = slab();
        let top = at(&k, 10.0, 5.0, 300.0);
        assert_eq!(k.intrusion_mm(&at(&k, 10.0, 5.0, 0.5), &top, 0.0), None);
        let d = k
            .intrusion_mm(&at(&k, 10.0, 5.0, -3.0), &top, 0.0)
            .expect("3 mm in");
        assert!((d - 3.0).abs() < 1e-9, "{d}");
        // 0.5 mm above the top is inside a 1 mm clearance, by 0.5 mm.
        let d = k
            .intrusion_mm(&at(&k, 10.0, 5.0, 0.5), &top, 1.0)
            .expect("within the clearance");
        assert!((d - 0.5).abs() < 1e-9, "{d}");
    }

    #[test]
    fn a_segment_passing_through_the_side_is_caught_though_both_ends_are_outside() {
        let k = slab();
        // Enters at x = -100 below the top, leaves at x = +100: both ends out.
        let d = k
            .intrusion_mm(&at(&k, -150.0, 0.0, -10.0), &at(&k, 150.0, 0.0, -10.0), 0.0)
            .expect("through the slab");
        assert!((d - 10.0).abs() < 1e-9, "{d}");
        // Beside the slab (y = 60) it misses.
        assert_eq!(
            k.intrusion_mm(
                &at(&k, -150.0, 60.0, -10.0),
                &at(&k, 150.0, 60.0, -10.0),
                0.0
            ),
            None
        );
    }

    #[test]
    fn a_cylinder_is_entered_only_inside_its_radius_and_length() {
        let k = KeepOut {
            name: "tube".into(),
            frame: Location::trans(500.0, 100.0, -300.0, 0.0, 0.0, 0.0),
            shape: KeepOutShape::Cylinder {
                radius_mm: 20.0,
                x_min_mm: 0.0,
                x_max_mm: 40.0,
            },
        };
        let down = |x: f64, y: f64, z: f64| (at(&k, x, y, z), at(&k, x, y, z + 200.0));
        let (a, b) = down(20.0, 0.0, 15.0);
        let d = k.intrusion_mm(&a, &b, 0.0).expect("5 mm into the top");
        assert!((d - 5.0).abs() < 0.01, "{d}");
        let (a, b) = down(20.0, 0.0, 21.0);
        assert_eq!(k.intrusion_mm(&a, &b, 0.0), None);
        let (a, b) = down(45.0, 0.0, 0.0);
        assert_eq!(k.intrusion_mm(&a, &b, 0.0), None, "beyond its end");
        let (a, b) = down(20.0, 19.0, 0.0);
        assert!(k.intrusion_mm(&a, &b, 0.0).is_some(), "near its side");
    }

    #[test]
    fn the_body_before_the_tcp_ends_its_standoff_short_of_it() {
        let tool = Location::trans(0.0, 60.0, 300.0, 0.0, 0.0, 0.0);
        let b = ToolBody::before_tcp("laser nozzle", &tool, 80.0);
        let want = [0.0, 60.0, 220.0];
        assert!(
            (0..3).all(|k| (b.tip_mm[k] - want[k]).abs() < 1e-9),
            "{b:?}"
        );
        // Flange straight down over the slab: the tip is 220 mm below it.
        let k = slab();
        let flange = k.frame * Location::trans(0.0, -60.0, 219.0, 0.0, 180.0, 0.0);
        let i = first_intrusion(&flange, &[b], &[k], 0.0).expect("1 mm in");
        assert_eq!(
            (i.body.as_str(), i.part.as_str()),
            ("laser nozzle", "plates")
        );
        assert!((i.depth_mm - 1.0).abs() < 1e-6, "{i:?}");
    }

    #[test]
    fn shapes_with_bad_numbers_are_refused_by_name() {
        let mut k = slab();
        k.shape = KeepOutShape::Box {
            min_mm: [0.0, 0.0, 0.0],
            max_mm: [10.0, -1.0, 5.0],
        };
        let e = k.validate().expect_err("y inverted");
        assert!(e.contains("plates") && e.contains("y is 0 … -1"), "{e}");
    }
}
