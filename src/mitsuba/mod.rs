//! Mitsuba 3 XML scenes: `luz render scene.xml` (with `-D name=value` for `$name`
//! parameters). [`xml`] parses the document as Mitsuba's parser does, [`plugins`] interprets
//! each plugin with Mitsuba 3.9.1's parameters and defaults (refusing what luz does not
//! support, with file and line) into the scene description a TOML file deserialises into,
//! [`spectrum`] converts spectra to RGB as Mitsuba's RGB variants do, and [`to_toml`]
//! writes the description as a TOML scene (`luz convert`). The one loader
//! then builds it. The supported plugins and parameters are listed in the README.

mod bsdfs;
mod emitters;
mod instances;
pub mod plugins;
mod sensors;
mod shapes;
pub mod spectrum;
pub mod to_toml;
pub mod xml;

use std::path::Path;

use anyhow::{Context, Result};

pub use plugins::Plant;

use crate::scene::{LoadOptions, Scene};

/// Loads a Mitsuba XML scene; `plant` is a deliberate defect for the render-test harness
/// ([`Plant::None`] otherwise).
pub fn load(path: &Path, opts: &LoadOptions, plant: Plant) -> Result<Scene> {
    let mi = convert(path, opts, plant)?;
    let mut scene = Scene::from_desc(path, mi.file, &mi.files, opts)
        .with_context(|| format!("in scene file {}", path.display()))?;
    scene.log.extend(mi.log);
    scene.log.extend(mi.warnings);
    Ok(scene)
}

/// Reads a Mitsuba XML scene into luz's scene description (nothing is built yet).
pub fn convert(path: &Path, opts: &LoadOptions, plant: Plant) -> Result<plugins::MiScene> {
    if !opts.overrides.is_empty() || !opts.patch.is_empty() {
        anyhow::bail!(
            "--set, and the flags that set scene fields ({}), apply to TOML scenes only; pass parameters of an XML scene with -D name=value",
            crate::scene::ScenePatch::FLAGS
        );
    }
    let doc = xml::parse_file(path, &opts.defines)?;
    let base = path.parent().unwrap_or(Path::new("."));
    plugins::interpret(&doc, base, plant)
        .with_context(|| format!("in scene file {}", path.display()))
}
