//! Go/no-go landing predicates at the two decision points.
//!
//! Inputs: the navigated state (the surrogate inputs whose role is
//! [`InputRole::Navigated`], in table order) and the active tables. The
//! decision conditions the surrogate on the navigated state, computes the
//! landing statistics in closed form and the settle probability by
//! quasi-Monte Carlo, adds the surrogate's stored error bounds as margin,
//! and compares with the limits. It never extrapolates: any navigated input
//! outside the surrogate's box is a NO-GO.
//!
//! Conservative margins (e_o = stored error bound of output o,
//! e_r = |(e_x, e_y, e_z)|):
//! - miss distance: |E[r̂] − r_target| + e_r ≤ max_miss;
//! - mean touchdown speed and impact angle: E[ŷ] + e ≤ max;
//! - footprint: 3 (√λ_max(Σ̂_r) + e_r) ≤ max (the standard deviation of the
//!   surrogate error along any direction is at most e_r);
//! - settle: a sample counts as settled only if
//!   v̂ + e_v + e_boundary + L·e_θ ≤ v_max(θ̂), with L a Markov bound of
//!   |dv_max/dθ| and θ̂ inside the boundary's interval.
//!
//! Every comparison is `predicted + margin ≤ limit` (≥ for the settle
//! probability): a value exactly on the limit is a GO.

use crate::chebyshev::{derivative_bound, series};
use crate::conditioned::{ConditionError, DecisionWorkspace, SAMPLE_LANES};
use crate::math;
use crate::measure::{Marginal, SampleMap};
use crate::nv::Storage;
use crate::sobol::{MAX_SOBOL_DIMENSIONS, Sobol};
use crate::store::TableStore;
use crate::surrogate::SurrogateView;
use postcard::experimental::max_size::MaxSize;
use serde::{Deserialize, Serialize};
pub use tables::DecisionPoint;
use tables::capacity::MAX_INPUTS;
use tables::{
    InputRole, LimitsTable, OutputSpec, SettleBoundaryTable, SurrogateTable, TablePayload,
};

/// The set of reasons for a NO-GO (empty = GO), as bit flags.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, MaxSize)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct Reasons(pub u32);

impl Reasons {
    /// No active limits table for the decision point.
    pub const NO_LIMITS: Reasons = Reasons(1 << 0);
    /// No active surrogate with the id the limits name.
    pub const NO_SURROGATE: Reasons = Reasons(1 << 1);
    /// No active settle boundary with the id the limits name.
    pub const NO_SETTLE_BOUNDARY: Reasons = Reasons(1 << 2);
    /// The tables do not fit together (an output index past the
    /// surrogate's outputs, or a surrogate the evaluator cannot take).
    pub const TABLE_MISMATCH: Reasons = Reasons(1 << 3);
    /// The navigated state has a different length than the surrogate's
    /// navigated inputs.
    pub const INPUT_COUNT: Reasons = Reasons(1 << 4);
    /// A navigated input is NaN or infinite.
    pub const NON_FINITE_INPUT: Reasons = Reasons(1 << 5);
    /// A navigated input is outside the surrogate's box.
    pub const INPUT_OUTSIDE_BOX: Reasons = Reasons(1 << 6);
    /// The predicted statistics are not finite.
    pub const NUMERICAL_FAILURE: Reasons = Reasons(1 << 7);
    /// Miss distance over the limit.
    pub const MISS_DISTANCE: Reasons = Reasons(1 << 8);
    /// Mean touchdown speed over the limit.
    pub const MEAN_TOUCHDOWN_SPEED: Reasons = Reasons(1 << 9);
    /// Mean impact angle over the limit.
    pub const MEAN_IMPACT_ANGLE: Reasons = Reasons(1 << 10);
    /// 3σ footprint over the limit.
    pub const FOOTPRINT: Reasons = Reasons(1 << 11);
    /// Settle probability under the requirement.
    pub const SETTLE_PROBABILITY: Reasons = Reasons(1 << 12);
    /// A table given to [`decide_with_tables`] fails its validation.
    pub const INVALID_TABLE: Reasons = Reasons(1 << 13);
    /// The surrogate conditioned on the navigated inputs needs more terms
    /// than the decision holds ([`crate::conditioned::MAX_CONDITIONED_TERMS`]).
    pub const CONDITIONED_CAPACITY: Reasons = Reasons(1 << 14);
    /// An active table's image in storage no longer matches the checksum
    /// taken when its CRC was verified (a bit flipped after activation or
    /// boot): the table is not used (see [`crate::store::TableStore::verify_active`]).
    pub const CORRUPTED_TABLE: Reasons = Reasons(1 << 15);

