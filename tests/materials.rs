//! Statistical tests of the BSDFs: χ² fits of every non-delta sampler against its own `pdf`,
//! power checks that deliberately broken densities are rejected, sample/pdf/eval consistency,
//! smooth-dielectric lobe frequencies and Snell's law, and directional albedo (quadrature vs.
//! Monte Carlo from the sampler, and ≤ 1).
//!
//! Run with `--nocapture` to see the p-values and albedo tables.

mod common;

use common::chi2::{Chi2Result, SphericalGrid, chi2_directions};
use common::stats::{mean_se, sidak_alpha};
use glam::{Vec2, Vec3};
use luz::geometry::{Rgb, luminance};
use luz::materials::fresnel::fr_dielectric;
use luz::materials::*;

const N: usize = 1_000_000;
/// χ² tests a correct sampler must pass: diffuse 2, conductor 9 + 1 anisotropic, plastic 4.
const N_PASS_TESTS: usize = 16;
const UV: &ShadingPoint = &ShadingPoint::at(Vec2::new(0.25, 0.75));

fn alpha() -> f64 {
    sidak_alpha(0.01, N_PASS_TESTS)
}

/// Incident direction at polar angle θ (degrees), slightly off the x axis in azimuth.
fn wo_at(theta_deg: f32) -> Vec3 {
    common::bsdf::wo_at(theta_deg, 0.3)
}

fn draw(m: &Material, wo: Vec3, seed: u64, n: usize) -> impl Iterator<Item = Option<BsdfSample>> {
    common::bsdf::draw(m, wo, UV, seed, n)
}

fn mirror(wo: Vec3) -> Vec3 {
    Vec3::new(-wo.x, -wo.y, wo.z)
}

fn conductor_gold(alpha: f32) -> Material {
    Material::Conductor(Conductor::new(
        TrowbridgeReitz::isotropic(alpha),
        ConductorFresnel::metal(Metal::Gold),
    ))
}

fn plastic(alpha: f32, rho: Rgb) -> Material {
    Material::Plastic(Plastic::new(Texture::Constant(rho), alpha, 1.5, false))
}

fn diffuse(two_sided: bool) -> Material {
    Material::Diffuse(Diffuse {
        reflectance: Texture::Constant(Rgb::new(0.8, 0.5, 0.2)),
        two_sided,
    })
}

/// The grid for a lobe: a cone about the mirror direction for narrow lobes (kept above the
/// horizon so no cell straddles the pdf's discontinuity there), else the upper hemisphere.
fn grid_for(wo: Vec3, alpha: f32) -> SphericalGrid {
    if alpha < 0.1 {
        let r = mirror(wo);
        let elevation = r.z.clamp(-1.0, 1.0).asin() as f64;
        let half = (0.9 * elevation).min(0.5);
        SphericalGrid::cone_omc(r, 1.0 - half.cos(), 40, 48)
    } else {
        SphericalGrid::hemisphere(Vec3::Z, 48, 64)
    }
}

fn chi2_material(m: &Material, wo: Vec3, grid: &SphericalGrid, seed: u64) -> Chi2Result {
    chi2_directions(grid, draw(m, wo, seed, N).map(|s| s.map(|s| s.wi)), |d| {
        m.pdf(wo, d, UV) as f64
    })
}

// ---------------------------------------------------------------- χ²: correct samplers pass

#[test]
fn diffuse_passes_chi2() {
    let m = diffuse(false);
    let wo = wo_at(30.0);
    let r = chi2_material(&m, wo, &SphericalGrid::hemisphere(Vec3::Z, 16, 32), 1);
    r.assert_passes("diffuse θo=30°", alpha());
    // Two-sided from below: the lobe is mirrored to −z.
    let m = diffuse(true);
    let wo = -wo_at(50.0);
    let r = chi2_material(&m, wo, &SphericalGrid::sphere(Vec3::Z, 32, 32), 2);
    r.assert_passes("diffuse two-sided θo=130°", alpha());
}

#[test]
fn conductor_passes_chi2() {
    for (k, &a) in [0.05f32, 0.3, 0.8].iter().enumerate() {
        for (j, &t) in [0.0f32, 45.0, 80.0].iter().enumerate() {
            let m = conductor_gold(a);
            let wo = wo_at(t);
            let r = chi2_material(&m, wo, &grid_for(wo, a), 10 + (3 * k + j) as u64);
            r.assert_passes(&format!("conductor α={a} θo={t}°"), alpha());
        }
    }
}

#[test]
fn anisotropic_conductor_passes_chi2() {
    let m = Material::Conductor(Conductor::new(
        TrowbridgeReitz::new(0.1, 0.5),
        ConductorFresnel::Schlick(Rgb::new(0.9, 0.6, 0.3)),
    ));
    let wo = wo_at(45.0);
    let r = chi2_material(&m, wo, &grid_for(wo, 0.5), 20);
    r.assert_passes("conductor αx=0.1 αy=0.5 θo=45°", alpha());
}

