"""Catalog and object sets: contents, invariants, error texts."""

from __future__ import annotations

import pytest

from grasp_type_bench.objects import (
    OBJECT_SETS,
    UnknownObjectError,
    catalog,
    get_entry,
    load_object,
    object_set,
)


def test_paper_set_is_the_papers_eight_objects() -> None:
    assert object_set("paper") == (
        "073-a_lego_duplo",
        "006_mustard_bottle",
        "019_pitcher_base",
        "001_chips_can",
        "021_bleach_cleanser",
        "072-a_toy_airplane",
        "builtin/orange_juice_box",
        "builtin/drano_max_gel",
    )
    assert len(object_set("builtin-paper")) == 8


def test_sets_are_disjoint_where_they_must_be() -> None:
    train = set(object_set("ycb-train"))
    assert len(train) == 28
    assert not train & set(object_set("paper"))
    # Loose parts of the paper's airplane and lego kits are not training objects either.
    assert not any(i.startswith(("072-", "073-")) for i in train)
    assert len(object_set("builtin-train")) >= 24
    assert not set(object_set("builtin-train")) & set(object_set("builtin-paper"))


def test_every_set_member_has_an_entry_with_a_mass_rule() -> None:
    entries = catalog()
    for name, ids in OBJECT_SETS.items():
        assert len(set(ids)) == len(ids), name
        for object_id in ids:
            entry = entries[object_id]
            assert entry.mass is None or 0.001 < entry.mass < 2.0, object_id
            assert entry.mass_source, object_id


def test_chips_can_is_a_cylinder_of_its_real_size() -> None:
    asset = load_object("001_chips_can")
    assert asset.mass == pytest.approx(0.205)
    assert asset.extents == pytest.approx([0.075, 0.075, 0.25], abs=1e-4)
    assert asset.entry.source == "builtin"


def test_documented_shapes_say_they_are_documented_shapes() -> None:
    for object_id in ("builtin/orange_juice_box", "builtin/drano_max_gel"):
        entry = get_entry(object_id)
        assert "documented shape" in entry.notes and "no public mesh" in entry.notes
        asset = load_object(object_id)
        # mass = volume x 100 kg/m^3, the paper's default density
        assert asset.mass == pytest.approx(asset.provenance["volume_m3"] * 100.0)
        assert 0.05 < asset.mass < 0.5


def test_builtin_objects_are_household_sized_and_deterministic() -> None:
    for object_id in object_set("builtin-train") + object_set("builtin-paper"):
        asset = load_object(object_id)
        assert 0.03 <= asset.extents.max() <= 0.35, (object_id, asset.extents)
        assert asset.extents.min() >= 0.012, (object_id, asset.extents)
    from grasp_type_bench.objects.builtin import build_parts

    a, b = build_parts("mug"), build_parts("mug")
    assert all((x.vertices == y.vertices).all() for x, y in zip(a, b, strict=True))


def test_builtin_parts_do_not_overlap_so_volume_is_true() -> None:
    # A mug's enclosed volume: base disc + wall ring + handle; the cavity stays empty.
    import numpy as np

    asset = load_object("builtin/mug")
    r, h, wall, base = 0.04, 0.095, 0.005, 0.006
    body = np.pi * r**2 * base + np.pi * (r**2 - (r - wall) ** 2) * (h - base)
    assert body < asset.provenance["volume_m3"] < 1.5 * body
    assert len(asset.hulls) > 10  # wall sectors + handle segments keep the cavity open


def test_unknown_set_message() -> None:
    with pytest.raises(UnknownObjectError) as info:
        object_set("papr")
    assert str(info.value) == (
        "unknown object set 'papr'; known sets: paper, ycb-train, builtin-paper, builtin-train. "
        "Did you mean 'paper'?"
    )


def test_unknown_object_message_has_did_you_mean() -> None:
    with pytest.raises(UnknownObjectError) as info:
        get_entry("006_mustard_botle")
    text = str(info.value)
    assert text.startswith(
        "unknown object id '006_mustard_botle'. Did you mean '006_mustard_bottle'"
    )
    assert "grasp-type-bench objects" in text and "bigbird/<name>" in text


def test_every_ycb_mesh_loads_passes_the_checks_and_matches_the_catalog(ycb_root) -> None:
    # one pass over all 43 scans: the loader's validation (closed surface, origin at the object)
    # and the stated-mass check refuse none of them, and the catalog's sizes are theirs
    from grasp_type_bench.objects import find_ycb_mesh, load_mesh
    from grasp_type_bench.objects.mesh import check_mass

    ids = [i for i, e in catalog().items() if e.source == "ycb"]
    assert len(ids) == 43
    for object_id in ids:
        entry = get_entry(object_id)
        mesh = load_mesh(find_ycb_mesh(object_id, ycb_root))
        assert entry.mass is not None
        check_mass(mesh, entry.mass, object_id)
        assert mesh.extents == pytest.approx(entry.size, abs=1.5e-3), object_id
