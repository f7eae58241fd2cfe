//! The knobs a rasterizer is built with: by default every choice is made for the surface and
//! the direction; tests and benches fix one to check or to measure it.

use crate::raster::compute::{Kernel, MAX_PIXELS_PER_FACET};
use crate::raster::view::PixelFit;

/// How a [`crate::raster::Rasterizer`] counts, given at construction. `Default` is what every
/// command uses: the strategy chosen for the surface, the compute shader's kernel per
/// direction, pixels fitted to the facets.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RasterOptions {
    /// The first strategy tried (each falls back to the next, see
    /// [`crate::raster::CountMode`]); `None`: chosen for the surface and boundary.
    pub count_mode: Option<crate::raster::CountMode>,
    /// The compute shader's kernel where it can draw the tile; `None`: chosen per direction
    /// ([`crate::raster::compute::ComputeRaster::kernel`]).
    pub kernel: Option<Kernel>,
    /// The most image pixels per front-facing facet at which the compute shader is used.
    pub compute_limit: f64,
    /// Lines of cells per dispatch the strips start at (halved whenever an invocation runs
    /// short); `None`: the shader's default.
    pub compute_lines: Option<u32>,
    /// Ids per binding of the counts (rounded down to the offset alignment, capped by one
    /// binding): what a mesh larger than one binding gets; `None`: one binding's worth.
    pub count_span: Option<u64>,
    /// The most pixels a side of a tile (capped by the adapter's limit); `None`: the largest.
    pub tile_side: Option<u32>,
    /// How each direction's frame and pixels are chosen (pictures ask for square pixels).
    pub pixel_fit: PixelFit,
}

impl Default for RasterOptions {
    fn default() -> Self {
        RasterOptions {
            count_mode: None,
            kernel: None,
            compute_limit: MAX_PIXELS_PER_FACET,
            compute_lines: None,
            count_span: None,
            tile_side: None,
            pixel_fit: PixelFit::Facets,
        }
    }
}

impl RasterOptions {
    /// Square pixels and screen right horizontal in every direction, as a picture shows them.
    pub fn square_pixels() -> Self {
        RasterOptions {
            pixel_fit: PixelFit::Square,
            ..Default::default()
        }
    }
}
