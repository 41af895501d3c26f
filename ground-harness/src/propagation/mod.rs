//! Propagation of one lander trajectory, with bounces, to a classified
//! outcome (model.md §3).
//!
//! The CR3BP is integrated by DOP853 with four events located on the dense
//! output: touchdown on Dimorphos (`E − 1 = 0` entering, located to
//! `|E − 1| ≤ 1e-12`), touchdown on Didymos (its ellipsoid in its rotating
//! body frame), the escape radius and, on request, the deployment distance.
//! At a Dimorphos touchdown the contact model bounces the lander (or
//! settles it) and the integration restarts from the impact point; in the
//! `Stop` impact mode (backward runs of the minimum-velocity search) the
//! touchdown ends the run instead.
//!
//! Everything inside is dimensionless CR3BP units; [`LandingCondition`] is
//! the SI edge, and reports convert through [`Units`].

use crate::contact::{
    AfterImpact, ContactError, ContactParameters, DrawKey, ImpactRecord, LatitudeLongitude,
    Outcome, RockModel, SurfaceContact, SurfaceSite, TriaxialEllipsoid,
};
use crate::dynamics::Cr3bp;
use crate::gravity::GravityModel;
use crate::integrator::{
    AcceptedStep, CrossingDirection, Dop853, Event, EventAction, IntegrationError, Settings,
    SettingsError, Statistics, StopReason, Tolerance,
};
use crate::scenario::{Scenario, ScenarioError, SystemModel};
use crate::units::{Units, degrees_to_radians};
use crate::vector::{cross, dot, norm};
use std::ops::ControlFlow;

mod sliding;
#[cfg(test)]
mod tests;

use sliding::SlideEnd;

/// Tolerance on the ellipsoid function at a located touchdown.
pub const TOUCHDOWN_TOLERANCE: f64 = 1e-12;

/// Depth (in the ellipsoid function E) below the surface at an accepted
/// step's end that reveals a touchdown the event search missed.
const MISSED_TOUCHDOWN_DEPTH: f64 = 1e-9;

/// How often an arc with a missed touchdown is integrated again, each time
/// with a sixteenth of the previous maximum step.
const MAX_ARC_RETRIES: u32 = 6;

/// Points inside an accepted step, beyond the integrator's event samples,
/// at which a step that passes near a body is checked for having dipped
/// inside it.
const CROSSING_CHECK_SAMPLES: usize = 16;

