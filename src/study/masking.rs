//! One direction measured by the methods asked for, as `masking` measures it and the Python
//! package's `Surface.g1` does: the exact measurement once (it also calibrates the raster's
//! error model under a target error), the raster's at the resolution given or at the one the
//! target error picks, each with its per-facet visible areas.

use crate::boundary::BoundaryMode;
use crate::direction::Direction;
use crate::error::Result;
use crate::measurement::Measurement;
use crate::raster::Gpu;
use crate::study::sweep::MethodChoice;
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
    /// `--method auto`: measure by whichever method the target error's calibration predicts
    /// faster (`methods` is then ignored).
    pub auto: bool,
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
    if cfg.auto {
        return auto(s, name, cfg, gpu);
    }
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

/// `--method auto`: the target error's calibration on the direction, then the direction
/// measured by whichever method it predicts faster ([`MethodChoice`]), as that method alone.
fn auto(s: &Surface, name: &str, cfg: &MaskingConfig, gpu: Option<&Gpu>) -> Result<Vec<Masked>> {
    let Some(target) = cfg.target_error else {
        return Err(crate::error::Error::param(
            crate::error::Param::Method,
            "auto",
            "chooses the faster method for a target error: give one",
        ));
    };
    let b = cfg.boundary.resolved(s, name)?;
    let g = crate::study::raster_gpu(true, gpu)?.expect("asked for");
    let model = {
        let mut r = crate::raster::Rasterizer::of_surface(g, s, b.boundary)?;
        let mut memo = crate::exact::Memo::default();
        let dirs = [cfg.direction];
        crate::study::error_model::fit(s, name, target, &dirs, &b, &mut r, &mut memo)?
    };
    let choice = MethodChoice::of(&model);
    let one = MaskingConfig {
        methods: Methods::only(choice.chosen),
        auto: false,
        ..*cfg
    };
    run(s, name, &one, Some(g))
}
