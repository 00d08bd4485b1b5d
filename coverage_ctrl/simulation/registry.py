"""Registries with one vocabulary: controllers and scenarios by name.

A registered controller (:class:`ControllerSpec`) carries everything the layers above
need: the factory that maps the sweep's dimensionless ``gain`` to the law's parameters
on a scenario, the agent model, whether the law claims the input bound, the verifier's
fixed-parameter construction and role (reference or baseline) and the figures' colour
and label. :mod:`coverage_ctrl.apps.sweep`, :mod:`coverage_ctrl.verification.subjects` and
``benchmarks/quality.py`` read :data:`CONTROLLERS`; registering a controller makes it
available to ``sweep`` and ``verify`` without editing the package. A controller's
``name`` equals its registry key.

A registered scenario (:class:`ScenarioSpec`) is a factory of ``(seed, n)`` that says
whether it uses the seed and the number of agents (the sweep expands a grid only over
what a scenario uses).

Registrations made at import time of a module of yours reach the command line with
``--plugin MODULE`` (:func:`import_plugins`) and a sweep's worker processes however they
are started (:mod:`coverage_ctrl.apps.sweep`); :func:`fingerprint` identifies a spec's contents.
"""

from __future__ import annotations

import hashlib
import importlib
import inspect
import re
import sys
from collections.abc import Callable, Sequence
from dataclasses import dataclass, fields
from pathlib import Path
from types import ModuleType
from typing import Any, Literal

import numpy as np

from .._common.validation import check_positive, is_real
from ..control.controllers import (
    AuthorsBLF,
    BLFController,
    CappedLloyd,
    CBFFilter,
    LloydIntegrator,
    NaiveClip,
    UnsaturatedUnicycle,
)
from ..control.dynamics import AGENT_MODELS, INTEGRATORS
from ..control.lifted import RobotariumLloyd, RobotariumLloydBC
from ..control.problem import Controller, Scenario
from ..control.tracking import TVDCentralised, TVDCentralisedDiffDrive, TVDDistributed, TVDDistributedDiffDrive
from ..geometry.density import GaussianMixture
from ..geometry.region import Region
from . import scenarios as sc

__all__ = [
    "CBF_NOISE_MARGIN",
    "CONTROLLERS",
    "SCENARIOS",
    "ControllerRecipe",
    "ControllerSpec",
    "ScenarioSpec",
    "build_controller",
    "build_scenario",
    "fingerprint",
    "import_plugins",
    "is_builtin",
    "register_controller",
    "register_scenario",
]


def _check_callable(owner: str, name: str, fn: Any, params: Sequence[str]) -> None:
    """``fn`` is callable with the positional arguments ``params`` (checked on its signature, never called)."""
    if not callable(fn):
        raise TypeError(f"{owner}.{name} must be a callable {name}({', '.join(params)}); got {fn!r} "
                        f"({type(fn).__name__})")
    if _binds(fn, len(params)) is False:  # None: a builtin without a signature, nothing to check
        raise TypeError(f"{owner}.{name} must accept {len(params)} positional argument(s) ({', '.join(params)}); "
                        f"{getattr(fn, '__qualname__', repr(fn))} has the signature {inspect.signature(fn)}")


def _binds(fn: Any, n: int) -> bool | None:
    """Whether ``fn`` can be called with ``n`` positional arguments, read off its signature (never called);
    ``None`` when it has none to read."""
    try:
        sig = inspect.signature(fn)
    except (TypeError, ValueError):
        return None
    try:
        sig.bind(*range(n))
    except TypeError:
        return False
    return True


def _check_gain(gain: Any) -> None:
    """A sweep's dimensionless ``gain``: a finite number > 0 (``ValueError`` otherwise)."""
    check_positive("gain", gain, unit="dimensionless")


def _check_field_types(owner: str, obj: Any, kinds: dict[str, tuple[type, ...]]) -> None:
    """Each field ``name`` of ``obj`` is an instance of ``kinds[name]`` (bools are not numbers here)."""
    for name, kind in kinds.items():
        val = getattr(obj, name)
        if not isinstance(val, kind):
            want = " or ".join("None" if k is type(None) else k.__name__ for k in kind)
            raise TypeError(f"{owner}.{name} must be {want}; got {val!r} ({type(val).__name__})")