/// Why a propagation could not be set up or run.
#[derive(Debug, thiserror::Error)]
pub enum PropagationError {
    /// The scenario is invalid.
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    /// The contact model refused its parameters or an impact state.
    #[error("contact: {0}")]
    Contact(#[from] ContactError),
    /// The integrator refused its settings.
    #[error("integrator settings: {0}")]
    Settings(#[from] SettingsError),
    /// The integrator refused its inputs.
    #[error("integrator: {0}")]
    Integration(#[from] IntegrationError),
    /// A landing condition is outside its valid range.
    #[error("landing condition: {0}")]
    LandingCondition(String),
    /// The initial state is inside a body or not finite.
    #[error("initial state: {0}")]
    InitialState(String),
}

/// A touchdown on Dimorphos given as a site and an incoming velocity (SI at
/// the edge).
///
/// The incoming velocity `v⁻` has magnitude `speed_m_s` and makes the
/// impact angle `impact_angle_deg` with the inward normal (0° =
/// perpendicular). Its tangential part points along the azimuth
/// `azimuth_deg`, measured in the local tangent plane from the projection
/// of the synodic −x axis (towards Didymos) counter-clockwise about the
/// outward normal; where −x is along the normal (longitude 0° or 180° on the
/// equator) the reference is the projection of +z instead.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct LandingCondition {
    /// Planetocentric latitude of the site, Dimorphos body frame (deg).
    pub latitude_deg: f64,
    /// Planetocentric longitude of the site (deg; 0° faces away from
    /// Didymos, 90° is the leading side with the DART crater).
    pub longitude_deg: f64,
    /// Touchdown speed |v⁻| relative to Dimorphos (m/s).
    pub speed_m_s: f64,
    /// Impact angle between −v⁻ and the outward normal, in [0°, 90°).
    pub impact_angle_deg: f64,
    /// Azimuth of the tangential velocity (deg), see the type docs.
    pub azimuth_deg: f64,
}

impl LandingCondition {
    /// Latitude of the DART impact crater on Dimorphos (deg, body frame).
    pub const DART_CRATER_LATITUDE_DEG: f64 = 0.0;
    /// Longitude of the DART impact crater (deg; the leading side).
    pub const DART_CRATER_LONGITUDE_DEG: f64 = 90.0;

    /// A touchdown at the DART crater with speed `speed_m_s`, impact angle
    /// `impact_angle_deg` and azimuth `azimuth_deg`.
    pub fn at_dart_crater(speed_m_s: f64, impact_angle_deg: f64, azimuth_deg: f64) -> Self {
        LandingCondition {
            latitude_deg: Self::DART_CRATER_LATITUDE_DEG,
            longitude_deg: Self::DART_CRATER_LONGITUDE_DEG,
            speed_m_s,
            impact_angle_deg,
            azimuth_deg,
        }
    }
}

/// Where a propagation starts.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Start {
    /// A synodic state (dimensionless) at time `t0`.
    State {
        /// Start time.
        t0: f64,
        /// Position and velocity, synodic frame.
        state: [f64; 6],
    },
    /// A touchdown on Dimorphos at time `t0`: the first bounce is applied
    /// at once, then the propagation continues.
    Landing {
        /// Touchdown time.
        t0: f64,
        /// Site and incoming velocity.
        condition: LandingCondition,
    },
}

/// What a touchdown on Dimorphos does.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ImpactMode {
    /// Bounce (or settle) by the contact model and continue.
    Bounce,
    /// End the propagation ([`Outcome::ImpactedWithoutBounce`]).
    Stop,
    /// Dimorphos' surface is no event: the trajectory goes on through the
    /// body in its interior field (valid for the exact ellipsoid), so that
    /// the state at a given time is a smooth function of the start (the
    /// design's segment 1, whose nodes must be interpolable even where a
    /// node would have touched down; such nodes are counted apart).
    PassThrough,
}

/// One propagation to run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Request {
    /// Where it starts.
    pub start: Start,
    /// Signed duration (dimensionless): negative integrates backwards.
    pub span: f64,
    /// What a Dimorphos touchdown does.
    pub impacts: ImpactMode,
    /// Whether crossing the deployment distance ends the run.
    pub stop_at_deployment_distance: bool,
    /// Record the state every this much time (dimensionless, > 0), plus at
    /// the start, every impact and the end; `None` records only those.
    pub sample_interval: Option<f64>,
    /// Run seed and sample index that key the random draws of the rocks.
    pub run_seed: u64,
    /// See `run_seed`.
    pub sample_index: u64,
}

impl Request {
    /// A forward run from a synodic state.
    pub fn from_state(t0: f64, state: [f64; 6], span: f64) -> Request {
        Request {
            start: Start::State { t0, state },
            span,
            impacts: ImpactMode::Bounce,
            stop_at_deployment_distance: false,
            sample_interval: None,
            run_seed: 0,
            sample_index: 0,
        }
    }

    /// A forward run from a touchdown.
    pub fn from_landing(t0: f64, condition: LandingCondition, span: f64) -> Request {
        Request {
            start: Start::Landing { t0, condition },
            ..Request::from_state(t0, [0.0; 6], span)
        }
    }
}

/// A recorded state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StateSample {
    /// Time (dimensionless).
    pub t: f64,
    /// Synodic position and velocity (dimensionless).
    pub state: [f64; 6],
}

/// The result of one propagation (dimensionless units).
#[derive(Debug, Clone, PartialEq)]
pub struct Trajectory {
    /// How it ended.
    pub outcome: Outcome,
    /// Every Dimorphos impact, in order.
    pub impacts: Vec<ImpactRecord>,
    /// Recorded states, in time order of the integration.
    pub samples: Vec<StateSample>,
    /// Final time.
    pub end_time: f64,
    /// Final synodic state (a settled lander: on the surface, at rest).
    pub end_state: [f64; 6],
    /// Integrator work, summed over the arcs between impacts.
    pub statistics: Statistics,
}

