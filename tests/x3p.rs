//! Real measured scans (X3P) as inputs of both methods, read from `../shared/scans/`: the reader
//! against an independent decoding of the same files, missing points, splits, export round
//! trips, units, and both methods on the real data.

mod common;

use std::io::{Cursor, Read};

use common::{facetvis, gpu, scan};
use facetvis::boundary::BoundaryMode;
use facetvis::direction::Direction;
use facetvis::raster::Rasterizer;
use facetvis::surface::height_grid::{HeightGrid, Split};
use facetvis::surface::spec::{load, parse_file, LoadOptions};
use facetvis::surface::Surface;
use facetvis_oracle::{visible_areas, Boundary, Visibility};

const SCANS: [&str; 2] = ["sample-land.x3p", "x3p-2.x3p"];

fn opts(split: Split) -> LoadOptions {
    LoadOptions {
        split,
        ..LoadOptions::default()
    }
}

fn read(name: &str, split: Split) -> Surface {
    load(Some(scan(name).to_str().unwrap()), &opts(split)).unwrap()
}

/// The file's main.xml and point data, found and decoded without the reader: the archive's
/// entries by name, the XML by string search, the data as little-endian f64.
struct Raw {
    nx: usize,
    ny: usize,
    dx: f64,
    dy: f64,
    z: Vec<f64>,
}

impl Raw {
    /// Lowest and highest measured (finite) height.
    fn measured_range(&self) -> (f64, f64) {
        self.z
            .iter()
            .filter(|v| v.is_finite())
            .fold((f64::MAX, f64::MIN), |(a, b), &v| (a.min(v), b.max(v)))
    }
}

fn raw(name: &str) -> Raw {
    let bytes = std::fs::read(scan(name)).unwrap();
    let mut zip = zip::ZipArchive::new(Cursor::new(bytes)).unwrap();
    let mut get = |n: &str| {
        let mut v = vec![];
        zip.by_name(n).unwrap().read_to_end(&mut v).unwrap();
        v
    };
    let prefix = if name == "sample-land.x3p" {
        "sample-land/"
    } else {
        ""
    };
    let xml = String::from_utf8(get(&format!("{prefix}main.xml"))).unwrap();
    let after = |from: &str, tag: &str| -> String {
        let s = &xml[xml.find(from).unwrap()..];
        let open = format!("<{tag}>");
        let a = s.find(&open).unwrap() + open.len();
        s[a..a + s[a..].find('<').unwrap()].trim().to_string()
    };
    assert!(xml.contains("<DataType>D</DataType>\n") || xml.contains("<DataType>D</DataType>"));
    let data = get(&format!("{prefix}{}", after("<DataLink>", "PointDataLink")));
    let z: Vec<f64> = data
        .chunks_exact(8)
        .map(|c| f64::from_le_bytes(c.try_into().unwrap()))
        .collect();
    Raw {
        nx: after("<MatrixDimension>", "SizeX").parse().unwrap(),
        ny: after("<MatrixDimension>", "SizeY").parse().unwrap(),
        dx: after("<CX>", "Increment").parse().unwrap(),
        dy: after("<CY>", "Increment").parse().unwrap(),
        z,
    }
}

