//! Unidirectional path tracing with next-event estimation and multiple importance sampling.
//!
//! One loop serves both integrators: `direct` is this path tracer stopped after one bounce.
//! Strategies:
//! - `light`: next-event estimation only; emitters that a BSDF-sampled ray hits are ignored
//!   (except after a specular bounce, which next-event estimation cannot reach).
//! - `bsdf`: BSDF sampling only; emitters and the environment count when a ray reaches them.
//!   Delta lights (point, spot, directional, line) are invisible to this strategy.
//! - `mis`: both, weighted with the power heuristic (or the balance heuristic); delta lights
//!   and specular bounces get no MIS weight. Every light pdf includes the probability of
//!   selecting that light.
//!
//! Russian roulette starts after `rr_depth` bounces; `max_depth` bounds the path length
//! (1 = direct lighting).

use glam::Vec3;

use crate::geometry::{Ray, RayOffset, Rgb};
use crate::integrator::aov::{AovSink, NoAov};
use crate::lights::{EmitterHit, LightSample, LightSampleContext};
use crate::sampling::Sampler;
use crate::scene::{Scene, SurfaceHit};
use crate::settings::{PathSettings, Strategy};

/// Counters a render reports (rays traced, for Mrays/s).
#[derive(Clone, Copy, Debug, Default)]
pub struct PathStats {
    pub rays: u64,
}

/// State carried from the previous bounce for weighting emission found by BSDF sampling.
struct Bounce {
    ctx: LightSampleContext,
    bsdf_pdf: f32,
    specular: bool,
}

/// Radiance arriving along `ray`.
pub fn li(
    scene: &Scene,
    ray: Ray,
    s: &PathSettings,
    stream: &mut Sampler,
    stats: &mut PathStats,
) -> Rgb {
    li_aov(scene, ray, s, stream, stats, &mut NoAov)
}

/// [`li`], showing every surface the path reaches to `aov` (for the AOV layers); the radiance
/// and the random numbers used do not depend on `aov`.
pub fn li_aov<A: AovSink>(
    scene: &Scene,
    ray: Ray,
    s: &PathSettings,
    stream: &mut Sampler,
    stats: &mut PathStats,
    aov: &mut A,
) -> Rgb {
    let mut l = Rgb::ZERO;
    let mut beta = Rgb::ONE;
    let mut ray = ray;
    // The camera ray counts as specular: what it sees directly is never MIS-weighted.
    let mut prev = Bounce {
        ctx: LightSampleContext {
            p: ray.o,
            n: Vec3::ZERO,
        },
        bsdf_pdf: 0.0,
        specular: true,
    };
    let mut depth = 0;
    loop {
        stats.rays += 1;
        let dir = ray.d.normalize();
        let Some(hit) = scene.intersect(&ray) else {
            for &i in &scene.infinite_lights {
                let le = scene.lights[i].le(dir);
                if le != Rgb::ZERO {
                    let pdf_light = || {
                        scene.selector.pmf_at(&scene.lights, &prev.ctx, i)
                            * scene.lights[i].pdf_li(&prev.ctx, dir, None)
                    };
                    l += beta * le * emission_weight(s, &prev, pdf_light);
                }
            }
            break;
        };
        aov.surface(scene, &ray, &hit, beta);
        let wo_world = -dir;
        // Emission of the surface reached.
        if let Some(li_idx) = scene.shapes[hit.shape].light {
            let eh = emitter_hit(&hit);
            let le = scene.lights[li_idx].l(&eh, wo_world);
            if le != Rgb::ZERO {
                let pdf_light = || {
                    scene.selector.pmf_at(&scene.lights, &prev.ctx, li_idx)
                        * scene.lights[li_idx].pdf_li(&prev.ctx, dir, Some(&eh))
                };
                l += beta * le * emission_weight(s, &prev, pdf_light);
            }
        }
        if depth >= s.max_depth {
            break;
        }
        let material = scene.material_of(&hit);
        // The shading frame keeps the shape's orientation (one-sided materials and dielectrics
        // need to know the side); the light context's normal faces the arriving ray.
        let ng = hit.ng;
        let sp = scene.shading_point(&hit, material);
        let frame = sp.frame;
        let wo = frame.to_local(wo_world);
        let n_facing = if hit.ns.dot(wo_world) < 0.0 {
            -hit.ns
        } else {
            hit.ns
        };
        let ctx = LightSampleContext {
            p: hit.p,
            n: n_facing,
        };

        // Next-event estimation. The bounce's dimensions start here (Sobol's fixed layout).
        stream.start_bounce(depth);
        if s.strategy != Strategy::Bsdf && !material.is_delta() {
            let u_sel = stream.next_f32();
            let u_light = stream.next_2d();
            if let Some((i, sel_pmf)) = scene.selector.sample_at(&scene.lights, &ctx, u_sel) {
                let light = &scene.lights[i];
                if let Some(ls) = light.sample_li(&ctx, u_light) {
                    let wi = frame.to_local(ls.wi);
                    let f = material.eval(wo, wi, &sp);
                    if ls.pdf > 0.0 && ls.radiance != Rgb::ZERO && f != Rgb::ZERO {
                        stats.rays += 1;
                        if !shadowed(scene, s.offset, (hit.p, hit.p_err), ng, &ls) {
                            let pdf_l = sel_pmf * ls.pdf;
                            let w = if ls.delta || s.strategy == Strategy::Light {
                                1.0
                            } else {
                                s.weight(pdf_l, material.pdf(wo, wi, &sp))
                            };
                            l += beta * f * wi.z.abs() * ls.radiance * (w / pdf_l);
                        }
                    }
                }
            }
        } else {
            // Keep the dimension layout the same whatever the strategy: skip the light choice
            // and the light's pair without computing them.
            stream.skip(3);
        }

        // Continue the path by BSDF sampling.
        let u_lobe = stream.next_f32();
        let u_dir = stream.next_2d();
        let Some(bs) = material.sample(wo, &sp, u_lobe, u_dir) else {
            break;
        };
        if bs.pdf <= 0.0 || bs.weight == Rgb::ZERO || !bs.weight.is_finite() {
            break;
        }
        beta *= bs.weight;
        depth += 1;
        // The ray at `max_depth` is traced only for the emission it may reach: skip it where
        // that emission is zero or weighted zero (the image is unchanged), and never trace a
        // path whose throughput is zero.
        if beta == Rgb::ZERO || (depth >= s.max_depth && !last_ray_counts(scene, s, bs.delta)) {
            break;
        }
        let wi_world = frame.to_world(bs.wi);
        prev = Bounce {
            ctx,
            bsdf_pdf: bs.pdf,
            specular: bs.delta,
        };
        let side = if ng.dot(wi_world) >= 0.0 { ng } else { -ng };
        ray = Ray::new(s.offset.apply_with_error(hit.p, hit.p_err, side), wi_world);

        if depth > s.rr_depth {
            let q = (1.0 - beta.max_element()).max(0.05);
            if stream.next_f32() < q {
                break;
            }
            beta /= 1.0 - q;
        }
    }
    l
}

