"""Fit a carton around a product: its bounding box, plus clearance, is the inside box.

The paper takes a carton's dimensions from the bounding box of the objects to
be packed. :func:`fit_product` does that for a product given as a STEP, STL or
BREP file or as a build123d/CadQuery shape:

* **axis-aligned** (default): the product's exact bounding box
  (``BRepBndLib::AddOptimal``, on the triangulation for a mesh); the carton's
  length, width and height run along the product's x, y and z;
* **oriented** (``oriented=True``): the minimal-volume oriented box. The
  candidates are OCC's optimal oriented box (``BRepBndLib::AddOBB``), the
  axis-aligned box, and, from the convex hull of the product's points (its
  tessellation, or a mesh's nodes), every box with one face flush with a hull
  face or one axis along a hull edge, each with the minimal-area rectangle of
  the hull projected across it (rotating calipers). The smallest wins; its
  extents are then measured exactly by the optimal bounding box of the product
  turned into that frame, so the product always fits. The oriented box's axes
  are matched to the nearest world axes (a product standing upright keeps its
  height along z).

Each inside dimension is the extent along its axis plus ``2 * clearance``,
rounded up to 0.01 mm (ignoring 0.1 µm of numerical noise). The product is
placed centred in the closed carton, whose inside box is
``[0, L] x [0, W] x [0, H]``: :attr:`FitResult.placement` maps product
coordinates into that frame, and :meth:`FitResult.assembly` puts both in one
build123d assembly (written by :meth:`FitResult.step_bytes`).

>>> from build123d import Box
>>> fit = fit_product(Box(40, 30, 20), clearance=2)
>>> fit.box.extent, fit.dims.as_tuple()
((40.0, 30.0, 20.0), (44.0, 34.0, 24.0))

Bad input raises ``ValueError`` with one line: a missing, unreadable, empty or
unparsable file, an unknown suffix, a file with no solid (a STEP or BREP of
faces only) or a flat mesh, a bad clearance.
"""

from __future__ import annotations

import itertools
import math
import os
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path
from typing import TYPE_CHECKING, Any, Mapping

import numpy as np

from cartonist.errors import CartonistError
from cartonist.layout.pattern import Pattern
from cartonist.model.box import Dims
from cartonist.model.frozen import frozen

if TYPE_CHECKING:  # pragma: no cover - build123d is imported lazily
    from build123d import Compound, Shape

    from cartonist.api.carton import Carton

__all__ = ["SUFFIXES", "ProductBox", "FitResult", "read_product", "as_shape", "bounding_box", "inside_dims",
           "fit_product", "fit_step_bytes"]

#: product file suffix -> reader
SUFFIXES: dict[str, str] = {".step": "step", ".stp": "step", ".stl": "stl", ".brep": "brep", ".brp": "brep"}

#: the largest product file read (bytes)
MAX_FILE_BYTES = 512 * 1024 * 1024

#: rounding of inside dimensions (mm) and the numerical noise ignored when rounding up
DIM_STEP = 0.01
DIM_NOISE = 1e-4

#: the largest clearance accepted (mm)
MAX_CLEARANCE = 1000.0

#: length units a product file may be in -> mm per unit (``--units``)
UNITS: dict[str, float] = {"mm": 1.0, "in": 25.4, "m": 1000.0}
#: a product's largest extent must lie in this range (mm) to look like a product
PRODUCT_EXTENT_MM = (1.0, 10_000.0)

#: colour of the product in fit assemblies (RGB, 0..1)
PRODUCT_COLOR = (0.55, 0.58, 0.62)

#: hull directions tried at most, per family (face normals, edge directions)
MAX_DIRECTIONS = 600


# -- reading -------------------------------------------------------------------
def check_product_file(path: str | os.PathLike) -> tuple[Path, str]:
    """``(path, reader kind)`` of a product file that exists and can be read, or CartonistError."""
    if not isinstance(path, (str, os.PathLike)):
        raise TypeError(f"product must be a file path or a shape, got {type(path).__name__}")
    text = os.fspath(path)
    if isinstance(text, bytes) or not text.strip():
        raise CartonistError(f"bad product file name {text!r}")
    p = Path(text)
    kind = SUFFIXES.get(p.suffix.lower())
    if kind is None:
        raise CartonistError(f"{p}: unknown product file type {p.suffix or '(no suffix)'!r}; "
                         f"expected {', '.join(SUFFIXES)}")
    from cartonist.exchange.inputs import InputFileError, check_readable_file

    try:
        check_readable_file(p, None, "product")
    except InputFileError as e:
        raise CartonistError(str(e)) from None
    size = p.stat().st_size
    if size == 0:
        raise CartonistError(f"{p}: the file is empty")
    if size > MAX_FILE_BYTES:
        raise CartonistError(f"{p}: larger than {MAX_FILE_BYTES // 2**20} MB; not read")
    return p, kind


