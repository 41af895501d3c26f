//! Landing-trajectory design (model.md §5.3): a deployment manoeuvre from
//! the mothership's station and one braking manoeuvre that bring the
//! lander to the DART crater slowly and steeply enough to settle.
//!
//! # The decision vector
//!
//! u = (deployment Δv: magnitude, azimuth, elevation; braking Δv:
//! magnitude, azimuth, elevation; braking time t_Δv). Both Δv directions
//! are in the **synodic frame** (x from Didymos towards Dimorphos, z along
//! the orbit normal, y completing the right-handed set, i.e. along
//! Dimorphos' orbital velocity): the azimuth is measured in the x–y plane
//! from +x towards +y, the elevation from the x–y plane towards +z. The
//! mothership holds station at rest in the synodic frame, so the lander's
//! velocity right after deployment is the deployment Δv. t_Δv is the time
//! of the braking manoeuvre after deployment (deployment at t = 0 of the
//! scenario, which fixes Didymos' spin phase).
//!
//! # The nominal trajectory
//!
//! Deployment at `deployment_position` (the synodic +x axis at the
//! scenario's deployment distance from the barycentre, 2 km by default),
//! ballistic to t_Δv, the braking Δv added, ballistic to the first
//! touchdown on Dimorphos ([`DesignProblem::fly`]). Touching down before
//! the braking time, hitting Didymos or not touching down within the
//! window is a failed trajectory ([`FlightOutcome`]), never a landing.
//!
//! - [`point`]: the point design, found by single shooting backwards from
//!   the crater.

pub mod file;
pub mod point;
pub mod robust;
pub mod solver;
pub mod validate;

use crate::contact::OutcomeKind;
use crate::propagation::{ImpactMode, PropagationError, Propagator, Request};
use crate::scenario::{Scenario, ScenarioError};
use crate::units::{Units, degrees_to_radians, radians_to_degrees};
use crate::valid_range::{ValidRange, format_number};
use crate::vector::{dot, norm};

/// Why a design could not be set up or computed.
#[derive(Debug, thiserror::Error)]
pub enum DesignError {
    /// A configuration value is out of range.
    #[error("{name} = {value}: {expected}")]
    Parameter {
        /// The parameter (flag name).
        name: &'static str,
        /// Its value.
        value: String,
        /// What is accepted.
        expected: String,
    },
    /// The scenario is invalid.
    #[error(transparent)]
    Scenario(Box<ScenarioError>),
    /// A propagation could not be set up or run.
    #[error(transparent)]
    Propagation(Box<PropagationError>),
    /// The solver found no design.
    #[error("{0}")]
    NoSolution(String),
}

impl From<ScenarioError> for DesignError {
    fn from(error: ScenarioError) -> Self {
        DesignError::Scenario(Box::new(error))
    }
}

impl From<PropagationError> for DesignError {
    fn from(error: PropagationError) -> Self {
        DesignError::Propagation(Box::new(error))
    }
}

/// `value` checked against `valid`, the error naming `name`.
pub(crate) fn check_value(
    name: &'static str,
    value: f64,
    valid: ValidRange,
) -> Result<f64, DesignError> {
    valid
        .check(value)
        .map_err(|expected| DesignError::Parameter {
            name,
            value: format_number(value),
            expected,
        })
}

/// One impulsive manoeuvre, its direction in the synodic frame (see the
/// module docs).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Manoeuvre {
    /// |Δv| (cm/s).
    pub magnitude_cm_s: f64,
    /// Azimuth in the synodic x–y plane from +x towards +y (deg).
    pub azimuth_deg: f64,
    /// Elevation from the synodic x–y plane towards +z (deg).
    pub elevation_deg: f64,
}

