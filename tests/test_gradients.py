"""Analytic derivatives against finite differences (issue 2).

Tolerance: relative error ``max |analytic - fd| / max |fd|`` <= 1e-6.

* Uniform density: the analytic values are exact, so only the fourth-order stencil's
  truncation (``(h / l)^4``) and rounding (``eps |f| / h |f'|``) remain: measured
  <= 1e-9 over the whole grid below.
* Gaussian mixtures: the analytic formulas differentiate the exact integrals while
  the finite differences differentiate the quadrature, so they differ by the
  derivative of the quadrature error, about ``E / l`` for a quadrature error ``E``
  and cell size ``l``. With the mixtures used here (``degree=12, refine=1``) ``E`` is
  below 1e-11 and the measured agreement is <= 2e-10, so the same 1e-6 bound holds
  with a wide margin; ``test_quadrature_density_agreement_is_limited_by_the_rule``
  shows the error growing when the rule is made coarse.
"""

import numpy as np
import pytest

from coverage_ctrl import (
    GaussianMixture,
    blf_gradient,
    blf_values,
    centroid_jacobian,
    coverage_cost,
    coverage_cost_gradient,
    tessellate,
)
from coverage_ctrl.analysis import checks

from _helpers import REGIONS, agents, density_for, make_region

TOL = 1e-6
GRID = [(name, kind, n) for name in sorted(REGIONS) for kind in ("uniform", "gmm") for n in (2, 5, 12, 30)]


@pytest.fixture(scope="module")
def fd_cache():
    return {}


def _case(name, kind, n, cache):
    key = (name, kind, n)
    if key not in cache:
        region = make_region(name)
        density = density_for(kind, region)
        z = agents(region, n, seed=n)
        cache[key] = dict(
            region=region, density=density, z=z, t=tessellate(z, region, density),
            fd_C=checks.fd_centroid_jacobian(z, region, density),
            fd_H=checks.fd_cost_gradient(z, region, density),
            fd_V=checks.fd_blf_gradient(z, region, density),
        )
    return cache[key]


@pytest.mark.parametrize(("name", "kind", "n"), GRID)
def test_centroid_jacobian_matches_finite_differences(name, kind, n, fd_cache):
    c = _case(name, kind, n, fd_cache)
    res = checks.compare(centroid_jacobian(c["t"]).to_dense(), c["fd_C"])
    assert res.error <= TOL, res


@pytest.mark.parametrize(("name", "kind", "n"), GRID)
def test_cost_gradient_matches_finite_differences(name, kind, n, fd_cache):
    c = _case(name, kind, n, fd_cache)
    res = checks.compare(coverage_cost_gradient(c["t"]), c["fd_H"])
    assert res.error <= TOL, res


@pytest.mark.parametrize(("name", "kind", "n"), GRID)
def test_blf_gradient_matches_finite_differences(name, kind, n, fd_cache):
    c = _case(name, kind, n, fd_cache)
    res = checks.compare(blf_gradient(c["t"]).to_dense(), c["fd_V"])
    assert res.error <= TOL, res


@pytest.mark.parametrize(("name", "kind", "n"), GRID)
def test_printed_appendix_gradient_fails_the_same_check(name, kind, n, fd_cache):
    # Negative control: the measured errors are in reports/ledger/appendix.csv (the docs' appendix table).
    c = _case(name, kind, n, fd_cache)
    res = checks.compare(blf_gradient(c["t"], variant="printed").to_dense(), c["fd_V"])
    assert res.error > 0.1, res


def test_quadrature_density_agreement_is_limited_by_the_rule():
    region = make_region("pentagon")
    z = agents(region, 6, seed=3)
    base = density_for("gmm", region)
    errors = []
    for degree, refine in ((2, 0), (4, 0), (12, 1)):
        d = GaussianMixture(base.means, base.covs / 9, base.weights, base=base.base,
                            degree=degree, refine=refine)
        fd = checks.fd_centroid_jacobian(z, region, d)
        errors.append(checks.compare(centroid_jacobian(tessellate(z, region, d)).to_dense(), fd).error)
    assert errors[0] > 10 * errors[2] and errors[1] > errors[2], errors
    assert errors[2] <= TOL, errors


def test_total_is_the_column_sum_of_the_dense_gradient(region):
    t = tessellate(agents(region, 20, seed=4), region)
    g = blf_gradient(t)
    dense = g.to_dense()
    assert np.allclose(g.total(), dense.sum(axis=0), rtol=1e-13, atol=0)
    # and only self and neighbour blocks are non-zero
    mask = np.eye(t.n, dtype=bool)
    mask[t.neighbors[:, 0], t.neighbors[:, 1]] = mask[t.neighbors[:, 1], t.neighbors[:, 0]] = True
    assert np.all(dense[~mask] == 0)
    J = centroid_jacobian(t).to_dense()
    assert np.all(J[~mask] == 0)


