//! What a surface argument names: a built-in generator spec (`name:key=value,...`) or a file.

use std::collections::BTreeMap;
use std::path::Path;

use crate::error::{Error, Result};
use crate::surface::al3d::read_al3d;
use crate::surface::format::{detect, Format};
use crate::surface::frt::read_frt;
use crate::surface::generate::{Flat, Gaussian, Sinusoid, VGroove};
use crate::surface::height_grid::{HeightGrid, Split};
use crate::surface::heightmap::{heightmap_grid, HeightmapScale};
use crate::surface::lattice::as_grid;
use crate::surface::metropro::read_metropro;
use crate::surface::mnt::read_mnt;
use crate::surface::obj::{read_obj_bytes, Up};
use crate::surface::opd::read_opd;
use crate::surface::plu::read_plu;
use crate::surface::scan_info::ScanInfo;
use crate::surface::sdf::read_sdf;
use crate::surface::sur::read_sur;
use crate::surface::tmd::read_tmd;
use crate::surface::x3p::read_x3p_bytes;
use crate::surface::Surface;

/// The surface used when a command is given none: a Gaussian heightfield of 32 768 facets.
pub const DEFAULT_SURFACE: &str = "gaussian:n=128,alpha=0.5,corr=0.0625,seed=1";

/// The generators' names, for messages.
pub const GENERATORS: &str = "flat, vgroove, sinusoid, gaussian";

/// How files are interpreted.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct LoadOptions {
    pub up: Up,
    pub heightmap: HeightmapScale,
    /// Grid files (heightmaps, X3P): how each cell is cut into triangles.
    pub split: Split,
    /// Grid files: fill missing points by harmonic interpolation instead of leaving out the
    /// triangles that touch them.
    pub fill_missing: bool,
    /// X3P: skip the MD5 check of the point data.
    pub skip_checksum: bool,
}

/// A parsed generator spec.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Generator {
    Flat(Flat),
    VGroove(VGroove),
    Sinusoid(Sinusoid),
    Gaussian(Gaussian),
}

impl Generator {
    /// Parses `name:key=value,...`; `Ok(None)` when `arg` is not a generator spec at all.
    pub fn parse(arg: &str) -> Result<Option<Generator>> {
        let (name, rest) = match arg.split_once(':') {
            Some((n, r)) => (n, r),
            None => (arg, ""),
        };
        let known = ["flat", "vgroove", "sinusoid", "gaussian"];
        if !known.contains(&name) {
            return Ok(None);
        }
        let mut kv = Keys::parse(arg, rest)?;
        let g = match name {
            "flat" => Generator::Flat(Flat {
                n: kv.count("n", Some(16))?,
            }),
            "vgroove" => Generator::VGroove(VGroove {
                slope_deg: kv.number("slope", None)?,
                periods: kv.count("periods", None)?,
                angle_deg: kv.number("angle", Some(0.0))?,
            }),
            "sinusoid" => Generator::Sinusoid(Sinusoid {
                amplitude: kv.number("amplitude", None)?,
                wavelength: kv.positive("wavelength", None)?,
                n: kv.count("n", Some(64))?,
            }),
            _ => Generator::Gaussian(Gaussian {
                n: kv.count("n", Some(128))?,
                alpha: kv.positive("alpha", Some(0.5))?,
                corr: kv.positive("corr", Some(0.0625))?,
                seed: kv.integer("seed", Some(1))?,
                corr_v: kv.optional_positive("corr_v")?,
                angle_deg: kv.number("angle", Some(0.0))?,
            }),
        };
        kv.finish()?;
        Ok(Some(g))
    }

    /// An estimate (from above) of the peak memory of generating: per grid point its position,
    /// height copy and two triangles, and for the Gaussian the FFT's field and its transpose.
    pub fn estimated_bytes(&self) -> u64 {
        let points = |n: usize| (n as u64 + 1) * (n as u64 + 1);
        match self {
            Generator::Flat(g) => 64 * points(g.n),
            Generator::Sinusoid(g) => 64 * points(g.n),
            Generator::Gaussian(g) => 72 * points(g.n),
            Generator::VGroove(g) => 256 * (g.periods as u64 + 1),
        }
    }

    /// Generates the surface, refusing first what would not fit in memory.
    pub fn build(&self, name: &str) -> Result<Surface> {
        crate::memory::ensure_fits(name, self.estimated_bytes())?;
        match self {
            Generator::Flat(g) => g.build(name),
            Generator::VGroove(g) => g.build(name),
            Generator::Sinusoid(g) => g.build(name),
            Generator::Gaussian(g) => g.build(name),
        }
    }
}

/// The key=value list of a spec, consumed key by key so that leftovers are reported.
struct Keys<'a> {
    spec: &'a str,
    map: BTreeMap<&'a str, &'a str>,
}

