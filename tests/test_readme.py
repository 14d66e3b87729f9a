"""The README's Python snippet runs as pasted (in a fresh interpreter, from another directory)."""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

README = Path(__file__).resolve().parents[1] / "README.md"


def test_readme_python_block_runs(tmp_path: Path) -> None:
    blocks = re.findall(r"```python\n(.*?)```", README.read_text(encoding="utf-8"), re.DOTALL)
    assert len(blocks) == 1, "the README has one Python block"
    env = {k: v for k, v in os.environ.items() if k != "GRASP_TYPE_BENCH_YCB"}
    proc = subprocess.run(
        [sys.executable, "-c", blocks[0]],
        capture_output=True,
        text=True,
        cwd=tmp_path,
        env=env,
        timeout=300,
    )
    assert proc.returncode == 0, proc.stderr[-3000:]
    lift, executed, reason = proc.stdout.split()
    assert lift in ("True", "False") and executed in ("precision", "power", "none")
    assert reason in ("none", "unreachable", "approach_collision", "no_contact", "lift_failed",
                      "wrong_type", "sim_unstable")  # fmt: skip
