//! Mountains documents rebuilt: the real file's streams copied into a new compound document
//! (written with `cfb`), with its `ScopedContents` replaced, so that tests can change what the
//! reader parses inside an intact container.

use std::io::{Cursor, Read, Write};

/// The streams of compound document `real`, by name.
fn streams(real: &[u8]) -> Vec<(String, Vec<u8>)> {
    let mut doc = cfb::CompoundFile::open(Cursor::new(real)).unwrap();
    let names: Vec<String> = doc
        .walk()
        .filter(|e| e.is_stream())
        .map(|e| e.path().to_string_lossy().into_owned())
        .collect();
    names
        .into_iter()
        .map(|n| {
            let mut b = vec![];
            doc.open_stream(&n).unwrap().read_to_end(&mut b).unwrap();
            (n, b)
        })
        .collect()
}

/// The real document's `ScopedContents` stream.
pub fn contents(real: &[u8]) -> Vec<u8> {
    streams(real)
        .into_iter()
        .find(|(n, _)| n.ends_with("ScopedContents"))
        .unwrap()
        .1
}

/// The real document with `ScopedContents` replaced by `contents` (the other streams kept).
pub fn with_contents(real: &[u8], contents: &[u8]) -> Vec<u8> {
    let mut doc = cfb::CompoundFile::create(Cursor::new(Vec::new())).unwrap();
    for (name, b) in streams(real) {
        let b = if name.ends_with("ScopedContents") {
            contents
        } else {
            &b
        };
        doc.create_stream(&name).unwrap().write_all(b).unwrap();
    }
    doc.flush().unwrap();
    doc.into_inner().into_inner()
}
