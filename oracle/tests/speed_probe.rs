mod common;
use common::*;
use facetvis_oracle::*;

#[test]
#[ignore]
fn probe() {
    for n in [64usize, 128, 256] {
        let (p, t) = bumpy(n, 7, 0.5);
        for th in [30.0, 60.0, 80.0] {
            let t0 = std::time::Instant::now();
            let v = visible_areas(
                &p,
                &t,
                dir(th, 20.0),
                &Boundary::Periodic { lx: 1.0, ly: 1.0 },
            )
            .unwrap();
            let dt = t0.elapsed().as_secs_f64();
            let cos = dir(th, 20.0)[2];
            println!(
                "n={n} th={th} facets={} {:.0} f/s g1={:.6} vis={:.12} A cos={:.12} bound={:.2e}",
                t.len(),
                t.len() as f64 / dt,
                v.g1().unwrap(),
                v.visible_area,
                cos,
                v.error_bound
            );
        }
    }
}
