//! A sweep: G1 over a grid of directions with the chosen methods, and the Smith predictions.

use crate::raster::estimate::{of_pair, MOVED_BY};
use serde::{Deserialize, Serialize};

use crate::boundary::BoundaryMode;
use crate::direction::Direction;
use crate::error::{Error, Param, Result};
use crate::raster::{refine, Gpu, Rasterizer};
use crate::study::error_model::{auto_needs_target, fit, ErrorModel, MethodChoice};
use crate::study::grid::{directions, Shard};
use crate::study::model::{Distribution, ModelSet};
use crate::study::progress::Progress;
use crate::study::provenance::RunInfo;
use crate::study::smith::{MeshSlopes, SmithG1};
use crate::study::{Method, Methods};
use crate::surface::Surface;

/// What a sweep is asked to do.
#[derive(Debug, Clone, PartialEq)]
pub struct SweepConfig {
    pub thetas: Vec<f64>,
    pub phis: Vec<f64>,
    pub methods: Methods,
    /// The raster's resolution, or with `target_error` the one its measured error model picks.
    pub resolution: u32,
    pub target_error: Option<f64>,
    pub boundary: BoundaryMode,
    pub shard: Shard,
    /// Fitted models to predict with instead of the moment-matched Beckmann and GGX.
    pub models: Option<ModelSet>,
    /// `--method auto`: measure each direction by whichever method the target error's
    /// calibration predicts faster ([`MethodChoice`]); `methods` is then ignored.
    pub auto: bool,
    /// Each raster row's error estimated a posteriori too ([`crate::raster::estimate`]):
    /// every direction counted a second time. Under a target error it is so anyway where the
    /// run has no exact rows.
    pub estimate: bool,
}

/// One direction measured by one method, with the Smith predictions for that direction.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SweepRow {
    /// Index of the direction in the sweep's φ-major grid.
    pub direction: usize,
    pub theta_deg: f64,
    pub phi_deg: f64,
    pub method: Method,
    pub g1: Option<f64>,
    pub visible_area: f64,
    pub projected_area: f64,
    pub error_bound: Option<f64>,
    pub resolution: Option<u32>,
    /// Raster with a target error: the error the measured model predicts at this resolution.
    #[serde(default)]
    pub predicted_error: Option<f64>,
    /// Raster, where the run measures the direction exactly too: |G1 raster − G1 exact|, the
    /// row's own error (a posteriori), beside the predicted one.
    #[serde(default)]
    pub measured_error: Option<f64>,
    /// Raster with `--estimate`: the error estimated from a second count with the pixel grid
    /// moved by half a pixel ([`crate::raster::estimate`]); an estimate, not a bound.
    #[serde(default)]
    pub estimated_error: Option<f64>,
    pub seconds: f64,
    pub smith_mesh: f64,
    pub smith_beckmann: f64,
    pub smith_ggx: f64,
    pub smith_alpha: f64,
    /// With `--models FIT.json`: the fitted Beckmann's and GGX's G1.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fit_beckmann: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fit_ggx: Option<f64>,
}

/// A sweep's parameters and rows (one shard's, or all of them).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SweepRecord {
    pub info: RunInfo,
    /// The shard this record holds, or `None` for a whole sweep.
    pub shard: Option<Shard>,
    /// With a target error: the measured error model and the resolution it chose.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub error_model: Option<ErrorModel>,
    /// Where the Beckmann and GGX columns' models come from when they are fitted ones.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub models: Option<ModelSet>,
    /// With `--method auto`: the method chosen and why.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub method_choice: Option<MethodChoice>,
    pub rows: Vec<SweepRow>,
}

/// The raster's directions a batch ([`Rasterizer::count_totals`]: those drawn in strips go to
/// the GPU in one submission). Progress is told per batch, so a batch stays short.
pub const DIRECTIONS_A_BATCH: usize = 8;

