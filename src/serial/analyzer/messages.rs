//! What the analyzer's sentences say: the PC's requests (`INFO`, `MEAS`)
//! and the analyzer's replies (`INFO`, `BEAM`, `ERR`), each with its id.

use super::sentence::{SentenceError, encode_sentence};
use crate::backend::devices::{AnalyzerInfo, DeviceError};

/// A request to the analyzer.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum AnalyzerRequest {
    /// Its rating and measuring area.
    Info {
        /// Request id, echoed.
        id: u8,
    },
    /// One measurement.
    Measure {
        /// Request id, echoed.
        id: u8,
    },
}

impl AnalyzerRequest {
    /// The sentence.
    #[must_use]
    pub fn encode(&self) -> Vec<u8> {
        let (word, id) = match self {
            Self::Info { id } => ("INFO", id),
            Self::Measure { id } => ("MEAS", id),
        };
        // Fixed words and a number: always encodable.
        encode_sentence(&[word, &id.to_string()]).unwrap_or_default()
    }

    /// Parse a request (the analyzer's side).
    ///
    /// # Errors
    /// Unknown word or a bad id.
    pub fn decode(fields: &[String]) -> Result<Self, SentenceError> {
        let id = parse_id(fields)?;
        match fields.first().map(String::as_str) {
            Some("INFO") if fields.len() == 2 => Ok(Self::Info { id }),
            Some("MEAS") if fields.len() == 2 => Ok(Self::Measure { id }),
            _ => Err(SentenceError::Unknown(fields.join(","))),
        }
    }
}

fn parse_id(fields: &[String]) -> Result<u8, SentenceError> {
    fields
        .get(1)
        .and_then(|t| t.parse::<u8>().ok())
        .filter(|&id| id < 100)
        .ok_or(SentenceError::Field("id"))
}

fn parse_f(fields: &[String], i: usize, name: &'static str) -> Result<f64, SentenceError> {
    fields
        .get(i)
        .and_then(|t| t.parse::<f64>().ok())
        .filter(|v| v.is_finite())
        .ok_or(SentenceError::Field(name))
}

/// A reply from the analyzer.
#[derive(Debug, Clone, PartialEq)]
pub enum AnalyzerReply {
    /// `$INFO`.
    Info {
        /// Echoed id.
        id: u8,
        /// Its properties.
        info: AnalyzerInfo,
    },
    /// `$BEAM`: a measurement (the PC stamps the time).
    Beam {
        /// Echoed id.
        id: u8,
        /// D4σ along x (µm).
        d4s_x_um: f64,
        /// D4σ along y (µm).
        d4s_y_um: f64,
        /// Centroid x (mm).
        centroid_x_mm: f64,
        /// Centroid y (mm).
        centroid_y_mm: f64,
        /// Power (W).
        power_w: f64,
    },
    /// `$ERR`: why there is no measurement.
    Error {
        /// Echoed id.
        id: u8,
        /// The reason as a device error (no beam, saturated, outside, other).
        error: DeviceError,
    },
}

fn n(v: f64, decimals: usize) -> String {
    if v.is_finite() {
        format!("{v:.decimals$}")
    } else {
        "0".into()
    }
}

impl AnalyzerReply {
    /// The reply's id.
    #[must_use]
    pub fn id(&self) -> u8 {
        match self {
            Self::Info { id, .. } | Self::Beam { id, .. } | Self::Error { id, .. } => *id,
        }
    }

    /// The sentence.
    #[must_use]
    pub fn encode(&self) -> Vec<u8> {
        let fields: Vec<String> = match self {
            Self::Info { id, info } => vec![
                "INFO".into(),
                id.to_string(),
                n(info.rated_power_w, 2),
                n(info.half_aperture_mm, 4),
            ],
            Self::Beam {
                id,
                d4s_x_um,
                d4s_y_um,
                centroid_x_mm,
                centroid_y_mm,
                power_w,
            } => vec![
                "BEAM".into(),
                id.to_string(),
                n(*d4s_x_um, 1),
                n(*d4s_y_um, 1),
                n(*centroid_x_mm, 4),
                n(*centroid_y_mm, 4),
                n(*power_w, 2),
            ],
            Self::Error { id, error } => {
                let mut f = vec!["ERR".into(), id.to_string()];
                match error {
                    DeviceError::NoBeam => f.push("1".into()),
                    DeviceError::Saturated { power_w, rated_w } => {
                        f.extend(["2".into(), n(*power_w, 2), n(*rated_w, 2)]);
                    }
                    DeviceError::BeamOutside {
                        offset_mm,
                        footprint_mm,
                        half_aperture_mm,
                    } => f.extend([
                        "3".into(),
                        n(*offset_mm, 4),
                        n(*footprint_mm, 4),
                        n(*half_aperture_mm, 4),
                    ]),
                    other => {
                        let text: String = other
                            .to_string()
                            .chars()
                            .filter(|c| c.is_ascii_graphic() || *c == ' ')
                            .filter(|c| !matches!(c, '$' | '*' | ','))
                            .take(50)
                            .collect();
                        f.extend(["9".into(), text]);
                    }
                }
                f
            }
        };
        let refs: Vec<&str> = fields.iter().map(String::as_str).collect();
        encode_sentence(&refs).unwrap_or_default()
    }

    /// Parse a reply.
    ///
    /// # Errors
    /// Unknown sentence, bad fields.
    pub fn decode(fields: &[String]) -> Result<Self, SentenceError> {
        let id = parse_id(fields)?;
        let exact = |k: usize| -> Result<(), SentenceError> {
            if fields.len() == k {
                Ok(())
            } else {
                Err(SentenceError::Unknown(fields.join(",")))
            }
        };
        match fields.first().map(String::as_str) {
            Some("INFO") => {
                exact(4)?;
                Ok(Self::Info {
                    id,
                    info: AnalyzerInfo {
                        rated_power_w: parse_f(fields, 2, "rated_w")?,
                        half_aperture_mm: parse_f(fields, 3, "half_aperture_mm")?,
                    },
                })
            }
            Some("BEAM") => {
                exact(7)?;
                Ok(Self::Beam {
                    id,
                    d4s_x_um: parse_f(fields, 2, "d4s_x_um")?,
                    d4s_y_um: parse_f(fields, 3, "d4s_y_um")?,
                    centroid_x_mm: parse_f(fields, 4, "cx_mm")?,
                    centroid_y_mm: parse_f(fields, 5, "cy_mm")?,
                    power_w: parse_f(fields, 6, "power_w")?,
                })
            }
            Some("ERR") => {
                let error = match fields.get(2).map(String::as_str) {
                    Some("1") => {
                        exact(3)?;
                        DeviceError::NoBeam
                    }
                    Some("2") => {
                        exact(5)?;
                        DeviceError::Saturated {
                            power_w: parse_f(fields, 3, "power_w")?,
                            rated_w: parse_f(fields, 4, "rated_w")?,
                        }
                    }
                    Some("3") => {
                        exact(6)?;
                        DeviceError::BeamOutside {
                            offset_mm: parse_f(fields, 3, "offset_mm")?,
                            footprint_mm: parse_f(fields, 4, "footprint_mm")?,
                            half_aperture_mm: parse_f(fields, 5, "half_aperture_mm")?,
                        }
                    }
                    Some("9") => DeviceError::Remote {
                        code: 9,
                        message: fields[3..].join(","),
                    },
                    _ => return Err(SentenceError::Field("code")),
                };
                Ok(Self::Error { id, error })
            }
            _ => Err(SentenceError::Unknown(fields.join(","))),
        }
    }
}
