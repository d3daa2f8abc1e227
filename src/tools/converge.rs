//! Convergence measurements: render each variant (a set of render flags) with K independent
//! seeds, and at geometrically spaced checkpoints (by samples per pixel or by wall time)
//! measure the running image's error against a reference.
//!
//! The figure reported for a variant at a time t (or a sample count) is the mean over seeds of
//! the relMSE at t with its standard deviation (Celarek et al. 2019): each seed's curve is
//! interpolated log-log at t, since seeds reach their checkpoints at different times.
//!
//! Time is render time: the time spent measuring the error at checkpoints is subtracted.

use std::fmt::Write as _;
use std::path::Path;
use std::time::Instant;

use anyhow::{Context, Result, bail};

use crate::output::RgbImage;
use crate::render::target::{Target, render_to_target};
use crate::render::{Control, RenderSettings, render_with};
use crate::scene::Scene;
use crate::tools::diff::{self, Accumulator, Metrics};

/// One render configuration to measure.
pub struct Variant {
    pub name: String,
    pub scene: Scene,
    /// The render settings (seed: the first of the K seeds; `spp`: an upper bound under a time
    /// budget).
    pub settings: RenderSettings,
}

/// When each run stops.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Budget {
    /// Wall-clock seconds of rendering (each run stops at the first pass past it).
    Seconds(f64),
    /// Samples per pixel.
    Spp(u32),
}

#[derive(Clone, Debug)]
pub struct Options {
    pub budget: Budget,
    /// Independent runs per variant, seeds `settings.seed + 0 .. + seeds`.
    pub seeds: u32,
    /// ε of relMSE and MAPE.
    pub epsilon: f64,
    /// Ratio between successive checkpoints (> 1).
    pub ratio: f64,
    pub target_relmse: Option<f64>,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            budget: Budget::Spp(64),
            seeds: 4,
            epsilon: diff::DEFAULT_EPSILON,
            ratio: std::f64::consts::SQRT_2,
            target_relmse: None,
        }
    }
}

/// One row of `convergence.csv`.
#[derive(Clone, Debug, PartialEq)]
pub struct Checkpoint {
    pub strategy: String,
    pub seed: u64,
    pub spp: u32,
    pub seconds: f64,
    pub mse: f64,
    pub relmse: f64,
    pub mape: f64,
}

pub const CSV_HEADER: &str = "strategy,seed,spp,seconds,mse,relmse,mape";

/// Splits `NAME=FLAGS` (as given to `--variant`) into the name and the shell-split flags.
pub fn parse_variant_spec(spec: &str) -> Result<(String, Vec<String>)> {
    let Some((name, flags)) = spec.split_once('=') else {
        bail!("--variant {spec:?}: expected NAME='RENDER FLAGS'");
    };
    let name = name.trim();
    if name.is_empty()
        || !name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || "_-.+".contains(c))
    {
        bail!("--variant {spec:?}: the name must be non-empty letters, digits or _-.+");
    }
    let Some(flags) = shlex::split(flags) else {
        bail!("--variant {spec:?}: unbalanced quotes in the flags");
    };
    Ok((name.to_string(), flags))
}

/// The `[x0, y0, x1, y1)` window of `img`.
pub fn crop_image(img: &RgbImage, [x0, y0, x1, y1]: [u32; 4]) -> RgbImage {
    let (x0, y0, x1, y1) = (x0 as usize, y0 as usize, x1 as usize, y1 as usize);
    let mut pixels = Vec::with_capacity((x1 - x0) * (y1 - y0));
    for y in y0..y1 {
        pixels.extend_from_slice(&img.pixels[y * img.width + x0..y * img.width + x1]);
    }
    RgbImage {
        width: x1 - x0,
        height: y1 - y0,
        pixels,
    }
}

fn film_metrics(film: &crate::film::Film, reference: &RgbImage, epsilon: f64) -> Metrics {
    let mut acc = Accumulator::new(epsilon);
    for (i, r) in reference.pixels.iter().enumerate() {
        acc.add(film.mean(i).to_array(), r.map(f64::from));
    }
    acc.finish()
}

