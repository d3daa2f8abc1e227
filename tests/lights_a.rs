//! Sphere, spot, directional and line lights: χ² fits of their samplers against the densities
//! they report, mutation (power) checks that the fits catch broken variants, sample/pdf
//! consistency, power against Monte Carlo, and irradiance against closed forms — all through the
//! light API alone (no scene, no occlusion).

mod common;

use common::chi2::{Chi2Result, SphericalGrid, chi2_1d, chi2_directions, sidak_alpha};
use glam::{DVec3, Vec2, Vec3};
use luz::geometry::Frame;
use luz::lights::*;
use luz::sampling::SampleStream;
use luz::sampling::warp::{uniform_cone_stable, uniform_sphere};
use std::f64::consts::PI;

const N: usize = 1_000_000;
/// χ² tests a correct sampler must pass (Šidák over all of them in this file):
/// sphere solid_angle ×4, sphere area ×3, inside ×2, line ×3.
const N_PASS_TESTS: usize = 12;

fn alpha() -> f64 {
    sidak_alpha(0.01, N_PASS_TESTS)
}

fn u2(seed: u64, i: usize) -> Vec2 {
    SampleStream::new(seed, 0, 0, i as u32).next_2d()
}

fn ctx(p: Vec3, n: Vec3) -> LightSampleContext {
    LightSampleContext { p, n }
}

fn tilted() -> Vec3 {
    Vec3::new(0.3, -0.5, 0.8).normalize()
}

/// The test's own first ray–sphere intersection (t > 0), in f64 relative to the centre.
fn ray_sphere(p: Vec3, w: Vec3, c: Vec3, r: f32) -> Option<EmitterHit> {
    let (r, oc, w) = (
        r as f64,
        p.as_dvec3() - c.as_dvec3(),
        w.as_dvec3().normalize(),
    );
    let b = oc.dot(w);
    let disc = r * r - (oc - b * w).length_squared();
    if disc < 0.0 {
        return None;
    }
    let sq = disc.sqrt();
    let t = if -b - sq > 0.0 { -b - sq } else { -b + sq };
    if t <= 0.0 {
        return None;
    }
    let n = (oc + t * w).normalize();
    Some(EmitterHit {
        p: (c.as_dvec3() + r * n).as_vec3(),
        n: n.as_vec3(),
        prim: 0,
    })
}

fn omc_f64(sin2: f64) -> f64 {
    sin2 / (1.0 + (1.0 - sin2).sqrt())
}

fn rel(a: f64, b: f64) -> f64 {
    ((a - b) / b).abs()
}

/// A sphere light of radius `r` at distance `d` from `p` along `axis`.
fn sphere_at(p: Vec3, axis: Vec3, d: f32, r: f32, s: SphereSampling) -> SphereLight {
    SphereLight::new(p + axis * d, r, Vec3::splat(2.0), s)
}

/// Checks every sample's pdf against `pdf_li` at its own point, and finite weights.
fn check_consistency(light: &SphereLight, c: &LightSampleContext, s: &LightSample) {
    let hit = EmitterHit {
        p: s.p_light,
        n: s.n_light,
        prim: 0,
    };
    let p = light.pdf_li(c, s.wi, Some(&hit));
    assert!(
        rel(p as f64, s.pdf as f64) < 1e-4,
        "pdf_li {p} vs sample pdf {} ({s:?})",
        s.pdf
    );
    assert!((s.radiance / s.pdf).is_finite() && s.pdf > 0.0);
    assert!(!s.delta);
    // Geometry: the point is on the sphere, and along wi at dist (to f32 direction rounding).
    let (pc, r) = (light.center.as_dvec3(), light.radius as f64);
    let pl = s.p_light.as_dvec3();
    let ulp_c = pc.abs().max_element() * f32::EPSILON as f64;
    assert!(
        ((pl - pc).length() - r).abs() <= 1e-5 * r + 2.0 * ulp_c,
        "{s:?}"
    );
    let q = c.p.as_dvec3() + s.dist as f64 * s.wi.as_dvec3();
    let tol = 1e-6 * s.dist as f64 + 1e-4 * r + 2.0 * ulp_c;
    assert!(
        (q - pl).length() <= tol,
        "p + dist·wi off the sampled point by {}",
        (q - pl).length()
    );
    if light.sampling == SphereSampling::SolidAngle && !light.is_inside(c.p) {
        // Visible cap only, and the hit-free pdf path agrees (unless f32 rounding of a
        // rim direction makes the ray miss).
        assert!(s.n_light.dot(-s.wi) >= -1e-3, "{s:?}");
        let p_none = light.pdf_li(c, s.wi, None);
        assert!(p_none == 0.0 || rel(p_none as f64, s.pdf as f64) < 1e-6);
    }
}

