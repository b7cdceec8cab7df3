"""The seeded reachable targets really are reachable, and reproducible."""

from __future__ import annotations

import numpy as np

from gazeintent.frames import SurfacePose
from gazeintent.plugins.actuators.ik_targets import sample_reachable_targets
from gazeintent.plugins.actuators.pinocchio_ik import PinocchioKinematics
from gazeintent.roles import PluginContext


def kinematics() -> PinocchioKinematics:
    return PinocchioKinematics(
        PinocchioKinematics.Params(), PluginContext(node="actuator", surface=SurfacePose())
    )


def test_witness_angles_point_exactly_at_each_target() -> None:
    kin = kinematics()
    for tg in sample_reachable_targets(kin, 50, seed=5):
        target_h = kin.target_in_handle(tg.goal, tg.handle)
        assert target_h is not None
        assert kin.error(target_h, tg.q_witness) < 1e-9
        assert np.all(tg.q_witness >= kin.description.lower_rad) and np.all(
            tg.q_witness <= kin.description.upper_rad
        )
        assert tg.goal.target_mm is not None
        x, y = tg.goal.target_mm
        assert 10.0 <= x <= 875.0 and 10.0 <= y <= 488.0


def test_same_seed_same_targets() -> None:
    kin = kinematics()
    a = [t.goal.target_mm for t in sample_reachable_targets(kin, 20, seed=9)]
    b = [t.goal.target_mm for t in sample_reachable_targets(kin, 20, seed=9)]
    c = [t.goal.target_mm for t in sample_reachable_targets(kin, 20, seed=10)]
    assert a == b and a != c
