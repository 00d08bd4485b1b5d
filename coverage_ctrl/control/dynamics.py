"""Unicycle and single-integrator agents, integrated exactly under a held input.

Unicycle k (eq. 5): ``x' = v cos(theta)``, ``y' = v sin(theta)``, ``theta' = u``, with
constant forward speed ``v > 0`` (length/s) and turn rate ``u`` (rad/s). Its virtual
centre (eq. 7) is ``z = r + (v / omega0) j e^{j theta}``; with ``u = omega0`` the
unicycle orbits ``z`` at radius ``v / |omega0|`` and ``z`` stays still.

Over a step of length ``dt`` with ``u`` held constant the motion is an exact
circular arc (a straight line for ``u = 0``):

    theta(dt) = theta + phi,                         phi = u dt
    r(dt)     = r + v dt sinc(phi / 2) e^{j (theta + phi / 2)}

using ``sin(theta + phi) - sin(theta) = 2 cos(theta + phi/2) sin(phi/2)``; the
``sinc`` form is exact and stable at ``u -> 0``. Hence the virtual centre moves by
``z(dt) - z = (1 - u / omega0) (r(dt) - r)`` (integrating eq. 8).

The simulator, the imperfect channel and the verifier see an agent only through its
*model* (:class:`UnicycleModel`, :class:`IntegratorModel`, by name in
:data:`AGENT_MODELS`): its input shape, its centres, its centre velocity under an input
and its exact step. A new kind of agent is one more class with these methods.
"""

from __future__ import annotations

from typing import ClassVar, Protocol

import numba
import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = ["AGENT_MODELS", "INTEGRATORS", "AgentModel", "DiffDriveModel", "IntegratorModel", "UnicycleModel",
           "agent_model", "integrator_step", "near_identity", "poses_from_centers", "unicycle_step", "virtual_centers"]


def virtual_centers(pose: ArrayLike, v: ArrayLike, omega0: ArrayLike) -> NDArray[np.float64]:
    """Virtual centres ``z_k = r_k + (v_k / omega0_k) j e^{j theta_k}`` (eq. 7), shape (N, 2).

    Parameters
    ----------
    pose : array_like, shape (N, 3)
        ``(x, y, theta)`` per agent (length, length, rad).
    v : float or array_like, shape (N,)
        Forward speeds (length/s), > 0.
    omega0 : float or array_like, shape (N,)
        Orbit rates (rad/s), non-zero, either sign (negative: clockwise orbit).

    Examples
    --------
    A unicycle at the origin heading east, orbiting anticlockwise at radius 2:

    >>> virtual_centers([[0.0, 0.0, 0.0]], 1.0, 0.5)
    array([[0., 2.]])
    """
    pose = np.ascontiguousarray(pose, dtype=float)
    n = len(pose)
    out = np.empty((n, 2))
    _centres(pose, _per_agent(v, n), _per_agent(omega0, n), out, np.empty((n, 2)))
    return out


def poses_from_centers(
    z: ArrayLike, theta: ArrayLike, v: ArrayLike, omega0: ArrayLike
) -> NDArray[np.float64]:
    """Poses whose virtual centres are ``z`` (the inverse of eq. 7 for given headings).

    Parameters
    ----------
    z : array_like, shape (N, 2)
        Virtual centres.
    theta : float or array_like, shape (N,)
        Headings (rad).
    v : float or array_like, shape (N,)
        Forward speeds (length/s).
    omega0 : float or array_like, shape (N,)
        Orbit rates (rad/s), non-zero.

    Examples
    --------
    >>> pose = poses_from_centers([[0.0, 2.0]], [0.0], 1.0, 0.5)
    >>> pose
    array([[0., 0., 0.]])
    >>> virtual_centers(pose, 1.0, 0.5)
    array([[0., 2.]])
    """
    z = np.asarray(z, dtype=float)
    th = np.broadcast_to(np.asarray(theta, dtype=float), (len(z),))
    radius = np.asarray(v, dtype=float) / np.asarray(omega0, dtype=float)
    return np.column_stack([z[:, 0] + radius * np.sin(th), z[:, 1] - radius * np.cos(th), th])


def _per_agent(x: ArrayLike, n: int) -> NDArray[np.float64]:
    """``x`` (a scalar or ``n`` values) as a contiguous float array of shape (n,)."""
    arr = np.asarray(x, dtype=float)
    if arr.shape != (n,):
        arr = np.ascontiguousarray(np.broadcast_to(arr, (n,)))
    return arr


