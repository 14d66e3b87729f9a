"""The object catalog: every known object with its source, mass and size, and the named sets.

YCB masses and bounding-box sizes restate the YCB object list (the mass sheet of the YCB Object
and Model Set, Calli et al. 2015, as redistributed in elpis-lab/ycb_dataset scripts/ycb_mass.json)
and the measured google_16k meshes. Objects without a known mass get volume x 100 kg/m^3, the
paper's default density (docs/method.md §3).
"""

from __future__ import annotations

import difflib
from dataclasses import dataclass
from typing import Literal

from grasp_type_bench.objects.builtin import BUILTIN_RECIPES, PAPER_STAND_INS
from grasp_type_bench.objects.errors import UnknownObjectError

__all__ = [
    "DEFAULT_DENSITY",
    "OBJECT_SETS",
    "CatalogEntry",
    "catalog",
    "get_entry",
    "object_set",
    "suggest",
]

#: Density used when no mass is known [kg/m^3] (paper's simulation default, docs/method.md §3).
DEFAULT_DENSITY = 100.0

Source = Literal["ycb", "bigbird", "builtin"]

YCB_MASS_SOURCE = "YCB object list (Calli et al. 2015; elpis-lab/ycb_dataset ycb_mass.json)"


@dataclass(frozen=True)
class CatalogEntry:
    """One object of the catalog.

    Attributes:
        object_id: The id passed to ``load_object`` (``006_mustard_bottle``, ``builtin/mug``).
        source: ``"ycb"`` (mesh from the YCB data root), ``"bigbird"`` or ``"builtin"`` (generated).
        mass: Mass [kg], or None: volume x :data:`DEFAULT_DENSITY` at load time.
        mass_source: Where the mass comes from.
        size: Nominal bounding-box size (x, y, z) in the mesh frame [m]; None: computed at load.
        notes: What the object is and any modelling choice.
        dataset_name: Folder name inside the data root (YCB, BigBird), or the builtin recipe name.
    """

    object_id: str
    source: Source
    mass: float | None
    mass_source: str
    size: tuple[float, float, float] | None
    notes: str
    dataset_name: str

    def __post_init__(self) -> None:
        if self.source not in ("ycb", "bigbird", "builtin"):
            raise ValueError(f"source must be ycb, bigbird or builtin, got {self.source!r}")
        if self.mass is not None and not self.mass > 0.0:
            raise ValueError(f"{self.object_id}: mass must be > 0 kg, got {self.mass}")


# (id, mass [kg], google_16k bounding-box size [m]) of the YCB objects in the pool.
_YCB: tuple[tuple[str, float, tuple[float, float, float]], ...] = (
    ("002_master_chef_can", 0.414, (0.1025, 0.1024, 0.1402)),
    ("003_cracker_box", 0.411, (0.0718, 0.1640, 0.2134)),
    ("004_sugar_box", 0.514, (0.0495, 0.0942, 0.1760)),
    ("005_tomato_soup_can", 0.349, (0.0679, 0.0677, 0.1019)),
    ("006_mustard_bottle", 0.603, (0.0972, 0.0666, 0.1913)),
    ("007_tuna_fish_can", 0.171, (0.0856, 0.0855, 0.0335)),
    ("008_pudding_box", 0.187, (0.1379, 0.1288, 0.0389)),
    ("009_gelatin_box", 0.097, (0.0894, 0.1011, 0.0301)),
    ("010_potted_meat_can", 0.37, (0.1021, 0.0601, 0.0835)),
    ("011_banana", 0.066, (0.1089, 0.1784, 0.0367)),
    ("013_apple", 0.068, (0.0755, 0.0749, 0.0719)),
    ("017_orange", 0.047, (0.0722, 0.0740, 0.0713)),
    ("019_pitcher_base", 0.178, (0.1491, 0.1448, 0.2424)),
    ("021_bleach_cleanser", 1.131, (0.1024, 0.0677, 0.2506)),
    ("022_windex_bottle", 1.022, (0.0827, 0.0954, 0.2698)),
    ("024_bowl", 0.147, (0.1615, 0.1612, 0.0550)),
    ("025_mug", 0.118, (0.1170, 0.0931, 0.0813)),
    ("026_sponge", 0.0062, (0.0791, 0.1121, 0.0190)),
    ("035_power_drill", 0.895, (0.1842, 0.1875, 0.0573)),
    ("036_wood_block", 0.729, (0.0906, 0.0899, 0.2060)),
    ("037_scissors", 0.082, (0.0961, 0.2015, 0.0157)),
    ("040_large_marker", 0.0158, (0.0210, 0.1210, 0.0189)),
    ("042_adjustable_wrench", 0.252, (0.1248, 0.1811, 0.0146)),
    ("048_hammer", 0.665, (0.1822, 0.3327, 0.0329)),
    ("050_medium_clamp", 0.059, (0.0889, 0.0768, 0.0261)),
    ("052_extra_large_clamp", 0.202, (0.2099, 0.1643, 0.0363)),
    ("054_softball", 0.191, (0.0954, 0.0962, 0.0946)),
    ("056_tennis_ball", 0.058, (0.0670, 0.0670, 0.0665)),
    ("061_foam_brick", 0.028, (0.0526, 0.0779, 0.0512)),
    ("065-g_cups", 0.028, (0.0868, 0.0877, 0.0740)),
    ("072-a_toy_airplane", 0.114, (0.2552, 0.2629, 0.1834)),
    ("072-b_toy_airplane", 0.114, (0.1203, 0.1817, 0.0593)),
    ("072-c_toy_airplane", 0.114, (0.0307, 0.0306, 0.0667)),
    ("072-d_toy_airplane", 0.114, (0.0307, 0.0307, 0.0664)),
    ("072-e_toy_airplane", 0.114, (0.0308, 0.0308, 0.0662)),
    ("073-a_lego_duplo", 0.0372, (0.0641, 0.0325, 0.0239)),
    ("073-b_lego_duplo", 0.0372, (0.0369, 0.0368, 0.0433)),
    ("073-c_lego_duplo", 0.0372, (0.0339, 0.0648, 0.0237)),
    ("073-d_lego_duplo", 0.0372, (0.0545, 0.0562, 0.0431)),
    ("073-e_lego_duplo", 0.0372, (0.0689, 0.0998, 0.0432)),
    ("073-f_lego_duplo", 0.0372, (0.0366, 0.0367, 0.0434)),
    ("073-g_lego_duplo", 0.1488, (0.1336, 0.3041, 0.0600)),
    ("077_rubiks_cube", 0.094, (0.0757, 0.0761, 0.0579)),
)

