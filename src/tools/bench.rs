//! `luz bench`: measurements for the closing note of the large-mesh work, printed as tables.
//! Not a timed test: run it by hand on a release build.
//!
//! 1. Per mesh (the dragon, and its 1:4 subdivisions, generated under `out/meshes/` when
//!    missing): parse and Embree build seconds, and bytes per triangle (peak RSS of this
//!    process during the load, reset between meshes through `/proc/self/clear_refs`; our
//!    arrays from [`TriangleBuffers::bytes`]; Embree's bytes from its memory monitor).
//! 2. On the first mesh: Embree and obvhs Mrays/s, intersect and occlusion, coherent (primary
//!    camera rays in scanline order) and incoherent (segments between random surface points),
//!    all cores, and the ratio.
//! 3. Renderer efficiency: a scene rendered with the renderer's own rays/s, over raw Embree
//!    rays/s on the same ray distribution: the scene's jittered camera rays and, from each
//!    hit, a shadow ray to the scene's point light and a cosine-distributed bounce ray (what
//!    the direct integrator traces there: light sample plus BSDF sample).

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Instant;

use anyhow::{Result, bail};
use glam::{Mat4, Vec3};
use rayon::prelude::*;

use crate::accel::embree::{self, BuildOptions};
use crate::accel::obvhs::ObvhsMesh;
use crate::geometry::Ray;
use crate::geometry::TriangleBuffers;
use crate::tools::bvh_check::{self, RayKind};

/// `VmHWM` (peak resident set) of this process, bytes.
pub fn peak_rss() -> Option<u64> {
    proc_status_kb("VmHWM:").map(|k| k * 1024)
}

/// `VmRSS` of this process, bytes.
pub fn rss() -> Option<u64> {
    proc_status_kb("VmRSS:").map(|k| k * 1024)
}

fn proc_status_kb(key: &str) -> Option<u64> {
    let s = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = s.lines().find(|l| l.starts_with(key))?;
    line.split_whitespace().nth(1)?.parse().ok()
}

/// Resets `VmHWM` to the current RSS (Linux ≥ 4.0); false if not possible.
pub fn reset_peak_rss() -> bool {
    std::fs::write("/proc/self/clear_refs", "5").is_ok()
}

/// One row of the build table.
#[derive(Clone, Debug)]
pub struct BuildRow {
    pub name: String,
    pub triangles: usize,
    pub parse_s: f64,
    pub build_s: f64,
    pub ours_bytes: u64,
    pub embree_bytes: u64,
    pub embree_peak_bytes: u64,
    pub peak_rss_delta: u64,
}

/// Loads a PLY and builds an Embree scene over it, measuring.
pub fn build_row(path: &Path, build: BuildOptions) -> Result<BuildRow> {
    let rss0 = rss().unwrap_or(0);
    reset_peak_rss();
    let t = Instant::now();
    let mesh = crate::scene::load_ply(path, &Mat4::IDENTITY, &[])?;
    let parse_s = t.elapsed().as_secs_f64();
    let tris = mesh.tris.clone();
    drop(mesh);
    let device = embree::Device::for_threads(0)?;
    let mut b = embree::SceneBuilder::new(device.clone(), build)?;
    b.add_triangles(tris.clone())?;
    let t = Instant::now();
    let scene = b.commit()?;
    let build_s = t.elapsed().as_secs_f64();
    let row = BuildRow {
        name: path
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default(),
        triangles: tris.indices().len(),
        parse_s,
        build_s,
        ours_bytes: tris.bytes() as u64,
        embree_bytes: device.memory().current(),
        embree_peak_bytes: device.memory().peak(),
        peak_rss_delta: peak_rss().unwrap_or(0).saturating_sub(rss0),
    };
    drop(scene);
    Ok(row)
}

