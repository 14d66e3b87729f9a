"""The closing controller's stop rule on constructed joint states (no physics)."""

from __future__ import annotations

import numpy as np
import pytest

from grasp_type_bench.errors import ConfigError
from grasp_type_bench.grasp_types import GraspType
from grasp_type_bench.sim import constants as C
from grasp_type_bench.sim.hand_control import CLOSING_JOINTS, CloseConfig, FingerCloser

DT = 0.02
LIMITS = np.asarray(C.HAND_JOINT_LIMITS)


def closer(
    grasp_type: GraspType = GraspType.POWER, start: np.ndarray | None = None, **config: float
) -> FingerCloser:
    start = np.zeros(16) if start is None else start
    return FingerCloser(grasp_type, start, LIMITS, CloseConfig(**config), DT)  # type: ignore[arg-type]


def run(c: FingerCloser, q: np.ndarray, v: np.ndarray, steps: int) -> np.ndarray:
    targets = c.targets
    for _ in range(steps):
        targets = c.update(q, v).copy()
    return targets


def test_targets_advance_at_the_closing_speed_and_never_lead_by_more_than_max_lead() -> None:
    c = closer()
    q = np.zeros(16)
    joints = list(CLOSING_JOINTS[GraspType.POWER])
    first = c.update(q, np.zeros(16)).copy()
    cfg = CloseConfig()
    expected = np.where(np.array(joints) >= 12, cfg.thumb_speed, cfg.finger_speed) * DT
    assert first[joints] == pytest.approx(expected)
    later = run(c, q, np.zeros(16), 50)
    assert later[joints] == pytest.approx(np.minimum(cfg.max_lead, LIMITS[joints, 1]))
    # joints that do not close keep their start targets
    others = [j for j in range(16) if j not in joints]
    assert np.all(later[others] == 0.0)


def test_a_blocked_finger_stops_and_keeps_pushing_while_a_free_one_closes_on() -> None:
    c = closer()
    q, v = np.zeros(16), np.zeros(16)
    v[4:] = 1.5
    # the index finger is blocked at q = 0; the other fingers follow their targets freely
    for _ in range(20):
        q[4:] = np.minimum(c.targets[4:] + 0.02, LIMITS[4:, 1] - 0.3)
        c.update(q, v)
    assert c.done is False
    index = [1, 2, 3]
    assert c.targets[index] == pytest.approx(CloseConfig().max_lead)  # still pushing
    before = c.targets.copy()
    after = c.update(q, v)
    assert np.all(after[index] == before[index])  # stopped: targets no longer advance
    assert np.all(after[[5, 6, 7]] > before[[5, 6, 7]])  # middle still closing


def test_a_slow_joint_whose_target_is_not_pinned_does_not_stop_its_finger() -> None:
    # q follows the target closely but at almost no speed (e.g. just after starting): no stop
    c = closer(stall_steps=1)
    q, v = np.zeros(16), np.zeros(16)
    for _ in range(30):
        q = c.targets.copy() - 0.05  # lead 0.05 < max_lead - pin_tolerance
        c.update(q, v)
    assert not c._stopped.any()


def test_fingers_at_their_upper_limits_stop_and_closing_ends() -> None:
    q = LIMITS[:, 1].copy()
    c = closer(GraspType.PRECISION, start=q - 0.01)
    run(c, q, np.zeros(16), 2)
    assert not c.done
    run(c, q, np.zeros(16), 1)
    assert c.done


def test_stall_must_last_stall_steps_control_steps() -> None:
    c = closer(stall_steps=4)
    q, v = np.zeros(16), np.zeros(16)
    # finger targets advance 0.032 rad per update and are pinned (>= 0.18) from update 6 on
    run(c, q, v, 8)
    assert not c.done
    run(c, q, v, 1)
    assert c.done


def test_stiffen_sets_squeeze_past_the_measured_angles_within_limits() -> None:
    c = closer()
    q = np.full(16, 0.5)
    q[3] = LIMITS[3, 1] - 0.1
    targets = c.stiffen(q)
    assert targets[1] == pytest.approx(0.5 + CloseConfig().squeeze)
    assert targets[3] == pytest.approx(LIMITS[3, 1])
    assert targets[0] == 0.0  # base joints untouched


@pytest.mark.parametrize(
    ("field", "value"),
    [("finger_speed", 0.0), ("stall_speed", -1.0), ("pin_tolerance", 0.2), ("stall_steps", 0)],
)
def test_bad_config_names_the_field(field: str, value: float) -> None:
    with pytest.raises(ConfigError, match=field):
        CloseConfig(**{field: value})  # type: ignore[arg-type]
