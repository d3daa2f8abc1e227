//! Checks of a parsed scene file that need nothing but the file: value ranges of every type's
//! parameters, each named by its field. One function per kind of description, so that each
//! type's own description (`Desc`) can call its own.
//!
//! | what | accepted | why |
//! |---|---|---|
//! | reflectance (`diffuse`, `plastic`) | each channel in [0, 1] | more than 1 creates energy; less than 0 gives negative pixels |
//! | emission, intensity, power, irradiance, radiance, `emission_scale`, env `scale` | ≥ 0 | negative light gives negative pixels |
//! | `rotate.axis` | nonzero | a zero axis has no direction (NaN matrix: the shape vanishes) |
//! | `scale`, `matrix` | nonsingular | a shape of zero volume vanishes |
//! | spot `cone_angle` | (0, 180]; `falloff_start` in [0, cone_angle] | outside, the cone was clamped silently |
//! | env `table` | each side ≤ 65536 and within the memory limit | the table is allocated before it is filled |
//! | `render.ray_offset` | ≤ 1e15 | offset origins must stay in Embree's range |

use anyhow::{Context, Result, bail};
use glam::{Mat3, Vec3};

use super::schema::{
    ColorDesc, EmitterDesc, LightDesc, MaterialDesc, OffsetDesc, SceneFile, ShapeDesc, TransformOp,
};
use super::transform;
use crate::limits::{COORD_LIMIT, check_claim};

/// Runs every per-type check of the file, naming the first failure by its field.
pub fn check_file(file: &SceneFile) -> Result<()> {
    if file.film.spp == Some(0) {
        bail!("field `film.spp` is 0: a render needs at least 1 sample per pixel");
    }
    for (name, m) in &file.materials {
        check_material(m).with_context(|| format!("in material `{name}`"))?;
    }
    transforms(&file.world, "world")?;
    for (name, m) in &file.meshes {
        transforms(&m.transform, &format!("meshes.{name}.transform"))?;
    }
    for (i, s) in file.shapes.iter().enumerate() {
        check_shape(s).with_context(|| format!("in shapes[{i}]"))?;
    }
    for (i, l) in file.lights.iter().enumerate() {
        check_light(l).with_context(|| format!("in lights[{i}]"))?;
    }
    if let Some(OffsetDesc::Fixed(e)) = &file.render.ray_offset
        && *e > COORD_LIMIT
    {
        bail!("field `render.ray_offset` is {e}: at most {COORD_LIMIT:e}");
    }
    Ok(())
}

/// A reflectance in [0, 1] per channel.
pub fn reflectance(field: &str, c: &ColorDesc) -> Result<()> {
    if let ColorDesc::Rgb(v) = c
        && v.iter().any(|x| !(0.0..=1.0).contains(x))
    {
        bail!("field `{field}` is {v:?}: a reflectance must be in [0, 1] per channel");
    }
    Ok(())
}

/// A non-negative emitted quantity (radiance, intensity, power, irradiance).
pub fn emission(field: &str, v: &[f32; 3]) -> Result<()> {
    if v.iter().any(|x| !(x.is_finite() && *x >= 0.0)) {
        bail!("field `{field}` is {v:?}: emitted light must be ≥ 0 per channel");
    }
    Ok(())
}

/// A non-negative finite scale factor.
pub fn non_negative(field: &str, v: f32) -> Result<()> {
    if !(v.is_finite() && v >= 0.0) {
        bail!("field `{field}` is {v}: it must be ≥ 0");
    }
    Ok(())
}

pub fn check_material(m: &MaterialDesc) -> Result<()> {
    match m {
        MaterialDesc::Diffuse { reflectance: r, .. }
        | MaterialDesc::Plastic { reflectance: r, .. } => reflectance("reflectance", r),
        MaterialDesc::Conductor { .. } | MaterialDesc::Dielectric { .. } => Ok(()),
    }
}

pub fn check_emitter(e: &EmitterDesc) -> Result<()> {
    non_negative("emitter.emission_scale", e.emission_scale)?;
    if let ColorDesc::Rgb(c) = &e.emission {
        emission("emitter.emission", c)?;
        // The radiance is their product, in f32.
        if c.iter().any(|x| !(x * e.emission_scale).is_finite()) {
            bail!(
                "fields `emitter.emission` {c:?} × `emission_scale` {} overflow f32",
                e.emission_scale
            );
        }
    }
    Ok(())
}

pub fn check_shape(s: &ShapeDesc) -> Result<()> {
    let (t, e) = match s {
        ShapeDesc::Obj {
            transform, emitter, ..
        }
        | ShapeDesc::Ply {
            transform, emitter, ..
        }
        | ShapeDesc::Sphere {
            transform, emitter, ..
        }
        | ShapeDesc::Quad {
            transform, emitter, ..
        } => (transform, emitter.as_ref()),
        ShapeDesc::Instance { transform, .. } => (transform, None),
    };
    transforms(t, "transform")?;
    if let Some(e) = e {
        check_emitter(e)?;
    }
    Ok(())
}

