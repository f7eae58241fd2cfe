//! What a scan file says about itself (instrument, date, offsets, checksum, mask), carried by
//! a height grid for `info` and the provenance records; filled by the readers.

use serde::Serialize;

/// What an X3P file says about itself, reported by `info`.
#[derive(Debug, Clone, PartialEq, Default, Serialize)]
pub struct ScanInfo {
    /// The archive entry of `main.xml`.
    pub main_xml: String,
    /// CZ's data type: D, F, L or I.
    pub data_type: String,
    /// The axes' offsets (x, y, z), in the file's unit (metres): reported, not applied.
    pub offset: [f64; 3],
    pub date: Option<String>,
    pub creator: Option<String>,
    /// Manufacturer, model and version, as given.
    pub instrument: Option<String>,
    pub probing_system: Option<String>,
    pub comment: Option<String>,
    /// Whether the point data's MD5 sum was checked: "verified", "absent" or "skipped".
    pub checksum: String,
    /// An annotation mask, reported and otherwise ignored.
    pub mask: Option<MaskInfo>,
}

/// A `Mask` record: its background colour, annotations, and the mask image in the archive.
#[derive(Debug, Clone, PartialEq, Default, Serialize)]
pub struct MaskInfo {
    pub background: Option<String>,
    pub annotations: Vec<String>,
    pub image: Option<String>,
}
