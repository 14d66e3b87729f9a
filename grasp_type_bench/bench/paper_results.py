"""The paper's real-robot results and the mapping of our object ids to the paper's labels.

Numbers are the bar coordinates of the two figures of Lu & Hermans 2019 (Sec. IV-B): the
success-rate figure (``fig:real_suc_rate``) and the correct-execution figure
(``fig:real_suc_wrong_type``), 8 objects × 5 poses = 40 real-robot trials per row. They are
reference data transcribed once; a test re-reads them from the paper's source when it is present.
The heuristic-power success bars (33, 38, 23, ...) are not multiples of 20 % although each object
had 5 trials: they are copied as published.
"""

from __future__ import annotations

from collections.abc import Collection, Mapping, Sequence

from grasp_type_bench.errors import ConfigError

__all__ = [
    "DEFAULT_LABEL_PATTERNS",
    "PAPER_CORRECT_EXECUTION",
    "PAPER_OBJECT_LABELS",
    "PAPER_PLANNERS",
    "PAPER_ROW_LEGENDS",
    "PAPER_SUCCESS",
    "STAND_IN_SUFFIX",
    "object_labels",
    "paper_label",
    "paper_value",
]

#: Object columns of the paper's figures, in order (the last is the pooled "All").
PAPER_OBJECT_LABELS: tuple[str, ...] = (
    "Lego",
    "Mustard",
    "Pitcher",
    "Pringles",
    "Soft scrub",
    "Toy plane",
    "Juice box",
    "Max gel",
)

#: Our planner names that have a row in the paper, in the paper's order.
PAPER_PLANNERS: tuple[str, ...] = ("type-aware", "type-free", "heuristic")

#: The figures' legend text of each (planner, type) row.
PAPER_ROW_LEGENDS: dict[tuple[str, str], str] = {
    ("type-aware", "precision"): "Precision",
    ("type-aware", "power"): "Power",
    ("type-free", "precision"): "Type-free precision",
    ("type-free", "power"): "Type-free power",
    ("heuristic", "precision"): "Heuristic precision",
    ("heuristic", "power"): "Heuristic power",
}

_COLUMNS = (*PAPER_OBJECT_LABELS, "All")


def _row(*values: float) -> dict[str, float]:
    assert len(values) == len(_COLUMNS)
    return dict(zip(_COLUMNS, (float(v) for v in values), strict=True))


#: Success rate [%] (successful lift with the planned type), paper figure ``fig:real_suc_rate``.
PAPER_SUCCESS: dict[tuple[str, str], dict[str, float]] = {
    ("type-aware", "precision"): _row(60, 100, 80, 100, 100, 40, 100, 80, 82.5),
    ("type-aware", "power"): _row(100, 100, 100, 100, 100, 100, 100, 100, 100),
    ("type-free", "precision"): _row(0, 20, 80, 0, 40, 0, 60, 40, 30),
    ("type-free", "power"): _row(100, 80, 80, 80, 100, 80, 60, 60, 80),
    ("heuristic", "precision"): _row(0, 20, 20, 20, 0, 0, 60, 40, 20),
    ("heuristic", "power"): _row(33, 38, 23, 43, 46, 40, 20, 40, 35.4),
}

#: Correct-execution rate [%], paper figure ``fig:real_suc_wrong_type``.
PAPER_CORRECT_EXECUTION: dict[tuple[str, str], dict[str, float]] = {
    ("type-aware", "precision"): _row(100, 100, 100, 100, 100, 60, 100, 100, 95),
    ("type-aware", "power"): _row(100, 100, 100, 100, 100, 100, 100, 100, 100),
    ("type-free", "precision"): _row(80, 40, 80, 40, 40, 20, 60, 60, 52.5),
    ("type-free", "power"): _row(100, 100, 80, 80, 100, 100, 60, 80, 87.5),
    ("heuristic", "precision"): _row(40, 80, 100, 80, 20, 80, 80, 80, 70),
    ("heuristic", "power"): _row(100, 100, 100, 100, 100, 80, 40, 80, 87.5),
}

#: Substrings of object ids (lower case) and the paper label they map to, tried in order.
#: They cover the YCB ids (``006_mustard_bottle``, ``019_pitcher_base``, ``001_chips_can``,
#: ``021_bleach_cleanser``, ``072-a_toy_airplane``, ``073-*_lego_duplo``) and the built-in
#: stand-ins (``builtin/...``) of the juice box and the Drano Max Gel bottle.
DEFAULT_LABEL_PATTERNS: tuple[tuple[str, str], ...] = (
    ("lego", "Lego"),
    ("mustard", "Mustard"),
    ("pitcher", "Pitcher"),
    ("chips", "Pringles"),
    ("pringles", "Pringles"),
    ("bleach", "Soft scrub"),
    ("soft_scrub", "Soft scrub"),
    ("airplane", "Toy plane"),
    ("toy_plane", "Toy plane"),
    ("juice", "Juice box"),
    ("drano", "Max gel"),
    ("max_gel", "Max gel"),
    ("maxgel", "Max gel"),
)


#: Suffix of the label of a built-in model standing in for a paper object.
STAND_IN_SUFFIX = " (stand-in)"


def paper_label(label: str) -> str:
    """The paper's column of a label (a stand-in's label without :data:`STAND_IN_SUFFIX`)."""
    return label[: -len(STAND_IN_SUFFIX)] if label.endswith(STAND_IN_SUFFIX) else label


def object_labels(
    object_ids: Sequence[str],
    overrides: Mapping[str, str] | None = None,
    stand_ins: Collection[str] = (),
    patterns: bool = True,
) -> dict[str, str]:
    """Table label of every object id: paper labels where recognised, else the id itself.

    Args:
        object_ids: Object ids of a protocol.
        overrides: ``{object_id: label}`` taking precedence over the substring patterns.
        stand_ins: Ids of built-in models (not the real objects): a paper label they get is
            marked ``"Juice box (stand-in)"``, so they are not read as the paper's objects.
        patterns: Map ids to paper labels by :data:`DEFAULT_LABEL_PATTERNS` (off: every object
            keeps its id, e.g. for a protocol beyond the paper's objects).

    Raises:
        ConfigError: Two ids would get the same label, or an override names an unknown id.
    """
    overrides = dict(overrides or {})
    unknown = sorted(set(overrides) - set(object_ids))
    if unknown:
        raise ConfigError(
            f"label overrides for unknown objects {unknown}; objects: {list(object_ids)}"
        )
    labels: dict[str, str] = {}
    for object_id in object_ids:
        if object_id in overrides:
            labels[object_id] = overrides[object_id]
            continue
        lowered = object_id.lower()
        found = next((lab for pat, lab in DEFAULT_LABEL_PATTERNS if pat in lowered), None)
        if found is None or not patterns:
            labels[object_id] = object_id
        else:
            labels[object_id] = found + (STAND_IN_SUFFIX if object_id in stand_ins else "")
    seen: dict[str, str] = {}
    for object_id, label in labels.items():
        if label in seen or label == "All":
            other = seen.get(label, "the pooled column")
            raise ConfigError(
                f"objects {other!r} and {object_id!r} both map to the label {label!r}; "
                "give one of them another label (overrides / --object-label ID=LABEL)"
            )
        seen[label] = object_id
    return labels


def paper_value(
    table: Mapping[tuple[str, str], Mapping[str, float]], planner: str, grasp_type: str, label: str
) -> float | None:
    """The paper's number for a row and column [%], or None when the paper has none.

    A stand-in's column (``"Juice box (stand-in)"``) gets the paper's number of the real object.
    """
    return table.get((planner, grasp_type), {}).get(paper_label(label))
