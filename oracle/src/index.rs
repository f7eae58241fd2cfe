//! A uniform grid over the screen that finds the facets whose bounding boxes meet a rectangle,
//! each cell's items by decreasing key (the facets' nearest depth), so that a query can stop in
//! a cell at the first item that lies wholly behind what it looks for.
//!
//! A box spans several cells, and a query reports an item in one of them only: the cell of the
//! lowest corner of the item's box and the query's in common, max(q.min, b.min). The cell map is
//! monotone, so that cell is (max(qx0, bx0), max(qy0, by0)) in cell coordinates, and a cell
//! (x, y) of both ranges is it exactly when x is the first column of the query or of the item,
//! and y the first row of one of them. So each cell holds its items in four runs, by whether
//! the cell is in the item's first column and in its first row, and a query reads only the runs
//! that it reports: all four in its own first cell, two along its first row or column, one
//! inside. It needs neither the items' boxes nor a record of what was seen, and it does not
//! scan the entries of boxes that began in cells it has already read.

use rayon::prelude::*;
use std::sync::atomic::AtomicU32;
use std::sync::atomic::Ordering::Relaxed;

/// Axis-aligned box in grid units, closed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Rect {
    pub min: [i64; 2],
    pub max: [i64; 2],
}

impl Rect {
    pub fn of(points: &[[i64; 2]]) -> Rect {
        let mut r = Rect {
            min: points[0],
            max: points[0],
        };
        for p in &points[1..] {
            for k in 0..2 {
                r.min[k] = r.min[k].min(p[k]);
                r.max[k] = r.max[k].max(p[k]);
            }
        }
        r
    }

    #[inline]
    pub fn meets(&self, o: &Rect, margin: i64) -> bool {
        self.min[0] <= o.max[0] + margin
            && o.min[0] <= self.max[0] + margin
            && self.min[1] <= o.max[1] + margin
            && o.min[1] <= self.max[1] + margin
    }

    /// The box grown by `m` on every side.
    #[inline]
    pub fn grown(&self, m: i64) -> Rect {
        Rect {
            min: [self.min[0] - m, self.min[1] - m],
            max: [self.max[0] + m, self.max[1] + m],
        }
    }

    #[inline]
    pub fn shifted(&self, o: [i64; 2]) -> Rect {
        Rect {
            min: [self.min[0] + o[0], self.min[1] + o[1]],
            max: [self.max[0] + o[0], self.max[1] + o[1]],
        }
    }

    pub fn union(&self, o: &Rect) -> Rect {
        Rect {
            min: [self.min[0].min(o.min[0]), self.min[1].min(o.min[1])],
            max: [self.max[0].max(o.max[0]), self.max[1].max(o.max[1])],
        }
    }
}

/// Items binned by bounding box into `nx × ny` cells (compressed rows), each cell's items in
/// four runs ([`Run`]), each run sorted by decreasing key, ties by increasing item.
pub struct Index {
    origin: [i64; 2],
    /// Cells per grid unit, on each axis: `1 / cell size`.
    per_unit: [f64; 2],
    n: [usize; 2],
    /// Where run k of cell c begins: `start[RUNS * c + k]`.
    start: Vec<u32>,
    items: Vec<u32>,
    pub bounds: Rect,
}

/// The runs of a cell, in this order, by what the cell is to an item's box. Each set of runs
/// that a query cell reports is contiguous: in the query's first cell all four, in the rest of
/// its first column (items in their first row there) `FirstRow..=Both`, in the rest of its
/// first row `Both..=FirstColumn`, inside it `Both` alone.
#[derive(Clone, Copy)]
enum Run {
    /// The item's first row, not its first column.
    FirstRow = 0,
    /// Its first column and first row.
    Both = 1,
    /// Its first column, not its first row.
    FirstColumn = 2,
    /// Neither.
    Neither = 3,
}

const RUNS: usize = 4;