// ------------------------------------------------------------------- sphere light: solid angle

/// χ² of the solid-angle sampler at d = k·r; the grid covers just the cone (1 − cos θ ≤ 1 − cos θmax).
fn sphere_solid_angle_chi2(k: f32, axis: Vec3, seed: u64, pdf_scale: f64) -> Chi2Result {
    let (p, r) = (Vec3::new(0.25, -0.5, 0.125), 0.5f32);
    let light = sphere_at(p, axis, k * r, r, SphereSampling::SolidAngle);
    let c = ctx(p, Vec3::ZERO);
    let omc = omc_f64(1.0 / (k as f64 * k as f64));
    let grid = SphericalGrid::cone_omc(axis, omc, 16, 16);
    let samples: Vec<Option<Vec3>> = (0..N)
        .map(|i| {
            let s = light.sample_li(&c, u2(seed, i))?;
            check_consistency(&light, &c, &s);
            assert_eq!(s.radiance, light.radiance);
            Some(s.wi)
        })
        .collect();
    chi2_directions(&grid, samples, |d| {
        match ray_sphere(p, d, light.center, r) {
            Some(h) => pdf_scale * light.pdf_li(&c, d, Some(&h)) as f64,
            None => 0.0,
        }
    })
}

#[test]
fn sphere_solid_angle_passes_at_1_5_3_100_and_1e4_r() {
    for (k, axis, seed) in [
        (1.5, tilted(), 11),
        (3.0, tilted(), 12),
        (100.0, Vec3::Z, 13),
        (1e4, Vec3::Z, 14),
    ] {
        let r = sphere_solid_angle_chi2(k, axis, seed, 1.0);
        r.assert_passes(&format!("sphere solid_angle d = {k} r"), alpha());
    }
}

#[test]
fn mutation_solid_angle_pdf_off_by_5_percent_fails() {
    sphere_solid_angle_chi2(3.0, tilted(), 12, 1.05)
        .assert_fails("MUTANT sphere solid_angle pdf × 1.05 (d = 3 r)", alpha());
}

#[test]
fn mutation_naive_one_minus_cos_in_f32_fails_at_1e4_r() {
    // 1 − √(1 − sin²θmax) in f32 with sin²θmax = 1e-8: 1 − 1e-8 rounds to 1, so the naive cone
    // is empty (1 − cos θmax = 0, pdf = ∞) and every sample sits on the axis.
    let (k, r) = (1e4f32, 0.5f32);
    let p = Vec3::new(0.25, -0.5, 0.125);
    let light = sphere_at(p, Vec3::Z, k * r, r, SphereSampling::SolidAngle);
    let c = ctx(p, Vec3::ZERO);
    let sin2 = 1.0f32 / (k * k);
    let naive = 1.0 - (1.0 - sin2).sqrt();
    eprintln!(
        "naive 1 − cos θmax at d = 1e4 r: {naive:e} (true {:e})",
        omc_f64(1e-8)
    );
    let frame = Frame::from_normal(Vec3::Z);
    let samples = (0..N).map(|i| Some(frame.to_world(uniform_cone_stable(u2(14, i), naive).dir)));
    let grid = SphericalGrid::cone_omc(Vec3::Z, omc_f64(1e-8), 16, 16);
    chi2_directions(&grid, samples, |d| {
        match ray_sphere(p, d, light.center, r) {
            Some(h) => light.pdf_li(&c, d, Some(&h)) as f64,
            None => 0.0,
        }
    })
    .assert_fails("MUTANT naive f32 1 − cos θmax (d = 1e4 r)", alpha());
}

