//! The render loop: tiles over a rayon pool, whole sample passes, deterministic per-pixel
//! per-sample random streams, accumulation into a [`Film`].
//!
//! Each tile keeps its own film across passes and adds its pixels' samples in sample order, so
//! a pixel's sums depend only on the seed and the sample indices: not on the thread count, the
//! tile order, the pass size or a crop.

use std::io::IsTerminal;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Instant;

use anyhow::{Result, bail};
use glam::Vec2;
use rayon::prelude::*;

use crate::film::Film;
use crate::geometry::{Ray, Rgb};
use crate::integrator::aov::AovSample;
use crate::integrator::batched;
use crate::integrator::path::{self, PathStats};
use crate::sampling::Sampler;
use crate::scene::packet::{self, LaneMask};
use crate::scene::{Scene, prepare_tracing_thread};
use crate::settings::{Core, PathSettings};

pub mod target;

pub const TILE: u32 = 16;

/// Stops a render at the end of the current pass: set by the first SIGINT or SIGTERM (the
/// CLI's signal handler holds a clone), or by any caller. Clones share one flag, so every
/// render made from cloned settings (converge, target segments, parts) sees it.
#[derive(Clone, Debug, Default)]
pub struct Cancel(Arc<AtomicBool>);

impl Cancel {
    /// Asks every render holding this token to stop; returns whether it was already asked
    /// (atomic, and async-signal-safe: no allocation or lock).
    pub fn cancel(&self) -> bool {
        self.0.swap(true, Ordering::SeqCst)
    }

    pub fn is_cancelled(&self) -> bool {
        self.0.load(Ordering::Relaxed)
    }
}

/// The render pool of `threads` workers (0: one per core), built on first use and shared by
/// every later render of the process with that count (`converge` runs many).
fn render_pool(threads: usize) -> Result<Arc<rayon::ThreadPool>> {
    static POOLS: Mutex<Vec<(usize, Arc<rayon::ThreadPool>)>> = Mutex::new(Vec::new());
    let mut pools = POOLS.lock().unwrap_or_else(|e| e.into_inner());
    if let Some((_, p)) = pools.iter().find(|(n, _)| *n == threads) {
        return Ok(p.clone());
    }
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .start_handler(|_| prepare_tracing_thread())
        .build()?;
    let pool = Arc::new(pool);
    pools.push((threads, pool.clone()));
    Ok(pool)
}

#[derive(Clone, Debug)]
pub struct RenderSettings {
    /// Samples per pixel to render (the upper bound when `time_limit` is set).
    pub spp: u32,
    /// Index of the first sample: a render of samples [a, b) plus one of [b, c) sums to one of
    /// [a, c).
    pub sample_start: u32,
    pub seed: u64,
    /// Worker threads; 0 lets rayon choose (one per core).
    pub threads: usize,
    pub progress: bool,
    pub integrator: PathSettings,
    /// Pixel window `[x0, y0, x1, y1)`; the film covers only it.
    pub crop: Option<[u32; 4]>,
    /// Stop after the first whole pass that ends past this many seconds.
    pub time_limit: Option<f64>,
    /// Samples per pixel in one pass (time, Ctrl-C and checkpoints act between passes); 0
    /// chooses it by [`next_pass_spp`]'s rule.
    pub pass_spp: u32,
    /// Stops the render after the current pass when set.
    pub cancel: Cancel,
    /// The render core (`--core`); scenes with AOV layers always render with `scalar`.
    pub core: Core,
}

impl Default for RenderSettings {
    fn default() -> Self {
        RenderSettings {
            spp: 16,
            sample_start: 0,
            seed: 0,
            threads: 0,
            progress: false,
            integrator: PathSettings::default(),
            crop: None,
            time_limit: None,
            pass_spp: 0,
            cancel: Cancel::default(),
            core: Core::default(),
        }
    }
}

pub struct RenderResult {
    /// Covers the crop window (or the whole image), with pixel (0, 0) at the window's corner.
    pub film: Film,
    pub seconds: f64,
    /// Samples per pixel actually rendered (whole passes).
    pub spp: u32,
    pub rays: u64,
    pub interrupted: bool,
}

struct Tile {
    x0: u32,
    y0: u32,
    film: Film,
}

/// What a pass callback sees: samples done so far and the image accumulated up to now.
pub struct Progress<'a> {
    /// Samples per pixel rendered so far in this call (whole passes).
    pub spp_done: u32,
    pub seconds: f64,
    pub rays: u64,
    tiles: &'a [Tile],
    origin: (u32, u32),
    size: (u32, u32),
}

