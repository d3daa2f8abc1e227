//! Scenes of `tests/mitsuba_cameras/` that Mitsuba's z-test cannot judge, against Mitsuba 3.9.1
//! by 4 × 4 block means with luz's own error: the pixel filters (FIS, whose variance is not
//! splatting's). 12 seeds of 256 spp per scene, Student-t with 11
//! degrees of freedom, Šidák α = 1e-3 over the 144 blocks and channels of each scene. Every
//! planted defect (a text edit of the scene) must fail. References: those of
//! `tests/mitsuba_cameras/refs/` (see `common/camera_refs.rs`, shared through `common`).

use std::path::{Path, PathBuf};
use std::process::Command;

mod common;
use common::camera_refs;

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("luz-blocks-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Mean of the 4 × 4 blocks of a 32 × 24 image, per channel: 8 × 6 blocks × 3.
fn block_means(px: &[[f32; 3]]) -> Vec<f64> {
    let mut out = vec![0.0; 8 * 6 * 3];
    for (i, p) in px.iter().enumerate() {
        let (x, y) = (i % 32, i / 32);
        let b = (y / 4) * 8 + x / 4;
        for c in 0..3 {
            out[b * 3 + c] += p[c] as f64 / 16.0;
        }
    }
    out
}

/// Block means of `xml` rendered by luz with `seeds` seeds of `spp` each: their mean and
/// standard error over the seeds.
fn luz_blocks(xml: &Path, dir: &Path, seeds: u64, spp: u32) -> (Vec<f64>, Vec<f64>) {
    let runs: Vec<Vec<f64>> = (0..seeds)
        .map(|s| {
            let out = dir.join(format!("s{s}.exr"));
            let o = Command::new(env!("CARGO_BIN_EXE_luz"))
                .args(["render", xml.to_str().unwrap(), "-o", out.to_str().unwrap()])
                .args(["--spp", &spp.to_string(), "--seed", &(100 + s).to_string()])
                .args(["-D", "integrator=path"])
                .output()
                .unwrap();
            assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
            block_means(&luz::output::read_exr(&out).unwrap().0.pixels)
        })
        .collect();
    let k = seeds as f64;
    let n = runs[0].len();
    let mean: Vec<f64> = (0..n)
        .map(|j| runs.iter().map(|r| r[j]).sum::<f64>() / k)
        .collect();
    let se = (0..n)
        .map(|j| {
            let v = runs.iter().map(|r| (r[j] - mean[j]).powi(2)).sum::<f64>() / (k - 1.0);
            (v / k).sqrt()
        })
        .collect();
    (mean, se)
}

/// The smallest two-sided Student-t p-value (K − 1 degrees of freedom) of luz's block means
/// against Mitsuba's.
fn min_p(xml: &Path, reference: &[f64], dir: &Path) -> f64 {
    use statrs::distribution::{ContinuousCDF, StudentsT};
    const SEEDS: u64 = 12;
    let (mean, se) = luz_blocks(xml, dir, SEEDS, 256);
    let t = StudentsT::new(0.0, 1.0, (SEEDS - 1) as f64).unwrap();
    mean.iter()
        .zip(&se)
        .zip(reference)
        .map(|((m, s), r)| {
            // Where every sample is the same (a directly seen sky) luz's error is 0; the
            // reference's own f32 rounding (written in XYZ, read as RGB: ~1e-6 relative)
            // then sets the scale.
            let s = s.hypot(1e-5 * r.abs()).max(1e-9);
            2.0 * (1.0 - t.cdf((m - r).abs() / s))
        })
        .fold(1.0, f64::min)
}

/// The box filter in place of the scene's `<rfilter>`.
fn box_filter(text: &str) -> String {
    let a = text.find("<rfilter").unwrap();
    let b = text.find("</rfilter>").unwrap() + "</rfilter>".len();
    format!("{}<rfilter type=\"box\"/>{}", &text[..a], &text[b..])
}

type Edit = fn(&str) -> String;

/// Each scene (file stem, reference name) and its planted defects.
const CASES: [(&str, &str, Option<Edit>); 4] = [
    ("test_rfilter_tent_splat", "test_rfilter_tent", None),
    (
        "test_rfilter_gaussian_splat",
        "test_rfilter_gaussian",
        Some(box_filter),
    ),
    ("test_rfilter_mitchell_splat", "test_rfilter_mitchell", None),
    (
        "test_rfilter_lanczos_splat",
        "test_rfilter_lanczos",
        Some(box_filter),
    ),
];

/// Measured: tent, gaussian, mitchell and lanczos match (min p 6e-3 to 2.5e-2 against
/// α = 7e-6); each planted defect gives p = 0. Mitsuba's z-test on the same scenes: luz's z
/// has a standard deviation of 1.17 on the tent and gaussian scenes (1.00 on box-filtered
/// ones): FIS and splatting agree in expectation, not in per-sample variance. (The sphere,
/// disk and cylinder lights were judged here until light selection gave small lights beside
/// the sky their share; they now pass the z-test, `tests/mitsuba_cameras.rs`.)
#[test]
fn scenes_match_mitsuba_by_block_means() {
    let Some(suite) = camera_refs::suite_root() else {
        return;
    };
    let root = suite.join(camera_refs::SCENES_BELOW);
    let alpha = 1.0 - (1.0f64 - 1e-3).powf(1.0 / 144.0);
    for (stem, refname, planted) in CASES {
        let xml = root.join(format!("{stem}.xml"));
        let refs = root.join(format!("refs/{refname}_ref_rgb.exr"));
        assert!(refs.exists(), "{} is missing", refs.display());
        let reference = block_means(&luz::output::read_exr(&refs).unwrap().0.pixels);
        let dir = scratch(stem);
        let p = min_p(&xml, &reference, &dir);
        eprintln!("{stem}: min p {p:.3e} (α {alpha:.2e})");
        assert!(p > alpha, "{stem}: min p {p:.3e} ≤ α {alpha:.2e}");
        if let Some(edit) = planted {
            // The defect in a copy of the scene beside it (same fragments).
            let text = std::fs::read_to_string(&xml).unwrap();
            let copy = root.join(format!("planted_{stem}.xml"));
            std::fs::write(&copy, edit(&text)).unwrap();
            let p = min_p(&copy, &reference, &dir);
            eprintln!("{stem} planted: min p {p:.3e}");
            assert!(
                p < alpha,
                "{stem}: the planted defect passed (min p {p:.3e})"
            );
            let _ = std::fs::remove_file(&copy);
        }
        let _ = std::fs::remove_dir_all(&dir);
    }
}
