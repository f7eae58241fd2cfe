//! The instruments' own formats (Digital Surf SUR, Sensofar PLU, Wyko OPD, Zygo MetroPro,
//! Alicona AL3D, ISO 25178-71 SDF, TrueMap TMD, FRT MicroProf, Digital Surf Mountains MNT), read from `../shared/scans/formats/`: each reader against a decoding by hand
//! of the same file from its documented layout (a few header fields and heights, without the
//! reader) and against values checked once against SurfaceTopography; both methods on every
//! file; the export round trip; format detection.

mod common;

use common::{gpu, scan};
use facetvis::direction::Direction;
use facetvis::raster::Rasterizer;
use facetvis::surface::height_grid::HeightGrid;
use facetvis::surface::spec::{load, parse_file, LoadOptions};
use facetvis::surface::Surface;
use facetvis_oracle::{visible_areas, Boundary};

/// What a file holds, as its header and points say: grid, spacing (m), missing points, and
/// the heights (m) at (0, 0) and (nx − 1, ny − 1) and the extremes of the measured ones.
/// Checked once against SurfaceTopography 1.25 (same grid, spacing and missing points;
/// heights within 2e-16 relative, the rounding of its unit conversion).
struct Expected {
    file: &'static str,
    nx: usize,
    ny: usize,
    dx: f64,
    dy: f64,
    missing: usize,
    first: f64,
    last: f64,
    min: f64,
    max: f64,
}

const FILES: [Expected; 9] = [
    Expected {
        file: "sur-2.sur",
        nx: 563,
        ny: 484,
        dx: 3.4840002190321683e-06,
        dy: 3.4840002190321683e-06,
        missing: 117,
        first: 1.014770011858701e-05,
        last: f64::NAN,
        min: 8.9120001041465e-06,
        max: 1.038800012139518e-05,
    },
    Expected {
        file: "plu-1.plu",
        nx: 768,
        ny: 576,
        dx: 1.6600000858306884e-06,
        dy: 1.6600000858306884e-06,
        missing: 0,
        first: -0.0001112265625,
        last: -0.00010121484375,
        min: -0.00011123046875,
        max: -0.00010121484375,
    },
    Expected {
        file: "opd-1.opd",
        nx: 640,
        ny: 480,
        dx: 1.9673303177114576e-07,
        dy: 1.9673303177114576e-07,
        missing: 116,
        first: -2.6550621614908414e-07,
        last: -2.73773812086265e-07,
        min: -3.525569773640418e-07,
        max: -2.2340281517711265e-07,
    },
    Expected {
        file: "metropro-1.dat",
        nx: 640,
        ny: 480,
        dx: 1.0982520279867458e-06,
        dy: 1.0982520279867458e-06,
        missing: 0,
        first: 5.05753145602552e-05,
        last: 5.085188667204241e-05,
        min: 5.010827568297134e-05,
        max: 5.147133201226055e-05,
    },
    Expected {
        file: "al3d-1.al3d",
        nx: 200,
        ny: 296,
        dx: 4.38027e-07,
        dy: 4.38027e-07,
        missing: 0,
        first: 0.07635815441608429,
        last: 0.07632320374250412,
        min: 0.07632320374250412,
        max: 0.07635815441608429,
    },
    // The standard's own example (ISO 25178-71, S2 Softgauges): ASCII, 7 × 4, Zscale 1 µm.
    Expected {
        file: "sdf-1.sdf",
        nx: 7,
        ny: 4,
        dx: 1e-6,
        dy: 1e-6,
        missing: 0,
        first: 1.0 * 1e-6,
        last: 0.97986 * 1e-6,
        min: 0.94907 * 1e-6,
        max: 1.0 * 1e-6,
    },
    Expected {
        file: "tmd-1.tmd",
        nx: 300,
        ny: 300,
        dx: 6.318866729736329e-05,
        dy: 6.318866729736329e-05,
        missing: 0,
        first: 0.00022351792454719543,
        last: 0.0002305408865213394,
        min: 0.0,
        max: 0.0003509870171546936,
    },
    Expected {
        file: "frt-1.frt",
        nx: 500,
        ny: 500,
        dx: 2.4e-05,
        dy: 2.4e-05,
        missing: 76456,
        first: f64::NAN,
        last: 0.0,
        min: 0.0,
        max: 0.0003052143925290689,
    },
    Expected {
        file: "mnt-1.mnt",
        nx: 960,
        ny: 600,
        dx: 1.853393117831074e-06,
        dy: 1.8545542570951586e-06,
        missing: 0,
        first: -3.1733000000000006e-09,
        last: -4.0854900000000005e-08,
        min: -1.2629352000000002e-06,
        max: 9.608235e-07,
    },
];

fn path(file: &str) -> String {
    scan(&format!("formats/{file}"))
        .to_str()
        .unwrap()
        .to_string()
}

fn bytes(file: &str) -> Vec<u8> {
    std::fs::read(path(file)).unwrap()
}

fn read(file: &str) -> Surface {
    load(Some(&path(file)), &LoadOptions::default()).unwrap()
}

fn grid(s: &Surface) -> &HeightGrid {
    &s.grid.as_ref().expect("a grid file").grid
}

