// The check of counting as drawn (count_drawn.wgsl; src/raster/rasterizer/check.rs): the
// pixels its depth target took, counted from the target apart from the fragments' counts.
// Every fragment of that pass has the one depth 0.5 and the target is cleared to 1, so a
// texel below 1 is a pixel some facet took. Each invocation reads CHUNK texels of one row;
// a workgroup sums its texels and adds them to `covered[0]` (the counts' entry 0, which no
// facet uses) once.

const CHUNK: u32 = 64u;

@group(0) @binding(0) var depth: texture_depth_2d;
@group(0) @binding(1) var<storage, read_write> covered: array<atomic<u32>>;

var<workgroup> covered_here: atomic<u32>;

@compute @workgroup_size(64, 1, 1)
fn count_covered(
    @builtin(global_invocation_id) gid: vec3<u32>,
    @builtin(local_invocation_index) local: u32,
) {
    let size = textureDimensions(depth);
    let x0 = gid.x * CHUNK;
    var n = 0u;
    if (gid.y < size.y && x0 < size.x) {
        let x1 = min(x0 + CHUNK, size.x);
        for (var x = x0; x < x1; x = x + 1u) {
            n = n + select(0u, 1u, textureLoad(depth, vec2<u32>(x, gid.y), 0) < 1.0);
        }
    }
    if (n != 0u) {
        atomicAdd(&covered_here, n);
    }
    workgroupBarrier();
    if (local == 0u) {
        let all = atomicLoad(&covered_here);
        if (all != 0u) {
            atomicAdd(&covered[0], all);
        }
    }
}
