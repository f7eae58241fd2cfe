//! The GPU work: the mesh uploaded once, then per direction the facets binned per tile
//! ([`bin_facets`], CPU), an ID buffer rendered tile by tile, per-facet pixel counts
//! accumulated on the GPU in parts of at most one storage binding, and only the counts read
//! back. A grid heightfield can instead be drawn front to back and its pixels counted as they
//! are drawn ([`CountMode::Drawn`]), or, where its facets are small on the image, be drawn and
//! counted by rank in that order by a compute shader ([`CountMode::Compute`], see
//! [`crate::raster::compute`]). A sweep asks for several directions' totals at once
//! ([`Rasterizer::count_totals`]): those drawn in strips go in one submission and only their
//! sums come back. The programs come from the device's [`Pipelines`], created once per device.

use std::time::Instant;

use facetvis_oracle::Boundary;

use crate::error::{Error, Param, Result};
use crate::raster::binning::{bin_facets, Bins};
use crate::raster::compute::{self, ComputeRaster, Kernel, StripsCopies, StripsView};
use crate::raster::corners::Corners;
use crate::raster::device::Gpu;
use crate::raster::order::{copies_in_order, DirectionOrder, GridOrder};
use crate::raster::pipelines::{
    buffer_group, Instance, Pipelines, Vertex, DEPTH_FORMAT, DRAWN_DEPTH_FORMAT, ID_FORMAT,
};
use crate::raster::view::{PixelFit, Tile, View};
use crate::surface::Surface;

/// Tiles are at most this many pixels on a side (and at most the adapter's texture limit):
/// 8192² × (4 B id + 4 B depth) = 512 MiB of targets.
pub const TILE: u32 = 8192;

/// How the pixels are counted.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CountMode {
    /// A counting pass over the ID buffer: runs of equal ids along a row, one atomic per run
    /// (the default for other meshes and boundaries: fewer atomics than one per pixel).
    Runs,
    /// As they are drawn, front to back, with no ID buffer and no pass over the image: each
    /// pixel counts once, for the first facet drawn over it, by one atomic in the fragment
    /// shader (grid heightfields, see [`crate::raster::order`]; the default for a finite patch
    /// of one where the compute shader is not used, and for a periodic one, see
    /// [`Rasterizer::of_surface`]). Where it cannot be used (a mesh with no known front-to-back
    /// order, periodic copies whose period does not cover the grid, counts in several parts,
    /// the ID image asked for, a device that cannot test depth first), the count is by
    /// `Runs`.
    Drawn,
    /// One atomic per pixel (kept to measure the choice against).
    Pixels,
    /// Rasterized and counted in a compute shader, by rank in the front-to-back order (grid
    /// heightfields, see [`crate::raster::compute`]; the default for a finite patch of one).
    /// Used where the facets are small on the image ([`crate::raster::compute::suits`]), the
    /// image's keys fit one storage binding (33.5 M pixels on lavapipe) and the surface's
    /// vertices lie on its grid's axes; elsewhere, and where a facet turns out too large for
    /// the shader, the direction is counted as drawn (or, where that cannot be used either,
    /// by `Runs`).
    Compute,
}

/// Per-facet pixel counts for one direction, with what produced them.
#[derive(Debug, Clone, PartialEq)]
pub struct RasterCounts {
    /// Pixels won by each facet (0 for uncounted facets).
    pub counts: Vec<u32>,
    pub view: View,
    pub tiles: usize,
    /// How the pixels were counted (`Compute` falls back to `Drawn`, and `Drawn` to `Runs`,
    /// where it cannot be used).
    pub mode: CountMode,
    /// Binning and rendering (CPU binning included).
    pub render_seconds: f64,
    pub count_seconds: f64,
    pub readback_seconds: f64,
}

impl RasterCounts {
    /// Σ visible area of the counted facets: pixels × the exact pixel area.
    pub fn visible_area(&self) -> f64 {
        self.total(0.0).visible_area()
    }

    /// What G1 needs of these counts: their sum, with the view's pixel and projected areas;
    /// `seconds` is what the direction took.
    pub fn total(&self, seconds: f64) -> RasterTotal {
        // Summed as integers (exact, vectorised, in parallel and in any order): the same value
        // as summing the counts as f64, whose partial sums are integers below 2^53.
        use rayon::prelude::*;
        let pixels: u64 = self
            .counts
            .par_iter()
            .with_min_len(1 << 16)
            .map(|&c| u64::from(c))
            .sum();
        RasterTotal::of(&self.view, pixels, self.mode, seconds)
    }

    /// The G1 measurement these counts give (the denominator is the view's analytic one).
    pub fn measurement(
        &self,
        gpu: &Gpu,
        dir: crate::direction::Direction,
        mode: crate::boundary::BoundaryMode,
        resolution: u32,
        seconds: f64,
    ) -> crate::measurement::Measurement {
        self.total(seconds).measurement(gpu, dir, mode, resolution)
    }
}

/// One direction's visible pixels, with what G1 needs of its view: what a sweep keeps of a
/// direction ([`Rasterizer::count_totals`]), with no per-facet counts.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RasterTotal {
    /// Pixels won by the counted facets.
    pub pixels: u64,
    /// The exact area of a pixel, and Σ projected area of the counted front-facing facets
    /// (analytic, f64).
    pub pixel_area: f64,
    pub projected_area: f64,
    /// How many facets are counted and front-facing.
    pub counted_front: usize,
    pub mode: CountMode,
    /// The direction's seconds (in a batch, its share of the batch's).
    pub seconds: f64,
}

impl RasterTotal {
    fn of(view: &View, pixels: u64, mode: CountMode, seconds: f64) -> RasterTotal {
        RasterTotal {
            pixels,
            pixel_area: view.grid.pixel_area(),
            projected_area: view.projected_area,
            counted_front: view.counted_front,
            mode,
            seconds,
        }
    }

    /// Σ visible area of the counted facets: pixels × the exact pixel area.
    pub fn visible_area(&self) -> f64 {
        self.pixels as f64 * self.pixel_area
    }

