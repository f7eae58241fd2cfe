//! `facetvis batch FILE.toml`, a driver like the CLI (above studies and reports): several
//! surfaces × sweeps/studies into one output folder.
//! Each job writes into `OUT/NAME/`; its JSON record is written last (atomically), so a job whose
//! record exists with the same parameters is finished and skipped on a rerun.
//!
//! ```toml
//! out = "results"                       # the output folder (`--out` overrides it)
//!
//! [[sweep]]
//! name = "gauss-periodic"
//! surface = "gaussian:n=64,seed=2"      # a spec or a file (OBJ, heightmap, X3P); default:
//!                                       # the built-in surface
//! split = "anti"                        # grid files: anti | main | centre
//! fill_missing = false                  # grid files: fill missing points
//! theta = "0:80:10"
//! phi = "0,45"
//! method = "both"                       # exact | raster | both
//! resolution = 1024                     # or target_error = 1e-3: picked by a measured model
//! boundary = "periodic"                 # none | periodic | window
//! window = 0.5                          # the fraction, with boundary = "window"
//! estimate = false                      # raster rows' errors estimated (`--estimate`)
//!
//! models = "results/gauss-fit/fit.json"  # optional: draw a fit's models (a [[fit]] job's
//!                                       # record; fits run before sweeps)
//!
//! [[study]]
//! name = "gauss-accuracy"
//! theta = "30,60"
//! phi = "0"
//! resolutions = [256, 512, 1024]
//! target_error = 1e-3
//!
//! [[fit]]
//! name = "gauss-fit"
//! surface = "gaussian:n=64,seed=2"
//! theta = "0:85:5"                      # the defaults of `facetvis fit`
//! phi = "0:330:30"
//! models = "beckmann,ggx"
//! forms = "both"                        # iso | aniso | both
//! target = "g1"                         # g1 | ndf | both
//! method = "exact"                      # exact | raster (resolution or target_error)
//! boundary = "periodic"
//! ```

use std::path::{Path, PathBuf};

use serde::Deserialize;

