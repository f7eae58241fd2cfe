//! What a surface argument names: a built-in generator spec (`name:key=value,...`) or a file.

use std::collections::BTreeMap;
use std::path::Path;

use crate::error::{Error, Result};
use crate::surface::generate::{Flat, Gaussian, Sinusoid, VGroove};
use crate::surface::heightmap::{read_heightmap, HeightmapScale};
use crate::surface::obj::{read_obj, Up};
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
            }),
        };
        kv.finish()?;
        Ok(Some(g))
    }

    pub fn build(&self, name: &str) -> Result<Surface> {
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
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(|e| e.to_ascii_lowercase());
    match ext.as_deref() {
        Some("png") | Some("tif") | Some("tiff") => read_heightmap(path, opts.heightmap),
        Some("obj") => read_obj(path, opts.up),
        _ => {
            let head = read_file(path)?;
            if head.starts_with(b"\x89PNG")
                || head.starts_with(b"II*\0")
                || head.starts_with(b"MM\0*")
            {
                read_heightmap(path, opts.heightmap)
            } else {
                read_obj(path, opts.up)
            }
        }
    }
}

/// Reads a whole file, with messages that say what is wrong with the path.
pub fn read_file(path: &Path) -> Result<Vec<u8>> {
    let name = path.display().to_string();
    match std::fs::metadata(path) {
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            return Err(Error::new(name, "no such file"));
        }
        Err(e) => return Err(Error::new(name, format!("cannot access ({e})"))),
        Ok(m) if m.is_dir() => return Err(Error::new(name, "is a directory, not a surface file")),
        Ok(m) if m.len() == 0 => return Err(Error::new(name, "the file is empty")),
        Ok(_) => {}
    }
    std::fs::read(path).map_err(|e| Error::new(name, format!("cannot read ({e})")))
}
