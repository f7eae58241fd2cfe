//! The CPU side of a raster view: the orthographic frame along ω, the pixel grid fitted tightly
//! to what is measured, the periodic copies that can matter, the tiles, and which facets each
//! tile draws. Everything here is f64; the GPU receives one affine map per tile.

use facetvis_oracle::Boundary;

use crate::error::{Error, Param, Result};
use crate::vector::dot;
use rayon::prelude::*;

/// Largest effective resolution accepted: (2^17)² pixels, far past the 65536² that tiling must reach.
pub const MAX_RESOLUTION: u32 = 1 << 17;

/// A pixel grid over the measured screen rectangle: `width × height ≈ R²` pixels of sides
/// `pixel` = (along u, along v), lower-left corner (u0, v0). Pixel row 0 is the top (largest
/// v). Pixels are square unless the facets are long and thin ([`PixelFit::Facets`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PixelGrid {
    pub u0: f64,
    pub v0: f64,
    pub pixel: [f64; 2],
    pub width: u32,
    pub height: u32,
}

impl PixelGrid {
    /// Exact area of one pixel, in projected-area units.
    pub fn pixel_area(&self) -> f64 {
        self.pixel[0] * self.pixel[1]
    }

    /// The longer side of a pixel: a square pixel of this side holds it, so bounds proven for
    /// square pixels hold with it.
    pub fn pixel_side(&self) -> f64 {
        self.pixel[0].max(self.pixel[1])
    }

    pub fn is_square(&self) -> bool {
        self.pixel[0] == self.pixel[1]
    }

    /// The grid moved back by `by` pixels (each in [0, 1)) along u and v, a column and a
    /// row more where it moved, so that it still covers what it covered: pixels of the same
    /// size whose centres fall elsewhere against every boundary ([`crate::raster::estimate`]).
    pub fn moved(self, by: [f64; 2]) -> PixelGrid {
        let more = |b: f64| u32::from(b > 0.0);
        PixelGrid {
            u0: self.u0 - by[0] * self.pixel[0],
            v0: self.v0 - by[1] * self.pixel[1],
            width: self.width + more(by[0]),
            height: self.height + more(by[1]),
            ..self
        }
    }

    /// R² pixels over the screen box `[lo, hi]`, their sides in the ratio `aspect` (u over v).
    fn over([lo, hi]: [[f64; 2]; 2], resolution: u32, aspect: f64) -> PixelGrid {
        let (wu, wv) = ((hi[0] - lo[0]).max(0.0), (hi[1] - lo[1]).max(0.0));
        let side = if wu > 0.0 && wv > 0.0 {
            (wu * wv).sqrt() / resolution as f64
        } else {
            wu.max(wv) / resolution as f64
        };
        let pixel = if aspect == 1.0 {
            [side, side]
        } else {
            [side * aspect.sqrt(), side / aspect.sqrt()]
        };
        PixelGrid {
            u0: lo[0],
            v0: lo[1],
            pixel,
            width: ((wu / pixel[0]).ceil() as u32).max(1),
            height: ((wv / pixel[1]).ceil() as u32).max(1),
        }
    }
}

/// How a view's frame and pixels are chosen.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PixelFit {
    /// Square pixels, screen right horizontal: what a picture shows.
    Square,
    /// Following the facets ([`fit_frame`]): pixels as long and thin as the facets where
    /// those are more than [`ANISOTROPIC`] times longer than wide, in a frame turned to the
    /// facets' direction where that halves their boxes.
    Facets,
}

/// The facets' mean box aspect beyond which pixels follow it ([`PixelFit::Facets`]). Square
/// cells of a grid reach 11.5 at θ = 85°, and the strips of a V-groove surface of six periods
/// 12–30: they keep square pixels, on which the raster's errors were measured (where its
/// errors alias against the pixel grid, matched pixels won at some resolutions and lost at
/// others). The needle cells of a stylus scan, 50–1000× longer than wide, get pixels of their
/// shape: with square ones a needle is a pixel or two across.
pub const ANISOTROPIC: f64 = 32.0;

