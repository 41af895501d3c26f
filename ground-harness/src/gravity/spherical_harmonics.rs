//! Spherical-harmonic gravity field from unnormalised Stokes coefficients,
//! evaluated with the singularity-free V/W recursion of Cunningham (1970) in
//! the form of Montenbruck & Gill, *Satellite Orbits* (2000), §3.2.
//!
//! Convention (geodesy, no Condon–Shortley phase), unit GM:
//!
//! ```text
//! U = (1/r) Σ_n Σ_m (R/r)^n P_nm(sin δ) [C_nm cos mλ + S_nm sin mλ]
//! ```
//!
//! with δ the latitude, λ the longitude in the body frame, `P_nm` the
//! unnormalised associated Legendre functions without the (−1)^m factor
//! (e.g. `P_22(s) = 3(1 − s²)`), `C_00 = 1`. The recursion works on Cartesian
//! coordinates only, so it has no singularity at the poles; it is undefined at
//! the origin only.

use super::{GravityError, MAX_DEGREE};

/// Number of entries of a lower-triangular `(n, m)` table with `n ≤ degree`.
const fn triangle_len(degree: usize) -> usize {
    (degree + 1) * (degree + 2) / 2
}

/// Position of `(n, m)`, `m ≤ n`, in a packed lower-triangular table.
const fn triangle_index(n: usize, m: usize) -> usize {
    n * (n + 1) / 2 + m
}

/// Scratch length of the V/W tables: the acceleration needs degree and order
/// one above the largest supported degree.
const SCRATCH_LEN: usize = triangle_len(MAX_DEGREE + 1);

/// Writes `value` at `(n, m)` of a V/W table.
fn store(table: &mut [f64; SCRATCH_LEN], n: usize, m: usize, value: f64) {
    if let Some(slot) = table.get_mut(triangle_index(n, m)) {
        *slot = value;
    }
}

/// Reads `(n, m)` of a V/W table.
fn fetch(table: &[f64; SCRATCH_LEN], n: usize, m: usize) -> f64 {
    table.get(triangle_index(n, m)).copied().unwrap_or(0.0)
}

/// Unnormalised Stokes coefficients `C_nm`, `S_nm` of one body with their
/// reference radius `R`, for `n ≤ degree`, `m ≤ min(n, order)`.
///
/// The set always describes a body of unit GM (`C_00 = 1`) and every value it
/// holds is finite: the constructors and [`StokesCoefficients::set`] refuse
/// anything else. `S_n0` is identically zero (it multiplies `sin 0`).
#[derive(Debug, Clone, PartialEq)]
pub struct StokesCoefficients {
    reference_radius: f64,
    degree: usize,
    order: usize,
    /// `C_nm` packed by [`triangle_index`], zero for `m > order`.
    cosine: Vec<f64>,
    /// `S_nm` packed by [`triangle_index`], zero for `m = 0` and `m > order`.
    sine: Vec<f64>,
}

impl StokesCoefficients {
    /// A point-mass field expressed as harmonics: `C_00 = 1`, every other
    /// coefficient zero, for `degree ≤ MAX_DEGREE`, `order ≤ degree`, and a
    /// finite, positive reference radius (same length unit as positions).
    pub fn new(reference_radius: f64, degree: usize, order: usize) -> Result<Self, GravityError> {
        if !(reference_radius.is_finite() && reference_radius > 0.0) {
            return Err(GravityError::InvalidReferenceRadius(reference_radius));
        }
        if degree > MAX_DEGREE {
            return Err(GravityError::DegreeTooHigh {
                degree,
                max: MAX_DEGREE,
            });
        }
        if order > degree {
            return Err(GravityError::OrderExceedsDegree { order, degree });
        }
        let mut cosine = vec![0.0; triangle_len(degree)];
        if let Some(c00) = cosine.first_mut() {
            *c00 = 1.0;
        }
        Ok(Self {
            reference_radius,
            degree,
            order,
            cosine,
            sine: vec![0.0; triangle_len(degree)],
        })
    }

