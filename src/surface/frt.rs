//! FRT MicroProf files (chromatic confocal and other profilometers): `FRTM_GLIDERV1.00` or
//! `…1.01`, little-endian, a list of blocks.
//!
//! After the 12-byte magic, the 4-byte version and a u16 block count, each block is a u16
//! type, its size (u32 in version 1.00, u64 in 1.01), then its bytes. The blocks read:
//!
//! | type | field |
//! | --- | --- |
//! | 0x0066 | points along x, along y, bits a point (u32 each; 16 or 32) |
//! | 0x0067 | lengths along x, y (f64, m), offsets x, y (f64, m): reported, not applied |
//! | 0x006c | measuring range (u32), height scale (f64, m a count) |
//! | 0x007d | the buffers: 4 u16 ids, then per buffer its type, nx, ny, bits (u32 each) and points |
//! | 0x000b | the topography alone, as 0x0066 sizes it (read where there is no 0x007d) |
//! | 0x0072 | measurement start, end (u32, Unix seconds) |
//! | 0x008e | the sensor's serial number (u32 length, then the text) |
//!
//! Points are u16 (16 bits) or i32 (32) counts × the height scale, x fastest, row j at
//! y = j·dy (the first row stored is the bottom row of the image as FRT's and Gwyddion's
//! software show it); a count of 1 marks a missing point. The spacing is length over points.
//! A buffer's type is a kind (the low 16 bits less the filtered flag 0x20: 1 piezo,
//! 2 intensity, 4 topography, …) with the sensor (0x10000000: bottom) and a counter
//! (bits 24–27); the first topography buffer is read and the others are named in a warning.
//! Other versions, and files without topography, are refused by name.

use crate::error::Result;
use crate::surface::binary::{grid_points, some, Fields};
use crate::surface::height_grid::HeightGrid;
use crate::surface::scan::Scan;
use crate::surface::scan_info::{iso_from_unix, ScanInfo};

/// The format's name, in messages and `info`.
pub const NAME: &str = "FRT MicroProf";

/// What every FRT file starts with; the version follows it.
pub const MAGIC: &[u8] = b"FRTM_GLIDERV";
/// The count that marks a missing point.
pub const MISSING: i64 = 1;
const TOPOGRAPHY: u32 = 0x0004;

/// A block: its type and where its bytes lie.
#[derive(Clone, Copy)]
struct Block {
    kind: u16,
    at: usize,
    len: usize,
}

/// One image of the file: its buffer type, size, bits a point, and where its points start.
#[derive(Clone, Copy)]
struct Image {
    kind: u32,
    nx: usize,
    ny: usize,
    bits: u32,
    at: usize,
}

