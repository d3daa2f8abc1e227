//! Mitsuba 3's microfacet distributions (`microfacet.h`): Beckmann and GGX, anisotropic
//! (α_u along the shading frame's s axis, α_v along t), separable Smith masking
//! G(wi, wo, m) = G1(wi, m) · G1(wo, m), and visible-normal sampling: for GGX Heitz 2018
//! ("Sampling the GGX Distribution of Visible Normals"), for Beckmann Jakob 2014 ("An Improved
//! Visible Normal Sampling Routine for the Beckmann Distribution": a numerical inversion in
//! the erf domain). Beckmann's G1 is Mitsuba's rational fit (< 0.35 % error), so that images
//! match Mitsuba's. α below 10⁻⁴ is raised to 10⁻⁴, as Mitsuba does.
//!
//! All directions are in the local shading frame (normal +z).

use clap::ValueEnum;
use serde::{Deserialize, Serialize};
use std::f64::consts::PI as PI64;

use glam::{Vec2, Vec3};
use pxfm::{f_erf as erf, f_erfinv as erf_inv};

use crate::sampling::warp::concentric_disk;

/// A rough material's `distribution`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize, ValueEnum)]
#[serde(rename_all = "snake_case")]
pub enum MicrofacetKind {
    #[default]
    Beckmann,
    Ggx,
}

impl MicrofacetKind {
    /// The distribution a Mitsuba XML scene names (in any case).
    pub fn from_name(s: &str) -> Option<Self> {
        <Self as clap::ValueEnum>::from_str(s, true).ok()
    }
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Microfacet {
    pub kind: MicrofacetKind,
    pub alpha_u: f32,
    pub alpha_v: f32,
}

impl Microfacet {
    pub fn new(kind: MicrofacetKind, alpha_u: f32, alpha_v: f32) -> Self {
        Microfacet {
            kind,
            alpha_u: alpha_u.max(1e-4),
            alpha_v: alpha_v.max(1e-4),
        }
    }

    /// Normal distribution D(m) (per unit projected area: ∫ D(m) cos θm dm = 1).
    pub fn d(&self, m: Vec3) -> f32 {
        let (au, av) = (self.alpha_u, self.alpha_v);
        let c2 = m.z * m.z;
        let r = match self.kind {
            MicrofacetKind::Beckmann => {
                let e = (m.x / au).powi(2) + (m.y / av).powi(2);
                (-e / c2).exp() / (std::f32::consts::PI * au * av * c2 * c2)
            }
            MicrofacetKind::Ggx => {
                let t = (m.x / au).powi(2) + (m.y / av).powi(2) + m.z * m.z;
                1.0 / (std::f32::consts::PI * au * av * t * t)
            }
        };
        if r * m.z > 1e-20 && r.is_finite() {
            r
        } else {
            0.0
        }
    }

    /// Smith's masking G1(v, m), 0 when v sees the back of m or of the surface.
    pub fn g1(&self, v: Vec3, m: Vec3) -> f32 {
        if v.dot(m) * v.z <= 0.0 {
            return 0.0;
        }
        let xy = (self.alpha_u * v.x).powi(2) + (self.alpha_v * v.y).powi(2);
        if xy == 0.0 {
            return 1.0;
        }
        let tan2 = xy / (v.z * v.z);
        match self.kind {
            MicrofacetKind::Beckmann => {
                let a = 1.0 / tan2.sqrt();
                if a >= 1.6 {
                    1.0
                } else {
                    (3.535 * a + 2.181 * a * a) / (1.0 + 2.276 * a + 2.577 * a * a)
                }
            }
            MicrofacetKind::Ggx => 2.0 / (1.0 + (1.0 + tan2).sqrt()),
        }
    }

    pub fn g(&self, wi: Vec3, wo: Vec3, m: Vec3) -> f32 {
        self.g1(wi, m) * self.g1(wo, m)
    }

    /// The exact Smith G1 (Beckmann: 1/(1 + Λ) with Λ from erf), the one the visible-normal
    /// sampler draws from. [`Microfacet::g1`] keeps Mitsuba's rational fit for the BSDF
    /// value, so images match Mitsuba's; the density uses this one, so it is exactly the
    /// sampler's (the fit is off by up to 0.35 %, which a χ² test sees at grazing angles).
    pub fn g1_exact(&self, v: Vec3, m: Vec3) -> f32 {
        match self.kind {
            MicrofacetKind::Ggx => self.g1(v, m),
            MicrofacetKind::Beckmann => {
                if v.dot(m) * v.z <= 0.0 {
                    return 0.0;
                }
                let xy = (self.alpha_u * v.x).powi(2) + (self.alpha_v * v.y).powi(2);
                if xy == 0.0 {
                    return 1.0;
                }
                let a = (v.z as f64).abs() / (xy as f64).sqrt();
                let lambda = 0.5 * (erf(a) - 1.0) + (-a * a).exp() / (2.0 * a * PI64.sqrt());
                (1.0 / (1.0 + lambda)) as f32
            }
        }
    }

