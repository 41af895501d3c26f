//! Input measures on the mapped coordinate t ∈ [−1, 1]: their Chebyshev
//! moments E[T_n(t)] (the building block of every closed-form moment) and
//! their inverse CDFs (to push quasi-random points through a surrogate).

use crate::chebyshev::fill_basis;
use crate::real::Real;
use tables::Measure;
use tables::capacity::MAX_INPUTS;

/// Number of Gauss–Legendre nodes used for the truncated-Gaussian moments.
/// The integrand T_n(t)·exp(−k²t²/2) with n ≤ 2·MAX_DEGREE = 64 and
/// k ≤ MAX_K_SIGMA = 6 is integrated to rounding error (see the tests).
pub const GAUSS_LEGENDRE_NODES: usize = 128;

/// The distribution of one input in a moment computation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Marginal<S> {
    /// Integrated over a measure.
    Measure(Measure),
    /// Fixed at mapped value t (a known input: conditioning). Its moments
    /// are E[T_n] = T_n(t), and T_i T_j = (T_{i+j} + T_{|i−j|})/2 holds
    /// pointwise, so the same product formulas apply.
    Fixed(S),
}

/// Length of each 1-D moment sequence: degrees 0 ..= 2·MAX_DEGREE, all a
/// product T_i T_j of two basis functions of a table can need.
pub const MOMENT_LEN: usize = 2 * tables::capacity::MAX_DEGREE + 1;

/// Write E[T_n(t)] for every n < [`MOMENT_LEN`] under `marginal`. The
/// output is a fixed array, so every moment a table can need is computed
/// (a slice once let a longer request silently get zeros).
pub fn chebyshev_moments<S: Real>(marginal: Marginal<S>, out: &mut [S; MOMENT_LEN]) {
    chebyshev_moments_prefix(marginal, out);
}

/// Write E[T_n(t)] for n < `out.len()` (at most [`MOMENT_LEN`] are
/// meaningful: the quadrature integrates degrees up to 2·MAX_DEGREE to
/// rounding error). The decision asks for the 2p + 1 its degree p needs.
pub fn chebyshev_moments_prefix<S: Real>(marginal: Marginal<S>, out: &mut [S]) {
    match marginal {
        Marginal::Fixed(t) => fill_basis(t, out),
        Marginal::Measure(Measure::Uniform) => {
            // (1/2)∫T_n = 1/(1 − n²) for even n, 0 for odd n.
            for (n, value) in out.iter_mut().enumerate() {
                *value = if n % 2 == 1 {
                    S::zero()
                } else {
                    let n = S::of(n as f64);
                    S::one() / (S::one() - n * n)
                };
            }
        }
        Marginal::Measure(Measure::Arcsine) => {
            // Chebyshev polynomials are orthogonal under the arcsine law.
            for (n, value) in out.iter_mut().enumerate() {
                *value = if n == 0 { S::one() } else { S::zero() };
            }
        }
        Marginal::Measure(Measure::TruncatedGaussian { k_sigma }) => {
            truncated_gaussian_moments(S::of_f32(k_sigma), out);
        }
    }
}

/// E[T_n(t)] for t ~ N(0, 1/k²) truncated to [−1, 1], by Gauss–Legendre
/// quadrature of numerator and normaliser (odd moments are exactly zero).
fn truncated_gaussian_moments<S: Real>(k_sigma: S, out: &mut [S]) {
    out.iter_mut().for_each(|v| *v = S::zero());
    let half_k2 = k_sigma * k_sigma / S::of(2.0);
    let mut normaliser = S::zero();
    let mut basis = [S::zero(); MOMENT_LEN];
    let basis = basis.get_mut(..out.len()).unwrap_or(&mut []);
    for &(positive_node, weight) in &GAUSS_LEGENDRE_128 {
        let (positive_node, weight) = (S::of(positive_node), S::of(weight));
        // The integrand of an even moment is even: both nodes ±x at once.
        let density = weight * (-(half_k2 * positive_node * positive_node)).exp();
        normaliser = normaliser + density + density;
        fill_basis(positive_node, basis);
        for (n, (value, &b)) in out.iter_mut().zip(basis.iter()).enumerate() {
            if n % 2 == 0 {
                *value = *value + (density + density) * b;
            }
        }
    }
    out.iter_mut().for_each(|v| *v = *v / normaliser);
}

