//! A regular grid of heights with possibly missing points, and the triangle mesh it makes.
//!
//! Point (i, j) of an nx × ny grid is the vertex (i·dx, j·dy, z[j·nx + i]): x varies fastest,
//! as ISO 5436-2 (X3P) stores it. A non-finite height (NaN, ±inf) is a missing point.
//!
//! Each cell (i, j)–(i+1, j+1) becomes counter-clockwise triangles by the [`Split`]:
//! - `anti` (the default): (i, j), (i+1, j), (i, j+1) and (i+1, j), (i+1, j+1), (i, j+1), split
//!   along (i+1, j)–(i, j+1);
//! - `main`: (i, j), (i+1, j), (i+1, j+1) and (i, j), (i+1, j+1), (i, j+1), split along
//!   (i, j)–(i+1, j+1) (the split of the built-in generators);
//! - `centre`: four triangles around a centre vertex ((i+½)·dx, (j+½)·dy, mean of the four
//!   corner heights), one on each cell side.
//!
//! Missing points: a triangle with a missing corner is **left out** (neither counted nor
//! occluding); with `centre` the whole cell is. Vertices that no kept triangle uses are dropped,
//! so the mesh holds only measured geometry. [`HeightGrid::fill_missing`] fills missing points
//! first instead, by harmonic (Laplace) interpolation from the measured ones.

use std::sync::Arc;

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::surface::Surface;

/// Heights on a regular grid; `z[j * nx + i]` is the height at (i·dx, j·dy).
#[derive(Debug, Clone, PartialEq)]
pub struct HeightGrid {
    pub nx: usize,
    pub ny: usize,
    pub dx: f64,
    pub dy: f64,
    pub z: Vec<f64>,
}

/// How a grid cell is cut into triangles (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Split {
    #[default]
    Anti,
    Main,
    Centre,
}

impl Split {
    /// The cell's triangles, each as three of its corners 0..4 = (i, j), (i+1, j), (i+1, j+1),
    /// (i, j+1), and 4 = the centre; counter-clockwise, in the order the mesh lists them.
    pub fn pattern(self) -> &'static [[usize; 3]] {
        match self {
            Split::Anti => &[[0, 1, 3], [1, 2, 3]],
            Split::Main => &[[0, 1, 2], [0, 2, 3]],
            Split::Centre => &[[0, 1, 4], [1, 2, 4], [2, 3, 4], [3, 0, 4]],
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            Split::Anti => "anti",
            Split::Main => "main",
            Split::Centre => "centre",
        }
    }
}

/// What a grid surface remembers of the grid it was built from: enough to export it again and
/// to report what was left out.
#[derive(Debug, Clone, PartialEq)]
pub struct GridOrigin {
    pub grid: HeightGrid,
    pub split: Split,
    /// Triangles left out because a corner is missing.
    pub left_out: usize,
    /// Missing points filled before meshing (`fill_missing`).
    pub filled: usize,
    /// What a scan file says about itself (X3P), for `info`.
    pub scan: Option<crate::surface::scan_info::ScanInfo>,
    /// Whether the grid was found in a mesh read as triangles (an OBJ file) rather than read
    /// as a grid ([`crate::surface::lattice`]).
    pub from_mesh: bool,
}

impl GridOrigin {
    /// Triangles the grid makes when no point is missing.
    pub fn full_facets(&self) -> usize {
        let cells = (self.grid.nx - 1) * (self.grid.ny - 1);
        cells * if self.split == Split::Centre { 4 } else { 2 }
    }
}

impl HeightGrid {
    /// Checks the shape: at least 2 × 2 points, positive finite spacing, nx·ny heights.
    pub fn new(name: &str, nx: usize, ny: usize, dx: f64, dy: f64, z: Vec<f64>) -> Result<Self> {
        if nx < 2 || ny < 2 {
            return Err(Error::new(
                name,
                format!("a height grid needs at least 2 × 2 points, this one is {nx} × {ny}"),
            ));
        }
        if !(dx > 0.0 && dx.is_finite() && dy > 0.0 && dy.is_finite()) {
            return Err(Error::new(
                name,
                format!("grid spacing {dx} × {dy} must be positive and finite"),
            ));
        }
        if nx.checked_mul(ny) != Some(z.len()) {
            return Err(Error::new(
                name,
                format!("{} heights for a {nx} × {ny} grid", z.len()),
            ));
        }
        Ok(HeightGrid { nx, ny, dx, dy, z })
    }

