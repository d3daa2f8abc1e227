//! Spectra to RGB as Mitsuba 3's RGB variants convert them (`spectrum_list_to_srgb`): the CIE
//! 1931 2° curves and the D65 illuminant tabulated every 5 nm over 360–830 nm and linearly
//! interpolated, 1000 uniform steps over that range, zero outside the given list, linear
//! interpolation between its entries, the CIE Y normalisation (a unit spectrum has luminance 1),
//! then the XYZ → linear-sRGB (Rec. 709) matrix.
//!
//! The four cases of an XML value ([`SpectrumUse`]):
//! - reflectance lists: D65-weighted, clamped to [0, 1];
//! - emitter lists: unweighted, clamped at 0 only;
//! - a constant spectrum inside an emitter: v · xyz_to_srgb(1, 1, 1), a tint, not grey (RGB
//!   variants then match spectral ones, whose white is equal-energy, not D65);
//! - conductor `eta`/`k` (lists or `material` files): unweighted, clamped at 0 only.

use glam::DVec3;

/// Wavelength range of the tables (nm).
pub const CIE_MIN: f64 = 360.0;
pub const CIE_MAX: f64 = 830.0;
const CIE_SAMPLES: usize = 95;
/// Scales the CIE curves so that a unit spectrum integrates to luminance 1.
const CIE_Y_NORMALIZATION: f64 = 1.0 / 106.750_259_399_414_06;
/// Scales the D65 table so that it integrates to luminance 1.
const CIE_D65_NORMALIZATION: f64 = 1.0 / 98.997_417_518_762_55;

include!("cie_tables.rs");

/// Where a spectrum is used: decides the weighting and the clamping.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SpectrumUse {
    /// Reflectances and other bounded quantities: D65-weighted, clamped to [0, 1].
    Reflectance,
    /// Emitted radiance, intensity or irradiance: unweighted, clamped at 0.
    Emitter,
    /// Unbounded non-emitter quantities (conductor η and k): unweighted, clamped at 0.
    Unbounded,
}

fn table_lerp(table: &[f32; CIE_SAMPLES], w: f64) -> f64 {
    if !(CIE_MIN..=CIE_MAX).contains(&w) {
        return 0.0;
    }
    let t = (w - CIE_MIN) * ((CIE_SAMPLES - 1) as f64 / (CIE_MAX - CIE_MIN));
    let i0 = (t as usize).min(CIE_SAMPLES - 2);
    let w1 = t - i0 as f64;
    (1.0 - w1) * table[i0] as f64 + w1 * table[i0 + 1] as f64
}

/// The CIE 1931 colour-matching functions at wavelength `w` (nm), 0 outside 360–830 nm.
pub fn cie1931_xyz(w: f64) -> DVec3 {
    DVec3::new(
        table_lerp(&CIE_X, w),
        table_lerp(&CIE_Y, w),
        table_lerp(&CIE_Z, w),
    )
}

/// The D65 illuminant at `w`, normalised to luminance 1.
pub fn cie_d65(w: f64) -> f64 {
    table_lerp(&D65, w) * CIE_D65_NORMALIZATION
}

/// XYZ → linear sRGB (Rec. 709, D65 white), Mitsuba's matrix.
pub fn xyz_to_srgb(c: DVec3) -> DVec3 {
    DVec3::new(
        3.240479 * c.x - 1.537150 * c.y - 0.498535 * c.z,
        -0.969256 * c.x + 1.875991 * c.y + 0.041556 * c.z,
        0.055648 * c.x - 0.204043 * c.y + 1.057311 * c.z,
    )
}

/// Linear sRGB → XYZ, Mitsuba's matrix (what its `Bitmap::convert` to XYZ applies).
pub fn srgb_to_xyz(c: DVec3) -> DVec3 {
    DVec3::new(
        0.412453 * c.x + 0.357580 * c.y + 0.180423 * c.z,
        0.212671 * c.x + 0.715160 * c.y + 0.072169 * c.z,
        0.019334 * c.x + 0.119193 * c.y + 0.950227 * c.z,
    )
}

