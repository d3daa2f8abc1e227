//! Environment-map specifics beyond the light table: the axis convention, warps on degenerate
//! map shapes and both row placements, sanitising of bad texels, poles and black maps, every
//! shared map, a real map's density > 0 wherever it emits and its power from a file read
//! lazily, and the raw-texel table whose bias the Monte Carlo integral must catch.

mod common;

use std::f64::consts::PI;
use std::path::PathBuf;

use common::fixtures::*;
use common::quadrature::{GL5, chart_masses};
use common::stats::{Estimate, mean_se};
use glam::{DVec3, Mat3, Vec2, Vec3};
use luz::image::TextureSystem;
use luz::lights::envmap::{TableBound, dir_to_uv, uv_to_dir};
use luz::lights::{EnvMap, EnvSampling, EnvTable, Light, LightSampleContext, LightSource};

const N: usize = 1_000_000;

fn lum(c: Vec3) -> f64 {
    luz::geometry::luminance(c) as f64
}

/// MC estimate of ∫ Y(L) dω from the light's own samples: E[Y(radiance)/pdf] (failures = 0).
fn env_integral_mc(light: &Light, c: &LightSampleContext, seed: u64, n: usize) -> (f64, f64) {
    let Estimate { mean, se, .. } =
        mean_se((0..n).map(|i| match light.sample_li(c, u2(seed, i)) {
            Some(s) => lum(s.radiance) / s.pdf as f64,
            None => 0.0,
        }));
    (mean, se)
}

/// ∫ L dω of the filtered radiance by tensor Gauss–Legendre on pieces whose edges include
/// every texel centre (where bilinear is polynomial), `sub`-fold refined for sin θ.
fn exact_integral(light: &EnvMap, w: usize, h: usize, sub: usize) -> DVec3 {
    let breaks = |n: usize| -> Vec<f64> {
        let b: Vec<f64> = (0..=2 * n).map(|k| k as f64 / (2 * n) as f64).collect();
        let mut f = Vec::new();
        for k in 0..b.len() - 1 {
            for s in 0..sub {
                f.push(b[k] + (b[k + 1] - b[k]) * s as f64 / sub as f64);
            }
        }
        f.push(1.0);
        f
    };
    let (bu, bv) = (breaks(w), breaks(h));
    let mut acc = DVec3::ZERO;
    for v in bv.windows(2) {
        for u in bu.windows(2) {
            let (u0, u1, v0, v1) = (u[0], u[1], v[0], v[1]);
            for (xa, wa) in GL5 {
                for (xb, wb) in GL5 {
                    let uu = 0.5 * (u0 + u1) + 0.5 * (u1 - u0) * xa;
                    let vv = 0.5 * (v0 + v1) + 0.5 * (v1 - v0) * xb;
                    let l = light
                        .radiance_uv(Vec2::new(uu as f32, vv as f32))
                        .as_dvec3();
                    let dw = 0.25 * (u1 - u0) * (v1 - v0) * 2.0 * PI * PI * (PI * vv).sin();
                    acc += l * (wa * wb * dw);
                }
            }
        }
    }
    acc
}

/// Filtered radiance > 0 ⇒ pdf > 0, on `n` uniform directions away from the poles.
fn assert_pdf_positive_where_lit(l: &EnvMap, seed: u64, n: usize, name: &str) {
    let c = ctx(Vec3::ZERO, Vec3::ZERO);
    for i in 0..n {
        let d = luz::sampling::warp::uniform_sphere(u2(seed, i));
        let lt = l.to_local(d);
        if l.le(d).max_element() > 0.0 && (lt.x * lt.x + lt.z * lt.z) > 1e-6 {
            assert!(
                l.pdf_li(&c, d, None) > 0.0,
                "{name}: pdf 0 where Le > 0 at {d}"
            );
        }
    }
}

