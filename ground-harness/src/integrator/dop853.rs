//! The adaptive DOP853 driver: step-size control, dense output, events,
//! observers and stop reasons.

use std::ops::ControlFlow;

use super::dense_output::DenseOutput;
use super::event::{Crossing, Event, EventAction, EventTracker, StepEvents};
use super::observer::{AcceptedStep, StepObserver};
use super::settings::{Settings, SettingsError};
use super::stepper::{
    DENSE_EVALUATIONS, STEP_EVALUATIONS, Stages, advance, dense_output, error_norm,
    initial_step_size,
};
use super::system::OdeSystem;

/// Consecutive steps with a non-finite error estimate (each shrinking the
/// step by `StepControl::min_factor`) before giving up with `NonFiniteState`.
const MAX_NON_FINITE_RETRIES: u32 = 30;

/// Why an integration returned.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum StopReason {
    /// The end time was reached.
    ReachedEnd,
    /// A terminal event was located; `Integration::t` and `Integration::y`
    /// are the root and the state there.
    Event {
        /// Index of the event in the slice given to the integrator.
        index: usize,
        /// Event function value at the root.
        value: f64,
        /// How the function crossed zero.
        crossing: Crossing,
    },
    /// The step observer asked to stop.
    Observer,
    /// The step size fell below what `f64` time can resolve
    /// (`0.1 |h| ≤ ε |t|`): the solution is (nearly) singular there.
    StepSizeUnderflow,
    /// `Settings::max_steps` attempted steps were used up.
    MaxStepsReached,
    /// The derivative or the solution stopped being finite (at the start, or
    /// in every retried step with ever smaller sizes).
    NonFiniteState,
}

impl StopReason {
    /// Whether the integration ended as asked (end time, event or observer),
    /// not by a numerical failure.
    pub fn is_success(&self) -> bool {
        matches!(self, Self::ReachedEnd | Self::Event { .. } | Self::Observer)
    }
}

/// Work counters of one integration.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Statistics {
    /// Accepted steps.
    pub accepted_steps: u64,
    /// Rejected steps (error too large, or non-finite values).
    pub rejected_steps: u64,
    /// Evaluations of the right-hand side.
    pub function_evaluations: u64,
    /// Evaluations of event functions, including root finding.
    pub event_function_evaluations: u64,
}

/// The result of one call to [`Dop853::integrate`] or [`Dop853::integrate_with`].
#[derive(Debug, Clone, PartialEq)]
pub struct Integration<const N: usize> {
    /// Why it returned.
    pub stop_reason: StopReason,
    /// Time reached: the end time, the terminal event's root, the end of the
    /// step where the observer stopped, or the last accepted point on failure.
    pub t: f64,
    /// State at `t`.
    pub y: [f64; N],
    /// Work done.
    pub statistics: Statistics,
    /// Occurrences of `EventAction::Record` events, in time order.
    pub recorded_events: Vec<super::event::EventOccurrence<N>>,
    /// Step size (signed) the controller proposes next. Passing it as
    /// `Settings::initial_step_size` continues smoothly from `(t, y)` when
    /// the state has not been changed; after a discontinuity (a bounce),
    /// leave the initial step to the heuristic.
    pub next_step_size: f64,
}

/// An input to an integration that cannot be integrated.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum IntegrationError {
    /// The start or end time is not finite.
    #[error("integration interval [{t0}, {t_end}] is not finite")]
    NonFiniteTime {
        /// Start time given.
        t0: f64,
        /// End time given.
        t_end: f64,
    },
    /// A component of the initial state is not finite.
    #[error("initial state component {component} is {value}; expected a finite value")]
    NonFiniteInitialState {
        /// State component.
        component: usize,
        /// Offending value.
        value: f64,
    },
    /// An event's value tolerance is negative or not finite.
    #[error("value tolerance of event {index} is {value}; expected a finite value of at least 0")]
    EventTolerance {
        /// Index of the event.
        index: usize,
        /// Offending value.
        value: f64,
    },
}

/// Hairer's DOP853: explicit Runge–Kutta of order 8 (Dormand–Prince 8(5,3))
/// with adaptive steps, 7th-order dense output and event location.
///
/// Each call to [`integrate`](Self::integrate) or
/// [`integrate_with`](Self::integrate_with) is a fresh start from `(t0, y0)`:
/// it evaluates `f(t0, y0)`, picks a first step (Hairer's heuristic unless
/// `Settings::initial_step_size` is set) and carries nothing over but the
/// settings. That is exactly what a restart after a discontinuous change of
/// state (a bounce) needs. `t_end < t0` integrates backwards.
///
/// Cost per accepted step: 12 function evaluations, plus 3 for the dense
/// output, which is built only when there are events or an observer. No
/// allocation per step; `[f64; N]` states live on the stack.
#[derive(Debug, Clone)]
pub struct Dop853<const N: usize> {
    settings: Settings<N>,
    stages: Stages<N>,
    last_dense_output: Option<DenseOutput<N>>,
}

