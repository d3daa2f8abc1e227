//! What each light kind promises (delta samples with pdf 1 and no density, lights at infinity
//! with `le`, area lights with neither), closed-form powers and strategy names, and the edge
//! cases outside the light table: one- and two-sided quads from behind, degenerate meshes, a
//! point inside a sphere light, a textured quad's orientation, and the stiff solid-angle cases
//! (a point almost in the light's plane, a tiny far quad, a huge near quad).

mod common;

use std::f64::consts::PI;
use std::sync::Arc;

use common::fixtures::*;
use glam::{Vec2, Vec3};
use luz::lights::*;

fn rel(a: f64, b: f64) -> f64 {
    ((a - b) / b).abs()
}

fn spherical(l: AreaLight) -> AreaLight {
    l.with_sampling(AreaSampling::Spherical)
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

#[test]
fn area_one_sided_back_and_two_sided() {
    let q = unit_quad();
    let back = ctx(Vec3::new(0.0, 0.0, -1.0), Vec3::Z);
    let s = q.sample_li(&back, Vec2::new(0.3, 0.6)).unwrap();
    assert_eq!(s.radiance, Vec3::ZERO);
    let hit = intersect(&q, back.p, s.wi).unwrap();
    assert!((q.pdf_li(&back, s.wi, Some(&hit)) - s.pdf).abs() <= 1e-4 * s.pdf);
    assert_eq!(q.l(&hit, -s.wi), Vec3::ZERO);
    assert_eq!(q.l(&hit, Vec3::Z), Vec3::splat(2.0));
    let q2 = AreaLight::quad(
        Vec3::new(-0.5, -0.5, 0.0),
        Vec3::X,
        Vec3::Y,
        Vec3::ONE,
        true,
    );
    assert_eq!(
        q2.sample_li(&back, Vec2::new(0.3, 0.6)).unwrap().radiance,
        Vec3::ONE
    );
    let sphere = SceneSphere {
        center: Vec3::ZERO,
        radius: 1.0,
    };
    assert!((q2.phi(&sphere).x - 2.0 * std::f32::consts::PI).abs() < 1e-5);
    // Degenerate mesh: no samples, power 0, no NaN.
    let d = AreaLight::triangle(Vec3::ZERO, Vec3::X, Vec3::X * 2.0, Vec3::ONE, false);
    assert!(d.sample_li(&normal_ctx(), Vec2::new(0.5, 0.5)).is_none());
    assert_eq!(d.phi(&sphere), Vec3::ZERO);
    let h = EmitterHit {
        p: Vec3::X,
        n: Vec3::Z,
        prim: 0,
    };
    assert_eq!(d.pdf_li(&normal_ctx(), -Vec3::Z, Some(&h)), 0.0);
    assert_eq!(Light::Area(d).le(Vec3::Z), Vec3::ZERO);
}

/// From inside a sphere light both strategies sample its whole surface, which emits outwards
/// only: the samples carry no radiance.
#[test]
fn sphere_light_from_inside_gives_no_radiance() {
    let (center, r) = (Vec3::new(1.0, 2.0, -1.0), 0.8f32);
    let c = ctx(center + Vec3::new(0.3, -0.2, 0.35), Vec3::ZERO);
    for strategy in [SphereSampling::SolidAngle, SphereSampling::Area] {
        let light = SphereLight::new(center, r, Vec3::ONE, strategy);
        for i in 0..10_000 {
            let s = light
                .sample_li(&c, u2(33, i))
                .expect("a sample from inside");
            assert_eq!(s.radiance, Vec3::ZERO, "emission is outward only");
        }
    }
}

/// A textured quad: a sample's radiance is the texture at its point, with v up (uv (s, t) on
/// the quad is texture (s, 1 − t)).
#[test]
fn textured_quad_radiance_is_the_texture_with_v_up() {
    let tex = image(4, 4, |x, y| [x as f32 + 0.1, y as f32, 1.0]);
    let q = AreaLight::quad_textured(
        Vec3::new(-0.5, -0.5, 0.0),
        Vec3::X,
        Vec3::Y,
        EmissionTexture::InMemory(Arc::new(tex.clone())),
        3.0,
        false,
    );
    let cq = normal_ctx();
    for i in 0..20_000 {
        let s = q.sample_li(&cq, u2(152, i)).unwrap();
        let uv = Vec2::new(s.p_light.x + 0.5, s.p_light.y + 0.5);
        let want = Vec3::from(tex.bilinear(
            uv.x,
            1.0 - uv.y,
            luz::image::Wrap::Periodic,
            luz::image::Wrap::Periodic,
        )) * 3.0;
        assert!((want - s.radiance).abs().max_element() <= 1e-3 * want.max_element());
    }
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
