//! Area lights (triangle meshes, quads, textured emission), environment maps (uniform, cosine,
//! importance) and the constant environment: χ² fits of `sample_li` against `pdf_li`,
//! consistency, power, analytic irradiance, and power checks that broken variants are caught.

mod common;

use std::f64::consts::PI;
use std::path::PathBuf;
use std::sync::Arc;

use common::area::{area_pdf_fn, chi2_dirs, cone_cos, fine_masses, intersect};
use common::chi2::{Chi2Result, SphericalGrid, chi2_chart_mass, chi2_from_counts, sidak_alpha};
use glam::{DVec3, Mat3, Vec2, Vec3};
use luz::geometry::TriangleBuffers;
use luz::image::{ImageF32, TextureSystem};
use luz::lights::envmap::{TableBound, dir_to_uv, uv_to_dir};
use luz::lights::{
    AreaLight, ConstantEnv, EmissionTexture, EmitterHit, EnvMap, EnvSampling, EnvTable, Light,
    LightSampleContext, LightSource, SceneSphere,
};
use luz::sampling::SampleStream;
use luz::sampling::warp::uniform_triangle;

const N: usize = 1_000_000;
/// χ² cases a correct light must pass (Šidák over all of them, including the real map's).
const N_PASS_TESTS: usize = 33;

/// The env-map strategies that sample from the map's luminance.
const MAP_STRATEGIES: [EnvSampling; 3] = [
    EnvSampling::Importance,
    EnvSampling::Compensated,
    EnvSampling::Table,
];

fn alpha() -> f64 {
    sidak_alpha(0.01, N_PASS_TESTS)
}

fn u2(seed: u64, i: usize) -> Vec2 {
    SampleStream::new(seed, 0, 0, i as u32).next_2d()
}

// ------------------------------------------------------------------------------- helpers

/// Direction-grid cell probabilities of an environment density, integrated in the chart:
/// Σ over a fine midpoint grid in (u, v) of pdf(ω) · 2π² sin θ du dv into the cell of ω.
/// Exact where the pdf's 1/sin θ would defeat quadrature in direction space.
fn env_dir_masses(
    grid: &SphericalGrid,
    light: &EnvMap,
    fu: usize,
    fv: usize,
    pdf: &impl Fn(Vec3) -> f64,
) -> Vec<f64> {
    let mut m = vec![0.0; grid.cells()];
    for j in 0..fv {
        let v = (j as f64 + 0.5) / fv as f64;
        let s = (PI * v).sin();
        for i in 0..fu {
            let u = (i as f64 + 0.5) / fu as f64;
            let d = light.to_world(uv_to_dir(Vec2::new(u as f32, v as f32)));
            if let Some(c) = grid.cell_of(d) {
                m[c] += pdf(d) * 2.0 * PI * PI * s / (fu * fv) as f64;
            }
        }
    }
    m
}

fn env_chi2_dirs(
    grid: &SphericalGrid,
    light: &EnvMap,
    samples: Vec<Option<Vec3>>,
    pdf: impl Fn(Vec3) -> f64,
) -> Chi2Result {
    let mut observed = vec![0.0; grid.cells()];
    let mut outside = 0usize;
    for s in &samples {
        match s.and_then(|d| grid.cell_of(d)) {
            Some(c) => observed[c] += 1.0,
            None => outside += 1,
        }
    }
    let n = samples.len();
    let expected: Vec<f64> = env_dir_masses(grid, light, 3072, 1536, &pdf)
        .into_iter()
        .map(|m| m * n as f64)
        .collect();
    chi2_from_counts(&observed, &expected, outside, n)
}

fn ctx(p: Vec3, n: Vec3) -> LightSampleContext {
    LightSampleContext { p, n }
}

fn area_chi2(name: &str, light: &AreaLight, c: LightSampleContext, seed: u64) -> Chi2Result {
    let centroid: Vec3 = light
        .mesh()
        .positions()
        .iter()
        .map(|v| Vec3::from(*v))
        .sum::<Vec3>()
        / light.mesh().positions().len() as f32;
    let axis = (centroid - c.p).normalize();
    let grid = SphericalGrid::cone(axis, cone_cos(light, c.p, axis), 16, 32);
    let samples = (0..N).map(|i| light.sample_li(&c, u2(seed, i)).map(|s| s.wi));
    let r = chi2_dirs(&grid, samples, area_pdf_fn(light, &c), 4);
    r.report(name);
    r
}

fn unit_quad() -> AreaLight {
    // 1 × 1 in the z = 0 plane, centred on the origin, emitting towards +z.
    AreaLight::quad(
        Vec3::new(-0.5, -0.5, 0.0),
        Vec3::X,
        Vec3::Y,
        Vec3::splat(2.0),
        false,
    )
}

fn unit_triangle() -> AreaLight {
    AreaLight::triangle(
        Vec3::new(-0.5, -0.4, 0.0),
        Vec3::new(0.6, -0.3, 0.0),
        Vec3::new(0.1, 0.7, 0.0),
        Vec3::splat(3.0),
        false,
    )
}

