//! The tool subcommands: `diff`, `converge`, `merge`, `sky`, `check`, `bvh-check`, `bench`,
//! `mitsuba-test`, `convert`, `gen-mesh`, `fuzz`. The logic is in `luz::tools`; each handler
//! here checks its flags, calls it and prints or writes the result.

use std::path::PathBuf;

use anyhow::{Result, anyhow, bail};
use clap::Parser;

use luz::output::{self, ImageMeta, Metadata};
use luz::scene::Scene;
use luz::tools::converge::{self, Budget, Options, Variant};
use luz::tools::diff;
use luz::tools::parts;
use luz::tools::plot::{self, PlotInfo};

use super::args::*;
use super::hiargs::{load_options, render_settings};
use super::outputs;

pub fn run_tool(command: Command) -> Result<()> {
    match command {
        Command::Render(_) | Command::Reference(_) => unreachable!("handled by run"),
        Command::Diff(a) => diff_cmd(a),
        Command::Converge(a) => converge_cmd(a),
        Command::Merge(a) => merge_cmd(a),
        Command::MitsubaTest(a) => mitsuba_test_cmd(a),
        Command::Convert(a) => convert_cmd(a),
        Command::Check(a) => check_cmd(a),
        Command::Sky(a) => sky_cmd(a),
        Command::BvhCheck(a) => bvh_check_cmd(a),
        Command::Bench(a) => bench_cmd(a),
        Command::Fuzz(a) => fuzz_cmd(a),
        Command::GenMesh(a) => gen_mesh_cmd(a),
    }
}

fn mitsuba_test_cmd(a: MitsubaTestArgs) -> Result<()> {
    let ok = luz::tools::mitsuba_test::run_suite(
        &a.dir,
        (a.threads, a.core),
        &a.out,
        &a.filter,
        !a.no_planted,
    )?;
    if !ok {
        std::process::exit(1);
    }
    Ok(())
}

fn check_cmd(a: CheckArgs) -> Result<()> {
    let base = luz::check::CheckContext::new(&a.repo);
    let ctx = luz::check::CheckContext {
        core: a.core,
        build: luz::accel::embree::BuildOptions {
            robust: a.bvh_robust,
            ..base.build
        },
        ..base
    };
    let rows = luz::check::run_all(&ctx, &a.filter)?;
    print!("{}", luz::check::table(&rows));
    if rows.iter().any(|r| !r.pass) {
        std::process::exit(1);
    }
    Ok(())
}

fn sky_cmd(a: SkyArgs) -> Result<()> {
    if !(2..=1 << 20).contains(&a.width) {
        bail!("--width must be in 2..=1048576 texels, got {}", a.width);
    }
    luz::limits::check_claim(
        &format!("a {}×{} sky", a.width, a.width / 2),
        a.width as u128 * (a.width / 2) as u128 * 24,
    )?;
    output::check_output(&a.output, &[])?;
    for (name, v) in [
        ("--sun-elevation", a.sun_elevation),
        ("--sun-azimuth", a.sun_azimuth),
        ("--sun-radiance", a.sun_radiance),
    ] {
        if !v.is_finite() || (name == "--sun-radiance" && v < 0.0) {
            bail!(
                "{name} must be finite{}, got {v}",
                if name == "--sun-radiance" {
                    " and ≥ 0"
                } else {
                    ""
                }
            );
        }
    }
    let params = luz::sky::SkyParams {
        width: a.width,
        sun_elevation: a.sun_elevation,
        sun_azimuth: a.sun_azimuth,
        sun_radiance: a.sun_radiance,
        ..Default::default()
    };
    let mut meta = Metadata::new();
    meta.insert("generator".into(), format!("luz sky {params:?}"));
    output::write_exr(&a.output, &luz::sky::sky(&params), &meta)
}

fn bvh_check_cmd(a: BvhCheckArgs) -> Result<()> {
    let (pos, idx, camera) = luz::tools::bvh_check::load_input(&a.input)?;
    if idx.is_empty() {
        bail!("{}: no triangles to check", a.input.display());
    }
    let opts = luz::tools::bvh_check::CheckOptions {
        rays: a.rays,
        seed: a.seed,
        build: luz::accel::embree::BuildOptions {
            robust: !a.no_robust,
            ..Default::default()
        },
    };
    let report = luz::tools::bvh_check::check(&pos, &idx, &camera, &opts, &Default::default())?;
    print!("{}", report.text());
    if report.real() > 0 {
        eprintln!("luz: bvh-check: {} real disagreements", report.real());
        std::process::exit(1);
    }
    Ok(())
}

