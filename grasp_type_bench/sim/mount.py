"""The arm-to-hand mount: the one place that fixes where the Allegro sits on the LBR4 flange.

The lab's exact mount is not public (lbr4_facts.json). We use a 10 mm adapter plate: the palm
body's frame (URDF palm_link) is the flange frame translated 0.105 m along the flange z axis
(the palm's wrist face, at palm z = -0.095, sits on the plate), with the same orientation, so the
fingers point along the flange's z axis and the palm's inner face looks along the flange's +x.
"""

from __future__ import annotations

__all__ = ["MOUNT_MASS", "MOUNT_PLATE", "PALM_IN_MOUNT_POS", "PALM_IN_MOUNT_QUAT"]

#: Position of the palm body in the mount (= flange) frame [m].
PALM_IN_MOUNT_POS: tuple[float, float, float] = (0.0, 0.0, 0.105)
#: Orientation of the palm body in the mount frame (w, x, y, z).
PALM_IN_MOUNT_QUAT: tuple[float, float, float, float] = (1.0, 0.0, 0.0, 0.0)
#: Adapter plate: cylinder radius and half-height [m], centred 5 mm above the flange.
MOUNT_PLATE: tuple[float, float] = (0.035, 0.005)
#: Adapter plate mass [kg] (aluminium plate of that size, rounded).
MOUNT_MASS = 0.05
