//! Rough plastic: a Lambertian base of reflectance ρ under a GGX dielectric coating of IOR η
//! and roughness α (after Mitsuba's `roughplastic`, with smooth-interface transmittance for the
//! diffuse part):
//!
//! f = D(wm) F(wo·wm) G2(wo, wi) / (4 cos θo cos θi)                      (coating, white)
//!   + (1 − F(cos θo)) (1 − F(cos θi)) · ρ / (π η² (1 − ρ F̄ᵢ))          (base)
//!
//! F is the exact dielectric Fresnel, G2 the height-correlated Smith term and F̄ᵢ the internal
//! diffuse (cosine-weighted hemispherical) Fresnel reflectance of the interface seen from the
//! inside, computed once by quadrature. The 1/(1 − ρF̄ᵢ) factor sums the light bouncing between
//! base and coating (Mitsuba's "nonlinear" option); 1/η² is the radiance compression on the way
//! in and out. Its directional albedo is (1 − F(θo)) · ρ(1 − F̄ᵢ)/(1 − ρF̄ᵢ) ≤ 1 − F(θo), so the
//! base plus the (at most F-weighted) coating reflect ≤ 1 up to the small difference between
//! F(θo) and the microfacet-averaged Fresnel of the rough coating (checked in
//! `tests/materials.rs`, white base, α ∈ {0.1, 0.5}). The coating is one-sided unless
//! `two_sided`.
//!
//! Sampling: the coating lobe (visible normals) with probability
//! p = F(θo) / (F(θo) + (1 − F(θo))·Y(ρ)) (Y = luminance; p = 1 when ρ = 0), else the base
//! (cosine hemisphere). `pdf` is the exact mixture p·pdf_spec + (1 − p)·cos θi/π.
//!
//! * `reflectance`: ρ, an RGB triple or a texture (default 0.5).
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

use super::fresnel::fr_dielectric;
use super::microfacet::{SMOOTH_ALPHA, TrowbridgeReitz, reflect};
use super::{BsdfSample, Texture};
use crate::geometry::{Rgb, luminance};
use crate::sampling::warp::cosine_hemisphere;

#[derive(Clone, Debug)]
pub struct Plastic {
    pub reflectance: Texture,
    pub distrib: TrowbridgeReitz,
    pub eta: f32,
    pub two_sided: bool,
    /// F̄ᵢ: internal diffuse Fresnel reflectance.
    fdr_int: f32,
    /// (1 − F̄ᵢ)/(1 − F̄ₑ), which equals 1/η² analytically; taken from the same quadrature
    /// so that the base's albedo formula holds to rounding.
    inv_eta2: f32,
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
        let fe = diffuse_fresnel(eta, false);
        let fi = diffuse_fresnel(eta, true);
        Plastic {
            reflectance,
            distrib: TrowbridgeReitz::isotropic(a),
            eta,
            two_sided,
            fdr_int: fi as f32,
            inv_eta2: ((1.0 - fi) / (1.0 - fe)) as f32,
        }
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
    pub fn spec_probability(&self, wo: Vec3, uv: Vec2) -> f32 {
        let f = fr_dielectric(wo.z.abs(), self.eta);
        let d = (1.0 - f) * luminance(self.reflectance.eval(uv)).max(0.0);
        if f + d > 0.0 { f / (f + d) } else { 1.0 }
    }

    /// The two lobes' densities at `wi`, for tests of the mixture: `(p, pdf_spec, pdf_diffuse)`.
    pub fn lobe_pdfs(&self, wo: Vec3, wi: Vec3, uv: Vec2) -> (f32, f32, f32) {
        let Some((wo, wi)) = self.orient(wo, wi) else {
            return (self.spec_probability(wo, uv), 0.0, 0.0);
        };
        let p = self.spec_probability(wo, uv);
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

    pub fn eval(&self, wo: Vec3, wi: Vec3, uv: Vec2) -> Rgb {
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
        let rho = self.reflectance.eval(uv);
        let t = (1.0 - fr_dielectric(co, self.eta)) * (1.0 - fr_dielectric(ci, self.eta));
        let base = rho / (Rgb::ONE - rho * self.fdr_int) * (t * self.inv_eta2 * FRAC_1_PI);
        Rgb::splat(spec) + base
    }

    pub fn pdf(&self, wo: Vec3, wi: Vec3, uv: Vec2) -> f32 {
        let (p, spec, diff) = self.lobe_pdfs(wo, wi, uv);
        p * spec + (1.0 - p) * diff
    }

    pub fn sample(&self, wo: Vec3, uv: Vec2, u_lobe: f32, u: Vec2) -> Option<BsdfSample> {
        if wo.z == 0.0 || (wo.z < 0.0 && !self.two_sided) {
            return None;
        }
        let flip = wo.z < 0.0;
        let wo_up = if flip {
            wo * Vec3::new(1.0, 1.0, -1.0)
        } else {
            wo
        };
        let p = self.spec_probability(wo_up, uv);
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
        BsdfSample::new(wi, self.eval(wo, wi, uv), self.pdf(wo, wi, uv))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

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
