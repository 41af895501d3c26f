//! Order of the method and of its dense output, and accuracy of the adaptive
//! integrator against closed-form solutions.

use super::reference::{
    KeplerOrbit, max_abs_difference, norm, observed_orders, oscillator, oscillator_exact,
};
use crate::integrator::{
    DenseOutput, Dop853, Settings, StepObserver, StopReason, Tolerance, integrate_fixed_steps,
};

/// Errors below this are dominated by round-off and say nothing about the order.
const ROUND_OFF_FLOOR: f64 = 1e-13;

fn scientific(values: &[f64]) -> String {
    let parts: Vec<String> = values.iter().map(|v| format!("{v:.3e}")).collect();
    format!("[{}]", parts.join(", "))
}

fn orders_above_floor(resolutions: &[f64], errors: &[f64]) -> Vec<f64> {
    observed_orders(resolutions, errors, ROUND_OFF_FLOOR)
}

fn as_f64(counts: &[usize]) -> Vec<f64> {
    counts.iter().map(|&n| n as f64).collect()
}

#[test]
fn fixed_step_global_error_is_eighth_order_on_the_oscillator() {
    let t_end = 10.0;
    let step_counts = [10, 20, 40, 80];
    let errors: Vec<f64> = step_counts
        .iter()
        .map(|&n| {
            let y = integrate_fixed_steps(&mut oscillator, 0.0, [1.0, 0.0], t_end, n, |_| {});
            max_abs_difference(&y, &oscillator_exact(t_end))
        })
        .collect();
    let orders = orders_above_floor(&as_f64(&step_counts), &errors);
    println!(
        "oscillator, steps {step_counts:?}: errors {}, observed orders {orders:.2?}",
        scientific(&errors)
    );
    assert!(
        orders.len() >= 2,
        "too few errors above round-off: {errors:?}"
    );
    assert!(orders.iter().all(|&p| p > 7.0), "orders {orders:?}");
}

#[test]
fn fixed_step_global_error_is_eighth_order_on_a_kepler_orbit() {
    // Eccentricity 0.1: the asymptotic regime is reached before round-off.
    // (At e = 0.5 the pericentre passage keeps fixed steps pre-asymptotic
    // until the error meets round-off near 1e-13; the adaptive sweep in
    // `work_precision` covers that orbit.)
    let orbit = KeplerOrbit { eccentricity: 0.1 };
    let step_counts = [20, 28, 40, 57, 80];
    let errors: Vec<f64> = step_counts
        .iter()
        .map(|&n| {
            let y = integrate_fixed_steps(
                &mut KeplerOrbit::derivative,
                0.0,
                orbit.initial_state(),
                KeplerOrbit::PERIOD,
                n,
                |_| {},
            );
            max_abs_difference(&y, &orbit.state(KeplerOrbit::PERIOD))
        })
        .collect();
    let orders = orders_above_floor(&as_f64(&step_counts), &errors);
    println!(
        "Kepler e = 0.1, one period, steps {step_counts:?}: errors {}, observed orders {orders:.2?}",
        scientific(&errors)
    );
    assert!(
        orders.len() >= 2,
        "too few errors above round-off: {errors:?}"
    );
    assert!(orders.iter().all(|&p| p > 7.0), "orders {orders:?}");
}