impl Run {
    /// The run that holds an item in a cell, by whether the cell is in the item's first
    /// column and first row.
    fn of(first_column: bool, first_row: bool) -> Run {
        match (first_column, first_row) {
            (false, true) => Run::FirstRow,
            (true, true) => Run::Both,
            (true, false) => Run::FirstColumn,
            (false, false) => Run::Neither,
        }
    }
}

/// The largest number of items an index holds: ids and entry offsets are `u32`.
pub const MAX_ITEMS: usize = u32::MAX as usize;

impl Index {
    /// Items `ids` (at least one), whose boxes are `bbox(id)` and keys `key(id)`. About one
    /// cell per item, shaped like the average box. The boxes are asked for three times rather
    /// than held: 32 bytes an item at the build's peak.
    pub fn build(
        ids: &[u32],
        bbox: impl Fn(u32) -> Rect + Sync,
        key: impl Fn(u32) -> f64 + Sync,
    ) -> Index {
        Index::build_within(ids, bbox, key, u32::MAX.into())
    }

    /// As [`Index::build`], with at most `max_entries` entries (offsets are `u32`): cells are
    /// coarsened by 2 on each axis until they fit, which one cell for all items does.
    fn build_within(
        ids: &[u32],
        bbox: impl Fn(u32) -> Rect + Sync,
        key: impl Fn(u32) -> f64 + Sync,
        max_entries: u64,
    ) -> Index {
        debug_assert!(ids.len() as u64 <= max_entries);
        // Integer sums, exact in any order: the cells do not depend on how the work was split.
        let (bounds, sw, sh) = ids
            .par_iter()
            .with_min_len(4096)
            .map(|&i| {
                let b = bbox(i);
                let size = |k: usize| (b.max[k] - b.min[k]) as i128 + 1;
                (b, size(0), size(1))
            })
            .reduce_with(|a, b| (a.0.union(&b.0), a.1 + b.1, a.2 + b.2))
            .expect("an index of at least one item");
        let m = ids.len() as f64;
        let (w, h) = (sw as f64 / m, sh as f64 / m);
        let extent = [
            (bounds.max[0] - bounds.min[0]) as f64 + 1.0,
            (bounds.max[1] - bounds.min[1]) as f64 + 1.0,
        ];
        // Cells of the average box size, at most ~2 per item overall: a cell's runs take 16
        // bytes. (A grid heightfield has 0.4–0.8 per item, from grazing to steep views.)
        let mut nx = (extent[0] / w).ceil().max(1.0);
        let mut ny = (extent[1] / h).ceil().max(1.0);
        let cap = 2.0 * m;
        if nx * ny > cap {
            let f = (nx * ny / cap).sqrt();
            nx = (nx / f).ceil();
            ny = (ny / f).ceil();
        }
        // Each run's size, summed so that `start[r]` is where run r ends; placing each item at
        // its run's end, less one, leaves `start[r]` where the run begins. Both passes run in
        // parallel over the items, counting and placing with atomic steps (two threads rarely
        // share a cell): the order in which a run fills is then arbitrary, and sorting the
        // runs makes it the one order. (With the runs' shortcut below, the build took 0.31 s where
        // the serial one took 0.44 s at 2 M facets and θ = 0, 0.25 against 0.31 s at 70°:
        // the passes wait on memory more than on the cores.)
        let (idx, start) = loop {
            let idx = Index::empty(bounds, extent, [nx, ny]);
            let runs = RUNS * idx.n[0] * idx.n[1] + 1;
            let start: Vec<AtomicU32> = (0..runs).map(|_| AtomicU32::new(0)).collect();
            idx.each_entry(ids, &bbox, |_, r| {
                start[r].fetch_add(1, Relaxed);
            });
            let entries: u64 = start.par_iter().map(|c| c.load(Relaxed) as u64).sum();
            if entries <= max_entries {
                break (idx, start);
            }
            (nx, ny) = ((nx / 2.0).ceil(), (ny / 2.0).ceil());
        };
        let mut total = 0u32;
        for c in &start {
            total += c.load(Relaxed);
            c.store(total, Relaxed);
        }
        let items: Vec<AtomicU32> = (0..total).map(|_| AtomicU32::new(0)).collect();
        idx.each_entry(ids, &bbox, |id, r| {
            let at = start[r].fetch_sub(1, Relaxed) - 1;
            items[at as usize].store(id, Relaxed);
        });
        let mut idx = Index {
            start: start.into_iter().map(AtomicU32::into_inner).collect(),
            items: items.into_iter().map(AtomicU32::into_inner).collect(),
            ..idx
        };
        idx.sort_runs(key);
        idx
    }

