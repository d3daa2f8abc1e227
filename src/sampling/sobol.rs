//! Per-sample uniform numbers: the independent hashed stream, or Owen-scrambled Sobol points
//! padded per dimension pair (Burley 2020, through the `sobol_burley` crate).
//!
//! Both are pure functions of (seed, pixel, sample index, dimension), so neither depends on the
//! total spp: `--time`, resume, `converge`'s prefix curves, `--part` sample ranges and a
//! target-error stop see the same values for a sample whatever else is rendered.
//!
//! Sobol dimension layout (fixed, whatever the strategy; see [`bounce_dimension`]):
//!
//! | dimensions        | use                                            |
//! |-------------------|------------------------------------------------|
//! | 0, 1              | pixel jitter (2-D)                             |
//! | 2 + 7b + 0        | bounce b: light choice (1-D)                   |
//! | 2 + 7b + 1, 2     | bounce b: point on the light (2-D)             |
//! | 2 + 7b + 3        | bounce b: BSDF lobe (1-D)                      |
//! | 2 + 7b + 4, 5     | bounce b: BSDF direction (2-D)                 |
//! | 2 + 7b + 6        | bounce b: Russian roulette (1-D)               |
//!
//! for bounces b < [`SOBOL_BOUNCES`], and the thin lens's aperture point (2-D) at
//! [`LENS_DIMENSION`], read without moving the path's position ([`Sampler::lens_2d`]). Each 2-D entry is the first two dimensions of the Sobol
//! sequence (a (0, 2)-sequence: every power-of-two prefix, and every aligned power-of-two block,
//! stratifies all 2-D elementary intervals) and each 1-D entry its first dimension, with its own
//! Owen scramble and its own index shuffle, seeded by (seed, pixel, dimension): "padding", so
//! that entries are independent of each other and of other pixels. Dimensions past the table,
//! and every dimension of sample indices ≥ [`SOBOL_MAX_SAMPLES`], come from the independent
//! stream ([`SampleStream`]) at the same dimension.
//!
//! The independent sampler draws exactly today's stream in today's order (it ignores
//! [`Sampler::start_bounce`]), so its images are unchanged bit for bit.

use clap::ValueEnum;
use glam::Vec2;
use serde::{Deserialize, Serialize};

use sobol_burley::parts::{hash as hash32, owen_scramble_rev, u32_to_f32_norm};

use super::rng::{SampleStream, hash, mix64};

/// Which numbers a render's samples use (`render.sampler`, `--sampler`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize, ValueEnum)]
#[serde(rename_all = "snake_case")]
pub enum SamplerKind {
    /// Independent uniform numbers from a counter-based hash.
    Independent,
    /// Owen-scrambled Sobol, padded per dimension pair: the default (README, "Samplers").
    #[default]
    Sobol,
}

impl SamplerKind {
    pub fn name(self) -> &'static str {
        match self {
            SamplerKind::Independent => "independent",
            SamplerKind::Sobol => "sobol",
        }
    }
}

/// Dimensions of the pixel jitter, before the first bounce.
pub const PIXEL_DIMENSIONS: u32 = 2;
/// Dimensions one bounce uses: light choice 1, light 2, lobe 1, direction 2, roulette 1.
pub const BOUNCE_DIMENSIONS: u32 = 7;
/// Bounces covered by the Sobol table; later bounces use the independent stream.
pub const SOBOL_BOUNCES: u32 = 16;
/// Dimensions covered by the Sobol table.
pub const SOBOL_DIMENSIONS: u32 = PIXEL_DIMENSIONS + BOUNCE_DIMENSIONS * SOBOL_BOUNCES;
/// `sobol_burley` indexes at most 2^16 samples; later samples use the independent stream.
pub const SOBOL_MAX_SAMPLES: u32 = 1 << 16;

/// The thin-lens aperture entry: a fixed 2-D entry far past any bounce's dimensions (a Sobol
/// pair with its own scramble; the independent stream's value at this dimension).
pub const LENS_DIMENSION: u32 = 0xFFFF_0000;

/// "sobol" in ASCII: keeps the Sobol scramble keys apart from the independent stream's keys.
const SOBOL_TAG: u64 = 0x736f_626f_6c00;

