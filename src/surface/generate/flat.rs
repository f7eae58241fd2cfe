//! `flat:n=N` — the plane z = 0 on an N × N grid over the unit cell.

use crate::error::Result;
use crate::surface::generate::grid::periodic_heightfield;
use crate::surface::Surface;

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Flat {
    pub n: usize,
}

impl Flat {
    pub fn build(&self, name: &str) -> Result<Surface> {
        periodic_heightfield(name, self.n, self.n, 1.0, 1.0, &vec![0.0; self.n * self.n])
    }
}