/// Renders every variant with every seed and returns all checkpoints, in order (variant, seed,
/// time). `on_checkpoint` sees each as it is measured.
pub fn run(
    variants: &[Variant],
    reference: &RgbImage,
    opts: &Options,
    on_checkpoint: &mut dyn FnMut(&Checkpoint),
) -> Result<Vec<Checkpoint>> {
    if opts.seeds == 0 {
        bail!("--seeds must be at least 1");
    }
    if opts.ratio <= 1.0 {
        bail!("the checkpoint ratio must be > 1");
    }
    let mut all = Vec::new();
    for v in variants {
        let (w, h) = (v.scene.camera.width, v.scene.camera.height);
        let reference = match v.settings.crop {
            Some(c) if (reference.width, reference.height) == (w as usize, h as usize) => {
                crop_image(reference, c)
            }
            _ => reference.clone(),
        };
        let [cx0, cy0, cx1, cy1] = v.settings.crop.unwrap_or([0, 0, w, h]);
        if (reference.width, reference.height) != ((cx1 - cx0) as usize, (cy1 - cy0) as usize) {
            bail!(
                "variant {}: the render is {}×{}, the reference {}×{}",
                v.name,
                cx1 - cx0,
                cy1 - cy0,
                reference.width,
                reference.height
            );
        }
        for k in 0..opts.seeds {
            let mut s = v.settings.clone();
            s.seed = v.settings.seed.wrapping_add(k as u64);
            s.pass_spp = 1;
            s.progress = false;
            s.time_limit = None;
            if let Budget::Spp(n) = opts.budget {
                s.spp = n;
            }
            let mut points: Vec<Checkpoint> = Vec::new();
            let mut overhead = 0.0;
            let mut next_spp = 1.0f64;
            let mut next_t = 0.0f64;
            let mut measure = |spp: u32, seconds: f64, film: &crate::film::Film| {
                let m = film_metrics(film, &reference, opts.epsilon);
                let c = Checkpoint {
                    strategy: v.name.clone(),
                    seed: s.seed,
                    spp,
                    seconds,
                    mse: m.mse,
                    relmse: m.relmse,
                    mape: m.mape,
                };
                on_checkpoint(&c);
                c
            };
            let result = render_with(&v.scene, &s, None, &mut |p| {
                let t = p.seconds - overhead;
                let last = match opts.budget {
                    Budget::Spp(n) => p.spp_done >= n,
                    Budget::Seconds(limit) => t >= limit,
                };
                let due = match opts.budget {
                    Budget::Spp(_) => p.spp_done as f64 >= next_spp,
                    Budget::Seconds(_) => t >= next_t,
                };
                if due || last {
                    let t0 = Instant::now();
                    points.push(measure(p.spp_done, t, &p.film()));
                    next_spp = (next_spp * opts.ratio).max(p.spp_done as f64 + 1.0);
                    next_t = t * opts.ratio;
                    overhead += t0.elapsed().as_secs_f64();
                }
                if last {
                    Control::Stop
                } else {
                    Control::Continue
                }
            })
            .with_context(|| format!("rendering variant {} seed {}", v.name, s.seed))?;
            // Stopped by its spp cap before the time budget: measure the end too.
            if points.last().is_none_or(|c| c.spp != result.spp) && result.spp > 0 {
                let c = measure(result.spp, result.seconds - overhead, &result.film);
                points.push(c);
            }
            all.extend(points);
        }
    }
    Ok(all)
}

pub fn write_csv(path: &Path, rows: &[Checkpoint]) -> Result<()> {
    let mut text = String::from(CSV_HEADER);
    text.push('\n');
    for r in rows {
        writeln!(
            text,
            "{},{},{},{:.6},{:.6e},{:.6e},{:.6e}",
            r.strategy, r.seed, r.spp, r.seconds, r.mse, r.relmse, r.mape
        )?;
    }
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir)?;
    }
    std::fs::write(path, text).with_context(|| format!("writing {}", path.display()))
}

/// Reads back a `convergence.csv` (to replot or summarise without rendering again).
pub fn read_csv(path: &Path) -> Result<Vec<Checkpoint>> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
    let mut lines = text.lines();
    if lines.next() != Some(CSV_HEADER) {
        bail!("{}: the header is not {CSV_HEADER}", path.display());
    }
    lines
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty())
        .map(|(i, l)| {
            let f: Vec<&str> = l.split(',').collect();
            if f.len() != 7 {
                bail!("{} line {}: expected 7 fields", path.display(), i + 2);
            }
            Ok(Checkpoint {
                strategy: f[0].to_string(),
                seed: f[1].parse()?,
                spp: f[2].parse()?,
                seconds: f[3].parse()?,
                mse: f[4].parse()?,
                relmse: f[5].parse()?,
                mape: f[6].parse()?,
            })
        })
        .collect()
}

/// The abscissa of a curve.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Axis {
    Seconds,
    Spp,
}

fn x_of(c: &Checkpoint, axis: Axis) -> f64 {
    match axis {
        Axis::Seconds => c.seconds,
        Axis::Spp => c.spp as f64,
    }
}