def check_units(units: Any) -> float:
    """mm per unit of ``units`` (``"mm"``, ``"in"`` or ``"m"``), or ValueError."""
    if not isinstance(units, str) or units.strip().lower() not in UNITS:
        raise CartonistError(f"units must be one of {', '.join(UNITS)}, got {units!r}")
    return UNITS[units.strip().lower()]


def read_product(path: str | os.PathLike, units: str = "mm") -> "Shape":
    """Read a product from a STEP (``.step``/``.stp``), STL or BREP (``.brep``/``.brp``) file.

    Returns a build123d shape in mm: the solids of a STEP or BREP file, or the
    triangulated face of an STL mesh.

    Raises:
        CartonistError: a missing, unreadable, empty or unparsable file, an
            unknown suffix, no solid in a STEP or BREP file, a mesh with no
            triangles, a size that does not look like ``units``, or a product
            that is flat along some axis.
    """
    from cartonist.kernel.products import import_shape

    check_units(units)
    p, kind = check_product_file(path)
    return _checked(import_shape(p, kind), kind, str(p), units)


def _checked(shape: "Shape", kind: str, where: str, units: str = "mm") -> "Shape":
    """``shape`` in mm if it is a usable product, else CartonistError.

    The product is first measured in its file's ``units``: a largest extent
    outside :data:`PRODUCT_EXTENT_MM` (once converted) does not look like a
    product in those units, and the message suggests the units option. The
    shape is then scaled to mm.
    """
    from cartonist.kernel.products import scaled, usable_product

    shape, ext = usable_product(shape, kind, where)
    factor = check_units(units)
    unit = units.strip().lower()
    lo, hi = PRODUCT_EXTENT_MM
    if not lo <= max(ext) * factor <= hi:
        others = ", ".join(u for u in UNITS if u != unit)
        raise CartonistError(f"{where}: its extent, {ext[0]:.4g} x {ext[1]:.4g} x {ext[2]:.4g} {unit}, does not "
                             f"look like a product measured in {unit} (largest side {lo:g} mm to {hi / 1000:g} m); "
                             f"if the file is in other units, give --units ({others})")
    if min(ext) <= 1e-6 * max(1.0, max(ext)):
        raise CartonistError(f"{where}: the product is flat ({ext[0]:g} x {ext[1]:g} x {ext[2]:g} {unit}); "
                             "a carton needs a 3D product")
    return scaled(shape, factor, kind == "stl") if factor != 1.0 else shape


def as_shape(product: Any, units: str = "mm") -> "Shape":
    """A build123d shape from a path, a build123d shape, a CadQuery shape or
    Workplane, or a raw ``TopoDS_Shape`` (checked as :func:`read_product` checks files).

    Raises:
        TypeError: anything else.
        CartonistError: a shape that is not a usable product.
    """
    from cartonist.kernel.products import as_build123d

    if isinstance(product, (str, os.PathLike)):
        return read_product(product, units)
    found = as_build123d(product)
    if found is None:
        raise TypeError(f"product must be a file path or a shape, got {type(product).__name__}")
    shape, mesh = found
    return _checked(shape, "stl" if mesh else "shape", "product", units)


# -- bounding boxes --------------------------------------------------------------
@dataclass(frozen=True)
class ProductBox:
    """A bounding box of a product.

    Attributes:
        extent: sizes along the box's axes (mm), in carton order (length, width, height).
        center: the box's centre in product coordinates.
        axes: 3 x 3 rotation whose columns are the box's axes in product
            coordinates (the identity for an axis-aligned box).
        oriented: whether the box came from the oriented search.
    """

    extent: tuple[float, float, float]
    center: tuple[float, float, float]
    axes: np.ndarray = field(repr=False)
    oriented: bool = False

    @property
    def volume(self) -> float:
        return float(np.prod(self.extent))


