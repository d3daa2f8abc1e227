//! Thin dielectric (a pane of glass of negligible thickness, Mitsuba 3's `thindielectric`): a
//! delta reflection and a straight pass-through, both sides alike.
//!
//! The reflectance sums the pane's internal reflections: with R the Fresnel reflectance of one
//! interface at |cos θ|, R' = R + T²R/(1 − R²) = 2R/(1 + R) and T' = 1 − R'. The sample reflects
//! with probability R' (weight `specular_reflectance`) or passes on along −wo with probability
//! T' (weight `specular_transmittance`), so both weights are the colours alone.
//!
//! | parameter | default | meaning |
//! |---|---|---|
//! | `ior` | 1.5 | η of the pane relative to the medium on both sides |
//! | `specular_reflectance` | 1 | tint of the reflection (a texture) |
//! | `specular_transmittance` | 1 | tint of the pass-through (a texture) |
//!
//! ```toml
//! [materials.window]
//! type = "thindielectric"
//! ior = 1.5
//! ```

use anyhow::Result;
use glam::Vec3;
use serde::{Deserialize, Serialize};

use super::ShadingPoint;
use super::fresnel::fr_dielectric;
use super::{BsdfSample, BuildMaterial, ColorDesc, Material, Texture, check_ior, default_ior};
use crate::scene::LoadCtx;

/// A `[materials.NAME]` table of `type = "thindielectric"` (parameters above).
#[derive(Debug, PartialEq, Serialize, Deserialize, Clone)]
#[serde(deny_unknown_fields)]
pub struct Desc {
    #[serde(default = "default_ior")]
    pub ior: f32,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub specular_reflectance: Option<ColorDesc>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub specular_transmittance: Option<ColorDesc>,
}

impl BuildMaterial for Desc {
    fn images(&self) -> Vec<&str> {
        super::tint_images(&self.specular_reflectance, &self.specular_transmittance)
    }

    fn build(&self, cx: &LoadCtx) -> Result<Material> {
        let (specular_reflectance, specular_transmittance) =
            super::specular_tints(&self.specular_reflectance, &self.specular_transmittance, cx)?;
        Ok(Material::ThinDielectric(ThinDielectric {
            eta: check_ior(self.ior)?,
            specular_reflectance,
            specular_transmittance,
        }))
    }
}

#[derive(Clone, Debug)]
pub struct ThinDielectric {
    pub eta: f32,
    pub specular_reflectance: Option<Texture>,
    pub specular_transmittance: Option<Texture>,
}

impl ThinDielectric {
    /// R' = 2R/(1 + R): the pane's reflectance at `wo`, internal reflections included.
    pub fn reflectance(&self, wo: Vec3) -> f32 {
        let r = fr_dielectric(wo.z.abs(), self.eta);
        2.0 * r / (1.0 + r)
    }

    pub fn sample(&self, wo: Vec3, sp: &ShadingPoint, u_lobe: f32) -> Option<BsdfSample> {
        if wo.z == 0.0 {
            return None;
        }
        let r = self.reflectance(wo);
        let (wi, prob, tint) = if u_lobe < r {
            (Vec3::new(-wo.x, -wo.y, wo.z), r, &self.specular_reflectance)
        } else {
            (-wo, 1.0 - r, &self.specular_transmittance)
        };
        // f |cos θi| / pdf = the tint: the lobe's probability is its share of the energy.
        BsdfSample::delta(wi, super::eval_tint(tint, sp) * (prob / wi.z.abs()), prob)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::Rgb;

    fn pane(eta: f32) -> ThinDielectric {
        ThinDielectric {
            eta,
            specular_reflectance: Some(Texture::Constant(Rgb::new(0.9, 0.8, 0.7))),
            specular_transmittance: Some(Texture::Constant(Rgb::new(0.6, 0.5, 0.4))),
        }
    }

    /// R' + T' = 1 and R' matches the sum of the internal reflections, R + T²R Σ R²ᵏ, at every
    /// angle and from both sides; the sample's weight is exactly the chosen lobe's tint.
    #[test]
    fn energy_and_weights() {
        let p = pane(1.5);
        for k in 1..90 {
            let t = (k as f32).to_radians();
            for side in [1.0f32, -1.0] {
                let wo = Vec3::new(t.sin(), 0.0, side * t.cos());
                let r = fr_dielectric(t.cos(), 1.5) as f64;
                let series: f64 = r + (1.0 - r).powi(2) * r / (1.0 - r * r);
                assert!((p.reflectance(wo) as f64 - series).abs() < 1e-6, "θ = {k}°");
                let refl = p
                    .sample(wo, &ShadingPoint::at(glam::Vec2::ZERO), 0.0)
                    .unwrap();
                let pass = p
                    .sample(wo, &ShadingPoint::at(glam::Vec2::ZERO), 0.9999)
                    .unwrap();
                assert_eq!(refl.wi, Vec3::new(-wo.x, -wo.y, wo.z));
                assert_eq!(pass.wi, -wo);
                assert!((refl.pdf + pass.pdf - 1.0).abs() < 1e-6);
                assert!((refl.weight - Rgb::new(0.9, 0.8, 0.7)).abs().max_element() < 1e-5);
                assert!((pass.weight - Rgb::new(0.6, 0.5, 0.4)).abs().max_element() < 1e-5);
            }
        }
    }

    /// Planted mutation: without the internal reflections (R instead of R'), the series check
    /// fails at every angle.
    #[test]
    fn the_energy_check_catches_a_single_interface() {
        let r = fr_dielectric(0.7, 1.5) as f64;
        let series = r + (1.0 - r).powi(2) * r / (1.0 - r * r);
        assert!((r - series).abs() > 1e-3);
    }
}
