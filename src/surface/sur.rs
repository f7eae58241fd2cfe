//! Digital Surf SUR files (MountainsMap, and instruments that write it directly): one or more
//! objects, each a 512-byte little-endian header, a comment, a private zone and its points.
//!
//! The layout (offsets in a header; the public description Gwyddion's `surffile.c` follows):
//!
//! | at | field | at | field |
//! | --- | --- | --- | --- |
//! | 0 | `DIGITAL SURF` | 108, 112 | nx, ny (i32) |
//! | 12 | format (u16: 0 PC, 257 Macintosh) | 116 | points (u32, nx·ny) |
//! | 14 | objects in the file (u16) | 120, 124 | dx, dy (f32, in the x, y step units) |
//! | 18 | object type (u16: 2 surface) | 128 | height scale (f32, step unit a count) |
//! | 20, 50 | object name, instrument (30 bytes) | 180, 196, 212 | x, y, z step units (16 bytes) |
//! | 86 | non-measured points flagged (u16) | 290 | inversion (u16: 1 z, 2 z and x, 3 z and y) |
//! | 98 | bits a point (u16: 16 or 32) | 306 … 316 | second, minute, hour, day, month, year |
//! | 100 | zmin (i32) | 334, 336 | comment and private zone sizes (u16) |
//! | | | 466, 470, 474 | x, y, z offsets (f32) |
//!
//! Points are signed integers, x fastest, row j at y = j·dy; a height is the count times the
//! height scale (converted to metres). Where non-measured points are flagged, a count of
//! zmin − 2 is one: it reads as NaN. Inverted files are turned back (heights negated, x or y
//! mirrored as the flag says). Of a file of several objects the first is read and the others
//! are named in a note; Macintosh byte order, objects other than surfaces (profiles, images)
//! and point widths other than 16 and 32 bits are refused, never decoded wrongly.

use crate::error::Result;
use crate::surface::binary::{grid_points, latin1, metres_per, some, Fields};
use crate::surface::height_grid::HeightGrid;
use crate::surface::scan::Scan;
use crate::surface::scan_info::{iso_date, ScanInfo};

/// The format's name, in messages and `info`.
pub const NAME: &str = "Digital Surf SUR";

/// The magic at byte 0.
pub const MAGIC: &[u8] = b"DIGITAL SURF";
const HEADER: usize = 512;

/// One object's header, as far as reading its points needs.
struct Object {
    name: String,
    instrument: String,
    kind: u16,
    bits: u16,
    special: bool,
    zmin: i32,
    nx: usize,
    ny: usize,
    /// Its comment zone's bytes (right after its header).
    comment_size: usize,
    /// Where its points start, and its bytes in all (header to the end of its points).
    data: usize,
    len: usize,
}

/// Reads a SUR file's bytes; `name` names the file in errors.
pub fn read_sur(name: &str, bytes: &[u8]) -> Result<Scan> {
    let f = Fields::le(name, bytes);
    if !bytes.starts_with(MAGIC) {
        return Err(f.error("no 'DIGITAL SURF' magic at byte 0: not a Digital Surf SUR file"));
    }
    let format = f.u16(12, "the header")?;
    if format != 0 {
        return Err(f.error(format!(
            "format {format} (Macintosh byte order) is not read: only PC files (format 0) are"
        )));
    }
    let o = object(&f, 0)?;
    if o.kind != 2 {
        return Err(f.error(format!(
            "object type {} ({}): only surfaces (type 2) are read",
            o.kind,
            kind_name(o.kind)
        )));
    }
    let width = match o.bits {
        16 => 2,
        32 => 4,
        b => {
            return Err(f.error(format!(
                "{b}-bit points: only 16- and 32-bit integer points are read"
            )))
        }
    };
    let points = grid_points(&f, (o.nx, o.ny), o.data, width, "the points")?;
    let unit = |at: usize, axis: &str| -> Result<f64> {
        let u = f.text(at, 16, "the header")?;
        metres_per(&u).ok_or_else(|| f.error(format!("unknown {axis} unit '{u}'")))
    };
    let (ux, uy, uz) = (unit(180, "x")?, unit(196, "y")?, unit(212, "z")?);
    let dx = f.f32(120, "the header")? as f64 * ux;
    let dy = f.f32(124, "the header")? as f64 * uy;
    let inversion = f.u16(290, "the header")?;
    if inversion > 3 {
        return Err(f.error(format!("inversion flag {inversion} is not 0, 1, 2 or 3")));
    }
    let sign = if inversion == 0 { 1.0 } else { -1.0 };
    let scale = sign * (f.f32(128, "the header")? as f64 * uz);

    let missing = o.special.then(|| o.zmin.wrapping_sub(2));
    let mut z = decode(&f, o.data, points, width, scale, missing)?;
    mirror(&mut z, (o.nx, o.ny), inversion);
    let grid = HeightGrid::new(name, o.nx, o.ny, dx, dy, z)?;
    let info = ScanInfo {
        offset: [
            f.f32(466, "the header")? as f64 * ux,
            f.f32(470, "the header")? as f64 * uy,
            f.f32(474, "the header")? as f64 * uz,
        ],
        date: date(&f)?,
        instrument: some(o.instrument.clone()).map(|i| format!("{i} (Digital Surf SUR)")),
        comment: comment(&f, &o)?,
        notes: others(&f, &o)?,
        ..ScanInfo::of(NAME, &format!("i{}", o.bits))
    };
    Ok(Scan { grid, info })
}

