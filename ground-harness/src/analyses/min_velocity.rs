//! Minimum touchdown speed (model.md §5.2, after Celik 2017): the lowest
//! speed at which a lander touching down at a site, from a given incoming
//! direction, can have come ballistically from the deployment distance.
//!
//! # One speed
//!
//! From the touchdown (the site on Dimorphos' surface, velocity of speed v
//! along the incoming direction, at t = 0) the dynamics are integrated
//! backwards for the window (12 h by default). Reaching the deployment
//! distance r_dep from the barycentre first means the speed suffices; a
//! re-impact on Dimorphos, a crash on Didymos (the path would have come out
//! of Didymos), or the whole window without reaching r_dep means it is too
//! low. The minimum speed is found by bisection on v to a tolerance
//! (1e-4 cm/s by default: the map's purpose is a deployment Δv budget and a
//! go/no-go margin, whose uncertainties are millimetres per second; the
//! 1e-8 of the literature resolves nothing the dynamics' own uncertainty
//! does not swamp by four orders of magnitude). The result is the upper end
//! of the final bracket: a speed that was shown to suffice.
//!
//! # The set version
//!
//! With uncertain dynamics — each body's GM ±10 % and Dimorphos' gravity
//! uncertainty ([`crate::uncertainty`]) — the speed suffices only if every
//! node of a level-L sparse grid over those inputs reaches r_dep. A set
//! stops at its first failing node, and the node that failed last is tried
//! first; the nominal node is the centre of the box, so the set's minimum
//! is at least the nominal one, which starts its bracket.
//!
//! # One flip
//!
//! Bisection assumes the verdict flips once along the speed axis. After
//! each nominal bisection three speeds above the result (5, 10 and 20 %
//! higher) are checked; at a sample of sites (and wherever that check
//! fails) the speed is swept finely. Where it flips more than once the
//! site reports the lowest speed above which every swept speed suffices
//! (refined by bisection), flagged, never the first flip bisection hit.
//!
//! # Forward check
//!
//! From the state at r_dep found backwards, the dynamics are integrated
//! forwards to the first Dimorphos impact, which must be the touchdown:
//! the distance to the site (m) and the speed difference (cm/s) are
//! reported.

use crate::contact::OutcomeKind;
use crate::nci::sparse_grid::{GridError, SparseGrid};
use crate::nci::to_physical;
use crate::propagation::{ImpactMode, LandingCondition, PropagationError, Propagator, Request};
use crate::scenario::{Scenario, ScenarioError};
use crate::uncertainty::{
    DimorphosGravityUncertainty, UncertaintyError, apply_gm_factors, gm_factor_inputs,
};
use crate::valid_range::{ValidRange, format_number, inputs as range};
use crate::vector::distance;
use rayon::prelude::*;
use tables::InputSpec;

/// Default bisection tolerance (cm/s).
pub const DEFAULT_TOLERANCE_CM_S: f64 = 1e-4;
/// Highest speed searched (cm/s).
pub const DEFAULT_MAX_SPEED_CM_S: f64 = 200.0;
/// First upper bracket of a search without a neighbour (cm/s).
const FIRST_GUESS_CM_S: f64 = 10.0;
/// Relative widening of a neighbour's bracket while it does not bracket.
const WIDEN: f64 = 1.5;
/// Half-width of the bracket seeded from a neighbour's speed (relative).
const SEED_HALF_WIDTH: f64 = 0.05;
/// Speeds above a nominal result that must suffice too (relative).
const VERIFY_ABOVE: [f64; 3] = [1.05, 1.10, 1.20];
/// Speeds of a sweep.
pub const SWEEP_STEPS: usize = 120;
/// The forward check's limit on the distance from the site (m).
pub const FORWARD_POSITION_LIMIT_M: f64 = 1.0;
/// The forward check's limit on the speed difference (cm/s).
pub const FORWARD_SPEED_LIMIT_CM_S: f64 = 1e-3;
/// How often a found speed whose forward check fails is raised (by the
/// tolerance, doubling) before it is reported with the failed check.
const MAX_RAISES: u32 = 10;
/// Highest sparse-grid level of the set version.
pub const MAX_LEVEL: usize = 4;

