//! The low-level arguments: the clap structs exactly as the command line spells them, and
//! the parsers of their values. Nothing here is resolved; [`super::hiargs`] turns a render's
//! arguments into what the library takes.

use std::path::PathBuf;

use clap::{Parser, Subcommand};

use luz::accel::embree::BuildQuality;
use luz::lights::LightSampling;
use luz::lights::selection::Selection;
use luz::output::preview::Tonemap;
use luz::render::target;
use luz::sampling::SamplerKind;
use luz::settings::{Core, Heuristic, IntegratorKind, Strategy};
use luz::tools::diff::DEFAULT_EPSILON;
use luz::tools::parts::{PartIndex, Split};

#[derive(Parser)]
#[command(
    name = "luz",
    version,
    about = "A physically based renderer of light sources"
)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
    /// Memory limit for what input files claim (meshes, images, films, tables), e.g. `8G`:
    /// larger claims are refused with the estimate (exit 2). Default: the smaller of the
    /// cgroup limit and available memory.
    #[arg(long, global = true, value_name = "BYTES", value_parser = luz::limits::parse_bytes)]
    pub max_memory: Option<u64>,
}

#[derive(Subcommand)]
pub enum Command {
    /// Render a scene to EXR (with a PNG beside it) or PNG.
    Render(Box<RenderArgs>),
    /// Merge the part files of a split render (`render --part I/N`) into one image.
    Merge(MergeArgs),
    /// Write a procedural sky with a sun as an equirectangular EXR environment map.
    Sky(SkyArgs),
    /// Compare an EXR against a reference: MSE, RMSE, relMSE, MAPE, max abs error.
    Diff(DiffArgs),
    /// Error against time of render variants over K seeds: CSV, plot and tables.
    Converge(ConvergeArgs),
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
pub struct ConvertArgs {
    /// The Mitsuba 3 XML scene.
    pub scene: PathBuf,
    /// The TOML scene to write (never one of the scene's inputs).
    #[arg(short, long)]
    pub output: PathBuf,
    /// `-D name=value`: a parameter of the XML scene (`$name`), over its `<default>`.
    #[arg(short = 'D', value_name = "NAME=VALUE")]
    pub define: Vec<String>,
}

#[derive(clap::Args)]
pub struct FuzzArgs {
    /// Number of cases (case i of a seed is always the same case).
    #[arg(long, default_value_t = 2000)]
    pub cases: u64,
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Parallel jobs.
    #[arg(long, default_value_t = 2)]
    pub jobs: usize,
    /// The luz binary under test (default: this one), e.g. an older build.
    #[arg(long)]
    pub luz: Option<PathBuf>,
    /// Run every case as a subprocess (for a binary without `fuzz`).
    #[arg(long)]
    pub all_subprocess: bool,
    /// The binary predates `--max-memory`: omit it.
    #[arg(long)]
    pub legacy: bool,
    /// Folder for the case folders (default: a temporary one).
    #[arg(long)]
    pub root: Option<PathBuf>,
    /// Keep the folders of failing subprocess cases.
    #[arg(long)]
    pub keep_failures: bool,
    /// Print every failing case (else the first 20).
    #[arg(long)]
    pub all_failures: bool,
    /// Only list the cases (id, class, mode, what), without running them.
    #[arg(long)]
    pub list: bool,
    /// Internal: serve in-process cases on stdin.
    #[arg(long, hide = true)]
    pub worker: bool,
}

#[derive(clap::Args)]
pub struct CheckArgs {
    /// Only the case groups whose name contains this.
    #[arg(long, default_value = "")]
    pub filter: String,
    /// The luz checkout (for `scenes/stiff`); default: the current folder.
    #[arg(long, default_value = ".")]
    pub repo: PathBuf,
    /// The render core the cases render with.
    #[arg(long, value_enum, default_value_t = Core::Scalar)]
    pub core: Core,
    /// Embree robust traversal in every case's scene (default true; as `render --bvh-robust`).
    #[arg(long, value_name = "BOOL", action = clap::ArgAction::Set, default_value_t = true)]
    pub bvh_robust: bool,
}

#[derive(clap::Args)]
pub struct BvhCheckArgs {
    /// A scene (.toml) or a mesh (.ply, .ply.gz, .obj).
    pub input: PathBuf,
    /// Rays per ray set (primary, random, surface).
    #[arg(long, default_value_t = 100_000)]
    pub rays: usize,
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Build Embree without RTC_SCENE_FLAG_ROBUST.
    #[arg(long)]
    pub no_robust: bool,
}

#[derive(clap::Args)]
pub struct BenchArgs {
    /// Rays per ray set for the throughput table.
    #[arg(long, default_value_t = 1_000_000)]
    pub rays: usize,
    /// Folder of the generated meshes.
    #[arg(long, default_value = "out/meshes")]
    pub meshes: PathBuf,
    /// Skip the 13.9M-triangle mesh.
    #[arg(long)]
    pub small: bool,
    /// Scene for the renderer/raw-Embree ratio (needs a point light).
    #[arg(long, default_value = "benches/dragon.toml")]
    pub scene: PathBuf,
    #[arg(long)]
    pub bvh_quality: Option<BuildQuality>,
    #[arg(long)]
    pub bvh_compact: bool,
    /// Only the replay benchmark: this scene's renderer rays/s over raw Embree's on exactly
    /// the rays the renderer traced (recorded, then replayed), 1 thread.
    #[arg(long, value_name = "SCENE")]
    pub replay: Option<PathBuf>,
    /// Interleaved repetitions of the replay benchmark.
    #[arg(long, default_value_t = 5)]
    pub reps: usize,
}

#[derive(clap::Args)]
pub struct MitsubaTestArgs {
    /// The mitsuba-data folder (with `tests/scenes/*/refs`).
    #[arg(default_value = "../shared/data/mitsuba")]
    pub dir: PathBuf,
    /// Worker threads (default: one per core).
    #[arg(long, default_value_t = 0)]
    pub threads: usize,
    /// Where failing scenes' images go.
    #[arg(long, default_value = "target/mitsuba-suite")]
    pub out: PathBuf,
    /// Only scenes whose name contains this.
    #[arg(long, default_value = "")]
    pub filter: String,
    /// The render core the scenes render with.
    #[arg(long, value_enum, default_value_t = Core::Scalar)]
    pub core: Core,
    /// Skip the planted defects.
    #[arg(long)]
    pub no_planted: bool,
}

#[derive(clap::Args)]
pub struct GenMeshArgs {
    /// Output folder (ignored by git).
    #[arg(short, long, default_value = "out/meshes")]
    pub output: PathBuf,
    /// Source mesh (default: the dragon in the shared data).
    #[arg(long)]
    pub source: Option<PathBuf>,
    /// Rewrite existing files.
    #[arg(long)]
    pub force: bool,
}

#[derive(clap::Args)]
pub struct SkyArgs {
    /// Output EXR.
    #[arg(short, long)]
    pub output: PathBuf,
    /// Width in texels (height is half).
    #[arg(long, default_value_t = 256)]
    pub width: usize,
    /// Sun elevation in degrees.
    #[arg(long, default_value_t = 35.0)]
    pub sun_elevation: f32,
    /// Sun azimuth in degrees (0 = −Z, 90 = +X).
    #[arg(long, default_value_t = 60.0)]
    pub sun_azimuth: f32,
    /// Sun disk radiance.
    #[arg(long, default_value_t = 2000.0)]
    pub sun_radiance: f32,
}

#[derive(clap::Args)]
pub struct MergeArgs {
    /// Part files (all N of them, any order).
    #[arg(required = true)]
    pub parts: Vec<PathBuf>,
    /// Output image (.exr writes a .png beside it).
    #[arg(short, long)]
    pub output: PathBuf,
    /// Also write the merged accumulation as a part file (0/1), e.g. to resume with more samples.
    #[arg(long)]
    pub accumulation: Option<PathBuf>,
    /// Compare the merged image with this EXR (e.g. a single-process render) and fail if any
    /// channel differs by more than `--max-ulps`.
    #[arg(long)]
    pub compare: Option<PathBuf>,
    /// Largest allowed difference in f32 ulps for `--compare` (0: bit-identical).
    #[arg(long, default_value_t = 0)]
    pub max_ulps: u64,
}

#[derive(clap::Args)]
pub struct RenderArgs {
    /// Scene file (TOML, or Mitsuba 3 XML by the `.xml` extension).
    pub scene: PathBuf,
    /// `-D name=value`: a parameter of a Mitsuba XML scene (`$name`), over its `<default>`.
    #[arg(short = 'D', value_name = "NAME=VALUE")]
    pub define: Vec<String>,
    /// Output file (.exr writes a .png beside it; .png writes only the PNG).
    #[arg(short, long)]
    pub output: Option<PathBuf>,
    /// Samples per pixel (default: the scene's, else 64).
    #[arg(long, value_parser = parse_spp)]
    pub spp: Option<u32>,
    /// Worker threads (default: one per core; at most 1024).
    #[arg(long, default_value_t = 0, value_parser = parse_threads)]
    pub threads: usize,
    /// Seed of the random streams (default: the scene's, else 0).
    #[arg(long)]
    pub seed: Option<u64>,
    /// Integrator (default `path`; `direct` is one bounce).
    #[arg(long)]
    pub integrator: Option<IntegratorKind>,
    /// Strategy (default `mis`; `light` is next-event estimation).
    #[arg(long)]
    pub strategy: Option<Strategy>,
    /// MIS heuristic (default `power`).
    #[arg(long)]
    pub heuristic: Option<Heuristic>,
    /// Maximum path length in bounces (default 8; direct uses 1).
    #[arg(long)]
    pub max_depth: Option<u32>,
    /// Bounces before Russian roulette (default 3).
    #[arg(long)]
    pub rr_depth: Option<u32>,
    /// Light selection for next-event estimation (default `power`).
    #[arg(long)]
    pub light_selection: Option<Selection>,
    /// Sample numbers (default `sobol`, Owen-scrambled and padded per pair; `independent`).
    #[arg(long)]
    pub sampler: Option<SamplerKind>,
    /// Render core (default `scalar`): `batched` advances the paths of 4×2-pixel blocks
    /// together and traces their rays as 8-wide Embree packets. The two agree statistically,
    /// not bit for bit; scenes with AOV layers render with `scalar`.
    #[arg(long, value_enum, default_value_t = Core::Scalar)]
    pub core: Core,
    #[arg(long = "light-sampling", value_name = "SELECTOR=STRATEGY", help = light_sampling_help())]
    pub light_sampling: Vec<LightSampling>,
    /// Render for this many seconds (stopping at the end of a whole pass); `--spp` is then an
    /// upper bound.
    #[arg(long, value_parser = parse_seconds)]
    pub time: Option<f64>,
    /// Render only the pixel window x0,y0,x1,y1 (exclusive end).
    #[arg(long, value_name = "X0,Y0,X1,Y1", value_parser = parse_window::<u32>)]
    pub crop: Option<[u32; 4]>,
    /// Override a scene field: `--set camera.fov=30` (repeatable).
    #[arg(long = "set", value_name = "PATH=VALUE")]
    pub overrides: Vec<String>,
    /// Render only part I of N (0-based) and write its accumulation as a part file for
    /// `luz merge`.
    #[arg(long, value_name = "I/N")]
    pub part: Option<PartIndex>,
    /// How parts divide the work: `samples` (sample ranges, every pixel) or `tiles` (bands of
    /// pixel rows, all samples).
    #[arg(long, default_value = "samples")]
    pub split: Split,
    /// Write the accumulation state atomically every SECONDS (and at the end): into the part
    /// file with `--part`, else into `OUTPUT.checkpoint.exr`.
    #[arg(long, value_name = "SECONDS")]
    pub checkpoint: Option<f64>,
    /// Continue the render from a checkpoint (or incomplete part file) of the same scene.
    #[arg(long, value_name = "FILE")]
    pub resume: Option<PathBuf>,
    /// Embree BVH build quality (scene field `render.bvh_quality`).
    #[arg(long)]
    pub bvh_quality: Option<BuildQuality>,
    /// Compact Embree BVH: less memory, slower rays (scene field `render.bvh_compact`).
    #[arg(long)]
    pub bvh_compact: bool,
    /// Embree robust (watertight) traversal, default true; `false` is faster, and rays may
    /// slip through shared edges (scene field `render.bvh_robust`).
    #[arg(long, value_name = "BOOL", action = clap::ArgAction::Set)]
    pub bvh_robust: Option<bool>,
    /// Log what was built and how long each stage took, and memory per triangle.
    #[arg(short, long)]
    pub verbose: bool,
    #[command(flatten)]
    pub outputs: OutputArgs,
}

/// Exit codes (README, "Exit codes"): 0 complete; 2 bad input (also a refusal with a memory
/// estimate); 3 stopped early with the work saved; 130/143 a second SIGINT/SIGTERM. `check`,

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

#[derive(clap::Args, Clone, Debug, Default)]
pub struct OutputArgs {
    /// AOV layers written as EXR channels beside the beauty pass: albedo, normal, depth,
    /// variance, samples (comma-separated; scene field `film.aovs`).
    #[arg(long = "aov", value_delimiter = ',', value_name = "LAYERS")]
    pub aov: Vec<String>,
    /// Stop at the first scheduled spp (16, then ×1.25 rounded up) where the estimated relMSE
    /// (mean of Var(pixel mean)/(mean² + 0.01)) is at most this.
    #[arg(long, value_name = "X", conflicts_with = "spp")]
    pub target_relmse: Option<f64>,
    /// With --target-relmse: no check before this many spp.
    #[arg(long, default_value_t = target::FIRST_CHECK, requires = "target_relmse")]
    pub min_spp: u32,
    /// With --target-relmse: stop here even if the target is not reached.
    #[arg(long, default_value_t = 16384, requires = "target_relmse")]
    pub max_spp: u32,
    /// Exposure of the PNG preview in stops (the EXR stays linear).
    #[arg(
        long,
        default_value_t = 0.0,
        value_name = "EV",
        allow_negative_numbers = true
    )]
    pub exposure: f32,
    /// Tone curve of the PNG preview.
    #[arg(long, value_enum, default_value_t = Tonemap::Clamp)]
    pub tonemap: Tonemap,
    /// Also write OUTPUT.error.png: each pixel's estimated relative error in false colour.
    #[arg(long)]
    pub error_map: bool,
}

/// `--light-sampling`'s help, with each light type's strategies from its own enum.
fn light_sampling_help() -> String {
    use luz::lights::{AreaSampling, LineSampling, ShapeSampling, SphereSampling};
    use luz::lights::{constant::ConstantSampling, envmap::EnvmapSampling};
    use luz::settings::names;
    format!(
        "A light's sampling strategy: `NAME=STRATEGY` or `TYPE=STRATEGY` (all lights of a type), \
         e.g. `sphere=area`, `envmap=uniform` (repeatable). Strategies: sphere {}; area {}; \
         shape (disk, cylinder) {}; line {}; constant {}; envmap {}",
        names::<SphereSampling>(),
        names::<AreaSampling>(),
        names::<ShapeSampling>(),
        names::<LineSampling>(),
        names::<ConstantSampling>(),
        names::<EnvmapSampling>()
    )
}
