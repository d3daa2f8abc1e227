//! OpenImageIO through the C shim in `ffi/oiio_shim.{h,cpp}`: whole-image reads and bilinear
//! texture lookups. The only Rust module that talks to that library.
//!
//! The shim (and with it libOpenImageIO and its many dependencies) is loaded lazily, on the
//! first call that needs it, so a render without images never maps OpenImageIO. The shim's
//! shared object is embedded in the binary; at first use it is written to an anonymous
//! `memfd` file and `dlopen`ed from `/proc/self/fd/N` (or, when memfd is unavailable, from a
//! content-named file in the temp directory). `cargo install` therefore yields a
//! self-contained binary that needs only the system's OpenImageIO.
//!
//! Colour: every value is returned as stored in the file. 8-bit PNGs therefore come back
//! sRGB-encoded in 0..=1; luz does not linearise inside this module, because only the scene
//! knows whether an image is colour (decode with [`srgb_to_linear`] /
//! [`ImageF32::srgb_to_linear_in_place`]) or data such as roughness or normals (leave it).
//! EXR and HDR are linear already.
//!
//! Coordinates follow OpenImageIO: `s` left to right, `t` top to bottom, both over [0, 1]; the
//! centre of pixel (column `i`, row `j`, row 0 the top row) is at
//! `((i + 0.5) / width, (j + 0.5) / height)`.

use std::ffi::{CStr, CString, OsStr};
use std::fs::File;
use std::hash::{Hash, Hasher};
use std::io::Write;
use std::os::unix::ffi::OsStrExt;
use std::os::unix::io::FromRawFd;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, OnceLock};

#[allow(
    non_camel_case_types,
    non_upper_case_globals,
    non_snake_case,
    dead_code,
    unsafe_op_in_unsafe_fn,
    clippy::all,
    clippy::undocumented_unsafe_blocks
)]
mod ffi {
    //! bindgen's view of `ffi/oiio_shim.h`, with a run-time loader (`OiioShim`).
    include!(concat!(env!("OUT_DIR"), "/oiio_bindings.rs"));
}

/// The shim's shared object, built by `build.rs`.
static SHIM_SO: &[u8] = include_bytes!(concat!(env!("OUT_DIR"), "/liboiio_shim.so"));

/// Errors from image I/O. Messages name the file involved.
#[derive(Debug, thiserror::Error)]
pub enum ImageError {
    /// The OpenImageIO shim could not be loaded (OpenImageIO missing, memfd and temp dir
    /// unusable, ...). Cached: every later call reports the same error.
    #[error("cannot load the OpenImageIO shim (is libopenimageio installed?): {0}")]
    Load(String),
    /// The path cannot be passed to C (it contains a NUL byte).
    #[error("invalid image path '{}': contains a NUL byte", .0.display())]
    InvalidPath(PathBuf),
    /// OpenImageIO reported a failure for `path`; `message` always contains the path.
    #[error("{message}")]
    Oiio { path: PathBuf, message: String },
    /// Refused before OpenImageIO decodes anything: not a regular file, or a header claiming
    /// more pixels than the file or the memory limit can hold. The message names the file.
    #[error("{0}")]
    Refused(String),
}

/// Checks an image file before OpenImageIO opens it: it must be a regular file (a device or
/// FIFO could hang the decoder). Returns its size in bytes.
fn precheck(path: &Path) -> Result<u64, ImageError> {
    match std::fs::metadata(path) {
        Ok(m) if m.is_file() => Ok(m.len()),
        Ok(_) => Err(ImageError::Refused(format!(
            "image '{}' is not a regular file (luz reads images from regular files only)",
            path.display()
        ))),
        Err(e) => Err(ImageError::Refused(format!(
            "cannot open image '{}': {e}",
            path.display()
        ))),
    }
}

