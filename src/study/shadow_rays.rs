//! The light's side of the raster G2: from each point that the view's ID image samples, a
//! shadow ray cast towards the light against every facet facing the light, found through bins
//! on the light's screen.
//!
//! Why not the light's ID image: an image keeps one facet per pixel centre, so an occluder
//! thinner than a light pixel (a scan's near-vertical wall seen from a grazing light) shows at
//! no centre and casts no shadow, whatever neighbourhood is searched (`docs/design.md`, "G2's
//! raster test"). Here every facet facing the light is listed in each bin that its screen box
//! meets, so a ray meets every occluder over its point, however thin; the raster G2's error is
//! then the view's sampling (its ID image's pixel centres) alone.
//!
//! A bin's entries go by decreasing nearest depth towards the light, so a ray stops at the
//! first entry wholly behind its point. A facet facing away from the light is unlit and
//! occludes nothing (the definition of culling, in both methods). Periodic surfaces list
//! the copies that the light's view draws.

use rayon::prelude::*;

use crate::error::{Error, Result};
use crate::raster::view::View;
use crate::surface::Surface;
use crate::vector::dot;

/// One facet (or periodic copy) in one bin: its nearest depth towards the light.
#[derive(Clone, Copy)]
struct Entry {
    near: f64,
    facet: u32,
    copy: u32,
}

/// Every facet facing the light, binned on the light's screen.
pub struct ShadowRays<'a> {
    s: &'a Surface,
    /// The light's view: its orthonormal screen frame (r × t = w towards the light, so a facet
    /// facing the light runs counter-clockwise on the screen) and, per facet, whether it faces
    /// the light (`front`).
    light: &'a View,
    /// Per vertex: (u, v, depth) on the light's screen.
    screen: Vec<[f64; 3]>,
    /// Per copy: its offset in (u, v, depth); the first is the surface itself.
    copies: Vec<[f64; 3]>,
    bins: Bins,
    /// Where bin k's entries begin in `entries` (`start[k]..start[k + 1]`).
    start: Vec<u32>,
    entries: Vec<Entry>,
    /// How much nearer the light an occluder must be: rounding, relative to the surface's size.
    tol: f64,
}

/// A uniform grid of `n[0] × n[1]` bins over the screen from `origin`.
struct Bins {
    origin: [f64; 2],
    per_unit: [f64; 2],
    n: [usize; 2],
}

impl Bins {
    /// About one bin per item over `domain` (u_min, u_max, v_min, v_max), each shaped like
    /// the items' `mean` box, and at most two per item.
    fn over(domain: &[f64; 4], mean: [f64; 2], items: usize) -> Bins {
        let extent = [domain[1] - domain[0], domain[3] - domain[2]];
        let side = |k: usize| {
            if mean[k] > 0.0 && extent[k] > 0.0 {
                (extent[k] / mean[k]).ceil()
            } else {
                1.0
            }
        };
        let (mut nx, mut ny) = (side(0), side(1));
        let cap = 2.0 * items as f64;
        if nx * ny > cap {
            let f = (nx * ny / cap).sqrt();
            (nx, ny) = ((nx / f).ceil(), (ny / f).ceil());
        }
        let per_unit = |k: usize, n: f64| if extent[k] > 0.0 { n / extent[k] } else { 1.0 };
        Bins {
            origin: [domain[0], domain[2]],
            per_unit: [per_unit(0, nx), per_unit(1, ny)],
            n: [nx as usize, ny as usize],
        }
    }

    /// The bin column (k = 0) or row (k = 1) of coordinate x, clamped: a non-decreasing map,
    /// so a point and every box that contains it share a bin.
    #[inline]
    fn at(&self, x: f64, k: usize) -> usize {
        (((x - self.origin[k]) * self.per_unit[k]).max(0.0) as usize).min(self.n[k] - 1)
    }
}

