//! Atomic output: write to a temporary file in the destination folder, then rename, so that an
//! interruption never leaves a half-written file behind.

use std::io::Write;
use std::path::Path;

use crate::error::{Error, Result};

/// Creates the folder (and parents) or says why it cannot.
pub fn ensure_dir(dir: &Path) -> Result<()> {
    std::fs::create_dir_all(dir).map_err(|e| {
        Error::file(
            dir.display().to_string(),
            format!("cannot create the output folder ({e})"),
        )
    })?;
    let probe = tempfile::NamedTempFile::new_in(dir);
    probe.map(|_| ()).map_err(|e| {
        Error::file(
            dir.display().to_string(),
            format!("the output folder is not writable ({e})"),
        )
    })
}

/// Writes `bytes` to `path` atomically.
pub fn write(path: &Path, bytes: &[u8]) -> Result<()> {
    let name = path.display().to_string();
    let dir = path
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    let mut tmp = tempfile::NamedTempFile::new_in(dir)
        .map_err(|e| Error::file(&name, format!("cannot write ({e})")))?;
    tmp.write_all(bytes)
        .and_then(|_| tmp.as_file().sync_all())
        .map_err(|e| Error::file(&name, format!("cannot write ({e})")))?;
    // Temporary files are private (0600); outputs get the usual 0644.
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        let _ = tmp
            .as_file()
            .set_permissions(std::fs::Permissions::from_mode(0o644));
    }
    tmp.persist(path)
        .map_err(|e| Error::file(&name, format!("cannot write ({})", e.error)))?;
    Ok(())
}