/// Mrays/s of `f` over `rays` on all threads (best of `reps`).
fn mrays(rays: &[Ray], reps: usize, f: impl Fn(&Ray) -> u32 + Sync) -> f64 {
    let mut best = 0.0f64;
    for _ in 0..reps {
        let t = Instant::now();
        let hits: u32 = rays
            .par_chunks(4096)
            .map(|c| {
                embree::enable_flush_to_zero();
                c.iter().map(&f).sum::<u32>()
            })
            .sum();
        std::hint::black_box(hits);
        best = best.max(rays.len() as f64 / t.elapsed().as_secs_f64() * 1e-6);
    }
    best
}

/// Rows of the ray-throughput table: (ray set, query, Embree Mrays/s, obvhs Mrays/s).
pub fn throughput(path: &Path, n: usize) -> Result<Vec<(String, &'static str, f64, f64)>> {
    let mesh = crate::scene::load_ply(path, &Mat4::IDENTITY, &[])?;
    let tris: Arc<TriangleBuffers> = mesh.tris.clone();
    let mut b = embree::SceneBuilder::new(embree::Device::new()?, BuildOptions::default())?;
    b.add_triangles(tris.clone())?;
    let scene = b.commit()?;
    let obvhs = ObvhsMesh::new(tris.positions(), tris.indices());
    let (lo, hi) = scene.bounds();
    let camera = bvh_check::framing_camera(lo, hi, [1024, 1024]);
    let mut rows = Vec::new();
    for (label, kind) in [
        ("coherent (primary)", RayKind::Primary),
        ("incoherent (surface segments)", RayKind::Surface),
    ] {
        let rays = bvh_check::rays(kind, n, 7, &camera, &tris);
        let e = mrays(&rays, 3, |r| scene.intersect(r).is_some() as u32);
        let o = mrays(&rays, 3, |r| obvhs.intersect(r).is_some() as u32);
        rows.push((label.to_string(), "intersect", e, o));
        let e = mrays(&rays, 3, |r| scene.occluded(r) as u32);
        let o = mrays(&rays, 3, |r| obvhs.occluded(r) as u32);
        rows.push((label.to_string(), "occluded", e, o));
    }
    Ok(rows)
}

/// Renderer rays/s and raw Embree rays/s on the same distribution (see the module docs).
pub fn renderer_ratio(scene_path: &Path, spp: u32) -> Result<(f64, f64)> {
    use crate::lights::Light;
    use crate::render::{RenderSettings, render};
    let scene = crate::scene::Scene::load(scene_path, &Default::default())?;
    let Some(light) = scene.lights.iter().find_map(|l| match l {
        Light::Point(p) => Some(p.position),
        _ => None,
    }) else {
        bail!("the ratio scene needs a point light");
    };
    let settings = RenderSettings {
        spp,
        seed: 3,
        integrator: scene.integrator,
        ..Default::default()
    };
    let r = render(&scene, &settings)?;
    let renderer = r.rays as f64 / r.seconds;
    // The same camera rays (jittered as the renderer jitters them), then shadow rays.
    let (w, h) = (scene.camera.width, scene.camera.height);
    let cam: Vec<Ray> = (0..w * h * spp)
        .into_par_iter()
        .map(|i| {
            let (px, s) = (i / spp, i % spp);
            let (x, y) = (px % w, px / w);
            let mut st = crate::sampling::rng::SampleStream::new(3, x, y, s);
            let j = st.next_2d();
            scene.camera.generate_ray(x as f32 + j.x, y as f32 + j.y)
        })
        .collect();
    let t = Instant::now();
    let traced: u64 = cam
        .par_chunks(1024)
        .map(|c| {
            embree::enable_flush_to_zero();
            let mut n = 0u64;
            for ray in c {
                n += 1;
                if let Some(hit) = scene.accel.intersect(ray) {
                    let p = ray.at(hit.t);
                    let ng = hit.ng.normalize_or_zero();
                    let off = ng * 1e-4 * (if ng.dot(light - p) > 0.0 { 1.0 } else { -1.0 });
                    let o = p + off;
                    let shadow = Ray::segment(o, light - o, 1.0 - 1e-4);
                    std::hint::black_box(scene.accel.occluded(&shadow));
                    // Cosine-weighted bounce on the side the ray came from.
                    let side = if ng.dot(ray.d) < 0.0 { ng } else { -ng };
                    let h =
                        crate::sampling::rng::hash(&[n, c.len() as u64, ray.d.x.to_bits() as u64]);
                    let (u1, u2) = (
                        (h >> 40) as f32 / 16_777_216.0,
                        (h & 0xff_ffff) as f32 / 16_777_216.0,
                    );
                    let f = crate::geometry::Frame::from_normal(side);
                    let (r, phi) = (u1.sqrt(), std::f32::consts::TAU * u2);
                    let local = Vec3::new(r * phi.cos(), r * phi.sin(), (1.0 - u1).max(0.0).sqrt());
                    let d = f.s * local.x + f.t * local.y + f.n * local.z;
                    let bounce = Ray::new(p + side * 1e-4, d);
                    std::hint::black_box(scene.accel.intersect(&bounce));
                    n += 2;
                }
            }
            n
        })
        .sum();
    let raw = traced as f64 / t.elapsed().as_secs_f64();
    Ok((renderer, raw))
}

