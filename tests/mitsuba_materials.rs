//! Statistical tests of Mitsuba 3's BSDF models (`roughconductor`, `roughdielectric`,
//! `plastic`, `roughplastic`, `twosided`, `mask`, `blendbsdf`): χ² fits of each sampler against its own
//! `pdf` over equal-solid-angle cells (Šidák-corrected), planted mutations that must fail,
//! sample/pdf/eval consistency, and directional albedo (quadrature vs. Monte Carlo, ≤ 1).

mod common;

use common::chi2::{Chi2Result, SphericalGrid, chi2_directions};
use common::stats::{mean_se, sidak_alpha};
use glam::{Vec2, Vec3};
use luz::geometry::{Rgb, luminance};
use luz::materials::mi_microfacet::MicrofacetKind;
use luz::materials::*;

const N: usize = 1_000_000;
/// χ² tests a correct sampler must pass (see the tests below).
const N_PASS_TESTS: usize = 22;
const UV: &ShadingPoint = &ShadingPoint::at(Vec2::new(0.3, 0.6));

fn alpha() -> f64 {
    sidak_alpha(0.01, N_PASS_TESTS)
}

/// Incident direction at polar angle θ (degrees), slightly off the x axis in azimuth.
fn wo_at(theta_deg: f32) -> Vec3 {
    common::bsdf::wo_at(theta_deg, 0.4)
}

fn draw(m: &Material, wo: Vec3, seed: u64, n: usize) -> impl Iterator<Item = Option<BsdfSample>> {
    common::bsdf::draw(m, wo, UV, seed, n)
}

fn k(v: f32) -> Texture {
    Texture::Constant(Rgb::splat(v))
}

fn rough(kind: MicrofacetKind, au: f32, av: f32) -> Roughness {
    Roughness {
        kind,
        alpha_u: k(au),
        alpha_v: k(av),
    }
}

fn conductor(kind: MicrofacetKind, au: f32, av: f32) -> Material {
    Material::RoughConductor(RoughConductor {
        rough: Some(rough(kind, au, av)),
        eta: Rgb::new(0.2, 0.9, 1.1),
        k: Rgb::new(3.9, 2.4, 2.1),
        specular: None,
    })
}

fn dielectric(kind: MicrofacetKind, a: f32, eta: f32) -> Material {
    Material::RoughDielectric(RoughDielectric {
        rough: rough(kind, a, a),
        eta,
        specular_reflectance: None,
        specular_transmittance: None,
    })
}

fn roughplastic(kind: MicrofacetKind, a: f32, rho: f32) -> Material {
    Material::RoughPlastic(Box::new(RoughPlastic::new(
        kind,
        a,
        k(rho),
        None,
        1.5,
        false,
    )))
}

fn smoothplastic(rho: f32) -> Material {
    Material::SmoothPlastic(SmoothPlastic::new(k(rho), None, 1.5, false))
}

fn diffuse() -> Material {
    Material::Diffuse(Diffuse {
        reflectance: Texture::Constant(Rgb::new(0.8, 0.5, 0.2)),
        two_sided: false,
    })
}

fn mask(opacity: f32, nested: Material) -> Material {
    Material::Mask(Box::new(Mask {
        opacity: k(opacity),
        nested,
    }))
}

fn blend(w: f32, first: Material, second: Material) -> Material {
    Material::Blend(Box::new(Blend {
        weight: k(w),
        first,
        second,
    }))
}

fn smooth_conductor() -> Material {
    Material::RoughConductor(RoughConductor {
        rough: None,
        eta: Rgb::new(1.5, 1.1, 0.9),
        k: Rgb::new(3.0, 2.8, 2.6),
        specular: None,
    })
}

fn twosided(m: Material) -> Material {
    Material::TwoSided(Box::new(TwoSided {
        front: m.clone(),
        back: m,
    }))
}

