//! The XML `<emitter>` plugins (`point`, `spot`, `projector`, `directional`, `constant`,
//! `envmap`; `area` is read with its shape) as luz light descriptions. `spot` and `projector`
//! follow Mitsuba 3.9.1's `spot.cpp` and `projector.cpp`: a luz spot light with Mitsuba's
//! linear falloff and projected texture, and luz's projector.
//!
//! `spot`:
//!
//! | parameter | Mitsuba default | luz |
//! |---|---|---|
//! | `intensity` | 1 (constant only) | `intensity` |
//! | `cutoff_angle` | 20° | `cone_angle` |
//! | `beam_width` | `cutoff_angle` · 3/4 | `falloff_start` |
//! | `texture` | none (must vary: bitmap, checkerboard) | `texture` |
//! | `to_world` | identity (the light at the origin, along +z) | `position`, `direction`, `up` |
//!
//! `projector`:
//!
//! | parameter | Mitsuba default | luz |
//! |---|---|---|
//! | `irradiance` | 1 (a constant or a texture) | `irradiance` |
//! | `scale` | 1 | `scale` |
//! | `fov` + `fov_axis`, or `focal_length` | `focal_length` 50 mm (diagonal) | `fov`, `fov_axis` |
//! | `to_world` | identity (along +z, image up +y) | `position`, `direction`, `up` |

use std::rc::Rc;

use anyhow::{Result, anyhow, bail};
use glam::{DMat3, DMat4, DVec3};

use super::plugins::{Cx, Plant, Range, is_rotation, matrix_op};
use super::sensors::fov_and_axis;
use super::xml::Obj;
use crate::lights::{self, LightDesc};
use crate::materials::ColorDesc;

