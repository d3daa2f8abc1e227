//! The `luz` command line: parse → load the scene → render → write.

use std::path::{Path, PathBuf};

use anyhow::Result;
use clap::{Parser, Subcommand};

use luz::accel::embree::BuildQuality;
use luz::lights::LightSampling;
use luz::lights::selection::Selection;
use luz::output::{self, Metadata, RgbImage};
use luz::render::{RenderSettings, render};
use luz::sampling::SamplerKind;
use luz::scene::{LoadOptions, Scene, ScenePatch};
use luz::settings::{Heuristic, IntegratorKind, Strategy};
use luz::tools::parts::{self, PartIndex, PartJob, PartMeta, Split};

mod cli_outputs;
mod cli_tools;
mod signals;

#[derive(Parser)]
#[command(
    name = "luz",
    version,
    about = "A physically based renderer of light sources"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
    /// Memory limit for what input files claim (meshes, images, films, tables), e.g. `8G`:
    /// larger claims are refused with the estimate (exit 2). Default: the smaller of the
    /// cgroup limit and available memory.
    #[arg(long, global = true, value_name = "BYTES", value_parser = luz::limits::parse_bytes)]
    max_memory: Option<u64>,
}

#[derive(Subcommand)]
enum Command {
    /// Render a scene to EXR (with a PNG beside it) or PNG.
    Render(Box<RenderArgs>),
    /// Merge the part files of a split render (`render --part I/N`) into one image.
    Merge(MergeArgs),
    /// Write a procedural sky with a sun as an equirectangular EXR environment map.
    Sky(SkyArgs),
    /// Compare an EXR against a reference: MSE, RMSE, relMSE, MAPE, max abs error.
    Diff(cli_tools::DiffArgs),
    /// Error against time of render variants over K seeds: CSV, plot and tables.
    Converge(cli_tools::ConvergeArgs),
    /// Render a reference (MIS, a disjoint seed stream; its noise floor in the EXR metadata).
    /// Takes every `render` flag.
    Reference(Box<RenderArgs>),
    /// Run the stiff and extreme cases (`scenes/stiff/`) and print their table; exit 1 on any
    /// failure.
    Check(CheckArgs),
    /// Trace the same rays through Embree and obvhs and classify every disagreement
    /// (exit 1 on real ones).
    BvhCheck(BvhCheckArgs),
    /// Embree vs obvhs ray throughput, renderer efficiency, build time and bytes/triangle.
    Bench(BenchArgs),
    /// Mitsuba 3's render test (z-test against its references) on every scene of a
    /// mitsuba-data folder that has references, plus planted defects that must fail.
    MitsubaTest(MitsubaTestArgs),
    /// Convert a Mitsuba 3 XML scene into the same scene as TOML (paths relative to the
    /// output's folder).
    Convert(ConvertArgs),
    /// Make large meshes from the Stanford dragon: 1:4 subdivisions (3.5M, 13.9M triangles)
    /// and 16 flattened copies, as binary PLY.
    GenMesh(GenMeshArgs),
    /// Run N seeded hostile-input cases (mutated scenes, meshes, MTLs, image headers, command
    /// lines) and print the outcome table; exit 1 on any failure.
    Fuzz(FuzzArgs),
}

#[derive(clap::Args)]
struct ConvertArgs {
    /// The Mitsuba 3 XML scene.
    scene: PathBuf,
    /// The TOML scene to write (never one of the scene's inputs).
    #[arg(short, long)]
    output: PathBuf,
    /// `-D name=value`: a parameter of the XML scene (`$name`), over its `<default>`.
    #[arg(short = 'D', value_name = "NAME=VALUE")]
    define: Vec<String>,
}

#[derive(clap::Args)]
struct FuzzArgs {
    /// Number of cases (case i of a seed is always the same case).
    #[arg(long, default_value_t = 2000)]
    cases: u64,
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Parallel jobs.
    #[arg(long, default_value_t = 2)]
    jobs: usize,
    /// The luz binary under test (default: this one), e.g. an older build.
    #[arg(long)]
    luz: Option<PathBuf>,
    /// Run every case as a subprocess (for a binary without `fuzz`).
    #[arg(long)]
    all_subprocess: bool,
    /// The binary predates `--max-memory`: omit it.
    #[arg(long)]
    legacy: bool,
    /// Folder for the case folders (default: a temporary one).
    #[arg(long)]
    root: Option<PathBuf>,
    /// Keep the folders of failing subprocess cases.
    #[arg(long)]
    keep_failures: bool,
    /// Print every failing case (else the first 20).
    #[arg(long)]
    all_failures: bool,
    /// Only list the cases (id, class, mode, what), without running them.
    #[arg(long)]
    list: bool,
    /// Internal: serve in-process cases on stdin.
    #[arg(long, hide = true)]
    worker: bool,
}