/// Checks the size an image header claims before any pixel is decoded: against the memory
/// limit (the decoded channels plus the float RGB copy), and for formats whose stream size is
/// bounded by the pixel count, against the file's size (PNG: deflate expands at most 1032×
/// and a row holds at least one filter byte and w/8 bytes; PNM/PFM are uncompressed).
pub fn check_claim(
    path: &Path,
    w: usize,
    h: usize,
    nc: usize,
    file_len: u64,
) -> Result<(), ImageError> {
    let name = path.display();
    if w == 0 || h == 0 {
        return Err(ImageError::Refused(format!(
            "image '{name}' is empty ({w}x{h})"
        )));
    }
    let px = w as u128 * h as u128;
    let bytes = px * (nc.max(1) as u128 * 4 + 12);
    crate::limits::check_claim(&format!("image '{name}' ({w}x{h}, {nc} channels)"), bytes)
        .map_err(|e| ImageError::Refused(e.to_string()))?;
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .unwrap_or("")
        .to_ascii_lowercase();
    let least = match ext.as_str() {
        "png" => (h as u128 * (1 + (w as u128).div_ceil(8)))
            .div_ceil(crate::limits::DEFLATE_RATIO as u128),
        "ppm" | "pgm" | "pnm" | "pbm" => h as u128 * (w as u128).div_ceil(8),
        "pfm" => px * nc.max(1) as u128 * 4,
        _ => 0,
    };
    if least > file_len as u128 {
        return Err(ImageError::Refused(format!(
            "image '{name}' claims {w}x{h} pixels, which need at least {least} bytes, but the file has {file_len}: truncated or corrupt"
        )));
    }
    Ok(())
}

/// Wrap mode of one texture axis: what lookups outside [0, 1] (and the bilinear footprint
/// of texels at the border) see.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Wrap {
    /// Coordinates repeat with period 1 (environment maps in longitude, tiling textures).
    #[default]
    Periodic,
    /// The edge texels extend outwards.
    Clamp,
    /// Texels outside the image are zero.
    Black,
}

impl Wrap {
    fn to_ffi(self) -> ffi::oiio_wrap {
        match self {
            Wrap::Periodic => ffi::oiio_wrap_OIIO_WRAP_PERIODIC,
            Wrap::Clamp => ffi::oiio_wrap_OIIO_WRAP_CLAMP,
            Wrap::Black => ffi::oiio_wrap_OIIO_WRAP_BLACK,
        }
    }

    /// Maps a texel index to one inside `0..n`, or `None` for a black texel.
    fn texel(self, i: i64, n: usize) -> Option<usize> {
        let n = n as i64;
        match self {
            Wrap::Periodic => Some(i.rem_euclid(n) as usize),
            Wrap::Clamp => Some(i.clamp(0, n - 1) as usize),
            Wrap::Black => (0..n).contains(&i).then_some(i as usize),
        }
    }
}

/// The loaded shim plus whatever keeps its file alive.
struct Loaded {
    shim: ffi::OiioShim,
    /// The memfd the shim was loaded from. Kept open for the life of the process so that its
    /// descriptor number (and thus the `/proc/self/fd/N` name the loader recorded) is never
    /// reused for another file.
    _memfd: Option<File>,
}

static SHIM: OnceLock<Result<Loaded, String>> = OnceLock::new();

/// Whether the OpenImageIO shim has been loaded into this process.
pub fn is_loaded() -> bool {
    SHIM.get().is_some_and(|r| r.is_ok())
}

/// The process-wide shim, loaded on first use.
fn shim() -> Result<&'static ffi::OiioShim, ImageError> {
    match SHIM.get_or_init(load_shim) {
        Ok(loaded) => Ok(&loaded.shim),
        Err(e) => Err(ImageError::Load(e.clone())),
    }
}

fn load_shim() -> Result<Loaded, String> {
    let loaded = match load_from_memfd() {
        Ok(l) => l,
        Err(memfd_err) => load_from_temp_file()
            .map_err(|tmp_err| format!("via memfd: {memfd_err}; via temp file: {tmp_err}"))?,
    };
    // SAFETY: oiio_abi_version takes no arguments and only returns a constant.
    let abi = unsafe { loaded.shim.oiio_abi_version() };
    if abi as u32 != ffi::OIIO_SHIM_ABI_VERSION {
        return Err(format!(
            "shim ABI version {abi}, expected {}",
            ffi::OIIO_SHIM_ABI_VERSION
        ));
    }
    Ok(loaded)
}

fn load_from_memfd() -> Result<Loaded, String> {
    // SAFETY: the name is a valid NUL-terminated string; memfd_create has no other inputs.
    let fd = unsafe { libc::memfd_create(c"luz-oiio-shim".as_ptr(), libc::MFD_CLOEXEC) };
    if fd < 0 {
        return Err(format!("memfd_create: {}", std::io::Error::last_os_error()));
    }
    // SAFETY: fd is a freshly created descriptor that nothing else owns.
    let mut file = unsafe { File::from_raw_fd(fd) };
    file.write_all(SHIM_SO)
        .map_err(|e| format!("writing the memfd: {e}"))?;
    let path = format!("/proc/self/fd/{fd}");
    // SAFETY: the file holds exactly the shim built by build.rs for this binary. Its static
    // initialisers (OpenImageIO's) are the only code run by loading, and the symbol types come
    // from bindgen over the same header the shim was compiled against.
    let shim = unsafe { ffi::OiioShim::new(&path) }.map_err(|e| format!("dlopen {path}: {e}"))?;
    Ok(Loaded {
        shim,
        _memfd: Some(file),
    })
}

