//! Exact G1 by tiles with halos: a finite surface measured in K × L parts whose visible and
//! projected areas, and certified bounds, are summed, so that no part holds the whole mesh.
//!
//! *Why the sum is the whole's.* The tiles are the rectangles of a partition
//! ([`crate::boundary::partition`]): each counted facet (by its xy centroid, inside the
//! boundary's window where there is one) lies in exactly one tile, so each is counted once.
//! A facet F can be hidden only by a facet G that meets the ray from a point p of F toward the
//! viewer, p + t·ω with t > 0, inside the surface's height range: t·ω_z ≤ z_max − z_min, so the
//! ray's horizontal reach is at most R = (z_max − z_min)·tan θ along the view azimuth. A tile's
//! *halo* is every facet whose xy bounding box meets the box of the tile's counted facets
//! swept by R toward the viewer; it holds every G that can hide any of them, so each counted
//! facet's visible region is the same as in the whole run (with holes, a missing facet is
//! missing in both; a window only changes which facets count, not which occlude). The oracle
//! measures each tile on its facets and halo with the tile's rectangle as the counting window.
//! Its bound holds for each tile's input; the sum of the tiles' bounds bounds the sum.
//!
//! Periodic surfaces keep their own route: their occluders wrap, and a halo across the period
//! is the whole surface again.

use crate::boundary::partition::{Layout, Patches};
use crate::boundary::{BoundaryMode, Resolved};
use crate::direction::Direction;
use crate::error::{Error, Param, Result};
use crate::measurement::Measurement;
use crate::surface::Surface;
use facetvis_oracle::Boundary;

/// A tiled exact measurement and the size of its largest part.
#[derive(Debug, Clone, PartialEq)]
pub struct Tiled {
    pub measurement: Measurement,
    pub tiles: Patches,
    /// The facets of the largest tile with its halo: what one part holds at once.
    pub largest_part: usize,
}

/// Measures G1 exactly toward `dir`, tile by tile (see the module docs).
pub fn measure_tiled(
    s: &Surface,
    name: &str,
    dir: Direction,
    b: &Resolved,
    tiles: Patches,
) -> Result<Tiled> {
    if matches!(b.mode, BoundaryMode::Periodic) {
        return Err(Error::param(
            Param::Tiles,
            tiles,
            "a periodic surface is measured whole: its occluders wrap around the period",
        ));
    }
    let t0 = std::time::Instant::now();
    let layout = Layout::with(s, name, &b.boundary, tiles, Param::Tiles, true)?;
    let omega = dir.omega();
    let (zlo, zhi) = s
        .positions
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), p| {
            (l.min(p[2]), h.max(p[2]))
        });
    // The horizontal reach of a ray within the height range, along the view azimuth.
    let horizontal = (omega[0] * omega[0] + omega[1] * omega[1]).sqrt();
    let reach = if horizontal > 0.0 {
        (zhi - zlo) * horizontal / omega[2]
    } else {
        0.0
    };
    let toward = if horizontal > 0.0 {
        [omega[0] / horizontal, omega[1] / horizontal]
    } else {
        [0.0, 0.0]
    };
    let boxes: Vec<[f64; 4]> = s
        .triangles
        .iter()
        .map(|t| {
            let p = t.map(|k| s.positions[k as usize]);
            [
                p[0][0].min(p[1][0]).min(p[2][0]),
                p[0][1].min(p[1][1]).min(p[2][1]),
                p[0][0].max(p[1][0]).max(p[2][0]),
                p[0][1].max(p[1][1]).max(p[2][1]),
            ]
        })
        .collect();
    let (mut visible, mut projected, mut ev, mut ea) = (0.0, 0.0, 0.0, 0.0);
    let (mut counted, mut largest) = (0usize, 0usize);
    for k in 0..tiles.count() {
        if layout.facets[k] == 0 {
            continue;
        }
        let mine = |f: usize| layout.of_facet[f] == Some(k as u32);
        let own = (0..boxes.len()).filter(|&f| mine(f)).fold(
            [
                f64::INFINITY,
                f64::INFINITY,
                f64::NEG_INFINITY,
                f64::NEG_INFINITY,
            ],
            |a, f| {
                let b = boxes[f];
                [
                    a[0].min(b[0]),
                    a[1].min(b[1]),
                    a[2].max(b[2]),
                    a[3].max(b[3]),
                ]
            },
        );
        let (dx, dy) = (reach * toward[0], reach * toward[1]);
        let swept = [
            own[0] + dx.min(0.0),
            own[1] + dy.min(0.0),
            own[2] + dx.max(0.0),
            own[3] + dy.max(0.0),
        ];
        let part: Vec<usize> = (0..boxes.len())
            .filter(|&f| {
                let b = boxes[f];
                b[0] <= swept[2] && b[2] >= swept[0] && b[1] <= swept[3] && b[3] >= swept[1]
            })
            .collect();
        largest = largest.max(part.len());
        let (positions, triangles) = submesh(s, &part);
        crate::memory::ensure_fits(
            &format!("a tile of the exact method on {name}"),
            facetvis_oracle::estimated_bytes(positions.len(), triangles.len(), 1),
        )?;
        let (_, x, y) = layout.rect(k);
        let window = Boundary::Window { x, y };
        let v = facetvis_oracle::visible_areas(&positions, &triangles, omega, &window)
            .map_err(|e| Error::new(name, e.to_string()))?;
        visible += v.visible_area;
        projected += v.projected_area;
        ev += v.error_bound;
        ea += v.projected_error_bound;
        counted += v.counted.iter().filter(|&&c| c).count();
    }
    let g1 = (projected > 0.0).then(|| visible / projected);
    let g1_bound = (projected > ea).then(|| {
        let g = visible / projected;
        ((ev + g * ea) / (projected - ea)) * (1.0 + 4.0 * f64::EPSILON)
    });
    Ok(Tiled {
        measurement: Measurement {
            method: crate::method::Method::Exact,
            theta_deg: dir.theta_deg,
            phi_deg: dir.phi_deg,
            g1,
            visible_area: visible,
            projected_area: projected,
            seconds: t0.elapsed().as_secs_f64(),
            error_bound: Some(ev),
            g1_bound,
            resolution: None,
            predicted_error: None,
            estimated_error: None,
            adapter: None,
            checked: None,
            boundary: b.mode.label(),
            counted_facets: counted,
        },
        tiles,
        largest_part: largest,
    })
}

/// The facets `part` of `s` as a mesh of their own: the vertices they use, renumbered.
fn submesh(s: &Surface, part: &[usize]) -> (Vec<[f64; 3]>, Vec<[u32; 3]>) {
    let mut index = std::collections::HashMap::with_capacity(part.len());
    let mut positions = Vec::with_capacity(part.len());
    let triangles = part
        .iter()
        .map(|&f| {
            s.triangles[f].map(|v| {
                *index.entry(v).or_insert_with(|| {
                    positions.push(s.positions[v as usize]);
                    (positions.len() - 1) as u32
                })
            })
        })
        .collect();
    (positions, triangles)
}