/// The same f64, NaN equal to NaN.
fn same(a: f64, b: f64) -> bool {
    a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan())
}

fn le_u16(b: &[u8], at: usize) -> u16 {
    u16::from_le_bytes([b[at], b[at + 1]])
}

fn le_u32(b: &[u8], at: usize) -> u32 {
    u32::from_le_bytes(b[at..at + 4].try_into().unwrap())
}

fn le_f32(b: &[u8], at: usize) -> f32 {
    f32::from_le_bytes(b[at..at + 4].try_into().unwrap())
}

fn be_u32(b: &[u8], at: usize) -> u32 {
    u32::from_be_bytes(b[at..at + 4].try_into().unwrap())
}

fn be_f32(b: &[u8], at: usize) -> f32 {
    f32::from_be_bytes(b[at..at + 4].try_into().unwrap())
}

/// The file decoded by hand from its documented layout, without the reader: (nx, ny), dx,
/// and the heights at (0, 0) and (nx − 1, ny − 1).
fn by_hand(file: &str) -> ((usize, usize), f64, f64, f64) {
    let b = bytes(file);
    match file {
        // SUR: the 512-byte header, then comment and private zones, then i32 counts, x
        // fastest; mm units; a count of zmin − 2 is not measured.
        "sur-2.sur" => {
            assert_eq!(&b[..12], b"DIGITAL SURF");
            assert_eq!(le_u16(&b, 98), 32, "32-bit points");
            assert_eq!(&b[212..214], b"mm");
            let (nx, ny) = (le_u32(&b, 108) as usize, le_u32(&b, 112) as usize);
            let at = 512 + le_u16(&b, 334) as usize + le_u16(&b, 336) as usize;
            let zmin = le_u32(&b, 100) as i32;
            let scale = le_f32(&b, 128) as f64 * 1e-3;
            let h = |k: usize| {
                let v = le_u32(&b, at + 4 * k) as i32;
                if v == zmin - 2 {
                    f64::NAN
                } else {
                    v as f64 * scale
                }
            };
            let dx = le_f32(&b, 120) as f64 * 1e-3;
            ((nx, ny), dx, h(0), h(nx * ny - 1))
        }
        // PLU: the first layer's rows and columns at 500, then f32 µm, x fastest.
        "plu-1.plu" => {
            let (ny, nx) = (le_u32(&b, 500) as usize, le_u32(&b, 504) as usize);
            let h = |k: usize| le_f32(&b, 508 + 4 * k) as f64 * 1e-6;
            (
                (nx, ny),
                le_f32(&b, 404) as f64 * 1e-6,
                h(0),
                h(nx * ny - 1),
            )
        }
        // OPD: the directory's blocks in order after it; the 'Raw' array is y fastest from
        // the top row, in waves of 'Wavelength' nm; 'Pixel_size' in mm.
        "opd-1.opd" => {
            let mut at = 2 + le_u32(&b, 20) as usize;
            let (mut wavelength, mut pixel, mut raw) = (0.0, 0.0, 0);
            for k in 1..le_u32(&b, 20) as usize / 24 {
                let e = 2 + 24 * k;
                let name = String::from_utf8_lossy(&b[e..e + 16]);
                let name = name.trim_end_matches('\0');
                let len = le_u32(&b, e + 18) as usize;
                match name {
                    "Wavelength" => wavelength = le_f32(&b, at) as f64,
                    "Pixel_size" => pixel = le_f32(&b, at) as f64,
                    "Raw" => raw = at,
                    _ => {}
                }
                at += len;
            }
            let (nx, ny) = (le_u16(&b, raw) as usize, le_u16(&b, raw + 2) as usize);
            assert_eq!(le_u16(&b, raw + 4), 4, "f32 points");
            let h = |i: usize, j: usize| {
                let v = le_f32(&b, raw + 6 + 4 * (i * ny + (ny - 1 - j)));
                v as f64 * (wavelength * 1e-9 / 1.0)
            };
            ((nx, ny), pixel * 1e-3, h(0, 0), h(nx - 1, ny - 1))
        }
        // MetroPro: big-endian; the phase after the 834-byte header and the intensity.
        "metropro-1.dat" => {
            let (w, h) = (
                u16::from_be_bytes([b[68], b[69]]) as usize,
                u16::from_be_bytes([b[70], b[71]]) as usize,
            );
            let at = be_u32(&b, 6) as usize + be_u32(&b, 60) as usize;
            assert_eq!(
                u16::from_be_bytes([b[218], b[219]]),
                1,
                "32768 counts a wave"
            );
            let f = |k| be_f32(&b, k) as f64;
            let scale = 1.0 * (f(164) * f(176) * f(168) / 32768.0);
            let z = |k: usize| be_u32(&b, at + 4 * k) as i32 as f64 * scale;
            ((w, h), f(184), z(0), z(w * h - 1))
        }
        // AL3D: 52-byte tags after the 17-byte magic; rows padded to 8 bytes.
        "al3d-1.al3d" => {
            let tag = |key: &str| -> String {
                (0..19)
                    .map(|k| 17 + 52 * k)
                    .find(|&o| b[o..o + 20].split(|&c| c == 0).next() == Some(key.as_bytes()))
                    .map(|o| {
                        let v = b[o + 20..o + 50].split(|&c| c == 0).next().unwrap();
                        String::from_utf8(v.to_vec()).unwrap()
                    })
                    .unwrap()
            };
            let (nx, ny): (usize, usize) =
                (tag("Cols").parse().unwrap(), tag("Rows").parse().unwrap());
            let at: usize = tag("DepthImageOffset").parse().unwrap();
            let row = (nx * 4).div_ceil(8) * 8;
            let h = |i: usize, j: usize| le_f32(&b, at + j * row + 4 * i) as f64;
            let dx: f64 = tag("PixelSizeXMeter").parse().unwrap();
            ((nx, ny), dx, h(0, 0), h(nx - 1, ny - 1))
        }
        // SDF (ASCII): `Key = value` lines up to a `*` line, then the points as text, x
        // fastest, each times Zscale.
        "sdf-1.sdf" => {
            let text = String::from_utf8(b).unwrap();
            assert!(text.starts_with("aISO-1.0"));
            let (head, rest) = text.split_once("\n*").unwrap();
            let value = |key: &str| -> String {
                let line = head.lines().find(|l| l.starts_with(key)).unwrap();
                line.split('=').nth(1).unwrap().trim().to_string()
            };
            let (nx, ny): (usize, usize) = (
                value("NumPoints").parse().unwrap(),
                value("NumProfiles").parse().unwrap(),
            );
            let z: f64 = value("Zscale").parse().unwrap();
            let points: Vec<f64> = rest
                .split('*')
                .next()
                .unwrap()
                .split_whitespace()
                .map(|t| t.parse::<f64>().unwrap() * z)
                .collect();
            assert_eq!(points.len(), nx * ny);
            let dx: f64 = value("Xscale").parse().unwrap();
            ((nx, ny), dx, points[0], points[nx * ny - 1])
        }
        // TMD: the 32-byte magic line, a 24-byte comment, u32 nx and ny, f32 lengths (mm),
        // then f32 heights (mm) from byte 80, x fastest; the spacing is length / points.
        "tmd-1.tmd" => {
            assert!(b.starts_with(b"Binary TrueMap Data File v2.0\r\n\0"));
            let (nx, ny) = (le_u32(&b, 56) as usize, le_u32(&b, 60) as usize);
            assert_eq!(b.len(), 80 + 4 * nx * ny);
            let h = |k: usize| le_f32(&b, 80 + 4 * k) as f64 * 1e-3;
            let dx = le_f32(&b, 64) as f64 * 1e-3 / nx as f64;
            ((nx, ny), dx, h(0), h(nx * ny - 1))
        }
        // FRT: after the magic, version and a u16 count, blocks of a u16 type and a u32 size;
        // lengths (f64 m) in 0x0067, the height scale (f64) at 4 in 0x006c, and in 0x007d,
        // after 8 bytes, buffers of type, nx, ny, bits (u32) and u16 counts (1: missing).
        "frt-1.frt" => {
            assert!(b.starts_with(b"FRTM_GLIDERV1.00"));
            let mut at = 18;
            let mut block = std::collections::HashMap::new();
            for _ in 0..le_u16(&b, 16) {
                let len = le_u32(&b, at + 2) as usize;
                block.insert(le_u16(&b, at), at + 6);
                at += 6 + len;
            }
            assert_eq!(at, b.len());
            let f64_at = |at: usize| f64::from_le_bytes(b[at..at + 8].try_into().unwrap());
            let buffer = block[&0x007d] + 8;
            assert_eq!(le_u32(&b, buffer), 4, "the first buffer is the topography");
            let (nx, ny) = (
                le_u32(&b, buffer + 4) as usize,
                le_u32(&b, buffer + 8) as usize,
            );
            assert_eq!(le_u32(&b, buffer + 12), 16);
            let scale = f64_at(block[&0x006c] + 4);
            let h = |k: usize| match le_u16(&b, buffer + 16 + 2 * k) {
                1 => f64::NAN,
                c => c as f64 * scale,
            };
            let dx = f64_at(block[&0x0067]) / nx as f64;
            ((nx, ny), dx, h(0), h(nx * ny - 1))
        }
        // MNT: the compound document's ScopedContents stream (opened with cfb). Found by
        // their bytes rather than by walking the entries: the X and Z axes (a u16 tag and a u64
        // size per entry; the name, then the step f64, its unit, the display unit, the ratio,
        // the offset, a u32, then X's points), and the data: a u64 of 4 bytes a point, then
        // blocks of a u64 first point, u32 points, u32 length and zlib i32 counts.
        "mnt-1.mnt" => {
            use std::io::Read;
            let mut doc = cfb::CompoundFile::open(std::io::Cursor::new(&b)).unwrap();
            let mut s = vec![];
            doc.open_stream("ScopedContents")
                .unwrap()
                .read_to_end(&mut s)
                .unwrap();
            let find = |pat: &[u8]| s.windows(pat.len()).position(|w| w == pat).unwrap();
            let f64_at = |at: usize| f64::from_le_bytes(s[at..at + 8].try_into().unwrap());
            let axis = |name: u8| find(&[2, 0, 3, 0, 0, 0, 0, 0, 0, 0, 4, name, 0]) + 13;
            let (x, y, z) = (axis(b'X'), axis(b'Y'), axis(b'Z'));
            // 'µm' and 'nm' as a byte 4 then UTF-16LE.
            assert_eq!(&s[x + 28..x + 33], &[4, 0xb5, 0, b'm', 0]);
            assert_eq!(&s[z + 28..z + 33], &[4, b'n', 0, b'm', 0]);
            let dx = f64_at(x + 10) * 1e-6;
            let step = f64_at(z + 10) * 1e-9;
            let points = |a: usize| le_u32(&s, a + 18 + 15 + 15 + 18 + 18 + 14 + 10) as usize;
            let (nx, ny) = (points(x), points(y));
            let mut at = find(&((4 * nx * ny) as u64).to_le_bytes()) + 8;
            let mut counts = vec![0i32; nx * ny];
            while at + 16 <= s.len() {
                let first = u64::from_le_bytes(s[at..at + 8].try_into().unwrap()) as usize;
                let (n, len) = (le_u32(&s, at + 8) as usize, le_u32(&s, at + 12) as usize);
                if first + n > nx * ny || n == 0 {
                    break;
                }
                let mut raw = vec![];
                flate2::read::ZlibDecoder::new(&s[at + 16..at + 16 + len])
                    .read_to_end(&mut raw)
                    .unwrap();
                for (k, c) in raw.chunks_exact(4).enumerate() {
                    counts[first + k] = i32::from_le_bytes(c.try_into().unwrap());
                }
                at += 16 + len;
            }
            let h = |k: usize| counts[k] as f64 * step;
            ((nx, ny), dx, h(0), h(nx * ny - 1))
        }
        _ => unreachable!(),
    }
}

