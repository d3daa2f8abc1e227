//! The TOML scene format, as serde types. Unknown fields are errors so typos never pass
//! silently; every number is checked finite after parsing (TOML allows `nan` and `inf`).
//! Scene-wide tables live here; each light, material and shape type's entry is its `Desc`, in
//! the type's own file (registered in `LightDesc`, `MaterialDesc`, `ShapeDesc`).

use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

use crate::accel::embree::BuildQuality;
use crate::lights::selection::Selection;
use crate::sampling::SamplerKind;
use crate::settings::{Heuristic, IntegratorKind, Strategy};

pub use super::shapes::ShapeDesc;
pub use super::shapes::instance::MeshDesc;
pub use crate::lights::{EmitterDesc, LightDesc};
pub use crate::materials::{ColorDesc, MaterialDesc};

#[derive(Debug, PartialEq, Serialize, Deserialize)]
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
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub world: Vec<TransformOp>,
}

/// `camera.type`: Mitsuba's sensors.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum CameraType {
    #[default]
    Perspective,
    Thinlens,
    Orthographic,
}

#[derive(Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CameraDesc {
    pub from: [f32; 3],
    pub to: [f32; 3],
    /// Default +Y; when +Y is parallel to the view, the loader picks ±Z and says so under `-v`.
    /// A degenerate `up` written in the file is an error.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub up: Option<[f32; 3]>,
    /// Vertical field of view in degrees.
    #[serde(default = "default_fov")]
    pub fov: f32,
    #[serde(default = "default_resolution")]
    pub resolution: [u32; 2],
    /// `[near, far]`: rays start on the near plane and end on the far one, distances along
    /// the view axis (Mitsuba's `near_clip`, `far_clip`); default unclipped.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub clip: Option<[f32; 2]>,
    /// `perspective` (default), `thinlens` or `orthographic` (Mitsuba's sensors).
    #[serde(rename = "type", skip_serializing_if = "Option::is_none")]
    pub kind: Option<CameraType>,
    /// `thinlens`: the aperture's radius (≥ 0; 0 is the pinhole), in scene units.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub aperture_radius: Option<f32>,
    /// `thinlens`: the distance of the plane in focus along the view axis (> 0).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub focus_distance: Option<f32>,
    /// `perspective`, `thinlens`: the principal-point offset `[x, y]` in film widths and
    /// heights (Mitsuba's `principal_point_offset_x`/`_y`): the view moves right and down.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub principal_point: Option<[f32; 2]>,
    /// `orthographic`: Mitsuba's `to_world` x and y scale `[sx, sy]` (default [1, 1]): the
    /// film spans 2·sx across and 2·sy/aspect up, centred on `from`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub scale: Option<[f32; 2]>,
}

fn default_fov() -> f32 {
    40.0
}
fn default_resolution() -> [u32; 2] {
    [256, 256]
}

#[derive(Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FilmDesc {
    #[serde(skip_serializing_if = "Option::is_none")]
    pub spp: Option<u32>,
    /// Output path, relative to the scene file; `.exr` (with a `.png` beside it) or `.png`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub output: Option<String>,
    /// Jitter samples inside the pixel (box filter); `false` samples pixel centres only.
    #[serde(default = "default_true")]
    pub jitter: bool,
    /// AOV layers written beside the beauty pass: `albedo`, `normal`, `depth`, `variance`,
    /// `samples` (see `film::aov`).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub aovs: Vec<String>,
    /// The pixel filter (`box` unless given), sampled by filter importance sampling; see
    /// `sampling::filter`.
    #[serde(default, skip_serializing_if = "FilterDesc::is_box")]
    pub filter: FilterDesc,
    /// The film's window `[x0, y0, x1, y1)` of `camera.resolution` (Mitsuba's `hdrfilm`
    /// crop): only it is sampled and written, and filters stop at its edges.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub crop: Option<[u32; 4]>,
}

/// `[film] filter = { type = "gaussian", stddev = 0.5 }`: Mitsuba 3's filters and defaults.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "lowercase", deny_unknown_fields)]
pub enum FilterDesc {
    #[default]
    Box,
    Tent {
        #[serde(default = "one")]
        radius: f32,
    },
    Gaussian {
        #[serde(default = "half")]
        stddev: f32,
    },
    Mitchell {
        #[serde(default = "third")]
        b: f32,
        #[serde(default = "third")]
        c: f32,
    },
    Lanczos {
        #[serde(default = "three")]
        lobes: u32,
    },
}

fn one() -> f32 {
    1.0
}
fn half() -> f32 {
    0.5
}
fn third() -> f32 {
    1.0 / 3.0
}
fn three() -> u32 {
    3
}

impl FilterDesc {
    pub fn is_box(&self) -> bool {
        *self == FilterDesc::Box
    }

    /// The filter it describes, checked (`field` names it in the error).
    pub fn filter(self, field: &str) -> anyhow::Result<crate::sampling::filter::PixelFilter> {
        use crate::sampling::filter::PixelFilter as F;
        let f = match self {
            FilterDesc::Box => F::Box,
            FilterDesc::Tent { radius } => F::Tent { radius },
            FilterDesc::Gaussian { stddev } => F::Gaussian { stddev },
            FilterDesc::Mitchell { b, c } => F::Mitchell { b, c },
            FilterDesc::Lanczos { lobes } => F::Lanczos { lobes },
        };
        f.check()
            .map_err(|e| anyhow::anyhow!("field `{field}`: {e}"))?;
        Ok(f)
    }
}

