"""Coverage controllers behind one small interface.

A controller is any object with

* ``agent``: ``"unicycle"`` (its inputs are turn rates, shape (N,), rad/s) or
  ``"integrator"`` (velocities, shape (N, 2), length/s);
* ``inputs(obs: Observation) -> ndarray``: the inputs to hold over the next step;
* optionally ``validate(scenario)``: raise :class:`ValueError` before a run if the
  controller cannot be used on that scenario;
* optionally ``name``: a label for reports;
* optionally ``bounded``: ``False`` if the law does not claim ``|u| <= w_max`` (default
  ``True``; the verifier then checks the bound).

Subclassing :class:`Controller` gives the defaults. A complete user controller,
a proportional law on the heading error to the centroid::

    class TowardCentroid(Controller):
        name = "toward-centroid"

        def __init__(self, gain):
            self.gain = gain

        def inputs(self, obs):
            to_c = obs.centroid - obs.z
            err = np.arctan2(to_c[:, 1], to_c[:, 0]) - obs.pose[:, 2]
            u = obs.omega0 + self.gain * np.sin(err)
            return np.clip(u, -obs.w_max, obs.w_max)

Everything in an :class:`Observation` that a controller might need (the
tessellation, centroid Jacobian, BLF gradient) is computed at most once per step.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from typing import TYPE_CHECKING, ClassVar, Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ._validation import describe_indices, per_agent
from .blf import blf_gradient
from .jacobian import BlockJacobian, centroid_jacobian
from .region import Region
from .tessellation import Tessellation

if TYPE_CHECKING:  # pragma: no cover
    from .simulation import Scenario

__all__ = [
    "BLFController",
    "Controller",
    "LloydIntegrator",
    "NaiveClip",
    "Observation",
    "UnsaturatedUnicycle",
]


@dataclass(frozen=True, eq=False)
class Observation:
    """What every agent may know at one sampling instant (arrays over agents).

    Attributes
    ----------
    t : float
        Time (s).
    pose : ndarray, shape (N, 3)
        ``(x, y, theta)`` of each unicycle.
    z : ndarray, shape (N, 2)
        Virtual centres (integrator agents: positions).
    v, omega0, w_max : ndarray, shape (N,)
        Forward speeds (length/s), orbit rates and turn-rate bounds (rad/s).
    region : Region
    tess : Tessellation
        The Voronoi partition of ``z``.
    """

    t: float
    pose: NDArray[np.float64]
    z: NDArray[np.float64]
    v: NDArray[np.float64]
    omega0: NDArray[np.float64]
    w_max: NDArray[np.float64]
    region: Region
    tess: Tessellation

    @property
    def centroid(self) -> NDArray[np.float64]:
        """Cell centroids ``C_k``, shape (N, 2)."""
        return self.tess.centroid

    @cached_property
    def heading(self) -> NDArray[np.float64]:
        """Unit headings ``e^{j theta_k}``, shape (N, 2)."""
        return np.column_stack([np.cos(self.pose[:, 2]), np.sin(self.pose[:, 2])])

    @cached_property
    def jacobian(self) -> BlockJacobian:
        """The centroid Jacobian of :attr:`tess`."""
        return centroid_jacobian(self.tess)

    @cached_property
    def blf_gradient(self) -> BlockJacobian:
        """``dV_i/dz_k`` blocks (corrected), sharing :attr:`jacobian`."""
        return blf_gradient(self.tess, self.region, jacobian=self.jacobian)

    @cached_property
    def g(self) -> NDArray[np.float64]:
        """``g_k = sum_i dV_i/dz_k``, shape (N, 2): what agent k needs in eq. (11)."""
        return self.blf_gradient.total()


class Controller:
    """Base class with the interface's defaults; override :meth:`inputs`."""

    name: ClassVar[str] = "controller"
    agent: ClassVar[Literal["unicycle", "integrator"]] = "unicycle"
    bounded: ClassVar[bool] = True

    def validate(self, scenario: Scenario) -> None:
        """Raise :class:`ValueError` if this controller cannot run on ``scenario``."""

    def inputs(self, obs: Observation) -> NDArray[np.float64]:
        raise NotImplementedError

    def __repr__(self) -> str:
        fields = getattr(self, "__dataclass_fields__", {})
        args = ", ".join(f"{k}={getattr(self, k)!r}" for k in fields)
        return f"{type(self).__name__}({args})"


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
    """

    gamma: float | ArrayLike | None = None
    switching: Literal["sign", "sigmoid"] = "sign"
    eps: float | None = None
    name: ClassVar[str] = "blf"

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

    def gains(self, omega0: NDArray[np.float64], w_max: NDArray[np.float64]) -> NDArray[np.float64]:
        """Per-agent ``gamma_k``: the given gain, or the eq. (16) bound by default."""
        bound = w_max - np.abs(omega0)
        return bound if self.gamma is None else per_agent("gamma", self.gamma, len(omega0))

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

    def inputs(self, obs: Observation) -> NDArray[np.float64]:
        x = np.einsum("ij,ij->i", self.gradient(obs), obs.heading)
        gamma = self.gains(obs.omega0, obs.w_max)
        return obs.omega0 + gamma * np.sign(obs.omega0) * self.switch(x)


@dataclass(frozen=True, repr=False)
class UnsaturatedUnicycle(Controller):
    """Predecessor [3]: ``u_k = w0_k + gain w0_k v_k <z_k - C_k, e^{j theta_k}>`` (no input bound).

    Gives ``z_k' = -gain v_k^2 <z_k - C_k, e^{j theta_k}> e^{j theta_k}``, so ``H`` never
    increases in continuous time.

    Parameters
    ----------
    gain : float
        ``> 0``, units 1/length^2 (per unit of ``v <z - C, e>``).
    """

    gain: float
    name: ClassVar[str] = "unsaturated"
    bounded: ClassVar[bool] = False

    def __post_init__(self) -> None:
        if not (np.isfinite(self.gain) and self.gain > 0):
            raise ValueError(f"gain must be finite and > 0; got {self.gain!r}")

    def inputs(self, obs: Observation) -> NDArray[np.float64]:
        proj = np.einsum("ij,ij->i", obs.z - obs.centroid, obs.heading)
        return obs.omega0 + self.gain * obs.omega0 * obs.v * proj


@dataclass(frozen=True, repr=False)
class NaiveClip(UnsaturatedUnicycle):
    """:class:`UnsaturatedUnicycle` with its input clipped to ``[-w_max, w_max]``."""

    name: ClassVar[str] = "naive-clip"
    bounded: ClassVar[bool] = True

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
    """

    gain: float
    name: ClassVar[str] = "lloyd"
    agent: ClassVar[Literal["unicycle", "integrator"]] = "integrator"

    def __post_init__(self) -> None:
        if not (np.isfinite(self.gain) and self.gain > 0):
            raise ValueError(f"gain must be finite and > 0 (1/s); got {self.gain!r}")

    def inputs(self, obs: Observation) -> NDArray[np.float64]:
        return -self.gain * (obs.z - obs.centroid)