#[test]
fn both_scans_load_as_their_files_say() {
    // Values read off the files' own README and main.xml: grid, spacing, missing share.
    let expect = [
        ("sample-land.x3p", 918, 256, 2.58e-6, 2.58e-6, 25292),
        (
            "x3p-2.x3p",
            650,
            650,
            1.27656509837346e-7,
            3.14582113527746e-7,
            0,
        ),
    ];
    for (name, nx, ny, dx, dy, missing) in expect {
        let r = raw(name);
        assert_eq!((r.nx, r.ny, r.dx, r.dy), (nx, ny, dx, dy), "{name}");
        assert_eq!(r.z.len(), nx * ny);
        let nan = r.z.iter().filter(|v| v.is_nan()).count();
        assert_eq!(nan, missing, "{name}: NaN points in data.bin");

        let s = read(name, Split::Anti);
        // Provenance hashes the bytes that were read, once, at load.
        use sha2::Digest;
        let file = std::fs::read(scan(name)).unwrap();
        assert_eq!(s.sha256, Some(format!("{:x}", sha2::Sha256::digest(&file))));
        let g = s.grid.as_ref().expect("a grid surface");
        assert_eq!(
            (g.grid.nx, g.grid.ny, g.grid.dx, g.grid.dy),
            (nx, ny, dx, dy)
        );
        // The heights, point for point and bit for bit (NaN where missing).
        assert!(
            g.grid
                .z
                .iter()
                .zip(&r.z)
                .all(|(a, b)| a.to_bits() == b.to_bits()),
            "{name}: heights differ from data.bin"
        );
        // Left-out facets by the anti split, counted here cell by cell.
        let bad = |i: usize, j: usize| r.z[j * nx + i].is_nan();
        let mut left = 0;
        for j in 0..ny - 1 {
            for i in 0..nx - 1 {
                left += usize::from(bad(i, j) || bad(i + 1, j) || bad(i, j + 1));
                left += usize::from(bad(i + 1, j) || bad(i + 1, j + 1) || bad(i, j + 1));
            }
        }
        assert_eq!(s.left_out().0, left, "{name}: left-out facets");
        assert_eq!(s.facet_count(), 2 * (nx - 1) * (ny - 1) - left);
        // Height range: the mesh's z extent is that of the measured points it uses.
        let (lo, hi) = s.bounds();
        let (zmin, zmax) = r.measured_range();
        assert!(lo[2] >= zmin && hi[2] <= zmax, "{name}");
        assert!((hi[2] - lo[2]) > 0.9 * (zmax - zmin), "{name}");
        assert!(
            s.is_heightfield(),
            "{name}: a scan with holes is still a heightfield"
        );
        // x = i·dx, y = j·dy: the far corner of x3p-2 sits at ((nx−1)·dx, (ny−1)·dy).
        if missing == 0 {
            assert_eq!(hi[0], (nx - 1) as f64 * dx);
            assert_eq!(hi[1], (ny - 1) as f64 * dy);
        }
    }
}

