// Rasterizing a grid heightfield in a compute shader, for small facets: one invocation per
// cell with two facets a cell (`raster_cells`), one per facet with four (`raster_ranks`); no
// vertex or index buffer, no fixed-function pipeline (src/raster/compute/ranks.rs,
// `CountMode::Compute`).
//
// The facets come in the front-to-back order of src/raster/order.rs, and the shader walks it
// itself: the facet at rank k and its corners follow from the grid's layout (`Order`), as
// `DirectionOrder::facet` and `GridOrder::corners` compute them. Where a facet hidden at a
// pixel is always ranked after the one hiding it, the nearest facet at a pixel is the one of
// lowest rank, so each pixel keeps the largest key `~rank` (0 = nothing drawn) by one
// `atomicMax`, in whatever order the invocations run; no depth is needed.
//
// Coverage is grid_cells.wgsl's (compiled before this file): exact, under the top-left rule,
// from the corners that snap_corners.wgsl snapped for this direction.
// Edge functions are evaluated relative to a corner, within a box under 64 pixels on a side (a
// cell's box, for `raster_cells`); a larger facet, or one so far off the image that its
// corners might not fit an i32, is not drawn but flagged in `counts[0]` (`TOO_LARGE`), and the
// direction is then drawn by the fixed-function pipeline instead.
//
// `count_ranks` then adds up each row's runs of equal keys, one atomic per run, into
// `counts[rank + 1]`; counts larger than one binding are bound in parts, one pass over the
// image each, each counting only the ranks of its part (the raster pass binds the first,
// for `counts[0]`).

// The top bit of `counts[0]`: a facet too large to draw here (its low bits: the check's count).
const TOO_LARGE: u32 = 0x80000000u;

struct Params {
    view: View,
    // The part of the counts bound (a mesh's counts may exceed one binding): its first id and
    // its length.
    part: vec4<u32>,
}

@group(0) @binding(0) var<uniform> prm: Params;
@group(0) @binding(3) var<storage, read_write> keys: array<atomic<u32>>;
@group(0) @binding(4) var<storage, read_write> counts: array<atomic<u32>>;

// Invocation (x, y) draws the x-th facet of the y-th row of cells in the walk, whose rank is
// y·(facets per row) + x, as `DirectionOrder::facet` numbers them: with 2 or 4 facets a cell,
// the cell and slot are a shift and a mask away (integer division is slow on a CPU device).
@compute @workgroup_size(64, 1, 1)
fn raster_ranks(@builtin(global_invocation_id) gid: vec3<u32>) {
    let per_row = order.grid.x * order.grid.z;
    if (gid.x >= per_row || gid.y >= order.grid.y) {
        return;
    }
    let k = gid.y * per_row + gid.x;
    var i = gid.x >> (order.grid.z >> 1u);
    var j = gid.y;
    if ((order.grid.w & 1u) != 0u) {
        i = order.grid.x - 1u - i;
    }
    if ((order.grid.w & 2u) != 0u) {
        j = order.grid.y - 1u - j;
    }
    let codes = order.pattern[order.within[gid.x & (order.grid.z - 1u)]];
    let a = at(i, j, codes.x);
    let b = at(i, j, codes.y);
    let c = at(i, j, codes.z);
    let e = edges(a, b, c, a);
    if (too_large(e.lo, e.hi)) {
        atomicOr(&counts[0], TOO_LARGE);
        return;
    }
    if (!e.front) {
        return;
    }
    // The pixels whose samples (`sample_x`, `sample_y`) may lie within the box (each in its
    // pixel), clamped to the image.
    let bits = prm.view.size.w;
    let y0 = max(e.lo.y >> bits, 0);
    let y1 = min(e.hi.y >> bits, i32(prm.view.size.y) - 1);
    let key = 0xffffffffu - k;
    for (var y = y0; y <= y1; y = y + 1) {
        let x0 = max(first_sample(e.lo.x, y, bits), 0);
        let x1 = min(last_sample(e.hi.x, y, bits), i32(prm.view.size.x) - 1);
        for (var x = x0; x <= x1; x = x + 1) {
            let qx = sample_x(x, y, bits) - a.x;
            let qy = sample_y(x, y, bits) - a.y;
            if (all(e.nx * qx + e.ny * qy >= e.d)) {
                atomicMax(&keys[u32(y) * prm.view.size.z + u32(x)], key);
            }
        }
    }
}

