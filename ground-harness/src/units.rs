//! The one place that converts between SI and the dimensionless units of the
//! circular restricted three-body problem (CR3BP).
//!
//! The CR3BP units are fixed by the scenario's separation and orbital period,
//! not by its mass (model.md §1):
//!
//! - length unit `L` = the separation of the two bodies (m);
//! - time unit `1/n` with the mean motion `n = 2π/P`, `P` the orbital period
//!   (so one orbit lasts `2π` time units);
//! - velocity unit `L·n` (m/s); acceleration unit `L·n²` (m/s²);
//! - the effective gravitational parameter of the system is `GM = n²L³`
//!   (m³/s²), the value that makes the circular orbit of radius `L` have
//!   period `P`. The observed separation, period and mass are not exactly
//!   Kepler-consistent (the primary's oblateness shifts the period), so
//!   `n²L³` differs from `G·M` with the catalogued mass; the dynamics use
//!   `n²L³`.
//!
//! For the default scenario (`L` = 1144 m, `P` = 11.372 h) the velocity unit
//! is ≈ 0.1755 m/s, so 1 cm/s ≈ 0.057 and 12 h ≈ 6.63 time units.
//!
//! Angles are radians inside the harness and degrees in files and plots:
//! [`degrees_to_radians`] and [`radians_to_degrees`] convert.

use std::f64::consts::TAU;

/// Seconds in one hour.
pub const SECONDS_PER_HOUR: f64 = 3600.0;

/// Newtonian constant of gravitation (m³ kg⁻¹ s⁻², CODATA 2018). Used only
/// to report `G·M` beside the effective `n²L³`; the dynamics never use it.
pub const GRAVITATIONAL_CONSTANT_M3_KG_S2: f64 = 6.674_30e-11;

/// Converts an angle in degrees to radians.
#[must_use]
pub fn degrees_to_radians(angle_deg: f64) -> f64 {
    angle_deg.to_radians()
}

/// Converts an angle in radians to degrees.
#[must_use]
pub fn radians_to_degrees(angle_rad: f64) -> f64 {
    angle_rad.to_degrees()
}

/// Why a unit system could not be built.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum UnitsError {
    /// The separation is not a finite positive length.
    #[error("separation = {0} m: expected a finite positive length in metres")]
    Separation(f64),
    /// The orbital period is not a finite positive duration.
    #[error("orbital period = {0} s: expected a finite positive duration")]
    Period(f64),
}

/// The CR3BP unit system of one scenario: length unit `L`, time unit `1/n`.
///
/// Every conversion between SI and dimensionless numbers goes through this
/// type. Method names say the direction and the SI unit:
/// `length_from_m` takes metres and returns units of `L`, `length_to_m`
/// does the reverse.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Units {
    length_unit_m: f64,
    mean_motion_rad_s: f64,
}

impl Units {
    /// Units from the separation `L` (m) and the orbital period `P` (h).
    pub fn new(separation_m: f64, period_h: f64) -> Result<Self, UnitsError> {
        Self::from_separation_and_period_s(separation_m, period_h * SECONDS_PER_HOUR)
    }

    /// Units from the separation `L` (m) and the orbital period `P` (s).
    pub fn from_separation_and_period_s(
        separation_m: f64,
        period_s: f64,
    ) -> Result<Self, UnitsError> {
        if !(separation_m.is_finite() && separation_m > 0.0) {
            return Err(UnitsError::Separation(separation_m));
        }
        if !(period_s.is_finite() && period_s > 0.0) {
            return Err(UnitsError::Period(period_s));
        }
        Ok(Self {
            length_unit_m: separation_m,
            mean_motion_rad_s: TAU / period_s,
        })
    }

    /// Length unit `L` (m): the separation.
    #[must_use]
    pub fn length_unit_m(&self) -> f64 {
        self.length_unit_m
    }

    /// Mean motion `n = 2π/P` (rad/s).
    #[must_use]
    pub fn mean_motion_rad_s(&self) -> f64 {
        self.mean_motion_rad_s
    }

