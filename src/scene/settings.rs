//! Scene-wide settings: the camera and the whole-scene transform, BVH build options, the
//! integrator and light selection, each read from its table of the scene file and checked.

use anyhow::{Context, Result, anyhow, bail};
use glam::{Mat4, Vec3};

use super::schema::{self, CameraType, SceneFile};
use super::transform;
use crate::accel::embree::BuildOptions;
use crate::camera::{Camera, Projection};
use crate::geometry::RayOffset;
use crate::lights::selection::Selection;
use crate::settings::{IntegratorKind, PathSettings};

/// The camera, in world space, and the whole-scene transform: `world`, then (with `rebase`)
/// the shift that puts the camera at the origin, where f32 coordinates are finest. The frame
/// is checked ([`Camera::checked`]): a default `up` parallel to the view is replaced, and the
/// returned note says so (for `-v`); a degenerate frame written in the file is an error. The
/// film's memory is checked against the limit before anything is allocated.
///
/// | field | accepted |
/// |---|---|
/// | `camera.resolution` | at least 1×1, and its film within the memory limit |
/// | `camera.fov` | in (0, 180) degrees |
/// | `camera.from`, `to` | distinct points within the coordinate range (after `world`) |
/// | `camera.up` | nonzero, not parallel to the view |
/// | `camera.type` | `perspective` (default), `thinlens`, `orthographic` |
/// | `camera.aperture_radius` | `thinlens` only, required: ≥ 0 |
/// | `camera.focus_distance` | `thinlens` only, required: > 0 |
/// | `camera.principal_point` | `perspective`, `thinlens`: finite, within ±10⁶ film sizes |
/// | `camera.scale` | `orthographic` only: both > 0 (default [1, 1]) |
/// | `world` | a uniform, nonsingular scale at most 1e15 (see [`transform::check`]) |
/// | `film.spp` | at least 1 |
pub fn camera(file: &SceneFile) -> Result<(Camera, Mat4, Option<String>)> {
    let c = &file.camera;
    if c.resolution[0] == 0 || c.resolution[1] == 0 {
        bail!(
            "field `camera.resolution` must be at least 1×1, got {:?}",
            c.resolution
        );
    }
    if c.fov.is_nan() || c.fov <= 0.0 || c.fov >= 180.0 {
        bail!(
            "field `camera.fov` must be in (0, 180) degrees, got {}",
            c.fov
        );
    }
    if file.film.spp == Some(0) {
        bail!("field `film.spp` is 0: a render needs at least 1 sample per pixel");
    }
    transform::check(&file.world, "world")?;
    let mut world = transform::compose(&file.world);
    if file.render.rebase {
        world = Mat4::from_translation(-world.transform_point3(Vec3::from(c.from))) * world;
    }
    let scale = transform::uniform_scale(&world).context("field `world`")?;
    let (mut camera, note) = Camera::checked(
        world.transform_point3(Vec3::from(c.from)),
        world.transform_point3(Vec3::from(c.to)),
        c.up.map(|u| world.transform_vector3(Vec3::from(u))),
        c.fov,
        c.resolution[0],
        c.resolution[1],
    )?;
    if let Some([near, far]) = c.clip {
        if !(near > 0.0 && far > near) {
            bail!("field `camera.clip` must be [near, far] with 0 < near < far, got {near}, {far}");
        }
        camera.set_clip(near * scale, far * scale);
    }
    let (projection, shift) = projection(c, scale)?;
    camera.set_projection(projection);
    camera.set_shift(shift);
    crate::film::check_size(c.resolution[0], c.resolution[1])
        .context("field `camera.resolution`")?;
    Ok((camera, world, note))
}

/// The camera's projection (lengths times the world's `scale`) and principal-point shift,
/// each field checked and refused on the types it does not apply to.
fn projection(c: &schema::CameraDesc, scale: f32) -> Result<(Projection, glam::Vec2)> {
    let kind = c.kind.unwrap_or_default();
    let only = |field: &str, set: bool, types: &str| -> Result<()> {
        if set {
            let k = match toml::Value::try_from(kind) {
                Ok(toml::Value::String(s)) => s,
                _ => format!("{kind:?}"),
            };
            bail!("field `camera.{field}` applies to `type = {types}` only, not `{k}`");
        }
        Ok(())
    };
    let ortho = kind == CameraType::Orthographic;
    let lens = kind == CameraType::Thinlens;
    only(
        "aperture_radius",
        c.aperture_radius.is_some() && !lens,
        "\"thinlens\"",
    )?;
    only(
        "focus_distance",
        c.focus_distance.is_some() && !lens,
        "\"thinlens\"",
    )?;
    only("scale", c.scale.is_some() && !ortho, "\"orthographic\"")?;
    only(
        "principal_point",
        c.principal_point.is_some() && ortho,
        "\"perspective\" or \"thinlens\"",
    )?;
    let shift = glam::Vec2::from(c.principal_point.unwrap_or([0.0; 2]));
    if !shift.is_finite() || shift.abs().max_element() > 1e6 {
        bail!(
            "field `camera.principal_point` is {shift:?}: each offset must be within ±1e6 film sizes"
        );
    }
    let p = match kind {
        CameraType::Perspective => Projection::Perspective,
        CameraType::Thinlens => thin_lens(c, scale)?,
        CameraType::Orthographic => {
            let [sx, sy] = c.scale.unwrap_or([1.0, 1.0]);
            if !(sx > 0.0 && sy > 0.0) {
                bail!("field `camera.scale` is [{sx}, {sy}]: both must be > 0 (the view's size)");
            }
            if sx.max(sy) * scale > crate::limits::COORD_LIMIT {
                bail!(
                    "field `camera.scale` is [{sx}, {sy}]: at most {:e}",
                    crate::limits::COORD_LIMIT
                );
            }
            let aspect = c.resolution[0] as f32 / c.resolution[1] as f32;
            Projection::Orthographic {
                half: glam::Vec2::new(sx, sy / aspect) * scale,
            }
        }
    };
    Ok((p, shift))
}