// Two facets a cell (the `anti` and `main` splits): invocation (x, y) draws the x-th cell of
// the y-th row of cells in the walk, its four corners fetched once and its pixels visited once;
// at each, the cell's first facet in drawing order that takes it (the nearer, where both do)
// is the cell's candidate.
@compute @workgroup_size(64, 1, 1)
fn raster_cells(@builtin(global_invocation_id) gid: vec3<u32>) {
    let cx = order.grid.x;
    if (gid.x >= cx || gid.y >= order.grid.y) {
        return;
    }
    let first = (gid.y * cx + gid.x) * 2u;
    var i = gid.x;
    var j = gid.y;
    if ((order.grid.w & 1u) != 0u) {
        i = cx - 1u - i;
    }
    if ((order.grid.w & 2u) != 0u) {
        j = order.grid.y - 1u - j;
    }
    let p0 = at(i, j, 0u);
    let p1 = at(i, j, 1u);
    let p2 = at(i, j, 2u);
    let p3 = at(i, j, 3u);
    let ca = order.pattern[order.within[0]];
    let cb = order.pattern[order.within[1]];
    let ea = edges(pick(ca.x, p0, p1, p2, p3, p0), pick(ca.y, p0, p1, p2, p3, p0), pick(ca.z, p0, p1, p2, p3, p0), p0);
    let eb = edges(pick(cb.x, p0, p1, p2, p3, p0), pick(cb.y, p0, p1, p2, p3, p0), pick(cb.z, p0, p1, p2, p3, p0), p0);
    // The size check comes first: past it, the orientations' products may wrap, and a
    // front-facing facet could pass for a culled one.
    let lo = min(min(p0, p1), min(p2, p3));
    let hi = max(max(p0, p1), max(p2, p3));
    if (too_large(lo, hi)) {
        atomicOr(&counts[0], TOO_LARGE);
        return;
    }
    if (!ea.front && !eb.front) {
        return;
    }
    // The pixels of the front-facing facets' box (within the cell's, which bounds the
    // products).
    let fb = front_box(ea, eb);
    let flo = fb.xy;
    let fhi = fb.zw;
    let bits = prm.view.size.w;
    let y0 = max(flo.y >> bits, 0);
    let y1 = min(fhi.y >> bits, i32(prm.view.size.y) - 1);
    let ka = 0xffffffffu - first;
    let kb = ka - 1u;
    for (var y = y0; y <= y1; y = y + 1) {
        let x0 = max(first_sample(flo.x, y, bits), 0);
        let x1 = min(last_sample(fhi.x, y, bits), i32(prm.view.size.x) - 1);
        for (var x = x0; x <= x1; x = x + 1) {
            let qx = sample_x(x, y, bits) - p0.x;
            let qy = sample_y(x, y, bits) - p0.y;
            let at = u32(y) * prm.view.size.z + u32(x);
            if (ea.front && all(ea.nx * qx + ea.ny * qy >= ea.d)) {
                atomicMax(&keys[at], ka);
            } else if (eb.front && all(eb.nx * qx + eb.ny * qy >= eb.d)) {
                atomicMax(&keys[at], kb);
            }
        }
    }
}

// Quads of four keys per invocation of `count_ranks`, along one row.
const CHUNK: u32 = 16u;

@group(0) @binding(5) var<storage, read> drawn: array<vec4<u32>>;

// The check: each pass over the part holding rank 0 also counts the image's covered pixels
// (key ≠ 0), key by key and apart from the runs, into the low bits of `counts[0]` (an image
// has fewer than 2^31 pixels); its top bit is the flag `TOO_LARGE`. The host holds the sum of
// the counts against it.
var<workgroup> covered_here: atomic<u32>;

fn tally(covered: u32, local: u32) {
    if (covered != 0u) {
        atomicAdd(&covered_here, covered);
    }
    workgroupBarrier();
    if (local == 0u && prm.part.x == 0u) {
        let all = atomicLoad(&covered_here);
        if (all != 0u) {
            atomicAdd(&counts[0], all);
        }
    }
}

fn add(key: u32, n: u32) {
    let id = 0xffffffffu - key + 1u;
    if (key != 0u && id >= prm.part.x && id - prm.part.x < prm.part.y) {
        atomicAdd(&counts[id - prm.part.x], n);
    }
}

// Runs of equal keys along a row, read four at a time (the padding past the image's width
// holds 0, nothing drawn).
@compute @workgroup_size(64, 1, 1)
fn count_ranks(
    @builtin(global_invocation_id) gid: vec3<u32>,
    @builtin(local_invocation_index) local: u32,
) {
    let quads = prm.view.size.z / 4u;
    let y = gid.y;
    let q0 = gid.x * CHUNK;
    var covered = 0u;
    if (y < prm.view.size.y && q0 < quads) {
        let q1 = min(q0 + CHUNK, quads);
        let row = y * quads;
        var current = drawn[row + q0].x;
        var run = 0u;
        for (var q = q0; q < q1; q = q + 1u) {
            let k = drawn[row + q];
            covered = covered + dot(select(vec4<u32>(0u), vec4<u32>(1u), k != vec4<u32>(0u)), vec4<u32>(1u));
            for (var m = 0u; m < 4u; m = m + 1u) {
                let key = k[m];
                if (key == current) {
                    run = run + 1u;
                } else {
                    add(current, run);
                    current = key;
                    run = 1u;
                }
            }
        }
        add(current, run);
    }
    tally(covered, local);
}