    /// Time unit `1/n` (s).
    #[must_use]
    pub fn time_unit_s(&self) -> f64 {
        1.0 / self.mean_motion_rad_s
    }

    /// Orbital period `P` (s), `2π` time units.
    #[must_use]
    pub fn period_s(&self) -> f64 {
        TAU / self.mean_motion_rad_s
    }

    /// Velocity unit `L·n` (m/s).
    #[must_use]
    pub fn velocity_unit_m_s(&self) -> f64 {
        self.length_unit_m * self.mean_motion_rad_s
    }

    /// Acceleration unit `L·n²` (m/s²).
    #[must_use]
    pub fn acceleration_unit_m_s2(&self) -> f64 {
        self.length_unit_m * self.mean_motion_rad_s * self.mean_motion_rad_s
    }

    /// Effective gravitational parameter of the system `GM = n²L³` (m³/s²),
    /// which is 1 in dimensionless units.
    #[must_use]
    pub fn effective_gm_m3_s2(&self) -> f64 {
        self.acceleration_unit_m_s2() * self.length_unit_m * self.length_unit_m
    }

    /// Metres to units of `L`.
    #[must_use]
    pub fn length_from_m(&self, length_m: f64) -> f64 {
        length_m / self.length_unit_m
    }

    /// Units of `L` to metres.
    #[must_use]
    pub fn length_to_m(&self, length: f64) -> f64 {
        length * self.length_unit_m
    }

    /// Kilometres to units of `L`.
    #[must_use]
    pub fn length_from_km(&self, length_km: f64) -> f64 {
        self.length_from_m(length_km * 1000.0)
    }

    /// A position or displacement vector in metres to units of `L`.
    #[must_use]
    pub fn position_from_m(&self, position_m: [f64; 3]) -> [f64; 3] {
        position_m.map(|component| self.length_from_m(component))
    }

    /// A position or displacement vector in units of `L` to metres.
    #[must_use]
    pub fn position_to_m(&self, position: [f64; 3]) -> [f64; 3] {
        position.map(|component| self.length_to_m(component))
    }

    /// Seconds to time units `1/n`.
    #[must_use]
    pub fn time_from_s(&self, time_s: f64) -> f64 {
        time_s * self.mean_motion_rad_s
    }

    /// Time units `1/n` to seconds.
    #[must_use]
    pub fn time_to_s(&self, time: f64) -> f64 {
        time / self.mean_motion_rad_s
    }

    /// Hours to time units `1/n`.
    #[must_use]
    pub fn time_from_h(&self, time_h: f64) -> f64 {
        self.time_from_s(time_h * SECONDS_PER_HOUR)
    }

    /// Time units `1/n` to hours.
    #[must_use]
    pub fn time_to_h(&self, time: f64) -> f64 {
        self.time_to_s(time) / SECONDS_PER_HOUR
    }

    /// A speed (or velocity component) in m/s to units of `L·n`.
    #[must_use]
    pub fn speed_from_m_s(&self, speed_m_s: f64) -> f64 {
        speed_m_s / self.velocity_unit_m_s()
    }

    /// A speed in units of `L·n` to m/s.
    #[must_use]
    pub fn speed_to_m_s(&self, speed: f64) -> f64 {
        speed * self.velocity_unit_m_s()
    }

    /// A speed in cm/s to units of `L·n`.
    #[must_use]
    pub fn speed_from_cm_s(&self, speed_cm_s: f64) -> f64 {
        self.speed_from_m_s(speed_cm_s / 100.0)
    }

    /// A speed in units of `L·n` to cm/s.
    #[must_use]
    pub fn speed_to_cm_s(&self, speed: f64) -> f64 {
        self.speed_to_m_s(speed) * 100.0
    }

    /// A speed in mm/s to units of `L·n`.
    #[must_use]
    pub fn speed_from_mm_s(&self, speed_mm_s: f64) -> f64 {
        self.speed_from_m_s(speed_mm_s / 1000.0)
    }

