//! The `luz` command line: parse → load the scene → render → write.

use std::path::{Path, PathBuf};

use anyhow::Result;
use clap::{Parser, Subcommand};

use luz::output::{self, Metadata, RgbImage};
use luz::render::{RenderSettings, render};
use luz::scene::{LoadOptions, Scene};

mod cli_tools;

#[derive(Parser)]
#[command(
    name = "luz",
    version,
    about = "A physically based renderer of light sources"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Render a scene to EXR (with a PNG beside it) or PNG.
    Render(Box<RenderArgs>),
    /// Write a procedural sky with a sun as an equirectangular EXR environment map.
    Sky(SkyArgs),
    /// Compare an EXR against a reference: MSE, RMSE, relMSE, MAPE, max abs error.
    Diff(cli_tools::DiffArgs),
    /// Error against time of render variants over K seeds: CSV, plot and tables.
    Converge(cli_tools::ConvergeArgs),
    /// Render a reference (MIS, a disjoint seed stream; its noise floor in the EXR metadata).
    /// Takes every `render` flag.
    Reference(Box<RenderArgs>),
}

#[derive(clap::Args)]
struct SkyArgs {
    /// Output EXR.
    #[arg(short, long)]
    output: PathBuf,
    /// Width in texels (height is half).
    #[arg(long, default_value_t = 256)]
    width: usize,
    /// Sun elevation in degrees.
    #[arg(long, default_value_t = 35.0)]
    sun_elevation: f32,
    /// Sun azimuth in degrees (0 = −Z, 90 = +X).
    #[arg(long, default_value_t = 60.0)]
    sun_azimuth: f32,
    /// Sun disk radiance.
    #[arg(long, default_value_t = 2000.0)]
    sun_radiance: f32,
}

#[derive(clap::Args)]
struct RenderArgs {
    /// Scene file (TOML).
    scene: PathBuf,
    /// Output file (.exr writes a .png beside it; .png writes only the PNG).
    #[arg(short, long)]
    output: Option<PathBuf>,
    /// Samples per pixel (default: the scene's, else 64).
    #[arg(long)]
    spp: Option<u32>,
    /// Worker threads (default: one per core).
    #[arg(long, default_value_t = 0)]
    threads: usize,
    /// Seed of the random streams (default: the scene's, else 0).
    #[arg(long)]
    seed: Option<u64>,
    /// Integrator: `path` (default) or `direct` (one bounce).
    #[arg(long)]
    integrator: Option<String>,
    /// Strategy: `light` (next-event estimation), `bsdf`, or `mis` (default).
    #[arg(long)]
    strategy: Option<String>,
    /// MIS heuristic: `power` (default) or `balance`.
    #[arg(long)]
    heuristic: Option<String>,
    /// Maximum path length in bounces (default 8; direct uses 1).
    #[arg(long)]
    max_depth: Option<u32>,
    /// Bounces before Russian roulette (default 3).
    #[arg(long)]
    rr_depth: Option<u32>,
    /// Light selection for next-event estimation: `power` (default) or `uniform`.
    #[arg(long)]
    light_selection: Option<String>,
    /// A light's sampling strategy: `NAME=STRATEGY` or `TYPE=STRATEGY` (all lights of a type),
    /// e.g. `sphere=area`, `envmap=uniform` (repeatable).
    #[arg(long = "light-sampling", value_name = "SELECTOR=STRATEGY")]
    light_sampling: Vec<String>,
    /// Render for this many seconds (stopping at the end of a whole pass); `--spp` is then an
    /// upper bound.
    #[arg(long)]
    time: Option<f64>,
    /// Render only the pixel window x0,y0,x1,y1 (exclusive end).
    #[arg(long, value_delimiter = ',', num_args = 4)]
    crop: Option<Vec<u32>>,
    /// Override a scene field: `--set camera.fov=30` (repeatable).
    #[arg(long = "set", value_name = "PATH=VALUE")]
    overrides: Vec<String>,
    /// Log what was built and how long each stage took.
    #[arg(short, long)]
    verbose: bool,
}

fn main() {
    if let Err(e) = run() {
        eprintln!("luz: error: {e:#}");
        std::process::exit(2);
    }
}

fn run() -> Result<()> {
    match Cli::parse().command {
        Command::Render(args) => render_cmd(*args, false),
        Command::Reference(args) => render_cmd(*args, true),
        Command::Diff(a) => cli_tools::diff_cmd(a),
        Command::Converge(a) => cli_tools::converge_cmd(a),
        Command::Sky(a) => {
            let params = luz::sky::SkyParams {
                width: a.width,
                sun_elevation: a.sun_elevation,
                sun_azimuth: a.sun_azimuth,
                sun_radiance: a.sun_radiance,
                ..Default::default()
            };
            let mut meta = Metadata::new();
            meta.insert("generator".into(), format!("luz sky {params:?}"));
            output::write_exr(&a.output, &luz::sky::sky(&params), &meta)
        }
    }
}

