//! The high-level arguments, on ripgrep's model (`HiArgs::from_low_args`): a render's flags
//! are resolved once into what the library takes — the [`LoadOptions`] before the scene loads,
//! then, with the scene, the [`RenderSettings`] and the [`OutputPlan`] (what is written
//! where). The handlers ([`super::render`], [`super::tools`]) read only these.

use std::path::{Path, PathBuf};

use anyhow::{Result, bail};

use luz::output::ImageMeta;
use luz::output::preview::Preview;
use luz::render::target::Target;
use luz::render::{Cancel, RenderSettings};
use luz::scene::{LoadOptions, Scene, ScenePatch};
use luz::settings::Core;
use luz::tools::parts::{PartIndex, Split};

use super::args::{OutputArgs, RenderArgs};

impl OutputArgs {
    pub fn target(&self) -> Result<Option<Target>> {
        self.target_relmse
            .map(|x| Target::new(x, self.min_spp, self.max_spp))
            .transpose()
    }

    pub fn preview(&self, seed: u64) -> Result<Preview> {
        if !self.exposure.is_finite() {
            bail!(
                "--exposure takes a finite number of stops, got {}",
                self.exposure
            );
        }
        Ok(Preview {
            exposure: self.exposure,
            tonemap: self.tonemap,
            dither_seed: Some(seed),
        })
    }
}

/// A render's arguments, resolved.
pub struct HiArgs {
    /// The flags as parsed: read only here, by the resolving methods.
    low: RenderArgs,
    /// The scene file.
    pub scene: PathBuf,
    /// `--seed`, over the scene's.
    pub seed: Option<u64>,
    /// `-v`: log the load.
    pub verbose: bool,
    /// `--core`, as asked (a scene may need the scalar one: [`luz::render::effective_core`]).
    pub core: Core,
    /// `luz reference`: MIS forced, a disjoint seed stream, the noise floor recorded.
    pub reference: bool,
    pub load: LoadOptions,
    pub target: Option<Target>,
    pub cancel: Cancel,
}

/// Where a render writes, and how.
pub struct OutputPlan {
    /// The image, or with `--part` the part file.
    pub out: PathBuf,
    pub preview: Preview,
    /// Every file the scene read, which no output may replace.
    pub inputs: Vec<PathBuf>,
    /// `--error-map`: also `OUTPUT.error.png`.
    pub error_map: bool,
    /// The part machinery (`--part`, `--checkpoint`, `--resume`), when used.
    pub parts: Option<PartPlan>,
}

pub struct PartPlan {
    pub index: PartIndex,
    pub split: Split,
    /// `--part` was given: the accumulation is the output.
    pub is_part: bool,
    /// The accumulation file: the part file, else `OUTPUT.checkpoint.exr`.
    pub state: PathBuf,
    /// Write the state every so many seconds (and at the end).
    pub checkpoint: Option<f64>,
    /// `--resume`: the checkpoint (or incomplete part file) to continue.
    pub resume: Option<PathBuf>,
}

impl HiArgs {
    pub fn from_low_args(mut low: RenderArgs, reference: bool) -> Result<HiArgs> {
        if reference {
            force_mis(&mut low);
        }
        let target = low.outputs.target()?;
        if target.is_some() && low.part.is_some() {
            bail!(
                "--target-relmse cannot be combined with --part: an exact merge needs fixed sample ranges (render the parts with --spp)"
            );
        }
        Ok(HiArgs {
            load: load_options(&low),
            scene: low.scene.clone(),
            seed: low.seed,
            verbose: low.verbose,
            core: low.core,
            low,
            reference,
            target,
            cancel: Cancel::default(),
        })
    }

    /// The render settings for `scene` (flags over the scene's fields over the defaults).
    pub fn settings(&self, scene: &Scene) -> RenderSettings {
        let mut s = render_settings(&self.low, scene);
        s.cancel = self.cancel.clone();
        if self.reference {
            s = luz::tools::reference::reference_settings(s);
        }
        s
    }

