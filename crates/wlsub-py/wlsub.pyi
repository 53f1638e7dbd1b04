"""Weighted least squares (WLS) subdivision of curves and surfaces, for numpy arrays."""

import os
from fractions import Fraction
from typing import Any, Optional, Sequence, Union

import numpy as np
import numpy.typing as npt

__version__: str
DEFAULT_MAX_POINTS: int

_Path = Union[str, "os.PathLike[str]"]

class Scheme:
    """A WLS subdivision scheme; the options are the command line's.

    Raises ValueError (with the command line's message) if they make no scheme.
    """

    def __init__(
        self,
        weight: str = "uniform",
        nu: int = 1,
        arity: int = 2,
        degree: Optional[int] = None,
        window: str = "odd",
        basis: str = "poly",
        robust: str = "none",
        robust_levels: int = 1,
        ends: str = "extrapolate",
    ) -> None: ...
    @property
    def weight(self) -> str: ...
    @property
    def nu(self) -> int: ...
    @property
    def arity(self) -> int: ...
    @property
    def degree(self) -> Optional[int]: ...
    @property
    def window(self) -> str: ...
    @property
    def basis(self) -> str: ...
    @property
    def robust(self) -> str: ...
    @property
    def robust_levels(self) -> int: ...
    @property
    def ends(self) -> str: ...
    @property
    def non_stationary(self) -> bool: ...
    @property
    def nodes(self) -> list[int]: ...
    def rules(self, level: int = 0) -> list[tuple[float, npt.NDArray[np.float64]]]:
        """(offset, weights) per new point, ascending offsets; weights[l] multiplies node nodes[l]."""
    def exact_rules(self, level: int = 0) -> list[tuple[Fraction, Optional[list[Fraction]]]]:
        """(offset, weights) in Fractions; weights is None where the rule is not rational or its fractions are too large to compute exactly."""
    def mask(self, level: int = 0) -> npt.NDArray[np.float64]:
        """The b-ary mask a_j, j = mask_start(level), ..."""
    def mask_start(self, level: int = 0) -> int: ...
    def warnings(self, level: int = 0) -> list[str]: ...
    def analyze(self, level: Optional[int] = None) -> dict[str, Any]:
        """The keys of `wlsub analyze --json`: sum_rules, holder, continuity, support, warnings, ..."""
    def describe(self) -> str: ...

def refine(
    points: npt.ArrayLike,
    scheme: Scheme,
    levels: int = 5,
    closed: bool = False,
    start_level: int = 0,
    max_points: int = ...,
) -> npt.NDArray[np.float64]:
    """Refine an (N, 2) or (N, 3) polygon `levels` times; returns an (M, D) array."""

def refine_net(
    net: npt.ArrayLike,
    scheme: Scheme,
    levels: int = 3,
    wrap: str = "none",
    fit: str = "total",
    combine: str = "product",
    start_level: int = 0,
    max_points: int = ...,
) -> npt.NDArray[np.float64]:
    """Refine an (R, C, 3) control net `levels` times; returns an (R', C', 3) array."""

def read_points(path: _Path) -> npt.NDArray[np.float64]:
    """The (N, 2) or (N, 3) points of a CSV file."""

def write_obj(
    path: _Path,
    points: npt.ArrayLike,
    closed: bool = False,
    wrap: str = "none",
    flip_normals: bool = False,
) -> None:
    """Write a curve ((N, 2|3) array) or a surface ((R, C, 3) array) as OBJ, atomically; a
    surface faces out (closed) or up (open), as `wlsub refine` writes it, or the other way with
    `flip_normals`."""

def write_csv(path: _Path, points: npt.ArrayLike) -> None:
    """Write (N, 2|3) points as CSV with full precision, atomically."""

# A mesh as returned: (vertices (M, 3) float64, corners uint32, starts uint32), face f being
# corners[starts[f]:starts[f + 1]].
_Mesh = tuple[npt.NDArray[np.float64], npt.NDArray[np.uint32], npt.NDArray[np.uint32]]
# Faces: a sequence of index sequences (any sizes from 3), an (F, K) integer array, or with
# face_starts the flat corner array.
_Faces = Union[Sequence[Sequence[int]], Sequence[npt.NDArray[np.integer[Any]]], npt.ArrayLike]

def refine_mesh(
    vertices: npt.ArrayLike,
    faces: _Faces,
    scheme: Scheme,
    levels: int = 3,
    fit: str = "total",
    combine: str = "product",
    start_level: int = 0,
    max_points: int = ...,
    face_starts: Optional[npt.ArrayLike] = None,
) -> _Mesh:
    """Refine a polygon mesh of any topology `levels` times (dual split, b = 2); returns (vertices, corners, starts)."""

def read_obj_mesh(path: _Path) -> _Mesh:
    """The polygon mesh of an OBJ file as (vertices, corners, starts), vertices in the file's order."""

def write_obj_mesh(
    path: _Path,
    vertices: npt.ArrayLike,
    faces: _Faces,
    face_starts: Optional[npt.ArrayLike] = None,
    flip_normals: bool = False,
) -> None:
    """Write a polygon mesh as OBJ with unit vertex normals, facing out, atomically."""

def analyze_mesh(
    face_sides: int,
    scheme: Scheme,
    fit: str = "total",
    combine: str = "product",
    level: Optional[int] = None,
) -> dict[str, Any]:
    """The keys of `wlsub analyze --mesh --face-sides N --json` (eigenvalues, c1_candidate, ...) and the matrix."""

def mesh_mask(
    face_sides: int,
    scheme: Scheme,
    fit: str = "total",
    combine: str = "product",
    level: int = 0,
) -> dict[str, Any]:
    """The keys of `wlsub mask --mesh --face-sides N --json`: vertices [s, a, b] and stencils."""
