"""Hand-object contacts and the executed grasp type.

Definition (docs/method.md §5, after Cutkosky 1989 / Feix 2016): a *precision* grasp holds the
object with the tips of the fingers and thumb; a *power* grasp has large contact areas on the
fingers **and** palm. From the simulator's contacts at the end of the hold:

1. Keep hand-object contacts whose normal force is at least ``min_force`` [N] ("carry force").
2. None left: executed type ``none``.
3. Group forces by link class: ``distal`` (link 3 of a finger or the thumb, fingertip sphere
   included), ``medial`` (link 2), ``proximal`` (links 0 and 1; for the thumb its links 0-1 are
   the rotation/abduction base), ``palm`` (palm and mount).
4. Power if the palm carries any such contact, or if the non-distal links carry at least
   ``power_share`` of the total normal force; otherwise precision.
"""

from __future__ import annotations

import enum
from collections.abc import Iterable
from dataclasses import dataclass

import mujoco
import numpy as np

from grasp_type_bench.sim import constants as C

__all__ = [
    "ContactSummary",
    "ExecutedType",
    "LinkClass",
    "TypeRule",
    "classify_grasp",
]


class LinkClass(enum.Enum):
    """Which part of the hand a contact is on."""

    PALM = "palm"
    PROXIMAL = "proximal"
    MEDIAL = "medial"
    DISTAL = "distal"


class ExecutedType(enum.Enum):
    """Grasp type judged from contacts."""

    NONE = "none"
    PRECISION = "precision"
    POWER = "power"


@dataclass(frozen=True)
class TypeRule:
    """Thresholds of the executed-type rule (module docstring).

    Attributes:
        min_force: Normal force for a contact to count [N].
        power_share: Share of total normal force on non-distal links that makes a grasp power.
    """

    min_force: float = 0.1
    power_share: float = 0.1


@dataclass(frozen=True)
class ContactSummary:
    """Hand-object contact forces at one instant.

    Attributes:
        per_link: Normal force summed per hand body name [N] (only bodies in contact).
        per_class: Normal force summed per :class:`LinkClass` value [N].
    """

    per_link: dict[str, float]
    per_class: dict[str, float]


def link_class(body_name: str) -> LinkClass:
    """Class of a hand body (``hand/index_link2`` -> MEDIAL)."""
    if body_name in C.DISTAL_BODIES:
        return LinkClass.DISTAL
    if body_name.endswith("_link2"):
        return LinkClass.MEDIAL
    if body_name.endswith(("_link0", "_link1")):
        return LinkClass.PROXIMAL
    return LinkClass.PALM


def classify_grasp(
    contacts: Iterable[tuple[LinkClass, float]], rule: TypeRule = TypeRule()
) -> ExecutedType:
    """Executed grasp type from (link class, normal force [N]) pairs (module docstring rule)."""
    forces = {cls: 0.0 for cls in LinkClass}
    for cls, force in contacts:
        if force >= rule.min_force:
            forces[cls] += float(force)
    total = sum(forces.values())
    if total <= 0.0:
        return ExecutedType.NONE
    if forces[LinkClass.PALM] > 0.0:
        return ExecutedType.POWER
    if (total - forces[LinkClass.DISTAL]) >= rule.power_share * total:
        return ExecutedType.POWER
    return ExecutedType.PRECISION


class ContactReader:
    """Reads hand-object contact forces from a model's data.

    Args:
        model: A scene with an object body.
    """

    def __init__(self, model: mujoco.MjModel) -> None:
        self._model = model
        self._object_body = model.body(C.OBJECT_BODY).id
        hand_ids = [model.body(n).id for n in C.HAND_BODIES]
        hand_ids.append(model.body(C.HAND_ROOT_BODY).id)
        self._hand_body_names = {i: model.body(i).name for i in hand_ids}
        self._force = np.zeros(6)

    def _hand_body(self, data: mujoco.MjData, i: int) -> int | None:
        """Hand body id of contact ``i`` if it is an active hand-object contact, else None."""
        con = data.contact[i]
        if con.efc_address < 0:
            return None
        b1, b2 = int(self._model.geom_bodyid[con.geom1]), int(self._model.geom_bodyid[con.geom2])
        if b1 == self._object_body and b2 in self._hand_body_names:
            return b2
        if b2 == self._object_body and b1 in self._hand_body_names:
            return b1
        return None

    def hand_object(self, data: mujoco.MjData) -> list[tuple[str, float]]:
        """(hand body name, normal force [N]) for every active hand-object contact."""
        out: list[tuple[str, float]] = []
        for i in range(data.ncon):
            hand = self._hand_body(data, i)
            if hand is None:
                continue
            mujoco.mj_contactForce(self._model, data, i, self._force)
            out.append((self._hand_body_names[hand], float(abs(self._force[0]))))
        return out


def summarize(contacts: Iterable[tuple[str, float]]) -> ContactSummary:
    """Group (hand body, force) pairs per link and per link class."""
    per_link: dict[str, float] = {}
    per_class: dict[str, float] = {}
    for name, force in contacts:
        per_link[name] = per_link.get(name, 0.0) + force
        cls = link_class(name).value
        per_class[cls] = per_class.get(cls, 0.0) + force
    return ContactSummary(per_link=per_link, per_class=per_class)