    /// No reason.
    pub const NONE: Reasons = Reasons(0);

    /// Whether every flag of `other` is set.
    pub fn contains(self, other: Reasons) -> bool {
        self.0 & other.0 == other.0
    }

    /// Whether no flag is set.
    pub fn is_empty(self) -> bool {
        self.0 == 0
    }

    fn insert(&mut self, other: Reasons) {
        self.0 |= other.0;
    }
}

/// The predicted landing statistics (surrogate values, before margins).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize, MaxSize)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct Statistics {
    /// Mean landing position (m).
    pub mean_landing_position_m: [f32; 3],
    /// Distance from the mean landing position to the target (m).
    pub miss_distance_m: f32,
    /// Mean touchdown speed (m/s).
    pub mean_touchdown_speed_m_s: f32,
    /// Mean impact angle (deg).
    pub mean_impact_angle_deg: f32,
    /// 3 √λ_max of the landing-position covariance (m).
    pub footprint_3sigma_m: f32,
    /// Fraction of quasi-Monte Carlo samples that settle (conservatively).
    pub settle_probability: f32,
    /// Samples used for the settle probability.
    pub samples: u16,
}

/// Margins to each limit after the error bounds are added: positive (or
/// zero) means the limit holds.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize, MaxSize)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct Margins {
    /// max_miss − (miss + e_r) (m).
    pub miss_distance_m: f32,
    /// max_speed − (mean speed + e_v) (m/s).
    pub touchdown_speed_m_s: f32,
    /// max_angle − (mean angle + e_θ) (deg).
    pub impact_angle_deg: f32,
    /// max_footprint − 3(σ + e_r) (m).
    pub footprint_3sigma_m: f32,
    /// settle probability − required probability.
    pub settle_probability: f32,
}

/// A go/no-go decision with everything telemetry needs.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, MaxSize)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct Decision {
    /// Where it was taken.
    pub point: DecisionPoint,
    /// GO exactly when `reasons` is empty.
    pub go: bool,
    /// Every reason for a NO-GO.
    pub reasons: Reasons,
    /// Predicted statistics, when the tables and inputs allowed computing
    /// them.
    pub statistics: Option<Statistics>,
    /// Margins to the limits, with the statistics.
    pub margins: Option<Margins>,
}

/// Largest eigenvalue of a symmetric 3×3 matrix, or NaN if the matrix is
/// not finite or the solver does not converge in 64 iterations (a
/// `NUMERICAL_FAILURE`, never a zero footprint). nalgebra's symmetric
/// eigen-solver (Householder tridiagonalisation, implicit QR with
/// Wilkinson shifts) on the matrix scaled by its largest entry, so that no
/// square can overflow; the result is never below the largest diagonal
/// entry (a lower bound of λ_max). It replaced the closed form (Smith
/// 1961), whose relative error reached 1,761 ε with two equal largest
/// eigenvalues, against 7.6 ε (docs/decisions.md).
pub fn largest_eigenvalue_symmetric3(a: [[f32; 3]; 3]) -> f32 {
    if a.iter().flatten().any(|v| !v.is_finite()) {
        return f32::NAN;
    }
    let scale = a.iter().flatten().fold(0.0f32, |m, v| m.max(v.abs()));
    if scale == 0.0 {
        return 0.0;
    }
    let scaled = a.map(|row| row.map(|v| v / scale));
    let [[a00, a01, a02], [_, a11, a12], [_, _, a22]] = scaled;
    let diagonal_max = a00.max(a11).max(a22);
    // The upper triangle, mirrored: exactly symmetric.
    let matrix = nalgebra::Matrix3::new(a00, a01, a02, a01, a11, a12, a02, a12, a22);
    match nalgebra::SymmetricEigen::try_new(matrix, f32::EPSILON, 64) {
        Some(eigen) => eigen.eigenvalues.max().max(diagonal_max) * scale,
        None => f32::NAN,
    }
}

