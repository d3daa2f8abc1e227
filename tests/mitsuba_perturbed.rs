//! Statistical tests of Mitsuba 3's `normalmap` and `bumpmap`: χ² fits of each sampler
//! against its own `pdf` over equal-solid-angle cells (Šidák-corrected), planted mutations
//! that must fail, sample/pdf/eval consistency, directional albedo (quadrature vs. Monte
//! Carlo, ≤ the nested material's), and degenerate maps.

mod common;

use common::chi2::{Chi2Result, SphericalGrid, chi2_directions};
use common::stats::{mean_se, sidak_alpha};
use glam::{Affine2, Vec2, Vec3};
use luz::geometry::{Rgb, luminance};
use luz::image::ImageF32;
use luz::materials::mi_microfacet::MicrofacetKind;
use luz::materials::perturbed::Perturbed;
use luz::materials::textures::WrapMode;
use luz::materials::*;

const N: usize = 1_000_000;
/// χ² tests a correct sampler must pass (see the tests below).
const N_PASS_TESTS: usize = 4;
/// A plane: ∂p/∂u = x, ∂p/∂v = y, the normal z, and the identity frame.
const SP: &ShadingPoint = &ShadingPoint::at(Vec2::new(0.3, 0.6));

fn alpha() -> f64 {
    sidak_alpha(0.01, N_PASS_TESTS)
}

fn wo_at(theta_deg: f32) -> Vec3 {
    common::bsdf::wo_at(theta_deg, 0.4)
}

fn draw(m: &Material, wo: Vec3, seed: u64, n: usize) -> impl Iterator<Item = Option<BsdfSample>> {
    common::bsdf::draw(m, wo, SP, seed, n)
}

fn diffuse() -> Material {
    Material::Diffuse(Diffuse {
        reflectance: Texture::Constant(Rgb::new(0.8, 0.5, 0.2)),
        two_sided: false,
    })
}

fn ggx(au: f32, av: f32) -> Material {
    let k = |v| Texture::Constant(Rgb::splat(v));
    Material::RoughConductor(RoughConductor {
        rough: Some(Roughness {
            kind: MicrofacetKind::Ggx,
            alpha_u: k(au),
            alpha_v: k(av),
        }),
        eta: Rgb::ZERO,
        k: Rgb::ONE,
        specular: None,
    })
}

fn normalmap(c: Vec3, flip: bool, shadowing: bool, nested: Material) -> Material {
    Material::NormalMap(Box::new(NormalMap {
        normals: Texture::Constant(c),
        flip_invalid_normals: flip,
        inner: Perturbed { nested, shadowing },
    }))
}

/// A height ramp h = 0.8 x² + 0.5 y (x, y the texel's corner in [0, 1)), so that the gradient at `SP` tilts the
/// normal by tens of degrees towards −u and −v.
fn ramp() -> Texture {
    let (w, h) = (8, 8);
    let rgb = (0..w * h)
        .map(|i| {
            let (x, y) = ((i % w) as f32 / w as f32, (i / w) as f32 / h as f32);
            [0.8 * x * x + 0.5 * y; 3]
        })
        .collect();
    let img = ImageF32 {
        width: w,
        height: h,
        rgb,
    };
    Texture::Bitmap(std::sync::Arc::new(Bitmap::new(
        img,
        WrapMode::Clamp,
        false,
        Affine2::IDENTITY,
    )))
}

fn bumpmap(scale: f32, flip: bool, shadowing: bool, nested: Material) -> Material {
    Material::BumpMap(Box::new(BumpMap {
        height: ramp(),
        scale,
        flip_invalid_normals: flip,
        inner: Perturbed { nested, shadowing },
    }))
}

/// A constant normal tilted ~30° from z, as a normal-map colour.
const TILT: Vec3 = Vec3::new(0.75, 0.38, 0.9);

fn chi2_with(m: &Material, pdf_of: &Material, wo: Vec3, seed: u64) -> Chi2Result {
    chi2_directions(
        &SphericalGrid::hemisphere(Vec3::Z, 48, 64),
        draw(m, wo, seed, N).map(|s| s.map(|s| s.wi)),
        |d| pdf_of.pdf(wo, d, SP) as f64,
    )
}

// ------------------------------------------------------------ χ²: correct samplers pass