#[test]
fn solid_angle_pdf_integrates_to_one() {
    for k in [1.5f64, 3.0, 100.0] {
        let (p, r) = (Vec3::new(0.25, -0.5, 0.125), 0.5f32);
        let light = sphere_at(
            p,
            tilted(),
            (k * r as f64) as f32,
            r,
            SphereSampling::SolidAngle,
        );
        let c = ctx(p, Vec3::ZERO);
        let omc = omc_f64(1.0 / (k * k));
        let pdf_hit = |d: Vec3| match ray_sphere(p, d, light.center, r) {
            Some(h) => light.pdf_li(&c, d, Some(&h)) as f64,
            None => 0.0,
        };
        let pdf_none = |d: Vec3| light.pdf_li(&c, d, None) as f64;
        for pdf in [&pdf_hit as &dyn Fn(Vec3) -> f64, &pdf_none] {
            // Split at the cone's rim so the quadrature never straddles the discontinuity.
            let inner = SphericalGrid::cone_omc(tilted(), omc * (1.0 - 1e-6), 8, 8);
            let outer = SphericalGrid::band(tilted(), omc * (1.0 + 1e-6), 2.0, 64, 16);
            let m_in: f64 = inner.cell_masses(&|d| pdf(d)).iter().sum();
            let m_out: f64 = outer.cell_masses(&|d| pdf(d)).iter().sum();
            assert!(
                rel(m_in + m_out, 1.0) < 1e-4,
                "k {k}: ∫pdf = {m_in} + {m_out}"
            );
            assert!(m_out < 1e-6, "k {k}: density outside the cone {m_out}");
        }
    }
}

// ------------------------------------------------------------------- sphere light: area

#[test]
fn sphere_area_points_are_uniform_and_pdf_is_d2_over_a_cos() {
    for (k, seed) in [(1.5f32, 21u64), (3.0, 22), (100.0, 23)] {
        let (p, r) = (Vec3::new(0.25, -0.5, 0.125), 0.5f32);
        let light = sphere_at(p, tilted(), k * r, r, SphereSampling::Area);
        let c = ctx(p, Vec3::ZERO);
        let area = 4.0 * PI * (r as f64).powi(2);
        let pts: Vec<Option<Vec3>> = (0..N)
            .map(|i| {
                let s = light.sample_li(&c, u2(seed, i))?;
                check_consistency(&light, &c, &s);
                // The point rebuilt in f64 from the centre (the f32 p_light alone makes
                // |cos θ_o| inexact at grazing angles).
                let v = (light.center.as_dvec3() - p.as_dvec3())
                    + r as f64 * s.n_light.as_dvec3().normalize();
                let cos_o = s.n_light.as_dvec3().dot(-v.normalize());
                let want = v.length_squared() / (area * cos_o.abs());
                assert!(rel(s.pdf as f64, want) < 1e-4, "{} vs {want}", s.pdf);
                // Back-facing (emitting side away from p): zero radiance, density kept.
                assert_eq!(s.radiance == Vec3::ZERO, cos_o <= 0.0, "{s:?}");
                Some((s.p_light - light.center) / r)
            })
            .collect();
        let grid = SphericalGrid::sphere(Vec3::new(-0.6, 0.0, 0.8), 16, 32);
        chi2_directions(&grid, pts, |_| 0.25 / PI)
            .assert_passes(&format!("sphere area points, d = {k} r"), alpha());
    }
}

