//! The exact oracle's speed on Gaussian heightfields (periodic: the infinite surface), in
//! facets per second, per-facet results included. `cargo bench --bench exact`.

use divan::counter::ItemsCount;
use divan::Bencher;
use facetvis::direction::Direction;
use facetvis_oracle::{visible_areas, Boundary};

mod common;

/// The allocator the `facetvis` binary uses, so that the figures are the ones users get.
#[global_allocator]
static GLOBAL: mimalloc::MiMalloc = mimalloc::MiMalloc;

fn main() {
    divan::main();
}

#[divan::bench(args = [64, 128, 256, 512], consts = [30, 60, 80], sample_count = 5, sample_size = 1)]
fn gaussian_periodic<const THETA: u32>(bencher: Bencher, n: usize) {
    let s = common::gaussian(n);
    let omega = Direction::new(THETA as f64, 30.0).unwrap().omega();
    let b = Boundary::Periodic { lx: 1.0, ly: 1.0 };
    bencher
        .counter(ItemsCount::new(s.facet_count()))
        .bench(|| visible_areas(divan::black_box(&s.positions), &s.triangles, omega, &b).unwrap());
}
