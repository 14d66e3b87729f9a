"""Paper numbers (checked against the paper's figure source) and object label mapping."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from grasp_type_bench.bench.paper_results import (
    PAPER_CORRECT_EXECUTION,
    PAPER_OBJECT_LABELS,
    PAPER_ROW_LEGENDS,
    PAPER_SUCCESS,
    object_labels,
)
from grasp_type_bench.errors import ConfigError

PAPER_TEX = (
    Path(__file__).resolve().parents[3] / "shared" / "papers" / "lu_hermans_2019_grasp_type.tex"
)


def _figure_rows(tex: str, ylabel: str) -> list[dict[str, float]]:
    start = tex.index(f"ylabel={{{ylabel}}}")
    block = tex[start : tex.index(r"\end{axis}", start)]
    rows = []
    for coords in re.findall(r"coordinates\s*\{(.*?)\};", block, flags=re.S):
        pairs = re.findall(r"\(([^,()]+),\s*([0-9.]+)\)", coords)
        rows.append({label.strip(): float(value) for label, value in pairs})
    return rows


@pytest.mark.skipif(not PAPER_TEX.is_file(), reason=f"paper source not found at {PAPER_TEX}")
@pytest.mark.parametrize(
    ("ylabel", "table"),
    [
        ("Success Rate (\\%)", PAPER_SUCCESS),
        ("Correct Execution Rate (\\%)", PAPER_CORRECT_EXECUTION),
    ],
)
def test_numbers_match_the_paper_figures(ylabel: str, table: dict) -> None:
    rows = _figure_rows(PAPER_TEX.read_text(), ylabel)
    assert len(rows) == 6
    # The figures' legend order is the order of PAPER_ROW_LEGENDS.
    assert [table[key] for key in PAPER_ROW_LEGENDS] == rows
    assert list(rows[0]) == [*PAPER_OBJECT_LABELS, "All"]


def test_reference_rows_match_reference_md_section_7() -> None:
    alls = {
        key: (PAPER_SUCCESS[key]["All"], PAPER_CORRECT_EXECUTION[key]["All"])
        for key in PAPER_SUCCESS
    }
    assert alls == {
        ("type-aware", "precision"): (82.5, 95.0),
        ("type-aware", "power"): (100.0, 100.0),
        ("type-free", "precision"): (30.0, 52.5),
        ("type-free", "power"): (80.0, 87.5),
        ("heuristic", "precision"): (20.0, 70.0),
        ("heuristic", "power"): (35.4, 87.5),
    }


def test_object_ids_map_to_paper_labels() -> None:
    ids = [
        "073-a_lego_duplo",
        "006_mustard_bottle",
        "019_pitcher_base",
        "001_chips_can",
        "021_bleach_cleanser",
        "072-a_toy_airplane",
        "builtin/juice_box",
        "builtin/drano_max_gel",
        "builtin/mug",
    ]
    labels = object_labels(ids)
    assert [labels[i] for i in ids] == [*PAPER_OBJECT_LABELS, "builtin/mug"]
    assert (
        object_labels(["builtin/max_gel_bottle", "builtin/box"])["builtin/max_gel_bottle"]
        == "Max gel"
    )


def test_label_overrides_and_conflicts() -> None:
    assert object_labels(["x1", "x2"], {"x1": "Lego"}) == {"x1": "Lego", "x2": "x2"}
    with pytest.raises(ConfigError) as info:
        object_labels(["073-a_lego_duplo", "073-b_lego_duplo"])
    assert str(info.value) == (
        "objects '073-a_lego_duplo' and '073-b_lego_duplo' both map to the label 'Lego'; give one "
        "of them another label (overrides / --object-label ID=LABEL)"
    )
    with pytest.raises(ConfigError, match=r"label overrides for unknown objects \['nope'\]"):
        object_labels(["x1"], {"nope": "Lego"})
