"""Type stubs of facetvis (the native module facetvis._facetvis). Angles in degrees unless
named otherwise; lengths in the surface's units (metres for scans); heights z[j, i] at
(i*dx, j*dy), shape (ny, nx)."""

from os import PathLike
from typing import Any, Dict, List, Literal, Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

__version__: str

Method = Literal["exact", "raster"]
Methods = Literal["exact", "raster", "both"]
MethodOrAuto = Literal["exact", "raster", "auto"]
MethodsOrAuto = Literal["exact", "raster", "both", "auto"]
BoundaryName = Literal["none", "periodic"]
Columns = Dict[str, Union[npt.NDArray[np.float64], List[str]]]

class G1Result:
    """One direction's G1 by one method, as `facetvis masking --json` reports it."""
    method: str
    theta: float
    phi: float
    g1: Optional[float]
    """Σ visible / Σ projected front-facing area; None where nothing faces the viewer."""
    visible_area: float
    projected_area: float
    error_bound: Optional[float]
    """Exact: certified bound on |visible_area − exact|."""
    g1_bound: Optional[float]
    """Exact: certified bound on |g1 − exact G1|."""
    seconds: float
    resolution: Optional[int]
    """Raster: the image side in pixels."""
    predicted_error: Optional[float]
    """Raster with target_error: the error the measured model predicts."""
    estimated_error: Optional[float]
    """Raster with estimate=True: the error estimated from a second count with the pixel grid
    moved by half a pixel; an estimate, not a bound."""
    adapter: Optional[str]
    boundary: str
    counted_facets: int
    per_facet_visible: npt.NDArray[np.float64]
    """Each facet's visible projected area (0 where it does not count)."""
    library_seconds: float
    """The whole library call (measurement, boundary, the raster's mesh upload)."""

class Surface:
    """A triangle mesh measured by both methods."""
    @property
    def facets(self) -> int: ...
    @staticmethod
    def open(
        path: Union[str, PathLike[str]],
        split: Literal["anti", "main", "centre"] = "anti",
        fill_missing: bool = False,
        up: Literal["z", "y"] = "z",
        spacing: Tuple[float, float] = (1.0, 1.0),
        height_scale: float = 1.0,
        checksum: bool = True,
    ) -> "Surface":
        """Any file facetvis reads: OBJ, PNG/TIFF heightmap, X3P, SUR, PLU, OPD, MetroPro DAT,
        AL3D. Raises OSError (FileNotFoundError) for a file that cannot be read, ValueError
        for one that is not a surface."""
    @staticmethod
    def from_heights(
        z: npt.NDArray[Union[np.floating[Any], np.integer[Any]]],
        dx: float,
        dy: Optional[float] = None,
        split: Literal["anti", "main", "centre"] = "anti",
        fill_missing: bool = False,
        name: str = "heights",
    ) -> "Surface":
        """A grid heightfield: z[j, i] at (i*dx, j*dy), shape (ny, nx), any real dtype (read as
        float64; complex or object arrays raise ValueError), NaN missing (dy defaults to dx)."""
    @staticmethod
    def from_mesh(
        vertices: npt.NDArray[Union[np.floating[Any], np.integer[Any]]], triangles: npt.NDArray[np.integer[Any]], name: str = "mesh"
    ) -> "Surface":
        """vertices (N, 3) of any real dtype, triangles (M, 3) integer indices, counter-clockwise."""
    @staticmethod
    def generate(spec: str) -> "Surface":
        """A generator spec: 'gaussian:n=256,alpha=0.5', 'flat:n=16', 'vgroove:slope=30,periods=4', …"""
    def info(self) -> Dict[str, Any]:
        """What `facetvis info --json` reports."""
    def heights(self) -> npt.NDArray[np.float64]:
        """A grid surface's heights z[j, i], shape (ny, nx), NaN missing."""
    def g1(
        self,
        theta: float,
        phi: float = 0.0,
        method: MethodOrAuto = "exact",
        boundary: BoundaryName = "none",
        window: Optional[float] = None,
        resolution: int = 4096,
        target_error: Optional[float] = None,
        estimate: bool = False,
    ) -> G1Result:
        """G1 of direction (theta, phi) in degrees. `window` in (0, 1] measures the central
        fraction; the raster at resolution² pixels, or at the resolution target_error picks;
        'auto' (with target_error) measures by whichever method its calibration predicts faster;
        `estimate` counts the raster twice to give `estimated_error`."""
    def sweep(
        self,
        theta: Sequence[float],
        phi: Sequence[float] = (0.0,),
        method: MethodsOrAuto = "both",
        boundary: BoundaryName = "none",
        window: Optional[float] = None,
        resolution: int = 4096,
        target_error: Optional[float] = None,
        estimate: bool = False,
    ) -> Columns:
        """Every (theta, phi) pair: the columns of sweep.csv (pandas.DataFrame(t) works);
        `estimate` (on anyway with target_error and no exact rows) gives `estimated_error`."""
    def normals(
        self,
        theta: float,
        phi: float = 0.0,
        bins_theta: int = 9,
        bins_phi: int = 12,
        method: Methods = "exact",
        boundary: BoundaryName = "none",
        window: Optional[float] = None,
        resolution: int = 4096,
    ) -> Columns:
        """Per normal bin: G1(ωo, ωm) ('g1'), D ('ndf'), D_ωo ('vndf'): normals.csv's columns."""
    def g2(
        self,
        view: Tuple[float, float],
        light: Tuple[float, float],
        method: Methods = "exact",
        boundary: BoundaryName = "none",
        window: Optional[float] = None,
        resolution: int = 4096,
    ) -> Union[Dict[str, Any], List[Dict[str, Any]]]:
        """G2(view, light), normalized as G1; one dict per method (a list for 'both')."""
    def render(
        self,
        theta: float,
        phi: float = 0.0,
        method: Method = "exact",
        boundary: BoundaryName = "none",
        window: Optional[float] = None,
        resolution: int = 1024,
    ) -> npt.NDArray[np.uint8]:
        """The `render` picture: (H, W, 3) uint8, facets coloured by visible fraction."""
    def fit(
        self,
        theta: Optional[Sequence[float]] = None,
        phi: Optional[Sequence[float]] = None,
        models: str = "beckmann,ggx",
        forms: Literal["iso", "aniso", "both"] = "both",
        target: Literal["g1", "ndf", "both"] = "g1",
        method: Method = "exact",
        boundary: BoundaryName = "none",
        window: Optional[float] = None,
        resolution: int = 4096,
        target_error: Optional[float] = None,
        bins_theta: int = 9,
        bins_phi: int = 12,
        patches: Optional[Tuple[int, int]] = None,
        scales: Optional[Sequence[int]] = None,
    ) -> Union[List[Dict[str, Any]], Dict[str, Any]]:
        """Beckmann/GGX fits to G1 (default grid θ 0:85:5 × φ 0:330:30) or to D: `fit --json`'s records.

        With patches=(K, L): {"fits": those records, "patches": fit.json's block}, its
        "values" each parameter per patch as an (L, K) array; with scales=[1, 2, ...] also
        "scales", the `fit --scales` record, its "values" each parameter (and "dx") per scale
        as an array."""

def smith_g1(
    model: Literal["beckmann", "ggx"], alpha: float, theta: Union[float, npt.ArrayLike]
) -> Union[float, npt.NDArray[np.float64]]:
    """Smith's G1 = 1 / (1 + Λ) of an analytic model at polar angles theta in radians."""

def version() -> str: ...
