//! ISO 25178-72 X3P surface files (the XML/binary container of ISO 5436-2): a zip archive with
//! `main.xml` (at the root or in one folder) and the point data it links to.
//!
//! The container is `zip`'s, the XML `roxmltree`'s and the checksum `md-5`'s; what is written
//! by hand here is only the X3P semantics:
//! - the root element is `ISO5436_2` in its namespace, or a bare `ISO5436`; `__MACOSX/` and
//!   `.DS_Store` entries are ignored, and `PointDataLink` is relative to `main.xml`'s folder;
//! - only areal surfaces (`FeatureType` SUR) on incremental x and y axes (`AxisType` I, each
//!   with its own `Increment`, so dx ≠ dy is normal) with `SizeZ` 1 are read;
//! - CZ data types `D` (f64), `F` (f32), `L` (i32), `I` (i16), little-endian, x varying
//!   fastest; integer types are scaled by CZ's `Increment` and shifted by its `Offset` (an
//!   empty or absent element means 1 and 0); NaN or ±inf float values are missing points;
//! - the axes' `Offset`s would shift the surface; they are reported, not applied (G1 does not
//!   depend on a translation, and applying them would cost precision);
//! - `MD5ChecksumPointData` is verified when present (hex, either case).
//!
//! [`write_x3p`] writes a height grid back (CZ type D, MD5 sums of the data and of
//! `main.xml`), so that reading, exporting and reading again gives the same mesh bit for bit.

use std::io::{Cursor, Read, Write};

use md5::{Digest, Md5};

use crate::error::{Error, Result};
use crate::surface::height_grid::HeightGrid;
pub use crate::surface::scan::Scan;
pub use crate::surface::scan_info::{MaskInfo, ScanInfo};

/// Reads an X3P archive's bytes; `name` names the file in errors. `verify` checks the point
/// data's MD5 sum when the file gives one.
pub fn read_x3p_bytes(name: &str, bytes: &[u8], verify: bool) -> Result<Scan> {
    let err = |p: String| Error::new(name, p);
    let mut zip = zip::ZipArchive::new(Cursor::new(bytes))
        .map_err(|e| err(format!("not a readable X3P (zip) archive ({e})")))?;
    let names: Vec<String> = zip
        .file_names()
        .filter_map(|n| n.ok())
        .filter(|n| !ignored(n))
        .map(|n| n.to_string())
        .collect();
    let main = names
        .iter()
        .filter(|n| n.rsplit('/').next() == Some("main.xml"))
        .min_by_key(|n| n.len())
        .ok_or_else(|| err("no main.xml in the archive: not an X3P file".into()))?
        .clone();
    let folder = &main[..main.len() - "main.xml".len()];
    let xml_bytes = entry(&mut zip, &main, 64 << 20).map_err(|e| err(format!("{main}: {e}")))?;
    let xml =
        std::str::from_utf8(&xml_bytes).map_err(|_| err(format!("{main} is not UTF-8 text")))?;
    let doc = roxmltree::Document::parse(xml)
        .map_err(|e| err(format!("{main} is not well-formed XML ({e})")))?;
    let root = doc.root_element();
    if !matches!(root.tag_name().name(), "ISO5436_2" | "ISO5436") {
        return Err(err(format!(
            "{main}: root element <{}> is not ISO5436_2",
            root.tag_name().name()
        )));
    }
    let x = Xml { main: &main, name };
    let r1 = x.child(root, "Record1")?;
    let feature = x.text(x.child(r1, "FeatureType")?);
    if feature != "SUR" {
        return Err(err(format!(
            "feature type {feature}: only areal surfaces (SUR) are read, not profiles (PRF) or point clouds (PCL)"
        )));
    }
    let axes = x.child(r1, "Axes")?;
    let (dx, ox) = x.incremental_axis(x.child(axes, "CX")?, "x")?;
    let (dy, oy) = x.incremental_axis(x.child(axes, "CY")?, "y")?;
    let cz = x.child(axes, "CZ")?;
    let ty = x.text(x.child(cz, "DataType")?).to_string();
    let width = match ty.as_str() {
        "D" => 8,
        "F" | "L" => 4,
        "I" => 2,
        other => return Err(err(format!("CZ data type '{other}' is not D, F, L or I"))),
    };
    let z_inc = x.number_or(cz, "Increment", 1.0)?;
    let z_off = x.number_or(cz, "Offset", 0.0)?;

    let r3 = x.child(root, "Record3")?;
    let dim = x.child(r3, "MatrixDimension")?;
    let size = |tag: &str| -> Result<usize> {
        let t = x.text(x.child(dim, tag)?);
        t.parse::<usize>()
            .map_err(|_| err(format!("{tag} '{t}' is not a whole number")))
    };
    let (nx, ny, nz) = (size("SizeX")?, size("SizeY")?, size("SizeZ")?);
    if nz != 1 {
        return Err(err(format!(
            "SizeZ is {nz}: only single-layer grids (SizeZ 1) are surfaces"
        )));
    }
    let link = x.child(r3, "DataLink").map_err(|_| {
        err("Record3 has no DataLink (inline DataList point data is not supported)".into())
    })?;
    let data_name = format!("{folder}{}", x.text(x.child(link, "PointDataLink")?));
    let points = nx
        .checked_mul(ny)
        .filter(|p| p.checked_mul(width).is_some())
        .ok_or_else(|| err(format!("{nx} × {ny} points is too many")))?;
    // Refuse what cannot fit before reading: the data, the grid and the mesh (about 80 bytes a
    // point for two triangles a point, vertices and the scratch of meshing).
    crate::memory::ensure_fits(name, points as u64 * (width as u64 + 80))?;
    let data = point_data(&mut zip, name, &data_name, (nx, ny, &ty), points * width)?;
    let checksum = checked(&x, link, &data, &data_name, verify)?;
    let z = decode(&data, &ty, z_inc, z_off);
    let grid = HeightGrid::new(name, nx, ny, dx, dy, z)?;

    let info = ScanInfo {
        main_xml: main.clone(),
        data_type: ty,
        format: "X3P".into(),
        offset: [ox, oy, z_off],
        checksum: checksum.to_string(),
        ..described(&x, root, &names, folder)
    };
    Ok(Scan { grid, info })
}

