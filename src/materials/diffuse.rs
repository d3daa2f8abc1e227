//! Lambertian diffuse reflection: f = ρ/π on the side of the normal (both sides with
//! `two_sided`: the BSDF then mirrors `wo` to the +z side). Sampled cosine-weighted, so the
//! sample weight is ρ.
//!
//! * `reflectance`: ρ, an RGB triple or an image texture (default 0.5); each channel in [0, 1], else refused
//!   (a texture's texels outside are clamped, with a warning).
//! * `two_sided`: reflect on both sides (default false: black from behind).
//!
//! ```toml
//! [materials.white]
//! type = "diffuse"
//! reflectance = [0.73, 0.73, 0.73]   # or { texture = "wood.png" }
//! two_sided = false
//! ```

use glam::{Vec2, Vec3};
use std::f32::consts::FRAC_1_PI;

use super::ShadingPoint;
use super::{BsdfSample, Texture};
use crate::geometry::Rgb;
use crate::sampling::warp::{cosine_hemisphere, cosine_hemisphere_pdf};
use anyhow::Result;
use serde::{Deserialize, Serialize};

use super::{BuildMaterial, ColorDesc, Material, default_reflectance};
use crate::scene::LoadCtx;

/// A `[materials.NAME]` table of `type = "diffuse"` (parameters above).
#[derive(Debug, PartialEq, Serialize, Deserialize, Clone)]
#[serde(deny_unknown_fields)]
pub struct Desc {
    #[serde(default = "default_reflectance")]
    pub reflectance: ColorDesc,
    #[serde(default)]
    pub two_sided: bool,
}

impl BuildMaterial for Desc {
    fn images(&self) -> Vec<&str> {
        self.reflectance.images()
    }

    fn build(&self, cx: &LoadCtx) -> Result<Material> {
        Ok(Material::Diffuse(Diffuse {
            reflectance: self.reflectance.reflectance("reflectance", cx)?,
            two_sided: self.two_sided,
        }))
    }
}

#[derive(Clone, Debug)]
pub struct Diffuse {
    pub reflectance: Texture,
    pub two_sided: bool,
}

impl Diffuse {
    fn active(&self, wo: Vec3, wi: Vec3) -> bool {
        wo.z * wi.z > 0.0 && (wo.z > 0.0 || self.two_sided)
    }

    pub fn eval(&self, wo: Vec3, wi: Vec3, sp: &ShadingPoint) -> Rgb {
        if !self.active(wo, wi) {
            return Rgb::ZERO;
        }
        self.reflectance.eval_at(sp) * FRAC_1_PI
    }

    pub fn pdf(&self, wo: Vec3, wi: Vec3) -> f32 {
        if !self.active(wo, wi) {
            return 0.0;
        }
        cosine_hemisphere_pdf(wi.z.abs())
    }

    pub fn sample(&self, wo: Vec3, sp: &ShadingPoint, u: Vec2) -> Option<BsdfSample> {
        if wo.z == 0.0 || (wo.z < 0.0 && !self.two_sided) {
            return None;
        }
        let mut wi = cosine_hemisphere(u);
        if wi.z <= 0.0 {
            return None;
        }
        if wo.z < 0.0 {
            wi.z = -wi.z;
        }
        BsdfSample::new(wi, self.eval(wo, wi, sp), self.pdf(wo, wi))
    }
}
