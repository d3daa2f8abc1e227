//! One table of light cases and the checks that run over every case, after Mitsuba 3's
//! `EmitterAdapter` (`chi2.py`: a light is a sampler and the density it claims, tested on a
//! domain) and pbrt-v4's `testPhiVsSampled` (a light's power against the flux of its own
//! samples through a sphere around it).
//!
//! A [`LightCase`] is a light, a shading point, a seed, the [`Domain`] its samples are binned
//! and its density integrated on, and optionally the sphere for its power check. The checks:
//!
//! - [`fit`]: Pearson's χ² of the samples against the claimed density, and the density's
//!   integral over the domain (normalisation: ∫ pdf dω = 1 to the quadrature's accuracy);
//! - [`consistency`]: each sample's pdf is `pdf_li` of its own direction, its radiance is the
//!   light's emission there (`l` or `le`), so radiance/pdf is the weight the light claims, and
//!   its point lies along its direction;
//! - [`phi_passes`]: Φ against the Monte Carlo flux of the samples through a sphere.
//!
//! The statistical checks (χ² and Φ) form one family: Šidák's per-test level comes from
//! [`family_size`], counted over the table. Every check has planted mutants ([`mutants`]): the
//! same case with a broken sampler, density, radiance or power, which the check must reject.

use std::f64::consts::PI;
use std::sync::Arc;

use glam::{Vec2, Vec3};
use luz::geometry::{Analytic, Frame, luminance};
use luz::lights::*;
use luz::sampling::SampleStream;
use luz::sampling::warp::{uniform_cone_stable, uniform_sphere, uniform_triangle};

use super::chi2::{Chi2Result, Histogram, SphericalGrid, line_masses};
use super::fixtures::*;
use super::quadrature::{chart_direction_masses, chart_masses, silhouette_masses};
use super::stats::{Estimate, mc, sidak_alpha, z_two_sided};

/// Samples per χ² fit and per power estimate.
pub const N: usize = 1_000_000;
/// Samples per case whose pdf, radiance and point are checked one by one.
pub const N_CONSISTENCY: usize = 100_000;
/// Overall level of the statistical family (χ² and Φ over the whole table).
pub const ALPHA: f64 = 0.01;

/// How a case's samples are binned and its claimed density integrated.
#[derive(Clone, Copy, Debug)]
pub enum Domain {
    /// A delta light: no density to fit (consistency and power only).
    Delta,
    /// Directions on an equal-solid-angle grid; cell masses by Gauss–Legendre on `sub × sub`
    /// sub-cells, refined along the density's zero boundary (an emitter's silhouette).
    Directions { grid: SphericalGrid, sub: usize },
    /// An environment map's directions on a grid, masses integrated in the map's chart on
    /// `fu × fv` midpoints (the density's 1/sin θ defeats quadrature in direction space).
    EnvDirections {
        grid: SphericalGrid,
        fu: usize,
        fv: usize,
    },
    /// An environment map's chart (u, v) on `nu × nv` cells of `sub × sub` midpoints, whose
    /// edges hold the kinks of the warps and the steps of the tables.
    Chart { nu: usize, nv: usize, sub: usize },
    /// A sphere light's sampled points, as unit normals on a grid: area sampling reaches the
    /// far side too, so its density is checked in area measure (pdf_li · |cos θo| r² / d²).
    SpherePoints { grid: SphericalGrid },
    /// A line light's parameter t ∈ [0, 1] (`sample_t` / `pdf_t`) in `bins` equal bins.
    LineParam { bins: usize },
    /// A cylinder light's sampled points, by their (azimuth, height) on `nu × nv` cells, masses
    /// by `sub × sub` midpoints: area sampling reaches the far wall too, so its density is
    /// checked in area measure (pdf_li · |cos θo| / d² · A).
    TubePoints { nu: usize, nv: usize, sub: usize },
}

impl Domain {
    /// The bound on |∫ pdf − 1| that the domain's quadrature guarantees for a correct density.
    pub fn quadrature_tolerance(&self) -> f64 {
        match self {
            Domain::Delta => 0.0,
            // The silhouette is resolved to 2⁻⁶ of a sub-cell: 0.2 % of a cone's mass.
            Domain::Directions { .. } => 2e-3,
            // Midpoints on cells tiled by texels (tables) or half texels (warps), exact but
            // for sin θ's curvature.
            Domain::EnvDirections { .. } | Domain::Chart { .. } => 1e-4,
            Domain::SpherePoints { .. } | Domain::LineParam { .. } | Domain::TubePoints { .. } => {
                1e-5
            }
        }
    }
}

/// Φ against the flux of the light's samples through the sphere (`center`, `radius`), which
/// also serves as the scene sphere of lights at infinity. `bias` is the documented relative
/// error of the light's `phi` (e.g. a texel sum that ignores bilinear filtering).
#[derive(Clone, Copy, Debug)]
pub struct PhiSpec {
    pub center: Vec3,
    pub radius: f32,
    pub bias: f64,
}

#[derive(Clone, Debug)]
pub struct LightCase {
    pub name: String,
    pub light: Light,
    pub ctx: LightSampleContext,
    pub seed: u64,
    pub domain: Domain,
    pub phi: Option<PhiSpec>,
}

/// A claimed density as a function of the world direction.
pub type PdfFn = Arc<dyn Fn(Vec3) -> f64 + Send + Sync>;
/// A sampler of world directions from a 2-D uniform.
pub type SamplerFn = Arc<dyn Fn(Vec2) -> Option<Vec3> + Send + Sync>;

/// What an adapter changes about its case, for the planted mutants.
#[derive(Clone)]
pub enum Mutation {
    None,
    /// The claimed density × k.
    PdfScale(f64),
    /// Another claimed density.
    Pdf(PdfFn),
    /// Another sampler (χ² only).
    Sampler(SamplerFn),
    /// Another density of the line parameter.
    LinePdf(Arc<dyn Fn(f64) -> f64 + Send + Sync>),
    /// The samples' radiance × k.
    RadianceScale(f32),
    /// The claimed power × k.
    PhiScale(f64),
}

/// The checks of the table.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Check {
    Chi2,
    Normalisation,
    Consistency,
    Phi,
}

/// A case seen through a mutation: the sampler and the density the checks use.
pub struct Adapter<'a> {
    pub case: &'a LightCase,
    pub mutation: &'a Mutation,
}

impl LightCase {
    pub fn new(name: impl Into<String>, light: impl Into<Light>, ctx: LightSampleContext) -> Self {
        LightCase {
            name: name.into(),
            light: light.into(),
            ctx,
            seed: 0,
            domain: Domain::Delta,
            phi: None,
        }
    }
    pub fn seed(mut self, seed: u64) -> Self {
        self.seed = seed;
        self
    }
    pub fn domain(mut self, domain: Domain) -> Self {
        self.domain = domain;
        self
    }
    pub fn phi(mut self, center: Vec3, radius: f32, bias: f64) -> Self {
        self.phi = Some(PhiSpec {
            center,
            radius,
            bias,
        });
        self
    }

    /// The statistical tests this case adds to the family.
    pub fn statistical_tests(&self) -> usize {
        usize::from(!matches!(self.domain, Domain::Delta)) + usize::from(self.phi.is_some())
    }

    fn env(&self) -> &EnvMap {
        match &self.light {
            Light::EnvMap(e) => e,
            _ => panic!("{}: the domain needs an environment map", self.name),
        }
    }

