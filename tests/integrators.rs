//! Integrators: strategy agreement (light, bsdf, mis estimate one integral), furnace tests that
//! can fail, a low-spp Cornell box against a high-spp render of itself, and determinism
//! across threads, crops and sample ranges.

mod common;

use common::scenes::{agree, assert_finite, load_path, load_toml, render_film, repo, temp_dir};
use glam::DVec3;
use luz::render::{RenderSettings, render};

/// Every estimator test runs with both samplers: a sampler changes the error, never the mean.
const SAMPLERS: [&str; 2] = ["independent", "sobol"];

fn sampler_override(sampler: &str) -> String {
    format!("render.sampler=\"{sampler}\"")
}

/// Floor, a plastic sphere and a diffuse box-ish sphere; the light is appended per case.
const STAGE: &str = include_str!("scenes/integrators_stage.toml");

const AREA: &str = include_str!("scenes/integrators_area.toml");

const SPHERE: &str = include_str!("scenes/integrators_sphere.toml");

fn env_light(sampling: &str) -> String {
    let sky = repo().join("scenes/textures/sky.exr");
    format!(
        "\n[[lights]]\ntype = \"envmap\"\nfile = \"{}\"\nsampling = \"{sampling}\"\nscale = 0.5\n",
        sky.display()
    )
}

/// Every strategy estimates the same integral: image means agree within 3 combined standard
/// errors (the σ of each mean comes from the per-pixel sample variances).
#[test]
fn light_bsdf_and_mis_agree() {
    let cases: Vec<(&str, String, u32)> = vec![
        ("area", AREA.to_string(), 256),
        ("sphere-solid-angle", SPHERE.to_string(), 256),
        (
            "sphere-area",
            SPHERE.replace(
                "emission = [8.0, 8.0, 8.0]",
                "emission = [8.0, 8.0, 8.0]\nsampling = \"area\"",
            ),
            256,
        ),
        ("env-importance", env_light("importance"), 128),
        (
            "constant-uniform",
            "\n[[lights]]\ntype = \"constant\"\nradiance = [0.8, 0.9, 1.0]\n".to_string(),
            128,
        ),
    ];
    for (name, light, spp) in cases {
        for (integrator, sampler) in ["direct", "path"]
            .into_iter()
            .flat_map(|i| SAMPLERS.map(|s| (i, s)))
        {
            let text = format!("{STAGE}{light}");
            let mut estimates = Vec::new();
            for strategy in ["light", "bsdf", "mis"] {
                let ov_i = format!("render.integrator=\"{integrator}\"");
                let ov_s = format!("render.strategy=\"{strategy}\"");
                let ov_r = sampler_override(sampler);
                let scene = load_toml(&format!("agree-{name}"), &text, &[&ov_i, &ov_s, &ov_r]);
                let film = render_film(&scene, spp, 11);
                assert_finite(&film, name);
                estimates.push((strategy, film.mean_and_se()));
            }
            for i in 0..3 {
                for j in i + 1..3 {
                    let (a, b) = (estimates[i], estimates[j]);
                    assert!(
                        agree(a.1, b.1, 3.0),
                        "{name}/{integrator}/{sampler}: {} {:?} vs {} {:?}",
                        a.0,
                        a.1,
                        b.0,
                        b.1
                    );
                }
            }
            // The means must be resolved well enough for the agreement to mean something.
            let (m, se) = estimates[2].1;
            assert!(
                se.max_element() < 0.05 * m.max_element(),
                "{name}: σ {se} too large for mean {m}"
            );
        }
    }
}

/// An inward-facing closed mesh (a UV sphere, radius 1) as OBJ text.
fn inside_out_sphere_obj(n_theta: usize, n_phi: usize) -> String {
    let mut s = String::from("o shell\n");
    for i in 0..=n_theta {
        let t = std::f64::consts::PI * i as f64 / n_theta as f64;
        for j in 0..n_phi {
            let p = std::f64::consts::TAU * j as f64 / n_phi as f64;
            s += &format!(
                "v {} {} {}\n",
                t.sin() * p.cos(),
                t.cos(),
                t.sin() * p.sin()
            );
        }
    }
    let idx = |i: usize, j: usize| i * n_phi + (j % n_phi) + 1;
    for i in 0..n_theta {
        for j in 0..n_phi {
            let (a, b, c, d) = (idx(i, j), idx(i, j + 1), idx(i + 1, j + 1), idx(i + 1, j));
            // Winding chosen so (v1 − v0) × (v2 − v0) points to the centre.
            if i != 0 {
                s += &format!("f {a} {d} {b}\n");
            }
            if i != n_theta - 1 {
                s += &format!("f {b} {d} {c}\n");
            }
        }
    }
    s
}