fn bench_cmd(a: BenchArgs) -> Result<()> {
    if let Some(scene) = &a.replay {
        print!("{}", luz::tools::replay::run(scene, a.reps.max(1))?);
        return Ok(());
    }
    let dragon = shared_data().join("meshes/dragon_vrip.ply.gz");
    let mut meshes = vec![a.meshes.join("dragon_3.5m.ply")];
    if !a.small {
        meshes.push(a.meshes.join("dragon_13.9m.ply"));
    }
    let build = luz::accel::embree::BuildOptions {
        quality: a
            .bvh_quality
            .unwrap_or(luz::accel::embree::BuildQuality::Medium),
        compact: a.bvh_compact,
        ..Default::default()
    };
    let scene = a.scene.exists().then_some(a.scene.as_path());
    print!(
        "{}",
        luz::tools::bench::run(&dragon, &meshes, scene, a.rays, build)?
    );
    Ok(())
}

fn gen_mesh_cmd(a: GenMeshArgs) -> Result<()> {
    let src = a
        .source
        .unwrap_or_else(|| shared_data().join("meshes/dragon_vrip.ply.gz"));
    for (p, n) in luz::tools::gen_mesh::generate(&src, &a.output, a.force)? {
        if n > 0 {
            eprintln!("luz: wrote {} ({n} triangles)", p.display());
        } else {
            eprintln!("luz: {} exists (--force rewrites)", p.display());
        }
    }
    Ok(())
}

fn convert_cmd(a: ConvertArgs) -> Result<()> {
    let mi = luz::mitsuba::to_toml::convert_file(&a.scene, &a.output, &a.define)?;
    eprintln!(
        "luz: wrote {} ({} materials, {} shapes, {} lights)",
        a.output.display(),
        mi.file.materials.len(),
        mi.file.shapes.len(),
        mi.file.lights.len()
    );
    Ok(())
}

fn fuzz_cmd(a: FuzzArgs) -> Result<()> {
    use luz::tools::fuzz;
    let root = a
        .root
        .clone()
        .unwrap_or_else(|| std::env::temp_dir().join(format!("luz-fuzz-{}", std::process::id())));
    if a.worker {
        return fuzz::worker_main(a.seed, &root);
    }
    if a.list {
        use std::io::Write;
        let mut out = std::io::stdout().lock();
        for id in 0..a.cases {
            let c = fuzz::generate(a.seed, id);
            // A closed pipe (`luz fuzz --list | head`) ends the listing; it is not an error.
            if writeln!(out, "{id}\t{}\t{:?}\t{}", c.class, c.mode, c.what).is_err() {
                break;
            }
        }
        return Ok(());
    }
    let opts = fuzz::Options {
        cases: a.cases,
        seed: a.seed,
        jobs: a.jobs,
        luz: match &a.luz {
            Some(p) => p.clone(),
            None => std::env::current_exe()?,
        },
        all_subprocess: a.all_subprocess,
        legacy: a.legacy,
        root: root.clone(),
        keep_failures: a.keep_failures,
    };
    let done = std::sync::atomic::AtomicU64::new(0);
    let last = std::sync::Mutex::new(std::time::Instant::now());
    let slow = std::env::var_os("LUZ_FUZZ_SLOW").is_some();
    let report = fuzz::run(&opts, &|id, c, _| {
        if slow {
            let mut l = last.lock().expect("no poisoning");
            eprintln!(
                "{id} {} {} {:.3}",
                c.class,
                c.what,
                l.elapsed().as_secs_f64()
            );
            *l = std::time::Instant::now();
        }
        let n = done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
        if n.is_multiple_of(500) {
            eprintln!("luz: fuzz: {n} of {} cases", a.cases);
        }
    })?;
    if a.root.is_none() {
        let _ = std::fs::remove_dir_all(&root);
    }
    let failures = report.failures();
    for (c, o) in failures
        .iter()
        .take(if a.all_failures { usize::MAX } else { 20 })
    {
        if let fuzz::Outcome::Failure(f) = o {
            eprintln!("luz: fuzz: case {} ({}, {}): {f}", c.id, c.class, c.what);
        }
    }
    print!(
        "luz fuzz: {} cases, seed {}, {:.1} s, binary {}\n{}",
        a.cases,
        a.seed,
        report.seconds,
        opts.luz.display(),
        report.table()
    );
    if !failures.is_empty() {
        eprintln!("luz: fuzz: {} failing cases", failures.len());
        std::process::exit(1);
    }
    Ok(())
}

