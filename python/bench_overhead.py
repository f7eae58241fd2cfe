"""The binding's overhead per `g1` call: a call's wall time from Python against the library's own
time for the same work, on the default 32 k-facet surface, both methods; medians of 21 calls.

    make python && NODEVICE_SELECT=1 .venv/bin/python python/bench_overhead.py

The computation is the library's whole call (`library_seconds`: the measurement and what
`masking` does around it, the raster's mesh upload included); the overhead is the rest of the
call: arguments converted, the GIL released and retaken, the result and its per-facet array
handed back."""

import statistics
import time

import facetvis as fv

s = fv.Surface.generate("gaussian:n=128,alpha=0.5,corr=0.0625,seed=1")
print(f"{s.facets} facets")
for method in ["exact", "raster"]:
    s.g1(theta=60, phi=30, method=method)  # the device and the programs, once
    walls, inner = [], []
    for _ in range(21):
        t0 = time.perf_counter()
        r = s.g1(theta=60, phi=30, method=method, resolution=1024)
        walls.append(time.perf_counter() - t0)
        inner.append(r.library_seconds)
    wall, lib = statistics.median(walls), statistics.median(inner)
    print(f"{method:>6}: call {wall * 1e3:.2f} ms, library {lib * 1e3:.2f} ms, "
          f"binding overhead {100 * (wall - lib) / lib:.2f} % of it")