/// Strategy names in order of first appearance.
pub fn strategies(rows: &[Checkpoint]) -> Vec<String> {
    let mut out: Vec<String> = Vec::new();
    for r in rows {
        if !out.contains(&r.strategy) {
            out.push(r.strategy.clone());
        }
    }
    out
}

/// Each seed's (x, relMSE) series of one strategy, sorted by x (x > 0 only).
fn series(rows: &[Checkpoint], strategy: &str, axis: Axis) -> Vec<Vec<(f64, f64)>> {
    let mut seeds: Vec<u64> = Vec::new();
    for r in rows.iter().filter(|r| r.strategy == strategy) {
        if !seeds.contains(&r.seed) {
            seeds.push(r.seed);
        }
    }
    seeds
        .iter()
        .map(|&s| {
            let mut v: Vec<(f64, f64)> = rows
                .iter()
                .filter(|r| r.strategy == strategy && r.seed == s)
                .map(|r| (x_of(r, axis), r.relmse))
                .filter(|(x, e)| *x > 0.0 && e.is_finite())
                .collect();
            v.sort_by(|a, b| a.0.total_cmp(&b.0));
            v
        })
        .filter(|v| !v.is_empty())
        .collect()
}

/// The series' value at `x`, interpolated linearly in log x and log y (clamped at the ends).
pub fn interp_loglog(s: &[(f64, f64)], x: f64) -> f64 {
    if x <= s[0].0 {
        return s[0].1;
    }
    let last = s[s.len() - 1];
    if x >= last.0 {
        return last.1;
    }
    let i = s.partition_point(|p| p.0 <= x);
    let (a, b) = (s[i - 1], s[i]);
    if a.1 <= 0.0 || b.1 <= 0.0 {
        let f = (x - a.0) / (b.0 - a.0);
        return a.1 + (b.1 - a.1) * f;
    }
    let f = (x.ln() - a.0.ln()) / (b.0.ln() - a.0.ln());
    (a.1.ln() + (b.1.ln() - a.1.ln()) * f).exp()
}

fn mean_std(v: &[f64]) -> (f64, f64) {
    let n = v.len() as f64;
    let m = v.iter().sum::<f64>() / n;
    if v.len() < 2 {
        return (m, 0.0);
    }
    let var = v.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / (n - 1.0);
    (m, var.sqrt())
}

/// Mean and standard deviation over seeds of one strategy's relMSE, on a common grid.
#[derive(Clone, Debug)]
pub struct Curve {
    pub strategy: String,
    pub seeds: usize,
    pub x: Vec<f64>,
    pub mean: Vec<f64>,
    pub std: Vec<f64>,
}

/// One curve per strategy, on `points` geometrically spaced abscissae over the range every
/// seed covers.
pub fn curves(rows: &[Checkpoint], axis: Axis, points: usize) -> Vec<Curve> {
    per_strategy(rows, axis, |name, ser| {
        let lo = ser.iter().map(|s| s[0].0).fold(0.0, f64::max);
        let hi = ser
            .iter()
            .map(|s| s[s.len() - 1].0)
            .fold(f64::MAX, f64::min);
        let n = if hi > lo { points.max(2) } else { 1 };
        let x: Vec<f64> = (0..n)
            .map(|i| {
                if n == 1 {
                    hi
                } else {
                    lo * (hi / lo).powf(i as f64 / (n - 1) as f64)
                }
            })
            .collect();
        let (mean, std) = x.iter().map(|&xi| relmse_at(&ser, xi)).unzip();
        Curve {
            strategy: name,
            seeds: ser.len(),
            x,
            mean,
            std,
        }
    })
}

/// `f(strategy, its series per seed)` for every strategy that has rows on `axis`.
fn per_strategy<T>(
    rows: &[Checkpoint],
    axis: Axis,
    f: impl Fn(String, Vec<Vec<(f64, f64)>>) -> T,
) -> Vec<T> {
    strategies(rows)
        .into_iter()
        .filter_map(|name| {
            let ser = series(rows, &name, axis);
            (!ser.is_empty()).then(|| f(name, ser))
        })
        .collect()
}

/// Mean and standard deviation over seeds of the relMSE at `x`, each seed's series
/// interpolated log-log.
fn relmse_at(ser: &[Vec<(f64, f64)>], x: f64) -> (f64, f64) {
    let vals: Vec<f64> = ser.iter().map(|s| interp_loglog(s, x)).collect();
    mean_std(&vals)
}

