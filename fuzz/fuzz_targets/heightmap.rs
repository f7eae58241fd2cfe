//! Any bytes given to the heightmap reader give a surface or an error, never a panic.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let scale = facetvis::surface::heightmap::HeightmapScale::default();
    if let Ok(s) = facetvis::surface::heightmap::read_heightmap_bytes("fuzz.png", data, scale) {
        assert!(s.is_heightfield());
    }
});
