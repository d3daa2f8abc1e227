//! Film: per-pixel sums, sums of squares and sample counts, so every pixel's mean and variance
//! (and merges of partial renders) can be computed exactly.

pub mod aov;

use glam::DVec3;

use crate::geometry::Rgb;
use crate::integrator::aov::AovSample;
use aov::AovSums;

#[derive(Clone, Debug)]
pub struct Film {
    pub width: u32,
    pub height: u32,
    pub sum: Vec<DVec3>,
    pub sum_sq: Vec<DVec3>,
    pub count: Vec<u32>,
    /// Sample contributions that were NaN or infinite, dropped as zero.
    pub nonfinite: u64,
    /// Sums of the albedo, normal and depth layers, when a render asks for them.
    pub aov: Option<AovSums>,
}

/// Bytes a render holds per pixel at once: the tiles' films and the assembled film (f64 sums
/// and sums of squares and a u32 count: 52 B each), the f32 image (12 B) and the PNG (3 B).
/// ε of relMSE and MAPE, (a − b)² / (b² + ε): keeps black reference pixels from dominating
/// the average. Shared by the error estimate of a target-error stop and by `luz diff`.
pub const RELMSE_EPSILON: f64 = 1e-2;

pub const BYTES_PER_PIXEL: u128 = 2 * 52 + 12 + 3;

/// Refuses a film whose accumulation would not fit in the memory limit, with the estimate.
pub fn check_size(width: u32, height: u32) -> anyhow::Result<()> {
    crate::limits::check_claim(
        &format!("a {width}×{height} film"),
        width as u128 * height as u128 * BYTES_PER_PIXEL,
    )
}

impl Film {
    pub fn new(width: u32, height: u32) -> Self {
        let n = width as usize * height as usize;
        Film {
            width,
            height,
            sum: vec![DVec3::ZERO; n],
            sum_sq: vec![DVec3::ZERO; n],
            count: vec![0; n],
            nonfinite: 0,
            aov: None,
        }
    }

    /// A film that also sums the per-sample AOV layers when `per_sample_aovs` is set.
    pub fn with_aovs(width: u32, height: u32, per_sample_aovs: bool) -> Self {
        let mut f = Film::new(width, height);
        if per_sample_aovs {
            f.aov = Some(AovSums::new(f.count.len()));
        }
        f
    }

    /// Adds one sample's AOV record (the film must have been made with AOV sums).
    #[inline]
    pub fn add_aov(&mut self, idx: usize, s: &AovSample) {
        if let Some(a) = &mut self.aov {
            a.add(idx, s);
        }
    }

    #[inline]
    pub fn index(&self, x: u32, y: u32) -> usize {
        y as usize * self.width as usize + x as usize
    }

    /// Adds one sample; a non-finite contribution counts as a zero sample, so the sample count
    /// (and thus splits and merges) stays exact.
    #[inline]
    pub fn add(&mut self, idx: usize, value: Rgb) {
        let v = if value.is_finite() {
            value.as_dvec3()
        } else {
            self.nonfinite += 1;
            DVec3::ZERO
        };
        self.sum[idx] += v;
        self.sum_sq[idx] += v * v;
        self.count[idx] += 1;
    }

    pub fn mean(&self, idx: usize) -> DVec3 {
        match self.count[idx] {
            0 => DVec3::ZERO,
            n => self.sum[idx] / n as f64,
        }
    }

    /// Unbiased sample variance of the pixel's samples (per channel).
    pub fn variance(&self, idx: usize) -> DVec3 {
        let n = self.count[idx] as f64;
        if n < 2.0 {
            return DVec3::ZERO;
        }
        let m = self.sum[idx] / n;
        ((self.sum_sq[idx] - m * self.sum[idx]) / (n - 1.0)).max(DVec3::ZERO)
    }

    /// Standard error of the pixel mean.
    pub fn std_error(&self, idx: usize) -> DVec3 {
        let n = self.count[idx].max(1) as f64;
        (self.variance(idx) / n).map(f64::sqrt)
    }

    /// Mean over all pixels of the pixel means (per channel), and the standard error of that
    /// mean: pixels are independent, so Var(mean) = Σ Var(pixel mean) / P².
    pub fn mean_and_se(&self) -> (DVec3, DVec3) {
        let p = self.sum.len().max(1) as f64;
        let (mut mean, mut var) = (DVec3::ZERO, DVec3::ZERO);
        for i in 0..self.sum.len() {
            mean += self.mean(i);
            var += self.variance(i) / self.count[i].max(1) as f64;
        }
        (mean / p, (var / (p * p)).map(f64::sqrt))
    }

    /// Mean image as f32 RGB, row-major from the top.
    pub fn image(&self) -> Vec<[f32; 3]> {
        (0..self.sum.len())
            .map(|i| self.mean(i).as_vec3().to_array())
            .collect()
    }

    /// Copies this film's window at (`x0`, `y0`) of `whole` into self (the inverse of
    /// `merge_tile`, used to resume a render into tiles).
    pub fn copy_from(&mut self, whole: &Film, x0: u32, y0: u32) {
        if whole.aov.is_some() && self.aov.is_none() {
            self.aov = Some(AovSums::new(self.count.len()));
        }
        for ty in 0..self.height {
            for tx in 0..self.width {
                let dst = self.index(tx, ty);
                let src = whole.index(x0 + tx, y0 + ty);
                self.sum[dst] = whole.sum[src];
                self.sum_sq[dst] = whole.sum_sq[src];
                self.count[dst] = whole.count[src];
                if let (Some(a), Some(b)) = (&mut self.aov, &whole.aov) {
                    a.copy_pixel(dst, b, src);
                }
            }
        }
    }

    /// Adds the pixels of `tile` (rendered separately) into place.
    pub fn merge_tile(&mut self, tile: &Film, x0: u32, y0: u32) {
        if tile.aov.is_some() && self.aov.is_none() {
            self.aov = Some(AovSums::new(self.count.len()));
        }
        for ty in 0..tile.height {
            for tx in 0..tile.width {
                let src = tile.index(tx, ty);
                let dst = self.index(x0 + tx, y0 + ty);
                self.sum[dst] += tile.sum[src];
                self.sum_sq[dst] += tile.sum_sq[src];
                self.count[dst] += tile.count[src];
                if let (Some(a), Some(b)) = (&mut self.aov, &tile.aov) {
                    a.add_pixel(dst, b, src);
                }
            }
        }
        self.nonfinite += tile.nonfinite;
    }
}