/// The positive nodes of the 128-point Gauss–Legendre rule on [−1, 1] and
/// their weights (the rule is symmetric), from 50-digit Newton iterations
/// on P₁₂₈, rounded to f64; `the_gauss_legendre_table_is_the_computed_rule`
/// checks them against [`GaussLegendre`].
#[allow(clippy::excessive_precision, clippy::unreadable_literal)]
const GAUSS_LEGENDRE_128: [(f64, f64); GAUSS_LEGENDRE_NODES / 2] = [
    (0.9998248879471319, 0.00044938096029209035),
    (0.9990774599773758, 0.0010458126793403489),
    (0.997733248625514, 0.0016425030186690294),
    (0.9957927585349812, 0.0022382884309626186),
    (0.9932571129002129, 0.0028327514714579912),
    (0.9901278184917344, 0.0034255260409102157),
    (0.9864067427245862, 0.004016254983738642),
    (0.9820961084357185, 0.004604584256702955),
    (0.9771984914639074, 0.00519016183267633),
    (0.9717168187471366, 0.005772637542865698),
    (0.9656543664319652, 0.006351663161707189),
    (0.9590147578536999, 0.006926892566898814),
    (0.9518019613412644, 0.0074979819256347285),
    (0.9440202878302202, 0.008064589890486059),
    (0.9356743882779164, 0.00862637779861675),
    (0.9267692508789478, 0.009183009871660874),
    (0.9173101980809605, 0.009734153415006806),
    (0.9073028834017568, 0.010279479015832158),
    (0.8967532880491582, 0.010818660739503076),
    (0.8856677173453972, 0.011351376324080417),
    (0.8740527969580318, 0.01187730737274028),
    (0.8619154689395485, 0.012396139543950923),
    (0.8492629875779689, 0.012907562739267348),
    (0.8361029150609068, 0.013411271288616333),
    (0.8224431169556439, 0.013906964132951985),
    (0.8082917575079137, 0.014394345004166847),
    (0.7936572947621933, 0.014873122602147314),
    (0.7785484755064119, 0.015343010768865144),
    (0.7629743300440948, 0.015803728659399347),
    (0.746944166797062, 0.016255000909785187),
    (0.7304675667419088, 0.016696557801589205),
    (0.7135543776835874, 0.01712813542311138),
    (0.6962147083695144, 0.017549475827117706),
    (0.6784589224477192, 0.017960327185008687),
    (0.660297632272646, 0.01836044393733134),
    (0.6417416925623075, 0.01874958694054471),
    (0.6228021939105849, 0.019127523609950944),
    (0.6034904561585486, 0.019494028058706602),
    (0.5838180216287631, 0.01984888123283086),
    (0.5637966482266181, 0.020191871042130043),
    (0.5434383024128103, 0.02052279248696007),
    (0.5227551520511755, 0.02084144778075115),
    (0.5017595591361445, 0.02114764646822135),
    (0.48046407240417205, 0.02144120553920846),
    (0.4588814198335522, 0.021721949538052076),
    (0.43702450103710416, 0.02198971066846049),
    (0.414906379552275, 0.022244328893799764),
    (0.39254027503326744, 0.022485652032744968),
    (0.369939555349859, 0.02271353585023646),
    (0.3471177285976355, 0.022927844143686846),
    (0.32408843502441337, 0.023128448824387027),
    (0.3008654388776772, 0.02331522999406276),
    (0.2774626201779044, 0.02348807601653591),
    (0.2538939664226943, 0.023646883584447616),
    (0.23017356422666, 0.023791557781003402),
    (0.2063155909020792, 0.023922012136703457),
    (0.18233430598533718, 0.024038168681024052),
    (0.15824404271422493, 0.024139957989019287),
    (0.13405919946118777, 0.02422731922281525),
    (0.10979423112764375, 0.024300200167971867),
    (0.08546364050451549, 0.024358557264690626),
    (0.06108196960413957, 0.02440235563384958),
    (0.03666379096873349, 0.024431569097850044),
    (0.012223698960615764, 0.024446180196262518),
];

/// Iterator over the (node, weight) pairs of the n-point Gauss–Legendre rule
/// on [−1, 1], computed by Newton's method on the Legendre recurrence: the
/// independent check of [`GAUSS_LEGENDRE_128`].
#[cfg(test)]
struct GaussLegendre<S> {
    points: usize,
    next: usize,
    pending: Option<(S, S)>,
}

#[cfg(test)]
impl<S: Real> GaussLegendre<S> {
    fn new(points: usize) -> GaussLegendre<S> {
        GaussLegendre {
            points,
            next: 0,
            pending: None,
        }
    }

    /// Legendre P_n(x) and its derivative.
    fn legendre(n: usize, x: S) -> (S, S) {
        let (mut p0, mut p1) = (S::one(), x);
        for k in 2..=n {
            let k = S::of(k as f64);
            let p2 = ((k + k - S::one()) * x * p1 - (k - S::one()) * p0) / k;
            p0 = p1;
            p1 = p2;
        }
        let n_s = S::of(n as f64);
        let derivative = n_s * (x * p1 - p0) / (x * x - S::one());
        (p1, derivative)
    }

