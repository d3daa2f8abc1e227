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
//!
//! A path is a [`PathState`] advanced in two halves per bounce, [`PathState::arrive`] (at the
//! surface the ray found: emission, and the light sample's shadow ray) and
//! [`PathState::leave`] (given that ray's visibility: the light's contribution, then the next
//! ray), so that the scalar loop [`li`] and the batched core (`integrator::batched`), which
//! traces many paths' rays together between the halves, run the same arithmetic.

use glam::Vec3;

use crate::geometry::{Ray, RayOffset, Rgb};
use crate::integrator::aov::{AovSink, NoAov};
use crate::lights::{EmitterHit, LightSample, LightSampleContext};
use crate::materials::Material;
use crate::materials::shading::ShadingPoint;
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

/// The surface a path is at between [`PathState::arrive`] and [`PathState::leave`].
#[derive(Clone, Copy)]
pub struct At<'a> {
    material: &'a Material,
    sp: ShadingPoint<'a>,
    wo: Vec3,
    ctx: LightSampleContext,
    /// The hit point, its error bound and the geometric normal (where rays leave from).
    p: Vec3,
    p_err: f32,
    ng: Vec3,
    /// The light sample whose shadow ray `arrive` returned, if any.
    nee: Option<Nee>,
}

/// A light sample waiting for its shadow ray's answer.
#[derive(Clone, Copy)]
struct Nee {
    /// Direction to the light in the shading frame.
    wi: Vec3,
    f: Rgb,
    radiance: Rgb,
    /// Selection pmf × the light's pdf.
    pdf_l: f32,
    delta: bool,
}

/// One camera path in flight.
pub struct PathState {
    /// Radiance gathered so far.
    pub l: Rgb,
    beta: Rgb,
    /// The ray the path traces next (valid while the path goes on).
    pub ray: Ray,
    prev: Bounce,
    depth: u32,
}

/// What [`PathState::arrive`] leaves to the caller.
// Returned once a bounce and taken apart at once: boxing the surface would allocate a bounce.
#[allow(clippy::large_enum_variant)]
pub enum Arrival<'a> {
    /// The path has ended; its radiance is final.
    Done,
    /// Trace this shadow ray (if any) and pass the surface and whether the ray is unblocked
    /// to [`PathState::leave`].
    Shade(At<'a>, Option<Ray>),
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
    let mut path = PathState::new(ray);
    loop {
        stats.rays += 1;
        let hit = scene.intersect(&path.ray);
        let goes_on = path.arrive_then(scene, s, hit, (stream, stats, aov), |p, at, shadow, st| {
            let visible = shadow.is_some_and(|r| !scene.occluded(&r));
            p.leave(scene, s, at, visible, st)
        });
        if goes_on != Some(true) {
            break;
        }
    }
    path.l
}

impl PathState {
    pub fn new(ray: Ray) -> Self {
        PathState {
            l: Rgb::ZERO,
            beta: Rgb::ONE,
            ray,
            // The camera ray counts as specular: what it sees directly is never MIS-weighted.
            prev: Bounce {
                ctx: LightSampleContext {
                    p: ray.o,
                    n: Vec3::ZERO,
                },
                bsdf_pdf: 0.0,
                specular: true,
            },
            depth: 0,
        }
    }

