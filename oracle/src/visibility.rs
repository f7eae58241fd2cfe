//! Per-facet exact visible projected area: each front-facing facet minus the projections of the
//! front-facing facets in front of it, computed as exact convex pieces.

use std::borrow::Cow;
use std::sync::atomic::Ordering::Relaxed;
use std::sync::atomic::{AtomicU32, AtomicU64};

use rayon::prelude::*;

use crate::boundary::Boundary;
use crate::frame::{Dd, Frame};
use crate::index::{Index, Rect};
use crate::piece::{Piece, Split, Vertex};
use crate::pool::Pool;
use crate::predicates::{add, apart, orient, Line, P};
use crate::OracleError;

/// What the oracle measured for one direction.
#[derive(Debug, Clone, PartialEq)]
pub struct Visibility {
    /// Per facet: projected area (0 for culled or uncounted facets), length units².
    pub projected: Vec<f64>,
    /// Per facet: exact visible projected area (0 for culled or uncounted facets).
    pub visible: Vec<f64>,
    /// Per facet: counted in the totals (front-facing and inside the boundary's window).
    pub counted: Vec<bool>,
    /// Per facet: an upper bound of the L1 length (|Δu| + |Δv|) of the boundary of its visible
    /// region, and the number of boundary edges: what a sampled (raster) estimate's error scales
    /// with.
    pub visible_boundary: Vec<f64>,
    pub visible_edges: Vec<u32>,
    /// Σ projected over counted facets.
    pub projected_area: f64,
    /// Σ visible over counted facets (equals the area of the union of their visible parts).
    pub visible_area: f64,
    /// Certified bound on |visible_area − V*|, V* the exact visible area of the `f64` input mesh
    /// (see the crate docs, "The bound").
    pub error_bound: f64,
    /// Certified bound on |projected_area − A*|, A* the exact projected area of the counted
    /// front-facing facets of the input.
    pub projected_error_bound: f64,
    /// Per facet: a certified bound on the area of the symmetric difference between the visible
    /// region found and the true one (0 for facets not counted).
    pub facet_bound: Vec<f64>,
}

impl Visibility {
    /// G1 = visible / projected; `None` when nothing counted faces the viewer.
    pub fn g1(&self) -> Option<f64> {
        (self.projected_area > 0.0).then(|| self.visible_area / self.projected_area)
    }

    /// Certified bound on |g1 − V*/A*|: with |V − V*| ≤ e_v and |A − A*| ≤ e_a (A > e_a),
    /// |V/A − V*/A*| ≤ (e_v + (V/A)·e_a) / (A − e_a). `None` when the projected area is not
    /// certainly positive.
    pub fn g1_bound(&self) -> Option<f64> {
        let (a, ea) = (self.projected_area, self.projected_error_bound);
        (a > ea).then(|| {
            let g = self.visible_area / a;
            ((self.error_bound + g * ea) / (a - ea)) * (1.0 + 4.0 * f64::EPSILON)
        })
    }
}

/// Margin, in grid units, by which boxes are grown when looking for occluders. Snapping moves a
/// vertex by at most `delta` ≤ 1.4143 units, so two triangles whose snapped boxes are more than
/// 2·delta < 3 apart cannot meet before snapping either: no occluder that matters is missed.
const MARGIN: i64 = 3;

/// Largest coordinate magnitude accepted: products of two differences stay far from overflow.
pub const MAX_COORDINATE: f64 = 1e150;

/// A front-facing facet on the grid: vertices, bounding box and depth plane. Made when asked
/// from [`Facets`], which holds only what cannot be recomputed from the vertices.
#[derive(Clone, Copy)]
struct Front {
    p: [P; 3],
    bbox: Rect,
    /// Depth plane w(x, y) = w0 + a (x − x0) + b (y − y0), grid coordinates, length units.
    w0: f64,
    a: f64,
    b: f64,
    w_min: f64,
    w_max: f64,
    perimeter: f64,
    /// Thinner than the snapping noise (nearly edge-on): no reliable depth plane.
    thin: bool,
    /// What the gradient's products add up to in magnitude, (|Δw1·y2| + |Δw2·y1|)/|det| and
    /// (|Δw2·x1| + |Δw1·x2|)/|det|: the scale of [`Front::depth`]'s rounding (`depth_error`).
    /// For a needle seen across it these exceed |a| and |b| by its aspect.
    abs_grad: [f64; 2],
}

impl Front {
    #[inline]
    fn depth(&self, x: f64, y: f64, off: [i64; 2], dw: f64) -> f64 {
        let x0 = (self.p[0][0] + off[0]) as f64;
        let y0 = (self.p[0][1] + off[1]) as f64;
        self.w0 + dw + self.a * (x - x0) + self.b * (y - y0)
    }

    /// A bound on the rounding of [`Front::depth`] at (x, y), as 12ε of the magnitudes it sums
    /// (see `depth_error`), with `slack` grid units added to the distances.
    #[inline]
    fn depth_scale(&self, x: f64, y: f64, off: [i64; 2], dw: f64, slack: f64) -> f64 {
        let x0 = (self.p[0][0] + off[0]) as f64;
        let y0 = (self.p[0][1] + off[1]) as f64;
        (self.w0 + dw).abs()
            + self.abs_grad[0] * ((x - x0).abs() + slack)
            + self.abs_grad[1] * ((y - y0).abs() + slack)
    }
}

/// The rounding of a difference of two depth-plane evaluations, from the sum `scale` of both
/// planes' [`Front::depth_scale`]s.
///
/// **Derivation.** `depth` computes ((w0 + dw) + â·X) + b̂·Y with X = fl(x − x0), x0 an exact
/// integer, and â = fl(fl(fl(Δw1·y2) − fl(Δw2·y1)) / fl(det)), Δw1 = fl(w1 − w0): the plane is
/// the one through the snapped corners at the stored depths (their own rounding is τ's). Then
/// |â − a| ≤ γ5·A with A = (|Δw1·y2| + |Δw2·y1|)/|det| ≥ |a|, and |fl(â·X) − a·(x − x0)| ≤
/// (5 + 1 + 1 + O(ε))·ε·A·|x − x0|; likewise for b̂ with B. The three additions add ε each of
/// the partial sums' magnitude, at most |w0 + dw| + A|x − x0| + B|y − y0|. So one evaluation
/// errs by at most 10.1ε of that, and the difference of two by 11.2ε of their sum. The old
/// tolerance, 32ε of the depths' magnitude, took A|x − x0| ≤ |depths|: true for fat facets,
/// but a needle (cell aspect 1:1024) seen across it has A|x − x0| ≈ aspect·|depth range|, and
/// its neighbours' rounding noise near a shared corner read as a crossing.
#[inline]
fn depth_error(scale: f64) -> f64 {
    12.0 * f64::EPSILON * scale * (1.0 + 1e-9)
}

/// The magnitudes behind a snapped triangle's depth gradient ([`Front::abs_grad`]).
fn abs_grad(p: &[P; 3], w: &[f64; 3]) -> [f64; 2] {
    let det = orient(p[0], p[1], p[2]) as f64;
    let (x1, y1) = ((p[1][0] - p[0][0]) as f64, (p[1][1] - p[0][1]) as f64);
    let (x2, y2) = ((p[2][0] - p[0][0]) as f64, (p[2][1] - p[0][1]) as f64);
    let (dw1, dw2) = ((w[1] - w[0]).abs(), (w[2] - w[0]).abs());
    let d = det.abs();
    [
        (dw1 * y2.abs() + dw2 * y1.abs()) / d,
        (dw2 * x1.abs() + dw1 * x2.abs()) / d,
    ]
}

