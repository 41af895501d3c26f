//! Event location, direction filtering, restarts after a bounce, backward
//! integration with events, observers and stop reasons.

use std::ops::ControlFlow;

use super::reference::{max_abs_difference, oscillator, oscillator_exact};
use crate::integrator::{
    AcceptedStep, Crossing, CrossingDirection, Dop853, Event, EventAction, EventOccurrence,
    IntegrationError, Settings, StepObserver, StopReason, Tolerance,
};

const GRAVITY: f64 = 9.81;

/// Vertical motion under constant gravity; state [height, vertical velocity].
fn falling(_t: f64, s: &[f64; 2]) -> [f64; 2] {
    [s[1], -GRAVITY]
}

fn integrator<const N: usize>(rtol: f64, atol: f64) -> Dop853<N> {
    Dop853::new(Settings::new(Tolerance::uniform(rtol, atol))).unwrap()
}

#[test]
fn falling_body_reaches_the_ground_at_the_analytic_time() {
    let height = 10.0;
    let ground = Event::new(
        |_t, s: &[f64; 2]| s[0],
        CrossingDirection::Falling,
        EventAction::Stop,
    )
    .with_value_tolerance(1e-12);
    let run = integrator(1e-10, 1e-12)
        .integrate_with(&mut falling, 0.0, [height, 0.0], 10.0, &[ground], None)
        .unwrap();
    let exact = (2.0 * height / GRAVITY).sqrt();
    let StopReason::Event {
        index,
        value,
        crossing,
    } = run.stop_reason
    else {
        panic!("no impact: {:?}", run.stop_reason)
    };
    println!("impact at {} (exact {exact}), g = {value:.3e}", run.t);
    assert_eq!(index, 0);
    assert_eq!(crossing, Crossing::Falling);
    assert!(value.abs() <= 1e-12);
    assert_eq!(run.y[0], value);
    assert!(
        (run.t - exact).abs() <= 1e-12 * exact,
        "{} vs {exact}",
        run.t
    );
    assert!((run.y[1] + GRAVITY * exact).abs() <= 1e-11);
}

/// Circle x = cos t, y = sin t crossing the ellipse x²/1.2² + y²/0.8² = 1.
mod ellipse_crossing {
    pub const A: f64 = 1.2;
    pub const B: f64 = 0.8;

    pub fn circle(_t: f64, s: &[f64; 4]) -> [f64; 4] {
        [s[2], s[3], -s[0], -s[1]]
    }

    pub fn ellipse_function(_t: f64, s: &[f64; 4]) -> f64 {
        (s[0] / A).powi(2) + (s[1] / B).powi(2) - 1.0
    }

    /// First time the circle leaves the ellipse (g rising through 0).
    pub fn first_exit() -> f64 {
        let cos2 = (1.0 - 1.0 / (B * B)) / (1.0 / (A * A) - 1.0 / (B * B));
        cos2.sqrt().acos()
    }
}

#[test]
fn ellipse_crossings_are_located_to_the_value_tolerance_and_filtered_by_direction() {
    use ellipse_crossing::*;
    let stop_time = 10.0;
    let events = [
        Event::new(
            ellipse_function,
            CrossingDirection::Rising,
            EventAction::Record,
        )
        .with_value_tolerance(1e-12),
        Event::new(
            ellipse_function,
            CrossingDirection::Falling,
            EventAction::Record,
        )
        .with_value_tolerance(1e-12),
        Event::new(
            move |t, _s: &[f64; 4]| t - stop_time,
            CrossingDirection::Rising,
            EventAction::Stop,
        ),
    ];
    let run = integrator(1e-12, 1e-14)
        .integrate_with(&mut circle, 0.0, [1.0, 0.0, 0.0, 1.0], 20.0, &events, None)
        .unwrap();
    assert!(matches!(
        run.stop_reason,
        StopReason::Event { index: 2, .. }
    ));
    assert!((run.t - stop_time).abs() < 1e-12);

    // Exits at t1 + kπ, entries at π − t1 + kπ, all before the stop.
    let t1 = first_exit();
    let pi = std::f64::consts::PI;
    let mut expected: Vec<(usize, f64)> = (0..4)
        .flat_map(|k| {
            let k = f64::from(k);
            [(0, t1 + k * pi), (1, pi - t1 + k * pi)]
        })
        .filter(|&(_, t)| t < stop_time)
        .collect();
    expected.sort_by(|a, b| a.1.total_cmp(&b.1));

    assert_eq!(
        run.recorded_events.len(),
        expected.len(),
        "{:?}",
        run.recorded_events
    );
    let mut worst_time_error: f64 = 0.0;
    let mut worst_value: f64 = 0.0;
    for (occurrence, &(index, t)) in run.recorded_events.iter().zip(&expected) {
        assert_eq!(occurrence.index, index);
        let crossing = if index == 0 {
            Crossing::Rising
        } else {
            Crossing::Falling
        };
        assert_eq!(occurrence.crossing, crossing);
        assert!(occurrence.value.abs() <= 1e-12, "{occurrence:?}");
        assert_eq!(
            occurrence.value,
            ellipse_function(occurrence.t, &occurrence.y)
        );
        worst_time_error = worst_time_error.max((occurrence.t - t).abs());
        worst_value = worst_value.max(occurrence.value.abs());
    }
    println!(
        "{} ellipse crossings: worst time error {worst_time_error:.3e}, worst |g| {worst_value:.3e}",
        expected.len()
    );
    assert!(worst_time_error < 1e-10, "{worst_time_error}");
}

