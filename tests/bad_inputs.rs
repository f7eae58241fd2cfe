//! One test per row of the README's bad-input table: a one-line error naming the input and the
//! problem with exit code 2 (or the documented warning), never a panic, never a partial output.

mod common;

use std::path::Path;
use std::process::{Command, Output};

fn run(args: &[&str], env: &[(&str, &str)]) -> Output {
    let mut c = Command::new(env!("CARGO_BIN_EXE_facetvis"));
    c.args(args);
    for (k, v) in env {
        c.env(k, v);
    }
    c.output().unwrap()
}

/// A one-line error naming `input` and containing `problem`, exit code 2, no output, no panic.
fn assert_bad_env(args: &[&str], env: &[(&str, &str)], input: &str, problem: &str) {
    let o = run(args, env);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
    assert!(o.stdout.is_empty(), "{args:?} printed output");
    let lines: Vec<&str> = err.lines().collect();
    assert_eq!(lines.len(), 1, "{args:?}: {err}");
    assert!(
        lines[0].starts_with("facetvis: error: ")
            && lines[0].contains(input)
            && lines[0].contains(problem),
        "{args:?}: {err}"
    );
}

fn assert_bad(args: &[&str], input: &str, problem: &str) {
    assert_bad_env(args, &[], input, problem);
}

fn file(dir: &Path, name: &str, bytes: &[u8]) -> String {
    let p = dir.join(name);
    std::fs::write(&p, bytes).unwrap();
    p.to_str().unwrap().to_string()
}

fn no_files_left(dir: &Path) {
    if dir.exists() {
        let left: Vec<_> = std::fs::read_dir(dir)
            .unwrap()
            .flatten()
            .map(|e| e.file_name())
            .collect();
        assert!(left.is_empty(), "partial output left in {dir:?}: {left:?}");
    }
}

#[test]
fn missing_file() {
    assert_bad(
        &["info", "/no/such/mesh.obj"],
        "/no/such/mesh.obj",
        "no such file",
    );
}

#[test]
fn a_directory_instead_of_a_file() {
    let d = tempfile::tempdir().unwrap();
    let p = d.path().to_str().unwrap();
    assert_bad(&["info", p], p, "is a directory");
}

#[test]
fn empty_file() {
    let d = tempfile::tempdir().unwrap();
    let p = file(d.path(), "empty.obj", b"");
    assert_bad(&["info", &p], &p, "empty");
}

#[test]
fn garbage_bytes() {
    let d = tempfile::tempdir().unwrap();
    let p = file(
        d.path(),
        "garbage.obj",
        &[0xff, 0xfe, 0x00, 0x9c, 0x42, 0x13, 0x37, 0x0a, 0xff],
    );
    assert_bad(&["info", &p], &p, "not a readable OBJ");
    let t = file(d.path(), "text.obj", b"hello world\nthis is not a mesh\n");
    assert_bad(&["info", &t], &t, "no faces");
    // Named as no format, and no OBJ text: no reader recognises it, and every format is named.
    let bin = file(
        d.path(),
        "garbage.bin",
        &[0xff, 0xfe, 0x00, 0x9c, 0x42, 0x13, 0x37, 0x0a, 0xff],
    );
    assert_bad(
        &["info", &bin],
        &bin,
        "no reader recognises this file; facetvis reads X3P, Digital Surf SUR, Sensofar PLU, \
         Wyko OPD, Zygo MetroPro DAT, Alicona AL3D, ISO 25178-71 SDF, TrueMap TMD, FRT \
         MicroProf, Digital Surf Mountains MNT, PNG or TIFF heightmap, OBJ",
    );
    let png = file(d.path(), "bad.png", b"\x89PNG\r\n\x1a\nnot really");
    assert_bad(&["info", &png], &png, "heightmap");
    // A .png that is no image at all is still judged as a heightmap, by its name.
    let fake = file(d.path(), "fake.png", b"v 0 0 0\nf 1 1 1\n");
    assert_bad(
        &["info", &fake],
        &fake,
        "not a readable PNG or TIFF heightmap",
    );
    let rgb = d.path().join("rgb.png");
    image::RgbImage::new(3, 3).save(&rgb).unwrap();
    let rgb = rgb.to_str().unwrap().to_string();
    assert_bad(&["info", &rgb], &rgb, "grayscale");
}

