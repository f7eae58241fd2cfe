//! # facetvis
//!
//! Measures the masking (visibility) function G1 of microfacet surfaces: seen from a direction
//! ω, which fraction of the projected front-facing microsurface area is visible.
//!
//! Data flows one way: [`surface`] (model, readers, generators) → [`exact`] (the oracle crate)
//! and [`raster`] → [`study`] (sweeps, studies, Smith, G2, run records) → [`report`]
//! (CSV/JSON/PNG), with the drivers on top: the [`cli`] and [`batch`].
//!
//! Conventions: see [`direction`] (θ, φ, ω and the 2023 thesis's "zenith") and [`boundary`].
//! G1(ω) = Σ visible projected area of front-facing facets / Σ front-facing projected area; a
//! facet with n·ω ≤ 0 is culled and occludes nothing.

pub mod batch;
pub mod boundary;
pub mod cli;
pub mod direction;
pub mod error;
pub mod exact;
pub mod measurement;
pub mod memory;
pub mod method;
pub mod raster;
pub mod report;
pub mod study;
pub mod surface;
pub mod vector;

pub use error::{Error, Result};
