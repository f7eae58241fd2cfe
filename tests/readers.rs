//! Each reader on small files written by the test itself.

use std::path::Path;

use facetvis::surface::heightmap::{read_heightmap, HeightmapScale};
use facetvis::surface::obj::{read_obj, Up};
use facetvis::surface::spec::{load, LoadOptions};

fn write(dir: &Path, name: &str, bytes: &[u8]) -> std::path::PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, bytes).unwrap();
    p
}

#[test]
fn obj_quads_are_triangulated_and_unwelded_vertices_kept() {
    let d = tempfile::tempdir().unwrap();
    // Two unit quads side by side, the shared edge's vertices duplicated (unwelded).
    let obj = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 1 0 0\nv 2 0 0\nv 2 1 0.5\nv 1 1 0\nf 1 2 3 4\nf 5 6 7 8\n";
    let s = read_obj(&write(d.path(), "a.obj", obj.as_bytes()), Up::Z).unwrap();
    assert_eq!(s.facet_count(), 4);
    assert_eq!(s.positions.len(), 8);
    assert!(s.period.is_none());
    let total: f64 = (0..4).map(|i| s.area_vector(i)[2]).sum();
    assert!((total - 2.0).abs() < 1e-12, "xy area {total}");
    assert!(s.is_heightfield());
}

#[test]
fn obj_y_up_converts_to_z_up() {
    let d = tempfile::tempdir().unwrap();
    // A triangle in the xz plane (y up), counter-clockwise seen from +y.
    let obj = "v 0 0 0\nv 0 0 -1\nv 1 0 0\nf 1 3 2\n";
    let p = write(d.path(), "y.obj", obj.as_bytes());
    let s = read_obj(&p, Up::Y).unwrap();
    // (x, y, z) -> (x, -z, y): the triangle lies in z = 0 and faces +z.
    assert!(s.positions.iter().all(|v| v[2] == 0.0));
    assert!(s.area_vector(0)[2] > 0.0);
    assert!(s.positions.contains(&[0.0, 1.0, 0.0]), "{:?}", s.positions);
    let z = read_obj(&p, Up::Z).unwrap();
    assert_eq!(z.area_vector(0)[2], 0.0);
}

#[test]
fn png_heightmaps_8_and_16_bit_with_bottom_row_at_y0() {
    let d = tempfile::tempdir().unwrap();
    // 3 wide, 2 tall: top row 0,1,2; bottom row 10,11,12.
    let img8 = image::GrayImage::from_raw(3, 2, vec![0, 1, 2, 10, 11, 12]).unwrap();
    let p8 = d.path().join("h8.png");
    img8.save(&p8).unwrap();
    let scale = HeightmapScale {
        dx: 0.5,
        dy: 2.0,
        height_scale: 0.25,
    };
    let s = read_heightmap(&p8, scale).unwrap();
    assert_eq!(s.facet_count(), 2 * 2);
    // Vertex 0 is (0, 0): the bottom-left pixel, value 10.
    assert_eq!(s.positions[0], [0.0, 0.0, 2.5]);
    // The last vertex is the top-right pixel (2, 0) of the image at (1.0, 2.0).
    assert_eq!(s.positions[5], [1.0, 2.0, 0.5]);
    assert!(s.is_heightfield());

    let img16 =
        image::ImageBuffer::<image::Luma<u16>, _>::from_raw(2, 2, vec![0u16, 65535, 1000, 2000])
            .unwrap();
    let p16 = d.path().join("h16.png");
    img16.save(&p16).unwrap();
    let s = read_heightmap(&p16, HeightmapScale::default()).unwrap();
    assert_eq!(s.positions[3][2], 65535.0);
    assert_eq!(s.positions[0][2], 1000.0);
}

fn write_tiff<C: tiff::encoder::colortype::ColorType>(p: &Path, w: u32, h: u32, data: &[C::Inner])
where
    [C::Inner]: tiff::encoder::TiffValue,
{
    let f = std::fs::File::create(p).unwrap();
    let mut enc = tiff::encoder::TiffEncoder::new(f).unwrap();
    enc.write_image::<C>(w, h, data).unwrap();
}

#[test]
fn tiff_heightmaps_8_16_and_float() {
    use tiff::encoder::colortype::{Gray16, Gray32Float, Gray8};
    let d = tempfile::tempdir().unwrap();
    let p = d.path().join("f.tif");
    write_tiff::<Gray32Float>(&p, 2, 2, &[0.5f32, -1.25, 3.0, 4.0]);
    let s = read_heightmap(
        &p,
        HeightmapScale {
            dx: 1.0,
            dy: 1.0,
            height_scale: 2.0,
        },
    )
    .unwrap();
    // Bottom row (3.0, 4.0) comes first.
    let z: Vec<f64> = s.positions.iter().map(|v| v[2]).collect();
    assert_eq!(z, vec![6.0, 8.0, 1.0, -2.5]);
    let p = d.path().join("g8.tiff");
    write_tiff::<Gray8>(&p, 2, 2, &[1u8, 2, 3, 4]);
    assert_eq!(
        read_heightmap(&p, HeightmapScale::default())
            .unwrap()
            .positions[0][2],
        3.0
    );
    let p = d.path().join("g16.tif");
    write_tiff::<Gray16>(&p, 2, 2, &[1u16, 2, 3, 40000]);
    assert_eq!(
        read_heightmap(&p, HeightmapScale::default())
            .unwrap()
            .positions[1][2],
        40000.0
    );
}

