//! Environment maps of huge dynamic range and with bad texels, against the exact irradiance
//! of their bilinear reconstruction.

use std::path::Path;

use anyhow::Result;
use glam::DVec3;

use super::{CheckContext, Outcome, nonfinite, pixel};
use crate::image::sanitize_texels;
use crate::image::{ImageF32, read_image_rgb};
use crate::output::{Metadata, RgbImage, write_exr};

/// Gauss–Legendre nodes and weights on [−1, 1] (8 points: exact for degree 15).
const GL_X: [f64; 8] = [
    -0.960_289_856_497_536,
    -0.796_666_477_413_627,
    -0.525_532_409_916_329,
    -0.183_434_642_495_650,
    0.183_434_642_495_650,
    0.525_532_409_916_329,
    0.796_666_477_413_627,
    0.960_289_856_497_536,
];
const GL_W: [f64; 8] = [
    0.101_228_536_290_376,
    0.222_381_034_453_374,
    0.313_706_645_877_887,
    0.362_683_783_378_362,
    0.362_683_783_378_362,
    0.313_706_645_877_887,
    0.222_381_034_453_374,
    0.101_228_536_290_376,
];

fn gauss(a: f64, b: f64, f: impl Fn(f64) -> f64) -> f64 {
    if b <= a {
        return 0.0;
    }
    let (m, r) = ((a + b) * 0.5, (b - a) * 0.5);
    GL_X.iter()
        .zip(GL_W)
        .map(|(x, w)| w * f(m + r * x))
        .sum::<f64>()
        * r
}

/// E = ∫ L(ω) max(cos θ, 0) dω for the map's bilinear reconstruction (texel centres at
/// (i+½)/w, (j+½)/h, u periodic, v clamped), the plane's normal being the map's +Y.
/// Bilinear is a sum of tents: in u each tent integrates to 1/w; in v, row j's tent is
/// integrated against w(v) = 2π² sin θ max(cos θ, 0), θ = πv, by Gauss–Legendre on each
/// linear piece (the kink of max(cos, 0) at v = ½ falls on a piece boundary for even h).
pub fn irradiance_up(img: &ImageF32) -> DVec3 {
    let (w, h) = (img.width, img.height);
    let weight = |v: f64| {
        let t = std::f64::consts::PI * v;
        2.0 * std::f64::consts::PI.powi(2) * t.sin() * t.cos().max(0.0)
    };
    let mut e = DVec3::ZERO;
    for j in 0..h {
        let c = (j as f64 + 0.5) / h as f64;
        let dv = 1.0 / h as f64;
        let tent = |v: f64| 1.0 - ((v - c) / dv).abs();
        let mut wj = gauss((c - dv).max(0.0), c, |v| tent(v) * weight(v))
            + gauss(c, (c + dv).min(1.0), |v| tent(v) * weight(v));
        // Clamped in v: above the first centre and below the last, the row's value holds.
        if j == 0 {
            wj += gauss(0.0, c, |v| (1.0 - tent(v)) * weight(v));
        }
        if j == h - 1 {
            wj += gauss(c, 1.0, |v| (1.0 - tent(v)) * weight(v));
        }
        let row: DVec3 = (0..w)
            .map(|i| glam::Vec3::from(img.pixel(i, j)).as_dvec3())
            .sum();
        e += row * (wj / w as f64);
    }
    e
}

fn write_map(path: &Path, w: usize, h: usize, f: impl Fn(usize, usize) -> [f32; 3]) -> Result<()> {
    let pixels = (0..w * h).map(|k| f(k % w, k / w)).collect();
    write_exr(
        path,
        &RgbImage {
            width: w,
            height: h,
            pixels,
        },
        &Metadata::new(),
    )
}

/// Renders the env-plane scene with `map` and compares with E/π of the sanitised map.
fn plane_case(ctx: &CheckContext, case: &str, map: &Path, spp: u32) -> Result<Outcome> {
    let mut img = read_image_rgb(map)?;
    sanitize_texels(&mut img);
    let e = irradiance_up(&img);
    let expected = (e.x + e.y + e.z) / 3.0 / std::f64::consts::PI;
    let ov = vec![format!(
        "lights.0.file={}",
        toml::Value::String(map.display().to_string())
    )];
    let scene = ctx.load("env_plane.toml", &ov)?;
    let film = ctx.render(&scene, spp, 4)?;
    let (m, se) = pixel(&film, 0, 0);
    Ok(Outcome::new(
        case,
        &format!("L_o = E/π, importance, {spp} spp"),
        expected,
        m,
        4.0 * se + 1e-4 * expected,
        "4σ + 1e-4·E (f32 filtering)",
        nonfinite(&film),
    ))
}

