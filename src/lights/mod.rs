//! Light sources behind one interface: sampling (`sample_li`), density (`pdf_li`), emission
//! (`l` on surfaces, `le` for escaping rays) and power (`phi`), kept apart as in pbrt-v4 so that
//! the integrator can weight strategies with MIS.

pub mod area;
pub mod bvh;
pub mod constant;
pub mod directional;
pub mod envmap;
pub mod envmap_product;
pub mod envmap_table;
pub mod envmap_warp;
pub mod goniometric;
pub mod line;
pub mod point;
pub mod projector;
pub mod selection;
pub mod shape;
pub mod sphere;
pub mod spot;
pub mod strategy;

use anyhow::Result;
use glam::{Vec2, Vec3};
use serde::{Deserialize, Serialize};

use crate::geometry::{Rgb, luminance};
use crate::scene::LoadCtx;
pub use area::{AreaLight, AreaSampling, EmissionTexture, EmitterDesc, EmitterSampling};
pub use bvh::{LightBounds, LightBvh};
pub use constant::ConstantEnv;
pub use directional::DirectionalLight;
pub use envmap::{EnvMap, EnvSampling, EnvSource, EnvTable};
pub use goniometric::GoniometricLight;
pub use line::{LineLight, LineSampling};
pub use point::PointLight;
pub use projector::ProjectorLight;
pub use shape::{ShapeLight, ShapeSampling};
pub use sphere::{SphereLight, SphereSampling};
pub use spot::{SpotFalloff, SpotLight};
pub use strategy::{LightSampling, LightStrategy};

/// Where light arrives: the shading point and its normal (zero for a point in free space).
/// Deliberately not the whole hit record, so lights can be tested without a scene.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LightSampleContext {
    pub p: Vec3,
    pub n: Vec3,
}

/// One light sample. `pdf` is in solid angle at `ctx.p` (1 for delta lights, which set
/// `delta`); `radiance` is the incident radiance along `-wi` before visibility.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LightSample {
    pub radiance: Rgb,
    pub wi: Vec3,
    pub pdf: f32,
    /// Distance to the sampled point (infinity for lights at infinity).
    pub dist: f32,
    /// The sampled point on the emitter and its normal, for shadow-ray end offsets.
    pub p_light: Vec3,
    pub n_light: Vec3,
    pub delta: bool,
}

/// Unit direction, distance and squared distance from `from` to `to`, in f64 where it matters
/// (for 1e30 W/sr at tiny distances the square of an f32 distance overflows); `None` when the
/// points coincide.
pub fn towards(from: Vec3, to: Vec3) -> Option<(Vec3, f64, f64)> {
    let d = (to - from).as_dvec3();
    let d2 = d.length_squared();
    if d2 == 0.0 {
        return None;
    }
    let dist = d2.sqrt();
    Some(((d / dist).as_vec3(), dist, d2))
}

/// A light aimed along an axis (spot, projector): its position after `cx.world`, and its axis
/// from exactly one of `direction` and `to` (a point on it), also after `cx.world`.
pub(crate) fn placed_axis(
    cx: &LoadCtx,
    position: [f32; 3],
    direction: Option<[f32; 3]>,
    to: Option<[f32; 3]>,
    what: &str,
) -> Result<(Vec3, Vec3)> {
    let position = cx.world.transform_point3(Vec3::from(position));
    let axis = match (direction, to) {
        (Some(d), None) => cx.world.transform_vector3(Vec3::from(d)),
        (None, Some(t)) => cx.world.transform_point3(Vec3::from(t)) - position,
        _ => anyhow::bail!("{what} takes exactly one of `direction` and `to`"),
    };
    Ok((position, axis))
}

impl LightSample {
    /// The sample of a point emitter at `p_light` seen from `p`: radiance I(ω)/d², with the
    /// intensity `intensity(ω)` along ω = the direction from the light to `p`, and d² in f64
    /// (see [`towards`]). `None` when the points coincide or no intensity leaves towards `p`.
    pub fn from_point_emitter(
        p: Vec3,
        p_light: Vec3,
        intensity: impl FnOnce(Vec3) -> Rgb,
    ) -> Option<Self> {
        let (wi, dist, d2) = towards(p, p_light)?;
        let i = intensity(-wi);
        if i == Rgb::ZERO {
            return None;
        }
        Some(LightSample {
            radiance: (i.as_dvec3() / d2).as_vec3(),
            wi,
            pdf: 1.0,
            dist: dist as f32,
            p_light,
            n_light: Vec3::ZERO,
            delta: true,
        })
    }