#[test]
fn sphere_from_inside_falls_back_to_area_for_both_strategies() {
    for (strategy, seed) in [
        (SphereSampling::SolidAngle, 31u64),
        (SphereSampling::Area, 32),
    ] {
        let (center, r) = (Vec3::new(1.0, 2.0, -1.0), 0.8f32);
        let light = SphereLight::new(center, r, Vec3::ONE, strategy);
        let p = center + Vec3::new(0.3, -0.2, 0.35);
        let c = ctx(p, Vec3::ZERO);
        let dirs: Vec<Option<Vec3>> = (0..N)
            .map(|i| {
                let s = light.sample_li(&c, u2(seed, i))?;
                check_consistency(&light, &c, &s);
                assert_eq!(s.radiance, Vec3::ZERO, "emission is outward only");
                Some(s.wi)
            })
            .collect();
        let grid = SphericalGrid::sphere(tilted(), 16, 32);
        chi2_directions(&grid, dirs, |d| match ray_sphere(p, d, center, r) {
            Some(h) => light.pdf_li(&c, d, Some(&h)) as f64,
            None => 0.0,
        })
        .assert_passes(&format!("sphere inside ({})", strategy.name()), alpha());
    }
}

// ------------------------------------------------------------------- line light

fn line() -> (Vec3, Vec3) {
    (Vec3::new(-1.0, 0.5, 0.2), Vec3::new(1.0, 0.5, 0.2))
}

