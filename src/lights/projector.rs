//! Projector (Mitsuba 3's `projector`): a point light that projects an image through a pinhole,
//! the reciprocal of a perspective camera.
//!
//! Parameters (scene file):
//! - `position = [x, y, z]` (after `world`, within the coordinate range)
//! - `direction = [x, y, z]` (the optical axis, need not be unit) or `to = [x, y, z]`
//! - `up = [x, y, z]` (default `[0, 1, 0]`, not along the axis): the image's up, as a camera's
//!   look-at; the frame is z along the axis, x = normalise(up × z) (the image's left), y = z × x
//! - `irradiance` (a colour value, default `[1, 1, 1]`): the image, on Mitsuba's uv ((0, 0) is
//!   its top-left corner: `{ bitmap = "slide.png" }` shows it upright); ≥ 0
//! - `scale` (default 1, ≥ 0) multiplies it
//! - `fov` (degrees in (0, 180)) along `fov_axis` = `x` (default), `y`, `diagonal`, `smaller` or
//!   `larger` of the image, whose aspect is the texture's resolution (1 for constants and
//!   checkerboards), as Mitsuba's `parse_fov`
//!
//! ```toml
//! [[lights]]
//! type = "projector"
//! position = [0.0, 2.0, 2.0]
//! to = [0.0, 0.0, 0.0]
//! irradiance = { bitmap = "slide.png" }
//! fov = 40.0
//! ```
//!
//! With (x, y, z) the light's local coordinates of a unit direction ω and t = tan(fov_x/2), ω
//! reads the image at u = ½ − ½ x/(z t), v = ½ − ½ a y/(z t) (a = width/height), as Mitsuba's
//! `perspective_projection`; outside [0, 1]² or behind the light (z ≤ 0) nothing is emitted.
//! The intensity is I(ω) = π · scale · irradiance(u, v)/z³, so that a plane at unit distance
//! facing the light receives π · scale · irradiance wherever the image falls (a constant image
//! lights it evenly: Mitsuba's "inverse sensitivity profile").
//!
//! A delta light (pdf 1 and the delta flag, `pdf_li` 0). Power: ω covers z³ dA of the image
//! plane at z = 1, so Φ = π · scale · ∫ irradiance dA = π · scale · (4t²/a) · mean irradiance,
//! the mean taken by a midpoint rule over 512 × 512 points of the image when the light is built.

use std::f32::consts::PI;

use anyhow::{Result, bail};
use glam::{Vec2, Vec3};
use serde::{Deserialize, Serialize};

use super::{BuildLight, Light, LightKind, LightSample, LightSampleContext, LightSource};
use super::{LightBounds, SceneSphere};
use crate::geometry::{Rgb, luminance};
use crate::materials::{ColorDesc, Texture};
use crate::scene::{LoadCtx, checks};

/// Which image axis `fov` spans (Mitsuba's `fov_axis`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "snake_case")]
pub enum FovAxis {
    #[default]
    X,
    Y,
    Diagonal,
    /// The shorter side (x when width < height).
    Smaller,
    /// The longer side.
    Larger,
}

/// The field of view along x (degrees) of `fov` along `axis` for an image of aspect
/// width/height (Mitsuba's `parse_fov`).
pub fn fov_x(fov: f64, axis: FovAxis, aspect: f64) -> f64 {
    let axis = match axis {
        FovAxis::Smaller if aspect > 1.0 => FovAxis::Y,
        FovAxis::Smaller => FovAxis::X,
        FovAxis::Larger if aspect > 1.0 => FovAxis::X,
        FovAxis::Larger => FovAxis::Y,
        a => a,
    };
    match axis {
        FovAxis::Y => (2.0 * ((0.5 * fov.to_radians()).tan() * aspect).atan()).to_degrees(),
        FovAxis::Diagonal => {
            let d = 2.0 * (0.5 * fov.to_radians()).tan();
            let w = d / (1.0 + 1.0 / (aspect * aspect)).sqrt();
            (2.0 * (w * 0.5).atan()).to_degrees()
        }
        _ => fov,
    }
}

/// A `[[lights]]` entry of `type = "projector"` (parameters above).
#[derive(Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Desc {
    #[serde(skip_serializing_if = "Option::is_none")]
    pub name: Option<String>,
    pub position: [f32; 3],
    #[serde(skip_serializing_if = "Option::is_none")]
    pub direction: Option<[f32; 3]>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub to: Option<[f32; 3]>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub up: Option<[f32; 3]>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub irradiance: Option<ColorDesc>,
    #[serde(default = "default_scale")]
    pub scale: f32,
    pub fov: f64,
    #[serde(default, skip_serializing_if = "is_default_axis")]
    pub fov_axis: FovAxis,
}

fn default_scale() -> f32 {
    1.0
}

fn is_default_axis(a: &FovAxis) -> bool {
    *a == FovAxis::X
}

