//! Rough conductor: GGX (Trowbridge–Reitz) microfacet reflection with visible-normal sampling
//! (Heitz 2018; pbrt-v4 `ConductorBxDF`), Smith **height-correlated** masking–shadowing
//! G2 = 1/(1 + Λ(wo) + Λ(wi)), and one of three Fresnel models:
//!
//! f(wo, wi) = D(wm) F(wo·wm) G2(wo, wi) / (4 cos θo cos θi),   wm = normalize(wo + wi),
//! pdf(wi) = D_wo(wm) / (4 |wo·wm|),   D_wo(wm) = G1(wo) D(wm) |wo·wm| / cos θo.
//!
//! Parameters:
//! * `roughness`: GGX α (isotropic, default 0.1), or `roughness_u` / `roughness_v` for an
//!   anisotropic lobe (αx along the shading tangent, αy along the bitangent). α < 1e-3 is a
//!   perfect mirror (a delta lobe: `eval` and `pdf` are 0 and `sample` returns `delta`).
//! * exactly one Fresnel source:
//!   * `metal = "gold" | "silver" | "copper" | "aluminium"` (RGB η, k below), or
//!   * `eta = [r, g, b]` and `k = [r, g, b]`: complex IOR, exact conductor Fresnel
//!     (pbrt-v4 `FrComplex`), or
//!   * `specular = [r, g, b]`: Schlick's approximation with that normal-incidence colour.
//!
//! The conductor reflects on both sides of the surface (like pbrt-v4): for wo below the
//! surface both directions are mirrored through the tangent plane.
//!
//! ```toml
//! [materials.gold]
//! type = "conductor"
//! metal = "gold"          # or eta = [0.2, 0.92, 1.1], k = [3.9, 2.45, 2.14]
//! roughness = 0.2         # or roughness_u = 0.1, roughness_v = 0.4
//!
//! [materials.steel]
//! type = "conductor"
//! specular = [0.56, 0.57, 0.58]
//! roughness = 0.35
//! ```
//!
//! The preset η, k are the RGB values of Tungsten's `ComplexIorData.hpp` (B. Bitterli, from
//! the spectral measurements shipped with Mitsuba/PBRT: Au, Ag, Cu, Al), also used by Nori and
//! Yocto/GL.

use glam::{Vec2, Vec3};

use super::BsdfSample;
use super::fresnel::{fr_complex_rgb, schlick};
use super::microfacet::{TrowbridgeReitz, reflect};
use crate::geometry::Rgb;
use anyhow::{Result, anyhow, bail};
use serde::{Deserialize, Serialize};

use super::{BuildMaterial, Material, check_roughness};
use crate::scene::LoadCtx;

/// A `[materials.NAME]` table of `type = "conductor"` (parameters above): GGX, with Fresnel
/// from exactly one of `metal`, `eta` + `k`, `specular` (Schlick).
#[derive(Debug, PartialEq, Serialize, Deserialize, Clone)]
#[serde(deny_unknown_fields)]
pub struct Desc {
    /// Isotropic GGX α (default 0.1); excludes `roughness_u`/`roughness_v`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub roughness: Option<f32>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub roughness_u: Option<f32>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub roughness_v: Option<f32>,
    /// `"gold"`, `"silver"`, `"copper"` or `"aluminium"`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub metal: Option<String>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub eta: Option<[f32; 3]>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub k: Option<[f32; 3]>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub specular: Option<[f32; 3]>,
}

impl Desc {
    fn distribution(&self) -> Result<TrowbridgeReitz> {
        Ok(match (self.roughness, self.roughness_u, self.roughness_v) {
            (r, None, None) => {
                TrowbridgeReitz::isotropic(check_roughness("roughness", r.unwrap_or(0.1))?)
            }
            (None, Some(u), Some(v)) => TrowbridgeReitz::new(
                check_roughness("roughness_u", u)?,
                check_roughness("roughness_v", v)?,
            ),
            _ => {
                bail!("give either `roughness` or both `roughness_u` and `roughness_v`, not a mix")
            }
        })
    }

    fn fresnel(&self) -> Result<ConductorFresnel> {
        Ok(match (&self.metal, self.eta, self.k, self.specular) {
            (Some(m), None, None, None) => {
                ConductorFresnel::metal(Metal::from_name(m).ok_or_else(|| {
                    anyhow!(
                        "unknown metal `{m}` (known: {})",
                        crate::settings::names::<Metal>()
                    )
                })?)
            }
            (None, Some(e), Some(k), None) => {
                if e.iter().chain(k.iter()).any(|&x| x < 0.0) {
                    bail!("fields `eta` and `k` must be ≥ 0");
                }
                ConductorFresnel::Complex {
                    eta: Vec3::from(e),
                    k: Vec3::from(k),
                }
            }
            (None, None, None, Some(s)) => {
                if s.iter().any(|&x| !(0.0..=1.0).contains(&x)) {
                    bail!("field `specular` must be in [0, 1], got {s:?}");
                }
                ConductorFresnel::Schlick(Vec3::from(s))
            }
            _ => bail!("a conductor takes exactly one of `metal`, `eta` with `k`, or `specular`"),
        })
    }
}

impl BuildMaterial for Desc {
    fn build(&self, _cx: &LoadCtx) -> Result<Material> {
        let distrib = self.distribution()?;
        Ok(Material::Conductor(Conductor::new(
            distrib,
            self.fresnel()?,
        )))
    }
}

/// Named metals with RGB complex IOR (η, k).
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Metal {
    #[value(alias = "au")]
    Gold,
    #[value(alias = "ag")]
    Silver,
    #[value(alias = "cu")]
    Copper,
    #[value(aliases = ["aluminum", "al"])]
    Aluminium,
}

