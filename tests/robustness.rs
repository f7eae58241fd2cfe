//! Seeded property tests: readers on mutated files never panic, the oracle keeps its invariants
//! on random lattice meshes, raster agrees with the oracle on random surfaces, and runs are
//! bit-identical. A failure prints its seed; rerun it with `FACETVIS_SEED=<seed>`.

mod common;

use std::panic::{catch_unwind, AssertUnwindSafe};

use facetvis::direction::Direction;
use facetvis::surface::generate::Gaussian;
use facetvis::surface::heightmap::{read_heightmap_bytes, HeightmapScale};
use facetvis::surface::obj::{read_obj_bytes, Up};
use facetvis_oracle::{visible_areas, Boundary};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn seeds(default: std::ops::Range<u64>) -> Vec<u64> {
    match std::env::var("FACETVIS_SEED") {
        Ok(s) => vec![s.parse().expect("FACETVIS_SEED must be an integer")],
        Err(_) => default.collect(),
    }
}

fn mutate(rng: &mut ChaCha8Rng, base: &[u8]) -> Vec<u8> {
    let mut b = base.to_vec();
    for _ in 0..rng.random_range(1..8) {
        match rng.random_range(0..4) {
            0 if !b.is_empty() => {
                let i = rng.random_range(0..b.len());
                b[i] = rng.random();
            }
            1 if !b.is_empty() => b.truncate(rng.random_range(0..b.len())),
            2 => {
                let i = rng.random_range(0..=b.len());
                let pieces: [&[u8]; 6] =
                    [b" -1", b" 1e308", b" nan", b"/", b"\n f ", b" 99999999999"];
                let junk = pieces[rng.random_range(0..6)].to_vec();
                b.splice(i..i, junk);
            }
            _ => b.extend((0..rng.random_range(0..16)).map(|_| rng.random::<u8>())),
        }
    }
    b
}

#[test]
fn readers_never_panic_on_mutated_files() {
    let obj = b"v 0 0 0\nv 1 0 0.5\nv 1 1 0\nv 0 1 0.25\nf 1 2 3 4\nvn 0 0 1\nvt 0 0\nf 1/1/1 3/1/1 4/1/1\n".to_vec();
    let mut png = std::io::Cursor::new(Vec::new());
    image::GrayImage::from_raw(3, 3, (0..9).collect())
        .unwrap()
        .write_to(&mut png, image::ImageFormat::Png)
        .unwrap();
    let png = png.into_inner();
    for seed in seeds(0..400) {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let (o, p) = (mutate(&mut rng, &obj), mutate(&mut rng, &png));
        let r = catch_unwind(AssertUnwindSafe(|| {
            if let Ok(s) = read_obj_bytes("fuzz.obj", &o, Up::Y) {
                assert!(s.positions.iter().flatten().all(|c| c.is_finite()));
            }
            if let Ok(s) = read_heightmap_bytes("fuzz.png", &p, HeightmapScale::default()) {
                assert!(s.facet_count() >= 2);
            }
        }));
        assert!(r.is_ok(), "seed {seed}: a reader panicked");
    }
}

/// Whether a mutated `file` was read (true) or refused in one line (false); a panic, a scan
/// whose heights are not its grid's, or a spacing that is not finite and positive fails.
fn read_or_refused(
    file: &str,
    seed: u64,
    read: impl FnOnce() -> facetvis::error::Result<facetvis::surface::scan::Scan>,
) -> bool {
    let r = catch_unwind(AssertUnwindSafe(|| match read() {
        Ok(s) => {
            let g = &s.grid;
            assert_eq!(g.z.len(), g.nx * g.ny);
            assert!(g.dx > 0.0 && g.dx.is_finite() && g.dy > 0.0 && g.dy.is_finite());
            true
        }
        Err(e) => {
            assert!(!e.to_string().contains('\n'), "{file}: {e}");
            false
        }
    }));
    r.unwrap_or_else(|_| panic!("{file}, seed {seed}: the reader panicked"))
}

