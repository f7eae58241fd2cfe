//! The WGSL sources, embedded from `shaders/` (which holds WGSL only).

/// Vertex + fragment: the ID buffer.
pub const IDS: &str = include_str!("../../shaders/ids.wgsl");
/// Compute: run-length per-facet pixel counts.
pub const COUNT: &str = include_str!("../../shaders/count.wgsl");
/// Fragment, compiled after [`IDS`]: counting the pixels as they are drawn, front to back.
pub const COUNT_DRAWN: &str = include_str!("../../shaders/count_drawn.wgsl");
/// Compute: rasterizing a grid heightfield's small facets by rank, and counting by rank.
pub const COMPUTE_RANKS: &str = include_str!("../../shaders/compute_ranks.wgsl");
/// Compute: rasterizing and counting a grid heightfield's small facets strip by strip.
pub const COMPUTE_STRIPS: &str = include_str!("../../shaders/compute_strips.wgsl");