impl Metal {
    /// The metal `name` (or its symbol) names, in any case.
    pub fn from_name(name: &str) -> Option<Metal> {
        <Metal as clap::ValueEnum>::from_str(name, true).ok()
    }

    /// (η, k) per RGB channel.
    pub fn eta_k(self) -> (Rgb, Rgb) {
        let (e, k) = match self {
            Metal::Gold => (
                [0.143_118_96, 0.374_957_04, 1.442_478_6],
                [3.983_160_4, 2.385_720_7, 1.603_215_3],
            ),
            Metal::Silver => (
                [0.155_264_65, 0.116_723_3, 0.138_380_7],
                [4.828_343_3, 3.122_246, 2.146_950_4],
            ),
            Metal::Copper => (
                [0.200_437_7, 0.924_033_4, 1.102_212],
                [3.912_948_6, 2.452_847_7, 2.142_188],
            ),
            Metal::Aluminium => (
                [1.657_46, 0.880_368_96, 0.521_228_7],
                [9.223_869, 6.269_523, 4.837_001],
            ),
        };
        (Rgb::from(e), Rgb::from(k))
    }
}

#[derive(Clone, Copy, Debug)]
pub enum ConductorFresnel {
    /// Exact Fresnel of a conductor with complex IOR η + i·k.
    Complex { eta: Rgb, k: Rgb },
    /// Schlick's approximation from the normal-incidence reflectance.
    Schlick(Rgb),
}

impl ConductorFresnel {
    pub fn metal(m: Metal) -> Self {
        let (eta, k) = m.eta_k();
        ConductorFresnel::Complex { eta, k }
    }

    /// Reflectance for |cos| of the angle to the (micro)normal.
    pub fn eval(&self, cos: f32) -> Rgb {
        match *self {
            ConductorFresnel::Complex { eta, k } => fr_complex_rgb(cos, eta, k),
            ConductorFresnel::Schlick(f0) => schlick(cos, f0),
        }
    }
}

#[derive(Clone, Debug)]
pub struct Conductor {
    pub distrib: TrowbridgeReitz,
    pub fresnel: ConductorFresnel,
}

/// Mirror both directions to the +z side when `wo` is below the surface.
#[inline]
fn to_upper(wo: Vec3, wi: Vec3) -> (Vec3, Vec3) {
    if wo.z < 0.0 {
        (
            wo * Vec3::new(1.0, 1.0, -1.0),
            wi * Vec3::new(1.0, 1.0, -1.0),
        )
    } else {
        (wo, wi)
    }
}

impl Conductor {
    pub fn new(distrib: TrowbridgeReitz, fresnel: ConductorFresnel) -> Self {
        Conductor { distrib, fresnel }
    }

    pub fn eval(&self, wo: Vec3, wi: Vec3) -> Rgb {
        if self.distrib.effectively_smooth() {
            return Rgb::ZERO;
        }
        let (wo, wi) = to_upper(wo, wi);
        let (co, ci) = (wo.z, wi.z);
        if co <= 0.0 || ci <= 0.0 {
            return Rgb::ZERO;
        }
        let wm = wo + wi;
        if wm.length_squared() == 0.0 {
            return Rgb::ZERO;
        }
        let wm = wm.normalize();
        let f = self.fresnel.eval(wo.dot(wm).abs());
        f * (self.distrib.d(wm) * self.distrib.g(wo, wi) / (4.0 * co * ci))
    }

    pub fn pdf(&self, wo: Vec3, wi: Vec3) -> f32 {
        if self.distrib.effectively_smooth() {
            return 0.0;
        }
        let (wo, wi) = to_upper(wo, wi);
        if wo.z <= 0.0 || wi.z <= 0.0 {
            return 0.0;
        }
        let wm = wo + wi;
        if wm.length_squared() == 0.0 {
            return 0.0;
        }
        let wm = wm.normalize();
        let dot = wo.dot(wm).abs();
        if dot == 0.0 {
            return 0.0;
        }
        self.distrib.d_vis(wo, wm) / (4.0 * dot)
    }

    pub fn sample(&self, wo: Vec3, u: Vec2) -> Option<BsdfSample> {
        if wo.z == 0.0 {
            return None;
        }
        let flip = wo.z < 0.0;
        let mirror = |v: Vec3| {
            if flip {
                v * Vec3::new(1.0, 1.0, -1.0)
            } else {
                v
            }
        };
        let wo_up = mirror(wo);
        if self.distrib.effectively_smooth() {
            let wi = Vec3::new(-wo_up.x, -wo_up.y, wo_up.z);
            let f = self.fresnel.eval(wo_up.z) / wo_up.z;
            return BsdfSample::delta(mirror(wi), f, 1.0);
        }
        let wm = self.distrib.sample_wm(wo_up, u);
        let wi = reflect(wo_up, wm);
        if wi.z <= 0.0 {
            return None;
        }
        // f and pdf from the same code as eval/pdf, so sample and pdf agree exactly.
        let wi = mirror(wi.normalize());
        BsdfSample::new(wi, self.eval(wo, wi), self.pdf(wo, wi))
    }
}

#[cfg(test)]
mod tests {
    use super::Metal;

    /// Names and symbols, in any case (the scene file and Mitsuba's XML alike).
    #[test]
    fn metals_by_name_and_symbol() {
        for (n, m) in [
            ("gold", Metal::Gold),
            ("AU", Metal::Gold),
            ("Silver", Metal::Silver),
            ("ag", Metal::Silver),
            ("cu", Metal::Copper),
            ("aluminium", Metal::Aluminium),
            ("Aluminum", Metal::Aluminium),
            ("al", Metal::Aluminium),
        ] {
            assert_eq!(Metal::from_name(n), Some(m), "{n}");
        }
        assert_eq!(Metal::from_name("brass"), None);
    }
}
