//! The command line: argument parsing (clap) and the commands it dispatches to.

use std::io::Write;

use clap::{Args, Parser, Subcommand, ValueEnum};
use serde::Serialize;

use crate::boundary::BoundaryMode;
use crate::direction::Direction;
use crate::error::{Error, Result};
use crate::measurement::Measurement;
use crate::surface::heightmap::HeightmapScale;
use crate::surface::obj::Up;
use crate::surface::spec::{self, LoadOptions, DEFAULT_SURFACE, GENERATORS};
use crate::surface::stats::{slope_stats, SlopeStats};
use crate::surface::Surface;

#[derive(Parser, Debug)]
#[command(
    name = "facetvis",
    version,
    about = "Masking (visibility) function G1 of microfacet surfaces: exact oracle and GPU raster"
)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Subcommand, Debug)]
pub enum Command {
    /// Describe a surface: facets, bounds, realized slope statistics, heightfield, periodicity.
    Info {
        #[command(flatten)]
        surface: SurfaceArgs,
        /// Print one JSON object instead of text.
        #[arg(long)]
        json: bool,
    },
    /// Measure G1 for one direction.
    Masking {
        #[command(flatten)]
        surface: SurfaceArgs,
        /// θ in degrees from the macro normal +z, in [0, 90).
        #[arg(long, allow_negative_numbers = true)]
        theta: f64,
        /// φ in degrees from +x toward +y.
        #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
        phi: f64,
        #[arg(long, value_enum, default_value_t = Method::Exact)]
        method: Method,
        /// Raster: side of the ID buffer in pixels.
        #[arg(long, default_value_t = 4096)]
        resolution: u32,
        /// Raster: use the adapter whose name contains this text.
        #[arg(long)]
        adapter: Option<String>,
        #[command(flatten)]
        boundary: BoundaryArgs,
        /// One JSON object per line per method.
        #[arg(long)]
        json: bool,
    },
}

#[derive(ValueEnum, Debug, Clone, Copy, PartialEq, Eq)]
pub enum Method {
    Exact,
    Raster,
    Both,
}

#[derive(Args, Debug, Clone)]
pub struct SurfaceArgs {
    /// A generator spec (flat:n=N, vgroove:slope=DEG,periods=K[,angle=DEG],
    /// sinusoid:amplitude=A,wavelength=W,n=N, gaussian:n=N,alpha=A,corr=C,seed=S) or a file
    /// (.obj, or a .png/.tif heightmap). Default: the built-in Gaussian surface.
    pub surface: Option<String>,
    /// OBJ files: which axis is up.
    #[arg(long, value_enum, default_value_t = Up::Z)]
    pub up: Up,
    /// Heightmaps: pixel spacing DX[,DY] (DY defaults to DX).
    #[arg(long, default_value = "1")]
    pub spacing: String,
    /// Heightmaps: height units per pixel value.
    #[arg(long, default_value_t = 1.0, allow_negative_numbers = true)]
    pub height_scale: f64,
}

#[derive(Args, Debug, Clone, Copy)]
pub struct BoundaryArgs {
    /// Count only facets whose centroid lies in the centred inner rectangle of fraction F of the
    /// extent; every facet still occludes.
    #[arg(long, value_name = "F", allow_negative_numbers = true)]
    pub window: Option<f64>,
    /// Occluders wrap around the surface's period (an infinite periodic surface).
    #[arg(long)]
    pub periodic: bool,
}

impl SurfaceArgs {
    pub fn name(&self) -> &str {
        self.surface.as_deref().unwrap_or(DEFAULT_SURFACE)
    }

    pub fn options(&self) -> Result<LoadOptions> {
        let bad = || {
            Error::new(
                format!("--spacing {}", self.spacing),
                "expected DX or DX,DY with positive numbers",
            )
        };
        let parts: Vec<&str> = self.spacing.split(',').collect();
        let nums: Vec<f64> = parts
            .iter()
            .map(|p| p.trim().parse::<f64>())
            .collect::<std::result::Result<_, _>>()
            .map_err(|_| bad())?;
        let (dx, dy) = match nums.as_slice() {
            [d] => (*d, *d),
            [x, y] => (*x, *y),
            _ => return Err(bad()),
        };
        if !(dx > 0.0 && dy > 0.0 && dx.is_finite() && dy.is_finite()) {
            return Err(bad());
        }
        if !self.height_scale.is_finite() {
            return Err(Error::new(
                format!("--height-scale {}", self.height_scale),
                "must be a finite number",
            ));
        }
        Ok(LoadOptions {
            up: self.up,
            heightmap: HeightmapScale {
                dx,
                dy,
                height_scale: self.height_scale,
            },
        })
    }

    pub fn load(&self) -> Result<Surface> {
        spec::load(self.surface.as_deref(), &self.options()?)
    }
}

