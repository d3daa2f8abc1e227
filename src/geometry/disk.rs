//! Mitsuba 3's analytic `disk` (`src/shapes/disk.cpp`): the unit disk x² + y² ≤ 1 in z = 0 of
//! its own frame, placed by an affine `to_world` (any invertible one: a non-uniform scale
//! makes an ellipse, which is still intersected and sampled exactly), intersected in f64.
//!
//! As Mitsuba's: the normal is `to_world`'s inverse transpose applied to +z (negated with
//! `flip_normals`, Mitsuba's `to_world · scale(1, 1, −1)`, which changes nothing else); the
//! intersection is two-sided; uv = (r, φ/2π) with r, φ the polar coordinates of the local hit
//! point (φ in [0, 2π)); ∂p/∂u = to_world · (cos φ, sin φ, 0); the area is π·|a × b| with
//! a, b the images of the local x and y axes; uniform points of the unit disk map to points
//! uniform by area (the affine map scales every area by |a × b|).

use glam::{DAffine3, DMat4, DVec2, DVec3, Vec2, Vec3};

use super::AnalyticSurface;

/// An analytic disk in world space.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DiskGeom {
    to_world: DAffine3,
    to_object: DAffine3,
    /// Unit normal, as the shape orients it (after `flip_normals`).
    n: DVec3,
    flip: bool,
    area: f64,
}

impl DiskGeom {
    /// The disk `to_world` places; `None` when it is singular or not finite.
    pub fn new(to_world: DMat4, flip_normals: bool) -> Option<Self> {
        let to_world = DAffine3::from_mat4(to_world);
        let det = to_world.matrix3.determinant();
        if !(det.is_finite() && det != 0.0 && to_world.translation.is_finite()) {
            return None;
        }
        let to_object = to_world.inverse();
        let n = (to_object.matrix3.transpose() * DVec3::Z).normalize();
        let (a, b) = (to_world.matrix3.x_axis, to_world.matrix3.y_axis);
        let area = std::f64::consts::PI * a.cross(b).length();
        let n = if flip_normals { -n } else { n };
        (n.is_finite() && area.is_finite() && area > 0.0).then_some(DiskGeom {
            to_world,
            to_object,
            n,
            flip: flip_normals,
            area,
        })
    }

    pub fn area(&self) -> f64 {
        self.area
    }

    /// The placement of the unit disk.
    pub fn to_world(&self) -> DMat4 {
        DMat4::from(self.to_world)
    }

    /// Whether `flip_normals` reversed the normal.
    pub fn flipped(&self) -> bool {
        self.flip
    }

    /// The oriented unit normal.
    pub fn normal(&self) -> DVec3 {
        self.n
    }

    pub fn center(&self) -> DVec3 {
        self.to_world.translation
    }

    /// The ray parameter of the hit with `o + t·d` inside (tmin, tmax), both faces (Mitsuba's
    /// `ray_intersect_preliminary`: the ray in the disk's frame, t = −o.z/d.z).
    pub fn intersect(&self, o: Vec3, d: Vec3, tmin: f32, tmax: f32) -> Option<f32> {
        let lo = self.to_object.transform_point3(o.as_dvec3());
        let ld = self.to_object.transform_vector3(d.as_dvec3());
        if ld.z == 0.0 {
            return None;
        }
        let t = -lo.z / ld.z;
        let local = lo + ld * t;
        let tf = t as f32;
        (local.x * local.x + local.y * local.y <= 1.0 && tf > tmin && tf < tmax).then_some(tf)
    }

