//! Rasterizing and counting a grid heightfield's small facets in a compute shader, two ways
//! ([`Kernel`]): by rank ([`ranks`]: every invocation one cell, the nearest facet per pixel
//! by an atomic on its rank, then a counting pass), or in strips ([`strips`]: every
//! invocation one strip of the image, drawing front to back and counting as it draws). Both
//! walk the front-to-back order of [`crate::raster::order`] and give the same counts: those
//! of the first facet in that order to take each pixel. No vertex or index buffer, and no CPU
//! work per facet and direction but reading the counts back.
//!
//! On lavapipe the fixed-function pipeline pays per triangle and an atomic per visible pixel,
//! and the strips one bit a pixel: they win at every facet size whose cells fit i32 edge
//! functions ([`subpixel_bits`]; `docs/design.md`, "Strips at every size").

pub mod mirror;
mod ranks;
mod strips;

pub use ranks::ranks_flags;
pub use strips::{StripsCopies, StripsCounts, StripsView};

use wgpu::util::DeviceExt;

use crate::error::Result;
use crate::raster::device::Gpu;
use crate::raster::order::GridOrder;
use crate::raster::pipelines::Pipelines;
use crate::raster::view::{Tile, View};

/// The most subpixels a side of a cell's box spans on the image for the kernels to draw it
/// (`too_large` in `shaders/grid_cells.wgsl`: past it the edge functions could overflow i32).
pub const MAX_CELL_SUBPIXELS: f64 = 16384.0;

/// The subpixel bits to which the kernels snap a view's corners, which also decide whether
/// they draw it at all: at every facet size they can draw the strips beat counting as drawn,
/// 4–6× on Gaussians of 8 k–2 M facets from 2 to 540 pixels a facet and on `x3p-2.x3p` from
/// 5 to 80 (`docs/design.md`, "Strips at every size"; a limit of 16 pixels a facet, measured
/// for the kernel by rank before the strips, is gone). The bits are 8 (1/256 pixel, as a
/// rasterizer's snapping) where its largest facet allows, fewer, down to 3 (1/8 pixel), where a
/// cell could otherwise exceed [`MAX_CELL_SUBPIXELS`] (a cell's box is at most twice its
/// largest facet's side); `None` where even 1/8 pixel cannot hold it (facets over 1024 pixels
/// a side), which is then drawn otherwise without trying. A view with periodic copies keeps 8
/// (their shifts are on the 1/256-pixel grid) while its facets are under 64 pixels.
///
/// Why coarser rather than elsewhere: a scan's few spikes (5 facets of 407 k in
/// `sample-land.x3p` at θ = 70°, 1024²; hundreds of pixels long at 4096²) otherwise sent
/// whole directions to counting as drawn, 3–6× slower (`docs/design.md`, "Strips at every
/// size"). A corner moves by at most 1/16 pixel at 1/8, well inside the pixel by which
/// sampling already errs, and the proven bound widens by it
/// (`tests/compute_raster.rs`).
pub fn subpixel_bits(view: &View) -> Option<u32> {
    let largest = view.largest_facet / view.grid.pixel[0].min(view.grid.pixel[1]);
    if view.shifts.len() > 1 {
        // A cell that is larger after all is found by the kernel, which hands it on.
        return (largest * 256.0 < MAX_CELL_SUBPIXELS).then_some(8);
    }
    (3..=8)
        .rev()
        .find(|&k| 2.0 * largest * f64::from(1u32 << k) < MAX_CELL_SUBPIXELS)
}