    /// The G1 measurement of this direction (the denominator is the view's analytic one).
    pub fn measurement(
        &self,
        gpu: &Gpu,
        dir: crate::direction::Direction,
        mode: crate::boundary::BoundaryMode,
        resolution: u32,
    ) -> crate::measurement::Measurement {
        let visible = self.visible_area();
        let projected = self.projected_area;
        crate::measurement::Measurement {
            method: crate::method::Method::Raster,
            theta_deg: dir.theta_deg,
            phi_deg: dir.phi_deg,
            g1: (projected > 0.0).then(|| visible / projected),
            visible_area: visible,
            projected_area: projected,
            seconds: self.seconds,
            error_bound: None,
            g1_bound: None,
            resolution: Some(resolution),
            predicted_error: None,
            adapter: Some(gpu.adapter_name.clone()),
            boundary: mode.label(),
            counted_facets: self.counted_front,
        }
    }
}

struct Targets {
    width: u32,
    height: u32,
    /// Not made when the pixels are counted as drawn.
    ids: Option<wgpu::Texture>,
    depth: wgpu::Texture,
}

/// A surface resident on the GPU, ready to be measured from any direction.
pub struct Rasterizer<'g> {
    gpu: &'g Gpu,
    pipelines: &'g Pipelines,
    positions: &'g [[f64; 3]],
    triangles: &'g [[u32; 3]],
    counted: Vec<bool>,
    /// Whether every facet counts (no window): then no counts need clearing.
    all_counted: bool,
    boundary: Boundary,
    centre: [f64; 3],
    /// The vertex buffer, uploaded when first drawn (the compute shader needs none).
    vertices: Option<wgpu::Buffer>,
    /// How the vertex buffer holds the corners (the index lists name its entries).
    corners: Corners,
    counts: wgpu::Buffer,
    /// Where the counts are read from: a copy, unless the counts buffer itself can be mapped
    /// (`None`, see [`Gpu::write_in_place`]).
    readback: Option<wgpu::Buffer>,
    uniform: wgpu::Buffer,
    count_mode: CountMode,
    /// The surface's front-to-back order, for counting as drawn.
    order: Option<GridOrder>,
    /// The period, where periodic copies can be drawn in that order too: the boundary is
    /// periodic and its period covers the grid (see [`copies_in_order`]).
    copies_period: Option<[f64; 2]>,
    /// Whether the grid wraps exactly: its period is its extent, and its last column and row
    /// are its first moved by one period. Then the compute shader draws its copies in strips
    /// ([`StripsCopies`]).
    wraps: bool,
    /// The compute-shader rasterizer's positions and image, made on its first use (`Some(None)`:
    /// the surface cannot be drawn by it, see [`ComputeRaster::new`]), and the most image
    /// pixels per facet at which it is used.
    compute: Option<Option<ComputeRaster>>,
    compute_limit: f64,
    /// The compute shader's kernel where set, else chosen per direction.
    kernel: Option<Kernel>,
    view_group: wgpu::BindGroup,
    /// The counts, bound for fragments (counting as drawn).
    /// `None` when the counts exceed one storage binding (they are then bound in parts, and
    /// counted from the ID image).
    drawn_group: Option<wgpu::BindGroup>,
    targets: Option<Targets>,
    /// The direction's index list (made anew per direction, written through its mapping).
    indices: Option<wgpu::Buffer>,
    instances: Option<(wgpu::Buffer, u64)>,
    tile_side: u32,
    /// How each direction's frame and pixels are chosen (pictures ask for square pixels).
    pixel_fit: PixelFit,
    /// Ids per counts binding (a multiple of the storage offset alignment).
    count_span: u64,
}

/// The most ids one storage binding of the counts holds, aligned for binding offsets.
fn default_count_span(gpu: &Gpu) -> u64 {
    let align = (gpu.limits.min_storage_buffer_offset_alignment as u64 / 4).max(1);
    let span = gpu.limits.max_storage_buffer_binding_size / 4;
    (span / align * align).max(align)
}

/// Whether a whole grid heightfield wraps with `period`: it spans exactly one period along x
/// and y, and each vertex of its last column (row) is the first column's (row's) moved by
/// exactly one period, at the same height.
fn wraps(s: &Surface, period: [f64; 2]) -> bool {
    let Some(g) = s.grid.as_ref() else {
        return false;
    };
    let (nx, ny) = (g.grid.nx, g.grid.ny);
    let p = &s.positions;
    let (lo, hi) = s.bounds();
    let moved = |a: usize, b: usize, d: [f64; 2]| p[b] == [p[a][0] + d[0], p[a][1] + d[1], p[a][2]];
    hi[0] - lo[0] == period[0]
        && hi[1] - lo[1] == period[1]
        && p.len() >= nx * ny
        && (0..ny).all(|j| moved(j * nx, j * nx + nx - 1, [period[0], 0.0]))
        && (0..nx).all(|i| moved(i, (ny - 1) * nx + i, [0.0, period[1]]))
}

/// The positions of entries `range` of the corner layout (see [`Corners`]), relative to
/// `centre` and in f32 (built in parallel).
pub fn entry_vertices(
    positions: &[[f64; 3]],
    triangles: &[[u32; 3]],
    corners: &Corners,
    range: std::ops::Range<usize>,
    centre: [f64; 3],
) -> Vec<Vertex> {
    use rayon::prelude::*;
    range
        .into_par_iter()
        .with_min_len(4096)
        .map(|e| {
            let p = positions[corners.vertex(triangles, e) as usize];
            Vertex {
                position: [
                    (p[0] - centre[0]) as f32,
                    (p[1] - centre[1]) as f32,
                    (p[2] - centre[2]) as f32,
                ],
            }
        })
        .collect()
}

/// Entries per piece of the vertex upload: the host holds one piece at a time.
const UPLOAD_ENTRIES: usize = 1 << 18;

