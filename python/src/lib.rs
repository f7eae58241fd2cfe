//! The Python package's native module (`facetvis._facetvis`): a driver over the library, as the
//! CLI is one. Every computation is the library's, with the GIL released while it runs; this
//! file only turns Python arguments into the library's configurations, its records into numpy
//! arrays and dicts, and its errors into Python exceptions that carry the same one-line
//! message, with parameters named by their keyword arguments.

use std::sync::{Arc, OnceLock};

use numpy::{IntoPyArray, PyArray1, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::exceptions::{PyFileNotFoundError, PyOSError, PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

use facetvis::boundary::BoundaryMode;
use facetvis::direction::Direction;
use facetvis::error::{Error, Param};
use facetvis::raster::Gpu;
use facetvis::study::Methods;
use facetvis::surface::height_grid::{HeightGrid, Split};
use facetvis::surface::spec::{self, LoadOptions};
use facetvis::surface::Surface as Mesh;

/// A library error as this package says it: parameters by their keyword arguments; files as
/// `OSError` (`FileNotFoundError` for a missing one), the device as `RuntimeError`, everything
/// else a caller can fix as `ValueError`.
fn py_err(e: Error) -> PyErr {
    match &e {
        Error::Param {
            param,
            value,
            problem,
        } => {
            let k = keyword(*param);
            let msg = if value.is_empty() {
                format!("{k}: {problem}")
            } else {
                format!("{k}={value}: {problem}")
            };
            PyValueError::new_err(msg)
        }
        Error::Missing { .. } => PyFileNotFoundError::new_err(e.to_string()),
        Error::File { .. } => PyOSError::new_err(e.to_string()),
        Error::Device { .. } => PyRuntimeError::new_err(e.to_string()),
        Error::Input { .. } | Error::Checksum { .. } => PyValueError::new_err(e.to_string()),
    }
}

/// The keyword argument that sets a parameter.
fn keyword(p: Param) -> &'static str {
    match p {
        Param::Theta | Param::Thetas => "theta",
        Param::Phi | Param::Phis => "phi",
        Param::Resolution => "resolution",
        Param::Resolutions => "resolutions",
        Param::TargetError => "target_error",
        Param::Window => "window",
        Param::Boundary => "boundary/window",
        Param::Periodic => "boundary='periodic'",
        Param::NormalBins => "bins_theta/bins_phi",
        Param::Shard => "shard",
        Param::Adapter => "FACETVIS_ADAPTER",
        Param::Method => "method",
        Param::Models => "models",
        Param::FitTarget => "target",
        Param::Renderer => "export",
        Param::Patches => "patches",
        Param::Scales => "scales",
        Param::Areas => "areas",
        Param::Tolerance => "tolerance",
        Param::Tiles => "tiles",
    }
}

/// `a` as a 2-D float64 array: any real dtype (floating, signed or unsigned integers) is
/// converted, copying only where it is not float64 already; complex, boolean, object or text
/// arrays are refused by their dtype, as are arrays of another rank.
fn real_2d<'py>(what: &str, a: &Bound<'py, PyAny>) -> PyResult<PyReadonlyArray2<'py, f64>> {
    let np = a.py().import("numpy")?;
    let arr = np.call_method1("asarray", (a,))?;
    let dtype = arr.getattr("dtype")?;
    let kind: String = dtype.getattr("kind")?.extract()?;
    if !matches!(kind.as_str(), "f" | "i" | "u") {
        return Err(value_err(
            what,
            format!(
                "dtype {}: expected real numbers (a float or integer array)",
                dtype.str()?
            ),
        ));
    }
    let ndim: usize = arr.getattr("ndim")?.extract()?;
    if ndim != 2 {
        return Err(value_err(what, format!("{ndim} dimensions: expected 2")));
    }
    np.call_method1("asarray", (arr, "float64"))?.extract()
}

fn value_err(what: &str, problem: impl std::fmt::Display) -> PyErr {
    PyValueError::new_err(format!("{what}: {problem}"))
}

