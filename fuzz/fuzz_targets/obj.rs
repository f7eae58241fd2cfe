//! Any bytes given to the OBJ reader give a surface or an error, never a panic.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    for up in [facetvis::surface::obj::Up::Z, facetvis::surface::obj::Up::Y] {
        if let Ok(s) = facetvis::surface::obj::read_obj_bytes("fuzz.obj", data, up) {
            assert!(s.facet_count() > 0);
            assert!(s.positions.iter().flatten().all(|c| c.is_finite()));
        }
    }
});
