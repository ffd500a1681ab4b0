//! Seed derivation: one documented rule for every tool.
//!
//! A run seed is split into independent streams (per realization, per lattice plane, per work
//! item) with [`derive`]; each stream drives a `rand_pcg::Pcg64Mcg` seeded with
//! `seed_from_u64`. Because streams are tied to work items, not to threads, outputs are
//! byte-identical for any thread count.

/// SplitMix64 finaliser (Steele, Lea & Flood 2014): a bijective 64-bit mixer.
#[inline]
pub fn splitmix64(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// The seed of sub-stream `stream` of `base`: `splitmix64(base ^ splitmix64(stream))`.
#[inline]
pub fn derive(base: u64, stream: u64) -> u64 {
    splitmix64(base ^ splitmix64(stream))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn golden_values() {
        // Guards the documented derivation: changing it changes every seeded output.
        assert_eq!(splitmix64(0), 0xE220_A839_7B1D_CDAF);
        assert_eq!(derive(42, 0), splitmix64(42 ^ splitmix64(0)));
        assert_ne!(derive(42, 0), derive(42, 1));
        assert_ne!(derive(42, 0), derive(43, 0));
    }
}