/// Runs a sweep (its shard of directions; `gpu` for the raster), telling `progress` after
/// each direction (the raster's in batches of [`DIRECTIONS_A_BATCH`]).
pub fn run(
    s: &Surface,
    name: &str,
    cfg: &SweepConfig,
    gpu: Option<&Gpu>,
    progress: &dyn Progress,
) -> Result<SweepRecord> {
    let dirs = directions(&cfg.thetas, &cfg.phis)?;
    let b = cfg.boundary.resolved(s, name)?;
    if cfg.auto && cfg.target_error.is_none() {
        return Err(auto_needs_target());
    }
    let gpu = crate::study::raster_gpu(cfg.methods.raster || cfg.auto, gpu)?;
    // A coarse grid is drawn refined (`crate::raster::refine`), for the resolution given or
    // the largest a target error's calibration reaches.
    let most = cfg.target_error.map_or(cfg.resolution, |_| 4096);
    let fine = gpu.and_then(|_| refine::for_kernels(s, &b.boundary, most));
    let mesh = fine.as_ref().map_or(s, |f| &f.surface);
    let mut raster = match gpu {
        Some(g) => Some(Rasterizer::of_surface(g, mesh, b.boundary)?),
        None => None,
    };
    // Exact G1 per direction, shared by the error model's calibration and the exact rows.
    let mut exact = crate::exact::Memo::default();
    let model = match (cfg.target_error, raster.as_mut()) {
        (Some(e), Some(r)) => Some(fit(s, name, e, &dirs, &b, r, &mut exact)?),
        (Some(_), None) => {
            return Err(Error::param(
                Param::TargetError,
                "",
                "picks the raster's resolution; the run has no raster method",
            ))
        }
        _ => None,
    };
    // A raster row that no exact row vouches for carries its estimate under a target error.
    let method_choice = model
        .as_ref()
        .filter(|_| cfg.auto)
        .map(|m| MethodChoice::of(m, 2));
    let methods = match method_choice {
        Some(c) => Methods::only(c.chosen),
        None => cfg.methods,
    };
    if !methods.raster {
        raster = None;
    }
    let gpu = gpu.filter(|_| methods.raster);
    // Under a target error, raster rows that no exact row vouches for are estimated a
    // posteriori, and measured again finer where the estimate exceeds the target: the model
    // alone missed 1e-4 on coarse grids, on the grid's axes (`docs/design.md`, "An
    // a-posteriori estimate for raster-only rows").
    let estimate = cfg.estimate || (cfg.target_error.is_some() && !methods.exact);
    let resolution = model.as_ref().map_or(cfg.resolution, |m| m.resolution);
    let predicted = model.as_ref().map(|m| m.predicted_error);
    let counted = crate::boundary::counted_facets(s, &b.boundary);
    let slopes = MeshSlopes::new(s, &counted);
    let mine: Vec<(usize, Direction)> = dirs
        .iter()
        .copied()
        .enumerate()
        .filter(|(k, _)| cfg.shard.takes(*k))
        .collect();
    let smith = SmithG1::all(&slopes, &mine.iter().map(|m| m.1).collect::<Vec<_>>());
    let fitted = |m: Distribution, d: Direction| {
        cfg.models
            .as_ref()
            .and_then(|s| s.get(m))
            .map(|r| m.g1(r, d))
    };
    progress.begin("sweep", mine.len());
    let mut rows = Vec::new();
    for (batch, smith) in mine
        .chunks(DIRECTIONS_A_BATCH)
        .zip(smith.chunks(DIRECTIONS_A_BATCH))
    {
        let omegas: Vec<[f64; 3]> = batch.iter().map(|(_, d)| d.omega()).collect();
        let totals = match raster.as_mut() {
            Some(r) => r.count_totals(&omegas, resolution)?,
            None => vec![],
        };
        // The same directions with the pixel grid moved, for the a-posteriori estimate.
        let moved = match raster.as_mut().filter(|_| estimate) {
            Some(r) => r.with_grid_moved(MOVED_BY, |r| r.count_totals(&omegas, resolution))?,
            None => vec![],
        };
        for (j, (&(k, d), sm)) in batch.iter().zip(smith).enumerate() {
            let fits = [
                fitted(Distribution::Beckmann, d),
                fitted(Distribution::Ggx, d),
            ];
            let mut exact_g1 = None;
            if methods.exact {
                let m = exact.measure(s, name, d, &b)?;
                exact_g1 = m.g1;
                rows.push(sweep_row(k, m, sm, fits, predicted));
            }
            if let (Some(t), Some(g)) = (totals.get(j), gpu) {
                let m = t.measurement(g, d, cfg.boundary, resolution);
                let mut row = sweep_row(k, m, sm, fits, predicted);
                row.measured_error = row.g1.zip(exact_g1).map(|(r, e)| (r - e).abs());
                if let Some(t) = moved.get(j) {
                    row.estimated_error = t.g1().zip(row.g1).map(|(m, g)| of_pair(g, m));
                    row.seconds += t.seconds;
                }
                if let (Some(target), Some(r)) = (cfg.target_error, raster.as_mut()) {
                    refine(&mut row, exact_g1, target, r, g, &b)?;
                }
                rows.push(row);
            }
            progress.step();
        }
    }
    progress.end();
    let info = RunInfo::new("sweep", name, s, cfg.boundary, methods, &[resolution], gpu)
        .directions(cfg.thetas.clone(), cfg.phis.clone());
    Ok(SweepRecord {
        info,
        shard: (cfg.shard != Shard::WHOLE).then_some(cfg.shard),
        error_model: model,
        models: cfg.models.clone(),
        method_choice,
        rows,
    })
}

/// The finest resolution a raster row is measured again at to meet a target error.
pub const MOST_REFINED: u32 = 16384;

/// Whether a raster row's own error exceeds the target: its error against exact where the
/// run measures its direction exactly too, else its a-posteriori estimate where it has one.
fn over_target(row: &SweepRow, target: f64) -> bool {
    match (row.measured_error, row.estimated_error) {
        (Some(m), _) => m > target,
        (None, Some(e)) => e > target,
        (None, None) => false,
    }
}

