"""Exception types raised by coverage-ctrl.

Every exception subclasses a built-in (:class:`ValueError`, and :class:`RuntimeError` for
:class:`ControllerFailure`), so callers that only know the built-ins still catch them; the
subclasses let tests and tools tell *what* was wrong. Messages always name the argument, the bad
value and what was expected.
"""

from __future__ import annotations

from collections.abc import Sequence

__all__ = ["AgentError", "ControllerFailure", "DensityError", "RegionError", "TessellationError", "ZeroMassError"]


class RegionError(ValueError):
    """A region definition is not a bounded, non-empty convex polygon.

    Examples
    --------
    >>> from coverage_ctrl import Region, RegionError
    >>> try:
    ...     Region.from_vertices([(0, 0), (1, 1), (1, 0), (0, 1)])  # a bow tie
    ... except RegionError as err:
    ...     print(str(err).split(";")[0])
    vertices do not form a simple polygon: edge 0 (corner 0 to 1) and edge 2 (corner 2 to 3) meet at (0.5, 0.5)
    """


class AgentError(ValueError):
    """One or more agents are in an illegal state (outside, duplicated, not finite).

    Parameters
    ----------
    message : str
        Human-readable explanation that names the agents.
    agents : sequence of int
        Indices (0-based) of the offending agents.

    Examples
    --------
    >>> from coverage_ctrl import AgentError, Region, tessellate
    >>> try:
    ...     tessellate([(0.5, 0.5), (2.0, 0.5)], Region.rectangle(0, 0, 1, 1))
    ... except AgentError as err:
    ...     print(err.agents, isinstance(err, ValueError))
    (1,) True
    """

    def __init__(self, message: str, agents: Sequence[int] = ()) -> None:
        super().__init__(message)
        self.agents: tuple[int, ...] = tuple(int(a) for a in agents)


class ZeroMassError(AgentError):
    """A Voronoi cell has zero mass under the density, so its centroid is undefined.

    Examples
    --------
    >>> from coverage_ctrl import GaussianMixture, Region, ZeroMassError, tessellate
    >>> bump = GaussianMixture([[0.1, 0.5]], [[[1e-4, 0], [0, 1e-4]]], [1.0])  # no floor
    >>> try:
    ...     tessellate([(0.25, 0.5), (0.75, 0.5)], Region.rectangle(0, 0, 1, 1), bump)
    ... except ZeroMassError as err:
    ...     print(err.agents)
    (1,)
    """


class DensityError(AgentError):
    """The density is negative, NaN or infinite at a quadrature node of an agent's cell.

    Examples
    --------
    >>> from coverage_ctrl import DensityError, FunctionDensity, Region, tessellate
    >>> tilt = FunctionDensity(lambda q: q[:, 0] - 0.5)  # negative on the left half
    >>> try:
    ...     tessellate([(0.25, 0.5), (0.75, 0.5)], Region.rectangle(0, 0, 1, 1), tilt)
    ... except DensityError as err:
    ...     print(err.agents)
    (0,)
    """


class TessellationError(AgentError):
    """The tessellation failed its own consistency check (an internal error, never silent).

    :func:`~coverage_ctrl.tessellate` checks every result it builds (cells tile the region,
    each closes, each agent and centroid lies in its own cell) and raises this instead of
    returning a wrong one. ``agents`` names the cells that failed. Please report it with
    the inputs in the message.

    Examples
    --------
    It is an :class:`AgentError`, so one handler catches every refusal of ``tessellate``:

    >>> from coverage_ctrl import AgentError, TessellationError
    >>> issubclass(TessellationError, AgentError), issubclass(TessellationError, ValueError)
    (True, True)
    """


class ControllerFailure(RuntimeError):
    """A controller found that it cannot compute a valid input at this state (its QP was infeasible, or
    its solver stopped short): :func:`~coverage_ctrl.simulate` ends the run ``controller_failed`` with
    this message, instead of applying an input nobody checked.

    Examples
    --------
    >>> from coverage_ctrl import ControllerFailure
    >>> isinstance(ControllerFailure("the QP was infeasible"), RuntimeError)
    True
    """
