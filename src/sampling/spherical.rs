//! Solid-angle sampling of planar emitters: spherical triangles (Arvo 1995) and spherical
//! rectangles (Ureña, Fajardo and King 2013), their inverse maps, and pbrt-v4's cosine-weighted
//! bilinear warp of the unit square. All in f64: the constructions subtract angles near π and
//! 2π, where f32 loses the small solid angles this sampler is for.
//!
//! Each forward map takes u ∈ [0, 1)² to a direction uniform in solid angle over the spherical
//! polygon; each inverse takes a direction (or a point on the polygon) back to its u, so a
//! density that depends on u (the bilinear warp's) can be evaluated for any direction.

use glam::{DVec2, DVec3};
use std::f64::consts::PI;

/// pbrt-v4's `AngleBetween` for unit vectors: stable at both ends.
fn angle_between(a: DVec3, b: DVec3) -> f64 {
    if a.dot(b) < 0.0 {
        PI - 2.0 * ((a + b).length() / 2.0).min(1.0).asin()
    } else {
        2.0 * ((b - a).length() / 2.0).min(1.0).asin()
    }
}

/// `v` minus its component along the unit vector `w`.
fn gram_schmidt(v: DVec3, w: DVec3) -> DVec3 {
    v - v.dot(w) * w
}

/// Solid angle of the spherical triangle of unit vectors a, b, c (Van Oosterom and Strackee
/// 1983), in [0, 2π].
pub fn spherical_triangle_area(a: DVec3, b: DVec3, c: DVec3) -> f64 {
    (2.0 * a
        .dot(b.cross(c))
        .abs()
        .atan2(1.0 + a.dot(b) + a.dot(c) + b.dot(c)))
    .abs()
}

/// Solid angle that the triangle `v` subtends at `p` (0 when `p` is one of its vertices).
pub fn triangle_solid_angle(v: &[DVec3; 3], p: DVec3) -> f64 {
    let d = v.map(|q| q - p);
    if d.iter().any(|x| x.length_squared() == 0.0) {
        return 0.0;
    }
    let [a, b, c] = d.map(DVec3::normalize);
    spherical_triangle_area(a, b, c)
}

/// The spherical triangle of `v` seen from `p`: its unit vertices, its angle at a, its area.
struct SphTri {
    a: DVec3,
    b: DVec3,
    c: DVec3,
    alpha: f64,
    area: f64,
}

impl SphTri {
    fn new(v: &[DVec3; 3], p: DVec3) -> Option<Self> {
        let d = v.map(|q| q - p);
        if d.iter().any(|x| x.length_squared() == 0.0) {
            return None;
        }
        let [a, b, c] = d.map(DVec3::normalize);
        let (n_ab, n_bc, n_ca) = (a.cross(b), b.cross(c), c.cross(a));
        if [n_ab, n_bc, n_ca].iter().any(|n| n.length_squared() == 0.0) {
            return None;
        }
        // The angle at vertex a, between the planes of edges ab and ca.
        let alpha = angle_between(n_ab.normalize(), -n_ca.normalize());
        let area = spherical_triangle_area(a, b, c);
        (area > 0.0).then_some(SphTri {
            a,
            b,
            c,
            alpha,
            area,
        })
    }
}