/// A quad split into one large and three small triangles (areas 0.5, 0.25, 0.125, 0.125).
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
    AreaLight::new(
        Arc::new(mesh),
        None,
        EmissionTexture::Constant(Vec3::ONE),
        1.0,
        false,
    )
}

fn normal_ctx() -> LightSampleContext {
    ctx(Vec3::new(0.1, -0.05, 0.8), -Vec3::Z)
}

fn grazing_ctx() -> LightSampleContext {
    // About 80° from the emitter's normal.
    ctx(Vec3::new(3.0, 0.4, 0.55), Vec3::new(-1.0, 0.0, 0.0))
}

// --------------------------------------------------------------------- env-map helpers

fn image(w: usize, h: usize, f: impl Fn(usize, usize) -> [f32; 3]) -> ImageF32 {
    let mut rgb = Vec::with_capacity(w * h);
    for y in 0..h {
        for x in 0..w {
            rgb.push(f(x, y));
        }
    }
    ImageF32 {
        width: w,
        height: h,
        rgb,
    }
}

fn hot_texel_map() -> ImageF32 {
    image(8, 4, |x, y| {
        if (x, y) == (5, 1) {
            [50.0; 3]
        } else {
            [0.0; 3]
        }
    })
}

fn gradient_map() -> ImageF32 {
    image(32, 16, |x, y| {
        let u = (x as f32 + 0.5) / 32.0;
        let v = (y as f32 + 0.5) / 16.0;
        [
            0.2 + 3.0 * u * (1.0 - v),
            0.5 + (6.0 * u).sin().abs(),
            0.1 + v,
        ]
    })
}

fn three_by_two() -> ImageF32 {
    let t = [
        [1.0, 0.5, 0.2],
        [4.0, 4.0, 4.0],
        [0.0, 0.0, 0.0],
        [0.3, 2.0, 0.1],
        [0.0, 0.0, 9.0],
        [1.0, 1.0, 1.0],
    ];
    image(3, 2, |x, y| t[y * 3 + x])
}

fn rotation() -> Mat3 {
    Mat3::from_axis_angle(Vec3::new(1.0, 2.0, -0.5).normalize(), 0.7)
}

fn env(img: ImageF32, sampling: EnvSampling) -> EnvMap {
    EnvMap::from_image(img, rotation(), 1.5, sampling, EnvTable::default())
}

fn shared_map() -> Option<PathBuf> {
    let root = std::env::var_os("LUZ_SHARED_DATA")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../shared/data"));
    let p = root.join("envmaps/pisa.hdr");
    if p.exists() {
        Some(p)
    } else {
        eprintln!(
            "skipped: shared environment map not found at {} (set LUZ_SHARED_DATA)",
            p.display()
        );
        None
    }
}

/// Chart point of a world direction; v = 1 (the south pole itself) goes to the last row.
fn chart_point(light: &EnvMap, d: Vec3) -> Vec2 {
    let uv = dir_to_uv(light.to_local(d));
    Vec2::new(uv.x, uv.y.min(luz::sampling::ONE_MINUS_EPSILON))
}

/// Chart cell masses ∫∫ p(u, v) du dv with p(u, v) = pdf(ω(u, v)) · 2π² sin θ, evaluated at the
/// centres of `sub × sub` sub-cells (exact for a table whose cells the sub-cells tile).
fn chart_masses(
    light: &EnvMap,
    nu: usize,
    nv: usize,
    sub: usize,
    pdf: &impl Fn(Vec3) -> f64,
) -> Vec<f64> {
    let (fu, fv) = (nu * sub, nv * sub);
    let mut m = vec![0.0; nu * nv];
    for j in 0..fv {
        let v = (j as f64 + 0.5) / fv as f64;
        let s = (PI * v).sin();
        for i in 0..fu {
            let u = (i as f64 + 0.5) / fu as f64;
            let d = light.to_world(uv_to_dir(Vec2::new(u as f32, v as f32)));
            m[(j / sub) * nu + i / sub] += pdf(d) * 2.0 * PI * PI * s / (fu * fv) as f64;
        }
    }
    m
}

fn env_samples(light: &EnvMap, c: &LightSampleContext, seed: u64) -> Vec<Option<Vec3>> {
    (0..N)
        .map(|i| light.sample_li(c, u2(seed, i)).map(|s| s.wi))
        .collect()
}

fn env_chart_chi2(
    name: &str,
    light: &EnvMap,
    nu: usize,
    nv: usize,
    sub: usize,
    seed: u64,
) -> Chi2Result {
    let c = ctx(Vec3::ZERO, Vec3::ZERO);
    let pts: Vec<Vec2> = env_samples(light, &c, seed)
        .into_iter()
        .map(|s| s.map_or(Vec2::NAN, |d| chart_point(light, d)))
        .collect();
    let m = chart_masses(light, nu, nv, sub, &|d| light.pdf_li(&c, d, None) as f64);
    let r = chi2_chart_mass(&pts, |iu, iv| m[iv * nu + iu], nu, nv);
    r.report(name);
    r
}

