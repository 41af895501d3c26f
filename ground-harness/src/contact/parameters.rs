//! Contact parameters as the scenario gives them (SI).

use super::ContactError;
use super::perturbation::RockModel;

/// Default settling threshold on the post-impact normal speed, m/s
/// (1 mm/s, model.md §3).
pub const DEFAULT_SETTLE_NORMAL_SPEED_M_S: f64 = 1.0e-3;

/// Default cap on the number of impacts before a trajectory is declared
/// settled. With ε ≤ 0.85 a smooth surface takes about 33 bounces to bring
/// 20 cm/s down to 1 mm/s; rocks can add a few. The cap is a safety net,
/// not a physical statement.
pub const DEFAULT_MAX_BOUNCES: u32 = 100;

/// Surface-contact parameters of one body.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactParameters {
    /// Coefficient of restitution ε ∈ [0, 1] (dimensionless), applied to
    /// the normal velocity component.
    pub restitution: f64,
    /// Rock model (random normal tilt), or `None` for a smooth surface.
    pub rocks: Option<RockModel>,
    /// A bounce whose post-impact normal speed `n̂·v⁺` (along the
    /// ellipsoid normal) is below this settles, m/s. Must be finite and
    /// ≥ 0.
    pub settle_normal_speed_m_s: f64,
    /// The impact with this count (1 = first touchdown) settles whatever
    /// its speed. Must be ≥ 1.
    pub max_bounces: u32,
}

impl ContactParameters {
    /// A smooth surface of restitution `restitution` with the default
    /// settling rule ([`DEFAULT_SETTLE_NORMAL_SPEED_M_S`],
    /// [`DEFAULT_MAX_BOUNCES`]).
    pub fn smooth(restitution: f64) -> Self {
        Self {
            restitution,
            rocks: None,
            settle_normal_speed_m_s: DEFAULT_SETTLE_NORMAL_SPEED_M_S,
            max_bounces: DEFAULT_MAX_BOUNCES,
        }
    }

    /// The same parameters with the rock model `rocks`.
    #[must_use]
    pub fn with_rocks(mut self, rocks: RockModel) -> Self {
        self.rocks = Some(rocks);
        self
    }

    /// Checks every field; the error names the first one out of range.
    pub fn validate(&self) -> Result<(), ContactError> {
        if !(0.0..=1.0).contains(&self.restitution) {
            return Err(ContactError::InvalidRestitution(self.restitution));
        }
        if let Some(rocks) = &self.rocks {
            rocks.validate()?;
        }
        if !(self.settle_normal_speed_m_s.is_finite() && self.settle_normal_speed_m_s >= 0.0) {
            return Err(ContactError::InvalidSettleSpeed(
                self.settle_normal_speed_m_s,
            ));
        }
        if self.max_bounces == 0 {
            return Err(ContactError::InvalidMaxBounces);
        }
        Ok(())
    }
}