/// First dimension of bounce `b` in the table above.
#[inline]
pub fn bounce_dimension(b: u32) -> u32 {
    PIXEL_DIMENSIONS.saturating_add(BOUNCE_DIMENSIONS.saturating_mul(b))
}

/// The uniform numbers of one (pixel, sample) path.
#[derive(Clone, Copy, Debug)]
pub struct Sampler {
    stream: SampleStream,
    sobol: Option<SobolState>,
}

#[derive(Clone, Copy, Debug)]
struct SobolState {
    /// Per-pixel key (independent of the sample index: one scrambled sequence per pixel).
    key: u64,
    index: u32,
    dimension: u32,
}

impl Sampler {
    pub fn new(kind: SamplerKind, seed: u64, pixel_x: u32, pixel_y: u32, index: u32) -> Self {
        let stream = SampleStream::new(seed, pixel_x, pixel_y, index);
        let sobol = (kind == SamplerKind::Sobol && index < SOBOL_MAX_SAMPLES).then(|| {
            let pixel = ((pixel_x as u64) << 32) | pixel_y as u64;
            SobolState {
                key: hash(&[SOBOL_TAG, seed, pixel]),
                index,
                dimension: 0,
            }
        });
        Sampler { stream, sobol }
    }

    /// The next dimension to be drawn.
    pub fn dimension(&self) -> u32 {
        match &self.sobol {
            Some(s) => s.dimension,
            None => self.stream.dimension(),
        }
    }

    /// Moves to the first dimension of bounce `b` (Sobol only: the independent sampler keeps
    /// drawing its stream in order, as it always has).
    #[inline]
    pub fn start_bounce(&mut self, b: u32) {
        if let Some(s) = &mut self.sobol {
            s.dimension = bounce_dimension(b);
        }
    }

    /// Moves past `n` dimensions without computing them: the values drawn after are those
    /// that drawing `n` would have left (both samplers are pure functions of the dimension).
    #[inline]
    pub fn skip(&mut self, n: u32) {
        match &mut self.sobol {
            Some(s) => s.dimension = s.dimension.saturating_add(n),
            None => {
                let d = self.stream.dimension().wrapping_add(n);
                self.stream.set_dimension(d);
            }
        }
    }

    #[inline]
    pub fn next_f32(&mut self) -> f32 {
        match self.sobol_seed(1) {
            Some((index, seed)) => sobol_1d(index, seed),
            None => self.stream.next_f32(),
        }
    }

    #[inline]
    pub fn next_2d(&mut self) -> Vec2 {
        match self.sobol_seed(2) {
            Some((index, seed)) => sobol_2d(index, seed),
            None => self.stream.next_2d(),
        }
    }

    /// The 2-D aperture sample of a thin lens, at [`LENS_DIMENSION`] whatever has been drawn;
    /// the path's next dimension is unchanged, so a lens leaves the rest of the path's numbers
    /// as they are without it.
    #[inline]
    pub fn lens_2d(&self) -> Vec2 {
        if let Some(s) = &self.sobol {
            return sobol_2d(s.index, entry_seed(s.key, LENS_DIMENSION));
        }
        let mut lens = self.stream;
        lens.set_dimension(LENS_DIMENSION);
        lens.next_2d()
    }

    /// Takes `width` dimensions: `Some((index, scramble seed))` inside the Sobol table, else
    /// `None` with the fallback stream positioned at the same dimension.
    #[inline]
    fn sobol_seed(&mut self, width: u32) -> Option<(u32, u32)> {
        let s = self.sobol.as_mut()?;
        let d = s.dimension;
        s.dimension = d.saturating_add(width);
        if d.saturating_add(width) <= SOBOL_DIMENSIONS {
            Some((s.index, entry_seed(s.key, d)))
        } else {
            self.stream.set_dimension(d);
            None
        }
    }
}

