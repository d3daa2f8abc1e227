//! Solid-angle (`spherical`) sampling of area lights: χ² fits of `sample_li` against `pdf_li`
//! for spherical rectangles and triangles, with and without the cosine warp, consistency
//! (sample pdf = `pdf_li` through the inverse maps), normalisation, an analytic irradiance, the
//! stiff cases (a point almost in the light's plane, a tiny far quad, a huge near quad), and
//! planted mutations that must fail.

mod common;

use std::f64::consts::PI;
use std::sync::Arc;

use common::area::{area_pdf_fn, chi2_dirs, cone_cos, fine_masses, intersect};
use common::chi2::{Chi2Result, SphericalGrid, sidak_alpha};
use glam::{DVec2, Vec2, Vec3};
use luz::geometry::TriangleBuffers;
use luz::lights::{AreaLight, AreaSampling, EmissionTexture, LightSampleContext, LightSource};
use luz::sampling::SampleStream;
use luz::sampling::spherical::{sample_bilinear, sample_spherical_triangle};

const N: usize = 1_000_000;
/// χ² cases a correct sampler must pass (Šidák over all of them).
const N_PASS_TESTS: usize = 9;

fn alpha() -> f64 {
    sidak_alpha(0.01, N_PASS_TESTS)
}

fn u2(seed: u64, i: usize) -> Vec2 {
    SampleStream::new(seed, 0, 0, i as u32).next_2d()
}

fn ctx(p: Vec3, n: Vec3) -> LightSampleContext {
    LightSampleContext { p, n }
}

fn spherical(l: AreaLight) -> AreaLight {
    l.with_sampling(AreaSampling::Spherical)
}

/// 1 × 1 in the z = 0 plane, centred on the origin, emitting towards +z.
fn unit_quad() -> AreaLight {
    spherical(AreaLight::quad(
        Vec3::new(-0.5, -0.5, 0.0),
        Vec3::X,
        Vec3::Y,
        Vec3::splat(2.0),
        false,
    ))
}

/// A parallelogram (not a rectangle): two spherical triangles.
fn slanted_quad() -> AreaLight {
    spherical(AreaLight::quad(
        Vec3::new(-0.5, -0.5, 0.0),
        Vec3::X,
        Vec3::new(0.4, 1.0, 0.0),
        Vec3::splat(2.0),
        false,
    ))
}

fn unit_triangle() -> AreaLight {
    spherical(AreaLight::triangle(
        Vec3::new(-0.5, -0.4, 0.0),
        Vec3::new(0.6, -0.3, 0.0),
        Vec3::new(0.1, 0.7, 0.0),
        Vec3::splat(3.0),
        false,
    ))
}

/// A quad split into one large and three small triangles.
fn unequal_mesh() -> AreaLight {
    let p = vec![
        [-0.5, -0.5, 0.0],
        [0.5, -0.5, 0.0],
        [0.5, 0.5, 0.0],
        [-0.5, 0.5, 0.0],
        [0.0, 0.5, 0.0],
        [0.0, 0.0, 0.0],
    ];
    let idx = vec![[0, 1, 2], [0, 5, 3], [5, 4, 3], [5, 2, 4]];
    let mesh = TriangleBuffers::new(p, idx).unwrap();
    spherical(AreaLight::new(
        Arc::new(mesh),
        None,
        EmissionTexture::Constant(Vec3::ONE),
        1.0,
        false,
    ))
}

/// Close above the light (where area sampling's d²/cos varies most), facing it.
fn near_ctx() -> LightSampleContext {
    ctx(Vec3::new(0.1, -0.05, 0.3), -Vec3::Z)
}

fn grazing_ctx() -> LightSampleContext {
    ctx(Vec3::new(3.0, 0.4, 0.55), Vec3::new(-1.0, 0.0, 0.0))
}

