//! Luz's policy for bad texels: negative and non-finite values are replaced (radiance to 0,
//! reflectance clamped into [0, 1]) once, when an image is read, and reported in one warning.

use super::ImageF32;

/// Replaces negative values by 0 and NaN/Inf by 0; warns once with the count.
pub fn sanitize_image(img: &mut ImageF32, name: &str) -> usize {
    let report = sanitize_texels(img);
    if let Some(w) = bad_texel_warning(name, &report) {
        eprintln!("{w}");
    }
    report.count
}

/// What [`sanitize_texels`] replaced: how many texels, and the first (x, y, original value).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct BadTexels {
    pub count: usize,
    pub first: Option<(usize, usize, [f32; 3])>,
}

/// Sets negative and non-finite channel values to 0 (luz's policy for radiance images) and
/// reports which texels it changed.
pub fn sanitize_texels(img: &mut ImageF32) -> BadTexels {
    clamp_texels(img, f32::INFINITY)
}

/// Clamps every channel value into [0, `max`] (NaN and −∞ to 0, +∞ to `max` when it is
/// finite, else 0) and reports which texels it changed: `max` = 1 for reflectance textures,
/// ∞ for radiance.
pub fn clamp_texels(img: &mut ImageF32, max: f32) -> BadTexels {
    let fix = |x: f32| {
        if x.is_nan() || x <= 0.0 {
            0.0
        } else if !x.is_finite() {
            if max.is_finite() { max } else { 0.0 }
        } else {
            x.min(max)
        }
    };
    let mut report = BadTexels::default();
    for (k, p) in img.rgb.iter_mut().enumerate() {
        if p.iter().any(|x| !(x.is_finite() && *x >= 0.0 && *x <= max)) {
            report.count += 1;
            if report.first.is_none() {
                report.first = Some((k % img.width.max(1), k / img.width.max(1), *p));
            }
            *p = p.map(fix);
        }
    }
    report
}

/// The warning luz prints for an image with bad texels (`None` when there were none).
pub fn bad_texel_warning(name: &str, report: &BadTexels) -> Option<String> {
    texel_warning(name, report, "negative or non-finite, set to 0")
}

/// The warning for an image whose texels were changed as `how` says.
pub fn texel_warning(name: &str, report: &BadTexels, how: &str) -> Option<String> {
    let (x, y, v) = report.first?;
    Some(format!(
        "warning: {name}: {} texel(s) {how} (first at x = {x}, y = {y}: {v:?})",
        report.count
    ))
}
