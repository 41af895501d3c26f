//! Step observers: a callback after every accepted step, with the step's
//! dense output, for writing trajectories at a fixed output interval or
//! stopping on a condition of the caller's own.

use std::ops::ControlFlow;

use super::dense_output::DenseOutput;
use super::event::EventOccurrence;

/// One accepted step as seen by an observer.
#[derive(Debug, Clone, Copy)]
pub struct AcceptedStep<'a, const N: usize> {
    /// Time at the start of the step.
    pub t_start: f64,
    /// Time up to which the step is part of the trajectory: the step's end,
    /// or the time of a terminal event located inside it.
    pub t_end: f64,
    /// State at `t_end`.
    pub y_end: [f64; N],
    /// Interpolant over the whole step (which may extend past `t_end`).
    pub dense_output: &'a DenseOutput<N>,
}

impl<const N: usize> AcceptedStep<'_, N> {
    /// The interpolated state at `t` (meant for `t` between `t_start` and `t_end`).
    pub fn evaluate(&self, t: f64) -> [f64; N] {
        self.dense_output.evaluate(t)
    }

    /// The times `origin + k · interval` (integer `k`) that fall in this
    /// step, excluding `t_start` and including `t_end`, in integration
    /// order. Over consecutive steps this visits every point of the output
    /// grid once; the initial time itself is the caller's to write. Empty if
    /// `interval` is not finite and positive.
    pub fn grid_times(&self, origin: f64, interval: f64) -> GridTimes {
        GridTimes::new(origin, interval, self.t_start, self.t_end)
    }
}

/// Iterator over output-grid times inside one step; see [`AcceptedStep::grid_times`].
#[derive(Debug, Clone)]
pub struct GridTimes {
    origin: f64,
    interval: f64,
    next: f64,
    last: f64,
    increment: f64,
}

impl GridTimes {
    fn new(origin: f64, interval: f64, t_start: f64, t_end: f64) -> Self {
        let empty = Self {
            origin,
            interval,
            next: 1.0,
            last: 0.0,
            increment: 1.0,
        };
        let valid = interval.is_finite()
            && interval > 0.0
            && origin.is_finite()
            && t_start.is_finite()
            && t_end.is_finite();
        if !valid || t_start == t_end {
            return empty;
        }
        let time = |k: f64| origin + k * interval;
        if t_end > t_start {
            // Grid indices with t_start < time(k) <= t_end.
            let mut first = ((t_start - origin) / interval).floor() + 1.0;
            while time(first - 1.0) > t_start {
                first -= 1.0;
            }
            while time(first) <= t_start {
                first += 1.0;
            }
            let mut last = ((t_end - origin) / interval).floor();
            while time(last + 1.0) <= t_end {
                last += 1.0;
            }
            while time(last) > t_end {
                last -= 1.0;
            }
            Self {
                next: first,
                last,
                increment: 1.0,
                ..empty
            }
        } else {
            // Grid indices with t_end <= time(k) < t_start, descending.
            let mut first = ((t_start - origin) / interval).ceil() - 1.0;
            while time(first + 1.0) < t_start {
                first += 1.0;
            }
            while time(first) >= t_start {
                first -= 1.0;
            }
            let mut last = ((t_end - origin) / interval).ceil();
            while time(last - 1.0) >= t_end {
                last -= 1.0;
            }
            while time(last) < t_end {
                last += 1.0;
            }
            Self {
                next: first,
                last,
                increment: -1.0,
                ..empty
            }
        }
    }
}

impl Iterator for GridTimes {
    type Item = f64;

    fn next(&mut self) -> Option<f64> {
        if (self.last - self.next) * self.increment < 0.0 {
            return None;
        }
        let t = self.origin + self.next * self.interval;
        self.next += self.increment;
        Some(t)
    }
}

/// Receives every accepted step of an integration and every located event.
///
/// Closures `FnMut(&AcceptedStep<'_, N>) -> ControlFlow<()>` are observers.
pub trait StepObserver<const N: usize> {
    /// Called after each accepted step, after the step's events have been
    /// located. Returning `ControlFlow::Break(())` stops the integration at
    /// `step.t_end` with `StopReason::Observer`.
    fn on_step(&mut self, step: &AcceptedStep<'_, N>) -> ControlFlow<()>;

    /// Called for every located event, whatever its action, in time order
    /// and before `on_step` of the step containing it. Does nothing by default.
    fn on_event(&mut self, occurrence: &EventOccurrence<N>) {
        let _ = occurrence;
    }
}

impl<F, const N: usize> StepObserver<N> for F
where
    F: FnMut(&AcceptedStep<'_, N>) -> ControlFlow<()>,
{
    fn on_step(&mut self, step: &AcceptedStep<'_, N>) -> ControlFlow<()> {
        self(step)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn collect(origin: f64, interval: f64, t_start: f64, t_end: f64) -> Vec<f64> {
        GridTimes::new(origin, interval, t_start, t_end).collect()
    }

    #[test]
    fn forward_grid_excludes_start_and_includes_end() {
        assert_eq!(collect(0.0, 0.5, 0.0, 1.5), vec![0.5, 1.0, 1.5]);
        assert_eq!(collect(0.0, 0.5, 0.2, 0.4), Vec::<f64>::new());
        assert_eq!(collect(1.0, 0.25, 0.9, 1.3), vec![1.0, 1.25]);
    }

    #[test]
    fn backward_grid_runs_in_integration_order() {
        assert_eq!(collect(0.0, 0.5, 1.5, 0.0), vec![1.0, 0.5, 0.0]);
        assert_eq!(collect(0.0, 0.5, -0.1, -1.2), vec![-0.5, -1.0]);
    }

    #[test]
    fn consecutive_steps_visit_each_grid_point_once() {
        let cuts = [0.0, 0.1, 0.30000000000000004, 0.7, 0.7000000000000001, 1.0];
        let all: Vec<f64> = cuts
            .windows(2)
            .flat_map(|w| collect(0.0, 0.1, w[0], w[1]))
            .collect();
        assert_eq!(all.len(), 10, "{all:?}");
        for (k, t) in all.iter().enumerate() {
            assert_eq!(*t, (k + 1) as f64 * 0.1);
        }
    }

    #[test]
    fn invalid_interval_gives_nothing() {
        assert!(collect(0.0, 0.0, 0.0, 1.0).is_empty());
        assert!(collect(0.0, f64::NAN, 0.0, 1.0).is_empty());
        assert!(collect(0.0, -1.0, 0.0, 1.0).is_empty());
    }
}
