import itertools
from math import factorial

import numpy as np
import pytest

from coverage_ctrl import segment_rule, triangle_rule


def _monomial_mean_on_reference_triangle(i: int, j: int) -> float:
    """Mean of x^i y^j over {x, y >= 0, x + y <= 1}: 2 i! j! / (i + j + 2)!."""
    return 2.0 * factorial(i) * factorial(j) / factorial(i + j + 2)


@pytest.mark.parametrize("degree", [1, 2, 3, 5, 8, 12])
@pytest.mark.parametrize("refine", [0, 2])
def test_triangle_rule_is_exact_up_to_its_degree(degree, refine):
    bary, w = triangle_rule(degree, refine)
    assert w.sum() == pytest.approx(1.0, abs=1e-14)
    assert np.allclose(bary.sum(1), 1.0) and np.all(bary >= -1e-15)
    x, y = bary[:, 1], bary[:, 2]
    for total in range(degree + 1):
        for i in range(total + 1):
            j = total - i
            exact = _monomial_mean_on_reference_triangle(i, j)
            assert np.sum(w * x**i * y**j) == pytest.approx(exact, rel=1e-12), (i, j)


def test_triangle_rule_degree_is_not_overstated():
    # an n-point-per-direction conical rule is exact to 2n - 1 and not beyond
    bary, w = triangle_rule(3)
    x = bary[:, 1]
    assert abs(np.sum(w * x**4) - _monomial_mean_on_reference_triangle(4, 0)) > 1e-6


@pytest.mark.parametrize("degree", [1, 3, 6, 11])
def test_segment_rule_is_exact_up_to_its_degree(degree):
    t, w = segment_rule(degree)
    for p in range(degree + 1):
        assert np.sum(w * t**p) == pytest.approx(1.0 / (p + 1), rel=1e-13)


def test_refinement_reduces_error_on_a_smooth_integrand():
    f = lambda x, y: np.exp(3 * x) * np.cos(4 * y)  # noqa: E731
    ref_b, ref_w = triangle_rule(30, 2)
    ref = np.sum(ref_w * f(ref_b[:, 1], ref_b[:, 2]))
    errs = []
    for r in range(4):
        b, w = triangle_rule(4, r)
        errs.append(abs(np.sum(w * f(b[:, 1], b[:, 2])) - ref))
    # degree 4 rule: error ~ h^6, so each halving of h divides it by ~64
    assert all(e1 < e0 / 20 for e0, e1 in itertools.pairwise(errs) if e0 > 1e-13)


@pytest.mark.parametrize(("args", "needle"), [((-1,), "degree"), ((3, 9), "refine"), ((2.5,), "degree")])
def test_bad_rule_arguments(args, needle):
    with pytest.raises(ValueError, match=needle):
        triangle_rule(*args)