    /// An index of `n` cells over `bounds` (`extent` wide), with no items (and `start` left
    /// empty: the build fills it).
    fn empty(bounds: Rect, extent: [f64; 2], n: [f64; 2]) -> Index {
        let cell = [
            ((extent[0] / n[0]).ceil() as i64).max(1),
            ((extent[1] / n[1]).ceil() as i64).max(1),
        ];
        let n = [n[0] as usize, n[1] as usize];
        Index {
            origin: bounds.min,
            per_unit: [1.0 / cell[0] as f64, 1.0 / cell[1] as f64],
            n,
            start: vec![],
            items: vec![],
            bounds,
        }
    }

    /// Calls `f(id, run)` for each cell of each item's box, with the run that holds the item
    /// there; in parallel over the items.
    fn each_entry(
        &self,
        ids: &[u32],
        bbox: &(impl Fn(u32) -> Rect + Sync),
        f: impl Fn(u32, usize) + Sync,
    ) {
        ids.par_iter().with_min_len(4096).for_each(|&id| {
            let (x0, x1, y0, y1) = self.range(&bbox(id));
            for y in y0..=y1 {
                for x in x0..=x1 {
                    f(id, self.run(x, y, Run::of(x == x0, y == y0)));
                }
            }
        });
    }

    /// Where run `k` of cell (x, y) begins, in `start`.
    #[inline]
    fn run(&self, x: usize, y: usize, k: Run) -> usize {
        RUNS * (y * self.n[0] + x) + k as usize
    }

    /// Sorts each run's items by decreasing key, ties by increasing item; in parallel over
    /// stretches of runs of about equal size.
    fn sort_runs(&mut self, key: impl Fn(u32) -> f64 + Sync) {
        let (start, items) = (&self.start, &mut self.items);
        let chunk = (items.len() / (4 * rayon::current_num_threads()).max(1)).max(4096);
        // Cut the items at run boundaries into stretches of at least `chunk` items.
        let mut cuts = vec![0usize];
        for k in 1..start.len() {
            if start[k] as usize - cuts.last().unwrap() >= chunk {
                cuts.push(start[k] as usize);
            }
        }
        if *cuts.last().unwrap() != items.len() {
            cuts.push(items.len());
        }
        let mut stretches: Vec<(usize, &mut [u32])> = Vec::with_capacity(cuts.len());
        let mut rest: &mut [u32] = items;
        for w in cuts.windows(2) {
            let (stretch, tail) = rest.split_at_mut(w[1] - w[0]);
            stretches.push((w[0], stretch));
            rest = tail;
        }
        stretches.into_par_iter().for_each(|(at, stretch)| {
            let mut k = start.partition_point(|&s| (s as usize) <= at) - 1;
            let end = at + stretch.len();
            let mut keyed: Vec<(f64, u32)> = Vec::new();
            // Decreasing key, ties by increasing item.
            let by_key = |x: &(f64, u32), y: &(f64, u32)| y.0.total_cmp(&x.0).then(x.1.cmp(&y.1));
            while k + 1 < start.len() && (start[k] as usize) < end {
                let (a, b) = (start[k] as usize - at, start[k + 1] as usize - at);
                let run = &mut stretch[a..b];
                k += 1;
                // Most runs hold one or two items (two a run on average, a grid at 2 M facets).
                match run.len() {
                    0 | 1 => continue,
                    2 => {
                        let x = (key(run[0]), run[0]);
                        let y = (key(run[1]), run[1]);
                        if by_key(&y, &x).is_lt() {
                            run.swap(0, 1);
                        }
                        continue;
                    }
                    _ => {}
                }
                keyed.clear();
                keyed.extend(run.iter().map(|&it| (key(it), it)));
                keyed.sort_unstable_by(by_key);
                for (dst, (_, it)) in run.iter_mut().zip(&keyed) {
                    *dst = *it;
                }
            }
        });
    }

