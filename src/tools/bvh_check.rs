//! `luz bvh-check`: trace the same rays through Embree and an obvhs CWBVH built over the same
//! triangles, and classify every disagreement by re-testing the ray against the triangles
//! involved in f64 (Möller–Trumbore in double precision, on the true triangles: the ones Embree
//! was given).
//!
//! Ray sets: primary camera rays (a pixel-centre grid), random rays (origins in the bounding
//! box grown by 20 %, uniform directions), and surface rays (from a random point on a random
//! triangle, nudged off it, to a random point on another: shadow-ray-like segments). Every ray
//! is asked for the closest hit and for occlusion in both engines.
//!
//! Classes of disagreement (bounds `EDGE_EPS` and `T_EPS`, both distances as a fraction of
//! the bounding-box diagonal; "within `EDGE_EPS` of an edge" means the ray meets the
//! triangle's plane at most that far from the edge's line, inside or outside):
//! - **equal-t neighbour**: different primitives, both within `EDGE_EPS` of containing the ray,
//!   at the same t within `T_EPS` (a ray through a shared edge or vertex: either is right);
//! - **edge leak**: one engine missed (or went past) a triangle that the ray passes within
//!   `EDGE_EPS` of an edge of; named by the engine that leaked;
//! - **endpoint**: the hit lies within `T_EPS` of the segment's start or end;
//! - **obvhs near clip**: obvhs missed a hit at t < [`OBVHS_NEAR_T`]: its CWBVH node test
//!   clamps the entry distance to a fixed `EPSILON = 1e-4` (in t, `cwbvh/node.rs` and
//!   `cwbvh/simd.rs`, marked `//ray.tmin?` there) instead of using the ray's `tmin`, so boxes
//!   that end before t = 1e-4 are skipped: random rays that start within 1e-4 of a surface;
//! - **real**: anything else: a reported hit on a triangle the ray clearly misses, or a
//!   clearly-hit triangle missed. Only these fail the check.

use std::fmt::Write as _;
use std::path::Path;
use std::sync::Arc;

use anyhow::{Result, bail};
use glam::Vec3;
use rayon::prelude::*;

use crate::accel::embree::{self, BuildOptions};
use crate::accel::obvhs::ObvhsMesh;
use crate::camera::Camera;
use crate::geometry::Ray;
use crate::geometry::TriangleBuffers;
use crate::sampling::rng::mix64;

/// Distance (times the bounding-box diagonal) from an edge within which a ray counts as
/// passing through it.
pub const EDGE_EPS: f64 = 1e-6;
/// Distance margin (times the bounding-box diagonal) within which two t values are equal.
pub const T_EPS: f64 = 1e-5;
/// obvhs's fixed near distance in its node test (see the module docs).
pub const OBVHS_NEAR_T: f64 = 1e-4;

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum RayKind {
    Primary,
    Random,
    Surface,
}