    /// A speed in units of `L·n` to mm/s.
    #[must_use]
    pub fn speed_to_mm_s(&self, speed: f64) -> f64 {
        self.speed_to_m_s(speed) * 1000.0
    }

    /// A velocity vector in m/s to units of `L·n`.
    #[must_use]
    pub fn velocity_from_m_s(&self, velocity_m_s: [f64; 3]) -> [f64; 3] {
        velocity_m_s.map(|component| self.speed_from_m_s(component))
    }

    /// A velocity vector in units of `L·n` to m/s.
    #[must_use]
    pub fn velocity_to_m_s(&self, velocity: [f64; 3]) -> [f64; 3] {
        velocity.map(|component| self.speed_to_m_s(component))
    }

    /// An acceleration in m/s² to units of `L·n²`.
    #[must_use]
    pub fn acceleration_from_m_s2(&self, acceleration_m_s2: f64) -> f64 {
        acceleration_m_s2 / self.acceleration_unit_m_s2()
    }

    /// An acceleration in units of `L·n²` to m/s².
    #[must_use]
    pub fn acceleration_to_m_s2(&self, acceleration: f64) -> f64 {
        acceleration * self.acceleration_unit_m_s2()
    }

    /// An angular rate in rad/s to radians per time unit (i.e. in units of `n`).
    #[must_use]
    pub fn angular_rate_from_rad_s(&self, rate_rad_s: f64) -> f64 {
        rate_rad_s / self.mean_motion_rad_s
    }

    /// An angular rate in radians per time unit to rad/s.
    #[must_use]
    pub fn angular_rate_to_rad_s(&self, rate: f64) -> f64 {
        rate * self.mean_motion_rad_s
    }

    /// The angular rate (radians per time unit) of a rotation with period
    /// `period_h` (h): `2π/P_rot` in units of `n`, i.e. `P/P_rot`.
    #[must_use]
    pub fn angular_rate_from_period_h(&self, period_h: f64) -> f64 {
        self.angular_rate_from_rad_s(TAU / (period_h * SECONDS_PER_HOUR))
    }

    /// A gravitational parameter in m³/s² to units of `n²L³`.
    #[must_use]
    pub fn gm_from_m3_s2(&self, gm_m3_s2: f64) -> f64 {
        gm_m3_s2 / self.effective_gm_m3_s2()
    }