/// χ² of the non-delta samples (delta samples count as mass off the grid, as the pdf
/// leaves it) against `pdf_of`'s density.
fn chi2_with(
    m: &Material,
    pdf_of: &Material,
    wo: Vec3,
    grid: &SphericalGrid,
    seed: u64,
) -> Chi2Result {
    chi2_directions(
        grid,
        draw(m, wo, seed, N).map(|s| s.filter(|s| !s.delta).map(|s| s.wi)),
        |d| pdf_of.pdf(wo, d, UV) as f64,
    )
}

fn chi2(m: &Material, wo: Vec3, grid: &SphericalGrid, seed: u64) -> Chi2Result {
    chi2_with(m, m, wo, grid, seed)
}

// ------------------------------------------------------------ χ²: correct samplers pass

#[test]
fn rough_conductors_pass_chi2() {
    use MicrofacetKind::*;
    let mut seed = 1;
    // 6 tests.
    for (kind, au, av) in [(Beckmann, 0.3, 0.3), (Ggx, 0.3, 0.3), (Beckmann, 0.1, 0.4)] {
        for t in [30.0, 75.0] {
            seed += 1;
            let m = conductor(kind, au, av);
            let r = chi2(
                &m,
                wo_at(t),
                &SphericalGrid::hemisphere(Vec3::Z, 48, 64),
                seed,
            );
            r.assert_passes(
                &format!("roughconductor {kind:?} α={au}/{av} θo={t}°"),
                alpha(),
            );
        }
    }
}

#[test]
fn rough_dielectrics_pass_chi2() {
    use MicrofacetKind::*;
    let mut seed = 20;
    // 6 tests: outside and inside, both distributions.
    for (kind, a) in [(Beckmann, 0.3), (Ggx, 0.2)] {
        for (t, below) in [(30.0, false), (70.0, false), (20.0, true)] {
            seed += 1;
            let m = dielectric(kind, a, 1.5);
            let wo = if below { -wo_at(t) } else { wo_at(t) };
            let r = chi2(&m, wo, &SphericalGrid::sphere(Vec3::Z, 64, 64), seed);
            r.assert_passes(
                &format!("roughdielectric {kind:?} α={a} wo.z={:.2}", wo.z),
                alpha(),
            );
        }
    }
}

#[test]
fn plastics_pass_chi2() {
    use MicrofacetKind::*;
    let mut seed = 40;
    // 4 rough + 2 smooth (its diffuse part; the delta lobe is mass off the grid).
    for (kind, a) in [(Beckmann, 0.1), (Ggx, 0.3)] {
        for t in [20.0, 70.0] {
            seed += 1;
            let m = roughplastic(kind, a, 0.5);
            let r = chi2(
                &m,
                wo_at(t),
                &SphericalGrid::hemisphere(Vec3::Z, 48, 64),
                seed,
            );
            r.assert_passes(&format!("roughplastic {kind:?} α={a} θo={t}°"), alpha());
        }
    }
    for t in [20.0, 70.0] {
        seed += 1;
        let r = chi2(
            &smoothplastic(0.5),
            wo_at(t),
            &SphericalGrid::hemisphere(Vec3::Z, 16, 32),
            seed,
        );
        r.assert_passes(&format!("plastic θo={t}°"), alpha());
    }
}

#[test]
fn twosided_and_mask_pass_chi2() {
    // 2 tests: two-sided diffuse from below; a 70 % mask over a rough conductor (the null
    // passes are mass off the grid).
    let r = chi2(
        &twosided(diffuse()),
        -wo_at(40.0),
        &SphericalGrid::sphere(Vec3::Z, 32, 32),
        60,
    );
    r.assert_passes("twosided diffuse from below", alpha());
    let m = mask(0.7, conductor(MicrofacetKind::Ggx, 0.4, 0.4));
    let r = chi2(
        &m,
        wo_at(40.0),
        &SphericalGrid::hemisphere(Vec3::Z, 48, 64),
        61,
    );
    r.assert_passes("mask 0.7 over GGX conductor", alpha());
}