    /// A sample of a light at infinity in direction `wi` (the shadow ray must escape).
    pub fn at_infinity(ctx: &LightSampleContext, radiance: Rgb, wi: Vec3, pdf: f32) -> Self {
        LightSample {
            radiance,
            wi,
            pdf,
            dist: f32::INFINITY,
            p_light: ctx.p + wi * 1e30,
            n_light: -wi,
            delta: false,
        }
    }
}

/// Where a ray met an emitter: lights with a surface need it for their pdf (a mesh light cannot
/// find its triangle from a direction alone).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EmitterHit {
    pub p: Vec3,
    pub n: Vec3,
    pub prim: u32,
}

/// Bounding sphere of the scene: infinite and directional lights need it for their power.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SceneSphere {
    pub center: Vec3,
    pub radius: f32,
}

/// What every light type's scene-file `Desc` (one `[[lights]]` entry, in the type's file)
/// provides to the loader.
pub trait BuildLight {
    /// The light's `name` (for `--light-sampling NAME=…`), if the entry gives one.
    fn name(&self) -> Option<&str>;
    /// Image files the light reads, as written in the scene (the loader's plan loads
    /// OpenImageIO only when some entry has one).
    fn images(&self) -> Vec<&str> {
        Vec::new()
    }
    /// Checks the parameters and makes the light; `name` is its resolved name (the entry's,
    /// else `lights[i]`). Errors name the field; the loader prefixes the entry.
    fn build(&self, cx: &LoadCtx, name: &str) -> Result<Light>;
}

/// Registers light types for `[[lights]]`: `"type" => Variant(module)` makes `type = "type"`
/// read `module::Desc`.
macro_rules! light_descs {
    ($($tag:literal => $variant:ident($module:ident)),* $(,)?) => {
        /// One `[[lights]]` entry: `type` selects the light's `Desc`.
        #[derive(Debug, PartialEq, Serialize, Deserialize)]
        #[serde(tag = "type")]
        pub enum LightDesc {
            $(#[serde(rename = $tag)] $variant($module::Desc),)*
        }

        impl LightDesc {
            /// The `type` of the entry, as written in the scene file.
            pub fn type_name(&self) -> &'static str {
                match self { $(Self::$variant(_) => $tag,)* }
            }

            /// The entry's parameters.
            pub fn desc(&self) -> &dyn BuildLight {
                match self { $(Self::$variant(d) => d,)* }
            }
        }
    };
}

light_descs! {
    "point" => Point(point),
    "spot" => Spot(spot),
    "directional" => Directional(directional),
    "envmap" => Envmap(envmap),
    "constant" => Constant(constant),
    "line" => Line(line),
    "goniometric" => Goniometric(goniometric),
    "projector" => Projector(projector),
}

/// What kind of source a light is (pbrt-v4's `LightType`): it decides which estimators can
/// find it. Delta kinds are reached only by light sampling (pdf 1 with the delta flag, `pdf_li`
/// 0, no MIS weight); area lights are hit by rays; infinite lights by rays that escape.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LightKind {
    /// Emits from one point (point, spot, goniometric, projector).
    DeltaPosition,
    /// Emits along one direction from infinity (directional).
    DeltaDirection,
    /// Emits from a segment of zero area (line).
    DeltaLine,
    /// Emits from a surface that rays can hit (area, sphere).
    Area,
    /// Surrounds the scene at infinity (envmap, constant).
    Infinite,
}

impl LightKind {
    /// No ray can hit the light: its samples carry pdf 1 and the delta flag.
    pub fn is_delta(self) -> bool {
        matches!(
            self,
            LightKind::DeltaPosition | LightKind::DeltaDirection | LightKind::DeltaLine
        )
    }

    /// Escaping rays reach the light (`le`), and its samples have `dist` = ∞.
    pub fn is_infinite(self) -> bool {
        self == LightKind::Infinite
    }
}

/// The interface of every light: sampling, density and emission kept apart, so that the
/// integrator can weight strategies with MIS. Each light implements it in its own file.
pub trait LightSource {
    /// The light's type as `-v` and `--light-sampling TYPE=…` name it.
    const TYPE_NAME: &'static str;
    const KIND: LightKind;

    /// Samples a direction towards the light from `ctx`; `None` when the light cannot
    /// contribute (behind it, zero radiance).
    fn sample_li(&self, ctx: &LightSampleContext, u: Vec2) -> Option<LightSample>;

