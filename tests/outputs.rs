//! Production outputs: AOV layers (values, determinism, part files and merges), the
//! target-error stop (against an exact image, and its determinism), and the PNG preview
//! (tone curves, exposure, dither, error map), through the library and the `luz` binary.

mod common;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use common::scenes::{load_path, load_toml, repo, temp_dir};
use glam::DVec3;
use luz::film::Film;
use luz::film::aov::Channel;
use luz::geometry::Ray;
use luz::render::target::{self, Target, render_to_target};
use luz::render::{Control, RenderSettings, render};
use luz::scene::Scene;

fn luz(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_luz"))
        .args(args)
        .output()
        .expect("run luz")
}

fn ok(args: &[&str]) -> String {
    let out = luz(args);
    let err = String::from_utf8_lossy(&out.stderr).to_string();
    assert!(out.status.success(), "luz {args:?} failed: {err}");
    err
}

/// Exit 3: stopped early with the work saved.
fn stopped(args: &[&str]) -> String {
    let out = luz(args);
    let err = String::from_utf8_lossy(&out.stderr).to_string();
    assert_eq!(out.status.code(), Some(3), "luz {args:?}: {err}");
    err
}

fn fails_with(args: &[&str], needle: &str) {
    let out = luz(args);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "luz {args:?}: {err}");
    assert!(
        err.contains(needle),
        "luz {args:?}: expected `{needle}` in: {err}"
    );
}

fn s(p: &Path) -> String {
    p.to_str().unwrap().to_string()
}

fn settings(scene: &Scene, spp: u32, seed: u64) -> RenderSettings {
    RenderSettings {
        spp,
        seed,
        integrator: scene.integrator,
        ..Default::default()
    }
}

fn channel<'a>(chs: &'a [Channel], name: &str) -> &'a [f32] {
    &chs.iter()
        .find(|c| c.name == name)
        .unwrap_or_else(|| panic!("no channel {name}"))
        .data
}

fn cornell() -> String {
    s(&repo().join("scenes/cornell.toml"))
}

/// A diffuse floor seen from above, and a mirror (Schlick F = 1) at 45° reflecting a
/// coloured wall.
const AOV_SCENE: &str = include_str!("scenes/outputs_aov_scene.toml");

#[test]
fn albedo_normal_and_depth_follow_specular_chains() {
    let scene = load_toml("aov-mirror", AOV_SCENE, &[]);
    let film = render(&scene, &settings(&scene, 4, 1)).unwrap().film;
    let aov = film.aov.as_ref().expect("AOV sums");
    let c = film.index(4, 4);
    let n = film.count[c] as f64;
    let albedo = aov.albedo[c] / n;
    let normal = aov.normal[c] / n;
    let depth = aov.depth[c] / n;
    // Through a mirror of reflectance 1: the wall's albedo and normal (facing the ray), and
    // the distance to the mirror, the first hit.
    assert!(
        (albedo - DVec3::new(0.2, 0.7, 0.3)).abs().max_element() < 1e-6,
        "{albedo}"
    );
    assert!((normal - DVec3::X).abs().max_element() < 1e-6, "{normal}");
    assert!((depth - 1.0).abs() < 1e-5, "{depth}");
}

