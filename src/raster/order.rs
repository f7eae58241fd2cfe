//! A front-to-back draw order for grid heightfields, so that the first fragment drawn at a
//! pixel is the nearest one and the pixels can be counted as they are drawn (no ID buffer, no
//! counting pass over the image).
//!
//! **Why it is front to back.** Let a point p of a front-facing facet be hidden by a point
//! q = p + λω (λ > 0) of another. On a heightfield over a regular grid, q's xy is p's moved by
//! λ·(ω_x, ω_y), so q lies in a cell whose i is ≥ p's when ω_x > 0 (≤ when ω_x < 0), and
//! likewise j with ω_y: cells are drawn row by row and column by column from the viewer's
//! side, a linear extension of that partial order. Within one cell the ray crosses from one
//! triangle into another only through a shared inner edge e, and only along its normal n_e
//! (d · n_e > 0 with d = (ω_x, ω_y)); the cell's triangles are drawn by decreasing key, where
//! each key differs from its neighbour's by d · n_e, so the crossing goes to an earlier one.
//! (Keys, spacing dx × dy: `main` (lower right, upper left) = (0, d·(−dy, dx)); `anti`
//! (lower left, upper right) = (0, d·(dy, dx)); `centre` (bottom, right, top, left)
//! = (−dx·d_y, dy·d_x, dx·d_y, −dy·d_x).) A facet with n·ω ≤ 0 is not drawn at all, which
//! changes no order among the others.
//!
//! **Periodic copies** (the surface shifted by (a·lx, b·ly), integers a and b, drawn to
//! occlude) are drawn whole, one after another, each in the surface's order
//! ([`copies_in_order`]). Let q, in copy B, hide p, in copy A, with the period covering the
//! grid (its xy extent W ≤ lx, ly). q's x is p's moved by λω_x, so with ω_x > 0, q_x ≥ p_x;
//! and q_x < B.a·lx + W ≤ (B.a + 1)·lx while p_x ≥ A.a·lx, so B.a > A.a − 1: B.a ≥ A.a
//! (≤ with ω_x < 0, and = with ω_x = 0), and likewise b. So where B ≠ A, B's key
//! a·sign(ω_x) + b·sign(ω_y) is larger than A's, and copies drawn by decreasing key draw every
//! occluder first; within a copy the order above holds. A copy nearer the viewer is drawn
//! before the surface and one farther away after it: drawn first, a farther copy would take
//! pixels that the surface hides from it.
//!
//! The order holds for the exact geometry; with `f32` depths a later fragment can pass the
//! depth test only where two facets are within rounding of each other along the ray, which is
//! where the ID buffer's winner is a coin toss too.

use crate::surface::height_grid::{GridOrigin, Split};
use crate::surface::Surface;

/// The layout of a grid heightfield's facets: `cells[0] × cells[1]` cells, row by row (i
/// fastest), `slots` facets per cell in the split's order; its vertices are the grid points
/// row by row, then (the `centre` split) the cell centres in cell order.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GridOrder {
    cells: [usize; 2],
    spacing: [f64; 2],
    split: Split,
}

impl GridOrder {
    /// The surface's order when its facets are its whole grid in cell order (no point left
    /// out, every facet's corners those of [`GridOrder::corners`], checked); `None` for any
    /// other mesh, which the raster then draws with an ID buffer.
    pub fn of(s: &Surface) -> Option<GridOrder> {
        use rayon::prelude::*;
        let g = s.grid.as_ref()?;
        if g.left_out != 0 || s.triangles.len() != g.full_facets() {
            return None;
        }
        let o = GridOrder::whole(g);
        let points = g.grid.nx * g.grid.ny + if o.slots() == 4 { o.cell_count() } else { 0 };
        let laid_out = s.positions.len() == points
            && s.triangles
                .par_iter()
                .enumerate()
                .all(|(f, t)| *t == o.corners(f));
        laid_out.then_some(o)
    }

    /// The order of grid `g`'s whole mesh, whatever a surface kept of it (see
    /// [`crate::raster::gaps`]).
    pub fn whole(g: &GridOrigin) -> GridOrder {
        GridOrder {
            cells: [g.grid.nx - 1, g.grid.ny - 1],
            spacing: [g.grid.dx, g.grid.dy],
            split: g.split,
        }
    }

