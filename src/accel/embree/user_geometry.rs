//! Embree's user-geometry callbacks for luz's f64 spheres, disks and cylinders: bounds, and
//! intersect / occluded over Embree's structure-of-arrays ray packets of any width (one ray
//! for `rtcIntersect1`, a packet for the batched core).

use std::ffi::c_void;

use glam::Vec3;

use super::ffi;
use crate::geometry::{Analytic, SphereGeom};

pub(super) unsafe extern "C" fn sphere_bounds(args: *const ffi::RTCBoundsFunctionArguments) {
    // SAFETY: Embree passes valid arguments; the user pointer is the boxed SphereGeom set in
    // add_sphere, alive for the scene's lifetime.
    unsafe {
        let args = &*args;
        let s = &*(args.geometryUserPtr as *const SphereGeom);
        // Pad by an ulp-scale margin so the f32 box never clips the f64-exact surface.
        let pad = s.radius * (1.0 + 1e-6) + s.center.abs().max_element() * 1e-6;
        let out = &mut *args.bounds_o;
        out.lower_x = s.center.x - pad;
        out.lower_y = s.center.y - pad;
        out.lower_z = s.center.z - pad;
        out.upper_x = s.center.x + pad;
        out.upper_y = s.center.y + pad;
        out.upper_z = s.center.z + pad;
    }
}

/// Embree's ray packets as a user-geometry callback sees them (`RTCRayHitN`, `RTCRayN`): N
/// lanes in structure-of-arrays order, each field N 4-byte words, the ray's twelve fields then
/// the hit's. A single ray (N = 1, `RTCRayHit`) is the same layout.
/// `N` is a constant so that the single-ray case (every scalar-core query) compiles to the
/// fixed offsets of `RTCRayHit`.
struct Lanes<const N: usize> {
    base: *mut u32,
}

const TNEAR: usize = 3;
const TFAR: usize = 8;
const NG_X: usize = 12;
const HIT_U: usize = 15;
const PRIM_ID: usize = 17;
const GEOM_ID: usize = 18;
const INST_ID: usize = 19;

impl<const N: usize> Lanes<N> {
    fn new(base: *mut c_void) -> Self {
        Lanes {
            base: base as *mut u32,
        }
    }

    /// Field `f` of lane `i`.
    /// SAFETY (callers): `i < N`, and `f` is within the packet Embree passed (hit fields only
    /// for an intersect callback's `RTCRayHitN`).
    unsafe fn get(&self, f: usize, i: usize) -> f32 {
        // SAFETY: see the function's contract.
        f32::from_bits(unsafe { *self.base.add(f * N + i) })
    }

    /// SAFETY (callers): as [`Self::get`].
    unsafe fn set(&self, f: usize, i: usize, bits: u32) {
        // SAFETY: see the function's contract.
        unsafe { *self.base.add(f * N + i) = bits }
    }

    /// Origin, direction, tnear and tfar of lane `i`.
    /// SAFETY (callers): as [`Self::get`].
    unsafe fn ray(&self, i: usize) -> (Vec3, Vec3, f32, f32) {
        // SAFETY: fields 0–8 are the ray's, present in every packet.
        unsafe {
            let o = Vec3::new(self.get(0, i), self.get(1, i), self.get(2, i));
            let d = Vec3::new(self.get(4, i), self.get(5, i), self.get(6, i));
            (o, d, self.get(TNEAR, i), self.get(TFAR, i))
        }
    }

    /// Records a hit at `t` with normal `ng` and uv (0, 0) in lane `i` of an `RTCRayHitN`.
    /// SAFETY (callers): as [`Self::get`], on an intersect callback's packet.
    unsafe fn hit(&self, i: usize, t: f32, ng: Vec3, args: &ffi::RTCIntersectFunctionNArguments) {
        // SAFETY: see the function's contract; the context is Embree's, valid for the call.
        unsafe {
            self.set(TFAR, i, t.to_bits());
            for (k, c) in ng.to_array().into_iter().enumerate() {
                self.set(NG_X + k, i, c.to_bits());
            }
            self.set(HIT_U, i, 0);
            self.set(HIT_U + 1, i, 0);
            self.set(PRIM_ID, i, args.primID);
            self.set(GEOM_ID, i, args.geomID);
            self.set(INST_ID, i, (*args.context).instID[0]);
        }
    }

    /// Whether lane `i` of a callback's `valid` mask is to be tested.
    /// SAFETY (callers): `valid` points at `N` ints (Embree's mask) and `i < N`.
    unsafe fn live(valid: *const i32, i: usize) -> bool {
        // SAFETY: see the function's contract.
        unsafe { *valid.add(i) != 0 }
    }
}

/// Calls `body::<N>` for the packet width Embree passed (1, 4, 8 or 16: the widths it traces).
macro_rules! by_width {
    ($n:expr, $body:ident, $args:expr) => {
        match $n {
            1 => $body::<1>($args),
            4 => $body::<4>($args),
            8 => $body::<8>($args),
            16 => $body::<16>($args),
            n => unreachable!("Embree packet width {n}"),
        }
    };
}

pub(super) unsafe extern "C" fn sphere_intersect(args: *const ffi::RTCIntersectFunctionNArguments) {
    // SAFETY: Embree passes valid arguments for the call.
    unsafe { by_width!((*args).N, sphere_intersect_n, &*args) }
}

