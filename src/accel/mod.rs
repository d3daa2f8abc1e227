//! Acceleration structures: Embree for every render query, obvhs for cross-checks.

pub mod embree;
pub mod obvhs;
pub mod record;
