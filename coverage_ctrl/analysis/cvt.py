"""Which CVT: Newton refinement to an exact CVT, the Hessian of ``H`` there, and a classification.

A centroidal Voronoi tessellation is a zero of ``F(Z) = Z - C(Z)``. Near one, Newton's
method with the analytic centroid Jacobian (:func:`~coverage_ctrl.centroid_jacobian`),

    Z <- Z - (I - J(Z))^{-1} (Z - C(Z)),      J = dC/dZ (2N x 2N),

converges quadratically; :func:`newton_cvt` backtracks (halves the step) until the residual
falls, since near a soft mode of ``H`` (``I - J`` nearly singular) a full step overshoots.
At a CVT the Hessian of the coverage cost follows from
``dH/dz_i = 2 M_i (z_i - C_i)`` (eq. 3): differentiating once more,

    d^2 H / dz_i dz_k = 2 (z_i - C_i) (dM_i/dz_k)^T + 2 M_i (delta_ik I - dC_i/dz_k),

and the first term vanishes at a CVT. So there ``Hess H = 2 M (I - J)`` with
``M = diag(M_i I_2)``: a CVT is a strict local minimum of ``H`` when every eigenvalue is
positive, a saddle when one is negative. (``tests/test_cvt.py`` checks this Hessian
against finite differences of :func:`~coverage_ctrl.coverage_cost_gradient`.)

The BLF ``V`` vanishes at every CVT, saddles included, so a controller that drives ``V``
to zero may stop at a saddle of ``H``; :func:`classify_state` says which kind of CVT a
final state is near, if any.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar, Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..control.controllers import Controller, Observation
from ..geometry.density import Density
from ..geometry.jacobian import centroid_jacobian
from ..geometry.region import Region
from ..geometry.tessellation import Tessellation, tessellate

__all__ = [
    "CVT_CLASSES",
    "CVTReport",
    "VDescentIntegrator",
    "classify_state",
    "cost_hessian",
    "newton_cvt",
]

#: Every class :func:`classify_state` can return.
CVT_CLASSES = ("local-minimum CVT", "saddle CVT", "degenerate CVT", "not converged")


def _cell_size(region: Region, n: int) -> float:
    """``sqrt(area / N)``: the length scale of one cell."""
    return float(np.sqrt(region.area / n))


def cost_hessian(tess: Tessellation) -> NDArray[np.float64]:
    """``2 M (I - J)``: the Hessian of ``H`` at a CVT, shape (2N, 2N), symmetrised.

    Exact only at a CVT (``z_k = C_k`` for every k): elsewhere the term
    ``2 (z_i - C_i) (dM_i/dz_k)^T`` is missing. Row and column ``2 k + a`` is coordinate
    ``a`` of agent ``k``.

    Parameters
    ----------
    tess : Tessellation
        Of a CVT (see :func:`newton_cvt`).

    Returns
    -------
    ndarray, shape (2N, 2N)
        Units of ``H`` per length^2 (for a uniform density of value 1: area).

    Examples
    --------
    One agent at the centre of the unit square: ``Hess H = 2 M I``.

    >>> from coverage_ctrl import Region, tessellate
    >>> cost_hessian(tessellate([(0.5, 0.5)], Region.rectangle(0, 0, 1, 1)))
    array([[2., 0.],
           [0., 2.]])
    """
    n = tess.n
    jac = centroid_jacobian(tess).to_matrix()
    hess = 2.0 * np.repeat(tess.mass, 2)[:, None] * (np.eye(2 * n) - jac)
    return 0.5 * (hess + hess.T)


@dataclass(frozen=True, eq=False)
class CVTReport:
    """A state's nearest CVT and what kind of critical point of ``H`` it is.

    Attributes
    ----------
    kind : str
        One of :data:`CVT_CLASSES`.
    residual : float
        ``max_k abs(z_k - C_k) / sqrt(area / N)`` of the state given (cell sizes).
    z : ndarray, shape (N, 2) or None
        The refined CVT (None if Newton did not converge).
    cvt_residual : float
        The same residual at ``z`` (NaN if none).
    distance : float
        ``max_k abs(z_k - z_k^*)`` from the state to the refined CVT, in cell sizes (NaN if none).
    iterations : int
        Newton iterations used.
    H : float
        ``H`` at the refined CVT (NaN if none).
    eigenvalues : ndarray, shape (2N,)
        Of :func:`cost_hessian` at the refined CVT, ascending, divided by ``2 mean(M_i)``
        (dimensionless; empty if none).
    message : str
        Why a state is "not converged", or a summary.

    Examples
    --------
    >>> from coverage_ctrl import Region
    >>> rep = classify_state([(0.5, 0.5), (1.5, 0.5)], Region.rectangle(0, 0, 2, 1))
    >>> rep.kind, rep.residual, round(rep.H, 6)
    ('local-minimum CVT', 0.0, 0.333333)
    """

    kind: str
    residual: float
    z: NDArray[np.float64] | None
    cvt_residual: float
    distance: float
    iterations: int
    H: float
    eigenvalues: NDArray[np.float64]
    message: str

    @property
    def negative_modes(self) -> int:
        """Number of negative eigenvalues (below ``-eig_tol`` of the classification)."""
        return int(np.sum(self.eigenvalues < -EIG_TOL))


#: Relative eigenvalue tolerance: ``abs(lambda) / (2 mean M) <= EIG_TOL`` counts as zero.
EIG_TOL = 1e-6


def newton_cvt(z: ArrayLike, region: Region, density: Density | None = None, *, tol: float = 1e-10,
               max_iter: int = 50) -> tuple[NDArray[np.float64], int, bool]:
    """Newton's method on ``Z = C(Z)`` from ``z``, with the analytic centroid Jacobian.

    Parameters
    ----------
    z : array_like, shape (N, 2)
        Start, strictly inside ``region``.
    region : Region
    density : Density, optional
    tol : float
        Stop when ``max_k abs(z_k - C_k) <= tol sqrt(area / N)``.
    max_iter : int

    Returns
    -------
    (z, iterations, converged)
        The last iterate, shape (N, 2); ``converged`` is False if the tolerance was not
        reached, no step along the Newton direction reduced ``abs(Z - C(Z))`` while staying
        inside the region, or ``I - J`` was singular.

    Examples
    --------
    Two agents in the unit square converge to the split at ``x = 1/2``:

    >>> from coverage_ctrl import Region
    >>> zs, it, ok = newton_cvt([(0.3, 0.45), (0.7, 0.52)], Region.rectangle(0, 0, 1, 1))
    >>> ok, zs.round(10).tolist()
    (True, [[0.25, 0.5], [0.75, 0.5]])
    """
    z = np.array(z, dtype=float)
    if z.ndim != 2 or z.shape[1] != 2 or len(z) == 0:
        raise ValueError(f"z must have shape (N, 2) with N >= 1; got shape {z.shape}")
    if not (np.isfinite(tol) and tol > 0):
        raise ValueError(f"tol must be finite and > 0; got {tol!r}")
    n = len(z)
    scale = _cell_size(region, n)
    if not np.all(region.contains(z)):
        return z, 0, False
    t = tessellate(z, region, density)
    r = z - t.centroid
    for it in range(max_iter + 1):
        norm = float(np.linalg.norm(r))
        if np.max(np.linalg.norm(r, axis=1)) <= tol * scale:
            return z, it, True
        if it == max_iter:
            break
        jac = centroid_jacobian(t).to_matrix()
        try:
            step = np.linalg.solve(np.eye(2 * n) - jac, r.ravel()).reshape(n, 2)
        except np.linalg.LinAlgError:
            return z, it, False
        for _ in range(20):  # backtracking: the residual must fall and the iterate stay inside
            z_new = z - step
            if np.all(region.contains(z_new)):
                try:
                    t_new = tessellate(z_new, region, density)
                except ValueError:  # e.g. two iterates coincide: a shorter step
                    step = 0.5 * step
                    continue
                r_new = z_new - t_new.centroid
                if np.linalg.norm(r_new) < norm:
                    break
            step = 0.5 * step
        else:
            return z, it, False
        z, t, r = z_new, t_new, r_new
    return z, max_iter, False


def classify_state(z: ArrayLike, region: Region, density: Density | None = None, *, near: float = 0.1,
                   tol: float = 1e-10, max_iter: int = 50) -> CVTReport:
    """Refine a state to the CVT near it (if any) and classify it by the Hessian of ``H``.

    Parameters
    ----------
    z : array_like, shape (N, 2)
        A state, e.g. the final virtual centres of a run.
    region : Region
    density : Density, optional
    near : float
        A CVT counts as near when the state's residual and its distance to the refined
        CVT are both at most ``near`` cell sizes (``sqrt(area / N)``); otherwise the state
        is "not converged".
    tol, max_iter : float, int
        Of :func:`newton_cvt`.

    Returns
    -------
    CVTReport
        ``kind`` is "local-minimum CVT" (every eigenvalue of ``Hess H`` > ``EIG_TOL``),
        "saddle CVT" (one below ``-EIG_TOL``), "degenerate CVT" (otherwise) or
        "not converged".

    Examples
    --------
    Two agents split the unit square vertically at a minimum and diagonally at a saddle:

    >>> from coverage_ctrl import Region
    >>> sq = Region.rectangle(0, 0, 1, 1)
    >>> classify_state([(0.26, 0.5), (0.75, 0.49)], sq).kind
    'local-minimum CVT'
    >>> r = classify_state([(1/3, 2/3), (2/3, 1/3)], sq)
    >>> r.kind, r.negative_modes
    ('saddle CVT', 1)
    >>> classify_state([(0.1, 0.1), (0.2, 0.1)], sq).kind
    'not converged'
    """
    z = np.array(z, dtype=float)
    if not (np.isfinite(near) and near > 0):
        raise ValueError(f"near must be finite and > 0 (cell sizes); got {near!r}")
    n = len(z)
    scale = _cell_size(region, n)
    t0 = tessellate(z, region, density)
    residual = float(np.max(np.linalg.norm(z - t0.centroid, axis=1)) / scale)
    empty = np.empty(0)
    if residual > near:
        return CVTReport("not converged", residual, None, float("nan"), float("nan"), 0, float("nan"), empty,
                         f"residual {residual:.3g} cell sizes > near = {near:g}")
    zs, iters, ok = newton_cvt(z, region, density, tol=tol, max_iter=max_iter)
    if not ok:
        return CVTReport("not converged", residual, None, float("nan"), float("nan"), iters, float("nan"), empty,
                         f"Newton did not converge in {iters} iterations")
    dist = float(np.max(np.linalg.norm(zs - z, axis=1)) / scale)
    ts = tessellate(zs, region, density)
    cvt_res = float(np.max(np.linalg.norm(zs - ts.centroid, axis=1)) / scale)
    if dist > near:
        return CVTReport("not converged", residual, zs, cvt_res, dist, iters, float(ts.cost.sum()), empty,
                         f"the CVT Newton found is {dist:.3g} cell sizes away (> near = {near:g})")
    eig = np.linalg.eigvalsh(cost_hessian(ts)) / (2.0 * float(np.mean(ts.mass)))
    if eig[0] > EIG_TOL:
        kind = "local-minimum CVT"
    elif eig[0] < -EIG_TOL:
        kind = "saddle CVT"
    else:
        kind = "degenerate CVT"
    neg = int(np.sum(eig < -EIG_TOL))
    return CVTReport(kind, residual, zs, cvt_res, dist, iters, float(ts.cost.sum()), eig,
                     f"{kind}: {neg} negative eigenvalue(s) of Hess H, smallest {eig[0]:.3g} (x 2 mean M)")


@dataclass(frozen=True, repr=False)
class VDescentIntegrator(Controller):
    """Plain descent of the BLF by single integrators: ``z_k' = -gain g_k`` (no switching, no unicycles).

    ``g_k = sum_i dV_i/dz_k`` (:attr:`Observation.g`). A reference for what the Lyapunov
    function itself selects: ``V = 0`` at every CVT, saddles of ``H`` included.

    Parameters
    ----------
    gain : float
        ``> 0``, units length^2 / (V s). Stable sampling needs ``gain dt`` small against
        the inverse curvature of ``V``.
    max_speed : float, optional
        If given, each velocity is scaled down to at most this (length/s), which keeps a
        held step short near a wall, where ``g_k`` grows like ``1 / slack^2``.

    Examples
    --------
    >>> from coverage_ctrl import scenarios, simulate
    >>> res = simulate(scenarios.paper(), VDescentIntegrator(1e-3), dt=0.05, duration=2.0)
    >>> res.controller, res.agent, bool(res.V[-1] < res.V[0])
    ('v-descent', 'integrator', True)
    """

    gain: float
    max_speed: float | None = None
    name: ClassVar[str] = "v-descent"
    agent: ClassVar[Literal["unicycle", "integrator"]] = "integrator"

    def __post_init__(self) -> None:
        if not (np.isfinite(self.gain) and self.gain > 0):
            raise ValueError(f"gain must be finite and > 0; got {self.gain!r}")
        if self.max_speed is not None and not (np.isfinite(self.max_speed) and self.max_speed > 0):
            raise ValueError(f"max_speed must be finite and > 0 (length/s); got {self.max_speed!r}")

    def inputs(self, obs: Observation) -> NDArray[np.float64]:
        vel = -self.gain * obs.g
        if self.max_speed is not None:
            speed = np.linalg.norm(vel, axis=1)
            vel = vel * np.minimum(1.0, self.max_speed / np.maximum(speed, 1e-300))[:, None]
        return vel
