"""The tracking claim as the closed loop's law: TVD-C's runs have e' = -kappa e (e' measured by central
differences along the centres' velocity) at every state, on random moving densities; the mutant without dC/dt
breaks it."""

import numpy as np
from hypothesis import given

from coverage_ctrl import scenarios
from coverage_ctrl.verification import BASELINES, MUTANTS, PROPERTIES
from coverage_ctrl.verification.tracking import TRACKING_FD_RTOL
from coverage_ctrl.verification.trajectories import TrajectoryCase

from ._support import check, scaled

TVD_C = BASELINES["tvd-c"]


@scaled("tracking")
@given(case=PROPERTIES["tracking"].strategy)
def test_tvd_c_cancels_the_drift_of_the_centroids(case):
    check("tracking", TVD_C, case)


def test_the_mutant_without_dc_dt_breaks_the_law_on_every_scenario_that_moves():
    for make in (scenarios.moving_gaussian, scenarios.circling_gaussian, scenarios.splitting_mixture):
        for steps in (1, 10):
            case = TrajectoryCase(make(), 0.1, steps)
            good = PROPERTIES["tracking"].check(TVD_C, case)
            bad = PROPERTIES["tracking"].check(MUTANTS["tvd-c-without-dc-dt"], case)
            assert good.ok and good.value < TRACKING_FD_RTOL / 10, good.detail
            assert not bad.ok and bad.value > 1e3 * TRACKING_FD_RTOL, bad.detail
            assert np.isfinite(bad.value)
