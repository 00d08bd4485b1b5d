"""Barrier certificates (Wang, Ames, Egerstedt, IEEE T-RO 2017, in the Robotarium's form): a QP per step.

Given the points ``x_k`` (the robots' look-ahead points, moved as single integrators) and nominal
velocities ``u_hat_k``, :func:`certify` returns the velocities closest to ``u_hat`` that satisfy

* for every pair ``i < j``: ``-2 (x_i - x_j)^T (u_i - u_j) <= gamma h_ij^3``, ``h_ij = |x_i - x_j|^2 - r^2``;
* for every wall ``a^T x <= b`` of a convex region (unit ``a``; the Robotarium has the four of its
  rectangle): ``a^T u_k <= wall_gain gamma (b - a^T x_k - margin)^3``;
* optionally (:class:`InputBox`), the linear input bounds of a differential-drive robot:
  ``|<e_k, u_k>| <= v_max_k`` and ``|<e_k_perp, u_k>| <= l_k omega_max_k``.

Both barrier functions obey ``h' >= -alpha(h)`` with ``alpha(h) = gamma h^3`` (pairs: ``h_ij' =
2 (x_i - x_j)^T (u_i - u_j)``; walls: ``(b - a^T x - margin)' = -a^T u``), so in continuous time a
state with every ``h >= 0`` keeps them ``>= 0``: no pair closer than ``r``, no point nearer a wall
than ``margin``. The input bounds keep ``u = 0`` feasible on that set, so the QP has a solution
there. A sampled run holds ``u`` over a step, which this argument does not cover: measure it.

The QP is solved by Clarabel (an interior-point solver: Apache-2.0, sparse, with a status). Every
solution is checked here, whatever the solver says: its status must be ``Solved`` and no constraint
may be violated by more than :data:`FEAS_TOL` (relative to the constraint's scale); otherwise the
:class:`Certified` status says which.

Pairs that cannot be active are left out when the input box bounds ``|u_k|`` (exactly: ``4 |x_i -
x_j| s_max < gamma h^3`` for ``s_max`` the largest speed the box allows); without a box every pair stays.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import StrEnum

import numpy as np
import scipy.sparse as sp
from numpy.typing import ArrayLike, NDArray

from .._common.validation import check_positive
from ..geometry.region import Region

__all__ = ["FEAS_TOL", "SOLVER_TOL", "BarrierCertificate", "CertificateStatus", "Certified", "InputBox",
           "certificate_constraints", "certify", "scale_to"]

#: The largest violation of a constraint ``G u <= h`` accepted in a solution, relative to
#: ``1 + |h| + |G| |u|`` of that row (the Robotarium's solver runs at 1e-2 and never checks).
FEAS_TOL = 1e-7

#: Clarabel's gap and feasibility tolerances.
SOLVER_TOL = 1e-10


class CertificateStatus(StrEnum):
    """How a certificate QP ended (a ``str``).

    Examples
    --------
    >>> CertificateStatus.SOLVED.ok, CertificateStatus("infeasible").ok
    (True, False)
    """

    SOLVED = "solved"
    INACCURATE = "inaccurate"  #: the solver stopped short of its tolerances, or the check found a violation
    INFEASIBLE = "infeasible"
    FAILED = "failed"  #: the solver hit a limit or a numerical error

    @property
    def ok(self) -> bool:
        """Whether the filtered input can be used."""
        return self is CertificateStatus.SOLVED


@dataclass(frozen=True)
class BarrierCertificate:
    """The settings of the certificate (the Robotarium's defaults where it has one).

    Parameters
    ----------
    radius : float
        ``r``: the distance kept between the certified points (length, >= 0).
    gamma : float, optional
        The barrier gain (1/(length^4 s) for the pairs), > 0; default 100 (the Robotarium's).
    wall_gain : float, optional
        The walls' gain relative to ``gamma``, > 0; default 0.4 (the Robotarium's).
    wall_margin : float or None, optional
        The distance kept from every wall (length, >= 0); default ``radius / 2`` (the Robotarium's).
    magnitude_limit : float or None, optional
        Scale each ``u_hat_k`` down to this speed before the QP (the Robotarium does, at 0.2 m/s);
        default ``None``: no scaling.
    scale : float, optional
        The length unit of the gains, > 0: the certificate is the one with these gains in coordinates
        divided by ``scale`` (pairs get ``gamma / scale^4``, walls ``wall_gain gamma / scale^2``).
        Default 1 (the scenario's own units: the Robotarium's, in metres).

    Raises
    ------
    ValueError
        A setting out of its range (the message names it).

    Examples
    --------
    >>> BarrierCertificate(0.17).margin
    0.085
    >>> BarrierCertificate(0.17, gamma=-1.0)
    Traceback (most recent call last):
    ...
    ValueError: BarrierCertificate.gamma must be a finite number > 0; got -1.0
    """

    radius: float
    gamma: float = 100.0
    wall_gain: float = 0.4
    wall_margin: float | None = None
    magnitude_limit: float | None = None
    scale: float = 1.0

    def __post_init__(self) -> None:
        check_positive("BarrierCertificate.radius", self.radius, zero=True)
        for name in ("gamma", "wall_gain", "scale"):
            check_positive(f"BarrierCertificate.{name}", getattr(self, name))
        if self.wall_margin is not None:
            check_positive("BarrierCertificate.wall_margin", self.wall_margin, zero=True)
        if self.magnitude_limit is not None:
            check_positive("BarrierCertificate.magnitude_limit", self.magnitude_limit)
        sc, gamma = np.float64(self.scale), np.float64(self.gamma)
        with np.errstate(over="ignore", under="ignore", divide="ignore"):
            gains = (float(gamma / sc**4), float(np.float64(self.wall_gain) * gamma / sc**2))
        if not all(np.isfinite(g) and g >= np.finfo(float).tiny for g in gains):  # found: scale=1e-100 divided by 0
            raise ValueError(f"BarrierCertificate.scale={self.scale!r} puts the gains gamma / scale^4 and wall_gain "
                             f"gamma / scale^2 out of float range ({gains[0]!r}, {gains[1]!r}); scale the problem's "
                             "lengths nearer 1")

    @property
    def margin(self) -> float:
        """The distance kept from the walls (length)."""
        return 0.5 * float(self.radius) if self.wall_margin is None else float(self.wall_margin)

    @property
    def pair_gain(self) -> float:
        """``gamma / scale^4`` (1 / (length^4 s))."""
        return float(self.gamma) / float(self.scale) ** 4

    @property
    def wall_rate(self) -> float:
        """``wall_gain gamma / scale^2`` (1 / (length^2 s))."""
        return float(self.wall_gain) * float(self.gamma) / float(self.scale) ** 2


@dataclass(frozen=True, eq=False)
class InputBox:
    """The input bounds of differential-drive robots, as linear constraints on their look-ahead velocities.

    With ``u_k = v e_k + l omega e_k_perp``: ``|<e_k, u_k>| <= v_max_k`` and
    ``|<e_k_perp, u_k>| <= l_k omega_max_k``.

    Parameters
    ----------
    heading : ndarray, shape (N, 2)
        Unit headings ``e_k``.
    v_max : ndarray, shape (N,)
        Speed limits (length/s), > 0.
    across : ndarray, shape (N,)
        ``l_k omega_max_k`` (length/s), > 0.

    Examples
    --------
    >>> box = InputBox(np.array([[1.0, 0.0]]), np.array([0.2]), np.array([0.18]))
    >>> round(float(box.speed_max[0]), 6)   # the largest |u_k| the box allows
    0.269072
    """

    heading: NDArray[np.float64]
    v_max: NDArray[np.float64]
    across: NDArray[np.float64]

    def __post_init__(self) -> None:
        e = np.array(self.heading, dtype=float)
        if e.ndim != 2 or e.shape[1] != 2 or not len(e):
            raise ValueError(f"InputBox.heading must have shape (N, 2) with N >= 1; got shape {e.shape}")
        n = len(e)
        if not (np.all(np.isfinite(e)) and np.allclose(np.hypot(e[:, 0], e[:, 1]), 1.0, rtol=0, atol=1e-9)):
            raise ValueError("InputBox.heading must hold unit vectors (cos theta, sin theta)")
        object.__setattr__(self, "heading", e)
        for name in ("v_max", "across"):
            val = np.array(np.broadcast_to(np.asarray(getattr(self, name), dtype=float), (n,))) if np.ndim(
                getattr(self, name)) == 0 else np.array(getattr(self, name), dtype=float)
            if val.shape != (n,) or not np.all(np.isfinite(val) & (val > 0)):
                raise ValueError(f"InputBox.{name} must be {n} finite numbers > 0 (length/s), one per heading; "
                                 f"got {getattr(self, name)!r}")
            object.__setattr__(self, name, val)

    @property
    def speed_max(self) -> NDArray[np.float64]:
        """The largest ``|u_k|`` inside the box, shape (N,)."""
        return np.hypot(self.v_max, self.across)


def certificate_constraints(x: ArrayLike, region: Region, cert: BarrierCertificate, box: InputBox | None = None,
                            offsets: ArrayLike | None = None) -> tuple[sp.csc_matrix, NDArray[np.float64]]:
    """The constraints ``G u <= h`` of the certificate at the points ``x``, ``u`` flattened as ``(u_0x, u_0y, ...)``.

    Parameters
    ----------
    x : array_like, shape (N, 2)
        The certified points.
    region : Region
        Its walls (every half-plane).
    cert : BarrierCertificate
    box : InputBox, optional
        Input bounds (four rows per agent); with them, pairs that cannot be active are dropped.
    offsets : array_like, shape (N,), optional
        Each point's distance ``o_k`` from its robot (the look-ahead): pair ``(i, j)`` is then kept
        ``r + o_i + o_j`` apart, so that the robots are ``r`` apart, and point ``k`` keeps
        ``margin + o_k`` from the walls, so that its robot keeps ``margin``. Default: zeros.

    Returns
    -------
    (scipy.sparse.csc_matrix, ndarray)
        ``G`` of shape (rows, 2N) and ``h`` of shape (rows,): the pairs, then the walls (agent-major),
        then the box.

    Examples
    --------
    Two points 1 apart in a square, ``r = 0.5``: one pair row, then four walls per point:

    >>> G, h = certificate_constraints([[1.0, 1.0], [2.0, 1.0]], Region.rectangle(0, 0, 3, 3),
    ...                                BarrierCertificate(0.5, gamma=1.0, wall_gain=1.0, wall_margin=0.0))
    >>> G.shape, G[0].toarray().tolist(), float(h[0])   # -2 (x0 - x1)^T (u0 - u1) <= (1 - 0.25)^3
    ((9, 4), [[2.0, 0.0, -2.0, 0.0]], 0.421875)
    """
    x = _pair("x", x, "x", x)[0]  # found by an attack: a 1-d x met an einsum error, negative offsets passed
    n = len(x)
    _check_inputs(region, cert, box, offsets, n)
    off = np.zeros(n) if offsets is None else np.broadcast_to(np.asarray(offsets, dtype=float), (n,))
    i, j = np.triu_indices(n, 1)
    d = x[i] - x[j]
    hp = cert.pair_gain * (np.einsum("ij,ij->i", d, d) - (cert.radius + off[i] + off[j]) ** 2) ** 3
    if box is not None:  # |2 d^T (u_i - u_j)| <= 2 |d| (s_i + s_j): a row that cannot bind is dropped (exactly)
        s = box.speed_max
        keep = 2.0 * np.linalg.norm(d, axis=1) * (s[i] + s[j]) >= hp
        i, j, d, hp = i[keep], j[keep], d[keep], hp[keep]
    m, A = len(i), region.A
    walls = len(A)
    hw = (cert.wall_rate * (region.slack(x) - (cert.margin + off)[:, None]) ** 3).ravel()
    # one COO triplet for every block (building blocks and stacking them cost 6x the solve at N = 6)
    k = np.arange(n)
    rows = [np.repeat(np.arange(m), 4),
            m + np.repeat(k * walls, 2 * walls) + np.tile(np.repeat(np.arange(walls), 2), n)]  # agent-major walls
    cols = [np.column_stack([2 * i, 2 * i + 1, 2 * j, 2 * j + 1]).ravel(),
            np.tile([0, 1], n * walls) + np.repeat(2 * k, 2 * walls)]
    vals = [np.column_stack([-2 * d, 2 * d]).ravel(), np.tile(A.ravel(), n)]
    rhs = [hp, hw]
    if box is not None:
        e = box.heading
        perp = np.column_stack([-e[:, 1], e[:, 0]])
        dirs = np.stack([e, -e, perp, -perp], axis=1)  # (N, 4, 2)
        rows.append(m + n * walls + np.repeat(np.arange(4 * n), 2))
        cols.append(np.tile([0, 1], 4 * n) + np.repeat(2 * k, 8))
        vals.append(dirs.ravel())
        rhs.append(np.column_stack([box.v_max, box.v_max, box.across, box.across]).ravel())
    h = np.concatenate(rhs)
    G = sp.csc_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))), shape=(len(h), 2 * n))
    return G, h


@dataclass(frozen=True, eq=False)
class Certified:
    """The outcome of one certificate QP.

    Attributes
    ----------
    u : ndarray, shape (N, 2)
        The filtered velocities (the solver's answer, even when ``status`` is not ``solved``).
    status : CertificateStatus
    solver_status : str
        What the solver said.
    violation : float
        The largest violation of a constraint, relative to its scale (see :data:`FEAS_TOL`); <= 0 when
        every constraint holds.
    iterations : int
        The solver's iterations.
    rows : int
        Constraints in the QP (pairs kept, walls, box).

    Examples
    --------
    One point far from the walls of a square: nothing binds, so ``u = u_hat``:

    >>> out = certify([[0.1, 0.0]], [[0.0, 0.0]], Region.rectangle(-1, -1, 1, 1), BarrierCertificate(0.2))
    >>> isinstance(out, Certified), out.u.tolist(), out.status.ok, out.rows, out.violation < 0
    (True, [[0.1, 0.0]], True, 4, True)
    """

    u: NDArray[np.float64]
    status: CertificateStatus
    solver_status: str
    violation: float
    iterations: int
    rows: int


_STATUS = {"Solved": CertificateStatus.SOLVED, "AlmostSolved": CertificateStatus.INACCURATE,
           "PrimalInfeasible": CertificateStatus.INFEASIBLE, "AlmostPrimalInfeasible": CertificateStatus.INFEASIBLE,
           "DualInfeasible": CertificateStatus.FAILED, "AlmostDualInfeasible": CertificateStatus.FAILED}


def scale_to(u: NDArray[np.float64], limit: float) -> NDArray[np.float64]:
    """Each row of ``u`` (N, 2) scaled down to length ``limit`` where it is longer (the Robotarium's thresholding).

    Examples
    --------
    >>> scale_to(np.array([[3.0, 4.0], [0.1, 0.0]]), 1.0).tolist()
    [[0.6000000000000001, 0.8], [0.1, 0.0]]
    """
    norm = np.linalg.norm(u, axis=1)
    return u * np.where(norm > limit, limit / np.where(norm > 0, norm, 1.0), 1.0)[:, None]


def certify(u_hat: ArrayLike, x: ArrayLike, region: Region, cert: BarrierCertificate,
            box: InputBox | None = None, offsets: ArrayLike | None = None) -> Certified:
    """The velocities closest to ``u_hat`` that satisfy the certificate: ``min |u - u_hat|^2`` s.t. ``G u <= h``.

    Parameters
    ----------
    u_hat : array_like, shape (N, 2)
        Nominal velocities of the points (length/s), first scaled to ``cert.magnitude_limit`` if set.
    x : array_like, shape (N, 2)
        The points (length).
    region : Region
    cert : BarrierCertificate
    box : InputBox, optional
        Input bounds to include in the QP (:class:`InputBox`).
    offsets : array_like, shape (N,), optional
        The points' distances from their robots (:func:`certificate_constraints`).

    Returns
    -------
    Certified
        ``status`` is ``solved`` only if Clarabel says ``Solved`` and no constraint is violated by more
        than :data:`FEAS_TOL` (an ``AlmostSolved`` answer counts only once an active-set polish has verified it
        as the optimum); a caller must not apply ``u`` otherwise.

    Raises
    ------
    ValueError
        ``u_hat`` and ``x`` are not finite arrays of the same shape (N, 2).

    Examples
    --------
    Two points heading at each other 0.3 apart, ``r = 0.2``: the certificate slows them down, and
    at ``h = 0`` it stops their approach:

    >>> sq = Region.rectangle(-1, -1, 1, 1)
    >>> out = certify([[0.1, 0.0], [-0.1, 0.0]], [[-0.15, 0.0], [0.15, 0.0]], sq, BarrierCertificate(0.2))
    >>> str(out.status), np.round(out.u, 4).tolist()
    ('solved', [[0.0104, 0.0], [-0.0104, 0.0]])
    >>> out = certify([[0.1, 0.0], [-0.1, 0.0]], [[-0.1, 0.0], [0.1, 0.0]], sq, BarrierCertificate(0.2))
    >>> np.round(out.u, 9).tolist()
    [[0.0, 0.0], [-0.0, 0.0]]
    """
    u_hat, x = _pair("u_hat", u_hat, "x", x)
    _check_inputs(region, cert, box, offsets, len(x))
    if cert.magnitude_limit is not None:
        u_hat = scale_to(u_hat, cert.magnitude_limit)
    G, h = certificate_constraints(x, region, cert, box, offsets)
    # in units where every row of G is a unit vector and velocities are of order one: the tolerances are
    # then relative to the problem's own speed, at every scale (found: at 1e-5 of the arena an absolute
    # tolerance passed an answer 18 times over its bound; at 1e3 Clarabel stopped on feasible problems)
    # With a box every feasible answer is within its speeds, so those are the scale; the nominal's own speed
    # would stretch the tolerance with it (found by an attack: at |u_hat| = 1e15 over a box of 0.15 m/s the
    # answer was called solved with a row exceeded by 411 m/s).
    speed = float(np.abs(u_hat).max()) if box is None else float(box.speed_max.max())
    speed = speed if speed > 0 else 1.0
    norms = np.sqrt(np.asarray(G.multiply(G).sum(axis=1)).ravel())
    norms = np.where(norms > 0, norms, 1.0)
    Gn = sp.diags(1.0 / norms) @ G
    hn = h / (norms * speed)
    wn, status, said, iterations = _solve(u_hat.ravel() / speed, Gn.tocsc(), hn)
    u = (wn * speed).reshape(-1, 2)
    violation = _violation(wn, Gn, hn)
    if status.ok and not (np.isfinite(violation) and violation <= FEAS_TOL):
        status = CertificateStatus.INACCURATE
    return Certified(u, status, said, violation, iterations, len(h))


#: Normalised right-hand sides above this are capped for the solver (a unit row can bind there only at a
#: speed 1e4 times the problem's); a capped row found tight sends the problem back uncapped.
_RHS_CAP = 1e4


def _solve(w_hat: NDArray[np.float64], G: sp.csc_matrix, h: NDArray[np.float64]
           ) -> tuple[NDArray[np.float64], CertificateStatus, str, int]:
    """``min |w - w_hat|^2 / 2`` s.t. ``G w <= h`` (normalised): Clarabel on the capped right-hand sides, then
    without equilibration if that failed (found: a well-posed 14-row problem that hit its iteration limit
    with it and took 12 iterations without), then on the true ones; each answer polished and verified
    (:func:`_polish`). Without a verified answer: the last iterate and Clarabel's status for it."""
    import clarabel

    capped = np.minimum(h, _RHS_CAP)
    last = (np.full(w_hat.size, np.nan), CertificateStatus.FAILED, "not solved", 0)
    for rhs in (capped, h):
        for equilibrate in (True, False):
            settings = clarabel.DefaultSettings()
            settings.verbose = False
            # 1e-10 (default 1e-8): at the default, answers differ by up to 1e-5 from a tight solve
            settings.tol_gap_abs = settings.tol_gap_rel = settings.tol_feas = SOLVER_TOL
            settings.equilibrate_enable = equilibrate
            sol = clarabel.DefaultSolver(sp.identity(w_hat.size, format="csc"), -w_hat, G, rhs,
                                         [clarabel.NonnegativeConeT(len(rhs))], settings).solve()
            said = str(sol.status) + ("" if equilibrate else " (without equilibration)")
            status = _STATUS.get(str(sol.status), CertificateStatus.FAILED)
            flat = np.asarray(sol.x, dtype=float) if len(sol.x) == w_hat.size else np.full(w_hat.size, np.nan)
            last = (flat, status, said, int(sol.iterations))
            polished = _polish(flat, np.asarray(sol.z, dtype=float), w_hat, G, h) if len(sol.z) == len(h) else None
            if polished is not None:  # a verified KKT point of the true problem: the optimum
                return polished, CertificateStatus.SOLVED, said, int(sol.iterations)
            if status is CertificateStatus.SOLVED and rhs is h:
                return last  # Solved, not polished: certify checks its feasibility
            if status is CertificateStatus.INFEASIBLE:
                break  # no other setting changes that: try the true right-hand sides, or report it
    return last


def _check_inputs(region: object, cert: object, box: object, offsets: object, n: int) -> None:
    """The other arguments of :func:`certify`: a ``TypeError`` or ``ValueError`` naming the bad one."""
    if not isinstance(region, Region):
        raise TypeError(f"region must be a Region; got {type(region).__name__}")
    if not isinstance(cert, BarrierCertificate):
        raise TypeError(f"cert must be a BarrierCertificate; got {type(cert).__name__}")
    if box is not None:
        if not isinstance(box, InputBox):
            raise TypeError(f"box must be an InputBox or None; got {type(box).__name__}")
        if len(box.v_max) != n:
            raise ValueError(f"box must be for the {n} points of x; got one for {len(box.v_max)}")
    if offsets is not None:
        off = np.asarray(offsets, dtype=float)
        if off.shape not in ((), (n,)) or not np.all(np.isfinite(off)) or np.any(off < 0):
            raise ValueError(f"offsets must be one or {n} finite distances >= 0 (length); got {offsets!r}")


def _violation(flat: NDArray[np.float64], G: sp.csc_matrix, h: NDArray[np.float64]) -> float:
    """The largest violation of ``G u <= h``, each row relative to ``1 + |h| + |G| |u|`` (see :data:`FEAS_TOL`)."""
    if not len(h):
        return -np.inf
    return float(np.max((G @ flat - h) / (1.0 + np.abs(h) + abs(G) @ np.abs(flat))))


def _polish(flat: NDArray[np.float64], z: NDArray[np.float64], u_hat: NDArray[np.float64], G: sp.csc_matrix,
            h: NDArray[np.float64], rounds: int = 8) -> NDArray[np.float64] | None:
    """The exact optimum, found from the interior point's active set (its duals ``z > 0``) by a few rounds of
    an active-set method: ``u = u_hat - G_A^T lam`` with ``G_A u = h_A``; a row with ``lam < 0`` leaves the set,
    the most violated row joins it. Returned only if it ends feasible with ``lam >= 0`` (the KKT conditions,
    checked here: so the optimum) and no worse than the iterate; otherwise ``None``. (At a gap of 1e-10 the
    interior point's ``u`` is up to 1e-6 from the optimum; this brings it to rounding, and it verifies an
    answer Clarabel calls only ``AlmostSolved``.)"""
    if not len(h) or not np.all(np.isfinite(z)) or not np.all(np.isfinite(flat)):
        return None
    active = set(np.flatnonzero(z > 1e-9 * max(1.0, float(z.max()))).tolist())
    tol = 0.1 * FEAS_TOL
    for _ in range(rounds):
        rows = np.array(sorted(active), dtype=np.intp)
        if rows.size:
            GA = G[rows].toarray()
            gram, rhs = GA @ GA.T, GA @ u_hat - h[rows]
            try:  # independent active rows (the usual case): LU, 5x faster than lstsq's SVD at N = 100
                lam = np.linalg.solve(gram, rhs)
            except np.linalg.LinAlgError:
                lam, *_ = np.linalg.lstsq(gram, rhs, rcond=None)
            cand = u_hat - GA.T @ lam
        else:
            lam, cand = np.zeros(0), u_hat.copy()
        if not np.all(np.isfinite(cand)):
            return None
        if lam.size and lam.min() < -1e-12 * max(1.0, float(np.abs(lam).max())):
            active.discard(int(rows[np.argmin(lam)]))
            continue
        excess = (G @ cand - h) / (1.0 + np.abs(h) + abs(G) @ np.abs(cand))
        if rows.size and np.max(np.abs(excess[rows])) > tol:  # complementarity: the active rows must be tight
            return None  # (a solve of an ill-conditioned Gram matrix that missed them)
        worst = int(np.argmax(excess))
        if excess[worst] > tol:
            active.add(worst)
            continue
        # feasible with lam >= 0: the KKT point, so the optimum; the interior point's answer may be a hair
        # infeasible and so a hair cheaper, but never by more than its tolerance
        sane = np.sum((cand - u_hat) ** 2) <= np.sum((flat - u_hat) ** 2) * (1 + 1e-6) + 1e-12
        return cand if sane else None
    return None


def _pair(name_a: str, a: ArrayLike, name_b: str, b: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Two finite float arrays of one shape (N, 2), or a ``ValueError`` naming the one that is not."""
    a, b = np.array(a, dtype=float), np.asarray(b, dtype=float)
    for name, arr in ((name_a, a), (name_b, b)):
        if arr.ndim != 2 or arr.shape[1] != 2 or not len(arr):
            raise ValueError(f"{name} must have shape (N, 2) with N >= 1; got shape {arr.shape}")
        if not np.all(np.isfinite(arr)):
            raise ValueError(f"{name} must be finite; row {int(np.flatnonzero(~np.isfinite(arr).all(1))[0])} is not")
    if a.shape != b.shape:
        raise ValueError(f"{name_a} and {name_b} must have the same shape; got {a.shape} and {b.shape}")
    return a, b
