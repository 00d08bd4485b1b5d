"""What every property shares: the subject checked, the outcome of one example, the property
type, how one example is evaluated and described, and the sampling periods the trajectory
properties use.

A :class:`Property` pairs a Hypothesis strategy of examples with a pure ``check(subject,
example) -> Outcome``. A :class:`Subject` is what is checked: the math backend
(``tessellate``, ``centroid_jacobian``, ``blf_gradient``) and, for controller properties,
a controller factory. The same check functions back the pytest tests in ``properties/``
and the programmatic runner used for mutants and for users' controllers.

The properties themselves live one claim family per module (each with its case type,
strategy, check and :class:`Property`): :mod:`~coverage_ctrl.verification.partition`
(partition, finite differences), :mod:`~coverage_ctrl.verification.bounds` (input bound),
:mod:`~coverage_ctrl.verification.invariance` (state constraint and BLF descent),
:mod:`~coverage_ctrl.verification.distributedness` (distributedness, message passing) and
:mod:`~coverage_ctrl.verification.descent` (the baselines' descent claims), with the
trajectory cases they share in :mod:`~coverage_ctrl.verification.trajectories`;
:mod:`~coverage_ctrl.verification.catalog` is their registry. This module imports none
of them.
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from hypothesis import reject, target
from hypothesis import strategies as st
from numpy.typing import NDArray

from ..analysis import claims as C
from ..control.blf import blf_gradient
from ..control.declared import Claim, declared_claims
from ..control.dynamics import agent_model
from ..control.problem import Observation, Scenario
from ..geometry.jacobian import centroid_jacobian
from ..geometry.moving import density_at
from ..geometry.tessellation import Tessellation, tessellate
from ..simulation.registry import ControllerRecipe
from .driver import Guarded, ScenarioRefused, make_guarded

__all__ = [
    "RESOLVED_ULPS",
    "Outcome",
    "Property",
    "Subject",
    "UnresolvedSampling",
    "combine",
    "declares",
    "describe",
    "evaluate",
    "format_array",
    "is_controller",
    "is_math",
    "is_unicycle",
    "local_safe_dt",
    "observe",
    "safe_dt",
]


# ---- what is checked ---------------------------------------------------------------------

@dataclass(frozen=True)
class Subject:
    """What the properties run against.

    Attributes
    ----------
    name : str
    controller : ControllerRecipe, callable or None
        The recipe that makes the controller for each example's scenario and ``dt``
        (:class:`~coverage_ctrl.simulation.registry.ControllerRecipe`; a factory of no arguments, or
        of ``(scenario, dt)``, is made into one); ``None`` for a math-only subject.
    tessellate, centroid_jacobian, blf_gradient : callable
        The math backend (mutants replace these).
    reference : bool
        Whether a violation fails the gate (the paper's controller and the core math).
    note : str
    aimed_at : str
        For a mutant: the property (or ``"liveness"``, the scenario suite's) meant to catch it.

    Examples
    --------
    >>> from coverage_ctrl import BLFController
    >>> math, blf = Subject("core math"), Subject("blf", controller=BLFController)
    >>> math.kind, blf.kind, blf.agent(), type(blf.raw_controller()).__name__
    ('math', 'controller', 'unicycle', 'BLFController')
    >>> blf.controller
    ControllerRecipe('blf', key=('factory', <class 'coverage_ctrl.control.controllers.BLFController'>))
    """

    name: str
    controller: ControllerRecipe | None = None
    tessellate: Callable[..., Tessellation] = tessellate
    centroid_jacobian: Callable[..., Any] = centroid_jacobian
    blf_gradient: Callable[..., Any] = blf_gradient
    reference: bool = False
    note: str = ""
    aimed_at: str = ""

    def __post_init__(self) -> None:
        if self.controller is not None:
            object.__setattr__(self, "controller", ControllerRecipe.of(self.controller, self.name))

    @property
    def kind(self) -> str:
        return "math" if self.controller is None else "controller"

    def make_controller(self, scenario: Scenario | None = None, dt: float | None = None) -> Guarded:
        """A fresh controller for ``scenario`` held for ``dt`` (default: the paper's scenario and its step),
        guarded: its crashes raise :class:`~coverage_ctrl.verification.driver.ControllerError`."""
        if self.controller is None:
            raise ValueError(f"subject {self.name!r} has no controller")
        if scenario is None:
            scenario = _probe_scenario()
            dt = scenario.dt if dt is None else dt
        recipe = self.controller
        return make_guarded(lambda: recipe.make(scenario, dt))

    def raw_controller(self) -> Any:
        """The unguarded controller (for type checks)."""
        return self.make_controller().inner

    def agent(self) -> str | None:
        if self.controller is None:
            return None
        return self.controller.agent or self.make_controller().agent


@functools.cache
def _probe_scenario() -> Scenario:
    """The scenario a subject's controller is made for where no example's is at hand (its agent model and
    claims are read off it)."""
    from ..simulation import scenarios

    return scenarios.paper()


@dataclass(frozen=True)
class Outcome:
    """One example's verdict: ``ok``, the measured ``value`` (larger is worse), a ``detail``
    sentence, and values for :func:`hypothesis.target` to drive the search.

    Examples
    --------
    >>> out = Outcome(ok=False, value=1.5, detail="u exceeds w_max")
    >>> out.ok, out.value, out.targets
    (False, 1.5, {})
    """

    ok: bool
    value: float
    detail: str = ""
    targets: dict[str, float] = field(default_factory=dict)


@dataclass(frozen=True)
class Property:
    """A claim as a check over a strategy of examples.

    Examples
    --------
    A property that a scenario's agents all have ``v > 0``, checked on one example:

    >>> from coverage_ctrl import scenarios
    >>> prop = Property("positive_v", "every v_k > 0", "-min v", st.just(scenarios.paper()),
    ...                 lambda subject, s: Outcome(bool(s.v.min() > 0), -float(s.v.min())), is_math)
    >>> prop.applies(Subject("core math")), prop.check(Subject("core math"), scenarios.paper()).ok, prop.cost
    (True, True, 1.0)
    """

    name: str
    claim: str
    value: str
    strategy: st.SearchStrategy[Any]
    check: Callable[[Subject, Any], Outcome]
    applies: Callable[[Subject], bool]
    cost: float = 1.0  # relative cost per example: the runner divides max_examples by it


def evaluate(prop: Property, subject: Subject, case: Any, stats: dict[str, Any] | None = None) -> Outcome:
    """Check one example the way both the runner and the pytest properties do.

    A scenario the controller refuses (``validate``), or a geometry failure inside the
    verifier (any other :class:`ValueError`), rejects the example (:func:`hypothesis.reject`;
    counted in ``stats["rejected"]``, the first message in ``stats["rejected_detail"]``): it
    is no evidence either way and is never blamed on the controller. A crash of the
    controller propagates as :class:`~coverage_ctrl.verification.driver.ControllerError`.
    The outcome's targets are passed to :func:`hypothesis.target`.

    Examples
    --------
    Outside a Hypothesis test, only an example whose outcome has no targets can be evaluated:

    >>> from coverage_ctrl import scenarios
    >>> prop = Property("positive_v", "every v_k > 0", "-min v", st.just(scenarios.paper()),
    ...                 lambda subject, s: Outcome(bool(s.v.min() > 0), -float(s.v.min())), is_math)
    >>> evaluate(prop, Subject("core math"), scenarios.paper())
    Outcome(ok=True, value=-15.0, detail='', targets={})
    """
    try:
        out = prop.check(subject, case)
    except ValueError as exc:
        if stats is not None:
            stats["rejected"] = stats.get("rejected", 0) + 1
            if not isinstance(exc, ScenarioRefused) and not stats.get("rejected_detail"):
                stats["rejected_detail"] = f"{type(exc).__name__}: {exc}"
        reject()
    for label, val in out.targets.items():
        if np.isfinite(val):
            target(float(val), label=label)
    return out


def format_array(arr: NDArray[np.float64]) -> str:
    """An array on one line, 6 digits (for reproducible example descriptions).

    Examples
    --------
    >>> format_array(np.array([1 / 3, 2.0, -1e-7]))
    '[ 3.333333e-01,  2.000000e+00, -1.000000e-07]'
    >>> format_array(np.array([0.5, 2.0]))
    '[0.5, 2. ]'
    """
    return np.array2string(np.asarray(arr), precision=6, separator=", ", max_line_width=10_000)


def describe(example: Any) -> str:
    """A reproducible description of an example (for counterexample reports).

    A scenario is described here; a case type describes itself (its ``describe()`` method);
    anything else by its ``repr``.

    Examples
    --------
    >>> from coverage_ctrl import scenarios
    >>> describe(scenarios.paper()).startswith("Scenario(region vertices=")
    True
    >>> describe([1, 2])
    '[1, 2]'
    """
    if isinstance(example, Scenario):
        return (f"Scenario(region vertices={format_array(example.region.vertices)}, "
                f"pose0={format_array(example.pose0)}, v={format_array(example.v)}, "
                f"omega0={format_array(example.omega0)}, w_max={format_array(example.w_max)}, "
                f"density={example.density!r})")
    own = getattr(example, "describe", None)
    if callable(own):
        return str(own())
    return repr(example)


def observe(scenario: Scenario, subject: Subject | None = None, pose: NDArray[np.float64] | None = None,
            t: float = 0.0, dt: float | None = None) -> Observation:
    """The observation of ``scenario`` at ``pose`` (default: the initial one), as :func:`~coverage_ctrl.simulate`
    makes it for ``subject``'s agent model and barrier: integrator agents sit at the virtual centres of ``pose``
    with no heading (NaN), and ``obs.g`` is the gradient of the BLF the controller descends (its ``barrier``).
    ``dt`` (default :func:`safe_dt`) is the holding period the observation announces (simulate always sets one).

    Parameters
    ----------
    scenario : Scenario
        The scenario observed.
    subject : Subject or None, optional
        Supplies the tessellation (a mutant's, say) and the agent model; default the core math
        and unicycles.
    pose : ndarray, shape (N, 3), optional
        The poses (default ``scenario.pose0``).
    t : float, optional
        The time (s).
    dt : float or None, optional
        The holding period (s); default :func:`safe_dt`.

    Examples
    --------
    >>> from coverage_ctrl import LloydIntegrator, scenarios
    >>> s = scenarios.paper()
    >>> obs = observe(s, Subject("lloyd", controller=lambda: LloydIntegrator(1.0)))
    >>> bool(np.isnan(obs.pose[:, 2]).all()), bool(np.allclose(obs.z, s.z0)), obs.dt == safe_dt(s)
    (True, True, True)
    """
    tess_fn = tessellate if subject is None else subject.tessellate
    model = agent_model("unicycle" if subject is None or subject.controller is None else subject.agent())
    pose, z = model.initial(scenario.pose0 if pose is None else np.asarray(pose, dtype=float), scenario.v,
                            scenario.omega0)
    dt = safe_dt(scenario) if dt is None else dt
    barrier = "unit" if subject is None or subject.controller is None else getattr(
        subject.make_controller(scenario, dt), "barrier", "unit")  # the BLF behind obs.g, as simulate has it
    density = density_at(scenario.density, t)  # a moving density's snapshot at t
    return Observation.from_scenario(scenario, pose, z, tess_fn(z, scenario.region, density), t=t, dt=dt,
                                     barrier=barrier)


#: The shortest step :func:`local_safe_dt` accepts, in units of the coordinates' rounding
#: ``eps (max |z| + D)``: below it the rounding of the centres, not their motion, moves the cells.
RESOLVED_ULPS = 1e4


class UnresolvedSampling(ValueError):
    """No sampling period resolves the state: the step :func:`local_safe_dt` needs is below
    :data:`RESOLVED_ULPS` of the coordinates' rounding (a :class:`ValueError`, so the verifier
    rejects the example as no evidence either way).

    Examples
    --------
    Three centres in a line, the middle one exactly between the others, 1e-11 apart:

    >>> from coverage_ctrl import Region, Scenario
    >>> from coverage_ctrl.control.dynamics import poses_from_centers
    >>> z = np.array([[0.5, 0.5], [0.5 + 2e-11, 0.5], [0.5 + 1e-11, 0.5]])
    >>> v, w0 = np.full(3, 0.1), np.full(3, -0.5)
    >>> s = Scenario(Region.rectangle(0, 0, 1, 1), poses_from_centers(z, np.array([0.0, 0.0, 1.0]), v, w0),
    ...              v, w0, np.ones(3))
    >>> try:
    ...     local_safe_dt(s)
    ... except UnresolvedSampling as exc:
    ...     print(str(exc).split(": ")[-1])
    no sampling period resolves this state
    """


def local_safe_dt(scenario: Scenario, fraction: float = 0.01) -> float:
    """:func:`safe_dt` for the state at hand: no virtual centre can move more than
    ``fraction`` of ``min(inradius, smallest initial slack, closest two centres,
    inradius / |dC/dz|)`` in one step, ``|dC/dz|`` the largest spectral norm of a block of
    the centroid Jacobian at the start. Near the boundary a step of 1% of the inradius can
    cross an edge before any law can react; next to another centre it can carry one past
    the other, where V (whose Hessian grows like one over their distance) is far from linear
    over the step and the derived allowance V_tol does not hold (found: two centres 1.7e-3
    apart at the centre of a triangle of inradius 0.5, V rising 0.03 in the first step).
    The last term keeps every centroid, to first order, within ``fraction`` of the inradius
    of where it was: three centres in a line, the middle one 1.25e-4 from the others, have
    a strip for the middle cell that turns into a wedge when that centre leaves the line by
    1e-8, so its centroid moves 8e6 times as fast as it does; a sign-switched law must leave
    the line at full speed, and a step of 1% of the closest gap raised V by a third of V(0)
    (the gradient peaks inside the step, so V_tol, which assumes it varies monotonically
    over a step, does not bound the rise).

    Raises :class:`UnresolvedSampling` when that step is shorter than :data:`RESOLVED_ULPS`
    times ``eps (max |z| + D)``: there the centres' rounding changes the cells as much as a
    step does, and a run either sits still (a vacuous pass) or follows the rounding (found:
    three centres in a line 6.3e-11 apart, the middle one moving 1e-14 per step, V rising 100 D).

    Parameters
    ----------
    scenario : Scenario
        The scenario at its initial state.
    fraction : float, optional
        The share of the length scale one step may cover.

    Examples
    --------
    >>> from coverage_ctrl import Region, Scenario
    >>> kw = dict(v=1.0, omega0=0.5, w_max=1.0)
    >>> square = Region.rectangle(0, 0, 10, 10)
    >>> middle = Scenario(square, [[5, 3, 0]], **kw)          # its centre at (5, 5): slack = inradius
    >>> near_wall = Scenario(square, [[5, -1.9, 0]], **kw)    # its centre 0.1 from the wall
    >>> local_safe_dt(middle) == safe_dt(middle), round(local_safe_dt(near_wall) / safe_dt(near_wall), 6)
    (True, 0.02)
    """
    z0 = scenario.z0
    inradius = scenario.region.inradius
    scale = min(inradius, float(scenario.region.slack(z0).min()))
    if len(z0) > 1:
        gaps = np.hypot(*(z0[:, None, :] - z0[None, :, :]).transpose(2, 0, 1)) + np.diag(np.full(len(z0), np.inf))
        blocks = centroid_jacobian(tessellate(z0, scenario.region, density_at(scenario.density, 0.0))).blocks
        spread = float(np.linalg.norm(blocks, ord=2, axis=(1, 2)).max())
        scale = min(scale, float(gaps.min()), inradius / spread if spread > 1.0 else inradius)
    rounding = float(np.finfo(float).eps) * (float(np.abs(z0).max()) + scenario.region.diameter)
    if fraction * scale < RESOLVED_ULPS * rounding:
        raise UnresolvedSampling(
            f"a step of {fraction} of the state's length scale is {fraction * scale:.3g}, below {RESOLVED_ULPS:g} "
            f"times the rounding of its coordinates ({rounding:.3g}): no sampling period resolves this state")
    return safe_dt(scenario, fraction) * scale / scenario.region.inradius


def safe_dt(scenario: Scenario, fraction: float = 0.01) -> float:
    """The documented safety margin on the sampling period.

    ``dt`` such that no virtual centre can move more than ``fraction`` of the region's
    inradius in one step under *any* admissible input: ``|z_k'| = v_k |1 - u_k/w0_k| <=
    v_k (1 + w_max_k / |w0_k|)``. The invariance property is asserted for ``dt`` up to it.

    Parameters
    ----------
    scenario : Scenario
        The scenario.
    fraction : float, optional
        The share of the inradius one step may cover.

    Examples
    --------
    One percent of the inradius over the fastest admissible centre speed:

    >>> from coverage_ctrl import scenarios
    >>> s = scenarios.paper()
    >>> bool(np.isclose(safe_dt(s), 0.01 * s.region.inradius / float(np.max(s.v * (1 + s.w_max / abs(s.omega0))))))
    True
    """
    speed = float(np.max(scenario.v * (1.0 + scenario.w_max / np.abs(scenario.omega0))))
    return fraction * scenario.region.inradius / speed


def combine(results: list[C.ClaimResult]) -> Outcome:
    """One outcome from several claims checked on one run: the first broken claim (or, when
    all hold, every claim's detail), with every claim's targets.

    Examples
    --------
    >>> ok = C.ClaimResult("a", True, -1.0, "fine", targets={"x": 1.0})
    >>> combine([ok, C.ClaimResult("b", False, 2.0, "broken")])
    Outcome(ok=False, value=2.0, detail='b: broken', targets={'x': 1.0})
    >>> combine([ok]).detail
    'a: fine'
    """
    targets = {k: v for r in results for k, v in r.targets.items()}
    bad = [r for r in results if not r.ok]
    r = bad[0] if bad else results[0]
    detail = "; ".join(f"{x.claim}: {x.detail}" for x in ([r] if bad else results))
    return Outcome(ok=not bad, value=r.value, detail=detail, targets=targets)


# ---- which subjects a property applies to ------------------------------------------------

def declares(subject: Subject, *claims: Claim) -> bool:
    """A controller that declares any of ``claims`` (:func:`~coverage_ctrl.control.declared.declared_claims`).

    Examples
    --------
    >>> from coverage_ctrl import BLFController, UnsaturatedUnicycle
    >>> declares(Subject("blf", controller=BLFController), Claim.INPUT_BOUND)
    True
    >>> declares(Subject("u", controller=lambda: UnsaturatedUnicycle(1.0)), Claim.INPUT_BOUND), declares(Subject("m"))
    (False, False)
    """
    return subject.kind == "controller" and bool(declared_claims(subject.make_controller()) & set(claims))


def is_math(subject: Subject) -> bool:
    """The core math (no controller).

    Examples
    --------
    >>> from coverage_ctrl import BLFController
    >>> is_math(Subject("core math")), is_math(Subject("blf", controller=BLFController))
    (True, False)
    """
    return subject.kind == "math"


def is_controller(subject: Subject) -> bool:
    """Any controller.

    Examples
    --------
    >>> from coverage_ctrl import BLFController
    >>> is_controller(Subject("core math")), is_controller(Subject("blf", controller=BLFController))
    (False, True)
    """
    return subject.kind == "controller"


def is_unicycle(subject: Subject) -> bool:
    """A controller of agents that turn (unicycles: :attr:`~coverage_ctrl.control.dynamics.AgentModel.turns`).

    Examples
    --------
    >>> from coverage_ctrl import BLFController, LloydIntegrator
    >>> is_unicycle(Subject("blf", controller=BLFController))
    True
    >>> is_unicycle(Subject("lloyd", controller=lambda: LloydIntegrator(1.0))), is_unicycle(Subject("core math"))
    (False, False)
    """
    return subject.kind == "controller" and agent_model(subject.agent()).turns
