//! The hostile-input harness in the test suite: 2,000 seeded cases (`luz fuzz --cases 2000
//! --seed 1`), every one of which must end in an allowed outcome (see `luz::tools::fuzz`).
//! `scripts/fuzz N` runs any number.

use std::process::Command;

#[test]
fn two_thousand_hostile_cases_end_in_allowed_outcomes() {
    let root = std::env::temp_dir().join(format!("luz-fuzz-test-{}", std::process::id()));
    let out = Command::new(env!("CARGO_BIN_EXE_luz"))
        .args([
            "fuzz",
            "--cases",
            "2000",
            "--seed",
            "1",
            "--jobs",
            "2",
            "--all-failures",
        ])
        .arg("--root")
        .arg(&root)
        .output()
        .expect("run luz fuzz");
    let _ = std::fs::remove_dir_all(&root);
    let table = String::from_utf8_lossy(&out.stdout);
    eprintln!("{table}");
    assert!(
        out.status.success(),
        "failing cases:\n{}\n{table}",
        String::from_utf8_lossy(&out.stderr)
    );
    // Every class ran and was counted.
    for class in [
        "cli",
        "image",
        "obj",
        "ply",
        "scene text",
        "scene value",
        "targeted",
    ] {
        assert!(table.contains(class), "class {class} missing:\n{table}");
    }
}

/// The same case is the same files and command in every run (seeded, deterministic).
#[test]
fn cases_are_deterministic() {
    for id in [0, 1, 5, 6, 7, 123, 1999] {
        let (a, b) = (
            luz::tools::fuzz::generate(1, id),
            luz::tools::fuzz::generate(1, id),
        );
        assert_eq!((a.class, &a.what, &a.args), (b.class, &b.what, &b.args));
        assert_eq!(a.files, b.files);
    }
    assert_ne!(
        luz::tools::fuzz::generate(1, 2).what,
        luz::tools::fuzz::generate(2, 2).what
    );
}
