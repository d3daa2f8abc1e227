//! Lights, images and shading points that the light tests share, and the tests' own exact
//! intersections with them (independent of the renderer's).

use std::f64::consts::PI;
use std::path::PathBuf;
use std::sync::Arc;

use glam::{DVec3, Mat3, Vec2, Vec3};
use luz::geometry::{Analytic, CylinderGeom, DiskGeom, TriangleBuffers};
use luz::image::ImageF32;
use luz::lights::{
    AreaLight, EmissionTexture, EmitterHit, EnvMap, EnvSampling, EnvTable, LightSampleContext,
    ShapeLight,
};
use luz::sampling::SampleStream;

/// The i-th sample's 2-D uniform, from its own counter-based stream (as the renderer draws).
pub fn u2(seed: u64, i: usize) -> Vec2 {
    SampleStream::new(seed, 0, 0, i as u32).next_2d()
}

pub fn ctx(p: Vec3, n: Vec3) -> LightSampleContext {
    LightSampleContext { p, n }
}

pub fn tilted() -> Vec3 {
    Vec3::new(0.3, -0.5, 0.8).normalize()
}

// ------------------------------------------------------------------------- area lights

/// 1 × 1 in the z = 0 plane, centred on the origin, emitting towards +z.
pub fn unit_quad() -> AreaLight {
    AreaLight::quad(
        Vec3::new(-0.5, -0.5, 0.0),
        Vec3::X,
        Vec3::Y,
        Vec3::splat(2.0),
        false,
    )
}

/// A parallelogram (not a rectangle): two spherical triangles when sampled by solid angle.
pub fn slanted_quad() -> AreaLight {
    AreaLight::quad(
        Vec3::new(-0.5, -0.5, 0.0),
        Vec3::X,
        Vec3::new(0.4, 1.0, 0.0),
        Vec3::splat(2.0),
        false,
    )
}

pub fn unit_triangle() -> AreaLight {
    AreaLight::triangle(
        Vec3::new(-0.5, -0.4, 0.0),
        Vec3::new(0.6, -0.3, 0.0),
        Vec3::new(0.1, 0.7, 0.0),
        Vec3::splat(3.0),
        false,
    )
}

/// A quad split into one large and three small triangles (areas 0.5, 0.25, 0.125, 0.125).
pub fn unequal_mesh() -> AreaLight {
    let p = vec![
        [-0.5, -0.5, 0.0],
        [0.5, -0.5, 0.0],
        [0.5, 0.5, 0.0],
        [-0.5, 0.5, 0.0],
        [0.0, 0.5, 0.0],
        [0.0, 0.0, 0.0],
    ];
    let idx = vec![[0, 1, 2], [0, 5, 3], [5, 4, 3], [5, 2, 4]];
    let mesh = TriangleBuffers::new(p, idx).unwrap();
    AreaLight::new(
        Arc::new(mesh),
        None,
        EmissionTexture::Constant(Vec3::ONE),
        1.0,
        false,
    )
}

/// A one-sided 2 × 0.7 quad tilted 45°, emitting a 4 × 4 texture × 2.
pub fn textured_quad() -> AreaLight {
    let tex = image(4, 4, |x, y| {
        [x as f32, y as f32 * 0.5, ((x + y) % 3) as f32]
    });
    AreaLight::quad_textured(
        Vec3::new(0.2, -0.3, 1.0),
        Vec3::new(2.0, 0.0, 0.0),
        Vec3::new(0.0, 0.5, 0.5),
        EmissionTexture::InMemory(Arc::new(tex)),
        2.0,
        false,
    )
}

/// Above the unit quad, facing it.
pub fn normal_ctx() -> LightSampleContext {
    ctx(Vec3::new(0.1, -0.05, 0.8), -Vec3::Z)
}

/// Close above the light (where area sampling's d²/cos varies most), facing it.
pub fn near_ctx() -> LightSampleContext {
    ctx(Vec3::new(0.1, -0.05, 0.3), -Vec3::Z)
}

/// About 80° from the emitter's normal.
pub fn grazing_ctx() -> LightSampleContext {
    ctx(Vec3::new(3.0, 0.4, 0.55), Vec3::new(-1.0, 0.0, 0.0))
}

