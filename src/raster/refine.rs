//! A coarse grid heightfield refined exactly for the compute kernels. The kernels snap a
//! view's corners to 1/256 pixel only while a cell spans under 32 pixels; larger cells are
//! snapped to 1/128 down to 1/8 pixel (`compute::subpixel_bits`), since their edge functions
//! must fit an i32, and cells over 1024 pixels are counted as drawn, at pixel centres. On a
//! grid whose every cell is that large, the snapping then moves every corner, and the error
//! no longer falls with R: `gaussian:n=2` erred by 3–8·10⁻⁵ rms at 1024²–4096² alike
//! (`docs/design.md`, "Coarse cells: the counts that wrapped").
//!
//! So such a grid is measured as the same surface on a finer grid: each cell cut into k × k
//! cells (k a power of two), the new points' heights interpolated on the parent's triangles.
//! With the split kept (`anti` or `main`), every new cell lies in one parent triangle or is
//! cut by the parent's diagonal along its own, so each new facet lies in a parent facet and
//! together they tile it: the surface, its visible area and its G1 are the parent's (up to the
//! heights' rounding, 10⁻¹⁶ relative). The counts of the new facets sum to their parent's
//! ([`Refined::parent_counts`]).

use crate::surface::height_grid::{HeightGrid, Split};
use crate::surface::Surface;
use facetvis_oracle::Boundary;

/// The most pixels a cell may span at the largest resolution before its grid is refined: at
/// 64, every cell is snapped to 1/64 pixel or finer (`compute::subpixel_bits`: 2 · 64 · 64 <
/// 16384). The floor showed from 1/16 pixel on: on `gaussian:n=N` at 4096², unrefined, the
/// study's p was 1.37 at 64 pixels a cell, 1.51 at 128, 1.20 at 256 and 0.88 at 512.
pub const CELL_PIXELS: f64 = 64.0;

/// The most cells a refined grid may have (2 M facets): past it the grid is left as it is.
pub const MOST_CELLS: usize = 1 << 20;

/// A surface refined k times along each axis, with what maps its facets to the parent's.
#[derive(Debug, Clone)]
pub struct Refined {
    pub surface: Surface,
    /// New cells a parent cell along each axis.
    pub k: usize,
    /// The parent's cells along x and y.
    cells: [usize; 2],
    split: Split,
}

/// `s` refined for the kernels, where it is a whole grid heightfield (no point missing) split
/// `anti` or `main`, its boundary is none or periodic (a window counts facets by their
/// centroids, which the new facets do not share), a cell would span over [`CELL_PIXELS`] at
/// `resolution`, and the finer grid fits [`MOST_CELLS`] and the memory; `None` where it is
/// measured as it is.
pub fn for_kernels(s: &Surface, boundary: &Boundary, resolution: u32) -> Option<Refined> {
    let origin = s.grid.as_ref()?;
    let g = &origin.grid;
    let whole = origin.left_out == 0
        && origin.filled == 0
        && s.triangles.len() == origin.full_facets()
        && crate::raster::order::GridOrder::of(s).is_some();
    if !whole || origin.split == Split::Centre || matches!(boundary, Boundary::Window { .. }) {
        return None;
    }
    let cells = [g.nx - 1, g.ny - 1];
    // The image spans the patch's larger side at most: a cell at most this many pixels.
    let extent = (cells[0] as f64 * g.dx).max(cells[1] as f64 * g.dy);
    let cell_pixels = f64::from(resolution) * g.dx.max(g.dy) / extent;
    let k = (cell_pixels / CELL_PIXELS).ceil().max(1.0) as usize;
    let k = k.next_power_of_two();
    let fine_cells = cells[0] * cells[1] * k * k;
    if k == 1 || fine_cells > MOST_CELLS {
        return None;
    }
    // Heights, positions and triangles of the finer grid; where they do not fit, the grid is
    // drawn as it is rather than refused.
    let bytes = (fine_cells as u64 + (cells[0] + cells[1]) as u64 * k as u64 + 1) * (8 + 24 + 24);
    if crate::memory::ensure_fits("refined grid", bytes).is_err() {
        return None;
    }
    let fine = refine_heights(g, origin.split, k);
    let mut surface = fine.mesh("refined", origin.split).ok()?;
    surface.period = s.period;
    Some(Refined {
        surface,
        k,
        cells,
        split: origin.split,
    })
}

