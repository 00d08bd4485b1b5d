"""What practitioners run on real robots (the Robotarium's practice): single-integrator Lloyd on each
differential-drive robot's look-ahead point, mapped to ``(v, omega)`` by the near-identity map, and the
same filtered by barrier certificates.

* :class:`RobotariumLloyd` (``robotarium-lloyd``): ``u_k = gain (C_k - z_k)``, then
  :func:`~coverage_ctrl.control.dynamics.near_identity` with the Robotarium's saturation (``u_k`` scaled
  to the speed limit ``v_max``, ``omega`` clipped to ``omega_max``).
* :class:`RobotariumLloydBC` (``robotarium-lloyd-bc``): the same nominal ``u``, filtered by the
  certificate QP (:func:`~coverage_ctrl.control.certificates.certify`) on the look-ahead points, with
  the robots' input bounds inside the QP, then mapped exactly.

Why the claims hold (continuous time). The look-ahead point ``z = p + l e_theta`` moves at
``z' = v e + l omega e_perp``. Unsaturated, ``z' = u``. Scaling ``u`` by ``s_k > 0`` and clipping
``omega`` (factor ``c_k`` in ``(0, 1]``) give ``<z_k - C_k, z_k'> = -(s_k / gain)(<e, u>^2 + c_k <e_perp,
u>^2) <= 0``, so ``dH/dt = sum_k 2 M_k <z_k - C_k, z_k'> <= 0``, zero only where every ``z_k = C_k``:
H descends and the run approaches a CVT. With this package's look-ahead ``l = v / |omega0|`` and
``|omega0| < w_max``, a ``u`` scaled to ``|u| <= v_max`` turns at ``|omega| <= v_max / l = |omega0| <
omega_max``: the clip never binds, so ``z' = s_k u_k`` points at the centroid, inside the convex
region, and the look-ahead points stay inside. The robots need not: ``p = z - l e`` can be up to ``l``
outside (found by an attack: a start with the robot 1.4 m outside the arena, its look-ahead point inside,
passed a check of the look-ahead points only). Region invariance is checked on robots and look-ahead
points alike (the model's ``robot_in_region``), so the unfiltered law does not declare it.
Sampled, ``H`` is held to a descent per step (the model's ``steers_centre``: the look-ahead point moves as
commanded); a check of ``dH/dt`` at the samples alone is ``-gain sum 2 M |C - z|^2`` by construction and
cannot fail (found: with ``gain dt = 3.3`` H rose in 214 of 606 steps while it passed).

For the filtered law, the certificate keeps look-ahead points ``r + l_i + l_j`` apart and ``r/2 + l_k``
from every wall (``offsets``), so by the triangle inequality the robots ``p = z - l e`` are ``r`` apart
and ``r/2`` inside: the robots' separation and the look-ahead points' invariance follow from the
certificate's, from any start in that set. Its input bounds (``|v| <= v_max``, ``|omega| <=
omega_max``, linear in ``u``) are rows of the QP, so no saturation after it breaks the certificate, and
``u = 0`` keeps the QP feasible in the set. Outside it (a crowded start) the QP may be infeasible: the
run then ends ``controller_failed`` (:class:`~coverage_ctrl.ControllerFailure`), never with an
unchecked input. Sampled runs hold the input over a step, which the argument does not cover: the
claims are measured at every sample.

The certificate's gains are the Robotarium's (``gamma = 100``, walls ``0.4 gamma``) for its arena,
``[-1.6, 1.6] x [-1, 1]`` m; on another region they apply in coordinates scaled by the ratio of its
diameter to the arena's (:attr:`~coverage_ctrl.control.certificates.BarrierCertificate.scale`), so the
certificate is the same at every scale.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar, Literal

import numpy as np
from numpy.typing import NDArray

from .._common.errors import ControllerFailure
from .._common.validation import check_positive
from .certificates import BarrierCertificate, InputBox, certify
from .declared import Claim
from .dynamics import DiffDriveModel, near_identity
from .problem import Controller, Observation, Scenario

__all__ = ["ROBOTARIUM_ARENA", "RobotariumLloyd", "RobotariumLloydBC"]

#: The Robotarium's arena ``(x_min, x_max, y_min, y_max)`` in metres: its gains are tuned for it.
ROBOTARIUM_ARENA = (-1.6, 1.6, -1.0, 1.0)
_ARENA_DIAMETER = float(np.hypot(ROBOTARIUM_ARENA[1] - ROBOTARIUM_ARENA[0], ROBOTARIUM_ARENA[3] - ROBOTARIUM_ARENA[2]))


#: How far (in units in the last place of the coordinates) a start may lie outside the certificate's safe
#: set and still count as on its boundary.
_BOUNDARY_ULPS = 64


@dataclass(frozen=True, repr=False)
class RobotariumLloyd(Controller):
    """Lloyd on the look-ahead points of differential-drive robots, through the near-identity map.

    Parameters
    ----------
    gain : float, optional
        ``k`` in ``u_k = k (C_k - z_k)`` (1/s), > 0; default 1.

    Examples
    --------
    >>> from coverage_ctrl import scenarios, simulate
    >>> res = simulate(scenarios.robotarium(6, seed=0), RobotariumLloyd(), duration=5.0)
    >>> res.agent, res.u.shape[1:], str(res.status.code), bool(res.H[-1] < res.H[0])
    ('diff-drive', (6, 2), 'completed', True)
    """

    gain: float = 1.0
    name: ClassVar[str] = "robotarium-lloyd"
    agent: ClassVar[Literal["unicycle", "integrator", "diff-drive"]] = "diff-drive"
    pointwise: ClassVar[bool] = True
    #: Not region_invariance: the robots can be up to l outside while their look-ahead points are inside.
    claims: ClassVar[frozenset[Claim]] = frozenset({Claim.INPUT_BOUND, Claim.H_DESCENT, Claim.CONVERGENCE,
                                                    Claim.DISTRIBUTED})
    hops: ClassVar[int] = 1

    def __post_init__(self) -> None:
        check_positive("gain", self.gain)

    def nominal(self, obs: Observation) -> NDArray[np.float64]:
        """``gain (C_k - z_k)``, shape (N, 2) (length/s)."""
        return self.gain * (obs.centroid - obs.z)

    def inputs(self, obs: Observation) -> NDArray[np.float64]:
        theta = np.arctan2(obs.heading[:, 1], obs.heading[:, 0])
        return near_identity(self.nominal(obs), theta, DiffDriveModel.look_ahead(obs.v, obs.omega0),
                             magnitude_limit=obs.v, omega_max=obs.w_max)


@dataclass(frozen=True, repr=False)
class RobotariumLloydBC(Controller):
    """:class:`RobotariumLloyd` filtered by barrier certificates (robots apart, look-ahead points inside).

    Parameters
    ----------
    gain : float, optional
        The nominal law's ``k`` (1/s), > 0; default 1.
    safety_radius : float or None, optional
        ``r``: the distance kept between robots (length, > 0); default ``None``: the scenario's
        ``safety_radius`` (if that is 0, the certificate keeps the look-ahead offsets only, and robots
        apart by more than 0).
    gamma : float, optional
        The pair gain for a region of the Robotarium arena's size, > 0; default 100 (the Robotarium's).
    wall_gain : float, optional
        The walls' gain relative to ``gamma``, > 0; default 0.4 (the Robotarium's).

    Raises
    ------
    ControllerFailure
        From :meth:`inputs`, when the QP is infeasible or its solution fails the check
        (:func:`~coverage_ctrl.control.certificates.certify`); :func:`~coverage_ctrl.simulate` ends the run
        ``controller_failed``.

    Examples
    --------
    >>> from coverage_ctrl import claims, scenarios, simulate
    >>> res = simulate(scenarios.robotarium(6, seed=0), RobotariumLloydBC(), duration=5.0)
    >>> str(res.status.code), claims.separation(res).ok, claims.state_constraint(res).ok
    ('completed', True, True)
    """

    gain: float = 1.0
    safety_radius: float | None = None
    gamma: float = 100.0
    wall_gain: float = 0.4
    name: ClassVar[str] = "robotarium-lloyd-bc"
    agent: ClassVar[Literal["unicycle", "integrator", "diff-drive"]] = "diff-drive"
    claims: ClassVar[frozenset[Claim]] = frozenset({Claim.REGION_INVARIANCE, Claim.SEPARATION, Claim.INPUT_BOUND})

    def __post_init__(self) -> None:
        for name in ("gain", "gamma", "wall_gain"):
            check_positive(name, getattr(self, name))
        if self.safety_radius is not None:
            check_positive("safety_radius", self.safety_radius)

    def separation(self, scenario: Scenario) -> float:
        """The distance kept between robots on ``scenario`` (length): ``safety_radius``, or the scenario's."""
        return float(scenario.safety_radius if self.safety_radius is None else self.safety_radius)

    def start_outside(self, scenario: Scenario) -> str | None:
        """Why the start is outside the certificate's safe set (look-ahead points ``r + l_i + l_j`` apart and
        ``r / 2 + l_k`` from the walls), or ``None``: the claims are made from that set (outside it the QP can
        be infeasible: the run then ends ``controller_failed``)."""
        r = self.separation(scenario)
        z, look = scenario.z0, DiffDriveModel.look_ahead(scenario.v, scenario.omega0)
        # the set is closed: a start on its boundary is in it, to the rounding of the coordinates (found by an
        # attack: a start placed exactly on the wall margin was refused as "0.11 from a wall, less than 0.11")
        tol = _BOUNDARY_ULPS * float(np.finfo(float).eps) * (float(np.abs(z).max()) + scenario.region.diameter)
        if scenario.n > 1:
            i, j = np.triu_indices(scenario.n, 1)
            gap = np.linalg.norm(z[i] - z[j], axis=1) - (r + look[i] + look[j])
            k = int(np.argmin(gap))
            if gap[k] < -tol:
                need = r + look[i[k]] + look[j[k]]
                return (f"the look-ahead points of robots {i[k]} and {j[k]} are {gap[k] + need:.6g} apart, less "
                        f"than r + l_i + l_j = {need:.6g}")
            robots = DiffDriveModel().initial(scenario.pose0, scenario.v, scenario.omega0)[0][:, :2]
            apart = np.linalg.norm(robots[i] - robots[j], axis=1)
            k = int(np.argmin(apart))
            if not apart[k] > 0:  # r = 0 allows look-ahead points 2 l apart with the robots on one point
                return f"robots {i[k]} and {j[k]} start at the same point"
        wall = scenario.region.slack(z).min(axis=1) - (0.5 * r + look)
        k = int(np.argmin(wall))
        if wall[k] < -tol:
            return (f"robot {k}'s look-ahead point is {wall[k] + 0.5 * r + look[k]:.6g} from a wall, less than "
                    f"r / 2 + l = {0.5 * r + look[k]:.6g}")
        return None

    def certificate(self, obs: Observation) -> BarrierCertificate:
        """The certificate on ``obs``'s region: radius ``r`` (``safety_radius``, or the observation's), the
        Robotarium's gains scaled to the region, walls kept ``r / 2`` from the robots."""
        r = float(obs.safety_radius if self.safety_radius is None else self.safety_radius)
        return BarrierCertificate(radius=r, gamma=self.gamma, wall_gain=self.wall_gain, wall_margin=0.5 * r,
                                  scale=obs.region.diameter / _ARENA_DIAMETER)

    def offsets(self, obs: Observation) -> NDArray[np.float64]:
        """Each look-ahead point's distance from its robot, ``l_k`` (length): what the certificate adds to ``r``."""
        return DiffDriveModel.look_ahead(obs.v, obs.omega0)

    def inputs(self, obs: Observation) -> NDArray[np.float64]:
        look = DiffDriveModel.look_ahead(obs.v, obs.omega0)
        box = InputBox(np.asarray(obs.heading), np.asarray(obs.v), look * obs.w_max)
        out = certify(self.gain * (obs.centroid - obs.z), obs.z, obs.region, self.certificate(obs), box,
                      self.offsets(obs))
        if not out.status.ok:
            raise ControllerFailure(f"the barrier-certificate QP ended {out.status} (Clarabel: {out.solver_status}, "
                                    f"{out.iterations} iterations, largest constraint violation {out.violation:.3g} "
                                    f"relative, {out.rows} constraints)")
        theta = np.arctan2(obs.heading[:, 1], obs.heading[:, 0])
        vw = near_identity(out.u, theta, look)
        # the box is in the QP: the map needs no clip; rounding is clipped, never more (checked by the QP's tolerance)
        return np.column_stack([np.clip(vw[:, 0], -obs.v, obs.v), np.clip(vw[:, 1], -obs.w_max, obs.w_max)])

