"""The mixture's moments by edge integrals (``geometry/_gauss_closed``) against independent references: 30-digit
integrals of the wedge rules, exact products of error functions on rectangles and segments aligned with a
component's axes, and the adaptive rule at ``rtol = 1e-15`` on random cells; and its hand-over to the adaptive rule
where its rounding estimate misses the contract."""

from __future__ import annotations

import math

import mpmath as mp
import numpy as np
import pytest
from scipy.special import erfc

from coverage_ctrl import GaussianMixture, Region, random_points, tessellate
from coverage_ctrl.geometry._gauss_closed import (
    _R2_CUT,
    _SPREAD,
    _SPREAD_ERR,
    CLOSED_FALLBACK,
    CLOSED_OK,
    _inner,
    closed_cell,
    closed_edge,
    mixture_cell,
)
from coverage_ctrl.geometry._mixture_jit import edge_cell, fan_cell, mixture_arrays


def _wedge_reference(direct: bool, h: float, lo: float, hi: float, shift: float) -> list:
    """``int_lo^hi`` of the four wedge integrands (mass; ``u u^T`` second moments) and, direct, of the first
    moment's ``exp(-(s - shift) / 2)`` (else 0), at 30 digits."""
    mp.mp.dps = 30
    nx, ny, ex, ey = 0, -1, 1, 0  # the edge along x, its outward normal -y: u = h n + t e = (t, -h)

    def f(t, which):
        ux, uy = h * nx + t * ex, h * ny + t * ey
        s = ux * ux + uy * uy
        if direct:
            g0 = -mp.exp(-(s - shift) / 2) / s
            g2 = -(s + 2) * mp.exp(-(s - shift) / 2) / (s * s)
        else:
            g0 = -mp.expm1(-s / 2) / s if s else mp.mpf(1) / 2
            g2 = (2 - (s + 2) * mp.exp(-s / 2)) / (s * s) if s else mp.mpf(1) / 4
        return h * (g0, g2 * ux * ux, g2 * ux * uy, g2 * uy * uy)[which]

    cuts = sorted({lo, hi, *(x for x in (0.0, -1.0, 1.0, -3.0, 3.0) if lo < x < hi)})
    out = [mp.quad(lambda t, w=w: f(t, w), cuts) for w in range(4)]
    # the direct form's fifth accumulator: the first moment's edge integrand exp(-(s - shift) / 2)
    return [*out, mp.quad(lambda t: mp.exp(-(h * h + t * t - shift) / 2), cuts) if direct else mp.mpf(0)]


@pytest.mark.parametrize("direct", [False, True])
def test_wedge_rules_meet_30_digit_integrals(direct):
    """The full pieces to 2e-15 (tails: 2e-14); each longer spread within the error it declares (which the rounding
    estimate adds for a component of small share)."""
    rng = np.random.default_rng(7 + direct)
    worst = np.zeros(len(_SPREAD))
    for _ in range(120):
        h = float(rng.choice([0.0, 1e-9, rng.uniform(0, 0.1), rng.uniform(0, 3), rng.uniform(0, 9)]))
        lo = float(rng.uniform(-10, 10))
        hi = lo + float(rng.choice([rng.uniform(0, 0.3), rng.uniform(0, 4), rng.uniform(0, 20)]))
        if direct:  # the direct form is used only on cells at least 2 standard deviations out
            near = 0.0 if lo < 0 < hi else min(abs(lo), abs(hi))
            if h * h + near * near < 4.0:
                h = 2.0 + h
            shift = h * h + (0.0 if lo < 0 < hi else min(lo * lo, hi * hi))
            cut = math.sqrt(max(90.0 + shift - h * h, 0.0))
        else:
            shift, cut = 0.0, math.sqrt(max(_R2_CUT - h * h, 0.0))
        lo, hi = max(lo, -cut), min(hi, cut)
        if hi <= lo:
            continue
        ref = _wedge_reference(direct, h, lo, hi, shift)
        scale = max(float(abs(ref[0])), float(abs(ref[1]) + abs(ref[3])), 1e-300)
        for row, spread in enumerate(_SPREAD):
            acc = np.zeros(5)
            _inner(direct, h, 0.0, -1.0, 1.0, 0.0, lo, hi, shift, spread, acc)
            err = max(float(abs(acc[j] - ref[j])) for j in range(4)) / scale
            worst[row] = max(worst[row], err, float(abs(acc[4] - ref[4])) / max(float(ref[4]), 1e-300))
    # the direct form carries the rounding of exp's argument (about eps s / 2, s up to ~100)
    assert worst[0] < (2e-14 if direct else 2e-15), worst
    assert np.all(worst[1:] <= _SPREAD_ERR[1:]), (worst, _SPREAD_ERR)
    assert worst[-1] > 1e3 * worst[0]  # the spreads are really coarser (the test can tell them apart)