/// The process's one Vulkan device, acquired on first use (the adapter whose name contains
/// `FACETVIS_ADAPTER`, else the first); a failure is kept and reported on every use.
fn gpu() -> PyResult<&'static Gpu> {
    static GPU: OnceLock<Result<Gpu, Error>> = OnceLock::new();
    let got = GPU.get_or_init(|| Gpu::acquire(std::env::var("FACETVIS_ADAPTER").ok().as_deref()));
    got.as_ref().map_err(|e| py_err(e.clone()))
}

/// The device where `raster` asks for one.
fn gpu_if(raster: bool) -> PyResult<Option<&'static Gpu>> {
    if raster {
        gpu().map(Some)
    } else {
        Ok(None)
    }
}

fn methods(method: &str, both: bool) -> PyResult<Methods> {
    Methods::from_name(method)
        .filter(|m| both || *m != Methods::BOTH)
        .ok_or_else(|| {
            value_err(
                &format!("method='{method}'"),
                if both {
                    "expected 'exact', 'raster' or 'both'"
                } else {
                    "expected 'exact' or 'raster'"
                },
            )
        })
}

/// As [`methods`], with 'auto' too (for `g1` and `sweep`): the methods to run and whether
/// the library chooses between them (its calibration needs the raster).
fn methods_or_auto(method: &str, both: bool) -> PyResult<(Methods, bool)> {
    match method {
        "auto" => Ok((Methods::RASTER, true)),
        m => Ok((methods(m, both)?, false)),
    }
}

fn boundary(boundary: &str, window: Option<f64>) -> PyResult<BoundaryMode> {
    let periodic = match boundary {
        "none" => false,
        "periodic" => true,
        b => {
            return Err(value_err(
                &format!("boundary='{b}'"),
                "expected 'none' or 'periodic'",
            ))
        }
    };
    BoundaryMode::from_settings(window, periodic).map_err(py_err)
}

fn direction(theta: f64, phi: f64) -> PyResult<Direction> {
    Direction::new(theta, phi).map_err(py_err)
}

fn split(s: &str) -> PyResult<Split> {
    match s {
        "anti" => Ok(Split::Anti),
        "main" => Ok(Split::Main),
        "centre" | "center" => Ok(Split::Centre),
        _ => Err(value_err(
            &format!("split='{s}'"),
            "expected 'anti', 'main' or 'centre'",
        )),
    }
}

/// A Serialize value as the Python object `json.loads` makes of it.
fn to_py<'py>(py: Python<'py>, v: &impl serde::Serialize) -> PyResult<Bound<'py, PyAny>> {
    let text = serde_json::to_string(v).map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
    py.import("json")?.call_method1("loads", (text,))
}

/// Records' rows as a dict of equal-length columns, exactly the columns of the CSV file the
/// CLI writes of them (the library's own CSV text, read back): numbers as float64 arrays
/// (an empty cell as NaN), text as lists of str.
fn columns<'py>(py: Python<'py>, rows: &[impl serde::Serialize]) -> PyResult<Bound<'py, PyDict>> {
    let text = facetvis::report::csv_bytes(rows, "rows").map_err(py_err)?;
    let mut r = csv::Reader::from_reader(&text[..]);
    let header: Vec<String> = r
        .headers()
        .map_err(|e| PyRuntimeError::new_err(e.to_string()))?
        .iter()
        .map(str::to_string)
        .collect();
    let records: Vec<csv::StringRecord> = r
        .records()
        .collect::<Result<_, _>>()
        .map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
    let out = PyDict::new(py);
    for (k, name) in header.iter().enumerate() {
        let cells: Vec<&str> = records.iter().map(|rec| rec.get(k).unwrap_or("")).collect();
        let numbers: Option<Vec<f64>> = cells
            .iter()
            .map(|c| {
                if c.is_empty() {
                    Some(f64::NAN)
                } else {
                    c.parse().ok()
                }
            })
            .collect();
        match numbers {
            Some(col) => out.set_item(name, col.into_pyarray(py))?,
            None => out.set_item(name, PyList::new(py, cells)?)?,
        }
    }
    Ok(out)
}

