"""The verification strategies check their arguments like Hypothesis' own: at once, when built, with
one error type (an InvalidArgument) whose message names the argument, its value and the valid range."""

import pytest
from hypothesis.errors import InvalidArgument

from coverage_ctrl import Region
from coverage_ctrl.verification import degenerate as D
from coverage_ctrl.verification import strategies as S

SQUARE = Region.rectangle(0, 0, 1, 1)

BAD = [
    (lambda: S.scenarios(min_agents=0), "min_agents=0", "1 <= min_agents <= max_agents"),
    (lambda: S.scenarios(min_agents=9), "max_agents=8", "(min_agents=9)"),
    (lambda: S.scenarios(max_agents=2.5), "max_agents=2.5", "need integers"),
    (lambda: S.scenarios(signs="negative"), "signs='negative'", "'either', 'positive'"),
    (lambda: S.scenarios(region="square"), "region='square'", "must be a Region or None"),
    (lambda: S.convex_regions(max_vertices=2), "max_vertices=2", "integer >= 3"),
    (lambda: S.convex_regions(min_scale=0.0), "min_scale=0.0", "(0, inf)"),
    (lambda: S.convex_regions(max_scale=float("inf")), "max_scale=inf", "(0, inf)"),
    (lambda: S.convex_regions(max_aspect=0.5), "max_aspect=0.5", "[1, inf)"),
    (lambda: S.boundary_scenarios(min_slack=0.0), "min_slack=0.0", "(0, 1)"),
    (lambda: S.boundary_scenarios(max_slack=2.0), "max_slack=2.0", "(0, 1)"),
    (lambda: S.boundary_scenarios(min_slack=0.1, max_slack=0.01), "min_slack=0.1", "min_slack <= max_slack"),
    (lambda: S.boundary_configurations(SQUARE, max_near=0), "max_near=0", "integer >= 1"),
    (lambda: S.agent_configurations(SQUARE, margin=1.0), "margin=1.0", "[0, 1)"),
    (lambda: S.agent_configurations(None), "region=None", "must be a Region"),
    (lambda: S.agent_params(0, SQUARE), "n=0", "integer >= 1"),
    (lambda: S.densities(SQUARE, allow_mixture="yes"), "allow_mixture='yes'", "must be a bool"),
    (lambda: S.headings(-1), "n=-1", "integer >= 0"),
    (lambda: D.skewed_regions(max_aspect=1e9), "max_aspect=1000000000.0", "[1, 1e+08]"),
    (lambda: D.degenerate_configurations(SQUARE, patterns=("spiral",)), "patterns=('spiral',)", "'collinear'"),
    (lambda: D.degenerate_configurations(SQUARE, max_agents=0), "max_agents=0", "[1, 10000]"),
]


@pytest.mark.parametrize(("build", "names", "rule"), BAD, ids=[b[1] for b in BAD])
def test_a_bad_argument_is_an_invalid_argument_naming_value_and_range(build, names, rule):
    with pytest.raises(InvalidArgument) as info:  # at once, when the strategy is built: nothing is drawn
        build()
    assert isinstance(info.value, S.StrategyArgumentError) and isinstance(info.value, ValueError)
    assert names in str(info.value) and rule in str(info.value), str(info.value)


def test_the_checks_see_the_strategy_s_own_defaults():
    # boundary_configurations' max_agents defaults to 16, scenarios' to 8: 12 agents is fine for one only
    S.boundary_configurations(SQUARE, min_agents=12)
    S.boundary_scenarios(min_agents=12)
    with pytest.raises(S.StrategyArgumentError, match="max_agents=8"):
        S.scenarios(min_agents=12)



def test_the_family_strategies_check_their_arguments_too():
    from coverage_ctrl.verification import catalog as P

    for build, match in ((lambda: P.trajectory_cases(max_agents=0), "max_agents=0"),
                         (lambda: P.geometry_cases(max_agents=0), "max_agents=0"),
                         (lambda: P.degenerate_geometry_cases(max_offset=-1.0), "max_offset=-1.0"),
                         (lambda: P.degenerate_scenarios(max_agents=0), "max_agents=0"),
                         (lambda: P.trajectory_cases(long_runs=1), "long_runs=1")):
        with pytest.raises(S.StrategyArgumentError, match=match):
            build()