/// Everything needed to propagate trajectories in one scenario.
#[derive(Debug, Clone)]
pub struct Propagator {
    dynamics: Cr3bp,
    units: Units,
    dimorphos: SurfaceContact,
    didymos_surface: TriaxialEllipsoid,
    settings: Settings<6>,
    escape_radius: f64,
    deployment_radius: f64,
}

/// Contact parameters of a scenario: its nominal restitution, its rock
/// model, its settling threshold and bounce cap.
pub fn scenario_contact_parameters(scenario: &Scenario) -> ContactParameters {
    let surface = &scenario.surface;
    ContactParameters {
        restitution: surface.restitution_nominal,
        rocks: scenario.rock_tilt().map(|beta| RockModel {
            alpha: beta.alpha,
            beta: beta.beta,
        }),
        friction_coefficient: surface.friction_coefficient,
        settle_speed_m_s: surface.settle_speed_mm_s * 1e-3,
        settle_criterion: surface.settle_criterion,
        max_bounces: surface.max_bounces,
    }
}

impl Propagator {
    /// A propagator for `scenario` with its own contact parameters.
    pub fn from_scenario(scenario: &Scenario) -> Result<Propagator, PropagationError> {
        let system = scenario.system()?;
        Propagator::new(
            &system,
            scenario_contact_parameters(scenario),
            scenario.integrator_tolerance(),
            system.units.length_from_m(scenario.outcome.escape_radius_m),
            system
                .units
                .length_from_m(scenario.outcome.deployment_distance_m),
        )
    }

    /// A propagator from the parts (lengths dimensionless).
    pub fn new(
        system: &SystemModel,
        contact: ContactParameters,
        tolerance: Tolerance<6>,
        escape_radius: f64,
        deployment_radius: f64,
    ) -> Result<Propagator, PropagationError> {
        let [a, b, c] = system.dimorphos_semi_axes;
        let dimorphos_surface = TriaxialEllipsoid::new(a, b, c)?;
        let [a, b, c] = system.didymos_semi_axes;
        let didymos_surface = TriaxialEllipsoid::new(a, b, c)?;
        let dimorphos =
            SurfaceContact::new(dimorphos_surface, contact, system.units.velocity_unit_m_s())?;
        let settings = Settings::new(tolerance);
        settings.validate()?;
        Ok(Propagator {
            dynamics: system.dynamics.clone(),
            units: system.units,
            dimorphos,
            didymos_surface,
            settings,
            escape_radius,
            deployment_radius,
        })
    }

    /// The same propagator with other contact parameters (Monte Carlo
    /// samples of the restitution).
    pub fn with_contact(&self, contact: ContactParameters) -> Result<Propagator, PropagationError> {
        let dimorphos = SurfaceContact::new(
            *self.dimorphos.surface(),
            contact,
            self.units.velocity_unit_m_s(),
        )?;
        Ok(Propagator {
            dimorphos,
            ..self.clone()
        })
    }

    /// The same propagator with other dynamics (Monte Carlo samples of the
    /// gravity field).
    pub fn with_dynamics(&self, dynamics: Cr3bp) -> Propagator {
        Propagator {
            dynamics,
            ..self.clone()
        }
    }

    /// The same propagator with Dimorphos of another shape: semi-axes
    /// `semi_axes` (dimensionless, any order) for its contact surface and
    /// `gravity` for its field (an uncertain shape: the exact ellipsoid of
    /// those axes).
    pub fn with_dimorphos_shape(
        &self,
        semi_axes: [f64; 3],
        gravity: GravityModel,
    ) -> Result<Propagator, PropagationError> {
        let [a, b, c] = semi_axes;
        let surface = TriaxialEllipsoid::new(a, b, c)?;
        let dimorphos = SurfaceContact::new(
            surface,
            *self.dimorphos.parameters(),
            self.units.velocity_unit_m_s(),
        )?;
        Ok(Propagator {
            dimorphos,
            dynamics: self.dynamics.clone().with_secondary_gravity(gravity),
            ..self.clone()
        })
    }

