//! What the command line takes: the commands and their argument groups (clap), and how a group
//! turns into the library's values (a direction, a boundary mode, load options, a device).

use clap::{Args, Parser, Subcommand, ValueEnum};

use crate::boundary::BoundaryMode;
use crate::direction::Direction;
use crate::error::{Error, Param, Result};
use crate::surface::height_grid::Split;
use crate::surface::heightmap::HeightmapScale;
use crate::surface::obj::Up;
use crate::surface::spec::{self, LoadOptions, DEFAULT_SURFACE};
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
    Info(InfoArgs),
    /// Measure G1 for one direction.
    Masking(MaskingArgs),
    /// G1 over a grid of directions with Smith comparisons: CSV, JSON and a PNG plot.
    Sweep(SweepArgs),
    /// Join the shard files of a sweep folder into the files an unsharded sweep writes.
    Merge(MergeArgs),
    /// Accuracy against resolution: raster against exact, error fit, speed/accuracy plots.
    Study(StudyArgs),
    /// Is the field of view large enough: G1's spread across windows of each size (exact),
    /// and the smallest size whose spread is within a tolerance.
    Area(AreaArgs),
    /// Quantities per microfacet normal for one direction: binned G1(ωo, ωm), D, D_ωo, and the
    /// Smith-independence ratio G1(ωo, ωm)/G1(ωo) with its uncertainty; CSV, JSON, heat maps.
    Normals(NormalsArgs),
    /// Height-correlated masking–shadowing G2(ωi, ωo) for one light (`--light`), or over a grid
    /// of lights (`--light-theta`, `--light-phi`, written to `--out`), against both Smith forms.
    G2(G2Args),
    /// Write a surface, generated or read, for other tools: X3P (grid surfaces) or OBJ (any
    /// mesh), chosen by the extension of --out. Both read back to the same mesh.
    Export(ExportArgs),
    /// A picture: the surface seen from θ, φ, each facet painted by its visible fraction (exact:
    /// the oracle's visible regions; raster: the ID buffer), or with --relief a shaded-relief top
    /// view of a height grid with a scale bar. The PNG is R × R pixels.
    Render(RenderArgs),
    /// Fit Beckmann and GGX (isotropic α, anisotropic α_u, α_v, ψ) to the surface's measured
    /// G1 (or its normal distribution): parameters with standard errors, misfit against the
    /// moment-matched models; fit.json, fit.csv, fit.png.
    Fit(FitArgs),
    /// Run a batch file of sweeps, studies and fits; finished jobs are skipped on a rerun.
    Batch(BatchArgs),
}

/// The arguments of `facetvis info`.
#[derive(Args, Debug)]
pub struct InfoArgs {
    #[command(flatten)]
    pub surface: SurfaceArgs,
    /// Print one JSON object instead of text.
    #[arg(long)]
    pub json: bool,
}

/// The arguments of `facetvis masking`.
#[derive(Args, Debug)]
pub struct MaskingArgs {
    /// Raster: pick the resolution whose error, by a model measured now against the exact
    /// method, is at most E (instead of --resolution).
    #[arg(long, value_name = "E", conflicts_with = "resolution")]
    pub target_error: Option<f64>,
    #[command(flatten)]
    pub surface: SurfaceArgs,
    #[command(flatten)]
    pub direction: DirectionArgs,
    #[arg(long, value_enum, default_value_t = Method::Exact)]
    pub method: Method,
    #[command(flatten)]
    pub raster: RasterArgs,
    #[command(flatten)]
    pub boundary: BoundaryArgs,
    /// One JSON object per line per method.
    #[arg(long)]
    pub json: bool,
    /// Raster: estimate each count's error a posteriori from a second count with the pixel
    /// grid moved by half a pixel (twice the raster's time; an estimate, not a bound).
    #[arg(long)]
    pub estimate: bool,
    /// Also G1 over K × L patches of equal area (each counted as a window is, every facet
    /// occluding): its mean, spread and bootstrap interval across them, per method.
    #[arg(long, value_name = "KxL")]
    pub patches: Option<String>,
    /// Exact: measure in K × L tiles, each with the halo of facets that can hide it, and sum
    /// them (the whole's G1 within the summed bound; no tile holds the whole mesh).
    #[arg(long, value_name = "KxL")]
    pub tiles: Option<String>,
}