/// A receiver tilted so the corner cosines differ strongly (the warp matters).
fn tilted_ctx() -> LightSampleContext {
    ctx(
        Vec3::new(0.6, 0.2, 0.25),
        Vec3::new(-0.8, 0.0, -0.6).normalize(),
    )
}

fn centroid(light: &AreaLight) -> Vec3 {
    let p = light.mesh().positions();
    p.iter().map(|v| Vec3::from(*v)).sum::<Vec3>() / p.len() as f32
}

fn grid_for(light: &AreaLight, c: &LightSampleContext) -> SphericalGrid {
    let axis = (centroid(light) - c.p).normalize();
    SphericalGrid::cone(axis, cone_cos(light, c.p, axis), 16, 32)
}

fn chi2(name: &str, light: &AreaLight, c: LightSampleContext, seed: u64) -> Chi2Result {
    let grid = grid_for(light, &c);
    let samples = (0..N).map(|i| light.sample_li(&c, u2(seed, i)).map(|s| s.wi));
    let r = chi2_dirs(&grid, samples, area_pdf_fn(light, &c), 4);
    r.report(name);
    r
}

#[test]
fn spherical_rectangle_and_triangle_chi2() {
    let (q, s, t, m) = (unit_quad(), slanted_quad(), unit_triangle(), unequal_mesh());
    let no_normal = |c: LightSampleContext| ctx(c.p, Vec3::ZERO);
    let cases = [
        ("rectangle, near, warped", &q, near_ctx(), 11),
        ("rectangle, near, no normal", &q, no_normal(near_ctx()), 12),
        ("rectangle, grazing, warped", &q, grazing_ctx(), 13),
        ("rectangle, tilted receiver", &q, tilted_ctx(), 14),
        ("triangle, near, warped", &t, near_ctx(), 15),
        ("triangle, near, no normal", &t, no_normal(near_ctx()), 16),
        ("triangle, tilted receiver", &t, tilted_ctx(), 17),
        ("parallelogram as two triangles", &s, tilted_ctx(), 18),
        (
            "unequal mesh",
            &m,
            ctx(Vec3::new(0.7, 0.3, 0.4), -Vec3::Z),
            19,
        ),
    ];
    assert_eq!(cases.len(), N_PASS_TESTS);
    for (name, l, c, seed) in cases {
        chi2(name, l, c, seed).assert_passes(name, alpha());
    }
}

/// Every sample's pdf equals `pdf_li` of its direction (through the inverse maps), its point
/// is where the ray meets the light, and the density integrates to one.
#[test]
fn spherical_consistency_and_normalisation() {
    for (name, light, c) in [
        ("rectangle near", unit_quad(), near_ctx()),
        ("rectangle tilted", unit_quad(), tilted_ctx()),
        ("rectangle grazing", unit_quad(), grazing_ctx()),
        ("triangle tilted", unit_triangle(), tilted_ctx()),
        ("parallelogram", slanted_quad(), tilted_ctx()),
        ("unequal mesh", unequal_mesh(), near_ctx()),
    ] {
        let mut worst = 0.0f32;
        for i in 0..100_000 {
            let s = light.sample_li(&c, u2(21, i)).expect("front-facing sample");
            assert!(s.pdf.is_finite() && s.pdf > 0.0 && s.radiance.is_finite());
            let hit = intersect(&light, c.p, s.wi).expect("sampled direction reaches the light");
            let q = light.pdf_li(&c, s.wi, Some(&hit));
            worst = worst.max((q - s.pdf).abs() / s.pdf);
            assert!((hit.p - s.p_light).length() < 1e-4, "{name}: point");
        }
        assert!(
            worst <= 1e-4,
            "{name}: sample pdf vs pdf_li differ by {worst:e}"
        );
        let axis = (centroid(&light) - c.p).normalize();
        let grid = SphericalGrid::cone(axis, cone_cos(&light, c.p, axis), 32, 64);
        let total: f64 = fine_masses(&grid, 2, &area_pdf_fn(&light, &c)).iter().sum();
        eprintln!("{name}: ∫ pdf dω = {total:.6}, worst pdf mismatch {worst:.2e}");
        assert!((total - 1.0).abs() < 2e-3, "{name}: ∫ pdf = {total}");
    }
}