/// Where the kernels sample pixel (x, y), in 2^-`bits` pixel from its top-left corner (x
/// right, y down): along x the fraction of y·40503/65536 (0.618034), one offset a row; along y
/// the fraction of (x / 32)·49472/65536 (0.754878), one offset a strip of 32 columns (the
/// strips kernel's invocation). Each offset lies in [0, 2^bits), so each sample lies in its
/// pixel and the proven bound (a pixel is misassigned only where a boundary meets it) holds as
/// at pixel centres. At centres, a grid's edges that project along a column (every edge along
/// x seen from φ = 0° or 180°) or along a row (its flatter edges along y, a patch's outline)
/// were met by every sample at one offset, so their errors did not average out along them
/// (`docs/design.md`, "Samples off the pixel centres"). The shaders' `row_offset` and
/// `strip_offset` (`shaders/grid_cells.wgsl`).
pub fn sample_offset(x: i64, y: i64, bits: u32) -> [i64; 2] {
    let frac = |k: i64, a: u32| ((k as u32).wrapping_mul(a) & 0xffff) as i64 >> (16 - bits);
    [frac(y, 40503), frac(x >> 5, 49472)]
}

/// How the strips' counts hold the facets' pixels.
///
/// 0.4.0 through 0.5.1 always packed two facets a word, 16 bits each, unguarded: a facet of
/// more than 65535 pixels (cells of about 362 pixels a side and more, drawn since the snapping
/// went down to 1/8 pixel) carried into its neighbour's count, and a single direction of a
/// coarse grid came out up to 90 % low with nothing said (`docs/design.md`, "Coarse cells: the
/// counts that wrapped"). Now every direction is first counted packed (half the atomics and
/// the readback of a word each), and the shader finds exactly the add that would pass 65535.
/// Such a direction is drawn again with a word a facet where those fit one storage binding (no
/// image holds 2^32 pixels, so none wraps), else counted by the next strategy.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CountLayout {
    /// `counts[1 + facet]`.
    Wide,
    /// Facets 2k and 2k + 1 in the low and high half of `counts[1 + k]`.
    Packed,
}

impl CountLayout {
    /// Wide where a word a facet (with the flags and the copies' words) fits `binding` bytes.
    pub fn for_facets(facets: u64, binding: u64) -> CountLayout {
        if CountLayout::Wide.bytes(facets) <= binding {
            CountLayout::Wide
        } else {
            CountLayout::Packed
        }
    }

    /// The counts' bytes: the flags, the facets' words, then [`TAIL_WORDS`].
    pub fn bytes(self, facets: u64) -> u64 {
        let words = match self {
            CountLayout::Wide => facets,
            CountLayout::Packed => facets.div_ceil(2),
        };
        4 * (1 + words + TAIL_WORDS)
    }
}

/// The counts' last words: the pixels the periodic copies took, then the image's flags and
/// covered pixels as `sum_taken` counts them, copied there so that one readback holds the
/// counts and their check.
pub const TAIL_WORDS: u64 = 3;

/// Which compute shader draws a direction.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kernel {
    /// One invocation per cell, by rank, then a counting pass ([`ranks`]).
    Ranks,
    /// One invocation per strip of the image, counting as it draws ([`strips`]).
    Strips,
}

/// The cells' width on the image, in pixels along a line (rows or columns, whichever is the
/// wider), from which strips are used: each strip pays per cell it meets and the kernel by
/// rank per pixel, and on lavapipe the two tie at cells of about a quarter pixel
/// (`KERNELS_ONLY=1 cargo bench --bench raster`; the figures in `docs/design.md`, "Corners
/// snapped once").
pub const STRIPS_FROM_CELL_PIXELS: f64 = 0.4;

impl Kernel {
    /// The kernel for cells `cell_pixels` wide on the image (see [`STRIPS_FROM_CELL_PIXELS`]).
    pub fn for_cells(cell_pixels: f64) -> Kernel {
        if cell_pixels >= STRIPS_FROM_CELL_PIXELS {
            Kernel::Strips
        } else {
            Kernel::Ranks
        }
    }
}