/// The frame (r, t) turned for long thin facets, and the pixels' aspect (side along u over
/// side along v), from a sample of the counted front-facing facets.
///
/// A raster's error lies in pixel-wide bands along the visible boundaries. At a fixed pixel
/// count, a facet w × h on the screen has a boundary of 2(w/p_u + h/p_v) pixels, least where
/// p_u/p_v = w/h; square pixels leave a needle of aspect 1:400 a pixel or two across. So the
/// pixels take the facets' mean box aspect where it exceeds [`ANISOTROPIC`], in a frame turned
/// by the axial mean of the facets' longest edges where that halves their boxes (as the
/// oracle's index does): needles lying diagonally on the screen become rows of long pixels.
#[allow(clippy::too_many_arguments)]
fn fit_frame(
    positions: &[[f64; 3]],
    triangles: &[[u32; 3]],
    counted: &[bool],
    centre: [f64; 3],
    r: [f64; 3],
    t: [f64; 3],
    w: [f64; 3],
) -> ([f64; 3], [f64; 3], f64) {
    let step = (triangles.len() / 4096).max(1);
    let sample: Vec<[[f64; 2]; 3]> = (0..triangles.len())
        .step_by(step)
        .filter(|&f| counted[f])
        .map(|f| {
            triangles[f].map(|k| {
                let s = project(positions[k as usize], centre, r, t, w);
                [s[0], s[1]]
            })
        })
        .filter(|[a, b, c]| (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]) > 0.0)
        .collect();
    if sample.is_empty() {
        return (r, t, 1.0);
    }
    // Σ over the facets' longest edges of |e|²·(cos 2β, sin 2β).
    let (mut sc, mut ss) = (0.0, 0.0);
    for p in &sample {
        let e = (0..3)
            .map(|k| [p[(k + 1) % 3][0] - p[k][0], p[(k + 1) % 3][1] - p[k][1]])
            .max_by(|a, b| (a[0].hypot(a[1])).total_cmp(&b[0].hypot(b[1])))
            .expect("three edges");
        sc += e[0] * e[0] - e[1] * e[1];
        ss += 2.0 * e[0] * e[1];
    }
    let alpha = 0.5 * f64::atan2(ss, sc);
    let (sn, cs) = alpha.sin_cos();
    let turn = |q: [f64; 2]| [cs * q[0] + sn * q[1], -sn * q[0] + cs * q[1]];
    // Mean box sides (Σ width, Σ height) of the sample, in the grid's axes or turned.
    let sides = |f: &dyn Fn([f64; 2]) -> [f64; 2]| {
        sample.iter().fold([0.0, 0.0, 0.0], |acc, p| {
            let q = p.map(f);
            let wd = q[0][0].max(q[1][0]).max(q[2][0]) - q[0][0].min(q[1][0]).min(q[2][0]);
            let ht = q[0][1].max(q[1][1]).max(q[2][1]) - q[0][1].min(q[1][1]).min(q[2][1]);
            [acc[0] + wd, acc[1] + ht, acc[2] + wd * ht]
        })
    };
    // The pixels' aspect for mean box sides s, or None where square pixels do.
    let aspect = |s: [f64; 3]| {
        let a = if s[1] > 0.0 { s[0] / s[1] } else { 1.0 };
        (!(1.0 / ANISOTROPIC..=ANISOTROPIC).contains(&a)).then(|| a.clamp(1.0 / 4096.0, 4096.0))
    };
    // Turned only where the pixels then follow the facets: a turn alone, with square pixels,
    // would only move where the edges alias.
    let (plain, turned) = (sides(&|q| q), sides(&turn));
    match aspect(turned) {
        Some(a) if turned[2] < 0.5 * plain[2] => {
            let add = |a: [f64; 3], x: f64, b: [f64; 3], y: f64| {
                [
                    a[0] * x + b[0] * y,
                    a[1] * x + b[1] * y,
                    a[2] * x + b[2] * y,
                ]
            };
            (add(r, cs, t, sn), add(r, -sn, t, cs), a)
        }
        _ => (r, t, aspect(plain).unwrap_or(1.0)),
    }
}

/// A rectangle of the pixel grid rendered in one pass: columns x0.., rows y0.. (from the top).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Tile {
    pub x0: u32,
    pub y0: u32,
    pub width: u32,
    pub height: u32,
}