/// The facets on the grid, held per vertex (snapped corners, depths) and, per facet, only its
/// flags ([`FRONT`], [`THIN`]), its depth plane's gradient and its nearest depth: 25 bytes a
/// facet, where a stored [`Front`] took 144. A [`Front`] is made from them when asked, with the
/// same values.
struct Facets<'a> {
    triangles: &'a [[u32; 3]],
    snapped: Vec<P>,
    depth: Vec<f64>,
    flags: Vec<u8>,
    /// The depth plane's gradient (a, b) in grid coordinates; (0, 0) for facets not front-facing.
    grad: Vec<[f64; 2]>,
    /// The largest depth of the facet's corners (its nearest point); 0 for facets not
    /// front-facing. Read for every candidate, so kept rather than gathered from three corners.
    w_max: Vec<f64>,
}

/// A facet's flags: it faces the viewer on the grid; it is thinner than the snapping noise
/// (nearly edge-on: its doubled area is within 32·delta of its L1 perimeter), so its depth
/// plane is not reliable.
const FRONT: u8 = 1;
const THIN: u8 = 2;
/// Proven wholly hidden in exact geometry ([`crate::horizon`]): its visible area is 0 exactly,
/// with no error, and it is not cut.
const HIDDEN: u8 = 4;

impl Facets<'_> {
    fn is_front(&self, f: usize) -> bool {
        self.flags[f] & FRONT != 0
    }

    fn corners(&self, f: usize) -> [P; 3] {
        self.triangles[f].map(|k| self.snapped[k as usize])
    }

    fn depths(&self, f: usize) -> [f64; 3] {
        self.triangles[f].map(|k| self.depth[k as usize])
    }

    #[inline]
    fn bbox(&self, f: usize) -> Rect {
        Rect::of(&self.corners(f))
    }

    /// f's nearest depth; f must face the viewer.
    #[inline]
    fn w_max(&self, f: usize) -> f64 {
        self.w_max[f]
    }

    /// Facet f as a front-facing facet; f must face the viewer.
    #[inline]
    fn get(&self, f: u32) -> Front {
        let f = f as usize;
        debug_assert!(self.is_front(f));
        let p = self.corners(f);
        let w = self.depths(f);
        let [a, b] = self.grad[f];
        Front {
            p,
            bbox: Rect::of(&p),
            w0: w[0],
            a,
            b,
            w_min: w[0].min(w[1]).min(w[2]),
            w_max: self.w_max[f],
            perimeter: l1_perimeter(&p),
            thin: self.flags[f] & THIN != 0,
            abs_grad: abs_grad(&p, &w),
        }
    }
}

/// One periodic copy: grid offset and depth offset.
#[derive(Clone, Copy)]
struct Shift {
    off: [i64; 2],
    dw: f64,
}

/// An estimate (from above, for ordinary meshes) of the peak memory [`visible_areas`] needs for
/// a mesh of this size: per vertex its projections (double-double while snapping, then grid
/// points and depths), per facet its flags, depth-plane gradient, nearest depth, index entries
/// and cells (at most two a facet, 16 bytes each) and results, and per periodic copy its
/// candidates' share.
pub fn estimated_bytes(vertices: usize, facets: usize, copies: usize) -> u64 {
    let (v, f) = (vertices as u64, facets as u64);
    v * 88 + f * (104 + 4 * copies.max(1) as u64) + (16 << 20)
}

/// Computes the exact visible area of every facet seen from `omega` (pointing to the viewer).
pub fn visible_areas(
    positions: &[[f64; 3]],
    triangles: &[[u32; 3]],
    omega: [f64; 3],
    boundary: &Boundary,
) -> Result<Visibility, OracleError> {
    compute(positions, triangles, omega, boundary, Keep::Nothing).map(|o| o.vis)
}

/// Per facet, its visible region as convex polygons in the facet's barycentric coordinates
/// (λ1, λ2) — the point λ0·a + λ1·b + λ2·c with λ0 = 1 − λ1 − λ2 — counter-clockwise; empty for
/// culled or uncounted facets. Barycentric coordinates do not depend on the view, so the regions
/// of two directions can be intersected on the facet (shadowing and masking together).
pub type Regions = Vec<Vec<Vec<[f64; 2]>>>;

/// As [`visible_areas`], also returning every facet's visible [`Regions`].
pub fn visible_regions(
    positions: &[[f64; 3]],
    triangles: &[[u32; 3]],
    omega: [f64; 3],
    boundary: &Boundary,
) -> Result<(Visibility, Regions), OracleError> {
    compute(positions, triangles, omega, boundary, Keep::Regions)
        .map(|o| (o.vis, o.regions.expect("kept")))
}

/// What a run keeps besides the areas.
#[derive(Clone, Copy, PartialEq, Eq)]
pub(crate) enum Keep {
    Nothing,
    /// Visible regions in barycentric coordinates.
    Regions,
    /// Visible pieces on the grid, with their line tables ([`GridRun`]).
    Grid,
}

/// A run's exact pieces on its grid, for work that continues on them (shadowing).
pub(crate) struct GridRun {
    /// Per facet: its line table and visible pieces (empty for facets not worked on).
    pub pieces: Vec<(Vec<Line>, Vec<Piece>)>,
    /// Per facet: the snapped triangle, and whether it is front-facing.
    pub tri: Vec<[P; 3]>,
    pub front: Vec<bool>,
    /// Per facet: the bound on its visible region's symmetric difference, grid units².
    pub bound: Vec<f64>,
    pub delta: f64,
    /// Grid units² to length units².
    pub unit2: f64,
    /// Σ snapping bands of facets that may be wrongly culled (grid units²).
    pub culled_band: f64,
}

pub(crate) struct Output {
    pub vis: Visibility,
    pub regions: Option<Regions>,
    pub grid: Option<GridRun>,
}

pub(crate) fn compute(
    positions: &[[f64; 3]],
    triangles: &[[u32; 3]],
    omega: [f64; 3],
    boundary: &Boundary,
    keep: Keep,
) -> Result<Output, OracleError> {
    compute_with(positions, triangles, omega, boundary, keep, true)
}

