//! A proof that a facet is wholly hidden, far cheaper than cutting it by its candidates: the
//! horizon of the surface in front of it. At grazing angles most facets of a rough surface lie
//! behind it, and cutting one to nothing took most of the exact method's time.
//!
//! ## The slice argument (exact geometry, no snapping)
//! Let s² = ω_x² + ω_y² > 0 and, for a point x (centred on the bounds' centre),
//! u = −ω_y·x + ω_x·y, h = ω_x·x + ω_y·y and v = s²·z − ω_z·h. Both u and v vanish on ω, so
//! points with the same (u, v) lie on one line along ω, and along that line h grows towards
//! the viewer (h(x + λω) = h(x) + λs²). Seen from ω, a point p is hidden when a front-facing
//! facet crosses its line at some h > h_p.
//!
//! Take a facet whose xy orientation is positive (n_z > 0, certified). Over the plane u = u_p
//! its points form a segment along which v changes at the rate dv/dh = −n·ω/n_z: v falls
//! exactly where the facet faces the viewer. Such a facet lies on one side of each of its
//! edges in xy, and a facet that runs along the same edge the other way lies on the other; so
//! from a point q of the slice, moving towards the viewer, the slice continues from facet to
//! facet across such shared edges, with h growing, until it reaches an edge that no
//! positive facet crosses the other way: a *border* edge (the patch's outline, a hole's, a
//! crack's, or next to a facet that is not a graph over xy). Along the way v is continuous.
//!
//! So if q has h_q > h_p and v_q > v_p, and every border point of the slice with h > h_p lies
//! below v_p, v falls through v_p somewhere between q and the border, on a facet where it
//! falls (it faces the viewer), at h > h_q > h_p: p is hidden. Slices through a vertex are
//! left out; they have no area. No heightfield is assumed: on any mesh the test proves less,
//! never something false.
//!
//! ## Per facet, in bins of u
//! The u axis is cut into bins, a quarter of a facet wide. Two facets facing up that share an
//! edge hold, at every u of the hull of their u ranges, a point no lower than their lowest
//! corner (their union is connected); such a pair *covers* the bins inside that hull. Pairs,
//! not single facets, so that no bin is left uncovered where two facets meet. The sweep goes
//! through the facets by decreasing h in steps; `top[b]` keeps the highest lowest corner among
//! the pairs that cover bin b and lie wholly in front of the step (h_min > the step's end).
//! `Border` keeps, per bin, the border edges by decreasing h_max with the running maximum of
//! their highest ends. Facet f is hidden when, in every bin its u range meets, `top` lies
//! above f's highest corner and the border edges that reach beyond f's nearest h lie below its
//! lowest corner. The sweep runs in parallel over stripes of bins.
//!
//! ## Rounding
//! Every u, h and v is computed in `f64` from the input within `err` (see [`Slices::of`]), and
//! every comparison is padded by that margin on both sides, so each holds for the exact values.
//! Bins have exact limits; a computed bin index may be one off, and [`Bins`] takes that into
//! account on the safe side.

use rayon::prelude::*;

/// Each vertex's (u, v, h), and the bound on their rounding errors.
struct Slices {
    uvh: Vec<[f64; 3]>,
    err: f64,
}

impl Slices {
    /// The coordinates of the module's docs, centred on `centre`. With a = max|ω_k| and M the
    /// largest centred coordinate: the centring errs by ε·M, u and h by 2 products and a sum
    /// (< 6ε·a·M), v by s² (2ε), two products and a difference on terms below 2a²·M (< 22ε·a²·M).
    /// `err` = 64ε·(a + a²)·M is more than all of them.
    fn of(positions: &[[f64; 3]], omega: [f64; 3], centre: [f64; 3]) -> Slices {
        let [ox, oy, oz] = omega;
        let s2 = ox * ox + oy * oy;
        let uvh: Vec<[f64; 3]> = positions
            .par_iter()
            .with_min_len(4096)
            .map(|p| {
                let (x, y, z) = (p[0] - centre[0], p[1] - centre[1], p[2] - centre[2]);
                let h = ox * x + oy * y;
                [-oy * x + ox * y, s2 * z - oz * h, h]
            })
            .collect();
        let m = positions
            .par_iter()
            .with_min_len(4096)
            .map(|p| (0..3).map(|k| (p[k] - centre[k]).abs()).fold(0.0, f64::max))
            .reduce(|| 0.0, f64::max);
        let a = ox.abs().max(oy.abs()).max(oz.abs());
        Slices {
            uvh,
            err: 64.0 * f64::EPSILON * (a + a * a) * m * (1.0 + 1e-6) + f64::MIN_POSITIVE,
        }
    }

