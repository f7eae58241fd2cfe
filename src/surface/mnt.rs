//! Digital Surf MountainsMap documents (`.mnt`, what Mountains saves by default): a compound
//! document (OLE2, opened with the `cfb` crate) whose `ScopedContents` stream holds the
//! document as nested tagged entries; `XmlHeader` names the software that wrote it.
//!
//! An entry is a u16 tag, a u64 size and its bytes; tag 0xFFFF is a 10-byte section marker
//! with no bytes. The stream is a u64 (its length less 8), then entries; the path to the
//! surface is the top entry 0x0001 (the document), its 0x02BD, that one's 0x0002, then 0x0001:
//! a list of objects, each preceded by its length (a u64, 10 + its size). An object is an
//! entry whose first child 0x0001 holds its type (u32 in a child 0x0001) and whose second
//! child 0x0002 holds its fields. The types read:
//!
//! | type | object | fields read |
//! | --- | --- | --- |
//! | 9012 | a studiable (a measured object of the document) | the objects among its fields |
//! | 9062 | a surface | name (text), the axes X, Y, Z, the data (a 9049 object) |
//! | 9049 | a surface's data | points (u32), then u64 bytes and zlib blocks |
//!
//! An axis is an entry of fields 0x0001 id (u32: 1, 2, 3), 0x0002 name (`X`, `Y`, `Z`), then
//! 0x0001 step (f64) in the unit 0x0002, the display unit 0x0003, their ratio 0x0004 (f64),
//! the offset 0x0005 (f64, display unit), 0x0006, then for X and Y 0x0001 the points (u32),
//! for Z 0x0001, 0x0002 the smallest and largest count (i32). Text is a byte 0x04, then
//! UTF-16LE. The data's blocks are each a u64 first point, a u32 number of points, a u32
//! compressed size and a zlib stream of i32 counts; they may come in any order and must
//! cover every point once. Points are x fastest, row j at y = j·dy (as SUR); a height is
//! the count × the Z step. The format's marker for missing points is not known: a count
//! outside the Z axis's stated range is refused, not guessed at. The first surface of the
//! first studiable is read; the others are named in a warning.

use std::io::{Cursor, Read};

use crate::error::{Error, Result};
use crate::surface::binary::metres_per;
use crate::surface::height_grid::HeightGrid;
use crate::surface::scan::Scan;
use crate::surface::scan_info::ScanInfo;

/// The format's name, in messages and `info`.
pub const NAME: &str = "Digital Surf Mountains MNT";

/// What every compound document (OLE2) starts with.
pub const MAGIC: &[u8] = &[0xd0, 0xcf, 0x11, 0xe0, 0xa1, 0xb1, 0x1a, 0xe1];
const STUDIABLE: u32 = 9012;
const SURFACE: u32 = 9062;
const SURFACE_DATA: u32 = 9049;

/// One tagged entry: its tag and bytes.
#[derive(Clone, Copy)]
struct Entry<'a> {
    tag: u16,
    data: &'a [u8],
}

/// One axis: its step and offset in metres, and its points (X, Y) or count range (Z).
struct Axis {
    step: f64,
    offset: f64,
    range: (i64, i64),
}

/// Reads a Mountains document's bytes; `name` names the file in errors.
pub fn read_mnt(name: &str, bytes: &[u8]) -> Result<Scan> {
    let fail = |p: String| Error::new(name, p);
    if !bytes.starts_with(MAGIC) {
        return Err(fail(
            "no compound-document signature at byte 0: not a Mountains document".into(),
        ));
    }
    let mut doc = cfb::CompoundFile::open(Cursor::new(bytes))
        .map_err(|e| fail(format!("not a readable compound document ({e})")))?;
    let contents = stream(&mut doc, "ScopedContents", bytes.len(), &fail)?;
    let software = stream(&mut doc, "XmlHeader", bytes.len(), &fail)
        .ok()
        .and_then(|x| software(&x));
    let surfaces = surfaces(&contents, &fail)?;
    let Some((label, fields)) = surfaces.first() else {
        return Err(fail(
            "no surface: the document's studiables hold no surface object".into(),
        ));
    };
    let scan = surface(name, fields, &fail)?;
    let notes = surfaces[1..]
        .iter()
        .map(|(l, _)| format!("also holds the surface '{l}', not read"))
        .collect();
    let info = ScanInfo {
        offset: scan.offset,
        instrument: software,
        comment: (!label.is_empty()).then(|| label.clone()),
        notes,
        ..ScanInfo::of(NAME, "i32")
    };
    Ok(Scan {
        grid: scan.grid,
        info,
    })
}

