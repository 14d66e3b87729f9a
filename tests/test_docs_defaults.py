"""The defaults the docs state, checked against the code: the tables are parsed (by their header
row, so reordered or added columns and rows still parse) and every value compared."""

from __future__ import annotations

import ast
import dataclasses
import inspect
import re
from pathlib import Path
from typing import Any

import pytest

from grasp_type_bench.bench.protocol import get_protocol
from grasp_type_bench.envs.grasp_type_env import GraspTypeEnv
from grasp_type_bench.sim.physics import DEFAULT_PHYSICS, PhysicsProtocol
from grasp_type_bench.sim.trial_config import TrialConfig

DOCS = Path(__file__).resolve().parents[1] / "docs"


def table(doc: str, first: str, column: str) -> dict[str, str]:
    """``{name: cell}`` of the Markdown table in ``doc`` whose header starts with ``first``, for
    the column whose header contains ``column``; each name cell may list several `names`."""
    lines = (DOCS / doc).read_text().splitlines()
    for i, line in enumerate(lines):
        cells = _cells(line)
        if cells and cells[0] == first and any(column in c for c in cells):
            index = next(k for k, c in enumerate(cells) if column in c)
            rows: dict[str, str] = {}
            for row in lines[i + 2 :]:
                values = _cells(row)
                if not values:
                    break
                for name in re.findall(r"`([^`]+)`", values[0]):
                    rows[name] = values[index]
            return rows
    raise AssertionError(f"docs/{doc}: no table with header {first!r} and column {column!r}")


def _cells(line: str) -> list[str]:
    line = line.strip()
    if not line.startswith("|"):
        return []
    return [c.strip() for c in line.strip("|").split("|")]


def value(cell: str) -> Any:
    """A documented value: a Python literal in backticks, maybe followed by a unit (``0.005`` s),
    or a bare word (``implicitfast``)."""
    found = re.search(r"`([^`]*)`", cell)
    text = (found.group(1) if found else cell).strip()
    try:
        return _plain(ast.literal_eval(text))
    except (ValueError, SyntaxError):
        return text


def _plain(x: Any) -> Any:
    """Tuples as lists (JSON-like), so a documented tuple equals a stored list and vice versa."""
    if isinstance(x, (tuple, list)):
        return [_plain(v) for v in x]
    if isinstance(x, dict):
        return {k: _plain(v) for k, v in x.items()}
    return x


def _flat(config: Any, prefix: str = "") -> dict[str, Any]:
    out: dict[str, Any] = {}
    for f in dataclasses.fields(config):
        v = getattr(config, f.name)
        if dataclasses.is_dataclass(v):
            out.update(_flat(v, f"{prefix}{f.name}."))
        else:
            out[f"{prefix}{f.name}"] = _plain(v)
    return out


def test_env_kwargs_table_matches_the_env_signature() -> None:
    documented = table("env.md", "kwarg", "default")
    params = {
        name: p.default
        for name, p in inspect.signature(GraspTypeEnv.__init__).parameters.items()
        if name != "self"
    }
    assert set(documented) == set(params)  # every kwarg documented, none invented
    for name, default in params.items():
        assert value(documented[name]) == _plain(default), name


def test_trial_settings_table_matches_trial_config() -> None:
    documented = {k: value(v) for k, v in table("env.md", "field", "default").items()}
    assert documented == _flat(TrialConfig())


def test_physics_fields_table_matches_the_default_protocol() -> None:
    documented = table("physics.md", "field", "(default)")
    defaults = PhysicsProtocol().to_dict()
    assert DEFAULT_PHYSICS.to_dict() == defaults
    assert set(documented) == set(defaults)
    for name, default in defaults.items():
        assert value(documented[name]) == _plain(default), name


@pytest.mark.parametrize(
    ("field", "get"),
    [
        ("name", lambda p: [p.name, p.version]),
        ("poses_per_object", lambda p: p.poses_per_object),
        ("trials_per_cell", lambda p: p.trials_per_cell),
        ("base_seed", lambda p: p.base_seed),
        ("physics_protocol", lambda p: p.physics_protocol),
        ("env_id", lambda p: p.env_id),
        ("object_set", lambda p: p.object_set),
    ],
)
def test_benchmark_protocol_table_matches_the_paper_protocol(field: str, get: Any) -> None:
    cell = table("benchmark.md", "field", "`paper`")[field]
    paper = get_protocol("paper")
    if field == "name":  # "`paper`, 4"
        name, version = (c.strip(" `") for c in cell.split(","))
        assert [name, int(version)] == get(paper)
    else:
        assert value(cell) == get(paper), field
