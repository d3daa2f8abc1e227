//! Mitsuba 3's `blendbsdf`: two materials mixed by a `weight` w (a scalar texture clamped to
//! [0, 1]): f = (1 − w) f₀ + w f₁.
//!
//! Scene file (`type = "blend"`): `weight`, a colour value read as a scalar (required, as in
//! Mitsuba; Mitsuba's `eval_1`: the luminance, or a checkerboard's swapped colours), and
//! `materials`, exactly two material tables: the first weighted by 1 − w, the second by w.
//! A `mask` cannot be one of them (its pass-through is a path event, not a lobe).
//!
//! ```toml
//! [materials.worn]
//! type = "blend"
//! weight = { bitmap = "wear.png" }
//! materials = [{ type = "diffuse", reflectance = [0.3, 0.2, 0.1] },
//!              { type = "mitsuba_conductor", material = "Cu", alpha = 0.2 }]
//! ```
//!
//! Sampling, as Mitsuba 3.9.1's `sample`: u_lobe picks the first material where u_lobe > w
//! (else the second), is rescaled into [0, 1) for it, and the direction it samples gets the
//! mixture's density p = (1 − w) p₀ + w p₁ and throughput ((1 − w) f₀ + w f₁)|cos θ|/p, the
//! other material evaluated there (one-sample MIS over the two). A delta lobe enters with its
//! discrete probability and its delta value, as Mitsuba's does; `eval` and `pdf` are the
//! mixtures of the two materials' (0 for delta lobes).

use anyhow::{Context, Result, bail};
use glam::{Vec2, Vec3};
use serde::{Deserialize, Serialize};

use super::ShadingPoint;
use super::{BsdfSample, BuildMaterial, ColorDesc, Material, MaterialDesc, Texture};
use crate::geometry::Rgb;
use crate::scene::LoadCtx;

/// A `[materials.NAME]` table of `type = "blend"` (parameters above).
#[derive(Debug, PartialEq, Serialize, Deserialize, Clone)]
#[serde(deny_unknown_fields)]
pub struct Desc {
    pub weight: ColorDesc,
    pub materials: [Box<MaterialDesc>; 2],
}

impl BuildMaterial for Desc {
    fn images(&self) -> Vec<&str> {
        let mut v = self.weight.images();
        for m in &self.materials {
            v.extend(m.desc().images());
        }
        v
    }

    fn build(&self, cx: &LoadCtx) -> Result<Material> {
        let mut built = Vec::with_capacity(2);
        for (i, m) in self.materials.iter().enumerate() {
            let m = m
                .desc()
                .build(cx)
                .with_context(|| format!("in `materials[{i}]`"))?;
            if contains_mask(&m) {
                bail!("`materials[{i}]` is (or holds) a `mask`: a blend cannot mix a pass-through");
            }
            built.push(m);
        }
        let [first, second]: [Material; 2] = built.try_into().expect("two materials");
        Ok(Material::Blend(Box::new(Blend {
            weight: cx.scalar_lookups(|| self.weight.reflectance("weight", cx))?,
            first,
            second,
        })))
    }
}

fn contains_mask(m: &Material) -> bool {
    match m {
        Material::Mask(_) => true,
        Material::TwoSided(t) => contains_mask(&t.front) || contains_mask(&t.back),
        Material::Blend(b) => contains_mask(&b.first) || contains_mask(&b.second),
        _ => false,
    }
}

#[derive(Clone, Debug)]
pub struct Blend {
    pub weight: Texture,
    pub first: Material,
    pub second: Material,
}

impl Blend {
    /// w at `sp`, clamped to [0, 1] (NaN counts as 0).
    pub fn w(&self, sp: &ShadingPoint) -> f32 {
        let w = self.weight.eval_1_at(sp);
        if w.is_nan() { 0.0 } else { w.clamp(0.0, 1.0) }
    }

    pub fn eval(&self, wo: Vec3, wi: Vec3, sp: &ShadingPoint) -> Rgb {
        let w = self.w(sp);
        self.first.eval(wo, wi, sp) * (1.0 - w) + self.second.eval(wo, wi, sp) * w
    }

    pub fn pdf(&self, wo: Vec3, wi: Vec3, sp: &ShadingPoint) -> f32 {
        let w = self.w(sp);
        self.first.pdf(wo, wi, sp) * (1.0 - w) + self.second.pdf(wo, wi, sp) * w
    }

    pub fn sample(&self, wo: Vec3, sp: &ShadingPoint, u_lobe: f32, u: Vec2) -> Option<BsdfSample> {
        let w = self.w(sp);
        // Mitsuba's choice (the first where u_lobe > w), with w = 0 and 1 kept exact.
        let first = w < 1.0 && (u_lobe > w || w == 0.0);
        let (chosen, other, p_chosen) = if first {
            (&self.first, &self.second, 1.0 - w)
        } else {
            (&self.second, &self.first, w)
        };
        let u_nested = if first {
            (u_lobe - w) / (1.0 - w)
        } else {
            u_lobe / w
        };
        let s = chosen.sample(wo, sp, u_nested.clamp(0.0, 1.0 - f32::EPSILON / 2.0), u)?;
        let p_other = 1.0 - p_chosen;
        let pdf = p_chosen * s.pdf + p_other * other.pdf(wo, s.wi, sp);
        if !(pdf > 0.0 && pdf.is_finite()) {
            return None;
        }
        // The mixture's f: the chosen lobe's value (a delta's includes its 1/|cos θi|) and the
        // other material's, each with its weight.
        let f = s.f * p_chosen + other.eval(wo, s.wi, sp) * p_other;
        if !f.is_finite() {
            return None;
        }
        Some(BsdfSample {
            wi: s.wi,
            f,
            pdf,
            delta: s.delta,
            weight: f * (s.wi.z.abs() / pdf),
        })
    }
}
