//! One named test per degenerate contact that meshes are made of. Each checks a hand-computed
//! answer and/or the rational reference.

mod common;

use common::dir;
use common::reference::reference_visible;
use facetvis_oracle::{visible_areas, Boundary, OracleError};

fn check_against_reference(
    pos: &[[f64; 3]],
    tri: &[[u32; 3]],
    omega: [f64; 3],
) -> facetvis_oracle::Visibility {
    let v = visible_areas(pos, tri, omega, &Boundary::None).unwrap();
    let r = reference_visible(pos, tri, omega, &Boundary::None, &[]);
    for (i, (a, b)) in v.visible.iter().zip(&r).enumerate() {
        assert!(
            (a - b).abs() <= v.error_bound + 1e-15,
            "facet {i}: {a} vs reference {b}"
        );
    }
    v
}

/// Two horizontal triangles, `lower` at z = 0 and `upper` at z = 1, seen from straight above.
fn stacked(lower: [[f64; 2]; 3], upper: [[f64; 2]; 3]) -> (Vec<[f64; 3]>, Vec<[u32; 3]>) {
    let mut pos: Vec<[f64; 3]> = lower.iter().map(|p| [p[0], p[1], 0.0]).collect();
    pos.extend(upper.iter().map(|p| [p[0], p[1], 1.0]));
    (pos, vec![[0, 1, 2], [3, 4, 5]])
}

const ABC: [[f64; 2]; 3] = [[0.0, 0.0], [4.0, 0.0], [0.0, 4.0]];

#[test]
fn thesis_figure_5_vertices_on_edges() {
    // P on AB, Q on BC, and RP crosses BC: the case that broke the float union.
    let pqr = [[2.0, 0.0], [5.0, 3.0], [2.0, 2.0]];
    let (pos, tri) = stacked(ABC, pqr);
    let v = check_against_reference(&pos, &tri, [0.0, 0.0, 1.0]);
    assert!((v.visible[0] - 7.0).abs() <= 1e-12, "{}", v.visible[0]);
    assert!((v.visible[1] - 3.0).abs() <= 1e-12);
    assert!(
        (v.visible_area - 10.0).abs() <= 1e-12,
        "Σ visible = area of the union"
    );
    for t in [20.0, 50.0] {
        check_against_reference(&pos, &tri, dir(t, 30.0));
    }
}

#[test]
fn thesis_figure_6b_shared_vertex_other_edge_inside() {
    // A = P; Q inside ABC.
    let (pos, tri) = stacked(ABC, [[0.0, 0.0], [1.0, 1.0], [0.0, 2.0]]);
    let v = check_against_reference(&pos, &tri, [0.0, 0.0, 1.0]);
    assert!((v.visible[0] - (8.0 - 1.0)).abs() <= 1e-12);
}

#[test]
fn thesis_figure_6cd_shared_vertex_edges_outside_and_through() {
    // (c): P = A, the upper triangle lies outside ABC except the shared vertex.
    let (pos, tri) = stacked(ABC, [[0.0, 0.0], [-1.0, -2.0], [1.0, -1.0]]);
    let v = check_against_reference(&pos, &tri, [0.0, 0.0, 1.0]);
    assert!((v.visible[0] - 8.0).abs() <= 1e-12);
    // (d): P = A, PQ runs through ABC's interior and leaves it.
    let (pos, tri) = stacked(ABC, [[0.0, 0.0], [3.0, -1.0], [3.0, 3.0]]);
    let v = check_against_reference(&pos, &tri, [0.0, 0.0, 1.0]);
    // Overlap: the quadrilateral A, (3, 0) on AB, (3, 1) and (2, 2) on BC, of area 7/2.
    assert!(
        (v.visible[0] - (8.0 - 3.5)).abs() <= 1e-12,
        "{}",
        v.visible[0]
    );
}

#[test]
fn thesis_figure_6ef_collinear_edges() {
    // (e): PQ lies along AB with Q inside the edge.
    let (pos, tri) = stacked(ABC, [[1.0, 0.0], [3.0, 0.0], [2.0, 1.0]]);
    let v = check_against_reference(&pos, &tri, [0.0, 0.0, 1.0]);
    assert!((v.visible[0] - (8.0 - 1.0)).abs() <= 1e-12);
    // (f): PQ along AB's line, extending past B.
    let (pos, tri) = stacked(ABC, [[2.0, 0.0], [6.0, 0.0], [4.0, 1.0]]);
    let v = check_against_reference(&pos, &tri, [0.0, 0.0, 1.0]);
    // Overlap with x + y ≤ 4: the triangle (2, 0), (4, 0), (10/3, 2/3), of area 2/3.
    assert!(
        (v.visible[0] - 22.0 / 3.0).abs() <= 1e-12,
        "{}",
        v.visible[0]
    );
}