/// Take the decision at `point` for the navigated state `navigated` with
/// the store's active tables; `workspace` holds the conditioned surrogate
/// (its contents on entry do not matter).
///
/// ```
/// use fsw_core::{DecisionPoint, DecisionWorkspace, Reasons, decide, host_store};
///
/// let store = host_store(); // feature `alloc`: over storage in host memory
/// let mut workspace = Box::new(DecisionWorkspace::new());
/// // No tables uploaded: NO-GO, saying which is missing.
/// let decision = decide(&store, &mut workspace, DecisionPoint::Deployment, &[0.1, -0.2]);
/// assert!(!decision.go);
/// assert!(decision.reasons.contains(Reasons::NO_LIMITS));
/// // A NaN in the navigation is its own reason.
/// let decision = decide(&store, &mut workspace, DecisionPoint::Braking, &[f32::NAN]);
/// assert!(decision.reasons.contains(Reasons::NON_FINITE_INPUT));
/// ```
// Out of line: its frame (the surrogate's inputs and outputs, the limits
// and boundary) then adds to the stack only while a decision runs.
#[inline(never)]
pub fn decide<S: Storage>(
    store: &TableStore<S>,
    workspace: &mut DecisionWorkspace,
    point: DecisionPoint,
    navigated: &[f32],
) -> Decision {
    let mut reasons = input_reasons(navigated);
    let no_go = |reasons| Decision {
        point,
        go: false,
        reasons,
        statistics: None,
        margins: None,
    };
    let Some(limits) = store.active_limits(point) else {
        reasons.insert(Reasons::NO_LIMITS);
        return no_go(reasons);
    };
    // Every table read in place is checked against the checksum taken
    // when its CRC was verified: a bit flipped in storage since then is a
    // NO-GO, never used.
    let limits_key = crate::TableKey {
        kind: tables::TableKind::Limits,
        table_id: point.id(),
    };
    if !store.verify_active(limits_key) {
        reasons.insert(Reasons::CORRUPTED_TABLE);
        return no_go(reasons);
    }
    let limits = &limits.table;
    let surrogate = limits
        .surrogate()
        .and_then(|point| store.active_surrogate(point));
    let boundary = limits
        .settle_boundary()
        .and_then(|model| store.active_settle_boundary(model));
    let corrupted = limits.surrogate().is_some_and(|p| {
        surrogate.is_some()
            && !store.verify_active(crate::TableKey {
                kind: tables::TableKind::Surrogate,
                table_id: p.id(),
            })
    }) || limits.settle_boundary().is_some_and(|m| {
        boundary.is_some()
            && !store.verify_active(crate::TableKey {
                kind: tables::TableKind::SettleBoundary,
                table_id: m.id(),
            })
    });
    if corrupted {
        reasons.insert(Reasons::CORRUPTED_TABLE);
        return no_go(reasons);
    }
    if surrogate.is_none() {
        reasons.insert(Reasons::NO_SURROGATE);
    }
    if boundary.is_none() {
        reasons.insert(Reasons::NO_SETTLE_BOUNDARY);
    }
    let (Some(surrogate), Some(boundary)) = (surrogate, boundary) else {
        return no_go(reasons);
    };
    let Ok(view) = surrogate.view() else {
        reasons.insert(Reasons::TABLE_MISMATCH);
        return no_go(reasons);
    };
    evaluate_decision(
        workspace,
        point,
        view,
        &surrogate.outputs,
        limits,
        &boundary.table,
        navigated,
        reasons,
    )
}

