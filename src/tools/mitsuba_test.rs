//! `luz mitsuba-test DIR`: Mitsuba 3's own render regression test (`test_renders.py`) run on
//! luz, over every scene `tests/scenes/*/X_{path,direct}.xml` of a mitsuba-data checkout that
//! has `refs/X_ref_rgb.exr` and `refs/X_ref_rgb_var.exr`.
//!
//! The rule, exactly as Mitsuba's: spp = ⌊2·10⁶ / pixels⌋ (`-D spp=…`, and `-D integrator=…`
//! from the name); image, reference and variance are converted linearly from linear sRGB to
//! CIE XYZ with Mitsuba's matrix; per pixel and channel z = |mean − ref| · √(spp / max(var,
//! 10⁻⁴)) with the two-sided normal p-value; Šidák α = 1 − 0.99^(1/pixels); the scene passes
//! when (count of p > α) / 3 ≥ 0.9975 · pixels. References and variances are read raw (the
//! variances were made in XYZ and stored as RGB, so they have negative texels).
//!
//! Planted defects ([`Plant`]) are rendered the same way and must fail: they show the test
//! has power. On a failure (or a planted defect) the image, reference, variance, absolute
//! error (RGB) and p-values (XYZ) are written to `OUT/<scene>/`.

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, Result, bail};
use glam::DVec3;
use pxfm::f_erfc as erfc;

use crate::mitsuba::spectrum::srgb_to_xyz;
use crate::mitsuba::{self, Plant};
use crate::output::{self, Metadata, RgbImage};
use crate::render::{RenderSettings, render};
use crate::scene::LoadOptions;
use crate::settings::Core;

/// One scene of the suite.
#[derive(Clone, Debug)]
pub struct Case {
    /// `bsdf_spheres/test_pointlight_path`.
    pub name: String,
    pub xml: PathBuf,
    pub integrator: String,
    pub reference: PathBuf,
    pub variance: PathBuf,
}

#[derive(Clone, Debug)]
pub struct Outcome {
    pub name: String,
    pub plant: Plant,
    pub pixels: usize,
    pub spp: u32,
    /// (count of p > α) / 3 / pixels.
    pub pass_fraction: f64,
    pub min_p: f64,
    pub alpha: f64,
    pub passed: bool,
    pub seconds: f64,
}

/// The scenes under `root/tests/scenes/*/` that have references, sorted by name.
pub fn find_cases(root: &Path) -> Result<Vec<Case>> {
    let scenes = root.join("tests/scenes");
    let mut out = Vec::new();
    let dirs =
        std::fs::read_dir(&scenes).with_context(|| format!("cannot list {}", scenes.display()))?;
    for dir in dirs {
        let dir = dir?.path();
        let refs = dir.join("refs");
        if !refs.is_dir() {
            continue;
        }
        for f in std::fs::read_dir(&dir)? {
            let xml = f?.path();
            let Some(stem) = xml
                .file_name()
                .and_then(|n| n.to_str())
                .and_then(|n| n.strip_suffix(".xml"))
                .map(str::to_string)
            else {
                continue;
            };
            let Some((base, integrator)) = stem.rsplit_once('_') else {
                continue;
            };
            if integrator != "path" && integrator != "direct" {
                continue;
            }
            let reference = refs.join(format!("{base}_ref_rgb.exr"));
            let variance = refs.join(format!("{base}_ref_rgb_var.exr"));
            if !reference.exists() || !variance.exists() {
                continue;
            }
            let group = dir.file_name().unwrap_or_default().to_string_lossy();
            out.push(Case {
                name: format!("{group}/{stem}"),
                xml,
                integrator: integrator.to_string(),
                reference,
                variance,
            });
        }
    }
    out.sort_by(|a, b| a.name.cmp(&b.name));
    Ok(out)
}

/// Two-sided normal p-value of |z|.
pub fn p_value(z: f64) -> f64 {
    erfc(z / std::f64::consts::SQRT_2)
}

