//! Per-impact random streams keyed by (run seed, sample index, impact
//! index), so a draw never depends on thread count or evaluation order.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

/// The keys of one random stream: the run's seed, the Monte Carlo (or
/// grid) sample, and the impact within that sample's trajectory (0 for the
/// first touchdown).
///
/// [`rng`](Self::rng) turns the keys and a stream tag into a ChaCha8
/// generator whose 256-bit key is the four 64-bit words
/// `(run_seed, sample_index, impact_index, stream)`, little-endian. ChaCha
/// is a keyed pseudo-random function, so distinct keys give independent
/// streams without any hashing or mixing, and a sample's draws are the same
/// whichever thread computes it and in whatever order.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct DrawKey {
    /// Seed of the whole run (scenario or command line).
    pub run_seed: u64,
    /// Index of the sample (trajectory) within the run.
    pub sample_index: u64,
    /// Index of the impact along the trajectory, from 0.
    pub impact_index: u64,
}

/// Stream tag of the rock perturbation of the surface normal
/// (the ASCII bytes `"rocknorm"`). Other consumers of [`DrawKey`] use their
/// own tags so their draws stay independent of these.
pub const ROCK_NORMAL_STREAM: u64 = u64::from_le_bytes(*b"rocknorm");

impl DrawKey {
    /// Keys for impact `impact_index` of sample `sample_index` in run
    /// `run_seed`.
    pub fn new(run_seed: u64, sample_index: u64, impact_index: u64) -> Self {
        Self {
            run_seed,
            sample_index,
            impact_index,
        }
    }

    /// The generator for these keys and the stream tag `stream`.
    pub fn rng(&self, stream: u64) -> ChaCha8Rng {
        let mut seed = [0_u8; 32];
        let words = [self.run_seed, self.sample_index, self.impact_index, stream];
        for (chunk, word) in seed.chunks_exact_mut(8).zip(words) {
            chunk.copy_from_slice(&word.to_le_bytes());
        }
        ChaCha8Rng::from_seed(seed)
    }
}
