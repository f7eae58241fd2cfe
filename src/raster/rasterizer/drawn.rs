//! Counting as drawn ([`CountMode::Drawn`]): a grid heightfield drawn front to back with depth
//! only, each pixel counted once, for the first facet drawn over it, by one atomic in the
//! fragment shader. No ID image and no pass over it: for the check ([`super::check`]), an
//! occlusion query a draw counts the pixels taken, by the fixed-function depth test.

use std::time::Instant;

use crate::error::Result;
use crate::raster::device::Gpu;
use crate::raster::order::copies_in_order;
use crate::raster::pipelines::buffer_group;

use super::check::{check, Coverage};
use super::counts::CountMode;
use super::fixed::{Fixed, Occlusion, Pass};
use super::resident::Resident;
use super::{Counted, Job, Outcome, Strategy};

/// The counts, bound for fragments; `None` when they exceed one storage binding (they are
/// then bound in parts, and counted from the ID image).
pub struct Drawn {
    group: Option<wgpu::BindGroup>,
    /// The most image pixels per counted front-facing facet at which a window is drawn here.
    window_limit: f64,
}

impl Drawn {
    pub fn new(gpu: &Gpu, counts: &wgpu::Buffer, counts_bytes: u64, window_limit: f64) -> Drawn {
        let layout = &gpu.pipelines().drawn_layout;
        let group = (counts_bytes <= gpu.limits.max_storage_buffer_binding_size)
            .then(|| buffer_group(&gpu.device, "counts drawn", layout, counts));
        Drawn {
            group,
            window_limit,
        }
    }
}

impl Strategy for Drawn {
    fn mode(&self) -> CountMode {
        CountMode::Drawn
    }

    /// With periodic copies, only where they too can be drawn front to back; with a window,
    /// only up to its limit of pixels per counted facet.
    fn takes(&self, mesh: &Resident, job: &Job) -> bool {
        let g = job.view.grid;
        let per_facet = g.width as f64 * g.height as f64 / job.view.counted_front.max(1) as f64;
        !job.want_ids
            && (mesh.all_counted || per_facet <= self.window_limit)
            && (job.view.shifts.len() == 1 || mesh.copies_period.is_some())
            && mesh.walk.is_some()
            && mesh.pipelines.count_drawn.is_some()
            && self.group.is_some()
            && mesh.count_parts() == 1
    }

    fn count(&mut self, mesh: &Resident, fixed: &mut Fixed, job: &Job) -> Result<Outcome> {
        let (view, omega) = (job.view, job.omega);
        let tiles = fixed.tiles_of(mesh, view, job.resolution, (false, false))?;
        fixed.upload_vertices(mesh)?;
        let t_bin = Instant::now();
        let rects: Vec<[f64; 4]> = tiles.iter().map(|t| view.tile_rect(t)).collect();
        let order = mesh.walk.as_ref().expect("drawn").along(omega);
        let mut bins = fixed.bin_and_upload(mesh, view, &rects, Some(&order))?;
        // The copies front to back, the surface among them.
        let mut rank: Vec<usize> = (0..view.shifts.len())
            .map(|s| usize::from(s != 0))
            .collect();
        if let (Some(period), true) = (mesh.copies_period, view.shifts.len() > 1) {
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
        mesh.clear_counts();
        let group = self
            .group
            .as_ref()
            .expect("taken with the counts in one binding");
        let queries = mesh.check.then(|| Queries::new(mesh, &bins.draws));
        let mut count_seconds = 0.0;
        for (k, (tile, draws)) in tiles.iter().zip(&bins.draws).enumerate() {
            let occlusion = queries.as_ref().map(|q| q.of_tile(k));
            fixed.render_tile(mesh, view, tile, draws, Pass::Drawn(group, occlusion))?;
        }
        let render_seconds = t_bin.elapsed().as_secs_f64();
        let t2 = Instant::now();
        let mut counts = mesh.read_all_counts()?;
        let readback_seconds = t2.elapsed().as_secs_f64();
        // Entry 0 is no facet's.
        counts.remove(0);
        if let Some(q) = queries {
            let t1 = Instant::now();
            let coverage = q.coverage(mesh, &bins.draws)?;
            count_seconds = t1.elapsed().as_secs_f64();
            if let Err(why) = check(mesh, CountMode::Drawn, &mut counts, coverage) {
                return Ok(Outcome::Failed(why));
            }
        }
        mesh.clear_uncounted(&mut counts);
        Ok(Outcome::Counted(Counted {
            counts,
            ids: None,
            tiles: tiles.len(),
            seconds: [render_seconds, count_seconds, readback_seconds],
            checked: mesh.check,
        }))
    }
}

/// The occlusion queries of a direction's draws, one a draw, each tile's resolved into a slot
/// of its own. With a less-than depth test and one depth for every fragment, a pixel passes
/// once, for the first draw over it, so the samples passed are the pixels taken: the
/// surface's draws' are its covered pixels, the copies' the copies' pixels.
struct Queries {
    set: wgpu::QuerySet,
    resolve: wgpu::Buffer,
    /// Bytes a tile's slot (a multiple of the resolve alignment).
    slot: u64,
}

impl Queries {
    fn new(mesh: &Resident, draws: &[Vec<(u32, std::ops::Range<u32>)>]) -> Queries {
        let device = &mesh.gpu.device;
        let most = draws.iter().map(Vec::len).max().unwrap_or(0).max(1) as u64;
        let slot = (most * 8).next_multiple_of(wgpu::QUERY_RESOLVE_BUFFER_ALIGNMENT);
        Queries {
            set: device.create_query_set(&wgpu::QuerySetDescriptor {
                label: Some("drawn occlusion"),
                ty: wgpu::QueryType::Occlusion,
                count: most as u32,
            }),
            resolve: device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("drawn occlusion resolve"),
                size: slot * draws.len().max(1) as u64,
                usage: wgpu::BufferUsages::QUERY_RESOLVE | wgpu::BufferUsages::COPY_SRC,
                mapped_at_creation: false,
            }),
            slot,
        }
    }

    fn of_tile(&self, k: usize) -> Occlusion<'_> {
        Occlusion {
            queries: &self.set,
            resolve: &self.resolve,
            offset: k as u64 * self.slot,
        }
    }

    /// The pixels each tile's draws took, read back: the surface's and the copies'.
    fn coverage(
        &self,
        mesh: &Resident,
        draws: &[Vec<(u32, std::ops::Range<u32>)>],
    ) -> Result<Coverage> {
        let gpu = mesh.gpu;
        let read = gpu.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("drawn occlusion readback"),
            size: self.resolve.size(),
            usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let mut enc = gpu.device.create_command_encoder(&Default::default());
        enc.copy_buffer_to_buffer(&self.resolve, 0, &read, 0, None);
        gpu.queue.submit([enc.finish()]);
        let slot = self.slot as usize / 8;
        gpu.read_mapped(&read, |raw| {
            let passed: &[u64] = bytemuck::cast_slice(raw);
            let mut c = Coverage::of(0, 0, false);
            for (k, tile) in draws.iter().enumerate() {
                for (i, (s, _)) in tile.iter().enumerate() {
                    let n = passed[k * slot + i];
                    if *s == 0 {
                        c.covered += n;
                    } else {
                        c.copies += n;
                    }
                }
            }
            // Every taken pixel is the surface's or a copy's.
            c.covered += c.copies;
            c
        })
    }
}
