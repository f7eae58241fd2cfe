//! The raster's GPU programs, created once per device (they depend on the device, never on a
//! mesh): the ID pass (vertex + fragment), the two counting entry points, counting as drawn,
//! and the compute-shader rasterizer's passes (snapping, its two kernels, counting by rank,
//! summing a direction's image), with their bind-group layouts. Descriptors are spelled out
//! once, through the small helpers below.

use crate::raster::shaders;

/// One ID-buffer vertex: a mesh corner relative to the mesh centre. Facet f is drawn with
/// vertex f first, so the index of its provoking vertex names it (see
/// [`crate::raster::corners`]).
#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
pub struct Vertex {
    pub position: [f32; 3],
}

/// One copy of the mesh: its screen shift, and whether its pixels count.
#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
pub struct Instance {
    pub shift: [f32; 2],
    /// 1 for the surface itself, whose pixels are counted; 0 for a periodic copy, which only
    /// occludes.
    pub original: u32,
    pub _pad: u32,
}

/// The ID-buffer formats: facet id + 1 (0 = nothing) and depth.
pub const ID_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::R32Uint;
pub const DEPTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;
/// A snapped grid vertex for the compute kernels: x and y on the pixel grid, in 1/256 pixel.
pub const SNAPPED_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rg32Sint;
/// The strips kernel's image: 32 pixels a texel, one bit each (read and written in place,
/// which WebGPU guarantees for this format).
pub const IMAGE_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::R32Uint;
/// Counting as drawn keeps only whether a pixel is taken (every fragment has one depth), so the
/// narrowest depth format does.
pub const DRAWN_DEPTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth16Unorm;

/// Everything the raster's passes need that depends only on the device.
pub struct Pipelines {
    pub ids: wgpu::RenderPipeline,
    pub count_runs: wgpu::ComputePipeline,
    pub count_pixels: wgpu::ComputePipeline,
    /// Counting as drawn (depth only, the fragment adds to its facet's count), when the
    /// device can force the depth test before the fragment shader.
    pub count_drawn: Option<wgpu::RenderPipeline>,
    /// Binding 0 (group 1 of `count_drawn`): the counts, written by fragments.
    pub drawn_layout: wgpu::BindGroupLayout,
    /// Binding 0: the view's uniform (the matrix of a tile).
    pub view_layout: wgpu::BindGroupLayout,
    /// Bindings 0–2: the ID texture, one part of the counts, that part's id range.
    pub count_layout: wgpu::BindGroupLayout,
    /// The compute-shader rasterizers of grid heightfields ([`crate::raster::compute`]). By
    /// rank: its raster pass (`raster_layout`) and its counting pass (bindings 0, 4, 5: view,
    /// counts, keys read).
    pub raster_ranks: wgpu::ComputePipeline,
    /// The raster pass for two facets a cell, one invocation per cell (same bindings).
    pub raster_cells: wgpu::ComputePipeline,
    pub count_ranks: wgpu::ComputePipeline,
    /// Bindings 0, 1, 3, 4 and 7 of the raster pass by rank: view, order, keys, counts, and
    /// the snapped corners.
    pub raster_layout: wgpu::BindGroupLayout,
    pub count_ranks_layout: wgpu::BindGroupLayout,
    /// Before either kernel, per direction: the grid's vertices, then its cell centres,
    /// snapped to the pixel grid (bindings 0, 2, 6: view, heights, axes), drawn into a layer
    /// of the snapped corners each.
    pub snap: [wgpu::RenderPipeline; 2],
    /// A periodic grid's last column and row, snapped from its first (same layout).
    pub snap_wrapped: wgpu::RenderPipeline,
    pub snap_layout: wgpu::BindGroupLayout,
    /// In strips: one invocation per strip of the image (`strips_layout`; 32 bytes of
    /// immediates: the chunk of lines and the copy), for two facets a cell and for four; only
    /// where the device takes 32 bytes of immediates and clears textures.
    pub raster_strips: Option<[[wgpu::ComputePipeline; 2]; 2]>,
    /// Bindings 0, 1, 3, 4 and 7 of the raster pass in strips: as `raster_layout`, but its
    /// image is a storage texture (bits, [`IMAGE_FORMAT`]).
    pub strips_layout: wgpu::BindGroupLayout,
    /// After the strips, for several directions a submission: a direction's flags and
    /// visible pixels (the image's bits) into its slot of the totals (`sum_layout`: the
    /// image, the totals, the counts; the slot and the image's size as 16 bytes of
    /// immediates). Made where the strips are.
    pub sum_taken: Option<wgpu::ComputePipeline>,
    pub sum_layout: wgpu::BindGroupLayout,
}