#[test]
fn env_pdf_is_positive_wherever_the_map_emits() {
    for (name, img) in [
        ("hot", hot_texel_map()),
        ("gradient", gradient_map()),
        ("3x2", three_by_two()),
    ] {
        for sampling in MAP_STRATEGIES {
            let l = env(img.clone(), sampling);
            assert_pdf_positive_where_lit(&l, 92, 200_000, &format!("{name} {}", sampling.name()));
        }
    }
}

/// Poles give a finite density; a black map no samples; bad texels are sanitised.
#[test]
fn env_poles_black_maps_and_bad_texels() {
    let c0 = ctx(Vec3::new(1.0, 2.0, 3.0), Vec3::ZERO);
    let l = env(gradient_map(), EnvSampling::Importance);
    let pole = l.to_world(Vec3::Y);
    let p = l.pdf_li(&c0, pole, None);
    assert!(p.is_finite() && p >= 0.0);
    assert!(!l.pdf_li(&c0, -pole, None).is_nan());
    let black = env(image(4, 2, |_, _| [0.0; 3]), EnvSampling::Importance);
    assert!(black.sample_li(&c0, Vec2::new(0.3, 0.3)).is_none());
    assert_eq!(black.pdf_li(&c0, Vec3::X, None), 0.0);
    let bad = env(
        image(4, 2, |x, _| match x {
            0 => [-1.0, 1.0, 1.0],
            1 => [f32::NAN, 1.0, 1.0],
            2 => [f32::INFINITY, 1.0, 1.0],
            _ => [1.0; 3],
        }),
        EnvSampling::Importance,
    );
    for i in 0..10_000 {
        let s = bad.sample_li(&c0, u2(93, i)).unwrap();
        assert!(s.radiance.is_finite() && s.radiance.min_element() >= 0.0);
    }
    // Cosine sampling without a normal falls back to uniform.
    let cosine = env(gradient_map(), EnvSampling::Cosine);
    let free = ctx(Vec3::ZERO, Vec3::ZERO);
    assert!((cosine.pdf_li(&free, Vec3::X, None) - 0.25 / std::f32::consts::PI).abs() < 1e-7);
}

#[test]
fn env_axis_convention() {
    let l = EnvMap::from_image(
        image(4, 2, |x, _| [x as f32, 0.0, 0.0]),
        Mat3::IDENTITY,
        1.0,
        EnvSampling::Uniform,
        EnvTable::default(),
    );
    assert!((uv_to_dir(Vec2::new(0.0, 0.5)) - -Vec3::Z).length() < 1e-6);
    assert!((uv_to_dir(Vec2::new(0.25, 0.5)) - Vec3::X).length() < 1e-6);
    assert!((uv_to_dir(Vec2::new(0.3, 0.0)) - Vec3::Y).length() < 1e-6);
    let uv = dir_to_uv(Vec3::X);
    assert!((uv - Vec2::new(0.25, 0.5)).length() < 1e-6);
    // u = 3/8 is texel 1's centre (value 1).
    let d = uv_to_dir(Vec2::new(0.375, 0.25));
    assert!((l.le(d).x - 1.0).abs() < 1e-5);
    // Rotation: le(to_world · d) is the local value.
    let r = EnvMap::from_image(
        image(4, 2, |x, _| [x as f32, 0.0, 0.0]),
        rotation(),
        2.0,
        EnvSampling::Uniform,
        EnvTable::default(),
    );
    assert!((r.le(rotation() * d).x - 2.0).abs() < 1e-4);
}

