//! Cryptomatte (Psyop's open specification, v1.2.0): id mattes from names.
//!
//! A name's id is its MurmurHash3 (x86, 32-bit, seed 0), stored in a float32 channel
//! with the exponent kept away from 0 and 255 so the float is never a denormal, an
//! infinity or a NaN. Each layer (`CryptoObject`, `CryptoMaterial`) stores its ranks
//! in RGBA channel sets `<layer>00`, `<layer>01`, …, each holding two (id, coverage)
//! pairs, and describes itself in the header under `cryptomatte/<key>/`, the key being
//! the first 7 hex digits of the layer name's hash.

use murmur3::murmur3_32_of_slice;

/// Ranks stored per layer (Cryptomatte's usual "level 6"): three RGBA sets.
pub const RANKS: usize = 6;

/// The 32-bit MurmurHash3 of a name.
pub fn hash(name: &str) -> u32 {
    murmur3_32_of_slice(name.as_bytes(), 0)
}

/// A hash as the float the pixels store (the specification's `uint32_to_float32`).
pub fn id_float(h: u32) -> f32 {
    let mantissa = h & ((1 << 23) - 1);
    let exponent = ((h >> 23) & 0xff).clamp(1, 254);
    let sign = h >> 31;
    f32::from_bits((sign << 31) | (exponent << 23) | mantissa)
}

/// The header key of a layer: `cryptomatte/<first 7 hex digits of its hash>`.
pub fn key(layer: &str) -> String {
    format!("cryptomatte/{}", &format!("{:08x}", hash(layer))[..7])
}

/// The manifest: a JSON object from each name to its hash in 8 hex digits, names
/// sorted, each name once.
pub fn manifest(names: &[String]) -> String {
    let mut sorted: Vec<&String> = names.iter().collect();
    sorted.sort();
    sorted.dedup();
    let map: serde_json::Map<String, serde_json::Value> = sorted
        .into_iter()
        .map(|n| (n.clone(), serde_json::Value::String(format!("{:08x}", hash(n)))))
        .collect();
    serde_json::Value::Object(map).to_string()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Published MurmurHash3_x86_32 values (seed 0), and the float conversion's
    /// guarantees.
    #[test]
    fn hashes_and_floats() {
        assert_eq!(hash(""), 0);
        assert_eq!(hash("hello"), 0x248b_fa47);
        for h in [0u32, 0x7f80_0000, 0xffff_ffff, 0x0000_0001, 0x8000_0000] {
            let f = id_float(h);
            assert!(f.is_normal(), "{h:08x} -> {f}");
        }
        // An id whose exponent is ordinary is its own bits.
        assert_eq!(id_float(0x3f80_0000), 1.0);
    }
}