#[test]
fn every_reader_gives_what_the_file_says() {
    for e in &FILES {
        let s = read(e.file);
        let g = grid(&s);
        assert_eq!((g.nx, g.ny), (e.nx, e.ny), "{}", e.file);
        assert!(
            same(g.dx, e.dx) && same(g.dy, e.dy),
            "{}: {} {}",
            e.file,
            g.dx,
            g.dy
        );
        assert_eq!(g.missing(), e.missing, "{}", e.file);
        let z = |i: usize, j: usize| g.z[j * g.nx + i];
        assert!(same(z(0, 0), e.first), "{}: first {}", e.file, z(0, 0));
        let last = z(e.nx - 1, e.ny - 1);
        assert!(same(last, e.last), "{}: last {last}", e.file);
        let measured = g.z.iter().filter(|v| v.is_finite());
        let (lo, hi) = measured.fold((f64::MAX, f64::MIN), |(a, b), &v| (a.min(v), b.max(v)));
        assert!(same(lo, e.min) && same(hi, e.max), "{}: {lo} {hi}", e.file);
        // The route by hand agrees, bit for bit (a missing last point is NaN there only in
        // SUR, whose marker it decodes).
        let ((nx, ny), dx, first, last_by_hand) = by_hand(e.file);
        assert_eq!((nx, ny), (e.nx, e.ny), "{} by hand", e.file);
        assert!(same(dx, e.dx), "{} by hand: dx {dx}", e.file);
        assert!(same(first, e.first), "{} by hand: {first}", e.file);
        assert!(
            same(last_by_hand, e.last),
            "{} by hand: {last_by_hand}",
            e.file
        );
        // Heights in metres: every scan here spans less than a millimetre of relief.
        assert!(
            hi - lo > 0.0 && hi - lo < 1e-3,
            "{}: relief {}",
            e.file,
            hi - lo
        );
    }
}

