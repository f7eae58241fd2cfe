//! What a scan file says about itself (format, instrument, date, operator, objective, offsets,
//! checksum, mask), carried by a height grid for `info`, the provenance records and `export`;
//! filled by the readers (X3P and the instruments' own formats).

use serde::Serialize;

/// What a scan file says about itself, reported by `info` and kept by `export`.
#[derive(Debug, Clone, PartialEq, Default, Serialize)]
pub struct ScanInfo {
    /// The file's format, e.g. `X3P`, `Digital Surf SUR`.
    pub format: String,
    /// X3P: the archive entry of `main.xml` (empty for other formats).
    pub main_xml: String,
    /// How the file stores the heights: X3P's CZ type (D, F, L or I); for other formats the
    /// stored number type, e.g. `i32`, `f32`.
    pub data_type: String,
    /// The axes' offsets (x, y, z) in metres: reported, not applied.
    pub offset: [f64; 3],
    pub date: Option<String>,
    /// Who measured (X3P's Creator, an operator field).
    pub creator: Option<String>,
    /// Manufacturer, model and version or serial number, as given.
    pub instrument: Option<String>,
    /// The probing system: X3P's ProbingSystem, an objective.
    pub probing_system: Option<String>,
    pub comment: Option<String>,
    /// Whether the point data's checksum was checked: "verified", "absent", "skipped", or
    /// "none in the format".
    pub checksum: String,
    /// An annotation mask, reported and otherwise ignored.
    pub mask: Option<MaskInfo>,
    /// What the file holds besides what was read (more objects or layers), one warning each.
    pub notes: Vec<String>,
}

impl ScanInfo {
    /// The description of a scan in `format` whose files carry no checksum (every format but
    /// X3P), its heights stored as `data_type`; the reader fills in the rest.
    pub fn of(format: &str, data_type: &str) -> Self {
        ScanInfo {
            format: format.into(),
            data_type: data_type.into(),
            checksum: "none in the format".into(),
            ..Default::default()
        }
    }
}

/// A `Mask` record: its background colour, annotations, and the mask image in the archive.
#[derive(Debug, Clone, PartialEq, Default, Serialize)]
pub struct MaskInfo {
    pub background: Option<String>,
    pub annotations: Vec<String>,
    pub image: Option<String>,
}

/// A date and time as ISO 8601 (what X3P's `Date` holds), from its fields.
pub fn iso_date([y, mo, d, h, mi, s]: [u32; 6]) -> String {
    format!("{y:04}-{mo:02}-{d:02}T{h:02}:{mi:02}:{s:02}")
}

/// A Unix time stamp (seconds) as a UTC date in ISO 8601; `None` for 0 or less (no date) and
/// for stamps past the calendar.
pub fn iso_from_unix(stamp: i64) -> Option<String> {
    let t = time::OffsetDateTime::from_unix_timestamp(stamp).ok()?;
    let fields = [
        t.year() as u32,
        u8::from(t.month()) as u32,
        t.day() as u32,
        t.hour() as u32,
        t.minute() as u32,
        t.second() as u32,
    ];
    (stamp > 0).then(|| iso_date(fields) + "Z")
}

/// A C `ctime` date (`Fri Mar 10 16:35:59 2023`) as ISO 8601; `None` where it is not one.
pub fn iso_from_ctime(text: &str) -> Option<String> {
    const MONTHS: [&str; 12] = [
        "Jan", "Feb", "Mar", "Apr", "May", "Jun", "Jul", "Aug", "Sep", "Oct", "Nov", "Dec",
    ];
    let w: Vec<&str> = text.split_whitespace().collect();
    let [_, mon, day, hms, year] = w[..] else {
        return None;
    };
    let mo = MONTHS.iter().position(|m| *m == mon)? as u32 + 1;
    let t: Vec<u32> = hms
        .split(':')
        .map(|v| v.parse().ok())
        .collect::<Option<_>>()?;
    let [h, mi, s] = t[..] else {
        return None;
    };
    Some(iso_date([
        year.parse().ok()?,
        mo,
        day.parse().ok()?,
        h,
        mi,
        s,
    ]))
}
