//! Counting from the ID image ([`CountMode::Runs`], [`CountMode::Pixels`]): every facet drawn
//! with its id, the nearest fragment winning, tile by tile; then a counting pass over each
//! tile's image, once per part of the counts. It takes any mesh and any boundary, and is the
//! only strategy that can hand the ID image back.

use std::time::Instant;

use crate::error::Result;
use crate::raster::view::Tile;

use super::check::{check, Coverage};
use super::counts::CountMode;
use super::fixed::{Fixed, Pass};
use super::resident::Resident;
use super::{Counted, Job, Outcome, Strategy};

/// The counting pass: runs of equal ids along a row, one atomic per run, or (`per_pixel`) one
/// atomic per pixel.
pub struct IdImage {
    pub per_pixel: bool,
}

impl Strategy for IdImage {
    fn mode(&self) -> CountMode {
        if self.per_pixel {
            CountMode::Pixels
        } else {
            CountMode::Runs
        }
    }

    fn takes(&self, _: &Resident, _: &Job) -> bool {
        true
    }

    fn count(&mut self, mesh: &Resident, fixed: &mut Fixed, job: &Job) -> Result<Outcome> {
        let view = job.view;
        let tiles = fixed.tiles_of(mesh, view, job.resolution, (job.want_ids, true))?;
        fixed.upload_vertices(mesh)?;
        let t_bin = Instant::now();
        let rects: Vec<[f64; 4]> = tiles.iter().map(|t| view.tile_rect(t)).collect();
        let mut bins = fixed.bin_and_upload(mesh, view, &rects, None)?;
        // The surface first, as the oracle breaks depth ties, then its copies.
        for draws in &mut bins.draws {
            draws.sort_by_key(|(s, _)| *s != 0);
        }
        let mut seconds = [t_bin.elapsed().as_secs_f64(), 0.0, 0.0];
        mesh.clear_counts();
        let groups = count_groups(mesh, fixed);
        let mut ids = None;
        for (tile, draws) in tiles.iter().zip(&bins.draws) {
            let t0 = Instant::now();
            fixed.render_tile(mesh, view, tile, draws, Pass::Ids)?;
            seconds[0] += t0.elapsed().as_secs_f64();
            let t1 = Instant::now();
            self.count_tile(mesh, tile, &groups)?;
            seconds[1] += t1.elapsed().as_secs_f64();
            if job.want_ids {
                ids = Some(read_ids(mesh, fixed, tile)?);
            }
        }
        let t2 = Instant::now();
        let mut counts = mesh.read_all_counts()?;
        seconds[2] = t2.elapsed().as_secs_f64();
        // The counting pass counted the covered pixels into entry 0, which no facet uses, a
        // 32-bit word over every tile.
        let covered = u64::from(counts.remove(0));
        let coverage = Coverage::of(covered, 0, true);
        if let Err(why) = check(mesh, self.mode(), &mut counts, coverage) {
            return Ok(Outcome::Failed(why));
        }
        mesh.clear_uncounted(&mut counts);
        Ok(Outcome::Counted(Counted {
            counts,
            ids,
            tiles: tiles.len(),
            seconds,
            checked: mesh.check,
        }))
    }
}

impl IdImage {
    /// The counting pass of one tile: once per part of the counts.
    fn count_tile(&self, mesh: &Resident, tile: &Tile, groups: &[wgpu::BindGroup]) -> Result<()> {
        let (gpu, pipelines) = (mesh.gpu, mesh.pipelines);
        let mut enc = gpu.device.create_command_encoder(&Default::default());
        {
            let mut pass = enc.begin_compute_pass(&Default::default());
            for group in groups {
                pass.set_bind_group(0, group, &[]);
                if self.per_pixel {
                    pass.set_pipeline(&pipelines.count_pixels);
                    pass.dispatch_workgroups(tile.width.div_ceil(64), tile.height, 1);
                } else {
                    pass.set_pipeline(&pipelines.count_runs);
                    let chunks = tile.width.div_ceil(64);
                    pass.dispatch_workgroups(chunks.div_ceil(64), tile.height, 1);
                }
            }
        }
        gpu.queue.submit([enc.finish()]);
        gpu.wait()
    }
}

/// One bind group per part of the counts: the ID texture, its slice of the counts buffer,
/// and its id range.
fn count_groups(mesh: &Resident, fixed: &Fixed) -> Vec<wgpu::BindGroup> {
    use wgpu::util::DeviceExt;
    let device = &mesh.gpu.device;
    let ids_view = fixed.id_texture().create_view(&Default::default());
    let total = mesh.triangles.len() as u64 + 1;
    (0..mesh.count_parts())
        .map(|k| {
            let base = k * mesh.count_span;
            let len = mesh.count_span.min(total - base);
            let part = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some("count part"),
                contents: bytemuck::cast_slice(&[base as u32, len as u32, 0, 0]),
                usage: wgpu::BufferUsages::UNIFORM,
            });
            device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("count"),
                layout: &mesh.pipelines.count_layout,
                entries: &[
                    wgpu::BindGroupEntry {
                        binding: 0,
                        resource: wgpu::BindingResource::TextureView(&ids_view),
                    },
                    wgpu::BindGroupEntry {
                        binding: 1,
                        resource: wgpu::BindingResource::Buffer(wgpu::BufferBinding {
                            buffer: &mesh.counts,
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

/// Copies the ID texture (rows padded to 256 bytes) and strips the padding.
fn read_ids(mesh: &Resident, fixed: &Fixed, tile: &Tile) -> Result<Vec<u32>> {
    let gpu = mesh.gpu;
    let row = (tile.width * 4).next_multiple_of(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT);
    let buf = gpu.device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("ids readback"),
        size: row as u64 * tile.height as u64,
        usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    });
    let mut enc = gpu.device.create_command_encoder(&Default::default());
    enc.copy_texture_to_buffer(
        wgpu::TexelCopyTextureInfo {
            texture: fixed.id_texture(),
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
    gpu.queue.submit([enc.finish()]);
    gpu.read_mapped(&buf, |raw| {
        let mut out = Vec::with_capacity((tile.width * tile.height) as usize);
        for y in 0..tile.height as usize {
            let line = &raw[y * row as usize..y * row as usize + tile.width as usize * 4];
            out.extend_from_slice(bytemuck::cast_slice::<u8, u32>(line));
        }
        out
    })
}