#[test]
fn out_of_range_vertex_indices() {
    let d = tempfile::tempdir().unwrap();
    let p = file(d.path(), "oob.obj", b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 7\n");
    assert_bad(&["info", &p], &p, "index out of bounds");
    let neg = file(
        d.path(),
        "neg.obj",
        b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 -9\n",
    );
    assert_bad(&["info", &neg], &neg, "OBJ");
}

#[test]
fn nan_and_infinite_coordinates() {
    let d = tempfile::tempdir().unwrap();
    let nan = file(
        d.path(),
        "nan.obj",
        b"v 0 0 nan\nv 1 0 0\nv 0 1 0\nf 1 2 3\n",
    );
    assert_bad(&["info", &nan], &nan, "NaN or infinite");
    let inf = file(
        d.path(),
        "inf.obj",
        b"v 0 0 0\nv inf 0 0\nv 0 1 0\nf 1 2 3\n",
    );
    assert_bad(&["masking", &inf, "--theta", "10"], &inf, "NaN or infinite");
}

#[test]
fn surfaces_whose_areas_overflow() {
    // Finite coordinates whose products overflow f64: bad input, never an "undefined" G1.
    let spec = "gaussian:alpha=1e300";
    assert_bad(&["masking", spec, "--theta", "10"], spec, "beyond ±1e150");
    let d = tempfile::tempdir().unwrap();
    let big = file(
        d.path(),
        "big.obj",
        b"v 0 0 0\nv 1e200 0 0\nv 0 1 0\nf 1 2 3\n",
    );
    assert_bad(
        &["info", &big],
        &big,
        "vertex 2 has a coordinate beyond ±1e150",
    );
}

#[test]
fn zero_area_and_duplicate_facets_warn_and_carry_on() {
    let d = tempfile::tempdir().unwrap();
    let p = file(
        d.path(),
        "degenerate.obj",
        b"v 0 0 0\nv 1 0 0\nv 0 1 0\nv 2 0 0\nf 1 2 3\nf 2 3 1\nf 1 2 4\n",
    );
    let o = run(&["masking", &p, "--theta", "30", "--json"], &[]);
    assert!(o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("warning")
            && err.contains("1 zero-area facets")
            && err.contains("1 duplicate facets"),
        "{err}"
    );
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    // The twin is hidden by the first: G1 = area / (2 · area).
    assert!((v["g1"].as_f64().unwrap() - 0.5).abs() < 1e-12, "{v}");
}

#[test]
fn interpenetrating_facets() {
    let d = tempfile::tempdir().unwrap();
    let p = file(
        d.path(),
        "cross.obj",
        b"v 0 0 0\nv 2 0 1\nv 0 2 0\nv 0 0 1\nv 2 0 0\nv 0 2 1\nf 1 2 3\nf 4 5 6\n",
    );
    assert_bad(
        &["masking", &p, "--theta", "0"],
        &p,
        "facets 0 and 1 interpenetrate",
    );
}

#[test]
fn theta_outside_the_hemisphere() {
    assert_bad(
        &["masking", "flat:n=2", "--theta", "90"],
        "--theta 90",
        "[0, 90)",
    );
    assert_bad(
        &["masking", "flat:n=2", "--theta", "-5"],
        "--theta -5",
        "[0, 90)",
    );
    assert_bad(
        &[
            "sweep",
            "flat:n=2",
            "--theta",
            "0:95:5",
            "--method",
            "exact",
            "--out",
            "/tmp/facetvis-never",
        ],
        "--theta 90",
        "[0, 90)",
    );
    assert!(!Path::new("/tmp/facetvis-never").exists());
}

#[test]
fn resolution_zero_or_too_large() {
    assert_bad(
        &[
            "masking",
            "flat:n=2",
            "--theta",
            "10",
            "--method",
            "raster",
            "--resolution",
            "0",
        ],
        "--resolution 0",
        "must lie in",
    );
    assert_bad(
        &[
            "masking",
            "flat:n=2",
            "--theta",
            "10",
            "--method",
            "raster",
            "--resolution",
            "200000",
        ],
        "--resolution 200000",
        "must lie in",
    );
}

#[test]
fn unknown_or_malformed_spec_keys() {
    assert_bad(
        &["info", "gaussian:n=16,sigma=2"],
        "gaussian:n=16,sigma=2",
        "unknown key 'sigma'",
    );
    assert_bad(&["info", "flat:n=-3"], "flat:n=-3", "n=-3");
    assert_bad(
        &["info", "vgroove:slope=abc,periods=2"],
        "vgroove:slope=abc,periods=2",
        "slope=abc",
    );
    assert_bad(
        &["info", "vgroove:slope=45"],
        "vgroove:slope=45",
        "missing key 'periods'",
    );
    assert_bad(&["info", "flat:n"], "flat:n", "not key=value");
    assert_bad(&["info", "wobbly:n=3"], "wobbly:n=3", "not a generator");
}

#[test]
fn unwritable_output_folder() {
    let d = tempfile::tempdir().unwrap();
    let blocker = file(d.path(), "file", b"x");
    let out = format!("{blocker}/sub");
    assert_bad(
        &[
            "sweep", "flat:n=2", "--theta", "10", "--method", "exact", "--out", &out,
        ],
        &out,
        "cannot create the output folder",
    );
    let ro = d.path().join("ro");
    std::fs::create_dir(&ro).unwrap();
    use std::os::unix::fs::PermissionsExt;
    std::fs::set_permissions(&ro, std::fs::Permissions::from_mode(0o555)).unwrap();
    // root ignores permission bits; the check only means something for other users.
    if std::fs::write(ro.join("probe"), b"x").is_err() {
        let r = ro.to_str().unwrap();
        assert_bad(
            &[
                "sweep", "flat:n=2", "--theta", "10", "--method", "exact", "--out", r,
            ],
            r,
            "not writable",
        );
    } else {
        std::fs::remove_file(ro.join("probe")).unwrap();
    }
    no_files_left(&ro);
}

#[test]
fn bad_boundary_modes_name_their_flags() {
    assert_bad(
        &[
            "masking",
            "flat:n=2",
            "--theta",
            "10",
            "--window",
            "0.5",
            "--periodic",
        ],
        "--window/--periodic",
        "choose one boundary mode",
    );
    assert_bad(
        &["masking", "flat:n=2", "--theta", "10", "--window", "1.5"],
        "--window 1.5",
        "must lie in (0, 1]",
    );
    assert_bad(
        &[
            "masking",
            "vgroove:slope=30,periods=2,angle=10",
            "--theta",
            "10",
            "--periodic",
        ],
        "--periodic",
        "has no period",
    );
}

#[test]
fn no_vulkan_adapter() {
    let env = [
        ("VK_ICD_FILENAMES", "/nonexistent/icd.json"),
        ("VK_DRIVER_FILES", "/nonexistent/icd.json"),
    ];
    assert_bad_env(
        &["masking", "flat:n=2", "--theta", "10", "--method", "raster"],
        &env,
        "Vulkan",
        "mesa-vulkan-drivers",
    );
    assert_bad(
        &[
            "masking",
            "flat:n=2",
            "--theta",
            "10",
            "--method",
            "raster",
            "--adapter",
            "no-such-gpu",
        ],
        "--adapter no-such-gpu",
        "no such Vulkan adapter",
    );
}

#[test]
fn not_enough_memory() {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("o");
    let o = out.to_str().unwrap();
    let limit = [("FACETVIS_MEMORY_LIMIT", "1000000")];
    assert_bad_env(
        &[
            "masking",
            "gaussian:n=64",
            "--theta",
            "30",
            "--method",
            "exact",
        ],
        &limit,
        "exact method on gaussian:n=64",
        "MiB (estimated)",
    );
    assert_bad_env(
        &[
            "masking",
            "flat:n=2",
            "--theta",
            "30",
            "--method",
            "raster",
            "--resolution",
            "4096",
            "--window",
            "0.9",
        ],
        // A flat square's 4402 × 3812 depth target at θ = 30° (16-bit, counted as drawn) is 34 MB;
        // with a window its cells are drawn as they are (`facetvis::raster::refine`).
        &[("FACETVIS_MEMORY_LIMIT", "20000000")],
        "--resolution 4096",
        "MiB (estimated)",
    );
    assert_bad_env(
        &[
            "sweep",
            "gaussian:n=64",
            "--theta",
            "30",
            "--method",
            "exact",
            "--out",
            o,
        ],
        &limit,
        "exact method",
        "MiB (estimated)",
    );
    // A generator is refused before it generates: 4096² points need about 1 GB.
    assert_bad_env(
        &["info", "gaussian:n=4096"],
        &[("FACETVIS_MEMORY_LIMIT", "100000000")],
        "gaussian:n=4096",
        "MiB (estimated)",
    );
    no_files_left(&out);
}

/// An X3P archive made here: `main.xml` and the point data under `bindata/`.
fn x3p_archive(xml: &str, data: &[u8]) -> Vec<u8> {
    use std::io::Write;
    let mut out = std::io::Cursor::new(Vec::new());
    let mut z = zip::ZipWriter::new(&mut out);
    let o = zip::write::SimpleFileOptions::default();
    z.start_file("main.xml", o).unwrap();
    z.write_all(xml.as_bytes()).unwrap();
    z.start_file("bindata/data.bin", o).unwrap();
    z.write_all(data).unwrap();
    z.finish().unwrap();
    out.into_inner()
}

/// main.xml of a 2 × 2 grid of f64 heights, with `fix` applied to the text.
fn x3p_xml(fix: &[(&str, &str)]) -> String {
    let mut x = "<?xml version=\"1.0\"?><p:ISO5436_2 xmlns:p=\"http://www.opengps.eu/2008/ISO5436_2\"><Record1><FeatureType>SUR</FeatureType><Axes><CX><AxisType>I</AxisType><DataType>D</DataType><Increment>1e-6</Increment><Offset>0</Offset></CX><CY><AxisType>I</AxisType><DataType>D</DataType><Increment>2e-6</Increment></CY><CZ><AxisType>A</AxisType><DataType>D</DataType></CZ></Axes></Record1><Record3><MatrixDimension><SizeX>2</SizeX><SizeY>2</SizeY><SizeZ>1</SizeZ></MatrixDimension><DataLink><PointDataLink>bindata/data.bin</PointDataLink><MD5ChecksumPointData>SUM</MD5ChecksumPointData></DataLink></Record3></p:ISO5436_2>".to_string();
    for (a, b) in fix {
        assert!(x.contains(a), "{a}");
        x = x.replace(a, b);
    }
    x
}

fn heights() -> Vec<u8> {
    [0.0f64, 1e-6, 2e-6, 0.5e-6]
        .iter()
        .flat_map(|v| v.to_le_bytes())
        .collect()
}

/// The MD5 sum of `heights()`, computed once with Python's hashlib.
const HEIGHTS_MD5: &str = "63f7c997848ff402d8a54ea8b42e1129";

#[test]
fn corrupted_or_unsupported_x3p_files() {
    let d = tempfile::tempdir().unwrap();
    let ok = x3p_archive(&x3p_xml(&[("SUM", HEIGHTS_MD5)]), &heights());
    let good = file(d.path(), "good.x3p", &ok);
    let o = run(&["info", &good], &[]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    // A truncated archive.
    let t = file(d.path(), "truncated.x3p", &ok[..ok.len() / 2]);
    assert_bad(&["info", &t], &t, "not a readable X3P (zip) archive");
    // Bad XML.
    let x = file(
        d.path(),
        "xml.x3p",
        &x3p_archive("<p:ISO5436_2><Record1>", &heights()),
    );
    assert_bad(&["info", &x], &x, "not well-formed XML");
    // Point data of the wrong size.
    let w = file(
        d.path(),
        "size.x3p",
        &x3p_archive(&x3p_xml(&[("SUM", HEIGHTS_MD5)]), &heights()[..24]),
    );
    assert_bad(
        &["info", &w],
        &w,
        "holds 24 bytes, but 2 × 2 points of type D need 32",
    );
    // A wrong checksum: both sums named; --no-checksum goes on.
    let bad_sum = "00112233445566778899aabbccddeeff";
    let c = file(
        d.path(),
        "sum.x3p",
        &x3p_archive(&x3p_xml(&[("SUM", bad_sum)]), &heights()),
    );
    assert_bad(
        &["info", &c],
        &c,
        &format!("has MD5 {HEIGHTS_MD5}, main.xml says {bad_sum}"),
    );
    assert!(run(&["info", &c, "--no-checksum"], &[]).status.success());
    // A profile, an absolute x axis, SizeZ 2, no data link, a missing data file.
    for (n, fix, problem) in [
        (
            "prf.x3p",
            ("<FeatureType>SUR", "<FeatureType>PRF"),
            "feature type PRF",
        ),
        (
            "abs.x3p",
            ("<CX><AxisType>I", "<CX><AxisType>A"),
            "x axis is of type 'A'",
        ),
        ("z2.x3p", ("<SizeZ>1", "<SizeZ>2"), "SizeZ is 2"),
        (
            "nolink.x3p",
            ("<PointDataLink>bindata/data.bin</PointDataLink>", ""),
            "no <PointDataLink>",
        ),
        (
            "nofile.x3p",
            ("bindata/data.bin</", "bindata/other.bin</"),
            "bindata/other.bin that main.xml links to is missing",
        ),
    ] {
        let p = file(
            d.path(),
            n,
            &x3p_archive(&x3p_xml(&[fix, ("SUM", HEIGHTS_MD5)]), &heights()),
        );
        assert_bad(&["masking", &p, "--theta", "30"], &p, problem);
    }
}

/// A real file of `../shared/scans/formats/`, with `edit` applied, written as `name`.
fn edited(dir: &Path, file: &str, name: &str, edit: impl FnOnce(&mut Vec<u8>)) -> String {
    let real = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../shared/scans/formats")
        .join(file);
    let mut b = std::fs::read(&real).unwrap();
    edit(&mut b);
    self::file(dir, name, &b)
}

/// The real Mountains document with its ScopedContents stream edited, in a new compound
/// document, written to `name`.
fn mnt_edited(dir: &Path, name: &str, edit: impl FnOnce(&mut Vec<u8>)) -> String {
    let real = std::fs::read(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/scans/formats/mnt-1.mnt"),
    )
    .unwrap();
    let mut c = common::mnt::contents(&real);
    edit(&mut c);
    file(dir, name, &common::mnt::with_contents(&real, &c))
}

fn put(b: &mut [u8], at: usize, v: &[u8]) {
    b[at..at + v.len()].copy_from_slice(v);
}

/// The instruments' formats: truncated, without their magic, with sizes beyond the file, and
/// a variant that is not read, each refused in one line naming the file.
#[test]
fn corrupted_or_unsupported_instrument_files() {
    let d = tempfile::tempdir().unwrap();
    let p = d.path();
    let cases: Vec<(String, &str)> =
        vec![
        // SUR.
        (
            edited(p, "sur-2.sur", "short.sur", |b| b.truncate(300)),
            "truncated: an object's header would end at byte 512, past the file's 300 bytes",
        ),
        (
            edited(p, "sur-2.sur", "magic.sur", |b| put(b, 0, b"DIGITAL SURX")),
            "the extension says Digital Surf SUR, but the content does not start with its magic",
        ),
        (
            edited(p, "sur-2.sur", "big.sur", |b| {
                put(b, 108, &100_000i32.to_le_bytes());
                put(b, 116, &(100_000u32 * 484).to_le_bytes());
            }),
            "truncated: the points (100000 × 484 points of 4 bytes) would end at byte",
        ),
        (
            edited(p, "sur-2.sur", "lie.sur", |b| {
                put(b, 116, &7u32.to_le_bytes())
            }),
            "the header says 7 points for a 563 × 484 grid",
        ),
        (
            edited(p, "sur-2.sur", "profile.sur", |b| {
                put(b, 18, &1u16.to_le_bytes())
            }),
            "object type 1 (a profile): only surfaces (type 2) are read",
        ),
        (
            edited(p, "sur-2.sur", "bits.sur", |b| {
                put(b, 98, &8u16.to_le_bytes())
            }),
            "8-bit points: only 16- and 32-bit integer points are read",
        ),
        // PLU.
        (
            edited(p, "plu-1.plu", "short.plu", |b| b.truncate(490)),
            "truncated: the layer would end at byte 504, past the file's 490 bytes",
        ),
        (
            edited(p, "plu-1.plu", "date.plu", |b| put(b, 0, &[0xff, 0x01])),
            "no readable date at byte 0: not a Sensofar PLU file",
        ),
        (
            edited(p, "plu-1.plu", "big.plu", |b| {
                put(b, 504, &60_000u32.to_le_bytes())
            }),
            "truncated: the heights (60000 × 576 points of 4 bytes) would end at byte",
        ),
        (
            edited(p, "plu-1.plu", "profile.plu", |b| {
                put(b, 428, &1u32.to_le_bytes())
            }),
            "measurement type 1 (a profile): only topographies (type 3) are read",
        ),
        // OPD.
        (
            edited(p, "opd-1.opd", "short.opd", |b| b.truncate(1000)),
            "truncated: the directory would end at byte 24002",
        ),
        (
            edited(p, "opd-1.opd", "magic.opd", |b| put(b, 2, b"Direktory")),
            "the extension says Wyko OPD, but the content does not start with its magic",
        ),
        (
            edited(p, "opd-1.opd", "big.opd", |b| {
                put(b, 24020, &65_000u16.to_le_bytes())
            }),
            "truncated: array 'Raw' (65000 × 480 points of 4 bytes) would end at byte",
        ),
        (
            edited(p, "opd-1.opd", "image.opd", |b| {
                put(b, 24024, &1u16.to_le_bytes())
            }),
            "array 'Raw' holds 8-bit points: an image, not heights",
        ),
        // MetroPro.
        (
            edited(p, "metropro-1.dat", "short.dat", |b| b.truncate(500)),
            "truncated: the header would end at byte 834",
        ),
        (
            edited(p, "metropro-1.dat", "magic.dat", |b| put(b, 3, &[0x00])),
            "the extension says Zygo MetroPro DAT, but the content does not start with its magic",
        ),
        (
            edited(p, "metropro-1.dat", "big.dat", |b| {
                put(b, 70, &4800u16.to_be_bytes());
                put(b, 72, &(4 * 640 * 4800u32).to_be_bytes());
            }),
            "truncated: the phase (640 × 4800 points of 4 bytes) would end at byte",
        ),
        (
            edited(p, "metropro-1.dat", "size.dat", |b| {
                put(b, 6, &4096u32.to_be_bytes())
            }),
            "header size 4096 for header format 1: expected 834",
        ),
        (
            edited(p, "metropro-1.dat", "intensity.dat", |b| {
                put(b, 68, &[0, 0])
            }),
            "no phase data: the file holds an intensity image only",
        ),
        // AL3D.
        (
            edited(p, "al3d-1.al3d", "short.al3d", |b| b.truncate(400)),
            "truncated: the tags would end at byte 1005, past the file's 400 bytes",
        ),
        (
            edited(p, "al3d-1.al3d", "magic.al3d", |b| put(b, 0, b"Olicona")),
            "the extension says Alicona AL3D, but the content does not start with its magic",
        ),
        (
            edited(p, "al3d-1.al3d", "big.al3d", |b| {
                put(b, 17 + 52 * 13 + 20, b"29600")
            }),
            "truncated: the depth image (200 × 29600 points) would end at byte",
        ),
        (
            edited(p, "al3d-1.al3d", "depth.al3d", |b| {
                put(b, 17 + 52 * 6 + 20, b"0\0\0\0")
            }),
            "DepthImageOffset is 0: the file holds no depth image",
        ),
        // SDF.
        (
            edited(p, "sdf-1.sdf", "short.sdf", |b| b.truncate(240)),
            "truncated: NumPoints 7 × NumProfiles 4 is 28 points, but the points' 18 bytes",
        ),
        (
            edited(p, "sdf-1.sdf", "magic.sdf", |b| put(b, 0, b"cISO")),
            "the extension says ISO 25178-71 SDF, but the content does not start with its magic",
        ),
        (
            edited(p, "sdf-1.sdf", "big.sdf", |b| put(b, 107, b"9")),
            "28 points for NumPoints 7 × NumProfiles 9",
        ),
        (
            edited(p, "sdf-1.sdf", "packed.sdf", |b| put(b, 192, b"1")),
            "Compression 1: compressed SDF files are not read",
        ),
        (
            edited(p, "sdf-1.sdf", "scale.sdf", |b| put(b, 118, b"0")),
            "Xscale 0e0, Yscale 1e-6: the spacing must be positive metres",
        ),
        // TMD.
        (
            edited(p, "tmd-1.tmd", "short.tmd", |b| b.truncate(60)),
            "truncated: the header would end at byte 80, past the file's 60 bytes",
        ),
        (
            edited(p, "tmd-1.tmd", "version.tmd", |b| put(b, 26, b"1")),
            "TMD version 'v1.0': only version 2.0 is read",
        ),
        (
            edited(p, "tmd-1.tmd", "big.tmd", |b| put(b, 60, &3000u32.to_le_bytes())),
            "truncated: the heights (300 × 3000 points of 4 bytes) would end at byte",
        ),
        (
            edited(p, "tmd-1.tmd", "length.tmd", |b| put(b, 64, &0f32.to_le_bytes())),
            "length along x 0 mm is not positive",
        ),
        // FRT: block 0x006c (the height scale) at 106, 0x000b at 124; the buffers (0x007d)
        // at 502530, the first buffer's header 8 bytes in.
        (
            edited(p, "frt-1.frt", "short.frt", |b| b.truncate(300_000)),
            "truncated: block 6 of 58 (type 0x000b, 500000 bytes) would end at byte 500124",
        ),
        (
            edited(p, "frt-1.frt", "version.frt", |b| put(b, 12, b"3.10")),
            "FRT version '3.10': only versions 1.00 and 1.01 are read",
        ),
        (
            edited(p, "frt-1.frt", "bits.frt", |b| put(b, 502538 + 12, &8u32.to_le_bytes())),
            "8 bits a point: only 16 and 32 are read",
        ),
        (
            edited(p, "frt-1.frt", "big.frt", |b| put(b, 502538 + 8, &5000u32.to_le_bytes())),
            "truncated: the points (500 × 5000 points of 2 bytes) would end at byte",
        ),
        (
            edited(p, "frt-1.frt", "scale.frt", |b| put(b, 110, &(-1f64).to_le_bytes())),
            "height scale -1 m a count is not positive",
        ),
        // MNT: the compound document cut short; inside an intact one, ScopedContents edited:
        // X's points (u32) at 4792, the data's points at 5119, its first zlib stream at 5157,
        // the Z axis's largest count at 1430772.
        (
            edited(p, "mnt-1.mnt", "short.mnt", |b| b.truncate(1_000_000)),
            "not a readable compound document (",
        ),
        (
            mnt_edited(p, "points.mnt", |c| put(c, 5119, &576_001u32.to_le_bytes())),
            "the data says 576001 points for a 960 × 600 grid",
        ),
        (
            mnt_edited(p, "nx.mnt", |c| put(c, 4792, &961u32.to_le_bytes())),
            "the data says 576000 points for a 961 × 600 grid",
        ),
        (
            mnt_edited(p, "zlib.mnt", |c| put(c, 5157, &[0, 0, 0, 0])),
            "a block of the data does not decompress (",
        ),
        (
            mnt_edited(p, "range.mnt", |c| put(c, 1430772, &9_608_234i32.to_le_bytes())),
            "count 9608235 outside the Z axis's range [-12629352, 9608234]",
        ),
    ];
    for (path, problem) in &cases {
        assert_bad(&["info", path], path, problem);
    }
}
