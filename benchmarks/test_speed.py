"""Speed suites: every stage of a control step, for N from 3 to 10 000, uniform and
Gaussian-mixture densities, against two references measured in the same run:
``scipy.spatial.Delaunay`` on the same points, and a straightforward shapely
implementation (cells and centroids from ``shapely.voronoi_polygons`` clipped to the
region, all shapely-vectorised).

Every case records ``extra_info`` (case, region, density, n) for ``benchmarks/run.py``.
"""

from __future__ import annotations

import numpy as np
import pytest
import shapely
from scipy.spatial import Delaunay

from coverage_ctrl import (
    BLFController,
    GaussianMixture,
    Observation,
    Region,
    Scenario,
    Uniform,
    blf_gradient,
    centroid_jacobian,
    random_points,
    simulate,
    simulate_batch,
    tessellate,
    unicycle_step,
    virtual_centers,
)
from coverage_ctrl.control.dynamics import poses_from_centers
from coverage_ctrl.geometry.cellclip import clip_cells
from coverage_ctrl.simulation import scenarios

REGIONS = {
    "square": Region.rectangle(0.0, 0.0, 1.0, 1.0),
    "pentagon": Region.from_vertices([(0, 0), (300, 0), (800, 300), (300, 600), (0, 300)]),
}
SIZES = [3, 10, 100, 1000, 10000]


def _density(kind: str, region: Region):
    """``uniform``; ``gmm``: two bumps of a fifth and a quarter of the region's span, at the default
    (adaptive, ``rtol=1e-10``) quadrature; ``gmm-fixed``: the same at the former default rule
    (degree 10 refined once, 144 nodes per fan triangle)."""
    if kind == "uniform":
        return Uniform()
    lo, hi = region.vertices.min(0), region.vertices.max(0)
    span = hi - lo
    means = np.array([lo + 0.3 * span, lo + 0.7 * span])
    covs = np.array([np.diag((0.2 * span) ** 2), np.diag((0.25 * span) ** 2)])
    fixed = {"degree": 10, "refine": 1} if kind == "gmm-fixed" else {}
    return GaussianMixture(means, covs, [1.0, 0.5], base=0.1 / region.area, **fixed)


def _points(region: str, n: int) -> np.ndarray:
    return random_points(REGIONS[region], n, seed=n, margin=1e-4 * REGIONS[region].diameter)


def _tag(benchmark, case: str, region: str, n: int, density: str = "uniform") -> None:
    benchmark.group = f"{region} {density} n={n}"
    benchmark.extra_info.update(case=case, region=region, n=n, density=density)


def shapely_cells_and_centroids(z: np.ndarray, region: Region):
    """The straightforward reference: shapely Voronoi polygons, clipped, areas and centroids."""
    poly = region.to_shapely()
    if len(z) == 1:
        cells = np.array([poly])
    else:
        cells = np.asarray(shapely.voronoi_polygons(shapely.MultiPoint(z), extend_to=poly, ordered=True).geoms)
        cells = shapely.intersection(cells, poly)
    return shapely.area(cells), shapely.get_coordinates(shapely.centroid(cells))


def gradient_pipeline(z: np.ndarray, region: Region, density=None) -> np.ndarray:
    """What a controller needs each step: cells, centroid Jacobian, BLF gradient sums (the numpy path on the public
    tessellation)."""
    t = tessellate(z, region, density)
    return blf_gradient(t, jacobian=centroid_jacobian(t)).total()


def clip_pipeline(z: np.ndarray, region: Region) -> np.ndarray:
    """The same from the clip kernel (the batch engine's path, uniform densities): cells, centroid Jacobian
    (dense up to ``CLIP_MAX_AGENTS`` agents, blocks from a grid above) and ``g``, checked, from the caller's
    points (validation included)."""
    return clip_cells(z, region).g[0]


def _state(region: Region, n: int):
    z = _points(next(k for k, v in REGIONS.items() if v is region), n)
    v = np.full(n, 0.01 * region.diameter)
    w0 = np.full(n, 0.5)
    pose = poses_from_centers(z, np.linspace(-3, 3, n), v, w0)
    return pose, v, w0, np.full(n, 1.0)


def control_step(pose, v, w0, w_max, region, density, ctl) -> np.ndarray:
    """One controller evaluation from a pose: tessellate, gradient, eq. (11)."""
    z = virtual_centers(pose, v, w0)
    obs = Observation(0.0, pose, z, v, w0, w_max, region, tessellate(z, region, density))
    return ctl.inputs(obs)