#[test]
fn aov_layers_on_a_plane_are_exact_and_misses_are_zero() {
    let scene = load_toml(
        "aov-plane",
        r#"
[camera]
from = [0.0, 2.0, 0.0]
to = [0.0, 0.0, 0.0]
up = [0.0, 0.0, -1.0]
fov = 90
resolution = [16, 16]

[film]
jitter = false
aovs = ["albedo", "normal", "depth"]

[materials.floor]
type = "diffuse"
reflectance = [0.6, 0.5, 0.4]

[[shapes]] # covers only the left half of the view
type = "quad"
vertices = [[-5, 0, -5], [-5, 0, 5], [0, 0, 5], [0, 0, -5]]
material = "floor"

[[lights]]
type = "point"
position = [0.0, 1.0, 0.0]
intensity = [1.0, 1.0, 1.0]
"#,
        &[],
    );
    let film = render(&scene, &settings(&scene, 3, 2)).unwrap().film;
    let aov = film.aov.as_ref().unwrap();
    for y in 0..16 {
        for x in 0..16 {
            let i = film.index(x, y);
            let n = film.count[i] as f64;
            let ray = scene.camera.generate_ray(x as f32 + 0.5, y as f32 + 0.5);
            let d = ray.d.as_dvec3().normalize();
            if x < 8 {
                assert!((aov.albedo[i] / n - DVec3::new(0.6, 0.5, 0.4)).length() < 1e-6);
                assert!((aov.normal[i] / n - DVec3::Y).length() < 1e-6);
                // Camera height 2 over the floor: distance 2 / cos.
                let want = 2.0 / -d.y;
                assert!(
                    (aov.depth[i] / n - want).abs() < 1e-5 * want,
                    "pixel {x},{y}"
                );
            } else {
                assert_eq!(aov.albedo[i], DVec3::ZERO);
                assert_eq!(aov.normal[i], DVec3::ZERO);
                assert_eq!(aov.depth[i], 0.0);
            }
        }
    }
}

#[test]
fn aovs_keep_the_beauty_bit_identical_and_are_deterministic() {
    let plain = load_path(
        &repo().join("scenes/cornell.toml"),
        &["camera.resolution=[24,20]"],
    );
    let with = load_path(
        &repo().join("scenes/cornell.toml"),
        &[
            "camera.resolution=[24,20]",
            "film.aovs=[\"albedo\",\"normal\",\"depth\"]",
        ],
    );
    assert!(!plain.aovs.per_sample() && with.aovs.per_sample());
    let a = render(&plain, &settings(&plain, 5, 3)).unwrap().film;
    let b = render(&with, &settings(&with, 5, 3)).unwrap().film;
    assert!(a.aov.is_none());
    assert_eq!(a.sum, b.sum, "the beauty pass does not depend on the AOVs");
    assert_eq!(a.sum_sq, b.sum_sq);
    // Threads and pass size.
    let run = |threads: usize, pass_spp: u32| {
        let s = RenderSettings {
            threads,
            pass_spp,
            ..settings(&with, 5, 3)
        };
        render(&with, &s).unwrap().film
    };
    let (c, d) = (run(1, 1), run(2, 3));
    assert_eq!(c.aov, d.aov);
    assert_eq!(b.aov, c.aov);
    // A crop holds exactly the whole render's pixels.
    let crop = render(
        &with,
        &RenderSettings {
            crop: Some([5, 3, 17, 19]),
            ..settings(&with, 5, 3)
        },
    )
    .unwrap()
    .film;
    let (wa, ca) = (b.aov.as_ref().unwrap(), crop.aov.as_ref().unwrap());
    for y in 0..16 {
        for x in 0..12 {
            let (i, j) = (b.index(x + 5, y + 3), crop.index(x, y));
            assert_eq!(wa.albedo[i], ca.albedo[j]);
            assert_eq!(wa.normal[i], ca.normal[j]);
            assert_eq!(wa.depth[i], ca.depth[j]);
        }
    }
}