impl<const N: usize> Dop853<N> {
    /// An integrator with validated settings.
    pub fn new(settings: Settings<N>) -> Result<Self, SettingsError> {
        settings.validate()?;
        Ok(Self {
            settings,
            stages: [[0.0; N]; 16],
            last_dense_output: None,
        })
    }

    /// The settings in use.
    pub fn settings(&self) -> &Settings<N> {
        &self.settings
    }

    /// Dense output of the last accepted step of the last call, if that
    /// call built one (it had events or an observer). A terminal event's
    /// root lies inside this step.
    pub fn last_dense_output(&self) -> Option<&DenseOutput<N>> {
        self.last_dense_output.as_ref()
    }

    /// Integrates `system` from `(t0, y0)` to `t_end`, without events or observer.
    pub fn integrate<S: OdeSystem<N>>(
        &mut self,
        system: &mut S,
        t0: f64,
        y0: [f64; N],
        t_end: f64,
    ) -> Result<Integration<N>, IntegrationError> {
        self.integrate_with(system, t0, y0, t_end, &[], None)
    }

    /// Integrates `system` from `(t0, y0)` to `t_end`, locating the zeros of
    /// `events` on the dense output and reporting every accepted step to
    /// `observer`. Numerical failures are not errors: they come back as the
    /// [`StopReason`] with the last accepted state.
    pub fn integrate_with<S: OdeSystem<N>>(
        &mut self,
        system: &mut S,
        t0: f64,
        y0: [f64; N],
        t_end: f64,
        events: &[Event<'_, N>],
        mut observer: Option<&mut dyn StepObserver<N>>,
    ) -> Result<Integration<N>, IntegrationError> {
        if !(t0.is_finite() && t_end.is_finite()) {
            return Err(IntegrationError::NonFiniteTime { t0, t_end });
        }
        if let Some((component, &value)) = y0.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(IntegrationError::NonFiniteInitialState { component, value });
        }
        if let Some((index, event)) = events
            .iter()
            .enumerate()
            .find(|(_, e)| !(e.value_tolerance.is_finite() && e.value_tolerance >= 0.0))
        {
            return Err(IntegrationError::EventTolerance {
                index,
                value: event.value_tolerance,
            });
        }

        self.last_dense_output = None;
        let settings = self.settings;
        let control = settings.step_control;
        let mut statistics = Statistics::default();
        let mut recorded_events = Vec::new();
        let mut tracker = (!events.is_empty()).then(|| EventTracker::new(events, t0, &y0));
        let needs_dense_output = tracker.is_some() || observer.is_some();
        let direction = (t_end - t0).signum();
        let max_step = settings.max_step_size.min((t_end - t0).abs());
        let stages = &mut self.stages;

        // (why it stopped, t, y, proposed next step)
        let (stop_reason, t, y, next_step_size) = 'integration: {
            if t_end == t0 {
                break 'integration (StopReason::ReachedEnd, t0, y0, 0.0);
            }
            stages[0] = system.derivative(t0, &y0);
            statistics.function_evaluations += 1;
            if !stages[0].iter().all(|v| v.is_finite()) {
                break 'integration (StopReason::NonFiniteState, t0, y0, 0.0);
            }

            let mut h = match settings.initial_step_size {
                Some(h) => direction * h.abs().min(max_step),
                None => {
                    statistics.function_evaluations += 1;
                    let f0 = stages[0];
                    initial_step_size(
                        system,
                        t0,
                        &y0,
                        &f0,
                        direction,
                        &settings.tolerance,
                        max_step,
                    )
                }
            };

            let error_exponent = 1.0 / 8.0 - 0.2 * control.stabilisation;
            let mut previous_error: f64 = 1e-4;
            let mut rejected_last = false;
            let mut non_finite_retries = 0;
            let mut attempts = 0usize;
            let mut t = t0;
            let mut y = y0;

            loop {
                if attempts >= settings.max_steps {
                    break 'integration (StopReason::MaxStepsReached, t, y, h);
                }
                if 0.1 * h.abs() <= f64::EPSILON * t.abs() || h.abs() < f64::MIN_POSITIVE {
                    let reason = if non_finite_retries > 0 {
                        StopReason::NonFiniteState
                    } else {
                        StopReason::StepSizeUnderflow
                    };
                    break 'integration (reason, t, y, h);
                }
                let mut last = false;
                if (t + 1.01 * h - t_end) * direction > 0.0 {
                    h = t_end - t;
                    last = true;
                }
                attempts += 1;

                let y_new = advance(system, t, &y, h, stages);
                statistics.function_evaluations += STEP_EVALUATIONS;
                let error = error_norm(&y, &y_new, h, stages, &settings.tolerance);
                let finite = error.is_finite() && y_new.iter().all(|v| v.is_finite());
                let end_derivative = if finite && error <= 1.0 {
                    statistics.function_evaluations += 1;
                    Some(system.derivative(t + h, &y_new))
                } else {
                    None
                };

                // Non-finite values anywhere in the step: retry it smaller.
                let end_derivative_finite = end_derivative
                    .as_ref()
                    .is_none_or(|f| f.iter().all(|v| v.is_finite()));
                if !finite || !end_derivative_finite {
                    statistics.rejected_steps += 1;
                    non_finite_retries += 1;
                    if non_finite_retries > MAX_NON_FINITE_RETRIES {
                        break 'integration (StopReason::NonFiniteState, t, y, h);
                    }
                    h *= control.min_factor;
                    rejected_last = true;
                    continue;
                }

                let growth = error.powf(error_exponent);
                let Some(end_derivative) = end_derivative else {
                    // Error too large: shrink, never by more than the minimum factor.
                    statistics.rejected_steps += 1;
                    h /= (growth / control.safety_factor).min(1.0 / control.min_factor);
                    rejected_last = true;
                    continue;
                };
                let factor = (growth
                    / (previous_error.powf(control.stabilisation) * control.safety_factor))
                    .clamp(1.0 / control.max_factor, 1.0 / control.min_factor);
                let mut h_new = h / factor;

                // Accepted; the end derivative is the next step's first stage.
                stages[12] = end_derivative;
                non_finite_retries = 0;
                previous_error = error.max(1e-4);
                statistics.accepted_steps += 1;
                let t_new = if last { t_end } else { t + h };

                if needs_dense_output {
                    let dense = dense_output(system, t, &y, &y_new, h, stages);
                    statistics.function_evaluations += DENSE_EVALUATIONS;
                    let dense = &*self.last_dense_output.insert(dense);

                    let terminal = tracker.as_mut().and_then(|tracker| {
                        let outcome = tracker.scan_step(
                            events,
                            dense,
                            t_new,
                            &y_new,
                            settings.event_samples_per_step,
                            |occurrence| {
                                if let Some(observer) = observer.as_mut() {
                                    observer.on_event(occurrence);
                                }
                                if events
                                    .get(occurrence.index)
                                    .is_some_and(|e| e.action == EventAction::Record)
                                {
                                    recorded_events.push(*occurrence);
                                }
                            },
                        );
                        match outcome {
                            StepEvents::Stop(occurrence) => Some(occurrence),
                            StepEvents::Continue => None,
                        }
                    });

                    let (t_stop, y_stop) = terminal.map_or((t_new, y_new), |o| (o.t, o.y));
                    let observer_flow = match observer.as_mut() {
                        Some(observer) => observer.on_step(&AcceptedStep {
                            t_start: t,
                            t_end: t_stop,
                            y_end: y_stop,
                            dense_output: dense,
                        }),
                        None => ControlFlow::Continue(()),
                    };
                    if let Some(occurrence) = terminal {
                        let reason = StopReason::Event {
                            index: occurrence.index,
                            value: occurrence.value,
                            crossing: occurrence.crossing,
                        };
                        break 'integration (reason, occurrence.t, occurrence.y, h);
                    }
                    if observer_flow.is_break() {
                        break 'integration (StopReason::Observer, t_new, y_new, h_new);
                    }
                }

                stages[0] = stages[12];
                y = y_new;
                t = t_new;
                if last {
                    break 'integration (StopReason::ReachedEnd, t, y, h_new);
                }
                if h_new.abs() > max_step {
                    h_new = direction * max_step;
                }
                if rejected_last {
                    h_new = direction * h_new.abs().min(h.abs());
                }
                rejected_last = false;
                h = h_new;
            }
        };

        statistics.event_function_evaluations =
            tracker.as_ref().map_or(0, |tracker| tracker.evaluations);
        Ok(Integration {
            stop_reason,
            t,
            y,
            statistics,
            recorded_events,
            next_step_size,
        })
    }
}
