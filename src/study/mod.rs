//! Studies built on the two methods: angle sweeps with Smith comparisons, accuracy against
//! resolution, per-normal quantities, G2, pictures, and the run records (provenance) they
//! carry. Reports (CSV/JSON/PNG) are written by `report`, above this; batches by `batch`.

pub mod area;
pub mod error_model;
pub mod fit;
pub mod g2;
pub mod grid;
pub mod masking;
pub mod model;
pub mod normals;
pub mod patches;
pub mod picture;
pub mod progress;
pub mod provenance;
pub mod renderer;
pub mod resolution;
pub mod run_error;
pub mod scales;
pub mod shadow_rays;
pub mod smith;
pub mod sweep;

pub use crate::method::{Method, Methods};

/// The GPU a run's raster method uses: the caller acquires it (once, at the edge) and passes it
/// in; asking for the raster without one is a clear error.
pub fn raster_gpu(
    raster: bool,
    gpu: Option<&crate::raster::Gpu>,
) -> crate::error::Result<Option<&crate::raster::Gpu>> {
    match (raster, gpu) {
        (false, _) => Ok(None),
        (true, Some(g)) => Ok(Some(g)),
        (true, None) => Err(crate::error::Error::new(
            "raster method",
            "needs a GPU (Vulkan adapter), and none was given",
        )),
    }
}
