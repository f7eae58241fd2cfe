//! Writing a surface so that other tools can share and render it: X3P for grid surfaces (the
//! height grid the mesh was built from), OBJ for any mesh. Both read back to the same mesh,
//! bit for bit (X3P with the same split; the numbers are written as shortest round-trip
//! decimals).

use std::fmt::Write;

use crate::error::{Error, Result};
use crate::surface::Surface;

/// The surface's height grid as an X3P archive; `name` names the surface in errors.
pub fn to_x3p(name: &str, s: &Surface) -> Result<Vec<u8>> {
    let g = s.grid.as_ref().ok_or_else(|| {
        Error::new(
            name,
            "X3P holds height grids, and this mesh was not built from one: export it as OBJ",
        )
    })?;
    let comment = format!(
        "exported by facetvis {} from {name}; meshed with split '{}'",
        env!("CARGO_PKG_VERSION"),
        g.split.name()
    );
    match &g.scan {
        Some(info) => crate::surface::x3p::write_x3p_of(&g.grid, info, &comment),
        None => crate::surface::x3p::write_x3p(&g.grid, [0.0; 3], &comment),
    }
}

/// The mesh as Wavefront OBJ text (z up, 1-based indices, counter-clockwise faces).
pub fn to_obj(name: &str, s: &Surface) -> Vec<u8> {
    let mut out = String::with_capacity(40 * (s.positions.len() + s.facet_count()));
    let _ = writeln!(
        out,
        "# exported by facetvis from {}",
        name.replace('\n', " ")
    );
    // `{:?}` is the shortest decimal that reads back as the same f64.
    for p in &s.positions {
        let _ = writeln!(out, "v {:?} {:?} {:?}", p[0], p[1], p[2]);
    }
    for t in &s.triangles {
        let _ = writeln!(out, "f {} {} {}", t[0] + 1, t[1] + 1, t[2] + 1);
    }
    out.into_bytes()
}
