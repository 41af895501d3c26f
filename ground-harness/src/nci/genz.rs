//! Genz's test-function families (Genz 1984) on [0, 1]^d, used to measure
//! interpolation accuracy: oscillatory, product peak, Gaussian (corner-free)
//! and continuous (kink at w).

/// A Genz family.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum GenzFamily {
    /// cos(2π w₁ + Σ c_i x_i).
    Oscillatory,
    /// Π (c_i⁻² + (x_i − w_i)²)⁻¹.
    ProductPeak,
    /// exp(−Σ c_i² (x_i − w_i)²).
    Gaussian,
    /// exp(−Σ c_i |x_i − w_i|).
    Continuous,
}

impl GenzFamily {
    /// All four families.
    pub const ALL: [GenzFamily; 4] = [
        GenzFamily::Oscillatory,
        GenzFamily::ProductPeak,
        GenzFamily::Gaussian,
        GenzFamily::Continuous,
    ];

    /// f(x) with shape `c` and shift `w` (x, c, w of the same length).
    pub fn evaluate(self, x: &[f64], c: &[f64], w: &[f64]) -> f64 {
        let terms = x.iter().zip(c).zip(w);
        match self {
            GenzFamily::Oscillatory => {
                let phase: f64 = x.iter().zip(c).map(|(x, c)| c * x).sum();
                (2.0 * std::f64::consts::PI * w[0] + phase).cos()
            }
            GenzFamily::ProductPeak => terms
                .map(|((x, c), w)| 1.0 / (c.powi(-2) + (x - w).powi(2)))
                .product(),
            GenzFamily::Gaussian => (-terms
                .map(|((x, c), w)| c * c * (x - w).powi(2))
                .sum::<f64>())
            .exp(),
            GenzFamily::Continuous => {
                (-terms.map(|((x, c), w)| c * (x - w).abs()).sum::<f64>()).exp()
            }
        }
    }
}
