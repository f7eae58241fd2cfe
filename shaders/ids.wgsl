// ID buffer: every front-facing facet writes (its id + 1) where it is nearest; 0 = nothing
// (background, periodic copies). Depth32Float with Less. Facet f is drawn with vertex f first
// (src/raster/corners.rs), and its id reaches the fragments flat from that first, provoking
// vertex; facets a window does not count keep their ids here (they occlude) and are left out
// when the counts are read.
//
// ndc = M · (p + shift, 1): M's rows map a position (relative to the surface centre) to the
// tile's NDC x, y and to depth 0 (nearest) .. 1 (farthest), so the orthographic view along ω
// is one affine map fitted on the CPU (src/raster/view.rs).

struct View {
    row_x: vec4<f32>,
    row_y: vec4<f32>,
    row_z: vec4<f32>,
}

@group(0) @binding(0) var<uniform> view: View;

struct VertexIn {
    @location(0) position: vec3<f32>,
    @builtin(vertex_index) index: u32,
    // Per instance: the periodic copy's xy shift, and whether its ids count (base copy only).
    @location(2) shift: vec2<f32>,
    @location(3) original: u32,
}

struct VertexOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) @interpolate(flat, first) id: u32,
}

// The vertex's clip position and id (what every vertex stage starts from).
fn project(v: VertexIn) -> VertexOut {
    let p = vec4<f32>(v.position + vec3<f32>(v.shift, 0.0), 1.0);
    var out: VertexOut;
    out.clip = vec4<f32>(dot(view.row_x, p), dot(view.row_y, p), dot(view.row_z, p), 1.0);
    out.id = select(0u, v.index + 1u, v.original != 0u);
    return out;
}

@vertex
fn vs_main(v: VertexIn) -> VertexOut {
    return project(v);
}

@fragment
fn fs_main(v: VertexOut) -> @location(0) u32 {
    return v.id;
}