impl RayKind {
    pub const ALL: [RayKind; 3] = [RayKind::Primary, RayKind::Random, RayKind::Surface];
    pub fn name(self) -> &'static str {
        match self {
            RayKind::Primary => "primary",
            RayKind::Random => "random",
            RayKind::Surface => "surface",
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Class {
    EqualT,
    EdgeLeakEmbree,
    EdgeLeakObvhs,
    Endpoint,
    ObvhsNearClip,
    Real,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Query {
    HitMiss,
    PrimId,
    Distance,
    Occlusion,
}

/// One disagreement, with what each engine said.
#[derive(Clone, Debug)]
pub struct Disagreement {
    pub kind: RayKind,
    pub query: Query,
    pub class: Class,
    pub ray: Ray,
    pub embree: Option<(f32, u32)>,
    pub obvhs: Option<(f32, u32)>,
}

/// Counts for one ray set.
#[derive(Clone, Debug, Default)]
pub struct KindStats {
    pub rays: usize,
    pub embree_hits: usize,
    pub obvhs_hits: usize,
    pub hit_miss: usize,
    pub prim_id: usize,
    pub distance: usize,
    pub occlusion: usize,
    /// Max |Δt| · |d| over hits on the same primitive.
    pub max_dt: f64,
    pub equal_t: usize,
    pub edge_leak_embree: usize,
    pub edge_leak_obvhs: usize,
    pub endpoint: usize,
    pub near_clip: usize,
    pub real: usize,
}

pub struct Report {
    pub triangles: usize,
    pub diagonal: f64,
    pub embree_build_s: f64,
    pub obvhs_build_s: f64,
    pub kinds: Vec<(RayKind, KindStats)>,
    pub disagreements: Vec<Disagreement>,
}

impl Report {
    pub fn real(&self) -> usize {
        self.kinds.iter().map(|(_, k)| k.real).sum()
    }
    pub fn real_disagreements(&self) -> impl Iterator<Item = &Disagreement> {
        self.disagreements.iter().filter(|d| d.class == Class::Real)
    }
    pub fn text(&self) -> String {
        let mut s = String::new();
        let _ = writeln!(
            s,
            "bvh-check: {} triangles, diagonal {:.4}; build Embree {:.3} s, obvhs {:.3} s; \
             bounds: edge {EDGE_EPS:e} × diagonal, equal t {T_EPS:e} × diagonal, obvhs near clip t < {OBVHS_NEAR_T:e}",
            self.triangles, self.diagonal, self.embree_build_s, self.obvhs_build_s
        );
        for (k, st) in &self.kinds {
            let _ = writeln!(
                s,
                "  {:8} {} rays: hits Embree {} obvhs {}; disagreements: hit/miss {}, primID {}, \
                 distance {}, occlusion {}; max |Δt|·|d| (same prim) {:.3e}; classified: equal-t {}, \
                 edge leak (obvhs) {}, edge leak (Embree) {}, endpoint {}, obvhs near clip {}, real {}",
                k.name(),
                st.rays,
                st.embree_hits,
                st.obvhs_hits,
                st.hit_miss,
                st.prim_id,
                st.distance,
                st.occlusion,
                st.max_dt,
                st.equal_t,
                st.edge_leak_obvhs,
                st.edge_leak_embree,
                st.endpoint,
                st.near_clip,
                st.real
            );
        }
        for d in self.real_disagreements().take(10) {
            let _ = writeln!(
                s,
                "  real {:?} disagreement ({}): o {:?} d {:?} [{}, {}]: Embree {:?}, obvhs {:?}",
                d.query,
                d.kind.name(),
                d.ray.o,
                d.ray.d,
                d.ray.tmin,
                d.ray.tmax,
                d.embree,
                d.obvhs
            );
        }
        s
    }
}

/// What to check and how.
#[derive(Clone, Debug)]
pub struct CheckOptions {
    /// Rays per ray set.
    pub rays: usize,
    pub seed: u64,
    pub build: BuildOptions,
}

impl Default for CheckOptions {
    fn default() -> Self {
        CheckOptions {
            rays: 100_000,
            seed: 1,
            build: BuildOptions::default(),
        }
    }
}

/// Alterations of the copy given to obvhs only (to show the check has teeth).
#[derive(Clone, Debug, Default)]
pub struct Mutation {
    /// Triangles moved along their normal by 2 % of the diagonal.
    pub perturb: Vec<u32>,
    /// Triangles left out.
    pub delete: Vec<u32>,
}

/// f64 ray–triangle test: (t, signed distance in the plane from the nearest edge's line,
/// positive inside): min over edges of barycentric × altitude. `None` for a ray parallel to
/// the plane or a degenerate triangle.
pub fn exact_test(tri: [Vec3; 3], o: Vec3, d: Vec3) -> Option<(f64, f64)> {
    let [a, b, c] = tri.map(|v| v.as_dvec3());
    let (o, d) = (o.as_dvec3(), d.as_dvec3());
    let e1 = b - a;
    let e2 = c - a;
    let p = d.cross(e2);
    let det = e1.dot(p);
    if det == 0.0 || !det.is_finite() {
        return None;
    }
    let inv = 1.0 / det;
    let s = o - a;
    let u = s.dot(p) * inv;
    let q = s.cross(e1);
    let v = d.dot(q) * inv;
    let t = e2.dot(q) * inv;
    // Barycentric times the altitude onto the opposite edge: a distance in the plane.
    let area2 = e1.cross(e2).length();
    let h = |edge: glam::DVec3| area2 / edge.length();
    let w = 1.0 - u - v;
    Some((t, (u * h(c - a)).min(v * h(b - a)).min(w * h(c - b))))
}

/// A camera framing the bounds (for a bare mesh), at `res` pixels.
pub fn framing_camera(lo: Vec3, hi: Vec3, res: [u32; 2]) -> Camera {
    let c = (lo + hi) * 0.5;
    // A mesh of zero extent (every vertex at one point) still needs a camera off that point.
    let r = match (hi - lo).length() * 0.5 {
        r if r > c.abs().max_element() * 1e-6 && r.is_finite() => r,
        _ => (c.abs().max_element() * 1e-3).max(1.0),
    };
    let from = c + Vec3::new(0.35, 0.3, 1.0).normalize() * r * 2.6;
    Camera::look_at(from, c, Vec3::Y, 40.0, res[0], res[1])
}

fn uniform(h: u64) -> f32 {
    (h >> 40) as f32 / (1u64 << 24) as f32
}

fn unit_vector(h1: u64, h2: u64) -> Vec3 {
    let z = 1.0 - 2.0 * uniform(h1);
    let phi = std::f32::consts::TAU * uniform(h2);
    let r = (1.0 - z * z).max(0.0).sqrt();
    Vec3::new(r * phi.cos(), r * phi.sin(), z)
}

/// A point uniformly on triangle `tri` of the mesh, with its unit normal.
fn surface_point(tris: &TriangleBuffers, h: u64) -> (Vec3, Vec3) {
    let n = tris.indices().len() as u64;
    let prim = (mix64(h) % n) as u32;
    let [a, b, c] = tris.triangle(prim);
    let (mut u, mut v) = (uniform(mix64(h ^ 1)), uniform(mix64(h ^ 2)));
    if u + v > 1.0 {
        (u, v) = (1.0 - u, 1.0 - v);
    }
    let p = a + (b - a) * u + (c - a) * v;
    (p, (b - a).cross(c - a).normalize_or_zero())
}

/// The rays of one set (deterministic in `seed`).
pub fn rays(
    kind: RayKind,
    n: usize,
    seed: u64,
    camera: &Camera,
    tris: &TriangleBuffers,
) -> Vec<Ray> {
    let (lo, hi) = bounds(tris.positions());
    let diag = (hi - lo).length();
    let s = mix64(seed ^ (kind as u64 * 0x9e37_79b9));
    match kind {
        RayKind::Primary => {
            let aspect = camera.width as f64 / camera.height as f64;
            let h = ((n as f64 / aspect).sqrt().ceil() as u32).max(1);
            let w = ((n as f64 / h as f64).ceil() as u32).max(1);
            let mut cam = camera.clone();
            cam.width = w;
            cam.height = h;
            (0..n as u32)
                .map(|i| cam.generate_ray((i % w) as f32 + 0.5, (i / w) as f32 + 0.5))
                .collect()
        }
        RayKind::Random => (0..n as u64)
            .into_par_iter()
            .map(|i| {
                let h = mix64(s ^ i);
                let t = Vec3::new(
                    uniform(mix64(h ^ 11)),
                    uniform(mix64(h ^ 12)),
                    uniform(mix64(h ^ 13)),
                );
                let o = lo - (hi - lo) * 0.1 + (hi - lo) * 1.2 * t;
                Ray::new(o, unit_vector(mix64(h ^ 14), mix64(h ^ 15)))
            })
            .collect(),
        RayKind::Surface => (0..n as u64)
            .into_par_iter()
            .map(|i| {
                let h = mix64(s ^ i);
                let (p, np) = surface_point(tris, mix64(h ^ 21));
                let (q, nq) = surface_point(tris, mix64(h ^ 22));
                let d = q - p;
                let off = 1e-4 * diag;
                let o = p + np * off * d.dot(np).signum();
                let e = q - nq * off * d.dot(nq).signum();
                Ray::segment(o, e - o, 1.0)
            })
            .collect(),
    }
}

fn bounds(p: &[[f32; 3]]) -> (Vec3, Vec3) {
    p.iter().fold(
        (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY)),
        |(lo, hi), v| (lo.min(Vec3::from(*v)), hi.max(Vec3::from(*v))),
    )
}

/// Each engine's closest hit (t, primitive), |Δt|·|d| when on the same primitive, and the
/// disagreements of one ray.
type RayOutcome = (
    Option<(f32, u32)>,
    Option<(f32, u32)>,
    f64,
    Vec<Disagreement>,
);

/// Positions, triangles and the camera of the primary rays.
pub type CheckInput = (Vec<[f32; 3]>, Vec<[u32; 3]>, Camera);

struct Ctx<'a> {
    tris: &'a TriangleBuffers,
    tol: f64,
    edge: f64,
}

impl Ctx<'_> {
    /// f64 re-test of the true triangle `prim` against the ray.
    fn test(&self, ray: &Ray, prim: u32) -> Option<(f64, f64)> {
        exact_test(self.tris.triangle(prim), ray.o, ray.d)
    }
    fn dist(&self, ray: &Ray, dt: f64) -> f64 {
        dt.abs() * ray.d.as_dvec3().length()
    }
    fn near_end(&self, ray: &Ray, t: f64) -> bool {
        self.dist(ray, t - ray.tmin as f64) <= self.tol
            || self.dist(ray, ray.tmax as f64 - t) <= self.tol
    }