/// The header of the object at `at`.
fn object(f: &Fields, at: usize) -> Result<Object> {
    let h = |k: usize| at + k;
    let what = "an object's header";
    f.slice(at, HEADER, what)?;
    let dims = |k| -> Result<usize> {
        let v = f.i32(h(k), what)?;
        usize::try_from(v).map_err(|_| f.error(format!("negative grid size {v}")))
    };
    let (nx, ny) = (dims(108)?, dims(112)?);
    let stated = f.u32(h(116), what)? as usize;
    if Some(stated) != nx.checked_mul(ny) {
        return Err(f.error(format!(
            "the header says {stated} points for a {nx} × {ny} grid"
        )));
    }
    let bits = f.u16(h(98), what)?;
    let comment_size = f.u16(h(334), what)? as usize;
    let sizes = comment_size + f.u16(h(336), what)? as usize;
    let data = at + HEADER + sizes;
    Ok(Object {
        name: f.text(h(20), 30, what)?,
        instrument: f.text(h(50), 30, what)?,
        kind: f.u16(h(18), what)?,
        bits,
        special: f.u16(h(86), what)? == 1,
        zmin: f.i32(h(100), what)?,
        nx,
        ny,
        comment_size,
        data,
        len: HEADER + sizes + nx.saturating_mul(ny).saturating_mul(bits as usize / 8),
    })
}

/// What SUR's object types are (for refusals).
fn kind_name(kind: u16) -> &'static str {
    match kind {
        1 => "a profile",
        3 => "a binary image",
        4 | 6 => "a series of profiles",
        5 | 7 => "a series of surfaces",
        12 | 13 => "an RGB image",
        _ => "not a surface",
    }
}

/// The `points` counts at `at`, of `width` bytes, as heights: `scale` metres a count,
/// `missing` as NaN.
fn decode(
    f: &Fields,
    at: usize,
    points: usize,
    width: usize,
    scale: f64,
    missing: Option<i32>,
) -> Result<Vec<f64>> {
    let h = |v: i32| {
        if Some(v) == missing {
            f64::NAN
        } else {
            v as f64 * scale
        }
    };
    if width == 2 {
        f.heights(at, points, "the points", |v: i16| h(v as i32))
    } else {
        f.heights(at, points, "the points", h)
    }
}

/// Turns an inverted file's grid back: x mirrored (flag 2) or y mirrored (flag 3).
fn mirror(z: &mut [f64], (nx, ny): (usize, usize), inversion: u16) {
    match inversion {
        2 => z.chunks_exact_mut(nx).for_each(|row| row.reverse()),
        3 => {
            for j in 0..ny / 2 {
                let (a, b) = z.split_at_mut((ny - 1 - j) * nx);
                a[j * nx..(j + 1) * nx].swap_with_slice(&mut b[..nx]);
            }
        }
        _ => {}
    }
}

/// The acquisition date, where the header gives one (year 0: none).
fn date(f: &Fields) -> Result<Option<String>> {
    let mut v = [0u32; 6];
    // Year, month, day, hour, minute, second.
    for (k, at) in [316, 314, 312, 310, 308, 306].into_iter().enumerate() {
        v[k] = f.u16(at, "the header")? as u32;
    }
    Ok((v[0] > 0).then(|| iso_date(v)))
}

/// The object's name and its comment zone, where either is given.
fn comment(f: &Fields, o: &Object) -> Result<Option<String>> {
    let text = latin1(f.slice(HEADER, o.comment_size, "the comment")?);
    Ok(match (some(o.name.clone()), some(text)) {
        (Some(n), Some(t)) => Some(format!("{n}: {t}")),
        (n, t) => n.or(t),
    })
}

/// A note naming the objects after the first, where the file holds more than one.
fn others(f: &Fields, first: &Object) -> Result<Vec<String>> {
    let count = f.u16(14, "the header")? as usize;
    if count <= 1 {
        return Ok(vec![]);
    }
    let mut names = vec![];
    let mut at = first.len;
    for _ in 1..count {
        match object(f, at) {
            Ok(o) => {
                names.push(format!("'{}'", o.name));
                at += o.len;
            }
            Err(_) => break,
        }
    }
    Ok(vec![format!(
        "the file holds {count} objects; the first ('{}') is read, not {}",
        first.name,
        if names.is_empty() {
            "the others (their headers are unreadable)".to_string()
        } else {
            names.join(", ")
        }
    )])
}