    /// Density of [`Microfacet::sample`] producing `m` seen from `w` (w.z > 0): the
    /// distribution of visible normals D(m) G1(w, m) |w·m| / cos θw (exact G1).
    pub fn pdf(&self, w: Vec3, m: Vec3) -> f32 {
        if w.z <= 0.0 {
            return 0.0;
        }
        self.d(m) * self.g1_exact(w, m) * w.dot(m).abs() / w.z
    }

    /// Samples a visible normal seen from `w` (w.z > 0); returns it with its density.
    pub fn sample(&self, w: Vec3, u: Vec2) -> (Vec3, f32) {
        let wp = Vec3::new(self.alpha_u * w.x, self.alpha_v * w.y, w.z).normalize();
        let s2 = wp.x * wp.x + wp.y * wp.y;
        let (sin_phi, cos_phi) = if s2 <= 4.0 * f32::EPSILON {
            (0.0, 1.0)
        } else {
            let inv = 1.0 / s2.sqrt();
            ((wp.y * inv).clamp(-1.0, 1.0), (wp.x * inv).clamp(-1.0, 1.0))
        };
        let slope = match self.kind {
            MicrofacetKind::Beckmann => beckmann_visible_11(wp.z as f64, u),
            MicrofacetKind::Ggx => ggx_visible_11(wp.z, u),
        };
        let sx = (cos_phi * slope.x - sin_phi * slope.y) * self.alpha_u;
        let sy = (sin_phi * slope.x + cos_phi * slope.y) * self.alpha_v;
        let m = Vec3::new(-sx, -sy, 1.0).normalize();
        (m, self.pdf(w, m))
    }
}

/// Slopes of a visible normal of the unit-roughness Beckmann distribution seen at
/// cos θ = `cos_i`, by Jakob's numerical inversion (three Newton steps in the erf domain).
fn beckmann_visible_11(cos_i: f64, u: Vec2) -> Vec2 {
    let cos_i = cos_i.clamp(1e-7, 1.0);
    let tan_i = (1.0 - cos_i * cos_i).max(0.0).sqrt() / cos_i;
    let cot_i = 1.0 / tan_i;
    let maxval = erf(cot_i);
    let (ux, uy) = (
        (u.x as f64).clamp(1e-6, 1.0 - 1e-6),
        (u.y as f64).clamp(1e-6, 1.0 - 1e-6),
    );
    let inv_sqrt_pi = 1.0 / PI64.sqrt();
    let mut x = maxval - (maxval + 1.0) * erf((-ux.ln()).sqrt());
    let target = ux * (1.0 + maxval + inv_sqrt_pi * tan_i * (-cot_i * cot_i).exp());
    for _ in 0..3 {
        let slope = erf_inv(x.clamp(-1.0 + 1e-15, 1.0 - 1e-15));
        let value = 1.0 + x + inv_sqrt_pi * tan_i * (-slope * slope).exp() - target;
        let derivative = 1.0 - slope * tan_i;
        x -= value / derivative;
    }
    let clampf = |v: f64| v.clamp(-1.0 + 1e-15, 1.0 - 1e-15);
    Vec2::new(
        erf_inv(clampf(x)) as f32,
        erf_inv(clampf(2.0 * uy - 1.0)) as f32,
    )
}

/// Slopes of a visible normal of the unit-roughness GGX distribution (Heitz 2018).
fn ggx_visible_11(cos_i: f32, u: Vec2) -> Vec2 {
    let p = concentric_disk(u);
    let s = 0.5 * (1.0 + cos_i);
    let y = (1.0 - p.x * p.x).max(0.0).sqrt() * (1.0 - s) + p.y * s;
    let x = p.x;
    let z = (1.0 - x * x - y * y).max(0.0).sqrt();
    let sin_i = (1.0 - cos_i * cos_i).max(0.0).sqrt();
    let norm = 1.0 / (sin_i * y + cos_i * z);
    Vec2::new((cos_i * y - sin_i * z) * norm, x * norm)
}

/// Reflection of `w` about the microfacet normal `m`.
pub fn reflect(w: Vec3, m: Vec3) -> Vec3 {
    m * (2.0 * w.dot(m)) - w
}

/// Unpolarised Fresnel reflectance of a conductor with complex IOR η + ik (per channel),
/// Mitsuba's `fresnel_conductor`.
pub fn fresnel_conductor(cos_i: f32, eta: f32, k: f32) -> f32 {
    let c2 = cos_i * cos_i;
    let s2 = 1.0 - c2;
    let s4 = s2 * s2;
    let t1 = eta * eta - k * k - s2;
    let a2pb2 = (t1 * t1 + 4.0 * k * k * eta * eta).max(0.0).sqrt();
    let a = (0.5 * (a2pb2 + t1)).max(0.0).sqrt();
    let term1 = a2pb2 + c2;
    let term2 = 2.0 * cos_i * a;
    let rs = (term1 - term2) / (term1 + term2);
    let term3 = a2pb2 * c2 + s4;
    let term4 = term2 * s2;
    let rp = rs * (term3 - term4) / (term3 + term4);
    0.5 * (rs + rp)
}

/// Mitsuba's dielectric Fresnel: (R, cos θt (signed opposite to cos θi), η_it, η_ti) for
/// cos θi on either side of an interface of relative IOR `eta` (inside over outside).
pub fn fresnel_dielectric(cos_i: f32, eta: f32) -> (f32, f32, f32, f32) {
    let outside = cos_i >= 0.0;
    let (eta_it, eta_ti) = if outside {
        (eta, 1.0 / eta)
    } else {
        (1.0 / eta, eta)
    };
    let ct2 = 1.0 - (1.0 - cos_i * cos_i) * eta_ti * eta_ti;
    let ci = cos_i.abs();
    let ct = ct2.max(0.0).sqrt();
    let r = if eta == 1.0 {
        0.0
    } else if ci == 0.0 {
        1.0
    } else {
        let a_s = (ci - eta_it * ct) / (ci + eta_it * ct);
        let a_p = (ct - eta_it * ci) / (ct + eta_it * ci);
        0.5 * (a_s * a_s + a_p * a_p)
    };
    let r = if ct2 < 0.0 { 1.0 } else { r };
    let cos_t = if cos_i >= 0.0 { -ct } else { ct };
    (r.min(1.0), cos_t, eta_it, eta_ti)
}

/// Refraction of `w` through microfacet normal `m` with Mitsuba's convention.
pub fn refract(w: Vec3, m: Vec3, cos_t: f32, eta_ti: f32) -> Vec3 {
    m * (w.dot(m) * eta_ti + cos_t) - w * eta_ti
}

/// Mitsuba's fit of the hemispherical-average Fresnel reflectance (Egan–Hilgeman below η = 1,
/// d'Eon–Irving above).
pub fn fresnel_diffuse_reflectance(eta: f32) -> f32 {
    let inv = 1.0 / eta;
    if eta < 1.0 {
        0.0636 * inv + eta * (eta * -1.4399 + 0.7099) + 0.6681
    } else {
        let c = [0.919317, -3.4793, 6.75335, -7.80989, 4.98554, -1.36881];
        c.iter().rev().fold(0.0, |acc, &ci| acc * inv + ci)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// ∫ D(m) cos θm dω = 1 and the visible-normal density integrates to 1, by midpoint
    /// quadrature over the hemisphere.
    #[test]
    fn distributions_are_normalised() {
        for kind in [MicrofacetKind::Beckmann, MicrofacetKind::Ggx] {
            let d = Microfacet::new(kind, 0.3, 0.6);
            let w = Vec3::new(0.5, 0.2, 0.8).normalize();
            let (n_t, n_p) = (800, 400);
            let (mut a, mut b) = (0.0f64, 0.0f64);
            for i in 0..n_t {
                let t = (i as f64 + 0.5) / n_t as f64 * PI64 / 2.0;
                for j in 0..n_p {
                    let p = (j as f64 + 0.5) / n_p as f64 * 2.0 * PI64;
                    let m = Vec3::new(
                        (t.sin() * p.cos()) as f32,
                        (t.sin() * p.sin()) as f32,
                        t.cos() as f32,
                    );
                    let dw = t.sin() * (PI64 / 2.0 / n_t as f64) * (2.0 * PI64 / n_p as f64);
                    a += d.d(m) as f64 * m.z as f64 * dw;
                    b += d.pdf(w, m) as f64 * dw;
                }
            }
            assert!((a - 1.0).abs() < 2e-3, "{kind:?} ∫D cos = {a}");
            assert!((b - 1.0).abs() < 2e-3, "{kind:?} ∫VNDF = {b}");
        }
    }

    #[test]
    fn fresnel_matches_known_values() {
        // Normal incidence: ((η − 1)/(η + 1))².
        let (r, ct, _, _) = fresnel_dielectric(1.0, 1.5);
        assert!((r - 0.04).abs() < 1e-6 && (ct + 1.0).abs() < 1e-6);
        // Total internal reflection from inside.
        assert_eq!(fresnel_dielectric(-0.2, 1.5).0, 1.0);
        // A conductor with k = 0 is a dielectric.
        assert!((fresnel_conductor(1.0, 1.5, 0.0) - 0.04).abs() < 1e-6);
        // Egan–Hilgeman / d'Eon fits near the exact 1.5 → 0.0918 (outside-in average).
        assert!((fresnel_diffuse_reflectance(1.5) - 0.0918).abs() < 2e-3);
    }
}