/// Reads an FRT file's bytes; `name` names the file in errors.
pub fn read_frt(name: &str, bytes: &[u8]) -> Result<Scan> {
    let f = Fields::le(name, bytes);
    if !bytes.starts_with(MAGIC) {
        return Err(f.error("no 'FRTM_GLIDERV' at byte 0: not an FRT MicroProf file"));
    }
    let version = f.text(MAGIC.len(), 4, "the header")?;
    let wide = match version.as_str() {
        "1.00" => false,
        "1.01" => true,
        v => {
            return Err(f.error(format!(
                "FRT version '{v}': only versions 1.00 and 1.01 are read"
            )))
        }
    };
    let blocks = blocks(&f, wide)?;
    let find = |kind: u16| blocks.iter().find(|b| b.kind == kind).copied();
    let need = |kind: u16, len: usize, what: &str| -> Result<usize> {
        let b = find(kind).ok_or_else(|| {
            f.error(format!(
                "no block 0x{kind:04x} ({what}): the file cannot be read"
            ))
        })?;
        if b.len < len {
            return Err(f.error(format!(
                "block 0x{kind:04x} ({what}) holds {} bytes, fewer than its {len}",
                b.len
            )));
        }
        Ok(b.at)
    };
    let (images, others) = images(&f, &blocks)?;
    let Some(img) = images else {
        return Err(f.error(format!(
            "no topography: the file holds {}",
            if others.is_empty() {
                "no image".into()
            } else {
                others.join(", ")
            }
        )));
    };
    let scan = need(0x0067, 16, "the scan size")?;
    let (lx, ly) = (
        f.f64(scan, "the scan size")?,
        f.f64(scan + 8, "the scan size")?,
    );
    if !(lx > 0.0 && ly > 0.0 && lx.is_finite() && ly.is_finite()) {
        return Err(f.error(format!(
            "scan size {lx} × {ly} m: the lengths must be positive"
        )));
    }
    let at = need(0x006c, 12, "the height scale")?;
    let scale = f.f64(at + 4, "the height scale")?;
    if !(scale > 0.0 && scale.is_finite()) {
        return Err(f.error(format!("height scale {scale} m a count is not positive")));
    }
    let z = heights(&f, img, scale)?;
    let grid = HeightGrid::new(
        name,
        img.nx,
        img.ny,
        lx / img.nx as f64,
        ly / img.ny as f64,
        z,
    )?;
    let offset = if find(0x0067).is_some_and(|b| b.len >= 32) {
        [
            f.f64(scan + 16, "the scan size")?,
            f.f64(scan + 24, "the scan size")?,
            0.0,
        ]
    } else {
        [0.0; 3]
    };
    let info = ScanInfo {
        offset,
        date: match find(0x0072) {
            Some(b) if b.len >= 4 => iso_from_unix(f.u32(b.at, "the time")? as i64),
            _ => None,
        },
        instrument: Some(match serial(&f, find(0x008e))? {
            Some(s) => format!("FRT MicroProf, sensor {s}"),
            None => "FRT MicroProf".into(),
        }),
        comment: match find(0x0065) {
            Some(b) => some(f.text(b.at, b.len, "the description")?),
            None => None,
        },
        notes: others
            .iter()
            .map(|o| format!("also holds {o}, not read"))
            .collect(),
        ..ScanInfo::of(NAME, if img.bits == 16 { "u16" } else { "i32" })
    };
    Ok(Scan { grid, info })
}

/// The file's blocks, each within the file; a block that runs past the end, or a type seen
/// twice, is refused.
fn blocks(f: &Fields, wide: bool) -> Result<Vec<Block>> {
    let count = f.u16(16, "the block count")? as usize;
    let head = if wide { 10 } else { 6 };
    let mut at = 18;
    let mut out: Vec<Block> = Vec::with_capacity(count);
    for k in 0..count {
        let what = format!("block {} of {count}", k + 1);
        let kind = f.u16(at, &what)?;
        let len = if wide {
            let lo = f.u32(at + 2, &what)? as u64;
            let hi = f.u32(at + 6, &what)? as u64;
            usize::try_from(lo | hi << 32).unwrap_or(usize::MAX)
        } else {
            f.u32(at + 2, &what)? as usize
        };
        let start = at + head;
        f.slice(
            start,
            len,
            &format!("{what} (type 0x{kind:04x}, {len} bytes)"),
        )?;
        if out.iter().any(|b| b.kind == kind) {
            return Err(f.error(format!("block 0x{kind:04x} appears twice")));
        }
        out.push(Block {
            kind,
            at: start,
            len,
        });
        at = start + len;
    }
    Ok(out)
}

