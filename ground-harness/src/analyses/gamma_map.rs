//! γ̃ maps of surface motion (model.md §5.1): over a grid of touchdown
//! speed |v| × impact angle θ at one site, how far the uncertain set of
//! trajectories spreads in the 12 hours after touchdown.
//!
//! # One cell
//!
//! The touchdown is a [`LandingCondition`] at the site with the cell's
//! speed and angle and the map's azimuth, at t = 0. The uncertain inputs ξ
//! are the restitution ε over the scenario's range and Dimorphos' gravity
//! uncertainty ([`crate::uncertainty`]: its shape ±3σ for the exact
//! ellipsoid, C20, C22, C40 ±10 % for harmonics), each uniform. Every node
//! of the level-L sparse grid over ξ is one full propagation from the
//! touchdown — the first bounce and all that follow — for the window
//! (12 h by default), on the cell's surface model: smooth, nominal rocks
//! or flat rocks. Rock draws are keyed by (cell seed, node, impact), the
//! cell seed derived from the run seed, the surface model and the cell's
//! speed and angle, so a cell gives the same numbers whatever grid or
//! thread count it is computed in.
//!
//! The black box is the synodic state (dimensionless) at the end of the
//! window, and optionally at an earlier time τ; a run that ends before
//! (settled, escaped, crashed on Didymos) holds its final state, a settled
//! lander resting on the surface at zero velocity. The Chebyshev surrogate
//! of that state gives its covariance exactly from the coefficients, and
//! γ̃ = log(√λ_max + 1) / log t with t the dimensionless time since
//! touchdown (model.md §4): over the full state (position and velocity)
//! and over the position alone. With rocks the black box is not a smooth
//! function of ξ (each node draws its own rocks), so the surrogate's
//! covariance is an estimate of the spread that the rock draws add to
//! that of ε and gravity.
//!
//! Each cell also counts the outcomes of its nodes (plain counts over the
//! nodes, which the sparse grid does not weight equally) and the position
//! spread √λ_max of the position block in metres.
//!
//! # Monte Carlo check
//!
//! [`GammaMap::monte_carlo`] runs N plain random samples of the same ξ at a
//! cell, with rock draws keyed by (check seed, sample, impact): the settle
//! fraction with its binomial error and the final positions, the ground
//! truth that gives γ̃ its meaning.

use crate::analyses::settle_boundary::{BoundaryError, FittedBoundary, fit_settle_boundary};
use crate::analyses::typical_trajectory::{RESTITUTION_INPUT, state_outputs};
use crate::contact::{
    ContactParameters, DrawKey, OutcomeCounts, OutcomeKind, RockModel as ContactRockModel,
};
use crate::nci::diffusion::{DiffusionError, StateSubset, largest_eigenvalue, pseudo_diffusion};
use crate::nci::sampling::random_points;
use crate::nci::sparse_grid::{GridError, SparseGrid};
use crate::nci::{NciError, fit_on_grid, to_physical};
use crate::propagation::{
    LandingCondition, PropagationError, Propagator, Request, StateSample, Trajectory,
    scenario_contact_parameters,
};
use crate::scenario::{RockModel, Scenario, ScenarioError};
use crate::uncertainty::{DimorphosGravityUncertainty, UncertaintyError};
use crate::units::Units;
use crate::valid_range::format_number;
use crate::valid_range::{ValidRange, inputs as range};
use nalgebra::DMatrix;
use rand::Rng;
use tables::{InputRole, InputSpec, Measure, OutputSpec, SurfaceModel};

/// The γ̃ threshold below which a cell counts as settling (full state,
/// end of the window): at 12 h a spread √λ_max of 65 m, less than
/// Dimorphos' mean radius (76 m), so the uncertain set comes to rest
/// together near its touchdown. On the full default maps every cell below
/// it whose nominal trajectory settled had ≥ 99 % of its nodes settled, and
/// every Monte Carlo check cell below it settled in all its samples; see
/// docs/decisions.md.
pub const DEFAULT_SETTLE_THRESHOLD: f64 = 0.03;

/// Highest sparse-grid level a map accepts (d = 4: 1105 nodes per cell at
/// level 5).
pub const MAX_LEVEL: usize = 5;

