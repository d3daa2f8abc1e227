//! Mitsuba 3's `twosided`: a one-sided material on both faces. Seen from the back (cos θo < 0)
//! both directions are mirrored to the front and the back material (by default the front
//! one) is evaluated there, so light never crosses the surface.
//!
//! Scene file (`type = "twosided"`): `front`, a material table, and `back` (default: the
//! front one).
//!
//! ```toml
//! [materials.leaf]
//! type = "twosided"
//! front = { type = "diffuse", reflectance = [0.2, 0.6, 0.1] }
//! ```

use anyhow::{Context, Result};
use glam::{Vec2, Vec3};
use serde::{Deserialize, Serialize};

use super::ShadingPoint;
use super::{BsdfSample, BuildMaterial, Material, MaterialDesc};
use crate::geometry::Rgb;
use crate::scene::LoadCtx;

/// A `[materials.NAME]` table of `type = "twosided"` (parameters above).
#[derive(Debug, PartialEq, Serialize, Deserialize, Clone)]
#[serde(deny_unknown_fields)]
pub struct Desc {
    pub front: Box<MaterialDesc>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub back: Option<Box<MaterialDesc>>,
}

impl BuildMaterial for Desc {
    fn images(&self) -> Vec<&str> {
        let mut v = self.front.desc().images();
        v.extend(self.back.iter().flat_map(|b| b.desc().images()));
        v
    }

    fn build(&self, cx: &LoadCtx) -> Result<Material> {
        let front = self.front.desc().build(cx).context("in `front`")?;
        let back = match &self.back {
            Some(b) => b.desc().build(cx).context("in `back`")?,
            None => front.clone(),
        };
        Ok(Material::TwoSided(Box::new(TwoSided { front, back })))
    }
}

#[derive(Clone, Debug)]
pub struct TwoSided {
    pub front: Material,
    pub back: Material,
}

fn flip(v: Vec3) -> Vec3 {
    Vec3::new(v.x, v.y, -v.z)
}

impl TwoSided {
    pub fn eval(&self, wo: Vec3, wi: Vec3, sp: &ShadingPoint) -> Rgb {
        if wo.z >= 0.0 {
            self.front.eval(wo, wi, sp)
        } else {
            self.back.eval(flip(wo), flip(wi), sp)
        }
    }

    pub fn pdf(&self, wo: Vec3, wi: Vec3, sp: &ShadingPoint) -> f32 {
        if wo.z >= 0.0 {
            self.front.pdf(wo, wi, sp)
        } else {
            self.back.pdf(flip(wo), flip(wi), sp)
        }
    }

    pub fn sample(&self, wo: Vec3, sp: &ShadingPoint, u_lobe: f32, u: Vec2) -> Option<BsdfSample> {
        if wo.z >= 0.0 {
            return self.front.sample(wo, sp, u_lobe, u);
        }
        let mut s = self.back.sample(flip(wo), sp, u_lobe, u)?;
        s.wi = flip(s.wi);
        Some(s)
    }
}
