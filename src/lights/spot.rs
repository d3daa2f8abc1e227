//! Spot light: a point emitter whose intensity falls off with the angle θ from its axis.
//!
//! Parameters (scene file):
//! - `position = [x, y, z]` (after `world`, within the coordinate range)
//! - `direction = [x, y, z]` (the axis, need not be unit) or `to = [x, y, z]` (a point on it)
//! - `intensity = [r, g, b]`: intensity I (W/sr) on the axis, ≥ 0
//! - `cone_angle` (degrees in (0, 180], default 30): half-angle from the axis where the falloff
//!   ends (0 beyond)
//! - `falloff_start` (degrees in [0, cone_angle], else refused; default `max(cone_angle − 5,
//!   0)` (pbrt-v4's) for `smoothstep`, `cone_angle · 3/4` (Mitsuba's `beam_width`) for
//!   `linear`): full intensity inside it
//! - `falloff = "smoothstep" | "linear"` (default `smoothstep`): the ramp between the two
//!   angles (below)
//! - `texture` (a `bitmap` or `checkerboard` colour value, e.g. `{ bitmap = "slide.png" }`;
//!   on Mitsuba's uv, so luz's v-up `{ texture = … }` is refused): projected over the cone as
//!   Mitsuba 3's `spot` projects its `texture`: the direction with local coordinates (x, y, z)
//!   reads uv = (½ + ½ x/(z tan cone_angle), ½ + ½ y/(z tan cone_angle)), so the image spans the
//!   square circumscribing the cone's cross-section, its top-left corner (uv (0, 0)) towards
//!   local −x, −y
//! - `up = [x, y, z]` (default `[0, 1, 0]`; not parallel to the axis): orients that frame as a
//!   look-at does: z along the axis, x = normalise(up × z), y = z × x
//!
//! ```toml
//! [[lights]]
//! type = "spot"
//! position = [0.0, 4.0, 0.0]
//! to = [0.0, 0.0, 0.0]
//! intensity = [50.0, 50.0, 50.0]
//! cone_angle = 30.0
//! falloff_start = 25.0
//! ```
//!
//! `smoothstep`, as pbrt-v4's `SpotLight::I`: `I(θ) = I · smoothstep(cos θ; cos cone_angle,
//! cos falloff_start)`, with smoothstep(x; a, b) = 3t² − 2t³, t = clamp((x − a)/(b − a), 0, 1).
//! Power, pbrt-v4's closed form: Φ = I · 2π · ((1 − cos start) + (cos start − cos end)/2).
//!
//! `linear`, as Mitsuba 3's `spot` (`falloff_curve`): 1 for cos θ ≥ cos start, (end − θ)/(end −
//! start) between, 0 for cos θ ≤ cos end. Power: Φ = I · 2π · ((1 − cos s) + (w cos s + sin s −
//! sin e)/w) with s = start, e = end, w = e − s (∫ (e − θ) sin θ dθ over [s, e] = w cos s + sin s
//! − sin e); w = 0 is a hard edge.
//!
//! With a texture, I(ω) is multiplied by its value at ω's uv, and Φ is integrated over the cone
//! by a midpoint rule in (cos θ, φ) when the light is built.
//!
//! A delta light (pdf 1, `pdf_li` 0).

use glam::{Vec2, Vec3};
use std::f32::consts::TAU;

use super::{LightKind, LightSource};
use super::{LightSample, LightSampleContext, SceneSphere};
use crate::geometry::{Frame, Rgb};
use anyhow::{Result, bail};
use serde::{Deserialize, Serialize};

use super::{BuildLight, Light};
use crate::materials::{ColorDesc, Texture};
use crate::scene::{LoadCtx, checks};

/// The ramp between `falloff_start` and `cone_angle` (`falloff`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "snake_case")]
pub enum SpotFalloff {
    /// pbrt-v4's: smoothstep in cos θ.
    #[default]
    Smoothstep,
    /// Mitsuba 3's: linear in the angle θ.
    Linear,
}

/// A `[[lights]]` entry of `type = "spot"` (parameters above).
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
    pub intensity: [f32; 3],
    #[serde(default = "default_cone")]
    pub cone_angle: f32,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub falloff_start: Option<f32>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub falloff: Option<SpotFalloff>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub texture: Option<ColorDesc>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub up: Option<[f32; 3]>,
}

fn default_cone() -> f32 {
    30.0
}

impl BuildLight for Desc {
    fn name(&self) -> Option<&str> {
        self.name.as_deref()
    }