impl BuildLight for Desc {
    fn name(&self) -> Option<&str> {
        self.name.as_deref()
    }

    fn build(&self, cx: &LoadCtx, _name: &str) -> Result<Light> {
        let (position, axis) =
            super::placed_axis(cx, self.position, self.direction, self.to, "a projector")?;
        checks::point("position", position)?;
        checks::non_negative("scale", self.scale)?;
        let irradiance = self.irradiance.clone().unwrap_or(ColorDesc::Rgb([1.0; 3]));
        match &irradiance {
            ColorDesc::Rgb(c) => checks::emission("irradiance", c)?,
            ColorDesc::Texture { .. } => bail!(
                "field `irradiance`: use `{{ bitmap = \"file\" }}` (Mitsuba's uv, upright), not \
                 `{{ texture = … }}` (luz's v-up uv would show it upside down)"
            ),
            _ => {}
        }
        if !(self.fov > 0.0 && self.fov < 180.0) {
            bail!(
                "field `fov` is {}: it must be in (0, 180) degrees",
                self.fov
            );
        }
        let up = cx
            .world
            .transform_vector3(Vec3::from(self.up.unwrap_or([0.0, 1.0, 0.0])));
        let texture = irradiance.texture(cx)?;
        let (w, h) = texture.resolution();
        let fov_x = fov_x(self.fov, self.fov_axis, w as f64 / h as f64);
        if !(fov_x > 0.0 && fov_x < 180.0) {
            bail!("the projector's field of view along x is {fov_x}°: it must be in (0, 180)");
        }
        let light = ProjectorLight::new(position, axis, up, texture, self.scale, fov_x as f32)?;
        Ok(Light::Projector(light))
    }
}

#[derive(Clone, Debug)]
pub struct ProjectorLight {
    pub position: Vec3,
    /// The light's frame: x (the image's left), y (its up), z (the unit axis).
    x: Vec3,
    y: Vec3,
    z: Vec3,
    irradiance: Texture,
    scale: f32,
    /// tan(fov_x / 2), and the image's aspect (width / height).
    tan_half: f32,
    aspect: f32,
    /// Φ and the largest intensity met while integrating it (for the light BVH's bounds).
    phi: Rgb,
    peak: Rgb,
}

impl ProjectorLight {
    /// A projector at `position` along `axis`, its image's up towards `up`, with a field of
    /// view of `fov_x` degrees along the image's x.
    pub fn new(
        position: Vec3,
        axis: Vec3,
        up: Vec3,
        irradiance: Texture,
        scale: f32,
        fov_x: f32,
    ) -> Result<Self> {
        let z = axis.normalize_or_zero();
        let x = up.cross(z).normalize_or_zero();
        if z == Vec3::ZERO || x == Vec3::ZERO || !x.is_finite() {
            bail!(
                "the projector's axis {:?} is zero or parallel to `up` {:?}",
                axis.to_array(),
                up.to_array()
            );
        }
        let (w, h) = irradiance.resolution();
        let mut light = ProjectorLight {
            position,
            x,
            y: z.cross(x),
            z,
            irradiance,
            scale,
            tan_half: (0.5 * fov_x.to_radians()).tan(),
            aspect: w as f32 / h as f32,
            phi: Rgb::ZERO,
            peak: Rgb::ZERO,
        };
        (light.phi, light.peak) = light.integrate(512);
        Ok(light)
    }

    /// The image point (u, v) that the unit direction `w` (from the light) reads, and its local
    /// z, or `None` outside the image or behind the light.
    fn image_point(&self, w: Vec3) -> Option<(Vec2, f32)> {
        let lz = w.dot(self.z);
        if lz.partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater) {
            return None;
        }
        let k = 0.5 / (lz * self.tan_half);
        let uv = Vec2::new(
            0.5 - w.dot(self.x) * k,
            0.5 - self.aspect * w.dot(self.y) * k,
        );
        let inside = (0.0..=1.0).contains(&uv.x) && (0.0..=1.0).contains(&uv.y);
        inside.then_some((uv, lz))
    }

    /// Intensity (W/sr) along the unit direction `w` from the light.
    pub fn i(&self, w: Vec3) -> Rgb {
        match self.image_point(w) {
            Some((uv, lz)) => {
                let e = self.irradiance.eval(uv).max(Rgb::ZERO);
                e * (PI * self.scale / (lz * lz * lz))
            }
            None => Rgb::ZERO,
        }
    }

    /// Φ = π · scale · (image area at z = 1) · (mean irradiance by an n × n midpoint rule; a
    /// constant's exactly), and the largest intensity there (at the corners' 1/z³ at most).
    fn integrate(&self, n: usize) -> (Rgb, Rgb) {
        let corner = 1.0 / (1.0 + self.tan_half.powi(2) * (1.0 + 1.0 / self.aspect.powi(2)));
        // A constant image's mean is itself (and the sum below would give it exactly).
        let (mean, peak) = match &self.irradiance {
            Texture::Constant(c) => (c.max(Rgb::ZERO), c.max(Rgb::ZERO)),
            t => {
                let (mut sum, mut peak) = (glam::DVec3::ZERO, Rgb::ZERO);
                for j in 0..n {
                    for i in 0..n {
                        let uv =
                            Vec2::new((i as f32 + 0.5) / n as f32, (j as f32 + 0.5) / n as f32);
                        let e = t.eval(uv).max(Rgb::ZERO);
                        sum += e.as_dvec3();
                        peak = peak.max(e);
                    }
                }
                ((sum / (n * n) as f64).as_vec3(), peak)
            }
        };
        let area = 4.0 * self.tan_half * self.tan_half / self.aspect;
        let peak = peak * (PI * self.scale / corner.powf(1.5));
        (mean * (PI * self.scale * area), peak)
    }
}

