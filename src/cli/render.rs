//! `luz render` and `luz reference`: load, render (whole, to a target error, or through the
//! part machinery: parts, checkpoints, resume) and write through the one image writer.

use anyhow::Result;

use luz::film::Film;
use luz::output::ImageMeta;
use luz::render::{Control, RenderSettings, render};
use luz::scene::Scene;
use luz::tools::diff::DEFAULT_EPSILON;
use luz::tools::parts::{self, PartJob, PartMeta};
use luz::tools::reference::{noise_floor, reference_seed};

use super::hiargs::{HiArgs, OutputPlan, PartPlan};
use super::outputs;
use crate::signals;

/// Exit codes (README, "Exit codes"): 0 complete; 2 bad input (also a refusal with a memory
/// estimate); 3 stopped early with the work saved; 130/143 a second SIGINT/SIGTERM. `check`,
/// `bvh-check` and `diff --max-relmse` exit 1 when what they test fails.
pub const EXIT_STOPPED: i32 = 3;

pub fn render_cmd(hi: HiArgs) -> Result<i32> {
    // Before the load, so that a SIGTERM during a long load still ends in a saved pass.
    signals::install(&hi.cancel)?;
    let t0 = std::time::Instant::now();
    let scene = Scene::load(&hi.scene, &hi.load)?;
    if hi.verbose {
        log_load(&hi, &scene, t0.elapsed().as_secs_f64());
    }
    let settings = hi.settings(&scene);
    if hi.verbose && settings.core != hi.core {
        eprintln!(
            "luz: --core {}: the scene records AOV layers, which only the scalar core writes; \
             rendering with scalar",
            hi.core.name()
        );
    }
    let plan = hi.plan(&scene, settings.seed)?;
    outputs::check_output(&plan.out, scene.aovs)?;
    if let Some(p) = &plan.parts {
        return part_cmd(&hi, &scene, settings, &plan, p);
    }
    let mut targets = vec![plan.out.clone()];
    if plan.error_map {
        targets.push(outputs::error_map_path(&plan.out));
    }
    hi.check_outputs(&plan.inputs, &targets)?;
    let mut meta = hi.image_meta(&settings);
    let result = match &hi.target {
        Some(t) => {
            let r =
                luz::render::target::render_to_target(&scene, &settings, t, None, &mut |_, _| {
                    Control::Continue
                })?;
            outputs::target_metadata(&mut meta.extra, t, r.spp, r.estimate, r.reached);
            eprintln!(
                "luz: target relMSE {:e}: {} at {} spp (estimate {:.3e})",
                t.relmse,
                if r.reached { "reached" } else { "not reached" },
                r.spp,
                r.estimate
            );
            r.result
        }
        None => render(&scene, &settings)?,
    };
    meta.spp = result.spp;
    meta.seconds = Some(result.seconds);
    meta.nonfinite = result.film.nonfinite;
    if hi.reference {
        reference_metadata(&mut meta, hi.seed.or(scene.seed), &scene, &result.film);
    }
    write_planned(&plan, &result.film, scene.aovs, &meta)?;
    if result.film.nonfinite > 0 {
        eprintln!(
            "luz: warning: {} non-finite sample contributions were dropped as zero",
            result.film.nonfinite
        );
    }
    let samples = result.film.width as f64 * result.film.height as f64 * result.spp as f64;
    let secs = result.seconds.max(1e-9);
    eprintln!(
        "luz: {} spp ({:.0} samples) in {:.3} s: {:.3} Msamples/s, {:.3} Mrays/s, {} non-finite samples dropped{} -> {}",
        result.spp,
        samples,
        result.seconds,
        samples / secs * 1e-6,
        result.rays as f64 / secs * 1e-6,
        result.film.nonfinite,
        if result.interrupted {
            " (interrupted)"
        } else {
            ""
        },
        plan.out.display()
    );
    // Stopped by the first SIGINT or SIGTERM: the image is saved but not complete.
    Ok(if result.interrupted { EXIT_STOPPED } else { 0 })
}

/// `-v`: what the load built, how long each stage took, and memory per triangle.
fn log_load(hi: &HiArgs, scene: &Scene, load_s: f64) {
    let p = &scene.plan;
    let st = &scene.stats;
    eprintln!(
        "luz: loaded {} in {load_s:.3} s (parse {:.3} s, BVH build {:.3} s): {} meshes, {} instances ({} triangles, {} stored), {} spheres, lights {:?}, images {:?}",
        hi.scene.display(),
        st.parse_s,
        st.build_s,
        p.meshes,
        p.instances,
        p.triangles,
        st.stored_triangles,
        p.spheres,
        p.lights_by_type,
        p.images
    );
    for line in &scene.log {
        eprintln!("luz:   {line}");
    }
    let n = st.stored_triangles.max(1) as f64;
    let mem = scene.accel.device().memory();
    let peak = luz::tools::bench::peak_rss().unwrap_or(0);
    eprintln!(
        "luz: memory per stored triangle: peak RSS {:.1} B ({:.0} MB); our arrays {:.1} B (+ normals/UVs {:.1} B); Embree BVH {:.1} B now, {:.1} B at peak",
        peak as f64 / n,
        peak as f64 / 1e6,
        st.mesh_bytes as f64 / n,
        st.attribute_bytes as f64 / n,
        mem.current() as f64 / n,
        mem.peak() as f64 / n
    );
}