/// Stream tag of the per-cell seeds (`"gammacel"`).
const CELL_SEED_STREAM: u64 = u64::from_le_bytes(*b"gammacel");
/// Stream tag of the Monte Carlo check's ξ draws (`"gammamcx"`).
const CHECK_SEED_STREAM: u64 = u64::from_le_bytes(*b"gammamcx");

/// Why a map could not be set up or computed.
#[derive(Debug, thiserror::Error)]
pub enum GammaMapError {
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
    /// The gravity uncertainty could not be set up or applied.
    #[error(transparent)]
    Uncertainty(#[from] UncertaintyError),
    /// The sparse grid could not be built.
    #[error(transparent)]
    Grid(#[from] GridError),
    /// The NCI engine refused a fit.
    #[error(transparent)]
    Nci(#[from] NciError),
    /// γ̃ could not be computed.
    #[error(transparent)]
    Diffusion(#[from] DiffusionError),
    /// The settle boundary could not be fitted.
    #[error(transparent)]
    Boundary(#[from] BoundaryError),
    /// A file could not be read or written.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: std::path::PathBuf,
        /// What went wrong.
        source: std::io::Error,
    },
    /// A map's directory read back is not a finished map, or a file in it
    /// changed after the map finished.
    #[error(transparent)]
    ResultDir(#[from] crate::result_dir::ResultDirError),
    /// A results file of an earlier run cannot be resumed: a line is not a
    /// cell of this map.
    #[error("{path}, line {line}: {message}")]
    ResultsFile {
        /// The file.
        path: std::path::PathBuf,
        /// The line (from 1).
        line: usize,
        /// What is wrong with it.
        message: String,
    },
    /// `spec.json` of an earlier run describes another map.
    #[error(
        "{path}: the earlier run was another map ({differences}); run without --resume or choose another --out"
    )]
    SpecMismatch {
        /// The spec file.
        path: std::path::PathBuf,
        /// What differs.
        differences: String,
    },
}

impl From<ScenarioError> for GammaMapError {
    fn from(error: ScenarioError) -> Self {
        Self::Scenario(Box::new(error))
    }
}

impl From<PropagationError> for GammaMapError {
    fn from(error: PropagationError) -> Self {
        Self::Propagation(Box::new(error))
    }
}

/// A regular axis `start, start + step, …` up to `stop` (inclusive when
/// `stop` is on it, to 1e-9 of a step).
pub fn regular_axis(
    name: &'static str,
    start: f64,
    stop: f64,
    step: f64,
) -> Result<Vec<f64>, GammaMapError> {
    let bad = |expected: &str| GammaMapError::Parameter {
        name,
        value: format!(
            "{}..{} step {}",
            format_number(start),
            format_number(stop),
            format_number(step)
        ),
        expected: expected.into(),
    };
    if !(start.is_finite() && stop.is_finite() && step.is_finite()) {
        return Err(bad("finite start, stop and step expected"));
    }
    if step <= 0.0 || stop < start {
        return Err(bad("a positive step and stop ≥ start expected"));
    }
    let intervals = ((stop - start) / step + 1e-9).floor();
    if intervals > 10_000.0 {
        return Err(bad("at most 10,000 steps"));
    }
    Ok((0..=intervals as usize)
        .map(|k| start + step * k as f64)
        .collect())
}

/// The configuration of a map (SI-like units at this edge: cm/s, deg, h).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct GammaMapConfig {
    /// Site latitude, Dimorphos body frame (deg).
    pub latitude_deg: f64,
    /// Site longitude (deg).
    pub longitude_deg: f64,
    /// Azimuth of the tangential velocity (deg; see [`LandingCondition`]).
    pub azimuth_deg: f64,
    /// Touchdown speeds of the grid (cm/s), increasing.
    pub speeds_cm_s: Vec<f64>,
    /// Impact angles of the grid (deg), increasing.
    pub impact_angles_deg: Vec<f64>,
    /// Sparse-grid level.
    pub level: usize,
    /// Window after touchdown (h): each node is propagated this long.
    pub window_h: f64,
    /// An earlier time (h after touchdown) at which γ̃ is also computed.
    pub early_time_h: Option<f64>,
    /// Surface models to map.
    pub surfaces: Vec<SurfaceModel>,
    /// Run seed of the rock draws.
    pub seed: u64,
}

impl Default for GammaMapConfig {
    /// The DART crater, 1–20 cm/s every 0.5 cm/s × 0–85° every 2.5°,
    /// azimuth 0°, level 3, 12 h, the three surface models, seed 1.
    fn default() -> Self {
        let axis = |start: f64, step: f64, count: usize| -> Vec<f64> {
            (0..count).map(|k| start + step * k as f64).collect()
        };
        GammaMapConfig {
            latitude_deg: LandingCondition::DART_CRATER_LATITUDE_DEG,
            longitude_deg: LandingCondition::DART_CRATER_LONGITUDE_DEG,
            azimuth_deg: 0.0,
            speeds_cm_s: axis(1.0, 0.5, 39),
            impact_angles_deg: axis(0.0, 2.5, 35),
            level: 3,
            window_h: 12.0,
            early_time_h: None,
            surfaces: SURFACE_MODELS.to_vec(),
            seed: 1,
        }
    }
}

/// The three surface models in map order.
pub const SURFACE_MODELS: [SurfaceModel; 3] = [
    SurfaceModel::Smooth,
    SurfaceModel::NominalRocks,
    SurfaceModel::FlatRocks,
];

/// Stable lower-case name of a surface model for files and flags.
pub fn surface_name(surface: SurfaceModel) -> &'static str {
    match surface {
        SurfaceModel::Smooth => "smooth",
        SurfaceModel::NominalRocks => "nominal-rocks",
        SurfaceModel::FlatRocks => "flat-rocks",
    }
}

/// The surface model named `name` (see [`surface_name`]).
pub fn surface_from_name(name: &str) -> Option<SurfaceModel> {
    SURFACE_MODELS
        .iter()
        .copied()
        .find(|s| surface_name(*s) == name)
}

/// One cell of a map: a surface model and grid indices.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct CellKey {
    /// Index of the surface model in [`SURFACE_MODELS`].
    pub surface_index: usize,
    /// Index into the impact angles.
    pub angle_index: usize,
    /// Index into the speeds.
    pub speed_index: usize,
}

