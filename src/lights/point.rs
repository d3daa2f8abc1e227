//! Point light: an isotropic emitter of intensity `I` (W/sr) at a point; a delta distribution.
//!
//! Parameters (scene file):
//! - `position = [x, y, z]`
//! - `intensity = [r, g, b]` in W/sr, or `power = [r, g, b]` in W (then I = Φ / 4π); ≥ 0
//!
//! The position (after `world`) must lie within the coordinate range (`crate::limits`).
//!
//! ```toml
//! [[lights]]
//! type = "point"
//! position = [0.0, 1.9, 0.0]
//! intensity = [5.0, 5.0, 5.0]
//! ```
//!
//! Incident radiance at distance d is the delta-weighted I/d²: the sample carries pdf 1 and the
//! delta flag, and `pdf_li` is 0 for every direction, so MIS never weights it.

use glam::{Vec2, Vec3};

use super::{LightKind, LightSource};
use super::{LightSample, LightSampleContext, SceneSphere};
use crate::geometry::Rgb;
use anyhow::{Result, bail};
use serde::{Deserialize, Serialize};

use super::{BuildLight, Light};
use crate::scene::{LoadCtx, checks};

/// A `[[lights]]` entry of `type = "point"` (parameters above).
#[derive(Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Desc {
    #[serde(skip_serializing_if = "Option::is_none")]
    pub name: Option<String>,
    pub position: [f32; 3],
    #[serde(skip_serializing_if = "Option::is_none")]
    pub intensity: Option<[f32; 3]>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub power: Option<[f32; 3]>,
}

impl BuildLight for Desc {
    fn name(&self) -> Option<&str> {
        self.name.as_deref()
    }

    fn build(&self, cx: &LoadCtx, _name: &str) -> Result<Light> {
        let position = cx.world.transform_point3(Vec3::from(self.position));
        checks::point("position", position)?;
        for (field, v) in [("intensity", &self.intensity), ("power", &self.power)] {
            if let Some(v) = v {
                checks::emission(field, v)?;
            }
        }
        Ok(Light::Point(match (self.intensity, self.power) {
            (Some(i), None) => PointLight::new(position, Vec3::from(i)),
            (None, Some(p)) => PointLight::from_power(position, Vec3::from(p)),
            _ => bail!("a point light takes exactly one of `intensity` and `power`"),
        }))
    }
}

#[derive(Clone, Debug, PartialEq)]
pub struct PointLight {
    pub position: Vec3,
    pub intensity: Rgb,
}

impl PointLight {
    pub fn new(position: Vec3, intensity: Rgb) -> Self {
        debug_assert!(position.is_finite() && intensity.is_finite());
        PointLight {
            position,
            intensity,
        }
    }

    pub fn from_power(position: Vec3, power: Rgb) -> Self {
        Self::new(position, power / (4.0 * std::f32::consts::PI))
    }
}

impl LightSource for PointLight {
    const TYPE_NAME: &'static str = "point";
    const KIND: LightKind = LightKind::DeltaPosition;

    fn sample_li(&self, ctx: &LightSampleContext, _u: Vec2) -> Option<LightSample> {
        LightSample::from_point_emitter(ctx.p, self.position, |_| self.intensity)
    }

    fn phi(&self, _sphere: &SceneSphere) -> Rgb {
        4.0 * std::f32::consts::PI * self.intensity
    }

    fn bounds(&self) -> Option<super::LightBounds> {
        let phi = crate::geometry::luminance(4.0 * std::f32::consts::PI * self.intensity);
        Some(super::LightBounds::omni(self.position, self.position, phi))
    }
}
