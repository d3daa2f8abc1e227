//! Warps from the unit square to spheres, hemispheres, cones, disks and triangles, with densities.
//!
//! Directions are in a local frame with `z` as the pole (see [`crate::geometry::Frame`]); solid
//! angle densities are per steradian, area densities per unit area of the target domain.

use glam::{Vec2, Vec3};
use std::f32::consts::{FRAC_1_PI, FRAC_PI_2, FRAC_PI_4, TAU};

/// Uniform direction on the unit sphere (z = 1 − 2u₀ is uniform: Archimedes).
#[inline]
pub fn uniform_sphere(u: Vec2) -> Vec3 {
    let z = 1.0 - 2.0 * u.x;
    let r = (1.0 - z * z).max(0.0).sqrt();
    let (s, c) = (TAU * u.y).sin_cos();
    Vec3::new(r * c, r * s, z)
}

/// Density of [`uniform_sphere`]: 1/(4π) per steradian.
#[inline]
pub fn uniform_sphere_pdf() -> f32 {
    0.25 * FRAC_1_PI
}

/// Uniform direction on the hemisphere z ≥ 0.
#[inline]
pub fn uniform_hemisphere(u: Vec2) -> Vec3 {
    let z = u.x;
    let r = (1.0 - z * z).max(0.0).sqrt();
    let (s, c) = (TAU * u.y).sin_cos();
    Vec3::new(r * c, r * s, z)
}

/// Density of [`uniform_hemisphere`]: 1/(2π) per steradian.
#[inline]
pub fn uniform_hemisphere_pdf() -> f32 {
    0.5 * FRAC_1_PI
}

/// Shirley–Chiu concentric map from the square to the unit disk: area-preserving up to a
/// constant and low-distortion, so stratification survives the warp.
#[inline]
pub fn concentric_disk(u: Vec2) -> Vec2 {
    let o = 2.0 * u - Vec2::ONE;
    if o.x == 0.0 && o.y == 0.0 {
        return Vec2::ZERO;
    }
    let (r, theta) = if o.x.abs() > o.y.abs() {
        (o.x, FRAC_PI_4 * (o.y / o.x))
    } else {
        (o.y, FRAC_PI_2 - FRAC_PI_4 * (o.x / o.y))
    };
    let (s, c) = theta.sin_cos();
    r * Vec2::new(c, s)
}

/// Density of [`concentric_disk`] per unit area: 1/π.
#[inline]
pub fn concentric_disk_pdf() -> f32 {
    FRAC_1_PI
}

/// Cosine-weighted hemisphere (Malley: lift a uniform disk point onto the hemisphere).
#[inline]
pub fn cosine_hemisphere(u: Vec2) -> Vec3 {
    let d = concentric_disk(u);
    let z = (1.0 - d.length_squared()).max(0.0).sqrt();
    Vec3::new(d.x, d.y, z)
}

/// Density of [`cosine_hemisphere`]: cos θ/π, zero below the horizon.
#[inline]
pub fn cosine_hemisphere_pdf(cos_theta: f32) -> f32 {
    cos_theta.max(0.0) * FRAC_1_PI
}

/// Uniform direction in the cone of half-angle θmax about +z. For cones so narrow that
/// `1 − cos θmax` is not accurate from `cos_theta_max`, use [`uniform_cone_stable`].
#[inline]
pub fn uniform_cone(u: Vec2, cos_theta_max: f32) -> Vec3 {
    debug_assert!(
        (-1.0..=1.0).contains(&cos_theta_max),
        "cos θmax out of [-1, 1]"
    );
    uniform_cone_stable(u, 1.0 - cos_theta_max).dir
}

/// Density of [`uniform_cone`]: 1/(2π(1 − cos θmax)) per steradian.
#[inline]
pub fn uniform_cone_pdf(cos_theta_max: f32) -> f32 {
    uniform_cone_pdf_stable(1.0 - cos_theta_max)
}

/// sin²(1.5°): below it the series for `1 − √(1 − x)` is used (pbrt-v4's SphereLight cut-off).
pub const SIN2_THETA_SERIES_CUTOFF: f32 = 0.000_685_230_6;

