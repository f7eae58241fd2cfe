//! The CPU stage before the ID pass: which facets each tile draws, for each copy of the mesh.
//! A facet is drawn into a tile when it faces the viewer and its screen box, shifted by the
//! copy's offset, meets the tile's rectangle; within a draw, facets keep their index order, so
//! the GPU sees them as the oracle does. Pure CPU, tested on its own against that definition.

use std::ops::Range;

use rayon::prelude::*;

use crate::raster::corners::Corners;
use crate::raster::gaps::WalkOrder;
use crate::raster::view::View;

/// The draw lists of one direction; the index list itself is handed to a writer as it is
/// made, piece by piece, so that it never exists twice.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct Bins {
    /// Length of the index list (three entries per drawn facet, facet f's own entry f first:
    /// see [`Corners`]).
    pub len: usize,
    /// Per tile, its draws: (copy, range of the index list), empty ranges left out.
    pub draws: Vec<Vec<(u32, Range<u32>)>>,
}

/// Facets per parallel chunk.
const CHUNK: usize = 1 << 15;

/// Chunks made at once before their pieces are written (bounds what the host holds).
const BATCH: usize = 16;

/// Where the index list goes: told its length first, then given it in pieces.
pub trait IndexSink {
    fn reserve(&mut self, len: usize);
    /// A piece of the list at position `at` (in indices); each position comes exactly once.
    fn write(&mut self, at: usize, piece: &[u32]);
}

/// Bins the facets of `view` into the tiles whose screen rectangles are `rects`
/// ([u0, v0, u1, v1] each) for every copy in `view.shifts`, bucket by bucket (tile-major,
/// then copy) and in facet order within a bucket (or in `order`, when given: a front-to-back
/// order of the facets, a grid's with points missing skipping its left-out facets), handing
/// the index list to `sink`.
pub fn bin_facets(
    view: &View,
    positions: &[[f64; 3]],
    triangles: &[[u32; 3]],
    corners: &Corners,
    rects: &[[f64; 4]],
    order: Option<&WalkOrder>,
    sink: &mut dyn IndexSink,
) -> Bins {
    let mut bins = Bins {
        len: 0,
        draws: vec![Vec::new(); rects.len()],
    };
    if view.projected_area <= 0.0 {
        sink.reserve(0);
        return bins;
    }
    let offsets: Vec<[f64; 2]> = view.shifts.iter().map(|s| view.shift_offset(*s)).collect();
    let buckets = rects.len() * offsets.len();
    // Positions in the order, in chunks; each position a facet of the surface or none.
    let positions_in_order = order.map_or(triangles.len(), |o| o.len());
    let chunks: Vec<Range<usize>> = (0..positions_in_order)
        .step_by(CHUNK)
        .map(|k| k..(k + CHUNK).min(positions_in_order))
        .collect();
    let facet = |k: usize| order.map_or(Some(k), |o| o.facet(k));
    // Which buckets facet f goes to.
    let each = |f: usize, out: &mut dyn FnMut(usize)| {
        if !view.front[f] {
            return;
        }
        let b = view.facet_box(positions, triangles[f]);
        for (ti, r) in rects.iter().enumerate() {
            for (s, o) in offsets.iter().enumerate() {
                if meets(b, *o, r) {
                    out(ti * offsets.len() + s);
                }
            }
        }
    };
    // Pass 1: facets per chunk and bucket.
    let counts: Vec<Vec<u32>> = (0..chunks.len())
        .into_par_iter()
        .map(|c| {
            let mut n = vec![0u32; buckets];
            for f in chunks[c].clone().filter_map(facet) {
                each(f, &mut |b| n[b] += 1);
            }
            n
        })
        .collect();
    // Where each (chunk, bucket) piece starts, in indices: buckets in order, chunks within.
    let mut at = vec![vec![0usize; buckets]; chunks.len()];
    let mut next = 0usize;
    for k in 0..buckets {
        let start = next;
        for c in 0..chunks.len() {
            at[c][k] = next;
            next += 3 * counts[c][k] as usize;
        }
        if next > start {
            let (ti, s) = (k / offsets.len(), k % offsets.len());
            bins.draws[ti].push((s as u32, start as u32..next as u32));
        }
    }
    bins.len = next;
    sink.reserve(next);
    // Pass 2: the pieces, a batch of chunks at a time.
    for batch in (0..chunks.len()).collect::<Vec<_>>().chunks(BATCH) {
        let pieces: Vec<(usize, Vec<Vec<u32>>)> = batch
            .par_iter()
            .map(|&c| {
                let mut out: Vec<Vec<u32>> = counts[c]
                    .iter()
                    .map(|&n| Vec::with_capacity(3 * n as usize))
                    .collect();
                for f in chunks[c].clone().filter_map(facet) {
                    let v = corners.indices(triangles[f], f as u32);
                    each(f, &mut |b| out[b].extend_from_slice(&v));
                }
                (c, out)
            })
            .collect();
        for (c, out) in pieces {
            for (k, piece) in out.iter().enumerate().filter(|(_, p)| !p.is_empty()) {
                sink.write(at[c][k], piece);
            }
        }
    }
    bins
}