    /// The root in (0, 1) number `i` (counted from x = 1) and its weight.
    fn root(&self, i: usize) -> (S, S) {
        let n = self.points;
        let guess = S::PI() * (S::of(i as f64) + S::of(0.75)) / (S::of(n as f64) + S::of(0.5));
        let mut x = guess.cos();
        let mut derivative = S::one();
        for _ in 0..100 {
            let (p, dp) = Self::legendre(n, x);
            derivative = dp;
            let step = p / dp;
            x = x - step;
            if step.abs() <= S::epsilon() * S::of(4.0) {
                break;
            }
        }
        let (_, dp) = Self::legendre(n, x);
        if dp.is_finite() {
            derivative = dp;
        }
        let weight = S::of(2.0) / ((S::one() - x * x) * derivative * derivative);
        (x, weight)
    }
}

#[cfg(test)]
impl<S: Real> Iterator for GaussLegendre<S> {
    type Item = (S, S);

    fn next(&mut self) -> Option<(S, S)> {
        if let Some(pair) = self.pending.take() {
            return Some(pair);
        }
        let half = self.points / 2;
        if self.next < half {
            let (x, w) = self.root(self.next);
            self.next += 1;
            self.pending = Some((-x, w));
            return Some((x, w));
        }
        if self.points % 2 == 1 && self.next == half {
            self.next += 1;
            let (_, dp) = Self::legendre(self.points, S::zero());
            return Some((S::zero(), S::of(2.0) / (dp * dp)));
        }
        None
    }
}

/// The standard normal CDF Φ(z).
fn normal_cdf<S: Real>(z: S) -> S {
    (-z / S::SQRT_2()).erfc() / S::of(2.0)
}

/// Map u ∈ [0, 1] to the mapped coordinate t ∈ [−1, 1] with the measure's
/// distribution (inverse CDF). Values of u outside [0, 1] are clamped.
pub fn inverse_cdf<S: Real>(measure: Measure, u: S) -> S {
    let u = u.max(S::zero()).min(S::one());
    match measure {
        Measure::Uniform => u + u - S::one(),
        Measure::Arcsine => -(S::PI() * u).cos(),
        Measure::TruncatedGaussian { k_sigma } => {
            let k = S::of_f32(k_sigma);
            // Work in the lower half, where Φ is computed accurately, and
            // reflect.
            let (lower, sign) = if u > S::of(0.5) {
                (S::one() - u, S::one())
            } else {
                (u, -S::one())
            };
            let tail = normal_cdf(-k);
            let target = tail + lower * (S::one() - tail - tail);
            let z = inverse_normal_lower(target, k);
            let t = sign * (z.abs() / k);
            t.max(-S::one()).min(S::one())
        }
    }
}

/// The z ∈ [−k, 0] with Φ(z) = p, for Φ(−k) ≤ p ≤ 1/2: Newton's method
/// safeguarded by bisection on the bracket.
fn inverse_normal_lower<S: Real>(p: S, k: S) -> S {
    let (mut lo, mut hi) = (-k, S::zero());
    let mut z = -k / S::of(2.0);
    let inv_sqrt_2pi = S::one() / (S::of(2.0) * S::PI()).sqrt();
    for _ in 0..200 {
        let residual = normal_cdf(z) - p;
        if residual > S::zero() {
            hi = z;
        } else {
            lo = z;
        }
        let density = inv_sqrt_2pi * (-(z * z) / S::of(2.0)).exp();
        let mut next = z - residual / density;
        if !(next > lo && next < hi) {
            next = (lo + hi) / S::of(2.0);
        }
        let converged = (next - z).abs() <= S::epsilon() * S::of(4.0) * (S::one() + z.abs());
        z = next;
        if converged || hi - lo <= S::epsilon() * (S::one() + z.abs()) {
            break;
        }
    }
    z
}

/// The inverse CDF of one input's measure in f32, for the decision's
/// quasi-Monte Carlo samples: the same map as [`inverse_cdf`], with the
/// truncated Gaussian's normal quantile from Wichura's rational
/// approximation PPND7 (Applied Statistics algorithm AS 241, relative
/// error about 1e-7, single precision's own) instead of Newton's method on
/// erfc (≈ 900 instructions a sample on the Cortex-M4F against ≈ 60), and
/// the truncation's tail mass computed once.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SampleMap {
    measure: Measure,
    tail: f32,
    inside: f32,
    inverse_k: f32,
}