/// The instruments' formats: each real file of `../shared/scans/formats/` with its header
/// mutated (bytes overwritten with random ones or with extreme sizes, the file cut short or
/// grown), read by its reader: a scan or a one-line error, never a panic; a scan read has as
/// many heights as its grid, and finite positive spacing.
#[test]
fn the_instrument_readers_never_panic_on_mutated_files() {
    use facetvis::surface::{al3d, frt, metropro, mnt, opd, plu, sdf, sur, tmd};
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/scans/formats");
    type Reader = fn(&str, &[u8]) -> facetvis::error::Result<facetvis::surface::scan::Scan>;
    let readers: [(&str, Reader); 9] = [
        ("sur-2.sur", sur::read_sur),
        ("plu-1.plu", plu::read_plu),
        ("opd-1.opd", opd::read_opd),
        ("metropro-1.dat", metropro::read_metropro),
        ("al3d-1.al3d", al3d::read_al3d),
        ("sdf-1.sdf", sdf::read_sdf),
        ("tmd-1.tmd", tmd::read_tmd),
        ("frt-1.frt", frt::read_frt),
        ("mnt-1.mnt", mnt::read_mnt),
    ];
    for (file, read) in readers {
        let real = std::fs::read(dir.join(file)).unwrap();
        // The header and the first blocks: where sizes and offsets live.
        let head = real.len().min(1536);
        let (mut read_ok, mut refused) = (0, 0);
        for seed in seeds(0..60) {
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            let mut b = real.clone();
            for _ in 0..rng.random_range(1..6) {
                let at = rng.random_range(0..head - 4);
                match rng.random_range(0..4) {
                    0 => b[at] = rng.random(),
                    1 => b[at..at + 4].copy_from_slice(&u32::MAX.to_le_bytes()),
                    2 => b[at..at + 4].copy_from_slice(&rng.random::<u32>().to_be_bytes()),
                    _ => b[at..at + 2].copy_from_slice(&[0, 0]),
                }
            }
            match rng.random_range(0..3) {
                0 => b.truncate(rng.random_range(0..b.len())),
                1 => b.extend((0..rng.random_range(1..64)).map(|_| rng.random::<u8>())),
                _ => {}
            }
            if read_or_refused(file, seed, || read(file, &b)) {
                read_ok += 1;
            } else {
                refused += 1;
            }
        }
        // Both outcomes occur, so the mutations reach the checks.
        assert!(
            read_ok > 0 && refused > 0,
            "{file}: {read_ok} read, {refused} refused"
        );
    }
}

/// Mountains documents: the `ScopedContents` stream mutated inside an intact compound document
/// (the stream's head with the document's entries and the surface's name, and the Z axis and
/// the data's first block header), read: a scan or a one-line error, never a panic.
#[test]
fn the_mnt_reader_never_panics_on_mutated_contents() {
    let path =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/scans/formats/mnt-1.mnt");
    let real = std::fs::read(path).unwrap();
    let contents = common::mnt::contents(&real);
    let z = contents.windows(3).position(|w| w == [4, b'Z', 0]).unwrap();
    let spots = [0..5200, z - 200..z + 200];
    let (mut read_ok, mut refused) = (0, 0);
    for seed in seeds(0..40) {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut b = contents.clone();
        for _ in 0..rng.random_range(1..4) {
            let spot = &spots[rng.random_range(0..spots.len())];
            let at = rng.random_range(spot.clone());
            match rng.random_range(0..3) {
                0 => b[at] = rng.random(),
                1 => b[at..at + 4].copy_from_slice(&u32::MAX.to_le_bytes()),
                _ => b[at..at + 2].copy_from_slice(&[0, 0]),
            }
        }
        let file = common::mnt::with_contents(&real, &b);
        if read_or_refused("mnt-1.mnt", seed, || {
            facetvis::surface::mnt::read_mnt("m.mnt", &file)
        }) {
            read_ok += 1;
        } else {
            refused += 1;
        }
    }
    assert!(
        read_ok > 0 && refused > 0,
        "{read_ok} read, {refused} refused"
    );
}

/// X3P: mutated archive bytes, and archives whose main.xml and point data are mutated inside an
/// intact container (what reaches the X3P semantics rather than the zip checks).
#[test]
fn the_x3p_reader_never_panics_on_mutated_files() {
    use facetvis::surface::height_grid::HeightGrid;
    use facetvis::surface::spec::{parse_file, LoadOptions};
    use facetvis::surface::x3p::write_x3p;
    use std::io::{Read, Write};
    let g = HeightGrid::new(
        "g",
        4,
        3,
        1e-6,
        2e-6,
        (0..12).map(|k| k as f64 * 1e-7).collect(),
    )
    .unwrap();
    let archive = write_x3p(&g, [1e-5, 0.0, 0.0], "fuzz").unwrap();
    let mut zip = zip::ZipArchive::new(std::io::Cursor::new(&archive[..])).unwrap();
    let mut part = |n: &str| {
        let mut v = vec![];
        zip.by_name(n).unwrap().read_to_end(&mut v).unwrap();
        v
    };
    let (xml, data) = (part("main.xml"), part("bindata/data.bin"));
    let opts = [
        LoadOptions::default(),
        LoadOptions {
            skip_checksum: true,
            fill_missing: true,
            ..LoadOptions::default()
        },
    ];
    for seed in seeds(0..300) {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let whole = mutate(&mut rng, &archive);
        let (x, d) = (mutate(&mut rng, &xml), mutate(&mut rng, &data));
        let mut inner = std::io::Cursor::new(Vec::new());
        let mut w = zip::ZipWriter::new(&mut inner);
        let o = zip::write::SimpleFileOptions::default();
        w.start_file("main.xml", o).unwrap();
        w.write_all(&x).unwrap();
        w.start_file("bindata/data.bin", o).unwrap();
        w.write_all(&d).unwrap();
        w.finish().unwrap();
        let inner = inner.into_inner();
        let r = catch_unwind(AssertUnwindSafe(|| {
            for o in &opts {
                for bytes in [&whole, &inner] {
                    if let Ok(s) = parse_file("fuzz.x3p", bytes, o) {
                        assert!(s.positions.iter().flatten().all(|c| c.is_finite()));
                        assert!(s.facet_count() >= 1);
                    }
                }
            }
        }));
        assert!(r.is_ok(), "seed {seed}: the X3P reader panicked");
    }
}

