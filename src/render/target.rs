//! Stopping a render at a target error (`--target-relmse X`).
//!
//! **Estimate.** relMSE ≈ mean over pixels and channels of Var(pixel mean) / (mean² + ε), with
//! Var(pixel mean) = s²/n from the film's sums and sums of squares and ε the `luz diff`
//! default ([`RELMSE_EPSILON`]): the expected relMSE of the image against the converged one.
//!
//! **Schedule.** The estimate is checked only at fixed sample counts: 16, then each previous
//! one times 1.25 rounded up (16, 20, 25, 32, 40, 50, 63, 79, 99, 124, 155, 194, 243, 304, 380,
//! 475, 594, 743, 929, …), from the first one at or above the floor (`--min-spp`, default 16).
//! The render stops at the first check where the estimate is ≤ X, else at the ceiling
//! (`--max-spp`). The render loop is run up to each check in turn (continuing the same
//! accumulation, which is bit-exact), so the checks, and thus the stop, depend only on the
//! samples: not on the pass size, the thread count or the time, and a resumed render re-checks
//! where it left off and stops at the same spp.

use std::time::Instant;

use anyhow::{Result, bail};

use crate::film::{Film, RELMSE_EPSILON};
use crate::render::{Control, Progress, RenderResult, RenderSettings, render_with};
use crate::scene::Scene;

/// The first check of the schedule.
pub const FIRST_CHECK: u32 = 16;
/// Growth of the schedule between checks.
pub const GROWTH: f64 = 1.25;

/// What to stop at.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Target {
    /// Stop once the estimated relMSE is at most this.
    pub relmse: f64,
    /// No check before this many spp (the first check is the first scheduled spp ≥ it).
    pub min_spp: u32,
    /// Stop here whatever the estimate.
    pub max_spp: u32,
}

impl Target {
    pub fn new(relmse: f64, min_spp: u32, max_spp: u32) -> Result<Target> {
        if !(relmse.is_finite() && relmse > 0.0) {
            bail!("--target-relmse takes a positive number, got {relmse}");
        }
        if max_spp == 0 || min_spp > max_spp {
            bail!("--min-spp {min_spp} must be at most --max-spp {max_spp} (and that at least 1)");
        }
        Ok(Target {
            relmse,
            min_spp,
            max_spp,
        })
    }

    /// Whether `spp` is a check of this target's schedule.
    pub fn is_check(&self, spp: u32) -> bool {
        spp >= self.min_spp && next_scheduled(spp) == spp
    }

    /// The first check (or the ceiling) strictly after `spp`.
    pub fn next_stop_after(&self, spp: u32) -> u32 {
        next_scheduled(spp.saturating_add(1).max(self.min_spp)).min(self.max_spp)
    }

    /// Whether a render holding `spp` samples per pixel in `film` stops there.
    pub fn stops_at(&self, spp: u32, film: &Film) -> bool {
        spp >= self.max_spp || (self.is_check(spp) && estimate(film) <= self.relmse)
    }
}

/// The smallest scheduled spp ≥ `spp` (16, then ⌈1.25·previous⌉).
pub fn next_scheduled(spp: u32) -> u32 {
    let mut s = FIRST_CHECK as u64;
    while s < spp as u64 {
        s = ((s as f64 * GROWTH).ceil() as u64).max(s + 1);
    }
    s.min(u32::MAX as u64) as u32
}

/// The estimated relMSE of the film's mean image (see the module docs).
pub fn estimate(film: &Film) -> f64 {
    estimate_with(film, RELMSE_EPSILON)
}

pub fn estimate_with(film: &Film, epsilon: f64) -> f64 {
    let mut sum = 0.0;
    for i in 0..film.count.len() {
        let n = film.count[i].max(1) as f64;
        let var = film.variance(i) / n;
        let m = film.mean(i);
        for c in 0..3 {
            sum += var[c] / (m[c] * m[c] + epsilon);
        }
    }
    sum / (3 * film.count.len()).max(1) as f64
}

/// A target-stopped render: the whole accumulation, and where and why it stopped.
pub struct TargetResult {
    /// Statistics of this call (`spp`: samples rendered by it); `film` holds all samples.
    pub result: RenderResult,
    /// Samples per pixel in the film (including a resumed film's).
    pub spp: u32,
    /// The estimate at the last check, or at the end.
    pub estimate: f64,
    /// The estimate reached the target (else the ceiling, the time limit or Ctrl-C stopped it).
    pub reached: bool,
    /// Every check made: (spp, estimate).
    pub checks: Vec<(u32, f64)>,
}