/// The arguments of `facetvis sweep`.
#[derive(Args, Debug)]
pub struct SweepArgs {
    /// Raster: pick the resolution whose error, by a model measured now against the exact
    /// method on up to 12 of the directions (spread over the run's θ and φ), is at most E
    /// (instead of --resolution).
    #[arg(long, value_name = "E", conflicts_with = "resolution")]
    pub target_error: Option<f64>,
    #[command(flatten)]
    pub surface: SurfaceArgs,
    #[command(flatten)]
    pub grid: GridArgs,
    #[arg(long, value_enum, default_value_t = Method::Both)]
    pub method: Method,
    #[command(flatten)]
    pub raster: RasterArgs,
    #[command(flatten)]
    pub boundary: BoundaryArgs,
    /// Output folder.
    #[arg(long, default_value = "facetvis-out/sweep")]
    pub out: std::path::PathBuf,
    /// Run only slice I of N (0-based; directions k with k mod N = I); `merge` joins them.
    #[arg(long, value_name = "I/N")]
    pub shard: Option<String>,
    #[command(flatten)]
    pub models: ModelsArgs,
    /// Raster: estimate each count's error a posteriori from a second count with the pixel
    /// grid moved by half a pixel (twice the raster's time; an estimate, not a bound). With
    /// --target-error and no exact rows it is on, and a row estimated above the target is
    /// measured again finer.
    #[arg(long)]
    pub estimate: bool,
    /// Also G1 over K × L patches of equal area per direction and method: patches.csv (a row
    /// per direction, method and patch) and patches.json (each direction's spread).
    #[arg(long, value_name = "KxL")]
    pub patches: Option<String>,
}

/// Fitted models to draw instead of the moment-matched ones.
#[derive(Args, Debug, Clone)]
pub struct ModelsArgs {
    /// A fit record (fit.json): its best Beckmann and GGX are drawn beside the measurement.
    #[arg(long = "models", value_name = "FIT.json")]
    pub file: Option<std::path::PathBuf>,
}

impl ModelsArgs {
    /// The models, read here at the edge.
    pub fn load(&self) -> Result<Option<crate::study::model::ModelSet>> {
        self.file
            .as_deref()
            .map(crate::report::read_models)
            .transpose()
    }
}

