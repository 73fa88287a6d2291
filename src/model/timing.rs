//! Time on the move (issue 14): the controller and the seam sensor keep
//! their own clocks. A position the controller reports is stamped on its
//! clock; a reading the sensor takes is stamped on the sensor's. At 50 mm/s
//! one millisecond of unknown offset between the two is 50 µm along the path,
//! so every reading taken while the robot moves is paired with the robot's
//! pose at the reading's time *on the controller's clock*, which
//! [`SensorClock`] gives.

use serde::{Deserialize, Serialize};

use crate::geometry::Location;

/// How the sensor's clock runs against the controller's:
/// `t_sensor = t_controller · (1 + drift) + offset`.
///
/// The offset is the one `calibrate-timing` measures (issue 14's
/// `sensor_offset_ms`: a reading the sensor stamps `t` was taken at
/// controller time `t − offset`, drift aside). It holds everything that makes
/// a reading's stamp differ from the controller time of the seam it shows —
/// the clocks' offset, half the exposure (a moving seam averages to its
/// middle), any fixed delay in the sensor's stamping.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SensorClock {
    /// Sensor clock minus controller clock at controller time 0 (ms).
    pub offset_ms: f64,
    /// How much faster the sensor's clock runs (parts per million).
    pub drift_ppm: f64,
}

impl SensorClock {
    /// Both clocks the same.
    pub const SAME: Self = Self {
        offset_ms: 0.0,
        drift_ppm: 0.0,
    };

    /// The sensor's stamp of an instant at controller time `t_controller_s`.
    #[must_use]
    pub fn sensor_time_s(&self, t_controller_s: f64) -> f64 {
        t_controller_s * (1.0 + self.drift_ppm * 1e-6) + self.offset_ms * 1e-3
    }

    /// The controller time of an instant the sensor stamped `t_sensor_s`.
    #[must_use]
    pub fn controller_time_s(&self, t_sensor_s: f64) -> f64 {
        (t_sensor_s - self.offset_ms * 1e-3) / (1.0 + self.drift_ppm * 1e-6)
    }

    /// Every number finite?
    #[must_use]
    pub fn is_finite(&self) -> bool {
        self.offset_ms.is_finite() && self.drift_ppm.is_finite()
    }
}

/// The robot's pose as the controller reported it on the move: the TCP
/// (flange : active tool) at controller time `t_s`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct StampedPose {
    /// Controller time (s).
    pub t_s: f64,
    /// The TCP (world).
    pub tcp: Location,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_two_directions_undo_each_other() {
        let c = SensorClock {
            offset_ms: 12.5,
            drift_ppm: 40.0,
        };
        for t in [0.0, 1.0, 3600.0] {
            let back = c.controller_time_s(c.sensor_time_s(t));
            assert!((back - t).abs() < 1e-12, "{t} -> {back}");
        }
        // Issue 14's definition: stamped t, taken at controller time t − offset.
        let plain = SensorClock {
            offset_ms: 12.5,
            drift_ppm: 0.0,
        };
        assert!((plain.controller_time_s(10.0) - (10.0 - 0.0125)).abs() < 1e-12);
        // 40 ppm over an hour is 144 ms.
        assert!((c.sensor_time_s(3600.0) - 3600.0 - 0.0125 - 0.144).abs() < 1e-9);
    }
}