/// pbrt-v4's concave furnace: inside a closed surface of albedo ρ = 0.5 emitting Le = 0.5,
/// L = Le / (1 − ρ) = 1 everywhere; every bounce matters, so this fails on any lost or double
/// counted path segment.
#[test]
fn concave_furnace_renders_one() {
    let path = concave_furnace("furnace");
    for (strategy, sampler) in ["light", "bsdf", "mis"]
        .into_iter()
        .flat_map(|t| SAMPLERS.map(|s| (t, s)))
    {
        let ov = [
            format!("render.strategy=\"{strategy}\""),
            sampler_override(sampler),
        ];
        let scene = load_path(&path, &[&ov[0], &ov[1]]);
        assert!(scene.accel.robust(), "robust traversal is the default");
        assert_furnace_one(&scene, &format!("{strategy}/{sampler}"));
    }
}

/// The same furnace with Embree's robust traversal off (`render.bvh_robust = false`): the
/// shell's 2,208 triangles share every edge, so rays that slipped between them would lose
/// energy and the mean would fall below 1.
#[test]
fn concave_furnace_renders_one_without_robust_traversal() {
    let path = concave_furnace("furnace-fast");
    let scene = load_path(&path, &["render.bvh_robust=false"]);
    assert!(
        !scene.accel.robust(),
        "render.bvh_robust = false reaches Embree"
    );
    assert_furnace_one(&scene, "non-robust");
}

/// The concave furnace's scene file (in a fresh directory named `name`).
fn concave_furnace(name: &str) -> std::path::PathBuf {
    let dir = temp_dir(name);
    std::fs::write(dir.join("shell.obj"), inside_out_sphere_obj(24, 48)).unwrap();
    let text = r#"
[camera]
from = [0.0, 0.0, 0.0]
to = [0.0, 0.0, -1.0]
fov = 90
resolution = [8, 8]

[render]
max_depth = 400
rr_depth = 3

[materials.half]
type = "diffuse"
reflectance = [0.5, 0.5, 0.5]

[[shapes]]
type = "obj"
file = "shell.obj"
material = "half"
[shapes.emitter]
emission = [0.5, 0.5, 0.5]
"#;
    let path = dir.join("furnace.toml");
    std::fs::write(&path, text).unwrap();
    path
}

/// The furnace renders 1 within 3 standard errors (512 spp, seed 5), with σ small enough to
/// mean something.
fn assert_furnace_one(scene: &luz::scene::Scene, what: &str) {
    let film = render_film(scene, 512, 5);
    let (m, se) = film.mean_and_se();
    let err = (m - DVec3::ONE).abs();
    assert!(
        err.cmple(se * 3.0 + 1e-9).all(),
        "{what}: mean {m} ± {se}, expected 1"
    );
    assert!(
        se.max_element() < 0.01,
        "{what}: σ {se} too large to test anything"
    );
}

/// A white Lambertian sphere under a constant environment of radiance 1 renders 1 everywhere
/// (the sphere is convex: every point sees the whole hemisphere of sky).
#[test]
fn white_object_under_constant_environment_renders_one() {
    let text = r#"
[camera]
from = [0.0, 0.0, 3.0]
to = [0.0, 0.0, 0.0]
fov = 50
resolution = [12, 12]

[materials.white]
type = "diffuse"
reflectance = [1.0, 1.0, 1.0]

[[shapes]]
type = "sphere"
radius = 1.0
material = "white"

[[lights]]
type = "constant"
radiance = [1.0, 1.0, 1.0]
sampling = "cosine"
"#;
    for (integrator, sampler) in ["direct", "path"]
        .into_iter()
        .flat_map(|i| SAMPLERS.map(|s| (i, s)))
    {
        for strategy in ["light", "bsdf", "mis"] {
            let ov = [
                format!("render.integrator=\"{integrator}\""),
                format!("render.strategy=\"{strategy}\""),
                sampler_override(sampler),
            ];
            let scene = load_toml("white-furnace", text, &[&ov[0], &ov[1], &ov[2]]);
            let film = render_film(&scene, 64, 3);
            for i in 0..film.sum.len() {
                let m = film.mean(i);
                let tol = film.std_error(i) * 4.0 + DVec3::splat(1e-5);
                assert!(
                    (m - DVec3::ONE).abs().cmple(tol).all(),
                    "{integrator}/{strategy}/{sampler} pixel {i}: {m}"
                );
            }
        }
    }
}

