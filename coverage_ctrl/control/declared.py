"""The claims a controller can declare, in one vocabulary, and how to read a controller's declaration.

A controller says what it promises with a class attribute ``claims`` (a frozenset of :class:`Claim`)
and, if it declares :attr:`Claim.INPUT_BOUND`, the bound's value through ``input_limit(scenario)``
(default ``w_max``, the paper's eq. 16). ``hops`` (default 2) is the neighbourhood its input depends
on, when it declares :attr:`Claim.DISTRIBUTED`. The gate checks exactly the declared claims; the
others are still measured and reported as "not claimed" (:mod:`coverage_ctrl.analysis.claims`).

Examples
--------
>>> from coverage_ctrl import BLFController, LloydIntegrator
>>> sorted(map(str, declared_claims(BLFController())))
['convergence', 'distributed', 'input_bound', 'region_invariance', 'v_descent']
>>> sorted(map(str, declared_claims(LloydIntegrator(1.0))))
['convergence', 'distributed', 'h_descent', 'region_invariance']
>>> Claim("input_bound").describe()
'|u_k| <= the declared bound (input_limit) at every sample'
"""

from __future__ import annotations

from enum import StrEnum
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .._common.validation import is_integer, is_real
from .blf import BARRIERS
from .dynamics import agent_model

__all__ = ["CLAIM_TEXT", "STATIC_DENSITY_CLAIMS", "Claim", "declaration_help", "declared_barrier", "declared_claims",
           "declared_hops", "declared_input_limit", "declared_separation", "declared_tracking_rate"]


class Claim(StrEnum):
    """A claim a controller can declare (a ``str``: ``Claim.INPUT_BOUND == "input_bound"``).

    Examples
    --------
    >>> [str(c) for c in Claim]
    ['region_invariance', 'input_bound', 'v_descent', 'h_descent', 'convergence', 'distributed', 'separation',
     'tracking']
    """

    REGION_INVARIANCE = "region_invariance"
    INPUT_BOUND = "input_bound"
    V_DESCENT = "v_descent"
    H_DESCENT = "h_descent"
    CONVERGENCE = "convergence"
    DISTRIBUTED = "distributed"
    SEPARATION = "separation"
    TRACKING = "tracking"

    def describe(self) -> str:
        """What the claim says, in one line."""
        return CLAIM_TEXT[self]


#: What each claim says and how it is checked (:mod:`coverage_ctrl.analysis.claims` has the checks).
CLAIM_TEXT: dict[Claim, str] = {
    Claim.REGION_INVARIANCE: "every centre (position, for integrators; look-ahead point and robot, for differential "
                             "drives) strictly inside the region at every sample",
    Claim.INPUT_BOUND: "|u_k| <= the declared bound (input_limit) at every sample",
    Claim.V_DESCENT: "the barrier Lyapunov function V never rises beyond its sampling allowance (eq. 14)",
    Claim.H_DESCENT: "the coverage cost H never rises (per step where the centre moves as commanded: integrators, "
                     "look-ahead points; dH/dt <= 0 at the samples for constant-speed unicycles)",
    Claim.CONVERGENCE: "progress towards a CVT over the run and in every window until near one (liveness)",
    Claim.DISTRIBUTED: "u_k unchanged when agents beyond the declared number of Voronoi hops move",
    Claim.SEPARATION: "every two robots (their positions, not the centres) at least the declared separation apart "
                      "at every sample",
    Claim.TRACKING: "|z - C(t)| decays exponentially at the declared tracking_rate (fitted over windows of one time "
                    "constant, within the sampling allowance) while it is above the sampling floor",
}


#: The claims whose statement needs a density that does not move: descent of V or H (a moving density changes
#: both with the centres held still) and convergence to a CVT (of which density?). On a run whose scenario's
#: density moves they are neither PASS nor FAIL, declared or not: "not covered (density moves)"
#: (:func:`~coverage_ctrl.analysis.claims.claim_outcomes`); ``tracking`` is the claim made for such runs.
STATIC_DENSITY_CLAIMS: frozenset[Claim] = frozenset({Claim.V_DESCENT, Claim.H_DESCENT, Claim.CONVERGENCE})


