//! The `luz` command line: parse → load the scene → render → write.

use std::path::{Path, PathBuf};

use anyhow::Result;
use clap::{Parser, Subcommand};

use luz::output::{self, Metadata, RgbImage};
use luz::render::{RenderSettings, render};
use luz::scene::{LoadOptions, Scene};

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
    Render(RenderArgs),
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
        Command::Render(args) => render_cmd(args),
    }
}

fn render_cmd(args: RenderArgs) -> Result<()> {
    let t0 = std::time::Instant::now();
    let opts = LoadOptions {
        overrides: args.overrides.clone(),
        ..Default::default()
    };
    let scene = Scene::load(&args.scene, &opts)?;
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
    let settings = RenderSettings {
        spp: args.spp.or(scene.spp).unwrap_or(64),
        seed: args.seed.or(scene.seed).unwrap_or(0),
        threads: args.threads,
        progress: true,
    };
    let result = render(&scene, &settings)?;
    let out = args
        .output
        .clone()
        .or_else(|| scene.output.clone())
        .unwrap_or_else(|| default_output(&args.scene));
    let img = RgbImage {
        width: scene.camera.width as usize,
        height: scene.camera.height as usize,
        pixels: result.film.image(),
    };
    let mut meta = Metadata::new();
    meta.insert("spp".into(), result.spp.to_string());
    meta.insert("seconds".into(), format!("{:.6}", result.seconds));
    meta.insert("seed".into(), settings.seed.to_string());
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
    eprintln!(
        "luz: {} spp, {:.3} s render, {:.3} Msamples/s, {} non-finite samples -> {}",
        result.spp,
        result.seconds,
        samples / result.seconds.max(1e-9) * 1e-6,
        result.film.nonfinite,
        out.display()
    );
    Ok(())
}

fn default_output(scene: &Path) -> PathBuf {
    let stem = scene.file_stem().unwrap_or_default();
    Path::new("out").join(stem).with_extension("exr")
}
