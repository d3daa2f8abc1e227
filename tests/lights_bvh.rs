//! The light BVH (`--light-selection bvh`): its pmf is the probability of its traversal and
//! sums to 1; it is > 0 wherever a light can contribute; and renders by `bvh` agree with
//! `uniform` within 3 standard errors on `scenes/many_lights.toml` and on a scene of 10,000
//! small emitters. The oracle selection is checked the same way.

mod common;

use common::scenes::{agree, load_path, load_toml, render_film, repo};
use glam::{Vec2, Vec3};
use luz::lights::selection::{LightSelector, Selection};
use luz::lights::{
    AreaLight, ConstantEnv, EnvSampling, Light, LightSampleContext, PointLight, SceneSphere,
    SphereLight, SphereSampling, SpotLight,
};
use luz::sampling::SampleStream;

/// A mix of every bounded kind (points, spots, spheres, one- and two-sided quads, a zero-power
/// light) and one light beside the tree (a constant environment).
fn mixed_lights() -> Vec<Light> {
    let mut r = SampleStream::new(7, 0, 0, 0);
    let mut v = Vec::new();
    for k in 0..40 {
        let p = Vec3::new(r.next_f32(), r.next_f32(), r.next_f32()) * 20.0 - 10.0;
        let c = Vec3::new(r.next_f32(), r.next_f32(), r.next_f32()) * 3.0 + 0.01;
        let light = match k % 5 {
            0 => Light::Point(PointLight::new(p, c)),
            1 => Light::Spot(SpotLight::look_at(p, p - Vec3::Y, c, 30.0 + k as f32, 10.0)),
            2 => Light::Sphere(SphereLight::new(
                p,
                0.1 + r.next_f32(),
                c,
                SphereSampling::default(),
            )),
            3 => Light::Area(AreaLight::quad(p, Vec3::X, Vec3::Z, c, false)),
            _ => Light::Area(AreaLight::quad(p, Vec3::Y, Vec3::X * 2.0, c, true)),
        };
        v.push(light);
    }
    v.push(Light::Point(PointLight::new(Vec3::ONE, Vec3::ZERO)));
    // A black environment: no power, so never chosen (as by `power`).
    v.push(Light::Constant(ConstantEnv::new(
        Vec3::ZERO,
        EnvSampling::Uniform,
    )));
    v.push(Light::Constant(ConstantEnv::new(
        Vec3::splat(0.2),
        EnvSampling::Uniform,
    )));
    v
}

fn selector(lights: &[Light], sel: Selection) -> LightSelector {
    let sphere = SceneSphere {
        center: Vec3::ZERO,
        radius: 20.0,
    };
    let powers: Vec<f32> = lights.iter().map(|l| l.phi(&sphere).max(0.0)).collect();
    LightSelector::for_lights(lights, &powers, sel)
}

fn contexts(n: usize) -> Vec<LightSampleContext> {
    let mut r = SampleStream::new(11, 0, 0, 0);
    (0..n)
        .map(|k| {
            let p = Vec3::new(r.next_f32(), r.next_f32(), r.next_f32()) * 24.0 - 12.0;
            let n = if k % 4 == 0 {
                Vec3::ZERO
            } else {
                luz::sampling::warp::uniform_sphere(r.next_2d())
            };
            LightSampleContext { p, n }
        })
        .collect()
}

/// Lights whose frequency of choice at `ctx` (over `n` stratified draws) differs from
/// `claimed(i)` by more than 2/n (plus f32 rounding); each draw's returned pmf must equal
/// `claimed` for the drawn light, else that light counts too.
fn frequency_mismatches(
    s: &LightSelector,
    lights: &[Light],
    ctx: &LightSampleContext,
    n: usize,
    claimed: &dyn Fn(usize) -> f32,
) -> usize {
    let mut counts = vec![0usize; lights.len()];
    let mut wrong = vec![false; lights.len()];
    for j in 0..n {
        let u = (j as f32 + 0.5) / n as f32;
        let (i, p) = s.sample_at(lights, ctx, u).expect("a light is reachable");
        wrong[i] |= p != claimed(i);
        counts[i] += 1;
    }
    (0..lights.len())
        .filter(|&i| {
            let f = counts[i] as f64 / n as f64;
            wrong[i] || (f - claimed(i) as f64).abs() > 2.0 / n as f64 + 1e-5
        })
        .count()
}

