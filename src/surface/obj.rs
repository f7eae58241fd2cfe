//! Wavefront OBJ meshes (via `tobj`): polygons are triangulated, vertices may be unwelded.

use std::io::BufReader;
use std::path::Path;

use crate::error::{Error, Result};
use crate::surface::Surface;

/// Which axis of the file points up (the macro normal). `Y` converts (x, y, z) → (x, −z, y).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize)]
pub enum Up {
    #[default]
    Z,
    Y,
}

pub fn read_obj(path: &Path, up: Up) -> Result<Surface> {
    let name = path.display().to_string();
    let bytes = super::file::read(path)?;
    read_obj_bytes(&name, &bytes, up)
}

/// Parses OBJ bytes; `name` names the input in errors.
pub fn read_obj_bytes(name: &str, bytes: &[u8], up: Up) -> Result<Surface> {
    let opts = tobj::LoadOptions {
        triangulate: true,
        single_index: false,
        ignore_points: true,
        ignore_lines: true,
    };
    let mut reader = BufReader::new(bytes);
    let (models, _materials) =
        tobj::load_obj_buf(&mut reader, &opts, |_| Err(tobj::LoadError::OpenFileFailed))
            .map_err(|e| Error::new(name, format!("not a readable OBJ file ({e})")))?;
    let mut positions = Vec::new();
    let mut triangles = Vec::new();
    for m in &models {
        let base = positions.len() as u64;
        let p = &m.mesh.positions;
        for v in p.chunks_exact(3) {
            positions.push(match up {
                Up::Z => [v[0], v[1], v[2]],
                Up::Y => [v[0], -v[2], v[1]],
            });
        }
        for t in m.mesh.indices.chunks_exact(3) {
            let idx = [t[0], t[1], t[2]].map(|k| base + k as u64);
            let to_u32 =
                |k: u64| u32::try_from(k).map_err(|_| Error::new(name, "more than 2^32 vertices"));
            triangles.push([to_u32(idx[0])?, to_u32(idx[1])?, to_u32(idx[2])?]);
        }
    }
    if triangles.is_empty() {
        return Err(Error::new(
            name,
            "no faces found: not an OBJ mesh, or an empty one",
        ));
    }
    Surface::new(name, positions, triangles, None)
}
