//! Alicona AL3D files (focus-variation microscopes, MeasureSuite): a magic line, then tags of
//! 52 bytes (a 20-byte key, a 30-byte value, CR LF), then a 256-byte comment, then the images
//! at the offsets the tags give.
//!
//! The tags read: `Version` and `TagCount` first, then `Cols`, `Rows`, `PixelSizeXMeter`,
//! `PixelSizeYMeter`, `DepthImageOffset`, `InvalidPixelValue`, `CreatingApplication`. The depth
//! image is little-endian f32 heights in metres, x fastest, row j at y = j·dy, each row padded
//! to a multiple of 8 bytes. A point is missing where it is NaN or equals `InvalidPixelValue`
//! to within f32 rounding of the decimal the tag writes (a relative 2⁻²²).

use std::collections::HashMap;

use crate::error::Result;
use crate::surface::binary::{grid_points, latin1, some, Fields};
use crate::surface::height_grid::HeightGrid;
use crate::surface::scan::Scan;
use crate::surface::scan_info::ScanInfo;

/// The format's name, in messages and `info`.
pub const NAME: &str = "Alicona AL3D";

/// The magic at byte 0.
pub const MAGIC: &[u8] = b"AliconaImaging\x00\r\n";
const TAG: usize = 52;

/// Reads an AL3D file's bytes; `name` names the file in errors.
pub fn read_al3d(name: &str, bytes: &[u8]) -> Result<Scan> {
    let f = Fields::le(name, bytes);
    if !bytes.starts_with(MAGIC) {
        return Err(f.error("no 'AliconaImaging' magic at byte 0: not an Alicona AL3D file"));
    }
    let tags = tags(&f)?;
    let tag =
        |k: &str| -> Result<&String> { tags.get(k).ok_or_else(|| f.error(format!("no {k} tag"))) };
    let number = |k: &str| -> Result<f64> {
        let v = tag(k)?;
        v.parse::<f64>()
            .map_err(|_| f.error(format!("tag {k} = '{v}' is not a number")))
    };
    let count = |k: &str| -> Result<usize> {
        let v = tag(k)?;
        v.parse::<usize>()
            .map_err(|_| f.error(format!("tag {k} = '{v}' is not a whole number")))
    };
    let (nx, ny) = (count("Cols")?, count("Rows")?);
    let at = count("DepthImageOffset")?;
    if at == 0 {
        return Err(f.error("DepthImageOffset is 0: the file holds no depth image"));
    }
    let row = (nx * 4).div_ceil(8) * 8;
    // The last row needs no padding after it.
    let rows = row
        .checked_mul(ny.saturating_sub(1))
        .and_then(|r| r.checked_add(4 * nx))
        .ok_or_else(|| f.error(format!("{nx} × {ny} points is too many")))?;
    f.slice(at, rows, &format!("the depth image ({nx} × {ny} points)"))?;
    grid_points(&f, (nx, ny), at, 4, "the depth image")?;
    let spacing = |k: &str| -> Result<f64> {
        let v = number(k)?;
        if v > 0.0 && v.is_finite() {
            Ok(v)
        } else {
            Err(f.error(format!("tag {k} = {v} is not a positive spacing")))
        }
    };
    let (dx, dy) = (spacing("PixelSizeXMeter")?, spacing("PixelSizeYMeter")?);
    let invalid = number("InvalidPixelValue").ok().filter(|v| v.is_finite());
    let missing = |v: f32| {
        v.is_nan() || invalid.is_some_and(|i| (v as f64 - i).abs() <= i.abs() * 2f64.powi(-22))
    };
    let mut z = Vec::with_capacity(nx * ny);
    for j in 0..ny {
        z.extend(f.heights(at + j * row, nx, "the depth image", |v: f32| {
            if missing(v) {
                f64::NAN
            } else {
                v as f64
            }
        })?);
    }
    let grid = HeightGrid::new(name, nx, ny, dx, dy, z)?;
    let comment_at = MAGIC.len() + TAG * (2 + tags.len());
    let info = ScanInfo {
        instrument: Some(match tags.get("CreatingApplication") {
            Some(a) => format!("Alicona Imaging ({a})"),
            None => "Alicona Imaging".into(),
        }),
        comment: f
            .slice(comment_at, 256, "the comment")
            .ok()
            .and_then(|c| some(latin1(c))),
        ..ScanInfo::of(NAME, "f32")
    };
    Ok(Scan { grid, info })
}

/// The tags after `Version` and `TagCount`, by key.
fn tags(f: &Fields) -> Result<HashMap<String, String>> {
    let tag = |k: usize| -> Result<(String, String)> {
        let at = MAGIC.len() + k * TAG;
        let what = format!("tag {}", k + 1);
        if f.slice(at + 50, 2, &what)? != b"\r\n" {
            return Err(f.error(format!("{what} does not end in CR LF: a corrupted header")));
        }
        Ok((f.text(at, 20, &what)?, f.text(at + 20, 30, &what)?))
    };
    let (version, _) = tag(0)?;
    let (count_key, count) = tag(1)?;
    if version != "Version" || count_key != "TagCount" {
        return Err(f.error("the first tags are not Version and TagCount"));
    }
    let count: usize = count
        .parse()
        .map_err(|_| f.error(format!("TagCount '{count}' is not a whole number")))?;
    // Each tag is 52 bytes of the file: a count beyond it is a lie.
    let bytes = count.checked_add(2).and_then(|c| c.checked_mul(TAG));
    f.slice(MAGIC.len(), bytes.unwrap_or(usize::MAX), "the tags")?;
    (2..count + 2).map(tag).collect()
}