impl SampleMap {
    /// The map of `measure`.
    pub fn new(measure: Measure) -> SampleMap {
        let (tail, inverse_k) = match measure {
            Measure::TruncatedGaussian { k_sigma } => (normal_cdf(-k_sigma), 1.0 / k_sigma),
            _ => (0.0, 1.0),
        };
        SampleMap {
            measure,
            tail,
            inside: 1.0 - tail - tail,
            inverse_k,
        }
    }

    /// t ∈ [−1, 1] for u ∈ [0, 1] (clamped), with the decision's
    /// transcendental functions ([`crate::math`]).
    pub fn apply(&self, u: f32) -> f32 {
        self.apply_with(u, crate::math::cos, crate::math::sqrt, crate::math::ln)
    }

    /// [`Self::apply`] with libm's functions whatever the features (what
    /// the `fast-math` map is compared with).
    pub fn apply_libm(&self, u: f32) -> f32 {
        self.apply_with(u, libm::cosf, libm::sqrtf, libm::logf)
    }

    /// [`Self::apply`] with given cos, sqrt and ln.
    pub(crate) fn apply_with(
        &self,
        u: f32,
        cos: fn(f32) -> f32,
        sqrt: fn(f32) -> f32,
        ln: fn(f32) -> f32,
    ) -> f32 {
        let u = u.clamp(0.0, 1.0);
        match self.measure {
            Measure::Uniform => u + u - 1.0,
            Measure::Arcsine => -cos(core::f32::consts::PI * u),
            Measure::TruncatedGaussian { .. } => {
                let (lower, sign) = if u > 0.5 { (1.0 - u, 1.0) } else { (u, -1.0) };
                let z = normal_quantile_ppnd7(self.tail + lower * self.inside, sqrt, ln);
                (sign * (libm::fabsf(z) * self.inverse_k)).clamp(-1.0, 1.0)
            }
        }
    }
}

/// Entries of a [`QuantileTable`] (4 KB): one measure's map at every
/// point of a 1,024-sample sequence.
pub const QUANTILE_TABLE_LEN: usize = 1024;

/// The sample maps tabulated at the points a quasi-Monte Carlo run visits.
///
/// The first 2^m points of the Sobol' sequence have, in every dimension,
/// coordinates i · 2^(32−m), i < 2^m (each a permutation of them), so each
/// uncertain input's mapped value is one of 2^m numbers: a run of n ≤ 2^m
/// samples in d dimensions needs at most 2^m maps per distinct measure
/// instead of n · d. An entry is [`SampleMap::apply`] of the same
/// coordinate, so a lookup returns the same bits as the map; a coordinate
/// off the grid, or an input whose measure found no room (or is uniform,
/// cheaper to map than to look up), is mapped directly.
#[derive(Debug, Clone)]
pub struct QuantileTable {
    /// Entry 0 unused, so that an empty table is all zeros (a
    /// workspace holding one stays in `.bss`, not in flash and `.data`).
    values: [f32; QUANTILE_TABLE_LEN + 1],
    /// Start of each uncertain input's 2^m entries in `values`, from 1
    /// ([`NOT_TABULATED`]: none).
    offsets: [u16; MAX_INPUTS],
    /// m above: a coordinate's entry is `bits >> (32 − m)`.
    index_shift: u32,
    /// The bits below the grid, zero on it.
    off_grid_mask: u32,
}

/// An input without entries in the table.
const NOT_TABULATED: u16 = 0;

impl Default for QuantileTable {
    fn default() -> Self {
        QuantileTable::new()
    }
}

impl QuantileTable {
    /// An empty table (every input mapped directly).
    pub const fn new() -> QuantileTable {
        QuantileTable {
            values: [0.0; QUANTILE_TABLE_LEN + 1],
            offsets: [NOT_TABULATED; MAX_INPUTS],
            index_shift: 0,
            off_grid_mask: 0,
        }
    }

