"""Generated objects that need no dataset: deterministic shapes sized like household objects.

Each recipe builds its object from convex parts (:mod:`.shapes`) that touch without overlapping,
so the parts are the collision hulls (no CoACD) and their union has the object's true volume.
``builtin-paper`` holds stand-ins of the paper's eight test objects at their real dimensions
(the YCB bounding boxes, or the documented shapes of the two objects without public meshes);
``builtin-train`` holds varied boxes, cylinders, bottles, mugs, a pitcher, a spray bottle and flat
pieces. Generation is pure numpy: the same recipe gives the same bytes on every run.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    import trimesh

    from grasp_type_bench.objects import shapes as sh
else:

    class _Shapes:
        """The shapes module, imported on first use: reading the recipes (the catalog, the
        CLI's checks of object ids) does not load trimesh, only building a shape does."""

        def __getattr__(self, name: str) -> Any:
            from grasp_type_bench.objects import shapes

            return getattr(shapes, name)

    sh = _Shapes()

__all__ = ["BUILTIN_RECIPES", "BuiltinRecipe", "build_parts"]

Parts = list["trimesh.Trimesh"]


@dataclass(frozen=True)
class BuiltinRecipe:
    """One generated object.

    Attributes:
        name: Short name; the object id is ``builtin/<name>``.
        build: Function returning the object's convex parts [m].
        mass: Mass [kg], or None for volume x 100 kg/m^3 (the paper's default density).
        mass_source: Where the mass comes from.
        notes: What the shape models and how it was sized.
    """

    name: str
    build: Callable[[], Parts]
    mass: float | None
    mass_source: str
    notes: str


def _bottle(
    body_r: float,
    body_h: float,
    shoulder_h: float,
    neck_r: float,
    neck_h: float,
    cap_r: float,
    cap_h: float,
    aspect: tuple[float, float] = (1.0, 1.0),
) -> Parts:
    """A bottle: body, shoulder narrowing to the neck, neck and a round cap."""
    body_top = body_h
    neck_top = body_top + shoulder_h + neck_h
    parts = sh.lathe(
        [(0.0, body_r), (body_top, body_r), (body_top + shoulder_h, neck_r * max(aspect))],
        aspect=aspect,
    )
    parts += sh.lathe([(body_top + shoulder_h, neck_r), (neck_top, neck_r)])
    parts += sh.lathe([(neck_top, cap_r), (neck_top + cap_h, cap_r)])
    return parts


def _mug(radius: float, height: float, wall: float, base: float, handle_reach: float) -> Parts:
    """An open mug: base disc, wall in sectors, D handle on +x."""
    parts = sh.lathe([(0.0, radius), (base, radius)])
    parts += sh.shell([(base, radius), (height, radius)], wall)
    parts += sh.handle(radius, base + 0.15 * height, 0.85 * height, handle_reach)
    return parts


def _pitcher(r_bottom: float, r_top: float, height: float, wall: float) -> Parts:
    """A pitcher: tapered open vessel with a tall handle."""
    base = 0.006
    r_base = r_bottom + (r_top - r_bottom) * base / height
    parts = sh.lathe([(0.0, r_bottom), (base, r_base)])
    parts += sh.shell([(base, r_base), (height, r_top)], wall, sectors=14)
    attach = r_bottom + (r_top - r_bottom) * 0.5
    parts += sh.handle(attach, 0.2 * height, 0.85 * height, 0.04, thickness=(0.014, 0.025))
    return parts


def _spray_bottle() -> Parts:
    """A trigger spray bottle (Windex-like): body, neck, sprayer head, nozzle and trigger."""
    parts = _bottle(0.045, 0.17, 0.025, 0.016, 0.015, 0.018, 0.02, aspect=(1.0, 0.7))
    top = 0.17 + 0.025 + 0.015 + 0.02
    parts.append(sh.box((0.07, 0.03, 0.035), (0.02, 0.0, top + 0.0175)))
    parts.append(sh.box((0.015, 0.015, 0.015), (0.0625, 0.0, top + 0.0225)))
    parts.append(sh.box((0.012, 0.02, 0.04), (0.035, 0.0, top - 0.02)))
    return parts


def _duplo_2x4() -> Parts:
    """A 2x4 Duplo brick: 63.7 x 31.7 x 19.2 mm body and eight studs (diameter 9.4, height 4.5)."""
    parts = [sh.box((0.0637, 0.0317, 0.0192), (0.0, 0.0, 0.0096))]
    for ix in range(4):
        for iy in range(2):
            xy = ((ix - 1.5) * 0.0159, (iy - 0.5) * 0.0159)
            parts.append(sh.frustum(0.0047, 0.0047, 0.0192, 0.0237, center_xy=xy, sections=16))
    return parts


def _toy_airplane() -> Parts:
    """The assembled YCB toy biplane (072-a, 255 x 263 x 183 mm): fuselage, wings, tail, gear."""
    g = 0.05  # landing-gear height: the fuselage's underside
    span, chord, ply = 0.263, 0.07, 0.012
    parts = [
        sh.box((0.19, 0.045, 0.045), (0.0, 0.0, g + 0.0225)),  # fuselage
        sh.box((0.065, 0.045, 0.035), (0.1275, 0.0, g + 0.0225)),  # nose
        sh.box((chord, span, ply), (0.01, 0.0, g - ply / 2)),  # lower wing, under the fuselage
        sh.box((chord, span, ply), (0.01, 0.0, g + 0.075 + ply / 2)),  # upper wing
        sh.box((0.035, 0.11, 0.01), (-0.0775, 0.0, g + 0.05)),  # tail plane on the fuselage
        sh.box((0.035, 0.03, 0.078), (-0.0775, 0.0, g + 0.094)),  # fin, up to 183 mm
    ]
    for y in (-0.1, 0.1):  # interplane struts
        parts.append(sh.box((0.008, 0.008, 0.075), (0.01, y, g + 0.0375)))
    for x, y in ((0.06, 0.04), (0.06, -0.04), (-0.06, 0.0)):
        parts.append(sh.box((0.012, 0.012, g - 0.015), (x, y, 0.015 + (g - 0.015) / 2)))
        parts.append(sh.box((0.03, 0.02, 0.015), (x, y, 0.0075)))  # wheel block
    return parts


def _juice_box() -> Parts:
    """Orange-juice carton (no public mesh): 1.75 l gable-top, 95 x 95 mm, 200 mm body + gable."""
    return [
        sh.box((0.095, 0.095, 0.2), (0.0, 0.0, 0.1)),
        sh.gable((0.095, 0.095), 0.2, 0.035),
        sh.box((0.006, 0.095, 0.015), (0.0, 0.0, 0.2425)),  # sealed fin on the ridge
    ]


def _drano_max_gel() -> Parts:
    """Drano Max Gel 32 oz bottle (no public mesh): oval 100 x 62 mm body, shoulder, 45 mm cap."""
    return _bottle(0.05, 0.185, 0.035, 0.019, 0.01, 0.0225, 0.03, aspect=(1.0, 0.62))


def _l_piece() -> Parts:
    return [
        sh.box((0.12, 0.03, 0.02), (0.0, 0.0, 0.01)),
        sh.box((0.03, 0.07, 0.02), (-0.045, 0.05, 0.01)),
    ]


def _t_piece() -> Parts:
    return [
        sh.box((0.14, 0.03, 0.025), (0.0, 0.0, 0.0125)),
        sh.box((0.03, 0.08, 0.025), (0.0, 0.055, 0.0125)),
    ]


def _cyl(r: float, h: float) -> Callable[[], Parts]:
    return lambda: sh.lathe([(0.0, r), (h, r)])


def _box(x: float, y: float, z: float) -> Callable[[], Parts]:
    return lambda: [sh.box((x, y, z), (0.0, 0.0, z / 2.0))]


_DENSITY = "volume x 100 kg/m^3 (paper default)"
_YCB_LIST = "YCB object-list mass of the object it stands in for"

_RECIPES: tuple[BuiltinRecipe, ...] = (
    # --- builtin-paper: stand-ins of the eight paper test objects at real dimensions ---
    BuiltinRecipe(
        "lego_duplo",
        _duplo_2x4,
        0.0372,
        _YCB_LIST,
        "plain 2x4 Duplo brick of 073-a's footprint (073-a has a rounded top)",
    ),
    BuiltinRecipe(
        "mustard_bottle",
        lambda: _bottle(0.048, 0.14, 0.025, 0.014, 0.01, 0.016, 0.016, aspect=(1.0, 0.66)),
        0.603,
        _YCB_LIST,
        "oval bottle with shoulder and cap, 96 x 63 x 207 mm, like 006",
    ),
    BuiltinRecipe(
        "pitcher_base",
        lambda: _pitcher(0.06, 0.055, 0.242, 0.004),
        0.178,
        _YCB_LIST,
        "tapered open pitcher with handle, 242 mm tall, like 019",
    ),
    BuiltinRecipe(
        "chips_can",
        _cyl(0.0375, 0.25),
        0.205,
        "YCB object list: 001 chips can 205 g",
        "cylinder 75 mm x 250 mm (001 has no google_16k scan)",
    ),
    BuiltinRecipe(
        "bleach_cleanser",
        lambda: _bottle(0.05, 0.19, 0.03, 0.013, 0.012, 0.015, 0.018, aspect=(1.0, 0.66)),
        1.131,
        _YCB_LIST,
        "Soft Scrub bottle: oval 100 x 66 mm, 250 mm tall, like 021",
    ),
    BuiltinRecipe(
        "toy_airplane", _toy_airplane, 0.114, _YCB_LIST, "assembled toy biplane, like 072-a"
    ),
    BuiltinRecipe(
        "orange_juice_box",
        _juice_box,
        None,
        _DENSITY,
        "documented shape (no public mesh): 1.75 l gable-top carton 95 x 95 x 250 mm",
    ),
    BuiltinRecipe(
        "drano_max_gel",
        _drano_max_gel,
        None,
        _DENSITY,
        "documented shape (no public mesh): 32 oz oval bottle 100 x 62 x 260 mm with cap",
    ),
    # --- builtin-train: varied household-sized shapes ---
    BuiltinRecipe(
        "box_cereal", _box(0.19, 0.065, 0.25), 0.35, "assumed: typical filled cereal box", "box"
    ),
    BuiltinRecipe("box_cracker", _box(0.16, 0.06, 0.21), None, _DENSITY, "box"),
    BuiltinRecipe(
        "box_sugar", _box(0.09, 0.045, 0.175), 0.5, "assumed: 1 kg sugar box half full", "box"
    ),
    BuiltinRecipe("box_tea", _box(0.12, 0.07, 0.07), None, _DENSITY, "box"),
    BuiltinRecipe("box_cube", _box(0.06, 0.06, 0.06), None, _DENSITY, "cube"),
    BuiltinRecipe("box_brick", _box(0.2, 0.09, 0.06), 0.4, "assumed: wood-like brick", "box"),
    BuiltinRecipe("box_soap", _box(0.09, 0.06, 0.035), 0.12, "assumed: bar of soap", "small box"),
    BuiltinRecipe("box_tall", _box(0.07, 0.07, 0.22), None, _DENSITY, "tall square prism"),
    BuiltinRecipe("can_soup", _cyl(0.034, 0.102), 0.35, "assumed: soup can", "cylinder"),
    BuiltinRecipe("can_tuna", _cyl(0.043, 0.034), 0.17, "assumed: tuna can", "short cylinder"),
    BuiltinRecipe("can_coffee", _cyl(0.05, 0.14), 0.4, "assumed: coffee can", "cylinder"),
    BuiltinRecipe("cylinder_thin", _cyl(0.02, 0.2), None, _DENSITY, "thin rod"),
    BuiltinRecipe("cylinder_wide", _cyl(0.06, 0.08), None, _DENSITY, "wide puck"),
    BuiltinRecipe(
        "cylinder_glass",
        _cyl(0.035, 0.13),
        0.25,
        "assumed: drinking glass (solid proxy)",
        "cylinder",
    ),
    BuiltinRecipe(
        "bottle_water",
        lambda: _bottle(0.033, 0.15, 0.04, 0.013, 0.015, 0.015, 0.012),
        0.5,
        "0.5 l water bottle",
        "round bottle with shoulder and cap",
    ),
    BuiltinRecipe(
        "bottle_wine",
        lambda: _bottle(0.038, 0.2, 0.05, 0.015, 0.06, 0.016, 0.02),
        0.9,
        "empty-ish wine bottle",
        "long-necked bottle",
    ),
    BuiltinRecipe(
        "bottle_shampoo",
        lambda: _bottle(0.04, 0.16, 0.02, 0.012, 0.01, 0.02, 0.03, aspect=(1.0, 0.5)),
        0.35,
        "assumed: shampoo bottle",
        "flat oval bottle with a wide cap",
    ),
    BuiltinRecipe(
        "bottle_detergent",
        lambda: _bottle(0.055, 0.18, 0.04, 0.02, 0.015, 0.024, 0.03, aspect=(1.0, 0.7)),
        0.8,
        "assumed: detergent bottle",
        "large oval bottle",
    ),
    BuiltinRecipe(
        "bottle_small",
        lambda: _bottle(0.025, 0.08, 0.02, 0.01, 0.01, 0.012, 0.012),
        None,
        _DENSITY,
        "small round bottle",
    ),
    BuiltinRecipe(
        "mug",
        lambda: _mug(0.04, 0.095, 0.005, 0.006, 0.035),
        0.3,
        "assumed: ceramic mug",
        "mug with handle",
    ),
    BuiltinRecipe(
        "mug_tall",
        lambda: _mug(0.035, 0.12, 0.004, 0.006, 0.03),
        0.25,
        "assumed: travel mug",
        "tall mug with handle",
    ),
    BuiltinRecipe(
        "cup_wide",
        lambda: _mug(0.05, 0.075, 0.005, 0.006, 0.035),
        0.25,
        "assumed: wide tea cup",
        "wide cup with handle",
    ),
    BuiltinRecipe(
        "pitcher",
        lambda: _pitcher(0.06, 0.05, 0.2, 0.004),
        0.25,
        "assumed: plastic pitcher",
        "pitcher with handle",
    ),
    BuiltinRecipe(
        "spray_bottle",
        _spray_bottle,
        0.5,
        "assumed: half-full spray bottle",
        "trigger spray bottle",
    ),
    BuiltinRecipe("flat_plate", _box(0.15, 0.1, 0.015), None, _DENSITY, "flat rectangular piece"),
    BuiltinRecipe("flat_disc", _cyl(0.05, 0.015), None, _DENSITY, "flat disc"),
    BuiltinRecipe("flat_strip", _box(0.2, 0.04, 0.012), None, _DENSITY, "flat strip (ruler-like)"),
    BuiltinRecipe("flat_l", _l_piece, None, _DENSITY, "flat L-shaped piece"),
    BuiltinRecipe("flat_t", _t_piece, None, _DENSITY, "flat T-shaped piece"),
    BuiltinRecipe(
        "duplo_2x4", _duplo_2x4, 0.0372, "assumed: as builtin/lego_duplo", "2x4 Duplo brick"
    ),
)

#: Recipes by name (object id without the ``builtin/`` prefix).
BUILTIN_RECIPES: dict[str, BuiltinRecipe] = {r.name: r for r in _RECIPES}

#: The stand-ins of the paper objects, in the order of the ``paper`` set.
PAPER_STAND_INS: tuple[str, ...] = tuple(r.name for r in _RECIPES[:8])


def build_parts(name: str) -> Parts:
    """The convex parts of builtin object ``name`` [m], in the object's own frame (z up).

    Raises:
        KeyError: ``name`` is not a builtin recipe (callers check against the catalog first).
    """
    parts = BUILTIN_RECIPES[name].build()
    for part in parts:
        part.vertices.flags.writeable = False
        assert np.isfinite(part.vertices).all()
    return parts