/// Why the analysis could not be set up or run.
#[derive(Debug, thiserror::Error)]
pub enum MinVelocityError {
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
    /// The uncertainty could not be set up or applied.
    #[error(transparent)]
    Uncertainty(#[from] UncertaintyError),
    /// The sparse grid could not be built.
    #[error(transparent)]
    Grid(#[from] GridError),
}

impl From<ScenarioError> for MinVelocityError {
    fn from(error: ScenarioError) -> Self {
        Self::Scenario(Box::new(error))
    }
}

impl From<PropagationError> for MinVelocityError {
    fn from(error: PropagationError) -> Self {
        Self::Propagation(Box::new(error))
    }
}

/// Settings of the search (SI-like units at this edge).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct SearchConfig {
    /// Backward window (h).
    pub window_h: f64,
    /// Bisection tolerance (cm/s).
    pub tolerance_cm_s: f64,
    /// Highest speed searched (cm/s).
    pub max_speed_cm_s: f64,
    /// Sparse-grid level of the set version; `None`: nominal only.
    pub set_level: Option<usize>,
    /// Deployment distance from the barycentre (m); `None`: the scenario's
    /// (`outcome.deployment_distance_m`, 2 km by default).
    pub deployment_distance_m: Option<f64>,
}

impl Default for SearchConfig {
    /// 12 h, 1e-4 cm/s, up to 200 cm/s, set version at level 2.
    fn default() -> Self {
        SearchConfig {
            window_h: 12.0,
            tolerance_cm_s: DEFAULT_TOLERANCE_CM_S,
            max_speed_cm_s: DEFAULT_MAX_SPEED_CM_S,
            set_level: Some(2),
            deployment_distance_m: None,
        }
    }
}

/// A bracket `[lo, hi]` of the minimum: `lo` too low (or 0), `hi`
/// sufficient.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Bracket {
    /// A speed shown too low, or 0 (cm/s).
    pub lo_cm_s: f64,
    /// A speed shown to suffice (cm/s).
    pub hi_cm_s: f64,
}

/// The result of one bisection.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Search {
    /// The final bracket (its width at most the tolerance) and the
    /// verdicts it took.
    Found {
        /// Final bracket; `hi_cm_s` is the result.
        bracket: Bracket,
        /// Verdicts evaluated.
        evaluations: u32,
    },
    /// No speed up to the maximum suffices.
    NoneBelow {
        /// The maximum tried (cm/s).
        max_cm_s: f64,
        /// Verdicts evaluated.
        evaluations: u32,
    },
}

