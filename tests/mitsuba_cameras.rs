//! The camera and shape scenes of `tests/mitsuba_cameras/` (orthographic, thinlens,
//! perspective with a principal point; ply, serialized, rectangle, sphere, cube, disk and
//! cylinder shapes and their area lights; flip_normals, an hdrfilm crop; the thindielectric,
//! blendbsdf, normalmap and bumpmap BSDFs; a mesh_attribute texture; spot and projector
//! lights; instances; every parameter off its default; the pixel-filter scenes `*_splat.xml`
//! are judged in
//! `tests/mitsuba_blocks.rs`):
//! Mitsuba's z-test against Mitsuba 3.9.1
//! references (made by `tests/mitsuba_cameras/make_refs.py`, committed in
//! `tests/mitsuba_cameras/refs/` and checked against the scenes they were made from), with a
//! planted defect per camera that must fail; thread-count determinism of a thin-lens render; and `luz convert`'s round trip of each scene (the same
//! description and the same image).

use std::path::{Path, PathBuf};
use std::process::Command;

use luz::mitsuba::{Plant, plugins, to_toml, xml};
use luz::settings::Core;

mod common;
use common::camera_refs;

const SCENES: [&str; 28] = [
    "test_orthographic_path",
    "test_thinlens_path",
    "test_perspective_ppo_path",
    "test_rfilter_gaussian_splat",
    "test_rfilter_tent_splat",
    "test_rfilter_mitchell_splat",
    "test_rfilter_lanczos_splat",
    "test_shape_ply_path",
    "test_shape_rectangle_path",
    "test_shape_sphere_path",
    "test_shape_sphere_emitter_path",
    "test_shape_cube_path",
    "test_shape_disk_path",
    "test_shape_cylinder_path",
    "test_shape_serialized_path",
    "test_shape_disk_emitter_path",
    "test_shape_cylinder_emitter_path",
    "test_shape_flip_normals_path",
    "test_film_crop_path",
    "test_bsdf_thindielectric_path",
    "test_emitter_spot_path",
    "test_emitter_projector_path",
    "test_bsdf_blendbsdf_path",
    "test_shape_instance_path",
    "test_shape_ply_normals_path",
    "test_bsdf_normalmap_path",
    "test_bsdf_bumpmap_path",
    "test_texture_mesh_attribute_path",
];

fn here() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/mitsuba_cameras")
}

#[test]
fn camera_scenes_match_mitsuba_and_planted_camera_defects_fail() {
    let Some(root) = camera_refs::suite_root() else {
        return;
    };
    let out = Path::new(env!("CARGO_MANIFEST_DIR")).join("target/mitsuba_cameras_out");
    let ok = luz::tools::mitsuba_test::run_suite(root, (0, Core::Scalar), &out, "", true).unwrap();
    assert!(
        ok,
        "a camera scene failed Mitsuba's test or a planted defect passed it (table above)"
    );
}

/// `luz render` of `scene` at 8 spp with `threads`, as f32 bits.
fn render_bits(scene: &Path, threads: &str, exr: &Path) -> Vec<u32> {
    let out = Command::new(env!("CARGO_BIN_EXE_luz"))
        .args(["render", scene.to_str().unwrap(), "--spp", "8"])
        .args(["--threads", threads, "-o", exr.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let (img, _) = luz::output::read_exr(exr).unwrap();
    img.pixels.iter().flatten().map(|v| v.to_bits()).collect()
}

#[test]
fn a_thin_lens_render_is_the_same_on_one_and_two_threads_for_both_samplers() {
    let dir = std::env::temp_dir().join(format!("luz-cameras-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let xml = here().join("test_thinlens_path.xml");
    let toml = dir.join("thinlens.toml");
    let mi = to_toml::convert_file(&xml, &toml, &["spp=8".into()]).unwrap();
    let text = to_toml::to_toml(&mi.file, &toml).unwrap();
    for sampler in ["independent", "sobol"] {
        let t = text.replace(
            "sampler = \"independent\"",
            &format!("sampler = \"{sampler}\""),
        );
        assert!(t.contains(&format!("sampler = \"{sampler}\"")));
        std::fs::write(&toml, t).unwrap();
        let one = render_bits(&toml, "1", &dir.join("one.exr"));
        let two = render_bits(&toml, "2", &dir.join("two.exr"));
        assert!(one.iter().any(|&v| v != 0));
        assert!(one == two, "{sampler}: 1 and 2 threads differ");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn each_camera_scene_converts_to_toml_and_reads_back_the_same() {
    let dir = std::env::temp_dir().join(format!("luz-cameras-convert-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    for name in SCENES {
        let xml_path = here().join(format!("{name}.xml"));
        let doc = xml::parse_file(&xml_path, &[]).unwrap();
        let want = plugins::interpret(&doc, &dir.canonicalize().unwrap(), Plant::None)
            .unwrap()
            .file;
        let text = to_toml::to_toml(&want, &dir.join(format!("{name}.toml"))).unwrap();
        let got = luz::scene::parse(&text, &[]).unwrap();
        assert_eq!(got, want, "{name}: the TOML reads back differently");
        // The converted scene renders as the XML does, bit for bit.
        let toml = dir.join(format!("{name}.toml"));
        to_toml::convert_file(&xml_path, &toml, &[]).unwrap();
        let a = render_bits(&xml_path, "2", &dir.join(format!("{name}-xml.exr")));
        let b = render_bits(&toml, "2", &dir.join(format!("{name}-toml.exr")));
        assert!(
            a.iter().any(|&v| v != 0) && a == b,
            "{name}: XML and TOML renders differ"
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// The references' digests are make_refs.py's (FNV-1a 64, Fowler–Noll–Vo's test vectors), and
/// a scene or support file changed after its reference was made is found stale.
#[test]
fn stale_camera_references_are_found() {
    use camera_refs::{FNV_OFFSET, fnv1a64, stale};
    assert_eq!(fnv1a64(b"", FNV_OFFSET), 0xcbf2_9ce4_8422_2325);
    assert_eq!(fnv1a64(b"a", FNV_OFFSET), 0xaf63_dc4c_8601_ec8c);
    assert_eq!(fnv1a64(b"foobar", FNV_OFFSET), 0x8594_4171_f739_67e8);
    let src = here();
    if !src.join("refs/MANIFEST").is_file() {
        eprintln!("skipped: no tests/mitsuba_cameras/refs/MANIFEST");
        return;
    }
    let names: Vec<String> = SCENES.iter().map(|s| format!("{s}.xml")).collect();
    assert_eq!(stale(&src, &names), Vec::<String>::new());
    // A copy of the tree with one scene edited, then one support file.
    let dir = std::env::temp_dir().join(format!("luz-cameras-stale-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    assert!(
        Command::new("cp")
            .arg("-r")
            .arg(&src)
            .arg(&dir)
            .status()
            .unwrap()
            .success()
    );
    let edited = dir.join(&names[0]);
    let text = std::fs::read_to_string(&edited).unwrap();
    std::fs::write(&edited, text.replacen('1', "2", 1)).unwrap();
    assert_eq!(stale(&dir, &names), vec![names[0].clone()]);
    std::fs::write(&edited, text).unwrap();
    let mesh = std::fs::read_dir(dir.join("meshes"))
        .unwrap()
        .next()
        .unwrap()
        .unwrap()
        .path();
    let mut bytes = std::fs::read(&mesh).unwrap();
    bytes.push(b'\n');
    std::fs::write(&mesh, bytes).unwrap();
    assert_eq!(
        stale(&dir, &names),
        names,
        "a support file changed: every scene is stale"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