def _mixture_on_axes(rng, k: int, angle: float, base: float, rtol: float) -> GaussianMixture:
    """``k`` components sharing the rotation ``angle`` (so a rectangle on their axes is a product of intervals)."""
    rot = np.array([[math.cos(angle), -math.sin(angle)], [math.sin(angle), math.cos(angle)]])
    sig = rng.uniform(0.05, 0.4, (k, 2))
    covs = np.array([rot @ np.diag(s ** 2) @ rot.T for s in sig])
    return GaussianMixture(rng.uniform(0.0, 1.0, (k, 2)), covs, rng.uniform(0.2, 1.0, k), base=base, rtol=rtol)


def _interval(a: float, b: float) -> tuple[float, float, float]:
    """``int_a^b`` of ``phi1``, ``x phi1`` and ``x^2 phi1`` (the standard normal), tails by erfc."""
    s = 1.0 / math.sqrt(2.0)
    p0 = 0.5 * (erfc(a * s) - erfc(b * s)) if a >= 0 else (0.5 * (erfc(-b * s) - erfc(-a * s)) if b <= 0 else
                                                           1.0 - 0.5 * (erfc(-a * s) + erfc(b * s)))
    pa, pb = math.exp(-a * a / 2) / math.sqrt(2 * math.pi), math.exp(-b * b / 2) / math.sqrt(2 * math.pi)
    return p0, pa - pb, p0 + a * pa - b * pb


def _rectangle_moments(g: GaussianMixture, angle: float, centre, half, z):
    """The exact mass, first moment and second moment about ``z`` of the rectangle ``centre +- half`` (in the
    frame rotated by ``angle``) under ``g``."""
    rot = np.array([[math.cos(angle), -math.sin(angle)], [math.sin(angle), math.cos(angle)]])
    centre, half, z = np.asarray(centre, float), np.asarray(half, float), np.asarray(z, float)
    area = 4 * half[0] * half[1]
    c = rot @ centre - z
    m, s, s2 = g.base * area, g.base * area * c, g.base * area * (c @ c + (half @ half) / 3)
    for mean, cov, w in zip(g.means, g.covs, g.weights, strict=True):
        sd = np.sqrt(np.diag(rot.T @ cov @ rot))  # the component's deviations along the rectangle's axes
        lo, hi = (centre - half - rot.T @ mean) / sd, (centre + half - rot.T @ mean) / sd
        (p0, p1, p2), (q0, q1, q2) = _interval(lo[0], hi[0]), _interval(lo[1], hi[1])
        d = mean - z
        first = rot @ np.array([sd[0] * p1 * q0, sd[1] * p0 * q1])
        m += w * p0 * q0
        s += w * (d * p0 * q0 + first)
        s2 += w * (d @ d * p0 * q0 + 2 * d @ first + sd[0] ** 2 * p2 * q0 + sd[1] ** 2 * p0 * q2)
    return m, s, s2


