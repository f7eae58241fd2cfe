//! The command line: argument parsing (clap) and the commands it dispatches to.

use std::io::Write;

use clap::{Args, Parser, Subcommand, ValueEnum};

use crate::boundary::BoundaryMode;
use crate::direction::Direction;
use crate::error::{Error, Param, Result};
use crate::measurement::Measurement;
use crate::surface::height_grid::Split;
use crate::surface::heightmap::HeightmapScale;
use crate::surface::obj::Up;
use crate::surface::spec::{self, LoadOptions, DEFAULT_SURFACE};
use crate::surface::stats::info;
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
    /// G1 over a grid of directions with Smith comparisons: CSV, JSON and a PNG plot.
    Sweep {
        #[command(flatten)]
        surface: SurfaceArgs,
        #[command(flatten)]
        grid: GridArgs,
        #[arg(long, value_enum, default_value_t = Method::Both)]
        method: Method,
        #[arg(long, default_value_t = 4096)]
        resolution: u32,
        #[arg(long)]
        adapter: Option<String>,
        #[command(flatten)]
        boundary: BoundaryArgs,
        /// Output folder.
        #[arg(long, default_value = "facetvis-out/sweep")]
        out: std::path::PathBuf,
        /// Run only slice I of N (0-based; directions k with k mod N = I); `merge` joins them.
        #[arg(long, value_name = "I/N")]
        shard: Option<String>,
    },
    /// Join the shard files of a sweep folder into the files an unsharded sweep writes.
    Merge {
        /// The folder holding shard-I-of-N.json files.
        dir: std::path::PathBuf,
    },
    /// Accuracy against resolution: raster against exact, error fit, speed/accuracy plots.
    Study {
        #[command(flatten)]
        surface: SurfaceArgs,
        #[command(flatten)]
        grid: GridArgs,
        /// Raster resolutions, comma-separated.
        #[arg(long, default_value = "256,512,1024,2048,4096")]
        resolutions: String,
        /// Report the smallest resolution whose largest error over the directions is ≤ E.
        #[arg(long, value_name = "E")]
        target_error: Option<f64>,
        #[arg(long)]
        adapter: Option<String>,
        #[command(flatten)]
        boundary: BoundaryArgs,
        #[arg(long, default_value = "facetvis-out/study")]
        out: std::path::PathBuf,
    },
    /// Quantities per microfacet normal for one direction: binned G1(ωo, ωm), D, D_ωo, and the
    /// Smith-independence ratio G1(ωo, ωm)/G1(ωo) with its uncertainty; CSV, JSON, heat maps.
    Normals {
        #[command(flatten)]
        surface: SurfaceArgs,
        #[arg(long, allow_negative_numbers = true)]
        theta: f64,
        #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
        phi: f64,
        #[arg(long, value_enum, default_value_t = Method::Exact)]
        method: Method,
        /// Normal bins in θm over [0°, 90°].
        #[arg(long, default_value_t = 9)]
        bins_theta: usize,
        /// Normal bins in φm over [−180°, 180°).
        #[arg(long, default_value_t = 12)]
        bins_phi: usize,
        #[arg(long, default_value_t = 4096)]
        resolution: u32,
        #[arg(long)]
        adapter: Option<String>,
        #[command(flatten)]
        boundary: BoundaryArgs,
        #[arg(long, default_value = "facetvis-out/normals")]
        out: std::path::PathBuf,
    },
    /// Height-correlated masking–shadowing G2(ωi, ωo) for one light (`--light`), or over a grid
    /// of lights (`--light-theta`, `--light-phi`, written to `--out`), against both Smith forms.
    G2 {
        #[command(flatten)]
        surface: SurfaceArgs,
        /// The view direction θ,φ in degrees.
        #[arg(long, value_name = "T,P", allow_hyphen_values = true)]
        view: String,
        /// One light direction θ,φ in degrees.
        #[arg(
            long,
            value_name = "T,P",
            allow_hyphen_values = true,
            conflicts_with = "light_theta"
        )]
        light: Option<String>,
        /// Light θ values for a sweep (START:STOP:STEP or a list).
        #[arg(long)]
        light_theta: Option<String>,
        /// Light φ values for a sweep.
        #[arg(long, default_value = "0", allow_hyphen_values = true)]
        light_phi: String,
        #[arg(long, value_enum, default_value_t = Method::Exact)]
        method: Method,
        /// Raster: resolution of each ID buffer (both views; read back whole, so at most the
        /// adapter's texture limit).
        #[arg(long, default_value_t = 2048)]
        resolution: u32,
        #[arg(long)]
        adapter: Option<String>,
        #[command(flatten)]
        boundary: BoundaryArgs,
        /// Print JSON rows (single light).
        #[arg(long)]
        json: bool,
        #[arg(long, default_value = "facetvis-out/g2")]
        out: std::path::PathBuf,
    },
    /// Write a surface, generated or read, for other tools: X3P (grid surfaces) or OBJ (any
    /// mesh), chosen by the extension of --out. Both read back to the same mesh.
    Export {
        #[command(flatten)]
        surface: SurfaceArgs,
        /// The file to write: FILE.x3p or FILE.obj.
        #[arg(long)]
        out: std::path::PathBuf,
    },
    /// A picture: the surface seen from θ, φ, each facet painted by its visible fraction (exact:
    /// the oracle's visible regions; raster: the ID buffer), or with --relief a shaded-relief top
    /// view of a height grid with a scale bar. The PNG is R × R pixels.
    Render {
        #[command(flatten)]
        surface: SurfaceArgs,
        #[arg(
            long,
            allow_negative_numbers = true,
            required_unless_present = "relief"
        )]
        theta: Option<f64>,
        #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
        phi: f64,
        /// exact or raster.
        #[arg(long, value_enum, default_value_t = Method::Exact)]
        method: Method,
        /// Side of the PNG in pixels.
        #[arg(long, default_value_t = 1024)]
        resolution: u32,
        #[arg(long)]
        adapter: Option<String>,
        #[command(flatten)]
        boundary: BoundaryArgs,
        /// A shaded-relief top view of the heights instead (grid surfaces).
        #[arg(long)]
        relief: bool,
        #[arg(long, default_value = "view.png")]
        out: std::path::PathBuf,
    },
    /// Run a batch file of sweeps and studies; finished jobs are skipped on a rerun.
    Batch {
        file: std::path::PathBuf,
        /// Output folder (overrides the file's `out`).
        #[arg(long)]
        out: Option<std::path::PathBuf>,
        /// Run at most N unfinished jobs, then stop (the rest on the next run).
        #[arg(long, value_name = "N")]
        limit: Option<usize>,
    },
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
    /// (.obj, a .png/.tif heightmap, or an .x3p scan). Default: the built-in Gaussian surface.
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
                write!(out, "{}", crate::report::table::info_text(&i)).map_err(io)?;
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
            let mode = BoundaryMode::from_settings(boundary.window, boundary.periodic)?;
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
        Command::Sweep {
            surface,
            grid,
            method,
            resolution,
            adapter,
            boundary,
            out: dir,
            shard,
        } => {
            let s = surface.load()?;
            let cfg = crate::study::sweep::SweepConfig {
                thetas: crate::study::grid::parse_angles(Param::Thetas, &grid.theta)?,
                phis: crate::study::grid::parse_angles(Param::Phis, &grid.phi)?,
                methods: methods_of(method),
                resolution,
                boundary: BoundaryMode::from_settings(boundary.window, boundary.periodic)?,
                shard: match shard {
                    Some(s) => crate::study::grid::Shard::parse(&s)?,
                    None => crate::study::grid::Shard::WHOLE,
                },
            };
            crate::study::grid::directions(&cfg.thetas, &cfg.phis)?;
            crate::report::atomic::ensure_dir(&dir)?;
            let gpu = acquire(cfg.methods.raster, adapter.as_deref())?;
            let rec = crate::study::sweep::run(&s, surface.name(), &cfg, gpu.as_ref())?;
            let files = crate::report::write_sweep(&dir, &rec)?;
            if rec.shard.is_none() {
                write!(out, "{}", crate::report::table::sweep_table(&rec)).map_err(io)?;
            }
            writeln!(out, "wrote {} in {}", files.join(", "), dir.display()).map_err(io)?;
        }
        Command::Merge { dir } => {
            let rec = crate::study::sweep::merge(crate::report::read_shards(&dir)?)
                .map_err(|e| e.about(dir.display().to_string()))?;
            let files = crate::report::write_sweep(&dir, &rec)?;
            write!(out, "{}", crate::report::table::sweep_table(&rec)).map_err(io)?;
            writeln!(out, "wrote {} in {}", files.join(", "), dir.display()).map_err(io)?;
        }
        Command::Study {
            surface,
            grid,
            resolutions,
            target_error,
            adapter,
            boundary,
            out: dir,
        } => {
            let s = surface.load()?;
            let res: Vec<u32> = resolutions
                .split(',')
                .map(|r| {
                    r.trim().parse::<u32>().map_err(|_| {
                        Error::new(
                            format!("--resolutions {resolutions}"),
                            "expected comma-separated positive integers",
                        )
                    })
                })
                .collect::<Result<_>>()?;
            let cfg = crate::study::resolution::StudyConfig {
                thetas: crate::study::grid::parse_angles(Param::Thetas, &grid.theta)?,
                phis: crate::study::grid::parse_angles(Param::Phis, &grid.phi)?,
                resolutions: res,
                boundary: BoundaryMode::from_settings(boundary.window, boundary.periodic)?,
                target_error,
            };
            cfg.validate()?;
            crate::study::grid::directions(&cfg.thetas, &cfg.phis)?;
            crate::report::atomic::ensure_dir(&dir)?;
            let gpu = crate::raster::Gpu::acquire(adapter.as_deref())?;
            let rec = crate::study::resolution::run(&s, surface.name(), &cfg, &gpu)?;
            let files = crate::report::write_study(&dir, &rec)?;
            let sm = &rec.summary;
            writeln!(out, "{:>8} {:>14} {:>12}", "R", "largest |ΔG1|", "raster s").map_err(io)?;
            for (r, e, t) in &sm.per_resolution {
                writeln!(out, "{r:>8} {e:>14.3e} {t:>12.4}").map_err(io)?;
            }
            writeln!(
                out,
                "oracle: median {:.4} s per direction",
                sm.median_exact_seconds
            )
            .map_err(io)?;
            match (sm.p, sm.c) {
                (Some(p), Some(c)) => {
                    writeln!(out, "fit: |ΔG1| ≈ {c:.3e} · R^-{p:.3}").map_err(io)?
                }
                _ => writeln!(out, "fit: not enough non-zero errors").map_err(io)?,
            }
            if let Some(e) = sm.target_error {
                match sm.resolution_for_target {
                    Some(r) => writeln!(out, "target {e:e}: met from R = {r}").map_err(io)?,
                    None => writeln!(out, "target {e:e}: not met by any resolution studied")
                        .map_err(io)?,
                }
            }
            writeln!(out, "wrote {} in {}", files.join(", "), dir.display()).map_err(io)?;
        }
        Command::Normals {
            surface,
            theta,
            phi,
            method,
            bins_theta,
            bins_phi,
            resolution,
            adapter,
            boundary,
            out: dir,
        } => {
            let d = Direction::new(theta, phi)?;
            let mode = BoundaryMode::from_settings(boundary.window, boundary.periodic)?;
            let bins = crate::study::normals::NormalBins {
                n_theta: bins_theta,
                n_phi: bins_phi,
            };
            let s = surface.load()?;
            crate::report::atomic::ensure_dir(&dir)?;
            let cfg = crate::study::normals::NormalsConfig {
                direction: d,
                methods: methods_of(method),
                bins,
                boundary: mode,
                resolution,
            };
            let gpu = acquire(cfg.methods.raster, adapter.as_deref())?;
            let rec = crate::study::normals::run(&s, surface.name(), &cfg, gpu.as_ref())?;
            for (m, bins, worst) in rec.worst_ratios(10) {
                writeln!(out, "{m:<6} {bins} bins with front-facing facets; largest |G1(ωo, ωm)/G1(ωo) − 1| over bins of ≥ 10 facets: {worst:.4}").map_err(io)?;
            }
            let files = crate::report::write_normals(&dir, &rec)?;
            writeln!(out, "wrote {} in {}", files.join(", "), dir.display()).map_err(io)?;
        }
        Command::G2 {
            surface,
            view,
            light,
            light_theta,
            light_phi,
            method,
            resolution,
            adapter,
            boundary,
            json,
            out: dir,
        } => {
            let v = direction_arg("--view", &view)?;
            let mode = BoundaryMode::from_settings(boundary.window, boundary.periodic)?;
            let lights = match (&light, &light_theta) {
                (Some(l), None) => vec![direction_arg("--light", l)?],
                (None, Some(t)) => crate::study::grid::directions(
                    &crate::study::grid::parse_angles(Param::Thetas, t)
                        .map_err(|e| e.about(format!("--light-theta {t}")))?,
                    &crate::study::grid::parse_angles(Param::Phis, &light_phi)
                        .map_err(|e| e.about(format!("--light-phi {light_phi}")))?,
                )?,
                _ => {
                    return Err(Error::new(
                        "--light/--light-theta",
                        "give one light (--light T,P) or a grid (--light-theta ...)",
                    ))
                }
            };
            let s = surface.load()?;
            if light.is_none() {
                crate::report::atomic::ensure_dir(&dir)?;
            }
            let cfg = crate::study::g2::G2Config {
                view: v,
                lights: lights.clone(),
                methods: methods_of(method),
                boundary: mode,
                resolution,
            };
            let gpu = acquire(cfg.methods.raster, adapter.as_deref())?;
            let rec = crate::study::g2::run(&s, surface.name(), &cfg, gpu.as_ref())?;
            if light.is_some() {
                for r in &rec.rows {
                    if json {
                        writeln!(out, "{}", serde_json::to_string(r).expect("serializable"))
                            .map_err(io)?;
                    } else {
                        let f = |x: Option<f64>| x.map_or("—".to_string(), |g| format!("{g:.6}"));
                        writeln!(
                            out,
                            "{:<6} G2={}{}  G1(view)={}  G1(light)={}  Smith separable={:.6}  height-correlated={:.6}  (light-facing share {:.4})  {:.3} s",
                            r.method, f(r.g2), r.error_bound.map_or(String::new(), |b| format!(" (bound {b:.1e})")), f(r.g1_view), f(r.g1_light), r.smith_separable, r.smith_correlated, r.light_facing, r.seconds
                        )
                        .map_err(io)?;
                    }
                }
            } else {
                let files = crate::report::write_g2(&dir, &rec)?;
                writeln!(out, "wrote {} in {}", files.join(", "), dir.display()).map_err(io)?;
            }
        }
        Command::Export { surface, out: path } => {
            let s = surface.load()?;
            let ext = path
                .extension()
                .and_then(|e| e.to_str())
                .map(str::to_ascii_lowercase);
            let bytes = match ext.as_deref() {
                Some("x3p") => crate::surface::export::to_x3p(surface.name(), &s)?,
                Some("obj") => crate::surface::export::to_obj(surface.name(), &s),
                _ => {
                    return Err(Error::new(
                        format!("--out {}", path.display()),
                        "the file must end in .x3p or .obj",
                    ))
                }
            };
            crate::report::atomic::write(&path, &bytes)?;
            writeln!(out, "wrote {} ({} facets)", path.display(), s.facet_count()).map_err(io)?;
        }
        Command::Render {
            surface,
            theta,
            phi,
            method,
            resolution,
            adapter,
            boundary,
            relief,
            out: path,
        } => {
            crate::report::render::check_size(resolution)?;
            let mode = BoundaryMode::from_settings(boundary.window, boundary.periodic)?;
            let dir = match theta {
                Some(t) => Some(Direction::new(t, phi)?),
                None => None,
            };
            if method == Method::Both {
                return Err(Error::new(
                    "--method both",
                    "a picture shows one method: exact or raster",
                ));
            }
            let s = surface.load()?;
            let png = match (relief, dir) {
                (true, _) => crate::report::render::relief_png(surface.name(), &s, resolution)?,
                (false, Some(d)) => {
                    let gpu = if method == Method::Raster {
                        Some(crate::raster::Gpu::acquire(adapter.as_deref())?)
                    } else {
                        None
                    };
                    let p = crate::study::picture::measure(
                        &s,
                        surface.name(),
                        d,
                        mode,
                        gpu.as_ref(),
                        crate::report::render::view_area(resolution),
                    )?;
                    let painted = match &p.content {
                        crate::study::picture::Content::Exact(regions) => {
                            crate::report::render::Painted::Exact {
                                fraction: &p.fraction,
                                regions,
                            }
                        }
                        crate::study::picture::Content::Raster(ids) => {
                            crate::report::render::Painted::Raster {
                                ids,
                                fraction: &p.fraction,
                            }
                        }
                    };
                    let caption = format!(
                        "{}\n{}\nθ {}° φ {}°\n{}",
                        crate::report::render::short(surface.name()),
                        if gpu.is_some() { "raster" } else { "exact" },
                        d.theta_deg,
                        d.phi_deg,
                        mode.label()
                    );
                    crate::report::render::view_png(
                        &s, &p.view, &p.counted, painted, resolution, &caption,
                    )?
                }
                (false, None) => unreachable!("clap requires --theta without --relief"),
            };
            crate::report::atomic::write(&path, &png)?;
            writeln!(out, "wrote {}", path.display()).map_err(io)?;
        }
        Command::Batch {
            file,
            out: dir,
            limit,
        } => {
            for o in crate::batch::run(&file, dir.as_deref(), limit)? {
                match o {
                    crate::batch::Outcome::Done(n) => writeln!(out, "done     {n}"),
                    crate::batch::Outcome::Skipped(n) => {
                        writeln!(out, "finished {n} (skipped)")
                    }
                    crate::batch::Outcome::Deferred(n) => {
                        writeln!(out, "deferred {n} (--limit)")
                    }
                }
                .map_err(io)?;
            }
        }
    }
    Ok(())
}

