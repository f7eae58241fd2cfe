//! `gaussian:n=N,alpha=A,corr=C,seed=S[,corr_v=CV,angle=DEG]` — a random Gaussian heightfield.
//!
//! Spectral synthesis on an N × N periodic grid over the unit cell: seeded white noise is
//! filtered in Fourier space by the square root of the spectrum of the Gaussian autocorrelation
//! σ² exp(−r²/C²), then scaled to RMS height σ = α C / 2. For that autocorrelation the slope
//! along each axis has variance 2σ²/C² = α²/2, i.e. per-axis RMS slope α/√2: the Beckmann
//! roughness α.
//!
//! Anisotropic and rotated: with `corr_v` the autocorrelation is σ² exp(−u²/C² − v²/CV²) in
//! axes (u, v) turned by `angle` from (x, y), so the slope variance is 2σ²/C² = α²/2 along u
//! and 2σ²/CV² across it: Beckmann α_u = α, α_v = α·C/CV, ψ = `angle`. The filter is applied
//! to the periodic spectrum, so the surface stays periodic over the unit cell. A finite, sampled, triangulated surface realizes a slightly different slope
//! distribution; [`crate::surface::stats`] measures the realized one, which every comparison
//! should use.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr_normal::standard_normal;
use rayon::prelude::*;
use rustfft::num_complex::Complex64;
use rustfft::FftPlanner;

use crate::error::{Error, Result};
use crate::surface::generate::grid::periodic_heightfield;
use crate::surface::Surface;

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Gaussian {
    pub n: usize,
    pub alpha: f64,
    pub corr: f64,
    pub seed: u64,
    /// The correlation length across the u axis (None: `corr`, isotropic).
    pub corr_v: Option<f64>,
    /// The u axis's angle from +x toward +y, degrees.
    pub angle_deg: f64,
}

impl Gaussian {
    /// The heights, row-major (`h[j * n + i]` at x = i/n, y = j/n).
    pub fn heights(&self) -> Vec<f64> {
        let n = self.n;
        let mut rng = ChaCha8Rng::seed_from_u64(self.seed);
        let mut field: Vec<Complex64> = (0..n * n)
            .map(|_| Complex64::new(standard_normal(&mut rng), 0.0))
            .collect();
        let mut planner = FftPlanner::new();
        let fwd = planner.plan_fft_forward(n);
        let inv = planner.plan_fft_inverse(n);
        fft2(&mut field, n, &*fwd);
        let (cu, cv) = (self.corr, self.corr_v.unwrap_or(self.corr));
        let (sn, cs) = self.angle_deg.to_radians().sin_cos();
        field.par_chunks_mut(n).enumerate().for_each(|(j, row)| {
            let ky = std::f64::consts::TAU * wrap(j, n);
            for (i, z) in row.iter_mut().enumerate() {
                let kx = std::f64::consts::TAU * wrap(i, n);
                let (ku, kv) = (kx * cs + ky * sn, -kx * sn + ky * cs);
                // √ of the spectrum of exp(−u²/C² − v²/CV²) ∝ exp(−(ku² C² + kv² CV²) / 4).
                *z *= (-(ku * ku * cu * cu + kv * kv * cv * cv) / 8.0).exp();
            }
        });
        let c = cu;
        field[0] = Complex64::new(0.0, 0.0);
        fft2(&mut field, n, &*inv);
        let mut h: Vec<f64> = field.iter().map(|z| z.re).collect();
        let mean = h.iter().sum::<f64>() / h.len() as f64;
        let rms = (h.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / h.len() as f64).sqrt();
        let sigma = self.alpha * c / 2.0;
        let k = if rms > 0.0 { sigma / rms } else { 0.0 };
        for v in &mut h {
            *v = (*v - mean) * k;
        }
        h
    }

    pub fn build(&self, name: &str) -> Result<Surface> {
        if !(self.alpha > 0.0 && self.alpha.is_finite()) {
            return Err(Error::new(name, "alpha must be a positive number"));
        }
        if !(self.corr > 0.0 && self.corr.is_finite())
            || self.corr_v.is_some_and(|c| !(c > 0.0 && c.is_finite()))
        {
            return Err(Error::new(
                name,
                "corr and corr_v must be positive lengths (the cell is 1 × 1)",
            ));
        }
        periodic_heightfield(name, self.n, self.n, 1.0, 1.0, &self.heights())
    }
}

/// Signed frequency of index i on an n-point periodic grid over a unit cell.
fn wrap(i: usize, n: usize) -> f64 {
    if i <= n / 2 {
        i as f64
    } else {
        i as f64 - n as f64
    }
}

/// The 2-D transform: rows in parallel, then the columns as the rows of the transpose. Each
/// line's transform is the same whatever thread runs it, so the heights do not depend on the
/// thread count.
fn fft2(a: &mut [Complex64], n: usize, fft: &dyn rustfft::Fft<f64>) {
    rows(a, n, fft);
    let mut t = transpose(a, n);
    rows(&mut t, n, fft);
    a.copy_from_slice(&transpose(&t, n));
}

fn rows(a: &mut [Complex64], n: usize, fft: &dyn rustfft::Fft<f64>) {
    let zero = Complex64::new(0.0, 0.0);
    a.par_chunks_mut(n).for_each_init(
        || vec![zero; fft.get_inplace_scratch_len()],
        |scratch, row| fft.process_with_scratch(row, scratch),
    );
}

/// The transpose of an n × n row-major matrix.
fn transpose(a: &[Complex64], n: usize) -> Vec<Complex64> {
    let mut t = vec![Complex64::new(0.0, 0.0); n * n];
    t.par_chunks_mut(n).enumerate().for_each(|(i, row)| {
        for (j, x) in row.iter_mut().enumerate() {
            *x = a[j * n + i];
        }
    });
    t
}

/// A standard normal sample by the Box–Muller transform (keeps the generator's output fixed by
/// this crate's code alone, whatever a distributions crate might change).
mod rand_distr_normal {
    use rand::Rng;

    pub fn standard_normal(rng: &mut impl Rng) -> f64 {
        let u1: f64 = 1.0 - rng.random::<f64>(); // (0, 1]
        let u2: f64 = rng.random::<f64>();
        (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
    }
}
