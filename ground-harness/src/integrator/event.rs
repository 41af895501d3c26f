//! Event functions and their location on the dense output.
//!
//! An event is a zero of a scalar function `g(t, y)` along the trajectory
//! (for contact, `g = E − 1` with `E` the ellipsoid function of a body).
//! After every accepted step the integrator samples each `g` at the step's
//! ends and at `Settings::event_samples_per_step` equally spaced points
//! inside it, all on the dense output; a sign change between two consecutive
//! samples brackets a root, which Brent's method then refines on the dense
//! output until `|g| ≤ value_tolerance` or the bracket collapses to adjacent
//! floating-point times. The state is never stepped "into" the event.
//!
//! **Directions** are judged along the integration, from the earlier-computed
//! sample to the later one: in a backward integration `Falling` means `g`
//! decreasing as `t` decreases.
//!
//! **A zero at the start is not an event.** When an integration starts (or
//! restarts after a bounce) with `|g(t₀, y₀)| ≤ value_tolerance`, or with a
//! root within a few units in the last place of `t₀`, that zero belongs to
//! the previous event: the function's sign is taken from the first sample
//! where `|g|` exceeds the tolerance, and only later crossings count. A
//! located root is returned on the far side of the crossing whenever the
//! value tolerance was not reached, so a restart from it never sees the same
//! crossing twice.
//!
//! **Limits.** Two roots between consecutive samples (an excursion across
//! zero and back shorter than the sample spacing) are not seen; bound the
//! sample spacing with `Settings::max_step_size` and
//! `Settings::event_samples_per_step` where that matters. The located root
//! is a root of `g` along the dense output, which differs from the exact
//! trajectory by about the integration tolerance.

use super::dense_output::DenseOutput;
use super::root_finding::brent;

/// Which sign changes of an event function count.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CrossingDirection {
    /// From negative to positive (along the integration).
    Rising,
    /// From positive to negative (along the integration); e.g. `E − 1`
    /// when a trajectory enters a body.
    Falling,
    /// Either way.
    Either,
}

/// The way an event function actually crossed zero.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Crossing {
    /// From negative to positive (along the integration).
    Rising,
    /// From positive to negative (along the integration).
    Falling,
}

impl CrossingDirection {
    fn admits(self, crossing: Crossing) -> bool {
        match self {
            Self::Either => true,
            Self::Rising => crossing == Crossing::Rising,
            Self::Falling => crossing == Crossing::Falling,
        }
    }
}

/// What the integrator does when it locates an event.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum EventAction {
    /// Stop the integration at the root and return the state there
    /// (a terminal event: impact, escape).
    Stop,
    /// Store the occurrence in `Integration::recorded_events` and carry on
    /// (plane crossings, periapsis passages).
    Record,
    /// Pass the occurrence to the step observer only and carry on (for
    /// streaming or counting without storing).
    Continue,
}

/// Signature of an event function `g(t, y)`.
pub type EventFunction<'a, const N: usize> = dyn Fn(f64, &[f64; N]) -> f64 + 'a;

/// A scalar event function with the crossings it watches for and what to do at one.
pub struct Event<'a, const N: usize> {
    function: Box<EventFunction<'a, N>>,
    /// Crossings that count.
    pub direction: CrossingDirection,
    /// What a located root does to the integration.
    pub action: EventAction,
    /// Tolerance on `|g|` at the located root, in the units of `g`; the root
    /// finder stops as soon as it holds. 0 (the default) refines until the
    /// bracket in time collapses to adjacent `f64` values. It also sets the
    /// band `|g| ≤ value_tolerance` in which a zero at the start of an
    /// integration is treated as the previous event's.
    pub value_tolerance: f64,
}

impl<'a, const N: usize> Event<'a, N> {
    /// An event on the zeros of `function(t, y)`, with a value tolerance of 0.
    pub fn new(
        function: impl Fn(f64, &[f64; N]) -> f64 + 'a,
        direction: CrossingDirection,
        action: EventAction,
    ) -> Self {
        Self {
            function: Box::new(function),
            direction,
            action,
            value_tolerance: 0.0,
        }
    }

    /// The same event with a tolerance on `|g|` at located roots.
    pub fn with_value_tolerance(mut self, value_tolerance: f64) -> Self {
        self.value_tolerance = value_tolerance;
        self
    }

    /// The event function's value `g(t, y)`.
    pub fn value(&self, t: f64, y: &[f64; N]) -> f64 {
        (self.function)(t, y)
    }
}

impl<const N: usize> std::fmt::Debug for Event<'_, N> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Event")
            .field("direction", &self.direction)
            .field("action", &self.action)
            .field("value_tolerance", &self.value_tolerance)
            .finish_non_exhaustive()
    }
}

/// One located root of an event function.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EventOccurrence<const N: usize> {
    /// Index of the event in the slice given to the integrator.
    pub index: usize,
    /// Time of the root.
    pub t: f64,
    /// State at the root, from the dense output.
    pub y: [f64; N],
    /// Event function value at the root (`|value| ≤ value_tolerance` unless
    /// the bracket collapsed first).
    pub value: f64,
    /// How the function crossed zero.
    pub crossing: Crossing,
}

