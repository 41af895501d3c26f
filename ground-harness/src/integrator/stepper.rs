//! One DOP853 step: the twelve stages, the combined 5th/3rd-order error
//! norm, the three extra stages of the dense output, and the initial step
//! heuristic. No step-size control here; see `dop853.rs`.

use super::dense_output::DenseOutput;
use super::settings::Tolerance;
use super::system::OdeSystem;
use super::tableau::{
    DENSE, ERROR_FIFTH_ORDER, ERROR_THIRD_ORDER, NODES, SOLUTION, STAGE_1, STAGE_2, STAGE_3,
    STAGE_4, STAGE_5, STAGE_6, STAGE_7, STAGE_8, STAGE_9, STAGE_10, STAGE_11, STAGE_13, STAGE_14,
    STAGE_15, StageCombination,
};

/// Stage derivatives of one step, indexed as in `tableau` (0–15).
pub(super) type Stages<const N: usize> = [[f64; N]; 16];

/// Function evaluations of the twelve-stage step (stage 0 is reused from the previous step).
pub(super) const STEP_EVALUATIONS: u64 = 11;
/// Function evaluations of the dense output (stages 13–15).
pub(super) const DENSE_EVALUATIONS: u64 = 3;

/// `Σⱼ wⱼ k[sⱼ]` for one sparse row of the tableau.
#[inline(always)]
fn weighted_sum<const N: usize, const M: usize>(
    combination: &StageCombination<M>,
    stages: &Stages<N>,
) -> [f64; N] {
    let mut sum = [0.0; N];
    for (&stage, &weight) in combination.stages.iter().zip(&combination.weights) {
        for (s, k) in sum.iter_mut().zip(&stages[stage]) {
            *s += weight * k;
        }
    }
    sum
}

/// `y + h Σⱼ wⱼ k[sⱼ]`: the argument of a stage (or the new solution).
#[inline(always)]
fn stage_state<const N: usize, const M: usize>(
    y: &[f64; N],
    h: f64,
    combination: &StageCombination<M>,
    stages: &Stages<N>,
) -> [f64; N] {
    let mut state = weighted_sum(combination, stages);
    for (x, y0) in state.iter_mut().zip(y) {
        *x = y0 + h * *x;
    }
    state
}

/// Evaluates stages 1–11 of a step of size `h` from `(t, y)`, with
/// `stages[0] = f(t, y)` already set, and returns the 8th-order solution at
/// `t + h`. Uses [`STEP_EVALUATIONS`] function evaluations.
pub(super) fn advance<S: OdeSystem<N>, const N: usize>(
    system: &mut S,
    t: f64,
    y: &[f64; N],
    h: f64,
    stages: &mut Stages<N>,
) -> [f64; N] {
    macro_rules! stage {
        ($index:literal, $row:expr) => {
            let state = stage_state(y, h, &$row, stages);
            stages[$index] = system.derivative(t + NODES[$index] * h, &state);
        };
    }
    stage!(1, STAGE_1);
    stage!(2, STAGE_2);
    stage!(3, STAGE_3);
    stage!(4, STAGE_4);
    stage!(5, STAGE_5);
    stage!(6, STAGE_6);
    stage!(7, STAGE_7);
    stage!(8, STAGE_8);
    stage!(9, STAGE_9);
    stage!(10, STAGE_10);
    // Stage 11 sits at c = 1; evaluate it at exactly t + h.
    let state = stage_state(y, h, &STAGE_11, stages);
    stages[11] = system.derivative(t + h, &state);
    stage_state(y, h, &SOLUTION, stages)
}