/// The γ̃ values of one time.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Gamma {
    /// γ̃ of the full 6-D state.
    pub full: f64,
    /// γ̃ of the position.
    pub position: f64,
}

/// The result of one cell.
#[derive(Debug, Clone, PartialEq)]
pub struct CellResult {
    /// The surface model.
    pub surface: SurfaceModel,
    /// Touchdown speed (cm/s).
    pub speed_cm_s: f64,
    /// Impact angle (deg).
    pub impact_angle_deg: f64,
    /// γ̃ at the end of the window.
    pub gamma: Gamma,
    /// γ̃ at the early time, if asked.
    pub gamma_early: Option<Gamma>,
    /// √λ_max of the position covariance at the end of the window (m).
    pub position_spread_m: f64,
    /// Outcomes of the nodes.
    pub outcomes: OutcomeCounts,
    /// Mean number of impacts over the nodes.
    pub mean_bounces: f64,
    /// Outcome of the nominal node (the centre of the box).
    pub nominal_outcome: OutcomeKind,
}

impl CellResult {
    /// Fraction of the nodes that settled.
    pub fn settle_fraction(&self) -> f64 {
        self.outcomes.fraction(OutcomeKind::Settled)
    }

    /// Whether the cell counts as settling: γ̃ (full state, end of the
    /// window) below `threshold` and the nominal trajectory settled on
    /// Dimorphos.
    ///
    /// γ̃ measures how compact the uncertain set is, not where it is: a set
    /// that crashes on Didymos together, or is still hopping together at
    /// the end, can be as compact as one at rest (at the crater, azimuth
    /// 0°, 7 cm/s at 80° every node crashes on Didymos after one bounce,
    /// γ̃ = 0.0199). The nominal node says where the set ended.
    pub fn counts_as_settling(&self, threshold: f64) -> bool {
        self.gamma.full < threshold && self.nominal_outcome == OutcomeKind::Settled
    }
}

