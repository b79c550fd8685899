//! The string forms of the processing options, for command lines and bindings:
//! [`HoleFill`] as `"harmonic"`, `"harmonic_all"` or `"idw:RADIUS"`, and [`Smoothing`] as
//! `"none"`, `"paper"`, `"butterworth"`, `"butterworth:ORDER:CUTOFF"` or `"gaussian:SIGMA"`.
//!
//! Parsing checks the form and that every number is a finite number; the ranges (a positive
//! radius, an order in `1..=8`, ...) are checked where the option is used, by
//! [`ElevationGrid::fill_holes`](crate::ElevationGrid::fill_holes) and
//! [`ElevationGrid::smooth`](crate::ElevationGrid::smooth). [`Display`](fmt::Display) writes
//! the form back, so `s.parse::<Smoothing>()?.to_string()` round-trips.
//!
//! ```
//! use roughplan_terrain::{HoleFill, Smoothing};
//!
//! let fill: HoleFill = "idw:1.5".parse().unwrap();
//! assert_eq!(fill, HoleFill::InverseDistance { radius_m: 1.5, power: 2.0 });
//! let smooth: Smoothing = "butterworth:3:0.8".parse().unwrap();
//! assert_eq!(smooth, Smoothing::paper());
//! assert_eq!(smooth.to_string(), "butterworth:3:0.8");
//! assert!("gaussian".parse::<Smoothing>().is_err());
//! ```

use std::fmt;
use std::str::FromStr;

use super::{HoleFill, Smoothing};
use crate::TerrainError;

const FILL_FORMS: &str = "\"harmonic\", \"harmonic_all\", \"idw:RADIUS\", \"bounded\", \"bounded:RADIUS\" or \"bounded:RADIUS:SECTORS\" (metres; sectors of 8)";
const SMOOTHING_FORMS: &str = "\"none\", \"paper\", \"butterworth\", \"butterworth:ORDER:CUTOFF\" or \"gaussian:SIGMA\" (metres)";

/// A finite number in `text`, else an error naming the whole option `spec` of `name`.
fn number<T: FromStr>(
    text: &str,
    name: &'static str,
    spec: &str,
    forms: &str,
) -> Result<T, TerrainError> {
    text.trim()
        .parse::<T>()
        .map_err(|_| TerrainError::invalid(name, format!("{spec:?}"), forms))
}

fn finite(v: f64, name: &'static str, spec: &str, forms: &str) -> Result<f64, TerrainError> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(TerrainError::invalid(name, format!("{spec:?}"), forms))
    }
}

impl FromStr for HoleFill {
    type Err = TerrainError;

    /// Parses `"harmonic"` (every interior hole), `"harmonic_all"` (every unknown node),
    /// `"idw:RADIUS"` (inverse-distance weighting within RADIUS metres, power 2), or
    /// `"bounded"`, `"bounded:RADIUS"`, `"bounded:RADIUS:SECTORS"` ([`HoleFill::Bounded`];
    /// defaults 1 m and 6 sectors of 8).
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let t = s.trim();
        match t {
            "harmonic" => Ok(HoleFill::Harmonic {
                max_hole_cells: None,
            }),
            "harmonic_all" => Ok(HoleFill::HarmonicAll),
            "bounded" => Ok(HoleFill::bounded()),
            _ if t.starts_with("bounded:") => {
                let parts: Vec<&str> = t.split(':').collect();
                let radius_m = finite(
                    number::<f64>(parts[1], "fill", s, FILL_FORMS)?,
                    "fill",
                    s,
                    FILL_FORMS,
                )?;
                let min_sectors = match parts.len() {
                    2 => 6,
                    3 => number::<usize>(parts[2], "fill", s, FILL_FORMS)?,
                    _ => return Err(TerrainError::invalid("fill", format!("{s:?}"), FILL_FORMS)),
                };
                Ok(HoleFill::Bounded {
                    radius_m,
                    min_sectors,
                })
            }
            _ => match t.strip_prefix("idw:") {
                Some(r) => {
                    let radius_m = number::<f64>(r, "fill", s, FILL_FORMS)?;
                    Ok(HoleFill::InverseDistance {
                        radius_m: finite(radius_m, "fill", s, FILL_FORMS)?,
                        power: 2.0,
                    })
                }
                None => Err(TerrainError::invalid("fill", format!("{s:?}"), FILL_FORMS)),
            },
        }
    }
}

impl fmt::Display for HoleFill {
    /// The [`FromStr`] form. Forms that have no string (a hole-size cap, a power other than
    /// 2) are written in Rust's debug notation.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            HoleFill::Harmonic {
                max_hole_cells: None,
            } => write!(f, "harmonic"),
            HoleFill::HarmonicAll => write!(f, "harmonic_all"),
            HoleFill::InverseDistance { radius_m, power } if *power == 2.0 => {
                write!(f, "idw:{radius_m}")
            }
            HoleFill::Bounded {
                radius_m,
                min_sectors,
            } => write!(f, "bounded:{radius_m}:{min_sectors}"),
            other => write!(f, "{other:?}"),
        }
    }
}

impl FromStr for Smoothing {
    type Err = TerrainError;

