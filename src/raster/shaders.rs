//! The WGSL sources, embedded from `shaders/` (which holds WGSL only).

/// Vertex + fragment: the ID buffer.
pub const IDS: &str = include_str!("../../shaders/ids.wgsl");
/// Compute: run-length per-facet pixel counts.
pub const COUNT: &str = include_str!("../../shaders/count.wgsl");
