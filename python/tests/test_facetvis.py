"""The Python package against the CLI on the same inputs (the same numbers, bit for bit), the
numpy routes against the file routes, its errors, and the GIL released while it computes.

The CLI is `target/release/facetvis` (built by `make python`), or $FACETVIS_CLI."""

import csv
import json
import math
import os
import struct
import subprocess
import sys
import threading
import time
import zipfile
import zlib
from pathlib import Path

import numpy as np
import pytest

import facetvis as fv

ROOT = Path(__file__).resolve().parents[2]
CLI = os.environ.get("FACETVIS_CLI", str(ROOT / "target" / "release" / "facetvis"))
SCANS = ROOT.parent / "shared" / "scans"
SPEC = "gaussian:n=64,alpha=0.6,corr=0.1,seed=3"


def cli(*args):
    out = subprocess.run([CLI, *args], capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    return out.stdout


def masking_json(surface, theta, phi, method, *boundary):
    text = cli("masking", surface, "--theta", str(theta), "--phi", str(phi), "--method", method, "--json", *boundary)
    return json.loads(text.strip().splitlines()[-1])


BOUNDARIES = [("none", None, []), ("periodic", None, ["--periodic"]), ("none", 0.5, ["--window", "0.5"])]


@pytest.mark.parametrize("method", ["exact", "raster"])
@pytest.mark.parametrize("boundary,window,flags", BOUNDARIES)
def test_g1_equals_the_cli_bit_for_bit(method, boundary, window, flags):
    s = fv.Surface.generate(SPEC)
    for theta, phi in [(60.0, 30.0), (80.0, -120.0)]:
        r = s.g1(theta=theta, phi=phi, method=method, boundary=boundary, window=window)
        j = masking_json(SPEC, theta, phi, method, *flags)
        assert r.method == method
        assert r.g1 == j["g1"], (r.g1, j["g1"])
        assert r.visible_area == j["visible_area"]
        assert r.projected_area == j["projected_area"]
        assert r.boundary == j["boundary"]
        assert r.counted_facets == j["counted_facets"]
        if method == "exact":
            assert r.error_bound == j["error_bound"] and r.g1_bound == j["g1_bound"]
        else:
            assert r.resolution == j["resolution"] == 4096
        assert r.g1 < 1.0  # facets hide each other here: a wrong surface would show


def test_the_estimate_equals_the_cli_and_is_asked_for():
    s = fv.Surface.generate(SPEC)
    r = s.g1(theta=60, phi=30, method="raster", resolution=1024, estimate=True)
    text = cli("masking", SPEC, "--theta", "60", "--phi", "30", "--method", "raster", "--resolution", "1024", "--estimate", "--json")
    j = json.loads(text.strip().splitlines()[-1])
    assert r.g1 == j["g1"] and r.estimated_error == j["estimated_error"]
    assert 0 < r.estimated_error < 1e-3
    assert s.g1(theta=60, phi=30, method="raster", resolution=1024).estimated_error is None
    t = s.sweep(theta=[30, 60], method="raster", resolution=1024, estimate=True)
    assert all(0 <= e < 1e-3 for e in t["estimated_error"])


def test_per_facet_visible_sums_to_the_visible_area():
    s = fv.Surface.generate(SPEC)
    for method in ["exact", "raster"]:
        r = s.g1(theta=70, phi=10, method=method)
        v = r.per_facet_visible
        assert v.dtype == np.float64 and v.shape == (s.facets,)
        assert math.isclose(math.fsum(v), r.visible_area, rel_tol=1e-12)
        assert (v >= 0).all() and (v > 0).sum() > s.facets // 2


def x3p_heights(path):
    """An X3P's heights z[j, i] and spacing, read with numpy from the archive."""
    z = zipfile.ZipFile(path)
    xml = z.read("main.xml").decode()
    tag = lambda t: xml.split(f"<{t}>")[1].split(f"</{t}>")[0]
    nx, ny = int(tag("SizeX")), int(tag("SizeY"))
    dx = float(xml.split("<CX>")[1].split("<Increment>")[1].split("<")[0])
    dy = float(xml.split("<CY>")[1].split("<Increment>")[1].split("<")[0])
    data = np.frombuffer(z.read("bindata/data.bin"), "<f8").reshape(ny, nx)
    return data, dx, dy


def test_from_heights_equals_the_x3p_route(tmp_path):
    out = tmp_path / "land.x3p"
    cli("export", str(SCANS / "sample-land.x3p"), "--out", str(out))
    z, dx, dy = x3p_heights(out)
    assert np.isnan(z).sum() > 0  # the scan's holes travel as NaN
    a = fv.Surface.from_heights(z, dx=dx, dy=dy)
    b = fv.Surface.open(out)
    assert a.facets == b.facets
    ha = a.heights()
    assert ha.shape == z.shape and np.array_equal(ha, z, equal_nan=True)
    for method in ["exact", "raster"]:
        ra, rb = a.g1(theta=65, phi=40, method=method), b.g1(theta=65, phi=40, method=method)
        assert ra.g1 == rb.g1
        assert np.array_equal(ra.per_facet_visible, rb.per_facet_visible)
    # A view of a larger array (not contiguous) is read as the same heights.
    wide = np.full((z.shape[0], 2 * z.shape[1]), np.nan)
    wide[:, ::2] = z
    c = fv.Surface.from_heights(wide[:, ::2], dx=dx, dy=dy)
    assert c.g1(theta=65, phi=40).g1 == a.g1(theta=65, phi=40).g1


def read_csv_columns(path):
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    header, body = rows[0], rows[1:]
    return {h: [r[k] for r in body] for k, h in enumerate(header)}


def test_sweep_columns_equal_sweep_csv(tmp_path):
    s = fv.Surface.generate(SPEC)
    theta, phi = [0, 40, 75], [0, 90]
    t = s.sweep(theta=theta, phi=phi, method="both")
    cli("sweep", SPEC, "--theta", "0,40,75", "--phi", "0,90", "--method", "both", "--out", str(tmp_path))
    want = read_csv_columns(tmp_path / "sweep.csv")
    assert list(t.keys()) == list(want.keys())
    n = len(theta) * len(phi) * 2
    for k, cells in want.items():
        assert len(t[k]) == n, k
        if k == "seconds":
            continue  # each run's own time
        if isinstance(t[k], list):
            assert t[k] == cells, k
        else:
            got = [c if not np.isnan(c) else None for c in t[k]]
            assert got == [float(c) if c else None for c in cells], k


def test_normals_g2_render_fit_and_smith(tmp_path):
    s = fv.Surface.generate(SPEC)
    n = s.normals(theta=70, bins_theta=6, bins_phi=8)
    assert len(n["ndf"]) == 6 * 8 and {"g1", "vndf", "ratio"} <= set(n)
    cli("normals", SPEC, "--theta", "70", "--bins-theta", "6", "--bins-phi", "8", "--out", str(tmp_path))
    want = read_csv_columns(tmp_path / "normals.csv")
    assert list(n.keys()) == list(want.keys())
    for k, cells in want.items():
        if not isinstance(n[k], list):
            got = [c if not np.isnan(c) else None for c in n[k]]
            assert got == [float(c) if c else None for c in cells], k
    g = s.g2(view=(40, 0), light=(60, 180))
    assert 0 < g["g2"] <= g["g1_view"]
    # The raster's row predicts its error, and the error it makes is within that here.
    r = s.g2(view=(40, 0), light=(60, 180), method="raster", resolution=512)
    assert r["method"] == "raster" and r["resolution"] == 512
    assert abs(r["g2"] - g["g2"]) <= r["predicted_error"] < 5e-3
    same = s.g2(view=(50, 20), light=(50, 20))
    assert math.isclose(same["g2"], s.g1(theta=50, phi=20).g1, rel_tol=1e-12)
    img = s.render(theta=75, phi=45, resolution=320)
    assert img.dtype == np.uint8 and img.ndim == 3 and img.shape[1] == 320 and img.shape[2] == 3
    assert len(np.unique(img.reshape(-1, 3), axis=0)) > 10
    fits = s.fit(theta=list(range(0, 81, 10)), phi=[0, 90, 45], forms="iso")
    assert {f["model"] for f in fits} == {"beckmann", "ggx"}
    assert all(f["alpha"] > 0 and f["converged"] for f in fits)
    flags = ["--theta", "0:80:10", "--phi", "0,90,45", "--iso", "--json", "--out", str(tmp_path / "fit")]
    assert fits == json.loads(cli("fit", SPEC, *flags))
    # Patches: the same block as fit.json's, and each parameter per patch as an (L, K) array.
    both = s.fit(theta=list(range(0, 81, 10)), phi=[0, 90, 45], forms="iso", patches=(3, 2))
    assert both["fits"] == fits
    cli("fit", SPEC, *flags[:-3], "--patches", "3x2", "--out", str(tmp_path / "patches"))
    block = json.loads((tmp_path / "patches" / "fit.json").read_text())["patches"]
    values = both["patches"].pop("values")
    block.pop("measure_seconds"), block.pop("fit_seconds")
    both["patches"].pop("measure_seconds"), both["patches"].pop("fit_seconds")
    assert both["patches"] == block
    alpha = values["ggx_iso_alpha"]
    assert alpha.shape == (2, 3)
    ggx = [f for f in block["parameters"] if f["model"] == "ggx"][0]
    assert math.isclose(alpha.mean(), ggx["mean"], rel_tol=1e-12)
    assert alpha[1, 2] == [r for r in block["rows"] if r["index"] == [2, 1]][0]["fits"][1]["alpha"]
    with pytest.raises(ValueError, match="patches"):
        s.fit(theta=list(range(0, 81, 10)), phi=[0, 90], forms="iso", patches=(1, 1))
    # Scales: the record `fit --scales` writes as scales.json.
    sc = s.fit(theta=list(range(0, 81, 10)), phi=[0, 90, 45], forms="iso", scales=[1, 2])
    assert sc["fits"] == fits
    cli("fit", SPEC, *flags[:-3], "--scales", "1,2", "--out", str(tmp_path / "scales"))
    sv = sc["scales"].pop("values")
    assert sc["scales"] == json.loads((tmp_path / "scales" / "scales.json").read_text())
    assert sv["ggx_iso_alpha"].shape == (2,) and sv["dx"][1] == 2 * sv["dx"][0]
    assert sv["ggx_iso_alpha"][0] == [f for f in fits if f["model"] == "ggx"][0]["alpha"]
    assert [k["scale"] for k in sc["scales"]["scales"]] == [1, 2]
    with pytest.raises(ValueError, match="scales"):
        s.fit(theta=list(range(0, 81, 10)), phi=[0, 90], forms="iso", scales=[2, 4])
    # Smith's closed forms (Walter et al. 2007), computed here independently.
    th = np.radians([0.0, 30.0, 60.0, 85.0])
    a = 0.35
    lam_ggx = (-1 + np.sqrt(1 + a * a * np.tan(th) ** 2)) / 2
    assert np.allclose(fv.smith_g1("ggx", a, th), 1 / (1 + lam_ggx), rtol=1e-14, atol=0)
    mu = 1 / (a * np.tan(th[1:]))
    lam_b = (np.exp(-mu * mu) / (mu * math.sqrt(math.pi)) - np.array([math.erfc(m) for m in mu])) / 2
    assert np.allclose(fv.smith_g1("beckmann", a, th[1:]), 1 / (1 + lam_b), rtol=1e-12, atol=0)
    assert isinstance(fv.smith_g1("ggx", a, 0.3), float)


def png_rgb(path):
    """An 8-bit RGB PNG decoded by hand (zlib and the five row filters)."""
    b = Path(path).read_bytes()
    pos, idat, w, h = 8, b"", 0, 0
    while pos < len(b):
        (n,) = struct.unpack(">I", b[pos : pos + 4])
        kind, body = b[pos + 4 : pos + 8], b[pos + 8 : pos + 8 + n]
        if kind == b"IHDR":
            w, h, depth, colour = struct.unpack(">IIBB", body[:10])
            assert (depth, colour) == (8, 2)
        elif kind == b"IDAT":
            idat += body
        pos += 12 + n
    raw, stride = zlib.decompress(idat), 3 * w
    out = np.zeros((h, stride), np.int32)
    prev = np.zeros(stride, np.int32)
    for y in range(h):
        f = raw[y * (stride + 1)]
        line = np.frombuffer(raw, np.uint8, stride, y * (stride + 1) + 1).astype(np.int32)
        cur = np.zeros(stride, np.int32)
        for x in range(stride):
            a = cur[x - 3] if x >= 3 else 0
            c = prev[x - 3] if x >= 3 else 0
            up = prev[x]
            if f == 0:
                p = 0
            elif f == 1:
                p = a
            elif f == 2:
                p = up
            elif f == 3:
                p = (a + up) // 2
            else:
                pa, pb, pc = abs(up - c), abs(a - c), abs(a + up - 2 * c)
                p = a if pa <= pb and pa <= pc else (up if pb <= pc else c)
            cur[x] = (line[x] + p) & 255
        out[y], prev = cur, cur
    return out.reshape(h, w, 3).astype(np.uint8)


def test_render_is_the_cli_picture(tmp_path):
    s = fv.Surface.generate("gaussian:n=16,seed=2")
    png = tmp_path / "v.png"
    cli("render", "gaussian:n=16,seed=2", "--theta", "70", "--phi", "30", "--resolution", "160", "--out", str(png))
    assert np.array_equal(s.render(theta=70, phi=30, resolution=160), png_rgb(png))


def test_bad_input_raises_the_right_exception(tmp_path):
    s = fv.Surface.generate("flat:n=4")
    # Integer heights are read (as float64); complex ones are refused by their dtype.
    assert fv.Surface.from_heights(np.zeros((4, 4), np.int32), dx=1.0).facets == 18
    with pytest.raises(ValueError, match="dtype complex64"):
        fv.Surface.from_heights(np.zeros((4, 4), np.complex64), dx=1.0)
    with pytest.raises((TypeError, ValueError)):
        fv.Surface.from_heights(np.zeros(16), dx=1.0)
    with pytest.raises(ValueError, match="at least 2 × 2"):
        fv.Surface.from_heights(np.zeros((1, 5)), dx=1.0)
    with pytest.raises(ValueError, match="spacing"):
        fv.Surface.from_heights(np.zeros((3, 3)), dx=-1.0)
    v = np.array([[0, 0, 0], [1, 0, 0], [0, np.nan, 0]], float)
    with pytest.raises(ValueError, match="vertex 3 has a NaN or infinite coordinate"):
        fv.Surface.from_mesh(v, np.array([[0, 1, 2]]))
    with pytest.raises(ValueError, match=r"expected \(N, 3\)"):
        fv.Surface.from_mesh(np.zeros((3, 2)), np.array([[0, 1, 2]]))
    with pytest.raises(ValueError, match="outside 0..3"):
        fv.Surface.from_mesh(np.eye(3), np.array([[0, 1, 3]]))
    with pytest.raises(FileNotFoundError, match="no such file"):
        fv.Surface.open("/no/such/scan.x3p")
    with pytest.raises(OSError, match="is a directory"):
        fv.Surface.open(SCANS)
    wrong = tmp_path / "scan.x3p"
    wrong.write_bytes((SCANS / "formats" / "sur-2.sur").read_bytes())
    with pytest.raises(ValueError, match="the extension says X3P, but the content is a Digital Surf SUR file"):
        fv.Surface.open(wrong)
    with pytest.raises(ValueError, match=r"theta=95: θ must lie in \[0, 90\)"):
        s.g1(theta=95)
    with pytest.raises(ValueError, match="method='brdf'"):
        s.g1(theta=10, method="brdf")
    with pytest.raises(ValueError, match="periodic"):
        fv.Surface.open(SCANS / "sample-land.x3p").g1(theta=10, boundary="periodic")
    with pytest.raises(ValueError, match="window"):
        s.g1(theta=10, window=1.5)
    with pytest.raises(ValueError, match="not a grid surface"):
        fv.Surface.from_mesh(np.eye(3), np.array([[0, 1, 2]])).heights()


def test_instrument_formats_open_and_measure():
    for name in ["sur-2.sur", "plu-1.plu", "opd-1.opd", "metropro-1.dat", "al3d-1.al3d", "sdf-1.sdf", "tmd-1.tmd", "frt-1.frt", "mnt-1.mnt"]:
        s = fv.Surface.open(SCANS / "formats" / name)
        assert s.info()["scan"]["format"] != "X3P"
        g = s.g1(theta=60, phi=30)
        assert 0.5 < g.g1 <= 1.0 + g.g1_bound  # the nearly flat SDF example reads 1 + 2e-16


def count_until(event):
    """The pure-Python loop both counts use: iterations until `event` is set."""
    n = 0
    while not event.is_set():
        n += 1
    return n


def test_the_gil_is_released_while_facetvis_computes():
    # About a second of exact measurement: 2.1 M facets at 70°.
    s = fv.Surface.generate("gaussian:n=1024,seed=5")
    t0 = time.perf_counter()
    s.g1(theta=70, phi=30)
    alone_measure = time.perf_counter() - t0
    assert alone_measure > 0.5, alone_measure
    done = threading.Event()

    def work():
        s.g1(theta=70, phi=30)
        done.set()

    th = threading.Thread(target=work)
    t0 = time.perf_counter()
    th.start()
    n = count_until(done)
    busy = time.perf_counter() - t0
    th.join()
    # The same loop alone, for as long, stopped by a timer thread.
    stop = threading.Event()
    threading.Timer(busy, stop.set).start()
    alone = count_until(stop)
    print(f"GIL: {n} iterations beside the measurement, {alone} alone in {busy:.2f} s")
    assert n >= alone / 5, (n, alone, busy)


def test_numpy_users_get_real_dtypes_read_and_clear_errors():
    z = np.random.default_rng(3).normal(size=(24, 20))

    def g1(heights):
        return fv.Surface.from_heights(heights, dx=1.0).g1(theta=60, phi=30).g1

    # Any real dtype is read, as its values in float64: the same G1 as the float64 array.
    for dtype in [np.float32, np.int16, np.uint8]:
        a = (10 * np.abs(z)).astype(dtype)
        assert g1(a) == g1(a.astype(np.float64)) < 1.0, dtype
    for bad, word in [(z.astype(np.complex128), "complex128"), (z.astype(object), "object"), (z[0], "1 dimensions")]:
        with pytest.raises(ValueError, match=word):
            fv.Surface.from_heights(bad, dx=1.0)
    v = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], dtype=np.float32)
    assert fv.Surface.from_mesh(v, np.array([[0, 1, 2]])).facets == 1
    # An empty direction list is refused, not answered with nothing.
    s = fv.Surface.generate("flat:n=4")
    with pytest.raises(ValueError, match="no θ given"):
        s.sweep(theta=[], phi=[0])
    # A fit says why it stopped in one documented word.
    words = {"ftol", "xtol", "ftol+xtol", "gtol", "residuals-zero", "evaluations", "no-improvement", "numerical", "degenerate", "moment-match"}
    fits = fv.Surface.generate(SPEC).fit(theta=list(range(0, 81, 10)), phi=[0, 90, 45], forms="iso")
    assert all(f["stop"] in words for f in fits), [f["stop"] for f in fits]


def test_a_raster_call_is_silent_without_xdg_runtime_dir():
    env = {k: v for k, v in os.environ.items() if k not in ("XDG_RUNTIME_DIR", "NODEVICE_SELECT")}
    code = "import facetvis as fv; print(fv.Surface.generate('flat:n=4').g1(theta=30, method='raster', resolution=64).g1)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env)
    assert out.returncode == 0, out.stderr
    assert out.stderr == "", out.stderr
    assert 0.99 < float(out.stdout) < 1.01