/// `1 − cos θmax` from `sin² θmax`, accurate to a few ulp for every θmax ≤ π/2, including the
/// tiny cones of distant spheres (sin² θmax = (r/d)² down to 1e-14) where `1 − √(1 − x)`
/// cancels to zero in f32.
#[inline]
pub fn one_minus_cos_from_sin2(sin2_theta_max: f32) -> f32 {
    debug_assert!(
        sin2_theta_max.is_finite() && (0.0..=1.0).contains(&sin2_theta_max),
        "sin² θmax out of [0, 1]: {sin2_theta_max}"
    );
    let x = sin2_theta_max.clamp(0.0, 1.0);
    if x < SIN2_THETA_SERIES_CUTOFF {
        // 1 − √(1 − x) = x/2 + x²/8 + x³/16 + …; the x³ term is < 1e-7 relative here.
        0.5 * x + 0.125 * x * x
    } else {
        // Rationalised 1 − √(1 − x) = x/(1 + √(1 − x)): no cancellation just above the cut-off,
        // where the plain difference would lose ~12 bits.
        x / (1.0 + (1.0 - x).sqrt())
    }
}

/// A direction in a cone, with the polar terms a sphere-light sampler needs kept accurate.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ConeSample {
    /// Unit direction, local frame (+z is the cone axis).
    pub dir: Vec3,
    pub cos_theta: f32,
    pub sin_theta: f32,
    /// `1 − cos θ`, never computed by subtraction from `cos θ`.
    pub one_minus_cos_theta: f32,
}

/// Uniform direction in the cone with `1 − cos θmax = one_minus_cos_max` (from
/// [`one_minus_cos_from_sin2`] for tiny cones), without cancellation: sample
/// `1 − cos θ = u₀ (1 − cos θmax)`, then `sin² θ = (1 − cos θ)(2 − (1 − cos θ))`.
#[inline]
pub fn uniform_cone_stable(u: Vec2, one_minus_cos_max: f32) -> ConeSample {
    debug_assert!(
        one_minus_cos_max.is_finite() && (0.0..=2.0).contains(&one_minus_cos_max),
        "1 − cos θmax out of [0, 2]: {one_minus_cos_max}"
    );
    let omc = u.x * one_minus_cos_max;
    let sin2 = (omc * (2.0 - omc)).max(0.0);
    let sin_theta = sin2.sqrt();
    let cos_theta = 1.0 - omc;
    let (s, c) = (TAU * u.y).sin_cos();
    ConeSample {
        dir: Vec3::new(sin_theta * c, sin_theta * s, cos_theta),
        cos_theta,
        sin_theta,
        one_minus_cos_theta: omc,
    }
}

/// Density of [`uniform_cone_stable`]: 1/(2π(1 − cos θmax)); finite down to 1 − cos θmax ≈
/// 5e-15 (f32 holds 1/(2π·5e-15) ≈ 3e13).
#[inline]
pub fn uniform_cone_pdf_stable(one_minus_cos_max: f32) -> f32 {
    1.0 / (TAU * one_minus_cos_max)
}