#[test]
fn env_mutation_raw_texel_table_is_biased_and_the_filtered_table_is_not() {
    let raw = EnvMap::from_image(
        hot_texel_map(),
        rotation(),
        1.5,
        EnvSampling::Table,
        EnvTable {
            bound: TableBound::RawTexels,
            ..EnvTable::default()
        },
    );
    let good = env(hot_texel_map(), EnvSampling::Table);
    let c0 = ctx(Vec3::ZERO, Vec3::ZERO);
    let exact = lum(exact_integral(&good, 8, 4, 4).as_vec3());
    // The product's samples at a receiver whose normal faces away from the texel too: its
    // floor keeps the density > 0 behind the surface, so ∫ L dω stays unbiased.
    let product = |compensated| EnvSampling::Product { compensated };
    for (k, sampling) in [
        EnvSampling::Importance,
        EnvSampling::Compensated,
        product(false),
        product(true),
    ]
    .into_iter()
    .enumerate()
    {
        let l = Light::EnvMap(env(hot_texel_map(), sampling));
        let c = ctx(Vec3::ZERO, if k >= 2 { tilted() } else { Vec3::ZERO });
        let (m, se) = env_integral_mc(&l, &c, 134 + k as u64, N);
        eprintln!(
            "unbiasedness, hot texel, {}: {m:.5} ± {se:.1e}",
            sampling.name()
        );
        assert!(
            (m - exact).abs() <= 4.0 * se + 1e-4 * exact,
            "{} biased",
            sampling.name()
        );
    }
    let (mg, sg) = env_integral_mc(&Light::EnvMap(good.clone()), &c0, 131, N);
    let (mr, sr) = env_integral_mc(&Light::EnvMap(raw.clone()), &c0, 132, N);
    eprintln!(
        "unbiasedness, hot texel: exact ∫Y dω {exact:.5}; filtered table {mg:.5} ± {sg:.1e}; \
         MUTANT raw table {mr:.5} ± {sr:.1e}"
    );
    assert!(
        (mg - exact).abs() <= 4.0 * sg + 1e-4 * exact,
        "correct table biased"
    );
    assert!(
        (mr - exact).abs() > 4.0 * sr + 1e-4 * exact,
        "MUTANT raw-texel table not caught"
    );
    // And directly: the raw table gives pdf 0 where the filtered radiance is > 0.
    let holes = (0..100_000)
        .map(|i| luz::sampling::warp::uniform_sphere(u2(133, i)))
        .filter(|&d| raw.le(d).max_element() > 0.0 && raw.pdf_li(&c0, d, None) == 0.0)
        .count();
    eprintln!("MUTANT raw table: {holes} of 100000 uniform directions have Le > 0 and pdf 0");
    assert!(holes > 0);
}

#[test]
fn env_all_shared_maps_sanitised_and_consistent() {
    let Some(pisa) = shared_map() else { return };
    let dir = pisa.parent().unwrap().to_owned();
    let ts = TextureSystem::new().unwrap();
    let c = ctx(Vec3::ZERO, Vec3::ZERO);
    let mut names: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    names.sort();
    for path in names {
        let l = EnvMap::from_file(
            &ts,
            &path,
            rotation(),
            1.0,
            EnvSampling::Importance,
            EnvTable::default(),
        )
        .unwrap();
        let mut rejected = 0;
        for i in 0..20_000 {
            let Some(s) = l.sample_li(&c, u2(141, i)) else {
                rejected += 1;
                continue;
            };
            assert!(s.radiance.is_finite() && s.radiance.min_element() >= 0.0);
            assert!((s.radiance / s.pdf).is_finite());
            assert_eq!(s.pdf, l.pdf_li(&c, s.wi, None));
        }
        eprintln!(
            "{}: table {:?}, {rejected} of 20000 samples rejected",
            path.display(),
            l.distribution().map(|d| d.resolution())
        );
        assert!(rejected < 20, "{}", path.display());
    }
}