/// As [`compute`]; `horizon` says whether facets proven hidden by [`crate::horizon`] are left
/// uncut (the answer is the same either way, up to the bound: the tests compare both).
pub(crate) fn compute_with(
    positions: &[[f64; 3]],
    triangles: &[[u32; 3]],
    omega: [f64; 3],
    boundary: &Boundary,
    keep: Keep,
    horizon: bool,
) -> Result<Output, OracleError> {
    validate(positions, triangles, boundary)?;
    let mut counted = boundary.counted(positions, triangles);
    let centre = bounds_centre(positions);
    // First, while little else is held: the facets proven hidden, which are not cut. A periodic
    // surface has no border to end the horizon's slices.
    let hidden = (horizon && !matches!(boundary, Boundary::Periodic { .. }))
        .then(|| crate::horizon::hidden(positions, triangles, omega, centre, &counted))
        .flatten();
    let mut frame = Frame::new(omega, centre)?;
    let mut screen = Screen::of(&frame, positions);
    let (copies, max_off) = periodic_copies(&frame, boundary, &screen);
    frame.fit_scale(screen.max_abs + max_off);
    let shifts: Vec<Shift> = copies
        .iter()
        .map(|(d, dw)| Shift {
            off: frame.snap(frame.project_dd(frame.centre, *d)),
            dw: *dw,
        })
        .collect();
    // The double-double projections are done with once snapped.
    let snapped: Vec<P> = std::mem::take(&mut screen.proj)
        .into_par_iter()
        .with_min_len(4096)
        .map(|uv| frame.snap(uv))
        .collect();
    // Per-vertex displacement bound, grid units: rounding to the grid (√2/2), and for periodic
    // copies the rounding of the offset too; plus slack for the 2^-100-relative projection error.
    let delta = if shifts.len() > 1 { 1.4143 } else { 0.7072 };
    let depth = std::mem::take(&mut screen.depth);
    let cull = cull(triangles, &counted, &snapped, &depth, delta);
    for (c, fl) in counted.iter_mut().zip(&cull.flags) {
        *c &= fl & FRONT != 0;
    }
    let mut flags = cull.flags;
    for (fl, h) in flags.iter_mut().zip(hidden.iter().flatten()) {
        if *h {
            *fl |= HIDDEN;
        }
    }
    drop(hidden);
    let facets = Facets {
        triangles,
        snapped,
        depth,
        flags,
        grad: cull.grad,
        w_max: cull.w_max,
    };
    let s = frame.scale;
    let units = Units {
        area: 1.0 / (s * s * frame.area_factor),
        // Grid lengths to length units: the screen axes are scaled by |r| and |t| ≥ |r|·|ω|.
        length: 1.0 / (s * frame.r[0].hypot(frame.r[1]) * norm(omega).min(1.0)) * (1.0 + 1e-12),
    };
    let (index, turn) = occluder_index(&facets);
    let mut per = PerFacet::new(triangles.len());
    if let Some(index) = &index {
        let ctx = Ctx {
            facets: &facets,
            index,
            turn,
            shifts: &shifts,
            // The f64 depths (centre-relative, periodic offsets included) err by far less than
            // 32ε of their magnitude; evaluating a plane adds its own rounding (`depth_error`).
            tau: 32.0
                * f64::EPSILON
                * (screen.wlo.abs().max(screen.whi.abs())
                    + (screen.whi - screen.wlo)
                    + shifts.iter().map(|sh| sh.dw.abs()).fold(0.0, f64::max))
                + f64::MIN_POSITIVE,
            delta,
            keep_regions: keep == Keep::Regions,
            keep_grid: keep == Keep::Grid,
            input: (positions, triangles),
            omega,
        };
        work(&ctx, &counted, &mut per, keep != Keep::Nothing)?;
    }
    drop(index);
    // Otherwise nothing faces the viewer: only what culling may have got wrong is bounded.
    Ok(sum_up(
        &facets,
        &cull.bands,
        counted,
        per,
        units,
        delta,
        keep,
    ))
}

/// The per-facet results, grid units until [`sum_up`] turns them into length units. Each is
/// written once, by the thread that worked on the facet, in whatever order the work goes
/// (`f64` values by their bits).
struct PerFacet {
    visible: Vec<AtomicU64>,
    bound: Vec<AtomicU64>,
    boundary: Vec<AtomicU64>,
    edges: Vec<AtomicU32>,
    /// Regions or grid pieces of the facets worked on, when kept.
    extras: Vec<Extra>,
}

impl PerFacet {
    /// Zeroed in parallel: a fresh page is faulted in where it is first written.
    fn new(n: usize) -> PerFacet {
        let zeros = || (0..n).into_par_iter().map(|_| AtomicU64::new(0)).collect();
        PerFacet {
            visible: zeros(),
            bound: zeros(),
            boundary: zeros(),
            edges: (0..n).into_par_iter().map(|_| AtomicU32::new(0)).collect(),
            extras: Vec::new(),
        }
    }
}

/// Values written as bits, back as `f64`s (in place: the two have one layout).
fn floats(v: Vec<AtomicU64>) -> Vec<f64> {
    v.into_iter()
        .map(|a| f64::from_bits(a.into_inner()))
        .collect()
}

/// What a facet keeps besides its numbers (regions or grid pieces, when asked).
type Extra = (u32, Vec<Vec<[f64; 2]>>, (Vec<Line>, Vec<Piece>));

/// The largest tiles of the index (cells on a side) in which the facets are worked on, and the
/// fewest tiles a thread gets on average (smaller tiles where a surface has few cells), so that
/// the threads stay busy to the end.
const TILE: usize = 32;
const TILES_PER_THREAD: usize = 16;

/// Every counted facet worked on in parallel, its numbers written in place; the error of the
/// lowest facet that failed, so that a run's answer does not depend on the threads.
fn work(
    ctx: &Ctx,
    counted: &[bool],
    per: &mut PerFacet,
    keep_extras: bool,
) -> Result<(), OracleError> {
    let failed: std::sync::Mutex<Option<(usize, OracleError)>> = Default::default();
    let extras: std::sync::Mutex<Vec<Extra>> = Default::default();
    // One scratch per thread at a time, lent to each job (rayon makes many jobs).
    let scratches = Pool::new();
    let each = |sc: &mut Scratch, f: u32| {
        let f = f as usize;
        if !counted[f] || ctx.facets.flags[f] & HIDDEN != 0 {
            return;
        }
        match ctx.facet(f as u32, sc) {
            Ok(r) => {
                per.visible[f].store(r.area.to_bits(), Relaxed);
                per.bound[f].store(r.bound.to_bits(), Relaxed);
                per.boundary[f].store(r.boundary_l1.to_bits(), Relaxed);
                per.edges[f].store(r.edges, Relaxed);
                if keep_extras {
                    let mut x = extras.lock().expect("no panics while held");
                    x.push((f as u32, r.regions, r.grid));
                }
            }
            Err(e) => {
                let mut first = failed.lock().expect("no panics while held");
                if first.as_ref().is_none_or(|(g, _)| f < *g) {
                    *first = Some((f, e));
                }
            }
        }
    };
    // Tile by tile, so that the neighbours that the candidates' queries visit are still in
    // cache: numbered row by row, a large grid's rows in front of a facet are too far back
    // (at 8.4 M facets the work took 4.4 against 4.6 s, at 33.5 M 16.7 against 16.8–18.6).
    let per_tile = ctx.index.cells() / (TILES_PER_THREAD * rayon::current_num_threads()).max(1);
    let tile = (per_tile as f64).sqrt().clamp(1.0, TILE as f64) as usize;
    ctx.index.home_tiles(tile).for_each_init(
        || scratches.lease(Scratch::new),
        |sc, facets| facets.for_each(|f| each(sc, f)),
    );
    if let Some((_, e)) = failed.into_inner().expect("no panics while held") {
        return Err(e);
    }
    per.extras = extras.into_inner().expect("no panics while held");
    Ok(())
}

/// Grid units to length units.
#[derive(Clone, Copy)]
struct Units {
    /// Grid units² to length units².
    area: f64,
    /// Grid lengths to an upper bound of lengths (for the visible boundary).
    length: f64,
}