/// `sobol_burley::sample(index, 0, seed)`, bit for bit, without the crate's loop over the
/// index bits: in its bit-reversed form Sobol's dimension 0 is the (shuffled) index itself.
/// The loop's trip count is random, so its exit mispredicts on most calls; on the Veach scene
/// the two sampler calls were 15 % of the render thread.
#[inline]
fn sobol_1d(index: u32, seed: u32) -> f32 {
    let rev = shuffled_rev_index(index, seed);
    let x = owen_scramble_rev(dimension0_rev(rev), hash32(scramble_seed(seed, 0)));
    u32_to_f32_norm(x.reverse_bits())
}

/// `sobol_burley::sample(index, 0 and 1, seed)`, bit for bit: dimension 0 as in
/// [`sobol_1d`], dimension 1 from two byte tables (Sobol's map is linear over GF(2) in the
/// index bits, so the XOR of the bytes' images is the image of the index).
#[inline]
fn sobol_2d(index: u32, seed: u32) -> Vec2 {
    let rev = shuffled_rev_index(index, seed);
    let d1 =
        DIMENSION1_REV[0][(rev >> 24) as usize] ^ DIMENSION1_REV[1][(rev >> 16) as usize & 0xff];
    let x = owen_scramble_rev(dimension0_rev(rev), hash32(scramble_seed(seed, 0)));
    let y = owen_scramble_rev(d1, hash32(scramble_seed(seed, 1)));
    Vec2::new(
        u32_to_f32_norm(x.reverse_bits()),
        u32_to_f32_norm(y.reverse_bits()),
    )
}

/// The crate's index shuffle (a nested uniform scramble of the index), bit-reversed.
#[inline]
fn shuffled_rev_index(index: u32, seed: u32) -> u32 {
    debug_assert!(index < SOBOL_MAX_SAMPLES);
    owen_scramble_rev(index.reverse_bits(), hash32(seed ^ 0x79c6_8e4a))
}

/// Sobol dimension 0 of a bit-reversed index, bit-reversed (the crate reads its top 16 bits).
#[inline]
fn dimension0_rev(rev: u32) -> u32 {
    (rev & 0xffff_0000).reverse_bits()
}

/// The crate's per-dimension scramble key (dimensions 0–3 share `dimension >> 2` = 0).
#[inline]
fn scramble_seed(seed: u32, dimension: usize) -> u32 {
    const KEYS: [u32; 2] = [0x912f_69ba, 0x174f_18ab];
    seed.wrapping_mul(0x9c8f_2d3b) ^ KEYS[dimension]
}

/// Sobol dimension 1 in the crate's bit-reversed form, for the top byte (index bits 0–7) and
/// the next (bits 8–15) of a bit-reversed index. Its direction numbers are the rows of
/// Pascal's triangle mod 2: v₀ = 1, vₖ = vₖ₋₁ ⊕ (vₖ₋₁ ≪ 1).
static DIMENSION1_REV: [[u32; 256]; 2] = dimension1_tables();

const fn dimension1_tables() -> [[u32; 256]; 2] {
    let mut v = [0u32; 16];
    v[0] = 1;
    let mut k = 1;
    while k < 16 {
        v[k] = v[k - 1] ^ (v[k - 1] << 1);
        k += 1;
    }
    let mut t = [[0u32; 256]; 2];
    let mut half = 0;
    while half < 2 {
        let mut b = 0;
        while b < 256 {
            // Bit 7 of the byte is the first of its eight index bits.
            let mut acc = 0;
            let mut j = 0;
            while j < 8 {
                if b & (0x80 >> j) != 0 {
                    acc ^= v[half * 8 + j];
                }
                j += 1;
            }
            t[half][b] = acc;
            b += 1;
        }
        half += 1;
    }
    t
}

