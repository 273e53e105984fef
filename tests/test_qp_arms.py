"""Every named arm runs through a short QP scenario on the LABMATE."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import ALL_ARMS, cached_robot, qp_scenario, start_of

from locoman.model.reference import reference_point
from locoman.sim.paths import line_path
from locoman.sim.scenario import run


@pytest.mark.parametrize("arm", ALL_ARMS)
def test_short_qp_run(arm):
    robot = cached_robot(arm)
    ref = reference_point(robot)
    path = line_path(start_of(robot, ref, "ee"))
    result = run(qp_scenario(duration=2.0), robot=robot, reference=ref, path=path)
    assert result.info["qp_failures"] == 0
    assert result.info["max_constraint_residual"] <= 1e-9
    assert result.info["max_limit_violation"] <= 1e-9
    assert np.max(result.constraint_violation) < 1e-10
    assert np.all(np.isfinite(result.arm)) and np.all(np.isfinite(result.platform))
    # The end effector's PD (omega 20 rad/s, zeta 1) has settled after 1 s: the error left is
    # the zero-order hold's lag on the moving target, measured 0.3-1.4 um over the six arms;
    # the claim is 2 um (a 1.5x margin over the worst).
    error = np.linalg.norm(result.arm_tip - result.hand, axis=1)
    assert error[result.time >= 1.0].max() < 2e-6