    /// Where the direction `d` meets the emitter, by the test's own intersection.
    fn hit(&self, d: Vec3) -> Option<EmitterHit> {
        match &self.light {
            Light::Area(a) => intersect(a, self.ctx.p, d),
            Light::Sphere(s) => ray_sphere(self.ctx.p, d, s.center, s.radius),
            Light::Shape(l) => match &l.geom {
                Analytic::Disk(g) => TestDisk::of(g).hit(self.ctx.p, d),
                Analytic::Cylinder(g) => TestTube::of(g).hit(self.ctx.p, d),
            },
            _ => None,
        }
    }

    fn tube(&self) -> TestTube {
        match &self.light {
            Light::Shape(ShapeLight {
                geom: Analytic::Cylinder(g),
                ..
            }) => TestTube::of(g),
            _ => panic!("{}: the domain needs a cylinder light", self.name),
        }
    }
}

impl Adapter<'_> {
    fn u(&self, i: usize) -> Vec2 {
        u2(self.case.seed, i)
    }

    /// The i-th sample, with the radiance mutation applied.
    pub fn sample(&self, i: usize) -> Option<LightSample> {
        let mut s = self.case.light.sample_li(&self.case.ctx, self.u(i))?;
        if let Mutation::RadianceScale(k) = self.mutation {
            s.radiance *= *k;
        }
        Some(s)
    }

    /// The i-th sampled direction.
    pub fn direction(&self, i: usize) -> Option<Vec3> {
        match self.mutation {
            Mutation::Sampler(f) => f(self.u(i)),
            _ => self.sample(i).map(|s| s.wi),
        }
    }

    /// The claimed solid-angle density of `d` at the emitter point `hit` (lights with a
    /// surface), or at the test's own intersection when `hit` is `None`.
    pub fn pdf_at(&self, d: Vec3, hit: Option<EmitterHit>) -> f64 {
        let c = self.case;
        let base = || match c.light.kind() {
            LightKind::Area => match hit.or_else(|| c.hit(d)) {
                Some(h) => c.light.pdf_li(&c.ctx, d, Some(&h)) as f64,
                None => 0.0,
            },
            _ => c.light.pdf_li(&c.ctx, d, None) as f64,
        };
        match self.mutation {
            Mutation::PdfScale(k) => k * base(),
            Mutation::Pdf(f) => f(d),
            _ => base(),
        }
    }

    pub fn pdf(&self, d: Vec3) -> f64 {
        self.pdf_at(d, None)
    }

    fn sphere(&self) -> &SphereLight {
        match &self.case.light {
            Light::Sphere(s) => s,
            _ => panic!("{}: the domain needs a sphere light", self.case.name),
        }
    }

    fn line(&self) -> &LineLight {
        match &self.case.light {
            Light::Line(l) => l,
            _ => panic!("{}: the domain needs a line light", self.case.name),
        }
    }

    fn line_sample_t(&self, i: usize) -> Option<(f64, f64)> {
        self.line().sample_t(self.case.ctx.p, self.u(i).x)
    }

    fn pdf_t(&self, t: f64) -> f64 {
        match self.mutation {
            Mutation::LinePdf(f) => f(t),
            Mutation::PdfScale(k) => k * self.line().pdf_t(self.case.ctx.p, t),
            _ => self.line().pdf_t(self.case.ctx.p, t),
        }
    }
}

// ---------------------------------------------------------------------------------- checks

/// A χ² fit and the claimed density's integral over the domain.
pub struct Fit {
    pub chi2: Chi2Result,
    pub integral: f64,
}

/// χ² of `N` samples against the claimed density on the case's domain (`None` for deltas).
pub fn fit(case: &LightCase, mutation: &Mutation) -> Option<Fit> {
    let a = Adapter { case, mutation };
    let masses = masses(&a)?;
    let chi2 = histogram(&a).test(&masses);
    Some(Fit {
        chi2,
        integral: masses.iter().sum(),
    })
}

/// ∫ pdf over the case's domain, by its quadrature (`None` for deltas).
pub fn integral(case: &LightCase, mutation: &Mutation) -> Option<f64> {
    masses(&Adapter { case, mutation }).map(|m| m.iter().sum())
}

/// The claimed probability of each cell of the case's domain.
fn masses(a: &Adapter) -> Option<Vec<f64>> {
    let pdf = |d: Vec3| a.pdf(d);
    Some(match a.case.domain {
        Domain::Delta => return None,
        Domain::Directions { grid, sub } => silhouette_masses(&grid, sub, &pdf),
        Domain::EnvDirections { grid, fu, fv } => {
            let e = a.case.env();
            chart_direction_masses(&grid, fu, fv, |l| e.to_world(l), &pdf)
        }
        Domain::Chart { nu, nv, sub } => {
            let e = a.case.env();
            chart_masses(nu, nv, sub, |l| e.to_world(l), &pdf)
        }
        Domain::SpherePoints { grid } => grid.cell_masses(&|q| sphere_point_pdf(a, q)),
        Domain::LineParam { bins } => line_masses(|t| a.pdf_t(t), 0.0, 1.0, bins),
        Domain::TubePoints { nu, nv, sub } => tube_point_masses(a, nu, nv, sub),
    })
}

/// The claimed probability of each (azimuth, height) cell of a cylinder light, by midpoints:
/// the solid-angle density of each point (given the point) times |cos θo| / d² · A.
fn tube_point_masses(a: &Adapter, nu: usize, nv: usize, sub: usize) -> Vec<f64> {
    let tube = a.case.tube();
    let area = 2.0 * PI * tube.r * tube.len;
    let (mu, mv) = (nu * sub, nv * sub);
    let p = a.case.ctx.p.as_dvec3();
    let mut m = vec![0.0; nu * nv];
    for j in 0..mv {
        for i in 0..mu {
            let q = tube.point((i as f64 + 0.5) / mu as f64, (j as f64 + 0.5) / mv as f64);
            let n = tube.normal(q);
            let v = q - p;
            let d = (v / v.length()).as_vec3();
            let hit = EmitterHit {
                p: q.as_vec3(),
                n: n.as_vec3(),
                prim: 0,
            };
            let cos_o = n.dot(v).abs() / v.length();
            let dens = a.pdf_at(d, Some(hit)) * cos_o / v.length_squared() * area;
            m[(j / sub) * nu + i / sub] += dens / (mu * mv) as f64;
        }
    }
    m
}

/// The `N` samples binned on the cells of the case's domain.
fn histogram(a: &Adapter) -> Histogram {
    match a.case.domain {
        Domain::Delta => unreachable!("no density to fit"),
        Domain::Directions { grid, .. } | Domain::EnvDirections { grid, .. } => {
            Histogram::of_directions(&grid, (0..N).map(|i| a.direction(i)))
        }
        Domain::Chart { nu, nv, .. } => {
            let e = a.case.env();
            let pts = (0..N).map(|i| a.direction(i).map_or(Vec2::NAN, |d| chart_point(e, d)));
            Histogram::of_chart(pts, nu, nv)
        }
        Domain::SpherePoints { grid } => {
            let s = a.sphere();
            let points = (0..N).map(|i| a.sample(i).map(|x| (x.p_light - s.center) / s.radius));
            Histogram::of_directions(&grid, points)
        }
        Domain::TubePoints { nu, nv, .. } => {
            let tube = a.case.tube();
            let pts = (0..N).map(|i| {
                a.sample(i)
                    .map_or(Vec2::NAN, |x| tube.param(x.p_light.as_dvec3()).0)
            });
            Histogram::of_chart(pts, nu, nv)
        }
        Domain::LineParam { bins } => {
            let (l, p) = (a.line(), a.case.ctx.p);
            let ts = (0..N).map(|i| l.sample_t(p, a.u(i).x).map_or(f64::NAN, |(t, _)| t));
            Histogram::of_line(ts, 0.0, 1.0, bins)
        }
    }
}