/// Drops a ball from `height` and bounces it with restitution `restitution`
/// `bounces` times, restarting the integrator from each impact with the
/// reflected velocity. Returns the impact times.
fn bounce_times(
    direction: CrossingDirection,
    value_tolerance: f64,
    restitution: f64,
    height: f64,
    bounces: usize,
) -> Vec<f64> {
    let ground = [
        Event::new(|_t, s: &[f64; 2]| s[0], direction, EventAction::Stop)
            .with_value_tolerance(value_tolerance),
    ];
    let mut integrator = integrator(1e-12, 1e-14);
    let mut t = 0.0;
    let mut state = [height, 0.0];
    let mut impacts = Vec::new();
    for _ in 0..bounces {
        let run = integrator
            .integrate_with(&mut falling, t, state, t + 100.0, &ground, None)
            .unwrap();
        assert!(
            matches!(
                run.stop_reason,
                StopReason::Event {
                    index: 0,
                    crossing: Crossing::Falling,
                    ..
                }
            ),
            "{:?} at t = {}",
            run.stop_reason,
            run.t
        );
        impacts.push(run.t);
        t = run.t;
        state = [run.y[0], -restitution * run.y[1]];
    }
    impacts
}

/// Impact times of a ball dropped from rest: t₁ = √(2h/g), then flights of 2 eᵏ v₁ / g.
fn analytic_bounce_times(restitution: f64, height: f64, bounces: usize) -> Vec<f64> {
    let first = (2.0 * height / GRAVITY).sqrt();
    let impact_speed = GRAVITY * first;
    let mut times = vec![first];
    let mut speed = impact_speed;
    for _ in 1..bounces {
        speed *= restitution;
        let previous = *times.last().unwrap();
        times.push(previous + 2.0 * speed / GRAVITY);
    }
    times
}

#[test]
fn bouncing_ball_restarts_follow_the_geometric_series() {
    let (restitution, height, bounces) = (0.8, 1.0, 12);
    let exact = analytic_bounce_times(restitution, height, bounces);
    for (direction, value_tolerance) in [
        (CrossingDirection::Falling, 1e-12),
        (CrossingDirection::Either, 1e-12),
        // Tolerance 0: the root comes back just past the crossing (below ground),
        // and the restart must not mistake the way out for a new event.
        (CrossingDirection::Either, 0.0),
    ] {
        let computed = bounce_times(direction, value_tolerance, restitution, height, bounces);
        let worst = computed
            .iter()
            .zip(&exact)
            .map(|(c, e)| (c - e).abs() / e)
            .fold(0.0, f64::max);
        println!(
            "{direction:?}, |g| tolerance {value_tolerance:e}: {bounces} bounces, worst relative time error {worst:.3e}"
        );
        assert!(worst < 1e-10, "{direction:?}: {computed:?} vs {exact:?}");
    }
}