    /// The path's ray found `hit` (or escaped): adds the emission reached, and unless the path
    /// ends here, samples a light. The shadow ray returned is counted in `stats`.
    #[inline(always)]
    pub fn arrive<'a, A: AovSink>(
        &mut self,
        scene: &'a Scene,
        s: &PathSettings,
        hit: Option<SurfaceHit>,
        stream: &mut Sampler,
        stats: &mut PathStats,
        aov: &mut A,
    ) -> Arrival<'a> {
        let then = |_: &mut Self, at: &At<'a>, shadow, _: &mut Sampler| Arrival::Shade(*at, shadow);
        self.arrive_then(scene, s, hit, (stream, stats, aov), then)
            .unwrap_or(Arrival::Done)
    }

    /// [`Self::arrive`], lending the surface and handing the shadow ray to `then` (with the
    /// path and the stream) instead of returning them, or `None` where the path ends: the
    /// scalar loop continues there without copying the surface out.
    #[inline(always)]
    pub fn arrive_then<'a, A: AovSink, R>(
        &mut self,
        scene: &'a Scene,
        s: &PathSettings,
        hit: Option<SurfaceHit>,
        (stream, stats, aov): (&mut Sampler, &mut PathStats, &mut A),
        then: impl FnOnce(&mut Self, &At<'a>, Option<Ray>, &mut Sampler) -> R,
    ) -> Option<R> {
        let ray = self.ray;
        let dir = ray.d.normalize();
        let Some(hit) = hit else {
            self.escape(scene, s, dir);
            return None;
        };
        aov.surface(scene, &ray, &hit, self.beta);
        let wo_world = -dir;
        // Emission of the surface reached.
        if let Some(li_idx) = scene.shapes[hit.shape].light {
            let eh = emitter_hit(&hit);
            let le = scene.lights[li_idx].l(&eh, wo_world);
            if le != Rgb::ZERO {
                let prev = &self.prev;
                let pdf_light = || {
                    scene.selector.pmf_at(&scene.lights, &prev.ctx, li_idx)
                        * scene.lights[li_idx].pdf_li(&prev.ctx, dir, Some(&eh))
                };
                self.l += self.beta * le * emission_weight(s, prev, pdf_light);
            }
        }
        if self.depth >= s.max_depth {
            return None;
        }
        let material = scene.material_of(&hit);
        // The shading frame keeps the shape's orientation (one-sided materials and dielectrics
        // need to know the side); the light context's normal faces the arriving ray.
        let n_facing = if hit.ns.dot(wo_world) < 0.0 {
            -hit.ns
        } else {
            hit.ns
        };
        let ctx = LightSampleContext {
            p: hit.p,
            n: n_facing,
        };
        // The shading point is built in its place in `at` (moving it costs a copy a bounce).
        let mut at = At {
            material,
            sp: scene.shading_point(&hit, material),
            wo: Vec3::ZERO,
            ctx,
            p: hit.p,
            p_err: hit.p_err,
            ng: hit.ng,
            nee: None,
        };
        at.wo = at.sp.frame.to_local(wo_world);
        // Next-event estimation. The bounce's dimensions start here (Sobol's fixed layout).
        stream.start_bounce(self.depth);
        let shadow = sample_light(scene, s, &at, stream).map(|(ray, nee)| {
            stats.rays += 1;
            at.nee = Some(nee);
            ray
        });
        Some(then(self, &at, shadow, stream))
    }

    /// Emission from the infinite lights along an escaped ray.
    fn escape(&mut self, scene: &Scene, s: &PathSettings, dir: Vec3) {
        for &i in &scene.infinite_lights {
            let le = scene.lights[i].le(dir);
            if le != Rgb::ZERO {
                let prev = &self.prev;
                let pdf_light = || {
                    scene.selector.pmf_at(&scene.lights, &prev.ctx, i)
                        * scene.lights[i].pdf_li(&prev.ctx, dir, None)
                };
                self.l += self.beta * le * emission_weight(s, prev, pdf_light);
            }
        }
    }

    /// Completes the bounce [`Self::arrive`] began: the light sample counts if its shadow ray
    /// was `visible`; then the path continues by BSDF sampling. Returns whether it goes on
    /// (with [`Self::ray`] to trace next).
    #[inline(always)]
    pub fn leave(
        &mut self,
        scene: &Scene,
        s: &PathSettings,
        at: &At<'_>,
        visible: bool,
        stream: &mut Sampler,
    ) -> bool {
        let material = at.material;
        if let Some(nee) = at.nee.as_ref().filter(|_| visible) {
            let w = if nee.delta || s.strategy == Strategy::Light {
                1.0
            } else {
                s.weight(nee.pdf_l, material.pdf(at.wo, nee.wi, &at.sp))
            };
            self.l += self.beta * nee.f * nee.wi.z.abs() * nee.radiance * (w / nee.pdf_l);
        }

        // Continue the path by BSDF sampling.
        let u_lobe = stream.next_f32();
        let u_dir = stream.next_2d();
        let Some(bs) = material.sample(at.wo, &at.sp, u_lobe, u_dir) else {
            return false;
        };
        if bs.pdf <= 0.0 || bs.weight == Rgb::ZERO || !bs.weight.is_finite() {
            return false;
        }
        self.beta *= bs.weight;
        self.depth += 1;
        // The ray at `max_depth` is traced only for the emission it may reach: skip it where
        // that emission is zero or weighted zero (the image is unchanged), and never trace a
        // path whose throughput is zero.
        if self.beta == Rgb::ZERO
            || (self.depth >= s.max_depth && !last_ray_counts(scene, s, bs.delta))
        {
            return false;
        }
        let wi_world = at.sp.frame.to_world(bs.wi);
        self.prev = Bounce {
            ctx: at.ctx,
            bsdf_pdf: bs.pdf,
            specular: bs.delta,
        };
        let ng = at.ng;
        let side = if ng.dot(wi_world) >= 0.0 { ng } else { -ng };
        self.ray = Ray::new(s.offset.apply_with_error(at.p, at.p_err, side), wi_world);

        if self.depth > s.rr_depth {
            let q = (1.0 - self.beta.max_element()).max(0.05);
            if stream.next_f32() < q {
                return false;
            }
            self.beta /= 1.0 - q;
        }
        true
    }
}