impl Progress<'_> {
    /// The film accumulated so far (crop-sized), assembled from the tiles.
    pub fn film(&self) -> Film {
        assemble(self.tiles, self.origin, self.size)
    }
}

/// What the callback asks of the render loop after each pass.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Control {
    Continue,
    Stop,
}

fn assemble(tiles: &[Tile], (cx0, cy0): (u32, u32), (w, h): (u32, u32)) -> Film {
    let per_sample_aovs = tiles.iter().any(|t| t.film.aov.is_some());
    let mut film = Film::with_aovs(w, h, per_sample_aovs);
    for t in tiles {
        film.merge_tile(&t.film, t.x0 - cx0, t.y0 - cy0);
    }
    film
}

pub fn render(scene: &Scene, settings: &RenderSettings) -> Result<RenderResult> {
    render_with(scene, settings, None, &mut |_| Control::Continue)
}

/// Renders, calling `on_pass` after every pass (for checkpoints and convergence curves).
/// `initial`, when given, is a film of the crop's size whose accumulation continues (resume):
/// set `sample_start` past the samples it already holds.
pub fn render_with(
    scene: &Scene,
    settings: &RenderSettings,
    initial: Option<&Film>,
    on_pass: &mut dyn FnMut(&Progress) -> Control,
) -> Result<RenderResult> {
    let (w, h) = (scene.camera.width, scene.camera.height);
    let [cx0, cy0, cx1, cy1] = settings.crop.unwrap_or([0, 0, w, h]);
    if cx0 >= cx1 || cy0 >= cy1 || cx1 > w || cy1 > h {
        bail!(
            "--crop window {:?} is empty or outside the {w}×{h} image",
            [cx0, cy0, cx1, cy1]
        );
    }
    // Tiles sit on a grid fixed to the whole image, cut by the window: so the batched core's
    // blocks (which divide the tile size) are cut only by the window's edges.
    let mut tiles: Vec<Tile> = Vec::new();
    for gy in (cy0 / TILE * TILE..cy1).step_by(TILE as usize) {
        for gx in (cx0 / TILE * TILE..cx1).step_by(TILE as usize) {
            let (tx, ty) = (gx.max(cx0), gy.max(cy0));
            let (x1, y1) = ((gx + TILE).min(cx1), (gy + TILE).min(cy1));
            tiles.push(Tile {
                x0: tx,
                y0: ty,
                film: Film::with_aovs(x1 - tx, y1 - ty, scene.aovs.per_sample()),
            });
        }
    }
    let size = (cx1 - cx0, cy1 - cy0);
    // Results do not depend on the worker count (workers beyond the tile count idle).
    let pool = render_pool(settings.threads)?;
    prepare_tracing_thread();
    if let Some(init) = initial {
        if (init.width, init.height) != size {
            bail!(
                "the film to resume is {}×{}, the render window {}×{}",
                init.width,
                init.height,
                size.0,
                size.1
            );
        }
        for t in &mut tiles {
            t.film.copy_from(init, t.x0 - cx0, t.y0 - cy0);
        }
    }
    let bar = progress_bar(settings, settings.spp as u64 * tiles.len() as u64);
    let rays = AtomicU64::new(0);
    let start = Instant::now();
    let mut done = 0u32;
    let mut interrupted = false;
    let mut n = settings.pass_spp.max(1);
    while done < settings.spp {
        n = n.min(settings.spp - done);
        let first = settings.sample_start + done;
        let pass_start = Instant::now();
        pool.install(|| {
            tiles.par_iter_mut().for_each(|tile| {
                let r = if batched_core(scene, settings) {
                    render_tile_batched(scene, settings, tile, first, n)
                } else {
                    render_tile(scene, settings, tile, first, n)
                };
                rays.fetch_add(r, Ordering::Relaxed);
                bar.inc(n as u64);
            })
        });
        done += n;
        let left = settings
            .time_limit
            .map(|t| t - start.elapsed().as_secs_f64());
        n = next_pass_spp(
            settings.pass_spp,
            n,
            pass_start.elapsed().as_secs_f64(),
            left,
        );
        if settings.cancel.is_cancelled() {
            interrupted = true;
            break;
        }
        let progress = Progress {
            spp_done: done,
            seconds: start.elapsed().as_secs_f64(),
            rays: rays.load(Ordering::Relaxed),
            tiles: &tiles,
            origin: (cx0, cy0),
            size,
        };
        if on_pass(&progress) == Control::Stop {
            break;
        }
        if settings
            .time_limit
            .is_some_and(|t| start.elapsed().as_secs_f64() >= t)
        {
            break;
        }
    }
    bar.finish_and_clear();
    let seconds = start.elapsed().as_secs_f64();
    let film = assemble(&tiles, (cx0, cy0), size);
    Ok(RenderResult {
        film,
        seconds,
        spp: done,
        rays: rays.into_inner(),
        interrupted,
    })
}

