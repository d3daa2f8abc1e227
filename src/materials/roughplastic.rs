//! Mitsuba 3's `roughplastic`: a rough dielectric coating (Beckmann (default) or GGX,
//! isotropic α, default 0.1; `int_ior` default polypropylene 1.49 over `ext_ior` air) on a
//! diffuse base, with internal scattering. Front side only.
//!
//! * specular: f = F(wo·h) D(h) G1(wo, h) G1(wi, h) / (4 cos θo cos θi) (× `specular_reflectance`);
//! * diffuse: f = ρ / (1 − R_i·k) · T(cos θo) T(cos θi) / (η² π), k = 1, or k = ρ when
//!   `nonlinear`.
//!
//! T(μ) is the coating's directional transmittance and R_i the hemispherical average of its
//! internal reflectance, both precomputed as Mitsuba does: T on 64 values of μ in [0, 1]
//! (linear interpolation), each by Gauss–Legendre quadrature (32² nodes) of (1 − F) G1 over
//! the visible-normal sample space; R_i = 2 · mean over the same μ of μ · R(μ), R by
//! 128²-node quadrature of F G1 for the interface seen from inside.
//!
//! Lobe selection: specular with probability ∝ (1 − T(cos θo)) w_s against T(cos θo)(1 − w_s).
//!
//! Scene file (`type = "mitsuba_roughplastic"`): as `mitsuba_plastic` (`diffuse_reflectance`,
//! `specular_reflectance`, `ior` ≠ 1, `nonlinear`) plus `distribution` (`beckmann`, default,
//! or `ggx`) and one constant `alpha` (default 0.1), Mitsuba's being isotropic and untextured.
//! The reflectances, given as RGB, must be in [0, 1] per channel.
//!
//! ```toml
//! [materials.satin]
//! type = "mitsuba_roughplastic"
//! diffuse_reflectance = [0.1, 0.3, 0.6]
//! distribution = "ggx"
//! alpha = 0.2
//! ```

use anyhow::{Result, bail};
use glam::{DVec2, Vec2, Vec3};
use serde::{Deserialize, Serialize};

use super::ShadingPoint;
use super::mi_microfacet::{Microfacet, MicrofacetKind, fresnel_dielectric, reflect, refract};
use super::smoothplastic::{default_plastic_ior, specular_sampling_weight};
use super::{
    BsdfSample, BuildMaterial, ColorDesc, Material, Texture, check_ior, check_roughness,
    default_reflectance,
};
use crate::geometry::Rgb;
use crate::sampling::warp::cosine_hemisphere;
use crate::scene::LoadCtx;

/// A `[materials.NAME]` table of `type = "mitsuba_roughplastic"` (parameters above).
#[derive(Debug, PartialEq, Serialize, Deserialize, Clone)]
#[serde(deny_unknown_fields)]
pub struct Desc {
    #[serde(default = "default_reflectance")]
    pub diffuse_reflectance: ColorDesc,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub specular_reflectance: Option<ColorDesc>,
    #[serde(default = "default_plastic_ior")]
    pub ior: f32,
    #[serde(default)]
    pub nonlinear: bool,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub distribution: Option<MicrofacetKind>,
    #[serde(default = "default_alpha")]
    pub alpha: f32,
}

fn default_alpha() -> f32 {
    0.1
}

impl BuildMaterial for Desc {
    fn images(&self) -> Vec<&str> {
        let mut v = self.diffuse_reflectance.images();
        v.extend(self.specular_reflectance.iter().flat_map(ColorDesc::images));
        v
    }

