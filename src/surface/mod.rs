//! The surface model: only what visibility needs.
//!
//! f64 vertex positions, u32 triangles (counter-clockwise seen from above/outside) and an
//! optional periodic extent. Normals and areas are derived on demand, never stored.
//! Surfaces come from [`spec::load`]: a built-in generator spec or a file (OBJ, a heightmap
//! image, X3P or an instrument's own format, [`format`]).

pub mod al3d;
pub mod binary;
pub mod export;
pub mod file;
pub mod format;
pub mod frt;
pub mod generate;
pub mod height_grid;
pub mod heightmap;
pub mod lattice;
pub mod metropro;
pub mod mnt;
pub mod obj;
pub mod opd;
pub mod plu;
pub mod sampling;
pub mod scan;
pub mod scan_info;
pub mod sdf;
pub mod spec;
pub mod stats;
pub mod sur;
pub mod tmd;
pub mod x3p;

use std::sync::Arc;

use crate::error::{Error, Result};
use height_grid::GridOrigin;

/// A triangle mesh, optionally periodic over `[x0, x0 + lx) × [y0, y0 + ly)`.
#[derive(Debug, Clone, PartialEq)]
pub struct Surface {
    pub positions: Vec<[f64; 3]>,
    pub triangles: Vec<[u32; 3]>,
    /// (lx, ly) when the surface tiles the plane with that period.
    pub period: Option<[f64; 2]>,
    /// The height grid the mesh was built from (X3P scans, heightmap images, the grid
    /// generators): what export writes back and what `info` reports of left-out points.
    pub grid: Option<Arc<GridOrigin>>,
    /// SHA-256 (hex) of the file's bytes the surface was read from, computed from the same bytes
    /// at load, for provenance; `None` for generated surfaces.
    pub sha256: Option<String>,
}

impl Surface {
    /// Validates and builds a surface. `input` names the source in error messages.
    pub fn new(
        input: &str,
        positions: Vec<[f64; 3]>,
        triangles: Vec<[u32; 3]>,
        period: Option<[f64; 2]>,
    ) -> Result<Surface> {
        if triangles.is_empty() {
            return Err(Error::new(input, "the mesh has no triangles"));
        }
        if let Some(v) = positions
            .iter()
            .position(|p| p.iter().any(|c| !c.is_finite()))
        {
            return Err(Error::new(
                input,
                format!("vertex {} has a NaN or infinite coordinate", v + 1),
            ));
        }
        if let Some(v) = positions
            .iter()
            .position(|p| p.iter().any(|c| c.abs() > facetvis_oracle::MAX_COORDINATE))
        {
            return Err(Error::new(
                input,
                format!(
                    "vertex {} has a coordinate beyond ±1e150: areas of such a surface overflow f64",
                    v + 1
                ),
            ));
        }
        for (i, t) in triangles.iter().enumerate() {
            if let Some(&k) = t.iter().find(|&&k| k as usize >= positions.len()) {
                return Err(Error::new(
                    input,
                    format!(
                        "face {} references vertex {} but there are only {} vertices",
                        i + 1,
                        k as u64 + 1,
                        positions.len()
                    ),
                ));
            }
        }
        Ok(Surface {
            positions,
            triangles,
            period,
            grid: None,
            sha256: None,
        })
    }

    /// Facets left out of the mesh because a corner was a missing point, and the share of the
    /// grid's facets that is.
    pub fn left_out(&self) -> (usize, f64) {
        match &self.grid {
            Some(g) if g.left_out > 0 => (g.left_out, g.left_out as f64 / g.full_facets() as f64),
            _ => (0, 0.0),
        }
    }

    pub fn facet_count(&self) -> usize {
        self.triangles.len()
    }

    /// The three corners of facet `i`.
    #[inline]
    pub fn corners(&self, i: usize) -> [[f64; 3]; 3] {
        self.triangles[i].map(|k| self.positions[k as usize])
    }

    /// The facet's area vector: normal × area (counter-clockwise ⇒ outward).
    pub fn area_vector(&self, i: usize) -> [f64; 3] {
        use crate::vector::{cross, scale, sub};
        let [a, b, c] = self.corners(i);
        scale(cross(sub(b, a), sub(c, a)), 0.5)
    }