#[test]
fn blends_pass_chi2() {
    // 2 tests: a diffuse and a GGX conductor at w = 0.35 (both sampled, one-sample MIS); a
    // smooth conductor (delta, mass off the grid) and a diffuse at w = 0.6.
    let m = blend(0.35, diffuse(), conductor(MicrofacetKind::Ggx, 0.25, 0.25));
    let r = chi2(
        &m,
        wo_at(35.0),
        &SphericalGrid::hemisphere(Vec3::Z, 48, 64),
        62,
    );
    r.assert_passes("blend 0.35 of diffuse and GGX conductor", alpha());
    let m = blend(0.6, smooth_conductor(), diffuse());
    let r = chi2(
        &m,
        wo_at(50.0),
        &SphericalGrid::hemisphere(Vec3::Z, 16, 32),
        63,
    );
    r.assert_passes("blend 0.6 of smooth conductor and diffuse", alpha());
}

// ------------------------------------------------------------ planted mutations fail

#[test]
fn blend_pdf_with_the_weights_swapped_is_rejected() {
    let m = blend(0.35, diffuse(), conductor(MicrofacetKind::Ggx, 0.25, 0.25));
    let wrong = blend(0.65, diffuse(), conductor(MicrofacetKind::Ggx, 0.25, 0.25));
    let r = chi2_with(
        &m,
        &wrong,
        wo_at(35.0),
        &SphericalGrid::hemisphere(Vec3::Z, 48, 64),
        73,
    );
    r.assert_fails("mutant: blend pdf with 1 − w", alpha());
}

#[test]
fn beckmann_pdf_with_roughness_five_percent_off_is_rejected() {
    let m = conductor(MicrofacetKind::Beckmann, 0.3, 0.3);
    let wrong = conductor(MicrofacetKind::Beckmann, 0.315, 0.315);
    let r = chi2_with(
        &m,
        &wrong,
        wo_at(45.0),
        &SphericalGrid::hemisphere(Vec3::Z, 48, 64),
        70,
    );
    r.assert_fails("mutant: Beckmann pdf with α × 1.05", alpha());
}

#[test]
fn ggx_samples_against_beckmann_pdf_are_rejected() {
    let m = dielectric(MicrofacetKind::Ggx, 0.2, 1.5);
    let wrong = dielectric(MicrofacetKind::Beckmann, 0.2, 1.5);
    let r = chi2_with(
        &m,
        &wrong,
        wo_at(30.0),
        &SphericalGrid::sphere(Vec3::Z, 64, 64),
        71,
    );
    r.assert_fails(
        "mutant: GGX sampler, Beckmann pdf (rough dielectric)",
        alpha(),
    );
}

#[test]
fn mask_pdf_without_opacity_is_rejected() {
    let m = mask(0.7, diffuse());
    let wrong = mask(1.0, diffuse());
    let r = chi2_with(
        &m,
        &wrong,
        wo_at(30.0),
        &SphericalGrid::hemisphere(Vec3::Z, 16, 32),
        72,
    );
    r.assert_fails("mutant: mask pdf without the opacity", alpha());
}

// ------------------------------------------------------------ consistency

fn rel_close(a: f32, b: f32, tol: f32) -> bool {
    (a - b).abs() <= tol * a.abs().max(b.abs()) + 1e-12
}

