//! [`LoadCtx`]: what every light's, shape's and material's `Desc::build` reads besides its own
//! parameters, and the record of every file the load opened.
//!
//! A `Desc` is one scene-file entry as serde reads it (`#[serde(deny_unknown_fields)]`): a
//! light's in `src/lights/TYPE.rs`, a material's in `src/materials/TYPE.rs`, a shape's in
//! `src/scene/shapes/TYPE.rs`, each under its parameter table. Its `build` checks the values
//! and makes the object. Any front end that fills the same `Desc` tree (the TOML file here)
//! gets the same checks and the same objects.
//!
//! Files are opened through the context ([`LoadCtx::open`], [`LoadCtx::texture`]), which
//! records each path in order: the scene hash covers exactly the files a load read.

use std::cell::{OnceCell, RefCell};
use std::path::{Path, PathBuf};
use std::sync::Arc;

use anyhow::Result;
use glam::Mat4;

use crate::image::{Texture, TextureSystem, Wrap};

/// The context of one scene load.
pub struct LoadCtx<'a> {
    /// The whole-scene transform (`world`, and with `rebase` the shift of the camera to the
    /// origin), applied after each entry's own transform.
    pub world: Mat4,
    /// The directory relative paths in the scene are resolved against.
    pub base: PathBuf,
    /// `--light-sampling SELECTOR=STRATEGY` overrides, by light name or type.
    pub light_sampling: &'a [String],
    images: OnceCell<TextureSystem>,
    files: RefCell<Vec<PathBuf>>,
}

impl<'a> LoadCtx<'a> {
    pub fn new(world: Mat4, base: &Path, light_sampling: &'a [String]) -> Self {
        LoadCtx {
            world,
            base: base.to_path_buf(),
            light_sampling,
            images: OnceCell::new(),
            files: RefCell::new(Vec::new()),
        }
    }

    /// `file` as written in the scene, resolved against the scene's directory.
    pub fn resolve(&self, file: &str) -> PathBuf {
        resolve_in(&self.base, file)
    }

    /// Resolves `file` and records it as opened; the caller reads it.
    pub fn open(&self, file: &str) -> PathBuf {
        let p = self.resolve(file);
        self.record(&p);
        p
    }

    /// Records a file the load reads (by a path already resolved).
    pub fn record(&self, path: &Path) {
        let mut files = self.files.borrow_mut();
        if !files.iter().any(|f| f == path) {
            files.push(path.to_path_buf());
        }
    }

    /// Every file recorded so far, in the order the load opened them.
    pub fn files(&self) -> Vec<PathBuf> {
        self.files.borrow().clone()
    }

    /// OpenImageIO's texture system, created on first need: a scene without images never
    /// loads OpenImageIO.
    pub fn image_system(&self) -> Result<&TextureSystem> {
        if let Some(s) = self.images.get() {
            return Ok(s);
        }
        let s = TextureSystem::new()?;
        Ok(self.images.get_or_init(|| s))
    }

    /// Whether OpenImageIO was loaded.
    pub fn images_loaded(&self) -> bool {
        self.images.get().is_some()
    }

    /// A periodic texture of the image at `path` (resolved), recorded as opened.
    pub fn texture(&self, path: &Path) -> Result<Arc<Texture>> {
        let system = self.image_system()?;
        self.record(path);
        Ok(Arc::new(system.open(
            path,
            Wrap::Periodic,
            Wrap::Periodic,
        )?))
    }

    /// The sampling strategy of one light: `--light-sampling` by name beats by type, which
    /// beats the scene file's `sampling`.
    pub fn sampling(&self, name: &str, type_name: &str, scene: &Option<String>) -> Option<String> {
        let mut choice = scene.clone();
        for want in [type_name, name] {
            for entry in self.light_sampling {
                if let Some((sel, strategy)) = entry.split_once('=')
                    && sel == want
                {
                    choice = Some(strategy.to_string());
                }
            }
        }
        choice
    }
}

/// `file` resolved against `dir` (absolute paths stay as they are).
pub fn resolve_in(dir: &Path, file: &str) -> PathBuf {
    let p = Path::new(file);
    if p.is_absolute() {
        p.to_path_buf()
    } else {
        dir.join(p)
    }
}