#[test]
fn shared_edges_and_vertices_of_a_fan_leave_no_gaps() {
    // Eight triangles around a centre vertex, flat: everything visible.
    let mut pos = vec![[0.0, 0.0, 0.0]];
    for k in 0..8 {
        let a = k as f64 * std::f64::consts::FRAC_PI_4;
        pos.push([a.cos(), a.sin(), 0.0]);
    }
    let tri: Vec<[u32; 3]> = (0..8).map(|k| [0, 1 + k, 1 + (k + 1) % 8]).collect();
    for t in [0.0, 45.0, 80.0] {
        let v = visible_areas(&pos, &tri, dir(t, 10.0), &Boundary::None).unwrap();
        assert!((v.g1().unwrap() - 1.0).abs() <= 1e-12);
    }
}

#[test]
fn t_junction_vertex_on_an_edge() {
    // A big triangle beside two small ones whose shared vertex lies on the big one's edge.
    let pos = vec![
        [0.0, 0.0, 0.0],
        [2.0, 0.0, 0.0],
        [1.0, 1.0, 0.0],
        [1.0, -1.0, 0.0],
        [0.0, 0.0, 0.0],
    ];
    let tri = vec![[0, 1, 2], [4, 3, 1]];
    let v = check_against_reference(&pos, &tri, dir(40.0, 70.0));
    assert!((v.g1().unwrap() - 1.0).abs() <= 1e-12);
    // A finer T: the vertex (1, 0) of two lower triangles lies on the big one's bottom edge.
    let pos = vec![
        [0.0, 0.0, 0.0],
        [2.0, 0.0, 0.0],
        [1.0, 1.0, 0.0],
        [0.0, -1.0, 0.0],
        [2.0, -1.0, 0.0],
        [1.0, 0.0, 0.0],
    ];
    let tri = vec![[0, 1, 2], [3, 5, 0], [3, 4, 5], [4, 1, 5]];
    let v = check_against_reference(&pos, &tri, dir(60.0, -90.0));
    assert!((v.g1().unwrap() - 1.0).abs() <= 1e-12);
}

#[test]
fn coplanar_region_with_collinear_edges() {
    // A strip of thin triangles with collinear long edges, then a step up behind it.
    let mut pos = vec![];
    let mut tri = vec![];
    for i in 0..=16 {
        pos.push([i as f64 / 16.0, 0.0, 0.0]);
        pos.push([i as f64 / 16.0, 1.0, 0.0]);
    }
    for i in 0..16u32 {
        tri.push([2 * i, 2 * i + 2, 2 * i + 3]);
        tri.push([2 * i, 2 * i + 3, 2 * i + 1]);
    }
    let v = visible_areas(&pos, &tri, dir(75.0, 90.0), &Boundary::None).unwrap();
    assert!((v.g1().unwrap() - 1.0).abs() <= 1e-12);
    check_against_reference(&pos[..8], &tri[..4], dir(75.0, 90.0));
}

