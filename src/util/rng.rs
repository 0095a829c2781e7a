//! The one seeded random generator of the code base: Knuth's MMIX linear congruential
//! generator (multiplier 6364136223846793005, increment 1442695040888963407). Small,
//! allocation-free and deterministic given its seed, so renders, tests and benchmarks
//! that use it are reproducible bit for bit. Not for cryptography, and its low bits are
//! weak: every output below is taken from the high bits.

/// A seeded linear congruential generator; `Copy`, so a state can be saved and replayed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Rng {
    state: u64,
}

impl Rng {
    /// A generator whose first step starts from `seed`.
    pub const fn new(seed: u64) -> Self {
        Self { state: seed }
    }

    /// The next state, all 64 bits.
    pub fn next_u64(&mut self) -> u64 {
        self.state = self
            .state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        self.state
    }

    /// Uniform in [0, 1), with 53 bits of resolution.
    pub fn unit(&mut self) -> f64 {
        unit_of(self.next_u64())
    }

    /// Uniform in [−1, 1).
    pub fn signed_unit(&mut self) -> f64 {
        self.unit() * 2.0 - 1.0
    }

    /// Uniform over 0..n, from the high 31 bits (an index; n ≤ 2³¹ for a near-uniform
    /// choice; 0 for n = 0).
    pub fn below(&mut self, n: usize) -> usize {
        ((self.next_u64() >> 33) % n.max(1) as u64) as usize
    }
}

/// SplitMix64's increment, 2⁶⁴/φ rounded to odd: added to (or multiplied into) an input
/// before [`hash64`] so that nearby inputs land far apart.
pub const GOLDEN_GAMMA: u64 = 0x9E37_79B9_7F4A_7C15;

/// The output mix of SplitMix64 (Steele, Lea & Flood, "Fast splittable pseudorandom number
/// generators", OOPSLA 2014; the constants of Vigna's `splitmix64.c`): a bijection of `u64`
/// whose outputs for nearby inputs look independent. The stateless hash of the code base,
/// for a fixed, platform-independent pseudo-random choice from integer coordinates (the
/// radiation weights of the body modes, the vibrato's per-cycle variation), where a seeded
/// [`Rng`] stream would make the value depend on the order of the calls.
pub const fn hash64(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// The high 53 bits of `bits` as a uniform number in [0, 1).
pub fn unit_of(bits: u64) -> f64 {
    (bits >> 11) as f64 / (1u64 << 53) as f64
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reproducible_and_in_range() {
        let (mut a, mut b) = (Rng::new(12345), Rng::new(12345));
        let mut sum = 0.0;
        for _ in 0..10_000 {
            let u = a.unit();
            assert_eq!(u, b.unit());
            assert!((0.0..1.0).contains(&u));
            sum += u;
        }
        // Mean of 10 000 uniforms: 0.5 ± 0.0029 (1 σ); 5 σ bound.
        assert!(
            (sum / 10_000.0 - 0.5).abs() < 0.015,
            "mean {}",
            sum / 10_000.0
        );
        assert!(Rng::new(1).below(6) < 6);
        assert_ne!(Rng::new(1).next_u64(), Rng::new(2).next_u64());
    }

    /// hash64 is SplitMix64's mix: the first output of Vigna's splitmix64.c from seed 0
    /// (state advanced by the golden gamma once) is 0xE220A8397B1DCDAF.
    #[test]
    fn hash64_is_splitmix64() {
        assert_eq!(hash64(GOLDEN_GAMMA), 0xE220_A839_7B1D_CDAF);
        assert_ne!(hash64(1), hash64(2));
        assert!((0.0..1.0).contains(&unit_of(u64::MAX)));
    }

    /// The stream is MMIX's: the first state from seed 0 is the increment.
    #[test]
    fn mmix_constants() {
        assert_eq!(Rng::new(0).next_u64(), 1442695040888963407);
    }
}