impl Pipelines {
    /// Every program of the raster, once per device, family by family.
    pub fn new(device: &wgpu::Device) -> Pipelines {
        let f = fixed_function(device);
        let r = by_rank(device);
        let (snap, snap_wrapped, snap_layout) = snapping(device);
        let st = in_strips(device);
        Pipelines {
            ids: f.ids,
            count_runs: f.count_runs,
            count_pixels: f.count_pixels,
            count_drawn: f.count_drawn,
            drawn_layout: f.drawn_layout,
            view_layout: f.view_layout,
            count_layout: f.count_layout,
            raster_ranks: r.raster_ranks,
            raster_cells: r.raster_cells,
            count_ranks: r.count_ranks,
            raster_layout: r.raster_layout,
            count_ranks_layout: r.count_ranks_layout,
            snap,
            snap_wrapped,
            snap_layout,
            raster_strips: st.raster_strips,
            strips_layout: st.strips_layout,
            sum_taken: st.sum_taken,
            sum_layout: st.sum_layout,
        }
    }
}

fn module(device: &wgpu::Device, label: &str, src: &str) -> wgpu::ShaderModule {
    device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some(label),
        source: wgpu::ShaderSource::Wgsl(src.into()),
    })
}

/// A compute pipeline of one bind group, `immediate_size` bytes of immediates and the
/// pipeline constants `constants`.
fn compute_pipeline(
    device: &wgpu::Device,
    module: &wgpu::ShaderModule,
    entry: &str,
    group: &wgpu::BindGroupLayout,
    immediate_size: u32,
    constants: &[(&str, f64)],
) -> wgpu::ComputePipeline {
    let pl = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
        label: Some(entry),
        bind_group_layouts: &[Some(group)],
        immediate_size,
    });
    device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
        label: Some(entry),
        layout: Some(&pl),
        module,
        entry_point: Some(entry),
        compilation_options: wgpu::PipelineCompilationOptions {
            constants,
            ..Default::default()
        },
        cache: None,
    })
}

/// The fixed-function family: the ID pass, its counting passes, counting as drawn.
struct FixedFunction {
    ids: wgpu::RenderPipeline,
    count_runs: wgpu::ComputePipeline,
    count_pixels: wgpu::ComputePipeline,
    count_drawn: Option<wgpu::RenderPipeline>,
    drawn_layout: wgpu::BindGroupLayout,
    view_layout: wgpu::BindGroupLayout,
    count_layout: wgpu::BindGroupLayout,
}

fn fixed_function(device: &wgpu::Device) -> FixedFunction {
    let early = device
        .features()
        .contains(wgpu::Features::SHADER_EARLY_DEPTH_TEST);
    let ids_module = module(device, "ids.wgsl", shaders::IDS);
    let count_module = module(device, "count.wgsl", shaders::COUNT);
    let view_layout = layout(device, "view", &[uniform(0, wgpu::ShaderStages::VERTEX)]);
    let count_layout = layout(
        device,
        "count",
        &[
            uint_texture(0),
            storage(1, wgpu::ShaderStages::COMPUTE),
            uniform(2, wgpu::ShaderStages::COMPUTE),
        ],
    );
    let drawn_layout = layout(
        device,
        "counts drawn",
        &[storage(0, wgpu::ShaderStages::FRAGMENT)],
    );
    let count_drawn = early.then(|| {
        let src = shaders::after(shaders::IDS, shaders::COUNT_DRAWN);
        let m = module(device, "count_drawn.wgsl", &src);
        let pl = pipeline_layout(device, "count drawn", &[&view_layout, &drawn_layout]);
        render_pipeline(
            device,
            &m,
            &pl,
            ("vs_first", "fs_count"),
            &[],
            DRAWN_DEPTH_FORMAT,
        )
    });
    let ids = render_pipeline(
        device,
        &ids_module,
        &pipeline_layout(device, "ids", &[&view_layout]),
        ("vs_main", "fs_main"),
        &[Some(wgpu::ColorTargetState {
            format: ID_FORMAT,
            blend: None,
            write_mask: wgpu::ColorWrites::ALL,
        })],
        DEPTH_FORMAT,
    );
    let count = |entry| compute_pipeline(device, &count_module, entry, &count_layout, 0, &[]);
    FixedFunction {
        ids,
        count_runs: count("count_runs"),
        count_pixels: count("count_pixels"),
        count_drawn,
        drawn_layout,
        view_layout,
        count_layout,
    }
}

