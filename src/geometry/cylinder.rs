//! Mitsuba 3's analytic `cylinder` (`src/shapes/cylinder.cpp`): the open tube x² + y² = 1,
//! 0 ≤ z ≤ 1 of its own frame (no end caps), placed by `to_world` (which the shape composes as
//! `to_world · translate(p0) · to_frame(d/|d|) · scale(r, r, |d|)`, d = p1 − p0), intersected
//! in f64 in that frame.
//!
//! As Mitsuba's: the intersection is two-sided; the hit is the nearer root whose height is in
//! [0, 1], else the farther; uv = (φ/2π, z) with φ = atan2(y, x) in [0, 2π) and z the local
//! height; ∂p/∂u = to_world · 2π(−y, x, 0), ∂p/∂v = to_world · (0, 0, 1); the normal is
//! ∂p/∂u × ∂p/∂v normalised (outwards; negated by `flip_normals`); the area is 2π·r·ℓ with
//! r = |to_world · x̂| and ℓ = |to_world · ẑ|; points are sampled uniformly by area (φ = 2πu₁,
//! z = u₀, Mitsuba's `sample_position`).
//!
//! Mitsuba only warns about a `to_world` that shears or scales x and y differently (its area
//! and sampling are then wrong), and its sampled and intersected normals disagree under a
//! mirroring one: [`CylinderGeom::new`] refuses all three.

use glam::{DAffine3, DMat4, DVec2, DVec3, Vec2, Vec3};

use super::AnalyticSurface;

/// Relative tolerance of the circular-cross-section check (f32 matrices from rotations are
/// orthogonal to ~1e-7).
const ROUND: f64 = 1e-5;

/// Mitsuba's placement of the unit tube for a cylinder of `radius` from `p0` to `p1`:
/// translate(p0) · to_frame(d/|d|) · scale(r, r, |d|), the frame Mitsuba's `Frame3f(d)` (Duff
/// et al.'s basis, which [`Frame::from_normal`](super::Frame::from_normal) is), built in f32
/// as Mitsuba builds it.
pub fn unit_tube(p0: DVec3, p1: DVec3, radius: f64) -> DMat4 {
    let d = p1 - p0;
    let l = d.length();
    let f = super::Frame::from_normal((d / l).as_vec3());
    let frame = DMat4::from_cols(
        f.s.as_dvec3().extend(0.0),
        f.t.as_dvec3().extend(0.0),
        f.n.as_dvec3().extend(0.0),
        glam::DVec4::W,
    );
    DMat4::from_translation(p0) * frame * DMat4::from_scale(DVec3::new(radius, radius, l))
}

/// An analytic open cylinder in world space.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CylinderGeom {
    to_world: DAffine3,
    to_object: DAffine3,
    flip: bool,
    radius: f64,
    length: f64,
}

impl CylinderGeom {
    /// The cylinder `to_world` places (the unit tube already composed into it); an error
    /// says why the transform is refused.
    pub fn new(to_world: DMat4, flip_normals: bool) -> Result<Self, String> {
        let to_world = DAffine3::from_mat4(to_world);
        let m = to_world.matrix3;
        let det = m.determinant();
        if !(det.is_finite() && det != 0.0 && to_world.translation.is_finite()) {
            return Err("the placement is singular or not finite".into());
        }
        if det < 0.0 {
            return Err("the placement mirrors the cylinder (not supported)".into());
        }
        let (a, b, c) = (m.x_axis, m.y_axis, m.z_axis);
        let (ra, rb, l) = (a.length(), b.length(), c.length());
        let round = (ra - rb).abs() <= ROUND * ra
            && a.dot(b).abs() <= ROUND * ra * rb
            && a.dot(c).abs() <= ROUND * ra * l
            && b.dot(c).abs() <= ROUND * rb * l;
        if !round {
            return Err(format!(
                "the placement shears the cylinder or scales its cross-section unevenly \
                 (axes of lengths {ra}, {rb}, {l}): its section must stay a circle \
                 perpendicular to its axis"
            ));
        }
        Ok(CylinderGeom {
            to_world,
            to_object: to_world.inverse(),
            flip: flip_normals,
            radius: ra,
            length: l,
        })
    }

    /// The placement of the unit tube.
    pub fn to_world(&self) -> DMat4 {
        DMat4::from(self.to_world)
    }

    /// Whether `flip_normals` turned the normals inwards.
    pub fn flipped(&self) -> bool {
        self.flip
    }

    pub fn radius(&self) -> f64 {
        self.radius
    }

    pub fn length(&self) -> f64 {
        self.length
    }

    /// 2π·r·ℓ.
    pub fn area(&self) -> f64 {
        std::f64::consts::TAU * self.radius * self.length
    }