/// The claimed density of a sphere light's point at unit normal `q`, per unit area of the
/// unit sphere: p_ω · |cos θo| / d² · r², with the point built in f64 from the centre (the f32
/// p_light alone makes grazing |cos θo| inexact).
fn sphere_point_pdf(a: &Adapter, q: Vec3) -> f64 {
    let s = a.sphere();
    let (c, r, p) = (
        s.center.as_dvec3(),
        s.radius as f64,
        a.case.ctx.p.as_dvec3(),
    );
    let q = q.as_dvec3().normalize();
    let v = c + r * q - p;
    let hit = EmitterHit {
        p: (c + r * q).as_vec3(),
        n: q.as_vec3(),
        prim: 0,
    };
    let cos_o = q.dot(-v.normalize()).abs();
    a.pdf_at((v / v.length()).as_vec3(), Some(hit)) * cos_o * r * r / v.length_squared()
}

/// The χ² fit must pass at `alpha` and the density must integrate to one.
pub fn assert_fit_passes(case: &LightCase, alpha: f64) {
    let Some(f) = fit(case, &Mutation::None) else {
        return;
    };
    f.chi2.assert_passes(&case.name, alpha);
    let tol = case.domain.quadrature_tolerance();
    eprintln!(
        "{}: ∫ pdf = {:.6} (tolerance {tol:e})",
        case.name, f.integral
    );
    assert!(
        (f.integral - 1.0).abs() <= tol,
        "{}: ∫ pdf = {}",
        case.name,
        f.integral
    );
}

/// Checks the first [`N_CONSISTENCY`] samples one by one; `Err` names the first failure.
pub fn consistency(case: &LightCase, mutation: &Mutation) -> Result<(), String> {
    let a = Adapter { case, mutation };
    let mut missing = 0;
    for i in 0..N_CONSISTENCY {
        match a.sample(i) {
            Some(s) => check_sample(&a, &s).map_err(|e| format!("{}: {e} ({s:?})", case.name))?,
            None => missing += 1,
        }
        if let Domain::LineParam { .. } = case.domain
            && let Some((t, pdf)) = a.line_sample_t(i)
        {
            let want = a.pdf_t(t);
            if (pdf - want).abs() > 1e-9 * want {
                return Err(format!("{}: sample_t pdf {pdf} vs pdf_t {want}", case.name));
            }
        }
    }
    // Failed samples are mass the density leaves out; a few are f32 rounding at the edge.
    if missing * 1000 > N_CONSISTENCY {
        return Err(format!(
            "{}: {missing} of {N_CONSISTENCY} samples failed",
            case.name
        ));
    }
    Ok(())
}

fn ensure(ok: bool, what: impl FnOnce() -> String) -> Result<(), String> {
    if ok { Ok(()) } else { Err(what()) }
}

/// One sample: finite, of the light's kind, its pdf the claimed density of its direction, its
/// radiance the emission there, its point along its direction.
fn check_sample(a: &Adapter, s: &LightSample) -> Result<(), String> {
    let (c, light) = (&a.case.ctx, &a.case.light);
    let kind = light.kind();
    ensure(s.pdf.is_finite() && s.pdf > 0.0, || {
        "pdf not finite and > 0".into()
    })?;
    ensure((s.radiance / s.pdf).is_finite(), || {
        "weight not finite".into()
    })?;
    ensure(s.delta == kind.is_delta(), || "delta flag".into())?;
    let at_infinity = kind.is_infinite() || kind == LightKind::DeltaDirection;
    ensure(s.dist.is_infinite() == at_infinity, || "distance".into())?;
    if kind.is_delta() {
        let p = light.pdf_li(c, s.wi, None);
        return ensure(s.pdf == 1.0 && p == 0.0, || {
            format!("delta pdf 1 / pdf_li {p}")
        });
    }
    let hit = sample_hit(a.case, s)?;
    let claimed = a.pdf_at(s.wi, hit);
    ensure(
        (claimed - s.pdf as f64).abs() <= 1e-4 * s.pdf as f64,
        || format!("sample pdf {} vs pdf_li {claimed}", s.pdf),
    )?;
    let eval = match hit {
        Some(h) => light.l(&h, -s.wi),
        None => light.le(s.wi),
    };
    let scale = s.radiance.max_element().max(eval.max_element());
    ensure(
        (s.radiance - eval).abs().max_element() <= 1e-3 * scale,
        || format!("radiance {} vs emission {eval}", s.radiance),
    )?;
    if !at_infinity {
        let q = c.p.as_dvec3() + s.dist as f64 * s.wi.as_dvec3();
        let ulp = s.p_light.abs().max_element() as f64 * f32::EPSILON as f64;
        let off = (q - s.p_light.as_dvec3()).length();
        ensure(off <= 2e-6 * s.dist as f64 + 1e-5 + 4.0 * ulp, || {
            format!("p + dist·wi off the sampled point by {off}")
        })?;
    }
    Ok(())
}

/// The emitter point of a sample: the test's own intersection for meshes (which must exist),
/// the sample's own point on a sphere (area sampling reaches its far side), none at infinity.
fn sample_hit(case: &LightCase, s: &LightSample) -> Result<Option<EmitterHit>, String> {
    match &case.light {
        Light::Area(l) => {
            let h = intersect(l, case.ctx.p, s.wi).ok_or("direction misses the light")?;
            ensure((h.p - s.p_light).length() < 1e-4, || {
                "point off the hit".into()
            })?;
            Ok(Some(h))
        }
        Light::Sphere(l) => {
            let (pc, r) = (l.center.as_dvec3(), l.radius as f64);
            let ulp = pc.abs().max_element() * f32::EPSILON as f64;
            let off = ((s.p_light.as_dvec3() - pc).length() - r).abs();
            ensure(off <= 1e-5 * r + 2.0 * ulp, || {
                format!("point {off} off the sphere")
            })?;
            if l.sampling == SphereSampling::SolidAngle && !l.is_inside(case.ctx.p) {
                // The visible cap only, and the hit-free pdf agrees (unless f32 rounding of a
                // rim direction makes that ray miss).
                ensure(s.n_light.dot(-s.wi) >= -1e-3, || "far side sampled".into())?;
                let p = l.pdf_li(&case.ctx, s.wi, None) as f64;
                let rel = (p - s.pdf as f64).abs() / s.pdf as f64;
                ensure(p == 0.0 || rel < 1e-6, || format!("hit-free pdf {p}"))?;
            }
            Ok(Some(EmitterHit {
                p: s.p_light,
                n: s.n_light,
                prim: 0,
            }))
        }
        Light::Shape(ShapeLight {
            geom: Analytic::Disk(_),
            ..
        }) => {
            let h = case.hit(s.wi).ok_or("direction misses the disk")?;
            let scale = 1e-5 * (1.0 + s.p_light.abs().max_element());
            ensure((h.p - s.p_light).length() < scale, || {
                "point off the hit".into()
            })?;
            Ok(Some(h))
        }
        Light::Shape(_) => {
            // The far wall is sampled too: the sample's own point, on the tube.
            let tube = case.tube();
            let q = s.p_light.as_dvec3();
            let ((uv, r), tol) = (tube.param(q), 1e-5 * (1.0 + q.abs().max_element()));
            ensure(
                (r - tube.r).abs() <= tol && (-1e-5..=1.0 + 1e-5).contains(&uv.y),
                || format!("point off the tube (r {r}, v {})", uv.y),
            )?;
            let n = tube.normal(q).as_vec3();
            ensure((n - s.n_light).length() < 1e-4, || "normal".into())?;
            // The sample's own f32 normal, as a hit of the renderer's would carry it.
            Ok(Some(EmitterHit {
                p: s.p_light,
                n: s.n_light,
                prim: 0,
            }))
        }
        _ => Ok(None),
    }
}

