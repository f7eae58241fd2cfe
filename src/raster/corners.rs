//! How the mesh's corners are laid out in the vertex buffer, so that each facet's id reaches the
//! fragments through its first (provoking) vertex while the vertices are shared.
//!
//! Entry f (f < facets) holds the position of facet f's corner 0, and every facet is drawn with
//! entry f first: the vertex index of a facet's provoking vertex is the facet, and a flat
//! attribute takes the provoking vertex's value. Corners 1 and 2 name any entry at the same
//! mesh vertex: the entry of a facet whose corner 0 it is, or, for a vertex that is nobody's
//! corner 0, an extra entry after the facets. That is one 12-byte entry per facet plus the
//! extras (on a grid, one row and one column of vertices), where three entries per facet took
//! 36 bytes; the positions drawn are the same `f32` values, so the image is the same.

use std::sync::atomic::{AtomicU32, Ordering};

use rayon::prelude::*;

/// The entry of every mesh vertex, and the mesh vertices of the extra entries.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Corners {
    facets: usize,
    /// Per mesh vertex: an entry at that vertex (`NONE` for vertices no facet uses).
    entry: Vec<u32>,
    /// Mesh vertex of entry `facets + k`.
    extras: Vec<u32>,
}

const NONE: u32 = u32::MAX;

impl Corners {
    /// The layout of `triangles` over `vertices` mesh vertices. A vertex's entry is the lowest
    /// facet whose corner 0 it is, else its extra entry (extras in vertex order): the same
    /// layout whatever the threads.
    pub fn of(triangles: &[[u32; 3]], vertices: usize) -> Corners {
        let entry: Vec<AtomicU32> = (0..vertices).map(|_| AtomicU32::new(NONE)).collect();
        triangles
            .par_iter()
            .enumerate()
            .with_min_len(4096)
            .for_each(|(f, t)| {
                entry[t[0] as usize].fetch_min(f as u32, Ordering::Relaxed);
            });
        let used: Vec<AtomicU32> = (0..vertices.div_ceil(32))
            .map(|_| AtomicU32::new(0))
            .collect();
        triangles.par_iter().with_min_len(4096).for_each(|t| {
            for &v in &t[1..] {
                let v = v as usize;
                if entry[v].load(Ordering::Relaxed) == NONE {
                    used[v / 32].fetch_or(1 << (v % 32), Ordering::Relaxed);
                }
            }
        });
        let mut entry: Vec<u32> = entry.into_iter().map(AtomicU32::into_inner).collect();
        let mut extras = Vec::new();
        for (v, e) in entry.iter_mut().enumerate() {
            if *e == NONE && used[v / 32].load(Ordering::Relaxed) & (1 << (v % 32)) != 0 {
                *e = (triangles.len() + extras.len()) as u32;
                extras.push(v as u32);
            }
        }
        Corners {
            facets: triangles.len(),
            entry,
            extras,
        }
    }

    /// Entries in the vertex buffer.
    pub fn len(&self) -> usize {
        self.facets + self.extras.len()
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The mesh vertex whose position entry `e` holds.
    #[inline]
    pub fn vertex(&self, triangles: &[[u32; 3]], e: usize) -> u32 {
        if e < self.facets {
            triangles[e][0]
        } else {
            self.extras[e - self.facets]
        }
    }

    /// Facet f's three entries, its own first (its provoking vertex).
    #[inline]
    pub fn indices(&self, t: [u32; 3], f: u32) -> [u32; 3] {
        [f, self.entry[t[1] as usize], self.entry[t[2] as usize]]
    }

    /// Host bytes held per mesh vertex.
    pub const BYTES_PER_VERTEX: u64 = 4;
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Two triangles of a square and a fan around a vertex that is nobody's corner 0.
    fn mesh() -> Vec<[u32; 3]> {
        vec![[0, 1, 2], [0, 2, 3], [3, 2, 4], [1, 4, 2], [5, 4, 1]]
    }

    #[test]
    fn every_facet_draws_its_own_entry_first_and_its_corners_in_order() {
        let t = mesh();
        let c = Corners::of(&t, 7);
        // Vertices 2 and 4 are nobody's corner 0; 6 is nobody's corner at all.
        assert_eq!(c.len(), t.len() + 2);
        for (f, tri) in t.iter().enumerate() {
            let e = c.indices(*tri, f as u32);
            assert_eq!(e[0] as usize, f);
            let got = e.map(|e| c.vertex(&t, e as usize));
            assert_eq!(got, *tri, "facet {f}");
        }
        // The lowest facet owns a shared corner 0, extras come in vertex order.
        assert_eq!(c.entry[0], 0);
        assert_eq!(c.extras, vec![2, 4]);
        assert_eq!(c.entry[6], NONE);
    }

    #[test]
    fn the_layout_does_not_depend_on_the_threads() {
        let n = 200;
        let t: Vec<[u32; 3]> = (0..n * n)
            .map(|k| {
                let (i, j) = (k % n, k / n);
                let v = |a: u32, b: u32| b * (n + 1) + a;
                if (i + j) % 2 == 0 {
                    [v(i, j), v(i + 1, j), v(i, j + 1)]
                } else {
                    [v(i + 1, j + 1), v(i, j + 1), v(i + 1, j)]
                }
            })
            .collect();
        let vertices = ((n + 1) * (n + 1)) as usize;
        let one = rayon::ThreadPoolBuilder::new()
            .num_threads(1)
            .build()
            .unwrap()
            .install(|| Corners::of(&t, vertices));
        let many = rayon::ThreadPoolBuilder::new()
            .num_threads(4)
            .build()
            .unwrap()
            .install(|| Corners::of(&t, vertices));
        assert_eq!(one, many);
        for (f, tri) in t.iter().enumerate() {
            let e = many.indices(*tri, f as u32);
            assert_eq!(e.map(|e| many.vertex(&t, e as usize)), *tri);
        }
    }
}
