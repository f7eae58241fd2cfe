//! Every WGSL shader parses and validates with naga (all validation flags, all capabilities the
//! device is asked for), without a GPU.

fn validate(name: &str, src: &str) {
    let module = naga::front::wgsl::parse_str(src)
        .unwrap_or_else(|e| panic!("{name}: {}", e.emit_to_string(src)));
    let mut v = naga::valid::Validator::new(
        naga::valid::ValidationFlags::all(),
        naga::valid::Capabilities::empty(),
    );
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
        validate(
            &p.display().to_string(),
            &std::fs::read_to_string(&p).unwrap(),
        );
        n += 1;
    }
    assert!(n >= 2, "expected the ID and count shaders, found {n}");
    // The sources the binary embeds are these files.
    validate("embedded ids", facetvis::raster::shaders::IDS);
    validate("embedded count", facetvis::raster::shaders::COUNT);
}
