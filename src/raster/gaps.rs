//! A grid heightfield with points missing (a scan's holes), as the front-to-back strategies
//! draw it: the whole grid, every vertex on its lattice, a missing point's height NaN, and
//! which of the surface's facets each of the grid's facets is.
//!
//! **Why the whole grid.** The compute kernels walk cells by their place in the grid
//! ([`crate::raster::order`]) and fetch a cell's corners by (i, j), and counting as drawn bins
//! the facets in the grid's order; a left-out cell is then a gap in the walk, not a reason to
//! draw the surface another way. A missing point snaps to
//! a mark no corner has (`shaders/snap_corners.wgsl`), and a facet with a marked corner is
//! culled (`shaders/grid_cells.wgsl`, `edges`): exactly the facets that
//! [`crate::surface::height_grid::HeightGrid::mesh`] left out, since it keeps a triangle
//! when its three corners are measured (with the `centre` split, a cell's four), and a
//! centre's height is the mean of its cell's corners, NaN where one is missing. Culled
//! facets occlude nothing, so the remaining facets keep the front-to-back order's proof: it
//! holds for any subset of a grid's facets.

use rayon::prelude::*;

use crate::raster::order::{DirectionOrder, GridOrder};
use crate::surface::height_grid::{GridOrigin, Split};
use crate::surface::Surface;

/// What the front-to-back strategies walk: a grid's order, and where points are missing, its
/// gaps.
#[derive(Debug, Clone, PartialEq)]
pub struct Walk {
    pub order: GridOrder,
    pub gaps: Option<Gaps>,
}

/// The whole grid of a surface with points left out.
#[derive(Debug, Clone, PartialEq)]
pub struct Gaps {
    /// The grid's points row by row, then (the `centre` split) its cell centres in cell
    /// order, as [`GridOrder`] numbers its corners: the surface's own values where it has the
    /// point, a NaN height where it does not.
    pub positions: Vec<[f64; 3]>,
    /// Per grid facet (cell·slots + slot), the surface's facet; [`Gaps::NONE`] where it is
    /// left out.
    pub facet: Vec<u32>,
}

impl Walk {
    /// The walk of a surface whose facets are its grid's in cell order, whole or with the
    /// facets that have a missing corner left out (each checked against the grid's corners);
    /// `None` for any other mesh.
    pub fn of(s: &Surface) -> Option<Walk> {
        match GridOrder::of(s) {
            Some(order) => Some(Walk::whole(order)),
            None => Walk::with_gaps(s),
        }
    }

    /// The walk of a whole grid, in its order.
    pub fn whole(order: GridOrder) -> Walk {
        Walk { order, gaps: None }
    }

    /// The walk of a grid with points left out, its facets those with every corner measured,
    /// in cell order; `None` for a whole grid or any other mesh.
    pub fn with_gaps(s: &Surface) -> Option<Walk> {
        let g = s.grid.as_ref()?;
        let gaps = Gaps::of(s, g)?;
        Some(Walk {
            order: GridOrder::whole(g),
            gaps: Some(gaps),
        })
    }

    /// The positions the shaders snap: the surface's where it is whole.
    pub fn positions<'s>(&'s self, s: &'s [[f64; 3]]) -> &'s [[f64; 3]] {
        self.gaps.as_ref().map_or(s, |g| &g.positions)
    }

    /// The surface's facet that grid facet `f` is, if any.
    #[inline]
    pub fn facet(&self, f: usize) -> Option<usize> {
        match &self.gaps {
            None => Some(f),
            Some(g) => (g.facet[f] != Gaps::NONE).then_some(g.facet[f] as usize),
        }
    }

    /// Per-facet counts of the surface (`n` facets) from those of the grid's facets.
    pub fn to_surface(&self, grid: Vec<u32>, n: usize) -> Vec<u32> {
        let Some(g) = &self.gaps else {
            return grid;
        };
        let mut out = vec![0u32; n];
        for (&f, c) in g.facet.iter().zip(grid) {
            if f != Gaps::NONE {
                out[f as usize] = c;
            }
        }
        out
    }
}

/// A direction's front-to-back order of a surface's facets, over its grid's walk: at each
/// position, the surface's facet drawn there, if any (none at a left-out facet).
#[derive(Debug, Clone, Copy)]
pub struct WalkOrder<'w> {
    pub order: DirectionOrder,
    walk: &'w Walk,
}

impl WalkOrder<'_> {
    /// Positions in the order: the grid's facets.
    pub fn len(&self) -> usize {
        self.walk
            .gaps
            .as_ref()
            .map_or(self.order.len(), |g| g.facet.len())
    }

    /// Whether the order has no position.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The surface's facet drawn at position `k`, if any.
    #[inline]
    pub fn facet(&self, k: usize) -> Option<usize> {
        self.walk.facet(self.order.facet(k))
    }
}

impl Walk {
    /// The order for a view along ω ([`GridOrder::along`]).
    pub fn along(&self, omega: [f64; 3]) -> WalkOrder<'_> {
        WalkOrder {
            order: self.order.along(omega),
            walk: self,
        }
    }
}

impl Gaps {
    /// A grid facet left out of the surface.
    pub const NONE: u32 = u32::MAX;