#[test]
fn info_reports_grid_units_offsets_instrument_mask_and_left_out_share() {
    let o = facetvis(&["info", scan("sample-land.x3p").to_str().unwrap(), "--json"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(err.lines().count(), 1, "one warning line: {err}");
    assert!(err.contains("left out"), "{err}");
    let j: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let g = &j["grid"];
    assert_eq!(g["nx"], 918);
    assert_eq!(g["missing_points"], 25292);
    assert_eq!(g["split"], "anti");
    let share = g["left_out_share"].as_f64().unwrap();
    assert!((0.12..0.14).contains(&share), "{share}");
    let sc = &j["scan"];
    assert_eq!(sc["checksum"], "verified");
    assert_eq!(sc["instrument"], "Sensofar Sneox1");
    assert_eq!(sc["mask"]["annotations"][0], "break-off");
    assert_eq!(sc["mask"]["image"], "sample-land/bindata/mask.png");
    // The striated land is anisotropic: the slope covariance has a real off-diagonal term.
    let c = j["slopes"]["covariance"].as_array().unwrap();
    assert!(c[1].as_f64().unwrap().abs() > 0.05, "{c:?}");

    let o = facetvis(&["info", scan("x3p-2.x3p").to_str().unwrap(), "--json"]);
    assert!(o.status.success());
    assert!(o.stderr.is_empty(), "no hole, no warning");
    let j: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(j["scan"]["offset"][0], 7.65614218798151e-5);
    assert_eq!(j["scan"]["offset"][1], 1.29451679506934e-5);
    assert_eq!(j["grid"]["left_out_facets"], 0);
}

fn exact(s: &Surface, t: f64, p: f64, b: &Boundary) -> Visibility {
    visible_areas(
        &s.positions,
        &s.triangles,
        Direction::new(t, p).unwrap().omega(),
        b,
    )
    .unwrap()
}

#[test]
fn both_methods_measure_both_scans() {
    for name in SCANS {
        let s = read(name, Split::Anti);
        let window = BoundaryMode::Window { fraction: 0.5 }
            .resolve(&s, name)
            .unwrap();
        for boundary in [Boundary::None, window] {
            let mut r = Rasterizer::of_mesh(gpu(), &s, boundary).unwrap();
            for (t, p) in [(0.0, 0.0), (45.0, 30.0), (75.0, 45.0), (80.0, -120.0)] {
                let v = exact(&s, t, p, &boundary);
                let g = v.g1().unwrap();
                let bound = v.error_bound / v.projected_area;
                assert!(bound < 1e-9, "{name}: bound {bound:e}");
                // Looking straight down nothing of a heightfield is masked: G1(0) = 1 exactly.
                if t == 0.0 {
                    assert!((g - 1.0).abs() <= bound, "{name}: G1(0) = {g}");
                }
                assert!(g > 0.3 && g <= 1.0 + bound, "{name} θ={t}: {g}");
                // The raster within the bound its tests establish (tests/raster.rs): a pixel
                // of side p is misassigned only where it meets a visible boundary.
                let c = r
                    .count(Direction::new(t, p).unwrap().omega(), 1024)
                    .unwrap();
                let px = c.view.grid.pixel_side();
                let l: f64 = v.visible_boundary.iter().sum();
                let e: f64 = v.visible_edges.iter().map(|&k| k as f64).sum();
                let pixel_bound = (px * l + 2.0 * px * px * e) / v.projected_area;
                let gr = c.visible_area() / c.view.projected_area;
                assert!(
                    (gr - g).abs() <= pixel_bound,
                    "{name} {boundary:?} θ={t} φ={p}: raster {gr} exact {g}, bound {pixel_bound:e}"
                );
                // And far closer than that bound in practice on these scans: the largest
                // error measured at 1024² over these cases is 8.1e-4 (sample-land, window
                // 0.5, θ = 0); asserted with a factor 3 of room.
                assert!(
                    (gr - g).abs() <= 2.4e-3,
                    "{name} {boundary:?} θ={t} φ={p}: |ΔG1| = {:e}",
                    (gr - g).abs()
                );
            }
        }
    }
}

#[test]
fn periodic_mode_refuses_a_scan_and_window_works() {
    let p = scan("x3p-2.x3p");
    let o = facetvis(&[
        "masking",
        p.to_str().unwrap(),
        "--theta",
        "60",
        "--periodic",
    ]);
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("no period") && err.lines().count() == 1,
        "{err}"
    );
    let o = facetvis(&[
        "masking",
        p.to_str().unwrap(),
        "--theta",
        "60",
        "--window",
        "0.5",
        "--json",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let j: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(j["boundary"], "window 0.5");
    assert!(j["g1"].as_f64().unwrap() > 0.9);
}

#[test]
fn the_split_moves_g1_on_the_rough_scan() {
    // The README's figures: at θ = 75°, φ = 45° the two diagonals of sample-land give 0.883
    // and 0.916; both are exact values of two different meshes of the same points.
    let d = (75.0, 45.0);
    let mut g = vec![];
    for split in [Split::Anti, Split::Main, Split::Centre] {
        let s = read("sample-land.x3p", split);
        let v = exact(&s, d.0, d.1, &Boundary::None);
        g.push(v.g1().unwrap());
    }
    assert!((g[0] - 0.8831).abs() < 5e-4, "anti {}", g[0]);
    assert!((g[1] - 0.9158).abs() < 5e-4, "main {}", g[1]);
    // The centre split is symmetric in the diagonals and lies between them here.
    assert!(g[2] > g[0] && g[2] < g[1], "{g:?}");
}

#[test]
fn export_and_read_again_is_the_same_mesh_bit_for_bit() {
    let d = tempfile::tempdir().unwrap();
    for name in SCANS {
        for (split, flag) in [(Split::Anti, "anti"), (Split::Centre, "centre")] {
            let a = read(name, split);
            let out = d.path().join(format!("{name}-{flag}.x3p"));
            let o = facetvis(&[
                "export",
                scan(name).to_str().unwrap(),
                "--split",
                flag,
                "--out",
                out.to_str().unwrap(),
            ]);
            assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
            let b = load(Some(out.to_str().unwrap()), &opts(split)).unwrap();
            assert_eq!(a.triangles, b.triangles, "{name} {flag}");
            assert!(
                a.positions
                    .iter()
                    .flatten()
                    .zip(b.positions.iter().flatten())
                    .all(|(x, y)| x.to_bits() == y.to_bits())
                    && a.positions.len() == b.positions.len(),
                "{name} {flag}: positions differ"
            );
        }
    }
    // OBJ: a mesh read from OBJ, exported and read again.
    let obj = d.path().join("land.obj");
    let o = facetvis(&[
        "export",
        scan("sample-land.x3p").to_str().unwrap(),
        "--out",
        obj.to_str().unwrap(),
    ]);
    assert!(o.status.success());
    let a = load(Some(obj.to_str().unwrap()), &LoadOptions::default()).unwrap();
    assert_eq!(
        a.facet_count(),
        read("sample-land.x3p", Split::Anti).facet_count()
    );
    let obj2 = d.path().join("again.obj");
    let o = facetvis(&[
        "export",
        obj.to_str().unwrap(),
        "--out",
        obj2.to_str().unwrap(),
    ]);
    assert!(o.status.success());
    let b = load(Some(obj2.to_str().unwrap()), &LoadOptions::default()).unwrap();
    assert_eq!(a.triangles, b.triangles);
    assert!(a
        .positions
        .iter()
        .flatten()
        .zip(b.positions.iter().flatten())
        .all(|(x, y)| x.to_bits() == y.to_bits()));
    // Same G1 as the scan itself: the OBJ is the same geometry.
    let s = read("sample-land.x3p", Split::Anti);
    let (ga, gs) = (
        exact(&a, 70.0, 10.0, &Boundary::None),
        exact(&s, 70.0, 10.0, &Boundary::None),
    );
    assert!(
        (ga.g1().unwrap() - gs.g1().unwrap()).abs()
            <= (ga.error_bound + gs.error_bound) / gs.projected_area
    );
    // A mesh that is no grid has no X3P form.
    let o = facetvis(&[
        "export",
        "vgroove:slope=30,periods=2,angle=30",
        "--out",
        d.path().join("v.x3p").to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("export it as OBJ"));
}

#[test]
fn a_generated_surface_exported_to_x3p_is_reproduced_by_the_main_split() {
    let d = tempfile::tempdir().unwrap();
    let spec = "gaussian:n=32,alpha=0.5,corr=0.1,seed=3";
    let p = d.path().join("g.x3p");
    let o = facetvis(&["export", spec, "--out", p.to_str().unwrap()]);
    assert!(o.status.success());
    let g = load(Some(spec), &LoadOptions::default()).unwrap();
    let x = load(Some(p.to_str().unwrap()), &opts(Split::Main)).unwrap();
    // n = 32 on the unit cell: i·(1/32) = i/32 exactly, so the mesh is the same bit for bit.
    assert_eq!(g.triangles, x.triangles);
    assert_eq!(g.positions, x.positions);
}

#[test]
fn results_are_scale_free_metres_and_micrometres() {
    let d = tempfile::tempdir().unwrap();
    let s = read("sample-land.x3p", Split::Anti);
    let g = &s.grid.as_ref().unwrap().grid;
    let um = HeightGrid::new(
        "um",
        g.nx,
        g.ny,
        g.dx * 1e6,
        g.dy * 1e6,
        g.z.iter().map(|z| z * 1e6).collect(),
    )
    .unwrap();
    let p = d.path().join("um.x3p");
    std::fs::write(
        &p,
        facetvis::surface::x3p::write_x3p(&um, [0.0; 3], "µm").unwrap(),
    )
    .unwrap();
    let u = load(Some(p.to_str().unwrap()), &LoadOptions::default()).unwrap();
    assert_eq!(u.facet_count(), s.facet_count());
    for (t, ph) in [(60.0, 0.0), (80.0, 100.0)] {
        let (a, b) = (
            exact(&s, t, ph, &Boundary::None),
            exact(&u, t, ph, &Boundary::None),
        );
        // Both within their bounds of their own input; the inputs differ by the rounding of
        // ×10⁶ (relative 2⁻⁵³ per coordinate), which moves G1 by far less than 1e-12.
        let tol = a.error_bound / a.projected_area + b.error_bound / b.projected_area + 1e-12;
        let (ga, gb) = (a.g1().unwrap(), b.g1().unwrap());
        assert!((ga - gb).abs() <= tol, "θ={t}: {ga} m, {gb} µm");
    }
}

#[test]
fn fill_missing_closes_the_holes_and_an_all_missing_file_is_refused() {
    let p = scan("sample-land.x3p");
    let o = LoadOptions {
        fill_missing: true,
        ..LoadOptions::default()
    };
    let s = load(Some(p.to_str().unwrap()), &o).unwrap();
    assert_eq!(s.left_out().0, 0);
    assert_eq!(s.facet_count(), 2 * 917 * 255);
    let g = s.grid.as_ref().unwrap();
    assert_eq!(g.filled, 25292);
    // Filled heights lie within the measured range (a harmonic function's maximum principle).
    let r = raw("sample-land.x3p");
    let (zmin, zmax) = r.measured_range();
    assert!(g
        .grid
        .z
        .iter()
        .all(|&z| z >= zmin - 1e-15 && z <= zmax + 1e-15));
    let v = exact(&s, 75.0, 45.0, &Boundary::None);
    assert!(v.g1().unwrap() > 0.8);

    let empty = HeightGrid::new("e", 3, 3, 1.0, 1.0, vec![f64::NAN; 9]).unwrap();
    let bytes = facetvis::surface::x3p::write_x3p(&empty, [0.0; 3], "").unwrap();
    let e = parse_file("empty.x3p", &bytes, &o).unwrap_err();
    assert!(e.to_string().contains("every point is missing"), "{e}");
    let e = parse_file("empty.x3p", &bytes, &LoadOptions::default()).unwrap_err();
    assert!(e.to_string().contains("missing"), "{e}");
}

#[test]
fn a_float_tiff_with_nans_measures_as_the_obj_without_its_left_out_facets() {
    use tiff::encoder::{colortype::Gray32Float, TiffEncoder};
    let (w, h) = (24usize, 20usize);
    // Rough heights with a hole and a few scattered missing points.
    let mut v: Vec<f32> = (0..w * h)
        .map(|k| {
            let (c, r) = ((k % w) as f32, (k / w) as f32);
            0.6 * (0.7 * c).sin() * (0.45 * r + 0.3).cos() + 0.2 * (1.9 * c + 1.3 * r).sin()
        })
        .collect();
    for k in [50, 51, 74, 75, 76, 200, 333, 479] {
        v[k] = f32::NAN;
    }
    let d = tempfile::tempdir().unwrap();
    let tif = d.path().join("h.tif");
    let mut buf = Cursor::new(Vec::new());
    TiffEncoder::new(&mut buf)
        .unwrap()
        .write_image::<Gray32Float>(w as u32, h as u32, &v)
        .unwrap();
    std::fs::write(&tif, buf.into_inner()).unwrap();
    // The OBJ, written here: vertex (c, y) with y = 0 the bottom image row, the anti split,
    // and only the triangles whose three corners are measured.
    let z = |c: usize, y: usize| v[(h - 1 - y) * w + c] as f64;
    let mut obj = String::new();
    for y in 0..h {
        for c in 0..w {
            let zz = z(c, y);
            obj += &format!("v {c} {y} {}\n", if zz.is_nan() { 0.0 } else { zz });
        }
    }
    let id = |c: usize, y: usize| y * w + c + 1;
    let mut kept = 0;
    for y in 0..h - 1 {
        for c in 0..w - 1 {
            for t in [
                [(c, y), (c + 1, y), (c, y + 1)],
                [(c + 1, y), (c + 1, y + 1), (c, y + 1)],
            ] {
                if t.iter().all(|&(a, b)| !z(a, b).is_nan()) {
                    obj += &format!(
                        "f {} {} {}\n",
                        id(t[0].0, t[0].1),
                        id(t[1].0, t[1].1),
                        id(t[2].0, t[2].1)
                    );
                    kept += 1;
                }
            }
        }
    }
    let objp = d.path().join("h.obj");
    std::fs::write(&objp, obj).unwrap();
    let a = load(Some(tif.to_str().unwrap()), &LoadOptions::default()).unwrap();
    let b = load(Some(objp.to_str().unwrap()), &LoadOptions::default()).unwrap();
    assert_eq!(a.facet_count(), kept);
    assert!(a.left_out().0 > 0);
    for (t, p) in [(40.0, 20.0), (70.0, 200.0), (85.0, 90.0)] {
        let (va, vb) = (
            exact(&a, t, p, &Boundary::None),
            exact(&b, t, p, &Boundary::None),
        );
        let tol = (va.error_bound + vb.error_bound) / va.projected_area;
        let (ga, gb) = (va.g1().unwrap(), vb.g1().unwrap());
        assert!((ga - gb).abs() <= tol, "θ={t}: tiff {ga} obj {gb}");
    }
}
