//! CLI glue of `luz diff`, `luz converge` and `luz reference`; the logic is in `luz::tools`.

use std::path::PathBuf;

use anyhow::{Result, bail};
use clap::Parser;

use luz::film::Film;
use luz::output::{self, Metadata};
use luz::scene::Scene;
use luz::settings::Strategy;
use luz::tools::converge::{self, Budget, Options, Variant};
use luz::tools::diff::{self, DEFAULT_EPSILON};
use luz::tools::plot::{self, PlotInfo};
use luz::tools::reference::{noise_floor, reference_seed};

use super::{Cli, Command, RenderArgs, load_scene, render_settings};

#[derive(clap::Args)]
pub struct DiffArgs {
    /// The image to judge (EXR).
    pub test: PathBuf,
    /// The reference (EXR).
    pub reference: PathBuf,
    /// ε of relMSE = mean (a−b)²/(b²+ε) and MAPE = mean |a−b|/(|b|+ε).
    #[arg(long, default_value_t = DEFAULT_EPSILON)]
    pub epsilon: f64,
    /// Write a false-colour per-pixel relMSE image (log scale) to this PNG.
    #[arg(long)]
    pub heatmap: Option<PathBuf>,
    /// Exit with code 1 when relMSE exceeds this.
    #[arg(long)]
    pub max_relmse: Option<f64>,
    /// Measure only the pixel window x0,y0,x1,y1 (exclusive end) of both images.
    #[arg(long, value_name = "X0,Y0,X1,Y1", value_parser = parse_window::<usize>)]
    pub window: Option<[usize; 4]>,
}

/// `x0,y0,x1,y1` (the form of `render --crop` and `diff --window`).
pub fn parse_window<T: std::str::FromStr>(s: &str) -> Result<[T; 4], String> {
    let parts: Vec<&str> = s.split(',').map(str::trim).collect();
    let bad = || format!("`{s}`: expected four whole numbers x0,y0,x1,y1");
    if parts.len() != 4 {
        return Err(bad());
    }
    let v: Vec<T> = parts
        .iter()
        .map(|p| p.parse::<T>().map_err(|_| bad()))
        .collect::<Result<_, _>>()?;
    let mut it = v.into_iter();
    let mut next = || it.next().ok_or_else(bad);
    Ok([next()?, next()?, next()?, next()?])
}

/// A sample count: at least 1 (0 would write a black image).
pub fn parse_spp(s: &str) -> Result<u32, String> {
    match s.parse::<u32>() {
        Ok(0) => Err("the sample count must be at least 1".into()),
        Ok(n) => Ok(n),
        Err(e) => Err(format!("`{s}`: {e}")),
    }
}

/// Seconds: finite and ≥ 0 (`nan` or `inf` would be ignored silently).
pub fn parse_seconds(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(t) if t.is_finite() && t >= 0.0 => Ok(t),
        Ok(t) => Err(format!("{t} is not a number of seconds (finite, ≥ 0)")),
        Err(e) => Err(format!("`{s}`: {e}")),
    }
}

/// Largest `--threads`: more workers than this only add start-up and scheduling cost.
pub const MAX_THREADS: usize = 1024;

/// A thread count: 0 (one per core) to [`MAX_THREADS`].
pub fn parse_threads(s: &str) -> Result<usize, String> {
    match s.parse::<usize>() {
        Ok(n) if n <= MAX_THREADS => Ok(n),
        Ok(n) => Err(format!(
            "{n} threads: at most {MAX_THREADS} (0: one per core)"
        )),
        Err(e) => Err(format!("`{s}`: {e}")),
    }
}

pub fn diff_cmd(a: DiffArgs) -> Result<()> {
    if !(a.epsilon.is_finite() && a.epsilon >= 0.0) {
        bail!("--epsilon must be finite and ≥ 0, got {}", a.epsilon);
    }
    let (test, _) = output::read_exr(&a.test)?;
    let (reference, _) = output::read_exr(&a.reference)?;
    let m = diff::metrics_window(&test, &reference, a.epsilon, a.window)?;
    println!("mse {:.6e}", m.mse);
    println!("rmse {:.6e}", m.rmse);
    println!("relmse {:.6e} (epsilon {})", m.relmse, m.epsilon);
    println!("mape {:.6e} (epsilon {})", m.mape, m.epsilon);
    println!("max_abs {:.6e}", m.max_abs);
    println!(
        "nonfinite_pixels {} of {}",
        m.nonfinite_pixels,
        m.nonfinite_pixels + m.values / 3
    );
    if let Some(path) = &a.heatmap {
        let (rgb, top) = diff::heatmap(&test, &reference, a.epsilon)?;
        let img = image::RgbImage::from_raw(test.width as u32, test.height as u32, rgb)
            .ok_or_else(|| anyhow::anyhow!("heatmap buffer"))?;
        img.save_with_format(path, image::ImageFormat::Png)?;
        eprintln!(
            "luz: heatmap {}: per-pixel relMSE, log scale, white at {top:.3e} (99th percentile), black 4 decades below; cyan non-finite",
            path.display()
        );
    }
    if let Some(max) = a.max_relmse
        && (m.relmse.is_nan() || m.relmse > max)
    {
        eprintln!("luz: relMSE {:.6e} exceeds --max-relmse {max}", m.relmse);
        std::process::exit(1);
    }
    Ok(())
}

