//! A scan with one axis stretched, for the stretched-scan tests and bench: the X3P archive
//! copied entry by entry, its main.xml's `CX` or `CY` increment multiplied by `k`. (The point
//! data and its checksum are untouched.)

use std::io::{Read, Write};
use std::path::{Path, PathBuf};

/// `scan` with the `axis` ("CX" or "CY") increment multiplied by `k`, written into `dir`.
pub fn stretched(scan: &Path, dir: &Path, axis: &str, k: f64) -> PathBuf {
    let mut zin = zip::ZipArchive::new(std::fs::File::open(scan).unwrap()).unwrap();
    let out = dir.join(format!("stretched-{axis}{k}.x3p"));
    let mut zout = zip::ZipWriter::new(std::fs::File::create(&out).unwrap());
    for i in 0..zin.len() {
        let mut e = zin.by_index(i).unwrap();
        let name = e.name().unwrap().to_string();
        let mut data = vec![];
        e.read_to_end(&mut data).unwrap();
        if name.ends_with("main.xml") {
            let xml = String::from_utf8(data).unwrap();
            let at = xml.find(&format!("<{axis}>")).unwrap();
            let a = at + xml[at..].find("<Increment>").unwrap() + "<Increment>".len();
            let b = a + xml[a..].find("</Increment>").unwrap();
            let inc: f64 = xml[a..b].trim().parse().unwrap();
            data = format!("{}{:e}{}", &xml[..a], inc * k, &xml[b..]).into_bytes();
        }
        let opts = zip::write::SimpleFileOptions::default();
        if name.ends_with('/') {
            zout.add_directory(name, opts).unwrap();
        } else {
            zout.start_file(name, opts).unwrap();
            zout.write_all(&data).unwrap();
        }
    }
    zout.finish().unwrap();
    out
}
