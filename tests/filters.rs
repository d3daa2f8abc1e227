//! Pixel filters through the renderer: a furnace (every ray sees radiance 1, so each pixel is
//! the mean of its samples' filter weights, whose expectation is exactly 1, edge and corner
//! pixels included), and the determinism contract with a filter on (1 vs 2 threads, a crop).

use std::path::{Path, PathBuf};
use std::process::Command;

/// The furnace: a constant environment of radiance 1 and nothing else, 12 × 8 pixels.
fn scene(dir: &Path, filter: &str) -> PathBuf {
    let text = format!(
        r#"[camera]
from = [0.0, 0.0, 3.0]
to = [0.0, 0.0, 0.0]
fov = 40.0
resolution = [12, 8]

[film]
filter = {filter}

[[lights]]
type = "constant"
radiance = [1.0, 1.0, 1.0]
"#
    );
    let path = dir.join("furnace.toml");
    std::fs::write(&path, text).unwrap();
    path
}

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("luz-filters-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Renders `scene` with `args` and returns the red channel of every pixel, row by row.
fn render(scene: &Path, out: &Path, args: &[&str]) -> Vec<f32> {
    let o = Command::new(env!("CARGO_BIN_EXE_luz"))
        .args([
            "render",
            scene.to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
        ])
        .args(["--sampler", "independent", "--seed", "3"])
        .args(args)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let (img, _) = luz::output::read_exr(out).unwrap();
    img.pixels.iter().map(|p| p[0]).collect()
}

const FILTERS: [&str; 4] = [
    r#"{ type = "tent", radius = 1.6 }"#,
    r#"{ type = "gaussian", stddev = 0.7 }"#,
    r#"{ type = "mitchell", b = 0.2, c = 0.5 }"#,
    r#"{ type = "lanczos", lobes = 2 }"#,
];

/// Mean and standard error of a set of independent pixel values.
fn mean_se(v: &[f64]) -> (f64, f64) {
    let n = v.len() as f64;
    let m = v.iter().sum::<f64>() / n;
    let var = v.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / (n - 1.0);
    (m, (var / n).sqrt())
}

/// Each filter's border and interior pixels average to 1 within 4 standard errors (8 checks
/// at 4σ: a false alarm has probability < 5e-4); a wrong normalisation at the film's edge
/// (the integral over the whole support instead of the part inside the film) moves the
/// border pixels of every filter here by 2–30 %, far beyond 4σ at 256 spp.
#[test]
fn a_furnace_renders_one_at_every_pixel_in_expectation() {
    let dir = scratch("furnace");
    for f in FILTERS {
        let s = scene(&dir, f);
        let px = render(&s, &dir.join("f.exr"), &["--spp", "256"]);
        let (mut border, mut inner) = (Vec::new(), Vec::new());
        for (i, &v) in px.iter().enumerate() {
            assert!(v.is_finite(), "{f}: pixel {i} = {v}");
            let (x, y) = (i % 12, i / 12);
            let edge = x < 2 || y < 2 || x >= 10 || y >= 6;
            if edge { &mut border } else { &mut inner }.push(v as f64);
        }
        for (name, v) in [("border", &border), ("interior", &inner)] {
            let (m, se) = mean_se(v);
            assert!((m - 1.0).abs() <= 4.0 * se + 1e-6, "{f} {name}: {m} ± {se}");
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// With a filter on, 1 and 2 threads give the same bits, and a crop gives the full render's
/// pixels.
#[test]
fn filtered_renders_are_deterministic_across_threads_and_crops() {
    let dir = scratch("det");
    let s = scene(&dir, FILTERS[3]);
    let one = render(&s, &dir.join("a.exr"), &["--spp", "8", "--threads", "1"]);
    let two = render(&s, &dir.join("b.exr"), &["--spp", "8", "--threads", "2"]);
    assert_eq!(
        one.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
        two.iter().map(|v| v.to_bits()).collect::<Vec<_>>()
    );
    let crop = render(&s, &dir.join("c.exr"), &["--spp", "8", "--crop", "3,2,9,7"]);
    let mut k = 0;
    for y in 2..7 {
        for x in 3..9 {
            assert_eq!(
                crop[k].to_bits(),
                one[y * 12 + x].to_bits(),
                "pixel ({x}, {y})"
            );
            k += 1;
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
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
        .map(|((m, s), r)| 2.0 * (1.0 - t.cdf((m - r).abs() / s.max(1e-9))))
        .fold(1.0, f64::min)
}

/// Every filter against Mitsuba 3.9.1 (`llvm_ad_rgb`, which splats with the filter itself), by
/// 4 × 4 block means. Mitsuba's z-test (`luz mitsuba-test`) cannot judge FIS: it takes the
/// variance of Mitsuba's splatting, whose per-pixel estimate shares samples with the
/// neighbours. Measured: luz's z over the tent and gaussian scenes has a standard deviation of
/// 1.17 (1.00 for box-filtered scenes), and where the radiance is constant that variance is 0
/// (Σ f L / Σ f = L) while signed FIS samples there carry weights of both signs. So this test
/// takes luz's own error: 12 seeds of 256 spp, Student-t with 11 degrees of freedom, Šidák
/// α = 1e-3 over the 144 blocks and channels of each scene. Planted: the box filter in place
/// of the gaussian and the lanczos must fail. References: `tests/mitsuba_cameras/make_refs.py`
/// (skipped when absent).
#[test]
fn filters_match_mitsuba_in_expectation() {
    let root =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("target/mitsuba_cameras/tests/scenes/cameras");
    let alpha = 1.0 - (1.0f64 - 1e-3).powf(1.0 / 144.0);
    for name in ["tent", "gaussian", "mitchell", "lanczos"] {
        let xml = root.join(format!("test_rfilter_{name}_splat.xml"));
        let refs = root.join(format!("refs/test_rfilter_{name}_ref_rgb.exr"));
        if !refs.exists() {
            eprintln!(
                "skipped: no {}; make it with `/work/mi-venv/bin/python \
                 tests/mitsuba_cameras/make_refs.py --only rfilter`",
                refs.display()
            );
            return;
        }
        let reference = block_means(&luz::output::read_exr(&refs).unwrap().0.pixels);
        let dir = scratch(name);
        let p = min_p(&xml, &reference, &dir);
        eprintln!("{name}: min p {p:.3e} (α {alpha:.2e})");
        assert!(p > alpha, "{name}: min p {p:.3e} ≤ α {alpha:.2e}");
        if !matches!(name, "gaussian" | "lanczos") {
            let _ = std::fs::remove_dir_all(&dir);
            continue;
        }
        // The planted box filter, in a copy of the scene beside it (same fragments).
        let text = std::fs::read_to_string(&xml).unwrap();
        let a = text.find("<rfilter").unwrap();
        let b = text.find("</rfilter>").unwrap() + "</rfilter>".len();
        let planted = root.join(format!("planted_box_{name}_splat.xml"));
        std::fs::write(
            &planted,
            format!("{}<rfilter type=\"box\"/>{}", &text[..a], &text[b..]),
        )
        .unwrap();
        let p = min_p(&planted, &reference, &dir);
        eprintln!("{name} planted box: min p {p:.3e}");
        assert!(
            p < alpha,
            "{name}: the planted box filter passed (min p {p:.3e})"
        );
        let _ = std::fs::remove_file(&planted);
        let _ = std::fs::remove_dir_all(&dir);
    }
}