/// A receiver tilted so the corner cosines differ strongly (the cosine warp matters).
pub fn tilted_ctx() -> LightSampleContext {
    ctx(
        Vec3::new(0.6, 0.2, 0.25),
        Vec3::new(-0.8, 0.0, -0.6).normalize(),
    )
}

pub fn centroid(light: &AreaLight) -> Vec3 {
    let p = light.mesh().positions();
    p.iter().map(|v| Vec3::from(*v)).sum::<Vec3>() / p.len() as f32
}

/// Möller–Trumbore in f64 over every triangle of the light: the nearest (prim, point).
pub fn intersect(light: &AreaLight, o: Vec3, d: Vec3) -> Option<EmitterHit> {
    let mesh = light.mesh();
    let (o, d) = (o.as_dvec3(), d.as_dvec3());
    let mut best: Option<(f64, u32)> = None;
    for prim in 0..mesh.indices().len() as u32 {
        let [a, b, c] = mesh.triangle(prim).map(|v| v.as_dvec3());
        let (e1, e2) = (b - a, c - a);
        let pv = d.cross(e2);
        let det = e1.dot(pv);
        if det.abs() < 1e-14 {
            continue;
        }
        let tv = o - a;
        let u = tv.dot(pv) / det;
        let qv = tv.cross(e1);
        let v = d.dot(qv) / det;
        let t = e2.dot(qv) / det;
        if u < 0.0 || v < 0.0 || u + v > 1.0 || t <= 0.0 {
            continue;
        }
        if best.is_none_or(|(bt, _)| t < bt) {
            best = Some((t, prim));
        }
    }
    best.map(|(t, prim)| EmitterHit {
        p: (o + d * t).as_vec3(),
        n: light.face_normal(prim),
        prim,
    })
}

/// Smallest cos of the angle between `axis` and the directions from `p` to the mesh's vertices
/// (the emitter is convex per triangle, so its directions lie in that cone), with a margin.
pub fn cone_cos(light: &AreaLight, p: Vec3, axis: Vec3) -> f64 {
    let c = light
        .mesh()
        .positions()
        .iter()
        .map(|v| (Vec3::from(*v) - p).normalize().dot(axis) as f64)
        .fold(1.0, f64::min);
    (c.acos() * 1.05).min(PI).cos()
}

/// `pdf_li` of the direction `d` at the point the test's own intersection finds (0 on a miss).
pub fn area_pdf(light: &AreaLight, c: &LightSampleContext, d: Vec3) -> f64 {
    use luz::lights::LightSource;
    match intersect(light, c.p, d) {
        Some(h) => light.pdf_li(c, d, Some(&h)) as f64,
        None => 0.0,
    }
}

// ------------------------------------------------------------------------- sphere lights

/// The test's own first ray–sphere intersection (t > 0), in f64 relative to the centre.
pub fn ray_sphere(p: Vec3, w: Vec3, c: Vec3, r: f32) -> Option<EmitterHit> {
    let (r, oc, w) = (
        r as f64,
        p.as_dvec3() - c.as_dvec3(),
        w.as_dvec3().normalize(),
    );
    let b = oc.dot(w);
    let disc = r * r - (oc - b * w).length_squared();
    if disc < 0.0 {
        return None;
    }
    let sq = disc.sqrt();
    let t = if -b - sq > 0.0 { -b - sq } else { -b + sq };
    if t <= 0.0 {
        return None;
    }
    let n = (oc + t * w).normalize();
    Some(EmitterHit {
        p: (c.as_dvec3() + r * n).as_vec3(),
        n: n.as_vec3(),
        prim: 0,
    })
}

// ------------------------------------------------------------------ disk and cylinder lights

/// A disk light: the unit disk placed by the columns `a`, `b` (the images of its x and y
/// axes, with a × b its normal side) about `c`.
pub fn disk_light(c: Vec3, a: Vec3, b: Vec3, flip: bool, two_sided: bool) -> ShapeLight {
    let n = a.cross(b).normalize();
    let m = glam::DMat4::from_cols(
        a.as_dvec3().extend(0.0),
        b.as_dvec3().extend(0.0),
        n.as_dvec3().extend(0.0),
        c.as_dvec3().extend(1.0),
    );
    let g = DiskGeom::new(m, flip).unwrap();
    ShapeLight::new(Analytic::Disk(g), Vec3::new(2.0, 1.5, 1.0), two_sided)
}

