//! Sampling the surface-normal tilt of a resting ellipsoidal boulder, as
//! seen by a lander falling vertically onto it.
//!
//! The boulder has semi-axes `1, b/a, c/a` (lengths in units of a) with the
//! shortest axis c vertical; its upper half is the height field
//! `z = c·√(1 − x² − y²/b²)`. The chance that a vertically falling lander
//! hits a patch of area dA is proportional to its area projected on the
//! horizontal, `dA·cos θ = dx dy` (θ the tilt of the patch's normal from
//! the vertical). Weighting a uniform-on-the-surface sample by `cos θ` is
//! therefore the same as sampling **uniformly in the horizontal projection**,
//! the ellipse `x² + y²/b² ≤ 1`, which is what [`projected_tilts`] does:
//! every sample then has weight 1, no rejection and no weights are needed,
//! and the estimators see an equally weighted sample. Uniform points in the
//! ellipse are `(s cos φ, b s sin φ)` with `s = √u`, `u, φ/2π ~ U(0, 1)`
//! (a uniform point of the unit disc under the linear map `y → b·y`).
//!
//! [`surface_tilts_with_weights`] is the literal construction, kept as an
//! independent check: points uniform in area on the upper half-surface
//! (uniform directions on the unit hemisphere mapped to the ellipsoid,
//! accepted with probability proportional to the area element) carrying
//! the weight `cos θ`.
//!
//! The tilt at a point comes from the ellipsoid's gradient
//! `∇E/2 = (x, y/b², z/c²)`: `θ = atan2(√(g_x² + g_y²), g_z)` ∈ [0, π/2).

use std::f64::consts::TAU;

use rand::Rng;

use super::BoulderShape;

/// A uniform draw in the open interval (0, 1): 53 random bits, offset by
/// half a unit in the last place, so neither end point occurs (the Beta
/// likelihood needs ln x and ln(1 − x) finite).
pub(super) fn open_unit(rng: &mut impl Rng) -> f64 {
    ((rng.next_u64() >> 11) as f64 + 0.5) * (1.0 / (1_u64 << 53) as f64)
}

/// Tilt from vertical, rad, of the normal with half-gradient `g`.
fn tilt_rad(g: [f64; 3]) -> f64 {
    g[0].hypot(g[1]).atan2(g[2])
}

/// `count` tilts (rad) of the boulder's normal at points uniform in the
/// horizontal projection of its upper half, i.e. the tilt a vertically
/// falling lander meets (equal weights).
pub fn projected_tilts(shape: &BoulderShape, count: usize, rng: &mut impl Rng) -> Vec<f64> {
    let (b, c) = (shape.b_over_a, shape.c_over_a);
    (0..count)
        .map(|_| {
            let rho_squared = open_unit(rng);
            let azimuth = TAU * open_unit(rng);
            let rho = rho_squared.sqrt();
            let (sin, cos) = azimuth.sin_cos();
            // (p, q) = (x, y/b) is uniform in the unit disc.
            let (p, q) = (rho * cos, rho * sin);
            let height_over_c = (1.0 - rho_squared).sqrt();
            tilt_rad([p, q / b, height_over_c / c])
        })
        .collect()
}

/// About `count` tilts (rad) at points uniform in area on the boulder's
/// upper half-surface, each with its weight `cos θ` (its projected-area
/// share). Returns `(tilts, weights)`; rejection makes the number of
/// accepted points random, `count` is the number of proposals.
pub fn surface_tilts_with_weights(
    shape: &BoulderShape,
    count: usize,
    rng: &mut impl Rng,
) -> (Vec<f64>, Vec<f64>) {
    let (b, c) = (shape.b_over_a, shape.c_over_a);
    // On the unit sphere |(u_x, u_y/b, u_z/c)| ≤ 1/min(1, b, c) = 1/c.
    let max_area_factor = 1.0 / c;
    let mut tilts = Vec::with_capacity(count);
    let mut weights = Vec::with_capacity(count);
    for _ in 0..count {
        // Uniform direction on the upper unit hemisphere (Archimedes:
        // u_z uniform).
        let uz = open_unit(rng);
        let azimuth = TAU * open_unit(rng);
        let horizontal = (1.0 - uz * uz).sqrt();
        let (sin, cos) = azimuth.sin_cos();
        let (ux, uy) = (horizontal * cos, horizontal * sin);
        // The map u → (u_x, b u_y, c u_z) scales area by
        // b c |(u_x, u_y/b, u_z/c)|; the half-gradient at the image point
        // is (u_x, u_y/b, u_z/c) too.
        let g = [ux, uy / b, uz / c];
        let area_factor = (g[0] * g[0] + g[1] * g[1] + g[2] * g[2]).sqrt();
        if open_unit(rng) * max_area_factor < area_factor {
            tilts.push(tilt_rad(g));
            weights.push(g[2] / area_factor);
        }
    }
    (tilts, weights)
}
