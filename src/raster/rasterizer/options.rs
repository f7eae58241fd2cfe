//! The knobs a rasterizer is built with: by default every choice is made for the surface and
//! the direction; tests and benches fix one to check or to measure it.

use crate::raster::compute::Kernel;
use crate::raster::view::PixelFit;
use crate::raster::CountMode;

/// The most image pixels per counted front-facing facet at which a window is counted as
/// drawn by default. Drawn, every facet of the image costs its atomics, counted or not; from
/// the ID image only the counting pass does. Measured with `sweep --window 0.5 --method
/// raster` (θ 30, 60 × φ 30, 200, medians): at 16384², 131 k facets (about 9000 pixels a
/// counted facet) the ID image took 1.4–1.5 s and counting as drawn 1.7 s, at 2.1 M facets
/// (about 530) 2.0–2.1 s against 1.6 s; at 4096² with a window of 0.8, 131 k facets (about
/// 200), 144 ms against 101 ms.
pub const WINDOW_DRAWN_LIMIT: f64 = 2048.0;

/// A fault a test injects into the counts before their check ([`super::check`]), to show that
/// a count failing it is never used: one pixel more for the first facet that has any.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Fault {
    /// In one strategy's counts only: the direction goes to the next strategy.
    OnePixelMoreIn(CountMode),
    /// In every strategy's counts: none passes, and the direction is refused.
    OnePixelMoreEverywhere,
}

impl Fault {
    /// Whether it is injected into the counts of `mode`.
    pub fn applies_to(self, mode: CountMode) -> bool {
        match self {
            Fault::OnePixelMoreIn(m) => m == mode,
            Fault::OnePixelMoreEverywhere => true,
        }
    }
}

/// How a [`crate::raster::Rasterizer`] counts, given at construction. `Default` is what every
/// command uses: the strategy chosen for the surface, the compute shader's kernel per
/// direction, pixels fitted to the facets.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RasterOptions {
    /// The first strategy tried (each falls back to the next, see
    /// [`CountMode`]); `None`: chosen for the surface and boundary.
    pub count_mode: Option<CountMode>,
    /// The compute shader's kernel where it can draw the tile; `None`: chosen per direction
    /// ([`crate::raster::compute::ComputeRaster::kernel`]).
    pub kernel: Option<Kernel>,
    /// The most image pixels per counted front-facing facet at which a window is counted as
    /// drawn ([`WINDOW_DRAWN_LIMIT`]).
    pub window_drawn_limit: f64,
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
    /// The loop turns after which a strips invocation stops and flags itself short, as
    /// llvmpipe's limit (65535) makes it; `None`: the driver's own. Tests force it small to
    /// show that a short run is drawn again, never counted.
    pub loop_limit: Option<u32>,
    /// Whether each direction's counts are checked against its image's coverage
    /// ([`super::check`]): what every command does. Off, the strips skip summing their
    /// image, counting as drawn skips its pass over the depth target, and no row is
    /// `checked` (`cargo bench --bench raster` measures the difference); the ID image's and
    /// the kernel by rank's tallies, made within their counting passes, stay.
    pub check: bool,
    /// A fault injected into the counts before their check (tests only).
    pub fault: Option<Fault>,
    /// Two facets' counts a word in strips, 16 bits each, even where a word a facet fits
    /// (tests: a half that would overflow must send the direction elsewhere).
    pub packed_counts: bool,
}

impl Default for RasterOptions {
    fn default() -> Self {
        RasterOptions {
            count_mode: None,
            kernel: None,
            window_drawn_limit: WINDOW_DRAWN_LIMIT,
            compute_lines: None,
            count_span: None,
            tile_side: None,
            pixel_fit: PixelFit::Facets,
            loop_limit: None,
            check: true,
            fault: None,
            packed_counts: false,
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