/// What `info` reports.
#[derive(Debug, Serialize)]
pub struct Info {
    pub surface: String,
    pub facets: usize,
    pub vertices: usize,
    pub bounds_min: [f64; 3],
    pub bounds_max: [f64; 3],
    pub heightfield: bool,
    pub periodic: bool,
    pub period: Option<[f64; 2]>,
    pub slopes: SlopeStats,
}

pub fn info(name: &str, s: &Surface) -> Info {
    let (lo, hi) = s.bounds();
    Info {
        surface: name.to_string(),
        facets: s.facet_count(),
        vertices: s.positions.len(),
        bounds_min: lo,
        bounds_max: hi,
        heightfield: s.is_heightfield(),
        periodic: s.period.is_some(),
        period: s.period,
        slopes: slope_stats(s),
    }
}

/// Runs a parsed command, writing its output to `out`.
pub fn run(cli: Cli, out: &mut dyn Write) -> Result<()> {
    let io = |e: std::io::Error| Error::new("stdout", e.to_string());
    match cli.command {
        Command::Info { surface, json } => {
            let s = surface.load()?;
            let i = info(surface.name(), &s);
            if json {
                writeln!(out, "{}", serde_json::to_string(&i).expect("serializable"))
                    .map_err(io)?;
            } else {
                let yes = |b: bool| if b { "yes" } else { "no" };
                writeln!(out, "surface      {}", i.surface).map_err(io)?;
                writeln!(out, "facets       {}", i.facets).map_err(io)?;
                writeln!(out, "vertices     {}", i.vertices).map_err(io)?;
                writeln!(
                    out,
                    "bounds       [{:.6}, {:.6}] × [{:.6}, {:.6}] × [{:.6}, {:.6}]",
                    lo(&i, 0),
                    hi(&i, 0),
                    lo(&i, 1),
                    hi(&i, 1),
                    lo(&i, 2),
                    hi(&i, 2)
                )
                .map_err(io)?;
                writeln!(out, "heightfield  {}", yes(i.heightfield)).map_err(io)?;
                match i.period {
                    Some([lx, ly]) => {
                        writeln!(out, "periodic     yes, period {lx} × {ly}").map_err(io)?
                    }
                    None => writeln!(out, "periodic     no").map_err(io)?,
                }
                let st = &i.slopes;
                writeln!(
                    out,
                    "rms slope    x {:.6}  y {:.6}  (realized Beckmann α = {:.6})",
                    st.rms_slope_x, st.rms_slope_y, st.alpha
                )
                .map_err(io)?;
                if st.non_upward_facets > 0 {
                    writeln!(
                        out,
                        "             {} facets with n_z ≤ 0 left out of the slope statistics",
                        st.non_upward_facets
                    )
                    .map_err(io)?;
                }
            }
        }
        Command::Masking {
            surface,
            theta,
            phi,
            method,
            resolution,
            adapter,
            boundary,
            json,
        } => {
            let dir = Direction::new(theta, phi)?;
            let mode = BoundaryMode::from_flags(boundary.window, boundary.periodic)?;
            let s = surface.load()?;
            if matches!(method, Method::Exact | Method::Both) {
                let (m, _) = crate::exact::measure(&s, surface.name(), dir, mode)?;
                print_measurement(out, &m, json).map_err(io)?;
            }
            if matches!(method, Method::Raster | Method::Both) {
                let gpu = crate::raster::Gpu::acquire(adapter.as_deref())?;
                let m = crate::raster::measure(&gpu, &s, surface.name(), dir, mode, resolution)?;
                print_measurement(out, &m, json).map_err(io)?;
            }
        }
    }
    Ok(())
}

fn lo(i: &Info, k: usize) -> f64 {
    i.bounds_min[k]
}
fn hi(i: &Info, k: usize) -> f64 {
    i.bounds_max[k]
}

fn print_measurement(out: &mut dyn Write, m: &Measurement, json: bool) -> std::io::Result<()> {
    if json {
        return writeln!(out, "{}", serde_json::to_string(m).expect("serializable"));
    }
    let g1 =
        m.g1.map_or("undefined (nothing faces the viewer)".to_string(), |g| {
            format!("{g:.9}")
        });
    let extra = match (m.error_bound, m.resolution) {
        (Some(b), _) => format!("bound {b:.2e}"),
        (_, Some(r)) => format!("{r}² on {}", m.adapter.as_deref().unwrap_or("?")),
        _ => String::new(),
    };
    writeln!(
        out,
        "{:<6} θ={:<5} φ={:<5} G1={}  visible={:.9e} projected={:.9e}  {}  {:.3} s  [{}; {} facets]",
        m.method, m.theta_deg, m.phi_deg, g1, m.visible_area, m.projected_area, extra, m.seconds, m.boundary, m.counted_facets
    )
}

/// The generator names, for help texts.
pub fn generators() -> &'static str {
    GENERATORS
}
