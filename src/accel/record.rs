//! Records the rays a render sends to Embree, in the order traced, so that
//! `luz bench --replay` can trace exactly those rays again through the same Embree calls.
//! Off unless [`start`] is called: the hot path then pays one relaxed atomic load per ray.
//! While on, every query takes a lock (recording is for a single-threaded benchmark pass).

use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, Ordering};

use crate::geometry::Ray;

static ACTIVE: AtomicBool = AtomicBool::new(false);
static RAYS: Mutex<Vec<RecordedRay>> = Mutex::new(Vec::new());

/// One query: the ray and whether it was an occlusion (shadow) query.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RecordedRay {
    pub ray: Ray,
    pub occluded: bool,
}

#[inline]
pub fn active() -> bool {
    ACTIVE.load(Ordering::Relaxed)
}

#[cold]
pub fn push(ray: &Ray, occluded: bool) {
    RAYS.lock()
        .unwrap_or_else(|e| e.into_inner())
        .push(RecordedRay {
            ray: *ray,
            occluded,
        });
}

/// Starts recording (clearing what an earlier recording left).
pub fn start() {
    RAYS.lock().unwrap_or_else(|e| e.into_inner()).clear();
    ACTIVE.store(true, Ordering::SeqCst);
}

/// Stops recording and returns the rays, in the order they were traced.
pub fn stop() -> Vec<RecordedRay> {
    ACTIVE.store(false, Ordering::SeqCst);
    std::mem::take(&mut *RAYS.lock().unwrap_or_else(|e| e.into_inner()))
}