/// What one direction needs on the CPU.
#[derive(Debug, Clone, PartialEq)]
pub struct View {
    /// Orthonormal screen frame: r (right), t (up), w = ω (toward the viewer).
    pub r: [f64; 3],
    pub t: [f64; 3],
    pub w: [f64; 3],
    pub centre: [f64; 3],
    pub grid: PixelGrid,
    /// Depth (w) of the nearest and farthest point drawn, with a margin.
    pub w_near: f64,
    pub w_far: f64,
    /// xy shifts of the copies drawn; the first is the surface itself (its ids count).
    pub shifts: Vec<[f64; 2]>,
    /// Per facet: front-facing (n·ω > 0).
    pub front: Vec<bool>,
    /// Σ projected area of the counted front-facing facets (analytic, f64).
    pub projected_area: f64,
    /// How many facets are counted and front-facing.
    pub counted_front: usize,
    /// The longest side of any facet's screen box, front-facing or not, in the frame's
    /// units: a strategy with a bound on a facet's size on the image knows before drawing
    /// that a direction exceeds it.
    pub largest_facet: f64,
}

/// Screen (u, v) and depth w of a position, centred: what [`View::screen`] gives, before the
/// view exists. Computed where needed rather than stored (24 bytes a vertex).
#[inline]
fn project(p: [f64; 3], centre: [f64; 3], r: [f64; 3], t: [f64; 3], w: [f64; 3]) -> [f64; 3] {
    let d = crate::vector::sub(p, centre);
    [dot(d, r), dot(d, t), dot(d, w)]
}