    /// Cells along x and y.
    pub fn cells(&self) -> [usize; 2] {
        self.cells
    }

    /// Whether each cell has a centre vertex (the `centre` split), numbered after the grid's.
    pub fn centres(&self) -> bool {
        self.slots() == 4
    }

    fn cell_count(&self) -> usize {
        self.cells[0] * self.cells[1]
    }

    /// The vertices of facet f: the split's corners of its cell, as a whole grid's mesh
    /// numbers them (the layout the order is proved for).
    pub(crate) fn corners(&self, f: usize) -> [u32; 3] {
        let (cell, slot) = (f / self.slots(), f % self.slots());
        let (i, j) = (cell % self.cells[0], cell / self.cells[0]);
        let nx = self.cells[0] + 1;
        self.split.pattern()[slot].map(|c| {
            let v = match c {
                4 => nx * (self.cells[1] + 1) + cell,
                _ => (j + (c >= 2) as usize) * nx + i + (c == 1 || c == 2) as usize,
            };
            v as u32
        })
    }

    fn slots(&self) -> usize {
        if self.split == Split::Centre {
            4
        } else {
            2
        }
    }

    /// The order for a view along ω: position k → the facet drawn k-th.
    pub fn along(&self, omega: [f64; 3]) -> DirectionOrder {
        let d = [omega[0], omega[1]];
        let [dx, dy] = self.spacing;
        let keys: Vec<f64> = match self.split {
            Split::Main => vec![0.0, -dy * d[0] + dx * d[1]],
            Split::Anti => vec![0.0, dy * d[0] + dx * d[1]],
            Split::Centre => vec![-dx * d[1], dy * d[0], dx * d[1], -dy * d[0]],
        };
        let mut slots: Vec<usize> = (0..self.slots()).collect();
        slots.sort_by(|&a, &b| keys[b].total_cmp(&keys[a]).then(a.cmp(&b)));
        let mut within = [0u8; 4];
        for (k, &s) in slots.iter().enumerate() {
            within[k] = s as u8;
        }
        DirectionOrder {
            cells: self.cells,
            slots: self.slots(),
            flip: [d[0] > 0.0, d[1] > 0.0],
            within,
        }
    }
}

/// The order in which to draw the copies `shifts` of a periodic surface (xy shifts, whole
/// multiples of `period`; the surface itself among them, unshifted) for a view along ω, front
/// to back: each copy's index into `shifts` and its shift in whole periods (a, b), by
/// decreasing key a·sign(ω_x) + b·sign(ω_y), ties in the given order. Front to back only where
/// the period covers the surface's xy extent (see the module's proof).
pub fn copies_in_order(
    shifts: &[[f64; 2]],
    period: [f64; 2],
    omega: [f64; 3],
) -> Vec<(usize, [i32; 2])> {
    // In whole periods, as integers (a float key would order −0 before +0).
    let sign = |w: f64| i64::from(w > 0.0) - i64::from(w < 0.0);
    let mut out: Vec<(usize, [i32; 2])> = shifts
        .iter()
        .enumerate()
        .map(|(c, s)| (c, [0, 1].map(|k| (s[k] / period[k]).round() as i32)))
        .collect();
    out.sort_by_key(|(_, ab)| {
        std::cmp::Reverse(i64::from(ab[0]) * sign(omega[0]) + i64::from(ab[1]) * sign(omega[1]))
    });
    out
}

/// What a shader needs to walk a direction's order itself: the facet at each rank
/// ([`DirectionOrder::facet`]) and its corners ([`GridOrder::corners`]), as
/// `shaders/grid_cells.wgsl` (`Order`) declares them for both compute kernels.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct OrderWords {
    /// Cells along x and y, facets per cell, walk flips (bit 0: x, bit 1: y).
    pub grid: [u32; 4],
    /// The cell's slots, first drawn first.
    pub within: [u32; 4],
    /// Per slot: its corners' codes (0–3 the cell's corners, 4 its centre).
    pub pattern: [[u32; 4]; 4],
}

