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

    /// [`Self::intersect`] after a cheap f32 proof that both roots lie outside (tmin, tmax),
    /// for packet lanes: Embree's packet traversal reaches a sphere in an order chosen for the
    /// whole packet, so a lane often arrives having already found a nearer hit (single-ray
    /// traversal culls those). The roots lie within r/|d| of the closest approach
    /// t_ca = −oc·d/|d|², whose f32 error is a few ε·|oc|/|d|; the margin of
    /// [`Self::misses_f32`], divided by |d|, covers it. Same answers as `intersect`.
    pub fn intersect_culled(&self, o: Vec3, d: Vec3, tmin: f32, tmax: f32) -> Option<f32> {
        let oc = o - self.center;
        let a = d.length_squared();
        if a > 0.0 && a.is_finite() {
            let t_ca = -oc.dot(d) / a;
            let reach = self.radius + 1e-5 * (oc.length() + self.radius);
            // t_ca − reach/|d| > tmax, or t_ca + reach/|d| < tmin, without a square root.
            let beyond = |gap: f32| gap > 0.0 && gap * gap * a > reach * reach;
            if beyond(t_ca - tmax) || beyond(tmin - t_ca) {
                return None;
            }
        }
        self.intersect(o, d, tmin, tmax)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A counter hash to [0, 1).
    fn h(i: u32) -> f32 {
        (i.wrapping_mul(2654435761) >> 8) as f32 / (1u32 << 24) as f32
    }

    /// `intersect_culled` gives `intersect`'s answer on every ray, including segments that end
    /// just before, inside or just after the sphere, origins inside it, and tiny or far
    /// spheres; and it does cull (a segment ending well before the sphere).
    #[test]
    fn culled_intersection_equals_the_full_one() {
        let spheres = [
            (Vec3::ZERO, 1.0),
            (Vec3::new(3.0, -2.0, 7.0), 0.01),
            (Vec3::new(1e5, 0.0, 0.0), 1e-3),
            (Vec3::new(0.0, 0.0, 0.0), 1e4),
        ];
        let mut n = 0;
        for (si, &(center, radius)) in spheres.iter().enumerate() {
            let s = SphereGeom { center, radius };
            for i in 0..20000u32 {
                let k = i * 8 + si as u32 * 1_000_003;
                let spread = 4.0 * radius.max(1e-2);
                let o = center + Vec3::new(h(k) - 0.5, h(k + 1) - 0.5, h(k + 2) - 0.5) * spread;
                let to =
                    center + Vec3::new(h(k + 3) - 0.5, h(k + 4) - 0.5, h(k + 5) - 0.5) * radius;
                let d = (to - o) * (0.5 + 2.0 * h(k + 6));
                let t_hit = s.intersect(o, d, 0.0, f32::INFINITY);
                // Segment ends around the hit distance, so both sides of every bound are tried.
                let tmax = t_hit.unwrap_or(1.0) * (0.5 + h(k + 7));
                let tmin = if i % 3 == 0 { tmax * 0.5 } else { 0.0 };
                assert_eq!(
                    s.intersect_culled(o, d, tmin, tmax),
                    s.intersect(o, d, tmin, tmax),
                    "sphere {si}, ray {i}: o {o} d {d} [{tmin}, {tmax}]"
                );
                n += s.intersect(o, d, tmin, tmax).is_some() as u32;
            }
        }
        assert!(n > 1000, "too few hits to test: {n}");
        let s = SphereGeom {
            center: Vec3::new(0.0, 0.0, 10.0),
            radius: 1.0,
        };
        // A segment that ends at t = 5 of a sphere first reached at t = 9: culled in f32.
        assert_eq!(s.intersect_culled(Vec3::ZERO, Vec3::Z, 0.0, 5.0), None);
    }
}