    /// The (min, max) of coordinate k over all vertices.
    fn span(&self, k: usize) -> (f64, f64) {
        self.uvh
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), c| {
                (lo.min(c[k]), hi.max(c[k]))
            })
    }

    /// The (min, max) of coordinate k over some vertices.
    fn range(&self, vs: &[u32], k: usize) -> (f64, f64) {
        vs.iter()
            .map(|&i| self.uvh[i as usize][k])
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), c| {
                (lo.min(c), hi.max(c))
            })
    }
}

/// Whether the triangle's xy orientation is certainly positive: Shewchuk's `orient2d` filter
/// (error bound (3 + 16ε)ε of the terms' magnitudes) on the input coordinates.
fn faces_up(p: [[f64; 3]; 3]) -> bool {
    let l = (p[0][0] - p[2][0]) * (p[1][1] - p[2][1]);
    let r = (p[0][1] - p[2][1]) * (p[1][0] - p[2][0]);
    l - r > (3.0 + 16.0 * f64::EPSILON) * f64::EPSILON * (l.abs() + r.abs())
}

/// An axis cut into `n` bins of width w = 1/`per` (in exact arithmetic) from `lo`: bin k is
/// [lo + k·w, lo + (k + 1)·w). A bin index is computed as ⌊(x − lo)·per⌋, whose rounding
/// (2ε relative, on a quotient below 2^40) leaves it within 1 of the exact one: so the ranges
/// below take one bin more, or one less, on each side, and never test a limit.
struct Bins {
    lo: f64,
    per: f64,
    n: usize,
}

impl Bins {
    /// Bins of width about `w` over [lo, hi], with two spare bins beyond each end.
    fn over(lo: f64, hi: f64, w: f64) -> Bins {
        let n = ((hi - lo) / w) as usize + 5;
        Bins {
            lo: lo - 2.0 * w,
            per: 1.0 / w,
            n,
        }
    }

    /// The computed index of x, not clamped.
    fn index(&self, x: f64) -> i64 {
        ((x - self.lo) * self.per).floor() as i64
    }

    fn clamp(&self, k: i64) -> usize {
        k.clamp(0, self.n as i64 - 1) as usize
    }

    /// Bins that may meet [lo, hi]: every one that does.
    fn meeting(&self, lo: f64, hi: f64) -> std::ops::RangeInclusive<usize> {
        self.clamp(self.index(lo) - 1)..=self.clamp(self.index(hi) + 1)
    }

    /// Bins wholly inside (lo, hi), maybe not all of them: the exact index of lo is at most
    /// one more than the computed one, and the next bin starts beyond lo; likewise at hi.
    fn inside(&self, lo: f64, hi: f64) -> std::ops::Range<usize> {
        let (a, b) = (self.index(lo) + 2, self.index(hi) - 1);
        let a = a.clamp(0, self.n as i64) as usize;
        a..(b.clamp(0, self.n as i64) as usize).max(a)
    }

    /// The highest bin k whose end lies below x: the exact index of x is at least the computed
    /// one less 1, so bin (computed − 2) ends at or below the start of x's bin.
    fn below(&self, x: f64) -> Option<usize> {
        let k = self.index(x) - 2;
        (k >= 0).then(|| (k as usize).min(self.n - 1))
    }

