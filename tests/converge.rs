//! `luz diff`, `luz reference` and `luz converge`: metrics with exact known answers,
//! non-finite pixels, size mismatches and exit codes; a reference's metadata; a convergence
//! run on a tiny scene whose error must fall with samples (on average over seeds).

mod common;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use common::scenes::{repo, temp_dir};
use luz::output::{Metadata, RgbImage, read_exr, write_exr};
use luz::tools::converge::{self, Budget, CSV_HEADER, Options, Variant};
use luz::tools::diff;

fn luz(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_luz"))
        .args(args)
        .current_dir(repo())
        .output()
        .expect("running luz")
}

fn write(dir: &Path, name: &str, width: usize, pixels: Vec<[f32; 3]>) -> PathBuf {
    let path = dir.join(name);
    let img = RgbImage {
        width,
        height: pixels.len() / width,
        pixels,
    };
    write_exr(&path, &img, &Metadata::new()).unwrap();
    path
}

/// `key value` lines of `luz diff`'s output.
fn field(out: &Output, key: &str) -> f64 {
    let text = String::from_utf8_lossy(&out.stdout);
    let line = text
        .lines()
        .find(|l| l.split_whitespace().next() == Some(key))
        .unwrap_or_else(|| panic!("no {key} in {text}"));
    line.split_whitespace().nth(1).unwrap().parse().unwrap()
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-6 * b.abs().max(1e-12)
}

#[test]
fn diff_exact_values() {
    let dir = temp_dir("diff-exact");
    // Reference: one pixel (1, 1, 1), one (0, 0, 0); test differs by 1 in R of the first and by
    // 0.5 in B of the second: six terms, d² = 1 and 0.25.
    let b = write(&dir, "b.exr", 2, vec![[1.0; 3], [0.0; 3]]);
    let a = write(&dir, "a.exr", 2, vec![[2.0, 1.0, 1.0], [0.0, 0.0, 0.5]]);
    let out = luz(&["diff", a.to_str().unwrap(), b.to_str().unwrap()]);
    assert!(out.status.success(), "{out:?}");
    let eps = 1e-2;
    assert!(close(field(&out, "mse"), 1.25 / 6.0));
    assert!(close(field(&out, "rmse"), (1.25f64 / 6.0).sqrt()));
    assert!(close(
        field(&out, "relmse"),
        (1.0 / (1.0 + eps) + 0.25 / eps) / 6.0
    ));
    assert!(close(
        field(&out, "mape"),
        (1.0 / (1.0 + eps) + 0.5 / eps) / 6.0
    ));
    assert!(close(field(&out, "max_abs"), 1.0));
    assert_eq!(field(&out, "nonfinite_pixels"), 0.0);
    // ε is a flag, and printed.
    let out = luz(&[
        "diff",
        a.to_str().unwrap(),
        b.to_str().unwrap(),
        "--epsilon",
        "1",
    ]);
    assert!(close(field(&out, "relmse"), (1.0 / 2.0 + 0.25) / 6.0));
    assert!(String::from_utf8_lossy(&out.stdout).contains("(epsilon 1)"));
    // Identical images: all zero.
    let m = diff::metrics(&read_exr(&a).unwrap().0, &read_exr(&a).unwrap().0, eps).unwrap();
    assert_eq!((m.mse, m.relmse, m.mape, m.max_abs), (0.0, 0.0, 0.0, 0.0));
    // A window: only the second pixel.
    let out = luz(&[
        "diff",
        a.to_str().unwrap(),
        b.to_str().unwrap(),
        "--window",
        "1,0,2,1",
    ]);
    assert!(close(field(&out, "mse"), 0.25 / 3.0));
}

#[test]
fn diff_nonfinite_pixels_are_counted_and_left_out() {
    let dir = temp_dir("diff-nonfinite");
    let b = write(
        &dir,
        "b.exr",
        3,
        vec![[1.0; 3], [1.0, f32::INFINITY, 1.0], [1.0; 3]],
    );
    let a = write(
        &dir,
        "a.exr",
        3,
        vec![[f32::NAN, 1.0, 1.0], [1.0; 3], [1.5, 1.0, 1.0]],
    );
    let out = luz(&["diff", a.to_str().unwrap(), b.to_str().unwrap()]);
    assert!(out.status.success(), "{out:?}");
    assert_eq!(field(&out, "nonfinite_pixels"), 2.0);
    // Only the third pixel remains: d = 0.5, 0, 0.
    assert!(close(field(&out, "mse"), 0.25 / 3.0));
    assert!(close(field(&out, "max_abs"), 0.5));
    let m = diff::metrics(&read_exr(&a).unwrap().0, &read_exr(&b).unwrap().0, 1e-2).unwrap();
    assert_eq!((m.nonfinite_pixels, m.values), (2, 3));
    // Every pixel non-finite: no number, and --max-relmse then fails.
    let n = write(&dir, "n.exr", 1, vec![[f32::NAN; 3]]);
    let out = luz(&[
        "diff",
        n.to_str().unwrap(),
        n.to_str().unwrap(),
        "--max-relmse",
        "1",
    ]);
    assert_eq!(out.status.code(), Some(1), "{out:?}");
}