    /// The surface at `p` (a hit point): reprojected onto the plane, as Mitsuba does.
    pub fn surface(&self, p: DVec3) -> AnalyticSurface {
        let p = p + (self.to_world.translation - p).dot(self.n) * self.n;
        let local = self.to_object.transform_point3(p);
        let r2 = local.x * local.x + local.y * local.y;
        let inv_r = if r2 != 0.0 { 1.0 / r2.sqrt() } else { 0.0 };
        let (cos_phi, sin_phi) = (local.x * inv_r, local.y * inv_r);
        let dpdu = self
            .to_world
            .transform_vector3(DVec3::new(cos_phi, sin_phi, 0.0));
        // Mitsuba's disk.cpp: the azimuth's derivative, scaled by 2π r.
        let r = r2 * inv_r;
        let dpdv = self
            .to_world
            .transform_vector3(DVec3::new(-sin_phi, cos_phi, 0.0))
            * (std::f64::consts::TAU * r);
        AnalyticSurface {
            p: p.as_vec3(),
            n: self.n.as_vec3(),
            uv: polar_uv(DVec2::new(local.x, local.y)),
            dpdu: dpdu.as_vec3(),
            dpdv: dpdv.as_vec3(),
        }
    }

    /// The point of the unit disk's point `q` (|q| ≤ 1) and its oriented normal: uniform
    /// points of the unit disk (Mitsuba's concentric map) give points uniform by area.
    pub fn point_at(&self, q: Vec2) -> (DVec3, DVec3) {
        let q = q.as_dvec2();
        let p = self.to_world.transform_point3(DVec3::new(q.x, q.y, 0.0));
        (p, self.n)
    }

    /// Mitsuba's `bbox`: the centre ± √(a² + b²) per axis (a, b the images of the local axes).
    pub fn bounds(&self) -> (DVec3, DVec3) {
        let c = self.to_world.translation;
        let (a, b) = (self.to_world.matrix3.x_axis, self.to_world.matrix3.y_axis);
        let e = (a * a + b * b).map(f64::sqrt);
        (c - e, c + e)
    }
}

