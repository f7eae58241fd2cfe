//! The compute kernels' rule written again on the CPU, beside the shaders it mirrors
//! (`shaders/compute_ranks.wgsl`, `shaders/compute_strips.wgsl`): each front-facing facet takes
//! the pixels whose samples ([`sample_offset`]) lie strictly inside its corners snapped to 1/256
//! pixel or on its top and left edges, and a pixel belongs to the first facet in the surface's
//! front-to-back order that takes it. Slow (every facet's box of pixels is visited) and
//! without the shaders' shortcuts, so that the tests can hold both kernels to it pixel for
//! pixel.

use facetvis_oracle::bounds_centre;

use crate::raster::compute::{sample_offset, subpixel_bits};
use crate::raster::gaps::Walk;
use crate::raster::view::{Tile, View};
use crate::surface::Surface;

/// A position on the pixel grid (x right, y down) in 2^-`bits` pixel, in f32 as the shader
/// takes it.
pub fn snapped(m: &[[f32; 4]; 3], (w, h): (u32, u32), bits: u32, p: [f32; 3]) -> [i64; 2] {
    let row = |r: [f32; 4]| r[0] * p[0] + r[1] * p[1] + r[2] * p[2] + r[3];
    let (hw, hh) = (w as f32 * 0.5, h as f32 * 0.5);
    let x = row(m[0]) * hw + hw;
    let y = hh - row(m[1]) * hh;
    let unit = (1u32 << bits) as f32;
    [
        (x * unit).round_ties_even() as i64,
        (y * unit).round_ties_even() as i64,
    ]
}

/// The subpixel bits a view is snapped to (the kernels' choice, [`subpixel_bits`]); 8 where
/// they would not draw it.
pub fn bits_of(view: &View) -> u32 {
    subpixel_bits(view).unwrap_or(8)
}

/// The rule, written again on the CPU with no shortcut but the facet's box: every
/// front-facing facet (clockwise with y down) takes the pixels whose samples lie strictly
/// inside it or on its top and left edges; a pixel belongs to the facet drawn first, in the
/// surface's front-to-back order, among those that take it (a grid's with points missing
/// skipping the facets it left out). Per facet, its pixels.
pub fn mirror(s: &Surface, view: &View, omega: [f64; 3]) -> Vec<u32> {
    let snap = snapper(s, view);
    mirror_of(s, view, omega, &[([0, 0], true)], &|v| snap(v))
}

/// A vertex's position on the pixel grid, snapped (in 1/256 pixel) as the shader does.
pub fn snapper<'s>(s: &'s Surface, view: &View) -> impl Fn(u32) -> [i64; 2] + 's {
    let (w, h) = (view.grid.width, view.grid.height);
    let tile = Tile {
        x0: 0,
        y0: 0,
        width: w,
        height: h,
    };
    let m = view.matrix(&tile);
    let c = bounds_centre(&s.positions);
    let bits = bits_of(view);
    move |v| {
        let p = s.positions[v as usize];
        snapped(
            &m,
            (w, h),
            bits,
            [
                (p[0] - c[0]) as f32,
                (p[1] - c[1]) as f32,
                (p[2] - c[2]) as f32,
            ],
        )
    }
}

/// The rule with copies: each copy (its shift in 1/256 pixel, and whether its pixels count)
/// drawn whole in turn, in the order given, each in the surface's order, its corners
/// `corner(v)` moved by its shift; a pixel belongs to the first facet that takes it.
pub fn mirror_of(
    s: &Surface,
    view: &View,
    omega: [f64; 3],
    copies: &[([i64; 2], bool)],
    corner: &dyn Fn(u32) -> [i64; 2],
) -> Vec<u32> {
    let (w, h) = (view.grid.width, view.grid.height);
    let bits = bits_of(view);
    // The whole grid's order, its left-out facets skipped (`crate::raster::gaps`).
    let walk = Walk::of(s).expect("a grid heightfield");
    let order = walk.order.along(omega);
    let grid_facets = walk
        .gaps
        .as_ref()
        .map_or(s.triangles.len(), |g| g.facet.len());
    let mut owner = vec![usize::MAX; w as usize * h as usize];
    let orient = |a: [i64; 2], b: [i64; 2], p: [i64; 2]| {
        (b[0] - a[0]) * (p[1] - a[1]) - (b[1] - a[1]) * (p[0] - a[0])
    };
    // Pixels a copy takes and does not count: an owner past every facet.
    let nobody = s.triangles.len();
    for &(shift, counted) in copies {
        for k in 0..grid_facets {
            let Some(f) = walk.facet(order.facet(k)) else {
                continue;
            };
            let q = s.triangles[f].map(|v| {
                let p = corner(v);
                [p[0] + shift[0], p[1] + shift[1]]
            });
            // Front-facing: clockwise with y down; taken as counter-clockwise (inside positive).
            if orient(q[0], q[1], q[2]) >= 0 {
                continue;
            }
            let t = [q[0], q[2], q[1]];
            // A top edge is horizontal with the inside below it (y down); a left edge has the
            // inside to its right.
            let owns = |a: [i64; 2], b: [i64; 2]| {
                let (nx, ny) = (a[1] - b[1], b[0] - a[0]);
                nx > 0 || (nx == 0 && ny > 0)
            };
            // Only the facet's box of pixels can hold its samples (each in its pixel).
            let (lo, hi) = (
                [0, 1].map(|k| t.iter().map(|p| p[k]).min().unwrap()),
                [0, 1].map(|k| t.iter().map(|p| p[k]).max().unwrap()),
            );
            let ys = (lo[1] >> bits).max(0)..=(hi[1] >> bits).min(h as i64 - 1);
            for y in ys {
                for x in (lo[0] >> bits).max(0)..=(hi[0] >> bits).min(w as i64 - 1) {
                    let [ox, oy] = sample_offset(x, y, bits);
                    let p = [(x << bits) + ox, (y << bits) + oy];
                    let inside = (0..3).all(|e| {
                        let (a, b) = (t[e], t[(e + 1) % 3]);
                        let d = orient(a, b, p);
                        d > 0 || (d == 0 && owns(a, b))
                    });
                    let at = (y * w as i64 + x) as usize;
                    if inside && owner[at] == usize::MAX {
                        owner[at] = if counted { f } else { nobody };
                    }
                }
            }
        }
    }
    let mut counts = vec![0u32; s.triangles.len()];
    for &f in owner.iter().filter(|&&f| f < nobody) {
        counts[f] += 1;
    }
    counts
}
