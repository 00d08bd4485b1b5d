"""The adaptive quadrature of a GaussianMixture (issue 12): its accuracy contract against high-order and
analytic references, for broad to narrow Gaussians and mixtures, against the former default
(``degree=10, refine=1``), a negative control with a broken rule choice, the fixed mode kept bit for bit,
and the centroid Jacobian against finite differences."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from coverage_ctrl import FunctionDensity, GaussianMixture, Region, centroid_jacobian, random_points, tessellate
from coverage_ctrl.analysis import checks
from coverage_ctrl.geometry import density as density_module
from coverage_ctrl.geometry.quadrature import gaussian_rule_points, triangle_rule

SQ = Region.rectangle(0.0, 0.0, 1.0, 1.0)
RTOL = 1e-10  # the default
FLOOR = 1e-12  # below this, errors are rounding noise, on the old default as on the new
#: The clip kernel's edge integrals (geometry/_gauss_closed) round more where cells are small against a Gaussian
#: and far from its mean (moments about the mean cancel): measured 1.6e-12 in the second moment of broad_10's
#: cells, 0.016 standard deviations wide. Their rounding estimate keeps it below a quarter of rtol, or hands the
#: cell to the adaptive rule; that is their floor.
FLOOR_AUTO = RTOL / 4


@pytest.fixture(params=["auto", "reference"])
def engine(request) -> str:
    """The accuracy tests run on both partitions: the compiled quadrature on clipped cells (``auto``, checked to
    have run) and the numpy one of the reference."""
    return request.param


def _tess(z, region, density, engine: str):
    t = tessellate(z, region, density, engine=engine)
    assert t.engine == ("clip" if engine == "auto" else "reference")
    return t


def _iso(s: float) -> np.ndarray:
    return s**2 * np.eye(2)


def _rot(s1: float, s2: float, angle: float) -> np.ndarray:
    c, s = np.cos(angle), np.sin(angle)
    r = np.array([[c, -s], [s, c]])
    return r @ np.diag([s1**2, s2**2]) @ r.T


#: name -> components (mean, cov, weight); widths 10 to 1e-2 of the unit square (1e-3: analytic cases below)
MIXTURES = {
    "broad_10": [((0.3, 0.6), _iso(10.0), 1.0)],
    "unit_1": [((0.3, 0.6), _iso(1.0), 1.0)],
    "medium_0.1": [((0.3, 0.6), _iso(0.1), 1.0)],
    "narrow_0.03": [((0.3, 0.6), _iso(0.03), 1.0)],
    "narrow_0.01": [((0.3, 0.6), _iso(0.01), 1.0)],
    "three_components": [((0.3, 0.6), _iso(0.3), 1.0), ((0.7, 0.3), _iso(0.03), 0.5),
                         ((0.5, 0.5), _rot(0.1, 0.01, 0.6), 0.3)],
}


def _mixture(spec, base: float = 0.1, **kw) -> GaussianMixture:
    means, covs, weights = zip(*spec, strict=True)
    return GaussianMixture(np.array(means), np.array(covs), np.array(weights), base=base, **kw)


def _errors(t, ref) -> np.ndarray:
    """Worst cell's mass (relative), centroid (over the cell's size sqrt(area)) and second moment about
    the agent (over M size^2) against a reference with the same cells."""
    size = np.sqrt(tessellate(t.points, t.region).mass)
    return np.array([np.max(np.abs(t.mass / ref.mass - 1)),
                     np.max(np.hypot(*(t.centroid - ref.centroid).T) / size),
                     np.max(np.abs(t.cost - ref.cost) / (ref.mass * size**2))])


def _reference(spec, z) -> GaussianMixture:
    """Degree 40 (21 x 21 points) on 4**r sub-triangles, r such that a sub-triangle is at most ~2 widths."""
    sigma = min(np.sqrt(np.linalg.eigvalsh(c)[0]) for _, c, _ in spec)
    refine = 3 if sigma >= 0.05 else (5 if len(z) <= 4 else 4)
    return _mixture(spec, degree=40, refine=refine)


# Measured (errors: mass, centroid, second moment; new default / former default):
#   broad_10 N=40: 3e-16 3e-15 1.3e-13 / 2e-16 3e-15 2e-15;  unit_1 N=4: 4e-16 2e-15 1.4e-14 / 2e-16 1e-15 9e-16
#   medium_0.1 N=4: 2e-16 3e-15 1e-15 / 3.9e-7 6.3e-8 3.8e-8;  narrow_0.01 N=4: 9e-16 1e-14 2e-15 / 0.14 0.015 0.054
#   three_components N=4: 0 8e-15 3e-15 / 9.7e-3 3.7e-3 1.8e-3
CASES = [("broad_10", 40), ("unit_1", 4), ("medium_0.1", 40), ("narrow_0.03", 4), ("narrow_0.01", 4),
         ("three_components", 4)]


@pytest.mark.parametrize(("name", "n"), CASES)
def test_adaptive_default_meets_its_tolerance_and_beats_the_former_default(name, n, engine):
    spec = MIXTURES[name]
    z = random_points(SQ, n, seed=n + 1, margin=1e-3)
    ref = tessellate(z, SQ, _reference(spec, z))
    new = _errors(_tess(z, SQ, _mixture(spec), engine), ref)
    old = _errors(tessellate(z, SQ, _mixture(spec, degree=10, refine=1)), ref)
    assert np.all(new <= RTOL), (new, old)
    assert np.all(new <= np.maximum(old, FLOOR if engine == "reference" else FLOOR_AUTO)), (new, old)


def _narrow_cases():
    """Gaussians of width 1e-3 with an exact answer: (agents, mean, expected Gaussian mass per cell)."""
    c = np.array([0.5, 0.5])
    ang = np.radians([90.0, 210.0, 330.0])
    tri = c + 0.2 * np.column_stack([np.cos(ang), np.sin(ang)])  # a Voronoi vertex at c, three 120 deg cells
    return {
        "inside_a_cell": (np.array([[0.3, 0.4], [0.7, 0.6]]), np.array([0.32, 0.41]), [1.0, 0.0]),
        "on_a_shared_edge": (np.array([[0.25, 0.5], [0.75, 0.5]]), np.array([0.5, 0.37]), [0.5, 0.5]),
        "on_the_region_wall": (np.array([[0.3, 0.5], [0.7, 0.5]]), np.array([0.2, 0.0]), [0.5, 0.0]),
        "on_a_cell_vertex": (tri, c, [1 / 3, 1 / 3, 1 / 3]),
    }


@pytest.mark.parametrize("case", sorted(_narrow_cases()))
def test_gaussian_much_narrower_than_the_cells_against_exact_masses(case, engine):
    """Width 1e-3 of the region, cells 500 times larger: each cell's mass is the base's exact polygon mass
    plus the Gaussian's share (1, 1/2 across an edge or a wall, 1/3 at a vertex of three 120 degree cells)."""
    z, mean, share = _narrow_cases()[case]
    base = 0.1
    d = GaussianMixture([mean], [_iso(1e-3)], [1.0], base=base)
    t = _tess(z, SQ, d, engine)
    exact = base * tessellate(z, SQ).mass + np.array(share)
    assert np.max(np.abs(t.mass / exact - 1)) <= RTOL
    old = tessellate(z, SQ, replace(d, degree=10, refine=1))
    assert np.max(np.abs(old.mass / exact - 1)) > 1e-3  # the former default is far off here