/// The z-test of Mitsuba's `test_renders.py` on RGB images (converted to XYZ here): returns
/// per-channel p-values (XYZ) and the pass count.
pub fn z_test(mean: &[[f32; 3]], spp: u32, reference: &[[f32; 3]], var: &[[f32; 3]]) -> Vec<DVec3> {
    let xyz = |p: &[f32; 3]| srgb_to_xyz(DVec3::new(p[0] as f64, p[1] as f64, p[2] as f64));
    mean.iter()
        .zip(reference)
        .zip(var)
        .map(|((m, r), v)| {
            let (m, r, v) = (xyz(m), xyz(r), xyz(v).max(DVec3::splat(1e-4)));
            let z = (m - r).abs() * (DVec3::splat(spp as f64) / v).map(f64::sqrt);
            z.map(p_value)
        })
        .collect()
}

/// Renders one case (with an optional planted defect) and applies the test.
pub fn run_case(
    case: &Case,
    plant: Plant,
    (threads, core): (usize, Core),
    out_dir: &Path,
) -> Result<Outcome> {
    let (reference, _) = output::read_exr(&case.reference)?;
    let (variance, _) = output::read_exr(&case.variance)?;
    if (reference.width, reference.height) != (variance.width, variance.height) {
        bail!("{}: reference and variance differ in size", case.name);
    }
    let pixels = reference.width * reference.height;
    let spp = (2_000_000 / pixels.max(1)) as u32;
    let opts = LoadOptions {
        defines: vec![
            format!("spp={spp}"),
            format!("integrator={}", case.integrator),
        ],
        ..Default::default()
    };
    let t = Instant::now();
    let scene = mitsuba::load(&case.xml, &opts, plant)?;
    // The film's crop window, as Mitsuba writes it, or the whole film.
    let [x0, y0, x1, y1] = scene
        .crop
        .unwrap_or([0, 0, scene.camera.width, scene.camera.height]);
    let (w, h) = ((x1 - x0) as usize, (y1 - y0) as usize);
    if (w, h) != (reference.width, reference.height) {
        bail!(
            "{}: the scene renders {w}×{h}, the reference is {}×{}",
            case.name,
            reference.width,
            reference.height
        );
    }
    let settings = RenderSettings {
        spp,
        seed: 0,
        threads,
        integrator: scene.integrator,
        pass_spp: spp,
        crop: scene.crop,
        core,
        ..Default::default()
    };
    let result = render(&scene, &settings)?;
    let seconds = t.elapsed().as_secs_f64();
    let image = result.film.image();
    let p = z_test(&image, spp, &reference.pixels, &variance.pixels);
    let alpha = 1.0 - 0.99f64.powf(1.0 / pixels as f64);
    let passing: usize = p
        .iter()
        .map(|v| v.to_array().iter().filter(|&&x| x > alpha).count())
        .sum();
    let pass_fraction = passing as f64 / 3.0 / pixels as f64;
    let min_p = p
        .iter()
        .flat_map(|v| v.to_array())
        .fold(f64::INFINITY, f64::min);
    let passed = passing as f64 / 3.0 >= 0.9975 * pixels as f64;
    let outcome = Outcome {
        name: case.name.clone(),
        plant,
        pixels,
        spp,
        pass_fraction,
        min_p,
        alpha,
        passed,
        seconds,
    };
    if !passed || plant != Plant::None {
        let dir = out_dir.join(case_dir_name(case, plant));
        let img = |pixels: Vec<[f32; 3]>| RgbImage {
            width: reference.width,
            height: reference.height,
            pixels,
        };
        let meta = Metadata::new();
        output::write_exr(&dir.join("image.exr"), &img(image.clone()), &meta)?;
        output::write_exr(&dir.join("ref.exr"), &reference, &meta)?;
        output::write_exr(&dir.join("var.exr"), &variance, &meta)?;
        let err = image
            .iter()
            .zip(&reference.pixels)
            .map(|(a, b)| [0, 1, 2].map(|c| (a[c] - b[c]).abs()))
            .collect();
        output::write_exr(&dir.join("error.exr"), &img(err), &meta)?;
        let pv = p.iter().map(|v| v.as_vec3().to_array()).collect();
        output::write_exr(&dir.join("p_value.exr"), &img(pv), &meta)?;
    }
    Ok(outcome)
}

