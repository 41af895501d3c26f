//! Physically meaningful intervals of input values (scenario fields and
//! command-line flags), checked before anything runs, with the message a
//! user reads when a value falls outside.
//!
//! Every input has a finite interval, not just "positive": a value that is
//! finite but absurd (a period of 1e300 h, a speed of 1e308 cm/s) would
//! otherwise pass the checks and fail later, far from the field that
//! caused it.

use std::fmt;

/// One end of an interval.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Bound {
    /// The end value belongs to the interval.
    Closed(f64),
    /// The end value does not.
    Open(f64),
}

impl Bound {
    fn value(self) -> f64 {
        match self {
            Bound::Closed(v) | Bound::Open(v) => v,
        }
    }
}

/// An interval of valid values with its unit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ValidRange {
    /// Lower end.
    pub lower: Bound,
    /// Upper end.
    pub upper: Bound,
    /// Unit of the values, as written after a number (`"m"`, `"cm/s"`, `""`
    /// for dimensionless).
    pub unit: &'static str,
}

impl ValidRange {
    /// `[lo, hi]`.
    pub const fn closed(lo: f64, hi: f64, unit: &'static str) -> ValidRange {
        ValidRange {
            lower: Bound::Closed(lo),
            upper: Bound::Closed(hi),
            unit,
        }
    }

    /// `(lo, hi]`: positive quantities with a physical ceiling.
    pub const fn open_closed(lo: f64, hi: f64, unit: &'static str) -> ValidRange {
        ValidRange {
            lower: Bound::Open(lo),
            upper: Bound::Closed(hi),
            unit,
        }
    }

    /// `[lo, hi)`.
    pub const fn closed_open(lo: f64, hi: f64, unit: &'static str) -> ValidRange {
        ValidRange {
            lower: Bound::Closed(lo),
            upper: Bound::Open(hi),
            unit,
        }
    }

    /// `(lo, hi)`.
    pub const fn open(lo: f64, hi: f64, unit: &'static str) -> ValidRange {
        ValidRange {
            lower: Bound::Open(lo),
            upper: Bound::Open(hi),
            unit,
        }
    }

    /// Whether `value` is finite and inside the interval.
    pub fn contains(&self, value: f64) -> bool {
        if !value.is_finite() {
            return false;
        }
        let above = match self.lower {
            Bound::Closed(lo) => value >= lo,
            Bound::Open(lo) => value > lo,
        };
        let below = match self.upper {
            Bound::Closed(hi) => value <= hi,
            Bound::Open(hi) => value < hi,
        };
        above && below
    }

    /// The smallest and largest values named by the interval.
    pub fn ends(&self) -> (f64, f64) {
        (self.lower.value(), self.upper.value())
    }

    /// `value` if it is inside, else a message `expected a value in [lo, hi] unit`.
    pub fn check(&self, value: f64) -> Result<f64, String> {
        if self.contains(value) {
            Ok(value)
        } else {
            Err(format!("expected a value in {self}"))
        }
    }
}

/// A number as a user would write it: plain for ordinary magnitudes
/// (`-4`, `0.0093`, `1144`), exponent form otherwise (`1e-10`, `5.28e11`).
pub fn format_number(x: f64) -> String {
    let magnitude = x.abs();
    if x.is_nan() {
        "nan".to_string()
    } else if x.is_infinite() {
        if x > 0.0 { "inf" } else { "-inf" }.to_string()
    } else if x == 0.0 || (1e-4..1e6).contains(&magnitude) {
        format!("{x}")
    } else {
        format!("{x:e}")
    }
}

impl fmt::Display for ValidRange {
    /// `[0.55, 0.85]`, `(0, 1e6] m`.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let (open, lo) = match self.lower {
            Bound::Closed(v) => ('[', v),
            Bound::Open(v) => ('(', v),
        };
        let (close, hi) = match self.upper {
            Bound::Closed(v) => (']', v),
            Bound::Open(v) => (')', v),
        };
        write!(
            f,
            "{open}{}, {}{close}",
            format_number(lo),
            format_number(hi)
        )?;
        if !self.unit.is_empty() {
            write!(f, " {}", self.unit)?;
        }
        Ok(())
    }
}

/// The valid interval of every numeric input of the analyses (command-line
/// flags and the fields of a campaign spec), named by the flag that sets it
/// and in its unit. The `ground` command checks each flag against these up
/// front; the library's specs check the same intervals.
pub mod inputs {
    use super::ValidRange;

