//! The fitted Beta parameters the scenarios carry.

use crate::contact::RockModel;

use super::{BoulderShape, FLAT_BOULDER, NOMINAL_BOULDER};

/// Samples of the reference fits (20 batches of 200 000). At this size the
/// standard errors are about 1e-3 on α and 3e-3 (nominal) to 8e-3 (flat)
/// on β; the stored values are rounded to 1e-4.
pub const REFERENCE_SAMPLES: usize = 4_000_000;

/// Seed of the reference fits.
pub const REFERENCE_SEED: u64 = 2022;

/// A stored rock fit: both estimates with their standard errors, at
/// [`REFERENCE_SAMPLES`] samples and seed [`REFERENCE_SEED`] (reproduced
/// by `fit_rock_beta(shape, REFERENCE_SAMPLES, REFERENCE_SEED)`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ReferenceFit {
    /// The boulder shape.
    pub shape: BoulderShape,
    /// Method-of-moments α.
    pub alpha_mom: f64,
    /// Method-of-moments β.
    pub beta_mom: f64,
    /// Standard error of `alpha_mom`.
    pub alpha_mom_standard_error: f64,
    /// Standard error of `beta_mom`.
    pub beta_mom_standard_error: f64,
    /// Maximum-likelihood α.
    pub alpha_mle: f64,
    /// Maximum-likelihood β.
    pub beta_mle: f64,
    /// Standard error of `alpha_mle`.
    pub alpha_mle_standard_error: f64,
    /// Standard error of `beta_mle`.
    pub beta_mle_standard_error: f64,
    /// Mean tilt of the sample, deg.
    pub mean_tilt_deg: f64,
}

impl ReferenceFit {
    /// The rock model the scenarios use: the method-of-moments Beta.
    ///
    /// Neither Beta is the true tilt distribution, so the choice is about
    /// which features to keep. The bounce depends on the tilt through
    /// `cos²θ_p` (normal rebound, hence settling) and `sin 2θ_p` (the
    /// tangential kick), and the method of moments reproduces these at
    /// least as well as maximum likelihood: for the nominal rocks
    /// `E[sin 2θ]` is 0.7109 in the sample, 0.7129 for MoM and 0.7235 for
    /// MLE (`E[cos²θ]`: 0.6980, 0.6932, 0.6872); for flat rocks `E[sin 2θ]`
    /// is 0.4517, 0.4576 and 0.4841 (`E[cos²θ]`: 0.8949, 0.8901, 0.8901).
    /// MoM also keeps the mean and the spread of the tilt exactly, and its
    /// KS distance from the sample is the smaller for the nominal rocks
    /// (0.025 against 0.036; for flat rocks 0.087 against 0.074). A test
    /// checks the `E[sin 2θ]` ordering on fresh samples.
    pub fn rock_model(&self) -> RockModel {
        RockModel {
            alpha: self.alpha_mom,
            beta: self.beta_mom,
        }
    }
}

/// Fit for the nominal rocks ([`NOMINAL_BOULDER`]): mean tilt 31.39°,
/// standard deviation 18.37°; KS distance of the sample from the MoM Beta
/// 0.025, from the MLE Beta 0.036.
pub const NOMINAL_ROCKS_FIT: ReferenceFit = ReferenceFit {
    shape: NOMINAL_BOULDER,
    alpha_mom: 1.5514,
    beta_mom: 2.8973,
    alpha_mom_standard_error: 0.0012,
    beta_mom_standard_error: 0.0028,
    alpha_mle: 1.6339,
    beta_mle: 2.9791,
    alpha_mle_standard_error: 0.0011,
    beta_mle_standard_error: 0.0029,
    mean_tilt_deg: 31.386,
};

/// Fit for the flat rocks ([`FLAT_BOULDER`]): mean tilt 15.69°, standard
/// deviation 12.95°; KS distance of the sample from the MoM Beta 0.087,
/// from the MLE Beta 0.074.
pub const FLAT_ROCKS_FIT: ReferenceFit = ReferenceFit {
    shape: FLAT_BOULDER,
    alpha_mom: 1.0379,
    beta_mom: 4.9151,
    alpha_mom_standard_error: 0.0011,
    beta_mom_standard_error: 0.0070,
    alpha_mle: 1.3472,
    beta_mle: 6.1146,
    alpha_mle_standard_error: 0.0011,
    beta_mle_standard_error: 0.0078,
    mean_tilt_deg: 15.692,
};
