//! Directional light: parallel light from infinitely far away (the sun, as a delta).
//!
//! Parameters (scene file):
//! - `direction = [x, y, z]`: the direction the light TRAVELS (need not be unit), or
//!   `from = [x, y, z]` and `to = [x, y, z]` (travels from `from` towards `to`)
//! - `irradiance = [r, g, b]`: E (W/m²) on a surface facing the light, ≥ 0
//!
//! ```toml
//! [[lights]]
//! type = "directional"
//! from = [1.0, 4.0, 2.0]
//! to = [0.0, 0.0, 0.0]
//! irradiance = [3.0, 3.0, 3.0]
//! ```
//!
//! A delta light: the sample is `wi = −direction` with `radiance = E` (so E·cos θ arrives on a
//! surface), pdf 1, `dist = ∞` (shadow rays run to infinity) and `pdf_li` = 0. `p_light` is
//! `ctx.p + FAR·wi`, a stand-in far point; `n_light` is the travel direction. Power as pbrt:
//! Φ = E·π·R² with R the scene's bounding-sphere radius (the light crossing that sphere's disk).

use glam::{Vec2, Vec3};
use std::f32::consts::PI;

use super::{LightKind, LightSource};
use super::{LightSample, LightSampleContext, SceneSphere};
use crate::geometry::Rgb;
use anyhow::{Result, bail};
use serde::{Deserialize, Serialize};

use super::{BuildLight, Light};
use crate::scene::{LoadCtx, checks};

/// Distance of the stand-in `p_light` along `wi`.
pub const FAR: f32 = 1e30;

/// A `[[lights]]` entry of `type = "directional"` (parameters above).
#[derive(Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Desc {
    #[serde(skip_serializing_if = "Option::is_none")]
    pub name: Option<String>,
    /// Direction the light travels; or `from`/`to`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub direction: Option<[f32; 3]>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub from: Option<[f32; 3]>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub to: Option<[f32; 3]>,
    /// Irradiance on a surface facing the light (W/m²).
    pub irradiance: [f32; 3],
}

impl BuildLight for Desc {
    fn name(&self) -> Option<&str> {
        self.name.as_deref()
    }

    fn build(&self, cx: &LoadCtx, _name: &str) -> Result<Light> {
        let world = cx.world;
        let dir = match (self.direction, self.from, self.to) {
            (Some(d), None, None) => world.transform_vector3(Vec3::from(d)),
            (None, Some(f), Some(t)) => world.transform_vector3(Vec3::from(t) - Vec3::from(f)),
            _ => bail!("a directional light takes `direction`, or `from` and `to`"),
        };
        if dir.length_squared() == 0.0 {
            bail!("the light's direction has zero length");
        }
        checks::emission("irradiance", &self.irradiance)?;
        let irradiance = Vec3::from(self.irradiance);
        Ok(Light::Directional(DirectionalLight::new(dir, irradiance)))
    }
}

#[derive(Clone, Debug, PartialEq)]
pub struct DirectionalLight {
    /// Unit direction the light travels.
    pub direction: Vec3,
    pub irradiance: Rgb,
}

impl DirectionalLight {
    pub fn new(direction: Vec3, irradiance: Rgb) -> Self {
        debug_assert!(direction.is_finite() && direction.length_squared() > 0.0);
        debug_assert!(irradiance.is_finite());
        DirectionalLight {
            direction: direction.normalize(),
            irradiance,
        }
    }

    /// Light travelling from `from` towards `to`.
    pub fn from_to(from: Vec3, to: Vec3, irradiance: Rgb) -> Self {
        Self::new(to - from, irradiance)
    }
}

impl LightSource for DirectionalLight {
    const TYPE_NAME: &'static str = "directional";
    const KIND: LightKind = LightKind::DeltaDirection;

    fn sample_li(&self, ctx: &LightSampleContext, _u: Vec2) -> Option<LightSample> {
        let wi = -self.direction;
        Some(LightSample {
            radiance: self.irradiance,
            wi,
            pdf: 1.0,
            dist: f32::INFINITY,
            p_light: ctx.p + FAR * wi,
            n_light: self.direction,
            delta: true,
        })
    }

    fn phi(&self, sphere: &SceneSphere) -> Rgb {
        self.irradiance * (PI * sphere.radius * sphere.radius)
    }
}