impl Manoeuvre {
    /// The manoeuvre of Δv vector `delta_v_cm_s` (synodic, cm/s).
    pub fn from_vector_cm_s(delta_v_cm_s: [f64; 3]) -> Manoeuvre {
        let magnitude_cm_s = norm(delta_v_cm_s);
        let horizontal = delta_v_cm_s[0].hypot(delta_v_cm_s[1]);
        Manoeuvre {
            magnitude_cm_s,
            azimuth_deg: radians_to_degrees(delta_v_cm_s[1].atan2(delta_v_cm_s[0])),
            elevation_deg: radians_to_degrees(delta_v_cm_s[2].atan2(horizontal)),
        }
    }

    /// The unit vector of its direction (synodic).
    pub fn direction(&self) -> [f64; 3] {
        let (azimuth, elevation) = (
            degrees_to_radians(self.azimuth_deg),
            degrees_to_radians(self.elevation_deg),
        );
        [
            elevation.cos() * azimuth.cos(),
            elevation.cos() * azimuth.sin(),
            elevation.sin(),
        ]
    }

    /// Its Δv vector (synodic, cm/s).
    pub fn vector_cm_s(&self) -> [f64; 3] {
        self.direction().map(|d| d * self.magnitude_cm_s)
    }
}

/// The decision vector u (module docs).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct DecisionVector {
    /// The deployment manoeuvre at t = 0.
    pub deployment: Manoeuvre,
    /// The braking manoeuvre at `braking_time_h`.
    pub braking: Manoeuvre,
    /// Time of the braking manoeuvre after deployment (h).
    pub braking_time_h: f64,
}

impl DecisionVector {
    /// Total Δv of both manoeuvres (cm/s).
    pub fn total_delta_v_cm_s(&self) -> f64 {
        self.deployment.magnitude_cm_s + self.braking.magnitude_cm_s
    }
}

/// The first touchdown on Dimorphos of a trajectory.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Touchdown {
    /// Time after deployment (h).
    pub time_h: f64,
    /// Touchdown point, Dimorphos body frame (m).
    pub position_m: [f64; 3],
    /// Planetocentric latitude (deg).
    pub latitude_deg: f64,
    /// Longitude (deg, east-positive, 0° facing away from Didymos).
    pub longitude_deg: f64,
    /// Speed relative to the surface (cm/s).
    pub speed_cm_s: f64,
    /// Impact angle between −v and the outward normal (deg).
    pub impact_angle_deg: f64,
}

/// How a designed trajectory ends.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum FlightOutcome {
    /// It touched down on Dimorphos after the braking manoeuvre.
    Touchdown(Touchdown),
    /// It touched down on Dimorphos before the braking time.
    TouchdownBeforeBraking,
    /// Anything else at the end of its first arc after braking (crash on
    /// Didymos, escape, still in flight at the end of the window, an
    /// integration failure).
    Failed(OutcomeKind),
}

/// The fixed part of a design problem: dynamics, the deployment station
/// and the target.
#[derive(Debug, Clone)]
pub struct DesignProblem {
    propagator: Propagator,
    deployment_position: [f64; 3],
    target_latitude_deg: f64,
    target_longitude_deg: f64,
    target_position_m: [f64; 3],
    window: f64,
}