#[test]
fn backward_integration_locates_events_along_the_integration_direction() {
    // Ball released from rest at t = 0 from height h: y = h − g t²/2 for all t.
    // Integrating back from its landing at T = √(2h/g), y − h/2 rises through
    // zero at t = +√(h/g) and falls through it at t = −√(h/g).
    let height = 10.0;
    let landing = (2.0 * height / GRAVITY).sqrt();
    let crossing_time = (height / GRAVITY).sqrt();
    let events = [
        Event::new(
            move |_t, s: &[f64; 2]| s[0] - 0.5 * height,
            CrossingDirection::Rising,
            EventAction::Record,
        )
        .with_value_tolerance(1e-12),
        Event::new(
            move |_t, s: &[f64; 2]| s[0] - 0.5 * height,
            CrossingDirection::Falling,
            EventAction::Stop,
        )
        .with_value_tolerance(1e-12),
    ];
    let run = integrator(1e-12, 1e-14)
        .integrate_with(
            &mut falling,
            landing,
            [0.0, -GRAVITY * landing],
            -5.0,
            &events,
            None,
        )
        .unwrap();
    assert_eq!(run.recorded_events.len(), 1);
    let recorded = run.recorded_events[0];
    assert_eq!(recorded.crossing, Crossing::Rising);
    assert!((recorded.t - crossing_time).abs() < 1e-12, "{recorded:?}");
    assert!(matches!(
        run.stop_reason,
        StopReason::Event {
            index: 1,
            crossing: Crossing::Falling,
            ..
        }
    ));
    assert!((run.t + crossing_time).abs() < 1e-12, "{}", run.t);
    assert!((run.y[1] - GRAVITY * crossing_time).abs() < 1e-10);
}

#[test]
fn a_zero_at_the_start_is_not_an_event() {
    // Starting exactly on the event surface, moving through it: no event at t0,
    // and the next genuine crossing is found.
    let events = [Event::new(
        |_t, s: &[f64; 2]| s[0],
        CrossingDirection::Either,
        EventAction::Record,
    )];
    let run = integrator(1e-12, 1e-14)
        .integrate_with(&mut oscillator, 0.0, [0.0, 1.0], 4.0, &events, None)
        .unwrap();
    // y = sin t: zeros at 0 (ignored) and π (falling).
    assert_eq!(run.recorded_events.len(), 1, "{:?}", run.recorded_events);
    assert_eq!(run.recorded_events[0].crossing, Crossing::Falling);
    assert!((run.recorded_events[0].t - std::f64::consts::PI).abs() < 1e-10);
}

#[test]
fn interior_samples_catch_a_grazing_excursion() {
    // x = cos t exceeds 0.999 only for |t| < 0.0447: a short excursion that
    // step-end checks alone can straddle. With steps ≤ 0.2 and 3 interior
    // samples (spacing ≤ 0.05), both crossings are found.
    let events = [Event::new(
        |_t, s: &[f64; 2]| s[0] - 0.999,
        CrossingDirection::Either,
        EventAction::Record,
    )
    .with_value_tolerance(1e-14)];
    let mut settings = Settings::new(Tolerance::uniform(1e-10, 1e-12));
    settings.max_step_size = 0.2;
    let t0 = -1.0;
    let run = Dop853::new(settings)
        .unwrap()
        .integrate_with(
            &mut oscillator,
            t0,
            oscillator_exact(t0),
            1.0,
            &events,
            None,
        )
        .unwrap();
    let half_width = 0.999f64.acos();
    let times: Vec<f64> = run.recorded_events.iter().map(|o| o.t).collect();
    assert_eq!(times.len(), 2, "{times:?}");
    assert!((times[0] + half_width).abs() < 1e-9 && (times[1] - half_width).abs() < 1e-9);
}

#[test]
fn observer_writes_a_fixed_output_grid_and_sees_events() {
    struct Recorder {
        samples: Vec<(f64, [f64; 2])>,
        events: Vec<EventOccurrence<2>>,
        steps: usize,
    }
    impl StepObserver<2> for Recorder {
        fn on_step(&mut self, step: &AcceptedStep<'_, 2>) -> ControlFlow<()> {
            self.steps += 1;
            for t in step.grid_times(0.0, 0.1) {
                self.samples.push((t, step.evaluate(t)));
            }
            ControlFlow::Continue(())
        }
        fn on_event(&mut self, occurrence: &EventOccurrence<2>) {
            self.events.push(*occurrence);
        }
    }
    let mut recorder = Recorder {
        samples: Vec::new(),
        events: Vec::new(),
        steps: 0,
    };
    let events = [Event::new(
        |_t, s: &[f64; 2]| s[0],
        CrossingDirection::Either,
        EventAction::Continue,
    )];
    let run = integrator(1e-10, 1e-12)
        .integrate_with(
            &mut oscillator,
            0.0,
            [1.0, 0.0],
            10.0,
            &events,
            Some(&mut recorder),
        )
        .unwrap();
    assert_eq!(run.stop_reason, StopReason::ReachedEnd);
    assert!(
        run.recorded_events.is_empty(),
        "Continue events are not stored"
    );
    assert_eq!(recorder.steps as u64, run.statistics.accepted_steps);
    assert_eq!(recorder.samples.len(), 100);
    let worst = recorder
        .samples
        .iter()
        .map(|(t, y)| max_abs_difference(y, &oscillator_exact(*t)))
        .fold(0.0, f64::max);
    assert!(worst < 1e-8, "{worst}");
    // cos t vanishes at π/2 + kπ: three times before t = 10.
    let expected: Vec<f64> = (0..3)
        .map(|k| std::f64::consts::FRAC_PI_2 + f64::from(k) * std::f64::consts::PI)
        .collect();
    assert_eq!(recorder.events.len(), 3);
    for (occurrence, t) in recorder.events.iter().zip(&expected) {
        assert!((occurrence.t - t).abs() < 1e-9);
    }
}

