//! The XML `<sensor>` plugins (`perspective`, `thinlens`, `orthographic`) with their `film`
//! (`hdrfilm`, its crop and `rfilter`) and `sampler`, as luz's camera and film descriptions:
//! another `impl` of the context in `plugins.rs`.

use std::rc::Rc;

use anyhow::{Context, Result, anyhow, bail};
use glam::{DMat3, DMat4, DVec3};

use super::plugins::{Cx, Plant, is_rotation};
use super::xml::Obj;
use crate::lights::projector::{FovAxis, fov_x};
use crate::scene::schema::{CameraDesc, FilterDesc};

impl Cx<'_> {
    /// The sensor (`perspective`, `thinlens`, `orthographic`): the camera, its sampler's
    /// `sample_count` and luz's sampler.
    pub(super) fn sensor(&mut self, obj: &Rc<Obj>) -> Result<(CameraDesc, u32, &'static str)> {
        let kind = obj.plugin.as_str();
        if !matches!(kind, "perspective" | "thinlens" | "orthographic") {
            bail!(
                "{}: sensor \"{kind}\" is not supported (luz has perspective, thinlens, orthographic)",
                obj.loc
            );
        }
        let film = obj
            .children_tagged("film")
            .next()
            .cloned()
            .ok_or_else(|| anyhow!("{}: the sensor has no <film>", obj.loc))?;
        let (width, height) = self.film(&film)?;
        let near_clip = obj.float_or("near_clip", 0.01)?;
        let far_clip = obj.float_or("far_clip", 10000.0)?;
        if !(near_clip > 0.0 && far_clip > near_clip) {
            bail!(
                "{}: {kind}: need 0 < near_clip < far_clip, got {near_clip}, {far_clip}",
                obj.loc
            );
        }
        let to_world = obj.transform("to_world")?.unwrap_or(DMat4::IDENTITY);
        let (spp, sampler) = match obj.children_tagged("sampler").next().cloned() {
            None => (4, "independent"),
            Some(s) => self.sampler(&s)?,
        };
        let res = [width, height];
        let camera = match kind {
            "orthographic" => orthographic_desc(&to_world, res, [near_clip, far_clip]),
            _ => {
                let x_fov = parse_fov(obj, width as f64 / height as f64)?;
                let c = camera_desc(&to_world, x_fov, res, [near_clip, far_clip]);
                c.and_then(|c| self.lens(obj, c, far_clip))
            }
        }
        .with_context(|| obj.loc.to_string())?;
        obj.finish()?;
        Ok((camera, spp, sampler))
    }

    /// The perspective sensor's principal-point offsets, or the thin lens's aperture and
    /// focus (Mitsuba 3.9.1's `thinlens` has no principal point: `finish` refuses one).
    fn lens(&mut self, obj: &Obj, mut c: CameraDesc, far_clip: f64) -> Result<CameraDesc> {
        if obj.plugin == "perspective" {
            let x = obj.float("principal_point_offset_x")?;
            let y = obj.float("principal_point_offset_y")?;
            if x.is_some() || y.is_some() {
                c.principal_point = Some([x.unwrap_or(0.0) as f32, y.unwrap_or(0.0) as f32]);
            }
            return Ok(c);
        }
        let radius = obj.float("aperture_radius")?.ok_or_else(|| {
            anyhow!("thinlens: `aperture_radius` is required (Mitsuba has no default)")
        })?;
        let focus = obj.float_or("focus_distance", far_clip)?;
        if radius.is_nan() || radius < 0.0 {
            bail!("thinlens: `aperture_radius` is {radius}: it must be ≥ 0");
        }
        if focus.is_nan() || focus <= 0.0 {
            bail!("thinlens: `focus_distance` is {focus}: it must be > 0");
        }
        // Mitsuba replaces a zero radius by dr::Epsilon<float> (2⁻²⁴), with a warning.
        let radius = if radius == 0.0 {
            self.warn(format!(
                "warning: {}: thinlens: `aperture_radius` = 0 is replaced by 2⁻²⁴, as Mitsuba does",
                obj.loc
            ));
            2f64.powi(-24)
        } else {
            radius
        };
        c.kind = Some(crate::scene::schema::CameraType::Thinlens);
        c.aperture_radius = Some(radius as f32);
        c.focus_distance = Some(focus as f32);
        Ok(c)
    }

    fn film(&mut self, film: &Rc<Obj>) -> Result<(u32, u32)> {
        if film.plugin != "hdrfilm" {
            bail!(
                "{}: film \"{}\" is not supported (luz has hdrfilm)",
                film.loc,
                film.plugin
            );
        }
        let w = film.int("width")?.unwrap_or(768);
        let h = film.int("height")?.unwrap_or(576);
        if !(1..=65536).contains(&w) || !(1..=65536).contains(&h) {
            bail!(
                "{}: hdrfilm: width and height must be in 1..=65536, got {w}×{h}",
                film.loc
            );
        }
        for p in ["pixel_format", "component_format", "file_format"] {
            if let Some(v) = film.accept(p) {
                self.log.push(format!(
                    "{}: hdrfilm: `{p}` = `{v}` accepted (does not change the image; luz writes its own format)",
                    film.loc
                ));
            }
        }
        self.crop = film_crop(film, w, h)?;
        if self.plant == Plant::CropShift {
            self.crop = self.crop.map(|[x0, y0, x1, y1]| [x0 + 1, y0, x1 + 1, y1]);
        }
        if let Some(rf) = film.children_tagged("rfilter").next().cloned() {
            self.filter = rfilter(&rf)?;
            rf.finish()?;
        }
        film.finish()?;
        Ok((w as u32, h as u32))
    }

    /// `sample_count` and the sampler luz uses for this plugin.
    fn sampler(&mut self, s: &Rc<Obj>) -> Result<(u32, &'static str)> {
        let kind = match s.plugin.as_str() {
            "independent" => "independent",
            "stratified" | "multijitter" | "ldsampler" | "orthogonal" => {
                for p in ["jitter", "strength", "dimension"] {
                    s.accept(p);
                }
                self.log.push(format!(
                    "{}: sampler \"{}\" maps to luz's low-discrepancy sampler (sobol: Owen-scrambled Sobol, padded per dimension pair)",
                    s.loc, s.plugin
                ));
                "sobol"
            }
            p => bail!("{}: sampler \"{p}\" is not supported", s.loc),
        };
        if let Some(seed) = s.accept("seed") {
            self.log.push(format!(
                "{}: sampler `seed` = {seed} ignored: luz keeps its own streams (--seed)",
                s.loc
            ));
        }
        let n = s.int("sample_count")?.unwrap_or(4);
        if !(1..=1 << 24).contains(&n) {
            bail!(
                "{}: sampler: `sample_count` must be in 1..=16777216, got {n}",
                s.loc
            );
        }
        s.finish()?;
        Ok((n as u32, kind))
    }
}