/// The default Cornell box at 4 spp: no non-finite pixel, and its mean agrees with a 64 spp
/// render of itself (another seed) within 3σ.
#[test]
fn cornell_box_low_spp_agrees_with_high_spp() {
    for sampler in SAMPLERS {
        let scene = load_path(
            &repo().join("scenes/cornell.toml"),
            &["camera.resolution=[48,48]", &sampler_override(sampler)],
        );
        let low = render_film(&scene, 4, 1);
        let high = render_film(&scene, 64, 2);
        assert_finite(&low, "cornell 4 spp");
        assert_finite(&high, "cornell 64 spp");
        assert!(
            agree(low.mean_and_se(), high.mean_and_se(), 3.0),
            "{sampler}: {:?} vs {:?}",
            low.mean_and_se(),
            high.mean_and_se()
        );
    }
}

fn cornell_small(sampler: &str) -> luz::scene::Scene {
    let scene = load_path(
        &repo().join("scenes/cornell.toml"),
        &["camera.resolution=[40,30]", &sampler_override(sampler)],
    );
    assert_eq!(scene.integrator.sampler.name(), sampler);
    scene
}

#[test]
fn path_tracer_is_deterministic_across_threads_and_crops() {
    for sampler in SAMPLERS {
        deterministic_across_threads_and_crops(sampler);
    }
}

fn deterministic_across_threads_and_crops(sampler: &str) {
    let scene = cornell_small(sampler);
    let mut s = RenderSettings {
        spp: 4,
        seed: 3,
        threads: 1,
        integrator: scene.integrator,
        ..Default::default()
    };
    let one = render(&scene, &s).unwrap().film;
    s.threads = 2;
    s.pass_spp = 3;
    let two = render(&scene, &s).unwrap().film;
    assert_eq!(
        one.sum, two.sum,
        "thread count or pass size changed the pixels"
    );
    assert_eq!(one.sum_sq, two.sum_sq);
    s.crop = Some([7, 5, 29, 23]);
    let crop = render(&scene, &s).unwrap().film;
    assert_eq!((crop.width, crop.height), (22, 18));
    for y in 0..crop.height {
        for x in 0..crop.width {
            let (a, b) = (crop.index(x, y), one.index(x + 7, y + 5));
            assert_eq!(crop.sum[a], one.sum[b], "crop pixel ({x},{y})");
            assert_eq!(crop.count[a], one.count[b]);
        }
    }
}

/// Samples [0, 3) plus [3, 7) equal samples [0, 7): the same per-sample values, summed in
/// another grouping. Bound: each sum differs by at most a few f64 ulps of the sum of |values|
/// (≤ 1e-12 relative here), far below f32 output precision.
#[test]
fn two_sample_ranges_sum_to_the_whole() {
    for sampler in SAMPLERS {
        sample_ranges_sum_to_the_whole(sampler);
    }
}

fn sample_ranges_sum_to_the_whole(sampler: &str) {
    let scene = cornell_small(sampler);
    let base = RenderSettings {
        seed: 9,
        integrator: scene.integrator,
        ..Default::default()
    };
    let whole = render(
        &scene,
        &RenderSettings {
            spp: 7,
            ..base.clone()
        },
    )
    .unwrap()
    .film;
    let a = render(
        &scene,
        &RenderSettings {
            spp: 3,
            ..base.clone()
        },
    )
    .unwrap()
    .film;
    let b = render(
        &scene,
        &RenderSettings {
            spp: 4,
            sample_start: 3,
            ..base
        },
    )
    .unwrap()
    .film;
    for i in 0..whole.sum.len() {
        assert_eq!(whole.count[i], a.count[i] + b.count[i]);
        let merged = a.sum[i] + b.sum[i];
        let bound = whole.sum[i].abs() * 1e-12 + DVec3::splat(1e-300);
        assert!(
            (merged - whole.sum[i]).abs().cmple(bound).all(),
            "pixel {i}: {merged} vs {}",
            whole.sum[i]
        );
    }
}
