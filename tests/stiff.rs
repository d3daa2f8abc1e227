//! The stiff and extreme cases of `luz check`, table-driven: every row must pass, and no
//! output of the suite may hold a non-finite pixel.

use luz::check::{CheckContext, groups, table};

#[test]
fn every_stiff_case_passes() {
    let ctx = CheckContext::new(std::path::Path::new(env!("CARGO_MANIFEST_DIR")));
    if ctx.shared_data.is_none() {
        eprintln!(
            "stiff: shared data not found (LUZ_SHARED_DATA or ../shared/data): skipping the Poly Haven map cases only"
        );
    }
    std::fs::create_dir_all(&ctx.scratch).unwrap();
    let mut failed = Vec::new();
    for (name, group) in groups() {
        let rows = group(&ctx).unwrap_or_else(|e| panic!("group {name}: {e:#}"));
        eprint!("{}", table(&rows));
        assert!(!rows.is_empty(), "group {name} ran no case");
        for r in rows.iter().filter(|r| !r.pass) {
            failed.push(format!(
                "{name}: {} / {}: expected {} measured {} (±{})",
                r.case, r.quantity, r.expected, r.measured, r.tolerance
            ));
        }
    }
    assert!(
        failed.is_empty(),
        "failed stiff cases:\n{}",
        failed.join("\n")
    );
}

/// `luz check --bvh-robust false` builds every case's scene without robust traversal: the
/// context's build options reach Embree.
#[test]
fn check_context_build_options_reach_every_scene() {
    let mut ctx = CheckContext::new(std::path::Path::new(env!("CARGO_MANIFEST_DIR")));
    let file = ctx.scenes.join("far.toml");
    assert!(ctx.load_path(&file, &[]).unwrap().accel.robust());
    ctx.build.robust = false;
    assert!(!ctx.load_path(&file, &[]).unwrap().accel.robust());
    assert!(!ctx.load("far.toml", &[]).unwrap().accel.robust());
}