/// (shading point, case name): foot of the perpendicular inside and outside the segment.
fn line_points() -> [(Vec3, &'static str); 2] {
    [
        (Vec3::new(0.3, 0.0, 0.2), "foot inside, h = 0.5"),
        (Vec3::new(1.8, -0.1, 0.5), "foot outside"),
    ]
}

fn line_t_samples(l: &LineLight, p: Vec3, seed: u64) -> Vec<f64> {
    (0..N)
        .map(|i| {
            let (t, pdf) = l.sample_t(p, u2(seed, i).x).unwrap();
            assert!(rel(pdf, l.pdf_t(p, t)) < 1e-9);
            t
        })
        .collect()
}

#[test]
fn line_parameter_chi2_both_strategies() {
    let (a, b) = line();
    let uni = LineLight::new(a, b, Vec3::ONE, LineSampling::Uniform);
    let ang = LineLight::new(a, b, Vec3::ONE, LineSampling::Angle);
    let p = line_points()[0].0;
    let ts = line_t_samples(&uni, p, 41);
    chi2_1d(&ts, |t| uni.pdf_t(p, t), 0.0, 1.0, 64).assert_passes("line uniform", alpha());
    for (k, (p, name)) in line_points().into_iter().enumerate() {
        let ts = line_t_samples(&ang, p, 42 + k as u64);
        chi2_1d(&ts, |t| ang.pdf_t(p, t), 0.0, 1.0, 64)
            .assert_passes(&format!("line angle, {name}"), alpha());
    }
}

#[test]
fn mutation_line_angle_pdf_without_jacobian_fails() {
    // The angle sampler's density with the h/r² factor dropped: p_len = 1/(θ₁ − θ₀).
    let (a, b) = line();
    let ang = LineLight::new(a, b, Vec3::ONE, LineSampling::Angle);
    let p = line_points()[0].0;
    let (len, foot, h) = (2.0f64, 1.3f64, 0.5f64);
    let (t0, t1) = ((-foot).atan2(h), (len - foot).atan2(h));
    let ts = line_t_samples(&ang, p, 42);
    chi2_1d(&ts, |_| len / (t1 - t0), 0.0, 1.0, 64)
        .assert_fails("MUTANT line angle pdf without h/r²", alpha());
}

// ------------------------------------------------------------------- power

/// Mean and standard error of the mean of `n` draws.
fn mc(n: usize, mut f: impl FnMut(usize) -> f64) -> (f64, f64) {
    let (mut s, mut s2) = (0.0, 0.0);
    for i in 0..n {
        let x = f(i);
        s += x;
        s2 += x * x;
    }
    let m = s / n as f64;
    (m, ((s2 / n as f64 - m * m).max(0.0) / n as f64).sqrt())
}

fn assert_mc(name: &str, (m, se): (f64, f64), want: f64, rel_tol: f64) {
    eprintln!(
        "{name}: MC {m:.6e} ± {se:.1e}, closed form {want:.6e}, rel {:.2e}",
        rel(m, want)
    );
    assert!(
        (m - want).abs() <= 4.0 * se + 1e-6 * want.abs(),
        "{name}: beyond 4σ"
    );
    assert!(rel(m, want) < rel_tol, "{name}: beyond {rel_tol}");
}

/// Φ as the flux through a sphere of radius `big` around `o`, from the light's own samples:
/// ∮ E dA with E at inward-facing points (every emitted ray crosses the sphere once).
fn flux_through_sphere(light: &Light, o: Vec3, big: f32, seed: u64, n: usize) -> (f64, f64) {
    let area = 4.0 * PI * (big as f64).powi(2);
    mc(n, |i| {
        let u = u2(seed, i);
        let w = uniform_sphere(u);
        let c = ctx(o + big * w, -w);
        let v = SampleStream::new(seed ^ 0xabc, 1, 0, i as u32).next_2d();
        match light.sample_li(&c, v) {
            Some(s) => {
                let cos = s.wi.dot(c.n).max(0.0) as f64;
                let e = luz::geometry::luminance(s.radiance) as f64 * cos / s.pdf as f64;
                // Sphere lights: only points facing p are visible (the far side is blocked).
                if !s.delta && s.n_light.dot(-s.wi) <= 0.0 {
                    0.0
                } else {
                    e * area
                }
            }
            None => 0.0,
        }
    })
}

#[test]
fn power_matches_monte_carlo() {
    let scene = SceneSphere {
        center: Vec3::ZERO,
        radius: 3.0,
    };
    let lum = |l: &Light| l.phi(&scene) as f64;

    // Sphere: ∫_A ∫_H L cos θ dω dA from the emission definition, and as flux from samples.
    let sph = SphereLight::new(
        Vec3::new(0.1, 0.2, 0.3),
        0.7,
        Vec3::new(1.0, 2.0, 3.0),
        SphereSampling::SolidAngle,
    );
    let light = Light::Sphere(sph.clone());
    let area = 4.0 * PI * 0.49;
    let def = mc(N, |i| {
        let n = uniform_sphere(u2(51, i));
        let w = uniform_sphere(SampleStream::new(52, 0, 0, i as u32).next_2d());
        let hit = EmitterHit {
            p: sph.center + sph.radius * n,
            n,
            prim: 0,
        };
        let l = luz::geometry::luminance(light.l(&hit, w)) as f64;
        l * n.dot(w).max(0.0) as f64 * area * 4.0 * PI
    });
    assert_mc("sphere Φ (definition)", def, lum(&light), 1e-2);
    let flux = flux_through_sphere(&light, sph.center, 5.0, 53, N);
    assert_mc(
        "sphere Φ (flux of solid_angle samples)",
        flux,
        lum(&light),
        1e-2,
    );

    // Spot: ∮ I(w) dω.
    for (end, start) in [(30.0f32, 25.0f32), (60.0, 10.0), (20.0, 20.0)] {
        let spot = SpotLight::new(
            Vec3::ONE,
            Vec3::new(0.2, -1.0, 0.1),
            Vec3::splat(3.0),
            end,
            start,
        );
        let want = lum(&Light::Spot(spot.clone()));
        let def = mc(N, |i| {
            let w = uniform_sphere(u2(54, i));
            luz::geometry::luminance(spot.i(w)) as f64 * 4.0 * PI
        });
        assert_mc(&format!("spot Φ ({end}°, start {start}°)"), def, want, 1e-2);
        let flux = flux_through_sphere(&Light::Spot(spot.clone()), Vec3::ONE, 2.0, 55, N);
        assert_mc(
            &format!("spot Φ flux ({end}°, start {start}°)"),
            flux,
            want,
            1e-2,
        );
    }

    // Line: flux of its samples (both strategies) through a sphere around it.
    let (a, b) = line();
    for s in [LineSampling::Uniform, LineSampling::Angle] {
        let l = Light::Line(LineLight::new(a, b, Vec3::splat(0.5), s));
        let flux = flux_through_sphere(&l, 0.5 * (a + b), 1.5, 56, N);
        assert_mc(&format!("line Φ flux ({})", s.name()), flux, lum(&l), 1e-2);
    }

    // Directional: flux through the scene sphere is E·πR².
    let dl = Light::Directional(DirectionalLight::new(
        Vec3::new(0.3, -1.0, 0.2),
        Vec3::splat(2.0),
    ));
    let flux = flux_through_sphere(&dl, scene.center, scene.radius, 57, N);
    assert_mc("directional Φ flux", flux, lum(&dl), 1e-2);

    // Point: 4πI, and its flux.
    let pl = Light::Point(PointLight::new(Vec3::ZERO, Vec3::splat(1.5)));
    let flux = flux_through_sphere(&pl, Vec3::ZERO, 1.0, 58, N);
    assert_mc("point Φ flux", flux, lum(&pl), 1e-2);
}

// ------------------------------------------------------------------- analytic irradiance

#[test]
fn point_light_irradiance_is_exact() {
    let l = Light::Point(PointLight::new(Vec3::new(1.0, 2.0, 3.0), Vec3::splat(4.0)));
    let c = ctx(Vec3::new(0.5, -1.0, 2.0), Vec3::new(0.0, 1.0, 0.0));
    let s = l.sample_li(&c, Vec2::new(0.3, 0.3)).unwrap();
    let e = s.radiance.x as f64 * s.wi.dot(c.n) as f64 / s.pdf as f64;
    let d = DVec3::new(0.5, 3.0, 1.0);
    let want = 4.0 * (3.0 / d.length()) / d.length_squared();
    assert!(rel(e, want) < 1e-6, "{e} vs {want}");
}

/// Irradiance estimate from `n` samples (front-facing only, as a shadow ray would allow).
fn irradiance(light: &Light, c: &LightSampleContext, seed: u64, n: usize) -> (f64, f64) {
    mc(n, |i| match light.sample_li(c, u2(seed, i)) {
        Some(s) if s.delta || s.n_light.dot(-s.wi) > 0.0 => {
            s.radiance.x as f64 * s.wi.dot(c.n).max(0.0) as f64 / s.pdf as f64
        }
        _ => 0.0,
    })
}

#[test]
fn sphere_irradiance_matches_pi_l_sin2_cos_down_to_r_over_d_1e_6() {
    const N_SA: usize = 100_000;
    const N_AREA: usize = 1_000_000;
    let r = 1e-3f32;
    let n = Vec3::new(0.0, 0.0, 1.0);
    let theta0 = 30f64.to_radians();
    let axis = Vec3::new(theta0.sin() as f32, 0.0, theta0.cos() as f32);
    let p = Vec3::new(0.5, -0.25, 1.0);
    for (k, ratio) in [1e-1f64, 1e-2, 1e-3, 1e-4, 1e-5, 1e-6]
        .into_iter()
        .enumerate()
    {
        let d = (r as f64 / ratio) as f32;
        let sin2 = (r as f64 / d as f64).powi(2);
        let want = PI * 1.0 * sin2 * axis.as_dvec3().dot(n.as_dvec3());
        let c = ctx(p, n);
        let mut est = Vec::new();
        for (s, nn) in [
            (SphereSampling::SolidAngle, N_SA),
            (SphereSampling::Area, N_AREA),
        ] {
            let l = Light::Sphere(SphereLight::new(p + axis * d, r, Vec3::ONE, s));
            let (m, se) = irradiance(&l, &c, 60 + k as u64, nn);
            let tol = 4.0 * se + 1e-5 * want;
            eprintln!(
                "sphere E r/d = {ratio:.0e} {:>11} N = {nn}: rel err {:.2e}, 4σ/E {:.2e}",
                s.name(),
                rel(m, want),
                4.0 * se / want
            );
            assert!(
                (m - want).abs() <= tol,
                "{} r/d {ratio}: {m} vs {want} ± {tol}",
                s.name()
            );
            if s == SphereSampling::SolidAngle {
                assert!(tol / want <= 1e-3 && rel(m, want) <= 1e-3);
            }
            est.push((m, se));
        }
        let ((a, sa), (b, sb)) = (est[0], est[1]);
        assert!(
            (a - b).abs() <= 4.0 * (sa * sa + sb * sb).sqrt() + 1e-5 * want,
            "strategies disagree at r/d {ratio}"
        );
    }
}

#[test]
fn line_irradiance_matches_closed_form() {
    const NL: usize = 1_000_000;
    // Segment along x from −a to a; point at the foot x = f, distance h, normal towards the line:
    // E = ∫ I (h/r)/r² dx = (I/h)(sin θ₁ − sin θ₀), θ the angle from the perpendicular; on the
    // bisector (f = 0) that is 2I·sin θhalf / h.
    let (a, h, i) = (1.0f64, 0.4f64, 2.5f32);
    for f in [0.0f64, 0.6, 1.7] {
        let p = Vec3::new(f as f32, -h as f32, 0.0);
        let c = ctx(p, Vec3::Y);
        let (s0, s1) = ((-a - f).atan2(h).sin(), (a - f).atan2(h).sin());
        let want = i as f64 / h * (s1 - s0);
        if f == 0.0 {
            let half = a.atan2(h);
            assert!(rel(want, 2.0 * i as f64 * half.sin() / h) < 1e-12);
        }
        for s in [LineSampling::Angle, LineSampling::Uniform] {
            let l = Light::Line(LineLight::new(
                Vec3::new(-1.0, 0.0, 0.0),
                Vec3::new(1.0, 0.0, 0.0),
                Vec3::splat(i),
                s,
            ));
            let (m, se) = irradiance(&l, &c, 70, NL);
            eprintln!(
                "line E foot {f} {:>7} N = {NL}: rel err {:.2e}, 4σ/E {:.2e}",
                s.name(),
                rel(m, want),
                4.0 * se / want
            );
            assert!(
                (m - want).abs() <= 4.0 * se + 1e-6 * want,
                "{} f {f}: {m} vs {want}",
                s.name()
            );
            if s == LineSampling::Angle {
                assert!(rel(m, want) <= 1e-3);
            }
        }
    }
}

#[test]
fn directional_and_spot_samples() {
    let d = Light::Directional(DirectionalLight::from_to(
        Vec3::new(0.0, 5.0, 0.0),
        Vec3::ZERO,
        Vec3::splat(2.0),
    ));
    let s = d.sample_li(&ctx(Vec3::ONE, Vec3::Y), Vec2::ZERO).unwrap();
    assert_eq!(s.wi, Vec3::Y);
    assert!(s.dist.is_infinite() && s.delta && s.pdf == 1.0 && s.radiance == Vec3::splat(2.0));
    assert!(d.kind() == LightKind::DeltaDirection && d.kind().is_delta());
    assert!(d.pdf_li(&ctx(Vec3::ONE, Vec3::Y), Vec3::Y, None) == 0.0);
    let scene = SceneSphere {
        center: Vec3::ZERO,
        radius: 2.0,
    };
    assert!(rel(d.phi(&scene) as f64, 2.0 * PI * 4.0) < 1e-6);
    // Spot phi: pbrt-v4's closed form.
    let sp = SpotLight::new(Vec3::ZERO, -Vec3::Y, Vec3::ONE, 30.0, 20.0);
    let (ce, cs) = (30f64.to_radians().cos(), 20f64.to_radians().cos());
    let want = 2.0 * PI * ((1.0 - cs) + (cs - ce) / 2.0);
    assert!(rel(Light::Spot(sp).phi(&scene) as f64, want) < 1e-5);
    assert_eq!(d.le(Vec3::Y), Vec3::ZERO);
    let line = Light::Line(LineLight::new(
        Vec3::ZERO,
        Vec3::X,
        Vec3::ONE,
        LineSampling::default(),
    ));
    assert!(line.kind() == LightKind::DeltaLine && line.kind().is_delta());
    assert_eq!(line.type_name(), "line");
    let sphere = Light::Sphere(SphereLight::new(
        Vec3::ZERO,
        1.0,
        Vec3::ONE,
        SphereSampling::default(),
    ));
    assert!(sphere.kind() == LightKind::Area && !sphere.kind().is_delta());
    assert_eq!(
        SphereSampling::from_name("solid_angle"),
        Some(SphereSampling::SolidAngle)
    );
    assert_eq!(
        SphereSampling::from_name("area"),
        Some(SphereSampling::Area)
    );
    assert_eq!(
        LineSampling::from_name("uniform"),
        Some(LineSampling::Uniform)
    );
    assert_eq!(LineSampling::from_name("angle"), Some(LineSampling::Angle));
    #[derive(serde::Deserialize)]
    struct S {
        a: SphereSampling,
        b: LineSampling,
    }
    let s: S = toml::from_str("a = \"solid_angle\"\nb = \"uniform\"").unwrap();
    assert_eq!(
        (s.a, s.b),
        (SphereSampling::SolidAngle, LineSampling::Uniform)
    );
    assert!(toml::from_str::<S>("a = \"cone\"\nb = \"angle\"").is_err());
}

/// Every light of the shipped light scenes, plus a goniometric light (no shipped scene has one).
fn one_light_of_each_type() -> Vec<Light> {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/lights");
    let mut lights = Vec::new();
    for e in std::fs::read_dir(&dir).unwrap() {
        let path = e.unwrap().path();
        if path.extension().is_some_and(|x| x == "toml") {
            let scene = luz::scene::Scene::load(&path, &Default::default()).unwrap();
            lights.extend(scene.lights);
        }
    }
    let image = luz::image::ImageF32 {
        width: 2,
        height: 2,
        rgb: vec![[0.5; 3]; 4],
    };
    lights.push(Light::Goniometric(GoniometricLight::new(
        Vec3::new(0.0, 1.0, 0.0),
        glam::Mat3::IDENTITY,
        Vec3::ONE,
        std::sync::Arc::new(image),
    )));
    lights
}

/// `LightKind` must say what the light does: delta kinds give pdf-1 delta samples and no
/// density, infinite lights give escaping samples and `le`, area lights neither.
#[test]
fn each_light_kind_matches_what_the_light_does() {
    let lights = one_light_of_each_type();
    let mut kinds = std::collections::BTreeSet::new();
    let mut types = std::collections::BTreeSet::new();
    for l in &lights {
        let (kind, name) = (l.kind(), l.type_name());
        let mut got = 0;
        for (i, p) in [
            Vec3::ZERO,
            Vec3::new(0.3, 0.5, -0.2),
            Vec3::new(-0.4, 1.2, 0.6),
        ]
        .into_iter()
        .enumerate()
        {
            for j in 0..64 {
                let c = ctx(p, Vec3::ZERO);
                let Some(s) = l.sample_li(&c, u2(900 + i as u64, j)) else {
                    continue;
                };
                got += 1;
                assert_eq!(s.delta, kind.is_delta(), "{name}");
                assert_eq!(
                    s.dist.is_infinite(),
                    kind.is_infinite() || kind == LightKind::DeltaDirection,
                    "{name}"
                );
                let pdf = l.pdf_li(&c, s.wi, None);
                if kind.is_delta() {
                    assert!(s.pdf == 1.0 && pdf == 0.0, "{name}");
                }
                if kind.is_infinite() {
                    assert!(
                        l.le(s.wi) != Vec3::ZERO && (pdf - s.pdf).abs() <= 1e-4 * s.pdf,
                        "{name}"
                    );
                } else {
                    assert_eq!(l.le(s.wi), Vec3::ZERO, "{name}");
                }
            }
        }
        assert!(got > 0, "{name}: no sample from any test point");
        kinds.insert(format!("{kind:?}"));
        types.insert(name);
    }
    assert_eq!(kinds.len(), 5, "{kinds:?}");
    assert_eq!(types.len(), 9, "{types:?}");
}