fn all_cases() -> Vec<(String, Material, Vec3)> {
    use MicrofacetKind::*;
    let mut v = Vec::new();
    for t in [10.0f32, 50.0, 80.0] {
        v.push((
            format!("roughconductor beckmann aniso θ={t}"),
            conductor(Beckmann, 0.1, 0.4),
            wo_at(t),
        ));
        v.push((
            format!("roughconductor ggx θ={t}"),
            conductor(Ggx, 0.3, 0.3),
            wo_at(t),
        ));
        v.push((
            format!("roughdielectric beckmann θ={t}"),
            dielectric(Beckmann, 0.3, 1.5),
            wo_at(t),
        ));
        v.push((
            format!("roughdielectric ggx inside θ={t}"),
            dielectric(Ggx, 0.2, 1.5),
            -wo_at(t),
        ));
        v.push((
            format!("roughplastic θ={t}"),
            roughplastic(Beckmann, 0.1, 0.5),
            wo_at(t),
        ));
        v.push((format!("plastic θ={t}"), smoothplastic(0.5), wo_at(t)));
        v.push((format!("twosided θ={t}"), twosided(diffuse()), -wo_at(t)));
        v.push((
            format!("mask θ={t}"),
            mask(0.6, conductor(Ggx, 0.3, 0.3)),
            wo_at(t),
        ));
        v.push((
            format!("blend diffuse + beckmann θ={t}"),
            blend(0.4, diffuse(), conductor(Beckmann, 0.2, 0.3)),
            wo_at(t),
        ));
        v.push((
            format!("blend smooth conductor + diffuse θ={t}"),
            blend(0.7, smooth_conductor(), diffuse()),
            wo_at(t),
        ));
    }
    v
}

#[test]
fn sampled_pdf_and_weight_match_pdf_and_eval() {
    for (name, m, wo) in &all_cases() {
        let mut n_ok = 0;
        for (i, s) in draw(m, *wo, 80, 50_000).enumerate() {
            let Some(s) = s else { continue };
            assert!(
                (s.wi.length() - 1.0).abs() < 1e-3,
                "{name}: |wi| = {}",
                s.wi.length()
            );
            assert!(
                s.weight.is_finite() && s.weight.min_element() >= 0.0,
                "{name}: {:?}",
                s.weight
            );
            if s.delta {
                assert!(
                    s.pdf > 0.0 && s.pdf <= 1.0,
                    "{name}: delta probability {}",
                    s.pdf
                );
                continue;
            }
            n_ok += 1;
            let pdf = m.pdf(*wo, s.wi, UV);
            assert!(
                rel_close(pdf, s.pdf, 1e-3),
                "{name} #{i}: pdf {pdf} vs sampled {}",
                s.pdf
            );
            let f = m.eval(*wo, s.wi, UV);
            let w = f * s.wi.z.abs() / s.pdf;
            for c in 0..3 {
                assert!(
                    rel_close(w[c], s.weight[c], 1e-3),
                    "{name} #{i}: weight {w} vs {}",
                    s.weight
                );
            }
        }
        assert!(n_ok > 10_000, "{name}: only {n_ok} non-delta samples");
    }
}

#[test]
fn smooth_conductor_and_mask_null_are_deltas() {
    let m = Material::RoughConductor(RoughConductor {
        rough: None,
        eta: Rgb::ZERO,
        k: Rgb::ONE,
        specular: Some(k(0.5)),
    });
    assert!(m.is_delta());
    let wo = wo_at(40.0);
    let s = m.sample(wo, UV, 0.5, Vec2::new(0.3, 0.7)).unwrap();
    // η = 0, k = 1 reflects everything: the weight is the specular tint.
    assert!(
        s.delta && (s.weight - Rgb::splat(0.5)).abs().max_element() < 1e-5,
        "{s:?}"
    );
    let m = mask(0.25, diffuse());
    let s = m.sample(wo, UV, 0.9, Vec2::new(0.3, 0.7)).unwrap();
    assert!(s.delta && s.wi == -wo && s.weight == Rgb::ONE && (s.pdf - 0.75).abs() < 1e-6);
}

// ------------------------------------------------------------ directional albedo

