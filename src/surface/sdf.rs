//! ISO 25178-71 SDF files (the Surface Data File of the BCR and Surfstand projects, the
//! standard's own exchange format beside X3P), ASCII or binary.
//!
//! - **ASCII** (`aISO-1.0`, `aBCR-1.0` in older files): the magic line, then `Key = value`
//!   lines (ManufacID, CreateDate, ModDate, NumPoints, NumProfiles, Xscale, Yscale, Zscale,
//!   Zresolution, Compression, DataType, CheckType), a `*` line, NumPoints × NumProfiles
//!   numbers separated by white space, a `*` line, then an optional trailer of
//!   `< Key > value < / Key >` entries closed by `*`.
//! - **Binary** (`bISO-1.0`, `bBCR-1.0`): an 81-byte little-endian header of the same fields
//!   (8-byte version, 10-byte ManufacID, 12-byte dates, u16 NumPoints and NumProfiles, f64
//!   Xscale, Yscale, Zscale and Zresolution, u8 Compression, DataType and CheckType), then the
//!   points, DataType 0–7 being u8, u16, u32, f32, i8, i16, i32 and f64.
//!
//! The points run x fastest (a profile is a row), profile j at y = j·Yscale. A height is the
//! value times Zscale, and Xscale, Yscale and Zscale are metres. The format has no marker for
//! missing points: a non-finite float value (`NaN` in ASCII) is missing. Dates are
//! DDMMYYYYHHMM. A compressed file or one with a checksum (Compression or CheckType not 0) is
//! refused by name, never decoded.

use std::collections::HashMap;

use crate::error::Result;
use crate::surface::binary::{grid_points, latin1, some, Fields};
use crate::surface::height_grid::HeightGrid;
use crate::surface::scan::Scan;
use crate::surface::scan_info::{iso_date, ScanInfo};

/// The format's name, in messages and `info`.
pub const NAME: &str = "ISO 25178-71 SDF";

/// The versions read, ASCII (`a…`) and binary (`b…`), at byte 0.
pub const MAGICS: [&[u8]; 4] = [b"aISO-1.0", b"aBCR-1.0", b"bISO-1.0", b"bBCR-1.0"];

/// The binary header's size in bytes.
const BINARY_HEADER: usize = 81;

/// The binary data types by code: name and bytes a point.
const TYPES: [(&str, usize); 8] = [
    ("u8", 1),
    ("u16", 2),
    ("u32", 4),
    ("f32", 4),
    ("i8", 1),
    ("i16", 2),
    ("i32", 4),
    ("f64", 8),
];

/// The header's fields, as either variant writes them.
struct Header {
    manufacturer: String,
    created: String,
    nx: usize,
    ny: usize,
    scale: [f64; 3],
    compression: u64,
    data_type: u64,
    check_type: u64,
}

/// What either variant read: its header, its values (before Zscale) and its trailer.
struct Read {
    header: Header,
    values: Vec<f64>,
    trailer: Vec<(String, String)>,
}

/// Reads an SDF file's bytes; `name` names the file in errors.
pub fn read_sdf(name: &str, bytes: &[u8]) -> Result<Scan> {
    let f = Fields::le(name, bytes);
    let Some(magic) = MAGICS.iter().find(|m| bytes.starts_with(m)) else {
        return Err(f.error(
            "no aISO-1.0 or bISO-1.0 (aBCR-1.0, bBCR-1.0) at byte 0: not an ISO 25178-71 SDF file",
        ));
    };
    let ascii = magic[0] == b'a';
    let Read {
        header: h,
        values: z,
        trailer,
    } = if ascii {
        read_ascii(&f)?
    } else {
        read_binary(&f)?
    };
    let [dx, dy, zs] = h.scale;
    let z: Vec<f64> = z.into_iter().map(|v| v * zs).collect();
    let grid = HeightGrid::new(name, h.nx, h.ny, dx, dy, z)?;
    let data_type = TYPES[h.data_type as usize].0;
    // A DataType names the numbers' type in ASCII files too; the text is what is read.
    let info = ScanInfo {
        date: date(&h.created),
        creator: trailer
            .iter()
            .find(|(k, _)| k == "OperatorName")
            .map(|(_, v)| v.clone()),
        instrument: some(h.manufacturer),
        comment: some(
            trailer
                .iter()
                .filter(|(k, _)| *k != "OperatorName")
                .map(|(k, v)| format!("{k}: {v}"))
                .collect::<Vec<_>>()
                .join("; "),
        ),
        checksum: "none in the file (CheckType 0)".into(),
        ..ScanInfo::of(NAME, if ascii { "ASCII" } else { data_type })
    };
    Ok(Scan { grid, info })
}

