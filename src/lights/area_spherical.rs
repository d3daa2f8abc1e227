//! Solid-angle sampling of area lights (`sampling = "spherical"`), as pbrt-v4 samples triangles
//! and rectangular bilinear patches:
//! - a mesh that is one rectangle (two triangles whose four corners form a rectangle to a
//!   relative 1e-5) is sampled as a spherical rectangle (Ureña et al. 2013) while it subtends
//!   at least 1e-4 sr, else by area;
//! - any other mesh chooses a triangle by area, as area sampling does, and samples it as a
//!   spherical triangle (Arvo 1995) while it subtends between 3e-4 sr and 6.22 sr, else by area;
//! - with a receiver normal (`ctx.n` ≠ 0) the square is first warped by the bilinear density
//!   whose corner weights are max(0.01, |cos θ|) of the polygon's corner directions, which
//!   leans samples towards the receiver's cosine.
//!
//! `pdf_li` recomputes the same choice and, for the warp, maps the direction back to the unit
//! square through the inverse maps, so it returns exactly the density `sample_li` draws from
//! (pmf of the triangle × bilinear density × 1/Ω).

use clap::ValueEnum;
use glam::{DVec2, DVec3, Vec2, Vec3};
use serde::{Deserialize, Serialize};

use super::{AreaLight, EmitterHit, LightSample, LightSampleContext, PointDensity};
use crate::geometry::TriangleBuffers;
use crate::sampling::spherical::{
    SphRect, bilinear_pdf, invert_spherical_triangle_sample, sample_bilinear,
    sample_spherical_triangle, triangle_solid_angle,
};

/// How an area light picks its points (`sampling` in the scene, `--light-sampling`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize, ValueEnum)]
#[serde(rename_all = "snake_case")]
pub enum AreaSampling {
    /// Uniform in area (p(ω) = d²/(A |cos θo|)).
    #[default]
    Area,
    /// Uniform in solid angle, with the cosine warp (this module).
    Spherical,
}

impl AreaSampling {
    pub fn name(self) -> &'static str {
        match self {
            AreaSampling::Area => "area",
            AreaSampling::Spherical => "spherical",
        }
    }
}

/// Triangles subtending less than this (sr) are sampled by area (pbrt-v4's threshold).
pub const MIN_TRIANGLE_SOLID_ANGLE: f64 = 3e-4;
/// ... and more than this (nearly a hemisphere, where Arvo's map loses precision).
pub const MAX_TRIANGLE_SOLID_ANGLE: f64 = 6.22;
/// Rectangles subtending less than this are sampled by area.
pub const MIN_RECTANGLE_SOLID_ANGLE: f64 = 1e-4;
/// Relative tolerance of the rectangle test (right angle and parallelogram).
const RECT_TOLERANCE: f64 = 1e-5;

/// A mesh of two triangles that is a rectangle `s + a·ex + b·ey`, a, b ∈ [0, 1]: triangle
/// `near` holds corner s (a + b ≤ 1), triangle `far` the opposite corner.
#[derive(Clone, Copy, Debug)]
pub(super) struct Rect {
    s: DVec3,
    ex: DVec3,
    ey: DVec3,
    near: u32,
    far: u32,
}

impl Rect {
    pub(super) fn detect(mesh: &TriangleBuffers) -> Option<Rect> {
        if mesh.indices().len() != 2 {
            return None;
        }
        let [t0, t1] = [0, 1].map(|i| mesh.triangle(i).map(|v| v.as_dvec3()));
        // The corner of each triangle that the other lacks; the two shared ones are the diagonal.
        let lone = |t: &[DVec3; 3], other: &[DVec3; 3]| -> Option<usize> {
            let only: Vec<usize> = (0..3).filter(|&i| !other.contains(&t[i])).collect();
            if only.len() == 1 { Some(only[0]) } else { None }
        };
        let (k, l) = (lone(&t0, &t1)?, lone(&t1, &t0)?);
        let (s, far_corner) = (t0[k], t1[l]);
        let (i, j) = (t0[(k + 1) % 3], t0[(k + 2) % 3]);
        let (ex, ey) = (i - s, j - s);
        let (lx, ly) = (ex.length(), ey.length());
        let ok = lx > 0.0
            && ly > 0.0
            && ex.dot(ey).abs() <= RECT_TOLERANCE * lx * ly
            && (i + j - s - far_corner).length() <= RECT_TOLERANCE * lx.max(ly);
        ok.then_some(Rect {
            s,
            ex,
            ey,
            near: 0,
            far: 1,
        })
    }

    fn corners(&self) -> [DVec3; 4] {
        // Bilinear order: (0,0), (1,0), (0,1), (1,1).
        [
            self.s,
            self.s + self.ex,
            self.s + self.ey,
            self.s + self.ex + self.ey,
        ]
    }

    /// Which triangle holds the point q of the rectangle.
    fn prim_of(&self, q: DVec3) -> u32 {
        let d = q - self.s;
        let (a, b) = (
            d.dot(self.ex) / self.ex.length_squared(),
            d.dot(self.ey) / self.ey.length_squared(),
        );
        if a + b <= 1.0 { self.near } else { self.far }
    }
}