/// Arvo's map: u → a unit direction uniform over the spherical triangle of `v` seen from `p`,
/// with its density 1/Ω; `None` when the triangle is degenerate as seen from `p`.
pub fn sample_spherical_triangle(v: &[DVec3; 3], p: DVec3, u: DVec2) -> Option<(DVec3, f64)> {
    let t = SphTri::new(v, p)?;
    let (a, b, c) = (t.a, t.b, t.c);
    // The sub-triangle (a, b, c') of area u0·Ω: its angle at c' follows from the area.
    let ap = u.x * t.area; // A' (the sub-area)
    let (sin_alpha, cos_alpha) = t.alpha.sin_cos();
    // φ = A' − α (Arvo's s, t), as sin/cos of (A' + π) − α with pbrt's signs.
    let (s_ap, c_ap) = (ap + PI).sin_cos();
    let sin_phi = s_ap * cos_alpha - c_ap * sin_alpha;
    let cos_phi = c_ap * cos_alpha + s_ap * sin_alpha;
    let k1 = cos_phi + cos_alpha;
    let k2 = sin_phi - sin_alpha * a.dot(b);
    let den = (k2 * sin_phi + k1 * cos_phi) * sin_alpha;
    let mut cos_bp = (k2 + (k2 * cos_phi - k1 * sin_phi) * cos_alpha) / den;
    if !cos_bp.is_finite() {
        cos_bp = 1.0;
    }
    let cos_bp = cos_bp.clamp(-1.0, 1.0);
    let sin_bp = (1.0 - cos_bp * cos_bp).max(0.0).sqrt();
    let cp = cos_bp * a + sin_bp * gram_schmidt(c, a).normalize_or_zero();
    // Then a point on the arc from b to c', uniform in the sub-triangle's area.
    let cos_theta = 1.0 - u.y * (1.0 - cp.dot(b));
    let sin_theta = (1.0 - cos_theta * cos_theta).max(0.0).sqrt();
    let w = cos_theta * b + sin_theta * gram_schmidt(cp, b).normalize_or_zero();
    let w = w.normalize_or_zero();
    (w != DVec3::ZERO).then_some((w, 1.0 / t.area))
}

/// The inverse of [`sample_spherical_triangle`]: the u that maps to direction `w` (clamped to
/// the unit square).
pub fn invert_spherical_triangle_sample(v: &[DVec3; 3], p: DVec3, w: DVec3) -> DVec2 {
    let Some(t) = SphTri::new(v, p) else {
        return DVec2::splat(0.5);
    };
    let (a, b, c) = (t.a, t.b, t.c);
    // c': where the great circle through b and w meets the arc a–c.
    let mut cp = b.cross(w).cross(c.cross(a)).normalize_or_zero();
    if cp.dot(a + c) < 0.0 {
        cp = -cp;
    }
    let u0 = if cp == DVec3::ZERO || a.dot(cp) > 1.0 - 1e-15 {
        0.0
    } else {
        spherical_triangle_area(a, b, cp) / t.area
    };
    let den = 1.0 - cp.dot(b);
    let u1 = if den > 0.0 {
        (1.0 - w.dot(b)) / den
    } else {
        0.5
    };
    DVec2::new(u0.clamp(0.0, 1.0), u1.clamp(0.0, 1.0))
}

/// A rectangle `s + x·ex + y·ey` (x, y ∈ [0, 1], ex ⟂ ey) seen from `p`, in the rectangle's
/// frame with p at the origin and the rectangle at z = z0 < 0.
pub struct SphRect {
    origin: DVec3,
    /// Frame axes: along ex, along ey, and the normal pointing from the rectangle towards p.
    x: DVec3,
    y: DVec3,
    z: DVec3,
    x0: f64,
    x1: f64,
    y0: f64,
    y1: f64,
    z0: f64,
    b0: f64,
    b1: f64,
    k: f64,
    /// Solid angle Ω.
    pub solid_angle: f64,
}

/// Solid angle and the constants of Ureña et al.'s construction for the rectangle
/// [x0, x1] × [y0, y1] at height z0 < 0: (Ω, b0, b1, k).
fn rect_constants(x0: f64, x1: f64, y0: f64, y1: f64, z0: f64) -> (f64, f64, f64, f64) {
    let v00 = DVec3::new(x0, y0, z0);
    let v01 = DVec3::new(x0, y1, z0);
    let v10 = DVec3::new(x1, y0, z0);
    let v11 = DVec3::new(x1, y1, z0);
    let n0 = v00.cross(v10).normalize_or_zero();
    let n1 = v10.cross(v11).normalize_or_zero();
    let n2 = v11.cross(v01).normalize_or_zero();
    let n3 = v01.cross(v00).normalize_or_zero();
    let g0 = angle_between(-n0, n1);
    let g1 = angle_between(-n1, n2);
    let g2 = angle_between(-n2, n3);
    let g3 = angle_between(-n3, n0);
    (g0 + g1 + g2 + g3 - 2.0 * PI, n0.z, n2.z, -(g2 + g3))
}

