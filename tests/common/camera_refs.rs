//! The camera scenes' Mitsuba 3.9.1 references, committed in `tests/mitsuba_cameras/refs/` with
//! a MANIFEST of the inputs each was rendered from (made by `tests/mitsuba_cameras/make_refs.py`).
//! [`suite_root`] copies the scenes, their support files and the references into
//! `target/mitsuba_cameras/`[`SCENES_BELOW`], the tree `luz mitsuba-test` reads, after
//! checking that no scene changed since its reference was made: a stale reference would judge
//! luz against another scene.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use super::scenes::{files_below, repo};

const SUPPORT: [&str; 3] = ["fragments", "meshes", "textures"];
/// Where below the suite root `luz mitsuba-test` looks for the camera scenes.
pub const SCENES_BELOW: &str = "tests/scenes/cameras";
pub const FNV_OFFSET: u64 = 0xCBF2_9CE4_8422_2325;

/// FNV-1a, 64 bits, continuing from `h` (make_refs.py's `fnv1a64`).
pub fn fnv1a64(data: &[u8], mut h: u64) -> u64 {
    for &b in data {
        h = (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01B3);
    }
    h
}

/// The digest of every support file: its path below `src`, a NUL, its bytes, a NUL; in sorted
/// path order (as make_refs.py's `support_digest`).
fn support_digest(src: &Path) -> u64 {
    let files: Vec<PathBuf> = SUPPORT
        .iter()
        .flat_map(|sub| files_below(&src.join(sub)))
        .collect();
    let mut rel: Vec<String> = files
        .iter()
        .map(|p| {
            p.strip_prefix(src)
                .unwrap()
                .to_string_lossy()
                .replace('\\', "/")
        })
        .collect();
    rel.sort();
    rel.iter().fold(FNV_OFFSET, |h, r| {
        let h = fnv1a64(r.as_bytes(), h);
        let h = fnv1a64(b"\0", h);
        let h = fnv1a64(&std::fs::read(src.join(r)).unwrap(), h);
        fnv1a64(b"\0", h)
    })
}

/// MANIFEST's (XML digest, support digest) per scene file name.
fn manifest(refs: &Path) -> BTreeMap<String, (String, String)> {
    let text = std::fs::read_to_string(refs.join("MANIFEST")).unwrap();
    text.lines()
        .filter(|l| !l.trim().is_empty() && !l.starts_with('#'))
        .map(|l| {
            let f: Vec<&str> = l.split_whitespace().collect();
            assert_eq!(f.len(), 3, "{}: bad MANIFEST line {l:?}", refs.display());
            (f[0].to_string(), (f[1].to_string(), f[2].to_string()))
        })
        .collect()
}

/// Scene names whose inputs differ from those their reference was made from.
pub fn stale(src: &Path, scenes: &[String]) -> Vec<String> {
    let m = manifest(&src.join("refs"));
    let support = format!("{:016x}", support_digest(src));
    scenes
        .iter()
        .filter(|name| {
            let xml = format!(
                "{:016x}",
                fnv1a64(&std::fs::read(src.join(name)).unwrap(), FNV_OFFSET)
            );
            m.get(*name) != Some(&(xml, support.clone()))
        })
        .cloned()
        .collect()
}

/// Copies every file below `from` to the same place below `to`.
fn copy_dir(from: &Path, to: &Path) {
    for f in files_below(from) {
        let dest = to.join(f.strip_prefix(from).unwrap());
        std::fs::create_dir_all(dest.parent().unwrap()).unwrap();
        std::fs::copy(&f, &dest).unwrap();
    }
}

fn prepare() -> Option<PathBuf> {
    let src = repo().join("tests/mitsuba_cameras");
    if !src.join("refs/MANIFEST").is_file() {
        eprintln!(
            "skipped: no {}; make the references with \
             `/work/mi-venv/bin/python tests/mitsuba_cameras/make_refs.py` (~6 min)",
            src.join("refs/MANIFEST").display()
        );
        return None;
    }
    let mut scenes: Vec<String> = std::fs::read_dir(&src)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with("test_") && n.ends_with(".xml"))
        .collect();
    scenes.sort();
    let old = stale(&src, &scenes);
    assert!(
        old.is_empty(),
        "the Mitsuba references of {old:?} were made from other inputs (the scene or a support \
         file changed since): make them again with `/work/mi-venv/bin/python \
         tests/mitsuba_cameras/make_refs.py` (`--only NAME` for one scene)"
    );
    let root = repo().join("target/mitsuba_cameras");
    let dest = root.join(SCENES_BELOW);
    for sub in SUPPORT.iter().chain(&["refs"]) {
        copy_dir(&src.join(sub), &dest.join(sub));
    }
    for name in &scenes {
        std::fs::copy(src.join(name), dest.join(name)).unwrap();
    }
    Some(root)
}

/// `target/mitsuba_cameras`, holding the scenes and their references below [`SCENES_BELOW`]
/// (prepared once per test binary), or `None` (said on stderr) when the references are absent.
/// Panics when a scene changed since its reference was made.
pub fn suite_root() -> Option<&'static Path> {
    static ROOT: OnceLock<Option<PathBuf>> = OnceLock::new();
    ROOT.get_or_init(prepare).as_deref()
}