/// ∫ L dω of the filtered radiance by tensor Gauss–Legendre on pieces whose edges include
/// every texel centre (where bilinear is polynomial), `sub`-fold refined for sin θ.
fn exact_integral(light: &EnvMap, w: usize, h: usize, sub: usize) -> DVec3 {
    let gl = [
        (-0.906_179_845_938_664, 0.236_926_885_056_189),
        (-0.538_469_310_105_683, 0.478_628_670_499_366),
        (0.0, 0.568_888_888_888_889),
        (0.538_469_310_105_683, 0.478_628_670_499_366),
        (0.906_179_845_938_664, 0.236_926_885_056_189),
    ];
    let breaks = |n: usize| -> Vec<f64> {
        let mut b: Vec<f64> = (0..=2 * n).map(|k| k as f64 / (2 * n) as f64).collect();
        b.dedup();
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
    for jv in 0..bv.len() - 1 {
        let (v0, v1) = (bv[jv], bv[jv + 1]);
        for iu in 0..bu.len() - 1 {
            let (u0, u1) = (bu[iu], bu[iu + 1]);
            for (xa, wa) in gl {
                for (xb, wb) in gl {
                    let u = 0.5 * (u0 + u1) + 0.5 * (u1 - u0) * xa;
                    let v = 0.5 * (v0 + v1) + 0.5 * (v1 - v0) * xb;
                    let l = light.radiance_uv(Vec2::new(u as f32, v as f32)).as_dvec3();
                    acc += l
                        * (wa * wb * 0.25 * (u1 - u0) * (v1 - v0) * 2.0 * PI * PI * (PI * v).sin());
                }
            }
        }
    }
    acc
}

/// Mean and standard error of E[f] over `n` samples.
fn mean_se(xs: impl Iterator<Item = f64>) -> (f64, f64, usize) {
    let (mut s, mut s2, mut n) = (0.0, 0.0, 0usize);
    for x in xs {
        s += x;
        s2 += x * x;
        n += 1;
    }
    let m = s / n as f64;
    let var = (s2 / n as f64 - m * m).max(0.0);
    (m, (var / n as f64).sqrt(), n)
}

fn lum(c: Vec3) -> f64 {
    luz::geometry::luminance(c) as f64
}

/// MC estimate of ∫ Y(L) dω from the light's own samples: E[Y(radiance)/pdf] (failures = 0).
fn env_integral_mc(light: &Light, c: &LightSampleContext, seed: u64, n: usize) -> (f64, f64) {
    let (m, se, _) = mean_se((0..n).map(|i| match light.sample_li(c, u2(seed, i)) {
        Some(s) => lum(s.radiance) / s.pdf as f64,
        None => 0.0,
    }));
    (m, se)
}

// ------------------------------------------------------------ area: χ² (must pass)

#[test]
fn area_quad_and_triangle_chi2() {
    let q = unit_quad();
    let t = unit_triangle();
    let m = unequal_mesh();
    let cases = [
        ("area quad, normal incidence", &q, normal_ctx(), 11),
        ("area quad, grazing", &q, grazing_ctx(), 12),
        ("area triangle, normal incidence", &t, normal_ctx(), 13),
        ("area triangle, grazing", &t, grazing_ctx(), 14),
        (
            "area unequal mesh, oblique",
            &m,
            ctx(Vec3::new(0.7, 0.3, 0.6), -Vec3::Z),
            15,
        ),
    ];
    for (name, l, c, seed) in cases {
        area_chi2(name, l, c, seed).assert_passes(name, alpha());
    }
}

#[test]
fn area_consistency_and_normalisation() {
    for (name, light, c) in [
        ("quad normal", unit_quad(), normal_ctx()),
        ("quad grazing", unit_quad(), grazing_ctx()),
        ("triangle grazing", unit_triangle(), grazing_ctx()),
        (
            "unequal mesh",
            unequal_mesh(),
            ctx(Vec3::new(0.7, 0.3, 0.6), -Vec3::Z),
        ),
    ] {
        let mut checked = 0;
        for i in 0..100_000 {
            let s = light.sample_li(&c, u2(21, i)).expect("front-facing sample");
            assert!(s.pdf.is_finite() && s.pdf > 0.0 && s.radiance.is_finite());
            assert!((s.radiance / s.pdf).is_finite());
            let hit = intersect(&light, c.p, s.wi).expect("sampled direction reaches the light");
            let q = light.pdf_li(&c, s.wi, Some(&hit));
            assert!(
                (q - s.pdf).abs() <= 1e-4 * s.pdf,
                "{name}: sample pdf {} vs pdf_li {q}",
                s.pdf
            );
            assert!((hit.p - s.p_light).length() < 1e-4);
            checked += 1;
        }
        assert_eq!(checked, 100_000);
        // ∫ pdf dω over the emitter's solid angle = 1.
        let axis = (Vec3::ZERO - c.p).normalize();
        let grid = SphericalGrid::cone(axis, cone_cos(&light, c.p, axis), 32, 64);
        let total: f64 = fine_masses(&grid, 2, &area_pdf_fn(&light, &c)).iter().sum();
        eprintln!("{name}: ∫ pdf dω = {total:.6}");
        assert!((total - 1.0).abs() < 2e-3, "{name}: ∫ pdf = {total}");
    }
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

#[test]
fn area_power_matches_monte_carlo() {
    // A textured one-sided quad and the unequal mesh: Φ = ∫_A ∫_S² L(x, ω)|cos| dω dA by MC
    // with uniform points and uniform sphere directions through `l`.
    let tex = image(4, 4, |x, y| {
        [x as f32, y as f32 * 0.5, ((x + y) % 3) as f32]
    });
    let textured = AreaLight::quad_textured(
        Vec3::new(0.2, -0.3, 1.0),
        Vec3::new(2.0, 0.0, 0.0),
        Vec3::new(0.0, 0.5, 0.5),
        EmissionTexture::InMemory(Arc::new(tex)),
        2.0,
        false,
    );
    let sphere = SceneSphere {
        center: Vec3::ZERO,
        radius: 1.0,
    };
    for (name, light) in [
        ("textured quad", textured),
        ("unequal mesh", unequal_mesh()),
    ] {
        let a = light.total_area() as f64;
        let n_tri = light.mesh().indices().len();
        let (m, se, n) = mean_se((0..N).map(|i| {
            let mut r = SampleStream::new(31, 0, 0, i as u32);
            // Pick a triangle by area (exact: from its pmf), uniform point, uniform direction.
            let ut = r.next_f32();
            let mut acc = 0.0;
            let mut prim = 0;
            for k in 0..n_tri {
                acc += light.triangle_pmf(k as u32);
                if ut < acc {
                    prim = k as u32;
                    break;
                }
                prim = k as u32;
            }
            let [p0, p1, p2] = light.mesh().triangle(prim);
            let b = uniform_triangle(r.next_2d());
            let p = p0 * b.0 + p1 * b.1 + p2 * b.2;
            let w = luz::sampling::warp::uniform_sphere(r.next_2d());
            let hit = EmitterHit {
                p,
                n: light.face_normal(prim),
                prim,
            };
            lum(light.l(&hit, w)) * (w.dot(hit.n).abs() as f64) * a * 4.0 * PI
        }));
        let phi = lum(light.phi(&sphere));
        let rel = (phi - m) / m;
        eprintln!("power {name}: phi {phi:.5} vs MC {m:.5} ± {se:.5} (n = {n}), rel {rel:.2e}");
        // The texture mean is integrated with 64 points per triangle: allow 0.5% on top.
        assert!((phi - m).abs() <= 4.0 * se + 5e-3 * m, "{name}");
    }
}

#[test]
fn area_square_irradiance_on_axis() {
    // Square of side 2s at height h above the point, facing it: E = π L · 4 F(s/h, s/h) with
    // F(X, Y) = 1/2π [X/√(1+X²) atan(Y/√(1+X²)) + Y/√(1+Y²) atan(X/√(1+Y²))], the form factor of
    // a parallel rectangle seen from above one corner.
    let (s, h, l) = (0.7f64, 1.3f64, 2.0f64);
    let light = AreaLight::quad(
        Vec3::new(-s as f32, -s as f32, h as f32),
        Vec3::new(0.0, 2.0 * s as f32, 0.0),
        Vec3::new(2.0 * s as f32, 0.0, 0.0),
        Vec3::splat(l as f32),
        false,
    );
    let c = ctx(Vec3::ZERO, Vec3::Z);
    let x = s / h;
    let f = 1.0 / (2.0 * PI) * 2.0 * (x / (1.0 + x * x).sqrt() * (x / (1.0 + x * x).sqrt()).atan());
    let exact = PI * l * 4.0 * f;
    let (m, se, n) = mean_se((0..N).map(|i| match light.sample_li(&c, u2(41, i)) {
        Some(smp) => lum(smp.radiance) * smp.wi.dot(c.n).max(0.0) as f64 / smp.pdf as f64,
        None => 0.0,
    }));
    let rel = (m - exact) / exact;
    eprintln!(
        "irradiance square area light: {m:.6} ± {se:.2e} vs {exact:.6} (rel {rel:.2e}, n = {n})"
    );
    assert!((m - exact).abs() <= 4.0 * se, "area irradiance off");
}

// ------------------------------------------------------------ area: power checks (must fail)

#[test]
fn area_mutation_pdf_off_by_5_percent_is_caught() {
    let q = unit_quad();
    let c = normal_ctx();
    let axis = -Vec3::Z;
    let grid = SphericalGrid::cone(axis, cone_cos(&q, c.p, axis), 16, 32);
    let samples = (0..N).map(|i| q.sample_li(&c, u2(51, i)).map(|s| s.wi));
    let pdf = area_pdf_fn(&q, &c);
    chi2_dirs(&grid, samples, |d| 1.05 * pdf(d), 4).assert_fails("MUTANT area pdf × 1.05", alpha());
}

#[test]
fn area_mutation_missing_selection_pmf_is_caught() {
    // Triangles chosen uniformly, while the area-weighted pdf is claimed.
    let m = unequal_mesh();
    let c = ctx(Vec3::new(0.7, 0.3, 0.6), -Vec3::Z);
    let n_tri = m.mesh().indices().len();
    let samples = (0..N).map(|i| {
        let u = u2(52, i);
        let k = ((u.x * n_tri as f32) as usize).min(n_tri - 1);
        let ur = u.x * n_tri as f32 - k as f32;
        let [a, b, cc] = m.mesh().triangle(k as u32);
        let bb = uniform_triangle(Vec2::new(ur, u.y));
        Some((a * bb.0 + b * bb.1 + cc * bb.2 - c.p).normalize())
    });
    let axis = (Vec3::ZERO - c.p).normalize();
    let grid = SphericalGrid::cone(axis, cone_cos(&m, c.p, axis), 16, 32);
    chi2_dirs(&grid, samples, area_pdf_fn(&m, &c), 4)
        .assert_fails("MUTANT area uniform triangle choice", alpha());
}

// ------------------------------------------------------------ env: χ² (must pass)

/// Chart cells are the map's texels; an even `sub` puts the warp's kinks (texel centres) on
/// sub-cell edges, so the midpoint masses are exact for the bilinear warp as for the table.
#[test]
fn env_chart_chi2_cases() {
    for (k, sampling) in MAP_STRATEGIES.into_iter().enumerate() {
        let s = sampling.name();
        let seed = 61 + 10 * k as u64;
        let hot = env(hot_texel_map(), sampling);
        env_chart_chi2(
            &format!("env {s}, hot texel (chart 8×4)"),
            &hot,
            8,
            4,
            4,
            seed,
        )
        .assert_passes("hot texel", alpha());
        let flat = env(image(8, 4, |_, _| [1.0; 3]), sampling);
        let name = format!("env {s}, constant image (chart 8×4)");
        env_chart_chi2(&name, &flat, 8, 4, 4, seed + 1).assert_passes("constant image", alpha());
        let t32 = env(three_by_two(), sampling);
        env_chart_chi2(
            &format!("env {s}, 3×2 map (chart 3×2)"),
            &t32,
            3,
            2,
            4,
            seed + 2,
        )
        .assert_passes("3x2", alpha());
        let g = env(gradient_map(), sampling);
        let name = format!("env {s}, gradient (chart 32×16)");
        env_chart_chi2(&name, &g, 32, 16, 2, seed + 3).assert_passes("gradient chart", alpha());
    }
}

#[test]
fn env_direction_chi2_cases() {
    let c0 = ctx(Vec3::ZERO, Vec3::ZERO);
    // Poles on the map's poles: the density's 1/sin θ is then confined to the polar rows.
    let grid = SphericalGrid::sphere(Vec3::new(0.2, 1.0, 0.3), 24, 48);
    for (k, sampling) in MAP_STRATEGIES.into_iter().enumerate() {
        let s = sampling.name();
        let g = env(gradient_map(), sampling);
        env_chi2_dirs(&grid, &g, env_samples(&g, &c0, 171 + k as u64), |d| {
            g.pdf_li(&c0, d, None) as f64
        })
        .assert_passes(&format!("env {s}, gradient, directions"), alpha());
        let hot = env(hot_texel_map(), sampling);
        env_chi2_dirs(&grid, &hot, env_samples(&hot, &c0, 181 + k as u64), |d| {
            hot.pdf_li(&c0, d, None) as f64
        })
        .assert_passes(&format!("env {s}, hot texel, directions"), alpha());
    }

    let gu = env(gradient_map(), EnvSampling::Uniform);
    chi2_dirs(
        &grid,
        env_samples(&gu, &c0, 73),
        |d| gu.pdf_li(&c0, d, None) as f64,
        1,
    )
    .assert_passes("env uniform, gradient, directions", alpha());

    let n = Vec3::new(0.3, -0.6, 0.7).normalize();
    let cn = ctx(Vec3::ZERO, n);
    let gc = env(gradient_map(), EnvSampling::Cosine);
    let hemi = SphericalGrid::hemisphere(n, 16, 32);
    chi2_dirs(
        &hemi,
        env_samples(&gc, &cn, 74),
        |d| gc.pdf_li(&cn, d, None) as f64,
        1,
    )
    .assert_passes("env cosine, gradient, directions", alpha());

    for (k, sampling) in [EnvSampling::Uniform, EnvSampling::Cosine]
        .into_iter()
        .enumerate()
    {
        let l = ConstantEnv::new(Vec3::new(0.5, 1.0, 2.0), sampling);
        let samples = (0..N).map(|i| l.sample_li(&cn, u2(75 + k as u64, i)).map(|s| s.wi));
        let gr = if sampling == EnvSampling::Uniform {
            SphericalGrid::sphere(n, 16, 32)
        } else {
            hemi
        };
        chi2_dirs(&gr, samples, |d| l.pdf_li(&cn, d, None) as f64, 1)
            .assert_passes(&format!("constant env {}", sampling.name()), alpha());
    }
}

#[test]
fn env_real_map_chi2() {
    let Some(pisa) = shared_map() else { return };
    let ts = TextureSystem::new().unwrap();
    // pisa.hdr: a soft map; sunset.exr: a sun of ~3000 next to texels of ~1 (and negatives).
    for (k, path) in [pisa.clone(), pisa.with_file_name("sunset.exr")]
        .iter()
        .enumerate()
    {
        for (j, sampling) in MAP_STRATEGIES.into_iter().enumerate() {
            real_map_case(&ts, path, sampling, 81 + 10 * k as u64 + 100 * j as u64);
        }
    }
}

/// The resolution of the table, or (for the warps) of the map, whose cells tile the chart.
fn sampler_resolution(l: &EnvMap, map: (usize, usize)) -> (usize, usize) {
    match l.distribution() {
        Some(d) => d.resolution(),
        None => map,
    }
}

fn real_map_case(ts: &TextureSystem, path: &std::path::Path, sampling: EnvSampling, seed: u64) {
    let name = format!(
        "{} {}",
        path.file_name().unwrap().to_string_lossy(),
        sampling.name()
    );
    let l =
        EnvMap::from_file(ts, path, Mat3::IDENTITY, 1.0, sampling, EnvTable::default()).unwrap();
    let img = luz::image::read_image_rgb(path).unwrap();
    let (tw, th) = sampler_resolution(&l, (img.width, img.height));
    eprintln!("{name}: sampler grid {tw}×{th}");
    // Chart 64×32 cells, each tiled exactly by table cells (sub-cells at table resolution);
    // for a warp, by half texels, whose edges hold its kinks.
    let (nu, nv) = (64, 32);
    assert!(tw % nu == 0 && th % nv == 0, "grid {tw}×{th}");
    let tw = if l.warp().is_some() { 2 * tw } else { tw };
    let c = ctx(Vec3::ZERO, Vec3::ZERO);
    let samples = env_samples(&l, &c, seed);
    let pts: Vec<Vec2> = samples
        .iter()
        .map(|s| s.map_or(Vec2::NAN, |d| chart_point(&l, d)))
        .collect();
    let m = chart_masses(&l, nu, nv, tw / nu, &|d| l.pdf_li(&c, d, None) as f64);
    let r = chi2_chart_mass(&pts, |iu, iv| m[iv * nu + iu], nu, nv);
    r.assert_passes(&format!("env {name} (chart 64×32)"), alpha());
    // Filtered radiance > 0 ⇒ pdf > 0, on a dense set of directions.
    for i in 0..200_000 {
        let d = luz::sampling::warp::uniform_sphere(u2(seed + 1, i));
        let le = l.le(d);
        let lt = l.to_local(d);
        if le.max_element() > 0.0 && (lt.x * lt.x + lt.z * lt.z) > 1e-6 {
            assert!(l.pdf_li(&c, d, None) > 0.0, "pdf 0 where Le = {le} at {d}");
        }
    }
    // Without importance the file is not read whole: the power then comes from texel-centre
    // lookups and must agree with the texel sum of the image.
    let lu = EnvMap::from_file(
        ts,
        path,
        Mat3::IDENTITY,
        1.0,
        EnvSampling::Uniform,
        EnvTable::default(),
    )
    .unwrap();
    assert!(lu.distribution().is_none());
    let (a, b) = (lum(lu.radiance_integral()), lum(l.radiance_integral()));
    assert!((a - b).abs() <= 1e-4 * b, "{a} vs {b}");
    // Unbiased: E[Y(Le)/p] vs the texel-sum ∫ Y(L) dω.
    let (mc, se) = env_integral_mc(&Light::EnvMap(l.clone()), &c, seed + 2, N);
    let reference = lum(l.radiance_integral());
    eprintln!("{name}: ∫Y dω MC {mc:.5} ± {se:.5} vs texel sum {reference:.5}");
    assert!((mc - reference).abs() <= 4.0 * se + 2e-3 * reference);
}

// ------------------------------------------------------------ env: consistency, power

#[test]
fn env_consistency_and_normalisation() {
    let c0 = ctx(Vec3::new(1.0, 2.0, 3.0), Vec3::ZERO);
    for (name, img) in [
        ("hot", hot_texel_map()),
        ("gradient", gradient_map()),
        ("3x2", three_by_two()),
    ] {
        for sampling in MAP_STRATEGIES {
            let l = env(img.clone(), sampling);
            let name = format!("{name} {}", sampling.name());
            let (tw, th) = sampler_resolution(&l, (img.width, img.height));
            for i in 0..200_000 {
                let Some(s) = l.sample_li(&c0, u2(91, i)) else {
                    continue;
                };
                assert!(s.pdf.is_finite() && s.pdf > 0.0 && (s.radiance / s.pdf).is_finite());
                let q = l.pdf_li(&c0, s.wi, None);
                assert!(
                    (q - s.pdf).abs() <= 1e-4 * s.pdf,
                    "{name}: {} vs {q}",
                    s.pdf
                );
                assert!(s.dist.is_infinite());
                assert!(
                    (s.radiance - l.le(s.wi)).abs().max_element()
                        <= 1e-5 * s.radiance.max_element()
                );
            }
            let total: f64 = chart_masses(&l, tw, th, 4, &|d| l.pdf_li(&c0, d, None) as f64)
                .iter()
                .sum();
            eprintln!("env {name}: ∫ pdf dω = {total:.6}");
            assert!((total - 1.0).abs() < 1e-4, "{name}: ∫ pdf = {total}");
            // Filtered radiance > 0 ⇒ pdf > 0 (dense directions).
            for i in 0..200_000 {
                let d = luz::sampling::warp::uniform_sphere(u2(92, i));
                let lt = l.to_local(d);
                if l.le(d).max_element() > 0.0 && (lt.x * lt.x + lt.z * lt.z) > 1e-6 {
                    assert!(l.pdf_li(&c0, d, None) > 0.0, "{name}: pdf 0 where Le > 0");
                }
            }
        }
    }
    // Poles: pdf 0, never NaN.
    let l = env(gradient_map(), EnvSampling::Importance);
    let pole = l.to_world(Vec3::Y);
    let p = l.pdf_li(&c0, pole, None);
    assert!(p.is_finite() && p >= 0.0);
    assert!(!l.pdf_li(&c0, -pole, None).is_nan());
    // Black map: no samples, pdf 0.
    let black = env(image(4, 2, |_, _| [0.0; 3]), EnvSampling::Importance);
    assert!(black.sample_li(&c0, Vec2::new(0.3, 0.3)).is_none());
    assert_eq!(black.pdf_li(&c0, Vec3::X, None), 0.0);
    // Bad texels are sanitised.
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
fn env_power_matches_monte_carlo() {
    let sphere = SceneSphere {
        center: Vec3::ZERO,
        radius: 3.0,
    };
    let c0 = ctx(Vec3::ZERO, Vec3::ZERO);
    for (name, img) in [("gradient", gradient_map()), ("3x2", three_by_two())] {
        let l = Light::EnvMap(env(img, EnvSampling::Importance));
        let (m, se) = env_integral_mc(&l, &c0, 101, N);
        let mc_phi = PI * 9.0 * m;
        let phi = l.phi(&sphere) as f64;
        let rel = (phi - mc_phi) / mc_phi;
        eprintln!(
            "power env {name}: phi {phi:.4} vs MC {mc_phi:.4} ± {:.4}, rel {rel:.2e}",
            PI * 9.0 * se
        );
        // The texel sum ignores bilinear filtering (O(1/h²)): 1% on top of 4σ.
        assert!(
            (phi - mc_phi).abs() <= 4.0 * PI * 9.0 * se + 1e-2 * mc_phi,
            "{name}"
        );
    }
    let c = Light::Constant(ConstantEnv::new(Vec3::ONE, EnvSampling::Uniform));
    assert!((c.phi(&sphere) as f64 - 4.0 * PI * PI * 9.0).abs() < 1e-3);
    let (m, _) = env_integral_mc(&c, &c0, 102, 1000);
    assert!((m - 4.0 * PI).abs() < 1e-4);
}

#[test]
fn constant_env_irradiance_is_pi_l() {
    let n = Vec3::new(0.3, 0.5, -0.8).normalize();
    let c = ctx(Vec3::new(0.5, 0.0, 1.0), n);
    let lval = 0.75f64;
    let exact = PI * lval;
    let flat = image(8, 4, |_, _| [lval as f32; 3]);
    let cases: [(&str, Light); 6] = [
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
    for (k, (name, l)) in cases.iter().enumerate() {
        let (m, se, nn) = mean_se(
            (0..N).map(|i| match l.sample_li(&c, u2(111 + k as u64, i)) {
                Some(s) => lum(s.radiance) * s.wi.dot(n).max(0.0) as f64 / s.pdf as f64,
                None => 0.0,
            }),
        );
        let rel = (m - exact) / exact;
        eprintln!(
            "irradiance {name}: {m:.6} ± {se:.2e} vs π L = {exact:.6} (rel {rel:.2e}, n = {nn})"
        );
        assert!((m - exact).abs() <= 4.0 * se + 1e-5 * exact, "{name}");
    }
}

// ------------------------------------------------------------ env: power checks (must fail)

#[test]
fn env_mutation_missing_sin_theta_is_caught() {
    let g = env(gradient_map(), EnvSampling::Importance);
    let c0 = ctx(Vec3::ZERO, Vec3::ZERO);
    let grid = SphericalGrid::sphere(Vec3::new(0.2, 1.0, 0.3), 24, 48);
    let mutant = |d: Vec3| {
        let l = g.to_local(d);
        g.pdf_li(&c0, d, None) as f64 * ((l.x * l.x + l.z * l.z) as f64).sqrt()
    };
    env_chi2_dirs(&grid, &g, env_samples(&g, &c0, 121), mutant)
        .assert_fails("MUTANT env pdf without sin θ", alpha());
}

/// The warp's samples against the density of a warp without the half-texel column shift
/// (vertex x at u = x/w instead of the texel centre): the χ² must reject it.
#[test]
fn env_mutation_warp_without_half_texel_shift_is_caught() {
    let hot = env(hot_texel_map(), EnvSampling::Importance);
    let c0 = ctx(Vec3::ZERO, Vec3::ZERO);
    let shifted = |d: Vec3| {
        let uv = dir_to_uv(hot.to_local(d));
        let u = (uv.x + 0.5 / 8.0).rem_euclid(1.0);
        let d2 = hot.to_world(uv_to_dir(Vec2::new(u, uv.y)));
        hot.pdf_li(&c0, d2, None) as f64
    };
    let pts: Vec<Vec2> = env_samples(&hot, &c0, 125)
        .into_iter()
        .map(|s| s.map_or(Vec2::NAN, |d| chart_point(&hot, d)))
        .collect();
    let m = chart_masses(&hot, 8, 4, 4, &shifted);
    chi2_chart_mass(&pts, |iu, iv| m[iv * 8 + iu], 8, 4)
        .assert_fails("MUTANT warp without the half-texel shift", alpha());
}

/// The compensated warp's samples against the plain warp's density (and the reverse): the
/// χ² tells the two densities apart, so its pass for each is about that density.
#[test]
fn env_mutation_compensated_against_plain_density_is_caught() {
    let comp = env(gradient_map(), EnvSampling::Compensated);
    let plain = env(gradient_map(), EnvSampling::Importance);
    let c0 = ctx(Vec3::ZERO, Vec3::ZERO);
    for (name, sampler, claimed) in [
        ("compensated samples, plain density", &comp, &plain),
        ("plain samples, compensated density", &plain, &comp),
    ] {
        let pts: Vec<Vec2> = env_samples(sampler, &c0, 126)
            .into_iter()
            .map(|s| s.map_or(Vec2::NAN, |d| chart_point(sampler, d)))
            .collect();
        let m = chart_masses(sampler, 32, 16, 2, &|d| claimed.pdf_li(&c0, d, None) as f64);
        chi2_chart_mass(&pts, |iu, iv| m[iv * 32 + iu], 32, 16)
            .assert_fails(&format!("MUTANT {name}"), alpha());
    }
}

#[test]
fn env_mutation_raw_texel_table_is_caught() {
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
    for (k, sampling) in [EnvSampling::Importance, EnvSampling::Compensated]
        .into_iter()
        .enumerate()
    {
        let l = Light::EnvMap(env(hot_texel_map(), sampling));
        let (m, se) = env_integral_mc(&l, &c0, 134 + k as u64, N);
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

#[test]
fn env_uniform_cosine_consistency_and_textured_area_radiance() {
    let n = Vec3::new(-0.2, 0.9, 0.3).normalize();
    let c = ctx(Vec3::new(0.3, 0.1, -2.0), n);
    let lights = [
        Light::EnvMap(env(gradient_map(), EnvSampling::Uniform)),
        Light::EnvMap(env(gradient_map(), EnvSampling::Cosine)),
        Light::Constant(ConstantEnv::new(Vec3::ONE, EnvSampling::Uniform)),
        Light::Constant(ConstantEnv::new(Vec3::ONE, EnvSampling::Cosine)),
    ];
    for l in &lights {
        for i in 0..100_000 {
            let s = l.sample_li(&c, u2(151, i)).unwrap();
            assert!(s.pdf > 0.0 && (s.radiance / s.pdf).is_finite() && s.dist.is_infinite());
            let q = l.pdf_li(&c, s.wi, None);
            assert!(
                (q - s.pdf).abs() <= 1e-4 * s.pdf,
                "{}: {} vs {q}",
                l.type_name(),
                s.pdf
            );
            assert!(
                (s.radiance - l.le(s.wi)).abs().max_element() <= 1e-5 * s.radiance.max_element()
            );
        }
    }
    // Cosine sampling without a normal falls back to uniform.
    let free = ctx(Vec3::ZERO, Vec3::ZERO);
    assert!((lights[1].pdf_li(&free, Vec3::X, None) - 0.25 / std::f32::consts::PI).abs() < 1e-7);
    // Textured quad: a sample's radiance is `l` at the point the direction reaches.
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
        let hit = intersect(&q, cq.p, s.wi).unwrap();
        let l = Light::Area(q.clone()).l(&hit, -s.wi);
        assert!((l - s.radiance).abs().max_element() <= 1e-3 * s.radiance.max_element());
        // v up: uv (s, t) on the quad is texture (s, 1 − t).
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

/// Degenerate map shapes (1×1, one column, one row) and both row placements: the warps'
/// density integrates to 1 over the sphere and every sample reports pdf_li's density.
#[test]
fn env_warp_degenerate_shapes_and_both_placements() {
    use luz::lights::envmap::RowPlacement;
    let c0 = ctx(Vec3::ZERO, Vec3::ZERO);
    for (w, h) in [(1, 1), (1, 5), (7, 1), (2, 2)] {
        for rows in [RowPlacement::Centres, RowPlacement::Poles] {
            for sampling in [EnvSampling::Importance, EnvSampling::Compensated] {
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
                let total: f64 = chart_masses(&l, 2 * w, nv, 4, &|d| l.pdf_li(&c0, d, None) as f64)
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