#[test]
fn info_reports_the_headers_metadata() {
    let expect = [
        ("sur-2.sur", "Digital Surf SUR", vec!["i32"]),
        (
            "plu-1.plu",
            "Sensofar PLU",
            vec![
                "Sensofar PLu neox",
                "2023-03-10T16:35:59",
                "objective code 14",
            ],
        ),
        (
            "opd-1.opd",
            "Wyko OPD",
            vec![
                "2015-07-07T16:19:48",
                "50.322× objective",
                "UNCD PSI 50x 1x collected 070815.OPD",
            ],
        ),
        (
            "metropro-1.dat",
            "Zygo MetroPro DAT",
            vec!["Zygo, serial 59407", "2011-07-23T16:49:36Z", "20X  Mirau"],
        ),
        (
            "al3d-1.al3d",
            "Alicona AL3D",
            vec!["Alicona Imaging (MeasureSuite 5.3.6)"],
        ),
        (
            "sdf-1.sdf",
            "ISO 25178-71 SDF",
            vec![
                "ISOTC213",
                "2010-01-04T08:53:00",
                "Tom Jones",
                "S2 Softgauges Example",
            ],
        ),
        ("tmd-1.tmd", "TrueMap TMD", vec!["TrueMap v6"]),
        (
            "frt-1.frt",
            "FRT MicroProf",
            vec![
                "FRT MicroProf, sensor SN_1036",
                "2023-03-10T15:57:20Z",
                "u16",
            ],
        ),
        (
            "mnt-1.mnt",
            "Digital Surf Mountains MNT",
            vec!["MountainsMap® Imaging Topography 9.2.0.9994", "A48_10x_P1"],
        ),
    ];
    for (file, format, fields) in expect {
        let o = common::facetvis_ok(&["info", &path(file), "--json"]);
        let j: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        let sc = &j["scan"];
        assert_eq!(sc["format"], format, "{file}");
        let text = sc.to_string();
        for f in fields {
            assert!(text.contains(f), "{file}: no '{f}' in {text}");
        }
    }
}

