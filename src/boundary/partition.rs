//! A grid of K × L half-open rectangles of equal area over the region a boundary counts, and
//! each facet's rectangle by its xy centroid: the one partition that patches (windows measured
//! apart and compared, `study::patches`) and tiles (parts of one measurement, summed,
//! `exact::tiles`) are laid by. Each counted facet lies in exactly one rectangle.

use std::fmt;
use std::str::FromStr;

use facetvis_oracle::{Boundary, Neumaier};
use serde::{Deserialize, Serialize};

use super::next_up;
use crate::error::{Error, Param, Result};
use crate::surface::Surface;

/// K × L patches: K along x, L along y.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Patches {
    pub nx: usize,
    pub ny: usize,
}

impl Patches {
    pub fn count(self) -> usize {
        self.nx * self.ny
    }
}

impl fmt::Display for Patches {
    fn fmt(&self, f: &mut fmt::Formatter) -> fmt::Result {
        write!(f, "{}x{}", self.nx, self.ny)
    }
}

impl FromStr for Patches {
    type Err = Error;

    /// `KxL` (K, L ≥ 1, at least two patches in all).
    fn from_str(s: &str) -> Result<Patches> {
        Patches::parse_as(s, Param::Patches)
    }
}

impl Patches {
    /// `KxL` for the parameter `param` (K, L ≥ 1, at least two parts in all).
    pub fn parse_as(s: &str, param: Param) -> Result<Patches> {
        let bad = |why: &str| Error::param(param, s, why);
        let (k, l) = s
            .split_once(['x', 'X', '×'])
            .ok_or_else(|| bad("expected K x L, as 4x4"))?;
        let n = |t: &str| {
            t.trim()
                .parse::<usize>()
                .ok()
                .filter(|&v| v >= 1)
                .ok_or_else(|| bad("expected K x L with whole numbers ≥ 1, as 4x4"))
        };
        let p = Patches {
            nx: n(k)?,
            ny: n(l)?,
        };
        if p.count() < 2 {
            return Err(bad("one part is the whole: give at least two, as 2x1"));
        }
        Ok(p)
    }
}

/// The patches laid over one surface: their rectangles and, per facet, its patch.
#[derive(Debug, Clone, PartialEq)]
pub struct Layout {
    pub patches: Patches,
    /// Edges along x (K + 1) and y (L + 1): patch (i, j) is [x_i, x_i+1) × [y_j, y_j+1).
    pub x: Vec<f64>,
    pub y: Vec<f64>,
    /// Per facet, its patch (i + K·j), `None` where the run's boundary does not count it.
    pub of_facet: Vec<Option<u32>>,
    /// Per patch, the facets it counts.
    pub facets: Vec<usize>,
}

impl Layout {
    /// The patches of the region `b` counts on `s`: the window's rectangle, or the surface's
    /// extent closed on its far edges. Refused where a patch would span less than one cell of
    /// a grid (2 × 2 points) or count no facet.
    pub fn new(s: &Surface, name: &str, b: &Boundary, patches: Patches) -> Result<Layout> {
        Layout::with(s, name, b, patches, Param::Patches, false)
    }

