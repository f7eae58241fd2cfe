//! Wyko/Veeco/Bruker OPD files (Vision, white-light and phase-shifting interferometers):
//! little-endian blocks listed in a directory.
//!
//! The layout: 2 bytes, then the directory's own entry (`Directory`, 24 bytes), then one
//! 24-byte entry a block (name: 16 bytes; type: i16, 3 array, 5 text, 6 short, 7 float,
//! 8 double, 12 long; length: i32; attributes: u16). The blocks' contents follow the directory
//! in its order, each of its length. An array is nx, ny and the bytes a point (u16 each), then
//! the points: y fastest and from the top row down, so point (i, j) is entry i·ny + (ny − 1 − j).
//!
//! The heights are the first array named `RAW DATA`, `RAW_DATA`, `OPD`, `Raw` or
//! `SAMPLE_DATA`, in waves: a height is the value times `Wavelength` (nm) over `Mult` (1 where
//! absent). The spacing is `Pixel_size` (mm) in x, times `Aspect` in y. A float point ≥ 1e38
//! or not finite, or a 16-bit point ≥ 32766, is a bad pixel (NaN here). 8-bit arrays are
//! images, not heights, and are refused.

use std::collections::HashMap;

use crate::error::Result;
use crate::surface::binary::{grid_points, latin1, Fields};
use crate::surface::height_grid::HeightGrid;
use crate::surface::scan::Scan;
use crate::surface::scan_info::{iso_date, ScanInfo};

/// The format's name, in messages and `info`.
pub const NAME: &str = "Wyko OPD";

/// The magic at byte 2.
pub const MAGIC: &[u8] = b"Directory";
const ENTRY: usize = 24;
const HEIGHTS: [&str; 5] = ["RAW DATA", "RAW_DATA", "OPD", "Raw", "SAMPLE_DATA"];

/// A block of the directory: its name, type, and where its bytes lie.
struct Block {
    name: String,
    kind: i16,
    at: usize,
    len: usize,
}

/// A metadata value.
enum Value {
    Number(f64),
    Text(String),
}

/// Reads an OPD file's bytes; `name` names the file in errors.
pub fn read_opd(name: &str, bytes: &[u8]) -> Result<Scan> {
    let f = Fields::le(name, bytes);
    if bytes.get(2..2 + MAGIC.len()) != Some(MAGIC) {
        return Err(f.error("no 'Directory' at byte 2: not a Wyko OPD file"));
    }
    let blocks = directory(&f)?;
    let meta = metadata(&f, &blocks)?;
    let number = |k: &str| match meta.get(k) {
        Some(Value::Number(v)) => Some(*v),
        _ => None,
    };
    let text = |k: &str| match meta.get(k) {
        Some(Value::Text(t)) if !t.is_empty() => Some(t.clone()),
        _ => None,
    };
    let arrays: Vec<&Block> = blocks
        .iter()
        .filter(|b| b.kind == 3 && HEIGHTS.contains(&b.name.as_str()))
        .collect();
    let Some(heights) = arrays.first() else {
        return Err(f.error(format!(
            "no height array (a block named {}): nothing to read",
            HEIGHTS.join(", ")
        )));
    };
    let wavelength = number("Wavelength")
        .filter(|w| *w > 0.0 && w.is_finite())
        .ok_or_else(|| f.error("no positive Wavelength block: the height scale is unknown"))?;
    let mult = number("Mult").filter(|m| *m != 0.0).unwrap_or(1.0);
    let pixel = number("Pixel_size")
        .filter(|p| *p > 0.0 && p.is_finite())
        .ok_or_else(|| f.error("no positive Pixel_size block: the spacing is unknown"))?;
    let aspect = number("Aspect").filter(|a| *a > 0.0).unwrap_or(1.0);
    let (nx, ny, width, z) = array(&f, heights, wavelength * 1e-9 / mult)?;
    let grid = HeightGrid::new(name, nx, ny, pixel * 1e-3, pixel * 1e-3 * aspect, z)?;
    let date = match (text("Date"), text("Time")) {
        (Some(d), Some(t)) => Some(us_date(&d, &t).unwrap_or(format!("{d} {t}"))),
        (d, t) => d.or(t),
    };
    let mut notes = vec![];
    if arrays.len() > 1 {
        let names: Vec<&str> = arrays[1..].iter().map(|b| b.name.as_str()).collect();
        notes.push(format!(
            "the file holds {} height arrays; '{}' is read, not '{}'",
            arrays.len(),
            heights.name,
            names.join("', '")
        ));
    }
    let info = ScanInfo {
        date,
        instrument: Some(match text("MeasMode") {
            Some(m) => format!("Wyko/Veeco interferometer ({m} mode)"),
            None => "Wyko/Veeco interferometer".into(),
        }),
        probing_system: number("Magnification").map(|m| format!("{}× objective", m as f32)),
        comment: text("DataSetName"),
        notes,
        ..ScanInfo::of(NAME, if width == 4 { "f32" } else { "i16" })
    };
    Ok(Scan { grid, info })
}