/// Seconds an adaptive pass aims at.
pub const PASS_SECONDS: f64 = 0.25;

/// Samples per pixel of the next pass, after a pass of `n` took `secs` (`time_left`: seconds
/// before `--time`). A fixed `pass_spp` > 0 is kept. Otherwise (the one rule for `--time`,
/// Ctrl-C and checkpoints, which all act between passes): the first pass is 1 spp; each next
/// one is as many spp as the measured rate fits in [`PASS_SECONDS`], at most twice the last
/// (a noisy first measurement cannot overshoot) and at most what fits in the time left, and at
/// least 1. Passes then end every ≤ 2 × 0.25 s (unless one spp takes longer), while a render
/// of many spp has few barriers: each barrier costs at most the last tile's time, a small
/// fraction of a 0.25 s pass. The pass size never changes a pixel (see the module docs).
pub fn next_pass_spp(pass_spp: u32, n: u32, secs: f64, time_left: Option<f64>) -> u32 {
    if pass_spp > 0 {
        return pass_spp;
    }
    let per_spp = secs / n as f64;
    if per_spp <= 0.0 || !per_spp.is_finite() {
        return n.max(1).saturating_mul(2);
    }
    let budget = time_left.map_or(PASS_SECONDS, |t| t.min(PASS_SECONDS));
    let fit = (budget / per_spp).floor().min(u32::MAX as f64) as u32;
    // The cap is ≥ 2, so the clamp's bounds are ordered.
    fit.clamp(1, n.max(1).saturating_mul(2))
}

fn progress_bar(settings: &RenderSettings, len: u64) -> indicatif::ProgressBar {
    if !(settings.progress && std::io::stderr().is_terminal()) {
        return indicatif::ProgressBar::hidden();
    }
    let b = indicatif::ProgressBar::new(len);
    b.set_style(
        indicatif::ProgressStyle::with_template(
            "{spinner} [{elapsed_precise}] {bar:40} {percent}% ETA {eta}",
        )
        .expect("static template"),
    );
    b
}

/// The core that renders `scene` when `core` is asked for: `batched` falls back to `scalar`
/// in scenes that record AOV layers (the AOV sink is scalar-only).
pub fn effective_core(core: Core, scene: &Scene) -> Core {
    match core {
        Core::Batched if scene.aovs.per_sample() => Core::Scalar,
        c => c,
    }
}

fn batched_core(scene: &Scene, s: &RenderSettings) -> bool {
    effective_core(s.core, scene) == Core::Batched
}

/// The camera ray of `sample` at pixel (`x`, `y`), the stream the rest of its path draws from,
/// and the sample's filter weight.
#[inline]
fn camera_sample(
    scene: &Scene,
    s: &RenderSettings,
    (x, y): (u32, u32),
    sample: u32,
) -> (Ray, Sampler, f32) {
    let mut stream = Sampler::new(s.integrator.sampler, s.seed, x, y, sample);
    let j = if scene.jitter {
        stream.next_2d()
    } else {
        Vec2::splat(0.5)
    };
    let lens = if scene.camera.has_lens() {
        stream.lens_2d()
    } else {
        Vec2::splat(0.5)
    };
    // The box filter's sample is the jittered point itself; other filters move it by an
    // offset drawn ∝ |f| and weight the sample (its sign is f's).
    let (p, weight) = match &scene.filter {
        None => (Vec2::new(x as f32, y as f32) + j, 1.0),
        Some(f) => {
            let (o, w) = f.sample(x, y, j);
            (Vec2::new(x as f32 + 0.5, y as f32 + 0.5) + o, w)
        }
    };
    (scene.camera.sample_ray(p.x, p.y, lens), stream, weight)
}