/// Finds the minimum speed at which `suffices` holds by bisection to
/// `tolerance_cm_s`, starting from `guess` (a neighbour's result: a
/// bracket of ±5 % around it, widened until it brackets) or from
/// [0, 10 cm/s] doubled up to `max_cm_s`. Assumes a single flip.
pub fn bisect<E>(
    mut suffices: impl FnMut(f64) -> Result<bool, E>,
    guess: Option<f64>,
    tolerance_cm_s: f64,
    max_cm_s: f64,
) -> Result<Search, E> {
    let mut evaluations = 0u32;
    let mut check = |v: f64, evaluations: &mut u32| {
        *evaluations += 1;
        suffices(v)
    };
    let (mut lo, mut hi) = match guess {
        Some(v) if v > 0.0 && v.is_finite() => {
            let mut hi = (v * (1.0 + SEED_HALF_WIDTH)).min(max_cm_s);
            while !check(hi, &mut evaluations)? {
                if hi >= max_cm_s {
                    return Ok(Search::NoneBelow {
                        max_cm_s,
                        evaluations,
                    });
                }
                hi = (hi * WIDEN).min(max_cm_s);
            }
            let mut lo = (v * (1.0 - SEED_HALF_WIDTH)).min(hi * (1.0 - SEED_HALF_WIDTH));
            while lo > tolerance_cm_s && check(lo, &mut evaluations)? {
                hi = lo;
                lo /= WIDEN;
            }
            if lo <= tolerance_cm_s {
                lo = 0.0;
            }
            (lo, hi)
        }
        _ => {
            let mut lo = 0.0;
            let mut hi = FIRST_GUESS_CM_S.min(max_cm_s);
            while !check(hi, &mut evaluations)? {
                if hi >= max_cm_s {
                    return Ok(Search::NoneBelow {
                        max_cm_s,
                        evaluations,
                    });
                }
                lo = hi;
                hi = (hi * 2.0).min(max_cm_s);
            }
            (lo, hi)
        }
    };
    while hi - lo > tolerance_cm_s {
        let mid = 0.5 * (lo + hi);
        if mid <= lo || mid >= hi {
            break;
        }
        if check(mid, &mut evaluations)? {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    Ok(Search::Found {
        bracket: Bracket {
            lo_cm_s: lo,
            hi_cm_s: hi,
        },
        evaluations,
    })
}

/// The verdicts of a fine sweep of the speed.
#[derive(Debug, Clone, PartialEq)]
pub struct Sweep {
    /// Speeds swept (cm/s), increasing.
    pub speeds_cm_s: Vec<f64>,
    /// Whether each suffices.
    pub suffices: Vec<bool>,
}

impl Sweep {
    /// Sweeps `steps` speeds evenly over [lo, hi].
    pub fn run<E>(
        mut suffices: impl FnMut(f64) -> Result<bool, E>,
        lo_cm_s: f64,
        hi_cm_s: f64,
        steps: usize,
    ) -> Result<Sweep, E> {
        let steps = steps.max(2);
        let speeds_cm_s: Vec<f64> = (0..steps)
            .map(|k| lo_cm_s + (hi_cm_s - lo_cm_s) * k as f64 / (steps - 1) as f64)
            .collect();
        let suffices = speeds_cm_s
            .iter()
            .map(|v| suffices(*v))
            .collect::<Result<Vec<bool>, E>>()?;
        Ok(Sweep {
            speeds_cm_s,
            suffices,
        })
    }

    /// Number of changes of verdict along the sweep.
    pub fn flips(&self) -> usize {
        self.suffices.windows(2).filter(|w| w[0] != w[1]).count()
    }

    /// The bracket of the last change from too low to sufficient, above
    /// which every swept speed suffices; `None` if the highest swept speed
    /// is too low or nothing changes.
    pub fn last_rise(&self) -> Option<Bracket> {
        if !self.suffices.last().copied().unwrap_or(false) {
            return None;
        }
        let k = self.suffices.iter().rposition(|s| !s)?;
        Some(Bracket {
            lo_cm_s: self.speeds_cm_s[k],
            hi_cm_s: self.speeds_cm_s[k + 1],
        })
    }

    /// The lowest swept speed that suffices.
    pub fn first_sufficient_cm_s(&self) -> Option<f64> {
        self.suffices
            .iter()
            .position(|s| *s)
            .map(|k| self.speeds_cm_s[k])
    }
}

/// What [`minimum_speed`] found.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MinimumSpeed {
    /// The final bracket (`hi_cm_s` the result); `None` if no speed up to
    /// the maximum suffices, or none above which every speed does.
    pub bracket: Option<Bracket>,
    /// Whether the verdict flips more than once.
    pub multiple_flips: bool,
    /// With multiple flips, the lowest swept speed that suffices.
    pub first_sufficient_cm_s: Option<f64>,
    /// Whether the speed was swept.
    pub swept: bool,
}

/// The minimum speed at which `suffices` holds, robust to several flips:
/// bisection from `guess` ([`bisect`]), then three speeds 5, 10 and 20 %
/// above the result must suffice. With `sweep`, or when one of them does
/// not, the speed is swept ([`SWEEP_STEPS`] speeds) from half to twice the
/// result, and on to the maximum if twice the result is too low; more than
/// one flip then gives the lowest speed above which every swept speed
/// suffices, refined by bisection in its sweep bracket, flagged, with the
/// first sufficient swept speed beside it.
pub fn minimum_speed<E>(
    mut suffices: impl FnMut(f64) -> Result<bool, E>,
    guess: Option<f64>,
    sweep: bool,
    tolerance_cm_s: f64,
    max_cm_s: f64,
) -> Result<MinimumSpeed, E> {
    let search = bisect(&mut suffices, guess, tolerance_cm_s, max_cm_s)?;
    let Search::Found { bracket, .. } = search else {
        return Ok(MinimumSpeed {
            bracket: None,
            multiple_flips: false,
            first_sufficient_cm_s: None,
            swept: false,
        });
    };
    let mut suspect = false;
    for factor in VERIFY_ABOVE {
        if !suffices((bracket.hi_cm_s * factor).min(max_cm_s))? {
            suspect = true;
            break;
        }
    }
    if !(sweep || suspect) {
        return Ok(MinimumSpeed {
            bracket: Some(bracket),
            multiple_flips: false,
            first_sufficient_cm_s: None,
            swept: false,
        });
    }
    let top = (2.0 * bracket.hi_cm_s).min(max_cm_s);
    let mut result = Sweep::run(&mut suffices, 0.5 * bracket.hi_cm_s, top, SWEEP_STEPS)?;
    if !result.suffices.last().copied().unwrap_or(false) && top < max_cm_s {
        let more = Sweep::run(&mut suffices, top, max_cm_s, SWEEP_STEPS)?;
        result.speeds_cm_s.extend(more.speeds_cm_s);
        result.suffices.extend(more.suffices);
    }
    let multiple_flips = suspect || result.flips() > 1;
    if !multiple_flips {
        return Ok(MinimumSpeed {
            bracket: Some(bracket),
            multiple_flips,
            first_sufficient_cm_s: None,
            swept: true,
        });
    }
    let refined = match result.last_rise() {
        Some(mut rise) => {
            while rise.hi_cm_s - rise.lo_cm_s > tolerance_cm_s {
                let mid = 0.5 * (rise.lo_cm_s + rise.hi_cm_s);
                if mid <= rise.lo_cm_s || mid >= rise.hi_cm_s {
                    break;
                }
                if suffices(mid)? {
                    rise.hi_cm_s = mid;
                } else {
                    rise.lo_cm_s = mid;
                }
            }
            Some(rise)
        }
        None => None,
    };
    Ok(MinimumSpeed {
        bracket: refined,
        multiple_flips,
        first_sufficient_cm_s: result.first_sufficient_cm_s(),
        swept: true,
    })
}

/// A touchdown direction and site, without the speed.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Touchdown {
    /// Site latitude (deg).
    pub latitude_deg: f64,
    /// Site longitude (deg).
    pub longitude_deg: f64,
    /// Impact angle from the inward normal (deg).
    pub impact_angle_deg: f64,
    /// Azimuth of the tangential velocity (deg, see [`LandingCondition`]).
    pub azimuth_deg: f64,
}