/// What the tracker knows of one event function's sign.
#[derive(Debug, Clone, Copy)]
enum SignState {
    /// Within the zero band of a start (or exactly zero at a sample): the
    /// sign is not known yet.
    Undetermined,
    /// Last sample with a usable sign.
    Known { t: f64, value: f64 },
}

/// Outcome of scanning one accepted step for events.
pub(super) enum StepEvents<const N: usize> {
    /// No terminal event in the step.
    Continue,
    /// A terminal event: the integration stops there.
    Stop(EventOccurrence<N>),
}

/// Per-integration state of the event functions: the last sign of each and
/// scratch space, allocated once per call.
pub(super) struct EventTracker<const N: usize> {
    signs: Vec<SignState>,
    candidates: Vec<EventOccurrence<N>>,
    t_start: f64,
    /// Event-function evaluations so far (including root finding).
    pub evaluations: u64,
}

impl<const N: usize> EventTracker<N> {
    /// Evaluates every event at the start `(t0, y0)` of an integration.
    pub fn new(events: &[Event<'_, N>], t0: f64, y0: &[f64; N]) -> Self {
        let signs = events
            .iter()
            .map(|event| {
                let value = event.value(t0, y0);
                if value.is_nan() || value == 0.0 || value.abs() <= event.value_tolerance {
                    SignState::Undetermined
                } else {
                    SignState::Known { t: t0, value }
                }
            })
            .collect();
        Self {
            signs,
            candidates: Vec::with_capacity(events.len()),
            t_start: t0,
            evaluations: events.len() as u64,
        }
    }

    /// Scans one accepted step, given by its dense output and its exact end
    /// `(t_end, y_end)`, for roots of the events. Non-terminal occurrences
    /// before the first terminal one are handed to `on_located` in time
    /// order; the first terminal occurrence, if any, is returned.
    pub fn scan_step(
        &mut self,
        events: &[Event<'_, N>],
        dense: &DenseOutput<N>,
        t_end: f64,
        y_end: &[f64; N],
        interior_samples: usize,
        mut on_located: impl FnMut(&EventOccurrence<N>),
    ) -> StepEvents<N> {
        let t_step_start = dense.t_start();
        let span = t_end - t_step_start;
        let direction = span.signum();
        let sample_count = interior_samples + 1;
        // Roots this close to the start of the integration are the start's own zero.
        let start_band = 8.0 * f64::EPSILON * self.t_start.abs().max(span.abs());

        for sample in 1..=sample_count {
            let (t, y) = if sample == sample_count {
                (t_end, *y_end)
            } else {
                let t = t_step_start + span * (sample as f64 / sample_count as f64);
                (t, dense.evaluate(t))
            };
            self.candidates.clear();
            for (index, (event, sign)) in events.iter().zip(self.signs.iter_mut()).enumerate() {
                let value = event.value(t, &y);
                self.evaluations += 1;
                if value.is_nan() {
                    // No sign information at this sample; keep the last one.
                    continue;
                }
                let tolerance = event.value_tolerance;
                match *sign {
                    SignState::Undetermined => {
                        if value != 0.0 && value.abs() > tolerance {
                            *sign = SignState::Known { t, value };
                        }
                    }
                    SignState::Known {
                        t: t_previous,
                        value: previous,
                    } => {
                        let changed = value == 0.0 || (value > 0.0) != (previous > 0.0);
                        if !changed {
                            *sign = SignState::Known { t, value };
                            continue;
                        }
                        let crossing = if previous < 0.0 {
                            Crossing::Rising
                        } else {
                            Crossing::Falling
                        };
                        let root = brent(
                            |tau| event.value(tau, &dense.evaluate(tau)),
                            t_previous,
                            previous,
                            t,
                            value,
                            tolerance,
                        );
                        self.evaluations += root.evaluations;
                        // Without the value tolerance met, report the side past the crossing.
                        let (t_root, value_root) = if root.value_tolerance_met
                            || (root.best_value > 0.0) == (value > 0.0)
                        {
                            (root.best, root.best_value)
                        } else {
                            (root.other, root.other_value)
                        };
                        *sign = if value == 0.0 {
                            SignState::Undetermined
                        } else {
                            SignState::Known { t, value }
                        };
                        let is_start_zero = (t_root - self.t_start).abs() <= start_band;
                        if is_start_zero || !event.direction.admits(crossing) {
                            continue;
                        }
                        // Report the value of the very state returned (it can differ
                        // in the last bit from the bracket's when the root is a sample end).
                        let y_root = dense.evaluate(t_root);
                        let value_root = if t_root == t {
                            self.evaluations += 1;
                            event.value(t_root, &y_root)
                        } else {
                            value_root
                        };
                        self.candidates.push(EventOccurrence {
                            index,
                            t: t_root,
                            y: y_root,
                            value: value_root,
                            crossing,
                        });
                    }
                }
            }
            self.candidates
                .sort_by(|a, b| (a.t * direction).total_cmp(&(b.t * direction)));
            for occurrence in &self.candidates {
                on_located(occurrence);
                if events
                    .get(occurrence.index)
                    .is_some_and(|event| event.action == EventAction::Stop)
                {
                    return StepEvents::Stop(*occurrence);
                }
            }
        }
        StepEvents::Continue
    }
}
