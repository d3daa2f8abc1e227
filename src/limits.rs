//! What luz accepts before anything reaches Embree, OpenImageIO or an allocation: the
//! coordinate range, the memory limit that every size claimed by a file is checked against
//! first, and bounded reads of input files (so `/dev/zero` or a FIFO cannot grow a buffer
//! without end).
//!
//! | limit | value | why |
//! |---|---|---|
//! | world coordinates | \|x\| ≤ [`COORD_LIMIT`] = 1e15 | Embree rejects ray origins and directions beyond ≈1.8e18 (`ray.valid()`); a ray between two points in range has components ≤ 2e15, a margin of 1000 |
//! | any scene number | finite in f32 (\|x\| ≤ 3.4e38) | a larger f64 becomes `inf` when converted |
//! | claimed sizes | ≤ [`max_memory`] | `--max-memory`, by default min(cgroup limit, MemAvailable) |
//! | uncompressed files | claim ≤ file size | a 172-byte file cannot hold 10¹² vertices |
//! | deflate streams | claim ≤ 1032 × compressed size | deflate's largest expansion ratio |

use std::io::Read;
use std::path::Path;
use std::sync::atomic::{AtomicU64, Ordering};

use anyhow::{Context, Result, bail};
use glam::Vec3;

/// Largest |coordinate| of any point of the scene in world space (after every transform).
pub const COORD_LIMIT: f32 = 1e15;

/// Largest expansion of a deflate stream (zlib's documented bound is 1032:1).
pub const DEFLATE_RATIO: u64 = 1032;

/// 0 = not set yet (computed on first use).
static MAX_MEMORY: AtomicU64 = AtomicU64::new(0);

/// Sets the memory limit in bytes (`--max-memory`; tests set it explicitly).
pub fn set_max_memory(bytes: u64) {
    MAX_MEMORY.store(bytes.max(1), Ordering::Relaxed);
}

/// The memory limit in bytes: what [`set_max_memory`] set, else [`default_max_memory`].
pub fn max_memory() -> u64 {
    match MAX_MEMORY.load(Ordering::Relaxed) {
        0 => {
            let d = default_max_memory();
            MAX_MEMORY.store(d, Ordering::Relaxed);
            d
        }
        m => m,
    }
}

/// The smaller of the cgroup memory limit (v2 `memory.max`, v1 `memory.limit_in_bytes`) and
/// `MemAvailable`; 4 GiB when neither can be read.
pub fn default_max_memory() -> u64 {
    let available = meminfo_available();
    let cgroup = cgroup_limit();
    match (available, cgroup) {
        (Some(a), Some(c)) => a.min(c),
        (Some(a), None) => a,
        (None, Some(c)) => c,
        (None, None) => 4 << 30,
    }
}

fn meminfo_available() -> Option<u64> {
    let text = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = text.lines().find(|l| l.starts_with("MemAvailable:"))?;
    let kb: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024)
}

fn cgroup_limit() -> Option<u64> {
    let own = std::fs::read_to_string("/proc/self/cgroup").ok()?;
    let mut best: Option<u64> = None;
    for line in own.lines() {
        let mut f = line.splitn(3, ':');
        let (_, controllers, path) = (f.next()?, f.next()?, f.next()?);
        let file = if controllers.is_empty() {
            format!("/sys/fs/cgroup{path}/memory.max")
        } else if controllers.split(',').any(|c| c == "memory") {
            format!("/sys/fs/cgroup/memory{path}/memory.limit_in_bytes")
        } else {
            continue;
        };
        if let Some(v) = std::fs::read_to_string(file)
            .ok()
            .and_then(|s| s.trim().parse::<u64>().ok())
        {
            best = Some(best.map_or(v, |b| b.min(v)));
        }
    }
    best
}

/// Parses `--max-memory`: bytes, or a number with a K, M, G or T suffix (powers of 1024).
pub fn parse_bytes(s: &str) -> Result<u64, String> {
    let t = s.trim();
    let (num, mult) = match t.char_indices().last() {
        Some((i, c)) if c.is_ascii_alphabetic() => {
            let m: u64 = match c.to_ascii_uppercase() {
                'K' => 1 << 10,
                'M' => 1 << 20,
                'G' => 1 << 30,
                'T' => 1 << 40,
                _ => return Err(format!("`{s}`: unknown size suffix `{c}` (K, M, G, T)")),
            };
            (&t[..i], m)
        }
        _ => (t, 1),
    };
    let v: f64 = num
        .parse()
        .map_err(|_| format!("`{s}` is not a size (e.g. 512M, 8G)"))?;
    let bytes = v * mult as f64;
    if !(1.0..1.8e19).contains(&bytes) {
        return Err(format!("`{s}`: the memory limit must be at least 1 byte"));
    }
    Ok(bytes as u64)
}

/// `n` bytes in MB with one decimal, for messages.
pub fn mb(n: u128) -> String {
    format!("{:.1} MB", n as f64 / 1e6)
}

/// Refuses a claimed allocation above the memory limit, naming what, how much, and the limit.
/// The message always contains "memory estimate" (the fuzz harness counts these refusals).
pub fn check_claim(what: &str, bytes: u128) -> Result<()> {
    let limit = max_memory();
    if bytes > limit as u128 {
        bail!(
            "{what}: memory estimate {} exceeds the memory limit {} (--max-memory; default: the smaller of the cgroup limit and available memory)",
            mb(bytes),
            mb(limit as u128)
        );
    }
    Ok(())
}