/// The error norm of `dop853` for a step from `y` to `y_new` of size `h`:
/// `|h| ‖e₅‖² / sqrt(N (‖e₅‖² + 0.01 ‖e₃‖²))` with both estimates scaled
/// component-wise by `atolᵢ + rtolᵢ max(|yᵢ|, |y_newᵢ|)`. The step is
/// acceptable when this is at most 1. The combination behaves like the
/// 8th-order error when the two estimates agree and stays reliable when the
/// 5th-order one is accidentally small.
pub(super) fn error_norm<const N: usize>(
    y: &[f64; N],
    y_new: &[f64; N],
    h: f64,
    stages: &Stages<N>,
    tolerance: &Tolerance<N>,
) -> f64 {
    let e5 = weighted_sum(&ERROR_FIFTH_ORDER, stages);
    let e3 = weighted_sum(&ERROR_THIRD_ORDER, stages);
    let mut sum5 = 0.0;
    let mut sum3 = 0.0;
    for i in 0..N {
        let scale = tolerance.absolute[i] + tolerance.relative[i] * y[i].abs().max(y_new[i].abs());
        sum5 += (e5[i] / scale).powi(2);
        sum3 += (e3[i] / scale).powi(2);
    }
    let mut denominator = sum5 + 0.01 * sum3;
    if denominator <= 0.0 {
        denominator = 1.0;
    }
    h.abs() * sum5 * (1.0 / (N as f64 * denominator)).sqrt()
}

/// Builds the 7th-order dense output of an accepted step from `(t, y)` to
/// `y_new` of size `h`. Needs stages 0–12 (`stages[12] = f(t + h, y_new)`)
/// and evaluates stages 13–15 ([`DENSE_EVALUATIONS`] function evaluations).
pub(super) fn dense_output<S: OdeSystem<N>, const N: usize>(
    system: &mut S,
    t: f64,
    y: &[f64; N],
    y_new: &[f64; N],
    h: f64,
    stages: &mut Stages<N>,
) -> DenseOutput<N> {
    let state = stage_state(y, h, &STAGE_13, stages);
    stages[13] = system.derivative(t + NODES[13] * h, &state);
    let state = stage_state(y, h, &STAGE_14, stages);
    stages[14] = system.derivative(t + NODES[14] * h, &state);
    let state = stage_state(y, h, &STAGE_15, stages);
    stages[15] = system.derivative(t + NODES[15] * h, &state);

    let mut r = [[0.0; N]; 8];
    for i in 0..N {
        let difference = y_new[i] - y[i];
        let start_slope_defect = h * stages[0][i] - difference;
        r[0][i] = y[i];
        r[1][i] = difference;
        r[2][i] = start_slope_defect;
        r[3][i] = difference - h * stages[12][i] - start_slope_defect;
    }
    for (target, combination) in r[4..].iter_mut().zip(&DENSE) {
        let sum = weighted_sum(combination, stages);
        for (x, s) in target.iter_mut().zip(&sum) {
            *x = h * s;
        }
    }
    DenseOutput::new(t, h, r)
}

/// Hairer's starting step (Solving ODEs I, §II.4): the smaller of a step
/// from the ratio of state to derivative and one from an estimate of the
/// second derivative, for a method of order 8. Returns a signed step in the
/// direction `direction` (±1), at most `max_step` in magnitude. Uses one
/// function evaluation.
pub(super) fn initial_step_size<S: OdeSystem<N>, const N: usize>(
    system: &mut S,
    t0: f64,
    y0: &[f64; N],
    f0: &[f64; N],
    direction: f64,
    tolerance: &Tolerance<N>,
    max_step: f64,
) -> f64 {
    let scale: [f64; N] =
        std::array::from_fn(|i| tolerance.absolute[i] + tolerance.relative[i] * y0[i].abs());
    let rms = |v: &dyn Fn(usize) -> f64| -> f64 {
        ((0..N).map(|i| (v(i) / scale[i]).powi(2)).sum::<f64>() / N as f64).sqrt()
    };
    let derivative_norm = rms(&|i| f0[i]);
    let state_norm = rms(&|i| y0[i]);
    let mut h = if derivative_norm <= 1e-5 || state_norm <= 1e-5 {
        1e-6
    } else {
        0.01 * state_norm / derivative_norm
    };
    h = h.min(max_step);

    let y1: [f64; N] = std::array::from_fn(|i| y0[i] + direction * h * f0[i]);
    let f1 = system.derivative(t0 + direction * h, &y1);
    let second_derivative_norm = rms(&|i| f1[i] - f0[i]) / h;
    let largest = second_derivative_norm.max(derivative_norm);
    let h1 = if largest <= 1e-15 {
        (h * 1e-3).max(1e-6)
    } else {
        (0.01 / largest).powf(1.0 / 8.0)
    };
    direction * (100.0 * h).min(h1).min(max_step)
}