/// Φ by the flux of the light's own samples through its sphere: ∮ E dA with E at points
/// facing inwards (every emitted ray crosses the sphere once), and the light's claimed Φ.
pub fn phi_estimate(case: &LightCase, mutation: &Mutation) -> Option<(Estimate, f64)> {
    let spec = case.phi?;
    let sphere = SceneSphere {
        center: spec.center,
        radius: spec.radius,
    };
    let light = &case.light;
    let area = 4.0 * PI * (spec.radius as f64).powi(2);
    let seed = case.seed ^ 0x5eed_f10f;
    let est = mc(N, |i| {
        let w = uniform_sphere(u2(seed, i));
        let c = ctx(spec.center + spec.radius * w, -w);
        let v = SampleStream::new(seed, 1, 0, i as u32).next_2d();
        let Some(s) = light.sample_li(&c, v) else {
            return 0.0;
        };
        // A sphere's far side is hidden behind its near side.
        if matches!(light, Light::Sphere(_)) && s.n_light.dot(-s.wi) <= 0.0 {
            return 0.0;
        }
        luminance(s.radiance) as f64 * s.wi.dot(c.n).max(0.0) as f64 / s.pdf as f64 * area
    });
    let k = match mutation {
        Mutation::PhiScale(k) => *k,
        _ => 1.0,
    };
    Some((est, k * light.phi(&sphere) as f64))
}

/// Whether the power check passes at `alpha`: |MC − Φ| ≤ z(α)·σ + bias·Φ.
pub fn phi_passes(case: &LightCase, mutation: &Mutation, alpha: f64) -> Option<bool> {
    let (est, phi) = phi_estimate(case, mutation)?;
    let bias = case.phi?.bias * phi.abs();
    let z = z_two_sided(alpha);
    eprintln!(
        "{}: Φ {phi:.6e} vs flux MC {:.6e} ± {:.1e} (rel {:.2e}, allowed {z:.2}σ + {bias:.1e})",
        case.name,
        est.mean,
        est.se,
        est.rel(phi)
    );
    Some(est.agrees(phi, z, bias))
}

/// Whether `check` passes for the case under `mutation` (`None`: the check does not apply).
pub fn passes(case: &LightCase, check: Check, mutation: &Mutation, alpha: f64) -> Option<bool> {
    match check {
        Check::Chi2 => fit(case, mutation).map(|f| {
            f.chi2.report(&case.name);
            f.chi2.passes(alpha)
        }),
        Check::Normalisation => integral(case, mutation).map(|i| {
            eprintln!("{}: ∫ pdf = {i:.6}", case.name);
            (i - 1.0).abs() <= case.domain.quadrature_tolerance()
        }),
        Check::Consistency => Some(match consistency(case, mutation) {
            Ok(()) => true,
            Err(e) => {
                eprintln!("{e}");
                false
            }
        }),
        Check::Phi => phi_passes(case, mutation, alpha),
    }
}

/// Šidák's family: every χ² and Φ test over the table.
pub fn family_size(cases: &[LightCase]) -> usize {
    cases.iter().map(LightCase::statistical_tests).sum()
}

/// The per-test level of the table's family.
pub fn alpha(cases: &[LightCase]) -> f64 {
    sidak_alpha(ALPHA, family_size(cases))
}

// ---------------------------------------------------------------------------------- the table

/// Every light case: the non-delta lights with each sampling strategy on a domain, the delta
/// lights for consistency and power. Built once per test binary (the shared maps are read).
pub fn table() -> &'static [LightCase] {
    static TABLE: std::sync::OnceLock<Vec<LightCase>> = std::sync::OnceLock::new();
    TABLE.get_or_init(build_table)
}

fn build_table() -> Vec<LightCase> {
    let mut t = Vec::new();
    t.extend(sphere_cases());
    t.extend(line_cases());
    t.extend(area_cases());
    t.extend(shape_cases());
    t.extend(spherical_cases());
    t.extend(env_cases());
    t.extend(real_map_cases());
    t.extend(delta_cases());
    t
}

/// A sphere light of radius `r` at distance `d` from `p` along `axis`.
fn sphere_at(p: Vec3, axis: Vec3, d: f32, r: f32, s: SphereSampling) -> SphereLight {
    SphereLight::new(p + axis * d, r, Vec3::splat(2.0), s)
}

fn sphere_cases() -> Vec<LightCase> {
    let (p, r) = (Vec3::new(0.25, -0.5, 0.125), 0.5f32);
    let c = ctx(p, Vec3::ZERO);
    let mut v = Vec::new();
    for (k, axis, seed) in [
        (1.5f32, tilted(), 11),
        (3.0, tilted(), 12),
        (100.0, Vec3::Z, 13),
        (1e4, Vec3::Z, 14),
    ] {
        let light = sphere_at(p, axis, k * r, r, SphereSampling::SolidAngle);
        // The grid covers just the cone (1 − cos θ ≤ 1 − cos θmax).
        let omc = omc_f64(1.0 / (k as f64 * k as f64));
        let grid = SphericalGrid::cone_omc(axis, omc, 16, 16);
        let mut case = LightCase::new(format!("sphere solid_angle, d = {k} r"), light, c)
            .seed(seed)
            .domain(Domain::Directions { grid, sub: 1 });
        if k == 3.0 {
            case = case.phi(p + axis * k * r, 2.5, 1e-6);
        }
        v.push(case);
    }
    for (k, seed) in [(1.5f32, 21u64), (3.0, 22), (100.0, 23)] {
        let light = sphere_at(p, tilted(), k * r, r, SphereSampling::Area);
        let grid = SphericalGrid::sphere(Vec3::new(-0.6, 0.0, 0.8), 16, 32);
        let name = format!("sphere area, d = {k} r");
        let mut case = LightCase::new(name, light, c)
            .seed(seed)
            .domain(Domain::SpherePoints { grid });
        if k == 3.0 {
            case = case.phi(p + tilted() * k * r, 2.5, 1e-6);
        }
        v.push(case);
    }
    let (center, r) = (Vec3::new(1.0, 2.0, -1.0), 0.8f32);
    let inside = ctx(center + Vec3::new(0.3, -0.2, 0.35), Vec3::ZERO);
    for (s, seed) in [
        (SphereSampling::SolidAngle, 31u64),
        (SphereSampling::Area, 32),
    ] {
        let grid = SphericalGrid::sphere(tilted(), 16, 32);
        let light = SphereLight::new(center, r, Vec3::ONE, s);
        v.push(
            LightCase::new(format!("sphere inside, {}", s.name()), light, inside)
                .seed(seed)
                .domain(Domain::Directions { grid, sub: 1 }),
        );
    }
    v
}

pub fn line_ends() -> (Vec3, Vec3) {
    (Vec3::new(-1.0, 0.5, 0.2), Vec3::new(1.0, 0.5, 0.2))
}

fn line_cases() -> Vec<LightCase> {
    let (a, b) = line_ends();
    let mid = 0.5 * (a + b);
    let inside = ctx(Vec3::new(0.3, 0.0, 0.2), Vec3::ZERO);
    let outside = ctx(Vec3::new(1.8, -0.1, 0.5), Vec3::ZERO);
    let line = |s| LineLight::new(a, b, Vec3::splat(0.5), s);
    let bins = Domain::LineParam { bins: 64 };
    vec![
        LightCase::new(
            "line uniform, foot inside",
            line(LineSampling::Uniform),
            inside,
        )
        .seed(41)
        .domain(bins)
        .phi(mid, 1.5, 1e-6),
        LightCase::new("line angle, foot inside", line(LineSampling::Angle), inside)
            .seed(42)
            .domain(bins)
            .phi(mid, 1.5, 1e-6),
        LightCase::new(
            "line angle, foot outside",
            line(LineSampling::Angle),
            outside,
        )
        .seed(43)
        .domain(bins),
    ]
}

