//! Rays, orthonormal frames, colour helpers and the shape data (meshes, spheres) shared by
//! every stage of the pipeline.

mod cylinder;
mod disk;
mod mesh;
mod sphere;

pub use cylinder::{CylinderGeom, unit_tube};
pub use disk::DiskGeom;
pub use mesh::{MeshError, TriangleBuffers};
pub use sphere::SphereGeom;

use glam::{DVec3, Vec2, Vec3};

/// Mitsuba's analytic shapes other than the sphere, intersected in f64 by one Embree
/// user-geometry callback.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Analytic {
    Disk(DiskGeom),
    Cylinder(CylinderGeom),
}

/// The local geometry of an analytic shape at a hit point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AnalyticSurface {
    /// The point moved onto the exact surface.
    pub p: Vec3,
    /// Unit normal as the shape orients it (`flip_normals` applied).
    pub n: Vec3,
    pub uv: Vec2,
    /// ∂p/∂u (Mitsuba's shading tangent); zero where it vanishes (a disk's centre).
    pub dpdu: Vec3,
    /// ∂p/∂v (Mitsuba's `dp_dv`).
    pub dpdv: Vec3,
}

impl Analytic {
    /// The nearest hit parameter inside (tmin, tmax), either face.
    pub fn intersect(&self, o: Vec3, d: Vec3, tmin: f32, tmax: f32) -> Option<f32> {
        match self {
            Analytic::Disk(g) => g.intersect(o, d, tmin, tmax),
            Analytic::Cylinder(g) => g.intersect(o, d, tmin, tmax),
        }
    }

    /// The surface at the hit point `p` (o + t·d in f64).
    pub fn surface(&self, p: DVec3) -> AnalyticSurface {
        match self {
            Analytic::Disk(g) => g.surface(p),
            Analytic::Cylinder(g) => g.surface(p),
        }
    }

    pub fn area(&self) -> f64 {
        match self {
            Analytic::Disk(g) => g.area(),
            Analytic::Cylinder(g) => g.area(),
        }
    }

    /// An axis-aligned box holding the exact surface (Mitsuba's `bbox`).
    pub fn bounds(&self) -> (DVec3, DVec3) {
        match self {
            Analytic::Disk(g) => g.bounds(),
            Analytic::Cylinder(g) => g.bounds(),
        }
    }

    /// The shape's name in messages.
    pub fn name(&self) -> &'static str {
        match self {
            Analytic::Disk(_) => "disk",
            Analytic::Cylinder(_) => "cylinder",
        }
    }
}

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

/// How spawned rays leave a surface.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum RayOffset {
    /// [`offset_ray_origin_scaled`]: a fixed number of ulps of each coordinate (Wächter &
    /// Binder), with the near-origin step relative to the scene's size.
    Scaled { scene_scale: f32 },
    /// A fixed distance along the normal. Only for comparison: it fails far from the origin,
    /// where an f32 ulp exceeds it and rays re-hit their own surface.
    Fixed(f32),
}

impl Default for RayOffset {
    fn default() -> Self {
        RayOffset::Scaled { scene_scale: 1.0 }
    }
}

impl RayOffset {
    #[inline]
    pub fn apply(self, p: Vec3, n: Vec3) -> Vec3 {
        match self {
            RayOffset::Scaled { scene_scale } => offset_ray_origin_scaled(p, n, scene_scale),
            RayOffset::Fixed(eps) => p + n * eps,
        }
    }

    /// [`Self::apply`] for a point known to within `err` per coordinate (so within √3·err of
    /// its surface): moved 2·err along the unit `n` first, then offset as usual. A `Fixed`
    /// offset ignores `err`: it is the comparison that must fail far from the origin.
    #[inline]
    pub fn apply_with_error(self, p: Vec3, err: f32, n: Vec3) -> Vec3 {
        match self {
            RayOffset::Scaled { .. } if err > 0.0 => self.apply(p + n * (2.0 * err), n),
            _ => self.apply(p, n),
        }
    }
}

/// Offsets a point leaving a surface along `n` (pointing to the side the ray leaves to) by a
/// distance that scales with the floating-point spacing of `p` (Wächter & Binder, "A Fast and
/// Robust Method for Avoiding Self-Intersection", Ray Tracing Gems ch. 6): 8 ulps along each
/// coordinate's share of the normal, and near the origin (|p| < scene_scale/32, where the
/// error is set by the vertices rather than by p) a step of scene_scale·2^-16.
///
/// Why 8 ulps and not the paper's 256: luz's hit points come from f32 barycentric
/// interpolation of the vertices (or are reprojected onto spheres in f64), a few ulps off the
/// surface; 256 ulps is 2 units at 1e5 and makes a unit-sized scene leak light there
/// (`luz check --filter far` shows it). The near-origin step is relative to the scene so that a
/// scene scaled by 1e-4 gets the same offsets, relatively, as at unit scale.
#[inline]
pub fn offset_ray_origin_scaled(p: Vec3, n: Vec3, scene_scale: f32) -> Vec3 {
    const INT_SCALE: f32 = 8.0;
    let origin = scene_scale / 32.0;
    let float_scale = scene_scale / 65536.0;
    let of = (n * INT_SCALE).to_array().map(|x| x as i32);
    let pa = p.to_array();
    let na = n.to_array();
    let mut out = [0.0f32; 3];
    for k in 0..3 {
        out[k] = if pa[k].abs() < origin {
            pa[k] + float_scale * na[k]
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
            let q = offset_ray_origin_scaled(p, n, 1.0);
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
