//! Image error metrics of a test image against a reference, and a false-colour error heatmap.
//!
//! Every average is over *values*: each channel (R, G, B) of each pixel is one term, so an
//! image of W×H pixels gives 3·W·H terms. A pixel whose value is NaN or infinite in either
//! image (any channel) is left out of every average and counted in
//! [`Metrics::nonfinite_pixels`]. With `a` the test value, `b` the reference and ε
//! ([`DEFAULT_EPSILON`] unless given):
//!
//! - MSE = mean (a − b)², RMSE = √MSE
//! - relMSE = mean (a − b)² / (b² + ε)
//! - MAPE = mean |a − b| / (|b| + ε)
//! - max abs = max |a − b|

use anyhow::{Result, bail};

use crate::output::RgbImage;
use crate::output::preview::inferno;

/// ε of relMSE and MAPE unless given (the film's [`RELMSE_EPSILON`](crate::film::RELMSE_EPSILON)).
pub const DEFAULT_EPSILON: f64 = crate::film::RELMSE_EPSILON;

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Metrics {
    pub mse: f64,
    pub rmse: f64,
    pub relmse: f64,
    pub mape: f64,
    pub max_abs: f64,
    /// Pixels left out: non-finite in either image.
    pub nonfinite_pixels: usize,
    /// Terms averaged (3 × finite pixels).
    pub values: usize,
    pub epsilon: f64,
}

/// A pixel window `[x0, y0, x1, y1)`.
pub type Window = [usize; 4];

/// Metrics of `test` against `reference` over all pixels (see the module docs).
pub fn metrics(test: &RgbImage, reference: &RgbImage, epsilon: f64) -> Result<Metrics> {
    metrics_window(test, reference, epsilon, None)
}

/// Metrics over the pixels of `window` only (both images must have the same size).
pub fn metrics_window(
    test: &RgbImage,
    reference: &RgbImage,
    epsilon: f64,
    window: Option<Window>,
) -> Result<Metrics> {
    check_sizes(test, reference)?;
    let [x0, y0, x1, y1] = window.unwrap_or([0, 0, test.width, test.height]);
    if x0 >= x1 || y0 >= y1 || x1 > test.width || y1 > test.height {
        bail!(
            "window {:?} is empty or outside the {}×{} image",
            [x0, y0, x1, y1],
            test.width,
            test.height
        );
    }
    let mut acc = Accumulator::new(epsilon);
    for y in y0..y1 {
        for x in x0..x1 {
            let i = y * test.width + x;
            acc.add(
                test.pixels[i].map(f64::from),
                reference.pixels[i].map(f64::from),
            );
        }
    }
    Ok(acc.finish())
}

pub fn check_sizes(test: &RgbImage, reference: &RgbImage) -> Result<()> {
    if (test.width, test.height) != (reference.width, reference.height) {
        bail!(
            "image sizes differ: {}×{} against a {}×{} reference",
            test.width,
            test.height,
            reference.width,
            reference.height
        );
    }
    Ok(())
}

/// Running sums of the metrics, one pixel at a time.
#[derive(Clone, Debug)]
pub struct Accumulator {
    epsilon: f64,
    sq: f64,
    rel_sq: f64,
    rel_abs: f64,
    max_abs: f64,
    values: usize,
    nonfinite: usize,
}

impl Accumulator {
    pub fn new(epsilon: f64) -> Self {
        Accumulator {
            epsilon,
            sq: 0.0,
            rel_sq: 0.0,
            rel_abs: 0.0,
            max_abs: 0.0,
            values: 0,
            nonfinite: 0,
        }
    }

    /// Adds one pixel: test value `a`, reference `b`.
    pub fn add(&mut self, a: [f64; 3], b: [f64; 3]) {
        if !a.iter().chain(&b).all(|v| v.is_finite()) {
            self.nonfinite += 1;
            return;
        }
        for c in 0..3 {
            let d = a[c] - b[c];
            self.sq += d * d;
            self.rel_sq += d * d / (b[c] * b[c] + self.epsilon);
            self.rel_abs += d.abs() / (b[c].abs() + self.epsilon);
            self.max_abs = self.max_abs.max(d.abs());
        }
        self.values += 3;
    }