/// (a) The pmf, computed on its own, is what the traversal returns, sums to 1 over the
/// lights, and matches the frequencies of the choices.
#[test]
fn bvh_pmf_is_the_traversal_probability_and_sums_to_one() {
    let lights = mixed_lights();
    for sel in [Selection::Bvh, Selection::Oracle] {
        let s = selector(&lights, sel);
        for (k, ctx) in contexts(60).iter().enumerate() {
            let pmf = |i: usize| s.pmf_at(&lights, ctx, i);
            let total: f64 = (0..lights.len()).map(|i| pmf(i) as f64).sum();
            assert!(
                (total - 1.0).abs() < 1e-5,
                "{sel:?} ctx {k}: Σ pmf = {total}"
            );
            assert_eq!(pmf(lights.len() - 3), 0.0, "zero-power light");
            assert_eq!(pmf(lights.len() - 2), 0.0, "zero-power environment");
            let n = if sel == Selection::Bvh { 20_000 } else { 2_000 };
            let bad = frequency_mismatches(&s, &lights, ctx, n, &pmf);
            assert_eq!(bad, 0, "{sel:?} ctx {k}: {bad} lights off their pmf");
        }
    }
}

/// A planted mutation: a pmf that ignores the receiver normal (so is not the traversal's
/// probability) is caught by the frequency check of (a).
#[test]
fn bvh_mutation_pmf_without_the_normal_is_caught() {
    let lights = mixed_lights();
    let s = selector(&lights, Selection::Bvh);
    let ctx = LightSampleContext {
        p: Vec3::new(0.5, -2.0, 1.0),
        n: Vec3::new(0.2, 1.0, -0.3).normalize(),
    };
    let free = LightSampleContext {
        p: ctx.p,
        n: Vec3::ZERO,
    };
    let mutant = |i: usize| s.pmf_at(&lights, &free, i);
    let bad = frequency_mismatches(&s, &lights, &ctx, 20_000, &mutant);
    eprintln!(
        "MUTANT pmf without the normal: {bad} of {} lights off",
        lights.len()
    );
    assert!(bad > 0, "MUTANT pmf without the normal not caught");
}

/// (b) Wherever a light's sample carries radiance to the point (unoccluded, with cos > 0 at a
/// receiver), its pmf is > 0.
#[test]
fn bvh_pmf_is_positive_wherever_a_light_contributes() {
    let lights = mixed_lights();
    let s = selector(&lights, Selection::Bvh);
    let mut checked = 0;
    for ctx in contexts(400) {
        for (i, l) in lights.iter().enumerate() {
            let reaches = (0..16).any(|k| {
                let u = Vec2::new((k % 4) as f32 / 4.0 + 0.125, (k / 4) as f32 / 4.0 + 0.125);
                l.sample_li(&ctx, u).is_some_and(|ls| {
                    ls.pdf > 0.0
                        && ls.radiance.max_element() > 0.0
                        && (ctx.n == Vec3::ZERO || ctx.n.dot(ls.wi).abs() > 0.0)
                })
            });
            if reaches {
                checked += 1;
                assert!(
                    s.pmf_at(&lights, &ctx, i) > 0.0,
                    "light {i} reaches {:?} but has pmf 0",
                    ctx.p
                );
            }
        }
    }
    assert!(checked > 1000, "{checked}");
}

/// Renders the scene by `uniform` and by `bvh` selection (independent samples) and checks that
/// their means agree within 3 combined standard errors; returns both (uniform first).
fn bvh_against_uniform(
    what: &str,
    spp: u32,
    seed: u64,
    load: impl Fn(&[&str]) -> luz::scene::Scene,
) -> Vec<(glam::DVec3, glam::DVec3)> {
    let means: Vec<_> = ["uniform", "bvh"]
        .into_iter()
        .map(|sel| {
            let overrides = [
                format!("render.light_selection=\"{sel}\""),
                "render.sampler=\"independent\"".to_string(),
            ];
            let scene = load(&[&overrides[0], &overrides[1]]);
            let (m, se) = render_film(&scene, spp, seed).mean_and_se();
            eprintln!("{what} {sel}: mean {m:.5} ± {se:.5}");
            (m, se)
        })
        .collect();
    assert!(
        agree(means[0], means[1], 3.0),
        "{what}: bvh {:?} vs uniform {:?}",
        means[1],
        means[0]
    );
    means
}

