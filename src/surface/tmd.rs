//! TrueMap TMD files (TrueMap, GelSight): version 2.0, little-endian.
//!
//! | at | field |
//! | --- | --- |
//! | 0 | `Binary TrueMap Data File v2.0` CR LF NUL (32 bytes) |
//! | 32 | comment (24 bytes, CR LF NUL terminated) |
//! | 56, 60 | points along x, along y (u32) |
//! | 64, 68 | length along x, along y (f32, mm) |
//! | 72, 76 | offset along x, along y (f32, mm): reported, not applied |
//! | 80 | the heights: f32 mm, x fastest, row j at y = j·dy |
//!
//! The spacing is the length over the points (dx = length x / nx), as TrueMap writes it. The
//! format has no marker for missing points: a non-finite height is missing. Other versions
//! are refused by name.

use crate::error::Result;
use crate::surface::binary::{grid_points, some, Fields};
use crate::surface::height_grid::HeightGrid;
use crate::surface::scan::Scan;
use crate::surface::scan_info::ScanInfo;

/// The format's name, in messages and `info`.
pub const NAME: &str = "TrueMap TMD";

/// What every TMD file starts with; the version read follows it.
pub const MAGIC: &[u8] = b"Binary TrueMap Data File";
const VERSION: &[u8] = b" v2.0";
const HEADER: usize = 80;

/// Reads a TMD file's bytes; `name` names the file in errors.
pub fn read_tmd(name: &str, bytes: &[u8]) -> Result<Scan> {
    let f = Fields::le(name, bytes);
    if !bytes.starts_with(MAGIC) {
        return Err(f.error("no 'Binary TrueMap Data File' at byte 0: not a TrueMap TMD file"));
    }
    let what = "the header";
    if f.slice(MAGIC.len(), VERSION.len(), what)? != VERSION {
        return Err(f.error(format!(
            "TMD version '{}': only version 2.0 is read",
            f.text(MAGIC.len(), 8, what)?
        )));
    }
    f.slice(0, HEADER, what)?;
    let (nx, ny) = (f.u32(56, what)? as usize, f.u32(60, what)? as usize);
    let n = grid_points(&f, (nx, ny), HEADER, 4, "the heights")?;
    let length = |at: usize, axis: &str| -> Result<f64> {
        let v = f.f32(at, what)? as f64;
        if v > 0.0 && v.is_finite() {
            Ok(v * 1e-3)
        } else {
            Err(f.error(format!("length along {axis} {v} mm is not positive")))
        }
    };
    let (dx, dy) = (length(64, "x")? / nx as f64, length(68, "y")? / ny as f64);
    let offset = [
        f.f32(72, what)? as f64 * 1e-3,
        f.f32(76, what)? as f64 * 1e-3,
    ];
    let z = f.heights(HEADER, n, "the heights", |v: f32| {
        if v.is_finite() {
            v as f64 * 1e-3
        } else {
            f64::NAN
        }
    })?;
    let grid = HeightGrid::new(name, nx, ny, dx, dy, z)?;
    let comment = f.text(32, 24, what)?;
    let info = ScanInfo {
        offset: [offset[0], offset[1], 0.0],
        instrument: comment
            .strip_prefix("Created by ")
            .map(str::to_string)
            .or_else(|| Some("TrueMap".into())),
        comment: some(comment),
        ..ScanInfo::of(NAME, "f32")
    };
    Ok(Scan { grid, info })
}