/// The heights of `g` on a grid k times finer, interpolated on the parent's triangles.
fn refine_heights(g: &HeightGrid, split: Split, k: usize) -> HeightGrid {
    let (nx, ny) = ((g.nx - 1) * k + 1, (g.ny - 1) * k + 1);
    let z = |i: usize, j: usize| g.z[j * g.nx + i];
    let mut heights = Vec::with_capacity(nx * ny);
    for jj in 0..ny {
        for ii in 0..nx {
            // The parent cell, the last row and column in the one before them.
            let (i, a) = ((ii / k).min(g.nx - 2), ii - (ii / k).min(g.nx - 2) * k);
            let (j, b) = ((jj / k).min(g.ny - 2), jj - (jj / k).min(g.ny - 2) * k);
            let (u, v) = (a as f64 / k as f64, b as f64 / k as f64);
            let [z00, z10, z01, z11] = [z(i, j), z(i + 1, j), z(i, j + 1), z(i + 1, j + 1)];
            let h = match split {
                // Triangles (0,0) (1,0) (0,1) and (1,0) (1,1) (0,1).
                Split::Anti if a + b <= k => z00 + u * (z10 - z00) + v * (z01 - z00),
                Split::Anti => z11 + (1.0 - u) * (z01 - z11) + (1.0 - v) * (z10 - z11),
                // Triangles (0,0) (1,0) (1,1) and (0,0) (1,1) (0,1).
                _ if a >= b => z00 + u * (z10 - z00) + v * (z11 - z10),
                _ => z00 + u * (z11 - z01) + v * (z01 - z00),
            };
            // The parent's own points keep their heights exactly.
            let h = match (a, b) {
                (0, 0) => z00,
                (a, 0) if a == k => z10,
                (0, b) if b == k => z01,
                (a, b) if a == k && b == k => z11,
                _ => h,
            };
            heights.push(h);
        }
    }
    HeightGrid {
        nx,
        ny,
        dx: g.dx / k as f64,
        dy: g.dy / k as f64,
        z: heights,
    }
}

impl Refined {
    /// The parent facets `n` new ones make (each parent makes k² that face as it does).
    pub fn parent_facets(&self, n: usize) -> usize {
        n / (self.k * self.k)
    }