impl DesignProblem {
    /// The problem of `scenario`: deployment on the synodic +x axis at
    /// `deployment_distance_m` from the barycentre (`None`: the scenario's
    /// `outcome.deployment_distance_m`), target site (`latitude_deg`,
    /// `longitude_deg`) on Dimorphos, trajectories followed for at most
    /// `window_h` after deployment.
    pub fn new(
        scenario: &Scenario,
        deployment_distance_m: Option<f64>,
        latitude_deg: f64,
        longitude_deg: f64,
        window_h: f64,
    ) -> Result<DesignProblem, DesignError> {
        use crate::valid_range::inputs as range;
        check_value("--latitude-deg", latitude_deg, range::LATITUDE_DEG)?;
        check_value("--longitude-deg", longitude_deg, range::ANGLE_DEG)?;
        check_value("--hours", window_h, range::DURATION_H)?;
        let propagator = Propagator::from_scenario(scenario)?;
        let units = *propagator.units();
        let distance_m = match deployment_distance_m {
            Some(distance_m) => check_value(
                "--deployment-distance-m",
                distance_m,
                range::DEPLOYMENT_DISTANCE_M,
            )?,
            None => units.length_to_m(propagator.deployment_radius()),
        };
        let radius = units.length_from_m(distance_m);
        let secondary_x = propagator.dynamics().secondary_position()[0];
        let surface = *propagator.dimorphos().surface();
        let outermost = secondary_x + surface.semi_axes()[0];
        if radius <= outermost || radius >= propagator.escape_radius() {
            return Err(DesignError::Parameter {
                name: "--deployment-distance-m",
                value: format_number(distance_m),
                expected: format!(
                    "expected a distance beyond Dimorphos' far side ({:.1} m) and inside the escape radius ({} m)",
                    units.length_to_m(outermost),
                    format_number(units.length_to_m(propagator.escape_radius()))
                ),
            });
        }
        let site = surface.surface_point(crate::contact::LatitudeLongitude::from_degrees(
            latitude_deg,
            longitude_deg,
        ));
        Ok(DesignProblem {
            deployment_position: [radius, 0.0, 0.0],
            target_latitude_deg: latitude_deg,
            target_longitude_deg: longitude_deg,
            target_position_m: units.position_to_m(site),
            window: units.time_from_h(window_h),
            propagator,
        })
    }

    /// The propagator (nominal dynamics).
    pub fn propagator(&self) -> &Propagator {
        &self.propagator
    }

    /// The units of the propagator.
    pub fn units(&self) -> &Units {
        self.propagator.units()
    }

    /// The deployment position (synodic, dimensionless).
    pub fn deployment_position(&self) -> [f64; 3] {
        self.deployment_position
    }

    /// Distance of the deployment point from the barycentre (m).
    pub fn deployment_distance_m(&self) -> f64 {
        self.units().length_to_m(self.deployment_position[0])
    }

    /// Target site latitude and longitude (deg).
    pub fn target_deg(&self) -> (f64, f64) {
        (self.target_latitude_deg, self.target_longitude_deg)
    }

    /// Target site, Dimorphos body frame (m).
    pub fn target_position_m(&self) -> [f64; 3] {
        self.target_position_m
    }

    /// The window after deployment (dimensionless).
    pub fn window(&self) -> f64 {
        self.window
    }

    /// Velocity (dimensionless, synodic) of a Δv in cm/s.
    pub fn velocity_of_cm_s(&self, delta_v_cm_s: [f64; 3]) -> [f64; 3] {
        delta_v_cm_s.map(|v| self.units().speed_from_m_s(v * 0.01))
    }

    /// Δv in cm/s of a dimensionless velocity.
    pub fn cm_s_of_velocity(&self, velocity: [f64; 3]) -> [f64; 3] {
        velocity.map(|v| self.units().speed_to_m_s(v) * 100.0)
    }

    /// The nominal trajectory of `u` from the deployment station, with the
    /// two manoeuvres exactly as commanded.
    pub fn fly(&self, u: &DecisionVector) -> Result<FlightOutcome, DesignError> {
        let velocity = self.velocity_of_cm_s(u.deployment.vector_cm_s());
        let start = join(self.deployment_position, velocity);
        let braking_dv = self.velocity_of_cm_s(u.braking.vector_cm_s());
        self.fly_from(&self.propagator, start, u.braking_time_h, braking_dv)
    }