#[test]
fn normal_and_bump_maps_pass_chi2() {
    // 4 tests: each map over a diffuse and over an anisotropic GGX conductor, with and
    // without the flip and the shadowing term.
    for (name, m, wo, seed) in [
        (
            "normalmap over diffuse",
            normalmap(TILT, true, true, diffuse()),
            wo_at(35.0),
            11,
        ),
        (
            "normalmap (flags off) over GGX 0.2×0.4",
            normalmap(TILT, false, false, ggx(0.2, 0.4)),
            wo_at(60.0),
            12,
        ),
        (
            "bumpmap over diffuse",
            bumpmap(1.0, true, true, diffuse()),
            wo_at(30.0),
            13,
        ),
        (
            "bumpmap (flags off) over GGX 0.3",
            bumpmap(0.7, false, false, ggx(0.3, 0.3)),
            wo_at(50.0),
            14,
        ),
    ] {
        chi2_with(&m, &m, wo, seed).assert_passes(name, alpha());
    }
}

// ------------------------------------------------------------ planted mutations fail

#[test]
fn normalmap_samples_against_the_unperturbed_pdf_are_rejected() {
    let m = normalmap(TILT, true, true, diffuse());
    chi2_with(&m, &diffuse(), wo_at(35.0), 21)
        .assert_fails("mutant: normalmap pdf without the map", alpha());
}

#[test]
fn bumpmap_pdf_with_the_scale_off_is_rejected() {
    let m = bumpmap(1.0, true, true, diffuse());
    let wrong = bumpmap(0.8, true, true, diffuse());
    chi2_with(&m, &wrong, wo_at(30.0), 22)
        .assert_fails("mutant: bumpmap pdf with 0.8 × scale", alpha());
}

// ------------------------------------------------------------ consistency

fn cases() -> Vec<(String, Material, Vec3)> {
    let mut v = Vec::new();
    for t in [10.0f32, 50.0, 80.0] {
        for (flip, sh) in [(true, true), (false, false)] {
            let tag = format!("flip={flip} shadowing={sh} θ={t}");
            v.push((
                format!("normalmap diffuse {tag}"),
                normalmap(TILT, flip, sh, diffuse()),
                wo_at(t),
            ));
            v.push((
                format!("normalmap GGX {tag}"),
                normalmap(TILT, flip, sh, ggx(0.1, 0.3)),
                wo_at(t),
            ));
            v.push((
                format!("bumpmap diffuse {tag}"),
                bumpmap(1.0, flip, sh, diffuse()),
                wo_at(t),
            ));
            v.push((
                format!("bumpmap GGX {tag}"),
                bumpmap(0.5, flip, sh, ggx(0.3, 0.3)),
                wo_at(t),
            ));
        }
    }
    v
}

fn rel_close(a: f32, b: f32, tol: f32) -> bool {
    (a - b).abs() <= tol * a.abs().max(b.abs()) + 1e-12
}

#[test]
fn sampled_pdf_and_weight_match_pdf_and_eval() {
    for (name, m, wo) in &cases() {
        let mut n_ok = 0;
        for (i, s) in draw(m, *wo, 80, 20_000).enumerate() {
            let Some(s) = s else { continue };
            assert!(!s.delta && s.wi.z > 0.0, "{name}: {s:?}");
            assert!(
                s.weight.is_finite() && s.weight.min_element() >= 0.0,
                "{name}: {s:?}"
            );
            n_ok += 1;
            let pdf = m.pdf(*wo, s.wi, SP);
            assert!(
                rel_close(pdf, s.pdf, 1e-3),
                "{name} #{i}: pdf {pdf} vs {}",
                s.pdf
            );
            let w = m.eval(*wo, s.wi, SP) * s.wi.z.abs() / s.pdf;
            for c in 0..3 {
                assert!(
                    rel_close(w[c], s.weight[c], 2e-3),
                    "{name} #{i}: weight {w} vs {}",
                    s.weight
                );
            }
        }
        if n_ok == 0 {
            // Without the flip a viewer behind the perturbed normal sees a one-sided nested
            // material from below: nothing is sampled, and nothing may be evaluated either.
            for i in 0..200 {
                let d = wo_at(i as f32 * 0.45);
                let d = Vec3::new(d.x * (i as f32).cos(), d.x * (i as f32).sin(), d.z);
                assert_eq!(
                    m.eval(*wo, d, SP),
                    Rgb::ZERO,
                    "{name}: eval without samples"
                );
            }
        } else {
            assert!(n_ok > 2_000, "{name}: only {n_ok} samples");
        }
    }
}