    /// The ray parameter of the hit with `o + t·d` inside (tmin, tmax), either face.
    pub fn intersect(&self, o: Vec3, d: Vec3, tmin: f32, tmax: f32) -> Option<f32> {
        let lo = self.to_object.transform_point3(o.as_dvec3());
        let ld = self.to_object.transform_vector3(d.as_dvec3());
        let (o2, d2) = (DVec2::new(lo.x, lo.y), DVec2::new(ld.x, ld.y));
        let a = d2.length_squared();
        if a == 0.0 || !a.is_finite() {
            return None;
        }
        // The roots of a t² + 2b t + c = 0, c = |o₂|² − 1, with the discriminant b² − ac
        // formed as a(1 − |o₂ − (b/a) d₂|²) (no cancellation for far origins) and the roots
        // as q/a and c/q.
        let b = o2.dot(d2);
        let disc = a * (1.0 - (o2 - d2 * (b / a)).length_squared());
        if disc < 0.0 {
            return None;
        }
        let q = -(b + disc.sqrt().copysign(b));
        let c = o2.length_squared() - 1.0;
        let (mut near, mut far) = (q / a, if q != 0.0 { c / q } else { q / a });
        if near > far {
            std::mem::swap(&mut near, &mut far);
        }
        [near, far].into_iter().find_map(|t| {
            let z = lo.z + ld.z * t;
            let tf = t as f32;
            ((0.0..=1.0).contains(&z) && tf > tmin && tf < tmax).then_some(tf)
        })
    }

    /// The surface at `p` (a hit point), moved radially onto the tube.
    pub fn surface(&self, p: DVec3) -> AnalyticSurface {
        let local = self.to_object.transform_point3(p);
        let r = local.x.hypot(local.y);
        let on = if r > 0.0 {
            DVec3::new(local.x / r, local.y / r, local.z)
        } else {
            local
        };
        let mut phi = local.y.atan2(local.x);
        if phi < 0.0 {
            phi += std::f64::consts::TAU;
        }
        let dpdu = self
            .to_world
            .transform_vector3(std::f64::consts::TAU * DVec3::new(-local.y, local.x, 0.0));
        let dpdv = self.to_world.matrix3.z_axis;
        let n = dpdu.cross(dpdv).normalize();
        let n = if self.flip { -n } else { n };
        AnalyticSurface {
            p: self.to_world.transform_point3(on).as_vec3(),
            n: n.as_vec3(),
            uv: Vec2::new((phi / std::f64::consts::TAU) as f32, local.z as f32),
            dpdu: dpdu.as_vec3(),
            dpdv: dpdv.as_vec3(),
        }
    }

    /// A point uniform by area and its oriented unit normal.
    pub fn sample(&self, u: Vec2) -> (DVec3, DVec3) {
        let (s, c) = (std::f64::consts::TAU * u.y as f64).sin_cos();
        let p = self.to_world.transform_point3(DVec3::new(c, s, u.x as f64));
        let n = (self.to_object.matrix3.transpose() * DVec3::new(c, s, 0.0)).normalize();
        (p, if self.flip { -n } else { n })
    }

