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
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = ["integrator_step", "poses_from_centers", "unicycle_step", "virtual_centers"]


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
    pose = np.asarray(pose, dtype=float)
    radius = np.asarray(v, dtype=float) / np.asarray(omega0, dtype=float)
    x, y, th = pose[:, 0], pose[:, 1], pose[:, 2]
    return np.column_stack([x - radius * np.sin(th), y + radius * np.cos(th)])


def poses_from_centers(
    z: ArrayLike, theta: ArrayLike, v: ArrayLike, omega0: ArrayLike
) -> NDArray[np.float64]:
    """Poses whose virtual centres are ``z`` (the inverse of eq. 7 for given headings).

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
    pose = np.asarray(pose, dtype=float)
    phi = np.asarray(u, dtype=float) * dt
    half = pose[:, 2] + 0.5 * phi
    chord = np.asarray(v, dtype=float) * dt * np.sinc(phi / (2 * np.pi))  # sinc(x) = sin(pi x)/(pi x)
    return np.column_stack([pose[:, 0] + chord * np.cos(half),
                            pose[:, 1] + chord * np.sin(half),
                            pose[:, 2] + phi])


def integrator_step(z: ArrayLike, velocity: ArrayLike, dt: float) -> NDArray[np.float64]:
    """Advance single integrators ``z' = velocity`` by ``dt`` (exact under a held velocity).

    >>> integrator_step([[1.0, 2.0]], [[0.5, -1.0]], 2.0)
    array([[2., 0.]])
    """
    return np.asarray(z, dtype=float) + dt * np.asarray(velocity, dtype=float)