/// A grid heightfield on the GPU for the compute shaders, with the counts of the strips and
/// the image of the last direction (keys by rank, bits in strips). Positions are relative to
/// the mesh centre in f32, the same values as the vertex buffer's, but held as a grid's: a
/// height per vertex, an x per column and a y per row (and, with cell centres, an x and a y
/// per column and row of cells), 4 bytes a vertex where xyz took 12. In each direction they
/// are snapped once to the pixel grid, 8 bytes a vertex in a texture ([`Snapped`]), from which
/// both kernels fetch their corners.
///
/// Heights and axes are textures too, not storage buffers: on llvmpipe a storage-buffer load
/// is a loop over the SIMD lanes and a texel fetch one gather, and the snapping's three loads
/// a vertex were most of its time (`docs/design.md`, "Textures, and fewer steps in the strips").
pub struct ComputeRaster {
    /// Per vertex its height (layer 0, `nx × ny`), and per cell its centre's (layer 1, where
    /// cells have one, in its first `cx × cy` texels).
    heights: wgpu::TextureView,
    /// Rows: the columns' x, the rows' y, and where cells have centres, the cells' columns'
    /// x and rows' y.
    axes: wgpu::TextureView,
    /// The first grid column's x and row's y, and the grid's spacing (relative to the centre).
    origin: [f64; 2],
    spacing: [f64; 2],
    /// In strips: `counts[0]`, flags (bit 0: a cell too large to draw, bit 16: an invocation
    /// ran short, bit 17: a 16-bit count overflowed); then the facets' pixels ([`CountLayout`]);
    /// last, [`TAIL_WORDS`].
    counts: wgpu::Buffer,
    readback: Option<wgpu::Buffer>,
    facets: usize,
    /// The widest layout the counts buffer holds: a direction that overflows packed counts is
    /// drawn again in it where it is `Wide`.
    layout: CountLayout,
    /// A single direction's flags and covered pixels, summed from its image's bits (the check
    /// of its counts, [`StripsCounts`]) before they are copied to the counts' tail.
    covered: wgpu::Buffer,
    /// Where set, the loop turns after which an invocation stops and flags itself short, as
    /// llvmpipe's limit makes it (tests force it small; 0: none but the driver's).
    pub(crate) loop_limit: u32,
    /// The lowest and highest height relative to the centre, as the heights' texture holds
    /// them (for the lines of a periodic copy that can reach the image, in strips).
    height_range: [f64; 2],
    /// Lines of cells per dispatch: halved whenever an invocation runs short.
    pub(crate) lines_per_dispatch: u32,
    /// In strips: the image, kept while large enough.
    taken: Option<strips::Image>,
    /// The grid's vertices and cell centres snapped to the pixel grid, per direction, for both
    /// kernels.
    snapped: Snapped,
    /// By rank: the keys, a rank a pixel.
    keys: Option<(wgpu::Buffer, u64)>,
}

impl ComputeRaster {
    /// Two facets' counts a word from now on (the buffer, sized for either, stays).
    pub(crate) fn pack_counts(&mut self) {
        self.layout = CountLayout::Packed;
    }
}

/// The f32 coordinate k of vertex v relative to the centre, as the vertex buffer holds it.
fn relative(positions: &[[f64; 3]], centre: [f64; 3], v: usize, k: usize) -> f32 {
    (positions[v][k] - centre[k]) as f32
}

/// The lowest and highest f32 height relative to `centre`.
fn height_range(positions: &[[f64; 3]], centre: [f64; 3]) -> [f64; 2] {
    use rayon::prelude::*;
    positions
        .par_iter()
        .with_min_len(1 << 14)
        .map(|p| f64::from((p[2] - centre[2]) as f32))
        .fold(
            || [f64::INFINITY, f64::NEG_INFINITY],
            |[lo, hi], z| [lo.min(z), hi.max(z)],
        )
        .reduce(
            || [f64::INFINITY, f64::NEG_INFINITY],
            |a, b| [a[0].min(b[0]), a[1].max(b[1])],
        )
}