#[derive(clap::Args)]
pub struct ConvergeArgs {
    /// Scene file (TOML).
    pub scene: PathBuf,
    /// The reference EXR (made by `luz reference`).
    #[arg(long)]
    pub reference: PathBuf,
    /// NAME='RENDER FLAGS': a variant to measure, e.g. `area='--light-sampling sphere=area'`
    /// (repeatable; any `luz render` flag).
    #[arg(long = "variant", required = true, value_name = "NAME=FLAGS")]
    pub variants: Vec<String>,
    /// Budget of each run in seconds of render time.
    #[arg(long, conflicts_with = "spp", required_unless_present = "spp", value_parser = parse_seconds)]
    pub time: Option<f64>,
    /// Budget of each run in samples per pixel (checkpoints by spp).
    #[arg(long, value_parser = parse_spp)]
    pub spp: Option<u32>,
    /// Independent seeds per variant.
    #[arg(long, default_value_t = 4)]
    pub seeds: u32,
    /// Output folder (convergence.csv, convergence.png, convergence.svg, summary.txt).
    #[arg(long, default_value = "out/converge")]
    pub out: PathBuf,
    /// Report the time each variant needs to reach this relMSE: from the error curves, and
    /// by renders stopped with `--target-relmse` (their time, stop spp and true error).
    #[arg(long)]
    pub target_relmse: Option<f64>,
    /// Ceiling of the `--target-relmse` runs, in spp.
    #[arg(long, default_value_t = 16384)]
    pub target_max_spp: u32,
    /// ε of relMSE and MAPE.
    #[arg(long, default_value_t = DEFAULT_EPSILON)]
    pub epsilon: f64,
    /// Ratio between successive checkpoints.
    #[arg(long, default_value_t = std::f64::consts::SQRT_2)]
    pub ratio: f64,
    /// Worker threads of every render unless a variant sets --threads (0: one per core).
    #[arg(long, default_value_t = 0, value_parser = parse_threads)]
    pub threads: usize,
    /// Plot title (default: the scene file).
    #[arg(long)]
    pub title: Option<String>,
}

/// Parses a variant's flags exactly as `luz render SCENE FLAGS` would.
fn variant_args(scene: &std::path::Path, name: &str, flags: &[String]) -> Result<RenderArgs> {
    let mut argv: Vec<std::ffi::OsString> = vec!["luz".into(), "render".into(), scene.into()];
    argv.extend(flags.iter().map(Into::into));
    let cli = Cli::try_parse_from(argv)
        .map_err(|e| anyhow::anyhow!("variant {name}: {}", e.render().to_string().trim()))?;
    let Command::Render(args) = cli.command else {
        unreachable!("parsed as render");
    };
    if args.time.is_some() || args.output.is_some() {
        bail!("variant {name}: --time and --output belong to converge, not to a variant");
    }
    Ok(*args)
}