/// The defaults of a scene without a `[film]` table: the same as an empty `[film]` table
/// (a derived `Default` would give `jitter = false`).
impl Default for FilmDesc {
    fn default() -> Self {
        FilmDesc {
            spp: None,
            output: None,
            jitter: default_true(),
            aovs: Vec::new(),
            filter: FilterDesc::Box,
            crop: None,
        }
    }
}

#[derive(Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RenderDesc {
    #[serde(skip_serializing_if = "Option::is_none")]
    pub seed: Option<u64>,
    /// `path` (default) or `direct`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub integrator: Option<IntegratorKind>,
    /// `light`, `bsdf` or `mis` (default).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub strategy: Option<Strategy>,
    /// `power` (default) or `balance`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub heuristic: Option<Heuristic>,
    /// Maximum bounces (default 8 for `path`, 1 for `direct`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub max_depth: Option<u32>,
    /// Bounces before Russian roulette (default 3).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub rr_depth: Option<u32>,
    /// Light selection for next-event estimation: `power` (default), `uniform`, `bvh` or
    /// `oracle`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub light_selection: Option<Selection>,
    /// The samples' uniform numbers: `sobol` (default) or `independent`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub sampler: Option<SamplerKind>,
    /// How rays leave surfaces: `"scaled"` (default, ulp-scaled offsets) or a fixed distance
    /// (only to show why it fails far from the origin).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub ray_offset: Option<OffsetDesc>,
    /// Camera-relative rebasing: translate the whole scene so the camera sits at the origin,
    /// where f32 has the most precision (needed at 1e7 and beyond).
    #[serde(default)]
    pub rebase: bool,
    /// Embree BVH build quality: `low`, `medium` (default) or `high`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub bvh_quality: Option<BuildQuality>,
    /// Embree compact BVH (`RTC_SCENE_FLAG_COMPACT`): less memory, somewhat slower rays.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub bvh_compact: Option<bool>,
    /// Embree robust traversal (`RTC_SCENE_FLAG_ROBUST`, default true): watertight triangle
    /// tests. `false` is faster and Mitsuba 3's default; rays may then
    /// slip through shared edges.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub bvh_robust: Option<bool>,
}

#[derive(Debug, PartialEq, Serialize, Deserialize, Clone)]
#[serde(untagged)]
pub enum OffsetDesc {
    Named(String),
    Fixed(f32),
}

fn default_true() -> bool {
    true
}

/// One step of a transform; a list of them applies in order (first listed, first applied).
#[derive(Debug, PartialEq, Serialize, Deserialize, Clone)]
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

#[derive(Debug, PartialEq, Serialize, Deserialize, Clone)]
#[serde(untagged)]
pub enum ScaleDesc {
    Uniform(f32),
    PerAxis([f32; 3]),
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lights::LightDesc;
    use crate::materials::MaterialDesc;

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
        assert!(absent.film.aovs.is_empty());
        assert_eq!(absent.camera.fov, 40.0);
        assert_eq!(absent.camera.resolution, [256, 256]);
        assert_eq!(absent.camera.up, None);
        assert!(!absent.render.rebase);
        let s = parse(&format!(
            "{camera}[[shapes]]\ntype = \"sphere\"\n[shapes.emitter]\nemission = [1, 1, 1]\n\
             [[shapes]]\ntype = \"quad\"\n\
             [materials.d]\ntype = \"diffuse\"\n[materials.p]\ntype = \"plastic\"\n\
             [materials.g]\ntype = \"dielectric\"\n\
             [[lights]]\ntype = \"envmap\"\nfile = \"x.exr\"\n\
             [[lights]]\ntype = \"spot\"\nposition = [0, 0, 0]\nto = [0, 0, 1]\nintensity = [1, 1, 1]\n"
        ));
        // Each type's Desc prints its defaults: compare with the documented ones.
        let shapes = format!("{:?}", s.shapes);
        for want in [
            "center: [0.0, 0.0, 0.0]",
            "radius: 1.0",
            "emission_scale: 1.0",
            "two_sided: false",
            "vertices: None",
        ] {
            assert!(shapes.contains(want), "{want} not in {shapes}");
        }
        let d = format!("{:?}", s.materials["d"]);
        assert!(
            d.contains("Rgb([0.5, 0.5, 0.5])") && d.contains("two_sided: false"),
            "{d}"
        );
        let p = format!("{:?}", s.materials["p"]);
        assert!(
            p.contains("roughness: 0.1") && p.contains("ior: 1.5"),
            "{p}"
        );
        assert!(matches!(&s.materials["g"], MaterialDesc::Dielectric(_)));
        assert!(format!("{:?}", s.materials["g"]).contains("ior: 1.5"));
        let env = format!("{:?}", s.lights[0]);
        assert!(
            env.contains("scale: 1.0")
                && env.contains("table: [0, 0]")
                && env.contains("transform: []"),
            "{env}"
        );
        assert!(matches!(&s.lights[1], LightDesc::Spot(_)));
        assert!(format!("{:?}", s.lights[1]).contains("cone_angle: 30.0"));
    }
}