impl Cx<'_> {
    pub(super) fn emitter(&mut self, obj: &Rc<Obj>, name: String) -> Result<LightDesc> {
        let name = Some(name);
        let light = match obj.plugin.as_str() {
            "point" => self.point(obj, name)?,
            "directional" => self.directional(obj, name)?,
            "spot" => self.spot(obj, name)?,
            "projector" => self.projector(obj, name)?,
            "constant" => LightDesc::Constant(lights::constant::Desc {
                name,
                radiance: self.constant(obj, "radiance", Range::Emitter, 1.0)?,
                sampling: None,
            }),
            "envmap" => self.envmap(obj, name)?,
            p => bail!(
                "{}: emitter \"{p}\" is not supported (luz has point, spot, projector, directional, constant, envmap, and area on shapes)",
                obj.loc
            ),
        };
        obj.finish()?;
        Ok(light)
    }

    fn point(&mut self, obj: &Obj, name: Option<String>) -> Result<LightDesc> {
        let pos = obj.vector("position")?;
        let xf = obj.transform("to_world")?;
        let position = match (pos, xf) {
            (Some(p), None) => p,
            (None, Some(m)) => m.transform_point3(DVec3::ZERO),
            (None, None) => DVec3::ZERO,
            (Some(_), Some(_)) => bail!(
                "{}: point: give `position` or `to_world`, not both",
                obj.loc
            ),
        };
        Ok(LightDesc::Point(lights::point::Desc {
            name,
            position: position.as_vec3().to_array(),
            intensity: Some(self.constant(obj, "intensity", Range::Emitter, 1.0)?),
            power: None,
        }))
    }

    fn directional(&mut self, obj: &Obj, name: Option<String>) -> Result<LightDesc> {
        let dir = obj.vector("direction")?;
        let xf = obj.transform("to_world")?;
        let direction = match (dir, xf) {
            (Some(d), None) => d,
            (None, Some(m)) => m.transform_vector3(DVec3::Z),
            (None, None) => DVec3::Z,
            (Some(_), Some(_)) => bail!(
                "{}: directional: give `direction` or `to_world`, not both",
                obj.loc
            ),
        };
        if direction.length_squared() == 0.0 {
            bail!("{}: directional: the direction has zero length", obj.loc);
        }
        Ok(LightDesc::Directional(lights::directional::Desc {
            name,
            direction: Some(direction.normalize().as_vec3().to_array()),
            from: None,
            to: None,
            irradiance: self.constant(obj, "irradiance", Range::Emitter, 1.0)?,
        }))
    }

    fn envmap(&mut self, obj: &Obj, name: Option<String>) -> Result<LightDesc> {
        let file = obj.string("filename")?.ok_or_else(|| {
            anyhow!(
                "{}: envmap needs `filename` (a `bitmap` object is not supported)",
                obj.loc
            )
        })?;
        let file = self.resolve(obj, &obj.loc, &file)?;
        let mut scale = obj.float_or("scale", 1.0)?;
        if scale.is_nan() {
            bail!("{}: envmap: `scale` is NaN", obj.loc);
        }
        if scale < 0.0 {
            let loc = obj.value("scale").map_or(obj.loc.clone(), |v| v.1.clone());
            self.warn_clamp(&loc, obj, "scale", &scale, &0.0);
            scale = 0.0;
        }
        if obj.bool_or("mis_compensation", false)? {
            bail!(
                "{}: envmap: `mis_compensation` = true is not supported",
                obj.loc
            );
        }
        let to_world = obj.transform("to_world")?.unwrap_or(DMat4::IDENTITY);
        if !is_rotation(&DMat3::from_mat4(to_world)) {
            bail!("{}: envmap: `to_world` may only rotate", obj.loc);
        }
        Ok(LightDesc::Envmap(lights::envmap::Desc {
            name,
            file,
            scale: scale as f32,
            transform: matrix_op(&to_world),
            sampling: None,
            table: [0, 0],
            texel_placement: Some(crate::lights::envmap::TexelPlacement::Mitsuba),
        }))
    }

    pub(super) fn spot(&mut self, obj: &Obj, name: Option<String>) -> Result<LightDesc> {
        let to_world = obj.transform("to_world")?.unwrap_or_default();
        if !is_rotation(&DMat3::from_mat4(to_world)) {
            bail!(
                "{}: spot: `to_world` may only rotate and translate (the falloff and the \
                 texture's frame would be distorted)",
                obj.loc
            );
        }
        let cutoff = obj.float_or("cutoff_angle", 20.0)?;
        let beam = obj.float_or("beam_width", cutoff * 0.75)?;
        if !(cutoff > 0.0 && cutoff <= 180.0) {
            bail!(
                "{}: spot: `cutoff_angle` is {cutoff}: it must be in (0, 180] degrees",
                obj.loc
            );
        }
        if !(beam >= 0.0 && beam <= cutoff) {
            bail!(
                "{}: spot: `beam_width` is {beam}: it must be in [0, cutoff_angle = {cutoff}]",
                obj.loc
            );
        }
        let texture = self.texture_opt(obj, "texture", Range::Positive)?;
        if let Some(ColorDesc::Rgb(_)) = texture {
            bail!(
                "{}: spot: `texture` must vary over the cone (a bitmap or a checkerboard), as \
                 Mitsuba requires",
                obj.loc
            );
        }
        let at = |v: DVec3| to_world.transform_vector3(v).as_vec3().to_array();
        let up = match self.plant {
            Plant::SpotUpFlip => -DVec3::Y,
            _ => DVec3::Y,
        };
        let falloff = match self.plant {
            Plant::SpotSmoothstep => lights::spot::SpotFalloff::Smoothstep,
            _ => lights::spot::SpotFalloff::Linear,
        };
        Ok(LightDesc::Spot(lights::spot::Desc {
            name,
            position: to_world.transform_point3(DVec3::ZERO).as_vec3().to_array(),
            direction: Some(at(DVec3::Z)),
            to: None,
            intensity: self.constant(obj, "intensity", Range::Emitter, 1.0)?,
            cone_angle: cutoff as f32,
            falloff_start: Some(beam as f32),
            falloff: Some(falloff),
            up: texture.is_some().then(|| at(up)),
            texture,
        }))
    }

    pub(super) fn projector(&mut self, obj: &Obj, name: Option<String>) -> Result<LightDesc> {
        let to_world = obj.transform("to_world")?.unwrap_or_default();
        if !is_rotation(&DMat3::from_mat4(to_world)) {
            bail!(
                "{}: projector: `to_world` may only rotate and translate",
                obj.loc
            );
        }
        let irradiance = self.texture(obj, "irradiance", Range::Emitter, 1.0)?;
        let mut scale = obj.float_or("scale", 1.0)?;
        if !scale.is_finite() {
            bail!("{}: projector: `scale` = {scale} is not finite", obj.loc);
        }
        if scale < 0.0 {
            let loc = obj.value("scale").map_or(obj.loc.clone(), |v| v.1.clone());
            self.warn_clamp(&loc, obj, "scale", &scale, &0.0);
            scale = 0.0;
        }
        let (fov, fov_axis) = fov_and_axis(obj)?;
        let at = |v: DVec3| to_world.transform_vector3(v).as_vec3().to_array();
        Ok(LightDesc::Projector(lights::projector::Desc {
            name,
            position: to_world.transform_point3(DVec3::ZERO).as_vec3().to_array(),
            direction: Some(at(DVec3::Z)),
            to: None,
            up: Some(at(if self.plant == Plant::ProjectorUpFlip {
                -DVec3::Y
            } else {
                DVec3::Y
            })),
            irradiance: Some(irradiance),
            scale: scale as f32,
            fov,
            fov_axis,
        }))
    }
}