    fn build(&self, cx: &LoadCtx, _name: &str) -> Result<Light> {
        let (position, axis) =
            super::placed_axis(cx, self.position, self.direction, self.to, "a spot light")?;
        if axis.length_squared() == 0.0 {
            bail!("the spot light's axis has zero length");
        }
        checks::point("position", position)?;
        checks::emission("intensity", &self.intensity)?;
        let cone = self.cone_angle;
        if !(cone > 0.0 && cone <= 180.0) {
            bail!("field `cone_angle` is {cone}: it must be in (0, 180] degrees");
        }
        if let Some(s) = self.falloff_start
            && !(s >= 0.0 && s <= cone)
        {
            bail!("field `falloff_start` is {s}: it must be in [0, cone_angle = {cone}]");
        }
        let falloff = self.falloff.unwrap_or_default();
        let start = self.falloff_start.unwrap_or(match falloff {
            SpotFalloff::Smoothstep => (cone - 5.0).max(0.0),
            SpotFalloff::Linear => cone * 0.75,
        });
        let intensity = Vec3::from(self.intensity);
        let mut light =
            SpotLight::new(position, axis, intensity, cone, start).with_falloff(falloff);
        if let Some(t) = &self.texture {
            match t {
                ColorDesc::Rgb(_) => bail!(
                    "field `texture` must be an image or a checkerboard (a constant belongs in \
                     `intensity`)"
                ),
                ColorDesc::Texture { .. } => bail!(
                    "field `texture`: use `{{ bitmap = \"file\" }}` (Mitsuba's uv, upright), not \
                     `{{ texture = … }}` (luz's v-up uv would show it upside down)"
                ),
                _ => {}
            }
            let up = cx
                .world
                .transform_vector3(Vec3::from(self.up.unwrap_or([0.0, 1.0, 0.0])));
            light = light.with_texture(t.texture(cx)?, up)?;
        } else if self.up.is_some() {
            bail!("field `up` orients a `texture`: this spot light has none");
        }
        Ok(Light::Spot(light))
    }
}

#[derive(Clone, Debug)]
pub struct SpotLight {
    pub position: Vec3,
    /// Unit axis.
    pub direction: Vec3,
    pub intensity: Rgb,
    pub cos_falloff_end: f32,
    pub cos_falloff_start: f32,
    falloff: SpotFalloff,
    /// The falloff's end and start angles (radians), for the linear ramp.
    end: f32,
    start: f32,
    projection: Option<Projection>,
    /// Φ integrated with the texture, and the largest I(ω) the integration met (none without
    /// a texture: the closed forms hold).
    textured_phi: Option<(Rgb, Rgb)>,
}

/// A texture projected over the cone (Mitsuba's `direction_to_uv`).
#[derive(Clone, Debug)]
struct Projection {
    texture: Texture,
    /// The local frame's x and y (z is the axis).
    x: Vec3,
    y: Vec3,
    /// tan of the cone angle: the image's half-width at unit distance along the axis.
    tan_end: f32,
}

/// Mitsuba's `falloff_curve`: 1 inside `start`, linear in θ down to 0 at `end`.
fn linear_ramp(cos_theta: f32, cos_end: f32, cos_start: f32, end: f32, start: f32) -> f32 {
    // NaN fails this too: no emission.
    if cos_theta.partial_cmp(&cos_end) != Some(std::cmp::Ordering::Greater) {
        return 0.0;
    }
    if cos_theta >= cos_start || end <= start {
        return 1.0;
    }
    ((end - cos_theta.clamp(-1.0, 1.0).acos()) / (end - start)).clamp(0.0, 1.0)
}

fn smoothstep(x: f32, a: f32, b: f32) -> f32 {
    if a == b {
        return if x < a { 0.0 } else { 1.0 };
    }
    let t = ((x - a) / (b - a)).clamp(0.0, 1.0);
    t * t * (3.0 - 2.0 * t)
}

impl SpotLight {
    /// `cone_angle_deg`: where the falloff ends; `falloff_start_deg`: where it starts (both
    /// half-angles from the axis, degrees; start is clamped to [0, cone_angle]).
    pub fn new(
        position: Vec3,
        direction: Vec3,
        intensity: Rgb,
        cone_angle_deg: f32,
        falloff_start_deg: f32,
    ) -> Self {
        debug_assert!(position.is_finite() && intensity.is_finite());
        debug_assert!(
            direction.length_squared() > 0.0,
            "spot direction must be non-zero"
        );
        let end = cone_angle_deg.clamp(0.0, 180.0);
        let start = falloff_start_deg.clamp(0.0, end);
        SpotLight {
            position,
            direction: direction.normalize(),
            intensity,
            cos_falloff_end: end.to_radians().cos(),
            cos_falloff_start: start.to_radians().cos(),
            falloff: SpotFalloff::Smoothstep,
            end: end.to_radians(),
            start: start.to_radians(),
            projection: None,
            textured_phi: None,
        }
    }