    /// Coefficients from rows: `cosine_rows[n][m] = C_nm`, `sine_rows[n][m] =
    /// S_nm`. The degree is the number of rows minus one; the order is the
    /// length of the longest row minus one, and row `n` must then have exactly
    /// `min(n, order) + 1` entries in both tables (rows shorter than that would
    /// leave coefficients unspecified). Row 0 must be `[1.0]` and every `S_n0`
    /// zero.
    pub fn from_rows<Row: AsRef<[f64]>>(
        reference_radius: f64,
        cosine_rows: &[Row],
        sine_rows: &[Row],
    ) -> Result<Self, GravityError> {
        let degree = cosine_rows
            .len()
            .checked_sub(1)
            .ok_or(GravityError::NoCoefficients)?;
        if sine_rows.len() != cosine_rows.len() {
            return Err(GravityError::RowCountMismatch {
                cosine_rows: cosine_rows.len(),
                sine_rows: sine_rows.len(),
            });
        }
        let order = cosine_rows
            .iter()
            .map(|row| row.as_ref().len())
            .max()
            .unwrap_or(1)
            .saturating_sub(1);
        let mut coefficients = Self::new(reference_radius, degree, order)?;
        for (n, (cosine_row, sine_row)) in cosine_rows.iter().zip(sine_rows).enumerate() {
            let (cosine_row, sine_row) = (cosine_row.as_ref(), sine_row.as_ref());
            let expected = n.min(order) + 1;
            for found in [cosine_row.len(), sine_row.len()] {
                if found != expected {
                    return Err(GravityError::RowLengthMismatch { n, expected, found });
                }
            }
            for (m, (&c, &s)) in cosine_row.iter().zip(sine_row).enumerate() {
                coefficients.set(n, m, c, s)?;
            }
        }
        Ok(coefficients)
    }

    /// Sets `C_nm = cosine`, `S_nm = sine`. Refuses indices outside the set,
    /// non-finite values, `C_00 ≠ 1` (the field must have unit GM) and
    /// `S_n0 ≠ 0`; on refusal the set is unchanged.
    pub fn set(&mut self, n: usize, m: usize, cosine: f64, sine: f64) -> Result<(), GravityError> {
        if n > self.degree || m > n.min(self.order) {
            return Err(GravityError::IndexOutOfRange {
                n,
                m,
                degree: self.degree,
                order: self.order,
            });
        }
        if !(cosine.is_finite() && sine.is_finite()) {
            return Err(GravityError::NonFiniteCoefficient { n, m });
        }
        if n == 0 && cosine != 1.0 {
            return Err(GravityError::CentralTermNotUnity(cosine));
        }
        if m == 0 && sine != 0.0 {
            return Err(GravityError::NonzeroZonalSine { n, value: sine });
        }
        let index = triangle_index(n, m);
        if let (Some(c), Some(s)) = (self.cosine.get_mut(index), self.sine.get_mut(index)) {
            *c = cosine;
            *s = sine;
        }
        Ok(())
    }

    /// `C_nm`; zero outside the set.
    #[must_use]
    pub fn cosine(&self, n: usize, m: usize) -> f64 {
        self.get(&self.cosine, n, m)
    }

    /// `S_nm`; zero outside the set.
    #[must_use]
    pub fn sine(&self, n: usize, m: usize) -> f64 {
        self.get(&self.sine, n, m)
    }

    fn get(&self, table: &[f64], n: usize, m: usize) -> f64 {
        if n > self.degree || m > n {
            return 0.0;
        }
        table.get(triangle_index(n, m)).copied().unwrap_or(0.0)
    }

    /// Reference radius `R` of the coefficients, in the caller's length unit.
    #[must_use]
    pub fn reference_radius(&self) -> f64 {
        self.reference_radius
    }

    /// Largest degree `n` held.
    #[must_use]
    pub fn degree(&self) -> usize {
        self.degree
    }

    /// Largest order `m` held.
    #[must_use]
    pub fn order(&self) -> usize {
        self.order
    }
}

/// Spherical-harmonic field ready for evaluation: the coefficients plus the
/// recursion factors precomputed once, so an evaluation allocates nothing
/// (its V/W tables live on the stack, sized for [`MAX_DEGREE`]).
#[derive(Debug, Clone, PartialEq)]
pub struct SphericalHarmonics {
    coefficients: StokesCoefficients,
    /// `(2n − 1)/(n − m)` for `m < n ≤ degree + 1`, packed by [`triangle_index`].
    zonal_step: Vec<f64>,
    /// `(n + m − 1)/(n − m)` for `m < n ≤ degree + 1`, packed likewise.
    two_step: Vec<f64>,
}

