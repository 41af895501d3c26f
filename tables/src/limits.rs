//! The limits table: the go/no-go thresholds of one decision point and how
//! they map onto the surrogate's outputs.

use crate::capacity::{MAX_OUTPUTS, MAX_QMC_SAMPLES, MIN_QMC_SAMPLES};
use crate::error::{Dimension, Field, TableError};
use crate::header::TableKind;
use crate::ids::DecisionPoint;
use crate::image::TablePayload;
use crate::settle::SurfaceModel;
use serde::{Deserialize, Serialize};

/// Go/no-go thresholds for one decision point. Positions are in metres in
/// the frame of the surrogate's landing-position outputs (Dimorphos body
/// frame), speeds in m/s, angles in degrees.
#[derive(
    Debug,
    Clone,
    Copy,
    PartialEq,
    Default,
    Serialize,
    Deserialize,
    postcard::experimental::max_size::MaxSize,
)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct LimitsTable {
    /// Table id of the surrogate these limits apply to (a
    /// [`DecisionPoint::id`]).
    pub surrogate_id: u16,
    /// Table id of the settle boundary used for the settle probability (a
    /// [`SurfaceModel::id`]).
    pub settle_boundary_id: u16,
    /// Surrogate outputs holding the landing position x, y, z (m).
    pub landing_position_outputs: [u8; 3],
    /// Surrogate output holding the touchdown speed |v_land| (m/s).
    pub touchdown_speed_output: u8,
    /// Surrogate output holding the impact angle θ_land (deg).
    pub impact_angle_output: u8,
    /// Target landing site (m).
    pub target_site_m: [f32; 3],
    /// Allowed distance between the mean landing point and the target (m).
    pub max_miss_distance_m: f32,
    /// Maximum mean touchdown speed (m/s).
    pub max_mean_touchdown_speed_m_s: f32,
    /// Maximum mean impact angle (deg).
    pub max_mean_impact_angle_deg: f32,
    /// Maximum 3σ landing footprint: three times the square root of the
    /// largest eigenvalue of the landing-position covariance (m).
    pub max_footprint_3sigma_m: f32,
    /// Required probability of settling, in [0, 1].
    pub min_settle_probability: f32,
    /// Quasi-Monte Carlo samples used for the settle probability
    /// ([`MIN_QMC_SAMPLES`] ..= [`MAX_QMC_SAMPLES`]).
    pub sample_count: u16,
}

impl LimitsTable {
    /// An all-zero placeholder (not a valid table): the value of an empty
    /// table slot.
    pub const fn empty() -> LimitsTable {
        LimitsTable {
            surrogate_id: 0,
            settle_boundary_id: 0,
            landing_position_outputs: [0; 3],
            touchdown_speed_output: 0,
            impact_angle_output: 0,
            target_site_m: [0.0; 3],
            max_miss_distance_m: 0.0,
            max_mean_touchdown_speed_m_s: 0.0,
            max_mean_impact_angle_deg: 0.0,
            max_footprint_3sigma_m: 0.0,
            min_settle_probability: 0.0,
            sample_count: 0,
        }
    }

    /// The decision point of the surrogate these limits apply to (`None`
    /// for an id no slot has; [`validate`](TablePayload::validate) refuses
    /// such tables).
    pub fn surrogate(&self) -> Option<DecisionPoint> {
        DecisionPoint::from_id(self.surrogate_id)
    }

    /// The surface model of the settle boundary these limits use.
    pub fn settle_boundary(&self) -> Option<SurfaceModel> {
        SurfaceModel::from_id(self.settle_boundary_id)
    }

    /// The five output indices in the order position x, y, z, speed, angle.
    pub fn output_indices(&self) -> [u8; 5] {
        let [x, y, z] = self.landing_position_outputs;
        [
            x,
            y,
            z,
            self.touchdown_speed_output,
            self.impact_angle_output,
        ]
    }
}

fn positive_finite(value: f32, field: Field) -> Result<(), TableError> {
    if !value.is_finite() {
        return Err(TableError::NonFinite { field });
    }
    if value <= 0.0 {
        return Err(TableError::OutOfRange { field });
    }
    Ok(())
}

impl TablePayload for LimitsTable {
    const KIND: TableKind = TableKind::Limits;

    /// The sample count (the last field, at a fixed offset: every field
    /// before it is fixed-size but the two ids and the output indices)
    /// is the limits' one dimension: checked before the rest.
    fn check_declared_dimensions(payload: &[u8]) -> Result<(), TableError> {
        let table: LimitsTable =
            postcard::from_bytes(payload).map_err(|_| TableError::PayloadMalformed)?;
        check_sample_count(table.sample_count)
    }

    fn validate(&self) -> Result<(), TableError> {
        if self.surrogate().is_none() {
            return Err(TableError::OutOfRange {
                field: Field::SurrogateId,
            });
        }
        if self.settle_boundary().is_none() {
            return Err(TableError::OutOfRange {
                field: Field::SettleBoundaryId,
            });
        }
        let indices = self.output_indices();
        for (position, &index) in indices.iter().enumerate() {
            let repeated = indices
                .iter()
                .take(position)
                .any(|&earlier| earlier == index);
            if usize::from(index) >= MAX_OUTPUTS || repeated {
                return Err(TableError::OutOfRange {
                    field: Field::OutputIndex,
                });
            }
        }
        for (axis, coordinate) in (0u8..).zip(self.target_site_m.iter()) {
            if !coordinate.is_finite() {
                return Err(TableError::NonFinite {
                    field: Field::TargetSite(axis),
                });
            }
        }
        positive_finite(self.max_miss_distance_m, Field::MaxMissDistance)?;
        positive_finite(
            self.max_mean_touchdown_speed_m_s,
            Field::MaxMeanTouchdownSpeed,
        )?;
        positive_finite(self.max_mean_impact_angle_deg, Field::MaxMeanImpactAngle)?;
        positive_finite(self.max_footprint_3sigma_m, Field::MaxFootprint)?;
        let probability = self.min_settle_probability;
        if !probability.is_finite() {
            return Err(TableError::NonFinite {
                field: Field::MinSettleProbability,
            });
        }
        if !(0.0..=1.0).contains(&probability) {
            return Err(TableError::OutOfRange {
                field: Field::MinSettleProbability,
            });
        }
        check_sample_count(self.sample_count)
    }
}

/// The sample count: not zero, within capacity, at least the minimum.
fn check_sample_count(sample_count: u16) -> Result<(), TableError> {
    if sample_count == 0 {
        return Err(TableError::DimensionZero {
            dimension: Dimension::Samples,
        });
    }
    if sample_count > MAX_QMC_SAMPLES {
        return Err(TableError::DimensionOverCapacity {
            dimension: Dimension::Samples,
            value: u32::from(sample_count),
            capacity: u32::from(MAX_QMC_SAMPLES),
        });
    }
    if sample_count < MIN_QMC_SAMPLES {
        return Err(TableError::OutOfRange {
            field: Field::SampleCount,
        });
    }
    Ok(())
}
