"""``grasp-type-bench --help`` stays fast: building the parser loads none of the heavy libraries.

The stage packages re-export their names lazily (PEP 562 ``__getattr__``) and the subcommands
import their implementation inside the command functions. Each check runs in a fresh interpreter,
since this test process has long since imported everything.
"""

from __future__ import annotations

import json
import subprocess
import sys
import textwrap

#: Libraries the CLI must not import to build its parser (each costs 0.1-0.6 s).
HEAVY_MODULES = (
    "trimesh",
    "sklearn",
    "coacd",
    "scipy.optimize",
    "scipy.spatial",
    "matplotlib",
    "mujoco",
)


def _run(code: str) -> str:
    proc = subprocess.run(
        [sys.executable, "-c", textwrap.dedent(code)],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.returncode == 0, proc.stderr[-3000:]
    return proc.stdout


def test_building_the_parser_imports_no_heavy_module() -> None:
    out = _run(
        f"""
        import json, sys
        import grasp_type_bench.cli

        parser = grasp_type_bench.cli.build_parser()
        parser.format_help()
        for action in parser._subparsers._group_actions:
            for sub in action.choices.values():
                sub.format_help()
        print(json.dumps([m for m in {HEAVY_MODULES!r} if m in sys.modules]))
        """
    )
    assert json.loads(out) == []


def test_lazy_reexports_resolve_to_the_defining_modules() -> None:
    out = _run(
        """
        import json
        import grasp_type_bench.objects.loader  # binds the catalog submodule on the package
        import grasp_type_bench.bench
        import grasp_type_bench.learning
        import grasp_type_bench.objects
        import grasp_type_bench.planners
        from grasp_type_bench.objects import OBJECT_SETS, catalog, load_object
        from grasp_type_bench.objects.catalog import catalog as catalog_function

        bad = []
        for pkg in (
            grasp_type_bench.bench,
            grasp_type_bench.learning,
            grasp_type_bench.objects,
            grasp_type_bench.planners,
        ):
            if set(pkg._EXPORTS) != set(pkg.__all__):
                bad.append(f"{pkg.__name__}: _EXPORTS != __all__")
            for name in pkg.__all__:
                value = getattr(pkg, name)
                if name not in dir(pkg) or type(value).__name__ == "module":
                    bad.append(f"{pkg.__name__}.{name}")
        print(json.dumps({
            "bad": bad,
            "catalog_is_function": catalog is catalog_function,
            "load_object_module": load_object.__module__,
            "paper": "paper" in OBJECT_SETS,
        }))
        """
    )
    assert json.loads(out) == {
        "bad": [],
        "catalog_is_function": True,
        "load_object_module": "grasp_type_bench.objects.loader",
        "paper": True,
    }