/// The compute kernel by rank: its raster passes (per facet, per cell) and its counting pass.
struct ByRank {
    raster_ranks: wgpu::ComputePipeline,
    raster_cells: wgpu::ComputePipeline,
    count_ranks: wgpu::ComputePipeline,
    raster_layout: wgpu::BindGroupLayout,
    count_ranks_layout: wgpu::BindGroupLayout,
}

fn by_rank(device: &wgpu::Device) -> ByRank {
    let c = wgpu::ShaderStages::COMPUTE;
    let ranks_module = module(
        device,
        "compute_ranks.wgsl",
        &shaders::after(shaders::GRID_CELLS, shaders::COMPUTE_RANKS),
    );
    // The raster pass by rank: view, order, keys, counts, and the snapped corners.
    let raster_layout = layout(
        device,
        "raster",
        &[
            uniform(0, c),
            uniform(1, c),
            storage(3, c),
            storage(4, c),
            snapped_texture(7),
        ],
    );
    let count_ranks_layout = layout(
        device,
        "count ranks",
        &[uniform(0, c), storage(4, c), storage_read(5)],
    );
    let pass = |entry, group| compute_pipeline(device, &ranks_module, entry, group, 0, &[]);
    ByRank {
        raster_ranks: pass("raster_ranks", &raster_layout),
        raster_cells: pass("raster_cells", &raster_layout),
        count_ranks: pass("count_ranks", &count_ranks_layout),
        raster_layout,
        count_ranks_layout,
    }
}

/// The snapping of a direction's corners (vertices and cell centres, and a periodic grid's
/// wrapped column and row): view, heights, axes; it draws the snapped corners.
fn snapping(
    device: &wgpu::Device,
) -> (
    [wgpu::RenderPipeline; 2],
    wgpu::RenderPipeline,
    wgpu::BindGroupLayout,
) {
    let f = wgpu::ShaderStages::FRAGMENT;
    let snap_module = module(
        device,
        "snap_corners.wgsl",
        &shaders::after(shaders::GRID_CELLS, shaders::SNAP_CORNERS),
    );
    let snap_layout = layout(
        device,
        "snap corners",
        &[uniform(0, f), float_texture(2, f), float_texture(6, f)],
    );
    let snap = ["snap_corners", "snap_centres"]
        .map(|entry| snap_pipeline(device, &snap_module, &snap_layout, entry));
    let wrapped = snap_pipeline(device, &snap_module, &snap_layout, "snap_wrapped");
    (snap, wrapped, snap_layout)
}

/// The compute kernel in strips, and the sum of a batch's directions; made only where the
/// device has immediates and texture clears.
struct InStrips {
    raster_strips: Option<[[wgpu::ComputePipeline; 2]; 2]>,
    strips_layout: wgpu::BindGroupLayout,
    sum_taken: Option<wgpu::ComputePipeline>,
    sum_layout: wgpu::BindGroupLayout,
}

