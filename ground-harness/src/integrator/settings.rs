//! Tolerances and step-size control parameters of the adaptive integrator.

/// Error tolerances, per state component.
///
/// A step is accepted when the RMS over components of
/// `errᵢ / (absoluteᵢ + relativeᵢ · max(|yᵢ|, |yᵢ_new|))` is at most 1, as in
/// `dop853`. Tolerances are in the units of the state (dimensionless CR3BP
/// units for the landing dynamics).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tolerance<const N: usize> {
    /// Relative tolerance of each component; finite and above 10 ε.
    pub relative: [f64; N],
    /// Absolute tolerance of each component, in the component's units; finite and positive.
    pub absolute: [f64; N],
}

impl<const N: usize> Tolerance<N> {
    /// The same relative and absolute tolerance for every component.
    pub fn uniform(relative: f64, absolute: f64) -> Self {
        Self {
            relative: [relative; N],
            absolute: [absolute; N],
        }
    }

    /// Different tolerances per component (e.g. position and velocity scaled apart).
    pub fn per_component(relative: [f64; N], absolute: [f64; N]) -> Self {
        Self { relative, absolute }
    }
}

/// Parameters of the step-size controller, with `dop853`'s defaults.
///
/// After a step with error norm `err` the next step is
/// `h_new = h / clamp(err^(1/8 − 0.2 β) / (err_prev^β · safety), 1/max_factor, 1/min_factor)`,
/// i.e. the step changes by a factor in `[min_factor, max_factor]`; after a
/// rejection it never grows.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepControl {
    /// Safety factor on the optimal step, in (1e-4, 1). Default 0.9.
    pub safety_factor: f64,
    /// Smallest factor by which a step may shrink, in (0, 1]. Default 0.333.
    pub min_factor: f64,
    /// Largest factor by which a step may grow, at least 1. Default 6.
    pub max_factor: f64,
    /// Lund stabilisation exponent β in [0, 0.2] (PI control); 0 is the
    /// classical controller. Default 0.
    pub stabilisation: f64,
}

impl Default for StepControl {
    fn default() -> Self {
        Self {
            safety_factor: 0.9,
            min_factor: 0.333,
            max_factor: 6.0,
            stabilisation: 0.0,
        }
    }
}

/// Everything that configures an adaptive integration.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Settings<const N: usize> {
    /// Local error tolerances.
    pub tolerance: Tolerance<N>,
    /// Step-size controller.
    pub step_control: StepControl,
    /// Largest allowed step magnitude, in time units; `f64::INFINITY` for none.
    /// Bounding it also bounds how long an excursion of an event function
    /// across zero and back can be and still go unseen (see `Event`).
    pub max_step_size: f64,
    /// First step magnitude to try; `None` uses Hairer's heuristic (two extra
    /// function evaluations). Its sign is ignored: the direction comes from
    /// the end time.
    pub initial_step_size: Option<f64>,
    /// Largest number of attempted steps (accepted and rejected) in one call.
    pub max_steps: usize,
    /// Number of equally spaced points inside each step at which event
    /// functions are sampled, besides the step's ends. Sampling inside the
    /// step catches a function that crosses zero and returns within one step
    /// (a grazing pass through a body); it costs only dense-output
    /// evaluations. Default 3.
    pub event_samples_per_step: usize,
}

impl<const N: usize> Settings<N> {
    /// Settings with the given tolerances and every other parameter at its default.
    pub fn new(tolerance: Tolerance<N>) -> Self {
        Self {
            tolerance,
            step_control: StepControl::default(),
            max_step_size: f64::INFINITY,
            initial_step_size: None,
            max_steps: 100_000,
            event_samples_per_step: 3,
        }
    }