/// G1 from four directions on every file: exact within its certified bound, and the raster at
/// 1024² within its proven pixel bound (tests/raster.rs) and within 3× the largest error
/// measured on these files.
#[test]
fn both_methods_measure_every_format() {
    // The largest |ΔG1| measured at 1024² over these files and directions: 9.9e-4, on
    // al3d-1.al3d at (80°, −120°) (its 200 × 296 grid is the coarsest); the others stay below
    // 7.2e-4, most below 3e-5. Asserted with a factor 3 of room.
    const MEASURED: f64 = 9.9e-4;
    for e in &FILES {
        let s = read(e.file);
        let mut r = Rasterizer::of_mesh(gpu(), &s, Boundary::None).unwrap();
        for (t, p) in [(0.0, 0.0), (45.0, 30.0), (75.0, 45.0), (80.0, -120.0)] {
            let dir = Direction::new(t, p).unwrap();
            let v =
                visible_areas(&s.positions, &s.triangles, dir.omega(), &Boundary::None).unwrap();
            let g = v.g1().unwrap();
            let bound = v.error_bound / v.projected_area;
            assert!(bound < 1e-9, "{}: bound {bound:e}", e.file);
            if t == 0.0 {
                assert!((g - 1.0).abs() <= bound, "{}: G1(0) = {g}", e.file);
            }
            let c = r.count(dir.omega(), 1024).unwrap();
            let px = c.view.grid.pixel_side();
            let l: f64 = v.visible_boundary.iter().sum();
            let k: f64 = v.visible_edges.iter().map(|&k| k as f64).sum();
            // The proven bound (tests/raster.rs). On these hundreds of thousands of facets it
            // exceeds 1 (it sums every facet's visible boundary), so the binding check is the
            // measured one after it.
            let pixel_bound = (px * l + 2.0 * px * px * k) / v.projected_area;
            let gr = c.visible_area() / c.view.projected_area;
            let err = (gr - g).abs();
            assert!(
                err <= pixel_bound,
                "{} θ={t} φ={p}: raster {gr} exact {g}, bound {pixel_bound:e}",
                e.file
            );
            assert!(
                err <= 3.0 * MEASURED,
                "{} θ={t} φ={p}: |ΔG1| = {err:e}",
                e.file
            );
        }
    }
}

/// Each file → export → X3P → read: the same heights bit for bit, the same missing points,
/// and the header's metadata kept.
#[test]
fn export_to_x3p_keeps_heights_missing_points_and_metadata() {
    let d = tempfile::tempdir().unwrap();
    for e in &FILES {
        let out = d.path().join(format!("{}.x3p", e.file));
        let out = out.to_str().unwrap();
        common::facetvis_ok(&["export", &path(e.file), "--out", out]);
        let (a, b) = (
            read(e.file),
            load(Some(out), &LoadOptions::default()).unwrap(),
        );
        let (ga, gb) = (grid(&a), grid(&b));
        assert_eq!((ga.nx, ga.ny), (gb.nx, gb.ny), "{}", e.file);
        assert!(same(ga.dx, gb.dx) && same(ga.dy, gb.dy), "{}", e.file);
        assert!(
            ga.z.iter().zip(&gb.z).all(|(x, y)| same(*x, *y)),
            "{}: heights differ after the round trip",
            e.file
        );
        assert_eq!(gb.missing(), e.missing, "{}", e.file);
        assert_eq!(a.positions, b.positions, "{}", e.file);
        let (ia, ib) = (
            a.grid.as_ref().unwrap().scan.clone().unwrap(),
            b.grid.as_ref().unwrap().scan.clone().unwrap(),
        );
        assert_eq!(ib.format, "X3P");
        assert_eq!(ia.date, ib.date, "{}", e.file);
        assert_eq!(ia.instrument, ib.instrument, "{}", e.file);
        assert_eq!(ia.probing_system, ib.probing_system, "{}", e.file);
        assert_eq!(ia.offset, ib.offset, "{}", e.file);
        let comment = ib.comment.unwrap();
        assert!(
            comment.contains("exported by facetvis"),
            "{}: {comment}",
            e.file
        );
        if let Some(c) = ia.comment {
            assert!(comment.starts_with(&c), "{}: {comment}", e.file);
        }
    }
}

