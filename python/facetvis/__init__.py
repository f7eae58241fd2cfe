"""facetvis: the masking function G1 (and G2) of microfacet surfaces, measured exactly or by
rasterization, from numpy.

    import facetvis as fv
    s = fv.Surface.open("scan.x3p")
    r = s.g1(theta=75, phi=45)          # exact, with its certified bound
    t = s.sweep(theta=range(0, 86, 5), phi=[0, 90], method="both")

Directions are (theta, phi) in degrees: theta from +z, phi from +x toward +y. Heights are
z[j, i] at (i*dx, j*dy), shape (ny, nx). Every computation runs in the Rust library, with the
GIL released; errors are ValueError, OSError or RuntimeError with the CLI's one-line message.
"""

import os as _os

# Mesa's device-select Vulkan layer prints "error: XDG_RUNTIME_DIR is invalid or not set" on
# stderr at every adapter query (twice a raster call) wherever that variable is missing:
# headless nodes, containers, cron. The layer only reorders the adapters, which facetvis
# picks itself, so it is switched off before the library first asks for one, as the CLI does.
_os.environ.setdefault("NODEVICE_SELECT", "1")

from ._facetvis import G1Result, Surface, smith_g1, version  # noqa: E402

__version__ = version()
__all__ = ["Surface", "G1Result", "smith_g1", "__version__"]