#[test]
fn plastic_passes_chi2() {
    for (k, &a) in [0.1f32, 0.5].iter().enumerate() {
        for (j, &t) in [0.0f32, 60.0].iter().enumerate() {
            let m = plastic(a, Rgb::new(0.6, 0.3, 0.1));
            let wo = wo_at(t);
            let r = chi2_material(&m, wo, &grid_for(wo, a), 30 + (2 * k + j) as u64);
            r.assert_passes(&format!("plastic α={a} θo={t}°"), alpha());
        }
    }
}

// ---------------------------------------------------------------- power checks: mutants fail

#[test]
fn ggx_pdf_five_percent_off_is_rejected() {
    let m = conductor_gold(0.3);
    let wo = wo_at(45.0);
    let grid = grid_for(wo, 0.3);
    let r = chi2_directions(&grid, draw(&m, wo, 40, N).map(|s| s.map(|s| s.wi)), |d| {
        1.05 * m.pdf(wo, d, UV) as f64
    });
    r.assert_fails("mutant: GGX pdf × 1.05", alpha());
}

#[test]
fn ggx_pdf_with_roughness_five_percent_off_is_rejected() {
    // A shape error rather than a scale error: the pdf of α = 0.315 against samples at 0.3.
    let m = conductor_gold(0.3);
    let wrong = conductor_gold(0.315);
    let wo = wo_at(45.0);
    let grid = grid_for(wo, 0.3);
    let r = chi2_directions(&grid, draw(&m, wo, 43, N).map(|s| s.map(|s| s.wi)), |d| {
        wrong.pdf(wo, d, UV) as f64
    });
    r.assert_fails("mutant: GGX pdf with α × 1.05", alpha());
}

#[test]
fn ggx_pdf_without_reflection_jacobian_is_rejected() {
    let tr = TrowbridgeReitz::isotropic(0.3);
    let m = conductor_gold(0.3);
    let wo = wo_at(45.0);
    let grid = grid_for(wo, 0.3);
    let r = chi2_directions(&grid, draw(&m, wo, 41, N).map(|s| s.map(|s| s.wi)), |d| {
        if d.z <= 0.0 {
            return 0.0;
        }
        // D_wo(wm) alone: the density of the normal, not of the reflected direction.
        tr.d_vis(wo, (wo + d).normalize()) as f64
    });
    r.assert_fails("mutant: GGX pdf without 1/(4|wo·wm|)", alpha());
}

#[test]
fn plastic_mixture_with_wrong_lobe_probability_is_rejected() {
    let rho = Rgb::new(0.6, 0.3, 0.1);
    let Material::Plastic(p) = plastic(0.5, rho) else {
        unreachable!()
    };
    let m = Material::Plastic(p.clone());
    let wo = wo_at(60.0);
    let grid = grid_for(wo, 0.5);
    // A plausible bug: the plain Fresnel F(θo) as the coating's probability.
    let f = fr_dielectric(wo.z, 1.5);
    let r = chi2_directions(&grid, draw(&m, wo, 42, N).map(|s| s.map(|s| s.wi)), |d| {
        let (p_right, spec, diff) = p.lobe_pdfs(wo, d, UV);
        assert!(
            (p_right - f).abs() > 0.02,
            "the mutant must differ from the sampler"
        );
        (f * spec + (1.0 - f) * diff) as f64
    });
    r.assert_fails("mutant: plastic mixture with p = F(θo)", alpha());
}

// ---------------------------------------------------------------- consistency

fn rel_close(a: f32, b: f32, tol: f32) -> bool {
    (a - b).abs() <= tol * a.abs().max(b.abs())
}

