//! Split renders (`luz render --part I/N --split samples|tiles`), `luz merge` and its
//! validation, checkpoints and resume (including a part killed with SIGKILL), through the
//! `luz` binary; exactness checked on the f64 sums read back from part files.

mod common;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::time::{Duration, Instant};

use common::scenes::{repo, temp_dir};
use luz::tools::parts::{self, Part};

const SMALL: &str = "camera.resolution=[40,30]";
const TINY: &str = "camera.resolution=[16,12]";

fn luz(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_luz"))
        .args(args)
        .output()
        .expect("run luz")
}

fn ok(args: &[&str]) -> Output {
    let out = luz(args);
    assert!(
        out.status.success(),
        "luz {args:?} failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

fn fails_with(args: &[&str], needle: &str) {
    let out = luz(args);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "luz {args:?} should fail");
    assert!(
        err.contains(needle),
        "luz {args:?}: expected `{needle}` in: {err}"
    );
}

fn cornell() -> String {
    repo().join("scenes/cornell.toml").display().to_string()
}

fn s(p: &Path) -> String {
    p.display().to_string()
}

/// Renders part `i/n` into `dir/name-i.exr` and returns its path.
fn part(dir: &Path, name: &str, i: u32, n: u32, extra: &[&str]) -> PathBuf {
    let out = dir.join(format!("{name}-{i}.exr"));
    let p = format!("{i}/{n}");
    let mut args = vec![
        "render",
        "--set",
        SMALL,
        "--part",
        &p,
        "--threads",
        "2",
        "-o",
    ];
    let o = s(&out);
    args.push(&o);
    args.extend_from_slice(extra);
    let c = cornell();
    args.push(&c);
    let o = luz(&args);
    // Exit 3: a part stopped by `--time` before its samples (work saved, merge must wait).
    let code = o.status.code();
    let stopped = parts::read_part(&out).is_ok_and(|p| !p.meta.complete());
    assert_eq!(
        code,
        Some(if stopped { 3 } else { 0 }),
        "luz {args:?}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    out
}

/// A whole single-process render: its image and (through `--checkpoint`) its exact sums.
fn single(dir: &Path, extra: &[&str]) -> (PathBuf, Part) {
    let out = dir.join("single.exr");
    let o = s(&out);
    let c = cornell();
    let mut args = vec![
        "render",
        "--set",
        SMALL,
        "--checkpoint",
        "1000",
        "--threads",
        "2",
        "-o",
        &o,
    ];
    args.extend_from_slice(extra);
    args.push(&c);
    ok(&args);
    let acc = parts::read_part(&dir.join("single.checkpoint.exr")).unwrap();
    assert!(acc.meta.complete());
    (out, acc)
}

fn merge(dir: &Path, files: &[PathBuf], extra: &[&str]) -> Part {
    let out = s(&dir.join("merged.exr"));
    let acc = dir.join("merged-acc.exr");
    let acc_s = s(&acc);
    let names: Vec<String> = files.iter().map(|p| s(p)).collect();
    let mut args = vec!["merge", "-o", &out, "--accumulation", &acc_s];
    args.extend(names.iter().map(String::as_str));
    args.extend_from_slice(extra);
    ok(&args);
    parts::read_part(&acc).unwrap()
}

#[test]
fn part_files_store_sums_bit_exactly() {
    let dir = temp_dir("cluster-roundtrip");
    let p = part(&dir, "p", 1, 3, &["--spp", "5", "--seed", "2"]);
    let a = parts::read_part(&p).unwrap();
    let path = dir.join("again.exr");
    parts::write_part(&path, &a).unwrap();
    let b = parts::read_part(&path).unwrap();
    assert_eq!(a.meta, b.meta);
    assert_eq!(a.film.sum, b.film.sum);
    assert_eq!(a.film.sum_sq, b.film.sum_sq);
    assert_eq!(a.film.count, b.film.count);
    assert_eq!((a.meta.sample_start, a.meta.sample_end), (1, 3));
    assert!(a.meta.complete());
    assert!(a.film.count.iter().all(|&c| c == 2));
}

/// `tiles`: every pixel comes from one part, so the merge is bit-identical to one render, in
/// either core.
#[test]
fn tiles_merge_is_bit_identical_to_a_single_render() {
    for core in ["scalar", "batched"] {
        tiles_merge_is_bit_identical(core);
    }
}

fn tiles_merge_is_bit_identical(core: &str) {
    let dir = temp_dir(&format!("cluster-tiles-{core}"));
    let common = [
        "--spp", "6", "--seed", "4", "--split", "tiles", "--core", core,
    ];
    let files: Vec<PathBuf> = (0..4).map(|i| part(&dir, "t", i, 4, &common)).collect();
    let (img, one) = single(&dir, &["--spp", "6", "--seed", "4", "--core", core]);
    let merged = merge(&dir, &files, &["--compare", &s(&img), "--max-ulps", "0"]);
    assert_eq!(merged.film.sum, one.film.sum);
    assert_eq!(merged.film.sum_sq, one.film.sum_sq);
    assert_eq!(merged.film.count, one.film.count);
    assert_eq!(merged.meta.scene_hash, one.meta.scene_hash);
}

/// `samples`: the f64 sums agree within 2(S−1)·2⁻⁵³·Σ|x| and the f32 image within 1 ulp.
#[test]
fn samples_merge_agrees_with_a_single_render_within_the_bound() {
    let dir = temp_dir("cluster-samples");
    let spp = 10;
    let common = ["--spp", "10", "--seed", "7"];
    let files: Vec<PathBuf> = (0..3).map(|i| part(&dir, "s", i, 3, &common)).collect();
    let (img, one) = single(&dir, &common);
    let merged = merge(&dir, &files, &["--compare", &s(&img), "--max-ulps", "1"]);
    assert_eq!(merged.film.count, one.film.count);
    let mut differing = 0;
    for i in 0..one.film.sum.len() {
        for (a, b) in [
            (merged.film.sum[i], one.film.sum[i]),
            (merged.film.sum_sq[i], one.film.sum_sq[i]),
        ] {
            let bound = parts::samples_merge_bound(b, spp);
            assert!(
                (a - b).abs().cmple(bound).all(),
                "pixel {i}: {a} vs {b} (bound {bound})"
            );
            differing += (a != b) as usize;
        }
    }
    eprintln!(
        "samples merge: {differing} of {} f64 sums differ from the single render (within the bound)",
        2 * one.film.sum.len()
    );
    // The files are given out of order: merging sorts by index.
    let reversed: Vec<PathBuf> = files.iter().rev().cloned().collect();
    let again = merge(&dir, &reversed, &[]);
    assert_eq!(again.film.sum, merged.film.sum);
}

#[test]
fn merge_names_what_is_wrong() {
    let dir = temp_dir("cluster-validate");
    let common = ["--spp", "9", "--seed", "1"];
    let p: Vec<PathBuf> = (0..3).map(|i| part(&dir, "v", i, 3, &common)).collect();
    let out = s(&dir.join("m.exr"));
    let m = |files: &[&PathBuf], needle: &str| {
        let names: Vec<String> = files.iter().map(|p| s(p)).collect();
        let mut args = vec!["merge", "-o", &out];
        args.extend(names.iter().map(String::as_str));
        fails_with(&args, needle);
    };
    m(&[&p[0], &p[2]], "missing part index [1] of 3");
    m(&[&p[0], &p[1], &p[1], &p[2]], "duplicate part index 1 of 3");
    let seed = part(&dir, "seed", 1, 3, &["--spp", "9", "--seed", "2"]);
    m(&[&p[0], &seed, &p[2]], "has seed 2 but");
    let n = part(&dir, "n", 1, 4, &common);
    m(&[&p[0], &n, &p[2]], "has part count N 4 but");
    let scene = part(
        &dir,
        "fov",
        1,
        3,
        &["--spp", "9", "--seed", "1", "--set", "camera.fov=30"],
    );
    m(&[&p[0], &scene, &p[2]], "has scene hash");
    let strat = part(
        &dir,
        "strat",
        1,
        3,
        &["--spp", "9", "--seed", "1", "--strategy", "bsdf"],
    );
    m(&[&p[0], &strat, &p[2]], "has scene hash");
    let tiles = part(
        &dir,
        "tiles",
        1,
        3,
        &["--spp", "9", "--seed", "1", "--split", "tiles"],
    );
    m(&[&p[0], &tiles, &p[2]], "has split mode tiles but");
    let spp = part(&dir, "spp", 1, 3, &["--spp", "10", "--seed", "1"]);
    m(&[&p[0], &spp, &p[2]], "has spp 10 but");
    let partial = part(
        &dir,
        "partial",
        1,
        3,
        &["--spp", "9", "--seed", "1", "--time", "0"],
    );
    m(
        &[&p[0], &partial, &p[2]],
        "is incomplete (a checkpoint): 1 of 3 samples",
    );
    let sky = s(&repo().join("scenes/textures/sky.exr"));
    fails_with(&["merge", "-o", &out, &sky], "not a luz part file");
    fails_with(
        &["render", "--part", "3/3", &cornell()],
        "index must be in 0..N",
    );
    fails_with(
        &["render", "--part", "0/2", "--split", "rows", &cornell()],
        "[possible values: samples, tiles]",
    );
}

/// The scene hash covers referenced files: changing an OBJ's bytes changes it.
#[test]
fn scene_hash_covers_referenced_files() {
    let dir = temp_dir("cluster-hash");
    let obj = dir.join("tri.obj");
    let scene = dir.join("s.toml");
    std::fs::write(
        &scene,
        "[camera]\nfrom = [0, 0, 3]\nto = [0, 0, 0]\nfov = 40\nresolution = [8, 8]\n\
         [[shapes]]\ntype = \"obj\"\nfile = \"tri.obj\"\n\
         [[lights]]\ntype = \"point\"\nposition = [0, 0, 2]\nintensity = [1, 1, 1]\n",
    )
    .unwrap();
    let hash = || {
        let opts = luz::scene::LoadOptions::default();
        let sc = luz::scene::Scene::load(&scene, &opts).unwrap();
        parts::scene_hash(&sc, &opts)
    };
    std::fs::write(&obj, "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n").unwrap();
    let a = hash();
    std::fs::write(&obj, "v 0 0 0\nv 1 0 0\nv 0 1.5 0\nf 1 2 3\n").unwrap();
    let b = hash();
    assert_ne!(a, b, "editing the OBJ must change the scene hash");
    std::fs::write(&obj, "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n").unwrap();
    assert_eq!(hash(), a);
}

/// A render stopped after its first pass (`--time 0`) and resumed equals an uninterrupted one
/// bit for bit: part files and whole-render checkpoints alike.
#[test]
fn resumed_render_is_bit_identical() {
    let dir = temp_dir("cluster-resume");
    let cut = resume_is_bit_identical(&dir, "scalar");
    resume_is_bit_identical(&dir, "batched");
    let common = ["--spp", "5", "--seed", "3"];
    // The cores agree only statistically: resuming a scalar part in the batched core is
    // refused; so is resuming with another seed.
    let refused = |name: &str, extra: &[&str], needle: &str| {
        let other = s(&dir.join(name));
        let (cut, c) = (s(&cut), cornell());
        let mut args = vec!["render", "--set", SMALL, "--part", "1/2", "--spp", "5"];
        args.extend_from_slice(extra);
        args.extend(["--resume", &cut, "-o", &other, &c]);
        fails_with(&args, needle);
    };
    refused(
        "other-core.exr",
        &["--seed", "3", "--core", "batched"],
        "cannot resume: the checkpoint has core scalar, this render batched",
    );
    refused(
        "other.exr",
        &["--seed", "4"],
        "cannot resume: the checkpoint has seed 3, this render 4",
    );
    // A whole render: checkpoint, resume, same image bits as an uninterrupted render.
    let (img, _) = single(&dir, &common);
    let o = s(&dir.join("w.exr"));
    let c = cornell();
    let base = [
        "render", "--set", SMALL, "--spp", "5", "--seed", "3", "-o", &o,
    ];
    let mut a1 = base.to_vec();
    a1.extend(["--checkpoint", "0", "--time", "0", &c]);
    assert_eq!(luz(&a1).status.code(), Some(3), "stopped early: exit 3");
    let ck = s(&dir.join("w.checkpoint.exr"));
    let mut a2 = base.to_vec();
    a2.extend(["--resume", &ck, &c]);
    ok(&a2);
    let (x, _) = luz::output::read_exr(&img).unwrap();
    let (y, _) = luz::output::read_exr(&dir.join("w.exr")).unwrap();
    assert_eq!(parts::compare(&x, &y).unwrap().max_ulps, 0);
}

/// A part killed with SIGKILL mid-render and restarted from its checkpoint merges into the
/// same image as uninterrupted parts (bit-identical) and as a single render (within the bound).
#[test]
fn part_killed_and_resumed_merges_to_the_same_image() {
    let dir = temp_dir("cluster-kill");
    // Small and long enough that the first checkpoint comes well before the end.
    let spp = 4000u32;
    let common = ["--spp", "4000", "--seed", "11", "--set", TINY];
    let p0 = part(&dir, "k", 0, 2, &common);
    let p1_path = dir.join("k-1.exr");
    let c = cornell();
    let o = s(&p1_path);
    let mut child = Command::new(env!("CARGO_BIN_EXE_luz"))
        .args([
            "render",
            "--set",
            TINY,
            "--part",
            "1/2",
            "--spp",
            "4000",
            "--seed",
            "11",
            "--threads",
            "1",
            "--checkpoint",
            "0.05",
            "-o",
            &o,
            &c,
        ])
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let t0 = Instant::now();
    let mut killed_at = None;
    while t0.elapsed() < Duration::from_secs(60) {
        if let Ok(p) = parts::read_part(&p1_path)
            && p.meta.spp_done > 0
        {
            if !p.meta.complete() {
                child.kill().unwrap(); // SIGKILL
                child.wait().unwrap();
                killed_at = Some(parts::read_part(&p1_path).unwrap().meta.spp_done);
            }
            break;
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    let _ = child.kill();
    let _ = child.wait();
    let killed_at = killed_at.expect("the part should be killed before it completes");
    assert!(
        killed_at > 0 && killed_at < spp / 2,
        "killed at {killed_at}"
    );
    eprintln!("killed part 1/2 after {killed_at} of {} samples", spp / 2);
    part(
        &dir,
        "k",
        1,
        2,
        &[
            "--spp", "4000", "--seed", "11", "--set", TINY, "--resume", &o,
        ],
    );
    let resumed = merge(&dir, &[p0.clone(), p1_path.clone()], &[]);
    let d2 = dir.join("clean");
    std::fs::create_dir_all(&d2).unwrap();
    let clean1 = part(&d2, "k", 1, 2, &common);
    let clean = merge(&d2, &[p0, clean1], &[]);
    assert_eq!(resumed.film.sum, clean.film.sum);
    assert_eq!(resumed.film.sum_sq, clean.film.sum_sq);
    assert_eq!(resumed.film.count, clean.film.count);
    let (img, one) = single(&dir, &common);
    for i in 0..one.film.sum.len() {
        let bound = parts::samples_merge_bound(one.film.sum[i], spp);
        assert!(
            (resumed.film.sum[i] - one.film.sum[i])
                .abs()
                .cmple(bound)
                .all()
        );
    }
    let (x, _) = luz::output::read_exr(&img).unwrap();
    assert!(
        parts::compare(&x, &parts::film_image(&resumed.film))
            .unwrap()
            .max_ulps
            <= 1
    );
}

/// The N parts' sample ranges (samples) and row bands (tiles) tile the render exactly once.
#[test]
fn parts_cover_every_sample_and_row_once() {
    use parts::{PartIndex, PartMeta, Split};
    for total in 1..40u32 {
        for n in 1..=total.min(12) {
            let (mut next_sample, mut next_row) = (0, 0);
            for index in 0..n {
                let p = PartIndex { index, count: n };
                let s = PartMeta::plan(p, Split::Samples, 0, 0, total, 7, total).unwrap();
                assert_eq!(s.sample_start, next_sample);
                assert!(s.sample_end > s.sample_start);
                assert_eq!(s.window, [0, 0, 7, total]);
                next_sample = s.sample_end;
                let t = PartMeta::plan(p, Split::Tiles, 0, 0, 5, 7, total).unwrap();
                assert_eq!((t.sample_start, t.sample_end), (0, 5));
                assert_eq!((t.window[1], t.window[0], t.window[2]), (next_row, 0, 7));
                assert!(t.window[3] > t.window[1]);
                next_row = t.window[3];
            }
            assert_eq!((next_sample, next_row), (total, total));
        }
    }
    let p = PartIndex { index: 0, count: 5 };
    assert!(PartMeta::plan(p, Split::Samples, 0, 0, 4, 8, 8).is_err());
    assert!(PartMeta::plan(p, Split::Tiles, 0, 0, 4, 8, 4).is_err());
}

/// A part cut after its first pass (`--time 0`) and resumed equals the part rendered whole;
/// returns the cut part.
fn resume_is_bit_identical(dir: &Path, core: &str) -> PathBuf {
    let common = ["--spp", "5", "--seed", "3", "--core", core];
    let whole = part(dir, &format!("whole-{core}"), 1, 2, &common);
    let cut_name = format!("cut-{core}");
    let cut = part(
        dir,
        &cut_name,
        1,
        2,
        &[&common[..], &["--time", "0"]].concat(),
    );
    let c = parts::read_part(&cut).unwrap();
    assert_eq!(c.meta.spp_done, 1, "--time 0 stops after one pass");
    let resume = s(&cut);
    let resumed = part(
        dir,
        &cut_name,
        1,
        2,
        &[&common[..], &["--resume", &resume]].concat(),
    );
    let (a, b) = (
        parts::read_part(&whole).unwrap(),
        parts::read_part(&resumed).unwrap(),
    );
    assert!(b.meta.complete(), "{core}");
    assert_eq!(a.film.sum, b.film.sum, "{core}");
    assert_eq!(a.film.sum_sq, b.film.sum_sq);
    assert_eq!(a.film.count, b.film.count);
    assert_eq!(a.meta, b.meta);
    cut
}
