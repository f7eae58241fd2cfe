//! # facetvis-oracle
//!
//! Exact per-facet visible projected areas of triangle meshes, with a certified error bound: the
//! reference that the raster approximator of `facetvis` is judged against. CPU only; it knows
//! nothing of GPUs or of the main crate.
//!
//! ## Method
//! 1. **Frame.** ω (towards the viewer) gives a right-handed screen frame (r, t, ω); positions are
//!    centred on their bounding box and projected once in `f64`.
//! 2. **Snap once.** Projected vertices are rounded to an integer grid whose power-of-two scale puts
//!    the largest coordinate near 2^49. A vertex shared by several facets, or duplicated
//!    (unwelded), snaps to one point, so shared edges stay shared exactly.
//! 3. **Exact topology.** Culling is the exact sign of the snapped triangle's orientation
//!    (n·ω ≤ 0 ⇔ not counter-clockwise). Every point the algorithm creates is the crossing of two
//!    lines through grid points; which side of a line such a point lies on is one degree-4
//!    integer polynomial, filtered in `f64` and decided in 256-bit integers (`ethnum`) when the
//!    filter cannot. Shared vertices, collinear edges, vertex-on-edge and vertex-on-vertex contacts
//!    (the cases of figures 5 and 6 of the 2023 thesis) are just zero signs, handled exactly.
//! 4. **Per facet.** The visible region of a front-facing facet is its projected triangle minus
//!    the projections of the front-facing facets in front of it. Occluder candidates come from a
//!    uniform screen grid (and, for periodic surfaces, from the copies shifted by whole periods);
//!    the region is kept as exact convex pieces, split by each occluder's three edge lines. Two
//!    facets whose projections overlap have one depth order on the overlap unless they
//!    interpenetrate, which is reported as [`OracleError::Interpenetrating`]. Coplanar overlapping
//!    facets (duplicates) resolve to the lower index in front, as a depth test with `Less` does.
//!    Per-facet visible areas therefore sum to the area of the union of the front-facing
//!    projections. Facets are independent: rayon runs them in parallel, and the totals are
//!    summed in facet order, so results are bit-identical from run to run.
//! 5. **Bound.** The only losses are the snapping and projection of the input (each vertex moves by
//!    at most `delta` grid units, which moves every triangle within a band of width `delta` around
//!    its boundary) and the `f64` evaluation of piece areas; [`Visibility::error_bound`] adds both
//!    for every facet and every occluder that touched it.
//!
//! ## Why hand-written geometry and not a polygon-boolean crate
//! `i_overlay` is exact, but on `i32` coordinates: snapping a 512² surface to 2^31 gives a bound
//! near 10⁻⁶ of the area, far from the 10⁻⁹ this oracle certifies, and its general sweep over
//! arbitrary polygons is more than a convex facet minus a few triangles needs. The predicates here
//! are small, exact and tested against an independent rational brute force (`tests/reference.rs`).
//!
//! ```
//! use facetvis_oracle::{visible_areas, Boundary};
//! // Two unit right triangles forming a flat square: everything is visible from anywhere.
//! let pos = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 1.0, 0.0], [0.0, 1.0, 0.0]];
//! let tri = [[0, 1, 2], [0, 2, 3]];
//! let theta = 60f64.to_radians();
//! let v = visible_areas(&pos, &tri, [theta.sin(), 0.0, theta.cos()], &Boundary::None).unwrap();
//! assert_eq!(v.g1(), Some(1.0));
//! assert!((v.projected_area - theta.cos()).abs() <= v.error_bound + 1e-15);
//! ```

mod boundary;
mod error;
mod frame;
mod index;
mod piece;
mod predicates;
mod shadowing;
mod visibility;

pub use boundary::{centroid_xy, Boundary};
pub use error::OracleError;
pub use frame::{Frame, GRID_BITS};
pub use shadowing::{visible_and_lit, VisibleLit};
pub use visibility::{
    bounds, bounds_centre, estimated_bytes, visible_areas, visible_regions, Regions, Visibility,
};
