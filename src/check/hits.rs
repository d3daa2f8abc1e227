//! Hit geometry taken from Embree's t, Ng and barycentrics alone (no fetch of the triangle):
//! - far hit: rays from an origin at 1e5 reach a tilted plane at t ≈ 1e4. The point o + t·d is
//!   off the plane by up to its error bound; rays leaving it, offset past that bound, must
//!   never hit the plane again, and a shadow ray back to the origin must never be blocked.
//!   (Here the 8-ulp offset at 1e5 alone also suffices: the bound matters where a hit lies
//!   much nearer the world origin than the ray's origin.)
//! - instanced mesh under a non-uniform scale: the hit's normal is the instance's normal
//!   matrix applied to Embree's object-space Ng, so it must be the world-space triangle's
//!   normal to f32 precision; the linear part instead (no inverse transpose) must be off.

use anyhow::Result;
use glam::{Mat3, Vec3};

use super::{CheckContext, Outcome};
use crate::geometry::{Frame, Ray};
use crate::sampling::rng::SampleStream;
use crate::sampling::warp::cosine_hemisphere;
use crate::scene::{Scene, ShapeGeom};

const RAYS: u32 = 20_000;

const FAR: &str = r#"
[camera]
from = [100000, 10000, 100000]
to = [100000, 0, 100000]
up = [0, 0, 1]
resolution = [4, 4]

[[shapes]]
type = "quad"
vertices = [[70000, -3000, 70000], [70000, 2000, 130000], [130000, 3000, 130000], [130000, -2000, 70000]]
"#;

const INSTANCED: &str = r#"
[camera]
from = [0, 0, 6]
to = [0, 0, 0]
resolution = [4, 4]

[meshes.tri]
file = "tilted.obj"

[[shapes]]
type = "instance"
mesh = "tri"
transform = [
  { scale = [3, 0.2, 1.5] },
  { rotate = { axis = [1, 1, 0], angle = 35 } },
]
"#;

const TILTED_OBJ: &str = "v -1 -1 0.3\nv 1 -0.8 -0.4\nv 0.2 1 0.9\nf 1 2 3\n";

fn load(ctx: &CheckContext, name: &str, text: &str) -> Result<Scene> {
    std::fs::create_dir_all(&ctx.scratch)?;
    let path = ctx.scratch.join(name);
    std::fs::write(&path, text)?;
    ctx.load_path(&path, &[])
}

/// (self-hits of rays leaving the far hits, blocked shadow rays back to the origin, hits).
fn far_counts(scene: &Scene) -> (u32, u32, u32) {
    let o = Vec3::new(100_000.0, 10_000.0, 100_000.0);
    let offset = scene.integrator.offset;
    let (mut self_hits, mut blocked, mut hits) = (0, 0, 0);
    for i in 0..RAYS {
        let mut s = SampleStream::new(11, i, 0, 0);
        let local = cosine_hemisphere(s.next_2d());
        let d = Frame::from_normal(Vec3::NEG_Y).to_world(local * Vec3::new(1.2, 1.0, 1.2));
        let Some(hit) = scene.intersect(&Ray::new(o, d)) else {
            continue;
        };
        hits += 1;
        let side = if hit.ng.dot(d) < 0.0 { hit.ng } else { -hit.ng };
        let start = offset.apply_with_error(hit.p, hit.p_err, side);
        let wi = Frame::from_normal(side).to_world(cosine_hemisphere(s.next_2d()));
        self_hits += scene.intersect(&Ray::new(start, wi)).is_some() as u32;
        let back = Ray {
            o: start,
            d: o - start,
            tmin: 0.0,
            tmax: 1.0 - f32::EPSILON,
        };
        blocked += scene.occluded(&back) as u32;
    }
    (self_hits, blocked, hits)
}

/// Largest angle (radians) between hit normals and the world triangle's normal, with the
/// instance's normal matrix or (`wrong`) its linear part.
fn instance_normal_error(scene: &Scene, wrong: bool) -> (f64, u32) {
    let Some(ShapeGeom::Instance(inst)) = scene.shapes.first().map(|s| &s.geom) else {
        return (f64::INFINITY, 0);
    };
    let [a, b, c] = inst.meshes[0].tris.triangle(0);
    let w = |p: Vec3| inst.to_world.transform_point3(p).as_dvec3();
    let n_true = (w(b) - w(a)).cross(w(c) - w(a)).normalize();
    let linear = Mat3::from_mat4(inst.to_world);
    let (mut worst, mut hits) = (0.0f64, 0);
    for i in 0..RAYS / 4 {
        let mut s = SampleStream::new(12, i, 0, 0);
        let (u, v) = (s.next_f32(), s.next_f32());
        let (u, v) = if u + v > 1.0 {
            (1.0 - u, 1.0 - v)
        } else {
            (u, v)
        };
        let target = inst
            .to_world
            .transform_point3(a * (1.0 - u - v) + b * u + c * v);
        let o = Vec3::new(0.3, 0.2, 6.0);
        let Some(hit) = scene.intersect(&Ray::new(o, target - o)) else {
            continue;
        };
        hits += 1;
        let n = if wrong {
            let ng_obj = (b - a).cross(c - a);
            (linear * ng_obj).normalize().as_dvec3()
        } else {
            hit.ng.as_dvec3()
        };
        worst = worst.max(n.dot(n_true).abs().min(1.0).acos());
    }
    (worst, hits)
}

pub fn run(ctx: &CheckContext) -> Result<Vec<Outcome>> {
    let mut out = Vec::new();
    let far = load(ctx, "far_hit.toml", FAR)?;
    let (self_hits, blocked, hits) = far_counts(&far);
    let mut row = Outcome::new(
        "hit at t≈1e4 from 1e5: leave",
        "self-hits + blocked shadow rays",
        0.0,
        (self_hits + blocked) as f64,
        0.0,
        "none of the rays that hit",
        0,
    );
    row.pass &= hits > RAYS / 2;
    out.push(row);

    std::fs::create_dir_all(&ctx.scratch)?;
    std::fs::write(ctx.scratch.join("tilted.obj"), TILTED_OBJ)?;
    let inst = load(ctx, "instanced_scaled.toml", INSTANCED)?;
    let (err, hits) = instance_normal_error(&inst, false);
    let mut row = Outcome::new(
        "instance, scale (3, 0.2, 1.5): Ng",
        "max angle to the world normal (rad)",
        0.0,
        err,
        1e-5,
        "f32 normal matrix: ≤ 1e-5",
        0,
    );
    row.pass &= hits > RAYS / 8;
    out.push(row);
    let (err, _) = instance_normal_error(&inst, true);
    let mut row = Outcome::new(
        "same, linear part (wrong)",
        "max angle to the world normal (rad)",
        0.0,
        err,
        1e-5,
        "must exceed 1e-5: the inverse transpose is needed",
        0,
    );
    row.pass = err > 1e-5;
    out.push(row);
    Ok(out)
}
