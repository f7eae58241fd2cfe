//! What a picture of one view needs (`facetvis render`): the view's frame and pixel grid fitted
//! to the canvas, the facets the boundary counts, each facet's visible fraction, and the exact
//! visible regions or the raster's ID image. Drawing is the report's (`report::render`).

use crate::boundary::{counted_facets, BoundaryMode};
use crate::direction::Direction;
use crate::error::{Error, Result};
use crate::raster::view::{PixelFit, View};
use crate::raster::{Gpu, RasterOptions, Rasterizer};
use crate::surface::Surface;

/// The measured content of a picture.
pub enum Content {
    Exact(facetvis_oracle::Regions),
    /// Row-major ID image of the view's grid (row 0 on top).
    Raster(Vec<u32>),
}

pub struct Picture {
    pub view: View,
    pub counted: Vec<bool>,
    /// Per facet: visible / projected (0 where nothing is projected).
    pub fraction: Vec<f64>,
    pub content: Content,
}

/// Measures a view whose pixel grid fits `area` (width, height) with square pixels: exact when
/// `gpu` is `None`, raster otherwise (the ID buffer's pixels are the picture's).
pub fn measure(
    s: &Surface,
    name: &str,
    dir: Direction,
    mode: BoundaryMode,
    gpu: Option<&Gpu>,
    area: (u32, u32),
) -> Result<Picture> {
    let b = mode.resolve(s, name)?;
    let counted = counted_facets(s, &b);
    let centre = facetvis_oracle::bounds_centre(&s.positions);
    let omega = dir.omega();
    // The grid of a trial resolution, scaled so that it fits the area.
    let trial_r = area.0.max(area.1);
    let view_at = |r: u32| {
        View::new(
            &s.positions,
            &s.triangles,
            &counted,
            centre,
            omega,
            &b,
            r,
            PixelFit::Square,
        )
    };
    let trial = view_at(trial_r)?;
    let fit =
        (area.0 as f64 / trial.grid.width as f64).min(area.1 as f64 / trial.grid.height as f64);
    let r = ((trial_r as f64 * fit).floor() as u32).max(1);
    match gpu {
        None => {
            let view = view_at(r)?;
            let (v, regions) =
                facetvis_oracle::visible_regions(&s.positions, &s.triangles, omega, &b)
                    .map_err(|e| Error::new(name, e.to_string()))?;
            let fraction = ratio(&v.visible, &v.projected);
            Ok(Picture {
                view,
                counted,
                fraction,
                content: Content::Exact(regions),
            })
        }
        Some(g) => {
            let mut ras = Rasterizer::with_options(g, s, b, RasterOptions::square_pixels())?;
            let (c, ids) = ras.count_with_ids(omega, r)?;
            let pa = c.view.grid.pixel_area();
            let visible: Vec<f64> = c.counts.iter().map(|&k| k as f64 * pa).collect();
            let projected = crate::study::normals::projected_areas(s, omega, &counted);
            Ok(Picture {
                fraction: ratio(&visible, &projected),
                view: c.view,
                counted,
                content: Content::Raster(ids),
            })
        }
    }
}

fn ratio(v: &[f64], p: &[f64]) -> Vec<f64> {
    v.iter()
        .zip(p)
        .map(|(&v, &p)| {
            if p > 0.0 {
                (v / p).clamp(0.0, 1.0)
            } else {
                0.0
            }
        })
        .collect()
}
