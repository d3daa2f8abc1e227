//! Hostile input (issue #12): one regression test per class of crash, silent wrong image and
//! clobbered file, through the `luz` binary (exit codes and messages) with an explicit
//! `--max-memory`. Each was seen failing at commit fc7f004 unless its comment says otherwise.

mod common;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::time::{Duration, Instant};

use common::scenes::{repo, temp_dir};
use luz::tools::fuzz::cases::{ply_huge_claim, png_claim};

const CAMERA: &str = "[camera]\nfrom = [0, 0, 4]\nto = [0, 0, 0]\nresolution = [8, 8]\n";
const LIGHT: &str = "[[lights]]\ntype = \"point\"\nposition = [0, 0, 3]\nintensity = [5, 5, 5]\n";
const QUAD: &str = "[[shapes]]\ntype = \"quad\"\n";

fn luz_in(dir: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_luz"))
        .args(args)
        .args(["--max-memory", "2G"])
        .current_dir(dir)
        .output()
        .expect("run luz")
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Writes `scene` (and `files`) into a fresh folder and renders it to `out/x.exr`.
fn render(name: &str, scene: &str, files: &[(&str, &[u8])], extra: &[&str]) -> (PathBuf, Output) {
    let dir = temp_dir(&format!("hostile-{name}"));
    std::fs::write(dir.join("s.toml"), scene).unwrap();
    for (f, b) in files {
        std::fs::write(dir.join(f), b).unwrap();
    }
    let mut args = vec![
        "render",
        "s.toml",
        "-o",
        "out/x.exr",
        "--spp",
        "2",
        "--threads",
        "1",
    ];
    args.extend_from_slice(extra);
    let o = luz_in(&dir, &args);
    (dir, o)
}

/// Exit 2 and every `needle` in the message (which names the scene file).
fn refused(name: &str, scene: &str, files: &[(&str, &[u8])], needles: &[&str]) {
    let (_, o) = render(name, scene, files, &[]);
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{name}: expected exit 2: {e}");
    assert!(!e.contains("panicked"), "{name}: {e}");
    for n in needles {
        assert!(e.contains(n), "{name}: expected `{n}` in: {e}");
    }
}

/// Exit 0 with a finite, non-negative image; returns stderr.
fn renders(name: &str, scene: &str, files: &[(&str, &[u8])], extra: &[&str]) -> String {
    let (dir, o) = render(name, scene, files, extra);
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(0), "{name}: {e}");
    let (img, _) = luz::output::read_exr(&dir.join("out/x.exr")).unwrap();
    assert!(
        img.pixels
            .iter()
            .flatten()
            .all(|v| v.is_finite() && *v >= 0.0),
        "{name}: bad pixels"
    );
    e
}

#[test]
fn camera_frames_top_down_is_rendered_degenerate_ones_are_refused() {
    for from in ["[0, 5, 0]", "[0, -5, 0]"] {
        let scene =
            format!("[camera]\nfrom = {from}\nto = [0, 0, 0]\nresolution = [8, 8]\n{QUAD}{LIGHT}");
        let e = renders("topdown", &scene, &[], &["-v"]);
        assert!(e.contains("default up (+Y) is parallel"), "{e}");
    }
    for (cam, what) in [
        ("from = [1, 2, 3]\nto = [1, 2, 3]", "are the same point"),
        (
            "from = [0, 0, 5]\nto = [0, 0, 0]\nup = [0, 0, 2]",
            "`camera.up`",
        ),
        (
            "from = [0, 0, 5]\nto = [0, 0, 0]\nup = [0, 0, 0]",
            "nonzero direction",
        ),
    ] {
        let scene = format!("[camera]\n{cam}\n{QUAD}{LIGHT}");
        refused("frame", &scene, &[], &["s.toml", what]);
    }
}

