// Rasterizing and counting a grid heightfield in a compute shader, for small facets: no vertex
// or index buffer, no fixed-function pipeline, no image of ids and no counting pass
// (src/raster/compute/strips.rs, `CountMode::Compute`). Corners, snapping and coverage are
// grid_cells.wgsl's, compiled before this file.
//
// The image is cut into strips 32 pixels wide, one invocation each, and the image is one bit
// a pixel, "taken": a strip's row is one word, which only its invocation touches. The
// invocation walks the cells that reach into its strip front to back, line by line of cells
// from the viewer's side and along each line from the viewer's side (lines are rows, or
// columns where the strip meets fewer cells a column: both orders extend the partial order
// of src/raster/order.rs's proof, in which every point's occluders come first), draws each
// cell clipped to the strip, and counts the pixels not yet taken. Every facet that can hide a
// pixel of the strip reaches into it and comes earlier, so the first facet to take a pixel is
// the nearest: no depth, no atomics on the image, and the counts do not depend on the order
// in which the invocations run. A cell reaching into several strips has its counts added up
// from each (one atomic per cell and strip where it took any pixel).
//
// Which cells reach into a strip: a grid vertex (i, j) lies at pixel x = k0 + kx·i + ky·j
// (`lines`, from the view and the grid's spacing; screen x does not depend on height), so a
// line's cells that may reach into pixels x0–x1 are a range, widened by 1/4 pixel each side.
// The snapped corners lie within 1/25 pixel of that line, for images up to 32768 pixels wide
// (wider tiles are not drawn here, `strips_fit`): f32 positions (2^-24 of the extent), the f32
// affine map and the f32 line (a few ulps of values under 2^15 pixels, 2^-9 each) and the
// 1/512-pixel snap; a line along which x moves by at most 10^-6 pixels a cell is taken as
// constant (under 1/25 pixel over 32768 cells). The range's ends, in cells, are quotients
// whose numerators (x0 − hi − base: a product and two sums, each rounded by at most 2^-9
// pixel) stay within the 1/4 pixel as well (1/25 + 3·2^-9 < 1/4), and whose division errs by
// 2^-24 of a value under 2^15 cells: the ends are rounded inwards after widening them by
// 2^-8 cell. A cell taken in wrongly only costs time: it is clipped to the strip. (Rounded
// outwards, the ends took more cells a line and strip: `docs/design.md`, "Strips, faster".)
//
// llvmpipe ends all of an invocation's loops, silently, once they have run 65535 times
// together. So the lines come in chunks, one dispatch each (`chunk`), every loop checks that
// it ran in full, and a dispatch where one did not sets bit 16 of `counts[0]`: the direction
// is then drawn again in smaller chunks (src/raster/compute/strips.rs).
//
struct Params {
    // Its size's z: words of the image per row (32 pixels a word: the strips).
    view: View,
    // k0, kx, ky: the pixel x of grid vertex (i, j) is k0 + kx·i + ky·j; 0
    lines: vec4<f32>,
    // x: the most loop turns an invocation may run before it stops and flags itself short, as
    // llvmpipe's limit does (0: none; tests set it to show that a short run is drawn again,
    // never counted); y, z, w: 0.
    limits: vec4<u32>,
}

@group(0) @binding(0) var<uniform> prm: Params;
// A texel per strip (x) and row (y): on llvmpipe a texel load is one gather, where a
// storage-buffer load is a loop over the SIMD lanes.
@group(0) @binding(3) var taken: texture_storage_2d<r32uint, read_write>;
// counts[0]: flags (bit 0: a cell too large to draw, bit 16: an invocation ran short, bit 17:
// a facet's 16-bit count overflowed); then the facets' pixels (`WIDE`); then the pixels the
// copies took, so that every bit of the image is in exactly one count (the check against the
// image's popcount, src/raster/compute/strips.rs), and last two words the host copies that
// popcount into (`TAIL_WORDS`).
@group(0) @binding(4) var<storage, read_write> counts: array<atomic<u32>>;
// This dispatch's lines of cells in the walk, [x, y), whether they are columns (z = 1), and
// whether the copy drawn counts its pixels (w = 1: the surface itself); then the copy's shift
// on the pixel grid in 1/256 pixel (x, y), whole periods (`view.wrap`) of a periodic surface.
// A periodic surface's copies are drawn one after another, front to back
// (src/raster/order.rs, `copies_in_order`), each walked as the surface is.
struct Chunk {
    lines: vec4<u32>,
    shift: vec4<i32>,
}
var<immediate> chunk: Chunk;