    /// Per parent facet, the sum of its new facets' counts (`counts` in the refined mesh's
    /// order: cell by cell, row by row, the split's triangles in turn).
    pub fn parent_counts(&self, counts: &[u32]) -> Vec<u32> {
        let k = self.k;
        let fine_row = self.cells[0] * k;
        let mut out = vec![0u32; self.cells[0] * self.cells[1] * 2];
        for (f, &c) in counts.iter().enumerate() {
            let (cell, slot) = (f / 2, f % 2);
            let (ii, jj) = (cell % fine_row, cell / fine_row);
            let (a, b) = (ii % k, jj % k);
            let parent_slot = match self.split {
                // Below the parent's anti-diagonal, above it, or cut by it along its own.
                Split::Anti if a + b + 1 < k => 0,
                Split::Anti if a + b + 1 > k => 1,
                // Right of the main diagonal, left of it, or cut by it.
                Split::Main if a > b => 0,
                Split::Main if a < b => 1,
                _ => slot,
            };
            let parent_cell = (jj / k) * self.cells[0] + ii / k;
            out[parent_cell * 2 + parent_slot] += c;
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use facetvis_oracle::visible_areas;

    fn grid(split: Split) -> Surface {
        let z = vec![0.0, 0.7, 0.1, 0.4, -0.3, 0.9, 0.2, 0.5, -0.1];
        HeightGrid::new("g", 3, 3, 1.0, 0.5, z)
            .unwrap()
            .mesh("g", split)
            .unwrap()
    }

    /// The refined grid is the same surface: the oracle's visible areas and G1 agree to
    /// rounding, from steep to grazing, split either way; and each parent facet's count is
    /// the sum of its k² new facets'.
    #[test]
    fn a_refined_grid_is_the_same_surface() {
        for split in [Split::Anti, Split::Main] {
            let s = grid(split);
            let f = for_kernels(&s, &Boundary::None, 4096).expect("coarse");
            assert_eq!(f.k, 32, "{split:?}");
            assert_eq!(f.surface.triangles.len(), s.triangles.len() * f.k * f.k);
            for (theta, phi) in [(0.0, 0.0), (40.0, 30.0), (75.0, 200.0), (85.0, 300.0)] {
                let omega = crate::direction::Direction::new(theta, phi)
                    .unwrap()
                    .omega();
                let a = visible_areas(&s.positions, &s.triangles, omega, &Boundary::None).unwrap();
                let (p, t) = (&f.surface.positions, &f.surface.triangles);
                let b = visible_areas(p, t, omega, &Boundary::None).unwrap();
                let (va, vb): (f64, f64) = (a.visible.iter().sum(), b.visible.iter().sum());
                // The new heights are rounded interpolations: 10⁻¹² apart at grazing angles,
                // where a wrong interpolation moves them by 10⁻².
                let off = (va - vb).abs() / va;
                assert!(off < 1e-10, "{split:?} θ {theta}: {va} {vb}");
                let g = (a.g1().unwrap(), b.g1().unwrap());
                assert!((g.0 - g.1).abs() < 1e-10, "{split:?} θ {theta}: {g:?}");
            }
            // Each new facet counts its parent's index + 1: the parent gets k² times that.
            let k = f.k;
            let parent_of = |n: usize| -> u32 {
                let fine_row = 2 * k;
                let (cell, slot) = (n / 2, n % 2);
                let (ii, jj) = (cell % fine_row, cell / fine_row);
                let (a, b) = (ii % k, jj % k);
                // The new facet's centroid within its cell, by the split's pattern.
                let (cu, cv) = match (split, slot) {
                    (Split::Anti, 0) => (1.0 / 3.0, 1.0 / 3.0),
                    (Split::Anti, _) => (2.0 / 3.0, 2.0 / 3.0),
                    (_, 0) => (2.0 / 3.0, 1.0 / 3.0),
                    _ => (1.0 / 3.0, 2.0 / 3.0),
                };
                let (u, v) = ((a as f64 + cu) / k as f64, (b as f64 + cv) / k as f64);
                let upper = match split {
                    Split::Anti => u + v > 1.0,
                    _ => v > u,
                };
                ((jj / k * 2 + ii / k) * 2 + usize::from(upper)) as u32 + 1
            };
            let counts: Vec<u32> = (0..f.surface.triangles.len()).map(parent_of).collect();
            let parents = f.parent_counts(&counts);
            let kk = (f.k * f.k) as u32;
            let want: Vec<u32> = (1..=s.triangles.len() as u32).map(|i| i * kk).collect();
            assert_eq!(parents, want, "{split:?}");
        }
    }

    /// Left as it is: a grid fine enough, a window, points missing, the centre split.
    #[test]
    fn only_coarse_whole_grids_are_refined() {
        let s = grid(Split::Anti);
        assert!(for_kernels(&s, &Boundary::None, 128).is_none());
        let window = Boundary::Window {
            x: [0.0, 1.0],
            y: [0.0, 0.5],
        };
        assert!(for_kernels(&s, &window, 4096).is_none());
        assert!(for_kernels(&grid(Split::Centre), &Boundary::None, 4096).is_none());
        let mut z = vec![0.0; 9];
        z[4] = f64::NAN;
        let holes = HeightGrid::new("h", 3, 3, 1.0, 1.0, z)
            .unwrap()
            .mesh("h", Split::Anti)
            .unwrap();
        assert!(for_kernels(&holes, &Boundary::None, 4096).is_none());
    }
}
