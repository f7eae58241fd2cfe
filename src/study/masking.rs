//! One direction measured by the methods asked for, as `masking` measures it and the Python
//! package's `Surface.g1` does: the exact measurement once (it also calibrates the raster's
//! error model under a target error), the raster's at the resolution given or at the one the
//! target error picks, each with its per-facet visible areas.

use crate::boundary::BoundaryMode;
use crate::direction::Direction;
use crate::error::Result;
use crate::measurement::Measurement;
use crate::raster::Gpu;
use crate::study::error_model::{auto_needs_target, MethodChoice};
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
    /// The raster's error estimated a posteriori too ([`crate::raster::estimate`]): the
    /// direction counted a second time.
    pub estimate: bool,
}

/// One method's measurement, with each facet's visible area (0 for facets not counted).
#[derive(Debug, Clone, PartialEq)]
pub struct Masked {
    pub measurement: Measurement,
    pub per_facet_visible: Vec<f64>,
}

/// Measures the direction by each method asked for (with `auto`, by the one the target
/// error's calibration predicts faster): exact first, then the raster (`gpu`). The exact
/// measurement and the rasterizer (one upload of the mesh) serve the calibration too.
pub fn run(s: &Surface, name: &str, cfg: &MaskingConfig, gpu: Option<&Gpu>) -> Result<Vec<Masked>> {
    let dir = cfg.direction;
    if cfg.auto && cfg.target_error.is_none() {
        return Err(auto_needs_target());
    }
    let b = cfg.boundary.resolved(s, name)?;
    let gpu = crate::study::raster_gpu(cfg.methods.raster || cfg.auto, gpu)?;
    let mut memo = crate::exact::Memo::default();
    // Measured where it is asked for, and under `auto` anyway: the calibration measures it.
    let exact = if cfg.methods.exact || cfg.auto {
        let (m, v) = crate::exact::measure(s, name, dir, &b)?;
        memo.insert(dir, m.clone());
        Some(Masked {
            measurement: m,
            per_facet_visible: v.visible,
        })
    } else {
        None
    };
    // A coarse grid is drawn refined (`crate::raster::refine`), for the resolution given or
    // the largest a target error's calibration reaches; its counts are summed per facet.
    let most = cfg.target_error.map_or(cfg.resolution, |_| 4096);
    let fine = gpu.and_then(|_| crate::raster::refine::for_kernels(s, &b.boundary, most));
    let mesh = fine.as_ref().map_or(s, |f| &f.surface);
    let mut raster = match gpu {
        Some(g) => Some((
            g,
            crate::raster::Rasterizer::of_surface(g, mesh, b.boundary)?,
        )),
        None => None,
    };
    let model = match (cfg.target_error, raster.as_mut()) {
        (Some(e), Some((_, r))) => Some(crate::study::error_model::fit(
            s,
            name,
            e,
            &[dir],
            &b,
            r,
            &mut memo,
        )?),
        _ => None,
    };
    let methods = match model.as_ref().filter(|_| cfg.auto) {
        Some(m) => Methods::only(MethodChoice::of(m, 1 + u32::from(cfg.estimate)).chosen),
        None => cfg.methods,
    };
    let mut out: Vec<Masked> = exact.filter(|_| methods.exact).into_iter().collect();
    if let (true, Some((g, r))) = (methods.raster, raster.as_mut()) {
        let res = model.as_ref().map_or(cfg.resolution, |m| m.resolution);
        let t0 = std::time::Instant::now();
        let c = r.count(dir.omega(), res)?;
        let seconds = t0.elapsed().as_secs_f64();
        let mut m = c.measurement(g, dir, b.mode, res, seconds);
        m.predicted_error = model.map(|m| m.predicted_error);
        if cfg.estimate {
            let t0 = std::time::Instant::now();
            m.estimated_error = crate::raster::estimate_with(r, dir, res, m.g1)?;
            m.seconds += t0.elapsed().as_secs_f64();
        }
        let pixel = c.view.grid.pixel_area();
        let counts = match &fine {
            Some(f) => {
                m.counted_facets = f.parent_facets(m.counted_facets);
                f.parent_counts(&c.counts)
            }
            None => c.counts,
        };
        out.push(Masked {
            measurement: m,
            per_facet_visible: counts.iter().map(|&k| k as f64 * pixel).collect(),
        });
    }
    Ok(out)
}