@numba.njit(cache=True, nogil=True, error_model="numpy")
def _centres(pose, v, omega0, out, heading):  # pragma: no cover - compiled
    """Eq. (7) per agent into ``out`` (N, 2), and ``e^{j theta}`` into ``heading`` (N, 2)."""
    for k in range(pose.shape[0]):
        radius = v[k] / omega0[k]
        c, s = np.cos(pose[k, 2]), np.sin(pose[k, 2])
        heading[k, 0], heading[k, 1] = c, s
        out[k, 0] = pose[k, 0] - radius * s
        out[k, 1] = pose[k, 1] + radius * c


@numba.njit(cache=True, nogil=True, error_model="numpy")
def _arc(pose, v, u, dt, out):  # pragma: no cover - compiled
    """The exact arc per agent into ``out`` (N, 3): chord ``v dt sin(phi/2) / (phi/2)`` at the mean heading."""
    for k in range(pose.shape[0]):
        phi = u[k] * dt
        half = pose[k, 2] + 0.5 * phi
        y = 0.5 * phi
        chord = v[k] * dt * (np.sin(y) / y if y != 0.0 else 1.0)
        out[k, 0] = pose[k, 0] + chord * np.cos(half)
        out[k, 1] = pose[k, 1] + chord * np.sin(half)
        out[k, 2] = pose[k, 2] + phi


def unicycle_step(pose: ArrayLike, v: ArrayLike, u: ArrayLike, dt: float) -> NDArray[np.float64]:
    """Advance unicycles by ``dt`` under constant turn rates ``u``: an exact arc.

    Parameters
    ----------
    pose : array_like, shape (N, 3)
    v : float or array_like, shape (N,)
        Forward speeds (length/s).
    u : float or array_like, shape (N,)
        Turn rates held over the step (rad/s).
    dt : float
        Step length (s).

    Returns
    -------
    ndarray, shape (N, 3)
        The new poses; headings are not wrapped (they stay continuous).

    Examples
    --------
    A quarter circle of radius 1:

    >>> np.round(unicycle_step([[0.0, 0.0, 0.0]], 1.0, 1.0, np.pi / 2), 12)
    array([[1.        , 1.        , 1.57079633]])
    """
    pose = np.ascontiguousarray(pose, dtype=float)
    n = len(pose)
    out = np.empty((n, 3))
    _arc(pose, _per_agent(v, n), _per_agent(u, n), float(dt), out)
    return out


def integrator_step(z: ArrayLike, velocity: ArrayLike, dt: float) -> NDArray[np.float64]:
    """Advance single integrators ``z' = velocity`` by ``dt`` (exact under a held velocity).

    Parameters
    ----------
    z : array_like, shape (N, 2)
        Positions.
    velocity : array_like, shape (N, 2)
        Velocities held over the step (length/s).
    dt : float
        Step length (s).

    Examples
    --------
    >>> integrator_step([[1.0, 2.0]], [[0.5, -1.0]], 2.0)
    array([[2., 0.]])
    """
    return np.asarray(z, dtype=float) + dt * np.asarray(velocity, dtype=float)


