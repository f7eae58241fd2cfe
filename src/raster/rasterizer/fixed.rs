//! The fixed-function pipeline's side of the GPU, shared by the strategies that draw with it
//! (the ID image, [`super::id_image`], and counting as drawn, [`super::drawn`]): the vertex
//! buffer, uploaded once; the targets of a tile; the direction's binned index list and copies;
//! and the render pass of one tile.

use std::ops::Range;

use crate::error::{Error, Param, Result};
use crate::raster::binning::{bin_facets, Bins, IndexSink};
use crate::raster::corners::Corners;
use crate::raster::device::Gpu;
use crate::raster::gaps::WalkOrder;
use crate::raster::pipelines::{
    buffer_group, Instance, Vertex, DEPTH_FORMAT, DRAWN_DEPTH_FORMAT, ID_FORMAT,
};
use crate::raster::view::{Tile, View};

use super::resident::Resident;

/// Tiles are at most this many pixels on a side (and at most the adapter's texture limit):
/// 8192² × (4 B id + 4 B depth) = 512 MiB of targets.
pub const TILE: u32 = 8192;

/// Entries per piece of the vertex upload: the host holds one piece at a time.
const UPLOAD_ENTRIES: usize = 1 << 18;

/// What a tile's render pass writes: the ID image, or (counting as drawn) only the counts,
/// bound for the fragments, and where asked the samples each draw passed ([`Occlusion`]).
pub enum Pass<'a> {
    Ids,
    Drawn(&'a wgpu::BindGroup, Option<Occlusion<'a>>),
}

/// One occlusion query a draw of a tile, resolved into `resolve` from byte `offset` on: the
/// samples that passed its depth test, counted by the fixed-function pipeline.
pub struct Occlusion<'a> {
    pub queries: &'a wgpu::QuerySet,
    pub resolve: &'a wgpu::Buffer,
    pub offset: u64,
}

struct Targets {
    width: u32,
    height: u32,
    /// Not made when the pixels are counted as drawn.
    ids: Option<wgpu::Texture>,
    depth: wgpu::Texture,
}

/// The fixed-function pipeline's buffers and targets for one mesh.
pub struct Fixed {
    /// The vertex buffer, uploaded when first drawn (the compute shader needs none).
    vertices: Option<wgpu::Buffer>,
    /// How the vertex buffer holds the corners (the index lists name its entries).
    corners: Corners,
    uniform: wgpu::Buffer,
    view_group: wgpu::BindGroup,
    targets: Option<Targets>,
    /// The direction's index list (made anew per direction, written through its mapping).
    indices: Option<wgpu::Buffer>,
    instances: Option<(wgpu::Buffer, u64)>,
    tile_side: u32,
}