/// The arguments of `facetvis fit`.
#[derive(Args, Debug)]
pub struct FitArgs {
    #[command(flatten)]
    pub surface: SurfaceArgs,
    /// θ values of the G1 target in degrees: START:STOP:STEP or a comma list.
    #[arg(long, default_value = crate::study::fit::DEFAULT_THETAS)]
    pub theta: String,
    /// φ values of the G1 target in degrees.
    #[arg(long, default_value = crate::study::fit::DEFAULT_PHIS, allow_hyphen_values = true)]
    pub phi: String,
    /// The models to fit, comma-separated: beckmann, ggx.
    #[arg(long, default_value = "beckmann,ggx")]
    pub models: String,
    /// Only the anisotropic form (α_u, α_v, ψ) of each model.
    #[arg(long, conflicts_with = "iso")]
    pub aniso: bool,
    /// Only the isotropic form (α) of each model.
    #[arg(long)]
    pub iso: bool,
    /// What to fit: g1 (G1 on the direction grid), ndf (D(ωm) binned as `normals` bins it), or
    /// both (each residual scaled by its own RMS).
    #[arg(long, default_value = "g1")]
    pub target: String,
    /// How G1 is measured: exact, or raster (with --resolution or --target-error).
    #[arg(long, value_enum, default_value_t = Method::Exact)]
    pub method: Method,
    /// Raster: pick the resolution whose error, by a model measured now, is at most E.
    #[arg(long, value_name = "E", conflicts_with = "resolution")]
    pub target_error: Option<f64>,
    #[command(flatten)]
    pub raster: RasterArgs,
    #[command(flatten)]
    pub boundary: BoundaryArgs,
    /// Normal bins in θm over [0°, 90°] (NDF target).
    #[arg(long, default_value_t = 9)]
    pub bins_theta: usize,
    /// Normal bins in φm over [−180°, 180°) (NDF target).
    #[arg(long, default_value_t = 12)]
    pub bins_phi: usize,
    /// Output folder.
    #[arg(long, default_value = "facetvis-out/fit")]
    pub out: std::path::PathBuf,
    /// Print the fits as JSON on stdout (fit.json's "fits") instead of the table.
    #[arg(long)]
    pub json: bool,
    /// Also write the best fit as a ready snippet for each renderer named, comma-separated
    /// (mitsuba, pbrt, blender, gltf, filament), into the output folder, and print it.
    #[arg(long, value_name = "RENDERERS")]
    pub export: Option<String>,
    /// Also fit each of K × L patches of equal area (each counted as a window is, every facet
    /// occluding) and report each parameter's spread across them: patches.csv, patches.png and
    /// fit.json's "patches".
    #[arg(long, value_name = "KxL")]
    pub patches: Option<String>,
    /// Also fit the surface sampled s times more coarsely (every s-th point) for each factor,
    /// comma-separated from 1: α per sampling interval, its trend and whether it has converged
    /// (with --patches): scales.csv, scales.png, scales.json.
    #[arg(long, value_name = "1,2,4,...")]
    pub scales: Option<String>,
}

/// The arguments of `facetvis merge`.
#[derive(Args, Debug)]
pub struct MergeArgs {
    /// The folder holding shard-I-of-N.json files.
    pub dir: std::path::PathBuf,
}

/// The arguments of `facetvis study`.
#[derive(Args, Debug)]
pub struct StudyArgs {
    #[command(flatten)]
    pub surface: SurfaceArgs,
    #[command(flatten)]
    pub grid: GridArgs,
    /// Raster resolutions, comma-separated.
    #[arg(long, default_value = "256,512,1024,2048,4096")]
    pub resolutions: String,
    /// Report the smallest resolution whose largest error over the directions is ≤ E.
    #[arg(long, value_name = "E")]
    pub target_error: Option<f64>,
    #[command(flatten)]
    pub device: DeviceArgs,
    #[command(flatten)]
    pub boundary: BoundaryArgs,
    #[arg(long, default_value = "facetvis-out/study")]
    pub out: std::path::PathBuf,
}

/// The arguments of `facetvis area`.
#[derive(Args, Debug)]
pub struct AreaArgs {
    #[command(flatten)]
    pub surface: SurfaceArgs,
    /// θ values in degrees (grazing ones are where the area matters): START:STOP:STEP or a list.
    #[arg(long, default_value = "70,80,85")]
    pub theta: String,
    /// φ values in degrees.
    #[arg(long, default_value = "0,90", allow_hyphen_values = true)]
    pub phi: String,
    /// Window sizes as fractions of the surface, each 1/K² (K × K windows tile it).
    #[arg(long, default_value = "1/64,1/16,1/4,1")]
    pub areas: String,
    /// The largest standard deviation of G1 across windows to accept.
    #[arg(long, default_value_t = 0.01)]
    pub tolerance: f64,
    #[command(flatten)]
    pub boundary: BoundaryArgs,
    #[arg(long, default_value = "facetvis-out/area")]
    pub out: std::path::PathBuf,
}

