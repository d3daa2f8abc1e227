//! A procedural sky with a sun, written as an equirectangular EXR (luz's env-map convention:
//! +Y up, u = φ/2π, v = θ/π, direction (sinθ sinφ, cosθ, −sinθ cosφ)). The scenes under
//! `scenes/` use a small map made by it, so they need no downloaded data.

use glam::Vec3;

use crate::output::RgbImage;

#[derive(Clone, Copy, Debug)]
pub struct SkyParams {
    pub width: usize,
    /// Sun elevation above the horizon and azimuth (φ, from −Z towards +X), in degrees.
    pub sun_elevation: f32,
    pub sun_azimuth: f32,
    /// Angular radius of the sun's disk, degrees.
    pub sun_radius: f32,
    /// Radiance of the sun's disk (the sky is of order 1).
    pub sun_radiance: f32,
}

impl Default for SkyParams {
    fn default() -> Self {
        SkyParams {
            width: 256,
            sun_elevation: 35.0,
            sun_azimuth: 60.0,
            sun_radius: 1.5,
            sun_radiance: 2000.0,
        }
    }
}

/// Direction of texel-space coordinates (u, v) in luz's equirectangular convention.
pub fn equirect_direction(u: f32, v: f32) -> Vec3 {
    let (phi, theta) = (u * std::f32::consts::TAU, v * std::f32::consts::PI);
    Vec3::new(
        theta.sin() * phi.sin(),
        theta.cos(),
        -theta.sin() * phi.cos(),
    )
}

pub fn sky(p: &SkyParams) -> RgbImage {
    let (w, h) = (p.width.max(2), (p.width / 2).max(1));
    let el = p.sun_elevation.to_radians();
    let az = p.sun_azimuth.to_radians();
    let sun = Vec3::new(el.cos() * az.sin(), el.sin(), -el.cos() * az.cos());
    let cos_sun = p.sun_radius.to_radians().cos();
    let zenith = Vec3::new(0.25, 0.45, 1.0);
    let horizon = Vec3::new(1.0, 0.95, 0.9);
    let ground = Vec3::new(0.18, 0.16, 0.14);
    let mut pixels = Vec::with_capacity(w * h);
    for j in 0..h {
        for i in 0..w {
            let d = equirect_direction((i as f32 + 0.5) / w as f32, (j as f32 + 0.5) / h as f32);
            let c = if d.y >= 0.0 {
                let t = d.y.powf(0.4);
                let base = horizon.lerp(zenith, t);
                // A soft glow around the sun, then its disk.
                let glow = (d.dot(sun).max(0.0)).powf(64.0) * 4.0;
                let disk = if d.dot(sun) >= cos_sun {
                    p.sun_radiance
                } else {
                    0.0
                };
                base + Vec3::splat(glow + disk)
            } else {
                ground
            };
            pixels.push(c.to_array());
        }
    }
    RgbImage {
        width: w,
        height: h,
        pixels,
    }
}