/// The Monte Carlo check of one cell.
#[derive(Debug, Clone, PartialEq)]
pub struct CellCheck {
    /// The surface model.
    pub surface: SurfaceModel,
    /// Touchdown speed (cm/s).
    pub speed_cm_s: f64,
    /// Impact angle (deg).
    pub impact_angle_deg: f64,
    /// Outcomes of the samples.
    pub outcomes: OutcomeCounts,
    /// Final positions (m, Dimorphos body frame: from its centre, synodic
    /// axes), one per sample.
    pub final_positions_m: Vec<[f64; 3]>,
    /// The outcome of each sample, in sample order.
    pub final_outcomes: Vec<OutcomeKind>,
}

impl CellCheck {
    /// Settled fraction p̂ of the samples.
    pub fn settle_fraction(&self) -> f64 {
        self.outcomes.fraction(OutcomeKind::Settled)
    }

    /// Binomial standard error √(p̂(1 − p̂)/N).
    pub fn settle_fraction_sigma(&self) -> f64 {
        let n = f64::from(self.outcomes.total());
        let p = self.settle_fraction();
        if n == 0.0 {
            0.0
        } else {
            (p * (1.0 - p) / n).sqrt()
        }
    }

    /// RMS distance of the final positions from their mean (m).
    pub fn position_scatter_m(&self) -> f64 {
        let n = self.final_positions_m.len() as f64;
        if n == 0.0 {
            return 0.0;
        }
        let mean: [f64; 3] =
            std::array::from_fn(|k| self.final_positions_m.iter().map(|p| p[k]).sum::<f64>() / n);
        (self
            .final_positions_m
            .iter()
            .map(|p| crate::vector::distance(*p, mean).powi(2))
            .sum::<f64>()
            / n)
            .sqrt()
    }
}

/// A map's settle boundary for one surface model: v_max per angle and its
/// fitted series.
#[derive(Debug, Clone, PartialEq)]
pub struct SettleBoundary {
    /// The surface model.
    pub surface: SurfaceModel,
    /// v_max at each impact angle of the map (cm/s); `None` where the
    /// lowest speed of the column does not settle.
    pub v_max_cm_s: Vec<Option<f64>>,
    /// The fitted series over the angles where v_max exists, from the first
    /// to the last such angle with every angle in between settling at the
    /// lowest speed; `None` if fewer than two angles qualify.
    pub fitted: Option<FittedBoundary>,
}

/// Everything needed to compute the cells of one map.
#[derive(Debug, Clone)]
pub struct GammaMap {
    config: GammaMapConfig,
    scenario_name: String,
    scenario_json: serde_json::Value,
    base: Propagator,
    contact: ContactParameters,
    rock_tilts: crate::scenario::RockTilts,
    gravity: DimorphosGravityUncertainty,
    inputs: Vec<InputSpec<f64>>,
    outputs: Vec<OutputSpec<f64>>,
    grid: SparseGrid,
    points: Vec<Vec<f64>>,
    nominal_node: usize,
    span: f64,
    early: Option<f64>,
}

fn check_value(name: &'static str, value: f64, valid: ValidRange) -> Result<f64, GammaMapError> {
    valid
        .check(value)
        .map_err(|expected| GammaMapError::Parameter {
            name,
            value: crate::valid_range::format_number(value),
            expected,
        })
}