/// The arguments of `facetvis normals`.
#[derive(Args, Debug)]
pub struct NormalsArgs {
    #[command(flatten)]
    pub surface: SurfaceArgs,
    #[command(flatten)]
    pub direction: DirectionArgs,
    #[arg(long, value_enum, default_value_t = Method::Exact)]
    pub method: Method,
    /// Normal bins in θm over [0°, 90°].
    #[arg(long, default_value_t = 9)]
    pub bins_theta: usize,
    /// Normal bins in φm over [−180°, 180°).
    #[arg(long, default_value_t = 12)]
    pub bins_phi: usize,
    #[command(flatten)]
    pub raster: RasterArgs,
    #[command(flatten)]
    pub boundary: BoundaryArgs,
    #[arg(long, default_value = "facetvis-out/normals")]
    pub out: std::path::PathBuf,
    #[command(flatten)]
    pub models: ModelsArgs,
}

/// The arguments of `facetvis g2`.
#[derive(Args, Debug)]
pub struct G2Args {
    #[command(flatten)]
    pub surface: SurfaceArgs,
    /// The view direction θ,φ in degrees.
    #[arg(long, value_name = "T,P", allow_hyphen_values = true)]
    pub view: String,
    /// One light direction θ,φ in degrees.
    #[arg(
        long,
        value_name = "T,P",
        allow_hyphen_values = true,
        conflicts_with = "light_theta"
    )]
    pub light: Option<String>,
    /// Light θ values for a sweep (START:STOP:STEP or a list).
    #[arg(long)]
    pub light_theta: Option<String>,
    /// Light φ values for a sweep.
    #[arg(long, default_value = "0", allow_hyphen_values = true)]
    pub light_phi: String,
    #[arg(long, value_enum, default_value_t = Method::Exact)]
    pub method: Method,
    /// Raster: resolution of each ID buffer (both views; read back whole, so at most the
    /// adapter's texture limit).
    #[arg(long, default_value_t = 2048)]
    pub resolution: u32,
    #[command(flatten)]
    pub device: DeviceArgs,
    #[command(flatten)]
    pub boundary: BoundaryArgs,
    /// Print JSON rows (single light).
    #[arg(long)]
    pub json: bool,
    #[arg(long, default_value = "facetvis-out/g2")]
    pub out: std::path::PathBuf,
    #[command(flatten)]
    pub models: ModelsArgs,
}

/// The arguments of `facetvis export`.
#[derive(Args, Debug)]
pub struct ExportArgs {
    #[command(flatten)]
    pub surface: SurfaceArgs,
    /// The file to write: FILE.x3p or FILE.obj.
    #[arg(long)]
    pub out: std::path::PathBuf,
}

/// The arguments of `facetvis render`.
#[derive(Args, Debug)]
pub struct RenderArgs {
    #[command(flatten)]
    pub surface: SurfaceArgs,
    #[arg(
        long,
        allow_negative_numbers = true,
        required_unless_present = "relief"
    )]
    pub theta: Option<f64>,
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    pub phi: f64,
    /// exact or raster.
    #[arg(long, value_enum, default_value_t = Method::Exact)]
    pub method: Method,
    /// Side of the PNG in pixels.
    #[arg(long, default_value_t = 1024)]
    pub resolution: u32,
    #[command(flatten)]
    pub device: DeviceArgs,
    #[command(flatten)]
    pub boundary: BoundaryArgs,
    /// A shaded-relief top view of the heights instead (grid surfaces).
    #[arg(long)]
    pub relief: bool,
    #[arg(long, default_value = "view.png")]
    pub out: std::path::PathBuf,
}

/// The arguments of `facetvis batch`.
#[derive(Args, Debug)]
pub struct BatchArgs {
    pub file: std::path::PathBuf,
    /// Output folder (overrides the file's `out`).
    #[arg(long)]
    pub out: Option<std::path::PathBuf>,
    /// Run at most N unfinished jobs, then stop (the rest on the next run).
    #[arg(long, value_name = "N")]
    pub limit: Option<usize>,
}

#[derive(Args, Debug, Clone)]
pub struct GridArgs {
    /// θ values in degrees: START:STOP:STEP or a comma list.
    #[arg(long)]
    pub theta: String,
    /// φ values in degrees: START:STOP:STEP or a comma list.
    #[arg(long, default_value = "0", allow_hyphen_values = true)]
    pub phi: String,
}

