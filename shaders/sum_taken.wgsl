// A direction's visible pixels, summed on the GPU from the image of the strips
// (compute_strips.wgsl: a bit a pixel taken, a texel per strip and row), so that a sweep reads
// back two words a direction instead of two bytes a facet, and several directions go in one
// submission (src/raster/compute/strips.rs, `totals_in_strips`). A pixel is taken by the one
// facet that counts it, so where the direction was drawn in full (its flags, `counts[0]`, are
// 0) the bits are the sum of the counts; and every facet of a surface drawn in strips is
// counted (a finite patch). The image is a texel per 32 pixels where the counts are a word
// per two facets, and a texel load is one gather on llvmpipe where a storage-buffer load is a
// loop over the SIMD lanes.
//
// totals[2k] receives the flags of the direction in slot k, totals[2k + 1] its pixels. An
// image of strips holds under 2^32 pixels (at most 32768 × the texture limit), so the sum
// does not wrap.

@group(0) @binding(0) var taken: texture_storage_2d<r32uint, read_write>;
@group(0) @binding(1) var<storage, read_write> totals: array<atomic<u32>>;
@group(0) @binding(2) var<storage, read> counts: array<u32>;
// x: the direction's slot k; y, z: the image's strips and rows.
var<immediate> image: vec4<u32>;

// One invocation per row of the image: at most 1024 texels (llvmpipe ends an invocation's
// loops after 65535 iterations).
@compute @workgroup_size(64)
fn sum_taken(@builtin(global_invocation_id) id: vec3<u32>) {
    let row = id.x;
    var s = 0u;
    if (row < image.z) {
        for (var x = 0u; x < image.y; x += 1u) {
            s += countOneBits(textureLoad(taken, vec2<u32>(x, row)).r);
        }
    }
    if (s != 0u) {
        atomicAdd(&totals[2u * image.x + 1u], s);
    }
    if (row == 0u) {
        atomicStore(&totals[2u * image.x], counts[0]);
    }
}
