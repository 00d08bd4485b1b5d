"""Convex polygonal regions, as vertices and as half-planes ``A q <= b``."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import cached_property
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.optimize import linprog
from scipy.spatial import ConvexHull, HalfspaceIntersection

from .._common.errors import AgentError, RegionError
from .._common.validation import as_points, check_finite, describe_indices, fmt_point

__all__ = ["MIN_WIDTH_RTOL_COORD", "MIN_WIDTH_RTOL_SIZE", "EdgeFrames", "LocalFrame", "Region", "random_points"]

#: Relative tolerance (to the region's diameter) under which a vertex counts as
#: collinear with its neighbours or as a repeat of the previous one.
_COLLINEAR_RTOL = 1e-12

#: The one rule for regions too small to use, shared by both constructors: the width
#: ``2 area / perimeter`` (between the inradius and twice it) must exceed
#: ``MIN_WIDTH_RTOL_SIZE`` times the diameter (aspect ratios up to about 1e10) and
#: ``MIN_WIDTH_RTOL_COORD`` times the largest vertex coordinate, so that the region is
#: hundreds of floating-point spacings across wherever it lies.
MIN_WIDTH_RTOL_SIZE = 1e-10
MIN_WIDTH_RTOL_COORD = 1e-13
#: Diameters outside this range would overflow or underflow squared lengths.
_SCALE_RANGE = (1e-100, 1e100)


def _readonly(arr: NDArray[np.float64]) -> NDArray[np.float64]:
    arr = np.array(arr, dtype=float)
    arr.setflags(write=False)
    return arr


def _cross(a: NDArray[np.float64], b: NDArray[np.float64]) -> NDArray[np.float64]:
    return a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]


def _halfplanes_from_ccw(vertices: NDArray[np.float64]) -> tuple[NDArray, NDArray]:
    """Unit outward normals and offsets of the edges of a CCW polygon."""
    edge = np.roll(vertices, -1, axis=0) - vertices
    normal = np.column_stack([edge[:, 1], -edge[:, 0]])
    normal /= np.linalg.norm(normal, axis=1, keepdims=True)
    return normal, np.einsum("ij,ij->i", normal, vertices)


def _chebyshev(A: NDArray[np.float64], b: NDArray[np.float64]) -> tuple[NDArray[np.float64], float, bool]:
    """Chebyshev centre of ``{q : A q <= b}`` (unit rows): ``(centre, radius, solved)``.

    Maximises ``r`` subject to ``A x + r <= b``. Call it in a local, scaled frame (``b``
    of order one): HiGHS's tolerances are absolute.
    """
    res = linprog(c=[0, 0, -1], A_ub=np.column_stack([A, np.ones(len(A))]), b_ub=b,
                  bounds=[(None, None)] * 3, method="highs")
    if res.status != 0 or res.x is None:
        return np.full(2, np.nan), float("nan"), False
    return np.asarray(res.x[:2]), float(res.x[2]), True


def _check_span(span: float) -> None:
    if not (_SCALE_RANGE[0] <= span <= _SCALE_RANGE[1]):
        raise RegionError(
            f"the region's extent is {span:.3g}; it must lie in [{_SCALE_RANGE[0]:g}, {_SCALE_RANGE[1]:g}] "
            "so that squared lengths stay in floating-point range (rescale the units)"
        )


def _check_size(vertices: NDArray[np.float64]) -> None:
    """The one rule for tiny regions (see :data:`MIN_WIDTH_RTOL_SIZE`), for both constructors."""
    _check_span(float(np.ptp(vertices, axis=0).max()))
    w = vertices - vertices.mean(axis=0)
    edge = np.roll(w, -1, axis=0) - w
    perimeter = float(np.sum(np.sqrt((edge**2).sum(1))))
    area = 0.5 * float(np.sum(_cross(w, np.roll(w, -1, axis=0))))
    diameter = float(np.sqrt(((w[:, None, :] - w[None, :, :]) ** 2).sum(-1).max()))
    width = 2.0 * area / perimeter
    coord = float(np.abs(vertices).max())
    need = max(MIN_WIDTH_RTOL_SIZE * diameter, MIN_WIDTH_RTOL_COORD * coord)
    if not width > need:
        why = (f"{MIN_WIDTH_RTOL_SIZE:g} x its diameter {diameter:.6g} (aspect ratio too large)"
               if MIN_WIDTH_RTOL_SIZE * diameter >= MIN_WIDTH_RTOL_COORD * coord else
               f"{MIN_WIDTH_RTOL_COORD:g} x its largest coordinate {coord:.6g} (too few floating-point "
               "spacings across; translate it nearer the origin)")
        raise RegionError(
            f"the region is too thin to use: its width 2 area / perimeter = {width:.6g} must exceed {why}"
        )


def _crossing_edges(w: NDArray[np.float64], tol: float) -> tuple[int, int, NDArray[np.float64]] | None:
    """First pair of non-adjacent edges of the closed polygon ``w`` that cross, touch or overlap.

    Edge ``j`` runs from corner ``j`` to corner ``j + 1``. Returns ``(i, j, point)`` or ``None``.
    """
    p = len(w)
    i, j = np.triu_indices(p, k=2)
    keep = ~((i == 0) & (j == p - 1))
    i, j = i[keep], j[keep]
    if not i.size:
        return None
    a, b = w, np.roll(w, -1, axis=0)
    ai, bi, aj, bj = a[i], b[i], a[j], b[j]
    di, dj = bi - ai, bj - aj
    li, lj = np.sqrt((di**2).sum(1)), np.sqrt((dj**2).sum(1))
    o1, o2 = _cross(di, aj - ai), _cross(di, bj - ai)  # sides of edge j's ends w.r.t. edge i
    o3, o4 = _cross(dj, ai - aj), _cross(dj, bi - aj)
    ti, tj = tol * li, tol * lj
    proper = (((o1 > ti) & (o2 < -ti)) | ((o1 < -ti) & (o2 > ti))) & (
        ((o3 > tj) & (o4 < -tj)) | ((o3 < -tj) & (o4 > tj)))

    def on(point: NDArray, start: NDArray, d: NDArray, length: NDArray, side: NDArray) -> NDArray:
        along = np.einsum("ij,ij->i", point - start, d)
        return (np.abs(side) <= tol * length) & (along >= -tol * length) & (along <= length**2 + tol * length)

    touch = on(aj, ai, di, li, o1) | on(bj, ai, di, li, o2) | on(ai, aj, dj, lj, o3) | on(bi, aj, dj, lj, o4)
    hit = np.flatnonzero(proper | touch)
    if not hit.size:
        return None
    h = int(hit[0])
    if proper[h]:
        s = o1[h] / (o1[h] - o2[h])
        point = aj[h] + s * dj[h]
    else:
        cands = [pt for pt, ok in ((aj[h], on(aj[h:h + 1], ai[h:h + 1], di[h:h + 1], li[h:h + 1], o1[h:h + 1])[0]),
                                   (bj[h], on(bj[h:h + 1], ai[h:h + 1], di[h:h + 1], li[h:h + 1], o2[h:h + 1])[0]),
                                   (ai[h], True)) if ok]
        point = cands[0]
    return int(i[h]), int(j[h]), point


class LocalFrame(NamedTuple):
    """The region in a frame centred on :attr:`Region.center` (what the tessellation works in).

    Attributes
    ----------
    origin : ndarray, shape (2,)
        The frame's origin, :attr:`Region.center` (units of length).
    b_local : ndarray, shape (m,)
        The half-planes' offsets in the frame: ``A (q - origin) <= b_local``.
    start : ndarray, shape (p, 2)
        Each boundary edge's first corner, relative to ``origin``.
    tangent : ndarray, shape (p, 2)
        Unit tangent of each edge, counter-clockwise.
    length : ndarray, shape (p,)
        Length of each edge.
    normal : ndarray, shape (p, 2)
        Unit outward normal of each edge.
    offset : ndarray, shape (p,)
        ``<normal_j, start_j>``: edge ``j``'s line is ``<normal_j, q> = offset_j`` in the frame.

    Examples
    --------
    >>> frame = Region.rectangle(0, 0, 2, 1).local_frame
    >>> frame.origin.tolist(), frame.normal[0].tolist(), frame.offset.tolist()
    ([1.0, 0.5], [0.0, -1.0], [0.5, 1.0, 0.5, 1.0])
    """

    origin: NDArray[np.float64]
    b_local: NDArray[np.float64]
    start: NDArray[np.float64]
    tangent: NDArray[np.float64]
    length: NDArray[np.float64]
    normal: NDArray[np.float64]
    offset: NDArray[np.float64]


class EdgeFrames(NamedTuple):
    """Per boundary edge ``j`` (from ``vertices[j]`` to ``vertices[j + 1]``), in the caller's frame.

    Attributes
    ----------
    start : ndarray, shape (p, 2)
        The edge's first corner.
    tangent : ndarray, shape (p, 2)
        Unit tangent, counter-clockwise.
    length : ndarray, shape (p,)
        Length.
    normal : ndarray, shape (p, 2)
        Unit outward normal.
    offset : ndarray, shape (p,)
        ``<normal_j, q> = offset_j`` on the edge's line.

    Examples
    --------
    >>> Region.rectangle(0, 0, 2, 1).edge_frames.offset.tolist()
    [0.0, 2.0, 1.0, 0.0]
    """

    start: NDArray[np.float64]
    tangent: NDArray[np.float64]
    length: NDArray[np.float64]
    normal: NDArray[np.float64]
    offset: NDArray[np.float64]


@dataclass(frozen=True, eq=False)
class Region:
    """A bounded convex polygon ``{q : A q <= b}`` with non-empty interior.

    Parameters
    ----------
    A : array_like, shape (m, 2)
        Outward normals of the half-planes. Rows are normalised to unit length.
    b : array_like, shape (m,)
        Offsets, rescaled with their rows of ``A``.

    Attributes
    ----------
    A : ndarray, shape (m, 2)
        Unit outward normals.
    b : ndarray, shape (m,)
        Offsets: the signed distance of each edge line from the origin.
    vertices : ndarray, shape (p, 2)
        Corners in counter-clockwise order.
    area : float
        Area of the polygon (units of length squared).

    Notes
    -----
    Geometry is computed in a local frame centred on :attr:`center` (the mean of the
    corners), so a region far from the origin is as accurate as one at it: coordinates
    ``c + x`` with ``|x| << |c|`` lose nothing when ``c`` is subtracted. Both constructors
    apply one size rule (:data:`MIN_WIDTH_RTOL_SIZE`, :data:`MIN_WIDTH_RTOL_COORD`).

    Raises
    ------
    RegionError
        If the half-planes are not finite, do not bound the plane, or leave an empty
        or zero-area set, or a region too thin to resolve.

    Examples
    --------
    >>> r = Region.from_vertices([(0, 0), (0, 1), (2, 1), (2, 0)])   # clockwise is fine
    >>> r.vertices
    array([[0., 0.],
           [2., 0.],
           [2., 1.],
           [0., 1.]])
    >>> r.area
    2.0
    >>> r.slack([(1.0, 0.25)])
    array([[0.25, 1.  , 0.75, 1.  ]])
    >>> Region([[-1, 0], [0, -1], [1, 1]], [0, 0, 1]).area   # x, y >= 0, x + y <= 1
    0.5
    >>> Region.rectangle(1e8, 1e8, 1e8 + 1, 1e8 + 1).area   # far from the origin
    1.0
    """

    A: NDArray[np.float64]
    b: NDArray[np.float64]
    vertices: NDArray[np.float64] = field(init=False, repr=False)
    _b_local: NDArray[np.float64] = field(init=False, repr=False)

    def __post_init__(self) -> None:
        A = np.asarray(self.A, dtype=float)
        b = np.asarray(self.b, dtype=float).ravel()
        if A.ndim != 2 or A.shape[1] != 2:
            raise RegionError(f"A must have shape (m, 2); got shape {A.shape}")
        if b.shape != (A.shape[0],):
            raise RegionError(f"b must have shape ({A.shape[0]},) to match A; got {b.shape}")
        check_finite("A", A, RegionError)
        check_finite("b", b[:, None], RegionError)
        norm = np.linalg.norm(A, axis=1)
        if np.any(norm == 0):
            raise RegionError(f"A has zero rows {np.flatnonzero(norm == 0).tolist()}; "
                              "each row must be a non-zero normal")
        A, b = A / norm[:, None], b / norm
        vertices = _vertices_of_halfplanes(A, b)
        _check_size(vertices)
        object.__setattr__(self, "A", _readonly(A))
        object.__setattr__(self, "b", _readonly(b))
        object.__setattr__(self, "vertices", _readonly(vertices))
        object.__setattr__(self, "_b_local", _readonly(b - A @ vertices.mean(axis=0)))

    @classmethod
    def from_vertices(cls, vertices: ArrayLike) -> Region:
        """Build a region from the corners of a convex polygon, in either orientation.

        Repeated and collinear corners are dropped, so each half-plane is one real edge.
        Every test runs in a frame centred on the corners' mean, so a valid region far
        from the origin is accepted and a bad one gets the right message.

        Parameters
        ----------
        vertices : array_like, shape (p, 2)
            Corners in order around the polygon (CW or CCW), not repeated at the end.

        Raises
        ------
        RegionError
            Fewer than three distinct corners, zero area, NaN/inf, a self-intersecting
            polygon or a vertex list that goes round more than once (the message names
            two edges that cross), a non-convex polygon (the message names the first
            reflex corner), or a region too thin to resolve.

        Examples
        --------
        >>> try:
        ...     Region.from_vertices([(0, 0), (2, 0), (2, 2), (0, 2), (0, 0), (2, 0), (2, 2), (0, 2)])
        ... except RegionError as err:
        ...     print(str(err)[:80])
        vertices do not form a simple polygon: edge 0 (corner 0 to 1) and edge 3 (corner
        """
        v = as_points("vertices", vertices, RegionError)
        if len(v) < 3:
            raise RegionError(f"vertices must hold at least 3 distinct corners; got {len(v)}")
        origin = v.mean(axis=0)
        w = v - origin  # local frame: exact for corners near a far-away origin
        scale = float(np.ptp(w, axis=0).max())
        if not scale > 0:
            raise RegionError("vertices must hold at least 3 distinct corners; all of them coincide")
        _check_span(scale)
        tol = _COLLINEAR_RTOL * scale
        index = np.arange(len(w))
        keep = np.sqrt(((w - np.roll(w, 1, axis=0)) ** 2).sum(1)) > tol
        w, index = w[keep], index[keep]
        if len(w) < 3:
            raise RegionError(f"vertices must hold at least 3 distinct corners; got {len(w)}")
        crossing = _crossing_edges(w, _COLLINEAR_RTOL)
        if crossing is not None:
            i, j, point = crossing
            c = [int(index[k % len(index)]) for k in (i, i + 1, j, j + 1)]
            raise RegionError(
                f"vertices do not form a simple polygon: edge {c[0]} (corner {c[0]} to {c[1]}) and edge "
                f"{c[2]} (corner {c[2]} to {c[3]}) meet at {fmt_point(point + origin)}; list each corner once, "
                "in order around a convex polygon"
            )
        signed = 0.5 * float(np.sum(_cross(w, np.roll(w, -1, axis=0))))
        if abs(signed) <= tol * scale:
            raise RegionError(f"vertices enclose zero area (signed area {signed!r})")
        if signed < 0:  # reverse to CCW, keeping the caller's first corner first
            w, index = np.roll(w[::-1], 1, axis=0), np.roll(index[::-1], 1)
        e_in = w - np.roll(w, 1, axis=0)
        e_out = np.roll(w, -1, axis=0) - w
        turn = _cross(e_in, e_out)
        turn_tol = _COLLINEAR_RTOL * np.linalg.norm(e_in, axis=1) * np.linalg.norm(e_out, axis=1)
        if np.any(turn < -turn_tol):
            k = int(np.flatnonzero(turn < -turn_tol)[0])
            raise RegionError(
                f"vertices do not form a convex polygon: corner {int(index[k])} at {fmt_point(w[k] + origin)} "
                "is reflex (turns the wrong way); coverage-ctrl needs a convex region"
            )
        w = w[turn > turn_tol]
        corners = w + origin
        _check_size(corners)
        A, _ = _halfplanes_from_ccw(w)
        self = object.__new__(cls)
        object.__setattr__(self, "A", _readonly(A))
        object.__setattr__(self, "b", _readonly(np.einsum("ij,ij->i", A, corners)))
        object.__setattr__(self, "vertices", _readonly(corners))
        object.__setattr__(self, "_b_local", _readonly(np.einsum("ij,ij->i", A, corners - corners.mean(axis=0))))
        return self

    @classmethod
    def rectangle(cls, x0: float, y0: float, x1: float, y1: float) -> Region:
        """The axis-aligned rectangle ``[x0, x1] x [y0, y1]``.

        >>> Region.rectangle(0, 0, 4, 3).area
        12.0
        """
        if not (x1 > x0 and y1 > y0):
            raise RegionError(f"rectangle needs x0 < x1 and y0 < y1; got ({x0}, {y0}, {x1}, {y1})")
        return cls.from_vertices([(x0, y0), (x1, y0), (x1, y1), (x0, y1)])

    @property
    def m(self) -> int:
        """Number of half-planes."""
        return int(self.A.shape[0])

    @cached_property
    def area(self) -> float:
        v = self.vertices - self.vertices.mean(axis=0)
        return 0.5 * float(np.sum(_cross(v, np.roll(v, -1, axis=0))))

    @cached_property
    def diameter(self) -> float:
        """Largest distance between two corners (units of length)."""
        d = self.vertices[:, None, :] - self.vertices[None, :, :]
        return float(np.sqrt((d**2).sum(-1).max()))

    @cached_property
    def local_frame(self) -> LocalFrame:
        """The region in a frame centred on :attr:`center` (:class:`LocalFrame`): per edge as
        :attr:`edge_frames`, with ``start`` and ``offset`` relative to ``origin``. Tessellation
        works in this frame."""
        origin = self.center
        start = self.vertices - origin
        tangent = np.roll(start, -1, axis=0) - start
        length = np.sqrt((tangent**2).sum(1))
        tangent = tangent / length[:, None]
        normal = np.column_stack([tangent[:, 1], -tangent[:, 0]])
        frames = LocalFrame(origin, self._b_local, start, tangent, length, normal, np.einsum("ij,ij->i", normal, start))
        for arr in frames:
            arr.setflags(write=False)
        return frames

    @cached_property
    def edge_frames(self) -> EdgeFrames:
        """Per edge ``j`` (from ``vertices[j]`` to ``vertices[j + 1]``), in the caller's frame:
        :class:`EdgeFrames`."""
        frame = self.local_frame
        frames = EdgeFrames(self.vertices, frame.tangent, frame.length, frame.normal,
                            frame.offset + frame.normal @ frame.origin)
        for arr in frames:
            arr.setflags(write=False)
        return frames

    @cached_property
    def inradius(self) -> float:
        """Radius of the largest inscribed disc (units of length)."""
        scale = float(np.abs(self._b_local).max())
        _, r, _ = _chebyshev(self.A, self._b_local / scale)
        return r * scale

    @cached_property
    def center(self) -> NDArray[np.float64]:
        """Mean of the corners: a point strictly inside, used as a reference."""
        c = self.vertices.mean(axis=0)
        c.setflags(write=False)
        return c

    def slack(self, points: ArrayLike) -> NDArray[np.float64]:
        """Distances ``b - A q`` of points to every edge line, shape (n, m).

        Positive inside, zero on an edge line, negative outside. Computed in the local
        frame, so it is accurate to rounding of the region's size, wherever it lies.
        """
        q = as_points("points", points)
        return self._b_local[None, :] - (q - self.center) @ self.A.T

    def require_inside(self, points: ArrayLike, what: str = "points") -> NDArray[np.float64]:
        """Return :meth:`slack` of ``points``, raising unless every point is strictly inside.

        Raises
        ------
        AgentError
            Naming the offending agents, the first one's position and its slack.
        """
        q = as_points(what, points, AgentError)
        s = self.slack(q)
        worst = s.min(axis=1)
        bad = np.flatnonzero(worst <= 0)
        if bad.size:
            i = int(bad[0])
            raise AgentError(
                f"{what} must lie strictly inside the region; agent(s) {describe_indices(bad)} do not "
                f"(agent {i} at {fmt_point(q[i])} has slack {worst[i]:.6g}, must be > 0)",
                bad,
            )
        return s

    def contains(self, points: ArrayLike) -> NDArray[np.bool_]:
        """Whether each point lies strictly inside, shape (n,)."""
        return np.all(self.slack(points) > 0, axis=1)

    def to_shapely(self):  # -> shapely.Polygon
        """The region as a :class:`shapely.Polygon` (for plots and cross-checks)."""
        import shapely

        return shapely.Polygon(self.vertices)

    def __repr__(self) -> str:
        corners = ", ".join(f"({x:g}, {y:g})" for x, y in self.vertices)
        return f"Region.from_vertices([{corners}])"


def _vertices_of_halfplanes(A: NDArray[np.float64], b: NDArray[np.float64]) -> NDArray[np.float64]:
    """Corners (CCW) of ``{q : A q <= b}``, checking it is bounded and has interior.

    Works in a local, scaled frame: ``origin`` is the least-squares solution of
    ``A x = b`` (near the region, wherever it lies) and lengths are divided by the
    largest local offset, so the LP's absolute tolerances see numbers of order one.
    """
    if A.shape[0] < 3:
        raise RegionError(f"a bounded region needs at least 3 half-planes; got {A.shape[0]}")
    # Bounded iff the normals leave no angular gap of pi or more.
    ang = np.sort(np.arctan2(A[:, 1], A[:, 0]))
    gaps = np.diff(np.concatenate([ang, ang[:1] + 2 * np.pi]))
    if gaps.max() >= np.pi - 1e-12:
        raise RegionError(
            "the half-planes A q <= b do not bound a region: their normals leave an angular "
            f"gap of {np.degrees(gaps.max()):.1f} degrees (must be < 180)"
        )
    origin = np.linalg.lstsq(A, b, rcond=None)[0]
    b_loc = b - A @ origin
    scale = float(np.abs(b_loc).max())
    if scale > 0:
        _check_span(scale)
    else:
        raise RegionError("the half-planes A q <= b leave an empty or zero-area set "
                          "(they all pass through one point)")
    centre, radius, solved = _chebyshev(A, b_loc / scale)
    if not solved or radius <= 1e-12:
        raise RegionError(
            "the half-planes A q <= b leave an empty or zero-area set "
            f"(largest inscribed radius {radius * scale if solved else float('nan')!r}, must be > 0)"
        )
    hs = HalfspaceIntersection(np.column_stack([A, -b_loc / scale]), centre)
    pts = hs.intersections
    hull = ConvexHull(pts)
    return origin + scale * pts[hull.vertices]  # ConvexHull orders 2-D hull vertices counter-clockwise


class _SeparationGrid:
    """Accepted points bucketed in square cells no smaller than the separation: a candidate is compared
    with the points of its own and the eight neighbouring cells only (any point within the separation is
    there), so placing ``n`` points costs O(n), not O(n^2). The test is the one a comparison with every
    accepted point makes, ``hypot >= separation`` as ``numpy.linalg.norm`` computes it, so the points are
    the same."""

    def __init__(self, lo: NDArray[np.float64], hi: NDArray[np.float64], n: int, separation: float) -> None:
        span = float(np.max(hi - lo))
        # cells at least the separation (a hair more: index rounding never hides a neighbour) and at most
        # about 4 n of them over the bounding box
        self.cell = max(separation * (1 + 1e-9), span / (2 * np.sqrt(n) + 1))
        self.lo, self.separation = lo, separation
        self.points: list[tuple[float, float]] = []
        self.buckets: dict[tuple[int, int], list[int]] = {}

    def offer(self, p: NDArray[np.float64]) -> bool:
        """Accept ``p`` (and return True) if it is at least the separation from every accepted point."""
        x, y = float(p[0]), float(p[1])
        ix, iy = int((x - self.lo[0]) // self.cell), int((y - self.lo[1]) // self.cell)
        pts, sep = self.points, self.separation
        for jx in (ix - 1, ix, ix + 1):
            for jy in (iy - 1, iy, iy + 1):
                for k in self.buckets.get((jx, jy), ()):
                    dx, dy = pts[k][0] - x, pts[k][1] - y
                    if not math.sqrt(dx * dx + dy * dy) >= sep:  # correctly rounded, as np.sqrt
                        return False
        self.buckets.setdefault((ix, iy), []).append(len(pts))
        pts.append((x, y))
        return True


def random_points(
    region: Region,
    n: int,
    seed: int | np.random.Generator | None = None,
    *,
    margin: float = 0.0,
    min_separation: float = 0.0,
    max_tries: int = 1000,
) -> NDArray[np.float64]:
    """``n`` uniformly random points strictly inside ``region`` (seeded, reproducible).

    Parameters
    ----------
    region : Region
    n : int
        Number of points, >= 1.
    seed : int or numpy.random.Generator, optional
        Same seed, same points.
    margin : float, optional
        Minimum slack to every edge line (length units), >= 0.
    min_separation : float, optional
        Minimum distance between any two points (length units), >= 0.
    max_tries : int, optional
        Rejection-sampling rounds before giving up.

    Raises
    ------
    ValueError
        Bad arguments, or the constraints cannot be met (the region is too small
        for ``n`` points at that separation and margin).

    Examples
    --------
    >>> sq = Region.rectangle(0, 0, 1, 1)
    >>> p = random_points(sq, 5, seed=1, margin=0.1)
    >>> p.shape, bool(np.all(sq.slack(p) >= 0.1))
    ((5, 2), True)
    >>> bool(np.array_equal(p, random_points(sq, 5, seed=1, margin=0.1)))
    True
    """
    if not (isinstance(n, int | np.integer) and n >= 1):
        raise ValueError(f"n must be an integer >= 1; got {n!r}")
    if not (np.isfinite(margin) and margin >= 0):
        raise ValueError(f"margin must be finite and >= 0; got {margin!r}")
    if not (np.isfinite(min_separation) and min_separation >= 0):
        raise ValueError(f"min_separation must be finite and >= 0; got {min_separation!r}")
    rng = np.random.default_rng(seed)
    lo, hi = region.vertices.min(axis=0), region.vertices.max(axis=0)
    if min_separation == 0:
        out = np.empty((0, 2))
        for _ in range(max_tries):
            cand = rng.uniform(lo, hi, size=(max(4 * (n - len(out)), 16), 2))
            cand = cand[np.all(region.slack(cand) > margin, axis=1)]
            out = np.vstack([out, cand[: n - len(out)]])
            if len(out) == n:
                return out
    else:
        grid = _SeparationGrid(lo, hi, n, float(min_separation))
        for _ in range(max_tries):
            cand = rng.uniform(lo, hi, size=(max(4 * (n - len(grid.points)), 16), 2))
            cand = cand[np.all(region.slack(cand) > margin, axis=1)]
            for p in cand:  # sequential acceptance keeps the separation exact
                if len(grid.points) == n:
                    break
                grid.offer(p)
            if len(grid.points) == n:
                return np.array(grid.points, dtype=float).reshape(n, 2)
    raise ValueError(
        f"could not place n={n} points with margin={margin} and min_separation={min_separation} "
        f"in a region of area {region.area:.6g} after {max_tries} rounds; lower them"
    )
