//! Every WGSL shader parses and validates with naga (all validation flags, all capabilities the
//! device is asked for), without a GPU.

use facetvis::raster::shaders;

fn validate(name: &str, src: &str) {
    let module = naga::front::wgsl::parse_str(src)
        .unwrap_or_else(|e| panic!("{name}: {}", e.emit_to_string(src)));
    // Counting as drawn forces the depth test first, and the compute raster takes its chunk
    // as immediates: capabilities the device is asked for when the adapter has them; the
    // other shaders need none.
    let caps = if name.contains("count_drawn") {
        naga::valid::Capabilities::EARLY_DEPTH_TEST
    } else if name.contains("compute_strips") || name.contains("sum_taken") {
        naga::valid::Capabilities::IMMEDIATES
    } else {
        naga::valid::Capabilities::empty()
    };
    let mut v = naga::valid::Validator::new(naga::valid::ValidationFlags::all(), caps);
    v.validate(&module)
        .unwrap_or_else(|e| panic!("{name}: {e:?}"));
}

#[test]
fn every_shader_validates() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("shaders");
    let mut n = 0;
    for entry in std::fs::read_dir(&dir).unwrap() {
        let p = entry.unwrap().path();
        assert_eq!(
            p.extension().and_then(|e| e.to_str()),
            Some("wgsl"),
            "shaders/ holds WGSL only: {p:?}"
        );
        let mut src = std::fs::read_to_string(&p).unwrap();
        let name = p.file_name().unwrap().to_str().unwrap();
        if name == "count_drawn.wgsl" {
            // Compiled after ids.wgsl (its vertex stage and VertexOut), as the binary does.
            src = shaders::after(shaders::IDS, &src);
        } else if name.starts_with("compute_") || name == "snap_corners.wgsl" {
            // Compiled after grid_cells.wgsl (the corners, snapping and edges they share).
            src = shaders::after(shaders::GRID_CELLS, &src);
        }
        validate(&p.display().to_string(), &src);
        n += 1;
    }
    assert!(
        n >= 8,
        "expected the ID, count, count_drawn, grid_cells, compute_ranks, snap_corners, \
         compute_strips and sum_taken shaders, found {n}"
    );
    // The sources the binary embeds are these files, joined as the pipelines join them.
    validate("embedded ids", shaders::IDS);
    validate("embedded count", shaders::COUNT);
    validate("embedded grid_cells", shaders::GRID_CELLS);
    validate(
        "embedded compute_ranks",
        &shaders::after(shaders::GRID_CELLS, shaders::COMPUTE_RANKS),
    );
    validate(
        "embedded snap_corners",
        &shaders::after(shaders::GRID_CELLS, shaders::SNAP_CORNERS),
    );
    validate(
        "embedded compute_strips",
        &shaders::after(shaders::GRID_CELLS, shaders::COMPUTE_STRIPS),
    );
    validate("embedded sum_taken", shaders::SUM_TAKEN);
    validate(
        "embedded count_drawn",
        &shaders::after(shaders::IDS, shaders::COUNT_DRAWN),
    );
}