impl View {
    /// `counted[f]`: facet f's ids count (the boundary's window). `resolution`: R. `fit`: how
    /// the frame and pixels are chosen.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        positions: &[[f64; 3]],
        triangles: &[[u32; 3]],
        counted: &[bool],
        centre: [f64; 3],
        omega: [f64; 3],
        boundary: &Boundary,
        resolution: u32,
        fit: PixelFit,
    ) -> Result<View> {
        if resolution == 0 || resolution > MAX_RESOLUTION {
            return Err(Error::param(
                Param::Resolution,
                resolution,
                format!("must lie in 1..={MAX_RESOLUTION}"),
            ));
        }
        let n = crate::vector::norm(omega);
        if !(n.is_finite() && n > 0.0 && omega[2] > 0.0) {
            return Err(Error::new(
                format!("direction {omega:?}"),
                "must be finite and above the horizon",
            ));
        }
        let w = [omega[0] / n, omega[1] / n, omega[2] / n];
        let h = w[0].hypot(w[1]);
        let r = if h < 1e-300 {
            [0.0, 1.0, 0.0]
        } else {
            [-w[1] / h, w[0] / h, 0.0]
        };
        let t = crate::vector::cross(w, r);
        let (r, t, aspect) = match fit {
            PixelFit::Square => (r, t, 1.0),
            PixelFit::Facets => fit_frame(positions, triangles, counted, centre, r, t, w),
        };
        let proj = |p: [f64; 3]| project(p, centre, r, t, w);
        // Facets in parallel, in fixed chunks reduced in order: the same sums on any number
        // of threads.
        let mut front = vec![false; triangles.len()];
        let parts: Vec<Sums> = front
            .par_chunks_mut(CHUNK)
            .zip(triangles.par_chunks(CHUNK))
            .zip(counted.par_chunks(CHUNK))
            .map(|((fr, tris), cnt)| Sums::of(&proj, positions, tris, cnt, fr))
            .collect();
        let all = parts.into_iter().fold(Sums::EMPTY, Sums::then);
        let (projected_area, counted_front) = (all.projected_area, all.counted_front);
        let largest_facet = all.largest;
        let (lo, hi, mut wlo, mut whi) = (all.lo, all.hi, all.wlo, all.whi);
        let mut shifts = vec![[0.0, 0.0]];
        if projected_area == 0.0 {
            // Nothing counted faces the viewer: a 1 × 1 grid, nothing to draw.
            return Ok(View {
                r,
                t,
                w,
                centre,
                grid: PixelGrid::over([[0.0; 2], [1.0; 2]], 1, 1.0),
                w_near: 1.0,
                w_far: -1.0,
                shifts,
                front,
                projected_area,
                counted_front,
                largest_facet,
            });
        }
        if matches!(boundary, Boundary::Periodic { .. }) {
            let frame = [r, t, w];
            (wlo, whi) = periodic_shifts(
                positions,
                boundary,
                frame,
                &proj,
                [lo, hi],
                (wlo, whi),
                &mut shifts,
            );
        }
        let grid = PixelGrid::over([lo, hi], resolution, aspect);
        let margin = 1e-3 * (whi - wlo).max(1e-30) + 1e-30;
        Ok(View {
            r,
            t,
            w,
            centre,
            grid,
            w_near: whi + margin,
            w_far: wlo - margin,
            shifts,
            front,
            projected_area,
            counted_front,
            largest_facet,
        })
    }

    /// Screen (u, v) and depth w of a position, centred.
    #[inline]
    pub fn screen(&self, p: [f64; 3]) -> [f64; 3] {
        project(p, self.centre, self.r, self.t, self.w)
    }

    /// Tiles of at most `max` × `max` pixels covering the grid, row-major.
    pub fn tiles(&self, max: u32) -> Vec<Tile> {
        let mut out = vec![];
        let g = &self.grid;
        let mut y0 = 0;
        while y0 < g.height {
            let h = max.min(g.height - y0);
            let mut x0 = 0;
            while x0 < g.width {
                let w = max.min(g.width - x0);
                out.push(Tile {
                    x0,
                    y0,
                    width: w,
                    height: h,
                });
                x0 += w;
            }
            y0 += h;
        }
        out
    }

    /// Screen rectangle of a tile: (u_left, v_bottom, u_right, v_top).
    pub fn tile_rect(&self, tile: &Tile) -> [f64; 4] {
        let g = &self.grid;
        let ul = g.u0 + tile.x0 as f64 * g.pixel[0];
        let vt = g.v0 + (g.height - tile.y0) as f64 * g.pixel[1];
        [
            ul,
            vt - tile.height as f64 * g.pixel[1],
            ul + tile.width as f64 * g.pixel[0],
            vt,
        ]
    }

    /// The affine map (rows for NDC x, y and depth) from a centred position to the tile's clip
    /// space, as the vertex shader applies it.
    pub fn matrix(&self, tile: &Tile) -> [[f32; 4]; 3] {
        let [ul, vb, ur, vt] = self.tile_rect(tile);
        let sx = 2.0 / (ur - ul);
        let sy = 2.0 / (vt - vb);
        let dz = 1.0 / (self.w_near - self.w_far);
        let row = |a: [f64; 3], s: f64, o: f64| {
            [
                (a[0] * s) as f32,
                (a[1] * s) as f32,
                (a[2] * s) as f32,
                o as f32,
            ]
        };
        [
            row(self.r, sx, -ul * sx - 1.0),
            row(self.t, sy, -vb * sy - 1.0),
            row(self.w, -dz, self.w_near * dz),
        ]
    }

    /// Screen box (u_lo, v_lo, u_hi, v_hi) of a facet of the unshifted surface.
    pub fn facet_box(&self, positions: &[[f64; 3]], tri: [u32; 3]) -> [f64; 4] {
        let [a, b, c] = tri.map(|k| self.screen(positions[k as usize]));
        [
            a[0].min(b[0]).min(c[0]),
            a[1].min(b[1]).min(c[1]),
            a[0].max(b[0]).max(c[0]),
            a[1].max(b[1]).max(c[1]),
        ]
    }

    /// Screen offset (Δu, Δv) of a copy shifted by `s` in xy.
    pub fn shift_offset(&self, s: [f64; 2]) -> [f64; 2] {
        [
            s[0] * self.r[0] + s[1] * self.r[1],
            s[0] * self.t[0] + s[1] * self.t[1],
        ]
    }
}