/// The bytes of stream `path`, refused if absent or larger than the file could hold.
fn stream(
    doc: &mut cfb::CompoundFile<Cursor<&[u8]>>,
    path: &str,
    file_len: usize,
    fail: &dyn Fn(String) -> Error,
) -> Result<Vec<u8>> {
    let len = match doc.entry(path) {
        Ok(e) if e.is_stream() => e.len(),
        _ => return Err(fail(format!("no {path} stream: not a Mountains document"))),
    };
    if len > file_len as u64 {
        return Err(fail(format!(
            "the {path} stream says {len} bytes, more than the file's {file_len}"
        )));
    }
    let mut out = Vec::with_capacity(len as usize);
    doc.open_stream(path)
        .and_then(|mut s| s.read_to_end(&mut out))
        .map_err(|e| fail(format!("the {path} stream cannot be read ({e})")))?;
    Ok(out)
}

/// The software that wrote the document (`XmlHeader`'s ProductName and Version), if given.
fn software(xml: &[u8]) -> Option<String> {
    let units: Vec<u16> = xml
        .chunks_exact(2)
        .map(|c| u16::from_le_bytes([c[0], c[1]]))
        .collect();
    let text = String::from_utf16_lossy(&units);
    let doc = roxmltree::Document::parse(&text[text.find("<?xml")?..]).ok()?;
    let field = |tag: &str| {
        doc.descendants()
            .find(|n| n.has_tag_name(tag))
            .and_then(|n| n.text())
            .map(str::trim)
            .filter(|t| !t.is_empty())
    };
    Some(match (field("ProductName"), field("Version")) {
        (Some(p), Some(v)) => format!("{p} {v}"),
        (Some(p), None) => p.to_string(),
        _ => return None,
    })
}

/// The entries of `b`, each within it; 0xFFFF section markers are skipped. A list of
/// objects (`listed`) has each entry preceded by its length.
fn entries<'a>(
    b: &'a [u8],
    listed: bool,
    what: &str,
    fail: &dyn Fn(String) -> Error,
) -> Result<Vec<Entry<'a>>> {
    let mut out = vec![];
    let mut at = 0;
    let u64_at = |at: usize| -> Option<u64> {
        Some(u64::from_le_bytes(b.get(at..at + 8)?.try_into().ok()?))
    };
    let bad = |at: usize| {
        fail(format!(
            "{what}: the entry at byte {at} runs past its end ({} bytes)",
            b.len()
        ))
    };
    while at < b.len() {
        let start = at;
        if listed {
            at += 8;
        }
        let tag = b
            .get(at..at + 2)
            .map(|t| u16::from_le_bytes([t[0], t[1]]))
            .ok_or_else(|| bad(start))?;
        let size = u64_at(at + 2).ok_or_else(|| bad(start))?;
        at += 10;
        if tag == 0xffff {
            continue;
        }
        let end = usize::try_from(size)
            .ok()
            .and_then(|s| at.checked_add(s))
            .filter(|&e| e <= b.len())
            .ok_or_else(|| bad(start))?;
        if listed && u64_at(start) != Some(size + 10) {
            return Err(fail(format!(
                "{what}: the object at byte {start} says {} bytes, but its entry holds {}",
                u64_at(start).unwrap_or(0),
                size + 10
            )));
        }
        out.push(Entry {
            tag,
            data: &b[at..end],
        });
        at = end;
    }
    Ok(out)
}

