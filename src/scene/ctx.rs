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

use std::cell::{Cell, OnceCell, RefCell};
use std::path::{Path, PathBuf};
use std::sync::Arc;

use anyhow::{Context, Result};
use glam::Mat4;

use crate::image::{ImageF32, Texture, TextureSystem, Wrap};
use crate::image::{bad_texel_warning, clamp_texels, texel_warning};
use crate::lights::LightSampling;
use crate::materials::mesh_attribute::{AttributeUse, Lookup};

/// What a scene texture's texels may be (see [`LoadCtx::scene_texture`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TexelRange {
    /// [0, 1] (reflectance).
    Reflectance,
    /// ≥ 0 (emitted radiance).
    Radiance,
}

/// A loaded scene texture: through OpenImageIO, or the cleaned copy in memory.
pub enum SceneImage {
    Oiio(Arc<Texture>),
    Memory(Arc<ImageF32>),
}

/// The context of one scene load.
pub struct LoadCtx<'a> {
    /// The whole-scene transform (`world`, and with `rebase` the shift of the camera to the
    /// origin), applied after each entry's own transform.
    pub world: Mat4,
    /// The directory relative paths in the scene are resolved against.
    pub base: PathBuf,
    /// `--light-sampling SELECTOR=STRATEGY` overrides, by light name or type.
    pub light_sampling: &'a [LightSampling],
    /// Whether the integrator combines light and BSDF samples by MIS (`render.strategy =
    /// "mis"`): lights whose best sampler depends on it (the env map's compensated warp) read it.
    pub bsdf_mis: bool,
    /// The mesh attributes that the scene's materials read (by name, each once): what mesh
    /// loaders keep. Set after the materials are built.
    pub mesh_attributes: Vec<String>,
    images: OnceCell<TextureSystem>,
    files: RefCell<Vec<PathBuf>>,
    /// The mesh attributes read by the material being built (`None` outside a material).
    attribute_uses: RefCell<Option<Vec<AttributeUse>>>,
    /// The lookup that reads the value being built.
    lookup: Cell<Lookup>,
}

impl<'a> LoadCtx<'a> {
    pub fn new(world: Mat4, base: &Path, light_sampling: &'a [LightSampling]) -> Self {
        LoadCtx {
            world,
            base: base.to_path_buf(),
            light_sampling,
            bsdf_mis: true,
            mesh_attributes: Vec::new(),
            images: OnceCell::new(),
            files: RefCell::new(Vec::new()),
            attribute_uses: RefCell::new(None),
            lookup: Cell::new(Lookup::Colour),
        }
    }

    /// Runs `build` (a material's) and returns, with its result, the mesh attributes it read.
    pub fn reading_attributes<T>(&self, build: impl FnOnce() -> T) -> (T, Vec<AttributeUse>) {
        let outer = self.attribute_uses.replace(Some(Vec::new()));
        let r = build();
        let uses = self.attribute_uses.replace(outer).unwrap_or_default();
        (r, uses)
    }

    /// Runs `build` (a texture's) with its mesh attributes recorded as scalar reads.
    pub fn scalar_lookups<T>(&self, build: impl FnOnce() -> T) -> T {
        self.lookups(Lookup::Scalar, build)
    }

    /// Runs `build` (a normal map's texture) with its mesh attributes recorded as vector
    /// reads.
    pub fn vector_lookups<T>(&self, build: impl FnOnce() -> T) -> T {
        self.lookups(Lookup::Vector, build)
    }

    fn lookups<T>(&self, lookup: Lookup, build: impl FnOnce() -> T) -> T {
        let outer = self.lookup.replace(lookup);
        let r = build();
        self.lookup.set(outer);
        r
    }

    /// Records that the material being built reads the mesh attribute `name`; outside a
    /// material (a light's emission or texture) a mesh attribute is refused.
    pub fn use_mesh_attribute(&self, name: &str) -> Result<()> {
        let mut uses = self.attribute_uses.borrow_mut();
        let Some(uses) = uses.as_mut() else {
            anyhow::bail!(
                "mesh_attribute \"{name}\": mesh attributes are read by materials only, not by \
                 lights (an area light's emission integrates its texture over the mesh for its \
                 power, which luz does not do for mesh attributes)"
            );
        };
        let u = AttributeUse {
            name: name.to_string(),
            lookup: self.lookup.get(),
        };
        if !uses.contains(&u) {
            uses.push(u);
        }
        Ok(())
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

    /// A scene texture at `path` (resolved), recorded as opened. It is read whole now, so a
    /// truncated or unreadable file is an error at load, not black pixels; its bad texels are
    /// cleaned with a warning (`Reflectance`: clamped to [0, 1]; `Radiance`: negative and
    /// non-finite set to 0, as for environment maps). A clean image is served by OpenImageIO;
    /// a cleaned one from memory, since OpenImageIO's bilinear would spread a bad texel over
    /// its neighbours.
    pub fn scene_texture(&self, path: &Path, range: TexelRange) -> Result<SceneImage> {
        self.record(path);
        let mut whole = crate::image::read_image_rgb(path)?;
        let name = path.display().to_string();
        let warning = match range {
            TexelRange::Reflectance => {
                let r = clamp_texels(&mut whole, 1.0);
                texel_warning(&name, &r, "outside [0, 1] or non-finite, clamped to [0, 1]")
            }
            TexelRange::Radiance => {
                bad_texel_warning(&name, &clamp_texels(&mut whole, f32::INFINITY))
            }
        };
        match warning {
            Some(w) => {
                eprintln!("{w}");
                Ok(SceneImage::Memory(Arc::new(whole)))
            }
            None => Ok(SceneImage::Oiio(self.texture(path)?)),
        }
    }

    /// The sampling strategy of one light: `--light-sampling` by name beats by type, which
    /// beats the scene file's `sampling`. A `--light-sampling` strategy that this light type
    /// does not have is an error naming the entry and the strategies it has.
    pub fn sampling<T: clap::ValueEnum>(
        &self,
        name: &str,
        type_name: &str,
        scene: Option<T>,
    ) -> Result<Option<T>> {
        let mut choice = scene;
        for want in [type_name, name] {
            for entry in self.light_sampling.iter().filter(|e| e.selector == want) {
                let s = crate::settings::narrow(&entry.strategy).with_context(|| {
                    format!("--light-sampling `{entry}`: the strategy of a {type_name} light")
                })?;
                choice = Some(s);
            }
        }
        Ok(choice)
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
