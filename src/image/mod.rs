//! Image I/O: reading images (EXR, HDR, PNG, TX) and filtered texture lookups, through
//! OpenImageIO loaded on demand (see [`oiio`]).

pub mod oiio;

pub use oiio::{ImageError, ImageF32, Texture, TextureSystem, Wrap, read_image_rgb};
