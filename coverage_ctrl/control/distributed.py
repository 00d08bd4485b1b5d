"""The BLF controller computed by message passing, as agents would run it.

Each agent ``k`` knows only the virtual centres of the agents within a communication
radius ``R``. It tessellates that local set, keeps its own cell, and *certifies* it:
if ``R >= 2 r_k`` with ``r_k`` the largest distance from ``z_k`` to a vertex of that
cell, no agent outside ``R`` can cut it, so it is the true cell (Cortés et al.'s
rule). From its own cell it computes ``dV_k/dz_j`` for itself and each neighbour ``j``
and sends those to the neighbours; each agent sums what it receives into
``g_k = sum_i dV_i/dz_k`` and applies eq. (11).

Nothing is silent: an agent whose cell is not certified, or that receives a message
from an agent it does not see as a neighbour, is reported.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from ..geometry.jacobian import BlockJacobian
from ..geometry.tessellation import tessellate
from .blf import blf_gradient
from .controllers import BLFController, Observation

__all__ = ["MessagePassingResult", "lossy_gradient", "message_passing_inputs"]


@dataclass(frozen=True, eq=False)
class MessagePassingResult:
    """Inputs computed by message passing.

    Attributes
    ----------
    u : ndarray, shape (N,)
        Each agent's input from what it received.
    g : ndarray, shape (N, 2)
        Each agent's assembled ``g_k``.
    certified : ndarray of bool, shape (N,)
        Whether the agent's input is guaranteed: its own cell and each neighbour's are
        certified (``R >= 2 r``), the messages came from exactly its neighbours, and none
        of them was lost (replaced by a stale value).
    cell_radius : ndarray, shape (N,)
        ``r_k``: what ``R`` must be at least twice of.
    messages : int
        Messages sent.

    Examples
    --------
    A radius too small to reach any other agent leaves no input certified:

    >>> from coverage_ctrl import Observation, scenarios, tessellate
    >>> s = scenarios.paper()
    >>> obs = Observation.from_scenario(s, s.pose0, s.z0, tessellate(s.z0, s.region))
    >>> far = message_passing_inputs(obs, BLFController(), radius=2 * s.region.diameter)
    >>> near = message_passing_inputs(obs, BLFController(), radius=1e-3)
    >>> isinstance(far, MessagePassingResult), far.u.shape, far.g.shape, far.messages
    (True, (3,), (3, 2), 6)
    >>> far.uncertified.tolist(), near.uncertified.tolist(), near.messages
    ([], [0, 1, 2], 0)
    """

    u: NDArray[np.float64]
    g: NDArray[np.float64]
    certified: NDArray[np.bool_]
    cell_radius: NDArray[np.float64]
    messages: int

    @property
    def uncertified(self) -> NDArray[np.intp]:
        """Agents whose input is not guaranteed to equal the centralised one."""
        return np.flatnonzero(~self.certified)


def message_passing_inputs(
    obs: Observation, controller: BLFController, radius: float, *, loss: float = 0.0,
    rng: np.random.Generator | None = None, memory: NDArray[np.float64] | None = None,
) -> MessagePassingResult:
    """Compute ``controller``'s inputs as agents with communication radius ``radius`` would.

    Parameters
    ----------
    obs : Observation
        The (centralised) state; only ``z``, ``pose`` and the agents' parameters are used,
        each agent seeing the centres within ``radius`` of its own.
    controller : BLFController
    radius : float
        Communication radius (length units), > 0.
    loss : float, optional
        Probability in ``[0, 1)`` that each message between two different agents is lost;
        the receiver then uses the last value it received from that sender (``memory``).
    rng : numpy.random.Generator, optional
        Draws the losses (required when ``loss > 0``).
    memory : ndarray, shape (N, N, 2), optional
        ``memory[i, k]``: the last message ``dV_i/dz_k`` agent ``k`` received from ``i``; updated
        in place with every message that arrives (zeros if not given). Pass the same array at
        every step.

    Examples
    --------
    With a radius larger than the region every agent hears every neighbour: the inputs are
    the centralised controller's, and every agent is certified.

    >>> from coverage_ctrl import Observation, scenarios, tessellate
    >>> s = scenarios.paper()
    >>> obs = Observation.from_scenario(s, s.pose0, s.z0, tessellate(s.z0, s.region))
    >>> out = message_passing_inputs(obs, BLFController(), radius=2 * s.region.diameter)
    >>> bool(np.allclose(out.u, BLFController().inputs(obs))), out.uncertified.tolist()
    (True, [])
    """
    if not (np.isfinite(radius) and radius > 0):
        raise ValueError(f"radius must be finite and > 0 (length units); got {radius!r}")
    if not (0 <= loss < 1):
        raise ValueError(f"loss must be in [0, 1); got {loss!r}")
    if loss > 0 and rng is None:
        raise ValueError("loss > 0 needs rng, a numpy Generator that draws the losses")
    z, region, density = obs.z, obs.region, obs.tess.density
    n = len(z)
    memory = np.zeros((n, n, 2)) if memory is None else memory
    if memory.shape != (n, n, 2):
        raise ValueError(f"memory must have shape {(n, n, 2)}; got {memory.shape}")
    inbox = np.zeros((n, 2))
    stale = np.zeros(n, dtype=bool)
    senders: list[set[int]] = [set() for _ in range(n)]
    local_nbrs: list[set[int]] = [set() for _ in range(n)]
    cell_radius = np.zeros(n)
    messages = 0
    dist = np.linalg.norm(z[:, None, :] - z[None, :, :], axis=-1)
    for k in range(n):  # each agent on its own: a loop is the point here
        seen = np.flatnonzero(dist[k] <= radius)
        me = int(np.flatnonzero(seen == k)[0])
        local = tessellate(z[seen], region, density)
        cell_radius[k] = float(np.max(np.linalg.norm(local.cells[me] - z[k], axis=1)))
        pairs = local.neighbors
        mine = np.concatenate([pairs[pairs[:, 0] == me, 1], pairs[pairs[:, 1] == me, 0]])
        local_nbrs[k] = {int(seen[j]) for j in mine}
        grad = blf_gradient(local, region)
        rows = grad.rows == me
        for col, block in zip(grad.cols[rows], grad.blocks[rows], strict=True):
            j = int(seen[col])
            if j != k and loss > 0 and rng.random() < loss:
                block = memory[k, j]  # lost: j uses the last dV_k/dz_j it received
                stale[j] = True
            else:
                memory[k, j] = block
            inbox[j] += block  # message k -> j: dV_k / dz_j
            senders[j].add(k)
            messages += int(j != k)
    cell_ok = radius >= 2.0 * cell_radius
    certified = np.zeros(n, dtype=bool)
    for k in range(n):
        # k's g_k is right if its own cell and each neighbour's cell are right and the
        # messages came from exactly those neighbours
        expected = local_nbrs[k] | {k}
        certified[k] = bool(cell_ok[k] and all(cell_ok[i] for i in local_nbrs[k]) and senders[k] == expected
                            and not stale[k])
    u = controller.law(obs, controller.switching_argument(obs, inbox))
    return MessagePassingResult(u=u, g=inbox, certified=certified, cell_radius=cell_radius, messages=messages)


def lossy_gradient(grad: BlockJacobian, lost: NDArray[np.bool_], inbox: NDArray[np.float64]) -> NDArray[np.float64]:
    """Each agent's ``g_k`` when some neighbour messages do not arrive.

    Block ``b`` of ``grad`` is the message ``dV_i/dz_k`` from agent ``i = rows[b]`` to
    ``k = cols[b]`` (the same messages :func:`message_passing_inputs` sends, here for
    certified cells). A lost message is replaced by the last value ``k`` received from
    ``i``, kept in ``inbox`` (zero if it never received one); the self blocks are never
    lost. ``inbox`` is updated in place with every message that arrives.

    Parameters
    ----------
    grad : BlockJacobian
        ``dV_i/dz_k`` blocks, shape (B, 2).
    lost : ndarray of bool, shape (B,)
        Which messages are lost this step (entries on self blocks are ignored).
    inbox : ndarray, shape (N, N, 2)
        ``inbox[i, k]``: the last message ``k`` received from ``i``; updated in place.

    Returns
    -------
    ndarray, shape (N, 2)
        ``g_k`` as agent ``k`` assembles it.

    Examples
    --------
    >>> from coverage_ctrl import Region, blf_gradient, tessellate
    >>> grad = blf_gradient(tessellate([(0.3, 0.4), (1.5, 0.6)], Region.rectangle(0, 0, 2, 1)))
    >>> inbox = np.zeros((2, 2, 2))
    >>> none_lost = lossy_gradient(grad, np.zeros(len(grad.rows), bool), inbox)
    >>> bool(np.array_equal(none_lost, grad.total()))
    True
    >>> all_lost = lossy_gradient(grad, np.ones(len(grad.rows), bool), inbox)  # stale = last received
    >>> bool(np.array_equal(all_lost, grad.total()))
    True
    """
    lost = np.asarray(lost, dtype=bool)
    if lost.shape != grad.rows.shape:
        raise ValueError(f"lost must have shape {grad.rows.shape} (one entry per block); got {lost.shape}")
    if inbox.shape != (grad.n, grad.n, 2):
        raise ValueError(f"inbox must have shape {(grad.n, grad.n, 2)}; got {inbox.shape}")
    lost = lost & (grad.rows != grad.cols)
    ok = ~lost
    inbox[grad.rows[ok], grad.cols[ok]] = grad.blocks[ok]
    used = np.where(lost[:, None], inbox[grad.rows, grad.cols], grad.blocks)
    return BlockJacobian(rows=grad.rows, cols=grad.cols, blocks=used, n=grad.n).total()