/// Uniform barycentrics `(b0, b1, b2)` on a triangle: pbrt-v4's area-preserving map of the square
/// onto the triangle (Heitz 2019), which unlike the √ map keeps neighbouring samples close.
#[inline]
pub fn uniform_triangle(u: Vec2) -> (f32, f32, f32) {
    let (b0, b1) = if u.x < u.y {
        let b0 = 0.5 * u.x;
        (b0, u.y - b0)
    } else {
        let b1 = 0.5 * u.y;
        (u.x - b1, b1)
    };
    (b0, b1, (1.0 - b0 - b1).max(0.0))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sampling::ONE_MINUS_EPSILON;

    /// f64 reference for `1 − √(1 − x)`, itself rationalised so it is exact to f64 rounding.
    fn omc_ref(x: f64) -> f64 {
        x / (1.0 + (1.0 - x).sqrt())
    }

    #[test]
    fn one_minus_cos_matches_f64_reference_from_1e_14_to_1() {
        let mut worst = 0.0f64;
        for i in 0..=2800 {
            // Log sweep 1e-14..1 with the cut-off and its neighbours included.
            let x = 10f64.powf(-14.0 + 14.0 * i as f64 / 2800.0) as f32;
            for x in [
                x,
                SIN2_THETA_SERIES_CUTOFF,
                SIN2_THETA_SERIES_CUTOFF * (1.0 - 1e-6),
            ] {
                let got = one_minus_cos_from_sin2(x) as f64;
                let want = omc_ref(x as f64);
                let rel = ((got - want) / want).abs();
                worst = worst.max(rel);
            }
        }
        // A few f32 ulp; the naive `1 − √(1 − x)` is off by ~1e-4 relative just above the
        // cut-off and returns 0 below x ≈ 1e-7.
        assert!(
            worst < 4.0 * f32::EPSILON as f64,
            "worst relative error {worst:e}"
        );
        assert_eq!(one_minus_cos_from_sin2(0.0), 0.0);
        assert_eq!(one_minus_cos_from_sin2(1.0), 1.0);
    }

    #[test]
    fn stable_cone_sample_terms_agree_with_f64() {
        for &sin2 in &[1e-14f32, 1e-10, 1e-6, 1e-3, 0.25, 1.0] {
            let omc_max = one_minus_cos_from_sin2(sin2);
            for &u0 in &[0.0f32, 1e-3, 0.37, 0.5, ONE_MINUS_EPSILON] {
                let s = uniform_cone_stable(Vec2::new(u0, 0.3), omc_max);
                let omc = u0 as f64 * omc_max as f64;
                let sin_ref = (omc * (2.0 - omc)).sqrt();
                assert!(s.one_minus_cos_theta as f64 <= omc_max as f64);
                assert!(
                    (s.sin_theta as f64 - sin_ref).abs() <= 4e-7 * sin_ref.max(1e-30),
                    "sin θ {} vs {sin_ref} (sin² θmax {sin2}, u {u0})",
                    s.sin_theta
                );
                // The polar angle stays inside the cone: sin θ ≤ sin θmax.
                assert!(s.sin_theta <= sin2.sqrt() * (1.0 + 4e-7));
                assert!((s.dir.length() - 1.0).abs() < 1e-6);
            }
        }
    }

    #[test]
    fn pdf_is_finite_for_cones_down_to_r_over_d_1e_7() {
        let omc = one_minus_cos_from_sin2(1e-14);
        assert!(omc > 0.0);
        let pdf = uniform_cone_pdf_stable(omc);
        assert!(pdf.is_finite() && pdf > 1e13, "{pdf}");
    }

    #[test]
    fn warps_land_in_their_domains() {
        let mut r = crate::sampling::SampleStream::new(7, 0, 0, 0);
        for _ in 0..100_000 {
            let u = r.next_2d();
            assert!((uniform_sphere(u).length() - 1.0).abs() < 1e-5);
            let h = uniform_hemisphere(u);
            assert!(h.z >= 0.0 && (h.length() - 1.0).abs() < 1e-5);
            let c = cosine_hemisphere(u);
            assert!(c.z >= 0.0 && (c.length() - 1.0).abs() < 1e-5);
            assert!(concentric_disk(u).length() <= 1.0 + 1e-6);
            let k = uniform_cone(u, 0.8);
            assert!(k.z >= 0.8 - 1e-6 && (k.length() - 1.0).abs() < 1e-5);
            let (b0, b1, b2) = uniform_triangle(u);
            assert!(b0 >= 0.0 && b1 >= 0.0 && b2 >= 0.0);
            assert!((b0 + b1 + b2 - 1.0).abs() < 1e-6);
        }
    }

    #[test]
    fn triangle_map_corners() {
        // The map sends the square's corners to the triangle's vertices (or its edge midpoint).
        assert_eq!(uniform_triangle(Vec2::new(0.0, 0.0)), (0.0, 0.0, 1.0));
        assert_eq!(uniform_triangle(Vec2::new(1.0, 0.0)), (1.0, 0.0, 0.0));
        assert_eq!(uniform_triangle(Vec2::new(0.0, 1.0)), (0.0, 1.0, 0.0));
        assert_eq!(uniform_triangle(Vec2::new(1.0, 1.0)), (0.5, 0.5, 0.0));
    }
}