#[test]
fn oracle_invariants_on_random_lattice_meshes() {
    for seed in seeds(0..300) {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let nv = rng.random_range(3..12);
        let pos: Vec<[f64; 3]> = (0..nv)
            .map(|_| {
                [
                    rng.random_range(0..8) as f64 / 4.0,
                    rng.random_range(0..8) as f64 / 4.0,
                    rng.random_range(0..4) as f64 / 4.0,
                ]
            })
            .collect();
        let tri: Vec<[u32; 3]> = (0..rng.random_range(1..10))
            .map(|_| {
                [
                    rng.random_range(0..nv),
                    rng.random_range(0..nv),
                    rng.random_range(0..nv),
                ]
            })
            .collect();
        let d =
            Direction::new(rng.random_range(0.0..89.0), rng.random_range(-180.0..180.0)).unwrap();
        let r = catch_unwind(|| visible_areas(&pos, &tri, d.omega(), &Boundary::None));
        let Ok(res) = r else {
            panic!("seed {seed}: the oracle panicked")
        };
        if let Ok(v) = res {
            assert!(
                v.visible_area <= v.projected_area + v.error_bound + 1e-15,
                "seed {seed}"
            );
            for (a, b) in v.visible.iter().zip(&v.projected) {
                assert!(
                    *a >= -v.error_bound && *a <= b + v.error_bound,
                    "seed {seed}: facet visible {a} of {b}"
                );
            }
        }
    }
}

#[test]
fn raster_agrees_with_the_oracle_on_random_surfaces() {
    let gpu = facetvis::raster::Gpu::acquire(None).expect("a Vulkan adapter");
    for seed in seeds(0..8) {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let g = Gaussian {
            n: rng.random_range(6..20),
            alpha: rng.random_range(0.2..1.0),
            corr: rng.random_range(0.1..0.3),
            seed,
            corr_v: None,
            angle_deg: 0.0,
        };
        let s = g.build("random").unwrap();
        let b = if rng.random_bool(0.5) {
            Boundary::Periodic { lx: 1.0, ly: 1.0 }
        } else {
            Boundary::None
        };
        let d =
            Direction::new(rng.random_range(0.0..85.0), rng.random_range(-180.0..180.0)).unwrap();
        let v = visible_areas(&s.positions, &s.triangles, d.omega(), &b).unwrap();
        let mut r = facetvis::raster::Rasterizer::of_mesh(&gpu, &s, b).unwrap();
        let c = r.count(d.omega(), 512).unwrap();
        let px = c.view.grid.pixel_side() * (1.0 + 1e-5);
        let l: f64 = v.visible_boundary.iter().sum();
        let e: f64 = v.visible_edges.iter().map(|&k| k as f64).sum();
        let bound = (px * l + 2.0 * px * px * e) / v.projected_area;
        let err = (c.visible_area() / c.view.projected_area - v.g1().unwrap()).abs();
        assert!(
            err <= bound,
            "seed {seed}: |ΔG1| {err:.2e} > {bound:.2e} ({g:?}, {b:?}, {d:?})"
        );
        assert!(err < 0.02, "seed {seed}: |ΔG1| {err:.2e} at 512²");
    }
}

#[test]
fn sweeps_are_bit_identical_from_run_to_run() {
    let d = tempfile::tempdir().unwrap();
    let mut outs = vec![];
    for k in 0..2 {
        let out = d.path().join(format!("run{k}"));
        let o = std::process::Command::new(env!("CARGO_BIN_EXE_facetvis"))
            .args([
                "sweep",
                "gaussian:n=12,seed=4",
                "--theta",
                "0:80:40",
                "--phi",
                "0,60",
                "--method",
                "both",
                "--resolution",
                "300",
                "--out",
                out.to_str().unwrap(),
            ])
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let mut rd = csv::Reader::from_path(out.join("sweep.csv")).unwrap();
        let rows: Vec<facetvis::study::sweep::SweepRow> =
            rd.deserialize().map(|r| r.unwrap()).collect();
        outs.push(
            rows.into_iter()
                .map(|r| facetvis::study::sweep::SweepRow { seconds: 0.0, ..r })
                .collect::<Vec<_>>(),
        );
    }
    assert_eq!(outs[0], outs[1], "every value but the timings is identical");
    // The plot is drawn from the values alone.
    assert_eq!(
        std::fs::read(d.path().join("run0/sweep.png")).unwrap(),
        std::fs::read(d.path().join("run1/sweep.png")).unwrap()
    );
}