// ------------------------------------------------------------ directional albedo

fn albedo_quadrature(m: &Material, wo: Vec3) -> f64 {
    let grid = SphericalGrid::hemisphere(Vec3::Z, 300, 96);
    let f = |d: Vec3| luminance(m.eval(wo, d, SP)) as f64 * d.z.abs() as f64;
    grid.cell_masses(&f).iter().sum()
}

fn albedo_mc(m: &Material, wo: Vec3, seed: u64, n: usize) -> (f64, f64) {
    let e = mean_se(draw(m, wo, seed, n).map(|x| x.map_or(0.0, |x| luminance(x.weight) as f64)));
    (e.mean, e.se)
}

/// With a white furnace conductor (F = 1) nested, the perturbed albedo is at most the
/// nested one at the perturbed viewer (≤ 1); the shadowing term only lowers it; and the
/// sampler's mean throughput equals the quadrature of eval·cos.
#[test]
fn directional_albedo_is_bounded_and_matches_monte_carlo() {
    const QUAD_TOL: f64 = 3e-3;
    let mut seed = 90;
    for t in [0.0f32, 45.0, 75.0] {
        let wo = wo_at(t);
        let mut with_shadowing = [0.0; 2];
        for (i, sh) in [false, true].into_iter().enumerate() {
            for (name, m) in [
                ("normalmap", normalmap(TILT, true, sh, ggx(0.5, 0.5))),
                ("bumpmap", bumpmap(1.0, true, sh, ggx(0.5, 0.5))),
            ] {
                seed += 1;
                let q = albedo_quadrature(&m, wo);
                let (mc, se) = albedo_mc(&m, wo, seed, 200_000);
                eprintln!(
                    "albedo {name} shadowing={sh} θo={t}°: quadrature {q:.4}, MC {mc:.4} ± {se:.4}"
                );
                assert!(q <= 1.0 + 1e-3, "{name} θo={t}: albedo {q} > 1");
                assert!(
                    (q - mc).abs() <= 4.0 * se + QUAD_TOL,
                    "{name} θo={t}: quadrature {q} vs MC {mc} ± {se}"
                );
                if name == "normalmap" {
                    with_shadowing[i] = q;
                }
            }
        }
        assert!(
            with_shadowing[1] <= with_shadowing[0] + 1e-6,
            "θo={t}: shadowing raised the albedo {with_shadowing:?}"
        );
    }
}

// ------------------------------------------------------------ stiff cases

/// A texel of ½ in every channel gives no normal: the frame stays unperturbed (the nested
/// material as it is), never NaN; a viewer and a light at grazing angles give finite values.
#[test]
fn degenerate_maps_and_grazing_directions_stay_finite() {
    let flat = normalmap(Vec3::splat(0.5), true, true, diffuse());
    let (wo, wi) = (wo_at(40.0), wo_at(20.0));
    assert_eq!(flat.eval(wo, wi, SP), diffuse().eval(wo, wi, SP));
    assert_eq!(flat.pdf(wo, wi, SP), diffuse().pdf(wo, wi, SP));
    let sideways = normalmap(Vec3::new(1.0, 0.5, 0.5), true, true, diffuse());
    let zero_uv = ShadingPoint {
        dpdu: Vec3::ZERO,
        dpdv: Vec3::ZERO,
        ..*SP
    };
    let bump = bumpmap(1.0, true, true, diffuse());
    for m in [&flat, &sideways, &bump] {
        for (a, b) in [(89.99f32, 30.0), (30.0, 89.99), (90.0, 45.0), (0.0, 90.0)] {
            let (wo, wi) = (wo_at(a), wo_at(b));
            for sp in [SP, &zero_uv] {
                let f = m.eval(wo, wi, sp);
                let p = m.pdf(wo, wi, sp);
                assert!(
                    f.is_finite() && f.min_element() >= 0.0,
                    "{m:?} {a} {b}: {f}"
                );
                assert!(p.is_finite() && p >= 0.0, "{m:?} {a} {b}: {p}");
                if let Some(s) = m.sample(wo, sp, 0.3, Vec2::new(0.2, 0.7)) {
                    assert!(s.weight.is_finite() && s.pdf.is_finite(), "{s:?}");
                }
            }
        }
    }
}