// Loop turns this invocation has run, counted only where `prm.limits.x` sets a limit.
var<private> turns: u32 = 0u;

// Adds `n` turns; true where that passes the limit (the loop then stops, and is flagged short).
fn over(n: u32) -> bool {
    turns = turns + n;
    return prm.limits.x != 0u && turns > prm.limits.x;
}

// The pixels of two facets (either may be culled), `ea` drawn first, in strip `strip`, that no
// facet drawn before took: the union of their boxes is visited once, each pixel going to the
// first that takes it, and each row's bits are set at once. A pixel is taken by its sample
// (`sample_x`, `sample_y`: one height for the strip's rows, one offset along each row).
fn draw(ea: Edges, eb: Edges, o: vec2<i32>, strip: u32) -> vec2<u32> {
    if (!ea.front && !eb.front) {
        return vec2<u32>(0u);
    }
    let fb = front_box(ea, eb);
    let flo = fb.xy;
    let fhi = fb.zw;
    // Rows whose samples in this strip lie within the box, clamped to the image; the columns
    // any row's samples there can take (a sample lies in [x, x + 1) pixel), clamped to the
    // strip.
    let left = i32(strip) * 32;
    let bits = prm.view.size.w;
    let right = min(left + 31, i32(prm.view.size.x) - 1);
    let y0 = max(first_row(flo.y, left, bits), 0);
    let y1 = min(last_row(fhi.y, left, bits), i32(prm.view.size.y) - 1);
    var won = vec2<u32>(0u);
    if (max(flo.x >> bits, left) > min(fhi.x >> bits, right)) {
        return won;
    }
    // The facets' steps a pixel along x (within the bounds above, one pixel past the box
    // included).
    let unit = 1 << bits;
    let sa = ea.nx * unit;
    let sb = eb.nx * unit;
    let sa2 = sa + sa;
    let sb2 = sb + sb;
    let qy0 = sample_y(left, y0, bits) - o.y;
    var y = y0;
    loop {
        if (y > y1) {
            break;
        }
        // This row's pixels x0..x1 whose samples lie within the box, and the facets' edge
        // functions at the first.
        let x0 = max(first_sample(flo.x, y, bits), left);
        let x1 = min(last_sample(fhi.x, y, bits), right);
        let w = x1 - x0 + 1;
        let span = select(0u, select((1u << u32(w)) - 1u, 0xffffffffu, w >= 32) << u32(x0 - left), w > 0);
        if (over(u32(max(w, 0) + 1) / 2u + 1u)) {
            break;
        }
        let q = vec2<i32>(sample_x(x0, y, bits) - o.x, qy0 + (y - y0) * unit);
        var ma = 0u;
        var mb = 0u;
        // Two pixels a turn (a loop's turn costs llvmpipe more than the tests), the second
        // one past x1 where the row is odd: `span` drops it.
        var x = x0;
        var a0 = ea.nx * q.x + ea.ny * q.y - ea.d;
        var b0 = eb.nx * q.x + eb.ny * q.y - eb.d;
        loop {
            if (x > x1) {
                break;
            }
            let a1 = a0 + sa;
            let b1 = b0 + sb;
            let bit = 1u << u32(x - left);
            ma = ma | select(0u, bit, all(a0 >= vec3<i32>(0))) | select(0u, bit << 1u, all(a1 >= vec3<i32>(0)));
            mb = mb | select(0u, bit, all(b0 >= vec3<i32>(0))) | select(0u, bit << 1u, all(b1 >= vec3<i32>(0)));
            a0 = a0 + sa2;
            b0 = b0 + sb2;
            x = x + 2;
        }
        // A pixel goes to the first facet that takes it.
        ma = ma & select(0u, span, ea.front);
        mb = mb & select(0u, span, eb.front) & ~ma;
        short = short || x <= x1;
        let at = vec2<u32>(strip, u32(y));
        let before = textureLoad(taken, at).r;
        textureStore(taken, at, vec4<u32>(before | ma | mb));
        won = won + vec2<u32>(countOneBits(ma & ~before), countOneBits(mb & ~before));
        y = y + 1;
    }
    short = short || y <= y1;
    return won;
}

