//! Shape light: a `disk` or `cylinder` (Mitsuba's analytic shapes, `src/geometry`) whose
//! surface emits a uniform radiance `L` on the side its normal points to (Mitsuba's `area`
//! emitter), or on both sides with `two_sided`.
//!
//! Parameters (scene file): a `disk` or `cylinder` shape with an `[shapes.emitter]` table:
//! - `emission = [r, g, b]`: emitted radiance L (W/(m²·sr)); a texture is refused
//! - `emission_scale = 1.0` multiplies it
//! - `two_sided = false`: emit from both faces
//! - `name`, and `sampling = "area"` (the only strategy, [`ShapeSampling`])
//!
//! ```toml
//! [[shapes]]
//! type = "disk"
//! center = [0.0, 1.9, 0.0]
//! radius = 0.3
//! transform = [{ rotate = { axis = [1.0, 0.0, 0.0], angle = 90.0 } }]
//! [shapes.emitter]
//! emission = [10.0, 10.0, 10.0]
//! ```
//!
//! Sampling: a point uniform by area (as Mitsuba's `sample_position`: a disk's by the
//! concentric map of the unit disk, a cylinder's at height u₀ and azimuth 2πu₁), density 1/A, converted to solid angle `p = d²/(A·|cos θ_o|)` (d the
//! distance to the point, θ_o between its normal and `−wi`). A point whose emitting side faces
//! away is returned with zero radiance and its density (a cylinder's far wall, which its near
//! wall blocks). `pdf_li` is the density of the point it is given (the first hit along `wi`,
//! found here when it is not given), the one the integrator's MIS weight concerns.
//!
//! Power: Φ = π·A·L (one-sided; twice that two-sided).

use clap::ValueEnum;
use glam::{DVec3, Vec2, Vec3};
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

use super::SceneSphere;
use super::{EmitterHit, LightBounds, LightKind, LightSample, LightSampleContext, LightSource};
use crate::geometry::{Analytic, Rgb};

/// How a [`ShapeLight`] samples: uniformly by area (scene name `"area"`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize, ValueEnum)]
#[serde(rename_all = "snake_case")]
#[value(rename_all = "snake_case")]
pub enum ShapeSampling {
    #[default]
    Area,
}

#[derive(Clone, Debug, PartialEq)]
pub struct ShapeLight {
    pub geom: Analytic,
    /// Emitted radiance L.
    pub radiance: Rgb,
    pub two_sided: bool,
}

impl ShapeLight {
    pub fn new(geom: Analytic, radiance: Rgb, two_sided: bool) -> Self {
        debug_assert!(radiance.is_finite() && geom.area() > 0.0);
        ShapeLight {
            geom,
            radiance,
            two_sided,
        }
    }

    /// The solid-angle density at `p` of the surface point `q` of unit normal `n`:
    /// d²/(A·|cos θ_o|), in f64; with the unit direction and the distance.
    fn density(&self, p: DVec3, q: DVec3, n: DVec3) -> Option<(f64, DVec3, f64)> {
        let v = q - p;
        let d2 = v.length_squared();
        if d2 == 0.0 {
            return None;
        }
        let dist = d2.sqrt();
        let wi = v / dist;
        let pdf = d2 / (self.geom.area() * n.dot(wi).abs());
        (pdf.is_finite() && pdf > 0.0 && pdf <= f32::MAX as f64).then_some((pdf, wi, dist))
    }

    fn emits_towards(&self, n: Vec3, w: Vec3) -> bool {
        self.two_sided || n.dot(w) > 0.0
    }

    /// The first point of the shape along `p + t·w` (t > 0), with its oriented normal.
    pub fn first_hit(&self, p: Vec3, w: Vec3) -> Option<EmitterHit> {
        let t = self.geom.intersect(p, w, 0.0, f32::INFINITY)?;
        let s = self.geom.surface(p.as_dvec3() + w.as_dvec3() * t as f64);
        Some(EmitterHit {
            p: s.p,
            n: s.n,
            prim: 0,
        })
    }
}

impl LightSource for ShapeLight {
    const TYPE_NAME: &'static str = "shape";
    const KIND: LightKind = LightKind::Area;