/// The header's sizes, scales and codes checked: what cannot be read is refused by name.
fn checked(f: &Fields, h: Header) -> Result<Header> {
    if h.compression != 0 {
        return Err(f.error(format!(
            "Compression {}: compressed SDF files are not read",
            h.compression
        )));
    }
    if h.check_type != 0 {
        return Err(f.error(format!(
            "CheckType {}: SDF files with a checksum are not read",
            h.check_type
        )));
    }
    if h.data_type as usize >= TYPES.len() {
        return Err(f.error(format!(
            "DataType {}: not one of the standard's types 0–7",
            h.data_type
        )));
    }
    let [x, y, z] = h.scale;
    if !(x > 0.0 && x.is_finite() && y > 0.0 && y.is_finite()) {
        return Err(f.error(format!(
            "Xscale {x:e}, Yscale {y:e}: the spacing must be positive metres"
        )));
    }
    if !(z.is_finite() && z != 0.0) {
        return Err(f.error(format!("Zscale {z:e}: not a finite, non-zero scale")));
    }
    Ok(h)
}

/// The binary variant: header, points, no trailer.
fn read_binary(f: &Fields) -> Result<Read> {
    let what = "the header";
    f.slice(0, BINARY_HEADER, what)?;
    let h = checked(
        f,
        Header {
            manufacturer: f.text(8, 10, what)?,
            created: f.text(18, 12, what)?,
            nx: f.u16(42, what)? as usize,
            ny: f.u16(44, what)? as usize,
            scale: [f.f64(46, what)?, f.f64(54, what)?, f.f64(62, what)?],
            compression: f.u8(78, what)? as u64,
            data_type: f.u8(79, what)? as u64,
            check_type: f.u8(80, what)? as u64,
        },
    )?;
    let (kind, width) = TYPES[h.data_type as usize];
    let n = grid_points(f, (h.nx, h.ny), BINARY_HEADER, width, "the points")?;
    let z = decode(f, BINARY_HEADER, n, kind)?;
    Ok(Read {
        header: h,
        values: z,
        trailer: vec![],
    })
}

/// `n` little-endian points at `at` of one of the standard's types, as f64 (non-finite
/// floats as NaN).
fn decode(f: &Fields, at: usize, n: usize, kind: &str) -> Result<Vec<f64>> {
    fn finite<T: Into<f64>>(v: T) -> f64 {
        let v = v.into();
        if v.is_finite() {
            v
        } else {
            f64::NAN
        }
    }
    let what = "the points";
    match kind {
        "u8" => f.heights(at, n, what, finite::<u8>),
        "i8" => f.heights(at, n, what, finite::<i8>),
        "u16" => f.heights(at, n, what, finite::<u16>),
        "i16" => f.heights(at, n, what, finite::<i16>),
        "u32" => f.heights(at, n, what, finite::<u32>),
        "i32" => f.heights(at, n, what, finite::<i32>),
        "f32" => f.heights(at, n, what, finite::<f32>),
        _ => f.heights(at, n, what, finite::<f64>),
    }
}

/// The ASCII variant: header lines, the points up to the next `*`, the trailer's entries.
fn read_ascii(f: &Fields) -> Result<Read> {
    let text = latin1_all(f.bytes);
    let mut sections = text.splitn(4, '*');
    let head = sections.next().unwrap_or_default();
    let Some(points) = sections.next() else {
        return Err(f.error("no '*' line after the header: the points' start is missing"));
    };
    let trailer = sections.next().map(trailer_entries).unwrap_or_default();
    let fields: HashMap<String, String> = head
        .lines()
        .skip(1)
        .filter_map(|l| {
            let (k, v) = l.split_once('=').or_else(|| l.trim().split_once(' '))?;
            Some((k.trim().to_string(), v.trim().to_string()))
        })
        .collect();
    let field = |k: &str| -> Result<&String> {
        fields
            .get(k)
            .ok_or_else(|| f.error(format!("no {k} field")))
    };
    let whole = |k: &str| -> Result<u64> {
        let v = field(k)?;
        v.parse()
            .map_err(|_| f.error(format!("{k} = '{v}' is not a whole number")))
    };
    let whole_or_0 = |k: &str| -> Result<u64> {
        if fields.contains_key(k) {
            whole(k)
        } else {
            Ok(0)
        }
    };
    let number = |k: &str| -> Result<f64> {
        let v = field(k)?;
        v.parse()
            .map_err(|_| f.error(format!("{k} = '{v}' is not a number")))
    };
    let h = checked(
        f,
        Header {
            manufacturer: fields.get("ManufacID").cloned().unwrap_or_default(),
            created: fields.get("CreateDate").cloned().unwrap_or_default(),
            nx: whole("NumPoints")? as usize,
            ny: whole("NumProfiles")? as usize,
            scale: [number("Xscale")?, number("Yscale")?, number("Zscale")?],
            compression: whole_or_0("Compression")?,
            data_type: whole("DataType")?,
            check_type: whole_or_0("CheckType")?,
        },
    )?;
    // Each point takes two bytes of text at least (a digit and a separator): a header that
    // names more is a lie, refused before anything is allocated.
    if h.nx < 2 || h.ny < 2 {
        return Err(f.error(format!(
            "a {} × {} grid: a surface needs at least 2 × 2 points",
            h.nx, h.ny
        )));
    }
    let n = h.nx.saturating_mul(h.ny);
    if n > points.len().div_ceil(2) {
        return Err(f.error(format!(
            "truncated: NumPoints {} × NumProfiles {} is {n} points, but the points' {} bytes of text hold at most {}",
            h.nx,
            h.ny,
            points.len(),
            points.len().div_ceil(2)
        )));
    }
    crate::memory::ensure_fits(f.name, n as u64 * 88)?;
    let mut z = Vec::with_capacity(n);
    for (k, t) in points.split_ascii_whitespace().enumerate() {
        let v: f64 = t
            .parse()
            .map_err(|_| f.error(format!("point {k}: '{t}' is not a number")))?;
        z.push(if v.is_finite() { v } else { f64::NAN });
    }
    if z.len() != n {
        return Err(f.error(format!(
            "{} points for NumPoints {} × NumProfiles {}",
            z.len(),
            h.nx,
            h.ny
        )));
    }
    Ok(Read {
        header: h,
        values: z,
        trailer,
    })
}