fn load_from_temp_file() -> Result<Loaded, String> {
    let mut hasher = std::hash::DefaultHasher::new();
    SHIM_SO.hash(&mut hasher);
    let name = format!("luz-oiio-shim-{:016x}.so", hasher.finish());
    let path = std::env::temp_dir().join(name);
    // Reuse a previous process's copy only if it is byte-identical to ours.
    let up_to_date = std::fs::read(&path).is_ok_and(|bytes| bytes == SHIM_SO);
    if !up_to_date {
        // Written under a private name and renamed, so a concurrent process never loads a
        // half-written file.
        let tmp = path.with_extension(format!("so.{}.tmp", std::process::id()));
        std::fs::write(&tmp, SHIM_SO).map_err(|e| format!("writing {}: {e}", tmp.display()))?;
        std::fs::rename(&tmp, &path).map_err(|e| {
            let _ = std::fs::remove_file(&tmp);
            format!("renaming to {}: {e}", path.display())
        })?;
    }
    // SAFETY: as in load_from_memfd; the file's content was just written or checked equal to
    // the embedded shim.
    let shim = unsafe { ffi::OiioShim::new(path.as_os_str()) }
        .map_err(|e| format!("dlopen {}: {e}", path.display()))?;
    Ok(Loaded { shim, _memfd: None })
}

/// The calling thread's last shim error, made sure to mention `path`.
fn oiio_error(shim: &ffi::OiioShim, path: &Path) -> ImageError {
    // SAFETY: oiio_last_error returns a pointer to a NUL-terminated thread-local string (never
    // NULL by contract, checked anyway) valid until the next shim call on this thread; it is
    // copied before any other call.
    let mut message = unsafe {
        let p = shim.oiio_last_error();
        if p.is_null() {
            String::new()
        } else {
            CStr::from_ptr(p).to_string_lossy().into_owned()
        }
    };
    if message.is_empty() {
        message = "unknown OpenImageIO error".to_owned();
    }
    let shown = path.display().to_string();
    if !message.contains(&shown) {
        message = format!("'{shown}': {message}");
    }
    ImageError::Oiio {
        path: path.to_owned(),
        message,
    }
}

fn c_path(path: &Path) -> Result<CString, ImageError> {
    CString::new(OsStr::as_bytes(path.as_os_str()))
        .map_err(|_| ImageError::InvalidPath(path.to_owned()))
}

/// A float RGB image, row-major, row 0 at the top.
#[derive(Clone, Debug, PartialEq)]
pub struct ImageF32 {
    pub width: usize,
    pub height: usize,
    pub rgb: Vec<[f32; 3]>,
}

/// The file's header through ImageInput (no pixel is read), checked against the file's size
/// and luz's limits before anything is allocated: the C path, width, height and channels.
/// The file is checked before `shim` is called, so a missing file never loads OpenImageIO.
fn checked_header(
    path: &Path,
    shim: impl FnOnce() -> Result<&'static ffi::OiioShim, ImageError>,
) -> Result<(CString, usize, usize, usize), ImageError> {
    let file_len = precheck(path)?;
    let shim = shim()?;
    let cpath = c_path(path)?;
    let (mut w, mut h, mut nc) = (0usize, 0usize, 0usize);
    // SAFETY: cpath is NUL-terminated and outlives the call; the out-pointers are valid.
    let rc = unsafe { shim.oiio_image_info(cpath.as_ptr(), &mut w, &mut h, &mut nc) };
    if rc != 0 {
        return Err(oiio_error(shim, path));
    }
    check_claim(path, w, h, nc, file_len)?;
    Ok((cpath, w, h, nc))
}

