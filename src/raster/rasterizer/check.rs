//! The check every strategy's counts are held against before they are used
//! (`docs/design.md`, "Coarse cells: the counts that wrapped"). With culling, each pixel that
//! some front-facing facet covers is taken by exactly one facet or periodic copy, so the
//! counts' sum, plus the copies' pixels, equals the image's covered pixels. Each strategy
//! counts those from its image apart from the counts: the strips from the image's bits, the
//! ID image and the keys by rank pixel by pixel beside their runs, counting as drawn from its
//! depth target. A count that wrapped, carried, was lost or was added twice shows; an image
//! drawn wrong does not (that is what the proven bound and the oracle are for).

use super::counts::CountMode;
use super::resident::Resident;

/// What a direction's counts are held against: the pixels the periodic copies took (counted
/// in no facet) and the image's covered pixels.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Coverage {
    pub copies: u64,
    pub covered: u64,
    /// Whether `covered` is known only modulo 2^32: a 32-bit word summed over tiles, which an
    /// image of over 2^32 pixels (beyond 65536²) passes. The sums are then compared modulo
    /// 2^32; a count off by exactly 2^32 pixels is the one error that goes unseen.
    pub wraps: bool,
}

impl Coverage {
    /// The covered pixels counted exactly, or modulo 2^32 where `wraps`.
    pub fn of(covered: u64, copies: u64, wraps: bool) -> Coverage {
        Coverage {
            copies,
            covered,
            wraps,
        }
    }
}

/// Holds `counts` (every facet's, the uncounted ones not yet cleared) against `coverage`,
/// after injecting the mesh's fault where it applies to `mode` (tests); `Err` says by how much
/// they differ. Nothing is held where the mesh is not checked ([`Resident::check`]).
pub fn check(
    mesh: &Resident,
    mode: CountMode,
    counts: &mut [u32],
    coverage: Coverage,
) -> Result<(), String> {
    if !mesh.check {
        return Ok(());
    }
    if mesh.fault.is_some_and(|f| f.applies_to(mode)) {
        if let Some(k) = counts.iter_mut().find(|k| **k > 0) {
            *k += 1;
        }
    }
    use rayon::prelude::*;
    let summed: u64 = counts
        .par_iter()
        .with_min_len(1 << 16)
        .map(|&c| u64::from(c))
        .sum();
    let counted = summed + coverage.copies;
    let agree = if coverage.wraps {
        counted as u32 == coverage.covered as u32
    } else {
        counted == coverage.covered
    };
    if agree {
        return Ok(());
    }
    Err(format!(
        "{}: the counts sum to {counted} pixels, the image covers {}",
        mode.label(),
        coverage.covered
    ))
}