pub fn check_light(l: &LightDesc) -> Result<()> {
    match l {
        LightDesc::Point {
            intensity, power, ..
        } => {
            if let Some(i) = intensity {
                emission("intensity", i)?;
            }
            if let Some(p) = power {
                emission("power", p)?;
            }
        }
        LightDesc::Spot {
            intensity,
            cone_angle,
            falloff_start,
            ..
        } => {
            emission("intensity", intensity)?;
            if !(*cone_angle > 0.0 && *cone_angle <= 180.0) {
                bail!("field `cone_angle` is {cone_angle}: it must be in (0, 180] degrees");
            }
            if let Some(s) = falloff_start
                && !(*s >= 0.0 && s <= cone_angle)
            {
                bail!("field `falloff_start` is {s}: it must be in [0, cone_angle = {cone_angle}]");
            }
        }
        LightDesc::Directional { irradiance, .. } => emission("irradiance", irradiance)?,
        LightDesc::Envmap {
            scale,
            transform,
            table,
            ..
        } => {
            non_negative("scale", *scale)?;
            transforms(transform, "transform")?;
            if table.iter().any(|&s| s > 65536) {
                bail!("field `table` is {table:?}: each side must be at most 65536");
            }
            // Weights, the conditional CDFs and their integrals: about 12 bytes per cell.
            let cells = table[0] as u128 * table[1] as u128;
            check_claim(&format!("field `table` = {table:?}"), cells * 12)?;
        }
        LightDesc::Constant { radiance, .. } => emission("radiance", radiance)?,
        LightDesc::Line { intensity, .. } => emission("intensity", intensity)?,
    }
    Ok(())
}

/// Every step of a transform list: rotation axes nonzero, scales and matrices nonsingular,
/// and the composed matrix finite.
pub fn transforms(ops: &[TransformOp], field: &str) -> Result<()> {
    for (k, op) in ops.iter().enumerate() {
        match op {
            TransformOp::Rotate { axis, .. } if Vec3::from(*axis).length_squared() == 0.0 => {
                bail!(
                    "field `{field}[{k}].rotate.axis` is {axis:?}: a rotation axis must be nonzero"
                )
            }
            TransformOp::Scale(s) => {
                let v = match s {
                    super::schema::ScaleDesc::Uniform(s) => Vec3::splat(*s),
                    super::schema::ScaleDesc::PerAxis(s) => Vec3::from(*s),
                };
                if v.abs().min_element() == 0.0 {
                    bail!("field `{field}[{k}].scale` is {v:?}: a scale of 0 collapses the shape");
                }
            }
            TransformOp::Matrix(rows) => {
                let m = Mat3::from_mat4(transform::compose(std::slice::from_ref(op)));
                if m.determinant() == 0.0 || !m.is_finite() {
                    bail!("field `{field}[{k}].matrix` is singular or not finite: {rows:?}");
                }
            }
            _ => {}
        }
    }
    let m = transform::compose(ops);
    if !m.is_finite() {
        bail!("field `{field}`: the composed transform overflows (not finite)");
    }
    Ok(())
}

/// Clamps reflectance texels to [0, 1] (NaN to 0) and reports which texels it changed.
pub fn sanitize_reflectance(img: &mut crate::image::ImageF32) -> crate::lights::envmap::BadTexels {
    let mut report = crate::lights::envmap::BadTexels::default();
    for (k, p) in img.rgb.iter_mut().enumerate() {
        if p.iter().any(|x| !(0.0..=1.0).contains(x)) {
            report.count += 1;
            if report.first.is_none() {
                report.first = Some((k % img.width.max(1), k / img.width.max(1), *p));
            }
            *p = p.map(|x| if x.is_nan() { 0.0 } else { x.clamp(0.0, 1.0) });
        }
    }
    report
}

/// The warning for a reflectance texture with texels outside [0, 1].
pub fn reflectance_warning(name: &str, r: &crate::lights::envmap::BadTexels) -> Option<String> {
    let (x, y, v) = r.first?;
    Some(format!(
        "warning: {name}: {} reflectance texel(s) outside [0, 1] or non-finite, clamped (first at x = {x}, y = {y}: {v:?})",
        r.count
    ))
}

/// One MTL material: `Kd` and `Ks` in [0, 1], `Ke` (or `Ka`, where `emission_from_ka` reads
/// it as emission) ≥ 0, `Ns` ≥ 0 and `Ni` finite; NaN anywhere is refused, as in TOML.
pub fn check_mtl(m: &tobj::Material, emission_from_ka: bool) -> Result<()> {
    let name = &m.name;
    for (key, v) in [("Kd", m.diffuse), ("Ks", m.specular)] {
        if let Some(v) = v
            && v.iter().any(|x| !(0.0..=1.0).contains(x))
        {
            bail!("MTL material `{name}`: `{key}` is {v:?}: a reflectance must be in [0, 1]");
        }
    }
    let (key, e) = if emission_from_ka {
        ("Ka", m.ambient)
    } else {
        ("Ke", m.emissive)
    };
    if let Some(e) = e {
        emission(&format!("MTL material `{name}`: `{key}`"), &e)?;
    }
    for (key, v) in [
        ("Ns", m.shininess),
        ("Ni", m.optical_density),
        ("d", m.dissolve),
    ] {
        if let Some(v) = v
            && !(v.is_finite() && (key == "Ni" || v >= 0.0))
        {
            bail!(
                "MTL material `{name}`: `{key}` is {v}: it must be finite{}",
                if key == "Ni" { "" } else { " and ≥ 0" }
            );
        }
    }
    Ok(())
}