/// The bins' rows cut into bands, each filled by one job that reads every item and writes only
/// its own bins: no atomics, and each bin's entries in facet order before the sort.
struct Bands {
    columns: usize,
    rows: usize,
    parts: usize,
}

impl Bands {
    fn of(bins: &Bins) -> Bands {
        let rows = bins.n[1];
        Bands {
            columns: bins.n[0],
            rows,
            parts: (4 * rayon::current_num_threads()).min(rows).max(1),
        }
    }

    /// Band k's rows.
    fn rows(&self, k: usize) -> std::ops::Range<usize> {
        self.rows * k / self.parts..self.rows * (k + 1) / self.parts
    }

    /// Band k's bins, as indices of the whole grid (row-major).
    fn cells(&self, k: usize) -> std::ops::Range<usize> {
        let r = self.rows(k);
        r.start * self.columns..r.end * self.columns
    }

    /// Calls `f` with each of band k's bins (relative to the band's first) that an item's
    /// bins (first and last column, first and last row) hold.
    #[inline]
    fn each(&self, k: usize, sp: &[u32; 4], mut f: impl FnMut(usize)) {
        let b = self.rows(k);
        for y in (sp[2] as usize).max(b.start)..(sp[3] as usize + 1).min(b.end) {
            let row = (y - b.start) * self.columns;
            for x in sp[0] as usize..=sp[1] as usize {
                f(row + x);
            }
        }
    }

    /// How many entries each of band k's bins holds.
    fn count(&self, k: usize, items: &[(Entry, [u32; 4])]) -> Vec<u32> {
        let mut c = vec![0u32; self.cells(k).len()];
        for (_, sp) in items {
            self.each(k, sp, |i| c[i] += 1);
        }
        c
    }

    /// Band k's entries placed into `out` (its share of the entries; `start` the bins'
    /// offsets in the whole), each bin then by decreasing nearest depth, so that a ray stops
    /// at the first entry behind its point.
    fn fill(&self, k: usize, items: &[(Entry, [u32; 4])], start: &[u32], out: &mut [Entry]) {
        let cells = self.cells(k);
        let base = start[cells.start];
        let mut at: Vec<u32> = start[cells.clone()].iter().map(|s| s - base).collect();
        for (e, sp) in items {
            self.each(k, sp, |i| {
                out[at[i] as usize] = *e;
                at[i] += 1;
            });
        }
        for c in cells {
            let (lo, hi) = ((start[c] - base) as usize, (start[c + 1] - base) as usize);
            out[lo..hi].sort_unstable_by(|x, y| y.near.total_cmp(&x.near));
        }
    }
}

/// The most entries the bins may hold (offsets are `u32`).
const MAX_ENTRIES: u64 = u32::MAX as u64;