/// Degenerate map shapes (1×1, one column, one row) and both row placements: the warps'
/// density integrates to 1 over the sphere and every sample reports pdf_li's density.
#[test]
fn env_warp_degenerate_shapes_and_both_placements() {
    use luz::lights::envmap::RowPlacement;
    let c0 = ctx(Vec3::ZERO, Vec3::ZERO);
    for (w, h) in [(1, 1), (1, 5), (7, 1), (2, 2)] {
        for rows in [RowPlacement::Centres, RowPlacement::Poles] {
            let product = EnvSampling::Product { compensated: true };
            for sampling in [EnvSampling::Importance, EnvSampling::Compensated, product] {
                // The product at a receiver with a normal (without one it is the warp).
                let c0 = if sampling == product {
                    ctx(Vec3::ZERO, tilted())
                } else {
                    c0
                };
                let img = image(w, h, |x, y| [1.0 + x as f32, 0.5 + y as f32, 2.0]);
                let table = EnvTable {
                    rows,
                    ..EnvTable::default()
                };
                let l = EnvMap::from_image(img, rotation(), 1.0, sampling, table);
                let name = format!("{w}×{h} {rows:?} {}", sampling.name());
                // Cells of 1/(2w) in u and 1/(2h(h − 1)) in v hold the kinks of both
                // placements (texel centres (x + ½)/w, (y + ½)/h; rows on y/(h − 1)) on
                // their edges, where the midpoint rule is exact for a bilinear warp.
                let nv = 2 * h * (h - 1).max(1);
                let total: f64 = chart_masses(2 * w, nv, 4, |d| l.to_world(d), &|d| {
                    l.pdf_li(&c0, d, None) as f64
                })
                .iter()
                .sum();
                assert!((total - 1.0).abs() < 1e-5, "{name}: ∫ pdf = {total}");
                for i in 0..20_000 {
                    let s = l.sample_li(&c0, u2(97, i)).expect("a lit map samples");
                    assert_eq!(s.pdf, l.pdf_li(&c0, s.wi, None), "{name}");
                    assert!(s.pdf > 0.0 && (s.radiance / s.pdf).is_finite(), "{name}");
                }
            }
        }
    }
}

/// Each shared map with each importance strategy (its χ² is in the light table): density > 0
/// wherever it emits, the power of a lazily read file (texel-centre lookups) equal to the
/// texel sum, and the Monte Carlo ∫ Y(L) dω of its samples on the texel sum.
#[test]
fn env_real_maps_emit_where_dense_and_integrate_to_the_texel_sum() {
    let Some(pisa) = shared_map() else { return };
    let ts = TextureSystem::new().unwrap();
    let c = ctx(Vec3::ZERO, Vec3::ZERO);
    for (k, path) in [pisa.clone(), pisa.with_file_name("sunset.exr")]
        .iter()
        .enumerate()
    {
        let file = path.file_name().unwrap().to_string_lossy().into_owned();
        let lazy = EnvMap::from_file(
            &ts,
            path,
            Mat3::IDENTITY,
            1.0,
            EnvSampling::Uniform,
            EnvTable::default(),
        )
        .unwrap();
        assert!(lazy.distribution().is_none());
        for (j, sampling) in MAP_STRATEGIES.into_iter().enumerate() {
            let name = format!("{file} {}", sampling.name());
            let seed = 801 + 10 * k as u64 + j as u64;
            let l = EnvMap::from_file(
                &ts,
                path,
                Mat3::IDENTITY,
                1.0,
                sampling,
                EnvTable::default(),
            )
            .unwrap();
            assert_pdf_positive_where_lit(&l, seed, 200_000, &name);
            let (a, b) = (lum(lazy.radiance_integral()), lum(l.radiance_integral()));
            assert!((a - b).abs() <= 1e-4 * b, "{name}: {a} vs {b}");
            let (mc, se) = env_integral_mc(&Light::EnvMap(l.clone()), &c, seed + 100, N);
            eprintln!("{name}: ∫Y dω MC {mc:.5} ± {se:.5} vs texel sum {b:.5}");
            // The texel sum ignores bilinear filtering: 0.2 % on top of 4σ.
            assert!((mc - b).abs() <= 4.0 * se + 2e-3 * b, "{name}");
        }
    }
}