impl Touchdown {
    /// The landing condition at `speed_cm_s`.
    pub fn at(&self, speed_cm_s: f64) -> LandingCondition {
        LandingCondition {
            latitude_deg: self.latitude_deg,
            longitude_deg: self.longitude_deg,
            speed_m_s: speed_cm_s * 1e-2,
            impact_angle_deg: self.impact_angle_deg,
            azimuth_deg: self.azimuth_deg,
        }
    }
}

/// The forward check of one found speed.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ForwardCheck {
    /// Distance of the forward touchdown from the site (m); infinite if the
    /// forward run did not touch down on Dimorphos.
    pub position_error_m: f64,
    /// |forward touchdown speed − the found speed| (cm/s).
    pub speed_error_cm_s: f64,
    /// How the forward run ended (`impacted_without_bounce` when it
    /// touched down on Dimorphos).
    #[serde(serialize_with = "outcome_name")]
    pub outcome: OutcomeKind,
}

impl ForwardCheck {
    /// Whether the forward run touched down within [`FORWARD_POSITION_LIMIT_M`]
    /// of the site and [`FORWARD_SPEED_LIMIT_CM_S`] of the speed.
    pub fn passes(&self) -> bool {
        self.outcome == OutcomeKind::ImpactedWithoutBounce
            && self.position_error_m <= FORWARD_POSITION_LIMIT_M
            && self.speed_error_cm_s <= FORWARD_SPEED_LIMIT_CM_S
    }
}

fn outcome_name<S: serde::Serializer>(
    kind: &OutcomeKind,
    serializer: S,
) -> Result<S::Ok, S::Error> {
    serializer.serialize_str(kind.as_str())
}

/// The minimum speed of one touchdown, nominal or for a set.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SpeedResult {
    /// The minimum speed (cm/s): the upper end of the final bracket; `None`
    /// if nothing up to the maximum suffices.
    pub speed_cm_s: Option<f64>,
    /// The final bracket.
    pub bracket: Option<Bracket>,
    /// Backward trajectories this search cost.
    pub trajectories: u64,
    /// The forward check.
    pub forward: Option<ForwardCheck>,
    /// Whether the verdict was found to flip more than once (then the speed
    /// is the lowest above which every swept speed suffices).
    pub multiple_flips: bool,
    /// With multiple flips, the lowest swept speed that suffices (cm/s).
    pub first_sufficient_cm_s: Option<f64>,
    /// The node of the set whose failure bounded the result from below
    /// (the set version).
    pub critical_node: Option<usize>,
    /// How far the speed was raised above the bisection's result for its
    /// forward check to pass (cm/s; 0 almost everywhere). A minimum set by
    /// a graze — the backward path just clearing Didymos — is where the
    /// verdict flips, so the path found backwards may touch Didymos when
    /// integrated forwards from 2 km; a speed a few tolerances higher
    /// clears it both ways.
    pub raised_cm_s: f64,
}

