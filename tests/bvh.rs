//! Large-mesh loading and the Embree/obvhs cross-check: `luz bvh-check` passes on the shared
//! bunny and a dragon decimation, reports a perturbed and a deleted triangle as real
//! disagreements, and instances render the same geometry as flattened copies.
//! Tests that need the shared data skip with a message when it is absent.

mod common;

use std::path::PathBuf;
use std::sync::Arc;

use glam::Vec3;
use luz::accel::embree::{BuildOptions, Device, SceneBuilder};
use luz::geometry::Ray;
use luz::geometry::TriangleBuffers;
use luz::tools::bvh_check::{self, CheckOptions, Class, Mutation, RayKind};

fn shared(rel: &str) -> Option<PathBuf> {
    let base = std::env::var_os("LUZ_SHARED_DATA")
        .map(PathBuf::from)
        .unwrap_or_else(|| common::scenes::repo().join("../shared/data"));
    let p = base.join(rel);
    if p.exists() {
        Some(p)
    } else {
        eprintln!("skipping: shared data {} is absent", p.display());
        None
    }
}

fn check_file(rel: &str, rays: usize) {
    let Some(path) = shared(rel) else { return };
    let (pos, idx, cam) = bvh_check::load_input(&path).unwrap();
    let opts = CheckOptions {
        rays,
        ..Default::default()
    };
    let report = bvh_check::check(&pos, &idx, &cam, &opts, &Mutation::default()).unwrap();
    eprint!("{rel}: {}", report.text());
    for (kind, st) in &report.kinds {
        assert!(
            st.embree_hits > rays / 20,
            "{kind:?}: too few hits to mean anything"
        );
        assert!(
            st.max_dt < 1e-4 * report.diagonal,
            "{kind:?}: {}",
            st.max_dt
        );
    }
    assert_eq!(report.real(), 0, "real disagreements on {rel}");
}

#[test]
fn bvh_check_passes_on_the_bunny() {
    check_file("meshes/stanford-bunny.obj", 200_000);
}

#[test]
fn bvh_check_passes_on_a_dragon_decimation() {
    check_file("meshes/dragon_vrip_res2.ply.gz", 200_000);
}

#[test]
fn bvh_check_has_teeth_a_perturbed_and_a_deleted_triangle_are_real() {
    let Some(path) = shared("meshes/stanford-bunny.obj") else {
        return;
    };
    let (pos, idx, cam) = bvh_check::load_input(&path).unwrap();
    let rays = 40_000;
    // Two triangles that primary rays of the check hit, far apart on the image.
    let tris = Arc::new(TriangleBuffers::new(pos.clone(), idx.clone()).unwrap());
    let mut b = SceneBuilder::new(Device::new().unwrap(), BuildOptions::default()).unwrap();
    b.add_triangles(tris.clone()).unwrap();
    let scene = b.commit().unwrap();
    let prims: Vec<u32> = bvh_check::rays(RayKind::Primary, rays, 1, &cam, &tris)
        .iter()
        .filter_map(|r| scene.intersect(r).map(|h| h.prim_id))
        .collect();
    assert!(prims.len() > 100);
    let (perturbed, deleted) = (prims[prims.len() / 3], prims[2 * prims.len() / 3]);
    assert_ne!(perturbed, deleted);
    let mutation = Mutation {
        perturb: vec![perturbed],
        delete: vec![deleted],
    };
    let opts = CheckOptions {
        rays,
        ..Default::default()
    };
    let report = bvh_check::check(&pos, &idx, &cam, &opts, &mutation).unwrap();
    eprint!("{}", report.text());
    let real: Vec<_> = report.real_disagreements().collect();
    let involves = |p: u32| {
        real.iter()
            .any(|d| d.embree.map(|e| e.1) == Some(p) || d.obvhs.map(|o| o.1) == Some(p))
    };
    assert!(
        involves(perturbed),
        "the perturbed triangle {perturbed} went unnoticed"
    );
    assert!(
        involves(deleted),
        "the deleted triangle {deleted} went unnoticed"
    );
    // And nothing else is called real.
    assert!(
        real.iter().all(|d| [d.embree, d.obvhs]
            .iter()
            .flatten()
            .any(|h| h.1 == perturbed || h.1 == deleted)),
        "real disagreements beyond the two altered triangles"
    );
    let _ = Class::Real;
}

