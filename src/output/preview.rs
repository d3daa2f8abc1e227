//! The 8-bit sRGB preview of a linear render: exposure, a tone curve, the sRGB OETF and
//! dithering, and a false-colour map of each pixel's estimated relative error. The EXR stays
//! linear; only PNGs go through here.
//!
//! - exposure: the linear value is scaled by 2^EV first;
//! - `clamp`: each channel clamped to [0, 1] (the default);
//! - `reinhard`: luminance Y (Rec.709) mapped to Y/(1 + Y), the colour scaled by the same
//!   factor so its ratios are kept (then clamped: a saturated colour may exceed 1 in a channel);
//! - `aces`: Narkowicz's 2015 fit of the ACES filmic curve, per channel,
//!   x(2.51x + 0.03) / (x(2.43x + 0.59) + 0.14), clamped to [0, 1];
//! - then the sRGB OETF, and quantisation to 8 bits as ⌊255·v + u⌋ with u uniform in [0, 1)
//!   from a hash of (seed, x, y, channel): unbiased, no banding, and the same PNG for the same
//!   render seed.

use crate::film::Film;
use crate::geometry::{Rgb, luminance};
use crate::output::RgbImage;
use crate::sampling::rng::hash;
use clap::ValueEnum;
use serde::{Deserialize, Serialize};

/// The tone curve of the preview.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize, ValueEnum)]
#[serde(rename_all = "snake_case")]
pub enum Tonemap {
    #[default]
    Clamp,
    Reinhard,
    Aces,
}

/// How a preview PNG is made.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Preview {
    /// Exposure in stops (EV): values are scaled by 2^EV.
    pub exposure: f32,
    pub tonemap: Tonemap,
    /// Seed of the dither (the render seed); `None` rounds to nearest without dithering.
    pub dither_seed: Option<u64>,
}

impl Default for Preview {
    fn default() -> Self {
        Preview {
            exposure: 0.0,
            tonemap: Tonemap::Clamp,
            dither_seed: None,
        }
    }
}

/// sRGB transfer function of a linear value in [0, 1].
pub fn linear_to_srgb(x: f32) -> f32 {
    if x <= 0.003_130_8 {
        12.92 * x
    } else {
        1.055 * x.powf(1.0 / 2.4) - 0.055
    }
}

/// Narkowicz's 2015 ACES filmic fit.
pub fn aces(x: f32) -> f32 {
    (x * (2.51 * x + 0.03)) / (x * (2.43 * x + 0.59) + 0.14)
}

/// The display value in [0, 1]³ of a linear pixel (non-finite or negative channels as 0).
pub fn tone(c: Rgb, p: &Preview) -> Rgb {
    let c = Rgb::from_array(
        c.to_array()
            .map(|v| if v.is_finite() { v.max(0.0) } else { 0.0 }),
    );
    let c = c * p.exposure.exp2();
    let mapped = match p.tonemap {
        Tonemap::Clamp => c,
        Tonemap::Reinhard => {
            let y = luminance(c);
            if y > 0.0 { c * (1.0 / (1.0 + y)) } else { c }
        }
        Tonemap::Aces => c.map(aces),
    };
    mapped.clamp(Rgb::ZERO, Rgb::ONE)
}

/// Quantises a display value in [0, 1] to 8 bits, dithered by `u` in [0, 1) (0.5: rounding).
fn quantise(v: f32, u: f32) -> u8 {
    (v * 255.0 + u).floor().clamp(0.0, 255.0) as u8
}

/// Uniform in [0, 1) for one (seed, pixel, channel).
fn dither(seed: u64, x: usize, y: usize, c: usize) -> f32 {
    let h = hash(&[0x6469_7468_6572, seed, x as u64, y as u64, c as u64]);
    (h >> 40) as f32 * (1.0 / 16_777_216.0)
}

/// The preview's 8-bit sRGB bytes, row-major RGB.
pub fn srgb8(img: &RgbImage, p: &Preview) -> Vec<u8> {
    let mut out = Vec::with_capacity(img.pixels.len() * 3);
    for (i, px) in img.pixels.iter().enumerate() {
        let (x, y) = (i % img.width.max(1), i / img.width.max(1));
        let t = tone(Rgb::from_array(*px), p);
        for c in 0..3 {
            let u = p.dither_seed.map_or(0.5, |s| dither(s, x, y, c));
            out.push(quantise(linear_to_srgb(t[c]), u));
        }
    }
    out
}

/// A piecewise-linear approximation of matplotlib's "inferno" at t ∈ [0, 1].
pub fn inferno(t: f64) -> [u8; 3] {
    const STOPS: [[f64; 3]; 6] = [
        [0.0, 0.0, 4.0],
        [40.0, 11.0, 84.0],
        [101.0, 21.0, 110.0],
        [188.0, 55.0, 84.0],
        [249.0, 142.0, 9.0],
        [252.0, 255.0, 164.0],
    ];
    let x = t.clamp(0.0, 1.0) * (STOPS.len() - 1) as f64;
    let i = (x.floor() as usize).min(STOPS.len() - 2);
    let f = x - i as f64;
    let (a, b) = (STOPS[i], STOPS[i + 1]);
    [0, 1, 2].map(|c| (a[c] + (b[c] - a[c]) * f).round() as u8)
}

/// Lower and upper end of the error map's scale: relative standard error 0.1 % to 100 %.
pub const ERROR_MAP_RANGE: (f64, f64) = (1e-3, 1.0);