/// The decision from explicit tables (the store-free core of [`decide`]).
pub fn decide_with_tables(
    workspace: &mut DecisionWorkspace,
    point: DecisionPoint,
    surrogate: &SurrogateTable<f32>,
    limits: &LimitsTable,
    boundary: &SettleBoundaryTable,
    navigated: &[f32],
) -> Decision {
    let reasons = input_reasons(navigated);
    let no_go = |mut reasons: Reasons, reason| {
        reasons.insert(reason);
        Decision {
            point,
            go: false,
            reasons,
            statistics: None,
            margins: None,
        }
    };
    // Tables from the store were validated on upload; these were not.
    let valid = surrogate.check().is_ok()
        && TablePayload::validate(limits).is_ok()
        && TablePayload::validate(boundary).is_ok();
    if !valid {
        return no_go(reasons, Reasons::INVALID_TABLE);
    }
    let Ok(view) = SurrogateView::of_table(surrogate) else {
        return no_go(reasons, Reasons::TABLE_MISMATCH);
    };
    evaluate_decision(
        workspace,
        point,
        view,
        &surrogate.outputs,
        limits,
        boundary,
        navigated,
        reasons,
    )
}

/// Reasons found in the navigated state alone.
fn input_reasons(navigated: &[f32]) -> Reasons {
    if navigated.iter().any(|v| !v.is_finite()) {
        Reasons::NON_FINITE_INPUT
    } else {
        Reasons::NONE
    }
}