    /// Tabulate `maps` (one per uncertain input) for a run of `samples`
    /// points: inputs with equal measures share their entries, and inputs
    /// beyond the table's room stay direct.
    pub fn build(&mut self, maps: &[SampleMap], samples: u16) {
        self.offsets = [NOT_TABULATED; MAX_INPUTS];
        // m = ⌈log2 samples⌉ (at least 1, at most 16).
        let grid_bits = (16 - samples.saturating_sub(1).leading_zeros()).max(1);
        let len = 1usize << grid_bits;
        self.index_shift = 32 - grid_bits;
        self.off_grid_mask = 1u32
            .checked_shl(self.index_shift)
            .unwrap_or(0)
            .wrapping_sub(1);
        let mut used = 1usize;
        for position in 0..maps.len().min(MAX_INPUTS) {
            let Some(map) = maps.get(position) else {
                break;
            };
            if map.measure == Measure::Uniform {
                continue;
            }
            let shared = (0..position).find(|&earlier| {
                maps.get(earlier).map(|m| m.measure) == Some(map.measure)
                    && self
                        .offsets
                        .get(earlier)
                        .is_some_and(|&o| o != NOT_TABULATED)
            });
            let offset = match shared.and_then(|earlier| self.offsets.get(earlier).copied()) {
                Some(offset) => offset,
                None => {
                    let Some(entries) = self.values.get_mut(used..used + len) else {
                        continue;
                    };
                    // The truncated Gaussian's map is odd about u = 1/2 in
                    // its operations too (it maps min(u, 1 − u) and sets
                    // the sign; 1 − i/2^m is exact): the upper half is the
                    // lower half negated, bit for bit.
                    let mirrored = matches!(map.measure, Measure::TruncatedGaussian { .. });
                    let half = len / 2;
                    for i in 0..len {
                        let value = match i.checked_sub(half + 1) {
                            Some(_) if mirrored => {
                                -entries.get(len - i).copied().unwrap_or(f32::NAN)
                            }
                            _ => {
                                let bits = (i as u32) << self.index_shift;
                                map.apply(crate::sobol::Sobol::unit_f32(bits))
                            }
                        };
                        if let Some(entry) = entries.get_mut(i) {
                            *entry = value;
                        }
                    }
                    let offset = u16::try_from(used).unwrap_or(NOT_TABULATED);
                    used += len;
                    offset
                }
            };
            if let Some(slot) = self.offsets.get_mut(position) {
                *slot = offset;
            }
        }
    }

    /// Uncertain input `position`'s mapped value at Sobol' coordinate
    /// `bits`: [`SampleMap::apply`] of [`crate::sobol::Sobol::unit_f32`]
    /// of it, looked up where tabulated.
    #[inline]
    pub fn apply(&self, position: usize, map: &SampleMap, bits: u32) -> f32 {
        let offset = self.offsets.get(position).copied().unwrap_or(NOT_TABULATED);
        if offset != NOT_TABULATED && bits & self.off_grid_mask == 0 {
            // The shift is below 32 once built (and the offset unused
            // before): the entry is inside the table.
            let entry = usize::from(offset) + (bits >> (self.index_shift & 31)) as usize;
            if let Some(&value) = self.values.get(entry) {
                return value;
            }
        }
        map_directly(map, bits)
    }

    /// A batch of points' mapped values, input by input:
    /// `out[position][lane]` = [`Self::apply`]`(position, maps[position],
    /// bits[position][lane])` (one column of lanes per uncertain input, as
    /// [`crate::sobol::Sobol::advance_lanes`] fills them).
    #[inline]
    pub fn apply_lanes<const LANES: usize>(
        &self,
        maps: &[SampleMap],
        bits: &[[u32; LANES]],
        out: &mut [[f32; LANES]],
    ) {
        let (shift, off_grid_mask) = (self.index_shift & 31, self.off_grid_mask);
        for (((&offset, map), column), values) in
            self.offsets.iter().zip(maps).zip(bits).zip(out.iter_mut())
        {
            // This input's entries and those after it (none if it is not
            // tabulated): a point's index, bits >> (32 − m) < 2^m, falls
            // in its own 2^m.
            let entries = match offset {
                NOT_TABULATED => &[][..],
                _ => self.values.get(usize::from(offset)..).unwrap_or(&[]),
            };
            for (value, &bits) in values.iter_mut().zip(column) {
                *value = match entries.get((bits >> shift) as usize) {
                    Some(&value) if bits & off_grid_mask == 0 => value,
                    _ => map_directly(map, bits),
                };
            }
        }
    }

    /// Whether uncertain input `position` has entries.
    pub fn is_tabulated(&self, position: usize) -> bool {
        self.offsets
            .get(position)
            .is_some_and(|&offset| offset != NOT_TABULATED)
    }
}

/// [`SampleMap::apply`] at a Sobol' coordinate, out of line (the rare
/// path of [`QuantileTable::apply`], and the uniform map's).
#[inline(never)]
fn map_directly(map: &SampleMap, bits: u32) -> f32 {
    map.apply(crate::sobol::Sobol::unit_f32(bits))
}