/// One direction's G1 by one method, as `facetvis masking --json` reports it, with each
/// facet's visible area.
#[pyclass(module = "facetvis", get_all, frozen)]
struct G1Result {
    /// 'exact' or 'raster'.
    method: String,
    theta: f64,
    phi: f64,
    /// Σ visible / Σ projected front-facing area; None where nothing faces the viewer.
    g1: Option<f64>,
    visible_area: f64,
    projected_area: f64,
    /// Exact: the certified bound on |visible_area − exact|.
    error_bound: Option<f64>,
    /// Exact: the certified bound on |g1 − exact G1|.
    g1_bound: Option<f64>,
    seconds: f64,
    /// Raster: the side of the image in pixels.
    resolution: Option<u32>,
    /// Raster with a target error: the error the measured model predicts.
    predicted_error: Option<f64>,
    /// Raster with `estimate=True`: the error estimated from a second count with the pixel
    /// grid moved by half a pixel; an estimate, not a bound.
    estimated_error: Option<f64>,
    adapter: Option<String>,
    boundary: String,
    counted_facets: usize,
    /// Each facet's visible projected area (0 where it does not count), float64.
    per_facet_visible: Py<PyArray1<f64>>,
    /// The whole library call: the measurement and what it needs around it (the boundary
    /// resolved, the mesh uploaded for the raster); the rest of a call's time is the binding's.
    library_seconds: f64,
}

#[pymethods]
impl G1Result {
    fn __repr__(&self) -> String {
        let g1 = self.g1.map_or("None".to_string(), |g| g.to_string());
        format!(
            "G1Result(method='{}', theta={}, phi={}, g1={g1})",
            self.method, self.theta, self.phi
        )
    }
}

/// A surface: a triangle mesh, from a file, a generator, a height array or vertex and
/// triangle arrays.
#[pyclass(module = "facetvis", frozen)]
struct Surface {
    mesh: Arc<Mesh>,
    name: String,
}

impl Surface {
    fn of(mesh: Mesh, name: String) -> Surface {
        Surface {
            mesh: Arc::new(mesh),
            name,
        }
    }
}

#[pymethods]
impl Surface {
    /// Reads any surface file facetvis reads (OBJ, PNG/TIFF heightmap, X3P, SUR, PLU, OPD,
    /// MetroPro DAT, AL3D). Grid files: `split` cuts the cells ('anti', 'main', 'centre') and
    /// `fill_missing` fills missing points instead of leaving out the facets that touch them.
    #[staticmethod]
    #[allow(clippy::too_many_arguments)]
    #[pyo3(signature = (path, split="anti", fill_missing=false, up="z", spacing=(1.0, 1.0), height_scale=1.0, checksum=true))]
    fn open(
        py: Python<'_>,
        path: std::path::PathBuf,
        split: &str,
        fill_missing: bool,
        up: &str,
        spacing: (f64, f64),
        height_scale: f64,
        checksum: bool,
    ) -> PyResult<Surface> {
        let opts = LoadOptions {
            up: match up {
                "z" => facetvis::surface::obj::Up::Z,
                "y" => facetvis::surface::obj::Up::Y,
                u => return Err(value_err(&format!("up='{u}'"), "expected 'z' or 'y'")),
            },
            heightmap: facetvis::surface::heightmap::HeightmapScale {
                dx: spacing.0,
                dy: spacing.1,
                height_scale,
            },
            split: self::split(split)?,
            fill_missing,
            skip_checksum: !checksum,
        };
        let name = path.display().to_string();
        if spec::Generator::parse(&name).map_err(py_err)?.is_some() {
            return Err(value_err(
                &name,
                "a generator spec, not a file: use Surface.generate",
            ));
        }
        let mesh = py
            .detach(|| spec::load(Some(&name), &opts))
            .map_err(py_err)?;
        Ok(Surface::of(mesh, name))
    }

