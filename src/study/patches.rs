//! Patches: the counted region split into K × L windows of equal area, each measured as a
//! `--window` is (its facets counted, every facet occluding), then compared. They say how much
//! G1, and α fitted to it, changes from one part of a surface to the next, which a fit's
//! standard errors (how well one curve pins α down) do not.
//!
//! A patch counts the facets whose xy centroid lies in its half-open rectangle, so the patches
//! partition the counted facets, and since every facet occludes in each, a facet's visible
//! area is the same in its patch as in the whole run: one measurement per direction serves all
//! patches, its per-facet areas summed by patch. For the exact method that is the oracle's
//! per-facet result; for the raster, its per-facet pixel counts.
//!
//! Spread across patches: the mean, the standard deviation (n − 1), the standard error of the
//! mean (sd/√n) and a percentile bootstrap 95 % interval of the mean (patches resampled with
//! replacement, [`RESAMPLES`] times, a fixed seed so that a run repeats).

use rand::{Rng, SeedableRng};
use serde::{Deserialize, Serialize};

pub use crate::boundary::partition::{Layout, Patches};
use crate::boundary::Resolved;
use crate::direction::Direction;
use crate::error::{Error, Result};
use crate::method::Method;
use crate::raster::Gpu;
use crate::study::progress::Progress;
use crate::surface::Surface;
use facetvis_oracle::Neumaier;

/// One direction measured over every patch.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PatchDirection {
    pub theta_deg: f64,
    pub phi_deg: f64,
    /// Per patch: Σ visible and Σ projected area of its counted front-facing facets.
    pub visible: Vec<f64>,
    pub projected: Vec<f64>,
    /// Per patch, the exact method's certified bound on its G1: the whole run's bounds on the
    /// visible and projected areas (sums of non-negative per-facet terms and of terms for the
    /// whole, so they cover any part of it) over the patch's areas. `None` for the raster,
    /// whose predicted error is the whole's, not a patch's.
    pub g1_bound: Vec<Option<f64>>,
    /// The whole run's projected area, against which the patches' sum is checked: the
    /// oracle's, or for the raster its per-facet areas summed over every counted facet.
    pub whole_projected: f64,
    /// The whole run's G1 (the oracle's totals; for the raster Σ pixels over Σ projected).
    pub whole_g1: f64,
    pub seconds: f64,
}

impl PatchDirection {
    /// Per patch, G1 (`None` where nothing it counts faces the viewer).
    pub fn g1(&self) -> Vec<Option<f64>> {
        self.visible
            .iter()
            .zip(&self.projected)
            .map(|(v, p)| (*p > 0.0).then(|| v / p))
            .collect()
    }

    /// |Σ patches' projected area − the whole's| / the whole's: the partition's invariant.
    pub fn partition_error(&self) -> f64 {
        let sum: f64 = self.projected.iter().sum();
        if self.whole_projected > 0.0 {
            (sum - self.whole_projected).abs() / self.whole_projected
        } else {
            sum.abs()
        }
    }
}

/// The most a patch sum may differ from the whole's, relative, before a run is refused: the
/// patches partition the counted facets, so only rounding separates them.
pub const PARTITION_TOLERANCE: f64 = 1e-12;

/// Measures `dirs` once each over the whole counted region with `method` (`gpu` and
/// `resolution` for the raster) and sums the per-facet areas by patch.
#[allow(clippy::too_many_arguments)]
pub fn measure(
    s: &Surface,
    name: &str,
    dirs: &[Direction],
    b: &Resolved,
    layout: &Layout,
    method: Method,
    raster: Option<(&Gpu, u32)>,
    progress: &dyn Progress,
) -> Result<Vec<PatchDirection>> {
    let mut all = measure_layouts(s, name, dirs, b, &[layout], method, raster, progress)?;
    Ok(all.remove(0))
}