/// (c) Mean of `bvh` vs `uniform` on many_lights.toml: within 3 standard errors.
#[test]
fn bvh_agrees_with_uniform_on_many_lights() {
    let path = repo().join("scenes/many_lights.toml");
    let means = bvh_against_uniform("many_lights", 64, 5, |o| {
        load_path(&path, &["camera.resolution=[64,48]", o[0], o[1]])
    });
    // The BVH's noise is lower than uniform's (it is the point of it).
    assert!(means[1].1.length() < means[0].1.length());
}

/// The scene of 10,000 small emitters: one-sided square lamps facing down, of radiance spread
/// over four decades, on a 100 × 100 grid over a floor (generated, as text). The camera sees
/// their unlit backs, so the image's noise is the light selection's.
pub fn ten_thousand_emitters() -> String {
    let mut s = String::from(
        "[camera]\nfrom = [0.0, 14.0, 22.0]\nto = [0.0, 0.0, 0.0]\nfov = 50.0\n\
         resolution = [64, 48]\n\n[render]\nintegrator = \"direct\"\n\n\
         [materials.floor]\ntype = \"diffuse\"\nreflectance = [0.6, 0.6, 0.6]\n\n\
         [[shapes]]\ntype = \"quad\"\n\
         vertices = [[-30, 0, -30], [-30, 0, 30], [30, 0, 30], [30, 0, -30]]\n\
         material = \"floor\"\n",
    );
    let mut r = SampleStream::new(3, 0, 0, 0);
    let a = 0.06;
    for i in 0..100 {
        for j in 0..100 {
            let (x, z) = (-24.75 + 0.5 * i as f32, -24.75 + 0.5 * j as f32);
            let y = 0.1 + 0.4 * r.next_f32();
            let e = 10f32.powf(4.0 * r.next_f32() - 2.0);
            let c = [e, e * (0.5 + 0.5 * r.next_f32()), e * r.next_f32()];
            // (v1 − v0) × (v2 − v0) = −Y: the lamp emits downwards.
            s += &format!(
                "\n[[shapes]]\ntype = \"quad\"\n\
                 vertices = [[{x}, {y}, {z}], [{}, {y}, {z}], [{}, {y}, {}], [{x}, {y}, {}]]\n\
                 [shapes.emitter]\nemission = [{:.5}, {:.5}, {:.5}]\n",
                x + a,
                x + a,
                z + a,
                z + a,
                c[0],
                c[1],
                c[2]
            );
        }
    }
    s
}

/// (c) On 10,000 small emitters: `bvh` agrees with `uniform` within 3 standard errors.
#[test]
fn bvh_agrees_with_uniform_on_ten_thousand_emitters() {
    let text = ten_thousand_emitters();
    bvh_against_uniform("10k emitters", 32, 9, |o| {
        let scene = load_toml("ten-thousand", &text, o);
        assert_eq!(scene.lights.len(), 10_000);
        scene
    });
}

/// The determinism contract holds with the BVH (the default on many_lights) and the
/// env map's default cosine-product sampling: 1 and 2 threads give bit-identical images.
#[test]
fn bvh_and_warp_renders_are_bit_identical_across_threads() {
    let dir = common::scenes::temp_dir("bvh-threads");
    for scene in ["scenes/many_lights.toml", "scenes/lights/envmap.toml"] {
        let mut images = Vec::new();
        for threads in ["1", "2"] {
            let out = dir.join(format!("t{threads}.exr"));
            let o = std::process::Command::new(env!("CARGO_BIN_EXE_luz"))
                .current_dir(repo())
                .args(["render", scene, "--spp", "4", "--threads", threads])
                .args(["--set", "camera.resolution=[40,30]", "-o"])
                .arg(&out)
                .output()
                .unwrap();
            assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
            images.push(luz::output::read_exr(&out).unwrap().0.pixels);
        }
        assert!(images[0] == images[1], "{scene}: 1 and 2 threads differ");
    }
}
