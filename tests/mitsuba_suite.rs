//! Mitsuba 3's render test on luz (`luz mitsuba-test`, see `src/tools/mitsuba_test.rs`): every
//! scene of `../shared/data/mitsuba` with references must pass Mitsuba's z-test, and every
//! planted defect must fail it. Prints the table (run with `--nocapture`, as `scripts/test`
//! does). Failing images go to `target/mitsuba-suite/<scene>/`.

use std::path::Path;

use luz::settings::Core;

#[test]
fn mitsuba_render_suite() {
    let root = Path::new("../shared/data/mitsuba");
    if !root.join("tests/scenes").exists() {
        eprintln!("skipped: ../shared/data/mitsuba is absent (Mitsuba's render-test data)");
        return;
    }
    let out = Path::new(env!("CARGO_MANIFEST_DIR")).join("target/mitsuba-suite");
    let ok = luz::tools::mitsuba_test::run_suite(root, (0, Core::Scalar), &out, "", true).unwrap();
    assert!(
        ok,
        "a scene failed Mitsuba's test or a planted defect passed it (table above)"
    );
    // The batched core passes the same test (the planted defects test the harness, once).
    let ok =
        luz::tools::mitsuba_test::run_suite(root, (0, Core::Batched), &out, "", false).unwrap();
    assert!(
        ok,
        "a scene failed Mitsuba's test in the batched core (table above)"
    );
}