impl SpeedResult {
    /// Checks a result read back (a shard's row): its speed is the upper
    /// end of its bracket plus what the forward check raised it by, the
    /// bracket is ordered and at most `tolerance_cm_s` wide, nothing is
    /// negative, and nothing exceeds `max_speed_cm_s`. A speed edited by
    /// hand (or a row of another search) fails.
    pub fn check(&self, tolerance_cm_s: f64, max_speed_cm_s: f64) -> Result<(), String> {
        let (Some(speed), Some(bracket)) = (self.speed_cm_s, self.bracket) else {
            return match (self.speed_cm_s, self.bracket) {
                (None, None) => Ok(()),
                _ => Err("a speed without its bracket, or a bracket without its speed".into()),
            };
        };
        let Bracket { lo_cm_s, hi_cm_s } = bracket;
        let finite = [speed, lo_cm_s, hi_cm_s, self.raised_cm_s]
            .iter()
            .all(|v| v.is_finite());
        if !finite || lo_cm_s < 0.0 || self.raised_cm_s < 0.0 {
            return Err(format!(
                "speed {speed} cm/s, bracket [{lo_cm_s}, {hi_cm_s}], raised {}: not finite or negative",
                self.raised_cm_s
            ));
        }
        if !(lo_cm_s <= hi_cm_s && hi_cm_s - lo_cm_s <= tolerance_cm_s * (1.0 + 1e-9)) {
            return Err(format!(
                "bracket [{lo_cm_s}, {hi_cm_s}] cm/s is not a bracket of width at most the tolerance {tolerance_cm_s} cm/s"
            ));
        }
        if speed < lo_cm_s || speed > max_speed_cm_s {
            return Err(format!(
                "speed {speed} cm/s lies outside its bracket's lower end {lo_cm_s} cm/s and the largest speed {max_speed_cm_s} cm/s"
            ));
        }
        if (speed - (hi_cm_s + self.raised_cm_s)).abs() > 1e-9 * speed.abs().max(1.0) {
            return Err(format!(
                "speed {speed} cm/s is not its bracket's upper end {hi_cm_s} cm/s raised by {} cm/s",
                self.raised_cm_s
            ));
        }
        Ok(())
    }
}

/// Both results of one touchdown.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct TouchdownResult {
    /// The touchdown.
    pub touchdown: Touchdown,
    /// Nominal dynamics.
    pub nominal: SpeedResult,
    /// The set version, if asked.
    pub set: Option<SpeedResult>,
    /// Whether a fine sweep of the nominal speed was run here.
    pub swept: bool,
}

/// What a backward run found.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Verdict {
    /// It reached r_dep at `time` in `state` (synodic, dimensionless).
    Reached { time: f64, state: [f64; 6] },
    /// Too low: how the run ended.
    TooLow(OutcomeKind),
}

/// Everything needed to search minimum speeds in one scenario.
#[derive(Debug, Clone)]
pub struct MinVelocity {
    config: SearchConfig,
    scenario_name: String,
    base: Propagator,
    gravity: DimorphosGravityUncertainty,
    inputs: Vec<InputSpec<f64>>,
    /// One propagator per node of the set's grid (the nominal one first).
    nodes: Vec<Propagator>,
    node_order: Vec<usize>,
    span: f64,
}

fn check_value(name: &'static str, value: f64, valid: ValidRange) -> Result<f64, MinVelocityError> {
    valid
        .check(value)
        .map_err(|expected| MinVelocityError::Parameter {
            name,
            value: format_number(value),
            expected,
        })
}

impl MinVelocity {
    /// The analysis of `scenario` with `config`, every value checked.
    pub fn new(scenario: &Scenario, config: SearchConfig) -> Result<MinVelocity, MinVelocityError> {
        check_value("--hours", config.window_h, range::DURATION_H)?;
        check_value(
            "--tolerance-cm-s",
            config.tolerance_cm_s,
            range::SPEED_TOLERANCE_CM_S,
        )?;
        check_value(
            "--max-speed-cm-s",
            config.max_speed_cm_s,
            range::TOUCHDOWN_SPEED_CM_S,
        )?;
        if config.tolerance_cm_s >= config.max_speed_cm_s {
            return Err(MinVelocityError::Parameter {
                name: "--tolerance-cm-s",
                value: format_number(config.tolerance_cm_s),
                expected: "below --max-speed-cm-s".into(),
            });
        }
        if let Some(level) = config.set_level
            && level > MAX_LEVEL
        {
            return Err(MinVelocityError::Parameter {
                name: "--level",
                value: level.to_string(),
                expected: format!("a sparse-grid level in 0..={MAX_LEVEL}"),
            });
        }
        let mut base = Propagator::from_scenario(scenario)?;
        if let Some(distance_m) = config.deployment_distance_m {
            check_value(
                "--deployment-distance-m",
                distance_m,
                range::DEPLOYMENT_DISTANCE_M,
            )?;
            let radius = base.units().length_from_m(distance_m);
            // A sphere the backward runs can reach from the surface: beyond
            // both bodies, inside the escape radius.
            let secondary_x = base.dynamics().secondary_position()[0];
            let outermost = secondary_x + base.dimorphos().surface().semi_axes()[0];
            if radius <= outermost || radius >= base.escape_radius() {
                return Err(MinVelocityError::Parameter {
                    name: "--deployment-distance-m",
                    value: format_number(distance_m),
                    expected: format!(
                        "expected a distance beyond Dimorphos' far side ({:.1} m from the barycentre) and inside the scenario's escape radius ({} m)",
                        base.units().length_to_m(outermost),
                        format_number(base.units().length_to_m(base.escape_radius()))
                    ),
                });
            }
            base = base.with_deployment_radius(radius)?;
        }
        let span = base.units().time_from_h(config.window_h);
        let gravity = DimorphosGravityUncertainty::from_scenario(scenario)?;
        let mut inputs = gm_factor_inputs()?;
        inputs.extend(gravity.inputs()?);
        let mut nodes = Vec::new();
        if let Some(level) = config.set_level {
            let grid = SparseGrid::new(inputs.len(), level)?;
            let centre = grid
                .nodes()
                .iter()
                .position(|t| t.iter().all(|v| *v == 0.0))
                .unwrap_or(0);
            let mut order: Vec<usize> = (0..grid.len()).collect();
            order.swap(0, centre);
            for &k in &order {
                let xi = to_physical(&inputs, &grid.nodes()[k]);
                let scaled = apply_gm_factors(&base, xi[0], xi[1])?;
                nodes.push(gravity.apply(&scaled, &xi[2..])?);
            }
        }
        let node_order = (0..nodes.len()).collect();
        Ok(MinVelocity {
            config,
            scenario_name: scenario.source.name.clone(),
            base,
            gravity,
            inputs,
            nodes,
            node_order,
            span,
        })
    }