/// What Record2 and the archive say of the scan: date, creator, instrument, probing system,
/// comment, and a `Mask` record with its image (the run's own fields are filled by the caller).
fn described<'d>(
    x: &Xml,
    root: roxmltree::Node<'d, 'd>,
    names: &[String],
    folder: &str,
) -> ScanInfo {
    let r2 = x.child(root, "Record2").ok();
    let get = |path: &[&str]| -> Option<String> {
        let mut n = r2?;
        for p in path {
            n = n.children().find(|c| c.tag_name().name() == *p)?;
        }
        let t = x.text(n);
        (!t.is_empty()).then(|| t.to_string())
    };
    let instrument = ["Manufacturer", "Model", "Version"]
        .iter()
        .filter_map(|p| get(&["Instrument", p]))
        .filter(|t| t != "not available")
        .collect::<Vec<_>>()
        .join(" ");
    let mask = root
        .descendants()
        .find(|n| n.tag_name().name() == "Mask")
        .map(|m| MaskInfo {
            background: m
                .children()
                .find(|c| c.tag_name().name() == "Background")
                .map(|c| x.text(c).to_string()),
            annotations: m
                .descendants()
                .filter(|c| c.tag_name().name() == "Annotation")
                .map(|c| x.text(c).to_string())
                .filter(|t| !t.is_empty())
                .collect(),
            image: names
                .iter()
                .find(|n| n.starts_with(folder) && n.to_ascii_lowercase().ends_with("mask.png"))
                .cloned(),
        });
    ScanInfo {
        date: get(&["Date"]),
        creator: get(&["Creator"]),
        instrument: (!instrument.is_empty()).then_some(instrument),
        probing_system: get(&["ProbingSystem", "Identification"]).filter(|t| t != "not available"),
        comment: get(&["Comment"]),
        mask,
        ..ScanInfo::default()
    }
}

/// The point data `data_name` of `bytes` bytes (`nx × ny` points of type `ty`), its size
/// checked against main.xml before and after reading.
fn point_data(
    zip: &mut zip::ZipArchive<Cursor<&[u8]>>,
    name: &str,
    data_name: &str,
    (nx, ny, ty): (usize, usize, &str),
    bytes: usize,
) -> Result<Vec<u8>> {
    let err = |p: String| Error::new(name, p);
    let size = zip.by_name(data_name).map(|f| f.size()).map_err(|e| {
        err(format!(
            "the point data {data_name} that main.xml links to is missing ({e})"
        ))
    })?;
    if size != bytes as u64 {
        return Err(err(format!(
            "{data_name} holds {size} bytes, but {nx} × {ny} points of type {ty} need {}",
            bytes
        )));
    }
    let data = entry(zip, data_name, bytes as u64).map_err(|e| err(format!("{data_name}: {e}")))?;
    if data.len() != bytes {
        return Err(err(format!(
            "{data_name} holds {} bytes, but {nx} × {ny} points of type {ty} need {}",
            data.len(),
            bytes
        )));
    }
    Ok(data)
}