/// The Owen-scramble seed of the table entry at dimension `d` of the pixel keyed `key`.
#[inline]
fn entry_seed(key: u64, d: u32) -> u32 {
    let z = mix64(key.wrapping_add((d as u64 + 1).wrapping_mul(0x9e37_79b9_7f4a_7c15)));
    (z >> 32) as u32
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Points of dimensions `dim`, `dim + 1` for samples `first..first + n` of one pixel.
    fn points(seed: u64, dim: u32, first: u32, n: u32) -> Vec<Vec2> {
        (first..first + n)
            .map(|i| {
                let mut s = Sampler::new(SamplerKind::Sobol, seed, 3, 7, i);
                for _ in 0..dim {
                    s.next_f32();
                }
                s.next_2d()
            })
            .collect()
    }

    /// Every elementary interval of area 1/n (2^a × 2^(m−a) cells) holds exactly one point.
    fn assert_elementary_intervals(pts: &[Vec2], what: &str) {
        let n = pts.len();
        let m = n.trailing_zeros();
        assert!(n.is_power_of_two());
        for a in 0..=m {
            let (nx, ny) = (1usize << a, 1usize << (m - a));
            let mut seen = vec![false; n];
            for p in pts {
                let (cx, cy) = ((p.x * nx as f32) as usize, (p.y * ny as f32) as usize);
                let c = cy * nx + cx;
                assert!(
                    !seen[c],
                    "{what}: n {n}, cells {nx}×{ny}: two points in cell {c}"
                );
                seen[c] = true;
            }
        }
    }

    #[test]
    fn pairs_stratify_every_elementary_interval() {
        for seed in [0, 1, 77] {
            // The pixel pair, and bounce 0's light and direction pairs, and bounce 3's.
            for dim in [0, 3, 6, bounce_dimension(3) + 1, bounce_dimension(3) + 4] {
                for m in 0..=10 {
                    let pts = points(seed, dim, 0, 1 << m);
                    assert_elementary_intervals(&pts, &format!("seed {seed} dims {dim}"));
                }
                // An aligned block (a `--part` sample range) is a net too.
                assert_elementary_intervals(&points(seed, dim, 256, 256), "block 256..512");
            }
        }
    }

    #[test]
    fn the_lens_entry_stratifies_and_leaves_the_path_dimension_alone() {
        for kind in [SamplerKind::Sobol, SamplerKind::Independent] {
            let mut a = Sampler::new(kind, 3, 5, 6, 21);
            a.next_2d();
            let before = a.dimension();
            let lens = a.lens_2d();
            assert_eq!(a.dimension(), before);
            // Whatever was drawn before, the lens entry is the same.
            let b = Sampler::new(kind, 3, 5, 6, 21);
            assert_eq!(b.lens_2d(), lens);
            assert!(lens.x >= 0.0 && lens.x < 1.0 && lens.y >= 0.0 && lens.y < 1.0);
        }
        let pts: Vec<Vec2> = (0..256)
            .map(|i| Sampler::new(SamplerKind::Sobol, 8, 1, 1, i).lens_2d())
            .collect();
        assert_elementary_intervals(&pts, "lens entry");
        // Its own entry: not the pixel pair.
        let s = Sampler::new(SamplerKind::Sobol, 8, 1, 1, 5);
        assert_ne!(
            s.lens_2d(),
            Sampler::new(SamplerKind::Sobol, 8, 1, 1, 5).next_2d()
        );
    }

    #[test]
    fn the_branch_free_evaluation_is_the_crates_bit_for_bit() {
        for seed in [0, 1, 0x9e37_79b9, u32::MAX, 0x1234_5678] {
            for index in 0..SOBOL_MAX_SAMPLES {
                let want = Vec2::new(
                    sobol_burley::sample(index, 0, seed),
                    sobol_burley::sample(index, 1, seed),
                );
                assert_eq!(sobol_2d(index, seed), want, "index {index}, seed {seed}");
                assert_eq!(sobol_1d(index, seed), want.x, "index {index}, seed {seed}");
            }
        }
    }

    #[test]
    fn pairs_are_the_first_two_sobol_dimensions() {
        let mut s = Sampler::new(SamplerKind::Sobol, 4, 2, 9, 77);
        let seed = s.sobol_seed(0).unwrap().1;
        let p = s.next_2d();
        assert_eq!(p.x, sobol_burley::sample(77, 0, seed));
        assert_eq!(p.y, sobol_burley::sample(77, 1, seed));
    }

    #[test]
    fn one_dimensional_entries_stratify() {
        for dim in [2, 5, 8] {
            let n = 512;
            let mut seen = vec![false; n];
            for i in 0..n as u32 {
                let mut s = Sampler::new(SamplerKind::Sobol, 5, 1, 2, i);
                for _ in 0..dim {
                    s.next_f32();
                }
                let c = (s.next_f32() * n as f32) as usize;
                assert!(!seen[c], "dim {dim}: two points in 1/{n} interval {c}");
                seen[c] = true;
            }
        }
    }

    #[test]
    fn start_bounce_follows_the_table_and_independent_ignores_it() {
        let mut a = Sampler::new(SamplerKind::Sobol, 9, 4, 4, 13);
        a.start_bounce(2);
        assert_eq!(a.dimension(), 16);
        let x = a.next_f32();
        let mut b = Sampler::new(SamplerKind::Sobol, 9, 4, 4, 13);
        for _ in 0..16 {
            b.next_f32();
        }
        assert_eq!(b.next_f32(), x);
        // The independent sampler is the plain stream, in order.
        let mut ind = Sampler::new(SamplerKind::Independent, 9, 4, 4, 13);
        let mut st = SampleStream::new(9, 4, 4, 13);
        ind.next_2d();
        ind.start_bounce(5);
        st.next_2d();
        assert_eq!(ind.next_f32(), st.next_f32());
    }

    #[test]
    fn skipping_is_drawing_without_the_values() {
        for kind in [SamplerKind::Sobol, SamplerKind::Independent] {
            for index in [3, SOBOL_MAX_SAMPLES] {
                for first in [1, SOBOL_DIMENSIONS - 2] {
                    let (mut a, mut b) = (
                        Sampler::new(kind, 6, 2, 3, index),
                        Sampler::new(kind, 6, 2, 3, index),
                    );
                    a.skip(first);
                    for _ in 0..first {
                        b.next_f32();
                    }
                    a.skip(3);
                    b.next_f32();
                    b.next_2d();
                    assert_eq!(a.dimension(), b.dimension());
                    assert_eq!((a.next_2d(), a.next_f32()), (b.next_2d(), b.next_f32()));
                }
            }
        }
    }

    #[test]
    fn past_the_table_and_past_max_samples_fall_back_to_the_stream() {
        let mut s = Sampler::new(SamplerKind::Sobol, 2, 0, 1, 5);
        s.start_bounce(SOBOL_BOUNCES);
        let mut st = SampleStream::new(2, 0, 1, 5);
        st.set_dimension(SOBOL_DIMENSIONS);
        assert_eq!(s.next_2d(), st.next_2d());
        assert_eq!(s.dimension(), SOBOL_DIMENSIONS + 2);
        let mut big = Sampler::new(SamplerKind::Sobol, 2, 0, 1, SOBOL_MAX_SAMPLES);
        let mut st = SampleStream::new(2, 0, 1, SOBOL_MAX_SAMPLES);
        assert_eq!(big.next_2d(), st.next_2d());
    }

    #[test]
    fn pixels_seeds_and_dimensions_are_decorrelated() {
        // Correlation of the first value between neighbouring pixels, and between two 1-D
        // entries of one pixel, over many samples: ~5σ bounds for independent uniforms.
        let n = 1u32 << 14;
        let (mut px, mut dd, mut sd) = (0.0f64, 0.0f64, 0.0f64);
        for i in 0..n {
            let a = Sampler::new(SamplerKind::Sobol, 1, 10, 10, i).next_f32() as f64 - 0.5;
            let b = Sampler::new(SamplerKind::Sobol, 1, 11, 10, i).next_f32() as f64 - 0.5;
            let c = Sampler::new(SamplerKind::Sobol, 2, 10, 10, i).next_f32() as f64 - 0.5;
            let mut s = Sampler::new(SamplerKind::Sobol, 1, 10, 10, i);
            s.start_bounce(0);
            let (u, v) = (s.next_f32() as f64 - 0.5, {
                s.next_2d();
                s.next_f32() as f64 - 0.5
            });
            px += a * b;
            sd += a * c;
            dd += u * v;
        }
        let sigma = (n as f64 / 144.0).sqrt();
        for (what, v) in [("pixels", px), ("seeds", sd), ("dimensions", dd)] {
            assert!(
                v.abs() < 5.0 * sigma,
                "{what}: correlation sum {v}, σ {sigma}"
            );
        }
    }
}