#[test]
fn degenerate_lens_and_orthographic_values_are_refused_naming_the_field() {
    let cam = "[camera]\nfrom = [0, 0, 5]\nto = [0, 0, 0]\nresolution = [8, 8]\n";
    for (extra, what) in [
        (
            "type = \"thinlens\"\naperture_radius = -0.1\nfocus_distance = 2",
            "`camera.aperture_radius` is -0.1",
        ),
        (
            "type = \"thinlens\"\naperture_radius = 0.1\nfocus_distance = 0",
            "`camera.focus_distance` is 0",
        ),
        (
            "type = \"thinlens\"\naperture_radius = 0.1\nfocus_distance = -3",
            "`camera.focus_distance` is -3",
        ),
        (
            "type = \"thinlens\"\nfocus_distance = 2",
            "`camera.aperture_radius` is missing",
        ),
        (
            "type = \"orthographic\"\nscale = [0, 1]",
            "`camera.scale` is [0, 1]",
        ),
        (
            "type = \"orthographic\"\nscale = [1, -2]",
            "`camera.scale` is [1, -2]",
        ),
        (
            "type = \"orthographic\"\nscale = [1e30, 1]",
            "`camera.scale`",
        ),
        (
            "aperture_radius = 0.1",
            "`camera.aperture_radius` applies to",
        ),
        ("scale = [1, 1]", "`camera.scale` applies to"),
        (
            "type = \"orthographic\"\nprincipal_point = [0.1, 0]",
            "`camera.principal_point` applies to",
        ),
        ("principal_point = [1e9, 0]", "`camera.principal_point`"),
        ("type = \"fisheye\"", "unknown variant `fisheye`"),
        ("type = \"fisheye\"", "field `camera.type`"),
    ] {
        let scene = format!("{cam}{extra}\n{QUAD}{LIGHT}");
        refused("lens", &scene, &[], &["s.toml", what]);
    }
    let ok =
        format!("{cam}type = \"thinlens\"\naperture_radius = 0\nfocus_distance = 5\n{QUAD}{LIGHT}");
    renders("pinhole-lens", &ok, &[], &[]);
}

#[test]
fn coordinates_beyond_the_documented_range_are_refused() {
    let far_light = format!(
        "{CAMERA}{QUAD}[[lights]]\ntype = \"point\"\nposition = [0, 0, 2e19]\nintensity = [1, 1, 1]\n"
    );
    refused("far-light", &far_light, &[], &["lights[0]", "within ±1e15"]);
    let far_cam = format!("[camera]\nfrom = [0, 0, 1e19]\nto = [0, 0, 0]\n{QUAD}{LIGHT}");
    refused("far-camera", &far_cam, &[], &["camera.from", "±1e15"]);
    let offset = format!("{CAMERA}[render]\nray_offset = 1e30\n{QUAD}{LIGHT}");
    refused("offset", &offset, &[], &["render.ray_offset"]);
    let sphere = format!("{CAMERA}[[shapes]]\ntype = \"sphere\"\ncenter = [0, 0, 1e18]\n{LIGHT}");
    refused("far-sphere", &sphere, &[], &["shapes[0]", "±1e15"]);
    let big = format!("{CAMERA}[[shapes]]\ntype = \"sphere\"\nradius = 1e39\n{LIGHT}");
    refused("f32-overflow", &big, &[], &["1e39", "f32 range"]);
    let product = format!(
        "{CAMERA}[[shapes]]\ntype = \"sphere\"\n[shapes.emitter]\nemission = [1e38, 1, 1]\nemission_scale = 1e38\n"
    );
    refused("emission-product", &product, &[], &["overflow f32"]);
}