/// Next-event estimation at `at`: draws a light and a point on it, and returns the sample's
/// shadow ray and what it contributes if unblocked, when it can contribute. Draws the same
/// three dimensions whatever the strategy and material, so later dimensions do not move.
#[inline(always)]
fn sample_light(
    scene: &Scene,
    s: &PathSettings,
    at: &At<'_>,
    stream: &mut Sampler,
) -> Option<(Ray, Nee)> {
    if s.strategy == Strategy::Bsdf || at.material.is_delta() {
        // Skip the light choice and the light's pair without computing them.
        stream.skip(3);
        return None;
    }
    let u_sel = stream.next_f32();
    let u_light = stream.next_2d();
    let (i, sel_pmf) = scene.selector.sample_at(&scene.lights, &at.ctx, u_sel)?;
    let ls = scene.lights[i].sample_li(&at.ctx, u_light)?;
    let wi = at.sp.frame.to_local(ls.wi);
    let f = at.material.eval(at.wo, wi, &at.sp);
    if !(ls.pdf > 0.0 && ls.radiance != Rgb::ZERO && f != Rgb::ZERO) {
        return None;
    }
    let ray = shadow_ray(s.offset, (at.p, at.p_err), at.ng, &ls);
    let nee = Nee {
        wi,
        f,
        radiance: ls.radiance,
        pdf_l: sel_pmf * ls.pdf,
        delta: ls.delta,
    };
    Some((ray, nee))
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

/// The shadow ray from a surface point (with its error bound) towards a light sample: a ray
/// that hits nothing if the sample is unblocked. Both ends are offset off their surfaces so
/// neither re-hits its own geometry; lights at infinity get a ray that must escape the scene.
pub fn shadow_ray(offset: RayOffset, (p, p_err): (Vec3, f32), ng: Vec3, ls: &LightSample) -> Ray {
    let (wi, p_light, n_light, dist) = (ls.wi, ls.p_light, ls.n_light, ls.dist);
    let side = if ng.dot(wi) >= 0.0 { ng } else { -ng };
    let o = offset.apply_with_error(p, p_err, side);
    if dist.is_finite() {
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
    }
}