    /// The configuration.
    pub fn config(&self) -> &SearchConfig {
        &self.config
    }

    /// The scenario's name.
    pub fn scenario_name(&self) -> &str {
        &self.scenario_name
    }

    /// The uncertain inputs of the set version.
    pub fn inputs(&self) -> &[InputSpec<f64>] {
        &self.inputs
    }

    /// Dimorphos' gravity uncertainty.
    pub fn gravity(&self) -> &DimorphosGravityUncertainty {
        &self.gravity
    }

    /// Nodes of the set version (0 if nominal only).
    pub fn set_nodes(&self) -> usize {
        self.nodes.len()
    }

    /// The nominal propagator.
    pub fn propagator(&self) -> &Propagator {
        &self.base
    }

    /// The backward run of `propagator` from the touchdown at `speed_cm_s`.
    fn verdict(
        &self,
        propagator: &Propagator,
        touchdown: &Touchdown,
        speed_cm_s: f64,
    ) -> Result<Verdict, MinVelocityError> {
        let (site, v) = propagator.landing_state(&touchdown.at(speed_cm_s))?;
        let centre = propagator.dynamics().secondary_position();
        let state = [
            site[0] + centre[0],
            site[1] + centre[1],
            site[2] + centre[2],
            v[0],
            v[1],
            v[2],
        ];
        let trajectory = propagator.propagate(&Request {
            impacts: ImpactMode::Stop,
            stop_at_deployment_distance: true,
            ..Request::from_state(0.0, state, -self.span)
        })?;
        Ok(match trajectory.outcome.kind() {
            OutcomeKind::ReachedDeploymentDistance => Verdict::Reached {
                time: trajectory.end_time,
                state: trajectory.end_state,
            },
            other => Verdict::TooLow(other),
        })
    }

    /// Forward from the r_dep state of a sufficient speed to the first
    /// Dimorphos impact, compared with the touchdown.
    fn forward_check(
        &self,
        propagator: &Propagator,
        touchdown: &Touchdown,
        speed_cm_s: f64,
    ) -> Result<Option<ForwardCheck>, MinVelocityError> {
        let Verdict::Reached { time, state } = self.verdict(propagator, touchdown, speed_cm_s)?
        else {
            return Ok(None);
        };
        let margin = propagator.units().time_from_h(0.5);
        let forward = propagator.propagate(&Request {
            impacts: ImpactMode::Stop,
            ..Request::from_state(time, state, -time + margin)
        })?;
        let units = propagator.units();
        let (site, _) = propagator.landing_state(&touchdown.at(speed_cm_s))?;
        let check = match forward.outcome.kind() {
            OutcomeKind::ImpactedWithoutBounce => {
                let body = propagator.dynamics().secondary_body_position([
                    forward.end_state[0],
                    forward.end_state[1],
                    forward.end_state[2],
                ]);
                let speed = crate::vector::norm([
                    forward.end_state[3],
                    forward.end_state[4],
                    forward.end_state[5],
                ]);
                ForwardCheck {
                    position_error_m: units.length_to_m(distance(body, site)),
                    speed_error_cm_s: (units.speed_to_cm_s(speed) - speed_cm_s).abs(),
                    outcome: OutcomeKind::ImpactedWithoutBounce,
                }
            }
            other => ForwardCheck {
                position_error_m: f64::INFINITY,
                speed_error_cm_s: f64::INFINITY,
                outcome: other,
            },
        };
        Ok(Some(check))
    }

