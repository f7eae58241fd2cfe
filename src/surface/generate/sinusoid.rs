//! `sinusoid:amplitude=A,wavelength=W,n=N` — the corrugation z = A sin(2π x / W), constant in y.
//!
//! The cell is square with side L = k·W, k = max(1, round(1/W)) whole wavelengths (the whole
//! number nearest to the unit cell), sampled on an N × N grid.

use crate::error::Result;
use crate::surface::generate::grid::periodic_heightfield;
use crate::surface::Surface;

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sinusoid {
    pub amplitude: f64,
    pub wavelength: f64,
    pub n: usize,
}

impl Sinusoid {
    pub fn cell(&self) -> f64 {
        (1.0 / self.wavelength).round().max(1.0) * self.wavelength
    }

    pub fn build(&self, name: &str) -> Result<Surface> {
        let l = self.cell();
        let n = self.n;
        let mut h = vec![0.0; n * n];
        for j in 0..n {
            for i in 0..n {
                let x = l * i as f64 / n as f64;
                h[j * n + i] = self.amplitude * (std::f64::consts::TAU * x / self.wavelength).sin();
            }
        }
        periodic_heightfield(name, n, n, l, l, &h)
    }
}