    pub fn finish(&self) -> Metrics {
        let n = self.values.max(1) as f64;
        let mse = self.sq / n;
        let nan_if_empty = |v: f64| if self.values == 0 { f64::NAN } else { v };
        Metrics {
            mse: nan_if_empty(mse),
            rmse: nan_if_empty(mse.sqrt()),
            relmse: nan_if_empty(self.rel_sq / n),
            mape: nan_if_empty(self.rel_abs / n),
            max_abs: nan_if_empty(self.max_abs),
            nonfinite_pixels: self.nonfinite,
            values: self.values,
            epsilon: self.epsilon,
        }
    }
}

/// The per-pixel error shown by the heatmap: relMSE of the pixel (mean over its channels of
/// (a − b)² / (b² + ε)); NaN for a non-finite pixel.
pub fn pixel_relmse(test: &RgbImage, reference: &RgbImage, epsilon: f64) -> Result<Vec<f64>> {
    check_sizes(test, reference)?;
    Ok(test
        .pixels
        .iter()
        .zip(&reference.pixels)
        .map(|(a, b)| {
            let mut acc = Accumulator::new(epsilon);
            acc.add(a.map(f64::from), b.map(f64::from));
            acc.finish().relmse
        })
        .collect())
}

/// A false-colour heatmap of the per-pixel relMSE (8-bit sRGB, "inferno"-like ramp) on a log
/// scale: black is 10⁻⁴ of the 99th percentile or less, yellow-white the 99th percentile or
/// more. Non-finite pixels are cyan. Returns the image and the value at the top of the scale.
pub fn heatmap(test: &RgbImage, reference: &RgbImage, epsilon: f64) -> Result<(Vec<u8>, f64)> {
    let err = pixel_relmse(test, reference, epsilon)?;
    let mut finite: Vec<f64> = err.iter().copied().filter(|v| v.is_finite()).collect();
    finite.sort_by(f64::total_cmp);
    let top = finite
        .get(((finite.len() as f64 * 0.99) as usize).min(finite.len().saturating_sub(1)))
        .copied()
        .unwrap_or(0.0)
        .max(1e-30);
    let mut out = Vec::with_capacity(err.len() * 3);
    for e in err {
        let rgb = if e.is_finite() {
            let t = ((e.max(1e-300) / top).log10() / 4.0 + 1.0).clamp(0.0, 1.0);
            inferno(t)
        } else {
            [0, 255, 255]
        };
        out.extend_from_slice(&rgb);
    }
    Ok((out, top))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn img(pixels: Vec<[f32; 3]>, width: usize) -> RgbImage {
        RgbImage {
            width,
            height: pixels.len() / width,
            pixels,
        }
    }

    #[test]
    fn exact_values() {
        let b = img(vec![[1.0, 1.0, 1.0], [0.0, 0.0, 0.0]], 2);
        let a = img(vec![[2.0, 1.0, 1.0], [0.0, 0.0, 0.5]], 2);
        let m = metrics(&a, &b, 0.01).unwrap();
        // Terms: d = 1, 0, 0 | 0, 0, 0.5 over 6 values.
        assert!((m.mse - 1.25 / 6.0).abs() < 1e-12);
        assert!((m.relmse - (1.0 / 1.01 + 0.25 / 0.01) / 6.0).abs() < 1e-12);
        assert!((m.mape - (1.0 / 1.01 + 0.5 / 0.01) / 6.0).abs() < 1e-12);
        assert_eq!(m.max_abs, 1.0);
        assert_eq!(m.values, 6);
    }

    #[test]
    fn ramp_ends() {
        assert_eq!(inferno(0.0), [0, 0, 4]);
        assert_eq!(inferno(1.0), [252, 255, 164]);
    }
}