#[test]
fn bvh_check_cli_exits_zero_on_a_mesh_and_reports_every_ray_set() {
    let Some(path) = shared("meshes/dragon_vrip_res4.ply.gz") else {
        return;
    };
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_luz"))
        .args(["bvh-check", path.to_str().unwrap(), "--rays", "20000"])
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    eprintln!("{text}{}", String::from_utf8_lossy(&out.stderr));
    assert!(out.status.success());
    for k in ["primary", "random", "surface", "real 0", "11102 triangles"] {
        assert!(text.contains(k), "missing `{k}`");
    }
}

const CAMERA: &str =
    "[camera]\nfrom = [0.0, 0.15, 0.5]\nto = [0.0, 0.12, 0.0]\nresolution = [32, 32]\n";

/// The same dragon placed three times: as instances of one named mesh, and as three PLY shapes
/// with the same transforms. Every ray must see the same surface.
#[test]
fn instances_match_flattened_copies_and_store_the_mesh_once() {
    let Some(ply) = shared("meshes/dragon_vrip_res4.ply.gz") else {
        return;
    };
    let file = ply.to_str().unwrap();
    let xf = [
        "[{ translate = [0.0, 0.0, 0.0] }]",
        "[{ rotate = { axis = [0, 1, 0], angle = 60 } }, { translate = [0.2, 0.0, -0.1] }]",
        "[{ scale = 0.5 }, { translate = [-0.15, 0.02, 0.1] }]",
    ];
    let mut inst = format!("{CAMERA}[meshes.dragon]\nfile = \"{file}\"\n");
    let mut flat = CAMERA.to_string();
    for x in xf {
        inst += &format!("[[shapes]]\ntype = \"instance\"\nmesh = \"dragon\"\ntransform = {x}\n");
        flat += &format!("[[shapes]]\ntype = \"ply\"\nfile = \"{file}\"\ntransform = {x}\n");
    }
    let a = common::scenes::load_toml("bvh-inst", &inst, &[]);
    let b = common::scenes::load_toml("bvh-flat", &flat, &[]);
    assert_eq!(a.plan.instances, 3);
    assert_eq!(a.stats.stored_triangles, 11102);
    assert_eq!(b.stats.stored_triangles, 3 * 11102);
    assert_eq!(a.stats.instanced_triangles, b.stats.instanced_triangles);
    assert!(a.stats.mesh_bytes * 2 < b.stats.mesh_bytes);
    let (mut hits, mut seen, mut neighbours) = (0, [false; 3], 0);
    for i in 0..4000u32 {
        let x = (i % 64) as f32 / 64.0 * 32.0;
        let y = (i / 64) as f32 / 64.0 * 32.0;
        let ray = a.camera.generate_ray(x, y);
        let (ha, hb) = (a.intersect(&ray), b.intersect(&ray));
        assert_eq!(ha.is_some(), hb.is_some(), "ray {i}");
        if let (Some(ha), Some(hb)) = (ha, hb) {
            hits += 1;
            seen[ha.shape] = true;
            assert_eq!(ha.shape, hb.shape);
            assert!((ha.p - hb.p).length() < 1e-5, "{} vs {}", ha.p, hb.p);
            assert!((ha.t - hb.t).abs() < 1e-5);
            // The instance is traced in object space, the copy in world space: rounding may
            // pick the neighbour across an edge the ray passes through.
            if ha.prim == hb.prim {
                assert!(ha.ng.dot(hb.ng) > 0.9999, "{} vs {}", ha.ng, hb.ng);
            } else {
                neighbours += 1;
            }
        }
        assert_eq!(a.occluded(&ray), b.occluded(&ray));
    }
    assert!(
        hits > 500 && seen.iter().all(|&s| s),
        "{hits} hits, {seen:?}"
    );
    assert!(
        neighbours * 100 < hits,
        "{neighbours} of {hits} hits on another triangle"
    );
    // bvh-check over a scene expands instances into world space.
    let (pos, idx) = a.world_triangles();
    assert_eq!(idx.len(), 3 * 11102);
    let r = bvh_check::check(
        &pos,
        &idx,
        &a.camera,
        &CheckOptions {
            rays: 20_000,
            ..Default::default()
        },
        &Mutation::default(),
    )
    .unwrap();
    assert_eq!(r.real(), 0, "{}", r.text());
    let _ = Ray::new(Vec3::ZERO, Vec3::Z);
}