def near_identity(u: ArrayLike, theta: ArrayLike, look_ahead: ArrayLike, *, magnitude_limit: ArrayLike | None = None,
                  omega_max: ArrayLike | None = None) -> NDArray[np.float64]:
    """Differential-drive inputs ``(v, omega)`` that move the look-ahead point ``p + l e_theta`` at ``u``.

    ``v = <e_theta, u>`` and ``omega = <e_theta_perp, u> / l`` (then ``z' = u`` exactly), with the
    saturation the Robotarium applies: ``u`` is first scaled down to ``magnitude_limit`` where it is
    longer, and ``omega`` is clipped to ``[-omega_max, omega_max]``. Scaling keeps ``z'`` along ``u``;
    clipping ``omega`` shortens only its part across the heading, so ``<z', u> >= 0`` still.

    Parameters
    ----------
    u : array_like, shape (N, 2)
        Velocities of the look-ahead points (length/s).
    theta : array_like, shape (N,)
        Headings (rad).
    look_ahead : float or array_like, shape (N,)
        ``l`` (length), > 0.
    magnitude_limit, omega_max : float or array_like, shape (N,), optional
        The speed that ``u`` is scaled to (length/s), and the turn-rate clip (rad/s); default: none.

    Returns
    -------
    ndarray, shape (N, 2)
        ``(v, omega)`` per robot (length/s, rad/s).

    Raises
    ------
    ValueError
        ``u`` not of shape (N, 2), ``theta`` not N finite headings, or a look-ahead or limit that is not
        finite and > 0 (one, or one per robot).

    Examples
    --------
    A robot heading east asked to move its point north-east at speed 0.2, look-ahead 0.05:

    >>> u = [[0.1 * np.sqrt(2), 0.1 * np.sqrt(2)]]
    >>> np.round(near_identity(u, [0.0], 0.05), 6).tolist()
    [[0.141421, 2.828427]]
    >>> np.round(near_identity(u, [0.0], 0.05, magnitude_limit=0.1, omega_max=1.0), 6).tolist()
    [[0.070711, 1.0]]
    """
    u = np.asarray(u, dtype=float)
    if u.ndim != 2 or u.shape[1] != 2:
        raise ValueError(f"u must have shape (N, 2) (velocities of the look-ahead points); got shape {u.shape}")
    if not np.all(np.isfinite(u)):  # found by an attack: NaN came back as (NaN, NaN), inf with a warning
        raise ValueError(f"u must be finite; row {int(np.flatnonzero(~np.isfinite(u).all(axis=1))[0])} is not")
    n = len(u)
    th = np.asarray(theta, dtype=float)
    if th.shape != (n,) or not np.all(np.isfinite(th)):
        raise ValueError(f"theta must be {n} finite headings (rad); got shape {th.shape}")
    for name, val in (("look_ahead", look_ahead), ("magnitude_limit", magnitude_limit), ("omega_max", omega_max)):
        arr = None if val is None else np.asarray(val, dtype=float)
        if arr is not None and (arr.shape not in ((), (n,)) or not np.all(np.isfinite(arr) & (arr > 0))):
            raise ValueError(f"{name} must be one or {n} finite numbers > 0; got {val!r}")
    if magnitude_limit is not None:
        norm = np.linalg.norm(u, axis=1)
        lim = np.broadcast_to(np.asarray(magnitude_limit, dtype=float), norm.shape)
        u = u * np.where(norm > lim, lim / np.where(norm > 0, norm, 1.0), 1.0)[:, None]
    c, s = np.cos(th), np.sin(th)
    v = c * u[:, 0] + s * u[:, 1]
    omega = (c * u[:, 1] - s * u[:, 0]) / np.asarray(look_ahead, dtype=float)
    if omega_max is not None:
        lim = np.asarray(omega_max, dtype=float)
        omega = np.clip(omega, -lim, lim)
    return np.column_stack([v, omega])


def _euler_pose(pose: ArrayLike, speed: NDArray[np.float64], rate: NDArray[np.float64], dt: float
                ) -> NDArray[np.float64]:
    """One forward-Euler step of ``(x, y, theta)`` at ``speed`` and turn ``rate``: the position with the old
    heading, then the heading (never wrapped)."""
    pose = np.asarray(pose, dtype=float)
    return np.column_stack([pose[:, 0] + dt * speed * np.cos(pose[:, 2]),
                            pose[:, 1] + dt * speed * np.sin(pose[:, 2]), pose[:, 2] + dt * rate])


def _heading(pose: NDArray[np.float64]) -> NDArray[np.float64]:
    """Unit headings ``e^{j theta_k}``, shape (N, 2)."""
    out = np.empty((len(pose), 2))
    np.cos(pose[:, 2], out=out[:, 0])
    np.sin(pose[:, 2], out=out[:, 1])
    return out


