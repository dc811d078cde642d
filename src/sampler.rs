//! Deterministic random numbers: a counter-based generator keyed by (seed, pixel,
//! sample), so every sample's numbers are the same whatever thread draws them, and a
//! render repeats bit for bit.

/// SplitMix64's output mix (Steele, Lea & Flood, OOPSLA 2014): a bijection on u64
/// with good avalanche.
#[inline]
fn mix(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// A number in [0, 1) that depends only on `key`, for deterministic tie-breaking.
#[inline]
pub fn unit_hash(key: u64) -> f32 {
    (mix(key.wrapping_add(0x9e37_79b9_7f4a_7c15)) >> 40) as f32 * (1.0 / (1u64 << 24) as f32)
}

/// A stream of uniform numbers for one pixel sample.
#[derive(Clone, Debug)]
pub struct SampleRng {
    state: u64,
}

impl SampleRng {
    pub fn new(seed: u64, pixel: u64, sample: u64) -> SampleRng {
        SampleRng {
            state: mix(mix(seed ^ 0x5eed)
                ^ mix(pixel.wrapping_add(0x9e37_79b9))
                ^ sample.wrapping_mul(0x2545_f491_4f6c_dd1d)),
        }
    }

    /// The next number in [0, 1).
    #[inline]
    pub fn uniform(&mut self) -> f32 {
        self.state = self.state.wrapping_add(0x9e37_79b9_7f4a_7c15);
        // 24 random bits: every value is exactly representable and below 1.
        (mix(self.state) >> 40) as f32 * (1.0 / (1u64 << 24) as f32)
    }
}

/// Split `spp` samples into an nx × ny grid of strata, as square as `spp` allows.
pub fn strata(spp: u32) -> (u32, u32) {
    let mut nx = (spp as f64).sqrt() as u32;
    while nx > 1 && !spp.is_multiple_of(nx) {
        nx -= 1;
    }
    let nx = nx.max(1);
    (nx, spp / nx)
}

/// The wavelength jitter of sample `s` of a pixel's `spp`, from its uniform number
/// `u`: `(π(s) + u) / spp`, where π is a random permutation of the samples keyed by
/// (seed, pixel). Each sample gets its own stratum of the jitter range, so a pixel's
/// packets cover it evenly (one packet at spp 1, as before). The permutation keeps the
/// jitter stratum independent of the sample's position stratum in the pixel: without
/// it, sample 0 would always be top-left and short-wavelength, a bias at edges.
#[inline]
pub fn jitter(seed: u64, pixel: u64, s: u32, spp: u32, u: f32) -> f32 {
    if spp <= 1 {
        return u;
    }
    let key = mix(mix(seed ^ 0x007a_11e7) ^ pixel.wrapping_mul(0x9e37_79b9_7f4a_7c15));
    let stratum = permute(s, spp, key);
    ((stratum as f64 + u as f64) / spp as f64).min(1.0 - f64::EPSILON) as f32
}

/// A key for `permute` from a pixel's key and a salt (which light, say).
pub fn pixel_key(seed: u64, pixel: u64, salt: u64) -> u64 {
    mix(mix(seed ^ 0x11_9e7c) ^ pixel.wrapping_mul(0x9e37_79b9_7f4a_7c15) ^ salt.wrapping_mul(0xd1b5_4a32_d192_ed03))
}

/// A keyed random permutation of 0..n, evaluated at `i` without tables: a bijection
/// of the smallest power-of-two range holding n (rounds of xor with a key, odd
/// multiplication and an xor-shift, each invertible there), walked until it lands
/// below n ("cycle walking", which keeps it a bijection of 0..n).
pub fn permute(i: u32, n: u32, key: u64) -> u32 {
    let bits = 32 - (n - 1).leading_zeros();
    let mask = (1u64 << bits) - 1;
    let shift = bits.div_ceil(2).max(1);
    let mut x = i as u64;
    loop {
        for round in 0..3u64 {
            let k = mix(key.wrapping_add(round));
            x = (x ^ (k & mask)) & mask;
            x = x.wrapping_mul(k | 1) & mask;
            x ^= x >> shift;
        }
        if x < n as u64 {
            return x as u32;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn permutations_are_bijections() {
        for n in [1u32, 2, 3, 5, 16, 17, 100, 1000] {
            for key in 0..20u64 {
                let mut seen = vec![false; n as usize];
                for i in 0..n {
                    let p = permute(i, n, mix(key)) as usize;
                    assert!(!seen[p], "n = {n}, key = {key}");
                    seen[p] = true;
                }
            }
        }
    }

    #[test]
    fn one_sample_keeps_its_number() {
        assert_eq!(jitter(3, 7, 0, 1, 0.123), 0.123);
    }

    #[test]
    fn a_pixels_jitters_fill_every_stratum() {
        let spp = 16;
        let mut strata: Vec<u32> = (0..spp)
            .map(|s| (jitter(1, 42, s, spp, 0.5) * spp as f32) as u32)
            .collect();
        strata.sort();
        assert_eq!(strata, (0..spp).collect::<Vec<_>>());
    }
}
