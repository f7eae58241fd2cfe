//! Zygo MetroPro DAT files (phase-measuring interferometers): a big-endian header, an
//! optional intensity image, then the phase (the heights).
//!
//! The layout (offsets in bytes; header formats 1 and 2 are 834 bytes, format 3 is 4096):
//!
//! | at | field | at | field |
//! | --- | --- | --- | --- |
//! | 0 | magic 0x881B036F, …70 or …71 (formats 1, 2, 3) | 164 | interferometric scale factor (f32) |
//! | 6 | header size (u32) | 168 | wavelength (f32, m) |
//! | 52, 54, 56 | intensity width, height, buckets (u16) | 176 | obliquity factor (f32) |
//! | 60 | intensity bytes (u32) | 184 | lateral resolution (f32, m a pixel) |
//! | 68, 70 | phase width, height (u16) | 218 | phase resolution (i16: 0, 1, 2) |
//! | 72 | phase bytes (u32) | 232 | sign (i16: non-zero inverts) |
//! | 76 | time stamp (i32, Unix seconds) | 242 | serial number (u16) |
//! | 80 | comment (82 bytes) | 246 | objective (12 bytes) |
//!
//! The intensity (buckets × width × height i16) is read past; the phase follows it: i32
//! counts, x fastest, row j at y = j·dy. A height is the count times scale factor × obliquity
//! × wavelength over the phase resolution's counts a wave (4096, 32768 or 131072). A count of
//! 2147483640 or more is invalid phase (NaN here). A file with intensity only is refused.

use crate::error::Result;
use crate::surface::binary::{grid_points, some, Fields};
use crate::surface::height_grid::HeightGrid;
use crate::surface::scan::Scan;
use crate::surface::scan_info::{iso_from_unix, ScanInfo};

/// The format's name, in messages and `info`.
pub const NAME: &str = "Zygo MetroPro DAT";

/// The three header formats' magic numbers.
pub const MAGICS: [[u8; 4]; 3] = [
    [0x88, 0x1b, 0x03, 0x6f],
    [0x88, 0x1b, 0x03, 0x70],
    [0x88, 0x1b, 0x03, 0x71],
];
/// The first invalid phase count.
pub const INVALID: i32 = 2_147_483_640;

/// Reads a MetroPro file's bytes; `name` names the file in errors.
pub fn read_metropro(name: &str, bytes: &[u8]) -> Result<Scan> {
    let f = Fields::be(name, bytes);
    let Some(format) = MAGICS.iter().position(|m| bytes.starts_with(m)) else {
        return Err(f.error("no MetroPro magic (0x881B036F) at byte 0: not a Zygo MetroPro file"));
    };
    let what = "the header";
    let size = f.u32(6, what)? as usize;
    let expected = if format == 2 { 4096 } else { 834 };
    if size != expected {
        return Err(f.error(format!(
            "header size {size} for header format {}: expected {expected}",
            format + 1
        )));
    }
    f.slice(0, size, what)?;
    let (w, h) = (f.u16(68, what)? as usize, f.u16(70, what)? as usize);
    if w == 0 || h == 0 {
        return Err(f.error("no phase data: the file holds an intensity image only"));
    }
    let intensity = f.u32(60, what)? as usize;
    let ac = 2 * f.u16(56, what)? as usize * f.u16(52, what)? as usize * f.u16(54, what)? as usize;
    if intensity != ac {
        return Err(f.error(format!(
            "the header says {intensity} bytes of intensity, but its image needs {ac}"
        )));
    }
    let phase_bytes = f.u32(72, what)? as usize;
    if phase_bytes != 4 * w * h {
        return Err(f.error(format!(
            "the header says {phase_bytes} bytes of phase, but {w} × {h} points need {}",
            4 * w * h
        )));
    }
    let at = size + intensity;
    let points = grid_points(&f, (w, h), at, 4, "the phase")?;
    let waves = match f.i16(218, what)? {
        0 => 4096.0,
        1 => 32768.0,
        2 => 131072.0,
        r => return Err(f.error(format!("phase resolution {r} is not 0, 1 or 2"))),
    };
    let sign = if f.i16(232, what)? != 0 { -1.0 } else { 1.0 };
    let scale = sign
        * (f.f32(164, what)? as f64 * f.f32(176, what)? as f64 * f.f32(168, what)? as f64 / waves);
    let lateral = f.f32(184, what)? as f64;
    if !(lateral > 0.0 && lateral.is_finite()) {
        return Err(f.error(format!(
            "lateral resolution {lateral} m: the spacing is unknown"
        )));
    }
    let z = f.heights(at, points, "the phase", |v: i32| {
        if v >= INVALID {
            f64::NAN
        } else {
            v as f64 * scale
        }
    })?;
    let grid = HeightGrid::new(name, w, h, lateral, lateral, z)?;
    let info = ScanInfo {
        date: iso_from_unix(f.i32(76, what)? as i64),
        instrument: Some(format!("Zygo, serial {}", f.u16(242, what)?)),
        probing_system: some(f.text(246, 12, what)?),
        comment: some(f.text(80, 82, what)?),
        ..ScanInfo::of(NAME, "i32")
    };
    Ok(Scan { grid, info })
}
