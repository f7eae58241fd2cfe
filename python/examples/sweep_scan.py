"""Load a scan, sweep G1 exactly and by the raster, compare with Smith, and plot.

    python python/examples/sweep_scan.py ../shared/scans/sample-land.x3p [OUT.png]
"""

import sys

import numpy as np

import facetvis as fv

path = sys.argv[1] if len(sys.argv) > 1 else "../shared/scans/sample-land.x3p"
out = sys.argv[2] if len(sys.argv) > 2 else "sweep-scan.png"

s = fv.Surface.open(path)
info = s.info()
print(f"{path}: {info['facets']} facets, realized Beckmann alpha {info['slopes']['alpha']:.4f}")

theta = np.arange(0, 86, 5)
t = s.sweep(theta=theta, phi=[45], method="both", resolution=2048)
exact = [m == "exact" for m in t["method"]]
raster = [m == "raster" for m in t["method"]]

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt

fig, ax = plt.subplots(figsize=(6, 4))
ax.plot(t["theta_deg"][exact], t["g1"][exact], "k-", label="exact")
ax.plot(t["theta_deg"][raster], t["g1"][raster], "o", mfc="none", label="raster 2048²")
ax.plot(t["theta_deg"][exact], t["smith_beckmann"][exact], "--", label="Smith, Beckmann")
ax.plot(t["theta_deg"][exact], t["smith_ggx"][exact], ":", label="Smith, GGX")
ax.set_xlabel("θ (degrees), φ = 45°")
ax.set_ylabel("G1")
ax.legend()
fig.tight_layout()
fig.savefig(out, dpi=120)
print(f"wrote {out}")
