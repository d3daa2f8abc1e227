//! Degenerate emissive geometry (zero-area, needle and duplicate-vertex triangles; a mesh of
//! only degenerate triangles), NaN vertices, and bad texels in an emission texture.

use anyhow::Result;

use super::{CheckContext, Outcome, image_mean, nonfinite, pixel};
use crate::output::{Metadata, RgbImage, write_exr};

pub fn run(ctx: &CheckContext) -> Result<Vec<Outcome>> {
    let mut out = Vec::new();
    let spp = 256;
    let reference = ctx.render(&ctx.load("degenerate.toml", &[])?, spp, 1)?;
    let (m0, s0) = image_mean(&reference);

    // The same light with degenerate triangles added.
    let ov = vec!["shapes.1.file=\"meshes/degenerate_light.obj\"".to_string()];
    let film = ctx.render(&ctx.load("degenerate.toml", &ov)?, spp, 2)?;
    let (m, s) = image_mean(&film);
    out.push(Outcome::new(
        "emitter with degenerate triangles",
        "image mean vs the clean emitter",
        m0,
        m,
        4.0 * (s0 * s0 + s * s).sqrt(),
        "4σ combined",
        nonfinite(&film),
    ));

    // An all-degenerate emissive mesh beside the clean one: zero power, never selected, and
    // the image is unchanged.
    let extra = r#"shapes=[{ type = "quad", vertices = [[-2, 0, -2], [-2, 0, 2], [2, 0, 2], [2, 0, -2]], material = "white" }, { type = "obj", file = "meshes/good_light.obj", material = "white", emitter = { emission = [5.0, 5.0, 5.0] } }, { type = "obj", file = "meshes/all_degenerate.obj", emitter = { emission = [9.0, 9.0, 9.0] } }]"#;
    let scene = ctx.load("degenerate.toml", &[extra.to_string()])?;
    let degenerate = scene
        .shapes
        .iter()
        .filter_map(|s| s.light)
        .find(|&l| scene.lights[l].phi(&scene.sphere) == 0.0);
    let pmf = degenerate
        .map(|l| scene.selector.pmf(l) as f64)
        .unwrap_or(f64::NAN);
    out.push(Outcome::new(
        "all-degenerate emissive mesh",
        "its selection probability",
        0.0,
        pmf,
        0.0,
        "exact: zero power",
        0,
    ));
    let film = ctx.render(&scene, spp, 3)?;
    let (m, s) = image_mean(&film);
    out.push(Outcome::new(
        "all-degenerate emissive mesh",
        "image mean vs without it",
        m0,
        m,
        4.0 * (s0 * s0 + s * s).sqrt(),
        "4σ combined",
        nonfinite(&film),
    ));

    // NaN vertex: a clear error naming the vertex.
    let ov = vec!["shapes.1.file=\"meshes/nan_vertex.obj\"".to_string()];
    let msg = match ctx.load("degenerate.toml", &ov) {
        Ok(_) => String::new(),
        Err(e) => format!("{e:#}"),
    };
    let clear = msg.contains("nan_vertex.obj") && msg.contains("not finite");
    out.push(Outcome::new(
        "OBJ with a NaN vertex",
        "load fails naming file and vertex",
        1.0,
        if clear { 1.0 } else { 0.0 },
        0.0,
        "exact",
        0,
    ));

    // Bad texels in an emission texture: sanitised to 0, rendering as the clean texture does.
    let write = |name: &str, bad: bool| -> Result<std::path::PathBuf> {
        let p = ctx.scratch.join(name);
        let (w, h) = (16usize, 16usize);
        let pixels = (0..w * h)
            .map(|k| {
                let (x, y) = (k % w, k / w);
                let v = 1.0 + 0.1 * x as f32 + 0.05 * y as f32;
                match (bad, (x, y)) {
                    (true, (2, 3)) => [f32::NAN; 3],
                    (true, (9, 9)) => [f32::INFINITY, v, v],
                    (true, (12, 4)) => [-3.0, v, v],
                    (false, (2, 3)) => [0.0; 3],
                    (false, (9, 9)) | (false, (12, 4)) => [0.0, v, v],
                    _ => [v; 3],
                }
            })
            .collect();
        write_exr(
            &p,
            &RgbImage {
                width: w,
                height: h,
                pixels,
            },
            &Metadata::new(),
        )?;
        Ok(p)
    };
    let bad = write("emission-bad.exr", true)?;
    let clean = write("emission-clean.exr", false)?;
    let textured = |p: &std::path::Path| -> Result<(f64, u64)> {
        let q = toml::Value::String(p.display().to_string());
        let shapes = format!(
            r#"shapes=[{{ type = "quad", vertices = [[-2, 0, -2], [-2, 0, 2], [2, 0, 2], [2, 0, -2]], material = "white" }}, {{ type = "quad", vertices = [[-0.5, 2, -0.5], [0.5, 2, -0.5], [0.5, 2, 0.5], [-0.5, 2, 0.5]], material = "white", emitter = {{ emission = {{ texture = {q} }} }} }}]"#
        );
        let film = ctx.render(&ctx.load("degenerate.toml", &[shapes])?, 64, 4)?;
        Ok((pixel(&film, 12, 12).0, nonfinite(&film)))
    };
    let (with_bad, nf) = textured(&bad)?;
    let (with_clean, _) = textured(&clean)?;
    out.push(Outcome::new(
        "emission texture with NaN/Inf/negative",
        "pixel vs the texture with 0s there",
        with_clean,
        with_bad,
        1e-5 * with_clean.abs(),
        "same samples; f32 filtering",
        nf,
    ));
    Ok(out)
}