impl GridOrder {
    /// The words of `order`, one of this surface's directions.
    pub fn words(&self, order: &DirectionOrder) -> OrderWords {
        let mut pattern = [[0; 4]; 4];
        for (slot, corners) in self.split.pattern().iter().enumerate() {
            for (k, &c) in corners.iter().enumerate() {
                pattern[slot][k] = c as u32;
            }
        }
        OrderWords {
            grid: [
                self.cells[0] as u32,
                self.cells[1] as u32,
                self.slots() as u32,
                order.flip[0] as u32 | (order.flip[1] as u32) << 1,
            ],
            within: order.within.map(u32::from),
            pattern,
        }
    }
}

/// The draw order of one direction (see [`GridOrder::along`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct DirectionOrder {
    cells: [usize; 2],
    slots: usize,
    /// Whether cells are walked from the high end of i (resp. j): the viewer's side.
    flip: [bool; 2],
    /// The cell's facets, first drawn first.
    within: [u8; 4],
}

impl DirectionOrder {
    /// Positions in the order: the grid's facets.
    pub fn len(&self) -> usize {
        self.cells[0] * self.cells[1] * self.slots
    }

    /// Whether the grid has no facet.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The facet drawn at position `k` (0 ≤ k < facets).
    #[inline]
    pub fn facet(&self, k: usize) -> usize {
        let (cell, slot) = (k / self.slots, k % self.slots);
        self.walked(cell) * self.slots + self.within[slot] as usize
    }

    /// The position at which facet `f` is drawn: the inverse of [`DirectionOrder::facet`].
    #[inline]
    pub fn rank(&self, f: usize) -> usize {
        let (cell, slot) = (f / self.slots, f % self.slots);
        let within = self.within[..self.slots]
            .iter()
            .position(|&s| s as usize == slot)
            .expect("every slot is drawn");
        self.walked(cell) * self.slots + within
    }