/// A direction grid over the cone from `c.p` that holds the whole emitter.
fn cone_grid(
    light: &AreaLight,
    c: &LightSampleContext,
    n_theta: usize,
    n_phi: usize,
) -> SphericalGrid {
    let axis = (centroid(light) - c.p).normalize();
    SphericalGrid::cone(axis, cone_cos(light, c.p, axis), n_theta, n_phi)
}

fn area_case(name: &str, light: AreaLight, c: LightSampleContext, seed: u64) -> LightCase {
    let grid = cone_grid(&light, &c, 16, 32);
    LightCase::new(name, light, c)
        .seed(seed)
        .domain(Domain::Directions { grid, sub: 4 })
}

fn oblique_ctx() -> LightSampleContext {
    ctx(Vec3::new(0.7, 0.3, 0.6), -Vec3::Z)
}

fn area_cases() -> Vec<LightCase> {
    let tq = textured_quad();
    let n = tq.face_normal(0);
    let in_front = ctx(centroid(&tq) + n, -n);
    let origin = Vec3::ZERO;
    let two_sided = AreaLight::quad(
        Vec3::new(-0.5, -0.5, 0.0),
        Vec3::X,
        Vec3::Y,
        Vec3::splat(2.0),
        true,
    );
    let behind = ctx(Vec3::new(0.2, 0.1, -0.7), Vec3::Z);
    vec![
        area_case(
            "area quad, normal incidence",
            unit_quad(),
            normal_ctx(),
            111,
        ),
        area_case("area quad, grazing", unit_quad(), grazing_ctx(), 112),
        area_case(
            "area triangle, normal incidence",
            unit_triangle(),
            normal_ctx(),
            113,
        ),
        area_case(
            "area triangle, grazing",
            unit_triangle(),
            grazing_ctx(),
            114,
        ),
        area_case(
            "area unequal mesh, oblique",
            unequal_mesh(),
            oblique_ctx(),
            115,
        )
        .phi(origin, 1.0, 1e-6),
        // The texture's mean is integrated with 64 points per triangle: 0.5 %.
        area_case("area textured quad", tq, in_front, 116).phi(Vec3::new(1.2, 0.0, 1.2), 1.5, 5e-3),
        // Seen from behind, a two-sided quad emits too (and its Φ is twice a one-sided one's).
        area_case("area two-sided quad, from behind", two_sided, behind, 117)
            .phi(origin, 1.0, 1e-6),
    ]
}

/// A direction grid over the cone from `p` that holds the whole disk (its rim, 5 % wider).
fn disk_grid(l: &ShapeLight, p: Vec3) -> SphericalGrid {
    let Analytic::Disk(g) = &l.geom else {
        unreachable!()
    };
    let d = TestDisk::of(g);
    let p = p.as_dvec3();
    let axis = (d.c - p).normalize();
    let rim = (0..256).map(|k| d.rim(k as f64 * PI / 128.0));
    let c = rim
        .map(|q| (q - p).normalize().dot(axis))
        .fold(1.0, f64::min);
    SphericalGrid::cone(axis.as_vec3(), (c.acos() * 1.05).min(PI).cos(), 16, 32)
}

fn disk_case(name: &str, l: ShapeLight, c: LightSampleContext, seed: u64) -> LightCase {
    let grid = disk_grid(&l, c.p);
    LightCase::new(name, l, c)
        .seed(seed)
        .domain(Domain::Directions { grid, sub: 4 })
}

/// Disk and cylinder lights (Mitsuba's analytic shapes): disks round and elliptic, seen
/// squarely, at grazing incidence and from behind; cylinders from inside (every direction
/// meets the wall once) and from outside (points, the far wall included).
fn shape_cases() -> Vec<LightCase> {
    let round = disk_light(Vec3::ZERO, 0.5 * Vec3::X, 0.5 * Vec3::Y, false, false);
    let (a, b) = (Vec3::new(0.6, 0.2, 0.0), Vec3::new(-0.1, 0.3, 0.25));
    let ellipse = disk_light(Vec3::new(0.2, -0.1, 0.3), a, b, false, false);
    let n = a.cross(b).normalize();
    let grazing = ctx(
        Vec3::new(0.2, -0.1, 0.3) + 2.0 * a.normalize() + 0.05 * n,
        -n,
    );
    let two_sided = disk_light(Vec3::ZERO, 0.5 * Vec3::X, 0.5 * Vec3::Y, true, true);
    let behind = ctx(Vec3::new(0.2, 0.1, 0.7), -Vec3::Z);
    let (p0, p1) = (Vec3::new(0.1, -0.4, 0.2), Vec3::new(-0.2, 0.8, 0.5));
    let inside = ctx(
        0.4 * p0 + 0.6 * p1 + Vec3::new(0.05, 0.0, -0.08),
        Vec3::ZERO,
    );
    let outside = ctx(Vec3::new(1.3, 0.4, -0.6), Vec3::ZERO);
    let mid = 0.5 * (p0 + p1);
    vec![
        disk_case("shape disk, normal incidence", round, normal_ctx(), 121).phi(
            Vec3::ZERO,
            1.0,
            1e-6,
        ),
        disk_case("shape elliptic disk, grazing", ellipse, grazing, 122),
        // Flipped and two-sided, seen from the side its normal now leaves.
        disk_case(
            "shape two-sided flipped disk, from behind",
            two_sided,
            behind,
            123,
        )
        .phi(Vec3::ZERO, 1.0, 1e-6),
        LightCase::new(
            "shape flipped cylinder, from inside",
            tube_light(p0, p1, 0.3, true),
            inside,
        )
        .seed(124)
        .domain(Domain::Directions {
            grid: SphericalGrid::sphere((p1 - p0).normalize(), 16, 32),
            sub: 4,
        }),
        LightCase::new(
            "shape cylinder, from outside",
            tube_light(p0, p1, 0.3, false),
            outside,
        )
        .seed(125)
        .domain(Domain::TubePoints {
            nu: 16,
            nv: 8,
            sub: 4,
        })
        .phi(mid, 1.2, 1e-6),
    ]
}

fn spherical(l: AreaLight) -> AreaLight {
    l.with_sampling(AreaSampling::Spherical)
}

fn spherical_cases() -> Vec<LightCase> {
    let no_normal = |c: LightSampleContext| ctx(c.p, Vec3::ZERO);
    let (q, t) = (spherical(unit_quad()), spherical(unit_triangle()));
    let (s, m) = (spherical(slanted_quad()), spherical(unequal_mesh()));
    let c = ctx(Vec3::new(0.7, 0.3, 0.4), -Vec3::Z);
    let cases = [
        ("spherical rectangle, near, warped", &q, near_ctx(), 211),
        (
            "spherical rectangle, near, no normal",
            &q,
            no_normal(near_ctx()),
            212,
        ),
        (
            "spherical rectangle, grazing, warped",
            &q,
            grazing_ctx(),
            213,
        ),
        (
            "spherical rectangle, tilted receiver",
            &q,
            tilted_ctx(),
            214,
        ),
        ("spherical triangle, near, warped", &t, near_ctx(), 215),
        (
            "spherical triangle, near, no normal",
            &t,
            no_normal(near_ctx()),
            216,
        ),
        ("spherical triangle, tilted receiver", &t, tilted_ctx(), 217),
        (
            "spherical parallelogram as two triangles",
            &s,
            tilted_ctx(),
            218,
        ),
        ("spherical unequal mesh", &m, c, 219),
    ];
    let mut v: Vec<LightCase> = cases
        .into_iter()
        .map(|(name, l, c, seed)| area_case(name, l.clone(), c, seed))
        .collect();
    v[3] = v[3].clone().phi(Vec3::ZERO, 1.0, 1e-6);
    v
}

