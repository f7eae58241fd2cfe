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
// Coverage, in exact integer arithmetic: a corner's pixel position (f32, from the view's affine
// map) is rounded to 1/256 pixel, as a rasterizer's subpixel snapping does; a pixel belongs to a
// facet when its centre lies strictly inside, or on an edge that is a top or a left one (the
// top-left rule): two facets that share an edge never both take, nor both miss, a pixel
// centre on it. Edge functions are evaluated relative to a corner, so with a box under 2^14
// subpixels (64 pixels) on a side (a cell's box, for `raster_cells`) every product stays
// below 2^28 and every sum below 2^30; a larger facet, or one so far off the image that its corners might not fit an i32 (they
// are clamped), is not drawn but counted in `counts[0]`, and the direction is then drawn by
// the fixed-function pipeline instead.
//
// `count_ranks` then adds up each row's runs of equal keys, one atomic per run, into
// `counts[rank + 1]`; counts larger than one binding are bound in parts, one pass over the
// image each, each counting only the ranks of its part (the raster pass binds the first,
// for `counts[0]`).

struct Params {
    // The view's affine map to the tile's NDC x and y (src/raster/view.rs, `View::matrix`).
    row_x: vec4<f32>,
    row_y: vec4<f32>,
    // width, height (pixels), row stride of the keys (a multiple of 4), 0
    size: vec4<u32>,
    // The part of the counts bound (a mesh's counts may exceed one binding): its first id and
    // its length.
    part: vec4<u32>,
}

struct Order {
    // cells along x, cells along y, facets per cell, walk flips (bit 0: x, bit 1: y)
    grid: vec4<u32>,
    // the cell's slots, first drawn first
    within: vec4<u32>,
    // per slot: its corners' codes (0–3 the cell's corners, 4 its centre)
    pattern: array<vec4<u32>, 4>,
}

@group(0) @binding(0) var<uniform> prm: Params;
@group(0) @binding(1) var<uniform> order: Order;
// Per mesh vertex its height; per grid column its x and per grid row its y, then (the centre
// split) per column and row of cells their centres' x and y: all relative to the mesh centre,
// as f32 (src/raster/compute/mod.rs, `ComputeRaster::new`).
@group(0) @binding(2) var<storage, read> heights: array<f32>;
@group(0) @binding(6) var<storage, read> axes: array<f32>;
@group(0) @binding(3) var<storage, read_write> keys: array<atomic<u32>>;
@group(0) @binding(4) var<storage, read_write> counts: array<atomic<u32>>;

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
fn snapped(p: vec4<f32>) -> vec2<i32> {
    let hw = f32(prm.size.x) * 0.5;
    let hh = f32(prm.size.y) * 0.5;
    let x = dot(prm.row_x, p) * hw + hw;
    let y = hh - dot(prm.row_y, p) * hh;
    return vec2<i32>(i32(round(x * 256.0)), i32(round(y * 256.0)));
}

// 0 for a top or left edge (inward normal n, y down), else −1: added to the edge function, it
// turns "≥ 0" into "> 0" on the edges that do not own their pixel centres.
fn owns(n: vec2<i32>) -> i32 {
    return select(-1, 0, n.x > 0 || (n.x == 0 && n.y > 0));
}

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
    let a = snapped(corner(i, j, codes.x));
    var b = snapped(corner(i, j, codes.y));
    var c = snapped(corner(i, j, codes.z));
    let lo = min(a, min(b, c));
    let hi = max(a, max(b, c));
    let far = 1 << 28u;
    let outside = any(lo <= vec2<i32>(-far)) || any(hi >= vec2<i32>(far));
    if (outside || hi.x - lo.x >= 16384 || hi.y - lo.y >= 16384) {
        atomicAdd(&counts[0], 1u);
        return;
    }
    // Counter-clockwise in NDC (n·ω > 0) is clockwise with y down: negative here. Others are
    // culled; the front-facing are turned so that the inside is positive.
    let ab = b - a;
    let ac = c - a;
    if (ab.x * ac.y - ab.y * ac.x >= 0) {
        return;
    }
    let t = b;
    b = c;
    c = t;
    // Pixel centres (x + 1/2, y + 1/2) within the box, clamped to the image.
    let x0 = max((lo.x + 127) >> 8u, 0);
    let y0 = max((lo.y + 127) >> 8u, 0);
    let x1 = min((hi.x - 128) >> 8u, i32(prm.size.x) - 1);
    let y1 = min((hi.y - 128) >> 8u, i32(prm.size.y) - 1);
    let n0 = vec2<i32>(a.y - b.y, b.x - a.x);
    let n1 = vec2<i32>(b.y - c.y, c.x - b.x);
    let n2 = vec2<i32>(c.y - a.y, a.x - c.x);
    let o0 = owns(n0);
    let o1 = owns(n1);
    let o2 = owns(n2);
    let key = 0xffffffffu - k;
    for (var y = y0; y <= y1; y = y + 1) {
        let py = y * 256 + 128;
        for (var x = x0; x <= x1; x = x + 1) {
            let px = x * 256 + 128;
            let e0 = n0.x * (px - a.x) + n0.y * (py - a.y) + o0;
            let e1 = n1.x * (px - b.x) + n1.y * (py - b.y) + o1;
            let e2 = n2.x * (px - c.x) + n2.y * (py - c.y) + o2;
            if (e0 >= 0 && e1 >= 0 && e2 >= 0) {
                atomicMax(&keys[u32(y) * prm.size.z + u32(x)], key);
            }
        }
    }
}

