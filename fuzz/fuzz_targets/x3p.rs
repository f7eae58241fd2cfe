#![no_main]
use libfuzzer_sys::fuzz_target;

// X3P archives: any bytes must give a surface or a one-line error, never a panic.
fuzz_target!(|data: &[u8]| {
    let opts = facetvis::surface::spec::LoadOptions::default();
    if let Ok(s) = facetvis::surface::spec::parse_file("fuzz.x3p", data, &opts) {
        assert!(s.facet_count() >= 1);
    }
});