/// As [`measure`], summing each direction's one measurement by every layout in `layouts`
/// (per layout, per direction).
#[allow(clippy::too_many_arguments)]
pub fn measure_layouts(
    s: &Surface,
    name: &str,
    dirs: &[Direction],
    b: &Resolved,
    layouts: &[&Layout],
    method: Method,
    raster: Option<(&Gpu, u32)>,
    progress: &dyn Progress,
) -> Result<Vec<Vec<PatchDirection>>> {
    let raster = match (method, raster) {
        (Method::Raster, Some(r)) => Some(r),
        (Method::Raster, None) => return Err(Error::device(name, "the raster needs a GPU")),
        _ => None,
    };
    // The raster counts the grid refined for the kernels where a sweep would refine it, and
    // sums the counts back to the surface's own facets.
    let refined =
        raster.and_then(|(_, res)| crate::raster::refine::for_kernels(s, &b.boundary, res));
    let mesh = refined.as_ref().map_or(s, |r| &r.surface);
    let mut rasterizer = match raster {
        Some((gpu, _)) => Some(crate::raster::Rasterizer::of_surface(
            gpu, mesh, b.boundary,
        )?),
        None => None,
    };
    let counted = crate::boundary::counted_facets(s, &b.boundary);
    progress.begin("patches", dirs.len());
    let mut out = vec![Vec::with_capacity(dirs.len()); layouts.len()];
    for &d in dirs {
        let t0 = std::time::Instant::now();
        let (visible, projected, whole, bounds, whole_g1) = match (rasterizer.as_mut(), raster) {
            (Some(r), Some((_, res))) => {
                let c = r.count(d.omega(), res)?;
                let pixel = c.view.grid.pixel_area();
                let counts = match refined.as_ref() {
                    Some(f) => f.parent_counts(&c.counts),
                    None => c.counts.clone(),
                };
                let visible: Vec<f64> = counts.iter().map(|&n| f64::from(n) * pixel).collect();
                let projected = crate::study::normals::projected_areas(s, d.omega(), &counted);
                // The view's projected area is summed from the screen's projections, a
                // formula apart from these: the partition is checked against the same
                // per-facet areas summed over every counted facet.
                let whole = projected.iter().fold(Neumaier::default(), |mut n, &v| {
                    n.add(v);
                    n
                });
                let g1 = c.total(0.0).g1().unwrap_or(f64::NAN);
                (visible, projected, whole.sum(), None, g1)
            }
            _ => {
                let (_, v) = crate::exact::measure(s, name, d, b)?;
                let e = (v.error_bound, v.projected_error_bound);
                let g1 = v.g1().ok_or_else(|| no_area(name, d))?;
                (v.visible, v.projected, v.projected_area, Some(e), g1)
            }
        };
        for (layout, out) in layouts.iter().zip(out.iter_mut()) {
            let (vs, ps) = (layout.sum(&visible), layout.sum(&projected));
            let g1_bound = vs
                .iter()
                .zip(&ps)
                .map(|(&v, &a)| {
                    let (ev, ea) = bounds?;
                    // Rounding of the patch's own sum, as the oracle allows for the whole's.
                    let ea = ea + 8.0 * f64::EPSILON * a;
                    (a > ea).then(|| ((ev + (v / a) * ea) / (a - ea)) * (1.0 + 4.0 * f64::EPSILON))
                })
                .collect();
            let row = PatchDirection {
                theta_deg: d.theta_deg,
                phi_deg: d.phi_deg,
                visible: vs,
                projected: ps,
                g1_bound,
                whole_projected: whole,
                whole_g1,
                seconds: t0.elapsed().as_secs_f64(),
            };
            let e = row.partition_error();
            if e.is_nan() || e > PARTITION_TOLERANCE {
                return Err(Error::new(
                    name,
                    format!(
                        "the patches' projected areas sum to the whole's only within {e:.1e} from \
                         θ = {}°, φ = {}°: not a partition (a facet counted twice or lost)",
                        d.theta_deg, d.phi_deg
                    ),
                ));
            }
            out.push(row);
        }
        progress.step();
    }
    progress.end();
    Ok(out)
}

/// Nothing counted faces the viewer: G1 is undefined, so the direction cannot be a target.
fn no_area(name: &str, d: Direction) -> Error {
    Error::new(
        name,
        format!(
            "no front-facing area from θ = {}°, φ = {}°: G1 is undefined there",
            d.theta_deg, d.phi_deg
        ),
    )
}

/// One direction's G1 across the patches.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct G1Spread {
    pub theta_deg: f64,
    pub phi_deg: f64,
    pub whole: f64,
    #[serde(flatten)]
    pub spread: Spread,
    /// The largest of the patches' certified bounds on their G1 (exact only).
    pub bound: Option<f64>,
}

