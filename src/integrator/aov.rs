//! What a camera path records for the AOV layers (see `film::aov`): the first surface's
//! distance, and the albedo and normal of the first non-specular surface, reached through
//! perfectly specular (delta) bounces.
//!
//! The path tracer calls [`AovSink::surface`] at every surface it reaches; [`NoAov`] does
//! nothing and is inlined away, so a render that asks for no layer does no AOV work.

use glam::Vec3;

use crate::geometry::{Ray, Rgb};
use crate::scene::{Scene, SurfaceHit};

/// Receives the surfaces of one camera path, in order, with the path throughput `beta` on
/// arrival.
pub trait AovSink {
    fn surface(&mut self, scene: &Scene, ray: &Ray, hit: &SurfaceHit, beta: Rgb);
}

/// Records nothing.
pub struct NoAov;

impl AovSink for NoAov {
    #[inline(always)]
    fn surface(&mut self, _: &Scene, _: &Ray, _: &SurfaceHit, _: Rgb) {}
}

/// One sample's AOV record (zeros where the path found nothing).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct AovSample {
    pub albedo: Rgb,
    pub normal: Vec3,
    pub depth: f32,
    /// Surfaces seen so far.
    surfaces: u32,
    /// A non-specular surface was reached: albedo and normal are final.
    done: bool,
}

impl AovSink for AovSample {
    fn surface(&mut self, scene: &Scene, ray: &Ray, hit: &SurfaceHit, beta: Rgb) {
        if self.done {
            return;
        }
        if self.surfaces == 0 {
            self.depth = (hit.p - ray.o).length();
        }
        self.surfaces += 1;
        let material = scene.material_of(hit);
        if material.is_delta() {
            return;
        }
        // Only delta bounces came before, so `beta` is the specular chain's tint (Fresnel
        // reflectance or transmittance of the branch taken): averaged over samples this gives
        // Open Image Denoise's Fresnel blend of the reflected and transmitted albedos.
        let tint = beta.clamp(Rgb::ZERO, Rgb::ONE);
        self.albedo = (tint * material.albedo_hint(&scene.shading_point(hit, material)))
            .clamp(Rgb::ZERO, Rgb::ONE);
        self.normal = if hit.ns.dot(ray.d) > 0.0 {
            -hit.ns
        } else {
            hit.ns
        };
        self.done = true;
    }
}