/// The positions of entries `range` of the corner layout (see [`Corners`]), relative to
/// `centre` and in f32 (built in parallel).
pub fn entry_vertices(
    positions: &[[f64; 3]],
    triangles: &[[u32; 3]],
    corners: &Corners,
    range: Range<usize>,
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

impl Fixed {
    /// The view uniform and its group; tiles of at most `tile_side` pixels (capped by the
    /// adapter's limit). Nothing is uploaded yet.
    pub fn new(gpu: &Gpu, corners: Corners, tile_side: Option<u32>) -> Fixed {
        let uniform = gpu.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("view"),
            size: 48,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let layout = &gpu.pipelines().view_layout;
        let view_group = buffer_group(&gpu.device, "view", layout, &uniform);
        let max = gpu.limits.max_texture_dimension_2d;
        Fixed {
            vertices: None,
            corners,
            uniform,
            view_group,
            targets: None,
            indices: None,
            instances: None,
            tile_side: tile_side.unwrap_or(TILE).clamp(1, max),
        }
    }

    /// The bytes of the vertex buffer.
    pub fn vertex_bytes(corners: &Corners) -> u64 {
        corners.len() as u64 * std::mem::size_of::<Vertex>() as u64
    }

    /// Uploads the mesh, once, piece by piece into the mapped vertex buffer (see
    /// [`entry_vertices`], laid out by [`Corners`]).
    pub fn upload_vertices(&mut self, mesh: &Resident) -> Result<()> {
        if self.vertices.is_some() {
            return Ok(());
        }
        let (gpu, corners) = (mesh.gpu, &self.corners);
        let vertices = gpu.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("facet vertices"),
            size: Self::vertex_bytes(corners).max(16),
            usage: wgpu::BufferUsages::VERTEX | gpu.in_place_usage(),
            mapped_at_creation: true,
        });
        {
            let mut mapped = vertices.slice(..).get_mapped_range_mut().map_err(|e| {
                Error::device(
                    &gpu.adapter_name,
                    format!("cannot map the vertex buffer ({e})"),
                )
            })?;
            let stride = std::mem::size_of::<Vertex>();
            for at in (0..corners.len()).step_by(UPLOAD_ENTRIES) {
                let end = (at + UPLOAD_ENTRIES).min(corners.len());
                let (p, t) = (mesh.positions, mesh.triangles);
                let v = entry_vertices(p, t, corners, at..end, mesh.centre);
                mapped
                    .slice(at * stride..end * stride)
                    .copy_from_slice(bytemuck::cast_slice(&v));
            }
        }
        vertices.unmap();
        self.vertices = Some(vertices);
        Ok(())
    }

    /// The tiles of a view (one when the ID image is read back), with targets to hold them:
    /// an ID texture where `id_target`.
    pub fn tiles_of(
        &mut self,
        mesh: &Resident,
        view: &View,
        resolution: u32,
        (want_ids, id_target): (bool, bool),
    ) -> Result<Vec<Tile>> {
        // Reading the ID image back needs it whole: one tile up to the adapter's limit.
        let side = if want_ids {
            mesh.gpu.limits.max_texture_dimension_2d
        } else {
            self.tile_side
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
        check_memory(mesh, (tw, th), resolution, want_ids, id_target)?;
        self.ensure_targets(mesh.gpu, tw, th, id_target)?;
        Ok(tiles)
    }

    /// The targets of a tile of w × h: the ID texture when `ids`, and a depth texture (the
    /// ID pass's, or counting as drawn's narrower one).
    fn ensure_targets(&mut self, gpu: &Gpu, w: u32, h: u32, ids: bool) -> Result<()> {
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
            gpu.device.create_texture(&wgpu::TextureDescriptor {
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
        use wgpu::TextureUsages as U;
        let ids = ids.then(|| {
            let usage = U::RENDER_ATTACHMENT | U::TEXTURE_BINDING | U::COPY_SRC;
            make("ids", ID_FORMAT, usage)
        });
        let depth = make("depth", depth_format, U::RENDER_ATTACHMENT);
        gpu.check()?;
        self.targets = Some(Targets {
            width: w,
            height: h,
            ids,
            depth,
        });
        Ok(())
    }

    /// Bins the facets into an index buffer written through its mapping, piece by piece as
    /// [`bin_facets`] makes them, so the list is never held whole on the host; uploads the
    /// copies (the mesh itself stays resident).
    pub fn bin_and_upload(
        &mut self,
        mesh: &Resident,
        view: &View,
        rects: &[[f64; 4]],
        order: Option<&WalkOrder>,
    ) -> Result<Bins> {
        self.indices = None;
        let gpu = mesh.gpu;
        let mut sink = MappedIndices {
            gpu,
            buffer: None,
            mapped: None,
            error: None,
        };
        let (p, t) = (mesh.positions, mesh.triangles);
        let bins = bin_facets(view, p, t, &self.corners, rects, order, &mut sink);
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
        upload(&mut self.instances, gpu, bytemuck::cast_slice(&instances));
        Ok(bins)
    }

    /// The ID texture of the targets (made when the ids are drawn).
    pub fn id_texture(&self) -> &wgpu::Texture {
        self.targets
            .as_ref()
            .and_then(|t| t.ids.as_ref())
            .expect("made when the ids are drawn")
    }

    /// One tile's render pass: every draw of the tile in the order given. Into the ID image
    /// ([`Pass::Ids`]) the nearest fragment wins; counting as drawn ([`Pass::Drawn`]) there is
    /// depth only, the draws go front to back, and each fragment that passes adds to its
    /// facet's count (the copies' to none: they only occlude).
    pub fn render_tile(
        &self,
        mesh: &Resident,
        view: &View,
        tile: &Tile,
        draws: &[(u32, Range<u32>)],
        pass_kind: Pass,
    ) -> Result<()> {
        let gpu = mesh.gpu;
        let m = view.matrix(tile);
        gpu.queue
            .write_buffer(&self.uniform, 0, bytemuck::cast_slice(&m));
        let targets = self.targets.as_ref().expect("allocated by tiles_of");
        let drawn = matches!(pass_kind, Pass::Drawn(..));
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
        let mut enc = gpu.device.create_command_encoder(&Default::default());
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
                occlusion_query_set: match &pass_kind {
                    Pass::Drawn(_, Some(o)) => Some(o.queries),
                    _ => None,
                },
                multiview_mask: None,
            });
            pass.set_viewport(0.0, 0.0, tile.width as f32, tile.height as f32, 0.0, 1.0);
            pass.set_scissor_rect(0, 0, tile.width, tile.height);
            match &pass_kind {
                Pass::Drawn(counts, _) => {
                    let pipeline = mesh.pipelines.count_drawn.as_ref().expect("drawn");
                    pass.set_pipeline(pipeline);
                    pass.set_bind_group(1, *counts, &[]);
                }
                Pass::Ids => pass.set_pipeline(&mesh.pipelines.ids),
            }
            pass.set_bind_group(0, &self.view_group, &[]);
            pass.set_vertex_buffer(0, self.vertices.as_ref().expect("uploaded").slice(..));
            pass.set_vertex_buffer(1, self.instances.as_ref().expect("uploaded").0.slice(..));
            pass.set_index_buffer(
                self.indices.as_ref().expect("uploaded").slice(..),
                wgpu::IndexFormat::Uint32,
            );
            let queried = matches!(pass_kind, Pass::Drawn(_, Some(_)));
            for (k, (s, range)) in draws.iter().enumerate() {
                if queried {
                    pass.begin_occlusion_query(k as u32);
                }
                pass.draw_indexed(range.clone(), 0, *s..*s + 1);
                if queried {
                    pass.end_occlusion_query();
                }
            }
        }
        if let (Pass::Drawn(_, Some(o)), false) = (&pass_kind, draws.is_empty()) {
            enc.resolve_query_set(o.queries, 0..draws.len() as u32, o.resolve, o.offset);
        }
        gpu.queue.submit([enc.finish()]);
        gpu.wait()
    }
}

