//! The batched core's integrator: the paths of one packet (eight camera rays) advance together,
//! bounce by bounce. Each bounce traces the live lanes' rays (the camera rays as one coherent
//! Embree packet, later bounces one by one), runs every lane's [`PathState::arrive`], traces
//! the shadow rays as one packet, then runs every lane's [`PathState::leave`].
//!
//! A lane's path uses only its own random stream, so the radiance of a lane depends on the
//! other lanes only through what Embree's packet traversal returns for it (see
//! [`crate::scene::packet`]); the render loop fixes each packet's lanes by pixel and
//! sample, so images are deterministic. Lanes that end drop out of later packets; nothing
//! is compacted or reordered.

use crate::geometry::{Ray, Rgb};
use crate::integrator::path::{Arrival, At, PathState, PathStats};
use crate::sampling::Sampler;
use crate::scene::Scene;
use crate::scene::packet::{LaneMask, WIDTH};
use crate::settings::PathSettings;

/// The lanes set in `mask`, in order.
fn lanes(mut mask: LaneMask) -> impl Iterator<Item = usize> {
    std::iter::from_fn(move || {
        (mask != 0).then(|| {
            let k = mask.trailing_zeros() as usize;
            mask &= mask - 1;
            k
        })
    })
}

/// Radiance arriving along each `live` lane's camera ray (zero in the other lanes); lane k
/// draws from `streams[k]`.
pub fn li8(
    scene: &Scene,
    rays: &[Ray; WIDTH],
    live: LaneMask,
    s: &PathSettings,
    streams: &mut [Sampler; WIDTH],
    stats: &mut PathStats,
) -> [Rgb; WIDTH] {
    let mut paths: [PathState; WIDTH] = std::array::from_fn(|k| PathState::new(rays[k]));
    let mut active = live;
    let mut camera_rays = true;
    while active != 0 {
        stats.rays += active.count_ones() as u64;
        let traced: [Ray; WIDTH] = std::array::from_fn(|k| paths[k].ray);
        let hits = if camera_rays {
            // Camera rays of neighbouring pixels are coherent: one packet.
            scene.intersect8(&traced, active, true)
        } else {
            // Bounce rays are not: Embree's single-ray traversal was measured faster than its
            // packet traversal on them (benches/peers.py cores; the README gives the figures).
            std::array::from_fn(|k| {
                ((active >> k) & 1 == 1)
                    .then(|| scene.embree_hit(&traced[k]))
                    .flatten()
            })
        };
        camera_rays = false;
        let mut shadow = traced;
        let mut wants: LaneMask = 0;
        let mut at: [Option<At>; WIDTH] = Default::default();
        for k in lanes(active) {
            let hit = hits[k].map(|h| scene.surface_hit(&traced[k], &h));
            match paths[k].arrive(scene, s, hit, &mut streams[k], stats, &mut at[k]) {
                Arrival::Done => active &= !(1 << k),
                Arrival::Shade(Some(r)) => {
                    shadow[k] = r;
                    wants |= 1 << k;
                }
                Arrival::Shade(None) => {}
            }
        }
        let blocked = if wants != 0 {
            scene.occluded8(&shadow, wants)
        } else {
            0
        };
        for k in lanes(active) {
            let visible = (wants & !blocked) >> k & 1 == 1;
            let surface = at[k]
                .as_ref()
                .expect("an active lane has arrived at a surface");
            if !paths[k].leave(scene, s, surface, visible, &mut streams[k]) {
                active &= !(1 << k);
            }
        }
    }
    std::array::from_fn(|k| paths[k].l)
}