/// By content, whatever the name says where it names nothing; refused with both named where
/// extension and content disagree, or where a format with a magic lacks it.
#[test]
fn formats_are_told_by_magic_and_a_disagreeing_extension_is_refused() {
    let opts = LoadOptions::default();
    for e in &FILES {
        let b = bytes(e.file);
        if e.file.ends_with(".plu") {
            // PLU has no magic: its extension decides.
            let err = parse_file("scan.bin", &b, &opts).unwrap_err().to_string();
            assert!(err.contains("OBJ"), "{err}");
            assert!(parse_file("SCAN.APX", &b, &opts).is_ok());
            continue;
        }
        let s = parse_file("no-extension", &b, &opts).unwrap();
        assert_eq!(grid(&s).nx, e.nx, "{}", e.file);
        let err = parse_file("scan.x3p", &b, &opts).unwrap_err().to_string();
        assert!(
            err.contains("the extension says X3P, but the content is a"),
            "{}: {err}",
            e.file
        );
    }
    let sur = bytes("sur-2.sur");
    let err = parse_file("scan.al3d", &sur, &opts)
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("the extension says Alicona AL3D, but the content is a Digital Surf SUR file"),
        "{err}"
    );
    let err = parse_file("scan.sur", b"v 0 0 0\n", &opts)
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("does not start with its magic (DIGITAL SURF"),
        "{err}"
    );
    let err = parse_file("scan.plu", &sur, &opts).unwrap_err().to_string();
    assert!(
        err.contains("Sensofar PLU, but the content is a Digital Surf SUR"),
        "{err}"
    );
}

/// A SUR object of `nx` × `ny` 16-bit counts built on the real file's header: its units
/// (mm), scale and flags, with `name` and `inversion` set.
fn sur_object(real: &[u8], name: &str, (nx, ny): (usize, usize), inversion: u16) -> Vec<u8> {
    let mut h = real[..512].to_vec();
    let put = |h: &mut Vec<u8>, at: usize, v: &[u8]| h[at..at + v.len()].copy_from_slice(v);
    put(&mut h, 20, &[0; 30]);
    put(&mut h, 20, name.as_bytes());
    put(&mut h, 98, &16u16.to_le_bytes());
    put(&mut h, 108, &(nx as i32).to_le_bytes());
    put(&mut h, 112, &(ny as i32).to_le_bytes());
    put(&mut h, 116, &((nx * ny) as u32).to_le_bytes());
    put(&mut h, 290, &inversion.to_le_bytes());
    put(&mut h, 334, &0u16.to_le_bytes());
    put(&mut h, 336, &0u16.to_le_bytes());
    for k in 0..nx * ny {
        h.extend_from_slice(&(100 * k as i16 + 7).to_le_bytes());
    }
    h
}

/// SUR's variants: 16-bit counts; an inverted file turned back (heights negated, x mirrored
/// for flag 2); several objects, the first read and the others named in a warning;
/// Macintosh byte order refused.
#[test]
fn sur_variants_are_read_or_refused_by_name() {
    let real = bytes("sur-2.sur");
    let scale = le_f32(&real, 128) as f64 * 1e-3;
    let mut two = sur_object(&real, "Topography", (3, 2), 0);
    two[14..16].copy_from_slice(&2u16.to_le_bytes());
    two.extend(sur_object(&real, "Intensity", (3, 2), 0));
    let s = facetvis::surface::sur::read_sur("two.sur", &two).unwrap();
    let want: Vec<f64> = (0..6).map(|k| (100 * k + 7) as f64 * scale).collect();
    assert!(
        s.grid.z.iter().zip(&want).all(|(a, b)| same(*a, *b)),
        "{:?}",
        s.grid.z
    );
    assert_eq!(s.info.data_type, "i16");
    assert_eq!(
        s.info.notes,
        ["the file holds 2 objects; the first ('Topography') is read, not 'Intensity'"]
    );
    // Through the CLI the note is a one-line warning, and the run carries on.
    let d = tempfile::tempdir().unwrap();
    let f = d.path().join("two.sur");
    std::fs::write(&f, &two).unwrap();
    let o = common::facetvis_ok(&["info", f.to_str().unwrap()]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("warning") && err.contains("not 'Intensity'"),
        "{err}"
    );
    // Inverted: z negated, and x mirrored (flag 2) or y mirrored (flag 3).
    for (flag, order) in [(2, [2, 1, 0, 5, 4, 3]), (3, [3, 4, 5, 0, 1, 2])] {
        let file = sur_object(&real, "inverted", (3, 2), flag);
        let s = facetvis::surface::sur::read_sur("inverted.sur", &file).unwrap();
        let want: Vec<f64> = order
            .iter()
            .map(|&k| -((100 * k + 7) as f64 * scale))
            .collect();
        assert!(
            s.grid.z.iter().zip(&want).all(|(a, b)| same(*a, *b)),
            "flag {flag}: {:?}",
            s.grid.z
        );
    }
    let mut mac = real.clone();
    mac[12..14].copy_from_slice(&257u16.to_le_bytes());
    let err = facetvis::surface::sur::read_sur("mac.sur", &mac)
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("format 257 (Macintosh byte order) is not read"),
        "{err}"
    );
}

/// PLU with several layers: the first read, the others named in a warning.
#[test]
fn a_plu_file_of_several_layers_reads_the_first() {
    let mut b = bytes("plu-1.plu");
    b[489] = 2;
    let s = facetvis::surface::plu::read_plu("two.plu", &b).unwrap();
    assert_eq!(s.info.notes, ["the file holds 2 layers; the first is read"]);
    assert_eq!((s.grid.nx, s.grid.ny), (768, 576));
}