/// The directory's blocks, where each lies (checked against the file's length).
fn directory(f: &Fields) -> Result<Vec<Block>> {
    let len = f.i32(20, "the directory")?;
    let len = usize::try_from(len)
        .ok()
        .filter(|l| *l >= ENTRY && l % ENTRY == 0)
        .ok_or_else(|| {
            f.error(format!(
                "the directory's length {len} is not a positive multiple of {ENTRY} bytes"
            ))
        })?;
    f.slice(2, len, "the directory")?;
    let mut at = 2 + len;
    let mut blocks = vec![];
    for k in 1..len / ENTRY {
        let e = 2 + k * ENTRY;
        let size = f.i32(e + 18, "the directory")?;
        if size <= 0 {
            continue;
        }
        let size = size as usize;
        let name = latin1(f.slice(e, 16, "the directory")?);
        f.slice(at, size, &format!("block '{name}'"))?;
        blocks.push(Block {
            name,
            kind: f.i16(e + 16, "the directory")?,
            at,
            len: size,
        });
        at += size;
    }
    Ok(blocks)
}

/// The scalar and text blocks by name. Type 15 blocks that hold one short string (bytes
/// 0x12 0x01, a length, the text) are read as text too.
fn metadata(f: &Fields, blocks: &[Block]) -> Result<HashMap<String, Value>> {
    let mut out = HashMap::new();
    for b in blocks {
        let v = match (b.kind, b.len) {
            (5, _) => Value::Text(f.text(b.at, b.len, "a text block")?),
            (6, 2) | (7, 2) => Value::Number(f.i16(b.at, "a number block")? as f64),
            (6, 4) | (12, 4..) => Value::Number(f.i32(b.at, "a number block")? as f64),
            (7, 4..) => Value::Number(f.f32(b.at, "a number block")? as f64),
            (8, 8..) => Value::Number(f64::from_bits(
                (f.u32(b.at + 4, "a number block")? as u64) << 32
                    | f.u32(b.at, "a number block")? as u64,
            )),
            (15, n) if n >= 3 => {
                let head = f.slice(b.at, 3, "a block")?;
                if head[..2] != [0x12, 0x01] || head[2] as usize + 3 != n {
                    continue;
                }
                Value::Text(f.text(b.at + 3, n - 3, "a text block")?)
            }
            _ => continue,
        };
        out.entry(b.name.clone()).or_insert(v);
    }
    Ok(out)
}

/// An array's grid, its bytes a point (4: f32, 2: i16), and its heights (`scale` metres a
/// unit), bad pixels as NaN, laid out x fastest from y = 0.
fn array(f: &Fields, b: &Block, scale: f64) -> Result<(usize, usize, usize, Vec<f64>)> {
    let what = "an array's header";
    let nx = f.u16(b.at, what)? as usize;
    let ny = f.u16(b.at + 2, what)? as usize;
    let width = f.u16(b.at + 4, what)? as usize;
    if width == 1 {
        return Err(f.error(format!(
            "array '{}' holds 8-bit points: an image, not heights",
            b.name
        )));
    }
    if width != 2 && width != 4 {
        return Err(f.error(format!(
            "array '{}' holds {width}-byte points: only 2 and 4 are read",
            b.name
        )));
    }
    let at = b.at + 6;
    let points = grid_points(f, (nx, ny), at, width, &format!("array '{}'", b.name))?;
    if 6 + points * width > b.len {
        return Err(f.error(format!(
            "array '{}' needs {} bytes, but its block holds {}",
            b.name,
            6 + points * width,
            b.len
        )));
    }
    let what = format!("array '{}'", b.name);
    let stored = if width == 4 {
        f.heights(at, points, &what, |v: f32| {
            if !v.is_finite() || v >= 1e38 {
                f64::NAN
            } else {
                v as f64 * scale
            }
        })?
    } else {
        f.heights(at, points, &what, |v: i16| {
            if v >= 32766 {
                f64::NAN
            } else {
                v as f64 * scale
            }
        })?
    };
    // Stored y fastest from the top row: point (i, j) is entry i·ny + (ny − 1 − j).
    let mut z = vec![0.0; points];
    for (j, row) in z.chunks_exact_mut(nx).enumerate() {
        for (i, h) in row.iter_mut().enumerate() {
            *h = stored[i * ny + (ny - 1 - j)];
        }
    }
    Ok((nx, ny, width, z))
}

/// Vision's `M/D/YYYY` date and `HH:MM:SS` time as ISO 8601; `None` where they are not.
fn us_date(date: &str, time: &str) -> Option<String> {
    let n = |s: &str, sep| -> Option<Vec<u32>> { s.split(sep).map(|v| v.parse().ok()).collect() };
    let (d, t) = (n(date, '/')?, n(time, ':')?);
    let ([mo, day, y], [h, mi, s]) = (&d[..], &t[..]) else {
        return None;
    };
    Some(iso_date([*y, *mo, *day, *h, *mi, *s]))
}
