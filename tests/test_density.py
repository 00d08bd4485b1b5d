import itertools

import numpy as np
import pytest
from scipy.stats import multivariate_normal

from coverage_ctrl import FunctionDensity, GaussianMixture, Region, Uniform, tessellate

from _helpers import agents, gaussian_mixture_for, make_region


def test_uniform_value_and_validation():
    assert np.all(Uniform(3.0)(np.zeros((4, 2))) == 3.0)
    for bad in (0.0, -1.0, np.nan, np.inf):
        with pytest.raises(ValueError, match="value"):
            Uniform(bad)


def test_gaussian_mixture_matches_scipy():
    means = [[0.0, 1.0], [2.0, -1.0]]
    covs = [[[1.0, 0.3], [0.3, 0.5]], [[0.2, 0.0], [0.0, 2.0]]]
    g = GaussianMixture(means, covs, [0.7, 1.5], base=0.01)
    q = np.random.default_rng(0).normal(size=(50, 2))
    ref = 0.01 + 0.7 * multivariate_normal(means[0], covs[0]).pdf(q) + \
        1.5 * multivariate_normal(means[1], covs[1]).pdf(q)
    assert np.allclose(g(q), ref, rtol=1e-12)


@pytest.mark.parametrize(
    ("kw", "needle"),
    [
        ({"covs": [[[1, 0], [0, -1]]]}, "positive definite"),
        ({"covs": [[[1, 0.5], [0, 1]]]}, "symmetric"),
        ({"weights": [-1.0]}, "weights"),
        ({"weights": [1.0, 2.0]}, "weights must have shape"),
        ({"base": -0.1}, "base"),
        ({"degree": 1}, "degree"),
        ({"refine": 9}, "refine"),
    ],
)
def test_gaussian_mixture_validation(kw, needle):
    args = {"means": [[0, 0]], "covs": [np.eye(2)], "weights": [1.0]} | kw
    with pytest.raises(ValueError, match=needle):
        GaussianMixture(**args)


def test_function_density_checks_shape():
    bad = FunctionDensity(lambda q: np.ones((len(q), 1)), degree=4)
    with pytest.raises(ValueError, match="shape"):
        tessellate([(0.5, 0.5)], Region.rectangle(0, 0, 1, 1), bad)
    with pytest.raises(ValueError, match="callable"):
        FunctionDensity(3.0)


def test_polynomial_density_is_integrated_exactly_at_its_degree():
    # phi = 1 + x + 2 y^2 on [0,2]x[0,1] with one agent: M = 2 + 2 + 4/3
    sq = Region.rectangle(0, 0, 2, 1)
    phi = FunctionDensity(lambda q: 1 + q[:, 0] + 2 * q[:, 1] ** 2, degree=4)
    t = tessellate([(0.7, 0.4)], sq, phi)
    assert t.mass[0] == pytest.approx(2 + 2 + 4 / 3, rel=1e-13)
    # first moment in x: int x (1 + x + 2 y^2) = 2 + 8/3 + 2 * 2 / 3
    assert t.centroid[0, 0] * t.mass[0] == pytest.approx(2 + 8 / 3 + 4 / 3, rel=1e-13)


def test_uniform_density_through_function_density_agrees_with_exact_formulas(region):
    z = agents(region, 12, seed=1)
    exact = tessellate(z, region)
    quad = tessellate(z, region, FunctionDensity(lambda q: np.ones(len(q)), degree=2))
    assert np.allclose(quad.mass, exact.mass, rtol=1e-12)
    assert np.allclose(quad.centroid, exact.centroid, rtol=1e-12, atol=1e-12 * region.diameter)
    assert np.allclose(quad.cost, exact.cost, rtol=1e-12)


@pytest.mark.parametrize("name", ["pentagon", "thin_skewed"])
def test_quadrature_error_falls_with_degree_and_refinement(name):
    region = make_region(name)
    z = agents(region, 8, seed=2)
    g = gaussian_mixture_for(region)
    sharp = GaussianMixture(g.means, g.covs / 16, g.weights, base=g.base, degree=30, refine=3)
    ref = tessellate(z, region, sharp)

    def err(degree, refine):
        d = GaussianMixture(g.means, g.covs / 16, g.weights, base=g.base, degree=degree, refine=refine)
        t = tessellate(z, region, d)
        return max(np.abs(t.mass / ref.mass - 1).max(),
                   np.abs(t.centroid - ref.centroid).max() / region.diameter)

    # Measured (pentagon): degree 2..20 -> 1.5e-1, 1.7e-2, 4.4e-4, 3.4e-6, 5.0e-9;
    # refine 0..4 at degree 4 -> 1.7e-2, 3.3e-4, 3.6e-6, 4.0e-8, 6.3e-10 (about h^6).
    by_degree = [err(d, 0) for d in (2, 4, 8, 14, 20)]
    by_refine = [err(4, r) for r in (0, 1, 2, 3, 4)]
    for series in (by_degree, by_refine):
        assert all(b < a for a, b in itertools.pairwise(series)), series
        assert series[-1] < 1e-4 * series[0], series
    assert all(b < a / 5 for a, b in itertools.pairwise(by_refine)), by_refine
    assert by_refine[-1] < 1e-8
