// Per-facet pixel counts from the ID buffer, run-length encoded: each invocation walks CHUNK
// pixels of one row and adds each run of equal ids with one atomic, instead of one atomic per
// pixel. Id 0 (nothing counted) is skipped; counts[id] accumulates across tiles.
//
// The counts of a large mesh exceed one storage binding: they are split into parts of
// `part.y` ids starting at id `part.x`, one binding (and one pass over the image) each; a pass
// counts only the ids of its part.
//
// The check (`docs/design.md`, "Coarse cells: the counts that wrapped"): each pass over the
// part holding id 0 also counts the image's covered pixels (id ≠ 0), pixel by pixel and apart
// from the runs, into `counts[0]`, which no facet's count uses. The host then holds the sum of
// the counts against it.

const CHUNK: u32 = 64u;

@group(0) @binding(0) var ids: texture_2d<u32>;
@group(0) @binding(1) var<storage, read_write> counts: array<atomic<u32>>;
@group(0) @binding(2) var<uniform> part: vec4<u32>;

fn add(id: u32, n: u32) {
    if (id != 0u && id >= part.x && id - part.x < part.y) {
        atomicAdd(&counts[id - part.x], n);
    }
}

// The covered pixels of a workgroup, summed there and added to `counts[0]` once. Called from
// uniform control flow (it holds a barrier).
var<workgroup> covered_here: atomic<u32>;

fn tally(covered: u32, local: u32) {
    if (covered != 0u) {
        atomicAdd(&covered_here, covered);
    }
    workgroupBarrier();
    if (local == 0u && part.x == 0u) {
        let all = atomicLoad(&covered_here);
        if (all != 0u) {
            atomicAdd(&counts[0], all);
        }
    }
}

@compute @workgroup_size(64, 1, 1)
fn count_runs(
    @builtin(global_invocation_id) gid: vec3<u32>,
    @builtin(local_invocation_index) local: u32,
) {
    let size = textureDimensions(ids);
    let y = gid.y;
    let x0 = gid.x * CHUNK;
    var covered = 0u;
    if (y < size.y && x0 < size.x) {
        let x1 = min(x0 + CHUNK, size.x);
        var current = textureLoad(ids, vec2<u32>(x0, y), 0).r;
        var run = 1u;
        covered = select(0u, 1u, current != 0u);
        for (var x = x0 + 1u; x < x1; x = x + 1u) {
            let id = textureLoad(ids, vec2<u32>(x, y), 0).r;
            covered = covered + select(0u, 1u, id != 0u);
            if (id == current) {
                run = run + 1u;
            } else {
                add(current, run);
                current = id;
                run = 1u;
            }
        }
        add(current, run);
    }
    tally(covered, local);
}

// The alternative measured against `count_runs`: one atomic per pixel.
@compute @workgroup_size(64, 1, 1)
fn count_pixels(
    @builtin(global_invocation_id) gid: vec3<u32>,
    @builtin(local_invocation_index) local: u32,
) {
    let size = textureDimensions(ids);
    var covered = 0u;
    if (gid.x < size.x && gid.y < size.y) {
        let id = textureLoad(ids, vec2<u32>(gid.x, gid.y), 0).r;
        add(id, 1u);
        covered = select(0u, 1u, id != 0u);
    }
    tally(covered, local);
}
