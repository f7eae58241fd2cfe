// Counting as drawn, with no ID buffer: appended to ids.wgsl (its vertex stage and VertexOut).
// When the facets come front to back (src/raster/order.rs), the depth test, made before this
// shader runs, lets through only the first, nearest fragment of each pixel, and that fragment
// adds one to its facet's count: counts[id] with id = facet + 1; id 0 (a periodic copy, which
// only occludes) counts nothing.

@group(1) @binding(0) var<storage, read_write> counts: array<atomic<u32>>;

@fragment
@early_depth_test(force)
fn fs_count(v: VertexOut) {
    if (v.id != 0u) {
        atomicAdd(&counts[v.id], 1u);
    }
}