    /// A grid heightfield from heights `z[j, i]` at (i·dx, j·dy): shape (ny, nx), any real
    /// dtype (converted to float64), NaN where a point is missing (as X3P stores them).
    #[staticmethod]
    #[pyo3(signature = (z, dx, dy=None, split="anti", fill_missing=false, name="heights"))]
    fn from_heights(
        py: Python<'_>,
        z: &Bound<'_, PyAny>,
        dx: f64,
        dy: Option<f64>,
        split: &str,
        fill_missing: bool,
        name: &str,
    ) -> PyResult<Surface> {
        let z = real_2d("z", z)?;
        let shape = z.shape();
        let (ny, nx) = (shape[0], shape[1]);
        let heights: Vec<f64> = match z.as_slice() {
            Ok(s) => s.to_vec(),
            Err(_) => z.as_array().iter().copied().collect(),
        };
        let opts = LoadOptions {
            split: self::split(split)?,
            fill_missing,
            ..LoadOptions::default()
        };
        let name = name.to_string();
        let mesh = py
            .detach(|| {
                let g = HeightGrid::new(&name, nx, ny, dx, dy.unwrap_or(dx), heights)?;
                spec::grid_surface(&name, g, &opts, None)
            })
            .map_err(py_err)?;
        Ok(Surface::of(mesh, name))
    }

    /// A mesh from `vertices` (N, 3) float64 and `triangles` (M, 3) integer indices
    /// (counter-clockwise seen from above).
    #[staticmethod]
    #[pyo3(signature = (vertices, triangles, name="mesh"))]
    fn from_mesh(
        vertices: &Bound<'_, PyAny>,
        triangles: &Bound<'_, PyAny>,
        name: &str,
    ) -> PyResult<Surface> {
        let vertices = real_2d("vertices", vertices)?;
        if vertices.shape()[1] != 3 {
            return Err(value_err(
                "vertices",
                format!("shape {:?}: expected (N, 3)", vertices.shape()),
            ));
        }
        let t: PyReadonlyArray2<'_, i64> = triangles
            .call_method1("astype", ("int64", "C", "same_kind"))
            .and_then(|a| a.extract())
            .map_err(|e| {
                value_err(
                    "triangles",
                    format!("expected an (M, 3) integer array ({e})"),
                )
            })?;
        if t.shape()[1] != 3 {
            return Err(value_err(
                "triangles",
                format!("shape {:?}: expected (M, 3)", t.shape()),
            ));
        }
        let v = vertices.as_array();
        let positions: Vec<[f64; 3]> = v.rows().into_iter().map(|r| [r[0], r[1], r[2]]).collect();
        let n = positions.len() as i64;
        let mut tris = Vec::with_capacity(t.shape()[0]);
        for (k, r) in t.as_array().rows().into_iter().enumerate() {
            if r.iter().any(|&i| i < 0 || i >= n) {
                return Err(value_err(
                    "triangles",
                    format!("row {k} names a vertex outside 0..{n}"),
                ));
            }
            tris.push([r[0] as u32, r[1] as u32, r[2] as u32]);
        }
        let mesh = Mesh::new(name, positions, tris, None).map_err(py_err)?;
        Ok(Surface::of(mesh, name.to_string()))
    }

    /// A built-in generator spec, e.g. 'gaussian:n=256,alpha=0.5'.
    #[staticmethod]
    fn generate(py: Python<'_>, spec: &str) -> PyResult<Surface> {
        if spec::Generator::parse(spec).map_err(py_err)?.is_none() {
            return Err(value_err(
                spec,
                format!("not a generator ({})", spec::GENERATORS),
            ));
        }
        let mesh = py
            .detach(|| spec::load(Some(spec), &LoadOptions::default()))
            .map_err(py_err)?;
        Ok(Surface::of(mesh, spec.to_string()))
    }