/// Whether emission found by a BSDF-sampled ray can count: some light can be hit, and the
/// strategy weights it (`light` counts it only after a specular bounce).
fn last_ray_counts(scene: &Scene, s: &PathSettings, specular: bool) -> bool {
    scene.emission_reachable && (specular || s.strategy != Strategy::Light)
}

/// MIS weight of emission reached by BSDF sampling (the light pdf is computed only if needed).
fn emission_weight(s: &PathSettings, prev: &Bounce, pdf_light: impl FnOnce() -> f32) -> f32 {
    if prev.specular {
        return 1.0;
    }
    match s.strategy {
        Strategy::Bsdf => 1.0,
        Strategy::Light => 0.0,
        Strategy::Mis => s.weight(prev.bsdf_pdf, pdf_light()),
    }
}

fn emitter_hit(hit: &SurfaceHit) -> EmitterHit {
    EmitterHit {
        p: hit.p,
        n: hit.ng,
        prim: hit.prim,
    }
}

/// Whether the segment from a surface point (with its error bound) towards a light sample is
/// blocked. Both ends are offset off their surfaces so neither re-hits its own geometry; lights
/// at infinity get a ray that must escape the scene.
pub fn shadowed(
    scene: &Scene,
    offset: RayOffset,
    (p, p_err): (Vec3, f32),
    ng: Vec3,
    ls: &LightSample,
) -> bool {
    let (wi, p_light, n_light, dist) = (ls.wi, ls.p_light, ls.n_light, ls.dist);
    let side = if ng.dot(wi) >= 0.0 { ng } else { -ng };
    let o = offset.apply_with_error(p, p_err, side);
    let ray = if dist.is_finite() {
        let target = if n_light == Vec3::ZERO {
            p_light
        } else {
            let toward = if n_light.dot(-wi) >= 0.0 {
                n_light
            } else {
                -n_light
            };
            offset.apply(p_light, toward)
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