/// A raster row whose own error, known because the run measures its direction exactly too,
/// or estimated a posteriori (`--estimate`), exceeds the target: measured again at
/// half-octave steps of resolution until its error meets the target (or at
/// [`MOST_REFINED`]), so that the target the run promises is kept row by row rather than
/// only predicted. The row then reports the resolution it was measured at, its own error,
/// no predicted one, and the seconds of every measurement it took.
fn refine(
    row: &mut SweepRow,
    exact_g1: Option<f64>,
    target: f64,
    r: &mut Rasterizer,
    gpu: &Gpu,
    b: &crate::boundary::Resolved,
) -> Result<()> {
    let Some(mut res) = row.resolution else {
        return Ok(());
    };
    let d = Direction::new(row.theta_deg, row.phi_deg)?;
    while over_target(row, target) && res < MOST_REFINED {
        res = ((res as f64 * std::f64::consts::SQRT_2).round() as u32).min(MOST_REFINED);
        let m = crate::raster::measure_with(r, gpu, d, b, res)?;
        row.g1 = m.g1;
        row.visible_area = m.visible_area;
        row.resolution = Some(res);
        row.predicted_error = None;
        row.measured_error = m.g1.zip(exact_g1).map(|(g, e)| (g - e).abs());
        if row.estimated_error.is_some() {
            let t0 = std::time::Instant::now();
            row.estimated_error = crate::raster::estimate_with(r, d, res, m.g1)?;
            row.seconds += t0.elapsed().as_secs_f64();
        }
        row.seconds += m.seconds;
    }
    Ok(())
}

/// A sweep's row: one method's measurement of direction `k`, with Smith's predictions there,
/// the fitted Beckmann's and GGX's (`fits`), and for the raster the error its model predicts.
fn sweep_row(
    k: usize,
    m: crate::measurement::Measurement,
    sm: &SmithG1,
    fits: [Option<f64>; 2],
    predicted: Option<f64>,
) -> SweepRow {
    SweepRow {
        direction: k,
        theta_deg: m.theta_deg,
        phi_deg: m.phi_deg,
        method: m.method,
        g1: m.g1,
        visible_area: m.visible_area,
        projected_area: m.projected_area,
        error_bound: m.error_bound,
        resolution: m.resolution,
        predicted_error: m.resolution.and(predicted),
        measured_error: None,
        estimated_error: m.estimated_error,
        seconds: m.seconds,
        smith_mesh: sm.mesh,
        smith_beckmann: sm.beckmann,
        smith_ggx: sm.ggx,
        smith_alpha: sm.alpha,
        fit_beckmann: fits[0],
        fit_ggx: fits[1],
    }
}

/// Joins shard records into the record of the whole sweep; refuses shards of different runs,
/// missing or repeated shards.
pub fn merge(mut shards: Vec<SweepRecord>) -> Result<SweepRecord> {
    if shards.is_empty() {
        return Err(Error::new("merge", "no shard files to merge"));
    }
    shards.sort_by_key(|r| r.shard.map(|s| s.index));
    let first = shards[0].clone();
    let count = first
        .shard
        .map(|s| s.count)
        .ok_or_else(|| Error::new("merge", "the first file is not a shard"))?;
    if shards
        .iter()
        .any(|r| r.shard.map(|s| s.count) != Some(count))
    {
        return Err(Error::new(
            "merge",
            "the shard files are of different splits (I/N with different N)",
        ));
    }
    let missing: Vec<String> = (0..count)
        .filter(|i| !shards.iter().any(|r| r.shard.map(|s| s.index) == Some(*i)))
        .map(|i| i.to_string())
        .collect();
    if !missing.is_empty() {
        return Err(Error::new(
            "merge",
            format!(
                "{} of {count} shards present; missing shard {} (resubmit them, e.g. SHARDS={count} sbatch --array={})",
                count - missing.len(),
                missing.join(", "),
                missing.join(",")
            ),
        ));
    }
    if shards.len() != count {
        return Err(Error::new(
            "merge",
            format!(
                "{} shard files for {count} shards: one is repeated",
                shards.len()
            ),
        ));
    }
    let mut rows = Vec::new();
    for (i, r) in shards.into_iter().enumerate() {
        if r.shard != Some(Shard { index: i, count }) {
            return Err(Error::new(
                "merge",
                format!("shard {i}/{count} is missing or repeated"),
            ));
        }
        let (a, b) = (comparable(&r.info), comparable(&first.info));
        if a != b {
            return Err(Error::new(
                "merge",
                format!("shard {i}/{count} comes from a different run"),
            ));
        }
        rows.extend(r.rows);
    }
    rows.sort_by(|a, b| a.direction.cmp(&b.direction).then(a.method.cmp(&b.method)));
    Ok(SweepRecord {
        info: first.info,
        shard: None,
        error_model: first.error_model,
        models: first.models,
        method_choice: first.method_choice,
        rows,
    })
}

/// The parameters that must agree between shards (a run's adapter may differ per machine).
fn comparable(i: &RunInfo) -> RunInfo {
    RunInfo {
        adapter: None,
        ..i.clone()
    }
}