class AgentModel(Protocol):
    """What the simulator needs of a kind of agent (arrays over agents).

    Attributes
    ----------
    name : str
        The value of a controller's ``agent`` attribute that selects this model.
    turns : bool
        Whether the agent has a heading and a turn-rate input bounded by ``w_max`` (then
        the input bound and BLF descent apply to its controllers).
    steers_centre : bool
        Whether the centre moves as the held input commands (an integrator's position; a differential
        drive's look-ahead point, ``z' = u`` unsaturated): a law that descends ``H`` is then held to a
        descent per step; a constant-speed unicycle's centre is not (its ``dH/dt`` is checked at the samples).
    robot_in_region : bool
        Whether region invariance covers the robot's own position ``pose[:, :2]`` too: a differential
        drive's look-ahead point is a device of its controller, the robot is what must stay inside.
    input_columns : tuple of str
        The names of an agent's inputs in tables (``("u",)``, ``("u_x", "u_y")``, ``("v", "omega")``).

    Examples
    --------
    The unicycle model: a centre ``(x - v/w0 sin theta, y + v/w0 cos theta)``, still while
    the input is held at ``w0``:

    >>> m = agent_model("unicycle")
    >>> m.name, m.turns, m.input_shape(3), agent_model("integrator").input_shape(3)
    ('unicycle', True, (3,), (3, 2))
    >>> pose, v, w0 = np.array([[1.0, 2.0, 0.0]]), np.array([1.0]), np.array([0.5])
    >>> m.centres(pose, v, w0).tolist(), m.centre_velocity(pose, v, w0, m.hold_input(w0)).tolist()
    ([[1.0, 4.0]], [[0.0, 0.0]])
    >>> np.round(m.step(pose, v, w0, m.hold_input(w0), 1.0)[1], 12).tolist()
    [[1.0, 4.0]]
    """

    name: ClassVar[str]
    turns: ClassVar[bool]
    steers_centre: ClassVar[bool]
    robot_in_region: ClassVar[bool]
    input_columns: ClassVar[tuple[str, ...]]

    def input_shape(self, n: int) -> tuple[int, ...]:
        """The shape of the inputs of ``n`` agents."""
        ...

    def initial(self, pose0: NDArray[np.float64], v: NDArray[np.float64],
                omega0: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """The state a run starts from: ``(pose, z)`` (fresh arrays)."""
        ...

    def centres(self, pose: NDArray[np.float64], v: NDArray[np.float64],
                omega0: NDArray[np.float64]) -> NDArray[np.float64]:
        """The centres the coverage law moves, shape (N, 2)."""
        ...

    def centre_velocity(self, pose: NDArray[np.float64], v: NDArray[np.float64], omega0: NDArray[np.float64],
                        u: NDArray[np.float64], heading: NDArray[np.float64] | None = None) -> NDArray[np.float64]:
        """``z_k'`` under the input ``u`` at ``pose``, shape (N, 2) (``heading``: :meth:`headings` of ``pose``,
        when already known)."""
        ...

    def headings(self, pose: NDArray[np.float64], v: NDArray[np.float64],
                 omega0: NDArray[np.float64]) -> NDArray[np.float64]:
        """Unit headings ``e^{j theta_k}``, shape (N, 2) (NaN for agents without one)."""
        ...

    def turn_rate(self, u: NDArray[np.float64]) -> NDArray[np.float64]:
        """The rate at which ``z_k'`` turns under ``u`` (the robots' turn rates), shape ``u``'s without the input
        axis: (N,) for one sample, (T, N) for a run (rad/s)."""
        ...

    def step(self, pose: NDArray[np.float64], v: NDArray[np.float64], omega0: NDArray[np.float64],
             u: NDArray[np.float64], dt: float) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """The exact state ``(pose, z)`` after ``dt`` under the held input ``u``."""
        ...

    def euler(self, pose: NDArray[np.float64], v: NDArray[np.float64], omega0: NDArray[np.float64],
              u: NDArray[np.float64], dt: float) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """One forward-Euler step (the authors' integrator): the new pose and centres."""
        ...

    def advance(self, pose: NDArray[np.float64], v: NDArray[np.float64], omega0: NDArray[np.float64],
                u: NDArray[np.float64], dt: float) -> tuple[NDArray[np.float64], ...]:
        """:meth:`step` and the :meth:`headings` of the new poses: ``(pose, z, heading)`` (the batch engine's step)."""
        ...

    def hold_input(self, omega0: NDArray[np.float64]) -> NDArray[np.float64]:
        """The input that keeps every centre still."""
        ...

    def pose_from_centres(self, z: NDArray[np.float64], theta: NDArray[np.float64], v: NDArray[np.float64],
                          omega0: NDArray[np.float64]) -> NDArray[np.float64]:
        """A pose whose centres are ``z`` (with headings ``theta`` where the agent has one)."""
        ...

    def limit_turn_rate(self, u: NDArray[np.float64], limit: NDArray[np.float64]) -> NDArray[np.float64]:
        """``u`` with its turn rates clipped to ``[-limit, limit]`` (unchanged if the agent does not turn)."""
        ...

    def limit_shape(self, n: int) -> tuple[int, ...]:
        """The shape of a declared input bound of ``n`` agents (``input_limit``)."""
        ...

    def robot_limit(self, v: NDArray[np.float64], w_max: NDArray[np.float64]) -> NDArray[np.float64] | None:
        """What the robots can do, in the shape of :meth:`limit_shape` (``None``: no physical bound)."""
        ...

    def input_ratio(self, u: NDArray[np.float64], limit: NDArray[np.float64]) -> NDArray[np.float64]:
        """Each agent's input over its bound, shape ``u.shape[:-1]`` or ``u.shape`` (> 1: outside the bound)."""
        ...

    def describe_input(self, u_k: NDArray[np.float64]) -> str:
        """One agent's input, with units, for a message."""
        ...


class UnicycleModel:
    """Unicycles of eq. (5) with virtual centres (eq. 7): inputs are turn rates, shape (N,).

    Examples
    --------
    One agent heading east at the origin, orbiting anticlockwise at radius 2; at
    ``u = 0`` its centre moves forward at the unicycle's speed:

    >>> m = UnicycleModel()
    >>> pose, z = m.initial(np.array([[0.0, 0.0, 0.0]]), np.array([1.0]), np.array([0.5]))
    >>> z, m.input_shape(1)
    (array([[0., 2.]]), (1,))
    >>> m.centre_velocity(pose, np.array([1.0]), np.array([0.5]), np.array([0.0]))
    array([[1., 0.]])
    >>> m.step(pose, np.array([1.0]), np.array([0.5]), np.array([0.5]), 1.0)[1]   # u = omega0: z stays
    array([[0., 2.]])
    """

    name: ClassVar[str] = "unicycle"
    turns: ClassVar[bool] = True
    steers_centre: ClassVar[bool] = False
    robot_in_region: ClassVar[bool] = False
    input_columns: ClassVar[tuple[str, ...]] = ("u",)

    def input_shape(self, n: int) -> tuple[int, ...]:
        return (n,)

    def initial(self, pose0: NDArray[np.float64], v: NDArray[np.float64],
                omega0: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        return np.array(pose0), virtual_centers(pose0, v, omega0)

    def centres(self, pose: NDArray[np.float64], v: NDArray[np.float64],
                omega0: NDArray[np.float64]) -> NDArray[np.float64]:
        return virtual_centers(pose, v, omega0)

    def centre_velocity(self, pose: NDArray[np.float64], v: NDArray[np.float64], omega0: NDArray[np.float64],
                        u: NDArray[np.float64], heading: NDArray[np.float64] | None = None) -> NDArray[np.float64]:
        out = _heading(pose) if heading is None else heading * 1.0
        out *= (v * (1.0 - u / omega0))[:, None]  # eq. (8)
        return out

    def turn_rate(self, u: NDArray[np.float64]) -> NDArray[np.float64]:
        return u

    def step(self, pose: NDArray[np.float64], v: NDArray[np.float64], omega0: NDArray[np.float64],
             u: NDArray[np.float64], dt: float) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        pose, z, _ = self.advance(pose, v, omega0, u, dt)
        return pose, z

    def euler(self, pose: NDArray[np.float64], v: NDArray[np.float64], omega0: NDArray[np.float64],
              u: NDArray[np.float64], dt: float) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Forward Euler as the authors' code has it: the position with the old heading, then the heading
        (``x += dt v cos(theta)``, ``y += dt v sin(theta)``, ``theta += dt u``, never wrapped)."""
        new = _euler_pose(pose, v, np.asarray(u, dtype=float), dt)
        return new, virtual_centers(new, v, omega0)

    def advance(self, pose: NDArray[np.float64], v: NDArray[np.float64], omega0: NDArray[np.float64],
                u: NDArray[np.float64], dt: float) -> tuple[NDArray[np.float64], ...]:
        new = unicycle_step(pose, v, u, dt)
        z, heading = np.empty((len(new), 2)), np.empty((len(new), 2))
        _centres(new, v, omega0, z, heading)
        return new, z, heading

    def headings(self, pose: NDArray[np.float64], v: NDArray[np.float64],
                 omega0: NDArray[np.float64]) -> NDArray[np.float64]:
        return _heading(pose)

    def hold_input(self, omega0: NDArray[np.float64]) -> NDArray[np.float64]:
        return np.array(omega0)

    def pose_from_centres(self, z: NDArray[np.float64], theta: NDArray[np.float64], v: NDArray[np.float64],
                          omega0: NDArray[np.float64]) -> NDArray[np.float64]:
        return poses_from_centers(z, theta, v, omega0)

    def limit_turn_rate(self, u: NDArray[np.float64], limit: NDArray[np.float64]) -> NDArray[np.float64]:
        return np.clip(u, -limit, limit)

    def limit_shape(self, n: int) -> tuple[int, ...]:
        return (n,)

    def robot_limit(self, v: NDArray[np.float64], w_max: NDArray[np.float64]) -> NDArray[np.float64] | None:
        return np.asarray(w_max, dtype=float)

    def input_ratio(self, u: NDArray[np.float64], limit: NDArray[np.float64]) -> NDArray[np.float64]:
        return np.abs(u) / limit

    def describe_input(self, u_k: NDArray[np.float64]) -> str:
        return f"u={float(u_k):.9g} rad/s"

    def __repr__(self) -> str:
        return "UnicycleModel()"


class IntegratorModel:
    """Single integrators ``z' = u``: inputs are velocities, shape (N, 2); the pose is
    ``(x, y, nan)`` (no heading).

    Examples
    --------
    >>> m = IntegratorModel()
    >>> pose, z = m.initial(np.array([[0.0, 0.0, 0.0]]), np.array([1.0]), np.array([0.5]))
    >>> pose, m.input_shape(1)   # at the scenario's virtual centre, without a heading
    (array([[ 0.,  2., nan]]), (1, 2))
    >>> m.step(pose, np.array([1.0]), np.array([0.5]), np.array([[0.5, -1.0]]), 2.0)[1]
    array([[1., 0.]])
    """

    name: ClassVar[str] = "integrator"
    turns: ClassVar[bool] = False
    steers_centre: ClassVar[bool] = True
    robot_in_region: ClassVar[bool] = False
    input_columns: ClassVar[tuple[str, ...]] = ("u_x", "u_y")

    def input_shape(self, n: int) -> tuple[int, ...]:
        return (n, 2)

    def initial(self, pose0: NDArray[np.float64], v: NDArray[np.float64],
                omega0: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        pose = np.array(pose0)
        z = virtual_centers(pose0, v, omega0)  # the scenario's initial centres
        pose[:, :2], pose[:, 2] = z, np.nan
        return pose, z

    def centres(self, pose: NDArray[np.float64], v: NDArray[np.float64],
                omega0: NDArray[np.float64]) -> NDArray[np.float64]:
        return np.array(pose[:, :2])

    def centre_velocity(self, pose: NDArray[np.float64], v: NDArray[np.float64], omega0: NDArray[np.float64],
                        u: NDArray[np.float64], heading: NDArray[np.float64] | None = None) -> NDArray[np.float64]:
        return u

    def headings(self, pose: NDArray[np.float64], v: NDArray[np.float64],
                 omega0: NDArray[np.float64]) -> NDArray[np.float64]:
        return np.full((len(pose), 2), np.nan)

    def turn_rate(self, u: NDArray[np.float64]) -> NDArray[np.float64]:
        return np.zeros(np.shape(u)[:-1])

    def step(self, pose: NDArray[np.float64], v: NDArray[np.float64], omega0: NDArray[np.float64],
             u: NDArray[np.float64], dt: float) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        z = integrator_step(pose[:, :2], u, dt)
        return np.column_stack([z, np.full(len(z), np.nan)]), z

    def euler(self, pose: NDArray[np.float64], v: NDArray[np.float64], omega0: NDArray[np.float64],
              u: NDArray[np.float64], dt: float) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """A held velocity: forward Euler is the exact step."""
        return self.step(pose, v, omega0, u, dt)

    def advance(self, pose: NDArray[np.float64], v: NDArray[np.float64], omega0: NDArray[np.float64],
                u: NDArray[np.float64], dt: float) -> tuple[NDArray[np.float64], ...]:
        pose, z = self.step(pose, v, omega0, u, dt)
        return pose, z, np.full((len(z), 2), np.nan)

    def hold_input(self, omega0: NDArray[np.float64]) -> NDArray[np.float64]:
        return np.zeros((len(omega0), 2))

    def pose_from_centres(self, z: NDArray[np.float64], theta: NDArray[np.float64], v: NDArray[np.float64],
                          omega0: NDArray[np.float64]) -> NDArray[np.float64]:
        return np.column_stack([z, theta])

    def limit_turn_rate(self, u: NDArray[np.float64], limit: NDArray[np.float64]) -> NDArray[np.float64]:
        return u

    def limit_shape(self, n: int) -> tuple[int, ...]:
        return (n,)

    def robot_limit(self, v: NDArray[np.float64], w_max: NDArray[np.float64]) -> NDArray[np.float64] | None:
        return None  # a point that moves at the velocity it is given: any bound is the law's own

    def input_ratio(self, u: NDArray[np.float64], limit: NDArray[np.float64]) -> NDArray[np.float64]:
        return np.linalg.norm(u, axis=-1) / limit

    def describe_input(self, u_k: NDArray[np.float64]) -> str:
        return f"|u|={float(np.linalg.norm(u_k)):.9g} length/s"

    def __repr__(self) -> str:
        return "IntegratorModel()"


class DiffDriveModel:
    """Differential-drive robots steered through a look-ahead point: inputs ``(v, omega)``, shape (N, 2).

    The robot at ``p`` with heading ``theta`` moves by ``p' = v e_theta``, ``theta' = omega``, with
    ``|v| <= v_max`` and ``|omega| <= omega_max``; the point the partition and the claims see is
    ``z = p + l e_theta``, whose velocity is ``z' = v e_theta + l omega e_theta_perp``. So ``z`` is a
    single integrator through the near-identity map (:func:`near_identity`).

    The scenario's parameters, per agent: the speed limit ``v_max`` is its ``v``, the turn-rate limit
    ``omega_max`` its ``w_max``, and the look-ahead ``l = v / |omega0|`` (the constant-speed unicycle's
    orbit radius). A run starts each robot where the unicycle starts, turned by ``sign(omega0) pi / 2``:
    its look-ahead point is then the scenario's virtual centre (eq. 7), so every agent model starts
    from the same robots and the same partition. A held ``(v, omega)`` is integrated exactly (an arc of
    the speed ``v``, as for the unicycle); ``z'`` then keeps its length and turns at ``omega``.

    Examples
    --------
    A robot at the origin whose look-ahead point is 0.05 ahead, driven at ``(0.1, 0)`` for 1 s:

    >>> m = DiffDriveModel()
    >>> v, w0 = np.array([0.2]), np.array([4.0])            # l = v / |omega0| = 0.05
    >>> pose, z = m.initial(np.array([[0.0, 0.0, -np.pi / 2]]), v, w0)
    >>> np.round(pose, 12).tolist(), np.round(z, 12).tolist()   # turned to heading 0; z = p + l e_theta
    ([[0.0, 0.0, 0.0]], [[0.05, 0.0]])
    >>> np.round(m.step(pose, v, w0, np.array([[0.1, 0.0]]), 1.0)[1], 12).tolist()
    [[0.15, 0.0]]
    >>> m.centre_velocity(pose, v, w0, np.array([[0.0, 2.0]])).round(12).tolist()   # turning in place
    [[0.0, 0.1]]
    """

    name: ClassVar[str] = "diff-drive"
    turns: ClassVar[bool] = True
    steers_centre: ClassVar[bool] = True
    robot_in_region: ClassVar[bool] = True
    input_columns: ClassVar[tuple[str, ...]] = ("v", "omega")

    @staticmethod
    def look_ahead(v: NDArray[np.float64], omega0: NDArray[np.float64]) -> NDArray[np.float64]:
        """The look-ahead distances ``l = v / |omega0|``, shape (N,) (length)."""
        return np.asarray(v, dtype=float) / np.abs(np.asarray(omega0, dtype=float))

    def input_shape(self, n: int) -> tuple[int, ...]:
        return (n, 2)

    def initial(self, pose0: NDArray[np.float64], v: NDArray[np.float64],
                omega0: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        pose = np.array(pose0, dtype=float)
        pose[:, 2] += np.sign(omega0) * (0.5 * np.pi)
        return pose, self.centres(pose, v, omega0)

    def centres(self, pose: NDArray[np.float64], v: NDArray[np.float64],
                omega0: NDArray[np.float64]) -> NDArray[np.float64]:
        return pose[:, :2] + self.look_ahead(v, omega0)[:, None] * _heading(pose)

    def centre_velocity(self, pose: NDArray[np.float64], v: NDArray[np.float64], omega0: NDArray[np.float64],
                        u: NDArray[np.float64], heading: NDArray[np.float64] | None = None) -> NDArray[np.float64]:
        e = _heading(pose) if heading is None else heading
        lw = self.look_ahead(v, omega0) * u[:, 1]
        return np.column_stack([u[:, 0] * e[:, 0] - lw * e[:, 1], u[:, 0] * e[:, 1] + lw * e[:, 0]])

    def headings(self, pose: NDArray[np.float64], v: NDArray[np.float64],
                 omega0: NDArray[np.float64]) -> NDArray[np.float64]:
        return _heading(pose)

    def turn_rate(self, u: NDArray[np.float64]) -> NDArray[np.float64]:
        return np.asarray(u)[..., 1]

    def step(self, pose: NDArray[np.float64], v: NDArray[np.float64], omega0: NDArray[np.float64],
             u: NDArray[np.float64], dt: float) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        pose, z, _ = self.advance(pose, v, omega0, u, dt)
        return pose, z

    def euler(self, pose: NDArray[np.float64], v: NDArray[np.float64], omega0: NDArray[np.float64],
              u: NDArray[np.float64], dt: float) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Forward Euler as the Robotarium's simulator has it: the position with the old heading, then the heading."""
        new = _euler_pose(pose, u[:, 0], u[:, 1], dt)
        return new, self.centres(new, v, omega0)

    def advance(self, pose: NDArray[np.float64], v: NDArray[np.float64], omega0: NDArray[np.float64],
                u: NDArray[np.float64], dt: float) -> tuple[NDArray[np.float64], ...]:
        u = np.ascontiguousarray(u, dtype=float)
        new = unicycle_step(pose, u[:, 0], u[:, 1], dt)
        heading = _heading(new)
        return new, new[:, :2] + self.look_ahead(v, omega0)[:, None] * heading, heading

    def hold_input(self, omega0: NDArray[np.float64]) -> NDArray[np.float64]:
        return np.zeros((len(omega0), 2))

    def pose_from_centres(self, z: NDArray[np.float64], theta: NDArray[np.float64], v: NDArray[np.float64],
                          omega0: NDArray[np.float64]) -> NDArray[np.float64]:
        th = np.broadcast_to(np.asarray(theta, dtype=float), (len(z),))
        e = np.column_stack([np.cos(th), np.sin(th)])
        return np.column_stack([np.asarray(z, dtype=float) - self.look_ahead(v, omega0)[:, None] * e, th])

    def limit_turn_rate(self, u: NDArray[np.float64], limit: NDArray[np.float64]) -> NDArray[np.float64]:
        return np.column_stack([u[:, 0], np.clip(u[:, 1], -limit, limit)])

    def limit_shape(self, n: int) -> tuple[int, ...]:
        return (n, 2)

    def robot_limit(self, v: NDArray[np.float64], w_max: NDArray[np.float64]) -> NDArray[np.float64] | None:
        return np.column_stack([np.asarray(v, dtype=float), np.asarray(w_max, dtype=float)])  # (v_max, omega_max)

    def input_ratio(self, u: NDArray[np.float64], limit: NDArray[np.float64]) -> NDArray[np.float64]:
        return np.max(np.abs(u) / limit, axis=-1)

    def describe_input(self, u_k: NDArray[np.float64]) -> str:
        return f"(v, omega)=({float(u_k[0]):.9g} length/s, {float(u_k[1]):.9g} rad/s)"

    def __repr__(self) -> str:
        return "DiffDriveModel()"


#: How :func:`~coverage_ctrl.simulate` integrates a held input: ``"exact"`` (arcs for unicycles, the default)
#: or ``"euler"`` (forward Euler, as the authors' code does: :meth:`UnicycleModel.euler`).
INTEGRATORS = ("exact", "euler")

#: Every agent model by the name a controller's ``agent`` attribute gives.
AGENT_MODELS: dict[str, AgentModel] = {m.name: m for m in (UnicycleModel(), IntegratorModel(), DiffDriveModel())}


def agent_model(agent: object) -> AgentModel:
    """The model of :data:`AGENT_MODELS` named ``agent``.

    Parameters
    ----------
    agent : str
        A controller's ``agent`` attribute.

    Raises
    ------
    ValueError
        ``agent`` is not a key of :data:`AGENT_MODELS`.

    Examples
    --------
    >>> agent_model("integrator").input_shape(3)
    (3, 2)
    >>> agent_model("boat")
    Traceback (most recent call last):
    ...
    ValueError: controller.agent must be one of ['diff-drive', 'integrator', 'unicycle']; got 'boat'
    """
    try:
        return AGENT_MODELS[agent]  # type: ignore[index]
    except (KeyError, TypeError):
        raise ValueError(f"controller.agent must be one of {sorted(AGENT_MODELS)}; got {agent!r}") from None
