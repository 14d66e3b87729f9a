"""The heuristic planner on ray-cast depth images of boxes on the table (docs/method.md §4)."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from grasp_type_bench.errors import ConfigError, SegmentationError
from grasp_type_bench.grasp_types import GraspType
from grasp_type_bench.planners import HeuristicConfig, HeuristicPlanner, make_planner
from grasp_type_bench.planners.faces import candidate_faces
from grasp_type_bench.planners.heuristic_config import preshape_sampling_ranges
from grasp_type_bench.sim.constants import PRESHAPE_PLANNING_LIMITS, TABLE_TOP_Z

#: A 6 x 8 x 15 cm box, axis-aligned, at the table centre.
CENTER_XY, EXTENTS = (0.75, 0.0), (0.06, 0.08, 0.15)


@pytest.fixture(scope="module")
def upright_obs(box_observation):
    return box_observation(CENTER_XY, EXTENTS)


@pytest.fixture(scope="module")
def flat_obs(box_observation):
    """A 10 x 12 x 2 cm slab: under the 3 cm small-object height."""
    return box_observation((0.78, -0.05), (0.10, 0.12, 0.02), yaw=0.3)


def _rotation(plan) -> np.ndarray:
    q = plan.palm_pose[3:]
    return Rotation.from_quat(q, scalar_first=True).as_matrix()


def _angle_deg(a: np.ndarray, b: np.ndarray) -> float:
    cos = float(a @ b / np.linalg.norm(a) / np.linalg.norm(b))
    return float(np.degrees(np.arccos(np.clip(cos, -1.0, 1.0))))


def _true_box_distance(point: np.ndarray, yaw: float = 0.0) -> float:
    """Distance from a point outside the true box (CENTER_XY, EXTENTS, yaw) to its surface [m]."""
    center = np.array([*CENTER_XY, TABLE_TOP_Z + EXTENTS[2] / 2])
    local = Rotation.from_euler("z", yaw).as_matrix().T @ (point - center)
    return float(np.linalg.norm(np.maximum(np.abs(local) - np.array(EXTENTS) / 2, 0.0)))


def _noise_free_per_face(obs, gtype, **options) -> dict:
    """One plan per candidate face without pose noise (zero sigmas), keyed by face name."""
    planner = HeuristicPlanner(
        rule="paper",
        seed=0,
        precision_position_sigma=0.0,
        power_position_sigma=0.0,
        orientation_sigma=0.0,
        **options,
    )
    return {p.diagnostics["face"]: p for p in planner.sample(obs, 40, gtype)}


def test_plan_takes_the_face_closest_to_the_camera(upright_obs) -> None:
    planner = HeuristicPlanner(rule="paper", plan_noise=False)
    plan = planner.plan(upright_obs, GraspType.PRECISION)
    box = planner.features(upright_obs).table_box.world_aligned()  # the default box_fit
    cam = upright_obs["camera_pose"][:3, 3]
    faces = candidate_faces(
        box.center,
        box.rotation,
        box.extents,
        cam,
        np.zeros(3),
        small_object_height=0.03,
        facing_cos_min=0.1,
    )
    assert [f.name for f in faces] == ["top", "+x", "-x"]
    assert plan.diagnostics["candidate_faces"] == ["top", "+x", "-x"]
    closest = min(faces, key=lambda f: np.linalg.norm(f.center - cam))
    assert plan.diagnostics["face"] == closest.name
    # The noise-free plan equals the zero-sigma sample on that face.
    same = _noise_free_per_face(upright_obs, GraspType.PRECISION)[closest.name]
    assert np.allclose(plan.palm_pose, same.palm_pose)


@pytest.mark.parametrize("box_fit", ["perception", "upright"])
@pytest.mark.parametrize("gtype,standoff", [(GraspType.PRECISION, 0.06), (GraspType.POWER, 0.03)])
def test_palm_sits_the_standoff_outside_every_face(upright_obs, box_fit, gtype, standoff) -> None:
    # The literal paper rule: no table clearance (tested separately below).
    plans = _noise_free_per_face(upright_obs, gtype, box_fit=box_fit, table_clearance=0.0)
    assert set(plans) == {"top", "+x", "-x"}
    box = HeuristicPlanner(rule="paper").features(upright_obs).box.world_aligned()
    for name, plan in plans.items():
        assert plan.diagnostics["standoff"] == standoff
        normal = np.array(plan.diagnostics["face_normal"])
        center = np.array(plan.diagnostics["box_center"])
        extents = np.array(plan.diagnostics["box_extents"])
        if box_fit == "perception":
            assert np.allclose(center, box.center) and np.allclose(extents, box.extents)
        # Exactly the standoff out from the planner's box face, along its normal ...
        rot = np.array(plan.diagnostics["box_rotation"])
        face_offset = 0.5 * float(np.abs(rot.T @ normal) @ extents)
        out = float((plan.palm_pose[:3] - center) @ normal) - face_offset
        assert out == pytest.approx(standoff, abs=1e-6), name  # plans are on a 1e-7 grid
        # ... and about the standoff from the true box's surface where the camera sees the face.
        # The robot-side face (-x) is hidden: the box's back is inferred from a partial view
        # (about 2 cm inside the true face for the tilted perception box), so only require the
        # palm to be outside the true box there.
        distance = _true_box_distance(plan.palm_pose[:3])
        if name == "-x":
            assert distance > 0.0, name
        else:
            # partial-view boxes are off by up to ~1.5 cm (view dependent); upright fits are tighter
            tol = 0.015 if box_fit == "perception" else 0.012
            assert distance == pytest.approx(standoff, abs=tol), name


# The perception box follows the principal axes of a partial view: it tilts by 10-15° here.
@pytest.mark.parametrize("box_fit,tol_deg", [("perception", 20.0), ("upright", 1.0)])
def test_palm_axes_follow_the_face_rules(upright_obs, box_fit, tol_deg) -> None:
    plans = _noise_free_per_face(upright_obs, GraspType.POWER, box_fit=box_fit)
    expected_approach = {"top": [0, 0, -1.0], "+x": [-1.0, 0, 0], "-x": [1.0, 0, 0]}
    for name, plan in plans.items():
        rot = _rotation(plan)
        normal = np.array(plan.diagnostics["face_normal"])
        assert np.allclose(rot[:, 0], -normal, atol=1e-6)  # palm +x = -face normal (1e-7 grid)
        assert _angle_deg(rot[:, 0], np.array(expected_approach[name])) < tol_deg, name
        if name != "top":
            assert _angle_deg(rot[:, 1], np.array([0.0, 0.0, 1.0])) < tol_deg  # thumb up
        else:  # thumb along the sum of the horizontal edges: 45° off the box axes
            thumb = rot[:, 1]
            assert abs(thumb[2]) < np.sin(np.radians(tol_deg))
            assert abs(abs(np.degrees(np.arctan2(thumb[1], thumb[0]))) - 45.0) < tol_deg


def test_side_palms_keep_the_table_clearance(box_observation) -> None:
    low_box = box_observation((0.75, 0.0), (0.07, 0.09, 0.07))  # side-face centres 3.5 cm high
    literal = _noise_free_per_face(low_box, GraspType.POWER, table_clearance=0.0, box_fit="upright")
    default = _noise_free_per_face(low_box, GraspType.POWER, box_fit="upright")
    assert set(literal) == set(default) == {"top", "+x", "-x"}
    # The camera-facing side: the nearest cloud point to the face centre is at half height.
    assert literal["+x"].palm_pose[2] - TABLE_TOP_Z == pytest.approx(0.035, abs=0.006)
    assert default["+x"].diagnostics["raised_for_table_clearance"] > 0.02
    for name in ("+x", "-x"):
        assert literal[name].diagnostics["raised_for_table_clearance"] == 0.0
        assert default[name].palm_pose[2] - TABLE_TOP_Z >= 0.08 - 1e-3
        raised = default[name].diagnostics["raised_for_table_clearance"]
        assert raised == pytest.approx(
            default[name].palm_pose[2] - literal[name].palm_pose[2], abs=1e-6
        )
        # Only the height changes: same approach direction, same horizontal position.
        assert np.allclose(default[name].palm_pose[:2], literal[name].palm_pose[:2])
        assert np.allclose(default[name].palm_pose[3:], literal[name].palm_pose[3:])
    assert np.allclose(default["top"].palm_pose, literal["top"].palm_pose)


def test_thumb_rotation_option(upright_obs) -> None:
    hi = PRESHAPE_PLANNING_LIMITS[6, 1]
    assert HeuristicPlanner(rule="paper", plan_noise=False).plan(upright_obs).preshape[6] == hi
    assert (
        HeuristicPlanner(rule="paper", plan_noise=False, thumb_j0=0.9).plan(upright_obs).preshape[6]
        == 0.9
    )
    with pytest.raises(ConfigError, match=r"thumb_j0 must be None or a number in the thumb's"):
        HeuristicPlanner(rule="paper", thumb_j0=3.0)


def test_small_object_is_grasped_from_the_top_only(flat_obs) -> None:
    planner = HeuristicPlanner(rule="paper", plan_noise=False, seed=0)
    plan = planner.plan(flat_obs, GraspType.PRECISION)
    assert plan.diagnostics["candidate_faces"] == ["top"]
    rot = _rotation(plan)
    assert _angle_deg(rot[:, 0], np.array([0.0, 0.0, -1.0])) < 5.0  # approach from above
    assert plan.palm_pose[2] == pytest.approx(TABLE_TOP_Z + 0.02 + 0.06, abs=0.01)
    faces = {p.diagnostics["face"] for p in planner.sample(flat_obs, 20, GraspType.POWER)}
    assert faces == {"top"}


def test_sample_covers_every_candidate_face(upright_obs) -> None:
    planner = HeuristicPlanner(rule="paper", seed=1)
    plans = planner.sample(upright_obs, 60, GraspType.PRECISION)
    assert len(plans) == 60
    assert {p.diagnostics["face"] for p in plans} == {"top", "+x", "-x"}
    assert all(p.diagnostics["noise"] for p in plans)


def test_position_noise_has_the_configured_spread(upright_obs) -> None:
    # No table clearance here: it is a floor under the noisy side-face palms.
    reference = _noise_free_per_face(upright_obs, GraspType.PRECISION, table_clearance=0.0)
    planner = HeuristicPlanner(rule="paper", seed=2, orientation_sigma=0.0, table_clearance=0.0)
    plans = planner.sample(upright_obs, 400, GraspType.PRECISION)
    offsets = np.array(
        [p.palm_pose[:3] - reference[p.diagnostics["face"]].palm_pose[:3] for p in plans]
    )
    assert np.allclose(offsets.std(axis=0), 0.02, rtol=0.15)  # paper: sigma 2 cm
    assert np.allclose(offsets.mean(axis=0), 0.0, atol=0.004)
    # Without orientation noise every plan has its face's reference orientation.
    for p in plans:
        assert np.allclose(p.palm_pose[3:], reference[p.diagnostics["face"]].palm_pose[3:])


def test_preshape_samples_stay_in_the_reduced_ranges(upright_obs) -> None:
    ranges = preshape_sampling_ranges()
    lo, hi = PRESHAPE_PLANNING_LIMITS[:, 0], PRESHAPE_PLANNING_LIMITS[:, 1]
    mid, span = (lo + hi) / 2, hi - lo
    assert np.allclose(ranges[0], [mid[0] - span[0] / 4, mid[0] + span[0] / 4])
    assert np.allclose(ranges[1], [lo[1], mid[1]])
    assert np.allclose(ranges[6], [hi[6], hi[6]])
    assert np.allclose(ranges[7], [mid[7] - span[7] / 4, mid[7] + span[7] / 4])
    shapes = np.array(
        [p.preshape for p in HeuristicPlanner(rule="paper", seed=3).sample(upright_obs, 100)]
    )
    assert np.all(shapes >= ranges[:, 0] - 1e-12) and np.all(shapes <= ranges[:, 1] + 1e-12)
    assert np.all(shapes[:, 6] == hi[6])  # thumb j0 at its upper bound
    assert np.all(shapes[:, [1, 3, 5]] <= mid[[1, 3, 5]])  # finger j1 at most mid
    assert np.ptp(shapes[:, 0]) > 0.5 * (ranges[0, 1] - ranges[0, 0])  # really sampled


def test_different_seeds_give_different_plans(upright_obs) -> None:
    a = HeuristicPlanner(rule="paper", seed=10).plan(upright_obs)
    b = HeuristicPlanner(rule="paper", seed=11).plan(upright_obs)
    assert not np.array_equal(a.palm_pose, b.palm_pose)
    assert a.grasp_type == GraspType.PRECISION  # the default type


def test_make_planner_passes_options_through(upright_obs) -> None:
    planner = make_planner("heuristic", rule="paper", power_standoff=0.045, plan_noise=False)
    assert planner.plan(upright_obs, "power").diagnostics["standoff"] == 0.045


def test_perception_options_reach_perception(upright_obs) -> None:
    planner = make_planner("heuristic", rule="paper", perception={"min_object_points": 10_000_000})
    with pytest.raises(SegmentationError):
        planner.plan(upright_obs)
    with pytest.raises(ConfigError, match="invalid perception options"):
        make_planner("heuristic", rule="paper", perception={"no_such_field": 1})


def test_bad_inputs_have_clear_errors(upright_obs) -> None:
    planner = HeuristicPlanner(rule="paper")
    with pytest.raises(ConfigError, match=r"n must be a positive integer, got 0"):
        planner.sample(upright_obs, 0)
    with pytest.raises(ConfigError, match=r"observation lacks \['camera_pose'\]"):
        planner.plan({"depth": upright_obs["depth"], "intrinsics": upright_obs["intrinsics"]})
    with pytest.raises(
        ConfigError, match=r"precision_standoff must be a finite number >= 0, got -0.1"
    ):
        HeuristicConfig(precision_standoff=-0.1)
    with pytest.raises(ConfigError, match="unknown grasp type 'grip'"):
        HeuristicConfig(default_type="grip")
