//! Accuracy against resolution: raster G1 at several resolutions against the exact G1, with the
//! times of both, a power-law fit error ∝ R^−p, and the smallest resolution meeting a target.

use serde::{Deserialize, Serialize};

use crate::boundary::{BoundaryMode, Resolved};
use crate::direction::Direction;
use crate::error::{Error, Param, Result};
use crate::raster::{refine, Gpu, Rasterizer};
use crate::study::grid::directions;
use crate::study::progress::Progress;
use crate::study::provenance::RunInfo;
use crate::study::Methods;
use crate::surface::Surface;

#[derive(Debug, Clone, PartialEq)]
pub struct StudyConfig {
    pub thetas: Vec<f64>,
    pub phis: Vec<f64>,
    pub resolutions: Vec<u32>,
    pub boundary: BoundaryMode,
    pub target_error: Option<f64>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StudyRow {
    pub theta_deg: f64,
    pub phi_deg: f64,
    pub resolution: u32,
    pub g1_raster: f64,
    pub g1_exact: f64,
    pub abs_error: f64,
    /// The oracle's certified bound on G1 (bound on visible area / projected area).
    pub exact_g1_bound: f64,
    pub raster_seconds: f64,
    pub exact_seconds: f64,
}

/// The fit |ΔG1| ≈ C·R^−p through each resolution's root-mean-square error over the study's
/// directions, by least squares in log-log ([`rms_points`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StudySummary {
    pub p: Option<f64>,
    pub c: Option<f64>,
    /// Per resolution: the largest error over the study's directions and the median raster time.
    pub per_resolution: Vec<(u32, f64, f64)>,
    pub median_exact_seconds: f64,
    pub target_error: Option<f64>,
    /// The smallest resolution whose largest error meets the target (None: none does).
    pub resolution_for_target: Option<u32>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StudyRecord {
    pub info: RunInfo,
    pub summary: StudySummary,
    pub rows: Vec<StudyRow>,
}

impl StudyConfig {
    /// The checks every study gets, from the command line or a batch file: at least one
    /// resolution, none zero, and a positive finite target error.
    pub fn validate(&self) -> Result<()> {
        if self.resolutions.is_empty() || self.resolutions.contains(&0) {
            return Err(Error::param(
                Param::Resolutions,
                self.resolutions
                    .iter()
                    .map(u32::to_string)
                    .collect::<Vec<_>>()
                    .join(","),
                "give at least one resolution, each a positive number of pixels",
            ));
        }
        if let Some(e) = self.target_error {
            check_target(e)?;
        }
        Ok(())
    }
}

/// One direction's rows: the exact G1 once, then the raster's at each resolution, timed; none
/// when nothing counted faces the viewer.
pub fn direction_rows(
    s: &Surface,
    name: &str,
    r: &mut Rasterizer,
    b: &Resolved,
    d: Direction,
    resolutions: &[u32],
    exact: &mut crate::exact::Memo,
) -> Result<Vec<StudyRow>> {
    let m = exact.measure(s, name, d, b)?;
    let Some(ge) = m.g1 else {
        return Ok(Vec::new());
    };
    let mut rows = Vec::with_capacity(resolutions.len());
    for &res in resolutions {
        let t0 = std::time::Instant::now();
        let c = r.count(d.omega(), res)?;
        let secs = t0.elapsed().as_secs_f64();
        let gr = c.visible_area() / c.view.projected_area;
        rows.push(StudyRow {
            theta_deg: d.theta_deg,
            phi_deg: d.phi_deg,
            resolution: res,
            g1_raster: gr,
            g1_exact: ge,
            abs_error: (gr - ge).abs(),
            exact_g1_bound: m.g1_bound.unwrap_or(0.0),
            raster_seconds: secs,
            exact_seconds: m.seconds,
        });
    }
    Ok(rows)
}

/// Runs a resolution study, telling `progress` after each direction.
pub fn run(
    s: &Surface,
    name: &str,
    cfg: &StudyConfig,
    gpu: &Gpu,
    progress: &dyn Progress,
) -> Result<StudyRecord> {
    cfg.validate()?;
    let dirs = directions(&cfg.thetas, &cfg.phis)?;
    let b = cfg.boundary.resolved(s, name)?;
    // A coarse grid is drawn refined (`crate::raster::refine`) for the study's largest R.
    let most = cfg.resolutions.iter().copied().max().unwrap_or(1);
    let fine = refine::for_kernels(s, &b.boundary, most);
    let mut r = Rasterizer::of_surface(gpu, fine.as_ref().map_or(s, |f| &f.surface), b.boundary)?;
    progress.begin("study", dirs.len());
    let mut rows = Vec::new();
    let mut exact = crate::exact::Memo::default();
    for d in &dirs {
        rows.extend(direction_rows(
            s,
            name,
            &mut r,
            &b,
            *d,
            &cfg.resolutions,
            &mut exact,
        )?);
        progress.step();
    }
    progress.end();
    let summary = summarize(&rows, &cfg.resolutions, cfg.target_error);
    let info = RunInfo::new(
        "study",
        name,
        s,
        cfg.boundary,
        Methods::BOTH,
        &cfg.resolutions,
        Some(gpu),
    )
    .directions(cfg.thetas.clone(), cfg.phis.clone());
    Ok(StudyRecord {
        info,
        summary,
        rows,
    })
}

fn median(mut v: Vec<f64>) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// Per resolution, (ln R, ln rms) of its rows' errors, where the rms is not 0: what the power
/// law is fitted through. Fitted through every row instead, a direction that a resolution
/// happens to count exactly (|ΔG1| of 10⁻¹⁶, where its neighbours err by 10⁻⁵) weighs in
/// log-log as much as 11 decades, and on coarse grids such rows flattened the fit to R^−0.26
/// where the rms falls as R^−0.5 to R^−1.3 (`docs/design.md`, "Coarse cells: the counts that
/// wrapped").
pub fn rms_points(rows: &[StudyRow]) -> Vec<(f64, f64)> {
    let mut res: Vec<u32> = rows.iter().map(|r| r.resolution).collect();
    res.sort_unstable();
    res.dedup();
    res.into_iter()
        .filter_map(|r| {
            let errs: Vec<f64> = rows
                .iter()
                .filter(|x| x.resolution == r)
                .map(|x| x.abs_error)
                .collect();
            let rms = (errs.iter().map(|e| e * e).sum::<f64>() / errs.len() as f64).sqrt();
            (rms > 0.0).then(|| ((r as f64).ln(), rms.ln()))
        })
        .collect()
}

pub fn summarize(rows: &[StudyRow], resolutions: &[u32], target: Option<f64>) -> StudySummary {
    let (p, c) = power_law(&rms_points(rows)).unzip();
    let mut res: Vec<u32> = resolutions.to_vec();
    res.sort_unstable();
    res.dedup();
    let per_resolution: Vec<(u32, f64, f64)> = res
        .iter()
        .map(|&r| {
            let sel: Vec<&StudyRow> = rows.iter().filter(|x| x.resolution == r).collect();
            (
                r,
                sel.iter().map(|x| x.abs_error).fold(0.0, f64::max),
                median(sel.iter().map(|x| x.raster_seconds).collect()),
            )
        })
        .collect();
    let resolution_for_target = target.and_then(|e| {
        per_resolution
            .iter()
            .find(|(_, err, _)| *err <= e)
            .map(|x| x.0)
    });
    StudySummary {
        p,
        c,
        per_resolution,
        median_exact_seconds: median(rows.iter().map(|r| r.exact_seconds).collect()),
        target_error: target,
        resolution_for_target,
    }
}

/// The power law e ≈ c·R^−p through points (ln R, ln e), by least squares in log-log: (p, c);
/// `None` for fewer than two distinct resolutions.
pub fn power_law(pts: &[(f64, f64)]) -> Option<(f64, f64)> {
    line_fit(pts).map(|(slope, at_zero)| (-slope, at_zero.exp()))
}

/// The least-squares line y ≈ a + b·x through `pts`: (b, a); `None` for fewer than two
/// distinct x.
pub fn line_fit(pts: &[(f64, f64)]) -> Option<(f64, f64)> {
    if pts.len() < 2 || pts.iter().all(|q| q.0 == pts[0].0) {
        return None;
    }
    let n = pts.len() as f64;
    let (mx, my) = (
        pts.iter().map(|q| q.0).sum::<f64>() / n,
        pts.iter().map(|q| q.1).sum::<f64>() / n,
    );
    let sxy: f64 = pts.iter().map(|q| (q.0 - mx) * (q.1 - my)).sum();
    let sxx: f64 = pts.iter().map(|q| (q.0 - mx).powi(2)).sum();
    let slope = sxy / sxx;
    Some((slope, my - slope * mx))
}

/// A target error must be a positive number.
pub fn check_target(target: f64) -> Result<()> {
    if target > 0.0 && target.is_finite() {
        Ok(())
    } else {
        Err(Error::param(
            Param::TargetError,
            target,
            "must be a positive number",
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fit_recovers_a_power_law() {
        let rows: Vec<StudyRow> = [256u32, 512, 1024, 2048]
            .iter()
            .map(|&r| StudyRow {
                theta_deg: 0.0,
                phi_deg: 0.0,
                resolution: r,
                g1_raster: 0.0,
                g1_exact: 0.0,
                abs_error: 3.0 * (r as f64).powf(-1.5),
                exact_g1_bound: 0.0,
                raster_seconds: r as f64,
                exact_seconds: 1.0,
            })
            .collect();
        let s = summarize(&rows, &[256, 512, 1024, 2048], Some(1e-4));
        assert!((s.p.unwrap() - 1.5).abs() < 1e-9 && (s.c.unwrap() - 3.0).abs() < 1e-9);
        // 3·1024^-1.5 = 9.2e-5 ≤ 1e-4 < 3·512^-1.5 = 2.6e-4.
        assert_eq!(s.resolution_for_target, Some(1024));
    }

    /// A direction counted exactly at one resolution (an error of 10⁻¹⁶ among errors of
    /// 10⁻⁵) leaves the fit as it was; fitted through every row, it took p from 1.5 to 2.4.
    #[test]
    fn a_row_counted_exactly_does_not_bend_the_fit() {
        let row = |r: u32, k: usize| StudyRow {
            theta_deg: k as f64,
            phi_deg: 0.0,
            resolution: r,
            g1_raster: 0.0,
            g1_exact: 0.0,
            // Errors about the rms 3·R^-1.5, of either size.
            abs_error: if k == 0 && r == 4096 {
                1e-16
            } else {
                3.0 * (r as f64).powf(-1.5) * [0.5, 1.2, 1.2][k % 3]
            },
            exact_g1_bound: 0.0,
            raster_seconds: 1.0,
            exact_seconds: 1.0,
        };
        let res = [256u32, 512, 1024, 2048, 4096];
        let rows: Vec<StudyRow> = res
            .iter()
            .flat_map(|&r| (0..6).map(move |k| row(r, k)))
            .collect();
        let p = summarize(&rows, &res, None).p.unwrap();
        assert!((p - 1.5).abs() < 0.05, "p {p}");
        let every_row: Vec<(f64, f64)> = rows
            .iter()
            .map(|r| ((r.resolution as f64).ln(), r.abs_error.ln()))
            .collect();
        let bent = power_law(&every_row).unwrap().0;
        assert!(bent > 2.0, "through every row: p {bent}");
    }
}