// Slot s's entry of `won` set to n.
fn put(won: vec4<u32>, s: u32, n: u32) -> vec4<u32> {
    return select(won, vec4<u32>(n), vec4<u32>(s) == vec4<u32>(0u, 1u, 2u, 3u));
}

// Slots within[k] and within[k + 1] of a cell, in that order: their pixels, per slot.
fn draw_pair(k: u32, p0: vec2<i32>, p1: vec2<i32>, p2: vec2<i32>, p3: vec2<i32>, p4: vec2<i32>, strip: u32) -> vec4<u32> {
    let sa = select(slots_hi.x, slots_lo.x, k == 0u);
    let sb = select(slots_hi.y, slots_lo.y, k == 0u);
    let ca = select(codes[2], codes[0], k == 0u);
    let cb = select(codes[3], codes[1], k == 0u);
    let ea = edges(pick(ca.x, p0, p1, p2, p3, p4), pick(ca.y, p0, p1, p2, p3, p4), pick(ca.z, p0, p1, p2, p3, p4), p0);
    let eb = edges(pick(cb.x, p0, p1, p2, p3, p4), pick(cb.y, p0, p1, p2, p3, p4), pick(cb.z, p0, p1, p2, p3, p4), p0);
    let w = draw(ea, eb, p0, strip);
    return put(put(vec4<u32>(0u), sa, w.x), sb, w.y);
}

// Facets a cell (2 or 4, `order.grid.z`): a constant of the pipeline, because llvmpipe runs
// both sides of every branch (masked; only a loop's further turns are skipped), and the
// second pair's code would cost two-facet cells half their time.
override SLOTS: u32 = 2u;

// 1 where the counts are a word a facet (`counts[1 + facet]`), 0 where two facets share a word,
// 16 bits each (src/raster/compute/mod.rs, `CountLayout`): a constant of the pipeline too, so
// that each layout runs only its own stores.
override WIDE: u32 = 0u;

