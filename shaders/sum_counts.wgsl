// A direction's visible pixels, summed on the GPU from the counts of the strips
// (compute_strips.wgsl: `counts[0]` its flags, then two facets' pixels a word, 16 bits each),
// so that a sweep reads back two words a direction instead of two bytes a facet, and several
// directions go in one submission (src/raster/compute/strips.rs, `record_total`). Every facet
// of a surface drawn in strips is counted (a finite patch), so the sum over all facets is the
// sum over the counted ones.
//
// totals[2k] receives the flags of the direction in slot k, totals[2k + 1] its pixels. A
// pixel belongs to one facet and an image of strips holds under 2^32 pixels (at most 32768 ×
// the texture limit), so the sum does not wrap.

@group(0) @binding(0) var<storage, read> counts: array<u32>;
@group(0) @binding(1) var<storage, read_write> totals: array<atomic<u32>>;
// x: the direction's slot k.
var<immediate> slot: vec4<u32>;

// Words an invocation sums: far below llvmpipe's 65535 loop iterations an invocation.
const PER: u32 = 256u;

@compute @workgroup_size(64)
fn sum_counts(@builtin(global_invocation_id) id: vec3<u32>) {
    let n = arrayLength(&counts);
    let first = 1u + id.x * PER;
    let last = min(first + PER, n);
    var s = 0u;
    for (var i = first; i < last; i += 1u) {
        let w = counts[i];
        s += (w & 0xffffu) + (w >> 16u);
    }
    if (s != 0u) {
        atomicAdd(&totals[2u * slot.x + 1u], s);
    }
    if (id.x == 0u) {
        atomicStore(&totals[2u * slot.x], counts[0]);
    }
}
