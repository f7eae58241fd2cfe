// Snapping a grid's vertices and cell centres to the pixel grid, once per direction, for both
// compute kernels; compiled after grid_cells.wgsl (its View).
//
// Coverage is decided in exact integer arithmetic: a corner's pixel position (f32, from the
// view's affine map) is rounded to 1/256 pixel, as a rasterizer's subpixel snapping does.
// Here each vertex is loaded and snapped once, and the kernels fetch it as one texel
// (grid_cells.wgsl, `at`). Before, each cell loaded and snapped its own corners, in every
// strip that met it: on llvmpipe a storage-buffer load is a loop over the SIMD lanes, and a
// corner took three (its x, y and height).
//
// The snapping draws: a triangle over each layer of the snapped texture, a fragment per texel
// (`Snap::record`). llvmpipe writes a render target a quad of pixels at once; a compute
// shader's texel stores were a loop over the SIMD lanes.

@group(0) @binding(0) var<uniform> view: View;
// Per grid vertex its height (layer 0) and per cell its centre's (layer 1, where cells have
// one); per grid column its x (layer 0), per grid row its y (1), and (the centre split) per
// column and row of cells their centres' x and y (2, 3): all relative to the mesh centre, as
// f32 (src/raster/compute/mod.rs, `ComputeRaster::new`). Textures, not storage buffers: on
// llvmpipe a texel fetch is one gather, a storage-buffer load a loop over the SIMD lanes.
@group(0) @binding(2) var heights: texture_2d_array<f32>;
@group(0) @binding(6) var axes: texture_2d_array<f32>;

fn axis(n: u32, layer: u32) -> f32 {
    return textureLoad(axes, vec2<u32>(n, 0u), layer, 0).r;
}

// The position of grid vertex (i, j), or of cell (i, j)'s centre.
fn corner(i: u32, j: u32, centre: bool) -> vec4<f32> {
    let k = select(0u, 2u, centre);
    let h = textureLoad(heights, vec2<u32>(i, j), select(0u, 1u, centre), 0).r;
    return vec4<f32>(axis(i, k), axis(j, k + 1u), h, 1.0);
}

// A position on the pixel grid (x right, y down), in subpixels (1/256 pixel unless the view
// says fewer, `View.size.w`), within ±2^30 (a corner
// that far off is too large to draw either way, grid_cells.wgsl's `too_large`).
fn snapped_at(p: vec4<f32>) -> vec2<i32> {
    let hw = f32(view.size.x) * 0.5;
    let hh = f32(view.size.y) * 0.5;
    let x = dot(view.row_x, p) * hw + hw;
    let y = hh - dot(view.row_y, p) * hh;
    let far = 1073741824.0;
    let unit = f32(1u << view.size.w);
    return vec2<i32>(i32(clamp(round(x * unit), -far, far)), i32(clamp(round(y * unit), -far, far)));
}

// The snapped position of a vertex or centre, or `MISSING` where its height is not a number
// (a missing point, src/raster/gaps.rs; the test reads the bits: an exponent of all ones).
fn snap(p: vec4<f32>) -> vec2<i32> {
    let gone = (bitcast<u32>(p.z) & 0x7f800000u) == 0x7f800000u;
    return select(snapped_at(p), vec2<i32>(MISSING), gone);
}

// A triangle over the whole target (a layer of the snapped texture, one texel per vertex or
// cell): one fragment per texel, at its centre.
@vertex
fn cover(@builtin(vertex_index) k: u32) -> @builtin(position) vec4<f32> {
    return vec4<f32>(f32((k & 1u) * 4u) - 1.0, f32((k >> 1u) * 4u) - 1.0, 0.0, 1.0);
}

@fragment
fn snap_corners(@builtin(position) p: vec4<f32>) -> @location(0) vec4<i32> {
    return vec4<i32>(snap(corner(u32(p.x), u32(p.y), false)), 0, 0);
}

@fragment
fn snap_centres(@builtin(position) p: vec4<f32>) -> @location(0) vec4<i32> {
    return vec4<i32>(snap(corner(u32(p.x), u32(p.y), true)), 0, 0);
}

// A periodic grid's last column and row, drawn over them after `snap_corners`: the first
// column's and row's vertices snapped, moved by one period on the pixel grid (`view.wrap`), so
// that every vertex of the surface and of its copies (each moved by whole periods,
// compute_strips.wgsl) is one point of one lattice: the copies meet the surface and each other
// without a gap or an overlap.
@fragment
fn snap_wrapped(@builtin(position) p: vec4<f32>) -> @location(0) vec4<i32> {
    let last = textureDimensions(heights).xy - vec2<u32>(1u);
    let v = vec2<u32>(p.xy);
    let wrap = v == last;
    let first = select(v, vec2<u32>(0u), wrap);
    let moved = select(vec2<i32>(0), view.wrap.xy, wrap.x) + select(vec2<i32>(0), view.wrap.zw, wrap.y);
    return vec4<i32>(snapped_at(corner(first.x, first.y, false)) + moved, 0, 0);
}
