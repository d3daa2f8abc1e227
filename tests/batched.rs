//! The batched core (`--core batched`): deterministic whatever the threads, pass size or crop
//! (tiles and resume are in `tests/cluster.rs`), and in agreement with the scalar core within
//! noise on every scene under `scenes/`, with a planted defect that the comparison must catch.

mod common;

use common::scenes::{assert_finite, load_path, repo, scene_files};
use common::stats::{sidak_alpha, z_two_sided};
use glam::DVec3;
use luz::film::Film;
use luz::render::{RenderSettings, render};
use luz::scene::Scene;
use luz::settings::Core;

/// An image size that is not a whole number of 4×2 blocks, so edge packets have empty lanes.
const SIZE: &str = "camera.resolution=[30,19]";

fn settings(scene: &Scene, core: Core, spp: u32, seed: u64) -> RenderSettings {
    RenderSettings {
        spp,
        seed,
        core,
        integrator: scene.integrator,
        ..Default::default()
    }
}

#[test]
fn batched_core_is_deterministic_across_threads_passes_and_crops() {
    for sampler in ["independent", "sobol"] {
        let scene = load_path(
            &repo().join("scenes/cornell.toml"),
            &[SIZE, &format!("render.sampler=\"{sampler}\"")],
        );
        let mut s = RenderSettings {
            threads: 1,
            ..settings(&scene, Core::Batched, 5, 3)
        };
        let one = render(&scene, &s).unwrap().film;
        assert_finite(&one, sampler);
        s.threads = 2;
        s.pass_spp = 2;
        let two = render(&scene, &s).unwrap().film;
        assert_eq!(
            one.sum, two.sum,
            "{sampler}: threads or pass size moved a pixel"
        );
        assert_eq!(one.sum_sq, two.sum_sq);
        // A crop whose corner cuts blocks in both directions.
        let [x0, y0] = [7, 5];
        s.crop = Some([x0, y0, 29, 18]);
        let crop = render(&scene, &s).unwrap().film;
        for y in 0..crop.height {
            for x in 0..crop.width {
                let (a, b) = (crop.index(x, y), one.index(x + x0, y + y0));
                assert_eq!(crop.sum[a], one.sum[b], "{sampler}: crop pixel ({x},{y})");
                assert_eq!(crop.count[a], one.count[b]);
            }
        }
    }
}

/// Means of the image's four quadrants and their standard errors.
fn quadrants(film: &Film) -> Vec<(DVec3, DVec3)> {
    let (w, h) = (film.width, film.height);
    let mut out = Vec::new();
    for (qx, qy) in [(0, 0), (1, 0), (0, 1), (1, 1)] {
        let (xs, ys) = (qx * w / 2..(qx + 1) * w / 2, qy * h / 2..(qy + 1) * h / 2);
        let (mut m, mut v, mut n) = (DVec3::ZERO, DVec3::ZERO, 0.0);
        for y in ys {
            for x in xs.clone() {
                let i = film.index(x, y);
                m += film.mean(i);
                v += film.std_error(i) * film.std_error(i);
                n += 1.0;
            }
        }
        out.push((m / n, v.map(f64::sqrt) / n));
    }
    out
}

/// The quadrant channels where `a` and `b` differ by more than `z` combined standard errors.
fn disagreements(a: &Film, b: &Film, z: f64) -> Vec<String> {
    let mut out = Vec::new();
    for (q, ((ma, sa), (mb, sb))) in quadrants(a).into_iter().zip(quadrants(b)).enumerate() {
        let se = (sa * sa + sb * sb).map(f64::sqrt);
        for c in 0..3 {
            if (ma[c] - mb[c]).abs() > z * se[c] {
                out.push(format!(
                    "quadrant {q} channel {c}: {:.5} vs {:.5} (se {:.2e})",
                    ma[c], mb[c], se[c]
                ));
            }
        }
    }
    out
}

