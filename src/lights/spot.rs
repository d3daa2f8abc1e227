//! Spot light: a point emitter whose intensity falls off with the angle θ from its axis.
//!
//! Parameters (scene file):
//! - `position = [x, y, z]` (after `world`, within the coordinate range)
//! - `direction = [x, y, z]` (the axis, need not be unit) or `to = [x, y, z]` (a point on it)
//! - `intensity = [r, g, b]`: intensity I (W/sr) on the axis, ≥ 0
//! - `cone_angle` (degrees in (0, 180], default 30): half-angle from the axis where the falloff
//!   ends (0 beyond)
//! - `falloff_start` (degrees in [0, cone_angle], else refused; pbrt's default is
//!   `max(cone_angle − 5, 0)`):
//!   full intensity inside it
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
//! Falloff as in pbrt-v4's `SpotLight::I`: `I(θ) = I · smoothstep(cos θ; cos cone_angle,
//! cos falloff_start)`, with smoothstep(x; a, b) = 3t² − 2t³, t = clamp((x − a)/(b − a), 0, 1).
//! A delta light (pdf 1, `pdf_li` 0). Power, pbrt-v4's closed form for this falloff:
//! Φ = I · 2π · ((1 − cos start) + (cos start − cos end)/2).

use glam::{Vec2, Vec3};
use std::f32::consts::TAU;

use super::{LightKind, LightSource};
use super::{LightSample, LightSampleContext, SceneSphere};
use crate::geometry::{Frame, Rgb};
use anyhow::{Result, bail};
use serde::{Deserialize, Serialize};

use super::{BuildLight, Light};
use crate::scene::{LoadCtx, checks};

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
}

fn default_cone() -> f32 {
    30.0
}

impl BuildLight for Desc {
    fn name(&self) -> Option<&str> {
        self.name.as_deref()
    }

    fn build(&self, cx: &LoadCtx, _name: &str) -> Result<Light> {
        let world = cx.world;
        let position = world.transform_point3(Vec3::from(self.position));
        let axis = match (self.direction, self.to) {
            (Some(d), None) => world.transform_vector3(Vec3::from(d)),
            (None, Some(t)) => world.transform_point3(Vec3::from(t)) - position,
            _ => bail!("a spot light takes exactly one of `direction` and `to`"),
        };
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
        let start = self
            .falloff_start
            .unwrap_or((self.cone_angle - 5.0).max(0.0));
        let intensity = Vec3::from(self.intensity);
        Ok(Light::Spot(SpotLight::new(
            position,
            axis,
            intensity,
            self.cone_angle,
            start,
        )))
    }
}

#[derive(Clone, Debug, PartialEq)]
pub struct SpotLight {
    pub position: Vec3,
    /// Unit axis.
    pub direction: Vec3,
    pub intensity: Rgb,
    pub cos_falloff_end: f32,
    pub cos_falloff_start: f32,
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
        }
    }

    /// Aimed from `position` at `to`.
    pub fn look_at(position: Vec3, to: Vec3, intensity: Rgb, cone_angle: f32, start: f32) -> Self {
        Self::new(position, to - position, intensity, cone_angle, start)
    }

    /// Intensity (W/sr) emitted along the unit direction `w` (from the light outwards).
    pub fn i(&self, w: Vec3) -> Rgb {
        let cos_theta = w.dot(self.direction);
        self.intensity * smoothstep(cos_theta, self.cos_falloff_end, self.cos_falloff_start)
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
        let (cs, ce) = (self.cos_falloff_start, self.cos_falloff_end);
        self.intensity * TAU * ((1.0 - cs) + (cs - ce) / 2.0)
    }

    /// pbrt-v4's spot bounds: the power of an isotropic light of the peak intensity, the
    /// axis cone out to the falloff start, emission up to the falloff end beyond it.
    fn bounds(&self) -> Option<super::LightBounds> {
        let phi = crate::geometry::luminance(2.0 * TAU * self.intensity);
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
}