impl GammaMap {
    /// A map of `scenario` with `config`, every value checked.
    pub fn new(scenario: &Scenario, config: GammaMapConfig) -> Result<GammaMap, GammaMapError> {
        check_value("--latitude-deg", config.latitude_deg, range::LATITUDE_DEG)?;
        check_value("--longitude-deg", config.longitude_deg, range::ANGLE_DEG)?;
        check_value("--azimuth-deg", config.azimuth_deg, range::ANGLE_DEG)?;
        check_value("--hours", config.window_h, range::DURATION_H)?;
        for &speed in &config.speeds_cm_s {
            check_value("--speeds-cm-s", speed, range::TOUCHDOWN_SPEED_CM_S)?;
        }
        for &angle in &config.impact_angles_deg {
            check_value("--angles-deg", angle, range::IMPACT_ANGLE_DEG)?;
        }
        for (name, axis) in [
            ("--speeds-cm-s", &config.speeds_cm_s),
            ("--angles-deg", &config.impact_angles_deg),
        ] {
            if axis.is_empty()
                || axis
                    .windows(2)
                    .any(|w| w[1].partial_cmp(&w[0]) != Some(std::cmp::Ordering::Greater))
            {
                return Err(GammaMapError::Parameter {
                    name,
                    value: format!("{axis:?}"),
                    expected: "a non-empty, strictly increasing axis".into(),
                });
            }
        }
        if config.level > MAX_LEVEL {
            return Err(GammaMapError::Parameter {
                name: "--level",
                value: config.level.to_string(),
                expected: format!("a sparse-grid level in 0..={MAX_LEVEL}"),
            });
        }
        if config.surfaces.is_empty()
            || (1..config.surfaces.len())
                .any(|k| config.surfaces[..k].contains(&config.surfaces[k]))
        {
            return Err(GammaMapError::Parameter {
                name: "--surfaces",
                value: format!("{:?}", config.surfaces),
                expected: "one or more distinct surface models".into(),
            });
        }
        let base = Propagator::from_scenario(scenario)?;
        let units = *base.units();
        let span = units.time_from_h(config.window_h);
        let one_unit_h = units.time_to_h(1.0);
        if span <= 1.0 {
            return Err(GammaMapError::Parameter {
                name: "--hours",
                value: crate::valid_range::format_number(config.window_h),
                expected: format!(
                    "γ̃ divides by log t: the window must exceed one time unit ({one_unit_h:.3} h)"
                ),
            });
        }
        let early = match config.early_time_h {
            None => None,
            Some(hours) => {
                let time = units.time_from_h(hours);
                if !(hours.is_finite() && time > 1.0 && time < span) {
                    return Err(GammaMapError::Parameter {
                        name: "--early-time-h",
                        value: crate::valid_range::format_number(hours),
                        expected: format!(
                            "a time after one time unit ({one_unit_h:.3} h, γ̃ divides by log t) and before the end of the window ({} h)",
                            config.window_h
                        ),
                    });
                }
                Some(time)
            }
        };
        let gravity = DimorphosGravityUncertainty::from_scenario(scenario)?;
        let [lo, hi] = match scenario.surface.restitution.as_slice() {
            [lo, hi] => [*lo, *hi],
            _ => {
                return Err(GammaMapError::Parameter {
                    name: "surface.restitution",
                    value: format!("{:?}", scenario.surface.restitution),
                    expected: "two values".into(),
                });
            }
        };
        let mut inputs = vec![
            InputSpec::new(
                RESTITUTION_INPUT,
                "-",
                lo,
                hi,
                Measure::Uniform,
                InputRole::Uncertain,
            )
            .map_err(|e| GammaMapError::Parameter {
                name: "surface.restitution",
                value: format!("[{lo}, {hi}]"),
                expected: e.to_string(),
            })?,
        ];
        inputs.extend(gravity.inputs()?);
        let grid = SparseGrid::new(inputs.len(), config.level)?;
        let points: Vec<Vec<f64>> = grid
            .nodes()
            .iter()
            .map(|t| to_physical(&inputs, t))
            .collect();
        let nominal_node = grid
            .nodes()
            .iter()
            .position(|t| t.iter().all(|v| *v == 0.0))
            .unwrap_or(0);
        Ok(GammaMap {
            scenario_name: scenario.source.name.clone(),
            scenario_json: serde_json::to_value(scenario).unwrap_or(serde_json::Value::Null),
            contact: scenario_contact_parameters(scenario),
            rock_tilts: scenario.surface.rock_tilt,
            base,
            gravity,
            inputs,
            outputs: state_outputs(6),
            grid,
            points,
            nominal_node,
            span,
            early,
            config,
        })
    }

    /// The configuration.
    pub fn config(&self) -> &GammaMapConfig {
        &self.config
    }

    /// The scenario's name.
    pub fn scenario_name(&self) -> &str {
        &self.scenario_name
    }

    /// The unit system.
    pub fn units(&self) -> &Units {
        self.base.units()
    }

    /// The uncertain inputs ξ (restitution first).
    pub fn inputs(&self) -> &[InputSpec<f64>] {
        &self.inputs
    }

