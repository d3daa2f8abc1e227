//! Counter-based random numbers: each (seed, pixel, sample, dimension) value is a pure hash, so
//! renders are bit-identical whatever the thread count, tiling or split of the sample range.

use glam::Vec2;

/// splitmix64's finaliser (Stafford's "Mix13"): a bijection on u64 with full avalanche.
#[inline]
pub fn mix64(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// Hash of a word sequence: each word is folded in through [`mix64`] after a golden-ratio step,
/// so that neither zero words nor permutations collide trivially.
#[inline]
pub fn hash(words: &[u64]) -> u64 {
    let mut h = 0x6a09_e667_f3bc_c909_u64; // √2 fraction bits: a nonzero start
    for &w in words {
        h = mix64(h.wrapping_add(0x9e37_79b9_7f4a_7c15) ^ w);
    }
    h
}

/// 2^-24: a u32's 24 high bits scaled by it give every f32 multiple of 2^-24 in [0, 1), never 1.
const INV_2_24: f32 = 1.0 / 16_777_216.0;

/// Uniform numbers for one (pixel, sample) path: the `dimension`-th value is
/// `mix64(key + (dimension + 1)·γ)` (splitmix64 at a counter), independent of any other stream.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SampleStream {
    key: u64,
    dimension: u32,
}

impl SampleStream {
    pub fn new(seed: u64, pixel_x: u32, pixel_y: u32, sample_index: u32) -> Self {
        let pixel = ((pixel_x as u64) << 32) | pixel_y as u64;
        SampleStream {
            key: hash(&[seed, pixel, sample_index as u64]),
            dimension: 0,
        }
    }

    /// How many values have been drawn: the next one is this dimension.
    #[inline]
    pub fn dimension(&self) -> u32 {
        self.dimension
    }

    /// Jump to `dimension` (e.g. to give each bounce a fixed block of dimensions).
    #[inline]
    pub fn set_dimension(&mut self, dimension: u32) {
        self.dimension = dimension;
    }

    #[inline]
    pub fn next_u64(&mut self) -> u64 {
        let c = (self.dimension as u64 + 1).wrapping_mul(0x9e37_79b9_7f4a_7c15);
        self.dimension = self.dimension.wrapping_add(1);
        mix64(self.key.wrapping_add(c))
    }

    #[inline]
    pub fn next_u32(&mut self) -> u32 {
        (self.next_u64() >> 32) as u32
    }

    /// Uniform in [0, 1): 24 high bits × 2^-24, so 1.0 is impossible.
    #[inline]
    pub fn next_f32(&mut self) -> f32 {
        (self.next_u32() >> 8) as f32 * INV_2_24
    }

    #[inline]
    pub fn next_2d(&mut self) -> Vec2 {
        let x = self.next_f32();
        Vec2::new(x, self.next_f32())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn streams_are_deterministic_and_independent_of_order() {
        let a: Vec<f32> = {
            let mut s = SampleStream::new(42, 3, 5, 17);
            (0..64).map(|_| s.next_f32()).collect()
        };
        // Recreating the stream, even after drawing others, gives the same values.
        let mut other = SampleStream::new(42, 5, 3, 17);
        let _ = other.next_2d();
        let mut s = SampleStream::new(42, 3, 5, 17);
        let b: Vec<f32> = (0..64).map(|_| s.next_f32()).collect();
        assert_eq!(a, b);
        // Jumping to a dimension gives that dimension's value.
        let mut j = SampleStream::new(42, 3, 5, 17);
        j.set_dimension(40);
        assert_eq!(j.next_f32(), a[40]);
        assert_eq!(j.dimension(), 41);
    }

    #[test]
    fn neighbouring_streams_differ() {
        let first = |seed, x, y, i| SampleStream::new(seed, x, y, i).next_u64();
        let base = first(1, 10, 10, 0);
        for v in [
            first(2, 10, 10, 0),
            first(1, 11, 10, 0),
            first(1, 10, 11, 0),
            first(1, 10, 10, 1),
        ] {
            assert_ne!(v, base);
        }
        // Swapped pixel coordinates are different pixels.
        assert_ne!(first(1, 1, 2, 0), first(1, 2, 1, 0));
    }

    #[test]
    fn f32_is_in_unit_interval_and_never_one() {
        assert_eq!((u32::MAX >> 8) as f32 * INV_2_24, 1.0 - INV_2_24);
        let mut s = SampleStream::new(0, 0, 0, 0);
        let (mut lo, mut hi) = (1.0f32, 0.0f32);
        for _ in 0..1_000_000 {
            let u = s.next_f32();
            assert!((0.0..1.0).contains(&u));
            lo = lo.min(u);
            hi = hi.max(u);
        }
        assert!(lo < 1e-5 && hi > 1.0 - 1e-5);
    }

    #[test]
    fn values_are_uniform_and_uncorrelated_across_pixels_and_dimensions() {
        // 64-bin histogram over many pixels' first two dimensions, and the lag-1 correlation
        // between a pixel's value and its neighbour's: both at ~5σ tolerances.
        const N: usize = 1 << 20;
        let mut hist = [0u32; 64];
        let (mut sxy, mut sdim) = (0.0f64, 0.0f64);
        for i in 0..N as u32 {
            let (x, y) = (i % 1024, i / 1024);
            let mut s = SampleStream::new(9, x, y, 0);
            let (a, b) = (s.next_f32() as f64, s.next_f32() as f64);
            let n = SampleStream::new(9, x + 1, y, 0).next_f32() as f64;
            hist[(a * 64.0) as usize] += 1;
            sxy += (a - 0.5) * (n - 0.5);
            sdim += (a - 0.5) * (b - 0.5);
        }
        let expected = N as f64 / 64.0;
        let chi2: f64 = hist
            .iter()
            .map(|&h| (h as f64 - expected).powi(2) / expected)
            .sum();
        assert!(chi2 < 130.0, "chi² {chi2} for 63 dof");
        // Var((a−½)(b−½)) = 1/144 for independent uniforms.
        let sigma = (N as f64 / 144.0).sqrt();
        assert!(sxy.abs() < 5.0 * sigma, "pixel correlation sum {sxy}");
        assert!(sdim.abs() < 5.0 * sigma, "dimension correlation sum {sdim}");
    }
}
