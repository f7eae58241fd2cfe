//! Mesh builders for the oracle's tests (the main crate's generators are not reachable here).
#![allow(dead_code)]

pub mod reference;

/// A periodic heightfield on an n×n grid over [0, lx)×[0, ly): (n+1)² vertices, the last row and
/// column repeating the first (heights match exactly), two counter-clockwise triangles a cell.
pub fn heightfield(
    n: usize,
    lx: f64,
    ly: f64,
    h: impl Fn(usize, usize) -> f64,
) -> (Vec<[f64; 3]>, Vec<[u32; 3]>) {
    let mut pos = Vec::with_capacity((n + 1) * (n + 1));
    for j in 0..=n {
        for i in 0..=n {
            pos.push([
                lx * i as f64 / n as f64,
                ly * j as f64 / n as f64,
                h(i % n, j % n),
            ]);
        }
    }
    let mut tri = Vec::with_capacity(2 * n * n);
    let id = |i: usize, j: usize| (j * (n + 1) + i) as u32;
    for j in 0..n {
        for i in 0..n {
            tri.push([id(i, j), id(i + 1, j), id(i + 1, j + 1)]);
            tri.push([id(i, j), id(i + 1, j + 1), id(i, j + 1)]);
        }
    }
    (pos, tri)
}

/// A smooth periodic random-looking heightfield: a seeded sum of sines, RMS slope about `slope`.
pub fn bumpy(n: usize, seed: u64, slope: f64) -> (Vec<[f64; 3]>, Vec<[u32; 3]>) {
    let mut s = seed
        .wrapping_mul(6364136223846793005)
        .wrapping_add(1442695040888963407);
    let mut rnd = || {
        s = s
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((s >> 11) as f64) / ((1u64 << 53) as f64)
    };
    let waves: Vec<(f64, f64, f64, f64)> = (0..12)
        .map(|_| {
            let kx = (rnd() * 9.0).floor() + 1.0;
            let ky = (rnd() * 9.0).floor() - 4.0;
            (kx, ky, rnd() * std::f64::consts::TAU, 1.0)
        })
        .collect();
    let norm: f64 = waves
        .iter()
        .map(|w| (w.0 * w.0 + w.1 * w.1) * 0.5)
        .sum::<f64>()
        .sqrt()
        * std::f64::consts::TAU;
    let amp = slope / norm;
    heightfield(n, 1.0, 1.0, |i, j| {
        let (x, y) = (i as f64 / n as f64, j as f64 / n as f64);
        waves
            .iter()
            .map(|w| amp * (std::f64::consts::TAU * (w.0 * x + w.1 * y) + w.2).sin())
            .sum()
    })
}

pub fn dir(theta_deg: f64, phi_deg: f64) -> [f64; 3] {
    let (t, p) = (theta_deg.to_radians(), phi_deg.to_radians());
    [t.sin() * p.cos(), t.sin() * p.sin(), t.cos()]
}