    /// The point is rounded to f32 (as `p_light`) and its density computed from it and its
    /// f32 normal, exactly as `pdf_li` computes it from a hit carrying them: the two agree
    /// even where the density is ill-conditioned (grazing points of a cylinder).
    fn sample_li(&self, ctx: &LightSampleContext, u: Vec2) -> Option<LightSample> {
        let (q, n) = match &self.geom {
            Analytic::Disk(d) => d.point_at(crate::sampling::warp::concentric_disk(u)),
            Analytic::Cylinder(c) => c.sample(u),
        };
        let (p_light, n_light) = (q.as_vec3(), n.as_vec3());
        let n = n_light.as_dvec3().normalize();
        let (pdf, wi, dist) = self.density(ctx.p.as_dvec3(), p_light.as_dvec3(), n)?;
        let wi = wi.as_vec3();
        Some(LightSample {
            radiance: if self.emits_towards(n_light, -wi) {
                self.radiance
            } else {
                Rgb::ZERO
            },
            wi,
            pdf: pdf as f32,
            dist: dist as f32,
            p_light,
            n_light,
            delta: false,
        })
    }

    /// The density of the point `hit` (the first hit along `wi`, found when `None`).
    fn pdf_li(&self, ctx: &LightSampleContext, wi: Vec3, hit: Option<&EmitterHit>) -> f32 {
        let h = match hit {
            Some(h) => *h,
            None => match self.first_hit(ctx.p, wi) {
                Some(h) => h,
                None => return 0.0,
            },
        };
        let n = h.n.as_dvec3().normalize();
        self.density(ctx.p.as_dvec3(), h.p.as_dvec3(), n)
            .map_or(0.0, |(pdf, _, _)| pdf as f32)
    }

    fn l(&self, hit: &EmitterHit, w: Vec3) -> Rgb {
        if self.emits_towards(hit.n, w) {
            self.radiance
        } else {
            Rgb::ZERO
        }
    }

    fn phi(&self, _sphere: &SceneSphere) -> Rgb {
        let sides = if self.two_sided { 2.0 } else { 1.0 };
        (self.radiance.as_dvec3() * (sides * PI * self.geom.area())).as_vec3()
    }

    /// A disk's box with its normal (both sides when two-sided); a cylinder's box, omni.
    fn bounds(&self) -> Option<LightBounds> {
        let (lo, hi) = self.geom.bounds();
        let (lo, hi) = (lo.as_vec3(), hi.as_vec3());
        let phi = crate::geometry::luminance(self.phi(&SceneSphere {
            center: Vec3::ZERO,
            radius: 0.0,
        }));
        Some(match &self.geom {
            Analytic::Disk(d) => LightBounds {
                min: lo,
                max: hi,
                phi,
                w: d.normal().as_vec3(),
                cos_theta_o: 1.0,
                cos_theta_e: 0.0,
                two_sided: self.two_sided,
            },
            Analytic::Cylinder(_) => LightBounds::omni(lo, hi, phi),
        })
    }

    fn strategy_name(&self) -> &'static str {
        "area"
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::DiskGeom;
    use glam::DMat4;

    fn unit_disk() -> ShapeLight {
        let d = DiskGeom::new(DMat4::IDENTITY, false).unwrap();
        ShapeLight::new(Analytic::Disk(d), Rgb::ONE, false)
    }

    #[test]
    fn a_disk_seen_along_its_axis_has_the_pdf_of_its_centre() {
        let l = unit_disk();
        let ctx = LightSampleContext {
            p: Vec3::new(0.0, 0.0, 2.0),
            n: Vec3::ZERO,
        };
        let pdf = l.pdf_li(&ctx, -Vec3::Z, None);
        assert!((pdf as f64 - 4.0 / PI).abs() < 1e-6, "{pdf}");
        // From behind: the density is the same, the emission zero.
        let back = LightSampleContext {
            p: Vec3::new(0.0, 0.0, -2.0),
            n: Vec3::ZERO,
        };
        let s = l.sample_li(&back, Vec2::splat(0.3)).unwrap();
        assert_eq!(s.radiance, Rgb::ZERO);
        assert!(l.pdf_li(&back, Vec3::Z, None) > 0.0);
        assert_eq!(l.pdf_li(&ctx, Vec3::X, None), 0.0);
        assert!(
            (l.phi(&SceneSphere {
                center: Vec3::ZERO,
                radius: 0.0
            })
            .x as f64
                - PI * PI)
                .abs()
                < 1e-5
        );
    }
}