    /// One engine reported a hit on `prim`, the other nothing (`leaker` is the one that
    /// missed).
    fn one_sided(&self, ray: &Ray, prim: u32, leaker: Class) -> Class {
        match self.test(ray, prim) {
            None => Class::Real,
            Some((t, b)) => {
                if b < -self.edge {
                    Class::Real
                } else if leaker == Class::EdgeLeakObvhs && t < OBVHS_NEAR_T {
                    Class::ObvhsNearClip
                } else if self.near_end(ray, t) {
                    Class::Endpoint
                } else if b <= self.edge {
                    leaker
                } else {
                    Class::Real
                }
            }
        }
    }

    fn classify_hits(&self, ray: &Ray, e: (f32, u32), o: (f32, u32)) -> Option<(Query, Class)> {
        if e.1 == o.1 {
            if self.dist(ray, e.0 as f64 - o.0 as f64) <= self.tol {
                return None;
            }
            return Some((Query::Distance, Class::Real));
        }
        let (Some((te, be)), Some((to, bo))) = (self.test(ray, e.1), self.test(ray, o.1)) else {
            return Some((Query::PrimId, Class::Real));
        };
        if be < -self.edge || bo < -self.edge {
            return Some((Query::PrimId, Class::Real));
        }
        if self.dist(ray, te - to) <= self.tol {
            return Some((Query::PrimId, Class::EqualT));
        }
        // The engine with the farther hit went past the nearer triangle.
        let (near_b, leaker) = if te < to {
            (be, Class::EdgeLeakObvhs)
        } else {
            (bo, Class::EdgeLeakEmbree)
        };
        let near_t = te.min(to);
        let class = if leaker == Class::EdgeLeakObvhs && near_t < OBVHS_NEAR_T {
            Class::ObvhsNearClip
        } else if self.near_end(ray, near_t) {
            Class::Endpoint
        } else if near_b <= self.edge {
            leaker
        } else {
            Class::Real
        };
        Some((Query::PrimId, class))
    }
}

