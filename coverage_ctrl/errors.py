"""Exception types raised by coverage-ctrl.

Every exception subclasses :class:`ValueError`, so callers that only know the
built-ins still catch them; the subclasses let tests and tools tell *what* was
wrong. Messages always name the argument, the bad value and what was expected.
"""

from __future__ import annotations

from collections.abc import Sequence

__all__ = ["AgentError", "DensityError", "RegionError", "TessellationError", "ZeroMassError"]


class RegionError(ValueError):
    """A region definition is not a bounded, non-empty convex polygon."""


class AgentError(ValueError):
    """One or more agents are in an illegal state (outside, duplicated, not finite).

    Parameters
    ----------
    message : str
        Human-readable explanation that names the agents.
    agents : sequence of int
        Indices (0-based) of the offending agents.
    """

    def __init__(self, message: str, agents: Sequence[int] = ()) -> None:
        super().__init__(message)
        self.agents: tuple[int, ...] = tuple(int(a) for a in agents)


class ZeroMassError(AgentError):
    """A Voronoi cell has zero mass under the density, so its centroid is undefined."""


class DensityError(AgentError):
    """The density is negative, NaN or infinite at a quadrature node of an agent's cell."""


class TessellationError(AgentError):
    """The tessellation failed its own consistency check (an internal error, never silent).

    :func:`~coverage_ctrl.tessellate` checks every result it builds (cells tile the region,
    each closes, each agent and centroid lies in its own cell) and raises this instead of
    returning a wrong one. ``agents`` names the cells that failed. Please report it with
    the inputs in the message.
    """