    /// Where the render of `scene` writes.
    pub fn plan(&self, scene: &Scene, seed: u64) -> Result<OutputPlan> {
        let a = &self.low;
        if let (Some(c), Some(s)) = (a.crop, scene.crop) {
            bail!("--crop {c:?}: the scene's film is already cropped to {s:?}; give one of them");
        }
        let mut out = a
            .output
            .clone()
            .or_else(|| scene.output.clone())
            .unwrap_or_else(|| default_output(&a.scene));
        if let (Some(p), None) = (a.part, &a.output) {
            let stem = out.file_stem().unwrap_or_default().to_string_lossy();
            out = out.with_file_name(format!("{stem}.part-{}-of-{}.exr", p.index, p.count));
        }
        let mut inputs = scene.files.clone();
        inputs.push(a.scene.clone());
        let parts = if a.part.is_some() || a.checkpoint.is_some() || a.resume.is_some() {
            Some(self.part_plan(scene, &out)?)
        } else {
            None
        };
        Ok(OutputPlan {
            preview: a.outputs.preview(seed)?,
            out,
            inputs,
            error_map: a.outputs.error_map,
            parts,
        })
    }

    /// The part machinery's plan, its flags checked: `--part`, `--checkpoint`, `--resume`.
    fn part_plan(&self, scene: &Scene, out: &Path) -> Result<PartPlan> {
        let a = &self.low;
        let is_part = a.part.is_some();
        if is_part && a.spp.or(scene.spp).is_none() && a.time.is_some() {
            bail!("--part needs a sample count (--spp or the scene's film.spp), not only --time");
        }
        if a.crop.is_some() || scene.crop.is_some() {
            bail!(
                "--crop (or the scene's film crop) cannot be combined with --part, --checkpoint or --resume"
            );
        }
        if let Some(s) = a.checkpoint
            && (s.is_nan() || s < 0.0)
        {
            bail!("--checkpoint takes a number of seconds ≥ 0, got {s}");
        }
        let state = if is_part {
            out.to_path_buf()
        } else {
            let mut name = out.file_stem().unwrap_or_default().to_os_string();
            name.push(".checkpoint.exr");
            out.with_file_name(name)
        };
        Ok(PartPlan {
            index: a.part.unwrap_or(PartIndex { index: 0, count: 1 }),
            split: if is_part { a.split } else { Split::Samples },
            is_part,
            state,
            checkpoint: a.checkpoint,
            resume: a.resume.clone(),
        })
    }

    /// The attributes every image (and checkpoint) of this render carries, before the render
    /// fills in its samples, seconds and non-finite count.
    pub fn image_meta(&self, settings: &RenderSettings) -> ImageMeta {
        let mut extra = luz::output::Metadata::new();
        extra.insert("core".into(), settings.core.name().into());
        ImageMeta {
            seed: settings.seed,
            sampler: Some(settings.integrator.sampler),
            scene: Some(self.scene.clone()),
            extra,
            ..Default::default()
        }
    }

    /// Checks where a render will write before it starts (see
    /// [`luz::output::check_output`]); a path that came from the scene's `film.output` may
    /// replace only files luz wrote.
    pub fn check_outputs<P: AsRef<Path>>(&self, inputs: &[PathBuf], files: &[P]) -> Result<()> {
        let from_scene = self.low.output.is_none();
        for f in files {
            luz::output::check_output_with(f.as_ref(), inputs, from_scene)?;
        }
        Ok(())
    }
}

/// A reference always uses MIS, whatever the scene or the flags say.
fn force_mis(args: &mut RenderArgs) {
    use luz::settings::Strategy;
    if args.strategy.is_some_and(|s| s != Strategy::Mis) {
        eprintln!("luz: reference: --strategy is forced to mis");
    }
    args.strategy = Some(Strategy::Mis);
}

pub fn load_options(args: &RenderArgs) -> LoadOptions {
    LoadOptions {
        overrides: args.overrides.clone(),
        patch: scene_patch(args),
        light_sampling: args.light_sampling.clone(),
        threads: args.threads,
        defines: args.define.clone(),
        ..Default::default()
    }
}

pub fn render_settings(args: &RenderArgs, scene: &Scene) -> RenderSettings {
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
        crop: args.crop.or(scene.crop),
        time_limit: args.time,
        core: luz::render::effective_core(args.core, scene),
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
        bvh_robust: args.bvh_robust,
        aovs: args.outputs.aov.clone(),
    }
}

fn default_output(scene: &Path) -> PathBuf {
    let stem = scene.file_stem().unwrap_or_default();
    Path::new("out").join(stem).with_extension("exr")
}