/// Poles on the map's poles: the density's 1/sin θ is then confined to the polar rows.
fn env_grid() -> SphericalGrid {
    SphericalGrid::sphere(Vec3::new(0.2, 1.0, 0.3), 24, 48)
}

fn env_cases() -> Vec<LightCase> {
    let c0 = ctx(Vec3::ZERO, Vec3::ZERO);
    let mut v = Vec::new();
    for (k, sampling) in MAP_STRATEGIES.into_iter().enumerate() {
        let s = sampling.name();
        let seed = 61 + 10 * k as u64;
        let chart = |nu, nv, sub| Domain::Chart { nu, nv, sub };
        let flat = image(8, 4, |_, _| [1.0; 3]);
        let mut gradient = LightCase::new(
            format!("env {s}, gradient (chart 32×16)"),
            env(gradient_map(), sampling),
            c0,
        )
        .seed(seed + 3)
        .domain(chart(32, 16, 2));
        let mut t32 = LightCase::new(
            format!("env {s}, 3×2 map (chart 3×2)"),
            env(three_by_two(), sampling),
            c0,
        )
        .seed(seed + 2)
        .domain(chart(3, 2, 4));
        if sampling == EnvSampling::Importance {
            // The texel sum ignores bilinear filtering (O(1/h²)): 1 %.
            gradient = gradient.phi(Vec3::ZERO, 3.0, 1e-2);
            t32 = t32.phi(Vec3::ZERO, 3.0, 1e-2);
        }
        v.extend([
            LightCase::new(
                format!("env {s}, hot texel (chart 8×4)"),
                env(hot_texel_map(), sampling),
                c0,
            )
            .seed(seed)
            .domain(chart(8, 4, 4)),
            LightCase::new(
                format!("env {s}, constant image (chart 8×4)"),
                env(flat, sampling),
                c0,
            )
            .seed(seed + 1)
            .domain(chart(8, 4, 4)),
            t32,
            gradient,
        ]);
        let dirs = Domain::EnvDirections {
            grid: env_grid(),
            fu: 3072,
            fv: 1536,
        };
        v.push(
            LightCase::new(
                format!("env {s}, gradient, directions"),
                env(gradient_map(), sampling),
                c0,
            )
            .seed(171 + k as u64)
            .domain(dirs),
        );
        v.push(
            LightCase::new(
                format!("env {s}, hot texel, directions"),
                env(hot_texel_map(), sampling),
                c0,
            )
            .seed(181 + k as u64)
            .domain(dirs),
        );
    }
    v.extend(smooth_env_cases());
    v.extend(product_env_cases());
    v
}

/// The cosine product, plain and compensated, at a receiver with a tilted normal (the
/// product's factor depends on it; with no normal it is the warp, tested above).
fn product_env_cases() -> Vec<LightCase> {
    let cn = ctx(Vec3::ZERO, tilted());
    let dirs = Domain::EnvDirections {
        grid: env_grid(),
        fu: 3072,
        fv: 1536,
    };
    let mut v = Vec::new();
    for (k, compensated) in [false, true].into_iter().enumerate() {
        let sampling = EnvSampling::Product { compensated };
        let s = sampling.name();
        let seed = 451 + 10 * k as u64;
        v.extend([
            LightCase::new(
                format!("env {s}, gradient (chart 32×16), tilted receiver"),
                env(gradient_map(), sampling),
                cn,
            )
            .seed(seed)
            .domain(Domain::Chart {
                nu: 32,
                nv: 16,
                sub: 2,
            }),
            LightCase::new(
                format!("env {s}, hot texel (chart 8×4), tilted receiver"),
                env(hot_texel_map(), sampling),
                cn,
            )
            .seed(seed + 1)
            .domain(Domain::Chart {
                nu: 8,
                nv: 4,
                sub: 4,
            }),
            LightCase::new(
                format!("env {s}, gradient, directions, tilted receiver"),
                env(gradient_map(), sampling),
                cn,
            )
            .seed(seed + 2)
            .domain(dirs),
        ]);
    }
    v
}

/// The environment strategies that ignore the map: uniform, and cosine about the receiver.
fn smooth_env_cases() -> Vec<LightCase> {
    let c0 = ctx(Vec3::ZERO, Vec3::ZERO);
    let n = Vec3::new(0.3, -0.6, 0.7).normalize();
    let cn = ctx(Vec3::ZERO, n);
    let sphere = Domain::Directions {
        grid: env_grid(),
        sub: 1,
    };
    let hemi = Domain::Directions {
        grid: SphericalGrid::hemisphere(n, 16, 32),
        sub: 1,
    };
    let constant = |s| ConstantEnv::new(Vec3::new(0.5, 1.0, 2.0), s);
    vec![
        LightCase::new(
            "env uniform, gradient, directions",
            env(gradient_map(), EnvSampling::Uniform),
            c0,
        )
        .seed(401)
        .domain(sphere),
        LightCase::new(
            "env cosine, gradient, directions",
            env(gradient_map(), EnvSampling::Cosine),
            cn,
        )
        .seed(402)
        .domain(hemi),
        LightCase::new("constant env uniform", constant(EnvSampling::Uniform), cn)
            .seed(403)
            .domain(Domain::Directions {
                grid: SphericalGrid::sphere(n, 16, 32),
                sub: 1,
            })
            .phi(Vec3::ZERO, 3.0, 1e-6),
        LightCase::new("constant env cosine", constant(EnvSampling::Cosine), cn)
            .seed(404)
            .domain(hemi)
            .phi(Vec3::ZERO, 3.0, 1e-6),
    ]
}

/// The shared maps (when present) with each importance strategy, on a 64 × 32 chart whose
/// cells the sampler's table cells (or, for a warp, half texels) tile: pisa.hdr is soft,
/// sunset.exr a sun of ~3000 next to texels of ~1 (and negatives).
fn real_map_cases() -> Vec<LightCase> {
    let Some(pisa) = shared_map() else {
        return Vec::new();
    };
    let ts = luz::image::TextureSystem::new().unwrap();
    let c = ctx(Vec3::ZERO, Vec3::ZERO);
    let mut v = Vec::new();
    for (k, path) in [pisa.clone(), pisa.with_file_name("sunset.exr")]
        .iter()
        .enumerate()
    {
        let file = path.file_name().unwrap().to_string_lossy().into_owned();
        let img = luz::image::read_image_rgb(path).unwrap();
        // The product with a receiver's normal (sunset's sun sits low: its factor matters).
        let product = EnvSampling::Product { compensated: true };
        for (j, sampling) in MAP_STRATEGIES.into_iter().chain([product]).enumerate() {
            let c = if sampling == product {
                ctx(Vec3::ZERO, tilted())
            } else {
                c
            };
            let l = EnvMap::from_file(
                &ts,
                path,
                glam::Mat3::IDENTITY,
                1.0,
                sampling,
                EnvTable::default(),
            )
            .unwrap();
            let (tw, th) = sampler_resolution(&l, (img.width, img.height));
            let (nu, nv) = (64, 32);
            assert!(tw % nu == 0 && th % nv == 0, "{file}: grid {tw}×{th}");
            let tw = if l.warp().is_some() { 2 * tw } else { tw };
            let seed = 501 + 10 * k as u64 + j as u64;
            let name = format!("env {file} {} (chart 64×32)", sampling.name());
            v.push(LightCase::new(name, l, c).seed(seed).domain(Domain::Chart {
                nu,
                nv,
                sub: tw / nu,
            }));
        }
    }
    v
}