def _unit_rows(v: np.ndarray) -> np.ndarray:
    n = np.linalg.norm(v, axis=1)
    v = v[n > 1e-12] / n[n > 1e-12, None]
    # one of each +-pair, then unique
    flip = (v[:, 0] < -1e-12) | ((np.abs(v[:, 0]) <= 1e-12) & ((v[:, 1] < -1e-12) | ((np.abs(v[:, 1]) <= 1e-12) & (v[:, 2] < 0))))
    v = np.where(flip[:, None], -v, v)
    return np.unique(np.round(v, 9), axis=0)


def _plane_basis(n: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    a = np.array([1.0, 0, 0]) if abs(n[0]) < 0.9 else np.array([0, 1.0, 0])
    u = np.cross(n, a)
    u /= np.linalg.norm(u)
    return u, np.cross(n, u)


def _min_rectangle(p2: np.ndarray) -> tuple[float, np.ndarray]:
    """Minimal-area enclosing rectangle of 2D points: (area, unit direction of one side)."""
    from scipy.spatial import ConvexHull, QhullError

    try:
        hull = p2[ConvexHull(p2).vertices]
    except (QhullError, ValueError):
        hull = p2
    e = np.roll(hull, -1, axis=0) - hull
    ln = np.linalg.norm(e, axis=1)
    e = e[ln > 1e-12] / ln[ln > 1e-12, None]
    if not len(e):
        return 0.0, np.array([1.0, 0.0])
    perp = np.column_stack([-e[:, 1], e[:, 0]])
    pu, pv = hull @ e.T, hull @ perp.T
    areas = (pu.max(axis=0) - pu.min(axis=0)) * (pv.max(axis=0) - pv.min(axis=0))
    k = int(np.argmin(areas))
    return float(areas[k]), e[k]


def _frame_for(n: np.ndarray, pts: np.ndarray) -> tuple[float, np.ndarray]:
    """The smallest box with one axis along ``n``: (volume, rotation with columns = axes)."""
    u, v = _plane_basis(n)
    area, d = _min_rectangle(np.column_stack([pts @ u, pts @ v]))
    a1 = d[0] * u + d[1] * v
    a2 = np.cross(n, a1)
    h = pts @ n
    return area * float(h.max() - h.min()), np.column_stack([a1, a2, n])


def _volume(r: np.ndarray, pts: np.ndarray) -> float:
    q = pts @ r
    return float(np.prod(q.max(axis=0) - q.min(axis=0)))


#: the 24 proper rotations that permute and flip the axes
_SIGNED_PERMUTATIONS = [np.diag(s) @ np.eye(3)[list(p)]
                        for p in itertools.permutations(range(3)) for s in itertools.product((1, -1), repeat=3)
                        if np.linalg.det(np.diag(s) @ np.eye(3)[list(p)]) > 0]


def _nearest_world(r: np.ndarray) -> np.ndarray:
    """``r`` with its columns permuted and flipped to lie closest to x, y and z."""
    best = max(_SIGNED_PERMUTATIONS, key=lambda q: float(np.trace(r @ q)))
    return r @ best


def oriented_axes(shape: "Shape") -> np.ndarray:
    """Axes (columns of a rotation) of the minimal-volume oriented box found (see the module docstring)."""
    from scipy.spatial import ConvexHull, QhullError

    from cartonist.kernel.products import hull_points, occ_obb

    pts = hull_points(shape)
    try:
        hull = ConvexHull(pts)
    except (QhullError, ValueError):
        raise CartonistError("the product's points span no volume; it is flat") from None
    hp = pts[hull.vertices]
    cands = [np.eye(3)]
    occ = occ_obb(shape)
    if occ is not None:
        cands.append(occ)
    normals = _unit_rows(hull.equations[:, :3])
    simplices = hull.simplices
    edges = np.vstack([pts[simplices[:, a]] - pts[simplices[:, b]] for a, b in ((0, 1), (1, 2), (2, 0))])
    edirs = _unit_rows(edges)
    best_v, best_r = min(((_volume(r, hp), r) for r in cands), key=lambda t: t[0])
    for family in (normals, edirs):
        if len(family) > MAX_DIRECTIONS:  # an evenly spread subset
            family = family[np.linspace(0, len(family) - 1, MAX_DIRECTIONS).astype(int)]
        for n in family:
            vol, r = _frame_for(n, hp)
            if vol < best_v * (1 - 1e-12):
                best_v, best_r = vol, r
    r = _nearest_world(best_r)
    u, _, vt = np.linalg.svd(r)  # re-orthonormalize
    r = u @ vt
    if np.linalg.det(r) < 0:  # pragma: no cover - proper by construction
        r[:, 2] = -r[:, 2]
    return r


def bounding_box(shape: "Shape", oriented: bool = False) -> ProductBox:
    """The product's axis-aligned box, or its minimal-volume oriented box.

    >>> from build123d import Axis, Box
    >>> tilted = Box(40, 30, 20).rotate(Axis.Z, 30).rotate(Axis.X, 20)
    >>> [round(v, 6) for v in bounding_box(tilted, oriented=True).extent]
    [40.0, 30.0, 20.0]
    >>> bounding_box(tilted).volume > 40 * 30 * 20
    True
    """
    from cartonist.kernel.products import box_in_frame

    r = oriented_axes(shape) if oriented else np.eye(3)
    ext, c_local = box_in_frame(shape, r if oriented else None)
    center = r @ c_local
    r = frozen(r)
    return ProductBox(ext, (float(center[0]), float(center[1]), float(center[2])), r, bool(oriented))


def _rigid(r: np.ndarray, t=(0.0, 0.0, 0.0)) -> np.ndarray:
    m = np.eye(4)
    m[:3, :3] = r
    m[:3, 3] = t
    return m


def _round_up(v: float) -> float:
    return math.ceil((v - DIM_NOISE) / DIM_STEP - 1e-9) * DIM_STEP


def check_clearance(clearance: Any) -> float:
    """``clearance`` as a float, or ValueError unless finite and in ``[0, MAX_CLEARANCE]`` mm."""
    if isinstance(clearance, bool) or not isinstance(clearance, (int, float, np.integer, np.floating)):
        raise TypeError(f"clearance must be a number of mm, got {clearance!r}")
    c = float(clearance)
    if not math.isfinite(c) or c < 0 or c > MAX_CLEARANCE:
        raise CartonistError(f"clearance must be a finite number of mm in [0, {MAX_CLEARANCE:g}], got {clearance!r}")
    return c


def inside_dims(box: ProductBox, clearance: float) -> Dims:
    """The carton's inside box: ``extent + 2 * clearance`` per axis, rounded up to 0.01 mm.

    >>> import numpy as np
    >>> inside_dims(ProductBox((40.0, 30.0, 19.9999999), (0, 0, 0), np.eye(3)), 2.5).as_tuple()
    (45.0, 35.0, 25.0)
    """
    c = check_clearance(clearance)
    return Dims(*(round(_round_up(e + 2 * c), 6) for e in box.extent))


# -- fitting ---------------------------------------------------------------------
@dataclass(frozen=True, eq=False)
class FitResult:
    """A carton fitted around a product.

    Attributes:
        product: the product (build123d shape, product coordinates).
        box: its bounding box.
        clearance: mm on every side.
        dims: the carton's inside dimensions.
        pattern: the carton.
        placement: 4 x 4 rigid motion from product coordinates into the closed
            carton's frame (inside box ``[0, L] x [0, W] x [0, H]``), the
            product's box centred in the carton's.
    """

    product: "Shape"
    box: ProductBox
    clearance: float
    dims: Dims
    pattern: Pattern
    placement: np.ndarray = field(repr=False)

    @property
    def carton(self) -> "Carton":
        """The carton as a :class:`cartonist.api.carton.Carton`."""
        from cartonist import Carton  # the public API, loaded lazily by the package

        return Carton.from_pattern(self.pattern)

    @cached_property
    def _product_brep(self) -> "Shape":
        """The product as B-rep (an STL mesh sewn into a solid)."""
        from cartonist.kernel.products import product_brep

        return product_brep(self.product, 1e-5 * max(1.0, max(self.box.extent)))

    def placed_product(self) -> "Compound":
        """The product moved into the carton's frame, labelled ``product``."""
        from cartonist.kernel.products import placed_product

        return placed_product(self._product_brep, self.placement, PRODUCT_COLOR)

    def assembly(self, t: float | str | None = None) -> "Compound":
        """``fit``: the carton's assembly (closed, or at fold time ``t``; boards for a
        design with a board) and the placed product."""
        from cartonist.kernel.assembly import assembly
        from cartonist.kernel.products import fit_assembly

        return fit_assembly(assembly(self.pattern, t), self.placed_product())

    def step_bytes(self, t: float | str | None = None) -> bytes:
        """A reproducible STEP file of :meth:`assembly`."""
        return fit_step_bytes(self, t)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready facts: product extent and box, clearance, inside dimensions, placement."""
        return {
            "format": "cartonist-fit", "version": 1,
            "extent": list(self.box.extent), "oriented": self.box.oriented,
            "box_center": list(self.box.center), "box_axes": np.asarray(self.box.axes).T.tolist(),
            "clearance": self.clearance,
            "dims": {"length": self.dims.length, "width": self.dims.width, "height": self.dims.height},
            "placement": np.round(self.placement, 12).tolist(),
            "seed": self.pattern.design.seed,
        }


def placement_matrix(box: ProductBox, dims: Dims) -> np.ndarray:
    """Product coordinates -> carton frame, the box centred in ``[0, L] x [0, W] x [0, H]``."""
    r = np.asarray(box.axes, float)
    half = np.array(dims.as_tuple()) / 2
    return frozen(_rigid(r.T, half - r.T @ np.array(box.center)))


def fit_product(product: Any, clearance: float = 2.0, *, oriented: bool = False, seed: int = 0,
                target: Mapping[str, float] | None = None, weights: Mapping[str, float] | None = None,
                space: Any = None, samples: int = 200, workers: int | None = 1, units: str = "mm",
                board: Any = None, caliper: float | None = None) -> FitResult:
    """Fit a carton around ``product`` (a file path or a shape, see :func:`as_shape`).

    Without ``target`` the carton is :func:`cartonist.synthesize` for the
    inside box with ``seed``. With ``target`` (normalized metrics, as for
    :meth:`DesignSpace.query`) it is picked from ``space`` (a
    :class:`~cartonist.space.space.DesignSpace` or ``.ctn`` path built for exactly
    this inside box) or, without one, from a space of ``samples`` designs built
    on the spot from ``seed``. ``units`` are the product's length units
    (``mm``, ``in`` or ``m``); the carton is always in mm. ``board`` (a
    :class:`~cartonist.model.board.Board` or preset name) and ``caliper`` give
    the board: the dieline is compensated for it, so the *inside* is the
    product's box plus the clearance whatever the board.

    Raises:
        ValueError: a bad product, clearance, target, or a space for another box.
    """
    from cartonist.make.synthesis import synthesize
    from cartonist.model.board import as_board

    c = check_clearance(clearance)
    the_board = as_board(board, caliper=caliper)
    if not isinstance(oriented, bool):
        raise TypeError("oriented must be True or False")
    shape = as_shape(product, units)
    box = bounding_box(shape, oriented)
    dims = inside_dims(box, c)
    if target is None:
        if space is not None or weights is not None:
            raise CartonistError("a space or weights need a target")
        pattern = synthesize(dims, seed=seed, board=the_board)
    else:
        pattern = _pick(dims, target, weights, space, seed, samples, workers, the_board)
    return FitResult(shape, box, c, dims, pattern, placement_matrix(box, dims))


def _pick(dims: Dims, target: Mapping[str, float], weights: Mapping[str, float] | None, space: Any, seed: int,
          samples: int, workers: int | None, board=None) -> Pattern:
    from cartonist.space.space import DesignSpace

    if space is None:
        if isinstance(samples, bool) or not isinstance(samples, int) or not 1 <= samples <= 1_000_000:
            raise CartonistError(f"samples must be an integer in [1, 1000000], got {samples!r}")
        names = tuple(dict.fromkeys(list(target) + ["efficiency", "ease", "stability"]))
        space = DesignSpace.build(dims, n=samples, seed=seed, workers=workers, progress=False, metrics=names,
                                  board=board)
    elif not isinstance(space, DesignSpace):
        space = DesignSpace.load(space)
    if any(abs(a - b) > 1e-6 for a, b in zip(space.dims.as_tuple(), dims.as_tuple())):
        raise CartonistError(f"the space is for a {space.dims} mm box, but the product needs {dims} mm inside")
    match = space.query(dict(target), weights, k=1)[0]
    pattern = match.pattern
    if board is not None and pattern.design.board != board:  # a space of another board: the same design in this one
        from cartonist.layout.build import build_pattern

        pattern = build_pattern(space.design_in(match.index, board))
    return pattern


def fit_step_bytes(fit: FitResult, t: float | str | None = None) -> bytes:
    """``folded.step`` with the product: root ``fit`` holding ``carton`` and ``product``."""
    from cartonist.exchange.step import export_root

    return export_root(fit.assembly(t))