#[test]
fn claimed_sizes_are_checked_before_allocation() {
    let ply = format!("{CAMERA}[[shapes]]\ntype = \"ply\"\nfile = \"m.ply\"\n{LIGHT}");
    refused(
        "ply-claim",
        &ply,
        &[("m.ply", &ply_huge_claim())],
        &["m.ply", "memory estimate", "MB"],
    );
    let png = png_claim(100_000, 100_000);
    let env = format!("{CAMERA}{QUAD}[[lights]]\ntype = \"envmap\"\nfile = \"big.png\"\n");
    refused(
        "png-env",
        &env,
        &[("big.png", &png)],
        &["big.png", "memory estimate"],
    );
    let tex = format!(
        "{CAMERA}{QUAD}material = \"t\"\n[materials.t]\ntype = \"diffuse\"\nreflectance = {{ texture = \"big.png\" }}\n{LIGHT}"
    );
    refused(
        "png-tex",
        &tex,
        &[("big.png", &png)],
        &["big.png", "memory estimate"],
    );
    // A claim that fits in memory but not in the file (deflate expands at most 1032×).
    refused(
        "png-file",
        &tex,
        &[("big.png", &png_claim(4000, 4000))],
        &["big.png", "truncated or corrupt"],
    );
    let hdr =
        b"#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n-Y 2000000000 +X 2000000000\n\x02\x02\x00\x10";
    let env = format!("{CAMERA}{QUAD}[[lights]]\ntype = \"envmap\"\nfile = \"big.hdr\"\n");
    refused(
        "hdr",
        &env,
        &[("big.hdr", hdr)],
        &["big.hdr", "memory estimate"],
    );
    let sky = repo().join("scenes/textures/sky.exr");
    let table = format!(
        "{CAMERA}{QUAD}[[lights]]\ntype = \"envmap\"\nfile = \"{}\"\ntable = [100000, 100000]\n",
        sky.display()
    );
    refused("table", &table, &[], &["table", "65536"]);
    let film = format!(
        "[camera]\nfrom = [0, 0, 4]\nto = [0, 0, 0]\nresolution = [46000, 46000]\n{QUAD}{LIGHT}"
    );
    refused(
        "film",
        &film,
        &[],
        &["camera.resolution", "memory estimate", "2147.5 MB"],
    );
}