#[test]
fn cli_writes_every_layer_as_named_exr_channels() {
    let dir = temp_dir("aov-cli");
    let out = dir.join("a.exr");
    ok(&[
        "render",
        &cornell(),
        "-o",
        &s(&out),
        "--spp",
        "6",
        "--seed",
        "4",
        "--set",
        "camera.resolution=[20,16]",
        "--aov",
        "albedo,normal,depth,variance,samples",
    ]);
    let chs = luz::output::read_exr_channels(&out).unwrap();
    let mut names: Vec<&str> = chs.iter().map(|c| c.name.as_str()).collect();
    names.sort();
    let want = [
        "B",
        "G",
        "R",
        "albedo.B",
        "albedo.G",
        "albedo.R",
        "depth.Z",
        "normal.X",
        "normal.Y",
        "normal.Z",
        "samples",
        "variance.B",
        "variance.G",
        "variance.R",
    ];
    assert_eq!(names, want);
    // The beauty still reads as RGB, and the layers agree with a library render.
    let (img, _) = luz::output::read_exr(&out).unwrap();
    let scene = load_path(
        &repo().join("scenes/cornell.toml"),
        &[
            "camera.resolution=[20,16]",
            "film.aovs=[\"albedo\",\"normal\",\"depth\"]",
        ],
    );
    let film = render(&scene, &settings(&scene, 6, 4)).unwrap().film;
    assert_eq!(img.pixels, film.image());
    let aov = film.aov.as_ref().unwrap();
    for i in 0..film.count.len() {
        assert_eq!(channel(&chs, "samples")[i], 6.0);
        let var = film.variance(i) / 6.0;
        assert_eq!(channel(&chs, "variance.G")[i], var.y as f32);
        assert_eq!(channel(&chs, "albedo.R")[i], (aov.albedo[i].x / 6.0) as f32);
        assert_eq!(channel(&chs, "normal.Z")[i], (aov.normal[i].z / 6.0) as f32);
        assert_eq!(channel(&chs, "depth.Z")[i], (aov.depth[i] / 6.0) as f32);
        for v in ["albedo.R", "albedo.G", "albedo.B"] {
            assert!((0.0..=1.0).contains(&channel(&chs, v)[i]));
        }
        assert!(channel(&chs, "depth.Z")[i].is_finite());
    }
    // Bad requests: an unknown layer, layers into a PNG.
    let c = cornell();
    fails_with(
        &[
            "render",
            &c,
            "-o",
            &s(&dir.join("x.exr")),
            "--aov",
            "albedo,nromal",
        ],
        "nromal",
    );
    fails_with(
        &["render", &c, "-o", &s(&dir.join("x.png")), "--aov", "depth"],
        "need an .exr output",
    );
}

fn render_cli(dir: &Path, name: &str, extra: &[&str]) -> PathBuf {
    let out = dir.join(name);
    let mut args = vec![
        "render".to_string(),
        cornell(),
        "-o".into(),
        s(&out),
        "--seed".into(),
        "5".into(),
        "--threads".into(),
        "2".into(),
        "--set".into(),
        "camera.resolution=[24,18]".into(),
        "--aov".into(),
        "albedo,normal,depth,variance,samples".into(),
    ];
    args.extend(extra.iter().map(|a| a.to_string()));
    let refs: Vec<&str> = args.iter().map(String::as_str).collect();
    ok(&refs);
    out
}

#[test]
fn part_files_carry_the_layers_and_merge_them() {
    let dir = temp_dir("aov-parts");
    let single = render_cli(&dir, "single.exr", &["--spp", "6"]);
    let single = luz::output::read_exr_channels(&single).unwrap();
    for split in ["tiles", "samples"] {
        let mut files = Vec::new();
        for i in 0..2 {
            let name = format!("{split}-{i}.exr");
            files.push(render_cli(
                &dir,
                &name,
                &["--spp", "6", "--part", &format!("{i}/2"), "--split", split],
            ));
        }
        let merged = dir.join(format!("merged-{split}.exr"));
        ok(&["merge", "-o", &s(&merged), &s(&files[0]), &s(&files[1])]);
        let m = luz::output::read_exr_channels(&merged).unwrap();
        assert_eq!(m.len(), single.len());
        for c in &single {
            let got = channel(&m, &c.name);
            for (a, b) in got.iter().zip(&c.data) {
                if split == "tiles" {
                    assert_eq!(a.to_bits(), b.to_bits(), "{split} {}", c.name);
                } else {
                    // Bounded: the same f64 sums added in another order (README).
                    assert!(
                        (a - b).abs() <= 1e-5 * b.abs().max(1e-3),
                        "{} {a} {b}",
                        c.name
                    );
                }
            }
        }
    }
}