/// RGB of a wavelength:value list (wavelengths ascending, at least one entry), by Mitsuba's
/// recipe for `usage`. Returns the colour and whether it was clamped.
pub fn list_to_srgb(wavelengths: &[f64], values: &[f64], usage: SpectrumUse) -> (DVec3, bool) {
    assert!(!wavelengths.is_empty() && wavelengths.len() == values.len());
    let d65 = usage == SpectrumUse::Reflectance;
    let steps = 1000;
    let (first, last) = (wavelengths[0], wavelengths[wavelengths.len() - 1]);
    let mut xyz = DVec3::ZERO;
    for i in 0..steps {
        let w = CIE_MIN + (i as f64 / (steps - 1) as f64) * (CIE_MAX - CIE_MIN);
        if w < first || w > last {
            continue;
        }
        let v = if wavelengths.len() == 1 {
            values[0]
        } else {
            // The last entry whose wavelength is <= w, kept below the final entry.
            let idx = wavelengths
                .partition_point(|&x| x <= w)
                .saturating_sub(1)
                .min(wavelengths.len() - 2);
            let (w0, w1) = (wavelengths[idx], wavelengths[idx + 1]);
            let (v0, v1) = (values[idx], values[idx + 1]);
            ((w - w1) * v0 + (w0 - w) * v1) / (w0 - w1)
        };
        let weight = if d65 { cie_d65(w) } else { 1.0 };
        xyz += cie1931_xyz(w) * v * weight;
    }
    xyz *= (CIE_MAX - CIE_MIN) * CIE_Y_NORMALIZATION / steps as f64;
    let rgb = xyz_to_srgb(xyz);
    match usage {
        SpectrumUse::Reflectance => {
            let c = rgb.clamp(DVec3::ZERO, DVec3::ONE);
            (c, c != rgb)
        }
        SpectrumUse::Emitter | SpectrumUse::Unbounded => {
            let c = rgb.max(DVec3::ZERO);
            (c, c != rgb)
        }
    }
}

/// RGB of a constant spectrum `v`: grey, except inside an emitter, where it is
/// v · xyz_to_srgb(1, 1, 1).
pub fn uniform_to_srgb(v: f64, usage: SpectrumUse) -> DVec3 {
    match usage {
        SpectrumUse::Emitter => xyz_to_srgb(DVec3::ONE) * v,
        _ => DVec3::splat(v),
    }
}

/// Reads a Mitsuba `.spd` file: lines of `wavelength value`, `#` comments.
pub fn read_spd(path: &std::path::Path) -> anyhow::Result<(Vec<f64>, Vec<f64>)> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| anyhow::anyhow!("cannot read spectrum file {}: {e}", path.display()))?;
    let (mut w, mut v) = (Vec::new(), Vec::new());
    for (n, line) in text.lines().enumerate() {
        let line = line.split('#').next().unwrap_or("").trim();
        if line.is_empty() {
            continue;
        }
        let nums: Vec<f64> = line
            .split_whitespace()
            .map(|t| t.parse::<f64>())
            .collect::<Result<_, _>>()
            .map_err(|_| {
                anyhow::anyhow!("{}:{}: expected `wavelength value`", path.display(), n + 1)
            })?;
        if nums.len() != 2 {
            anyhow::bail!("{}:{}: expected `wavelength value`", path.display(), n + 1);
        }
        w.push(nums[0]);
        v.push(nums[1]);
    }
    if w.is_empty() {
        anyhow::bail!("{}: no spectral samples", path.display());
    }
    if w.windows(2).any(|p| p[1] <= p[0]) {
        anyhow::bail!("{}: wavelengths must increase", path.display());
    }
    Ok((w, v))
}