#[allow(clippy::too_many_arguments)]
fn evaluate_decision(
    workspace: &mut DecisionWorkspace,
    point: DecisionPoint,
    view: SurrogateView<'_, f32>,
    output_specs: &[OutputSpec<f32>],
    limits: &LimitsTable,
    boundary: &SettleBoundaryTable,
    navigated: &[f32],
    mut reasons: Reasons,
) -> Decision {
    let no_go = |reasons| Decision {
        point,
        go: false,
        reasons,
        statistics: None,
        margins: None,
    };
    let m = view.n_outputs();
    if limits.output_indices().iter().any(|&o| usize::from(o) >= m) {
        reasons.insert(Reasons::TABLE_MISMATCH);
    }
    // Marginals: navigated inputs fixed at the mapped navigation solution,
    // the others over their measure.
    let mut marginals = [Marginal::Fixed(0.0f32); MAX_INPUTS];
    let mut navigated_values = navigated.iter();
    let mut navigated_count = 0usize;
    for (k, (marginal, spec)) in marginals.iter_mut().zip(view.inputs()).enumerate() {
        *marginal = match spec.role {
            InputRole::Uncertain => Marginal::Measure(spec.measure),
            InputRole::Navigated => {
                navigated_count += 1;
                match navigated_values.next() {
                    Some(&x) if x.is_finite() => match view.map_input(k, x) {
                        Ok(t) => Marginal::Fixed(t),
                        Err(_) => {
                            reasons.insert(Reasons::INPUT_OUTSIDE_BOX);
                            Marginal::Fixed(0.0)
                        }
                    },
                    _ => Marginal::Fixed(0.0),
                }
            }
        };
    }
    if navigated_count != navigated.len() {
        reasons.insert(Reasons::INPUT_COUNT);
    }
    if !reasons.is_empty() {
        return no_go(reasons);
    }
    let d = view.n_inputs();
    let marginals = marginals.get(..d).unwrap_or(&[]);
    let [px, py, pz] = limits.landing_position_outputs;
    let outputs = [
        px,
        py,
        pz,
        limits.touchdown_speed_output,
        limits.impact_angle_output,
    ]
    .map(usize::from);
    let moments = match workspace
        .condition(&view, marginals, outputs)
        .and_then(|()| workspace.moments())
    {
        Ok(moments) => moments,
        Err(error) => {
            reasons.insert(match error {
                ConditionError::Capacity => Reasons::CONDITIONED_CAPACITY,
                ConditionError::Mismatch => Reasons::TABLE_MISMATCH,
                ConditionError::Numerical => Reasons::NUMERICAL_FAILURE,
            });
            return no_go(reasons);
        }
    };

    let error_bound = |o: u8| {
        output_specs
            .get(usize::from(o))
            .map_or(f32::INFINITY, |spec| spec.error_bound)
    };
    let [mean_x, mean_y, mean_z, speed, angle] = moments.mean;
    let mean_position = [mean_x, mean_y, mean_z];
    let position_covariance = moments.position_covariance;
    // Square roots that bound a margin's statistic from above: exact with
    // libm, widened by the approximation's error with `fast-math`.
    let position_error = math::sqrt_upper(
        error_bound(px) * error_bound(px)
            + error_bound(py) * error_bound(py)
            + error_bound(pz) * error_bound(pz),
    );
    let miss_squared = {
        let [tx, ty, tz] = limits.target_site_m;
        let [mx, my, mz] = mean_position;
        (mx - tx) * (mx - tx) + (my - ty) * (my - ty) + (mz - tz) * (mz - tz)
    };
    let miss = math::sqrt(miss_squared);
    let miss_upper = math::sqrt_upper(miss_squared);
    // A negative variance or a NaN eigenvalue is a numerical failure, never
    // a zero footprint.
    let lambda_max = largest_eigenvalue_symmetric3(position_covariance);
    let variances_valid = (0..3).all(|k| {
        position_covariance
            .get(k)
            .and_then(|row| row.get(k))
            .is_some_and(|v| *v >= 0.0)
    });
    let (sigma, sigma_upper) = if variances_valid && lambda_max >= 0.0 {
        (math::sqrt(lambda_max), math::sqrt_upper(lambda_max))
    } else {
        (f32::NAN, f32::NAN)
    };
    // No quasi-random point for an uncertain input (more uncertain inputs
    // than Sobol' dimensions) cannot be credited as settling.
    let (settled, samples) = settle_fraction(workspace, limits, boundary, error_bound)
        .unwrap_or((f32::NAN, limits.sample_count));
    let statistics = Statistics {
        mean_landing_position_m: mean_position,
        miss_distance_m: miss,
        mean_touchdown_speed_m_s: speed,
        mean_impact_angle_deg: angle,
        footprint_3sigma_m: 3.0 * sigma,
        settle_probability: settled,
        samples,
    };
    let margins = Margins {
        miss_distance_m: limits.max_miss_distance_m - (miss_upper + position_error),
        touchdown_speed_m_s: limits.max_mean_touchdown_speed_m_s
            - (speed + error_bound(limits.touchdown_speed_output)),
        impact_angle_deg: limits.max_mean_impact_angle_deg
            - (angle + error_bound(limits.impact_angle_output)),
        footprint_3sigma_m: limits.max_footprint_3sigma_m - 3.0 * (sigma_upper + position_error),
        settle_probability: settled - limits.min_settle_probability,
    };
    let all_finite = mean_position.iter().all(|v| v.is_finite())
        && [miss, miss_upper, sigma, sigma_upper, speed, angle, settled]
            .iter()
            .all(|v| v.is_finite())
        && position_covariance.iter().flatten().all(|v| v.is_finite());
    if !all_finite {
        reasons.insert(Reasons::NUMERICAL_FAILURE);
    }
    // A NaN margin is a violation too.
    for (margin, reason) in [
        (margins.miss_distance_m, Reasons::MISS_DISTANCE),
        (margins.touchdown_speed_m_s, Reasons::MEAN_TOUCHDOWN_SPEED),
        (margins.impact_angle_deg, Reasons::MEAN_IMPACT_ANGLE),
        (margins.footprint_3sigma_m, Reasons::FOOTPRINT),
        (margins.settle_probability, Reasons::SETTLE_PROBABILITY),
    ] {
        if margin.is_nan() || margin < 0.0 {
            reasons.insert(reason);
        }
    }
    Decision {
        point,
        go: reasons.is_empty(),
        reasons,
        statistics: Some(statistics),
        margins: Some(margins),
    }
}