fn norm(v: [f64; 3]) -> f64 {
    (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt()
}

/// The input's checks: a boundary that means something, a non-empty mesh, finite coordinates
/// small enough for the area arithmetic, and indices that exist.
fn validate(
    positions: &[[f64; 3]],
    triangles: &[[u32; 3]],
    boundary: &Boundary,
) -> Result<(), OracleError> {
    boundary.validate()?;
    if triangles.is_empty() {
        return Err(OracleError::Empty);
    }
    if triangles.len() > crate::index::MAX_ITEMS {
        return Err(OracleError::TooManyFacets {
            facets: triangles.len(),
            max: crate::index::MAX_ITEMS,
        });
    }
    if let Some(v) = positions
        .iter()
        .position(|p| p.iter().any(|c| !c.is_finite()))
    {
        return Err(OracleError::NonFinite { vertex: v });
    }
    if let Some(v) = positions
        .iter()
        .position(|p| p.iter().any(|c| c.abs() > MAX_COORDINATE))
    {
        return Err(OracleError::TooLarge { vertex: v });
    }
    for (i, t) in triangles.iter().enumerate() {
        if let Some(&k) = t.iter().find(|&&k| k as usize >= positions.len()) {
            return Err(OracleError::BadIndex {
                triangle: i,
                index: k,
            });
        }
    }
    Ok(())
}

/// The vertices on the screen before snapping: double-double projections, depths, and the
/// screen box (f64 is ample for choosing copies and the scale).
struct Screen {
    proj: Vec<[Dd; 2]>,
    depth: Vec<f64>,
    max_abs: f64,
    /// [u, v] × [min, max].
    bb: [[f64; 2]; 2],
    wlo: f64,
    whi: f64,
}

impl Screen {
    fn of(frame: &Frame, positions: &[[f64; 3]]) -> Screen {
        let proj: Vec<[Dd; 2]> = positions
            .par_iter()
            .with_min_len(4096)
            .map(|&p| frame.project_dd(p, [0.0; 3]))
            .collect();
        let depth: Vec<f64> = positions
            .par_iter()
            .with_min_len(4096)
            .map(|&p| frame.depth(p))
            .collect();
        let mut max_abs = 0f64;
        let mut bb = [[f64::INFINITY, f64::NEG_INFINITY]; 2];
        for uv in &proj {
            for a in 0..2 {
                max_abs = max_abs.max(uv[a].hi.abs());
                bb[a][0] = bb[a][0].min(uv[a].hi);
                bb[a][1] = bb[a][1].max(uv[a].hi);
            }
        }
        let (wlo, whi) = depth
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &w| {
                (a.min(w), b.max(w))
            });
        Screen {
            proj,
            depth,
            max_abs,
            bb,
            wlo,
            whi,
        }
    }
}

/// The copies (xyz offset, depth offset) that can occlude: the surface itself first, then the
/// periodic copies whose screen box meets the surface's; with the largest screen offset.
fn periodic_copies(
    frame: &Frame,
    boundary: &Boundary,
    screen: &Screen,
) -> (Vec<([f64; 3], f64)>, f64) {
    let bb = screen.bb;
    let (wu, wv) = (bb[0][1] - bb[0][0], bb[1][1] - bb[1][0]);
    let mut copies: Vec<([f64; 3], f64)> = vec![([0.0; 3], 0.0)];
    let mut max_off = 0f64;
    let rn = frame.r[0].hypot(frame.r[1]);
    let origin = frame.project_dd(frame.centre, [0.0; 3]);
    for [dx, dy] in boundary.copy_offsets([wu, wv], rn, frame.w[2]) {
        let d = [dx, dy, 0.0];
        let o = frame.project_dd(frame.centre, d);
        let o = [o[0].hi - origin[0].hi, o[1].hi - origin[1].hi];
        if o[0].abs() <= wu && o[1].abs() <= wv {
            max_off = max_off.max(o[0].abs().max(o[1].abs()));
            copies.push((d, d[0] * frame.w[0] + d[1] * frame.w[1]));
        }
    }
    (copies, max_off)
}

/// Which facets face the viewer on the grid, with their depth planes' gradients, and what
/// culling on the snapped triangles may get wrong.
struct Culling {
    flags: Vec<u8>,
    grad: Vec<[f64; 2]>,
    w_max: Vec<f64>,
    bands: Bands,
}

/// Σ snapping bands of facets that may face the viewer though culled (grid units²), and of
/// those among them that are counted.
#[derive(Clone, Copy, Default)]
struct Bands {
    band: f64,
    band_counted: f64,
}

/// The snapping band of a snapped triangle: moving each corner by ≤ delta moves the triangle
/// within 2·delta·perimeter + 4·delta² of its boundary (L1 perimeter, grid units).
fn snapping_band(p: &[P; 3], delta: f64) -> f64 {
    2.0 * delta * l1_perimeter(p) + 4.0 * delta * delta
}

fn l1_perimeter(p: &[P; 3]) -> f64 {
    (0..3)
        .map(|k| {
            let q = crate::predicates::sub(p[(k + 1) % 3], p[k]);
            (q[0].abs() + q[1].abs()) as f64
        })
        .sum()
}

/// Culling is decided on the snapped triangle; a facet whose snapped orientation is ≤ 0 may
/// still face the viewer before snapping when its doubled area |det| is within twice its
/// snapping band: then its true projected area, at most that band, may be missing from the
/// total, and it may occlude as much of others. Both go into the bounds (`band`, counted in
/// `band_counted`).
fn cull(
    triangles: &[[u32; 3]],
    counted: &[bool],
    snapped: &[P],
    depth: &[f64],
    delta: f64,
) -> Culling {
    let n = triangles.len();
    let (mut flags, mut grad, mut w_max) = (vec![0; n], vec![[0.0; 2]; n], vec![0.0; n]);
    // In parallel over fixed chunks, whose bands are summed in chunk order: the same sums
    // whatever the threads.
    const CHUNK: usize = 1 << 14;
    let parts: Vec<Bands> = (
        flags.par_chunks_mut(CHUNK),
        grad.par_chunks_mut(CHUNK),
        w_max.par_chunks_mut(CHUNK),
        triangles.par_chunks(CHUNK),
        counted.par_chunks(CHUNK),
    )
        .into_par_iter()
        .map(|(flags, grad, w_max, triangles, counted)| {
            let mut bands = Bands::default();
            for (i, t) in triangles.iter().enumerate() {
                let p = t.map(|k| snapped[k as usize]);
                let det = orient(p[0], p[1], p[2]);
                if det <= 0 {
                    let b = snapping_band(&p, delta);
                    if (det.unsigned_abs() as f64) < 2.0 * b {
                        bands.band += b;
                        if counted[i] {
                            bands.band_counted += b;
                        }
                    }
                    continue;
                }
                let w = t.map(|k| depth[k as usize]);
                let (x1, y1) = ((p[1][0] - p[0][0]) as f64, (p[1][1] - p[0][1]) as f64);
                let (x2, y2) = ((p[2][0] - p[0][0]) as f64, (p[2][1] - p[0][1]) as f64);
                let detf = det as f64;
                let (dw1, dw2) = (w[1] - w[0], w[2] - w[0]);
                flags[i] = FRONT
                    | if detf <= 32.0 * delta * l1_perimeter(&p) {
                        THIN
                    } else {
                        0
                    };
                grad[i] = [(dw1 * y2 - dw2 * y1) / detf, (dw2 * x1 - dw1 * x2) / detf];
                w_max[i] = w[0].max(w[1]).max(w[2]);
            }
            bands
        })
        .collect();
    let bands = parts.iter().fold(Bands::default(), |a, b| Bands {
        band: a.band + b.band,
        band_counted: a.band_counted + b.band_counted,
    });
    Culling {
        flags,
        grad,
        w_max,
        bands,
    }
}