    /// What `facetvis info --json` reports: facets, bounds, slopes, covariance, grid, scan
    /// metadata.
    fn info<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let i = py.detach(|| facetvis::surface::stats::info(&self.name, &self.mesh));
        to_py(py, &i)
    }

    /// The grid's heights `z[j, i]`, shape (ny, nx), NaN where missing; only grid surfaces.
    fn heights<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let g = self.mesh.grid.as_ref().ok_or_else(|| {
            value_err(&self.name, "not a grid surface: it has no heights to give")
        })?;
        let flat = g.grid.z.clone().into_pyarray(py);
        flat.call_method1("reshape", ((g.grid.ny, g.grid.nx),))
    }

    /// The number of facets (triangles).
    #[getter]
    fn facets(&self) -> usize {
        self.mesh.facet_count()
    }

    /// G1 of direction (theta, phi), degrees, by `method` ('exact' or 'raster'); `boundary`
    /// 'none' or 'periodic', or a `window` fraction; the raster at `resolution`² or at the
    /// resolution `target_error` picks.
    #[pyo3(signature = (theta, phi=0.0, method="exact", boundary="none", window=None, resolution=4096, target_error=None, estimate=false))]
    #[allow(clippy::too_many_arguments)]
    fn g1(
        &self,
        py: Python<'_>,
        theta: f64,
        phi: f64,
        method: &str,
        boundary: &str,
        window: Option<f64>,
        resolution: u32,
        target_error: Option<f64>,
        estimate: bool,
    ) -> PyResult<G1Result> {
        let (methods, auto) = methods_or_auto(method, false)?;
        let cfg = facetvis::study::masking::MaskingConfig {
            direction: direction(theta, phi)?,
            methods,
            boundary: self::boundary(boundary, window)?,
            resolution,
            target_error,
            auto,
            estimate,
        };
        let gpu = gpu_if(cfg.methods.raster)?;
        let t0 = std::time::Instant::now();
        let mut rows = py
            .detach(|| facetvis::study::masking::run(&self.mesh, &self.name, &cfg, gpu))
            .map_err(py_err)?;
        let library_seconds = t0.elapsed().as_secs_f64();
        let r = rows.pop().expect("one method, one row");
        let m = r.measurement;
        Ok(G1Result {
            method: m.method.name().to_string(),
            theta: m.theta_deg,
            phi: m.phi_deg,
            g1: m.g1,
            visible_area: m.visible_area,
            projected_area: m.projected_area,
            error_bound: m.error_bound,
            g1_bound: m.g1_bound,
            seconds: m.seconds,
            resolution: m.resolution,
            predicted_error: m.predicted_error,
            estimated_error: m.estimated_error,
            adapter: m.adapter,
            boundary: m.boundary,
            counted_facets: m.counted_facets,
            per_facet_visible: r.per_facet_visible.into_pyarray(py).unbind(),
            library_seconds,
        })
    }

    /// A sweep over every (theta, phi) pair (degrees): a dict of equal-length columns, those
    /// of `sweep.csv` (`pandas.DataFrame(t)` works).
    #[pyo3(signature = (theta, phi=vec![0.0], method="both", boundary="none", window=None, resolution=4096, target_error=None, estimate=false))]
    #[allow(clippy::too_many_arguments)]
    fn sweep<'py>(
        &self,
        py: Python<'py>,
        theta: Vec<f64>,
        phi: Vec<f64>,
        method: &str,
        boundary: &str,
        window: Option<f64>,
        resolution: u32,
        target_error: Option<f64>,
        estimate: bool,
    ) -> PyResult<Bound<'py, PyDict>> {
        let (methods, auto) = methods_or_auto(method, true)?;
        let cfg = facetvis::study::sweep::SweepConfig {
            thetas: theta,
            phis: phi,
            methods,
            auto,
            resolution,
            target_error,
            boundary: self::boundary(boundary, window)?,
            shard: facetvis::study::grid::Shard::WHOLE,
            models: None,
            estimate,
        };
        let gpu = gpu_if(cfg.methods.raster)?;
        let silent = facetvis::study::progress::Silent;
        let rec = py
            .detach(|| facetvis::study::sweep::run(&self.mesh, &self.name, &cfg, gpu, &silent))
            .map_err(py_err)?;
        columns(py, &rec.rows)
    }

    /// Per-normal quantities from direction (theta, phi): per bin of normals, G1(ωo, ωm),
    /// D and D_ωo, as the columns of `normals.csv`.
    #[pyo3(signature = (theta, phi=0.0, bins_theta=9, bins_phi=12, method="exact", boundary="none", window=None, resolution=4096))]
    #[allow(clippy::too_many_arguments)]
    fn normals<'py>(
        &self,
        py: Python<'py>,
        theta: f64,
        phi: f64,
        bins_theta: usize,
        bins_phi: usize,
        method: &str,
        boundary: &str,
        window: Option<f64>,
        resolution: u32,
    ) -> PyResult<Bound<'py, PyDict>> {
        let cfg = facetvis::study::normals::NormalsConfig {
            direction: direction(theta, phi)?,
            methods: methods(method, true)?,
            bins: facetvis::study::normals::NormalBins {
                n_theta: bins_theta,
                n_phi: bins_phi,
            },
            boundary: self::boundary(boundary, window)?,
            resolution,
            models: None,
        };
        let gpu = gpu_if(cfg.methods.raster)?;
        let rec = py
            .detach(|| facetvis::study::normals::run(&self.mesh, &self.name, &cfg, gpu))
            .map_err(py_err)?;
        columns(py, &rec.rows)
    }

    /// G2 of `view` and `light`, each (theta, phi) in degrees, normalized as G1: a dict per
    /// method, as `facetvis g2 --json` prints them.
    #[pyo3(signature = (view, light, method="exact", boundary="none", window=None, resolution=4096))]
    #[allow(clippy::too_many_arguments)]
    fn g2<'py>(
        &self,
        py: Python<'py>,
        view: (f64, f64),
        light: (f64, f64),
        method: &str,
        boundary: &str,
        window: Option<f64>,
        resolution: u32,
    ) -> PyResult<Bound<'py, PyAny>> {
        let cfg = facetvis::study::g2::G2Config {
            view: direction(view.0, view.1)?,
            lights: vec![direction(light.0, light.1)?],
            methods: methods(method, true)?,
            boundary: self::boundary(boundary, window)?,
            resolution,
            models: None,
        };
        let gpu = gpu_if(cfg.methods.raster)?;
        let silent = facetvis::study::progress::Silent;
        let rec = py
            .detach(|| facetvis::study::g2::run(&self.mesh, &self.name, &cfg, gpu, &silent))
            .map_err(py_err)?;
        if rec.rows.len() == 1 {
            to_py(py, &rec.rows[0])
        } else {
            to_py(py, &rec.rows)
        }
    }

    /// The `render` picture of direction (theta, phi): an (H, W, 3) uint8 array, each facet
    /// coloured by its visible fraction (`resolution` is the canvas width).
    #[pyo3(signature = (theta, phi=0.0, method="exact", boundary="none", window=None, resolution=1024))]
    #[allow(clippy::too_many_arguments)]
    fn render<'py>(
        &self,
        py: Python<'py>,
        theta: f64,
        phi: f64,
        method: &str,
        boundary: &str,
        window: Option<f64>,
        resolution: u32,
    ) -> PyResult<Bound<'py, PyAny>> {
        use facetvis::report::render;
        let dir = direction(theta, phi)?;
        let raster = methods(method, false)?.raster;
        let mode = self::boundary(boundary, window)?;
        render::check_size(resolution).map_err(py_err)?;
        let gpu = gpu_if(raster)?;
        let (s, name) = (&self.mesh, &self.name);
        let png = py
            .detach(|| {
                let area = render::view_area(resolution);
                let p = facetvis::study::picture::measure(s, name, dir, mode, gpu, area)?;
                render::picture_png(name, s, &p, dir, mode, resolution)
            })
            .map_err(py_err)?;
        let img = image::load_from_memory(&png)
            .map_err(|e| PyRuntimeError::new_err(e.to_string()))?
            .into_rgb8();
        let (w, h) = img.dimensions();
        let flat = img.into_raw().into_pyarray(py);
        flat.call_method1("reshape", ((h as usize, w as usize, 3usize),))
    }

    /// Fits Beckmann and GGX (isotropic and anisotropic) to this surface's G1 on the
    /// (theta, phi) grid, to its normal distribution, or both (`target` 'g1', 'ndf',
    /// 'both'): the records `facetvis fit --json` prints, one dict per fit. With `patches`
    /// (K, L): a dict of those "fits" and fit.json's "patches" block, whose "values" holds
    /// each fitted parameter per patch as an (L, K) array (row j, column i). With `scales`
    /// [1, 2, …]: "scales" too, the `fit --scales` record (scales.json).
    #[pyo3(signature = (theta=None, phi=None, models="beckmann,ggx", forms="both", target="g1", method="exact", boundary="none", window=None, resolution=4096, target_error=None, bins_theta=9, bins_phi=12, patches=None, scales=None))]
    #[allow(clippy::too_many_arguments)]
    fn fit<'py>(
        &self,
        py: Python<'py>,
        theta: Option<Vec<f64>>,
        phi: Option<Vec<f64>>,
        models: &str,
        forms: &str,
        target: &str,
        method: &str,
        boundary: &str,
        window: Option<f64>,
        resolution: u32,
        target_error: Option<f64>,
        bins_theta: usize,
        bins_phi: usize,
        patches: Option<(usize, usize)>,
        scales: Option<Vec<usize>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let scales: Option<facetvis::study::scales::Scales> = scales
            .map(|v| {
                let t: Vec<String> = v.iter().map(|k| k.to_string()).collect();
                t.join(",").parse()
            })
            .transpose()
            .map_err(py_err)?;
        use facetvis::study::fit::{self, FitConfig, Target};
        let grid = facetvis::study::grid::parse_angles;
        let m = methods(method, false)?;
        let cfg = FitConfig {
            thetas: match theta {
                Some(t) => t,
                None => grid(Param::Thetas, fit::DEFAULT_THETAS).map_err(py_err)?,
            },
            phis: match phi {
                Some(p) => p,
                None => grid(Param::Phis, fit::DEFAULT_PHIS).map_err(py_err)?,
            },
            method: if m.raster {
                facetvis::method::Method::Raster
            } else {
                facetvis::method::Method::Exact
            },
            resolution,
            target_error,
            boundary: self::boundary(boundary, window)?,
            target: Target::from_name(target).ok_or_else(|| {
                value_err(
                    &format!("target='{target}'"),
                    "expected 'g1', 'ndf' or 'both'",
                )
            })?,
            models: fit::parse_models(models).map_err(py_err)?,
            forms: fit::forms_from_name(forms).ok_or_else(|| {
                value_err(
                    &format!("forms='{forms}'"),
                    "expected 'iso', 'aniso' or 'both'",
                )
            })?,
            bins: facetvis::study::normals::NormalBins {
                n_theta: bins_theta,
                n_phi: bins_phi,
            },
            patches: patches
                .map(|(k, l)| format!("{k}x{l}").parse())
                .transpose()
                .map_err(py_err)?,
        };
        facetvis::study::grid::directions(&cfg.thetas, &cfg.phis).map_err(py_err)?;
        let gpu = gpu_if(m.raster && cfg.target != Target::Ndf)?;
        let silent = facetvis::study::progress::Silent;
        let rec = py
            .detach(|| fit::run(&self.mesh, &self.name, &cfg, gpu, &silent))
            .map_err(py_err)?;
        let scaled = match &scales {
            Some(k) => Some(
                py.detach(|| {
                    facetvis::study::scales::run(
                        &self.mesh, &self.name, &cfg, k, &rec, gpu, &silent,
                    )
                })
                .map_err(py_err)?,
            ),
            None => None,
        };
        let out = PyDict::new(py);
        out.set_item("fits", to_py(py, &rec.fits)?)?;
        if let Some(r) = &scaled {
            // Each parameter over the scales as an array, beside the record.
            let block = to_py(py, r)?;
            let values = PyDict::new(py);
            for (n, t) in r.trends.iter().enumerate() {
                let form = t.form.word();
                let v: Vec<f64> = r.scales.iter().map(|k| k.fits[n].value).collect();
                let key = format!(
                    "{}_{form}_{}",
                    t.model.label().to_ascii_lowercase(),
                    t.parameter
                );
                values.set_item(key, v.into_pyarray(py))?;
            }
            let dx: Vec<f64> = r.scales.iter().map(|k| k.dx).collect();
            values.set_item("dx", dx.into_pyarray(py))?;
            block.set_item("values", values)?;
            out.set_item("scales", block)?;
        }
        let Some(p) = &rec.patches else {
            return match scaled {
                Some(_) => Ok(out.into_any()),
                None => to_py(py, &rec.fits),
            };
        };
        let block = to_py(py, p)?;
        let values = PyDict::new(py);
        for (n, f) in rec.fits.iter().enumerate() {
            let label = f.label().to_ascii_lowercase().replace(' ', "_");
            for (k, (name, _, _)) in f.named().into_iter().enumerate() {
                let v: Vec<f64> = p
                    .rows
                    .iter()
                    .map(|r| r.fits[n].params.named(&[None; 4])[k].1)
                    .collect();
                let a = v
                    .into_pyarray(py)
                    .call_method1("reshape", ((p.patches.ny, p.patches.nx),))?;
                values.set_item(format!("{label}_{name}"), a)?;
            }
        }
        block.set_item("values", values)?;
        out.set_item("patches", block)?;
        Ok(out.into_any())
    }

    fn __repr__(&self) -> String {
        format!(
            "Surface('{}', facets={})",
            self.name,
            self.mesh.facet_count()
        )
    }
}