/// Renders until the target is met (see the module docs). `initial` holds `done0` samples
/// already (a resume); `settings.sample_start` is the index of the film's first sample and
/// `settings.spp` is ignored (the target's ceiling bounds the render). `on_pass` sees the
/// total samples per pixel so far and each pass's progress.
pub fn render_to_target(
    scene: &Scene,
    settings: &RenderSettings,
    target: &Target,
    initial: Option<(&Film, u32)>,
    on_pass: &mut dyn FnMut(u32, &Progress) -> Control,
) -> Result<TargetResult> {
    let start = Instant::now();
    let (mut film, mut done) = match initial {
        Some((f, n)) => (Some(f.clone()), n),
        None => (None, 0),
    };
    let bar = bar(settings.progress, target);
    let (mut rays, mut rendered, mut interrupted) = (0u64, 0u32, false);
    // Each segment's film counts only its own non-finite samples (as `render_with` does).
    let mut nonfinite = 0u64;
    let mut checks = Vec::new();
    let mut reached = false;
    loop {
        if let Some(f) = &film
            && target.is_check(done)
        {
            let e = estimate(f);
            checks.push((done, e));
            bar.set_message(format!("relMSE ≈ {e:.3e} (target {:.1e})", target.relmse));
            // relMSE falls as 1/spp: predict where it will be met, for the bar's length.
            let predicted = next_scheduled((done as f64 * e / target.relmse).ceil() as u32);
            bar.set_length(predicted.clamp(done, target.max_spp) as u64);
            if e <= target.relmse {
                reached = true;
                break;
            }
        }
        if done >= target.max_spp {
            break;
        }
        let next = target.next_stop_after(done);
        let mut s = settings.clone();
        s.sample_start = settings.sample_start + done;
        s.spp = next - done;
        s.progress = false;
        s.time_limit = settings
            .time_limit
            .map(|t| (t - start.elapsed().as_secs_f64()).max(0.0));
        let mut stopped = false;
        let base = done;
        let r = render_with(scene, &s, film.as_ref(), &mut |p| {
            bar.set_position((base + p.spp_done) as u64);
            let c = on_pass(base + p.spp_done, p);
            stopped |= c == Control::Stop;
            c
        })?;
        done += r.spp;
        rendered += r.spp;
        rays += r.rays;
        interrupted |= r.interrupted;
        nonfinite += r.film.nonfinite;
        film = Some(r.film);
        if interrupted || stopped || done < next {
            break;
        }
    }
    bar.finish_and_clear();
    let mut film = match film {
        Some(f) => f,
        None => {
            let (w, h) = crop_size(scene, settings);
            Film::with_aovs(w, h, scene.aovs.per_sample())
        }
    };
    film.nonfinite = nonfinite;
    let estimate = checks
        .last()
        .filter(|c| c.0 == done)
        .map_or_else(|| estimate(&film), |c| c.1);
    Ok(TargetResult {
        result: RenderResult {
            film,
            seconds: start.elapsed().as_secs_f64(),
            spp: rendered,
            rays,
            interrupted,
        },
        spp: done,
        estimate,
        reached,
        checks,
    })
}

fn crop_size(scene: &Scene, s: &RenderSettings) -> (u32, u32) {
    let (w, h) = (scene.camera.width, scene.camera.height);
    let [x0, y0, x1, y1] = s.crop.unwrap_or([0, 0, w, h]);
    (x1.saturating_sub(x0), y1.saturating_sub(y0))
}

fn bar(progress: bool, target: &Target) -> indicatif::ProgressBar {
    use std::io::IsTerminal;
    if !(progress && std::io::stderr().is_terminal()) {
        return indicatif::ProgressBar::hidden();
    }
    let b = indicatif::ProgressBar::new(next_scheduled(target.min_spp) as u64);
    b.set_style(
        indicatif::ProgressStyle::with_template(
            "{spinner} [{elapsed_precise}] {bar:40} {pos}/{len} spp {msg}",
        )
        .expect("static template"),
    );
    b.set_message(format!("relMSE ≈ ? (target {:.1e})", target.relmse));
    b
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn schedule_values() {
        let mut s = vec![next_scheduled(0)];
        while s.len() < 19 {
            s.push(next_scheduled(s[s.len() - 1] + 1));
        }
        assert_eq!(
            s,
            [
                16, 20, 25, 32, 40, 50, 63, 79, 99, 124, 155, 194, 243, 304, 380, 475, 594, 743,
                929
            ]
        );
        let t = Target::new(1e-3, 30, 100).unwrap();
        assert!(!t.is_check(25) && t.is_check(32) && !t.is_check(33));
        assert_eq!(t.next_stop_after(0), 32);
        assert_eq!(t.next_stop_after(32), 40);
        assert_eq!(t.next_stop_after(99), 100);
        assert!(Target::new(0.0, 16, 64).is_err());
        assert!(Target::new(f64::NAN, 16, 64).is_err());
        assert!(Target::new(1e-3, 65, 64).is_err());
    }

    #[test]
    fn estimate_is_variance_of_the_mean_over_mean_squared() {
        let mut f = Film::new(1, 1);
        // Samples 1 and 3: mean 2, s² = 2, Var(mean) = 1; relMSE = 1 / (4 + ε).
        f.add(0, crate::geometry::Rgb::splat(1.0));
        f.add(0, crate::geometry::Rgb::splat(3.0));
        assert!((estimate_with(&f, 0.0) - 0.25).abs() < 1e-12);
        assert!((estimate(&f) - 1.0 / (4.0 + RELMSE_EPSILON)).abs() < 1e-12);
    }
}
