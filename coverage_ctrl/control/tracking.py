"""Coverage of densities that move (Lee, Diaz-Mercado and Egerstedt, IEEE T-RO 31(2), 2015), for single
integrators: TVD-C, which cancels the centroids' drift exactly, and its distributed approximation
TVD-D1; and both for differential drives, through the near-identity map of their look-ahead points
(:func:`~coverage_ctrl.near_identity`, unsaturated: the point then moves exactly as the law asks).

With ``e = z - C(z, t)`` and ``J = dC/dz`` (the full centroid Jacobian, :func:`~coverage_ctrl.centroid_jacobian`),
``e' = (I - J) z' - dC/dt``. TVD-C sets ``z' = (I - J)^-1 (kappa (C - z) + dC/dt)``, so ``e' = -kappa e``
wherever ``I - J`` is invertible; it refuses to divide through where ``I - J`` is singular or its
condition number exceeds ``cond_max`` (the run ends ``controller_failed`` at that step, naming it).
TVD-D1 replaces the inverse by the first Neumann term, ``z' = (I + J) (kappa (C - z) + dC/dt)``: two-hop
information, and no general guarantee (its tracking error is measured, never claimed).

``dC/dt`` is :attr:`Observation.centroid_rate <coverage_ctrl.control.problem.Observation.centroid_rate>`
(:func:`~coverage_ctrl.centroid_rate`); for a static density it is zero and TVD-C is Newton-like
Lloyd, ``z' = (I - J)^-1 kappa (C - z)``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar, Literal

import numpy as np
from numpy.typing import NDArray

from .._common.errors import ControllerFailure
from .._common.validation import check_positive, is_real
from .declared import Claim
from .dynamics import DiffDriveModel, near_identity
from .problem import Controller, Observation

__all__ = ["COND_MAX", "TVDCentralised", "TVDCentralisedDiffDrive", "TVDDistributed", "TVDDistributedDiffDrive",
           "drift_terms"]

#: TVD-C's default ceiling on the condition number of ``I - dC/dz`` (2-norm): beyond it a solve loses more than
#: half the digits of float64. It is a numerical ceiling, not a sampling one: along a run ``dC/dz`` often gains an
#: eigenvalue near 1 (the tracked centroidal configuration meets a fold) and the held input grows with the
#: inverse (found on the moving-Gaussian scenario: the condition number rose from 57 to 2e3 in one step of
#: 0.02 s, and the next input, 1.8e4 length/s, left the region). A ceiling of 1e3 ended 14 of 15 runs of the
#: three moving scenarios, most within the first seconds, through transient near-singular steps that the runs
#: otherwise survived; so the ceiling stays numerical and such runs end ``left_region``, counted in the table.
COND_MAX = 1e8


def drift_terms(obs: Observation, kappa: float) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """``J`` as a dense ``(2N, 2N)`` matrix (rows ``(i, a)``, columns ``(k, b)``: ``dC_i^a / dz_k^b``) and
    the right-hand side ``kappa (C - z) + dC/dt`` flattened to ``(2N,)``.

    Examples
    --------
    >>> from coverage_ctrl import Observation, Region, Scenario, tessellate
    >>> s = Scenario(Region.rectangle(0, 0, 2, 1), [[0.5, 0.0, 0.0], [1.5, 0.0, 0.0]], v=1.0, omega0=2.0, w_max=3.0)
    >>> J, rhs = drift_terms(Observation.from_scenario(s, s.pose0, s.z0, tessellate(s.z0, s.region)), 1.0)
    >>> J.shape, rhs.round(6).tolist()    # centres at (0.5, 0.5) and (1.5, 0.5): their own centroids
    ((4, 4), [0.0, 0.0, 0.0, 0.0])
    """
    J = obs.jacobian.to_matrix()
    rhs = (kappa * (obs.centroid - obs.z) + obs.centroid_rate.centroid_rate).ravel()
    return J, rhs


@dataclass(frozen=True, repr=False)
class TVDCentralised(Controller):
    """TVD-C: ``z' = (I - dC/dz)^-1 (kappa (C - z) + dC/dt)`` (module docstring), single integrators.

    Parameters
    ----------
    kappa : float, optional
        The decay rate of ``|z - C(t)|`` it claims (1/s); default 1. Sampled with a held velocity the
        error decays per step by ``1 - kappa dt`` to first order: ``kappa dt < 1`` is needed.
    cond_max : float, optional
        The largest condition number of ``I - dC/dz`` it divides through (default :data:`COND_MAX`); a finite
        number >= 1.

    Examples
    --------
    >>> from coverage_ctrl import scenarios, simulate
    >>> from coverage_ctrl.analysis.claims import tracking
    >>> res = simulate(scenarios.splitting_mixture(), TVDCentralised(kappa=2.0), duration=3.0)
    >>> r = tracking(res)
    >>> r.ok, str(res.status.code)
    (True, 'completed')
    """

    kappa: float = 1.0
    cond_max: float = COND_MAX
    name: ClassVar[str] = "tvd-c"
    agent: ClassVar[Literal["unicycle", "integrator", "diff-drive"]] = "integrator"
    #: Lee et al. 2015, Thm. 1: e' = -kappa e where I - dC/dz is invertible. Centralised (the inverse couples all).
    claims: ClassVar[frozenset[Claim]] = frozenset({Claim.TRACKING})

    def __post_init__(self) -> None:
        check_positive("kappa", self.kappa, unit="1/s")
        c = self.cond_max
        if not (is_real(c) and np.isfinite(c) and c >= 1):
            raise ValueError(f"cond_max must be a finite number >= 1; got {c!r}")

    def tracking_rate(self, scenario: Any) -> float:
        """The claimed decay rate of ``|z - C(t)|``: ``kappa`` (1/s)."""
        return float(self.kappa)

    def inputs(self, obs: Observation) -> NDArray[np.float64]:
        J, rhs = drift_terms(obs, self.kappa)
        A = np.eye(len(rhs)) - J
        cond = float(np.linalg.cond(A))
        if not (cond <= self.cond_max):  # NaN too
            raise ControllerFailure(f"at t={obs.t:.6g} s I - dC/dz has condition number {cond:.3g}, above cond_max "
                                    f"{self.cond_max:.3g}: TVD-C does not divide through it")
        return np.linalg.solve(A, rhs).reshape(-1, 2)


@dataclass(frozen=True, repr=False)
class TVDDistributed(Controller):
    """TVD-D1: ``z' = (I + dC/dz) (kappa (C - z) + dC/dt)`` (module docstring), single integrators.

    Two-hop information (``dC_i/dz_k`` is non-zero only for Voronoi neighbours, and each term
    ``kappa (C_k - z_k) + dC_k/dt`` needs ``k``'s neighbours); no tracking guarantee.

    Parameters
    ----------
    kappa : float, optional
        The feedback gain (1/s); default 1.

    Examples
    --------
    >>> from coverage_ctrl import scenarios, simulate
    >>> res = simulate(scenarios.moving_gaussian(), TVDDistributed(kappa=2.0), duration=1.0)
    >>> res.controller, res.agent, str(res.status.code)
    ('tvd-d1', 'integrator', 'completed')
    """

    kappa: float = 1.0
    name: ClassVar[str] = "tvd-d1"
    agent: ClassVar[Literal["unicycle", "integrator", "diff-drive"]] = "integrator"
    #: Lee et al. 2015, Sec. IV: the Neumann truncation needs two hops; it carries no tracking guarantee.
    claims: ClassVar[frozenset[Claim]] = frozenset({Claim.DISTRIBUTED})
    hops: ClassVar[int] = 2

    def __post_init__(self) -> None:
        check_positive("kappa", self.kappa, unit="1/s")

    def inputs(self, obs: Observation) -> NDArray[np.float64]:
        J, rhs = drift_terms(obs, self.kappa)
        return (rhs + J @ rhs).reshape(-1, 2)


def _through_look_ahead(obs: Observation, zdot: NDArray[np.float64]) -> NDArray[np.float64]:
    """Differential-drive inputs ``(v, omega)`` that move the look-ahead points at ``zdot`` exactly."""
    theta = np.arctan2(obs.heading[:, 1], obs.heading[:, 0])
    return near_identity(zdot, theta, DiffDriveModel.look_ahead(obs.v, obs.omega0))


@dataclass(frozen=True, repr=False)
class TVDCentralisedDiffDrive(TVDCentralised):
    """:class:`TVDCentralised` on the look-ahead points of differential-drive robots, through the near-identity
    map without saturation (the point's velocity is the law's; the robots' speeds are whatever that takes:
    ``input_bound`` is not claimed, and is measured).

    Parameters
    ----------
    kappa, cond_max : float, optional
        As :class:`TVDCentralised`.

    Examples
    --------
    >>> from coverage_ctrl import scenarios, simulate
    >>> from coverage_ctrl.analysis.claims import tracking
    >>> res = simulate(scenarios.splitting_mixture(), TVDCentralisedDiffDrive(kappa=2.0), duration=3.0)
    >>> res.agent, res.u.shape[1:], str(res.status.code), tracking(res).ok
    ('diff-drive', (6, 2), 'completed', True)
    """

    name: ClassVar[str] = "tvd-c-dd"
    agent: ClassVar[Literal["unicycle", "integrator", "diff-drive"]] = "diff-drive"

    def inputs(self, obs: Observation) -> NDArray[np.float64]:
        return _through_look_ahead(obs, super().inputs(obs))


@dataclass(frozen=True, repr=False)
class TVDDistributedDiffDrive(TVDDistributed):
    """:class:`TVDDistributed` on the look-ahead points of differential-drive robots, through the near-identity
    map without saturation (two hops, as TVD-D1: the map is per robot).

    Parameters
    ----------
    kappa : float, optional
        As :class:`TVDDistributed`.

    Examples
    --------
    >>> from coverage_ctrl import scenarios, simulate
    >>> res = simulate(scenarios.moving_gaussian(), TVDDistributedDiffDrive(), duration=1.0)
    >>> res.controller, res.agent, str(res.status.code)
    ('tvd-d1-dd', 'diff-drive', 'completed')
    """

    name: ClassVar[str] = "tvd-d1-dd"
    agent: ClassVar[Literal["unicycle", "integrator", "diff-drive"]] = "diff-drive"

    def inputs(self, obs: Observation) -> NDArray[np.float64]:
        return _through_look_ahead(obs, super().inputs(obs))