use crate::boundary::BoundaryMode;
use crate::error::{Error, Param, Result};
use crate::method::Methods;
use crate::report;
use crate::report::progress::Bar;
use crate::study::fit::{FitConfig, FitRecord, Target};
use crate::study::grid::{parse_angles, Shard};
use crate::study::resolution::{StudyConfig, StudyRecord};
use crate::study::sweep::{SweepConfig, SweepRecord};
use crate::surface::height_grid::Split;
use crate::surface::spec::{load, LoadOptions};

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BatchFile {
    pub out: Option<PathBuf>,
    #[serde(default)]
    pub sweep: Vec<SweepJob>,
    #[serde(default)]
    pub study: Vec<StudyJob>,
    #[serde(default)]
    pub fit: Vec<FitJob>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SweepJob {
    pub name: String,
    pub surface: Option<String>,
    #[serde(default)]
    pub split: Split,
    #[serde(default)]
    pub fill_missing: bool,
    pub theta: String,
    #[serde(default = "zero")]
    pub phi: String,
    #[serde(default = "exact")]
    pub method: String,
    #[serde(default = "res")]
    pub resolution: u32,
    /// Pick the raster's resolution for this error instead (a model measured on the surface).
    pub target_error: Option<f64>,
    #[serde(default)]
    pub boundary: Option<String>,
    pub window: Option<f64>,
    /// A fit record whose models the sweep draws.
    pub models: Option<PathBuf>,
    /// Each raster row's error estimated a posteriori too (`--estimate`).
    #[serde(default)]
    pub estimate: bool,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FitJob {
    pub name: String,
    pub surface: Option<String>,
    #[serde(default)]
    pub split: Split,
    #[serde(default)]
    pub fill_missing: bool,
    #[serde(default = "fit_thetas")]
    pub theta: String,
    #[serde(default = "fit_phis")]
    pub phi: String,
    #[serde(default = "fit_models")]
    pub models: String,
    #[serde(default = "both")]
    pub forms: String,
    #[serde(default = "g1")]
    pub target: String,
    #[serde(default = "exact")]
    pub method: String,
    #[serde(default = "res")]
    pub resolution: u32,
    pub target_error: Option<f64>,
    #[serde(default)]
    pub boundary: Option<String>,
    pub window: Option<f64>,
    #[serde(default = "bins_theta")]
    pub bins_theta: usize,
    #[serde(default = "bins_phi")]
    pub bins_phi: usize,
    /// K x L patches to fit apart too (`fit --patches`).
    #[serde(default)]
    pub patches: Option<String>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StudyJob {
    pub name: String,
    pub surface: Option<String>,
    #[serde(default)]
    pub split: Split,
    #[serde(default)]
    pub fill_missing: bool,
    pub theta: String,
    #[serde(default = "zero")]
    pub phi: String,
    pub resolutions: Vec<u32>,
    #[serde(default)]
    pub boundary: Option<String>,
    pub window: Option<f64>,
    pub target_error: Option<f64>,
}

fn zero() -> String {
    "0".into()
}
fn exact() -> String {
    "exact".into()
}
fn res() -> u32 {
    4096
}
fn fit_thetas() -> String {
    crate::study::fit::DEFAULT_THETAS.into()
}
fn fit_phis() -> String {
    crate::study::fit::DEFAULT_PHIS.into()
}
fn fit_models() -> String {
    "beckmann,ggx".into()
}
fn both() -> String {
    "both".into()
}
fn g1() -> String {
    "g1".into()
}
fn bins_theta() -> usize {
    9
}
fn bins_phi() -> usize {
    12
}

pub fn methods(s: &str) -> Result<Methods> {
    Methods::from_name(s)
        .ok_or_else(|| Error::param(Param::Method, s, "expected exact, raster or both"))
}

fn boundary(b: &Option<String>, window: Option<f64>) -> Result<BoundaryMode> {
    match (b.as_deref(), window) {
        (None | Some("none"), None) => Ok(BoundaryMode::None),
        (None | Some("window"), w) => BoundaryMode::from_settings(w.or(Some(f64::NAN)), false),
        (Some("periodic"), w) => BoundaryMode::from_settings(w, true),
        (Some("none"), Some(_)) => Err(Error::param(
            Param::Boundary,
            "none",
            "a window fraction is set, but the boundary is none",
        )),
        (Some(other), _) => Err(Error::param(
            Param::Boundary,
            other,
            "expected none, periodic or window",
        )),
    }
}

/// What happened to each job.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Outcome {
    Done(String),
    Skipped(String),
    Deferred(String),
}

/// Runs the unfinished jobs (at most `limit` of them), in file order.
pub fn run(file: &Path, out: Option<&Path>, limit: Option<usize>) -> Result<Vec<Outcome>> {
    let name = file.display().to_string();
    let text = std::fs::read_to_string(file)
        .map_err(|e| Error::new(&name, format!("cannot read ({e})")))?;
    let batch: BatchFile = toml::from_str(&text)
        .map_err(|e| Error::new(&name, format!("not a valid batch file: {}", e.message())))?;
    let out = out
        .map(Path::to_path_buf)
        .or(batch.out.clone())
        .unwrap_or_else(|| PathBuf::from("facetvis-out"));
    let mut names: Vec<&str> = batch
        .sweep
        .iter()
        .map(|j| j.name.as_str())
        .chain(batch.study.iter().map(|j| j.name.as_str()))
        .chain(batch.fit.iter().map(|j| j.name.as_str()))
        .collect();
    names.sort_unstable();
    if let Some(w) = names.windows(2).find(|w| w[0] == w[1]) {
        return Err(Error::new(&name, format!("two jobs are named '{}'", w[0])));
    }
    if let Some(bad) = names
        .iter()
        .find(|n| n.is_empty() || n.contains(['/', '\\']) || **n == "." || **n == "..")
    {
        return Err(Error::new(
            &name,
            format!("job name '{bad}' is not a plain folder name"),
        ));
    }
    report::atomic::ensure_dir(&out)?;
    let mut outcomes = vec![];
    let mut ran = 0;
    // The device is acquired once, when the first job that rasterizes runs.
    let mut device = LazyGpu(None);
    // Fits first: a sweep of the same file may draw their models.
    for job in &batch.fit {
        let in_job = in_job(&name, &job.name);
        let dir = out.join(&job.name);
        let (s, sname, surf) = job_surface(job.surface.as_deref(), job.split, job.fill_missing)?;
        let cfg = fit_config(job).map_err(&in_job)?;
        let done = read_record::<FitRecord>(&dir.join("fit.json"))
            .is_some_and(|r| r.info.surface == surf && same_fit(&r, &cfg));
        if !should_run(done, limit, ran, &job.name, &mut outcomes) {
            continue;
        }
        let raster = cfg.method == crate::method::Method::Raster;
        let rec = crate::study::fit::run(&s, sname, &cfg, device.get(raster)?, &Bar::default())
            .map_err(&in_job)?;
        report::write_fit(&dir, &rec)?;
        ran += 1;
        outcomes.push(Outcome::Done(job.name.clone()));
    }
    for job in &batch.sweep {
        let in_job = in_job(&name, &job.name);
        let dir = out.join(&job.name);
        let (s, sname, surf) = job_surface(job.surface.as_deref(), job.split, job.fill_missing)?;
        let cfg = sweep_config(job).map_err(&in_job)?;
        let done = read_record::<SweepRecord>(&dir.join("sweep.json"))
            .is_some_and(|r| r.info.surface == surf && same_sweep(&r, &cfg));
        if !should_run(done, limit, ran, &job.name, &mut outcomes) {
            continue;
        }
        let rec = crate::study::sweep::run(
            &s,
            sname,
            &cfg,
            device.get(cfg.methods.raster)?,
            &Bar::default(),
        )
        .map_err(&in_job)?;
        report::write_sweep(&dir, &rec)?;
        ran += 1;
        outcomes.push(Outcome::Done(job.name.clone()));
    }
    for job in &batch.study {
        let in_job = in_job(&name, &job.name);
        let dir = out.join(&job.name);
        let (s, sname, surf) = job_surface(job.surface.as_deref(), job.split, job.fill_missing)?;
        let cfg = study_config(job).map_err(&in_job)?;
        let done = read_record::<StudyRecord>(&dir.join("study.json")).is_some_and(|r| {
            r.info.surface == surf
                && r.info.theta_deg == cfg.thetas
                && r.info.phi_deg == cfg.phis
                && r.info.resolutions == cfg.resolutions
                && r.info.boundary == cfg.boundary
                && r.summary.target_error == cfg.target_error
        });
        if !should_run(done, limit, ran, &job.name, &mut outcomes) {
            continue;
        }
        let gpu = device.get(true)?.expect("acquired when needed");
        let rec = crate::study::resolution::run(&s, sname, &cfg, gpu, &Bar::default())
            .map_err(&in_job)?;
        report::write_study(&dir, &rec)?;
        ran += 1;
        outcomes.push(Outcome::Done(job.name.clone()));
    }
    Ok(outcomes)
}

fn sweep_config(job: &SweepJob) -> Result<SweepConfig> {
    Ok(SweepConfig {
        thetas: parse_angles(Param::Thetas, &job.theta)?,
        phis: parse_angles(Param::Phis, &job.phi)?,
        methods: match job.method.as_str() {
            "auto" => Methods::RASTER,
            m => methods(m)?,
        },
        resolution: job.resolution,
        target_error: job.target_error,
        boundary: boundary(&job.boundary, job.window)?,
        shard: Shard::WHOLE,
        models: job.models.as_deref().map(report::read_models).transpose()?,
        auto: job.method == "auto",
        estimate: job.estimate,
    })
}

fn fit_config(job: &FitJob) -> Result<FitConfig> {
    let method = crate::method::Method::from_name(&job.method)
        .ok_or_else(|| Error::param(Param::Method, &job.method, "expected exact or raster"))?;
    Ok(FitConfig {
        thetas: parse_angles(Param::Thetas, &job.theta)?,
        phis: parse_angles(Param::Phis, &job.phi)?,
        method,
        resolution: job.resolution,
        target_error: job.target_error,
        boundary: boundary(&job.boundary, job.window)?,
        target: Target::from_name(&job.target).ok_or_else(|| {
            Error::param(Param::FitTarget, &job.target, "expected g1, ndf or both")
        })?,
        models: crate::study::fit::parse_models(&job.models)?,
        forms: crate::study::fit::forms_from_name(&job.forms).ok_or_else(|| {
            Error::param(
                Param::Models,
                &job.forms,
                "forms: expected iso, aniso or both",
            )
        })?,
        bins: crate::study::normals::NormalBins {
            n_theta: job.bins_theta,
            n_phi: job.bins_phi,
        },
        patches: job.patches.as_deref().map(str::parse).transpose()?,
    })
}

/// Whether a fit record was made with these parameters (the models and forms it holds).
fn same_fit(r: &FitRecord, c: &FitConfig) -> bool {
    let mut held: Vec<_> = r.fits.iter().map(|f| (f.model, f.form)).collect();
    let mut asked: Vec<_> = c
        .models
        .iter()
        .flat_map(|m| c.forms.iter().map(move |f| (*m, *f)))
        .collect();
    held.sort_by_key(|x| format!("{x:?}"));
    asked.sort_by_key(|x| format!("{x:?}"));
    r.info.theta_deg == c.thetas
        && r.info.phi_deg == c.phis
        && r.info.boundary == c.boundary
        && r.target == c.target
        && (c.target == Target::Ndf || r.info.methods == vec![c.method])
        && held == asked
        && r.error_model.as_ref().map(|m| m.target_error) == c.target_error
}

fn study_config(job: &StudyJob) -> Result<StudyConfig> {
    let cfg = StudyConfig {
        thetas: parse_angles(Param::Thetas, &job.theta)?,
        phis: parse_angles(Param::Phis, &job.phi)?,
        resolutions: job.resolutions.clone(),
        boundary: boundary(&job.boundary, job.window)?,
        target_error: job.target_error,
    };
    cfg.validate()?;
    Ok(cfg)
}

/// A job's errors as the batch file says them: `FILE: job NAME: key value: problem`.
fn in_job<'a>(file: &'a str, job: &'a str) -> impl Fn(Error) -> Error + 'a {
    move |e| match e {
        Error::Param {
            param,
            value,
            problem,
        } => {
            let key = key(param);
            let at = if value.is_empty() {
                key.to_string()
            } else {
                format!("{key} = {value}")
            };
            Error::new(format!("{file}: job {job}: {at}"), problem)
        }
        other => other,
    }
}

/// The batch file's key that sets a parameter.
fn key(p: Param) -> &'static str {
    match p {
        Param::Theta | Param::Thetas => "theta",
        Param::Phi | Param::Phis => "phi",
        Param::Resolution => "resolution",
        Param::Resolutions => "resolutions",
        Param::TargetError => "target_error",
        Param::Window => "window",
        Param::Boundary | Param::Periodic => "boundary",
        Param::Method => "method",
        Param::Models => "models",
        Param::FitTarget => "target",
        other => other.name(),
    }
}

/// The batch's one device, acquired on first use.
struct LazyGpu(Option<crate::raster::Gpu>);

impl LazyGpu {
    fn get(&mut self, needed: bool) -> Result<Option<&crate::raster::Gpu>> {
        if needed && self.0.is_none() {
            self.0 = Some(crate::raster::Gpu::acquire(None)?);
        }
        Ok(if needed { self.0.as_ref() } else { None })
    }
}

/// A job's surface, the name it is recorded under, and its record (content hash, meshing).
fn job_surface(
    spec: Option<&str>,
    split: Split,
    fill_missing: bool,
) -> Result<(
    crate::surface::Surface,
    &str,
    crate::study::provenance::SurfaceInfo,
)> {
    let opts = LoadOptions {
        split,
        fill_missing,
        ..LoadOptions::default()
    };
    let s = load(spec, &opts)?;
    let name = spec.unwrap_or(crate::surface::spec::DEFAULT_SURFACE);
    let info = crate::study::provenance::SurfaceInfo::new(name, &s);
    Ok((s, name, info))
}

/// Whether a job runs now: not when finished (skipped) or past `--limit` (deferred).
fn should_run(
    done: bool,
    limit: Option<usize>,
    ran: usize,
    name: &str,
    outcomes: &mut Vec<Outcome>,
) -> bool {
    if done {
        outcomes.push(Outcome::Skipped(name.to_string()));
        false
    } else if limit.is_some_and(|l| ran >= l) {
        outcomes.push(Outcome::Deferred(name.to_string()));
        false
    } else {
        true
    }
}

fn same_sweep(r: &SweepRecord, c: &SweepConfig) -> bool {
    r.shard.is_none()
        && r.info.theta_deg == c.thetas
        && r.info.phi_deg == c.phis
        && r.info.methods == c.methods.list()
        && r.info.boundary == c.boundary
        && r.error_model.as_ref().map(|m| m.target_error) == c.target_error
        && (!c.methods.raster
            || c.target_error.is_some()
            || r.info.resolutions == vec![c.resolution])
        // A job asking for estimates is not done by a record without them.
        && (!(c.estimate && c.methods.raster) || r.rows.iter().any(|x| x.estimated_error.is_some()))
}

fn read_record<T: serde::de::DeserializeOwned>(p: &Path) -> Option<T> {
    serde_json::from_slice(&std::fs::read(p).ok()?).ok()
}