    /// The bin that x may be in, or the one after it: x lies below that bin's end.
    fn up_to(&self, x: f64) -> usize {
        self.clamp(self.index(x) + 1)
    }
}

/// Border edges per bin, by decreasing h_max, with the running maximum of their v_max.
struct Border {
    /// Per bin, its entries' range in `h` and `v`.
    start: Vec<u32>,
    h: Vec<f64>,
    v: Vec<f64>,
}

impl Border {
    /// The highest v_max among bin k's edges whose h_max exceeds `h`, or −∞.
    #[inline]
    fn above(&self, k: usize, h: f64) -> f64 {
        let (a, b) = (self.start[k] as usize, self.start[k + 1] as usize);
        let n = self.h[a..b].partition_point(|&x| x > h);
        if n == 0 {
            f64::NEG_INFINITY
        } else {
            self.v[a + n - 1]
        }
    }
}

/// The edges of facets facing up, matched per lowest vertex (a counting sort, no hashing):
/// the *border* edges, that no facet facing up runs along the other way, as vertex pairs; and
/// one pair of facets facing up for each edge they share, whose union covers the hull of their
/// u ranges (in parts).
fn adjacency(
    triangles: &[[u32; 3]],
    up: &[bool],
    vertices: usize,
) -> (Vec<[u32; 2]>, Vec<Vec<[u32; 2]>>) {
    // In parallel over ranges of lowest vertices, each scanning every edge for its own.
    let parts = rayon::current_num_threads().max(1);
    let cut = |k: usize| (vertices * k / parts) as u32;
    let found: Vec<Adjacent> = (0..parts)
        .into_par_iter()
        .map(|k| adjacency_of(triangles, up, cut(k)..cut(k + 1)))
        .collect();
    // The pairs stay in parts, so that no copy of them all is ever made.
    let mut border = Vec::new();
    let mut pairs = Vec::new();
    for (b, p) in found {
        border.extend(b);
        pairs.push(p);
    }
    (border, pairs)
}

/// The border edges and the pairs of facets sharing an edge, of some edges.
type Adjacent = (Vec<[u32; 2]>, Vec<[u32; 2]>);

/// [`adjacency`] for the edges whose lower vertex lies in `vs`.
fn adjacency_of(triangles: &[[u32; 3]], up: &[bool], vs: std::ops::Range<u32>) -> Adjacent {
    let len = (vs.end - vs.start) as usize;
    let mut start = vec![0u32; len + 1];
    let edges = || {
        triangles
            .iter()
            .zip(up)
            .enumerate()
            .filter(|(_, (_, &u))| u)
            .flat_map(|(f, (t, _))| (0..3).map(move |k| (t[k], t[(k + 1) % 3], f as u32)))
            .filter(|&(a, b, _)| vs.contains(&a.min(b)))
    };
    for (a, b, _) in edges() {
        start[(a.min(b) - vs.start) as usize + 1] += 1;
    }
    for k in 0..len {
        start[k + 1] += start[k];
    }
    // The other end shifted up by one bit for the direction (set when the edge runs from the
    // lower vertex), and the facet: sorting puts an edge's entries together.
    let mut other = vec![0u64; start[len] as usize];
    let mut fill = start.clone();
    for (a, b, f) in edges() {
        let (lo, hi, dir) = if a < b { (a, b, 1) } else { (b, a, 0) };
        let at = &mut fill[(lo - vs.start) as usize];
        other[*at as usize] = ((hi as u64) << 1 | dir) << 32 | f as u64;
        *at += 1;
    }
    drop(fill);
    let (mut border, mut pairs) = (Vec::new(), Vec::new());
    for v in 0..len {
        // A vertex has a few edges: each is matched by a scan of the others.
        let run = &mut other[start[v] as usize..start[v + 1] as usize];
        for i in 0..run.len() {
            let hi = run[i] >> 33;
            if hi == u64::MAX >> 33 {
                continue;
            }
            let mut by_dir = [u32::MAX; 2];
            for j in i..run.len() {
                if run[j] >> 33 == hi {
                    let d = (run[j] >> 32 & 1) as usize;
                    if by_dir[d] == u32::MAX {
                        by_dir[d] = run[j] as u32;
                    }
                    run[j] = u64::MAX;
                }
            }
            if by_dir.contains(&u32::MAX) {
                border.push([vs.start + v as u32, hi as u32]);
            } else {
                pairs.push(by_dir);
            }
        }
    }
    (border, pairs)
}