    /// The gravity uncertainty.
    pub fn gravity(&self) -> &DimorphosGravityUncertainty {
        &self.gravity
    }

    /// The spread √λ_max (m) that γ̃ = `gamma` stands for at the end of the
    /// window: γ̃ = log(√λ + 1)/log t ⇔ √λ = t^γ̃ − 1 (in units of L).
    pub fn spread_at_gamma_m(&self, gamma: f64) -> f64 {
        self.units().length_to_m(self.span.powf(gamma) - 1.0)
    }

    /// Dimorphos' nominal semi-axes (m).
    pub fn dimorphos_semi_axes_m(&self) -> [f64; 3] {
        self.base
            .dimorphos()
            .surface()
            .semi_axes()
            .map(|a| self.units().length_to_m(a))
    }

    /// The contact parameters of the scenario (friction, settling).
    pub fn contact(&self) -> &ContactParameters {
        &self.contact
    }

    /// Sparse-grid nodes (black-box runs) per cell.
    pub fn nodes_per_cell(&self) -> usize {
        self.grid.len()
    }

    /// Every cell of the map, surface-major, then angle, then speed.
    pub fn cells(&self) -> Vec<CellKey> {
        let mut cells = Vec::new();
        for surface in &self.config.surfaces {
            let surface_index = SURFACE_MODELS
                .iter()
                .position(|s| s == surface)
                .unwrap_or(0);
            for angle_index in 0..self.config.impact_angles_deg.len() {
                for speed_index in 0..self.config.speeds_cm_s.len() {
                    cells.push(CellKey {
                        surface_index,
                        angle_index,
                        speed_index,
                    });
                }
            }
        }
        cells
    }

    /// The key of a cell given by its values, if it is on the grid.
    pub fn key_of(
        &self,
        surface: SurfaceModel,
        speed_cm_s: f64,
        impact_angle_deg: f64,
    ) -> Option<CellKey> {
        Some(CellKey {
            surface_index: SURFACE_MODELS.iter().position(|s| *s == surface)?,
            angle_index: self
                .config
                .impact_angles_deg
                .iter()
                .position(|a| *a == impact_angle_deg)?,
            speed_index: self
                .config
                .speeds_cm_s
                .iter()
                .position(|v| *v == speed_cm_s)?,
        })
        .filter(|_| self.config.surfaces.contains(&surface))
    }

    /// The touchdown of a cell.
    fn landing(&self, speed_cm_s: f64, impact_angle_deg: f64) -> LandingCondition {
        LandingCondition {
            latitude_deg: self.config.latitude_deg,
            longitude_deg: self.config.longitude_deg,
            speed_m_s: speed_cm_s * 1e-2,
            impact_angle_deg,
            azimuth_deg: self.config.azimuth_deg,
        }
    }

    /// The rock model of a surface model.
    fn rocks(&self, surface: SurfaceModel) -> Option<ContactRockModel> {
        let model = match surface {
            SurfaceModel::Smooth => RockModel::Off,
            SurfaceModel::NominalRocks => RockModel::Nominal,
            SurfaceModel::FlatRocks => RockModel::Flat,
        };
        self.rock_tilts
            .for_model(model)
            .map(|beta| ContactRockModel {
                alpha: beta.alpha,
                beta: beta.beta,
            })
    }

    /// The propagator of one ξ on one surface model.
    fn propagator(&self, surface: SurfaceModel, xi: &[f64]) -> Result<Propagator, GammaMapError> {
        let contact = ContactParameters {
            restitution: xi[0],
            rocks: self.rocks(surface),
            ..self.contact
        };
        let propagator = self.base.with_contact(contact)?;
        Ok(self.gravity.apply(&propagator, &xi[1..])?)
    }

    /// The seed of a cell's rock draws: a keyed function of the run seed,
    /// the surface model and the cell's values (not its indices).
    fn cell_seed(
        &self,
        stream: u64,
        surface: SurfaceModel,
        speed_cm_s: f64,
        angle_deg: f64,
    ) -> u64 {
        let mut rng = DrawKey::new(
            self.config.seed ^ u64::from(surface.id()),
            speed_cm_s.to_bits(),
            angle_deg.to_bits(),
        )
        .rng(stream);
        rng.next_u64()
    }