impl<'g> Rasterizer<'g> {
    /// Borrows the mesh for the views, refusing first what the adapter or the machine cannot
    /// hold; the programs are the device's. The mesh is uploaded once, when first drawn by the
    /// fixed-function pipeline ([`Rasterizer::upload_vertices`]).
    pub fn new(
        gpu: &'g Gpu,
        positions: &'g [[f64; 3]],
        triangles: &'g [[u32; 3]],
        boundary: Boundary,
    ) -> Result<Rasterizer<'g>> {
        let n = triangles.len();
        let counts_bytes = (n as u64 + 1) * 4;
        let corners = Corners::of(triangles, positions.len());
        let vbytes = corners.len() as u64 * std::mem::size_of::<Vertex>() as u64;
        check_sizes(
            gpu,
            n,
            counts_bytes,
            vbytes,
            positions.len() as u64 * Corners::BYTES_PER_VERTEX,
        )?;
        let centre = facetvis_oracle::bounds_centre(positions);
        let counted = boundary.counted(positions, triangles);
        let device = &gpu.device;
        let (counts, readback) = gpu.readable_storage("counts", counts_bytes);
        use wgpu::BufferUsages as U;
        let uniform = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("view"),
            size: 48,
            usage: U::UNIFORM | U::COPY_DST,
            mapped_at_creation: false,
        });
        let pipelines = gpu.pipelines();
        let view_group = buffer_group(device, "view", &pipelines.view_layout, &uniform);
        let drawn_group = (counts_bytes <= gpu.limits.max_storage_buffer_binding_size)
            .then(|| buffer_group(device, "counts drawn", &pipelines.drawn_layout, &counts));
        gpu.check()?;
        Ok(Rasterizer {
            gpu,
            pipelines,
            positions,
            triangles,
            all_counted: counted.iter().all(|&k| k),
            counted,
            boundary,
            centre,
            vertices: None,
            corners,
            counts,
            readback,
            uniform,
            count_mode: CountMode::Runs,
            order: None,
            copies_period: None,
            wraps: false,
            compute: None,
            compute_limit: compute::MAX_PIXELS_PER_FACET,
            kernel: None,
            view_group,
            drawn_group,
            targets: None,
            indices: None,
            instances: None,
            tile_side: TILE.min(gpu.limits.max_texture_dimension_2d),
            pixel_fit: PixelFit::Facets,
            count_span: default_count_span(gpu),
        })
    }

    /// As [`Rasterizer::new`] for a surface, with its front-to-back order when it is a whole
    /// grid heightfield. A finite patch of one is then counted by the compute shader where its
    /// facets are small on the image, else as drawn ([`CountMode::Compute`],
    /// [`CountMode::Drawn`]), both faster than the ID image on lavapipe. A periodic one whose
    /// period covers its grid is counted as drawn, its copies front to back too
    /// ([`copies_in_order`]); with a window the ID image stays, where the measurements went
    /// both ways (`docs/design.md`, "The raster method"; `cargo bench --bench raster`).
    pub fn of_surface(gpu: &'g Gpu, s: &'g Surface, boundary: Boundary) -> Result<Rasterizer<'g>> {
        let finite = matches!(boundary, Boundary::None);
        let mut r = Rasterizer::new(gpu, &s.positions, &s.triangles, boundary)?;
        r.order = GridOrder::of(s);
        if r.order.is_some() && finite {
            r.count_mode = CountMode::Compute;
        }
        if let (Some(_), Boundary::Periodic { lx, ly }) = (r.order, boundary) {
            let (lo, hi) = s.bounds();
            if hi[0] - lo[0] <= lx && hi[1] - lo[1] <= ly {
                r.copies_period = Some([lx, ly]);
                r.wraps = wraps(s, [lx, ly]);
                r.count_mode = if r.wraps {
                    CountMode::Compute
                } else {
                    CountMode::Drawn
                };
            }
        }
        Ok(r)
    }

    /// Whether a direction's pixels are counted as drawn (see [`CountMode::Drawn`]): with
    /// periodic copies, only where they too can be drawn front to back.
    fn counts_drawn(&self, view: &View, want_ids: bool) -> bool {
        matches!(self.count_mode, CountMode::Drawn | CountMode::Compute)
            && !want_ids
            && (view.shifts.len() == 1 || self.copies_period.is_some())
            && self.order.is_some()
            && self.pipelines.count_drawn.is_some()
            && self.drawn_group.is_some()
            && self.count_parts() == 1
    }

    /// The tile a direction is drawn in by the compute shader, where it is (see
    /// [`CountMode::Compute`]); `None` where it is not.
    fn computed_tile(&self, view: &View, want_ids: bool) -> Option<Tile> {
        // The image is a buffer here, not a texture: one tile as large as one binding holds.
        let tile = Tile {
            x0: 0,
            y0: 0,
            width: view.grid.width,
            height: view.grid.height,
        };
        let pixels = tile.width as u64 * tile.height as u64;
        // The shader's lines assume square pixels and screen right horizontal (r has no z): a
        // view fitted to long thin facets is drawn otherwise.
        (self.count_mode == CountMode::Compute
            && !want_ids
            && view.grid.is_square()
            && view.r[2] == 0.0
            && (view.shifts.len() == 1 || self.wraps)
            && self.order.is_some()
            && [Kernel::Strips, Kernel::Ranks]
                .into_iter()
                .any(|k| ComputeRaster::fits(self.gpu, &tile, k))
            && compute::suits(pixels, view.counted_front, self.compute_limit))
        .then_some(tile)
    }

    /// One direction by the compute shader: the counts per facet, and the seconds spent
    /// drawing, counting and reading back; `None` when the surface or one of its facets
    /// turned out unfit for the shader (see [`ComputeRaster`]): then the direction must be
    /// drawn otherwise.
    fn count_computed(
        &mut self,
        view: &View,
        tile: &Tile,
        omega: [f64; 3],
    ) -> Result<Option<(Vec<u32>, f64)>> {
        let t0 = Instant::now();
        let grid = self.order.expect("computed with an order");
        let order = grid.along(omega);
        let (gpu, pipelines) = (self.gpu, self.pipelines);
        let (matrix, words) = (view.matrix(tile), grid.words(&order));
        let Some(kernel) = self.compute_kernel(tile, matrix)? else {
            return Ok(None);
        };
        // Periodic copies are drawn in strips only.
        let copies = self.strips_copies(view, omega);
        if view.shifts.len() > 1 && (copies.is_none() || kernel != Kernel::Strips) {
            return Ok(None);
        }
        let Some(Some(raster)) = self.compute.as_mut() else {
            return Ok(None);
        };
        let counts = match kernel {
            Kernel::Strips => {
                let v = StripsView {
                    tile: *tile,
                    matrix,
                    order: words,
                    copies,
                };
                raster.run_strips(gpu, pipelines, &v)?
            }
            Kernel::Ranks => {
                let mut enc = gpu.device.create_command_encoder(&Default::default());
                enc.clear_buffer(&self.counts, 0, None);
                gpu.queue.submit([enc.finish()]);
                let n = self.triangles.len();
                let parts = (&self.counts, n as u64 + 1, self.count_span);
                if raster.run_ranks(gpu, pipelines, (tile, matrix), &words, parts)? {
                    let by_rank = self.read_all_counts()?;
                    use rayon::prelude::*;
                    (by_rank[0] == 0).then(|| {
                        (0..n)
                            .into_par_iter()
                            .with_min_len(4096)
                            .map(|f| by_rank[order.rank(f) + 1])
                            .collect()
                    })
                } else {
                    None
                }
            }
        };
        let Some(mut counts) = counts else {
            return Ok(None);
        };
        let seconds = t0.elapsed().as_secs_f64();
        self.clear_uncounted(&mut counts);
        Ok(Some((counts, seconds)))
    }

    /// The compute-shader rasterizer of this surface, made on its first use; `None` where the
    /// surface cannot be drawn by it (see [`ComputeRaster::new`]).
    fn compute_raster(&mut self) -> Result<Option<&mut ComputeRaster>> {
        if self.compute.is_none() {
            let grid = self.order.expect("computed with an order");
            let raster = ComputeRaster::new(self.gpu, self.positions, self.centre, &grid)?;
            self.compute = Some(raster);
        }
        Ok(self.compute.as_mut().and_then(Option::as_mut))
    }

    /// The compute shader's kernel for a direction drawn in `tile` by `matrix`: the one set
    /// where it can draw the tile, else the one chosen for it ([`ComputeRaster::kernel`]);
    /// `None` where the surface or the tile cannot be drawn by either.
    fn compute_kernel(&mut self, tile: &Tile, matrix: [[f32; 4]; 3]) -> Result<Option<Kernel>> {
        let (gpu, set) = (self.gpu, self.kernel);
        let Some(raster) = self.compute_raster()? else {
            return Ok(None);
        };
        Ok(match set {
            Some(k) => ComputeRaster::fits(gpu, tile, k).then_some(k),
            None => raster.kernel(gpu, tile, matrix),
        })
    }

    /// Where a direction is drawn in strips with every facet counted, so that its counts can
    /// be summed on the GPU ([`Rasterizer::count_totals`]): its tile and matrix, and its order.
    fn strips_of(&mut self, view: &View, omega: [f64; 3]) -> Result<Option<StripsView>> {
        // The image's bits are the surface's pixels only without copies.
        if !self.all_counted || self.pipelines.sum_taken.is_none() || view.shifts.len() > 1 {
            return Ok(None);
        }
        let Some(tile) = self.computed_tile(view, false) else {
            return Ok(None);
        };
        let matrix = view.matrix(&tile);
        if self.compute_kernel(&tile, matrix)? != Some(Kernel::Strips) {
            return Ok(None);
        }
        let grid = self.order.expect("computed with an order");
        let order = grid.words(&grid.along(omega));
        Ok(Some(StripsView {
            tile,
            matrix,
            order,
            copies: None,
        }))
    }

    /// A periodic surface's copies in a view, as the strips draw them ([`StripsCopies`]): its
    /// period on the pixel grid, and the copies front to back ([`copies_in_order`]); `None`
    /// where the view has no copies or the grid does not wrap exactly.
    fn strips_copies(&self, view: &View, omega: [f64; 3]) -> Option<StripsCopies> {
        let period = self
            .copies_period
            .filter(|_| self.wraps && view.shifts.len() > 1)?;
        // The compute shader draws only square-pixel views with screen right horizontal.
        debug_assert!(view.grid.is_square());
        let pixel = view.grid.pixel[0];
        let on_grid = |s: [f64; 2]| {
            let [du, dv] = view.shift_offset(s);
            [
                (256.0 * du / pixel).round() as i32,
                (-256.0 * dv / pixel).round() as i32,
            ]
        };
        let order = copies_in_order(&view.shifts, period, omega)
            .into_iter()
            .map(|(_, ab)| ab)
            .collect();
        Some(StripsCopies {
            period: [on_grid([period[0], 0.0]), on_grid([0.0, period[1]])],
            order,
        })
    }

    /// Facets a window does not count drew their ids (they occlude); they own no pixels.
    fn clear_uncounted(&self, counts: &mut [u32]) {
        if self.all_counted {
            return;
        }
        use rayon::prelude::*;
        counts
            .par_iter_mut()
            .zip(&self.counted)
            .with_min_len(1 << 16)
            .for_each(|(c, &k)| {
                if !k {
                    *c = 0;
                }
            });
    }

    /// Uploads the mesh, once, piece by piece into the mapped vertex buffer (see
    /// [`entry_vertices`], laid out by [`Corners`]).
    fn upload_vertices(&mut self) -> Result<()> {
        if self.vertices.is_some() {
            return Ok(());
        }
        let (gpu, positions, triangles, corners, centre) = (
            self.gpu,
            self.positions,
            self.triangles,
            &self.corners,
            self.centre,
        );
        let device = &gpu.device;
        let vbytes = corners.len() as u64 * std::mem::size_of::<Vertex>() as u64;
        let vertices = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("facet vertices"),
            size: vbytes.max(16),
            usage: wgpu::BufferUsages::VERTEX | gpu.in_place_usage(),
            mapped_at_creation: true,
        });
        {
            let mut mapped = vertices.slice(..).get_mapped_range_mut().map_err(|e| {
                Error::new(
                    &gpu.adapter_name,
                    format!("cannot map the vertex buffer ({e})"),
                )
            })?;
            let stride = std::mem::size_of::<Vertex>();
            for at in (0..corners.len()).step_by(UPLOAD_ENTRIES) {
                let end = (at + UPLOAD_ENTRIES).min(corners.len());
                let v = entry_vertices(positions, triangles, corners, at..end, centre);
                mapped
                    .slice(at * stride..end * stride)
                    .copy_from_slice(bytemuck::cast_slice(&v));
            }
        }
        vertices.unmap();
        self.vertices = Some(vertices);
        Ok(())
    }

    /// The view for a direction (CPU only).
    pub fn view(&self, omega: [f64; 3], resolution: u32) -> Result<View> {
        View::new(
            self.positions,
            self.triangles,
            &self.counted,
            self.centre,
            omega,
            &self.boundary,
            resolution,
            self.pixel_fit,
        )
    }

    fn tile_side(&self) -> u32 {
        self.tile_side
    }

    /// Square pixels and screen right horizontal in every direction, as a picture shows them
    /// (instead of pixels fitted to long thin facets, [`PixelFit::Facets`]).
    pub fn with_square_pixels(mut self) -> Self {
        self.pixel_fit = PixelFit::Square;
        self
    }

    /// Chooses how the pixels are counted (for measuring the choice).
    pub fn set_count_mode(&mut self, mode: CountMode) {
        self.count_mode = mode;
    }

    /// Uses the compute shader up to `pixels_per_facet` image pixels a front-facing facet
    /// (default [`compute::MAX_PIXELS_PER_FACET`]); for tests and for measuring the choice.
    pub fn set_compute_limit(&mut self, pixels_per_facet: f64) {
        self.compute_limit = pixels_per_facet;
    }

    /// Draws with the compute shader's `kernel` where it can (else otherwise), or with the one
    /// chosen per direction (`None`, see [`ComputeRaster::kernel`]); for tests and for
    /// measuring.
    pub fn set_compute_kernel(&mut self, kernel: Option<Kernel>) {
        self.kernel = kernel;
    }

    /// Starts the compute shader in strips at `lines` lines of cells per dispatch (halved whenever an
    /// invocation runs short, see [`ComputeRaster`]) and gives what it had come to; for tests
    /// and for measuring.
    pub fn set_compute_lines(&mut self, lines: u32) -> Option<u32> {
        match self.compute.as_mut() {
            Some(Some(raster)) => Some(std::mem::replace(&mut raster.lines_per_dispatch, lines)),
            _ => None,
        }
    }

    /// Binds the counts in parts of `ids` ids (rounded down to the offset alignment, capped by
    /// one binding): what a mesh larger than one binding gets, here on demand for tests.
    pub fn set_count_span(&mut self, ids: u64) {
        let align = (self.gpu.limits.min_storage_buffer_offset_alignment as u64 / 4).max(1);
        self.count_span = (ids / align * align).clamp(align, default_count_span(self.gpu));
    }

    /// How many parts the counts are bound in (one counting pass over the image each).
    pub fn count_parts(&self) -> u64 {
        (self.triangles.len() as u64 + 1).div_ceil(self.count_span)
    }

    /// Renders in tiles of at most `side` pixels (capped by the adapter's limit).
    pub fn set_tile_side(&mut self, side: u32) {
        self.tile_side = side.clamp(1, self.gpu.limits.max_texture_dimension_2d);
    }

    /// Refuses, before allocating, what the machine cannot hold: the targets of a tile (depth,
    /// and the ID texture unless counting as drawn), the per-direction index and binning
    /// lists, and the ID image when it is read back.
    fn check_memory(
        &self,
        (w, h): (u32, u32),
        resolution: u32,
        ids: bool,
        id_target: bool,
    ) -> Result<()> {
        let px = w as u64 * h as u64;
        let n = self.triangles.len() as u64;
        let targets = px * if id_target { 8 } else { 2 };
        let bytes = targets + if ids { px * 8 } else { 0 } + n * 40;
        crate::memory::ensure_fits("the raster's targets", bytes).map_err(|e| {
            Error::param(
                Param::Resolution,
                format!("{resolution} ({w} × {h} tile)"),
                e.problem(),
            )
        })
    }

    /// The targets of a tile of w × h: the ID texture when `ids`, and a depth texture (the
    /// ID pass's, or counting as drawn's narrower one).
    fn ensure_targets(&mut self, w: u32, h: u32, ids: bool) -> Result<()> {
        let depth_format = if ids {
            DEPTH_FORMAT
        } else {
            DRAWN_DEPTH_FORMAT
        };
        if let Some(t) = &self.targets {
            // The depth format goes with whether there is an ID texture.
            if t.width >= w && t.height >= h && t.ids.is_some() == ids {
                return Ok(());
            }
        }
        self.targets = None;
        let make = |label, format, usage| {
            self.gpu.device.create_texture(&wgpu::TextureDescriptor {
                label: Some(label),
                size: wgpu::Extent3d {
                    width: w,
                    height: h,
                    depth_or_array_layers: 1,
                },
                mip_level_count: 1,
                sample_count: 1,
                dimension: wgpu::TextureDimension::D2,
                format,
                usage,
                view_formats: &[],
            })
        };
        let ids = ids.then(|| {
            make(
                "ids",
                ID_FORMAT,
                wgpu::TextureUsages::RENDER_ATTACHMENT
                    | wgpu::TextureUsages::TEXTURE_BINDING
                    | wgpu::TextureUsages::COPY_SRC,
            )
        });
        let depth = make(
            "depth",
            depth_format,
            wgpu::TextureUsages::RENDER_ATTACHMENT,
        );
        self.gpu.check()?;
        self.targets = Some(Targets {
            width: w,
            height: h,
            ids,
            depth,
        });
        Ok(())
    }

    fn upload(
        slot: &mut Option<(wgpu::Buffer, u64)>,
        gpu: &Gpu,
        data: &[u8],
        usage: wgpu::BufferUsages,
        label: &str,
    ) {
        let need = (data.len() as u64).max(16).next_multiple_of(4);
        if slot.as_ref().is_none_or(|(_, cap)| *cap < need) {
            let buf = gpu.device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size: need,
                usage: usage | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            });
            *slot = Some((buf, need));
        }
        gpu.queue
            .write_buffer(&slot.as_ref().expect("allocated").0, 0, data);
    }

    /// Measures one direction: per-facet pixel counts at resolution R (R² square pixels over the
    /// measured region, tiled past the texture limit).
    pub fn count(&mut self, omega: [f64; 3], resolution: u32) -> Result<RasterCounts> {
        self.render_and_count(omega, resolution, false)
            .map(|(c, _)| c)
    }

    /// As [`Rasterizer::count`], and also reads back the whole ID image (rendered as one tile, so
    /// up to the adapter's texture limit): for G2 and for checking the counts against a CPU recount.
    pub fn count_with_ids(
        &mut self,
        omega: [f64; 3],
        resolution: u32,
    ) -> Result<(RasterCounts, Vec<u32>)> {
        let (c, ids) = self.render_and_count(omega, resolution, true)?;
        let mut ids = ids.expect("requested");
        for id in ids.iter_mut().filter(|id| **id != 0) {
            if !self.counted[*id as usize - 1] {
                *id = 0;
            }
        }
        Ok((c, ids))
    }

    /// Several directions at resolution R, per direction its visible pixels (not its
    /// per-facet counts): what a sweep needs. The directions drawn in strips by the compute
    /// shader, with every facet counted, go to the GPU in one submission, their counts
    /// summed there ([`ComputeRaster::totals_in_strips`]); the others, and any the strips
    /// could not draw, one by one as [`Rasterizer::count`] draws them. The totals are
    /// `count`'s, direction by direction; each direction's seconds are an equal share of the
    /// whole call's.
    pub fn count_totals(
        &mut self,
        omegas: &[[f64; 3]],
        resolution: u32,
    ) -> Result<Vec<RasterTotal>> {
        let t0 = Instant::now();
        let mut totals = Vec::with_capacity(omegas.len());
        let mut batch = vec![];
        for &omega in omegas {
            // Only what G1 needs is kept of each view: a view holds a flag a facet.
            let view = self.view(omega, resolution)?;
            if let Some(strips) = self.strips_of(&view, omega)? {
                batch.push((totals.len(), strips));
                totals.push(RasterTotal::of(&view, 0, CountMode::Compute, 0.0));
            } else {
                let (c, _) = self.count_view(view, omega, resolution, false)?;
                totals.push(c.total(0.0));
            }
        }
        if !batch.is_empty() {
            let (at, views): (Vec<usize>, Vec<StripsView>) = batch.into_iter().unzip();
            let (gpu, pipelines) = (self.gpu, self.pipelines);
            // Strips were chosen for these, so the compute rasterizer exists.
            let pixels = match self.compute_raster()? {
                Some(raster) => raster.totals_in_strips(gpu, pipelines, &views)?,
                None => vec![None; views.len()],
            };
            for (i, p) in at.into_iter().zip(pixels) {
                match p {
                    Some(p) => totals[i].pixels = p,
                    None => {
                        let view = self.view(omegas[i], resolution)?;
                        let (c, _) = self.draw_and_count(view, omegas[i], resolution, false)?;
                        totals[i] = c.total(0.0);
                    }
                }
            }
        }
        let share = t0.elapsed().as_secs_f64() / omegas.len().max(1) as f64;
        for t in &mut totals {
            t.seconds = share;
        }
        Ok(totals)
    }

    /// One direction: its view, then the compute shader where it draws it, else
    /// [`Rasterizer::draw_and_count`].
    fn render_and_count(
        &mut self,
        omega: [f64; 3],
        resolution: u32,
        want_ids: bool,
    ) -> Result<(RasterCounts, Option<Vec<u32>>)> {
        let view = self.view(omega, resolution)?;
        self.count_view(view, omega, resolution, want_ids)
    }

    /// As [`Rasterizer::render_and_count`], from the direction's view.
    fn count_view(
        &mut self,
        view: View,
        omega: [f64; 3],
        resolution: u32,
        want_ids: bool,
    ) -> Result<(RasterCounts, Option<Vec<u32>>)> {
        if let Some(tile) = self.computed_tile(&view, want_ids) {
            if let Some((counts, render_seconds)) = self.count_computed(&view, &tile, omega)? {
                let c = RasterCounts {
                    counts,
                    view,
                    tiles: 1,
                    mode: CountMode::Compute,
                    render_seconds,
                    // Counting and reading back are within `render_seconds` here.
                    count_seconds: 0.0,
                    readback_seconds: 0.0,
                };
                return Ok((c, None));
            }
        }
        self.draw_and_count(view, omega, resolution, want_ids)
    }

    /// One direction by the fixed-function pipeline: bin, then per tile render and count
    /// (or count as drawn), then read the counts back.
    fn draw_and_count(
        &mut self,
        view: View,
        omega: [f64; 3],
        resolution: u32,
        want_ids: bool,
    ) -> Result<(RasterCounts, Option<Vec<u32>>)> {
        let drawn = self.counts_drawn(&view, want_ids);
        let tiles = self.tiles_of(&view, resolution, want_ids, !drawn)?;
        self.upload_vertices()?;
        let t_bin = Instant::now();
        let rects: Vec<[f64; 4]> = tiles.iter().map(|t| view.tile_rect(t)).collect();
        let order = drawn.then(|| self.order.expect("drawn").along(omega));
        let mut bins = self.bin_and_upload(&view, &rects, order.as_ref())?;
        // Each tile's draws in order. The ID pass draws the surface first, as the oracle
        // breaks depth ties; counting as drawn draws the copies front to back, the surface
        // among them.
        let mut rank: Vec<usize> = (0..view.shifts.len())
            .map(|s| usize::from(s != 0))
            .collect();
        if let (true, Some(period), true) = (drawn, self.copies_period, view.shifts.len() > 1) {
            for (k, (c, _)) in copies_in_order(&view.shifts, period, omega)
                .into_iter()
                .enumerate()
            {
                rank[c] = k;
            }
        }
        for draws in &mut bins.draws {
            draws.sort_by_key(|(s, _)| rank[*s as usize]);
        }
        let mut render_seconds = t_bin.elapsed().as_secs_f64();
        let mut count_seconds = 0.0;
        let mut enc = self.gpu.device.create_command_encoder(&Default::default());
        enc.clear_buffer(&self.counts, 0, None);
        self.gpu.queue.submit([enc.finish()]);
        let count_groups = if drawn { vec![] } else { self.count_groups() };
        let mut ids_out = None;
        for (ti, tile) in tiles.iter().enumerate() {
            let t0 = Instant::now();
            self.render_tile(&view, tile, &bins.draws[ti], drawn)?;
            render_seconds += t0.elapsed().as_secs_f64();
            if drawn {
                continue;
            }
            let t1 = Instant::now();
            self.count_tile(tile, &count_groups)?;
            count_seconds += t1.elapsed().as_secs_f64();
            if want_ids {
                ids_out = Some(self.read_ids(tile)?);
            }
        }
        let t2 = Instant::now();
        let mut counts = self.read_counts()?;
        self.clear_uncounted(&mut counts);
        let readback_seconds = t2.elapsed().as_secs_f64();
        let mode = match (drawn, self.count_mode) {
            (true, _) => CountMode::Drawn,
            (false, CountMode::Pixels) => CountMode::Pixels,
            (false, _) => CountMode::Runs,
        };
        let c = RasterCounts {
            counts,
            view,
            tiles: tiles.len(),
            mode,
            render_seconds,
            count_seconds,
            readback_seconds,
        };
        Ok((c, ids_out))
    }

    /// The tiles of a view (one when the ID image is read back), with targets to hold them.
    fn tiles_of(
        &mut self,
        view: &View,
        resolution: u32,
        want_ids: bool,
        id_target: bool,
    ) -> Result<Vec<Tile>> {
        // Reading the ID image back needs it whole: one tile up to the adapter's limit.
        let side = if want_ids {
            self.gpu.limits.max_texture_dimension_2d
        } else {
            self.tile_side()
        };
        let tiles = view.tiles(side);
        if want_ids && tiles.len() != 1 {
            return Err(Error::param(
                Param::Resolution,
                resolution,
                "reading back the ID image needs a single tile",
            ));
        }
        let tw = tiles.iter().map(|t| t.width).max().unwrap_or(1);
        let th = tiles.iter().map(|t| t.height).max().unwrap_or(1);
        self.check_memory((tw, th), resolution, want_ids, id_target)?;
        self.ensure_targets(tw, th, id_target)?;
        Ok(tiles)
    }

    /// Bins the facets into an index buffer written through its mapping, piece by piece as
    /// [`bin_facets`] makes them, so the list is never held whole on the host; uploads the
    /// copies (the mesh itself stays resident).
    fn bin_and_upload(
        &mut self,
        view: &View,
        rects: &[[f64; 4]],
        order: Option<&DirectionOrder>,
    ) -> Result<Bins> {
        self.indices = None;
        let mut sink = MappedIndices {
            gpu: self.gpu,
            buffer: None,
            mapped: None,
            error: None,
        };
        let bins = bin_facets(
            view,
            self.positions,
            self.triangles,
            &self.corners,
            rects,
            order,
            &mut sink,
        );
        if let Some(e) = sink.error {
            return Err(e);
        }
        drop(sink.mapped);
        let buf = sink.buffer.expect("reserved");
        buf.unmap();
        self.indices = Some(buf);
        let instances: Vec<Instance> = view
            .shifts
            .iter()
            .enumerate()
            .map(|(i, s)| Instance {
                shift: [s[0] as f32, s[1] as f32],
                original: (i == 0) as u32,
                _pad: 0,
            })
            .collect();
        Self::upload(
            &mut self.instances,
            self.gpu,
            bytemuck::cast_slice(&instances),
            wgpu::BufferUsages::VERTEX,
            "copies",
        );
        Ok(bins)
    }

    /// One bind group per part of the counts: the ID texture, its slice of the counts buffer,
    /// and its id range.
    fn count_groups(&self) -> Vec<wgpu::BindGroup> {
        use wgpu::util::DeviceExt;
        let device = &self.gpu.device;
        let ids_view = self.id_texture().create_view(&Default::default());
        let total = self.triangles.len() as u64 + 1;
        (0..self.count_parts())
            .map(|k| {
                let base = k * self.count_span;
                let len = self.count_span.min(total - base);
                let part = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                    label: Some("count part"),
                    contents: bytemuck::cast_slice(&[base as u32, len as u32, 0, 0]),
                    usage: wgpu::BufferUsages::UNIFORM,
                });
                device.create_bind_group(&wgpu::BindGroupDescriptor {
                    label: Some("count"),
                    layout: &self.pipelines.count_layout,
                    entries: &[
                        wgpu::BindGroupEntry {
                            binding: 0,
                            resource: wgpu::BindingResource::TextureView(&ids_view),
                        },
                        wgpu::BindGroupEntry {
                            binding: 1,
                            resource: wgpu::BindingResource::Buffer(wgpu::BufferBinding {
                                buffer: &self.counts,
                                offset: base * 4,
                                size: std::num::NonZeroU64::new(len * 4),
                            }),
                        },
                        wgpu::BindGroupEntry {
                            binding: 2,
                            resource: part.as_entire_binding(),
                        },
                    ],
                })
            })
            .collect()
    }

    fn targets(&self) -> &Targets {
        self.targets.as_ref().expect("allocated by tiles_of")
    }

    fn id_texture(&self) -> &wgpu::Texture {
        self.targets()
            .ids
            .as_ref()
            .expect("made when the ids are drawn")
    }

    /// The ID pass of one tile: every draw of the tile in the order given, nearest fragment
    /// wins. Counting as drawn (`drawn`): depth only, the draws front to back, each fragment
    /// that passes adding to its facet's count (the copies' to none: they only occlude).
    fn render_tile(
        &self,
        view: &View,
        tile: &Tile,
        draws: &[(u32, std::ops::Range<u32>)],
        drawn: bool,
    ) -> Result<()> {
        let m = view.matrix(tile);
        self.gpu
            .queue
            .write_buffer(&self.uniform, 0, bytemuck::cast_slice(&m));
        let targets = self.targets();
        let ids_view = (!drawn).then(|| self.id_texture().create_view(&Default::default()));
        let depth_view = targets.depth.create_view(&Default::default());
        let color = ids_view
            .as_ref()
            .map(|view| wgpu::RenderPassColorAttachment {
                view,
                depth_slice: None,
                resolve_target: None,
                ops: wgpu::Operations {
                    load: wgpu::LoadOp::Clear(wgpu::Color::TRANSPARENT),
                    store: wgpu::StoreOp::Store,
                },
            });
        let mut enc = self.gpu.device.create_command_encoder(&Default::default());
        {
            let mut pass = enc.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("ids"),
                color_attachments: if drawn {
                    &[]
                } else {
                    std::slice::from_ref(&color)
                },
                depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                    view: &depth_view,
                    depth_ops: Some(wgpu::Operations {
                        load: wgpu::LoadOp::Clear(1.0),
                        store: wgpu::StoreOp::Discard,
                    }),
                    stencil_ops: None,
                }),
                timestamp_writes: None,
                occlusion_query_set: None,
                multiview_mask: None,
            });
            pass.set_viewport(0.0, 0.0, tile.width as f32, tile.height as f32, 0.0, 1.0);
            pass.set_scissor_rect(0, 0, tile.width, tile.height);
            if drawn {
                pass.set_pipeline(self.pipelines.count_drawn.as_ref().expect("drawn"));
                let counts = self.drawn_group.as_ref().expect("counts in one binding");
                pass.set_bind_group(1, counts, &[]);
            } else {
                pass.set_pipeline(&self.pipelines.ids);
            }
            pass.set_bind_group(0, &self.view_group, &[]);
            pass.set_vertex_buffer(0, self.vertices.as_ref().expect("uploaded").slice(..));
            pass.set_vertex_buffer(1, self.instances.as_ref().expect("uploaded").0.slice(..));
            pass.set_index_buffer(
                self.indices.as_ref().expect("uploaded").slice(..),
                wgpu::IndexFormat::Uint32,
            );
            for (s, range) in draws {
                pass.draw_indexed(range.clone(), 0, *s..*s + 1);
            }
        }
        self.gpu.queue.submit([enc.finish()]);
        self.gpu.wait()
    }

    /// The counting pass of one tile: once per part of the counts.
    fn count_tile(&self, tile: &Tile, groups: &[wgpu::BindGroup]) -> Result<()> {
        let mut enc = self.gpu.device.create_command_encoder(&Default::default());
        {
            let mut pass = enc.begin_compute_pass(&Default::default());
            for group in groups {
                pass.set_bind_group(0, group, &[]);
                match self.count_mode {
                    // Compute and Drawn fall back to runs where they cannot be used.
                    CountMode::Compute | CountMode::Drawn | CountMode::Runs => {
                        pass.set_pipeline(&self.pipelines.count_runs);
                        let chunks = tile.width.div_ceil(64);
                        pass.dispatch_workgroups(chunks.div_ceil(64), tile.height, 1);
                    }
                    CountMode::Pixels => {
                        pass.set_pipeline(&self.pipelines.count_pixels);
                        pass.dispatch_workgroups(tile.width.div_ceil(64), tile.height, 1);
                    }
                }
            }
        }
        self.gpu.queue.submit([enc.finish()]);
        self.gpu.wait()
    }

    /// The per-facet counts (id 0, "nothing", dropped).
    fn read_counts(&self) -> Result<Vec<u32>> {
        let mut all = self.read_all_counts()?;
        all.remove(0);
        Ok(all)
    }

    /// The whole counts buffer, entry 0 included.
    fn read_all_counts(&self) -> Result<Vec<u32>> {
        let from = match &self.readback {
            Some(copy) => {
                let mut enc = self.gpu.device.create_command_encoder(&Default::default());
                enc.copy_buffer_to_buffer(&self.counts, 0, copy, 0, None);
                self.gpu.queue.submit([enc.finish()]);
                copy
            }
            None => &self.counts,
        };
        self.gpu
            .read_mapped(from, |raw| bytemuck::cast_slice::<u8, u32>(raw).to_vec())
    }

    /// Copies the ID texture (rows padded to 256 bytes) and strips the padding.
    fn read_ids(&self, tile: &Tile) -> Result<Vec<u32>> {
        let targets = self.targets.as_ref().expect("allocated");
        let row = (tile.width * 4).next_multiple_of(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT);
        let buf = self.gpu.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("ids readback"),
            size: row as u64 * tile.height as u64,
            usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let mut enc = self.gpu.device.create_command_encoder(&Default::default());
        enc.copy_texture_to_buffer(
            wgpu::TexelCopyTextureInfo {
                texture: targets.ids.as_ref().expect("drawn with ids"),
                mip_level: 0,
                origin: wgpu::Origin3d::ZERO,
                aspect: wgpu::TextureAspect::All,
            },
            wgpu::TexelCopyBufferInfo {
                buffer: &buf,
                layout: wgpu::TexelCopyBufferLayout {
                    offset: 0,
                    bytes_per_row: Some(row),
                    rows_per_image: Some(tile.height),
                },
            },
            wgpu::Extent3d {
                width: tile.width,
                height: tile.height,
                depth_or_array_layers: 1,
            },
        );
        self.gpu.queue.submit([enc.finish()]);
        self.gpu.read_mapped(&buf, |raw| {
            let mut out = Vec::with_capacity((tile.width * tile.height) as usize);
            for y in 0..tile.height as usize {
                let line = &raw[y * row as usize..y * row as usize + tile.width as usize * 4];
                out.extend_from_slice(bytemuck::cast_slice::<u8, u32>(line));
            }
            out
        })
    }
}