#[test]
fn sampled_pdf_and_weight_match_pdf_and_eval() {
    let mut cases: Vec<(String, Material, Vec3)> = Vec::new();
    for &t in &[0.0f32, 45.0, 80.0] {
        for &a in &[0.05f32, 0.3, 0.8] {
            cases.push((
                format!("conductor α={a} θ={t}"),
                conductor_gold(a),
                wo_at(t),
            ));
            cases.push((
                format!("plastic α={a} θ={t}"),
                plastic(a, Rgb::new(0.6, 0.3, 0.1)),
                wo_at(t),
            ));
        }
        cases.push((format!("diffuse θ={t}"), diffuse(false), wo_at(t)));
        cases.push((format!("diffuse 2-sided θ={t}"), diffuse(true), -wo_at(t)));
        cases.push((
            format!("conductor anisotropic θ={t}"),
            Material::Conductor(Conductor::new(
                TrowbridgeReitz::new(0.1, 0.5),
                ConductorFresnel::Schlick(Rgb::new(0.9, 0.6, 0.3)),
            )),
            wo_at(t),
        ));
    }
    for (name, m, wo) in &cases {
        let mut n_ok = 0;
        for (i, s) in draw(m, *wo, 50, 100_000).enumerate() {
            let Some(s) = s else { continue };
            n_ok += 1;
            assert!(!s.delta && !m.is_delta(), "{name}");
            assert!(
                (s.wi.length() - 1.0).abs() < 1e-4,
                "{name}: |wi| = {}",
                s.wi.length()
            );
            let pdf = m.pdf(*wo, s.wi, UV);
            assert!(
                rel_close(pdf, s.pdf, 1e-4),
                "{name} #{i}: pdf {pdf} vs sampled {}",
                s.pdf
            );
            let f = m.eval(*wo, s.wi, UV);
            let w = f * s.wi.z.abs() / s.pdf;
            for c in 0..3 {
                assert!(
                    rel_close(w[c], s.weight[c], 1e-4) && rel_close(f[c], s.f[c], 1e-4),
                    "{name} #{i}: weight {w} vs {}",
                    s.weight
                );
            }
        }
        assert!(n_ok > 50_000, "{name}: only {n_ok} valid samples");
    }
}

#[test]
fn smooth_conductor_is_a_mirror() {
    let m = conductor_gold(1e-4);
    assert!(m.is_delta());
    let wo = wo_at(40.0);
    let s = m.sample(wo, UV, 0.5, Vec2::new(0.3, 0.7)).unwrap();
    assert!(s.delta && s.pdf == 1.0);
    assert!((s.wi - mirror(wo)).length() < 1e-6);
    assert_eq!(m.eval(wo, s.wi, UV), Rgb::ZERO);
    assert_eq!(m.pdf(wo, s.wi, UV), 0.0);
    let f0 =
        luz::materials::fresnel::fr_complex_rgb(wo.z, Metal::Gold.eta_k().0, Metal::Gold.eta_k().1);
    assert!(
        (s.weight - f0).abs().max_element() < 1e-5,
        "{} vs {f0}",
        s.weight
    );
}

// ---------------------------------------------------------------- smooth dielectric

#[test]
fn dielectric_lobe_frequencies_match_fresnel_and_refraction_obeys_snell() {
    let eta = 1.5f32;
    let m = Material::Dielectric(Dielectric::new(eta));
    assert!(m.is_delta());
    let crit = (1.0 / eta).asin().to_degrees();
    let n = 200_000;
    let mut seed = 60;
    // Outside (wo.z > 0) and inside (wo.z < 0, θ measured from −z).
    for &(t, inside) in &[
        (0.0f32, false),
        (30.0, false),
        (60.0, false),
        (85.0, false),
        (0.0, true),
        (25.0, true),
        (crit - 1.0, true),
        (crit + 1.0, true),
        (70.0, true),
    ] {
        seed += 1;
        let wo = if inside { -wo_at(t) } else { wo_at(t) };
        let r = fr_dielectric(wo.z, eta);
        let (eta_o, eta_i) = if inside { (eta, 1.0) } else { (1.0, eta) };
        let mut n_refl = 0usize;
        let mut sum_w = 0.0f64;
        for s in draw(&m, wo, seed, n) {
            let s = s.expect("a smooth dielectric always scatters");
            assert!(s.delta);
            assert_eq!(m.eval(wo, s.wi, UV), Rgb::ZERO);
            assert_eq!(m.pdf(wo, s.wi, UV), 0.0);
            sum_w += s.weight.x as f64;
            if s.wi.z * wo.z > 0.0 {
                n_refl += 1;
                assert!((s.wi - mirror(wo)).length() < 1e-6);
                assert!((s.pdf - r).abs() < 1e-6 && (s.weight.x - 1.0).abs() < 1e-5);
            } else {
                // Snell: η_o sin θo = η_i sin θi, in the plane of incidence, opposite azimuth.
                let sin_o = wo.truncate().length();
                let sin_i = s.wi.truncate().length();
                assert!(
                    (eta_o * sin_o - eta_i * sin_i).abs() < 1e-5,
                    "θ={t} inside={inside}: {} vs {}",
                    eta_o * sin_o,
                    eta_i * sin_i
                );
                assert!(wo.truncate().dot(s.wi.truncate()) <= 1e-6);
                assert!(wo.truncate().perp_dot(s.wi.truncate()).abs() < 1e-6);
                assert!((s.wi.length() - 1.0).abs() < 1e-5);
                // Radiance scaling 1/η_rel², η_rel = η(wi side)/η(wo side).
                let er = eta_i / eta_o;
                assert!((s.weight.x - 1.0 / (er * er)).abs() < 1e-4 * s.weight.x);
                assert!((s.pdf - (1.0 - r)).abs() < 1e-6);
            }
        }
        let tir = inside && t > crit;
        if tir {
            assert_eq!(r, 1.0);
            assert_eq!(
                n_refl, n,
                "θ={t}: total internal reflection must always reflect"
            );
            eprintln!(
                "dielectric θ={t:.1}° inside: total internal reflection, {n_refl}/{n} reflected"
            );
        } else {
            assert!(r < 1.0);
            let (mean, sd) = (
                n as f64 * r as f64,
                (n as f64 * (r * (1.0 - r)) as f64).sqrt(),
            );
            let z = (n_refl as f64 - mean) / sd;
            eprintln!(
                "dielectric θ={t:.1}° {}: R = {r:.4}, reflected {:.4}, z = {z:+.2}",
                if inside { "inside" } else { "outside" },
                n_refl as f64 / n as f64
            );
            assert!(z.abs() < 4.0, "θ={t} inside={inside}: z = {z}");
        }
        // Expected throughput R + T/η_rel².
        let er = eta_i / eta_o;
        let expect = r as f64 + (1.0 - r as f64) / (er * er) as f64;
        assert!(
            (sum_w / n as f64 - expect).abs() < 0.01,
            "θ={t}: mean weight {} vs {expect}",
            sum_w / n as f64
        );
    }
}