    /// The same propagator with the deployment distance `radius` from the
    /// barycentre (dimensionless; positive and inside the escape radius, so
    /// that a run reaches it before it escapes).
    pub fn with_deployment_radius(&self, radius: f64) -> Result<Propagator, PropagationError> {
        if !(radius.is_finite() && radius > 0.0 && radius < self.escape_radius) {
            return Err(PropagationError::InitialState(format!(
                "deployment distance {radius} must be positive and inside the escape radius {}",
                self.escape_radius
            )));
        }
        Ok(Propagator {
            deployment_radius: radius,
            ..self.clone()
        })
    }

    /// The equations of motion.
    pub fn dynamics(&self) -> &Cr3bp {
        &self.dynamics
    }

    /// The unit system.
    pub fn units(&self) -> &Units {
        &self.units
    }

    /// Dimorphos' contact model.
    pub fn dimorphos(&self) -> &SurfaceContact {
        &self.dimorphos
    }

    /// Didymos' surface (its body frame, dimensionless).
    pub fn didymos_surface(&self) -> &TriaxialEllipsoid {
        &self.didymos_surface
    }

    /// Escape radius (dimensionless).
    pub fn escape_radius(&self) -> f64 {
        self.escape_radius
    }

    /// Deployment distance from the barycentre (dimensionless).
    pub fn deployment_radius(&self) -> f64 {
        self.deployment_radius
    }

    /// The touchdown point (Dimorphos body frame) and incoming velocity of a
    /// landing condition, dimensionless.
    pub fn landing_state(
        &self,
        condition: &LandingCondition,
    ) -> Result<([f64; 3], [f64; 3]), PropagationError> {
        let LandingCondition {
            latitude_deg,
            longitude_deg,
            speed_m_s,
            impact_angle_deg,
            azimuth_deg,
        } = *condition;
        let finite = [
            latitude_deg,
            longitude_deg,
            speed_m_s,
            impact_angle_deg,
            azimuth_deg,
        ]
        .iter()
        .all(|v| v.is_finite());
        if !finite {
            return Err(PropagationError::LandingCondition(format!(
                "every value must be finite: {condition:?}"
            )));
        }
        if !(-90.0..=90.0).contains(&latitude_deg) {
            return Err(PropagationError::LandingCondition(format!(
                "latitude {latitude_deg}° outside [−90°, 90°]"
            )));
        }
        if speed_m_s <= 0.0 {
            return Err(PropagationError::LandingCondition(format!(
                "speed {speed_m_s} m/s must be positive"
            )));
        }
        if !(0.0..90.0).contains(&impact_angle_deg) {
            return Err(PropagationError::LandingCondition(format!(
                "impact angle {impact_angle_deg}° outside [0°, 90°)"
            )));
        }
        let surface = self.dimorphos.surface();
        let site =
            surface.surface_point(LatitudeLongitude::from_degrees(latitude_deg, longitude_deg));
        let normal = surface.unit_normal(site)?;
        let project = |axis: [f64; 3]| {
            let along = dot(axis, normal);
            let tangent = [
                axis[0] - along * normal[0],
                axis[1] - along * normal[1],
                axis[2] - along * normal[2],
            ];
            let length = dot(tangent, tangent).sqrt();
            (length > 1e-9).then(|| tangent.map(|v| v / length))
        };
        let reference = project([-1.0, 0.0, 0.0])
            .or_else(|| project([0.0, 0.0, 1.0]))
            .ok_or_else(|| PropagationError::LandingCondition("no tangent reference".into()))?;
        let second = cross(normal, reference);
        let (azimuth, angle) = (
            degrees_to_radians(azimuth_deg),
            degrees_to_radians(impact_angle_deg),
        );
        let speed = self.units.speed_from_m_s(speed_m_s);
        let velocity: [f64; 3] = std::array::from_fn(|k| {
            let tangential = azimuth.cos() * reference[k] + azimuth.sin() * second[k];
            speed * (-angle.cos() * normal[k] + angle.sin() * tangential)
        });
        Ok((site, velocity))
    }

    /// Run one propagation.
    pub fn propagate(&self, request: &Request) -> Result<Trajectory, PropagationError> {
        let run = Run {
            propagator: self,
            request,
            impacts: Vec::new(),
            samples: Vec::new(),
            statistics: Statistics::default(),
        };
        run.execute()
    }

