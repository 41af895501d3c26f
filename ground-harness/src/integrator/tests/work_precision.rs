//! Work-precision table of the adaptive integrator (printed; run by name).

use std::time::Instant;

use super::reference::{KeplerOrbit, max_abs_difference};
use crate::integrator::{
    CrossingDirection, Dop853, Event, EventAction, Settings, StopReason, Tolerance,
};

/// Kepler orbit, e = 0.5, ten periods, tolerance sweep; error against
/// Kepler's equation (exact to round-off), work in steps and evaluations.
/// Run with
/// `cargo test --release -p ground-harness --lib integrator::tests::work_precision -- --ignored --nocapture`.
#[test]
#[ignore = "prints the work-precision table; timing needs a release build"]
fn kepler_work_precision_table() {
    let orbit = KeplerOrbit { eccentricity: 0.5 };
    let t_end = 10.0 * KeplerOrbit::PERIOD;
    let exact = orbit.state(t_end);
    let repetitions = 200;

    println!(
        "| rtol | atol | accepted | rejected | f evals | f evals (dense) | end error | error/rtol | µs per run |"
    );
    println!("|---|---|---|---|---|---|---|---|---|");
    let mut previous_error = f64::INFINITY;
    for exponent in 6..=13 {
        let rtol = 10f64.powi(-exponent);
        let atol = rtol * 1e-2;
        let mut integrator = Dop853::new(Settings::new(Tolerance::uniform(rtol, atol))).unwrap();
        let start = Instant::now();
        let mut run = None;
        for _ in 0..repetitions {
            run = Some(
                integrator
                    .integrate(
                        &mut KeplerOrbit::derivative,
                        0.0,
                        orbit.initial_state(),
                        t_end,
                    )
                    .unwrap(),
            );
        }
        let micros = start.elapsed().as_secs_f64() * 1e6 / f64::from(repetitions);
        let run = run.unwrap();
        assert_eq!(run.stop_reason, StopReason::ReachedEnd);
        let error = max_abs_difference(&run.y, &exact);

        // Same run with an event function, which builds the dense output every step.
        let never = [Event::new(
            |_t, s: &[f64; 4]| s[0] + 10.0,
            CrossingDirection::Either,
            EventAction::Stop,
        )];
        let with_dense = integrator
            .integrate_with(
                &mut KeplerOrbit::derivative,
                0.0,
                orbit.initial_state(),
                t_end,
                &never,
                None,
            )
            .unwrap();
        println!(
            "| {rtol:.0e} | {atol:.0e} | {} | {} | {} | {} | {error:.2e} | {:.1} | {micros:.1} |",
            run.statistics.accepted_steps,
            run.statistics.rejected_steps,
            run.statistics.function_evaluations,
            with_dense.statistics.function_evaluations,
            error / rtol,
        );
        // Tolerance proportionality: tighter tolerances give smaller errors
        // until round-off takes over.
        if error > 1e-11 {
            assert!(error < previous_error, "error grew at rtol {rtol}");
        }
        previous_error = error;
    }
}