/// Φ⁻¹(p) for p ∈ (0, 1): Wichura (1988), AS 241 PPND7.
#[allow(clippy::excessive_precision)]
fn normal_quantile_ppnd7(p: f32, sqrt: fn(f32) -> f32, ln: fn(f32) -> f32) -> f32 {
    let q = p - 0.5;
    if libm::fabsf(q) <= 0.425 {
        let r = 0.180625 - q * q;
        return q
            * (((59.109_374_720 * r + 159.291_132_02) * r + 50.434_271_938) * r + 3.387_132_717_9)
            / (((67.187_563_600 * r + 78.757_757_664) * r + 17.895_169_469) * r + 1.0);
    }
    let tail = if q < 0.0 { p } else { 1.0 - p };
    if tail.is_nan() || tail <= 0.0 {
        return if q < 0.0 {
            f32::NEG_INFINITY
        } else {
            f32::INFINITY
        };
    }
    let mut r = sqrt(-ln(tail));
    let z = if r <= 5.0 {
        r -= 1.6;
        (((0.170_238_211_03 * r + 1.306_728_481_6) * r + 2.756_815_390_0) * r + 1.423_437_277_7)
            / ((0.120_211_329_75 * r + 0.737_001_642_50) * r + 1.0)
    } else {
        r -= 5.0;
        (((0.017_337_203_997 * r + 0.428_682_943_37) * r + 3.081_226_386_0) * r + 6.657_905_115_0)
            / ((0.012_258_202_635 * r + 0.241_978_942_25) * r + 1.0)
    };
    if q < 0.0 { -z } else { z }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::indexing_slicing)]
    use super::*;

    #[test]
    fn uniform_moments_are_the_analytic_integrals() {
        let mut m = [0.0f64; MOMENT_LEN];
        chebyshev_moments(Marginal::Measure(Measure::Uniform), &mut m);
        let expected = [1.0, 0.0, -1.0 / 3.0, 0.0, -1.0 / 15.0, 0.0, -1.0 / 35.0];
        for (a, b) in m.iter().zip(expected) {
            assert!((a - b).abs() < 1e-15);
        }
    }

    #[test]
    fn gauss_legendre_integrates_polynomials_exactly() {
        // ∫ x^{2j} dx over [−1, 1] = 2/(2j+1), up to degree 2n−1 = 255.
        let rule: std::vec::Vec<(f64, f64)> = GaussLegendre::new(GAUSS_LEGENDRE_NODES).collect();
        assert_eq!(rule.len(), GAUSS_LEGENDRE_NODES);
        let total: f64 = rule.iter().map(|(_, w)| w).sum();
        assert!((total - 2.0).abs() < 1e-13);
        for j in [1i32, 10, 40, 120] {
            let sum: f64 = rule.iter().map(|(x, w)| w * x.powi(2 * j)).sum();
            let exact = 2.0 / f64::from(2 * j + 1);
            assert!((sum - exact).abs() < 1e-13, "x^{}", 2 * j);
        }
        let odd: std::vec::Vec<(f64, f64)> = GaussLegendre::new(5).collect();
        assert_eq!(odd.len(), 5);
        let sum: f64 = odd.iter().map(|(x, w)| w * x.powi(8)).sum();
        assert!((sum - 2.0 / 9.0).abs() < 1e-14);
    }

    /// E[t²] and E[t⁴] of N(0, σ²) truncated to [−1, 1], σ = 1/k, in closed
    /// form (Johnson, Kotz & Balakrishnan).
    fn truncated_normal_even_moments(k: f64) -> (f64, f64) {
        let phi = (-(k * k) / 2.0).exp() / (2.0 * core::f64::consts::PI).sqrt();
        let mass = libm::erf(k / core::f64::consts::SQRT_2);
        let sigma2 = 1.0 / (k * k);
        let m2 = sigma2 * (1.0 - 2.0 * k * phi / mass);
        let m4 = sigma2 * sigma2 * (3.0 - 2.0 * phi * (k * k * k + 3.0 * k) / mass);
        (m2, m4)
    }

    #[test]
    fn truncated_gaussian_moments_match_the_closed_form() {
        for k in [0.5f64, 1.0, 2.0, 3.0, 4.5, 6.0] {
            let mut m = [0.0f64; MOMENT_LEN];
            chebyshev_moments(
                Marginal::Measure(Measure::TruncatedGaussian { k_sigma: k as f32 }),
                &mut m,
            );
            let (m2, m4) = truncated_normal_even_moments(f64::from(k as f32));
            assert!((m[0] - 1.0).abs() < 1e-14);
            // The closed form cancels for small k (σ⁴ = 1/k⁴ multiplies an
            // O(1) difference), hence the k-dependent tolerance.
            let tolerance = 1e-13 * (1.0 + 1.0 / (k * k * k * k));
            assert!((m[2] - (2.0 * m2 - 1.0)).abs() < tolerance, "k = {k}: T2");
            assert!(
                (m[4] - (8.0 * m4 - 8.0 * m2 + 1.0)).abs() < tolerance,
                "k = {k}: T4"
            );
            assert!(m.iter().skip(1).step_by(2).all(|&v| v == 0.0));
            assert!(m.iter().all(|v| v.abs() <= 1.0 + 1e-14));
        }
    }

    /// Regression: with a slice of more than 65 entries the truncated
    /// Gaussian's moments all came out 0 (the scratch basis was cut to
    /// nothing). Every moment of every measure, up to the highest a table
    /// can need, against an independent quadrature: the composite Simpson
    /// rule on t = cos θ (smooth integrand), 20,001 points.
    #[test]
    fn every_moment_up_to_the_largest_matches_an_independent_quadrature() {
        fn simpson(f: impl Fn(f64) -> f64) -> f64 {
            let n = 20_000;
            let h = core::f64::consts::PI / f64::from(n);
            (0..=n)
                .map(|i| {
                    let w = if i == 0 || i == n {
                        1.0
                    } else if i % 2 == 1 {
                        4.0
                    } else {
                        2.0
                    };
                    w * f(f64::from(i) * h)
                })
                .sum::<f64>()
                * h
                / 3.0
        }
        for (measure, density) in [
            (
                Measure::Uniform,
                std::boxed::Box::new(|_: f64| 0.5) as std::boxed::Box<dyn Fn(f64) -> f64>,
            ),
            (
                Measure::TruncatedGaussian { k_sigma: 3.0 },
                std::boxed::Box::new(|t: f64| (-4.5 * t * t).exp()),
            ),
        ] {
            let mut m = [0.0f64; MOMENT_LEN];
            chebyshev_moments(Marginal::Measure(measure), &mut m);
            // ∫ T_n(t) ρ(t) dt with t = cos θ: T_n = cos nθ, dt = sin θ dθ.
            let norm = simpson(|theta| density(theta.cos()) * theta.sin());
            for (n, &value) in m.iter().enumerate() {
                let exact =
                    simpson(|theta| (n as f64 * theta).cos() * density(theta.cos()) * theta.sin())
                        / norm;
                assert!(
                    (value - exact).abs() < 1e-9,
                    "{measure:?}: moment {n} = {value}, quadrature {exact}"
                );
            }
            assert!(
                m[MOMENT_LEN - 1] != 0.0,
                "{measure:?}: the last moment is not computed"
            );
        }
    }

    #[test]
    fn inverse_cdfs_invert_the_cdfs() {
        for step in 0..=1000 {
            let u = f64::from(step) / 1000.0;
            let t = inverse_cdf(Measure::Uniform, u);
            assert!(((t + 1.0) / 2.0 - u).abs() < 1e-15);
            let t = inverse_cdf(Measure::Arcsine, u);
            let cdf = 0.5 + libm::asin(t) / core::f64::consts::PI;
            assert!((cdf - u).abs() < 1e-12, "arcsine at {u}");
            for k in [1.0f32, 3.0, 6.0] {
                let k64 = f64::from(k);
                let t = inverse_cdf(Measure::TruncatedGaussian { k_sigma: k }, u);
                let phi = |z: f64| 0.5 * libm::erfc(-z / core::f64::consts::SQRT_2);
                let cdf = (phi(k64 * t) - phi(-k64)) / (phi(k64) - phi(-k64));
                assert!((cdf - u).abs() < 1e-12, "k = {k} at u = {u}: {cdf}");
            }
        }
        // Quantile of the (barely truncated) normal: Φ⁻¹(0.975) = 1.959963984540054.
        let k = 6.0f32;
        let phi = |z: f64| 0.5 * libm::erfc(-z / core::f64::consts::SQRT_2);
        let lo = phi(-6.0);
        let u = (0.975 - lo) / (1.0 - 2.0 * lo);
        let z = inverse_cdf(Measure::TruncatedGaussian { k_sigma: k }, u) * 6.0;
        assert!((z - 1.959963984540054).abs() < 1e-11);
        // f32 agrees with f64 to single precision.
        for step in 1..100 {
            let u = step as f32 / 100.0;
            let single = inverse_cdf(Measure::TruncatedGaussian { k_sigma: 3.0 }, u);
            let double = inverse_cdf(Measure::TruncatedGaussian { k_sigma: 3.0 }, f64::from(u));
            assert!((f64::from(single) - double).abs() < 1e-5);
        }
    }

    #[test]
    fn the_gauss_legendre_table_is_the_computed_rule() {
        let rule: std::vec::Vec<(f64, f64)> = GaussLegendre::new(GAUSS_LEGENDRE_NODES).collect();
        for (i, &(node, weight)) in GAUSS_LEGENDRE_128.iter().enumerate() {
            let (x, w) = rule[2 * i];
            assert!((x - node).abs() < 1e-15, "node {i}: {x} against {node}");
            assert!(
                (w - weight).abs() < 1e-15,
                "weight {i}: {w} against {weight}"
            );
            assert_eq!(rule[2 * i + 1], (-x, w));
        }
    }

    #[test]
    fn the_fast_f32_sample_map_is_the_inverse_cdf_to_single_precision() {
        for measure in [
            Measure::Uniform,
            Measure::Arcsine,
            Measure::TruncatedGaussian { k_sigma: 1.0 },
            Measure::TruncatedGaussian { k_sigma: 3.0 },
            Measure::TruncatedGaussian { k_sigma: 6.0 },
        ] {
            let map = SampleMap::new(measure);
            let mut worst = 0.0f64;
            for step in 0..=20_000 {
                let u = step as f32 / 20_000.0;
                let fast = f64::from(map.apply(u));
                let exact = inverse_cdf(measure, f64::from(u));
                worst = worst.max((fast - exact).abs());
            }
            // A few f32 ulps of t (|t| ≤ 1), 4e-7 at the Gaussian tails.
            assert!(worst < 1e-6, "{measure:?}: worst {worst:e}");
        }
        // The normal quantile itself, against Newton in f64, far into the
        // tails.
        for exponent in 1..=30 {
            let p = 0.5f64.powi(exponent);
            let fast = f64::from(normal_quantile_ppnd7(p as f32, libm::sqrtf, libm::logf));
            let exact = inverse_normal_lower(p, 40.0);
            assert!(
                (fast - exact).abs() < 2e-6 * exact.abs().max(1.0),
                "p = {p:e}: {fast} against {exact}"
            );
        }
    }

    #[test]
    fn a_tabulated_map_is_the_map_bit_for_bit() {
        let gaussian = Measure::TruncatedGaussian { k_sigma: 3.0 };
        let narrow = Measure::TruncatedGaussian { k_sigma: 1.0 };
        for samples in [64u16, 100, 256, 512, 1000, 1024] {
            let maps = [
                SampleMap::new(gaussian),
                SampleMap::new(Measure::Uniform),
                SampleMap::new(Measure::Arcsine),
                SampleMap::new(gaussian),
                SampleMap::new(narrow),
            ];
            let mut table = QuantileTable::new();
            table.build(&maps, samples);
            let grid_bits = 32 - u32::from(samples - 1).leading_zeros();
            let len = 1u32 << grid_bits;
            // Uniform stays direct; the rest is tabulated while it fits
            // (the shared Gaussian once).
            assert!(!table.is_tabulated(1));
            assert!(table.is_tabulated(0) && table.is_tabulated(3));
            assert_eq!(
                table.is_tabulated(2),
                2 * len as usize <= QUANTILE_TABLE_LEN
            );
            assert_eq!(
                table.is_tabulated(4),
                3 * len as usize <= QUANTILE_TABLE_LEN
            );
            for (position, map) in maps.iter().enumerate() {
                for i in 0..len {
                    let bits = i << (32 - grid_bits);
                    let direct = map.apply(crate::sobol::Sobol::unit_f32(bits));
                    assert_eq!(
                        table.apply(position, map, bits).to_bits(),
                        direct.to_bits(),
                        "{samples} samples, input {position}, point {i}"
                    );
                    let mut lanes = [[0.0f32; 2]; 5];
                    let all_bits = [[bits ^ 1, bits]; 5];
                    table.apply_lanes(&maps, &all_bits, &mut lanes);
                    assert_eq!(lanes[position][1].to_bits(), direct.to_bits());
                    let off_direct = map.apply(crate::sobol::Sobol::unit_f32(bits ^ 1));
                    assert_eq!(lanes[position][0].to_bits(), off_direct.to_bits());
                    // Off the grid: mapped directly.
                    let off = bits | 1;
                    let direct = map.apply(crate::sobol::Sobol::unit_f32(off));
                    assert_eq!(table.apply(position, map, off).to_bits(), direct.to_bits());
                }
            }
        }
        // More points than the table holds: every input direct, the same
        // numbers.
        let maps = [SampleMap::new(gaussian)];
        let mut table = QuantileTable::new();
        table.build(&maps, 4096);
        assert!(!table.is_tabulated(0));
        assert_eq!(
            table.apply(0, &maps[0], 0x1234_5000).to_bits(),
            maps[0]
                .apply(crate::sobol::Sobol::unit_f32(0x1234_5000))
                .to_bits()
        );
    }
}
