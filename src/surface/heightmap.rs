//! Heightmap images: 8/16-bit grayscale PNG or TIFF, and 32-bit float grayscale TIFF.
//!
//! Pixel (column c, row r) of a W × H image becomes the vertex
//! (c·dx, (H − 1 − r)·dy, value·S): the image's **bottom row is y = 0**, so the picture shown
//! north-up is the surface seen from above with +x right and +y up. 8- and 16-bit values are
//! taken as integers (0–255, 0–65535) times the height scale S; float values as they are times
//! S, and a NaN or infinite float value is a missing point. The image becomes the height grid
//! of point (i, j) = (column c, y) (see [`crate::surface::height_grid`]), meshed by the split
//! asked for (default `anti`, along (c+1, y)–(c, y+1)), so an image and an X3P scan of the same
//! heights give the same mesh. A heightmap is a finite patch (not periodic).

use std::io::Cursor;
use std::path::Path;

use crate::error::{Error, Result};
use crate::surface::height_grid::{HeightGrid, Split};
use crate::surface::Surface;

/// Grid spacing and vertical scale of a heightmap.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct HeightmapScale {
    pub dx: f64,
    pub dy: f64,
    pub height_scale: f64,
}

impl Default for HeightmapScale {
    fn default() -> Self {
        HeightmapScale {
            dx: 1.0,
            dy: 1.0,
            height_scale: 1.0,
        }
    }
}

/// Reads a heightmap: PNG via `image`, TIFF via `tiff` (which `image` wraps, but without the
/// 32-bit float grayscale that height data needs).
pub fn read_heightmap(path: &Path, scale: HeightmapScale) -> Result<Surface> {
    let name = path.display().to_string();
    let bytes = super::file::read(path)?;
    read_heightmap_bytes(&name, &bytes, scale)
}

/// Decodes heightmap bytes (PNG or TIFF) with the default split and the missing points left
/// out; `name` names the input. (`spec::load` reads files with any split and filling.)
pub fn read_heightmap_bytes(name: &str, bytes: &[u8], scale: HeightmapScale) -> Result<Surface> {
    heightmap_grid(name, bytes, scale)?.mesh_with(name, Split::default(), 0, None)
}

/// Decodes heightmap bytes (PNG or TIFF) into a height grid (missing points kept as NaN).
pub fn heightmap_grid(name: &str, bytes: &[u8], scale: HeightmapScale) -> Result<HeightGrid> {
    let (w, h, values) = if bytes.starts_with(b"II*\0") || bytes.starts_with(b"MM\0*") {
        read_tiff(name, bytes)?
    } else {
        read_png(name, bytes)?
    };
    if w < 2 || h < 2 {
        return Err(Error::new(
            name,
            format!("a heightmap needs at least 2 × 2 pixels, this one is {w} × {h}"),
        ));
    }
    // Grid row y = 0 is the image's bottom row.
    let mut z = Vec::with_capacity(w * h);
    for y in 0..h {
        let r = h - 1 - y;
        z.extend(
            values[r * w..(r + 1) * w]
                .iter()
                .map(|v| v * scale.height_scale),
        );
    }
    if let Some(k) =
        (0..z.len()).find(|&k| !z[k].is_finite() && values[k % w + (h - 1 - k / w) * w].is_finite())
    {
        return Err(Error::new(
            name,
            format!(
                "pixel {k}: the height scale {} takes its height past the f64 range",
                scale.height_scale
            ),
        ));
    }
    HeightGrid::new(name, w, h, scale.dx, scale.dy, z)
}

fn read_png(name: &str, bytes: &[u8]) -> Result<(usize, usize, Vec<f64>)> {
    let img = image::ImageReader::new(Cursor::new(bytes))
        .with_guessed_format()
        .map_err(|e| Error::new(name, format!("cannot read image ({e})")))?
        .decode()
        .map_err(|e| Error::new(name, format!("not a readable PNG or TIFF heightmap ({e})")))?;
    let (w, h) = (img.width() as usize, img.height() as usize);
    let values = match img {
        image::DynamicImage::ImageLuma8(b) => b.into_raw().into_iter().map(f64::from).collect(),
        image::DynamicImage::ImageLuma16(b) => b.into_raw().into_iter().map(f64::from).collect(),
        other => {
            return Err(Error::new(
                name,
                format!(
                "heightmaps must be grayscale (8/16-bit, or 32-bit float TIFF); this image is {:?}",
                other.color()
            ),
            ))
        }
    };
    Ok((w, h, values))
}

fn read_tiff(name: &str, bytes: &[u8]) -> Result<(usize, usize, Vec<f64>)> {
    use tiff::decoder::{Decoder, DecodingResult};
    let bad = |e: tiff::TiffError| Error::new(name, format!("not a readable TIFF heightmap ({e})"));
    let mut dec = Decoder::new(Cursor::new(bytes)).map_err(bad)?;
    let (w, h) = dec.dimensions().map_err(bad)?;
    let ct = dec.colortype().map_err(bad)?;
    if !matches!(
        ct,
        tiff::ColorType::Gray(8) | tiff::ColorType::Gray(16) | tiff::ColorType::Gray(32)
    ) {
        return Err(Error::new(
            name,
            format!("heightmaps must be grayscale (8/16-bit, or 32-bit float TIFF); this TIFF is {ct:?}"),
        ));
    }
    let values: Vec<f64> = match dec.read_image().map_err(bad)? {
        DecodingResult::U8(v) => v.into_iter().map(f64::from).collect(),
        DecodingResult::U16(v) => v.into_iter().map(f64::from).collect(),
        DecodingResult::F32(v) => v.into_iter().map(f64::from).collect(),
        _ => {
            return Err(Error::new(
                name,
                "32-bit TIFF heightmaps must be floating point",
            ))
        }
    };
    if values.len() != (w as usize) * (h as usize) {
        return Err(Error::new(name, "TIFF has more than one sample per pixel"));
    }
    Ok((w as usize, h as usize, values))
}