@dataclass(frozen=True)
class ControllerSpec:
    """A registered controller.

    Parameters
    ----------
    name : str
        The registry key, and the ``name`` of every controller :attr:`build` returns.
    build : callable
        ``build(gain, scenario, dt)``: the controller for a dimensionless ``gain > 0`` on
        ``scenario`` held for ``dt`` seconds (``dt`` is ``None`` when unknown).
    gain_mapping : str
        How ``gain`` maps to the law's parameters (for people; ``sweep`` lists it).
    agent : str, optional
        A key of :data:`~coverage_ctrl.control.dynamics.AGENT_MODELS`; default ``"unicycle"``.
    integrator : {"exact", "euler"}, optional
        How the sweep and the leaderboard integrate its runs (:func:`~coverage_ctrl.simulate`'s
        ``integrator``); default ``"exact"``. ``blf-authors`` runs with ``"euler"``, as its code does.
    needs_dt : bool, optional
        Whether :attr:`build` needs a sampling step ``dt > 0``; default ``False``.
    verify : callable or None, optional
        The verifier's construction: ``verify()`` (fixed parameters) or ``verify(scenario, dt)``;
        ``None``: not verified. The verifier makes one controller per example with it
        (:meth:`verifier`).
    role : {"reference", "baseline"}, optional
        ``"reference"``: a violation fails the gate; ``"baseline"``: reported only.
    note : str, optional
        One line for the verifier's report.
    color, label : str or None, optional
        The figures' colour and legend label (default: matplotlib's cycle and the name).

    Raises
    ------
    TypeError
        A field of the wrong type (``needs_dt="yes"``, ``agent=["unicycle"]``), or a ``build``
        (``verify``) that is not callable with three (no) positional arguments: the factory is
        checked when the spec is made, not when a sweep first calls it.
    ValueError
        An empty name, an unknown agent model, role or integrator.

    Examples
    --------
    >>> spec = CONTROLLERS["naive-clip"]
    >>> ctl = spec.make(1.0, sc.paper(), 0.05)
    >>> ctl.name == spec.name, spec.agent, ctl.bounded
    (True, 'unicycle', True)
    """

    name: str
    build: Callable[[float, Scenario, float | None], Controller]
    gain_mapping: str
    agent: str = "unicycle"
    integrator: str = "exact"
    needs_dt: bool = False
    verify: Callable[[], Controller] | Callable[[Scenario, float | None], Controller] | None = None
    role: Literal["reference", "baseline"] = "baseline"
    note: str = ""
    color: str | None = None
    label: str | None = None

    def __post_init__(self) -> None:
        _check_field_types("ControllerSpec", self, {
            "name": (str,), "gain_mapping": (str,), "agent": (str,), "integrator": (str,), "needs_dt": (bool,),
            "role": (str,), "note": (str,), "color": (str, type(None)), "label": (str, type(None))})
        if not self.name:
            raise ValueError(f"ControllerSpec.name must be a non-empty string; got {self.name!r}")
        if self.agent not in AGENT_MODELS:
            raise ValueError(f"ControllerSpec.agent must be one of {sorted(AGENT_MODELS)}; got {self.agent!r}")
        if self.role not in ("reference", "baseline"):
            raise ValueError(f"ControllerSpec.role must be 'reference' or 'baseline'; got {self.role!r}")
        if self.integrator not in INTEGRATORS:
            raise ValueError(f"ControllerSpec.integrator must be one of {INTEGRATORS}; got {self.integrator!r}")
        _check_callable(f"ControllerSpec {self.name!r}", "build", self.build, ("gain", "scenario", "dt"))
        if self.verify is not None and _arity(self.verify) is None:
            raise TypeError(f"ControllerSpec {self.name!r}.verify must be callable with no arguments or with "
                            f"(scenario, dt); got {self.verify!r}")

    def recipe(self, gain: float = 1.0) -> ControllerRecipe:
        """The :class:`ControllerRecipe` of this controller at ``gain`` (what the sweep runs).

        Parameters
        ----------
        gain : float, optional
            Dimensionless, ``> 0``.
        """
        _check_gain(gain)
        return ControllerRecipe(self.name, lambda scenario, dt: self.make(gain, scenario, dt),
                                ("registered", self.name, float(gain)), self.agent)

    def verifier(self) -> ControllerRecipe | None:
        """The :class:`ControllerRecipe` the verifier checks (:attr:`verify`), or ``None``."""
        if self.verify is None:
            return None
        inner = ControllerRecipe.from_factory(self.verify, self.name)
        return ControllerRecipe(self.name, inner.build, ("verify", self.name), self.agent)

    def make(self, gain: float, scenario: Scenario, dt: float | None) -> Controller:
        """The controller for ``gain`` on ``scenario`` held for ``dt`` (checked; see :attr:`build`).

        Parameters
        ----------
        gain : float
            Dimensionless, ``> 0``.
        scenario : Scenario or Observation
            Anything with the scenario's ``v``, ``omega0``, ``w_max`` and ``region``.
        dt : float or None
            The sampling step (s); must be ``> 0`` when :attr:`needs_dt`.

        Raises
        ------
        ValueError
            A bad ``gain`` or ``dt``, or a built controller whose ``name`` is not :attr:`name`
            or whose ``agent`` differs from the spec's.
        """
        _check_gain(gain)
        if self.needs_dt and dt is not None and not (is_real(dt) and np.isfinite(dt) and dt > 0):
            raise ValueError(f"dt must be a finite number > 0 (s) for {self.name}; got {dt!r}")
        ctl = self.build(gain, scenario, dt)
        if getattr(ctl, "name", None) != self.name:
            raise ValueError(f"controller {self.name!r} built one named {getattr(ctl, 'name', None)!r}; "
                             f"a controller's name must equal its registry key")
        if getattr(ctl, "agent", "unicycle") != self.agent:
            raise ValueError(f"controller {self.name!r} built one with agent={getattr(ctl, 'agent', 'unicycle')!r}; "
                             f"its spec says agent={self.agent!r}")
        return ctl


