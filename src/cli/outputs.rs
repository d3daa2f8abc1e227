//! The one image writer of `render`, `reference` and `merge`: the EXR with its AOV layers and
//! attributes, the PNG preview beside it (or only the PNG), and the error map. The logic lives
//! in `luz::film::aov`, `luz::render::target` and `luz::output::preview`.

use std::path::{Path, PathBuf};

use anyhow::{Result, bail};

use luz::film::Film;
use luz::film::aov::{self, Aovs};
use luz::output::preview::{self, Preview};
use luz::output::{self, Metadata, RgbImage};
use luz::render::target::{self, Target};
use luz::tools::diff::DEFAULT_EPSILON;

pub fn is_png(out: &Path) -> bool {
    out.extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("png"))
}

/// Refuses, before rendering, an output that cannot hold the layers asked for.
pub fn check_output(out: &Path, aovs: Aovs) -> Result<()> {
    if is_png(out) && !aovs.is_empty() {
        bail!(
            "AOV layers ({}) need an .exr output, not {}",
            aovs.names().join(", "),
            out.display()
        );
    }
    Ok(())
}

/// Where `--error-map` writes: `OUT.error.png` beside the output.
pub fn error_map_path(out: &Path) -> PathBuf {
    let mut name = out.file_stem().unwrap_or_default().to_os_string();
    name.push(".error.png");
    out.with_file_name(name)
}

/// Records a target-error stop in the EXR metadata.
pub fn target_metadata(meta: &mut Metadata, t: &Target, spp: u32, estimate: f64, reached: bool) {
    meta.insert("target_relmse".into(), format!("{:e}", t.relmse));
    meta.insert("relmse_estimate".into(), format!("{estimate:.6e}"));
    meta.insert(
        "relmse_estimate_epsilon".into(),
        DEFAULT_EPSILON.to_string(),
    );
    meta.insert("target_reached".into(), reached.to_string());
    meta.insert("target_stop_spp".into(), spp.to_string());
    meta.insert(
        "target_schedule".into(),
        format!(
            "checks at {} then x{} rounded up, from {} spp; ceiling {} spp",
            target::FIRST_CHECK,
            target::GROWTH,
            t.min_spp,
            t.max_spp
        ),
    );
}

/// Writes a finished render: an EXR with the AOV layers and a PNG preview beside it (or only
/// the PNG for a .png output), and the error map when asked.
pub fn write_render(
    out: &Path,
    film: &Film,
    aovs: Aovs,
    meta: &Metadata,
    preview: &Preview,
    error_map: bool,
) -> Result<()> {
    check_output(out, aovs)?;
    let img = RgbImage {
        width: film.width as usize,
        height: film.height as usize,
        pixels: film.image(),
    };
    if is_png(out) {
        output::write_png(out, &img, preview)?;
    } else {
        let layers = aov::channels(film, aovs)?;
        output::write_exr_layers(out, &img, &layers, meta)?;
        output::write_png(&out.with_extension("png"), &img, preview)?;
    }
    if error_map {
        let path = error_map_path(out);
        output::write_rgb8(
            &path,
            img.width,
            img.height,
            preview::error_map(film, DEFAULT_EPSILON),
        )?;
        let (lo, hi) = preview::ERROR_MAP_RANGE;
        eprintln!(
            "luz: error map {}: relative standard error per pixel, log scale, black {:.1} % to white {:.0} %; cyan: too few samples",
            path.display(),
            lo * 100.0,
            hi * 100.0
        );
    }
    Ok(())
}