pub fn converge_cmd(a: ConvergeArgs) -> Result<()> {
    if a.seeds == 0 {
        bail!("--seeds must be at least 1");
    }
    if !(a.ratio.is_finite() && a.ratio > 1.0) {
        bail!("--ratio must be a finite number > 1, got {}", a.ratio);
    }
    if !(a.epsilon.is_finite() && a.epsilon >= 0.0) {
        bail!("--epsilon must be finite and ≥ 0, got {}", a.epsilon);
    }
    let (reference, meta) = output::read_exr(&a.reference)?;
    let floor = meta
        .get("noise_floor_relmse")
        .and_then(|v| v.parse::<f64>().ok())
        .filter(|_| {
            meta.get("noise_floor_epsilon")
                .and_then(|e| e.parse::<f64>().ok())
                == Some(a.epsilon)
        });
    if !meta.contains_key("reference") {
        eprintln!(
            "luz: warning: {} was not made by `luz reference`: its own noise (and any seed it shares with the runs) is not accounted for",
            a.reference.display()
        );
    } else if let Some(f) = floor {
        eprintln!(
            "luz: reference noise floor: relMSE ≈ {f:.3e} (ε = {})",
            a.epsilon
        );
    }
    let budget = match (a.time, a.spp) {
        (Some(t), _) => Budget::Seconds(t),
        (None, Some(n)) => Budget::Spp(n),
        (None, None) => bail!("give --time or --spp"),
    };
    let mut variants = Vec::new();
    for spec in &a.variants {
        let (name, flags) = converge::parse_variant_spec(spec)?;
        if variants.iter().any(|v: &Variant| v.name == name) {
            bail!("variant {name} given twice");
        }
        let args = variant_args(&a.scene, &name, &flags)?;
        let scene = load_scene(&args)?;
        let mut settings = render_settings(&args, &scene);
        if args.spp.is_none() {
            settings.spp = u32::MAX;
        }
        if args.threads == 0 {
            settings.threads = a.threads;
        }
        variants.push(Variant {
            name,
            scene,
            settings,
        });
    }
    let opts = Options {
        budget,
        seeds: a.seeds,
        epsilon: a.epsilon,
        ratio: a.ratio,
        target_relmse: a.target_relmse,
    };
    let mut current = (String::new(), u64::MAX);
    let rows = converge::run(&variants, &reference, &opts, &mut |c| {
        if (c.strategy.as_str(), c.seed) != (current.0.as_str(), current.1) {
            current = (c.strategy.clone(), c.seed);
            eprintln!("luz: converge: {} seed {}", c.strategy, c.seed);
        }
    })?;
    let csv = a.out.join("convergence.csv");
    converge::write_csv(&csv, &rows)?;
    let info = PlotInfo {
        title: a
            .title
            .clone()
            .unwrap_or_else(|| a.scene.display().to_string()),
        seeds: a.seeds,
        noise_floor: floor,
    };
    let png = a.out.join("convergence.png");
    plot::plot(&rows, &info, &png, &a.out.join("convergence.svg"))?;
    let stops = match a.target_relmse {
        Some(x) => {
            eprintln!("luz: converge: runs stopped by --target-relmse {x:e}");
            converge::target_runs(&variants, &reference, &opts, x, a.target_max_spp)?
        }
        None => Vec::new(),
    };
    let summary = converge::summary_with_stops(&rows, &opts, &stops);
    std::fs::write(a.out.join("summary.txt"), &summary)?;
    print!("{summary}");
    eprintln!("luz: wrote {}, {} and .svg", csv.display(), png.display());
    Ok(())
}

/// A reference always uses MIS, whatever the scene or the flags say.
pub fn force_mis(args: &mut RenderArgs) {
    if args.strategy.is_some_and(|s| s != Strategy::Mis) {
        eprintln!("luz: reference: --strategy is forced to mis");
    }
    args.strategy = Some(Strategy::Mis);
}

/// Records how a reference was made and its noise floor.
pub fn reference_metadata(meta: &mut Metadata, args: &RenderArgs, scene: &Scene, film: &Film) {
    let user_seed = args.seed.or(scene.seed).unwrap_or(0);
    let argv: Vec<String> = std::env::args().collect();
    meta.insert(
        "reference".into(),
        format!(
            "luz reference: strategy mis, sampler independent, integrator {:?}, max_depth {}, seed stream hash(\"reference\", {user_seed}) = {}",
            scene.integrator_kind,
            scene.integrator.max_depth,
            reference_seed(user_seed)
        ),
    );
    meta.insert("reference_command".into(), argv.join(" "));
    meta.insert(
        "integrator".into(),
        format!("{:?}", scene.integrator_kind).to_lowercase(),
    );
    meta.insert("max_depth".into(), scene.integrator.max_depth.to_string());
    let f = noise_floor(film, DEFAULT_EPSILON);
    meta.insert("noise_floor_mean_var".into(), format!("{:.6e}", f.mean_var));
    meta.insert("noise_floor_relmse".into(), format!("{:.6e}", f.relmse));
    meta.insert("noise_floor_epsilon".into(), DEFAULT_EPSILON.to_string());
    eprintln!(
        "luz: reference noise floor: mean variance of the pixel mean {:.3e}, relMSE {:.3e} (ε = {DEFAULT_EPSILON})",
        f.mean_var, f.relmse
    );
}
