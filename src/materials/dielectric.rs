//! Smooth dielectric (glass): a delta reflection lobe and a delta refraction lobe, chosen with
//! probability equal to the exact unpolarised Fresnel reflectance R (pbrt-v4
//! `DielectricBxDF`, smooth case), so every sample has weight 1 (reflection) or 1/η² (refraction).
//!
//! * `ior`: η of the inside (the −z side) relative to the outside (default 1.5). Which side `wo`
//!   is on (sign of `wo.z`) decides whether light enters or leaves; beyond the critical angle
//!   inside, R = 1 (total internal reflection).
//!
//! luz transports **radiance**, which is not conserved across a refracting interface: the
//! refracted sample's f carries the factor 1/η_rel², η_rel = η(wi's side)/η(wo's side)
//! (η when `wo` is outside, 1/η when inside), as in pbrt-v4's `TransportMode::Radiance`: radiance
//! entering glass is compressed by η², leaving it is spread by 1/η². (An importance/light tracer
//! would omit the factor.)
//!
//! ```toml
//! [materials.glass]
//! type = "dielectric"
//! ior = 1.5
//! ```

use glam::Vec3;

use super::BsdfSample;
use super::fresnel::{fr_dielectric, refract};
use crate::geometry::Rgb;
use anyhow::Result;
use serde::{Deserialize, Serialize};

use super::{BuildMaterial, Material, check_ior, default_ior};
use crate::scene::LoadCtx;

/// A `[materials.NAME]` table of `type = "dielectric"` (parameters above).
#[derive(Debug, PartialEq, Serialize, Deserialize, Clone)]
#[serde(deny_unknown_fields)]
pub struct Desc {
    #[serde(default = "default_ior")]
    pub ior: f32,
}

impl BuildMaterial for Desc {
    fn build(&self, _cx: &LoadCtx) -> Result<Material> {
        Ok(Material::Dielectric(Dielectric::new(check_ior(self.ior)?)))
    }
}

#[derive(Clone, Debug)]
pub struct Dielectric {
    pub eta: f32,
}

impl Dielectric {
    pub fn new(eta: f32) -> Self {
        Dielectric { eta }
    }

    /// Fresnel reflectance seen from `wo` (either side).
    pub fn reflectance(&self, wo: Vec3) -> f32 {
        fr_dielectric(wo.z, self.eta)
    }

    pub fn sample(&self, wo: Vec3, u_lobe: f32) -> Option<BsdfSample> {
        if wo.z == 0.0 {
            return None;
        }
        let r = self.reflectance(wo);
        let t = 1.0 - r;
        if u_lobe < r || t <= 0.0 {
            let wi = Vec3::new(-wo.x, -wo.y, wo.z);
            return BsdfSample::delta(wi, Rgb::splat(r / wi.z.abs()), r);
        }
        // Refraction; `refract` flips the normal and η for wo inside.
        let (wi, etap) = refract(wo, Vec3::Z, self.eta)?;
        let wi = wi.normalize();
        if wi.z == 0.0 {
            return None;
        }
        let f = t / wi.z.abs() / (etap * etap);
        BsdfSample::delta(wi, Rgb::splat(f), t)
    }
}