    pub fn missing(&self) -> usize {
        self.z.iter().filter(|v| !v.is_finite()).count()
    }

    /// Builds the mesh (see the module docs); the surface remembers this grid.
    pub fn mesh(self, name: &str, split: Split) -> Result<Surface> {
        self.mesh_with(name, split, 0, None)
    }

    pub(crate) fn mesh_with(
        self,
        name: &str,
        split: Split,
        filled: usize,
        scan: Option<crate::surface::scan_info::ScanInfo>,
    ) -> Result<Surface> {
        let (nx, ny) = (self.nx, self.ny);
        let ok = |i: usize, j: usize| self.z[j * nx + i].is_finite();
        let corners = |i: usize, j: usize| [(i, j), (i + 1, j), (i + 1, j + 1), (i, j + 1)];
        let pattern = split.pattern();
        // Which triangles are kept, and which grid points they use.
        let mut used = vec![false; nx * ny];
        let mut keep = Vec::with_capacity((nx - 1) * (ny - 1) * pattern.len());
        let mut left_out = 0;
        for j in 0..ny - 1 {
            for i in 0..nx - 1 {
                let c = corners(i, j);
                let cell_ok = c.iter().all(|&(a, b)| ok(a, b));
                for t in pattern {
                    let kept = if split == Split::Centre {
                        cell_ok
                    } else {
                        t.iter().all(|&k| ok(c[k].0, c[k].1))
                    };
                    keep.push(kept);
                    if kept {
                        for &k in t.iter().filter(|&&k| k < 4) {
                            used[c[k].1 * nx + c[k].0] = true;
                        }
                    } else {
                        left_out += 1;
                    }
                }
            }
        }
        if left_out == keep.len() {
            return Err(Error::new(
                name,
                "no triangle has three measured corners (every cell has a missing point)",
            ));
        }
        // Grid vertices in grid order, then the centre vertices in cell order.
        let mut index = vec![u32::MAX; nx * ny];
        let mut pos = Vec::with_capacity(used.iter().filter(|&&u| u).count());
        for j in 0..ny {
            for i in 0..nx {
                if used[j * nx + i] {
                    index[j * nx + i] = to_u32(name, pos.len())?;
                    pos.push([i as f64 * self.dx, j as f64 * self.dy, self.z[j * nx + i]]);
                }
            }
        }
        let mut tri = Vec::with_capacity(keep.len() - left_out);
        let mut k = 0;
        for j in 0..ny - 1 {
            for i in 0..nx - 1 {
                let c = corners(i, j);
                let mut centre = None;
                for t in pattern {
                    k += 1;
                    if !keep[k - 1] {
                        continue;
                    }
                    let mut v = [0u32; 3];
                    for (slot, &corner) in v.iter_mut().zip(t) {
                        *slot = if corner < 4 {
                            index[c[corner].1 * nx + c[corner].0]
                        } else {
                            *centre.get_or_insert_with(|| {
                                let zc = c.iter().map(|&(a, b)| self.z[b * nx + a]).sum::<f64>();
                                pos.push([
                                    (i as f64 + 0.5) * self.dx,
                                    (j as f64 + 0.5) * self.dy,
                                    0.25 * zc,
                                ]);
                                (pos.len() - 1) as u32
                            })
                        };
                    }
                    tri.push(v);
                }
            }
        }
        to_u32(name, pos.len())?;
        let mut s = Surface::new(name, pos, tri, None)?;
        s.grid = Some(Arc::new(GridOrigin {
            grid: self,
            split,
            left_out,
            filled,
            scan,
            from_mesh: false,
        }));
        Ok(s)
    }