/// An FRT file of `version` from `blocks` (type, bytes), block sizes u32 (1.00) or u64 (1.01).
fn frt_file(version: &str, blocks: &[(u16, Vec<u8>)]) -> Vec<u8> {
    let mut b = format!("FRTM_GLIDERV{version}").into_bytes();
    b.extend((blocks.len() as u16).to_le_bytes());
    for (kind, bytes) in blocks {
        b.extend(kind.to_le_bytes());
        if version == "1.00" {
            b.extend((bytes.len() as u32).to_le_bytes());
        } else {
            b.extend((bytes.len() as u64).to_le_bytes());
        }
        b.extend(bytes);
    }
    b
}

/// Little-endian bytes of u32s, f64s and i32s, in that order, for the blocks above.
fn le(u: &[u32], d: &[f64], i: &[i32]) -> Vec<u8> {
    let mut b: Vec<u8> = u.iter().flat_map(|v| v.to_le_bytes()).collect();
    b.extend(d.iter().flat_map(|v| v.to_le_bytes()));
    b.extend(i.iter().flat_map(|v| v.to_le_bytes()));
    b
}

/// FRT's variants: 32-bit counts in block 0x000b alone, with 32-bit (1.00) and 64-bit (1.01)
/// block sizes; buffers whose topography is not the first, the others named; refused by name:
/// no topography, another version, a block past the end.
#[test]
fn frt_variants_are_read_or_refused_by_name() {
    use facetvis::surface::frt::read_frt;
    let counts = [7, -3, 1, 20, 0, 65536];
    let scale = 2.5e-9;
    let want: Vec<f64> = counts
        .iter()
        .map(|&c| if c == 1 { f64::NAN } else { c as f64 * scale })
        .collect();
    let head = |bits: u32| {
        vec![
            (0x0066, le(&[3, 2, bits], &[], &[])),
            (0x0067, le(&[], &[3e-6, 4e-6, 1e-3, 2e-3, 1.0], &[])),
            (0x006c, le(&[5], &[scale], &[])),
        ]
    };
    for version in ["1.00", "1.01"] {
        let mut blocks = head(32);
        blocks.push((0x000b, le(&[], &[], &counts)));
        let s = read_frt("single.frt", &frt_file(version, &blocks)).unwrap();
        assert!(
            s.grid.z.iter().zip(&want).all(|(a, b)| same(*a, *b)),
            "{version}: {:?}",
            s.grid.z
        );
        assert_eq!((s.grid.dx, s.grid.dy), (1e-6, 2e-6));
        assert_eq!(s.grid.missing(), 1);
        assert_eq!(s.info.data_type, "i32");
        assert_eq!(s.info.offset, [1e-3, 2e-3, 0.0]);
        assert!(s.info.notes.is_empty());
    }
    // Buffers: an intensity image, then the bottom sensor's topography (counter 2, filtered).
    let mut images = vec![0u8; 8];
    images.extend(le(&[0x0000_0002, 3, 2, 16], &[], &[]));
    images.extend([9u8; 12]);
    images.extend(le(&[0x1100_0024, 3, 2, 32], &[], &counts));
    let mut blocks = head(16);
    blocks.push((0x007d, images.clone()));
    let s = read_frt("buffers.frt", &frt_file("1.00", &blocks)).unwrap();
    assert!(s.grid.z.iter().zip(&want).all(|(a, b)| same(*a, *b)));
    assert_eq!(
        s.info.notes,
        ["also holds Intensity (top sensor) 1, not read"]
    );
    // Refusals.
    let mut blocks = head(16);
    blocks.push((0x007d, images[..8 + 16 + 12].to_vec()));
    let cases = [
        (
            frt_file("1.00", &blocks),
            "no topography: the file holds Intensity (top sensor) 1",
        ),
        (
            frt_file("2.00", &head(16)),
            "FRT version '2.00': only versions 1.00 and 1.01 are read",
        ),
        (
            frt_file("1.00", &head(16))[..60].to_vec(),
            "truncated: block 2 of 3 (type 0x0067, 40 bytes) would end at byte 82",
        ),
        (
            frt_file("1.00", &head(16)),
            "no topography: the file holds no image",
        ),
    ];
    for (file, problem) in cases {
        let err = read_frt("bad.frt", &file).unwrap_err().to_string();
        assert!(err.contains(problem), "{err}");
    }
}

/// A Mountains entry: u16 tag, u64 size, bytes.
fn mnt_entry(tag: u16, data: &[u8]) -> Vec<u8> {
    let mut b = tag.to_le_bytes().to_vec();
    b.extend((data.len() as u64).to_le_bytes());
    b.extend(data);
    b
}

/// Mountains text: a byte 4, then UTF-16LE.
fn mnt_text(s: &str) -> Vec<u8> {
    let mut b = vec![4];
    b.extend(s.encode_utf16().flat_map(|u| u.to_le_bytes()));
    b
}

/// A Mountains object of `kind` with `fields` (a head 0x0001 holding the type, then 0x0002).
fn mnt_object(kind: u32, fields: &[u8]) -> Vec<u8> {
    let head = mnt_entry(1, &kind.to_le_bytes());
    [mnt_entry(1, &head), mnt_entry(2, fields)].concat()
}