/// A cylinder light of `radius` from `p0` to `p1` (Mitsuba's placement).
pub fn tube_light(p0: Vec3, p1: Vec3, radius: f32, flip: bool) -> ShapeLight {
    let m = luz::geometry::unit_tube(p0.as_dvec3(), p1.as_dvec3(), radius as f64);
    let g = CylinderGeom::new(m, flip).unwrap();
    ShapeLight::new(Analytic::Cylinder(g), Vec3::new(1.0, 1.5, 2.0), false)
}

/// The test's own view of a disk light: centre, axes and oriented unit normal.
pub struct TestDisk {
    pub c: DVec3,
    pub a: DVec3,
    pub b: DVec3,
    pub n: DVec3,
}

impl TestDisk {
    pub fn of(g: &DiskGeom) -> Self {
        let m = g.to_world();
        let (a, b) = (m.x_axis.truncate(), m.y_axis.truncate());
        assert!(
            m.determinant() > 0.0,
            "the fixtures place disks without mirroring"
        );
        let n = a.cross(b).normalize();
        TestDisk {
            c: m.w_axis.truncate(),
            a,
            b,
            n: if g.flipped() { -n } else { n },
        }
    }

    /// The ray's hit (t > 0) in f64: the plane, then the point's coordinates in (a, b).
    pub fn hit(&self, o: Vec3, d: Vec3) -> Option<EmitterHit> {
        let (o, d) = (o.as_dvec3(), d.as_dvec3());
        let t = (self.c - o).dot(self.n) / d.dot(self.n);
        if !(t > 0.0 && t.is_finite()) {
            return None;
        }
        let q = o + d * t - self.c;
        let (aa, ab, bb) = (self.a.dot(self.a), self.a.dot(self.b), self.b.dot(self.b));
        let det = aa * bb - ab * ab;
        let (qa, qb) = (q.dot(self.a), q.dot(self.b));
        let (x, y) = ((bb * qa - ab * qb) / det, (aa * qb - ab * qa) / det);
        (x * x + y * y <= 1.0).then(|| EmitterHit {
            p: (self.c + q).as_vec3(),
            n: self.n.as_vec3(),
            prim: 0,
        })
    }

    /// The rim point at angle φ.
    pub fn rim(&self, phi: f64) -> DVec3 {
        self.c + self.a * phi.cos() + self.b * phi.sin()
    }
}

/// The test's own view of a cylinder light: base, unit axis, length, radial basis, radius.
pub struct TestTube {
    pub p0: DVec3,
    pub axis: DVec3,
    pub len: f64,
    pub e1: DVec3,
    pub e2: DVec3,
    pub r: f64,
    pub flip: bool,
}

impl TestTube {
    pub fn of(g: &CylinderGeom) -> Self {
        let m = g.to_world();
        let (x, y, z) = (
            m.x_axis.truncate(),
            m.y_axis.truncate(),
            m.z_axis.truncate(),
        );
        let r = x.length();
        TestTube {
            p0: m.w_axis.truncate(),
            axis: z.normalize(),
            len: z.length(),
            e1: x / r,
            e2: y / r,
            r,
            flip: g.flipped(),
        }
    }

    /// The oriented unit normal at the point `q` of the tube.
    pub fn normal(&self, q: DVec3) -> DVec3 {
        let v = q - self.p0;
        let radial = (v - self.axis * v.dot(self.axis)).normalize();
        if self.flip { -radial } else { radial }
    }

    /// (u, v) = (azimuth / 2π from e1 towards e2, height / length) of the point `q`, and its
    /// distance from the axis.
    pub fn param(&self, q: DVec3) -> (Vec2, f64) {
        let v = q - self.p0;
        let h = v.dot(self.axis);
        let radial = v - self.axis * h;
        let u = radial.dot(self.e2).atan2(radial.dot(self.e1)) / (2.0 * PI);
        (
            Vec2::new(u.rem_euclid(1.0) as f32, (h / self.len) as f32),
            radial.length(),
        )
    }

    /// The point at (u, v).
    pub fn point(&self, u: f64, v: f64) -> DVec3 {
        let phi = 2.0 * PI * u;
        self.p0 + self.axis * (v * self.len) + (self.e1 * phi.cos() + self.e2 * phi.sin()) * self.r
    }