/// The totals and their bounds from the per-facet results, which turn from grid units into
/// length units in place.
fn sum_up(
    facets: &Facets,
    bands: &Bands,
    counted: Vec<bool>,
    per: PerFacet,
    units: Units,
    delta: f64,
    keep: Keep,
) -> Output {
    let n_all = counted.len();
    let PerFacet {
        visible,
        bound,
        boundary,
        edges,
        extras,
    } = per;
    let (mut visible, mut facet_bound, mut visible_boundary) =
        (floats(visible), floats(bound), floats(boundary));
    let visible_edges: Vec<u32> = edges.into_iter().map(AtomicU32::into_inner).collect();
    let mut projected = vec![0.0; n_all];
    let (mut pa_sum, mut va_sum, mut bound_sum) = (Neumaier::default(), Neumaier::default(), 0.0);
    let mut pa_bound = bands.band_counted;
    let mut grid = (keep == Keep::Grid).then(|| GridRun {
        pieces: vec![(Vec::new(), Vec::new()); n_all],
        tri: (0..n_all).map(|f| facets.corners(f)).collect(),
        front: facets.flags.iter().map(|&fl| fl & FRONT != 0).collect(),
        bound: facet_bound.clone(),
        delta,
        unit2: units.area,
        culled_band: bands.band,
    });
    let mut regions: Option<Regions> = (keep == Keep::Regions).then(|| vec![Vec::new(); n_all]);
    for (f, r, g) in extras {
        if let Some(all) = regions.as_mut() {
            all[f as usize] = r;
        }
        if let Some(run) = grid.as_mut() {
            run.pieces[f as usize] = g;
        }
    }
    let mut n = 0usize;
    for fi in (0..n_all).filter(|&f| counted[f]) {
        let p = facets.corners(fi);
        let pa = orient(p[0], p[1], p[2]) as f64 * 0.5;
        projected[fi] = pa * units.area;
        pa_sum.add(pa);
        va_sum.add(visible[fi]);
        bound_sum += facet_bound[fi];
        visible[fi] *= units.area;
        visible_boundary[fi] *= units.length;
        facet_bound[fi] = facet_bound[fi] * units.area * (1.0 + 4.0 * f64::EPSILON);
        // The projected triangle moves within the band of its own boundary.
        pa_bound += snapping_band(&p, delta);
        n += 1;
    }
    let n = n as f64;
    // A facet wrongly culled may hide up to its own area of the others.
    bound_sum += bands.band;
    let (pa_sum, va_sum) = (pa_sum.sum(), va_sum.sum());
    // Compensated summation of n non-negative terms: error ≤ (2ε + n²ε²)·Σ; the area factor's
    // rounding adds 4ε relative.
    bound_sum += (8.0 * f64::EPSILON + n * n * f64::EPSILON * f64::EPSILON) * va_sum;
    // pa terms are exact halves of integers below 2^107; their sum is compensated likewise.
    pa_bound += (8.0 * f64::EPSILON + n * n * f64::EPSILON * f64::EPSILON) * pa_sum;
    let u = units.area * (1.0 + 4.0 * f64::EPSILON);
    Output {
        vis: Visibility {
            projected,
            visible,
            counted,
            visible_boundary,
            visible_edges,
            projected_area: pa_sum * units.area,
            visible_area: va_sum * units.area,
            error_bound: bound_sum * u,
            projected_error_bound: pa_bound * u,
            facet_bound,
        },
        regions,
        grid,
    }
}

/// Axis-aligned bounds of positions: (min, max).
pub fn bounds(positions: &[[f64; 3]]) -> ([f64; 3], [f64; 3]) {
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for p in positions {
        for k in 0..3 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    (lo, hi)
}

/// Centre of the bounds: what both methods subtract before projecting.
pub fn bounds_centre(positions: &[[f64; 3]]) -> [f64; 3] {
    let (lo, hi) = bounds(positions);
    [
        0.5 * (lo[0] + hi[0]),
        0.5 * (lo[1] + hi[1]),
        0.5 * (lo[2] + hi[2]),
    ]
}

/// One facet's result, grid units.
struct Facet {
    area: f64,
    bound: f64,
    boundary_l1: f64,
    edges: u32,
    /// Visible pieces in barycentric coordinates (only when regions are kept).
    regions: Vec<Vec<[f64; 2]>>,
    /// The line table and the visible pieces on the grid (only when the grid run is kept).
    grid: (Vec<Line>, Vec<Piece>),
}

struct Ctx<'a> {
    facets: &'a Facets<'a>,
    index: &'a Index,
    /// The axes the index boxes facets in, when turned from the grid's.
    turn: Option<crate::turn::Turn>,
    shifts: &'a [Shift],
    /// Depth tolerance of the f64 evaluation alone (length units); a pair's depth comparison
    /// adds what snapping does to their planes (see `facet`).
    tau: f64,
    delta: f64,
    keep_regions: bool,
    keep_grid: bool,
    /// The input, to tell true duplicates (identical positions) from near-coplanar facets and
    /// to prove crossings, and the direction towards the viewer.
    input: (&'a [[f64; 3]], &'a [[u32; 3]]),
    omega: [f64; 3],
}

struct Scratch {
    cands: Vec<(f64, u32, u32)>,
    /// Candidates apart from the facet on the grid: their boxes on f's screen and their L1
    /// perimeters, kept from the corners that the candidates' tests fetched.
    apart: Vec<(Rect, f64)>,
    /// Their perimeters' sum: what they all add to the bound while nothing has cut f.
    apart_perimeters: f64,
    lines: Vec<Line>,
    pieces: Vec<Piece>,
    out: Vec<Piece>,
    inside: Vec<Piece>,
    parts: Vec<Piece>,
    cut: CutScratch,
}

impl Scratch {
    fn new() -> Scratch {
        Scratch {
            cands: vec![],
            apart: vec![],
            apart_perimeters: 0.0,
            lines: vec![],
            pieces: vec![],
            out: vec![],
            inside: vec![],
            parts: vec![],
            cut: CutScratch::default(),
        }
    }
}