    /// Facets a run carries on with but a user should know of: (zero-area facets, facets that
    /// repeat another's three positions). Zero-area facets have no projected area from any
    /// direction; a repeated facet overlaps its twin coplanarly, and the lower index is in front.
    pub fn degenerate_facets(&self) -> (usize, usize) {
        use rayon::prelude::*;
        use std::hash::BuildHasher;
        let n = self.facet_count();
        // A facet's key: its three positions, bit for bit, in sorted order.
        let key = |i: usize| {
            let mut k = self.corners(i).map(|p| p.map(f64::to_bits));
            k.sort_unstable();
            k
        };
        let zero = (0..n)
            .into_par_iter()
            .filter(|&i| self.area_vector(i) == [0.0; 3])
            .count();
        if self.grid.is_some() {
            // A grid mesh's facets lie in distinct cells or are the two halves of one: no two
            // share their three (x, y) corners, so none can repeat another's positions.
            return (zero, 0);
        }
        // Repeats: sort the facets' 8-byte hashes (not a set of 72-byte keys: the check runs on
        // every load), and only when some hash repeats, group the facets that carry one and
        // compare their keys.
        let state = foldhash::fast::FixedState::with_seed(0x5eed);
        let hash = |i: usize| state.hash_one(key(i));
        let mut hashes: Vec<u64> = (0..n).into_par_iter().map(hash).collect();
        hashes.par_sort_unstable();
        let repeated: std::collections::HashSet<u64> = hashes
            .chunk_by(|a, b| a == b)
            .filter(|g| g.len() > 1)
            .map(|g| g[0])
            .collect();
        drop(hashes);
        if repeated.is_empty() {
            return (zero, 0);
        }
        let mut hashed: Vec<(u64, u32)> = (0..n)
            .into_par_iter()
            .filter_map(|i| {
                let h = hash(i);
                repeated.contains(&h).then_some((h, i as u32))
            })
            .collect();
        hashed.par_sort_unstable();
        let mut dup = 0;
        for group in hashed.chunk_by(|a, b| a.0 == b.0) {
            let mut keys: Vec<[[u64; 3]; 3]> = group.iter().map(|g| key(g.1 as usize)).collect();
            keys.sort_unstable();
            keys.dedup();
            dup += group.len() - keys.len();
        }
        (zero, dup)
    }

    /// Axis-aligned bounds: (min, max).
    pub fn bounds(&self) -> ([f64; 3], [f64; 3]) {
        facetvis_oracle::bounds(&self.positions)
    }

    /// A heightfield: every facet faces up (n_z > 0) and the facets' xy projections tile the
    /// xy bounding box (or the period cell) without overlap, as their areas add up to it. A
    /// grid surface's facets never overlap in xy, so there facing up is enough, holes or not.
    pub fn is_heightfield(&self) -> bool {
        let mut xy = 0.0;
        for i in 0..self.facet_count() {
            let a = self.area_vector(i);
            if a[2] <= 0.0 {
                return false;
            }
            xy += a[2];
        }
        if self.grid.is_some() {
            return true;
        }
        let (lo, hi) = self.bounds();
        let cell = match self.period {
            Some([lx, ly]) => lx * ly,
            None => (hi[0] - lo[0]) * (hi[1] - lo[1]),
        };
        (xy - cell).abs() <= 1e-9 * cell
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn zero_area_and_repeated_facets_are_counted_whatever_the_vertex_order() {
        let positions = vec![
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [1.0, 1.0, 0.5],
            [2.0, 0.0, 0.0],
            // A second vertex at the same position as vertex 1: a repeat by position.
            [1.0, 0.0, 0.0],
        ];
        let triangles = vec![
            [0, 1, 2],
            [1, 2, 0], // the same facet, rotated
            [0, 5, 2], // the same positions through another vertex
            [1, 3, 2],
            [0, 1, 4], // collinear: zero area
            [2, 1, 3], // the reverse of [1, 3, 2]: same positions
        ];
        let s = Surface::new("test", positions, triangles, None).unwrap();
        assert_eq!(s.degenerate_facets(), (1, 3));
    }
}