/// Whether box `b` ([u0, v0, u1, v1]) shifted by `o` meets rectangle `r` (closed).
fn meets(b: [f64; 4], o: [f64; 2], r: &[f64; 4]) -> bool {
    b[0] + o[0] <= r[2] && b[2] + o[0] >= r[0] && b[1] + o[1] <= r[3] && b[3] + o[1] >= r[1]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::boundary::BoundaryMode;
    use crate::direction::Direction;
    use crate::raster::view::PixelFit;
    use crate::surface::spec::{load, LoadOptions};

    /// A sink that checks it is told the length before any piece and given every position
    /// exactly once.
    #[derive(Default)]
    struct Checked {
        indices: Option<Vec<u32>>,
        written: Vec<bool>,
    }

    impl IndexSink for Checked {
        fn reserve(&mut self, len: usize) {
            assert!(self.indices.is_none(), "reserved twice");
            self.indices = Some(vec![u32::MAX; len]);
            self.written = vec![false; len];
        }
        fn write(&mut self, at: usize, piece: &[u32]) {
            let all = self.indices.as_mut().expect("reserved before writing");
            for (i, &x) in piece.iter().enumerate() {
                assert!(!self.written[at + i], "position {} written twice", at + i);
                self.written[at + i] = true;
                all[at + i] = x;
            }
        }
    }

    /// The bins and the index list as the sink receives it.
    fn collect(
        view: &View,
        positions: &[[f64; 3]],
        tris: &[[u32; 3]],
        rects: &[[f64; 4]],
        order: Option<&WalkOrder>,
    ) -> (Bins, Vec<u32>) {
        let mut sink = Checked::default();
        let corners = Corners::of(tris, positions.len());
        let bins = bin_facets(view, positions, tris, &corners, rects, order, &mut sink);
        assert!(sink.written.iter().all(|&w| w), "every position written");
        let indices = sink.indices.expect("reserved");
        assert_eq!(indices.len(), bins.len);
        (bins, indices)
    }

    /// Every (tile, copy) draw holds exactly the front-facing facets whose shifted box meets
    /// the tile, in index order (or in the order given), checked facet by facet against the
    /// definition.
    #[test]
    fn bins_hold_exactly_the_facets_that_meet_each_tile_in_index_order() {
        let s = load(Some("gaussian:n=160,seed=5"), &LoadOptions::default()).unwrap();
        for (mode, theta) in [
            (BoundaryMode::Periodic, 75.0),
            (BoundaryMode::None, 40.0),
            (BoundaryMode::Window { fraction: 0.5 }, 0.0),
        ] {
            let b = mode.resolve(&s, "test").unwrap();
            let counted = crate::boundary::counted_facets(&s, &b);
            let centre = facetvis_oracle::bounds_centre(&s.positions);
            let omega = Direction::new(theta, 30.0).unwrap().omega();
            let view = View::new(
                &s.positions,
                &s.triangles,
                &counted,
                centre,
                omega,
                &b,
                96,
                PixelFit::Facets,
            )
            .unwrap();
            let tiles = view.tiles(20);
            assert!(tiles.len() > 4, "{mode:?}: several tiles");
            let rects: Vec<[f64; 4]> = tiles.iter().map(|t| view.tile_rect(t)).collect();
            let walk = crate::raster::gaps::Walk::of(&s).expect("a grid surface");
            // The layout `collect` draws with (the same mesh gives the same layout).
            let corners = Corners::of(&s.triangles, s.positions.len());
            for order in [None, Some(walk.along(omega))] {
                let (bins, indices) =
                    collect(&view, &s.positions, &s.triangles, &rects, order.as_ref());
                let mut drawn_total = 0;
                for (ti, r) in rects.iter().enumerate() {
                    for (c, shift) in view.shifts.iter().enumerate() {
                        let o = view.shift_offset(*shift);
                        let want: Vec<usize> = (0..s.triangles.len())
                            .filter_map(|k| order.map_or(Some(k), |o| o.facet(k)))
                            .filter(|&f| view.front[f])
                            .filter(|&f| {
                                let fb = view.facet_box(&s.positions, s.triangles[f]);
                                fb[0] + o[0] <= r[2]
                                    && fb[2] + o[0] >= r[0]
                                    && fb[1] + o[1] <= r[3]
                                    && fb[3] + o[1] >= r[1]
                            })
                            .collect();
                        let got: Vec<usize> = bins.draws[ti]
                            .iter()
                            .filter(|(copy, _)| *copy as usize == c)
                            .flat_map(|(_, range)| {
                                indices[range.start as usize..range.end as usize]
                                    .chunks(3)
                                    .map(|v| {
                                        let f = v[0] as usize;
                                        let at = |e: u32| corners.vertex(&s.triangles, e as usize);
                                        assert_eq!(
                                            v.iter().map(|&e| at(e)).collect::<Vec<_>>(),
                                            s.triangles[f]
                                        );
                                        f
                                    })
                            })
                            .collect();
                        assert_eq!(got, want, "{mode:?} tile {ti} copy {c}");
                        drawn_total += got.len();
                    }
                }
                assert!(drawn_total > 0, "{mode:?}: something is drawn");
                assert_eq!(bins.len, 3 * drawn_total);
            }
        }
    }

    #[test]
    fn a_view_with_nothing_facing_draws_nothing() {
        let nothing = Bins {
            len: 0,
            draws: vec![Vec::new(); 2],
        };
        let s = load(Some("flat:n=2"), &LoadOptions::default()).unwrap();
        let flipped: Vec<[u32; 3]> = s.triangles.iter().map(|t| [t[0], t[2], t[1]]).collect();
        let b = BoundaryMode::None.resolve(&s, "test").unwrap();
        let counted = vec![true; flipped.len()];
        let view = View::new(
            &s.positions,
            &flipped,
            &counted,
            facetvis_oracle::bounds_centre(&s.positions),
            [0.0, 0.0, 1.0],
            &b,
            8,
            PixelFit::Facets,
        )
        .unwrap();
        let rects = vec![[-1e9, -1e9, 1e9, 1e9]; 2];
        assert_eq!(
            collect(&view, &s.positions, &flipped, &rects, None),
            (nothing, vec![])
        );
    }
}