/// Reads the first subimage of an image file (EXR of any compression, HDR, PNG, TX, ...) as
/// float RGB. Grey images are replicated to RGB and alpha is dropped (not multiplied in).
pub fn read_image_rgb(path: &Path) -> Result<ImageF32, ImageError> {
    let (cpath, w, h, _) = checked_header(path, shim)?;
    let shim = shim()?;
    let n = w
        .checked_mul(h)
        .filter(|&n| n.checked_mul(3).is_some())
        .ok_or_else(|| ImageError::Oiio {
            path: path.to_owned(),
            message: format!("'{}': image of {w}x{h} is too large", path.display()),
        })?;
    let mut rgb = vec![[0.0f32; 3]; n];
    // SAFETY: rgb holds n * 3 contiguous f32 ([f32; 3] has no padding) and the shim writes at
    // most n_floats of them; it checks n_floats against the image it opens, so a file changed
    // since oiio_image_info is an error rather than an overrun.
    let rc = unsafe { shim.oiio_read_image_rgb(cpath.as_ptr(), rgb.as_mut_ptr().cast(), n * 3) };
    if rc != 0 {
        return Err(oiio_error(shim, path));
    }
    Ok(ImageF32 {
        width: w,
        height: h,
        rgb,
    })
}

impl ImageF32 {
    /// The pixel at column `x`, row `y` (row 0 at the top).
    pub fn pixel(&self, x: usize, y: usize) -> [f32; 3] {
        self.rgb[y * self.width + x]
    }

    /// Bilinear interpolation at (s, t) with OpenImageIO's convention (see the module docs),
    /// so that it matches [`Texture::lookup`] of the same pixels. Computed in f64.
    pub fn bilinear(&self, s: f32, t: f32, wrap_s: Wrap, wrap_t: Wrap) -> [f32; 3] {
        let x = f64::from(s) * self.width as f64 - 0.5;
        let y = f64::from(t) * self.height as f64 - 0.5;
        let (x0, y0) = (x.floor(), y.floor());
        let (fx, fy) = (x - x0, y - y0);
        let (x0, y0) = (x0 as i64, y0 as i64);
        let mut acc = [0.0f64; 3];
        for (dy, wy) in [(0, 1.0 - fy), (1, fy)] {
            let Some(row) = wrap_t.texel(y0 + dy, self.height) else {
                continue;
            };
            for (dx, wx) in [(0, 1.0 - fx), (1, fx)] {
                let Some(col) = wrap_s.texel(x0 + dx, self.width) else {
                    continue;
                };
                let p = self.pixel(col, row);
                for c in 0..3 {
                    acc[c] += wx * wy * f64::from(p[c]);
                }
            }
        }
        acc.map(|v| v as f32)
    }

    /// Decodes sRGB-encoded values (8-bit PNG colour textures) to linear, in place.
    pub fn srgb_to_linear_in_place(&mut self) {
        for p in &mut self.rgb {
            *p = p.map(srgb_to_linear);
        }
    }
}

/// The sRGB electro-optical transfer function (IEC 61966-2-1): encoded 0..=1 to linear.
pub fn srgb_to_linear(v: f32) -> f32 {
    if v <= 0.04045 {
        v / 12.92
    } else {
        ((v + 0.055) / 1.055).powf(2.4)
    }
}

/// Owner of a private OpenImageIO TextureSystem; destroyed when the last [`Texture`] opened
/// from it and the `TextureSystem` itself are dropped.
struct TexSysInner {
    shim: &'static ffi::OiioShim,
    raw: *mut ffi::oiio_texsys,
}

// SAFETY: OpenImageIO's TextureSystem is documented thread-safe: texture handles may be opened
// and looked up from any number of threads at once (it keeps per-thread state internally).
// The pointer is freed only in Drop, when no other reference exists.
unsafe impl Send for TexSysInner {}
// SAFETY: see Send; every method used through a shared reference is thread-safe in OIIO.
unsafe impl Sync for TexSysInner {}

impl Drop for TexSysInner {
    fn drop(&mut self) {
        // SAFETY: raw came from oiio_texsys_create and is freed once; every Texture holds an
        // Arc to this, so none outlives it.
        unsafe { self.shim.oiio_texsys_free(self.raw) };
    }
}

/// A private OpenImageIO TextureSystem (its own cache, not OpenImageIO's shared one).
/// Cheap to clone: clones share the system.
#[derive(Clone)]
pub struct TextureSystem {
    inner: Arc<TexSysInner>,
}

impl std::fmt::Debug for TextureSystem {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("TextureSystem").finish_non_exhaustive()
    }
}