    /// A time inside `step` at which the trajectory is inside Dimorphos or
    /// Didymos by more than [`MISSED_TOUCHDOWN_DEPTH`]: an entry the event
    /// search, which samples a step at a few points only, did not see (a low
    /// hop inside one step, a fast chord through a body between two
    /// samples). Steps that pass near a body (within its largest semi-axis
    /// plus the step's chord) are sampled at [`CROSSING_CHECK_SAMPLES`]
    /// points and at their end; others only at their end.
    fn missed_crossing(&self, step: &AcceptedStep<'_, 6>, pass_through: bool) -> Option<f64> {
        let start = step.evaluate(step.t_start);
        let chord = crate::vector::distance(position(&start), position(&step.y_end));
        let dimorphos = self.dimorphos.surface();
        let inside_dimorphos = |y: &[f64; 6]| {
            !pass_through
                && dimorphos.surface_function(self.dynamics.secondary_body_position(position(y)))
                    < 1.0 - MISSED_TOUCHDOWN_DEPTH
        };
        let inside_didymos = |t: f64, y: &[f64; 6]| {
            self.didymos_surface
                .surface_function(self.dynamics.primary_body_position(t, position(y)))
                < 1.0 - MISSED_TOUCHDOWN_DEPTH
        };
        if inside_dimorphos(&step.y_end) || inside_didymos(step.t_end, &step.y_end) {
            return Some(step.t_end);
        }
        let largest = |axes: [f64; 3]| axes.iter().copied().fold(0.0, f64::max);
        let near = |centre: [f64; 3], radius: f64| {
            let reach = radius + chord;
            crate::vector::distance(position(&start), centre) < reach
                || crate::vector::distance(position(&step.y_end), centre) < reach
        };
        let near_dimorphos = near(
            self.dynamics.secondary_position(),
            largest(dimorphos.semi_axes()),
        );
        let near_didymos = near(
            [-self.dynamics.mu(), 0.0, 0.0],
            largest(self.didymos_surface.semi_axes()),
        );
        if !(near_dimorphos || near_didymos) {
            return None;
        }
        (1..=CROSSING_CHECK_SAMPLES).find_map(|k| {
            let t = step.t_start
                + (step.t_end - step.t_start) * k as f64 / (CROSSING_CHECK_SAMPLES + 1) as f64;
            let y = step.evaluate(t);
            ((near_dimorphos && inside_dimorphos(&y)) || (near_didymos && inside_didymos(t, &y)))
                .then_some(t)
        })
    }

    /// The events of an arc, in index order: Dimorphos touchdown (never
    /// met with `pass_through`), Didymos touchdown, escape, and (if asked)
    /// the deployment distance.
    fn events(&self, deployment: bool, pass_through: bool) -> Vec<Event<'_, 6>> {
        let dimorphos = self.dimorphos.surface();
        let mut events = vec![
            Event::new(
                move |_t, y: &[f64; 6]| {
                    if pass_through {
                        return 1.0;
                    }
                    dimorphos.surface_function(self.dynamics.secondary_body_position(position(y)))
                        - 1.0
                },
                CrossingDirection::Falling,
                EventAction::Stop,
            )
            .with_value_tolerance(TOUCHDOWN_TOLERANCE),
            Event::new(
                move |t, y: &[f64; 6]| {
                    self.didymos_surface
                        .surface_function(self.dynamics.primary_body_position(t, position(y)))
                        - 1.0
                },
                CrossingDirection::Falling,
                EventAction::Stop,
            )
            .with_value_tolerance(TOUCHDOWN_TOLERANCE),
            Event::new(
                move |_t, y: &[f64; 6]| norm(position(y)) - self.escape_radius,
                CrossingDirection::Rising,
                EventAction::Stop,
            ),
        ];
        if deployment {
            events.push(Event::new(
                move |_t, y: &[f64; 6]| norm(position(y)) - self.deployment_radius,
                CrossingDirection::Rising,
                EventAction::Stop,
            ));
        }
        events
    }
}

