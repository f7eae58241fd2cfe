//! One direction measured by the methods asked for, as `masking` measures it and the Python
//! package's `Surface.g1` does: the exact measurement once (it also calibrates the raster's
//! error model under a target error), the raster's at the resolution given or at the one the
//! target error picks, each with its per-facet visible areas.

use crate::boundary::BoundaryMode;
use crate::direction::Direction;
use crate::error::Result;
use crate::measurement::Measurement;
use crate::raster::Gpu;
use crate::study::Methods;
use crate::surface::Surface;

/// What a masking measurement is asked to do.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MaskingConfig {
    pub direction: Direction,
    pub methods: Methods,
    pub boundary: BoundaryMode,
    /// The raster's resolution, unless `target_error` picks one.
    pub resolution: u32,
    pub target_error: Option<f64>,
}

/// One method's measurement, with each facet's visible area (0 for facets not counted).
#[derive(Debug, Clone, PartialEq)]
pub struct Masked {
    pub measurement: Measurement,
    pub per_facet_visible: Vec<f64>,
}

/// Measures the direction by each method asked for: exact first, then the raster (`gpu`).
pub fn run(s: &Surface, name: &str, cfg: &MaskingConfig, gpu: Option<&Gpu>) -> Result<Vec<Masked>> {
    let dir = cfg.direction;
    let b = cfg.boundary.resolved(s, name)?;
    let gpu = crate::study::raster_gpu(cfg.methods.raster, gpu)?;
    let mut out = vec![];
    // One exact measurement of the direction, for its row and the error model's calibration.
    let mut memo = crate::exact::Memo::default();
    if cfg.methods.exact {
        let (m, v) = crate::exact::measure(s, name, dir, &b)?;
        memo.insert(dir, m.clone());
        out.push(Masked {
            measurement: m,
            per_facet_visible: v.visible,
        });
    }
    if let Some(gpu) = gpu {
        // One rasterizer (one upload of the mesh) for the calibration and the measurement.
        let mut r = crate::raster::Rasterizer::of_surface(gpu, s, b.boundary)?;
        let model = match cfg.target_error {
            Some(e) => Some(crate::study::error_model::fit(
                s,
                name,
                e,
                &[dir],
                &b,
                &mut r,
                &mut memo,
            )?),
            None => None,
        };
        let res = model.as_ref().map_or(cfg.resolution, |m| m.resolution);
        let t0 = std::time::Instant::now();
        let c = r.count(dir.omega(), res)?;
        let seconds = t0.elapsed().as_secs_f64();
        let mut m = c.measurement(gpu, dir, b.mode, res, seconds);
        m.predicted_error = model.map(|m| m.predicted_error);
        let pixel = c.view.grid.pixel_area();
        out.push(Masked {
            measurement: m,
            per_facet_visible: c.counts.iter().map(|&k| k as f64 * pixel).collect(),
        });
    }
    Ok(out)
}