/// The x of each of `n` columns and the y of each row of a `n × m` block of vertices from
/// `first` on (row by row), when every vertex of the block has its column's x and its row's
/// y (as f32); `None` otherwise.
fn axes_of(
    positions: &[[f64; 3]],
    centre: [f64; 3],
    first: usize,
    [n, m]: [usize; 2],
) -> Option<(Vec<f32>, Vec<f32>)> {
    use rayon::prelude::*;
    let at = |v, k| relative(positions, centre, v, k);
    let xs: Vec<f32> = (0..n).map(|i| at(first + i, 0)).collect();
    let ys: Vec<f32> = (0..m).map(|j| at(first + j * n, 1)).collect();
    let on_axes = (0..n * m).into_par_iter().with_min_len(4096).all(|v| {
        at(first + v, 0).to_bits() == xs[v % n].to_bits()
            && at(first + v, 1).to_bits() == ys[v / n].to_bits()
    });
    on_axes.then_some((xs, ys))
}

impl ComputeRaster {
    /// Whether `kernel` can draw `tile`: its image fits one binding (and, in strips, the device
    /// takes immediates).
    pub fn fits(gpu: &Gpu, tile: &Tile, kernel: Kernel) -> bool {
        match kernel {
            Kernel::Ranks => Self::ranks_fit(gpu, tile),
            Kernel::Strips => {
                gpu.pipelines().raster_strips.is_some() && Self::strips_fit(gpu, tile)
            }
        }
    }

    /// The kernel for a direction drawn in `tile` by `matrix`: by the cells' width on the
    /// image ([`Kernel::for_cells`]) where both can draw it, else the one that can; `None`
    /// where neither can.
    pub fn kernel(&self, gpu: &Gpu, tile: &Tile, matrix: [[f32; 4]; 3]) -> Option<Kernel> {
        let strips = Self::fits(gpu, tile, Kernel::Strips);
        let ranks = Self::fits(gpu, tile, Kernel::Ranks);
        let wide = self
            .lines(tile, matrix)
            .map(|l| f64::from(l[1].abs().max(l[2].abs())));
        match (strips, ranks, wide) {
            (true, true, Some(w)) => Some(Kernel::for_cells(w)),
            (true, _, Some(_)) => Some(Kernel::Strips),
            (_, true, _) => Some(Kernel::Ranks),
            _ => None,
        }
    }