/// Runs the check over the triangles (camera for primary rays).
pub fn check(
    positions: &[[f32; 3]],
    indices: &[[u32; 3]],
    camera: &Camera,
    opts: &CheckOptions,
    mutation: &Mutation,
) -> Result<Report> {
    if indices.is_empty() {
        bail!("no triangles to check");
    }
    crate::accel::embree::enable_flush_to_zero();
    let tris = Arc::new(TriangleBuffers::new(positions.to_vec(), indices.to_vec())?);
    let t0 = std::time::Instant::now();
    let mut b = embree::SceneBuilder::new(embree::Device::new()?, opts.build)?;
    b.add_triangles(tris.clone())?;
    let scene = b.commit()?;
    let embree_build_s = t0.elapsed().as_secs_f64();
    let (lo, hi) = bounds(tris.positions());
    let diagonal = (hi - lo).length() as f64;

    let mut otris = Vec::with_capacity(indices.len());
    let mut oids = Vec::with_capacity(indices.len());
    for i in 0..indices.len() as u32 {
        if mutation.delete.contains(&i) {
            continue;
        }
        let mut t = tris.triangle(i);
        if mutation.perturb.contains(&i) {
            let n = (t[1] - t[0]).cross(t[2] - t[0]).normalize_or_zero();
            let off = n * (0.02 * diagonal) as f32;
            t = t.map(|v| v + off);
        }
        otris.push(t);
        oids.push(i);
    }
    let obvhs = ObvhsMesh::from_triangles(otris, oids);

    let ctx = Ctx {
        tris: &tris,
        tol: T_EPS * diagonal,
        edge: EDGE_EPS * diagonal,
    };
    let mut kinds = Vec::new();
    let mut all = Vec::new();
    for kind in RayKind::ALL {
        let rs = rays(kind, opts.rays, opts.seed, camera, &tris);
        let per_ray: Vec<RayOutcome> = rs
            .par_iter()
            .map_init(crate::accel::embree::enable_flush_to_zero, |_, ray| {
                let e = scene.intersect(ray).map(|h| (h.t, h.prim_id));
                let o = obvhs.intersect(ray);
                let mut out = Vec::new();
                let mut dt = 0.0;
                let mut push = |query, class| {
                    out.push(Disagreement {
                        kind,
                        query,
                        class,
                        ray: *ray,
                        embree: e,
                        obvhs: o,
                    })
                };
                match (e, o) {
                    (None, None) => {}
                    (Some(eh), None) => push(
                        Query::HitMiss,
                        ctx.one_sided(ray, eh.1, Class::EdgeLeakObvhs),
                    ),
                    (None, Some(oh)) => push(
                        Query::HitMiss,
                        ctx.one_sided(ray, oh.1, Class::EdgeLeakEmbree),
                    ),
                    (Some(eh), Some(oh)) => {
                        if eh.1 == oh.1 {
                            dt = ctx.dist(ray, eh.0 as f64 - oh.0 as f64);
                        }
                        if let Some((q, c)) = ctx.classify_hits(ray, eh, oh) {
                            push(q, c);
                        }
                    }
                }
                let eo = scene.occluded(ray);
                let oo = obvhs.occluded(ray);
                if eo != oo {
                    // The occluding engine's closest hit says what it saw.
                    let class = match (eo, e, o) {
                        (true, Some(eh), _) => ctx.one_sided(ray, eh.1, Class::EdgeLeakObvhs),
                        (false, _, Some(oh)) => ctx.one_sided(ray, oh.1, Class::EdgeLeakEmbree),
                        _ => Class::Real,
                    };
                    push(Query::Occlusion, class);
                }
                (e, o, dt, out)
            })
            .collect();
        let mut st = KindStats {
            rays: rs.len(),
            ..Default::default()
        };
        for (e, o, dt, ds) in per_ray {
            st.embree_hits += e.is_some() as usize;
            st.obvhs_hits += o.is_some() as usize;
            st.max_dt = st.max_dt.max(dt);
            for d in ds {
                match d.query {
                    Query::HitMiss => st.hit_miss += 1,
                    Query::PrimId => st.prim_id += 1,
                    Query::Distance => st.distance += 1,
                    Query::Occlusion => st.occlusion += 1,
                }
                match d.class {
                    Class::EqualT => st.equal_t += 1,
                    Class::EdgeLeakEmbree => st.edge_leak_embree += 1,
                    Class::EdgeLeakObvhs => st.edge_leak_obvhs += 1,
                    Class::Endpoint => st.endpoint += 1,
                    Class::ObvhsNearClip => st.near_clip += 1,
                    Class::Real => st.real += 1,
                }
                all.push(d);
            }
        }
        kinds.push((kind, st));
    }
    Ok(Report {
        triangles: indices.len(),
        diagonal,
        embree_build_s,
        obvhs_build_s: obvhs.build_seconds,
        kinds,
        disagreements: all,
    })
}