def test_blf_values_follow_eq_10(region):
    t = tessellate(agents(region, 8, seed=5), region)
    V = blf_values(t, region)
    for k in range(t.n):
        e2 = float(np.sum((t.points[k] - t.centroid[k]) ** 2))
        expected = sum(0.5 * e2 / (bj - aj @ t.points[k]) for aj, bj in zip(region.A, region.b, strict=True))
        assert V[k] == pytest.approx(expected, rel=1e-13)
    assert np.all(V >= 0)


def test_blf_is_zero_at_a_cvt_and_grows_near_the_boundary():
    from coverage_ctrl import Region

    sq = Region.rectangle(0, 0, 2, 1)
    cvt = tessellate([(0.5, 0.5), (1.5, 0.5)], sq)
    assert np.allclose(blf_values(cvt), 0.0)
    near = [blf_values(tessellate([(0.5, 0.5), (1.5, 1.0 - eps)], sq)).sum() for eps in (1e-1, 1e-3, 1e-6)]
    assert near[0] < near[1] < near[2] and near[2] > 1e4 * near[0]


def test_blf_needs_agents_strictly_inside_the_barrier_region():
    from coverage_ctrl import AgentError, Region

    t = tessellate([(0.5, 0.5), (1.5, 0.5)], Region.rectangle(0, 0, 2, 1))
    smaller = Region.rectangle(0, 0, 1, 1)
    with pytest.raises(AgentError, match=r"for the BLF, agents must lie strictly inside.*agent 1 at \(1\.5, 0\.5\) has slack"):
        blf_values(t, smaller)
    with pytest.raises(ValueError, match="variant"):
        blf_gradient(t, variant="typo")


def test_cost_is_consistent_with_its_gradient_along_a_path(region):
    # integrate dH along a straight path and compare with H(end) - H(start). The path is built so
    # that the tessellation applies all along it (never skipped, never caught): the end state is the
    # start shrunk by LAM towards the agents' mean plus a jitter eta with
    # abs(eta_k) <= 0.45 LAM min(sep, slack), sep the smallest distance between two agents and slack
    # the smallest slack of an agent. Along z(s) = z0 + s (z1 - z0) two agents stay at least
    # (1 - s (1 - LAM)) sep - 2 s max abs(eta) >= 0.1 LAM sep apart (linear in s: its ends bound it),
    # and every point is a convex combination of z0 and z1, whose slack is at least
    # LAM slack - max abs(eta) > 0 (slack is affine with unit normals): inside the convex region.
    lam = 0.25  # far enough that the partition's neighbour pairs change on the way, in every region
    z0 = agents(region, 7, seed=6)
    sep = min(np.linalg.norm(z0[i] - z0[j]) for i in range(7) for j in range(i))
    slack = float(region.slack(z0).min())
    eta = np.random.default_rng(7).uniform(-1.0, 1.0, z0.shape)
    eta *= 0.45 * lam * min(sep, slack) / np.linalg.norm(eta, axis=1).max()
    z1 = z0.mean(axis=0) + lam * (z0 - z0.mean(axis=0)) + eta
    assert sep > 0 and slack > 0 and region.contains(z1).all()
    ts = np.linspace(0, 1, 1601)  # trapezoid error: 6e-4 at 401 points, 5e-6 at 1601 (thin_skewed)
    path = [tessellate(z0 + s * (z1 - z0), region) for s in ts]
    assert len({frozenset(map(tuple, t.neighbors.tolist())) for t in path}) > 1  # edges appear or vanish on the way
    dH = [np.sum(coverage_cost_gradient(t) * (z1 - z0)) for t in path]
    integral = np.trapezoid(dH, ts)
    assert integral == pytest.approx(coverage_cost(path[-1]) - coverage_cost(path[0]), rel=1e-4)


def test_the_appendix_table_is_generated_from_this_grid(fd_cache):
    """The docs' appendix table = reports/ledger/appendix.csv = what this grid measures now."""
    import sys
    from pathlib import Path

    import pandas as pd

    from coverage_ctrl.paper.ledger import appendix_errors, appendix_table

    root = Path(__file__).resolve().parents[1]
    sys.path.insert(0, str(root / "benchmarks"))
    from doc_blocks import block

    stored = pd.read_csv(root / "reports" / "ledger" / "appendix.csv")
    assert block("appendix-table") == appendix_table(stored)
    for (name, kind, n), rows in stored.groupby(["region", "density", "n"]):
        c = _case(name, kind, int(n), fd_cache)
        fresh = appendix_errors(c["t"], c["fd_V"])
        for row in rows.itertuples():
            # the printed variants are O(1) and reproduce to rounding; the corrected one is FD noise
            assert fresh[row.variant] == pytest.approx(row.error, rel=1e-6, abs=1e-11), (name, kind, n, row.variant)
    printed = stored[stored.variant == "all three: the printed appendix"].error
    corrected = stored[stored.variant == "none: the corrected derivative"].error
    assert printed.min() > 0.1 and corrected.max() < TOL  # the negative control fails, the derivation holds