@dataclass(frozen=True)
class ScenarioSpec:
    """A registered scenario: ``build(seed, n)``, and whether it uses the seed and ``n``.

    Parameters
    ----------
    name : str
        The registry key.
    build : callable
        ``build(seed, n) -> Scenario``.
    seeded : bool
        Whether ``seed`` changes the scenario.
    sized : bool
        Whether ``n`` is its number of agents (otherwise it fixes its own).

    Examples
    --------
    >>> s = SCENARIOS["lab"].build(1, 6)
    >>> s.name, SCENARIOS["lab"].seeded, SCENARIOS["lab"].sized
    ('lab-seed1', True, False)
    """

    name: str
    build: Callable[[int, int], Scenario]
    seeded: bool = True
    sized: bool = False

    def __post_init__(self) -> None:
        _check_field_types("ScenarioSpec", self, {"name": (str,), "seeded": (bool,), "sized": (bool,)})
        if not self.name:
            raise ValueError(f"ScenarioSpec.name must be a non-empty string; got {self.name!r}")
        _check_callable(f"ScenarioSpec {self.name!r}", "build", self.build, ("seed", "n"))


#: Every registered controller by name, in registration order.
CONTROLLERS: dict[str, ControllerSpec] = {}
#: Every registered scenario by name, in registration order.
SCENARIOS: dict[str, ScenarioSpec] = {}


def _register(table: dict[str, Any], spec: Any, kind: type, what: str, replace: bool) -> Any:
    """Add ``spec`` (a ``kind``) to ``table`` under its name, refusing to overwrite unless ``replace``."""
    if not isinstance(spec, kind):
        raise TypeError(f"spec must be a {kind.__name__}; got {type(spec).__name__}")
    if spec.name in table and not replace:
        raise ValueError(f"{what} {spec.name!r} is registered already; pass replace=True to overwrite it")
    table[spec.name] = spec
    return spec


def register_controller(spec: ControllerSpec, *, replace: bool = False) -> ControllerSpec:
    """Add ``spec`` to :data:`CONTROLLERS` (``replace``: overwrite an existing name).

    Parameters
    ----------
    spec : ControllerSpec
        The controller to register.
    replace : bool, optional
        Allow overwriting a registered name.

    Returns
    -------
    ControllerSpec
        ``spec``.

    Raises
    ------
    ValueError
        ``spec.name`` is registered already and ``replace`` is false.

    Examples
    --------
    A user controller, registered so that ``sweep`` and ``verify`` can run it:

    >>> from coverage_ctrl import Controller
    >>> class Still(Controller):
    ...     name = "still"
    ...
    ...     def inputs(self, obs):
    ...         return obs.omega0
    >>> _ = register_controller(ControllerSpec("still", lambda gain, s, dt: Still(), "no gain"))
    >>> CONTROLLERS["still"].make(1.0, sc.paper(), 0.05).name
    'still'
    >>> _ = CONTROLLERS.pop("still")
    """
    return _register(CONTROLLERS, spec, ControllerSpec, "controller", replace)


def register_scenario(spec: ScenarioSpec, *, replace: bool = False) -> ScenarioSpec:
    """Add ``spec`` to :data:`SCENARIOS` (``replace``: overwrite an existing name).

    Parameters
    ----------
    spec : ScenarioSpec
        The scenario to register.
    replace : bool, optional
        Allow overwriting a registered name.

    Returns
    -------
    ScenarioSpec
        ``spec``.

    Raises
    ------
    ValueError
        ``spec.name`` is registered already and ``replace`` is false.

    Examples
    --------
    >>> _ = register_scenario(ScenarioSpec("paper-again", lambda seed, n: sc.paper(), seeded=False))
    >>> SCENARIOS["paper-again"].build(0, 6).n
    3
    >>> _ = SCENARIOS.pop("paper-again")
    """
    return _register(SCENARIOS, spec, ScenarioSpec, "scenario", replace)


