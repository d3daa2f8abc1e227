//! Integration tests of `luz::image::oiio`: whole-image reads, OpenImageIO's bilinear texture
//! lookups against the Rust reference, error reporting, PNG, and the shared environment maps.

use std::path::{Path, PathBuf};

use luz::image::oiio::{self, ImageError, ImageF32, TextureSystem, Wrap, read_image_rgb};

/// A fresh directory for one test (tests run in parallel in one process).
fn test_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("luz-oiio-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Small deterministic generator (SplitMix64), so failures reproduce.
struct Rng(u64);
impl Rng {
    fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// Uniform in [lo, hi).
    fn uniform(&mut self, lo: f32, hi: f32) -> f32 {
        let u = (self.next_u64() >> 40) as f32 / (1u64 << 24) as f32;
        lo + (hi - lo) * u
    }
}

/// Pixels with distinct values per channel, including negatives (as in DWAB env maps).
fn test_pixels(w: usize, h: usize, seed: u64) -> ImageF32 {
    let mut rng = Rng(seed);
    let rgb = (0..w * h)
        .map(|_| {
            [
                rng.uniform(-0.5, 4.0),
                rng.uniform(0.0, 1.0),
                rng.uniform(0.0, 100.0),
            ]
        })
        .collect();
    ImageF32 {
        width: w,
        height: h,
        rgb,
    }
}

fn write_exr(path: &Path, img: &ImageF32) {
    exr::prelude::write_rgb_file(path, img.width, img.height, |x, y| {
        let p = img.pixel(x, y);
        (p[0], p[1], p[2])
    })
    .unwrap();
}

fn write_exr_piz(path: &Path, img: &ImageF32) {
    use exr::prelude::*;
    let channels = SpecificChannels::rgb(|Vec2(x, y): Vec2<usize>| {
        let p = img.pixel(x, y);
        (p[0], p[1], p[2])
    });
    let encoding = Encoding {
        compression: Compression::PIZ,
        blocks: Blocks::ScanLines,
        line_order: LineOrder::Increasing,
    };
    let layer = Layer::new(
        (img.width, img.height),
        LayerAttributes::default(),
        encoding,
        channels,
    );
    Image::from_layer(layer).write().to_file(path).unwrap();
}

/// Relative 1e-5 agreement, relative to the larger of the value and `scale`: OIIO computes
/// bilinear weights in f32 (`s * width` loses ~1e-7 relative), so the error scales with the
/// texels in the footprint, not with the (possibly much smaller) interpolated result.
fn assert_close_scaled(got: [f32; 3], want: [f32; 3], scale: [f32; 3], what: &str) {
    for c in 0..3 {
        let tol = 1e-5 * want[c].abs().max(scale[c]).max(1.0);
        assert!(
            (got[c] - want[c]).abs() <= tol,
            "{what}: channel {c}: OIIO {got:?} vs Rust {want:?}"
        );
    }
}

/// The largest magnitude per channel, the `scale` of [`assert_close_scaled`].
fn channel_max(img: &ImageF32) -> [f32; 3] {
    img.rgb
        .iter()
        .fold([0.0f32; 3], |m, p| [0, 1, 2].map(|c| m[c].max(p[c].abs())))
}

fn assert_close(got: [f32; 3], want: [f32; 3], what: &str) {
    for c in 0..3 {
        let tol = 1e-5 * want[c].abs().max(1.0);
        assert!(
            (got[c] - want[c]).abs() <= tol,
            "{what}: channel {c}: OIIO {got:?} vs Rust {want:?}"
        );
    }
}

#[test]
fn exr_read_whole_is_exact() {
    let dir = test_dir("exact");
    let img = test_pixels(7, 5, 1);
    let path = dir.join("plain.exr");
    write_exr(&path, &img);
    let read = read_image_rgb(&path).unwrap();
    assert_eq!(read, img);
    assert!(oiio::is_loaded());
    // Loaded from the anonymous memfd (not the temp-file fallback), with OIIO behind it.
    let maps = std::fs::read_to_string("/proc/self/maps").unwrap();
    assert!(
        maps.contains("memfd:luz-oiio-shim"),
        "shim not mapped from memfd"
    );
    assert!(maps.contains("libOpenImageIO"), "libOpenImageIO not mapped");

    // PIZ, one of the wavelet codecs OpenImageIO must decode (lossless for f32).
    let path = dir.join("piz.exr");
    write_exr_piz(&path, &img);
    assert_eq!(read_image_rgb(&path).unwrap(), img);
}

#[test]
fn texture_bilinear_matches_rust_reference() {
    let dir = test_dir("bilinear");
    let img = test_pixels(9, 6, 2);
    let path = dir.join("tex.exr");
    write_exr(&path, &img);
    let ts = TextureSystem::new().unwrap();
    let mut rng = Rng(3);
    for (ws, wt) in [
        (Wrap::Periodic, Wrap::Periodic),
        (Wrap::Clamp, Wrap::Clamp),
        (Wrap::Periodic, Wrap::Clamp),
        (Wrap::Black, Wrap::Black),
    ] {
        let tex = ts.open(&path, ws, wt).unwrap();
        assert_eq!((tex.width(), tex.height(), tex.channels()), (9, 6, 3));

        // Pixel centres: exact texels.
        for j in 0..img.height {
            for i in 0..img.width {
                let (s, t) = ((i as f32 + 0.5) / 9.0, (j as f32 + 0.5) / 6.0);
                assert_close(tex.lookup(s, t), img.pixel(i, j), "pixel centre");
            }
        }
        // Random points, including outside [0, 1] to exercise the wrap.
        let mut pts: Vec<(f32, f32)> = Vec::new();
        for _ in 0..2000 {
            pts.push((rng.uniform(-0.4, 1.4), rng.uniform(-0.4, 1.4)));
        }
        // Near the edges and the half-texel border band, where wrap modes differ.
        for e in [0.0f32, 1e-4, 0.5 / 9.0, 1.0 / 18.0 + 1e-3, 0.999_9, 1.0] {
            for _ in 0..50 {
                let u = rng.uniform(0.0, 1.0);
                pts.extend([(e, u), (1.0 - e, u), (u, e), (u, 1.0 - e)]);
            }
        }
        let scale = channel_max(&img);
        for &(s, t) in &pts {
            assert_close_scaled(
                tex.lookup(s, t),
                img.bilinear(s, t, ws, wt),
                scale,
                &format!("({s}, {t}) wrap {ws:?}/{wt:?}"),
            );
        }

        // The batch agrees with single lookups.
        let (s, t): (Vec<f32>, Vec<f32>) = pts.iter().copied().unzip();
        let mut out = vec![[0.0f32; 3]; pts.len()];
        tex.try_lookup_batch(&s, &t, &mut out).unwrap();
        for (k, &(s, t)) in pts.iter().enumerate() {
            assert_eq!(out[k], tex.lookup(s, t));
        }
    }
}

#[test]
fn texture_lookups_from_many_threads() {
    fn assert_send_sync<T: Send + Sync>() {}
    assert_send_sync::<luz::image::Texture>();
    assert_send_sync::<TextureSystem>();

    let dir = test_dir("threads");
    let img = test_pixels(16, 8, 4);
    let path = dir.join("tex.exr");
    write_exr(&path, &img);
    let ts = TextureSystem::new().unwrap();
    let tex = ts.open(&path, Wrap::Periodic, Wrap::Clamp).unwrap();
    drop(ts); // textures keep their system alive
    let scale = channel_max(&img);
    std::thread::scope(|scope| {
        for k in 0..8 {
            let (tex, img) = (&tex, &img);
            scope.spawn(move || {
                let mut rng = Rng(100 + k);
                for _ in 0..5000 {
                    let (s, t) = (rng.uniform(-1.0, 2.0), rng.uniform(0.0, 1.0));
                    let want = img.bilinear(s, t, Wrap::Periodic, Wrap::Clamp);
                    assert_close_scaled(tex.lookup(s, t), want, scale, "threaded");
                }
            });
        }
    });
}

fn assert_error_names_path(err: ImageError, path: &Path) {
    let msg = err.to_string();
    eprintln!("expected error: {msg}");
    assert!(
        msg.contains(&path.display().to_string()),
        "error message does not name {}: {msg}",
        path.display()
    );
}

#[test]
fn missing_file_is_an_error_naming_the_path() {
    let dir = test_dir("missing");
    let path = dir.join("does-not-exist.exr");
    assert_error_names_path(read_image_rgb(&path).unwrap_err(), &path);
    let ts = TextureSystem::new().unwrap();
    assert_error_names_path(ts.open(&path, Wrap::Clamp, Wrap::Clamp).unwrap_err(), &path);
}

#[test]
fn corrupt_file_is_an_error_naming_the_path() {
    let dir = test_dir("corrupt");
    let mut rng = Rng(5);
    let bytes: Vec<u8> = (0..4096).map(|_| rng.next_u64() as u8).collect();
    let path = dir.join("garbage.exr");
    std::fs::write(&path, &bytes).unwrap();
    assert_error_names_path(read_image_rgb(&path).unwrap_err(), &path);
    let ts = TextureSystem::new().unwrap();
    assert_error_names_path(ts.open(&path, Wrap::Clamp, Wrap::Clamp).unwrap_err(), &path);

    // A valid EXR header with the pixel data cut off: fails while decoding, not opening.
    let img = test_pixels(64, 64, 6);
    let good = dir.join("good.exr");
    write_exr(&good, &img);
    let full = std::fs::read(&good).unwrap();
    let path = dir.join("truncated.exr");
    std::fs::write(&path, &full[..full.len() / 2]).unwrap();
    assert_error_names_path(read_image_rgb(&path).unwrap_err(), &path);
}

/// 8-bit PNGs come back as stored: sRGB-encoded code values / 255. luz leaves decoding to the
/// caller (`srgb_to_linear`), which knows whether the texture is colour or data.
#[test]
fn png_loads_as_stored() {
    let dir = test_dir("png");
    let (w, h) = (5u32, 3u32);
    let rgb = image::RgbImage::from_fn(w, h, |x, y| {
        image::Rgb([(x * 50) as u8, (y * 100) as u8, (x * 7 + y * 31) as u8])
    });
    let path = dir.join("rgb.png");
    rgb.save(&path).unwrap();
    let read = read_image_rgb(&path).unwrap();
    assert_eq!((read.width, read.height), (5, 3));
    for y in 0..h {
        for x in 0..w {
            let want = rgb.get_pixel(x, y).0.map(|v| f32::from(v) / 255.0);
            assert_close(read.pixel(x as usize, y as usize), want, "png rgb");
        }
    }

    // Grey replicates to RGB, in whole reads and texture lookups.
    let grey = image::GrayImage::from_fn(w, h, |x, y| image::Luma([(x * 40 + y * 60) as u8]));
    let path = dir.join("grey.png");
    grey.save(&path).unwrap();
    let read = read_image_rgb(&path).unwrap();
    let v = f32::from(grey.get_pixel(3, 2).0[0]) / 255.0;
    assert_close(read.pixel(3, 2), [v; 3], "png grey");
    let ts = TextureSystem::new().unwrap();
    let tex = ts.open(&path, Wrap::Clamp, Wrap::Clamp).unwrap();
    assert_eq!(tex.channels(), 1);
    assert_close(tex.lookup(3.5 / 5.0, 2.5 / 3.0), [v; 3], "png grey texture");

    // Alpha is dropped, not multiplied into the colour (OIIO would premultiply by default).
    let rgba = image::RgbaImage::from_fn(w, h, |x, _| image::Rgba([200, 100, 50, (x * 60) as u8]));
    let path = dir.join("rgba.png");
    rgba.save(&path).unwrap();
    let read = read_image_rgb(&path).unwrap();
    let want = [200.0 / 255.0, 100.0 / 255.0, 50.0 / 255.0];
    assert_close(read.pixel(0, 0), want, "png rgba, alpha 0");
    assert_close(read.pixel(2, 1), want, "png rgba, alpha 120");
    let tex = ts.open(&path, Wrap::Clamp, Wrap::Clamp).unwrap();
    assert_close(tex.lookup(0.5 / 5.0, 0.5 / 3.0), want, "png rgba texture");
}

/// The environment maps of the shared data folder (not part of the repository).
#[test]
fn shared_envmaps_load() {
    let root = std::env::var_os("LUZ_SHARED_DATA")
        .map(PathBuf::from)
        .unwrap_or_else(|| Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/data"));
    let dir = root.join("envmaps");
    let Ok(entries) = std::fs::read_dir(&dir) else {
        eprintln!(
            "skipped: shared environment maps not found at {}",
            dir.display()
        );
        return;
    };
    let mut paths: Vec<PathBuf> = entries
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| {
            p.extension()
                .is_some_and(|e| e.eq_ignore_ascii_case("exr") || e.eq_ignore_ascii_case("hdr"))
        })
        .collect();
    paths.sort();
    assert!(!paths.is_empty(), "no .exr/.hdr files in {}", dir.display());
    let ts = TextureSystem::new().unwrap();
    for path in &paths {
        let img = read_image_rgb(path).unwrap_or_else(|e| panic!("{e}"));
        assert!(img.width > 0 && img.height > 0);
        let mut min = [f32::INFINITY; 3];
        let mut max = [f32::NEG_INFINITY; 3];
        for p in &img.rgb {
            for c in 0..3 {
                assert!(p[c].is_finite(), "{}: non-finite value", path.display());
                min[c] = min[c].min(p[c]);
                max[c] = max[c].max(p[c]);
            }
        }
        eprintln!(
            "{}: {}x{}, min {min:?}, max {max:?}",
            path.display(),
            img.width,
            img.height
        );
        // The texture path agrees with the whole read (spot checks; DWAB is lossy, but both
        // decode the same bits).
        let tex = ts.open(path, Wrap::Periodic, Wrap::Clamp).unwrap();
        assert_eq!((tex.width(), tex.height()), (img.width, img.height));
        let mut rng = Rng(7);
        for _ in 0..200 {
            let (s, t) = (rng.uniform(0.0, 1.0), rng.uniform(0.0, 1.0));
            let want = img.bilinear(s, t, Wrap::Periodic, Wrap::Clamp);
            let what = format!("{}: ({s}, {t})", path.display());
            assert_close_scaled(tex.lookup(s, t), want, max, &what);
        }
    }
}