/// Fraction of quasi-Monte Carlo samples of the uncertain inputs whose
/// predicted touchdown settles, conservatively (see the module docs), from
/// the conditioned surrogate in `workspace`; `None` if the sequence has no
/// dimension for an uncertain input.
fn settle_fraction(
    workspace: &mut DecisionWorkspace,
    limits: &LimitsTable,
    boundary: &SettleBoundaryTable,
    error_bound: impl Fn(u8) -> f32,
) -> Option<(f32, u16)> {
    let sobol = Sobol::new();
    let n_uncertain = workspace.n_uncertain();
    if n_uncertain > MAX_SOBOL_DIMENSIONS {
        return None;
    }
    let mut maps = [SampleMap::new(tables::Measure::Uniform); MAX_INPUTS];
    for (position, map) in maps.iter_mut().enumerate().take(n_uncertain) {
        *map = SampleMap::new(workspace.measure(position)?);
    }
    let (lo, hi) = (boundary.impact_angle_lo_deg, boundary.impact_angle_hi_deg);
    let half_width = (hi - lo) / 2.0;
    let slope_bound = derivative_bound(&boundary.coefficients_m_s) / half_width;
    // With `fast-math`, a sample's mapped inputs are off by up to the map
    // error: its speed and angle by that times their derivative bounds.
    let (speed_map_error, angle_map_error) = if math::FAST_MATH {
        workspace.sample_map_effect()
    } else {
        (0.0, 0.0)
    };
    let angle_error = error_bound(limits.impact_angle_output) + angle_map_error;
    let margin = error_bound(limits.touchdown_speed_output)
        + speed_map_error
        + boundary.error_bound_m_s
        + slope_bound * angle_error;
    let samples = limits.sample_count;
    workspace
        .quantiles
        .build(maps.get(..n_uncertain).unwrap_or(&[]), samples);
    let settles = |speed: f32, angle: f32| {
        if !(speed.is_finite() && angle.is_finite()) {
            return false;
        }
        // The true angle lies within θ̂ ± e_θ (and in [0°, 90°]); all of
        // that interval must be inside the boundary's, else no settling is
        // credited (never extrapolate the boundary).
        // (Finite here: compares, not libm's fmaxf/fminf calls.)
        let (low, high) = (angle - angle_error, angle + angle_error);
        let (low, high) = (
            if low < 0.0 { 0.0 } else { low },
            if high > 90.0 { 90.0 } else { high },
        );
        if !(low >= lo && high <= hi) {
            return false;
        }
        let v_max = series(
            &boundary.coefficients_m_s,
            (angle - lo - half_width) / half_width,
        );
        speed + margin <= v_max
    };
    // One column of lanes per uncertain input: the batch's Sobol' points,
    // then their mapped values.
    let mut bits = [[0u32; SAMPLE_LANES]; MAX_SOBOL_DIMENSIONS];
    let mut t = [[0.0f32; SAMPLE_LANES]; MAX_INPUTS];
    let columns = n_uncertain.min(MAX_SOBOL_DIMENSIONS);
    let mut settled = 0u32;
    let mut index = 0u32;
    while index < u32::from(samples) {
        // The next (up to) SAMPLE_LANES points, one per lane, each after the
        // lane before it (the first after the previous batch's last); a
        // short last batch repeats its last point in the lanes it does not
        // count.
        let lanes = (u32::from(samples) - index).min(SAMPLE_LANES as u32) as usize;
        for lane in 0..SAMPLE_LANES {
            let previous = (lane + SAMPLE_LANES - 1) % SAMPLE_LANES;
            let bits = bits.get_mut(..columns).unwrap_or(&mut []);
            if lane < lanes {
                sobol.advance_lanes(bits, previous, lane, index);
                index += 1;
            } else {
                for column in bits.iter_mut() {
                    let last = column.get(previous).copied().unwrap_or(0);
                    if let Some(x) = column.get_mut(lane) {
                        *x = last;
                    }
                }
            }
        }
        workspace.quantiles.apply_lanes(
            maps.get(..n_uncertain).unwrap_or(&[]),
            bits.get(..columns).unwrap_or(&[]),
            &mut t,
        );
        let (speeds, angles) = workspace.speed_and_angle_lanes(t.get(..n_uncertain).unwrap_or(&[]));
        for (&speed, &angle) in speeds.iter().zip(&angles).take(lanes) {
            if settles(speed, angle) {
                settled += 1;
            }
        }
    }
    let fraction = if samples == 0 {
        0.0
    } else {
        settled as f32 / f32::from(samples)
    };
    Some((fraction, samples))
}