    /// Mitsuba's `bbox`: the boxes of the two end circles, p0 and p1 ± √(a² + b²).
    pub fn bounds(&self) -> (DVec3, DVec3) {
        let m = self.to_world.matrix3;
        let e = (m.x_axis * m.x_axis + m.y_axis * m.y_axis).map(f64::sqrt);
        let p0 = self.to_world.translation;
        let p1 = p0 + m.z_axis;
        (p0.min(p1) - e, p0.max(p1) + e)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tube(p0: DVec3, p1: DVec3, r: f64) -> DMat4 {
        unit_tube(p0, p1, r)
    }

    fn along_y() -> CylinderGeom {
        let m = tube(DVec3::new(0.0, -1.0, 0.0), DVec3::new(0.0, 2.0, 0.0), 0.5);
        CylinderGeom::new(m, false).unwrap()
    }

    #[test]
    fn from_outside_the_near_wall_is_hit_with_an_outward_normal() {
        let c = along_y();
        assert!((c.area() - std::f64::consts::TAU * 0.5 * 3.0).abs() < 1e-12);
        let o = Vec3::new(3.0, 0.5, 0.0);
        let t = c.intersect(o, -Vec3::X, 0.0, f32::INFINITY).unwrap();
        assert!((t - 2.5).abs() < 1e-6, "{t}");
        let s = c.surface(DVec3::new(0.5, 0.5, 0.0));
        assert!((s.n - Vec3::X).length() < 1e-6, "{:?}", s.n);
        assert!((s.uv.y - 0.5).abs() < 1e-6, "{:?}", s.uv);
        // Past the near wall (tmin beyond it) the far wall; its normal points away (−x).
        let t = c.intersect(o, -Vec3::X, 2.6, f32::INFINITY).unwrap();
        assert!((t - 3.5).abs() < 1e-6);
        let s = c.surface(DVec3::new(-0.5, 0.5, 0.0));
        assert!((s.n + Vec3::X).length() < 1e-6);
        // Flipped: inwards.
        let m = tube(DVec3::new(0.0, -1.0, 0.0), DVec3::new(0.0, 2.0, 0.0), 0.5);
        let f = CylinderGeom::new(m, true).unwrap();
        assert!((f.surface(DVec3::new(0.5, 0.5, 0.0)).n + Vec3::X).length() < 1e-6);
    }

    #[test]
    fn uv_is_mitsubas_azimuth_over_two_pi_and_local_height() {
        // Along +z from the origin: Mitsuba's frame for +z is the identity, so φ is the
        // world azimuth about z.
        let m = tube(DVec3::ZERO, DVec3::new(0.0, 0.0, 2.0), 1.0);
        let c = CylinderGeom::new(m, false).unwrap();
        let s = c.surface(DVec3::new(0.0, 1.0, 0.5));
        assert!((s.uv - Vec2::new(0.25, 0.25)).length() < 1e-6, "{:?}", s.uv);
        let s = c.surface(DVec3::new(0.0, -1.0, 1.5));
        assert!((s.uv - Vec2::new(0.75, 0.75)).length() < 1e-6, "{:?}", s.uv);
        assert!((s.dpdu - Vec3::new(std::f32::consts::TAU, 0.0, 0.0)).length() < 1e-5);
    }

    #[test]
    fn open_ends_let_rays_through_and_parallel_rays_miss() {
        let c = along_y();
        // Down the axis: no wall is met (no caps).
        assert_eq!(
            c.intersect(Vec3::new(0.0, 5.0, 0.0), -Vec3::Y, 0.0, 1e9),
            None
        );
        // Above the top, sideways: misses.
        assert_eq!(
            c.intersect(Vec3::new(3.0, 2.1, 0.0), -Vec3::X, 0.0, 1e9),
            None
        );
        // Through the top opening into the far wall from inside: the wall's inner side.
        let d = Vec3::new(0.0, -1.0, 0.2).normalize();
        let t = c.intersect(Vec3::new(0.0, 3.0, 0.0), d, 0.0, 1e9).unwrap();
        let p = Vec3::new(0.0, 3.0, 0.0) + d * t;
        assert!((p.z - 0.5).abs() < 1e-5 && p.y > -1.0 && p.y < 2.0, "{p:?}");
        // From inside, one hit.
        let t = c.intersect(Vec3::new(0.0, 0.5, 0.0), Vec3::Z, 0.0, 1e9);
        assert_eq!(t, Some(0.5));
    }

    #[test]
    fn grazing_and_far_rays_hit_the_tube_precisely() {
        let c = along_y();
        // A ray tangent-ish to the tube: passes 1e-4 inside the radius.
        let o = Vec3::new(-5.0, 0.5, 0.5 - 1e-4);
        let t = c.intersect(o, Vec3::X, 0.0, f32::INFINITY).unwrap();
        let want = 5.0 - (0.25f64 - (0.5 - 1e-4f64).powi(2)).sqrt();
        assert!((t as f64 - want).abs() < 1e-5, "{t} vs {want}");
        // Far from the origin.
        let base = DVec3::new(2e5, -1e5, 3e5);
        let m = tube(base, base + DVec3::new(0.0, 0.0, 1.0), 0.25);
        let f = CylinderGeom::new(m, false).unwrap();
        let o = (base + DVec3::new(10.0, 0.0, 0.5)).as_vec3();
        let t = f.intersect(o, -Vec3::X, 0.0, f32::INFINITY).unwrap();
        assert!((t - 9.75).abs() < 0.05, "{t}");
        let s = f.surface(o.as_dvec3() - DVec3::X * t as f64);
        let r = (s.p.as_dvec3() - base).truncate().length();
        assert!((r - 0.25).abs() < 0.05, "{r}");
    }

    #[test]
    fn samples_lie_on_the_tube_with_outward_normals_and_bounds_hold_them() {
        let c = along_y();
        let (lo, hi) = c.bounds();
        for i in 0..64 {
            let u = Vec2::new((i % 8) as f32 / 8.0 + 0.05, (i / 8) as f32 / 8.0 + 0.05);
            let (p, n) = c.sample(u);
            assert!((p.x.hypot(p.z) - 0.5).abs() < 1e-9 && p.y >= -1.0 && p.y <= 2.0);
            assert!((n - DVec3::new(p.x, 0.0, p.z) / 0.5).length() < 1e-9);
            assert!(p.cmpge(lo).all() && p.cmple(hi).all());
        }
    }

    #[test]
    fn shearing_uneven_and_mirroring_placements_are_refused() {
        let m = tube(DVec3::ZERO, DVec3::Z, 1.0);
        let uneven = DMat4::from_scale(DVec3::new(1.0, 2.0, 1.0)) * m;
        assert!(
            CylinderGeom::new(uneven, false)
                .unwrap_err()
                .contains("unevenly")
        );
        let mirror = DMat4::from_scale(DVec3::new(-1.0, 1.0, 1.0)) * m;
        assert!(
            CylinderGeom::new(mirror, false)
                .unwrap_err()
                .contains("mirrors")
        );
        let long = DMat4::from_scale(DVec3::new(1.0, 1.0, 3.0)) * m;
        assert!(CylinderGeom::new(long, false).is_ok());
    }
}