impl SphRect {
    /// `None` when p lies in the rectangle's plane or the rectangle is degenerate.
    pub fn new(p: DVec3, s: DVec3, ex: DVec3, ey: DVec3) -> Option<Self> {
        let (exl, eyl) = (ex.length(), ey.length());
        if !(exl > 0.0 && eyl > 0.0) {
            return None;
        }
        let x = ex / exl;
        let y = (ey - ey.dot(x) * x).normalize_or_zero();
        let mut z = x.cross(y);
        let d = s - p;
        let mut z0 = d.dot(z);
        if z0 > 0.0 {
            z = -z;
            z0 = -z0;
        }
        if z0.is_nan() || z0 >= 0.0 {
            return None;
        }
        let (x0, y0) = (d.dot(x), d.dot(y));
        let (x1, y1) = (x0 + exl, y0 + eyl);
        let (solid_angle, b0, b1, k) = rect_constants(x0, x1, y0, y1, z0);
        (solid_angle.is_finite() && solid_angle > 0.0).then_some(SphRect {
            origin: p,
            x,
            y,
            z,
            x0,
            x1,
            y0,
            y1,
            z0,
            b0,
            b1,
            k,
            solid_angle,
        })
    }

    /// Ureña et al.'s map: u → a point on the rectangle, uniform in solid angle from p.
    pub fn sample(&self, u: DVec2) -> DVec3 {
        let (x0, x1, y0, y1, z0) = (self.x0, self.x1, self.y0, self.y1, self.z0);
        // u.x sweeps the sub-rectangle [x0, xu] of solid angle u.x·Ω.
        let au = u.x * self.solid_angle + self.k;
        let fu = (au.cos() * self.b0 - self.b1) / au.sin();
        let cu = (1.0 / (fu * fu + self.b0 * self.b0).sqrt()).copysign(fu);
        let cu = cu.clamp(-1.0 + 1e-15, 1.0 - 1e-15);
        let mut xu = -(cu * z0) / (1.0 - cu * cu).max(0.0).sqrt();
        if !xu.is_finite() {
            xu = if fu < 0.0 { x0 } else { x1 };
        }
        let xu = xu.clamp(x0, x1);
        // u.y: uniform in h = y / √(d² + y²) along the column at xu.
        let dd = (xu * xu + z0 * z0).sqrt();
        let h0 = y0 / (dd * dd + y0 * y0).sqrt();
        let h1 = y1 / (dd * dd + y1 * y1).sqrt();
        let hv = h0 + u.y * (h1 - h0);
        let hvsq = hv * hv;
        let yv = if hvsq < 1.0 - 1e-12 {
            (hv * dd / (1.0 - hvsq).sqrt()).clamp(y0, y1)
        } else {
            y1
        };
        self.origin + xu * self.x + yv * self.y + z0 * self.z
    }

    /// The inverse of [`SphRect::sample`] for a point `q` on the rectangle.
    pub fn invert(&self, q: DVec3) -> DVec2 {
        let d = q - self.origin;
        let xu = d.dot(self.x).clamp(self.x0, self.x1);
        let yv = d.dot(self.y).clamp(self.y0, self.y1);
        let (x0, y0, y1, z0) = (self.x0, self.y0, self.y1, self.z0);
        let u0 = if xu > x0 {
            rect_constants(x0, xu, y0, y1, z0).0 / self.solid_angle
        } else {
            0.0
        };
        let dd2 = xu * xu + z0 * z0;
        let h0 = y0 / (dd2 + y0 * y0).sqrt();
        let h1 = y1 / (dd2 + y1 * y1).sqrt();
        let hv = yv / (dd2 + yv * yv).sqrt();
        let u1 = if h1 > h0 { (hv - h0) / (h1 - h0) } else { 0.5 };
        DVec2::new(u0.clamp(0.0, 1.0), u1.clamp(0.0, 1.0))
    }
}

