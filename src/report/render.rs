//! `facetvis render`: pictures to look at, as PNG.
//!
//! - [`view_png`]: the surface seen from ω. Each front-facing facet's visible part is painted by
//!   its visible fraction on a ramp from light blue (fully visible) through yellow and orange to
//!   dark red (almost wholly masked), so that wherever masking happens it stands out in warm
//!   colours against the cool, light ground of what is fully seen, with a legend bar;
//!   back-facing facets, which are culled and hide nothing, are neutral grey underneath; facets
//!   a window leaves uncounted are light grey. The exact picture
//!   paints the oracle's visible regions; the raster picture is the ID buffer itself, each pixel
//!   coloured by its facet's fraction.
//! - [`relief_png`]: a shaded-relief top view of a height grid (hillshade from the north-west
//!   over a height tint, missing points red) with a scale bar in the surface's unit.
//!
//! The picture is R pixels wide: the view fitted into its left part with square pixels, the
//! legend on the right, and as tall as the view (or the legend) needs, so that a grazing view
//! is not a band across a square of white. Text is the embedded DejaVu Sans, the height tint
//! `plotters`' viridis, the encoding `image`'s.

use plotters::prelude::*;
use plotters::style::colors::colormaps::ViridisRGB;

/// The visible-fraction ramp's stops, from fully masked (0) to fully visible (1).
const RAMP: [(f64, [f64; 3]); 5] = [
    (0.0, [103.0, 0.0, 13.0]),
    (0.2, [215.0, 48.0, 31.0]),
    (0.5, [253.0, 141.0, 60.0]),
    (0.8, [254.0, 224.0, 139.0]),
    (1.0, [198.0, 219.0, 239.0]),
];

use crate::error::{Error, Param, Result};
use crate::raster::view::View;
use crate::surface::Surface;

/// Width of the legend column, pixels.
const LEGEND: u32 = 120;
/// Background, back-facing and uncounted colours.
pub const BACKGROUND: [u8; 3] = [255, 255, 255];
pub const BACK_FACING: [u8; 3] = [128, 128, 128];
pub const UNCOUNTED: [u8; 3] = [205, 205, 205];

/// The colour of a visible fraction in [0, 1] ([`RAMP`], linear between its stops).
pub fn fraction_colour(f: f64) -> [u8; 3] {
    super::plot::ramp(&RAMP, f)
}

/// The relief's height tint (viridis: low dark, high yellow).
fn height_colour(t: f64) -> [u8; 3] {
    let c = ViridisRGB::get_color(t.clamp(0.0, 1.0) as f32);
    [c.0, c.1, c.2]
}

/// What a view picture paints, per pixel of the view's grid.
pub enum Painted<'a> {
    /// The exact method: per facet its visible fraction and visible regions (barycentric).
    Exact {
        fraction: &'a [f64],
        regions: &'a facetvis_oracle::Regions,
    },
    /// The raster method: the ID image (row 0 on top; 0 = nothing, else facet + 1) and per
    /// facet its visible fraction.
    Raster { ids: &'a [u32], fraction: &'a [f64] },
}

/// The picture of one measured view on an R × R canvas, captioned with the surface, the
/// method, the direction and the boundary mode.
pub fn picture_png(
    name: &str,
    s: &Surface,
    p: &crate::study::picture::Picture,
    dir: crate::direction::Direction,
    mode: crate::boundary::BoundaryMode,
    canvas: u32,
) -> Result<Vec<u8>> {
    use crate::study::picture::Content;
    let (painted, method) = match &p.content {
        Content::Exact(regions) => (
            Painted::Exact {
                fraction: &p.fraction,
                regions,
            },
            "exact",
        ),
        Content::Raster(ids) => (
            Painted::Raster {
                ids,
                fraction: &p.fraction,
            },
            "raster",
        ),
    };
    let caption = format!(
        "{}\n{method}\nθ {}° φ {}°\n{}",
        short(name),
        dir.theta_deg,
        dir.phi_deg,
        mode.label()
    );
    view_png(s, &p.view, &p.counted, painted, canvas, &caption)
}

/// The part of an R × R canvas that the view may fill: (width, height) in pixels.
pub fn view_area(canvas: u32) -> (u32, u32) {
    (canvas.saturating_sub(LEGEND).max(1), canvas)
}

