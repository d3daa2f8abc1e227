//! Pixel filters through the renderer: a furnace (every ray sees radiance 1, so each pixel is
//! the mean of its samples' filter weights, whose expectation is exactly 1, edge and corner
//! pixels included), and the determinism contract with a filter on (1 vs 2 threads, a crop).
//! Against Mitsuba: `tests/mitsuba_blocks.rs`.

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

/// A film crop outside the image is exit 2 naming the field; a good one writes only its window,
/// whose pixels are the whole render's.
#[test]
fn a_film_crop_is_checked_and_renders_its_window() {
    let dir = scratch("crop");
    let s = scene(&dir, FILTERS[1]);
    let whole = render(&s, &dir.join("w.exr"), &["--spp", "4"]);
    let text = std::fs::read_to_string(&s).unwrap();
    let bad = text.replace("[film]\n", "[film]\ncrop = [2, 1, 20, 5]\n");
    std::fs::write(&s, bad).unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_luz"))
        .args([
            "render",
            s.to_str().unwrap(),
            "-o",
            dir.join("b.exr").to_str().unwrap(),
        ])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("film.crop"), "{err}");
    // The gaussian stops at the crop's edges, so only pixels ≥ r = 2.8 inside it equal the
    // whole render's; the box filter's crop equals it everywhere.
    let boxed = text.replace(FILTERS[1], r#"{ type = "box" }"#);
    std::fs::write(&s, &boxed).unwrap();
    let whole_box = render(&s, &dir.join("wb.exr"), &["--spp", "4"]);
    std::fs::write(
        &s,
        boxed.replace("[film]\n", "[film]\ncrop = [2, 1, 9, 6]\n"),
    )
    .unwrap();
    let crop = render(&s, &dir.join("c.exr"), &["--spp", "4"]);
    assert_eq!(crop.len(), 7 * 5);
    for (k, v) in crop.iter().enumerate() {
        let (x, y) = (2 + k % 7, 1 + k / 7);
        assert_eq!(
            v.to_bits(),
            whole_box[y * 12 + x].to_bits(),
            "pixel ({x}, {y})"
        );
    }
    assert_eq!(whole.len(), 12 * 8);
    let _ = std::fs::remove_dir_all(&dir);
}
