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

PAPER_TEX = Path("papers") / "lu_hermans_2019_grasp_type.tex"  # in the source tree


def _figure_rows(tex: str, ylabel: str) -> list[dict[str, float]]:
    start = tex.index(f"ylabel={{{ylabel}}}")
    block = tex[start : tex.index(r"\end{axis}", start)]
    rows = []
    for coords in re.findall(r"coordinates\s*\{(.*?)\};", block, flags=re.S):
        pairs = re.findall(r"\(([^,()]+),\s*([0-9.]+)\)", coords)
        rows.append({label.strip(): float(value) for label, value in pairs})
    return rows


@pytest.mark.parametrize(
    ("ylabel", "table"),
    [
        ("Success Rate (\\%)", PAPER_SUCCESS),
        ("Correct Execution Rate (\\%)", PAPER_CORRECT_EXECUTION),
    ],
)
def test_numbers_match_the_paper_figures(
    ylabel: str, table: dict, source_tree: Path | None
) -> None:
    tex = None if source_tree is None else source_tree / PAPER_TEX
    if tex is None or not tex.is_file():
        pytest.skip(f"the paper's source ({PAPER_TEX}) is not beside $GRASP_TYPE_BENCH_YCB")
    rows = _figure_rows(tex.read_text(), ylabel)
    assert len(rows) == 6
    # The figures' legend order is the order of PAPER_ROW_LEGENDS.
    assert [table[key] for key in PAPER_ROW_LEGENDS] == rows
    assert list(rows[0]) == [*PAPER_OBJECT_LABELS, "All"]


@pytest.mark.parametrize("table", [PAPER_SUCCESS, PAPER_CORRECT_EXECUTION])
def test_each_rows_all_column_is_the_mean_over_the_objects(table: dict) -> None:
    # The paper's "All" pools 5 trials per object: the mean of the object columns (as printed,
    # to 0.1 %), so a mistyped object or "All" entry shows up here without the paper's source.
    assert set(table) == set(PAPER_ROW_LEGENDS)
    for key, row in table.items():
        assert list(row) == [*PAPER_OBJECT_LABELS, "All"], key
        mean = sum(row[label] for label in PAPER_OBJECT_LABELS) / len(PAPER_OBJECT_LABELS)
        assert row["All"] == pytest.approx(mean, abs=0.05), key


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
