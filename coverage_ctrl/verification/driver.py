"""Running a controller under test: crashes and invalid outputs become verdicts, not tracebacks.

A controller under test is wrapped in :class:`Guarded`: anything its ``inputs`` raises,
and any output of the wrong shape or with non-finite values, becomes a
:class:`ControllerError` (the verdict ERROR, with the exception's type and message);
a ``ValueError`` from its ``validate(scenario)`` is the documented way to refuse a
scenario and becomes :class:`ScenarioRefused` (the example is not evidence either way).
A factory that raises is a :class:`ControllerError` too.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from .._common.errors import ControllerFailure, DensityError
from ..control.declared import declared_barrier, declared_claims, declared_hops, declared_input_limit
from ..simulation.ensemble import is_pointwise
from ..simulation.run import check_inputs

__all__ = ["ControllerError", "Guarded", "ScenarioRefused", "make_guarded"]


class ControllerError(RuntimeError):
    """The controller (or its factory) raised, or returned something invalid.

    Attributes
    ----------
    kind : str
        ``"raised"``, ``"invalid output"`` or ``"factory raised"``.
    original : BaseException or None
        The exception the controller raised, if any.

    Examples
    --------
    >>> try:
    ...     make_guarded(lambda: 1 / 0)
    ... except ControllerError as exc:
    ...     print(exc.kind, "|", exc, "|", type(exc.original).__name__)
    factory raised | the factory raised ZeroDivisionError: division by zero | ZeroDivisionError
    """

    def __init__(self, message: str, kind: str, original: BaseException | None = None) -> None:
        super().__init__(message)
        self.kind = kind
        self.original = original


class ScenarioRefused(ValueError):
    """The controller's ``validate(scenario)`` refused the scenario (ValueError).

    Examples
    --------
    >>> from coverage_ctrl import scenarios
    >>> class Picky:
    ...     def inputs(self, obs):
    ...         return obs.omega0
    ...
    ...     def validate(self, scenario):
    ...         raise ValueError("needs 5 agents")
    >>> try:
    ...     Guarded(Picky()).validate(scenarios.paper())
    ... except ScenarioRefused as exc:
    ...     print(isinstance(exc, ValueError), exc)
    True validate() refused the scenario: needs 5 agents
    """


class Guarded:
    """A controller whose failures are reported as :class:`ControllerError`.

    Attributes other than ``inputs`` and ``validate`` are those of the wrapped controller.

    Examples
    --------
    A controller that returns one input too few is caught at its first call:

    >>> from coverage_ctrl import scenarios
    >>> from coverage_ctrl.verification.core import observe
    >>> class Short:
    ...     name = "short"
    ...
    ...     def inputs(self, obs):
    ...         return obs.omega0[:-1]
    >>> g = Guarded(Short())
    >>> g.name, g.agent
    ('short', 'unicycle')
    >>> try:
    ...     g.inputs(observe(scenarios.paper()))
    ... except ControllerError as exc:
    ...     print(exc.kind)
    invalid output
    """

    def __init__(self, inner: Any) -> None:
        object.__setattr__(self, "inner", inner)

    def __getattr__(self, name: str) -> Any:
        return getattr(self.inner, name)

    @property
    def agent(self) -> str:
        return str(getattr(self.inner, "agent", "unicycle"))

    @property
    def name(self) -> str:
        return str(getattr(self.inner, "name", type(self.inner).__name__))

    @property
    def claims(self) -> frozenset:
        """The wrapped controller's declared claims; an invalid declaration is its failure (``ControllerError``)."""
        try:
            return declared_claims(self.inner)
        except (TypeError, ValueError) as exc:
            raise ControllerError(f"its claims declaration is invalid: {exc}", "invalid output", exc) from exc

    @property
    def barrier(self) -> str:
        """The wrapped controller's barrier (``ControllerError`` if it is not one of the BLF's normalisations)."""
        try:
            return declared_barrier(self.inner)
        except ValueError as exc:
            raise ControllerError(f"its barrier declaration is invalid: {exc}", "invalid output", exc) from exc

    @property
    def hops(self) -> int:
        """The wrapped controller's declared hops (``ControllerError`` if invalid)."""
        try:
            return declared_hops(self.inner)
        except ValueError as exc:
            raise ControllerError(f"its hops declaration is invalid: {exc}", "invalid output", exc) from exc

    def input_limit(self, scenario: Any) -> np.ndarray:
        """The wrapped controller's declared input bound, checked; one that raises or is invalid is its failure."""
        try:
            return declared_input_limit(self.inner, scenario, self.agent)
        except ValueError as exc:
            raise ControllerError(f"input_limit() is invalid: {exc}", "invalid output", exc) from exc
        except (Exception, SystemExit) as exc:  # user code
            raise ControllerError(f"input_limit() raised {type(exc).__name__}: {exc}", "raised", exc) from exc

    @property
    def pointwise(self) -> bool:
        """As pointwise as the wrapped controller (:func:`~coverage_ctrl.simulation.ensemble.is_pointwise`): the guard
        adds no coupling between agents."""
        return is_pointwise(self.inner)

    def validate(self, scenario: Any) -> None:
        """The wrapped controller's ``validate``, then its ``start_outside``: a start its claims do not cover is
        refused (:class:`ScenarioRefused`: the verifier rejects the example, no evidence either way)."""
        validate = getattr(self.inner, "validate", None)
        outside = getattr(self.inner, "start_outside", None)
        try:
            if callable(validate):
                validate(scenario)
            why = outside(scenario) if callable(outside) else None
        except ValueError as exc:
            raise ScenarioRefused(f"validate() refused the scenario: {exc}") from exc
        except (Exception, SystemExit) as exc:  # user code: sys.exit() in it is its failure too
            raise ControllerError(f"validate() or start_outside() raised {type(exc).__name__}: {exc}", "raised",
                                  exc) from exc
        if why is not None:
            if not isinstance(why, str):
                raise ControllerError(f"start_outside() must return None or a str; got {why!r}", "invalid output")
            raise ScenarioRefused(f"the start is outside the set its claims are made from: {why}")

    def inputs(self, obs: Any) -> np.ndarray:
        try:
            u = self.inner.inputs(obs)
        except ControllerFailure:  # the law's own "no valid input here": simulate ends the run controller_failed
            raise
        except DensityError as exc:
            if obs.density_fault() is not None:  # the density's rate fails here: simulate ends the run with a status
                raise
            raise ControllerError(f"inputs() raised DensityError where the density's rate is finite: {exc} (at "
                                  f"t={obs.t:g} s, {len(obs.z)} agents)", "raised", exc) from exc
        except (Exception, SystemExit) as exc:
            raise ControllerError(f"inputs() raised {type(exc).__name__}: {exc} (at t={obs.t:g} s, "
                                  f"{len(obs.z)} agents)", "raised", exc) from exc
        arr, problem = check_inputs(u, self.agent, len(obs.z))
        if arr is None:
            raise ControllerError(f"inputs() returned an invalid value: {problem} (at t={obs.t:g} s, "
                                  f"{len(obs.z)} agents)", "invalid output")
        return arr


def make_guarded(factory: Callable[[], Any]) -> Guarded:
    """``Guarded(factory())``; a factory that raises is a :class:`ControllerError`.

    Examples
    --------
    >>> from coverage_ctrl import BLFController, scenarios
    >>> from coverage_ctrl.verification.core import observe
    >>> g = make_guarded(BLFController)
    >>> isinstance(g, Guarded), g.name, g.inputs(observe(scenarios.paper())).shape
    (True, 'blf-sign', (3,))
    """
    try:
        ctl = factory()
    except (Exception, SystemExit) as exc:
        raise ControllerError(f"the factory raised {type(exc).__name__}: {exc}", "factory raised", exc) from exc
    if not callable(getattr(ctl, "inputs", None)):
        raise ControllerError(f"the factory returned {type(ctl).__name__}, which has no inputs(obs) method",
                              "invalid output")
    return Guarded(ctl)