/// Refuses a point outside ±[`COORD_LIMIT`] (or not finite), naming it.
pub fn check_point(what: &str, p: Vec3) -> Result<()> {
    if !p.is_finite() || p.abs().max_element() > COORD_LIMIT {
        bail!(
            "{what} is at {p:?}: coordinates must be finite and within ±{COORD_LIMIT:e} (Embree's range is about ±1.8e18)"
        );
    }
    Ok(())
}

/// Refuses a length (radius, offset, extent) that is not finite or exceeds [`COORD_LIMIT`].
pub fn check_length(what: &str, v: f32) -> Result<()> {
    if !v.is_finite() || v.abs() > COORD_LIMIT {
        bail!("{what} is {v}: lengths must be finite and at most {COORD_LIMIT:e}");
    }
    Ok(())
}

/// Whether `path` is a regular file (following symlinks).
pub fn is_regular(path: &Path) -> bool {
    std::fs::metadata(path).is_ok_and(|m| m.is_file())
}

/// Longest line accepted in a text input (scene, OBJ, MTL): a file without newlines, such as
/// `/dev/zero`, is refused after this many bytes instead of read to the memory limit.
pub const MAX_LINE: usize = 1 << 20;

/// Reads a whole input file, at most `limit` bytes (regular files are checked by size first;
/// other files, such as FIFOs or devices, are read until the limit and refused beyond it).
pub fn read_bounded(path: &Path, limit: u64) -> Result<Vec<u8>> {
    read_with(path, limit, None)
}

/// [`read_bounded`] for text: also refused at the first line longer than [`MAX_LINE`].
pub fn read_text_bounded(path: &Path, limit: u64) -> Result<Vec<u8>> {
    read_with(path, limit, Some(MAX_LINE))
}

fn read_with(path: &Path, limit: u64, max_line: Option<usize>) -> Result<Vec<u8>> {
    let mut file =
        std::fs::File::open(path).with_context(|| format!("cannot open {}", path.display()))?;
    let meta = file.metadata()?;
    if meta.is_dir() {
        bail!("{} is a directory", path.display());
    }
    if meta.is_file() && meta.len() > limit {
        bail!(
            "{} is {} bytes, more than the {limit} bytes luz reads from such a file",
            path.display(),
            meta.len()
        );
    }
    let mut buf = Vec::new();
    let mut chunk = vec![0u8; 1 << 16];
    let mut line = 0usize;
    loop {
        let n = file
            .read(&mut chunk)
            .with_context(|| format!("cannot read {}", path.display()))?;
        if n == 0 {
            break;
        }
        if let Some(max) = max_line {
            for &b in &chunk[..n] {
                line = if b == b'\n' { 0 } else { line + 1 };
                if line > max {
                    bail!(
                        "{} has a line longer than {max} bytes: not a text file (a device such as /dev/zero?)",
                        path.display()
                    );
                }
            }
        }
        buf.extend_from_slice(&chunk[..n]);
        if buf.len() as u64 > limit {
            bail!(
                "{} is not a regular file and yields more than {limit} bytes: refused",
                path.display()
            );
        }
    }
    Ok(buf)
}

/// [`read_text_bounded`] with the memory limit, as UTF-8 text.
pub fn read_text(path: &Path) -> Result<String> {
    let bytes = read_text_bounded(path, max_memory())?;
    String::from_utf8(bytes).with_context(|| format!("{} is not UTF-8 text", path.display()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sizes_parse_with_suffixes() {
        assert_eq!(parse_bytes("1024"), Ok(1024));
        assert_eq!(parse_bytes("2K"), Ok(2048));
        assert_eq!(parse_bytes("1.5G"), Ok(3 << 29));
        assert!(parse_bytes("0").is_err());
        assert!(parse_bytes("-1G").is_err());
        assert!(parse_bytes("nanG").is_err());
        assert!(parse_bytes("4Q").is_err());
    }

    #[test]
    fn default_limit_is_positive() {
        assert!(default_max_memory() > 0);
    }

    #[test]
    fn non_regular_files_are_read_with_a_bound() {
        let e = read_bounded(Path::new("/dev/zero"), 1 << 16).unwrap_err();
        assert!(format!("{e:#}").contains("not a regular file"), "{e:#}");
        let t = std::time::Instant::now();
        let e = read_text(Path::new("/dev/zero")).unwrap_err();
        assert!(format!("{e:#}").contains("not a text file"), "{e:#}");
        assert!(
            t.elapsed().as_secs_f64() < 5.0,
            "refused at the first long line"
        );
        let e = read_bounded(Path::new("/"), 1 << 16).unwrap_err();
        assert!(format!("{e:#}").contains("directory"), "{e:#}");
    }

    #[test]
    fn points_beyond_the_range_are_refused() {
        assert!(check_point("p", Vec3::splat(1e15)).is_ok());
        assert!(check_point("p", Vec3::new(0.0, 0.0, 2e15)).is_err());
        assert!(check_point("p", Vec3::new(f32::NAN, 0.0, 0.0)).is_err());
        assert!(check_length("r", 1e30).is_err());
    }
}
