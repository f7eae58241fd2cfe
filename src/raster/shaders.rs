//! The WGSL sources, embedded from `shaders/` (which holds WGSL only).

/// Vertex + fragment: the ID buffer.
pub const IDS: &str = include_str!("../../shaders/ids.wgsl");
/// Compute: run-length per-facet pixel counts.
pub const COUNT: &str = include_str!("../../shaders/count.wgsl");
/// Fragment, compiled after [`IDS`]: counting the pixels as they are drawn, front to back.
pub const COUNT_DRAWN: &str = include_str!("../../shaders/count_drawn.wgsl");
/// Compiled before the snapping and each of the two kernels below: a grid's layout, a cell's
/// snapped corners and its facets' edge functions.
pub const GRID_CELLS: &str = include_str!("../../shaders/grid_cells.wgsl");
/// Compute, compiled after [`GRID_CELLS`]: rasterizing a grid heightfield's small facets by
/// rank, and counting by rank.
pub const COMPUTE_RANKS: &str = include_str!("../../shaders/compute_ranks.wgsl");
/// Vertex and fragment, compiled after [`GRID_CELLS`]: a grid's vertices and cell centres
/// snapped to the pixel grid, once per direction, drawn into a texture for both kernels.
pub const SNAP_CORNERS: &str = include_str!("../../shaders/snap_corners.wgsl");
/// Compute, compiled after [`GRID_CELLS`]: rasterizing and counting a grid heightfield's small
/// facets strip by strip.
pub const COMPUTE_STRIPS: &str = include_str!("../../shaders/compute_strips.wgsl");
/// Compute: a direction's visible pixels summed from the strips' image, for several
/// directions a submission.
pub const SUM_TAKEN: &str = include_str!("../../shaders/sum_taken.wgsl");

/// A shader compiled after the one it builds on, as one module (WGSL has no include):
/// [`COUNT_DRAWN`] after [`IDS`], the compute kernels and [`SNAP_CORNERS`] after [`GRID_CELLS`].
pub fn after(base: &str, src: &str) -> String {
    format!("{base}\n{src}")
}