def _arity(fn: Any) -> int | None:
    """0 if ``fn`` can be called with no arguments, else 2 if with two positional ones, else None (a class
    whose fields all have defaults is a factory of no arguments, not of ``(scenario, dt)``)."""
    return next((n for n in (0, 2) if _binds(fn, n)), None)


@dataclass(frozen=True, eq=False, repr=False)
class ControllerRecipe:
    """The one shape a controller travels in: it makes a controller for a scenario and a step.

    Everything that runs controllers takes a recipe: the verifier makes one controller per example
    from its scenario and ``dt``, the sweep one per run, ``simulate``'s callers one per call. A
    recipe comes from a registered controller and a gain (:meth:`ControllerSpec.recipe`), from its
    verifier's construction (:meth:`ControllerSpec.verifier`), or from a user's factory
    (:meth:`from_factory`, and ``"package.module:factory"`` on the command line).

    Parameters
    ----------
    name : str
        The controller's label (for a registered controller, its key).
    build : callable
        ``build(scenario, dt) -> Controller``; ``dt`` is ``None`` where no step is known.
    key : tuple
        What identifies the recipe (its spec's name and gain, or its factory), for reports.
    agent : str or None
        The agent model of the controllers it makes, where known without making one (a registered
        controller's); ``None``: read off a controller.

    Examples
    --------
    >>> from coverage_ctrl import scenarios
    >>> r = CONTROLLERS["lloyd"].recipe(2.0)
    >>> r.name, r.key, r.make(scenarios.paper(), 0.05).gain     # gain / (10 dt)
    ('lloyd', ('registered', 'lloyd', 2.0), 4.0)
    >>> from coverage_ctrl import BLFController
    >>> ControllerRecipe.from_factory(BLFController).make(scenarios.paper(), None).name
    'blf-sign'
    """

    name: str
    build: Callable[[Scenario, float | None], Controller]
    key: tuple = ()
    agent: str | None = None

    def __post_init__(self) -> None:
        _check_field_types("ControllerRecipe", self, {"name": (str,), "key": (tuple,), "agent": (str, type(None))})
        _check_callable(f"ControllerRecipe {self.name!r}", "build", self.build, ("scenario", "dt"))

    def __repr__(self) -> str:
        return f"ControllerRecipe({self.name!r}, key={self.key!r})"

    @classmethod
    def from_factory(cls, factory: Callable[..., Controller], name: str | None = None) -> ControllerRecipe:
        """A recipe from a factory of no arguments (fixed parameters) or of ``(scenario, dt)``.

        Parameters
        ----------
        factory : callable
            ``factory()`` or ``factory(scenario, dt)``, returning a controller.
        name : str, optional
            The label; default the factory's ``__name__``.

        Raises
        ------
        TypeError
            ``factory`` is not callable with none or two positional arguments.
        """
        if not callable(factory):
            raise TypeError(f"factory must be callable; got {factory!r} ({type(factory).__name__})")
        label = name or getattr(factory, "__name__", type(factory).__name__)
        arity = _arity(factory)
        if arity == 2:
            return cls(label, factory, ("factory", factory))
        if arity == 0:
            return cls(label, lambda scenario, dt: factory(), ("factory", factory))
        raise TypeError(f"factory must take no arguments or (scenario, dt); {label!r} takes neither")

    @classmethod
    def of(cls, controller: ControllerRecipe | Callable[..., Controller], name: str | None = None) -> ControllerRecipe:
        """``controller`` if it is a recipe, else :meth:`from_factory` of it (what every taker of a recipe accepts).

        Parameters
        ----------
        controller : ControllerRecipe or callable
            A recipe, or a factory of no arguments or of ``(scenario, dt)``.
        name : str, optional
            The label of a factory's recipe.
        """
        return controller if isinstance(controller, cls) else cls.from_factory(controller, name)

    def make(self, scenario: Scenario, dt: float | None) -> Controller:
        """The controller for ``scenario`` held for ``dt`` seconds (``None``: unknown).

        Parameters
        ----------
        scenario : Scenario
            The scenario it will run on.
        dt : float or None
            The sampling step (s).
        """
        return self.build(scenario, dt)


def build_scenario(name: str, seed: int, n: int) -> Scenario:
    """A registered scenario (``random``: ``n`` agents in the paper's pentagon).

    Parameters
    ----------
    name : str
        A key of :data:`SCENARIOS`.
    seed : int
        Its seed (ignored by unseeded scenarios).
    n : int
        Its number of agents (ignored by scenarios that fix their own).

    Examples
    --------
    >>> build_scenario("random", 0, 4).name
    'random-4-seed0'
    """
    if name not in SCENARIOS:
        raise ValueError(f"scenario must be one of {list(SCENARIOS)}; got {name!r}")
    return SCENARIOS[name].build(seed, n)