pub fn run(ctx: &CheckContext) -> Result<Vec<Outcome>> {
    let mut out = Vec::new();
    let dir = &ctx.scratch;
    let sky = ctx.scenes.join("../textures/sky.exr");
    out.push(plane_case(
        ctx,
        "env: procedural sky, sun 2000",
        &sky,
        65_536,
    )?);

    for (name, hot) in [("1e6", 1e6f32), ("1e30", 1e30)] {
        let p = dir.join(format!("hot-{name}.exr"));
        write_map(&p, 64, 32, |x, y| {
            if (x, y) == (20, 9) {
                [hot; 3]
            } else {
                [1.0; 3]
            }
        })?;
        out.push(plane_case(
            ctx,
            &format!("env: one texel {name}× the rest"),
            &p,
            262_144,
        )?);
    }
    let p = dir.join("black.exr");
    write_map(&p, 64, 32, |_, _| [0.0; 3])?;
    out.push(plane_case(ctx, "env: all black", &p, 256)?);
    let p = dir.join("pole-row.exr");
    write_map(
        &p,
        64,
        32,
        |_, y| if y == 0 { [3.0, 2.0, 1.0] } else { [0.0; 3] },
    )?;
    out.push(plane_case(
        ctx,
        "env: one non-zero row at the pole",
        &p,
        65_536,
    )?);

    // Bad texels: sanitised to 0 with a warning; the render equals that of the clean map.
    let bad = dir.join("bad-texels.exr");
    let clean = dir.join("bad-texels-clean.exr");
    let values = [f32::NAN, f32::INFINITY, f32::NEG_INFINITY, -1.0];
    let spots = [(3usize, 2usize), (10, 5), (17, 9), (30, 12)];
    let texel = |x: usize, y: usize, bad_value: bool| {
        let base = [0.5 + 0.01 * x as f32, 0.6, 0.7 - 0.02 * y as f32];
        match spots.iter().position(|&s| s == (x, y)) {
            Some(k) if bad_value => [values[k], base[1], base[2]],
            Some(_) => [0.0, base[1], base[2]],
            None => base,
        }
    };
    write_map(&bad, 32, 16, |x, y| texel(x, y, true))?;
    write_map(&clean, 32, 16, |x, y| texel(x, y, false))?;
    let mut img = read_image_rgb(&bad)?;
    let report = sanitize_texels(&mut img);
    let found = report.count as f64
        + if report.first.map(|f| (f.0, f.1)) == Some(spots[0]) {
            0.0
        } else {
            100.0
        };
    out.push(Outcome::new(
        "env: NaN, +Inf, −Inf, negative texels",
        "texels reported (first at (3,2))",
        4.0,
        found,
        0.0,
        "exact",
        0,
    ));
    // The warning names the file, counts the texels and gives the first one.
    let name = bad.display().to_string();
    let warning = crate::image::bad_texel_warning(&name, &report).unwrap_or_default();
    let says_all = warning.contains(&name)
        && warning.contains("4 texel(s)")
        && warning.contains("x = 3, y = 2");
    out.push(Outcome::new(
        "env: bad-texel warning text",
        "names file, count and first texel",
        1.0,
        if says_all { 1.0 } else { 0.0 },
        0.0,
        "exact",
        0,
    ));
    let render_pixel = |map: &Path| -> Result<(f64, u64)> {
        let ov = vec![format!(
            "lights.0.file={}",
            toml::Value::String(map.display().to_string())
        )];
        let film = ctx.render(&ctx.load("env_plane.toml", &ov)?, 256, 6)?;
        Ok((pixel(&film, 0, 0).0, nonfinite(&film)))
    };
    let (with_bad, nf) = render_pixel(&bad)?;
    let (with_clean, _) = render_pixel(&clean)?;
    out.push(Outcome::new(
        "env: bad texels render as zeros",
        "L_o vs the map with 0s there",
        with_clean,
        with_bad,
        1e-5 * with_clean,
        "same samples; OIIO vs Rust bilinear in f32",
        nf,
    ));

    if let Some(shared) = &ctx.shared_data {
        for name in ["sunset.exr", "courtyard.exr", "pisa.hdr"] {
            let p = shared.join("envmaps").join(name);
            if p.exists() {
                out.push(plane_case(ctx, &format!("env: shared {name}"), &p, 16_384)?);
            }
        }
    }
    Ok(out)
}