/// A facet asked about in the sweep: the step at which it is, its highest corner's v plus the
/// margin and its lowest less the margin (for the border test), rounded outwards to `f32`, and
/// the bins its u range meets.
struct Asked {
    step: u32,
    f: u32,
    v_max: f32,
    v_min: f32,
    meet: [u32; 2],
}

/// A facet's ranges of u, v and h, rounded outwards to `f32` (a cover, which needs its u range
/// rounded inwards, steps each end back by one `f32`).
struct Reach {
    u: [f32; 2],
    v: [f32; 2],
    h: [f32; 2],
}

/// Two facets sharing an edge, as an occluder: the lower of their lowest v and of their nearest
/// h (less the margin), and the bins that the hull of their u ranges covers.
struct Cover {
    v_min: f32,
    h_min: f32,
    inside: [u32; 2],
}

/// One stripe of the sweep: per asked facet (in `asked`'s order), whether every bin of the
/// stripe that it meets lies above it and has its border below it.
fn sweep(
    stripe: std::ops::Range<usize>,
    steps: usize,
    (at, asked): (&[u32], &[Asked]),
    (join_at, covers): (&[u32], &[Cover]),
    border: &Border,
) -> Vec<bool> {
    let clip = |a: u32, b: usize| {
        let lo = (a as usize).clamp(stripe.start, stripe.end);
        lo..b.min(stripe.end).max(lo)
    };
    // Per bin, the highest lowest v of the covers so far, and that cover's nearest h.
    let mut top = vec![(f32::NEG_INFINITY, 0f32); stripe.end];
    let mut passed = vec![false; asked.len()];
    for k in (0..steps).rev() {
        for c in &covers[join_at[k] as usize..join_at[k + 1] as usize] {
            for t in &mut top[clip(c.inside[0], c.inside[1] as usize)] {
                if c.v_min > t.0 {
                    *t = (c.v_min, c.h_min);
                }
            }
        }
        let ks = at[k] as usize..at[k + 1] as usize;
        for (x, p) in asked[ks.clone()].iter().zip(&mut passed[ks]) {
            let meet = clip(x.meet[0], x.meet[1] as usize + 1);
            // The slice is walked from the cover's point towards the viewer: only the border
            // beyond the cover's nearest h matters. It is tested last, as it costs more.
            *p = top[meet.clone()].iter().all(|t| t.0 > x.v_max)
                && meet
                    .into_iter()
                    .all(|b| border.above(b, top[b].1 as f64) < x.v_min as f64);
        }
    }
    passed
}

/// The largest `f32` at most x.
fn down(x: f64) -> f32 {
    let y = x as f32;
    if y as f64 > x {
        before(y)
    } else {
        y
    }
}

/// The smallest `f32` at least x.
fn up32(x: f64) -> f32 {
    let y = x as f32;
    if (y as f64) < x {
        after(y)
    } else {
        y
    }
}

/// The next `f32` towards −∞ (y finite or +∞).
fn before(y: f32) -> f32 {
    match y {
        0.0 => -f32::from_bits(1),
        _ if y > 0.0 => f32::from_bits(y.to_bits() - 1),
        _ => f32::from_bits(y.to_bits() + 1),
    }
}

/// The next `f32` towards +∞ (y finite or −∞).
fn after(y: f32) -> f32 {
    match y {
        0.0 => f32::from_bits(1),
        _ if y > 0.0 => f32::from_bits(y.to_bits() + 1),
        _ => f32::from_bits(y.to_bits() - 1),
    }
}

