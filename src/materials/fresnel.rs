//! Fresnel reflectance: exact unpolarised dielectric and conductor (complex IOR) formulas, as in
//! pbrt-v4 `FrDielectric` / `FrComplex` (§9.3), and Schlick's approximation.

use crate::geometry::Rgb;

/// Unpolarised Fresnel reflectance of a dielectric interface with relative IOR `eta`
/// (transmitted side over incident side, for light arriving on the +z side). A negative
/// `cos_i` means the light arrives from the −z side: the ratio is inverted. Returns 1 under
/// total internal reflection.
pub fn fr_dielectric(cos_i: f32, eta: f32) -> f32 {
    let mut cos_i = cos_i.clamp(-1.0, 1.0);
    let mut eta = eta;
    if cos_i < 0.0 {
        eta = 1.0 / eta;
        cos_i = -cos_i;
    }
    let sin2_i = (1.0 - cos_i * cos_i).max(0.0);
    let sin2_t = sin2_i / (eta * eta);
    if sin2_t >= 1.0 {
        return 1.0;
    }
    let cos_t = (1.0 - sin2_t).max(0.0).sqrt();
    let r_parl = (eta * cos_i - cos_t) / (eta * cos_i + cos_t);
    let r_perp = (cos_i - eta * cos_t) / (cos_i + eta * cos_t);
    0.5 * (r_parl * r_parl + r_perp * r_perp)
}

#[derive(Clone, Copy, Debug)]
struct C {
    re: f32,
    im: f32,
}

impl C {
    fn new(re: f32, im: f32) -> C {
        C { re, im }
    }
    fn add(self, o: C) -> C {
        C::new(self.re + o.re, self.im + o.im)
    }
    fn sub(self, o: C) -> C {
        C::new(self.re - o.re, self.im - o.im)
    }
    fn mul(self, o: C) -> C {
        C::new(
            self.re * o.re - self.im * o.im,
            self.re * o.im + self.im * o.re,
        )
    }
    fn div(self, o: C) -> C {
        let s = 1.0 / (o.re * o.re + o.im * o.im);
        C::new(
            s * (self.re * o.re + self.im * o.im),
            s * (self.im * o.re - self.re * o.im),
        )
    }
    fn scale(self, s: f32) -> C {
        C::new(self.re * s, self.im * s)
    }
    fn norm(self) -> f32 {
        self.re * self.re + self.im * self.im
    }
    /// Principal square root (pbrt-v4 `pstd::sqrt(complex)`).
    fn sqrt(self) -> C {
        let n = self.norm().sqrt();
        if n == 0.0 {
            return C::new(0.0, 0.0);
        }
        let t1 = (0.5 * (n + self.re.abs())).sqrt();
        let t2 = 0.5 * self.im / t1;
        if self.re >= 0.0 {
            C::new(t1, t2)
        } else {
            C::new(t2.abs(), t1.copysign(self.im))
        }
    }
}

/// Fresnel reflectance of a conductor with complex IOR η + i·k (relative to the outside
/// medium), for one wavelength band; `cos_i` in [0, 1].
pub fn fr_complex(cos_i: f32, eta: f32, k: f32) -> f32 {
    let cos_i = cos_i.clamp(0.0, 1.0);
    let eta = C::new(eta, k);
    let sin2_i = 1.0 - cos_i * cos_i;
    let sin2_t = C::new(sin2_i, 0.0).div(eta.mul(eta));
    let cos_t = C::new(1.0, 0.0).sub(sin2_t).sqrt();
    let ci = C::new(cos_i, 0.0);
    let r_parl = eta.scale(cos_i).sub(cos_t).div(eta.scale(cos_i).add(cos_t));
    let r_perp = ci.sub(eta.mul(cos_t)).div(ci.add(eta.mul(cos_t)));
    0.5 * (r_parl.norm() + r_perp.norm())
}

/// [`fr_complex`] per RGB channel.
pub fn fr_complex_rgb(cos_i: f32, eta: Rgb, k: Rgb) -> Rgb {
    Rgb::new(
        fr_complex(cos_i, eta.x, k.x),
        fr_complex(cos_i, eta.y, k.y),
        fr_complex(cos_i, eta.z, k.z),
    )
}

/// Schlick's approximation F0 + (1 − F0)(1 − cos θ)⁵.
pub fn schlick(cos_i: f32, f0: Rgb) -> Rgb {
    let m = (1.0 - cos_i.clamp(0.0, 1.0)).powi(5);
    f0 + (Rgb::ONE - f0) * m
}

/// Direction refracted from `wi` (pointing away from the surface) through the interface with
/// normal `n` and relative IOR `eta` (inside over outside, `n` pointing outside). Returns the
/// refracted direction and the relative IOR actually crossed (`eta` or `1/eta`), or `None`
/// under total internal reflection (pbrt-v4 `Refract`).
pub fn refract(wi: glam::Vec3, n: glam::Vec3, eta: f32) -> Option<(glam::Vec3, f32)> {
    let mut cos_i = n.dot(wi);
    let (mut eta, mut n) = (eta, n);
    if cos_i < 0.0 {
        eta = 1.0 / eta;
        cos_i = -cos_i;
        n = -n;
    }
    let sin2_i = (1.0 - cos_i * cos_i).max(0.0);
    let sin2_t = sin2_i / (eta * eta);
    if sin2_t >= 1.0 {
        return None;
    }
    let cos_t = (1.0 - sin2_t).max(0.0).sqrt();
    Some((-wi / eta + (cos_i / eta - cos_t) * n, eta))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dielectric_normal_incidence_and_tir() {
        let r = fr_dielectric(1.0, 1.5);
        assert!((r - 0.04).abs() < 1e-6, "{r}");
        // Symmetric at normal incidence from inside; TIR beyond the critical angle.
        assert!((fr_dielectric(-1.0, 1.5) - 0.04).abs() < 1e-6);
        let crit = (1.0f32 / 1.5).asin();
        assert_eq!(fr_dielectric(-(crit + 0.01).cos(), 1.5), 1.0);
        assert!(fr_dielectric(-(crit - 0.01).cos(), 1.5) < 1.0);
        assert!((fr_dielectric(0.0, 1.5) - 1.0).abs() < 1e-6);
    }

    #[test]
    fn complex_matches_dielectric_when_k_is_zero_and_normal_incidence_formula() {
        for &c in &[0.05f32, 0.3, 0.7, 1.0] {
            let a = fr_complex(c, 1.5, 0.0);
            let b = fr_dielectric(c, 1.5);
            assert!((a - b).abs() < 1e-5, "{c}: {a} vs {b}");
        }
        // ((η−1)² + k²)/((η+1)² + k²) at normal incidence.
        let (e, k) = (0.2f32, 3.9f32);
        let expect = ((e - 1.0).powi(2) + k * k) / ((e + 1.0).powi(2) + k * k);
        assert!((fr_complex(1.0, e, k) - expect).abs() < 1e-5);
        assert!((fr_complex(0.0, e, k) - 1.0).abs() < 1e-4);
    }
}