def declaration_help(name: str = "this controller") -> str:
    """The message for a controller that declares nothing: what it can declare, and how.

    Examples
    --------
    >>> print(declaration_help("mine").splitlines()[1][:70])
      region_invariance: every centre (position, for integrators; look-ahe
    """
    lines = [f"{name} declares no claims, so the gate has nothing to check (verdict INCONCLUSIVE). Declare them as "
             "a class attribute, e.g. claims = frozenset({Claim.REGION_INVARIANCE, Claim.INPUT_BOUND}) "
             "(from coverage_ctrl import Claim); the vocabulary:"]
    lines += [f"  {c.value}: {CLAIM_TEXT[c]}" for c in Claim]
    lines.append("  (input_bound reads input_limit(scenario), default w_max; distributed reads hops, default 2)")
    return "\n".join(lines)


def _owner(controller: Any) -> str:
    """The class name to put in messages (a guarded controller's inner one)."""
    return type(getattr(controller, "inner", controller)).__name__


def declared_claims(controller: Any) -> frozenset[Claim]:
    """The claims ``controller`` declares (its ``claims`` attribute; none if it has none).

    Parameters
    ----------
    controller : Controller
        Any controller.

    Raises
    ------
    TypeError
        ``claims`` is not a set, frozenset, list or tuple (a string, a dict, a generator that a second read
        would find empty), or reading it raised.
    ValueError
        ``claims`` names something outside the vocabulary (the message lists it).

    Examples
    --------
    >>> class Mine:
    ...     claims = {"input_bound", "region_invariance"}
    >>> sorted(map(str, declared_claims(Mine())))
    ['input_bound', 'region_invariance']
    >>> class Wrong:
    ...     claims = {"safety"}
    >>> try:
    ...     declared_claims(Wrong())
    ... except ValueError as exc:
    ...     print(str(exc).split(";")[0])
    Wrong.claims: 'safety' is not a claim
    """
    owner = _owner(controller)
    try:
        raw = controller.claims
    except AttributeError as exc:
        if any("claims" in vars(k) for k in type(getattr(controller, "inner", controller)).__mro__):
            raise TypeError(f"{owner}.claims raised AttributeError: {exc}") from exc  # a broken property
        return frozenset()
    if not isinstance(raw, set | frozenset | list | tuple):
        raise TypeError(f"{owner}.claims must be a set of Claim (e.g. frozenset({{Claim.INPUT_BOUND}})), read the same "
                        f"every time; got {type(raw).__name__} {raw!r}")
    out = set()
    for c in raw:
        try:
            out.add(Claim(c))
        except ValueError:
            raise ValueError(f"{owner}.claims: {c!r} is not a claim; valid: {', '.join(x.value for x in Claim)}") \
                from None
    return frozenset(out)


def declared_input_limit(controller: Any, scenario: Any, agent: str = "unicycle") -> NDArray[np.float64]:
    """The input bound ``controller`` declares on ``scenario``: its ``input_limit(scenario)``, or what the
    robots can do where it has none (:meth:`~coverage_ctrl.control.dynamics.AgentModel.robot_limit`).

    The shape is the model's :meth:`~coverage_ctrl.control.dynamics.AgentModel.limit_shape`: (N,) turn
    rates (rad/s) for unicycles, (N,) speeds for integrators, (N, 2) ``(v_max, omega_max)`` for
    differential-drive robots (default: the scenario's ``v`` and ``w_max``).

    Parameters
    ----------
    controller : Controller
    scenario : Scenario
    agent : {"unicycle", "integrator", "diff-drive"}, optional
        The controller's agent model: an integrator's bound is a speed, which ``w_max`` (a turn rate) is not,
        so it must come from its own ``input_limit``.

    Raises
    ------
    ValueError
        The limit is not finite numbers > 0 of that shape, or an integrator controller has no
        ``input_limit`` of its own.

    Examples
    --------
    >>> from coverage_ctrl import BLFController, scenarios
    >>> declared_input_limit(BLFController(), scenarios.paper()).tolist()
    [0.5, 0.5, 0.5]
    """
    inner = getattr(controller, "inner", controller)
    fn = getattr(controller, "input_limit", None)  # a guarded controller's wraps the inner one's failures
    own = callable(getattr(inner, "input_limit", None)) and not getattr(
        getattr(type(inner), "input_limit", None), "protocol_default", False)  # not the protocol's w_max
    model = agent_model(agent)
    robot = model.robot_limit(scenario.v, scenario.w_max)
    if robot is None and not own:
        raise ValueError(f"{_owner(controller)} declares input_bound for {agent} agents but no input_limit(scenario): "
                         "their input is a velocity, so the bound is a speed (length/s) it must give")
    lim = np.asarray(fn(scenario) if callable(fn) and own else robot, dtype=float)
    shape = model.limit_shape(scenario.n)
    if lim.ndim == 0 and len(shape) == 1:
        lim = np.broadcast_to(lim, shape)
    elif len(shape) == 2 and lim.shape == shape[1:]:  # one (v_max, omega_max) for every robot
        lim = np.broadcast_to(lim, shape)
    if lim.shape != shape or not np.all(np.isfinite(lim) & (lim > 0)):
        what = f"{scenario.n} finite bounds > 0, one per agent" if len(shape) == 1 else \
            f"finite bounds > 0 of shape {shape} (per agent: one on each of {', '.join(model.input_columns)})"
        raise ValueError(f"{_owner(controller)}.input_limit must give {what}; got {lim!r}")
    return lim