def build_controller(name: str, gain: float, scenario: Scenario, dt: float) -> Controller:
    """A registered controller from its name and dimensionless gain (:meth:`ControllerSpec.make`).

    Parameters
    ----------
    name : str
        A key of :data:`CONTROLLERS`.
    gain : float
        Dimensionless, ``> 0``.
    scenario : Scenario
        The scenario the gain is scaled to.
    dt : float
        The sampling step (s).

    Examples
    --------
    >>> from coverage_ctrl import scenarios
    >>> ctl = build_controller("lloyd", 1.0, scenarios.paper(), 0.05)   # gain / (10 dt)
    >>> ctl.name, ctl.agent, ctl.gain
    ('lloyd', 'integrator', 2.0)
    """
    if name not in CONTROLLERS:
        raise ValueError(f"controller must be one of {sorted(CONTROLLERS)}; got {name!r}")
    return CONTROLLERS[name].make(gain, scenario, dt)


def _predecessor_gain(gain: float, s: Scenario) -> float:
    """The predecessor's gain: ``abs(u - w0) ~ 20 gain abs(w0) abs(z - C) / D``."""
    return gain / (float(np.max(s.v)) * s.region.diameter / 20.0)


def _blf_gamma(gain: float, s: Scenario) -> np.ndarray:
    return gain * (s.w_max - np.abs(s.omega0))


def _lloyd(gain: float, s: Scenario, dt: float | None) -> LloydIntegrator:
    if dt is None:
        raise ValueError("lloyd needs the sampling step: obs.dt is None (simulate sets it)")
    return LloydIntegrator(gain / (10.0 * dt))


def _cbf_predecessor(gain: float, s: Scenario, dt: float | None) -> CBFFilter:
    nominal = NaiveClip(_predecessor_gain(gain, s))
    if dt is None:  # no step: the continuous-time filter
        return CBFFilter(nominal, alpha=1.0, dt=0.0, label="cbf-predecessor")
    return CBFFilter(nominal, alpha=min(1.0, 0.5 / dt), dt=dt, label="cbf-predecessor")


#: The noise margin of ``cbf-margin``, as a fraction of the region's diameter: three standard deviations of
#: the robustness sweep's sensor noise at level 0.003 D (per coordinate, so about 1.4 of them on a distance).
CBF_NOISE_MARGIN = 0.01


def _cbf_margin(gain: float, s: Scenario, dt: float | None) -> CBFFilter:
    f = _cbf_predecessor(gain, s, dt)
    return CBFFilter(f.nominal, alpha=f.alpha, dt=f.dt, label="cbf-margin",
                     margin=CBF_NOISE_MARGIN * s.region.diameter)


