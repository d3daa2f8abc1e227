//! Rough plastic: a Lambertian base of reflectance ρ under a GGX dielectric coating of IOR η
//! and roughness α, coupled so that energy is conserved (the albedo-scaling coupling of
//! Kelemen & Szirmay-Kalos 2001, "A Microfacet Based Coupled Specular-Matte BRDF Model with
//! Importance Sampling", with Mitsuba `roughplastic`'s internal-reflection factor):
//!
//! f = D(wm) F(wo·wm) G2(wo, wi) / (4 cos θo cos θi)                                 (coating)
//!   + (1 − E(θo)) (1 − E(θi)) / (π (1 − Ē)) · ρ (1 − F̄ᵢ) / (1 − ρ F̄ᵢ)              (base)
//!
//! * F: exact dielectric Fresnel; G2: height-correlated Smith; the coating is white.
//! * E(θ) = ∫ f_coating |cos θi| dωi: the coating's directional albedo, tabulated once per
//!   material (65 values of cos θ, each a panelled Gauss–Legendre quadrature over the visible normals, linear
//!   interpolation); Ē = 2∫ E(μ) μ dμ its cosine-weighted average.
//! * F̄ᵢ: the interface's internal diffuse Fresnel reflectance (light bouncing back to the base);
//!   ρ(1 − F̄ᵢ)/(1 − ρF̄ᵢ) sums those bounces (Mitsuba's "nonlinear" option).
//!
//! The base's directional albedo is then (1 − E(θo)) · ρ(1 − F̄ᵢ)/(1 − ρF̄ᵢ), so the total is
//! E(θo) + that ≤ 1, with equality for a white base (ρ = 1): a white plastic is a white
//! furnace, up to the table's interpolation error (~1e-4, see `tests/materials.rs`).
//! The coating is one-sided unless `two_sided`.
//!
//! Sampling: the coating lobe (visible normals) with probability
//! p = E(θo) / (E(θo) + (1 − E(θo))·Y(ρ)) (Y = luminance; p = 1 when both are 0), else the base
//! (cosine hemisphere). `pdf` is the exact mixture p·pdf_coating + (1 − p)·cos θi/π.
//!
//! * `reflectance`: ρ, an RGB triple or a texture (default 0.5); each channel in [0, 1], else refused
//!   (a texture's texels outside are clamped, with a warning).
//! * `roughness`: GGX α of the coating (default 0.1; clamped to ≥ 1e-3: this material has no
//!   delta lobe).
//! * `ior`: η of the coating (default 1.5).
//! * `two_sided`: default false.
//!
//! ```toml
//! [materials.red_plastic]
//! type = "plastic"
//! reflectance = [0.6, 0.05, 0.05]   # or { texture = "albedo.png" }
//! roughness = 0.15
//! ior = 1.5
//! ```

use glam::{Vec2, Vec3};
use std::f32::consts::FRAC_1_PI;

use super::ShadingPoint;
use super::fresnel::fr_dielectric;
use super::microfacet::{SMOOTH_ALPHA, TrowbridgeReitz, reflect};
use super::{BsdfSample, Texture};
use crate::geometry::{Rgb, luminance};
use crate::sampling::warp::cosine_hemisphere;
use anyhow::Result;
use serde::{Deserialize, Serialize};

use super::{
    BuildMaterial, ColorDesc, Material, check_ior, check_roughness, default_ior,
    default_reflectance,
};
use crate::scene::LoadCtx;

/// A `[materials.NAME]` table of `type = "plastic"` (parameters above).
#[derive(Debug, PartialEq, Serialize, Deserialize, Clone)]
#[serde(deny_unknown_fields)]
pub struct Desc {
    #[serde(default = "default_reflectance")]
    pub reflectance: ColorDesc,
    #[serde(default = "default_roughness")]
    pub roughness: f32,
    #[serde(default = "default_ior")]
    pub ior: f32,
    #[serde(default)]
    pub two_sided: bool,
}

fn default_roughness() -> f32 {
    0.1
}

impl BuildMaterial for Desc {
    fn images(&self) -> Vec<&str> {
        self.reflectance.images()
    }

    fn build(&self, cx: &LoadCtx) -> Result<Material> {
        Ok(Material::Plastic(Plastic::new(
            self.reflectance.reflectance("reflectance", cx)?,
            check_roughness("roughness", self.roughness)?,
            check_ior(self.ior)?,
            self.two_sided,
        )))
    }
}

#[derive(Clone, Debug)]
pub struct Plastic {
    pub reflectance: Texture,
    pub distrib: TrowbridgeReitz,
    pub eta: f32,
    pub two_sided: bool,
    /// F̄ᵢ: internal diffuse Fresnel reflectance.
    fdr_int: f32,
    /// E(μ) at μ = k/64, k = 0..=64.
    e_table: Vec<f32>,
    /// 1/(π(1 − Ē)).
    base_norm: f32,
}

const E_TABLE: usize = 64;