def declared_barrier(controller: Any) -> str:
    """The wall normalisation of the BLF ``controller`` descends (its ``barrier``, default ``"unit"``).

    Raises
    ------
    ValueError
        Not one of :data:`~coverage_ctrl.control.blf.BARRIERS`.

    Examples
    --------
    >>> from coverage_ctrl import AuthorsBLF, BLFController
    >>> declared_barrier(BLFController()), declared_barrier(AuthorsBLF())
    ('unit', 'authors')
    """
    barrier = getattr(controller, "barrier", "unit")
    if barrier not in BARRIERS:
        raise ValueError(f"{_owner(controller)}.barrier must be one of {BARRIERS}; got {barrier!r}")
    return barrier


def declared_separation(controller: Any, scenario: Any) -> float:
    """The distance between robots ``controller`` declares it keeps on ``scenario`` (length): its
    ``separation(scenario)``, or the scenario's ``safety_radius`` where it has none.

    Raises
    ------
    ValueError
        Not a finite number >= 0.

    Examples
    --------
    >>> from coverage_ctrl import BLFController, RobotariumLloydBC, scenarios
    >>> declared_separation(BLFController(), scenarios.robotarium(6)), declared_separation(
    ...     RobotariumLloydBC(safety_radius=0.2), scenarios.robotarium(6))
    (0.12, 0.2)
    """
    fn = getattr(controller, "separation", None)
    val = fn(scenario) if callable(fn) else getattr(scenario, "safety_radius", 0.0)
    if not (is_real(val) and np.isfinite(val) and val >= 0):
        raise ValueError(f"{_owner(controller)}.separation must give a finite distance >= 0 (length); got {val!r}")
    return float(val)


def declared_tracking_rate(controller: Any, scenario: Any) -> float:
    """The rate (1/s) at which ``controller`` claims ``|z - C(t)|`` decays, where it declares
    :attr:`Claim.TRACKING`: its ``tracking_rate(scenario)``.

    Raises
    ------
    ValueError
        It has no ``tracking_rate``, or it is not a finite number > 0.

    Examples
    --------
    >>> from coverage_ctrl import TVDCentralised, scenarios
    >>> declared_tracking_rate(TVDCentralised(kappa=2.0), scenarios.moving_gaussian())
    2.0
    """
    fn = getattr(controller, "tracking_rate", None)
    if not callable(fn):
        raise ValueError(f"{_owner(controller)} declares {Claim.TRACKING.value!r} but has no tracking_rate(scenario) "
                         "giving the rate (1/s) of the decay it claims")
    val = fn(scenario)
    if not (is_real(val) and np.isfinite(val) and val > 0):
        raise ValueError(f"{_owner(controller)}.tracking_rate must give a finite rate > 0 (1/s); got {val!r}")
    return float(val)


def declared_hops(controller: Any) -> int:
    """The Voronoi hops ``controller``'s input depends on, when it declares :attr:`Claim.DISTRIBUTED`
    (its ``hops``, default 2).

    Examples
    --------
    >>> from coverage_ctrl import BLFController, LloydIntegrator
    >>> declared_hops(BLFController()), declared_hops(LloydIntegrator(1.0))
    (2, 1)
    """
    hops = getattr(controller, "hops", 2)
    if not is_integer(hops) or hops < 1:
        raise ValueError(f"{_owner(controller)}.hops must be an integer >= 1 (Voronoi hops); got {hops!r}")
    return int(hops)