    /// The same light with another ramp between the two angles (a projected texture's Φ is
    /// integrated again, so the order of the `with_` calls does not matter).
    pub fn with_falloff(mut self, falloff: SpotFalloff) -> Self {
        self.falloff = falloff;
        if self.projection.is_some() {
            self.textured_phi = Some(self.integrate_phi(256, 512));
        }
        self
    }

    /// The same light with `texture` projected over its cone, oriented by `up` (see the
    /// module's parameters). Refused for a cone of 90° or more, which has no projection.
    pub fn with_texture(mut self, texture: Texture, up: Vec3) -> Result<Self> {
        if self.end >= std::f32::consts::FRAC_PI_2 {
            bail!(
                "a textured spot light needs `cone_angle` < 90, got {}",
                self.end.to_degrees()
            );
        }
        let z = self.direction;
        let x = up.cross(z).normalize_or_zero();
        if x == Vec3::ZERO || !x.is_finite() {
            bail!(
                "field `up` = {:?} is parallel to the spot light's axis",
                up.to_array()
            );
        }
        self.projection = Some(Projection {
            texture,
            x,
            y: z.cross(x),
            tan_end: self.end.tan(),
        });
        self.textured_phi = Some(self.integrate_phi(256, 512));
        Ok(self)
    }

    /// The falloff factor in [0, 1] at cos θ from the axis.
    fn ramp(&self, cos_theta: f32) -> f32 {
        match self.falloff {
            SpotFalloff::Smoothstep => {
                smoothstep(cos_theta, self.cos_falloff_end, self.cos_falloff_start)
            }
            SpotFalloff::Linear => linear_ramp(
                cos_theta,
                self.cos_falloff_end,
                self.cos_falloff_start,
                self.end,
                self.start,
            ),
        }
    }

    /// Φ = ∫ I(ω) dω over the cone by the midpoint rule, `nc` steps in cos θ and `nphi` in φ,
    /// and the largest I(ω) at the nodes.
    pub fn integrate_phi(&self, nc: usize, nphi: usize) -> (Rgb, Rgb) {
        let frame = self.frame();
        let (c0, dc) = (
            self.cos_falloff_end,
            (1.0 - self.cos_falloff_end) / nc as f32,
        );
        let dphi = TAU / nphi as f32;
        let (mut sum, mut peak) = (glam::DVec3::ZERO, Rgb::ZERO);
        for i in 0..nc {
            let cos_t = c0 + (i as f32 + 0.5) * dc;
            let sin_t = (1.0 - cos_t * cos_t).max(0.0).sqrt();
            for j in 0..nphi {
                let phi = (j as f32 + 0.5) * dphi;
                let local = Vec3::new(sin_t * phi.cos(), sin_t * phi.sin(), cos_t);
                let i = self.i(frame.to_world(local));
                sum += i.as_dvec3();
                peak = peak.max(i);
            }
        }
        ((sum * (dc * dphi) as f64).as_vec3(), peak)
    }

    /// Aimed from `position` at `to`.
    pub fn look_at(position: Vec3, to: Vec3, intensity: Rgb, cone_angle: f32, start: f32) -> Self {
        Self::new(position, to - position, intensity, cone_angle, start)
    }

    /// Intensity (W/sr) emitted along the unit direction `w` (from the light outwards).
    pub fn i(&self, w: Vec3) -> Rgb {
        let cos_theta = w.dot(self.direction);
        let f = self.ramp(cos_theta);
        match &self.projection {
            Some(p) if f > 0.0 => {
                let scale = 0.5 / (cos_theta * p.tan_end);
                let uv = Vec2::new(0.5 + w.dot(p.x) * scale, 0.5 + w.dot(p.y) * scale);
                self.intensity * f * p.texture.eval(uv).max(Rgb::ZERO)
            }
            _ => self.intensity * f,
        }
    }

    /// The light's frame (z along the axis), for tests and emission sampling.
    pub fn frame(&self) -> Frame {
        Frame::from_normal(self.direction)
    }
}

impl LightSource for SpotLight {
    const TYPE_NAME: &'static str = "spot";
    const KIND: LightKind = LightKind::DeltaPosition;