    /// Uploads the positions of a grid heightfield laid out as `grid`, once per surface,
    /// refusing first what the machine cannot hold. `None` where its vertices do not lie on
    /// its grid's axes, it has more vertices a side than a texture holds, or its counts exceed
    /// one storage binding: then the surface is never drawn by the compute shader.
    pub fn new(
        gpu: &Gpu,
        positions: &[[f64; 3]],
        centre: [f64; 3],
        grid: &GridOrder,
    ) -> Result<Option<ComputeRaster>> {
        use rayon::prelude::*;
        let [cx, cy] = grid.cells();
        let slots = if grid.centres() { 4 } else { 2 };
        let facets = cx * cy * slots;
        let binding = gpu.limits.max_storage_buffer_binding_size;
        let layout = CountLayout::for_facets(facets as u64, binding);
        let count_bytes = layout.bytes(facets as u64);
        let bytes = positions.len() as u64 * 4;
        let size = Snapped::size(grid);
        if size[0].max(size[1]) > gpu.limits.max_texture_dimension_2d || count_bytes > binding {
            return Ok(None);
        }
        let snapped_bytes = Snapped::bytes(grid);
        crate::memory::ensure_fits(
            "the compute raster's heights, counts and snapped corners",
            bytes + 2 * count_bytes + snapped_bytes,
        )?;
        let Some((mut axes, ys)) = axes_of(positions, centre, 0, [cx + 1, cy + 1]) else {
            return Ok(None);
        };
        axes.extend(ys);
        if grid.centres() {
            let Some((xc, yc)) = axes_of(positions, centre, (cx + 1) * (cy + 1), [cx, cy]) else {
                return Ok(None);
            };
            axes.extend(xc.into_iter().chain(yc));
        }
        let nx = cx + 1;
        let origin = [axes[0] as f64, axes[nx] as f64];
        let spacing = [
            (axes[cx] as f64 - origin[0]) / cx as f64,
            (axes[nx + cy] as f64 - origin[1]) / cy as f64,
        ];
        let (counts, readback) = gpu.readable_storage("compute raster counts", count_bytes);
        let layers = Snapped::layers(grid);
        let (ny, w) = (cy + 1, nx.max(cy + 1));
        // The heights in pieces of about 1 MB, each flushed before the next is made: the host
        // never holds them all, nor a staging copy of them all.
        let mut layouts = vec![(0, nx, ny, 0)];
        if grid.centres() {
            layouts.push((1, cx, cy, nx * ny));
        }
        let pieces = layouts.into_iter().flat_map(|(layer, w, h, first)| {
            let rows = (UPLOAD_TEXELS / w).max(1);
            (0..h).step_by(rows).map(move |y0| {
                let h = rows.min(h - y0);
                let at = first + y0 * w;
                let values = (at..at + w * h)
                    .into_par_iter()
                    .with_min_len(4096)
                    .map(|v| relative(positions, centre, v, 2))
                    .collect();
                (layer, y0, [w, h], values)
            })
        });
        let heights = float_texture(gpu, "grid heights", (size, layers), pieces)?;
        let mut rows = vec![];
        let mut at = 0;
        for (k, n) in [nx, ny, cx, cy]
            .into_iter()
            .enumerate()
            .take(2 * layers as usize)
        {
            rows.push((k as u32, 0, [n, 1], axes[at..at + n].to_vec()));
            at += n;
        }
        let axes = float_texture(gpu, "grid axes", ([w as u32, 1], rows.len() as u32), rows)?;
        Ok(Some(ComputeRaster {
            heights,
            axes,
            origin,
            spacing,
            counts,
            readback,
            facets,
            layout,
            covered: gpu.readable_storage("covered pixels", 8).0,
            loop_limit: 0,
            height_range: height_range(positions, centre),
            lines_per_dispatch: 64,
            taken: None,
            snapped: Snapped::new(gpu, grid),
            keys: None,
        }))
    }
}

/// The snapped corners of a grid ([`crate::raster::pipelines::SNAPPED_FORMAT`]), written in
/// each direction before either kernel runs: a texel per vertex in layer 0, and where the
/// cells have centres, one per cell in layer 1.
#[derive(Clone)]
struct Snapped {
    /// All layers, as the kernels read them.
    view: wgpu::TextureView,
    /// Each layer, as the snapping draws it.
    targets: Vec<wgpu::TextureView>,
    /// Vertices along x and y.
    size: [u32; 2],
}

impl Snapped {
    fn layers(grid: &GridOrder) -> u32 {
        1 + u32::from(grid.centres())
    }

    fn size(grid: &GridOrder) -> [u32; 2] {
        grid.cells().map(|c| c as u32 + 1)
    }

    fn bytes(grid: &GridOrder) -> u64 {
        let [w, h] = Self::size(grid);
        8 * w as u64 * h as u64 * Self::layers(grid) as u64
    }

