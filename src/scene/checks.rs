//! The small value checks every `Desc` shares (each type's own checks sit beside its parameter
//! table, in its file, and call these): each names the field and the value it refuses.
//!
//! | check | accepted | why |
//! |---|---|---|
//! | [`reflectance`] | each channel in [0, 1] | more than 1 creates energy; less than 0 gives negative pixels |
//! | [`emission`] | each channel finite and ≥ 0 | negative light gives negative pixels; an f32 overflow is `inf` |
//! | [`non_negative`] | finite and ≥ 0 | scale factors (`emission_scale`, env `scale`) |
//! | [`point`] | finite, \|x\| ≤ 1e15 (after every transform) | Embree's range (see `crate::limits`) |
//! | [`length`] | finite, ≤ 1e15 | radii, offsets |
//! | [`positions`] | every vertex as [`point`] | a mesh vertex beyond the range aborts Embree |
//!
//! Finite f32: TOML numbers are f64, so the parse (`overrides`) refuses any beyond ±3.4e38
//! before a `Desc` sees it; [`emission`] and [`point`] also refuse `inf` from any front end.

use anyhow::{Result, bail};
use glam::Vec3;

use crate::materials::ColorDesc;

/// A reflectance: an RGB triple in [0, 1] per channel (a texture's texels are clamped when it
/// is read, with a warning).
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
        bail!("field `{field}` is {v:?}: emitted light must be finite and ≥ 0 per channel");
    }
    Ok(())
}

/// A finite scale factor ≥ 0.
pub fn non_negative(field: &str, v: f32) -> Result<()> {
    if !(v.is_finite() && v >= 0.0) {
        bail!("field `{field}` is {v}: it must be finite and ≥ 0");
    }
    Ok(())
}

/// A point in world space (after every transform) within the coordinate range.
pub fn point(field: &str, p: Vec3) -> Result<()> {
    crate::limits::check_point(&format!("field `{field}`"), p)
}

/// A length within the coordinate range.
pub fn length(field: &str, v: f32) -> Result<()> {
    crate::limits::check_length(&format!("field `{field}`"), v)
}

/// Every mesh vertex within the coordinate range; `what` names the mesh.
pub fn positions(what: &str, pos: &[[f32; 3]]) -> Result<()> {
    let limit = crate::limits::COORD_LIMIT;
    if let Some((i, p)) = pos.iter().enumerate().find(|(_, p)| {
        let v = Vec3::from(**p);
        !v.is_finite() || v.abs().max_element() > limit
    }) {
        crate::limits::check_point(&format!("{what}: vertex {i}"), Vec3::from(*p))?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_check_names_its_field_and_refuses_its_class() {
        let msg = |r: Result<()>| r.unwrap_err().to_string();
        assert!(
            msg(reflectance("reflectance", &ColorDesc::Rgb([2.0, 0.5, 0.5])))
                .contains("`reflectance`")
        );
        assert!(reflectance("r", &ColorDesc::Rgb([-0.1, 0.5, 0.5])).is_err());
        assert!(reflectance("r", &ColorDesc::Rgb([0.0, 1.0, 0.5])).is_ok());
        assert!(msg(emission("power", &[-5.0, 1.0, 1.0])).contains("`power`"));
        assert!(emission("e", &[f32::INFINITY, 0.0, 0.0]).is_err());
        assert!(emission("e", &[0.0, 1e30, 0.0]).is_ok());
        assert!(non_negative("scale", -1.0).is_err());
        assert!(msg(point("position", Vec3::new(0.0, 0.0, 2e19))).contains("`position`"));
        assert!(point("p", Vec3::splat(1e15)).is_ok());
        assert!(length("radius", 1e20).is_err());
        let e = msg(positions("mesh", &[[0.0; 3], [0.0, 1e16, 0.0]]));
        assert!(e.contains("vertex 1"), "{e}");
    }
}
