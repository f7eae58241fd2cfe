//! A periodic heightfield mesh on a regular grid.

use crate::error::Result;
use crate::surface::height_grid::{GridOrigin, HeightGrid, Split};
use crate::surface::Surface;

/// Heights `h[j * nx + i]` on an nx × ny grid over `[0, lx) × [0, ly)`; the mesh has
/// (nx+1)(ny+1) vertices, the last column and row repeating the first, so the wrapping edges
/// match exactly; two counter-clockwise triangles per cell, split along (i, j)–(i+1, j+1).
pub fn periodic_heightfield(
    name: &str,
    nx: usize,
    ny: usize,
    lx: f64,
    ly: f64,
    h: &[f64],
) -> Result<Surface> {
    debug_assert_eq!(h.len(), nx * ny);
    let mut pos = Vec::with_capacity((nx + 1) * (ny + 1));
    for j in 0..=ny {
        // x = lx·i/nx exactly at i = nx, so wrapped vertices differ by exactly (lx, 0).
        let y = if j == ny {
            ly
        } else {
            ly * j as f64 / ny as f64
        };
        for i in 0..=nx {
            let x = if i == nx {
                lx
            } else {
                lx * i as f64 / nx as f64
            };
            pos.push([x, y, h[(j % ny) * nx + (i % nx)]]);
        }
    }
    let id = |i: usize, j: usize| (j * (nx + 1) + i) as u32;
    let mut tri = Vec::with_capacity(2 * nx * ny);
    for j in 0..ny {
        for i in 0..nx {
            tri.push([id(i, j), id(i + 1, j), id(i + 1, j + 1)]);
            tri.push([id(i, j), id(i + 1, j + 1), id(i, j + 1)]);
        }
    }
    let mut s = Surface::new(name, pos, tri, Some([lx, ly]))?;
    // As a grid of (nx+1) × (ny+1) points split along the main diagonal (what `export` writes;
    // read back as a finite patch with `--split main`, it is this mesh up to the rounding of
    // i·dx against lx·i/nx).
    let z = s.positions.iter().map(|p| p[2]).collect();
    s.grid = Some(std::sync::Arc::new(GridOrigin {
        grid: HeightGrid::new(name, nx + 1, ny + 1, lx / nx as f64, ly / ny as f64, z)?,
        split: Split::Main,
        left_out: 0,
        filled: 0,
        scan: None,
        from_mesh: false,
    }));
    Ok(s)
}
