//! Sensofar PLU files (PLu, S neox and DCM confocal, interferometric and focus-variation
//! profilometers; `.apx` is the same layout): little-endian, with no magic, so a file is taken
//! for PLU by its extension and then checked for a plausible header.
//!
//! The layout (offsets in bytes):
//!
//! | at | field |
//! | --- | --- |
//! | 0 | date (128 bytes of text), 128: time (u32), 132: comment (256 bytes) |
//! | 388 | calibration: rows, columns (u32), …, µm a pixel in x, y (f32 at 404, 408) |
//! | 428 | measurement: type (u32: 3 topography, 1 profile), algorithm, method, objective code, area type |
//! | 448 | scan settings (40 bytes, either kind) |
//! | 488 | layers (u8 at 489), version (490), hardware code (491), images a layer (492) |
//! | 500 | the first layer: rows, columns (u32), then rows × columns f32 heights in µm |
//!
//! Heights are µm, x fastest, row j at y = j·dy; the value 1000001 marks a point not measured
//! (NaN here). Of several layers the first is read and the others are named in a note; profiles
//! are refused.

use crate::error::Result;
use crate::surface::binary::{grid_points, some, Fields};
use crate::surface::height_grid::HeightGrid;
use crate::surface::scan::Scan;
use crate::surface::scan_info::{iso_from_ctime, ScanInfo};

/// The format's name, in messages and `info`.
pub const NAME: &str = "Sensofar PLU";

/// The value of a point not measured.
pub const NOT_MEASURED: f32 = 1_000_001.0;
const LAYER: usize = 500;

/// Sensofar's hardware codes (byte 491), as far as they name instruments.
const HARDWARE: [&str; 12] = [
    "PLu",
    "PLu 2300 XGA",
    "PLu 2300 XGA T5",
    "PLu 2300 SXGA",
    "PLu 3300",
    "DCM 3D",
    "PLu neox",
    "DCM 3D rev. 2",
    "PLu Apex (prototype)",
    "S neox",
    "DCM8",
    "PLu Apex",
];

/// Reads a PLU file's bytes; `name` names the file in errors.
pub fn read_plu(name: &str, bytes: &[u8]) -> Result<Scan> {
    let f = Fields::le(name, bytes);
    let what = "the header";
    let date = f.text(0, 128, what)?;
    if !date.bytes().all(|c| c.is_ascii_graphic() || c == b' ') {
        return Err(f.error("no readable date at byte 0: not a Sensofar PLU file"));
    }
    let kind = f.u32(428, what)?;
    if kind != 3 {
        let k = if kind == 1 { " (a profile)" } else { "" };
        return Err(f.error(format!(
            "measurement type {kind}{k}: only topographies (type 3) are read"
        )));
    }
    let layers = f.u8(489, what)?;
    if layers == 0 {
        return Err(f.error("the file holds no layers"));
    }
    let (ny, nx) = (
        f.u32(LAYER, "the layer")? as usize,
        f.u32(LAYER + 4, "the layer")? as usize,
    );
    let at = LAYER + 8;
    let points = grid_points(&f, (nx, ny), at, 4, "the heights")?;
    let um = |k: usize| -> Result<f64> {
        let v = f.f32(k, what)? as f64;
        if v > 0.0 && v.is_finite() {
            Ok(v * 1e-6)
        } else {
            Err(f.error(format!("pixel size {v} µm at byte {k} is not positive")))
        }
    };
    let (dx, dy) = (um(404)?, um(408)?);
    let z = f.heights(at, points, "the heights", |v: f32| {
        if v == NOT_MEASURED {
            f64::NAN
        } else {
            v as f64 * 1e-6
        }
    })?;
    let grid = HeightGrid::new(name, nx, ny, dx, dy, z)?;
    let hardware = f.u8(491, what)? as usize;
    let version = f.u8(490, what)?;
    let model = (version != 0 && version <= 0xFB)
        .then(|| HARDWARE.get(hardware))
        .flatten();
    let info = ScanInfo {
        date: iso_from_ctime(&date).or(some(date)),
        instrument: Some(match model {
            Some(m) => format!("Sensofar {m}"),
            None => format!("Sensofar (hardware code {hardware})"),
        }),
        probing_system: Some(format!("objective code {}", f.u32(440, what)?)),
        comment: some(f.text(132, 256, what)?).filter(|c| c != "(None)"),
        notes: if layers > 1 {
            vec![format!("the file holds {layers} layers; the first is read")]
        } else {
            vec![]
        },
        ..ScanInfo::of(NAME, "f32")
    };
    Ok(Scan { grid, info })
}