    fn build(&self, cx: &LoadCtx) -> Result<Material> {
        let kind = self.distribution.unwrap_or_default();
        let eta = check_ior(self.ior)?;
        if eta == 1.0 {
            bail!("field `ior` must differ from 1 (no interface)");
        }
        Ok(Material::RoughPlastic(Box::new(RoughPlastic::new(
            kind,
            check_roughness("alpha", self.alpha)?,
            super::mesh_attribute::with_mean(
                self.diffuse_reflectance
                    .reflectance("diffuse_reflectance", cx)?,
                "diffuse_reflectance",
            )?,
            self.specular_reflectance
                .as_ref()
                .map(|s| s.reflectance("specular_reflectance", cx))
                .transpose()?
                .map(|t| super::mesh_attribute::with_mean(t, "specular_reflectance"))
                .transpose()?,
            eta,
            self.nonlinear,
        ))))
    }
}

const TABLE: usize = 64;

#[derive(Clone, Debug)]
pub struct RoughPlastic {
    pub distr: Microfacet,
    pub diffuse: Texture,
    pub specular: Option<Texture>,
    pub eta: f32,
    pub nonlinear: bool,
    transmittance: Vec<f32>,
    internal_reflectance: f32,
    spec_weight: f32,
}

/// Gauss–Legendre nodes and weights on [−1, 1] (Newton iteration on P_n).
pub fn gauss_legendre(n: usize) -> (Vec<f64>, Vec<f64>) {
    let mut nodes = vec![0.0; n];
    let mut weights = vec![0.0; n];
    for i in 0..n {
        let mut x = (std::f64::consts::PI * (i as f64 + 0.75) / (n as f64 + 0.5)).cos();
        let mut dp = 0.0;
        for _ in 0..100 {
            let (mut p0, mut p1) = (1.0, x);
            for k in 2..=n {
                let p2 = ((2 * k - 1) as f64 * x * p1 - (k - 1) as f64 * p0) / k as f64;
                p0 = p1;
                p1 = p2;
            }
            dp = n as f64 * (x * p1 - p0) / (x * x - 1.0);
            let dx = p1 / dp;
            x -= dx;
            if dx.abs() < 1e-15 {
                break;
            }
        }
        nodes[i] = -x;
        weights[i] = 2.0 / ((1.0 - x * x) * dp * dp);
    }
    (nodes, weights)
}

/// ∫ over the visible-normal sample square of `g(m)`, by an n×n Gauss–Legendre rule.
fn vndf_quadrature(distr: &Microfacet, w: Vec3, n: usize, g: impl Fn(Vec3) -> f64) -> f64 {
    let (nodes, weights) = gauss_legendre(n);
    let mut acc = 0.0;
    for (j, &ny) in nodes.iter().enumerate() {
        for (i, &nx) in nodes.iter().enumerate() {
            let u = DVec2::new(nx * 0.5 + 0.5, ny * 0.5 + 0.5).as_vec2();
            let (m, _) = distr.sample(w, u);
            acc += g(m) * weights[i] * weights[j] * 0.25;
        }
    }
    acc
}

/// Directional transmittance into a rough interface of relative IOR `eta` at cos θ = μ.
pub fn rough_transmittance(distr: &Microfacet, mu: f32, eta: f32) -> f32 {
    let w = Vec3::new((1.0 - mu * mu).max(0.0).sqrt(), 0.0, mu);
    let n = if eta > 1.0 { 32 } else { 128 };
    vndf_quadrature(distr, w, n, |m| {
        let (f, cos_t, _, eta_ti) = fresnel_dielectric(w.dot(m), eta);
        let wt = refract(w, m, cos_t, eta_ti);
        if wt.z * w.z >= 0.0 {
            0.0
        } else {
            (distr.g1(wt, m) * (1.0 - f)) as f64
        }
    }) as f32
}

/// Directional reflectance of a rough interface of relative IOR `eta` at cos θ = μ.
pub fn rough_reflectance(distr: &Microfacet, mu: f32, eta: f32) -> f32 {
    let w = Vec3::new((1.0 - mu * mu).max(0.0).sqrt(), 0.0, mu);
    let n = if eta > 1.0 { 32 } else { 128 };
    vndf_quadrature(distr, w, n, |m| {
        let wr = reflect(w, m);
        if wr.z <= 0.0 || w.z <= 0.0 {
            0.0
        } else {
            (distr.g1(wr, m) * fresnel_dielectric(w.dot(m), eta).0) as f64
        }
    }) as f32
}