/// The first topography image (from the buffers 0x007d, else block 0x000b sized by block
/// 0x0066) and the names of the other images.
fn images(f: &Fields, blocks: &[Block]) -> Result<(Option<Image>, Vec<String>)> {
    let mut all = vec![];
    if let Some(b) = blocks.iter().find(|b| b.kind == 0x007d) {
        let end = b.at + b.len;
        let mut at = b.at + 8;
        while at + 16 <= end {
            let what = format!("buffer {} of block 0x007d", all.len() + 1);
            let img = image(f, f.u32(at, &what)?, at + 4, at + 16, &what)?;
            let bytes = img.nx * img.ny * (img.bits as usize / 8);
            if img.at + bytes > end {
                return Err(f.error(format!(
                    "{what}: {} × {} points of {} bits run past the block's end",
                    img.nx, img.ny, img.bits
                )));
            }
            all.push(img);
            at = img.at + bytes;
        }
    } else if let Some(b) = blocks.iter().find(|b| b.kind == 0x000b) {
        let size = blocks
            .iter()
            .find(|b| b.kind == 0x0066 && b.len >= 12)
            .ok_or_else(|| f.error("block 0x000b (the topography) without its size (0x0066)"))?;
        let img = image(
            f,
            TOPOGRAPHY,
            size.at,
            b.at,
            "block 0x0066 (the image size)",
        )?;
        let need = img.nx * img.ny * (img.bits as usize / 8);
        if b.len != need {
            return Err(f.error(format!(
                "block 0x000b holds {} bytes, but {} × {} points of {} bits need {need}",
                b.len, img.nx, img.ny, img.bits
            )));
        }
        all.push(img);
    }
    let first = all.iter().position(|i| i.kind & 0xffdf == TOPOGRAPHY);
    let others = (0..all.len())
        .filter(|&k| Some(k) != first)
        .map(|k| describe(all[k].kind))
        .collect();
    Ok((first.map(|k| all[k]), others))
}

/// An image of buffer type `kind` whose nx, ny and bits (u32 each) lie at `dims` and whose
/// points start at `data`, checked: 16 or 32 bits, at least 2 × 2 points, and points that
/// fit in the file and in memory.
fn image(f: &Fields, kind: u32, dims: usize, data: usize, what: &str) -> Result<Image> {
    let (nx, ny) = (f.u32(dims, what)? as usize, f.u32(dims + 4, what)? as usize);
    let bits = f.u32(dims + 8, what)?;
    if bits != 16 && bits != 32 {
        return Err(f.error(format!(
            "{what}: {bits} bits a point: only 16 and 32 are read"
        )));
    }
    grid_points(f, (nx, ny), data, bits as usize / 8, "the points")?;
    Ok(Image {
        kind,
        nx,
        ny,
        bits,
        at: data,
    })
}

/// The image's heights in metres, NaN where the count is [`MISSING`].
fn heights(f: &Fields, img: Image, scale: f64) -> Result<Vec<f64>> {
    let n = img.nx * img.ny;
    let z = |c: i64| {
        if c == MISSING {
            f64::NAN
        } else {
            c as f64 * scale
        }
    };
    if img.bits == 16 {
        f.heights(img.at, n, "the points", |c: u16| z(c as i64))
    } else {
        f.heights(img.at, n, "the points", |c: i32| z(c as i64))
    }
}

/// A buffer type as FRT's software names it: kind, sensor and counter, e.g.
/// `Intensity (top sensor) 2`.
fn describe(kind: u32) -> String {
    const KINDS: [(u32, &str); 14] = [
        (0x0001, "Piezo"),
        (0x0002, "Intensity"),
        (0x0004, "Topography"),
        (0x0008, "Real part"),
        (0x0010, "Imaginary part"),
        (0x0040, "Camera"),
        (0x0080, "Thickness"),
        (0x0100, "DIB from file"),
        (0x0200, "Absolute value"),
        (0x0400, "Phase"),
        (0x0800, "Sample thickness"),
        (0x1000, "AFM"),
        (0x2000, "Quality"),
        (0x4001, "Fit"),
    ];
    let k = kind & 0xffdf;
    let name = KINDS.iter().find(|(v, _)| *v == k).map_or_else(
        || format!("buffer type 0x{kind:08x}"),
        |(_, n)| n.to_string(),
    );
    let sensor = if kind & 0x1000_0000 != 0 {
        "bottom"
    } else {
        "top"
    };
    format!("{name} ({sensor} sensor) {}", ((kind >> 24) & 0xf) + 1)
}

/// The sensor's serial number from block 0x008e (u32 length, then the text), if any.
fn serial(f: &Fields, block: Option<Block>) -> Result<Option<String>> {
    let Some(b) = block.filter(|b| b.len >= 4) else {
        return Ok(None);
    };
    let len = (f.u32(b.at, "the serial number")? as usize).min(b.len - 4);
    Ok(some(f.text(b.at + 4, len, "the serial number")?))
}