#[test]
fn bvh_options_come_from_the_scene_and_bad_values_are_errors() {
    let quad = "[[shapes]]\ntype = \"quad\"\n";
    let s = common::scenes::load_toml(
        "bvh-opts",
        &format!("{CAMERA}[render]\nbvh_quality = \"high\"\nbvh_compact = true\n{quad}"),
        &[],
    );
    assert!(
        s.intersect(&Ray::new(Vec3::new(0.0, 0.0, 5.0), -Vec3::Z))
            .is_some()
    );
    let dir = common::scenes::temp_dir("bvh-bad");
    let p = dir.join("bad.toml");
    std::fs::write(
        &p,
        format!("{CAMERA}[render]\nbvh_quality = \"best\"\n{quad}"),
    )
    .unwrap();
    let e = luz::scene::Scene::load(&p, &Default::default())
        .err()
        .unwrap();
    assert!(format!("{e:#}").contains("bvh_quality"), "{e:#}");
    std::fs::write(
        &p,
        format!("{CAMERA}[[shapes]]\ntype = \"instance\"\nmesh = \"nope\"\n"),
    )
    .unwrap();
    let e = luz::scene::Scene::load(&p, &Default::default())
        .err()
        .unwrap();
    assert!(format!("{e:#}").contains("no mesh named `nope`"), "{e:#}");
}

/// `--bvh-robust false` reaches Embree (the `-v` log reads Embree's flags back), the scene
/// field and the flag take only booleans, and a bad value exits 2 naming it.
#[test]
fn bvh_robust_flag_and_field_reach_embree() {
    let dir = common::scenes::temp_dir("bvh-robust");
    let scene = dir.join("quad.toml");
    std::fs::write(&scene, format!("{CAMERA}[[shapes]]\ntype = \"quad\"\n")).unwrap();
    let run = |extra: &[&str]| {
        let out = std::process::Command::new(env!("CARGO_BIN_EXE_luz"))
            .args(["render", scene.to_str().unwrap(), "--spp", "1", "-v", "-o"])
            .arg(dir.join("out.exr"))
            .args(extra)
            .output()
            .unwrap();
        (
            out.status.code(),
            String::from_utf8_lossy(&out.stderr).to_string(),
        )
    };
    let (code, log) = run(&[]);
    assert_eq!(code, Some(0), "{log}");
    assert!(
        log.contains("Embree: robust (watertight) traversal"),
        "{log}"
    );
    let (code, log) = run(&["--bvh-robust", "false"]);
    assert_eq!(code, Some(0), "{log}");
    assert!(
        log.contains("Embree: non-robust (faster) traversal"),
        "{log}"
    );
    let (code, log) = run(&["--bvh-robust", "maybe"]);
    assert_eq!(code, Some(2), "{log}");
    assert!(log.contains("--bvh-robust"), "{log}");
    let (code, log) = run(&["--set", "render.bvh_robust=1"]);
    assert_eq!(code, Some(2), "{log}");
    assert!(log.contains("render.bvh_robust"), "{log}");
    let s = common::scenes::load_path(&scene, &["render.bvh_robust=false"]);
    assert!(!s.accel.robust());
}