fn in_strips(device: &wgpu::Device) -> InStrips {
    let c = wgpu::ShaderStages::COMPUTE;
    let strips_module = module(
        device,
        "compute_strips.wgsl",
        &shaders::after(shaders::GRID_CELLS, shaders::COMPUTE_STRIPS),
    );
    // View, order, its image (a storage texture), counts, snapped corners.
    let strips_layout = layout(
        device,
        "raster strips",
        &[
            uniform(0, c),
            uniform(1, c),
            image_texture(3),
            storage(4, c),
            snapped_texture(7),
        ],
    );
    let sum_layout = layout(
        device,
        "sum taken",
        &[image_texture(0), storage(1, c), storage_read(2)],
    );
    let features = device
        .features()
        .contains(wgpu::Features::IMMEDIATES | wgpu::Features::CLEAR_TEXTURE)
        && device.limits().max_immediate_size >= 32;
    // Its chunk of lines and its copy come as immediates (push constants), which cost nothing
    // a dispatch where rebinding a uniform costs milliseconds on lavapipe (`docs/design.md`,
    // "Rebinding costs 8 ms a dispatch"). The facets a cell are a constant of the pipeline, so
    // that two-facet cells do not run the code of the other two (llvmpipe runs both sides of
    // every branch, see the shader), and so is the counts' layout: `[four facets][wide]`.
    let raster_strips = features.then(|| {
        [2.0, 4.0].map(|slots| {
            [0.0, 1.0].map(|wide| {
                compute_pipeline(
                    device,
                    &strips_module,
                    "raster_strips",
                    &strips_layout,
                    32,
                    &[("SLOTS", slots), ("WIDE", wide)],
                )
            })
        })
    });
    let sum_taken = features.then(|| {
        let m = module(device, "sum_taken.wgsl", shaders::SUM_TAKEN);
        compute_pipeline(device, &m, "sum_taken", &sum_layout, 16, &[])
    });
    InStrips {
        raster_strips,
        strips_layout,
        sum_taken,
        sum_layout,
    }
}

/// The ID pass (`vs_main`, `fs_main`, the ID target) or counting as drawn (`vs_first`,
/// `fs_count`, no target): counter-clockwise on screen ⇔ n·ω > 0, so back faces are culled as
/// in the oracle; a fragment passes where its depth is below the pixel's (test Less): the
/// nearest wins, or with one depth for all, the first.
fn render_pipeline(
    device: &wgpu::Device,
    module: &wgpu::ShaderModule,
    pl: &wgpu::PipelineLayout,
    (vertex, fragment): (&str, &str),
    targets: &[Option<wgpu::ColorTargetState>],
    depth: wgpu::TextureFormat,
) -> wgpu::RenderPipeline {
    let vertex_layouts = [
        Some(wgpu::VertexBufferLayout {
            array_stride: std::mem::size_of::<Vertex>() as u64,
            step_mode: wgpu::VertexStepMode::Vertex,
            attributes: &wgpu::vertex_attr_array![0 => Float32x3],
        }),
        Some(wgpu::VertexBufferLayout {
            array_stride: std::mem::size_of::<Instance>() as u64,
            step_mode: wgpu::VertexStepMode::Instance,
            attributes: &wgpu::vertex_attr_array![2 => Float32x2, 3 => Uint32],
        }),
    ];
    device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
        label: Some(fragment),
        layout: Some(pl),
        vertex: wgpu::VertexState {
            module,
            entry_point: Some(vertex),
            compilation_options: Default::default(),
            buffers: &vertex_layouts,
        },
        primitive: wgpu::PrimitiveState {
            topology: wgpu::PrimitiveTopology::TriangleList,
            front_face: wgpu::FrontFace::Ccw,
            cull_mode: Some(wgpu::Face::Back),
            ..Default::default()
        },
        depth_stencil: Some(wgpu::DepthStencilState {
            format: depth,
            depth_write_enabled: Some(true),
            depth_compare: Some(wgpu::CompareFunction::Less),
            stencil: Default::default(),
            bias: Default::default(),
        }),
        multisample: Default::default(),
        fragment: Some(wgpu::FragmentState {
            module,
            entry_point: Some(fragment),
            compilation_options: Default::default(),
            targets,
        }),
        multiview_mask: None,
        cache: None,
    })
}

/// The snapping (`cover`, then `fragment`): a triangle over a layer of the snapped texture,
/// a fragment per texel, written as it comes (no depth, no blending). A fragment shader, not a
/// compute one: llvmpipe writes a render target a whole quad of pixels at once, where a compute
/// shader's texel stores are a loop over the SIMD lanes.
fn snap_pipeline(
    device: &wgpu::Device,
    module: &wgpu::ShaderModule,
    layout: &wgpu::BindGroupLayout,
    fragment: &str,
) -> wgpu::RenderPipeline {
    device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
        label: Some(fragment),
        layout: Some(&pipeline_layout(device, fragment, &[layout])),
        vertex: wgpu::VertexState {
            module,
            entry_point: Some("cover"),
            compilation_options: Default::default(),
            buffers: &[],
        },
        primitive: Default::default(),
        depth_stencil: None,
        multisample: Default::default(),
        fragment: Some(wgpu::FragmentState {
            module,
            entry_point: Some(fragment),
            compilation_options: Default::default(),
            targets: &[Some(SNAPPED_FORMAT.into())],
        }),
        multiview_mask: None,
        cache: None,
    })
}

