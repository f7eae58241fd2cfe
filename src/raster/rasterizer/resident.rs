//! The surface resident on the GPU, shared by every counting strategy: the mesh it borrows,
//! which facets count, the per-facet counts buffer and its readback, and what is known of the
//! surface's order (for the strategies that draw front to back).

use facetvis_oracle::Boundary;

use crate::error::{Error, Result};
use crate::raster::device::Gpu;
use crate::raster::gaps::Walk;
use crate::raster::pipelines::Pipelines;
use crate::raster::view::{PixelFit, View};
use crate::surface::Surface;

use super::options::Fault;

/// The mesh, its counts buffer, and its order where it has one.
pub struct Resident<'g> {
    pub gpu: &'g Gpu,
    pub pipelines: &'g Pipelines,
    pub positions: &'g [[f64; 3]],
    pub triangles: &'g [[u32; 3]],
    pub counted: Vec<bool>,
    /// Whether every facet counts (no window): then no counts need clearing.
    pub all_counted: bool,
    pub boundary: Boundary,
    pub centre: [f64; 3],
    /// One entry per facet after entry 0 ("nothing").
    pub counts: wgpu::Buffer,
    /// Where the counts are read from: a copy, unless the counts buffer itself can be mapped
    /// (`None`, see [`Gpu::write_in_place`]).
    pub readback: Option<wgpu::Buffer>,
    /// Ids per counts binding (a multiple of the storage offset alignment).
    pub count_span: u64,
    /// The surface's front-to-back order, over the walk of its grid, where it is a whole grid
    /// heightfield or a finite patch of one with points missing ([`crate::raster::gaps`]):
    /// for the strategies that draw front to back.
    pub walk: Option<Walk>,
    /// The period, where periodic copies can be drawn in that order too: the boundary is
    /// periodic and its period covers the grid (see
    /// [`crate::raster::order::copies_in_order`]).
    pub copies_period: Option<[f64; 2]>,
    /// Whether the grid wraps exactly: its period is its extent, and its last column and row
    /// are its first moved by one period. Then the compute shader draws its copies in strips.
    pub wraps: bool,
    pub pixel_fit: PixelFit,
    /// Whether each direction's counts are checked ([`super::check`]; benches turn it off to
    /// measure what it costs).
    pub check: bool,
    /// A fault injected into the counts before their check (tests only).
    pub fault: Option<Fault>,
}

/// The most ids one storage binding of the counts holds, aligned for binding offsets; at
/// most `ids` where asked for fewer.
pub fn count_span(gpu: &Gpu, ids: Option<u64>) -> u64 {
    let align = (gpu.limits.min_storage_buffer_offset_alignment as u64 / 4).max(1);
    let most = (gpu.limits.max_storage_buffer_binding_size / 4 / align * align).max(align);
    ids.map_or(most, |ids| (ids / align * align).clamp(align, most))
}

/// Whether a whole grid heightfield wraps with `period`: it spans exactly one period along x
/// and y, and each vertex of its last column (row) is the first column's (row's) moved by
/// exactly one period, at the same height.
pub fn wraps(s: &Surface, period: [f64; 2]) -> bool {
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

impl Resident<'_> {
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

    /// How many parts the counts are bound in (one counting pass over the image each).
    pub fn count_parts(&self) -> u64 {
        (self.triangles.len() as u64 + 1).div_ceil(self.count_span)
    }

    /// Zeroes the counts buffer (submitted).
    pub fn clear_counts(&self) {
        let mut enc = self.gpu.device.create_command_encoder(&Default::default());
        enc.clear_buffer(&self.counts, 0, None);
        self.gpu.queue.submit([enc.finish()]);
    }

    /// Facets a window does not count drew their ids (they occlude); they own no pixels.
    pub fn clear_uncounted(&self, counts: &mut [u32]) {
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

    /// The whole counts buffer, entry 0 included.
    pub fn read_all_counts(&self) -> Result<Vec<u32>> {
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
}

/// Refuses, before uploading, a mesh the adapter's buffers or the machine cannot hold. The
/// counts are one buffer bound in parts (see `count_span`), so one storage binding is no
/// ceiling on the facet count. The memory counted: vertex buffer, counts and their host copy,
/// index list, corner table.
pub fn check_sizes(
    gpu: &Gpu,
    n: usize,
    counts_bytes: u64,
    vbytes: u64,
    corner_bytes: u64,
) -> Result<()> {
    let max = gpu.limits.max_buffer_size;
    for (what, bytes) in [("counts", counts_bytes), ("vertex", vbytes)] {
        if bytes > max {
            return Err(Error::device(&gpu.adapter_name,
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