/// Renders samples `[first, first + n)` of every pixel of the tile; returns rays traced.
fn render_tile(scene: &Scene, s: &RenderSettings, tile: &mut Tile, first: u32, n: u32) -> u64 {
    let mut stats = PathStats::default();
    let record_aovs = tile.film.aov.is_some();
    for ty in 0..tile.film.height {
        for tx in 0..tile.film.width {
            let (x, y) = (tile.x0 + tx, tile.y0 + ty);
            let idx = tile.film.index(tx, ty);
            for sample in first..first + n {
                let (ray, mut stream, weight) = camera_sample(scene, s, (x, y), sample);
                if record_aovs {
                    let mut a = AovSample::default();
                    let l =
                        path::li_aov(scene, ray, &s.integrator, &mut stream, &mut stats, &mut a);
                    tile.film.add(idx, l * weight);
                    tile.film.add_aov(idx, &a);
                } else {
                    let l = path::li(scene, ray, &s.integrator, &mut stream, &mut stats);
                    tile.film.add(idx, l * weight);
                }
            }
        }
    }
    stats.rays
}

/// Pixels of a batched-core packet: a block of `BLOCK.0 × BLOCK.1` pixels, lane k at
/// (k mod 4, k div 4) from the block's corner. Blocks sit on a grid fixed to the whole image,
/// and divide [`TILE`], so tiles cut them only at a crop's edges.
const BLOCK: (u32, u32) = (4, 2);
const _: () = assert!(TILE.is_multiple_of(BLOCK.0) && TILE.is_multiple_of(BLOCK.1));

/// [`render_tile`] in the batched core. Each packet is one 4×2 block of the image-wide grid at
/// one sample index, whatever the tile, crop or pass: a block that a tile cuts is traced
/// whole, and the tile keeps its own pixels. Pixels outside the image are empty lanes; so are
/// pixels outside a crop under a non-box filter (whose windows exist only inside the region,
/// and whose edge pixels a crop already changes).
fn render_tile_batched(
    scene: &Scene,
    s: &RenderSettings,
    tile: &mut Tile,
    first: u32,
    n: u32,
) -> u64 {
    let mut stats = PathStats::default();
    let (w, h) = (scene.camera.width, scene.camera.height);
    let region = s.crop.unwrap_or([0, 0, w, h]);
    let (x1, y1) = (tile.x0 + tile.film.width, tile.y0 + tile.film.height);
    let bx0 = tile.x0 / BLOCK.0 * BLOCK.0;
    let by0 = tile.y0 / BLOCK.1 * BLOCK.1;
    for sample in first..first + n {
        for by in (by0..y1).step_by(BLOCK.1 as usize) {
            for bx in (bx0..x1).step_by(BLOCK.0 as usize) {
                let pixel = |k: usize| (bx + k as u32 % BLOCK.0, by + k as u32 / BLOCK.0);
                let traced = |(x, y): (u32, u32)| {
                    let inside = |r: [u32; 4]| x >= r[0] && x < r[2] && y >= r[1] && y < r[3];
                    inside([0, 0, w, h]) && (scene.filter.is_none() || inside(region))
                };
                let live: LaneMask = (0..packet::WIDTH)
                    .filter(|&k| traced(pixel(k)))
                    .fold(0, |m, k| m | 1 << k);
                let l = trace_block(scene, s, live, sample, pixel, &mut stats);
                for (k, &(l, weight)) in l.iter().enumerate() {
                    let (x, y) = pixel(k);
                    if (live >> k) & 1 == 1 && x >= tile.x0 && x < x1 && y >= tile.y0 && y < y1 {
                        let idx = tile.film.index(x - tile.x0, y - tile.y0);
                        tile.film.add(idx, l * weight);
                    }
                }
            }
        }
    }
    stats.rays
}

/// One packet: the `live` lanes' paths of `sample` at their pixels; each lane's radiance and
/// filter weight.
fn trace_block(
    scene: &Scene,
    s: &RenderSettings,
    live: LaneMask,
    sample: u32,
    pixel: impl Fn(usize) -> (u32, u32),
    stats: &mut PathStats,
) -> [(Rgb, f32); packet::WIDTH] {
    let mut weights = [0.0; packet::WIDTH];
    let mut rays = [Ray::new(glam::Vec3::ZERO, glam::Vec3::Z); packet::WIDTH];
    let mut streams: [Sampler; packet::WIDTH] = std::array::from_fn(|k| {
        if (live >> k) & 1 == 0 {
            return Sampler::new(s.integrator.sampler, s.seed, 0, 0, sample);
        }
        let (ray, stream, weight) = camera_sample(scene, s, pixel(k), sample);
        (rays[k], weights[k]) = (ray, weight);
        stream
    });
    let l = batched::li8(scene, &rays, live, &s.integrator, &mut streams, stats);
    std::array::from_fn(|k| (l[k], weights[k]))
}