/// `type = "thinlens"`: its required aperture radius (≥ 0) and focus distance (> 0).
fn thin_lens(c: &schema::CameraDesc, scale: f32) -> Result<Projection> {
    let radius = c.aperture_radius.ok_or_else(|| {
        anyhow!("field `camera.aperture_radius` is missing: `type = \"thinlens\"` needs it (0 is a pinhole)")
    })?;
    let focus = c.focus_distance.ok_or_else(|| {
        anyhow!("field `camera.focus_distance` is missing: `type = \"thinlens\"` needs it")
    })?;
    if radius.is_nan() || radius < 0.0 {
        bail!("field `camera.aperture_radius` is {radius}: it must be ≥ 0");
    }
    if focus.is_nan() || focus <= 0.0 {
        bail!("field `camera.focus_distance` is {focus}: it must be > 0");
    }
    if !(radius * scale <= crate::limits::COORD_LIMIT && radius <= 1e6 * focus) {
        bail!(
            "field `camera.aperture_radius` is {radius}: at most {:e} and 10⁶ × `focus_distance` ({focus})",
            crate::limits::COORD_LIMIT
        );
    }
    Ok(Projection::ThinLens {
        radius: radius * scale,
        focus: focus * scale,
    })
}

/// Effective BVH build options: the scene's `[render] bvh_quality` / `bvh_compact` /
/// `bvh_robust` (which `--bvh-quality` / `--bvh-compact` / `--bvh-robust` set through
/// overrides) over the caller's defaults.
pub fn build_options(r: &schema::RenderDesc, defaults: BuildOptions) -> BuildOptions {
    let mut b = defaults;
    if let Some(q) = r.bvh_quality {
        b.quality = q;
    }
    if let Some(c) = r.bvh_compact {
        b.compact = c;
    }
    if let Some(robust) = r.bvh_robust {
        b.robust = robust;
    }
    b
}

/// `render.light_selection`; `None` when the scene leaves it to the default
/// ([`crate::lights::selection::default_for`]).
pub fn light_selection(r: &schema::RenderDesc) -> Option<Selection> {
    r.light_selection
}

pub fn integrator_settings(r: &schema::RenderDesc) -> Result<(IntegratorKind, PathSettings)> {
    let kind = r.integrator.unwrap_or_default();
    let strategy = r.strategy.unwrap_or_default();
    let heuristic = r.heuristic.unwrap_or_default();
    let max_depth = match kind {
        IntegratorKind::Direct => 1,
        IntegratorKind::Path => r.max_depth.unwrap_or(8),
    };
    let rr_depth = r.rr_depth.unwrap_or(3);
    let offset = match &r.ray_offset {
        None => RayOffset::default(),
        Some(schema::OffsetDesc::Named(n)) if n == "scaled" => RayOffset::default(),
        Some(schema::OffsetDesc::Named(n)) => {
            bail!("field `render.ray_offset`: `{n}` is not `scaled` or a number")
        }
        // Offset origins must stay within Embree's range.
        Some(schema::OffsetDesc::Fixed(e)) if *e > crate::limits::COORD_LIMIT => {
            bail!(
                "field `render.ray_offset` is {e:e}: at most {:e}",
                crate::limits::COORD_LIMIT
            )
        }
        Some(schema::OffsetDesc::Fixed(e)) if *e >= 0.0 => RayOffset::Fixed(*e),
        Some(schema::OffsetDesc::Fixed(e)) => bail!("field `render.ray_offset`: {e} is negative"),
    };
    let sampler = r.sampler.unwrap_or_default();
    Ok((
        kind,
        PathSettings {
            strategy,
            heuristic,
            max_depth,
            rr_depth,
            offset,
            sampler,
        },
    ))
}