impl Ctx<'_> {
    /// Whether facets f and g have the same three positions (bit for bit, in any order); a
    /// periodic copy (si > 0) counts as the same only when g is f itself.
    fn same_positions(&self, f: u32, g: u32, si: u32) -> bool {
        if si != 0 {
            return f == g;
        }
        let (pos, tri) = self.input;
        let key = |i: u32| {
            let mut k = tri[i as usize].map(|v| pos[v as usize].map(f64::to_bits));
            k.sort_unstable();
            k
        };
        key(f) == key(g)
    }

    /// Whether facets f and g of the input pass through each other, proven exactly.
    fn pass_through(&self, f: u32, g: u32) -> bool {
        let (pos, tri) = self.input;
        let corners = |i: u32| tri[i as usize].map(|v| pos[v as usize]);
        crate::crossing::pass_through(corners(f), corners(g), self.omega)
    }

    /// Visible area of facet `f`, its error bound and its visible boundary, grid units: the
    /// facet's triangle, cut by each candidate occluder in front of it, nearest first.
    fn facet(&self, f: u32, sc: &mut Scratch) -> Result<Facet, OracleError> {
        let ff = self.facets.get(f);
        self.candidates(f, &ff, sc);
        sc.lines.clear();
        for k in 0..3 {
            sc.lines.push(Line::through(ff.p[k], ff.p[(k + 1) % 3]));
        }
        sc.pieces.clear();
        sc.pieces.push(Piece::triangle(ff.p, [0, 1, 2]));
        let mut acc = Accrued {
            perimeters: ff.perimeter,
            touched: 1.0,
            vis_box: ff.bbox,
            ambiguous: 0.0,
        };
        for ci in 0..sc.cands.len() {
            if sc.pieces.is_empty() {
                break;
            }
            let (_, g, si) = sc.cands[ci];
            self.occlude(f, &ff, g, si, sc, &mut acc)?;
        }
        // Apart candidates hide nothing on the grid; only what is still visible can be
        // reached by them within the snapping bands.
        if !sc.pieces.is_empty() {
            if acc.vis_box == ff.bbox {
                // Nothing has cut f: what is still visible has f's own box, and every apart
                // candidate's box met it within the margin to be a candidate, so each of them
                // touches, and their sums enter whole (sums of integers, exact in any order).
                debug_assert!(sc.apart.iter().all(|(b, _)| b.meets(&ff.bbox, MARGIN)));
                acc.perimeters += sc.apart_perimeters;
                acc.touched += sc.apart.len() as f64;
            } else {
                for (gbox, perimeter) in &sc.apart {
                    acc.touch(gbox, *perimeter);
                }
            }
        }
        Ok(self.finish(&ff, sc, &acc))
    }

    /// Candidates: front-facing facets (and copies) whose boxes meet f's and that are not
    /// entirely behind it. Those whose snapped triangle lies apart from f's (no overlap of
    /// positive area on the grid) go to `sc.apart`, the others to `sc.cands`, nearest first
    /// (ties by facet, then copy).
    fn candidates(&self, f: u32, ff: &Front, sc: &mut Scratch) {
        sc.cands.clear();
        sc.apart.clear();
        let mut apart_perimeters = 0.0;
        for (si, sh) in self.shifts.iter().enumerate() {
            let q = ff.bbox.shifted([-sh.off[0], -sh.off[1]]).grown(MARGIN);
            // In the index's axes: the grid's, or turned (one more unit for the turn's
            // scaling, `turn.rs`).
            let turned = self.turn.map(|t| {
                let p = ff.p.map(|c| [c[0] - sh.off[0], c[1] - sh.off[1]]);
                (t, t.rect(&p).grown(MARGIN + 1))
            });
            let qi = turned.map_or(q, |(_, r)| r);
            let (cands, apart_ones) = (&mut sc.cands, &mut sc.apart);
            // Each facet comes once per copy.
            self.index.query(&qi, |g| {
                if g == f && si == 0 {
                    return true;
                }
                let g_max = self.facets.w_max(g as usize);
                // Entirely behind f by more than the depth tolerance: cannot occlude, nor can
                // the rest of the cell, whose nearest depths are no larger (the index's order;
                // `dw` is the same for the whole query and rounding is monotone, so their
                // `g_max + dw` are no larger either).
                if g_max + sh.dw < ff.w_min - self.tau {
                    return false;
                }
                // g's corners, fetched once for its box, the apart test and its depth plane.
                let corners = self.facets.corners(g as usize);
                if !Rect::of(&corners).meets(&q, 0)
                    || turned.is_some_and(|(t, r)| !t.rect(&corners).meets(&r, 0))
                {
                    return true;
                }
                let gp = corners.map(|q| add(q, sh.off));
                if apart(&ff.p, &gp) {
                    let perimeter = l1_perimeter(&gp);
                    apart_perimeters += perimeter;
                    apart_ones.push((Rect::of(&gp), perimeter));
                } else if !self.behind_plane(ff, g, &gp, sh.dw) {
                    cands.push((-(g_max + sh.dw), g, si as u32));
                }
                true
            });
        }
        sc.apart_perimeters = apart_perimeters;
        // (g, copy) is unique, so the order is total.
        sc.cands
            .sort_unstable_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)).then(a.2.cmp(&b.2)));
    }

    /// Whether g (copy shifted by `dw` in depth, its corners `gp` on f's screen) lies behind
    /// f's depth plane at each of its corners k by more than
    /// `T_k = 2τ + 2.2·(|∇w_f|₁ + |∇w_g|₁)·(delta + 16) + 2·E_k`, E_k the rounding of the two
    /// planes' difference there with 16 grid units of slack (`depth_error`); neither may be
    /// thin. Then g hides nothing of f and is left out, with no term in f's bound:
    /// - *Sound.* The difference of the snapped planes, d = w_g − w_f, is affine, so on g and
    ///   within delta of it d < −T + |∇|·delta. Snapping moves each plane by at most
    ///   1.1·|∇w|·delta near its triangle, the stored depths by τ and the evaluation by E, so
    ///   wherever the true f and g overlap, the true g is behind the true f.
    /// - *No area changes.* An overlap vertex lies on g within its error η (< 16 grid units
    ///   for any crossing on the grid), where the evaluation's rounding is at most the largest
    ///   E_k (its magnitudes are convex in the position): `in_front` would have found every d
    ///   there below −(τ + 1.1·|∇|·(delta + η) + E) and answered that g is behind.
    #[inline]
    fn behind_plane(&self, ff: &Front, g: u32, gp: &[P; 3], dw: f64) -> bool {
        let gi = g as usize;
        if ff.thin || self.facets.flags[gi] & THIN != 0 {
            return false;
        }
        let [ag, bg] = self.facets.grad[gi];
        let t = 2.0 * self.tau
            + 2.2 * (ff.a.abs() + ff.b.abs() + ag.abs() + bg.abs()) * (self.delta + 16.0);
        let w = self.facets.depths(gi);
        let [ga, gb] = abs_grad(gp, &w);
        // g's plane at its own corners is the stored depth; within 16 units of them its
        // rounding grows by its magnitudes over that slack.
        let g_slack = (w[0] + dw)
            .abs()
            .max((w[1] + dw).abs())
            .max((w[2] + dw).abs())
            + 16.0 * (ga + gb)
            + (0..3)
                .map(|k| {
                    ga * (gp[k][0] - gp[0][0]).abs() as f64
                        + gb * (gp[k][1] - gp[0][1]).abs() as f64
                })
                .fold(0.0, f64::max);
        let e = (0..3)
            .map(|k| {
                let (x, y) = (gp[k][0] as f64, gp[k][1] as f64);
                depth_error(ff.depth_scale(x, y, [0, 0], 0.0, 16.0) + g_slack)
            })
            .fold(0.0, f64::max);
        (0..3).all(|k| {
            let (x, y) = (gp[k][0] as f64, gp[k][1] as f64);
            w[k] + dw - ff.depth(x, y, [0, 0], 0.0) < -(t + 2.0 * e)
        })
    }

    /// Removes from f's visible pieces what candidate g (copy si) hides, keeping the bound's
    /// terms in `acc`.
    fn occlude(
        &self,
        f: u32,
        ff: &Front,
        g: u32,
        si: u32,
        sc: &mut Scratch,
        acc: &mut Accrued,
    ) -> Result<(), OracleError> {
        let sh = self.shifts[si as usize];
        let gf = self.facets.get(g);
        let gp = gf.p.map(|q| [q[0] + sh.off[0], q[1] + sh.off[1]]);
        let gbox = gf.bbox.shifted(sh.off);
        if !gbox.meets(&acc.vis_box, MARGIN) {
            return Ok(());
        }
        let base = sc.lines.len() as u32;
        for k in 0..3 {
            sc.lines.push(Line::through(gp[k], gp[(k + 1) % 3]));
        }
        // Wholly nearer than f (depth ranges apart by more than the tolerance): whatever they
        // overlap, g is in front, so the pieces are split in place and what lies inside g is
        // dropped, without copies or a depth test.
        if gf.w_min + sh.dw > ff.w_max + self.tau && !ff.thin && !gf.thin {
            sc.out.clear();
            for piece in sc.pieces.drain(..) {
                cut_by_triangle(
                    Cow::Owned(piece),
                    &sc.lines,
                    base,
                    &mut sc.cut,
                    &mut sc.parts,
                    &mut sc.out,
                );
            }
            std::mem::swap(&mut sc.pieces, &mut sc.out);
            acc.hidden_by(&gf, &sc.pieces);
            return Ok(());
        }
        sc.out.clear();
        sc.inside.clear();
        for piece in &sc.pieces {
            if let Some(r) = cut_by_triangle(
                Cow::Borrowed(piece),
                &sc.lines,
                base,
                &mut sc.cut,
                &mut sc.parts,
                &mut sc.out,
            ) {
                sc.inside.push(r);
            }
        }
        if sc.inside.is_empty() {
            // No overlap on the grid; within the snapping tolerance it might overlap.
            acc.perimeters += gf.perimeter;
            acc.touched += 1.0;
            sc.lines.truncate(base as usize);
            return Ok(());
        }
        if self.in_front(f, ff, (g, &gf), si, sc, acc)? {
            std::mem::swap(&mut sc.pieces, &mut sc.out);
            acc.hidden_by(&gf, &sc.pieces);
        } else {
            sc.lines.truncate(base as usize);
        }
        Ok(())
    }

    /// The depth order of g (copy si) and f on their overlap (`sc.inside`): whether g is in
    /// front. The difference of two planes is affine, so it has one sign on the (convex)
    /// overlap unless the facets pass through each other.
    fn in_front(
        &self,
        f: u32,
        ff: &Front,
        (g, gf): (u32, &Front),
        si: u32,
        sc: &Scratch,
        acc: &mut Accrued,
    ) -> Result<bool, OracleError> {
        let sh = self.shifts[si as usize];
        // Snapping moves a facet's corners by ≤ delta on the screen, and with them its depth
        // plane by ≤ |∇w|·delta (∇w = (a, b), within 1/32 of the true gradient unless the
        // facet is thin); the vertex's own error adds |∇w|·eta, the stored depths τ and the
        // evaluation its rounding (`depth_error`). Beyond that tolerance, vertex by vertex, a
        // sign is the true one.
        let slope = 1.1 * (ff.a.abs() + ff.b.abs() + gf.a.abs() + gf.b.abs());
        let (mut front, mut behind) = (false, false);
        let (mut dmax, mut dmin) = (f64::NEG_INFINITY, f64::INFINITY);
        for piece in &sc.inside {
            for v in &piece.verts {
                let d = gf.depth(v.x, v.y, sh.off, sh.dw) - ff.depth(v.x, v.y, [0, 0], 0.0);
                let scale = gf.depth_scale(v.x, v.y, sh.off, sh.dw, v.eta)
                    + ff.depth_scale(v.x, v.y, [0, 0], 0.0, v.eta);
                let tol = self.tau + slope * (self.delta + v.eta) + depth_error(scale);
                front |= d > tol;
                behind |= d < -tol;
                dmax = dmax.max(d);
                dmin = dmin.min(d);
            }
        }
        let overlap = || {
            sc.inside
                .iter()
                .map(|p| p.area().0 + p.area().1)
                .sum::<f64>()
        };
        // A facet thinner than the snapping noise has no reliable depth plane: decide by the
        // dominant sign, and count the whole contested overlap in the bound, since either
        // answer is within it of the truth.
        let contested = ff.thin || gf.thin;
        if contested {
            acc.ambiguous += overlap();
        }
        Ok(if front && behind {
            // Both signs beyond the tolerance: refused only where the crossing is proven
            // exactly on the input (`crossing.rs`); otherwise the overlap is contested too.
            if !contested {
                if si == 0 && self.pass_through(f, g) {
                    return Err(OracleError::Interpenetrating {
                        a: f.min(g) as usize,
                        b: f.max(g) as usize,
                    });
                }
                acc.ambiguous += overlap();
            }
            dmax + dmin > 0.0
        } else if front {
            true
        } else if behind {
            false
        } else {
            // Coplanar overlap (duplicate facets): the surface itself before its periodic
            // copies, then the lower index, in front: the order in which a `Less` depth test
            // draws them (copy by copy, facets in index order). That is the definition for
            // true duplicates (the same three positions, a copy shifted by a whole period
            // included); for facets that are merely within τ of coplanar the order is a guess,
            // and the overlap goes into the bound.
            if !self.same_positions(f, g, si) {
                acc.ambiguous += overlap();
            }
            (si, g) < (0, f)
        })
    }

    /// The facet's result from its remaining pieces and the bound's terms.
    fn finish(&self, ff: &Front, sc: &Scratch, acc: &Accrued) -> Facet {
        let (mut area, mut err, mut boundary_l1, mut edges) = (0.0, 0.0, 0.0, 0);
        for p in &sc.pieces {
            let (a, e) = p.area();
            area += a;
            err += e + f64::EPSILON * a.abs();
            boundary_l1 += p.perimeter_l1();
            edges += p.verts.len() as u32;
        }
        // Moving every vertex of the input by at most `delta` moves each triangle within the
        // delta-neighbourhood of its boundary: area ≤ 2·delta·perimeter + 4·delta² per triangle.
        let geom = 2.0 * self.delta * acc.perimeters + 4.0 * self.delta * self.delta * acc.touched;
        let regions = if self.keep_regions {
            barycentric(ff, &sc.pieces)
        } else {
            Vec::new()
        };
        let grid = if self.keep_grid {
            (sc.lines.clone(), sc.pieces.clone())
        } else {
            (Vec::new(), Vec::new())
        };
        Facet {
            area,
            bound: geom + err + acc.ambiguous,
            boundary_l1,
            edges,
            regions,
            grid,
        }
    }
}