impl LightSource for ProjectorLight {
    const TYPE_NAME: &'static str = "projector";
    const KIND: LightKind = LightKind::DeltaPosition;

    fn sample_li(&self, ctx: &LightSampleContext, _u: Vec2) -> Option<LightSample> {
        LightSample::from_point_emitter(ctx.p, self.position, |w| self.i(w))
    }

    fn phi(&self, _sphere: &SceneSphere) -> Rgb {
        self.phi
    }

    /// pbrt-v4's projection-light bounds: the axis, a cone out to the image's corners, and the
    /// power of an isotropic light of the peak intensity.
    fn bounds(&self) -> Option<LightBounds> {
        let t = self.tan_half;
        let corner = Vec3::new(t, t / self.aspect, 1.0).normalize();
        Some(LightBounds {
            min: self.position,
            max: self.position,
            phi: luminance(4.0 * PI * self.peak),
            w: self.z,
            cos_theta_o: corner.z,
            cos_theta_e: 1.0,
            two_sided: false,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn projector(irradiance: Texture, fov: f32) -> ProjectorLight {
        ProjectorLight::new(Vec3::ZERO, -Vec3::Y, -Vec3::Z, irradiance, 2.0, fov).unwrap()
    }

    #[test]
    fn a_constant_image_lights_a_facing_plane_evenly() {
        // Along −y with up −z: the frame's x = up × z = (−z) × (−y) = −x.
        let p = projector(Texture::Constant(Rgb::new(0.5, 1.0, 0.25)), 60.0);
        let want = PI * 2.0 * Rgb::new(0.5, 1.0, 0.25);
        for q in [
            Vec3::new(0.0, -1.0, 0.0),
            Vec3::new(0.4, -1.0, 0.3),
            Vec3::new(-0.5, -1.0, -0.5),
        ] {
            let d = q.length();
            let w = q / d;
            // Irradiance on the plane y = −1: I cos θ / d² with cos θ = −w.y.
            let e = p.i(w) * (-w.y) / (d * d);
            assert!(
                ((e - want) / want).abs().max_element() < 1e-5,
                "{q}: {e} vs {want}"
            );
        }
        // Outside the image (tan 30° = 0.577 at unit distance) and behind the light.
        assert_eq!(p.i(Vec3::new(0.6, -1.0, 0.0).normalize()), Rgb::ZERO);
        assert_eq!(p.i(Vec3::Y), Rgb::ZERO);
    }

    #[test]
    fn power_is_the_integral_of_the_intensity() {
        let p = projector(Texture::Constant(Rgb::ONE), 50.0);
        // Monte Carlo of I over the sphere (uniform directions, fixed stream).
        let mut s = crate::sampling::SampleStream::new(3, 0, 0, 0);
        let n = 400_000;
        let mut sum = 0.0f64;
        for _ in 0..n {
            let w = crate::sampling::warp::uniform_sphere(s.next_2d());
            sum += p.i(w).x as f64;
        }
        let mc = sum * 4.0 * std::f64::consts::PI / n as f64;
        let phi = p
            .phi(&SceneSphere {
                center: Vec3::ZERO,
                radius: 1.0,
            })
            .x as f64;
        assert!((mc / phi - 1.0).abs() < 0.02, "MC {mc} vs Φ {phi}");
    }

    #[test]
    fn fov_axes_follow_mitsuba() {
        assert_eq!(fov_x(40.0, FovAxis::X, 2.0), 40.0);
        let y = fov_x(40.0, FovAxis::Y, 2.0);
        assert!(((0.5 * y.to_radians()).tan() - 2.0 * (20f64).to_radians().tan()).abs() < 1e-12);
        assert_eq!(fov_x(40.0, FovAxis::Smaller, 2.0), y);
        assert_eq!(fov_x(40.0, FovAxis::Larger, 2.0), 40.0);
        assert_eq!(fov_x(40.0, FovAxis::Smaller, 0.5), 40.0);
    }
}