impl RoughPlastic {
    pub fn new(
        kind: MicrofacetKind,
        alpha: f32,
        diffuse: Texture,
        specular: Option<Texture>,
        eta: f32,
        nonlinear: bool,
    ) -> Self {
        let distr = Microfacet::new(kind, alpha, alpha);
        let mus: Vec<f32> = (0..TABLE)
            .map(|i| (i as f32 / (TABLE - 1) as f32).max(1e-6))
            .collect();
        let transmittance = mus
            .iter()
            .map(|&mu| rough_transmittance(&distr, mu, eta))
            .collect();
        let internal_reflectance = 2.0
            * mus
                .iter()
                .map(|&mu| (rough_reflectance(&distr, mu, 1.0 / eta) * mu) as f64)
                .sum::<f64>() as f32
            / TABLE as f32;
        let spec_weight = specular_sampling_weight(&diffuse, &specular);
        RoughPlastic {
            distr,
            diffuse,
            specular,
            eta,
            nonlinear,
            transmittance,
            internal_reflectance,
            spec_weight,
        }
    }

    /// The coating's transmittance at cos θ = μ (table lookup).
    pub fn transmittance(&self, mu: f32) -> f32 {
        let x = mu * (TABLE - 1) as f32;
        let i = (x.max(0.0) as usize).min(TABLE - 2);
        let t = x - i as f32;
        self.transmittance[i] * (1.0 - t) + self.transmittance[i + 1] * t
    }

    pub fn internal_reflectance(&self) -> f32 {
        self.internal_reflectance
    }

    fn prob_specular(&self, cos_o: f32) -> f32 {
        let t = self.transmittance(cos_o);
        let ps = (1.0 - t) * self.spec_weight;
        let pd = t * (1.0 - self.spec_weight);
        ps / (ps + pd)
    }

    pub fn eval(&self, wo: Vec3, wi: Vec3, sp: &ShadingPoint) -> Rgb {
        if wo.z <= 0.0 || wi.z <= 0.0 {
            return Rgb::ZERO;
        }
        let h = (wo + wi).normalize();
        let f = fresnel_dielectric(wo.dot(h), self.eta).0;
        let spec = f * self.distr.d(h) * self.distr.g(wo, wi, h) / (4.0 * wo.z * wi.z);
        let tint = self.specular.as_ref().map_or(Rgb::ONE, |s| s.eval_at(sp));
        let rho = self.diffuse.eval_at(sp);
        let k = if self.nonlinear {
            rho * self.internal_reflectance
        } else {
            Rgb::splat(self.internal_reflectance)
        };
        let t = self.transmittance(wo.z) * self.transmittance(wi.z);
        tint * spec + rho / (Rgb::ONE - k) * (t / (self.eta * self.eta * std::f32::consts::PI))
    }

    pub fn pdf(&self, wo: Vec3, wi: Vec3) -> f32 {
        if wo.z <= 0.0 || wi.z <= 0.0 {
            return 0.0;
        }
        let ps = self.prob_specular(wo.z);
        let h = (wo + wi).normalize();
        let spec = self.distr.d(h) * self.distr.g1_exact(wo, h) / (4.0 * wo.z);
        ps * spec + (1.0 - ps) * wi.z / std::f32::consts::PI
    }

    pub fn sample(&self, wo: Vec3, sp: &ShadingPoint, u_lobe: f32, u: Vec2) -> Option<BsdfSample> {
        if wo.z <= 0.0 {
            return None;
        }
        let wi = if u_lobe < self.prob_specular(wo.z) {
            reflect(wo, self.distr.sample(wo, u).0)
        } else {
            cosine_hemisphere(u)
        };
        if wi.z <= 0.0 {
            return None;
        }
        BsdfSample::new(wi, self.eval(wo, wi, sp), self.pdf(wo, wi))
    }
}