    /// Solid-angle density with which `sample_li` would return `wi`. Delta lights keep this
    /// default, 0: no queried direction has a density (their samples carry the delta flag).
    fn pdf_li(&self, _ctx: &LightSampleContext, _wi: Vec3, _hit: Option<&EmitterHit>) -> f32 {
        debug_assert!(
            Self::KIND.is_delta(),
            "{} must give its pdf_li",
            Self::TYPE_NAME
        );
        0.0
    }

    /// RGB power Φ (W).
    fn phi(&self, sphere: &SceneSphere) -> Rgb;

    /// Radiance emitted at the surface point `hit` towards `w` (pointing away from the
    /// surface); 0 for lights without a surface.
    fn l(&self, _hit: &EmitterHit, _w: Vec3) -> Rgb {
        Rgb::ZERO
    }

    /// Radiance of a ray escaping the scene in world direction `dir`; 0 for lights not at
    /// infinity (the directional light is a delta: no ray finds it).
    fn le(&self, _dir: Vec3) -> Rgb {
        Rgb::ZERO
    }

    /// The sampling strategy in use, by its scene name (`delta` for delta lights, which have
    /// no choice).
    fn strategy_name(&self) -> &'static str {
        "delta"
    }

    /// What loading built for the light's sampling, for its `-v` line (e.g. a table).
    fn built(&self) -> String {
        String::new()
    }

    /// Where and how the light emits, for the light BVH; `None` for lights at infinity
    /// (and the directional light), which are chosen beside the tree.
    fn bounds(&self) -> Option<LightBounds> {
        None
    }
}

/// Declares `Light`, the enum of every light type, with its dispatch over [`LightSource`]: a
/// new light is one line here plus its own file.
macro_rules! lights {
    ($($variant:ident($ty:ty)),* $(,)?) => {
        /// Every light of luz; dispatched to its type's [`LightSource`] impl.
        #[derive(Clone, Debug)]
        pub enum Light {
            $($variant($ty),)*
        }

        $(impl From<$ty> for Light {
            fn from(l: $ty) -> Self {
                Light::$variant(l)
            }
        })*

        impl Light {
            /// See [`LightSource::sample_li`].
            pub fn sample_li(&self, ctx: &LightSampleContext, u: Vec2) -> Option<LightSample> {
                match self { $(Light::$variant(l) => l.sample_li(ctx, u),)* }
            }

            /// See [`LightSource::pdf_li`].
            pub fn pdf_li(
                &self,
                ctx: &LightSampleContext,
                wi: Vec3,
                hit: Option<&EmitterHit>,
            ) -> f32 {
                match self { $(Light::$variant(l) => l.pdf_li(ctx, wi, hit),)* }
            }

            /// See [`LightSource::phi`].
            pub fn phi_rgb(&self, sphere: &SceneSphere) -> Rgb {
                match self { $(Light::$variant(l) => l.phi(sphere),)* }
            }

            /// See [`LightSource::l`].
            pub fn l(&self, hit: &EmitterHit, w: Vec3) -> Rgb {
                match self { $(Light::$variant(l) => l.l(hit, w),)* }
            }

            /// See [`LightSource::le`].
            pub fn le(&self, dir: Vec3) -> Rgb {
                match self { $(Light::$variant(l) => l.le(dir),)* }
            }

            /// See [`LightSource::strategy_name`].
            pub fn strategy_name(&self) -> &'static str {
                match self { $(Light::$variant(l) => l.strategy_name(),)* }
            }

            /// See [`LightSource::bounds`].
            pub fn bounds(&self) -> Option<LightBounds> {
                match self { $(Light::$variant(l) => l.bounds(),)* }
            }

            /// See [`LightSource::built`].
            pub fn built(&self) -> String {
                match self { $(Light::$variant(l) => l.built(),)* }
            }

            pub fn kind(&self) -> LightKind {
                match self { $(Light::$variant(_) => <$ty as LightSource>::KIND,)* }
            }

            pub fn type_name(&self) -> &'static str {
                match self { $(Light::$variant(_) => <$ty as LightSource>::TYPE_NAME,)* }
            }
        }
    };
}

lights! {
    Point(PointLight),
    Sphere(SphereLight),
    Spot(SpotLight),
    Directional(DirectionalLight),
    Line(LineLight),
    Area(AreaLight),
    Shape(ShapeLight),
    EnvMap(EnvMap),
    Constant(ConstantEnv),
    Goniometric(GoniometricLight),
    Projector(ProjectorLight),
}

impl Light {
    /// Scalar power: luminance of the RGB power (used for power-based selection).
    pub fn phi(&self, sphere: &SceneSphere) -> f32 {
        luminance(self.phi_rgb(sphere))
    }
}