/// The whole benchmark; `meshes` are PLY files (generated first when missing and named like
/// [`gen_mesh::DRAGON_OUTPUTS`](crate::tools::gen_mesh::DRAGON_OUTPUTS)).
pub fn run(
    dragon: &Path,
    meshes: &[PathBuf],
    ratio_scene: Option<&Path>,
    rays: usize,
    build: BuildOptions,
) -> Result<String> {
    let mut out = String::new();
    if meshes.iter().any(|m| !m.exists()) {
        let dir = meshes[0].parent().unwrap_or(Path::new("out/meshes"));
        eprintln!("luz bench: generating meshes into {}", dir.display());
        crate::tools::gen_mesh::generate(dragon, dir, false)?;
    }
    let _ = writeln!(
        out,
        "| mesh | triangles | parse s | build s | ours B/tri | Embree B/tri | Embree peak B/tri | peak RSS B/tri |"
    );
    let _ = writeln!(out, "|---|---|---|---|---|---|---|---|");
    let mut all = vec![dragon.to_path_buf()];
    all.extend(meshes.iter().cloned());
    for m in &all {
        let r = build_row(m, build)?;
        let n = r.triangles as f64;
        let _ = writeln!(
            out,
            "| {} | {} | {:.2} | {:.2} | {:.1} | {:.1} | {:.1} | {:.1} |",
            r.name,
            r.triangles,
            r.parse_s,
            r.build_s,
            r.ours_bytes as f64 / n,
            r.embree_bytes as f64 / n,
            r.embree_peak_bytes as f64 / n,
            r.peak_rss_delta as f64 / n
        );
        eprint!("{}", out.lines().last().unwrap_or_default());
        eprintln!();
    }
    let _ = writeln!(out);
    let _ = writeln!(
        out,
        "| rays ({rays} on {}) | query | Embree Mrays/s | obvhs Mrays/s | Embree/obvhs |",
        dragon.file_name().unwrap_or_default().to_string_lossy()
    );
    let _ = writeln!(out, "|---|---|---|---|---|");
    for (set, q, e, o) in throughput(dragon, rays)? {
        let _ = writeln!(out, "| {set} | {q} | {e:.2} | {o:.2} | {:.2} |", e / o);
    }
    if let Some(scene) = ratio_scene {
        let (renderer, raw) = renderer_ratio(scene, 4)?;
        let _ = writeln!(out);
        let _ = writeln!(
            out,
            "renderer {} : {:.2} Mrays/s; raw Embree on the same rays {:.2} Mrays/s; ratio {:.2}",
            scene.display(),
            renderer * 1e-6,
            raw * 1e-6,
            renderer / raw
        );
    }
    Ok(out)
}
