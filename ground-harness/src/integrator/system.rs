//! The right-hand side of a first-order system `dy/dt = f(t, y)`.

/// A first-order ODE system `dy/dt = f(t, y)` of fixed dimension `N`.
///
/// The state is a plain `[f64; N]` (for the CR3BP: position then velocity,
/// dimensionless). `derivative` takes `&mut self` so a system may keep
/// counters or caches; closures `FnMut(f64, &[f64; N]) -> [f64; N]`
/// implement it directly.
pub trait OdeSystem<const N: usize> {
    /// The time derivative `f(t, y)` of the state `y` at time `t`.
    fn derivative(&mut self, t: f64, y: &[f64; N]) -> [f64; N];
}

impl<F, const N: usize> OdeSystem<N> for F
where
    F: FnMut(f64, &[f64; N]) -> [f64; N],
{
    fn derivative(&mut self, t: f64, y: &[f64; N]) -> [f64; N] {
        self(t, y)
    }
}