    /// Whether `speed_cm_s` suffices for the nominal dynamics.
    fn nominal_suffices(
        &self,
        touchdown: &Touchdown,
        speed_cm_s: f64,
        runs: &mut u64,
    ) -> Result<bool, MinVelocityError> {
        *runs += 1;
        Ok(matches!(
            self.verdict(&self.base, touchdown, speed_cm_s)?,
            Verdict::Reached { .. }
        ))
    }

    /// Whether `speed_cm_s` suffices for every node, trying `order` first
    /// to last and moving a failing node to the front.
    fn set_suffices(
        &self,
        touchdown: &Touchdown,
        speed_cm_s: f64,
        order: &mut Vec<usize>,
        runs: &mut u64,
    ) -> Result<bool, MinVelocityError> {
        for position in 0..order.len() {
            let node = order[position];
            *runs += 1;
            if let Verdict::TooLow(_) = self.verdict(&self.nodes[node], touchdown, speed_cm_s)? {
                order.remove(position);
                order.insert(0, node);
                return Ok(false);
            }
        }
        Ok(true)
    }

    /// The nominal minimum at `touchdown`, seeded by `guess`, with its
    /// forward check; see [`minimum_speed`] for `sweep`.
    fn nominal(
        &self,
        touchdown: &Touchdown,
        guess: Option<f64>,
        sweep: bool,
    ) -> Result<(SpeedResult, bool), MinVelocityError> {
        let mut runs = 0u64;
        let found = minimum_speed(
            |v| self.nominal_suffices(touchdown, v, &mut runs),
            guess,
            sweep,
            self.config.tolerance_cm_s,
            self.config.max_speed_cm_s,
        )?;
        let Some(bracket) = found.bracket else {
            let mut result = self.not_found(runs);
            result.multiple_flips = found.multiple_flips;
            result.first_sufficient_cm_s = found.first_sufficient_cm_s;
            return Ok((result, found.swept));
        };
        let (speed, forward) = self.confirm(
            &self.base,
            touchdown,
            bracket.hi_cm_s,
            |v, runs| self.nominal_suffices(touchdown, v, runs),
            &mut runs,
        )?;
        Ok((
            SpeedResult {
                speed_cm_s: Some(speed),
                bracket: Some(bracket),
                trajectories: runs,
                forward,
                multiple_flips: found.multiple_flips,
                first_sufficient_cm_s: found.first_sufficient_cm_s,
                critical_node: None,
                raised_cm_s: speed - bracket.hi_cm_s,
            },
            found.swept,
        ))
    }

    /// The forward check of `found_cm_s` on `propagator`; if it fails, the
    /// speed is raised by the tolerance, doubling, to a speed that still
    /// `suffices` and passes, at most [`MAX_RAISES`] times. Returns the
    /// speed and its check (the found speed and its failed check if no
    /// raise passes).
    fn confirm(
        &self,
        propagator: &Propagator,
        touchdown: &Touchdown,
        found_cm_s: f64,
        mut suffices: impl FnMut(f64, &mut u64) -> Result<bool, MinVelocityError>,
        runs: &mut u64,
    ) -> Result<(f64, Option<ForwardCheck>), MinVelocityError> {
        let first = self.forward_check(propagator, touchdown, found_cm_s)?;
        *runs += 2;
        if first.is_none_or(|f| f.passes()) {
            return Ok((found_cm_s, first));
        }
        let mut speed = found_cm_s;
        let mut step = self.config.tolerance_cm_s;
        for _ in 0..MAX_RAISES {
            speed += step;
            step *= 2.0;
            if speed > self.config.max_speed_cm_s {
                break;
            }
            if !suffices(speed, runs)? {
                continue;
            }
            let check = self.forward_check(propagator, touchdown, speed)?;
            *runs += 2;
            if check.is_some_and(|f| f.passes()) {
                return Ok((speed, check));
            }
        }
        Ok((found_cm_s, first))
    }

    fn not_found(&self, runs: u64) -> SpeedResult {
        SpeedResult {
            speed_cm_s: None,
            bracket: None,
            trajectories: runs,
            forward: None,
            multiple_flips: false,
            first_sufficient_cm_s: None,
            critical_node: None,
            raised_cm_s: 0.0,
        }
    }