/// A strategy's relMSE at one abscissa: mean and standard deviation over seeds.
#[derive(Clone, Debug)]
pub struct AtX {
    pub strategy: String,
    pub seeds: usize,
    pub relmse_mean: f64,
    pub relmse_std: f64,
}

/// Every strategy's relMSE at `x` (seconds or spp).
pub fn at(rows: &[Checkpoint], axis: Axis, x: f64) -> Vec<AtX> {
    per_strategy(rows, axis, |name, ser| {
        let (m, sd) = relmse_at(&ser, x);
        AtX {
            strategy: name,
            seeds: ser.len(),
            relmse_mean: m,
            relmse_std: sd,
        }
    })
}

/// The largest abscissa that every run reached.
pub fn common_end(rows: &[Checkpoint], axis: Axis) -> f64 {
    let mut end = f64::MAX;
    for name in strategies(rows) {
        for s in series(rows, &name, axis) {
            end = end.min(s[s.len() - 1].0);
        }
    }
    end
}

/// Time for one seed's series to first reach `target` (log-log interpolated), if it does.
fn time_to(s: &[(f64, f64)], target: f64) -> Option<f64> {
    let i = s.iter().position(|p| p.1 <= target)?;
    if i == 0 {
        return Some(s[0].0);
    }
    let (a, b) = (s[i - 1], s[i]);
    if a.1 <= 0.0 || b.1 <= 0.0 || a.1 == b.1 {
        return Some(b.0);
    }
    let f = (target.ln() - a.1.ln()) / (b.1.ln() - a.1.ln());
    Some((a.0.ln() + (b.0.ln() - a.0.ln()) * f).exp())
}

/// Time to a target relMSE: mean and std over the seeds that reached it, and how many did.
#[derive(Clone, Debug)]
pub struct TimeToTarget {
    pub strategy: String,
    pub reached: usize,
    pub seeds: usize,
    pub seconds_mean: f64,
    pub seconds_std: f64,
}

pub fn time_to_target(rows: &[Checkpoint], target: f64) -> Vec<TimeToTarget> {
    strategies(rows)
        .into_iter()
        .map(|name| {
            let ser = series(rows, &name, Axis::Seconds);
            let times: Vec<f64> = ser.iter().filter_map(|s| time_to(s, target)).collect();
            let (m, sd) = if times.is_empty() {
                (f64::NAN, f64::NAN)
            } else {
                mean_std(&times)
            };
            TimeToTarget {
                strategy: name,
                reached: times.len(),
                seeds: ser.len(),
                seconds_mean: m,
                seconds_std: sd,
            }
        })
        .collect()
}

fn table(title: &str, rows: &[AtX]) -> String {
    let mut out = format!("{title}\n");
    let _ = writeln!(
        out,
        "  {:<16} {:>12} {:>12} {:>10}",
        "strategy", "relMSE mean", "± 1σ", "÷ first"
    );
    let first = rows.first().map(|r| r.relmse_mean).unwrap_or(f64::NAN);
    for r in rows {
        let _ = writeln!(
            out,
            "  {:<16} {:>12.4e} {:>12.4e} {:>10.3}",
            r.strategy,
            r.relmse_mean,
            r.relmse_std,
            r.relmse_mean / first
        );
    }
    out
}

/// One run stopped by `--target-relmse` (the estimate from the film's own variance), and its
/// true error against the reference.
#[derive(Clone, Debug, PartialEq)]
pub struct TargetRun {
    pub strategy: String,
    pub seed: u64,
    /// Where it stopped.
    pub spp: u32,
    pub seconds: f64,
    pub reached: bool,
    /// Its estimated relMSE at the stop.
    pub estimate: f64,
    /// Its relMSE against the reference.
    pub relmse: f64,
}

/// Renders every variant with every seed under a target-error stop at `target` (checked on
/// the fixed schedule, ceiling `max_spp`), timing each run whole: checks included.
pub fn target_runs(
    variants: &[Variant],
    reference: &RgbImage,
    opts: &Options,
    target: f64,
    max_spp: u32,
) -> Result<Vec<TargetRun>> {
    let t = Target::new(target, crate::render::target::FIRST_CHECK, max_spp)?;
    let mut out = Vec::new();
    for v in variants {
        let (w, h) = (
            v.scene.camera.width as usize,
            v.scene.camera.height as usize,
        );
        let reference = match v.settings.crop {
            Some(c) if (reference.width, reference.height) == (w, h) => crop_image(reference, c),
            _ => reference.clone(),
        };
        for k in 0..opts.seeds {
            let mut s = v.settings.clone();
            s.seed = v.settings.seed.wrapping_add(k as u64);
            s.progress = false;
            s.time_limit = None;
            let r = render_to_target(&v.scene, &s, &t, None, &mut |_, _| Control::Continue)
                .with_context(|| format!("target run of variant {} seed {}", v.name, s.seed))?;
            let m = film_metrics(&r.result.film, &reference, opts.epsilon);
            out.push(TargetRun {
                strategy: v.name.clone(),
                seed: s.seed,
                spp: r.spp,
                seconds: r.result.seconds,
                reached: r.reached,
                estimate: r.estimate,
                relmse: m.relmse,
            });
        }
    }
    Ok(out)
}