/// The index of the front-facing facets' boxes, each cell's facets nearest first so that a
/// query can stop at the first one wholly behind the facet it asks for; boxed in axes turned to
/// long thin facets' direction where that makes their boxes tight (`turn.rs`: a sample of 4096
/// facets decides). `None` where nothing faces the viewer.
fn occluder_index(facets: &Facets) -> (Option<Index>, Option<crate::turn::Turn>) {
    let ids: Vec<u32> = (0..facets.triangles.len() as u32)
        .into_par_iter()
        .with_min_len(4096)
        .filter(|&i| facets.is_front(i as usize))
        .collect();
    let step = (ids.len() / 4096).max(1);
    let turn = crate::turn::choose(
        ids.iter()
            .step_by(step)
            .map(|&i| facets.corners(i as usize)),
    );
    let index = (!ids.is_empty()).then(|| {
        Index::build(
            &ids,
            |i| match &turn {
                Some(t) => t.rect(&facets.corners(i as usize)),
                None => facets.bbox(i as usize),
            },
            |i| facets.w_max(i as usize),
        )
    });
    (index, turn)
}

/// What one facet's work accrues for its bound: the perimeters and number of the triangles
/// that shaped its pieces, the box of what is still visible, and contested overlaps.
struct Accrued {
    perimeters: f64,
    touched: f64,
    vis_box: Rect,
    ambiguous: f64,
}

impl Accrued {
    /// A candidate apart from f on the grid hides nothing; before snapping it may still overlap
    /// f within the bands, so when its box meets what is left visible (after every occluder
    /// has cut) its perimeter enters the bound, as for any occluder that touches f. That the
    /// final visible box suffices: the true visible region lies within delta of the pieces
    /// found, outside the bands already counted, and g's box is more than `MARGIN` from them.
    fn touch(&mut self, gbox: &Rect, perimeter: f64) {
        if gbox.meets(&self.vis_box, MARGIN) {
            self.perimeters += perimeter;
            self.touched += 1.0;
        }
    }

    /// An occluder g cut the pieces: its boundary shapes them, and the visible box shrinks.
    fn hidden_by(&mut self, gf: &Front, pieces: &[Piece]) {
        self.perimeters += gf.perimeter;
        self.touched += 1.0;
        if !pieces.is_empty() {
            self.vis_box = bbox_of(pieces);
        }
    }
}