    /// A gravitational parameter in units of `n²L³` to m³/s².
    #[must_use]
    pub fn gm_to_m3_s2(&self, gm: f64) -> f64 {
        gm * self.effective_gm_m3_s2()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The default scenario's units (model.md §1: L = 1144 m, P = 11.372 h).
    fn default_units() -> Result<Units, UnitsError> {
        Units::new(1144.0, 11.372)
    }

    #[test]
    fn documented_numbers_hold() -> Result<(), UnitsError> {
        // Reference: model.md §1 quotes velocity unit ≈ 0.1755 m/s,
        // 1 cm/s ≈ 0.057, 12 h ≈ 6.63 time units. Tolerance: half a unit in
        // the last quoted digit (0.1755 is a truncation of 0.17558, so 1e-4).
        // Independent reference: the hand calculation
        // L·2π/P = 1144 · 2π / 40939.2 s.
        let units = default_units()?;
        let velocity_unit = units.velocity_unit_m_s();
        let one_cm_s = units.speed_from_cm_s(1.0);
        let twelve_hours = units.time_from_h(12.0);
        let by_hand = 1144.0 * 2.0 * std::f64::consts::PI / (11.372 * 3600.0);
        println!(
            "velocity unit = {velocity_unit:.6} m/s (by hand {by_hand:.6}), 1 cm/s = {one_cm_s:.5}, 12 h = {twelve_hours:.5}, time unit = {:.2} s, GM_eff = {:.6e} m^3/s^2",
            units.time_unit_s(),
            units.effective_gm_m3_s2()
        );
        assert!((velocity_unit - 0.1755).abs() < 1e-4);
        assert!((velocity_unit - by_hand).abs() < 1e-15);
        assert!((one_cm_s - 0.057).abs() < 5e-4);
        assert!((twelve_hours - 6.63).abs() < 5e-3);
        // One orbit is 2π time units.
        assert!((units.time_from_h(11.372) - TAU).abs() < 1e-14);
        // GM_eff = n²L³ is 1 in dimensionless units.
        assert!((units.gm_from_m3_s2(units.effective_gm_m3_s2()) - 1.0).abs() < 1e-15);
        Ok(())
    }

    #[test]
    fn conversions_round_trip() -> Result<(), UnitsError> {
        // Reference: identity. Tolerance 4 ulp relative.
        let units = default_units()?;
        let close = |a: f64, b: f64| (a - b).abs() <= 4.0 * f64::EPSILON * b.abs();
        for value in [1e-6, 0.3, 1.0, 2.0, 1144.0, 43_200.0, 5.3e11] {
            assert!(close(units.length_to_m(units.length_from_m(value)), value));
            assert!(close(
                units.length_from_km(value / 1000.0),
                units.length_from_m(value)
            ));
            assert!(close(units.time_to_s(units.time_from_s(value)), value));
            assert!(close(units.time_to_h(units.time_from_h(value)), value));
            assert!(close(
                units.speed_to_m_s(units.speed_from_m_s(value)),
                value
            ));
            assert!(close(
                units.speed_to_cm_s(units.speed_from_cm_s(value)),
                value
            ));
            assert!(close(
                units.speed_to_mm_s(units.speed_from_mm_s(value)),
                value
            ));
            assert!(close(
                units.acceleration_to_m_s2(units.acceleration_from_m_s2(value)),
                value
            ));
            assert!(close(
                units.angular_rate_to_rad_s(units.angular_rate_from_rad_s(value)),
                value
            ));
            assert!(close(units.gm_to_m3_s2(units.gm_from_m3_s2(value)), value));
            assert!(close(radians_to_degrees(degrees_to_radians(value)), value));
        }
        let position = [1000.0, -250.0, 3.5];
        let back = units.position_to_m(units.position_from_m(position));
        let velocity = [0.01, -0.2, 0.0];
        let back_velocity = units.velocity_to_m_s(units.velocity_from_m_s(velocity));
        for i in 0..3 {
            assert!(close(back[i], position[i]));
            assert!(close(back_velocity[i], velocity[i]));
        }
        // Cross-unit consistency: 1 cm/s = 10 mm/s = 0.01 m/s.
        assert!(close(
            units.speed_from_cm_s(1.0),
            units.speed_from_mm_s(10.0)
        ));
        assert!(close(
            units.speed_from_cm_s(1.0),
            units.speed_from_m_s(0.01)
        ));
        assert!(close(degrees_to_radians(180.0), std::f64::consts::PI));
        Ok(())
    }

    #[test]
    fn spin_rate_in_units_of_mean_motion() -> Result<(), UnitsError> {
        // Reference: 2π/P_rot in units of n is P/P_rot (model.md §1:
        // P = 11.372 h, P_rot = 2.26 h). Tolerance 1e-14 relative.
        let units = default_units()?;
        let rate = units.angular_rate_from_period_h(2.26);
        println!("Didymos sidereal spin rate = {rate:.6} n");
        assert!((rate - 11.372 / 2.26).abs() < 1e-14 * rate);
        Ok(())
    }

    #[test]
    fn invalid_inputs_are_refused() {
        assert_eq!(Units::new(-1.0, 11.0), Err(UnitsError::Separation(-1.0)));
        assert_eq!(Units::new(1144.0, 0.0), Err(UnitsError::Period(0.0)));
        assert!(Units::new(f64::NAN, 11.0).is_err());
        assert!(Units::new(1144.0, f64::INFINITY).is_err());
    }
}
