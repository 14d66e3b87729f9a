"""The executed-type rule on constructed contact sets (grasp_type_bench/sim/contacts.py)."""

from __future__ import annotations

import pytest

from grasp_type_bench.sim import constants as C
from grasp_type_bench.sim.contacts import (
    ExecutedType,
    LinkClass,
    TypeRule,
    classify_grasp,
    link_class,
    summarize,
)

D, M, P, PALM = LinkClass.DISTAL, LinkClass.MEDIAL, LinkClass.PROXIMAL, LinkClass.PALM


@pytest.mark.parametrize(
    ("contacts", "expected"),
    [
        ([], ExecutedType.NONE),
        ([(D, 0.05), (D, 0.09)], ExecutedType.NONE),  # below the 0.1 N "carries force" threshold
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
