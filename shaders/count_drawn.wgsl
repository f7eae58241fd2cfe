// Counting as drawn, with no ID buffer: appended to ids.wgsl (its vertex stage and VertexOut).
// Every fragment gets one depth, so the depth test (Less, made before this shader runs) lets
// through the first fragment of each pixel and no other: each pixel counts once. When the
// facets come front to back (src/raster/order.rs), every facet that hides another at a pixel
// is drawn before it, so the first facet drawn over a pixel is the nearest there. That
// fragment adds one to its facet's count: counts[id] with id = facet + 1; id 0 (a periodic
// copy, which only occludes) counts nothing.

@vertex
fn vs_first(v: VertexIn) -> VertexOut {
    var out = project(v);
    out.clip.z = 0.5 * out.clip.w;
    return out;
}

@group(1) @binding(0) var<storage, read_write> counts: array<atomic<u32>>;

@fragment
@early_depth_test(force)
fn fs_count(v: VertexOut) {
    if (v.id != 0u) {
        atomicAdd(&counts[v.id], 1u);
    }
}