    /// Its texture, for a grid with at most a texture's side of vertices a side.
    fn new(gpu: &Gpu, grid: &GridOrder) -> Snapped {
        let [width, height] = Self::size(grid);
        let texture = gpu.device.create_texture(&wgpu::TextureDescriptor {
            label: Some("snapped corners"),
            size: wgpu::Extent3d {
                width,
                height,
                depth_or_array_layers: Self::layers(grid),
            },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: crate::raster::pipelines::SNAPPED_FORMAT,
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::TEXTURE_BINDING,
            view_formats: &[],
        });
        let view = texture.create_view(&wgpu::TextureViewDescriptor {
            dimension: Some(wgpu::TextureViewDimension::D2Array),
            ..Default::default()
        });
        let targets = (0..Self::layers(grid))
            .map(|layer| {
                texture.create_view(&wgpu::TextureViewDescriptor {
                    dimension: Some(wgpu::TextureViewDimension::D2),
                    base_array_layer: layer,
                    array_layer_count: Some(1),
                    ..Default::default()
                })
            })
            .collect();
        Snapped {
            view,
            targets,
            size: [width, height],
        }
    }
}

/// A direction's snapping of the corners, ready to record before a kernel, and the texture
/// (a handle) that the kernel then reads.
struct Snap {
    group: wgpu::BindGroup,
    snapped: Snapped,
    /// A periodic grid's: its last column and row snapped from its first (see
    /// `snap_wrapped` in `shaders/snap_corners.wgsl`).
    wrap: bool,
}

impl Snap {
    /// Records the snapping into `enc`, before the kernel's pass: a render pass a layer, the
    /// vertices on the whole of layer 0, the centres on the first `w − 1 × h − 1` texels of
    /// layer 1.
    fn record(&self, pipelines: &Pipelines, enc: &mut wgpu::CommandEncoder) {
        let [w, h] = self.snapped.size;
        for (layer, target) in self.snapped.targets.iter().enumerate() {
            let mut pass = enc.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("snap corners"),
                color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                    view: target,
                    depth_slice: None,
                    resolve_target: None,
                    ops: wgpu::Operations {
                        load: wgpu::LoadOp::Clear(wgpu::Color::TRANSPARENT),
                        store: wgpu::StoreOp::Store,
                    },
                })],
                ..Default::default()
            });
            pass.set_pipeline(&pipelines.snap[layer]);
            pass.set_bind_group(0, &self.group, &[]);
            if layer == 1 {
                pass.set_scissor_rect(0, 0, w - 1, h - 1);
            }
            pass.draw(0..3, 0..1);
            if layer == 0 && self.wrap {
                // The last column, then the last row, drawn over.
                pass.set_pipeline(&pipelines.snap_wrapped);
                pass.set_scissor_rect(w - 1, 0, 1, h);
                pass.draw(0..3, 0..1);
                pass.set_scissor_rect(0, h - 1, w, 1);
                pass.draw(0..3, 0..1);
            }
        }
    }

    /// The snapped corners as the kernels bind them (binding 7).
    fn entry(&self) -> wgpu::BindGroupEntry<'_> {
        wgpu::BindGroupEntry {
            binding: 7,
            resource: wgpu::BindingResource::TextureView(&self.snapped.view),
        }
    }
}

impl ComputeRaster {
    /// The snapping of a direction's corners: `params` begins with its view ([`ViewWords`]);
    /// `wrap`: a periodic grid's last column and row from its first.
    fn snap(&self, gpu: &Gpu, pipelines: &Pipelines, params: &wgpu::Buffer, wrap: bool) -> Snap {
        let snapped = &self.snapped;
        let group = gpu.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("snap corners"),
            layout: &pipelines.snap_layout,
            entries: &[
                entry(0, params),
                texture_entry(2, &self.heights),
                texture_entry(6, &self.axes),
            ],
        });
        Snap {
            group,
            snapped: snapped.clone(),
            wrap,
        }
    }
}

/// The kernel by rank's image of `bytes` (its keys), kept in `slot` and reused while large
/// enough, refusing first what the machine cannot hold.
fn image_of<'k>(
    slot: &'k mut Option<(wgpu::Buffer, u64)>,
    gpu: &Gpu,
    (label, bytes): (&str, u64),
) -> Result<&'k wgpu::Buffer> {
    if slot.as_ref().is_none_or(|(_, cap)| *cap < bytes) {
        *slot = None;
        crate::memory::ensure_fits("the compute raster's image", bytes)?;
        let buf = gpu.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some(label),
            size: bytes,
            usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        *slot = Some((buf, bytes));
    }
    Ok(&slot.as_ref().expect("allocated").0)
}