for _spec in (
    ControllerSpec("blf-sign", lambda gain, s, dt: BLFController(gamma=_blf_gamma(gain, s)),
                   "BLFController, gamma = gain x (w_max - abs(w0)) (gain <= 1 keeps eq. 16)",
                   verify=BLFController, role="reference", note="eq. (11), sign switching",
                   color="C0", label="BLF, sign"),
    ControllerSpec("blf-sigmoid",
                   lambda gain, s, dt: BLFController(gamma=_blf_gamma(gain, s), switching="sigmoid", eps=2.0),
                   "BLFController(switching='sigmoid', eps=2), gamma as above",
                   verify=lambda: BLFController(switching="sigmoid", eps=1e-3), role="reference",
                   note="eq. (11), s(x) = x / (|x| + eps)", color="C1", label="BLF, sigmoid (eps = 2)"),
    ControllerSpec("unsaturated", lambda gain, s, dt: UnsaturatedUnicycle(_predecessor_gain(gain, s)),
                   "UnsaturatedUnicycle(20 gain / (max v * diameter)): abs(u - w0) ~ 20 gain abs(w0) abs(z - C) / D",
                   verify=lambda: UnsaturatedUnicycle(1.0), note="predecessor [3], no bound",
                   color="C3", label="unsaturated"),
    ControllerSpec("naive-clip", lambda gain, s, dt: NaiveClip(_predecessor_gain(gain, s)),
                   "NaiveClip(20 gain / (max v * diameter)), clipped to +-w_max",
                   verify=lambda: NaiveClip(1.0), note="predecessor's law clipped to +-w_max",
                   color="C2", label="naive clip"),
    ControllerSpec("lloyd", _lloyd, "LloydIntegrator(gain / (10 dt)): gain dt <= 1 with gain <= 10",
                   agent="integrator", needs_dt=True, verify=lambda: LloydIntegrator(1.0),
                   note="integrator Lloyd, eq. (9)", color="C4", label="Lloyd (integrators)"),
    ControllerSpec("cbf-predecessor", _cbf_predecessor,
                   "CBFFilter(NaiveClip as above, alpha = min(1, 0.5 / dt) 1/s, dt): the predecessor's law "
                   "behind a CBF filter (alpha dt <= 0.5 keeps a sampled step's slack >= half the last one's)",
                   needs_dt=True, verify=lambda s, dt: _cbf_predecessor(1.0, s, dt),
                   note="predecessor's law, CBF filter (the sweep's gain and alpha per scenario)",
                   color="C5", label="CBF-filtered predecessor"),
    ControllerSpec("cbf-margin", _cbf_margin,
                   "as cbf-predecessor, keeping measured centres CBF_NOISE_MARGIN x diameter inside (a noise margin)",
                   needs_dt=True, verify=lambda s, dt: _cbf_margin(1.0, s, dt),
                   note="predecessor's law, CBF filter with a noise margin of 1% of the diameter",
                   color="C6", label="CBF with noise margin"),
    ControllerSpec("blf-authors", lambda gain, s, dt: AuthorsBLF(gamma_rel=gain),
                   "AuthorsBLF(gamma_rel = gain, eps = 2): the authors' code (their gamma_rel = 1 is gain 1), "
                   "run with forward Euler as their code is", integrator="euler",
                   verify=AuthorsBLF, note="the authors' published code: u = w0 (1 + gamma_rel s(x)), their walls",
                   color="C7", label="authors' code"),
    ControllerSpec("lloyd-capped", lambda gain, s, dt: CappedLloyd(gain * float(np.mean(s.v))),
                   "CappedLloyd(v_max = gain x mean forward speed v of the scenario's robots)",
                   agent="integrator", verify=lambda s, dt: CappedLloyd(float(np.mean(s.v))),
                   note="discrete Lloyd with a speed cap (CoverageControl's ClairvoyantCVT)",
                   color="C8", label="Lloyd, speed cap"),
    ControllerSpec("robotarium-lloyd", lambda gain, s, dt: RobotariumLloyd(gain=gain),
                   "RobotariumLloyd(gain 1/s): u = gain (C - z) on the look-ahead points, near-identity map",
                   agent="diff-drive", verify=RobotariumLloyd,
                   note="the Robotarium's practice: Lloyd on look-ahead points of differential drives",
                   color="C9", label="Robotarium Lloyd"),
    ControllerSpec("robotarium-lloyd-bc", lambda gain, s, dt: RobotariumLloydBC(gain=gain),
                   "RobotariumLloydBC(gain 1/s): as robotarium-lloyd, filtered by barrier certificates (a QP)",
                   agent="diff-drive", verify=RobotariumLloydBC,
                   note="the Robotarium's pipeline: Lloyd, then barrier certificates (robots apart, inside)",
                   color="tab:olive", label="Robotarium Lloyd + certificates"),
    ControllerSpec("tvd-c", lambda gain, s, dt: TVDCentralised(kappa=gain),
                   "TVDCentralised(kappa = gain 1/s): z' = (I - dC/dz)^-1 (kappa (C - z) + dC/dt), Lee et al. 2015",
                   agent="integrator", verify=TVDCentralised,
                   note="time-varying densities, centralised: e' = -kappa e where I - dC/dz is invertible",
                   color="tab:brown", label="TVD-C"),
    ControllerSpec("tvd-d1", lambda gain, s, dt: TVDDistributed(kappa=gain),
                   "TVDDistributed(kappa = gain 1/s): z' = (I + dC/dz) (kappa (C - z) + dC/dt), Lee et al. 2015",
                   agent="integrator", verify=TVDDistributed,
                   note="time-varying densities, two hops: the first Neumann term, no guarantee",
                   color="tab:pink", label="TVD-D1"),
    ControllerSpec("tvd-c-dd", lambda gain, s, dt: TVDCentralisedDiffDrive(kappa=gain),
                   "TVDCentralisedDiffDrive(kappa = gain 1/s): TVD-C on look-ahead points, near-identity map",
                   agent="diff-drive", verify=TVDCentralisedDiffDrive,
                   note="TVD-C for differential drives: the look-ahead points as single integrators (unsaturated)",
                   color="sienna", label="TVD-C (diff-drive)"),
    ControllerSpec("tvd-d1-dd", lambda gain, s, dt: TVDDistributedDiffDrive(kappa=gain),
                   "TVDDistributedDiffDrive(kappa = gain 1/s): TVD-D1 on look-ahead points, near-identity map",
                   agent="diff-drive", verify=TVDDistributedDiffDrive,
                   note="TVD-D1 for differential drives: the look-ahead points as single integrators (unsaturated)",
                   color="hotpink", label="TVD-D1 (diff-drive)"),
):
    register_controller(_spec)