fn case_dir_name(case: &Case, plant: Plant) -> String {
    let base = case.name.replace('/', "__");
    match plant {
        Plant::None => base,
        p => format!(
            "{base}__planted_{}",
            plant_name(p).replace([' ', '×', '↔'], "_")
        ),
    }
}

pub fn plant_name(p: Plant) -> String {
    match p {
        Plant::None => "none".into(),
        Plant::MaxDepth(d) => format!("max_depth {d:+}"),
        Plant::SwapRoughDielectric => "GGX<->Beckmann (roughdielectric)".into(),
        Plant::ReflectanceScale(s) => format!("reflectance x{s:.2}"),
        Plant::PrincipalPointFlip => "principal point negated".into(),
        Plant::FocusScale(f) => format!("focus_distance x{f:.2}"),
        Plant::OrthoScale(f) => format!("orthographic scale x{f:.2}"),
        Plant::PlyFlags => "PLY face_normals and flip_tex_coords negated".into(),
        Plant::RectangleFlip => "rectangle turned over".into(),
        Plant::SphereLuzUv => "sphere uv in luz's frame".into(),
        Plant::CubeUvTurn => "cube faces' uv turned by 90°".into(),
        Plant::DiskTurned => "disk turned over".into(),
        Plant::CylinderTurned => "cylinder turned 90° about its axis".into(),
        Plant::SerializedFaceNormals => "serialized face_normals negated".into(),
        Plant::FlipIgnored => "flip_normals ignored".into(),
        Plant::CropShift => "crop window one pixel to the right".into(),
        Plant::ThinUntinted => "thindielectric transmittance untinted".into(),
        Plant::SpotSmoothstep => "spot with pbrt's smoothstep ramp".into(),
        Plant::SpotUpFlip => "spot texture turned by 180°".into(),
        Plant::ProjectorUpFlip => "projector image turned by 180°".into(),
        Plant::BlendSwap => "blendbsdf's two BSDFs swapped".into(),
        Plant::GroupTransformIgnored => "shapegroup shapes' to_world ignored".into(),
        Plant::NormalsNotComputed => "vertex normals not computed".into(),
        Plant::NormalMapGreenFlip => "normal map constants' green channel inverted".into(),
        Plant::NormalMapSrgb => "normal map bitmaps decoded from sRGB".into(),
        Plant::BumpScaleNegated => "bump map scale negated".into(),
        Plant::AreaRadianceScale(s) => format!("area emitters × {s}"),
        Plant::AttributeKindSwap => "mesh attributes vertex_ and face_ swapped".into(),
    }
}