/// Where each key's run starts in a list sorted by key, for keys below `n` (others last).
fn starts(n: usize, keys: impl Iterator<Item = u32>) -> Vec<u32> {
    let mut at = vec![0u32; n + 1];
    for k in keys {
        if (k as usize) < n {
            at[k as usize + 1] += 1;
        }
    }
    for k in 0..n {
        at[k + 1] += at[k];
    }
    at
}

/// The share of facets facing away from ω from which the proof is tried. It costs about half a
/// second per 2 M facets (2 cores) and pays where many facets are hidden, which facets facing
/// away tell: at 2 M facets, alternating, it lost 4 % at θ = 75° (22 % facing away) and won
/// 32 % at 80° (30 %) and 30–62 % at 85° (40 %).
const WORTH_TRYING: f64 = 0.25;

/// n·ω of a triangle in `f64` (a guide: its sign may be wrong for facets nearly edge-on).
fn facing(positions: &[[f64; 3]], t: &[u32; 3], omega: [f64; 3]) -> f64 {
    let [a, b, c] = t.map(|k| positions[k as usize]);
    let (e, f) = (
        [0, 1, 2].map(|i| b[i] - a[i]),
        [0, 1, 2].map(|i| c[i] - a[i]),
    );
    let n = [
        e[1] * f[2] - e[2] * f[1],
        e[2] * f[0] - e[0] * f[2],
        e[0] * f[1] - e[1] * f[0],
    ];
    n[0] * omega[0] + n[1] * omega[1] + n[2] * omega[2]
}

/// The facets asked about (those in `ask` that face the viewer: asking fewer is safe), each with
/// the step at which it is asked, its v range and the bins it meets.
fn asked_of(
    ask: &[bool],
    toward: &[bool],
    reach: &[Reach],
    (bins, steps): (&Bins, &Bins),
    pad: f64,
) -> Vec<Asked> {
    let ids: Vec<u32> = (0..ask.len() as u32)
        .into_par_iter()
        .with_min_len(4096)
        // Facets facing away are not worked on: not worth asking about (asking fewer is safe).
        .filter(|&f| ask[f as usize] && toward[f as usize])
        .collect();
    ids.par_iter()
        .with_min_len(4096)
        .map(|&f| {
            let r = &reach[f as usize];
            let meet = bins.meeting(r.u[0] as f64 - pad, r.u[1] as f64 + pad);
            Asked {
                step: steps.up_to(r.h[1] as f64 + pad) as u32,
                f,
                v_max: up32(r.v[1] as f64 + pad),
                v_min: down(r.v[0] as f64 - pad),
                meet: [*meet.start() as u32, *meet.end() as u32],
            }
        })
        .collect()
}

/// The surface's border edges, per bin of u: each edge's highest h and v, the v's as running
/// maxima by decreasing h within a bin.
fn border_of(border_edges: Vec<[u32; 2]>, sl: &Slices, bins: &Bins, pad: f64) -> Border {
    let mut entries: Vec<(u32, f64, f64)> = Vec::new();
    for ed in border_edges {
        let (ulo, uhi) = sl.range(&ed, 0);
        let (_, vhi) = sl.range(&ed, 1);
        let (_, hhi) = sl.range(&ed, 2);
        for k in bins.meeting(ulo - pad, uhi + pad) {
            entries.push((k as u32, hhi, vhi));
        }
    }
    entries.par_sort_unstable_by(|a, b| a.0.cmp(&b.0).then(b.1.total_cmp(&a.1)));
    let start = starts(bins.n, entries.iter().map(|en| en.0));
    let h = entries.iter().map(|en| en.1).collect();
    let mut v: Vec<f64> = entries.iter().map(|en| en.2).collect();
    for k in 0..bins.n {
        let run = &mut v[start[k] as usize..start[k + 1] as usize];
        for j in 1..run.len() {
            run[j] = run[j].max(run[j - 1]);
        }
    }
    Border { start, h, v }
}