/// Independent estimates (seeds 1 and 2) of every shipped scene by the two cores agree by
/// quadrant means; z is Šidák-corrected over every quadrant channel at family α = 1e-3.
#[test]
fn batched_core_agrees_with_scalar_within_noise_on_every_scene() {
    let files = scene_files(&repo().join("scenes"));
    assert!(
        files.len() >= 20,
        "expected the shipped scenes, found {files:?}"
    );
    let z = z_two_sided(sidak_alpha(1e-3, files.len() * 12 + 12));
    let mut failures = Vec::new();
    for f in &files {
        let scene = load_path(f, &[SIZE]);
        let a = render(&scene, &settings(&scene, Core::Scalar, 32, 1))
            .unwrap()
            .film;
        let b = render(&scene, &settings(&scene, Core::Batched, 32, 2))
            .unwrap()
            .film;
        assert_finite(&b, &f.display().to_string());
        for d in disagreements(&a, &b, z) {
            failures.push(format!("{}: {d}", f.display()));
        }
    }
    assert!(failures.is_empty(), "z = {z:.2}:\n{}", failures.join("\n"));

    // Planted: the batched core with paths cut at two bounces (the Cornell box's
    // interreflection lost) must be caught on the same scene at the same spp.
    let cornell = repo().join("scenes/cornell.toml");
    let scene = load_path(&cornell, &[SIZE]);
    let a = render(&scene, &settings(&scene, Core::Scalar, 32, 1))
        .unwrap()
        .film;
    let mut cut = settings(&scene, Core::Batched, 32, 2);
    cut.integrator.max_depth = 2;
    let b = render(&scene, &cut).unwrap().film;
    assert!(
        !disagreements(&a, &b, z).is_empty(),
        "the comparison did not catch paths cut at two bounces"
    );
}

/// A scene that records AOV layers renders with the scalar core (the AOV sink is scalar-only),
/// and `-v` says so; other scenes keep the core asked for.
#[test]
fn aov_scenes_fall_back_to_the_scalar_core_with_a_note() {
    let cornell = repo().join("scenes/cornell.toml");
    let plain = load_path(&cornell, &[SIZE]);
    let aov = load_path(&cornell, &[SIZE, "film.aovs=[\"albedo\"]"]);
    assert_eq!(
        luz::render::effective_core(Core::Batched, &plain),
        Core::Batched
    );
    assert_eq!(
        luz::render::effective_core(Core::Batched, &aov),
        Core::Scalar
    );
    assert_eq!(
        luz::render::effective_core(Core::Scalar, &plain),
        Core::Scalar
    );
    let dir = common::scenes::temp_dir("batched-aov");
    let out = dir.join("aov.exr");
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_luz"))
        .args([
            "render", "-v", "--core", "batched", "--spp", "1", "--aov", "albedo",
        ])
        .args(["--set", SIZE, "-o"])
        .arg(&out)
        .arg(&cornell)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    assert!(
        err.contains("rendering with scalar"),
        "no fallback note: {err}"
    );
}

/// The scalar core's fused loop (`path::li`) and the steps the batched core runs
/// (`path::li_stepwise`, the same steps one ray at a time) give the same bits on every pixel
/// of every scene, in each strategy and sampler: the two copies of the bounce do the same
/// arithmetic.
#[test]
fn fused_loop_and_stepwise_halves_agree_bit_for_bit() {
    use luz::integrator::path::{PathStats, li, li_stepwise};
    use luz::sampling::Sampler;
    let variants: [&[&str]; 4] = [
        &[],
        &["render.strategy=\"light\"", "render.sampler=\"sobol\""],
        &["render.strategy=\"bsdf\""],
        &["render.integrator=\"direct\""],
    ];
    for path in scene_files(&repo().join("scenes")) {
        for extra in variants {
            let overrides: Vec<&str> = [SIZE].iter().chain(extra).copied().collect();
            let scene = load_path(&path, &overrides);
            let s = &scene.integrator;
            let (mut a, mut b) = (PathStats::default(), PathStats::default());
            for (x, y, sample) in (0..30 * 19 * 2).map(|i| (i % 30, i / 30 % 19, i / 570)) {
                let mut stream = Sampler::new(s.sampler, 7, x, y, sample);
                let ray = scene
                    .camera
                    .sample_ray(x as f32 + 0.5, y as f32 + 0.5, stream.next_2d());
                let mut copy = stream;
                let fused = li(&scene, ray, s, &mut stream, &mut a);
                let steps = li_stepwise(&scene, ray, s, &mut copy, &mut b);
                assert_eq!(
                    fused.to_array().map(f32::to_bits),
                    steps.to_array().map(f32::to_bits),
                    "{} {extra:?}: pixel ({x},{y}) sample {sample}",
                    path.display()
                );
            }
            assert_eq!(a.rays, b.rays, "{}: rays traced", path.display());
        }
    }
}
