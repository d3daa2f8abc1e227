//! `luz check`: the stiff and extreme cases as one table. Each case renders a small scene from
//! `scenes/stiff/` (or asks a light directly) and compares a measured quantity with an expected
//! value (analytic, or an unperturbed render) within a stated bound: a multiple of the
//! estimator's own standard error at a fixed seed, or a floating-point bound. Any non-finite
//! pixel or dropped non-finite sample fails the case.

mod camera;
mod degenerate;
mod emitters;
mod envmaps;
mod far;
mod hits;
mod spheres;
mod spherical;

use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use glam::DVec3;

use crate::accel::embree::BuildOptions;
use crate::film::Film;
use crate::render::{RenderSettings, render};
use crate::scene::{LoadOptions, Scene};
use crate::settings::Core;

/// One row of the table.
#[derive(Clone, Debug)]
pub struct Outcome {
    pub case: String,
    pub quantity: String,
    pub expected: f64,
    pub measured: f64,
    /// Allowed |measured − expected|.
    pub tolerance: f64,
    /// Where the tolerance comes from.
    pub bound: String,
    /// Non-finite pixels plus dropped non-finite samples.
    pub nonfinite: u64,
    pub pass: bool,
}

impl Outcome {
    pub fn new(
        case: &str,
        quantity: &str,
        expected: f64,
        measured: f64,
        tolerance: f64,
        bound: &str,
        nonfinite: u64,
    ) -> Self {
        let pass =
            measured.is_finite() && nonfinite == 0 && (measured - expected).abs() <= tolerance;
        Outcome {
            case: case.into(),
            quantity: quantity.into(),
            expected,
            measured,
            tolerance,
            bound: bound.into(),
            nonfinite,
            pass,
        }
    }

    /// Relative error (absolute when the expected value is 0).
    pub fn rel_error(&self) -> f64 {
        let d = (self.measured - self.expected).abs();
        if self.expected == 0.0 {
            d
        } else {
            d / self.expected.abs()
        }
    }
}

/// Where the cases find their scenes and data.
#[derive(Clone, Debug)]
pub struct CheckContext {
    /// `scenes/stiff` of the checkout.
    pub scenes: PathBuf,
    /// `LUZ_SHARED_DATA` (default `../shared/data`), if present.
    pub shared_data: Option<PathBuf>,
    /// Folder for files the cases generate.
    pub scratch: PathBuf,
    /// The render core every case renders with (`luz check --core`).
    pub core: Core,
    /// Embree build options of every scene the cases load (`luz check --bvh-robust`).
    pub build: BuildOptions,
}

impl CheckContext {
    pub fn new(repo: &Path) -> Self {
        // Absolute, so that paths handed to scenes resolve the same from any folder.
        let repo = repo.canonicalize().unwrap_or_else(|_| repo.to_path_buf());
        let shared = std::env::var_os("LUZ_SHARED_DATA")
            .map(PathBuf::from)
            .unwrap_or_else(|| repo.join("../shared/data"));
        let shared = shared.canonicalize().unwrap_or(shared);
        let scratch = std::env::temp_dir().join(format!("luz-check-{}", std::process::id()));
        CheckContext {
            scenes: repo.join("scenes/stiff"),
            shared_data: shared.is_dir().then_some(shared),
            scratch,
            core: Core::Scalar,
            build: BuildOptions::default(),
        }
    }

    pub fn load(&self, file: &str, overrides: &[String]) -> Result<Scene> {
        self.load_path(&self.scenes.join(file), overrides)
    }

    /// Loads any scene file with the context's build options.
    pub fn load_path(&self, path: &Path, overrides: &[String]) -> Result<Scene> {
        let opts = LoadOptions {
            overrides: overrides.to_vec(),
            build: self.build,
            ..Default::default()
        };
        Scene::load(path, &opts)
    }

    /// Renders with the scene's integrator at a fixed seed, in the context's core.
    pub fn render(&self, scene: &Scene, spp: u32, seed: u64) -> Result<Film> {
        let settings = RenderSettings {
            spp,
            seed,
            integrator: scene.integrator,
            core: self.core,
            ..Default::default()
        };
        Ok(render(scene, &settings)?.film)
    }
}

/// Non-finite pixels plus the samples the film dropped as non-finite.
pub fn nonfinite(film: &Film) -> u64 {
    let bad = (0..film.sum.len())
        .filter(|&i| !film.mean(i).is_finite())
        .count() as u64;
    bad + film.nonfinite
}

/// Luminance-free average of a pixel's RGB mean and of its standard error.
pub fn pixel(film: &Film, x: u32, y: u32) -> (f64, f64) {
    let i = film.index(x, y);
    let avg = |v: DVec3| (v.x + v.y + v.z) / 3.0;
    (avg(film.mean(i)), avg(film.std_error(i)))
}

/// Mean over all pixels and channels, and its standard error (channels taken as independent).
pub fn image_mean(film: &Film) -> (f64, f64) {
    let (m, se) = film.mean_and_se();
    (m.element_sum() / 3.0, (se * se).element_sum().sqrt() / 3.0)
}

/// A case group: runs its cases and returns their rows.
pub type Group = fn(&CheckContext) -> Result<Vec<Outcome>>;

pub fn groups() -> Vec<(&'static str, Group)> {
    vec![
        ("spheres", spheres::run as Group),
        ("emitters", emitters::run as Group),
        ("camera", camera::run as Group),
        ("far", far::run as Group),
        ("hits", hits::run as Group),
        ("envmaps", envmaps::run as Group),
        ("degenerate", degenerate::run as Group),
        ("spherical", spherical::run as Group),
    ]
}

/// Runs every group whose name contains `filter` (all with an empty filter).
pub fn run_all(ctx: &CheckContext, filter: &str) -> Result<Vec<Outcome>> {
    std::fs::create_dir_all(&ctx.scratch)
        .with_context(|| format!("creating {}", ctx.scratch.display()))?;
    let mut out = Vec::new();
    for (name, group) in groups() {
        if name.contains(filter) {
            out.extend(group(ctx).with_context(|| format!("check group `{name}`"))?);
        }
    }
    Ok(out)
}

pub fn table(rows: &[Outcome]) -> String {
    let mut s = format!(
        "{:<40} {:<38} {:>13} {:>13} {:>9} {:>9} {:>5}  bound\n",
        "case", "quantity", "expected", "measured", "rel.err", "nonfinite", "pass"
    );
    for r in rows {
        s += &format!(
            "{:<40} {:<38} {:>13.6e} {:>13.6e} {:>9.2e} {:>9} {:>5}  {}\n",
            r.case,
            r.quantity,
            r.expected,
            r.measured,
            r.rel_error(),
            r.nonfinite,
            if r.pass { "ok" } else { "FAIL" },
            r.bound
        );
    }
    let failed = rows.iter().filter(|r| !r.pass).count();
    s += &format!("{} passed, {} failed\n", rows.len() - failed, failed);
    s
}