/// The first entry tagged `tag`, or a refusal naming what is missing.
fn child<'a>(
    es: &[Entry<'a>],
    tag: u16,
    what: &str,
    fail: &dyn Fn(String) -> Error,
) -> Result<&'a [u8]> {
    es.iter()
        .find(|e| e.tag == tag)
        .map(|e| e.data)
        .ok_or_else(|| {
            fail(format!(
                "no entry 0x{tag:04x} in {what}: not a Mountains document this reader knows"
            ))
        })
}

/// An object's type and fields, where `b` is one (first child 0x0001 holding a u32 type in its
/// own 0x0001, second child 0x0002 the fields); `None` otherwise.
fn object(b: &[u8]) -> Option<(u32, &[u8])> {
    let none = |_: String| Error::new("", "");
    let es = entries(b, false, "", &none).ok()?;
    let (head, fields) = (es.first()?, es.get(1)?);
    if head.tag != 1 || fields.tag != 2 {
        return None;
    }
    let id = entries(head.data, false, "", &none).ok()?;
    let t = id.first().filter(|e| e.tag == 1 && e.data.len() == 4)?;
    Some((u32::from_le_bytes(t.data.try_into().ok()?), fields.data))
}

/// The surfaces of the document's studiables, in order: each its name and fields.
fn surfaces<'a>(
    contents: &'a [u8],
    fail: &dyn Fn(String) -> Error,
) -> Result<Vec<(String, &'a [u8])>> {
    let head = contents
        .get(..8)
        .map(|h| u64::from_le_bytes(h.try_into().expect("8 bytes")));
    if head != Some(contents.len() as u64 - 8) {
        return Err(fail(format!(
            "the ScopedContents stream says {} bytes, but holds {}",
            head.map_or(0, |h| h + 8),
            contents.len()
        )));
    }
    let top = entries(&contents[8..], false, "the document", fail)?;
    let doc = entries(
        child(&top, 1, "the stream", fail)?,
        false,
        "the document",
        fail,
    )?;
    let store = entries(
        child(&doc, 0x02bd, "the document", fail)?,
        false,
        "the objects",
        fail,
    )?;
    let list = entries(
        child(&store, 2, "the objects", fail)?,
        false,
        "the objects",
        fail,
    )?;
    let objects = entries(
        child(&list, 1, "the objects", fail)?,
        true,
        "the objects",
        fail,
    )?;
    let mut out = vec![];
    for o in &objects {
        let Some((STUDIABLE, fields)) = object(o.data) else {
            continue;
        };
        for f in entries(fields, false, "a studiable", fail)? {
            if let Some((SURFACE, s)) = object(f.data) {
                let es = entries(s, false, "a surface", fail)?;
                let label = es
                    .first()
                    .filter(|e| e.tag == 1)
                    .map_or_else(String::new, |e| text(e.data));
                out.push((label, s));
            }
        }
    }
    Ok(out)
}

/// Text as the document stores it: a byte 0x04, then UTF-16LE.
fn text(b: &[u8]) -> String {
    let units: Vec<u16> = b
        .get(1..)
        .unwrap_or_default()
        .chunks_exact(2)
        .map(|c| u16::from_le_bytes([c[0], c[1]]))
        .collect();
    String::from_utf16_lossy(&units)
        .trim_matches(|c: char| c == '\0' || c.is_whitespace())
        .to_string()
}

/// A surface read from its fields: the grid and the axes' offsets.
struct Measured {
    grid: HeightGrid,
    offset: [f64; 3],
}