/// The periodic copies a view draws (each xy shift, pushed onto `shifts`): those whose screen
/// box meets the measured box `[lo, hi]` and that do not lie wholly behind the surface (depths
/// `wlo..whi`); returns the depth range with them.
fn periodic_shifts(
    positions: &[[f64; 3]],
    boundary: &Boundary,
    [r, t, w]: [[f64; 3]; 3],
    proj: &(impl Fn([f64; 3]) -> [f64; 3] + Sync),
    [lo, hi]: [[f64; 2]; 2],
    (w0lo, w0hi): (f64, f64),
    shifts: &mut Vec<[f64; 2]>,
) -> (f64, f64) {
    // The whole surface's screen box.
    let (slo, shi) = positions
        .par_iter()
        .with_min_len(4096)
        .map(|&p| {
            let s = proj(p);
            ([s[0], s[1]], [s[0], s[1]])
        })
        .reduce(
            || ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]),
            |(a, b), (c, d)| {
                (
                    [a[0].min(c[0]), a[1].min(c[1])],
                    [b[0].max(d[0]), b[1].max(d[1])],
                )
            },
        );
    let extent = [shi[0] - slo[0], shi[1] - slo[1]];
    let (mut wlo, mut whi) = (w0lo, w0hi);
    for [dx, dy] in boundary.copy_offsets(extent, 1.0, w[2]) {
        let d = [dx, dy, 0.0];
        let o = [dot(d, r), dot(d, t), dot(d, w)];
        let meets = slo[0] + o[0] <= hi[0]
            && shi[0] + o[0] >= lo[0]
            && slo[1] + o[1] <= hi[1]
            && shi[1] + o[1] >= lo[1];
        if meets && w0hi + o[2] >= w0lo {
            shifts.push([d[0], d[1]]);
            wlo = wlo.min(w0lo + o[2]);
            whi = whi.max(w0hi + o[2]);
        }
    }
    (wlo, whi)
}

/// Facets per parallel chunk of [`View::new`].
const CHUNK: usize = 1 << 14;

/// What the facets of one chunk add to a view: projected area and number of the counted
/// front-facing ones, their screen box, and the depth range of all front-facing ones.
struct Sums {
    projected_area: f64,
    counted_front: usize,
    lo: [f64; 2],
    hi: [f64; 2],
    wlo: f64,
    whi: f64,
    /// The longest side of a facet's screen box.
    largest: f64,
}

impl Sums {
    const EMPTY: Sums = Sums {
        projected_area: 0.0,
        counted_front: 0,
        lo: [f64::INFINITY; 2],
        hi: [f64::NEG_INFINITY; 2],
        wlo: f64::INFINITY,
        whi: f64::NEG_INFINITY,
        largest: 0.0,
    };

    /// A chunk's facets: marks the front-facing ones (doubled screen area > 0) in `front`.
    fn of(
        proj: &impl Fn([f64; 3]) -> [f64; 3],
        positions: &[[f64; 3]],
        tris: &[[u32; 3]],
        counted: &[bool],
        front: &mut [bool],
    ) -> Sums {
        if tris.is_empty() {
            return Sums::EMPTY;
        }
        let (first, last) = tris
            .iter()
            .flatten()
            .fold((u32::MAX, 0), |(l, h), &v| (l.min(v), h.max(v)));
        if (last - first) as usize <= 3 * tris.len() {
            // A chunk of a grid (or of any mesh numbered by neighbourhood) uses about half as
            // many vertices as it has facets: each is projected once, not about six times.
            // The same values either way.
            let near: Vec<[f64; 3]> = positions[first as usize..=last as usize]
                .iter()
                .map(|&p| proj(p))
                .collect();
            Sums::add(|v| near[(v - first) as usize], tris, counted, front)
        } else {
            Sums::add(|v| proj(positions[v as usize]), tris, counted, front)
        }
    }