/// A diffuse plane under a sphere light, direct lighting, pixel centres only: every pixel's
/// exact value is known (E = πL sin²α cosθ on the plane; L on the sphere).
const SPHERE_OVER_PLANE: &str = include_str!("scenes/outputs_sphere_over_plane.toml");

const L: f64 = 4.0;
const RHO: f64 = 0.8;
const CENTER: DVec3 = DVec3::new(0.0, 0.6, 0.0);
const RADIUS: f64 = 0.5;

fn exact_image(scene: &Scene) -> Vec<[f64; 3]> {
    let (w, h) = (scene.camera.width, scene.camera.height);
    let mut out = Vec::new();
    for y in 0..h {
        for x in 0..w {
            let ray: Ray = scene.camera.generate_ray(x as f32 + 0.5, y as f32 + 0.5);
            let v = match scene.intersect(&ray) {
                None => 0.0,
                Some(hit) if scene.shapes[hit.shape].light.is_some() => L,
                Some(hit) => {
                    let p = hit.p.as_dvec3();
                    let to = CENTER - p;
                    let d = to.length();
                    let sin2 = (RADIUS / d).powi(2);
                    let cos = to.y / d;
                    // Lo = (ρ/π) E = ρ L sin²α cos θ.
                    RHO * L * sin2 * cos
                }
            };
            out.push([v; 3]);
        }
    }
    out
}

fn true_relmse(film: &Film, exact: &[[f64; 3]]) -> f64 {
    let img = film.image();
    let mut sum = 0.0;
    for (a, b) in img.iter().zip(exact) {
        for c in 0..3 {
            let d = a[c] as f64 - b[c];
            sum += d * d / (b[c] * b[c] + luz::tools::diff::DEFAULT_EPSILON);
        }
    }
    sum / (3 * img.len()) as f64
}

fn to_target(scene: &Scene, s: &RenderSettings, t: &Target) -> target::TargetResult {
    render_to_target(scene, s, t, None, &mut |_, _| Control::Continue).unwrap()
}

/// The estimate is the variance of the mean of independent samples, so this test pins the
/// `independent` sampler (the scene's default is `sobol`, whose true error at the same stop is
/// far lower: see `target_stop_with_sobol_is_conservative`).
#[test]
fn target_stop_meets_the_true_error_of_an_exact_image() {
    let scene = load_toml(
        "target-exact",
        SPHERE_OVER_PLANE,
        &["render.sampler=\"independent\""],
    );
    let exact = exact_image(&scene);
    for x in [1e-3, 1e-4] {
        let t = Target::new(x, 16, 1 << 16).unwrap();
        let r = to_target(&scene, &settings(&scene, 0, 11), &t);
        assert!(r.reached, "target {x} not reached by {} spp", r.spp);
        assert!(
            t.is_check(r.spp),
            "stopped at {} spp, not a scheduled check",
            r.spp
        );
        assert!(r.estimate <= x);
        let truth = true_relmse(&r.result.film, &exact);
        eprintln!(
            "target {x:e}: stop at {} spp, estimate {:.3e}, true relMSE {truth:.3e}",
            r.spp, r.estimate
        );
        assert!(
            truth <= 1.5 * x && truth >= x / 1.5,
            "target {x:e}: true relMSE {truth:.3e} at {} spp",
            r.spp
        );
        // It did not stop at the previous check: there the estimate was above the target.
        if r.checks.len() >= 2 {
            assert!(r.checks[r.checks.len() - 2].1 > x);
        }
    }
    // Planted mutation: an estimate divided by n once too often (s²/n² instead of s²/n)
    // stops far too early, and the same bound catches it.
    let x = 1e-3;
    let mut spp = target::next_scheduled(0);
    let film = loop {
        let film = render(&scene, &settings(&scene, spp, 11)).unwrap().film;
        if target::estimate(&film) / spp as f64 <= x {
            break film;
        }
        spp = target::next_scheduled(spp + 1);
    };
    let truth = true_relmse(&film, &exact);
    assert!(
        truth > 1.5 * x,
        "the mutated stop went unnoticed: {truth:.3e} at {spp} spp"
    );
}

