//! Tools around the render loop: work splitting, part files, merges and checkpoints.

pub mod parts;