@pytest.mark.parametrize("base", [0.0, 0.05])
def test_rectangles_on_the_axes_meet_their_exact_moments(base):
    rng = np.random.default_rng(11)
    accepted = 0
    for trial in range(200):
        angle = float(rng.uniform(0, math.pi))
        g = _mixture_on_axes(rng, int(rng.integers(1, 3)), angle, base, 1e-11)
        rot = np.array([[math.cos(angle), -math.sin(angle)], [math.sin(angle), math.cos(angle)]])
        centre = rng.uniform(-0.5, 1.5, 2)
        half = rng.uniform(0.005, 0.5, 2)
        z = rot @ (centre + rng.uniform(-0.9, 0.9, 2) * half)
        corners = np.array([[-1, -1], [1, -1], [1, 1], [-1, 1]]) * half + centre
        poly = corners @ rot.T - z
        m, s, s2 = _rectangle_moments(g, angle, centre, half, z)
        if not m > 1e-280:
            continue
        c = closed_cell(np.ascontiguousarray(poly[:, 0]), np.ascontiguousarray(poly[:, 1]), 4, z[0], z[1],
                        *mixture_arrays(g))
        if c.code != CLOSED_OK:
            continue
        accepted += 1
        reach = float(np.sqrt((poly ** 2).sum(1).max()))
        assert abs(c.mass - m) <= 1e-11 * m, (trial, c, m)
        assert np.hypot(c.sx - s[0], c.sy - s[1]) <= 1e-11 * m * reach, (trial, c, s)
        assert abs(c.s2 - s2) <= 1e-11 * m * reach ** 2, (trial, c, s2)
    assert accepted >= 80, accepted  # the closed form answers most of them (the rest go to the adaptive rule)


def test_segments_on_the_axes_meet_their_exact_line_integrals():
    rng = np.random.default_rng(5)
    for trial in range(100):
        angle = float(rng.uniform(0, math.pi))
        g = _mixture_on_axes(rng, 1, angle, 0.0, 1e-12)
        rot = np.array([[math.cos(angle), -math.sin(angle)], [math.sin(angle), math.cos(angle)]])
        sd = np.sqrt(np.diag(rot.T @ g.covs[0] @ rot))
        (mu_x, mu_y), length = rot.T @ g.means[0], float(rng.uniform(0.01, 1.0))
        y = mu_y + float(rng.uniform(-3, 3)) * sd[1]  # a segment along the first axis, at a height y
        x0 = mu_x + float(rng.uniform(-4, 3)) * sd[0]
        p0, p1 = rot @ np.array([x0, y]), rot @ np.array([x0 + length, y])
        across = g.weights[0] * math.exp(-((y - mu_y) / sd[1]) ** 2 / 2) / (math.sqrt(2 * math.pi) * sd[1])
        mid = x0 + length / 2
        a, b = (x0 - mu_x) / sd[0], (x0 + length - mu_x) / sd[0]
        i0, i1, i2 = _interval(a, b)
        # tau = (x - mid) / length and x = mu_x + sd u: int phi tau^k dx from the interval's moments
        c = (mu_x - mid) / length
        r = sd[0] / length
        exact = np.array([i0, c * i0 + r * i1, c * c * i0 + 2 * c * r * i1 + r * r * i2]) * across
        z = rot @ np.array([mid, y + 0.1])
        got = closed_edge(p0[0] - z[0], p0[1] - z[1], p1[0] - z[0], p1[1] - z[1], z[0], z[1], -np.inf,
                          *mixture_arrays(g))
        if got[3] != CLOSED_OK:
            continue
        assert np.all(np.abs(np.array(got[:3]) - exact) <= 1e-12 * exact[0]), (trial, got, exact)


def _random_cells(seed: int, count: int):
    """Random mixtures (1 to 3 rotated anisotropic components, widths 0.02 to 2, bases 0 to 1) and the cells of
    random agents in the unit square: ``(mixture, px, py, z)``."""
    rng = np.random.default_rng(seed)
    sq = Region.rectangle(0, 0, 1, 1)
    for trial in range(count):
        k = int(rng.integers(1, 4))
        sig = 10 ** rng.uniform(-1.7, 0.3, k)
        covs = []
        for s in sig:
            th = rng.uniform(0, np.pi)
            rot = np.array([[np.cos(th), -np.sin(th)], [np.sin(th), np.cos(th)]])
            covs.append(rot @ np.diag([s * s, (s * rng.uniform(0.1, 1)) ** 2]) @ rot.T)
        means, weights = rng.uniform(-1, 2, (k, 2)), rng.uniform(0.1, 1, k)
        base = float(rng.choice([0.0, 1e-6, 0.01, 1.0]))
        z = random_points(sq, int(rng.integers(1, 25)), seed=seed * 1000 + trial)
        for i, cell in enumerate(tessellate(z, sq).cells):
            xy = np.asarray(cell, dtype=float)
            yield ((means, np.array(covs), weights, base), np.ascontiguousarray(xy[:, 0] - z[i, 0]),
                   np.ascontiguousarray(xy[:, 1] - z[i, 1]), z[i])