/// Smith's G1 of an analytic model ('beckmann' or 'ggx') with roughness `alpha`, at polar
/// angles `theta` in radians (a float or an array): 1 / (1 + Λ).
#[pyfunction]
#[pyo3(signature = (model, alpha, theta))]
fn smith_g1<'py>(
    py: Python<'py>,
    model: &str,
    alpha: f64,
    theta: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyAny>> {
    use facetvis::study::smith::{beckmann_lambda, ggx_lambda};
    let lambda: fn(f64, f64) -> f64 = match model {
        "beckmann" => beckmann_lambda,
        "ggx" => ggx_lambda,
        m => {
            return Err(value_err(
                &format!("model='{m}'"),
                "expected 'beckmann' or 'ggx'",
            ))
        }
    };
    if !(alpha > 0.0 && alpha.is_finite()) {
        return Err(value_err(&format!("alpha={alpha}"), "must be positive"));
    }
    let np = py.import("numpy")?;
    let arr = np.call_method1("asarray", (theta, "float64"))?;
    let shape = arr.getattr("shape")?;
    let flat: Vec<f64> = arr.call_method0("ravel")?.extract()?;
    let g: Vec<f64> = flat
        .iter()
        .map(|&t| 1.0 / (1.0 + lambda(alpha, t.to_degrees())))
        .collect();
    let out = g.into_pyarray(py).call_method1("reshape", (shape,))?;
    if arr.getattr("ndim")?.extract::<usize>()? == 0 {
        return out.call_method0("item");
    }
    Ok(out)
}

/// The version of the facetvis library this package wraps.
#[pyfunction]
fn version() -> &'static str {
    env!("CARGO_PKG_VERSION")
}

#[pymodule]
fn _facetvis(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<Surface>()?;
    m.add_class::<G1Result>()?;
    m.add_function(wrap_pyfunction!(smith_g1, m)?)?;
    m.add_function(wrap_pyfunction!(version, m)?)?;
    Ok(())
}
