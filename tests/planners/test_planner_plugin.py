"""Third-party planner discovery, for real: build and pip-install a plugin into a throwaway venv.

The plugin is the complete example of ``docs/writing_a_planner.md`` (its code blocks are
extracted), so the documentation is tested too. The venv is created from this interpreter and
sees this environment's packages (grasp-type-bench included) through a ``.pth`` file; the plugin
is installed with ``pip install --no-deps --no-build-isolation --no-index`` so the test runs
offline. A second plugin that reuses the built-in name must make the registry raise.
"""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
import sysconfig
import textwrap
from pathlib import Path

import numpy as np
import pytest

DOC = Path(__file__).resolve().parents[2] / "docs" / "writing_a_planner.md"
BLOCK = re.compile(r"<!-- example: (?P<path>\S+) -->\s*```\w+\n(?P<body>.*?)```", re.S)


def _needs_wheel_builder() -> None:
    # setuptools < 70.1 builds wheels with the separate `wheel` package (test extra).
    import setuptools

    major, minor = (int(p) for p in setuptools.__version__.split(".")[:2])
    if (major, minor) < (70, 1):
        pytest.importorskip(
            "wheel", reason="building the plugin offline needs `wheel` (test extra)"
        )


def _run(cmd: list[str], **kw) -> subprocess.CompletedProcess[str]:
    env = {**os.environ, "PIP_DISABLE_PIP_VERSION_CHECK": "1", "PIP_NO_INPUT": "1"}
    return subprocess.run(cmd, capture_output=True, text=True, timeout=120, env=env, **kw)


def _pip_install(python: str, package: Path) -> None:
    cmd = [python, "-m", "pip", "install", "--no-deps", "--no-build-isolation", "--no-index"]
    out = _run([*cmd, str(package)])
    assert out.returncode == 0, out.stdout + out.stderr


def _write_doc_example(root: Path) -> Path:
    blocks = {m["path"]: m["body"] for m in BLOCK.finditer(DOC.read_text())}
    assert set(blocks) == {"my_planner/planner.py", "pyproject.toml"}, sorted(blocks)
    pkg = root / "my-grasp-planner"
    for rel, body in blocks.items():
        (pkg / rel).parent.mkdir(parents=True, exist_ok=True)
        (pkg / rel).write_text(body)
    (pkg / "my_planner" / "__init__.py").write_text("")
    return pkg


def _write_duplicate(root: Path) -> Path:
    pkg = root / "dup-planner"
    (pkg / "dup_planner").mkdir(parents=True)
    (pkg / "dup_planner" / "__init__.py").write_text("class Dup:\n    pass\n")
    (pkg / "pyproject.toml").write_text(
        textwrap.dedent(
            """\
            [build-system]
            requires = ["setuptools>=61"]
            build-backend = "setuptools.build_meta"
            [project]
            name = "dup-planner"
            version = "1.0"
            [project.entry-points."grasp_type_bench.planners"]
            heuristic = "dup_planner:Dup"
            [tool.setuptools]
            packages = ["dup_planner"]
            """
        )
    )
    return pkg


def _make_venv(root: Path) -> str:
    venv = root / "venv"
    out = _run([sys.executable, "-m", "venv", "--without-pip", str(venv)])
    assert out.returncode == 0, out.stderr
    python = str(venv / "bin" / "python")
    purelib = _run([python, "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"])
    # See this environment's packages (grasp-type-bench, numpy, pip, setuptools, ...).
    parent = sysconfig.get_paths()["purelib"]
    Path(purelib.stdout.strip(), "_parent_env.pth").write_text(
        f"import site; site.addsitedir({parent!r})\n"
    )
    return python


SCRIPT = """
import json, sys
import numpy as np
from grasp_type_bench.planners import available_planners, make_planner
infos = {i.name: i for i in available_planners()}
info = infos["top-down"]
obs = dict(np.load(sys.argv[1]))
planner = make_planner("top-down", standoff=0.04, jitter=0.01)
planner.reset(7)
plan = planner.plan(obs, "power")
planner.reset(7)
again = planner.plan(obs, "power")
print(json.dumps({
    "names": sorted(infos),
    "distribution": info.distribution,
    "version": info.version,
    "target": info.target,
    "types": [t.label for t in info.supported_types],
    "module": type(planner).__module__,
    "action": {k: np.asarray(v).tolist() for k, v in plan.to_action().items()},
    "repeat": bool(np.array_equal(plan.palm_pose, again.palm_pose)),
}))
"""


@pytest.mark.slow
def test_installed_plugin_is_discovered_and_runs(tmp_path: Path, standard_observation) -> None:
    _needs_wheel_builder()
    python = _make_venv(tmp_path)
    _pip_install(python, _write_doc_example(tmp_path))
    obs_file = tmp_path / "obs.npz"
    np.savez(obs_file, **standard_observation)

    out = _run([python, "-c", SCRIPT, str(obs_file)], cwd=tmp_path)
    assert out.returncode == 0, out.stderr
    result = json.loads(out.stdout)
    assert "heuristic" in result["names"] and "top-down" in result["names"]
    assert result["distribution"] == "my-grasp-planner"
    assert result["version"] == "0.1.0"
    assert result["target"] == "my_planner.planner:TopDownPlanner"
    assert result["types"] == ["precision", "power"]
    assert result["module"] == "my_planner.planner"
    assert result["repeat"]
    action = result["action"]
    assert action["grasp_type"] == 1
    # 4 cm above the 15 cm box's top (z = 0.59 + 0.15), within perception's accuracy.
    assert action["palm_pose"][2] == pytest.approx(0.59 + 0.15 + 0.04, abs=0.01)

    # The CLI lists it with its distribution.
    out = _run([python, "-m", "grasp_type_bench.cli", "planners"], cwd=tmp_path)
    assert out.returncode == 0, out.stderr
    rows = [line.split() for line in out.stdout.splitlines()[2:]]
    assert ["top-down", "0.1.0", "precision,power", "my-grasp-planner"] in rows
    assert ["heuristic", "1.0.0", "precision,power", "grasp-type-bench"] in rows

    # A second plugin that takes the built-in's name: both targets are named.
    _pip_install(python, _write_duplicate(tmp_path))
    out = _run([python, "-m", "grasp_type_bench.cli", "planners"], cwd=tmp_path)
    assert out.returncode == 1
    assert (
        "grasp-type-bench planners: error: planner name 'heuristic' is registered twice: "
        "grasp_type_bench.planners.heuristic:HeuristicPlanner (from grasp-type-bench) and "
        "dup_planner:Dup (from dup-planner); rename one of them"
    ) in out.stderr
