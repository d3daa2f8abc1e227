//! The render loop: tiles over a rayon pool, whole sample passes, deterministic per-pixel
//! per-sample random streams, accumulation into a [`Film`].

use std::io::IsTerminal;
use std::time::Instant;

use anyhow::Result;
use rayon::prelude::*;

use crate::accel::embree::enable_flush_to_zero;
use crate::film::Film;
use crate::integrator;
use crate::sampling::rng::SampleStream;
use crate::scene::Scene;

pub const TILE: u32 = 16;

#[derive(Clone, Debug)]
pub struct RenderSettings {
    pub spp: u32,
    pub seed: u64,
    /// Worker threads; 0 lets rayon choose (one per core).
    pub threads: usize,
    pub progress: bool,
}

pub struct RenderResult {
    pub film: Film,
    pub seconds: f64,
    pub spp: u32,
}

/// Renders the scene. Each pixel's samples are added in sample order within its tile, and
/// tiles are merged in a fixed order, so the result does not depend on the thread count.
pub fn render(scene: &Scene, settings: &RenderSettings) -> Result<RenderResult> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(settings.threads)
        .start_handler(|_| enable_flush_to_zero())
        .build()?;
    enable_flush_to_zero();
    let (w, h) = (scene.camera.width, scene.camera.height);
    let tiles: Vec<(u32, u32, u32, u32)> = (0..h.div_ceil(TILE))
        .flat_map(|ty| (0..w.div_ceil(TILE)).map(move |tx| (tx, ty)))
        .map(|(tx, ty)| {
            let (x0, y0) = (tx * TILE, ty * TILE);
            (x0, y0, (x0 + TILE).min(w), (y0 + TILE).min(h))
        })
        .collect();
    let bar = if settings.progress && std::io::stderr().is_terminal() {
        let b = indicatif::ProgressBar::new(tiles.len() as u64);
        b.set_style(
            indicatif::ProgressStyle::with_template(
                "{spinner} [{elapsed_precise}] {bar:40} {pos}/{len} tiles, ETA {eta}",
            )
            .expect("static template"),
        );
        b
    } else {
        indicatif::ProgressBar::hidden()
    };
    let start = Instant::now();
    let rendered: Vec<Film> = pool.install(|| {
        tiles
            .par_iter()
            .map(|&(x0, y0, x1, y1)| {
                let film = render_tile(scene, settings, x0, y0, x1, y1);
                bar.inc(1);
                film
            })
            .collect()
    });
    let mut film = Film::new(w, h);
    for (tile, &(x0, y0, _, _)) in rendered.iter().zip(&tiles) {
        film.merge_tile(tile, x0, y0);
    }
    bar.finish_and_clear();
    Ok(RenderResult {
        film,
        seconds: start.elapsed().as_secs_f64(),
        spp: settings.spp,
    })
}

fn render_tile(scene: &Scene, s: &RenderSettings, x0: u32, y0: u32, x1: u32, y1: u32) -> Film {
    let mut film = Film::new(x1 - x0, y1 - y0);
    for y in y0..y1 {
        for x in x0..x1 {
            let idx = film.index(x - x0, y - y0);
            for sample in 0..s.spp {
                let mut stream = SampleStream::new(s.seed, x, y, sample);
                let j = if scene.jitter {
                    stream.next_2d()
                } else {
                    glam::Vec2::splat(0.5)
                };
                let ray = scene.camera.generate_ray(x as f32 + j.x, y as f32 + j.y);
                let l = integrator::direct::li(scene, &ray, &mut stream);
                film.add(idx, l);
            }
        }
    }
    film
}