/// Square of side 2s at height h, facing the receiver: E = π L · 4 F(s/h, s/h) (the form
/// factor of a parallel rectangle seen from above a corner), with spherical sampling, and its
/// standard error below area sampling's at the same sample count.
#[test]
fn spherical_square_irradiance_on_axis_beats_area() {
    let (s, h, l) = (0.7f64, 0.3f64, 2.0f64);
    let quad = |sampling| {
        AreaLight::quad(
            Vec3::new(-s as f32, -s as f32, h as f32),
            Vec3::new(0.0, 2.0 * s as f32, 0.0),
            Vec3::new(2.0 * s as f32, 0.0, 0.0),
            Vec3::splat(l as f32),
            false,
        )
        .with_sampling(sampling)
    };
    let c = ctx(Vec3::ZERO, Vec3::Z);
    let x = s / h;
    let f = 1.0 / (2.0 * PI) * 2.0 * (x / (1.0 + x * x).sqrt() * (x / (1.0 + x * x).sqrt()).atan());
    let exact = PI * l * 4.0 * f;
    let estimate = |light: &AreaLight| {
        let n = 200_000;
        let (mut sum, mut sq) = (0.0, 0.0);
        for i in 0..n {
            let v = match light.sample_li(&c, u2(41, i)) {
                Some(smp) => {
                    smp.radiance.x as f64 * smp.wi.dot(c.n).max(0.0) as f64 / smp.pdf as f64
                }
                None => 0.0,
            };
            sum += v;
            sq += v * v;
        }
        let m = sum / n as f64;
        (m, ((sq / n as f64 - m * m) / (n - 1) as f64).sqrt())
    };
    let (ms, ses) = estimate(&quad(AreaSampling::Spherical));
    let (ma, sea) = estimate(&quad(AreaSampling::Area));
    eprintln!("irradiance {exact:.6}: spherical {ms:.6} ± {ses:.2e}, area {ma:.6} ± {sea:.2e}");
    assert!(
        (ms - exact).abs() <= 4.0 * ses + 1e-12 * exact,
        "spherical irradiance off"
    );
    assert!((ma - exact).abs() <= 4.0 * sea, "area irradiance off");
    assert!(
        ses < 0.25 * sea,
        "spherical σ {ses} not well below area σ {sea}"
    );
}