def test_gaussian_inside_a_cell_has_exact_moments(engine):
    """All three moments are exact for a Gaussian of width 1e-3 well inside a cell (its tail beyond the
    cell's edges is below exp(-100))."""
    z, mean, _ = _narrow_cases()["inside_a_cell"]
    base, cov = 0.1, _rot(2e-3, 1e-3, 0.4)
    t = _tess(z, SQ, GaussianMixture([mean], [cov], [1.0], base=base), engine)
    u = tessellate(z, SQ)  # exact polygon moments of the base
    mass = base * u.mass + [1.0, 0.0]
    first = base * u.mass[:, None] * u.centroid + np.array([mean, [0.0, 0.0]])
    second = base * u.cost + np.array([np.sum((mean - z[0]) ** 2) + np.trace(cov), 0.0])
    size = np.sqrt(u.mass)
    assert np.max(np.abs(t.mass / mass - 1)) <= RTOL
    assert np.max(np.hypot(*(t.centroid - first / mass[:, None]).T) / size) <= RTOL
    assert np.max(np.abs(t.cost - second) / (mass * size**2)) <= RTOL


def test_a_broken_rule_choice_fails_the_accuracy_check(monkeypatch):
    """Negative control: with the bound replaced by 'two points always' (no split, degree 3), the check
    above fails by orders of magnitude (measured 0.14 in mass for the narrow case)."""
    monkeypatch.setattr(density_module, "gaussian_rule_points",
                        lambda tau, delta, log_tol: np.full(np.broadcast(tau, delta, log_tol).shape, 2))
    spec = MIXTURES["narrow_0.01"]
    z = random_points(SQ, 4, seed=5, margin=1e-3)
    ref = tessellate(z, SQ, _reference(spec, z))
    new = _errors(tessellate(z, SQ, _mixture(spec), engine="reference"), ref)  # the numpy rule's choice
    assert np.all(new > 1e3 * RTOL), new


