// Snapping a grid's vertices and cell centres to the pixel grid, once per direction, for both
// compute kernels; compiled after grid_cells.wgsl (its View and Order).
//
// Coverage is decided in exact integer arithmetic: a corner's pixel position (f32, from the
// view's affine map) is rounded to 1/256 pixel, as a rasterizer's subpixel snapping does.
// Here each vertex is loaded and snapped once, and the kernels fetch it as one texel
// (grid_cells.wgsl, `at`). Before, each cell loaded and snapped its own corners, in every
// strip that met it: on llvmpipe a storage-buffer load is a loop over the SIMD lanes, and a
// corner took three (its x, y and height).

@group(0) @binding(0) var<uniform> view: View;
// Per mesh vertex its height; per grid column its x and per grid row its y, then (the centre
// split) per column and row of cells their centres' x and y: all relative to the mesh centre,
// as f32 (src/raster/compute/mod.rs, `ComputeRaster::new`).
@group(0) @binding(2) var<storage, read> heights: array<f32>;
@group(0) @binding(6) var<storage, read> axes: array<f32>;
// grid_cells.wgsl's `snapped`, written: layer 0 the vertices, layer 1 the centres.
@group(0) @binding(9) var out: texture_storage_2d_array<rg32sint, write>;

// The position of corner code c of cell (i, j), the mesh vertex `GridOrder::corners` names.
fn corner(i: u32, j: u32, c: u32) -> vec4<f32> {
    let nx = order.grid.x + 1u;
    let ny = order.grid.y + 1u;
    if (c == 4u) {
        let v = nx * ny + j * order.grid.x + i;
        let x = axes[nx + ny + i];
        let y = axes[nx + ny + order.grid.x + j];
        return vec4<f32>(x, y, heights[v], 1.0);
    }
    let ii = i + select(0u, 1u, c == 1u || c == 2u);
    let jj = j + select(0u, 1u, c >= 2u);
    return vec4<f32>(axes[ii], axes[nx + jj], heights[jj * nx + ii], 1.0);
}

// A position on the pixel grid (x right, y down), in 1/256 pixel.
fn snapped_at(p: vec4<f32>) -> vec2<i32> {
    let hw = f32(view.size.x) * 0.5;
    let hh = f32(view.size.y) * 0.5;
    let x = dot(view.row_x, p) * hw + hw;
    let y = hh - dot(view.row_y, p) * hh;
    return vec2<i32>(i32(round(x * 256.0)), i32(round(y * 256.0)));
}

@compute @workgroup_size(8, 8, 1)
fn snap_corners(@builtin(global_invocation_id) gid: vec3<u32>) {
    if (gid.x <= order.grid.x && gid.y <= order.grid.y) {
        textureStore(out, gid.xy, 0u, vec4<i32>(snapped_at(corner(gid.x, gid.y, 0u)), 0, 0));
    }
}

@compute @workgroup_size(8, 8, 1)
fn snap_centres(@builtin(global_invocation_id) gid: vec3<u32>) {
    if (gid.x < order.grid.x && gid.y < order.grid.y) {
        textureStore(out, gid.xy, 1u, vec4<i32>(snapped_at(corner(gid.x, gid.y, 4u)), 0, 0));
    }
}
