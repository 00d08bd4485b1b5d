"""Shared by the property tests: subjects, regression cases found by Hypothesis, asserts."""

from __future__ import annotations

import numpy as np
from hypothesis import settings

from coverage_ctrl import GaussianMixture, Region, Uniform
from coverage_ctrl.verification import BASELINES, PROPERTIES, REFERENCE
from coverage_ctrl.verification.core import Subject, evaluate
from coverage_ctrl.verification.partition import GeometryCase

CORE = REFERENCE["core-math"]
BLF_SIGN = REFERENCE["blf-sign"]
BLF_SIGMOID = REFERENCE["blf-sigmoid"]
NAIVE_CLIP = BASELINES["naive-clip"]
UNSATURATED = BASELINES["unsaturated"]
LLOYD = BASELINES["lloyd"]

_TRIANGLE = Region.from_vertices([(0, 0), (1, 0), (0, 1)])

# Regression cases: each was found by Hypothesis and is kept as an explicit @example.
#: One agent with a mixture: centroid_jacobian crashed on reshape(0, -1) (no shared edges).
ONE_AGENT_MIXTURE = GeometryCase(_TRIANGLE, np.array([[1 / 3, 1 / 3]]),
                                 GaussianMixture([[0.0, 0.0]], [np.eye(2) * 0.25], [1.0], base=0.1))
#: A sharp bump on a corner: the degree-10 rule is off by 1.6e-6, so the partition
#: tolerance for mixtures must scale with the rule's own error.
SHARP_CORNER_BUMP = GeometryCase(_TRIANGLE, np.array([[1 / 3, 1 / 3]]),
                                 GaussianMixture([[0.0, 0.0]], [np.eye(2) * 0.015625], [1.0], base=0.1))
#: A thin bump next to the only agent: the default rule's mass was off by 1.3e-6.
THIN_BUMP_NEAR_AGENT = GeometryCase(
    Region.from_vertices([(3.034925, 7.663664), (2.256219, 8.326958), (1.362959, 8.202951), (1.254371, 7.933486),
                          (1.181465, 7.504439), (1.395855, 6.843641)]),
    np.array([[1.298836, 7.873609]]),
    GaussianMixture([[1.18146501, 7.42064657]], [[[4.30160321e-02, 0.0], [0.0, 8.58828721e-01]]], [1.35573548],
                    base=0.030857844974408317))
#: A correlated thin bump: 2.5e-7 quadrature error at degree 16 twice refined, so the
#: mixture tolerance must follow an error estimate, not a constant (found under ci).
CORRELATED_BUMP = GeometryCase(
    Region.from_vertices([(0.0, 2.585871), (0.889028, 2.54838), (0.008674, 3.554041)]),
    np.array([[0.299234, 2.896097]]),
    GaussianMixture([[0.28423479, 3.23419647]], [[[0.01011353, 0.00753241], [0.00753241, 0.01011353]]], [0.2],
                    base=0.11613654424456021))
#: Two agents at the same point passed the strategy's separation filter (0 * inf = NaN).
TWO_AGENTS_UNIFORM = GeometryCase(_TRIANGLE, np.array([[0.2, 0.2], [0.5, 0.3]]), Uniform())


def check(prop: str, subject: Subject, case: object) -> None:
    """Run one example exactly as ``coverage-ctrl verify`` does (``evaluate``: targets, rejection
    of geometry failures), then assert it, showing its detail."""
    outcome = evaluate(PROPERTIES[prop], subject, case)
    assert outcome.ok, outcome.detail


def scaled(prop: str) -> settings:
    """The loaded profile's ``max_examples`` divided by the property's cost, as the runner does."""
    return settings(max_examples=max(3, round(settings.default.max_examples / PROPERTIES[prop].cost)))
