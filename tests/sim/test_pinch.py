"""The fingertip-pinch controller's stop rule on constructed hand states (no physics steps):
a tip stops when it stalls with its target pinned ahead, or when it passes the pinch point by
``pinch_overshoot``; a stopped tip's targets no longer advance."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from grasp_type_bench.sim import constants as C
from grasp_type_bench.sim.executor import GraspExecutor
from grasp_type_bench.sim.hand_control import CloseConfig
from grasp_type_bench.sim.pinch import PinchCloser
from grasp_type_bench.sim.scene import build_model
from grasp_type_bench.sim.scripted import PINCH_PRESHAPE, calibration_cylinder, palm_quat

DT = 0.02
CFG = CloseConfig()


@pytest.fixture(scope="module")
def hand() -> tuple[mujoco.MjModel, mujoco.MjData, np.ndarray]:
    """The floating hand in the pinch preshape in free space, far from the cylinder."""
    model = build_model(calibration_cylinder(), arm=False)
    data = mujoco.MjData(model)
    executor = GraspExecutor(model, arm=False)
    quat = palm_quat(np.array([1.0, 0.0, 0.0]), np.array([0.0, 0.0, 1.0]))
    target = executor.driver.plan([np.concatenate([[0.3, 0.0, 1.2], quat])])[0]
    targets = executor.hand_targets(PINCH_PRESHAPE)
    executor.place(data, target, targets)
    return model, data, targets


def _closer(hand) -> tuple[PinchCloser, mujoco.MjData]:
    model, data, targets = hand
    copy = mujoco.MjData(model)
    mujoco.mj_copyData(copy, model, data)
    return PinchCloser(model, copy, targets, C.HAND_JOINT_LIMITS, CFG, DT), copy


def test_a_tip_that_does_not_move_stops_once_pinned_for_stall_steps(hand) -> None:
    # Nothing moves (no physics): each target runs ahead at pinch_speed until it is pinch_lead
    # ahead of its tip, then the tip counts as stalled; stall_steps later it stops.
    closer, data = _closer(hand)
    assert closer.digits == ("thumb", "index", "middle", "ring")
    to_pin = int(np.ceil(CFG.pinch_lead / (CFG.pinch_speed * DT) - 1e-9))  # 4 updates
    for _ in range(to_pin + CFG.stall_steps - 2):
        closer.update(data)
        assert not any(closer.stopped) and not closer.done
    closer.update(data)
    assert all(closer.stopped) and closer.done
    before = closer.targets.copy()
    np.testing.assert_array_equal(closer.update(data), before)  # stopped: targets kept


@pytest.mark.parametrize(("past", "stops"), [(0.0195, False), (0.0205, True)])
def test_a_tip_that_passes_the_pinch_point_by_the_overshoot_stops(hand, past, stops) -> None:
    # Move the whole hand along the thumb's closing line so that the thumb tip ends `past`
    # beyond the pinch point: it moves fast (no stall), and stops only past pinch_overshoot.
    assert CFG.pinch_overshoot == 0.02
    closer, data = _closer(hand)
    model = hand[0]
    tip = data.site(f"{C.HAND_PREFIX}thumb_tip").xpos.copy()
    gap = closer.pinch_point - tip
    line = gap / np.linalg.norm(gap)
    base = model.joint("hand_free").qposadr[0]
    data.qpos[base : base + 3] += line * (np.linalg.norm(gap) + past)
    mujoco.mj_forward(model, data)
    closer.update(data)
    assert closer.stopped[0] is stops