/// The surface of `fields`: its three axes and its data object.
fn surface(name: &str, fields: &[u8], fail: &dyn Fn(String) -> Error) -> Result<Measured> {
    let es = entries(fields, false, "the surface", fail)?;
    let mut axes: [Option<Axis>; 3] = [None, None, None];
    let mut data = vec![];
    for e in &es {
        if let Some((SURFACE_DATA, d)) = object(e.data) {
            data.push(d);
        } else if let Some((k, a)) = axis(e.data, fail)? {
            axes[k].get_or_insert(a);
        }
    }
    let [Some(x), Some(y), Some(z)] = axes else {
        return Err(fail(
            "the surface lacks an axis (X, Y and Z are needed)".into(),
        ));
    };
    let Some(d) = data.first() else {
        return Err(fail("the surface holds no data object".into()));
    };
    if data.len() > 1 {
        return Err(fail(format!(
            "the surface holds {} data objects (layers): only single-layer surfaces are read",
            data.len()
        )));
    }
    let (nx, ny) = (x.range.0 as usize, y.range.0 as usize);
    let counts = counts(d, nx, ny, fail)?;
    let (lo, hi) = z.range;
    if let Some(c) = counts.iter().find(|&&c| (c as i64) < lo || (c as i64) > hi) {
        return Err(fail(format!(
            "count {c} outside the Z axis's range [{lo}, {hi}]: a marker for missing points this reader does not know"
        )));
    }
    let z_step = z.step;
    let heights = counts.iter().map(|&c| c as f64 * z_step).collect();
    Ok(Measured {
        grid: HeightGrid::new(name, nx, ny, x.step, y.step, heights)?,
        offset: [x.offset, y.offset, z.offset],
    })
}

/// The axis in `b` (its index 0, 1, 2 for X, Y, Z and its values), where `b` is one.
fn axis(b: &[u8], fail: &dyn Fn(String) -> Error) -> Result<Option<(usize, Axis)>> {
    let none = |_: String| Error::new("", "");
    let Ok(es) = entries(b, false, "", &none) else {
        return Ok(None);
    };
    let tags: Vec<u16> = es.iter().map(|e| e.tag).collect();
    if tags.len() < 10 || tags[..8] != [1, 2, 1, 2, 3, 4, 5, 6] || es[0].data.len() != 4 {
        return Ok(None);
    }
    let id = u32::from_le_bytes(es[0].data.try_into().expect("4 bytes"));
    let label = text(es[1].data);
    let k = match (id, label.as_str()) {
        (1, "X") => 0,
        (2, "Y") => 1,
        (3, "Z") => 2,
        _ => return Ok(None),
    };
    let f64_of = |e: &Entry, what: &str| -> Result<f64> {
        let v = e.data.try_into().map(f64::from_le_bytes).map_err(|_| {
            fail(format!(
                "the {label} axis's {what} is {} bytes, not an f64",
                e.data.len()
            ))
        })?;
        if v.is_finite() {
            Ok(v)
        } else {
            Err(fail(format!("the {label} axis's {what} {v} is not finite")))
        }
    };
    let i32_of = |e: &Entry, what: &str| -> Result<i64> {
        e.data
            .try_into()
            .map(|b| i32::from_le_bytes(b) as i64)
            .map_err(|_| {
                fail(format!(
                    "the {label} axis's {what} is {} bytes, not a 32-bit number",
                    e.data.len()
                ))
            })
    };
    let unit = |e: &Entry| -> Result<f64> {
        let u = text(e.data);
        metres_per(&u).ok_or_else(|| {
            fail(format!(
                "the {label} axis's unit '{u}' is not a length unit"
            ))
        })
    };
    let step = f64_of(&es[2], "step")? * unit(&es[3])?;
    if step <= 0.0 {
        return Err(fail(format!(
            "the {label} axis's step {step} m is not positive"
        )));
    }
    let offset = f64_of(&es[6], "offset")? * unit(&es[4])?;
    let range = if k < 2 {
        let n = i32_of(&es[8], "points")?;
        if n < 2 {
            return Err(fail(format!(
                "{n} points along {label}: a surface needs at least 2"
            )));
        }
        (n, n)
    } else {
        let lo = i32_of(&es[8], "smallest count")?;
        let hi = es
            .get(9)
            .map_or(Ok(i32::MAX as i64), |e| i32_of(e, "largest count"))?;
        (lo, hi)
    };
    Ok(Some((
        k,
        Axis {
            step,
            offset,
            range,
        },
    )))
}