/// The view as both kernels' parameters begin (`shaders/grid_cells.wgsl`, `View`): the affine
/// map to NDC x and y, the image's width, height and row stride (in the kernel's units), the
/// snapping's subpixel bits, and a periodic grid's period on the pixel grid (x then y, in 1/256 pixel; zero otherwise).
#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct ViewWords {
    row_x: [f32; 4],
    row_y: [f32; 4],
    size: [u32; 4],
    wrap: [i32; 4],
}

impl ViewWords {
    /// With the snapping's subpixel `bits` ([`subpixel_bits`]).
    fn new(tile: &Tile, matrix: [[f32; 4]; 3], stride: u32, bits: u32) -> ViewWords {
        ViewWords {
            row_x: matrix[0],
            row_y: matrix[1],
            size: [tile.width, tile.height, stride, bits],
            wrap: [0; 4],
        }
    }
}

/// A uniform buffer holding `contents`.
fn uniform(gpu: &Gpu, label: &str, contents: &[u8]) -> wgpu::Buffer {
    gpu.device
        .create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some(label),
            contents,
            usage: wgpu::BufferUsages::UNIFORM,
        })
}

fn texture_entry(binding: u32, view: &wgpu::TextureView) -> wgpu::BindGroupEntry<'_> {
    wgpu::BindGroupEntry {
        binding,
        resource: wgpu::BindingResource::TextureView(view),
    }
}

/// Texels a piece of an upload to a texture.
const UPLOAD_TEXELS: usize = 1 << 18;

/// An `r32float` 2D array texture of `size` texels and `layers` layers, written in `pieces`:
/// (layer, first row, width and height from texel (0, first row), the values row by row),
/// each piece submitted and its staging copy freed before the next is made.
fn float_texture(
    gpu: &Gpu,
    label: &str,
    (size, layers): ([u32; 2], u32),
    pieces: impl IntoIterator<Item = (u32, usize, [usize; 2], Vec<f32>)>,
) -> Result<wgpu::TextureView> {
    let texture = gpu.device.create_texture(&wgpu::TextureDescriptor {
        label: Some(label),
        size: wgpu::Extent3d {
            width: size[0],
            height: size[1],
            depth_or_array_layers: layers,
        },
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format: wgpu::TextureFormat::R32Float,
        usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
        view_formats: &[],
    });
    for (layer, y0, [w, h], values) in pieces {
        gpu.queue.write_texture(
            wgpu::TexelCopyTextureInfo {
                texture: &texture,
                mip_level: 0,
                origin: wgpu::Origin3d {
                    x: 0,
                    y: y0 as u32,
                    z: layer,
                },
                aspect: wgpu::TextureAspect::All,
            },
            bytemuck::cast_slice(&values),
            wgpu::TexelCopyBufferLayout {
                offset: 0,
                bytes_per_row: Some(4 * w as u32),
                rows_per_image: Some(h as u32),
            },
            wgpu::Extent3d {
                width: w as u32,
                height: h as u32,
                depth_or_array_layers: 1,
            },
        );
        // Submitted and waited for, the piece's staging copy is freed.
        gpu.queue.submit([]);
        gpu.wait()?;
    }
    Ok(texture.create_view(&wgpu::TextureViewDescriptor {
        dimension: Some(wgpu::TextureViewDimension::D2Array),
        ..Default::default()
    }))
}

fn entry(binding: u32, buffer: &wgpu::Buffer) -> wgpu::BindGroupEntry<'_> {
    wgpu::BindGroupEntry {
        binding,
        resource: buffer.as_entire_binding(),
    }
}