    /// How many cells the index has.
    pub fn cells(&self) -> usize {
        self.n[0] * self.n[1]
    }

    /// Every item once, tile by tile, in parallel over tiles of `tile × tile` cells: each item
    /// from the cell where its box begins (its run `Both` there), the cells of a tile row by
    /// row. Work that asks the index about each item in this order finds the neighbours'
    /// entries and data in cache, whatever order the items were numbered in.
    pub fn home_tiles(
        &self,
        tile: usize,
    ) -> impl IndexedParallelIterator<Item = impl Iterator<Item = u32> + '_> + '_ {
        let across = self.n[0].div_ceil(tile);
        let tiles = across * self.n[1].div_ceil(tile);
        (0..tiles).into_par_iter().map(move |t| {
            let (x0, y0) = (t % across * tile, t / across * tile);
            let (x1, y1) = ((x0 + tile).min(self.n[0]), (y0 + tile).min(self.n[1]));
            (y0..y1).flat_map(move |y| {
                (x0..x1).flat_map(move |x| {
                    let k = self.run(x, y, Run::Both);
                    self.items[self.start[k] as usize..self.start[k + 1] as usize]
                        .iter()
                        .copied()
                })
            })
        })
    }

    /// The cell column (k = 0) or row (k = 1) of coordinate `v`. Any non-decreasing map
    /// finds every meeting box: if two boxes share a point v, the cell of v is in the range of
    /// both. Offset, conversion to `f64`, scaling and truncation each keep the order, and a
    /// product is far cheaper than an integer division.
    #[inline]
    fn clamp(&self, v: i64, k: usize) -> usize {
        (((v - self.origin[k]).max(0) as f64 * self.per_unit[k]) as usize).min(self.n[k] - 1)
    }

    fn range(&self, b: &Rect) -> (usize, usize, usize, usize) {
        (
            self.clamp(b.min[0], 0),
            self.clamp(b.max[0], 0),
            self.clamp(b.min[1], 1),
            self.clamp(b.max[1], 1),
        )
    }