#[test]
fn observer_can_stop_the_integration() {
    let mut observer = |step: &AcceptedStep<'_, 2>| {
        if step.t_end > 3.0 {
            ControlFlow::Break(())
        } else {
            ControlFlow::Continue(())
        }
    };
    let mut integrator = integrator(1e-10, 1e-12);
    let run = integrator
        .integrate_with(
            &mut oscillator,
            0.0,
            [1.0, 0.0],
            10.0,
            &[],
            Some(&mut observer as &mut dyn StepObserver<2>),
        )
        .unwrap();
    assert_eq!(run.stop_reason, StopReason::Observer);
    assert!(run.t > 3.0 && run.t < 10.0);
    assert!(max_abs_difference(&run.y, &oscillator_exact(run.t)) < 1e-8);
    let dense = integrator.last_dense_output().unwrap();
    assert_eq!(dense.t_end(), run.t);
}

#[test]
fn a_singularity_ends_with_a_failure_reason_near_it() {
    // y' = y², y(0) = 1: y = 1/(1 − t) blows up at t = 1.
    let mut blow_up = |_t: f64, y: &[f64; 1]| [y[0] * y[0]];
    let run = integrator(1e-10, 1e-12)
        .integrate(&mut blow_up, 0.0, [1.0], 2.0)
        .unwrap();
    println!("blow-up: {:?} at t = {}", run.stop_reason, run.t);
    assert!(!run.stop_reason.is_success());
    assert!(matches!(
        run.stop_reason,
        StopReason::StepSizeUnderflow | StopReason::NonFiniteState | StopReason::MaxStepsReached
    ));
    // The numerical solution's pole sits within its accumulated error of t = 1.
    assert!((run.t - 1.0).abs() < 1e-6, "{}", run.t);
}

#[test]
fn step_budget_and_bad_inputs_are_reported() {
    let mut settings = Settings::new(Tolerance::uniform(1e-12, 1e-14));
    settings.max_steps = 5;
    let run = Dop853::new(settings)
        .unwrap()
        .integrate(&mut oscillator, 0.0, [1.0, 0.0], 100.0)
        .unwrap();
    assert_eq!(run.stop_reason, StopReason::MaxStepsReached);
    assert!(run.t > 0.0 && run.t < 100.0);

    let mut integrator = integrator(1e-10, 1e-12);
    assert!(matches!(
        integrator.integrate(&mut oscillator, 0.0, [f64::NAN, 0.0], 1.0),
        Err(IntegrationError::NonFiniteInitialState { component: 0, .. })
    ));
    assert!(matches!(
        integrator.integrate(&mut oscillator, 0.0, [1.0, 0.0], f64::INFINITY),
        Err(IntegrationError::NonFiniteTime { .. })
    ));
    let bad_event = [Event::new(
        |_t, s: &[f64; 2]| s[0],
        CrossingDirection::Either,
        EventAction::Stop,
    )
    .with_value_tolerance(-1.0)];
    assert!(matches!(
        integrator.integrate_with(&mut oscillator, 0.0, [1.0, 0.0], 1.0, &bad_event, None),
        Err(IntegrationError::EventTolerance { index: 0, .. })
    ));

    let mut not_a_number = |_t: f64, _y: &[f64; 2]| [f64::NAN, 0.0];
    let run = integrator
        .integrate(&mut not_a_number, 0.0, [1.0, 0.0], 1.0)
        .unwrap();
    assert_eq!(run.stop_reason, StopReason::NonFiniteState);
    assert_eq!(run.t, 0.0);

    let run = integrator
        .integrate(&mut oscillator, 1.0, [1.0, 0.0], 1.0)
        .unwrap();
    assert_eq!(run.stop_reason, StopReason::ReachedEnd);
    assert_eq!(run.statistics.function_evaluations, 0);
}

