//! Rays, orthonormal frames and colour helpers shared by every stage of the pipeline.

use glam::Vec3;

/// RGB radiometric quantity (linear Rec.709 primaries).
pub type Rgb = Vec3;

/// Rec.709 luminance Y of a linear RGB triple.
#[inline]
pub fn luminance(c: Rgb) -> f32 {
    0.2126 * c.x + 0.7152 * c.y + 0.0722 * c.z
}

/// A ray `o + t·d` for `t` in `[tmin, tmax]`; `d` need not be normalised.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ray {
    pub o: Vec3,
    pub d: Vec3,
    pub tmin: f32,
    pub tmax: f32,
}

impl Ray {
    pub fn new(o: Vec3, d: Vec3) -> Self {
        Ray {
            o,
            d,
            tmin: 0.0,
            tmax: f32::INFINITY,
        }
    }
    pub fn segment(o: Vec3, d: Vec3, tmax: f32) -> Self {
        Ray {
            o,
            d,
            tmin: 0.0,
            tmax,
        }
    }
    #[inline]
    pub fn at(&self, t: f32) -> Vec3 {
        self.o + self.d * t
    }
}

/// Orthonormal frame around a unit normal `n` (Duff et al. 2017, branchless).
#[derive(Clone, Copy, Debug)]
pub struct Frame {
    pub s: Vec3,
    pub t: Vec3,
    pub n: Vec3,
}

impl Frame {
    pub fn from_normal(n: Vec3) -> Self {
        debug_assert!(n.is_finite(), "frame normal must be finite");
        let sign = 1.0f32.copysign(n.z);
        let a = -1.0 / (sign + n.z);
        let b = n.x * n.y * a;
        let s = Vec3::new(1.0 + sign * n.x * n.x * a, sign * b, -sign * n.x);
        let t = Vec3::new(b, sign + n.y * n.y * a, -n.y);
        Frame { s, t, n }
    }
    /// World → local (z along `n`).
    #[inline]
    pub fn to_local(&self, v: Vec3) -> Vec3 {
        Vec3::new(v.dot(self.s), v.dot(self.t), v.dot(self.n))
    }
    /// Local → world.
    #[inline]
    pub fn to_world(&self, v: Vec3) -> Vec3 {
        self.s * v.x + self.t * v.y + self.n * v.z
    }
}

/// Offsets a point leaving a surface along `n` (pointing to the side the ray leaves to) by a
/// distance that scales with the floating-point spacing of `p` (Wächter & Binder, "A Fast and
/// Robust Method for Avoiding Self-Intersection", Ray Tracing Gems ch. 6): a fixed number of
/// ulps far from the origin, a small absolute step near it. Unlike a fixed epsilon this holds
/// at any distance from the origin.
#[inline]
pub fn offset_ray_origin(p: Vec3, n: Vec3) -> Vec3 {
    const ORIGIN: f32 = 1.0 / 32.0;
    const FLOAT_SCALE: f32 = 1.0 / 65536.0;
    const INT_SCALE: f32 = 256.0;
    let of = (n * INT_SCALE).to_array().map(|x| x as i32);
    let pa = p.to_array();
    let na = n.to_array();
    let mut out = [0.0f32; 3];
    for k in 0..3 {
        out[k] = if pa[k].abs() < ORIGIN {
            pa[k] + FLOAT_SCALE * na[k]
        } else {
            let bits = pa[k].to_bits() as i32;
            let step = if pa[k] < 0.0 { -of[k] } else { of[k] };
            f32::from_bits(bits.wrapping_add(step) as u32)
        };
    }
    Vec3::from(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn offset_moves_to_the_normal_side_at_every_scale() {
        let n = Vec3::new(0.0, 1.0, 0.0);
        for scale in [0.0f32, 1e-3, 1.0, 1e3, 1e5, 1e7] {
            let p = Vec3::new(scale, -scale, 0.5 * scale);
            let q = offset_ray_origin(p, n);
            assert!(q.y > p.y, "scale {scale}: {q:?} not above {p:?}");
            assert_eq!(q.x, p.x);
        }
    }

    #[test]
    fn frame_is_orthonormal_for_all_octants() {
        for n in [
            Vec3::Z,
            -Vec3::Z,
            Vec3::X,
            Vec3::new(0.3, -0.4, -0.866).normalize(),
        ] {
            let f = Frame::from_normal(n);
            assert!((f.s.length() - 1.0).abs() < 1e-5);
            assert!((f.t.length() - 1.0).abs() < 1e-5);
            assert!(f.s.dot(f.t).abs() < 1e-5 && f.s.dot(n).abs() < 1e-5);
            let v = Vec3::new(0.1, 0.7, -0.2);
            assert!((f.to_world(f.to_local(v)) - v).length() < 1e-5);
        }
    }
}