/// Checks the canvas side: room for a view and the legend.
pub fn check_size(canvas: u32) -> Result<()> {
    if !(LEGEND + 40..=16384).contains(&canvas) {
        return Err(Error::param(
            Param::Resolution,
            canvas,
            format!("a picture must be {}..=16384 pixels wide", LEGEND + 40),
        ));
    }
    Ok(())
}

/// The view picture: `view` gives the frame and grid (fitted with [`fitted_resolution`]),
/// `counted` the facets the boundary counts.
pub fn view_png(
    s: &Surface,
    view: &View,
    counted: &[bool],
    painted: Painted,
    canvas: u32,
    caption: &str,
) -> Result<Vec<u8>> {
    let g = &view.grid;
    let (w, h) = (g.width as usize, g.height as usize);
    let mut img = vec![BACKGROUND; w * h];
    let to_px = |p: [f64; 3]| {
        [
            (p[0] - g.u0) / g.pixel[0],
            (g.height as f64) - (p[1] - g.v0) / g.pixel[1],
        ]
    };
    // Back-facing facets first: culled, they hide nothing, so whatever faces the viewer is
    // painted over them.
    for (f, t) in s.triangles.iter().enumerate() {
        if !view.front[f] {
            let tri = t.map(|k| to_px(view.screen(s.positions[k as usize])));
            fill_convex(&mut img, w, h, &[tri[0], tri[2], tri[1]], BACK_FACING);
        }
    }
    match painted {
        Painted::Exact { fraction, regions } => {
            for (f, t) in s.triangles.iter().enumerate() {
                if !view.front[f] {
                    continue;
                }
                let [a, b, c] = t.map(|k| to_px(view.screen(s.positions[k as usize])));
                if !counted[f] {
                    fill_convex(&mut img, w, h, &[a, b, c], UNCOUNTED);
                    continue;
                }
                let colour = fraction_colour(fraction[f]);
                for piece in &regions[f] {
                    let poly: Vec<[f64; 2]> = piece
                        .iter()
                        .map(|l| {
                            let l0 = 1.0 - l[0] - l[1];
                            [
                                l0 * a[0] + l[0] * b[0] + l[1] * c[0],
                                l0 * a[1] + l[0] * b[1] + l[1] * c[1],
                            ]
                        })
                        .collect();
                    fill_convex(&mut img, w, h, &poly, colour);
                }
            }
        }
        Painted::Raster { ids, fraction } => {
            for (px, &id) in img.iter_mut().zip(ids) {
                if id == 0 {
                    continue;
                }
                let f = id as usize - 1;
                *px = if counted[f] {
                    fraction_colour(fraction[f])
                } else {
                    UNCOUNTED
                };
            }
        }
    }
    compose(&img, w, h, canvas, caption, Legend::Fraction, &[])
}

/// Fills a convex polygon (counter-clockwise, pixel coordinates with y down the image) by its
/// pixel centres.
fn fill_convex(img: &mut [[u8; 3]], w: usize, h: usize, poly: &[[f64; 2]], colour: [u8; 3]) {
    if poly.len() < 3 {
        return;
    }
    let (ymin, ymax) = poly
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
            (a.min(p[1]), b.max(p[1]))
        });
    let r0 = (ymin - 0.5).ceil().max(0.0) as usize;
    let r1 = ((ymax - 0.5).floor()).min(h as f64 - 1.0);
    if r1 < 0.0 {
        return;
    }
    for row in r0..=r1 as usize {
        let y = row as f64 + 0.5;
        let (mut xl, mut xr) = (f64::INFINITY, f64::NEG_INFINITY);
        for k in 0..poly.len() {
            let (p, q) = (poly[k], poly[(k + 1) % poly.len()]);
            if (p[1] <= y && q[1] > y) || (q[1] <= y && p[1] > y) {
                let x = p[0] + (y - p[1]) / (q[1] - p[1]) * (q[0] - p[0]);
                xl = xl.min(x);
                xr = xr.max(x);
            }
        }
        if xl > xr {
            continue;
        }
        let c0 = (xl - 0.5).ceil().max(0.0) as usize;
        let c1 = (xr - 0.5).floor().min(w as f64 - 1.0);
        if c1 < 0.0 {
            continue;
        }
        for col in c0..=c1 as usize {
            img[row * w + col] = colour;
        }
    }
}

