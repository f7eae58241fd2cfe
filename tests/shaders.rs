//! Every WGSL shader parses and validates with naga (all validation flags, all capabilities the
//! device is asked for), without a GPU.

fn validate(name: &str, src: &str) {
    let module = naga::front::wgsl::parse_str(src)
        .unwrap_or_else(|e| panic!("{name}: {}", e.emit_to_string(src)));
    // Counting as drawn forces the depth test first, and the compute raster takes its chunk
    // as immediates: capabilities the device is asked for when the adapter has them; the
    // other shaders need none.
    let caps = if name.contains("count_drawn") {
        naga::valid::Capabilities::EARLY_DEPTH_TEST
    } else if name.contains("compute_strips") {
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
        if p.ends_with("count_drawn.wgsl") {
            // Compiled after ids.wgsl (its vertex stage and VertexOut), as the binary does.
            src = format!("{}\n{src}", facetvis::raster::shaders::IDS);
        }
        validate(&p.display().to_string(), &src);
        n += 1;
    }
    assert!(
        n >= 5,
        "expected the ID, count, count_drawn, compute_ranks and compute_strips shaders, found {n}"
    );
    // The sources the binary embeds are these files.
    validate("embedded ids", facetvis::raster::shaders::IDS);
    validate("embedded count", facetvis::raster::shaders::COUNT);
    validate(
        "embedded compute_ranks",
        facetvis::raster::shaders::COMPUTE_RANKS,
    );
    validate(
        "embedded compute_strips",
        facetvis::raster::shaders::COMPUTE_STRIPS,
    );
    validate(
        "embedded count_drawn",
        &format!(
            "{}\n{}",
            facetvis::raster::shaders::IDS,
            facetvis::raster::shaders::COUNT_DRAWN
        ),
    );
}
