//! Counter-based derivation of independent RNG seeds from a master seed and indices.
//!
//! Every random stream of a study is identified by a purpose tag and a tuple of indices
//! (run, generation, individual, trial, …). Its seed is a pure function of the master seed
//! and that tuple, so results never depend on the order or the thread in which evaluations
//! run.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

/// SplitMix64 finaliser: a bijective 64-bit mix with good avalanche.
#[inline]
fn mix(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// What a random stream is for; part of its identity.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(u64)]
pub enum Purpose {
    /// Initial population of a run.
    Init = 1,
    /// Selection and mutation producing a generation.
    Breed = 2,
    /// Initial conditions (placements) shared by a generation or a post-evaluation trial.
    Conditions = 3,
    /// Sensor noise of one evaluation.
    Noise = 4,
}

/// The seed of the stream (`purpose`, `indices`) under `master`.
pub fn derive(master: u64, purpose: Purpose, indices: &[u64]) -> u64 {
    let mut h = mix(master ^ mix(purpose as u64));
    for (k, &i) in indices.iter().enumerate() {
        h = mix(h ^ mix(i.wrapping_add((k as u64 + 1) << 56)));
    }
    h
}

/// Stable 64-bit FNV-1a hash of a byte sequence (names, genomes and configurations that
/// identify a stream or a setup; independent of platform and Rust version).
pub fn fnv1a(bytes: impl IntoIterator<Item = u8>) -> u64 {
    fnv1a_extend(FNV1A_START, bytes)
}

/// The FNV-1a hash of no bytes (the start of a streamed hash).
pub const FNV1A_START: u64 = 0xcbf2_9ce4_8422_2325;

/// Continues an FNV-1a hash `h` with more bytes: `fnv1a_extend(fnv1a(a), b) == fnv1a(a ++ b)`
/// (for files that grow by appending).
pub fn fnv1a_extend(h: u64, bytes: impl IntoIterator<Item = u8>) -> u64 {
    bytes
        .into_iter()
        .fold(h, |h, b| (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3))
}

/// A ChaCha8 RNG for the stream (`purpose`, `indices`) under `master`.
pub fn rng(master: u64, purpose: Purpose, indices: &[u64]) -> ChaCha8Rng {
    ChaCha8Rng::seed_from_u64(derive(master, purpose, indices))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn streams_differ_by_every_index_and_purpose() {
        let a = derive(1, Purpose::Noise, &[0, 1, 2, 3]);
        assert_ne!(a, derive(2, Purpose::Noise, &[0, 1, 2, 3]));
        assert_ne!(a, derive(1, Purpose::Conditions, &[0, 1, 2, 3]));
        assert_ne!(a, derive(1, Purpose::Noise, &[1, 0, 2, 3]));
        assert_ne!(a, derive(1, Purpose::Noise, &[0, 1, 2]));
        assert_eq!(a, derive(1, Purpose::Noise, &[0, 1, 2, 3]));
    }
}
