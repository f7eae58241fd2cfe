//! Counting as drawn ([`CountMode::Drawn`]): a grid heightfield drawn front to back with depth
//! only, each pixel counted once, for the first facet drawn over it, by one atomic in the
//! fragment shader. No ID image; a pass over the depth target counts the pixels taken, for the
//! check ([`super::check`]).

use std::time::Instant;

use crate::error::Result;
use crate::raster::device::Gpu;
use crate::raster::order::copies_in_order;
use crate::raster::pipelines::buffer_group;
use crate::raster::view::Tile;

use super::check::{check, Coverage};
use super::counts::CountMode;
use super::fixed::{Fixed, Pass};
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
        // The copies' pixels are counted nowhere, so with copies there is no check.
        let checked = view.shifts.len() == 1;
        let mut count_seconds = 0.0;
        for (tile, draws) in tiles.iter().zip(&bins.draws) {
            fixed.render_tile(mesh, view, tile, draws, Pass::Drawn(group))?;
            if checked {
                let t1 = Instant::now();
                count_covered(mesh, fixed, tile)?;
                count_seconds += t1.elapsed().as_secs_f64();
            }
        }
        let render_seconds = t_bin.elapsed().as_secs_f64() - count_seconds;
        let t2 = Instant::now();
        let mut counts = mesh.read_all_counts()?;
        // The depth pass counted the taken pixels into entry 0, which no facet uses.
        let covered = u64::from(counts.remove(0));
        if checked {
            let coverage = Coverage { copies: 0, covered };
            if let Err(why) = check(CountMode::Drawn, &mut counts, coverage, mesh.fault) {
                return Ok(Outcome::Failed(why));
            }
        }
        mesh.clear_uncounted(&mut counts);
        Ok(Outcome::Counted(Counted {
            counts,
            ids: None,
            tiles: tiles.len(),
            seconds: [render_seconds, count_seconds, t2.elapsed().as_secs_f64()],
            checked,
        }))
    }
}

/// Adds the texels of `tile` its depth target took to the counts' entry 0
/// (`shaders/covered_depth.wgsl`).
fn count_covered(mesh: &Resident, fixed: &Fixed, tile: &Tile) -> Result<()> {
    let (gpu, pipelines) = (mesh.gpu, mesh.pipelines);
    let depth = fixed.depth_texture().create_view(&Default::default());
    let group = gpu.device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some("covered depth"),
        layout: &pipelines.covered_layout,
        entries: &[
            wgpu::BindGroupEntry {
                binding: 0,
                resource: wgpu::BindingResource::TextureView(&depth),
            },
            wgpu::BindGroupEntry {
                binding: 1,
                resource: wgpu::BindingResource::Buffer(wgpu::BufferBinding {
                    buffer: &mesh.counts,
                    offset: 0,
                    size: std::num::NonZeroU64::new(4),
                }),
            },
        ],
    });
    let mut enc = gpu.device.create_command_encoder(&Default::default());
    {
        let mut pass = enc.begin_compute_pass(&Default::default());
        pass.set_pipeline(&pipelines.covered_depth);
        pass.set_bind_group(0, &group, &[]);
        pass.dispatch_workgroups(tile.width.div_ceil(64).div_ceil(64), tile.height, 1);
    }
    gpu.queue.submit([enc.finish()]);
    Ok(())
}
