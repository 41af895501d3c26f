//! DOP853 with constant steps and no error control, for convergence studies
//! (measuring the order of the method and of its dense output) and tests.

use super::dense_output::DenseOutput;
use super::stepper::{Stages, advance, dense_output};
use super::system::OdeSystem;

/// Integrates `system` from `(t0, y0)` to `t_end` in `steps` equal steps of
/// the 8th-order method (no error control), calling `on_step` with the dense
/// output of every step. Returns the state at `t_end` (the initial state if
/// `steps` is 0). Costs 15 function evaluations per step.
pub fn integrate_fixed_steps<S: OdeSystem<N>, const N: usize>(
    system: &mut S,
    t0: f64,
    y0: [f64; N],
    t_end: f64,
    steps: usize,
    mut on_step: impl FnMut(&DenseOutput<N>),
) -> [f64; N] {
    if steps == 0 {
        return y0;
    }
    let h = (t_end - t0) / steps as f64;
    let mut stages: Stages<N> = [[0.0; N]; 16];
    let mut y = y0;
    stages[0] = system.derivative(t0, &y);
    for step in 0..steps {
        let t = t0 + step as f64 * h;
        let y_new = advance(system, t, &y, h, &mut stages);
        stages[12] = system.derivative(t + h, &y_new);
        let dense = dense_output(system, t, &y, &y_new, h, &mut stages);
        on_step(&dense);
        stages[0] = stages[12];
        y = y_new;
    }
    y
}