impl TextureSystem {
    /// Creates a TextureSystem, loading OpenImageIO on first use in the process.
    pub fn new() -> Result<Self, ImageError> {
        let shim = shim()?;
        // SAFETY: no arguments; the result is checked for NULL.
        let raw = unsafe { shim.oiio_texsys_create() };
        if raw.is_null() {
            return Err(oiio_error(shim, Path::new("(texture system)")));
        }
        Ok(Self {
            inner: Arc::new(TexSysInner { shim, raw }),
        })
    }

    /// Opens a texture for bilinear lookups with the given wrap modes. The file's header is read
    /// now, so a missing or unreadable file is an error here, not at lookup time.
    pub fn open(&self, path: &Path, wrap_s: Wrap, wrap_t: Wrap) -> Result<Texture, ImageError> {
        let shim = self.inner.shim;
        // Header first, through ImageInput (no tile is read), so a hostile claim is refused
        // before the texture system allocates or decodes anything.
        let (cpath, ..) = checked_header(path, || Ok(shim))?;
        // SAFETY: the texture system pointer is live (we hold the Arc); cpath is NUL-terminated.
        let raw = unsafe { shim.oiio_texture_open(self.inner.raw, cpath.as_ptr()) };
        if raw.is_null() {
            return Err(oiio_error(shim, path));
        }
        let (mut w, mut h, mut nc) = (0usize, 0usize, 0usize);
        // SAFETY: raw is a live texture; the out-pointers are valid.
        let rc = unsafe { shim.oiio_texture_info(raw, &mut w, &mut h, &mut nc) };
        let tex = Texture {
            sys: Arc::clone(&self.inner),
            raw,
            path: path.to_owned(),
            width: w,
            height: h,
            channels: nc,
            wrap_s,
            wrap_t,
            warned: AtomicBool::new(false),
        };
        if rc != 0 {
            return Err(oiio_error(shim, path));
        }
        Ok(tex)
    }
}

/// An opened texture: bilinear lookups of its top level, no MIP filtering.
pub struct Texture {
    sys: Arc<TexSysInner>,
    raw: *mut ffi::oiio_texture,
    path: PathBuf,
    width: usize,
    height: usize,
    channels: usize,
    wrap_s: Wrap,
    wrap_t: Wrap,
    /// Whether a failed lookup has been reported (once per texture, not per sample).
    warned: AtomicBool,
}

// SAFETY: the shim's texture is immutable after open, and lookups go to OpenImageIO's
// TextureSystem, which is thread-safe for concurrent lookups (per-thread state is looked up by
// OIIO for the calling thread). The shared TexSysInner is Send + Sync (see there).
unsafe impl Send for Texture {}
// SAFETY: see Send; lookups only read the texture and call thread-safe OIIO methods.
unsafe impl Sync for Texture {}

impl Drop for Texture {
    fn drop(&mut self) {
        // SAFETY: raw came from oiio_texture_open and is freed once, before the texture
        // system (which self.sys keeps alive until after this).
        unsafe { self.sys.shim.oiio_texture_free(self.raw) };
    }
}

impl std::fmt::Debug for Texture {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Texture")
            .field("path", &self.path)
            .field("width", &self.width)
            .field("height", &self.height)
            .field("channels", &self.channels)
            .field("wrap_s", &self.wrap_s)
            .field("wrap_t", &self.wrap_t)
            .finish()
    }
}

impl Texture {
    pub fn path(&self) -> &Path {
        &self.path
    }
    pub fn width(&self) -> usize {
        self.width
    }
    pub fn height(&self) -> usize {
        self.height
    }
    /// Channels in the file (lookups always return RGB).
    pub fn channels(&self) -> usize {
        self.channels
    }
    pub fn wrap(&self) -> (Wrap, Wrap) {
        (self.wrap_s, self.wrap_t)
    }

    /// Bilinear RGB at (s, t). A failure (possible only if the file became unreadable after
    /// open) yields black and is reported once on stderr, so a render is not aborted per
    /// sample; use [`Texture::try_lookup`] to see errors.
    pub fn lookup(&self, s: f32, t: f32) -> [f32; 3] {
        self.try_lookup(s, t).unwrap_or_else(|e| {
            self.warn(&e);
            [0.0; 3]
        })
    }