/// The point data's MD5 check: "verified", "skipped" (`verify` false) or "absent" (main.xml
/// gives no sum); a mismatch is an error.
fn checked(
    x: &Xml,
    link: roxmltree::Node,
    data: &[u8],
    data_name: &str,
    verify: bool,
) -> Result<&'static str> {
    Ok(match x.child(link, "MD5ChecksumPointData") {
        Ok(n) if !x.text(n).is_empty() => {
            let want = x.text(n).to_ascii_lowercase();
            if verify {
                let got = hex(&Md5::digest(data));
                if got != want {
                    return Err(Error::Checksum {
                        input: x.name.to_string(),
                        entry: data_name.to_string(),
                        got,
                        want,
                    });
                }
                "verified"
            } else {
                "skipped"
            }
        }
        _ => "absent",
    })
}

/// Archive entries that are not part of the file: macOS resource forks and Finder files.
fn ignored(n: &str) -> bool {
    n.starts_with("__MACOSX/")
        || n.ends_with('/')
        || n.rsplit('/')
            .next()
            .is_some_and(|b| b == ".DS_Store" || b.starts_with("._"))
}

/// An entry's bytes, at most `limit` of them (one more shows that the entry is longer).
fn entry(
    zip: &mut zip::ZipArchive<Cursor<&[u8]>>,
    n: &str,
    limit: u64,
) -> std::result::Result<Vec<u8>, String> {
    let f = zip.by_name(n).map_err(|e| e.to_string())?;
    // The declared size is only a hint (a damaged archive may lie): cap the reservation.
    let mut out = Vec::with_capacity(f.size().min(limit).min(1 << 28) as usize);
    f.take(limit + 1)
        .read_to_end(&mut out)
        .map_err(|e| e.to_string())?;
    if out.len() as u64 > limit {
        return Err(format!("longer than the {limit} bytes expected"));
    }
    Ok(out)
}

fn hex(d: &[u8]) -> String {
    d.iter().map(|b| format!("{b:02x}")).collect()
}

/// Little-endian point data, x fastest; integer types scaled and shifted.
fn decode(data: &[u8], ty: &str, inc: f64, off: f64) -> Vec<f64> {
    match ty {
        "D" => data
            .chunks_exact(8)
            .map(|c| f64::from_le_bytes(c.try_into().expect("8 bytes")))
            .collect(),
        "F" => data
            .chunks_exact(4)
            .map(|c| f32::from_le_bytes(c.try_into().expect("4 bytes")) as f64)
            .collect(),
        "L" => data
            .chunks_exact(4)
            .map(|c| off + inc * i32::from_le_bytes(c.try_into().expect("4 bytes")) as f64)
            .collect(),
        _ => data
            .chunks_exact(2)
            .map(|c| off + inc * i16::from_le_bytes(c.try_into().expect("2 bytes")) as f64)
            .collect(),
    }
}

/// Element look-ups by local name (namespaces are ignored: the records are unqualified in
/// namespaced files and bare in old ones), with errors naming the file and the element.
struct Xml<'a> {
    main: &'a str,
    name: &'a str,
}

impl Xml<'_> {
    fn child<'d>(&self, n: roxmltree::Node<'d, 'd>, tag: &str) -> Result<roxmltree::Node<'d, 'd>> {
        n.children()
            .find(|c| c.tag_name().name() == tag)
            .ok_or_else(|| {
                Error::new(
                    self.name,
                    format!(
                        "{}: <{}> has no <{tag}> element",
                        self.main,
                        n.tag_name().name()
                    ),
                )
            })
    }

    fn text<'d>(&self, n: roxmltree::Node<'d, 'd>) -> &'d str {
        n.text().unwrap_or("").trim()
    }

    /// A number child, `default` when it is absent or empty.
    fn number_or(&self, n: roxmltree::Node, tag: &str, default: f64) -> Result<f64> {
        let Ok(c) = self.child(n, tag) else {
            return Ok(default);
        };
        let t = self.text(c);
        if t.is_empty() {
            return Ok(default);
        }
        match t.parse::<f64>() {
            Ok(v) if v.is_finite() => Ok(v),
            _ => Err(Error::new(
                self.name,
                format!(
                    "{}: <{}> {tag} '{t}' is not a finite number",
                    self.main,
                    n.tag_name().name()
                ),
            )),
        }
    }

    /// An incremental axis: (increment, offset).
    fn incremental_axis(&self, ax: roxmltree::Node, axis: &str) -> Result<(f64, f64)> {
        let ty = self.text(self.child(ax, "AxisType")?);
        if ty != "I" {
            return Err(Error::new(
                self.name,
                format!(
                    "the {axis} axis is of type '{ty}': only incremental (I) x and y axes, a regular grid, are read"
                ),
            ));
        }
        let inc = self.number_or(ax, "Increment", f64::NAN)?;
        if !(inc > 0.0 && inc.is_finite()) {
            return Err(Error::new(
                self.name,
                format!("the {axis} axis has no positive Increment (the grid spacing)"),
            ));
        }
        Ok((inc, self.number_or(ax, "Offset", 0.0)?))
    }
}