def test_the_bound_asks_for_enough_points_on_random_triangles():
    """gaussian_rule_points on random triangles (sizes 0.03 to 16 widths, centres up to 6 widths from the
    mean), tolerances 1e-8, 1e-10, 1e-12: never fewer points than the measured need (the docstring's
    649 cases), and on average fewer than twice as many."""
    bref, wref = triangle_rule(40, 4)
    rng = np.random.default_rng(0)

    def moments(v, mu, b, w):
        pts = b @ v
        f = np.exp(-0.5 * ((pts - mu) ** 2).sum(1))
        rel = pts - v[0]
        return np.array([w @ f, w @ (f * rel[:, 0]), w @ (f * rel[:, 1]), w @ (f * (rel**2).sum(1))])

    cases = over = 0
    for _ in range(300):
        h = 10 ** rng.uniform(-1.5, 1.2)
        v = rng.uniform(-1, 1, (3, 2)) * h
        e = v - v[[1, 2, 0]]
        area = 0.5 * abs(e[0, 0] * e[1, 1] - e[0, 1] * e[1, 0])
        hmax = np.sqrt((e**2).sum(1).max())
        if area < 0.05 * hmax**2:
            continue
        mu = v.mean(0) + rng.normal(size=2) * rng.choice([0.1, 1, 3, 6])
        delta = np.linalg.norm(v.mean(0) - mu)
        ref = moments(v, mu, bref, wref)
        scale = np.exp(-0.5 * delta**2) * np.array([1, hmax, hmax, hmax**2])
        err = [np.max(np.abs(moments(v, mu, *triangle_rule(2 * n - 1)) - ref) / scale) for n in range(1, 21)]
        for log10_tol in (-8, -10, -12):
            need = next((n for n, e_n in enumerate(err, 1) if e_n <= 10.0**log10_tol), None)
            if need is None:
                continue
            asked = int(gaussian_rule_points(hmax / 2, delta, log10_tol * np.log(10)))
            cases += 1
            over += asked / need
            assert asked >= need, (h, delta, log10_tol, need, asked)
    assert cases == 649 and 1.0 < over / cases < 2.0


def test_fixed_mode_is_the_former_rule_bit_for_bit():
    """degree= / refine= give exactly the former fixed rule (the generic quadrature path, here through a
    FunctionDensity of the same mixture), with the other argument at its former default."""
    spec = MIXTURES["three_components"]
    z = random_points(SQ, 30, seed=3, margin=1e-3)
    for kw, rule in (({"degree": 10, "refine": 1}, (10, 1)), ({"degree": 6}, (6, 1)), ({"refine": 0}, (10, 0))):
        g = _mixture(spec, **kw)
        assert (g.degree, g.refine, g.adaptive) == (*rule, False)
        same = FunctionDensity(g, degree=rule[0], refine=rule[1])
        a, b = tessellate(z, SQ, g), tessellate(z, SQ, same)
        assert np.array_equal(a.mass, b.mass) and np.array_equal(a.centroid, b.centroid)
        assert np.array_equal(a.cost, b.cost)
        assert np.array_equal(centroid_jacobian(a).blocks, centroid_jacobian(b).blocks)
    adaptive = _mixture(spec)
    assert adaptive.adaptive and adaptive.degree is None and adaptive.refine is None
    assert not replace(adaptive, degree=16, refine=2).adaptive and replace(adaptive, base=0.2).adaptive


@pytest.mark.parametrize("bad", [0.0, 1e-16, 0.5, np.nan, "1e-8"])
def test_rtol_is_validated(bad):
    with pytest.raises(ValueError, match=r"rtol must be a number in \[1e-15, 0.01\]"):
        GaussianMixture([[0, 0]], [np.eye(2)], [1.0], rtol=bad)