impl SphericalHarmonics {
    /// Prepares `coefficients` for evaluation. Infallible: a
    /// [`StokesCoefficients`] is valid by construction.
    #[must_use]
    pub fn new(coefficients: StokesCoefficients) -> Self {
        let recursion_degree = coefficients.degree + 1;
        let mut zonal_step = vec![0.0; triangle_len(recursion_degree)];
        let mut two_step = vec![0.0; triangle_len(recursion_degree)];
        for n in 1..=recursion_degree {
            for m in 0..n {
                let index = triangle_index(n, m);
                let gap = (n - m) as f64;
                if let (Some(a), Some(b)) = (zonal_step.get_mut(index), two_step.get_mut(index)) {
                    *a = (2 * n - 1) as f64 / gap;
                    *b = (n + m - 1) as f64 / gap;
                }
            }
        }
        Self {
            coefficients,
            zonal_step,
            two_step,
        }
    }

    /// The coefficients this field evaluates.
    #[must_use]
    pub fn coefficients(&self) -> &StokesCoefficients {
        &self.coefficients
    }

    /// Fills `v`, `w` with Cunningham's `V_nm`, `W_nm` (Montenbruck & Gill
    /// §3.2) for `n ≤ max_degree`, `m ≤ min(n, max_order)`:
    ///
    /// ```text
    /// V_nm + i W_nm = (R/r)^(n+1) P_nm(sin δ) e^(i m λ)
    /// ```
    ///
    /// computed from Cartesian coordinates only. Entries outside that range
    /// are left untouched.
    fn fill_vw(
        &self,
        r: [f64; 3],
        max_degree: usize,
        max_order: usize,
        v: &mut [f64; SCRATCH_LEN],
        w: &mut [f64; SCRATCH_LEN],
    ) {
        let radius = self.coefficients.reference_radius;
        let [x, y, z] = r;
        let r2 = x * x + y * y + z * z;
        let scaled = radius / r2;
        let (x0, y0, z0) = (x * scaled, y * scaled, z * scaled);
        let rho = radius * scaled; // R²/r²
        let mut sectoral_v = radius / r2.sqrt();
        let mut sectoral_w = 0.0;
        for m in 0..=max_order.min(max_degree) {
            if m > 0 {
                // Sectoral step V_mm, W_mm from V_{m−1,m−1}, W_{m−1,m−1}.
                let factor = (2 * m - 1) as f64;
                let next_v = factor * (x0 * sectoral_v - y0 * sectoral_w);
                let next_w = factor * (x0 * sectoral_w + y0 * sectoral_v);
                sectoral_v = next_v;
                sectoral_w = next_w;
            }
            store(v, m, m, sectoral_v);
            store(w, m, m, sectoral_w);
            // Zonal direction: V_nm from V_{n−1,m} and V_{n−2,m}.
            let (mut v_prev2, mut w_prev2) = (0.0, 0.0);
            let (mut v_prev1, mut w_prev1) = (sectoral_v, sectoral_w);
            for n in (m + 1)..=max_degree {
                let index = triangle_index(n, m);
                let a = self.zonal_step.get(index).copied().unwrap_or(0.0) * z0;
                let b = self.two_step.get(index).copied().unwrap_or(0.0) * rho;
                let v_n = a * v_prev1 - b * v_prev2;
                let w_n = a * w_prev1 - b * w_prev2;
                store(v, n, m, v_n);
                store(w, n, m, w_n);
                (v_prev2, w_prev2) = (v_prev1, w_prev1);
                (v_prev1, w_prev1) = (v_n, w_n);
            }
        }
    }

    /// Gravitational potential `U` (unit GM, positive; `U → 1/r` far away)
    /// at `r_body` in the body frame, same length unit as `R`.
    #[must_use]
    pub fn potential(&self, r_body: [f64; 3]) -> f64 {
        let set = &self.coefficients;
        let mut v = [0.0; SCRATCH_LEN];
        let mut w = [0.0; SCRATCH_LEN];
        self.fill_vw(r_body, set.degree, set.order, &mut v, &mut w);
        let mut sum = 0.0;
        for n in (0..=set.degree).rev() {
            for m in 0..=n.min(set.order) {
                let index = triangle_index(n, m);
                let c = set.cosine.get(index).copied().unwrap_or(0.0);
                let s = set.sine.get(index).copied().unwrap_or(0.0);
                sum += c * v.get(index).copied().unwrap_or(0.0)
                    + s * w.get(index).copied().unwrap_or(0.0);
            }
        }
        sum / set.reference_radius
    }