/// Writes a height grid as an X3P archive (root `p:ISO5436_2`, CZ type D in metres or the
/// grid's unit, missing points as NaN, MD5 sums of the point data and of `main.xml`).
/// `offset` are the axes' offsets to record.
pub fn write_x3p(grid: &HeightGrid, offset: [f64; 3], comment: &str) -> Result<Vec<u8>> {
    let info = ScanInfo {
        offset,
        instrument: Some("facetvis export".into()),
        ..Default::default()
    };
    write_x3p_of(grid, &info, comment)
}

/// As [`write_x3p`], with Record2 saying what `info` says of the scan (date, creator,
/// instrument, probing system), its offsets, and `comment` after the scan's own comment: what
/// `export` keeps of a file in another format. Read back, each field is the same text.
pub fn write_x3p_of(grid: &HeightGrid, info: &ScanInfo, comment: &str) -> Result<Vec<u8>> {
    let offset = info.offset;
    let mut data = Vec::with_capacity(grid.z.len() * 8);
    for v in &grid.z {
        data.extend_from_slice(&v.to_le_bytes());
    }
    let md5 = hex(&Md5::digest(&data));
    // `{:e}` writes the shortest decimal that reads back as the same f64.
    let xml = format!(
        r#"<?xml version="1.0" encoding="UTF-8" standalone="no" ?>
<p:ISO5436_2 xmlns:p="http://www.opengps.eu/2008/ISO5436_2">
  <Record1>
    <Revision>ISO5436 - 2000</Revision>
    <FeatureType>SUR</FeatureType>
    <Axes>
      <CX><AxisType>I</AxisType><DataType>D</DataType><Increment>{:e}</Increment><Offset>{:e}</Offset></CX>
      <CY><AxisType>I</AxisType><DataType>D</DataType><Increment>{:e}</Increment><Offset>{:e}</Offset></CY>
      <CZ><AxisType>A</AxisType><DataType>D</DataType><Increment>1</Increment><Offset>{:e}</Offset></CZ>
    </Axes>
  </Record1>
  <Record2>{}
    <Instrument><Manufacturer>{}</Manufacturer><Model>not available</Model><Version>not available</Version></Instrument>
    <ProbingSystem><Type>NonContacting</Type><Identification>{}</Identification></ProbingSystem>
    <Comment>{}</Comment>
  </Record2>
  <Record3>
    <MatrixDimension><SizeX>{}</SizeX><SizeY>{}</SizeY><SizeZ>1</SizeZ></MatrixDimension>
    <DataLink><PointDataLink>bindata/data.bin</PointDataLink><MD5ChecksumPointData>{md5}</MD5ChecksumPointData></DataLink>
  </Record3>
  <Record4><ChecksumFile>md5checksum.hex</ChecksumFile></Record4>
</p:ISO5436_2>
"#,
        grid.dx,
        offset[0],
        grid.dy,
        offset[1],
        offset[2],
        record2_head(info),
        escape(info.instrument.as_deref().unwrap_or("not available")),
        escape(info.probing_system.as_deref().unwrap_or("not available")),
        escape(&match &info.comment {
            Some(c) => format!("{c}; {comment}"),
            None => comment.to_string(),
        }),
        grid.nx,
        grid.ny,
    );
    let sum = format!("{} *main.xml\n", hex(&Md5::digest(xml.as_bytes())));
    let mut out = Cursor::new(Vec::new());
    let mut zip = zip::ZipWriter::new(&mut out);
    let opts = zip::write::SimpleFileOptions::default()
        .compression_method(zip::CompressionMethod::Deflated);
    let bad = |e: String| Error::new("X3P export", e);
    for (n, b) in [
        ("main.xml", xml.as_bytes()),
        ("bindata/data.bin", &data[..]),
        ("md5checksum.hex", sum.as_bytes()),
    ] {
        zip.start_file(n, opts).map_err(|e| bad(e.to_string()))?;
        zip.write_all(b).map_err(|e| bad(e.to_string()))?;
    }
    zip.finish().map_err(|e| bad(e.to_string()))?;
    Ok(out.into_inner())
}

/// Record2's date and creator elements, where `info` gives them.
fn record2_head(info: &ScanInfo) -> String {
    let mut s = String::new();
    if let Some(d) = &info.date {
        s += &format!("\n    <Date>{}</Date>", escape(d));
    }
    if let Some(c) = &info.creator {
        s += &format!("\n    <Creator>{}</Creator>", escape(c));
    }
    s
}

fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}