/// Pieces on the grid in the barycentric coordinates of the facet's snapped triangle.
fn barycentric(ff: &Front, pieces: &[Piece]) -> Vec<Vec<[f64; 2]>> {
    let (a, b, c) = (ff.p[0], ff.p[1], ff.p[2]);
    let (e1, e2) = (
        [(b[0] - a[0]) as f64, (b[1] - a[1]) as f64],
        [(c[0] - a[0]) as f64, (c[1] - a[1]) as f64],
    );
    let det = e1[0] * e2[1] - e1[1] * e2[0];
    pieces
        .iter()
        .map(|p| {
            p.verts
                .iter()
                .map(|v| {
                    let d = [v.x - a[0] as f64, v.y - a[1] as f64];
                    [
                        (d[0] * e2[1] - d[1] * e2[0]) / det,
                        (e1[0] * d[1] - e1[1] * d[0]) / det,
                    ]
                })
                .collect()
        })
        .collect()
}

/// Scratch space for [`cut_by_triangle`].
#[derive(Default)]
pub(crate) struct CutScratch {
    /// The piece's vertices' sides of the triangle's three lines, line by line.
    table: Vec<i32>,
    /// The sides of the part still being cut, of the line cutting it now.
    sides: Vec<i32>,
    /// Per vertex of the part still being cut: the piece's vertex it is, or [`NEW`].
    tags: Vec<u32>,
    next: Vec<u32>,
    /// The part still being cut, and the part of it inside the line that cuts it now.
    rest: Piece,
    left: Piece,
}

/// A tag of a vertex made by a split, whose sides are not in the table.
const NEW: u32 = u32::MAX;

/// Cuts `piece` by the edge lines `base..base + 3` of a counter-clockwise triangle: the parts
/// outside it go to `out` and the part inside is returned. A piece that misses the triangle goes
/// to `out` whole, not fragmented by the triangle's lines (moved there when owned, not copied).
pub(crate) fn cut_by_triangle(
    piece: Cow<'_, Piece>,
    lines: &[Line],
    base: u32,
    cs: &mut CutScratch,
    parts: &mut Vec<Piece>,
    out: &mut Vec<Piece>,
) -> Option<Piece> {
    // Boxes strictly apart (the piece's vertices padded by their errors): no overlap at all.
    let corner = |k: u32| lines[(base + k) as usize].p.map(|c| c as f64);
    let (t0, t1, t2) = (corner(0), corner(1), corner(2));
    let t_lo = [t0[0].min(t1[0]).min(t2[0]), t0[1].min(t1[1]).min(t2[1])];
    let t_hi = [t0[0].max(t1[0]).max(t2[0]), t0[1].max(t1[1]).max(t2[1])];
    // Whether vertex v lies wholly below (resp. above) the triangle's box on axis k.
    let beyond = |v: &Vertex, k: usize| {
        let c = if k == 0 { v.x } else { v.y };
        (c + v.eta < t_lo[k], c - v.eta > t_hi[k])
    };
    if (0..2).any(|k| {
        piece.verts.iter().all(|v| beyond(v, k).0) || piece.verts.iter().all(|v| beyond(v, k).1)
    }) {
        out.push(piece.into_owned());
        return None;
    }
    // Each vertex's side of each edge line, once.
    let n = piece.verts.len();
    let table = &mut cs.table;
    table.clear();
    for k in 0..3 {
        table.extend(piece.verts.iter().map(|v| v.side(lines, base + k)));
    }
    let side = |k: usize| &table[k * n..(k + 1) * n];
    if (0..3).any(|k| side(k).iter().all(|&s| s <= 0)) {
        out.push(piece.into_owned());
        return None;
    }
    // Every vertex on or inside every edge line: the convex piece lies in the triangle, and
    // splitting would return it unchanged.
    if (0..3).all(|k| side(k).iter().all(|&s| s >= 0)) {
        return Some(piece.into_owned());
    }
    // Split by the three lines in turn. The part still being cut (`cs.rest`) is made of the
    // piece's vertices, whose sides are in the table, and of crossings made on the way, whose
    // sides are found when needed. Each split writes its outside part straight into `parts`
    // and its inside part into `cs.left`, which then takes the place of the rest.
    parts.clear();
    cs.rest.clone_from(piece.as_ref());
    cs.tags.clear();
    cs.tags.extend(0..n as u32);
    for k in 0..3 {
        let l = base + k as u32;
        cs.sides.clear();
        for (v, &t) in cs.rest.verts.iter().zip(&cs.tags) {
            cs.sides.push(if t == NEW {
                v.side(lines, l)
            } else {
                cs.table[k * n + t as usize]
            });
        }
        cs.next.clear();
        let (tags, next) = (&cs.tags, &mut cs.next);
        parts.push(Piece::default());
        let right = parts.last_mut().expect("just pushed");
        let tag = |from: Option<usize>| next.push(from.map_or(NEW, |j| tags[j]));
        match cs
            .rest
            .split_into(lines, l, &cs.sides, tag, right, &mut cs.left)
        {
            Split::Both => std::mem::swap(&mut cs.rest, &mut cs.left),
            Split::Left => {
                parts.pop();
            }
            Split::Right | Split::Neither => {
                // It missed the triangle after all (near a corner).
                out.push(piece.into_owned());
                return None;
            }
        }
        std::mem::swap(&mut cs.tags, &mut cs.next);
    }
    out.append(parts);
    Some(std::mem::take(&mut cs.rest))
}

/// The grid box of the pieces, each vertex padded by its position error. The extremes are
/// taken in `f64` and rounded out once: ⌊·⌋ and ⌈·⌉ are monotone, so this is the union of the
/// vertices' own rounded boxes.
fn bbox_of(pieces: &[Piece]) -> Rect {
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    for v in pieces.iter().flat_map(|p| &p.verts) {
        lo = [lo[0].min(v.x - v.eta), lo[1].min(v.y - v.eta)];
        hi = [hi[0].max(v.x + v.eta), hi[1].max(v.y + v.eta)];
    }
    Rect {
        min: [floor_i64(lo[0]), floor_i64(lo[1])],
        max: [ceil_i64(hi[0]), ceil_i64(hi[1])],
    }
}

/// ⌊x⌋ and ⌈x⌉ as integers, for |x| < 2^63, without a call to libm's `floor`/`ceil` (which
/// the baseline x86-64 target does not inline): truncation is exact there, and an `f64` above
/// 2^52 is an integer, so `t as f64` is exact whenever it matters.
#[inline]
fn floor_i64(x: f64) -> i64 {
    let t = x as i64;
    t - ((t as f64) > x) as i64
}

#[inline]
fn ceil_i64(x: f64) -> i64 {
    let t = x as i64;
    t + ((t as f64) < x) as i64
}

/// Neumaier's compensated sum (the main crate's patch sums use it too).
#[derive(Debug, Clone, Copy, Default)]
pub struct Neumaier {
    s: f64,
    c: f64,
}

impl Neumaier {
    pub fn add(&mut self, x: f64) {
        let t = self.s + x;
        self.c += if self.s.abs() >= x.abs() {
            (self.s - t) + x
        } else {
            (x - t) + self.s
        };
        self.s = t;
    }
    pub fn sum(&self) -> f64 {
        self.s + self.c
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn floor_and_ceil_as_libm() {
        let big = (1u64 << 53) as f64;
        for x in [
            0.0,
            -0.0,
            0.5,
            -0.5,
            1.0,
            -1.0,
            2.75,
            -2.75,
            1e-300,
            -1e-300,
            4503599627370495.5,
            -4503599627370495.5,
            big,
            -big,
            3.0 * big,
            -3.0 * big,
            9.2e18,
            -9.2e18,
        ] {
            assert_eq!(floor_i64(x), x.floor() as i64, "{x}");
            assert_eq!(ceil_i64(x), x.ceil() as i64, "{x}");
        }
    }
}