/// `LUZ_SHARED_DATA`, else `../shared/data`.
fn shared_data() -> PathBuf {
    std::env::var_os("LUZ_SHARED_DATA")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from("../shared/data"))
}

pub fn diff_cmd(a: DiffArgs) -> Result<()> {
    if !(a.epsilon.is_finite() && a.epsilon >= 0.0) {
        bail!("--epsilon must be finite and ≥ 0, got {}", a.epsilon);
    }
    let (test, _) = output::read_exr(&a.test)?;
    let (reference, _) = output::read_exr(&a.reference)?;
    let m = diff::metrics_window(&test, &reference, a.epsilon, a.window)?;
    println!("mse {:.6e}", m.mse);
    println!("rmse {:.6e}", m.rmse);
    println!("relmse {:.6e} (epsilon {})", m.relmse, m.epsilon);
    println!("mape {:.6e} (epsilon {})", m.mape, m.epsilon);
    println!("max_abs {:.6e}", m.max_abs);
    println!(
        "nonfinite_pixels {} of {}",
        m.nonfinite_pixels,
        m.nonfinite_pixels + m.values / 3
    );
    if let Some(path) = &a.heatmap {
        let (rgb, top) = diff::heatmap(&test, &reference, a.epsilon)?;
        let img = image::RgbImage::from_raw(test.width as u32, test.height as u32, rgb)
            .ok_or_else(|| anyhow!("heatmap buffer"))?;
        img.save_with_format(path, image::ImageFormat::Png)?;
        eprintln!(
            "luz: heatmap {}: per-pixel relMSE, log scale, white at {top:.3e} (99th percentile), black 4 decades below; cyan non-finite",
            path.display()
        );
    }
    if let Some(max) = a.max_relmse
        && (m.relmse.is_nan() || m.relmse > max)
    {
        eprintln!("luz: relMSE {:.6e} exceeds --max-relmse {max}", m.relmse);
        std::process::exit(1);
    }
    Ok(())
}

/// Parses a variant's flags exactly as `luz render SCENE FLAGS` would.
fn variant_args(scene: &std::path::Path, name: &str, flags: &[String]) -> Result<RenderArgs> {
    let mut argv: Vec<std::ffi::OsString> = vec!["luz".into(), "render".into(), scene.into()];
    argv.extend(flags.iter().map(Into::into));
    let cli = Cli::try_parse_from(argv)
        .map_err(|e| anyhow!("variant {name}: {}", e.render().to_string().trim()))?;
    let Command::Render(args) = cli.command else {
        unreachable!("parsed as render");
    };
    if args.time.is_some() || args.output.is_some() {
        bail!("variant {name}: --time and --output belong to converge, not to a variant");
    }
    Ok(*args)
}