/// Mitsuba's camera (looking down its +z, +y up, +x to the image's left) as luz's look-at
/// camera, with Mitsuba's horizontal field of view as luz's vertical one.
fn camera_desc(m: &DMat4, x_fov: f64, resolution: [u32; 2], clip: [f64; 2]) -> Result<CameraDesc> {
    let origin = m.transform_point3(DVec3::ZERO);
    let forward = m.transform_vector3(DVec3::Z).normalize();
    let up = m.transform_vector3(DVec3::Y).normalize();
    let left = m.transform_vector3(DVec3::X).normalize();
    // Mitsuba refuses scale factors in a perspective or thin-lens to_world.
    if !is_rotation(&DMat3::from_mat4(*m)) {
        bail!(
            "the sensor's to_world must be a rotation and translation (a look-at frame), without scale"
        );
    }
    if !(forward.is_finite() && up.is_finite())
        || forward.dot(up).abs() > 1e-6
        || (up.cross(forward) - left).length() > 1e-4
    {
        bail!("the sensor's to_world must be a rotation and translation (a look-at frame)");
    }
    let aspect = resolution[0] as f64 / resolution[1] as f64;
    let v_fov = (2.0 * ((0.5 * x_fov.to_radians()).tan() / aspect).atan()).to_degrees();
    Ok(CameraDesc {
        from: origin.as_vec3().to_array(),
        to: (origin + forward).as_vec3().to_array(),
        up: Some(up.as_vec3().to_array()),
        fov: v_fov as f32,
        resolution,
        clip: Some(clip.map(|c| c as f32)),
        kind: None,
        aperture_radius: None,
        focus_distance: None,
        principal_point: None,
        scale: None,
    })
}

/// Mitsuba's orthographic sensor: `to_world` is a look-at frame times a positive scale
/// (x, y, z). The film is the camera-space square [−1, 1] × [−1/aspect, 1/aspect] scaled by
/// (x, y); rays start on the near plane, which the z scale moves to z·near_clip, and run
/// far_clip − near_clip (Mitsuba's `sample_ray`).
fn orthographic_desc(m: &DMat4, resolution: [u32; 2], clip: [f64; 2]) -> Result<CameraDesc> {
    let cols = [DVec3::X, DVec3::Y, DVec3::Z].map(|a| m.transform_vector3(a));
    let s = cols.map(|c| c.length());
    if !s.iter().all(|v| *v > 0.0 && v.is_finite()) {
        bail!("orthographic: the to_world scale must be nonzero on every axis, got {s:?}");
    }
    let frame = DMat4::from_cols(
        (cols[0] / s[0]).extend(0.0),
        (cols[1] / s[1]).extend(0.0),
        (cols[2] / s[2]).extend(0.0),
        m.w_axis,
    );
    let [near, far] = clip;
    let mut c = camera_desc(
        &frame,
        90.0,
        resolution,
        [near * s[2], near * s[2] + far - near],
    )
    .context("orthographic: to_world must be a look-at frame times a positive scale")?;
    c.fov = 40.0;
    c.kind = Some(crate::scene::schema::CameraType::Orthographic);
    c.scale = Some([s[0] as f32, s[1] as f32]);
    Ok(c)
}