/// A render through the part machinery: `--part`, `--checkpoint` or `--resume`.
fn part_cmd(
    hi: &HiArgs,
    scene: &Scene,
    settings: RenderSettings,
    plan: &OutputPlan,
    p: &PartPlan,
) -> Result<i32> {
    let hash = parts::scene_hash(scene, &hi.load);
    let (w, h) = (scene.camera.width, scene.camera.height);
    let meta = PartMeta {
        core: settings.core,
        ..PartMeta::plan(p.index, p.split, hash, settings.seed, settings.spp, w, h)?
    };
    let mut targets = vec![p.state.as_path()];
    if !p.is_part {
        targets.push(&plan.out);
    }
    hi.check_outputs(&plan.inputs, &targets)?;
    let checkpoint = match (p.is_part, p.checkpoint) {
        (_, Some(s)) => Some((s, p.state.clone())),
        (true, None) => Some((f64::INFINITY, p.state.clone())),
        (false, None) => None,
    };
    let resume = match &p.resume {
        Some(f) => Some(parts::read_part(f)?),
        None => None,
    };
    let mut image = hi.image_meta(&settings);
    image.scene_hash = Some(hash);
    let (part, result) = parts::render_part(PartJob {
        scene,
        settings,
        meta,
        checkpoint,
        resume,
        target: hi.target,
        image: image.clone(),
    })?;
    let m = &part.meta;
    let secs = result.as_ref().map_or(0.0, |r| r.seconds);
    let status = if m.complete() {
        "complete"
    } else {
        "incomplete"
    };
    eprintln!(
        "luz: part {}/{} ({}): samples [{}, {}) of {} spp, window {:?}: {} of {} done ({status}) in {secs:.3} s -> {}",
        m.part,
        m.parts,
        m.split,
        m.sample_start,
        m.sample_end,
        m.spp,
        m.window,
        m.spp_done,
        m.sample_end - m.sample_start,
        p.state.display()
    );
    let target_met = hi
        .target
        .is_some_and(|t| t.stops_at(m.spp_done, &part.film));
    if !p.is_part && (m.complete() || target_met) {
        if let Some(t) = &hi.target {
            let e = luz::render::target::estimate(&part.film);
            outputs::target_metadata(&mut image.extra, t, m.spp_done, e, e <= t.relmse);
        }
        image.spp = m.spp_done;
        image.seconds = Some(secs);
        image.nonfinite = m.nonfinite;
        write_planned(plan, &part.film, m.aovs, &image)?;
    }
    // A part (or checkpointed render) short of its samples, stopped by a signal or `--time`,
    // exits 3 so that a dependent merge (Slurm `afterok`) does not start. A whole render that
    // met its `--target-relmse` is complete: its image is written.
    let done = m.complete() || (!p.is_part && target_met);
    Ok(if done { 0 } else { EXIT_STOPPED })
}

/// Writes the image `plan` names (with its preview and error map) from `film`.
fn write_planned(
    plan: &OutputPlan,
    film: &Film,
    aovs: luz::film::aov::Aovs,
    meta: &ImageMeta,
) -> Result<()> {
    let m = meta.metadata();
    outputs::write_render(&plan.out, film, aovs, &m, &plan.preview, plan.error_map)
}

/// Records how a reference was made and its noise floor.
fn reference_metadata(meta: &mut ImageMeta, seed: Option<u64>, scene: &Scene, film: &Film) {
    let user_seed = seed.unwrap_or(0);
    let argv: Vec<String> = std::env::args().collect();
    let m = &mut meta.extra;
    m.insert(
        "reference".into(),
        format!(
            "luz reference: strategy mis, sampler independent, integrator {:?}, max_depth {}, seed stream hash(\"reference\", {user_seed}) = {}",
            scene.integrator_kind,
            scene.integrator.max_depth,
            reference_seed(user_seed)
        ),
    );
    m.insert("reference_command".into(), argv.join(" "));
    m.insert(
        "integrator".into(),
        format!("{:?}", scene.integrator_kind).to_lowercase(),
    );
    m.insert("max_depth".into(), scene.integrator.max_depth.to_string());
    let f = noise_floor(film, DEFAULT_EPSILON);
    m.insert("noise_floor_mean_var".into(), format!("{:.6e}", f.mean_var));
    m.insert("noise_floor_relmse".into(), format!("{:.6e}", f.relmse));
    m.insert("noise_floor_epsilon".into(), DEFAULT_EPSILON.to_string());
    eprintln!(
        "luz: reference noise floor: mean variance of the pixel mean {:.3e}, relMSE {:.3e} (ε = {DEFAULT_EPSILON})",
        f.mean_var, f.relmse
    );
}
