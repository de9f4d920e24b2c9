//! Seed derivation: every random stream of a run is a pure function of the run's
//! seed and a label (trial index, module id), so results never depend on the
//! order work is scheduled in.

/// SplitMix64's finaliser over `seed` combined with `label`: well spread, cheap.
pub fn mix(seed: u64, label: u64) -> u64 {
    let mut z = seed ^ label.wrapping_mul(0x9E37_79B9_7F4A_7C15);
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// A module's random stream: a pure function of the run seed and the module id.
pub fn module_rng(seed: u64, id: u32) -> rand_pcg::Pcg64Mcg {
    use rand::SeedableRng;
    rand_pcg::Pcg64Mcg::seed_from_u64(mix(seed, 0x6d6f_6475_6c65 ^ id as u64))
}

/// The seed of trial `k` of an evaluation seeded with `seed`.
pub fn trial_seed(seed: u64, k: u32) -> u64 {
    mix(seed, 0x7472_6961_6c00 | k as u64)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn labels_give_different_streams() {
        assert_ne!(mix(1, 0), mix(1, 1));
        assert_ne!(mix(1, 0), mix(2, 0));
        assert_eq!(trial_seed(9, 3), trial_seed(9, 3));
    }
}
