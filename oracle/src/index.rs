//! A uniform grid over the screen that finds the facets whose bounding boxes meet a rectangle.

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

/// Items binned by bounding box into `nx × ny` cells (compressed rows).
pub struct Index {
    origin: [i64; 2],
    cell: [i64; 2],
    n: [usize; 2],
    start: Vec<u32>,
    items: Vec<u32>,
    pub bounds: Rect,
}

impl Index {
    /// `boxes[i]` for item `ids[i]`. About one cell per item, shaped like the average box.
    pub fn build(ids: &[u32], boxes: &[Rect]) -> Index {
        let bounds = boxes.iter().skip(1).fold(boxes[0], |a, b| a.union(b));
        let m = ids.len().max(1) as f64;
        let (mut sw, mut sh) = (0.0, 0.0);
        for b in boxes {
            sw += (b.max[0] - b.min[0]) as f64 + 1.0;
            sh += (b.max[1] - b.min[1]) as f64 + 1.0;
        }
        let (w, h) = (sw / m, sh / m);
        let extent = [
            (bounds.max[0] - bounds.min[0]) as f64 + 1.0,
            (bounds.max[1] - bounds.min[1]) as f64 + 1.0,
        ];
        // Cells of the average box size, at most ~4 per item overall.
        let mut nx = (extent[0] / w).ceil().max(1.0);
        let mut ny = (extent[1] / h).ceil().max(1.0);
        let cap = 4.0 * m;
        if nx * ny > cap {
            let f = (nx * ny / cap).sqrt();
            nx = (nx / f).ceil();
            ny = (ny / f).ceil();
        }
        let n = [nx as usize, ny as usize];
        let cell = [
            ((extent[0] / nx).ceil() as i64).max(1),
            ((extent[1] / ny).ceil() as i64).max(1),
        ];
        let mut idx = Index {
            origin: bounds.min,
            cell,
            n,
            start: vec![0; n[0] * n[1] + 1],
            items: vec![],
            bounds,
        };
        for b in boxes {
            let (x0, x1, y0, y1) = idx.range(b);
            for y in y0..=y1 {
                for x in x0..=x1 {
                    idx.start[y * n[0] + x + 1] += 1;
                }
            }
        }
        for k in 1..idx.start.len() {
            idx.start[k] += idx.start[k - 1];
        }
        let mut fill = idx.start.clone();
        idx.items = vec![0; *idx.start.last().unwrap() as usize];
        for (b, &id) in boxes.iter().zip(ids) {
            let (x0, x1, y0, y1) = idx.range(b);
            for y in y0..=y1 {
                for x in x0..=x1 {
                    let c = y * n[0] + x;
                    idx.items[fill[c] as usize] = id;
                    fill[c] += 1;
                }
            }
        }
        idx
    }

    fn clamp(&self, v: i64, k: usize) -> usize {
        (((v - self.origin[k]).max(0) / self.cell[k]) as usize).min(self.n[k] - 1)
    }

    fn range(&self, b: &Rect) -> (usize, usize, usize, usize) {
        (
            self.clamp(b.min[0], 0),
            self.clamp(b.max[0], 0),
            self.clamp(b.min[1], 1),
            self.clamp(b.max[1], 1),
        )
    }

    /// Calls `f` for every item in a cell met by `q` (an item may come more than once).
    #[inline]
    pub fn query(&self, q: &Rect, mut f: impl FnMut(u32)) {
        if !q.meets(&self.bounds, 1) {
            return;
        }
        let (x0, x1, y0, y1) = self.range(q);
        for y in y0..=y1 {
            for x in x0..=x1 {
                let c = y * self.n[0] + x;
                for &it in &self.items[self.start[c] as usize..self.start[c + 1] as usize] {
                    f(it);
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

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
        let idx = Index::build(&ids, &boxes);
        let q = Rect {
            min: [25, 25],
            max: [41, 33],
        };
        let mut got = vec![];
        idx.query(&q, |i| got.push(i));
        got.sort();
        got.dedup();
        let want: Vec<u32> = ids
            .iter()
            .copied()
            .filter(|&i| boxes[i as usize].meets(&q, 0))
            .collect();
        assert!(want.iter().all(|w| got.contains(w)), "{want:?} ⊄ {got:?}");
    }
}