/// The planted defects and the scene (by name suffix) each is applied to. The distribution
/// swap goes on the point-light grid: its sharp highlights on the rough glass spheres (α 0.02
/// and 0.1) show the tails in which GGX and Beckmann differ; under the smooth museum map the
/// swap stays within the test's noise (99.97 % pass).
pub fn planted() -> Vec<(&'static str, Plant)> {
    vec![
        ("test_envmap_path", Plant::MaxDepth(1)),
        ("test_envmap_path", Plant::MaxDepth(-1)),
        ("test_pointlight_path", Plant::SwapRoughDielectric),
        ("test_pointlight_path", Plant::ReflectanceScale(1.10)),
        // tests/mitsuba_cameras (each camera's own parameter).
        ("test_perspective_ppo_path", Plant::PrincipalPointFlip),
        ("test_thinlens_path", Plant::FocusScale(0.8)),
        ("test_orthographic_path", Plant::OrthoScale(1.05)),
        ("test_shape_ply_path", Plant::PlyFlags),
        ("test_shape_rectangle_path", Plant::RectangleFlip),
        ("test_shape_sphere_path", Plant::SphereLuzUv),
        ("test_shape_cube_path", Plant::CubeUvTurn),
        ("test_shape_disk_path", Plant::DiskTurned),
        ("test_shape_cylinder_path", Plant::CylinderTurned),
        ("test_shape_serialized_path", Plant::SerializedFaceNormals),
        ("test_shape_flip_normals_path", Plant::FlipIgnored),
        ("test_film_crop_path", Plant::CropShift),
        ("test_bsdf_thindielectric_path", Plant::ThinUntinted),
        ("test_emitter_spot_path", Plant::SpotSmoothstep),
        ("test_emitter_spot_path", Plant::SpotUpFlip),
        ("test_emitter_projector_path", Plant::ProjectorUpFlip),
        ("test_bsdf_blendbsdf_path", Plant::BlendSwap),
        ("test_shape_instance_path", Plant::GroupTransformIgnored),
        ("test_shape_ply_normals_path", Plant::NormalsNotComputed),
        ("test_bsdf_normalmap_path", Plant::NormalMapGreenFlip),
        ("test_bsdf_normalmap_path", Plant::NormalMapSrgb),
        ("test_bsdf_bumpmap_path", Plant::BumpScaleNegated),
        (
            "test_shape_sphere_emitter_path",
            Plant::AreaRadianceScale(1.1),
        ),
        (
            "test_shape_disk_emitter_path",
            Plant::AreaRadianceScale(1.1),
        ),
        (
            "test_shape_cylinder_emitter_path",
            Plant::AreaRadianceScale(1.1),
        ),
        ("test_texture_mesh_attribute_path", Plant::AttributeKindSwap),
    ]
}

/// Runs every case (and, with `with_planted`, the planted defects) in render core `core`,
/// printing one line each; returns true when every real scene passes and every planted defect
/// fails.
pub fn run_suite(
    root: &Path,
    (threads, core): (usize, Core),
    out_dir: &Path,
    filter: &str,
    with_planted: bool,
) -> Result<bool> {
    let t0 = Instant::now();
    let cases: Vec<Case> = find_cases(root)?
        .into_iter()
        .filter(|c| c.name.contains(filter))
        .collect();
    if cases.is_empty() {
        bail!(
            "no scene with references under {}/tests/scenes matches `{filter}`",
            root.display()
        );
    }
    println!(
        "{:<48} {:>8} {:>10} {:>11} {:>7} {:>7}",
        "scene", "spp", "pass", "min p", "verdict", "time s"
    );
    let mut ok = true;
    let row = |o: &Outcome, label: &str, want_pass: bool| {
        let verdict = match (o.passed, want_pass) {
            (true, true) => "pass",
            (false, true) => "FAIL",
            (false, false) => "fails",
            (true, false) => "PASSES",
        };
        println!(
            "{:<48} {:>8} {:>9.4}% {:>11.3e} {:>7} {:>7.1}",
            label,
            o.spp,
            o.pass_fraction * 100.0,
            o.min_p,
            verdict,
            o.seconds
        );
        o.passed == want_pass
    };
    for c in &cases {
        match run_case(c, Plant::None, (threads, core), out_dir) {
            Ok(o) => ok &= row(&o, &c.name, true),
            Err(e) => {
                println!("{:<48} error: {e:#}", c.name);
                ok = false;
            }
        }
    }
    if with_planted {
        println!("planted defects (each must fail; fail fraction = 1 − pass):");
        for (scene, plant) in planted() {
            let Some(c) = cases.iter().find(|c| c.name.ends_with(scene)) else {
                continue;
            };
            let label = format!("{} [{}]", c.name, plant_name(plant));
            match run_case(c, plant, (threads, core), out_dir) {
                Ok(o) => {
                    ok &= row(&o, &label, false);
                    println!("    fail fraction {:.4}%", (1.0 - o.pass_fraction) * 100.0);
                }
                Err(e) => {
                    println!("{label:<48} error: {e:#}");
                    ok = false;
                }
            }
        }
    }
    println!(
        "mitsuba-test: {} in {:.1} s (α per channel = 1 − 0.99^(1/pixels); pass = p > α for ≥ 99.75 % of pixel-channels)",
        if ok { "OK" } else { "FAILED" },
        t0.elapsed().as_secs_f64()
    );
    Ok(ok)
}
