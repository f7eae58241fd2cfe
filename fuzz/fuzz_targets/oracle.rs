//! The oracle on meshes made from the fuzzer's bytes (coordinates on a coarse lattice, to hit
//! degeneracies): an answer or an error, never a panic; an answer obeys its invariants.
#![no_main]
use facetvis_oracle::{visible_areas, Boundary};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if data.len() < 4 {
        return;
    }
    let (head, rest) = data.split_at(3);
    let omega = [head[0] as f64 / 64.0 - 2.0, head[1] as f64 / 64.0 - 2.0, head[2] as f64 / 64.0 + 0.01];
    let pos: Vec<[f64; 3]> = rest.chunks_exact(3).map(|c| [c[0] as f64 / 16.0, c[1] as f64 / 16.0, (c[2] % 32) as f64 / 16.0]).collect();
    if pos.len() < 3 {
        return;
    }
    let n = pos.len() as u32;
    let tri: Vec<[u32; 3]> = rest.chunks_exact(3).map(|c| [c[0] as u32 % n, c[1] as u32 % n, c[2] as u32 % n]).collect();
    if let Ok(v) = visible_areas(&pos, &tri, omega, &Boundary::None) {
        assert!(v.visible_area <= v.projected_area + v.error_bound + 1e-12);
        assert!(v.visible.iter().all(|a| *a >= -v.error_bound));
        assert!(v.error_bound.is_finite());
    }
});
