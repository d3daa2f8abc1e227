//! `luz bench --replay SCENE`: the renderer's cost against raw Embree's on the renderer's own
//! rays. One batch of samples is rendered with every Embree query recorded ([`record`]); then,
//! interleaved A B A B, the renderer renders that same batch again (same seed and sample
//! indices, so the same rays) and a bare loop replays the recorded rays through the same
//! `intersect` / `occluded` calls. Each side repeats until it has spent ≥ 2 s of CPU time per
//! repetition; the figure is rays per CPU second, and the ratio renderer ÷ raw is the share of
//! the renderer's time that Embree's traversal would take alone.
//!
//! CPU time is the process's (`getrusage`), on one render thread: the main thread only waits.

use std::fmt::Write as _;
use std::path::Path;

use anyhow::Result;

use crate::accel::record::{self, RecordedRay};
use crate::render::{RenderSettings, render};
use crate::scene::{LoadOptions, Scene};

pub use crate::sys::process_cpu_seconds;

/// Seconds of CPU each side spends per repetition, at least.
pub const MIN_SIDE_SECONDS: f64 = 2.0;

fn settings(scene: &Scene, spp: u32) -> RenderSettings {
    RenderSettings {
        spp,
        seed: 7,
        threads: 1,
        pass_spp: spp,
        integrator: scene.integrator,
        ..Default::default()
    }
}

/// Rays per CPU second of `f`, called until it has used `MIN_SIDE_SECONDS`.
fn rate(rays_per_call: u64, mut f: impl FnMut()) -> f64 {
    let (c0, mut calls) = (process_cpu_seconds(), 0u64);
    loop {
        f();
        calls += 1;
        let used = process_cpu_seconds() - c0;
        if used >= MIN_SIDE_SECONDS {
            return (rays_per_call * calls) as f64 / used;
        }
    }
}

fn replay(scene: &Scene, rays: &[RecordedRay]) -> u32 {
    let mut hits = 0u32;
    for r in rays {
        hits += if r.occluded {
            scene.accel.occluded(&r.ray) as u32
        } else {
            scene.accel.intersect(&r.ray).is_some() as u32
        };
    }
    hits
}

/// The replay table for one scene, `reps` interleaved repetitions.
pub fn run(path: &Path, reps: usize) -> Result<String> {
    let scene = Scene::load(
        path,
        &LoadOptions {
            threads: 1,
            ..Default::default()
        },
    )?;
    crate::accel::embree::enable_flush_to_zero();
    // Batch size: about 0.3 s of rendering, so the recording stays small.
    let t = process_cpu_seconds();
    render(&scene, &settings(&scene, 1))?;
    let one = (process_cpu_seconds() - t).max(1e-3);
    let spp = ((0.3 / one) as u32).clamp(1, 64);
    record::start();
    let recorded = render(&scene, &settings(&scene, spp));
    let rays = record::stop();
    let recorded = recorded?;
    let n = rays.len() as u64;
    let (mut ours, mut raw) = (Vec::new(), Vec::new());
    for _ in 0..reps {
        ours.push(rate(n, || {
            std::hint::black_box(render(&scene, &settings(&scene, spp)).ok());
        }));
        raw.push(rate(n, || {
            std::hint::black_box(replay(&scene, &rays));
        }));
    }
    let ratios: Vec<f64> = ours.iter().zip(&raw).map(|(a, b)| a / b).collect();
    let samples = scene.camera.width as f64 * scene.camera.height as f64 * spp as f64;
    let shadow = rays.iter().filter(|r| r.occluded).count();
    let mut out = String::new();
    let _ = writeln!(
        out,
        "{}: {spp} spp batch, {n} rays ({:.3} rays/sample: {:.3} closest-hit, {:.3} shadow; the \
         renderer counted {}), {reps} repetitions, 1 thread, ≥ {MIN_SIDE_SECONDS} s CPU per side",
        path.display(),
        n as f64 / samples,
        (n as usize - shadow) as f64 / samples,
        shadow as f64 / samples,
        recorded.rays,
    );
    let _ = writeln!(
        out,
        "| side | Mrays per CPU s |\n|---|---|\n| renderer | {} |\n| raw Embree replay | {} |\n| renderer ÷ raw | {} |",
        stats(&ours, 1e-6),
        stats(&raw, 1e-6),
        stats(&ratios, 1.0)
    );
    Ok(out)
}

/// `median [min, max]` of `v` scaled by `k`.
fn stats(v: &[f64], k: f64) -> String {
    let mut s: Vec<f64> = v.iter().map(|x| x * k).collect();
    s.sort_by(|a, b| a.total_cmp(b));
    let med = if !s.len().is_multiple_of(2) {
        s[s.len() / 2]
    } else {
        0.5 * (s[s.len() / 2 - 1] + s[s.len() / 2])
    };
    format!("{med:.3} [{:.3}, {:.3}]", s[0], s[s.len() - 1])
}