    /// The first hit (t > 0) of the ray with the open tube, in f64 in the tube's frame.
    pub fn hit(&self, o: Vec3, d: Vec3) -> Option<EmitterHit> {
        let (o, d) = (o.as_dvec3() - self.p0, d.as_dvec3().normalize());
        let (oh, dh) = (o.dot(self.axis), d.dot(self.axis));
        let (op, dp) = (o - self.axis * oh, d - self.axis * dh);
        let (a, b, c) = (dp.dot(dp), op.dot(dp), op.dot(op) - self.r * self.r);
        let disc = b * b - a * c;
        if a == 0.0 || disc < 0.0 {
            return None;
        }
        let sq = disc.sqrt();
        [(-b - sq) / a, (-b + sq) / a].into_iter().find_map(|t| {
            let h = oh + t * dh;
            (t > 0.0 && (0.0..=self.len).contains(&h)).then(|| {
                let q = self.p0 + o + d * t;
                EmitterHit {
                    p: q.as_vec3(),
                    n: self.normal(q).as_vec3(),
                    prim: 0,
                }
            })
        })
    }
}

/// 1 − cos θmax of a cone of sin² θmax, without cancellation.
pub fn omc_f64(sin2: f64) -> f64 {
    sin2 / (1.0 + (1.0 - sin2).sqrt())
}

// ------------------------------------------------------------------------- environment maps

pub fn image(w: usize, h: usize, f: impl Fn(usize, usize) -> [f32; 3]) -> ImageF32 {
    let mut rgb = Vec::with_capacity(w * h);
    for y in 0..h {
        for x in 0..w {
            rgb.push(f(x, y));
        }
    }
    ImageF32 {
        width: w,
        height: h,
        rgb,
    }
}

pub fn hot_texel_map() -> ImageF32 {
    image(8, 4, |x, y| {
        if (x, y) == (5, 1) {
            [50.0; 3]
        } else {
            [0.0; 3]
        }
    })
}

pub fn gradient_map() -> ImageF32 {
    image(32, 16, |x, y| {
        let u = (x as f32 + 0.5) / 32.0;
        let v = (y as f32 + 0.5) / 16.0;
        [
            0.2 + 3.0 * u * (1.0 - v),
            0.5 + (6.0 * u).sin().abs(),
            0.1 + v,
        ]
    })
}

pub fn three_by_two() -> ImageF32 {
    let t = [
        [1.0, 0.5, 0.2],
        [4.0, 4.0, 4.0],
        [0.0, 0.0, 0.0],
        [0.3, 2.0, 0.1],
        [0.0, 0.0, 9.0],
        [1.0, 1.0, 1.0],
    ];
    image(3, 2, |x, y| t[y * 3 + x])
}

pub fn rotation() -> Mat3 {
    Mat3::from_axis_angle(Vec3::new(1.0, 2.0, -0.5).normalize(), 0.7)
}

pub fn env(img: ImageF32, sampling: EnvSampling) -> EnvMap {
    EnvMap::from_image(img, rotation(), 1.5, sampling, EnvTable::default())
}

/// The env-map strategies that sample from the map's luminance.
pub const MAP_STRATEGIES: [EnvSampling; 3] = [
    EnvSampling::Importance,
    EnvSampling::Compensated,
    EnvSampling::Table,
];

/// `envmaps/pisa.hdr` of the shared data, or `None` (with a note) when it is absent.
pub fn shared_map() -> Option<PathBuf> {
    let root = std::env::var_os("LUZ_SHARED_DATA")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../shared/data"));
    let p = root.join("envmaps/pisa.hdr");
    if p.exists() {
        Some(p)
    } else {
        eprintln!(
            "skipped: shared environment map not found at {} (set LUZ_SHARED_DATA)",
            p.display()
        );
        None
    }
}

/// Chart point of a world direction; v = 1 (the south pole itself) goes to the last row.
pub fn chart_point(light: &EnvMap, d: Vec3) -> Vec2 {
    let uv = luz::lights::envmap::dir_to_uv(light.to_local(d));
    Vec2::new(uv.x, uv.y.min(luz::sampling::ONE_MINUS_EPSILON))
}

/// The resolution of the table, or (for the warps) of the map, whose cells tile the chart.
pub fn sampler_resolution(l: &EnvMap, map: (usize, usize)) -> (usize, usize) {
    match l.distribution() {
        Some(d) => d.resolution(),
        None => map,
    }
}
