"""The executed-type rule on constructed contact sets (grasp_type_bench/sim/contacts.py)."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from grasp_type_bench.sim import constants as C
from grasp_type_bench.sim.contacts import (
    ContactReader,
    ExecutedType,
    LinkClass,
    TypeRule,
    classify_grasp,
    link_class,
    summarize,
)
from grasp_type_bench.sim.executor import GraspExecutor
from grasp_type_bench.sim.primitives import PrimitiveObject
from grasp_type_bench.sim.scene import build_model
from grasp_type_bench.sim.scripted import palm_quat

D, M, P, PALM = LinkClass.DISTAL, LinkClass.MEDIAL, LinkClass.PROXIMAL, LinkClass.PALM


@pytest.mark.parametrize(
    ("contacts", "expected"),
    [
        ([], ExecutedType.NONE),
        ([(D, 0.05), (D, 0.09)], ExecutedType.NONE),  # below the 0.1 N "carries force" threshold
        ([(D, 0.1)], ExecutedType.PRECISION),  # exactly 0.1 N carries force
        ([(D, 3.0), (PALM, 0.1)], ExecutedType.POWER),  # so does 0.1 N on the palm
        ([(D, 3.0), (PALM, 0.0999)], ExecutedType.PRECISION),  # just under it does not
        ([(D, 3.0), (D, 2.5), (D, 4.0)], ExecutedType.PRECISION),  # fingertips and thumb tip only
        ([(D, 3.0), (D, 3.0), (M, 0.05)], ExecutedType.PRECISION),  # a graze under 0.1 N ignored
        ([(D, 10.0), (D, 10.0), (M, 1.0)], ExecutedType.PRECISION),  # 1/21 < 10 % on non-distal
        ([(D, 5.0), (D, 4.0), (M, 1.0)], ExecutedType.POWER),  # exactly 10 % on a medial link
        ([(D, 5.0), (P, 3.0)], ExecutedType.POWER),  # proximal link carries load
        ([(D, 5.0), (D, 5.0), (PALM, 0.2)], ExecutedType.POWER),  # any palm contact = power
        ([(PALM, 2.0)], ExecutedType.POWER),
    ],
)
def test_classify_constructed_sets(contacts, expected) -> None:
    assert classify_grasp(contacts) is expected


def test_thresholds_are_parameters() -> None:
    contacts = [(D, 5.0), (D, 4.0), (M, 1.0)]
    assert classify_grasp(contacts, TypeRule(power_share=0.2)) is ExecutedType.PRECISION
    assert classify_grasp([(D, 0.5)], TypeRule(min_force=1.0)) is ExecutedType.NONE


def test_link_classes_of_every_hand_body() -> None:
    classes = {name: link_class(name) for name in C.HAND_BODIES}
    assert classes[C.PALM_BODY] is PALM
    for finger in C.FINGERS:
        prefix = f"{C.HAND_PREFIX}{finger}_link"
        assert [classes[f"{prefix}{k}"] for k in range(4)] == [P, P, M, D]
    assert link_class(C.HAND_ROOT_BODY) is PALM  # the mount plate counts as palm


def test_summary_groups_forces() -> None:
    summary = summarize(
        [
            (f"{C.HAND_PREFIX}index_link3", 2.0),
            (f"{C.HAND_PREFIX}index_link3", 1.0),
            (C.PALM_BODY, 4.0),
        ]
    )
    assert summary.per_link == {f"{C.HAND_PREFIX}index_link3": 3.0, C.PALM_BODY: 4.0}
    assert summary.per_class == {"distal": 3.0, "palm": 4.0}


def test_the_reader_gives_the_normal_forces_that_carry_a_resting_object() -> None:
    # A 0.3 kg box lying on the upturned palm of the floating hand, 40 cm above the table: at
    # rest the palm's normal forces carry exactly its weight (and the friction forces nothing).
    mass = 0.3
    model = build_model(PrimitiveObject(kind="box", size=(0.02, 0.02, 0.01), mass=mass), arm=False)
    data = mujoco.MjData(model)
    executor = GraspExecutor(model, arm=False)
    up = palm_quat(np.array([0.0, 0.0, 1.0]), np.array([0.0, 1.0, 0.0]))
    target = executor.driver.plan([np.concatenate([[0.6, 0.0, C.TABLE_TOP_Z + 0.4], up])])[0]
    executor.place(data, target, executor.hand_targets(np.zeros(8)))
    palm = data.site(C.PALM_SITE).xpos.copy()
    data.joint(C.OBJECT_JOINT).qpos = [palm[0], palm[1], palm[2] + 0.012, 1.0, 0.0, 0.0, 0.0]
    mujoco.mj_forward(model, data)
    mujoco.mj_step(model, data, nstep=round(0.5 / model.opt.timestep))
    contacts = ContactReader(model).hand_object(data)
    assert contacts and {name for name, _ in contacts} == {C.PALM_BODY}
    weight = mass * float(np.linalg.norm(model.opt.gravity))
    assert sum(force for _, force in contacts) == pytest.approx(weight, rel=1e-3)
    assert all(force > 0.0 for _, force in contacts)
    classes = [(link_class(name), force) for name, force in contacts]
    assert classify_grasp(classes) is ExecutedType.POWER  # carried by the palm