/// Dimorphos-sized ellipsoid in CR3BP length units (semi-axes 88.5, 87, 58 m over L = 1144 m).
const SEMI_AXES: [f64; 3] = [88.5 / 1144.0, 87.0 / 1144.0, 58.0 / 1144.0];
/// Uniform gravity along −z, dimensionless (about the surface gravity of Dimorphos).
const SURFACE_GRAVITY: f64 = 1.5;

fn ellipsoid_function(p: &[f64]) -> f64 {
    p.iter().zip(&SEMI_AXES).map(|(x, a)| (x / a).powi(2)).sum()
}

fn uniform_gravity(_t: f64, s: &[f64; 6]) -> [f64; 6] {
    [s[3], s[4], s[5], 0.0, 0.0, -SURFACE_GRAVITY]
}

/// v⁺ = (v − (n̂·v) n̂) − ε (n̂·v) n̂ with n̂ = ∇E/|∇E| at the impact point.
fn bounce(state: &[f64; 6], restitution: f64) -> [f64; 6] {
    let gradient: Vec<f64> = (0..3)
        .map(|i| 2.0 * state[i] / SEMI_AXES[i].powi(2))
        .collect();
    let length = gradient.iter().map(|g| g * g).sum::<f64>().sqrt();
    let normal: Vec<f64> = gradient.iter().map(|g| g / length).collect();
    let normal_speed: f64 = (0..3).map(|i| normal[i] * state[3 + i]).sum();
    let mut after = *state;
    for i in 0..3 {
        after[3 + i] = state[3 + i] - (1.0 + restitution) * normal_speed * normal[i];
    }
    after
}

/// Independent reference: the exact parabola from `state` at `t0`, scanned on
/// a fine grid for E − 1 falling through zero, then bisected to round-off.
fn exact_impact(t0: f64, state: &[f64; 6]) -> (f64, [f64; 6]) {
    let at = |t: f64| -> [f64; 6] {
        let dt = t - t0;
        let mut s = *state;
        for i in 0..3 {
            s[i] = state[i] + state[3 + i] * dt;
            s[3 + i] = state[3 + i];
        }
        s[2] -= 0.5 * SURFACE_GRAVITY * dt * dt;
        s[5] -= SURFACE_GRAVITY * dt;
        s
    };
    let g = |t: f64| ellipsoid_function(&at(t)[..3]) - 1.0;
    let grid = 1e-5;
    let mut lo = t0 + grid;
    assert!(g(lo) > 0.0, "reference starts inside the body");
    let mut hi = lo;
    while g(hi) > 0.0 {
        lo = hi;
        hi += grid;
        assert!(hi < t0 + 10.0, "no impact within 10 time units");
    }
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if g(mid) > 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    (hi, at(hi))
}

#[test]
fn bounces_on_an_ellipsoid_meet_the_contact_tolerance_and_the_exact_trajectory() {
    let restitution = 0.7;
    let surface = [Event::new(
        |_t, s: &[f64; 6]| ellipsoid_function(&s[..3]) - 1.0,
        CrossingDirection::Falling,
        EventAction::Stop,
    )
    .with_value_tolerance(1e-12)];
    // Falls near the top and hops four times before sliding off the curved surface.
    let start = [0.002, 0.001, 0.1, 0.005, 0.0, -0.05];
    let mut integrator = integrator(1e-12, 1e-14);
    let (mut t, mut state) = (0.0, start);
    let (mut t_reference, mut state_reference) = (0.0, start);
    let mut worst_time_error: f64 = 0.0;
    let mut worst_value: f64 = 0.0;
    for impact in 0..4 {
        let run = integrator
            .integrate_with(&mut uniform_gravity, t, state, t + 10.0, &surface, None)
            .unwrap();
        let StopReason::Event { value, .. } = run.stop_reason else {
            panic!("impact {impact}: {:?}", run.stop_reason)
        };
        let (t_exact, y_exact) = exact_impact(t_reference, &state_reference);
        worst_time_error = worst_time_error.max((run.t - t_exact).abs());
        worst_value = worst_value.max(value.abs());
        assert!(value.abs() <= 1e-12, "impact {impact}: |E − 1| = {value:e}");
        assert!(
            max_abs_difference(&run.y, &y_exact) < 1e-9,
            "impact {impact}"
        );
        (t, state) = (run.t, bounce(&run.y, restitution));
        (t_reference, state_reference) = (t_exact, bounce(&y_exact, restitution));
    }
    println!(
        "4 ellipsoid impacts: worst |E − 1| {worst_value:.2e}, worst time error against the exact parabola {worst_time_error:.2e}"
    );
    assert!(worst_time_error < 1e-10, "{worst_time_error}");
}
