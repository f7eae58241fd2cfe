//! Masking and shadowing together: per facet, the area that is both visible from ωo and lit from
//! ωi, with the same exact predicates as visibility and a certified bound.
//!
//! ## Method
//! Both directions are run as for G1 ([`crate::visible_areas`]), keeping each facet's exact
//! pieces on its own grid. For facet f, the lit pieces (light grid) are carried into the view
//! grid by the affine map M that sends f's snapped light triangle onto its snapped view
//! triangle (the barycentric correspondence on f's plane), rounded to grid points, and
//! fan-triangulated. Each fan triangle t, with the exact sign s(t) of its orientation (zero:
//! skipped), cuts the visible pieces with the exact line predicates; the visible-and-lit area is
//! Σ_t s(t)·area(visible ∩ t). For a simple polygon the signed fan indicators add up to its
//! indicator (winding numbers), so this is the area of visible ∩ lit piece even when rounding
//! has made the mapped piece slightly non-convex — no clipping by f64 half-planes, whose
//! direction a degenerate short edge would decide at random.
//!
//! ## The bound (per facet, view-grid units²)
//! With V, L the true visible and lit regions of f, V', L' the regions found:
//! |area(V ∩ L) − area(V' ∩ M(L'))| ≤ area(V Δ V') + area(L Δ M(L')), and
//! - area(V Δ V') ≤ b_o(f), the view run's per-facet bound;
//! - M_true(L) vs M_true(L'): b_i(f) light-grid units², times det M = A_o(f)/A_i(f);
//! - M_true vs the map used: for a point x of the light triangle, M_true and M differ by at most
//!   δ_o + ‖M‖·δ_i (each snapped triangle vertex moved by at most δ; λ ≥ 0 inside), plus
//!   ‖M‖·η (the lit vertex's own position error), plus the rounding of M(x) and the snap to the
//!   grid; with ε_c the largest of these for piece c, the mapped piece moves within ε_c of its
//!   boundary, which sweeps at most 2·ε_c·perimeter + 4·ε_c²·edges;
//! - the f64 evaluation of the pieces' areas.
//!
//! ‖M‖ is taken from the snapped triangles, which differ from the true ones by at most 1/32 of
//! their size unless the facet is "thin" (doubled area ≤ 32·δ·perimeter, as in the visibility
//! run); the factor 1.1 covers that. A facet thin in the light's grid is nearly edge-on to the
//! light: its whole view area goes into the bound.

use std::borrow::Cow;

use rayon::prelude::*;

use crate::boundary::Boundary;
use crate::predicates::{orient, Line, P};
use crate::visibility::{compute, cut_by_triangle, CutScratch, GridRun, Keep, Neumaier};
use crate::{OracleError, Visibility};

/// What was measured for one view and one light.
#[derive(Debug, Clone, PartialEq)]
pub struct VisibleLit {
    /// The view's visibility (its G1 and denominators).
    pub view: Visibility,
    /// The light's visibility.
    pub light: Visibility,
    /// Per facet: the area visible from the view and lit by the light, projected toward the
    /// view (length units²; 0 for facets not counted).
    pub visible_lit: Vec<f64>,
    /// Σ visible_lit over counted facets.
    pub visible_lit_area: f64,
    /// Certified bound on |visible_lit_area − the exact value for the f64 input|.
    pub error_bound: f64,
}

impl VisibleLit {
    /// G2 with G1's normalization: visible-and-lit over the view's projected area.
    pub fn g2(&self) -> Option<f64> {
        let a = self.view.projected_area;
        (a > 0.0).then(|| self.visible_lit_area / a)
    }

    /// Certified bound on |g2 − its exact value|, as [`Visibility::g1_bound`].
    pub fn g2_bound(&self) -> Option<f64> {
        let (a, ea) = (self.view.projected_area, self.view.projected_error_bound);
        (a > ea).then(|| {
            let g = self.visible_lit_area / a;
            ((self.error_bound + g * ea) / (a - ea)) * (1.0 + 4.0 * f64::EPSILON)
        })
    }
}