/// What the legend column shows.
/// A rectangle drawn over a picture (image pixels: x0, y0, x1, y1) with a label at its centre.
struct Mark {
    rect: [i32; 4],
    label: String,
}

enum Legend {
    /// Visible fraction on its ramp, and the greys.
    Fraction,
    /// A scale bar of `len` pixels labelled `label`, and the relief's exaggeration.
    Scale { len: u32, label: String },
}

/// A caption line cut into lines that `fits` accepts: after a separator (`,` `:` `/` or a
/// space) where one is near enough, else between characters. An empty line stays (a gap).
fn wrap(line: &str, fits: &dyn Fn(&str) -> bool) -> Vec<String> {
    if line.is_empty() {
        return vec![String::new()];
    }
    let mut out = vec![];
    let mut rest = line;
    while !rest.is_empty() {
        if fits(rest) {
            out.push(rest.to_string());
            break;
        }
        let ends: Vec<usize> = rest.char_indices().map(|(i, c)| i + c.len_utf8()).collect();
        let longest = ends
            .iter()
            .copied()
            .take_while(|&e| fits(&rest[..e]))
            .last();
        let Some(longest) = longest else {
            // Not even one character fits: it goes on a line of its own.
            out.push(rest[..ends[0]].to_string());
            rest = &rest[ends[0]..];
            continue;
        };
        let head = &rest[..longest];
        let cut = head
            .rfind([',', ':', '/', ' '])
            .map(|i| i + 1)
            .filter(|&i| i * 2 >= longest)
            .unwrap_or(longest);
        out.push(rest[..cut].trim_end().to_string());
        rest = rest[cut..].trim_start();
    }
    out
}

/// The view image centred in the canvas's left part, the legend on the right, as PNG: R wide
/// and as tall as the image or the legend needs.
fn compose(
    img: &[[u8; 3]],
    w: usize,
    h: usize,
    canvas: u32,
    caption: &str,
    legend: Legend,
    marks: &[Mark],
) -> Result<Vec<u8>> {
    let what = "render";
    let bad = |e: &dyn std::fmt::Display| Error::new(what, format!("cannot draw ({e})"));
    let n = canvas as usize;
    // The legend's least height: its caption, a bar and the swatches; a scale bar under the
    // picture.
    let least = match legend {
        Legend::Fraction => 18 * caption.lines().count() + 320,
        Legend::Scale { .. } => (h + 50).max(36 * caption.lines().count() + 20),
    };
    let tall = h.max(least).min(n);
    let mut buf = vec![255u8; n * tall * 3];
    let area = n - LEGEND as usize;
    let (ox, oy) = ((area.saturating_sub(w)) / 2, (tall.saturating_sub(h)) / 2);
    let oy = if matches!(legend, Legend::Scale { .. }) {
        0
    } else {
        oy
    };
    for y in 0..h.min(tall) {
        for x in 0..w.min(area) {
            let o = ((y + oy) * n + x + ox) * 3;
            buf[o..o + 3].copy_from_slice(&img[y * w + x]);
        }
    }
    super::plot::fonts();
    let canvas_h = tall as u32;
    {
        let root = BitMapBackend::with_buffer(&mut buf, (canvas, canvas_h)).into_drawing_area();
        let x0 = canvas as i32 - LEGEND as i32 + 12;
        let text = |s: &str, x: i32, y: i32, size: u32| {
            root.draw(&Text::new(
                s.to_string(),
                (x, y),
                ("sans-serif", size).into_font(),
            ))
        };
        let mut y = 10;
        let font: TextStyle = ("sans-serif", 14).into_font().into();
        let room = LEGEND - 16;
        let fits = |s: &str| {
            root.estimate_text_size(s, &font)
                .is_ok_and(|(w, _)| w <= room)
        };
        for line in caption.lines().flat_map(|l| wrap(l, &fits)) {
            text(&line, x0, y, 14).map_err(|e| bad(&e))?;
            y += 18;
        }
        for m in marks {
            let [a, b, c, d] = m.rect;
            let (a, b, c, d) = (a + ox as i32, b + oy as i32, c + ox as i32, d + oy as i32);
            root.draw(&Rectangle::new([(a, b), (c, d)], BLACK.stroke_width(2)))
                .map_err(|e| bad(&e))?;
            let (cx, cy) = ((a + c) / 2, (b + d) / 2);
            let half = 4 * m.label.chars().count() as i32;
            root.draw(&Rectangle::new(
                [(cx - half - 4, cy - 10), (cx + half + 4, cy + 10)],
                WHITE.mix(0.8).filled(),
            ))
            .map_err(|e| bad(&e))?;
            text(&m.label, cx - half, cy - 8, 14).map_err(|e| bad(&e))?;
        }
        match legend {
            Legend::Fraction => fraction_legend(&root, x0, y, canvas_h as i32)?,
            Legend::Scale { len, label } => {
                // Just under the picture (over its bottom edge when the canvas is full).
                let yy = ((oy + h) as i32 + 34).min(canvas_h as i32 - 12);
                let xs = ox as i32 + 12;
                root.draw(&Rectangle::new(
                    [(xs - 6, yy - 22), (xs + len as i32 + 6, yy + 10)],
                    WHITE.mix(0.85).filled(),
                ))
                .map_err(|e| bad(&e))?;
                root.draw(&Rectangle::new(
                    [(xs, yy), (xs + len as i32, yy + 5)],
                    BLACK.filled(),
                ))
                .map_err(|e| bad(&e))?;
                text(&label, xs, yy - 20, 15).map_err(|e| bad(&e))?;
            }
        }
        root.present().map_err(|e| bad(&e))?;
    }
    let img = image::RgbImage::from_raw(canvas, canvas_h, buf)
        .ok_or_else(|| Error::new(what, "canvas of the wrong size"))?;
    let mut out = std::io::Cursor::new(Vec::new());
    img.write_to(&mut out, image::ImageFormat::Png)
        .map_err(|e| bad(&e))?;
    Ok(out.into_inner())
}