#[test]
fn non_regular_files_are_refused_quickly() {
    let t = Instant::now();
    for (kind, table) in [
        ("ply", "[[shapes]]\ntype = \"ply\"\nfile = \"/dev/zero\"\n"),
        ("obj", "[[shapes]]\ntype = \"obj\"\nfile = \"/dev/zero\"\n"),
        (
            "env",
            "[[lights]]\ntype = \"envmap\"\nfile = \"/dev/zero\"\n",
        ),
        (
            "tex",
            "[[shapes]]\ntype = \"quad\"\nmaterial = \"t\"\n[materials.t]\ntype = \"diffuse\"\nreflectance = { texture = \"/dev/zero\" }\n",
        ),
    ] {
        refused(
            kind,
            &format!("{CAMERA}{table}{LIGHT}"),
            &[],
            &["/dev/zero"],
        );
    }
    let dir = temp_dir("hostile-devzero");
    let o = luz_in(&dir, &["render", "/dev/zero", "-o", "x.exr"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(
        t.elapsed() < Duration::from_secs(60),
        "bounded reads: {:?}",
        t.elapsed()
    );
}

fn gz(data: &[u8]) -> Vec<u8> {
    use std::io::Write;
    let mut e = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::default());
    e.write_all(data).unwrap();
    e.finish().unwrap()
}

const TRI_PLY: &str = "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n\
    property float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n\
    -1 -1 0\n1 -1 0\n0 1 0\n";

#[test]
fn ply_integrity_gzip_crc_trailer_and_fractional_indices() {
    let scene = format!("{CAMERA}[[shapes]]\ntype = \"ply\"\nfile = \"m.ply.gz\"\n{LIGHT}");
    let good = gz(format!("{TRI_PLY}3 0 1 2\n").as_bytes());
    renders("gz-good", &scene, &[("m.ply.gz", &good)], &[]);
    let mut bad_crc = good.clone();
    let n = bad_crc.len();
    bad_crc[n - 8] ^= 0x5a;
    refused(
        "gz-crc",
        &scene,
        &[("m.ply.gz", &bad_crc)],
        &["m.ply.gz", "corrupt"],
    );
    let cut = &good[..good.len() - 8];
    refused("gz-trailer", &scene, &[("m.ply.gz", cut)], &["m.ply.gz"]);
    let ply = format!("{CAMERA}[[shapes]]\ntype = \"ply\"\nfile = \"m.ply\"\n{LIGHT}");
    let frac = format!("{TRI_PLY}3 0 1.5 2\n");
    refused(
        "frac",
        &ply,
        &[("m.ply", frac.as_bytes())],
        &["m.ply", "vertex index 1.5"],
    );
    let count = format!("{TRI_PLY}2.5 0 1 2\n");
    refused(
        "frac-count",
        &ply,
        &[("m.ply", count.as_bytes())],
        &["m.ply", "list length of 2.5"],
    );
}

#[test]
fn reflectance_and_emission_ranges_in_toml_and_mtl() {
    for (mat, what) in [
        (
            "type = \"diffuse\"\nreflectance = [-0.5, 0.5, 0.5]",
            "reflectance",
        ),
        ("type = \"plastic\"\nreflectance = [2, 2, 2]", "reflectance"),
        // The materials Mitsuba XML loads into (an XML scene's values are clamped before).
        (
            "type = \"mitsuba_plastic\"\ndiffuse_reflectance = [1.5, 0.5, 0.5]",
            "diffuse_reflectance",
        ),
        (
            "type = \"mitsuba_conductor\"\nspecular_reflectance = [0.5, -0.1, 0.5]",
            "specular_reflectance",
        ),
        (
            "type = \"mask\"\nopacity = [1.2, 1.2, 1.2]\nmaterial = { type = \"diffuse\" }",
            "opacity",
        ),
    ] {
        let scene = format!("{CAMERA}{QUAD}material = \"m\"\n[materials.m]\n{mat}\n{LIGHT}");
        refused("refl", &scene, &[], &["material `m`", what, "[0, 1]"]);
    }
    let neg = format!("{CAMERA}{QUAD}[shapes.emitter]\nemission = [-1, 1, 1]\n");
    refused("emit", &neg, &[], &["emission", "≥ 0"]);
    let neg_point = format!(
        "{CAMERA}{QUAD}[[lights]]\ntype = \"point\"\nposition = [0, 0, 1]\npower = [-1, 1, 1]\n"
    );
    refused("power", &neg_point, &[], &["lights[0]", "power"]);
    let obj = "mtllib m.mtl\nv -1 -1 0\nv 1 -1 0\nv 0 1 0\nusemtl a\nf 1 2 3\n";
    for (mtl, ka, what) in [
        ("Kd nan 0.5 0.5", false, "`Kd`"),
        ("Kd -1 0.5 0.5", false, "`Kd`"),
        ("Ks 2 2 2", false, "`Ks`"),
        ("Ke -1 0 0", false, "`Ke`"),
        ("Ka -3 0 0", true, "`Ka`"),
    ] {
        let scene = format!(
            "{CAMERA}[[shapes]]\ntype = \"obj\"\nfile = \"m.obj\"\nemission_from_ka = {ka}\n{LIGHT}"
        );
        let m = format!("newmtl a\n{mtl}\n");
        refused(
            "mtl",
            &scene,
            &[("m.obj", obj.as_bytes()), ("m.mtl", m.as_bytes())],
            &["m.obj", what],
        );
    }
}

#[test]
fn missing_or_garbage_mtl_and_failed_textures_are_errors() {
    let scene = format!("{CAMERA}[[shapes]]\ntype = \"obj\"\nfile = \"m.obj\"\n{LIGHT}");
    let obj = "mtllib m.mtl\nv -1 -1 0\nv 1 -1 0\nv 0 1 0\nusemtl a\nf 1 2 3\n";
    refused(
        "no-mtl",
        &scene,
        &[("m.obj", obj.as_bytes())],
        &["m.obj", "m.mtl"],
    );
    let garbage: Vec<u8> = (0..400u32).map(|i| (i * 97 % 256) as u8).collect();
    refused(
        "garbage-mtl",
        &scene,
        &[("m.obj", obj.as_bytes()), ("m.mtl", &garbage)],
        &["m.obj", "MTL"],
    );
    refused(
        "usemtl",
        &scene,
        &[
            ("m.obj", obj.as_bytes()),
            ("m.mtl", b"newmtl b\nKd 1 1 1\n"),
        ],
        &["usemtl a"],
    );
    // A truncated texture is an error at load, not black pixels with a warning.
    let mut png = Vec::new();
    {
        let mut e = png::Encoder::new(&mut png, 32, 32);
        e.set_color(png::ColorType::Rgb);
        let mut w = e.write_header().unwrap();
        let data: Vec<u8> = (0..32 * 32 * 3).map(|i| (i * 31 % 253) as u8).collect();
        w.write_image_data(&data).unwrap();
    }
    let cut = &png[..png.len() * 6 / 10];
    let tex = format!(
        "{CAMERA}{QUAD}material = \"t\"\n[materials.t]\ntype = \"diffuse\"\nreflectance = {{ texture = \"t.png\" }}\n{LIGHT}"
    );
    refused("truncated-tex", &tex, &[("t.png", cut)], &["t.png"]);
}

#[test]
fn reflectance_textures_are_sanitised_with_a_warning() {
    let dir = temp_dir("hostile-texels");
    let img = luz::output::RgbImage {
        width: 4,
        height: 2,
        pixels: vec![
            [f32::NAN, 0.5, 0.5],
            [-1.0, 0.2, 0.2],
            [3.0, 0.1, 0.1],
            [0.4; 3],
            [0.4; 3],
            [0.4; 3],
            [0.4; 3],
            [f32::INFINITY, 0.0, 0.0],
        ],
    };
    luz::output::write_exr(&dir.join("bad.exr"), &img, &Default::default()).unwrap();
    let bytes = std::fs::read(dir.join("bad.exr")).unwrap();
    let tex = format!(
        "{CAMERA}{QUAD}material = \"t\"\n[materials.t]\ntype = \"diffuse\"\nreflectance = {{ texture = \"bad.exr\" }}\n{LIGHT}"
    );
    let e = renders("texels", &tex, &[("bad.exr", &bytes)], &[]);
    assert!(
        e.contains("texel(s) outside [0, 1] or non-finite, clamped"),
        "{e}"
    );
    let emit = format!("{CAMERA}{QUAD}[shapes.emitter]\nemission = {{ texture = \"bad.exr\" }}\n");
    let e = renders("emit-texels", &emit, &[("bad.exr", &bytes)], &[]);
    assert!(e.contains("negative or non-finite"), "{e}");
}

#[test]
fn transforms_zero_axis_world_scale_and_no_lights() {
    let quad = format!(
        "{CAMERA}[[shapes]]\ntype = \"quad\"\ntransform = [{{ rotate = {{ axis = [0, 0, 0], angle = 45 }} }}]\n{LIGHT}"
    );
    refused("axis", &quad, &[], &["rotate.axis", "nonzero"]);
    let zero = format!("{CAMERA}{QUAD}{LIGHT}[[world]]\nscale = 0\n");
    refused("world0", &zero, &[], &["world", "scale of 0"]);
    let huge = format!("{CAMERA}{QUAD}{LIGHT}[[world]]\nscale = 1e30\n");
    let (_, o) = render("world-huge", &huge, &[], &[]);
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{e}");
    assert!(!e.contains("uniformly") && e.contains("±1e15"), "{e}");
    let dark = format!("{CAMERA}{QUAD}");
    let e = renders("no-lights", &dark, &[], &[]);
    assert!(e.contains("no lights"), "{e}");
}

/// Disks and cylinders: bad radii, axes, placements, emitters and far boxes are refused
/// naming the entry and field (exit 2); a valid pair with a shape light renders.
#[test]
fn disk_and_cylinder_parameters_are_checked() {
    let shape = |body: &str| format!("{CAMERA}[[shapes]]\n{body}\n{LIGHT}");
    for (name, body, needles) in [
        (
            "disk-radius",
            "type = \"disk\"\nradius = -1",
            &["shapes[0]", "`radius`", "-1"][..],
        ),
        (
            "disk-center",
            "type = \"disk\"\ncenter = [0, nan, 0]",
            &["shapes[0].center[1]"],
        ),
        (
            "disk-far",
            "type = \"disk\"\ncenter = [0, 0, 1e18]",
            &["shapes[0]", "±1e15"],
        ),
        (
            "disk-flat",
            "type = \"disk\"\ntransform = [{ scale = [1, 1, 0] }]",
            &["scale"],
        ),
        (
            "disk-field",
            "type = \"disk\"\nheight = 2",
            &["unknown field `height`"],
        ),
        (
            "cyl-axis",
            "type = \"cylinder\"\np0 = [1, 2, 3]\np1 = [1, 2, 3]",
            &["`p0`", "`p1`"],
        ),
        (
            "cyl-radius",
            "type = \"cylinder\"\nradius = 0",
            &["`radius`", "> 0"],
        ),
        (
            "cyl-uneven",
            "type = \"cylinder\"\ntransform = [{ scale = [1, 2, 1] }]",
            &["shapes[0]", "unevenly"],
        ),
        (
            "cyl-mirror",
            "type = \"cylinder\"\ntransform = [{ scale = [-1, 1, 1] }]",
            &["mirrors"],
        ),
        (
            "cyl-texture",
            "type = \"cylinder\"\n[shapes.emitter]\nemission = { texture = \"x.exr\" }",
            &["textured emission", "cylinder"],
        ),
        (
            "disk-sampling",
            "type = \"disk\"\n[shapes.emitter]\nemission = [1, 1, 1]\nsampling = \"spherical\"",
            &["emitter.sampling", "area"],
        ),
    ] {
        refused(name, &shape(body), &[], needles);
    }
    let ok = format!(
        "{CAMERA}[[shapes]]\ntype = \"disk\"\nradius = 0.5\nflip_normals = true\n\
         [[shapes]]\ntype = \"cylinder\"\np0 = [0, -1, 0]\np1 = [0, 1, 0]\nradius = 0.2\n\
         [shapes.emitter]\nemission = [3, 3, 3]\ntwo_sided = true\n"
    );
    renders("disk-cylinder", &ok, &[], &[]);
}

/// A Mitsuba `.serialized` mesh that is truncated, of another format, or indexed beyond its
/// meshes is refused naming the entry and the defect (exit 2); the whole file renders.
#[test]
fn serialized_meshes_are_checked() {
    use luz::scene::serialized::{SerializedMesh, write};
    let tri = SerializedMesh {
        name: "t".into(),
        positions: vec![[-1.0, -1.0, 0.0], [1.0, -1.0, 0.0], [0.0, 1.0, 0.0]],
        normals: None,
        texcoords: None,
        faces: vec![[0, 1, 2]],
    };
    let file = write(&[tri]);
    let scene = |index: u32| {
        format!(
            "{CAMERA}[[shapes]]\ntype = \"serialized\"\nfile = \"m.serialized\"\nshape_index = {index}\n{LIGHT}"
        )
    };
    let cut = &file[..file.len() / 2];
    refused(
        "ser-cut",
        &scene(0),
        &[("m.serialized", cut)],
        &["shapes[0]", "ends"],
    );
    refused(
        "ser-index",
        &scene(1),
        &[("m.serialized", &file)],
        &["`shape_index` 1"],
    );
    let text: &[u8] = b"ply\nformat ascii 1.0\n";
    refused(
        "ser-format",
        &scene(0),
        &[("m.serialized", text)],
        &["not a Mitsuba"],
    );
    renders("ser-ok", &scene(0), &[("m.serialized", &file)], &[]);
}

/// Every documented default holds with or without its table (the `[film]` jitter bug): a
/// scene without `[film]` renders exactly like one with an empty `[film]` table.
#[test]
fn defaults_hold_without_their_table() {
    let base = format!("{CAMERA}{QUAD}{LIGHT}");
    let (a, oa) = render("film-absent", &base, &[], &[]);
    let (b, ob) = render("film-empty", &format!("{base}[film]\n"), &[], &[]);
    let (c, oc) = render(
        "film-centres",
        &format!("{base}[film]\njitter = false\n"),
        &[],
        &[],
    );
    assert!(oa.status.success() && ob.status.success() && oc.status.success());
    let img = |d: &Path| luz::output::read_exr(&d.join("out/x.exr")).unwrap().0;
    assert_eq!(img(&a), img(&b), "no [film] = empty [film]");
    assert_ne!(img(&a), img(&c), "the default jitters");
}

#[test]
fn command_line_values_are_checked() {
    let dir = temp_dir("hostile-cli");
    let scene = repo().join("scenes/cornell.toml");
    let s = scene.to_str().unwrap();
    let small = ["--set", "camera.resolution=[8,8]", "-o", "out/x.exr"];
    for (args, what) in [
        (vec!["render", s, "--spp", "0"], "at least 1"),
        (vec!["reference", s, "--spp", "0"], "at least 1"),
        (vec!["render", s, "--time", "nan"], "seconds"),
        (vec!["render", s, "--time", "inf"], "seconds"),
        (vec!["render", s, "--threads", "10000"], "at most 1024"),
        (
            vec![
                "converge",
                s,
                "--reference",
                s,
                "--variant",
                "a=",
                "--spp",
                "0",
            ],
            "at least 1",
        ),
        (
            vec!["sky", "-o", "out/sky.exr", "--width", "4294967295"],
            "--width",
        ),
    ] {
        let mut a = args.clone();
        if a[0] != "sky" && a[0] != "converge" {
            a.extend_from_slice(&small);
        }
        let o = luz_in(&dir, &a);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", stderr(&o));
        assert!(stderr(&o).contains(what), "{args:?}: {}", stderr(&o));
    }
    // The README's form of --crop, and diff --window in the same form.
    let mut a = vec!["render", s, "--spp", "1", "--crop", "2,2,6,6"];
    a.extend_from_slice(&small);
    let o = luz_in(&dir, &a);
    assert!(o.status.success(), "{}", stderr(&o));
    let x = dir.join("out/x.exr");
    let o = luz_in(
        &dir,
        &[
            "diff",
            x.to_str().unwrap(),
            x.to_str().unwrap(),
            "--window",
            "0,0,2,2",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    // bvh-check on a mesh of zero size.
    std::fs::write(dir.join("p.obj"), "v 1 1 1\nv 1 1 1\nv 1 1 1\nf 1 2 3\n").unwrap();
    let o = luz_in(&dir, &["bvh-check", "p.obj", "--rays", "100"]);
    assert!(o.status.code().is_some_and(|c| c <= 2), "{}", stderr(&o));
}

#[test]
fn output_paths_are_checked_before_the_render() {
    let dir = temp_dir("hostile-out");
    std::fs::write(dir.join("s.toml"), format!("{CAMERA}{QUAD}{LIGHT}")).unwrap();
    let before = std::fs::read(dir.join("s.toml")).unwrap();
    for (out, what) in [
        ("s.toml", "luz writes .exr"),
        ("x.jpg", "luz writes .exr"),
        ("out/", "is a directory"),
        ("/proc/luz-x.exr", "not writable"),
    ] {
        let o = luz_in(&dir, &["render", "s.toml", "-o", out, "--spp", "1"]);
        assert_eq!(o.status.code(), Some(2), "{out}: {}", stderr(&o));
        assert!(stderr(&o).contains(what), "{out}: {}", stderr(&o));
    }
    assert_eq!(
        std::fs::read(dir.join("s.toml")).unwrap(),
        before,
        "the scene is intact"
    );
    let names: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert!(
        names.iter().all(|n| !n.contains(".tmp")),
        "no stray temporary files: {names:?}"
    );
    // An input of the scene, as an EXR path: refused too.
    let sky = repo().join("scenes/textures/sky.exr");
    std::fs::copy(&sky, dir.join("sky.exr")).unwrap();
    std::fs::write(
        dir.join("e.toml"),
        format!("{CAMERA}{QUAD}[[lights]]\ntype = \"envmap\"\nfile = \"sky.exr\"\n"),
    )
    .unwrap();
    let o = luz_in(&dir, &["render", "e.toml", "-o", "sky.exr", "--spp", "1"]);
    assert!(
        stderr(&o).contains("an input of the scene"),
        "{}",
        stderr(&o)
    );
    // film.output replaces only files luz wrote.
    std::fs::write(dir.join("victim.png"), b"someone's file").unwrap();
    std::fs::write(
        dir.join("f.toml"),
        format!("{CAMERA}{QUAD}{LIGHT}[film]\noutput = \"victim.png\"\n"),
    )
    .unwrap();
    let o = luz_in(&dir, &["render", "f.toml", "--spp", "1"]);
    assert!(stderr(&o).contains("not written by luz"), "{}", stderr(&o));
    assert_eq!(
        std::fs::read(dir.join("victim.png")).unwrap(),
        b"someone's file"
    );
    std::fs::write(
        dir.join("g.toml"),
        format!("{CAMERA}{QUAD}{LIGHT}[film]\noutput = \"mine.exr\"\n"),
    )
    .unwrap();
    for _ in 0..2 {
        let o = luz_in(&dir, &["render", "g.toml", "--spp", "1"]);
        assert!(
            o.status.success(),
            "luz may replace its own output: {}",
            stderr(&o)
        );
    }
}

fn wait_with_timeout(child: &mut std::process::Child, limit: Duration) -> std::process::ExitStatus {
    let t = Instant::now();
    loop {
        if let Some(s) = child.try_wait().unwrap() {
            return s;
        }
        assert!(t.elapsed() < limit, "luz did not stop");
        std::thread::sleep(Duration::from_millis(10));
    }
}

/// SIGTERM saves like the first Ctrl-C (exit 3, image written); a second one quits (143);
/// a part stopped early exits 3 so that an `afterok` merge does not start.
#[test]
fn exit_codes_and_sigterm() {
    let dir = temp_dir("hostile-signals");
    let scene = repo().join("scenes/cornell.toml");
    let s = scene.to_str().unwrap();
    let spawn = |out: &str, res: &str| {
        Command::new(env!("CARGO_BIN_EXE_luz"))
            .args([
                "render",
                s,
                "-o",
                out,
                "--spp",
                "100000",
                "--threads",
                "1",
                "--set",
                res,
            ])
            .current_dir(&dir)
            .stderr(std::process::Stdio::null())
            .spawn()
            .unwrap()
    };
    let mut c = spawn("a.exr", "camera.resolution=[64,64]");
    std::thread::sleep(Duration::from_millis(1500));
    // SAFETY: our own child, not yet reaped.
    unsafe { libc::kill(c.id() as i32, libc::SIGTERM) };
    let st = wait_with_timeout(&mut c, Duration::from_secs(60));
    assert_eq!(st.code(), Some(3));
    assert!(dir.join("a.exr").exists() && dir.join("a.png").exists());
    // 1024²: both signals arrive inside the first pass.
    let mut c = spawn("b.exr", "camera.resolution=[1024,1024]");
    std::thread::sleep(Duration::from_millis(1500));
    // SAFETY: as above.
    unsafe { libc::kill(c.id() as i32, libc::SIGTERM) };
    // Apart, so the two are not merged into one pending signal.
    std::thread::sleep(Duration::from_millis(300));
    // SAFETY: as above.
    unsafe { libc::kill(c.id() as i32, libc::SIGTERM) };
    let st = wait_with_timeout(&mut c, Duration::from_secs(60));
    assert_eq!(st.code(), Some(143));
    let o = luz_in(
        &dir,
        &[
            "render",
            s,
            "--set",
            "camera.resolution=[8,8]",
            "--part",
            "0/2",
            "--spp",
            "8",
            "--time",
            "0",
            "-o",
            "p.exr",
        ],
    );
    assert_eq!(o.status.code(), Some(3), "{}", stderr(&o));
    let o = luz_in(
        &dir,
        &[
            "render",
            s,
            "--set",
            "camera.resolution=[8,8]",
            "--spp",
            "2",
            "--time",
            "0",
            "-o",
            "t.exr",
        ],
    );
    assert_eq!(
        o.status.code(),
        Some(0),
        "a plain render stopped by --time is complete"
    );
}

/// An env map whose warp (8 bytes per texel) would take the load past `--max-memory` is
/// refused with the estimate before the warp is allocated; the same map renders with a
/// strategy that builds nothing. (A one-channel PNG: the image's own check is then smaller
/// than the image and its warp together.)
#[test]
fn env_map_warp_is_checked_against_the_memory_limit() {
    let dir = temp_dir("hostile-warp-memory");
    let img = image::GrayImage::from_fn(512, 256, |x, y| image::Luma([((x ^ y) & 255) as u8]));
    img.save(dir.join("m.png")).unwrap();
    let scene = format!(
        "[camera]\nfrom = [0, 0, 3]\nto = [0, 0, 0]\nresolution = [8, 8]\n{QUAD}\
         [[lights]]\ntype = \"envmap\"\nfile = \"m.png\"\n"
    );
    std::fs::write(dir.join("s.toml"), scene).unwrap();
    let run = |strategy: &str| {
        Command::new(env!("CARGO_BIN_EXE_luz"))
            .args(["render", "s.toml", "-o", "out/x.exr", "--spp", "1"])
            .args(["--light-sampling", &format!("envmap={strategy}")])
            .args(["--max-memory", "2400K"])
            .current_dir(&dir)
            .output()
            .expect("run luz")
    };
    let o = run("warp");
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{e}");
    assert!(e.contains("memory estimate") && e.contains("warp"), "{e}");
    let o = run("uniform");
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
}
