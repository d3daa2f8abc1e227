//! The Trowbridge–Reitz (GGX) microfacet distribution with Smith masking–shadowing, after
//! pbrt-v4 `TrowbridgeReitzDistribution` (§9.6), in the local shading frame (normal = +z).
//!
//! * `d(wm)`: normal distribution, anisotropic with `alpha_x`, `alpha_y`.
//! * `g(wo, wi)`: Smith **height-correlated** masking–shadowing 1/(1 + Λ(wo) + Λ(wi)).
//! * `sample_wm(w, u)`: visible-normal sampling (Heitz 2018, "Sampling the GGX Distribution of
//!   Visible Normals", JCGT 7(4)), with density `d_vis(w, wm) = G1(w)/|cos θ| · D(wm) · |w·wm|`.

use glam::{Vec2, Vec3};
use std::f32::consts::PI;

use crate::sampling::warp::concentric_disk;

/// Below this α a microfacet lobe is treated as a perfectly smooth (delta) interface
/// (pbrt-v4 `EffectivelySmooth`).
pub const SMOOTH_ALPHA: f32 = 1e-3;

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TrowbridgeReitz {
    pub alpha_x: f32,
    pub alpha_y: f32,
}

impl TrowbridgeReitz {
    pub fn new(alpha_x: f32, alpha_y: f32) -> Self {
        TrowbridgeReitz { alpha_x, alpha_y }
    }

    pub fn isotropic(alpha: f32) -> Self {
        Self::new(alpha, alpha)
    }

    pub fn effectively_smooth(&self) -> bool {
        self.alpha_x.max(self.alpha_y) < SMOOTH_ALPHA
    }

    /// D(wm) per steradian of microfacet normal (∫ D cos θm dωm = 1); `wm` unit length.
    /// Written as 1/(π αx αy (x²/αx² + y²/αy² + z²)²), which has no tan θ to overflow.
    pub fn d(&self, wm: Vec3) -> f32 {
        if wm.z <= 0.0 {
            return 0.0;
        }
        let (ax, ay) = (self.alpha_x, self.alpha_y);
        let s = (wm.x / ax).powi(2) + (wm.y / ay).powi(2) + wm.z * wm.z;
        1.0 / (PI * ax * ay * s * s)
    }

    /// Smith Λ(w) = (√(1 + α² tan²θ) − 1)/2 with α along w's azimuth.
    pub fn lambda(&self, w: Vec3) -> f32 {
        let z2 = w.z * w.z;
        if z2 == 0.0 {
            return f32::INFINITY;
        }
        let a2t2 = ((w.x * self.alpha_x).powi(2) + (w.y * self.alpha_y).powi(2)) / z2;
        0.5 * ((1.0 + a2t2).sqrt() - 1.0)
    }

    /// Smith masking G1(w) = 1/(1 + Λ(w)).
    pub fn g1(&self, w: Vec3) -> f32 {
        1.0 / (1.0 + self.lambda(w))
    }

    /// Height-correlated masking–shadowing G2(wo, wi) = 1/(1 + Λ(wo) + Λ(wi)).
    pub fn g(&self, wo: Vec3, wi: Vec3) -> f32 {
        1.0 / (1.0 + self.lambda(wo) + self.lambda(wi))
    }

    /// Distribution of normals visible from `w`: G1(w)/|cos θ(w)| · D(wm) · |w·wm|
    /// (zero for back-facing microfacets, w·wm < 0).
    pub fn d_vis(&self, w: Vec3, wm: Vec3) -> f32 {
        let cos = w.z.abs();
        let dot = w.dot(wm);
        if cos == 0.0 || dot <= 0.0 {
            return 0.0;
        }
        self.g1(w) / cos * self.d(wm) * dot
    }

    /// Samples a visible microfacet normal for `w` (w.z > 0 expected; w is mirrored to the
    /// upper side if not) with density [`TrowbridgeReitz::d_vis`].
    pub fn sample_wm(&self, w: Vec3, u: Vec2) -> Vec3 {
        self.visible_normal_from_disk(w, concentric_disk(u))
    }

    /// The map behind [`TrowbridgeReitz::sample_wm`], from a point `p` of the unit disk: a
    /// uniform `p` gives visible normals with density `d_vis` (also usable for quadrature).
    pub fn visible_normal_from_disk(&self, w: Vec3, p: Vec2) -> Vec3 {
        // Stretch to the hemisphere configuration (α = 1).
        let mut wh = Vec3::new(self.alpha_x * w.x, self.alpha_y * w.y, w.z).normalize();
        if wh.z < 0.0 {
            wh = -wh;
        }
        let t1 = if wh.z < 0.99999 {
            Vec3::Z.cross(wh).normalize()
        } else {
            Vec3::X
        };
        let t2 = wh.cross(t1);
        // Uniform disk point, squashed onto the visible half of the projected hemisphere.
        let mut p = p;
        let h = (1.0 - p.x * p.x).max(0.0).sqrt();
        let t = 0.5 * (1.0 + wh.z);
        p.y = (1.0 - t) * h + t * p.y;
        let pz = (1.0 - p.length_squared()).max(0.0).sqrt();
        let nh = p.x * t1 + p.y * t2 + pz * wh;
        // Unstretch.
        Vec3::new(self.alpha_x * nh.x, self.alpha_y * nh.y, nh.z.max(1e-6)).normalize()
    }
}

/// Mirror reflection of `wo` about the microfacet normal `wm`.
#[inline]
pub fn reflect(wo: Vec3, wm: Vec3) -> Vec3 {
    -wo + 2.0 * wo.dot(wm) * wm
}

#[cfg(test)]
mod tests {
    use super::*;

    /// ∫ D(wm) cos θm dωm = 1 and ∫ D_vis(w, wm) dωm = 1, by midpoint quadrature in
    /// (tan θm / α, φ) where the lobe is smooth.
    #[test]
    fn d_and_visible_normals_are_normalised() {
        for &(ax, ay) in &[(0.05f32, 0.05f32), (0.3, 0.3), (0.8, 0.8), (0.2, 0.6)] {
            let tr = TrowbridgeReitz::new(ax, ay);
            let w = Vec3::new(0.6, 0.2, 0.5).normalize();
            let (nr, np) = (4000usize, 256usize);
            let (mut s1, mut s2) = (0.0f64, 0.0f64);
            for i in 0..nr {
                // θm = atan(a·x), x = q/(1−q): covers [0, π/2).
                let q = (i as f64 + 0.5) / nr as f64;
                let x = q / (1.0 - q);
                let dx = 1.0 / ((1.0 - q) * (1.0 - q)) / nr as f64;
                let a = (ax.max(ay)) as f64;
                let th = (a * x).atan();
                let dth = a / (1.0 + a * a * x * x) * dx;
                for j in 0..np {
                    let ph = (j as f64 + 0.5) / np as f64 * std::f64::consts::TAU;
                    let wm = Vec3::new(
                        (th.sin() * ph.cos()) as f32,
                        (th.sin() * ph.sin()) as f32,
                        th.cos() as f32,
                    );
                    let dw = th.sin() * dth * std::f64::consts::TAU / np as f64;
                    s1 += tr.d(wm) as f64 * th.cos() * dw;
                    s2 += tr.d_vis(w, wm) as f64 * dw;
                }
            }
            assert!((s1 - 1.0).abs() < 2e-3, "α = ({ax}, {ay}): ∫D cos = {s1}");
            assert!((s2 - 1.0).abs() < 2e-3, "α = ({ax}, {ay}): ∫D_vis = {s2}");
        }
    }
}