/// The visible-fraction legend under the caption (which ends at `y`): the ramp as a bar, its
/// ends and middle labelled, and the swatches of the greys.
fn fraction_legend(
    root: &DrawingArea<BitMapBackend<'_>, plotters::coord::Shift>,
    x0: i32,
    y: i32,
    height: i32,
) -> Result<()> {
    let bad = |e: &dyn std::fmt::Display| Error::new("render", format!("cannot draw ({e})"));
    let text = |s: &str, x: i32, y: i32, size: u32| {
        root.draw(&Text::new(
            s.to_string(),
            (x, y),
            ("sans-serif", size).into_font(),
        ))
        .map_err(|e| bad(&e))
    };
    let (top, bar) = (y + 30, (height - y - 140).clamp(40, 400));
    text("visible", x0, top - 20, 14)?;
    for k in 0..bar {
        let f = 1.0 - k as f64 / (bar - 1).max(1) as f64;
        let c = fraction_colour(f);
        root.draw(&Rectangle::new(
            [(x0, top + k), (x0 + 24, top + k + 1)],
            RGBColor(c[0], c[1], c[2]).filled(),
        ))
        .map_err(|e| bad(&e))?;
    }
    text("1", x0 + 30, top - 6, 14)?;
    text("0.5", x0 + 30, top + bar / 2 - 7, 14)?;
    text("0", x0 + 30, top + bar - 8, 14)?;
    text("masked", x0, top + bar + 6, 14)?;
    for (c, label, yy) in [
        (BACK_FACING, "back-facing", top + bar + 32),
        (UNCOUNTED, "not counted", top + bar + 52),
    ] {
        root.draw(&Rectangle::new(
            [(x0, yy), (x0 + 24, yy + 14)],
            RGBColor(c[0], c[1], c[2]).filled(),
        ))
        .map_err(|e| bad(&e))?;
        text(label, x0 + 30, yy, 12)?;
    }
    Ok(())
}