    /// Parses `"none"`, `"paper"` or `"butterworth"` (order 3, cutoff 0.8 of Nyquist),
    /// `"butterworth:ORDER:CUTOFF"` or `"gaussian:SIGMA"` (metres).
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let bad = || TerrainError::invalid("smoothing", format!("{s:?}"), SMOOTHING_FORMS);
        let parts: Vec<&str> = s.trim().split(':').map(str::trim).collect();
        Ok(match parts.as_slice() {
            ["none"] => Smoothing::None,
            ["paper"] | ["butterworth"] => Smoothing::paper(),
            ["butterworth", order, cutoff] => Smoothing::Butterworth {
                order: number(order, "smoothing", s, SMOOTHING_FORMS)?,
                cutoff: finite(
                    number(cutoff, "smoothing", s, SMOOTHING_FORMS)?,
                    "smoothing",
                    s,
                    SMOOTHING_FORMS,
                )?,
            },
            ["gaussian", sigma] => Smoothing::Gaussian {
                sigma_m: finite(
                    number(sigma, "smoothing", s, SMOOTHING_FORMS)?,
                    "smoothing",
                    s,
                    SMOOTHING_FORMS,
                )?,
            },
            _ => return Err(bad()),
        })
    }
}

impl fmt::Display for Smoothing {
    /// The [`FromStr`] form (`"butterworth:ORDER:CUTOFF"` for every Butterworth filter).
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Smoothing::None => write!(f, "none"),
            Smoothing::Butterworth { order, cutoff } => write!(f, "butterworth:{order}:{cutoff}"),
            Smoothing::Gaussian { sigma_m } => write!(f, "gaussian:{sigma_m}"),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fill_forms_parse_and_round_trip() {
        let cases = [
            (
                "harmonic",
                HoleFill::Harmonic {
                    max_hole_cells: None,
                },
            ),
            ("harmonic_all", HoleFill::HarmonicAll),
            (
                "bounded:1.5:7",
                HoleFill::Bounded {
                    radius_m: 1.5,
                    min_sectors: 7,
                },
            ),
            (
                "idw:2.5",
                HoleFill::InverseDistance {
                    radius_m: 2.5,
                    power: 2.0,
                },
            ),
        ];
        for (text, fill) in cases {
            assert_eq!(text.parse::<HoleFill>().unwrap(), fill);
            assert_eq!(fill.to_string(), text);
        }
        assert_eq!("bounded".parse::<HoleFill>().unwrap(), HoleFill::bounded());
        assert_eq!(
            "bounded:2".parse::<HoleFill>().unwrap(),
            HoleFill::Bounded {
                radius_m: 2.0,
                min_sectors: 6
            }
        );
        // Ranges are checked where the fill is used, not here.
        assert_eq!(
            "idw:-2".parse::<HoleFill>().unwrap(),
            HoleFill::InverseDistance {
                radius_m: -2.0,
                power: 2.0
            }
        );
    }

    #[test]
    fn bad_fill_forms_name_the_value_and_the_forms() {
        for text in [
            "",
            "bogus",
            "idw",
            "idw:",
            "idw:x",
            "idw:nan",
            "idw:inf",
            "harmonic:3",
            "bounded:",
            "bounded:x",
            "bounded:1:2:3",
            "bounded:1:-1",
        ] {
            match text.parse::<HoleFill>() {
                Err(TerrainError::InvalidParameter {
                    name,
                    value,
                    expected,
                }) => {
                    assert_eq!(name, "fill");
                    assert_eq!(value, format!("{text:?}"));
                    assert!(expected.contains("bounded:RADIUS"), "{expected}");
                }
                other => panic!("{text:?} gave {other:?}"),
            }
        }
    }

    #[test]
    fn smoothing_forms_parse_and_round_trip() {
        let cases = [
            ("none", Smoothing::None),
            ("butterworth:3:0.8", Smoothing::paper()),
            (
                "butterworth:5:0.25",
                Smoothing::Butterworth {
                    order: 5,
                    cutoff: 0.25,
                },
            ),
            ("gaussian:0.4", Smoothing::Gaussian { sigma_m: 0.4 }),
        ];
        for (text, smoothing) in cases {
            assert_eq!(text.parse::<Smoothing>().unwrap(), smoothing);
            assert_eq!(smoothing.to_string(), text);
        }
        assert_eq!("paper".parse::<Smoothing>().unwrap(), Smoothing::paper());
        assert_eq!(
            "butterworth".parse::<Smoothing>().unwrap(),
            Smoothing::paper()
        );
        assert_eq!(
            " gaussian : 1 ".parse::<Smoothing>().unwrap(),
            Smoothing::Gaussian { sigma_m: 1.0 }
        );
    }

    #[test]
    fn bad_smoothing_forms_name_the_value_and_the_forms() {
        for text in [
            "",
            "median",
            "gaussian",
            "gaussian:",
            "gaussian:x",
            "gaussian:inf",
            "butterworth:3",
            "butterworth:-1:0.8",
            "butterworth:3.5:0.8",
            "butterworth:3:nan",
            "butterworth:3:0.8:1",
        ] {
            match text.parse::<Smoothing>() {
                Err(TerrainError::InvalidParameter {
                    name,
                    value,
                    expected,
                }) => {
                    assert_eq!(name, "smoothing");
                    assert_eq!(value, format!("{text:?}"));
                    assert!(expected.contains("gaussian:SIGMA"), "{expected}");
                }
                other => panic!("{text:?} gave {other:?}"),
            }
        }
    }
}