/// With `sobol` (the default) the estimate is still that of independent samples, and on this
/// smooth image the true error at the stop is far below the target (measured: 1.4e-5 at a
/// 1e-3 target, 79 spp); the test holds it at or below the target.
#[test]
fn target_stop_with_sobol_is_conservative() {
    let scene = load_toml("target-sobol", SPHERE_OVER_PLANE, &[]);
    assert_eq!(scene.integrator.sampler, luz::sampling::SamplerKind::Sobol);
    let exact = exact_image(&scene);
    for x in [1e-3, 1e-4] {
        let t = Target::new(x, 16, 1 << 16).unwrap();
        let r = to_target(&scene, &settings(&scene, 0, 11), &t);
        assert!(r.reached && r.estimate <= x);
        let truth = true_relmse(&r.result.film, &exact);
        eprintln!(
            "sobol, target {x:e}: stop at {} spp, true relMSE {truth:.3e}",
            r.spp
        );
        assert!(
            truth <= x,
            "target {x:e}: true relMSE {truth:.3e} at {} spp",
            r.spp
        );
    }
}

#[test]
fn target_stop_is_the_same_for_threads_pass_sizes_and_a_resume() {
    let scene = load_toml(
        "target-det",
        SPHERE_OVER_PLANE,
        &["camera.resolution=[20,20]"],
    );
    let t = Target::new(2e-3, 16, 4096).unwrap();
    let base = settings(&scene, 0, 3);
    let one = to_target(
        &scene,
        &RenderSettings {
            threads: 1,
            ..base.clone()
        },
        &t,
    );
    assert!(one.reached && one.spp > 16, "stop {} spp", one.spp);
    for (threads, pass) in [(2, 1), (2, 7), (1, 64)] {
        let s = RenderSettings {
            threads,
            pass_spp: pass,
            ..base.clone()
        };
        let r = to_target(&scene, &s, &t);
        assert_eq!(r.spp, one.spp, "threads {threads}, pass {pass}");
        assert_eq!(r.result.film.sum, one.result.film.sum);
        assert_eq!(r.result.film.sum_sq, one.result.film.sum_sq);
    }
    // Resume from a film of 23 samples (between two checks) and from one of exactly 20.
    for k in [23, 20] {
        let part = render(
            &scene,
            &RenderSettings {
                spp: k,
                ..base.clone()
            },
        )
        .unwrap()
        .film;
        let r = render_to_target(&scene, &base, &t, Some((&part, k)), &mut |_, _| {
            Control::Continue
        })
        .unwrap();
        assert_eq!(r.spp, one.spp, "resumed at {k}");
        assert_eq!(r.result.film.sum, one.result.film.sum);
    }
    // The ceiling stops it whatever the estimate.
    let capped = to_target(&scene, &base, &Target::new(1e-9, 16, 37).unwrap());
    assert!(!capped.reached);
    assert_eq!(capped.spp, 37);
    // A pass callback asking to stop is obeyed (as Ctrl-C is): with 1-spp passes (the
    // default pass size adapts), the third pass ends at 3 spp.
    let mut n = 0;
    let one_spp = RenderSettings {
        pass_spp: 1,
        ..base.clone()
    };
    let r = render_to_target(&scene, &one_spp, &t, None, &mut |_, _| {
        n += 1;
        if n == 3 {
            Control::Stop
        } else {
            Control::Continue
        }
    })
    .unwrap();
    assert_eq!(r.spp, 3);
}

