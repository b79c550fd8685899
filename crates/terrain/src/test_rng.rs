//! The tests' small deterministic generator (a 64-bit LCG), so that random inputs follow from
//! a seed without a dependency.

/// Uniform numbers in [0, 1) from `seed`: each call advances the LCG and returns its top 53 bits.
pub(crate) fn unit(mut state: u64) -> impl FnMut() -> f64 {
    move || {
        state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (state >> 11) as f64 / (1u64 << 53) as f64
    }
}