    /// Checks every parameter against its documented range.
    pub fn validate(&self) -> Result<(), SettingsError> {
        let min_relative = 10.0 * f64::EPSILON;
        for (component, (&relative, &absolute)) in self
            .tolerance
            .relative
            .iter()
            .zip(&self.tolerance.absolute)
            .enumerate()
        {
            if !(relative.is_finite() && relative > min_relative) {
                return Err(SettingsError::RelativeTolerance {
                    component,
                    value: relative,
                });
            }
            if !(absolute.is_finite() && absolute > 0.0) {
                return Err(SettingsError::AbsoluteTolerance {
                    component,
                    value: absolute,
                });
            }
        }
        let control = &self.step_control;
        if !(control.safety_factor > 1e-4 && control.safety_factor < 1.0) {
            return Err(SettingsError::SafetyFactor(control.safety_factor));
        }
        if !(control.min_factor > 0.0 && control.min_factor <= 1.0) {
            return Err(SettingsError::MinFactor(control.min_factor));
        }
        if !(control.max_factor >= 1.0 && control.max_factor.is_finite()) {
            return Err(SettingsError::MaxFactor(control.max_factor));
        }
        if !(0.0..=0.2).contains(&control.stabilisation) {
            return Err(SettingsError::Stabilisation(control.stabilisation));
        }
        if self.max_step_size.is_nan() || self.max_step_size <= 0.0 {
            return Err(SettingsError::MaxStepSize(self.max_step_size));
        }
        if let Some(h) = self.initial_step_size
            && !(h.is_finite() && h != 0.0)
        {
            return Err(SettingsError::InitialStepSize(h));
        }
        if self.max_steps == 0 {
            return Err(SettingsError::MaxSteps);
        }
        Ok(())
    }
}

/// A parameter of [`Settings`] outside its documented range.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum SettingsError {
    /// A relative tolerance is not finite or not above 10 ε.
    #[error(
        "relative tolerance of component {component} is {value}; expected a finite value above 2.2e-15"
    )]
    RelativeTolerance {
        /// State component.
        component: usize,
        /// Offending value.
        value: f64,
    },
    /// An absolute tolerance is not finite and positive.
    #[error(
        "absolute tolerance of component {component} is {value}; expected a finite positive value"
    )]
    AbsoluteTolerance {
        /// State component.
        component: usize,
        /// Offending value.
        value: f64,
    },
    /// The safety factor is outside (1e-4, 1).
    #[error("step safety factor is {0}; expected a value in (1e-4, 1)")]
    SafetyFactor(f64),
    /// The smallest step factor is outside (0, 1].
    #[error("minimum step factor is {0}; expected a value in (0, 1]")]
    MinFactor(f64),
    /// The largest step factor is below 1 or not finite.
    #[error("maximum step factor is {0}; expected a finite value of at least 1")]
    MaxFactor(f64),
    /// The stabilisation exponent is outside [0, 0.2].
    #[error("step stabilisation exponent is {0}; expected a value in [0, 0.2]")]
    Stabilisation(f64),
    /// The largest step is not positive.
    #[error("maximum step size is {0}; expected a positive value (or infinity)")]
    MaxStepSize(f64),
    /// The initial step is zero or not finite.
    #[error("initial step size is {0}; expected a finite non-zero value")]
    InitialStepSize(f64),
    /// The step budget is zero.
    #[error("maximum number of steps is 0; expected at least 1")]
    MaxSteps,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_valid_and_match_dop853() {
        let settings = Settings::<6>::new(Tolerance::uniform(1e-10, 1e-12));
        assert_eq!(settings.validate(), Ok(()));
        assert_eq!(settings.step_control.safety_factor, 0.9);
        assert_eq!(settings.step_control.min_factor, 0.333);
        assert_eq!(settings.step_control.max_factor, 6.0);
        assert_eq!(settings.max_steps, 100_000);
    }

    #[test]
    fn out_of_range_parameters_are_named() {
        let good = Settings::<2>::new(Tolerance::uniform(1e-10, 1e-12));

        let mut s = good;
        s.tolerance.relative[1] = 1e-17;
        assert!(matches!(
            s.validate(),
            Err(SettingsError::RelativeTolerance { component: 1, .. })
        ));

        let mut s = good;
        s.tolerance.absolute[0] = 0.0;
        assert!(matches!(
            s.validate(),
            Err(SettingsError::AbsoluteTolerance { component: 0, .. })
        ));

        let mut s = good;
        s.step_control.safety_factor = 1.5;
        assert_eq!(s.validate(), Err(SettingsError::SafetyFactor(1.5)));

        let mut s = good;
        s.max_step_size = f64::NAN;
        assert!(matches!(s.validate(), Err(SettingsError::MaxStepSize(_))));

        let mut s = good;
        s.initial_step_size = Some(0.0);
        assert_eq!(s.validate(), Err(SettingsError::InitialStepSize(0.0)));

        let mut s = good;
        s.max_steps = 0;
        assert_eq!(s.validate(), Err(SettingsError::MaxSteps));
    }
}