// Draws cell (i, j) and stores its facets' pixels, or flags it (`counts[0]`) if too large. A
// grid with missing points has no copies (its shift is 0), so a missing corner stays marked.
fn cell(i: u32, j: u32, strip: u32, p0: vec2<i32>, p1: vec2<i32>, p2: vec2<i32>, p3: vec2<i32>) {
    let slots = SLOTS;
    var p4 = p0;
    if (slots == 4u) {
        p4 = at(i, j, 4u) + chunk.shift.xy;
    }
    // The box of the measured corners, each missing one standing in as one that is measured
    // (a cell with none measured has no facet).
    let m = measured(measured(measured(p0, p1), p2), p3);
    if (missing(m)) {
        return;
    }
    let q0 = measured(p0, m);
    let q1 = measured(p1, m);
    let q2 = measured(p2, m);
    let q3 = measured(p3, m);
    let q4 = measured(p4, m);
    // The size check comes first: past it, the orientations' products may wrap, and a
    // front-facing facet could pass for a culled one.
    let lo = min(min(min(q0, q1), min(q2, q3)), q4);
    let hi = max(max(max(q0, q1), max(q2, q3)), q4);
    if (too_large(lo, hi)) {
        atomicOr(&counts[0], 1u);
        return;
    }
    // Cells that do not reach into the strip (taken in by the margins) end here.
    let unit = 1 << prm.view.size.w;
    let left = i32(strip) * 32 * unit;
    if (hi.x < left || lo.x >= left + 32 * unit) {
        return;
    }
    // A copy's cells above or below the image.
    if (hi.y < 0 || lo.y >= i32(prm.view.size.y) * unit) {
        return;
    }
    var won = draw_pair(0u, p0, p1, p2, p3, p4, strip);
    if (slots == 4u) {
        won = won + draw_pair(2u, p0, p1, p2, p3, p4, strip);
    }
    // A copy takes its pixels and counts none of the surface's: they go to the last word.
    if (chunk.lines.w == 0u) {
        let taken_by_copy = won.x + won.y + won.z + won.w;
        if (taken_by_copy != 0u) {
            atomicAdd(&counts[arrayLength(&counts) - 3u], taken_by_copy);
        }
        return;
    }
    let c = j * order.grid.x + i;
    if (WIDE == 1u) {
        // A word a facet: an image holds under 2^32 pixels, so no count wraps.
        let f = 1u + c * slots;
        if (won.x != 0u) {
            atomicAdd(&counts[f], won.x);
        }
        if (won.y != 0u) {
            atomicAdd(&counts[f + 1u], won.y);
        }
        if (SLOTS == 4u && won.z != 0u) {
            atomicAdd(&counts[f + 2u], won.z);
        }
        if (SLOTS == 4u && won.w != 0u) {
            atomicAdd(&counts[f + 3u], won.w);
        }
        return;
    }
    // Two facets a word: a half that would pass 65535 (and carry into the other) is found from
    // the value before the add, exactly, and flagged; the direction is then counted otherwise.
    if (any(won.xy != vec2<u32>(0u))) {
        let before = atomicAdd(&counts[1u + c * (slots / 2u)], won.x | (won.y << 16u));
        if (overflows(before, won.xy)) {
            atomicOr(&counts[0], 0x20000u);
        }
    }
    if (SLOTS == 4u && any(won.zw != vec2<u32>(0u))) {
        let before = atomicAdd(&counts[2u + c * 2u], won.z | (won.w << 16u));
        if (overflows(before, won.zw)) {
            atomicOr(&counts[0], 0x20000u);
        }
    }
}

// Whether adding `won` (two facets' pixels) to a word of two 16-bit halves `before` passes
// 65535 in either half.
fn overflows(before: u32, won: vec2<u32>) -> bool {
    return (before & 0xffffu) + won.x > 0xffffu || (before >> 16u) + won.y > 0xffffu;
}

// The cell's slots in drawing order and their corners' codes (`order`), read once per
// invocation: an indexed uniform is a gather on llvmpipe.
var<private> slots_lo: vec2<u32>;
var<private> slots_hi: vec2<u32>;
var<private> codes: array<vec4<u32>, 4>;

// Edge k of line o: vertices (k, o) and (k, o + 1) of a row of cells (xy, zw), (o, k) and
// (o + 1, k) of a column.
fn edge(o: u32, k: u32, rows: bool) -> vec4<i32> {
    let a = select(vec2<u32>(o, k), vec2<u32>(k, o), rows);
    let b = a + select(vec2<u32>(1u, 0u), vec2<u32>(0u, 1u), rows);
    return vec4<i32>(at(a.x, a.y, 0u) + chunk.shift.xy, at(b.x, b.y, 0u) + chunk.shift.xy);
}

// Set where a loop ran short (llvmpipe's limit, above).
var<private> short: bool = false;