/// Mitsuba's `checkerboard` of two colours with `to_uv` = scale(su, sv).
fn checkerboard_texture(c0: [f32; 3], c1: [f32; 3], su: f32, sv: f32) -> luz::materials::Texture {
    use luz::materials::textures::Checkerboard;
    luz::materials::Texture::Checkerboard(Arc::new(Checkerboard {
        color0: luz::materials::Texture::Constant(Vec3::from(c0)),
        color1: luz::materials::Texture::Constant(Vec3::from(c1)),
        to_uv: glam::Affine2::from_scale(glam::Vec2::new(su, sv)),
    }))
}

fn delta_cases() -> Vec<LightCase> {
    let below = ctx(Vec3::new(1.2, -1.0, 1.1), Vec3::Y);
    let mut v = Vec::new();
    for (end, start) in [(30.0f32, 25.0f32), (60.0, 10.0), (20.0, 20.0)] {
        let spot = SpotLight::new(
            Vec3::ONE,
            Vec3::new(0.2, -1.0, 0.1),
            Vec3::splat(3.0),
            end,
            start,
        );
        v.push(
            LightCase::new(format!("spot {end}°, start {start}°"), spot, below)
                .seed(600 + end as u64)
                .phi(Vec3::ONE, 2.0, 1e-6),
        );
    }
    // Mitsuba's linear ramp (closed-form Φ), and with a projected checkerboard (Φ by the
    // light's own quadrature: its bias bound covers the midpoint rule at the checks' edges).
    for (k, (end, start)) in [(40.0f32, 14.0f32), (25.0, 25.0)].into_iter().enumerate() {
        let spot = SpotLight::new(
            Vec3::ONE,
            Vec3::new(0.2, -1.0, 0.1),
            Vec3::splat(3.0),
            end,
            start,
        )
        .with_falloff(SpotFalloff::Linear);
        v.push(
            LightCase::new(
                format!("spot linear {end}°, start {start}°"),
                spot.clone(),
                below,
            )
            .seed(671 + 2 * k as u64)
            .phi(Vec3::ONE, 2.0, 1e-6),
        );
        let checks = checkerboard_texture([1.0, 0.8, 0.2], [0.1, 0.3, 0.9], 2.3, 1.7);
        let textured = spot.with_texture(checks, Vec3::Z).unwrap();
        v.push(
            LightCase::new(format!("spot linear {end}°, checkerboard"), textured, below)
                .seed(672 + 2 * k as u64)
                .phi(Vec3::ONE, 2.0, 5e-3),
        );
    }
    // Projectors: a constant image (Φ exact) and a checkerboard (Φ by the light's midpoint rule).
    for (k, (tex, bias)) in [
        (
            luz::materials::Texture::Constant(Vec3::new(1.0, 0.5, 0.25)),
            1e-5,
        ),
        (
            checkerboard_texture([1.0, 0.8, 0.2], [0.1, 0.3, 0.9], 2.3, 1.7),
            5e-3,
        ),
    ]
    .into_iter()
    .enumerate()
    {
        let pj = ProjectorLight::new(
            Vec3::ONE,
            Vec3::new(0.2, -1.0, 0.1),
            Vec3::Z,
            tex,
            1.5,
            50.0,
        )
        .unwrap();
        v.push(
            LightCase::new(
                format!("projector {}", ["constant", "checkerboard"][k]),
                pj,
                below,
            )
            .seed(681 + k as u64)
            .phi(Vec3::ONE, 2.0, bias),
        );
    }
    let dl = DirectionalLight::new(Vec3::new(0.3, -1.0, 0.2), Vec3::splat(2.0));
    let p = ctx(Vec3::new(0.5, 0.2, 0.1), Vec3::Y);
    v.push(
        LightCase::new("directional", dl, p)
            .seed(701)
            .phi(Vec3::ZERO, 3.0, 1e-6),
    );
    let pl = PointLight::new(Vec3::ZERO, Vec3::splat(1.5));
    v.push(
        LightCase::new("point", pl, p)
            .seed(702)
            .phi(Vec3::ZERO, 1.0, 1e-6),
    );
    // Nearest-texel lookups on an equal-area map: Φ = 4π I · (texel mean) exactly.
    let profile = Arc::new(image(8, 8, |x, y| {
        [
            0.1 + 0.3 * x as f32,
            0.2 + 0.1 * y as f32,
            ((x * y) % 5) as f32 * 0.4,
        ]
    }));
    let gl = GoniometricLight::new(
        Vec3::new(0.0, 1.0, 0.0),
        glam::Mat3::IDENTITY,
        Vec3::ONE,
        profile,
    );
    v.push(
        LightCase::new("goniometric", gl, p)
            .seed(703)
            .phi(Vec3::new(0.0, 1.0, 0.0), 1.0, 1e-6),
    );
    v
}

// ---------------------------------------------------------------------------------- mutants

/// A planted defect: the case named `case` seen through `mutation` must fail `check`.
pub struct Mutant {
    pub name: &'static str,
    pub case: &'static str,
    pub check: Check,
    pub mutation: Mutation,
}

fn mutant(name: &'static str, case: &'static str, check: Check, mutation: Mutation) -> Mutant {
    Mutant {
        name,
        case,
        check,
        mutation,
    }
}

/// The table's planted mutants; every check has at least one.
pub fn mutants() -> Vec<Mutant> {
    let mut v = chi2_mutants();
    v.extend(normalisation_consistency_and_phi_mutants());
    v
}

/// Broken samplers and densities that the χ² fit must reject.
#[rustfmt::skip] // one mutant per row
fn chi2_mutants() -> Vec<Mutant> {
    use Check::Chi2;
    vec![
        mutant("sphere pdf × 1.05", "sphere solid_angle, d = 3 r", Chi2, Mutation::PdfScale(1.05)),
        mutant("naive f32 1 − cos θmax", "sphere solid_angle, d = 10000 r", Chi2, naive_cone()),
        mutant("line angle pdf without h/r²", "line angle, foot inside", Chi2, line_without_jacobian()),
        mutant("area pdf × 1.05", "area quad, normal incidence", Chi2, Mutation::PdfScale(1.05)),
        mutant("area uniform triangle choice", "area unequal mesh, oblique", Chi2, uniform_triangle_choice()),
        mutant("disk pdf × 1.05", "shape elliptic disk, grazing", Chi2, Mutation::PdfScale(1.05)),
        mutant("disk sampled in a circle", "shape elliptic disk, grazing", Chi2, disk_as_circle()),
        mutant("cylinder pdf × 1.05", "shape cylinder, from outside", Chi2, Mutation::PdfScale(1.05)),
        mutant("rectangle pdf × 1.05", "spherical rectangle, near, warped", Chi2, Mutation::PdfScale(1.05)),
        mutant("rectangle pdf without the bilinear warp", "spherical rectangle, tilted receiver", Chi2, pdf_without_warp()),
        mutant("triangle warp with swapped corners", "spherical triangle, tilted receiver", Chi2, swapped_corners()),
        mutant("env pdf without sin θ", "env warp, gradient, directions", Chi2, without_sin_theta()),
        mutant("warp without the half-texel shift", "env warp, hot texel (chart 8×4)", Chi2, without_half_texel()),
        mutant("compensated samples, plain density", "env compensated, gradient (chart 32×16)", Chi2, env_density(EnvSampling::Importance)),
        mutant("plain samples, compensated density", "env warp, gradient (chart 32×16)", Chi2, env_density(EnvSampling::Compensated)),
        mutant("product samples, warp density", "env product, gradient (chart 32×16), tilted receiver", Chi2, env_density(EnvSampling::Importance)),
        mutant("product density of the opposite normal", "env product, gradient, directions, tilted receiver", Chi2, product_density_of(-tilted())),
    ]
}