/// Each pixel's estimated relative error: the relative standard error of its mean,
/// √(mean over channels of Var(pixel mean) / (mean² + ε)) (the per-pixel term of the
/// target-error estimate); NaN for a pixel with fewer than 2 samples.
pub fn pixel_relative_error(film: &Film, epsilon: f64) -> Vec<f64> {
    (0..film.count.len())
        .map(|i| {
            let n = film.count[i];
            if n < 2 {
                return f64::NAN;
            }
            let var = film.variance(i) / n as f64;
            let m = film.mean(i);
            let rel = (0..3)
                .map(|c| var[c] / (m[c] * m[c] + epsilon))
                .sum::<f64>()
                / 3.0;
            rel.sqrt()
        })
        .collect()
}

/// The false-colour error map (8-bit RGB, inferno ramp, log scale over [`ERROR_MAP_RANGE`]:
/// black at 0.1 % or less, yellow-white at 100 % or more); pixels with too few samples to
/// estimate are cyan. A fixed scale, so maps of different renders compare directly.
pub fn error_map(film: &Film, epsilon: f64) -> Vec<u8> {
    let (lo, hi) = ERROR_MAP_RANGE;
    let mut out = Vec::with_capacity(film.count.len() * 3);
    for e in pixel_relative_error(film, epsilon) {
        let rgb = if e.is_finite() {
            inferno((e.max(1e-300).ln() - lo.ln()) / (hi.ln() - lo.ln()))
        } else {
            [0, 255, 255]
        };
        out.extend_from_slice(&rgb);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn p(tonemap: Tonemap, exposure: f32) -> Preview {
        Preview {
            exposure,
            tonemap,
            dither_seed: None,
        }
    }

    #[test]
    fn reinhard_maps_luminance_and_keeps_ratios() {
        let c = Rgb::new(2.0, 1.0, 0.5);
        let t = tone(c, &p(Tonemap::Reinhard, 0.0));
        let y = luminance(c);
        assert!((luminance(t) - y / (1.0 + y)).abs() < 1e-6);
        assert!((t.x / t.y - 2.0).abs() < 1e-5 && (t.y / t.z - 2.0).abs() < 1e-5);
        // Exposure +1 EV is the same as doubling the input.
        let e = tone(c, &p(Tonemap::Reinhard, 1.0));
        assert_eq!(e, tone(c * 2.0, &p(Tonemap::Reinhard, 0.0)));
    }

    #[test]
    fn aces_fit_values() {
        assert_eq!(aces(0.0), 0.0);
        // x = 1: (2.51 + 0.03) / (2.43 + 0.59 + 0.14) = 2.54 / 3.16.
        assert!((aces(1.0) - 2.54 / 3.16).abs() < 1e-6);
        let t = tone(Rgb::splat(1e6), &p(Tonemap::Aces, 0.0));
        assert_eq!(t, Rgb::ONE);
        assert!(aces(0.5) < aces(1.0) && aces(1.0) < aces(4.0));
    }

    #[test]
    fn clamp_and_bad_values() {
        let t = tone(Rgb::new(f32::NAN, -1.0, 7.0), &p(Tonemap::Clamp, 0.0));
        assert_eq!(t, Rgb::new(0.0, 0.0, 1.0));
        assert_eq!(tone(Rgb::splat(0.25), &p(Tonemap::Clamp, 2.0)), Rgb::ONE);
    }

    #[test]
    fn dither_is_unbiased_and_seeded() {
        // A flat grey between two codes: the dithered mean code matches 255·v.
        let v = 0.5f32;
        let img = RgbImage {
            width: 64,
            height: 64,
            pixels: vec![[v; 3]; 64 * 64],
        };
        let s = linear_to_srgb(v) * 255.0;
        let pr = Preview {
            dither_seed: Some(7),
            ..Default::default()
        };
        let a = srgb8(&img, &pr);
        let mean = a.iter().map(|&b| b as f64).sum::<f64>() / a.len() as f64;
        assert!((mean - s as f64).abs() < 0.02, "mean {mean}, want {s}");
        assert!(a.iter().any(|&b| b != a[0]), "no dither");
        assert_eq!(a, srgb8(&img, &pr), "same seed, same bytes");
        let b = srgb8(
            &img,
            &Preview {
                dither_seed: Some(8),
                ..pr
            },
        );
        assert_ne!(a, b, "another seed, another dither");
        // Undithered: round to nearest, every pixel alike.
        let r = srgb8(&img, &Preview::default());
        assert!(r.iter().all(|&b| b == (s + 0.5) as u8));
    }

    #[test]
    fn error_map_scale() {
        let mut film = Film::new(3, 1);
        // Pixel 0: constant samples (no error: black); pixel 1: one sample (cyan);
        // pixel 2: values 0 and 2 (mean 1, s² = 2, Var(mean) = 1: relative error ~ 1).
        for _ in 0..4 {
            film.add(0, Rgb::ONE);
        }
        film.add(1, Rgb::ONE);
        film.add(2, Rgb::ZERO);
        film.add(2, Rgb::splat(2.0));
        let e = pixel_relative_error(&film, 0.0);
        assert_eq!(e[0], 0.0);
        assert!(e[1].is_nan());
        assert!((e[2] - 1.0).abs() < 1e-12);
        let m = error_map(&film, 0.0);
        assert_eq!(&m[0..3], &inferno(0.0));
        assert_eq!(&m[3..6], &[0, 255, 255]);
        assert_eq!(&m[6..9], &inferno(1.0));
    }
}