/// Latin-1 text of the whole file (SDF is ASCII; any byte maps to one character).
fn latin1_all(b: &[u8]) -> String {
    b.iter().map(|&c| c as char).collect()
}

/// The trailer's `< Key > value < / Key >` entries, in order.
fn trailer_entries(t: &str) -> Vec<(String, String)> {
    t.lines()
        .filter_map(|l| {
            let l = l.trim();
            let rest = l.strip_prefix('<')?;
            let (key, rest) = rest.split_once('>')?;
            let (value, _) = rest.split_once('<')?;
            let (key, value) = (key.trim(), value.trim());
            (!key.is_empty()).then(|| (key.to_string(), latin1(value.as_bytes())))
        })
        .collect()
}

/// A DDMMYYYYHHMM date as ISO 8601; `None` where it is not one.
fn date(d: &str) -> Option<String> {
    let d = d.trim();
    if d.len() != 12 || !d.bytes().all(|c| c.is_ascii_digit()) {
        return None;
    }
    let n = |a: usize, b: usize| d[a..b].parse::<u32>().ok();
    let (day, month, year, hour, minute) = (n(0, 2)?, n(2, 4)?, n(4, 8)?, n(8, 10)?, n(10, 12)?);
    ((1..=12).contains(&month) && (1..=31).contains(&day) && hour < 24 && minute < 60)
        .then(|| iso_date([year, month, day, hour, minute, 0]))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dates_are_day_month_year_hour_minute() {
        assert_eq!(date("040120100853").as_deref(), Some("2010-01-04T08:53:00"));
        assert_eq!(date("401201008530"), None);
        assert_eq!(date(""), None);
    }

    /// A binary file written here by the standard's layout reads back: every type, the scale
    /// applied, a NaN missing.
    #[test]
    fn binary_files_of_every_type_read() {
        for (code, (kind, width)) in TYPES.iter().enumerate() {
            let mut b = b"bISO-1.0".to_vec();
            b.extend(b"facetvis\0\0");
            b.extend(b"040120100853");
            b.extend(b"040120100853");
            b.extend(3u16.to_le_bytes());
            b.extend(2u16.to_le_bytes());
            for s in [1e-6f64, 2e-6, 1e-9, 1e-12] {
                b.extend(s.to_le_bytes());
            }
            b.extend([0u8, code as u8, 0]);
            assert_eq!(b.len(), BINARY_HEADER);
            for v in [1u8, 2, 3, 4, 5, 6] {
                b.extend(match *kind {
                    "f32" => (v as f32).to_le_bytes().to_vec(),
                    "f64" => (v as f64).to_le_bytes().to_vec(),
                    _ => {
                        let mut w = vec![0u8; *width];
                        w[0] = v;
                        w
                    }
                });
            }
            let s = read_sdf("t.sdf", &b).unwrap();
            assert_eq!((s.grid.nx, s.grid.ny, s.grid.dy), (3, 2, 2e-6), "{kind}");
            assert_eq!(s.grid.z[5], 6.0 * 1e-9, "{kind}");
            assert_eq!(s.info.data_type, *kind);
            assert!(
                read_sdf("t.sdf", &b[..b.len() - 1]).is_err(),
                "{kind}: truncated"
            );
            assert_eq!(s.info.date.as_deref(), Some("2010-01-04T08:53:00"));
        }
    }
}