    /// Fills every missing point by harmonic interpolation: the filled heights solve the
    /// discrete Laplace equation (each filled point is the mean of its 4-neighbours inside the
    /// grid) with the measured points held fixed. Deterministic (a fixed-order conjugate-gradient
    /// solve). Returns how many points were filled; a grid with no measured point is an error.
    pub fn fill_missing(&mut self, name: &str) -> Result<usize> {
        let unknown: Vec<usize> = (0..self.z.len())
            .filter(|&k| !self.z[k].is_finite())
            .collect();
        if unknown.is_empty() {
            return Ok(0);
        }
        if unknown.len() == self.z.len() {
            return Err(Error::new(
                name,
                "every point is missing: nothing to fill the holes from",
            ));
        }
        let filled = harmonic_fill(self.nx, self.ny, &mut self.z, &unknown);
        if !filled {
            return Err(Error::new(
                name,
                "the hole filling did not converge (a hole with no measured neighbour?)",
            ));
        }
        Ok(unknown.len())
    }
}

fn to_u32(name: &str, n: usize) -> Result<u32> {
    u32::try_from(n).map_err(|_| Error::new(name, "more than 2^32 − 1 vertices"))
}

/// Solves L·u = b on the unknown points by conjugate gradients, where row p of L is
/// deg(p)·u_p − Σ u_q over unknown neighbours q, and b_p is the sum of the measured neighbours.
/// Every connected hole touches a measured point (the grid is connected and not all missing),
/// so L is symmetric positive definite. Writes the solution into `z`; false if it diverged.
fn harmonic_fill(nx: usize, ny: usize, z: &mut [f64], unknown: &[usize]) -> bool {
    let n = unknown.len();
    let mut slot = vec![usize::MAX; z.len()];
    for (s, &k) in unknown.iter().enumerate() {
        slot[k] = s;
    }
    // Neighbours of each unknown: (degree, unknown neighbour slots, known sum).
    let mut deg = vec![0.0; n];
    let mut nbr: Vec<[usize; 4]> = vec![[usize::MAX; 4]; n];
    let mut b = vec![0.0; n];
    for (s, &k) in unknown.iter().enumerate() {
        let (i, j) = (k % nx, k / nx);
        let around = [
            (i > 0).then(|| k - 1),
            (i + 1 < nx).then(|| k + 1),
            (j > 0).then(|| k - nx),
            (j + 1 < ny).then(|| k + nx),
        ];
        for (d, q) in around.into_iter().enumerate() {
            let Some(q) = q else { continue };
            deg[s] += 1.0;
            if slot[q] != usize::MAX {
                nbr[s][d] = slot[q];
            } else {
                b[s] += z[q];
            }
        }
    }
    let apply = |u: &[f64], out: &mut [f64]| {
        for s in 0..n {
            let mut v = deg[s] * u[s];
            for &q in nbr[s].iter().filter(|&&q| q != usize::MAX) {
                v -= u[q];
            }
            out[s] = v;
        }
    };
    let dot = |a: &[f64], c: &[f64]| a.iter().zip(c).map(|(x, y)| x * y).sum::<f64>();
    // Start from the mean of the measured heights; Jacobi-preconditioned CG.
    let known: Vec<f64> = z.iter().copied().filter(|v| v.is_finite()).collect();
    let mean = known.iter().sum::<f64>() / known.len() as f64;
    let mut u = vec![mean; n];
    let mut au = vec![0.0; n];
    apply(&u, &mut au);
    let mut r: Vec<f64> = (0..n).map(|s| b[s] - au[s]).collect();
    let mut zr: Vec<f64> = (0..n).map(|s| r[s] / deg[s]).collect();
    let mut p = zr.clone();
    let mut rz = dot(&r, &zr);
    let scale = dot(&b, &b)
        .max(mean * mean * n as f64)
        .max(f64::MIN_POSITIVE);
    let mut ap = vec![0.0; n];
    let mut converged = false;
    for _ in 0..(10 * n + 100) {
        if dot(&r, &r) <= 1e-28 * scale {
            converged = true;
            break;
        }
        apply(&p, &mut ap);
        let pap = dot(&p, &ap);
        if pap <= 0.0 || !pap.is_finite() {
            break;
        }
        let a = rz / pap;
        for s in 0..n {
            u[s] += a * p[s];
            r[s] -= a * ap[s];
            zr[s] = r[s] / deg[s];
        }
        let rz_new = dot(&r, &zr);
        let beta = rz_new / rz;
        rz = rz_new;
        for s in 0..n {
            p[s] = zr[s] + beta * p[s];
        }
    }
    // A solve that stalls at round-off is still the harmonic fill to working precision.
    let residual_ok = dot(&r, &r) <= 1e-20 * scale;
    if !(converged || residual_ok) || u.iter().any(|v| !v.is_finite()) {
        return false;
    }
    for (s, &k) in unknown.iter().enumerate() {
        z[k] = u[s];
    }
    true
}