def simulation_step(pose, v, w0, w_max, region, density, ctl) -> np.ndarray:
    """One full simulation step: the control step and the exact arc."""
    return unicycle_step(pose, v, control_step(pose, v, w0, w_max, region, density, ctl), 0.01)


@pytest.mark.parametrize("n", SIZES)
@pytest.mark.parametrize("region", sorted(REGIONS))
def test_delaunay(benchmark, region, n):
    z = _points(region, n)
    _tag(benchmark, "delaunay", region, n)
    tri = benchmark(Delaunay, z)
    assert tri.simplices.shape[1] == 3


@pytest.mark.parametrize("n", SIZES)
@pytest.mark.parametrize("region", sorted(REGIONS))
def test_shapely_reference(benchmark, region, n):
    z = _points(region, n)
    _tag(benchmark, "shapely", region, n)
    area, cent = benchmark(shapely_cells_and_centroids, z, REGIONS[region])
    ours = tessellate(z, REGIONS[region])
    assert np.allclose(area, ours.mass, rtol=1e-9) and np.allclose(cent, ours.centroid, atol=1e-9 * 800)


@pytest.mark.parametrize("density", ["uniform", "gmm", "gmm-fixed"])
@pytest.mark.parametrize("n", SIZES)
@pytest.mark.parametrize("region", sorted(REGIONS))
def test_tessellate(benchmark, region, n, density):
    """``ratio_to_tessellate`` of the ``gmm`` rows is the mixture / uniform cost (issue 12: <= 5 at N = 1000);
    the former default rule (``gmm-fixed``, ~40x) is measured up to N = 1000 only (8 s a call at 10 000)."""
    if density == "gmm-fixed" and n > 1000:
        pytest.skip("the former default rule at N > 1000 takes seconds per call")
    z, reg = _points(region, n), REGIONS[region]
    d = _density(density, reg)
    _tag(benchmark, "tessellate", region, n, density)
    t = benchmark(tessellate, z, reg, d)
    assert np.all(t.mass > 0)


@pytest.mark.parametrize("n", SIZES)
@pytest.mark.parametrize("region", sorted(REGIONS))
def test_tessellate_reference(benchmark, region, n):
    """The reference partition (``tessellate(..., engine="reference")``), uniform: what the consistency check is
    part of, and what the public default (the clip kernel) falls back to."""
    z, reg = _points(region, n), REGIONS[region]
    _tag(benchmark, "tessellate_reference", region, n)
    t = benchmark(tessellate, z, reg, engine="reference")
    assert t.engine == "reference" and np.all(t.mass > 0)


@pytest.mark.parametrize("n", SIZES)
@pytest.mark.parametrize("region", sorted(REGIONS))
def test_consistency_check(benchmark, region, n):
    """The always-on invariants at the end of the reference partition, alone (``ratio_to_tessellate`` in
    speed.csv, against ``tessellate_reference``): ``inconsistent`` and the boundary-piece owners' ``misowned``."""
    from coverage_ctrl.geometry._consistency import inconsistent, misowned
    from coverage_ctrl.geometry.tessellation import _boundary_pieces, _fan_integrals, _voronoi_edges

    z, reg = _points(region, n), REGIONS[region]
    t = tessellate(z, reg, engine="reference")
    seg = np.asarray(t.segment) - z[t.segment_cell][:, None, :]  # relative to each segment's agent
    mass, first, _, cross, p, q = _fan_integrals(z, t.segment_cell, seg, Uniform(), n)
    zl = z - reg.local_frame.origin
    edges = _voronoi_edges(z, zl, reg)
    owner, _, groups = _boundary_pieces(z, zl, reg, edges)

    def check():
        bad, reason = inconsistent(t.segment_cell, seg, cross, p, q, first / mass[:, None], t.neighbors, reg, n)
        return (bad, reason) if bad.size else misowned(owner, groups, edges, reg, n)

    _tag(benchmark, "consistency_check", region, n)
    bad, reason = benchmark(check)
    assert bad.size == 0, reason


@pytest.mark.parametrize("density", ["uniform", "gmm"])
@pytest.mark.parametrize("n", SIZES)
@pytest.mark.parametrize("region", sorted(REGIONS))
def test_centroid_jacobian(benchmark, region, n, density):
    reg = REGIONS[region]
    t = tessellate(_points(region, n), reg, _density(density, reg))
    _tag(benchmark, "centroid_jacobian", region, n, density)
    j = benchmark(centroid_jacobian, t)
    assert j.blocks.shape[1:] == (2, 2)


