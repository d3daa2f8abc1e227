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
//! A bounce is a chain of steps, each its own function: the emission reached
//! ([`add_escaped`], [`add_emitted`]), the surface ([`At::new`]), next-event estimation
//! ([`sample_light`], [`Nee::contribution`] once the shadow ray is answered), and the next ray
//! ([`scatter`]). The batched core (`integrator::batched`), which traces many paths' rays
//! together between the steps, runs them through [`PathState::arrive`] and
//! [`PathState::leave`].
//!
//! The scalar loop [`li`] is the same bounce written out in one function, its state in locals:
//! through the steps it measured about 5 % slower on the Cornell box (1 thread), from inlining
//! and register use, not arithmetic. [`li_stepwise`] drives the steps one ray at a time, and a
//! test holds it and [`li`] bit-identical on every scene; a change to one must go into both.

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
pub enum Arrival {
    /// The path has ended; its radiance is final.
    Done,
    /// Trace this shadow ray (if any) and pass the surface (left in the caller's slot) and
    /// whether the ray is unblocked to [`PathState::leave`].
    Shade(Option<Ray>),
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
    let mut prev = Bounce::camera(ray.o);
    let mut depth = 0;
    loop {
        stats.rays += 1;
        let dir = ray.d.normalize();
        let Some(hit) = scene.intersect(&ray) else {
            add_escaped(&mut l, beta, scene, s, &prev, dir);
            break;
        };
        aov.surface(scene, &ray, &hit, beta);
        add_emitted(&mut l, beta, scene, s, &prev, &hit, dir);
        if depth >= s.max_depth {
            break;
        }
        // As `At::new`, `sample_light`, `Nee::contribution` and `scatter`, in that order.
        let wo_world = -dir;
        let material = scene.material_of(&hit);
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
                        let r = shadow_ray(s.offset, (hit.p, hit.p_err), ng, &ls);
                        if !scene.occluded(&r) {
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
            stream.skip(3);
        }
        if last_ray_is_dark(scene, s, depth) {
            break;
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

/// [`li`] run through [`PathState::arrive`] and [`PathState::leave`], one ray at a time: the
/// batched core's steps without its packets. Tests compare it with [`li`] bit for bit, which
/// keeps the fused loop and the steps doing the same arithmetic.
pub fn li_stepwise(
    scene: &Scene,
    ray: Ray,
    s: &PathSettings,
    stream: &mut Sampler,
    stats: &mut PathStats,
) -> Rgb {
    let mut path = PathState::new(ray);
    loop {
        stats.rays += 1;
        let hit = scene.intersect(&path.ray);
        let mut at = None;
        let Arrival::Shade(shadow) = path.arrive(scene, s, hit, stream, stats, &mut at) else {
            break;
        };
        let at = at.as_ref().expect("arrive left the surface");
        let visible = shadow.is_some_and(|r| !scene.occluded(&r));
        if !path.leave(scene, s, at, visible, stream) {
            break;
        }
    }
    path.l
}

impl Bounce {
    /// The camera ray counts as specular: what it sees directly is never MIS-weighted.
    fn camera(o: Vec3) -> Self {
        Bounce {
            ctx: LightSampleContext {
                p: o,
                n: Vec3::ZERO,
            },
            bsdf_pdf: 0.0,
            specular: true,
        }
    }
}

impl<'a> At<'a> {
    /// The surface of `hit`, seen from the direction `wo_world`.
    #[inline(always)]
    fn new(scene: &'a Scene, hit: &SurfaceHit, wo_world: Vec3) -> Self {
        let material = scene.material_of(hit);
        // The shading frame keeps the shape's orientation (one-sided materials and dielectrics
        // need to know the side); the light context's normal faces the arriving ray.
        let n_facing = if hit.ns.dot(wo_world) < 0.0 {
            -hit.ns
        } else {
            hit.ns
        };
        let sp = scene.shading_point(hit, material);
        At {
            material,
            wo: sp.frame.to_local(wo_world),
            sp,
            ctx: LightSampleContext {
                p: hit.p,
                n: n_facing,
            },
            p: hit.p,
            p_err: hit.p_err,
            ng: hit.ng,
            nee: None,
        }
    }
}

impl Nee {
    /// What the light sample adds to the radiance of a path of throughput `beta` at `at`, once
    /// its shadow ray is known to be unblocked.
    #[inline(always)]
    fn contribution(&self, s: &PathSettings, at: &At<'_>, beta: Rgb) -> Rgb {
        let w = if self.delta || s.strategy == Strategy::Light {
            1.0
        } else {
            s.weight(self.pdf_l, at.material.pdf(at.wo, self.wi, &at.sp))
        };
        beta * self.f * self.wi.z.abs() * self.radiance * (w / self.pdf_l)
    }
}

impl PathState {
    pub fn new(ray: Ray) -> Self {
        PathState {
            l: Rgb::ZERO,
            beta: Rgb::ONE,
            ray,
            prev: Bounce::camera(ray.o),
            depth: 0,
        }
    }

    /// The path's ray found `hit` (or escaped): adds the emission reached, and unless the path
    /// ends here, samples a light and leaves the surface in `slot` (built there: moving it
    /// costs a copy a bounce). The shadow ray returned is counted in `stats`.
    #[inline(always)]
    pub fn arrive<'a>(
        &mut self,
        scene: &'a Scene,
        s: &PathSettings,
        hit: Option<SurfaceHit>,
        stream: &mut Sampler,
        stats: &mut PathStats,
        slot: &mut Option<At<'a>>,
    ) -> Arrival {
        let dir = self.ray.d.normalize();
        let Some(hit) = hit else {
            add_escaped(&mut self.l, self.beta, scene, s, &self.prev, dir);
            return Arrival::Done;
        };
        add_emitted(&mut self.l, self.beta, scene, s, &self.prev, &hit, dir);
        if self.depth >= s.max_depth {
            return Arrival::Done;
        }
        let at = slot.insert(At::new(scene, &hit, -dir));
        stream.start_bounce(self.depth);
        let shadow = sample_light(scene, s, at, stream).map(|(ray, nee)| {
            stats.rays += 1;
            at.nee = Some(nee);
            ray
        });
        Arrival::Shade(shadow)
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
        if let Some(nee) = at.nee.as_ref().filter(|_| visible) {
            self.l += nee.contribution(s, at, self.beta);
        }
        match scatter(scene, s, at, stream, &mut self.beta, &mut self.depth) {
            Some((ray, bounce)) => {
                self.ray = ray;
                self.prev = bounce;
                true
            }
            None => false,
        }
    }
}

/// Emission from the infinite lights along an escaped ray, added to `l` for a path of
/// throughput `beta` whose last bounce was `prev`.
#[inline(always)]
fn add_escaped(l: &mut Rgb, beta: Rgb, scene: &Scene, s: &PathSettings, prev: &Bounce, dir: Vec3) {
    for &i in &scene.infinite_lights {
        let le = scene.lights[i].le(dir);
        if le != Rgb::ZERO {
            let pdf_light = || {
                scene.selector.pmf_at(&scene.lights, &prev.ctx, i)
                    * scene.lights[i].pdf_li(&prev.ctx, dir, None)
            };
            *l += beta * le * emission_weight(s, prev, pdf_light);
        }
    }
}

/// Emission of the surface `hit` reached along `dir`, added as [`add_escaped`] adds.
#[inline(always)]
fn add_emitted(
    l: &mut Rgb,
    beta: Rgb,
    scene: &Scene,
    s: &PathSettings,
    prev: &Bounce,
    hit: &SurfaceHit,
    dir: Vec3,
) {
    let Some(li_idx) = scene.shapes[hit.shape].light else {
        return;
    };
    let eh = emitter_hit(hit);
    let le = scene.lights[li_idx].l(&eh, -dir);
    if le != Rgb::ZERO {
        let pdf_light = || {
            scene.selector.pmf_at(&scene.lights, &prev.ctx, li_idx)
                * scene.lights[li_idx].pdf_li(&prev.ctx, dir, Some(&eh))
        };
        *l += beta * le * emission_weight(s, prev, pdf_light);
    }
}

/// Continues the path at `at` by BSDF sampling: updates the throughput `beta` and the `depth`,
/// and returns the next ray and the bounce that made it, or `None` where the path ends
/// (no sample, zero throughput, a last ray that cannot count, or Russian roulette).
#[inline(always)]
fn scatter(
    scene: &Scene,
    s: &PathSettings,
    at: &At<'_>,
    stream: &mut Sampler,
    beta: &mut Rgb,
    depth: &mut u32,
) -> Option<(Ray, Bounce)> {
    if last_ray_is_dark(scene, s, *depth) {
        return None;
    }
    let u_lobe = stream.next_f32();
    let u_dir = stream.next_2d();
    let bs = at.material.sample(at.wo, &at.sp, u_lobe, u_dir)?;
    if bs.pdf <= 0.0 || bs.weight == Rgb::ZERO || !bs.weight.is_finite() {
        return None;
    }
    *beta *= bs.weight;
    *depth += 1;
    // The ray at `max_depth` is traced only for the emission it may reach: skip it where
    // that emission is zero or weighted zero (the image is unchanged), and never trace a
    // path whose throughput is zero.
    if *beta == Rgb::ZERO || (*depth >= s.max_depth && !last_ray_counts(scene, s, bs.delta)) {
        return None;
    }
    let wi_world = at.sp.frame.to_world(bs.wi);
    let bounce = Bounce {
        ctx: at.ctx,
        bsdf_pdf: bs.pdf,
        specular: bs.delta,
    };
    let ng = at.ng;
    let side = if ng.dot(wi_world) >= 0.0 { ng } else { -ng };
    let ray = Ray::new(s.offset.apply_with_error(at.p, at.p_err, side), wi_world);
    if *depth > s.rr_depth {
        let q = (1.0 - beta.max_element()).max(0.05);
        if stream.next_f32() < q {
            return None;
        }
        *beta /= 1.0 - q;
    }
    Some((ray, bounce))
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

/// Whether the ray a BSDF sample at `depth` would make is the last and can find no emission:
/// then the path ends before sampling. The image is the same as sampling and dropping that ray
/// (nothing after it adds to the radiance, and the path's stream is not read again).
#[inline(always)]
fn last_ray_is_dark(scene: &Scene, s: &PathSettings, depth: u32) -> bool {
    depth + 1 >= s.max_depth && !scene.emission_reachable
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
