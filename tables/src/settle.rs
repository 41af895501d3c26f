//! The settle-boundary table: the largest touchdown speed that still settles,
//! v_max(θ_land), as a 1-D Chebyshev series over the impact angle, for one
//! surface model.

use crate::capacity::MAX_SETTLE_COEFFICIENTS;
use crate::error::{Dimension, Field, TableError};
use crate::header::TableKind;
use crate::image::TablePayload;
use heapless::Vec;
use serde::{Deserialize, Serialize};

/// The surface model a settle boundary was computed for.
#[derive(
    Debug,
    Clone,
    Copy,
    PartialEq,
    Eq,
    Default,
    Serialize,
    Deserialize,
    postcard::experimental::max_size::MaxSize,
)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum SurfaceModel {
    /// Restitution only.
    #[default]
    Smooth,
    /// Rocks with the nominal boulder shape.
    NominalRocks,
    /// Rocks with the flat boulder shape.
    FlatRocks,
}

/// v_max(θ) = Σ_n a_n T_n(t), t = (2θ − (θ_lo + θ_hi)) / (θ_hi − θ_lo), in
/// m/s, for θ in [θ_lo, θ_hi] degrees. A touchdown settles when its speed is
/// below v_max at its impact angle.
#[derive(
    Debug,
    Clone,
    PartialEq,
    Default,
    Serialize,
    Deserialize,
    postcard::experimental::max_size::MaxSize,
)]
pub struct SettleBoundaryTable {
    /// Surface model of this boundary.
    pub surface_model: SurfaceModel,
    /// Lower end of the impact-angle interval (deg, ≥ 0).
    pub impact_angle_lo_deg: f32,
    /// Upper end of the impact-angle interval (deg, ≤ 90).
    pub impact_angle_hi_deg: f32,
    /// Chebyshev coefficients a_0, a_1, … of v_max (m/s).
    pub coefficients_m_s: Vec<f32, MAX_SETTLE_COEFFICIENTS>,
    /// Maximum absolute error of the series against the computed boundary
    /// (m/s, ≥ 0).
    pub error_bound_m_s: f32,
}

#[cfg(feature = "defmt")]
impl defmt::Format for SettleBoundaryTable {
    fn format(&self, f: defmt::Formatter<'_>) {
        defmt::write!(
            f,
            "SettleBoundary({}, {}..{} deg, {} coefficients)",
            self.surface_model,
            self.impact_angle_lo_deg,
            self.impact_angle_hi_deg,
            self.coefficients_m_s.len()
        );
    }
}

impl SettleBoundaryTable {
    /// An empty placeholder (not a valid table): the value of an empty
    /// table slot.
    pub const fn empty() -> SettleBoundaryTable {
        SettleBoundaryTable {
            surface_model: SurfaceModel::Smooth,
            impact_angle_lo_deg: 0.0,
            impact_angle_hi_deg: 0.0,
            coefficients_m_s: Vec::new(),
            error_bound_m_s: 0.0,
        }
    }
}

impl TablePayload for SettleBoundaryTable {
    const KIND: TableKind = TableKind::SettleBoundary;

    /// A settle boundary belongs in the slot of its surface model.
    fn check_slot(&self, table_id: u16) -> Result<(), TableError> {
        let expected = self.surface_model.id();
        if table_id == expected {
            Ok(())
        } else {
            Err(TableError::SlotMismatch { table_id, expected })
        }
    }

    fn check_declared_dimensions(payload: &[u8]) -> Result<(), TableError> {
        // Leading fields: surface model (varint tag), two f32, then the
        // coefficient count as a varint.
        #[derive(Deserialize)]
        struct Leading {
            _surface_model: SurfaceModel,
            _lo: f32,
            _hi: f32,
            count: u32,
        }
        let (leading, _) = postcard::take_from_bytes::<Leading>(payload)
            .map_err(|_| TableError::PayloadMalformed)?;
        if leading.count == 0 {
            return Err(TableError::DimensionZero {
                dimension: Dimension::SettleCoefficients,
            });
        }
        if leading.count as usize > MAX_SETTLE_COEFFICIENTS {
            return Err(TableError::DimensionOverCapacity {
                dimension: Dimension::SettleCoefficients,
                value: leading.count,
                capacity: MAX_SETTLE_COEFFICIENTS as u32,
            });
        }
        Ok(())
    }

    fn validate(&self) -> Result<(), TableError> {
        let (lo, hi) = (self.impact_angle_lo_deg, self.impact_angle_hi_deg);
        if !lo.is_finite() {
            return Err(TableError::NonFinite {
                field: Field::ImpactAngleLower,
            });
        }
        if !hi.is_finite() {
            return Err(TableError::NonFinite {
                field: Field::ImpactAngleUpper,
            });
        }
        if lo < 0.0 {
            return Err(TableError::OutOfRange {
                field: Field::ImpactAngleLower,
            });
        }
        if hi > 90.0 {
            return Err(TableError::OutOfRange {
                field: Field::ImpactAngleUpper,
            });
        }
        if lo >= hi {
            // The interval is empty: its upper end is out of range.
            return Err(TableError::OutOfRange {
                field: Field::ImpactAngleUpper,
            });
        }
        if self.coefficients_m_s.is_empty() {
            return Err(TableError::DimensionZero {
                dimension: Dimension::SettleCoefficients,
            });
        }
        for (index, value) in (0u8..).zip(self.coefficients_m_s.iter()) {
            if !value.is_finite() {
                return Err(TableError::NonFinite {
                    field: Field::SettleCoefficient(index),
                });
            }
        }
        if !self.error_bound_m_s.is_finite() {
            return Err(TableError::NonFinite {
                field: Field::SettleErrorBound,
            });
        }
        if self.error_bound_m_s < 0.0 {
            return Err(TableError::OutOfRange {
                field: Field::SettleErrorBound,
            });
        }
        Ok(())
    }
}