/// The area of every counted facet that is visible from `view` and lit from `light` (both
/// pointing away from the surface), with the boundary mode of both runs.
pub fn visible_and_lit(
    positions: &[[f64; 3]],
    triangles: &[[u32; 3]],
    view: [f64; 3],
    light: [f64; 3],
    boundary: &Boundary,
) -> Result<VisibleLit, OracleError> {
    let o = compute(positions, triangles, view, boundary, Keep::Grid)?;
    let i = compute(positions, triangles, light, boundary, Keep::Grid)?;
    let (go, gi) = (o.grid.expect("kept"), i.grid.expect("kept"));
    let per: Vec<(f64, f64, f64)> = (0..triangles.len())
        .into_par_iter()
        .map(|f| facet(&go, &gi, f, o.vis.counted[f] && i.vis.counted[f]))
        .collect();
    // A facet wrongly culled from the light may shadow up to its band of another facet, in
    // light units; carried to the view by the largest area ratio of a non-thin facet.
    let ratio = per.iter().map(|p| p.2).fold(0.0, f64::max);
    let mut sum = Neumaier::default();
    let mut bound = go.culled_band + gi.culled_band * ratio;
    let mut visible_lit = vec![0.0; triangles.len()];
    for (f, &(a, b, _)) in per.iter().enumerate() {
        if !o.vis.counted[f] {
            continue;
        }
        visible_lit[f] = a * go.unit2;
        sum.add(a);
        bound += b;
    }
    let total = sum.sum();
    let n = triangles.len() as f64;
    bound += (8.0 * f64::EPSILON + n * n * f64::EPSILON * f64::EPSILON) * total.abs();
    Ok(VisibleLit {
        visible_lit,
        visible_lit_area: total * go.unit2,
        error_bound: bound * go.unit2 * (1.0 + 4.0 * f64::EPSILON),
        view: o.vis,
        light: i.vis,
    })
}

/// Facet f: (visible-and-lit area, its bound, the view/light area ratio), view-grid units.
fn facet(go: &GridRun, gi: &GridRun, f: usize, both_counted: bool) -> (f64, f64, f64) {
    if !go.front[f] {
        return (0.0, 0.0, 0.0);
    }
    let (po, pi) = (go.tri[f], gi.tri[f]);
    let area2_o = orient(po[0], po[1], po[2]) as f64;
    let area2_i = orient(pi[0], pi[1], pi[2]) as f64;
    let per_i = perimeter(&pi);
    let visible: f64 = go.pieces[f].1.iter().map(|p| p.area().0).sum();
    if !(gi.front[f] && both_counted) {
        // Back-facing to the light: nothing is lit, up to the view's bound on what is visible;
        // when the light's culling is within the snapping band it may be wrong, and then all
        // that is visible may be lit.
        let band = 2.0 * gi.delta * per_i + 4.0 * gi.delta * gi.delta;
        let unsure = area2_i.abs() < 2.0 * band;
        return (0.0, go.bound[f] + if unsure { visible } else { 0.0 }, 0.0);
    }
    let ratio = area2_o / area2_i;
    if area2_i <= 32.0 * gi.delta * per_i {
        // Nearly edge-on to the light: the map is unreliable; the whole facet is in the bound.
        return (visible, 0.5 * area2_o + go.bound[f], 0.0);
    }
    let (lines_o, vis) = &go.pieces[f];
    let lit = &gi.pieces[f].1;
    let m = Affine::between(&pi, &po);
    let (norm, i0) = (m.norm, m.i0);
    let map = |x: f64, y: f64| m.at(x, y);
    let mut lines: Vec<Line> = lines_o.clone();
    let base = lines.len() as u32;
    let (mut cut, mut parts, mut out) = (CutScratch::default(), Vec::new(), Vec::new());
    let (mut acc, mut bound) = (0.0, go.bound[f] + gi.bound[f] * ratio.abs());
    for c in lit {
        let mapped: Vec<[f64; 2]> = c.verts.iter().map(|v| map(v.x, v.y)).collect();
        let pts: Vec<P> = mapped
            .iter()
            .map(|m| [m[0].round() as i64, m[1].round() as i64])
            .collect();
        // ε_c: snapping of both triangles, the lit vertices' own error, the f64 map, the
        // rounding to the grid (see the module docs).
        let eta = c.verts.iter().map(|v| v.eta).fold(0.0, f64::max);
        let mag = mapped
            .iter()
            .map(|m| m[0].abs().max(m[1].abs()))
            .fold(0.0, f64::max)
            + norm
                * c.verts
                    .iter()
                    .map(|v| (v.x - i0[0]).abs() + (v.y - i0[1]).abs())
                    .fold(0.0, f64::max);
        let eps = go.delta + norm * (gi.delta + eta) + 16.0 * f64::EPSILON * mag + 0.7072;
        let n = pts.len();
        let per: f64 = (0..n)
            .map(|k| {
                let (a, b) = (pts[k], pts[(k + 1) % n]);
                ((b[0] - a[0]).abs() + (b[1] - a[1]).abs()) as f64
            })
            .sum();
        bound += 2.0 * eps * per + 4.0 * eps * eps * n as f64;
        for k in 1..n.saturating_sub(1) {
            let mut t = [pts[0], pts[k], pts[k + 1]];
            let s = orient(t[0], t[1], t[2]);
            if s == 0 {
                continue;
            }
            if s < 0 {
                t.swap(1, 2);
            }
            lines.truncate(base as usize);
            for j in 0..3 {
                lines.push(Line::through(t[j], t[(j + 1) % 3]));
            }
            for a in vis {
                out.clear();
                if let Some(inside) = cut_by_triangle(
                    Cow::Borrowed(a),
                    &lines,
                    base,
                    &mut cut,
                    &mut parts,
                    &mut out,
                ) {
                    let (ar, er) = inside.area();
                    acc += if s > 0 { ar } else { -ar };
                    bound += er + f64::EPSILON * ar.abs();
                }
            }
        }
    }
    (acc, bound, ratio.abs())
}