    /// From the state `start` right after deployment (t = 0, dimensionless)
    /// with `propagator`'s dynamics: ballistic to `braking_time_h`, Δv
    /// `braking_dv` (dimensionless) added, ballistic to the first touchdown.
    pub fn fly_from(
        &self,
        propagator: &Propagator,
        start: [f64; 6],
        braking_time_h: f64,
        braking_dv: [f64; 3],
    ) -> Result<FlightOutcome, DesignError> {
        let braking_time = self.units().time_from_h(braking_time_h);
        if !(braking_time > 0.0 && braking_time < self.window) {
            return Err(DesignError::Parameter {
                name: "braking time",
                value: format_number(braking_time_h),
                expected: format!(
                    "inside the window (0, {}) h",
                    format_number(self.units().time_to_h(self.window))
                ),
            });
        }
        let first = propagator.propagate(&Request {
            impacts: ImpactMode::Stop,
            ..Request::from_state(0.0, start, braking_time)
        })?;
        match first.outcome.kind() {
            OutcomeKind::InFlight => {}
            OutcomeKind::ImpactedWithoutBounce => {
                return Ok(FlightOutcome::TouchdownBeforeBraking);
            }
            other => return Ok(FlightOutcome::Failed(other)),
        }
        let mut state = first.end_state;
        for k in 0..3 {
            state[3 + k] += braking_dv[k];
        }
        self.descend(propagator, braking_time, state)
    }

    /// From the state `state` at time `t` (dimensionless), ballistic to the
    /// first touchdown within the window.
    pub fn descend(
        &self,
        propagator: &Propagator,
        t: f64,
        state: [f64; 6],
    ) -> Result<FlightOutcome, DesignError> {
        let second = propagator.propagate(&Request {
            impacts: ImpactMode::Stop,
            ..Request::from_state(t, state, self.window - t)
        })?;
        Ok(match second.outcome.kind() {
            OutcomeKind::ImpactedWithoutBounce => {
                FlightOutcome::Touchdown(self.touchdown(second.end_time, &second.end_state)?)
            }
            other => FlightOutcome::Failed(other),
        })
    }

    /// The touchdown record of the state `state` on Dimorphos' surface at
    /// time `t`.
    pub fn touchdown(&self, t: f64, state: &[f64; 6]) -> Result<Touchdown, DesignError> {
        let units = self.units();
        let dynamics = self.propagator.dynamics();
        let surface = self.propagator.dimorphos().surface();
        let body = dynamics.secondary_body_position([state[0], state[1], state[2]]);
        let velocity = [state[3], state[4], state[5]];
        let normal = surface.unit_normal(body).map_err(PropagationError::from)?;
        let speed = norm(velocity);
        let cos_angle = if speed > 0.0 {
            (-dot(velocity, normal) / speed).clamp(-1.0, 1.0)
        } else {
            1.0
        };
        let coordinates = surface.latitude_longitude(body);
        Ok(Touchdown {
            time_h: units.time_to_h(t),
            position_m: units.position_to_m(body),
            latitude_deg: coordinates.latitude_deg(),
            longitude_deg: coordinates.longitude_deg(),
            speed_cm_s: units.speed_to_m_s(speed) * 100.0,
            impact_angle_deg: radians_to_degrees(cos_angle.acos()),
        })
    }
}

/// Position and velocity joined into a state.
pub(crate) fn join(position: [f64; 3], velocity: [f64; 3]) -> [f64; 6] {
    [
        position[0],
        position[1],
        position[2],
        velocity[0],
        velocity[1],
        velocity[2],
    ]
}

#[cfg(test)]
mod tests;

#[cfg(test)]
mod manoeuvre_tests {
    use super::*;

    #[test]
    fn a_manoeuvre_round_trips_through_its_vector() {
        for vector in [
            [3.0, -4.0, 12.0],
            [-1.0, 0.0, 0.0],
            [0.0, 2.0, -2.0],
            [-0.5, -0.5, 0.1],
        ] {
            let manoeuvre = Manoeuvre::from_vector_cm_s(vector);
            let back = manoeuvre.vector_cm_s();
            for k in 0..3 {
                assert!((back[k] - vector[k]).abs() < 1e-12, "{vector:?} → {back:?}");
            }
        }
        let along_y = Manoeuvre::from_vector_cm_s([0.0, 5.0, 0.0]);
        assert!((along_y.azimuth_deg - 90.0).abs() < 1e-12);
        assert!(along_y.elevation_deg.abs() < 1e-12);
    }
}