    /// Gravitational acceleration `∇U` (unit GM; `−r/|r|³` far away) at
    /// `r_body`, by the acceleration formulas of Montenbruck & Gill §3.2 with
    /// the V/W recursion carried to degree and order one above the field's.
    #[must_use]
    pub fn acceleration(&self, r_body: [f64; 3]) -> [f64; 3] {
        self.evaluate(r_body).1
    }

    /// Potential and acceleration together, sharing one recursion.
    #[must_use]
    pub fn potential_and_acceleration(&self, r_body: [f64; 3]) -> (f64, [f64; 3]) {
        self.evaluate(r_body)
    }

    fn evaluate(&self, r_body: [f64; 3]) -> (f64, [f64; 3]) {
        let set = &self.coefficients;
        let mut v = [0.0; SCRATCH_LEN];
        let mut w = [0.0; SCRATCH_LEN];
        self.fill_vw(r_body, set.degree + 1, set.order + 1, &mut v, &mut w);
        let (mut potential, mut ax, mut ay, mut az) = (0.0, 0.0, 0.0, 0.0);
        // Sum from high to low degree: small terms first.
        for n in (0..=set.degree).rev() {
            for m in 0..=n.min(set.order) {
                let index = triangle_index(n, m);
                let c = set.cosine.get(index).copied().unwrap_or(0.0);
                let s = set.sine.get(index).copied().unwrap_or(0.0);
                potential += c * fetch(&v, n, m) + s * fetch(&w, n, m);
                let (v_up, w_up) = (fetch(&v, n + 1, m + 1), fetch(&w, n + 1, m + 1));
                let (v_same, w_same) = (fetch(&v, n + 1, m), fetch(&w, n + 1, m));
                if m == 0 {
                    ax -= c * v_up;
                    ay -= c * w_up;
                } else {
                    let (v_down, w_down) = (fetch(&v, n + 1, m - 1), fetch(&w, n + 1, m - 1));
                    let gap = (n - m) as f64;
                    let factor = (gap + 1.0) * (gap + 2.0); // (n−m+2)!/(n−m)!
                    ax += 0.5 * ((-c * v_up - s * w_up) + factor * (c * v_down + s * w_down));
                    ay += 0.5 * ((-c * w_up + s * v_up) + factor * (-c * w_down + s * v_down));
                }
                az += (n - m + 1) as f64 * (-c * v_same - s * w_same);
            }
        }
        let radius = set.reference_radius;
        let scale = 1.0 / (radius * radius);
        (potential / radius, [ax * scale, ay * scale, az * scale])
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::gravity::test_support::{SplitMix64, norm, relative_vector_error};

    /// Random points with `|r|` between `low` and `high` reference radii, plus
    /// both poles and a point on the equator (the recursion must be regular
    /// at the poles).
    fn sample_points(radius: f64, low: f64, high: f64, seed: u64) -> Vec<[f64; 3]> {
        let mut rng = SplitMix64::new(seed);
        let mut points: Vec<[f64; 3]> = (0..40)
            .map(|_| {
                let distance = radius * rng.between(low, high);
                rng.direction().map(|d| d * distance)
            })
            .collect();
        points.push([0.0, 0.0, 1.7 * radius]);
        points.push([0.0, 0.0, -2.3 * radius]);
        points.push([1.9 * radius, -0.4 * radius, 0.0]);
        points
    }

    fn relative(actual: f64, reference: f64) -> f64 {
        ((actual - reference) / reference).abs()
    }

    #[test]
    fn central_term_only_equals_point_mass() -> Result<(), GravityError> {
        // Reference: U = 1/r, ∇U = −r/r³. Tolerance 2e-15 (a few ulp): with
        // only C00 the recursion reduces to one multiplication chain.
        for degree in [0, 6, MAX_DEGREE] {
            let field = SphericalHarmonics::new(StokesCoefficients::new(2.5, degree, degree)?);
            for r in sample_points(2.5, 0.3, 50.0, 1) {
                let distance = norm(r);
                let (potential, acceleration) = field.potential_and_acceleration(r);
                let expected = r.map(|c| -c / distance.powi(3));
                assert!(
                    relative(potential, 1.0 / distance) < 2e-15,
                    "degree {degree} U at {r:?}"
                );
                assert!(relative(field.potential(r), 1.0 / distance) < 2e-15);
                assert!(
                    relative_vector_error(acceleration, expected) < 2e-15,
                    "degree {degree} g at {r:?}"
                );
            }
        }
        Ok(())
    }

    #[test]
    fn pure_c20_matches_hand_formula() -> Result<(), GravityError> {
        // Reference: U = (1/r)[1 + C20 (R/r)² P2(sin δ)], P2(s) = (3s² − 1)/2,
        // and its textbook gradient
        //   g_x,y = −(x,y)/r³ [1 + 1.5 C20 (R/r)² (5z²/r² − 1)]
        //   g_z   = −z/r³     [1 + 1.5 C20 (R/r)² (5z²/r² − 3)].
        // Tolerance 1e-14 relative (round-off of two evaluation orders).
        let (radius, c20) = (73.4, -0.161);
        let mut set = StokesCoefficients::new(radius, 2, 0)?;
        set.set(2, 0, c20, 0.0)?;
        let field = SphericalHarmonics::new(set);
        for r in sample_points(radius, 0.5, 20.0, 2) {
            let [x, y, z] = r;
            let distance = norm(r);
            let sin_lat = z / distance;
            let ratio2 = (radius / distance).powi(2);
            let p2 = 0.5 * (3.0 * sin_lat * sin_lat - 1.0);
            let potential = (1.0 + c20 * ratio2 * p2) / distance;
            let horizontal = 1.0 + 1.5 * c20 * ratio2 * (5.0 * sin_lat * sin_lat - 1.0);
            let vertical = 1.0 + 1.5 * c20 * ratio2 * (5.0 * sin_lat * sin_lat - 3.0);
            let r3 = distance.powi(3);
            let acceleration = [
                -x / r3 * horizontal,
                -y / r3 * horizontal,
                -z / r3 * vertical,
            ];
            assert!(
                relative(field.potential(r), potential) < 1e-14,
                "U at {r:?}"
            );
            assert!(
                relative_vector_error(field.acceleration(r), acceleration) < 1e-14,
                "g at {r:?}"
            );
        }
        Ok(())
    }

    #[test]
    fn pure_c22_s22_matches_hand_formula() -> Result<(), GravityError> {
        // Reference: P22(s) = 3(1 − s²), so with (1 − s²) cos 2λ = (x² − y²)/r²
        // and (1 − s²) sin 2λ = 2xy/r²:
        //   U = 1/r + 3R² Q / r⁵,  Q = C22 (x² − y²) + 2 S22 x y,
        // differentiated by hand. Tolerance 1e-14 relative.
        let (radius, c22, s22) = (73.4, 0.0024, -0.0011);
        let mut set = StokesCoefficients::new(radius, 2, 2)?;
        set.set(2, 2, c22, s22)?;
        let field = SphericalHarmonics::new(set);
        for r in sample_points(radius, 0.5, 20.0, 3) {
            let [x, y, z] = r;
            let distance = norm(r);
            let (r5, r7) = (distance.powi(5), distance.powi(7));
            let q = c22 * (x * x - y * y) + 2.0 * s22 * x * y;
            let k = 3.0 * radius * radius;
            let potential = 1.0 / distance + k * q / r5;
            let r3 = distance.powi(3);
            let acceleration = [
                -x / r3 + k * ((2.0 * c22 * x + 2.0 * s22 * y) / r5 - 5.0 * x * q / r7),
                -y / r3 + k * ((-2.0 * c22 * y + 2.0 * s22 * x) / r5 - 5.0 * y * q / r7),
                -z / r3 + k * (-5.0 * z * q / r7),
            ];
            assert!(
                relative(field.potential(r), potential) < 1e-14,
                "U at {r:?}"
            );
            assert!(
                relative_vector_error(field.acceleration(r), acceleration) < 1e-14,
                "g at {r:?}"
            );
        }
        Ok(())
    }

    #[test]
    fn degree_three_terms_match_hand_formula() -> Result<(), GravityError> {
        // Reference: P31(s) = 1.5 (5s² − 1) √(1 − s²), P33(s) = 15 (1 − s²)^(3/2);
        // with √(1 − s²) cos λ = x/r and (1 − s²)^(3/2) sin 3λ = (3x²y − y³)/r³:
        //   U = 1/r + 1.5 C31 R³ x (5z² − r²)/r⁷ + 15 S33 R³ (3x²y − y³)/r⁷.
        // Tolerance 1e-14 relative.
        let (radius, c31, s33) = (2.0, 0.013, -0.0007);
        let mut set = StokesCoefficients::new(radius, 3, 3)?;
        set.set(3, 1, c31, 0.0)?;
        set.set(3, 3, 0.0, s33)?;
        let field = SphericalHarmonics::new(set);
        for r in sample_points(radius, 0.5, 20.0, 4) {
            let [x, y, z] = r;
            let distance = norm(r);
            let r2 = distance * distance;
            let r7 = distance.powi(7);
            let potential = 1.0 / distance
                + 1.5 * c31 * radius.powi(3) * x * (5.0 * z * z - r2) / r7
                + 15.0 * s33 * radius.powi(3) * (3.0 * x * x * y - y.powi(3)) / r7;
            assert!(
                relative(field.potential(r), potential) < 1e-14,
                "U at {r:?}"
            );
        }
        Ok(())
    }

    /// `P_nm(s)` without Condon–Shortley phase from Rodrigues' formula:
    /// `(1 − s²)^(m/2) dᵐ/dsᵐ P_n(s)`, with `P_n` expanded in monomials.
    fn legendre_by_rodrigues(n: usize, m: usize, s: f64) -> f64 {
        let binomial = |n: usize, k: usize| -> f64 {
            (0..k).map(|i| (n - i) as f64 / (i + 1) as f64).product()
        };
        let mut derivative = 0.0;
        for k in 0..=n / 2 {
            let power = n - 2 * k;
            if power < m {
                continue;
            }
            let coefficient = (-1f64).powi(k as i32) * binomial(n, k) * binomial(2 * n - 2 * k, n)
                / 2f64.powi(n as i32);
            let falling: f64 = (0..m).map(|i| (power - i) as f64).product();
            derivative += coefficient * falling * s.powi((power - m) as i32);
        }
        (1.0 - s * s).powf(0.5 * m as f64) * derivative
    }

    #[test]
    fn general_field_matches_legendre_sum_in_spherical_coordinates() -> Result<(), GravityError> {
        // Reference: the defining series evaluated term by term in latitude and
        // longitude with P_nm from Rodrigues' formula, for a random degree-8,
        // order-8 field with every C and S set. Tolerance 1e-13 relative to U.
        let degree = 8;
        let radius = 1.3;
        let mut rng = SplitMix64::new(5);
        let mut set = StokesCoefficients::new(radius, degree, degree)?;
        for n in 1..=degree {
            for m in 0..=n {
                // Scale by (n − m)!/(n + m)! so every term is of order 0.05.
                let size: f64 = 0.05 * (n - m + 1..=n + m).map(|k| 1.0 / k as f64).product::<f64>();
                let sine = if m == 0 {
                    0.0
                } else {
                    size * rng.between(-1.0, 1.0)
                };
                set.set(n, m, size * rng.between(-1.0, 1.0), sine)?;
            }
        }
        let field = SphericalHarmonics::new(set.clone());
        for r in sample_points(radius, 1.0, 6.0, 6) {
            let distance = norm(r);
            let sin_lat = r[2] / distance;
            let longitude = r[1].atan2(r[0]);
            let mut reference = 0.0;
            for n in 0..=degree {
                for m in 0..=n {
                    let angular = set.cosine(n, m) * (m as f64 * longitude).cos()
                        + set.sine(n, m) * (m as f64 * longitude).sin();
                    reference += (radius / distance).powi(n as i32)
                        * legendre_by_rodrigues(n, m, sin_lat)
                        * angular;
                }
            }
            reference /= distance;
            let potential = field.potential(r);
            assert!(
                relative(potential, reference) < 1e-13,
                "U at {r:?}: {potential} vs {reference}"
            );
            assert!(relative(field.potential_and_acceleration(r).0, reference) < 1e-13);
        }
        Ok(())
    }

    #[test]
    fn order_below_degree_ignores_nothing_it_holds() -> Result<(), GravityError> {
        // A degree-4, order-0 set must evaluate exactly like a degree-4,
        // order-4 set whose tesseral terms are zero. Reference: the latter.
        // Tolerance 1e-15 relative.
        let mut zonal = StokesCoefficients::new(1.0, 4, 0)?;
        let mut full = StokesCoefficients::new(1.0, 4, 4)?;
        for (n, c) in [(2, -0.1), (3, 0.02), (4, 0.03)] {
            zonal.set(n, 0, c, 0.0)?;
            full.set(n, 0, c, 0.0)?;
        }
        let (zonal, full) = (
            SphericalHarmonics::new(zonal),
            SphericalHarmonics::new(full),
        );
        for r in sample_points(1.0, 1.0, 5.0, 7) {
            assert!(relative(zonal.potential(r), full.potential(r)) < 1e-15);
            assert!(relative_vector_error(zonal.acceleration(r), full.acceleration(r)) < 1e-15);
        }
        Ok(())
    }

    #[test]
    fn invalid_coefficients_are_refused() -> Result<(), GravityError> {
        assert_eq!(
            StokesCoefficients::new(1.0, MAX_DEGREE + 1, 0),
            Err(GravityError::DegreeTooHigh {
                degree: MAX_DEGREE + 1,
                max: MAX_DEGREE
            })
        );
        assert_eq!(
            StokesCoefficients::new(1.0, 2, 3),
            Err(GravityError::OrderExceedsDegree {
                order: 3,
                degree: 2
            })
        );
        for radius in [0.0, -1.0, f64::NAN, f64::INFINITY] {
            assert!(matches!(
                StokesCoefficients::new(radius, 2, 2),
                Err(GravityError::InvalidReferenceRadius(_))
            ));
        }
        let mut set = StokesCoefficients::new(1.0, 4, 2)?;
        let before = set.clone();
        assert_eq!(
            set.set(2, 0, f64::NAN, 0.0),
            Err(GravityError::NonFiniteCoefficient { n: 2, m: 0 })
        );
        assert_eq!(
            set.set(0, 0, 1.1, 0.0),
            Err(GravityError::CentralTermNotUnity(1.1))
        );
        assert_eq!(
            set.set(3, 0, 0.0, 0.5),
            Err(GravityError::NonzeroZonalSine { n: 3, value: 0.5 })
        );
        assert!(matches!(
            set.set(4, 3, 0.1, 0.0),
            Err(GravityError::IndexOutOfRange { .. })
        ));
        assert!(matches!(
            set.set(5, 0, 0.1, 0.0),
            Err(GravityError::IndexOutOfRange { .. })
        ));
        assert_eq!(set, before);

        // Rows: degree 2, order 1 -> row lengths 1, 2, 2.
        let good = StokesCoefficients::from_rows(
            2.0,
            &[vec![1.0], vec![0.0, 0.0], vec![-0.1, 0.01]],
            &[vec![0.0], vec![0.0, 0.0], vec![0.0, 0.02]],
        )?;
        assert_eq!((good.degree(), good.order()), (2, 1));
        assert_eq!((good.cosine(2, 1), good.sine(2, 1)), (0.01, 0.02));
        assert_eq!(good.cosine(2, 2), 0.0);
        // Degree 1, order 0 (zonal rows only) is consistent.
        assert_eq!(
            StokesCoefficients::from_rows(2.0, &[vec![1.0], vec![0.0]], &[vec![0.0], vec![0.0]]),
            StokesCoefficients::new(2.0, 1, 0)
        );
        assert_eq!(
            StokesCoefficients::from_rows(
                2.0,
                &[vec![1.0], vec![0.0, 0.0], vec![0.1]],
                &[vec![0.0], vec![0.0, 0.0], vec![0.0]]
            ),
            Err(GravityError::RowLengthMismatch {
                n: 2,
                expected: 2,
                found: 1
            })
        );
        assert_eq!(
            StokesCoefficients::from_rows(2.0, &[vec![1.0]], &[vec![0.0], vec![0.0]]),
            Err(GravityError::RowCountMismatch {
                cosine_rows: 1,
                sine_rows: 2
            })
        );
        let empty: [Vec<f64>; 0] = [];
        assert_eq!(
            StokesCoefficients::from_rows(2.0, &empty, &empty),
            Err(GravityError::NoCoefficients)
        );
        Ok(())
    }
}