#[test]
fn dense_output_local_error_is_of_interpolant_order_seven() {
    // One step of size h from the exact state: the interpolant's error inside
    // the step is O(h⁸) (order 7), the step's own end error O(h⁹).
    let orbit = KeplerOrbit { eccentricity: 0.1 };
    let t0 = 1.0;
    let y0 = orbit.state(t0);
    let step_sizes = [0.8, 0.4, 0.2, 0.1];
    let fractions = [0.25, 0.5, 0.75];
    let mut dense_errors = Vec::new();
    let mut end_errors = Vec::new();
    for &h in &step_sizes {
        let mut dense: Option<DenseOutput<4>> = None;
        let y1 = integrate_fixed_steps(&mut KeplerOrbit::derivative, t0, y0, t0 + h, 1, |d| {
            dense = Some(*d);
        });
        let dense = dense.unwrap();
        let worst = fractions
            .iter()
            .map(|&s| {
                let t = t0 + s * h;
                max_abs_difference(&dense.evaluate(t), &orbit.state(t))
            })
            .fold(0.0, f64::max);
        dense_errors.push(worst);
        end_errors.push(max_abs_difference(&y1, &orbit.state(t0 + h)));
        // The interpolant reproduces the step's ends.
        assert_eq!(dense.evaluate(t0), y0);
        assert!(max_abs_difference(&dense.evaluate(t0 + h), &y1) < 1e-15);
    }
    let inverse_steps: Vec<f64> = step_sizes.iter().map(|h| 1.0 / h).collect();
    let dense_orders = orders_above_floor(&inverse_steps, &dense_errors);
    let end_orders = orders_above_floor(&inverse_steps, &end_errors);
    println!(
        "Kepler e = 0.1, single step, h {step_sizes:?}: dense local errors {} (orders {dense_orders:.2?}; \
         interpolant order = local order − 1); end local errors {} (orders {end_orders:.2?})",
        scientific(&dense_errors),
        scientific(&end_errors)
    );
    assert!(dense_orders.len() >= 2);
    // Local error of an order-7 interpolant: slope ≈ 8.
    assert!(dense_orders.iter().all(|&p| p > 7.5), "{dense_orders:?}");
}

#[test]
fn dense_output_error_is_within_a_small_factor_of_the_step_error() {
    // Fixed steps over one Kepler period: the interpolated mid-step states
    // are as accurate as the computed step states (both O(h⁸) globally).
    let orbit = KeplerOrbit { eccentricity: 0.5 };
    for steps in [100, 200] {
        let mut mid_step_error: f64 = 0.0;
        let mut step_end_error: f64 = 0.0;
        integrate_fixed_steps(
            &mut KeplerOrbit::derivative,
            0.0,
            orbit.initial_state(),
            KeplerOrbit::PERIOD,
            steps,
            |dense| {
                let t_mid = dense.t_start() + 0.5 * dense.step_size();
                mid_step_error = mid_step_error.max(max_abs_difference(
                    &dense.evaluate(t_mid),
                    &orbit.state(t_mid),
                ));
                let t_end = dense.t_end();
                step_end_error = step_end_error.max(max_abs_difference(
                    &dense.evaluate(t_end),
                    &orbit.state(t_end),
                ));
            },
        );
        let ratio = mid_step_error / step_end_error;
        println!(
            "{steps} steps: max mid-step error {mid_step_error:.3e}, max step-end error {step_end_error:.3e}, ratio {ratio:.2}"
        );
        assert!(
            ratio < 5.0,
            "dense output much worse than the steps: ratio {ratio}"
        );
    }
}

#[test]
fn adaptive_kepler_orbit_matches_keplers_equation() {
    // Compare with the analytic solution at grid times over three periods,
    // through the dense output, and check the energy.
    let orbit = KeplerOrbit { eccentricity: 0.5 };
    let mut integrator = Dop853::new(Settings::new(Tolerance::uniform(1e-12, 1e-14))).unwrap();
    let interval = 0.7;
    let mut samples = 0;
    let mut worst_error: f64 = 0.0;
    let mut worst_energy_drift: f64 = 0.0;
    let mut observer = |step: &crate::integrator::AcceptedStep<'_, 4>| {
        for t in step.grid_times(0.0, interval) {
            let y = step.evaluate(t);
            worst_error = worst_error.max(max_abs_difference(&y, &orbit.state(t)));
            worst_energy_drift = worst_energy_drift.max((KeplerOrbit::energy(&y) + 0.5).abs());
            samples += 1;
        }
        std::ops::ControlFlow::Continue(())
    };
    let t_end = 3.0 * KeplerOrbit::PERIOD;
    let run = integrator
        .integrate_with(
            &mut KeplerOrbit::derivative,
            0.0,
            orbit.initial_state(),
            t_end,
            &[],
            Some(&mut observer as &mut dyn StepObserver<4>),
        )
        .unwrap();
    let end_error = max_abs_difference(&run.y, &orbit.state(t_end));
    println!(
        "Kepler e = 0.5, 3 periods, rtol 1e-12: {samples} grid samples, worst error {worst_error:.3e}, \
         end error {end_error:.3e}, energy drift {worst_energy_drift:.3e}, {:?}",
        run.statistics
    );
    assert_eq!(run.stop_reason, StopReason::ReachedEnd);
    assert_eq!(run.t, t_end);
    assert_eq!(samples, (t_end / interval).floor() as usize);
    assert!(worst_error < 1e-9, "{worst_error}");
    assert!(end_error < 1e-9, "{end_error}");
    assert!(worst_energy_drift < 1e-10, "{worst_energy_drift}");
}

