//! Direct lighting by next-event estimation: at the first hit, one shadow ray per light.

use glam::Vec3;

use crate::geometry::{Frame, Ray, Rgb, offset_ray_origin};
use crate::lights::LightSampleContext;
use crate::sampling::rng::SampleStream;
use crate::scene::Scene;

/// Radiance along `ray` from direct illumination.
pub fn li(scene: &Scene, ray: &Ray, stream: &mut SampleStream) -> Rgb {
    let Some(hit) = scene.intersect(ray) else {
        return Rgb::ZERO;
    };
    let wo_world = -ray.d.normalize();
    let frame = Frame::from_normal(hit.ns);
    let wo = frame.to_local(wo_world);
    let material = scene.material_of(&hit);
    let ctx = LightSampleContext {
        p: hit.p,
        n: hit.ns,
    };
    let mut l = Rgb::ZERO;
    for light in &scene.lights {
        let u = stream.next_2d();
        let Some(ls) = light.sample_li(&ctx, u) else {
            continue;
        };
        if ls.pdf <= 0.0 || ls.radiance == Rgb::ZERO {
            continue;
        }
        let wi = frame.to_local(ls.wi);
        let f = material.eval(wo, wi, hit.uv);
        if f == Rgb::ZERO {
            continue;
        }
        if shadowed(scene, hit.p, hit.ng, ls.wi, ls.p_light, ls.n_light, ls.dist) {
            continue;
        }
        l += f * wi.z.abs() * ls.radiance / ls.pdf;
    }
    l
}

/// Whether the segment from a surface point towards a light sample is blocked. Both ends are
/// offset off their surfaces so neither re-hits its own geometry.
pub fn shadowed(
    scene: &Scene,
    p: Vec3,
    ng: Vec3,
    wi: Vec3,
    p_light: Vec3,
    n_light: Vec3,
    dist: f32,
) -> bool {
    let side = if ng.dot(wi) >= 0.0 { ng } else { -ng };
    let o = offset_ray_origin(p, side);
    let ray = if dist.is_finite() {
        let target = if n_light == Vec3::ZERO {
            p_light
        } else {
            let toward = if n_light.dot(-wi) >= 0.0 {
                n_light
            } else {
                -n_light
            };
            offset_ray_origin(p_light, toward)
        };
        // Unnormalised direction: t ∈ [0, 1) covers exactly the open segment.
        Ray {
            o,
            d: target - o,
            tmin: 0.0,
            tmax: 1.0 - f32::EPSILON,
        }
    } else {
        Ray::new(o, wi)
    };
    scene.occluded(&ray)
}
