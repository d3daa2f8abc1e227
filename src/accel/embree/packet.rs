//! Fixed-width ray packets through Embree's `rtcIntersect8` / `rtcOccluded8`, for the batched
//! core.
//!
//! Embree's packet traversal may give a lane a different answer depending on the other lanes
//! (it switches between packet and single-ray traversal by how many lanes are active, and
//! equal-t hits resolve in traversal order), so a lane's result is a function of the whole
//! packet. Callers keep images deterministic by fixing what each packet holds from what it
//! traces (pixel, sample, bounce), never from scheduling.

use glam::Vec3;

use super::{Hit, INVALID_ID, Scene, ffi, intersect_context};
use crate::geometry::Ray;

/// Lanes per packet.
pub const WIDTH: usize = 8;

/// A bit per lane (bit k = lane k).
pub type LaneMask = u8;

/// Embree's valid mask: -1 for a lane to trace, 0 to skip. Packets and masks must be 32-byte
/// aligned for `rtcIntersect8`.
#[repr(C, align(32))]
struct Valid([i32; WIDTH]);

fn valid(live: LaneMask) -> Valid {
    Valid(std::array::from_fn(|k| -(((live >> k) & 1) as i32)))
}

/// The SoA packet of `rays`; lanes outside `live` get a harmless empty ray. `occluded` says
/// which query it is for, for `luz bench --replay`'s recording.
fn packet(rays: &[Ray; WIDTH], live: LaneMask, occluded: bool) -> ffi::RTCRay8 {
    let mut r = ffi::RTCRay8::default();
    for (k, ray) in rays.iter().enumerate() {
        let on = (live >> k) & 1 == 1;
        let (o, d, tmin, tmax) = if on {
            (ray.o, ray.d, ray.tmin, ray.tmax)
        } else {
            (Vec3::ZERO, Vec3::Z, 0.0, f32::NEG_INFINITY)
        };
        (r.org_x[k], r.org_y[k], r.org_z[k]) = (o.x, o.y, o.z);
        (r.dir_x[k], r.dir_y[k], r.dir_z[k]) = (d.x, d.y, d.z);
        (r.tnear[k], r.tfar[k]) = (tmin, tmax);
        r.mask[k] = u32::MAX;
        if on && super::super::record::active() {
            super::super::record::push(ray, occluded);
        }
    }
    r
}

impl Scene {
    /// Closest hits of the `live` lanes of `rays` (`None` elsewhere); `coherent` tells Embree
    /// the rays are coherent (camera rays of neighbouring pixels).
    pub fn intersect8(
        &self,
        rays: &[Ray; WIDTH],
        live: LaneMask,
        coherent: bool,
    ) -> [Option<Hit>; WIDTH] {
        let mut ctx = intersect_context();
        if coherent {
            ctx.flags = ffi::RTCIntersectContextFlags::RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
        }
        let v = valid(live);
        let mut rh = ffi::RTCRayHit8 {
            ray: packet(rays, live, false),
            hit: ffi::RTCHit8 {
                geomID: [INVALID_ID; WIDTH],
                primID: [INVALID_ID; WIDTH],
                instID: [[INVALID_ID; WIDTH]],
                ..Default::default()
            },
        };
        // SAFETY: the scene is committed and alive; ctx, the mask and the packet are valid
        // locals, 32-byte aligned (Valid and RTCRayHit8 are repr(align(32))).
        unsafe { ffi::rtcIntersect8(v.0.as_ptr(), self.raw.as_ptr(), &mut ctx, &mut rh) };
        let h = &rh.hit;
        std::array::from_fn(|k| {
            let found = (live >> k) & 1 == 1 && h.geomID[k] != INVALID_ID;
            found.then(|| Hit {
                t: rh.ray.tfar[k],
                geom_id: h.geomID[k],
                inst_id: h.instID[0][k],
                prim_id: h.primID[k],
                u: h.u[k],
                v: h.v[k],
                ng: Vec3::new(h.Ng_x[k], h.Ng_y[k], h.Ng_z[k]),
            })
        })
    }

    /// Which `live` lanes of `rays` are blocked within `[tmin, tmax]`.
    pub fn occluded8(&self, rays: &[Ray; WIDTH], live: LaneMask) -> LaneMask {
        let mut ctx = intersect_context();
        let v = valid(live);
        let mut r = packet(rays, live, true);
        // SAFETY: as in `intersect8`; RTCRay8 is 32-byte aligned.
        unsafe { ffi::rtcOccluded8(v.0.as_ptr(), self.raw.as_ptr(), &mut ctx, &mut r) };
        (0..WIDTH).fold(0, |m, k| {
            let blocked = (live >> k) & 1 == 1 && r.tfar[k] == f32::NEG_INFINITY;
            m | ((blocked as LaneMask) << k)
        })
    }
}