/// Mitsuba's disk uv of the local point `q`: (|q|, atan2(q.y, q.x)/2π in [0, 1)).
fn polar_uv(q: DVec2) -> Vec2 {
    let mut v = q.y.atan2(q.x) / std::f64::consts::TAU;
    if v < 0.0 {
        v += 1.0;
    }
    Vec2::new(q.length() as f32, v as f32)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn placed() -> DiskGeom {
        // Radius 2 about (1, 2, 3), turned so its normal is +y.
        let m = DMat4::from_translation(DVec3::new(1.0, 2.0, 3.0))
            * DMat4::from_rotation_x(-std::f64::consts::FRAC_PI_2)
            * DMat4::from_scale(DVec3::splat(2.0));
        DiskGeom::new(m, false).unwrap()
    }

    #[test]
    fn a_ray_down_the_normal_hits_at_the_known_t_with_mitsubas_uv() {
        let d = placed();
        assert!((d.normal() - DVec3::Y).length() < 1e-12);
        // From above (2, 2, 3), one unit along local x (radius 2): local (0.5, 0).
        let t = d
            .intersect(Vec3::new(2.0, 7.0, 3.0), -Vec3::Y, 0.0, f32::INFINITY)
            .unwrap();
        assert_eq!(t, 5.0);
        let s = d.surface(DVec3::new(2.0, 2.0, 3.0));
        assert_eq!(s.uv, Vec2::new(0.5, 0.0));
        assert!((s.n - Vec3::Y).length() < 1e-12);
        assert!((s.dpdu - Vec3::new(2.0, 0.0, 0.0)).length() < 1e-6);
        // Local y = rotation of +y by −90° about x is −z: the point (1, 2, 3 − 1) has φ = π/2.
        let s = d.surface(DVec3::new(1.0, 2.0, 2.0));
        assert!((s.uv - Vec2::new(0.5, 0.25)).length() < 1e-6, "{:?}", s.uv);
        // From below too (two-sided), and the flipped disk's normal is −y.
        let t = d.intersect(Vec3::new(1.5, -1.0, 3.5), Vec3::Y, 0.0, f32::INFINITY);
        assert_eq!(t, Some(3.0));
        let m = DMat4::from_rotation_x(-std::f64::consts::FRAC_PI_2);
        assert!((DiskGeom::new(m, true).unwrap().normal() + DVec3::Y).length() < 1e-12);
    }

    #[test]
    fn misses_outside_the_rim_behind_the_origin_and_beyond_tmax() {
        let d = placed();
        let down = -Vec3::Y;
        assert_eq!(d.intersect(Vec3::new(3.01, 7.0, 3.0), down, 0.0, 1e9), None);
        assert_eq!(d.intersect(Vec3::new(1.0, 1.0, 3.0), down, 0.0, 1e9), None);
        assert_eq!(d.intersect(Vec3::new(1.0, 7.0, 3.0), down, 0.0, 4.9), None);
        // Parallel to the plane: no hit.
        assert_eq!(
            d.intersect(Vec3::new(1.0, 2.0, 0.0), Vec3::Z, 0.0, 1e9),
            None
        );
    }

    #[test]
    fn a_grazing_ray_hits_where_the_plane_is_crossed() {
        let d = placed();
        // Descends 1e-4 per unit run from ~1.5e-4 above the plane: crosses it near t = 1.5,
        // exactly where the f32 origin and direction put it (to f32's rounding of t).
        let dir = Vec3::new(1.0, -1e-4, 0.0);
        let o = Vec3::new(0.0, 2.0 + 1e-4 * 1.5, 3.0);
        let want = (o.y as f64 - 2.0) / -(dir.y as f64);
        let t = d.intersect(o, dir, 0.0, f32::INFINITY).unwrap();
        assert!((t as f64 - want).abs() <= 1e-7 * want, "{t} vs {want}");
        assert!((want - 1.5).abs() < 5e-3);
        let s = d.surface(o.as_dvec3() + dir.as_dvec3() * t as f64);
        assert!((s.p.y - 2.0).abs() < 1e-6 && (s.p.x as f64 - want).abs() < 1e-6);
    }

    #[test]
    fn far_from_the_origin_the_hit_point_stays_on_the_plane() {
        let c = DVec3::new(1e5, -2e5, 3e5);
        let m = DMat4::from_translation(c) * DMat4::from_scale(DVec3::splat(0.5));
        let d = DiskGeom::new(m, false).unwrap();
        let o = (c + DVec3::new(0.1, -0.2, 7.0)).as_vec3();
        let dir = Vec3::new(0.01, 0.02, -1.0);
        let t = d.intersect(o, dir, 0.0, f32::INFINITY).unwrap();
        let s = d.surface(o.as_dvec3() + dir.as_dvec3() * t as f64);
        assert!((s.p.as_dvec3().z - c.z).abs() <= 0.04, "{:?}", s.p);
        assert!((t - 7.0).abs() < 0.05, "{t}");
    }

    #[test]
    fn an_ellipse_has_area_pi_ab_and_its_points_lie_inside_it() {
        let m = DMat4::from_scale(DVec3::new(3.0, 0.5, 1.0));
        let d = DiskGeom::new(m, false).unwrap();
        assert!((d.area() - std::f64::consts::PI * 1.5).abs() < 1e-12);
        for i in 0..64 {
            let (r, phi) = ((i % 8) as f32 / 7.0, (i / 8) as f32 * 0.8);
            let (p, n) = d.point_at(r * Vec2::new(phi.cos(), phi.sin()));
            assert!((p.x / 3.0).powi(2) + (p.y / 0.5).powi(2) <= 1.0 + 1e-6 && p.z == 0.0);
            assert_eq!(n, DVec3::Z);
        }
        let (lo, hi) = d.bounds();
        assert_eq!(
            (lo, hi),
            (DVec3::new(-3.0, -0.5, 0.0), DVec3::new(3.0, 0.5, 0.0))
        );
        assert!(DiskGeom::new(DMat4::from_scale(DVec3::new(1.0, 0.0, 1.0)), false).is_none());
    }
}