/// Per direction measured over patches, G1's spread across them beside the whole's.
pub fn g1_spreads(measured: &[PatchDirection]) -> Vec<G1Spread> {
    measured
        .iter()
        .map(|m| {
            let values: Vec<f64> = m.g1().into_iter().flatten().collect();
            G1Spread {
                theta_deg: m.theta_deg,
                phi_deg: m.phi_deg,
                whole: m.whole_g1,
                spread: Spread::of(&values),
                bound: m
                    .g1_bound
                    .iter()
                    .copied()
                    .collect::<Option<Vec<f64>>>()
                    .map(|b| b.into_iter().fold(0.0, f64::max)),
            }
        })
        .collect()
}

/// G1 over K × L patches from a set of directions, by one method: what `masking` and `sweep`
/// report with patches.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PatchG1 {
    pub patches: Patches,
    pub method: Method,
    /// The raster's resolution.
    pub resolution: Option<u32>,
    /// Per patch (i + K·j): its rectangle and counted facets.
    pub x: Vec<[f64; 2]>,
    pub y: Vec<[f64; 2]>,
    pub facets: Vec<usize>,
    /// Per direction, each patch's G1 and certified bound (exact).
    pub directions: Vec<PatchG1Row>,
    pub partition_error: f64,
}

/// One direction's G1 per patch and its spread.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PatchG1Row {
    pub g1: Vec<Option<f64>>,
    pub g1_bound: Vec<Option<f64>>,
    #[serde(flatten)]
    pub spread: G1Spread,
}

/// Measures `dirs` over the patches `layout` lays on `s` by `method` and reports G1 per patch and its
/// spread per direction.
#[allow(clippy::too_many_arguments)]
pub fn g1_over_patches(
    s: &Surface,
    name: &str,
    dirs: &[Direction],
    b: &Resolved,
    layout: &Layout,
    method: Method,
    raster: Option<(&Gpu, u32)>,
    progress: &dyn Progress,
) -> Result<PatchG1> {
    let patches = layout.patches;
    let measured = measure(s, name, dirs, b, layout, method, raster, progress)?;
    let spreads = g1_spreads(&measured);
    let rects: Vec<_> = (0..patches.count()).map(|k| layout.rect(k)).collect();
    Ok(PatchG1 {
        patches,
        method,
        resolution: raster.map(|r| r.1).filter(|_| method == Method::Raster),
        x: rects.iter().map(|r| r.1).collect(),
        y: rects.iter().map(|r| r.2).collect(),
        facets: layout.facets.clone(),
        partition_error: measured
            .iter()
            .map(PatchDirection::partition_error)
            .fold(0.0, f64::max),
        directions: measured
            .iter()
            .zip(spreads)
            .map(|(m, spread)| PatchG1Row {
                g1: m.g1(),
                g1_bound: m.g1_bound.clone(),
                spread,
            })
            .collect(),
    })
}

/// The resamples of a bootstrap interval.
pub const RESAMPLES: usize = 2000;

/// A value's spread across patches.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Spread {
    pub n: usize,
    pub mean: f64,
    /// Standard deviation across patches (n − 1 in the denominator).
    pub sd: f64,
    /// Standard error of the mean, sd/√n.
    pub sem: f64,
    /// Percentile bootstrap 95 % interval of the mean.
    pub ci95: [f64; 2],
}

impl Spread {
    /// The spread of `values` (at least two).
    pub fn of(values: &[f64]) -> Spread {
        let n = values.len();
        let mean = values.iter().sum::<f64>() / n as f64;
        let var = values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n.max(2) - 1) as f64;
        let sd = var.sqrt();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(0x5eed);
        let mut means: Vec<f64> = (0..RESAMPLES)
            .map(|_| (0..n).map(|_| values[rng.random_range(0..n)]).sum::<f64>() / n as f64)
            .collect();
        means.sort_by(f64::total_cmp);
        let at = |q: f64| means[((q * (RESAMPLES - 1) as f64).round() as usize).min(RESAMPLES - 1)];
        Spread {
            n,
            mean,
            sd,
            sem: sd / (n as f64).sqrt(),
            ci95: [at(0.025), at(0.975)],
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spread_of_known_values() {
        let s = Spread::of(&[1.0, 2.0, 3.0, 4.0]);
        assert_eq!(s.mean, 2.5);
        assert!((s.sd - (5.0f64 / 3.0).sqrt()).abs() < 1e-15);
        assert!((s.sem - s.sd / 2.0).abs() < 1e-15);
        assert!(s.ci95[0] >= 1.0 && s.ci95[0] < 2.5 && s.ci95[1] > 2.5 && s.ci95[1] <= 4.0);
    }
}