/// Triangles and a camera from a scene file (`.toml`: its camera, all meshes in world space,
/// instances expanded) or a bare mesh file (`.ply`, `.ply.gz`, `.obj`: a framing camera).
pub fn load_input(path: &Path) -> Result<CheckInput> {
    let is_scene = path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("toml"));
    if is_scene {
        let scene = crate::scene::Scene::load(path, &Default::default())?;
        let (p, i) = scene.world_triangles();
        Ok((p, i, scene.camera.clone()))
    } else {
        let cx = crate::scene::LoadCtx::new(glam::Mat4::IDENTITY, Path::new("."), &[]);
        let meshes = crate::scene::load_mesh_file(path, &glam::Mat4::IDENTITY, false, &cx)?;
        let mut pos = Vec::new();
        let mut idx = Vec::new();
        for m in &meshes {
            let base = pos.len() as u32;
            pos.extend_from_slice(m.tris.positions());
            idx.extend(m.tris.indices().iter().map(|t| t.map(|i| i + base)));
        }
        let (lo, hi) = bounds(&pos);
        Ok((pos, idx, framing_camera(lo, hi, [512, 512])))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exact_test_inside_outside_and_t() {
        let tri = [Vec3::ZERO, Vec3::X, Vec3::Y];
        let (t, b) = exact_test(tri, Vec3::new(0.25, 0.2, 2.0), -Vec3::Z).unwrap();
        assert!((t - 2.0).abs() < 1e-12 && (b - 0.2).abs() < 1e-7, "{b}");
        let (_, b) = exact_test(tri, Vec3::new(-0.1, 0.25, 2.0), -Vec3::Z).unwrap();
        assert!((b + 0.1).abs() < 1e-7);
        // Scale-free in the sense of a distance: a triangle 10× larger, 10× the distance.
        let big = tri.map(|v| v * 10.0);
        let (_, b) = exact_test(big, Vec3::new(-0.1, 2.5, 2.0), -Vec3::Z).unwrap();
        assert!((b + 0.1).abs() < 1e-6);
        assert!(exact_test(tri, Vec3::new(0.2, 0.2, 1.0), Vec3::X).is_none());
    }
}
