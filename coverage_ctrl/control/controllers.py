"""Coverage controllers behind one small interface.

A controller is any object that follows :class:`~coverage_ctrl.control.problem.Controller`
(``name``, ``agent``, ``bounded``, ``validate(scenario)``, ``inputs(obs)``); subclassing it
gives the defaults, and its docstring runs a complete user controller. Register one
(:func:`coverage_ctrl.simulation.registry.register_controller`) to make it available to ``sweep`` and
``verify``.

Everything in an :class:`Observation` that a controller might need (the
tessellation, centroid Jacobian, BLF gradient) is computed at most once per step.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar, Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._common.validation import check_positive, describe_indices, is_real, per_agent
from .declared import Claim, declared_claims, declared_hops
from .problem import Controller, Observation, Scenario

__all__ = [
    "AuthorsBLF",
    "BLFController",
    "CBFFilter",
    "CappedLloyd",
    "Controller",
    "LloydIntegrator",
    "NaiveClip",
    "Observation",
    "UnsaturatedUnicycle",
]


@dataclass(frozen=True, repr=False)
class BLFController(Controller):
    """The paper's controller, eq. (11): ``u_k = w0_k + gamma_k sign(w0_k) s(<g_k, e^{j theta_k}>)``.

    Parameters
    ----------
    gamma : float or array_like, optional
        Gain (rad/s), scalar or per agent, ``0 < gamma_k <= w_max_k - |w0_k|`` (eq. 16,
        which keeps ``|u_k| <= w_max``). Default: that bound.
    switching : {"sign", "sigmoid"}
        ``"sign"`` is the paper's ``s = sign`` (with ``sign(0) = 0``); ``"sigmoid"`` is the
        authors' implementation ``s(x) = x / (|x| + eps)``.
    eps : float, optional
        Smoothing of ``"sigmoid"`` (units of ``<g, e>``: V per length); required there.

    Examples
    --------
    >>> from coverage_ctrl import scenarios, simulate
    >>> ctl = BLFController(switching="sigmoid", eps=2.0)
    >>> res = simulate(scenarios.paper(), ctl, dt=0.05, duration=5.0)
    >>> res.controller, bool(np.all(np.abs(res.u) <= 0.5)), bool(res.V[-1] < res.V[0])
    ('blf-sigmoid', True, True)
    """

    gamma: float | ArrayLike | None = None
    switching: Literal["sign", "sigmoid"] = "sign"
    eps: float | None = None

    @property
    def name(self) -> str:  # type: ignore[override]
        """The registry key of this switching: ``"blf-sign"`` or ``"blf-sigmoid"``."""
        return f"blf-{self.switching}"

    pointwise: ClassVar[bool] = True  # eq. (11) is per agent (per-agent gains: see gains)
    #: The paper's claims: Sec. III-D (invariance), eq. (16) (input bound), eq. (14) (descent), III-C, III-B.
    claims: ClassVar[frozenset[Claim]] = frozenset({Claim.REGION_INVARIANCE, Claim.INPUT_BOUND, Claim.V_DESCENT,
                                                    Claim.CONVERGENCE, Claim.DISTRIBUTED})

    def __post_init__(self) -> None:
        if self.switching not in ("sign", "sigmoid"):
            raise ValueError(f"switching must be 'sign' or 'sigmoid'; got {self.switching!r}")
        if self.switching == "sigmoid":
            if self.eps is None or not (np.isfinite(self.eps) and self.eps > 0):
                raise ValueError(
                    "switching='sigmoid' needs eps > 0 (the authors use eps = 2 in mm units); "
                    f"got {self.eps!r}"
                )
        elif self.eps is not None:
            raise ValueError("eps is used only with switching='sigmoid'")
        if self.gamma is not None:
            g = np.asarray(self.gamma, dtype=float)
            if not np.all(np.isfinite(g)) or np.any(g <= 0):
                raise ValueError(f"gamma must be finite and > 0 (rad/s); got {self.gamma!r}")

    def gains(self, omega0: NDArray[np.float64], w_max: NDArray[np.float64],
              agents_per_run: int | None = None) -> NDArray[np.float64]:
        """Per-agent ``gamma_k``: the given gain, or the eq. (16) bound by default.

        Parameters
        ----------
        omega0, w_max : ndarray, shape (M,)
        agents_per_run : int, optional
            In the batch engine, ``M`` stacks runs of this many agents each, and a gain per agent applies to
            every run's agents in turn (:class:`~coverage_ctrl.simulation.ensemble.PointwiseObservation`).
        """
        bound = w_max - np.abs(omega0)
        if self.gamma is None:
            return bound
        n = len(omega0)
        if agents_per_run and np.size(self.gamma) == agents_per_run and n % agents_per_run == 0:
            return np.tile(per_agent("gamma", self.gamma, agents_per_run), n // agents_per_run)
        return per_agent("gamma", self.gamma, n)

    def validate(self, scenario: Scenario) -> None:
        omega0, w_max = scenario.omega0, scenario.w_max
        if self.gamma is not None and np.size(self.gamma) not in (1, scenario.n):
            raise ValueError(
                f"gamma must be a scalar or have {scenario.n} entries; got {np.size(self.gamma)}"
            )
        gamma = self.gains(omega0, w_max)
        bound = w_max - np.abs(omega0)
        bad = np.flatnonzero(gamma > bound * (1 + 1e-12))
        if bad.size:
            k = int(bad[0])
            raise ValueError(
                f"gamma exceeds the input-constraint bound w_max - |omega0| (eq. 16) for agent(s) "
                f"{describe_indices(bad)}: agent {k} has gamma={gamma[k]:.6g} rad/s, bound "
                f"{bound[k]:.6g} rad/s (valid range: 0 < gamma <= {bound[k]:.6g})"
            )

    def switch(self, x: NDArray[np.float64]) -> NDArray[np.float64]:
        """The switching function ``s``."""
        if self.switching == "sign":
            return np.sign(x)
        return x / (np.abs(x) + self.eps)

    def gradient(self, obs: Observation) -> NDArray[np.float64]:
        """``g_k``, shape (N, 2); mutants override this to use a wrong gradient."""
        return obs.g

    def switching_argument(self, obs: Observation, g: NDArray[np.float64] | None = None) -> NDArray[np.float64]:
        """``x_k = <g_k, e^{j theta_k}>``, shape (N,), from ``g`` (default :meth:`gradient`).

        Parameters
        ----------
        obs : Observation
            Supplies the headings (and the gradient when ``g`` is not given).
        g : ndarray, shape (N, 2), optional
            The ``g_k`` to use (the message-passing computation passes what each agent received).
        """
        return np.einsum("ij,ij->i", self.gradient(obs) if g is None else g, obs.heading)

    def law(self, obs: Observation, x: NDArray[np.float64]) -> NDArray[np.float64]:
        """Eq. (11) given the switching arguments ``x``: ``w0_k + gamma_k sign(w0_k) s(x_k)``, shape (N,).

        The one place the BLF input is written: :meth:`inputs`, the message-passing
        computation (:func:`~coverage_ctrl.control.distributed.message_passing_inputs`) and the
        verifier's mutants all call it.

        Parameters
        ----------
        obs : Observation
            Supplies ``omega0`` and ``w_max``.
        x : ndarray, shape (N,)
            The switching arguments (:meth:`switching_argument`).

        Examples
        --------
        >>> from coverage_ctrl import scenarios, tessellate
        >>> s = scenarios.paper()
        >>> obs = Observation.from_scenario(s, s.pose0, s.z0, tessellate(s.z0, s.region))
        >>> ctl = BLFController()
        >>> u = ctl.law(obs, np.array([1.0, -2.0, 0.0]))   # gamma = w_max - |w0|
        >>> np.round(u, 12).tolist()
        [0.5, 0.1, 0.3]
        >>> bool(np.array_equal(ctl.inputs(obs), ctl.law(obs, ctl.switching_argument(obs))))
        True
        """
        per_run = getattr(obs, "agents_per_run", None)  # the batch engine's stacked runs
        gamma = self.gains(obs.omega0, obs.w_max) if per_run is None else self.gains(obs.omega0, obs.w_max, per_run)
        return obs.omega0 + gamma * np.sign(obs.omega0) * self.switch(x)

    def inputs(self, obs: Observation) -> NDArray[np.float64]:
        """Eq. (11): :meth:`law` of :meth:`switching_argument`.

        Parameters
        ----------
        obs : Observation
            The agents' state at this instant.
        """
        return self.law(obs, self.switching_argument(obs))


@dataclass(frozen=True, repr=False)
class UnsaturatedUnicycle(Controller):
    """Predecessor [3]: ``u_k = w0_k + gain w0_k v_k <z_k - C_k, e^{j theta_k}>`` (no input bound).

    Gives ``z_k' = -gain v_k^2 <z_k - C_k, e^{j theta_k}> e^{j theta_k}``, so ``H`` never
    increases in continuous time.

    Parameters
    ----------
    gain : float
        ``> 0``, units 1/length^2 (per unit of ``v <z - C, e>``).

    Examples
    --------
    Nothing bounds its input: on the paper scenario a gain of 1e-3 already asks for more
    than ``w_max``.

    >>> from coverage_ctrl import scenarios, simulate
    >>> s = scenarios.paper()
    >>> res = simulate(s, UnsaturatedUnicycle(1e-3), dt=0.05, duration=2.0)
    >>> res.controller, round(float(np.abs(res.u).max() / s.w_max.max()), 2)
    ('unsaturated', 2.78)
    """

    gain: float
    name: ClassVar[str] = "unsaturated"
    pointwise: ClassVar[bool] = True
    #: [3]'s claims: H non-increasing, convergence to a CVT; its input uses ``z_k - C_k`` only (one hop).
    claims: ClassVar[frozenset[Claim]] = frozenset({Claim.H_DESCENT, Claim.CONVERGENCE, Claim.DISTRIBUTED})
    hops: ClassVar[int] = 1

    def __post_init__(self) -> None:
        if not (np.isfinite(self.gain) and self.gain > 0):
            raise ValueError(f"gain must be finite and > 0; got {self.gain!r}")

    def inputs(self, obs: Observation) -> NDArray[np.float64]:
        proj = np.einsum("ij,ij->i", obs.z - obs.centroid, obs.heading)
        return obs.omega0 + self.gain * obs.omega0 * obs.v * proj


@dataclass(frozen=True, repr=False)
class NaiveClip(UnsaturatedUnicycle):
    """:class:`UnsaturatedUnicycle` with its input clipped to ``[-w_max, w_max]``.

    Parameters
    ----------
    gain : float
        As for :class:`UnsaturatedUnicycle`.

    Examples
    --------
    >>> from coverage_ctrl import scenarios, simulate
    >>> res = simulate(scenarios.paper(), NaiveClip(1e-4), dt=0.05, duration=2.0)
    >>> res.controller, bool(np.all(np.abs(res.u) <= 0.5))
    ('naive-clip', True)
    """

    name: ClassVar[str] = "naive-clip"
    pointwise: ClassVar[bool] = True
    #: The clip keeps the sign of ``1 - u / w0``, so [3]'s descent survives it, and adds the bound ``w_max``.
    claims: ClassVar[frozenset[Claim]] = UnsaturatedUnicycle.claims | {Claim.INPUT_BOUND}

    def inputs(self, obs: Observation) -> NDArray[np.float64]:
        return np.clip(super().inputs(obs), -obs.w_max, obs.w_max)


@dataclass(frozen=True, repr=False)
class LloydIntegrator(Controller):
    """Integrator Lloyd (eq. 9): single integrators with ``z_k' = -gain (z_k - C_k)``.

    Parameters
    ----------
    gain : float
        ``> 0`` (1/s). Under a held velocity a step stays inside the region when
        ``gain * dt <= 1`` (it is then a convex combination of ``z_k`` and ``C_k``).

    Examples
    --------
    >>> from coverage_ctrl import scenarios, simulate
    >>> res = simulate(scenarios.paper(), LloydIntegrator(1.0), dt=0.05, duration=2.0)
    >>> res.controller, res.agent, res.u.shape, bool(res.H[-1] < res.H[0])
    ('lloyd', 'integrator', (41, 3, 2), True)
    """

    gain: float
    name: ClassVar[str] = "lloyd"
    agent: ClassVar[Literal["unicycle", "integrator"]] = "integrator"
    pointwise: ClassVar[bool] = True
    #: Cortés et al. 2004: invariance and descent of H for ``gain dt <= 1``, convergence, one-hop information.
    claims: ClassVar[frozenset[Claim]] = frozenset({Claim.REGION_INVARIANCE, Claim.H_DESCENT, Claim.CONVERGENCE,
                                                    Claim.DISTRIBUTED})
    hops: ClassVar[int] = 1

    def __post_init__(self) -> None:
        if not (np.isfinite(self.gain) and self.gain > 0):
            raise ValueError(f"gain must be finite and > 0 (1/s); got {self.gain!r}")

    def inputs(self, obs: Observation) -> NDArray[np.float64]:
        return -self.gain * (obs.z - obs.centroid)


#: The CBF filter's barrier keeps centres this many units in the last place (of the region's
#: coordinates, diameter and each orbit radius) inside the boundary; see :class:`CBFFilter`.
CBF_MARGIN_ULPS = 64


@dataclass(frozen=True, repr=False)
class CBFFilter(Controller):
    r"""A control-barrier-function safety filter around any unicycle controller's input.

    For every half-plane ``h_j(z) = b_j - <a_j, z>`` (unit ``a_j``) the filter keeps
    ``h_j' >= -alpha h_j`` and ``|u| <= w_max`` and, among the turn rates that do, returns
    the one closest to the nominal controller's. Per agent this QP has a closed form.

    **Derivation.** The virtual centre moves as ``z' = v (1 - u/w0) e^{j theta}`` (eq. 8).
    Write ``s = 1 - u/w0`` (the centre's speed factor; ``u = w0 (1 - s)``) and
    ``p_j = v <a_j, e^{j theta}>``. Then ``h_j' = -s p_j`` and the CBF condition is the
    linear inequality ``s p_j <= alpha h_j`` in the scalar ``s``. Held over a sampling
    step ``dt`` the heading turns at ``|u| <= w_max``, so ``<a_j, e>`` drifts by at most
    ``w_max tau`` after ``tau`` seconds and

        ``h_j(t + dt) - h_j(t) >= -dt (s p_j + |s| m)``,  ``m = v w_max dt / 2``.

    The filter therefore imposes ``s p_j + |s| m <= alpha h_j`` (``m = 0``: the
    continuous-time condition; ``dt`` from :attr:`Observation.dt` or the ``dt``
    parameter), which gives ``h_j(t + dt) >= (1 - alpha dt) h_j(t)``: the sampled run
    stays strictly inside when ``alpha dt < 1``. In floating point a slack that shrinks
    geometrically reaches the rounding error of ``z = r + (v/w0) j e^{j theta}`` (found:
    a nominal law that always pushes outward put a centre exactly on the wall after 66
    steps), so ``h_j`` is taken from the region shrunk by :data:`CBF_MARGIN_ULPS` units
    in the last place of the coordinates and orbit radii: ``h_j - delta`` clipped at 0,
    which keeps every centre that far inside. Split by the sign of ``s``:

    * ``s >= 0``: ``s (p_j + m) <= alpha h_j``, i.e. ``s <= alpha h_j / (p_j + m)`` when
      ``p_j + m > 0`` (no bound otherwise);
    * ``s <= 0``: ``s (p_j - m) <= alpha h_j``, i.e. ``s >= alpha h_j / (p_j - m)`` when
      ``p_j - m < 0``.

    With ``h_j > 0`` (the centre inside) every upper bound is ``> 0`` and every lower
    bound ``< 0``: the feasible set is an interval ``[lo, hi]`` that contains ``s = 0``
    (``u = w0``, the centre stands still). The input bound ``|u| <= w_max`` is
    ``s in [1 - w_max/|w0|, 1 + w_max/|w0|]``, which contains 0 as ``|w0| < w_max``.
    ``|u - u_nom| = |w0| |s - s_nom|``, so the QP's solution is the clip of
    ``s_nom = 1 - u_nom / w0`` into the intersection of the two intervals, never empty:
    the filter cannot be infeasible while the centres are inside. It is as distributed
    as the nominal law (agent ``k`` uses its own pose and the region only).

    Parameters
    ----------
    nominal : Controller
        A unicycle controller (its ``agent`` must be ``"unicycle"``); its input may exceed
        ``w_max`` (the filter clips it).
    alpha : float, optional
        The class-K gain (1/s), ``> 0``; default 1. ``alpha dt < 1`` is required for the
        sampled guarantee and checked when ``dt`` is known.
    dt : float or None, optional
        The holding period (s) used for the sampling margin ``m`` when the observation
        does not carry one; ``0`` gives the continuous-time filter.
    label : str or None, optional
        The filter's :attr:`name` (a registry key); default ``cbf(<nominal name>)``.
    margin : float, optional
        A length ``>= 0``: the filter keeps the centres it *measures* this far inside (it uses
        ``h_j - margin``), so that a measurement error smaller than ``margin`` cannot put the true
        centre outside; default 0. A centre measured within ``margin`` of a wall may not move
        towards it.

    Raises
    ------
    ValueError
        At construction, for a bad ``alpha`` or ``dt`` or ``alpha dt >= 1``; from
        :meth:`inputs`, if a centre is on or outside the boundary, ``|w0| >= w_max`` for an
        agent (the interval may then be empty), the observation's ``dt``, ``v``, ``w_max``
        or headings are not finite and positive where they must be, or the nominal
        controller returns something other than ``N`` finite turn rates.

    Examples
    --------
    An agent heading straight at a wall 1 length away, with a nominal law that drives
    its centre forward at full speed, is slowed to ``h' = -alpha h`` (here ``dt = 0``):

    >>> from coverage_ctrl import Region, tessellate
    >>> class Forward(Controller):
    ...     def inputs(self, obs):
    ...         return -obs.w_max   # s = 1 + w_max / w0 = 3
    >>> region = Region.rectangle(0, 0, 10, 10)
    >>> z = np.array([[9.0, 5.0]])
    >>> obs = Observation(t=0.0, pose=np.array([[9.0, 3.0, 0.0]]), z=z, v=np.array([1.0]),
    ...                   omega0=np.array([0.5]), w_max=np.array([1.0]), region=region,
    ...                   tess=tessellate(z, region))
    >>> u = CBFFilter(Forward(), alpha=0.2, dt=0.0).inputs(obs)
    >>> float(1 - u[0] / 0.5)   # s = alpha h / p = 0.2 * 1 / 1
    0.2
    """

    nominal: Controller
    alpha: float = 1.0
    dt: float | None = None
    label: str | None = None
    margin: float = 0.0

    def __post_init__(self) -> None:
        if not (is_real(self.margin) and np.isfinite(self.margin) and self.margin >= 0):
            raise ValueError(f"margin must be a finite length >= 0; got {self.margin!r}")
        if not callable(getattr(self.nominal, "inputs", None)):
            raise TypeError(f"nominal must be a controller with inputs(obs); got {type(self.nominal).__name__}")
        if getattr(self.nominal, "agent", "unicycle") != "unicycle":
            raise ValueError(f"nominal must be a unicycle controller; got agent={self.nominal.agent!r}")
        if not (is_real(self.alpha) and np.isfinite(self.alpha) and self.alpha > 0):
            raise ValueError(f"alpha must be a finite number > 0 (1/s); got {self.alpha!r}")
        if self.dt is not None and not (is_real(self.dt) and np.isfinite(self.dt) and self.dt >= 0):
            raise ValueError(f"dt must be a finite number >= 0 (s) or None; got {self.dt!r}")
        if self.dt is not None and self.alpha * self.dt >= 1:
            raise ValueError(f"alpha * dt must be < 1 for the sampled CBF guarantee; got alpha={self.alpha!r} 1/s, "
                             f"dt={self.dt!r} s (valid: alpha < {1 / self.dt:.6g} 1/s)")

    @property
    def claims(self) -> frozenset[Claim]:  # type: ignore[override]
        """Region invariance and ``|u| <= w_max``, and distributedness where the nominal law declares it (the
        filter uses agent ``k``'s own pose and the region only)."""
        own = {Claim.REGION_INVARIANCE, Claim.INPUT_BOUND}
        return frozenset(own | (declared_claims(self.nominal) & {Claim.DISTRIBUTED}))

    @property
    def hops(self) -> int:  # type: ignore[override]
        """The nominal law's hops."""
        return declared_hops(self.nominal)

    @property
    def name(self) -> str:  # type: ignore[override]
        """:attr:`label`, or ``cbf(<the nominal controller's name>)``."""
        if self.label is not None:
            return self.label
        return f"cbf({getattr(self.nominal, 'name', type(self.nominal).__name__)})"

    def validate(self, scenario: Scenario) -> None:
        if self.margin >= scenario.region.inradius:  # refused before the run (found: it raised at t = 0)
            raise ValueError(f"CBFFilter: margin {self.margin!r} must be below the region's inradius "
                             f"{scenario.region.inradius:.6g} (no centre could move at all)")
        check = getattr(self.nominal, "validate", None)
        if callable(check):
            check(scenario)

    def interval(self, obs: Observation) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """The feasible speed factors ``[lo, hi]`` of ``s = 1 - u / w0``, each shape (N,).

        Both CBF and input constraints are included; ``lo <= 0 <= hi`` whenever every
        centre is strictly inside.
        """
        dt = obs.dt if obs.dt is not None else (self.dt or 0.0)
        if not (is_real(dt) and np.isfinite(dt) and dt >= 0):
            raise ValueError(f"obs.dt must be a finite number >= 0 (s) or None; got {obs.dt!r}")
        for name, val in (("v", obs.v), ("w_max", obs.w_max)):
            if not np.all(np.isfinite(val) & (np.asarray(val) > 0)):
                k = int(np.flatnonzero(~(np.isfinite(val) & (np.asarray(val) > 0)))[0])
                raise ValueError(f"obs.{name} must be finite and > 0 for every agent; agent {k} has {val[k]!r}")
        fast = np.flatnonzero(~(np.abs(obs.omega0) < obs.w_max))
        if fast.size:
            k = int(fast[0])
            raise ValueError(f"CBFFilter needs 0 < |omega0| < w_max (then u = omega0 is always admissible); agent {k} "
                             f"has omega0 = {obs.omega0[k]!r}, w_max = {obs.w_max[k]!r}")
        if not np.all(np.isfinite(obs.pose[:, 2])):
            k = int(np.flatnonzero(~np.isfinite(obs.pose[:, 2]))[0])
            raise ValueError(f"obs.pose headings must be finite; agent {k} has {obs.pose[k, 2]!r}")
        if self.alpha * dt >= 1:
            raise ValueError(f"alpha * dt must be < 1 for the sampled CBF guarantee; got alpha={self.alpha!r} 1/s, "
                             f"dt={dt!r} s (valid: alpha < {1 / dt:.6g} 1/s)")
        if self.margin >= obs.region.inradius:
            raise ValueError(f"CBFFilter: margin {self.margin!r} must be below the region's inradius "
                             f"{obs.region.inradius:.6g} (no centre could move at all)")
        h = obs.region.slack(obs.z)  # (N, m)
        bad = np.flatnonzero(h.min(axis=1) <= 0)
        if bad.size:
            k = int(bad[0])
            raise ValueError(f"CBFFilter needs every virtual centre strictly inside; agent(s) "
                             f"{describe_indices(bad)} are not (agent {k} has slack {h[k].min():.6g}, must be > 0)")
        p = obs.v[:, None] * (obs.heading @ obs.region.A.T)  # (N, m): h_j' = -s p_j
        m = (0.5 * dt * obs.v * obs.w_max)[:, None]
        scale = np.abs(obs.region.vertices).max() + obs.region.diameter + obs.v / np.abs(obs.omega0)
        delta = CBF_MARGIN_ULPS * np.finfo(float).eps * scale  # (N,): rounding of z, with room to spare
        ah = self.alpha * np.maximum(h - delta[:, None] - self.margin, 0.0)
        with np.errstate(divide="ignore", invalid="ignore"):
            up = np.where(p + m > 0, ah / (p + m), np.inf)
            down = np.where(p - m < 0, ah / (p - m), -np.inf)
        reach = obs.w_max / np.abs(obs.omega0)
        return np.maximum(down.max(axis=1), 1.0 - reach), np.minimum(up.min(axis=1), 1.0 + reach)

    def inputs(self, obs: Observation) -> NDArray[np.float64]:
        raw = self.nominal.inputs(obs)
        try:
            u_nom = np.asarray(raw, dtype=float)
        except (TypeError, ValueError):
            u_nom = np.full(0, np.nan)
        n = len(obs.z)
        if u_nom.shape != (n,) or not np.all(np.isfinite(u_nom)):
            what = (f"shape {u_nom.shape}" if u_nom.shape != (n,)
                    else f"non-finite values {u_nom[~np.isfinite(u_nom)][:3]}")
            raise ValueError(f"the nominal controller {getattr(self.nominal, 'name', type(self.nominal).__name__)!r} "
                             f"returned {what}; the filter needs {n} finite turn rates (rad/s), shape ({n},)")
        lo, hi = self.interval(obs)
        if np.any(lo > hi):  # impossible after interval()'s checks; never return a violating input silently
            k = int(np.flatnonzero(lo > hi)[0])
            raise ValueError(f"CBFFilter: empty feasible interval for agent {k} ([{lo[k]!r}, {hi[k]!r}])")
        s = np.clip(1.0 - u_nom / obs.omega0, lo, hi)
        return np.clip(obs.omega0 * (1.0 - s), -obs.w_max, obs.w_max)


@dataclass(frozen=True, repr=False)
class AuthorsBLF(Controller):
    r"""The authors' published implementation of the BLF law (Liu, Zhang, Le, Qin, Liu, Hirche, IEEE T-ASE 2024,
    arXiv 2304.05723), as their MATLAB code computes it.

    ``u_k = w0_k + gamma_rel w0_k s(<g_k, e^{j theta_k}>)``, ``s(x) = x / (|x| + eps)``, so that
    ``|u_k| < |w0_k| (1 + gamma_rel)`` (its declared bound, :meth:`input_limit`). Three differences from
    :class:`BLFController` (sigmoid switching), each the code's, not the paper's:

    * the gain multiplies ``w0`` (``gamma = gamma_rel |w0|`` in the paper's form), with no check against
      ``w_max``: the code stores a saturation ``wSat`` and never applies it;
    * the barrier's walls are normalised as the code does (``barrier = "authors"``,
      :func:`~coverage_ctrl.control.blf.barrier_rows`): wall ``j``'s slack is its distance divided by
      ``sqrt(1 + b_j^2)``, so the law depends on where the origin of coordinates is;
    * the code integrates with forward Euler: run it with ``simulate(..., integrator="euler")`` to
      reproduce their runs (the registered ``blf-authors`` does; the exact arc stays the default).

    Its centre moves as ``z_k' = -v_k gamma_rel s(<g_k, e_k>) e_k`` (eq. 8), so ``V' = sum_k <g_k, z_k'> <= 0``
    in continuous time with either wall normalisation (each is a sum of positive barrier terms).

    Parameters
    ----------
    gamma_rel : float, optional
        The gain relative to the orbit rate, ``> 0``; their code uses 1.
    eps : float, optional
        The sigmoid's smoothing, ``> 0`` (units of ``<g, e>``); their code uses 2.

    Examples
    --------
    >>> from coverage_ctrl import scenarios, simulate
    >>> s = scenarios.authors_case(1)
    >>> res = simulate(s, AuthorsBLF(), dt=0.01, duration=1.0, integrator="euler")
    >>> res.controller, res.barrier, res.integrator, res.input_limit.tolist()[:2]
    ('blf-authors', 'authors', 'euler', [1.6, 1.6])
    """

    gamma_rel: float = 1.0
    eps: float = 2.0
    name: ClassVar[str] = "blf-authors"
    barrier: ClassVar[Literal["unit", "authors"]] = "authors"
    pointwise: ClassVar[bool] = True
    #: The journal paper's claims (its abstract): the state and input constraints hold, the BLF descends, the
    #: agents converge to a CVT, with a distributed law (two-hop ``g_k``).
    claims: ClassVar[frozenset[Claim]] = BLFController.claims

    def __post_init__(self) -> None:
        for name in ("gamma_rel", "eps"):
            check_positive(name, getattr(self, name))

    def input_limit(self, scenario: Scenario) -> NDArray[np.float64]:
        """``|w0_k| (1 + gamma_rel)``, shape (N,) (rad/s): the bound the law keeps by construction."""
        return np.abs(np.asarray(scenario.omega0, dtype=float)) * (1.0 + self.gamma_rel)

    def inputs(self, obs: Observation) -> NDArray[np.float64]:
        x = np.einsum("ij,ij->i", obs.g, obs.heading)
        return obs.omega0 + self.gamma_rel * obs.omega0 * x / (np.abs(x) + self.eps)


@dataclass(frozen=True, repr=False)
class CappedLloyd(Controller):
    """Discrete Lloyd with a speed cap (what CoverageControl ships as its ``ClairvoyantCVT`` baseline):
    each step moves every agent straight toward its centroid by ``min(|C_k - p_k|, v_max dt)``
    (Cortés, Martínez, Karataş, Bullo, IEEE T-RA 20(2), 2004, for the Lloyd laws).

    Held as a velocity ``u_k = (C_k - p_k) min(1 / dt, v_max / |C_k - p_k|)`` over the step, so
    ``|u_k| <= v_max`` (:meth:`input_limit`) and the new position lies on the segment from ``p_k`` to
    ``C_k``: inside the (convex) region, and ``H`` does not rise (each agent's term falls with its cell
    fixed, and re-partitioning only lowers it). Single-integrator agents; one-hop information.

    Parameters
    ----------
    v_max : float
        The speed cap (length/s), ``> 0``.

    Raises
    ------
    ValueError
        From :meth:`inputs`, when the observation carries no step ``dt > 0`` (the law is discrete).

    Examples
    --------
    >>> from coverage_ctrl import claims, scenarios, simulate
    >>> res = simulate(scenarios.paper(), CappedLloyd(5.0), dt=0.05, duration=2.0)
    >>> res.agent, claims.input_bound(res).ok, round(claims.input_bound(res).value, 9), bool(res.H[-1] < res.H[0])
    ('integrator', True, 1.0, True)
    """

    v_max: float
    name: ClassVar[str] = "lloyd-capped"
    agent: ClassVar[Literal["unicycle", "integrator"]] = "integrator"
    pointwise: ClassVar[bool] = True
    claims: ClassVar[frozenset[Claim]] = frozenset({Claim.REGION_INVARIANCE, Claim.INPUT_BOUND, Claim.H_DESCENT,
                                                    Claim.CONVERGENCE, Claim.DISTRIBUTED})
    hops: ClassVar[int] = 1

    def __post_init__(self) -> None:
        if not (is_real(self.v_max) and np.isfinite(self.v_max) and self.v_max > 0):
            raise ValueError(f"v_max must be a finite speed > 0 (length/s); got {self.v_max!r}")

    def input_limit(self, scenario: Scenario) -> NDArray[np.float64]:
        """``v_max`` for every agent, shape (N,) (length/s)."""
        return np.full(len(np.atleast_1d(scenario.w_max)), float(self.v_max))

    def inputs(self, obs: Observation) -> NDArray[np.float64]:
        dt = obs.dt
        if dt is None or not dt > 0:
            raise ValueError(f"CappedLloyd is a discrete law and needs the step: obs.dt must be > 0 (s); got {dt!r}")
        d = obs.centroid - obs.z
        dist = np.linalg.norm(d, axis=1)
        with np.errstate(divide="ignore", invalid="ignore"):
            scale = np.where(dist > 0, np.minimum(1.0 / dt, self.v_max / dist), 0.0)
        return d * scale[:, None]