/// Corner weights max(0.01, |n · ω|) of the bilinear warp, or `None` without a normal.
fn warp_weights(n: Vec3, p: DVec3, corners: [DVec3; 4]) -> Option<[f64; 4]> {
    if n == Vec3::ZERO {
        return None;
    }
    let n = n.as_dvec3();
    Some(corners.map(|c| n.dot((c - p).normalize_or_zero()).abs().max(0.01)))
}

/// Warps u by the bilinear density (when there are weights): the warped point and its density.
fn warp(u: Vec2, w: Option<[f64; 4]>) -> (DVec2, f64) {
    let u = u.as_dvec2();
    match w {
        Some(w) => {
            let up = sample_bilinear(u, &w);
            (up, bilinear_pdf(up, &w))
        }
        None => (u, 1.0),
    }
}

impl AreaLight {
    pub(super) fn sample_li_spherical(
        &self,
        ctx: &LightSampleContext,
        u: Vec2,
    ) -> Option<LightSample> {
        let p = ctx.p.as_dvec3();
        if let Some(rect) = &self.rect {
            let Some(sr) = SphRect::new(p, rect.s, rect.ex, rect.ey)
                .filter(|r| r.solid_angle >= MIN_RECTANGLE_SOLID_ANGLE)
            else {
                return self.sample_li_area(ctx, u);
            };
            let (up, warp_pdf) = warp(u, warp_weights(ctx.n, p, rect.corners()));
            let q = sr.sample(up);
            let prim = rect.prim_of(q);
            let qf = q.as_vec3();
            let pdf = PointDensity::SolidAngle(warp_pdf / sr.solid_angle);
            return self.light_sample(ctx, prim, qf, self.barycentrics(prim, qf), pdf);
        }
        let table = self.table.as_ref()?;
        let (i, pmf, ur) = table.sample(u.x);
        let prim = i as u32;
        let v = self.mesh.triangle(prim).map(|x| x.as_dvec3());
        let omega = triangle_solid_angle(&v, p);
        if !(MIN_TRIANGLE_SOLID_ANGLE..=MAX_TRIANGLE_SOLID_ANGLE).contains(&omega) {
            // The same triangle and remapped u the area sampler picks.
            return self.sample_li_area(ctx, u);
        }
        let (up, warp_pdf) = warp(Vec2::new(ur, u.y), tri_weights(ctx.n, p, &v));
        let (w, sph_pdf) = sample_spherical_triangle(&v, p, up)?;
        // Where the direction meets the triangle's plane.
        let n = (v[1] - v[0]).cross(v[2] - v[0]);
        let t = (v[0] - p).dot(n) / w.dot(n);
        if !(t.is_finite() && t > 0.0) {
            return None;
        }
        let q = (p + t * w).as_vec3();
        let pdf = PointDensity::SolidAngle(pmf as f64 * warp_pdf * sph_pdf);
        self.light_sample(ctx, prim, q, self.barycentrics(prim, q), pdf)
    }

    pub(super) fn pdf_li_spherical(
        &self,
        ctx: &LightSampleContext,
        wi: Vec3,
        hit: Option<&EmitterHit>,
    ) -> f32 {
        let Some(hit) = hit else { return 0.0 };
        let p = ctx.p.as_dvec3();
        let pdf = if let Some(rect) = &self.rect {
            let Some(sr) = SphRect::new(p, rect.s, rect.ex, rect.ey)
                .filter(|r| r.solid_angle >= MIN_RECTANGLE_SOLID_ANGLE)
            else {
                return self.pdf_li_area(ctx, wi, Some(hit));
            };
            let warp_pdf = match warp_weights(ctx.n, p, rect.corners()) {
                Some(w) => bilinear_pdf(sr.invert(hit.p.as_dvec3()), &w),
                None => 1.0,
            };
            warp_pdf / sr.solid_angle
        } else {
            let pmf = self.triangle_pmf(hit.prim);
            if pmf <= 0.0 {
                return 0.0;
            }
            let v = self.mesh.triangle(hit.prim).map(|x| x.as_dvec3());
            let omega = triangle_solid_angle(&v, p);
            if !(MIN_TRIANGLE_SOLID_ANGLE..=MAX_TRIANGLE_SOLID_ANGLE).contains(&omega) {
                return self.pdf_li_area(ctx, wi, Some(hit));
            }
            let warp_pdf = match tri_weights(ctx.n, p, &v) {
                Some(w) => {
                    let w_dir = wi.as_dvec3().normalize();
                    bilinear_pdf(invert_spherical_triangle_sample(&v, p, w_dir), &w)
                }
                None => 1.0,
            };
            pmf as f64 * warp_pdf / omega
        };
        let pdf = pdf as f32;
        if pdf.is_finite() { pdf } else { 0.0 }
    }
}

/// Arvo's square has corner (0,0) and (1,0) at vertex b (u.y = 0 is the vertex b), (0,1) at a
/// and (1,1) at c: the weights follow that order.
fn tri_weights(n: Vec3, p: DVec3, v: &[DVec3; 3]) -> Option<[f64; 4]> {
    warp_weights(n, p, [v[1], v[1], v[0], v[2]])
}
