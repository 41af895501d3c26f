//! Bracketing root finder (Brent's method) for event location.

/// The final bracket of a root search.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct RootBracket {
    /// Best estimate of the root: the end of the bracket with the smaller |g|.
    pub best: f64,
    /// Function value at `best`.
    pub best_value: f64,
    /// Other end of the bracket; `g` has the opposite sign there (or `best_value` is zero).
    pub other: f64,
    /// Function value at `other`.
    pub other_value: f64,
    /// Whether `|best_value|` met the value tolerance (otherwise the bracket
    /// collapsed to adjacent floating-point numbers first).
    pub value_tolerance_met: bool,
    /// Function evaluations used.
    pub evaluations: u64,
}

/// Safety cap on iterations; Brent's method needs far fewer (each iteration
/// at least halves the bracket every few steps, and a `f64` bracket
/// collapses after about 1100 halvings in the very worst case).
const MAX_ITERATIONS: u32 = 2000;

/// Finds a root of `g` in the bracket `[a, b]` with `g(a) = g_a` and
/// `g(b) = g_b` of opposite signs (or one of them zero), by Brent's method:
/// inverse quadratic interpolation or secant steps where they make progress,
/// bisection otherwise, so convergence is guaranteed and usually superlinear.
///
/// Stops as soon as `|g| ≤ value_tolerance` at the current best point or the
/// bracket has shrunk to a few units in the last place of the root (then no
/// smaller |g| can be resolved in `f64` time). The bracket may be given in
/// either order.
pub(super) fn brent<G: FnMut(f64) -> f64>(
    mut g: G,
    a: f64,
    g_a: f64,
    b: f64,
    g_b: f64,
    value_tolerance: f64,
) -> RootBracket {
    // Notation: `b` is the best point, `c` the other side of the bracket,
    // `a` the previous best point (for interpolation).
    let (mut a, mut fa) = (a, g_a);
    let (mut b, mut fb) = (b, g_b);
    let (mut c, mut fc) = (a, fa);
    let mut step = b - a;
    let mut previous_step = step;
    let mut evaluations = 0;

    for _ in 0..MAX_ITERATIONS {
        if (fb > 0.0 && fc > 0.0) || (fb < 0.0 && fc < 0.0) {
            // The root lies between a and b: make a the other side again.
            c = a;
            fc = fa;
            step = b - a;
            previous_step = step;
        }
        if fc.abs() < fb.abs() {
            a = b;
            b = c;
            c = a;
            fa = fb;
            fb = fc;
            fc = fa;
        }

        let position_tolerance = 2.0 * f64::EPSILON * b.abs() + f64::MIN_POSITIVE;
        let half_width = 0.5 * (c - b);
        let value_tolerance_met = fb.abs() <= value_tolerance;
        if value_tolerance_met || fb == 0.0 || half_width.abs() <= position_tolerance {
            return RootBracket {
                best: b,
                best_value: fb,
                other: c,
                other_value: fc,
                value_tolerance_met: value_tolerance_met || fb == 0.0,
                evaluations,
            };
        }

        let mut bisect = true;
        if previous_step.abs() >= position_tolerance && fa.abs() > fb.abs() {
            let s = fb / fa;
            let (mut p, mut q) = if a == c {
                // Secant through a and b.
                (2.0 * half_width * s, 1.0 - s)
            } else {
                // Inverse quadratic interpolation through a, b and c.
                let q = fa / fc;
                let r = fb / fc;
                (
                    s * (2.0 * half_width * q * (q - r) - (b - a) * (r - 1.0)),
                    (q - 1.0) * (r - 1.0) * (s - 1.0),
                )
            };
            if p > 0.0 {
                q = -q;
            } else {
                p = -p;
            }
            // Accept the interpolated point only if it falls well inside the
            // bracket and the steps keep shrinking fast enough.
            let limit_bracket = 3.0 * half_width * q - (position_tolerance * q).abs();
            let limit_progress = (previous_step * q).abs();
            if 2.0 * p < limit_bracket.min(limit_progress) {
                previous_step = step;
                step = p / q;
                bisect = false;
            }
        }
        if bisect {
            step = half_width;
            previous_step = step;
        }

        a = b;
        fa = fb;
        b += if step.abs() > position_tolerance {
            step
        } else {
            position_tolerance.copysign(half_width)
        };
        fb = g(b);
        evaluations += 1;
    }
    RootBracket {
        best: b,
        best_value: fb,
        other: c,
        other_value: fc,
        value_tolerance_met: fb.abs() <= value_tolerance,
        evaluations,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finds_the_cube_root_of_two_to_machine_precision() {
        let root = brent(|x| x * x * x - 2.0, 0.0, -2.0, 2.0, 6.0, 0.0);
        let exact = 2f64.cbrt();
        assert!(
            (root.best - exact).abs() <= 4.0 * f64::EPSILON * exact,
            "{root:?}"
        );
        assert!(root.evaluations < 20, "{root:?}");
    }

    #[test]
    fn stops_at_the_value_tolerance() {
        let mut calls = 0;
        let root = brent(
            |x: f64| {
                calls += 1;
                x.cos() - x
            },
            1.0,
            1f64.cos() - 1.0,
            0.0,
            1.0,
            1e-6,
        );
        assert!(root.value_tolerance_met);
        assert!(root.best_value.abs() <= 1e-6);
        // Reference: the Dottie number.
        assert!((root.best - 0.739_085_133_215_160_6).abs() < 1e-5);
        assert_eq!(calls, root.evaluations);
    }

    #[test]
    fn handles_a_function_flat_on_one_side() {
        // Derivative 0 at the root from the right: interpolation stalls, bisection carries it.
        let g = |x: f64| if x < 0.3 { x - 0.3 } else { (x - 0.3).powi(5) };
        let root = brent(g, -1.0, g(-1.0), 1.0, g(1.0), 0.0);
        // Every point with |g| < tiny is acceptable; the bracket must contain 0.3.
        let (lo, hi) = if root.best < root.other {
            (root.best, root.other)
        } else {
            (root.other, root.best)
        };
        assert!(lo <= 0.3 + 1e-15 && hi >= 0.3 - 1e-15 || root.best_value == 0.0);
        assert!(root.evaluations < 200, "{root:?}");
    }

    #[test]
    fn bracket_sides_keep_opposite_signs() {
        let g = |x: f64| (x - 1.0 / 3.0).powi(3) * 1e6;
        let root = brent(g, 0.0, g(0.0), 1.0, g(1.0), 0.0);
        assert!(root.best_value == 0.0 || root.best_value * root.other_value < 0.0);
        assert!((root.best - 1.0 / 3.0).abs() < 1e-5, "{root:?}");
    }
}
