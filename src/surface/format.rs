//! Which reader a surface file goes to: by its magic bytes where its format has them, by its
//! extension where it has none (Sensofar PLU, OBJ). Where the two disagree the file is
//! refused with both named, rather than handed to a reader that would decode it wrongly.

use crate::error::{Error, Result};
use crate::surface::{al3d, frt, metropro, mnt, opd, plu, sdf, sur, tmd};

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
    /// FRT MicroProf (versions 1.00, 1.01).
    Frt,
    /// Digital Surf Mountains documents (a compound document).
    Mnt,
    /// A PNG or TIFF heightmap.
    Image,
    Obj,
}

impl Format {
    /// Every format read, in the order messages list them.
    pub const ALL: [Format; 12] = [
        Format::X3p,
        Format::Sur,
        Format::Plu,
        Format::Opd,
        Format::MetroPro,
        Format::Al3d,
        Format::Sdf,
        Format::Tmd,
        Format::Frt,
        Format::Mnt,
        Format::Image,
        Format::Obj,
    ];

    /// The format's name, for messages.
    pub fn name(self) -> &'static str {
        match self {
            Format::X3p => "X3P",
            Format::Sur => sur::NAME,
            Format::Plu => plu::NAME,
            Format::Opd => opd::NAME,
            Format::MetroPro => metropro::NAME,
            Format::Al3d => al3d::NAME,
            Format::Sdf => sdf::NAME,
            Format::Tmd => tmd::NAME,
            Format::Frt => frt::NAME,
            Format::Mnt => mnt::NAME,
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
            Format::Frt => "FRTM_GLIDERV at byte 0",
            Format::Mnt => "a compound document's D0 CF 11 E0 at byte 0",
            // The image decoders judge their own files (and name the problem better).
            Format::Image | Format::Plu | Format::Obj => return None,
        })
    }

    /// The extensions of this format's files, lower case, the usual one first.
    pub fn extensions(self) -> &'static [&'static str] {
        match self {
            Format::X3p => &["x3p"],
            Format::Sur => &["sur"],
            Format::Plu => &["plu", "apx"],
            Format::Opd => &["opd"],
            Format::MetroPro => &["dat"],
            Format::Al3d => &["al3d"],
            Format::Sdf => &["sdf"],
            Format::Tmd => &["tmd"],
            Format::Frt => &["frt"],
            Format::Mnt => &["mnt"],
            Format::Image => &["png", "tif", "tiff"],
            Format::Obj => &["obj"],
        }
    }

    /// The format an extension names (case-insensitive), if any.
    pub fn of_extension(name: &str) -> Option<Format> {
        let lower = name.to_ascii_lowercase();
        let ext = lower.rsplit_once('.').map(|(_, e)| e)?;
        Format::ALL
            .into_iter()
            .find(|f| f.extensions().contains(&ext))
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
        } else if b.starts_with(frt::MAGIC) {
            Format::Frt
        } else if b.starts_with(mnt::MAGIC) {
            Format::Mnt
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
