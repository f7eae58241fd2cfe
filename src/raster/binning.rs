//! The CPU stage before the ID pass: which facets each tile draws, for each copy of the mesh.
//! A facet is drawn into a tile when it faces the viewer and its screen box, shifted by the
//! copy's offset, meets the tile's rectangle; within a draw, facets keep their index order, so
//! the GPU sees them as the oracle does. Pure CPU, tested on its own against that definition.

use std::ops::Range;

use rayon::prelude::*;

use crate::raster::view::View;

/// The draw lists of one direction.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct Bins {
    /// Vertex indices, three per drawn facet (facet f's corners are 3f, 3f+1, 3f+2).
    pub indices: Vec<u32>,
    /// Per tile, its draws: (copy, range of `indices`), empty ranges left out.
    pub draws: Vec<Vec<(u32, Range<u32>)>>,
}

/// Facets per parallel chunk.
const CHUNK: usize = 1 << 15;

/// Bins the facets of `view` into the tiles whose screen rectangles are `rects`
/// ([u0, v0, u1, v1] each) for every copy in `view.shifts`.
pub fn bin_facets(view: &View, triangles: &[[u32; 3]], rects: &[[f64; 4]]) -> Bins {
    let mut bins = Bins {
        indices: Vec::new(),
        draws: vec![Vec::new(); rects.len()],
    };
    if view.projected_area <= 0.0 {
        return bins;
    }
    let offsets: Vec<[f64; 2]> = view.shifts.iter().map(|s| view.shift_offset(*s)).collect();
    let buckets = rects.len() * offsets.len();
    // Chunks of facets in parallel, each filling every (tile, copy) bucket in facet order;
    // concatenated chunk by chunk, so each draw is in facet order.
    let parts: Vec<Vec<Vec<u32>>> = (0..triangles.len())
        .collect::<Vec<_>>()
        .par_chunks(CHUNK)
        .map(|chunk| {
            let mut out = vec![Vec::new(); buckets];
            for &f in chunk {
                if !view.front[f] {
                    continue;
                }
                let b = view.facet_box(triangles[f]);
                for (ti, r) in rects.iter().enumerate() {
                    for (s, o) in offsets.iter().enumerate() {
                        if meets(b, *o, r) {
                            let v = 3 * f as u32;
                            out[ti * offsets.len() + s].extend_from_slice(&[v, v + 1, v + 2]);
                        }
                    }
                }
            }
            out
        })
        .collect();
    for ti in 0..rects.len() {
        for s in 0..offsets.len() {
            let start = bins.indices.len() as u32;
            for p in &parts {
                bins.indices.extend_from_slice(&p[ti * offsets.len() + s]);
            }
            let end = bins.indices.len() as u32;
            if end > start {
                bins.draws[ti].push((s as u32, start..end));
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
    use crate::surface::spec::{load, LoadOptions};

    /// Every (tile, copy) draw holds exactly the front-facing facets whose shifted box meets
    /// the tile, in index order, checked facet by facet against the definition.
    #[test]
    fn bins_hold_exactly_the_facets_that_meet_each_tile_in_index_order() {
        let s = load(Some("gaussian:n=12,seed=5"), &LoadOptions::default()).unwrap();
        for (mode, theta) in [
            (BoundaryMode::Periodic, 75.0),
            (BoundaryMode::None, 40.0),
            (BoundaryMode::Window { fraction: 0.5 }, 0.0),
        ] {
            let b = mode.resolve(&s, "test").unwrap();
            let counted = crate::boundary::counted_facets(&s, &b);
            let centre = facetvis_oracle::bounds_centre(&s.positions);
            let omega = Direction::new(theta, 30.0).unwrap().omega();
            let view =
                View::new(&s.positions, &s.triangles, &counted, centre, omega, &b, 96).unwrap();
            let tiles = view.tiles(20);
            assert!(tiles.len() > 4, "{mode:?}: several tiles");
            let rects: Vec<[f64; 4]> = tiles.iter().map(|t| view.tile_rect(t)).collect();
            let bins = bin_facets(&view, &s.triangles, &rects);
            let mut drawn_total = 0;
            for (ti, r) in rects.iter().enumerate() {
                for (c, shift) in view.shifts.iter().enumerate() {
                    let o = view.shift_offset(*shift);
                    let want: Vec<usize> = (0..s.triangles.len())
                        .filter(|&f| view.front[f])
                        .filter(|&f| {
                            let fb = view.facet_box(s.triangles[f]);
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
                            bins.indices[range.start as usize..range.end as usize]
                                .chunks(3)
                                .map(|v| {
                                    assert_eq!([v[1], v[2]], [v[0] + 1, v[0] + 2]);
                                    v[0] as usize / 3
                                })
                        })
                        .collect();
                    assert_eq!(got, want, "{mode:?} tile {ti} copy {c}");
                    drawn_total += got.len();
                }
            }
            assert!(drawn_total > 0, "{mode:?}: something is drawn");
            assert_eq!(bins.indices.len(), 3 * drawn_total);
        }
    }

    #[test]
    fn a_view_with_nothing_facing_draws_nothing() {
        let nothing = Bins {
            indices: vec![],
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
        )
        .unwrap();
        let rects = vec![[-1e9, -1e9, 1e9, 1e9]; 2];
        assert_eq!(bin_facets(&view, &flipped, &rects), nothing);
    }
}
