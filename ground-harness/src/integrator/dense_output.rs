//! The 7th-order continuous extension of one DOP853 step.

/// The solution over one accepted step as a polynomial in time.
///
/// With `s = (t − t_start)/h` and `s̄ = 1 − s` the polynomial is `dop853`'s
///
/// ```text
/// y(t) = r₀ + s(r₁ + s̄(r₂ + s(r₃ + s̄(r₄ + s(r₅ + s̄(r₆ + s r₇))))))
/// ```
///
/// which equals the step's initial and final states exactly at its ends and
/// is of order 7 inside (local error O(h⁸), the same order as the global
/// error of the 8th-order method). The step may run backwards in time
/// (`h < 0`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DenseOutput<const N: usize> {
    t_start: f64,
    step_size: f64,
    coefficients: [[f64; N]; 8],
}

impl<const N: usize> DenseOutput<N> {
    /// Builds the interpolant from its start time, signed step size and the
    /// eight coefficient vectors `r₀ … r₇`.
    pub(super) fn new(t_start: f64, step_size: f64, coefficients: [[f64; N]; 8]) -> Self {
        Self {
            t_start,
            step_size,
            coefficients,
        }
    }

    /// Time at the start of the step.
    pub fn t_start(&self) -> f64 {
        self.t_start
    }

    /// Time at the end of the step (`t_start + step_size`).
    pub fn t_end(&self) -> f64 {
        self.t_start + self.step_size
    }

    /// Signed step size: negative when integrating backwards.
    pub fn step_size(&self) -> f64 {
        self.step_size
    }

    /// Whether `t` lies in the closed step interval (in either direction).
    pub fn contains(&self, t: f64) -> bool {
        let s = (t - self.t_start) / self.step_size;
        (0.0..=1.0).contains(&s)
    }

    /// The interpolated state at time `t`.
    ///
    /// Accurate (order 7) for `t` inside the step. Outside the step this is
    /// a polynomial extrapolation whose error grows quickly; callers that
    /// need the solution elsewhere should integrate to it.
    pub fn evaluate(&self, t: f64) -> [f64; N] {
        let s = (t - self.t_start) / self.step_size;
        let s1 = 1.0 - s;
        let [r0, r1, r2, r3, r4, r5, r6, r7] = &self.coefficients;
        let mut y = [0.0; N];
        for (i, yi) in y.iter_mut().enumerate() {
            let inner = r4[i] + s * (r5[i] + s1 * (r6[i] + s * r7[i]));
            *yi = r0[i] + s * (r1[i] + s1 * (r2[i] + s * (r3[i] + s1 * inner)));
        }
        y
    }
}
