#![no_main]
use libfuzzer_sys::fuzz_target;

// FRT MicroProf files: any bytes must give a surface or a one-line error, never a panic.
fuzz_target!(|data: &[u8]| {
    let opts = facetvis::surface::spec::LoadOptions::default();
    match facetvis::surface::spec::parse_file("fuzz.frt", data, &opts) {
        Ok(s) => assert!(s.facet_count() >= 1),
        Err(e) => assert!(!e.to_string().contains('\n')),
    }
});