/// SAFETY (callers): Embree's arguments, `rayhit` an RTCRayHitN of width N (one RTCRayHit for
/// rtcIntersect1) and `valid` N ints; the user pointer is the boxed SphereGeom set in
/// add_sphere, alive for the scene's lifetime.
unsafe fn sphere_intersect_n<const N: usize>(args: &ffi::RTCIntersectFunctionNArguments) {
    // SAFETY: see the function's contract; lanes are < N.
    unsafe {
        let s = &*(args.geometryUserPtr as *const SphereGeom);
        let rays = Lanes::<N>::new(args.rayhit as *mut c_void);
        for i in (0..N).filter(|&i| Lanes::<N>::live(args.valid, i)) {
            let (o, d, tnear, tfar) = rays.ray(i);
            let t = if N == 1 {
                s.intersect(o, d, tnear, tfar)
            } else {
                s.intersect_culled(o, d, tnear, tfar)
            };
            if let Some(t) = t {
                let p = o.as_dvec3() + d.as_dvec3() * t as f64;
                let n = (p - s.center.as_dvec3()).as_vec3();
                rays.hit(i, t, n, args);
            }
        }
    }
}

pub(super) unsafe extern "C" fn sphere_occluded(args: *const ffi::RTCOccludedFunctionNArguments) {
    // SAFETY: Embree passes valid arguments for the call.
    unsafe { by_width!((*args).N, sphere_occluded_n, &*args) }
}

/// SAFETY (callers): as [`sphere_intersect_n`], with an RTCRayN of width N.
unsafe fn sphere_occluded_n<const N: usize>(args: &ffi::RTCOccludedFunctionNArguments) {
    // SAFETY: see the function's contract; lanes are < N.
    unsafe {
        let s = &*(args.geometryUserPtr as *const SphereGeom);
        let rays = Lanes::<N>::new(args.ray as *mut c_void);
        for i in (0..N).filter(|&i| Lanes::<N>::live(args.valid, i)) {
            let (o, d, tnear, tfar) = rays.ray(i);
            if s.intersect(o, d, tnear, tfar).is_some() {
                rays.set(TFAR, i, f32::NEG_INFINITY.to_bits());
            }
        }
    }
}

pub(super) unsafe extern "C" fn analytic_bounds(args: *const ffi::RTCBoundsFunctionArguments) {
    // SAFETY: Embree passes valid arguments; the user pointer is the boxed Analytic set in
    // add_analytic, alive for the scene's lifetime.
    unsafe {
        let args = &*args;
        let s = &*(args.geometryUserPtr as *const Analytic);
        let (lo, hi) = s.bounds();
        // Pad by an ulp-scale margin so the f32 box never clips the f64-exact surface.
        let pad = 1e-6 * ((hi - lo).max_element() + lo.abs().max(hi.abs()).max_element());
        let (lo, hi) = ((lo - pad).as_vec3(), (hi + pad).as_vec3());
        let out = &mut *args.bounds_o;
        (out.lower_x, out.lower_y, out.lower_z) = (lo.x, lo.y, lo.z);
        (out.upper_x, out.upper_y, out.upper_z) = (hi.x, hi.y, hi.z);
    }
}

pub(super) unsafe extern "C" fn analytic_intersect(
    args: *const ffi::RTCIntersectFunctionNArguments,
) {
    // SAFETY: Embree passes valid arguments for the call.
    unsafe { by_width!((*args).N, analytic_intersect_n, &*args) }
}

/// SAFETY (callers): as [`sphere_intersect_n`]; the user pointer is the boxed Analytic of
/// add_analytic.
unsafe fn analytic_intersect_n<const N: usize>(args: &ffi::RTCIntersectFunctionNArguments) {
    // SAFETY: see the function's contract; lanes are < N.
    unsafe {
        let s = &*(args.geometryUserPtr as *const Analytic);
        let rays = Lanes::<N>::new(args.rayhit as *mut c_void);
        for i in (0..N).filter(|&i| Lanes::<N>::live(args.valid, i)) {
            let (o, d, tnear, tfar) = rays.ray(i);
            if let Some(t) = s.intersect(o, d, tnear, tfar) {
                // The normal is found when the hit is shaded (`Scene::intersect`).
                rays.hit(i, t, Vec3::ZERO, args);
            }
        }
    }
}

pub(super) unsafe extern "C" fn analytic_occluded(args: *const ffi::RTCOccludedFunctionNArguments) {
    // SAFETY: Embree passes valid arguments for the call.
    unsafe { by_width!((*args).N, analytic_occluded_n, &*args) }
}

/// SAFETY (callers): as [`sphere_occluded_n`]; the user pointer is the boxed Analytic.
unsafe fn analytic_occluded_n<const N: usize>(args: &ffi::RTCOccludedFunctionNArguments) {
    // SAFETY: see the function's contract; lanes are < N.
    unsafe {
        let s = &*(args.geometryUserPtr as *const Analytic);
        let rays = Lanes::<N>::new(args.ray as *mut c_void);
        for i in (0..N).filter(|&i| Lanes::<N>::live(args.valid, i)) {
            let (o, d, tnear, tfar) = rays.ray(i);
            if s.intersect(o, d, tnear, tfar).is_some() {
                rays.set(TFAR, i, f32::NEG_INFINITY.to_bits());
            }
        }
    }
}