/// A Mountains axis: id, name, step in `unit`, offset in mm, then the points or count range.
fn mnt_axis(id: u32, name: &str, step: f64, unit: &str, tail: &[i32]) -> Vec<u8> {
    let mut b = [
        mnt_entry(1, &id.to_le_bytes()),
        mnt_entry(2, &mnt_text(name)),
        mnt_entry(1, &step.to_le_bytes()),
        mnt_entry(2, &mnt_text(unit)),
        mnt_entry(3, &mnt_text("mm")),
        mnt_entry(4, &1000f64.to_le_bytes()),
        mnt_entry(5, &2f64.to_le_bytes()),
        mnt_entry(6, &1u32.to_le_bytes()),
    ]
    .concat();
    for (k, v) in tail.iter().enumerate() {
        b.extend(mnt_entry(k as u16 + 1, &v.to_le_bytes()));
    }
    b
}

/// A 3 × 2 Mountains surface named `name` of `counts` (in two zlib blocks, the second
/// first), Z step 0.5 nm and count range `range`, with `layers` data objects.
fn mnt_surface(name: &str, counts: &[i32; 6], range: [i32; 2], layers: usize) -> Vec<u8> {
    use std::io::Write;
    let mut blocks = (24u64).to_le_bytes().to_vec();
    for first in [3usize, 0] {
        let mut z = flate2::write::ZlibEncoder::new(vec![], flate2::Compression::default());
        for c in &counts[first..first + 3] {
            z.write_all(&c.to_le_bytes()).unwrap();
        }
        let z = z.finish().unwrap();
        blocks.extend((first as u64).to_le_bytes());
        blocks.extend(3u32.to_le_bytes());
        blocks.extend((z.len() as u32).to_le_bytes());
        blocks.extend(z);
    }
    let data = mnt_object(
        9049,
        &[mnt_entry(1, &6u32.to_le_bytes()), mnt_entry(2, &blocks)].concat(),
    );
    let mut fields = mnt_entry(1, &mnt_text(name));
    fields.extend(mnt_entry(1, &mnt_axis(1, "X", 2.0, "µm", &[3, 0, 2])));
    fields.extend(mnt_entry(2, &mnt_axis(2, "Y", 3.0, "µm", &[2, 0, 1])));
    for _ in 0..layers {
        fields.extend(mnt_entry(1, &data));
    }
    fields.extend(mnt_entry(2, &mnt_axis(3, "Z", 0.5, "nm", &range)));
    mnt_object(9062, &fields)
}

/// A Mountains document's ScopedContents of one studiable per surface (a 0xFFFF marker
/// before each object's fields, as the software writes them).
fn mnt_contents(surfaces: &[Vec<u8>]) -> Vec<u8> {
    let mut list = vec![];
    for s in surfaces {
        let fields = [mnt_entry(0xffff, &[])[..10].to_vec(), mnt_entry(1, s)].concat();
        let o = mnt_object(9012, &fields);
        list.extend((o.len() as u64 + 10).to_le_bytes());
        list.extend(mnt_entry(1, &o));
    }
    let store = [mnt_entry(1, &[0x27]), mnt_entry(2, &mnt_entry(1, &list))].concat();
    let doc = mnt_entry(1, &mnt_entry(0x02bd, &store));
    let body = [mnt_entry(3, &[1]), doc].concat();
    [(body.len() as u64).to_le_bytes().to_vec(), body].concat()
}

/// MNT's variants, on documents built from the layout in a real document's container: blocks
/// in any order; a second surface named in a warning; refused by name: a count outside the Z
/// axis's range (an unknown missing-point marker), several layers, no surface.
#[test]
fn mnt_variants_are_read_or_refused_by_name() {
    use facetvis::surface::mnt::read_mnt;
    let real = bytes("mnt-1.mnt");
    let counts = [5, -7, 0, 11, 2, -3];
    let doc = |surfaces: &[Vec<u8>]| common::mnt::with_contents(&real, &mnt_contents(surfaces));
    let s = read_mnt(
        "two.mnt",
        &doc(&[
            mnt_surface("first", &counts, [-7, 11], 1),
            mnt_surface("second", &counts, [-7, 11], 1),
        ]),
    )
    .unwrap();
    let want: Vec<f64> = counts.iter().map(|&c| c as f64 * (0.5 * 1e-9)).collect();
    assert!(
        s.grid.z.iter().zip(&want).all(|(a, b)| same(*a, *b)),
        "{:?}",
        s.grid.z
    );
    assert_eq!((s.grid.nx, s.grid.ny), (3, 2));
    assert!(same(s.grid.dx, 2.0 * 1e-6) && same(s.grid.dy, 3.0 * 1e-6));
    assert_eq!(s.info.offset, [2e-3, 2e-3, 2e-3]);
    assert_eq!(s.info.comment.as_deref(), Some("first"));
    assert_eq!(s.info.notes, ["also holds the surface 'second', not read"]);
    let cases = [
        (
            doc(&[mnt_surface("s", &counts, [-7, 10], 1)]),
            "count 11 outside the Z axis's range [-7, 10]: a marker for missing points this reader does not know",
        ),
        (
            doc(&[mnt_surface("s", &counts, [-7, 11], 2)]),
            "the surface holds 2 data objects (layers): only single-layer surfaces are read",
        ),
        (
            doc(&[]),
            "no surface: the document's studiables hold no surface object",
        ),
    ];
    for (file, problem) in cases {
        let err = read_mnt("bad.mnt", &file).unwrap_err().to_string();
        assert!(err.contains(problem), "{err}");
    }
}