@pytest.mark.parametrize("name", ["medium_0.1", "narrow_0.03", "three_components"])
def test_centroid_jacobian_matches_finite_differences(name):
    z = random_points(SQ, 12, seed=3, margin=1e-3)
    d = _mixture(MIXTURES[name])
    fd = checks.fd_centroid_jacobian(z, SQ, d)
    res = checks.compare(centroid_jacobian(tessellate(z, SQ, d)).to_dense(), fd)
    assert res.error <= 1e-8, res


def test_a_looser_tolerance_is_met_too(engine):
    spec = MIXTURES["narrow_0.01"]
    z = random_points(SQ, 4, seed=5, margin=1e-3)
    ref = tessellate(z, SQ, _reference(spec, z))
    loose = _errors(_tess(z, SQ, _mixture(spec, rtol=1e-5), engine), ref)
    assert np.all(loose <= 1e-5), loose


def test_a_covariance_whose_peak_overflows_is_refused():
    # adaptive mode skips the per-node DensityError check, so the peak must be finite from the start
    with pytest.raises(ValueError, match=r"covs\[0\] is too small"):
        GaussianMixture([[0.0, 0.0]], [1e-20 * np.eye(2)], [1e300])
    # a determinant below the floats (1e-340) with a finite peak is a Gaussian like any other since its
    # log-determinant is computed from a scaled matrix (it was refused as overflowing)
    g = GaussianMixture([[0.0, 0.0]], [1e-170 * np.eye(2)], [1.0])
    assert np.isfinite(g._log_norm[0]) and g._sigma[0] == pytest.approx(1e-85)


def test_a_region_far_from_the_origin_loses_nothing(engine):
    # attack find: nodes in absolute coordinates, each rounded by 1.5e-8 at 1e8, put a Gaussian of
    # width 0.01 2.3e-8 off in mass; evaluated relative to the agent, the mass is exact to rounding
    for off in (0.0, 1e4, 1e8):
        region = Region.rectangle(off, off, off + 1.0, off + 1.0)
        g = GaussianMixture([[off + 0.5, off + 0.5]], [1e-4 * np.eye(2)], [1.0])  # all of its mass inside
        assert abs(_tess([(off + 0.2, off + 0.3)], region, g, engine).mass[0] - 1.0) <= 1e-14, off


def test_a_large_weight_keeps_a_tail_that_exp_alone_underflows():
    # attack find: w N exp(-q/2) with exp(-q/2) = 0 gave a ZeroMassError for a cell of mass 3.7e-250;
    # now each term is exp(log(w N) - q/2). (Through tessellate that cell now raises DensityError with
    # base 0: its mass cannot be bounded below; so the node values are checked here.)
    from math import exp, log, pi

    g = GaussianMixture([[0.1, 0.5]], [1e-4 * np.eye(2)], [1e100])
    x = np.array([0.5, 0.52, 0.54])
    got = g._values(x, np.full(3, 0.5))
    exact = [exp(log(1e100 / (2 * pi * 1e-4)) - 0.5 * (xi - 0.1) ** 2 / 1e-4) for xi in x]
    assert min(exact) > 0
    assert np.allclose(got, exact, rtol=1e-12, atol=0)


@pytest.mark.parametrize("sigma", [1e-3, 1e-4, 1e-5, 1e-7])
def test_narrow_gaussians_are_exact_or_refused_never_silently_off(sigma, engine):
    # attack find: past the split limit the largest rule was used without a bound (1.7e-6 off at 1e-3);
    # now it is exact to rtol, or a DensityError names the cells
    from math import erf, sqrt

    from coverage_ctrl import DensityError

    square = Region.rectangle(0, 0, 1, 1)
    for base in (0.0, 1e-6):
        g = GaussianMixture([[0.5 - 1.5 * sigma, 0.5]], [sigma**2 * np.eye(2)], [1.0], base=base)
        exact = 0.5 * (1 + erf(1.5 / sqrt(2))) + 0.5 * base
        try:
            t = _tess([(0.25, 0.5), (0.75, 0.5)], square, g, engine)
        except DensityError as err:
            assert base == 0.0 and "split limit" in str(err)
            continue
        assert abs(t.mass[0] / exact - 1) <= 1e-10, (sigma, base)