#[test]
fn edge_on_facets_are_culled() {
    // A unit step: floor at z = 0 (x < 1), a vertical wall at x = 1, a top at z = 1 (x > 1).
    let pos = vec![
        [0.0, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [1.0, 1.0, 0.0],
        [0.0, 1.0, 0.0],
        [1.0, 0.0, 1.0],
        [2.0, 0.0, 1.0],
        [2.0, 1.0, 1.0],
        [1.0, 1.0, 1.0],
    ];
    let tri = vec![
        [0, 1, 2],
        [0, 2, 3],
        [1, 4, 7],
        [1, 7, 2],
        [4, 5, 6],
        [4, 6, 7],
    ];
    // From straight above the wall (normal −x) is exactly edge-on: culled, zero projected area.
    let v = visible_areas(&pos, &tri, [0.0, 0.0, 1.0], &Boundary::None).unwrap();
    assert!(!v.counted[2] && !v.counted[3]);
    assert_eq!(v.g1(), Some(1.0));
    assert!((v.projected_area - 2.0).abs() <= 1e-12);
    // From the −x side the wall faces the viewer and hides nothing behind... it is seen.
    let v = check_against_reference(&pos, &tri, dir(45.0, 180.0));
    assert!(v.counted[2] && v.visible[2] > 0.0);
    // From +x the wall is back-facing, and the top hides part of the floor.
    let v = check_against_reference(&pos, &tri, dir(45.0, 0.0));
    assert!(!v.counted[2]);
    assert!((v.visible_area - v.projected_area).abs() > 0.1);
}

#[test]
fn projected_slivers() {
    // A needle triangle 1e-9 wide in front of a unit square.
    let pos = vec![
        [0.0, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [1.0, 1.0, 0.0],
        [0.0, 1.0, 0.0],
        [0.1, 0.5, 1.0],
        [0.9, 0.5, 1.0],
        [0.5, 0.5 + 1e-9, 1.0],
    ];
    let tri = vec![[0, 1, 2], [0, 2, 3], [4, 5, 6]];
    let v = check_against_reference(&pos, &tri, [0.0, 0.0, 1.0]);
    assert!((v.visible_area - 1.0).abs() <= 1e-12);
    assert!((v.visible[2] - 0.5 * 0.8 * 1e-9).abs() <= 1e-15 + v.error_bound);
}

#[test]
fn unwelded_duplicate_vertices_change_nothing() {
    let (pos, tri) = common::bumpy(6, 3, 0.7);
    let mut upos = vec![];
    let mut utri = vec![];
    for t in &tri {
        let s = upos.len() as u32;
        upos.extend(t.iter().map(|&k| pos[k as usize]));
        utri.push([s, s + 1, s + 2]);
    }
    for t in [0.0, 50.0, 80.0] {
        let a = visible_areas(&pos, &tri, dir(t, 20.0), &Boundary::None).unwrap();
        let b = visible_areas(&upos, &utri, dir(t, 20.0), &Boundary::None).unwrap();
        assert_eq!(
            a.visible, b.visible,
            "snapping is per position, so duplicates coincide exactly"
        );
    }
}

#[test]
fn duplicate_facets_resolve_to_the_lower_index() {
    let pos = vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
    let tri = vec![[0, 1, 2], [1, 2, 0]];
    let v = visible_areas(&pos, &tri, dir(30.0, 0.0), &Boundary::None).unwrap();
    assert!(v.visible[0] > 0.0);
    assert_eq!(v.visible[1], 0.0);
    assert!(
        (v.visible_area - v.projected[0]).abs() <= 1e-15,
        "Σ visible = union area"
    );
}

#[test]
fn grazing_directions() {
    let (pos, tri) = common::bumpy(12, 5, 0.5);
    let v = visible_areas(
        &pos,
        &tri,
        dir(89.0, 45.0),
        &Boundary::Periodic { lx: 1.0, ly: 1.0 },
    )
    .unwrap();
    assert!((v.visible_area - 89f64.to_radians().cos()).abs() <= v.error_bound + 1e-16);
    assert!(v.g1().unwrap() > 0.0 && v.g1().unwrap() < 1.0);
}

#[test]
fn interpenetrating_facets_are_an_error() {
    // Two triangles crossing through each other.
    let pos = vec![
        [0.0, 0.0, 0.0],
        [2.0, 0.0, 1.0],
        [0.0, 2.0, 0.0],
        [0.0, 0.0, 1.0],
        [2.0, 0.0, 0.0],
        [0.0, 2.0, 1.0],
    ];
    let tri = vec![[0, 1, 2], [3, 4, 5]];
    let e = visible_areas(&pos, &tri, [0.0, 0.0, 1.0], &Boundary::None).unwrap_err();
    assert_eq!(e, OracleError::Interpenetrating { a: 0, b: 1 });
}

#[test]
fn invalid_input_is_refused() {
    let pos = vec![[0.0, 0.0, 0.0], [1.0, 0.0, f64::NAN], [0.0, 1.0, 0.0]];
    assert_eq!(
        visible_areas(&pos, &[[0, 1, 2]], [0.0, 0.0, 1.0], &Boundary::None),
        Err(OracleError::NonFinite { vertex: 1 })
    );
    let pos = vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
    assert_eq!(
        visible_areas(&pos, &[[0, 1, 5]], [0.0, 0.0, 1.0], &Boundary::None),
        Err(OracleError::BadIndex {
            triangle: 0,
            index: 5
        })
    );
    assert_eq!(
        visible_areas(&pos, &[], [0.0, 0.0, 1.0], &Boundary::None),
        Err(OracleError::Empty)
    );
    assert!(visible_areas(&pos, &[[0, 1, 2]], [1.0, 0.0, 0.0], &Boundary::None).is_err());
    assert!(visible_areas(
        &pos,
        &[[0, 1, 2]],
        [0.0, 0.0, 1.0],
        &Boundary::Periodic { lx: 0.0, ly: 1.0 }
    )
    .is_err());
}
