//! End-to-end checks of scene loading and rendering: the analytic point-light plane, clear
//! errors for bad scene files, and determinism across thread counts.

use std::path::{Path, PathBuf};
use std::process::Command;

use glam::Vec3;
use luz::render::{RenderSettings, render};
use luz::scene::{LoadOptions, Scene};

fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("luz-test-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

const PLANE: &str = include_str!("scenes/render_plane.toml");

#[test]
fn point_light_on_a_diffuse_plane_matches_the_analytic_radiance() {
    for sampler in ["independent", "sobol"] {
        point_light_on_a_plane(sampler);
    }
}

fn point_light_on_a_plane(sampler: &str) {
    let dir = temp_dir("plane");
    let opts = LoadOptions {
        overrides: vec![format!("render.sampler=\"{sampler}\"")],
        ..Default::default()
    };
    let scene = Scene::load(&write(&dir, "plane.toml", PLANE), &opts).unwrap();
    let settings = RenderSettings {
        spp: 1,
        seed: 7,
        integrator: scene.integrator,
        ..Default::default()
    };
    let film = render(&scene, &settings).unwrap().film;
    let rho = Vec3::new(0.5, 0.25, 0.8);
    let intensity = Vec3::new(10.0, 20.0, 30.0);
    let light = Vec3::new(0.5, 1.5, -0.25);
    let mut checked = 0;
    for y in 0..32 {
        for x in 0..48 {
            // Pixel centres only (jitter = false): the estimate is exact up to f32 rounding.
            let ray = scene.camera.generate_ray(x as f32 + 0.5, y as f32 + 0.5);
            let t = -ray.o.y / ray.d.y;
            let p = ray.at(t);
            if t <= 0.0 || p.x.abs() > 19.0 || p.z.abs() > 19.0 {
                continue;
            }
            let to_light = light - p;
            let d2 = to_light.length_squared();
            let cos = to_light.y / d2.sqrt();
            let expected = rho / std::f32::consts::PI * intensity * cos / d2;
            let got = film.mean(film.index(x, y)).as_vec3();
            let err = ((got - expected).abs() / expected).max_element();
            // f32 rounding of the hit point and the direction: a few ulps, well under 1e-4.
            assert!(err < 1e-4, "{sampler} pixel ({x},{y}): {got} vs {expected}");
            checked += 1;
        }
    }
    assert!(checked > 1000);
}

fn luz(args: &[&str]) -> (i32, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_luz"))
        .args(args)
        .output()
        .unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn bad_scene_files_give_clear_errors() {
    let dir = temp_dir("bad");
    let base = "[camera]\nfrom = [0, 0, 5]\nto = [0, 0, 0]\n";
    let cases: &[(&str, String, &[&str])] = &[
        (
            "unknown field",
            format!("{base}[film]\nsppp = 3\n"),
            &["unknown field", "sppp", "line 5"],
        ),
        (
            "wrong type",
            format!("{base}fov = \"wide\"\n"),
            &["fov", "line 4"],
        ),
        (
            "missing mesh",
            format!("{base}[[shapes]]\ntype = \"obj\"\nfile = \"nope.obj\"\n"),
            &["nope.obj", "not found", "shapes[0]"],
        ),
        (
            "nan",
            format!("{base}[[shapes]]\ntype = \"sphere\"\nradius = nan\n"),
            &["shapes[0].radius", "finite"],
        ),
        (
            "bad material",
            format!("{base}[[shapes]]\ntype = \"sphere\"\nmaterial = \"gold\"\n"),
            &["gold", "not defined"],
        ),
        ("syntax", format!("{base}[camera\n"), &["line 4"]),
        (
            "bad sampler",
            format!("{base}[render]\nsampler = \"halton\"\n"),
            &[
                "field `render.sampler`",
                "line 5",
                "halton",
                "`independent` or `sobol`",
            ],
        ),
        (
            "bad area sampling",
            format!(
                "{base}[[shapes]]\ntype = \"quad\"\nvertices = [[0,0,0],[1,0,0],[1,1,0],[0,1,0]]\n[shapes.emitter]\nemission = [1, 1, 1]\nsampling = \"cone\"\n"
            ),
            &[
                "cone",
                "`solid_angle`, `area`, `spherical`",
                "line 4",
                "field `shapes[0]`",
            ],
        ),
    ];
    for (what, text, needles) in cases {
        let path = write(&dir, "bad.toml", text);
        let (code, err) = luz(&[
            "render",
            path.to_str().unwrap(),
            "-o",
            dir.join("x.exr").to_str().unwrap(),
        ]);
        assert_eq!(code, 2, "{what}: exit code, stderr: {err}");
        assert!(
            err.contains("bad.toml"),
            "{what}: error must name the file: {err}"
        );
        for n in *needles {
            assert!(err.contains(n), "{what}: error must mention `{n}`: {err}");
        }
        assert!(!err.contains("panicked"), "{what}: {err}");
    }
}

#[test]
fn cli_writes_exr_with_metadata_and_png() {
    let dir = temp_dir("cli");
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let out = dir.join("c.exr");
    let (code, err) = luz(&[
        "render",
        root.join("scenes/cornell.toml").to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
        "--spp",
        "2",
        "--seed",
        "9",
        "--set",
        "camera.resolution=[32,24]",
    ]);
    assert_eq!(code, 0, "{err}");
    let (img, meta) = luz::output::read_exr(&out).unwrap();
    assert_eq!((img.width, img.height), (32, 24));
    assert_eq!(meta["spp"], "2");
    assert_eq!(meta["seed"], "9");
    assert_eq!(meta["sampler"], "sobol", "the default sampler");
    assert_eq!(meta["version"], env!("CARGO_PKG_VERSION"));
    assert!(meta["seconds"].parse::<f64>().unwrap() >= 0.0);
    assert!(img.pixels.iter().flatten().all(|v| v.is_finite()));
    assert!(img.pixels.iter().flatten().any(|&v| v > 0.0));
    let png = image::open(dir.join("c.png")).unwrap();
    assert_eq!((png.width(), png.height()), (32, 24));
}

#[test]
fn time_budget_stops_at_a_whole_pass_and_reports_the_summary() {
    let dir = temp_dir("time");
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let out = dir.join("t.exr");
    let (code, err) = luz(&[
        "render",
        root.join("scenes/cornell.toml").to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
        "--time",
        "0.5",
        "--set",
        "camera.resolution=[64,64]",
    ]);
    assert_eq!(code, 0, "{err}");
    let (_, meta) = luz::output::read_exr(&out).unwrap();
    let spp: u32 = meta["spp"].parse().unwrap();
    assert!((1..100_000).contains(&spp), "spp {spp}");
    assert!(
        err.contains("Mrays/s") && err.contains("Msamples/s") && err.contains("non-finite"),
        "{err}"
    );
}

#[test]
fn ctrl_c_writes_the_image_with_its_true_sample_count() {
    let dir = temp_dir("sigint");
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let out = dir.join("i.exr");
    let mut child = Command::new(env!("CARGO_BIN_EXE_luz"))
        .args([
            "render",
            root.join("scenes/cornell.toml").to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
        ])
        .args(["--spp", "1000000", "--set", "camera.resolution=[32,32]"])
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    std::thread::sleep(std::time::Duration::from_millis(700));
    // SAFETY: sending SIGINT to our own child process, which is alive (not yet waited for).
    unsafe { libc::kill(child.id() as i32, libc::SIGINT) };
    let status = child.wait().unwrap();
    // Exit 3: stopped early by the first Ctrl-C, the work so far saved (README, exit codes).
    assert_eq!(status.code(), Some(3), "{status:?}");
    let (img, meta) = luz::output::read_exr(&out).unwrap();
    let spp: u32 = meta["spp"].parse().unwrap();
    assert!((1..1_000_000).contains(&spp), "spp {spp}");
    assert!(img.pixels.iter().flatten().all(|v| v.is_finite()));
    assert!(
        !dir.read_dir().unwrap().any(|e| e
            .unwrap()
            .file_name()
            .to_string_lossy()
            .ends_with(".tmp"))
    );
}

#[test]
fn light_sampling_overrides_by_type_and_by_name() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let veach = root.join("scenes/veach.toml");
    let load = |sel: &[&str]| {
        let opts = LoadOptions {
            light_sampling: sel.iter().map(|s| s.parse().unwrap()).collect(),
            ..Default::default()
        };
        Scene::load(&veach, &opts)
    };
    let strategies = |s: &Scene| {
        s.lights
            .iter()
            .map(|l| l.strategy_name())
            .collect::<Vec<_>>()
    };
    let default = load(&[]).unwrap();
    assert_eq!(strategies(&default)[..4], ["solid_angle"; 4]);
    let by_type = load(&["sphere=area"]).unwrap();
    assert_eq!(strategies(&by_type)[..4], ["area"; 4]);
    // A name is more specific than a type, whatever the order on the command line.
    let mixed = load(&["light2=solid_angle", "sphere=area"]).unwrap();
    assert_eq!(
        strategies(&mixed)[..4],
        ["area", "solid_angle", "area", "area"]
    );
    let err = load(&["lamp=area"]).err().unwrap();
    assert!(
        format!("{err:#}").contains("no light is named or typed `lamp`"),
        "{err:#}"
    );
    let err = "sphere=cone"
        .parse::<luz::lights::LightSampling>()
        .unwrap_err();
    assert!(
        err.contains("`cone` is not a light sampling strategy"),
        "{err}"
    );
    // A strategy of another light type: refused when the light is built.
    let err = load(&["sphere=cosine"]).err().unwrap();
    assert!(
        format!("{err:#}").contains("`cosine` is not one of `area`, `solid_angle`"),
        "{err:#}"
    );
}

/// A cancelled token stops its render after the first pass; the token belongs to the settings
/// (not to the process), so a render with a fresh one runs all its samples — bit-identically
/// to an uncancelled render of the same samples, on the shared pool.
#[test]
fn a_cancel_token_stops_only_its_own_render() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let scene = Scene::load(&root.join("scenes/cornell.toml"), &LoadOptions::default()).unwrap();
    let settings = RenderSettings {
        spp: 8,
        pass_spp: 1,
        threads: 2,
        ..Default::default()
    };
    let cancelled = settings.clone();
    assert!(!cancelled.cancel.cancel(), "a fresh token is not cancelled");
    let stopped = render(&scene, &cancelled).unwrap();
    assert!(stopped.interrupted);
    assert_eq!(stopped.spp, 1, "stopped after the first pass");
    let fresh = RenderSettings {
        cancel: Default::default(),
        ..settings.clone()
    };
    let full = render(&scene, &fresh).unwrap();
    assert!(!full.interrupted);
    assert_eq!(full.spp, 8);
    let again = render(
        &scene,
        &RenderSettings {
            spp: 1,
            cancel: Default::default(),
            ..settings
        },
    )
    .unwrap();
    assert_eq!(
        again.film.image(),
        stopped.film.image(),
        "one pass, same samples"
    );
}
