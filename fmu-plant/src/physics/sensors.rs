//! Seeded, counter-based Gaussian sensor noise.
//!
//! A measured signal is the true one plus `σ · n_k`, with n_k a standard normal sample
//! drawn once per sample period. Rather than a stateful generator, the k-th sample of a
//! channel is a pure function of `(seed, channel, k)`: the bits come from hashing the
//! triple with the SplitMix64 finaliser (a bijective 64-bit mixer with full avalanche),
//! and two such uniforms become one normal by the Box–Muller transform,
//!
//! ```text
//! n = sqrt(−2 ln u_1) · cos(2π u_2),    u_1 ∈ (0, 1], u_2 ∈ [0, 1).
//! ```
//!
//! So a run's noise does not depend on the communication step or on how often the
//! outputs are read, and the only "noise state" to save and restore is the time.

use std::f64::consts::TAU;

/// SplitMix64's increment (2⁶⁴ / golden ratio), used to separate the hashed words.
const GOLDEN: u64 = 0x9E37_79B9_7F4A_7C15;

/// The SplitMix64 output function: a bijective mixer of a 64-bit word.
fn mix64(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// 64 well-mixed bits for `(seed, channel, index, lane)`.
///
/// Each word is folded in through a full mix, so neighbouring indices, channels and seeds
/// give unrelated outputs.
fn hash(seed: u64, channel: u32, index: u64, lane: u64) -> u64 {
    let mut h = mix64(seed.wrapping_add(GOLDEN));
    h = mix64(h ^ (u64::from(channel).wrapping_add(1)).wrapping_mul(GOLDEN));
    h = mix64(h ^ index.wrapping_mul(GOLDEN).wrapping_add(lane));
    mix64(h.wrapping_add(lane.wrapping_mul(GOLDEN)))
}

/// The top 53 bits of `bits` as a uniform in [0, 1).
fn unit_interval(bits: u64) -> f64 {
    (bits >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
}

/// Standard-normal sample number `sample_index` of channel `channel` for seed `seed`.
pub fn gaussian_noise(seed: u64, channel: u32, sample_index: u64) -> f64 {
    // 1 − u lies in (0, 1], so the logarithm is finite.
    let u1 = 1.0 - unit_interval(hash(seed, channel, sample_index, 0));
    let u2 = unit_interval(hash(seed, channel, sample_index, 1));
    (-2.0 * u1.ln()).sqrt() * (TAU * u2).cos()
}
