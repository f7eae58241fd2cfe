//! Per-facet exact visible projected area: each front-facing facet minus the projections of the
//! front-facing facets in front of it, computed as exact convex pieces.

use rayon::prelude::*;

use crate::boundary::{centroid_xy, Boundary};
use crate::frame::{Dd, Frame};
use crate::index::{Index, Rect};
use crate::piece::Piece;
use crate::predicates::{orient, Line, P};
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

/// A front-facing facet on the grid: vertices, bounding box and depth plane.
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
    /// Twice the projected area, grid units².
    area2: f64,
}

impl Front {
    #[inline]
    fn depth(&self, x: f64, y: f64, off: [i64; 2], dw: f64) -> f64 {
        let x0 = (self.p[0][0] + off[0]) as f64;
        let y0 = (self.p[0][1] + off[1]) as f64;
        self.w0 + dw + self.a * (x - x0) + self.b * (y - y0)
    }
}

/// One periodic copy: grid offset and depth offset.
#[derive(Clone, Copy)]
struct Shift {
    off: [i64; 2],
    dw: f64,
}

/// An estimate (from above, for ordinary meshes) of the peak memory [`visible_areas`] needs for
/// a mesh of this size: per vertex its projections, per facet its grid triangle, depth plane,
/// index entries and results, and per worker thread its scratch.
pub fn estimated_bytes(vertices: usize, facets: usize, copies: usize) -> u64 {
    let threads = rayon::current_num_threads() as u64;
    let (v, f) = (vertices as u64, facets as u64);
    v * 96 + f * (160 + 16 * copies.max(1) as u64) + threads * f * 4 + (16 << 20)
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
    let keep_regions = keep == Keep::Regions;
    boundary.validate()?;
    if triangles.is_empty() {
        return Err(OracleError::Empty);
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
    let centre = bounds_centre(positions);
    let ctx_input = (positions, triangles);
    let mut frame = Frame::new(omega, centre)?;

    // Screen box of the surface (f64 is ample for choosing copies and the scale).
    let proj: Vec<[Dd; 2]> = positions
        .iter()
        .map(|&p| frame.project_dd(p, [0.0; 3]))
        .collect();
    let depth: Vec<f64> = positions.iter().map(|&p| frame.depth(p)).collect();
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

    // Periodic copies whose screen box can meet the surface's.
    let mut copies: Vec<([f64; 3], f64)> = vec![([0.0; 3], 0.0)];
    let mut max_off = 0f64;
    if let Boundary::Periodic { lx, ly } = *boundary {
        let (wu, wv) = (bb[0][1] - bb[0][0], bb[1][1] - bb[1][0]);
        // An offset (i lx, j ly) appears on screen as |r|·(along-u part) and |r||ω|·cos θ·(...)
        // along v: bound |i lx|, |j ly| by the screen box undone by those factors.
        let rn = frame.r[0].hypot(frame.r[1]);
        let cos = frame.w[2];
        let reach = ((wu / rn).powi(2) + (wv / (rn * cos)).powi(2)).sqrt();
        let (ki, kj) = (
            (reach / lx).ceil() as i64 + 1,
            (reach / ly).ceil() as i64 + 1,
        );
        let origin = frame.project_dd(frame.centre, [0.0; 3]);
        for j in -kj..=kj {
            for i in -ki..=ki {
                if i == 0 && j == 0 {
                    continue;
                }
                let d = [i as f64 * lx, j as f64 * ly, 0.0];
                let o = frame.project_dd(frame.centre, d);
                let o = [o[0].hi - origin[0].hi, o[1].hi - origin[1].hi];
                if o[0].abs() <= wu && o[1].abs() <= wv {
                    max_off = max_off.max(o[0].abs().max(o[1].abs()));
                    copies.push((d, d[0] * frame.w[0] + d[1] * frame.w[1]));
                }
            }
        }
    }
    frame.fit_scale(max_abs + max_off);
    let s = frame.scale;
    let shifts: Vec<Shift> = copies
        .iter()
        .map(|(d, dw)| Shift {
            off: frame.snap(frame.project_dd(frame.centre, *d)),
            dw: *dw,
        })
        .collect();
    let snapped: Vec<P> = proj.iter().map(|uv| frame.snap(*uv)).collect();
    // Per-vertex displacement bound, grid units: rounding to the grid (√2/2), and for periodic
    // copies the rounding of the offset too; plus slack for the 2^-100-relative projection error.
    let delta = if shifts.len() > 1 { 1.4143 } else { 0.7072 };

    // Front-facing facets on the grid. Culling is decided on the snapped triangle; a facet whose
    // snapped orientation is ≤ 0 may still face the viewer before snapping when its doubled
    // area |det| is within the snapping band, 2·(2·delta·perimeter + 4·delta²): then its true
    // projected area, at most that band, may be missing from the total, and it may occlude as
    // much of others. Both go into the bounds (`culled_band`, counted in `culled_counted`).
    let mut front: Vec<Option<Front>> = vec![None; triangles.len()];
    let (mut culled_band, mut culled_counted) = (0.0, 0.0);
    let band = |p: &[P; 3]| {
        let per: f64 = (0..3)
            .map(|k| {
                let q = crate::predicates::sub(p[(k + 1) % 3], p[k]);
                (q[0].abs() + q[1].abs()) as f64
            })
            .sum();
        2.0 * delta * per + 4.0 * delta * delta
    };
    for (i, t) in triangles.iter().enumerate() {
        let p = [
            snapped[t[0] as usize],
            snapped[t[1] as usize],
            snapped[t[2] as usize],
        ];
        let det = orient(p[0], p[1], p[2]);
        if det <= 0 {
            let b = band(&p);
            if (det.unsigned_abs() as f64) < 2.0 * b {
                culled_band += b;
                if boundary.counts(centroid_xy(t.map(|k| positions[k as usize]))) {
                    culled_counted += b;
                }
            }
            continue;
        }
        let w = [
            depth[t[0] as usize],
            depth[t[1] as usize],
            depth[t[2] as usize],
        ];
        let (x1, y1) = ((p[1][0] - p[0][0]) as f64, (p[1][1] - p[0][1]) as f64);
        let (x2, y2) = ((p[2][0] - p[0][0]) as f64, (p[2][1] - p[0][1]) as f64);
        let detf = det as f64;
        let (dw1, dw2) = (w[1] - w[0], w[2] - w[0]);
        let per = (0..3)
            .map(|k| {
                let q = crate::predicates::sub(p[(k + 1) % 3], p[k]);
                (q[0].abs() + q[1].abs()) as f64
            })
            .sum();
        front[i] = Some(Front {
            p,
            bbox: Rect::of(&p),
            w0: w[0],
            a: (dw1 * y2 - dw2 * y1) / detf,
            b: (dw2 * x1 - dw1 * x2) / detf,
            w_min: w[0].min(w[1]).min(w[2]),
            w_max: w[0].max(w[1]).max(w[2]),
            perimeter: per,
            area2: detf,
        });
    }
    let ids: Vec<u32> = (0..triangles.len() as u32)
        .filter(|&i| front[i as usize].is_some())
        .collect();
    let counted: Vec<bool> = (0..triangles.len())
        .map(|i| {
            front[i].is_some() && {
                let t = triangles[i];
                boundary.counts(centroid_xy([
                    positions[t[0] as usize],
                    positions[t[1] as usize],
                    positions[t[2] as usize],
                ]))
            }
        })
        .collect();
    let unit2 = 1.0 / (s * s * frame.area_factor);
    let mut projected = vec![0.0; triangles.len()];
    let mut visible = vec![0.0; triangles.len()];
    if ids.is_empty() {
        let n = triangles.len();
        let regions = keep_regions.then(|| vec![Vec::new(); n]);
        let grid = (keep == Keep::Grid).then(|| GridRun {
            pieces: vec![(Vec::new(), Vec::new()); n],
            tri: triangles
                .iter()
                .map(|t| t.map(|k| snapped[k as usize]))
                .collect(),
            front: vec![false; n],
            bound: vec![0.0; n],
            delta,
            unit2,
            culled_band,
        });
        return Ok(Output {
            vis: Visibility {
                projected,
                visible,
                counted,
                visible_boundary: vec![0.0; n],
                visible_edges: vec![0; n],
                projected_area: 0.0,
                visible_area: 0.0,
                error_bound: culled_band * unit2,
                projected_error_bound: culled_counted * unit2,
                facet_bound: vec![0.0; n],
            },
            regions,
            grid,
        });
    }
    let boxes: Vec<Rect> = ids
        .iter()
        .map(|&i| front[i as usize].unwrap().bbox)
        .collect();
    let index = Index::build(&ids, &boxes);
    let ctx = Ctx {
        front: &front,
        index: &index,
        shifts: &shifts,
        // The f64 evaluation of depths and depth planes (centre-relative, periodic offsets
        // included) errs by far less than 32ε of their magnitude.
        tau: 32.0
            * f64::EPSILON
            * (wlo.abs().max(whi.abs())
                + (whi - wlo)
                + shifts.iter().map(|sh| sh.dw.abs()).fold(0.0, f64::max))
            + f64::MIN_POSITIVE,
        delta,
        keep_regions,
        keep_grid: keep == Keep::Grid,
        input: ctx_input,
    };

    let work: Vec<u32> = ids
        .iter()
        .copied()
        .filter(|&i| counted[i as usize])
        .collect();
    let results: Vec<Result<(u32, f64, Facet), OracleError>> = work
        .par_iter()
        .map_init(
            || Scratch::new(triangles.len()),
            |sc, &f| {
                ctx.facet(f, sc).map(|res| {
                    let fr = ctx.front[f as usize].unwrap();
                    let pa = orient(fr.p[0], fr.p[1], fr.p[2]) as f64 * 0.5;
                    (f, pa, res)
                })
            },
        )
        .collect();
    let (mut pa_sum, mut va_sum, mut bound_sum) = (Neumaier::default(), Neumaier::default(), 0.0);
    let mut pa_bound = culled_counted;
    let mut facet_bound = vec![0.0; triangles.len()];
    let mut visible_boundary = vec![0.0; triangles.len()];
    let mut visible_edges = vec![0; triangles.len()];
    let mut regions: Option<Regions> = keep_regions.then(|| vec![Vec::new(); triangles.len()]);
    let mut grid = (keep == Keep::Grid).then(|| GridRun {
        pieces: vec![(Vec::new(), Vec::new()); triangles.len()],
        tri: triangles
            .iter()
            .map(|t| t.map(|k| snapped[k as usize]))
            .collect(),
        front: front.iter().map(Option::is_some).collect(),
        bound: vec![0.0; triangles.len()],
        delta,
        unit2,
        culled_band,
    });
    // Grid lengths to length units: the screen axes are scaled by |r| and |t| ≥ |r|·|ω|.
    let rn = frame.r[0].hypot(frame.r[1]);
    let wn = (omega[0] * omega[0] + omega[1] * omega[1] + omega[2] * omega[2]).sqrt();
    let unit1 = 1.0 / (s * rn * wn.min(1.0)) * (1.0 + 1e-12);
    for r in results {
        let (
            f,
            pa,
            Facet {
                area: va,
                bound: b,
                boundary_l1,
                edges,
                regions: reg,
                grid: pieces,
            },
        ) = r?;
        if let Some(all) = regions.as_mut() {
            all[f as usize] = reg;
        }
        if let Some(g) = grid.as_mut() {
            g.pieces[f as usize] = pieces;
            g.bound[f as usize] = b;
        }
        projected[f as usize] = pa * unit2;
        visible[f as usize] = va * unit2;
        visible_boundary[f as usize] = boundary_l1 * unit1;
        visible_edges[f as usize] = edges;
        facet_bound[f as usize] = b * unit2 * (1.0 + 4.0 * f64::EPSILON);
        pa_sum.add(pa);
        va_sum.add(va);
        bound_sum += b;
        // The projected triangle moves within the band of its own boundary.
        pa_bound += band(&ctx.front[f as usize].unwrap().p);
    }
    // A facet wrongly culled may hide up to its own area of the others.
    bound_sum += culled_band;
    let (pa_sum, va_sum) = (pa_sum.sum(), va_sum.sum());
    // Compensated summation of n non-negative terms: error ≤ (2ε + n²ε²)·Σ; the area factor's
    // rounding adds 4ε relative.
    let n = work.len() as f64;
    bound_sum += (8.0 * f64::EPSILON + n * n * f64::EPSILON * f64::EPSILON) * va_sum;
    // pa terms are exact halves of integers below 2^107; their sum is compensated likewise.
    pa_bound += (8.0 * f64::EPSILON + n * n * f64::EPSILON * f64::EPSILON) * pa_sum;
    Ok(Output {
        vis: Visibility {
            projected,
            visible,
            counted,
            visible_boundary,
            visible_edges,
            projected_area: pa_sum * unit2,
            visible_area: va_sum * unit2,
            error_bound: bound_sum * unit2 * (1.0 + 4.0 * f64::EPSILON),
            projected_error_bound: pa_bound * unit2 * (1.0 + 4.0 * f64::EPSILON),
            facet_bound,
        },
        regions,
        grid,
    })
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
    front: &'a [Option<Front>],
    index: &'a Index,
    shifts: &'a [Shift],
    /// Depth tolerance of the f64 evaluation alone (length units); a pair's depth comparison
    /// adds what snapping does to their planes (see `facet`).
    tau: f64,
    delta: f64,
    keep_regions: bool,
    keep_grid: bool,
    /// The input, to tell true duplicates (identical positions) from near-coplanar facets.
    input: (&'a [[f64; 3]], &'a [[u32; 3]]),
}

struct Scratch {
    stamp: Vec<u32>,
    tick: u32,
    cands: Vec<(f64, u32, u32)>,
    lines: Vec<Line>,
    pieces: Vec<Piece>,
    out: Vec<Piece>,
    inside: Vec<Piece>,
    parts: Vec<Piece>,
    sides: Vec<i32>,
}

impl Scratch {
    fn new(n: usize) -> Scratch {
        Scratch {
            stamp: vec![0; n],
            tick: 0,
            cands: vec![],
            lines: vec![],
            pieces: vec![],
            out: vec![],
            inside: vec![],
            parts: vec![],
            sides: vec![],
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

    /// Visible area of facet `f`, its error bound and its visible boundary, grid units.
    fn facet(&self, f: u32, sc: &mut Scratch) -> Result<Facet, OracleError> {
        let ff = self.front[f as usize].unwrap();
        // Candidates: front-facing facets (and copies) whose boxes meet f's, nearest first.
        sc.cands.clear();
        for (si, sh) in self.shifts.iter().enumerate() {
            sc.tick = sc.tick.wrapping_add(1);
            if sc.tick == 0 {
                sc.stamp.iter_mut().for_each(|s| *s = 0);
                sc.tick = 1;
            }
            let q = ff.bbox.shifted([-sh.off[0], -sh.off[1]]).grown(MARGIN);
            let (stamp, tick, cands) = (&mut sc.stamp, sc.tick, &mut sc.cands);
            self.index.query(&q, |g| {
                if (g == f && si == 0) || stamp[g as usize] == tick {
                    return;
                }
                stamp[g as usize] = tick;
                let gf = self.front[g as usize].unwrap();
                if !gf.bbox.meets(&q, 0) {
                    return;
                }
                // Entirely behind f by more than the depth tolerance: cannot occlude.
                if gf.w_max + sh.dw < ff.w_min - self.tau {
                    return;
                }
                cands.push((-(gf.w_max + sh.dw), g, si as u32));
            });
        }
        sc.cands
            .sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)).then(a.2.cmp(&b.2)));

        sc.lines.clear();
        for k in 0..3 {
            sc.lines.push(Line::through(ff.p[k], ff.p[(k + 1) % 3]));
        }
        sc.pieces.clear();
        sc.pieces.push(Piece::triangle(ff.p, [0, 1, 2]));
        let mut perimeters = ff.perimeter;
        let mut touched = 1.0;
        let mut vis_box = ff.bbox;
        let mut ambiguous = 0.0;
        for ci in 0..sc.cands.len() {
            if sc.pieces.is_empty() {
                break;
            }
            let (_, g, si) = sc.cands[ci];
            let sh = self.shifts[si as usize];
            let gf = self.front[g as usize].unwrap();
            let gp = gf.p.map(|q| [q[0] + sh.off[0], q[1] + sh.off[1]]);
            let gbox = gf.bbox.shifted(sh.off);
            if !gbox.meets(&vis_box, MARGIN) {
                continue;
            }
            let base = sc.lines.len() as u32;
            for k in 0..3 {
                sc.lines.push(Line::through(gp[k], gp[(k + 1) % 3]));
            }
            let thin = |x: &Front| x.area2 <= 32.0 * self.delta * x.perimeter;
            // Wholly nearer than f (depth ranges apart by more than the tolerance): whatever
            // they overlap, g is in front, so the pieces are split in place and what lies
            // inside g is dropped, without copies or a depth test.
            if gf.w_min + sh.dw > ff.w_max + self.tau && !thin(&ff) && !thin(&gf) {
                sc.out.clear();
                for piece in &sc.pieces {
                    cut_by_triangle(
                        piece,
                        &sc.lines,
                        base,
                        &mut sc.sides,
                        &mut sc.parts,
                        &mut sc.out,
                    );
                }
                std::mem::swap(&mut sc.pieces, &mut sc.out);
                perimeters += gf.perimeter;
                touched += 1.0;
                if let Some(p0) = sc.pieces.first() {
                    vis_box = sc
                        .pieces
                        .iter()
                        .fold(bbox_of(p0), |b, p| b.union(&bbox_of(p)));
                }
                continue;
            }
            sc.out.clear();
            sc.inside.clear();
            for piece in &sc.pieces {
                if let Some(r) = cut_by_triangle(
                    piece,
                    &sc.lines,
                    base,
                    &mut sc.sides,
                    &mut sc.parts,
                    &mut sc.out,
                ) {
                    sc.inside.push(r);
                }
            }
            if sc.inside.is_empty() {
                // No overlap on the grid; within the snapping tolerance it might overlap.
                perimeters += gf.perimeter;
                touched += 1.0;
                sc.lines.truncate(base as usize);
                continue;
            }
            // Depth order on the overlap: the difference of two planes is affine, so it has one
            // sign on the (convex) overlap unless the facets pass through each other.
            let (mut dmax, mut dmin, mut eta) = (f64::NEG_INFINITY, f64::INFINITY, 0f64);
            for piece in &sc.inside {
                for v in &piece.verts {
                    let d = gf.depth(v.x, v.y, sh.off, sh.dw) - ff.depth(v.x, v.y, [0, 0], 0.0);
                    dmax = dmax.max(d);
                    dmin = dmin.min(d);
                    eta = eta.max(v.eta);
                }
            }
            // Snapping moves a facet's corners by ≤ delta on the screen, and with them its depth
            // plane by ≤ |∇w|·delta (∇w = (a, b), within 1/32 of the true gradient unless the
            // facet is thin); the vertex's own error adds |∇w|·eta. Beyond that tolerance a sign
            // is the true one.
            let tau = self.tau
                + 1.1 * (ff.a.abs() + ff.b.abs() + gf.a.abs() + gf.b.abs()) * (self.delta + eta);
            // A facet thinner than the snapping noise (nearly edge-on) has no reliable depth
            // plane: decide by the dominant sign, and count the whole contested overlap in
            // the bound, since either answer is within it of the truth.
            let contested = thin(&ff) || thin(&gf);
            if contested {
                ambiguous += sc
                    .inside
                    .iter()
                    .map(|p| p.area().0 + p.area().1)
                    .sum::<f64>();
            }
            let in_front = if dmax > tau && dmin < -tau {
                if !contested {
                    return Err(OracleError::Interpenetrating {
                        a: f.min(g) as usize,
                        b: f.max(g) as usize,
                    });
                }
                dmax + dmin > 0.0
            } else if dmax > tau {
                true
            } else if dmin < -tau {
                false
            } else {
                // Coplanar overlap (duplicate facets): the surface itself before its periodic
                // copies, then the lower index, in front: the order in which a `Less` depth test
                // draws them (copy by copy, facets in index order). That is the definition for
                // true duplicates (the same three positions, a copy shifted by a whole period
                // included); for facets that are merely within τ of coplanar the order is a guess,
                // and the overlap goes into the bound.
                if !self.same_positions(f, g, si) {
                    ambiguous += sc
                        .inside
                        .iter()
                        .map(|p| p.area().0 + p.area().1)
                        .sum::<f64>();
                }
                (si, g) < (0, f)
            };
            if in_front {
                perimeters += gf.perimeter;
                touched += 1.0;
                std::mem::swap(&mut sc.pieces, &mut sc.out);
                vis_box = match sc.pieces.first() {
                    Some(p0) => sc
                        .pieces
                        .iter()
                        .fold(bbox_of(p0), |b, p| b.union(&bbox_of(p))),
                    None => vis_box,
                };
            } else {
                sc.lines.truncate(base as usize);
            }
        }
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
        let geom = 2.0 * self.delta * perimeters + 4.0 * self.delta * self.delta * touched;
        let regions = if self.keep_regions {
            let (a, b, c) = (ff.p[0], ff.p[1], ff.p[2]);
            let (e1, e2) = (
                [(b[0] - a[0]) as f64, (b[1] - a[1]) as f64],
                [(c[0] - a[0]) as f64, (c[1] - a[1]) as f64],
            );
            let det = e1[0] * e2[1] - e1[1] * e2[0];
            sc.pieces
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
        } else {
            Vec::new()
        };
        let grid = if self.keep_grid {
            (sc.lines.clone(), sc.pieces.clone())
        } else {
            (Vec::new(), Vec::new())
        };
        Ok(Facet {
            area,
            bound: geom + err + ambiguous,
            boundary_l1,
            edges,
            regions,
            grid,
        })
    }
}