/// The stiff cases: every sample finite and consistent, `pdf_li` = sample pdf.
#[test]
fn spherical_stiff_cases() {
    let huge = spherical(AreaLight::quad(
        Vec3::new(-500.0, -500.0, 0.0),
        Vec3::X * 1000.0,
        Vec3::Y * 1000.0,
        Vec3::ONE,
        false,
    ));
    let tiny = spherical(AreaLight::quad(
        Vec3::new(-5e-4, -5e-4, 0.0),
        Vec3::X * 1e-3,
        Vec3::Y * 1e-3,
        Vec3::ONE,
        false,
    ));
    let huge_tri = spherical(AreaLight::triangle(
        Vec3::new(-1000.0, -1000.0, 0.0),
        Vec3::new(1000.0, -1000.0, 0.0),
        Vec3::new(0.0, 1000.0, 0.0),
        Vec3::ONE,
        false,
    ));
    let cases = [
        (
            "point almost in the plane",
            unit_quad(),
            ctx(Vec3::new(0.9, 0.1, 1e-4), -Vec3::Z),
        ),
        (
            "triangle, point almost in the plane",
            unit_triangle(),
            ctx(Vec3::new(0.9, 0.1, 1e-4), -Vec3::Z),
        ),
        (
            "tiny far quad",
            tiny,
            ctx(Vec3::new(3.0, -2.0, 100.0), -Vec3::Z),
        ),
        (
            "huge near quad",
            huge,
            ctx(Vec3::new(1.0, 2.0, 0.01), -Vec3::Z),
        ),
        (
            "huge near triangle",
            huge_tri,
            ctx(Vec3::new(1.0, 2.0, 0.01), -Vec3::Z),
        ),
    ];
    for (name, light, c) in cases {
        let (mut n_ok, mut worst, mut e) = (0, 0.0f32, 0.0f64);
        let n = 50_000;
        for i in 0..n {
            let Some(s) = light.sample_li(&c, u2(61, i)) else {
                continue;
            };
            assert!(
                s.pdf.is_finite() && s.pdf > 0.0 && s.wi.is_finite(),
                "{name}: {s:?}"
            );
            let Some(hit) = intersect(&light, c.p, s.wi) else {
                continue;
            };
            let q = light.pdf_li(&c, s.wi, Some(&hit));
            worst = worst.max((q - s.pdf).abs() / s.pdf);
            e += s.radiance.x as f64 * s.wi.dot(-Vec3::Z).max(0.0) as f64 / s.pdf as f64;
            n_ok += 1;
        }
        eprintln!(
            "{name}: {n_ok}/{n} samples, worst pdf mismatch {worst:.2e}, E ≈ {:.4e}",
            e / n as f64
        );
        assert!(
            n_ok as f64 > 0.99 * n as f64,
            "{name}: only {n_ok} samples reach the light"
        );
        assert!(worst <= 1e-3, "{name}: pdf mismatch {worst:e}");
        assert!(e.is_finite() && e > 0.0);
    }
}

// --------------------------------------------------------------------- mutations (must fail)

#[test]
fn mutation_pdf_without_the_warp_is_caught() {
    // Samples warped by the receiver's cosine; the claimed density is the unwarped 1/Ω.
    let q = unit_quad();
    let c = tilted_ctx();
    let plain = ctx(c.p, Vec3::ZERO);
    let grid = grid_for(&q, &c);
    let samples = (0..N).map(|i| q.sample_li(&c, u2(71, i)).map(|s| s.wi));
    chi2_dirs(&grid, samples, area_pdf_fn(&q, &plain), 4)
        .assert_fails("MUTANT rectangle pdf without the bilinear warp", alpha());
}

#[test]
fn mutation_rectangle_pdf_off_by_5_percent_is_caught() {
    let q = unit_quad();
    let c = near_ctx();
    let grid = grid_for(&q, &c);
    let samples = (0..N).map(|i| q.sample_li(&c, u2(72, i)).map(|s| s.wi));
    let pdf = area_pdf_fn(&q, &c);
    chi2_dirs(&grid, samples, |d| 1.05 * pdf(d), 4)
        .assert_fails("MUTANT rectangle pdf × 1.05", alpha());
}

#[test]
fn mutation_triangle_warp_corners_swapped_is_caught() {
    // Arvo's map after a bilinear warp whose weights sit on the wrong corners (a at b's).
    let t = unit_triangle();
    let c = tilted_ctx();
    let v = t.mesh().triangle(0).map(|x| x.as_dvec3());
    let p = c.p.as_dvec3();
    let n = c.n.as_dvec3();
    let cos = |q: glam::DVec3| n.dot((q - p).normalize()).abs().max(0.01);
    let wrong = [cos(v[0]), cos(v[0]), cos(v[1]), cos(v[2])];
    let samples = (0..N).map(|i| {
        let u = u2(73, i).as_dvec2();
        let up: DVec2 = sample_bilinear(u, &wrong);
        sample_spherical_triangle(&v, p, up).map(|(w, _)| w.as_vec3())
    });
    chi2_dirs(&grid_for(&t, &c), samples, area_pdf_fn(&t, &c), 4)
        .assert_fails("MUTANT triangle warp with swapped corners", alpha());
}