/// 5-point Gauss–Legendre nodes and weights on [0, 1].
const GL5: [(f64, f64); 5] = [
    (0.046_910_077_030_668, 0.118_463_442_528_095),
    (0.230_765_344_947_158, 0.239_314_335_249_683),
    (0.5, 0.284_444_444_444_444),
    (0.769_234_655_052_842, 0.239_314_335_249_683),
    (0.953_089_922_969_332, 0.118_463_442_528_095),
];

/// E(μ) of the white GGX dielectric reflection lobe: the mean over visible normals of the
/// sample weight F(wo·wm)·G2/G1(wo), integrated over the unit disk that the visible-normal map
/// warps, in polar coordinates (uniform in r² and φ). The map's tail (grazing microfacets, the
/// horizon cut-off) is squeezed against r² = 1, so the radial panels are geometric,
/// [1 − 2⁻ᵏ, 1 − 2⁻⁽ᵏ⁺¹⁾], each with 5×5-point Gauss–Legendre; the integrand goes to 0
/// continuously at the horizon.
fn coating_albedo(d: &TrowbridgeReitz, eta: f32, mu: f32) -> f32 {
    const RADIAL: i32 = 12;
    // wo lies in the xz plane, so the integrand is even in the disk's x (the y component of wm,
    // along T1 = z × wh): the half-disk φ ∈ [−π/2, π/2] has the same mean.
    const AZIMUTHAL: usize = 3;
    let wo = Vec3::new((1.0 - mu * mu).max(0.0).sqrt(), 0.0, mu);
    let g1 = d.g1(wo) as f64;
    let mut s = 0.0f64;
    for k in 0..RADIAL {
        let lo = 1.0 - 0.5f64.powi(k);
        let hi = if k == RADIAL - 1 {
            1.0
        } else {
            1.0 - 0.5f64.powi(k + 1)
        };
        for &(xa, wa) in &GL5 {
            let r2 = lo + (hi - lo) * xa;
            let r = r2.sqrt();
            for j in 0..AZIMUTHAL {
                for &(xb, wb) in &GL5 {
                    let phi = ((j as f64 + xb) / AZIMUTHAL as f64 - 0.5) * std::f64::consts::PI;
                    let p = Vec2::new((r * phi.cos()) as f32, (r * phi.sin()) as f32);
                    let wm = d.visible_normal_from_disk(wo, p);
                    let wi = reflect(wo, wm);
                    if wi.z > 0.0 {
                        let f = fr_dielectric(wo.dot(wm), eta) as f64;
                        let w = wa * (hi - lo) * wb / AZIMUTHAL as f64;
                        s += w * f * d.g(wo, wi) as f64 / g1;
                    }
                }
            }
        }
    }
    s as f32
}

/// Cosine-weighted hemispherical average ∫₀¹ F(μ) 2μ dμ = ∫₀¹ F(√x) dx (midpoint rule in x).
fn diffuse_fresnel(eta: f32, inside: bool) -> f64 {
    const N: usize = 1 << 14;
    let mut s = 0.0f64;
    for i in 0..N {
        let x = (i as f64 + 0.5) / N as f64;
        let mu = x.sqrt() as f32;
        s += fr_dielectric(if inside { -mu } else { mu }, eta) as f64;
    }
    s / N as f64
}

impl Plastic {
    pub fn new(reflectance: Texture, alpha: f32, eta: f32, two_sided: bool) -> Self {
        let a = alpha.max(SMOOTH_ALPHA);
        let distrib = TrowbridgeReitz::isotropic(a);
        let fi = diffuse_fresnel(eta, true);
        let e_table: Vec<f32> = (0..=E_TABLE)
            .map(|k| coating_albedo(&distrib, eta, (k as f32 / E_TABLE as f32).max(1e-4)))
            .collect();
        let mut m = Plastic {
            reflectance,
            distrib,
            eta,
            two_sided,
            fdr_int: fi as f32,
            e_table,
            base_norm: 0.0,
        };
        // Ē = ∫₀¹ E(√x) dx of the interpolated table, so the base integrates exactly as stated.
        const N: usize = 4096;
        let e_avg = (0..N)
            .map(|i| m.coating_e(((i as f64 + 0.5) / N as f64).sqrt() as f32) as f64)
            .sum::<f64>()
            / N as f64;
        m.base_norm = (FRAC_1_PI as f64 / (1.0 - e_avg).max(1e-6)) as f32;
        m
    }

    /// The coating's directional albedo E(cos θ), interpolated from the table.
    pub fn coating_e(&self, cos: f32) -> f32 {
        let x = cos.clamp(0.0, 1.0) * E_TABLE as f32;
        let i = (x as usize).min(E_TABLE - 1);
        let t = x - i as f32;
        (1.0 - t) * self.e_table[i] + t * self.e_table[i + 1]
    }