/// The adjacent pairs as covers, part by part (each part dropped once it is read): their hulls'
/// u ends rounded inwards, as bins wholly inside, their lowest v and h.
fn covers_of(pairs: Vec<Vec<[u32; 2]>>, reach: &[Reach], bins: &Bins, pad: f64) -> Vec<Cover> {
    let mut covers: Vec<Cover> = Vec::with_capacity(pairs.iter().map(Vec::len).sum());
    for part in pairs {
        covers.par_extend(part.par_iter().with_min_len(4096).map(|&[a, b]| {
            let (ra, rb) = (&reach[a as usize], &reach[b as usize]);
            // The hull's ends rounded inwards: an f32 rounded down from x lies below x by less
            // than one step, and one rounded up lies above it by less.
            let lo = after(ra.u[0].min(rb.u[0])) as f64;
            let hi = before(ra.u[1].max(rb.u[1])) as f64;
            let inside = bins.inside(lo + pad, hi - pad);
            Cover {
                v_min: ra.v[0].min(rb.v[0]),
                h_min: down(ra.h[0].min(rb.h[0]) as f64 - pad),
                inside: [inside.start as u32, inside.end as u32],
            }
        }));
    }
    covers
}

/// The sweep, downwards in h, in parallel over stripes of bins: a facet is proven hidden when
/// it is in every stripe that it meets. The proven facets.
fn swept(
    bins: &Bins,
    steps: &Bins,
    (at, asked): (&[u32], &[Asked]),
    (join_at, covers): (&[u32], &[Cover]),
    border: &Border,
) -> Vec<u32> {
    let parts = rayon::current_num_threads().max(1);
    let stripes: Vec<std::ops::Range<usize>> = (0..parts)
        .map(|k| bins.n * k / parts..bins.n * (k + 1) / parts)
        .collect();
    let passed: Vec<Vec<bool>> = stripes
        .par_iter()
        .map(|s| sweep(s.clone(), steps.n, (at, asked), (join_at, covers), border))
        .collect();
    let proven = (0..asked.len()).filter(|&i| passed.iter().all(|p| p[i]));
    proven.map(|i| asked[i].f).collect()
}