/// The direction's index buffer, created at the length the binning reports and written
/// through its mapping.
struct MappedIndices<'a> {
    gpu: &'a Gpu,
    buffer: Option<wgpu::Buffer>,
    mapped: Option<wgpu::BufferViewMut>,
    error: Option<Error>,
}

impl crate::raster::binning::IndexSink for MappedIndices<'_> {
    fn reserve(&mut self, len: usize) {
        let buf = self.gpu.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("indices"),
            size: (4 * len as u64).max(16),
            usage: wgpu::BufferUsages::INDEX | self.gpu.in_place_usage(),
            mapped_at_creation: true,
        });
        match buf.slice(..).get_mapped_range_mut() {
            Ok(m) => self.mapped = Some(m),
            Err(e) => {
                self.error = Some(Error::new(
                    &self.gpu.adapter_name,
                    format!("cannot map the index buffer ({e})"),
                ))
            }
        }
        self.buffer = Some(buf);
    }

    fn write(&mut self, at: usize, piece: &[u32]) {
        if let Some(m) = self.mapped.as_mut() {
            m.slice(4 * at..4 * (at + piece.len()))
                .copy_from_slice(bytemuck::cast_slice(piece));
        }
    }
}

/// Refuses, before uploading, a mesh the adapter's buffers or the machine cannot hold. The
/// counts are one buffer bound in parts (see `count_span`), so one storage binding is no
/// ceiling on the facet count. The memory counted: vertex buffer, counts and their host copy,
/// index list, corner table.
fn check_sizes(
    gpu: &Gpu,
    n: usize,
    counts_bytes: u64,
    vbytes: u64,
    corner_bytes: u64,
) -> Result<()> {
    let max = gpu.limits.max_buffer_size;
    for (what, bytes) in [("counts", counts_bytes), ("vertex", vbytes)] {
        if bytes > max {
            return Err(Error::new(
                &gpu.adapter_name,
                format!(
                    "{n} facets need a {bytes}-byte {what} buffer, above the adapter's largest buffer ({max} bytes)"
                ),
            ));
        }
    }
    crate::memory::ensure_fits(
        &format!("raster method ({n} facets)"),
        vbytes + counts_bytes * 2 + n as u64 * 8 + corner_bytes,
    )
}
