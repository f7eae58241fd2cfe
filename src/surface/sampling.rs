//! A grid surface sampled more coarsely: every s-th point, what a coarser objective sees
//! (`fit --scales`; why not an average: `docs/design.md`, "Scales").

use crate::error::{Error, Result};
use crate::surface::height_grid::HeightGrid;
use crate::surface::Surface;

/// `surface`, a grid surface, sampled `factor` times more coarsely: every `factor`-th point
/// along x and y from (0, 0), what an objective that many times coarser sees, meshed by the
/// same split with the same rule for missing points (a grid filled before meshing stays
/// filled). A periodic grid whose period holds a whole number of the new cells stays
/// periodic. Refused where the surface has no grid or fewer than 2 × 2 points would remain.
pub fn down_sampled(surface: &Surface, name: &str, factor: usize) -> Result<Surface> {
    let Some(g) = surface.grid.as_deref() else {
        return Err(Error::new(
            name,
            "down-sampling needs a height grid (a scan, a heightmap or a grid generator)",
        ));
    };
    if factor == 1 {
        return Ok(surface.clone());
    }
    let grid = &g.grid;
    let (nx, ny) = ((grid.nx - 1) / factor + 1, (grid.ny - 1) / factor + 1);
    if factor == 0 || nx < 2 || ny < 2 {
        return Err(Error::new(
            name,
            format!(
                "down-sampled by {factor}, its {} × {} points leave fewer than 2 × 2",
                grid.nx, grid.ny
            ),
        ));
    }
    let z: Vec<f64> = (0..ny)
        .flat_map(|j| (0..nx).map(move |i| grid.z[j * factor * grid.nx + i * factor]))
        .collect();
    let (dx, dy) = (grid.dx * factor as f64, grid.dy * factor as f64);
    if let Some([lx, ly]) = surface.period {
        let whole = (grid.nx - 1) % factor == 0 && (grid.ny - 1) % factor == 0;
        if !whole {
            return Err(Error::new(
                name,
                format!(
                    "a periodic grid of {} × {} cells cannot be down-sampled by {factor} and \
                     stay periodic",
                    grid.nx - 1,
                    grid.ny - 1
                ),
            ));
        }
        // The generators' own rule for a periodic grid: the last row and column wrap.
        let h: Vec<f64> = (0..ny - 1)
            .flat_map(|j| z[j * nx..j * nx + nx - 1].to_vec())
            .collect();
        return crate::surface::generate::grid::periodic_heightfield(
            name,
            nx - 1,
            ny - 1,
            lx,
            ly,
            &h,
        );
    }
    HeightGrid::new(name, nx, ny, dx, dy, z)?.mesh_with(name, g.split, g.filled, g.scan.clone())
}