pub fn converge_cmd(a: ConvergeArgs) -> Result<()> {
    if a.seeds == 0 {
        bail!("--seeds must be at least 1");
    }
    if !(a.ratio.is_finite() && a.ratio > 1.0) {
        bail!("--ratio must be a finite number > 1, got {}", a.ratio);
    }
    if !(a.epsilon.is_finite() && a.epsilon >= 0.0) {
        bail!("--epsilon must be finite and ≥ 0, got {}", a.epsilon);
    }
    let (reference, meta) = output::read_exr(&a.reference)?;
    let floor = meta
        .get("noise_floor_relmse")
        .and_then(|v| v.parse::<f64>().ok())
        .filter(|_| {
            meta.get("noise_floor_epsilon")
                .and_then(|e| e.parse::<f64>().ok())
                == Some(a.epsilon)
        });
    if !meta.contains_key("reference") {
        eprintln!(
            "luz: warning: {} was not made by `luz reference`: its own noise (and any seed it shares with the runs) is not accounted for",
            a.reference.display()
        );
    } else if let Some(f) = floor {
        eprintln!(
            "luz: reference noise floor: relMSE ≈ {f:.3e} (ε = {})",
            a.epsilon
        );
    }
    let budget = match (a.time, a.spp) {
        (Some(t), _) => Budget::Seconds(t),
        (None, Some(n)) => Budget::Spp(n),
        (None, None) => bail!("give --time or --spp"),
    };
    let mut variants = Vec::new();
    for spec in &a.variants {
        let (name, flags) = converge::parse_variant_spec(spec)?;
        if variants.iter().any(|v: &Variant| v.name == name) {
            bail!("variant {name} given twice");
        }
        let args = variant_args(&a.scene, &name, &flags)?;
        let scene = Scene::load(&args.scene, &load_options(&args))?;
        let mut settings = render_settings(&args, &scene);
        if args.spp.is_none() {
            settings.spp = u32::MAX;
        }
        if args.threads == 0 {
            settings.threads = a.threads;
        }
        variants.push(Variant {
            name,
            scene,
            settings,
        });
    }
    let opts = Options {
        budget,
        seeds: a.seeds,
        epsilon: a.epsilon,
        ratio: a.ratio,
        target_relmse: a.target_relmse,
    };
    let mut current = (String::new(), u64::MAX);
    let rows = converge::run(&variants, &reference, &opts, &mut |c| {
        if (c.strategy.as_str(), c.seed) != (current.0.as_str(), current.1) {
            current = (c.strategy.clone(), c.seed);
            eprintln!("luz: converge: {} seed {}", c.strategy, c.seed);
        }
    })?;
    let csv = a.out.join("convergence.csv");
    converge::write_csv(&csv, &rows)?;
    let info = PlotInfo {
        title: a
            .title
            .clone()
            .unwrap_or_else(|| a.scene.display().to_string()),
        seeds: a.seeds,
        noise_floor: floor,
    };
    let png = a.out.join("convergence.png");
    plot::plot(&rows, &info, &png, &a.out.join("convergence.svg"))?;
    let stops = match a.target_relmse {
        Some(x) => {
            eprintln!("luz: converge: runs stopped by --target-relmse {x:e}");
            converge::target_runs(&variants, &reference, &opts, x, a.target_max_spp)?
        }
        None => Vec::new(),
    };
    let summary = converge::summary_with_stops(&rows, &opts, &stops);
    std::fs::write(a.out.join("summary.txt"), &summary)?;
    print!("{summary}");
    eprintln!("luz: wrote {}, {} and .svg", csv.display(), png.display());
    Ok(())
}

fn merge_cmd(args: MergeArgs) -> Result<()> {
    output::check_output(&args.output, &args.parts)?;
    if let Some(acc) = &args.accumulation {
        output::check_output(acc, &args.parts)?;
    }
    let mut loaded = Vec::new();
    for p in &args.parts {
        loaded.push((p.clone(), parts::read_part(p)?));
    }
    let merged = parts::merge(&loaded)?;
    let m = &merged.meta;
    let img = parts::film_image(&merged.film);
    let meta = ImageMeta {
        spp: m.spp,
        seed: m.seed,
        scene_hash: Some(m.scene_hash),
        merged_parts: Some(loaded.len()),
        nonfinite: m.nonfinite,
        ..Default::default()
    }
    .metadata();
    let preview = luz::output::preview::Preview {
        dither_seed: Some(m.seed),
        ..Default::default()
    };
    outputs::write_render(&args.output, &merged.film, m.aovs, &meta, &preview, false)?;
    if let Some(acc) = &args.accumulation {
        parts::write_part(acc, &merged)?;
    }
    eprintln!(
        "luz: merged {} parts ({} split, {} spp, scene {:016x}) -> {}",
        loaded.len(),
        loaded[0].1.meta.split,
        m.spp,
        m.scene_hash,
        args.output.display()
    );
    if let Some(reference) = &args.compare {
        let (ref_img, _) = output::read_exr(reference)?;
        let c = parts::compare(&img, &ref_img)?;
        eprintln!(
            "luz: compared with {}: {} differing channel values, max |Δ| {:e}, max {} ulps (allowed {})",
            reference.display(),
            c.differing,
            c.max_abs,
            c.max_ulps,
            args.max_ulps
        );
        if c.max_ulps > args.max_ulps {
            bail!(
                "the merged image differs from {} by {} ulps (more than --max-ulps {})",
                reference.display(),
                c.max_ulps,
                args.max_ulps
            );
        }
    }
    Ok(())
}
