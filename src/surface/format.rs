//! Which reader a surface file goes to: by its magic bytes where its format has them, by its
//! extension where it has none (Sensofar PLU, OBJ). Where the two disagree the file is
//! refused with both named, rather than handed to a reader that would decode it wrongly.

use crate::error::{Error, Result};
use crate::surface::{al3d, metropro, opd, sdf, sur, tmd};

/// The kinds of surface file.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    X3p,
    Sur,
    Plu,
    Opd,
    MetroPro,
    Al3d,
    /// ISO 25178-71 SDF, ASCII or binary.
    Sdf,
    /// TrueMap TMD (version 2.0).
    Tmd,
    /// A PNG or TIFF heightmap.
    Image,
    Obj,
}

impl Format {
    /// Every format read, in the order messages list them.
    pub const ALL: [Format; 10] = [
        Format::X3p,
        Format::Sur,
        Format::Plu,
        Format::Opd,
        Format::MetroPro,
        Format::Al3d,
        Format::Sdf,
        Format::Tmd,
        Format::Image,
        Format::Obj,
    ];

    /// The format's name, for messages.
    pub fn name(self) -> &'static str {
        match self {
            Format::X3p => "X3P",
            Format::Sur => "Digital Surf SUR",
            Format::Plu => "Sensofar PLU",
            Format::Opd => "Wyko OPD",
            Format::MetroPro => "Zygo MetroPro DAT",
            Format::Al3d => "Alicona AL3D",
            Format::Sdf => "ISO 25178-71 SDF",
            Format::Tmd => "TrueMap TMD",
            Format::Image => "PNG or TIFF heightmap",
            Format::Obj => "OBJ",
        }
    }

    /// The magic a file of this format must start with, described; `None` for formats without
    /// one, and for images, whose decoders judge them.
    fn magic(self) -> Option<&'static str> {
        Some(match self {
            Format::X3p => "a zip archive's PK",
            Format::Sur => "DIGITAL SURF at byte 0",
            Format::Opd => "Directory at byte 2",
            Format::MetroPro => "0x881B036F at byte 0",
            Format::Al3d => "AliconaImaging at byte 0",
            Format::Sdf => "aISO-1.0 or bISO-1.0 at byte 0",
            Format::Tmd => "Binary TrueMap Data File at byte 0",
            // The image decoders judge their own files (and name the problem better).
            Format::Image | Format::Plu | Format::Obj => return None,
        })
    }

    /// The format an extension names (case-insensitive), if any.
    pub fn of_extension(name: &str) -> Option<Format> {
        let lower = name.to_ascii_lowercase();
        let ext = lower.rsplit_once('.').map(|(_, e)| e)?;
        Some(match ext {
            "x3p" => Format::X3p,
            "sur" => Format::Sur,
            "plu" | "apx" => Format::Plu,
            "opd" => Format::Opd,
            "dat" => Format::MetroPro,
            "al3d" => Format::Al3d,
            "sdf" => Format::Sdf,
            "tmd" => Format::Tmd,
            "png" | "tif" | "tiff" => Format::Image,
            "obj" => Format::Obj,
            _ => return None,
        })
    }

    /// The format a file's first bytes show, among those with a magic.
    pub fn of_content(b: &[u8]) -> Option<Format> {
        Some(if b.starts_with(b"PK\x03\x04") {
            Format::X3p
        } else if b.starts_with(sur::MAGIC) {
            Format::Sur
        } else if b.get(2..2 + opd::MAGIC.len()) == Some(opd::MAGIC) {
            Format::Opd
        } else if metropro::MAGICS.iter().any(|m| b.starts_with(m)) {
            Format::MetroPro
        } else if b.starts_with(al3d::MAGIC) {
            Format::Al3d
        } else if sdf::MAGICS.iter().any(|m| b.starts_with(m)) {
            Format::Sdf
        } else if b.starts_with(tmd::MAGIC) {
            Format::Tmd
        } else if b.starts_with(b"\x89PNG") || b.starts_with(b"II*\0") || b.starts_with(b"MM\0*") {
            Format::Image
        } else {
            return None;
        })
    }
}

/// The refusal of a file that no reader recognises (no magic, no extension of a format, and
/// not OBJ text): every format read, named.
pub fn unrecognised(name: &str) -> Error {
    let names: Vec<&str> = Format::ALL.iter().map(|f| f.name()).collect();
    Error::new(
        name,
        format!(
            "no reader recognises this file; facetvis reads {} (by the extension .obj, or text that parses as OBJ)",
            names.join(", ")
        ),
    )
}

/// The format of file `name` with these bytes: the content's where it has a magic, else the
/// extension's, else OBJ (text); refused where extension and content disagree.
pub fn detect(name: &str, bytes: &[u8]) -> Result<Format> {
    let ext = Format::of_extension(name);
    match (ext, Format::of_content(bytes)) {
        (Some(e), Some(c)) if e != c => Err(Error::new(
            name,
            format!(
                "the extension says {}, but the content is a {} file",
                e.name(),
                c.name()
            ),
        )),
        (_, Some(c)) => Ok(c),
        (Some(e), None) => match e.magic() {
            Some(m) => Err(Error::new(
                name,
                format!(
                    "the extension says {}, but the content does not start with its magic ({m})",
                    e.name()
                ),
            )),
            None => Ok(e),
        },
        (None, None) => Ok(Format::Obj),
    }
}