@pytest.mark.parametrize("rtol", [1e-10, 1e-12])
def test_accepted_cells_and_edges_meet_the_contract_against_the_adaptive_rule(rtol):
    # found while tuning: Gauss rules of 4 to 8 points on short pieces put cells 157 rtol off, unseen by the
    # rounding estimate (which bounds rounding, not the rule); this comparison caught it
    worst, worst_edge, accepted = 0.0, 0.0, 0
    for (means, covs, weights, base), px, py, z in _random_cells(3, 25):
        fast = mixture_arrays(GaussianMixture(means, covs, weights, base=base, rtol=rtol))
        exact = mixture_arrays(GaussianMixture(means, covs, weights, base=base, rtol=1e-15))
        ref = fan_cell(px, py, len(px), z[0], z[1], *exact)
        got = closed_cell(px, py, len(px), z[0], z[1], *fast)
        if ref.code != 0 or not ref.mass > 1e-300 or got.code != CLOSED_OK:
            continue
        accepted += 1
        reach = float(np.sqrt((px ** 2 + py ** 2).max()))
        worst = max(worst, abs(got.mass - ref.mass) / ref.mass, np.hypot(got.sx - ref.sx, got.sy - ref.sy)
                    / (ref.mass * reach), abs(got.s2 - ref.s2) / (ref.mass * reach ** 2))
        area = 0.5 * abs(float(np.sum(px * np.roll(py, -1) - np.roll(px, -1) * py)))
        floor = math.log(0.1 * ref.mass / area)
        for k in range(len(px)):
            k1 = (k + 1) % len(px)
            e_ref = edge_cell(px[k], py[k], px[k1], py[k1], z[0], z[1], floor, *exact)
            e_got = closed_edge(px[k], py[k], px[k1], py[k1], z[0], z[1], floor, *fast)
            if e_ref[3] != 0 or e_got[3] != CLOSED_OK:
                continue
            scale = max(e_ref[0], math.hypot(px[k1] - px[k], py[k1] - py[k]) * math.exp(floor))
            worst_edge = max(worst_edge, max(abs(e_got[j] - e_ref[j]) for j in range(3)) / scale)
    assert accepted > 100, accepted
    assert worst <= rtol and worst_edge <= rtol, (worst / rtol, worst_edge / rtol)


def test_a_cell_far_in_a_tail_goes_to_the_adaptive_rule():
    # 40 standard deviations out, no base: erfc underflows there, so the closed form declines and mixture_cell is
    # exactly the adaptive rule
    g = GaussianMixture([[0.0, 0.0]], [0.01 * np.eye(2)], [1.0])
    px, py = np.array([-0.05, 0.05, 0.05, -0.05]), np.array([-0.05, -0.05, 0.05, 0.05])
    arrays = mixture_arrays(g)
    assert closed_cell(px, py, 4, 4.0, 0.0, *arrays).code == CLOSED_FALLBACK
    assert mixture_cell(px, py, 4, 4.0, 0.0, *arrays) == fan_cell(px, py, 4, 4.0, 0.0, *arrays)
    # with a base the far component is negligible and left out: the cell is the base's, exactly
    based = mixture_arrays(GaussianMixture([[0.0, 0.0]], [0.01 * np.eye(2)], [1.0], base=0.5))
    c = closed_cell(px, py, 4, 4.0, 0.0, *based)
    assert c.code == CLOSED_OK and c.mass == pytest.approx(0.5 * 0.01, rel=1e-15) and abs(c.sx) < 1e-18