/// Per facet, whether it is proven wholly hidden from ω (see the module's docs); only facets
/// for which `ask` holds and that face ω are tried. `None` when the proof is not tried: ω has no
/// horizontal part, or fewer than [`WORTH_TRYING`] of the facets face away (in `f64`: a guide,
/// not a decision that needs to be exact). The surface must not wrap around (a periodic surface
/// has no border to end a slice).
pub(crate) fn hidden(
    positions: &[[f64; 3]],
    triangles: &[[u32; 3]],
    omega: [f64; 3],
    centre: [f64; 3],
    ask: &[bool],
) -> Option<Vec<bool>> {
    let n = triangles.len();
    if omega[0] * omega[0] + omega[1] * omega[1] <= 0.0 || positions.len() >= 1 << 31 {
        return None;
    }
    let toward: Vec<bool> = triangles
        .par_iter()
        .with_min_len(4096)
        .map(|t| facing(positions, t, omega) > 0.0)
        .collect();
    let away = toward.par_iter().filter(|&&t| !t).count();
    if (away as f64) < WORTH_TRYING * n as f64 {
        return None;
    }
    let sl = Slices::of(positions, omega, centre);
    let e = sl.err;
    // Every comparison is padded by 3·err: err for each side, and err more than the rounding
    // of the padded value (err ≥ 64ε·M is far above an ulp of any coordinate).
    let pad = 3.0 * e;
    let up: Vec<bool> = triangles
        .par_iter()
        .with_min_len(4096)
        .map(|t| faces_up(t.map(|k| positions[k as usize])))
        .collect();
    let bins = {
        let (lo, hi) = sl.span(0);
        // A quarter of a facet's mean u extent (from a sample): a pair of facets covers a few.
        let step = (n / 4096).max(1);
        let (sum, cnt) = (0..n).step_by(step).fold((0.0, 0usize), |(s, c), f| {
            let (a, b) = sl.range(&triangles[f], 0);
            (s + (b - a), c + 1)
        });
        let w = (0.25 * sum / cnt as f64).max((hi - lo) / (64.0 * n as f64 + 64.0));
        if w.is_nan() || w <= 0.0 || !(hi - lo).is_finite() {
            return None;
        }
        // Padded so that every exact u of the input lies in a bin.
        Bins::over(lo - 2.0 * pad, hi + 2.0 * pad, w)
    };
    let (border_edges, pairs) = adjacency(triangles, &up, positions.len());
    let border = border_of(border_edges, &sl, &bins, pad);
    // The h axis in bins too (`steps`): the sweep goes through them downwards. A facet asked
    // about at a step lies below the step's end; a facet joins at a step that ends below its
    // h_min, so that `top` only holds facets wholly in front of those asked about.
    let steps = {
        let (lo, hi) = sl.span(2);
        let w = (1.0 / bins.per).max((hi - lo) / (64.0 * n as f64 + 64.0));
        Bins::over(lo - 2.0 * pad, hi + 2.0 * pad, w)
    };
    // Every facet's ranges, rounded outwards to f32: all that the sweep needs of it.
    let reach: Vec<Reach> = triangles
        .par_iter()
        .with_min_len(4096)
        .map(|t| {
            let r = |k| {
                let (lo, hi) = sl.range(t, k);
                [down(lo), up32(hi)]
            };
            Reach {
                u: r(0),
                v: r(1),
                h: r(2),
            }
        })
        .collect();
    drop(sl);
    let mut covers = covers_of(pairs, &reach, &bins, pad);
    // A cover joins at a step that ends below its nearest h (less the margin); none when no
    // step is that low.
    let join = |c: &Cover| steps.below(c.h_min as f64).map_or(u32::MAX, |k| k as u32);
    // In order of their steps: sorted by h_min, of which the step is a monotone function
    // (compared by `total_cmp`, not by the step itself, whose floor at each of the sort's
    // n log n comparisons took 17 % of the exact method's time at 2 M facets and θ = 85°),
    // then with the covers that join at no step (the lowest h_min) moved last.
    covers.par_sort_unstable_by(|a, b| a.h_min.total_cmp(&b.h_min));
    let none = covers.partition_point(|c| join(c) == u32::MAX);
    covers.rotate_left(none);
    let mut asked = asked_of(ask, &toward, &reach, (&bins, &steps), pad);
    drop((reach, toward));
    asked.par_sort_unstable_by_key(|x| x.step);
    let at = starts(steps.n, asked.iter().map(|x| x.step));
    let join_at = starts(steps.n, covers.iter().map(join));
    let proven = swept(&bins, &steps, (&at, &asked), (&join_at, &covers), &border);
    drop((asked, covers));
    let mut out = vec![false; n];
    for f in proven {
        out[f as usize] = true;
    }
    Some(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::visibility::{compute_with, Keep};
    use crate::Boundary;

    /// A smooth n × n grid heightfield over the unit square (a few waves, slopes near 1), split
    /// into two triangles a cell, as grid surfaces are.
    fn waves(n: usize) -> (Vec<[f64; 3]>, Vec<[u32; 3]>) {
        let z = |x: f64, y: f64| {
            0.04 * (9.0 * x + 2.0).sin() * (7.0 * y).cos() + 0.02 * (23.0 * x - 17.0 * y).sin()
        };
        let mut pos = Vec::new();
        for j in 0..=n {
            for i in 0..=n {
                let (x, y) = (i as f64 / n as f64, j as f64 / n as f64);
                pos.push([x, y, z(x, y)]);
            }
        }
        let id = |i: usize, j: usize| (j * (n + 1) + i) as u32;
        let mut tri = Vec::new();
        for j in 0..n {
            for i in 0..n {
                tri.push([id(i, j), id(i + 1, j), id(i + 1, j + 1)]);
                tri.push([id(i, j), id(i + 1, j + 1), id(i, j + 1)]);
            }
        }
        (pos, tri)
    }

    /// On a surface too large for the rational reference: every facet proven hidden is found
    /// hidden by cutting too (its area there within its bound), and so the totals agree; and
    /// the proof takes a good share of the facets at grazing angles, along the grid (φ = 0,
    /// where the facets of a row all end at the same u) and across it.
    #[test]
    fn proven_facets_are_hidden_when_cut_too() {
        let (pos, tri) = waves(64);
        for (theta, phi) in [(85f64, 0f64), (85.0, 30.0), (80.0, 200.0), (88.0, -100.0)] {
            let (t, p) = (theta.to_radians(), phi.to_radians());
            let omega = [t.sin() * p.cos(), t.sin() * p.sin(), t.cos()];
            let run =
                |h| compute_with(&pos, &tri, omega, &Boundary::None, Keep::Nothing, h).unwrap();
            let (with, without) = (run(true).vis, run(false).vis);
            let counted = with.counted.iter().filter(|&&c| c).count();
            let mut proven = 0;
            for f in 0..tri.len() {
                if with.counted[f] && with.facet_bound[f] == 0.0 {
                    proven += 1;
                    assert!(
                        without.visible[f] <= without.facet_bound[f],
                        "{theta} {phi}: facet {f} proven hidden, cut to {} (bound {})",
                        without.visible[f],
                        without.facet_bound[f]
                    );
                }
            }
            assert!(
                (with.visible_area - without.visible_area).abs()
                    <= with.error_bound + without.error_bound,
                "{theta} {phi}"
            );
            assert!(without.error_bound >= with.error_bound, "{theta} {phi}");
            assert!(
                proven * 20 >= counted,
                "{theta} {phi}: {proven} of {counted} proven hidden"
            );
        }
    }

    #[test]
    fn rounding_outwards_to_f32() {
        for x in [0.1, -0.1, 1e-50, -1e-50, 3.0, 1e300, -1e300, 0.0] {
            let (d, u) = (down(x), up32(x));
            assert!((d as f64) <= x && (u as f64) >= x, "{x}: {d} {u}");
            assert!(u as f64 - d as f64 <= (x.abs() * 1.2e-7).max(3e-45) || x.abs() > 3e38);
        }
    }

    #[test]
    fn bin_ranges_keep_their_promises() {
        let b = Bins::over(0.0, 2.0, 0.25);
        let start = |k: usize| b.lo + k as f64 / b.per;
        for i in 0..200 {
            let (lo, hi) = (i as f64 * 0.0101, i as f64 * 0.0101 + 0.61);
            // Every bin meeting [lo, hi] is in `meeting`.
            let m = b.meeting(lo, hi);
            for k in 0..b.n {
                if start(k) <= hi && start(k + 1) > lo {
                    assert!(m.contains(&k), "{lo} {hi} {k}");
                }
            }
            // Every bin in `inside` lies within [lo, hi]; at most three of those are missing.
            let r = b.inside(lo, hi);
            let all = (0..b.n)
                .filter(|&k| start(k) > lo && start(k + 1) <= hi)
                .count();
            assert!(r.len() + 3 >= all, "{lo} {hi} {r:?}");
            for k in r {
                assert!(start(k) > lo && start(k + 1) <= hi, "{lo} {hi} {k}");
            }
            // The bin `below` x ends at or below x; x lies below the end of `up_to`'s.
            if let Some(k) = b.below(hi) {
                assert!(start(k + 1) <= hi);
            }
            assert!(start(b.up_to(lo) + 1) > lo);
        }
    }

    #[test]
    fn a_flat_square_has_its_outline_as_border() {
        let tri = [[0, 1, 2], [0, 2, 3]];
        let (mut e, pairs) = adjacency(&tri, &[true, true], 4);
        e.sort();
        assert_eq!(e, vec![[0, 1], [0, 3], [1, 2], [2, 3]]);
        assert_eq!(pairs.concat(), vec![[0, 1]]);
        // A facet that is not a graph over xy ends slices at its neighbours' edges.
        let (e, pairs) = adjacency(&tri, &[true, false], 4);
        assert_eq!((e.len(), pairs.concat().len()), (3, 0));
    }
}