def _random(seed: int, n: int) -> Scenario:
    d = sc.PAPER_REGION.diameter  # v / |w0|: orbit radii of 1% to 5% of the diameter
    return sc.random_scenario(sc.PAPER_REGION, n, seed, v=(0.006 * d, 0.015 * d), omega0=(0.3, 0.6),
                              w_max=1.0, signs="random", name=f"random-{n}-seed{seed}", dt=0.05, duration=200.0)


#: The Gaussian mixture of the leaderboard's ``pentagon-gmm`` and ``convex-gmm`` (three components of widths
#: 0.08-0.12 of the region's diameter and a uniform floor holding a fifth of the mass), placed in each region.
_GMM_SPOTS = ((0.3, 0.3, 0.08), (0.7, 0.5, 0.12), (0.35, 0.75, 0.1))


def _mixture(region: Region) -> GaussianMixture:
    lo, hi = region.vertices.min(axis=0), region.vertices.max(axis=0)
    means = [lo + (hi - lo) * (fx, fy) for fx, fy, _ in _GMM_SPOTS]
    covs = [(w * region.diameter) ** 2 * np.eye(2) for _, _, w in _GMM_SPOTS]
    inside = region.contains(np.array(means))
    means = [m if ok else region.center for m, ok in zip(means, inside, strict=True)]
    return GaussianMixture(np.array(means), np.array(covs), np.full(3, 0.8 / 3), base=0.2 / region.area)


def _random_convex(seed: int) -> Region:
    """A seeded random convex region: the hull of 12 points uniform in a disc of radius 400."""
    from scipy.spatial import ConvexHull

    rng = np.random.default_rng([int(seed), 0xC0E5])
    r, a = 400.0 * np.sqrt(rng.uniform(size=12)), rng.uniform(-np.pi, np.pi, 12)
    pts = 400.0 + np.column_stack([r * np.cos(a), r * np.sin(a)])
    return Region.from_vertices(pts[ConvexHull(pts).vertices])


def _on(region: Region, seed: int, n: int, label: str, density: Any = None) -> Scenario:
    d = region.diameter  # as "random": orbit radii of 1% to 5% of the diameter
    return sc.random_scenario(region, n, seed, v=(0.006 * d, 0.015 * d), omega0=(0.3, 0.6), w_max=1.0,
                              signs="random", density=density, name=f"{label}-{n}-seed{seed}", dt=0.05,
                              duration=200.0)


def _authors_case(seed: int, n: int) -> Scenario:
    if seed not in (1, 2, 3):
        raise ValueError(f"scenario 'authors-case' takes the case as its seed: 1, 2 or 3; got seed {seed!r}")
    return sc.authors_case(seed)


for _scenario in (
    ScenarioSpec("paper", lambda seed, n: sc.paper(), seeded=False),
    ScenarioSpec("lab", lambda seed, n: sc.lab(seed)),
    ScenarioSpec("sim6", lambda seed, n: sc.sim6(seed)),
    ScenarioSpec("swarm", lambda seed, n: sc.swarm(n, seed), sized=True),
    ScenarioSpec("random", _random, sized=True),
    ScenarioSpec("pentagon-gmm", lambda seed, n: _on(sc.PAPER_REGION, seed, n, "pentagon-gmm",
                                                     _mixture(sc.PAPER_REGION)), sized=True),
    ScenarioSpec("convex", lambda seed, n: _on(_random_convex(seed), seed, n, "convex"), sized=True),
    ScenarioSpec("convex-gmm", lambda seed, n: _on(_random_convex(seed), seed, n, "convex-gmm",
                                                   _mixture(_random_convex(seed))), sized=True),
    ScenarioSpec("authors-case", _authors_case),
    ScenarioSpec("robotarium", lambda seed, n: sc.robotarium(n, seed), sized=True),
    ScenarioSpec("moving-gaussian", lambda seed, n: sc.moving_gaussian(n, seed), sized=True),
    ScenarioSpec("circling-gaussian", lambda seed, n: sc.circling_gaussian(n, seed), sized=True),
    ScenarioSpec("splitting-mixture", lambda seed, n: sc.splitting_mixture(n, seed), sized=True),
):
    register_scenario(_scenario)

#: The package's own registrations (``is_builtin`` compares by identity, so a replaced one is not).
_BUILTIN: dict[str, Any] = {**{f"c:{k}": v for k, v in CONTROLLERS.items()},
                            **{f"s:{k}": v for k, v in SCENARIOS.items()}}