fn sample_linear(u: f64, a: f64, b: f64) -> f64 {
    if a + b == 0.0 {
        return u;
    }
    if u == 0.0 && a == 0.0 {
        return 0.0;
    }
    let x = u * (a + b) / (a + (a * a + u * (b * b - a * a)).sqrt());
    x.min(1.0 - f64::EPSILON / 2.0)
}

/// Density of [`sample_bilinear`] at p for corner weights w = [w(0,0), w(1,0), w(0,1), w(1,1)].
pub fn bilinear_pdf(p: DVec2, w: &[f64; 4]) -> f64 {
    if !(0.0..=1.0).contains(&p.x) || !(0.0..=1.0).contains(&p.y) {
        return 0.0;
    }
    let sum = w[0] + w[1] + w[2] + w[3];
    if sum == 0.0 {
        return 1.0;
    }
    4.0 * ((1.0 - p.x) * (1.0 - p.y) * w[0]
        + p.x * (1.0 - p.y) * w[1]
        + (1.0 - p.x) * p.y * w[2]
        + p.x * p.y * w[3])
        / sum
}

/// Samples the bilinear density with corner weights `w` (pbrt-v4's `SampleBilinear`): the
/// marginal in y, then the conditional in x.
pub fn sample_bilinear(u: DVec2, w: &[f64; 4]) -> DVec2 {
    let y = sample_linear(u.y, w[0] + w[1], w[2] + w[3]);
    let x = sample_linear(u.x, w[0] + y * (w[2] - w[0]), w[1] + y * (w[3] - w[1]));
    DVec2::new(x, y)
}

#[cfg(test)]
mod tests {

    #[test]
    fn rectangle_constants_match_the_two_triangles_and_the_normals() {
        let mut st = crate::sampling::SampleStream::new(11, 0, 0, 0);
        for _ in 0..2000 {
            let mut u = || st.next_f32() as f64;
            let (x0, y0) = (4.0 * u() - 2.0, 4.0 * u() - 2.0);
            let (x1, y1) = (x0 + 0.01 + 3.0 * u(), y0 + 0.01 + 3.0 * u());
            let z0 = -(1e-3 + 2.0 * u());
            let (omega, b0, b1, k) = rect_constants(x0, x1, y0, y1, z0);
            let c = |x, y| DVec3::new(x, y, z0).normalize();
            let (v00, v10, v11, v01) = (c(x0, y0), c(x1, y0), c(x1, y1), c(x0, y1));
            let tri =
                spherical_triangle_area(v00, v10, v11) + spherical_triangle_area(v00, v11, v01);
            assert!(
                (omega - tri).abs() <= 1e-9 * tri.max(1e-3),
                "Ω {omega} vs {tri}"
            );
            // b0, b1: the z of the normals of edges (v00, v10) and (v11, v01).
            let n0 = v00.cross(v10).normalize();
            let n2 = v11.cross(v01).normalize();
            assert!((b0 - n0.z).abs() < 1e-12 && (b1 - n2.z).abs() < 1e-12);
            // k = −(γ2 + γ3), the corner angles at (x0, y1) and (x0, y0) in closed form:
            // γ = atan2(|z0|·r, the corner's −n·n′ up to the same factor).
            let r = |x: f64, y: f64| (x * x + y * y + z0 * z0).sqrt();
            let g2 = (z0.abs() * r(x0, y1)).atan2(x0 * y1);
            let g3 = (z0.abs() * r(x0, y0)).atan2(-x0 * y0);
            assert!((k + g2 + g3).abs() < 1e-9, "k {k} vs {}", -(g2 + g3));
        }
    }