    /// `(wo, wi)` mirrored to the +z side when allowed; `None` if the BSDF is zero there.
    fn orient(&self, wo: Vec3, wi: Vec3) -> Option<(Vec3, Vec3)> {
        let flip = Vec3::new(1.0, 1.0, -1.0);
        let (wo, wi) = if wo.z < 0.0 && self.two_sided {
            (wo * flip, wi * flip)
        } else {
            (wo, wi)
        };
        (wo.z > 0.0 && wi.z > 0.0).then_some((wo, wi))
    }

    /// Probability of sampling the coating lobe for this `wo` (upper side).
    pub fn spec_probability(&self, wo: Vec3, sp: &ShadingPoint) -> f32 {
        let f = self.coating_e(wo.z.abs());
        let d = (1.0 - f) * luminance(self.reflectance.eval_at(sp)).max(0.0);
        if f + d > 0.0 { f / (f + d) } else { 1.0 }
    }

    /// The two lobes' densities at `wi`, for tests of the mixture: `(p, pdf_spec, pdf_diffuse)`.
    pub fn lobe_pdfs(&self, wo: Vec3, wi: Vec3, sp: &ShadingPoint) -> (f32, f32, f32) {
        let Some((wo, wi)) = self.orient(wo, wi) else {
            return (self.spec_probability(wo, sp), 0.0, 0.0);
        };
        let p = self.spec_probability(wo, sp);
        let wm = wo + wi;
        let spec = if wm.length_squared() > 0.0 {
            let wm = wm.normalize();
            let dot = wo.dot(wm);
            if dot > 0.0 {
                self.distrib.d_vis(wo, wm) / (4.0 * dot)
            } else {
                0.0
            }
        } else {
            0.0
        };
        (p, spec, wi.z * FRAC_1_PI)
    }

    pub fn eval(&self, wo: Vec3, wi: Vec3, sp: &ShadingPoint) -> Rgb {
        let Some((wo, wi)) = self.orient(wo, wi) else {
            return Rgb::ZERO;
        };
        let (co, ci) = (wo.z, wi.z);
        let wm = wo + wi;
        let spec = if wm.length_squared() > 0.0 {
            let wm = wm.normalize();
            let f = fr_dielectric(wo.dot(wm), self.eta);
            f * self.distrib.d(wm) * self.distrib.g(wo, wi) / (4.0 * co * ci)
        } else {
            0.0
        };
        let rho = self.reflectance.eval_at(sp);
        let t = (1.0 - self.coating_e(co)) * (1.0 - self.coating_e(ci));
        let inner = rho * (1.0 - self.fdr_int) / (Rgb::ONE - rho * self.fdr_int);
        let base = inner * (t * self.base_norm);
        Rgb::splat(spec) + base
    }

    pub fn pdf(&self, wo: Vec3, wi: Vec3, sp: &ShadingPoint) -> f32 {
        let (p, spec, diff) = self.lobe_pdfs(wo, wi, sp);
        p * spec + (1.0 - p) * diff
    }

    pub fn sample(&self, wo: Vec3, sp: &ShadingPoint, u_lobe: f32, u: Vec2) -> Option<BsdfSample> {
        if wo.z == 0.0 || (wo.z < 0.0 && !self.two_sided) {
            return None;
        }
        let flip = wo.z < 0.0;
        let wo_up = if flip {
            wo * Vec3::new(1.0, 1.0, -1.0)
        } else {
            wo
        };
        let p = self.spec_probability(wo_up, sp);
        let wi = if u_lobe < p {
            let wm = self.distrib.sample_wm(wo_up, u);
            reflect(wo_up, wm).normalize()
        } else {
            cosine_hemisphere(u)
        };
        if wi.z <= 0.0 {
            return None;
        }
        let wi = if flip {
            wi * Vec3::new(1.0, 1.0, -1.0)
        } else {
            wi
        };
        BsdfSample::new(wi, self.eval(wo, wi, sp), self.pdf(wo, wi, sp))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn coating_albedo_table_is_sane() {
        let m = Plastic::new(Texture::Constant(Rgb::ONE), 0.1, 1.5, false);
        // Near normal incidence a nearly smooth coating reflects ≈ F(0) = 0.04.
        assert!(
            (m.coating_e(1.0) - 0.04).abs() < 2e-3,
            "{}",
            m.coating_e(1.0)
        );
        assert!(m.e_table.iter().all(|&e| (0.0..=1.0).contains(&e)));
    }

    #[test]
    fn internal_and_external_diffuse_fresnel_obey_the_eta_squared_identity() {
        // 1 − F̄ᵢ = (1 − F̄ₑ)/η² (e.g. Jacques/d'Eon); F̄ₑ(1.5) ≈ 0.092.
        for &eta in &[1.33f32, 1.5, 2.0] {
            let fe = diffuse_fresnel(eta, false);
            let fi = diffuse_fresnel(eta, true);
            let lhs = 1.0 - fi;
            let rhs = (1.0 - fe) / (eta as f64 * eta as f64);
            assert!((lhs - rhs).abs() < 2e-4, "η {eta}: {lhs} vs {rhs}");
        }
        assert!((diffuse_fresnel(1.5, false) - 0.0918).abs() < 2e-3);
    }
}
