"""Golden model structure: counts, names, limits, assets found from anywhere."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import mujoco
import numpy as np
import pytest

from grasp_type_bench.paths import asset_path
from grasp_type_bench.sim import constants as C
from grasp_type_bench.sim.primitives import PrimitiveObject
from grasp_type_bench.sim.scene import build_model


@pytest.fixture(scope="module")
def arm_model() -> mujoco.MjModel:
    return build_model()


def test_golden_counts_arm(arm_model: mujoco.MjModel) -> None:
    m = arm_model
    assert (m.nq, m.nv, m.nu, m.nbody, m.ncam, m.njnt) == (23, 23, 23, 29, 1, 23)


def test_golden_counts_with_object_and_floating() -> None:
    m = build_model(PrimitiveObject())
    assert (m.nq, m.nv, m.nu, m.nbody) == (30, 29, 23, 30)
    f = build_model(PrimitiveObject(), arm=False)
    assert (f.nq, f.nv, f.nu, f.nbody, f.nmocap, f.neq) == (30, 28, 16, 24, 1, 1)


def test_every_element_named(arm_model: mujoco.MjModel) -> None:
    m = arm_model
    for kind, count in (
        (mujoco.mjtObj.mjOBJ_JOINT, m.njnt),
        (mujoco.mjtObj.mjOBJ_ACTUATOR, m.nu),
        (mujoco.mjtObj.mjOBJ_SITE, m.nsite),
        (mujoco.mjtObj.mjOBJ_CAMERA, m.ncam),
    ):
        names = [mujoco.mj_id2name(m, kind, i) for i in range(count)]
        assert all(names), f"unnamed {kind}: {names}"
    joints = [m.joint(i).name for i in range(m.njnt)]
    assert joints == [*C.ARM_JOINTS, *C.HAND_JOINTS]
    assert [m.actuator(i).name for i in range(m.nu)] == [*C.ARM_ACTUATORS, *C.HAND_ACTUATORS]
    for site in (C.PALM_SITE, C.FLANGE_SITE, *C.FINGERTIP_SITES):
        assert m.site(site).id >= 0
    assert m.camera(C.CAMERA).id >= 0


def _facts(source_tree: Path | None, name: str) -> Path | None:
    """An original robot facts file beside the YCB data root, if there."""
    path = None if source_tree is None else source_tree / "assets" / "robots" / name
    return path if path is not None and path.is_file() else None


def test_hand_limits_equal_facts(arm_model: mujoco.MjModel, source_tree: Path | None) -> None:
    shipped = json.loads(asset_path("robots", "allegro_limits.json").read_text())["urdf_limits"]
    for name, joint in zip(shipped, C.HAND_JOINTS, strict=True):
        assert joint.endswith(name)
        np.testing.assert_array_equal(arm_model.joint(joint).range, shipped[name])
        actuator = arm_model.actuator(joint)
        np.testing.assert_array_equal(actuator.ctrlrange, shipped[name])
    facts = _facts(source_tree, "allegro_facts.json")
    if facts is not None:  # the original facts file (development and CI machines)
        urdf = json.loads(facts.read_text())["joint_limits_all16_urdf"]
        np.testing.assert_array_equal(C.HAND_JOINT_LIMITS, np.array(list(urdf.values())))


def test_arm_limits_equal_facts(arm_model: mujoco.MjModel, source_tree: Path | None) -> None:
    expected = C.arm_joint_limits()
    for k, joint in enumerate(C.ARM_JOINTS):
        np.testing.assert_allclose(arm_model.joint(joint).range, expected[k], atol=1e-12)
    facts = _facts(source_tree, "lbr4_facts.json")
    if facts is not None:
        chain = json.loads(facts.read_text())["chain"]
        for k, link in enumerate(chain):
            np.testing.assert_allclose(
                np.rad2deg(arm_model.joint(C.ARM_JOINTS[k]).range), link["limit_deg"], atol=1e-9
            )
            body = arm_model.body(C.ARM_BODIES[k + 1])
            np.testing.assert_allclose(arm_model.body_pos[body.id], link["xyz"], atol=1e-12)
        masses = json.loads(facts.read_text())["link_masses_urdf"]
        for k in range(8):
            assert arm_model.body(C.ARM_BODIES[k]).mass[0] == pytest.approx(masses[f"link_{k}"])


def test_hand_mass_matches_wonik_v4(arm_model: mujoco.MjModel) -> None:
    total = sum(arm_model.body(b).mass[0] for b in C.HAND_BODIES)
    assert total == pytest.approx(0.9549, abs=1e-6)


def test_scene_builds_from_any_working_directory(tmp_path: Path) -> None:
    code = (
        "from grasp_type_bench.sim.scene import build_model; m = build_model(); print(m.nq, m.nu)"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], cwd=tmp_path, capture_output=True, text=True, check=True
    )
    assert out.stdout.split() == ["23", "23"]