/// Mitsuba's `parse_fov`: `fov` along `fov_axis` (x, y, diagonal, smaller, larger; default
/// x), or `focal_length` (default 50 mm, on a 36 × 24 mm film's diagonal); returns fov_x.
fn parse_fov(obj: &Obj, aspect: f64) -> Result<f64> {
    let (fov, axis) = fov_and_axis(obj)?;
    let x = fov_x(fov, axis, aspect);
    if !(x > 0.0 && x < 180.0) {
        bail!(
            "{}: {}: the field of view must be in (0°, 180°), got {x}°",
            obj.loc,
            obj.plugin
        );
    }
    Ok(x)
}

/// `fov` and its `fov_axis`, or `focal_length` (default 50 mm) as a diagonal field of view.
pub(super) fn fov_and_axis(obj: &Obj) -> Result<(f64, FovAxis)> {
    let p = &obj.plugin;
    let fov = obj.float("fov")?;
    let focal = obj.string("focal_length")?;
    match (fov, focal) {
        (Some(_), Some(_)) => bail!("{}: {p}: give `fov` or `focal_length`, not both", obj.loc),
        (Some(f), None) => {
            let axis = obj
                .string("fov_axis")?
                .unwrap_or_else(|| "x".into())
                .to_ascii_lowercase();
            let axis = match axis.as_str() {
                "x" => FovAxis::X,
                "y" => FovAxis::Y,
                "diagonal" => FovAxis::Diagonal,
                "smaller" => FovAxis::Smaller,
                "larger" => FovAxis::Larger,
                a => bail!(
                    "{}: {p}: `fov_axis` = `{a}` is not x, y, diagonal, smaller or larger",
                    obj.loc
                ),
            };
            Ok((f, axis))
        }
        (None, f) => {
            let f = f.unwrap_or_else(|| "50mm".into());
            let v: f64 = f.trim_end_matches("mm").parse().map_err(|_| {
                anyhow!(
                    "{}: {p}: `focal_length` = `{f}` is not of the form <x>mm",
                    obj.loc
                )
            })?;
            if v.is_nan() || v <= 0.0 {
                bail!("{}: {p}: `focal_length` must be positive", obj.loc);
            }
            let diag = (36.0f64 * 36.0 + 24.0 * 24.0).sqrt();
            Ok((
                2.0 * (diag / (2.0 * v)).atan().to_degrees(),
                FovAxis::Diagonal,
            ))
        }
    }
}

/// An `<rfilter>`: Mitsuba 3's parameters and defaults (`src/rfilters/*.cpp`), checked.
fn rfilter(rf: &Obj) -> Result<FilterDesc> {
    let f = match rf.plugin.as_str() {
        // Mitsuba's box is one pixel wide whatever `radius` says; luz accepts only 0.5.
        "box" => {
            if rf.float_or("radius", 0.5)? != 0.5 {
                bail!(
                    "{}: box rfilter: only `radius` = 0.5 is supported (one pixel)",
                    rf.loc
                );
            }
            FilterDesc::Box
        }
        "tent" => FilterDesc::Tent {
            radius: rf.float_or("radius", 1.0)? as f32,
        },
        "gaussian" => FilterDesc::Gaussian {
            stddev: rf.float_or("stddev", 0.5)? as f32,
        },
        "mitchell" => FilterDesc::Mitchell {
            b: rf.float_or("B", 1.0 / 3.0)? as f32,
            c: rf.float_or("C", 1.0 / 3.0)? as f32,
        },
        "lanczos" => FilterDesc::Lanczos {
            lobes: u32::try_from(rf.int("lobes")?.unwrap_or(3))
                .map_err(|_| anyhow!("{}: lanczos rfilter: `lobes` must be positive", rf.loc))?,
        },
        other => bail!(
            "{}: rfilter \"{other}\" is not supported (luz has box, tent, gaussian, mitchell, lanczos)",
            rf.loc
        ),
    };
    let radius = f
        .filter("rfilter")
        .with_context(|| rf.loc.to_string())?
        .radius();
    // Mitsuba takes any filter of radius ½ for its box (`is_box_filter`) and splats it as one.
    Ok(if radius == 0.5 { FilterDesc::Box } else { f })
}

/// An `hdrfilm`'s crop (`crop_offset_x`/`_y` 0, `crop_width`/`_height` the film's), as a
/// window `[x0, y0, x1, y1)`; `None` when it is the whole film.
fn film_crop(film: &Obj, w: i64, h: i64) -> Result<Option<[u32; 4]>> {
    let ox = film.int("crop_offset_x")?.unwrap_or(0);
    let oy = film.int("crop_offset_y")?.unwrap_or(0);
    let cw = film.int("crop_width")?.unwrap_or(w - ox);
    let ch = film.int("crop_height")?.unwrap_or(h - oy);
    if ox < 0 || oy < 0 || cw < 1 || ch < 1 || ox + cw > w || oy + ch > h {
        bail!(
            "{}: hdrfilm: the crop ({ox}, {oy}) + {cw}×{ch} is not a non-empty window of the {w}×{h} film",
            film.loc
        );
    }
    let c = [ox, oy, ox + cw, oy + ch].map(|v| v as u32);
    Ok((c != [0, 0, w as u32, h as u32]).then_some(c))
}
