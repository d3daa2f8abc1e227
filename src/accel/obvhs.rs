//! The same triangle queries as [`embree`](super::embree), answered by obvhs 0.4 (a CWBVH
//! built by PLOC, its `parallel` feature on): the independent implementation that
//! `luz bvh-check` and `luz bench` compare Embree with. obvhs's triangle test is Möller–Trumbore
//! in f32 and, as its own source says, not watertight.

use std::time::{Duration, Instant};

use glam::{Vec3, Vec3A};
use obvhs::BvhBuildParams;
use obvhs::cwbvh::CwBvh;
use obvhs::cwbvh::builder::build_cwbvh_from_tris;
use obvhs::ray::RayHit;
use obvhs::triangle::Triangle;

use crate::geometry::Ray;

/// A CWBVH over a list of triangles, each with the primitive id it answers with.
pub struct ObvhsMesh {
    bvh: CwBvh,
    tris: Vec<Triangle>,
    ids: Vec<u32>,
    /// Seconds spent building (the core build obvhs reports).
    pub build_seconds: f64,
}

impl ObvhsMesh {
    /// Triangles of an indexed mesh; triangle `i` answers as primitive `i`.
    pub fn new(positions: &[[f32; 3]], indices: &[[u32; 3]]) -> Self {
        let tris = indices
            .iter()
            .map(|t| t.map(|i| Vec3::from(positions[i as usize])))
            .collect();
        Self::from_triangles(tris, (0..indices.len() as u32).collect())
    }

    /// Triangles with explicit primitive ids (so a test can hand obvhs an altered copy).
    pub fn from_triangles(tris: Vec<[Vec3; 3]>, ids: Vec<u32>) -> Self {
        assert_eq!(tris.len(), ids.len());
        let tris: Vec<Triangle> = tris
            .iter()
            .map(|[a, b, c]| Triangle {
                v0: Vec3A::from(*a),
                v1: Vec3A::from(*b),
                v2: Vec3A::from(*c),
            })
            .collect();
        let start = Instant::now();
        let mut core = Duration::ZERO;
        let bvh = build_cwbvh_from_tris(&tris, BvhBuildParams::medium_build(), &mut core);
        let _ = core;
        ObvhsMesh {
            bvh,
            tris,
            ids,
            build_seconds: start.elapsed().as_secs_f64(),
        }
    }

    /// Bytes of the BVH nodes, primitive index list and triangle copies.
    pub fn bytes(&self) -> usize {
        self.bvh.nodes.capacity() * std::mem::size_of::<obvhs::cwbvh::node::CwBvhNode>()
            + self.bvh.primitive_indices.capacity() * 4
            + self.tris.capacity() * std::mem::size_of::<Triangle>()
            + self.ids.capacity() * 4
    }

    fn ray(ray: &Ray) -> obvhs::ray::Ray {
        obvhs::ray::Ray::new(Vec3A::from(ray.o), Vec3A::from(ray.d), ray.tmin, ray.tmax)
    }

    /// Closest hit: (t, primitive id).
    pub fn intersect(&self, ray: &Ray) -> Option<(f32, u32)> {
        let mut hit = RayHit::none();
        let r = Self::ray(ray);
        if self.bvh.ray_traverse(r, &mut hit, |r, id| {
            self.tris[self.bvh.primitive_indices[id] as usize].intersect(r)
        }) {
            let tri = self.bvh.primitive_indices[hit.primitive_id as usize] as usize;
            Some((hit.t, self.ids[tri]))
        } else {
            None
        }
    }

    /// Whether anything is hit within `[tmin, tmax]`.
    pub fn occluded(&self, ray: &Ray) -> bool {
        !self.bvh.ray_traverse_miss(Self::ray(ray), |r, id| {
            self.tris[self.bvh.primitive_indices[id] as usize].intersect(r)
        })
    }
}