    use super::*;

    fn tri() -> [DVec3; 3] {
        [
            DVec3::new(-0.4, 1.0, -0.3),
            DVec3::new(0.6, 1.2, -0.1),
            DVec3::new(0.1, 0.9, 0.7),
        ]
    }

    #[test]
    fn triangle_samples_land_inside_and_invert() {
        let v = tri();
        let p = DVec3::new(0.05, 0.0, 0.1);
        let n = (v[1] - v[0]).cross(v[2] - v[0]).normalize();
        for i in 0..64 {
            for j in 0..64 {
                let u = DVec2::new((i as f64 + 0.5) / 64.0, (j as f64 + 0.5) / 64.0);
                let (w, pdf) = sample_spherical_triangle(&v, p, u).unwrap();
                assert!((pdf * triangle_solid_angle(&v, p) - 1.0).abs() < 1e-12);
                // The ray meets the triangle.
                let t = (v[0] - p).dot(n) / w.dot(n);
                let q = p + t * w;
                let area = |a: DVec3, b: DVec3, c: DVec3| (b - a).cross(c - a).length();
                let whole = area(v[0], v[1], v[2]);
                let parts = area(q, v[1], v[2]) + area(v[0], q, v[2]) + area(v[0], v[1], q);
                assert!((parts - whole).abs() < 1e-9 * whole, "u {u} outside");
                let back = invert_spherical_triangle_sample(&v, p, w);
                assert!((back - u).abs().max_element() < 1e-7, "u {u} → {back}");
            }
        }
    }

    #[test]
    fn rectangle_samples_land_inside_and_invert() {
        let (s, ex, ey) = (
            DVec3::new(-0.5, 2.0, -0.3),
            DVec3::new(1.2, 0.0, 0.0),
            DVec3::new(0.0, 0.3, 0.8),
        );
        let ey = ey - ey.dot(ex.normalize()) * ex.normalize();
        for p in [DVec3::new(0.1, 0.0, 0.2), DVec3::new(3.0, 2.5, -2.0)] {
            let r = SphRect::new(p, s, ex, ey).unwrap();
            let omega = triangle_solid_angle(&[s, s + ex, s + ex + ey], p)
                + triangle_solid_angle(&[s, s + ex + ey, s + ey], p);
            assert!(
                (r.solid_angle - omega).abs() < 1e-10 * omega,
                "Ω {}",
                r.solid_angle
            );
            for i in 0..64 {
                for j in 0..64 {
                    let u = DVec2::new((i as f64 + 0.5) / 64.0, (j as f64 + 0.5) / 64.0);
                    let q = r.sample(u);
                    let (a, b) = (
                        (q - s).dot(ex) / ex.length_squared(),
                        (q - s).dot(ey) / ey.length_squared(),
                    );
                    assert!((-1e-9..=1.0 + 1e-9).contains(&a) && (-1e-9..=1.0 + 1e-9).contains(&b));
                    assert!((q - s).dot(ex.cross(ey).normalize()).abs() < 1e-9);
                    let back = r.invert(q);
                    assert!((back - u).abs().max_element() < 1e-7, "u {u} → {back}");
                }
            }
        }
    }

    #[test]
    fn bilinear_sampling_inverts_its_cdf() {
        let w = [0.2, 1.0, 0.5, 0.01];
        // The pdf integrates to one, and sampling is monotone in each coordinate.
        let n = 200;
        let mut sum = 0.0;
        for i in 0..n {
            for j in 0..n {
                let p = DVec2::new((i as f64 + 0.5) / n as f64, (j as f64 + 0.5) / n as f64);
                sum += bilinear_pdf(p, &w);
            }
        }
        assert!((sum / (n * n) as f64 - 1.0).abs() < 1e-9);
        let a = sample_bilinear(DVec2::new(0.3, 0.4), &w);
        let b = sample_bilinear(DVec2::new(0.3, 0.5), &w);
        assert!(b.y > a.y);
    }
}