// Invocation s draws strip s (pixels 32s to 32s + 31 of every row) for the walk's lines of
// cells chunk.lines.x to chunk.lines.y − 1 of the copy at chunk.shift: rows of cells
// (chunk.lines.z = 0) or columns (1), the axis along which the strip meets fewer cells a line.
@compute @workgroup_size(8, 1, 1)
fn raster_strips(@builtin(global_invocation_id) gid: vec3<u32>) {
    let strip = gid.x;
    if (strip >= prm.view.size.z) {
        return;
    }
    slots_lo = order.within.xy;
    slots_hi = order.within.zw;
    codes[0] = order.pattern[order.within.x];
    codes[1] = order.pattern[order.within.y];
    codes[2] = order.pattern[order.within.z];
    codes[3] = order.pattern[order.within.w];
    let rows = chunk.lines.z == 0u;
    let n_in = select(order.grid.y, order.grid.x, rows);
    let n_out = select(order.grid.x, order.grid.y, rows);
    let flip_in = (order.grid.w & select(2u, 1u, rows)) != 0u;
    let flip_out = (order.grid.w & select(1u, 2u, rows)) != 0u;
    let k0 = prm.lines.x + f32(chunk.shift.x) / f32(1 << prm.view.size.w);
    let k_in = select(prm.lines.z, prm.lines.y, rows);
    let k_out = select(prm.lines.y, prm.lines.z, rows);
    // A cell's corners lie within [lo, hi] of its first corner's x.
    let lo = min(prm.lines.y, 0.0) + min(prm.lines.z, 0.0) - 0.25;
    let hi = max(prm.lines.y, 0.0) + max(prm.lines.z, 0.0) + 0.25;
    let x0 = f32(strip * 32u);
    let x1 = x0 + 32.0;
    let last = f32(n_in - 1u);
    let stop = min(chunk.lines.y, n_out);
    var w = chunk.lines.x;
    loop {
        if (w >= stop) {
            break;
        }
        if (over(1u)) {
            break;
        }
        let o = select(w, n_out - 1u - w, flip_out);
        // Cells of line o with [base + k_in·n + lo, base + k_in·n + hi] meeting [x0, x1].
        let base = k0 + k_out * f32(o);
        var first = 0.0;
        var end = last;
        if (abs(k_in) > 1e-6) {
            let s0 = (x0 - hi - base) / k_in;
            let s1 = (x1 - lo - base) / k_in;
            first = max(ceil(min(s0, s1) - 1.0 / 256.0), 0.0);
            end = min(floor(max(s0, s1) + 1.0 / 256.0), last);
        } else if (base + hi < x0 || base + lo > x1) {
            end = -1.0;
        }
        // As integers, one past the end: an empty range runs no cell.
        let n0 = u32(max(first, 0.0));
        let n1 = u32(max(end + 1.0, first));
        // A cell's corners are its two edges across the line, k = m and m + 1 (vertices
        // (k, o) and (k, o + 1) of a row, (o, k) and (o + 1, k) of a column): the walk
        // carries the edge it leaves a cell by into the next and fetches only the other.
        var carried = edge(o, select(n0, n1, flip_in), rows);
        var n = n0;
        loop {
            if (n >= n1) {
                break;
            }
            if (over(1u)) {
                break;
            }
            let m = select(n, n0 + n1 - 1u - n, flip_in);
            let fresh = edge(o, select(m + 1u, m, flip_in), rows);
            let lower = select(carried, fresh, flip_in);
            let upper = select(fresh, carried, flip_in);
            carried = fresh;
            // One call, not one on each side of a branch: both would run.
            cell(select(o, m, rows), select(m, o, rows), strip, lower.xy, select(lower.zw, upper.xy, rows), upper.zw, select(upper.xy, lower.zw, rows));
            n = n + 1u;
        }
        short = short || n < n1;
        w = w + 1u;
    }
    short = short || w < stop;
    if (short) {
        atomicOr(&counts[0], 0x10000u);
    }
}