impl GridArgs {
    pub fn thetas(&self) -> Result<Vec<f64>> {
        crate::study::grid::parse_angles(Param::Thetas, &self.theta)
    }

    pub fn phis(&self) -> Result<Vec<f64>> {
        crate::study::grid::parse_angles(Param::Phis, &self.phi)
    }
}

/// One view direction.
#[derive(Args, Debug, Clone, Copy)]
pub struct DirectionArgs {
    /// θ in degrees from the macro normal +z, in [0, 90).
    #[arg(long, allow_negative_numbers = true)]
    pub theta: f64,
    /// φ in degrees from +x toward +y.
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    pub phi: f64,
}

impl DirectionArgs {
    pub fn direction(&self) -> Result<Direction> {
        Direction::new(self.theta, self.phi)
    }
}

/// Which GPU the raster uses.
#[derive(Args, Debug, Clone)]
pub struct DeviceArgs {
    /// Raster: use the adapter whose name contains this text.
    #[arg(long)]
    pub adapter: Option<String>,
}

impl DeviceArgs {
    /// The device, acquired here at the edge when a run rasterizes.
    pub fn acquire(&self, raster: bool) -> Result<Option<crate::raster::Gpu>> {
        if raster {
            crate::raster::Gpu::acquire(self.adapter.as_deref()).map(Some)
        } else {
            Ok(None)
        }
    }
}

/// The raster's resolution and device.
#[derive(Args, Debug, Clone)]
pub struct RasterArgs {
    /// Raster: side of the ID buffer in pixels.
    #[arg(long, default_value_t = 4096)]
    pub resolution: u32,
    #[command(flatten)]
    pub device: DeviceArgs,
}

#[derive(ValueEnum, Debug, Clone, Copy, PartialEq, Eq)]
pub enum Method {
    Exact,
    Raster,
    Both,
    /// `masking` and `sweep` with `--target-error`: whichever method the target's calibration
    /// predicts faster (the exact one counting as error 0).
    Auto,
}

impl Method {
    /// The methods to run; `auto` needs the raster for its calibration.
    pub fn methods(self) -> crate::method::Methods {
        match self {
            Method::Exact => crate::method::Methods::EXACT,
            Method::Raster | Method::Auto => crate::method::Methods::RASTER,
            Method::Both => crate::method::Methods::BOTH,
        }
    }

    /// As [`Method::methods`], for a command that does not choose (`auto` refused).
    pub fn fixed(self, command: &str) -> crate::error::Result<crate::method::Methods> {
        if self == Method::Auto {
            return Err(crate::error::Error::param(
                crate::error::Param::Method,
                "auto",
                format!("only masking and sweep choose a method; {command} measures by exact, raster or both"),
            ));
        }
        Ok(self.methods())
    }
}

#[derive(Args, Debug, Clone)]
pub struct SurfaceArgs {
    /// A generator spec (flat:n=N, vgroove:slope=DEG,periods=K[,angle=DEG],
    /// sinusoid:amplitude=A,wavelength=W,n=N, gaussian:n=N,alpha=A,corr=C,seed=S) or a file
    /// (.obj, a .png/.tif heightmap, an .x3p scan, or an instrument's .sur, .plu, .opd, .dat
    /// (MetroPro), .al3d, .sdf, .tmd, .frt or .mnt file). Default: the built-in Gaussian
    /// surface.
    pub surface: Option<String>,
    /// OBJ files: which axis is up.
    #[arg(long, value_enum, default_value_t = UpArg::Z)]
    pub up: UpArg,
    /// Heightmaps: pixel spacing DX[,DY] (DY defaults to DX).
    #[arg(long, default_value = "1")]
    pub spacing: String,
    /// Heightmaps: height units per pixel value.
    #[arg(long, default_value_t = 1.0, allow_negative_numbers = true)]
    pub height_scale: f64,
    /// Grid files (heightmaps, X3P): cut each cell along (i+1, j)–(i, j+1) (anti), along
    /// (i, j)–(i+1, j+1) (main), or into four triangles around its centre (centre).
    #[arg(long, value_enum, default_value_t = SplitArg::Anti)]
    pub split: SplitArg,
    /// Grid files: fill missing points by harmonic interpolation instead of leaving out the
    /// facets that touch them.
    #[arg(long)]
    pub fill_missing: bool,
    /// X3P: read the point data even when its MD5 sum does not match main.xml's.
    #[arg(long)]
    pub no_checksum: bool,
}