// A front-facing facet's edges, relative to an origin o (a cell's first corner): a point q
// (relative to o) is taken when all(nx·q.x + ny·q.y ≥ d); culled facets have `front` false.
struct Edges {
    nx: vec3<i32>,
    ny: vec3<i32>,
    d: vec3<i32>,
    lo: vec2<i32>,
    hi: vec2<i32>,
    front: bool,
}

fn edges(a: vec2<i32>, b0: vec2<i32>, c0: vec2<i32>, o: vec2<i32>) -> Edges {
    var e: Edges;
    e.lo = min(a, min(b0, c0));
    e.hi = max(a, max(b0, c0));
    let ab = b0 - a;
    let ac = c0 - a;
    // Counter-clockwise in NDC (n·ω > 0) is clockwise with y down: negative here.
    e.front = ab.x * ac.y - ab.y * ac.x < 0;
    // Turned so that the inside is positive.
    let b = c0;
    let c = b0;
    let n0 = vec2<i32>(a.y - b.y, b.x - a.x);
    let n1 = vec2<i32>(b.y - c.y, c.x - b.x);
    let n2 = vec2<i32>(c.y - a.y, a.x - c.x);
    e.nx = vec3<i32>(n0.x, n1.x, n2.x);
    e.ny = vec3<i32>(n0.y, n1.y, n2.y);
    e.d = vec3<i32>(dot(n0, a - o) - owns(n0), dot(n1, b - o) - owns(n1), dot(n2, c - o) - owns(n2));
    return e;
}

fn pick(code: u32, p0: vec2<i32>, p1: vec2<i32>, p2: vec2<i32>, p3: vec2<i32>) -> vec2<i32> {
    return select(select(p3, p2, code == 2u), select(p1, p0, code == 0u), code < 2u);
}

// Two facets a cell (the `anti` and `main` splits): invocation (x, y) draws the x-th cell of
// the y-th row of cells in the walk, its four corners snapped once and its pixels visited once;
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
    let p0 = snapped(corner(i, j, 0u));
    let p1 = snapped(corner(i, j, 1u));
    let p2 = snapped(corner(i, j, 2u));
    let p3 = snapped(corner(i, j, 3u));
    let ca = order.pattern[order.within[0]];
    let cb = order.pattern[order.within[1]];
    let ea = edges(pick(ca.x, p0, p1, p2, p3), pick(ca.y, p0, p1, p2, p3), pick(ca.z, p0, p1, p2, p3), p0);
    let eb = edges(pick(cb.x, p0, p1, p2, p3), pick(cb.y, p0, p1, p2, p3), pick(cb.z, p0, p1, p2, p3), p0);
    // The size check comes first: past it, the orientations' products may wrap, and a
    // front-facing facet could pass for a culled one.
    let lo = min(min(p0, p1), min(p2, p3));
    let hi = max(max(p0, p1), max(p2, p3));
    let far = 1 << 28u;
    let outside = any(lo <= vec2<i32>(-far)) || any(hi >= vec2<i32>(far));
    if (outside || hi.x - lo.x >= 16384 || hi.y - lo.y >= 16384) {
        atomicAdd(&counts[0], 1u);
        return;
    }
    if (!ea.front && !eb.front) {
        return;
    }
    // The pixels of the front-facing facets' box (within the cell's, which bounds the
    // products).
    var flo = min(ea.lo, eb.lo);
    var fhi = max(ea.hi, eb.hi);
    if (!ea.front) {
        flo = eb.lo;
        fhi = eb.hi;
    } else if (!eb.front) {
        flo = ea.lo;
        fhi = ea.hi;
    }
    let x0 = max((flo.x + 127) >> 8u, 0);
    let y0 = max((flo.y + 127) >> 8u, 0);
    let x1 = min((fhi.x - 128) >> 8u, i32(prm.size.x) - 1);
    let y1 = min((fhi.y - 128) >> 8u, i32(prm.size.y) - 1);
    let ka = 0xffffffffu - first;
    let kb = ka - 1u;
    for (var y = y0; y <= y1; y = y + 1) {
        let qy = y * 256 + 128 - p0.y;
        for (var x = x0; x <= x1; x = x + 1) {
            let qx = x * 256 + 128 - p0.x;
            let at = u32(y) * prm.size.z + u32(x);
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

fn add(key: u32, n: u32) {
    let id = 0xffffffffu - key + 1u;
    if (key != 0u && id >= prm.part.x && id - prm.part.x < prm.part.y) {
        atomicAdd(&counts[id - prm.part.x], n);
    }
}

// Runs of equal keys along a row, read four at a time (the padding past the image's width
// holds 0, nothing drawn).
@compute @workgroup_size(64, 1, 1)
fn count_ranks(@builtin(global_invocation_id) gid: vec3<u32>) {
    let quads = prm.size.z / 4u;
    let y = gid.y;
    let q0 = gid.x * CHUNK;
    if (y >= prm.size.y || q0 >= quads) {
        return;
    }
    let q1 = min(q0 + CHUNK, quads);
    let row = y * quads;
    var current = drawn[row + q0].x;
    var run = 0u;
    for (var q = q0; q < q1; q = q + 1u) {
        let k = drawn[row + q];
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