// ---------------------------------------------------------------- directional albedo

/// ∫ Y(f) |cos θi| dωi by Gauss–Legendre cells on a sphere grid centred on `center` (polar
/// cells fine near the centre, where the lobes peak).
fn albedo_quadrature(m: &Material, wo: Vec3, center: Vec3, n_theta: usize) -> f64 {
    let grid = SphericalGrid::sphere(center, n_theta, 96);
    grid.cell_masses(&|d: Vec3| luminance(m.eval(wo, d, UV)) as f64 * d.z.abs() as f64)
        .iter()
        .sum()
}

/// Mean and standard error of Y(weight) over the sampler's own samples (failures count 0).
fn albedo_mc(m: &Material, wo: Vec3, seed: u64, n: usize) -> (f64, f64) {
    let e = mean_se(draw(m, wo, seed, n).map(|x| x.map_or(0.0, |x| luminance(x.weight) as f64)));
    (e.mean, e.se)
}

#[test]
fn directional_albedo_is_at_most_one_and_matches_monte_carlo() {
    /// Quadrature error allowed when comparing with MC, and above 1.
    const QUAD_TOL: f64 = 2e-3;
    const ABOVE_ONE_TOL: f64 = 5e-4;
    let mut cases: Vec<(String, Material, f32)> = Vec::new();
    cases.push(("diffuse".into(), diffuse(false), 0.0));
    for &a in &[0.05f32, 0.3, 0.8] {
        cases.push((format!("conductor gold α={a}"), conductor_gold(a), a));
    }
    cases.push((
        "conductor F=1 α=1 (furnace)".into(),
        Material::Conductor(Conductor::new(
            TrowbridgeReitz::isotropic(1.0),
            ConductorFresnel::Schlick(Rgb::ONE),
        )),
        1.0,
    ));
    for &a in &[0.1f32, 0.5] {
        cases.push((format!("plastic white α={a}"), plastic(a, Rgb::ONE), a));
    }
    let mut seed = 70;
    for (name, m, a) in &cases {
        for &t in &[0.0f32, 45.0, 80.0, 88.0] {
            seed += 1;
            let wo = wo_at(t);
            let center = if *a > 0.0 { mirror(wo) } else { Vec3::Z };
            let n_theta = if *a < 0.1 { 2000 } else { 300 };
            let (mc, se) = albedo_mc(m, wo, seed, 200_000);
            if *a > 0.0 && *a < 0.2 && t > 85.0 {
                // A lobe this narrow, 2° above the horizon, is too thin in elevation for the
                // polar quadrature to resolve its cut-off there: check the MC estimate only.
                eprintln!("albedo {name} θo={t}°: MC {mc:.4} ± {se:.4}");
                assert!(
                    mc <= 1.0 + 4.0 * se,
                    "{name} θo={t}: albedo {mc} ± {se} > 1"
                );
                continue;
            }
            let q = albedo_quadrature(m, wo, center, n_theta);
            eprintln!("albedo {name} θo={t}°: quadrature {q:.4}, MC {mc:.4} ± {se:.4}");
            assert!(q <= 1.0 + ABOVE_ONE_TOL, "{name} θo={t}: albedo {q} > 1");
            assert!(
                (q - mc).abs() <= 4.0 * se + QUAD_TOL,
                "{name} θo={t}: quadrature {q} vs MC {mc} ± {se}"
            );
        }
    }
}
