//! FNV-1a, the 64-bit hash behind noise seeds and the fingerprints that tie a
//! result line to its scene and settings: stable across platforms and
//! versions of Rust, which `std`'s hasher does not promise.

/// FNV-1a's starting state.
pub const FNV_OFFSET: u64 = 0xcbf2_9ce4_8422_2325;

/// `h` with `bytes` folded in.
pub fn fnv1a(mut h: u64, bytes: &[u8]) -> u64 {
    for &b in bytes {
        h = (h ^ b as u64).wrapping_mul(0x0100_0000_01b3);
    }
    h
}

/// The hash of `bytes` as 16 hex digits.
pub fn hex_digest(bytes: &[u8]) -> String {
    format!("{:016x}", fnv1a(FNV_OFFSET, bytes))
}