    /// `--deployment-distance-m` of `min-velocity` (from the barycentre).
    pub const DEPLOYMENT_DISTANCE_M: ValidRange = ValidRange::open_closed(0.0, 1e6, "m");
    /// `--tolerance-cm-s` of `min-velocity`.
    pub const SPEED_TOLERANCE_CM_S: ValidRange = ValidRange::closed(1e-9, 10.0, "cm/s");
    /// `--threshold` of `gamma-map` (γ̃, dimensionless).
    pub const GAMMA_THRESHOLD: ValidRange = ValidRange::open_closed(0.0, 10.0, "");
    /// `--latitude-deg`.
    pub const LATITUDE_DEG: ValidRange = ValidRange::closed(-90.0, 90.0, "deg");
    /// `--longitude-deg`, `--azimuth-deg`: any direction, written within a
    /// turn either way.
    pub const ANGLE_DEG: ValidRange = ValidRange::closed(-360.0, 360.0, "deg");
    /// `--speed-cm-s`: a touchdown slower than 10 m/s (Dimorphos' escape
    /// speed is about 6 cm/s; nothing above 10 m/s is a landing).
    pub const TOUCHDOWN_SPEED_CM_S: ValidRange = ValidRange::open_closed(0.0, 1000.0, "cm/s");
    /// `--impact-angle-deg`: from the normal, grazing excluded.
    pub const IMPACT_ANGLE_DEG: ValidRange = ValidRange::closed_open(0.0, 90.0, "deg");
    /// `--hours`: up to about six weeks.
    pub const DURATION_H: ValidRange = ValidRange::open_closed(0.0, 1000.0, "h");
    /// `--sample-interval-s`: at least one sample per second of trajectory
    /// never is needed; the number of samples is bounded separately.
    pub const SAMPLE_INTERVAL_S: ValidRange = ValidRange::closed(1.0, 86_400.0, "s");
    /// `--restitution` and the ends of `--restitution-range`.
    pub const RESTITUTION: ValidRange = ValidRange::closed(0.0, 1.0, "");
    /// `--stokes-percent`.
    pub const STOKES_PERCENT: ValidRange = ValidRange::closed(0.0, 100.0, "%");
    /// `--position-sigma-m`: 1σ of a start position, up to 10 km.
    pub const POSITION_SIGMA_M: ValidRange = ValidRange::closed(0.0, 10_000.0, "m");
    /// `--velocity-sigma-mm-s`: 1σ of a start velocity, up to 1 m/s.
    pub const VELOCITY_SIGMA_MM_S: ValidRange = ValidRange::closed(0.0, 1000.0, "mm/s");
    /// `--speed-sigma-cm-s`.
    pub const SPEED_SIGMA_CM_S: ValidRange = ValidRange::closed(0.0, 1000.0, "cm/s");
    /// `--impact-angle-sigma-deg`: the angle is redrawn until it lies in
    /// [0°, 90°); up to 180° at least one draw in five is kept.
    pub const IMPACT_ANGLE_SIGMA_DEG: ValidRange = ValidRange::closed(0.0, 180.0, "deg");
    /// `--samples`: the largest sample count of one campaign.
    pub const MAX_SAMPLES: u64 = 100_000_000;
    /// A distance limit of the flight limits (miss, footprint): positive,
    /// up to 10 km.
    pub const LIMIT_DISTANCE_M: ValidRange = ValidRange::open_closed(0.0, 10_000.0, "m");
    /// An impact-angle limit of the flight limits: positive, below 90°.
    pub const LIMIT_ANGLE_DEG: ValidRange = ValidRange::open(0.0, 90.0, "deg");
    /// A fraction or probability.
    pub const FRACTION: ValidRange = ValidRange::closed(0.0, 1.0, "");
    /// A safety factor.
    pub const FACTOR: ValidRange = ValidRange::closed(1.0, 100.0, "");
    /// `--azimuth-sigma-deg`.
    pub const AZIMUTH_SIGMA_DEG: ValidRange = ValidRange::closed(0.0, 360.0, "deg");
    /// A `--state` position component, from the barycentre: within 1000 km.
    pub const STATE_POSITION_M: ValidRange = ValidRange::closed(-1e6, 1e6, "m");
    /// A `--state` velocity component: below 100 m/s.
    pub const STATE_VELOCITY_M_S: ValidRange = ValidRange::closed(-100.0, 100.0, "m/s");
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ends_are_open_or_closed_and_non_finite_values_are_outside() {
        let range = ValidRange::open_closed(0.0, 100.0, "cm/s");
        assert!(!range.contains(0.0));
        assert!(range.contains(100.0));
        assert!(range.contains(1e-300));
        assert!(!range.contains(100.000_001));
        assert!(!range.contains(f64::NAN));
        assert!(!range.contains(f64::INFINITY));
        assert!(!range.contains(1e308));
        assert_eq!(range.to_string(), "(0, 100] cm/s");
        assert_eq!(
            ValidRange::closed_open(0.0, 90.0, "deg").check(90.0),
            Err("expected a value in [0, 90) deg".to_string())
        );
        assert_eq!(ValidRange::closed(0.0, 1.0, "").to_string(), "[0, 1]");
        assert_eq!(
            ValidRange::open(2.2e-15, 1.0, "").to_string(),
            "(2.2e-15, 1)"
        );
    }
}