fn albedo_quadrature(m: &Material, wo: Vec3, n_theta: usize) -> f64 {
    let grid = SphericalGrid::sphere(Vec3::new(-wo.x, -wo.y, wo.z), n_theta, 96);
    let g2 = SphericalGrid::sphere(Vec3::new(-wo.x, -wo.y, -wo.z), n_theta, 96);
    let f = |d: Vec3| luminance(m.eval(wo, d, UV)) as f64 * d.z.abs() as f64;
    // Reflection on one grid, transmission (below) on one centred on the refracted side.
    let refl: f64 = grid
        .cell_masses(&|d: Vec3| if d.z * wo.z > 0.0 { f(d) } else { 0.0 })
        .iter()
        .sum();
    let trans: f64 = g2
        .cell_masses(&|d: Vec3| if d.z * wo.z < 0.0 { f(d) } else { 0.0 })
        .iter()
        .sum();
    refl + trans
}

/// Mean and standard error of Y(weight) over the non-delta samples (others count 0).
fn albedo_mc(m: &Material, wo: Vec3, seed: u64, n: usize) -> (f64, f64) {
    let e = mean_se(draw(m, wo, seed, n).map(|x| {
        x.filter(|x| !x.delta)
            .map_or(0.0, |x| luminance(x.weight) as f64)
    }));
    (e.mean, e.se)
}

#[test]
fn directional_albedo_is_at_most_one_and_matches_monte_carlo() {
    use MicrofacetKind::*;
    const QUAD_TOL: f64 = 3e-3;
    let white = |kind| {
        Material::RoughConductor(RoughConductor {
            rough: Some(rough(kind, 0.5, 0.5)),
            eta: Rgb::ZERO,
            k: Rgb::ONE,
            specular: None,
        })
    };
    let cases: Vec<(String, Material)> = vec![
        (
            "furnace roughconductor beckmann α=0.5 (F=1)".into(),
            white(Beckmann),
        ),
        ("furnace roughconductor ggx α=0.5 (F=1)".into(), white(Ggx)),
        (
            "roughdielectric ggx α=0.3 from outside".into(),
            dielectric(Ggx, 0.3, 1.5),
        ),
        (
            "roughplastic white α=0.3".into(),
            roughplastic(Ggx, 0.3, 1.0),
        ),
        ("plastic white (diffuse part)".into(), smoothplastic(1.0)),
        (
            "furnace blend 0.4 of ggx and beckmann (F=1)".into(),
            blend(0.4, white(Ggx), white(Beckmann)),
        ),
    ];
    let mut seed = 90;
    for (name, m) in &cases {
        for t in [0.0f32, 45.0, 75.0] {
            seed += 1;
            let wo = wo_at(t);
            let q = albedo_quadrature(m, wo, 300);
            let (mc, se) = albedo_mc(m, wo, seed, 200_000);
            eprintln!("albedo {name} θo={t}°: quadrature {q:.4}, MC {mc:.4} ± {se:.4}");
            assert!(q <= 1.0 + 1e-3, "{name} θo={t}: albedo {q} > 1");
            assert!(
                (q - mc).abs() <= 4.0 * se + QUAD_TOL,
                "{name} θo={t}: quadrature {q} vs MC {mc} ± {se}"
            );
        }
    }
}

#[test]
fn roughplastic_tables_are_physical() {
    let m = RoughPlastic::new(MicrofacetKind::Beckmann, 0.1, k(0.5), None, 1.5, false);
    // Normal-incidence transmittance of a nearly smooth η = 1.5 interface ≈ 1 − 0.04.
    assert!(
        (m.transmittance(1.0) - 0.96).abs() < 5e-3,
        "{}",
        m.transmittance(1.0)
    );
    assert!(m.transmittance(0.05) < m.transmittance(0.5));
    // Internal reflectance of η = 1.5 from inside ≈ 0.6 (total internal reflection).
    let ri = m.internal_reflectance();
    assert!((0.5..0.7).contains(&ri), "R_i = {ri}");
}