#[test]
fn diff_size_mismatch_is_an_error() {
    let dir = temp_dir("diff-size");
    let a = write(&dir, "a.exr", 2, vec![[0.0; 3]; 4]);
    let b = write(&dir, "b.exr", 4, vec![[0.0; 3]; 4]);
    let out = luz(&["diff", a.to_str().unwrap(), b.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("sizes differ") && err.contains("2×2") && err.contains("4×1"),
        "{err}"
    );
    let (ia, ib) = (read_exr(&a).unwrap().0, read_exr(&b).unwrap().0);
    assert!(diff::metrics(&ia, &ib, 1e-2).is_err());
}

#[test]
fn diff_exit_codes_and_heatmap() {
    let dir = temp_dir("diff-exit");
    let b = write(&dir, "b.exr", 2, vec![[1.0; 3], [0.5; 3]]);
    let a = write(&dir, "a.exr", 2, vec![[1.1; 3], [0.5; 3]]);
    let (a, b) = (a.to_str().unwrap(), b.to_str().unwrap());
    // relMSE = 3·0.01/1.01 / 6 ≈ 4.95e-3.
    let pass = luz(&["diff", a, b, "--max-relmse", "5e-3"]);
    assert_eq!(pass.status.code(), Some(0), "{pass:?}");
    let fail = luz(&["diff", a, b, "--max-relmse", "4.9e-3"]);
    assert_eq!(fail.status.code(), Some(1), "{fail:?}");
    assert!(String::from_utf8_lossy(&fail.stderr).contains("exceeds"));
    let heat = dir.join("heat.png");
    let out = luz(&["diff", a, b, "--heatmap", heat.to_str().unwrap()]);
    assert!(out.status.success());
    let img = image::open(&heat).unwrap().to_rgb8();
    assert_eq!(img.dimensions(), (2, 1));
    // The erring pixel is at the top of the scale, the exact one at the bottom.
    assert!(img.get_pixel(0, 0)[0] > 200 && img.get_pixel(1, 0)[0] < 10);
}

const SCENE: &str = "scenes/lights/sphere.toml";
const TINY: &str = "camera.resolution=[32,24]";

#[test]
fn reference_records_how_it_was_made() {
    let dir = temp_dir("reference");
    let r = dir.join("ref.exr");
    let out = luz(&[
        "reference",
        SCENE,
        "--spp",
        "16",
        "--set",
        TINY,
        "--strategy",
        "light",
        "--sampler",
        "sobol",
        "-o",
        r.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{out:?}");
    let (img, meta) = read_exr(&r).unwrap();
    assert!(meta["reference"].contains("strategy mis"), "{meta:?}");
    // Independent samples, whatever the flags: the noise floor assumes them.
    assert_eq!(meta["sampler"], "independent");
    assert_eq!(meta["integrator"], "path");
    assert_eq!(meta["max_depth"], "8");
    let floor: f64 = meta["noise_floor_relmse"].parse().unwrap();
    assert!(floor > 0.0 && floor < 1.0, "{floor}");
    // A plain render with the same seed and flags is not the same image (another stream).
    let p = dir.join("plain.exr");
    let out = luz(&[
        "render",
        SCENE,
        "--spp",
        "16",
        "--set",
        TINY,
        "-o",
        p.to_str().unwrap(),
    ]);
    assert!(out.status.success());
    let plain = read_exr(&p).unwrap().0;
    // (Pixels that see only black are equal whatever the stream.)
    let lit = |p: &[f32; 3]| p.iter().any(|c| *c > 0.0);
    let (mut lit_pixels, mut same) = (0, 0);
    for (a, b) in img.pixels.iter().zip(&plain.pixels) {
        if lit(a) || lit(b) {
            lit_pixels += 1;
            same += (a == b) as usize;
        }
    }
    assert!(
        lit_pixels > 100 && same < lit_pixels / 10,
        "{same} of {lit_pixels} lit pixels identical"
    );
}

fn csv_rows(path: &Path) -> Vec<converge::Checkpoint> {
    let text = std::fs::read_to_string(path).unwrap();
    assert_eq!(text.lines().next(), Some(CSV_HEADER));
    converge::read_csv(path).unwrap()
}

#[test]
fn converge_errors_fall_with_samples() {
    let dir = temp_dir("converge");
    let r = dir.join("ref.exr");
    let out = luz(&[
        "reference",
        SCENE,
        "--spp",
        "1024",
        "--set",
        TINY,
        "-o",
        r.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{out:?}");
    let outdir = dir.join("out");
    let tiny = format!("--set '{TINY}'");
    let area = format!("area=--light-sampling sphere=area {tiny}");
    let cone = format!("cone=--light-sampling sphere=solid_angle {tiny}");
    let out = luz(&[
        "converge",
        SCENE,
        "--reference",
        r.to_str().unwrap(),
        "--variant",
        &area,
        "--variant",
        &cone,
        "--spp",
        "32",
        "--seeds",
        "4",
        "--target-relmse",
        "0.05",
        "--out",
        outdir.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{out:?}");
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        stdout.contains("equal time") && stdout.contains("time to relMSE"),
        "{stdout}"
    );
    let rows = csv_rows(&outdir.join("convergence.csv"));
    for name in ["area", "cone"] {
        let mine: Vec<_> = rows.iter().filter(|r| r.strategy == name).collect();
        let seeds: std::collections::BTreeSet<u64> = mine.iter().map(|r| r.seed).collect();
        assert_eq!(seeds.len(), 4, "{name}: seeds {seeds:?}");
        let mean_at = |spp: u32| {
            let v: Vec<f64> = mine
                .iter()
                .filter(|r| r.spp == spp)
                .map(|r| r.relmse)
                .collect();
            assert_eq!(v.len(), 4, "{name}: {spp} spp in every seed");
            v.iter().sum::<f64>() / 4.0
        };
        let (first, last) = (mean_at(1), mean_at(32));
        eprintln!("{name}: mean relMSE {first:.3e} at 1 spp, {last:.3e} at 32 spp");
        // 32× the samples: about 1/32 of the variance; allow a wide margin.
        assert!(last < 0.5 * first, "{name}: {first} → {last}");
        // Checkpoints are geometric: strictly increasing spp per seed, at most ~2× apart.
        for s in &seeds {
            let spp: Vec<u32> = mine
                .iter()
                .filter(|r| r.seed == *s)
                .map(|r| r.spp)
                .collect();
            assert!(
                spp.windows(2).all(|w| w[0] < w[1] && w[1] <= 2 * w[0]),
                "{spp:?}"
            );
            assert_eq!(*spp.last().unwrap(), 32);
        }
    }
    let png = image::open(outdir.join("convergence.png")).expect("a valid PNG");
    assert!(png.width() >= 600 && png.height() >= 300);
    let svg = std::fs::read_to_string(outdir.join("convergence.svg")).unwrap();
    assert!(svg.contains("<svg") && svg.contains("Celarek"));
}

#[test]
fn converge_rejects_bad_variants() {
    let dir = temp_dir("converge-bad");
    let r = write(&dir, "r.exr", 2, vec![[0.0; 3]; 2]);
    let r = r.to_str().unwrap();
    for v in ["noname", "x=--no-such-flag", "x=--time 3", "x=--set 'a=1"] {
        let out = luz(&[
            "converge",
            SCENE,
            "--reference",
            r,
            "--variant",
            v,
            "--spp",
            "1",
        ]);
        assert_eq!(out.status.code(), Some(2), "{v}: {out:?}");
    }
    // A reference of another size.
    let out = luz(&[
        "converge",
        SCENE,
        "--reference",
        r,
        "--variant",
        "a=",
        "--spp",
        "1",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("reference"));
}

/// The library: a time budget stops each run past it, and checkpoint times grow.
#[test]
fn converge_by_time_in_process() {
    let scene = common::scenes::load_path(&repo().join(SCENE), &[TINY]);
    let reference = {
        let film = common::scenes::render_film(&scene, 64, 99);
        RgbImage {
            width: film.width as usize,
            height: film.height as usize,
            pixels: film.image(),
        }
    };
    let settings = luz::render::RenderSettings {
        spp: u32::MAX,
        integrator: scene.integrator,
        ..Default::default()
    };
    let variants = [Variant {
        name: "mis".into(),
        scene,
        settings,
    }];
    let opts = Options {
        budget: Budget::Seconds(0.3),
        seeds: 2,
        ..Default::default()
    };
    let rows = converge::run(&variants, &reference, &opts, &mut |_| {}).unwrap();
    for seed in [0, 1] {
        let t: Vec<f64> = rows
            .iter()
            .filter(|r| r.seed == seed)
            .map(|r| r.seconds)
            .collect();
        assert!(t.len() >= 3, "{t:?}");
        assert!(t.windows(2).all(|w| w[0] < w[1]), "{t:?}");
        assert!(*t.last().unwrap() >= 0.3, "{t:?}");
    }
    let s = converge::summary(&rows, &opts);
    assert!(s.contains("equal time: relMSE at 0.3"), "{s}");
}