#[test]
fn cli_target_stop_records_the_estimate_and_resumes_to_the_same_stop() {
    let dir = temp_dir("target-cli");
    let scene = dir.join("sphere.toml");
    std::fs::write(&scene, SPHERE_OVER_PLANE).unwrap();
    let sc = s(&scene);
    let whole = dir.join("whole.exr");
    let err = ok(&[
        "render",
        &sc,
        "-o",
        &s(&whole),
        "--target-relmse",
        "3e-3",
        "--threads",
        "2",
        "--aov",
        "depth,samples",
    ]);
    assert!(err.contains("target relMSE"), "{err}");
    let (img, meta) = luz::output::read_exr(&whole).unwrap();
    assert_eq!(meta["target_reached"], "true");
    let est: f64 = meta["relmse_estimate"].parse().unwrap();
    assert!(est <= 3e-3, "{est}");
    let spp: u32 = meta["spp"].parse().unwrap();
    assert_eq!(meta["target_stop_spp"], spp.to_string());
    assert_eq!(target::next_scheduled(spp), spp);
    // Killed early (a time budget of 0 s ends after the first pass), then resumed. A
    // `--checkpoint` render stopped by `--time` before its spp exits 3 (work saved).
    let out = dir.join("resumed.exr");
    let o = s(&out);
    let base = [
        "render",
        sc.as_str(),
        "-o",
        o.as_str(),
        "--target-relmse",
        "3e-3",
    ];
    let stop = ["--threads", "1", "--checkpoint", "0", "--time", "0"];
    stopped(&[&base[..], &stop, &["--aov", "depth,samples"]].concat());
    assert!(!out.exists(), "an unfinished render writes no image");
    let ck = dir.join("resumed.checkpoint.exr");
    let part = luz::tools::parts::read_part(&ck).unwrap();
    assert!(part.meta.spp_done < spp);
    let ck_s = s(&ck);
    ok(&[
        &base[..],
        &["--resume", ck_s.as_str(), "--aov", "depth,samples"],
    ]
    .concat());
    let (img2, meta2) = luz::output::read_exr(&out).unwrap();
    assert_eq!(meta2["spp"], spp.to_string());
    assert_eq!(meta2["relmse_estimate"], meta["relmse_estimate"]);
    assert_eq!(img.pixels, img2.pixels, "bit-identical after a resume");
    let a = luz::output::read_exr_channels(&whole).unwrap();
    let b = luz::output::read_exr_channels(&out).unwrap();
    assert_eq!(channel(&a, "depth.Z"), channel(&b, "depth.Z"));
    assert_eq!(channel(&b, "samples")[0], spp as f32);
    // Refused with --part, and with a bad value.
    let p = s(&dir.join("p.exr"));
    let target = |extra: &[&str], needle: &str| {
        let mut args = vec!["render", &sc, "-o", &p, "--target-relmse"];
        args.extend_from_slice(extra);
        fails_with(&args, needle);
    };
    target(
        &["1e-3", "--part", "0/2"],
        "--target-relmse cannot be combined with --part",
    );
    target(&["0"], "positive");
}

#[test]
fn cli_preview_tone_curves_exposure_dither_and_error_map() {
    let dir = temp_dir("preview");
    let c = cornell();
    let run = |name: &str, extra: &[&str]| {
        let out = dir.join(name);
        let mut args = vec!["render", &c, "-o"];
        let o = s(&out);
        args.push(&o);
        args.extend_from_slice(&[
            "--spp",
            "2",
            "--seed",
            "8",
            "--set",
            "camera.resolution=[20,16]",
        ]);
        args.extend_from_slice(extra);
        ok(&args);
        out
    };
    let plain = run("plain.exr", &[]);
    let aces = run(
        "aces.exr",
        &["--tonemap", "aces", "--exposure", "1.5", "--error-map"],
    );
    let again = run("again.exr", &["--tonemap", "aces", "--exposure", "1.5"]);
    let reinhard = run(
        "reinhard.exr",
        &["--tonemap", "reinhard", "--exposure", "-1"],
    );
    // The EXR stays linear whatever the preview.
    let px = |p: &Path| luz::output::read_exr(p).unwrap().0.pixels;
    assert_eq!(px(&plain), px(&aces));
    assert_eq!(px(&plain), px(&reinhard));
    let png = |p: &Path| {
        image::open(p.with_extension("png"))
            .unwrap()
            .to_rgb8()
            .into_raw()
    };
    assert_ne!(png(&plain), png(&aces));
    assert_ne!(png(&aces), png(&reinhard));
    assert_eq!(png(&aces), png(&again), "same seed, same PNG bytes");
    // The preview is the documented map of the linear pixels.
    let img = luz::output::read_exr(&aces).unwrap().0;
    let p = luz::output::preview::Preview {
        exposure: 1.5,
        tonemap: luz::output::preview::Tonemap::Aces,
        dither_seed: Some(8),
    };
    assert_eq!(png(&aces), luz::output::preview::srgb8(&img, &p));
    let map = image::open(dir.join("aces.error.png")).unwrap();
    assert_eq!((map.width(), map.height()), (20, 16));
    assert!(!dir.join("plain.error.png").exists());
    fails_with(
        &[
            "render",
            &c,
            "-o",
            &s(&dir.join("x.exr")),
            "--tonemap",
            "filmic",
        ],
        "filmic",
    );
}

