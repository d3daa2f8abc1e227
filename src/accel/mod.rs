//! Acceleration structures: Embree for every render query, obvhs for cross-checks.

#[allow(unsafe_code)] // the Embree FFI
pub mod embree;
#[cfg(feature = "tools")]
pub mod obvhs;
pub mod record;