_NOTES: dict[str, str] = {
    "006_mustard_bottle": "paper test object 'mustard'",
    "019_pitcher_base": "paper test object 'pitcher'",
    "021_bleach_cleanser": "paper test object 'soft scrub'",
    "072-a_toy_airplane": (
        "paper test object 'toy plane': the fully assembled biplane (255 x 263 x 183 mm); "
        "072-b..e are its loose parts. The YCB list gives 114 g for the airplane kit"
    ),
    "073-a_lego_duplo": (
        "paper test object 'lego': one Duplo piece with a 2x4 footprint and a rounded top "
        "(64 x 32 x 24 mm), a single graspable piece of the 073 set; the YCB list gives 37.2 g "
        "per 073 item"
    ),
}

_SIBLINGS_OF_TEST = ("072-", "073-")  # parts of the paper's airplane and lego kits


def _entries() -> dict[str, CatalogEntry]:
    entries: dict[str, CatalogEntry] = {}
    for object_id, mass, size in _YCB:
        entries[object_id] = CatalogEntry(
            object_id,
            "ycb",
            mass,
            YCB_MASS_SOURCE,
            size,
            _NOTES.get(object_id, "YCB google_16k scan"),
            object_id,
        )
    chips = BUILTIN_RECIPES["chips_can"]
    entries["001_chips_can"] = CatalogEntry(
        "001_chips_can",
        "builtin",
        chips.mass,
        chips.mass_source,
        (0.075, 0.075, 0.25),
        "paper test object 'pringles': YCB 001 has no google_16k scan, so it is a generated "
        "cylinder of its real size (diameter 75 mm, height 250 mm)",
        "chips_can",
    )
    for name, recipe in BUILTIN_RECIPES.items():
        entries[f"builtin/{name}"] = CatalogEntry(
            f"builtin/{name}", "builtin", recipe.mass, recipe.mass_source, None, recipe.notes, name
        )
    return entries


_CATALOG = _entries()

_PAPER: tuple[str, ...] = (
    "073-a_lego_duplo",
    "006_mustard_bottle",
    "019_pitcher_base",
    "001_chips_can",
    "021_bleach_cleanser",
    "072-a_toy_airplane",
    "builtin/orange_juice_box",
    "builtin/drano_max_gel",
)
_TEST_IDS = {*_PAPER, *(i for i, _, _ in _YCB if i.startswith(_SIBLINGS_OF_TEST))}

#: Named object sets, in a fixed order.
OBJECT_SETS: dict[str, tuple[str, ...]] = {
    "paper": _PAPER,
    "ycb-train": tuple(i for i, _, _ in _YCB if i not in _TEST_IDS),
    "builtin-paper": tuple(f"builtin/{n}" for n in PAPER_STAND_INS),
    "builtin-train": tuple(f"builtin/{n}" for n in BUILTIN_RECIPES if n not in PAPER_STAND_INS),
}


def suggest(value: str, options: list[str] | tuple[str, ...]) -> str:
    """A ``" Did you mean ...?"`` hint (empty when nothing is close)."""
    close = difflib.get_close_matches(value, list(options), n=3, cutoff=0.5)
    return f" Did you mean {' or '.join(repr(c) for c in close)}?" if close else ""


def catalog() -> dict[str, CatalogEntry]:
    """All catalog entries by object id (a copy)."""
    return dict(_CATALOG)


def object_set(name: str) -> tuple[str, ...]:
    """The object ids of set ``name`` (paper, ycb-train, builtin-train, builtin-paper).

    Raises:
        UnknownObjectError: ``name`` is not a set; the message lists the sets.
    """
    try:
        return OBJECT_SETS[name]
    except KeyError:
        raise UnknownObjectError(
            f"unknown object set {name!r}; known sets: {', '.join(OBJECT_SETS)}."
            + suggest(name, tuple(OBJECT_SETS))
        ) from None


def get_entry(object_id: str) -> CatalogEntry:
    """The catalog entry of ``object_id``; ``bigbird/<name>`` ids get a density-mass entry.

    Raises:
        UnknownObjectError: the id is unknown; the message lists close ids and the sets.
    """
    entry = _CATALOG.get(object_id)
    if entry is not None:
        return entry
    if object_id.startswith("bigbird/") and len(object_id) > len("bigbird/"):
        name = object_id.split("/", 1)[1]
        return CatalogEntry(
            object_id,
            "bigbird",
            None,
            f"volume x {DEFAULT_DENSITY:g} kg/m^3",
            None,
            "BigBird scan (no mass list: density default)",
            name,
        )
    raise UnknownObjectError(
        f"unknown object id {object_id!r}.{suggest(object_id, tuple(_CATALOG))} Known ids: the "
        f"sets {', '.join(OBJECT_SETS)} (list them with `grasp-type-bench objects`), or "
        "'bigbird/<name>' for an object in the BigBird data root."
    )
