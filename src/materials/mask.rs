//! Mitsuba 3's `mask`: a nested material with an `opacity` (a scalar texture, clamped to
//! [0, 1], default 0.5). With probability 1 − opacity a sampled ray passes straight through:
//! a *null* interaction, a delta event with weight 1 that is a path vertex (it counts toward
//! the maximum depth, as in Mitsuba). Evaluation and density are the nested material's times
//! the opacity. Shadow rays stop at masked surfaces whatever the opacity, as Mitsuba's
//! visibility test does (it does not look at materials), so the expectation matches Mitsuba's.
//!
//! Scene file (`type = "mask"`): `opacity`, a colour value read as a scalar (default 0.5; as
//! RGB in [0, 1] per channel), and
//! `material`, the nested material's table.
//!
//! ```toml
//! [materials.leaf]
//! type = "mask"
//! opacity = { bitmap = "leaf_alpha.png" }
//! material = { type = "diffuse", reflectance = [0.2, 0.6, 0.1] }
//! ```

use anyhow::{Context, Result};
use glam::{Vec2, Vec3};
use serde::{Deserialize, Serialize};

use super::ShadingPoint;
use super::{BsdfSample, BuildMaterial, ColorDesc, Material, MaterialDesc, Texture};
use crate::geometry::Rgb;
use crate::scene::LoadCtx;

/// A `[materials.NAME]` table of `type = "mask"` (parameters above).
#[derive(Debug, PartialEq, Serialize, Deserialize, Clone)]
#[serde(deny_unknown_fields)]
pub struct Desc {
    #[serde(default = "half")]
    pub opacity: ColorDesc,
    pub material: Box<MaterialDesc>,
}

fn half() -> ColorDesc {
    ColorDesc::Rgb([0.5; 3])
}

impl BuildMaterial for Desc {
    fn images(&self) -> Vec<&str> {
        let mut v = self.opacity.images();
        v.extend(self.material.desc().images());
        v
    }

    fn build(&self, cx: &LoadCtx) -> Result<Material> {
        Ok(Material::Mask(Box::new(Mask {
            opacity: cx.scalar_lookups(|| self.opacity.reflectance("opacity", cx))?,
            nested: self.material.desc().build(cx).context("in `material`")?,
        })))
    }
}

#[derive(Clone, Debug)]
pub struct Mask {
    pub opacity: Texture,
    pub nested: Material,
}

impl Mask {
    pub fn opacity(&self, sp: &ShadingPoint) -> f32 {
        let o = self.opacity.eval_1_at(sp);
        if o.is_nan() { 0.0 } else { o.clamp(0.0, 1.0) }
    }

    pub fn eval(&self, wo: Vec3, wi: Vec3, sp: &ShadingPoint) -> Rgb {
        self.nested.eval(wo, wi, sp) * self.opacity(sp)
    }

    pub fn pdf(&self, wo: Vec3, wi: Vec3, sp: &ShadingPoint) -> f32 {
        self.nested.pdf(wo, wi, sp) * self.opacity(sp)
    }

    pub fn sample(&self, wo: Vec3, sp: &ShadingPoint, u_lobe: f32, u: Vec2) -> Option<BsdfSample> {
        let op = self.opacity(sp);
        if u_lobe < op {
            let mut s = self.nested.sample(wo, sp, u_lobe / op, u)?;
            s.f *= op;
            s.pdf *= op;
            return Some(s);
        }
        let pass = 1.0 - op;
        Some(BsdfSample {
            wi: -wo,
            f: Rgb::splat(pass / wo.z.abs().max(1e-8)),
            pdf: pass,
            delta: true,
            weight: Rgb::ONE,
        })
    }
}