/// What follows a Dimorphos touchdown.
enum AfterBounce {
    /// A hop from this state.
    Fly([f64; 6]),
    /// A slide from this state (on the surface, tangential velocity).
    Slide([f64; 6]),
    /// The end, with its final state.
    End(Outcome, [f64; 6]),
}

/// The state of one running propagation.
struct Run<'a> {
    propagator: &'a Propagator,
    request: &'a Request,
    impacts: Vec<ImpactRecord>,
    samples: Vec<StateSample>,
    statistics: Statistics,
}

impl Run<'_> {
    fn bounces(&self) -> u32 {
        u32::try_from(self.impacts.len()).unwrap_or(u32::MAX)
    }

    fn finish(self, outcome: Outcome, end_time: f64, end_state: [f64; 6]) -> Trajectory {
        let mut samples = self.samples;
        if samples
            .last()
            .is_none_or(|s| s.t != end_time || s.state != end_state)
        {
            samples.push(StateSample {
                t: end_time,
                state: end_state,
            });
        }
        Trajectory {
            outcome,
            impacts: self.impacts,
            samples,
            end_time,
            end_state,
            statistics: self.statistics,
        }
    }

    /// Bounce at a Dimorphos touchdown: the next state in flight or
    /// sliding, or the end (settled at rest, or still hopping at the bounce
    /// limit) with its final state.
    fn impact(&mut self, t: f64, y: [f64; 6]) -> Result<AfterBounce, PropagationError> {
        let p = self.propagator;
        let body_position = p.dynamics.secondary_body_position(position(&y));
        let key = DrawKey::new(
            self.request.run_seed,
            self.request.sample_index,
            self.impacts.len() as u64,
        );
        let resolution = p
            .dimorphos
            .resolve_impact(t, body_position, velocity(&y), key)?;
        self.impacts.push(resolution.record);
        Ok(match resolution.after {
            AfterImpact::Rebound { velocity: v } => {
                AfterBounce::Fly([y[0], y[1], y[2], v[0], v[1], v[2]])
            }
            AfterImpact::Slide {
                position: start,
                velocity: v,
            } => {
                let centre = p.dynamics.secondary_position();
                AfterBounce::Slide([
                    start[0] + centre[0],
                    start[1] + centre[1],
                    start[2] + centre[2],
                    v[0],
                    v[1],
                    v[2],
                ])
            }
            AfterImpact::Settled { .. } => {
                let (outcome, state) = self.settled_at(t, &y)?;
                AfterBounce::End(outcome, state)
            }
            AfterImpact::BounceLimit { velocity: v } => {
                let outcome = Outcome::StillHopping {
                    time: t,
                    bounces: self.bounces(),
                    at_bounce_limit: true,
                    sliding: false,
                };
                AfterBounce::End(outcome, [y[0], y[1], y[2], v[0], v[1], v[2]])
            }
        })
    }

    /// A lander at rest at `y` (synodic) at time `t`: settled there, on the
    /// surface point radially below (or above) it.
    fn settled_at(&self, t: f64, y: &[f64; 6]) -> Result<(Outcome, [f64; 6]), PropagationError> {
        let p = self.propagator;
        let rest = p
            .dimorphos
            .surface()
            .radial_projection(p.dynamics.secondary_body_position(position(y)))?;
        let centre = p.dynamics.secondary_position();
        let outcome = Outcome::Settled {
            site: SurfaceSite {
                position: rest,
                coordinates: p.dimorphos.surface().latitude_longitude(rest),
            },
            time: t,
            bounces: self.bounces(),
        };
        let state = [
            rest[0] + centre[0],
            rest[1] + centre[1],
            rest[2] + centre[2],
            0.0,
            0.0,
            0.0,
        ];
        Ok((outcome, state))
    }

    fn execute(mut self) -> Result<Trajectory, PropagationError> {
        let p = self.propagator;
        let request = *self.request;
        let (t0, mut y) = match request.start {
            Start::State { t0, state } => {
                if state.iter().any(|v| !v.is_finite()) {
                    return Err(PropagationError::InitialState(format!(
                        "not finite: {state:?}"
                    )));
                }
                let inside_dimorphos = p
                    .dimorphos
                    .surface()
                    .surface_function(p.dynamics.secondary_body_position(position(&state)))
                    < 1.0 - TOUCHDOWN_TOLERANCE;
                let inside_didymos = p
                    .didymos_surface
                    .surface_function(p.dynamics.primary_body_position(t0, position(&state)))
                    < 1.0;
                if inside_dimorphos || inside_didymos {
                    return Err(PropagationError::InitialState(format!(
                        "starts inside {}",
                        if inside_dimorphos {
                            "Dimorphos"
                        } else {
                            "Didymos"
                        }
                    )));
                }
                (t0, state)
            }
            Start::Landing { t0, condition } => {
                let (site, v) = p.landing_state(&condition)?;
                let r = [
                    site[0] + p.dynamics.secondary_position()[0],
                    site[1],
                    site[2],
                ];
                (t0, [r[0], r[1], r[2], v[0], v[1], v[2]])
            }
        };
        if !request.span.is_finite() || request.span == 0.0 {
            return Err(PropagationError::InitialState(format!(
                "span must be finite and non-zero, got {}",
                request.span
            )));
        }
        let t_end = t0 + request.span;
        self.samples.push(StateSample { t: t0, state: y });
        let mut t = t0;
        let mut sliding = false;
        if let Start::Landing { .. } = request.start {
            match self.impact(t, y)? {
                AfterBounce::Fly(next) => y = next,
                AfterBounce::Slide(next) => {
                    y = next;
                    sliding = true;
                }
                AfterBounce::End(outcome, state) => return Ok(self.finish(outcome, t, state)),
            }
            self.samples.push(StateSample { t, state: y });
        }
        let pass_through = request.impacts == ImpactMode::PassThrough;
        let events = p.events(request.stop_at_deployment_distance, pass_through);
        loop {
            if sliding {
                sliding = false;
                match self.slide(t, y, t_end)? {
                    SlideEnd::LiftOff {
                        t: t_lift,
                        y: y_lift,
                    } => {
                        t = t_lift;
                        y = y_lift;
                        self.samples.push(StateSample { t, state: y });
                        continue;
                    }
                    SlideEnd::Rest {
                        t: t_rest,
                        y: y_rest,
                    } => {
                        let (outcome, state) = self.settled_at(t_rest, &y_rest)?;
                        return Ok(self.finish(outcome, t_rest, state));
                    }
                    SlideEnd::End {
                        t: t_last,
                        y: y_last,
                    } => {
                        let outcome = Outcome::StillHopping {
                            time: t_last,
                            bounces: self.bounces(),
                            at_bounce_limit: false,
                            sliding: true,
                        };
                        return Ok(self.finish(outcome, t_last, y_last));
                    }
                    SlideEnd::Failed {
                        t: t_last,
                        y: y_last,
                    } => {
                        let outcome = Outcome::IntegrationFailed {
                            time: t_last,
                            bounces: self.bounces(),
                        };
                        return Ok(self.finish(outcome, t_last, y_last));
                    }
                }
            }
            // A hop shorter than the event sampling within one step can slip
            // through unseen (start at E ≈ 1, end inside the body). Every
            // accepted step end is checked; if it lies inside Dimorphos the
            // arc is integrated again with a smaller maximum step.
            let mut max_step = p.settings.max_step_size;
            let mut attempts = 0;
            let (arc, arc_samples) = loop {
                let mut integrator = Dop853::new(Settings {
                    max_step_size: max_step,
                    ..p.settings
                })?;
                let mut arc_samples = Vec::new();
                let mut missed_at = None;
                let interval = request.sample_interval;
                let mut observer = |step: &AcceptedStep<'_, 6>| {
                    if let Some(t_inside) = p.missed_crossing(step, pass_through) {
                        missed_at = Some(t_inside);
                        return ControlFlow::Break(());
                    }
                    if let Some(interval) = interval {
                        for time in step.grid_times(t0, interval) {
                            arc_samples.push(StateSample {
                                t: time,
                                state: step.evaluate(time),
                            });
                        }
                    }
                    ControlFlow::Continue(())
                };
                let arc = integrator.integrate_with(
                    &mut &p.dynamics,
                    t,
                    y,
                    t_end,
                    &events,
                    Some(&mut observer),
                )?;
                add_statistics(&mut self.statistics, &arc.statistics);
                match missed_at {
                    Some(t_missed) if attempts < MAX_ARC_RETRIES => {
                        attempts += 1;
                        // A sixteenth of the distance to the miss, and at
                        // least a sixteenth of the last maximum step.
                        max_step = ((t_missed - t).abs() / 16.0).min(max_step / 16.0);
                    }
                    _ => break (arc, arc_samples),
                }
            };

            // Grid points past an event root belong to the step, not the arc.
            let direction = request.span.signum();
            self.samples.extend(
                arc_samples
                    .into_iter()
                    .filter(|s| (s.t - arc.t) * direction <= 0.0),
            );
            let bounces = self.bounces();
            let outcome = match arc.stop_reason {
                StopReason::ReachedEnd if bounces > 0 => Outcome::StillHopping {
                    time: arc.t,
                    bounces,
                    at_bounce_limit: false,
                    sliding: false,
                },
                StopReason::ReachedEnd => Outcome::InFlight {
                    time: arc.t,
                    bounces,
                },
                StopReason::Event { index: 0, .. } => {
                    if request.impacts == ImpactMode::Stop {
                        let rest = p.dynamics.secondary_body_position(position(&arc.y));
                        Outcome::ImpactedWithoutBounce {
                            time: arc.t,
                            site: SurfaceSite {
                                position: rest,
                                coordinates: p.dimorphos.surface().latitude_longitude(rest),
                            },
                            bounces,
                        }
                    } else {
                        self.samples.push(StateSample {
                            t: arc.t,
                            state: arc.y,
                        });
                        match self.impact(arc.t, arc.y)? {
                            AfterBounce::Fly(next) => y = next,
                            AfterBounce::Slide(next) => {
                                y = next;
                                sliding = true;
                            }
                            AfterBounce::End(outcome, state) => {
                                return Ok(self.finish(outcome, arc.t, state));
                            }
                        }
                        t = arc.t;
                        self.samples.push(StateSample { t, state: y });
                        continue;
                    }
                }
                StopReason::Event { index: 1, .. } => {
                    let body = p.dynamics.primary_body_position(arc.t, position(&arc.y));
                    // Velocity relative to Didymos' rotating surface.
                    let omega = p.dynamics.primary_spin().rate;
                    let r_rel = [arc.y[0] + p.dynamics.mu(), arc.y[1], arc.y[2]];
                    let v = velocity(&arc.y);
                    let relative = [v[0] + omega * r_rel[1], v[1] - omega * r_rel[0], v[2]];
                    Outcome::CrashedOnPrimary {
                        time: arc.t,
                        site: SurfaceSite {
                            position: body,
                            coordinates: p.didymos_surface.latitude_longitude(body),
                        },
                        speed: norm(relative),
                        bounces,
                    }
                }
                StopReason::Event { index: 2, .. } => Outcome::Escaped {
                    time: arc.t,
                    distance_from_barycentre: norm(position(&arc.y)),
                    bounces,
                },
                StopReason::Event { .. } => Outcome::ReachedDeploymentDistance {
                    time: arc.t,
                    bounces,
                },
                StopReason::Observer
                | StopReason::StepSizeUnderflow
                | StopReason::MaxStepsReached
                | StopReason::NonFiniteState => Outcome::IntegrationFailed {
                    time: arc.t,
                    bounces,
                },
            };
            return Ok(self.finish(outcome, arc.t, arc.y));
        }
    }
}

fn add_statistics(total: &mut Statistics, arc: &Statistics) {
    total.accepted_steps += arc.accepted_steps;
    total.rejected_steps += arc.rejected_steps;
    total.function_evaluations += arc.function_evaluations;
    total.event_function_evaluations += arc.event_function_evaluations;
}

/// Position part of a state.
pub fn position(y: &[f64; 6]) -> [f64; 3] {
    [y[0], y[1], y[2]]
}

/// Velocity part of a state.
pub fn velocity(y: &[f64; 6]) -> [f64; 3] {
    [y[3], y[4], y[5]]
}