    /// The facets' sums, with `at` giving each vertex projected.
    fn add(
        at: impl Fn(u32) -> [f64; 3],
        tris: &[[u32; 3]],
        counted: &[bool],
        front: &mut [bool],
    ) -> Sums {
        // Without branches on the facet (a tenth or more face away, at random): a facet that
        // does not count adds nothing, its corners put at ±∞ in the boxes. 15 % faster.
        let mut s = Sums::EMPTY;
        let (inf, ninf) = (f64::INFINITY, f64::NEG_INFINITY);
        let lower = |x: f64, y: f64| if y < x { y } else { x };
        let upper = |x: f64, y: f64| if y > x { y } else { x };
        for ((tri, &cnt), fr) in tris.iter().zip(counted).zip(front.iter_mut()) {
            let [a, b, c] = tri.map(&at);
            let twice = (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]);
            let faces = twice > 0.0;
            let adds = faces & cnt;
            *fr = faces;
            s.counted_front += adds as usize;
            s.projected_area += if adds { 0.5 * twice } else { 0.0 };
            let (wl, wh) = (
                lower(lower(a[2], b[2]), c[2]),
                upper(upper(a[2], b[2]), c[2]),
            );
            s.wlo = lower(s.wlo, if faces { wl } else { inf });
            s.whi = upper(s.whi, if faces { wh } else { ninf });
            for k in 0..2 {
                let (l, h) = (
                    lower(lower(a[k], b[k]), c[k]),
                    upper(upper(a[k], b[k]), c[k]),
                );
                s.lo[k] = lower(s.lo[k], if adds { l } else { inf });
                s.hi[k] = upper(s.hi[k], if adds { h } else { ninf });
                s.largest = upper(s.largest, h - l);
            }
        }
        s
    }

    /// This chunk's sums followed by the next chunk's.
    fn then(self, o: Sums) -> Sums {
        Sums {
            projected_area: self.projected_area + o.projected_area,
            counted_front: self.counted_front + o.counted_front,
            lo: [self.lo[0].min(o.lo[0]), self.lo[1].min(o.lo[1])],
            hi: [self.hi[0].max(o.hi[0]), self.hi[1].max(o.hi[1])],
            wlo: self.wlo.min(o.wlo),
            whi: self.whi.max(o.whi),
            largest: self.largest.max(o.largest),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn square() -> (Vec<[f64; 3]>, Vec<[u32; 3]>) {
        (
            vec![
                [0.0, 0.0, 0.0],
                [2.0, 0.0, 0.0],
                [2.0, 1.0, 0.0],
                [0.0, 1.0, 0.0],
            ],
            vec![[0, 1, 2], [0, 2, 3]],
        )
    }

    /// A chunk of a grid projects its compact range of vertices once (`Sums::of`); the same
    /// grid with its vertices scattered far apart projects them per facet. Both views are the
    /// same to the bit.
    #[test]
    fn projecting_a_chunk_s_vertices_once_changes_nothing() {
        let n = 257;
        let positions: Vec<[f64; 3]> = (0..n * n)
            .map(|k| {
                let (i, j) = ((k % n) as f64, (k / n) as f64);
                [
                    i * 0.01,
                    j * 0.013,
                    0.05 * (i * 0.37).sin() * (j * 0.21).cos(),
                ]
            })
            .collect();
        let at = |i: usize, j: usize| (j * n + i) as u32;
        let triangles: Vec<[u32; 3]> = (0..n - 1)
            .flat_map(|j| {
                (0..n - 1).flat_map(move |i| {
                    [
                        [at(i, j), at(i + 1, j), at(i, j + 1)],
                        [at(i + 1, j), at(i + 1, j + 1), at(i, j + 1)],
                    ]
                })
            })
            .collect();
        // Vertex v renumbered to v·p mod n² (p prime to n²): a chunk's vertices then span
        // nearly all of them, more than three per facet.
        let (m, p) = (n * n, 7919);
        let mut scattered = vec![[0.0; 3]; m];
        for (v, &q) in positions.iter().enumerate() {
            scattered[v * p % m] = q;
        }
        let renumbered: Vec<[u32; 3]> = triangles
            .iter()
            .map(|t| t.map(|v| (v as usize * p % m) as u32))
            .collect();
        let span = |t: &[[u32; 3]]| {
            let vs = t.iter().flatten();
            (vs.clone().max().unwrap() - vs.min().unwrap()) as usize
        };
        assert!(span(&renumbered[..CHUNK]) > 3 * CHUNK && span(&triangles[..CHUNK]) < CHUNK);
        let counted: Vec<bool> = (0..triangles.len()).map(|f| f % 7 != 3).collect();
        let centre = [1.3, 1.7, 0.0];
        for omega in [[0.6, -0.4, 0.3], [-0.8, 0.1, 0.25]] {
            let view = |p: &[[f64; 3]], t: &[[u32; 3]]| {
                View::new(
                    p,
                    t,
                    &counted,
                    centre,
                    omega,
                    &Boundary::None,
                    512,
                    PixelFit::Facets,
                )
                .unwrap()
            };
            let (a, b) = (view(&positions, &triangles), view(&scattered, &renumbered));
            assert_eq!(a.projected_area.to_bits(), b.projected_area.to_bits());
            assert_eq!(a.counted_front, b.counted_front);
            assert_eq!(a.front, b.front);
            assert_eq!(a.grid, b.grid);
            assert_eq!((a.w_near, a.w_far), (b.w_near, b.w_far));
            // Some counted facets face away, and most face the viewer.
            let n_counted = counted.iter().filter(|&&c| c).count();
            assert!(
                a.counted_front > n_counted / 2 && a.counted_front < n_counted,
                "{} of {n_counted}",
                a.counted_front
            );
        }
    }

    #[test]
    fn grid_fits_the_measured_box_with_square_pixels() {
        let (p, t) = square();
        let v = View::new(
            &p,
            &t,
            &[true, true],
            [1.0, 0.5, 0.0],
            [0.0, 0.0, 1.0],
            &Boundary::None,
            100,
            PixelFit::Square,
        )
        .unwrap();
        let g = v.grid;
        // 2 × 1 box, 100² pixels: side √2/100. From straight above, screen-right is +y and
        // screen-up is −x, so the grid is 71 × 142 pixels.
        assert_eq!((g.width, g.height), (71, 142));
        assert!(g.is_square() && (g.pixel[0] - 2f64.sqrt() / 100.0).abs() < 1e-15);
        assert!((v.projected_area - 2.0).abs() < 1e-15);
        assert!(g.width as f64 * g.pixel[0] >= 1.0 && g.height as f64 * g.pixel[1] >= 2.0);
    }

    #[test]
    fn matrix_maps_the_tile_corners_to_ndc_corners() {
        let (p, t) = square();
        let v = View::new(
            &p,
            &t,
            &[true, true],
            [1.0, 0.5, 0.0],
            [0.3, -0.2, 0.9],
            &Boundary::None,
            64,
            PixelFit::Square,
        )
        .unwrap();
        for tile in v.tiles(40) {
            let m = v.matrix(&tile);
            let [ul, vb, ur, vt] = v.tile_rect(&tile);
            // The point of screen (ul, vb) at depth w: centre-relative position ul·r + vb·t + w·ω.
            for (u, vv, want) in [(ul, vb, [-1.0, -1.0]), (ur, vt, [1.0, 1.0])] {
                let q: Vec<f64> = (0..3).map(|k| u * v.r[k] + vv * v.t[k]).collect();
                let x = m[0][0] as f64 * q[0]
                    + m[0][1] as f64 * q[1]
                    + m[0][2] as f64 * q[2]
                    + m[0][3] as f64;
                let y = m[1][0] as f64 * q[0]
                    + m[1][1] as f64 * q[1]
                    + m[1][2] as f64 * q[2]
                    + m[1][3] as f64;
                assert!(
                    (x - want[0]).abs() < 1e-5 && (y - want[1]).abs() < 1e-5,
                    "{tile:?}: {x} {y}"
                );
            }
        }
        let total: u32 = v.tiles(40).iter().map(|t| t.width * t.height).sum();
        assert_eq!(total, v.grid.width * v.grid.height);
    }

    #[test]
    fn resolution_out_of_range_is_refused() {
        let (p, t) = square();
        for r in [0, MAX_RESOLUTION + 1] {
            let e = View::new(
                &p,
                &t,
                &[true, true],
                [0.0; 3],
                [0.0, 0.0, 1.0],
                &Boundary::None,
                r,
                PixelFit::Square,
            )
            .unwrap_err();
            assert!(
                matches!(
                    e,
                    Error::Param {
                        param: Param::Resolution,
                        ..
                    }
                ),
                "{e}"
            );
        }
    }
}