    /// Calls `f` once for each item whose box meets `q` (and maybe for some others that share
    /// its cells), run by run and in each run by decreasing key, until `f` answers `false`,
    /// which ends that run. An item is reported only in the first cell it shares with `q` (see
    /// the module's docs), so one that a run ended before it was reached has a key no larger
    /// than the one that ended it.
    #[inline]
    pub fn query(&self, q: &Rect, mut f: impl FnMut(u32) -> bool) {
        if !q.meets(&self.bounds, 1) {
            return;
        }
        let (x0, x1, y0, y1) = self.range(q);
        for y in y0..=y1 {
            for x in x0..=x1 {
                // The runs reported here, by whether the cell is the query's first column and
                // first row.
                let (first, last) = match (x == x0, y == y0) {
                    (true, true) => (Run::FirstRow, Run::Neither),
                    (true, false) => (Run::FirstRow, Run::Both),
                    (false, true) => (Run::Both, Run::FirstColumn),
                    (false, false) => (Run::Both, Run::Both),
                };
                for k in self.run(x, y, first)..=self.run(x, y, last) {
                    for &it in &self.items[self.start[k] as usize..self.start[k + 1] as usize] {
                        if !f(it) {
                            break;
                        }
                    }
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every item that `q` reports, in the order reported.
    fn reported(idx: &Index, q: &Rect) -> Vec<u32> {
        let mut got = vec![];
        idx.query(q, |i| {
            got.push(i);
            true
        });
        got
    }

    /// Asserts that each box that meets `q` is in `got` once, and no other more than once;
    /// returns how many meet it.
    fn each_meeting_box_once(boxes: &[Rect], ids: &[u32], q: &Rect, got: &[u32]) -> usize {
        let mut met = 0;
        for (b, &id) in boxes.iter().zip(ids) {
            let n = got.iter().filter(|&&g| g == id).count();
            if b.meets(q, 0) {
                met += 1;
                assert_eq!(n, 1, "box {b:?} of {id} against {q:?}");
            } else {
                assert!(n <= 1, "box {b:?} of {id} came {n} times for {q:?}");
            }
        }
        met
    }

    #[test]
    fn finds_every_meeting_box() {
        let boxes: Vec<Rect> = (0..100)
            .map(|i| {
                let (x, y) = ((i % 10) * 10, (i / 10) * 10);
                Rect {
                    min: [x, y],
                    max: [x + 12, y + 3],
                }
            })
            .collect();
        let ids: Vec<u32> = (0..100).collect();
        let idx = Index::build(&ids, |i| boxes[i as usize], |i| (i % 7) as f64);
        let q = Rect {
            min: [25, 25],
            max: [41, 33],
        };
        let met = each_meeting_box_once(&boxes, &ids, &q, &reported(&idx, &q));
        assert!(met >= 3, "the query meets several boxes");
    }

    #[test]
    fn every_meeting_box_comes_once_at_random() {
        // Boxes of every shape, from points to ones spanning many cells, some touching the
        // query only at an edge or a corner; queries of every size, inside and beyond the
        // bounds: each box that meets a query comes exactly once.
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
        let rect = |rng: &mut rand_chacha::ChaCha8Rng, reach: i64, size: i64| {
            let min = [
                rng.random_range(-reach..reach),
                rng.random_range(-reach..reach),
            ];
            let d = [rng.random_range(0..=size), rng.random_range(0..=size)];
            Rect {
                min,
                max: [min[0] + d[0], min[1] + d[1]],
            }
        };
        let boxes: Vec<Rect> = (0..3000)
            .map(|i| rect(&mut rng, 200, [0, 3, 12, 60][i % 4]))
            .collect();
        let ids: Vec<u32> = (0..3000).map(|i| i * 3 + 1).collect();
        let idx = Index::build(&ids, |i| boxes[(i / 3) as usize], |i| (i % 5) as f64);
        let (mut met, mut reported_all) = (0, 0);
        for k in 0..400 {
            let q = rect(&mut rng, 260, [0, 5, 40, 300][k % 4]);
            let got = reported(&idx, &q);
            met += each_meeting_box_once(&boxes, &ids, &q, &got);
            reported_all += got.len();
        }
        assert!(met > 10_000, "{met} meetings");
        // With room for fewer entries, coarser cells and the same answers.
        let coarse =
            Index::build_within(&ids, |i| boxes[(i / 3) as usize], |i| (i % 5) as f64, 5000);
        assert!(coarse.items.len() <= 5000 && idx.items.len() > 5000);
        for k in 0..100 {
            let q = rect(&mut rng, 260, [0, 5, 40, 300][k % 4]);
            each_meeting_box_once(&boxes, &ids, &q, &reported(&coarse, &q));
        }
        assert!(
            reported_all < 2 * met,
            "{reported_all} reported for {met} meetings"
        );
    }

    #[test]
    fn the_same_index_on_any_number_of_threads() {
        // Enough items for the parallel passes to split, placed in whatever order the threads
        // reach the cells: the runs' sort leaves one index.
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        let boxes: Vec<Rect> = (0..40_000)
            .map(|_| {
                let min = [rng.random_range(0..2000), rng.random_range(0..2000)];
                let d = [rng.random_range(0..30), rng.random_range(0..30)];
                Rect {
                    min,
                    max: [min[0] + d[0], min[1] + d[1]],
                }
            })
            .collect();
        let ids: Vec<u32> = (0..40_000).collect();
        let build = |threads: usize| {
            rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap()
                .install(|| Index::build(&ids, |i| boxes[i as usize], |i| (i % 3) as f64))
        };
        let (one, four) = (build(1), build(4));
        assert_eq!(one.start, four.start);
        assert_eq!(one.items, four.items);
        assert!(one.items.len() > ids.len());
    }

    #[test]
    fn the_tiles_hold_every_item_once_near_its_neighbours() {
        // Boxes of a few cells each, ids in a shuffled order, some of the ids left out.
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(9);
        let boxes: Vec<Rect> = (0..20_000)
            .map(|_| {
                let min = [rng.random_range(-500..1500), rng.random_range(0..900)];
                let d = [rng.random_range(0..40), rng.random_range(0..12)];
                Rect {
                    min,
                    max: [min[0] + d[0], min[1] + d[1]],
                }
            })
            .collect();
        let ids: Vec<u32> = (0..20_000).filter(|i| i % 7 != 3).rev().collect();
        let idx = Index::build(&ids, |i| boxes[i as usize], |i| (i % 5) as f64);
        for tile in [1, 3, 32, 100_000] {
            let tiles: Vec<Vec<u32>> = idx.home_tiles(tile).map(|t| t.collect()).collect();
            let mut got: Vec<u32> = tiles.iter().flatten().copied().collect();
            got.sort_unstable();
            let mut want = ids.clone();
            want.sort_unstable();
            assert_eq!(got, want, "tile {tile}");
            // A tile's items begin in its cells: their boxes' lowest corners are within a
            // tile's extent of each other.
            let cell = [1.0 / idx.per_unit[0], 1.0 / idx.per_unit[1]];
            for t in tiles.iter().filter(|t| !t.is_empty()) {
                for k in 0..2 {
                    let lo = t.iter().map(|&i| boxes[i as usize].min[k]).min().unwrap();
                    let hi = t.iter().map(|&i| boxes[i as usize].min[k]).max().unwrap();
                    assert!(
                        ((hi - lo) as f64) < tile as f64 * cell[k],
                        "tile {tile}: corners {lo}..{hi} on axis {k}, cells of {}",
                        cell[k]
                    );
                }
            }
        }
    }

    #[test]
    fn runs_come_by_decreasing_key_and_a_query_stops_where_asked() {
        // Many boxes over few cells, keys with ties.
        let boxes: Vec<Rect> = (0..5000)
            .map(|i| {
                let (x, y) = ((i * 37) % 100, (i * 61) % 100);
                Rect {
                    min: [x, y],
                    max: [x + 5, y + 5],
                }
            })
            .collect();
        let ids: Vec<u32> = (0..5000).collect();
        let key = |i: u32| ((i * 7919) % 13) as f64;
        let idx = Index::build(&ids, |i| boxes[i as usize], key);
        for k in 0..idx.start.len() - 1 {
            let run = &idx.items[idx.start[k] as usize..idx.start[k + 1] as usize];
            for w in run.windows(2) {
                let (a, b) = (w[0], w[1]);
                assert!(key(a) > key(b) || (key(a) == key(b) && a < b), "run {k}");
            }
        }
        // Stopping at the first key below 6 loses nothing with key ≥ 6.
        let q = Rect {
            min: [20, 20],
            max: [60, 30],
        };
        let mut got = vec![];
        idx.query(&q, |i| {
            if key(i) < 6.0 {
                return false;
            }
            got.push(i);
            true
        });
        let want: Vec<u32> = ids
            .iter()
            .copied()
            .filter(|&i| boxes[i as usize].meets(&q, 0) && key(i) >= 6.0)
            .collect();
        assert!(!want.is_empty());
        assert!(want.iter().all(|w| got.contains(w)), "{want:?} ⊄ {got:?}");
        assert!(got.iter().all(|&g| key(g) >= 6.0));
    }
}