    /// One trajectory from the cell's touchdown.
    fn run(
        &self,
        surface: SurfaceModel,
        xi: &[f64],
        condition: LandingCondition,
        run_seed: u64,
        sample_index: u64,
    ) -> Result<Trajectory, GammaMapError> {
        let propagator = self.propagator(surface, xi)?;
        Ok(propagator.propagate(&Request {
            run_seed,
            sample_index,
            sample_interval: self.early,
            ..Request::from_landing(0.0, condition, self.span)
        })?)
    }

    /// The state at `time`: the last recorded state at or before it (a run
    /// that ended earlier holds its final state).
    fn state_at(samples: &[StateSample], time: f64) -> [f64; 6] {
        samples
            .iter()
            .rev()
            .find(|s| s.t <= time)
            .map_or([f64::NAN; 6], |s| s.state)
    }

    /// Computes one cell.
    pub fn cell(&self, key: CellKey) -> Result<CellResult, GammaMapError> {
        let surface = SURFACE_MODELS[key.surface_index];
        let speed_cm_s = self.config.speeds_cm_s[key.speed_index];
        let impact_angle_deg = self.config.impact_angles_deg[key.angle_index];
        let condition = self.landing(speed_cm_s, impact_angle_deg);
        let run_seed = self.cell_seed(CELL_SEED_STREAM, surface, speed_cm_s, impact_angle_deg);
        let mut outcomes = OutcomeCounts::default();
        let mut bounces = 0u64;
        let mut end_states = Vec::with_capacity(self.points.len());
        let mut early_states = Vec::with_capacity(self.points.len());
        let mut nominal_outcome = OutcomeKind::IntegrationFailed;
        for (node, xi) in self.points.iter().enumerate() {
            let trajectory = self.run(surface, xi, condition, run_seed, node as u64)?;
            let kind = trajectory.outcome.kind();
            outcomes.add(kind);
            if node == self.nominal_node {
                nominal_outcome = kind;
            }
            bounces += u64::from(trajectory.outcome.bounces());
            end_states.push(trajectory.end_state.to_vec());
            if let Some(time) = self.early {
                early_states.push(Self::state_at(&trajectory.samples, time).to_vec());
            }
        }
        let (gamma, covariance) = self.gamma_of(&end_states, self.span)?;
        let gamma_early = match self.early {
            Some(time) => Some(self.gamma_of(&early_states, time)?.0),
            None => None,
        };
        let position = covariance.view((0, 0), (3, 3)).into_owned();
        let position_spread_m = self
            .units()
            .length_to_m(largest_eigenvalue(&position).max(0.0).sqrt());
        Ok(CellResult {
            surface,
            speed_cm_s,
            impact_angle_deg,
            gamma,
            gamma_early,
            position_spread_m,
            outcomes,
            mean_bounces: bounces as f64 / self.points.len() as f64,
            nominal_outcome,
        })
    }

    /// γ̃ (full and position) and the state covariance of the surrogate
    /// fitted to `states` on the grid, at dimensionless time `time`.
    fn gamma_of(
        &self,
        states: &[Vec<f64>],
        time: f64,
    ) -> Result<(Gamma, DMatrix<f64>), GammaMapError> {
        gamma_of_states(&self.inputs, &self.outputs, &self.grid, states, time)
    }

    /// The Monte Carlo check of a cell: `samples` plain random draws of ξ
    /// (seeded by the run seed and the cell), each a full propagation.
    pub fn monte_carlo(
        &self,
        surface: SurfaceModel,
        speed_cm_s: f64,
        impact_angle_deg: f64,
        samples: usize,
    ) -> Result<CellCheck, GammaMapError> {
        check_value(
            "--check-cells speed",
            speed_cm_s,
            range::TOUCHDOWN_SPEED_CM_S,
        )?;
        check_value(
            "--check-cells angle",
            impact_angle_deg,
            range::IMPACT_ANGLE_DEG,
        )?;
        let seed = self.cell_seed(CHECK_SEED_STREAM, surface, speed_cm_s, impact_angle_deg);
        let points = random_points(&self.inputs, samples, seed);
        let condition = self.landing(speed_cm_s, impact_angle_deg);
        let units = *self.units();
        let mut outcomes = OutcomeCounts::default();
        let mut final_positions_m = Vec::with_capacity(samples);
        let mut final_outcomes = Vec::with_capacity(samples);
        for (index, xi) in points.iter().enumerate() {
            let trajectory = self.run(surface, xi, condition, seed, index as u64)?;
            let kind = trajectory.outcome.kind();
            outcomes.add(kind);
            final_outcomes.push(kind);
            let p = self.base.dynamics().secondary_body_position([
                trajectory.end_state[0],
                trajectory.end_state[1],
                trajectory.end_state[2],
            ]);
            final_positions_m.push(units.position_to_m(p));
        }
        Ok(CellCheck {
            surface,
            speed_cm_s,
            impact_angle_deg,
            outcomes,
            final_positions_m,
            final_outcomes,
        })
    }

