//! Image I/O: reading images (EXR, HDR, PNG, TX) and filtered texture lookups, through
//! OpenImageIO loaded on demand (see [`oiio`]).

#[allow(unsafe_code)] // the OpenImageIO shim's FFI
pub mod oiio;
mod texels;

pub use oiio::{ImageError, ImageF32, Texture, TextureSystem, Wrap, read_image_rgb};
pub use texels::{
    BadTexels, bad_texel_warning, clamp_texels, sanitize_image, sanitize_texels, texel_warning,
};