    /// As [`Layout::new`], naming `param` in its refusals; with `empty` a patch that counts no
    /// facet (inside a hole) is kept, to be left out of the spread.
    pub fn with(
        s: &Surface,
        name: &str,
        b: &Boundary,
        patches: Patches,
        param: Param,
        empty: bool,
    ) -> Result<Layout> {
        let (lo, hi) = s.bounds();
        let (x, y) = match *b {
            Boundary::Window { x, y } => (x, y),
            _ => ([lo[0], next_up(hi[0])], [lo[1], next_up(hi[1])]),
        };
        let bad = |why: String| Error::param(param, patches, why);
        if let Some(g) = s.grid.as_ref().map(|g| &g.grid) {
            let cells = [
                ((x[1] - x[0]) / g.dx).floor() as usize,
                ((y[1] - y[0]) / g.dy).floor() as usize,
            ];
            if patches.nx > cells[0] || patches.ny > cells[1] {
                return Err(bad(format!(
                    "{name} has {} × {} cells where it is counted: a patch must span at least \
                     one cell (2 × 2 points)",
                    cells[0], cells[1]
                )));
            }
        }
        let edges = |r: [f64; 2], n: usize| -> Vec<f64> {
            (0..=n)
                .map(|k| match k {
                    0 => r[0],
                    k if k == n => r[1],
                    k => r[0] + (r[1] - r[0]) * k as f64 / n as f64,
                })
                .collect()
        };
        let (ex, ey) = (edges(x, patches.nx), edges(y, patches.ny));
        let counted = crate::boundary::counted_facets(s, b);
        let of_facet: Vec<Option<u32>> = s
            .triangles
            .iter()
            .zip(&counted)
            .map(|(t, &c)| {
                let p = facetvis_oracle::centroid_xy(t.map(|k| s.positions[k as usize]));
                let i = slot(&ex, p[0])?;
                let j = slot(&ey, p[1])?;
                c.then_some((i + patches.nx * j) as u32)
            })
            .collect();
        let mut facets = vec![0usize; patches.count()];
        for p in of_facet.iter().flatten() {
            facets[*p as usize] += 1;
        }
        if let Some(k) = facets.iter().position(|&n| n == 0).filter(|_| !empty) {
            return Err(bad(format!(
                "patch ({}, {}) of {name} counts no facet: give fewer patches",
                k % patches.nx,
                k / patches.nx
            )));
        }
        Ok(Layout {
            patches,
            x: ex,
            y: ey,
            of_facet,
            facets,
        })
    }

    /// Patch `k`'s indices (i along x, j along y) and rectangle.
    pub fn rect(&self, k: usize) -> ([usize; 2], [f64; 2], [f64; 2]) {
        let (i, j) = (k % self.patches.nx, k / self.patches.nx);
        (
            [i, j],
            [self.x[i], self.x[i + 1]],
            [self.y[j], self.y[j + 1]],
        )
    }

    /// Per patch, whether each facet is counted in it.
    pub fn counted(&self, k: usize) -> Vec<bool> {
        self.of_facet.iter().map(|p| *p == Some(k as u32)).collect()
    }

    /// Per patch, the compensated sum of `per_facet` over its facets.
    pub fn sum(&self, per_facet: &[f64]) -> Vec<f64> {
        let mut sums = vec![Neumaier::default(); self.patches.count()];
        for (p, v) in self.of_facet.iter().zip(per_facet) {
            if let Some(p) = p {
                sums[*p as usize].add(*v);
            }
        }
        sums.into_iter().map(|s| s.sum()).collect()
    }
}

/// The edge interval `v` lies in, [e_k, e_k+1); `None` outside.
fn slot(edges: &[f64], v: f64) -> Option<usize> {
    if !(v >= edges[0] && v < edges[edges.len() - 1]) {
        return None;
    }
    Some(edges.partition_point(|&e| e <= v) - 1)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_parse_and_print() {
        let p: Patches = "4x3".parse().unwrap();
        assert_eq!((p.nx, p.ny), (4, 3));
        assert_eq!(p.to_string(), "4x3");
        for bad in ["4", "1x1", "0x4", "ax2", "4x-1"] {
            assert!(bad.parse::<Patches>().is_err(), "{bad}");
        }
    }

    #[test]
    fn slots_are_half_open() {
        let e = [0.0, 1.0, 2.0];
        assert_eq!(slot(&e, 0.0), Some(0));
        assert_eq!(slot(&e, 1.0), Some(1));
        assert_eq!(slot(&e, 1.999), Some(1));
        assert_eq!(slot(&e, 2.0), None);
        assert_eq!(slot(&e, -0.1), None);
    }
}