    /// The cell walked `c`-th, or, the same map read backwards, the place in the walk of cell
    /// `c`: flipping i or j is its own inverse.
    #[inline]
    fn walked(&self, c: usize) -> usize {
        let (mut i, mut j) = (c % self.cells[0], c / self.cells[0]);
        if self.flip[0] {
            i = self.cells[0] - 1 - i;
        }
        if self.flip[1] {
            j = self.cells[1] - 1 - j;
        }
        j * self.cells[0] + i
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Copies by decreasing a·sign(ω_x) + b·sign(ω_y): seen from +x, +y, the copy at (+1, +1)
    /// comes first and the surface before the copies behind it; seen along y alone, the
    /// copies that differ in x only keep their given order among the surface's peers.
    #[test]
    fn copies_come_front_to_back() {
        let shifts = [[0.0, 0.0], [-2.0, 0.0], [2.0, 3.0], [0.0, -3.0], [2.0, 0.0]];
        let period = [2.0, 3.0];
        let order = |c: Vec<(usize, [i32; 2])>| c.into_iter().map(|(k, _)| k).collect::<Vec<_>>();
        assert_eq!(
            copies_in_order(&shifts, period, [0.3, 0.2, 0.9])[0],
            (2, [1, 1])
        );
        assert_eq!(
            order(copies_in_order(&shifts, period, [0.3, 0.2, 0.9])),
            vec![2, 4, 0, 1, 3]
        );
        assert_eq!(
            order(copies_in_order(&shifts, period, [-0.3, 0.2, 0.9])),
            vec![1, 0, 2, 3, 4]
        );
        assert_eq!(
            order(copies_in_order(&shifts, period, [0.0, -0.2, 0.9])),
            vec![3, 0, 1, 4, 2]
        );
    }
    use crate::surface::height_grid::HeightGrid;
    use crate::vector::{cross, dot, sub};

    fn grid(split: Split) -> Surface {
        // Rough enough that facets hide each other at the angles below; anisotropic spacing.
        let z: Vec<f64> = (0..7 * 6)
            .map(|k| 0.9 * ((k as f64 * 1.37).sin() + (k as f64 * 0.51).cos()))
            .collect();
        HeightGrid::new("t", 7, 6, 1.0, 0.7, z)
            .unwrap()
            .mesh("t", split)
            .unwrap()
    }

    fn directions() -> Vec<[f64; 3]> {
        let mut out = vec![];
        for theta in [55.0f64, 80.0] {
            for phi in [0.0f64, 37.0, 90.0, 143.0, 180.0, 225.0, 270.0, 318.0] {
                let (t, p) = (theta.to_radians(), phi.to_radians());
                out.push([t.sin() * p.cos(), t.sin() * p.sin(), t.cos()]);
            }
        }
        out
    }

    #[test]
    fn the_order_is_a_permutation_with_its_inverse_for_every_quadrant_and_split() {
        for split in [Split::Anti, Split::Main, Split::Centre] {
            let s = grid(split);
            let g = GridOrder::of(&s).expect("a whole grid");
            for omega in directions() {
                let o = g.along(omega);
                assert!((0..s.triangles.len()).all(|k| o.rank(o.facet(k)) == k));
                let mut seen: Vec<usize> = (0..s.triangles.len()).map(|k| o.facet(k)).collect();
                seen.sort_unstable();
                assert_eq!(seen, (0..s.triangles.len()).collect::<Vec<_>>());
            }
        }
    }

    #[test]
    fn only_a_mesh_laid_out_as_its_grid_has_an_order() {
        for split in [Split::Anti, Split::Main, Split::Centre] {
            let s = grid(split);
            let o = GridOrder::of(&s).expect("a whole grid");
            assert!((0..s.triangles.len()).all(|f| o.corners(f) == s.triangles[f]));
            // The same facets listed in another order, or a facet's corners rotated: no order.
            let mut swapped = s.clone();
            swapped.triangles.swap(0, 3);
            assert_eq!(GridOrder::of(&swapped), None, "{split:?}");
            let mut rotated = s.clone();
            rotated.triangles[5].rotate_left(1);
            assert_eq!(GridOrder::of(&rotated), None, "{split:?}");
        }
    }

    /// Where the ray p + λω (λ > 0) meets triangle `c` strictly inside, λ and barycentrics
    /// clear of 0 (Möller–Trumbore, f64).
    fn hits(p: [f64; 3], omega: [f64; 3], c: [[f64; 3]; 3]) -> bool {
        let (e1, e2) = (sub(c[1], c[0]), sub(c[2], c[0]));
        let h = cross(omega, e2);
        let a = dot(e1, h);
        if a.abs() < 1e-12 {
            return false;
        }
        let s = sub(p, c[0]);
        let u = dot(s, h) / a;
        let q = cross(s, e1);
        let v = dot(omega, q) / a;
        let lambda = dot(e2, q) / a;
        u > 1e-9 && v > 1e-9 && u + v < 1.0 - 1e-9 && lambda > 1e-9
    }

    /// The definition, by brute force: every front-facing facet that a ray from a point of a
    /// front-facing facet meets on its way to the viewer is drawn before it.
    #[test]
    fn every_occluder_is_drawn_before_what_it_hides() {
        for split in [Split::Anti, Split::Main, Split::Centre] {
            let s = grid(split);
            let g = GridOrder::of(&s).expect("a whole grid");
            let mut pairs = 0;
            for omega in directions() {
                let o = g.along(omega);
                let mut rank = vec![0; s.triangles.len()];
                for k in 0..s.triangles.len() {
                    rank[o.facet(k)] = k;
                }
                let front: Vec<bool> = (0..s.triangles.len())
                    .map(|f| dot(s.area_vector(f), omega) > 0.0)
                    .collect();
                for f in (0..s.triangles.len()).filter(|&f| front[f]) {
                    let c = s.corners(f);
                    for (a, b) in [
                        (0.2, 0.2),
                        (0.6, 0.2),
                        (0.2, 0.6),
                        (0.33, 0.33),
                        (0.05, 0.9),
                    ] {
                        let p = [0, 1, 2]
                            .map(|k| c[0][k] + a * (c[1][k] - c[0][k]) + b * (c[2][k] - c[0][k]));
                        for h in (0..s.triangles.len()).filter(|&h| front[h] && h != f) {
                            if hits(p, omega, s.corners(h)) {
                                pairs += 1;
                                assert!(
                                    rank[h] < rank[f],
                                    "{split:?} ω {omega:?}: facet {h} hides {f} but is drawn after it"
                                );
                            }
                        }
                    }
                }
            }
            assert!(
                pairs > 100,
                "{split:?}: only {pairs} hidden points; the test needs more"
            );
        }
    }
}