/// A shaded-relief top view of the surface's height grid, +x right and +y up, with a scale bar
/// in the surface's unit (`metres` for X3P scans). Slopes are exaggerated when the surface is
/// nearly flat (so that the relief reads), and the factor is printed.
pub fn relief_png(name: &str, s: &Surface, canvas: u32) -> Result<Vec<u8>> {
    let r = relief(name, s, canvas)?;
    compose(&r.img, r.w, r.h, canvas, &r.caption, r.legend, &[])
}

/// The relief's pixels and what frames them.
struct Relief {
    img: Vec<[u8; 3]>,
    w: usize,
    h: usize,
    /// Pixels per length unit.
    scale: f64,
    caption: String,
    legend: Legend,
}

fn relief(name: &str, s: &Surface, canvas: u32) -> Result<Relief> {
    let g = s.grid.as_ref().ok_or_else(|| {
        Error::new(
            name,
            "a relief needs a height grid (an X3P scan, a heightmap or a grid generator)",
        )
    })?;
    let grid = &g.grid;
    let metres = g.scan.is_some();
    let (lx, ly) = (
        (grid.nx - 1) as f64 * grid.dx,
        (grid.ny - 1) as f64 * grid.dy,
    );
    let (aw, ah) = ((canvas - LEGEND) as f64, canvas as f64);
    let scale = (aw / lx).min(ah / ly); // pixels per length unit
    let (w, h) = (
        ((lx * scale) as usize).max(1),
        ((ly * scale) as usize).max(1),
    );
    let (zlo, zhi) = grid
        .z
        .iter()
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
            (a.min(v), b.max(v))
        });
    let rms = crate::surface::stats::slope_stats(s).alpha / std::f64::consts::SQRT_2;
    let exaggeration = if rms > 0.0 && rms < 0.3 {
        (0.3 / rms).round().max(1.0)
    } else {
        1.0
    };
    let img = shaded(grid, (w, h), scale, exaggeration, (zlo, zhi));
    // A scale bar of a round length near a fifth of the width.
    let target = lx / 5.0;
    let p = 10f64.powf(target.log10().floor());
    let len = [5.0, 2.0, 1.0]
        .iter()
        .map(|m| m * p)
        .find(|&v| v <= target)
        .unwrap_or(p);
    let label = if metres {
        metric(len)
    } else {
        format!("{len} units")
    };
    let caption = format!(
        "{}\nrelief{}\nz from {}\nto {}",
        short(name),
        if exaggeration > 1.0 {
            format!(", slopes ×{exaggeration}")
        } else {
            String::new()
        },
        if metres {
            metric(zlo)
        } else {
            format!("{zlo:.3}")
        },
        if metres {
            metric(zhi)
        } else {
            format!("{zhi:.3}")
        },
    );
    Ok(Relief {
        img,
        w,
        h,
        scale,
        caption,
        legend: Legend::Scale {
            len: (len * scale).round() as u32,
            label,
        },
    })
}

/// The relief with the patches of a fit drawn over it, each labelled with its first fit's
/// first parameter (α, or α_u), so that a scratch or a hole that drives the spread is seen.
pub fn patches_png(
    name: &str,
    s: &Surface,
    p: &crate::study::fit::PatchFits,
    canvas: u32,
) -> Result<Vec<u8>> {
    let r = relief(name, s, canvas)?;
    let Some(q) = p.parameters.first() else {
        return Err(Error::new(
            name,
            "the fit has no parameter to draw per patch",
        ));
    };
    let (lo, _) = s.bounds();
    let px = |x: f64| ((x - lo[0]) * r.scale).round() as i32;
    let py = |y: f64| (r.h as f64 - (y - lo[1]) * r.scale).round() as i32;
    let marks: Vec<Mark> = p
        .rows
        .iter()
        .map(|row| {
            let f = &row.fits[0];
            let v = f.params.named(&[None; 4]).first().map_or(f64::NAN, |v| v.1);
            Mark {
                rect: [
                    px(row.x[0]),
                    py(row.y[1]),
                    px(row.x[1]) - 1,
                    py(row.y[0]) - 1,
                ],
                label: format!("{v:.3}"),
            }
        })
        .collect();
    let form = q.form.word();
    let caption = format!(
        "{}\n\n{} per patch,\n{} {form}\nmean {:.3}\nsd {:.3}\nwhole {:.3}",
        r.caption,
        q.parameter.replace("alpha", "α").replace("_u", "u"),
        q.model.label(),
        q.spread.mean,
        q.spread.sd,
        q.whole
    );
    compose(&r.img, r.w, r.h, canvas, &caption, r.legend, &marks)
}

