//! Irradiance from each light's own samples against closed forms: a point light (exact), a
//! sphere down to r/d = 1e-6 by both strategies, a line with the foot of the perpendicular
//! inside and outside, a square by area and solid-angle sampling (the latter well below the
//! former's noise), and a constant environment by every environment strategy. Each estimate
//! must lie within 4 of its own standard errors.

mod common;

use std::f64::consts::PI;

use common::fixtures::{ctx, image, rotation, u2};
use common::stats::{Estimate, mc};
use glam::{DVec3, Vec2, Vec3};
use luz::lights::*;

fn rel(a: f64, b: f64) -> f64 {
    ((a - b) / b).abs()
}

fn lum(c: Vec3) -> f64 {
    luz::geometry::luminance(c) as f64
}

/// Irradiance estimate from `n` samples (front-facing only, as a shadow ray would allow).
fn irradiance(light: &Light, c: &LightSampleContext, seed: u64, n: usize) -> (f64, f64) {
    let Estimate { mean, se, .. } = mc(n, |i| match light.sample_li(c, u2(seed, i)) {
        Some(s) if s.delta || s.n_light.dot(-s.wi) > 0.0 => {
            lum(s.radiance) * s.wi.dot(c.n).max(0.0) as f64 / s.pdf as f64
        }
        _ => 0.0,
    });
    (mean, se)
}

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

/// Square of side 2s at height h above the point, facing it: E = π L · 4 F(s/h, s/h) with
/// F(X, Y) = 1/2π [X/√(1+X²) atan(Y/√(1+X²)) + Y/√(1+Y²) atan(X/√(1+Y²))], the form factor of
/// a parallel rectangle seen from above one corner. Close (h = 0.3) solid-angle sampling's
/// standard error is well below area sampling's at the same count.
#[test]
fn square_irradiance_on_axis_by_area_and_solid_angle() {
    let (s, l) = (0.7f64, 2.0f64);
    for (h, n, seed) in [(1.3f64, 1_000_000, 41u64), (0.3, 200_000, 42)] {
        let quad = |sampling| {
            Light::Area(
                AreaLight::quad(
                    Vec3::new(-s as f32, -s as f32, h as f32),
                    Vec3::new(0.0, 2.0 * s as f32, 0.0),
                    Vec3::new(2.0 * s as f32, 0.0, 0.0),
                    Vec3::splat(l as f32),
                    false,
                )
                .with_sampling(sampling),
            )
        };
        let c = ctx(Vec3::ZERO, Vec3::Z);
        let x = s / h;
        let f = 1.0 / PI * (x / (1.0 + x * x).sqrt() * (x / (1.0 + x * x).sqrt()).atan());
        let exact = PI * l * 4.0 * f;
        let (ms, ses) = irradiance(&quad(AreaSampling::Spherical), &c, seed, n);
        let (ma, sea) = irradiance(&quad(AreaSampling::Area), &c, seed, n);
        eprintln!(
            "square h = {h}: E {exact:.6}; spherical {ms:.6} ± {ses:.2e}, area {ma:.6} ± {sea:.2e}"
        );
        assert!(
            (ms - exact).abs() <= 4.0 * ses + 1e-12 * exact,
            "spherical irradiance off"
        );
        assert!((ma - exact).abs() <= 4.0 * sea, "area irradiance off");
        if h < 1.0 {
            assert!(
                ses < 0.25 * sea,
                "spherical σ {ses} not well below area σ {sea}"
            );
        }
    }
}

#[test]
fn constant_env_irradiance_is_pi_l() {
    const N: usize = 1_000_000;
    let n = Vec3::new(0.3, 0.5, -0.8).normalize();
    let c = ctx(Vec3::new(0.5, 0.0, 1.0), n);
    let lval = 0.75f64;
    let exact = PI * lval;
    let flat = image(8, 4, |_, _| [lval as f32; 3]);
    let cases: [(&str, Light); 7] = [
        (
            "constant, uniform",
            Light::Constant(ConstantEnv::new(
                Vec3::splat(lval as f32),
                EnvSampling::Uniform,
            )),
        ),
        (
            "constant, cosine",
            Light::Constant(ConstantEnv::new(
                Vec3::splat(lval as f32),
                EnvSampling::Cosine,
            )),
        ),
        (
            "constant image, importance",
            Light::EnvMap(EnvMap::from_image(
                flat.clone(),
                rotation(),
                1.0,
                EnvSampling::Importance,
                EnvTable::default(),
            )),
        ),
        (
            "constant image, compensated",
            Light::EnvMap(EnvMap::from_image(
                flat.clone(),
                rotation(),
                1.0,
                EnvSampling::Compensated,
                EnvTable::default(),
            )),
        ),
        (
            "constant image, product",
            Light::EnvMap(EnvMap::from_image(
                flat.clone(),
                rotation(),
                1.0,
                EnvSampling::Product { compensated: true },
                EnvTable::default(),
            )),
        ),
        (
            "constant image, table",
            Light::EnvMap(EnvMap::from_image(
                flat.clone(),
                rotation(),
                1.0,
                EnvSampling::Table,
                EnvTable::default(),
            )),
        ),
        (
            "constant image, cosine",
            Light::EnvMap(EnvMap::from_image(
                flat,
                rotation(),
                1.0,
                EnvSampling::Cosine,
                EnvTable::default(),
            )),
        ),
    ];
    let mut errors = std::collections::HashMap::new();
    for (k, (name, l)) in cases.iter().enumerate() {
        let (m, se) = irradiance(l, &c, 111 + k as u64, N);
        let nn = N;
        let rel = (m - exact) / exact;
        eprintln!(
            "irradiance {name}: {m:.6} ± {se:.2e} vs π L = {exact:.6} (rel {rel:.2e}, n = {nn})"
        );
        assert!((m - exact).abs() <= 4.0 * se + 1e-5 * exact, "{name}");
        errors.insert(*name, se);
    }
    // On a constant map the warp is uniform on the sphere (σ/E = √(5/3) per sample), while
    // the product leans on the receiver's cosine: it must be far below.
    let (prod, warp) = (
        errors["constant image, product"],
        errors["constant image, importance"],
    );
    assert!(
        prod < 0.5 * warp,
        "product σ {prod:.2e} not below half the warp's {warp:.2e}"
    );
}