    /// The set's minimum at `touchdown`, at least `nominal_cm_s`.
    fn set(
        &self,
        touchdown: &Touchdown,
        seed_cm_s: f64,
        order: &mut Vec<usize>,
    ) -> Result<SpeedResult, MinVelocityError> {
        let mut runs = 0u64;
        let mut last_failed = None;
        let search = bisect(
            |v| {
                let ok = self.set_suffices(touchdown, v, order, &mut runs)?;
                if !ok {
                    last_failed = order.first().copied();
                }
                Ok::<bool, MinVelocityError>(ok)
            },
            Some(seed_cm_s),
            self.config.tolerance_cm_s,
            self.config.max_speed_cm_s,
        )?;
        let Search::Found { bracket, .. } = search else {
            return Ok(self.not_found(runs));
        };
        let critical = last_failed.unwrap_or(0);
        let (speed, forward) = self.confirm(
            &self.nodes[critical],
            touchdown,
            bracket.hi_cm_s,
            |v, runs| self.set_suffices(touchdown, v, order, runs),
            &mut runs,
        )?;
        Ok(SpeedResult {
            speed_cm_s: Some(speed),
            bracket: Some(bracket),
            trajectories: runs,
            forward,
            multiple_flips: false,
            first_sufficient_cm_s: None,
            critical_node: Some(critical),
            raised_cm_s: speed - bracket.hi_cm_s,
        })
    }

    /// Both results at one touchdown.
    pub fn touchdown(
        &self,
        touchdown: &Touchdown,
        guess: Option<(f64, Option<f64>)>,
        sweep: bool,
        order: &mut Vec<usize>,
    ) -> Result<TouchdownResult, MinVelocityError> {
        let (nominal, swept) = self.nominal(touchdown, guess.map(|g| g.0), sweep)?;
        // The set's minimum is at least the nominal one; a neighbour's
        // ratio of the two predicts it.
        let ratio = match guess {
            Some((nominal_cm_s, Some(set_cm_s))) if nominal_cm_s > 0.0 => {
                (set_cm_s / nominal_cm_s).max(1.0)
            }
            _ => 1.0 + SEED_HALF_WIDTH,
        };
        let set = match (self.nodes.is_empty(), nominal.speed_cm_s) {
            (true, _) => None,
            (false, Some(v)) => Some(self.set(touchdown, v * ratio, order)?),
            (false, None) => Some(self.not_found(0)),
        };
        Ok(TouchdownResult {
            touchdown: *touchdown,
            nominal,
            set,
            swept,
        })
    }

    /// A map: `rows` of touchdowns, each row searched in order from its
    /// first point, each point seeded by the previous one's results; rows
    /// in parallel on the current rayon pool (work stealing), so results do
    /// not depend on the thread count. Points of a row for which `same_as`
    /// names an earlier point of the row (a pole, or a perpendicular
    /// touchdown whose azimuth means nothing) copy its result. `sweep`
    /// says which points get a fine sweep; `on_point` is called after each.
    pub fn map(
        &self,
        rows: &[Vec<Touchdown>],
        same_as: &(dyn Fn(&Touchdown) -> bool + Sync),
        sweep: &(dyn Fn(usize, usize) -> bool + Sync),
        on_point: &(dyn Fn() + Sync),
    ) -> Result<Vec<Vec<TouchdownResult>>, MinVelocityError> {
        self.map_rows(rows, 0, same_as, sweep, on_point)
    }

    /// [`Self::map`] of the rows `rows` of a larger map whose first is its
    /// row `first_row` (a shard's; `sweep` sees the map's row numbers):
    /// each row is searched on its own, so the rows of a map computed in
    /// pieces equal those computed together.
    pub fn map_rows(
        &self,
        rows: &[Vec<Touchdown>],
        first_row: usize,
        same_as: &(dyn Fn(&Touchdown) -> bool + Sync),
        sweep: &(dyn Fn(usize, usize) -> bool + Sync),
        on_point: &(dyn Fn() + Sync),
    ) -> Result<Vec<Vec<TouchdownResult>>, MinVelocityError> {
        rows.par_iter()
            .enumerate()
            .map(|(local, row)| {
                let r = first_row + local;
                let mut order = self.node_order.clone();
                let mut results: Vec<TouchdownResult> = Vec::with_capacity(row.len());
                for (c, touchdown) in row.iter().enumerate() {
                    if c > 0 && same_as(touchdown) {
                        let mut copy = results[0];
                        copy.touchdown = *touchdown;
                        results.push(copy);
                        on_point();
                        continue;
                    }
                    let guess = results.last().and_then(|p| {
                        p.nominal
                            .speed_cm_s
                            .map(|v| (v, p.set.and_then(|s| s.speed_cm_s)))
                    });
                    results.push(self.touchdown(touchdown, guess, sweep(r, c), &mut order)?);
                    on_point();
                }
                Ok(results)
            })
            .collect()
    }
}

#[cfg(test)]
mod tests;