/// Writes `data` into the buffer in `slot`, made anew when it is too small.
fn upload(slot: &mut Option<(wgpu::Buffer, u64)>, gpu: &Gpu, data: &[u8]) {
    let need = (data.len() as u64).max(16).next_multiple_of(4);
    if slot.as_ref().is_none_or(|(_, cap)| *cap < need) {
        let buf = gpu.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("copies"),
            size: need,
            usage: wgpu::BufferUsages::VERTEX | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        *slot = Some((buf, need));
    }
    gpu.queue
        .write_buffer(&slot.as_ref().expect("allocated").0, 0, data);
}

/// Refuses, before allocating, what the machine cannot hold: the targets of a tile (depth,
/// and the ID texture unless counting as drawn), the per-direction index and binning lists,
/// and the ID image when it is read back.
fn check_memory(
    mesh: &Resident,
    (w, h): (u32, u32),
    resolution: u32,
    ids: bool,
    id_target: bool,
) -> Result<()> {
    let px = w as u64 * h as u64;
    let n = mesh.triangles.len() as u64;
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

/// The direction's index buffer, created at the length the binning reports and written
/// through its mapping.
struct MappedIndices<'a> {
    gpu: &'a Gpu,
    buffer: Option<wgpu::Buffer>,
    mapped: Option<wgpu::BufferViewMut>,
    error: Option<Error>,
}

impl IndexSink for MappedIndices<'_> {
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
                self.error = Some(Error::device(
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
