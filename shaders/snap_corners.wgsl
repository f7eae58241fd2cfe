// Snapping a grid's vertices (and cell centres) to the pixel grid, once per direction, for
// compute_strips.wgsl; compiled after grid_cells.wgsl, whose `corner` and `snapped` it uses.
//
// A cell is met by several strips, and each used to load and snap its own corners. On
// llvmpipe a storage-buffer load is a loop over the SIMD lanes, one scalar load each, and a
// corner took three (its x, y and height): most of a cell's set-up. Here each vertex is
// loaded and snapped once, and the strips fetch it as one texel (a texel fetch is one vector
// gather, no loop). The values are the same: the same functions on the same f32 inputs.

@group(0) @binding(0) var<uniform> view: View;
// Per grid vertex (i, j) its snapped position (x, y in 1/256 pixel); per cell (i, j) its
// centre's, where the cells have centres.
@group(0) @binding(7) var out_corners: texture_storage_2d<rg32sint, write>;
@group(0) @binding(8) var out_centres: texture_storage_2d<rg32sint, write>;

@compute @workgroup_size(8, 8, 1)
fn snap_corners(@builtin(global_invocation_id) gid: vec3<u32>) {
    if (gid.x <= order.grid.x && gid.y <= order.grid.y) {
        let p = snapped(corner(gid.x, gid.y, 0u), view);
        textureStore(out_corners, gid.xy, vec4<i32>(p, 0, 0));
    }
}

@compute @workgroup_size(8, 8, 1)
fn snap_centres(@builtin(global_invocation_id) gid: vec3<u32>) {
    if (gid.x < order.grid.x && gid.y < order.grid.y) {
        let p = snapped(corner(gid.x, gid.y, 4u), view);
        textureStore(out_centres, gid.xy, vec4<i32>(p, 0, 0));
    }
}