@pytest.mark.parametrize("n", SIZES)
@pytest.mark.parametrize("region", sorted(REGIONS))
def test_blf_gradient(benchmark, region, n):
    reg = REGIONS[region]
    t = tessellate(_points(region, n), reg)
    jac = centroid_jacobian(t)
    _tag(benchmark, "blf_gradient", region, n)
    g = benchmark(lambda: blf_gradient(t, jacobian=jac).total())
    assert g.shape == (n, 2)


@pytest.mark.parametrize("density", ["uniform", "gmm"])
@pytest.mark.parametrize("n", SIZES)
@pytest.mark.parametrize("region", sorted(REGIONS))
def test_gradient_pipeline(benchmark, region, n, density):
    reg = REGIONS[region]
    z = _points(region, n)
    _tag(benchmark, "tessellate+jacobian+blf_gradient", region, n, density)
    g = benchmark(gradient_pipeline, z, reg, _density(density, reg))
    assert g.shape == (n, 2) and np.all(np.isfinite(g))


@pytest.mark.parametrize("n", SIZES)
@pytest.mark.parametrize("region", sorted(REGIONS))
def test_clip_pipeline(benchmark, region, n):
    reg = REGIONS[region]
    z = _points(region, n)
    _tag(benchmark, "clip_cells", region, n)
    g = benchmark(clip_pipeline, z, reg)
    assert g.shape == (n, 2) and np.all(np.isfinite(g))


@pytest.mark.parametrize("case", ["controller_step", "simulation_step"])
@pytest.mark.parametrize("n", SIZES)
@pytest.mark.parametrize("region", sorted(REGIONS))
def test_steps(benchmark, region, n, case):
    reg = REGIONS[region]
    pose, v, w0, w_max = _state(reg, n)
    fn = control_step if case == "controller_step" else simulation_step
    _tag(benchmark, case, region, n)
    out = benchmark(fn, pose, v, w0, w_max, reg, Uniform(), BLFController())
    assert out.shape[0] == n


#: Steps per timed call of the closed-loop cases (the table reports seconds per step).
LOOP_STEPS = 200


def _loop_scenario(region: str, n: int) -> Scenario:
    reg = REGIONS[region]
    pose, v, w0, w_max = _state(reg, n)
    return Scenario(reg, pose, v=v, omega0=w0, w_max=w_max, name=f"{region}-{n}")


@pytest.mark.parametrize("engine", ["batch", "reference"])
@pytest.mark.parametrize("n", [3, 10, 64, 1000])
@pytest.mark.parametrize("region", sorted(REGIONS))
def test_closed_loop(benchmark, region, n, engine):
    """A whole closed-loop step of ``simulate`` (cells, Jacobian, gradient, inputs, exact step, recording),
    per step of a 200-step run of the paper's controller (20 steps at 1 000 agents): the batch engine (a
    batch of one) and the reference loop."""
    s = _loop_scenario(region, n)
    dt = 0.01
    steps = LOOP_STEPS if n <= 100 else LOOP_STEPS // 10
    _tag(benchmark, f"closed_loop_{engine}", region, n)
    benchmark.extra_info["per"] = steps
    res = benchmark(simulate, s, BLFController(), dt=dt, duration=steps * dt, engine=engine)
    assert res.engine == engine and res.ok and len(res.t) == steps + 1


#: The ensemble case: this many runs of the authors' six-agent scenario, this many steps each (short runs, where
#: each run's set-up and result cost most), and the long runs' steps.
ENSEMBLE_RUNS, ENSEMBLE_STEPS, ENSEMBLE_LONG = 1000, 20, 200


@pytest.mark.parametrize("case", ["batch", "batch_long", "reference"])
def test_ensemble(benchmark, case):
    """Agent-steps of ``simulate_batch`` over 1 000 seeds of ``sim6`` (6 agents), runs of 20 steps and of 200
    (the reference loop on 20 runs of 20 steps, which is enough for its rate), in seconds per agent-step."""
    engine = "reference" if case == "reference" else "batch"
    runs = [scenarios.sim6(seed=s) for s in range(ENSEMBLE_RUNS if engine == "batch" else 20)]
    steps = ENSEMBLE_LONG if case == "batch_long" else ENSEMBLE_STEPS
    dt = 0.05
    _tag(benchmark, f"ensemble_{case}", "sim6", 6)
    benchmark.extra_info["per"] = len(runs) * 6 * steps
    out = benchmark.pedantic(simulate_batch, args=(runs, BLFController()),
                             kwargs=dict(dt=dt, duration=steps * dt, engine=engine),
                             rounds=3 if engine == "batch" else 2, warmup_rounds=1)
    assert all(r.engine == engine and r.ok and len(r.t) == steps + 1 for r in out)