impl<'a> Keys<'a> {
    fn parse(spec: &'a str, rest: &'a str) -> Result<Keys<'a>> {
        let mut map = BTreeMap::new();
        for item in rest.split(',').filter(|s| !s.is_empty()) {
            let Some((k, v)) = item.split_once('=') else {
                return Err(Error::new(spec, format!("'{item}' is not key=value")));
            };
            if map.insert(k.trim(), v.trim()).is_some() {
                return Err(Error::new(spec, format!("key '{k}' is given twice")));
            }
        }
        Ok(Keys { spec, map })
    }

    fn raw(&mut self, key: &str) -> Option<&'a str> {
        self.map.remove(key)
    }

    fn missing(&self, key: &str) -> Error {
        Error::new(self.spec, format!("missing key '{key}'"))
    }

    fn number(&mut self, key: &str, default: Option<f64>) -> Result<f64> {
        match self.raw(key) {
            None => default.ok_or_else(|| self.missing(key)),
            Some(v) => match v.parse::<f64>() {
                Ok(x) if x.is_finite() => Ok(x),
                _ => Err(Error::new(
                    self.spec,
                    format!("{key}={v} is not a finite number"),
                )),
            },
        }
    }

    fn positive(&mut self, key: &str, default: Option<f64>) -> Result<f64> {
        let x = self.number(key, default)?;
        if x > 0.0 {
            Ok(x)
        } else {
            Err(Error::new(self.spec, format!("{key}={x} must be positive")))
        }
    }

    /// A positive number that may be left out.
    fn optional_positive(&mut self, key: &str) -> Result<Option<f64>> {
        if self.map.contains_key(key) {
            self.positive(key, None).map(Some)
        } else {
            Ok(None)
        }
    }

    fn integer(&mut self, key: &str, default: Option<u64>) -> Result<u64> {
        match self.raw(key) {
            None => default.ok_or_else(|| self.missing(key)),
            Some(v) => v.parse::<u64>().map_err(|_| {
                Error::new(
                    self.spec,
                    format!("{key}={v} is not a non-negative integer"),
                )
            }),
        }
    }

    /// A grid or period count: 1 ..= 8192.
    fn count(&mut self, key: &str, default: Option<usize>) -> Result<usize> {
        let n = self.integer(key, default.map(|d| d as u64))?;
        if (1..=8192).contains(&n) {
            Ok(n as usize)
        } else {
            Err(Error::new(
                self.spec,
                format!("{key}={n} must lie in 1..=8192"),
            ))
        }
    }

    fn finish(self) -> Result<()> {
        match self.map.keys().next() {
            None => Ok(()),
            Some(k) => Err(Error::new(self.spec, format!("unknown key '{k}'"))),
        }
    }
}

/// Loads the surface an argument names (`None`: the default surface).
pub fn load(arg: Option<&str>, opts: &LoadOptions) -> Result<Surface> {
    let arg = arg.unwrap_or(DEFAULT_SURFACE);
    if let Some(g) = Generator::parse(arg)? {
        return g.build(arg);
    }
    let path = Path::new(arg);
    if !path.exists() {
        if let Some((name, _)) = arg.split_once(':') {
            if !name.contains(['/', '\\', '.']) {
                return Err(Error::new(
                    arg,
                    format!("no such file, and '{name}' is not a generator ({GENERATORS})"),
                ));
            }
        }
    }
    let bytes = super::file::read(path)?;
    let mut s = parse_file(arg, &bytes, opts)?;
    use sha2::Digest;
    s.sha256 = Some(format!("{:x}", sha2::Sha256::digest(&bytes)));
    Ok(s)
}

/// Parses a surface file's bytes (read once) by the reader of its format ([`detect`]): X3P,
/// an instrument's own format, a heightmap image or OBJ.
pub fn parse_file(name: &str, bytes: &[u8], opts: &LoadOptions) -> Result<Surface> {
    let scan = match detect(name, bytes)? {
        Format::X3p => read_x3p_bytes(name, bytes, !opts.skip_checksum)?,
        Format::Sur => read_sur(name, bytes)?,
        Format::Plu => read_plu(name, bytes)?,
        Format::Opd => read_opd(name, bytes)?,
        Format::MetroPro => read_metropro(name, bytes)?,
        Format::Al3d => read_al3d(name, bytes)?,
        Format::Sdf => read_sdf(name, bytes)?,
        Format::Tmd => read_tmd(name, bytes)?,
        Format::Frt => read_frt(name, bytes)?,
        Format::Mnt => read_mnt(name, bytes)?,
        Format::Image => {
            let grid = heightmap_grid(name, bytes, opts.heightmap)?;
            return grid_surface(name, grid, opts, None);
        }
        // Read as OBJ where it says so, or where its text parses as OBJ; else no reader knows it.
        Format::Obj => {
            return match read_obj_bytes(name, bytes, opts.up) {
                Ok(m) => Ok(as_grid(name, m)),
                Err(e) if Format::of_extension(name) == Some(Format::Obj) => Err(e),
                Err(_) => Err(super::format::unrecognised(name)),
            }
        }
    };
    grid_surface(name, scan.grid, opts, Some(scan.info))
}

/// Meshes a grid file's heights as the options say (fill or leave out missing points, split).
pub fn grid_surface(
    name: &str,
    mut grid: HeightGrid,
    opts: &LoadOptions,
    scan: Option<ScanInfo>,
) -> Result<Surface> {
    let filled = if opts.fill_missing {
        grid.fill_missing(name)?
    } else {
        0
    };
    grid.mesh_with(name, opts.split, filled, scan)
}