/// The relief's pixels, `w × h` at `scale` pixels per length unit: hillshade from the
/// north-west (−x, +y, 45° up) with slopes × `exaggeration`, over a height tint from `zlo` to
/// `zhi`; missing points red.
fn shaded(
    grid: &crate::surface::height_grid::HeightGrid,
    (w, h): (usize, usize),
    scale: f64,
    exaggeration: f64,
    (zlo, zhi): (f64, f64),
) -> Vec<[u8; 3]> {
    let z = |i: usize, j: usize| grid.z[j * grid.nx + i];
    let l = [-0.5, 0.5, std::f64::consts::FRAC_1_SQRT_2];
    let mut img = vec![BACKGROUND; w * h];
    for row in 0..h {
        let y = (h - 1 - row) as f64 / scale;
        let j = ((y / grid.dy).round() as usize).min(grid.ny - 1);
        for col in 0..w {
            let x = col as f64 / scale;
            let i = ((x / grid.dx).round() as usize).min(grid.nx - 1);
            let zc = z(i, j);
            if !zc.is_finite() {
                img[row * w + col] = [220, 60, 60];
                continue;
            }
            let d = |a: usize, b: usize, c: usize, e: usize, step: f64| {
                let (p, q) = (z(a, b), z(c, e));
                if p.is_finite() && q.is_finite() {
                    (q - p) / step
                } else {
                    0.0
                }
            };
            let gx = d(
                i.saturating_sub(1),
                j,
                (i + 1).min(grid.nx - 1),
                j,
                grid.dx * 2.0,
            );
            let gy = d(
                i,
                j.saturating_sub(1),
                i,
                (j + 1).min(grid.ny - 1),
                grid.dy * 2.0,
            );
            let (gx, gy) = (gx * exaggeration, gy * exaggeration);
            let n = (1.0 + gx * gx + gy * gy).sqrt();
            let shade = ((-gx * l[0] - gy * l[1] + l[2]) / n).clamp(0.0, 1.0);
            let t = if zhi > zlo {
                (zc - zlo) / (zhi - zlo)
            } else {
                0.5
            };
            let c = height_colour(t);
            let k = 0.3 + 0.7 * shade;
            img[row * w + col] = c.map(|v| (v as f64 * k).round() as u8);
        }
    }
    img
}

/// A length in metres, in the unit that reads best.
fn metric(x: f64) -> String {
    let a = x.abs();
    let (v, u) = if a >= 1e-3 {
        (x * 1e3, "mm")
    } else if a >= 1e-6 || a == 0.0 {
        (x * 1e6, "µm")
    } else {
        (x * 1e9, "nm")
    };
    format!("{} {u}", (v * 1000.0).round() / 1000.0)
}

/// The last path component of a surface name, for captions (wrapped to the legend's width
/// when drawn, so only a very long one is cut).
pub fn short(name: &str) -> String {
    let base = name.rsplit('/').next().unwrap_or(name);
    let mut s: String = base.chars().take(48).collect();
    if base.chars().count() > 48 {
        s.push('…');
    }
    s
}

#[cfg(test)]
mod tests {
    use super::wrap;

    #[test]
    fn long_caption_lines_break_after_a_separator_and_lose_nothing() {
        let fits = |s: &str| s.chars().count() <= 12;
        let spec = "gaussian:n=64,seed=2,alpha=0.5";
        let lines = wrap(spec, &fits);
        assert_eq!(lines, ["gaussian:", "n=64,seed=2,", "alpha=0.5"]);
        assert_eq!(lines.concat(), spec);
        // No separator near enough: cut between characters.
        assert_eq!(wrap("abcdefghijklmnopq", &fits), ["abcdefghijkl", "mnopq"]);
        // Short lines stay whole; θ and φ are one character each.
        assert_eq!(wrap("θ 70° φ 30°", &fits), ["θ 70° φ 30°"]);
        assert_eq!(wrap("", &fits), [""]);
    }
}