def is_builtin(spec: ControllerSpec | ScenarioSpec) -> bool:
    """Whether ``spec`` is one the package registers itself (not a user's, nor a replacement).

    Parameters
    ----------
    spec : ControllerSpec or ScenarioSpec
        A registered spec.

    Examples
    --------
    >>> is_builtin(CONTROLLERS["blf-sign"]), is_builtin(ScenarioSpec("paper", lambda seed, n: sc.paper()))
    (True, False)
    """
    key = ("c:" if isinstance(spec, ControllerSpec) else "s:") + spec.name
    return _BUILTIN.get(key) is spec


def _source_of(obj: Any) -> str:
    """The source of the module defining ``obj`` (empty if it has none, e.g. ``__main__`` typed in)."""
    try:
        return inspect.getsource(inspect.getmodule(obj))  # type: ignore[arg-type]
    except (TypeError, OSError):
        return ""


def _code_of(fn: Any, depth: int = 0) -> str:
    """What ``fn`` computes, as text: qualified name, byte code, constants, defaults and closure values."""
    parts = [getattr(fn, "__module__", "") or "", getattr(fn, "__qualname__", type(fn).__qualname__)]
    code = getattr(fn, "__code__", None)
    if code is not None:
        parts += [code.co_code.hex(), repr(code.co_consts), repr(code.co_names), repr(fn.__defaults__)]
        for cell in fn.__closure__ or ():
            val = cell.cell_contents
            parts.append(_code_of(val, depth + 1) if callable(val) and depth < 3 else repr(val))
    return re.sub(r" at 0x[0-9a-fA-F]+", "", "|".join(parts))  # addresses differ between processes


def fingerprint(spec: ControllerSpec | ScenarioSpec) -> str:
    """16 hex digits that change when ``spec`` changes: its fields, its factories' code (byte code,
    constants, closure values) and the source of the modules defining them.

    A sweep puts it in the run id of every user-registered controller and scenario, so that
    re-registering a name with another factory or other parameters never resumes from the
    old runs. The package's own specs are not fingerprinted: their run ids depend on their names
    and parameters only, so a folder of runs stored by another version of the package is reused
    as it is; after an upgrade that changes results, sweep into a fresh ``--out``.

    Parameters
    ----------
    spec : ControllerSpec or ScenarioSpec
        The spec to identify.

    Examples
    --------
    >>> a = ControllerSpec("x", lambda gain, s, dt: NaiveClip(gain), "gain")
    >>> b = ControllerSpec("x", lambda gain, s, dt: NaiveClip(2 * gain), "gain")
    >>> fingerprint(a) == fingerprint(a), fingerprint(a) == fingerprint(b)
    (True, False)
    """
    parts = [type(spec).__name__]
    for f in fields(spec):
        val = getattr(spec, f.name)
        parts.append(f"{f.name}=" + (_code_of(val) + _source_of(val) if callable(val) else repr(val)))
    return hashlib.sha256("\n".join(parts).encode()).hexdigest()[:16]


def import_plugins(modules: Sequence[str], *, where: str = "plugins") -> list[ModuleType]:
    """Import ``modules`` (dotted names) so that the registrations they make at import time take effect.

    The current directory is searched too (a console script does not see it otherwise).
    Importing a module twice runs it once (``sys.modules``).

    Parameters
    ----------
    modules : sequence of str
        Dotted module names, e.g. ``["mypkg.controllers"]``.
    where : str, optional
        How the caller names the option, for messages (``"--plugin"``).

    Returns
    -------
    list of module
        The imported modules, in order.

    Raises
    ------
    TypeError
        ``modules`` is a string (one name, not a list) or holds a non-string.
    ValueError
        A name is empty, or a module cannot be imported or raised while importing (the message names it and the
        exception).

    Examples
    --------
    >>> [m.__name__ for m in import_plugins(["coverage_ctrl.control.controllers"])]
    ['coverage_ctrl.control.controllers']
    >>> try:
    ...     import_plugins(["no_such_module_here"], where="--plugin")
    ... except ValueError as exc:
    ...     print(str(exc).split(" (")[0])
    --plugin: cannot import 'no_such_module_here'
    """
    if isinstance(modules, str) or not all(isinstance(m, str) for m in modules):
        raise TypeError(f"{where} must be a list of dotted module names; got {modules!r}")
    if not all(m.strip() for m in modules):
        raise ValueError(f"{where}: an empty module name; give a dotted module name such as mypkg.controllers "
                         f"(got {list(modules)!r})")
    cwd = str(Path.cwd())
    if cwd not in sys.path and "" not in sys.path:
        sys.path.append(cwd)
    out = []
    for name in modules:
        try:
            out.append(importlib.import_module(name))
        except (Exception, SystemExit) as exc:  # ImportError, or the module failed (SyntaxError, sys.exit, ...)
            raise ValueError(f"{where}: cannot import {name!r} (looked in the current directory and sys.path): "
                             f"{type(exc).__name__}: {exc}") from exc
    return out