    /// The gaps of `s`, a mesh of grid `g` with points left out; `None` where none is, or the
    /// surface's facets are not the grid's with a missing corner left out, in cell order.
    fn of(s: &Surface, g: &GridOrigin) -> Option<Gaps> {
        if g.left_out == 0 || g.left_out + s.triangles.len() != g.full_facets() {
            return None;
        }
        // The whole grid's positions, the map and the kept flags: where the machine cannot
        // hold them, the surface is drawn as any mesh is (from the ID image) instead.
        let points = g.grid.nx * g.grid.ny
            + if g.split == Split::Centre {
                g.full_facets() / 4
            } else {
                0
            };
        let bytes = 24 * points as u64 + 5 * g.full_facets() as u64;
        crate::memory::ensure_fits("the whole grid of a surface with points missing", bytes)
            .ok()?;
        let order = GridOrder::whole(g);
        let positions = whole_positions(g);
        let kept: Vec<bool> = (0..g.full_facets())
            .into_par_iter()
            .map(|f| {
                order
                    .corners(f)
                    .iter()
                    .all(|&v| positions[v as usize][2].is_finite())
            })
            .collect();
        let mut facet = Vec::with_capacity(kept.len());
        let mut next = 0u32;
        for k in kept {
            facet.push(if k { next } else { Gaps::NONE });
            next += u32::from(k);
        }
        let laid_out = next as usize == s.triangles.len()
            && facet.par_iter().enumerate().all(|(f, &t)| {
                t == Gaps::NONE || {
                    let want = order.corners(f).map(|v| positions[v as usize]);
                    s.triangles[t as usize].map(|v| s.positions[v as usize]) == want
                }
            });
        laid_out.then_some(Gaps { positions, facet })
    }
}

/// The grid's points and cell centres as `HeightGrid::mesh` computes them, a missing point's
/// height NaN (and a centre's where one of its cell's corners is missing).
fn whole_positions(g: &GridOrigin) -> Vec<[f64; 3]> {
    let h = &g.grid;
    let (nx, ny) = (h.nx, h.ny);
    let z = |i: usize, j: usize| {
        let v = h.z[j * nx + i];
        if v.is_finite() {
            v
        } else {
            f64::NAN
        }
    };
    let mut out: Vec<[f64; 3]> = (0..nx * ny)
        .into_par_iter()
        .map(|v| {
            let (i, j) = (v % nx, v / nx);
            [i as f64 * h.dx, j as f64 * h.dy, z(i, j)]
        })
        .collect();
    if g.split == Split::Centre {
        let cx = nx - 1;
        out.par_extend((0..cx * (ny - 1)).into_par_iter().map(|c| {
            let (i, j) = (c % cx, c / cx);
            let corners = [(i, j), (i + 1, j), (i + 1, j + 1), (i, j + 1)];
            let zc = corners.iter().map(|&(a, b)| z(a, b)).sum::<f64>();
            [(i as f64 + 0.5) * h.dx, (j as f64 + 0.5) * h.dy, 0.25 * zc]
        }));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::surface::height_grid::HeightGrid;

    fn holey(split: Split) -> Surface {
        let (nx, ny) = (9, 7);
        let mut z: Vec<f64> = (0..nx * ny).map(|k| (k as f64 * 0.73).sin()).collect();
        for k in [0, 10, 11, 30, 62] {
            z[k] = f64::NAN;
        }
        z[44] = f64::INFINITY;
        HeightGrid::new("t", nx, ny, 0.5, 0.7, z)
            .unwrap()
            .mesh("t", split)
            .unwrap()
    }

    /// Every facet of the surface is the grid facet mapped to it, corner for corner, and the
    /// grid facets mapped to none are those with a missing corner.
    #[test]
    fn each_kept_grid_facet_is_the_surfaces_facet_corner_for_corner() {
        for split in [Split::Anti, Split::Main, Split::Centre] {
            let s = holey(split);
            let w = Walk::of(&s).expect("a grid with gaps");
            let g = w.gaps.as_ref().unwrap();
            let mut seen = vec![false; s.triangles.len()];
            for f in 0..g.facet.len() {
                let corners = w.order.corners(f).map(|v| g.positions[v as usize]);
                match w.facet(f) {
                    Some(t) => {
                        assert_eq!(s.corners(t), corners, "{split:?} {f}");
                        seen[t] = true;
                    }
                    None => assert!(corners.iter().any(|p| p[2].is_nan()), "{split:?} {f}"),
                }
            }
            assert!(seen.iter().all(|&k| k), "{split:?}");
            let n = s.grid.as_ref().unwrap().left_out;
            assert_eq!(g.facet.iter().filter(|&&f| f == Gaps::NONE).count(), n);
        }
    }

    /// A whole grid has no gaps; a mesh whose facets are listed out of cell order has no walk.
    #[test]
    fn a_whole_grid_has_no_gaps_and_a_reordered_mesh_no_walk() {
        let whole = HeightGrid::new("w", 4, 3, 1.0, 1.0, vec![0.5; 12])
            .unwrap()
            .mesh("w", Split::Anti)
            .unwrap();
        assert_eq!(Walk::of(&whole).unwrap().gaps, None);
        let mut swapped = holey(Split::Anti);
        swapped.triangles.swap(2, 7);
        assert_eq!(Walk::of(&swapped), None);
    }

    #[test]
    fn counts_go_to_the_surfaces_facets() {
        let s = holey(Split::Main);
        let w = Walk::of(&s).unwrap();
        let grid: Vec<u32> = (0..w.gaps.as_ref().unwrap().facet.len() as u32).collect();
        let on = w.to_surface(grid, s.triangles.len());
        for (f, &t) in w.gaps.as_ref().unwrap().facet.iter().enumerate() {
            if t != Gaps::NONE {
                assert_eq!(on[t as usize], f as u32);
            }
        }
    }
}