/// An error as the command line says it: parameters by their flags, one line.
pub fn message(e: &Error) -> String {
    match e {
        Error::Param {
            param,
            value,
            problem,
        } => {
            let f = flag(*param);
            let problem = problem.replace(['\n', '\r'], " ");
            if value.is_empty() {
                format!("{f}: {problem}")
            } else {
                format!("{f} {value}: {problem}")
            }
        }
        Error::Checksum { .. } => format!(
            "{}; --no-checksum reads it anyway)",
            e.to_string().trim_end_matches(')')
        ),
        Error::Input { .. } => e.to_string(),
    }
}

/// The flag that sets a parameter.
fn flag(p: Param) -> &'static str {
    match p {
        Param::Theta | Param::Thetas => "--theta",
        Param::Phi | Param::Phis => "--phi",
        Param::Resolution => "--resolution",
        Param::Resolutions => "--resolutions",
        Param::TargetError => "--target-error",
        Param::Window => "--window",
        Param::Boundary => "--window/--periodic",
        Param::Periodic => "--periodic",
        Param::NormalBins => "--bins-theta/--bins-phi",
        Param::Shard => "--shard",
        Param::Adapter => "--adapter",
        Param::Method => "--method",
    }
}

/// The device, acquired here at the edge when a run rasterizes.
fn acquire(raster: bool, adapter: Option<&str>) -> Result<Option<crate::raster::Gpu>> {
    if raster {
        crate::raster::Gpu::acquire(adapter).map(Some)
    } else {
        Ok(None)
    }
}

/// Parses `T,P` (degrees) into a direction.
fn direction_arg(flag: &str, s: &str) -> Result<Direction> {
    let bad = || Error::new(format!("{flag} {s}"), "expected θ,φ in degrees, e.g. 45,0");
    let (t, p) = s.split_once(',').ok_or_else(bad)?;
    let (t, p) = (
        t.trim().parse::<f64>().map_err(|_| bad())?,
        p.trim().parse::<f64>().map_err(|_| bad())?,
    );
    Direction::new(t, p).map_err(|e| e.about(format!("{flag} {s}")))
}

fn methods_of(m: Method) -> crate::method::Methods {
    match m {
        Method::Exact => crate::method::Methods::EXACT,
        Method::Raster => crate::method::Methods::RASTER,
        Method::Both => crate::method::Methods::BOTH,
    }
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