#[derive(clap::Args)]
struct CheckArgs {
    /// Only the case groups whose name contains this.
    #[arg(long, default_value = "")]
    filter: String,
    /// The luz checkout (for `scenes/stiff`); default: the current folder.
    #[arg(long, default_value = ".")]
    repo: PathBuf,
}

#[derive(clap::Args)]
struct BvhCheckArgs {
    /// A scene (.toml) or a mesh (.ply, .ply.gz, .obj).
    input: PathBuf,
    /// Rays per ray set (primary, random, surface).
    #[arg(long, default_value_t = 100_000)]
    rays: usize,
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Build Embree without RTC_SCENE_FLAG_ROBUST.
    #[arg(long)]
    no_robust: bool,
}

#[derive(clap::Args)]
struct BenchArgs {
    /// Rays per ray set for the throughput table.
    #[arg(long, default_value_t = 1_000_000)]
    rays: usize,
    /// Folder of the generated meshes.
    #[arg(long, default_value = "out/meshes")]
    meshes: PathBuf,
    /// Skip the 13.9M-triangle mesh.
    #[arg(long)]
    small: bool,
    /// Scene for the renderer/raw-Embree ratio (needs a point light).
    #[arg(long, default_value = "benches/dragon.toml")]
    scene: PathBuf,
    #[arg(long)]
    bvh_quality: Option<BuildQuality>,
    #[arg(long)]
    bvh_compact: bool,
    /// Only the replay benchmark: this scene's renderer rays/s over raw Embree's on exactly
    /// the rays the renderer traced (recorded, then replayed), 1 thread.
    #[arg(long, value_name = "SCENE")]
    replay: Option<PathBuf>,
    /// Interleaved repetitions of the replay benchmark.
    #[arg(long, default_value_t = 5)]
    reps: usize,
}

#[derive(clap::Args)]
struct MitsubaTestArgs {
    /// The mitsuba-data folder (with `tests/scenes/*/refs`).
    #[arg(default_value = "../shared/data/mitsuba")]
    dir: PathBuf,
    /// Worker threads (default: one per core).
    #[arg(long, default_value_t = 0)]
    threads: usize,
    /// Where failing scenes' images go.
    #[arg(long, default_value = "target/mitsuba-suite")]
    out: PathBuf,
    /// Only scenes whose name contains this.
    #[arg(long, default_value = "")]
    filter: String,
    /// Skip the planted defects.
    #[arg(long)]
    no_planted: bool,
}

