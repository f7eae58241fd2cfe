//! The representative area: is the field of view large enough? G1 at a few (grazing)
//! directions measured over windows of several sizes, each size tiling the counted region in
//! K × K patches ([`crate::study::patches`]) of area fraction 1/K²; the spread across the
//! windows of one size says how much G1 a window of that size leaves to chance. The smallest
//! size whose spread (the largest standard deviation over the directions) is at most the
//! tolerance is the representative area; where none is, the answer is that the scan is too
//! small for the tolerance, not a number.
//!
//! Exact only: one oracle measurement per direction serves every size (each facet's visible
//! area does not depend on which facets are counted, as every facet occludes).

use serde::{Deserialize, Serialize};

use crate::direction::Direction;
use crate::error::{Error, Param, Result};
use crate::study::patches::{Layout, Patches, Spread};
use crate::study::progress::Progress;
use crate::surface::Surface;

/// Window sizes as fractions of the counted region: each 1/K² (a fraction f is taken as
/// K = round(1/√f)), the largest 1 (the whole, one window, no spread).
pub fn parse_areas(s: &str) -> Result<Vec<usize>> {
    let bad = |why: &str| Error::param(Param::Areas, s, why);
    let mut ks: Vec<usize> = s
        .split(',')
        .map(|t| {
            let t = t.trim();
            let f = match t.split_once('/') {
                Some((a, b)) => a
                    .trim()
                    .parse::<f64>()
                    .ok()
                    .zip(b.trim().parse::<f64>().ok())
                    .map(|(a, b)| a / b),
                None => t.parse::<f64>().ok(),
            };
            f.filter(|f| *f > 0.0 && *f <= 1.0)
                .map(|f| (1.0 / f.sqrt()).round() as usize)
        })
        .collect::<Option<Vec<usize>>>()
        .ok_or_else(|| bad("expected fractions in (0, 1], as 1/16,1/4,1"))?;
    ks.sort_unstable_by(|a, b| b.cmp(a));
    ks.dedup();
    if ks.iter().all(|&k| k == 1) {
        return Err(bad(
            "give at least one fraction below 1: one window has no spread",
        ));
    }
    Ok(ks)
}

/// One window size's spread of G1 per direction.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct AreaRow {
    /// K: the windows are K × K, each of area fraction 1/K².
    pub k: usize,
    pub fraction: f64,
    /// Per direction, G1's spread across the windows that have one (`None` for the whole, one
    /// window, or where fewer than two windows have a G1).
    pub spread: Vec<Option<Spread>>,
    /// Per direction, the whole's G1.
    pub whole: Vec<f64>,
    /// The largest standard deviation over the directions.
    pub worst_sd: Option<f64>,
}

/// The study: each size's spread and the smallest size within the tolerance.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct AreaRecord {
    pub directions: Vec<Direction>,
    pub rows: Vec<AreaRow>,
    pub tolerance: f64,
    /// The smallest area fraction whose largest sd is at most the tolerance; `None` where no
    /// size below the whole is.
    pub representative: Option<f64>,
    /// The certified bound on each window's G1, the largest over windows and directions.
    pub largest_bound: f64,
}

/// A tolerance on G1's standard deviation must be positive and finite.
pub fn check_tolerance(tolerance: f64) -> Result<()> {
    if tolerance > 0.0 && tolerance.is_finite() {
        return Ok(());
    }
    Err(Error::param(
        Param::Tolerance,
        tolerance,
        "the tolerance on G1's standard deviation must be positive",
    ))
}

/// Measures `dirs` exactly once each and the spread of G1 over windows of each size in `ks`.
pub fn run(
    s: &Surface,
    name: &str,
    dirs: &[Direction],
    b: &crate::boundary::Resolved,
    ks: &[usize],
    tolerance: f64,
    progress: &dyn Progress,
) -> Result<AreaRecord> {
    check_tolerance(tolerance)?;
    let layouts = ks
        .iter()
        .filter(|&&k| k > 1)
        .map(|&k| {
            let p = Patches { nx: k, ny: k };
            Layout::with(s, name, &b.boundary, p, Param::Areas, true).map(|l| (k, l))
        })
        .collect::<Result<Vec<_>>>()?;
    let refs: Vec<&Layout> = layouts.iter().map(|(_, l)| l).collect();
    let measured = crate::study::patches::measure_layouts(
        s,
        name,
        dirs,
        b,
        &refs,
        crate::method::Method::Exact,
        None,
        progress,
    )?;
    let mut largest_bound = 0.0f64;
    // Per direction, per size below the whole: G1's spread and the whole's G1.
    let per_dir: Vec<Vec<(Option<Spread>, f64)>> = (0..dirs.len())
        .map(|k| {
            measured
                .iter()
                .map(|m| {
                    let m = &m[k];
                    largest_bound = m
                        .g1_bound
                        .iter()
                        .flatten()
                        .fold(largest_bound, |a, &v| a.max(v));
                    // A window inside a hole, or facing away whole, has no G1: left out.
                    let g: Vec<f64> = m.g1().into_iter().flatten().collect();
                    ((g.len() >= 2).then(|| Spread::of(&g)), m.whole_g1)
                })
                .collect()
        })
        .collect();
    let whole_g1: Vec<f64> = per_dir
        .iter()
        .map(|s| s.first().map_or(f64::NAN, |v| v.1))
        .collect();
    let mut rows = vec![];
    let mut n = 0;
    for &k in ks {
        let spread: Vec<Option<Spread>> = if k == 1 {
            vec![None; dirs.len()]
        } else {
            let v = per_dir.iter().map(|s| s[n].0).collect();
            n += 1;
            v
        };
        let worst_sd = spread.iter().flatten().map(|s| s.sd).reduce(f64::max);
        rows.push(AreaRow {
            k,
            fraction: 1.0 / (k * k) as f64,
            spread,
            whole: whole_g1.clone(),
            worst_sd,
        });
    }
    let representative = rows
        .iter()
        .filter(|r| r.worst_sd.is_some_and(|sd| sd <= tolerance))
        .map(|r| r.fraction)
        .reduce(f64::min);
    Ok(AreaRecord {
        directions: dirs.to_vec(),
        rows,
        tolerance,
        representative,
        largest_bound,
    })
}

#[cfg(test)]
mod tests {
    #[test]
    fn areas_parse_as_patch_counts() {
        assert_eq!(super::parse_areas("1/16,1/4,1").unwrap(), vec![4, 2, 1]);
        assert_eq!(super::parse_areas("0.25, 1/64").unwrap(), vec![8, 2]);
        for bad in ["1", "0", "2", "a/b", "1/0"] {
            assert!(super::parse_areas(bad).is_err(), "{bad}");
        }
    }
}