/// Cuts `piece` by the edge lines `base..base + 3` of a counter-clockwise triangle: the parts
/// outside it go to `out` and the part inside is returned. A piece that misses the triangle goes
/// to `out` whole, not fragmented by the triangle's lines.
pub(crate) fn cut_by_triangle(
    piece: &Piece,
    lines: &[Line],
    base: u32,
    sides: &mut Vec<i32>,
    parts: &mut Vec<Piece>,
    out: &mut Vec<Piece>,
) -> Option<Piece> {
    if (0..3).any(|k| piece.verts.iter().all(|v| v.side(lines, base + k) <= 0)) {
        out.push(piece.clone());
        return None;
    }
    parts.clear();
    let mut rest = Some(piece.clone());
    for k in 0..3 {
        let Some(r) = rest.take() else { break };
        let (right, left) = r.split_owned(lines, base + k, sides);
        if let Some(o) = right {
            parts.push(o);
        }
        rest = left;
    }
    match rest {
        Some(inside) => {
            out.append(parts);
            Some(inside)
        }
        None => {
            // It missed the triangle after all (near a corner).
            out.push(piece.clone());
            None
        }
    }
}

fn bbox_of(p: &Piece) -> Rect {
    let mut r = Rect {
        min: [i64::MAX; 2],
        max: [i64::MIN; 2],
    };
    for v in &p.verts {
        let (x0, x1) = ((v.x - v.eta).floor() as i64, (v.x + v.eta).ceil() as i64);
        let (y0, y1) = ((v.y - v.eta).floor() as i64, (v.y + v.eta).ceil() as i64);
        r.min = [r.min[0].min(x0), r.min[1].min(y0)];
        r.max = [r.max[0].max(x1), r.max[1].max(y1)];
    }
    r
}

/// Neumaier's compensated sum.
#[derive(Default)]
pub(crate) struct Neumaier {
    s: f64,
    c: f64,
}

impl Neumaier {
    pub(crate) fn add(&mut self, x: f64) {
        let t = self.s + x;
        self.c += if self.s.abs() >= x.abs() {
            (self.s - t) + x
        } else {
            (x - t) + self.s
        };
        self.s = t;
    }
    pub(crate) fn sum(&self) -> f64 {
        self.s + self.c
    }
}
