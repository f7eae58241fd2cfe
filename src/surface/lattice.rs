//! Grid heightfields found in meshes read as triangles (OBJ files): a mesh whose vertices are
//! the points of a regular lattice in x and y, one vertex a point, with two triangles a cell
//! cut along the same diagonal throughout, counter-clockwise from above, is laid out as the
//! grid's own mesh (vertices in grid order, facets in cell order, each with its cell's corners
//! in the split's order) and remembers that grid. It is then measured as a grid is (the raster's
//! front-to-back strategies, `export` to X3P), with the same coordinates: only the order of
//! the vertices, of the facets and of each facet's corners (a rotation) changes, never a
//! number. Any other mesh is kept exactly as read.

use std::sync::Arc;

use crate::surface::height_grid::{GridOrigin, HeightGrid, Split};
use crate::surface::Surface;

/// Relative departure from a regular lattice tolerated in x and y (decimal rounding of the
/// coordinates a file writes): a point's coordinate within this share of the spacing of
/// `x0 + i·dx`.
const REGULAR: f64 = 1e-6;

/// The mesh laid out as the grid heightfield it is, or unchanged where it is none.
pub fn as_grid(name: &str, s: Surface) -> Surface {
    if s.grid.is_some() || s.period.is_some() {
        return s;
    }
    match layout(name, &s) {
        Some(g) => g,
        None => s,
    }
}

/// The sorted distinct values of one coordinate, if they are a regular lattice.
fn axis(s: &Surface, k: usize) -> Option<(Vec<f64>, f64)> {
    let mut v: Vec<f64> = s.positions.iter().map(|p| p[k]).collect();
    v.sort_by(f64::total_cmp);
    v.dedup();
    let n = v.len();
    if n < 2 {
        return None;
    }
    let d = (v[n - 1] - v[0]) / (n - 1) as f64;
    let regular = v
        .iter()
        .enumerate()
        .all(|(i, &x)| (x - (v[0] + i as f64 * d)).abs() <= REGULAR * d);
    (d > 0.0 && regular).then_some((v, d))
}

/// The grid's layout of the mesh, where it is one (see the module docs).
fn layout(name: &str, s: &Surface) -> Option<Surface> {
    let (xs, dx) = axis(s, 0)?;
    let (ys, dy) = axis(s, 1)?;
    let (nx, ny) = (xs.len(), ys.len());
    let cells = (nx - 1).checked_mul(ny - 1)?;
    if nx.checked_mul(ny)? != s.positions.len() || s.triangles.len() != 2 * cells {
        return None;
    }
    // Each vertex's lattice point, one vertex a point.
    let find = |v: &[f64], x: f64| v.binary_search_by(|a| a.total_cmp(&x)).ok();
    let mut at = vec![u32::MAX; nx * ny];
    for (k, p) in s.positions.iter().enumerate() {
        let (i, j) = (find(&xs, p[0])?, find(&ys, p[1])?);
        let slot = &mut at[j * nx + i];
        if *slot != u32::MAX {
            return None;
        }
        *slot = k as u32;
    }
    // Each vertex's grid index (the inverse of `at`).
    let mut grid_index = vec![0u32; nx * ny];
    for (g, &k) in at.iter().enumerate() {
        grid_index[k as usize] = g as u32;
    }
    let first = s
        .triangles
        .first()?
        .map(|v| grid_index[v as usize] as usize);
    let split = split_of(first, nx)?;
    let z: Vec<f64> = at.iter().map(|&k| s.positions[k as usize][2]).collect();
    let grid = HeightGrid::new(name, nx, ny, dx, dy, z).ok()?;
    // The mesh as the grid numbers it: the same facets, if every cell holds the split's two.
    let positions: Vec<[f64; 3]> = at.iter().map(|&k| s.positions[k as usize]).collect();
    let mut wanted: Vec<[u32; 3]> = Vec::with_capacity(2 * cells);
    for j in 0..ny - 1 {
        for i in 0..nx - 1 {
            let c = [
                j * nx + i,
                j * nx + i + 1,
                (j + 1) * nx + i + 1,
                (j + 1) * nx + i,
            ];
            for t in split.pattern() {
                wanted.push(t.map(|k| c[k] as u32));
            }
        }
    }
    // Each read facet, renumbered and rotated to start at its smallest vertex, must be one
    // of the wanted ones, each once.
    let canonical = |t: [u32; 3]| {
        let r = (0..3).min_by_key(|&k| t[k]).expect("three corners");
        [t[r], t[(r + 1) % 3], t[(r + 2) % 3]]
    };
    let mut read: Vec<[u32; 3]> = s
        .triangles
        .iter()
        .map(|t| canonical(t.map(|v| grid_index[v as usize])))
        .collect();
    let mut want_sorted: Vec<[u32; 3]> = wanted.iter().map(|&t| canonical(t)).collect();
    read.sort_unstable();
    want_sorted.sort_unstable();
    if read != want_sorted {
        return None;
    }
    let mut out = Surface::new(name, positions, wanted, None).ok()?;
    out.sha256 = s.sha256.clone();
    out.grid = Some(Arc::new(GridOrigin {
        grid,
        split,
        left_out: 0,
        filled: 0,
        scan: None,
        from_mesh: true,
    }));
    Some(out)
}

/// The diagonal a facet's cell is cut along, from its corners' grid indices: `main` where it
/// holds the cell's corners (i, j) and (i+1, j+1), `anti` where it holds the other two.
fn split_of(corners: [usize; 3], nx: usize) -> Option<Split> {
    let c = corners.map(|g| (g % nx, g / nx));
    let (i0, j0) = (c.iter().map(|p| p.0).min()?, c.iter().map(|p| p.1).min()?);
    let has = |p: (usize, usize)| c.contains(&p);
    if has((i0, j0)) && has((i0 + 1, j0 + 1)) {
        Some(Split::Main)
    } else if has((i0 + 1, j0)) && has((i0, j0 + 1)) {
        Some(Split::Anti)
    } else {
        None
    }
}