#[test]
fn converge_reports_the_time_of_target_stopped_runs() {
    use luz::tools::converge::{self, Budget, Options, Variant};
    let scene = load_toml(
        "converge-target",
        SPHERE_OVER_PLANE,
        &["camera.resolution=[16,16]"],
    );
    let exact = exact_image(&scene);
    let reference = luz::output::RgbImage {
        width: 16,
        height: 16,
        pixels: exact.iter().map(|p| p.map(|v| v as f32)).collect(),
    };
    let variants = vec![Variant {
        name: "cone".into(),
        settings: settings(&scene, 64, 1),
        scene,
    }];
    let opts = Options {
        budget: Budget::Spp(64),
        seeds: 2,
        target_relmse: Some(3e-3),
        ..Default::default()
    };
    let rows = converge::run(&variants, &reference, &opts, &mut |_| {}).unwrap();
    let stops = converge::target_runs(&variants, &reference, &opts, 3e-3, 4096).unwrap();
    assert_eq!(stops.len(), 2);
    for r in &stops {
        assert!(r.reached && r.estimate <= 3e-3 && r.seconds > 0.0);
        assert_eq!(target::next_scheduled(r.spp), r.spp);
        assert!(r.relmse < 3e-3 * 1.5, "true relMSE {}", r.relmse);
    }
    let text = converge::summary_with_stops(&rows, &opts, &stops);
    assert!(text.contains("with --target-relmse"), "{text}");
    assert!(text.contains("2/2 reached"), "{text}");
}

/// A checkpoint carries the final image's attributes (one metadata builder serves both):
/// the scene, the seconds, the seed, the sampler, the version, the non-finite count. Its
/// `spp` keeps the part format's meaning (the whole render's samples; `spp_done` says how
/// many are done).
#[test]
fn checkpoints_carry_the_final_images_metadata() {
    let dir = temp_dir("checkpoint-meta");
    let out = dir.join("c.exr");
    let scene = repo().join("scenes/cornell.toml");
    let args = [
        "render",
        scene.to_str().unwrap(),
        "--spp",
        "2",
        "--checkpoint",
        "0",
        "--sampler",
        "sobol",
        "-o",
        out.to_str().unwrap(),
    ];
    ok(&args);
    let (_, image) = luz::output::read_exr(&out).unwrap();
    let (_, checkpoint) = luz::output::read_exr(&dir.join("c.checkpoint.exr")).unwrap();
    for key in [
        "scene",
        "seconds",
        "seed",
        "sampler",
        "version",
        "nonfinite_samples",
    ] {
        assert!(
            image.contains_key(key),
            "the image lacks `{key}`: {image:?}"
        );
    }
    for (k, v) in &image {
        let c = checkpoint.get(k);
        assert!(c.is_some(), "the checkpoint lacks `{k}`: {checkpoint:?}");
        if !["spp", "seconds"].contains(&k.as_str()) {
            assert_eq!(c, Some(v), "`{k}`");
        }
    }
    assert_eq!(image["sampler"], "sobol");
    assert_eq!(checkpoint["spp_done"], image["spp"]);
    assert_eq!(image["scene"], scene.display().to_string());
}