#[test]
fn colour_images_are_refused() {
    let d = tempfile::tempdir().unwrap();
    let p = d.path().join("rgb.png");
    image::RgbImage::new(4, 4).save(&p).unwrap();
    let e = read_heightmap(&p, HeightmapScale::default()).unwrap_err();
    assert!(e.to_string().contains("grayscale"), "{e}");
    let p = d.path().join("rgb.tif");
    write_tiff::<tiff::encoder::colortype::RGB8>(&p, 2, 2, &[0u8; 12]);
    let e = read_heightmap(&p, HeightmapScale::default()).unwrap_err();
    assert!(e.to_string().contains("grayscale"), "{e}");
}

#[test]
fn files_are_recognised_by_content_without_extension() {
    let d = tempfile::tempdir().unwrap();
    let p = d.path().join("mesh");
    std::fs::write(&p, "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n").unwrap();
    let s = load(Some(p.to_str().unwrap()), &LoadOptions::default()).unwrap();
    assert_eq!(s.facet_count(), 1);
    let q = d.path().join("height");
    image::GrayImage::from_raw(2, 2, vec![0, 0, 0, 0])
        .unwrap()
        .save_with_format(&q, image::ImageFormat::Png)
        .unwrap();
    assert_eq!(
        load(Some(q.to_str().unwrap()), &LoadOptions::default())
            .unwrap()
            .facet_count(),
        2
    );
}

/// An OBJ that is a grid heightfield, written with its vertices in reverse order, its faces
/// reversed and each face's corners rotated, is laid out as the grid it is (`info` says so),
/// with the same coordinates: it is the grid's own mesh, measures exactly as that mesh, and
/// the raster draws it as a grid, front to back, not from the ID image. A mesh one vertex off
/// the lattice, or with one cell cut along the other diagonal, is kept as read.
#[test]
fn an_obj_that_is_a_grid_heightfield_is_measured_as_one() {
    use facetvis::raster::{CountMode, Rasterizer};
    use facetvis::surface::height_grid::{HeightGrid, Split};
    let (nx, ny) = (9, 7);
    let z: Vec<f64> = (0..nx * ny)
        .map(|k| 0.4 * ((k as f64 * 0.71).sin() + (k as f64 * 0.23).cos()))
        .collect();
    let grid = HeightGrid::new("g", nx, ny, 0.3, 0.2, z).unwrap();
    let mesh = grid.mesh("g", Split::Main).unwrap();
    let obj = |positions: &[[f64; 3]], triangles: &[[u32; 3]]| {
        let n = positions.len();
        let mut s = String::new();
        for p in positions.iter().rev() {
            s += &format!("v {:?} {:?} {:?}\n", p[0], p[1], p[2]);
        }
        // Vertex v is written at line n − v; faces in reverse order, corners rotated.
        for (k, t) in triangles.iter().enumerate().rev() {
            let r = k % 3;
            let c = [t[r], t[(r + 1) % 3], t[(r + 2) % 3]].map(|v| n - v as usize);
            s += &format!("f {} {} {}\n", c[0], c[1], c[2]);
        }
        s
    };
    let d = tempfile::tempdir().unwrap();
    let path = write(
        d.path(),
        "grid.obj",
        obj(&mesh.positions, &mesh.triangles).as_bytes(),
    );
    let s = load(Some(path.to_str().unwrap()), &LoadOptions::default()).unwrap();
    let g = s.grid.as_ref().expect("detected as a grid");
    assert!(g.from_mesh && g.split == Split::Main);
    assert_eq!((g.grid.nx, g.grid.ny), (nx, ny));
    assert_eq!(s.positions, mesh.positions);
    assert_eq!(s.triangles, mesh.triangles);
    let info = facetvis::surface::stats::info("grid.obj", &s);
    assert!(info.grid.unwrap().from_mesh);
    let omega = facetvis::direction::Direction::new(70.0, 30.0)
        .unwrap()
        .omega();
    let b = facetvis_oracle::Boundary::None;
    let g1 = |m: &facetvis::surface::Surface| {
        facetvis_oracle::visible_areas(&m.positions, &m.triangles, omega, &b)
            .unwrap()
            .g1()
    };
    assert_eq!(g1(&s), g1(&mesh));
    let mut r = Rasterizer::of_surface(common_gpu(), &s, b).unwrap();
    assert_ne!(r.count(omega, 256).unwrap().mode, CountMode::Runs);
    // One vertex off the lattice: kept as read (in the order tobj gives), not laid out.
    let mut off = mesh.positions.clone();
    off[10][0] += 1e-3;
    let path = write(d.path(), "off.obj", obj(&off, &mesh.triangles).as_bytes());
    let s = load(Some(path.to_str().unwrap()), &LoadOptions::default()).unwrap();
    assert!(s.grid.is_none());
    let sorted = |mut v: Vec<[f64; 3]>| {
        v.sort_by(|a, b| a.partial_cmp(b).unwrap());
        v
    };
    assert_eq!(sorted(s.positions.clone()), sorted(off.clone()));
    assert_eq!(s.triangles.len(), mesh.triangles.len());
    // One cell cut along the other diagonal.
    let mut mixed = mesh.triangles.clone();
    let c = [0u32, 1, nx as u32 + 1, nx as u32];
    mixed[0] = [c[0], c[1], c[3]];
    mixed[1] = [c[1], c[2], c[3]];
    let path = write(
        d.path(),
        "mixed.obj",
        obj(&mesh.positions, &mixed).as_bytes(),
    );
    let s = load(Some(path.to_str().unwrap()), &LoadOptions::default()).unwrap();
    assert!(s.grid.is_none());
}

fn common_gpu() -> &'static facetvis::raster::Gpu {
    static GPU: std::sync::OnceLock<facetvis::raster::Gpu> = std::sync::OnceLock::new();
    GPU.get_or_init(|| facetvis::raster::Gpu::acquire(None).expect("a Vulkan adapter"))
}