/// `--up`, as the command line names the axes.
#[derive(ValueEnum, Debug, Clone, Copy, PartialEq, Eq)]
pub enum UpArg {
    Z,
    Y,
}

impl From<UpArg> for Up {
    fn from(u: UpArg) -> Up {
        match u {
            UpArg::Z => Up::Z,
            UpArg::Y => Up::Y,
        }
    }
}

/// `--split`, as the command line names the splits.
#[derive(ValueEnum, Debug, Clone, Copy, PartialEq, Eq)]
pub enum SplitArg {
    Anti,
    Main,
    Centre,
}

impl From<SplitArg> for Split {
    fn from(s: SplitArg) -> Split {
        match s {
            SplitArg::Anti => Split::Anti,
            SplitArg::Main => Split::Main,
            SplitArg::Centre => Split::Centre,
        }
    }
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

impl BoundaryArgs {
    pub fn mode(&self) -> Result<BoundaryMode> {
        BoundaryMode::from_settings(self.window, self.periodic)
    }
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
            up: self.up.into(),
            heightmap: HeightmapScale {
                dx,
                dy,
                height_scale: self.height_scale,
            },
            split: self.split.into(),
            fill_missing: self.fill_missing,
            skip_checksum: self.no_checksum,
        })
    }

    /// Loads the surface, warning on stderr (one line each) about facets a run carries on with.
    pub fn load(&self) -> Result<Surface> {
        let s = spec::load(self.surface.as_deref(), &self.options()?)?;
        let (zero, dup) = s.degenerate_facets();
        if zero > 0 {
            eprintln!("facetvis: warning: {}: {zero} zero-area facets (no projected area from any direction)", self.name());
        }
        if dup > 0 {
            eprintln!("facetvis: warning: {}: {dup} duplicate facets (coplanar overlaps: the lower index is in front)", self.name());
        }
        for note in s
            .grid
            .iter()
            .filter_map(|g| g.scan.as_ref())
            .flat_map(|i| &i.notes)
        {
            eprintln!("facetvis: warning: {}: {note}", self.name());
        }
        let (left, share) = s.left_out();
        if left > 0 {
            eprintln!(
                "facetvis: warning: {}: {left} facets ({:.2} %) left out: a corner is a missing point (they neither count nor occlude; --fill-missing fills the holes)",
                self.name(),
                100.0 * share
            );
        }
        Ok(s)
    }
}

/// Parses `T,P` (degrees) into a direction.
pub fn direction_arg(flag: &str, s: &str) -> Result<Direction> {
    let bad = || Error::new(format!("{flag} {s}"), "expected θ,φ in degrees, e.g. 45,0");
    let (t, p) = s.split_once(',').ok_or_else(bad)?;
    let (t, p) = (
        t.trim().parse::<f64>().map_err(|_| bad())?,
        p.trim().parse::<f64>().map_err(|_| bad())?,
    );
    Direction::new(t, p).map_err(|e| e.about(format!("{flag} {s}")))
}

/// Parses `--resolutions` (a comma list of pixel counts).
pub fn parse_resolutions(s: &str) -> Result<Vec<u32>> {
    s.split(',')
        .map(|r| {
            r.trim().parse::<u32>().map_err(|_| {
                Error::new(
                    format!("--resolutions {s}"),
                    "expected comma-separated positive integers",
                )
            })
        })
        .collect()
}
