"""Convex polygonal regions, as vertices and as half-planes ``A q <= b``."""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ._validation import as_points, check_finite, describe_indices, fmt_point
from .errors import AgentError, RegionError

__all__ = ["Region", "random_points"]

#: Relative tolerance (to the region's diameter) under which a vertex counts as
#: collinear with its neighbours or as a repeat of the previous one.
_COLLINEAR_RTOL = 1e-12


def _readonly(arr: NDArray[np.float64]) -> NDArray[np.float64]:
    arr = np.array(arr, dtype=float)
    arr.setflags(write=False)
    return arr


def _halfplanes_from_ccw(vertices: NDArray[np.float64]) -> tuple[NDArray, NDArray]:
    """Unit outward normals and offsets of the edges of a CCW polygon."""
    edge = np.roll(vertices, -1, axis=0) - vertices
    normal = np.column_stack([edge[:, 1], -edge[:, 0]])
    normal /= np.linalg.norm(normal, axis=1, keepdims=True)
    return normal, np.einsum("ij,ij->i", normal, vertices)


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

    Raises
    ------
    RegionError
        If the half-planes are not finite, do not bound the plane, or leave an empty
        or zero-area set.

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
    """

    A: NDArray[np.float64]
    b: NDArray[np.float64]
    vertices: NDArray[np.float64] = field(init=False, repr=False)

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
        object.__setattr__(self, "A", _readonly(A))
        object.__setattr__(self, "b", _readonly(b))
        object.__setattr__(self, "vertices", _readonly(_vertices_of_halfplanes(A, b)))

    @classmethod
    def from_vertices(cls, vertices: ArrayLike) -> Region:
        """Build a region from the corners of a convex polygon, in either orientation.

        Repeated and collinear corners are dropped, so each half-plane is one real edge.

        Parameters
        ----------
        vertices : array_like, shape (p, 2)
            Corners in order around the polygon (CW or CCW), not repeated at the end.

        Raises
        ------
        RegionError
            Fewer than three distinct corners, zero area, NaN/inf, or a non-convex
            polygon (the message names the first reflex corner).
        """
        v = as_points("vertices", vertices, RegionError)
        scale = float(np.ptp(v, axis=0).max()) if len(v) else 0.0
        tol = _COLLINEAR_RTOL * max(scale, np.finfo(float).tiny)
        keep = np.linalg.norm(v - np.roll(v, 1, axis=0), axis=1) > tol
        v = v[keep] if keep.any() else v[:1]
        if len(v) < 3:
            raise RegionError(f"vertices must hold at least 3 distinct corners; got {len(v)}")
        signed = 0.5 * float(np.sum(v[:, 0] * np.roll(v[:, 1], -1) - np.roll(v[:, 0], -1) * v[:, 1]))
        if abs(signed) <= tol * scale:
            raise RegionError(f"vertices enclose zero area (signed area {signed!r})")
        index = np.arange(len(v))
        if signed < 0:  # reverse to CCW, keeping the caller's first corner first
            v, index = np.roll(v[::-1], 1, axis=0), np.roll(index[::-1], 1)
        e_in = v - np.roll(v, 1, axis=0)
        e_out = np.roll(v, -1, axis=0) - v
        turn = e_in[:, 0] * e_out[:, 1] - e_in[:, 1] * e_out[:, 0]
        turn_tol = tol * np.linalg.norm(e_in, axis=1) * np.linalg.norm(e_out, axis=1) / max(scale, tol)
        if np.any(turn < -turn_tol):
            bad = int(index[np.flatnonzero(turn < -turn_tol)[0]])
            raise RegionError(
                f"vertices do not form a convex polygon: corner {bad} at {fmt_point(v[index == bad][0])} "
                "is reflex (turns the wrong way); coverage-ctrl needs a convex region"
            )
        v = v[turn > turn_tol]
        A, b = _halfplanes_from_ccw(v)
        self = object.__new__(cls)
        object.__setattr__(self, "A", _readonly(A))
        object.__setattr__(self, "b", _readonly(b))
        object.__setattr__(self, "vertices", _readonly(v))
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
        return 0.5 * float(np.sum(v[:, 0] * np.roll(v[:, 1], -1) - np.roll(v[:, 0], -1) * v[:, 1]))

    @cached_property
    def diameter(self) -> float:
        """Largest distance between two corners (units of length)."""
        d = self.vertices[:, None, :] - self.vertices[None, :, :]
        return float(np.sqrt((d**2).sum(-1).max()))

    @cached_property
    def edge_frames(self) -> tuple[NDArray[np.float64], ...]:
        """Per edge ``j`` (from ``vertices[j]`` to ``vertices[j + 1]``): start, unit
        tangent, length, unit outward normal and offset, shapes (p, 2), (p, 2), (p,),
        (p, 2), (p,)."""
        start = self.vertices
        tangent = np.roll(start, -1, axis=0) - start
        length = np.linalg.norm(tangent, axis=1)
        tangent = tangent / length[:, None]
        normal = np.column_stack([tangent[:, 1], -tangent[:, 0]])
        frames = (start, tangent, length, normal, np.einsum("ij,ij->i", normal, start))
        for arr in frames:
            arr.setflags(write=False)
        return frames

    @cached_property
    def inradius(self) -> float:
        """Radius of the largest inscribed disc (units of length)."""
        from scipy.optimize import linprog

        res = linprog(c=[0, 0, -1], A_ub=np.column_stack([self.A, np.ones(self.m)]), b_ub=self.b,
                      bounds=[(None, None)] * 3, method="highs")
        return float(res.x[2])

    @cached_property
    def center(self) -> NDArray[np.float64]:
        """Mean of the corners: a point strictly inside, used as a reference."""
        return self.vertices.mean(axis=0)

    def slack(self, points: ArrayLike) -> NDArray[np.float64]:
        """Distances ``b - A q`` of points to every edge line, shape (n, m).

        Positive inside, zero on an edge line, negative outside.
        """
        q = as_points("points", points)
        return self.b[None, :] - q @ self.A.T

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
    """Corners (CCW) of ``{q : A q <= b}``, checking it is bounded and has interior."""
    from scipy.optimize import linprog
    from scipy.spatial import ConvexHull, HalfspaceIntersection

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
    # Chebyshev centre: maximise r subject to A x + r <= b (rows are unit normals).
    res = linprog(c=[0, 0, -1], A_ub=np.column_stack([A, np.ones(len(A))]), b_ub=b,
                  bounds=[(None, None), (None, None), (None, None)], method="highs")
    if res.status != 0 or res.x[2] <= 1e-12 * max(1.0, np.abs(b).max()):
        radius = res.x[2] if res.status == 0 else float("nan")
        raise RegionError(
            "the half-planes A q <= b leave an empty or zero-area set "
            f"(largest inscribed radius {radius!r}, must be > 0)"
        )
    hs = HalfspaceIntersection(np.column_stack([A, -b]), res.x[:2])
    pts = hs.intersections
    hull = ConvexHull(pts)
    return pts[hull.vertices]  # ConvexHull orders 2-D hull vertices counter-clockwise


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
    out = np.empty((0, 2))
    for _ in range(max_tries):
        cand = rng.uniform(lo, hi, size=(max(4 * (n - len(out)), 16), 2))
        cand = cand[np.all(region.slack(cand) > margin, axis=1)]
        if min_separation == 0:
            out = np.vstack([out, cand[: n - len(out)]])
            if len(out) == n:
                return out
            continue
        for p in cand:  # sequential acceptance keeps the separation exact
            if len(out) == n:
                break
            if len(out) == 0 or np.min(np.linalg.norm(out - p, axis=1)) >= min_separation:
                out = np.vstack([out, p])
        if len(out) == n:
            return out
    raise ValueError(
        f"could not place n={n} points with margin={margin} and min_separation={min_separation} "
        f"in a region of area {region.area:.6g} after {max_tries} rounds; lower them"
    )