/// A bind group of one layout whose binding 0 is a whole buffer.
pub fn buffer_group(
    device: &wgpu::Device,
    label: &str,
    layout: &wgpu::BindGroupLayout,
    buffer: &wgpu::Buffer,
) -> wgpu::BindGroup {
    device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some(label),
        layout,
        entries: &[wgpu::BindGroupEntry {
            binding: 0,
            resource: buffer.as_entire_binding(),
        }],
    })
}

fn layout(
    device: &wgpu::Device,
    label: &str,
    entries: &[wgpu::BindGroupLayoutEntry],
) -> wgpu::BindGroupLayout {
    device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
        label: Some(label),
        entries,
    })
}

fn pipeline_layout(
    device: &wgpu::Device,
    label: &str,
    groups: &[&wgpu::BindGroupLayout],
) -> wgpu::PipelineLayout {
    let groups: Vec<Option<&wgpu::BindGroupLayout>> = groups.iter().map(|g| Some(*g)).collect();
    device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
        label: Some(label),
        bind_group_layouts: &groups,
        immediate_size: 0,
    })
}

fn buffer_entry(
    binding: u32,
    visibility: wgpu::ShaderStages,
    ty: wgpu::BufferBindingType,
) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility,
        ty: wgpu::BindingType::Buffer {
            ty,
            has_dynamic_offset: false,
            min_binding_size: None,
        },
        count: None,
    }
}

fn uniform(binding: u32, visibility: wgpu::ShaderStages) -> wgpu::BindGroupLayoutEntry {
    buffer_entry(binding, visibility, wgpu::BufferBindingType::Uniform)
}

fn storage(binding: u32, visibility: wgpu::ShaderStages) -> wgpu::BindGroupLayoutEntry {
    buffer_entry(
        binding,
        visibility,
        wgpu::BufferBindingType::Storage { read_only: false },
    )
}

fn storage_read(binding: u32) -> wgpu::BindGroupLayoutEntry {
    buffer_entry(
        binding,
        wgpu::ShaderStages::COMPUTE,
        wgpu::BufferBindingType::Storage { read_only: true },
    )
}

/// The snapped corners of a grid (`SNAPPED_FORMAT`, layer 0 the vertices, layer 1 the cell
/// centres), read by the kernels.
fn snapped_texture(binding: u32) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility: wgpu::ShaderStages::COMPUTE,
        ty: wgpu::BindingType::Texture {
            sample_type: wgpu::TextureSampleType::Sint,
            view_dimension: wgpu::TextureViewDimension::D2Array,
            multisampled: false,
        },
        count: None,
    }
}

/// The grid's heights and axes (`r32float`, 2D arrays), read by the snapping.
fn float_texture(binding: u32, visibility: wgpu::ShaderStages) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility,
        ty: wgpu::BindingType::Texture {
            sample_type: wgpu::TextureSampleType::Float { filterable: false },
            view_dimension: wgpu::TextureViewDimension::D2Array,
            multisampled: false,
        },
        count: None,
    }
}

/// The strips kernel's image (`IMAGE_FORMAT`), read and written by the kernel.
fn image_texture(binding: u32) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility: wgpu::ShaderStages::COMPUTE,
        ty: wgpu::BindingType::StorageTexture {
            access: wgpu::StorageTextureAccess::ReadWrite,
            format: IMAGE_FORMAT,
            view_dimension: wgpu::TextureViewDimension::D2,
        },
        count: None,
    }
}

fn uint_texture(binding: u32) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility: wgpu::ShaderStages::COMPUTE,
        ty: wgpu::BindingType::Texture {
            sample_type: wgpu::TextureSampleType::Uint,
            view_dimension: wgpu::TextureViewDimension::D2,
            multisampled: false,
        },
        count: None,
    }
}