#[derive(clap::Args)]
struct GenMeshArgs {
    /// Output folder (ignored by git).
    #[arg(short, long, default_value = "out/meshes")]
    output: PathBuf,
    /// Source mesh (default: the dragon in the shared data).
    #[arg(long)]
    source: Option<PathBuf>,
    /// Rewrite existing files.
    #[arg(long)]
    force: bool,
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
struct MergeArgs {
    /// Part files (all N of them, any order).
    #[arg(required = true)]
    parts: Vec<PathBuf>,
    /// Output image (.exr writes a .png beside it).
    #[arg(short, long)]
    output: PathBuf,
    /// Also write the merged accumulation as a part file (0/1), e.g. to resume with more samples.
    #[arg(long)]
    accumulation: Option<PathBuf>,
    /// Compare the merged image with this EXR (e.g. a single-process render) and fail if any
    /// channel differs by more than `--max-ulps`.
    #[arg(long)]
    compare: Option<PathBuf>,
    /// Largest allowed difference in f32 ulps for `--compare` (0: bit-identical).
    #[arg(long, default_value_t = 0)]
    max_ulps: u64,
}

#[derive(clap::Args)]
struct RenderArgs {
    /// Scene file (TOML, or Mitsuba 3 XML by the `.xml` extension).
    scene: PathBuf,
    /// `-D name=value`: a parameter of a Mitsuba XML scene (`$name`), over its `<default>`.
    #[arg(short = 'D', value_name = "NAME=VALUE")]
    define: Vec<String>,
    /// Output file (.exr writes a .png beside it; .png writes only the PNG).
    #[arg(short, long)]
    output: Option<PathBuf>,
    /// Samples per pixel (default: the scene's, else 64).
    #[arg(long, value_parser = cli_tools::parse_spp)]
    spp: Option<u32>,
    /// Worker threads (default: one per core; at most 1024).
    #[arg(long, default_value_t = 0, value_parser = cli_tools::parse_threads)]
    threads: usize,
    /// Seed of the random streams (default: the scene's, else 0).
    #[arg(long)]
    seed: Option<u64>,
    /// Integrator (default `path`; `direct` is one bounce).
    #[arg(long)]
    integrator: Option<IntegratorKind>,
    /// Strategy (default `mis`; `light` is next-event estimation).
    #[arg(long)]
    strategy: Option<Strategy>,
    /// MIS heuristic (default `power`).
    #[arg(long)]
    heuristic: Option<Heuristic>,
    /// Maximum path length in bounces (default 8; direct uses 1).
    #[arg(long)]
    max_depth: Option<u32>,
    /// Bounces before Russian roulette (default 3).
    #[arg(long)]
    rr_depth: Option<u32>,
    /// Light selection for next-event estimation (default `power`).
    #[arg(long)]
    light_selection: Option<Selection>,
    /// Sample numbers (default `independent`; `sobol` is Owen-scrambled, padded per pair).
    #[arg(long)]
    sampler: Option<SamplerKind>,
    /// A light's sampling strategy: `NAME=STRATEGY` or `TYPE=STRATEGY` (all lights of a type),
    /// e.g. `sphere=area`, `envmap=uniform` (repeatable). STRATEGY is one of solid_angle, area
    /// (sphere); area, spherical (area); angle, uniform (line); uniform, cosine (constant);
    /// importance, warp, compensated, table, cosine, uniform (envmap).
    #[arg(long = "light-sampling", value_name = "SELECTOR=STRATEGY")]
    light_sampling: Vec<LightSampling>,
    /// Render for this many seconds (stopping at the end of a whole pass); `--spp` is then an
    /// upper bound.
    #[arg(long, value_parser = cli_tools::parse_seconds)]
    time: Option<f64>,
    /// Render only the pixel window x0,y0,x1,y1 (exclusive end).
    #[arg(long, value_name = "X0,Y0,X1,Y1", value_parser = cli_tools::parse_window::<u32>)]
    crop: Option<[u32; 4]>,
    /// Override a scene field: `--set camera.fov=30` (repeatable).
    #[arg(long = "set", value_name = "PATH=VALUE")]
    overrides: Vec<String>,
    /// Render only part I of N (0-based) and write its accumulation as a part file for
    /// `luz merge`.
    #[arg(long, value_name = "I/N")]
    part: Option<PartIndex>,
    /// How parts divide the work: `samples` (sample ranges, every pixel) or `tiles` (bands of
    /// pixel rows, all samples).
    #[arg(long, default_value = "samples")]
    split: Split,
    /// Write the accumulation state atomically every SECONDS (and at the end): into the part
    /// file with `--part`, else into `OUTPUT.checkpoint.exr`.
    #[arg(long, value_name = "SECONDS")]
    checkpoint: Option<f64>,
    /// Continue the render from a checkpoint (or incomplete part file) of the same scene.
    #[arg(long, value_name = "FILE")]
    resume: Option<PathBuf>,
    /// Embree BVH build quality (scene field `render.bvh_quality`).
    #[arg(long)]
    bvh_quality: Option<BuildQuality>,
    /// Compact Embree BVH: less memory, slower rays (scene field `render.bvh_compact`).
    #[arg(long)]
    bvh_compact: bool,
    /// Log what was built and how long each stage took, and memory per triangle.
    #[arg(short, long)]
    verbose: bool,
    #[command(flatten)]
    outputs: cli_outputs::OutputArgs,
}

/// Exit codes (README, "Exit codes"): 0 complete; 2 bad input (also a refusal with a memory
/// estimate); 3 stopped early with the work saved; 130/143 a second SIGINT/SIGTERM. `check`,
/// `bvh-check` and `diff --max-relmse` exit 1 when what they test fails.
const EXIT_STOPPED: i32 = 3;

fn main() {
    if let Err(e) = run() {
        eprintln!("luz: error: {e:#}");
        std::process::exit(2);
    }
}

fn run() -> Result<()> {
    let cli = Cli::parse();
    if let Some(m) = cli.max_memory {
        luz::limits::set_max_memory(m);
    }
    let code = match cli.command {
        Command::Render(args) => render_cmd(*args, false)?,
        Command::Reference(args) => render_cmd(*args, true)?,
        other => {
            run_tool(other)?;
            0
        }
    };
    if code != 0 {
        std::process::exit(code);
    }
    Ok(())
}

fn convert_cmd(a: ConvertArgs) -> Result<()> {
    let mi = luz::mitsuba::to_toml::convert_file(&a.scene, &a.output, &a.define)?;
    eprintln!(
        "luz: wrote {} ({} materials, {} shapes, {} lights)",
        a.output.display(),
        mi.file.materials.len(),
        mi.file.shapes.len(),
        mi.file.lights.len()
    );
    Ok(())
}

fn run_tool(command: Command) -> Result<()> {
    match command {
        Command::Render(_) | Command::Reference(_) => unreachable!("handled by run"),
        Command::Diff(a) => cli_tools::diff_cmd(a),
        Command::Converge(a) => cli_tools::converge_cmd(a),
        Command::Merge(args) => merge_cmd(args),
        Command::MitsubaTest(a) => {
            let ok = luz::tools::mitsuba_test::run_suite(
                &a.dir,
                a.threads,
                &a.out,
                &a.filter,
                !a.no_planted,
            )?;
            if !ok {
                std::process::exit(1);
            }
            Ok(())
        }
        Command::Convert(a) => convert_cmd(a),
        Command::Check(a) => {
            let ctx = luz::check::CheckContext::new(&a.repo);
            let rows = luz::check::run_all(&ctx, &a.filter)?;
            print!("{}", luz::check::table(&rows));
            if rows.iter().any(|r| !r.pass) {
                std::process::exit(1);
            }
            Ok(())
        }
        Command::Sky(a) => {
            if !(2..=1 << 20).contains(&a.width) {
                anyhow::bail!("--width must be in 2..=1048576 texels, got {}", a.width);
            }
            luz::limits::check_claim(
                &format!("a {}×{} sky", a.width, a.width / 2),
                a.width as u128 * (a.width / 2) as u128 * 24,
            )?;
            output::check_output(&a.output, &[])?;
            for (name, v) in [
                ("--sun-elevation", a.sun_elevation),
                ("--sun-azimuth", a.sun_azimuth),
                ("--sun-radiance", a.sun_radiance),
            ] {
                if !v.is_finite() || (name == "--sun-radiance" && v < 0.0) {
                    anyhow::bail!(
                        "{name} must be finite{}, got {v}",
                        if name == "--sun-radiance" {
                            " and ≥ 0"
                        } else {
                            ""
                        }
                    );
                }
            }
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
        Command::BvhCheck(a) => {
            let (pos, idx, camera) = luz::tools::bvh_check::load_input(&a.input)?;
            if idx.is_empty() {
                anyhow::bail!("{}: no triangles to check", a.input.display());
            }
            let opts = luz::tools::bvh_check::CheckOptions {
                rays: a.rays,
                seed: a.seed,
                build: luz::accel::embree::BuildOptions {
                    robust: !a.no_robust,
                    ..Default::default()
                },
            };
            let report =
                luz::tools::bvh_check::check(&pos, &idx, &camera, &opts, &Default::default())?;
            print!("{}", report.text());
            if report.real() > 0 {
                eprintln!("luz: bvh-check: {} real disagreements", report.real());
                std::process::exit(1);
            }
            Ok(())
        }
        Command::Bench(a) => {
            if let Some(scene) = &a.replay {
                print!("{}", luz::tools::replay::run(scene, a.reps.max(1))?);
                return Ok(());
            }
            let dragon = shared_data().join("meshes/dragon_vrip.ply.gz");
            let mut meshes = vec![a.meshes.join("dragon_3.5m.ply")];
            if !a.small {
                meshes.push(a.meshes.join("dragon_13.9m.ply"));
            }
            let build = luz::accel::embree::BuildOptions {
                quality: a.bvh_quality.unwrap_or(BuildQuality::Medium),
                compact: a.bvh_compact,
                ..Default::default()
            };
            let scene = a.scene.exists().then_some(a.scene.as_path());
            print!(
                "{}",
                luz::tools::bench::run(&dragon, &meshes, scene, a.rays, build)?
            );
            Ok(())
        }
        Command::Fuzz(a) => fuzz_cmd(a),
        Command::GenMesh(a) => {
            let src = a
                .source
                .unwrap_or_else(|| shared_data().join("meshes/dragon_vrip.ply.gz"));
            for (p, n) in luz::tools::gen_mesh::generate(&src, &a.output, a.force)? {
                if n > 0 {
                    eprintln!("luz: wrote {} ({n} triangles)", p.display());
                } else {
                    eprintln!("luz: {} exists (--force rewrites)", p.display());
                }
            }
            Ok(())
        }
    }
}

fn fuzz_cmd(a: FuzzArgs) -> Result<()> {
    use luz::tools::fuzz;
    let root = a
        .root
        .clone()
        .unwrap_or_else(|| std::env::temp_dir().join(format!("luz-fuzz-{}", std::process::id())));
    if a.worker {
        return fuzz::worker_main(a.seed, &root);
    }
    if a.list {
        use std::io::Write;
        let mut out = std::io::stdout().lock();
        for id in 0..a.cases {
            let c = fuzz::generate(a.seed, id);
            // A closed pipe (`luz fuzz --list | head`) ends the listing; it is not an error.
            if writeln!(out, "{id}\t{}\t{:?}\t{}", c.class, c.mode, c.what).is_err() {
                break;
            }
        }
        return Ok(());
    }
    let opts = fuzz::Options {
        cases: a.cases,
        seed: a.seed,
        jobs: a.jobs,
        luz: match &a.luz {
            Some(p) => p.clone(),
            None => std::env::current_exe()?,
        },
        all_subprocess: a.all_subprocess,
        legacy: a.legacy,
        root: root.clone(),
        keep_failures: a.keep_failures,
    };
    let done = std::sync::atomic::AtomicU64::new(0);
    let last = std::sync::Mutex::new(std::time::Instant::now());
    let slow = std::env::var_os("LUZ_FUZZ_SLOW").is_some();
    let report = fuzz::run(&opts, &|id, c, _| {
        if slow {
            let mut l = last.lock().expect("no poisoning");
            eprintln!(
                "{id} {} {} {:.3}",
                c.class,
                c.what,
                l.elapsed().as_secs_f64()
            );
            *l = std::time::Instant::now();
        }
        let n = done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
        if n.is_multiple_of(500) {
            eprintln!("luz: fuzz: {n} of {} cases", a.cases);
        }
    })?;
    if a.root.is_none() {
        let _ = std::fs::remove_dir_all(&root);
    }
    let failures = report.failures();
    for (c, o) in failures
        .iter()
        .take(if a.all_failures { usize::MAX } else { 20 })
    {
        if let fuzz::Outcome::Failure(f) = o {
            eprintln!("luz: fuzz: case {} ({}, {}): {f}", c.id, c.class, c.what);
        }
    }
    print!(
        "luz fuzz: {} cases, seed {}, {:.1} s, binary {}\n{}",
        a.cases,
        a.seed,
        report.seconds,
        opts.luz.display(),
        report.table()
    );
    if !failures.is_empty() {
        eprintln!("luz: fuzz: {} failing cases", failures.len());
        std::process::exit(1);
    }
    Ok(())
}

/// `LUZ_SHARED_DATA`, else `../shared/data`.
fn shared_data() -> PathBuf {
    std::env::var_os("LUZ_SHARED_DATA")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from("../shared/data"))
}

/// Every file the scene reads: the scene file and every file its load opened (meshes, MTL
/// files, textures, environment maps, XML includes), which an output must never replace.
fn scene_inputs(args: &RenderArgs, scene: &Scene) -> Vec<PathBuf> {
    let mut files = scene.files.clone();
    files.push(args.scene.clone());
    files
}

/// Checks where a render will write before it starts (see [`output::check_output`]); a path
/// that came from the scene's `film.output` may replace only files luz wrote.
fn check_outputs<P: AsRef<Path>>(args: &RenderArgs, inputs: &[PathBuf], files: &[P]) -> Result<()> {
    let from_scene = args.output.is_none();
    for f in files {
        let f = f.as_ref();
        output::check_output_with(f, inputs, from_scene)?;
    }
    Ok(())
}

fn render_cmd(mut args: RenderArgs, reference: bool) -> Result<i32> {
    // Before the load, so that a SIGTERM during a long load still ends in a saved pass.
    let cancel = luz::render::Cancel::default();
    signals::install(&cancel)?;
    let t0 = std::time::Instant::now();
    if reference {
        cli_tools::force_mis(&mut args);
    }
    let opts = load_options(&args);
    let scene = Scene::load(&args.scene, &opts)?;
    let load_s = t0.elapsed().as_secs_f64();
    if args.verbose {
        let p = &scene.plan;
        let st = &scene.stats;
        eprintln!(
            "luz: loaded {} in {load_s:.3} s (parse {:.3} s, BVH build {:.3} s): {} meshes, {} instances ({} triangles, {} stored), {} spheres, lights {:?}, images {:?}",
            args.scene.display(),
            st.parse_s,
            st.build_s,
            p.meshes,
            p.instances,
            p.triangles,
            st.stored_triangles,
            p.spheres,
            p.lights_by_type,
            p.images
        );
        for line in &scene.log {
            eprintln!("luz:   {line}");
        }
        let n = st.stored_triangles.max(1) as f64;
        let mem = scene.accel.device().memory();
        let peak = luz::tools::bench::peak_rss().unwrap_or(0);
        eprintln!(
            "luz: memory per stored triangle: peak RSS {:.1} B ({:.0} MB); our arrays {:.1} B (+ normals/UVs {:.1} B); Embree BVH {:.1} B now, {:.1} B at peak",
            peak as f64 / n,
            peak as f64 / 1e6,
            st.mesh_bytes as f64 / n,
            st.attribute_bytes as f64 / n,
            mem.current() as f64 / n,
            mem.peak() as f64 / n
        );
    }
    let mut settings = render_settings(&args, &scene);
    settings.cancel = cancel;
    if reference {
        settings = luz::tools::reference::reference_settings(settings);
    }
    let mut out = args
        .output
        .clone()
        .or_else(|| scene.output.clone())
        .unwrap_or_else(|| default_output(&args.scene));
    if let (Some(p), None) = (args.part, &args.output) {
        let stem = out.file_stem().unwrap_or_default().to_string_lossy();
        out = out.with_file_name(format!("{stem}.part-{}-of-{}.exr", p.index, p.count));
    }
    let target = args.outputs.target()?;
    if target.is_some() && args.part.is_some() {
        anyhow::bail!(
            "--target-relmse cannot be combined with --part: an exact merge needs fixed sample ranges (render the parts with --spp)"
        );
    }
    cli_outputs::check_output(&out, scene.aovs)?;
    let preview = args.outputs.preview(settings.seed)?;
    let inputs = scene_inputs(&args, &scene);
    if args.part.is_some() || args.checkpoint.is_some() || args.resume.is_some() {
        return part_cmd(&args, &scene, &opts, settings, &out, &inputs);
    }
    let mut targets = vec![out.clone()];
    if args.outputs.error_map {
        targets.push(cli_outputs::error_map_path(&out));
    }
    check_outputs(&args, &inputs, &targets)?;
    let mut meta = Metadata::new();
    let result = match &target {
        Some(t) => {
            let r =
                luz::render::target::render_to_target(&scene, &settings, t, None, &mut |_, _| {
                    luz::render::Control::Continue
                })?;
            cli_outputs::target_metadata(&mut meta, t, r.spp, r.estimate, r.reached);
            eprintln!(
                "luz: target relMSE {:e}: {} at {} spp (estimate {:.3e})",
                t.relmse,
                if r.reached { "reached" } else { "not reached" },
                r.spp,
                r.estimate
            );
            r.result
        }
        None => render(&scene, &settings)?,
    };
    let img = RgbImage {
        width: result.film.width as usize,
        height: result.film.height as usize,
        pixels: result.film.image(),
    };
    meta.insert("spp".into(), result.spp.to_string());
    meta.insert("seconds".into(), format!("{:.6}", result.seconds));
    meta.insert("seed".into(), settings.seed.to_string());
    meta.insert("sampler".into(), settings.integrator.sampler.name().into());
    if reference {
        cli_tools::reference_metadata(&mut meta, &args, &scene, &result.film);
    }
    meta.insert("version".into(), env!("CARGO_PKG_VERSION").into());
    meta.insert("scene".into(), args.scene.display().to_string());
    meta.insert(
        "nonfinite_samples".into(),
        result.film.nonfinite.to_string(),
    );
    cli_outputs::write_render(
        &out,
        &result.film,
        scene.aovs,
        &meta,
        &preview,
        args.outputs.error_map,
    )?;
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
    // Stopped by the first SIGINT or SIGTERM: the image is saved but not complete.
    Ok(if result.interrupted { EXIT_STOPPED } else { 0 })
}

fn load_options(args: &RenderArgs) -> LoadOptions {
    LoadOptions {
        overrides: args.overrides.clone(),
        patch: scene_patch(args),
        light_sampling: args.light_sampling.clone(),
        threads: args.threads,
        defines: args.define.clone(),
        ..Default::default()
    }
}

fn load_scene(args: &RenderArgs) -> Result<Scene> {
    Scene::load(&args.scene, &load_options(args))
}

fn render_settings(args: &RenderArgs, scene: &Scene) -> RenderSettings {
    RenderSettings {
        spp: match args.outputs.target_relmse {
            Some(_) => args.outputs.max_spp,
            None => {
                args.spp
                    .or(scene.spp)
                    .unwrap_or(if args.time.is_some() { u32::MAX } else { 64 })
            }
        },
        seed: args.seed.or(scene.seed).unwrap_or(0),
        threads: args.threads,
        progress: true,
        integrator: scene.integrator,
        crop: args.crop,
        time_limit: args.time,
        ..Default::default()
    }
}

/// The render flags that mirror `[render]` and `[film]` fields, as a patch of the scene, so
/// the resolved scene is the one source of truth (and what the scene hash covers).
fn scene_patch(args: &RenderArgs) -> ScenePatch {
    ScenePatch {
        integrator: args.integrator,
        strategy: args.strategy,
        heuristic: args.heuristic,
        max_depth: args.max_depth,
        rr_depth: args.rr_depth,
        light_selection: args.light_selection,
        sampler: args.sampler,
        bvh_quality: args.bvh_quality,
        bvh_compact: args.bvh_compact,
        aovs: args.outputs.aov.clone(),
    }
}

/// A render through the part machinery: `--part`, `--checkpoint` or `--resume`.
fn part_cmd(
    args: &RenderArgs,
    scene: &Scene,
    opts: &LoadOptions,
    settings: RenderSettings,
    out: &Path,
    inputs: &[PathBuf],
) -> Result<i32> {
    if args.part.is_some() && args.spp.or(scene.spp).is_none() && args.time.is_some() {
        anyhow::bail!(
            "--part needs a sample count (--spp or the scene's film.spp), not only --time"
        );
    }
    if args.crop.is_some() {
        anyhow::bail!("--crop cannot be combined with --part, --checkpoint or --resume");
    }
    if let Some(s) = args.checkpoint
        && (s.is_nan() || s < 0.0)
    {
        anyhow::bail!("--checkpoint takes a number of seconds ≥ 0, got {s}");
    }
    let hash = parts::scene_hash(scene, opts);
    let index = args.part.unwrap_or(PartIndex { index: 0, count: 1 });
    let split = if args.part.is_some() {
        args.split
    } else {
        Split::Samples
    };
    let (w, h) = (scene.camera.width, scene.camera.height);
    let meta = PartMeta::plan(index, split, hash, settings.seed, settings.spp, w, h)?;
    // A part's file is its accumulation; a whole render checkpoints beside its output.
    let state = if args.part.is_some() {
        out.to_path_buf()
    } else {
        let mut name = out.file_stem().unwrap_or_default().to_os_string();
        name.push(".checkpoint.exr");
        out.with_file_name(name)
    };
    let mut targets = vec![state.as_path()];
    if args.part.is_none() {
        targets.push(out);
    }
    check_outputs(args, inputs, &targets)?;
    let checkpoint = match (args.part.is_some(), args.checkpoint) {
        (_, Some(s)) => Some((s, state.clone())),
        (true, None) => Some((f64::INFINITY, state.clone())),
        (false, None) => None,
    };
    let resume = match &args.resume {
        Some(f) => Some(parts::read_part(f)?),
        None => None,
    };
    let (part, result) = parts::render_part(PartJob {
        scene,
        settings,
        meta,
        checkpoint,
        resume,
        target: args.outputs.target()?,
    })?;
    let m = &part.meta;
    let secs = result.as_ref().map_or(0.0, |r| r.seconds);
    let status = if m.complete() {
        "complete"
    } else {
        "incomplete"
    };
    eprintln!(
        "luz: part {}/{} ({}): samples [{}, {}) of {} spp, window {:?}: {} of {} done ({status}) in {secs:.3} s -> {}",
        m.part,
        m.parts,
        m.split,
        m.sample_start,
        m.sample_end,
        m.spp,
        m.window,
        m.spp_done,
        m.sample_end - m.sample_start,
        state.display()
    );
    let target = args.outputs.target()?;
    let target_met = target.is_some_and(|t| t.stops_at(m.spp_done, &part.film));
    if args.part.is_none() && (m.complete() || target_met) {
        let mut meta = Metadata::new();
        if let Some(t) = &target {
            let e = luz::render::target::estimate(&part.film);
            cli_outputs::target_metadata(&mut meta, t, m.spp_done, e, e <= t.relmse);
        }
        meta.insert("spp".into(), m.spp_done.to_string());
        meta.insert("seed".into(), m.seed.to_string());
        meta.insert("scene_hash".into(), format!("{:016x}", m.scene_hash));
        meta.insert("version".into(), env!("CARGO_PKG_VERSION").into());
        meta.insert("nonfinite_samples".into(), m.nonfinite.to_string());
        let preview = args.outputs.preview(m.seed)?;
        cli_outputs::write_render(
            out,
            &part.film,
            m.aovs,
            &meta,
            &preview,
            args.outputs.error_map,
        )?;
    }
    // A part (or checkpointed render) short of its samples, stopped by a signal or `--time`,
    // exits 3 so that a dependent merge (Slurm `afterok`) does not start. A whole render that
    // met its `--target-relmse` is complete: its image is written.
    let done = m.complete() || (args.part.is_none() && target_met);
    Ok(if done { 0 } else { EXIT_STOPPED })
}

fn merge_cmd(args: MergeArgs) -> Result<()> {
    output::check_output(&args.output, &args.parts)?;
    if let Some(acc) = &args.accumulation {
        output::check_output(acc, &args.parts)?;
    }
    let mut loaded = Vec::new();
    for p in &args.parts {
        loaded.push((p.clone(), parts::read_part(p)?));
    }
    let merged = parts::merge(&loaded)?;
    let m = &merged.meta;
    let img = parts::film_image(&merged.film);
    let mut meta = Metadata::new();
    meta.insert("spp".into(), m.spp.to_string());
    meta.insert("seed".into(), m.seed.to_string());
    meta.insert("scene_hash".into(), format!("{:016x}", m.scene_hash));
    meta.insert("merged_parts".into(), loaded.len().to_string());
    meta.insert("version".into(), env!("CARGO_PKG_VERSION").into());
    meta.insert("nonfinite_samples".into(), m.nonfinite.to_string());
    let preview = luz::output::preview::Preview {
        dither_seed: Some(m.seed),
        ..Default::default()
    };
    cli_outputs::write_render(&args.output, &merged.film, m.aovs, &meta, &preview, false)?;
    if let Some(acc) = &args.accumulation {
        parts::write_part(acc, &merged)?;
    }
    eprintln!(
        "luz: merged {} parts ({} split, {} spp, scene {:016x}) -> {}",
        loaded.len(),
        loaded[0].1.meta.split,
        m.spp,
        m.scene_hash,
        args.output.display()
    );
    if let Some(reference) = &args.compare {
        let (ref_img, _) = output::read_exr(reference)?;
        let c = parts::compare(&img, &ref_img)?;
        eprintln!(
            "luz: compared with {}: {} differing channel values, max |Δ| {:e}, max {} ulps (allowed {})",
            reference.display(),
            c.differing,
            c.max_abs,
            c.max_ulps,
            args.max_ulps
        );
        if c.max_ulps > args.max_ulps {
            anyhow::bail!(
                "the merged image differs from {} by {} ulps (more than --max-ulps {})",
                reference.display(),
                c.max_ulps,
                args.max_ulps
            );
        }
    }
    Ok(())
}

fn default_output(scene: &Path) -> PathBuf {
    let stem = scene.file_stem().unwrap_or_default();
    Path::new("out").join(stem).with_extension("exr")
}
