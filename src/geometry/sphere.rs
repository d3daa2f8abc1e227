//! Analytic spheres: the shape and its precise ray intersection, shared by the Embree user
//! geometry and the obvhs cross-check.

use glam::Vec3;

/// An analytic sphere; intersected in f64 by a user-geometry callback so that tiny or far
/// spheres keep their precision.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SphereGeom {
    pub center: Vec3,
    pub radius: f32,
}

impl SphereGeom {
    /// Nearest root of |o + t d − c|² = r² inside (tmin, tmax).
    /// Solved in f64 with the numerically stable form of the quadratic.
    pub fn intersect(&self, o: Vec3, d: Vec3, tmin: f32, tmax: f32) -> Option<f32> {
        if self.misses_f32(o, d) {
            return None;
        }
        let oc = o.as_dvec3() - self.center.as_dvec3();
        let dd = d.as_dvec3();
        let a = dd.length_squared();
        let b = oc.dot(dd);
        let r = self.radius as f64;
        // b² − a(|oc|² − r²) computed as a·(r² − |oc − (b/a)d|²) (Hearn-Baker form, RTG ch.7).
        let perp = oc - dd * (b / a);
        let disc = a * (r * r - perp.length_squared());
        if disc < 0.0 || a == 0.0 {
            return None;
        }
        let sq = disc.sqrt();
        // Roots q/a and c/q with q = −(b + sign(b)·√disc): no subtraction of close numbers.
        let q = if b > 0.0 { -b - sq } else { -b + sq };
        let c = oc.length_squared() - r * r;
        let (mut t0, mut t1) = (q / a, if q != 0.0 { c / q } else { q / a });
        if t0 > t1 {
            std::mem::swap(&mut t0, &mut t1);
        }
        for t in [t0, t1] {
            let tf = t as f32;
            if tf > tmin && tf < tmax {
                return Some(tf);
            }
        }
        None
    }
}

impl SphereGeom {
    /// A cheap f32 test that proves a miss: the line passes farther from the centre than r by
    /// more than the f32 error of that distance. oc = o − c is rounded once (relative error
    /// ε), and perp = oc − d·(oc·d/|d|²) adds a few more roundings of terms no larger than
    /// |oc|, so |perp| is within 8ε·|oc| ≈ 4.8e-7·|oc| of its exact value; the margin
    /// 1e-5·(|oc| + r) is 20 times that. Everything it does not reject is solved in f64.
    #[inline]
    fn misses_f32(&self, o: Vec3, d: Vec3) -> bool {
        let oc = o - self.center;
        let a = d.length_squared();
        if !(a > 0.0 && a.is_finite()) {
            return false;
        }
        let perp = oc - d * (oc.dot(d) / a);
        let reach = self.radius + 1e-5 * (oc.length() + self.radius);
        perp.length_squared() > reach * reach
    }
}
