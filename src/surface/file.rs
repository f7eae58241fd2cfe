//! Reading a surface file: the one place that touches the file system for input, with messages
//! that say what is wrong with the path. Readers parse the bytes it returns.

use std::path::Path;

use crate::error::{Error, Result};

/// Reads a whole file, with messages that say what is wrong with the path.
pub fn read(path: &Path) -> Result<Vec<u8>> {
    let name = path.display().to_string();
    match std::fs::metadata(path) {
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            return Err(Error::missing(name));
        }
        Err(e) => return Err(Error::file(name, format!("cannot access ({e})"))),
        Ok(m) if m.is_dir() => return Err(Error::file(name, "is a directory, not a surface file")),
        Ok(m) if m.len() == 0 => return Err(Error::new(name, "the file is empty")),
        Ok(_) => {}
    }
    std::fs::read(path).map_err(|e| Error::file(name, format!("cannot read ({e})")))
}
