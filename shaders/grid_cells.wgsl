// What the compute shaders share (compute_ranks.wgsl, compute_strips.wgsl, and the snapping
// before them, snap_corners.wgsl), compiled before each of them (src/raster/shaders.rs): the
// grid's layout and walk, a cell's snapped corners, and a facet's edge functions under the
// top-left rule.
//
// Coverage is decided in exact integer arithmetic: a corner's pixel position (f32, from the
// view's affine map) is rounded to 1/256 pixel, as a rasterizer's subpixel snapping does (more
// coarsely in a direction with facets too large for that: `View.size.w`); a pixel belongs to a
// facet when its sample (`sample_x`, `sample_y`) lies strictly inside, or on an edge
// that is a top or a left one (the top-left rule): two facets that share an edge never both
// take, nor both miss, a sample on it.

// The view, as each kernel's parameters begin.
struct View {
    // The view's affine map to the tile's NDC x and y (src/raster/view.rs, `View::matrix`).
    row_x: vec4<f32>,
    row_y: vec4<f32>,
    // width, height (pixels), the kernel's row stride of its image, and the snapping's
    // subpixel bits (8: 1/256 pixel; fewer where a facet is too large for them,
    // src/raster/compute/mod.rs, `subpixel_bits`)
    size: vec4<u32>,
    // A periodic grid's one period along x, then along y, on the pixel grid in 1/256 pixel
    // (snap_corners.wgsl, `snap_wrapped`); zero otherwise.
    wrap: vec4<i32>,
}

struct Order {
    // cells along x, cells along y, facets per cell, walk flips (bit 0: x, bit 1: y)
    grid: vec4<u32>,
    // the cell's slots, first drawn first
    within: vec4<u32>,
    // per slot: its corners' codes (0–3 the cell's corners, 4 its centre)
    pattern: array<vec4<u32>, 4>,
}

@group(0) @binding(1) var<uniform> order: Order;
// Per grid vertex (layer 0), and per cell its centre (layer 1, where cells have one), its
// position on the pixel grid in 1/256 pixel (x right, y down), as snap_corners.wgsl snaps it
// in each direction before either kernel runs.
@group(0) @binding(7) var snapped: texture_2d_array<i32>;

// The snapped position of corner code c of cell (i, j): vertices (i, j), (i + 1, j),
// (i + 1, j + 1), (i, j + 1) for codes 0–3 (`GridOrder::corners`), its centre for 4. One
// texel fetch, a vector gather on llvmpipe, where a storage-buffer load is a loop over the
// SIMD lanes (and both sides of a branch would run).
fn at(i: u32, j: u32, c: u32) -> vec2<i32> {
    let centre = c == 4u;
    let ii = i + select(0u, 1u, (c == 1u || c == 2u) && !centre);
    let jj = j + select(0u, 1u, c >= 2u && !centre);
    return textureLoad(snapped, vec2<u32>(ii, jj), select(0u, 1u, centre), 0).xy;
}

// A missing point's snapped position (snap_corners.wgsl, `snap`): no measured corner has it,
// since those are clamped to ±2^30 first. A facet with a missing corner is culled (`edges`):
// the facets a grid with points missing left out (src/raster/gaps.rs).
const MISSING: i32 = -2147483647 - 1;

fn missing(p: vec2<i32>) -> bool {
    return p.x == MISSING;
}

// `p`, or where it is missing, `q`: a cell's box is that of its measured corners.
fn measured(p: vec2<i32>, q: vec2<i32>) -> vec2<i32> {
    return select(p, q, missing(p));
}

// 0 for a top or left edge (inward normal n, y down), else −1: added to the edge function, it
// turns "≥ 0" into "> 0" on the edges that do not own their samples.
fn owns(n: vec2<i32>) -> i32 {
    return select(-1, 0, n.x > 0 || (n.x == 0 && n.y > 0));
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
    e.front = ab.x * ac.y - ab.y * ac.x < 0 && !(missing(a) || missing(b0) || missing(c0));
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

// The box (lo.xy, hi.xy) of two facets' front-facing ones (at least one faces the viewer).
fn front_box(ea: Edges, eb: Edges) -> vec4<i32> {
    let both = vec4<i32>(min(ea.lo, eb.lo), max(ea.hi, eb.hi));
    let a = vec4<i32>(ea.lo, ea.hi);
    let b = vec4<i32>(eb.lo, eb.hi);
    return select(select(both, a, !eb.front), b, !ea.front);
}

// Corner code `code` of a cell (0–3 its corners, 4 its centre); selects, not an indexed
// array, which llvmpipe would keep in memory.
fn pick(code: u32, p0: vec2<i32>, p1: vec2<i32>, p2: vec2<i32>, p3: vec2<i32>, p4: vec2<i32>) -> vec2<i32> {
    let low = select(select(p3, p2, code == 2u), select(p1, p0, code == 0u), code < 2u);
    return select(low, p4, code == 4u);
}

// Where pixel (x, y) takes its sample, in subpixels from its top-left corner: along x, the
// fraction of y·0.618034 (40503/65536), the same for a whole row; along y, the fraction of
// s·0.754878 (49472/65536) for strip s = x / 32 of the image, the same for a whole strip. One
// sample in each pixel, so the proven bound (a pixel is wrong only where a boundary meets it)
// holds as at pixel centres. At centres, every sample of a column met an edge that projects
// along the column at one offset, and every sample of a row one along the row (a grid's edges
// along x seen from φ = 0° or 180°, its flatter edges along y, a patch's outline): their
// errors did not average out along them (`docs/design.md`, "Samples off the pixel centres").
// Their CPU mirror: `sample_offset` in src/raster/compute/mod.rs.
fn row_offset(y: i32, bits: u32) -> i32 {
    return i32(((u32(y) * 40503u) & 0xffffu) >> (16u - bits));
}

fn strip_offset(x: i32, bits: u32) -> i32 {
    return i32(((u32(x >> 5u) * 49472u) & 0xffffu) >> (16u - bits));
}

// The first and last pixel of row y whose sample lies in [lo, hi] along x (subpixels).
fn first_sample(lo: i32, y: i32, bits: u32) -> i32 {
    return (lo - row_offset(y, bits) + (1 << bits) - 1) >> bits;
}

fn last_sample(hi: i32, y: i32, bits: u32) -> i32 {
    return (hi - row_offset(y, bits)) >> bits;
}

// The first and last row whose samples in the strip of column x lie in [lo, hi] along y.
fn first_row(lo: i32, x: i32, bits: u32) -> i32 {
    return (lo - strip_offset(x, bits) + (1 << bits) - 1) >> bits;
}

fn last_row(hi: i32, x: i32, bits: u32) -> i32 {
    return (hi - strip_offset(x, bits)) >> bits;
}

// Pixel (x, y)'s sample, in subpixels.
fn sample_x(x: i32, y: i32, bits: u32) -> i32 {
    return (x << bits) + row_offset(y, bits);
}

fn sample_y(x: i32, y: i32, bits: u32) -> i32 {
    return (y << bits) + strip_offset(x, bits);
}

// A corner too far off the image for its subpixel position to fit an i32 (clamped), or a
// box over 2^14 subpixels (64 pixels at 1/256 pixel) on a side: past this check the edge functions' products
// stay below 2^28 and their sums below 2^30.
fn too_large(lo: vec2<i32>, hi: vec2<i32>) -> bool {
    let far = 1 << 28u;
    let outside = any(lo <= vec2<i32>(-far)) || any(hi >= vec2<i32>(far));
    return outside || hi.x - lo.x >= 16384 || hi.y - lo.y >= 16384;
}