/// The data object's i32 counts, x fastest: its blocks decompressed into place, each within
/// the grid, together covering every point once.
fn counts(d: &[u8], nx: usize, ny: usize, fail: &dyn Fn(String) -> Error) -> Result<Vec<i32>> {
    let es = entries(d, false, "the data", fail)?;
    let points = nx
        .checked_mul(ny)
        .ok_or_else(|| fail(format!("{nx} × {ny} points is too many")))?;
    let stated = child(&es, 1, "the data", fail)?;
    let stated = stated
        .try_into()
        .map(u32::from_le_bytes)
        .unwrap_or(u32::MAX) as usize;
    if stated != points {
        return Err(fail(format!(
            "the data says {stated} points for a {nx} × {ny} grid"
        )));
    }
    let blocks = child(&es, 2, "the data", fail)?;
    let total = blocks
        .get(..8)
        .map(|b| u64::from_le_bytes(b.try_into().expect("8 bytes")));
    if total != Some(4 * points as u64) {
        return Err(fail(format!(
            "the data says {} bytes for {points} points of 4 bytes",
            total.unwrap_or(0)
        )));
    }
    crate::memory::ensure_fits("the surface", points as u64 * 84)?;
    // The block headers first (cheap), then the blocks inflated in parallel into their
    // disjoint parts of the grid.
    let mut parts: Vec<(usize, usize, &[u8])> = vec![];
    let mut at = 8;
    while at < blocks.len() {
        let head = blocks.get(at..at + 16).ok_or_else(|| {
            fail(format!(
                "truncated: the block header at byte {at} of the data"
            ))
        })?;
        let first = u64::from_le_bytes(head[..8].try_into().expect("8 bytes"));
        let n = u32::from_le_bytes(head[8..12].try_into().expect("4 bytes")) as u64;
        let len = u32::from_le_bytes(head[12..16].try_into().expect("4 bytes")) as usize;
        let end = first
            .checked_add(n)
            .filter(|&e| e <= points as u64)
            .ok_or_else(|| {
                fail(format!(
                    "a block of points {first} + {n} runs past the {points} points"
                ))
            })?;
        let z = blocks.get(at + 16..at + 16 + len).ok_or_else(|| {
            fail(format!(
                "truncated: a block of {len} compressed bytes at byte {at} of the data"
            ))
        })?;
        parts.push((first as usize, end as usize, z));
        at += 16 + len;
    }
    parts.sort_by_key(|p| p.0);
    let mut next = 0;
    for &(first, end, _) in &parts {
        match first.cmp(&next) {
            std::cmp::Ordering::Less => {
                return Err(fail(format!("the blocks overlap at point {first}")))
            }
            std::cmp::Ordering::Greater => {
                return Err(fail(format!(
                    "no block holds point {next}: the data is incomplete"
                )))
            }
            _ => next = end,
        }
    }
    if next < points {
        return Err(fail(format!(
            "no block holds point {next}: the data is incomplete"
        )));
    }
    let mut out = vec![0i32; points];
    let mut slices = vec![];
    let mut rest = out.as_mut_slice();
    for &(first, end, z) in &parts {
        let (here, after) = rest.split_at_mut(end - first);
        slices.push((here, z));
        rest = after;
    }
    use rayon::prelude::*;
    slices
        .into_par_iter()
        .try_for_each(|(here, z)| inflate(z, here))
        .map_err(fail)?;
    Ok(out)
}

/// One zlib block into `here`: exactly its points' i32 counts, no more, no fewer; else the
/// problem.
fn inflate(z: &[u8], here: &mut [i32]) -> std::result::Result<(), String> {
    let want = 4 * here.len() as u64;
    let mut raw = Vec::with_capacity(want as usize);
    flate2::read::ZlibDecoder::new(z)
        .take(want + 1)
        .read_to_end(&mut raw)
        .map_err(|e| format!("a block of the data does not decompress ({e})"))?;
    if raw.len() as u64 != want {
        return Err(format!(
            "a block of {} points decompresses to {} bytes, not {want}",
            here.len(),
            raw.len()
        ));
    }
    for (o, c) in here.iter_mut().zip(raw.chunks_exact(4)) {
        *o = i32::from_le_bytes([c[0], c[1], c[2], c[3]]);
    }
    Ok(())
}