/// Densities that do not integrate to one, samples whose pdf or radiance is not the light's,
/// and powers that are not the flux.
#[rustfmt::skip] // one mutant per row
fn normalisation_consistency_and_phi_mutants() -> Vec<Mutant> {
    use Check::*;
    vec![
        mutant("area pdf × 1.05", "area triangle, grazing", Normalisation, Mutation::PdfScale(1.05)),
        mutant("table pdf × 1.001", "env table, gradient (chart 32×16)", Normalisation, Mutation::PdfScale(1.001)),
        mutant("line pdf × 1.001", "line uniform, foot inside", Normalisation, Mutation::PdfScale(1.001)),
        mutant("sphere pdf × 1.001", "sphere solid_angle, d = 1.5 r", Consistency, Mutation::PdfScale(1.001)),
        mutant("textured radiance × 1.01", "area textured quad", Consistency, Mutation::RadianceScale(1.01)),
        mutant("env radiance × 1.01", "env compensated, gradient, directions", Consistency, Mutation::RadianceScale(1.01)),
        mutant("spot Φ × 1.05", "spot 30°, start 25°", Phi, Mutation::PhiScale(1.05)),
        mutant("env Φ × 1.05", "env warp, gradient (chart 32×16)", Phi, Mutation::PhiScale(1.05)),
        mutant("area Φ × 1.02", "area unequal mesh, oblique", Phi, Mutation::PhiScale(1.02)),
        mutant("cylinder pdf × 1.001", "shape cylinder, from outside", Normalisation, Mutation::PdfScale(1.001)),
        mutant("disk pdf × 1.001", "shape disk, normal incidence", Consistency, Mutation::PdfScale(1.001)),
        mutant("cylinder radiance × 1.01", "shape cylinder, from outside", Consistency, Mutation::RadianceScale(1.01)),
        mutant("disk Φ × 1.02", "shape two-sided flipped disk, from behind", Phi, Mutation::PhiScale(1.02)),
    ]
}

/// 1 − √(1 − sin²θmax) in f32 with sin²θmax = 1e-8: 1 − 1e-8 rounds to 1, so the naive cone
/// is empty (1 − cos θmax = 0, pdf = ∞) and every sample sits on the axis.
fn naive_cone() -> Mutation {
    let sin2 = 1.0f32 / (1e4 * 1e4);
    let naive = 1.0 - (1.0 - sin2).sqrt();
    let frame = Frame::from_normal(Vec3::Z);
    Mutation::Sampler(Arc::new(move |u| {
        Some(frame.to_world(uniform_cone_stable(u, naive).dir))
    }))
}

/// The angle sampler's density with the h/r² factor dropped: p_len = 1/(θ₁ − θ₀).
fn line_without_jacobian() -> Mutation {
    let (len, foot, h) = (2.0f64, 1.3f64, 0.5f64);
    let (t0, t1) = ((-foot).atan2(h), (len - foot).atan2(h));
    Mutation::LinePdf(Arc::new(move |_| len / (t1 - t0)))
}

/// Triangles chosen uniformly, while the area-weighted pdf is claimed.
fn uniform_triangle_choice() -> Mutation {
    let m = unequal_mesh();
    let p = oblique_ctx().p;
    Mutation::Sampler(Arc::new(move |u| {
        let n_tri = m.mesh().indices().len();
        let k = ((u.x * n_tri as f32) as usize).min(n_tri - 1);
        let ur = u.x * n_tri as f32 - k as f32;
        let [a, b, cc] = m.mesh().triangle(k as u32);
        let bb = uniform_triangle(Vec2::new(ur, u.y));
        Some((a * bb.0 + b * bb.1 + cc * bb.2 - p).normalize())
    }))
}

/// The elliptic disk's points sampled as if it were round (radius |a|, in its plane), while
/// the ellipse's density is claimed.
fn disk_as_circle() -> Mutation {
    let (c, a, b) = (
        Vec3::new(0.2, -0.1, 0.3),
        Vec3::new(0.6, 0.2, 0.0),
        Vec3::new(-0.1, 0.3, 0.25),
    );
    let n = a.cross(b).normalize();
    let b_round = n.cross(a);
    let a_len = a.length();
    let p = (c + 2.0 * a.normalize() + 0.05 * n).as_dvec3();
    Mutation::Sampler(Arc::new(move |u| {
        let q = luz::sampling::warp::concentric_disk(u);
        let x = c + a * q.x + b_round.normalize() * a_len * q.y;
        Some((x.as_dvec3() - p).normalize().as_vec3())
    }))
}

/// Samples warped by the receiver's cosine; the claimed density is the unwarped 1/Ω.
fn pdf_without_warp() -> Mutation {
    let q = spherical(unit_quad());
    let plain = ctx(tilted_ctx().p, Vec3::ZERO);
    Mutation::Pdf(Arc::new(move |d| area_pdf(&q, &plain, d)))
}

/// Arvo's map after a bilinear warp whose weights sit on the wrong corners (a at b's).
fn swapped_corners() -> Mutation {
    use luz::sampling::spherical::{sample_bilinear, sample_spherical_triangle};
    let t = unit_triangle();
    let c = tilted_ctx();
    let v = t.mesh().triangle(0).map(|x| x.as_dvec3());
    let (p, n) = (c.p.as_dvec3(), c.n.as_dvec3());
    let cos = |q: glam::DVec3| n.dot((q - p).normalize()).abs().max(0.01);
    let wrong = [cos(v[0]), cos(v[0]), cos(v[1]), cos(v[2])];
    Mutation::Sampler(Arc::new(move |u| {
        let up = sample_bilinear(u.as_dvec2(), &wrong);
        sample_spherical_triangle(&v, p, up).map(|(w, _)| w.as_vec3())
    }))
}

fn without_sin_theta() -> Mutation {
    let g = env(gradient_map(), EnvSampling::Importance);
    let c0 = ctx(Vec3::ZERO, Vec3::ZERO);
    Mutation::Pdf(Arc::new(move |d| {
        let l = g.to_local(d);
        g.pdf_li(&c0, d, None) as f64 * ((l.x * l.x + l.z * l.z) as f64).sqrt()
    }))
}

/// The density of a warp without the half-texel column shift (vertex x at u = x/w instead of
/// the texel centre).
fn without_half_texel() -> Mutation {
    use luz::lights::envmap::{dir_to_uv, uv_to_dir};
    let hot = env(hot_texel_map(), EnvSampling::Importance);
    let c0 = ctx(Vec3::ZERO, Vec3::ZERO);
    Mutation::Pdf(Arc::new(move |d| {
        let uv = dir_to_uv(hot.to_local(d));
        let u = (uv.x + 0.5 / 8.0).rem_euclid(1.0);
        let d2 = hot.to_world(uv_to_dir(Vec2::new(u, uv.y)));
        hot.pdf_li(&c0, d2, None) as f64
    }))
}

/// The gradient map's product density for another receiver normal than the case's.
fn product_density_of(n: Vec3) -> Mutation {
    let g = env(gradient_map(), EnvSampling::Product { compensated: false });
    let c = ctx(Vec3::ZERO, n);
    Mutation::Pdf(Arc::new(move |d| g.pdf_li(&c, d, None) as f64))
}

/// The gradient map's density under another strategy.
fn env_density(sampling: EnvSampling) -> Mutation {
    let other = env(gradient_map(), sampling);
    let c0 = ctx(Vec3::ZERO, Vec3::ZERO);
    Mutation::Pdf(Arc::new(move |d| other.pdf_li(&c0, d, None) as f64))
}