@pytest.mark.parametrize("half, fallback", [(0.05, True), (0.3, False)])
def test_a_small_cell_off_the_mean_goes_to_the_adaptive_rule(half, fallback):
    # the second moment about the agent is a difference of moments about the mean, which cancel by about
    # (distance from the mean / cell size)^2: at rtol 1e-10 the estimate cannot promise it for a cell of 0.1
    # standard deviations 1.6 from the mean, and can for one of 0.6; either way mixture_cell meets the adaptive rule
    px, py = np.array([-half, half, half, -half]), np.array([-half, -half, half, half])
    arrays = mixture_arrays(GaussianMixture([[0.0, 0.0]], [np.eye(2)], [1.0], rtol=1e-10))
    got = closed_cell(px, py, 4, 1.5, 0.5, *arrays)
    assert (got.code == CLOSED_FALLBACK) is fallback
    ref = fan_cell(px, py, 4, 1.5, 0.5, *mixture_arrays(GaussianMixture([[0.0, 0.0]], [np.eye(2)], [1.0], rtol=1e-15)))
    used = mixture_cell(px, py, 4, 1.5, 0.5, *arrays)
    assert abs(used.mass - ref.mass) <= 1e-10 * ref.mass and abs(used.s2 - ref.s2) <= 1e-10 * ref.mass * 2 * half ** 2


# ---- found by an attack on the closed forms (each a silent wrong answer or a refusal of valid input before) ----

@pytest.mark.parametrize("small", [1e-11, 1e-13, 1e-15, 1e-17])
def test_a_rotated_covariance_of_huge_condition_keeps_its_mass(small):
    # np.linalg.inv / det and sqrt(c - b^2 / a) lost cond eps: eigenvalues 1e-3 and 1e-17 rotated by 1 rad gave a
    # mass of 0.995877 for a cell holding the whole Gaussian
    rot = np.array([[math.cos(1.0), -math.sin(1.0)], [math.sin(1.0), math.cos(1.0)]])
    cov = rot @ np.diag([1e-3, small]) @ rot.T
    g = GaussianMixture([[0.5, 0.5]], [0.5 * (cov + cov.T)], [1.0])
    t = tessellate([(0.3, 0.4)], Region.rectangle(0, 0, 1, 1), g)
    assert t.engine == "clip" and abs(t.mass[0] - 1) <= 1e-12


def test_covariances_at_the_ends_of_the_floats_are_exact_or_refused():
    sq = Region.rectangle(0, 0, 1, 1)
    # a determinant that overflowed made the component padding (it vanished): now its log is kept
    big = GaussianMixture([[0.5, 0.5]], [np.diag([1e300, 1e10])], [1e170], base=1.0)
    expected = 1e170 / (2 * math.pi * 1e155) + 1.0  # the flat peak times the unit area, and the base
    assert tessellate([(0.3, 0.4)], sq, big).mass[0] == pytest.approx(expected, rel=1e-9)
    # subnormal determinants put masses 8e-3 off
    for cov in (np.diag([1.37e-161, 1.1e-161]), np.diag([1.1e-160, 1.3e-160])):
        g = GaussianMixture([[0.5, 0.5]], [cov], [1.0], base=1.0)
        assert abs(tessellate([(0.3, 0.4)], sq, g).mass[0] - 2.0) <= 1e-12
    with pytest.raises(ValueError, match=r"covs\[0\]'s inverse or eigenvalues are not finite"):
        GaussianMixture([[0.5, 0.5]], [np.diag([1e-2, 1.234e-309])], [1.0])
    # an asymmetry far above the matrix's scale passed np.allclose's absolute 1e-8
    with pytest.raises(ValueError, match="covs must be symmetric"):
        GaussianMixture([[0.5, 0.5]], [[[1e-10, 9e-9], [0.0, 1e-10]]], [1.0], base=1e-3)


def test_centroid_rate_takes_the_clip_kernels_tessellation_at_a_loose_rtol():
    # the masses were checked against the adaptive rule's to 1e-8, whatever rtol: simulate raised at rtol 1e-2
    import dataclasses

    from coverage_ctrl import TVDCentralised, scenarios, simulate

    s0 = scenarios.splitting_mixture()
    s = dataclasses.replace(s0, density=dataclasses.replace(s0.density, rtol=1e-2))
    res = simulate(s, TVDCentralised(kappa=2.0), duration=1.0)
    assert res.status.code.value == "completed"