impl<'a> ShadowRays<'a> {
    /// The bins for the light whose view is `light`: its screen frame, its front-facing flags
    /// (the light's culling, as its own count has it) and its periodic copies.
    pub fn new(s: &'a Surface, light: &'a View) -> Result<ShadowRays<'a>> {
        let screen: Vec<[f64; 3]> = s
            .positions
            .par_iter()
            .with_min_len(4096)
            .map(|&p| light.screen(p))
            .collect();
        let axes = [light.r, light.t, light.w];
        let copies = light
            .shifts
            .iter()
            .map(|&[x, y]| axes.map(|a| dot([x, y, 0.0], a)))
            .collect();
        let radius = screen
            .par_iter()
            .map(|p| p[0].abs().max(p[1].abs()).max(p[2].abs()))
            .reduce(|| 0.0, f64::max);
        let mut rays = ShadowRays {
            s,
            light,
            screen,
            copies,
            bins: Bins {
                origin: [0.0; 2],
                per_unit: [1.0; 2],
                n: [1, 1],
            },
            start: vec![0, 0],
            entries: vec![],
            tol: 1e-9 * radius + f64::MIN_POSITIVE,
        };
        rays.bin()?;
        Ok(rays)
    }

    /// Facet f's corners on the light's screen, copy `c` (u, v, depth).
    #[inline]
    fn corners(&self, f: u32, c: u32) -> [[f64; 3]; 3] {
        let o = self.copies[c as usize];
        self.s.triangles[f as usize].map(|k| {
            let p = self.screen[k as usize];
            [p[0] + o[0], p[1] + o[1], p[2] + o[2]]
        })
    }

    /// The (u, v) box (u_min, u_max, v_min, v_max) and the nearest depth of facet f (the
    /// surface itself; a copy's are these shifted by its offset).
    fn reach(&self, f: u32) -> ([f64; 4], f64) {
        let p = self.corners(f, 0);
        let min = |k: usize| p[0][k].min(p[1][k]).min(p[2][k]);
        let max = |k: usize| p[0][k].max(p[1][k]).max(p[2][k]);
        ([min(0), max(0), min(1), max(1)], max(2))
    }

    /// The bins of a box: columns and rows, inclusive.
    fn span(&self, b: &[f64; 4]) -> [usize; 4] {
        let at = |x, k| self.bins.at(x, k);
        [at(b[0], 0), at(b[1], 0), at(b[2], 1), at(b[3], 1)]
    }

    /// Each facet facing the light, with its box and nearest depth (the surface itself).
    fn reaches(&self) -> Vec<(u32, [f64; 4], f64)> {
        (0..self.s.facet_count() as u32)
            .into_par_iter()
            .with_min_len(4096)
            .filter(|&g| self.light.front[g as usize])
            .map(|g| {
                let (b, near) = self.reach(g);
                (g, b, near)
            })
            .collect()
    }

    /// Each copy of each facet facing the light whose box meets `domain`, with its bins
    /// (first and last column, first and last row), copy by copy in facet order.
    fn items(&self, reaches: &[(u32, [f64; 4], f64)], domain: &[f64; 4]) -> Vec<(Entry, [u32; 4])> {
        let mut items = Vec::with_capacity(reaches.len());
        for (c, o) in self.copies.iter().enumerate() {
            items.par_extend(
                reaches
                    .par_iter()
                    .with_min_len(4096)
                    .filter_map(|&(g, b, near)| {
                        let b = [b[0] + o[0], b[1] + o[0], b[2] + o[1], b[3] + o[1]];
                        let meets = b[0] <= domain[1]
                            && domain[0] <= b[1]
                            && b[2] <= domain[3]
                            && domain[2] <= b[3];
                        let e = Entry {
                            near: near + o[2],
                            facet: g,
                            copy: c as u32,
                        };
                        meets.then(|| (e, self.span(&b).map(|k| k as u32)))
                    }),
            );
        }
        items
    }

    /// The box of the surface's own facets facing the light (where every ray starts) and their
    /// mean box sides.
    fn domain(reaches: &[(u32, [f64; 4], f64)]) -> ([f64; 4], [f64; 2]) {
        let (b, sw, sh) = reaches
            .par_iter()
            .with_min_len(4096)
            .map(|&(_, b, _)| (b, b[1] - b[0], b[3] - b[2]))
            .reduce(
                || {
                    (
                        [
                            f64::INFINITY,
                            f64::NEG_INFINITY,
                            f64::INFINITY,
                            f64::NEG_INFINITY,
                        ],
                        0.0,
                        0.0,
                    )
                },
                |x, y| {
                    let (a, b) = (x.0, y.0);
                    let hull = [
                        a[0].min(b[0]),
                        a[1].max(b[1]),
                        a[2].min(b[2]),
                        a[3].max(b[3]),
                    ];
                    (hull, x.1 + y.1, x.2 + y.2)
                },
            );
        let m = reaches.len() as f64;
        (b, [sw / m, sh / m])
    }

    /// Bins every entry: about one bin per facet facing the light, shaped like their mean box,
    /// over their [`ShadowRays::domain`].
    fn bin(&mut self) -> Result<()> {
        let reaches = self.reaches();
        let m = reaches.len();
        if m == 0 {
            // Nothing faces the light: every point is unlit, and no ray is cast.
            return Ok(());
        }
        let (domain, mean) = ShadowRays::domain(&reaches);
        self.bins = Bins::over(&domain, mean, m);
        let cells = self.bins.n[0] * self.bins.n[1];
        let item = std::mem::size_of::<(Entry, [u32; 4])>() as u64;
        crate::memory::ensure_fits(
            "the raster G2's light bins",
            (m * self.copies.len()) as u64 * item + 8 * cells as u64,
        )?;
        let items = self.items(&reaches, &domain);
        drop(reaches);
        let bands = Bands::of(&self.bins);
        let counts: Vec<Vec<u32>> = (0..bands.parts)
            .into_par_iter()
            .map(|k| bands.count(k, &items))
            .collect();
        let total: u64 = counts.iter().flatten().map(|&c| c as u64).sum();
        if total > MAX_ENTRIES {
            return Err(Error::new(
                "raster G2",
                format!("the light's bins would hold {total} entries, more than {MAX_ENTRIES}"),
            ));
        }
        let bytes = total * std::mem::size_of::<Entry>() as u64 + 4 * cells as u64;
        crate::memory::ensure_fits("the raster G2's light bins", bytes)?;
        let mut start = Vec::with_capacity(cells + 1);
        start.push(0u32);
        for c in counts.iter().flatten() {
            start.push(start.last().expect("one pushed") + c);
        }
        drop(counts);
        let empty = Entry {
            near: 0.0,
            facet: 0,
            copy: 0,
        };
        let mut entries = vec![empty; total as usize];
        let mut slices: Vec<(usize, &mut [Entry])> = Vec::with_capacity(bands.parts);
        let mut rest: &mut [Entry] = &mut entries;
        for k in 0..bands.parts {
            let cells = bands.cells(k);
            let len = (start[cells.end] - start[cells.start]) as usize;
            let (mine, tail) = rest.split_at_mut(len);
            slices.push((k, mine));
            rest = tail;
        }
        slices
            .into_par_iter()
            .for_each(|(k, out)| bands.fill(k, &items, &start, out));
        self.start = start;
        self.entries = entries;
        Ok(())
    }

    /// Whether the point `p` (world coordinates) of facet f is lit: f faces the light and no
    /// facet facing it (nor a periodic copy) covers p's ray towards the light nearer the light.
    pub fn lit(&self, f: usize, p: [f64; 3]) -> bool {
        if !self.light.front[f] {
            return false;
        }
        let q = self.light.screen(p);
        let k = self.bins.at(q[1], 1) * self.bins.n[0] + self.bins.at(q[0], 0);
        let bin = &self.entries[self.start[k] as usize..self.start[k + 1] as usize];
        for e in bin {
            if e.near <= q[2] + self.tol {
                break;
            }
            if (e.facet as usize != f || e.copy != 0) && self.covers(e, q) {
                return false;
            }
        }
        true
    }

    /// Whether entry e's triangle holds q (u, v) strictly inside and lies nearer the light
    /// there by more than the tolerance.
    #[inline]
    fn covers(&self, e: &Entry, q: [f64; 3]) -> bool {
        let [a, b, c] = self.corners(e.facet, e.copy);
        let edge = |p: [f64; 3], r: [f64; 3]| {
            (r[0] - p[0]) * (q[1] - p[1]) - (r[1] - p[1]) * (q[0] - p[0])
        };
        // Counter-clockwise, as every facet facing the light is: each is the weight of the
        // corner opposite its edge.
        let (wc, wa, wb) = (edge(a, b), edge(b, c), edge(c, a));
        if !(wa > 0.0 && wb > 0.0 && wc > 0.0) {
            return false;
        }
        let depth = (wa * a[2] + wb * b[2] + wc * c[2]) / (wa + wb + wc);
        depth > q[2] + self.tol
    }
}