    fn sample_li(&self, ctx: &LightSampleContext, _u: Vec2) -> Option<LightSample> {
        LightSample::from_point_emitter(ctx.p, self.position, |w| self.i(w))
    }

    fn phi(&self, _sphere: &SceneSphere) -> Rgb {
        if let Some((phi, _)) = self.textured_phi {
            return phi;
        }
        let (cs, ce) = (self.cos_falloff_start, self.cos_falloff_end);
        let ramp = match self.falloff {
            SpotFalloff::Smoothstep => (cs - ce) / 2.0,
            SpotFalloff::Linear => {
                let w = self.end - self.start;
                if w > 0.0 {
                    (w * cs + self.start.sin() - self.end.sin()) / w
                } else {
                    0.0
                }
            }
        };
        self.intensity * TAU * ((1.0 - cs) + ramp)
    }

    /// pbrt-v4's spot bounds: the power of an isotropic light of the peak intensity, the
    /// axis cone out to the falloff start, emission up to the falloff end beyond it.
    fn bounds(&self) -> Option<super::LightBounds> {
        let peak = match self.textured_phi {
            Some((_, peak)) => peak,
            None => self.intensity,
        };
        let phi = crate::geometry::luminance(2.0 * TAU * peak);
        let (cs, ce) = (self.cos_falloff_start, self.cos_falloff_end);
        let theta_e = ce.clamp(-1.0, 1.0).acos() - cs.clamp(-1.0, 1.0).acos();
        Some(super::LightBounds {
            min: self.position,
            max: self.position,
            phi,
            w: self.direction.normalize(),
            cos_theta_o: cs,
            cos_theta_e: theta_e.max(0.0).cos(),
            two_sided: false,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn falloff_is_full_inside_start_and_zero_outside_end() {
        let s = SpotLight::new(Vec3::ZERO, -Vec3::Y, Rgb::ONE, 30.0, 20.0);
        assert_eq!(s.i(-Vec3::Y), Rgb::ONE);
        let w = |deg: f32| Vec3::new(deg.to_radians().sin(), -deg.to_radians().cos(), 0.0);
        assert_eq!(s.i(w(19.0)), Rgb::ONE);
        assert_eq!(s.i(w(31.0)), Rgb::ZERO);
        let mid = s.i(w(25.0)).x;
        assert!(mid > 0.0 && mid < 1.0);
        let c = LightSampleContext {
            p: Vec3::new(0.0, -2.0, 0.0),
            n: Vec3::Y,
        };
        let ls = s.sample_li(&c, Vec2::ZERO).unwrap();
        assert!((ls.radiance.x - 0.25).abs() < 1e-6 && ls.delta);
        assert!(
            s.sample_li(
                &LightSampleContext {
                    p: Vec3::Y,
                    n: Vec3::ZERO
                },
                Vec2::ZERO
            )
            .is_none()
        );
    }

    fn dir(deg: f32) -> Vec3 {
        Vec3::new(deg.to_radians().sin(), -deg.to_radians().cos(), 0.0)
    }

    #[test]
    fn the_linear_ramp_is_mitsubas_falloff_curve() {
        let s = SpotLight::new(Vec3::ZERO, -Vec3::Y, Rgb::ONE, 40.0, 20.0)
            .with_falloff(SpotFalloff::Linear);
        assert_eq!(s.i(dir(0.0)), Rgb::ONE);
        assert_eq!(s.i(dir(19.9)), Rgb::ONE);
        for (deg, want) in [(25.0, 0.75), (30.0, 0.5), (35.0, 0.25)] {
            assert!(
                (s.i(dir(deg)).x - want).abs() < 1e-5,
                "{deg}°: {}",
                s.i(dir(deg)).x
            );
        }
        assert_eq!(s.i(dir(40.1)), Rgb::ZERO);
        assert_eq!(s.i(-dir(10.0)), Rgb::ZERO);
        // A hard edge when the two angles meet.
        let hard = SpotLight::new(Vec3::ZERO, -Vec3::Y, Rgb::ONE, 30.0, 30.0)
            .with_falloff(SpotFalloff::Linear);
        assert_eq!((hard.i(dir(29.9)).x, hard.i(dir(30.1)).x), (1.0, 0.0));
    }

    #[test]
    fn closed_form_power_matches_the_integral_of_the_intensity() {
        for falloff in [SpotFalloff::Smoothstep, SpotFalloff::Linear] {
            for (cone, start) in [(40.0, 20.0), (30.0, 30.0), (120.0, 10.0), (5.0, 0.0)] {
                let s = SpotLight::new(Vec3::ZERO, Vec3::Z, Rgb::new(2.0, 1.0, 0.5), cone, start)
                    .with_falloff(falloff);
                let closed = s.phi(&SceneSphere {
                    center: Vec3::ZERO,
                    radius: 1.0,
                });
                let (numeric, _) = s.integrate_phi(2048, 8);
                let rel = ((closed - numeric) / closed).abs().max_element();
                assert!(
                    rel < 2e-3,
                    "{falloff:?} {cone}/{start}: {closed} vs {numeric}"
                );
            }
        }
    }

    fn quadrants() -> Texture {
        // Top-left red, top-right green, bottom-left blue, bottom-right white (uv (0, 0) is the
        // image's top-left).
        let image = crate::image::ImageF32 {
            width: 2,
            height: 2,
            rgb: vec![
                [1.0, 0.0, 0.0],
                [0.0, 1.0, 0.0],
                [0.0, 0.0, 1.0],
                [1.0, 1.0, 1.0],
            ],
        };
        let b = crate::materials::textures::Bitmap::new(
            image,
            crate::materials::textures::WrapMode::Clamp,
            true,
            glam::Affine2::IDENTITY,
        );
        Texture::Bitmap(std::sync::Arc::new(b))
    }

    #[test]
    fn the_texture_is_projected_in_the_look_at_frame() {
        // Axis −y, up +z: local x = up × z = z × (−y) = +x, local y = z × x = +z... (−y) × x.
        let s = SpotLight::new(Vec3::ZERO, -Vec3::Y, Rgb::ONE, 30.0, 30.0)
            .with_falloff(SpotFalloff::Linear)
            .with_texture(quadrants(), Vec3::Z)
            .unwrap();
        let (x, y) = (
            Vec3::Z.cross(-Vec3::Y),
            (-Vec3::Y).cross(Vec3::Z.cross(-Vec3::Y)),
        );
        let at = |a: f32, b: f32| s.i((-Vec3::Y + 0.3 * (a * x + b * y)).normalize());
        assert_eq!(
            at(-1.0, -1.0),
            Rgb::new(1.0, 0.0, 0.0),
            "local −x −y: top-left"
        );
        assert_eq!(
            at(1.0, -1.0),
            Rgb::new(0.0, 1.0, 0.0),
            "local +x −y: top-right"
        );
        assert_eq!(
            at(-1.0, 1.0),
            Rgb::new(0.0, 0.0, 1.0),
            "local −x +y: bottom-left"
        );
        assert_eq!(at(1.0, 1.0), Rgb::ONE);
        // The image spans tan(cone) at unit distance: just inside the cone along +x is still
        // the right half, and the cone still cuts it off.
        assert!(s.i(dir(29.0).normalize()).max_element() > 0.0);
        assert_eq!(s.i(dir(31.0)), Rgb::ZERO);
        // Φ: the four quadrants' mean over the cone (by symmetry, each quadrant a quarter).
        let (phi, peak) = s.textured_phi.unwrap();
        // The texture first and the ramp after give the same Φ.
        let other = SpotLight::new(Vec3::ZERO, -Vec3::Y, Rgb::ONE, 30.0, 30.0)
            .with_texture(quadrants(), Vec3::Z)
            .unwrap()
            .with_falloff(SpotFalloff::Linear);
        assert_eq!(other.textured_phi, s.textured_phi);
        let plain = SpotLight::new(Vec3::ZERO, -Vec3::Y, Rgb::ONE, 30.0, 30.0)
            .with_falloff(SpotFalloff::Linear)
            .phi(&SceneSphere {
                center: Vec3::ZERO,
                radius: 1.0,
            });
        let want = plain * Rgb::new(0.5, 0.5, 0.5);
        assert!(
            ((phi - want) / want).abs().max_element() < 1e-2,
            "{phi} vs {want}"
        );
        assert_eq!(peak, Rgb::ONE);
    }

    #[test]
    fn bad_texture_frames_are_refused() {
        let s = SpotLight::new(Vec3::ZERO, -Vec3::Y, Rgb::ONE, 30.0, 20.0);
        let e = s.clone().with_texture(quadrants(), Vec3::Y).unwrap_err();
        assert!(e.to_string().contains("parallel"), "{e}");
        let wide = SpotLight::new(Vec3::ZERO, -Vec3::Y, Rgb::ONE, 90.0, 20.0);
        assert!(wide.with_texture(quadrants(), Vec3::Z).is_err());
    }
}