fn render_cmd(mut args: RenderArgs, reference: bool) -> Result<()> {
    let t0 = std::time::Instant::now();
    if reference {
        cli_tools::force_mis(&mut args);
    }
    let scene = load_scene(&args)?;
    let load_s = t0.elapsed().as_secs_f64();
    if args.verbose {
        let p = &scene.plan;
        eprintln!(
            "luz: loaded {} in {load_s:.3} s: {} meshes ({} triangles), {} spheres, lights {:?}, images {:?}",
            args.scene.display(),
            p.meshes,
            p.triangles,
            p.spheres,
            p.lights_by_type,
            p.images
        );
    }
    let mut settings = render_settings(&args, &scene);
    if reference {
        settings = luz::tools::reference::reference_settings(settings);
    }
    ctrlc::set_handler(|| {
        if luz::render::INTERRUPTED.swap(true, std::sync::atomic::Ordering::SeqCst) {
            std::process::exit(130);
        }
        eprintln!("\nluz: interrupted: finishing the current pass (Ctrl-C again to quit)");
    })?;
    let result = render(&scene, &settings)?;
    let out = args
        .output
        .clone()
        .or_else(|| scene.output.clone())
        .unwrap_or_else(|| default_output(&args.scene));
    let img = RgbImage {
        width: result.film.width as usize,
        height: result.film.height as usize,
        pixels: result.film.image(),
    };
    let mut meta = Metadata::new();
    meta.insert("spp".into(), result.spp.to_string());
    meta.insert("seconds".into(), format!("{:.6}", result.seconds));
    meta.insert("seed".into(), settings.seed.to_string());
    if reference {
        cli_tools::reference_metadata(&mut meta, &args, &scene, &result.film);
    }
    meta.insert("version".into(), env!("CARGO_PKG_VERSION").into());
    meta.insert("scene".into(), args.scene.display().to_string());
    meta.insert(
        "nonfinite_samples".into(),
        result.film.nonfinite.to_string(),
    );
    let is_png = out
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("png"));
    if is_png {
        output::write_png(&out, &img)?;
    } else {
        output::write_exr(&out, &img, &meta)?;
        output::write_png(&out.with_extension("png"), &img)?;
    }
    if result.film.nonfinite > 0 {
        eprintln!(
            "luz: warning: {} non-finite sample contributions were dropped as zero",
            result.film.nonfinite
        );
    }
    let samples = img.width as f64 * img.height as f64 * result.spp as f64;
    let secs = result.seconds.max(1e-9);
    eprintln!(
        "luz: {} spp ({:.0} samples) in {:.3} s: {:.3} Msamples/s, {:.3} Mrays/s, {} non-finite samples dropped{} -> {}",
        result.spp,
        samples,
        result.seconds,
        samples / secs * 1e-6,
        result.rays as f64 / secs * 1e-6,
        result.film.nonfinite,
        if result.interrupted {
            " (interrupted)"
        } else {
            ""
        },
        out.display()
    );
    Ok(())
}

fn load_scene(args: &RenderArgs) -> Result<Scene> {
    let opts = LoadOptions {
        overrides: cli_overrides(args),
        light_sampling: args.light_sampling.clone(),
        ..Default::default()
    };
    Scene::load(&args.scene, &opts)
}

fn render_settings(args: &RenderArgs, scene: &Scene) -> RenderSettings {
    RenderSettings {
        spp: args
            .spp
            .or(scene.spp)
            .unwrap_or(if args.time.is_some() { u32::MAX } else { 64 }),
        seed: args.seed.or(scene.seed).unwrap_or(0),
        threads: args.threads,
        progress: true,
        integrator: scene.integrator,
        crop: args.crop.as_ref().map(|c| [c[0], c[1], c[2], c[3]]),
        time_limit: args.time,
        ..Default::default()
    }
}

/// The render flags that mirror `[render]` fields become overrides of the scene, so the
/// resolved scene is the one source of truth (and what a scene hash would cover).
fn cli_overrides(args: &RenderArgs) -> Vec<String> {
    let mut out = Vec::new();
    let strings = [
        ("integrator", &args.integrator),
        ("strategy", &args.strategy),
        ("heuristic", &args.heuristic),
        ("light_selection", &args.light_selection),
    ];
    for (key, value) in strings {
        if let Some(v) = value {
            out.push(format!("render.{key}={}", toml::Value::String(v.clone())));
        }
    }
    if let Some(d) = args.max_depth {
        out.push(format!("render.max_depth={d}"));
    }
    if let Some(d) = args.rr_depth {
        out.push(format!("render.rr_depth={d}"));
    }
    out.extend(args.overrides.iter().cloned());
    out
}

fn default_output(scene: &Path) -> PathBuf {
    let stem = scene.file_stem().unwrap_or_default();
    Path::new("out").join(stem).with_extension("exr")
}
