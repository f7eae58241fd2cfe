//! An a-posteriori estimate of a raster count's error, for the rows that no exact measurement
//! vouches for: the direction counted a second time with the pixel grid moved by half a
//! pixel along both axes ([`MOVED_BY`], [`crate::raster::view::PixelGrid::moved`]).
//!
//! Why it estimates the error: the raster's error is a sum over the pixels that a visible
//! boundary crosses, each pixel counted whole or not at all by where its centre falls
//! (`docs/design.md`, "The raster's error over a run"). Moved by half a pixel, every centre
//! lands elsewhere against the boundary, so the second count errs afresh, by the same spread
//! σ. Two errors of spread σ with correlation ρ differ by a spread σ·√(2(1 − ρ)); taking
//! ρ = 0, |G1 − G1′|/√2 estimates σ. Along a straight edge the two errors are sawtooth waves
//! half a period apart (ρ = −1/2), where it overstates σ by √1.5. It is an estimate of the
//! error's spread from one pair, not a bound: how often it covers the error actually made is
//! measured in `docs/design.md` ("An a-posteriori estimate for raster-only rows").

/// How far the second count's pixel grid is moved, in pixels along u and v.
pub const MOVED_BY: [f64; 2] = [0.5, 0.5];

/// The estimate of a count's error from its G1 and the G1 of the count with the grid moved.
pub fn of_pair(g1: f64, moved: f64) -> f64 {
    (g1 - moved).abs() / std::f64::consts::SQRT_2
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn two_errors_of_one_spread_give_it_back() {
        // Errors ±σ of independent signs: |Δ| is 0 or 2σ, its mean square 2σ².
        let sigma = 3e-5;
        let pairs = [
            (sigma, sigma),
            (sigma, -sigma),
            (-sigma, sigma),
            (-sigma, -sigma),
        ];
        let ms: f64 = pairs
            .iter()
            .map(|&(a, b)| of_pair(0.5 + a, 0.5 + b).powi(2))
            .sum::<f64>()
            / pairs.len() as f64;
        assert!((ms.sqrt() - sigma).abs() < 1e-12 * sigma, "{}", ms.sqrt());
        assert_eq!(of_pair(0.25, 0.25), 0.0);
    }
}