    /// The settle boundary of `surface` from `cells` (any order, other
    /// surfaces ignored) with the γ̃ threshold `threshold`: at each angle
    /// v_max is the largest speed such that it and every lower speed of the
    /// column count as settling ([`CellResult::counts_as_settling`]).
    pub fn settle_boundary(
        &self,
        surface: SurfaceModel,
        cells: &[CellResult],
        threshold: f64,
    ) -> Result<SettleBoundary, GammaMapError> {
        let speeds = &self.config.speeds_cm_s;
        let angles = &self.config.impact_angles_deg;
        let mut v_max_cm_s = Vec::with_capacity(angles.len());
        for &angle in angles {
            let mut column: Vec<&CellResult> = cells
                .iter()
                .filter(|c| c.surface == surface && c.impact_angle_deg == angle)
                .collect();
            column.sort_by(|a, b| a.speed_cm_s.total_cmp(&b.speed_cm_s));
            let mut v_max = None;
            for (cell, &speed) in column.iter().zip(speeds) {
                if cell.speed_cm_s != speed || !cell.counts_as_settling(threshold) {
                    break;
                }
                v_max = Some(speed);
            }
            v_max_cm_s.push(v_max);
        }
        // The longest run of consecutive angles with a boundary.
        let mut best = (0, 0);
        let mut start = None;
        for (k, v) in v_max_cm_s.iter().chain(std::iter::once(&None)).enumerate() {
            match (v, start) {
                (Some(_), None) => start = Some(k),
                (None, Some(s)) => {
                    if k - s > best.1 - best.0 {
                        best = (s, k);
                    }
                    start = None;
                }
                _ => {}
            }
        }
        let fitted = if best.1 - best.0 >= 2 {
            let run_angles = &angles[best.0..best.1];
            let run_speeds_m_s: Vec<f64> = v_max_cm_s[best.0..best.1]
                .iter()
                .map(|v| v.unwrap_or(0.0) * 1e-2)
                .collect();
            Some(fit_settle_boundary(surface, run_angles, &run_speeds_m_s)?)
        } else {
            None
        };
        Ok(SettleBoundary {
            surface,
            v_max_cm_s,
            fitted,
        })
    }
}

/// γ̃ (full and position) and the covariance of the state surrogate fitted
/// to `states` (6 values per node of `grid`) at dimensionless time `time`.
pub fn gamma_of_states(
    inputs: &[InputSpec<f64>],
    outputs: &[OutputSpec<f64>],
    grid: &SparseGrid,
    states: &[Vec<f64>],
    time: f64,
) -> Result<(Gamma, DMatrix<f64>), GammaMapError> {
    let surrogate = fit_on_grid(inputs, outputs, grid, states);
    let moments = surrogate.moments()?;
    let covariance = DMatrix::from_fn(6, 6, |i, j| moments.covariance[i][j]);
    let gamma = Gamma {
        full: pseudo_diffusion(&covariance, time, StateSubset::FullState)?,
        position: pseudo_diffusion(&covariance, time, StateSubset::Position)?,
    };
    Ok((gamma, covariance))
}

mod cells_file;
mod map_directory;
#[cfg(test)]
mod tests;

pub use cells_file::{CELLS_FILE, MapProgress, MapRun, SPEC_FILE, cells_header, format_cell};
pub use map_directory::{BOUNDARY_FILE, BoundaryPoint, MapDirectory};
