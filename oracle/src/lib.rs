//! # facetvis-oracle
//!
//! Exact per-facet visible projected areas of triangle meshes, with a certified error bound: the
//! reference that the raster approximator of `facetvis` is judged against. CPU only; it knows
//! nothing of GPUs or of the main crate.
//!
//! ## Method
//! 1. **Frame.** ω (towards the viewer) gives a right-handed screen frame (r, t, ω), exact to
//!    2^-106 (t as a double-double); positions are centred on their bounding box and projected
//!    once with error-free transformations (double-double).
//! 2. **Snap once.** Projected vertices are rounded to an integer grid whose power-of-two scale puts
//!    the largest coordinate below 2^52 ([`GRID_BITS`]), so every grid coordinate is an exact
//!    `f64`. A vertex shared by several facets, or duplicated (unwelded), snaps to one point, so
//!    shared edges stay shared exactly.
//! 3. **Exact topology.** Culling is the exact sign of the snapped triangle's orientation.
//!    Every point the algorithm creates is the crossing of two lines through grid points; which
//!    side of a line such a point lies on is one degree-4 integer polynomial, filtered in `f64`
//!    and decided in 256-bit integers (`ethnum`) when the filter cannot. Shared vertices,
//!    collinear edges, vertex-on-edge and vertex-on-vertex contacts (the cases of figures 5 and
//!    6 of the 2023 thesis) are just zero signs, handled exactly.
//! 4. **Per facet.** The visible region of a front-facing facet is its projected triangle minus
//!    the projections of the front-facing facets in front of it. Occluder candidates come from a
//!    uniform screen grid whose cells list their facets nearest first, so that a query stops in
//!    a cell at the first facet wholly behind (and, for periodic surfaces, from the copies
//!    shifted by whole periods);
//!    the region is kept as exact convex pieces, split by each occluder's three edge lines. Two
//!    facets whose projections overlap have one depth order on the overlap unless they
//!    interpenetrate. A mesh is refused as [`OracleError::Interpenetrating`] only where that is
//!    proven in exact rational arithmetic on the input (`crossing.rs`): a heightfield, whose
//!    facets lie over disjoint cells, never is, whatever its cells' aspect. Coplanar duplicates
//!    (the same three positions) resolve to the lower index in front, as a depth test with
//!    `Less` does. Facets are independent: rayon runs them in parallel, and the totals are
//!    summed in facet order, so results are bit-identical from run to run.
//!    At grazing angles most of a rough surface lies behind its own horizon: before any cutting,
//!    a sweep over the facets from the viewer's side away proves many of them wholly hidden in
//!    exact geometry (`horizon.rs`), and those are not cut.
//! 5. **Bound.** See below; [`visible_and_lit`] (masking and shadowing together) extends it.
//!
//! ## The bound (what is certified, and why)
//! **Statement.** Let the input be the `f64` positions and triangles as given, ω as given, and
//! B the boundary mode. Call a facet front-facing when n·ω > 0 exactly, and counted when it is
//! front-facing and B counts its `f64` centroid ([`centroid_xy`], the definition of a window).
//! Let A* be the exact total projected area of the counted facets, and V* the exact area of
//! their visible parts (each point of the screen belongs to the nearest front-facing facet over
//! it; exact duplicates by the lower index). If no two front-facing facets pass through each
//! other, then
//! |`visible_area` − V*| ≤ `error_bound`, |`projected_area` − A*| ≤ `projected_error_bound`,
//! and |`g1` − V*/A*| ≤ [`Visibility::g1_bound`]; per facet, the visible region found and the
//! true one differ by at most `facet_bound` in area, up to the global terms (culling, sums).
//!
//! **Proof**, term by term (each lives next to the code that implements it, in `visibility.rs`):
//! 1. *Snapping.* The projection is exact to 2^-40 of a grid unit before rounding to nearest, so
//!    each vertex moves by at most δ = √2/2 + 2^-40 < 0.7072 grid units; a periodic copy's offset
//!    is rounded too, δ < 1.4143. Grid coordinates stay below 2^52: no `f64` holding one rounds.
//! 2. *Band lemma.* Moving each corner of a triangle by at most δ keeps the symmetric difference
//!    of the two triangles inside the δ-neighbourhood of the snapped boundary, of area at most
//!    2δ·P + 4δ² (P the L1 perimeter ≥ the Euclidean one; π < 4) — the `band` of the facet.
//! 3. *Exactness on the grid.* Every decision on the snapped mesh is an exact predicate, so the
//!    pieces are the exact visible region of the snapped mesh except for (5) and (6); the only
//!    other loss is the `f64` evaluation of piece areas from vertices known to within η
//!    (`Piece::area`'s error term).
//! 4. *Occluders.* A facet's true visible region differs from the snapped one only inside the
//!    bands of the facet and of the occluders that touch it; their perimeters are summed into
//!    its bound (`geom`). An occluder whose snapped box lies more than `MARGIN` = 3 > 2δ from the
//!    facet's (or from the remaining pieces' box, padded by η) cannot meet it before snapping
//!    either, so leaving it out costs nothing. A candidate whose snapped triangle is apart from
//!    the facet's (an exact separating edge, `predicates::apart`) hides nothing on the grid;
//!    its band is counted when its box meets the final visible box. A candidate behind the
//!    facet's depth plane at all its corners by more than the tolerance of (5), doubled, is
//!    behind the facet before snapping too and hides nothing in either world: it has no term.
//! 5. *Depth order.* Two overlapping facets are ordered by the sign of the difference of their
//!    depth planes on the overlap. Snapping moves a plane by at most |∇w|·δ (∇w of the snapped
//!    plane is within 1/32 of the true one unless the facet is *thin*, doubled area
//!    ≤ 32δ·P); with the stored depths' rounding (32ε of the depths) and the plane's `f64`
//!    evaluation at that point (12ε of the magnitudes it sums, which for a long thin facet seen
//!    across exceed the depths by its aspect: `depth_error`) this gives a tolerance, vertex by
//!    vertex, beyond which the sign is the true one. Within it the order is a guess unless the
//!    facets are exact duplicates, and the whole overlap is added to the bound; so is every
//!    overlap involving a thin facet, and every overlap whose signs disagree beyond the
//!    tolerance without an exact proof that the two cross (`ambiguous`).
//! 6. *Culling.* A facet whose snapped doubled area is ≤ 0 but below twice its band may face the
//!    viewer in truth: its band enters the bound twice (its own missing area, and as much of
//!    the others that it might hide) and the denominator's bound once (`culled_band`). A facet
//!    kept though truly back-facing has area at most its band, covered by (2) and (4).
//! 7. *Sums.* Compensated (Neumaier) sums of n non-negative terms err by at most
//!    (2ε + n²ε²)·Σ; the grid-to-length factor adds 4ε.
//! 8. *Denominator.* The projected area is the sum of snapped triangle areas (exact halves of
//!    integers), each within its band of the true one; plus (6) and (7).
//! 9. *Proven hidden.* A facet that the horizon sweep proves wholly hidden has no visible area
//!    in the exact geometry of the input (the proof, with its rounding margins, is in
//!    `horizon.rs`): its area 0 is exact and it has no term.
//! 10. *G1.* With |V − V*| ≤ e_v and |A − A*| ≤ e_a < A: |V/A − V*/A*| ≤ (e_v + (V/A)·e_a)/(A − e_a).
//!
//! `tests/bound.rs` checks every facet against the exact rational reference on the unsnapped
//! input, on thousands of adversarial meshes (near-coplanar, edge-on, slivers, far offsets, the
//! top of the grid range), and reports how tight the bound is.
//!
//! ## Why hand-written geometry and not a polygon-boolean crate
//! `i_overlay` is exact, but on 32-bit integer points (`i_float`'s `IntPoint`): snapping a 512²
//! surface to ±2^31 would put the bound near 10⁻⁶ of the area, far from the 10⁻¹⁰ certified
//! here, and its general sweep over arbitrary polygons is more than a convex facet minus a few
//! triangles needs. The predicates here are small, exact and tested against an independent
//! rational brute force (`tests/reference.rs`, `tests/bound.rs`).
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
mod crossing;
mod error;
mod frame;
mod horizon;
mod index;
mod piece;
mod pool;
mod predicates;
mod shadowing;
mod turn;
mod visibility;

pub use boundary::{centroid_xy, Boundary};
pub use error::OracleError;
pub use frame::{Frame, GRID_BITS};
pub use shadowing::{visible_and_lit, VisibleLit};
pub use visibility::{
    bounds, bounds_centre, estimated_bytes, visible_areas, visible_regions, Neumaier, Regions,
    Visibility, MAX_COORDINATE,
};