/// The text summary: equal-time and equal-spp tables and the time to the target relMSE.
pub fn summary(rows: &[Checkpoint], opts: &Options) -> String {
    summary_with_stops(rows, opts, &[])
}

/// [`summary`] whose time-to-target table has a column for the runs stopped by
/// `--target-relmse` (`stops`, from [`target_runs`]).
pub fn summary_with_stops(rows: &[Checkpoint], opts: &Options, stops: &[TargetRun]) -> String {
    let seeds = opts.seeds;
    let t = match opts.budget {
        Budget::Seconds(t) => t.min(common_end(rows, Axis::Seconds)),
        Budget::Spp(_) => common_end(rows, Axis::Seconds),
    };
    let spp = common_end(rows, Axis::Spp);
    let mut out = table(
        &format!(
            "equal time: relMSE at {t:.3} s (mean ± 1σ over {seeds} seeds; ε = {})",
            opts.epsilon
        ),
        &at(rows, Axis::Seconds, t),
    );
    out += &table(
        &format!("equal samples: relMSE at {spp} spp (mean ± 1σ over {seeds} seeds)"),
        &at(rows, Axis::Spp, spp),
    );
    if let Some(target) = opts.target_relmse {
        let _ = writeln!(
            out,
            "time to relMSE {target:.3e}: from the curves (true error) | with --target-relmse (estimated error): time, stop spp, true relMSE at the stop"
        );
        for r in time_to_target(rows, target) {
            let curve = if r.reached == 0 {
                format!("not reached (0/{} seeds)", r.seeds)
            } else {
                format!(
                    "{:.3} s ± {:.3} ({}/{} seeds)",
                    r.seconds_mean, r.seconds_std, r.reached, r.seeds
                )
            };
            let _ = writeln!(
                out,
                "  {:<16} {:<32}{}",
                r.strategy,
                curve,
                stop_column(stops, &r.strategy)
            );
        }
    }
    out
}

/// The `--target-relmse` column of one strategy: mean time, spp range and true relMSE.
fn stop_column(stops: &[TargetRun], strategy: &str) -> String {
    let runs: Vec<&TargetRun> = stops.iter().filter(|r| r.strategy == strategy).collect();
    if runs.is_empty() {
        return String::new();
    }
    let secs: Vec<f64> = runs.iter().map(|r| r.seconds).collect();
    let err: Vec<f64> = runs.iter().map(|r| r.relmse).collect();
    let (t, t_sd) = mean_std(&secs);
    let (e, _) = mean_std(&err);
    let lo = runs.iter().map(|r| r.spp).min().unwrap_or(0);
    let hi = runs.iter().map(|r| r.spp).max().unwrap_or(0);
    let reached = runs.iter().filter(|r| r.reached).count();
    format!(
        " | {t:.3} s ± {t_sd:.3}, {lo}–{hi} spp, relMSE {e:.3e} ({reached}/{} reached)",
        runs.len()
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn variant_specs() {
        let (n, f) = parse_variant_spec("cone=--light-sampling 'sphere=solid_angle'").unwrap();
        assert_eq!(n, "cone");
        assert_eq!(f, ["--light-sampling", "sphere=solid_angle"]);
        assert!(parse_variant_spec("noequals").is_err());
        assert!(parse_variant_spec("a,b=--spp 1").is_err());
        assert!(parse_variant_spec("x=--set 'a=1").is_err());
    }

    #[test]
    fn loglog_interpolation() {
        let s = [(1.0, 1.0), (4.0, 0.25)];
        assert!((interp_loglog(&s, 2.0) - 0.5).abs() < 1e-12);
        assert_eq!(interp_loglog(&s, 0.5), 1.0);
        assert_eq!(interp_loglog(&s, 8.0), 0.25);
        assert!((time_to(&s, 0.5).unwrap() - 2.0).abs() < 1e-12);
        assert_eq!(time_to(&s, 0.1), None);
    }
}
