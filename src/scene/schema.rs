//! The TOML scene format, as serde types. Unknown fields are errors so typos never pass
//! silently; every number is checked finite after parsing (TOML allows `nan` and `inf`).

use serde::Deserialize;
use std::collections::BTreeMap;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SceneFile {
    pub camera: CameraDesc,
    #[serde(default)]
    pub film: FilmDesc,
    #[serde(default)]
    pub render: RenderDesc,
    #[serde(default)]
    pub materials: BTreeMap<String, MaterialDesc>,
    /// Named meshes, loaded once and placed by `instance` shapes.
    #[serde(default)]
    pub meshes: BTreeMap<String, MeshDesc>,
    #[serde(default)]
    pub shapes: Vec<ShapeDesc>,
    #[serde(default)]
    pub lights: Vec<LightDesc>,
    /// A transform of the whole scene (shapes, lights and camera), applied after each
    /// shape's own: e.g. `world = [{ translate = [1e5, 0, 0] }]` to test precision far from
    /// the origin. Point-light irradiance scales with it; radiance does not.
    #[serde(default)]
    pub world: Vec<TransformOp>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CameraDesc {
    pub from: [f32; 3],
    pub to: [f32; 3],
    /// Default +Y; when +Y is parallel to the view, the loader picks ±Z and says so under `-v`.
    /// A degenerate `up` written in the file is an error.
    pub up: Option<[f32; 3]>,
    /// Vertical field of view in degrees.
    #[serde(default = "default_fov")]
    pub fov: f32,
    #[serde(default = "default_resolution")]
    pub resolution: [u32; 2],
}

fn default_fov() -> f32 {
    40.0
}
fn default_resolution() -> [u32; 2] {
    [256, 256]
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FilmDesc {
    pub spp: Option<u32>,
    /// Output path, relative to the scene file; `.exr` (with a `.png` beside it) or `.png`.
    pub output: Option<String>,
    /// Jitter samples inside the pixel (box filter); `false` samples pixel centres only.
    #[serde(default = "default_true")]
    pub jitter: bool,
}

/// The defaults of a scene without a `[film]` table: the same as an empty `[film]` table
/// (a derived `Default` would give `jitter = false`).
impl Default for FilmDesc {
    fn default() -> Self {
        FilmDesc {
            spp: None,
            output: None,
            jitter: default_true(),
        }
    }
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RenderDesc {
    pub seed: Option<u64>,
    /// `path` (default) or `direct`.
    pub integrator: Option<String>,
    /// `light`, `bsdf` or `mis` (default).
    pub strategy: Option<String>,
    /// `power` (default) or `balance`.
    pub heuristic: Option<String>,
    /// Maximum bounces (default 8 for `path`, 1 for `direct`).
    pub max_depth: Option<u32>,
    /// Bounces before Russian roulette (default 3).
    pub rr_depth: Option<u32>,
    /// Light selection for next-event estimation: `power` (default) or `uniform`.
    pub light_selection: Option<String>,
    /// How rays leave surfaces: `"scaled"` (default, ulp-scaled offsets) or a fixed distance
    /// (only to show why it fails far from the origin).
    pub ray_offset: Option<OffsetDesc>,
    /// Camera-relative rebasing: translate the whole scene so the camera sits at the origin,
    /// where f32 has the most precision (needed at 1e7 and beyond).
    #[serde(default)]
    pub rebase: bool,
    /// Embree BVH build quality: `low`, `medium` (default) or `high`.
    pub bvh_quality: Option<String>,
    /// Embree compact BVH (`RTC_SCENE_FLAG_COMPACT`): less memory, somewhat slower rays.
    pub bvh_compact: Option<bool>,
}

#[derive(Debug, Deserialize, Clone)]
#[serde(untagged)]
pub enum OffsetDesc {
    Named(String),
    Fixed(f32),
}

/// A named mesh (`[meshes.NAME]`): a PLY or OBJ file (all OBJ objects together), stored once
/// and placed by `instance` shapes.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MeshDesc {
    pub file: String,
    /// Applied to the mesh's own vertices (its object space), before any instance transform.
    #[serde(default)]
    pub transform: Vec<TransformOp>,
}

fn default_true() -> bool {
    true
}

/// Where a colour comes from: an RGB triple or an image file on the shape's UVs.
#[derive(Debug, Deserialize, Clone)]
#[serde(untagged)]
pub enum ColorDesc {
    Rgb([f32; 3]),
    Texture { texture: String },
}

/// A material; see `src/materials/*.rs` for each type's model and parameters.
#[derive(Debug, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
pub enum MaterialDesc {
    Diffuse {
        #[serde(default = "default_reflectance")]
        reflectance: ColorDesc,
        #[serde(default)]
        two_sided: bool,
    },
    /// GGX conductor. Fresnel from exactly one of `metal`, `eta` + `k`, `specular` (Schlick).
    Conductor {
        /// Isotropic GGX α (default 0.1); excludes `roughness_u`/`roughness_v`.
        roughness: Option<f32>,
        roughness_u: Option<f32>,
        roughness_v: Option<f32>,
        /// `"gold"`, `"silver"`, `"copper"` or `"aluminium"`.
        metal: Option<String>,
        eta: Option<[f32; 3]>,
        k: Option<[f32; 3]>,
        specular: Option<[f32; 3]>,
    },
    /// Smooth glass.
    Dielectric {
        #[serde(default = "default_ior")]
        ior: f32,
    },
    /// Diffuse base under a rough dielectric coating.
    Plastic {
        #[serde(default = "default_reflectance")]
        reflectance: ColorDesc,
        #[serde(default = "default_plastic_roughness")]
        roughness: f32,
        #[serde(default = "default_ior")]
        ior: f32,
        #[serde(default)]
        two_sided: bool,
    },
}

fn default_ior() -> f32 {
    1.5
}
fn default_plastic_roughness() -> f32 {
    0.1
}

fn default_reflectance() -> ColorDesc {
    ColorDesc::Rgb([0.5, 0.5, 0.5])
}

/// One step of a transform; a list of them applies in order (first listed, first applied).
#[derive(Debug, Deserialize, Clone)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum TransformOp {
    Translate([f32; 3]),
    /// `{ rotate = { axis = [x, y, z], angle = degrees } }`
    Rotate {
        axis: [f32; 3],
        angle: f32,
    },
    Scale(ScaleDesc),
    /// Row-major 4×4 matrix.
    Matrix([f32; 16]),
}

#[derive(Debug, Deserialize, Clone)]
#[serde(untagged)]
pub enum ScaleDesc {
    Uniform(f32),
    PerAxis([f32; 3]),
}

#[derive(Debug, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
pub enum ShapeDesc {
    /// Wavefront OBJ (with its MTL unless `material` overrides it).
    Obj {
        file: String,
        material: Option<String>,
        /// Read each MTL material's emission from `Ka` instead of `Ke` (the Cornell box of
        /// Embree's tutorials stores the light's radiance there).
        #[serde(default)]
        emission_from_ka: bool,
        #[serde(default)]
        transform: Vec<TransformOp>,
        /// Makes the shape an area light.
        emitter: Option<EmitterDesc>,
    },
    /// Stanford PLY (ASCII or binary, `.gz` too), one mesh.
    Ply {
        file: String,
        material: Option<String>,
        #[serde(default)]
        transform: Vec<TransformOp>,
        /// Makes the shape an area light.
        emitter: Option<EmitterDesc>,
    },
    /// A placement of a named mesh (`[meshes.NAME]`) through an Embree instance: the mesh's
    /// data and BVH are stored once however many instances there are.
    Instance {
        mesh: String,
        material: Option<String>,
        #[serde(default)]
        transform: Vec<TransformOp>,
    },
    Sphere {
        #[serde(default)]
        center: [f32; 3],
        #[serde(default = "default_radius")]
        radius: f32,
        material: Option<String>,
        #[serde(default)]
        transform: Vec<TransformOp>,
        /// Makes the shape an area light.
        emitter: Option<EmitterDesc>,
    },
    /// A planar quad: `vertices` in order around it, default the rectangle [-1,1]² at z = 0
    /// facing +z (Mitsuba's `rectangle`).
    Quad {
        vertices: Option<[[f32; 3]; 4]>,
        material: Option<String>,
        #[serde(default)]
        transform: Vec<TransformOp>,
        /// Makes the shape an area light.
        emitter: Option<EmitterDesc>,
    },
}

/// What makes a shape an area light: `[shapes.emitter]` below the shape.
#[derive(Debug, Deserialize, Clone)]
#[serde(deny_unknown_fields)]
pub struct EmitterDesc {
    /// Emitted radiance: RGB, or `{ texture = "file" }` on the shape's UVs.
    pub emission: ColorDesc,
    /// Multiplies the emission (handy with textures).
    #[serde(default = "default_one")]
    pub emission_scale: f32,
    /// Emit from both faces (default: the side the normal points to).
    #[serde(default)]
    pub two_sided: bool,
    /// The light's name for `--light-sampling NAME=STRATEGY`.
    pub name: Option<String>,
    /// Sampling strategy (spheres: `solid_angle` (default) or `area`; meshes: `area`).
    pub sampling: Option<String>,
}

fn default_one() -> f32 {
    1.0
}

fn default_radius() -> f32 {
    1.0
}

#[derive(Debug, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
pub enum LightDesc {
    Point {
        name: Option<String>,
        position: [f32; 3],
        intensity: Option<[f32; 3]>,
        power: Option<[f32; 3]>,
    },
    Spot {
        name: Option<String>,
        position: [f32; 3],
        direction: Option<[f32; 3]>,
        to: Option<[f32; 3]>,
        intensity: [f32; 3],
        #[serde(default = "default_cone")]
        cone_angle: f32,
        falloff_start: Option<f32>,
    },
    Directional {
        name: Option<String>,
        /// Direction the light travels; or `from`/`to`.
        direction: Option<[f32; 3]>,
        from: Option<[f32; 3]>,
        to: Option<[f32; 3]>,
        /// Irradiance on a surface facing the light (W/m²).
        irradiance: [f32; 3],
    },
    /// Equirectangular environment map (any format OpenImageIO reads).
    Envmap {
        name: Option<String>,
        file: String,
        #[serde(default = "default_one")]
        scale: f32,
        /// Rotation from the map's frame to the world (only rotations are meaningful).
        #[serde(default)]
        transform: Vec<TransformOp>,
        /// `importance` (default), `cosine` or `uniform`.
        sampling: Option<String>,
        /// Importance-table resolution (0: min(w, 512) × min(h, 256)).
        #[serde(default)]
        table: [u32; 2],
    },
    /// Constant radiance from every direction at infinity.
    Constant {
        name: Option<String>,
        radiance: [f32; 3],
        /// `uniform` (default) or `cosine`.
        sampling: Option<String>,
    },
    Line {
        name: Option<String>,
        p0: [f32; 3],
        p1: [f32; 3],
        /// Intensity per unit length, W/(sr·m), emitted isotropically.
        intensity: [f32; 3],
        sampling: Option<String>,
    },
}

fn default_cone() -> f32 {
    30.0
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(text: &str) -> SceneFile {
        toml::from_str(text).unwrap_or_else(|e| panic!("{text}: {e}"))
    }

    /// Every table with defaults gives the same values whether it is absent or present and
    /// empty (the class of the `[film] jitter` bug), and the documented defaults hold.
    #[test]
    fn documented_defaults_hold_with_and_without_their_table() {
        let camera = "[camera]\nfrom = [0, 0, 5]\nto = [0, 0, 0]\n";
        let absent = parse(camera);
        let empty = parse(&format!(
            "{camera}[film]\n[render]\n[materials]\n[meshes]\n"
        ));
        assert_eq!(format!("{:?}", absent.film), format!("{:?}", empty.film));
        assert_eq!(
            format!("{:?}", absent.render),
            format!("{:?}", empty.render)
        );
        assert!(absent.film.jitter, "README: jitter defaults to on");
        assert_eq!(absent.film.spp, None);
        assert_eq!(absent.camera.fov, 40.0);
        assert_eq!(absent.camera.resolution, [256, 256]);
        assert_eq!(absent.camera.up, None);
        assert!(!absent.render.rebase);
        let shapes = parse(&format!(
            "{camera}[[shapes]]\ntype = \"sphere\"\n[shapes.emitter]\nemission = [1, 1, 1]\n\
             [[shapes]]\ntype = \"quad\"\n\
             [materials.d]\ntype = \"diffuse\"\n[materials.p]\ntype = \"plastic\"\n\
             [materials.g]\ntype = \"dielectric\"\n\
             [[lights]]\ntype = \"envmap\"\nfile = \"x.exr\"\n\
             [[lights]]\ntype = \"spot\"\nposition = [0, 0, 0]\nto = [0, 0, 1]\nintensity = [1, 1, 1]\n"
        ));
        match &shapes.shapes[0] {
            ShapeDesc::Sphere {
                center,
                radius,
                emitter: Some(e),
                ..
            } => {
                assert_eq!((*center, *radius), ([0.0; 3], 1.0));
                assert_eq!(e.emission_scale, 1.0);
                assert!(!e.two_sided);
            }
            s => panic!("{s:?}"),
        }
        assert!(matches!(
            &shapes.shapes[1],
            ShapeDesc::Quad { vertices: None, .. }
        ));
        match &shapes.materials["d"] {
            MaterialDesc::Diffuse {
                reflectance: ColorDesc::Rgb(r),
                two_sided,
            } => {
                assert_eq!((*r, *two_sided), ([0.5; 3], false));
            }
            m => panic!("{m:?}"),
        }
        match &shapes.materials["p"] {
            MaterialDesc::Plastic {
                reflectance: ColorDesc::Rgb(r),
                roughness,
                ior,
                ..
            } => {
                assert_eq!((*r, *roughness, *ior), ([0.5; 3], 0.1, 1.5));
            }
            m => panic!("{m:?}"),
        }
        assert!(matches!(&shapes.materials["g"], MaterialDesc::Dielectric { ior } if *ior == 1.5));
        match &shapes.lights[0] {
            LightDesc::Envmap {
                scale,
                table,
                transform,
                ..
            } => {
                assert_eq!((*scale, *table, transform.len()), (1.0, [0, 0], 0));
            }
            l => panic!("{l:?}"),
        }
        assert!(
            matches!(&shapes.lights[1], LightDesc::Spot { cone_angle, .. } if *cone_angle == 30.0)
        );
    }
}