#[test]
fn forward_then_backward_returns_to_the_start() {
    let orbit = KeplerOrbit { eccentricity: 0.5 };
    let y0 = orbit.initial_state();
    let t_end = 5.0 * KeplerOrbit::PERIOD;
    let mut integrator = Dop853::new(Settings::new(Tolerance::uniform(1e-13, 1e-15))).unwrap();
    let forward = integrator
        .integrate(&mut KeplerOrbit::derivative, 0.0, y0, t_end)
        .unwrap();
    let backward = integrator
        .integrate(&mut KeplerOrbit::derivative, t_end, forward.y, 0.0)
        .unwrap();
    let relative_error = max_abs_difference(&backward.y, &y0) / norm(&y0);
    let forward_error = max_abs_difference(&forward.y, &orbit.state(t_end)) / norm(&y0);
    println!(
        "Kepler e = 0.5, 5 periods forward and back at rtol 1e-13: return error {relative_error:.3e} (relative), \
         forward error {forward_error:.3e}; {} + {} steps",
        forward.statistics.accepted_steps, backward.statistics.accepted_steps
    );
    assert_eq!(forward.stop_reason, StopReason::ReachedEnd);
    assert_eq!(backward.stop_reason, StopReason::ReachedEnd);
    assert_eq!(backward.t, 0.0);
    assert!(relative_error < 1e-9, "{relative_error}");
}

#[test]
fn backward_integration_matches_the_analytic_solution() {
    let orbit = KeplerOrbit { eccentricity: 0.5 };
    let t0 = 2.0;
    let t_end = -4.5;
    let mut integrator = Dop853::new(Settings::new(Tolerance::uniform(1e-12, 1e-14))).unwrap();
    let run = integrator
        .integrate(&mut KeplerOrbit::derivative, t0, orbit.state(t0), t_end)
        .unwrap();
    let error = max_abs_difference(&run.y, &orbit.state(t_end));
    assert_eq!(run.t, t_end);
    assert!(error < 1e-9, "{error}");
}

#[test]
fn restarting_without_a_state_change_continues_the_same_solution() {
    // Two halves with the proposed next step passed on agree with one run
    // to within the tolerance.
    let orbit = KeplerOrbit { eccentricity: 0.5 };
    let settings = Settings::new(Tolerance::uniform(1e-12, 1e-14));
    let mut integrator = Dop853::new(settings).unwrap();
    let first = integrator
        .integrate(
            &mut KeplerOrbit::derivative,
            0.0,
            orbit.initial_state(),
            4.0,
        )
        .unwrap();
    let mut continued = settings;
    continued.initial_step_size = Some(first.next_step_size);
    let mut integrator = Dop853::new(continued).unwrap();
    let second = integrator
        .integrate(&mut KeplerOrbit::derivative, first.t, first.y, 8.0)
        .unwrap();
    let error = max_abs_difference(&second.y, &orbit.state(8.0));
    assert!(error < 1e-9, "{error}");
}
