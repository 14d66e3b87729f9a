"""The mutation check's bugs still apply: each mutant's original text occurs once in its file.

``tools/mutants.py`` refuses to run a stale mutant; this keeps an edit of the package from
silently retiring one (the full check takes minutes and is run by hand)."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def _mutants():
    spec = importlib.util.spec_from_file_location("_mutants_tool", ROOT / "tools" / "mutants.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # its dataclasses look their module up
    spec.loader.exec_module(module)
    return module


TOOL = _mutants()


@pytest.mark.parametrize("mutant", TOOL.MUTANTS, ids=lambda m: m.id)
def test_every_mutant_applies_to_the_current_code(mutant) -> None:
    assert TOOL._check(ROOT, mutant) == ""
    for test in mutant.tests:  # its tests exist
        assert (ROOT / test.split("::")[0]).is_file(), test