    /// Bilinear RGB at (s, t), or OpenImageIO's error.
    pub fn try_lookup(&self, s: f32, t: f32) -> Result<[f32; 3], ImageError> {
        let shim = self.sys.shim;
        let mut out = [0.0f32; 3];
        // SAFETY: raw is live for &self; out has room for 3 floats.
        let rc = unsafe {
            shim.oiio_texture_lookup(
                self.raw,
                s,
                t,
                self.wrap_s.to_ffi(),
                self.wrap_t.to_ffi(),
                out.as_mut_ptr(),
            )
        };
        if rc != 0 {
            return Err(oiio_error(shim, &self.path));
        }
        Ok(out)
    }

    /// Bilinear RGB at each (s[i], t[i]) into out[i], in one call into the shim. Errors as
    /// in [`Texture::lookup`] (the whole batch becomes black).
    ///
    /// # Panics
    /// If the three slices differ in length.
    pub fn lookup_batch(&self, s: &[f32], t: &[f32], out: &mut [[f32; 3]]) {
        if let Err(e) = self.try_lookup_batch(s, t, out) {
            self.warn(&e);
            out.fill([0.0; 3]);
        }
    }

    /// Batched [`Texture::try_lookup`].
    ///
    /// # Panics
    /// If the three slices differ in length.
    pub fn try_lookup_batch(
        &self,
        s: &[f32],
        t: &[f32],
        out: &mut [[f32; 3]],
    ) -> Result<(), ImageError> {
        assert!(
            s.len() == t.len() && s.len() == out.len(),
            "lookup_batch: s, t and out differ in length ({}, {}, {})",
            s.len(),
            t.len(),
            out.len()
        );
        let shim = self.sys.shim;
        // SAFETY: raw is live for &self; s and t hold n floats each and out n * 3 contiguous
        // floats ([f32; 3] has no padding), as the shim reads and writes.
        let rc = unsafe {
            shim.oiio_texture_lookup_batch(
                self.raw,
                s.len(),
                s.as_ptr(),
                t.as_ptr(),
                self.wrap_s.to_ffi(),
                self.wrap_t.to_ffi(),
                out.as_mut_ptr().cast(),
            )
        };
        if rc != 0 {
            return Err(oiio_error(shim, &self.path));
        }
        Ok(())
    }

    fn warn(&self, e: &ImageError) {
        if !self.warned.swap(true, Ordering::Relaxed) {
            eprintln!("warning: texture lookups return black: {e}");
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn checker() -> ImageF32 {
        ImageF32 {
            width: 2,
            height: 2,
            rgb: vec![[0.0; 3], [1.0; 3], [2.0; 3], [3.0; 3]],
        }
    }

    #[test]
    fn bilinear_hits_pixel_centres() {
        let img = checker();
        for j in 0..2 {
            for i in 0..2 {
                let s = (i as f32 + 0.5) / 2.0;
                let t = (j as f32 + 0.5) / 2.0;
                assert_eq!(
                    img.bilinear(s, t, Wrap::Clamp, Wrap::Clamp),
                    img.pixel(i, j)
                );
            }
        }
        // The image centre averages all four pixels.
        assert_eq!(img.bilinear(0.5, 0.5, Wrap::Clamp, Wrap::Clamp), [1.5; 3]);
    }

    #[test]
    fn bilinear_wrap_modes_at_the_border() {
        let img = checker();
        // s = 0 lies halfway between column 0 and the column left of it.
        let t = 0.25; // row 0
        assert_eq!(img.bilinear(0.0, t, Wrap::Clamp, Wrap::Clamp), [0.0; 3]);
        assert_eq!(img.bilinear(0.0, t, Wrap::Periodic, Wrap::Clamp), [0.5; 3]);
        assert_eq!(img.bilinear(0.0, t, Wrap::Black, Wrap::Clamp), [0.0; 3]);
        assert_eq!(img.bilinear(1.0, t, Wrap::Black, Wrap::Clamp), [0.5; 3]);
        // Periodic repeats with period 1 (up to the rounding of 0.3 + 2.0 in f32).
        let a = img.bilinear(0.3 + 2.0, 0.6 - 1.0, Wrap::Periodic, Wrap::Periodic);
        let b = img.bilinear(0.3, 0.6, Wrap::Periodic, Wrap::Periodic);
        assert!((0..3).all(|c| (a[c] - b[c]).abs() < 1e-5), "{a:?} vs {b:?}");
    }

    #[test]
    fn srgb_curve_endpoints() {
        assert_eq!(srgb_to_linear(0.0), 0.0);
        assert!((srgb_to_linear(1.0) - 1.0).abs() < 1e-6);
        assert!((srgb_to_linear(0.5) - 0.214_041_14).abs() < 1e-6);
    }
}
