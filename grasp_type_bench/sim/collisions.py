"""Contacts of the robot with the world (table, object): which part touches what, how deep.

The trial's approach rule and the planners' static feasibility checks read the same contacts:
MuJoCo's own collision pipeline on the scene's collision geometry (hand primitives, arm capsules,
object hulls, table box), with the depth of each contact (``-contact.dist``, positive when the
geoms overlap).
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from grasp_type_bench.sim import constants as C

__all__ = ["RobotContact", "RobotWorldContacts"]


@dataclass(frozen=True)
class RobotContact:
    """One contact of the robot with the world.

    Attributes:
        part: ``"arm"`` or ``"hand"`` (hand links, palm and mount).
        body: The robot body's name (``hand/thumb_link3``).
        other: ``"table"`` or ``"object"``.
        depth: Penetration depth [m] (> 0: overlapping).
        digit: Whether the robot body is a finger or thumb link (the hand's compliant part:
            its joints yield to a contact, the palm and the arm do not).
    """

    part: str
    body: str
    other: str
    depth: float
    digit: bool = False

    def describe(self) -> str:
        """``"hand/thumb_link3/object (1.2 mm)"``."""
        return f"{self.body}/{self.other} ({1000.0 * self.depth:.1f} mm)"


class RobotWorldContacts:
    """Reads the robot-table and robot-object contacts of a compiled scene.

    Args:
        model: The scene (arm or floating variant, with an object).
        arm: Whether the model has the arm.
    """

    def __init__(self, model: mujoco.MjModel, arm: bool) -> None:
        self._model = model
        hand = [model.body(n).id for n in (*C.HAND_BODIES, C.HAND_ROOT_BODY)]
        arm_ids = [model.body(n).id for n in C.ARM_BODIES] if arm else []
        self._part = {**{b: "hand" for b in hand}, **{b: "arm" for b in arm_ids}}
        self._other = {model.body(C.OBJECT_BODY).id: "object", model.body(C.TABLE_BODY).id: "table"}
        self._names = {b: model.body(b).name for b in self._part}
        palm = {model.body(C.PALM_BODY).id, model.body(C.HAND_ROOT_BODY).id}
        self._digit = {b for b in hand if b not in palm}

    def scan(self, data: mujoco.MjData) -> list[RobotContact]:
        """Every robot contact with the table or the object in ``data`` (after a forward pass)."""
        body_of = self._model.geom_bodyid
        out: list[RobotContact] = []
        for i in range(data.ncon):
            con = data.contact[i]
            b1, b2 = int(body_of[con.geom1]), int(body_of[con.geom2])
            for a, b in ((b1, b2), (b2, b1)):
                if a in self._part and b in self._other:
                    part, name, other = self._part[a], self._names[a], self._other[b]
                    depth = -float(con.dist)
                    out.append(RobotContact(part, name, other, depth, a in self._digit))
        return out

    @staticmethod
    def deepest(contacts: list[RobotContact]) -> RobotContact | None:
        """The contact with the largest depth, or None."""
        if not contacts:
            return None
        return contacts[int(np.argmax([c.depth for c in contacts]))]