#[cfg(test)]
mod tests {
    use super::*;

    fn grid(nx: usize, ny: usize, z: Vec<f64>) -> HeightGrid {
        HeightGrid::new("t", nx, ny, 1.0, 2.0, z).unwrap()
    }

    #[test]
    fn splits_cover_the_cell_counter_clockwise() {
        for split in [Split::Anti, Split::Main, Split::Centre] {
            let s = grid(3, 3, vec![0.0, 1.0, 0.5, 2.0, 0.0, 1.0, 0.3, 0.2, 0.1])
                .mesh("t", split)
                .unwrap();
            // Every triangle faces up and together they cover the 2 × 4 extent once.
            let xy: f64 = (0..s.facet_count()).map(|i| s.area_vector(i)[2]).sum();
            assert!((0..s.facet_count()).all(|i| s.area_vector(i)[2] > 0.0));
            assert!((xy - 8.0).abs() < 1e-12, "{split:?}: {xy}");
            assert_eq!(
                s.facet_count(),
                4 * if split == Split::Centre { 4 } else { 2 }
            );
        }
    }

    #[test]
    fn anti_and_main_cut_along_the_named_diagonals() {
        let s = grid(2, 2, vec![0.0; 4]).mesh("t", Split::Anti).unwrap();
        // Shared edge of the two triangles: (1, 0)–(0, 1) for anti.
        assert_eq!(s.triangles, vec![[0, 1, 2], [1, 3, 2]]);
        let s = grid(2, 2, vec![0.0; 4]).mesh("t", Split::Main).unwrap();
        assert_eq!(s.triangles, vec![[0, 1, 3], [0, 3, 2]]);
        assert_eq!(s.positions[3], [1.0, 2.0, 0.0]);
    }

    #[test]
    fn a_missing_point_leaves_out_the_triangles_it_touches() {
        // 3 × 3 grid, centre point missing: with anti every one of the 8 triangles but the
        // two that avoid (1, 1) is left out — (0,0),(1,0),(0,1) and (2,1),(2,2),(1,2).
        let mut z = vec![0.0; 9];
        z[4] = f64::NAN;
        let s = grid(3, 3, z.clone()).mesh("t", Split::Anti).unwrap();
        assert_eq!(s.facet_count(), 2);
        assert_eq!(s.grid.as_ref().unwrap().left_out, 6);
        assert_eq!(s.positions.len(), 6, "unused vertices are dropped");
        let s = grid(3, 3, z.clone()).mesh("t", Split::Main).unwrap();
        assert_eq!(s.facet_count(), 2);
        assert!(
            grid(3, 3, z).mesh("t", Split::Centre).is_err(),
            "every cell loses"
        );
    }

    #[test]
    fn harmonic_fill_reproduces_a_plane_and_is_the_neighbour_mean() {
        // A plane is harmonic: the fill must reproduce it exactly (to round-off).
        let (nx, ny) = (9, 7);
        let plane = |i: usize, j: usize| 0.3 * i as f64 - 0.7 * j as f64 + 2.0;
        let mut z: Vec<f64> = (0..nx * ny).map(|k| plane(k % nx, k / nx)).collect();
        for k in [10, 11, 12, 20, 21, 30] {
            z[k] = f64::NAN;
        }
        let mut g = grid(nx, ny, z);
        assert_eq!(g.fill_missing("t").unwrap(), 6);
        for k in 0..nx * ny {
            assert!((g.z[k] - plane(k % nx, k / nx)).abs() < 1e-10, "point {k}");
        }
        // A bump: the filled point is the mean of its four neighbours.
        let mut z = vec![0.0; 25];
        z[7] = 4.0;
        z[12] = f64::NAN;
        let mut g = grid(5, 5, z);
        g.fill_missing("t").unwrap();
        assert!((g.z[12] - 1.0).abs() < 1e-12);
        let mut g = grid(2, 2, vec![f64::NAN; 4]);
        assert!(g.fill_missing("t").is_err());
    }
}