/// The affine map M(x) = po0 + L (x − pi0), L = [e1o e2o]·[e1i e2i]^{-1}, that carries a
/// facet's snapped triangle on the light's grid (`pi`) onto the view's (`po`), with 1.1 × the
/// Frobenius norm of L (a bound on how it stretches a length, with room for its rounding).
struct Affine {
    l: [[f64; 2]; 2],
    norm: f64,
    o0: [f64; 2],
    i0: [f64; 2],
}

impl Affine {
    fn between(pi: &[P; 3], po: &[P; 3]) -> Affine {
        let e = |p: &[P; 3], k: usize| [(p[k][0] - p[0][0]) as f64, (p[k][1] - p[0][1]) as f64];
        let (e1i, e2i, e1o, e2o) = (e(pi, 1), e(pi, 2), e(po, 1), e(po, 2));
        let det = e1i[0] * e2i[1] - e1i[1] * e2i[0];
        let inv = [[e2i[1] / det, -e2i[0] / det], [-e1i[1] / det, e1i[0] / det]];
        let l = [
            [
                e1o[0] * inv[0][0] + e2o[0] * inv[1][0],
                e1o[0] * inv[0][1] + e2o[0] * inv[1][1],
            ],
            [
                e1o[1] * inv[0][0] + e2o[1] * inv[1][0],
                e1o[1] * inv[0][1] + e2o[1] * inv[1][1],
            ],
        ];
        let norm = (l[0][0].powi(2) + l[0][1].powi(2) + l[1][0].powi(2) + l[1][1].powi(2)).sqrt();
        Affine {
            l,
            norm: 1.1 * norm,
            o0: [po[0][0] as f64, po[0][1] as f64],
            i0: [pi[0][0] as f64, pi[0][1] as f64],
        }
    }

    fn at(&self, x: f64, y: f64) -> [f64; 2] {
        let d = [x - self.i0[0], y - self.i0[1]];
        [
            self.o0[0] + self.l[0][0] * d[0] + self.l[0][1] * d[1],
            self.o0[1] + self.l[1][0] * d[0] + self.l[1][1] * d[1],
        ]
    }
}

fn perimeter(p: &[P; 3]) -> f64 {
    (0..3)
        .map(|k| {
            let (a, b) = (p[k], p[(k + 1) % 3]);
            ((b[0] - a[0]).abs() + (b[1] - a[1]).abs()) as f64
        })
        .sum()
}
